//! `airdrop sensitivity` on a 1,000,000-run campaign of 10 inputs (the analytic linear model
//! y = sum c_i x_i under a random design, 16 parts of 65,536 rows): reading the input and
//! output columns part by part, ranking, the correlation measures and 300 bootstrap replicates
//! in parallel. The campaign is written once to target/bench-sensitivity-1m (about 5 minutes on 2 busy cores)
//! and reused.
//!
//! Run: `cargo bench --bench sensitivity`.

use std::path::{Path, PathBuf};

use criterion::{criterion_group, criterion_main, Criterion};

use airdrop_mc::campaign::{run_campaign, CampaignSpec, Options as RunOptions, Physics};
use airdrop_mc::cli::sensitivity::sensitivity_of;
use airdrop_mc::sensitivity::Options;

const RUNS: u64 = 1_000_000;

fn campaign() -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/bench-sensitivity-1m");
    let done = dir.join(".complete");
    if done.exists() {
        return dir;
    }
    let _ = std::fs::remove_dir_all(&dir);
    let dispersion: String = (0..10)
        .map(|i| format!("\"analytic.x.{i}\" = {{ dist = \"uniform\", low = 0.0, high = 1.0 }}\n"))
        .collect();
    let text = format!(
        "[campaign]\nname = \"bench-sensitivity\"\nseed = 1\nsampler = \"random\"\nruns = {RUNS}\n\n\
         [output]\nrows_per_part = 65536\n\n\
         [scenario]\nname = \"linear10\"\n[scenario.analytic]\nfunction = \"linear\"\n\
         x = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n\
         coefficients = [1.0, 2.0, 3.0, 4.0, 5.0, 0.5, 0.25, 0.1, 0.0, -1.0]\n\n[dispersion]\n{dispersion}"
    );
    let spec = CampaignSpec::parse(&text, "bench", None).expect("the bench campaign is valid");
    let mut opts = RunOptions::new(&dir);
    opts.progress = false;
    run_campaign(&spec, &opts, &Physics).expect("the bench campaign runs");
    std::fs::write(&done, "").unwrap();
    dir
}

fn bench(c: &mut Criterion) {
    let dir = campaign();
    let mut g = c.benchmark_group("sensitivity");
    g.sample_size(10);
    let outputs = vec!["analytic_y".to_string()];
    g.bench_function("correlations_1m_runs_10_inputs", |b| {
        b.iter(|| {
            let a = sensitivity_of(&dir, Some(&outputs), None, false, Options::default()).unwrap();
            assert_eq!(a.runs, RUNS);
            a
        })
    });
    g.bench_function("correlations_and_event_1m_runs_10_inputs", |b| {
        b.iter(|| {
            sensitivity_of(
                &dir,
                Some(&outputs),
                Some("analytic_y < 6"),
                false,
                Options::default(),
            )
            .unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

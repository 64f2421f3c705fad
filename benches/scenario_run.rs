//! One full run (phase 1 where the scenario has it, then phase 2) of each reference scenario,
//! seed 0, on one core with a reused workspace (as a campaign worker does).
//!
//! Quick run: `cargo bench --bench scenario_run -- --warm-up-time 1 --measurement-time 5`.

use criterion::{criterion_group, criterion_main, Criterion};

use airdrop_mc::bench::reference_scenarios;
use airdrop_mc::model::Model;
use airdrop_mc::run::{run, Workspace};

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("scenario_run");
    // A run is tens of milliseconds: criterion's default 100 samples would take minutes.
    g.sample_size(10);
    for (name, s) in reference_scenarios() {
        let model = Model::build(&s).unwrap();
        let mut ws = Workspace::default();
        g.bench_function(name, |b| {
            b.iter(|| std::hint::black_box(run(&model, 0, &mut ws, None)))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

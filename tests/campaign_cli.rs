//! The `run` and `rerun` subcommands: refusals before any run (exit code 2, nothing written),
//! dry runs, rerun of a recorded case, and the shipped campaign files.

mod campaign_common;

use std::path::Path;
use std::process::Command;

use airdrop_mc::campaign::CampaignSpec;
use airdrop_mc::outcome::RunStatus;
use campaign_common::*;

const BIN: &str = env!("CARGO_BIN_EXE_airdrop");

fn airdrop(args: &[&str], cwd: &Path) -> std::process::Output {
    Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap()
}

#[test]
fn invalid_specs_exit_2_before_any_run() {
    let base = fresh_dir("cli-invalid");
    let good = heavy_spec_text("cli-invalid", 8, "lhs", 4);
    let cases = [
        (
            good.replace("\"bay.friction\" = {", "\"bay.frictoin\" = {"),
            vec!["bay.frictoin", "unknown path"],
        ),
        (
            good.replace("sigma = 0.015", "sigma = -0.015"),
            vec!["bay.friction", "sigma must be > 0"],
        ),
        (
            good.replace(
                "\"wind.gust_max_mps\" = { dist = \"uniform\", low = 0.0, high = 10.0 }",
                "\"wind.gust_max_mps\" = { dist = \"normal\", mean = 5.0, sigma = 2.0 }",
            ),
            vec!["wind.gust_max_mps", "unbounded below", "must be >= 0"],
        ),
        (
            good.replace("weights = [1.0, 2.0, 1.0]", "weights = [0.0, 0.0, 0.0]"),
            vec!["payload.cg_factor", "positive"],
        ),
        (
            good.replace("sampler = \"lhs\"", "sampler = \"halton\""),
            vec!["unknown variant"],
        ),
    ];
    for (i, (text, needles)) in cases.iter().enumerate() {
        let spec = base.join(format!("bad{i}.toml"));
        std::fs::write(&spec, text).unwrap();
        let out_dir = base.join(format!("out{i}"));
        let o = airdrop(
            &[
                "run",
                spec.to_str().unwrap(),
                "--out",
                out_dir.to_str().unwrap(),
            ],
            &base,
        );
        assert_eq!(o.status.code(), Some(2), "case {i}");
        let err = String::from_utf8_lossy(&o.stderr);
        for n in needles {
            assert!(err.contains(n), "case {i}: {n:?} not in {err}");
        }
        assert!(
            !out_dir.exists(),
            "case {i}: nothing is written before the inputs are accepted"
        );
    }
    for bad in [["--shard", "4/3"], ["--shard", "x"], ["--threads", "0"]] {
        let spec = base.join("good.toml");
        std::fs::write(&spec, &good).unwrap();
        let o = airdrop(&["run", spec.to_str().unwrap(), bad[0], bad[1]], &base);
        assert_eq!(o.status.code(), Some(2), "{bad:?}");
    }
}

#[test]
fn dry_run_writes_only_the_sampled_inputs() {
    let base = fresh_dir("cli-dry");
    // The built-in default campaign, default directory name (relative to the working dir).
    let o = airdrop(&["run", "--dry-run", "--quiet"], &base);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dir = base.join("out").join("heavy-cargo-dispersion-dry-run");
    let files = parquet_files(&dir);
    assert!(
        !files.is_empty() && files.iter().all(|f| f.starts_with("inputs-")),
        "{files:?}"
    );
    let (names, rows) = read_dir_table(&dir);
    let spec = CampaignSpec::builtin().unwrap();
    assert_eq!(rows.len() as u64, spec.runs);
    let mut want = vec!["run_id".to_string(), "seed".into(), "error".into()];
    want.extend(spec.dims.iter().map(|d| d.column.clone()));
    assert_eq!(names, want);
    // A real run refuses the dry run's directory.
    let o = airdrop(&["run", "--out", dir.to_str().unwrap(), "--quiet"], &base);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("dry run"));
}

#[test]
fn rerun_reproduces_the_recorded_row() {
    let base = fresh_dir("cli-rerun");
    let spec = base.join("spec.toml");
    std::fs::write(&spec, heavy_spec_text("cli-rerun", 6, "sobol", 4)).unwrap();
    let dir = base.join("out");
    let o = airdrop(
        &[
            "run",
            spec.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--quiet",
        ],
        &base,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let trace = base.join("trace.parquet");
    let o = airdrop(
        &[
            "rerun",
            dir.to_str().unwrap(),
            "4",
            "--json",
            "--trace",
            trace.to_str().unwrap(),
        ],
        &base,
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("identical to the recorded row"), "{err}");
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(json.get("status").is_some());
    assert!(trace.exists());
    // An unknown run_id is a clear input error.
    let o = airdrop(&["rerun", dir.to_str().unwrap(), "99"], &base);
    assert_eq!(o.status.code(), Some(2));

    // A tampered recorded input no longer reproduces: rerun notices (guards against a check
    // that cannot fail). Rewrite the part with one input changed.
    use airdrop_mc::campaign::output::{read_metadata, read_run_ids};
    let part = parquet_files(&dir)
        .into_iter()
        .map(|f| dir.join(f))
        .find(|p| read_run_ids(p).unwrap().contains(&4))
        .unwrap();
    let md = read_metadata(&part).unwrap();
    let text = md["airdrop.campaign_spec"].clone();
    let s = CampaignSpec::parse(&text, "recorded", Some(&campaigns_dir())).unwrap();
    let sampler = s.sampler();
    let mut rows: Vec<airdrop_mc::campaign::Row> = read_run_ids(&part)
        .unwrap()
        .into_iter()
        .map(|id| {
            airdrop_mc::campaign::engine::evaluate_row(
                &s,
                &sampler,
                &airdrop_mc::campaign::Physics,
                id,
                airdrop_mc::campaign::Kind::Runs,
            )
        })
        .collect();
    for r in rows.iter_mut().filter(|r| r.run_id == 4) {
        r.summary.status = match r.summary.status {
            RunStatus::Ok => RunStatus::Diverged,
            _ => RunStatus::Ok,
        };
    }
    std::fs::remove_file(&part).unwrap();
    airdrop_mc::campaign::output::write_part(
        &dir,
        &s,
        airdrop_mc::campaign::Kind::Runs,
        airdrop_mc::campaign::Shard::WHOLE,
        &mut rows,
    )
    .unwrap();
    let o = airdrop(&["rerun", dir.to_str().unwrap(), "4"], &base);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("differs"));
}

#[test]
fn shipped_campaigns_are_valid() {
    for (file, min_dims) in [
        ("heavy-cargo-dispersion.toml", 6),
        ("missile-line-sail-dispersion.toml", 3),
        ("traction-sweep.toml", 1),
        ("heavy-cargo-high-traction.toml", 6),
    ] {
        let s = CampaignSpec::from_file(&campaigns_dir().join(file))
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(s.dims.len() >= min_dims, "{file}");
        if file == "traction-sweep.toml" {
            // The surrogate's acceptance needs at least 120 ok runs; the study keeps what the
            // recogniser, the surrogate and the sweep charts read.
            assert_eq!(s.runs, 130);
            let mut x = Vec::new();
            s.sampler().inputs(0, &mut x);
            assert_eq!(x[0], 0.1);
            s.sampler().inputs(129, &mut x);
            assert_eq!(x[0], 4.0);
            assert_eq!(s.pitch_history_points, Some(64));
            assert!(s.output.trace_every_steps.is_some());
            let surrogate = airdrop_mc::surrogate::spec::SurrogateSpec::of_campaign(&s).unwrap();
            assert!(surrogate.traction_ratio_bins.contains(&1.0));
        }
    }
    let heavy =
        CampaignSpec::from_file(&campaigns_dir().join("heavy-cargo-dispersion.toml")).unwrap();
    for p in [
        "extraction.traction_ratio",
        "bay.friction",
        "payload.cg_factor",
        "line.ea_n",
        "wind.gust_max_mps",
        "wind.random_max_mps",
    ] {
        assert!(
            heavy.dims.iter().any(|d| d.path == p),
            "heavy-cargo dispersion lacks {p}"
        );
    }
    // The built-in default is that file.
    assert_eq!(CampaignSpec::builtin().unwrap().hash, heavy.hash);
}

//! What the command line says matches what it did: a dry run samples (it runs nothing), and
//! "failed" means the same thing on the progress bar and in `status` (an engine failure:
//! `failed` or `diverged`; a payload that stayed aboard, `no_exit`, is an outcome).

mod campaign_common;

use std::process::Command;

use campaign_common::*;

const BIN: &str = env!("CARGO_BIN_EXE_airdrop");

fn grid_spec(name: &str) -> String {
    format!(
        r#"[campaign]
name = "{name}"
seed = 3
sampler = "grid"
scenario = "{scen}"

[dispersion]
"extraction.traction_ratio" = {{ dist = "linspace", start = 0.05, stop = 0.6, num = 3 }}
"#,
        scen = campaigns_dir().join("heavy-cargo.toml").display()
    )
}

#[test]
fn dry_run_says_it_sampled_not_ran() {
    let base = fresh_dir("wording-dry");
    let spec = base.join("spec.toml");
    std::fs::write(&spec, grid_spec("wording-dry")).unwrap();
    let o = Command::new(BIN)
        .args(["run", spec.to_str().unwrap(), "--dry-run", "--out"])
        .arg(base.join("out"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("sampled 3 runs in"), "{text}");
    assert!(!text.contains("ran 3 runs"), "{text}");
}

#[test]
fn status_failed_runs_are_engine_failures_not_no_exit() {
    let base = fresh_dir("wording-failed");
    let spec = base.join("spec.toml");
    std::fs::write(&spec, grid_spec("wording-failed")).unwrap();
    let out = base.join("out");
    let run = Command::new(BIN)
        .args(["run", spec.to_str().unwrap(), "--quiet", "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(run.success());
    // K = 0.05 does not beat static friction: that run stays aboard.
    let (names, rows) = read_dir_table(&out);
    let status = names.iter().position(|n| n == "status").unwrap();
    let statuses: Vec<String> = rows.iter().map(|r| format!("{:?}", r[status])).collect();
    assert!(statuses[0].contains("no_exit"), "{statuses:?}");

    let o = Command::new(BIN)
        .args(["status", out.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["failed"].as_array().unwrap().len(), 0, "{v}");
    let o = Command::new(BIN)
        .args(["status", out.to_str().unwrap()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains(
            "failed runs (status failed or diverged; no_exit and no_stretch are outcomes, counted below): 0"
        ),
        "{text}"
    );
    assert!(text.contains("no_exit 1"), "{text}");
}

/// A failure that is not bad input exits with code 1 and prints what was being done followed by
/// its cause (the operating system's message), on one line.
#[test]
fn an_io_failure_prints_what_failed_and_its_cause() {
    let base = fresh_dir("wording-io-cause");
    let trace = base.join("no-such-dir").join("t.parquet");
    let o = Command::new(BIN)
        .args(["simulate", "--trace"])
        .arg(&trace)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!("error: writing trace {}: ", trace.display())),
        "{err}"
    );
    // The cause: ENOENT, as the operating system words it.
    assert!(err.contains("(os error 2)"), "{err}");
}

//! Kill -9 in the middle, then --resume: every run_id exactly once and a table identical to the
//! uninterrupted run. Uses the real binary, as `cargo test` builds it (with the `test-support`
//! feature): the test hook AIRDROP_TEST_RUN_DELAY_MS (`campaign::test_hooks`) makes each run take
//! a few milliseconds so the kill lands mid-campaign whatever the physics costs.

mod campaign_common;

use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use campaign_common::*;

const BIN: &str = env!("CARGO_BIN_EXE_airdrop");
const RUNS: u64 = 60;

fn write_spec(dir: &Path) -> std::path::PathBuf {
    let p = dir.join("spec.toml");
    std::fs::write(&p, heavy_spec_text("resume-kill", RUNS, "lhs", 4)).unwrap();
    p
}

fn run(spec: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(BIN)
        .args([
            "run",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--threads",
            "2",
        ])
        .args(extra)
        .output()
        .unwrap()
}

/// Start a slowed campaign and SIGKILL it once at least `min_parts` parts are visible.
fn start_and_kill(spec: &Path, out: &Path, extra: &[&str], min_parts: usize) {
    let mut child = Command::new(BIN)
        .args([
            "run",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--threads",
            "2",
        ])
        .args(extra)
        .env("AIRDROP_TEST_RUN_DELAY_MS", "20")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while parquet_files(out).len() < min_parts {
        assert!(t0.elapsed() < Duration::from_secs(120), "no parts appeared");
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before the kill"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL on Unix
    let status = child.wait().unwrap();
    assert_eq!(status.signal(), Some(9), "killed by SIGKILL");
}

#[test]
fn kill_9_then_resume_is_identical_to_an_uninterrupted_run() {
    let base = fresh_dir("resume-kill");
    let spec = write_spec(&base);
    let reference = base.join("reference");
    let out = run(&spec, &reference, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (n, want) = table_hash(&reference);
    assert_eq!(n as u64, RUNS);

    let dir = base.join("killed");
    start_and_kill(&spec, &dir, &[], 2);
    let (rows_after_kill, _) = table_hash(&dir); // every visible part is complete and readable
    assert!(
        (rows_after_kill as u64) < RUNS,
        "the kill landed mid-campaign"
    );

    // A leftover temporary file of a killed writer, as a kill during a write leaves it.
    let hash8 = parquet_files(&dir)[0]
        .split('-')
        .nth(1)
        .unwrap()
        .to_string();
    let stray = dir.join(format!("part-{hash8}-s1of1-0000000059.parquet.tmp-999999"));
    std::fs::write(&stray, b"partial").unwrap();
    // ... and where the filesystem has no unnamed files, beside the directory; another
    // campaign's stays.
    let stray_beside = base.join(format!(
        ".killed.part-{hash8}-s1of1-0000000061.parquet.tmp-9"
    ));
    std::fs::write(&stray_beside, b"partial").unwrap();
    let others = base.join(".killed.part-00000000-s1of1-0000000000.parquet.tmp-9");
    std::fs::write(&others, b"partial").unwrap();

    // Without --resume: refused, naming the directory, exit code 2.
    let out = run(&spec, &dir, &[]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&dir.display().to_string()) && err.contains("--resume"),
        "{err}"
    );

    // Resume, kill again, resume to the end.
    start_and_kill(&spec, &dir, &["--resume"], parquet_files(&dir).len() + 1);
    let out = run(&spec, &dir, &["--resume"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!stray.exists(), "the stray temporary file was removed");
    assert!(!stray_beside.exists(), "the one beside the directory too");
    assert!(others.exists(), "another campaign's is kept");
    assert_eq!(run_ids(&dir), (0..RUNS as i64).collect::<Vec<_>>());
    assert_eq!(table_hash(&dir), (RUNS as usize, want));
}

#[test]
fn main_job_default_directory_reruns_cleanly() {
    // `airdrop run` twice into one directory: the second finds the campaign complete and exits 0
    // without writing (what the README's command does on a machine that already ran it).
    let base = fresh_dir("resume-twice");
    let spec = base.join("spec.toml");
    std::fs::write(&spec, heavy_spec_text("resume-twice", 8, "lhs", 4)).unwrap();
    let dir = base.join("out");
    assert!(run(&spec, &dir, &[]).status.success());
    let files = parquet_files(&dir);
    let out = Command::new(BIN)
        .args([
            "run",
            spec.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("already complete"), "{text}");
    assert_eq!(parquet_files(&dir), files);
}

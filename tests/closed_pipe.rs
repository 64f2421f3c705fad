//! Every command that prints, with its standard output a pipe whose reader has already gone
//! (`airdrop status DIR | true`): no panic ("failed printing to stdout", exit 101); the process
//! ends quietly (by SIGPIPE, as Unix filters do) or succeeds.

mod campaign_common;

use std::os::unix::process::ExitStatusExt;
use std::process::{Command, Stdio};

use campaign_common::*;

const BIN: &str = env!("CARGO_BIN_EXE_airdrop");

fn with_closed_stdout(args: &[&str]) {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader); // every write to the pipe now fails with EPIPE
    let out = Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .stdout(writer)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "airdrop {args:?}: {err}");
    assert_ne!(out.status.code(), Some(101), "airdrop {args:?}: {err}");
    assert!(
        out.status.success() || out.status.signal() == Some(libc::SIGPIPE),
        "airdrop {args:?}: {:?} {err}",
        out.status
    );
}

#[test]
fn no_command_panics_on_a_closed_pipe() {
    let base = fresh_dir("closed-pipe");
    let spec = base.join("spec.toml");
    std::fs::write(&spec, heavy_spec_text("closed-pipe", 6, "lhs", 3)).unwrap();
    let dir = base.join("out");
    let d = dir.to_str().unwrap();
    let ok = Command::new(BIN)
        .args(["run", spec.to_str().unwrap(), "--out", d, "--quiet"])
        .status()
        .unwrap();
    assert!(ok.success());
    let trace = base.join("t.parquet");
    let merged = base.join("m.parquet");
    let charts = base.join("charts");
    let cases: Vec<Vec<&str>> = vec![
        vec!["simulate"],
        vec!["simulate", "--json"],
        vec!["simulate", "--trace", trace.to_str().unwrap()],
        vec!["run", spec.to_str().unwrap(), "--out", d], // complete: prints the summary
        vec!["status", d],
        vec!["status", d, "--json"],
        vec!["rerun", d, "1"],
        vec!["merge", d, "--out", merged.to_str().unwrap()],
        vec!["plot", d, "--out", charts.to_str().unwrap()],
        vec!["--help"],
        vec!["--version"],
        vec!["run", "--help"],
    ];
    for c in &cases {
        with_closed_stdout(c);
    }
}

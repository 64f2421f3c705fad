//! Bad input through the command line: every refusal exits with code 2 and names the field,
//! the value and the rule, and nothing is written.

use std::path::PathBuf;
use std::process::{Command, Output};

fn airdrop(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_airdrop"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Assert exit code 2 and that stderr mentions every needle.
fn refused(args: &[&str], needles: &[&str]) {
    let o = airdrop(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "args {args:?}: stderr {err}");
    for n in needles {
        assert!(err.contains(n), "args {args:?}: stderr lacks {n:?}: {err}");
    }
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("airdrop-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn heavy_cargo_text() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/campaigns/heavy-cargo.toml"
    ))
    .unwrap()
}

fn write_scenario(dir: &std::path::Path, text: &str) -> String {
    let p = dir.join("s.toml");
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn unknown_key_in_file() {
    let d = temp_dir("unknown");
    let text = heavy_cargo_text().replace("restitution = 0.0", "restitution = 0.0\nfricton = 0.3");
    let f = write_scenario(&d, &text);
    refused(&["simulate", &f], &["fricton", "unknown field"]);
}

#[test]
fn missing_key_in_file() {
    let d = temp_dir("missing");
    let text = heavy_cargo_text().replace("mass_kg = 7000.0", "");
    let f = write_scenario(&d, &text);
    refused(&["simulate", &f], &["mass_kg", "missing field"]);
}

#[test]
fn wrong_type_in_file() {
    let d = temp_dir("type");
    let text = heavy_cargo_text().replace("mass_kg = 7000.0", "mass_kg = \"heavy\"");
    let f = write_scenario(&d, &text);
    refused(&["simulate", &f], &["mass_kg", "invalid type"]);
}

#[test]
fn unreadable_file() {
    refused(
        &["simulate", "/nonexistent/scenario.toml"],
        &["/nonexistent/scenario.toml", "cannot be read"],
    );
}

#[test]
fn set_unknown_path() {
    refused(
        &["simulate", "--set", "bay.frictoin=0.2"],
        &["bay.frictoin", "unknown path"],
    );
}

#[test]
fn set_without_equals() {
    refused(
        &["simulate", "--set", "bay.friction"],
        &["--set", "PATH=VALUE"],
    );
}

#[test]
fn set_wrong_type() {
    refused(
        &["simulate", "--set", "payload.mass_kg=heavy"],
        &["payload.mass_kg", "heavy"],
    );
}

#[test]
fn set_fraction_into_integer_field() {
    refused(
        &["simulate", "--set", "line.segments=20.5"],
        &["line.segments", "whole number"],
    );
}

/// Each non-physical value is refused at model build, naming path, value and rule.
#[test]
fn non_physical_values() {
    let cases: &[(&str, &[&str])] = &[
        ("payload.mass_kg=0", &["payload.mass_kg", "0", "> 0"]),
        ("payload.mass_kg=-5", &["payload.mass_kg", "-5", "> 0"]),
        (
            "payload.cg_factor=1.5",
            &["payload.cg_factor", "1.5", "[0.05, 0.95]"],
        ),
        (
            "payload.cg_factor=0",
            &["payload.cg_factor", "[0.05, 0.95]"],
        ),
        ("bay.friction=-0.1", &["bay.friction", "-0.1", ">= 0"]),
        ("solver.dt_s=0", &["solver.dt_s", "> 0"]),
        ("solver.dt_s=-0.001", &["solver.dt_s", "> 0"]),
        (
            "environment.gravity_mps2=0",
            &["environment.gravity_mps2", "> 0"],
        ),
        ("wind.random_max_mps=-1", &["wind.random_max_mps", ">= 0"]),
        ("line.damping_ratio=0.7", &["line.damping_ratio", "0.7"]),
    ];
    for (set, needles) in cases {
        refused(&["simulate", "--set", set], needles);
    }
}

#[test]
fn floor_not_a_function_of_x() {
    // Moving the floor break behind the start of the floor makes x non-increasing.
    refused(
        &["simulate", "--set", "bay.floor_x_m.1=-1.0"],
        &["bay.floor_x_m", "increase strictly"],
    );
}

#[test]
fn payload_not_on_the_floor() {
    // Leading face at 12 m puts the payload across the floor break: not flat on one segment.
    refused(
        &["simulate", "--set", "payload.installation_position_m=12.0"],
        &["payload.installation_position_m", "12"],
    );
}

#[test]
fn bad_input_writes_nothing() {
    let d = temp_dir("nothing");
    let trace = d.join("trace.parquet");
    let t = trace.display().to_string();
    refused(
        &["simulate", "--set", "payload.mass_kg=-1", "--trace", &t],
        &["payload.mass_kg"],
    );
    let left: Vec<_> = std::fs::read_dir(&d).unwrap().collect();
    assert!(left.is_empty(), "files were written: {left:?}");
}

#[test]
fn unknown_subcommand_or_flag_is_usage_error() {
    let o = airdrop(&["simulate", "--no-such-flag"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn bench_with_no_quartets_is_refused() {
    refused(
        &["bench", "--quick", "--quartets", "0"],
        &["--quartets = 0", "at least 1"],
    );
}

/// The regression check compares the quick form's fixed sample: more quartets, or the parallel
/// measurement alone, are refused with it.
#[test]
fn bench_check_refuses_quartets_and_parallel_only() {
    for extra in [
        ["--quartets", "3"].as_slice(),
        ["--parallel-only"].as_slice(),
    ] {
        let mut args = vec!["bench", "--quick", "--check", "benches/baseline.json"];
        args.extend_from_slice(extra);
        refused(&args, &["cannot be used with"]);
    }
}

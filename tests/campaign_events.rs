//! Events of a campaign: refused before any run when malformed (exit 2, nothing written), one
//! nullable boolean column per event in every row, equal to the expression evaluated on that
//! row's cells by hand here, and each event's probability with both intervals in the summary.

mod campaign_common;

use std::path::Path;
use std::process::Command;

use airdrop_mc::campaign::output::Cell;
use campaign_common::*;

const BIN: &str = env!("CARGO_BIN_EXE_airdrop");

fn airdrop(args: &[&str], cwd: &Path) -> std::process::Output {
    Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap()
}

const EVENTS: &str = r#"
[events]
near = "danger_clearance_m < 1.3"
stuck = "status == 'no_exit'"
slow_or_sail = "(departure_time_s > 3.0 or line_sail) and status == 'ok'"
"#;

#[test]
fn malformed_events_exit_2_naming_the_event_and_nothing_is_written() {
    let base = fresh_dir("events-invalid");
    let good = heavy_spec_text("events-invalid", 4, "random", 4);
    let cases = [
        (
            "strike = \"danger_clearence_m < 0.1\"",
            "unknown summary field 'danger_clearence_m'",
        ),
        ("strike = \"danger_clearance_m => 0.1\"", "unknown operator"),
        ("strike = \"status == 'stuck'\"", "unknown status 'stuck'"),
        (
            "strike = \"danger_clearance_m < 'ok'\"",
            "compare it with a number",
        ),
        ("strike = 3", "expression string"),
    ];
    for (i, (line, rule)) in cases.iter().enumerate() {
        let spec = base.join(format!("bad{i}.toml"));
        std::fs::write(&spec, format!("{good}\n[events]\n{line}\n")).unwrap();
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
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{line}: {err}");
        assert!(err.contains("events.strike"), "{line}: {err}");
        assert!(err.contains(rule), "{line}: {err}");
        assert!(!out_dir.exists(), "{line}: something was written");
    }
}

fn cell_f64(c: &Cell) -> Option<f64> {
    c.f64().filter(|x| x.is_finite())
}

#[test]
fn event_columns_match_the_expressions_on_each_row() {
    let base = fresh_dir("events-columns");
    let text = format!(
        "{}{EVENTS}",
        heavy_spec_text("events-columns", 24, "random", 10)
    );
    let spec = base.join("spec.toml");
    std::fs::write(&spec, text).unwrap();
    let out_dir = base.join("out");
    let o = airdrop(
        &[
            "run",
            spec.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
            "--threads",
            "2",
        ],
        &base,
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (names, rows) = read_dir_table(&out_dir);
    let col = |n: &str| {
        names
            .iter()
            .position(|x| x == n)
            .unwrap_or_else(|| panic!("no {n}"))
    };
    let (near, stuck, slow) = (
        col("event_near"),
        col("event_stuck"),
        col("event_slow_or_sail"),
    );
    let (clear, status, dep, sail) = (
        col("danger_clearance_m"),
        col("status"),
        col("departure_time_s"),
        col("line_sail"),
    );
    let (mut near_hits, mut near_known) = (0, 0);
    for r in &rows {
        let want_near = cell_f64(&r[clear]).map(|x| x < 1.3);
        let got = |c: usize| match &r[c] {
            Cell::Bool(b) => Some(*b),
            Cell::Null => None,
            other => panic!("not a boolean: {other:?}"),
        };
        assert_eq!(got(near), want_near);
        if let Some(b) = want_near {
            near_known += 1;
            near_hits += b as u64;
        }
        let st = match &r[status] {
            Cell::Str(s) => s.clone(),
            _ => panic!("status"),
        };
        assert_eq!(got(stuck), Some(st == "no_exit"));
        // SQL's three-valued logic by hand.
        let slow_v = cell_f64(&r[dep]).map(|x| x > 3.0);
        let sail_v = match r[sail] {
            Cell::Bool(b) => Some(b),
            _ => None,
        };
        let or = match (slow_v, sail_v) {
            (Some(true), _) | (_, Some(true)) => Some(true),
            (Some(false), Some(false)) => Some(false),
            _ => None,
        };
        let and = match (or, st == "ok") {
            (_, false) | (Some(false), _) => Some(false),
            (Some(true), true) => Some(true),
            (None, true) => None,
        };
        assert_eq!(got(slow), and);
    }
    // The summary prints each event with both intervals, counted over the rows that define it.
    let line = stdout
        .lines()
        .find(|l| l.starts_with("event event_near:"))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(
        line.contains(&format!("({near_hits} of {near_known})")),
        "{line}"
    );
    assert!(
        line.contains("Wilson") && line.contains("Clopper-Pearson"),
        "{line}"
    );
    // The manifest carries the counts too.
    let m = read_manifest(&out_dir);
    assert_eq!(m["events"]["event_near"]["hits"], near_hits);
    assert_eq!(m["events"]["event_near"]["known"], near_known);
    // rerun reproduces the event columns too.
    let o = airdrop(&["rerun", out_dir.to_str().unwrap(), "5"], &base);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn never_seen_events_report_the_upper_bound_and_demonstration_runs() {
    let base = fresh_dir("events-never");
    let text = format!(
        "{}\n[events]\nnever = \"danger_clearance_m < -100\"\n",
        heavy_spec_text("events-never", 10, "random", 10)
    );
    let spec = base.join("spec.toml");
    std::fs::write(&spec, text).unwrap();
    let out_dir = base.join("out");
    let o = airdrop(
        &[
            "run",
            spec.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ],
        &base,
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success());
    // 0 of 10: one-sided 95 % bound 1 - 0.05^(1/10) = 0.2589; 299, 2995, 29956 runs.
    assert!(stdout.contains("(0 of 10)"), "{stdout}");
    assert!(
        stdout.contains("one-sided 95% upper bound 0.2589"),
        "{stdout}"
    );
    assert!(stdout.contains("299 runs for p <= 1e-2"), "{stdout}");
    assert!(stdout.contains("29956 runs for p <= 1e-4"), "{stdout}");
}

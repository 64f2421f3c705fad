//! `airdrop compare DIR_A DIR_B`: paired differences of two campaigns that pair, refusals
//! naming why two campaigns do not.
//!
//! The hand-checkable cases: doubling `line.breaking_force_n` changes no dynamics and turns each
//! run's tension_margin m = F / T - 1 into 2 F / T - 1, so the paired difference of run i is
//! exactly m_A(i) + 1 (the factor 2 is exact in binary) and every other output's is 0; a phase-2
//! time limit too short for the line to stretch turns every `ok` run into `no_stretch` and
//! changes no status sequence (phase 1 is untouched).

mod campaign_common;

use std::path::{Path, PathBuf};
use std::process::Command;

use airdrop_mc::campaign::output::Cell;
use campaign_common::*;
use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_airdrop");
const RUNS: u64 = 24;

/// Run `text` with extra command-line arguments into a fresh directory named `name`.
fn run_with(name: &str, text: &str, extra: &[&str]) -> PathBuf {
    run_spec_text_with(&fresh_dir(name), text, extra)
}

fn compare_json(a: &Path, b: &Path) -> Value {
    let o = airdrop_ok(&[
        "compare",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--json",
    ]);
    serde_json::from_slice(&o.stdout).unwrap()
}

/// `compare` refuses with exit code 2; returns its stderr.
fn compare_refused(a: &Path, b: &Path) -> String {
    let o = Command::new(BIN)
        .args(["compare", a.to_str().unwrap(), b.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert!(o.stdout.is_empty());
    String::from_utf8_lossy(&o.stderr).to_string()
}

fn output<'a>(j: &'a Value, name: &str) -> &'a Value {
    j["outputs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["output"] == name)
        .unwrap_or_else(|| panic!("no output {name}"))
}

/// One column of a campaign table by run_id.
fn column(dir: &Path, name: &str) -> Vec<Cell> {
    let (names, rows) = read_dir_table(dir);
    let j = names.iter().position(|n| n == name).unwrap();
    rows.into_iter().map(|r| r[j].clone()).collect()
}

fn base() -> String {
    heavy_spec_text("compare", RUNS, "random", 8)
}

#[test]
fn doubled_breaking_force_shifts_the_margin_by_margin_plus_one() {
    let a = run_with("compare-a", &base(), &[]);
    let b = run_with(
        "compare-b-break",
        &base(),
        &["--set", "line.breaking_force_n=9000"],
    );
    let j = compare_json(&a, &b);
    assert_eq!(j["runs"], RUNS);
    // The expectation, from A's own rows: the differences are m_A + 1.
    let m: Vec<f64> = column(&a, "tension_margin")
        .iter()
        .filter_map(|c| c.f64())
        .collect();
    let n = m.len() as f64;
    assert!(n >= 10.0, "{n} ok runs");
    let mean = m.iter().map(|x| x + 1.0).sum::<f64>() / n;
    let sd = (m.iter().map(|x| (x + 1.0 - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    // t(0.975, n - 1) from a printed table (3 decimals), for the n here.
    let t_table = [
        (19, 2.093),
        (20, 2.086),
        (21, 2.080),
        (22, 2.074),
        (23, 2.069),
    ];
    let t = t_table
        .iter()
        .find(|(df, _)| *df as f64 == n - 1.0)
        .map(|x| x.1)
        .unwrap_or_else(|| panic!("{n} runs: add t for {} df", n - 1.0));
    let o = output(&j, "tension_margin");
    assert_eq!(o["n"].as_u64().unwrap() as f64, n);
    let rel = |x: f64, y: f64| (x - y).abs() / y.abs();
    let got = o["mean_difference"].as_f64().unwrap();
    assert!(rel(got, mean) < 1e-13, "{got} vs {mean}");
    assert!(rel(o["sd_difference"].as_f64().unwrap(), sd) < 1e-10);
    // The half-width to the table's 3 decimals (relative 2.5e-4 of t).
    let half = t * sd / n.sqrt();
    let got_half = 0.5 * (o["high"].as_f64().unwrap() - o["low"].as_f64().unwrap());
    assert!(rel(got_half, half) < 2.5e-4, "{got_half} vs {half}");
    assert!(
        rel(
            0.5 * (o["high"].as_f64().unwrap() + o["low"].as_f64().unwrap()),
            mean
        ) < 1e-12
    );
    // Everything else is unchanged, run by run: difference 0, interval [0, 0].
    for o in j["outputs"].as_array().unwrap() {
        if o["output"] == "tension_margin" || o["n"] == 0 {
            continue;
        }
        for k in ["mean_difference", "low", "high"] {
            assert_eq!(o[k].as_f64(), Some(0.0), "{}: {k}", o["output"]);
        }
    }
    assert_eq!(j["status_sequence_changed"]["runs"], 0);
    assert_eq!(j["status_changed"]["runs"], 0);
    assert_eq!(j["inputs_only_in_a"].as_array().unwrap().len(), 0);
    // The text form names the same figures.
    let text = String::from_utf8(
        airdrop_ok(&["compare", a.to_str().unwrap(), b.to_str().unwrap()]).stdout,
    )
    .unwrap();
    assert!(text.contains("tension_margin"), "{text}");
    assert!(
        text.contains("status sequence changed: 0 of 24 runs"),
        "{text}"
    );
}

#[test]
fn phase_2_cut_short_changes_every_ok_status_and_no_sequence() {
    let a = run_with("compare-a2", &base(), &[]);
    let b = run_with(
        "compare-b-short",
        &base(),
        &["--set", "solver.line_time_limit_s=0.01"],
    );
    let j = compare_json(&a, &b);
    let ok = column(&a, "status")
        .iter()
        .filter(|c| **c == Cell::Str("ok".into()))
        .count() as u64;
    assert!(ok > 0);
    assert_eq!(j["status_changed"]["runs"].as_u64(), Some(ok));
    assert_eq!(j["status_sequence_changed"]["runs"], 0);
    let t = &j["status_transitions"][0];
    assert_eq!(
        (t["a"].as_str(), t["b"].as_str()),
        (Some("ok"), Some("no_stretch"))
    );
    // Phase-2 outputs are defined in A only; phase-1 outputs did not move.
    let p = output(&j, "peak_line_tension_n");
    assert_eq!(p["n"], 0);
    assert_eq!(p["defined_in_a_only"].as_u64(), Some(ok));
    let d = output(&j, "departure_time_s");
    assert_eq!(d["mean_difference"].as_f64(), Some(0.0));
}

#[test]
fn an_added_input_still_pairs_and_a_campaign_pairs_with_itself() {
    let a = run_with("compare-a3", &base(), &[]);
    let more = base().replace(
        "[dispersion]\n",
        "[dispersion]\n\"bay.restitution\" = { dist = \"uniform\", low = 0.0, high = 0.2 }\n",
    );
    let b = run_with("compare-b-more", &more, &[]);
    let j = compare_json(&a, &b);
    assert_eq!(j["inputs_only_in_b"][0], "bay.restitution");
    // The share of changed sequences, recounted from the tables.
    let (sa, sb) = (column(&a, "status_sequence"), column(&b, "status_sequence"));
    let changed = sa.iter().zip(&sb).filter(|(x, y)| x != y).count();
    assert_eq!(
        j["status_sequence_changed"]["runs"].as_u64(),
        Some(changed as u64)
    );
    let j = compare_json(&a, &a);
    for o in j["outputs"].as_array().unwrap() {
        if o["n"] != 0 {
            assert_eq!(o["mean_difference"].as_f64(), Some(0.0), "{}", o["output"]);
        }
    }
}

#[test]
fn campaigns_that_do_not_pair_are_refused_with_the_reason() {
    let a = run_with("compare-a4", &base(), &[]);
    let seed = run_with(
        "compare-seed",
        &base().replace("seed = 77", "seed = 78"),
        &[],
    );
    let e = compare_refused(&a, &seed);
    assert!(e.contains("seed 77 against 78"), "{e}");
    let runs = run_with("compare-runs", &base(), &["--runs", "20"]);
    let e = compare_refused(&a, &runs);
    assert!(e.contains("24 runs against 20"), "{e}");
    let lhs = run_with(
        "compare-lhs",
        &heavy_spec_text("compare", RUNS, "lhs", 8),
        &[],
    );
    let e = compare_refused(&a, &lhs);
    assert!(e.contains("sampler random against lhs"), "{e}");
    // Sobol coordinates follow the path order: a removed input refuses the pairing.
    let sobol = heavy_spec_text("compare", 16, "sobol", 8);
    let fewer: String = sobol
        .lines()
        .filter(|l| !l.starts_with("\"bay.friction\""))
        .map(|l| format!("{l}\n"))
        .collect();
    let (sa, sb) = (
        run_with("compare-sobol-a", &sobol, &[]),
        run_with("compare-sobol-b", &fewer, &[]),
    );
    let e = compare_refused(&sa, &sb);
    assert!(
        e.contains("only random and lhs draws are keyed by path"),
        "{e}"
    );
    // An incomplete campaign (one shard of two).
    let half = run_with("compare-half", &base(), &["--shard", "1/2"]);
    let e = compare_refused(&a, &half);
    assert!(e.contains("is not complete"), "{e}");
    // Not a campaign.
    let e = compare_refused(&a, &fresh_dir("compare-empty"));
    assert!(e.contains("holds no result parts"), "{e}");
}

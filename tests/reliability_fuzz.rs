//! A seeded, bounded-time fuzz of the scenario, campaign and `--set` parsers (proptest with a
//! fixed seed and no persistence, so every CI run tries the same cases), and a soak of the
//! corners of every validated range. What must hold: no panic, no hang (every run ends within
//! its phase's step bound), no non-finite or out-of-domain value in a row whose status is `ok`,
//! nothing written on refusal.

mod campaign_common;

use std::cell::RefCell;
use std::path::Path;
use std::process::Command;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

use airdrop_mc::campaign::CampaignSpec;
use airdrop_mc::model::extraction::MAX_PITCH_DEG;
use airdrop_mc::model::steps::{budget, step_count, MAX_STEPS};
use airdrop_mc::model::Model;
use airdrop_mc::outcome::RunStatus;
use airdrop_mc::run::{run, Workspace};
use airdrop_mc::scenario::{paths, Scenario, HEAVY_CARGO_TOML, MISSILE_LINE_SAIL_TOML};
use airdrop_mc::summary::{FieldValue, Summary, SUMMARY_FIELDS};
use campaign_common::{campaigns_dir, fresh_dir};

const BIN: &str = env!("CARGO_BIN_EXE_airdrop");

/// Values a careless or hostile user types.
const NASTY: &[&str] = &[
    "0",
    "-1",
    "1e-300",
    "1e300",
    "nan",
    "inf",
    "-inf",
    "2147483648",
    "4294967296",
    "18446744073709551615",
    "-0.0",
    "0.5",
    "1e9",
    "3",
    "\"x\"",
    "[]",
    "true",
    "1e-9",
    "0.999999999",
    "-6.4e299",
    "1000000000000",
    "{}",
    "\"\"",
    "[1, 2]",
];

fn runner(cases: u32) -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases,
            failure_persistence: None,
            max_shrink_iters: 64,
            ..Config::default()
        },
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    )
}

/// One edit of a TOML text: (kind, line, value or byte, position).
fn mutation() -> impl Strategy<Value = (u8, usize, usize, usize)> {
    (
        0u8..6,
        0usize..200,
        0usize..NASTY.len() + 95,
        0usize..10_000,
    )
}

fn mutate(text: &str, (kind, line, pick, pos): (u8, usize, usize, usize)) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let i = line % lines.len();
    match kind {
        0 | 1 => {
            // A value replaced by a nasty one.
            if let Some((k, _)) = lines[i].split_once('=') {
                lines[i] = format!("{k}= {}", NASTY[pick % NASTY.len()]);
            }
        }
        2 => {
            lines.remove(i);
        }
        3 => {
            let l = lines[i].clone();
            lines.insert(i, l);
        }
        4 => {
            // A byte replaced by a printable one.
            let l = &mut lines[i];
            if !l.is_empty() {
                let at = pos % l.len();
                if l.is_char_boundary(at) && l.is_char_boundary(at + 1) {
                    l.replace_range(at..at + 1, &((32 + (pick % 95) as u8) as char).to_string());
                }
            }
        }
        _ => {
            let n = lines.len();
            lines.truncate(1 + pos % n);
        }
    }
    lines.join("\n") + "\n"
}

/// A run whose phases cost little enough to run in a test (the soak covers the rest by bound).
fn cheap(m: &Model) -> bool {
    let line_nodes = (m.line.segments() + 3) as u64;
    let line_steps = step_count(m.line.time_limit_s, m.line.dt_s);
    let ex_steps = m.extraction.as_ref().map_or(0, |e| e.max_steps);
    line_steps.saturating_mul(line_nodes) <= 4_000_000 && ex_steps <= 20_000
}

/// Every numeric field of an `ok` row finite, and the pitch inside the model's domain.
fn check_summary(s: &Summary, what: &str) {
    let status = s.status;
    if status != RunStatus::Ok {
        assert!(
            s.error.is_some(),
            "{what}: status {status} without a reason"
        );
        return;
    }
    for (f, v) in SUMMARY_FIELDS.iter().zip(s.values()) {
        match v {
            FieldValue::F64(Some(x)) => assert!(x.is_finite(), "{what}: ok with {} = {x}", f.name),
            FieldValue::ListF64(xs) => {
                assert!(
                    xs.iter().all(|x| x.is_finite()),
                    "{what}: ok with non-finite {}",
                    f.name
                )
            }
            _ => {}
        }
    }
    if let Some(p) = s.max_pitch_deg {
        assert!(p <= MAX_PITCH_DEG, "{what}: ok with max_pitch_deg {p}");
    }
    assert!(
        s.peak_line_tension_n.is_some(),
        "{what}: ok without a snatch load"
    );
}

fn check_scenario(s: &Scenario, ws: &mut Workspace, what: &str) {
    let Ok(m) = Model::build(s) else { return };
    if let Some(e) = &m.extraction {
        assert!(e.max_steps <= MAX_STEPS, "{what}");
    }
    assert!(
        step_count(m.line.time_limit_s, m.line.dt_s) <= MAX_STEPS,
        "{what}"
    );
    if cheap(&m) {
        check_summary(&run(&m, 7, ws, None), what);
    }
}

#[test]
fn fuzz_scenario_parser() {
    let ws = RefCell::new(Workspace::default());
    for base in [HEAVY_CARGO_TOML, MISSILE_LINE_SAIL_TOML] {
        runner(48)
            .run(&proptest::collection::vec(mutation(), 1..4), |edits| {
                let mut text = base.to_string();
                for e in &edits {
                    text = mutate(&text, *e);
                }
                if let Ok(s) = Scenario::from_toml_str(&text, "fuzz") {
                    check_scenario(&s, &mut ws.borrow_mut(), &format!("{edits:?}"));
                }
                Ok(())
            })
            .unwrap();
    }
}

#[test]
fn fuzz_set_parser() {
    let ws = RefCell::new(Workspace::default());
    for base in [Scenario::heavy_cargo(), Scenario::missile_line_sail()] {
        let mut paths_ = paths::numeric_paths(&base);
        paths_.extend(
            [
                "bay.floor_y_m.7",
                "nosuch.path",
                "line",
                "",
                "payload.danger_points.9.x_m",
            ]
            .map(String::from),
        );
        let value = prop_oneof![
            (0..NASTY.len()).prop_map(|i| NASTY[i].to_string()),
            any::<f64>().prop_map(|v| v.to_string()),
            "[ -~]{0,12}",
        ];
        runner(64)
            .run(&(0..paths_.len(), value), |(p, v)| {
                let path = &paths_[p];
                match paths::set_from_str(&base, path, &v) {
                    Ok(s) => check_scenario(&s, &mut ws.borrow_mut(), &format!("{path}={v}")),
                    Err(e) => assert!(!e.rule.is_empty(), "{path}={v}: {e}"),
                }
                Ok(())
            })
            .unwrap();
    }
}

fn shipped_campaign_texts() -> Vec<String> {
    [
        "heavy-cargo-dispersion.toml",
        "missile-line-sail-dispersion.toml",
        "traction-sweep.toml",
    ]
    .iter()
    .map(|n| std::fs::read_to_string(campaigns_dir().join(n)).unwrap())
    .collect()
}

#[test]
fn fuzz_campaign_parser() {
    let dir = campaigns_dir();
    let refused = RefCell::new(Vec::new());
    for base in shipped_campaign_texts() {
        runner(48)
            .run(&proptest::collection::vec(mutation(), 1..4), |edits| {
                let mut text = base.clone();
                for e in &edits {
                    text = mutate(&text, *e);
                }
                match CampaignSpec::parse(&text, "fuzz", Some(&dir)) {
                    Ok(spec) => {
                        let sampler = spec.sampler();
                        let mut inputs = Vec::new();
                        for id in [0, spec.runs / 2, spec.runs - 1] {
                            sampler.inputs(id, &mut inputs);
                            if let Ok(s) = spec.scenario_for(&inputs) {
                                let _ = Model::build(&s);
                            }
                        }
                    }
                    Err(e) => {
                        assert!(!e.rule.is_empty(), "{e}");
                        let mut r = refused.borrow_mut();
                        if r.len() < 12 {
                            r.push(text);
                        }
                    }
                }
                Ok(())
            })
            .unwrap();
    }
    // The command line writes nothing for a refused spec.
    let refused = refused.into_inner();
    let d = fresh_dir("fuzz-refused");
    assert!(
        refused.len() >= 6,
        "the fuzz found few refusals: {}",
        refused.len()
    );
    for (i, text) in refused.iter().enumerate() {
        let spec = d.join(format!("c{i}.toml"));
        std::fs::write(&spec, text).unwrap();
        // Relative scenario paths resolve against the spec's directory: copy the scenarios.
        for s in ["heavy-cargo.toml", "missile-line-sail.toml"] {
            std::fs::copy(dir.join(s), d.join(s)).unwrap();
        }
        let out = d.join(format!("out{i}"));
        let o = Command::new("prlimit")
            .args(["--as=2000000000", "--", BIN, "run"])
            .arg(&spec)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(
            o.status.code(),
            Some(2),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(!out.exists(), "{} written on refusal", out.display());
    }
}

/// The values a soak tries on a numeric input: the validated range's corners are among the
/// accepted ones (the ladder spans every magnitude the rules draw a line at, and the shipped
/// value's neighbourhood).
fn ladder(shipped: f64) -> Vec<f64> {
    let mut v = vec![
        -1e300, -1e6, -1.0, -1e-300, 0.0, 1e-300, 1e-9, 1e-4, 1e-3, 0.05, 0.5, 0.95, 1.0, 2.0,
        10.0, 150.0, 1e3, 1e6, 1e300,
    ];
    for f in [1e-3, 0.1, 0.5, 0.9, 1.1, 2.0, 10.0, 1e3] {
        v.push(shipped * f);
    }
    v
}

#[test]
fn soak_of_validated_range_corners() {
    let mut ws = Workspace::default();
    let (mut accepted, mut ran) = (0, 0);
    for base in [Scenario::heavy_cargo(), Scenario::missile_line_sail()] {
        for path in paths::numeric_paths(&base) {
            let shipped = paths::get_f64(&base, &path).unwrap();
            for v in ladder(shipped) {
                let Ok(s) = paths::set_f64(&base, &path, v) else {
                    continue;
                };
                let Ok(m) = Model::build(&s) else { continue };
                accepted += 1;
                let what = format!("{}: {path} = {v:e}", base.name);
                if let Some(e) = &m.extraction {
                    assert!(e.max_steps <= MAX_STEPS, "{what}");
                }
                let line_steps = step_count(m.line.time_limit_s, m.line.dt_s);
                assert!(line_steps <= MAX_STEPS, "{what}");
                if !cheap(&m) {
                    continue; // bounded by validation; too long for a test
                }
                ran += 1;
                let mut rec = airdrop_mc::run::RunTrace::new(1_000_000);
                let sum = run(&m, 3, &mut ws, Some(&mut rec));
                check_summary(&sum, &what);
                let _ = budget(line_steps);
            }
        }
    }
    assert!(
        accepted > 300 && ran > 200,
        "accepted {accepted}, ran {ran}"
    );
}

#[test]
fn soak_campaign_over_corners_completes() {
    // A grid over the corners of the dispersed inputs' ranges: every run ends with a status.
    let d = fresh_dir("soak-campaign");
    let spec = d.join("soak.toml");
    std::fs::write(
        &spec,
        format!(
            "[campaign]\nname = \"soak\"\nseed = 3\nsampler = \"grid\"\nscenario = \"{}\"\n\
             [dispersion]\n\
             \"extraction.traction_ratio\" = {{ dist = \"choice\", values = [0.0, 0.1, 4.0, 12.0] }}\n\
             \"payload.cg_factor\" = {{ dist = \"choice\", values = [0.05, 0.95] }}\n\
             \"wind.gust_max_mps\" = {{ dist = \"choice\", values = [0.0, 60.0] }}\n\
             \"bay.friction\" = {{ dist = \"choice\", values = [0.0, 0.1] }}\n",
            campaigns_dir().join("heavy-cargo.toml").display()
        ),
    )
    .unwrap();
    let o = Command::new("prlimit")
        .args(["--as=2000000000", "--", BIN, "run"])
        .arg(&spec)
        .args(["--out", "soak", "--threads", "2"])
        .current_dir(&d)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(o.status.code(), Some(0), "{text}");
    let st = Command::new(BIN)
        .args(["status", "soak", "--json"])
        .current_dir(&d)
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&st.stdout).unwrap();
    assert_eq!(v["rows"], 32);
    let _ = Path::new(".");
}

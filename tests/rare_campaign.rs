//! Rare-event campaigns through the real binary, on the analytic limit states: subset
//! simulation's rows (level, chain, step, in_failure_domain), its estimate against the closed
//! form, bit-identical rows with 1 and 2 threads and after kill -9 and --resume, `airdrop rerun`
//! of a chain's row, the refusal of shards; importance sampling's weights, estimate and ESS.

mod campaign_common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use airdrop_mc::campaign::normal::normal_sf;
use airdrop_mc::campaign::output::Cell;
use airdrop_mc::rare::campaign::RareResult;
use campaign_common::{
    airdrop_ok, fresh_dir, kill_once_parts_appear, read_dir_table, read_manifest, table_hash,
};

const BIN: &str = env!("CARGO_BIN_EXE_airdrop");

fn normal_inputs(d: usize) -> String {
    (0..d)
        .map(|i| format!("\"analytic.x.{i}\" = {{ dist = \"normal\", mean = 0.0, sigma = 1.0 }}\n"))
        .collect()
}

/// A subset campaign on the linear limit state `beta - sum x / sqrt d`.
fn subset_spec(name: &str, d: usize, beta: f64, n: u64, rows_per_part: u64) -> String {
    format!(
        "[campaign]\nname = \"{name}\"\nseed = 5\nsampler = \"subset\"\n\n\
         [subset]\nlimit = \"analytic_y < 0\"\nruns_per_level = {n}\n\n\
         [output]\nrows_per_part = {rows_per_part}\n\n\
         [scenario]\nname = \"{name}\"\n[scenario.analytic]\nfunction = \"limit_linear\"\nbeta = {beta:?}\nx = {x:?}\n\n\
         [dispersion]\n{disp}",
        x = vec![0.0; d],
        disp = normal_inputs(d)
    )
}

fn write(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("spec.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn run(spec: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "run",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    airdrop_ok(&args)
}

/// The rare-event result recorded in the directory's manifest.
fn manifest_result(out: &Path) -> RareResult {
    let v = read_manifest(out);
    assert_eq!(v["complete"], true);
    serde_json::from_value(v["rare"].clone()).unwrap()
}

fn col<'a>(names: &[String], row: &'a [Cell], name: &str) -> &'a Cell {
    &row[names
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no column {name}"))]
}

#[test]
fn subset_campaign_estimates_the_linear_limit_state_with_its_rows() {
    let dir = fresh_dir("rare-subset-linear");
    let spec = write(&dir, &subset_spec("subset-linear", 2, 3.0, 1000, 500));
    let out = dir.join("out");
    let o = run(&spec, &out, &["--threads", "2"]);
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        text.contains("subset simulation of P(analytic_y < 0)"),
        "{text}"
    );
    let RareResult::Subset { outcome, .. } = manifest_result(&out) else {
        panic!("not a subset result")
    };
    let truth = normal_sf(3.0);
    let cov = outcome.estimate.cov.unwrap();
    assert!(outcome.converged);
    assert!(
        (outcome.estimate.probability - truth).abs() <= 3.0 * cov * truth,
        "{outcome:?}"
    );

    let (names, rows) = read_dir_table(&out);
    assert_eq!(rows.len() as u64, outcome.runs);
    let levels = outcome.levels.len();
    let mut in_failure = 0;
    for (i, r) in rows.iter().enumerate() {
        let level = i / 1000;
        assert_eq!(col(&names, r, "level"), &Cell::I64(level as i64));
        let (chain, step) = (col(&names, r, "chain"), col(&names, r, "step"));
        if level == 0 {
            assert_eq!((chain, step), (&Cell::Null, &Cell::Null));
        } else {
            // 100 chains of 10 steps, run_ids in chain order.
            assert_eq!(chain, &Cell::I64(((i % 1000) / 10) as i64));
            assert_eq!(step, &Cell::I64((i % 10 + 1) as i64));
        }
        // The row's own point: y = g, and in_failure_domain is y < 0.
        let y = col(&names, r, "analytic_y").f64().unwrap();
        assert_eq!(col(&names, r, "limit_g").f64(), Some(y));
        assert_eq!(col(&names, r, "in_failure_domain"), &Cell::Bool(y < 0.0));
        in_failure += (y < 0.0) as usize;
        // The physical input is the standard normal coordinate (a unit normal input).
        assert_eq!(
            col(&names, r, "analytic_x_1"),
            col(&names, r, "std_normal_analytic_x_1")
        );
    }
    assert!(in_failure > 0 && levels >= 3);

    // A finished simulation run again is complete: nothing runs, the same report.
    let again = run(&spec, &out, &[]);
    assert!(String::from_utf8_lossy(&again.stdout).contains("already complete"));

    // `airdrop status` counts the finished levels' runs as the result.
    let st = airdrop_ok(&["status", out.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&st.stdout).contains("complete: yes"));

    // `airdrop rerun` reproduces a row of the last level's chains.
    let last = (outcome.runs - 3).to_string();
    let o = airdrop_ok(&["rerun", out.to_str().unwrap(), &last]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("identical to the recorded row"));
}

#[test]
fn subset_rows_are_identical_with_one_and_two_threads() {
    let dir = fresh_dir("rare-subset-threads");
    let spec = write(&dir, &subset_spec("subset-threads", 10, 3.5, 500, 64));
    let a = dir.join("t1");
    let b = dir.join("t2");
    run(&spec, &a, &["--threads", "1"]);
    run(&spec, &b, &["--threads", "2"]);
    assert_eq!(table_hash(&a), table_hash(&b));
    assert_eq!(manifest_result(&a), manifest_result(&b));
}

#[test]
fn subset_kill_9_then_resume_is_identical_to_an_uninterrupted_run() {
    let dir = fresh_dir("rare-subset-resume");
    let spec = write(&dir, &subset_spec("subset-resume", 2, 3.5, 200, 16));
    let whole = dir.join("whole");
    run(&spec, &whole, &["--threads", "2"]);
    let killed = dir.join("killed");
    // Kill twice, once during level 0 and once inside a later level's chains.
    for min_parts in [3usize, 20] {
        let mut args = vec![
            "run",
            spec.to_str().unwrap(),
            "--out",
            killed.to_str().unwrap(),
            "--quiet",
            "--threads",
            "2",
        ];
        if killed.exists() {
            args.push("--resume");
        }
        let mut child = Command::new(BIN)
            .args(&args)
            .env("AIRDROP_TEST_RUN_DELAY_MS", "5")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        kill_once_parts_appear(&mut child, &killed, min_parts);
    }
    let (rows_killed, _) = table_hash(&killed);
    assert!(
        rows_killed > 200,
        "the second kill landed past level 0: {rows_killed}"
    );
    // Unfinished: `airdrop status` says so (exit 1).
    let st = Command::new(BIN)
        .args(["status", killed.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(1));
    // Without --resume: refused (exit 2).
    let o = Command::new(BIN)
        .args([
            "run",
            spec.to_str().unwrap(),
            "--out",
            killed.to_str().unwrap(),
            "--quiet",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    run(&spec, &killed, &["--resume", "--threads", "1"]);
    assert_eq!(table_hash(&killed), table_hash(&whole));
    assert_eq!(manifest_result(&killed), manifest_result(&whole));
}

#[test]
fn subset_refuses_shards_and_dry_runs() {
    let dir = fresh_dir("rare-subset-shards");
    let spec = write(&dir, &subset_spec("subset-shards", 2, 3.0, 100, 50));
    for extra in [["--shard", "1/2"], ["--dry-run", "--quiet"]] {
        let o = Command::new(BIN)
            .args([
                "run",
                spec.to_str().unwrap(),
                "--out",
                dir.join("o").to_str().unwrap(),
            ])
            .args(extra)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{extra:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("sampler = \"subset\""), "{err}");
    }
}

#[test]
fn importance_campaign_on_the_linear_limit_state() {
    let dir = fresh_dir("rare-importance-linear");
    let beta = 4.0;
    let shift = beta / 2f64.sqrt();
    let text = format!(
        "[campaign]\nname = \"importance-linear\"\nseed = 3\nsampler = \"importance\"\nruns = 4000\n\n\
         [importance]\nlimit = \"analytic_y < 0\"\nshift = {{ \"analytic.x.0\" = {shift:?}, \"analytic.x.1\" = {shift:?} }}\n\n\
         [scenario]\nname = \"l\"\n[scenario.analytic]\nfunction = \"limit_linear\"\nbeta = 4.0\nx = [0.0, 0.0]\n\n\
         [dispersion]\n{}",
        normal_inputs(2)
    );
    let spec = write(&dir, &text);
    let out = dir.join("out");
    run(&spec, &out, &[]);
    let RareResult::Importance { estimate: e, .. } = manifest_result(&out) else {
        panic!("not an importance result")
    };
    let truth = normal_sf(beta);
    assert!(
        (e.probability - truth).abs() <= 3.0 * e.std_error,
        "{e:?} vs {truth}"
    );
    assert!(e.ess > 100.0 && e.failures > 1000, "{e:?}");
    // The weight column is the density ratio of the row's point: exp(-m (u0 + u1) + m^2).
    let (names, rows) = read_dir_table(&out);
    for r in rows.iter().take(50) {
        let u0 = col(&names, r, "std_normal_analytic_x_0").f64().unwrap();
        let u1 = col(&names, r, "std_normal_analytic_x_1").f64().unwrap();
        let w = col(&names, r, "importance_weight").f64().unwrap();
        let expect = (-shift * (u0 + u1) + shift * shift).exp();
        assert!((w - expect).abs() <= 1e-12 * expect, "{w} vs {expect}");
    }
}

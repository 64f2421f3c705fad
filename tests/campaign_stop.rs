//! Adaptive stopping through the campaign runner: a Bernoulli test engine with a known p (each
//! run's event is U < p for a uniform U from its seed), so the stopped estimate's coverage can be
//! counted; the stop point and every row of the result are the same with 1 and 2 threads and
//! with 3 shards; kill -9 then --resume gives the same stop point and rows (the real binary).

mod campaign_common;

use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use airdrop_mc::campaign::engine::Engine;
use airdrop_mc::campaign::output::Cell;
use airdrop_mc::campaign::{run_campaign, CampaignSpec, Options, Shard};
use airdrop_mc::outcome::RunStatus;
use airdrop_mc::rng;
use airdrop_mc::run::Workspace;
use airdrop_mc::scenario::Scenario;
use airdrop_mc::summary::Summary;
use campaign_common::*;

const BIN: &str = env!("CARGO_BIN_EXE_airdrop");

/// Bernoulli(p) in `tension_margin < 0` (tension_margin = U - p) and an exponential(1) output in
/// `peak_line_tension_n`, both from the run seed alone.
struct Bernoulli {
    p: f64,
}

impl Engine for Bernoulli {
    fn evaluate(&self, _s: &Scenario, seed: u64, _ws: &mut Workspace) -> Summary {
        let mut st = seed;
        let u = rng::unit_f64(rng::splitmix64(&mut st));
        let v = rng::unit_f64(rng::splitmix64(&mut st));
        Summary {
            status: RunStatus::Ok,
            tension_margin: Some(u - self.p),
            peak_line_tension_n: Some(-(1.0 - v).ln()),
            ..Summary::default()
        }
    }
}

/// A random-sampler campaign with the event `brk` and the given `[stop]` body.
fn stop_spec(name: &str, seed: u64, stop: &str) -> CampaignSpec {
    let text = heavy_spec_text(name, 1, "random", 64)
        .replace("runs = 1\n", "")
        .replace("seed = 77", &format!("seed = {seed}"));
    spec(&format!(
        "{text}\n[events]\nbrk = \"tension_margin < 0\"\n\n[stop]\n{stop}"
    ))
}

fn run_with(
    spec: &CampaignSpec,
    dir: &Path,
    threads: usize,
    shard: Shard,
    p: f64,
) -> airdrop_mc::campaign::Report {
    let mut o = Options::new(dir);
    o.threads = Some(threads);
    o.shard = shard;
    o.resume = true;
    run_campaign(spec, &o, &Bernoulli { p }).unwrap_or_else(|e| panic!("{e}"))
}

/// Rows of the result (run_id < n), as cells.
fn result_rows(dir: &Path, n: u64) -> Vec<Vec<Cell>> {
    let (names, rows) = read_dir_table(dir);
    let id = names.iter().position(|c| c == "run_id").unwrap();
    rows.into_iter()
        .filter(|r| matches!(r[id], Cell::I64(v) if (v as u64) < n))
        .collect()
}

const P: f64 = 0.2;

#[test]
fn stopped_estimate_covers_p_in_at_least_92_percent_of_200_replications() {
    // Target: Wilson half-width 0.04 at p = 0.2, about 0.16 (1.96 / 0.04)^2 = 384 runs, checked
    // every 64 runs.
    let stop = "check_every = 64\nmax_runs = 4096\nevents.brk = { half_width = 0.04 }\n";
    let mut covered = 0;
    let mut stops = Vec::new();
    for rep in 0..200u64 {
        let dir = fresh_dir("stop-coverage");
        let s = stop_spec("stop-coverage", 1000 + rep, stop);
        let r = run_with(&s, &dir, 1, Shard::WHOLE, P);
        let st = r.stop.expect("a stop rule");
        let n = st.stop_at.expect("stopped");
        assert!(st.targets_met, "rep {rep}: stopped at max_runs");
        assert_eq!(n % 64, 0);
        let (lo, hi) = st.achieved[0].interval.unwrap();
        assert!(hi - lo <= 0.08 + 1e-12);
        covered += (lo <= P && P <= hi) as u32;
        stops.push(n);
        // One process, blocks in order: nothing past the stop point was run.
        assert_eq!(run_ids(&dir).len() as u64, n, "rep {rep}");
    }
    let rate = covered as f64 / 200.0;
    let mean_n = stops.iter().sum::<u64>() as f64 / 200.0;
    eprintln!("coverage of the stopped 95 % Wilson interval: {covered}/200 = {rate}; mean stop {mean_n} runs");
    assert!(rate >= 0.92, "coverage {rate}");
}

#[test]
fn stop_point_and_rows_are_the_same_with_threads_and_shards() {
    // A quantile target too: exponential(1)'s 0.9-quantile, ln 10 = 2.303, to 10 % relative.
    let stop = "check_every = 50\nmax_runs = 1500\nevents.brk = { half_width = 0.05 }\n\
                quantiles = [{ field = \"peak_line_tension_n\", q = 0.9, relative_half_width = 0.1 }]\n";
    let s = stop_spec("stop-det", 5, stop);
    let one = fresh_dir("stop-det-1");
    let r1 = run_with(&s, &one, 1, Shard::WHOLE, P);
    let n = r1.stop.as_ref().unwrap().stop_at.unwrap();
    assert!(r1.stop.as_ref().unwrap().targets_met);
    let two = fresh_dir("stop-det-2");
    let r2 = run_with(&s, &two, 2, Shard::WHOLE, P);
    assert_eq!(r2.stop, r1.stop);
    assert_eq!(result_rows(&two, n), result_rows(&one, n));
    assert_eq!(result_rows(&one, n).len() as u64, n);
    // Three shards, one after the other into one directory: the first sees only its own rows
    // (no complete prefix) and runs to max_runs; the last finds the stop point.
    let sh = fresh_dir("stop-det-3");
    let mut last = None;
    for k in 1..=3 {
        last = Some(run_with(&s, &sh, 1, Shard { k, n: 3 }, P));
    }
    assert_eq!(last.unwrap().stop, r1.stop);
    assert_eq!(result_rows(&sh, n), result_rows(&one, n));
    // status and merge keep the result only, whatever ran past it.
    for dir in [&one, &sh] {
        let o = Command::new(BIN)
            .args(["status", dir.to_str().unwrap(), "--json"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(j["runs"], n);
        assert_eq!(j["summary"]["stop"]["stop_at"], n);
        assert_eq!(j["summary"]["rows"], n);
    }
    let o1 = Command::new(BIN)
        .args(["status", one.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    let o3 = Command::new(BIN)
        .args(["status", sh.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    let j1: serde_json::Value = serde_json::from_slice(&o1.stdout).unwrap();
    let j3: serde_json::Value = serde_json::from_slice(&o3.stdout).unwrap();
    assert_eq!(j1["content_sha256"], j3["content_sha256"]);
    assert_eq!(j1["summary"], j3["summary"]);
    // The shards ran past the stop point; merge writes the result only, and its content is the
    // single process's.
    assert!(j3["outside_result_rows"].as_u64().unwrap() > 0);
    // Outside the campaign directory (merge refuses an output inside it).
    let merged = sh.with_file_name("stop-det-3-merged.parquet");
    let o = Command::new(BIN)
        .args([
            "merge",
            sh.to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = Command::new(BIN)
        .args(["status", merged.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    let jm: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(jm["rows"], n);
    assert_eq!(jm["content_sha256"], j1["content_sha256"]);
}

#[test]
fn kill_9_then_resume_gives_the_same_stop_point_and_rows() {
    let base = fresh_dir("stop-kill");
    let text = heavy_spec_text("stop-kill", 1, "random", 16).replace("runs = 1\n", "");
    let text = format!(
        "{text}\n[events]\nstuck = \"status == 'no_exit'\"\n\n[stop]\ncheck_every = 32\nmax_runs = 2048\n\
         events.stuck = {{ half_width = 0.05 }}\n"
    );
    let spec_path = base.join("spec.toml");
    std::fs::write(&spec_path, text).unwrap();
    let run = |out: &Path, delay: &str| {
        Command::new(BIN)
            .args([
                "run",
                spec_path.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--quiet",
                "--threads",
                "2",
                "--resume",
            ])
            .env("AIRDROP_TEST_RUN_DELAY_MS", delay)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let reference = base.join("reference");
    let o = run(&reference, "0").wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let killed = base.join("killed");
    let mut child = run(&killed, "5");
    let t0 = Instant::now();
    while parquet_files(&killed).len() < 3 {
        assert!(t0.elapsed() < Duration::from_secs(120), "no parts appeared");
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before the kill"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    assert_eq!(child.wait().unwrap().signal(), Some(9));
    let o = run(&killed, "0").wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let status = |d: &Path| -> serde_json::Value {
        let o = Command::new(BIN)
            .args(["status", d.to_str().unwrap(), "--json"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let (a, b) = (status(&reference), status(&killed));
    assert!(a["summary"]["stop"]["stop_at"].as_u64().unwrap() > 0);
    assert_eq!(a["summary"]["stop"], b["summary"]["stop"]);
    assert_eq!(a["content_sha256"], b["content_sha256"]);
    // Run again on the stopped directory: nothing to do.
    let o = Command::new(BIN)
        .args([
            "run",
            spec_path.to_str().unwrap(),
            "--out",
            killed.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("already complete"), "{text}");
    assert!(text.contains("stopped at"), "{text}");
}

#[test]
fn stop_needs_a_growable_design_and_no_fixed_run_count() {
    let base = heavy_spec_text("stop-bad", 10, "lhs", 64);
    let stop = "\n[events]\nbrk = \"tension_margin < 0\"\n[stop]\ncheck_every = 5\nmax_runs = 100\nevents.brk = { half_width = 0.1 }\n";
    let e = CampaignSpec::parse(
        &format!("{}{stop}", base.replace("runs = 10\n", "")),
        "t",
        Some(&campaigns_dir()),
    )
    .unwrap_err();
    assert!(e.rule.contains("random") && e.rule.contains("sobol"), "{e}");
    let e = CampaignSpec::parse(
        &format!("{}{stop}", base.replace("\"lhs\"", "\"random\"")),
        "t",
        Some(&campaigns_dir()),
    )
    .unwrap_err();
    assert_eq!(e.path, "campaign.runs");
}

//! `airdrop bench --parallel-only`: the parallel speedup alone, as the median of ABBA quartets.

use std::process::Command;

#[test]
fn parallel_only_reports_each_quartet_and_their_median() {
    let o = Command::new(env!("CARGO_BIN_EXE_airdrop"))
        .args([
            "bench",
            "--quick",
            "--parallel-only",
            "--json",
            "--quartets",
            "3",
        ])
        .output()
        .expect("the binary runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    for k in [
        "cpu",
        "threads",
        "campaign_runs",
        "parallel_work_ratio",
        "parallel_utilization",
    ] {
        assert!(v.get(k).is_some(), "no key {k}: {v}");
    }
    let q: Vec<f64> = v["parallel_speedup_quartets"]
        .as_array()
        .expect("an array of quartet speedups")
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(q.len(), 3);
    let mut s = q.clone();
    s.sort_by(f64::total_cmp);
    assert_eq!(
        v["parallel_speedup"].as_f64(),
        Some(s[1]),
        "median of {q:?}"
    );
    // A speedup, whatever the host's noise, is positive and at most the thread count (with
    // slack for a 48-run campaign's noise: its quarter-second timings have read up to 2.12).
    let threads = v["threads"].as_f64().unwrap();
    for x in q {
        assert!(x > 0.0 && x < 1.25 * threads, "{x}");
    }
}

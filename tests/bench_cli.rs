//! `airdrop bench --parallel-only`: the parallel speedup alone, as the median of ABBA quartets.

use std::process::Command;

/// A JSON array of numbers as f64s.
fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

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
    let q = floats(&v["parallel_speedup_quartets"]);
    assert_eq!(q.len(), 3);
    let mut s = q.clone();
    s.sort_by(f64::total_cmp);
    assert_eq!(
        v["parallel_speedup"].as_f64(),
        Some(s[1]),
        "median of {q:?}"
    );
    // Each quartet's four campaigns are reported, and its speedup is their ABBA ratio.
    let walls = v["parallel_quartet_wall_s"]
        .as_array()
        .expect("campaign times");
    assert_eq!(walls.len(), 3);
    for (w, x) in walls.iter().zip(&q) {
        let w = floats(w);
        assert_eq!(w.len(), 4);
        assert!(w.iter().all(|t| *t > 0.0 && t.is_finite()), "{w:?}");
        // The bench computes the same two sums and quotient from the same doubles; only the
        // JSON round trip (at most 1 ulp per parsed number without serde_json's
        // float_roundtrip) separates them: 5 numbers in, 3 roundings each side, under 8 eps.
        let abba = (w[0] + w[3]) / (w[1] + w[2]);
        assert!((abba - x).abs() <= 8.0 * f64::EPSILON * x, "{abba} vs {x}");
    }
    assert_eq!(v["quick"], serde_json::Value::Bool(true));
}

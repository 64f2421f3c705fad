//! The surrogate's acceptance: on a traction sweep of at least 120 ok runs, the recogniser's test
//! accuracy beats the majority-class baseline by more than two binomial standard errors, and
//! the surrogate's median test Fréchet distance is below 10 % of the median peak |pitch|
//! (criteria derived in src/surrogate/acceptance.rs and docs/surrogate.md).
//!
//! Runs on a synthetic sweep (analytic stand-in, src/surrogate/synthetic.rs, with negative
//! controls that must fail) and on the real shipped traction sweep run by the engine.

use std::path::PathBuf;

use airdrop_mc::surrogate::acceptance::{check_traction_sweep, AcceptanceReport, MIN_RUNS};
use airdrop_mc::surrogate::synthetic::{write_synthetic_campaign, SyntheticOptions};

fn synthetic(name: &str, o: &SyntheticOptions) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "airdrop-surrogate-accept-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    write_synthetic_campaign(&d, o).unwrap();
    d
}

fn report(name: &str, o: &SyntheticOptions) -> AcceptanceReport {
    let d = synthetic(name, o);
    let r = check_traction_sweep(&d, None).unwrap();
    println!("{name}:\n{}", r.to_text());
    let _ = std::fs::remove_dir_all(&d);
    r
}

#[test]
fn recogniser_and_surrogate_pass_on_a_synthetic_traction_sweep() {
    let o = SyntheticOptions::default();
    let r = report("sweep", &o);
    assert!(r.model.rows >= MIN_RUNS, "{} ok runs", r.model.rows);
    assert_eq!(r.model.rows_test, 12);
    assert!(r.recogniser_passes, "{}", r.to_text());
    assert!(r.surrogate_passes, "{}", r.to_text());
    // The default bound is what the docs state: 10 % of the median peak |pitch|.
    let e = &r.evaluation;
    assert_eq!(r.frechet_bound_deg, 0.10 * e.median_peak_pitch_deg);
    // The synthetic runs carry an amplitude jitter of +-5 %, unpredictable from the inputs, so
    // no surrogate can be much better than 0.05 |A| / 2 (the median of |u| is 1/2) at the
    // median; a result far below that floor would mean the test set leaked into training.
    let floor = 0.25 * o.amplitude_jitter * e.median_peak_pitch_deg;
    assert!(
        e.test.frechet_median_deg > floor,
        "median {} below the irreducible floor {floor}",
        e.test.frechet_median_deg
    );
}

#[test]
fn the_recogniser_check_fails_when_pitch_carries_no_traction_ratio() {
    // Negative control: the same sweep with the pitch computed as for K = 2 in every run. The
    // recogniser cannot beat the baseline by the margin, so the check must say FAIL; the
    // surrogate still fits (its target no longer depends on K at all).
    let o = SyntheticOptions {
        pitch_depends_on_k: false,
        ..SyntheticOptions::default()
    };
    let r = report("no-k", &o);
    assert!(!r.recogniser_passes, "{}", r.to_text());
}

#[test]
fn the_surrogate_check_fails_when_the_histories_are_unpredictable() {
    // Negative control: a +-60 % amplitude jitter. The irreducible median Fréchet distance is
    // then about 0.6 / 2 = 30 % of the peak, three times the 10 % bound.
    let o = SyntheticOptions {
        amplitude_jitter: 0.6,
        ..SyntheticOptions::default()
    };
    let r = report("jitter", &o);
    assert!(!r.surrogate_passes, "{}", r.to_text());
}

/// The real thing: the shipped traction sweep (campaigns/traction-sweep.toml, a grid of 130 runs
/// over K from 0.1 to 4.0 with the pitch history kept) is run by the engine, and the recogniser
/// and surrogate trained on it must pass the same criteria. A few seconds of campaign and of
/// training. `AIRDROP_SURROGATE_DIR=DIR` points it at an existing campaign directory instead.
#[test]
fn real_traction_sweep() {
    let dir = match std::env::var("AIRDROP_SURROGATE_DIR") {
        Ok(d) => PathBuf::from(d),
        Err(_) => {
            let d = std::env::temp_dir().join(format!(
                "airdrop-surrogate-real-sweep-{}",
                std::process::id()
            ));
            let _ = std::fs::remove_dir_all(&d);
            let spec = concat!(env!("CARGO_MANIFEST_DIR"), "/campaigns/traction-sweep.toml");
            let o = std::process::Command::new(env!("CARGO_BIN_EXE_airdrop"))
                .args(["run", spec, "--out", d.to_str().unwrap(), "--quiet"])
                .output()
                .unwrap();
            assert!(
                o.status.success(),
                "traction sweep: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            d
        }
    };
    let bound = std::env::var("AIRDROP_SURROGATE_FRECHET_BOUND_DEG")
        .ok()
        .map(|s| s.parse::<f64>().expect("a number of degrees"));
    let r = check_traction_sweep(&dir, bound).unwrap();
    println!("{}", r.to_text());
    assert!(r.recogniser_passes && r.surrogate_passes, "{}", r.to_text());
    if std::env::var("AIRDROP_SURROGATE_DIR").is_err() {
        let _ = std::fs::remove_dir_all(&dir);
    }
}

//! Subset simulation on the physics, against crude Monte Carlo where crude Monte Carlo is
//! affordable: the shipped campaigns/heavy-cargo-strike.toml with its limit moved to a clearance
//! threshold whose probability is about 1e-2 (`danger_clearance_m < 0.45`; the strike itself
//! is far rarer). The two 95 % intervals (subset: lognormal from its CoV; crude: Wilson) must
//! overlap.

mod campaign_common;

use airdrop_mc::campaign::stats::{wilson, Z95};
use airdrop_mc::campaign::{run_campaign, CampaignSpec, Options, Physics};
use airdrop_mc::rare::campaign::RareResult;
use campaign_common::{campaigns_dir, fresh_dir};

const THRESHOLD: &str = "danger_clearance_m < 0.45";

fn shipped() -> String {
    std::fs::read_to_string(campaigns_dir().join("heavy-cargo-strike.toml")).unwrap()
}

fn parse(text: &str) -> CampaignSpec {
    CampaignSpec::parse(text, "heavy-cargo-strike (test)", Some(&campaigns_dir()))
        .unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn subset_and_crude_monte_carlo_agree_at_a_threshold_crude_monte_carlo_reaches() {
    let text = shipped();
    assert!(text.contains("limit = \"danger_clearance_m < 0\""));
    let subset_text = text
        .replace(
            "limit = \"danger_clearance_m < 0\"",
            &format!("limit = \"{THRESHOLD}\""),
        )
        .replace("runs_per_level = 1000", "runs_per_level = 500");
    let subset = parse(&subset_text);
    let dir = fresh_dir("rare-physics");
    let r = run_campaign(&subset, &Options::new(dir.join("subset")), &Physics).unwrap();
    let Some(RareResult::Subset { outcome, .. }) = r.rare else {
        panic!("no subset result")
    };
    let (lo1, hi1) = outcome.estimate.interval.unwrap();

    // Crude Monte Carlo: the same inputs, random sampling, the threshold as an event.
    let start = text.find("[subset]").unwrap();
    let end = start + text[start..].find("[output]").unwrap();
    let crude_text = format!("{}{}", &text[..start], &text[end..])
        .replace("sampler = \"subset\"", "sampler = \"random\"\nruns = 2000")
        .replace("[events]", &format!("[events]\nnear = \"{THRESHOLD}\""));
    let crude = parse(&crude_text);
    let c = run_campaign(&crude, &Options::new(dir.join("crude")), &Physics).unwrap();
    let (_, near) = c
        .stats
        .events
        .iter()
        .find(|(n, _)| n == "event_near")
        .unwrap();
    let (lo2, hi2) = wilson(near.hits, near.known, Z95).unwrap();
    eprintln!(
        "P({THRESHOLD}): subset {:.4e} [{lo1:.3e}, {hi1:.3e}] in {} runs; crude {:.4e} [{lo2:.3e}, {hi2:.3e}] ({} of {})",
        outcome.estimate.probability,
        outcome.runs,
        near.hits as f64 / near.known as f64,
        near.hits,
        near.known
    );
    assert!(outcome.converged);
    assert!(lo1 <= hi2 && lo2 <= hi1, "the intervals do not overlap");
    // The estimate is in the range this test is for.
    assert!((1e-3..0.05).contains(&outcome.estimate.probability));
}

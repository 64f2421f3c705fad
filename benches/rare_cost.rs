//! The cost of a rare-event estimate on the physics: subset simulation of
//! P(danger_clearance_m < 0.134) under campaigns/heavy-cargo-strike.toml's dispersion (about
//! 1e-5: the fifth intermediate threshold of its strike run), with N = 1600 runs per level, the
//! N that Au and Beck's CoV of that run's first five levels puts at a CoV of 0.3. Prints the
//! estimate, its CoV, the runs and the CPU seconds, and what crude Monte Carlo needs for the same
//! CoV: n = (1 - P) / (P CoV^2) runs at the measured CPU seconds per run.
//!
//! `cargo bench --bench rare_cost` (about a minute of CPU; docs/rare-events.md quotes it).

use std::path::PathBuf;
use std::time::Instant;

use airdrop_mc::campaign::{run_campaign, CampaignSpec, Options, Physics};
use airdrop_mc::rare::campaign::RareResult;

fn cpu_seconds() -> f64 {
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: getrusage fills the struct it is given.
    unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) };
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}

fn main() {
    let campaigns = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("campaigns");
    let text = std::fs::read_to_string(campaigns.join("heavy-cargo-strike.toml"))
        .unwrap()
        .replace(
            "limit = \"danger_clearance_m < 0\"",
            "limit = \"danger_clearance_m < 0.134\"",
        )
        .replace("runs_per_level = 1000", "runs_per_level = 1600");
    let spec = CampaignSpec::parse(&text, "rare_cost", Some(&campaigns)).unwrap();
    let dir = std::env::temp_dir().join(format!("airdrop-rare-cost-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (c0, t0) = (cpu_seconds(), Instant::now());
    let r = run_campaign(&spec, &Options::new(&dir), &Physics).unwrap();
    let (cpu, wall) = (cpu_seconds() - c0, t0.elapsed().as_secs_f64());
    let _ = std::fs::remove_dir_all(&dir);
    let Some(RareResult::Subset { outcome, .. }) = r.rare else {
        panic!("no subset result")
    };
    let p = outcome.estimate.probability;
    let cov = outcome.estimate.cov.unwrap_or(f64::NAN);
    let per_run = cpu / outcome.runs as f64;
    let crude_runs = (1.0 - p) / (p * 0.3 * 0.3);
    println!(
        "subset simulation: P = {p:.3e}, CoV {cov:.3}, {} runs in {} levels, {cpu:.1} s CPU ({wall:.1} s wall, {:.2} ms CPU per run)",
        outcome.runs,
        outcome.levels.len(),
        per_run * 1e3
    );
    println!(
        "crude Monte Carlo for CoV 0.3 at this P: {crude_runs:.3e} runs, {:.0} s CPU ({:.0}x the runs)",
        crude_runs * per_run,
        crude_runs / outcome.runs as f64
    );
}

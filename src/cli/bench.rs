//! `airdrop bench`: throughput figures (line model ns per node-step, runs per second per core,
//! parallel speedup, writer share) and, with `--check`, the CI gross-regression test against a
//! committed baseline. See docs/performance.md.

use std::path::PathBuf;

use clap::Args;

use crate::bench::{cpu_model, measure, measure_parallel, regressions, Effort};
use crate::campaign::Physics;
use crate::error::Error;
use crate::error::InputError;

/// A figure this many times slower than the baseline (in reference units) fails `--check`:
/// a gross regression only, since the shared machine's noise reaches tens of percent.
pub const REGRESSION_FACTOR: f64 = 2.0;

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// The short form run in CI (well under a minute): 50 segments only, fewer repeats.
    #[arg(long)]
    pub quick: bool,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Fail (exit 1) if a figure is over 2x slower than in this baseline (a saved --json output),
    /// both measured as a ratio to the reference computation of their own run.
    #[arg(long, value_name = "BASELINE.json")]
    pub check: Option<PathBuf>,
    /// ABBA quartets (1 thread, all, all, 1) of the campaign behind the parallel speedup, which
    /// is their median (default 3; 1 with --quick). More quartets narrow the host's noise.
    /// (Not with --check: the baseline's campaign figure is the minimum over the quick form's
    /// two 1-thread campaigns, and more campaigns would make the check more lenient.)
    #[arg(long, value_name = "N", conflicts_with = "check")]
    pub quartets: Option<usize>,
    /// Measure the parallel speedup only (the 2,000-run campaigns; 48 runs with --quick).
    #[arg(long, conflicts_with = "check")]
    pub parallel_only: bool,
}

pub fn bench(a: &BenchArgs) -> Result<(), Error> {
    // Read the baseline first: a bad file is refused before minutes of measuring.
    let baseline = match &a.check {
        None => None,
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| {
                InputError::new("--check", p.display(), format!("cannot be read: {e}"))
            })?;
            let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
                InputError::new("--check", p.display(), format!("is not JSON: {e}"))
            })?;
            Some(v)
        }
    };
    if a.quartets == Some(0) {
        return Err(InputError::new("--quartets", 0, "must be at least 1").into());
    }
    let effort = Effort {
        quick: a.quick,
        quartets: a.quartets,
    };
    if a.parallel_only {
        let report = measure_parallel(
            effort.parallel_campaign_runs(),
            effort.parallel_quartets(),
            &Physics,
        )?;
        if a.json {
            let mut v = report.to_json();
            v["cpu"] = cpu_model().into();
            v["quick"] = a.quick.into();
            v["threads"] = report.threads.into();
            println!("{v}");
        } else {
            println!(
                "machine: {} ({} hardware threads)",
                cpu_model(),
                report.threads
            );
            print!("{}", report.to_text());
        }
        return Ok(());
    }
    let report = measure(effort)?;
    if a.json {
        println!("{}", report.to_json());
    } else {
        print!("{}", report.to_text());
    }
    if let (Some(b), Some(p)) = (&baseline, &a.check) {
        let bad = regressions(&report, b, REGRESSION_FACTOR)
            .map_err(|rule| InputError::new("--check", p.display(), rule))?;
        if !bad.is_empty() {
            return Err(Error::Check(format!(
                "performance regression against {}:\n  {}",
                p.display(),
                bad.join("\n  ")
            )));
        }
        eprintln!("bench check: no figure over {REGRESSION_FACTOR}x the baseline");
    }
    Ok(())
}

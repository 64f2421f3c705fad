//! The parallel speedup of the built-in campaign: ABBA quartets of campaigns on one thread and
//! on all, and the medians over quartets that the figures are.

use crate::campaign::Engine;
use crate::error::Error;

use super::machine::hardware_threads;
use super::workloads::campaign_times;

/// One ABBA quartet of campaigns: 1 thread, all threads, all threads, 1 thread, back to back.
/// The host's speed drifts by up to 1.5x within a minute (docs/performance.md); in this order a
/// drift that is linear over the quartet slows both kinds alike, so their ratio keeps it out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quartet {
    /// Wall seconds of the two 1-thread campaigns and of the two all-thread ones.
    pub one_s: [f64; 2],
    pub all_s: [f64; 2],
    /// Process CPU seconds of the same campaigns.
    pub one_cpu_s: [f64; 2],
    pub all_cpu_s: [f64; 2],
}

impl Quartet {
    /// 1-thread wall time over all-thread wall time, both summed over the quartet.
    pub fn speedup(&self) -> f64 {
        (self.one_s[0] + self.one_s[1]) / (self.all_s[0] + self.all_s[1])
    }
    /// CPU per run alone over CPU per run with every core busy (below 1: runs cost more while
    /// both cores were busy; the host's part of the speedup).
    pub fn work_ratio(&self) -> f64 {
        (self.one_cpu_s[0] + self.one_cpu_s[1]) / (self.all_cpu_s[0] + self.all_cpu_s[1])
    }
    /// The all-thread campaigns' CPU over wall time x threads (below 1: a core had nothing of
    /// ours to run; the runner's part). speedup = threads x work ratio x utilization exactly
    /// when the 1-thread campaigns' CPU equals their wall time.
    pub fn utilization(&self, threads: usize) -> f64 {
        (self.all_cpu_s[0] + self.all_cpu_s[1]) / ((self.all_s[0] + self.all_s[1]) * threads as f64)
    }
}

/// The median of `v` (the mean of the middle two for an even count; NaN if empty).
pub fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    match s.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => s[n / 2],
        n => 0.5 * (s[n / 2 - 1] + s[n / 2]),
    }
}

/// The parallel speedup of the built-in heavy-cargo campaign: all threads over one.
#[derive(Clone, Debug)]
pub struct ParallelReport {
    pub threads: usize,
    pub campaign_runs: u64,
    pub quartets: Vec<Quartet>,
}

impl ParallelReport {
    /// The median over quartets of `f`.
    fn median_of(&self, f: impl Fn(&Quartet) -> f64) -> f64 {
        median(&self.quartets.iter().map(f).collect::<Vec<_>>())
    }
    /// The smallest of the campaign figures `f` picks from each quartet (NaN if none).
    fn least_of(&self, f: impl Fn(&Quartet) -> [f64; 2]) -> f64 {
        self.quartets.iter().flat_map(f).fold(f64::NAN, f64::min)
    }
    /// The median over quartets of each quartet's speedup: a median narrows as quartets are
    /// added, where a ratio of two minima does not (docs/performance.md).
    pub fn speedup(&self) -> f64 {
        self.median_of(Quartet::speedup)
    }
    pub fn work_ratio(&self) -> f64 {
        self.median_of(Quartet::work_ratio)
    }
    pub fn utilization(&self) -> f64 {
        self.median_of(|q| q.utilization(self.threads))
    }
    /// The fastest campaign of each kind (for runs per second; CPU seconds likewise).
    pub fn best_one_s(&self) -> f64 {
        self.least_of(|q| q.one_s)
    }
    pub fn best_all_s(&self) -> f64 {
        self.least_of(|q| q.all_s)
    }
    pub fn best_one_cpu_s(&self) -> f64 {
        self.least_of(|q| q.one_cpu_s)
    }

    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "campaign_runs": self.campaign_runs,
            "campaign_runs_per_s_1thread": self.campaign_runs as f64 / self.best_one_s(),
            "campaign_runs_per_s_all": self.campaign_runs as f64 / self.best_all_s(),
            "parallel_speedup": self.speedup(),
            "parallel_speedup_quartets": self.quartets.iter().map(Quartet::speedup).collect::<Vec<_>>(),
            // Wall seconds of each quartet's campaigns in the order run (1, all, all, 1 threads),
            // so that other estimators can be computed from the same campaigns.
            "parallel_quartet_wall_s": self
                .quartets
                .iter()
                .map(|q| [q.one_s[0], q.all_s[0], q.all_s[1], q.one_s[1]])
                .collect::<Vec<_>>(),
            "parallel_work_ratio": self.work_ratio(),
            "parallel_utilization": self.utilization(),
        })
    }

    pub fn to_text(&self) -> String {
        let q: Vec<String> = self
            .quartets
            .iter()
            .map(|q| format!("{:.2}", q.speedup()))
            .collect();
        format!(
            "campaign heavy-cargo-dispersion, {} runs: {:.1} runs/s on 1 thread, {:.1} on {} \
             (fastest of each): parallel speedup {:.2} (median of {} ABBA quartets: {})\n  \
             work ratio {:.3} (CPU per run alone over CPU per run with every core busy, the \
             host's part); utilization {:.3} of the {} cores' time (the runner's part)\n",
            self.campaign_runs,
            self.campaign_runs as f64 / self.best_one_s(),
            self.campaign_runs as f64 / self.best_all_s(),
            self.threads,
            self.speedup(),
            self.quartets.len(),
            q.join(", "),
            self.work_ratio(),
            self.utilization(),
            self.threads,
        )
    }
}

/// The parallel measurement alone: `quartets` ABBA quartets of `runs`-run campaigns.
pub fn measure_parallel(
    runs: u64,
    quartets: usize,
    engine: &dyn Engine,
) -> Result<ParallelReport, Error> {
    let threads = hardware_threads();
    Ok(ParallelReport {
        threads,
        campaign_runs: runs,
        quartets: abba_quartets(quartets, threads, |t| campaign_times(runs, t, engine))?,
    })
}

/// `n` (at least 1) ABBA quartets, each timed campaign being `campaign(threads)` -> (wall,
/// CPU) seconds: 1 thread, `all` threads, `all` threads, 1 thread.
pub fn abba_quartets<E>(
    n: usize,
    all: usize,
    mut campaign: impl FnMut(usize) -> Result<(f64, f64), E>,
) -> Result<Vec<Quartet>, E> {
    let mut out = Vec::with_capacity(n.max(1));
    for _ in 0..n.max(1) {
        let (o0, oc0) = campaign(1)?;
        let (a0, ac0) = campaign(all)?;
        let (a1, ac1) = campaign(all)?;
        let (o1, oc1) = campaign(1)?;
        out.push(Quartet {
            one_s: [o0, o1],
            all_s: [a0, a1],
            one_cpu_s: [oc0, oc1],
            all_cpu_s: [ac0, ac1],
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ABBA order cancels a host that slows linearly over time. A fake clock: the k-th
    /// campaign (k = 0, 1, 2, ... across quartets) takes its work times the slowness 1 + c k,
    /// the 1-thread work being exactly twice the 2-thread work. Each quartet then reads 2 up
    /// to rounding (its 1-thread campaigns sit at k and k + 3, its 2-thread ones at k + 1 and
    /// k + 2); any other order of the four (1, 2, 1, 2, say) reads the drift.
    #[test]
    fn abba_quartets_cancel_linear_drift() {
        let mut k = 0.0;
        let qs = abba_quartets::<()>(3, 2, |threads| {
            let work = if threads == 1 { 10.0 } else { 5.0 };
            let t = work * (1.0 + 0.1 * k);
            k += 1.0;
            Ok((t, t * threads as f64))
        })
        .unwrap();
        assert_eq!(qs.len(), 3);
        for q in &qs {
            assert!((q.speedup() - 2.0).abs() < 1e-12, "{}", q.speedup());
            assert!((q.work_ratio() - 1.0).abs() < 1e-12);
            assert!((q.utilization(2) - 1.0).abs() < 1e-12);
        }
        // The first quartet's campaigns came first: 1 thread at k = 0, then 2 threads at 1.
        assert_eq!(qs[0].one_s[0], 10.0);
        assert_eq!(qs[0].all_s[0], 5.0 * 1.1);
        // A failing campaign stops the measurement.
        assert!(abba_quartets(2, 2, |_| Err::<(f64, f64), _>("x")).is_err());
    }

    /// The fastest campaign of each kind is picked across quartets and positions; the work
    /// ratio and utilization are medians like the speedup.
    #[test]
    fn fastest_campaigns_and_medians_across_quartets() {
        let q = |one: [f64; 2], all: [f64; 2]| Quartet {
            one_s: one,
            all_s: all,
            one_cpu_s: one,
            all_cpu_s: [2.0 * all[0], 2.0 * all[1]],
        };
        let r = ParallelReport {
            threads: 2,
            campaign_runs: 10,
            quartets: vec![q([12.0, 11.0], [6.0, 7.0]), q([13.0, 10.0], [5.5, 6.5])],
        };
        assert_eq!(r.best_one_s(), 10.0);
        assert_eq!(r.best_all_s(), 5.5);
        assert_eq!(r.best_one_cpu_s(), 10.0);
        // Speedups 23/13 and 23/12: the median of two is their mean.
        assert!((r.speedup() - 0.5 * (23.0 / 13.0 + 23.0 / 12.0)).abs() < 1e-15);
        assert_eq!(r.utilization(), 1.0);
        let empty = ParallelReport {
            quartets: Vec::new(),
            ..r
        };
        assert!(empty.best_one_s().is_nan() && empty.speedup().is_nan());
    }

    #[test]
    fn median_of_odd_even_and_empty() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(&[]).is_nan());
    }
}

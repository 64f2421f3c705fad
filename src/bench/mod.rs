//! Throughput measurements behind `airdrop bench` and the CI regression check.
//!
//! Single-thread costs are measured on the thread's CPU clock (CLOCK_THREAD_CPUTIME_ID where
//! available), not wall time: on the shared machine a 10 ms run is preempted by other jobs, and
//! wall-time minima of long measurements read 3x slower at load 8 while a short reference did
//! not. Every timing is the minimum over repeats. Every time-like figure is also expressed as a ratio to a fixed
//! reference computation timed in the same process, so that the committed baseline can be
//! compared across a noisy or different machine: a regression is a ratio that grew.
//!
//! - [`clock`]: thread and process CPU time, the minimum over repeats, the reference computation;
//! - [`workloads`]: what is timed (the line step, a run of each reference scenario, a campaign,
//!   the Parquet writer);
//! - [`dispersion`]: the default campaign's own draws and the split of their time into parts;
//! - [`parallel`]: the parallel speedup from ABBA quartets of campaigns, medians over quartets;
//! - [`machine`]: the CPU model, hardware threads and peak memory a figure is reported with;
//! - [`report`]: [`measure`] of everything, its text and JSON, and the baseline check.
pub mod clock;
pub mod dispersion;
pub mod machine;
pub mod parallel;
pub mod report;
pub mod workloads;

pub use clock::{process_cpu_s, reference_kernel, reference_s, thread_cpu_time};
pub use dispersion::DispersionCost;
pub use machine::{cpu_model, hardware_threads, peak_rss_kb};
pub use parallel::{abba_quartets, measure_parallel, median, ParallelReport, Quartet};
pub use report::{measure, regressions, BenchReport};
pub use workloads::{
    campaign_s, campaign_times, deployed_chain, ns_per_node_step, reference_scenarios,
    scenario_cost, FixedEngine, ScenarioCost,
};

/// How much to measure: `quick` is the CI form (well under a minute).
#[derive(Clone, Copy, Debug)]
pub struct Effort {
    pub quick: bool,
    /// ABBA quartets of campaigns behind the parallel speedup (None: 1 quick, 3 full).
    pub quartets: Option<usize>,
}

impl Effort {
    pub(crate) fn repeats(self, quick: usize, full: usize) -> usize {
        if self.quick {
            quick
        } else {
            full
        }
    }
    /// The campaign size of the parallel measurement: 2,000 runs (quick: 48,
    /// a quarter of a second: host noise, kept only so that the CI form exercises the path).
    pub fn parallel_campaign_runs(self) -> u64 {
        if self.quick {
            48
        } else {
            2000
        }
    }
    /// ABBA quartets behind the parallel speedup.
    pub fn parallel_quartets(self) -> usize {
        self.quartets.unwrap_or(self.repeats(1, 3))
    }
}

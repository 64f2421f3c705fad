//! What is timed: the line model's step from a deployed chain, one run of each reference
//! scenario, a whole campaign (with the physics, or with a fixed summary that leaves only the
//! sampling, the channel and the writer), and the Parquet writer alone.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use crate::campaign::{run_campaign, CampaignSpec, Engine, Options};
use crate::error::{Error, Result};
use crate::model::line::chain::Kernel;
use crate::model::line::{LineModel, LineWorkspace, Progress};
use crate::model::wind::WindField;
use crate::model::{extraction, EnvModel, Model};
use crate::run::{self, Workspace};
use crate::scenario::Scenario;
use crate::summary::Summary;

use super::clock::{min_time, process_cpu_s, thread_cpu_time};
use super::Effort;

/// A missile chain of `n_seg` segments (lines and canopy in the scenario's 40 : 29 proportion)
/// just after line stretch: every node out, snatch under way. As in `benches/line_step.rs`.
pub fn deployed_chain(n_seg: u32) -> LineWorkspace {
    let mut s = Scenario::missile_line_sail();
    let line = ((n_seg as f64) * 40.0 / 69.0).round().max(1.0) as u32;
    s.line.segments = line;
    s.canopy.segments = n_seg - line;
    s.solver.reduce_line_dt = true;
    let env = EnvModel::build(&s).expect("missile scenario builds");
    let m = LineModel::build(&s, &env).expect("missile line model builds");
    let mut ws = LineWorkspace::default();
    ws.begin(&m, &env, &WindField::calm(), None)
        .expect("missile chain starts");
    while !ws.is_stretched() {
        assert_eq!(ws.step(None), Progress::Running);
    }
    ws
}

/// Nanoseconds per node per RK4 step of the line model at `n_seg` segments with `kernel` (NaN
/// if the CPU does not run it): the best chunk of 500 steps (0.1 s of flight) from the
/// stretched state, restored between chunks.
pub fn ns_per_node_step(n_seg: u32, kernel: Kernel, e: Effort) -> f64 {
    const CHUNK: usize = 500;
    let mut start = deployed_chain(n_seg);
    if !start.set_kernel(kernel) {
        return f64::NAN;
    }
    let mut ws = start.clone();
    let mut best = Duration::MAX;
    for _ in 0..e.repeats(10, 60) {
        ws.clone_from(&start);
        let t0 = thread_cpu_time();
        for _ in 0..CHUNK {
            std::hint::black_box(ws.step(None));
        }
        best = best.min(thread_cpu_time().saturating_sub(t0));
    }
    best.as_secs_f64() * 1e9 / (CHUNK as f64 * start.node_count() as f64)
}

/// Per-run costs of one reference scenario on one core.
#[derive(Clone, Debug)]
pub struct ScenarioCost {
    pub name: &'static str,
    /// Seconds per run, both phases (best pass over a fixed set of seeds, divided by its size).
    pub run_s: f64,
    /// Seconds of phase 1 alone per run (None for a free deployment).
    pub phase1_s: Option<f64>,
}

impl ScenarioCost {
    pub fn runs_per_s(&self) -> f64 {
        1.0 / self.run_s
    }
    /// Phase 1 over phase 2 (phase 2 = whole run minus phase 1).
    pub fn phase1_over_phase2(&self) -> Option<f64> {
        self.phase1_s.map(|p1| p1 / (self.run_s - p1))
    }
}

/// The reference scenarios: heavy cargo (extraction then deployment) and the missile line sail.
pub fn reference_scenarios() -> [(&'static str, Scenario); 2] {
    [
        ("heavy-cargo", Scenario::heavy_cargo()),
        ("missile-line-sail", Scenario::missile_line_sail()),
    ]
}

/// Cost of one run of `s`: seeds 0..n (the wind differs per seed), best of several passes.
pub fn scenario_cost(name: &'static str, s: &Scenario, e: Effort) -> ScenarioCost {
    let model = Model::build(s).expect("reference scenario builds");
    let seeds = e.repeats(4, 16) as u64;
    // Minimum over passes: a pass hit by another job's burst is discarded (quick runs saw a
    // 2x spread between single passes under load 7 on 2 cores).
    let passes = e.repeats(5, 5);
    let mut ws = Workspace::default();
    // Warm the workspace buffers (the first run sizes them).
    std::hint::black_box(run::run(&model, 0, &mut ws, None));
    // The whole runs and phase 1 alone alternate pass by pass, so that both minima come from
    // the same stretches of the host's speed (phase 2's vector code and phase 1's scalar code
    // do not slow alike when another tenant shares the core).
    let (mut all, mut phase1) = (Duration::MAX, Duration::MAX);
    for _ in 0..passes {
        all = all.min(min_time(1, || {
            for seed in 0..seeds {
                std::hint::black_box(run::run(&model, seed, &mut ws, None));
            }
        }));
        if let Some(ex) = model.extraction.as_ref() {
            phase1 = phase1.min(min_time(1, || {
                for seed in 0..seeds {
                    let wind = model.env.wind_field(seed);
                    std::hint::black_box(extraction::simulate(ex, &wind, &mut ws.extraction, None));
                }
            }));
        }
    }
    let phase1_s = model
        .extraction
        .as_ref()
        .map(|_| phase1.as_secs_f64() / seeds as f64);
    ScenarioCost {
        name,
        run_s: all.as_secs_f64() / seeds as f64,
        phase1_s,
    }
}

/// A temporary campaign directory, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        let p = std::env::temp_dir().join(format!(
            "airdrop-bench-{}-{tag}-{nanos}",
            std::process::id()
        ));
        TempDir(p)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
/// (wall, process CPU) seconds of a campaign: see [`campaign_s`].
pub fn campaign_times(runs: u64, threads: usize, engine: &dyn Engine) -> Result<(f64, f64)> {
    let c0 = process_cpu_s();
    let w = campaign_s(runs, threads, engine)?;
    Ok((w, process_cpu_s() - c0))
}

/// Wall seconds of the built-in heavy-cargo campaign with `runs` runs on `threads` threads,
/// end to end (sampling, both phases, Parquet parts and manifest written).
pub fn campaign_s(runs: u64, threads: usize, engine: &dyn Engine) -> Result<f64> {
    let mut spec = CampaignSpec::builtin()?;
    spec.runs = runs;
    let dir = TempDir::new(&format!("{runs}x{threads}"));
    let mut opts = Options::new(&dir.0);
    opts.threads = Some(threads);
    let t0 = Instant::now();
    run_campaign(&spec, &opts, engine)?;
    Ok(t0.elapsed().as_secs_f64())
}

/// An engine that returns a fixed, fully filled summary at no cost: a campaign with it measures
/// everything but the physics (sampling, scenario build from the draw, channel, Parquet writer).
pub struct FixedEngine(pub Summary);

impl Engine for FixedEngine {
    fn evaluate(&self, _scenario: &Scenario, _seed: u64, _ws: &mut Workspace) -> Summary {
        self.0.clone()
    }
}
/// Thread CPU seconds per row of writing Parquet parts of the built-in campaign's rows
/// (`rows_per_part` rows of `row`'s summary per part, best of a few parts): the writer alone.
pub(super) fn parquet_s_per_row(row: &Summary, e: Effort) -> Result<f64> {
    use crate::campaign::{output, Kind, Row, Shard};
    let spec = CampaignSpec::builtin()?;
    let n = spec.output.rows_per_part;
    let dir = TempDir::new("parquet-writer");
    std::fs::create_dir_all(&dir.0).map_err(|e| Error::io("cannot create", &dir.0, e))?;
    let mut rows: Vec<Row> = (0..n)
        .map(|id| Row {
            run_id: id,
            seed: id,
            inputs: vec![0.5; spec.dims.len()],
            summary: row.clone(),
            pitch_history_deg: Vec::new(),
            rare: None,
        })
        .collect();
    let mut best = Duration::MAX;
    for _ in 0..e.repeats(5, 20) {
        let t0 = thread_cpu_time();
        output::write_part(&dir.0, &spec, Kind::Runs, Shard::WHOLE, &mut rows)
            .map_err(|e| Error::io("writing a part in", &dir.0, e))?;
        best = best.min(thread_cpu_time().saturating_sub(t0));
    }
    Ok(best.as_secs_f64() / n as f64)
}

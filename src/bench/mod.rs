//! Throughput measurements behind `airdrop bench` and the CI regression check.
//!
//! Single-thread costs are measured on the thread's CPU clock (CLOCK_THREAD_CPUTIME_ID where
//! available), not wall time: on the shared machine a 10 ms run is preempted by other jobs, and
//! wall-time minima of long measurements read 3x slower at load 8 while a short reference did
//! not. Every timing is the minimum over repeats. Every time-like figure is also expressed as a ratio to a fixed
//! reference computation timed in the same process, so that the committed baseline can be
//! compared across a noisy or different machine: a regression is a ratio that grew.

pub mod dispersion;

use std::path::PathBuf;
use std::time::{Duration, Instant};

pub use dispersion::DispersionCost;

use crate::campaign::{run_campaign, CampaignSpec, Engine, Options, Physics};
use crate::model::line::chain::Kernel;
use crate::model::line::{LineModel, LineWorkspace, Progress};
use crate::model::wind::WindField;
use crate::model::{extraction, EnvModel, Model};
use crate::run::{self, Workspace};
use crate::scenario::Scenario;
use crate::summary::Summary;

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

/// The fixed reference computation: a scalar loop of the same kind of work as the line model
/// (square root, division, multiply-add over a small array), 2^16 element-updates. Its time
/// tracks the machine's speed and current load; the figures are divided by it.
pub fn reference_kernel() -> f64 {
    let mut a = [0.0f64; 64];
    for (i, v) in a.iter_mut().enumerate() {
        *v = 1.0 + i as f64 * 0.01;
    }
    let a = std::hint::black_box(a);
    let mut acc = 0.0;
    let mut x = a;
    for _ in 0..1024 {
        for v in x.iter_mut() {
            let r = (*v * *v + 1.0).sqrt();
            *v = 1.0 + (*v - 1.0) * 0.5 + 0.25 / r;
            acc += *v;
        }
        x = std::hint::black_box(x);
    }
    acc
}

/// CPU time consumed so far by the calling thread (wall time where there is no such clock).
pub fn thread_cpu_time() -> Duration {
    #[cfg(unix)]
    {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: clock_gettime writes one timespec through a valid pointer.
        if unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) } == 0 {
            return Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32);
        }
    }
    static START: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
    START.get_or_init(Instant::now).elapsed()
}

/// Minimum thread-CPU time of `f` over `repeats` calls.
pub(crate) fn min_time<F: FnMut()>(repeats: usize, mut f: F) -> Duration {
    let mut best = Duration::MAX;
    for _ in 0..repeats.max(1) {
        let t0 = thread_cpu_time();
        f();
        best = best.min(thread_cpu_time().saturating_sub(t0));
    }
    best
}

/// Seconds of one reference computation (minimum over repeats).
pub fn reference_s(e: Effort) -> f64 {
    min_time(e.repeats(200, 1000), || {
        std::hint::black_box(reference_kernel());
    })
    .as_secs_f64()
}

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

/// CPU seconds used so far by the whole process (all threads).
pub fn process_cpu_s() -> f64 {
    #[cfg(unix)]
    {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: clock_gettime writes one timespec through a valid pointer.
        if unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) } == 0 {
            return ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9;
        }
    }
    f64::NAN
}

/// (wall, process CPU) seconds of a campaign: see [`campaign_s`].
pub fn campaign_times(
    runs: u64,
    threads: usize,
    engine: &dyn Engine,
) -> Result<(f64, f64), crate::campaign::CampaignError> {
    let c0 = process_cpu_s();
    let w = campaign_s(runs, threads, engine)?;
    Ok((w, process_cpu_s() - c0))
}

/// Wall seconds of the built-in heavy-cargo campaign with `runs` runs on `threads` threads,
/// end to end (sampling, both phases, Parquet parts and manifest written).
pub fn campaign_s(
    runs: u64,
    threads: usize,
    engine: &dyn Engine,
) -> Result<f64, crate::campaign::CampaignError> {
    let mut spec = CampaignSpec::builtin().map_err(crate::campaign::CampaignError::Refused)?;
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

/// The machine: CPU model (from /proc/cpuinfo where there is one) and hardware threads.
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

pub fn hardware_threads() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

/// Peak resident set of this process in kB (VmHWM), where /proc exists.
pub fn peak_rss_kb() -> Option<u64> {
    let t = std::fs::read_to_string("/proc/self/status").ok()?;
    let l = t.lines().find(|l| l.starts_with("VmHWM:"))?;
    l.split_whitespace().nth(1)?.parse().ok()
}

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
) -> Result<ParallelReport, crate::campaign::CampaignError> {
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

/// Everything `airdrop bench` reports.
#[derive(Clone, Debug)]
pub struct BenchReport {
    pub cpu: String,
    pub threads: usize,
    pub quick: bool,
    pub reference_s: f64,
    /// (segments, ns per node per RK4 step), with the kernel the CPU gets.
    pub line_ns: Vec<(u32, f64)>,
    /// That kernel, and the generic one's figure at 50 segments (the build's baseline).
    pub kernel: Kernel,
    pub line_ns_generic_50: f64,
    pub scenarios: Vec<ScenarioCost>,
    /// A fixed subset of the default campaign's draws, winds included (None: not measured).
    pub dispersion: Option<DispersionCost>,
    /// The heavy-cargo campaign on 1 thread and on all (ABBA quartets).
    pub parallel: ParallelReport,
    /// Per-row cost of writing Parquet parts over the per-run cost of a campaign run (one
    /// thread of CPU each).
    pub writer_over_run: f64,
    /// Per-row cost of a campaign without physics (sampling, the scenario built from the draw,
    /// the channel, the writer) over the per-run cost of the real one.
    pub overhead_over_run: f64,
}

impl BenchReport {
    pub fn ns_per_node_step_50(&self) -> f64 {
        self.line_ns
            .iter()
            .find(|(n, _)| *n == 50)
            .map(|(_, v)| *v)
            .unwrap_or(f64::NAN)
    }
    pub fn parallel_speedup(&self) -> f64 {
        self.parallel.speedup()
    }

    /// Time-like figures divided by the reference time (dimensionless; larger is slower).
    pub fn normalised(&self) -> Vec<(String, f64)> {
        let r = self.reference_s;
        let mut v = vec![(
            "line_node_step_50".to_string(),
            self.ns_per_node_step_50() * 1e-9 / r,
        )];
        for s in &self.scenarios {
            v.push((format!("run_{}", s.name), s.run_s / r));
        }
        if let Some(d) = &self.dispersion {
            v.push((format!("run_{}", dispersion::NAME), d.run_s / r));
        }
        v.push((
            "campaign_run_1thread".to_string(),
            self.parallel.best_one_cpu_s() / self.parallel.campaign_runs as f64 / r,
        ));
        v
    }

    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::{json, Map, Value};
        let mut rps = Map::new();
        let mut p1 = Map::new();
        for s in &self.scenarios {
            rps.insert(s.name.to_string(), json!(s.runs_per_s()));
            if let Some(f) = s.phase1_over_phase2() {
                p1.insert(s.name.to_string(), json!(f));
            }
        }
        let mut split = Map::new();
        if let Some(d) = &self.dispersion {
            rps.insert(dispersion::NAME.to_string(), json!(d.runs_per_s()));
            for (k, v) in d.split() {
                split.insert(k.to_string(), json!(v));
            }
            split.insert("draws".to_string(), json!(d.draws));
            split.insert("windy_draws".to_string(), json!(d.windy_draws));
        }
        let mut line = Map::new();
        for (n, v) in &self.line_ns {
            line.insert(n.to_string(), json!(v));
        }
        let mut norm = Map::new();
        for (k, v) in self.normalised() {
            norm.insert(k, json!(v));
        }
        let mut out = json!({
            "cpu": self.cpu,
            "threads": self.threads,
            "quick": self.quick,
            "reference_ns": self.reference_s * 1e9,
            "ns_per_node_step": self.ns_per_node_step_50(),
            "kernel": format!("{:?}", self.kernel).to_lowercase(),
            "ns_per_node_step_generic": self.line_ns_generic_50,
            "ns_per_node_step_by_segments": Value::Object(line),
            "runs_per_s_per_core": Value::Object(rps),
            "heavy_cargo_dispersion_split_s": Value::Object(split),
            "phase1_over_phase2": Value::Object(p1),
            "writer_over_run": self.writer_over_run,
            "overhead_over_run": self.overhead_over_run,
            "normalised": Value::Object(norm),
        });
        if let (Some(o), Value::Object(par)) = (out.as_object_mut(), self.parallel.to_json()) {
            o.extend(par);
        }
        out
    }

    pub fn to_text(&self) -> String {
        let mut o = String::new();
        o.push_str(&format!(
            "machine: {} ({} hardware threads){}\n",
            self.cpu,
            self.threads,
            if self.quick { ", quick form" } else { "" }
        ));
        o.push_str(&format!(
            "reference computation: {:.1} us\n",
            self.reference_s * 1e6
        ));
        let kernel = format!("{:?}", self.kernel).to_lowercase();
        for (n, v) in &self.line_ns {
            o.push_str(&format!(
                "line model, {n:>3} segments: {v:6.1} ns per node per RK4 step ({kernel} kernel)\n"
            ));
        }
        if self.kernel != Kernel::Generic {
            o.push_str(&format!(
                "line model,  50 segments: {:6.1} ns per node per RK4 step (generic kernel, bit-identical results)\n",
                self.line_ns_generic_50
            ));
        }
        for s in &self.scenarios {
            o.push_str(&format!(
                "{}: {:.1} runs/s per core ({:.2} ms per run)",
                s.name,
                s.runs_per_s(),
                s.run_s * 1e3
            ));
            if let Some(f) = s.phase1_over_phase2() {
                o.push_str(&format!(", phase 1 = {:.1} % of phase 2", f * 100.0));
            }
            o.push('\n');
        }
        if let Some(d) = &self.dispersion {
            o.push_str(&format!(
                "{} ({} of its draws, {} windy): {:.1} runs/s per core ({:.2} ms per run); split:",
                dispersion::NAME,
                d.draws,
                d.windy_draws,
                d.runs_per_s(),
                d.run_s * 1e3
            ));
            for (k, v) in d.split() {
                o.push_str(&format!(" {} {:.3} ms,", k.replace('_', " "), v * 1e3));
            }
            o.pop();
            o.push('\n');
        }
        o.push_str(&self.parallel.to_text());
        o.push_str(&format!(
            "Parquet writing per row: {:.2} % of a run; everything but the physics (sampling, \
             scenario from the draw, channel, writer): {:.2} %\n",
            self.writer_over_run * 100.0,
            self.overhead_over_run * 100.0
        ));
        o
    }
}

/// Measure everything.
pub fn measure(e: Effort) -> Result<BenchReport, crate::campaign::CampaignError> {
    let threads = hardware_threads();
    let reference = reference_s(e);
    let segs: &[u32] = if e.quick { &[50] } else { &[20, 50, 100, 200] };
    let kernel = Kernel::detect();
    let line_ns = segs
        .iter()
        .map(|&n| (n, ns_per_node_step(n, kernel, e)))
        .collect();
    let line_ns_generic_50 = if kernel == Kernel::Generic {
        f64::NAN
    } else {
        ns_per_node_step(50, Kernel::Generic, e)
    };
    let scenarios = reference_scenarios()
        .iter()
        .map(|(n, s)| scenario_cost(n, s, e))
        .collect();
    let parallel = measure_parallel(e.parallel_campaign_runs(), e.parallel_quartets(), &Physics)?;
    // A real, fully filled row for the writer measurement.
    let model = Model::build(&Scenario::heavy_cargo()).expect("heavy cargo builds");
    let row = run::run(&model, 0, &mut Workspace::default(), None);
    let fixed_runs = if e.quick { 2000 } else { 20000 };
    let fixed = FixedEngine(row);
    let mut writer = f64::MAX;
    for _ in 0..e.repeats(2, 3) {
        writer = writer.min(campaign_times(fixed_runs, 1, &fixed)?.1);
    }
    let run_cpu_s = parallel.best_one_cpu_s() / parallel.campaign_runs as f64;
    let overhead_over_run = (writer / fixed_runs as f64) / run_cpu_s;
    let writer_s_per_row = parquet_s_per_row(&fixed.0, e)?;
    let writer_over_run = writer_s_per_row / run_cpu_s;
    let dispersion = Some(dispersion::dispersion_cost(e, writer_s_per_row));
    Ok(BenchReport {
        cpu: cpu_model(),
        threads,
        quick: e.quick,
        reference_s: reference,
        line_ns,
        kernel,
        line_ns_generic_50,
        scenarios,
        dispersion,
        parallel,
        writer_over_run,
        overhead_over_run,
    })
}

/// Thread CPU seconds per row of writing Parquet parts of the built-in campaign's rows
/// (`rows_per_part` rows of `row`'s summary per part, best of a few parts): the writer alone.
fn parquet_s_per_row(row: &Summary, e: Effort) -> Result<f64, crate::campaign::CampaignError> {
    use crate::campaign::{output, Kind, Row, Shard};
    let spec = CampaignSpec::builtin().map_err(crate::campaign::CampaignError::Refused)?;
    let n = spec.output.rows_per_part;
    let dir = TempDir::new("parquet-writer");
    std::fs::create_dir_all(&dir.0)
        .map_err(|e| crate::campaign::CampaignError::Io(e.to_string()))?;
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
            .map_err(|e| crate::campaign::CampaignError::Io(e.to_string()))?;
        best = best.min(thread_cpu_time().saturating_sub(t0));
    }
    Ok(best.as_secs_f64() / n as f64)
}

/// Compare the normalised figures with a baseline (the `normalised` object of a committed
/// `airdrop bench --json` output). Returns the figures more than `factor` times slower.
pub fn regressions(
    report: &BenchReport,
    baseline: &serde_json::Value,
    factor: f64,
) -> Result<Vec<String>, String> {
    let base = baseline
        .get("normalised")
        .and_then(|v| v.as_object())
        .ok_or("baseline has no \"normalised\" object")?;
    let mut bad = Vec::new();
    for (k, now) in report.normalised() {
        let Some(was) = base.get(&k).and_then(|v| v.as_f64()) else {
            return Err(format!("baseline has no normalised figure {k:?}"));
        };
        if now.is_nan() || now > factor * was {
            bad.push(format!(
                "{k}: {now:.4} reference units, baseline {was:.4} ({:.2}x, limit {factor}x)",
                now / was
            ));
        }
    }
    Ok(bad)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(reference_s: f64, line_ns: f64, run_s: f64) -> BenchReport {
        BenchReport {
            cpu: "test".into(),
            threads: 2,
            quick: true,
            reference_s,
            line_ns: vec![(50, line_ns)],
            kernel: Kernel::Generic,
            line_ns_generic_50: f64::NAN,
            scenarios: vec![ScenarioCost {
                name: "heavy-cargo",
                run_s,
                phase1_s: Some(run_s / 4.0),
            }],
            dispersion: None,
            parallel: ParallelReport {
                threads: 2,
                campaign_runs: 10,
                quartets: vec![Quartet {
                    one_s: [10.0 * run_s; 2],
                    all_s: [5.0 * run_s; 2],
                    one_cpu_s: [10.0 * run_s; 2],
                    all_cpu_s: [10.0 * run_s; 2],
                }],
            },
            writer_over_run: 0.001,
            overhead_over_run: 0.002,
        }
    }

    /// The check compares ratios to the reference: a machine twice as slow everywhere passes,
    /// one figure 2.5x slower at the same reference fails, and names that figure only.
    #[test]
    fn regression_check_is_relative_to_the_reference() {
        let base = report(1e-4, 40.0, 0.01).to_json();
        let slow_machine = report(2e-4, 80.0, 0.02);
        assert_eq!(
            regressions(&slow_machine, &base, 2.0).unwrap(),
            Vec::<String>::new()
        );
        let slow_line = report(1e-4, 100.0, 0.01);
        let bad = regressions(&slow_line, &base, 2.0).unwrap();
        assert_eq!(bad.len(), 1, "{bad:?}");
        assert!(bad[0].starts_with("line_node_step_50"), "{bad:?}");
        // A NaN figure (a broken measurement) is a failure, not a pass.
        let broken = report(1e-4, f64::NAN, 0.01);
        assert_eq!(regressions(&broken, &base, 2.0).unwrap().len(), 1);
        // A baseline missing a figure is refused rather than silently passed.
        let mut partial = base.clone();
        partial["normalised"]
            .as_object_mut()
            .unwrap()
            .remove("run_heavy-cargo");
        assert!(regressions(&slow_machine, &partial, 2.0).is_err());
    }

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

    #[test]
    fn derived_figures() {
        let r = report(1e-4, 40.0, 0.01);
        assert_eq!(r.parallel_speedup(), 2.0);
        assert_eq!(r.scenarios[0].runs_per_s(), 100.0);
        // phase 1 = run/4, so phase 2 = 3 run/4.
        assert!((r.scenarios[0].phase1_over_phase2().unwrap() - 1.0 / 3.0).abs() < 1e-15);
    }
}

//! Running a campaign: rayon workers evaluate runs (each from its own seed, with a thread-local
//! workspace), a writer thread receives finished rows over a bounded channel and writes a part
//! every `rows_per_part` rows. Memory: the channel, one part's rows and a bitset of this shard's
//! done run_ids (one bit per run); no trajectory is kept.
//!
//! Resume reads the run_id column of the parts already in the directory and runs the missing
//! run_ids of this shard; since a run's row depends only on (spec, run_id), the result is the
//! same as an uninterrupted run whatever the thread count, shard split or order.

use std::cell::RefCell;
use std::fs::File;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;

use crate::campaign::checksum;
use crate::campaign::dirlock;
use crate::campaign::output::{
    self, list_dir, manifest_path, read_metadata, read_run_ids, write_manifest, Kind, Manifest,
    ManifestPart, Row, Shard, ENGINE_VERSION, GIT_REVISION,
};
use crate::campaign::spec::CampaignSpec;
use crate::campaign::stats::CampaignStats;
use crate::campaign::stop::{self, DirReader, StopRule, StopState};
use crate::campaign::test_hooks;
use crate::error::InputError;
use crate::model::Model;
use crate::run::{self, RunRecorder, RunStatus, RunTrace, Workspace};
use crate::scenario::Scenario;
use crate::summary::Summary;

/// What evaluates one run. The physics is [`Physics`]; tests substitute synthetic engines to
/// reach paths on demand that the physics reaches only for particular inputs (refusals,
/// divergence, panics).
pub trait Engine: Sync {
    fn evaluate(&self, scenario: &Scenario, seed: u64, ws: &mut Workspace) -> Summary;

    /// [`Engine::evaluate`], also keeping what `rec` asks for (pitch history, trace). An engine
    /// that records nothing leaves `rec` reset (no history, no trace).
    fn evaluate_recorded(
        &self,
        scenario: &Scenario,
        seed: u64,
        ws: &mut Workspace,
        rec: &mut RunRecorder,
    ) -> Summary {
        rec.reset();
        self.evaluate(scenario, seed, ws)
    }
}

/// The engine: `Model::build`, then `run::run` (a refused draw becomes a `failed` row).
pub struct Physics;

impl Engine for Physics {
    fn evaluate(&self, scenario: &Scenario, seed: u64, ws: &mut Workspace) -> Summary {
        evaluate_physics(scenario, seed, ws, None)
    }

    fn evaluate_recorded(
        &self,
        scenario: &Scenario,
        seed: u64,
        ws: &mut Workspace,
        rec: &mut RunRecorder,
    ) -> Summary {
        rec.reset();
        match Model::build(scenario) {
            Ok(model) => run::run_recorded(&model, seed, ws, rec),
            Err(e) => failed_summary(e.to_string()),
        }
    }
}

/// Build and run one scenario, optionally with a trace (rerun uses this too).
pub fn evaluate_physics(
    scenario: &Scenario,
    seed: u64,
    ws: &mut Workspace,
    trace: Option<&mut RunTrace>,
) -> Summary {
    match Model::build(scenario) {
        Ok(model) => run::run(&model, seed, ws, trace),
        Err(e) => failed_summary(e.to_string()),
    }
}

/// A summary with status `failed` and the reason.
pub fn failed_summary(reason: String) -> Summary {
    Summary {
        status: Some(RunStatus::Failed.as_str().to_string()),
        error: Some(reason),
        ..Summary::default()
    }
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".to_string()
    }
}

thread_local! {
    /// One workspace per worker thread, reused across runs.
    static WORKSPACE: RefCell<Workspace> = RefCell::new(Workspace::default());
    /// One recorder per worker thread (pitch history, kept trace), reused across runs.
    static RECORDER: RefCell<RunRecorder> = RefCell::new(RunRecorder::new(None, None));
}

/// Evaluate `engine` on `scenario`, turning a panic into a `failed` row (the campaign goes on).
pub fn evaluate_guarded(engine: &dyn Engine, scenario: &Scenario, seed: u64) -> Summary {
    let mut rec = RunRecorder::new(None, None);
    evaluate_guarded_recorded(engine, scenario, seed, &mut rec)
}

/// [`evaluate_guarded`] keeping what `rec` asks for (reset on a panic).
pub fn evaluate_guarded_recorded(
    engine: &dyn Engine,
    scenario: &Scenario,
    seed: u64,
    rec: &mut RunRecorder,
) -> Summary {
    WORKSPACE.with(|ws| {
        let mut ws = ws.borrow_mut();
        match catch_unwind(AssertUnwindSafe(|| {
            engine.evaluate_recorded(scenario, seed, &mut ws, rec)
        })) {
            Ok(s) => s,
            Err(p) => {
                // The workspace may be half-updated: start the next run from a fresh one.
                *ws = Workspace::default();
                rec.reset();
                failed_summary(format!("internal error (panic): {}", panic_message(&*p)))
            }
        }
    })
}

/// The trace file of one run kept by a campaign.
pub fn trace_path(dir: &Path, run_id: u64) -> PathBuf {
    dir.join(TRACES_DIR).join(format!("run-{run_id}.parquet"))
}

/// Subdirectory of kept traces.
/// Kept traces, `DIR/_traces/run-<id>.parquet`: a leading `_` so that dataset readers opening
/// DIR (pyarrow, Spark, polars) skip them, as they skip the manifests.
pub const TRACES_DIR: &str = "_traces";

/// Write the recorded trace of one run (atomically: a temporary name, then a rename), with the
/// run's scenario in the metadata as `simulate --trace` writes it.
fn write_run_trace(
    dir: &Path,
    spec: &CampaignSpec,
    run_id: u64,
    seed: u64,
    scenario: &Scenario,
    rec: &RunRecorder,
) -> std::io::Result<()> {
    let extra = [
        ("airdrop.run_id".to_string(), run_id.to_string()),
        ("airdrop.spec_hash".to_string(), spec.hash.clone()),
        (
            "airdrop.trace_every_steps".to_string(),
            rec.trace.line.every_steps.to_string(),
        ),
    ];
    crate::output::trace::write_run_trace(
        &trace_path(dir, run_id),
        &rec.trace,
        scenario,
        seed,
        &extra,
    )
}

/// The row of one run: its inputs from the sampler, then the engine (or, for a dry run, only
/// the model builder's verdict).
pub fn evaluate_row(
    spec: &CampaignSpec,
    sampler: &crate::campaign::sampling::Sampler,
    engine: &dyn Engine,
    run_id: u64,
    kind: Kind,
) -> Row {
    evaluate_row_keeping(spec, sampler, engine, run_id, kind, None)
        .expect("no trace is written without a directory")
}

/// [`evaluate_row`], and with `trace_dir` (the campaign directory) and `[output] keep_traces`
/// also the run's trace in `trace_dir/_traces/` (Err: the trace could not be written).
pub fn evaluate_row_keeping(
    spec: &CampaignSpec,
    sampler: &crate::campaign::sampling::Sampler,
    engine: &dyn Engine,
    run_id: u64,
    kind: Kind,
    trace_dir: Option<&Path>,
) -> Result<Row, String> {
    let seed = sampler.run_seed(run_id);
    let mut inputs = Vec::with_capacity(spec.dims.len());
    sampler.inputs(run_id, &mut inputs);
    let mut row = evaluate_inputs_keeping(spec, engine, run_id, seed, inputs, kind, trace_dir)?;
    row.rare = crate::rare::campaign::importance_cells(spec, sampler, run_id, &row.summary);
    Ok(row)
}

/// The row of one run from its seed and inputs (the samplers' and the subset chains' common
/// end): the engine (or, for a dry run, the model builder's verdict), the trace if kept.
pub fn evaluate_inputs_keeping(
    spec: &CampaignSpec,
    engine: &dyn Engine,
    run_id: u64,
    seed: u64,
    inputs: Vec<f64>,
    kind: Kind,
    trace_dir: Option<&Path>,
) -> Result<Row, String> {
    let scenario = spec.scenario_for(&inputs);
    let summary = match (kind, scenario) {
        (_, Err(e)) => failed_summary(e.to_string()),
        (Kind::Inputs, Ok(s)) => match Model::build(&s) {
            Ok(_) => Summary::default(),
            Err(e) => Summary {
                error: Some(e.to_string()),
                ..Summary::default()
            },
        },
        (Kind::Runs, Ok(s)) => {
            let pitch_points = spec.surrogate.pitch_history_points;
            let trace_every = trace_dir.and(spec.output.trace_every_steps);
            return RECORDER.with(|rec| {
                let mut rec = rec.borrow_mut();
                rec.pitch_points = pitch_points;
                rec.trace_every_steps = trace_every;
                let summary = evaluate_guarded_recorded(engine, &s, seed, &mut rec);
                if let (Some(dir), true) = (trace_dir, rec.has_trace) {
                    write_run_trace(dir, spec, run_id, seed, &s, &rec).map_err(|e| {
                        format!(
                            "writing the trace of run_id {run_id} in {}: {}",
                            dir.join(TRACES_DIR).display(),
                            describe_io(&e, dir)
                        )
                    })?;
                }
                // Capacity is kept for the next run; the row owns a copy.
                let pitch_history_deg = if rec.has_pitch {
                    rec.pitch_history_deg.clone()
                } else {
                    Vec::new()
                };
                rec.reset();
                Ok(Row {
                    run_id,
                    seed,
                    inputs,
                    summary,
                    pitch_history_deg,
                    rare: None,
                })
            });
        }
    };
    Ok(Row {
        run_id,
        seed,
        inputs,
        summary,
        pitch_history_deg: Vec::new(),
        rare: None,
    })
}

/// How to run.
#[derive(Clone, Debug)]
pub struct Options {
    pub out_dir: PathBuf,
    /// Worker threads (default: all cores).
    pub threads: Option<usize>,
    pub shard: Shard,
    pub resume: bool,
    pub dry_run: bool,
    /// Draw the progress bar on stderr.
    pub progress: bool,
    /// Set from another thread (the Python package's Ctrl-C) to stop starting runs: the runs
    /// in flight finish and are written, so the directory stays valid and `--resume` goes on.
    pub cancel: Option<Arc<AtomicBool>>,
    /// Delays and faults a test injects (test builds only: see [`test_hooks`]).
    #[cfg(any(test, feature = "test-support"))]
    pub test_hooks: test_hooks::TestHooks,
}

impl Options {
    pub fn new(out_dir: impl Into<PathBuf>) -> Options {
        Options {
            out_dir: out_dir.into(),
            threads: None,
            shard: Shard::WHOLE,
            resume: false,
            dry_run: false,
            progress: false,
            cancel: None,
            #[cfg(any(test, feature = "test-support"))]
            test_hooks: test_hooks::TestHooks::default(),
        }
    }
}

/// Why a campaign did not run.
#[derive(Debug)]
pub enum CampaignError {
    /// Refused before any run (bad directory state): exit code 2.
    Refused(InputError),
    /// I/O failure (unwritable directory, disk full): exit code 1.
    Io(String),
}

impl std::fmt::Display for CampaignError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CampaignError::Refused(e) => write!(f, "{e}"),
            CampaignError::Io(s) => write!(f, "{s}"),
        }
    }
}

/// What a finished (or already complete) campaign reports.
#[derive(Clone, Debug)]
pub struct Report {
    pub dir: PathBuf,
    pub kind: Kind,
    pub shard: Shard,
    /// Runs evaluated by this process.
    pub ran: u64,
    /// Runs of this shard found done before starting.
    pub already_done: u64,
    /// Nothing was run: the directory already held every run of this shard.
    pub was_complete: bool,
    pub stats: CampaignStats,
    pub manifest: Manifest,
    pub elapsed: Duration,
    pub warnings: Vec<String>,
    /// With `[stop]`: where the rule stands on the directory's complete prefix.
    pub stop: Option<StopState>,
    /// A rare-event campaign's estimate (subset: once its levels have finished).
    pub rare: Option<crate::rare::campaign::RareResult>,
}

impl Report {
    pub fn render(&self) -> String {
        let what = match self.kind {
            Kind::Runs => "campaign",
            Kind::Inputs => "dry run (sampled inputs only)",
        };
        let mut title = format!(
            "{what} {} (spec {}), shard {}, in {}",
            self.manifest.campaign_name,
            &self.manifest.spec_hash[..8],
            self.shard,
            self.dir.display()
        );
        if self.was_complete {
            title.push_str(
                "\nalready complete: nothing to run (the rows are identical whatever the run)",
            );
        } else {
            let secs = self.elapsed.as_secs_f64();
            let did = match self.kind {
                Kind::Runs => "ran",
                Kind::Inputs => "sampled",
            };
            title.push_str(&format!(
                "\n{did} {} runs in {:.1} s ({:.1} runs/s); {} were already done",
                self.ran,
                secs,
                if secs > 0.0 {
                    self.ran as f64 / secs
                } else {
                    0.0
                },
                self.already_done
            ));
        }
        if self.kind == Kind::Inputs {
            let refused = self
                .stats
                .status_counts
                .get("refused")
                .copied()
                .unwrap_or(0);
            return format!(
                "{title}\nsampled {} runs; {} draws refused by the model (see the error column)\n",
                self.stats.rows, refused
            );
        }
        let mut out = self.stats.render(&title);
        if let Some(st) = &self.stop {
            out.push_str(&render_stop(st));
        }
        if let Some(r) = &self.rare {
            out.push_str(&r.render());
        }
        out
    }
}

/// The stop rule's lines of a summary: the rule, the stop point and the achieved intervals.
pub fn render_stop(st: &StopState) -> String {
    let mut s = format!("adaptive stopping: {}\n", st.rule);
    match st.stop_at {
        Some(n) if st.targets_met => s.push_str(&format!(
            "stopped at {n} runs: every target holds (the result is run_ids 0..{n}; later rows are outside it)\n"
        )),
        Some(n) => s.push_str(&format!(
            "stopped at max_runs = {n} without meeting every target\n"
        )),
        None => s.push_str(&format!(
            "not stopped yet: complete prefix {} runs, last checkpoint {}\n",
            st.complete_prefix, st.evaluated_at
        )),
    }
    for a in &st.achieved {
        let iv = a
            .interval
            .map_or("n/a".to_string(), |(x, y)| format!("[{x:.6}, {y:.6}]"));
        s.push_str(&format!(
            "  {}: estimate {}, 95% interval {iv}, half-width {}, relative {} ({})\n",
            a.target,
            a.estimate.map_or("n/a".into(), |e| format!("{e:.6}")),
            a.half_width.map_or("n/a".into(), |h| format!("{h:.6}")),
            a.relative_half_width
                .map_or("n/a".into(), |r| format!("{r:.4}")),
            if a.holds { "holds" } else { "not yet" }
        ));
    }
    s
}

/// The stop rule on the directory's complete prefix (every shard's result parts of this spec).
pub fn dir_stop_state(
    dir: &Path,
    spec: &CampaignSpec,
    rule: &StopRule,
    reader: &mut DirReader,
) -> Result<StopState, CampaignError> {
    let listing =
        list_dir(dir).map_err(|e| CampaignError::Io(format!("reading {}: {e}", dir.display())))?;
    let files: Vec<PathBuf> = listing
        .parts
        .into_iter()
        .filter(|(_, pn)| pn.kind == Kind::Runs && pn.hash8 == spec.hash8())
        .map(|(p, _)| p)
        .collect();
    let data = reader
        .read(rule, &files)
        .map_err(|e| CampaignError::Io(format!("reading {}: {e}", dir.display())))?;
    Ok(stop::state(rule, &data))
}

/// One bit per run_id of the shard.
struct DoneSet {
    shard: Shard,
    bits: Vec<u64>,
    count: u64,
}

impl DoneSet {
    fn new(shard: Shard, runs: u64) -> DoneSet {
        DoneSet {
            shard,
            bits: vec![0; shard.len(runs).div_ceil(64) as usize],
            count: 0,
        }
    }
    /// Mark `id`; false if it was already marked.
    fn insert(&mut self, id: u64) -> bool {
        let j = (id - (self.shard.k - 1)) / self.shard.n;
        let (w, b) = ((j / 64) as usize, j % 64);
        let fresh = self.bits[w] & (1 << b) == 0;
        self.bits[w] |= 1 << b;
        self.count += fresh as u64;
        fresh
    }
    fn contains_index(&self, j: u64) -> bool {
        self.bits[(j / 64) as usize] & (1 << (j % 64)) != 0
    }
}

fn refuse(dir: &Path, rule: String) -> CampaignError {
    CampaignError::Refused(InputError::new(
        format!("output directory {}", dir.display()),
        "",
        rule,
    ))
}

/// Scan the directory: refuse foreign files and other campaigns, collect this shard's done
/// run_ids and its part files. With `verify`, every part's rows are checked against its
/// checksum (the scan before running: a damaged part is refused, never counted as done).
fn scan(
    dir: &Path,
    spec: &CampaignSpec,
    kind: Kind,
    shard: Shard,
    warnings: &mut Vec<String>,
    verify: bool,
) -> Result<(DoneSet, Vec<(PathBuf, u64)>), CampaignError> {
    let io = |e: std::io::Error| CampaignError::Io(format!("reading {}: {e}", dir.display()));
    let listing = list_dir(dir).map_err(io)?;
    if let Some(f) = listing.foreign.first() {
        return Err(refuse(
            dir,
            format!(
                "holds {}, which is not a part of a campaign (readers use DIR/*.parquet): choose another --out",
                f.display()
            ),
        ));
    }
    let mut done = DoneSet::new(shard, spec.runs);
    let mut mine = Vec::new();
    for (path, pn) in &listing.parts {
        if pn.hash8 != spec.hash8() {
            // The same campaign at another run count: say why it cannot grow.
            let recorded = read_metadata(path).ok().and_then(|md| {
                let runs: u64 = md.get("airdrop.runs")?.parse().ok()?;
                (md.get("airdrop.spec_hash")? == &spec.hash_with_runs(runs)).then_some(runs)
            });
            if let (Some(runs), Some(why)) = (recorded, spec.why_not_grow()) {
                return Err(refuse(
                    dir,
                    format!(
                        "holds this campaign with {runs} runs, not {}: {why}",
                        spec.runs
                    ),
                ));
            }
            return Err(refuse(
                dir,
                format!(
                    "holds parts of a different campaign (spec hash {}..., e.g. {}; this campaign is {}...): choose another --out",
                    pn.hash8,
                    path.display(),
                    spec.hash8()
                ),
            ));
        }
        if pn.kind != kind {
            return Err(refuse(
                dir,
                format!(
                    "holds {} files of this campaign ({}); a dry run and a real run need separate directories",
                    pn.kind.as_str(),
                    path.display()
                ),
            ));
        }
        let md = read_metadata(path)
            .map_err(|e| CampaignError::Io(format!("reading {}: {e}", path.display())))?;
        if md.get("airdrop.spec_hash").map(String::as_str) != Some(spec.hash.as_str()) {
            return Err(refuse(
                dir,
                format!(
                    "holds {} whose full spec hash is not this campaign's {}: choose another --out",
                    path.display(),
                    spec.hash
                ),
            ));
        }
        let version = md
            .get("airdrop.engine_version")
            .cloned()
            .unwrap_or_default();
        if version != ENGINE_VERSION {
            return Err(refuse(
                dir,
                format!(
                    "holds {} written by engine version {version}; this is {ENGINE_VERSION}, whose rows may differ: choose another --out",
                    path.display()
                ),
            ));
        }
        let rev = md.get("airdrop.git_revision").cloned().unwrap_or_default();
        if rev != GIT_REVISION {
            let w = format!(
                "warning: {} was written by git revision {rev}, this binary is {GIT_REVISION}",
                path.display()
            );
            if !warnings.contains(&w) && warnings.len() < 3 {
                warnings.push(w);
            }
        }
        let ids = if verify {
            output::read_run_ids_verified(path)
        } else {
            read_run_ids(path)
        };
        let ids = ids.map_err(|e| match checksum::is_damage(&e) {
            true => refuse(dir, e.to_string()),
            false => CampaignError::Io(format!("reading {}: {e}", path.display())),
        })?;
        for id in &ids {
            if *id >= spec.runs {
                return Err(refuse(
                    dir,
                    format!(
                        "holds run_id {id} ({}), beyond this campaign's {} runs: a campaign grows \
                         but does not shrink (give --runs {} or more, or choose another --out)",
                        path.display(),
                        spec.runs,
                        id + 1
                    ),
                ));
            }
            if shard.contains(*id) && !done.insert(*id) {
                return Err(CampaignError::Io(format!(
                    "run_id {id} appears twice in {} (found again in {})",
                    dir.display(),
                    path.display()
                )));
            }
        }
        if pn.shard == shard {
            mine.push((path.clone(), ids.len() as u64));
        }
    }
    // Temporary files of this shard are leftovers of a killed writer (we hold the shard lock).
    let own = format!("{}-{}-{}-", kind.prefix(), spec.hash8(), shard.tag());
    let own_manifest = manifest_path(dir, spec, kind, shard);
    let own_manifest = own_manifest
        .file_name()
        .unwrap()
        .to_string_lossy()
        .to_string();
    for t in &listing.tmp {
        let name = t.file_name().unwrap().to_string_lossy();
        let name = name.trim_start_matches('.');
        if name.starts_with(&own) || name.starts_with(&own_manifest) {
            let _ = std::fs::remove_file(t);
        }
    }
    // Temporary traces of this shard's runs: leftovers of a killed worker (a finished trace is
    // renamed into place, so `run-<id>.parquet` is never half-written).
    if let Ok(rd) = std::fs::read_dir(dir.join(TRACES_DIR)) {
        for e in rd.filter_map(Result::ok) {
            let name = e.file_name().to_string_lossy().to_string();
            let id = name
                .trim_start_matches('.')
                .split_once(".parquet.tmp-")
                .and_then(|(stem, _)| stem.strip_prefix("run-"))
                .and_then(|id| id.parse::<u64>().ok());
            if id.is_some_and(|id| shard.contains(id)) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
    Ok((done, mine))
}

fn manifest(
    spec: &CampaignSpec,
    kind: Kind,
    shard: Shard,
    done: &DoneSet,
    parts: &[(PathBuf, u64)],
    stats: &CampaignStats,
    stop: Option<&StopState>,
) -> Manifest {
    let shard_runs = shard.len(spec.runs);
    Manifest {
        schema_version: crate::campaign::spec::SCHEMA_VERSION,
        kind: kind.as_str().to_string(),
        campaign_name: spec.name.clone(),
        campaign_origin: spec.origin.clone(),
        spec_hash: spec.hash.clone(),
        engine_version: ENGINE_VERSION.to_string(),
        git_revision: GIT_REVISION.to_string(),
        sampler: spec.sampler.as_str().to_string(),
        runs: spec.runs,
        seed: spec.seed,
        shard: shard.to_string(),
        shard_runs,
        rows: done.count,
        complete: done.count == shard_runs || stop.is_some_and(|s| s.stop_at.is_some()),
        parts: parts
            .iter()
            .map(|(p, n)| ManifestPart {
                file: p.file_name().unwrap().to_string_lossy().to_string(),
                rows: *n,
            })
            .collect(),
        status_counts: stats.status_counts.clone(),
        line_sail: stats.line_sail,
        danger_strike: stats.danger_strike,
        events: stats.events.iter().cloned().collect(),
        dispersed: spec.dims.iter().map(|d| d.path.clone()).collect(),
        stop: stop.cloned(),
        rare: None,
    }
}

/// Statistics over this shard's parts.
fn shard_stats(parts: &[(PathBuf, u64)], kind: Kind) -> Result<CampaignStats, CampaignError> {
    let mut stats = CampaignStats::default();
    for (p, _) in parts {
        match kind {
            Kind::Runs => {
                output::accumulate_stats(p, &mut stats)
                    .map_err(|e| CampaignError::Io(format!("reading {}: {e}", p.display())))?;
            }
            Kind::Inputs => {
                let (names, rows) = output::read_cells(p)
                    .map_err(|e| CampaignError::Io(format!("reading {}: {e}", p.display())))?;
                let err = names.iter().position(|n| n == "error").unwrap_or(0);
                for r in rows {
                    stats.rows += 1;
                    let k = if r[err] == output::Cell::Null {
                        "accepted"
                    } else {
                        "refused"
                    };
                    *stats.status_counts.entry(k.to_string()).or_insert(0) += 1;
                }
            }
        }
    }
    Ok(stats)
}

/// Run (or resume) one shard of a campaign into `opts.out_dir`.
pub fn run_campaign(
    spec: &CampaignSpec,
    opts: &Options,
    engine: &dyn Engine,
) -> Result<Report, CampaignError> {
    let start = Instant::now();
    let dir = &opts.out_dir;
    let kind = if opts.dry_run {
        Kind::Inputs
    } else {
        Kind::Runs
    };
    let shard = opts.shard;
    crate::rare::campaign::check_options(spec, shard, opts.dry_run)?;
    let subset = matches!(spec.rare, Some(crate::rare::spec::RareSpec::Subset { .. }));
    std::fs::create_dir_all(dir).map_err(|e| {
        CampaignError::Io(format!(
            "cannot create the output directory {}: {e}",
            dir.display()
        ))
    })?;
    // One writer per shard, one shard count per directory (see `dirlock`): decided under the
    // directory's lock; the shard's lock file is made only once this run will write.
    let dir_guard = dirlock::lock_dir(dir)?;
    dirlock::check(dir, spec, kind, shard)?;

    let mut warnings = Vec::new();
    let (done, _) = scan(dir, spec, kind, shard, &mut warnings, true)?;
    let shard_total = shard.len(spec.runs);
    let already_done = done.count;
    let mut was_complete = false;
    // A dry run samples every input: the rule reads outputs.
    let rule = spec.stop.as_ref().filter(|_| kind == Kind::Runs);
    let mut reader = DirReader::default();
    let stopped_before = match rule {
        Some(r) if already_done > 0 => dir_stop_state(dir, spec, r, &mut reader)?.stop_at.is_some(),
        _ => false,
    };
    // A finished subset simulation replays to its outcome from the rows alone.
    let mut rare = match subset && already_done > 0 {
        true => crate::rare::campaign::execute_subset(spec, opts, engine, true)?.result,
        false => None,
    };
    if stopped_before || rare.is_some() {
        was_complete = true;
    } else if already_done > 0 && !opts.resume {
        if already_done == shard_total {
            was_complete = true;
        } else {
            return Err(refuse(
                dir,
                format!(
                    "already holds {already_done} of the {shard_total} runs of shard {shard} of this campaign: \
                     continue it with --resume, or choose another --out"
                ),
            ));
        }
    }

    // A complete shard is only summarised: nothing to lock, so a read-only directory works.
    let lock = if was_complete {
        None
    } else {
        Some(dirlock::lock_shard(dir, spec, kind, shard)?)
    };
    drop(dir_guard);

    let mpath = manifest_path(dir, spec, kind, shard);
    let io_err = |what: String| move |e: std::io::Error| CampaignError::Io(format!("{what}: {e}"));
    let mut ran = 0;
    if !was_complete && already_done < shard_total {
        write_manifest(
            &mpath,
            spec,
            kind,
            shard,
            &manifest(
                spec,
                kind,
                shard,
                &done,
                &[],
                &CampaignStats::default(),
                None,
            ),
        )
        .map_err(io_err(format!("cannot write {}", mpath.display())))?;
        ran = match rule {
            None if subset => {
                let r = crate::rare::campaign::execute_subset(spec, opts, engine, false)?;
                rare = r.result;
                r.ran
            }
            None => execute(spec, opts, engine, kind, &done, 0..shard_total)?,
            Some(r) => execute_blocks(spec, r, opts, engine, &mut reader, &mut warnings)?,
        };
    }

    let (done, mine) = scan(dir, spec, kind, shard, &mut warnings, false)?;
    let stop_state = match rule {
        Some(r) => Some(dir_stop_state(dir, spec, r, &mut reader)?),
        None => None,
    };
    // A stopped campaign's summary is its result, run_ids 0..n of every shard; otherwise this
    // shard's rows.
    let stats = match stop_state.as_ref().and_then(|s| s.stop_at) {
        Some(n) => {
            let mut st = CampaignStats::default();
            let listing = list_dir(dir)
                .map_err(|e| CampaignError::Io(format!("reading {}: {e}", dir.display())))?;
            for (p, pn) in &listing.parts {
                if pn.kind == Kind::Runs && pn.hash8 == spec.hash8() {
                    output::accumulate_stats_below(p, &mut st, Some(n))
                        .map_err(|e| CampaignError::Io(format!("reading {}: {e}", p.display())))?;
                }
            }
            st
        }
        None => shard_stats(&mine, kind)?,
    };
    let mut m = manifest(spec, kind, shard, &done, &mine, &stats, stop_state.as_ref());
    if kind == Kind::Runs && !subset {
        let parts: Vec<PathBuf> = mine.iter().map(|(p, _)| p.clone()).collect();
        rare = crate::rare::campaign::importance_result(spec, &parts)?;
    }
    if subset {
        m.complete = rare.is_some();
    }
    m.rare = rare.clone();
    if !was_complete {
        write_manifest(&mpath, spec, kind, shard, &m)
            .map_err(io_err(format!("cannot write {}", mpath.display())))?;
    }
    drop(lock);
    Ok(Report {
        dir: dir.clone(),
        kind,
        shard,
        ran,
        already_done,
        was_complete,
        stats,
        manifest: m,
        elapsed: start.elapsed(),
        warnings,
        stop: stop_state,
        rare,
    })
}

/// An I/O error with its causes. The Parquet writer can hide the OS error (disk full comes out
/// as "transport error"), so on failure a small probe write in the directory names the cause.
fn describe_io(e: &std::io::Error, dir: &Path) -> String {
    let mut msg = e.to_string();
    let mut cause: Option<&(dyn std::error::Error + 'static)> =
        e.get_ref().and_then(|inner| inner.source());
    while let Some(c) = cause {
        let text = c.to_string();
        if !msg.contains(&text) {
            msg.push_str(": ");
            msg.push_str(&text);
        }
        cause = c.source();
    }
    if e.raw_os_error().is_none() {
        let probe = dir.join(format!(".probe-{}", std::process::id()));
        let r = (|| {
            use std::io::Write;
            let mut f = File::create(&probe)?;
            f.write_all(&[0u8; 1 << 20])?;
            f.sync_all()
        })();
        let _ = std::fs::remove_file(&probe);
        if let Err(pe) = r {
            msg.push_str(&format!(" (the directory refuses writes: {pe})"));
        }
    }
    msg
}

/// Evaluate the missing runs of the shard and stream their rows into parts.
/// Work through the shard's run_ids in blocks of `check_every`, evaluating the stop rule on the
/// directory's complete prefix before each block; stop when it has a stop point (or at
/// max_runs). Each block's rows are written before the next check, so the prefix grows.
fn execute_blocks(
    spec: &CampaignSpec,
    rule: &StopRule,
    opts: &Options,
    engine: &dyn Engine,
    reader: &mut DirReader,
    warnings: &mut Vec<String>,
) -> Result<u64, CampaignError> {
    let shard = opts.shard;
    // The shard's index j of the first run_id >= id.
    let j_at = |id: u64| (id + shard.n - 1).saturating_sub(shard.k - 1) / shard.n;
    let mut ran = 0;
    let mut start = 0;
    while start < spec.runs {
        if dir_stop_state(&opts.out_dir, spec, rule, reader)?
            .stop_at
            .is_some()
        {
            break;
        }
        let end = (start + rule.check_every).min(spec.runs);
        let (done, _) = scan(&opts.out_dir, spec, Kind::Runs, shard, warnings, false)?;
        let range = j_at(start)..j_at(end).min(shard.len(spec.runs));
        ran += execute(spec, opts, engine, Kind::Runs, &done, range)?;
        start = end;
    }
    Ok(ran)
}

/// Evaluate the missing runs of the shard whose index j (run_id = shard.run_id(j)) lies in
/// `range`, and stream their rows into parts (the last one written when the range is done).
fn execute(
    spec: &CampaignSpec,
    opts: &Options,
    engine: &dyn Engine,
    kind: Kind,
    done: &DoneSet,
    range: std::ops::Range<u64>,
) -> Result<u64, CampaignError> {
    let shard = opts.shard;
    let shard_total = shard.len(spec.runs);
    let sampler = spec.sampler();
    let threads = opts
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("airdrop-run-{i}"))
        .build()
        .map_err(|e| CampaignError::Io(format!("cannot start {threads} threads: {e}")))?;

    let pb = if opts.progress {
        let pb = ProgressBar::with_draw_target(Some(shard_total), ProgressDrawTarget::stderr());
        pb.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} runs, {rate}, ETA {eta}, {msg}",
            )
            .expect("a valid template")
            .with_key(
                "rate",
                |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                    let _ = write!(w, "{:.1} runs/s", s.per_sec());
                },
            )
            .progress_chars("=> "),
        );
        pb
    } else {
        ProgressBar::hidden()
    };
    pb.set_position(done.count);
    pb.reset_eta();
    pb.set_message("failed 0");

    let abort = AtomicBool::new(false);
    let failed = AtomicU64::new(0);
    let ran = AtomicU64::new(0);
    let write_error: Mutex<Option<String>> = Mutex::new(None);
    let rows_per_part = spec.output.rows_per_part as usize;
    // Bounded: workers block rather than pile rows up when the disk is slow.
    let (tx, rx) = sync_channel::<Row>(4 * threads + rows_per_part.min(1024));
    let dir = &opts.out_dir;
    let trace_dir = match (kind, spec.output.trace_every_steps) {
        (Kind::Runs, Some(_)) => {
            let t = dir.join(TRACES_DIR);
            std::fs::create_dir_all(&t)
                .map_err(|e| CampaignError::Io(format!("cannot create {}: {e}", t.display())))?;
            Some(dir.as_path())
        }
        _ => None,
    };

    std::thread::scope(|scope| {
        let writer = scope.spawn(|| {
            let mut buf: Vec<Row> = Vec::with_capacity(rows_per_part.min(1024));
            let mut parts = 0u64;
            let mut failed_once = false;
            let flush = |buf: &mut Vec<Row>, parts: &mut u64| -> Result<(), String> {
                if buf.is_empty() {
                    return Ok(());
                }
                let res = match test_hooks::write_fault(opts, *parts) {
                    Some(e) => Err(e),
                    None => output::write_part(dir, spec, kind, shard, buf),
                };
                let first = buf.iter().map(|r| r.run_id).min().unwrap_or(0);
                buf.clear();
                match res {
                    Ok(_) => {
                        *parts += 1;
                        Ok(())
                    }
                    Err(e) => Err(format!(
                        "writing the part starting at run_id {first} in {}: {}. The {} parts written so far \
                         stay readable; fix the cause and continue with --resume",
                        dir.display(),
                        describe_io(&e, dir),
                        parts
                    )),
                }
            };
            // A part closes at rows_per_part rows or when its first row is part_max_age old,
            // whichever comes first (the rows, sorted by run_id in the table, do not depend on
            // where parts close).
            let rx = rx; // owned by this thread
            let max_age = spec.output.part_max_age;
            let mut opened: Option<Instant> = None;
            loop {
                let next = match opened {
                    None => rx.recv().map_err(|_| RecvTimeoutError::Disconnected),
                    Some(t) => rx.recv_timeout(max_age.saturating_sub(t.elapsed())),
                };
                match next {
                    Ok(_) if failed_once => continue, // drain: no worker blocks on a full channel
                    Ok(row) => {
                        opened.get_or_insert_with(Instant::now);
                        buf.push(row);
                    }
                    Err(RecvTimeoutError::Timeout) => {}
                    Err(RecvTimeoutError::Disconnected) => break,
                }
                let due = buf.len() >= rows_per_part
                    || opened.is_some_and(|t| t.elapsed() >= max_age);
                if due && !failed_once {
                    opened = None;
                    if let Err(e) = flush(&mut buf, &mut parts) {
                        *write_error.lock().unwrap() = Some(e);
                        abort.store(true, Ordering::SeqCst);
                        failed_once = true;
                    }
                }
            }
            if !failed_once {
                if let Err(e) = flush(&mut buf, &mut parts) {
                    *write_error.lock().unwrap() = Some(e);
                }
            }
        });

        pool.install(|| {
            // One run per rayon job: a run is milliseconds, far above a job's cost, and rayon
            // cannot split a leaf once a worker has started it. With its default adaptive
            // splitting the last leaves held tens of runs, and one core idled at the end of
            // every campaign (up to 1.25 s in 2,000 runs) while the other finished its leaf.
            // (A usize range: rayon does not index ranges of u64, and `with_max_len` needs an
            // indexed iterator.)
            let to_usize = |x: u64| usize::try_from(x).expect("a shard's run count fits in usize");
            (to_usize(range.start)..to_usize(range.end))
                .into_par_iter()
                .with_max_len(1)
                .map(|j| j as u64)
                .filter(|j| !done.contains_index(*j))
                .for_each_with(tx, |tx, j| {
                    if abort.load(Ordering::Relaxed)
                        || opts
                            .cancel
                            .as_ref()
                            .is_some_and(|c| c.load(Ordering::Relaxed))
                    {
                        return;
                    }
                    let id = shard.run_id(j);
                    let row =
                        match evaluate_row_keeping(spec, &sampler, engine, id, kind, trace_dir) {
                            Ok(row) => row,
                            Err(e) => {
                                let mut w = write_error.lock().unwrap();
                                if w.is_none() {
                                    *w = Some(e);
                                }
                                abort.store(true, Ordering::SeqCst);
                                return;
                            }
                        };
                    test_hooks::after_run(opts);
                    let bad = match kind {
                        Kind::Runs => row
                            .summary
                            .status
                            .as_deref()
                            .and_then(RunStatus::from_name)
                            .is_none_or(RunStatus::is_failure),
                        Kind::Inputs => row.summary.error.is_some(),
                    };
                    if tx.send(row).is_err() {
                        abort.store(true, Ordering::SeqCst);
                        return;
                    }
                    ran.fetch_add(1, Ordering::Relaxed);
                    let f = failed.load(Ordering::Relaxed) + bad as u64;
                    if bad {
                        failed.fetch_add(1, Ordering::Relaxed);
                    }
                    pb.inc(1);
                    if bad {
                        pb.set_message(format!("failed {f}"));
                    }
                });
        });
        // The sender moved into the rayon job is dropped with it; the writer then finishes.
        writer.join().expect("the writer thread does not panic");
    });
    pb.finish_and_clear();
    if let Some(e) = write_error.into_inner().unwrap() {
        return Err(CampaignError::Io(e));
    }
    Ok(ran.load(Ordering::Relaxed))
}

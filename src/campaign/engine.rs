//! Evaluating one run of a campaign: the [`Engine`] (the physics, or a test's synthetic one),
//! guarded so that a panic becomes a `failed` row, with a thread-local workspace and recorder;
//! the row of a run from its run_id (the sampler's inputs) or from given inputs (the subset
//! chains), and its kept trace.

use crate::file_metadata as keys;
use std::cell::RefCell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use crate::campaign::naming::{trace_file_name, traces_dir, Kind};
use crate::campaign::output::{self, Row};
use crate::campaign::spec::CampaignSpec;
use crate::error::{Error, Result};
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
        status: RunStatus::Failed,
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

/// The trace file of one run kept by a campaign, `DIR.traces/run-<id>.parquet` (beside DIR:
/// [`traces_dir`]).
pub fn trace_path(dir: &Path, run_id: u64) -> PathBuf {
    traces_dir(dir).join(trace_file_name(run_id))
}

/// Write the recorded trace of one run (atomically: `output::atomic`), with the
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
        (keys::RUN_ID.to_string(), run_id.to_string()),
        (keys::SPEC_HASH.to_string(), spec.hash.clone()),
        (
            keys::TRACE_EVERY_STEPS.to_string(),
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
/// also the run's trace in `DIR.traces/` (Err: the trace could not be written).
pub fn evaluate_row_keeping(
    spec: &CampaignSpec,
    sampler: &crate::campaign::sampling::Sampler,
    engine: &dyn Engine,
    run_id: u64,
    kind: Kind,
    trace_dir: Option<&Path>,
) -> Result<Row> {
    let seed = sampler.run_seed(run_id);
    let mut inputs = Vec::with_capacity(spec.dims.len());
    sampler.inputs(run_id, &mut inputs);
    let mut row = evaluate_inputs_keeping(spec, engine, run_id, seed, inputs, kind, trace_dir)?;
    row.rare = crate::rare::columns::importance_cells(spec, sampler, run_id, &row.summary);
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
) -> Result<Row> {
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
            let pitch_points = spec.pitch_history_points;
            let trace_every = trace_dir.and(spec.output.trace_every_steps);
            return RECORDER.with(|rec| {
                let mut rec = rec.borrow_mut();
                rec.pitch_points = pitch_points;
                rec.trace_every_steps = trace_every;
                let summary = evaluate_guarded_recorded(engine, &s, seed, &mut rec);
                if let (Some(dir), true) = (trace_dir, rec.has_trace) {
                    write_run_trace(dir, spec, run_id, seed, &s, &rec).map_err(|e| {
                        Error::Write {
                            what: format!(
                                "writing the trace of run_id {run_id} in {}{}",
                                traces_dir(dir).display(),
                                output::write_probe_note(&e, dir)
                            ),
                            source: e,
                        }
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

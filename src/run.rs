//! One run: phase 1 (when the scenario has it), then phase 2, with a reusable workspace,
//! returning one [`Summary`].

use crate::model::extraction::{self, ExtractionTraceRow, ExtractionWorkspace};
use crate::model::line::{self, LineTraceRow, LineWorkspace};
use crate::model::wind::WindField;
use crate::model::Model;
pub use crate::outcome::{RunStatus, Trace};
use crate::summary::Summary;

/// Per-thread buffers, reused across runs.
#[derive(Clone, Debug, Default)]
pub struct Workspace {
    pub extraction: ExtractionWorkspace,
    pub line: LineWorkspace,
    /// The run's wind field (its knot table reused across runs).
    pub wind: WindField,
}

/// Traces of both phases (single runs only).
#[derive(Clone, Debug)]
pub struct RunTrace {
    pub extraction: Trace<ExtractionTraceRow>,
    pub line: Trace<LineTraceRow>,
}

impl RunTrace {
    pub fn new(every_steps: usize) -> Self {
        RunTrace {
            extraction: Trace::new(every_steps),
            line: Trace::new(every_steps),
        }
    }
}

/// Run both phases of `model` with `seed`. Never panics on a numerical failure: the status and
/// the reason go into the summary.
pub fn run(model: &Model, seed: u64, ws: &mut Workspace, trace: Option<&mut RunTrace>) -> Summary {
    let (ex, line) = match trace {
        Some(t) => (Some(&mut t.extraction), Some(&mut t.line)),
        None => (None, None),
    };
    run_phases(model, seed, ws, ex, line).0
}

/// The end of phase 1: its time and pitch (the last sample of the pitch history).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Phase1End {
    pub t_s: f64,
    pub pitch_deg: f64,
}

/// Both phases with a trace of each (either may be absent); also returns the end of phase 1
/// when the scenario has one.
fn run_phases(
    model: &Model,
    seed: u64,
    ws: &mut Workspace,
    ex_trace: Option<&mut Trace<ExtractionTraceRow>>,
    line_trace: Option<&mut Trace<LineTraceRow>>,
) -> (Summary, Option<Phase1End>) {
    if let Some(a) = &model.analytic {
        return (a.summary(), None);
    }
    let mut summary = Summary::default();
    // Both phases read the random wind: knots up to the end of the longest possible run.
    let horizon_s =
        model.extraction.as_ref().map_or(0.0, |e| e.time_limit_s) + model.line.time_limit_s;
    model.env.reset_wind_field(&mut ws.wind, seed, horizon_s);
    let wind = &ws.wind;
    let mut handover = None;
    let mut end = None;
    if let Some(ex) = &model.extraction {
        let out = extraction::simulate(ex, wind, &mut ws.extraction, ex_trace);
        out.fill_summary(&mut summary);
        end = Some(Phase1End {
            t_s: out.end_time_s,
            pitch_deg: out.final_state[2].to_degrees(),
        });
        if out.status != RunStatus::Ok {
            summary.status = out.status;
            summary.error = out.error;
            return (summary, end);
        }
        handover = out.handover;
    }
    let out = line::simulate(
        &model.line,
        &model.env,
        wind,
        handover.as_ref(),
        &mut ws.line,
        line_trace,
    );
    out.fill_summary(&mut summary);
    summary.status = out.status;
    summary.error = out.error;
    (summary, end)
}

/// What a campaign keeps of each run besides its summary, with buffers reused across runs
/// (one recorder per worker thread): the phase-1 pitch history resampled onto a fixed grid of
/// normalised time, and the decimated trace of both phases.
#[derive(Clone, Debug)]
pub struct RunRecorder {
    /// Keep the pitch history on this many points of tau = t / t_end over phase 1.
    pub pitch_points: Option<usize>,
    /// Keep the trace of both phases, every this many steps (and every event).
    pub trace_every_steps: Option<usize>,
    /// The last run's trace (valid when `trace_every_steps` is set and the model was built).
    pub trace: RunTrace,
    /// The last run's pitch history (valid when `has_pitch`).
    pub pitch_history_deg: Vec<f64>,
    pub has_pitch: bool,
    pub has_trace: bool,
    t_s: Vec<f64>,
    pitch_deg: Vec<f64>,
}

impl RunRecorder {
    pub fn new(pitch_points: Option<usize>, trace_every_steps: Option<usize>) -> RunRecorder {
        RunRecorder {
            pitch_points,
            trace_every_steps,
            trace: RunTrace::new(trace_every_steps.unwrap_or(1)),
            pitch_history_deg: Vec::new(),
            has_pitch: false,
            has_trace: false,
            t_s: Vec::new(),
            pitch_deg: Vec::new(),
        }
    }

    /// Forget the last run (called before each run, and when the model is refused).
    pub fn reset(&mut self) {
        self.trace.extraction.rows.clear();
        self.trace.line.rows.clear();
        self.pitch_history_deg.clear();
        self.has_pitch = false;
        self.has_trace = false;
    }

    pub fn is_active(&self) -> bool {
        self.pitch_points.is_some() || self.trace_every_steps.is_some()
    }
}

/// [`run`], keeping what `rec` asks for. The summary is bit-identical to [`run`]'s (tracing
/// only reads the state).
///
/// The pitch history does not depend on the trace decimation: phase 1 is then traced at every
/// step (and every event) and the kept trace is decimated afterwards exactly as the trace hook
/// would have (every `trace_every_steps`-th step row, every event row).
pub fn run_recorded(
    model: &Model,
    seed: u64,
    ws: &mut Workspace,
    rec: &mut RunRecorder,
) -> Summary {
    rec.reset();
    if !rec.is_active() {
        return run(model, seed, ws, None);
    }
    let every = rec.trace_every_steps.unwrap_or(1).max(1);
    // Phase 1 at every step when the pitch history is wanted (its accuracy must not depend on
    // an output option), else at the trace's decimation.
    rec.trace.extraction.every_steps = if rec.pitch_points.is_some() { 1 } else { every };
    rec.trace.line.every_steps = every;
    let line_trace = rec.trace_every_steps.map(|_| &mut rec.trace.line);
    let (summary, end) = run_phases(model, seed, ws, Some(&mut rec.trace.extraction), line_trace);
    if let (Some(points), Some(end)) = (rec.pitch_points, end) {
        rec.t_s.clear();
        rec.pitch_deg.clear();
        for r in &rec.trace.extraction.rows {
            rec.t_s.push(r.t_s);
            rec.pitch_deg.push(r.theta_deg);
        }
        // The final state closes the history if the last traced row is earlier.
        if rec.t_s.last().is_none_or(|&t| t < end.t_s) {
            rec.t_s.push(end.t_s);
            rec.pitch_deg.push(end.pitch_deg);
        }
        rec.has_pitch = crate::pitch_history::resample_onto_tau(
            &rec.t_s,
            &rec.pitch_deg,
            end.t_s,
            points,
            &mut rec.pitch_history_deg,
        );
        if !rec.has_pitch && end.t_s == 0.0 {
            // Phase 1 ended at once (the payload started clear): a constant history.
            rec.pitch_history_deg.clear();
            rec.pitch_history_deg.resize(points, end.pitch_deg);
            rec.has_pitch = true;
        }
        if rec.trace_every_steps.is_some() && rec.trace.extraction.every_steps != every {
            // Keep the i-th step row iff i % every == 0 (row 0 is the start, step 0): the
            // rows the trace hook writes with `every`.
            let mut step = 0usize;
            rec.trace.extraction.rows.retain(|r| {
                if r.event {
                    return true;
                }
                let keep = step.is_multiple_of(every);
                step += 1;
                keep
            });
            rec.trace.extraction.every_steps = every;
        }
    }
    if rec.trace_every_steps.is_none() {
        rec.trace.extraction.rows.clear();
    }
    rec.has_trace = rec.trace_every_steps.is_some();
    summary
}

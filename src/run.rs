//! One run: phase 1 (when the scenario has it), then phase 2, with a reusable workspace,
//! returning one [`Summary`].

use crate::model::extraction::{self, ExtractionTraceRow, ExtractionWorkspace};
use crate::model::line::{self, LineTraceRow, LineWorkspace};
use crate::model::Model;
use crate::summary::Summary;

/// Run status, as written to the summary's `status` field.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunStatus {
    Ok,
    /// The payload never left the aircraft within the phase-1 time limit.
    NoExit,
    /// A non-finite state.
    Diverged,
    /// The run's inputs were refused (a campaign draw outside a model rule, say).
    Failed,
}

impl RunStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            RunStatus::Ok => "ok",
            RunStatus::NoExit => "no_exit",
            RunStatus::Diverged => "diverged",
            RunStatus::Failed => "failed",
        }
    }
}

/// A time-history recorder: keeps every `every_steps`-th step (and every event).
#[derive(Clone, Debug)]
pub struct Trace<R> {
    pub every_steps: usize,
    pub rows: Vec<R>,
}

impl<R> Trace<R> {
    pub fn new(every_steps: usize) -> Self {
        Trace {
            every_steps: every_steps.max(1),
            rows: Vec::new(),
        }
    }
}

/// Per-thread buffers, reused across runs.
#[derive(Clone, Debug, Default)]
pub struct Workspace {
    pub extraction: ExtractionWorkspace,
    pub line: LineWorkspace,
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
pub fn run(
    model: &Model,
    seed: u64,
    ws: &mut Workspace,
    mut trace: Option<&mut RunTrace>,
) -> Summary {
    let mut summary = Summary::default();
    let wind = model.env.wind_field(seed);
    let mut handover = None;
    if let Some(ex) = &model.extraction {
        let out = extraction::simulate(
            ex,
            &model.env,
            &wind,
            &mut ws.extraction,
            trace.as_deref_mut().map(|t| &mut t.extraction),
        );
        out.fill_summary(&mut summary);
        if out.status != RunStatus::Ok {
            summary.status = Some(out.status.as_str().to_string());
            summary.error = out.error;
            return summary;
        }
        handover = out.handover;
    }
    let out = line::simulate(
        &model.line,
        &model.env,
        &wind,
        handover.as_ref(),
        &mut ws.line,
        trace.map(|t| &mut t.line),
    );
    out.fill_summary(&mut summary);
    summary.status = Some(out.status.as_str().to_string());
    summary.error = out.error;
    summary
}

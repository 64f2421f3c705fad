//! Phase 2: lines-first straightening of the parachute line as a spring network (MODEL.md,
//! phase 2). PLACEHOLDER: the interface the rest of the engine uses; the physics is being written.

use crate::error::InputError;
use crate::model::extraction::ExtractionModel;
use crate::model::handover::HandOver;
use crate::model::wind::WindField;
use crate::model::EnvModel;
use crate::run::{RunStatus, Trace};
use crate::scenario::Scenario;
use crate::summary::Summary;

/// Validated phase-2 parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct LineModel {}

impl LineModel {
    pub fn build(
        _s: &Scenario,
        _env: &EnvModel,
        _extraction: Option<&ExtractionModel>,
    ) -> Result<Self, InputError> {
        Ok(LineModel {})
    }
}

/// Buffers reused across runs by one thread (sized at the start of a run, never in the loop).
#[derive(Clone, Debug, Default)]
pub struct LineWorkspace {}

/// One traced node at one traced instant of phase 2 (ground frame: x forward, y up).
#[derive(Clone, Debug, PartialEq)]
pub struct LineTraceRow {
    pub t_s: f64,
    /// 0 = payload, then line and canopy nodes, then bag, then pilot.
    pub node: u32,
    pub x_m: f64,
    pub y_m: f64,
    /// Tension of the segment from this node towards the pilot (0 for the pilot).
    pub tension_n: f64,
    pub overload_x_g: f64,
    pub overload_y_g: f64,
}

/// What phase 2 returns.
#[derive(Clone, Debug, PartialEq)]
pub struct LineOutcome {
    pub status: RunStatus,
    pub error: Option<String>,
}

impl LineOutcome {
    /// Write the phase-2 fields of the summary.
    pub fn fill_summary(&self, _s: &mut Summary) {}
}

pub fn simulate(
    _model: &LineModel,
    _env: &EnvModel,
    _wind: &WindField,
    _start: Option<&HandOver>,
    _ws: &mut LineWorkspace,
    _trace: Option<&mut Trace<LineTraceRow>>,
) -> LineOutcome {
    LineOutcome {
        status: RunStatus::Failed,
        error: Some("phase 2 not implemented yet".into()),
    }
}

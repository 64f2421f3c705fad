//! Phase 1: extraction of the payload from the cargo bay (MODEL.md, phase 1).
//! PLACEHOLDER: the interface the rest of the engine uses; the physics is being written.

use crate::error::InputError;
use crate::model::handover::HandOver;
use crate::model::wind::WindField;
use crate::model::EnvModel;
use crate::run::{RunStatus, Trace};
use crate::scenario::Scenario;
use crate::summary::Summary;

/// Validated phase-1 parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct ExtractionModel {}

impl ExtractionModel {
    pub fn build(_s: &Scenario, _env: &EnvModel) -> Result<Self, InputError> {
        Ok(ExtractionModel {})
    }
}

/// Buffers reused across runs by one thread.
#[derive(Clone, Debug, Default)]
pub struct ExtractionWorkspace {}

/// One traced instant of phase 1.
#[derive(Clone, Debug, PartialEq)]
pub struct ExtractionTraceRow {
    pub t_s: f64,
    pub x_m: f64,
    pub y_m: f64,
    pub theta_deg: f64,
    pub pitch_rate_dps: f64,
    pub pitch_accel_dps2: f64,
    pub status: &'static str,
    /// Danger points' bay-frame positions, in scenario order.
    pub danger_points_m: Vec<[f64; 2]>,
}

/// What phase 1 returns.
#[derive(Clone, Debug, PartialEq)]
pub struct ExtractionOutcome {
    pub status: RunStatus,
    pub error: Option<String>,
    /// The end state for phase 2 (`None` unless the payload departed).
    pub handover: Option<HandOver>,
}

impl ExtractionOutcome {
    /// Write the phase-1 fields of the summary.
    pub fn fill_summary(&self, _s: &mut Summary) {}
}

pub fn simulate(
    _model: &ExtractionModel,
    _env: &EnvModel,
    _wind: &WindField,
    _ws: &mut ExtractionWorkspace,
    _trace: Option<&mut Trace<ExtractionTraceRow>>,
) -> ExtractionOutcome {
    ExtractionOutcome {
        status: RunStatus::Failed,
        error: Some("phase 1 not implemented yet".into()),
        handover: None,
    }
}

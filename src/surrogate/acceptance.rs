//! The surrogate's acceptance check, as a function of a campaign directory so it runs on the
//! synthetic stand-in now and on a real traction sweep later:
//! `check_traction_sweep(DIR, None)` trains, evaluates and judges.
//!
//! Criteria (docs/surrogate.md explains them):
//! - recogniser: test accuracy > majority baseline + 2 sqrt(b (1 - b) / n_test), i.e. more than
//!   two binomial standard errors of a classifier that is right with the baseline's rate b on
//!   the n_test test runs: a margin a constant answer reaches by chance in about 2 % of splits;
//! - surrogate: median test Fréchet distance below `frechet_bound_deg`, by default 10 % of the
//!   median peak |pitch| of the test runs.

use std::path::Path;

use super::data::load_campaign;
use super::model::{evaluate, train_models, Evaluation, SurrogateModel};
use crate::error::Error;
use crate::error::InputError;

/// The seed paper's sample size: the smallest traction sweep the check accepts.
pub const MIN_RUNS: usize = 120;

/// Default Fréchet bound as a fraction of the median peak |pitch|.
pub const DEFAULT_FRECHET_FRACTION: f64 = 0.10;

#[derive(Clone, Debug)]
pub struct AcceptanceReport {
    pub model: SurrogateModel,
    pub evaluation: Evaluation,
    pub accuracy_margin: f64,
    pub frechet_bound_deg: f64,
    pub recogniser_passes: bool,
    pub surrogate_passes: bool,
}

/// Two binomial standard errors of accuracy `baseline` over `n_test` runs.
pub fn required_margin(baseline: f64, n_test: usize) -> f64 {
    2.0 * (baseline * (1.0 - baseline) / n_test as f64).sqrt()
}

/// Train on `dir` and judge the result. `frechet_bound_deg`: None for the default bound.
pub fn check_traction_sweep(
    dir: &Path,
    frechet_bound_deg: Option<f64>,
) -> Result<AcceptanceReport, Error> {
    let ds = load_campaign(dir, None)?;
    if ds.len() < MIN_RUNS {
        return Err(Error::Input(InputError::new(
            "DIR",
            dir.display(),
            format!(
                "has {} ok runs; the check needs at least {MIN_RUNS}",
                ds.len()
            ),
        )));
    }
    let model = train_models(&ds)?;
    let ev = evaluate(&model, &ds)?;
    let margin = required_margin(ev.majority_baseline_accuracy, ev.test.rows);
    let bound = frechet_bound_deg.unwrap_or(DEFAULT_FRECHET_FRACTION * ev.median_peak_pitch_deg);
    Ok(AcceptanceReport {
        recogniser_passes: ev.test.recogniser_k_accuracy > ev.majority_baseline_accuracy + margin,
        surrogate_passes: ev.test.frechet_median_deg < bound,
        model,
        evaluation: ev,
        accuracy_margin: margin,
        frechet_bound_deg: bound,
    })
}

impl AcceptanceReport {
    pub fn to_text(&self) -> String {
        let e = &self.evaluation;
        format!(
            "recogniser test accuracy {:.3} vs majority baseline {:.3} + margin {:.3} ({} test runs): {}\n\
             surrogate median Frechet {:.3} deg (p90 {:.3}, max {:.3}) vs bound {:.3} deg: {}\n\
             status-sequence accuracy {:.3} (baseline {:.3}); recogniser sequence accuracy {:.3}\n\
             best epochs: recogniser K {}, sequence {}; surrogate pitch {}, sequence {}\n",
            e.test.recogniser_k_accuracy,
            e.majority_baseline_accuracy,
            self.accuracy_margin,
            e.test.rows,
            if self.recogniser_passes { "PASS" } else { "FAIL" },
            e.test.frechet_median_deg,
            e.test.frechet_p90_deg,
            e.test.frechet_max_deg,
            self.frechet_bound_deg,
            if self.surrogate_passes { "PASS" } else { "FAIL" },
            e.test.status_sequence_accuracy,
            e.sequence_majority_baseline_accuracy,
            e.test.recogniser_sequence_accuracy,
            self.model.recogniser_k.training.best_epoch,
            self.model.recogniser_sequence.training.best_epoch,
            self.model.surrogate_pitch.training.best_epoch,
            self.model.surrogate_sequence.training.best_epoch,
        )
    }
}

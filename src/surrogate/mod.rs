//! Status recognition and a neural surrogate trained on campaign results.
//!
//! - [`data`]: reads a campaign directory (Parquet parts, `pitch_history_deg` column) and splits
//!   it 70/20/10 with a seed.
//! - [`mlp`]: small ReLU perceptrons on candle (CPU), full-batch Adam, early stopping.
//! - [`model`]: the recogniser (pitch history -> traction-ratio class and status sequence) and
//!   the surrogate (inputs -> pitch history and status sequence); training, evaluation,
//!   prediction, the saved model file.
//! - [`frechet`]: the discrete Fréchet distance used to score predicted pitch histories.
//! - [`synthetic`], [`acceptance`]: a synthetic traction sweep and the acceptance check.
//!
//! See docs/surrogate.md.

pub mod acceptance;
pub mod data;
pub mod frechet;
pub mod mlp;
pub mod model;
pub mod spec;
pub mod synthetic;

use crate::error::InputError;

/// Why a surrogate command failed.
#[derive(Debug)]
pub enum SurrogateError {
    /// Bad input (campaign directory, spec, model file, assignment): exit code 2.
    Input(InputError),
    /// I/O or numerical failure: exit code 1.
    Io(String),
}

impl From<InputError> for SurrogateError {
    fn from(e: InputError) -> Self {
        SurrogateError::Input(e)
    }
}

impl std::fmt::Display for SurrogateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SurrogateError::Input(e) => write!(f, "{e}"),
            SurrogateError::Io(s) => write!(f, "{s}"),
        }
    }
}

impl std::error::Error for SurrogateError {}

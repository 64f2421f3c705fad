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

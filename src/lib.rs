//! airdrop-mc: Monte Carlo dispersion campaigns of cargo airdrops.
//!
//! Data flows one way: a [`scenario::Scenario`] (typed TOML) is validated once into a
//! [`model::Model`]; [`run::run`] simulates phase 1 (extraction) and phase 2 (line
//! straightening) with a reusable [`run::Workspace`] and returns one [`summary::Summary`];
//! campaigns ([`campaign`]) draw scenarios by dotted path, run them in parallel and stream the
//! summaries to Parquet ([`output`]). See ARCHITECTURE.md.

// Numerical kernels index several arrays in step; iterator chains would hide that.
#![allow(clippy::needless_range_loop)]

pub mod analytic;
pub mod bench;
pub mod campaign;
pub mod cli;
pub mod error;
pub mod file_metadata;
pub mod model;
pub mod outcome;
pub mod output;
pub mod pitch_history;
pub mod plot;
pub mod rare;
pub mod rng;
pub mod run;
pub mod scenario;
pub mod sensitivity;
pub mod solver;
pub mod summary;
pub mod surrogate;

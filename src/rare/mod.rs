//! Rare-event estimation: the probability of a failure event `g(x) < 0` far below what crude
//! Monte Carlo can reach, by subset simulation (Au and Beck 2001) and by importance sampling.
//!
//! Both methods work in standard normal space: every dispersed input has a coordinate
//! `u ~ N(0, 1)` that its distribution's inverse CDF maps to the physical value
//! ([`normal_space`]), so any distribution of `[dispersion]` works.
//! - [`metropolis`]: the modified (component-wise) Metropolis step that grows the chains.
//! - [`subset`]: intermediate thresholds, seeds and chains of one level; a driver over a closure.
//! - [`estimate`]: the probability, its coefficient of variation (with the correlation within
//!   chains) and its 95 % interval.
//! - [`importance`]: a shifted and scaled normal proposal, the weights, the estimate and the
//!   effective sample size.
//! - [`limit`]: the limit state `g` from a campaign's `limit = "FIELD < VALUE"`.
//! - [`campaign`]: the level loop of a `sampler = "subset"` campaign, rows on disk and resume.

pub mod campaign;
pub mod columns;
pub mod estimate;
pub mod importance;
pub mod limit;
pub mod metropolis;
pub mod normal_space;
pub mod spec;
pub mod subset;

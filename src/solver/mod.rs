//! Time integration: the one classic fixed-step RK4 both phases step with. It owns its stage
//! buffers; the equations stay with each phase (`model::extraction::dynamics`,
//! `model::line::chain`), which implement [`rk4::OdeSystem`].
pub mod rk4;

pub use rk4::{OdeSystem, Rk4, Stages};

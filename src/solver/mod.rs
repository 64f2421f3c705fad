//! Time integration: classic fixed-step RK4 that owns its workspace (phase 1 adds event location
//! on top of it, in `crate::model::extraction`).
pub mod rk4;

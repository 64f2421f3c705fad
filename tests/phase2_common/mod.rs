//! Helpers shared by the phase-2 integration tests.
#![allow(dead_code)]

use airdrop_mc::model::handover::HandOver;
use airdrop_mc::model::line::{self, LineModel, LineOutcome, LineWorkspace};
use airdrop_mc::model::wind::WindField;
use airdrop_mc::model::EnvModel;
use airdrop_mc::scenario::{paths, Scenario};

/// A plausible phase-1 end state for the heavy-cargo scenario until phase 1 exists (the brief's
/// hand-made hand-over): CG just aft of the sill, moving aft and down, chute 30 m aft of the
/// sill, (CA)_e = K m g / q with K = 0.2.
pub fn heavy_handover(s: &Scenario, env: &EnvModel) -> HandOver {
    let q = 0.5 * env.air.density_kgm3 * env.airspeed_mps.powi(2);
    HandOver {
        t_s: 2.0,
        cg_bay_m: [20.0, -1.5],
        cg_velocity_bay_mps: [12.0, -3.0],
        chute_bay_m: [47.4, 0.0],
        chute_drag_area_m2: 0.2 * s.payload.mass_kg * env.gravity_mps2 / q,
    }
}

pub fn with(s: &Scenario, sets: &[(&str, f64)]) -> Scenario {
    let mut s = s.clone();
    for (p, v) in sets {
        s = paths::set_f64(&s, p, *v).unwrap_or_else(|e| panic!("{e}"));
    }
    s
}

pub fn build(s: &Scenario) -> (EnvModel, LineModel) {
    let env = EnvModel::build(s).unwrap_or_else(|e| panic!("{e}"));
    let m = LineModel::build(s, &env).unwrap_or_else(|e| panic!("{e}"));
    (env, m)
}

/// One missile run (free deployment, calm air).
pub fn run_free(s: &Scenario) -> LineOutcome {
    let (env, m) = build(s);
    let mut ws = LineWorkspace::default();
    line::simulate(&m, &env, &WindField::calm(), None, &mut ws, None)
}

/// One heavy-cargo phase-2 run from `h`.
pub fn run_heavy(s: &Scenario, h: &HandOver) -> LineOutcome {
    let (env, m) = build(s);
    let mut ws = LineWorkspace::default();
    line::simulate(&m, &env, &WindField::calm(), Some(h), &mut ws, None)
}

pub fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

pub fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

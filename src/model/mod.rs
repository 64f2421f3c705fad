//! The physical model: validated, SI-unit parameters built once from a [`Scenario`].
//!
//! `Model::build` is the one place where inputs are checked for physical sense; every error
//! names the scenario path, the value and the rule.

pub mod atmosphere;
pub mod extraction;
pub mod handover;
pub mod line;
pub mod steps;
pub mod wind;

use crate::error::{check, InputError};
use crate::scenario::{DeploymentMode, Scenario};

/// Environment shared by both phases.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvModel {
    pub drop_altitude_m: f64,
    /// Aircraft (or missile) true airspeed.
    pub airspeed_mps: f64,
    /// Aircraft pitch ("flying angle"), rad.
    pub flying_angle_rad: f64,
    pub gravity_mps2: f64,
    /// Air at the drop altitude (phase 1 uses it throughout).
    pub air: atmosphere::Air,
    /// Wind parameters; the field itself is seeded per run by [`EnvModel::wind_field`].
    pub gust_max_mps: f64,
    pub gust_direction_deg: f64,
    pub gust_band_top_m: f64,
    pub random_wind_max_mps: f64,
    pub random_knot_spacing_s: f64,
}

impl EnvModel {
    pub fn build(s: &Scenario) -> Result<EnvModel, InputError> {
        let e = &s.environment;
        let drop_altitude_m = check::within(
            "environment.drop_altitude_m",
            e.drop_altitude_m,
            0.0,
            atmosphere::MAX_ALTITUDE_M,
        )?;
        let air = atmosphere::air(drop_altitude_m);
        let airspeed_mps = match (e.airspeed_kmh, e.mach) {
            (Some(v), None) => check::positive("environment.airspeed_kmh", v)? / 3.6,
            (None, Some(m)) => check::positive("environment.mach", m)? * air.speed_of_sound_mps,
            (Some(v), Some(_)) => {
                return Err(InputError::new(
                    "environment.airspeed_kmh",
                    v,
                    "give exactly one of environment.airspeed_kmh and environment.mach",
                ))
            }
            (None, None) => {
                return Err(InputError::new(
                    "environment.airspeed_kmh",
                    "(missing)",
                    "give exactly one of environment.airspeed_kmh and environment.mach",
                ))
            }
        };
        let flying_angle_deg = check::within(
            "environment.flying_angle_deg",
            e.flying_angle_deg,
            -30.0,
            30.0,
        )?;
        let gravity_mps2 = check::positive("environment.gravity_mps2", e.gravity_mps2)?;
        let w = &s.wind;
        let gust_max_mps = check::non_negative("wind.gust_max_mps", w.gust_max_mps)?;
        let gust_direction_deg = check::finite("wind.gust_direction_deg", w.gust_direction_deg)?;
        let gust_band_top_m = match w.gust_band_top_m {
            Some(h) => check::positive("wind.gust_band_top_m", h)?,
            None => drop_altitude_m.max(f64::MIN_POSITIVE),
        };
        let gust_max_mps = plausible_wind("wind.gust_max_mps", gust_max_mps)?;
        let random_wind_max_mps = plausible_wind(
            "wind.random_max_mps",
            check::non_negative("wind.random_max_mps", w.random_max_mps)?,
        )?;
        let random_knot_spacing_s =
            check::positive("wind.random_knot_spacing_s", w.random_knot_spacing_s)?;
        Ok(EnvModel {
            drop_altitude_m,
            airspeed_mps,
            flying_angle_rad: flying_angle_deg.to_radians(),
            gravity_mps2,
            air,
            gust_max_mps,
            gust_direction_deg,
            gust_band_top_m,
            random_wind_max_mps,
            random_knot_spacing_s,
        })
    }

    /// The run's wind field: a pure function of (run seed, t, h).
    pub fn wind_field(&self, run_seed: u64) -> wind::WindField {
        wind::WindField::new(
            self.gust_max_mps,
            self.gust_direction_deg,
            self.gust_band_top_m,
            self.random_wind_max_mps,
            self.random_knot_spacing_s,
            run_seed,
        )
    }

    /// [`EnvModel::wind_field`] made in place in `w` (its knot buffer reused), with knots
    /// tabulated up to `horizon_s` after the start of extraction.
    pub fn reset_wind_field(&self, w: &mut wind::WindField, run_seed: u64, horizon_s: f64) {
        w.reset(
            self.gust_max_mps,
            self.gust_direction_deg,
            self.gust_band_top_m,
            self.random_wind_max_mps,
            self.random_knot_spacing_s,
            run_seed,
            horizon_s,
        );
    }
}

/// The strongest wind a scenario may give (gust plateau or random bound): above any recorded
/// wind (the highest measured gust is 113 m/s; jet-stream cores reach about 100 m/s).
pub const MAX_WIND_MPS: f64 = 150.0;

fn plausible_wind(path: &str, v: f64) -> Result<f64, InputError> {
    if v <= MAX_WIND_MPS {
        return Ok(v);
    }
    Err(InputError::new(
        path,
        crate::error::show(v),
        format!("must be <= {MAX_WIND_MPS} m/s (above any wind recorded on Earth)"),
    ))
}

/// Everything a run needs, validated.
#[derive(Clone, Debug)]
pub struct Model {
    pub env: EnvModel,
    /// Phase 1; `None` for free deployment.
    pub extraction: Option<extraction::ExtractionModel>,
    /// Phase 2.
    pub line: line::LineModel,
    /// An analytic test function run instead of both phases (`[analytic]` scenarios).
    pub analytic: Option<crate::analytic::AnalyticModel>,
}

impl Model {
    /// Validate the scenario and derive the model. The single place inputs are checked.
    pub fn build(s: &Scenario) -> Result<Model, InputError> {
        let env = EnvModel::build(s)?;
        let extraction = match s.deployment.mode {
            DeploymentMode::AfterExtraction => Some(extraction::ExtractionModel::build(s, &env)?),
            DeploymentMode::Free => {
                if s.bay.is_some() || s.extraction.is_some() {
                    return Err(InputError::new(
                        "deployment.mode",
                        "free",
                        "a free deployment has no extraction: remove [bay] and [extraction]",
                    ));
                }
                if !s.payload.danger_points.is_empty() {
                    // Their clearance is watched in phase 1 only.
                    return Err(InputError::new(
                        "payload.danger_points",
                        format!("{} points", s.payload.danger_points.len()),
                        "a free deployment has no phase 1, where danger points are watched: remove them",
                    ));
                }
                None
            }
        };
        let line = line::LineModel::build(s, &env)?;
        let analytic = match &s.analytic {
            Some(a) => Some(crate::analytic::AnalyticModel::build(a)?),
            None => None,
        };
        Ok(Model {
            env,
            extraction,
            line,
            analytic,
        })
    }
}

//! Plausibility bounds of phase 1's inputs and its RK4 stability bound, checked once by
//! [`super::ExtractionModel::build`]. Each rule says what it protects: values outside them are
//! legal numbers whose runs would leave the model's domain (a CG on a face, a payload thinner
//! than a plank, a bay kilometres long) and report nonsense as a result.

use crate::error::{check, InputError};
use crate::model::EnvModel;
use crate::scenario::DangerPoint;

use super::geometry::Body;

/// RK4's stability bound on the imaginary axis (2 sqrt 2, rounded down), as phase 2's undamped
/// one: |lambda| dt <= 2.8 for the fastest rotation of the payload.
pub const RK4_LIMIT_PHASE1: f64 = 2.8;
/// The CG lies at least this fraction of the length from either face.
pub const CG_FACTOR_MARGIN: f64 = 0.05;
/// Length over height of the payload box lies in [1 / MAX_ASPECT, MAX_ASPECT].
pub const MAX_ASPECT: f64 = 10.0;
/// Every bay coordinate lies within this distance of the bay origin.
pub const MAX_BAY_EXTENT_M: f64 = 1000.0;
/// The steepest floor segment, |dy / dx| (45 deg: steeper is a wall, not a floor).
pub const MAX_FLOOR_SLOPE: f64 = 1.0;
/// The most danger points (each is two trace columns and a clearance per step).
pub const MAX_DANGER_POINTS: usize = 64;
/// The longest danger-point name (it names trace columns).
pub const MAX_DANGER_NAME_CHARS: usize = 64;

pub fn cg_factor(v: f64) -> Result<f64, InputError> {
    check::within(
        "payload.cg_factor",
        v,
        CG_FACTOR_MARGIN,
        1.0 - CG_FACTOR_MARGIN,
    )
    .map_err(|e| {
        InputError::new(
            e.path,
            e.value,
            format!(
                "{}: the CG lies inside the payload, at least {CG_FACTOR_MARGIN} of its length \
                 from either face (the box's contact and inertia model does not hold a CG on a face)",
                e.rule
            ),
        )
    })
}

pub fn aspect(length_m: f64, height_m: f64) -> Result<(), InputError> {
    let a = length_m / height_m;
    if (1.0 / MAX_ASPECT..=MAX_ASPECT).contains(&a) {
        return Ok(());
    }
    Err(InputError::new(
        "payload.length_m",
        length_m,
        format!(
            "length / height = {a:.4e} with payload.height_m = {height_m}: must lie in \
             [{}, {MAX_ASPECT}] (a rigid box on its bottom face, not a plank or a pole)",
            1.0 / MAX_ASPECT
        ),
    ))
}

/// Danger points: at most [`MAX_DANGER_POINTS`], unique non-empty names, inside the box
/// (body frame: x in [0, length], y in [0, height]).
pub fn danger_points(
    points: &[DangerPoint],
    length_m: f64,
    height_m: f64,
) -> Result<Vec<[f64; 2]>, InputError> {
    if points.len() > MAX_DANGER_POINTS {
        return Err(InputError::new(
            "payload.danger_points",
            format!("{} points", points.len()),
            format!("at most {MAX_DANGER_POINTS} danger points"),
        ));
    }
    let mut out = Vec::with_capacity(points.len());
    for (i, d) in points.iter().enumerate() {
        let name_path = format!("payload.danger_points.{i}.name");
        if d.name.is_empty() || d.name.chars().count() > MAX_DANGER_NAME_CHARS {
            return Err(InputError::new(
                name_path,
                format!("{:?}", d.name),
                format!(
                    "must have 1 to {MAX_DANGER_NAME_CHARS} characters (it names trace columns)"
                ),
            ));
        }
        if let Some(j) = points[..i].iter().position(|o| o.name == d.name) {
            return Err(InputError::new(
                name_path,
                format!("{:?}", d.name),
                format!("must be unique (danger point {j} has it; it names trace columns)"),
            ));
        }
        let inside = " (body frame: the point lies on or inside the payload box)";
        let x = check::within(
            &format!("payload.danger_points.{i}.x_m"),
            d.x_m,
            0.0,
            length_m,
        )
        .map_err(|e| InputError::new(e.path, e.value, format!("{}{inside}", e.rule)))?;
        let y = check::within(
            &format!("payload.danger_points.{i}.y_m"),
            d.y_m,
            0.0,
            height_m,
        )
        .map_err(|e| InputError::new(e.path, e.value, format!("{}{inside}", e.rule)))?;
        out.push([x, y]);
    }
    Ok(out)
}

/// Bay polyline coordinates within [`MAX_BAY_EXTENT_M`]; floor segments no steeper than
/// [`MAX_FLOOR_SLOPE`].
pub fn bay_polyline(
    s_x: &str,
    s_y: &str,
    xs: &[f64],
    ys: &[f64],
    floor: bool,
) -> Result<(), InputError> {
    let m = MAX_BAY_EXTENT_M;
    for (i, (&x, &y)) in xs.iter().zip(ys).enumerate() {
        for (p, v) in [(s_x, x), (s_y, y)] {
            if v.abs() > m {
                return Err(InputError::new(
                    format!("{p}.{i}"),
                    v,
                    format!("must lie in [-{m}, {m}] m (a cargo bay, not kilometres of it)"),
                ));
            }
        }
        if floor && i > 0 {
            let slope = (y - ys[i - 1]) / (x - xs[i - 1]);
            if slope.abs() > MAX_FLOOR_SLOPE {
                return Err(InputError::new(
                    format!("{s_y}.{i}"),
                    y,
                    format!(
                        "floor segment {} has slope {slope:.4}: |slope| must be <= \
                         {MAX_FLOOR_SLOPE} (45 deg; steeper is a wall, not a floor)",
                        i - 1
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// An upper bound on the payload's rotation rate, rad/s: a force per unit mass f (gravity plus
/// the chute's pull) applied up to r_max from the CG (the farthest corner) turns the box,
/// about the CG or about a corner, at |lambda|^2 <= f r_max / rho^2, rho^2 = I / m the squared
/// radius of gyration (about a corner the inertia only grows). The pull is K m g at the
/// nominal airspeed; a headwind of the gust plus the random wind's bound raises it by
/// ((V + w) / V)^2.
pub fn rotation_rate_bound(body: &Body, traction_ratio: f64, env: &EnvModel) -> f64 {
    let g = env.gravity_mps2;
    let v = env.airspeed_mps;
    let w = env.gust_max_mps + env.random_wind_max_mps;
    let pull = traction_ratio * g * ((v + w) / v).powi(2);
    let reach = body.cg_factor.max(1.0 - body.cg_factor) * body.length_m;
    let r_max = reach.hypot(0.5 * body.height_m);
    let rho2 = body.inertia_kgm2 / body.mass_kg;
    ((g + pull) * r_max / rho2).sqrt()
}

//! Phase 1: extraction of the payload from the cargo bay (docs/model.md, phase 1).
//!
//! A rigid rectangle on a polyline floor with unilateral rigid contact, Coulomb friction,
//! plastic impacts and a pull towards the extraction chute. The status (active contact set)
//! changes at events located inside the fixed RK4 step (docs/model.md).
//!
//! - this file: [`ExtractionModel::build`] (validation, the start on the floor) and [`simulate`];
//! - [`stepper`]: the phase as begin / step / finish;
//! - [`dynamics`]: applied forces, Kane's equations of the active set, y';
//! - [`events`]: event functions, their location inside a step, missed touches;
//! - [`transitions`]: impacts, the choice of the active set and friction states, projection;
//! - [`recording`]: summary quantities, status sequence, trace rows, the outcome;
//! - [`geometry`], [`contact`], [`kane`], [`bounds`]: the body and bay, contact kinematics,
//!   the equations' algebra, the step's stability bound (a second formulation, Newton-Euler,
//!   checks Kane's equations from the tests: `tests/phase1_common/newton_euler.rs`).

pub mod bounds;
pub mod contact;
pub mod dynamics;
pub mod events;
pub mod geometry;
pub mod kane;
pub mod recording;
pub mod stepper;
pub mod transitions;

pub use recording::{ExtractionOutcome, ExtractionTraceRow};
pub use stepper::{ExtractionStepper, Progress};

use crate::error::{check, InputError};
use crate::model::wind::WindField;
use crate::model::{steps, EnvModel};
use crate::outcome::Trace;
use crate::scenario::Scenario;
use crate::solver::Rk4;

use dynamics::State;
use geometry::{Body, Floor, V2};
use kane::Inertia;

/// Beyond a half turn of pitch the payload has turned through the floor or tumbled out of the
/// model's domain: the run ends `diverged`.
pub const MAX_PITCH_DEG: f64 = 180.0;

const REQUIRED: &str = "for deployment.mode = after_extraction";

/// Validated phase-1 parameters. Fields are public so tests can set up special cases
/// (airborne starts, contact off) directly.
#[derive(Clone, Debug, PartialEq)]
pub struct ExtractionModel {
    pub body: Body,
    pub floor: Floor,
    pub ceiling: Vec<V2>,
    /// Contact candidates (corner x segment, contact vertices), see [`contact::candidates`].
    /// A floor always has some; none (set by tests) is free flight.
    pub candidates: Vec<contact::Kind>,
    pub friction: f64,
    pub static_friction: f64,
    pub restitution: f64,
    /// Gravity in the bay frame, g (sin alpha, -cos alpha).
    pub gravity_bay_mps2: V2,
    pub gravity_mps2: f64,
    pub traction_ratio: f64,
    /// (CA)_e = K m g / (1/2 rho V^2): the chute's drag area.
    pub chute_drag_area_m2: f64,
    /// The chute point, bay frame: (x_S + L_e, y_chute).
    pub chute_bay_m: V2,
    pub airspeed_mps: f64,
    pub density_kgm3: f64,
    /// The wind is evaluated at the drop altitude throughout phase 1.
    pub drop_altitude_m: f64,
    pub danger_names: Vec<String>,
    pub dt_s: f64,
    pub time_limit_s: f64,
    pub after_clear_s: f64,
    /// The most grid steps the phase can take (ceil((time limit + after clear) / dt)); the
    /// loop ends the run `diverged` past [`steps::budget`] of it.
    pub max_steps: u64,
    /// Initial state (q, u): on the floor at the installation position, at rest.
    pub initial_q: [f64; 3],
    pub initial_u: [f64; 3],
}

fn polyline(s_x: &str, s_y: &str, xs: &[f64], ys: &[f64]) -> Result<Vec<V2>, InputError> {
    if xs.len() != ys.len() {
        return Err(InputError::new(
            s_y,
            format!("{} values", ys.len()),
            format!("must have as many values as {s_x} ({})", xs.len()),
        ));
    }
    if xs.len() < 2 {
        return Err(InputError::new(
            s_x,
            format!("{} values", xs.len()),
            "a polyline needs at least 2 points",
        ));
    }
    for (i, (&x, &y)) in xs.iter().zip(ys).enumerate() {
        check::finite(&format!("{s_x}.{i}"), x)?;
        check::finite(&format!("{s_y}.{i}"), y)?;
        if i > 0 && x <= xs[i - 1] {
            return Err(InputError::new(
                format!("{s_x}.{i}"),
                x,
                "x must increase strictly along the polyline (a function of x)",
            ));
        }
    }
    Ok(xs.iter().zip(ys).map(|(&x, &y)| V2::new(x, y)).collect())
}

impl ExtractionModel {
    pub fn build(s: &Scenario, env: &EnvModel) -> Result<Self, InputError> {
        let p = &s.payload;
        let mass_kg = check::positive("payload.mass_kg", p.mass_kg)?;
        let length_m = check::positive("payload.length_m", p.length_m)?;
        let height_m = check::positive(
            "payload.height_m",
            check::required("payload.height_m", p.height_m, REQUIRED)?,
        )?;
        let cg_factor =
            bounds::cg_factor(check::required("payload.cg_factor", p.cg_factor, REQUIRED)?)?;
        let x_install = check::finite(
            "payload.installation_position_m",
            check::required(
                "payload.installation_position_m",
                p.installation_position_m,
                REQUIRED,
            )?,
        )?;
        let inertia_kgm2 = match p.pitch_inertia_kgm2 {
            Some(i) => check::positive("payload.pitch_inertia_kgm2", i)?,
            None => mass_kg * (length_m * length_m + height_m * height_m) / 12.0,
        };
        bounds::aspect(length_m, height_m)?;
        let danger = bounds::danger_points(&p.danger_points, length_m, height_m)?;
        let bay = s.bay.as_ref().ok_or_else(|| {
            InputError::new("bay", "(missing)", format!("is required {REQUIRED}"))
        })?;
        let ex = s.extraction.as_ref().ok_or_else(|| {
            InputError::new("extraction", "(missing)", format!("is required {REQUIRED}"))
        })?;
        let friction = check::non_negative("bay.friction", bay.friction)?;
        let static_friction = check::finite("bay.static_friction", bay.static_friction)?;
        if static_friction < friction {
            return Err(InputError::new(
                "bay.static_friction",
                static_friction,
                format!("must be >= bay.friction ({friction})"),
            ));
        }
        let restitution = check::within("bay.restitution", bay.restitution, 0.0, 1.0)?;
        let floor_pts = polyline(
            "bay.floor_x_m",
            "bay.floor_y_m",
            &bay.floor_x_m,
            &bay.floor_y_m,
        )?;
        let ceiling = polyline(
            "bay.ceiling_x_m",
            "bay.ceiling_y_m",
            &bay.ceiling_x_m,
            &bay.ceiling_y_m,
        )?;
        bounds::bay_polyline(
            "bay.floor_x_m",
            "bay.floor_y_m",
            &bay.floor_x_m,
            &bay.floor_y_m,
            true,
        )?;
        bounds::bay_polyline(
            "bay.ceiling_x_m",
            "bay.ceiling_y_m",
            &bay.ceiling_x_m,
            &bay.ceiling_y_m,
            false,
        )?;
        let floor = Floor::new(floor_pts);
        let traction_ratio = check::non_negative("extraction.traction_ratio", ex.traction_ratio)?;
        let line_length_m = check::positive("extraction.line_length_m", ex.line_length_m)?;
        let dt_s = check::positive("solver.dt_s", s.solver.dt_s)?;
        let time_limit_s = check::positive("solver.time_limit_s", s.solver.time_limit_s)?;
        let after_clear_s = check::positive("solver.after_clear_s", s.solver.after_clear_s)?;
        // Phase 1 ends at most after_clear_s after a CLEAR no later than the time limit.
        let span_s = time_limit_s + after_clear_s;
        let (culprit, value) = if after_clear_s > time_limit_s {
            ("solver.after_clear_s", after_clear_s)
        } else {
            ("solver.dt_s", dt_s)
        };
        let max_steps = steps::check_step_count(
            culprit,
            value,
            span_s,
            dt_s,
            "phase 1 (solver.time_limit_s + solver.after_clear_s)",
        )?;

        // The bottom face must lie on one floor segment at the installation position.
        let body = Body::new(
            mass_kg,
            inertia_kgm2,
            length_m,
            height_m,
            cg_factor,
            &danger,
        );
        let seg = floor.segment_at(x_install);
        let (a, b) = (floor.points[seg], floor.points[seg + 1]);
        let t = floor.tangents[seg];
        let theta0 = t.y.atan2(t.x);
        let lead = V2::new(
            x_install,
            a.y + (b.y - a.y) * (x_install - a.x) / (b.x - a.x),
        );
        let trail = lead - t * length_m;
        let eps = 1e-9 * (1.0 + b.x.abs());
        if x_install < a.x - eps || x_install > b.x + eps || trail.x < a.x - eps {
            return Err(InputError::new(
                "payload.installation_position_m",
                x_install,
                format!(
                    "the whole bottom face (x from {:.4} to {:.4} m) must lie on one floor \
                     segment (segment {seg} spans {:.4} to {:.4} m)",
                    trail.x, lead.x, a.x, b.x
                ),
            ));
        }
        let cg = lead - geometry::rotate(theta0, body.corners_body_m[geometry::LEADING]);

        let q_dyn = 0.5 * env.air.density_kgm3 * env.airspeed_mps * env.airspeed_mps;
        let chute_drag_area_m2 = traction_ratio * mass_kg * env.gravity_mps2 / q_dyn;
        let rate = bounds::rotation_rate_bound(&body, traction_ratio, env);
        if dt_s * rate > bounds::RK4_LIMIT_PHASE1 {
            return Err(InputError::new(
                "solver.dt_s",
                dt_s,
                format!(
                    "exceeds phase 1's RK4 stability limit {:.6e} s: {} over the \
                     bound {rate:.6e} rad/s on the payload's rotation rate (gravity plus the \
                     traction ratio's pull with the strongest wind, on the farthest corner; \
                     docs/model.md)",
                    bounds::RK4_LIMIT_PHASE1 / rate,
                    bounds::RK4_LIMIT_PHASE1
                ),
            ));
        }
        let chute_y = match ex.chute_height_m {
            Some(h) => check::finite("extraction.chute_height_m", h)?,
            None => lead.y,
        };
        let chute_bay_m = V2::new(floor.sill().x + line_length_m, chute_y);
        let g = env.gravity_mps2;
        let alpha = env.flying_angle_rad;
        let candidates = contact::candidates(&floor);
        Ok(ExtractionModel {
            body,
            floor,
            ceiling,
            candidates,
            friction,
            static_friction,
            restitution,
            gravity_bay_mps2: V2::new(g * alpha.sin(), -g * alpha.cos()),
            gravity_mps2: g,
            traction_ratio,
            chute_drag_area_m2,
            chute_bay_m,
            airspeed_mps: env.airspeed_mps,
            density_kgm3: env.air.density_kgm3,
            drop_altitude_m: env.drop_altitude_m,
            danger_names: p.danger_points.iter().map(|d| d.name.clone()).collect(),
            dt_s,
            time_limit_s,
            after_clear_s,
            max_steps,
            initial_q: [cg.x, cg.y, theta0],
            initial_u: [0.0; 3],
        })
    }

    pub fn inertia(&self) -> Inertia {
        Inertia {
            mass_kg: self.body.mass_kg,
            inertia_kgm2: self.body.inertia_kgm2,
            friction: self.friction,
        }
    }

    /// Mechanical energy (kinetic + potential in the bay-frame gravity), J.
    pub fn energy_j(&self, y: &[f64; 6]) -> f64 {
        let b = &self.body;
        0.5 * b.mass_kg * (y[3] * y[3] + y[4] * y[4]) + 0.5 * b.inertia_kgm2 * y[5] * y[5]
            - b.mass_kg * (self.gravity_bay_mps2.x * y[0] + self.gravity_bay_mps2.y * y[1])
    }
}

/// Buffers reused across runs by one thread.
#[derive(Clone, Debug, Default)]
pub struct ExtractionWorkspace {
    /// The event functions at the start and at the end of the current step.
    ev_start: Vec<f64>,
    ev_end: Vec<f64>,
    rk: Rk4<State>,
}

/// Phase 1 of one run: [`ExtractionStepper`]'s begin, steps until the phase ends, finish.
pub fn simulate(
    model: &ExtractionModel,
    wind: &WindField,
    ws: &mut ExtractionWorkspace,
    trace: Option<&mut Trace<ExtractionTraceRow>>,
) -> ExtractionOutcome {
    let mut run = ExtractionStepper::begin(model, wind, ws, trace);
    while run.step() == Progress::Running {}
    run.finish()
}

//! Phase 1: extraction of the payload from the cargo bay (docs/model.md, phase 1).
//!
//! A rigid rectangle on a polyline floor with unilateral rigid contact, Coulomb friction,
//! plastic impacts and a pull towards the extraction chute. The status (active contact set)
//! changes at events located inside the fixed RK4 step; see `events.rs` and docs/model.md.

pub mod bounds;
pub mod contact;
pub mod events;
pub mod geometry;
pub mod kane;
pub mod newton_euler;

use crate::error::{check, InputError};
use crate::model::handover::HandOver;
use crate::model::wind::WindField;
use crate::model::{steps, EnvModel};
use crate::run::{RunStatus, Trace};
use crate::scenario::Scenario;
use crate::solver::Rk4;
use crate::summary::Summary;

use events::{clear_slot, split, Dyn, EventEval, Rhs, State, GAP_TOUCH_M, MAX_EVENTS_PER_STEP};
use geometry::{body_axes, clearance, clearance_with_gradient, perp, rotate_with, Body, Floor, V2};
use kane::{ActiveSet, Inertia};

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
    /// Contact on (always, except in tests of free flight).
    pub contacts_enabled: bool,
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
            contacts_enabled: true,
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
    ev_start: Vec<f64>,
    ev_end: Vec<f64>,
    rk: Rk4<State>,
}

/// One traced instant of phase 1.
#[derive(Clone, Debug, PartialEq)]
pub struct ExtractionTraceRow {
    pub t_s: f64,
    pub x_m: f64,
    pub y_m: f64,
    pub theta_deg: f64,
    pub vx_mps: f64,
    pub vy_mps: f64,
    pub pitch_rate_dps: f64,
    pub pitch_accel_dps2: f64,
    pub status: &'static str,
    /// The row is an event (a status change or an impact), not a grid step.
    pub event: bool,
    /// Danger points' bay-frame positions, in scenario order.
    pub danger_points_m: Vec<[f64; 2]>,
}

/// What phase 1 returns.
#[derive(Clone, Debug, PartialEq)]
pub struct ExtractionOutcome {
    pub status: RunStatus,
    pub error: Option<String>,
    /// The end state for phase 2 (`None` unless the payload departed).
    pub handover: Option<HandOver>,
    pub status_sequence: Vec<&'static str>,
    pub status_change_times_s: Vec<f64>,
    pub departure_time_s: Option<f64>,
    pub pitch_at_departure_deg: Option<f64>,
    pub max_pitch_deg: f64,
    pub max_pitch_rate_dps: f64,
    pub clear_time_s: Option<f64>,
    pub exit_velocity_mps: Option<f64>,
    pub danger_clearance_m: Option<f64>,
    pub danger_point: Option<String>,
    pub danger_time_s: Option<f64>,
    /// Final state (x, y, theta, x', y', theta') and time.
    pub final_state: [f64; 6],
    pub end_time_s: f64,
    /// Number of events handled, the most in one grid step, and grid steps taken.
    pub events: usize,
    pub max_events_per_step: usize,
    pub steps: u64,
}

impl ExtractionOutcome {
    /// Write the phase-1 fields of the summary.
    pub fn fill_summary(&self, s: &mut Summary) {
        s.status_sequence = Some(self.status_sequence.join(">"));
        s.status_change_times_s = self.status_change_times_s.clone();
        s.departure_time_s = self.departure_time_s;
        s.max_pitch_deg = Some(self.max_pitch_deg);
        s.pitch_at_departure_deg = self.pitch_at_departure_deg;
        s.max_pitch_rate_dps = Some(self.max_pitch_rate_dps);
        s.exit_velocity_mps = self.exit_velocity_mps;
        s.danger_clearance_m = self.danger_clearance_m;
        s.danger_point = self.danger_point.clone();
        s.danger_time_s = self.danger_time_s;
    }
}

/// Accumulates the summary quantities (sampled at steps and events).
struct Recorder<'a> {
    m: &'a ExtractionModel,
    out: ExtractionOutcome,
    /// Index of the danger point of the smallest clearance (its name is copied at the end,
    /// so the step loop allocates nothing).
    danger_index: Option<usize>,
}

impl Recorder<'_> {
    fn sample(&mut self, t: f64, y: &State) {
        let o = &mut self.out;
        o.max_pitch_deg = o.max_pitch_deg.max(y[2].to_degrees().abs());
        o.max_pitch_rate_dps = o.max_pitch_rate_dps.max(y[5].to_degrees().abs());
        let c = V2::new(y[0], y[1]);
        let axes = body_axes(y[2]);
        for (i, b) in self.m.body.danger_body_m.iter().enumerate() {
            let p = c + rotate_with(axes, *b);
            let d = clearance(&self.m.ceiling, p);
            if o.danger_clearance_m.is_none_or(|m| d < m) {
                o.danger_clearance_m = Some(d);
                self.danger_index = Some(i);
                o.danger_time_s = Some(t);
            }
        }
    }

    /// Extrema between two samples: a step of RK4 carries position and velocity at both ends,
    /// so each danger point's path over the step is the cubic Hermite interpolant of those
    /// (error O(h^4), the integrator's own order), and so is the pitch. A clearance whose
    /// slope goes from closing to opening inside the step has its minimum located on that
    /// cubic (bisection on the slope's sign; a clearance that dips and recovers between two
    /// closing ends is not searched); every root of the cubic's derivative (a quadratic) inside
    /// the step is a pitch extremum, and that quadratic's vertex a pitch-rate extremum. Without this the
    /// extrema are grid samples, wrong by up to 1/2 f'' (h/2)^2 (240 h^2 m for a danger point
    /// passing the door edge at 30 m/s), which would bind the step. Velocities must be the
    /// ones inside the step: at an event, the state before the impact.
    fn sample_between(&mut self, t0: f64, y0: &State, t1: f64, y1: &State) {
        let h = t1 - t0;
        if h <= 0.0 {
            return;
        }
        // Pitch: theta(s) = H(s) on [0, 1]; h theta'(s) = dH/ds is a quadratic a s^2 + b s + c.
        let (p0, p1, m0, m1) = (y0[2], y1[2], h * y0[5], h * y1[5]);
        let a = 6.0 * p0 + 3.0 * m0 - 6.0 * p1 + 3.0 * m1;
        let b = -6.0 * p0 - 4.0 * m0 + 6.0 * p1 - 2.0 * m1;
        let c = m0;
        // Every root inside the step (the rate may also dip through zero and back).
        for s in quadratic_roots_in_unit(a, b, c).into_iter().flatten() {
            let th = hermite(p0, m0, p1, m1, s);
            self.out.max_pitch_deg = self.out.max_pitch_deg.max(th.to_degrees().abs());
        }
        // Pitch rate: the quadratic's vertex, when inside the step (O(h^3): one order below
        // the position's, still far below the grid sample's O(h^2)).
        if a != 0.0 {
            let s = -b / (2.0 * a);
            if s > 0.0 && s < 1.0 {
                let rate = ((a * s + b) * s + c) / h;
                self.out.max_pitch_rate_dps =
                    self.out.max_pitch_rate_dps.max(rate.to_degrees().abs());
            }
        }
        let body = &self.m.body;
        let (c0, c1) = (V2::new(y0[0], y0[1]), V2::new(y1[0], y1[1]));
        let (v0, v1) = (V2::new(y0[3], y0[4]), V2::new(y1[3], y1[4]));
        let (axes0, axes1) = (body_axes(y0[2]), body_axes(y1[2]));
        for (i, b) in body.danger_body_m.iter().enumerate() {
            let (r0, r1) = (rotate_with(axes0, *b), rotate_with(axes1, *b));
            let (p0, p1) = (c0 + r0, c1 + r1);
            let (m0, m1) = ((v0 + perp(r0) * y0[5]) * h, (v1 + perp(r1) * y1[5]) * h);
            let slope = |s: f64| {
                let p = hermite_v(p0, m0, p1, m1, s);
                let (_, g) = clearance_with_gradient(&self.m.ceiling, p);
                g.dot(&hermite_v_ds(p0, m0, p1, m1, s))
            };
            if !(slope(0.0) < 0.0 && slope(1.0) > 0.0) {
                continue;
            }
            // 60 halvings bring the bracket to 1e-18 of the step: below round-off of s.
            let (mut lo, mut hi) = (0.0f64, 1.0f64);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if slope(mid) < 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let s = 0.5 * (lo + hi);
            let d = clearance(&self.m.ceiling, hermite_v(p0, m0, p1, m1, s));
            if self.out.danger_clearance_m.is_none_or(|m| d < m) {
                self.out.danger_clearance_m = Some(d);
                self.danger_index = Some(i);
                self.out.danger_time_s = Some(t0 + s * h);
            }
        }
    }

    fn push_status(&mut self, name: &'static str, t: f64) {
        if self.out.status_sequence.last() != Some(&name) {
            self.out.status_sequence.push(name);
            self.out.status_change_times_s.push(t);
        }
    }
}

/// Cubic Hermite interpolant on s in [0, 1] from values p0, p1 and end slopes m0, m1 (slopes
/// per unit s, i.e. the time derivative times the step).
fn hermite(p0: f64, m0: f64, p1: f64, m1: f64, s: f64) -> f64 {
    let (s2, s3) = (s * s, s * s * s);
    (2.0 * s3 - 3.0 * s2 + 1.0) * p0
        + (s3 - 2.0 * s2 + s) * m0
        + (-2.0 * s3 + 3.0 * s2) * p1
        + (s3 - s2) * m1
}

fn hermite_v(p0: V2, m0: V2, p1: V2, m1: V2, s: f64) -> V2 {
    V2::new(
        hermite(p0.x, m0.x, p1.x, m1.x, s),
        hermite(p0.y, m0.y, p1.y, m1.y, s),
    )
}

/// d/ds of [`hermite_v`].
fn hermite_v_ds(p0: V2, m0: V2, p1: V2, m1: V2, s: f64) -> V2 {
    let s2 = s * s;
    p0 * (6.0 * s2 - 6.0 * s)
        + m0 * (3.0 * s2 - 4.0 * s + 1.0)
        + p1 * (-6.0 * s2 + 6.0 * s)
        + m1 * (3.0 * s2 - 2.0 * s)
}

/// Real roots of a s^2 + b s + c in (0, 1).
fn quadratic_roots_in_unit(a: f64, b: f64, c: f64) -> [Option<f64>; 2] {
    let inside = |s: f64| (s > 0.0 && s < 1.0).then_some(s);
    if a.abs() <= 1e-14 * (b.abs() + c.abs()) {
        return [if b != 0.0 { inside(-c / b) } else { None }, None];
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return [None, None];
    }
    // The stable pair: q = -(b + sign(b) sqrt(disc)) / 2, roots q / a and c / q.
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    [inside(q / a), if q != 0.0 { inside(c / q) } else { None }]
}

#[allow(clippy::too_many_arguments)]
fn trace_row(
    m: &ExtractionModel,
    d: &Dyn,
    set: &ActiveSet,
    t: f64,
    y: &State,
    status: &'static str,
    event: bool,
    trace: &mut Option<&mut Trace<ExtractionTraceRow>>,
) {
    if let Some(tr) = trace.as_deref_mut() {
        let acc = d.solve(set, t, y).acc;
        let c = V2::new(y[0], y[1]);
        tr.rows.push(ExtractionTraceRow {
            t_s: t,
            x_m: y[0],
            y_m: y[1],
            theta_deg: y[2].to_degrees(),
            vx_mps: y[3],
            vy_mps: y[4],
            pitch_rate_dps: y[5].to_degrees(),
            pitch_accel_dps2: acc[2].to_degrees(),
            status,
            event,
            danger_points_m: m
                .body
                .danger_body_m
                .iter()
                .map(|b| {
                    let p = m.body.point(c, y[2], *b);
                    [p.x, p.y]
                })
                .collect(),
        });
    }
}

pub fn simulate(
    model: &ExtractionModel,
    _env: &EnvModel,
    wind: &WindField,
    ws: &mut ExtractionWorkspace,
    mut trace: Option<&mut Trace<ExtractionTraceRow>>,
) -> ExtractionOutcome {
    let d = Dyn::new(model, wind);
    let nslots = clear_slot(model.candidates.len()) + 1;
    for b in [&mut ws.ev_start, &mut ws.ev_end] {
        b.clear();
        b.resize(nslots, 0.0);
    }
    let q0 = model.initial_q;
    let u0 = model.initial_u;
    let mut y: State = [q0[0], q0[1], q0[2], u0[0], u0[1], u0[2]];
    let mut rec = Recorder {
        m: model,
        out: ExtractionOutcome {
            status: RunStatus::Ok,
            error: None,
            handover: None,
            status_sequence: Vec::new(),
            status_change_times_s: Vec::new(),
            departure_time_s: None,
            pitch_at_departure_deg: None,
            max_pitch_deg: 0.0,
            max_pitch_rate_dps: 0.0,
            clear_time_s: None,
            exit_velocity_mps: None,
            danger_clearance_m: None,
            danger_point: None,
            danger_time_s: None,
            final_state: y,
            end_time_s: 0.0,
            events: 0,
            max_events_per_step: 0,
            steps: 0,
        },
        danger_index: None,
    };
    let fail = |mut rec: Recorder, t: f64, y: &State, why: String| {
        rec.out.danger_point = rec.danger_index.map(|i| model.danger_names[i].clone());
        rec.out.status = RunStatus::Diverged;
        rec.out.error = Some(why);
        rec.out.final_state = *y;
        rec.out.end_time_s = t;
        rec.out
    };
    let last_vertex = model.floor.points.len() - 1;
    let name_of = |set: &ActiveSet, cleared: bool| {
        events::status_name(set, last_vertex, |s| model.floor.is_horizontal(s), cleared)
    };
    let mut set = match d.select(0.0, &mut y, false) {
        Ok(s) => s,
        Err(e) => return fail(rec, 0.0, &y, e),
    };
    let mut cleared = set.len == 0 && d.corners_aft_of_sill(&split(&y).0) < 0.0;
    let mut status = name_of(&set, cleared);
    rec.push_status(status, 0.0);
    if cleared {
        rec.out.clear_time_s = Some(0.0);
        rec.out.exit_velocity_mps = Some(y[3].hypot(y[4]));
    }
    let mut in_contact = set.len > 0;
    if !in_contact && model.contacts_enabled {
        rec.out.departure_time_s = Some(0.0);
        rec.out.pitch_at_departure_deg = Some(y[2].to_degrees());
    }
    rec.sample(0.0, &y);
    trace_row(model, &d, &set, 0.0, &y, status, false, &mut trace);
    let every = trace.as_ref().map_or(1, |t| t.every_steps.max(1)) as u64;
    let dt = model.dt_s;
    let budget = steps::budget(model.max_steps);
    let mut t = 0.0f64;
    let mut k: u64 = 0;
    let mut slid_forward = false;
    // The event functions and the first RK4 stage at (t, y) under `set`, when already known:
    // a step without an event ends with them evaluated at its (projected) end state.
    let mut start_known = false;
    let mut ev_start = EventEval::default();
    loop {
        let t_end = match rec.out.clear_time_s {
            Some(tc) => tc + model.after_clear_s,
            None => model.time_limit_s,
        };
        if t >= t_end {
            break;
        }
        let t_to = ((k + 1) as f64 * dt).min(t_end);
        let mut n_events = 0;
        let mut projected = false;
        while t < t_to {
            let h = t_to - t;
            if !start_known {
                ev_start = d.events(&set, cleared, t, &y, &mut ws.ev_start);
            }
            // The first stage, shared by the step and by every sub-step that locates an
            // event in it.
            match &ev_start.derivative {
                Some(k1) => ws.rk.set_first_stage(k1),
                None => ws.rk.first_stage(&mut Rhs { d: &d, set: &set }, t, &y),
            }
            let mut y1 = y;
            if !ws.rk.advance(&mut Rhs { d: &d, set: &set }, t, &mut y1, h) {
                return fail(
                    rec,
                    t,
                    &y,
                    format!("non-finite state in the step from t = {t} s"),
                );
            }
            // Remove the step's drift off the constraints before judging its end, so that the
            // end's event functions are the next step's start ones.
            d.project(&set, &mut y1, false);
            let ev_end = d.events(&set, cleared, t_to, &y1, &mut ws.ev_end);
            let mut best: Option<(f64, usize)> = None;
            for slot in 0..nslots {
                let (f0, f1) = (ws.ev_start[slot], ws.ev_end[slot]);
                // A function already negative at the start (round-off, or drift of a
                // constraint inside a long step) triggers only if it gets worse.
                if f1 < 0.0 && (f0 >= 0.0 || f1 < f0 - GAP_TOUCH_M) {
                    let hs = events::locate(&d, &mut ws.rk, &set, cleared, t, &y, h, slot, f0, f1);
                    if best.is_none_or(|(b, _)| hs < b) {
                        best = Some((hs, slot));
                    }
                }
            }
            if let Some((hs, slot)) = d.missed_touch(
                &mut ws.rk,
                &set,
                cleared,
                t,
                &y,
                &y1,
                h,
                &ev_start,
                &ev_end,
                &ws.ev_start,
            ) {
                if best.is_none_or(|(b, _)| hs < b) {
                    best = Some((hs, slot));
                }
            }
            let Some((hs, slot)) = best else {
                rec.sample_between(t, &y, t_to, &y1);
                y = y1;
                t = t_to;
                std::mem::swap(&mut ws.ev_start, &mut ws.ev_end);
                ev_start = ev_end;
                start_known = true;
                projected = true;
                break;
            };
            start_known = false;
            n_events += 1;
            rec.out.events += 1;
            rec.out.max_events_per_step = rec.out.max_events_per_step.max(n_events);
            if n_events > MAX_EVENTS_PER_STEP {
                return fail(
                    rec,
                    t,
                    &y,
                    format!("more than {MAX_EVENTS_PER_STEP} events in the step ending at t = {t_to} s (Zeno)"),
                );
            }
            let mut ye = if hs >= h {
                y1
            } else {
                d.sub_step(&mut ws.rk, &set, t, &y, hs)
            };
            let te = if hs >= h { t_to } else { t + hs };
            if !ye.iter().all(|v| v.is_finite()) {
                return fail(rec, te, &ye, format!("non-finite state at t = {te} s"));
            }
            rec.sample_between(t, &y, te, &ye);
            rec.sample(te, &ye);
            if slot == clear_slot(model.candidates.len()) {
                cleared = true;
            } else {
                // The drift of the old constraints inside the step belongs to the old status:
                // remove it before deciding the new one.
                d.project(&set, &mut ye, false);
                set = match d.select(te, &mut ye, n_events >= events::PLASTIC_AFTER_EVENTS) {
                    Ok(s) => s,
                    Err(e) => return fail(rec, te, &ye, e),
                };
                // Within RANGE_TOL_M: the S-leaves-the-face transfer puts the trailing
                // corner at the sill up to round-off.
                cleared =
                    set.len == 0 && d.corners_aft_of_sill(&split(&ye).0) < events::RANGE_TOL_M;
            }
            if cleared && rec.out.clear_time_s.is_none() {
                rec.out.clear_time_s = Some(te);
                rec.out.exit_velocity_mps = Some(ye[3].hypot(ye[4]));
            }
            if in_contact && set.len == 0 {
                rec.out.departure_time_s = Some(te);
                rec.out.pitch_at_departure_deg = Some(ye[2].to_degrees());
            } else if set.len > 0 {
                rec.out.departure_time_s = None;
                rec.out.pitch_at_departure_deg = None;
            }
            in_contact = set.len > 0;
            status = name_of(&set, cleared);
            rec.push_status(status, te);
            y = ye;
            t = te;
            rec.sample(t, &y);
            trace_row(model, &d, &set, t, &y, status, true, &mut trace);
            if cleared && rec.out.clear_time_s == Some(te) {
                // The end of the phase moved: recompute the step's end.
                break;
            }
        }
        if t < t_to {
            // Left early (CLEAR moved the end): finish this grid step from the event.
            continue;
        }
        if !projected {
            // The step ended at an event: its state was projected by the new status already;
            // this removes nothing but round-off, and the event functions are re-evaluated.
            d.project(&set, &mut y, false);
            start_known = false;
        }
        k += 1;
        rec.out.steps = k;
        rec.sample(t, &y);
        if k > budget {
            return fail(
                rec,
                t,
                &y,
                format!(
                    "phase 1 took more than {budget} steps (its bound from the time limit, \
                     after-clear time and step) without ending, at t = {t} s"
                ),
            );
        }
        if rec.out.max_pitch_deg > MAX_PITCH_DEG {
            let pitch = rec.out.max_pitch_deg;
            return fail(
                rec,
                t,
                &y,
                format!(
                    "the payload pitched {pitch:.1} deg by t = {t:.3} s, beyond a half turn: \
                     it has left phase 1's model (a rigid box on the floor pulled along its \
                     line), and its results would be nonsense"
                ),
            );
        }
        if k.is_multiple_of(every) {
            trace_row(model, &d, &set, t, &y, status, false, &mut trace);
        }
        // The floor ends forward at its first point (the forward bulkhead): a payload whose
        // pull does not beat gravity along a nose-down floor slides there and stays aboard.
        if !cleared && model.contacts_enabled && d.forward_of_floor(&split(&y).0) {
            slid_forward = true;
            break;
        }
    }
    rec.out.final_state = y;
    rec.out.end_time_s = t;
    rec.out.danger_point = rec.danger_index.map(|i| model.danger_names[i].clone());
    if rec.out.clear_time_s.is_some() {
        rec.out.handover = Some(HandOver {
            t_s: t,
            cg_bay_m: [y[0], y[1]],
            cg_velocity_bay_mps: [y[3], y[4]],
            chute_bay_m: [model.chute_bay_m.x, model.chute_bay_m.y],
            chute_drag_area_m2: model.chute_drag_area_m2,
        });
    } else {
        rec.out.status = RunStatus::NoExit;
        let moved = (y[0] - q0[0]).hypot(y[1] - q0[1]);
        let why = if slid_forward {
            format!(
                "the payload slid forward to the forward end of the floor at t = {t:.3} s: the \
                 pull (traction ratio {}) does not beat gravity along the nose-down floor",
                model.traction_ratio
            )
        } else if moved < 1e-9 && model.traction_ratio <= model.static_friction {
            format!(
                "the payload never moved: static friction holds it (traction ratio {} <= \
                 static friction {})",
                model.traction_ratio, model.static_friction
            )
        } else {
            format!(
                "the payload is still aboard at the time limit {} s (status {status}, moved {moved:.3} m)",
                model.time_limit_s
            )
        };
        rec.out.error = Some(why);
    }
    rec.out
}

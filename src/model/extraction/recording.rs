//! What phase 1 records: the summary quantities sampled at steps and events (with the
//! extrema between them on the step's cubic), the status sequence, and the trace rows.

use super::dynamics::{Dyn, State};
use super::geometry::{body_axes, clearance, clearance_with_gradient, perp, rotate_with, V2};
use super::kane::ActiveSet;
use super::ExtractionModel;
use crate::model::handover::HandOver;
use crate::outcome::Phase1Status;
use crate::outcome::{RunStatus, Trace};
use crate::summary::Summary;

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
    pub status: Phase1Status,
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
    pub status_sequence: Vec<Phase1Status>,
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
    /// Write the phase-1 fields of the summary. The status sequence and its times are what
    /// happened, whatever the status; the other fields are extrema and values of a complete
    /// phase 1, so a phase that did not end ok (`no_exit`, `diverged`) leaves them null rather
    /// than a maximum over a truncated run (a stuck payload's pitch of 0 is no pitch of an
    /// extraction).
    pub fn fill_summary(&self, s: &mut Summary) {
        s.status_sequence = Some(Phase1Status::sequence_name(&self.status_sequence));
        s.status_change_times_s = self.status_change_times_s.clone();
        if self.status != RunStatus::Ok {
            return;
        }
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
pub(super) struct Recorder<'a> {
    m: &'a ExtractionModel,
    pub(super) out: ExtractionOutcome,
    /// Index of the danger point of the smallest clearance (its name is copied at the end,
    /// so the step loop allocates nothing).
    danger_index: Option<usize>,
}

impl<'a> Recorder<'a> {
    /// Nothing recorded yet, the state `y` at t = 0.
    pub(super) fn new(m: &'a ExtractionModel, y: &State) -> Self {
        Recorder {
            m,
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
                final_state: *y,
                end_time_s: 0.0,
                events: 0,
                max_events_per_step: 0,
                steps: 0,
            },
            danger_index: None,
        }
    }

    /// The phase ends at (t, y): the final state, and the name of the closest danger point
    /// (copied only now, so the step loop allocates nothing).
    pub(super) fn end(&mut self, t: f64, y: &State) {
        self.out.final_state = *y;
        self.out.end_time_s = t;
        self.out.danger_point = self.danger_index.map(|i| self.m.danger_names[i].clone());
    }

    /// The run fails at (t, y): status `diverged`, with the reason.
    pub(super) fn fail(&mut self, t: f64, y: &State, why: String) {
        self.end(t, y);
        self.out.status = RunStatus::Diverged;
        self.out.error = Some(why);
    }

    pub(super) fn sample(&mut self, t: f64, y: &State) {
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
    pub(super) fn sample_between(&mut self, t0: f64, y0: &State, t1: f64, y1: &State) {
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

    pub(super) fn push_status(&mut self, name: Phase1Status, t: f64) {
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
pub(super) fn trace_row(
    m: &ExtractionModel,
    d: &Dyn,
    set: &ActiveSet,
    t: f64,
    y: &State,
    status: Phase1Status,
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

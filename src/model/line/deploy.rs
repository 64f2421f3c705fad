//! Deployment bookkeeping between RK4 steps: the initial states (after extraction and free),
//! nodes leaving the bag (checked once per full step), line stretch, and the bow ratio.

use crate::model::handover::HandOver;
use crate::model::wind::WindField;
use crate::model::EnvModel;

use super::params::{LineModel, Start};
use super::LineWorkspace;

/// Positions and velocities of payload, bag and pilot at t = 0, the bridle rest length, the
/// pilot's full drag area and the wind-time offset.
pub struct InitialState {
    pub payload: ([f64; 2], [f64; 2]),
    pub bag: ([f64; 2], [f64; 2]),
    pub pilot: ([f64; 2], [f64; 2]),
    pub bridle_l0_m: f64,
    pub pilot_drag_area_m2: f64,
    pub wind_t0_s: f64,
}

fn rotate(a: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = a.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// The initial state of docs/model.md phase 2, "Initial state".
pub fn initial_state(
    m: &LineModel,
    env: &EnvModel,
    wind: &WindField,
    start: Option<&HandOver>,
) -> Result<InitialState, String> {
    match (m.start, start) {
        (Start::AfterExtraction { .. }, None) => Err(
            "phase 2 after extraction needs phase 1's hand-over state, and there is none".into(),
        ),
        (Start::Free { .. }, Some(_)) => {
            Err("a free deployment takes no hand-over state from phase 1".into())
        }
        (Start::AfterExtraction { .. }, Some(h)) => {
            // Bay frame (x aft, y up, floor origin) to ground frame (x forward, y up): flip x,
            // rotate by the aircraft's pitch, floor origin at the drop altitude; the aircraft
            // flies level at the airspeed, so velocities add (V, 0).
            let fa = env.flying_angle_rad;
            let pos = |b: [f64; 2]| {
                let r = rotate(fa, [-b[0], b[1]]);
                [r[0], env.drop_altitude_m + r[1]]
            };
            let vel = |b: [f64; 2]| {
                let r = rotate(fa, [-b[0], b[1]]);
                [env.airspeed_mps + r[0], r[1]]
            };
            let p0 = pos(h.cg_bay_m);
            let v0 = vel(h.cg_velocity_bay_mps);
            let pp = pos(h.chute_bay_m);
            let vp = [env.airspeed_mps, 0.0];
            let (dx, dy) = (pp[0] - p0[0], pp[1] - p0[1]);
            let d = (dx * dx + dy * dy).sqrt();
            if d.is_nan() || d <= m.bag_gap_m || !d.is_finite() {
                return Err(format!(
                    "hand-over: the pilot chute is {d} m from the payload, not beyond the bag gap {} m",
                    m.bag_gap_m
                ));
            }
            let u = [dx / d, dy / d];
            let pb = [p0[0] + m.bag_gap_m * u[0], p0[1] + m.bag_gap_m * u[1]];
            let bridle = ((pp[0] - pb[0]).powi(2) + (pp[1] - pb[1]).powi(2)).sqrt();
            if !h.chute_drag_area_m2.is_finite() || h.chute_drag_area_m2 < 0.0 {
                return Err(format!(
                    "hand-over: chute drag area {} m^2 is not a finite non-negative number",
                    h.chute_drag_area_m2
                ));
            }
            Ok(InitialState {
                payload: (p0, v0),
                bag: (pb, v0),
                pilot: (pp, vp),
                bridle_l0_m: bridle,
                pilot_drag_area_m2: h.chute_drag_area_m2,
                wind_t0_s: h.t_s,
            })
        }
        (
            Start::Free {
                ejection_speed_mps,
                bridle_length_m,
                pilot_drag_area_m2,
            },
            None,
        ) => {
            let v0 = env.airspeed_mps;
            let p0 = [0.0, env.drop_altitude_m];
            // Body axis at alpha (nose-up) from the direction of motion through the air.
            let rel = wind.velocity_x(0.0, p0[1]) - v0;
            let motion = if rel < 0.0 { [1.0, 0.0] } else { [-1.0, 0.0] };
            let eb = rotate(m.angle_of_attack_rad, motion);
            let pb = [p0[0] - m.bag_gap_m * eb[0], p0[1] - m.bag_gap_m * eb[1]];
            let pp = [
                pb[0] - bridle_length_m * eb[0],
                pb[1] - bridle_length_m * eb[1],
            ];
            let ve = [v0 - ejection_speed_mps * eb[0], -ejection_speed_mps * eb[1]];
            Ok(InitialState {
                payload: (p0, [v0, 0.0]),
                bag: (pb, ve),
                pilot: (pp, ve),
                bridle_l0_m: bridle_length_m,
                pilot_drag_area_m2,
                wind_t0_s: 0.0,
            })
        }
    }
}

impl LineWorkspace {
    /// Let nodes leave the bag (once per full step, docs/model.md "Deployment from the bag"): while
    /// the last deployed node and the bag are at least the next segment's rest length apart,
    /// the next node is placed at that rest length along the chord with the bag's velocity and
    /// its mass leaves the bag. The last canopy node out is line stretch, its time interpolated
    /// inside the step from the pair's distance at the step start (`d_start`, the pair being
    /// `n_dep_start` and the bag).
    pub(super) fn release(&mut self, t0: f64, h: f64, n_dep_start: usize, d_start: f64) {
        let n = self.p.n_nodes;
        let bag = self.p.bag();
        let big_n = self.p.n_seg;
        while !self.p.stretched {
            let j = self.p.n_dep;
            let next = j + 1;
            let y = &mut self.y;
            let rx = y[bag] - y[j];
            let ry = y[n + bag] - y[n + j];
            let d = (rx * rx + ry * ry).sqrt();
            let l0 = self.p.seg_l0[next];
            if d.is_nan() || d < l0 || d == 0.0 {
                break;
            }
            let (ux, uy) = (rx / d, ry / d);
            y[next] = y[j] + l0 * ux;
            y[n + next] = y[n + j] + l0 * uy;
            y[2 * n + next] = y[2 * n + bag];
            y[3 * n + next] = y[3 * n + bag];
            self.p.n_dep = next;
            self.p.inv_mass[next] = 1.0 / self.node_mass[next];
            if next == big_n {
                let frac = if n_dep_start + 1 == next && d > d_start {
                    ((l0 - d_start) / (d - d_start)).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                self.t_stretch_s = Some(t0 + frac * h);
                self.p.stretched = true;
                // The stripped bag stays on the apex: one body from here on.
                let inv = 1.0 / (self.node_mass[big_n] + self.bag_body_mass);
                self.p.inv_mass[big_n] = inv;
                self.p.inv_mass[bag] = inv;
                y[bag] = y[big_n];
                y[n + bag] = y[n + big_n];
            } else {
                self.p.inv_mass[bag] = 1.0 / (self.bag_body_mass + self.stowed_mass[next]);
            }
        }
    }

    /// Bow ratio of the deployed line (docs/model.md "Line sail"), while the payload-bag chord is at
    /// least 10% of the full length; also flags a node passing the bag along the chord by more
    /// than its segment's rest length.
    pub(super) fn measure_bow(&mut self) {
        let n = self.p.n_nodes;
        let bag = self.p.bag();
        let y = &self.y;
        let (x0, y0) = (y[0], y[n]);
        let (cx, cy) = (y[bag] - x0, y[n + bag] - y0);
        let c = (cx * cx + cy * cy).sqrt();
        if c.is_nan() || c < 0.1 * self.full_length_m {
            return;
        }
        let (ux, uy) = (cx / c, cy / c);
        let mut max_perp = 0.0f64;
        for i in 1..=self.p.n_dep {
            let (rx, ry) = (y[i] - x0, y[n + i] - y0);
            let along = rx * ux + ry * uy;
            let perp = (rx * uy - ry * ux).abs();
            max_perp = max_perp.max(perp);
            if along > c + self.p.seg_l0[i] {
                self.node_passed_bag = true;
            }
        }
        self.line_sail_index = self.line_sail_index.max(max_perp / c);
    }
}

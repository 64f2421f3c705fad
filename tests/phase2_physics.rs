//! Phase-2 verification against independent physics: wave speed, conservation laws and the
//! order of RK4, the snatch of a mass on a light line, the catenary, and the momentum flux of
//! line paying out of the bag.

mod phase2_common;
use phase2_common::*;

use airdrop_mc::model::line::{self, LineModel, LineWorkspace};
use airdrop_mc::model::wind::WindField;
use airdrop_mc::model::EnvModel;
use airdrop_mc::scenario::{LineDragModel, PayloadAeroModel, Scenario};

/// A bare chain derived from the missile scenario: one line of EA `ea` and `mu` kg/m,
/// `n_line` segments over `len` m, a canopy of one segment with the same spacing, mass per
/// length and EA (so the chain is uniform), no aerodynamics, (almost) no gravity, damping
/// `zeta`. Payload mass `m_payload`, bag `m_bag`, a light bridle and pilot.
struct Bare {
    ea: f64,
    mu: f64,
    n_line: u32,
    len: f64,
    zeta: f64,
    m_payload: f64,
    m_bag: f64,
    dt: f64,
    gravity: f64,
}

impl Bare {
    fn scenario(&self) -> Scenario {
        let mut s = Scenario::missile_line_sail();
        s.environment.gravity_mps2 = self.gravity;
        s.environment.mach = Some(0.1);
        s.payload.mass_kg = self.m_payload;
        s.payload.aero_model = PayloadAeroModel::DragArea;
        s.payload.drag_area_m2 = Some(0.0);
        s.payload.angle_of_attack_deg = 0.0;
        let dx = self.len / self.n_line as f64;
        s.line.count = 1;
        s.line.ea_n = Some(self.ea);
        s.line.length_m = self.len;
        s.line.mass_kg = self.mu * self.len;
        s.line.segments = self.n_line;
        s.line.damping_ratio = self.zeta;
        s.line.drag_model = LineDragModel::Constant;
        s.line.normal_drag_coefficient = Some(0.0);
        s.line.tangential_drag_coefficient = Some(0.0);
        s.canopy.length_m = dx;
        s.canopy.mass_kg = self.mu * dx;
        s.canopy.segments = 1;
        s.canopy.ea_n = None; // the bundle's
        s.canopy.damping_ratio = None;
        s.bag.mass_kg = self.m_bag;
        s.bag.drag_area_m2 = 0.0;
        s.bridle.length_m = Some(1.0);
        s.bridle.mass_kg = 1e-3;
        s.bridle.ea_n = 1e4;
        s.bridle.damping_ratio = self.zeta;
        s.pilot.mass_kg = 1e-2;
        s.pilot.axial_coefficient = Some(0.0);
        s.solver.line_dt_s = self.dt;
        s.solver.line_time_limit_s = 1e3;
        s
    }

    fn start(&self) -> (EnvModel, LineModel, LineWorkspace) {
        let s = self.scenario();
        let (env, m) = build(&s);
        let mut ws = LineWorkspace::default();
        ws.begin(&m, &env, &WindField::calm(), None).unwrap();
        (env, m, ws)
    }
}

/// Straight chain along +x from the origin, segment k at `stretch` times its rest length; the
/// pilot a bridle rest length beyond the apex. Velocities from `v(i)`.
fn lay_out(
    m: &LineModel,
    ws: &mut LineWorkspace,
    stretch: f64,
    v: impl Fn(usize) -> [f64; 2],
) {
    let n = ws.node_count();
    let big_n = m.segments();
    let mut pos = vec![[0.0, 0.0]; n];
    for i in 1..=big_n {
        pos[i] = [pos[i - 1][0] + stretch * m.seg_l0_m[i], 0.0];
    }
    pos[big_n + 1] = pos[big_n];
    pos[big_n + 2] = [pos[big_n][0] + ws.bridle_rest_length_m(), 0.0];
    let vel: Vec<[f64; 2]> = (0..n).map(v).collect();
    ws.set_full_chain(&pos, &vel);
}

/// Kinetic + elastic + gravitational energy, and momentum, from the workspace's state and the
/// model's parameters (an independent evaluation of what the chain integrates).
fn energy_momentum(m: &LineModel, ws: &LineWorkspace, g: f64) -> (f64, [f64; 2]) {
    let (x, y, vx, vy) = (ws.x_m(), ws.y_m(), ws.vx_mps(), ws.vy_mps());
    let mut e = 0.0;
    let mut p = [0.0, 0.0];
    for i in 0..ws.node_count() {
        let mi = ws.mass_kg(i);
        e += 0.5 * mi * (vx[i] * vx[i] + vy[i] * vy[i]) + mi * g * y[i];
        p[0] += mi * vx[i];
        p[1] += mi * vy[i];
    }
    let spring = |i: usize, j: usize, l0: f64, ea: f64| {
        let l = ((x[j] - x[i]).powi(2) + (y[j] - y[i]).powi(2)).sqrt();
        if l > l0 {
            0.5 * ea / l0 * (l - l0).powi(2)
        } else {
            0.0
        }
    };
    let big_n = m.segments();
    for k in 1..=big_n {
        e += spring(k - 1, k, m.seg_l0_m[k], m.seg_ea_n[k]);
    }
    e += spring(big_n + 1, big_n + 2, ws.bridle_rest_length_m(), m.bridle_ea_n);
    (e, p)
}

/// A step in velocity at one end launches a strain front that travels at c = sqrt(EA / mu).
/// Measured between two interior nodes (160 segments apart) by the time each reaches half the
/// imposed speed; start-up and end reflections are excluded. 2%: the bound; the
/// discrete chain's dispersion moves the mid-crossing by O(dx) over 160 dx, and the crossing
/// is interpolated within a step of 2% of a segment's transit time.
#[test]
fn elastic_wave_speed() {
    let b = Bare {
        ea: 1e5,
        mu: 0.1,
        n_line: 240,
        len: 24.0,
        zeta: 0.0,
        m_payload: 1e6,
        m_bag: 1e-3,
        dt: 2e-6,
        gravity: 1e-9,
    };
    let (_env, m, mut ws) = b.start();
    let v = 1.0;
    lay_out(&m, &mut ws, 1.0, |i| if i == 0 { [-v, 0.0] } else { [0.0, 0.0] });
    let c = (b.ea / b.mu).sqrt();
    let dx = b.len / b.n_line as f64;
    let probes = [40usize, 200usize];
    let mut arrival = [f64::NAN; 2];
    let mut prev = [0.0; 2];
    while arrival[1].is_nan() && ws.t_s() < 2.0 * b.len / c {
        let t0 = ws.t_s();
        ws.step(None);
        for (k, &i) in probes.iter().enumerate() {
            let u = -ws.vx_mps()[i];
            if arrival[k].is_nan() && u >= 0.5 * v {
                arrival[k] = t0 + ws.dt_s() * (0.5 * v - prev[k]) / (u - prev[k]);
            }
            prev[k] = u;
        }
    }
    let c_measured = (probes[1] - probes[0]) as f64 * dx / (arrival[1] - arrival[0]);
    println!("wave speed: measured {c_measured:.3} m/s, sqrt(EA/mu) = {c:.3} m/s");
    assert!(rel(c_measured, c) < 0.02, "c = {c_measured}, expected {c}");
}

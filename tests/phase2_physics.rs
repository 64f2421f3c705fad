//! Phase-2 verification against independent physics: wave speed, conservation laws and the
//! order of RK4, the snatch of a mass on a light line, the catenary, and the momentum flux of
//! line paying out of the bag.

#![allow(clippy::needless_range_loop)]

mod phase2_common;
use phase2_common::*;

use airdrop_mc::model::line::{LineModel, LineWorkspace};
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
    m_pilot: f64,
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
        s.pilot.mass_kg = self.m_pilot;
        s.pilot.axial_coefficient = Some(0.0);
        s.solver.line_dt_s = self.dt;
        // No limit within these tests: the longest a phase may be at this step.
        s.solver.line_time_limit_s = self.dt * airdrop_mc::model::steps::MAX_STEPS as f64;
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
fn lay_out(m: &LineModel, ws: &mut LineWorkspace, stretch: f64, v: impl Fn(usize) -> [f64; 2]) {
    let n = ws.node_count();
    let big_n = m.segments();
    let mut pos = vec![[0.0, 0.0]; n];
    for i in 1..=big_n {
        pos[i] = [pos[i - 1][0] + stretch * m.seg_l0_m[i], 0.0];
    }
    pos[big_n + 1] = pos[big_n];
    pos[big_n + 2] = [pos[big_n][0] + stretch * ws.bridle_rest_length_m(), 0.0];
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
    e += spring(
        big_n + 1,
        big_n + 2,
        ws.bridle_rest_length_m(),
        m.bridle_ea_n,
    );
    (e, p)
}

/// A step in velocity at one end launches a strain front that travels at c = sqrt(EA / mu).
/// Measured between two interior nodes (160 segments apart) by the time each reaches half the
/// imposed speed; start-up and end reflections are excluded. 2%: the stated bound; the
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
        m_pilot: 1e-2,
        dt: 2e-6,
        gravity: 1e-9,
    };
    let (_env, m, mut ws) = b.start();
    let v = 1.0;
    lay_out(&m, &mut ws, 1.0, |i| {
        if i == 0 {
            [-v, 0.0]
        } else {
            [0.0, 0.0]
        }
    });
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

/// Taut free chain (pretensioned, expanding, with a transverse velocity), no damping, no aero,
/// gravity 1e-9 m/s^2 (the builder requires g > 0; its impulse -M g t is added exactly).
/// Returns (relative energy drift at T, momentum error / round-off scale).
fn conservation_run(dt: f64) -> (f64, f64) {
    let b = Bare {
        ea: 1e4,
        mu: 0.1,
        n_line: 20,
        len: 10.0,
        zeta: 0.0,
        m_payload: 1.0,
        m_bag: 0.05,
        // Heavy pilot: its bridle oscillation is slow, so the bridle stays taut over the horizon.
        m_pilot: 10.0,
        dt,
        gravity: 1e-9,
    };
    let (_env, m, mut ws) = b.start();
    let n = ws.node_count();
    let a = 2.0;
    let x_mid = 5.0;
    lay_out(&m, &mut ws, 1.005, |_| [0.0, 0.0]);
    let x0: Vec<f64> = ws.x_m().to_vec();
    let vel: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            let s = (std::f64::consts::PI * x0[i] / 10.5).sin();
            [a * (x0[i] - x_mid), 0.5 * s]
        })
        .collect();
    let pos: Vec<[f64; 2]> = (0..n).map(|i| [x0[i], 0.0]).collect();
    ws.set_full_chain(&pos, &vel);
    let (e0, p0) = energy_momentum(&m, &ws, b.gravity);
    let mass: f64 = (0..n).map(|i| ws.mass_kg(i)).sum();
    let horizon = 0.01;
    let steps = (horizon / dt).round() as usize;
    let mut scale = 0.0f64;
    for _ in 0..steps {
        ws.step(None);
        // Precondition of the test: every segment stays taut (no slack kink in the forces).
        let (x, y) = (ws.x_m(), ws.y_m());
        for k in 1..=m.segments() {
            let l = ((x[k] - x[k - 1]).powi(2) + (y[k] - y[k - 1]).powi(2)).sqrt();
            assert!(
                l > m.seg_l0_m[k],
                "segment {k} went slack at t = {}",
                ws.t_s()
            );
        }
        let lb = (x[n - 1] - x[n - 2]).hypot(y[n - 1] - y[n - 2]);
        assert!(
            lb > ws.bridle_rest_length_m(),
            "bridle went slack at t = {}",
            ws.t_s()
        );
        let s: f64 = (0..n)
            .map(|i| ws.mass_kg(i) * (ws.vx_mps()[i].abs() + ws.vy_mps()[i].abs()))
            .sum();
        scale = scale.max(s);
    }
    let (e1, p1) = energy_momentum(&m, &ws, b.gravity);
    let t = ws.t_s();
    let dp = ((p1[0] - p0[0]).powi(2) + (p1[1] - p0[1] + mass * b.gravity * t).powi(2)).sqrt();
    // Round-off scale: one ulp of the momentum terms per node per stage per step.
    let roundoff = 4.0 * steps as f64 * n as f64 * f64::EPSILON * scale;
    (((e1 - e0) / e0).abs(), dp / roundoff)
}

/// Internal forces are equal and opposite and RK4 preserves linear invariants: momentum is
/// conserved to round-off. Energy is not an RK4 invariant: its drift over a fixed horizon
/// shrinks at least as dt^4 (the global error). For a linear oscillator RK4's amplification
/// factor is |R(i w h)|^2 = 1 - (w h)^6 / 72 + ..., so the energy drift of the nearly linear
/// taut chain is O(dt^5); the geometric nonlinearity adds O(dt^4) terms. So the measured order
/// log2(drift(dt) / drift(dt/2)) must lie in [4, 5], less 0.3 for the next-order terms at the
/// steps used (w dt <= 0.15 for the excited modes): [3.7, 5.3]. A kink (slack segment) or a
/// lower-order stage would give an order near 2.
#[test]
fn momentum_to_roundoff_and_energy_drift_as_dt4() {
    let (e1, p1) = conservation_run(1e-3);
    let (e2, p2) = conservation_run(5e-4);
    let order = (e1 / e2).log2();
    println!("energy drift {e1:.3e} (dt) {e2:.3e} (dt/2): order {order:.3}; momentum error / round-off scale {p1:.3} {p2:.3}");
    assert!(p1 < 1.0 && p2 < 1.0, "momentum not conserved to round-off");
    assert!(
        e2 > 1e3 * f64::EPSILON,
        "energy drift {e2} at round-off level: test has no power"
    );
    assert!((3.7..=5.3).contains(&order), "energy drift order {order}");
}

/// A mass m moving at v pulls a slack, light line (anchored at the other end) taut: the line
/// acts as a spring k = EA / L and the peak tension is v sqrt(k m). Corrections, all far below
/// the 2% bound: line mass m_l / m = 1.25e-3 (effective-mass shift m_l / 3, and the momentum
/// the mass gives up picking the line up, m_l / m); strain-rate damping (zeta 0.25 on the
/// segments gives the spring-mass mode a damping ratio ~1e-3, peak loss ~ zeta_mode pi / 2).
#[test]
fn mass_snatching_a_slack_line() {
    let b = Bare {
        ea: 1e5,
        mu: 0.01,
        n_line: 4,
        len: 10.0,
        zeta: 0.25,
        m_payload: 1.0,
        m_bag: 100.0,
        m_pilot: 1e-2,
        dt: 1e-4,
        gravity: 1e-9,
    };
    let (_env, m, mut ws) = b.start();
    let v = 10.0;
    let big_n = m.segments();
    lay_out(&m, &mut ws, 0.99, |i| {
        if i >= big_n {
            [v, 0.0]
        } else {
            [0.0, 0.0]
        }
    });
    ws.pin(0);
    let m_end = ws.mass_kg(big_n);
    let length: f64 = m.seg_l0_m[1..].iter().sum();
    let k = b.ea / length;
    let mut peak = 0.0f64;
    while ws.t_s() < 0.4 {
        ws.step(None);
        peak = peak.max(ws.attachment_tension_n());
    }
    let expect = v * (k * m_end).sqrt();
    println!("snatch: peak {peak:.1} N, v sqrt(k m) = {expect:.1} N");
    assert!(rel(peak, expect) < 0.02, "peak {peak}, expected {expect}");
}

/// Catenary parameter a of a chain of length `l` hanging between supports at the same height
/// `s` apart: l = 2 a sinh(s / 2a), by bisection.
fn catenary_a(l: f64, s: f64) -> f64 {
    let (mut lo, mut hi) = (1e-3 * s, 1e3 * s);
    for _ in 0..200 {
        let a = 0.5 * (lo + hi);
        if 2.0 * a * (s / (2.0 * a)).sinh() > l {
            lo = a;
        } else {
            hi = a;
        }
    }
    0.5 * (lo + hi)
}

/// A line hanging between two pinned ends settles, with its damping and the air's drag, to the
/// catenary. Start: a parabola of the same length (its sag differs from the catenary's by a few
/// percent, so the test can fail). 1%: the stated bound; the elastic stretch (strain <= 1e-4)
/// and the 40-segment discretisation (O(1/N^2)) each move the sag by < 0.1%.
#[test]
fn hanging_line_settles_to_the_catenary() {
    let mut s = Scenario::missile_line_sail();
    s.environment.mach = Some(0.01);
    s.environment.drop_altitude_m = 0.0;
    s.payload.aero_model = PayloadAeroModel::DragArea;
    s.payload.drag_area_m2 = Some(0.0);
    s.payload.angle_of_attack_deg = 0.0;
    s.line.count = 1;
    s.line.diameter_m = 0.3; // large: the air's drag damps the swing (it vanishes at rest)
    s.line.ea_n = Some(2e5);
    s.line.length_m = 16.0;
    s.line.mass_kg = 1.6;
    s.line.segments = 32;
    s.line.damping_ratio = 0.5;
    s.canopy.length_m = 4.0;
    s.canopy.mass_kg = 0.4;
    s.canopy.segments = 8;
    s.canopy.diameter_m = Some(0.3);
    s.bag.mass_kg = 0.01;
    s.bridle.length_m = Some(0.5);
    s.bridle.mass_kg = 0.01;
    s.bridle.ea_n = 1e4;
    s.bridle.damping_ratio = 0.5;
    s.pilot.mass_kg = 0.01;
    s.pilot.axial_coefficient = Some(0.0);
    s.solver.line_dt_s = 2e-4;
    s.solver.line_time_limit_s = 1e3;
    let (env, m) = build(&s);
    let mut ws = LineWorkspace::default();
    ws.begin(&m, &env, &WindField::calm(), None).unwrap();
    let n = ws.node_count();
    let big_n = m.segments();
    let span = 16.0;
    let length = 20.0;
    // Half sine y = -c sin(pi x / span) with the chain's length, nodes at equal arc length.
    let w = std::f64::consts::PI / span;
    let arc = |c: f64, x: f64| {
        let mut acc = 0.0;
        let k = 2000;
        for j in 0..k {
            let xm = (j as f64 + 0.5) * x / k as f64;
            let d = c * w * (w * xm).cos();
            acc += (1.0 + d * d).sqrt() * x / k as f64;
        }
        acc
    };
    let (mut lo, mut hi) = (0.0, 10.0);
    for _ in 0..60 {
        let c = 0.5 * (lo + hi);
        if arc(c, span) < length {
            lo = c;
        } else {
            hi = c;
        }
    }
    let c = 0.5 * (lo + hi);
    let mut pos = vec![[0.0, 0.0]; n];
    for i in 0..=big_n {
        let target = length * i as f64 / big_n as f64;
        let (mut a, mut bb) = (0.0, span);
        for _ in 0..50 {
            let x = 0.5 * (a + bb);
            if arc(c, x) < target {
                a = x;
            } else {
                bb = x;
            }
        }
        let x = 0.5 * (a + bb);
        pos[i] = [x, -c * (w * x).sin()];
    }
    pos[big_n + 1] = pos[big_n];
    pos[big_n + 2] = [span, -0.5];
    let start_sag = c;
    ws.set_full_chain(&pos, &vec![[0.0, 0.0]; n]);
    for i in [0, big_n, big_n + 1] {
        ws.pin(i);
    }
    let sag_of = |ws: &LineWorkspace| {
        -ws.y_m()[..=big_n]
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min)
    };
    let (mut lo_sag, mut hi_sag) = (f64::INFINITY, 0.0f64);
    while ws.t_s() < 60.0 {
        ws.step(None);
        if ws.t_s() > 50.0 {
            let s = sag_of(&ws);
            lo_sag = lo_sag.min(s);
            hi_sag = hi_sag.max(s);
        }
    }
    let sag = sag_of(&ws);
    let a = catenary_a(length, span);
    let expect = a * ((span / (2.0 * a)).cosh() - 1.0);
    let swing = 0.5 * (hi_sag - lo_sag) / expect;
    println!("catenary: sag {sag:.4} m, analytic {expect:.4} m, half-sine start {start_sag:.4} m, residual swing over the last 10 s {:.3}% of the sag", 100.0 * swing);
    assert!(
        rel(start_sag, expect) > 0.03,
        "the start is too close to prove settling"
    );
    // Settled: what is left of the swing is a small fraction of the 1% bound.
    assert!(swing < 0.003, "not settled: sag still swings by {swing}");
    assert!(rel(sag, expect) < 0.01, "sag {sag}, catenary {expect}");
}

/// While line pays out of the bag, the attachment tension is, on average, the momentum flux
/// mu v_rel^2 (each released node goes from the bag's velocity to the line's) plus the
/// pull-out resistance. A massive payload and bag make v_rel nearly constant; no air, no
/// gravity; 200 line segments so that the window holds many releases. Window: from the 20th to
/// the 180th of 200 line nodes (start-up and the line/canopy junction excluded). The residual
/// T - (mu v_rel^2 + f) is taken step by step (v_rel read at the instant T is sampled).
/// Tolerance: 3 standard errors of its window mean, estimated from 8 block means of 20
/// releases each (the release spikes are periodic, so whole releases average inside a block).
#[test]
fn payout_tension_is_the_momentum_flux() {
    let mut s = Scenario::missile_line_sail();
    s.environment.gravity_mps2 = 1e-9;
    s.payload.mass_kg = 1e6;
    s.payload.aero_model = PayloadAeroModel::DragArea;
    s.payload.drag_area_m2 = Some(0.0);
    s.payload.angle_of_attack_deg = 0.0;
    s.line.drag_model = LineDragModel::Constant;
    s.line.normal_drag_coefficient = Some(0.0);
    s.line.tangential_drag_coefficient = Some(0.0);
    s.bag.mass_kg = 1000.0;
    s.bag.drag_area_m2 = 0.0;
    s.pilot.axial_coefficient = Some(0.0);
    s.deployment.ejection_speed_mps = Some(50.0);
    s.line.segments = 200;
    s.solver.line_dt_s = 1e-4;
    let (env, m) = build(&s);
    let mu = m.materials[0].mu_kgpm;
    let f = m.materials[0].pullout_n;
    let mut ws = LineWorkspace::default();
    ws.begin(&m, &env, &WindField::calm(), None).unwrap();
    let bag = m.segments() + 1;
    // (n_dep, tension, expected) per step in the window.
    let mut samples: Vec<(usize, f64, f64)> = Vec::new();
    while ws.n_deployed() < 180 {
        let (x, y, vx, vy) = (ws.x_m(), ws.y_m(), ws.vx_mps(), ws.vy_mps());
        let (cx, cy) = (x[bag] - x[0], y[bag] - y[0]);
        let c = cx.hypot(cy);
        let v_rel = ((vx[bag] - vx[0]) * cx + (vy[bag] - vy[0]) * cy) / c;
        let nd = ws.n_deployed();
        ws.step(None);
        // attachment_tension_n is sampled at the start of the step: the state v_rel was read from.
        if nd >= 20 {
            samples.push((nd, ws.attachment_tension_n(), mu * v_rel * v_rel + f));
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let t: Vec<f64> = samples.iter().map(|s| s.1).collect();
    let e: Vec<f64> = samples.iter().map(|s| s.2).collect();
    let (t_mean, e_mean) = (mean(&t), mean(&e));
    let blocks: Vec<f64> = (0..8)
        .map(|b| {
            let r: Vec<f64> = samples
                .iter()
                .filter(|s| s.0 >= 20 + 20 * b && s.0 < 40 + 20 * b)
                .map(|s| s.1 - s.2)
                .collect();
            mean(&r)
        })
        .collect();
    let bm = mean(&blocks);
    let sd =
        (blocks.iter().map(|x| (x - bm).powi(2)).sum::<f64>() / (blocks.len() - 1) as f64).sqrt();
    let se = sd / (blocks.len() as f64).sqrt();
    let tol = 3.0 * se;
    println!(
        "payout: mean tension {t_mean:.1} N, mean mu v^2 + f {e_mean:.1} N (f = {f} N), block means of the residual {:?}, tolerance {tol:.1} N ({:.2}%)",
        blocks.iter().map(|b| b.round()).collect::<Vec<_>>(),
        100.0 * tol / e_mean
    );
    assert!(
        tol < 0.1 * e_mean,
        "fluctuations too large for a meaningful check"
    );
    let residual = mean(&t.iter().zip(&e).map(|(a, b)| a - b).collect::<Vec<_>>());
    assert!(
        residual.abs() < tol,
        "mean tension {t_mean}, momentum flux + f {e_mean}"
    );
    // The pull-out resistance is a small part: the flux dominates, as docs/model.md says.
    assert!(f < 0.1 * e_mean);
}

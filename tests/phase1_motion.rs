//! Phase-1 motion against analytic solutions, conservation laws and convergence orders.

mod phase1_common;

use phase1_common::{build, run, run_plain, G};

use airdrop_mc::run::RunStatus;

const EPS: f64 = f64::EPSILON;

/// Sliding on the flat floor under a horizontal constant pull: x(t) = x0 + (K - mu) g t^2 / 2
/// exactly until the first status change (the pull acts at floor level towards a chute at floor
/// height, so it stays horizontal; |F| = K m g). RK4 integrates a quadratic exactly, so the
/// only error is round-off: each step adds ~eps |x| to x, over N steps at most N eps |x|.
/// The transfer of the leading support from the floor onto the break B (an event inside a step)
/// must not disturb it either.
#[test]
fn sliding_under_constant_pull_is_the_exact_parabola() {
    let k = 0.2;
    let (m, _) = build(&[("extraction.traction_ratio", k), ("solver.dt_s", 1e-3)]);
    let (out, rows) = run(&m, 1);
    assert_eq!(out.status, RunStatus::Ok);
    let t_tip = out.status_change_times_s[1];
    let a = (k - 0.1) * G;
    let x0 = m.initial_q[0];
    let n = rows.iter().filter(|r| r.t_s < t_tip).count() as f64;
    let mut checked = 0;
    let mut transfer_seen = false;
    for r in rows.iter().filter(|r| r.t_s < t_tip) {
        let exact = x0 + 0.5 * a * r.t_s * r.t_s;
        let tol = 4.0 * n * EPS * exact.abs();
        assert!(
            (r.x_m - exact).abs() <= tol,
            "t = {}: x {} vs {} (tol {tol})",
            r.t_s,
            r.x_m,
            exact
        );
        assert!((r.y_m - 1.1).abs() < 1e-14 && r.theta_deg == 0.0);
        assert!((r.vx_mps - a * r.t_s).abs() <= 4.0 * n * EPS * (a * r.t_s).abs().max(1.0));
        checked += 1;
        // The leading corner reaches B at x_cg = 9 - 0.467 * 5.4: an event row inside FLAT_FLOOR.
        transfer_seen |= r.event && r.status == airdrop_mc::outcome::Phase1Status::FlatFloor;
    }
    assert!(checked > 2000, "only {checked} rows before the tip");
    assert!(
        transfer_seen,
        "the corner-to-vertex transfer at B was not an event"
    );
}

/// The first tip happens where the moment about B of gravity balances that of the inertia
/// force (the pull and friction act along the floor line through B): x_cg - x_B = a H / (2 g).
/// So t_tip = sqrt(2 (x_B + a H / (2 g) - x_cg0) / a), exactly; the located event must match
/// to the root finder's bracket (1e-13 s) plus round-off of the quadratic (~1e-12 s), at any
/// step. Snapping the event to the grid would be off by up to dt.
#[test]
fn first_tip_time_is_analytic_at_every_step() {
    let k = 0.2;
    let a = (k - 0.1) * G;
    for dt in [4e-3, 2e-3, 1e-3, 5e-4] {
        let (m, _) = build(&[("extraction.traction_ratio", k), ("solver.dt_s", dt)]);
        let out = run_plain(&m);
        let x0 = m.initial_q[0];
        let t_exact = (2.0 * (9.0 + a * 2.2 / (2.0 * G) - x0) / a).sqrt();
        assert_eq!(out.status_sequence[1].as_str(), "TIP_BREAK");
        let err = (out.status_change_times_s[1] - t_exact).abs();
        assert!(
            err < 1e-11,
            "dt {dt}: tip at {} vs {t_exact}",
            out.status_change_times_s[1]
        );
    }
}

/// K below the static coefficient: the payload does not move at all (stick holds exactly).
/// Also with mu < K < mu_s: the kinetic coefficient alone would let it go, static friction
/// holds it. The run ends at the time limit as no_exit, and says why.
#[test]
fn pull_below_static_friction_does_not_move_the_payload() {
    for (k, mu, mu_s) in [(0.05, 0.1, 0.1), (0.15, 0.1, 0.2)] {
        let (m, _) = build(&[
            ("extraction.traction_ratio", k),
            ("bay.friction", mu),
            ("bay.static_friction", mu_s),
            ("solver.time_limit_s", 3.0),
        ]);
        let (out, rows) = run(&m, 50);
        assert_eq!(out.status, RunStatus::NoExit);
        assert!(
            out.error.as_deref().unwrap().contains("static friction"),
            "{:?}",
            out.error
        );
        assert_eq!(
            out.status_sequence
                .iter()
                .map(|s| s.as_str())
                .collect::<Vec<_>>(),
            vec!["FLAT_FLOOR"]
        );
        for r in &rows {
            assert_eq!(r.x_m, m.initial_q[0], "moved at t = {}", r.t_s);
            assert_eq!(r.vx_mps, 0.0);
        }
        assert!((out.end_time_s - 3.0).abs() < 1e-12);
    }
}

/// Free flight (contact off, no pull): a parabola and a constant pitch rate. The solution is a
/// polynomial of degree 2, which RK4 integrates exactly: round-off only (N eps |value|).
#[test]
fn free_flight_is_a_parabola_with_constant_pitch_rate() {
    let (mut m, _) = build(&[
        ("extraction.traction_ratio", 0.0),
        ("solver.time_limit_s", 1.5),
        ("solver.dt_s", 1e-3),
        ("environment.flying_angle_deg", 5.0),
    ]);
    m.candidates.clear(); // no contact: free flight
    m.initial_q = [3.0, 2.0, 0.1];
    m.initial_u = [4.0, 3.0, 0.7];
    let (out, rows) = run(&m, 1);
    assert_eq!(
        out.status_sequence
            .iter()
            .map(|s| s.as_str())
            .collect::<Vec<_>>(),
        vec!["AIRBORNE"]
    );
    let g = m.gravity_bay_mps2;
    let n = rows.len() as f64;
    for r in &rows {
        let t = r.t_s;
        let x = 3.0 + 4.0 * t + 0.5 * g.x * t * t;
        let y = 2.0 + 3.0 * t + 0.5 * g.y * t * t;
        let th = 0.1 + 0.7 * t;
        let tol = |v: f64| 4.0 * n * EPS * v.abs().max(1.0);
        assert!((r.x_m - x).abs() <= tol(x), "x at {t}: {} vs {x}", r.x_m);
        assert!((r.y_m - y).abs() <= tol(y), "y at {t}: {} vs {y}", r.y_m);
        assert!(
            (r.theta_deg.to_radians() - th).abs() <= tol(th),
            "theta at {t}"
        );
        assert!((r.pitch_rate_dps.to_radians() - 0.7).abs() <= tol(0.7));
    }
    assert!(rows.len() > 1400);
}

/// RK4 order on a smooth stretch with contact: the reference run integrated to t = 2.9 s, which
/// ends inside TIP_BREAK (payload pivoting and sliding on B, nonlinear). Before the tip the
/// motion is integrated exactly (see above), and the tip time is located to round-off, so the
/// state error at 2.9 s is RK4's in TIP_BREAK: halving dt must divide it by 2^4 = 16, within
/// the next-order term (a relative O(dt) correction; +-3 covers it at these steps).
#[test]
fn rk4_error_falls_sixteenfold_per_halving_on_a_smooth_stretch() {
    let state_at = |dt: f64| {
        let (m, _) = build(&[("solver.dt_s", dt), ("solver.time_limit_s", 2.9)]);
        let out = run_plain(&m);
        assert_eq!(
            out.status_sequence
                .iter()
                .map(|s| s.as_str())
                .collect::<Vec<_>>(),
            vec!["FLAT_FLOOR", "TIP_BREAK"]
        );
        assert!((out.end_time_s - 2.9).abs() < 1e-12);
        out.final_state
    };
    let reference = state_at(2.5e-4 / 4.0);
    let err = |dt: f64| {
        let y = state_at(dt);
        // theta and theta' carry the nonlinearity; scale theta' by a 1 s time scale.
        (y[2] - reference[2]).abs() + (y[5] - reference[5]).abs()
    };
    let e = [err(8e-3), err(4e-3), err(2e-3)];
    let r1 = e[0] / e[1];
    let r2 = e[1] / e[2];
    println!("RK4 errors {e:?}, ratios {r1:.2} {r2:.2}");
    assert!(
        (r1 - 16.0).abs() < 3.0 && (r2 - 16.0).abs() < 3.0,
        "ratios {r1} {r2}"
    );
}

/// Event times converge faster than first order: the ramp impact (end of TIP_BREAK) at
/// dt, dt/2, dt/4, dt/8. Observed order p = log2(|t(h) - t(h/2)| / |t(h/2) - t(h/4)|); an
/// event snapped to the grid would give p ~ 1 (errors ~ dt / 2). RK4 with the event located
/// inside the step should give p ~ 4; require p > 2 on both pairs.
#[test]
fn ramp_impact_time_converges_faster_than_first_order() {
    let impact_at = |dt: f64| {
        let (m, _) = build(&[("solver.dt_s", dt), ("solver.time_limit_s", 3.1)]);
        let out = run_plain(&m);
        assert_eq!(out.status_sequence[2].as_str(), "FLAT_RAMP");
        out.status_change_times_s[2]
    };
    let t: Vec<f64> = [8e-3, 4e-3, 2e-3, 1e-3]
        .iter()
        .map(|&h| impact_at(h))
        .collect();
    let d1 = (t[0] - t[1]).abs();
    let d2 = (t[1] - t[2]).abs();
    let d3 = (t[2] - t[3]).abs();
    let p1 = (d1 / d2).log2();
    let p2 = (d2 / d3).log2();
    println!(
        "ramp impact times {t:?}; differences {d1:.3e} {d2:.3e} {d3:.3e}; orders {p1:.2} {p2:.2}"
    );
    assert!(p1 > 2.0 && p2 > 2.0, "orders {p1} {p2}");
}

/// No friction, no pull, the aircraft pitched 8 deg nose up: the payload slides aft under
/// gravity alone, tips over B, lands on the ramp, leaves over the sill. Mechanical energy is
/// conserved between events; at events (impacts, holds) it may only fall.
/// Tolerance per step: RK4's local error h^5 |y^(5)| / 120 with h = 1e-3 and the motion's
/// time scale ~0.1 s (|y^(5)| ~ 1 m / (0.1 s)^5) is ~1e-12 m, ~1e-7 J at m g = 7e4 N; the
/// round-off of E ~ 1e6 J is ~1e-10 J. 1e-5 J per step leaves room for a hundredfold larger
/// fifth derivative at the tip; a friction of mu = 1e-6 alone would dissipate ~1e-4 J per step.
#[test]
fn energy_is_conserved_without_friction_and_only_falls_at_impacts() {
    let (m, _) = build(&[
        ("extraction.traction_ratio", 0.0),
        ("bay.friction", 0.0),
        ("bay.static_friction", 0.0),
        ("environment.flying_angle_deg", 8.0),
        ("solver.dt_s", 1e-3),
    ]);
    let (out, rows) = run(&m, 1);
    assert_eq!(out.status, RunStatus::Ok, "{:?}", out.error);
    let energy = |r: &airdrop_mc::model::extraction::ExtractionTraceRow| {
        m.energy_j(&[
            r.x_m,
            r.y_m,
            r.theta_deg.to_radians(),
            r.vx_mps,
            r.vy_mps,
            r.pitch_rate_dps.to_radians(),
        ])
    };
    let tol = 1e-5;
    let mut largest_loss: f64 = 0.0;
    let mut max_smooth: f64 = 0.0;
    for w in rows.windows(2) {
        let de = energy(&w[1]) - energy(&w[0]);
        if w[1].event {
            assert!(
                de <= tol,
                "energy rose by {de} J at the event at t = {}",
                w[1].t_s
            );
            largest_loss = largest_loss.min(de);
        } else {
            max_smooth = max_smooth.max(de.abs());
            assert!(
                de.abs() <= tol,
                "energy changed by {de} J at t = {}",
                w[1].t_s
            );
        }
    }
    println!("sequence {:?}; largest smooth change per step {max_smooth:.3e} J; largest loss at an event {largest_loss:.1} J", out.status_sequence);
    // The face landing on the ramp is a plastic impact: it must cost energy.
    assert!(largest_loss < -1.0, "no impact loss seen");
    assert!(out
        .status_sequence
        .iter()
        .any(|s| s.as_str() == "FLAT_RAMP"));
}

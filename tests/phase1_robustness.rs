//! Wind in the pull, divergence handling, elastic impacts, several events in one step.

mod phase1_common;

use airdrop_mc::outcome::Phase1Status;
use phase1_common::{build, run_plain, G};

use airdrop_mc::model::extraction::{self, ExtractionWorkspace};
use airdrop_mc::model::wind::WindField;
use airdrop_mc::run::RunStatus;

/// A headwind adds to the chute's airspeed: with a steady 10 m/s headwind at the release (gust
/// band twice the drop altitude puts the release on the plateau) the pull is
/// K m g ((V + 10) / V)^2, and the sliding is again an exact parabola with
/// a = (K ((V + 10) / V)^2 - mu) g: the first tip time follows (see phase1_motion.rs), to the
/// root finder's precision. A tailwind lowers it the same way.
#[test]
fn a_headwind_raises_the_pull_by_the_square_of_the_airspeed_ratio() {
    let k = 0.2;
    let (m, env) = build(&[("extraction.traction_ratio", k)]);
    for (direction_deg, dv) in [(0.0, 10.0), (180.0, -10.0)] {
        let wind = WindField::new(10.0, direction_deg, 1200.0, 0.0, 1.0, 0);
        let mut ws = ExtractionWorkspace::default();
        let out = extraction::simulate(&m, &wind, &mut ws, None);
        let v = env.airspeed_mps;
        let a = (k * ((v + dv) / v).powi(2) - 0.1) * G;
        let t_tip = (2.0 * (9.0 + a * 2.2 / (2.0 * G) - m.initial_q[0]) / a).sqrt();
        assert_eq!(out.status_sequence[1], Phase1Status::TipBreak);
        let err = (out.status_change_times_s[1] - t_tip).abs();
        assert!(
            err < 1e-11,
            "wind from {direction_deg}: {} vs {t_tip}",
            out.status_change_times_s[1]
        );
    }
}

/// A non-finite state stops the run as `diverged` with a reason, without a panic.
#[test]
fn a_non_finite_state_is_diverged_with_a_reason() {
    let (mut m, _) = build(&[]);
    m.candidates.clear(); // no contact: free flight
    m.initial_u = [f64::NAN, 0.0, 0.0];
    let out = run_plain(&m);
    assert_eq!(out.status, RunStatus::Diverged);
    assert!(
        out.error.as_deref().unwrap().contains("non-finite"),
        "{:?}",
        out.error
    );
    let (mut m, _) = build(&[]);
    m.initial_q[1] = f64::INFINITY;
    let out = run_plain(&m);
    assert_eq!(out.status, RunStatus::Diverged, "{:?}", out.error);
}

/// Impacts with restitution (up to elastic) bounce and rock, but the hold threshold keeps the
/// event count bounded: every run completes. Energy may not rise at an impact (see the energy
/// test); with e = 1 the landing on the ramp must bounce (more events than plastic).
#[test]
fn restitution_runs_complete() {
    let plastic = run_plain(&build(&[]).0);
    for e in [0.3, 1.0] {
        for k in [0.2, 1.0, 4.0] {
            let (m, _) = build(&[("bay.restitution", e), ("extraction.traction_ratio", k)]);
            let out = run_plain(&m);
            assert_eq!(
                out.status,
                RunStatus::Ok,
                "e = {e}, K = {k}: {:?}",
                out.error
            );
            if k == 0.2 {
                assert!(
                    out.events > plastic.events,
                    "e = {e}: {} events",
                    out.events
                );
            }
        }
    }
}

/// With a coarse step several events fall into one step (handled in turn, the rest of the step
/// taken after each). Scan the sweep at dt = 0.1 s for runs with two or more events in one
/// step; there the sequence must still match a fine step's, and the event times agree to
/// RK4's error at 0.1 s on a motion with a ~0.5 s time scale, (0.1 / 0.5)^4 ~ 2e-3 of the
/// time scale (1e-3 s); 1e-2 s is allowed since event functions are nonlinear in the state.
#[test]
fn several_events_in_one_step() {
    const DT: f64 = 0.05;
    let mut found = 0;
    let mut compared = 0;
    for i in 3..=40 {
        let k = i as f64 * 0.1;
        let (m, _) = build(&[("extraction.traction_ratio", k), ("solver.dt_s", DT)]);
        let coarse = run_plain(&m);
        if coarse.max_events_per_step < 2 {
            continue;
        }
        found += 1;
        let (m, _) = build(&[("extraction.traction_ratio", k), ("solver.dt_s", 0.001)]);
        let fine = run_plain(&m);
        println!(
            "K = {k:.1}: {} events in one step; {:?}",
            coarse.max_events_per_step, coarse.status_sequence
        );
        assert_eq!(coarse.status, RunStatus::Ok);
        if coarse.status_sequence == fine.status_sequence {
            compared += 1;
            for (a, b) in coarse
                .status_change_times_s
                .iter()
                .zip(&fine.status_change_times_s)
            {
                assert!((a - b).abs() < 1e-2, "K = {k}: {a} vs {b}");
            }
        }
    }
    assert!(found > 0, "no run had two events in one step");
    // The time comparison is the point of the test: it must not be vacuous. At dt = 0.05 s
    // most multi-event runs (measured: 8 of 12) do NOT keep the fine sequence: a grazing contact
    // that opens and closes within one step (the short HEEL between TIP_BREAK and AIRBORNE at
    // K = 1.5 - 2.2, say) is missed or found depending on the grid (the documented
    // within-step double-crossing limitation); those runs are only checked to complete.
    println!("{compared} of {found} coarse runs kept the fine sequence");
    assert!(compared > 0, "no coarse run kept the fine sequence");
}

/// Trace rows: the start, every N-th grid step, and every event (each status change is one).
#[test]
fn trace_keeps_every_nth_step_and_every_event() {
    let (m, _) = build(&[]);
    let (out, rows) = phase1_common::run(&m, 10);
    let steps = rows.iter().filter(|r| !r.event).count() as u64;
    assert_eq!(
        steps,
        1 + out.steps / 10,
        "start row + every 10th of {} steps",
        out.steps
    );
    let events = rows.iter().filter(|r| r.event).count();
    assert_eq!(events, out.events);
    for (name, t) in out
        .status_sequence
        .iter()
        .zip(&out.status_change_times_s)
        .skip(1)
    {
        assert!(
            rows.iter()
                .any(|r| r.event && r.t_s == *t && r.status == *name),
            "no event row for {name} at {t}"
        );
    }
    // Step rows lie on the grid.
    for r in rows.iter().filter(|r| !r.event && r.t_s > 0.0) {
        let k = (r.t_s / m.dt_s).round();
        assert!((r.t_s - k * m.dt_s).abs() < 1e-9 || (r.t_s - out.end_time_s).abs() < 1e-12);
    }
}

/// A Monte Carlo style stress test: 300 seeded draws of the dispersed inputs, wider than any
/// campaign would (K 0-6, mu 0-0.6, CG 0.1-0.9, mass, aircraft pitch -10..15 deg, restitution
/// 0-1, gust and random wind). (A soak of 2 x 3000 draws passed too.) No run may diverge
/// or fail; a run that stays aboard must say why. (`PHASE1_DRAWS` sets the number of draws
/// for a longer soak.)
#[test]
fn dispersed_draws_never_diverge() {
    use airdrop_mc::model::extraction::ExtractionModel;
    use airdrop_mc::model::EnvModel;
    let mut state = 99u64;
    let mut uniform = |lo: f64, hi: f64| {
        lo + (hi - lo) * airdrop_mc::rng::unit_f64(airdrop_mc::rng::splitmix64(&mut state))
    };
    let mut departed = 0;
    let draws: u64 = std::env::var("PHASE1_DRAWS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300);
    for run in 0..draws {
        let mu = uniform(0.0, 0.6);
        let edits = [
            ("extraction.traction_ratio", uniform(0.0, 6.0)),
            ("bay.friction", mu),
            ("bay.static_friction", mu + uniform(0.0, 0.1)),
            ("payload.cg_factor", uniform(0.1, 0.9)),
            ("payload.mass_kg", uniform(4000.0, 10000.0)),
            ("environment.flying_angle_deg", uniform(-10.0, 15.0)),
            ("bay.restitution", uniform(0.0, 1.0)),
            ("wind.gust_max_mps", uniform(0.0, 10.0)),
            ("wind.gust_direction_deg", uniform(0.0, 360.0)),
            ("wind.gust_band_top_m", 1200.0),
            ("wind.random_max_mps", 1.0),
        ];
        let s = phase1_common::scenario(&edits);
        let env = EnvModel::build(&s).unwrap();
        let m = ExtractionModel::build(&s, &env).unwrap();
        let wind = env.wind_field(run);
        let mut ws = ExtractionWorkspace::default();
        let out = extraction::simulate(&m, &wind, &mut ws, None);
        match out.status {
            RunStatus::Ok => departed += 1,
            RunStatus::NoExit => assert!(out.error.is_some()),
            other => panic!("draw {run} {edits:?}: {other:?} {:?}", out.error),
        }
    }
    println!("{departed} of {draws} dispersed draws departed");
    assert!(departed > draws / 2);
}

/// A nose-down aircraft with a weak pull: gravity along the floor beats the pull and the
/// payload slides forward to the floor's forward end: no_exit, with that reason.
#[test]
fn a_payload_sliding_forward_stays_aboard_with_a_reason() {
    let (m, _) = build(&[
        ("extraction.traction_ratio", 0.05),
        ("bay.friction", 0.02),
        ("bay.static_friction", 0.02),
        ("environment.flying_angle_deg", -8.0),
    ]);
    let out = run_plain(&m);
    assert_eq!(out.status, RunStatus::NoExit);
    let why = out.error.unwrap();
    assert!(why.contains("slid forward"), "{why}");
    // Net forward acceleration (sin 8 deg - 0.05 - 0.02 cos 8 deg) g = 0.68 m/s^2; the trailing
    // corner starts 2.94 m from the forward end: it arrives after ~2.9 s, long before 30 s.
    assert!(out.end_time_s < 10.0, "{}", out.end_time_s);
}

/// Other floors: a ramp in two slopes, once convex (steeper aft: a second tip vertex) and once
/// concave (shallower aft: the corner crosses onto the next segment, no vertex contact).
#[test]
fn other_floor_polylines_run_through() {
    for (y2, expect_vertices) in [(-0.3, vec![1, 2, 3]), (-0.5, vec![1, 3])] {
        let s = phase1_common::scenario(&[]);
        let mut s = s;
        let bay = s.bay.as_mut().unwrap();
        bay.floor_x_m = vec![0.0, 9.0, 13.0, 17.446];
        bay.floor_y_m = vec![0.0, 0.0, y2, -0.64];
        let env = airdrop_mc::model::EnvModel::build(&s).unwrap();
        let m = airdrop_mc::model::extraction::ExtractionModel::build(&s, &env).unwrap();
        assert_eq!(m.floor.contact_vertices, expect_vertices);
        for k in [0.2, 1.0, 3.0] {
            let mut m = m.clone();
            let q = 0.5 * env.air.density_kgm3 * env.airspeed_mps.powi(2);
            m.traction_ratio = k;
            m.chute_drag_area_m2 = k * m.body.mass_kg * G / q;
            let out = run_plain(&m);
            assert_eq!(out.status, RunStatus::Ok, "y2 {y2}, K {k}: {:?}", out.error);
            println!(
                "y2 = {y2}, K = {k}: {}",
                Phase1Status::sequence_name(&out.status_sequence)
            );
        }
    }
}

/// Regression, a draw of the default campaign (K = 0.597, gust and random wind): sliding down
/// the ramp on the trailing corner and the sill, the CG passed the sill and the corner's normal
/// force fell through zero so slowly (the pull's nose-up moment almost balancing gravity's, the
/// corner's gap then growing only as t^3) that within the 1e-13 s event bracket it stayed within
/// round-off of zero. With the opening threshold at exactly zero the selection kept FLAT_RAMP
/// (lambda = +round-off), the event fired again at the same instant, 33 times: `diverged`
/// ("Zeno"). The opening now fires at lambda < -1e-12 m g (events::FORCE_EVENT_REL), above
/// round-off, so the selection sees it open and takes TIP_SILL. The run must now leave over the
/// sill like its neighbours in K (0.5 and 0.75 in the sweep table), with a TIP_SILL before CLEAR.
#[test]
fn zeno_at_k_0_597_slow_opening_of_the_heel_on_the_sill() {
    let edits = [
        ("bay.friction", 0.08347429544646259),
        ("bay.static_friction", 0.1079823545950232),
        ("extraction.traction_ratio", 0.5970692695244165),
        ("line.ea_n", 15759.922774042063),
        ("payload.cg_factor", 0.4655817656077153),
        ("wind.gust_band_top_m", 1200.0),
        ("wind.gust_direction_deg", 305.9897550362256),
        ("wind.gust_max_mps", 4.8737723875734265),
        ("wind.random_max_mps", 0.5786909657908178),
    ];
    let s = phase1_common::scenario(&edits);
    let env = airdrop_mc::model::EnvModel::build(&s).unwrap();
    let m = airdrop_mc::model::extraction::ExtractionModel::build(&s, &env).unwrap();
    let wind = env.wind_field(4213059788640743840);
    let mut ws = ExtractionWorkspace::default();
    let out = extraction::simulate(&m, &wind, &mut ws, None);
    assert_eq!(out.status, RunStatus::Ok, "{:?}", out.error);
    assert_eq!(
        Phase1Status::sequence_name(&out.status_sequence),
        "FLAT_FLOOR>TIP_BREAK>AIRBORNE>HEEL>FLAT_RAMP>TIP_SILL>CLEAR"
    );
    // No cascade left: a handful of events per step at most (a transfer and an opening).
    assert!(out.max_events_per_step <= 3, "{}", out.max_events_per_step);
    // The opening happens in the step where the cascade was (ending at 2.132 s).
    let t_sill = out.status_change_times_s[5];
    assert!((2.130..=2.132).contains(&t_sill), "TIP_SILL at {t_sill}");
}

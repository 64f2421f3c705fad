//! Phase 2 on the shipped scenarios: line sail against the angle of attack, refinement,
//! step halving, the stability refusal, traces.

mod phase2_common;
use phase2_common::*;

use airdrop_mc::scenario::Scenario;

/// Heavy-cargo ensemble: `runs` runs whose start velocity differs by k * 1e-12 m/s (far below
/// any physical meaning), at step `dt`. Returns (peak tensions, stretch times).
fn heavy_ensemble(dt: f64, runs: usize) -> (Vec<f64>, Vec<f64>) {
    let o = heavy_outcomes(dt, runs);
    (
        o.iter().map(|o| o.peak_line_tension_n).collect(),
        o.iter().map(|o| o.line_stretch_time_s.unwrap()).collect(),
    )
}

fn heavy_outcomes(dt: f64, runs: usize) -> Vec<airdrop_mc::model::line::LineOutcome> {
    let s = with(&Scenario::heavy_cargo(), &[("solver.line_dt_s", dt)]);
    let (env, _) = build(&s);
    let h0 = heavy_handover(&s, &env);
    (0..runs)
        .map(|k| {
            let mut h = h0;
            h.cg_velocity_bay_mps[0] += k as f64 * 1e-12;
            run_heavy(&s, &h)
        })
        .collect()
}

/// The step study behind `solver.line_dt_s` in both campaign files (docs/model.md):
/// `cargo test --release --test phase2_scenarios step_study -- --ignored --nocapture`.
#[test]
#[ignore]
fn step_study() {
    for dt in [2e-4, 1e-4, 5e-5, 2.5e-5] {
        let (p, st) = heavy_ensemble(dt, 128);
        let mut q = p.clone();
        q.sort_by(|a, b| a.partial_cmp(b).unwrap());
        println!(
            "heavy dt {dt:e}: 128-run median peak {:.0} N, q10 {:.0}, q90 {:.0}, max {:.0}; 16-run median {:.0}; median stretch {:.6} s",
            median(&mut p.clone()),
            q[12],
            q[115],
            q[127],
            median(&mut p[..16].to_vec()),
            median(&mut st.clone())
        );
    }
    let s = Scenario::missile_line_sail();
    for dt in [6.4e-4, 4e-4, 2e-4, 1e-4, 5e-5] {
        let o = run_free(&with(&s, &[("solver.line_dt_s", dt)]));
        println!(
            "missile dt {dt:e}: stretch {:.6} peak {:.1} margin {:.5} line_g {:.4} payload_g {:.4} sail {:.6}",
            o.line_stretch_time_s.unwrap(),
            o.peak_line_tension_n,
            o.tension_margin,
            o.peak_line_overload_g,
            o.peak_payload_overload_g,
            o.line_sail_index
        );
    }
}

use airdrop_mc::model::line::{self, LineOutcome, LineWorkspace};
use airdrop_mc::model::wind::WindField;
use airdrop_mc::run::{RunStatus, Trace};

/// Relative change of every summary field between two runs. The tension margin is compared
/// through 1 + margin (the strength ratio): a margin near zero has no meaningful relative change.
fn field_changes(a: &LineOutcome, b: &LineOutcome) -> Vec<(&'static str, f64)> {
    vec![
        (
            "line_stretch_time_s",
            rel(
                a.line_stretch_time_s.unwrap(),
                b.line_stretch_time_s.unwrap(),
            ),
        ),
        (
            "peak_line_tension_n",
            rel(a.peak_line_tension_n, b.peak_line_tension_n),
        ),
        (
            "1 + tension_margin",
            rel(1.0 + a.tension_margin, 1.0 + b.tension_margin),
        ),
        (
            "peak_line_overload_g",
            rel(a.peak_line_overload_g, b.peak_line_overload_g),
        ),
        (
            "peak_payload_overload_g",
            rel(a.peak_payload_overload_g, b.peak_payload_overload_g),
        ),
        ("line_sail_index", rel(a.line_sail_index, b.line_sail_index)),
    ]
}

/// Line sail on the missile: deploying along the body axis at alpha to the flow bows the line.
/// The index grows with alpha, at 20 deg it is at least ten times its 0-deg value, and with
/// the scenario's threshold (0.005) the 20-deg run is flagged and the 0-deg run is not.
#[test]
fn missile_line_sail_grows_with_angle_of_attack() {
    let s = Scenario::missile_line_sail();
    let o: Vec<LineOutcome> = [0.0, 10.0, 20.0]
        .iter()
        .map(|a| run_free(&with(&s, &[("payload.angle_of_attack_deg", *a)])))
        .collect();
    let idx: Vec<f64> = o.iter().map(|o| o.line_sail_index).collect();
    println!("line-sail index at 0, 10, 20 deg: {idx:?}");
    assert!(o.iter().all(|o| o.status == RunStatus::Ok));
    assert!(idx[0] < idx[1] && idx[1] < idx[2], "{idx:?}");
    assert!(idx[2] >= 10.0 * idx[0], "{idx:?}");
    assert!(o[2].line_sail && !o[0].line_sail);
}

/// Refinement on the missile: 40 + 29 segments against 80 + 58 (same spacing), both at
/// dt = 1e-4 s (within both stability limits), so only the discretisation changes. Stated
/// bounds (docs/model.md): line-sail index within 2% (measured 0.6%), stretch time within 0.5%
/// (measured 0.13%), peak tension within 10% (measured 6.8%). The peak converges slowly by
/// construction: B = 2 zeta m_b c scales with the segment mass, so the line's effective
/// viscosity falls as dx and the snatch front sharpens with refinement (20/40/80/160 segments
/// give 387/393/418/464 kN at dt = 5e-5 s).
#[test]
fn missile_refinement_40_to_80_segments() {
    let s = with(
        &Scenario::missile_line_sail(),
        &[("solver.line_dt_s", 1e-4)],
    );
    let a = run_free(&s);
    let b = run_free(&with(
        &s,
        &[("line.segments", 80.0), ("canopy.segments", 58.0)],
    ));
    let d_sail = rel(b.line_sail_index, a.line_sail_index);
    let d_peak = rel(b.peak_line_tension_n, a.peak_line_tension_n);
    let d_stretch = rel(
        b.line_stretch_time_s.unwrap(),
        a.line_stretch_time_s.unwrap(),
    );
    println!(
        "refinement 40 -> 80: sail {:.6} -> {:.6} ({:.2}%), peak {:.0} -> {:.0} N ({:.2}%), stretch {:.6} -> {:.6} s ({:.3}%)",
        a.line_sail_index,
        b.line_sail_index,
        100.0 * d_sail,
        a.peak_line_tension_n,
        b.peak_line_tension_n,
        100.0 * d_peak,
        a.line_stretch_time_s.unwrap(),
        b.line_stretch_time_s.unwrap(),
        100.0 * d_stretch
    );
    assert!(d_sail < 0.02, "sail index changes {d_sail}");
    assert!(d_stretch < 0.005, "stretch time changes {d_stretch}");
    assert!(d_peak < 0.10, "peak tension changes {d_peak}");
}

/// Halving the shipped step on the missile changes every summary field by less than 1%.
#[test]
fn missile_step_halving_changes_every_field_below_one_percent() {
    let s = Scenario::missile_line_sail();
    let dt = s.solver.line_dt_s;
    let a = run_free(&s);
    let b = run_free(&with(&s, &[("solver.line_dt_s", 0.5 * dt)]));
    for (name, d) in field_changes(&a, &b) {
        println!(
            "missile dt {dt:e} -> {:e}: {name} changes {:.3}%",
            0.5 * dt,
            100.0 * d
        );
        assert!(d < 0.01, "{name} changes by {d}");
    }
    assert_eq!(a.line_sail, b.line_sail);
}

/// Heavy cargo: a single run's snatch peak is sensitive to tiny perturbations (docs/model.md
/// Numerics), so the step rule applies to ensemble medians over runs whose start velocity
/// differs by k * 1e-12 m/s: halving the shipped step moves the median peak tension by less
/// than 2% and the median stretch time by less than 0.5%.
///
/// The brief's ensemble is 16 runs, and that is asserted as written. With this model's
/// single-run spread (sd ~4.3% of the peak) a 16-run median carries ~1.3% noise
/// (1.25 sd / sqrt(16)), so the difference of two such medians (~1.9% noise) barely resolves a
/// 2% bound: a pass there is weak evidence. The same bounds are therefore also asserted on 128
/// runs (noise ~0.7%, the bound at ~3 sigma), which is the check that a dt-dependent bias in
/// the snatch would fail.
#[test]
fn heavy_cargo_step_halving_on_ensemble_medians() {
    let dt = Scenario::heavy_cargo().solver.line_dt_s;
    let runs = 128;
    let (p1, s1) = heavy_ensemble(dt, runs);
    let (p2, s2) = heavy_ensemble(0.5 * dt, runs);
    let spread = |p: &[f64]| {
        let lo = p.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = p.iter().cloned().fold(0.0, f64::max);
        (hi - lo) / lo
    };
    let sd = |p: &[f64]| {
        let m = p.iter().sum::<f64>() / p.len() as f64;
        (p.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (p.len() - 1) as f64).sqrt() / m
    };
    let m16 = (
        median(&mut p1[..16].to_vec()),
        median(&mut p2[..16].to_vec()),
    );
    let (m1, m2) = (median(&mut p1.clone()), median(&mut p2.clone()));
    let (t1, t2) = (median(&mut s1.clone()), median(&mut s2.clone()));
    println!(
        "heavy cargo, {runs} runs: median peak {m1:.0} N (dt {dt:e}) vs {m2:.0} N (dt/2): {:.2}%; median stretch {t1:.6} vs {t2:.6} s: {:.3}%",
        100.0 * rel(m2, m1),
        100.0 * rel(t2, t1),
    );
    println!(
        "heavy cargo, first 16 runs: median peak {:.0} vs {:.0} N: {:.2}%; single-run spread (range) {:.1}% / {:.1}% of 16, {:.1}% / {:.1}% of {runs}; sd {:.1}% / {:.1}%",
        m16.0,
        m16.1,
        100.0 * rel(m16.1, m16.0),
        100.0 * spread(&p1[..16]),
        100.0 * spread(&p2[..16]),
        100.0 * spread(&p1),
        100.0 * spread(&p2),
        100.0 * sd(&p1),
        100.0 * sd(&p2),
    );
    assert!(
        rel(m16.1, m16.0) < 0.02,
        "16-run median peak moves by more than 2%"
    );
    let t16 = (
        median(&mut s1[..16].to_vec()),
        median(&mut s2[..16].to_vec()),
    );
    assert!(
        rel(t16.1, t16.0) < 0.005,
        "16-run median stretch time moves by more than 0.5%"
    );
    assert!(
        rel(m2, m1) < 0.02,
        "128-run median peak moves by more than 2%"
    );
    assert!(
        rel(t2, t1) < 0.005,
        "128-run median stretch time moves by more than 0.5%"
    );
}

/// A step above the Gershgorin limit is refused on `solver.line_dt_s`, naming the node, the
/// segments and the limit; with `solver.reduce_line_dt` the step becomes the limit. The limit
/// is checked against the analytic value for the uniform line: w_max = 2 c / dx.
#[test]
fn step_above_the_stability_limit_is_refused_or_reduced() {
    let s = Scenario::missile_line_sail();
    let (env, m) = build(&s);
    let lim = m.stability.clone();
    // Uniform line: c = sqrt(EA / mu), dx = L / n, w_max = 2 c / dx, bound 2.6 (damped).
    let mat = &m.materials[0];
    let c = (mat.ea_n / mat.mu_kgpm).sqrt();
    let dx = s.line.length_m / s.line.segments as f64;
    let expect = 2.6 / (2.0 * c / dx);
    assert!(
        rel(lim.dt_max_s, expect) < 1e-12,
        "{} vs {expect}",
        lim.dt_max_s
    );
    let too_big = with(&s, &[("solver.line_dt_s", 1.01 * lim.dt_max_s)]);
    let e = line::LineModel::build(&too_big, &env).unwrap_err();
    let msg = e.to_string();
    println!("{msg}");
    assert_eq!(e.path, "solver.line_dt_s");
    assert!(msg.contains("segment 1"), "{msg}");
    assert!(msg.contains(&format!("{:.6e}", lim.dt_max_s)), "{msg}");
    let mut reduced = too_big.clone();
    reduced.solver.reduce_line_dt = true;
    let (_, m2) = build(&reduced);
    assert_eq!(m2.dt_s, lim.dt_max_s);
    // At the limit the run is stable and finishes ok.
    let o = run_free(&reduced);
    assert_eq!(o.status, RunStatus::Ok, "{:?}", o.error);
    // The shipped heavy-cargo step is below its limit (bridle at the nominal length).
    let (_, mh) = build(&Scenario::heavy_cargo());
    assert!(mh.dt_s <= mh.stability.dt_max_s);
}

/// Results depend only on inputs: two runs agree bit for bit, also with a workspace reused
/// across different scenarios.
#[test]
fn deterministic_and_workspace_reuse() {
    let missile = Scenario::missile_line_sail();
    let heavy = Scenario::heavy_cargo();
    let (env_m, m_m) = build(&missile);
    let (env_h, m_h) = build(&heavy);
    let h = heavy_handover(&heavy, &env_h);
    let calm = WindField::calm();
    let mut ws = LineWorkspace::default();
    let a = line::simulate(&m_m, &env_m, &calm, None, &mut ws, None);
    let b = line::simulate(&m_h, &env_h, &calm, Some(&h), &mut ws, None);
    let a2 = line::simulate(&m_m, &env_m, &calm, None, &mut ws, None);
    let b2 = line::simulate(
        &m_h,
        &env_h,
        &calm,
        Some(&h),
        &mut LineWorkspace::default(),
        None,
    );
    assert_eq!(format!("{a:?}"), format!("{a2:?}"));
    assert_eq!(format!("{b:?}"), format!("{b2:?}"));
}

/// A non-finite start state ends the run with status `diverged`, no panic.
#[test]
fn non_finite_state_is_diverged() {
    let s = Scenario::heavy_cargo();
    let (env, _) = build(&s);
    let mut h = heavy_handover(&s, &env);
    h.cg_velocity_bay_mps[1] = f64::NAN;
    let o = run_heavy(&s, &h);
    assert_eq!(o.status, RunStatus::Diverged);
    assert!(o.error.as_deref().unwrap().contains("non-finite"));
    let mut sum = airdrop_mc::summary::Summary::default();
    o.fill_summary(&mut sum);
    assert!(sum.peak_line_tension_n.is_none());
    // Missing hand-over after extraction: refused, not a panic.
    let (env, m) = build(&s);
    let o = line::simulate(
        &m,
        &env,
        &WindField::calm(),
        None,
        &mut LineWorkspace::default(),
        None,
    );
    assert_eq!(o.status, RunStatus::Failed);
}

/// Heavy cargo from the hand-made hand-over: frame conversion and the start of the chain.
#[test]
fn heavy_cargo_start_state_and_summary() {
    let s = Scenario::heavy_cargo();
    let (env, m) = build(&s);
    let h = heavy_handover(&s, &env);
    let mut ws = LineWorkspace::default();
    ws.begin(&m, &env, &WindField::calm(), Some(&h)).unwrap();
    let n = ws.node_count();
    let v = env.airspeed_mps;
    // Payload: x flips, y on the drop altitude, velocity (V - vx_bay, vy_bay).
    assert_eq!(ws.x_m()[0], -20.0);
    assert_eq!(ws.y_m()[0], 600.0 - 1.5);
    assert_eq!(ws.vx_mps()[0], v - 12.0);
    assert_eq!(ws.vy_mps()[0], -3.0);
    // Pilot at the chute with the aircraft's velocity; bag 0.01 m towards it.
    assert_eq!(ws.x_m()[n - 1], -47.4);
    assert_eq!(ws.vx_mps()[n - 1], v);
    let gap = (ws.x_m()[n - 2] - ws.x_m()[0]).hypot(ws.y_m()[n - 2] - ws.y_m()[0]);
    assert!((gap - 0.01).abs() < 1e-12);
    let bridle = (27.4f64).hypot(1.5) - 0.01;
    assert!((ws.bridle_rest_length_m() - bridle).abs() < 1e-9);
    let o = run_heavy(&s, &h);
    assert_eq!(o.status, RunStatus::Ok);
    let mut sum = airdrop_mc::summary::Summary::default();
    o.fill_summary(&mut sum);
    let peak = sum.peak_line_tension_n.unwrap();
    assert!(
        (sum.tension_margin.unwrap() - (60.0 * 4500.0 / peak - 1.0)).abs() < 1e-12,
        "margin is N F_r / peak - 1"
    );
    assert!((sum.peak_line_overload_g.unwrap() - peak / (7000.0 * 9.80665)).abs() < 1e-12);
    println!("heavy cargo (hand-made hand-over): {o:?}");
}

/// Traces: one row per deployed node, bag and pilot at every `every_steps`-th step and at the
/// end; the pilot's tension is 0, times increase, and the payload's overload at rest in the
/// trace matches the summary's peak bound.
#[test]
fn trace_rows_follow_the_chain() {
    let s = Scenario::missile_line_sail();
    let (env, m) = build(&s);
    let mut tr = Trace::new(100);
    let o = line::simulate(
        &m,
        &env,
        &WindField::calm(),
        None,
        &mut LineWorkspace::default(),
        Some(&mut tr),
    );
    assert_eq!(o.status, RunStatus::Ok);
    let n_nodes = (m.segments() + 3) as u32;
    let first_t = tr.rows[0].t_s;
    assert_eq!(first_t, 0.0);
    // At t = 0 nothing is deployed: payload, bag, pilot.
    let at0: Vec<u32> = tr
        .rows
        .iter()
        .filter(|r| r.t_s == 0.0)
        .map(|r| r.node)
        .collect();
    assert_eq!(at0, vec![0, n_nodes - 2, n_nodes - 1]);
    let last_t = tr.rows.last().unwrap().t_s;
    assert!((last_t - o.end_time_s).abs() < 1e-12);
    let at_end: Vec<&airdrop_mc::model::line::LineTraceRow> =
        tr.rows.iter().filter(|r| r.t_s == last_t).collect();
    assert_eq!(at_end.len(), n_nodes as usize);
    assert!(tr.rows.windows(2).all(|w| w[1].t_s >= w[0].t_s));
    assert!(tr
        .rows
        .iter()
        .filter(|r| r.node == n_nodes - 1)
        .all(|r| r.tension_n == 0.0));
    let max_payload = tr
        .rows
        .iter()
        .filter(|r| r.node == 0)
        .map(|r| r.overload_x_g.hypot(r.overload_y_g))
        .fold(0.0, f64::max);
    assert!(max_payload <= o.peak_payload_overload_g * (1.0 + 1e-12));
}

/// The derived parameters of the missile scenario against the reference scenarios (docs/model.md).
#[test]
fn missile_parameters_match_the_reference() {
    let s = Scenario::missile_line_sail();
    let (env, m) = build(&s);
    assert!((env.airspeed_mps - 1.28 * 336.435).abs() < 0.2);
    assert_eq!(m.materials[0].ea_n, 28.0 * 40_000.0);
    assert_eq!(m.materials[1].ea_n, 28.0 * 40_000.0);
    assert!((m.materials[0].diameter_m - 14.5f64.sqrt() * 0.006).abs() < 1e-15);
    // Canopy: 80 kg over pi 14.02 / 4 m of fabric at 600 kg/m^3.
    let mu_c = 80.0 / (std::f64::consts::PI * 14.020 / 4.0);
    let d_c = (4.0 * mu_c / (std::f64::consts::PI * 600.0)).sqrt();
    assert!((m.materials[1].diameter_m - d_c).abs() < 1e-9);
    assert_eq!(m.bundle_breaking_force_n, 28.0 * 12_000.0);
    assert_eq!(m.segments(), 69);
    let total: f64 = m.node_mass_kg.iter().sum();
    assert!((total - (1088.435 + 30.0 + 80.0)).abs() < 1e-9);
}

/// After extraction the bridle's rest length is known only at hand-over: the stability limit is
/// re-checked then. A chute 1 mm beyond the bag makes the bridle the stiffest spring: the run
/// fails naming the bridle and the limit, or runs at the limit with `reduce_line_dt`.
#[test]
fn bridle_stability_is_rechecked_at_hand_over() {
    let s = Scenario::heavy_cargo();
    let (env, m) = build(&s);
    let mut h = heavy_handover(&s, &env);
    h.chute_bay_m = [h.cg_bay_m[0] + 0.011, h.cg_bay_m[1]];
    let o = run_heavy(&s, &h);
    assert_eq!(o.status, RunStatus::Failed);
    let msg = o.error.unwrap();
    println!("{msg}");
    assert!(
        msg.contains("solver.line_dt_s") && msg.contains("bridle"),
        "{msg}"
    );
    let lim = m.stability_limit(0.001);
    // The message's 7 significant figures agree with the limit at the nominal 1 mm.
    assert!(msg.contains(&format!("{:.6e}", lim.dt_max_s)), "{msg}");
    let mut r = s.clone();
    r.solver.reduce_line_dt = true;
    let mut ws = LineWorkspace::default();
    let (env, m) = build(&r);
    ws.begin(&m, &env, &WindField::calm(), Some(&h)).unwrap();
    assert!((ws.bridle_rest_length_m() - 0.001).abs() < 1e-12);
    assert_eq!(
        ws.dt_s(),
        m.stability_limit(ws.bridle_rest_length_m()).dt_max_s
    );
}

/// The wind enters every aerodynamic force through the relative velocity: a uniform headwind
/// w (the gust plateau covering the whole fall) with the payload flying at V - w over the
/// ground is the calm case at V, seen from a moving frame (Galilean invariance). Every
/// phase-2 summary field must agree within 1%. The runs differ by round-off only, but round-off
/// is amplified by the once-per-step release check and the snatch: a 1e-14 relative nudge of
/// the airspeed alone moves the fields by up to 0.4% (printed). The test has power: dropping
/// the wind from the pilot's drag alone moves the fields by 2-6%.
#[test]
fn uniform_wind_is_galilean() {
    let s = Scenario::missile_line_sail();
    let (env, m) = build(&s);
    let w = 20.0;
    let v = env.airspeed_mps;
    let calm = line::simulate(
        &m,
        &env,
        &WindField::calm(),
        None,
        &mut LineWorkspace::default(),
        None,
    );
    let mut s2 = s.clone();
    s2.environment.mach = Some((v - w) / env.air.speed_of_sound_mps);
    let (env2, m2) = build(&s2);
    // Plateau from H/2 = 800 m to 3H/4 = 1200 m: the whole fall from 1000 m.
    let head = WindField::new(w, 0.0, 1600.0, 0.0, 0.5, 1);
    assert_eq!(head.velocity_x(0.0, 1000.0), -w);
    let windy = line::simulate(&m2, &env2, &head, None, &mut LineWorkspace::default(), None);
    let mut s3 = s.clone();
    s3.environment.mach = Some(s.environment.mach.unwrap() * (1.0 + 1e-14));
    let nudged = run_free(&s3);
    for (name, d) in field_changes(&calm, &nudged) {
        println!("nudge: {name} differs by {d:.2e}");
    }
    for (name, d) in field_changes(&calm, &windy) {
        println!("galilean: {name} differs by {d:.2e}");
        assert!(d < 0.01, "{name} differs by {d}");
    }
}

/// Prints the shipped scenarios' stability limits (quoted in docs/model.md).
#[test]
#[ignore]
fn print_limits() {
    for s in [Scenario::heavy_cargo(), Scenario::missile_line_sail()] {
        let (_, m) = build(&s);
        println!(
            "{}: {:.4e} s, {}",
            s.name, m.stability.dt_max_s, m.stability.description
        );
    }
}

/// The missile's slender-body force at t = 0, computed here by hand from the scenario
/// (Jorgensen normal force on the nose-up side, axial force along -e_b, the pull-out
/// resistance towards the bag, gravity), against the payload's specific force in the trace.
/// The relative air velocity is -V0 e_x, so e_b = (cos a, sin a) and the normal (-sin a, cos a).
/// Bound 1e-9: the same formula in a different order of operations.
#[test]
fn slender_body_force_at_release_matches_a_hand_computation() {
    let s = Scenario::missile_line_sail();
    let (env, m) = build(&s);
    let mut tr = Trace::new(1_000_000);
    line::simulate(
        &m,
        &env,
        &WindField::calm(),
        None,
        &mut LineWorkspace::default(),
        Some(&mut tr),
    );
    let r0 = &tr.rows[0];
    assert_eq!((r0.t_s, r0.node), (0.0, 0));
    let a = 20f64.to_radians();
    let (d, l) = (0.457, 3.657);
    let s_ref = std::f64::consts::PI * d * d / 4.0;
    let cn = (2.0 * a).sin() * (a / 2.0).cos() + 0.65 * 1.2 * (d * l / s_ref) * a.sin().powi(2);
    let q = 0.5 * env.air.density_kgm3 * env.airspeed_mps.powi(2);
    let (fn_, fa, fp) = (q * s_ref * cn, q * s_ref * 0.5, 150.0);
    let fx = -fn_ * a.sin() - (fa + fp) * a.cos();
    let fy = fn_ * a.cos() - (fa + fp) * a.sin();
    let m0 = 1088.435 + 0.5 * 30.0 / 40.0;
    let g = 9.80665;
    println!(
        "payload specific force at t = 0: ({:.6}, {:.6}) g, by hand ({:.6}, {:.6}) g",
        r0.overload_x_g,
        r0.overload_y_g,
        fx / (m0 * g),
        fy / (m0 * g)
    );
    assert!(rel(r0.overload_x_g, fx / (m0 * g)) < 1e-9);
    assert!(rel(r0.overload_y_g, fy / (m0 * g)) < 1e-9);
}

/// The pilot's drag area ramps from zero over `pilot.fill_time_s`: at t = 0 the pilot (on an
/// unstretched bridle) feels nothing but gravity, while fully open it decelerates at
/// 1/2 rho V_rel^2 C_A A0 / m.
#[test]
fn pilot_drag_ramps_over_the_fill_time() {
    let s = Scenario::missile_line_sail();
    let pilot_row0 = |s: &Scenario| {
        let (env, m) = build(s);
        let mut tr = Trace::new(1_000_000);
        line::simulate(
            &m,
            &env,
            &WindField::calm(),
            None,
            &mut LineWorkspace::default(),
            Some(&mut tr),
        );
        let n = (m.segments() + 3) as u32;
        let r = tr
            .rows
            .iter()
            .find(|r| r.t_s == 0.0 && r.node == n - 1)
            .unwrap()
            .clone();
        (env, r)
    };
    let (env, open) = pilot_row0(&s);
    let (_, ramped) = pilot_row0(&with(&s, &[("pilot.fill_time_s", 0.1)]));
    assert_eq!((ramped.overload_x_g, ramped.overload_y_g), (0.0, 0.0));
    // Fully open: drag along the relative wind of the pilot, V0 e_x - v_ej e_b.
    let a = 20f64.to_radians();
    let v = [env.airspeed_mps - 30.0 * a.cos(), -30.0 * a.sin()];
    let speed = v[0].hypot(v[1]);
    let area = 0.8 * std::f64::consts::PI * 1.524f64.powi(2) / 4.0;
    let f = 0.5 * env.air.density_kgm3 * speed * speed * area;
    let m = 8.0 + 0.25;
    let expect = f / (m * 9.80665);
    let got = open.overload_x_g.hypot(open.overload_y_g);
    assert!(rel(got, expect) < 1e-9, "{got} vs {expect}");
}

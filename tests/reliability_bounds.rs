//! Inputs that made runs hang, exhaust memory or report nonsense as `ok`: each is refused by
//! validation, or ends its run with a status and a reason. The in-loop guards are exercised on
//! models altered after the build (validation keeps them out of reach otherwise).

mod phase1_common;

use airdrop_mc::model::extraction::{self, ExtractionWorkspace};
use airdrop_mc::model::line::{LineWorkspace, Progress};
use airdrop_mc::model::steps::MAX_STEPS;
use airdrop_mc::model::wind::WindField;
use airdrop_mc::model::Model;
use airdrop_mc::run::RunStatus;
use airdrop_mc::scenario::{paths, Scenario};

fn refused(s: &Scenario, path: &str, v: f64) -> airdrop_mc::error::InputError {
    let s = paths::set_f64(s, path, v).unwrap();
    Model::build(&s).expect_err("must be refused")
}

#[test]
fn runs_that_never_end_phase2_step_count_is_bounded() {
    for s in [Scenario::heavy_cargo(), Scenario::missile_line_sail()] {
        for v in [1e-300, 1e-9] {
            let e = refused(&s, "solver.line_dt_s", v);
            assert_eq!(e.path, "solver.line_dt_s", "{e}");
            assert!(
                e.rule.contains(&format!("at most {MAX_STEPS} steps")),
                "{e}"
            );
        }
        let e = refused(&s, "solver.line_time_limit_s", 1e300);
        assert!(e.rule.contains("steps"), "{e}");
    }
    // With the step reduced to the stability limit the reduced step counts.
    let s = paths::set_f64(
        &Scenario::missile_line_sail(),
        "solver.line_time_limit_s",
        1e4,
    )
    .unwrap();
    let mut s = paths::set_f64(&s, "solver.line_dt_s", 1.0).unwrap();
    s.solver.reduce_line_dt = true;
    let e = Model::build(&s).expect_err("refused");
    assert!(e.rule.contains("reduced to the stability limit"), "{e}");
}

#[test]
fn runs_that_never_end_phase1_loop_guard_gives_diverged() {
    let (mut m, _) = phase1_common::build(&[]);
    // A step far below the one the build bounded the count with.
    m.dt_s = 1e-7;
    let mut ws = ExtractionWorkspace::default();
    let out = extraction::simulate(&m, &WindField::calm(), &mut ws, None);
    assert_eq!(out.status, RunStatus::Diverged);
    let why = out.error.unwrap();
    assert!(why.contains("more than 606 steps"), "{why}");
    assert_eq!(out.steps, 607);
}

#[test]
fn runs_that_never_end_phase2_loop_guard_gives_diverged() {
    let s = Scenario::missile_line_sail();
    let m = Model::build(&s).unwrap();
    let wind = m.env.wind_field(1);
    let mut ws = LineWorkspace::default();
    ws.begin(&m.line, &m.env, &wind, None).unwrap();
    ws.set_step_budget(100);
    let mut progress = Progress::Running;
    let mut steps = 0;
    while progress == Progress::Running {
        progress = ws.step(None);
        steps += 1;
    }
    assert_eq!(progress, Progress::Diverged);
    assert_eq!(steps, 101);
    let out = ws.outcome();
    assert_eq!(out.status, RunStatus::Diverged);
    assert!(out.error.unwrap().contains("more than 100 steps"));
}

#[test]
fn nonsense_reported_as_ok_pitch_beyond_half_turn_gives_diverged() {
    let (mut m, _) = phase1_common::build(&[]);
    // Spinning from the start: out of phase 1's domain within a fraction of a second.
    m.initial_u = [0.0, 0.0, 40.0];
    m.candidates.clear(); // no contact: free flight
    let mut ws = ExtractionWorkspace::default();
    let out = extraction::simulate(&m, &WindField::calm(), &mut ws, None);
    assert_eq!(out.status, RunStatus::Diverged, "{:?}", out.error);
    assert!(out.error.unwrap().contains("beyond a half turn"));
}

#[test]
fn nonsense_reported_as_ok_wind_beyond_any_recorded_is_refused() {
    let s = Scenario::heavy_cargo();
    for p in ["wind.random_max_mps", "wind.gust_max_mps"] {
        let e = refused(&s, p, 4294967296.0);
        assert_eq!(e.path, p);
        assert!(e.rule.contains("150"), "{e}");
        assert_eq!(e.value, "4294967296");
    }
    paths::set_f64(&s, "wind.gust_max_mps", 150.0)
        .map(|s| Model::build(&s).expect("150 m/s is allowed"))
        .unwrap();
}

#[test]
fn sizes_that_exhaust_memory_segments_are_bounded_before_allocating() {
    let s = Scenario::missile_line_sail();
    for (p, v) in [
        ("line.segments", 2147483648.0),
        ("line.segments", 20000000.0),
        ("canopy.segments", 4294967295.0),
    ] {
        let t = std::time::Instant::now();
        let e = refused(&s, p, v);
        assert_eq!(e.path, p, "{e}");
        assert!(e.rule.contains("at most 1000"), "{e}");
        // Refused before sizing anything (20 million segments took 20 s and 800 MB).
        assert!(t.elapsed().as_secs_f64() < 1.0);
    }
    let s = paths::set_f64(&s, "line.segments", 900.0).unwrap();
    let mut s = paths::set_f64(&s, "canopy.segments", 100.0).unwrap();
    s.solver.reduce_line_dt = true;
    Model::build(&s).expect("1000 segments are allowed");
}

#[test]
fn danger_points_unbounded_count_is_refused_without_phase1() {
    // 1000 points gave 5.4 GB of trace memory for the missile, which has no phase 1.
    let mut s = Scenario::missile_line_sail();
    s.payload.danger_points = (0..1000)
        .map(|i| airdrop_mc::scenario::DangerPoint {
            name: "A".repeat(i % 3 + 1),
            x_m: 1.0,
            y_m: 0.1,
        })
        .collect();
    let e = Model::build(&s).expect_err("refused");
    assert_eq!(e.path, "payload.danger_points");
}

//! Every refusal of `ExtractionModel::build` names the path, the value and the rule.

mod phase1_common;

use phase1_common::scenario;

use airdrop_mc::error::InputError;
use airdrop_mc::model::extraction::ExtractionModel;
use airdrop_mc::model::EnvModel;
use airdrop_mc::scenario::Scenario;

fn refuse(s: &Scenario) -> InputError {
    let env = EnvModel::build(s).expect("environment is valid");
    ExtractionModel::build(s, &env).expect_err("must be refused")
}

fn refused_edit(path: &str, value: f64) -> InputError {
    refuse(&scenario(&[(path, value)]))
}

fn assert_rule(e: &InputError, path: &str, rule_part: &str) {
    assert_eq!(e.path, path, "{e}");
    assert!(
        e.rule.contains(rule_part),
        "rule of {e} lacks '{rule_part}'"
    );
    assert!(!e.value.is_empty(), "{e} has no value");
}

#[test]
fn the_reference_scenario_is_accepted() {
    let s = Scenario::heavy_cargo();
    let env = EnvModel::build(&s).unwrap();
    let m = ExtractionModel::build(&s, &env).unwrap();
    // (CA)_e from K: 1/2 rho V^2 (CA)_e = K m g.
    let q = 0.5 * env.air.density_kgm3 * env.airspeed_mps.powi(2);
    assert!((q * m.chute_drag_area_m2 - 0.2 * 7000.0 * 9.80665).abs() < 1e-9);
}

#[test]
fn mass_must_be_positive() {
    assert_rule(
        &refused_edit("payload.mass_kg", 0.0),
        "payload.mass_kg",
        "> 0",
    );
    assert_rule(
        &refused_edit("payload.mass_kg", -5.0),
        "payload.mass_kg",
        "> 0",
    );
}

#[test]
fn length_height_and_inertia_must_be_positive() {
    assert_rule(
        &refused_edit("payload.length_m", 0.0),
        "payload.length_m",
        "> 0",
    );
    assert_rule(
        &refused_edit("payload.height_m", -1.0),
        "payload.height_m",
        "> 0",
    );
    assert_rule(
        &refused_edit("payload.pitch_inertia_kgm2", 0.0),
        "payload.pitch_inertia_kgm2",
        "> 0",
    );
}

#[test]
fn cg_factor_must_lie_inside_the_payload_away_from_its_faces() {
    // 1e-9 and 0.999999999 gave ok rows with 197 deg and 1e7 deg of pitch.
    for v in [0.0, 1.0, 1.2, -0.1, 1e-9, 0.999999999, 0.049] {
        assert_rule(
            &refused_edit("payload.cg_factor", v),
            "payload.cg_factor",
            "[0.05, 0.95]",
        );
    }
    for v in [0.05, 0.467, 0.95] {
        let s = scenario(&[("payload.cg_factor", v)]);
        let env = EnvModel::build(&s).unwrap();
        ExtractionModel::build(&s, &env).expect("inside the bound");
    }
}

#[test]
fn a_payload_thinner_than_a_plank_is_refused() {
    // length 0.01 m gave an ok row with 257 deg of pitch and danger points outside the box.
    assert_rule(
        &refused_edit("payload.length_m", 0.01),
        "payload.length_m",
        "length / height",
    );
    let e = refuse(&scenario(&[
        ("payload.length_m", 30.0),
        ("payload.height_m", 2.2),
    ]));
    assert_rule(&e, "payload.length_m", "[0.1, 10]");
}

#[test]
fn a_bay_kilometres_long_or_a_floor_steeper_than_a_wall_is_refused() {
    // floor_y_m.2 = -6.4e299 gave an ok row.
    assert_rule(
        &refused_edit("bay.floor_y_m.2", -6.4e299),
        "bay.floor_y_m.2",
        "[-1000, 1000]",
    );
    assert_rule(
        &refused_edit("bay.floor_y_m.2", -9.0),
        "bay.floor_y_m.2",
        "slope",
    );
    assert_rule(
        &refused_edit("bay.ceiling_x_m.1", 2000.0),
        "bay.ceiling_x_m.1",
        "[-1000, 1000]",
    );
}

#[test]
fn danger_points_duplicate_names_are_refused() {
    let mut s = Scenario::heavy_cargo();
    s.payload.danger_points[1].name = "A".into();
    let e = refuse(&s);
    assert_rule(&e, "payload.danger_points.1.name", "unique");
}

#[test]
fn danger_points_unbounded_count_is_refused() {
    let mut s = Scenario::heavy_cargo();
    let p = s.payload.danger_points[0].clone();
    s.payload.danger_points = (0..1000)
        .map(|i| airdrop_mc::scenario::DangerPoint {
            name: format!("P{i}"),
            ..p.clone()
        })
        .collect();
    assert_rule(&refuse(&s), "payload.danger_points", "at most 64");
    s.payload.danger_points.truncate(64);
    let env = EnvModel::build(&s).unwrap();
    ExtractionModel::build(&s, &env).expect("64 points are allowed");
}

#[test]
fn danger_points_outside_the_box_are_refused() {
    assert_rule(
        &refused_edit("payload.danger_points.0.x_m", 5.5),
        "payload.danger_points.0.x_m",
        "inside the payload box",
    );
    assert_rule(
        &refused_edit("payload.danger_points.2.y_m", -0.1),
        "payload.danger_points.2.y_m",
        "inside the payload box",
    );
}

#[test]
fn phase1_step_above_its_stability_bound_is_refused() {
    // dt = 5 s gave an ok row with 241 deg of pitch, dt = 30 s 9171 deg.
    for dt in [5.0, 30.0, 1.0] {
        assert_rule(
            &refused_edit("solver.dt_s", dt),
            "solver.dt_s",
            "stability limit",
        );
    }
    // The step study's largest step passes at its largest traction ratio with the
    // dispersion's strongest wind.
    let s = scenario(&[
        ("solver.dt_s", 0.2),
        ("extraction.traction_ratio", 4.0),
        ("wind.gust_max_mps", 15.0),
        ("wind.random_max_mps", 1.0),
    ]);
    let env = EnvModel::build(&s).unwrap();
    ExtractionModel::build(&s, &env).expect("0.2 s is inside the bound");
}

#[test]
fn runs_that_never_end_are_refused_by_the_step_count_bound() {
    for (path, v) in [
        ("solver.dt_s", 1e-300),
        ("solver.dt_s", 1e-9),
        ("solver.after_clear_s", 1e300),
        ("solver.time_limit_s", 1e300),
    ] {
        let e = refused_edit(path, v);
        assert!(e.rule.contains("at most 10000000 steps"), "{e}");
        assert!(e.path == path || e.path == "solver.dt_s", "{e}");
    }
}

#[test]
fn friction_must_be_non_negative() {
    assert_rule(&refused_edit("bay.friction", -0.01), "bay.friction", ">= 0");
}

#[test]
fn static_friction_must_not_be_below_kinetic() {
    let e = refuse(&scenario(&[
        ("bay.friction", 0.2),
        ("bay.static_friction", 0.15),
    ]));
    assert_rule(&e, "bay.static_friction", ">= bay.friction");
}

#[test]
fn restitution_must_lie_in_zero_one() {
    assert_rule(
        &refused_edit("bay.restitution", -0.1),
        "bay.restitution",
        "[0, 1]",
    );
    assert_rule(
        &refused_edit("bay.restitution", 1.5),
        "bay.restitution",
        "[0, 1]",
    );
}

#[test]
fn step_and_time_limits_must_be_positive() {
    for p in ["solver.dt_s", "solver.time_limit_s", "solver.after_clear_s"] {
        assert_rule(&refused_edit(p, 0.0), p, "> 0");
        assert_rule(&refused_edit(p, -1.0), p, "> 0");
    }
}

#[test]
fn polylines_need_equal_lengths() {
    let mut s = Scenario::heavy_cargo();
    s.bay.as_mut().unwrap().floor_y_m.pop();
    assert_rule(
        &refuse(&s),
        "bay.floor_y_m",
        "as many values as bay.floor_x_m",
    );
    let mut s = Scenario::heavy_cargo();
    s.bay.as_mut().unwrap().ceiling_x_m.push(20.0);
    assert_rule(
        &refuse(&s),
        "bay.ceiling_y_m",
        "as many values as bay.ceiling_x_m",
    );
}

#[test]
fn polylines_need_two_points() {
    let mut s = Scenario::heavy_cargo();
    let bay = s.bay.as_mut().unwrap();
    bay.floor_x_m = vec![0.0];
    bay.floor_y_m = vec![0.0];
    assert_rule(&refuse(&s), "bay.floor_x_m", "at least 2 points");
    let mut s = Scenario::heavy_cargo();
    let bay = s.bay.as_mut().unwrap();
    bay.ceiling_x_m = vec![0.0];
    bay.ceiling_y_m = vec![3.4];
    assert_rule(&refuse(&s), "bay.ceiling_x_m", "at least 2 points");
}

#[test]
fn polylines_must_be_functions_of_x() {
    assert_rule(
        &refused_edit("bay.floor_x_m.1", 0.0),
        "bay.floor_x_m.1",
        "increase strictly",
    );
    assert_rule(
        &refused_edit("bay.floor_x_m.2", 8.0),
        "bay.floor_x_m.2",
        "increase strictly",
    );
    assert_rule(
        &refused_edit("bay.ceiling_x_m.1", -1.0),
        "bay.ceiling_x_m.1",
        "increase strictly",
    );
}

#[test]
fn the_payload_must_start_on_one_floor_segment() {
    // Leading face on the ramp, trailing part on the level floor: across the break.
    assert_rule(
        &refused_edit("payload.installation_position_m", 10.0),
        "payload.installation_position_m",
        "must lie on one floor segment",
    );
    // Trailing part forward of the floor's start.
    assert_rule(
        &refused_edit("payload.installation_position_m", 3.0),
        "payload.installation_position_m",
        "must lie on one floor segment",
    );
    // Aft of the sill.
    assert_rule(
        &refused_edit("payload.installation_position_m", 30.0),
        "payload.installation_position_m",
        "must lie on one floor segment",
    );
    // Wholly on the ramp is fine (the face lies along it).
    let s = scenario(&[("payload.installation_position_m", 16.0)]);
    let env = EnvModel::build(&s).unwrap();
    let m = ExtractionModel::build(&s, &env).unwrap();
    assert!(m.initial_q[2] < 0.0);
}

#[test]
fn traction_ratio_must_be_non_negative_and_line_length_positive() {
    assert_rule(
        &refused_edit("extraction.traction_ratio", -0.1),
        "extraction.traction_ratio",
        ">= 0",
    );
    assert_rule(
        &refused_edit("extraction.line_length_m", 0.0),
        "extraction.line_length_m",
        "> 0",
    );
}

#[test]
fn phase_one_fields_are_required_after_extraction() {
    let rule = "required for deployment.mode = after_extraction";
    let mut s = Scenario::heavy_cargo();
    s.payload.cg_factor = None;
    assert_rule(&refuse(&s), "payload.cg_factor", rule);
    let mut s = Scenario::heavy_cargo();
    s.payload.height_m = None;
    assert_rule(&refuse(&s), "payload.height_m", rule);
    let mut s = Scenario::heavy_cargo();
    s.payload.installation_position_m = None;
    assert_rule(&refuse(&s), "payload.installation_position_m", rule);
    let mut s = Scenario::heavy_cargo();
    s.bay = None;
    assert_rule(&refuse(&s), "bay", rule);
    let mut s = Scenario::heavy_cargo();
    s.extraction = None;
    assert_rule(&refuse(&s), "extraction", rule);
}

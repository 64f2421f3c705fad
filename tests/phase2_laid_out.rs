//! `deployment.laid_out_angle_deg`: a free deployment that starts with the line and canopy out
//! of the bag, straight at their rest lengths (validated when the model is built).

use airdrop_mc::model::line::{LineModel, LineWorkspace, Progress};
use airdrop_mc::model::wind::WindField;
use airdrop_mc::model::{EnvModel, Model};
use airdrop_mc::scenario::Scenario;

/// The missile's free deployment laid out along `angle_deg` (no ejection speed).
fn laid_out(angle_deg: f64) -> Scenario {
    let mut s = Scenario::missile_line_sail();
    s.deployment.ejection_speed_mps = None;
    s.deployment.laid_out_angle_deg = Some(angle_deg);
    s
}

fn begin(s: &Scenario) -> (LineModel, LineWorkspace) {
    let env = EnvModel::build(s).unwrap();
    let m = LineModel::build(s, &env).unwrap();
    let mut ws = LineWorkspace::default();
    ws.begin(&m, &env, &WindField::calm(), None).unwrap();
    (m, ws)
}

#[test]
fn laid_out_is_refused_after_extraction_with_an_ejection_speed_and_out_of_range() {
    let mut s = Scenario::heavy_cargo();
    s.deployment.laid_out_angle_deg = Some(0.0);
    let e = Model::build(&s).unwrap_err().to_string();
    assert!(
        e.contains("deployment.laid_out_angle_deg") && e.contains("deployment.mode = \"free\""),
        "{e}"
    );
    let mut s = laid_out(10.0);
    s.deployment.ejection_speed_mps = Some(30.0);
    let e = Model::build(&s).unwrap_err().to_string();
    assert!(
        e.contains("deployment.ejection_speed_mps") && e.contains("laid_out_angle_deg"),
        "{e}"
    );
    for bad in [180.5, -181.0, f64::NAN] {
        let e = Model::build(&laid_out(bad)).unwrap_err().to_string();
        assert!(e.contains("deployment.laid_out_angle_deg"), "{bad}: {e}");
    }
    assert!(Model::build(&laid_out(-180.0)).is_ok());
    // Without the angle a free deployment still needs its ejection speed.
    let mut s = Scenario::missile_line_sail();
    s.deployment.ejection_speed_mps = None;
    let e = Model::build(&s).unwrap_err().to_string();
    assert!(e.contains("deployment.ejection_speed_mps"), "{e}");
}

#[test]
fn the_chain_starts_straight_at_rest_lengths_stretched_with_the_payloads_velocity() {
    let angle: f64 = -30.0;
    let (m, ws) = begin(&laid_out(angle));
    let big_n = m.segments();
    let (uy, ux) = angle.to_radians().sin_cos();
    let (x0, y0) = (ws.x_m()[0], ws.y_m()[0]);
    let (vx0, vy0) = (ws.vx_mps()[0], ws.vy_mps()[0]);
    assert!(vx0 > 0.0 && vy0 == 0.0, "the payload flies at the airspeed");
    let mut s = 0.0;
    for i in 0..=big_n + 2 {
        if (1..=big_n).contains(&i) {
            s += m.seg_l0_m[i];
        }
        let along = if i == big_n + 2 {
            s + ws.bridle_rest_length_m()
        } else {
            s
        };
        let (x, y) = (ws.x_m()[i], ws.y_m()[i]);
        assert!(
            (x - (x0 + along * ux)).abs() < 1e-12 && (y - (y0 + along * uy)).abs() < 1e-12,
            "node {i} at ({x}, {y})"
        );
        assert_eq!((ws.vx_mps()[i], ws.vy_mps()[i]), (vx0, vy0), "node {i}");
    }
    assert!((s - m.full_length_m).abs() < 1e-12);
    assert!(ws.is_stretched());
    assert_eq!(ws.n_deployed(), big_n);
    assert_eq!(ws.line_stretch_time_s(), Some(0.0));
    // The bag rides the apex: its mass counts there, none in the bag node.
    assert_eq!(ws.mass_kg(big_n + 1), 0.0);
    assert!(ws.mass_kg(big_n) > m.bag_mass_kg);
}

/// The option is the test hook `set_full_chain` made a scenario key: the same start, pins
/// and steps give the same bits.
#[test]
fn a_laid_out_run_is_bit_identical_to_the_same_chain_set_by_hand() {
    let mut s = laid_out(-60.0);
    let big_n = (s.line.segments + s.canopy.segments) as usize;
    s.deployment.pinned_nodes = vec![0];
    let (_, mut a) = begin(&s);
    let pos: Vec<[f64; 2]> = (0..a.node_count())
        .map(|i| [a.x_m()[i], a.y_m()[i]])
        .collect();
    let vel: Vec<[f64; 2]> = (0..a.node_count())
        .map(|i| [a.vx_mps()[i], a.vy_mps()[i]])
        .collect();
    let mut plain = Scenario::missile_line_sail();
    plain.deployment.pinned_nodes = vec![0];
    let (_, mut b) = begin(&plain);
    b.set_full_chain(&pos, &vel);
    assert_eq!(pos[big_n + 1], pos[big_n]);
    // 500 steps: 0.1 s, within the run's 0.2 s after line stretch.
    for _ in 0..500 {
        assert_eq!(a.step(None), Progress::Running);
        assert_eq!(b.step(None), Progress::Running);
    }
    assert_eq!(a.x_m(), b.x_m());
    assert_eq!(a.y_m(), b.y_m());
    assert_eq!(a.vx_mps(), b.vx_mps());
    assert_eq!(a.vy_mps(), b.vy_mps());
    // It did move: the apex flew on at the airspeed and swung about the pinned payload.
    assert!((a.x_m()[big_n] - pos[big_n][0]).abs() > 1.0);
}

#[test]
fn no_laid_out_angle_is_the_default_and_is_left_out_of_a_written_scenario() {
    let a = Scenario::missile_line_sail();
    assert!(a.deployment.laid_out_angle_deg.is_none());
    assert!(!toml::to_string(&a).unwrap().contains("laid_out"));
}

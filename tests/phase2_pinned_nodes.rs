//! `deployment.pinned_nodes`: the scenario key that holds phase-2 nodes fixed in the ground
//! frame (anchored set-ups), validated when the model is built.

use airdrop_mc::model::line::{LineModel, LineWorkspace, Progress};
use airdrop_mc::model::wind::WindField;
use airdrop_mc::model::{EnvModel, Model};
use airdrop_mc::scenario::Scenario;

/// The missile's free deployment with `pins`.
fn missile(pins: Vec<u32>) -> Scenario {
    let mut s = Scenario::missile_line_sail();
    s.deployment.pinned_nodes = pins;
    s
}

#[test]
fn pinned_nodes_are_refused_outside_the_chain_and_twice() {
    let s = Scenario::missile_line_sail();
    let big_n = s.line.segments + s.canopy.segments;
    // The pilot (N + 2) is the last node.
    assert!(Model::build(&missile(vec![0, big_n + 2])).is_ok());
    let e = Model::build(&missile(vec![0, big_n + 3])).unwrap_err();
    let text = e.to_string();
    assert!(text.contains("deployment.pinned_nodes.1"), "{text}");
    assert!(text.contains(&format!("{}", big_n + 3)), "{text}");
    assert!(text.contains("must be a node of the chain"), "{text}");
    let e = Model::build(&missile(vec![3, 3])).unwrap_err().to_string();
    assert!(
        e.contains("deployment.pinned_nodes.1") && e.contains("twice"),
        "{e}"
    );
}

#[test]
fn a_pinned_payload_stays_put_at_rest_while_the_line_deploys() {
    let s = missile(vec![0]);
    let env = EnvModel::build(&s).unwrap();
    let m = LineModel::build(&s, &env).unwrap();
    let mut ws = LineWorkspace::default();
    ws.begin(&m, &env, &WindField::calm(), None).unwrap();
    let (x0, y0) = (ws.x_m()[0], ws.y_m()[0]);
    assert_eq!((ws.vx_mps()[0], ws.vy_mps()[0]), (0.0, 0.0));
    let mut steps = 0;
    while ws.step(None) == Progress::Running && steps < 20_000 {
        steps += 1;
        // Bit for bit: a pinned node's derivative is zero, so RK4 never moves it.
        assert_eq!((ws.x_m()[0], ws.y_m()[0]), (x0, y0));
        assert_eq!((ws.vx_mps()[0], ws.vy_mps()[0]), (0.0, 0.0));
    }
    // The rest of the chain did move: the bag left the anchored payload.
    assert!(ws.n_deployed() > 0, "no node deployed in {steps} steps");
    let pilot = ws.x_m().len() - 1;
    assert!(((ws.x_m()[pilot] - x0).powi(2) + (ws.y_m()[pilot] - y0).powi(2)).sqrt() > 1.0);
}

#[test]
fn no_pins_is_the_default_and_changes_nothing() {
    let a = Scenario::missile_line_sail();
    assert!(a.deployment.pinned_nodes.is_empty());
    // The key is left out of a scenario written back (shipped files stay as they are).
    let text = toml::to_string(&a).unwrap();
    assert!(!text.contains("pinned_nodes"), "{text}");
}

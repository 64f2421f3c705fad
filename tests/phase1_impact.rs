//! A single-corner impact against rigid-body impact theory.

mod phase1_common;

use phase1_common::{build, run, G};

use airdrop_mc::model::extraction::geometry::{rotate, TRAILING};

/// The payload, pitched 0.1 rad leading end up, falls without rotation towards the level floor
/// and lands on its trailing corner. Before the impact it is in free fall, integrated exactly,
/// so the impact time is t* = (-v0 + sqrt(v0^2 + 2 g h0)) / g. At the impact (frictionless,
/// restitution e) the normal impulse is P = -(1 + e) v- / D with D = 1/m + (r x n)^2 / I; it
/// leaves the tangential CG velocity unchanged, sets the corner's normal velocity to -e v-, and
/// costs (1 - e^2) v-^2 / (2 D) of energy (Kelvin's theorem for a single frictionless impact).
/// The event is located where the gap is -1e-10 m (the event offset), i.e. ~5e-11 s past the
/// contact at v- ~ 2.2 m/s; in that time the velocity changes by g * 5e-11 ~ 5e-10 m/s: that
/// sets the tolerances on time (1e-10 s) and on velocities (1e-9 m/s).
#[test]
fn single_corner_impact_matches_impact_theory() {
    for e in [0.0, 0.5] {
        let (mut m, _) = build(&[
            ("extraction.traction_ratio", 0.0),
            ("bay.restitution", e),
            ("solver.dt_s", 1e-3),
            ("solver.time_limit_s", 0.2),
        ]);
        let th: f64 = 0.1;
        let h0 = 0.05;
        let (vx0, vy0) = (1.0, -2.0);
        let r = rotate(th, m.body.corners_body_m[TRAILING]);
        m.initial_q = [5.0, h0 - r.y, th];
        m.initial_u = [vx0, vy0, 0.0];
        let (out, rows) = run(&m, 1);
        let t_star = (vy0 + (vy0 * vy0 + 2.0 * G * h0).sqrt()) / G;
        let i = rows.iter().position(|r| r.event).expect("an impact event");
        let ev = &rows[i];
        assert!(
            (ev.t_s - t_star).abs() < 1e-10,
            "e = {e}: impact at {} vs {t_star}",
            ev.t_s
        );
        let v_minus = vy0 - G * t_star;
        let (mass, inertia) = (m.body.mass_kg, m.body.inertia_kgm2);
        let d = 1.0 / mass + r.x * r.x / inertia;
        let p = -(1.0 + e) * v_minus / d;
        assert!(
            (ev.vx_mps - vx0).abs() < 1e-9,
            "tangential velocity changed"
        );
        assert!(
            (ev.vy_mps - (v_minus + p / mass)).abs() < 1e-9,
            "e = {e}: vy {}",
            ev.vy_mps
        );
        let w = ev.pitch_rate_dps.to_radians();
        assert!((w - r.x * p / inertia).abs() < 1e-9, "e = {e}: w {w}");
        // The corner's normal velocity after the impact: -e v-.
        let vn = ev.vy_mps + w * r.x;
        assert!(
            (vn + e * v_minus).abs() < 1e-9,
            "e = {e}: corner normal velocity {vn}"
        );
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
        let loss = energy(&rows[i - 1]) - energy(ev);
        let expected = (1.0 - e * e) * v_minus * v_minus / (2.0 * d);
        // Energy differences of ~1e4 J: velocity tolerance 1e-9 m/s * momentum ~ 1e-5 J.
        assert!(
            (loss - expected).abs() < 1e-4,
            "e = {e}: loss {loss} vs {expected}"
        );
        let expect_status = if e == 0.0 { "HEEL" } else { "AIRBORNE" };
        assert_eq!(
            out.status_sequence[1..]
                .first()
                .map(|s| s.as_str())
                .unwrap_or("AIRBORNE"),
            expect_status
        );
        println!(
            "e = {e}: impact at {:.12} s, loss {loss:.3} J (theory {expected:.3} J); {:?}",
            ev.t_s, out.status_sequence
        );
    }
}

//! The phase-1 summary fields against their docs/model.md definitions, recomputed independently from
//! the trace (every step and every event kept): exit speed at CLEAR, departure = the end of the
//! last contact, the 0.2 s after CLEAR, the hand-over state, and the extrema, located inside the
//! step and checked against a 40x finer step (danger clearance by a separate formula for the
//! reference ceiling, a horizontal line at 3.4 m ending above the sill, negative above it).

mod phase1_common;

use airdrop_mc::outcome::Phase1Status;
use phase1_common::{build, run};

use airdrop_mc::run::RunStatus;

/// Reference ceiling: y = 3.4 m for 0 <= x <= x_S = 9 + 0.64 / tan(4 deg 20 min); aft of it the
/// distance to the door edge (x_S, 3.4).
fn reference_clearance(p: [f64; 2]) -> f64 {
    let x_s = 9.0 + 0.64 / (4.0f64 + 20.0 / 60.0).to_radians().tan();
    if p[0] <= x_s {
        3.4 - p[1]
    } else {
        (p[0] - x_s).hypot(p[1] - 3.4)
    }
}

#[test]
fn summary_fields_match_their_definitions_on_the_trace() {
    // K = 0.2 (slides, leaves over the sill nose down), 1 (flies off the break), 4 (heel from
    // the start; danger point B sets the clearance near the door edge).
    for k in [0.2, 1.0, 4.0] {
        let (m, _) = build(&[("extraction.traction_ratio", k)]);
        let (out, rows) = run(&m, 1);
        assert_eq!(out.status, RunStatus::Ok, "K = {k}: {:?}", out.error);
        // CLEAR: the first row with that status; exit speed = |v_CG| in the (aircraft-fixed)
        // bay frame there.
        let clear = rows
            .iter()
            .find(|r| r.status == Phase1Status::Clear)
            .expect("CLEAR row");
        assert!(clear.event);
        assert_eq!(out.clear_time_s, Some(clear.t_s));
        let v = clear.vx_mps.hypot(clear.vy_mps);
        assert!(
            (out.exit_velocity_mps.unwrap() - v).abs() <= 1e-12 * v,
            "K = {k}: exit {:?} vs {v}",
            out.exit_velocity_mps
        );
        // Departure: the last change from a contact status to no contact.
        let free = |s: Phase1Status| matches!(s, Phase1Status::Airborne | Phase1Status::Clear);
        let dep = rows
            .windows(2)
            .rfind(|w| !free(w[0].status) && free(w[1].status))
            .map(|w| w[1].t_s);
        assert_eq!(out.departure_time_s, dep, "K = {k}");
        let dep_row = rows.iter().find(|r| Some(r.t_s) == dep && r.event).unwrap();
        assert!((out.pitch_at_departure_deg.unwrap() - dep_row.theta_deg).abs() < 1e-12);
        // The phase ends 0.2 s after CLEAR exactly (a partial last step), and hands over the
        // last state.
        let last = rows.last().unwrap();
        assert!(
            (last.t_s - clear.t_s - m.after_clear_s).abs() < 1e-12,
            "K = {k}"
        );
        let h = out.handover.expect("hand-over");
        assert_eq!(h.t_s, last.t_s);
        assert_eq!(h.cg_bay_m, [last.x_m, last.y_m]);
        assert_eq!(h.cg_velocity_bay_mps, [last.vx_mps, last.vy_mps]);
        // Extrema over the whole phase, the 0.2 s after CLEAR included. The recorder samples
        // every step and each event's state before the jump, and locates the extrema inside
        // each step on the cubic Hermite interpolant: so the maximum pitch is at least every
        // sampled one and the clearance at most every sampled one (to the degree conversion's
        // round-off, 1e-12), and the pitch rate's maximum (also located) at least the trace's.
        let max_pitch = rows.iter().map(|r| r.theta_deg.abs()).fold(0.0, f64::max);
        assert!(out.max_pitch_deg >= max_pitch - 1e-12, "K = {k}");
        let max_rate = rows
            .iter()
            .map(|r| r.pitch_rate_dps.abs())
            .fold(0.0, f64::max);
        assert!(out.max_pitch_rate_dps >= max_rate - 1e-12, "K = {k}");
        let (mut best, mut at, mut which) = (f64::INFINITY, 0.0, 0);
        for r in &rows {
            for (i, p) in r.danger_points_m.iter().enumerate() {
                let c = reference_clearance(*p);
                if c < best {
                    (best, at, which) = (c, r.t_s, i);
                }
            }
        }
        assert!(
            out.danger_clearance_m.unwrap() <= best + 1e-12,
            "K = {k}: clearance {:?} vs sampled {best}",
            out.danger_clearance_m
        );
        // The located extrema are the continuous ones. Against the same run at a 100x finer
        // step: its grid samples, which err by 1/2 f'' (h_f / 2)^2 with f'' <= v^2 / d for a
        // point passing the door edge at speed v and distance d (v <= 40 m/s, d >= 0.3 m:
        // f'' <= 5.4e3 m/s^2; h_f = 5e-4 s: 1.7e-4 m) and f'' = |theta''| <= 50 rad/s^2 for the
        // pitch away from impacts (1.6e-6 rad = 9e-5 deg); and its own located extrema, which
        // differ from the coarse ones by the integration error alone: the step study has every
        // field within 9.1e-5 of its half step at the shipped 0.05 s (RK4: the error at dt is
        // ~16/15 of that difference, 9.7e-5), so 0.48 m x 9.7e-5 = 4.7e-5 m and 26 deg x 9.7e-5
        // = 2.5e-3 deg; 1e-4 m and 5e-3 deg leave a factor 2. The coarse grid's own sampling
        // error (240 h^2 m = 0.6 m at 0.05 s) is what the location removes.
        let (mf, _) = build(&[
            ("extraction.traction_ratio", k),
            ("solver.dt_s", m.dt_s / 100.0),
        ]);
        let (out_f, fine) = run(&mf, 1);
        let fine_clear = fine
            .iter()
            .flat_map(|r| r.danger_points_m.iter().map(|p| reference_clearance(*p)))
            .fold(f64::INFINITY, f64::min);
        let fine_pitch = fine.iter().map(|r| r.theta_deg.abs()).fold(0.0, f64::max);
        let (clear_f, pitch_f) = (out_f.danger_clearance_m.unwrap(), out_f.max_pitch_deg);
        println!(
            "K = {k}: clearance located {:.9} m (fine step: located {clear_f:.9}, samples {fine_clear:.9}, coarse samples {best:.9}); max pitch located {:.9} deg (fine: located {pitch_f:.9}, samples {fine_pitch:.9}, coarse samples {max_pitch:.9})",
            out.danger_clearance_m.unwrap(),
            out.max_pitch_deg
        );
        let located = out.danger_clearance_m.unwrap();
        assert!(
            (located - clear_f).abs() < 1e-4,
            "K = {k}: located clearance {located} vs fine-step located {clear_f}"
        );
        assert!(
            (out.max_pitch_deg - pitch_f).abs() < 5e-3,
            "K = {k}: located max pitch {} vs fine-step located {pitch_f}",
            out.max_pitch_deg
        );
        assert!(
            located <= fine_clear + 1e-4 && fine_clear - located < 1.7e-4 + 1e-4,
            "K = {k}: located clearance {located} vs fine-step samples {fine_clear}"
        );
        assert!(
            out.max_pitch_deg >= fine_pitch - 5e-3 && out.max_pitch_deg - fine_pitch < 9e-5 + 5e-3,
            "K = {k}: located max pitch {} vs fine-step samples {fine_pitch}",
            out.max_pitch_deg
        );
        // The located time lies within one step of the sampled minimum's (unless the minimum
        // is a plateau, as while sliding on the flat floor, where any time of it is one).
        assert!(
            (out.danger_time_s.unwrap() - at).abs() <= m.dt_s
                || (out.danger_clearance_m.unwrap() - best).abs() < 1e-9,
            "K = {k}: clearance at {:?} vs sampled at {at}",
            out.danger_time_s
        );
        assert_eq!(out.danger_point.as_deref(), Some(["A", "B", "C"][which]));
        println!(
            "K = {k}: exit {v:.3} m/s at {:.4} s, departure {dep:?}, clearance {best:.4} m ({}) at {at:.4} s",
            clear.t_s,
            ["A", "B", "C"][which]
        );
    }
}

/// Sign conventions: pitch > 0 lifts the leading (aft) end. At K = 4 the pull lifts the leading
/// end from t = 0 (HEEL), so the pitch at departure is positive; at K = 0.2 the payload tips
/// nose down over the sill, so it is negative.
#[test]
fn pitch_at_departure_has_the_leading_end_up_sign() {
    let (m, _) = build(&[("extraction.traction_ratio", 4.0)]);
    let (out, _) = run(&m, 100);
    assert!(out.pitch_at_departure_deg.unwrap() > 0.0, "{out:?}");
    let (m, _) = build(&[("extraction.traction_ratio", 0.2)]);
    let (out, _) = run(&m, 100);
    assert!(out.pitch_at_departure_deg.unwrap() < 0.0, "{out:?}");
}

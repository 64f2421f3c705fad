//! For each status, Kane's equations (status parametrization, partial velocities, auxiliary
//! speeds for the normal forces) against an independent Newton-Euler solution with the contact
//! forces solved explicitly from the gap functions' J and c, at random (seeded) states
//! consistent with the status's contacts.

#[path = "phase1_common/newton_euler.rs"]
mod newton_euler;
mod phase1_common;

use nalgebra::Vector3;
use phase1_common::build;

use airdrop_mc::model::extraction::contact::Kind;
use airdrop_mc::model::extraction::dynamics::Dyn;
use airdrop_mc::model::extraction::geometry::{body_axes, perp, rotate, LEADING, TRAILING, V2};
use airdrop_mc::model::extraction::kane::{self, ActiveSet, Friction, Shape};
use airdrop_mc::model::extraction::ExtractionModel;
use airdrop_mc::model::wind::WindField;
use airdrop_mc::rng;

struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * rng::unit_f64(rng::splitmix64(&mut self.0))
    }
}

fn idx(m: &ExtractionModel, k: Kind) -> usize {
    m.candidates
        .iter()
        .position(|&c| c == k)
        .expect("candidate")
}

fn set_of(m: &ExtractionModel, kinds: &[Kind], shape: Shape, fr: Friction) -> ActiveSet {
    let mut s = ActiveSet::free();
    for (i, &k) in kinds.iter().enumerate() {
        s.ids[i] = idx(m, k);
        s.kinds[i] = k;
    }
    s.len = kinds.len();
    s.shape = shape;
    s.units = match shape {
        Shape::Free => 0,
        Shape::Flat { .. } => 1,
        _ => kinds.len(),
    };
    for u in 0..s.units {
        s.friction[u] = fr;
    }
    s
}

/// Compare Kane and Newton-Euler at (q, u). Returns the largest error relative to its bound.
fn compare(m: &ExtractionModel, set: &ActiveSet, q: [f64; 3], u: [f64; 3], t: f64) -> f64 {
    let wind = WindField::calm();
    let d = Dyn::new(m, &wind);
    let kin = d.active_kin(set, &q, &u);
    let qg = d.applied(t, &q);
    let inertia = m.inertia();
    let ks = kane::solve(set, &kin, &inertia, &u, &qg);
    let ns = newton_euler::solve(set, &kin, &inertia, &qg);
    assert!(ks.ok && ns.ok, "{set:?}: solvable");
    let mass = m.body.mass_kg;
    // Round-off bound of a backward-stable solve: ~n cond eps |z| (n <= 6 unknowns, all in
    // m/s^2 after scaling the forces by 1/m).
    let cond = newton_euler::condition_number(set, &kin, &inertia);
    let zmax = (0..3)
        .map(|i| ns.acc[i].abs())
        .chain((0..set.len).map(|i| ns.lambda_n[i].abs() / mass))
        .chain((0..set.units).map(|i| ns.friction_n[i].abs() / mass))
        .fold(1.0, f64::max);
    let bound = 6.0 * cond * f64::EPSILON * zmax;
    let mut worst: f64 = 0.0;
    for i in 0..3 {
        worst = worst.max((ks.acc[i] - ns.acc[i]).abs() / bound);
    }
    for i in 0..set.len {
        worst = worst.max((ks.lambda_n[i] - ns.lambda_n[i]).abs() / mass / bound);
    }
    for i in 0..set.units {
        worst = worst.max((ks.friction_n[i] - ns.friction_n[i]).abs() / mass / bound);
    }
    assert!(
        worst <= 1.0,
        "{set:?} at q {q:?} u {u:?}: Kane {ks:?} vs Newton-Euler {ns:?} (cond {cond:.1e})"
    );
    worst
}

/// The velocity a one-point support allows: slip v_s along t and pitch rate w about the point.
fn single_support_u(r: V2, t: V2, vs: f64, w: f64) -> [f64; 3] {
    let vc = t * vs - perp(r) * w;
    [vc.x, vc.y, w]
}

#[test]
fn kane_matches_newton_euler_in_every_status_at_random_states() {
    // Strong pull and friction so that every term matters.
    let (m, _) = build(&[
        ("extraction.traction_ratio", 1.5),
        ("bay.friction", 0.3),
        ("bay.static_friction", 0.4),
        ("environment.flying_angle_deg", 3.0),
    ]);
    let h = m.body.height_m;
    let len = m.body.length_m;
    let b_pt = m.floor.points[1];
    let s_pt = m.floor.points[2];
    let t1 = m.floor.tangents[1];
    let th_ramp = t1.y.atan2(t1.x);
    let modes = [Friction::Slide(1.0), Friction::Slide(-1.0), Friction::Stick];
    let mut rng = Rng(20261214);
    let mut cases = 0;
    let mut worst: f64 = 0.0;
    for _ in 0..100 {
        for &fr in &modes {
            let stick = fr == Friction::Stick;
            let vs = if stick {
                0.0
            } else {
                rng.uniform(0.0, 8.0) * fr_sign(fr)
            };
            let t = rng.uniform(0.0, 5.0);
            // FLAT_FLOOR on two corners.
            let x = rng.uniform(3.0, 6.5);
            let kinds = [
                Kind::Corner {
                    corner: TRAILING,
                    seg: 0,
                },
                Kind::Corner {
                    corner: LEADING,
                    seg: 0,
                },
            ];
            let set = set_of(&m, &kinds, Shape::Flat { seg: 0 }, fr);
            worst = worst.max(compare(&m, &set, [x, 0.5 * h, 0.0], [vs, 0.0, 0.0], t));
            // FLAT_FLOOR on the trailing corner and the break B.
            let xt = rng.uniform(4.0, 8.9);
            let cg = V2::new(xt, 0.0) - m.body.corners_body_m[TRAILING];
            let kinds = [
                Kind::Corner {
                    corner: TRAILING,
                    seg: 0,
                },
                Kind::Vertex { vertex: 1 },
            ];
            let set = set_of(&m, &kinds, Shape::Flat { seg: 0 }, fr);
            worst = worst.max(compare(&m, &set, [cg.x, cg.y, 0.0], [vs, 0.0, 0.0], t));
            // FLAT_RAMP: leading corner on the ramp and B under the face.
            let l = rng.uniform(0.5, 5.3);
            let cg = b_pt + t1 * l - rotate(th_ramp, m.body.corners_body_m[LEADING]);
            let kinds = [
                Kind::Corner {
                    corner: LEADING,
                    seg: 1,
                },
                Kind::Vertex { vertex: 1 },
            ];
            let set = set_of(&m, &kinds, Shape::Flat { seg: 1 }, fr);
            let uc = t1 * vs;
            worst = worst.max(compare(
                &m,
                &set,
                [cg.x, cg.y, th_ramp],
                [uc.x, uc.y, 0.0],
                t,
            ));
            // FLAT_RAMP: both corners on the ramp.
            let l = rng.uniform(0.1, 2.9);
            let cg = b_pt + t1 * l - rotate(th_ramp, m.body.corners_body_m[TRAILING]);
            let kinds = [
                Kind::Corner {
                    corner: TRAILING,
                    seg: 1,
                },
                Kind::Corner {
                    corner: LEADING,
                    seg: 1,
                },
            ];
            let set = set_of(&m, &kinds, Shape::Flat { seg: 1 }, fr);
            worst = worst.max(compare(
                &m,
                &set,
                [cg.x, cg.y, th_ramp],
                [uc.x, uc.y, 0.0],
                t,
            ));
            // FLAT_RAMP: trailing corner on the ramp and the sill S under the face.
            let l = rng.uniform(0.1, 5.3);
            let cg = s_pt - t1 * l - rotate(th_ramp, m.body.corners_body_m[TRAILING]);
            let kinds = [
                Kind::Corner {
                    corner: TRAILING,
                    seg: 1,
                },
                Kind::Vertex { vertex: 2 },
            ];
            let set = set_of(&m, &kinds, Shape::Flat { seg: 1 }, fr);
            worst = worst.max(compare(
                &m,
                &set,
                [cg.x, cg.y, th_ramp],
                [uc.x, uc.y, 0.0],
                t,
            ));
            // TIP_BREAK and TIP_SILL: a vertex under the face at body-x s.
            for v in [1usize, 2] {
                let th = rng.uniform(-0.3, 0.3);
                let s = rng.uniform(m.body.s_trailing() + 0.1, m.body.s_leading() - 0.1);
                let vp = m.floor.points[v];
                let cg = vp - rotate(th, V2::new(s, -0.5 * h));
                let w = rng.uniform(-1.0, 1.0);
                let (tb, _) = body_axes(th);
                let u = single_support_u(vp - cg, tb, vs, w);
                let set = set_of(&m, &[Kind::Vertex { vertex: v }], Shape::Single, fr);
                worst = worst.max(compare(&m, &set, [cg.x, cg.y, th], u, t));
            }
            // HEEL and TOE: a corner on a segment.
            for (corner, seg, lo, hi) in [
                (TRAILING, 0, 0.0, 0.4),
                (TRAILING, 1, 0.0, 0.4),
                (LEADING, 1, -0.5, -0.1),
            ] {
                let th = rng.uniform(lo, hi);
                let a = m.floor.points[seg];
                let l = rng.uniform(0.1, (m.floor.points[seg + 1] - a).norm() - 0.1);
                let p = a + m.floor.tangents[seg] * l;
                let r = rotate(th, m.body.corners_body_m[corner]);
                let cg = p - r;
                let w = rng.uniform(-1.0, 1.0);
                let u = single_support_u(r, m.floor.tangents[seg], vs, w);
                let set = set_of(&m, &[Kind::Corner { corner, seg }], Shape::Single, fr);
                worst = worst.max(compare(&m, &set, [cg.x, cg.y, th], u, t));
            }
            cases += 9;
        }
        // AIRBORNE: no contact.
        let q = [
            rng.uniform(5.0, 20.0),
            rng.uniform(-2.0, 2.0),
            rng.uniform(-0.5, 0.5),
        ];
        let u = [
            rng.uniform(0.0, 20.0),
            rng.uniform(-5.0, 5.0),
            rng.uniform(-1.0, 1.0),
        ];
        worst = worst.max(compare(&m, &ActiveSet::free(), q, u, 0.0));
        cases += 1;
    }
    println!("{cases} states; largest Kane - Newton-Euler difference = {worst:.3} of its round-off bound");
    let _ = len;
}

fn fr_sign(f: Friction) -> f64 {
    match f {
        Friction::Slide(s) => s,
        Friction::Stick => 0.0,
    }
}

/// Two supports not along one segment (over a concave floor vertex): the general branch, with
/// the null space from the constraint rows. Floor: a slope down to x = 5 m, then level.
#[test]
fn kane_matches_newton_euler_for_two_supports_across_a_concave_vertex() {
    let (m, _) = build(&[
        ("bay.floor_y_m.0", 0.6),
        ("bay.floor_x_m.1", 5.0),
        ("bay.floor_y_m.1", 0.0),
        ("bay.floor_y_m.2", 0.0),
        ("payload.installation_position_m", 12.0),
        ("extraction.traction_ratio", 1.0),
        ("bay.friction", 0.3),
        ("bay.static_friction", 0.4),
    ]);
    assert_eq!(m.floor.contact_vertices, vec![2]);
    let mut rng = Rng(7);
    let mut worst: f64 = 0.0;
    let len = m.body.length_m;
    for _ in 0..200 {
        // Trailing corner on the slope, leading corner on the level part.
        let xt = rng.uniform(1.0, 4.9);
        let pt = m.floor.points[0] + m.floor.tangents[0] * ((xt - 0.0) / m.floor.tangents[0].x);
        let dx = (len * len - pt.y * pt.y).sqrt();
        let pl = V2::new(pt.x + dx, 0.0);
        let th = (pl.y - pt.y).atan2(pl.x - pt.x);
        let cg = pt - rotate(th, m.body.corners_body_m[TRAILING]);
        let kinds = [
            Kind::Corner {
                corner: TRAILING,
                seg: 0,
            },
            Kind::Corner {
                corner: LEADING,
                seg: 1,
            },
        ];
        for modes in [
            [Friction::Slide(1.0), Friction::Slide(1.0)],
            [Friction::Slide(-1.0), Friction::Slide(-1.0)],
            [Friction::Stick, Friction::Slide(1.0)],
        ] {
            let mut set = set_of(&m, &kinds, Shape::General, Friction::Stick);
            set.friction[0] = modes[0];
            set.friction[1] = modes[1];
            // A velocity in the null space of both normals.
            let wind = WindField::calm();
            let d = Dyn::new(&m, &wind);
            let q = [cg.x, cg.y, th];
            let kin = d.active_kin(&set, &q, &[0.0; 3]);
            let nvec: Vector3<f64> = kin[0].j.cross(&kin[1].j);
            let scale = rng.uniform(0.5, 3.0)
                * if modes[1] == Friction::Slide(-1.0) {
                    -1.0
                } else {
                    1.0
                };
            let mut u = [nvec.x * scale, nvec.y * scale, nvec.z * scale];
            if modes[0] == Friction::Stick {
                u = [0.0; 3];
            }
            worst = worst.max(compare(&m, &set, q, u, 0.0));
        }
    }
    println!("general two-point support: largest difference = {worst:.3} of its bound");
}

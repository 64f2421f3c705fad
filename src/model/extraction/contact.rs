//! Potential contacts between the payload's bottom face and the floor, as gap functions.
//!
//! Every candidate has a gap g(q) (>= 0 when separate) with g' = J(q) u and
//! g'' = J u' + c(q, u), and a slip velocity s = Jt(q) u (velocity of the payload's material
//! point at the contact, along the friction direction) with s' = Jt u' + ct(q, u).
//! u = (x', y', theta'). J and Jt are also the generalized forces of unit normal and tangential
//! forces at the contact (virtual power), which is what makes the normal forces multipliers.
//!
//! (a) Corner k on segment j: p = c + R b_k, r = R b_k, segment normal n, tangent t:
//!     g = n.(p - P_j),  J = (n, r x n),  c = -w^2 n.r;  Jt = (t, r x t), ct = -w^2 t.r.
//! (b) Floor vertex V under the bottom face: r = V - c, face axes t_b, n_b:
//!     g = -n_b.r - H/2,  J = (n_b, r x n_b),  c = w^2 n_b.r - 2 w t_b.u_c;
//!     Jt = (t_b, r x t_b), ct = w^2 t_b.r + 2 w n_b.u_c.
//!     (The vertex is fixed while the face rotates, hence the Coriolis-like 2 w terms.)

use nalgebra::Vector3;

use super::geometry::{body_axes, cross, perp, rotate_with, Body, Floor, V2};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Bottom corner (`TRAILING` or `LEADING`) on floor segment `seg`.
    Corner { corner: usize, seg: usize },
    /// Floor vertex (index into the floor's points) under the bottom face.
    Vertex { vertex: usize },
}

/// One candidate's kinematics at a state.
#[derive(Clone, Copy, Debug)]
pub struct ContactKin {
    pub gap_m: f64,
    pub j: Vector3<f64>,
    pub c: f64,
    pub jt: Vector3<f64>,
    pub ct: f64,
    /// Contact normal (force on the payload for lambda > 0) and friction direction.
    pub n: V2,
    pub t: V2,
    /// Contact point on the payload, offset from the CG (bay axes).
    pub r: V2,
    /// Range functions (>= 0 while the contact can exist): distances of the support from the
    /// two ends of its segment (corner) or of the bottom face (vertex), and their rates.
    pub range_m: [f64; 2],
    pub range_rate_mps: [f64; 2],
}

impl ContactKin {
    /// All zeros: fills the unused slots of a fixed-size array of active contacts.
    pub const UNUSED: ContactKin = ContactKin {
        gap_m: 0.0,
        j: Vector3::new(0.0, 0.0, 0.0),
        c: 0.0,
        jt: Vector3::new(0.0, 0.0, 0.0),
        ct: 0.0,
        n: V2::new(0.0, 0.0),
        t: V2::new(0.0, 0.0),
        r: V2::new(0.0, 0.0),
        range_m: [0.0; 2],
        range_rate_mps: [0.0; 2],
    };

    /// Normal velocity g'.
    pub fn normal_velocity(&self, u: &[f64; 3]) -> f64 {
        self.j.dot(&Vector3::from(*u))
    }

    /// Slip velocity s.
    pub fn slip_velocity(&self, u: &[f64; 3]) -> f64 {
        self.jt.dot(&Vector3::from(*u))
    }

    /// The contact may exist at this instant: inside the range, or on its boundary moving in.
    /// A support on the boundary moving out counts as gone (so a transfer from a corner to a
    /// vertex at the same point never keeps both), `tol_m` absorbs round-off.
    pub fn in_range(&self, tol_m: f64) -> bool {
        self.range_m
            .iter()
            .zip(&self.range_rate_mps)
            .all(|(&r, &rr)| {
                if r >= tol_m {
                    true
                } else if r <= -tol_m {
                    false
                } else {
                    rr > 0.0 || (rr == 0.0 && r >= 0.0)
                }
            })
    }
}

/// Kinematics of candidate `kind` at q = (x, y, theta), u = (x', y', theta').
pub fn kinematics(
    kind: Kind,
    floor: &Floor,
    body: &Body,
    q: &[f64; 3],
    u: &[f64; 3],
) -> ContactKin {
    kinematics_with_axes(kind, floor, body, q, u, body_axes(q[2]))
}

/// [`kinematics`] with the body axes at q[2] given (`body_axes(q[2])`): the candidates of one
/// state share one sine and cosine. Inlined: the result (21 doubles) is then built where the
/// caller stores it instead of being returned through memory and copied.
#[inline(always)]
pub fn kinematics_with_axes(
    kind: Kind,
    floor: &Floor,
    body: &Body,
    q: &[f64; 3],
    u: &[f64; 3],
    axes: (V2, V2),
) -> ContactKin {
    let cg = V2::new(q[0], q[1]);
    let vc = V2::new(u[0], u[1]);
    let w = u[2];
    match kind {
        Kind::Corner { corner, seg } => {
            let r = rotate_with(axes, body.corners_body_m[corner]);
            let p = cg + r;
            let vp = vc + perp(r) * w;
            let (n, t) = (floor.normals[seg], floor.tangents[seg]);
            let (a, b) = (floor.points[seg], floor.points[seg + 1]);
            ContactKin {
                gap_m: n.dot(&(p - a)),
                j: Vector3::new(n.x, n.y, cross(r, n)),
                c: -w * w * n.dot(&r),
                jt: Vector3::new(t.x, t.y, cross(r, t)),
                ct: -w * w * t.dot(&r),
                n,
                t,
                r,
                range_m: [p.x - a.x, b.x - p.x],
                range_rate_mps: [vp.x, -vp.x],
            }
        }
        Kind::Vertex { vertex } => {
            let v = floor.points[vertex];
            let r = v - cg;
            let (tb, nb) = axes;
            let s = tb.dot(&r);
            let s_dot = w * nb.dot(&r) - tb.dot(&vc);
            ContactKin {
                gap_m: -nb.dot(&r) - 0.5 * body.height_m,
                j: Vector3::new(nb.x, nb.y, cross(r, nb)),
                c: w * w * nb.dot(&r) - 2.0 * w * tb.dot(&vc),
                jt: Vector3::new(tb.x, tb.y, cross(r, tb)),
                ct: w * w * tb.dot(&r) + 2.0 * w * nb.dot(&vc),
                n: nb,
                t: tb,
                r,
                range_m: [s - body.s_trailing(), body.s_leading() - s],
                range_rate_mps: [s_dot, -s_dot],
            }
        }
    }
}

/// All candidates of a floor: each bottom corner on each segment, each contact vertex.
pub fn candidates(floor: &Floor) -> Vec<Kind> {
    let mut out = Vec::new();
    for seg in 0..floor.segments() {
        for corner in 0..2 {
            out.push(Kind::Corner { corner, seg });
        }
    }
    for &vertex in &floor.contact_vertices {
        out.push(Kind::Vertex { vertex });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::extraction::geometry::{LEADING, TRAILING};

    fn setup() -> (Floor, Body) {
        let floor = Floor::new(vec![
            V2::new(0.0, 0.0),
            V2::new(9.0, 0.0),
            V2::new(17.446, -0.64),
        ]);
        let body = Body::new(7000.0, 2.0e4, 5.4, 2.2, 0.467, &[]);
        (floor, body)
    }

    /// Gap, its rate and its second derivative against central finite differences along a
    /// smooth trajectory q(t) = q0 + u0 t + a t^2 / 2. Central differences with step h have
    /// truncation error ~ h^2 |g'''| and round-off ~ eps |g| / h; with h = 1e-4, |g'''| ~ 10 and
    /// |g| ~ 10 that is ~1e-7 for the first derivative, ~1e-4 for the second (round-off
    /// eps |g| / h^2 ~ 2e-7 * 10): tolerances 1e-6 and 1e-3.
    #[test]
    fn jacobians_and_curvature_terms_match_finite_differences() {
        let (floor, body) = setup();
        let q0 = [8.5, 1.0, 0.3];
        let u0 = [1.3, -0.7, 0.9];
        let acc = [0.4, -2.0, 1.7];
        let at = |t: f64| {
            let q = [
                q0[0] + u0[0] * t + 0.5 * acc[0] * t * t,
                q0[1] + u0[1] * t + 0.5 * acc[1] * t * t,
                q0[2] + u0[2] * t + 0.5 * acc[2] * t * t,
            ];
            let u = [u0[0] + acc[0] * t, u0[1] + acc[1] * t, u0[2] + acc[2] * t];
            (q, u)
        };
        let kinds = [
            Kind::Corner {
                corner: TRAILING,
                seg: 0,
            },
            Kind::Corner {
                corner: LEADING,
                seg: 1,
            },
            Kind::Vertex { vertex: 1 },
            Kind::Vertex { vertex: 2 },
        ];
        let h = 1e-4;
        for kind in kinds {
            let (q, u) = at(0.0);
            let k0 = kinematics(kind, &floor, &body, &q, &u);
            let (qp, up) = at(h);
            let (qm, um) = at(-h);
            let kp = kinematics(kind, &floor, &body, &qp, &up);
            let km = kinematics(kind, &floor, &body, &qm, &um);
            let a = Vector3::from(acc);
            // g' = J u
            let gdot_fd = (kp.gap_m - km.gap_m) / (2.0 * h);
            assert!(
                (gdot_fd - k0.normal_velocity(&u)).abs() < 1e-6,
                "{kind:?}: g' {gdot_fd} vs {}",
                k0.normal_velocity(&u)
            );
            // g'' = J a + c
            let gddot_fd = (kp.gap_m - 2.0 * k0.gap_m + km.gap_m) / (h * h);
            let gddot = k0.j.dot(&a) + k0.c;
            assert!(
                (gddot_fd - gddot).abs() < 1e-3,
                "{kind:?}: g'' {gddot_fd} vs {gddot}"
            );
            // s' = Jt a + ct, from differences of s = Jt u along the trajectory.
            let sdot_fd = (kp.slip_velocity(&up) - km.slip_velocity(&um)) / (2.0 * h);
            let sdot = k0.jt.dot(&a) + k0.ct;
            assert!(
                (sdot_fd - sdot).abs() < 1e-6,
                "{kind:?}: s' {sdot_fd} vs {sdot}"
            );
            // Range rates.
            for i in 0..2 {
                let rr = (kp.range_m[i] - km.range_m[i]) / (2.0 * h);
                assert!(
                    (rr - k0.range_rate_mps[i]).abs() < 1e-6,
                    "{kind:?}: range {i}"
                );
            }
        }
    }

    /// The slip velocity is the velocity of the payload's material point at the contact, along
    /// the friction direction, relative to the (fixed) floor: check against v_c + w perp(r).
    #[test]
    fn slip_velocity_is_the_material_point_velocity() {
        let (floor, body) = setup();
        let q = [9.2, 1.05, -0.05];
        let u = [2.0, 0.1, -0.3];
        for kind in [
            Kind::Vertex { vertex: 1 },
            Kind::Corner { corner: 1, seg: 1 },
        ] {
            let k = kinematics(kind, &floor, &body, &q, &u);
            let vp = V2::new(u[0], u[1]) + perp(k.r) * u[2];
            assert!((k.slip_velocity(&u) - vp.dot(&k.t)).abs() < 1e-14);
            assert!((k.normal_velocity(&u) - vp.dot(&k.n)).abs() < 1e-14);
        }
    }

    /// On the floor at rest with the face flat: corner gaps are zero; the break B is 0.66 m
    /// ahead of a leading face at 8.34 m and so out of the face's range.
    #[test]
    fn initial_position_gaps() {
        let (floor, body) = setup();
        let q = [8.34 - 0.467 * 5.4, 1.1, 0.0];
        let u = [0.0; 3];
        for corner in [TRAILING, LEADING] {
            let k = kinematics(Kind::Corner { corner, seg: 0 }, &floor, &body, &q, &u);
            assert!(k.gap_m.abs() < 1e-15 && k.in_range(1e-9));
        }
        let k = kinematics(Kind::Vertex { vertex: 1 }, &floor, &body, &q, &u);
        assert!((k.range_m[1] + 0.66).abs() < 1e-12 && !k.in_range(1e-9));
    }
}

//! Kane's equations of the payload for a given active set (a status), the form the engine
//! integrates. See docs/model.md, "Phase 1", for the derivation of each status.
//!
//! Generalized speeds u = (x', y', theta'). In a status, u = N(q) u_ind: the columns of N are
//! the partial velocities (CG velocity, angular velocity) of the independent speeds the contacts
//! leave free, and u' = N u_ind' + d(q, u), d from differentiating the parametrization.
//! Kane: N^T (F + F_friction - M u') = 0, one equation per independent speed; the normal
//! forces do no work on the partial velocities and drop out. Friction needs them: they are
//! recovered with auxiliary speeds B (motions the contacts forbid), B^T (F + F_c - M u') = 0.
//! With Coulomb friction f = -mu sign(s) lambda both sets are linear in (u_ind', lambda, f_stick):
//! always 3 unknowns, solved together.

use nalgebra::{Matrix3, Vector3};

use super::contact::{ContactKin, Kind};
use super::geometry::{perp, V2};

pub const MAX_ACTIVE: usize = 3;

/// Friction state of a friction unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Friction {
    /// Sliding with slip-velocity sign sigma (+1 or -1): f = -mu sigma lambda.
    Slide(f64),
    /// No slip: the tangential force is a constraint force, |f| <= mu_s lambda.
    Stick,
}

/// Geometry of an active set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// No contact.
    Free,
    /// One support: a corner on a segment or a vertex under the face.
    Single,
    /// Two supports along floor segment `seg` (the face lies flat on it).
    Flat { seg: usize },
    /// Two or three supports not along one segment (only over concave floor vertices).
    General,
}

/// An active set: the contacts in force and the friction state of each friction unit. The two
/// supports of a flat face share one friction unit (same line of action, same slip velocity),
/// otherwise each contact is its own unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActiveSet {
    pub len: usize,
    /// Candidate indices (into the model's candidate list).
    pub ids: [usize; MAX_ACTIVE],
    pub kinds: [Kind; MAX_ACTIVE],
    pub shape: Shape,
    pub units: usize,
    pub friction: [Friction; MAX_ACTIVE],
}

impl ActiveSet {
    pub fn free() -> ActiveSet {
        ActiveSet {
            len: 0,
            ids: [0; MAX_ACTIVE],
            kinds: [Kind::Vertex { vertex: 0 }; MAX_ACTIVE],
            shape: Shape::Free,
            units: 0,
            friction: [Friction::Stick; MAX_ACTIVE],
        }
    }

    /// The friction unit of active contact `i`.
    pub fn unit_of(&self, i: usize) -> usize {
        match self.shape {
            Shape::Flat { .. } => 0,
            _ => i,
        }
    }

    /// The active contact whose tangent row carries unit `k`'s friction.
    pub fn unit_lead(&self, k: usize) -> usize {
        match self.shape {
            Shape::Flat { .. } => 0,
            _ => k,
        }
    }

    pub fn stick_units(&self) -> usize {
        (0..self.units)
            .filter(|&k| self.friction[k] == Friction::Stick)
            .count()
    }
}

/// Classify two contacts: along one segment (flat) or not.
pub fn flat_segment(a: Kind, b: Kind) -> Option<usize> {
    match (a, b) {
        (Kind::Corner { seg: s1, .. }, Kind::Corner { seg: s2, .. }) => (s1 == s2).then_some(s1),
        (Kind::Corner { seg, .. }, Kind::Vertex { vertex })
        | (Kind::Vertex { vertex }, Kind::Corner { seg, .. }) => {
            (vertex == seg || vertex == seg + 1).then_some(seg)
        }
        (Kind::Vertex { vertex: v1 }, Kind::Vertex { vertex: v2 }) => {
            (v1.abs_diff(v2) == 1).then_some(v1.min(v2))
        }
    }
}

/// Accelerations and contact forces of one status.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Solution {
    pub acc: [f64; 3],
    /// Normal force of each active contact, N.
    pub lambda_n: [f64; MAX_ACTIVE],
    /// Tangential (friction) force of each friction unit, N, along the unit's friction
    /// direction.
    pub friction_n: [f64; MAX_ACTIVE],
    /// The linear system was solvable.
    pub ok: bool,
}

impl Solution {
    /// No acceleration and no contact force, solvable: the start every solver fills in.
    pub const NONE: Solution = Solution {
        acc: [0.0; 3],
        lambda_n: [0.0; MAX_ACTIVE],
        friction_n: [0.0; MAX_ACTIVE],
        ok: true,
    };
}

/// Mass properties and friction for the solvers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    pub mass_kg: f64,
    pub inertia_kgm2: f64,
    pub friction: f64,
}

impl Inertia {
    pub fn m(&self) -> Vector3<f64> {
        Vector3::new(self.mass_kg, self.mass_kg, self.inertia_kgm2)
    }
}

/// Solve Kane's equations of `set` at (q, u). `q_gen` is the generalized applied force
/// (F_x, F_y, moment about the CG); `kin[i]` the kinematics of active contact i.
///
/// A face flat on a segment with two supports (most of an extraction) takes
/// [`solve_flat_pair`], the same equations written out for that shape; every other set the
/// general assembly [`solve_general`]. `tests::flat_pair_matches_the_general_assembly` checks
/// that the two agree to round-off on the flat sets.
pub fn solve(
    set: &ActiveSet,
    kin: &[ContactKin; MAX_ACTIVE],
    inertia: &Inertia,
    u: &[f64; 3],
    q_gen: &Vector3<f64>,
) -> Solution {
    if let (Shape::Flat { .. }, 2) = (set.shape, set.len) {
        return solve_flat_pair(set, kin, inertia, q_gen);
    }
    solve_general(set, kin, inertia, u, q_gen)
}

/// Kane's equations of a face flat on a segment with two supports sharing one friction unit
/// (led by contact 0). The face slides along t (u = v_s (t, 0), w = 0, so d = 0); the partial
/// velocities are slide = (t, 0), push = (n, 0), turn = (0, 0, 1), and with f = -mu sigma
/// (lambda_0 + lambda_1) (sliding) or f unknown (sticking):
///
/// ```text
///   sliding, z = (v_s', lambda_0, lambda_1):     sticking, z = (lambda_0, lambda_1, f):
///   [ m t.t  c_s0  c_s1 ]                         [ -t.J0  -t.J1  -t.Jt0 ]
///   [ m n.t  c_p0  c_p1 ] z = (t.Q, n.Q, Q_z)     [ -n.J0  -n.J1  -n.Jt0 ] z = (t.Q, n.Q, Q_z)
///   [ 0      c_r0  c_r1 ]                         [ -J0_z  -J1_z  -Jt0_z ]
///   c_wi = -w.J_i + mu sigma w.Jt_0
/// ```
///
/// (w.V over the first two components for slide and push, the third for turn: the general
/// assembly's rows with their zeros left out), solved by cofactors (Cramer's rule).
fn solve_flat_pair(
    set: &ActiveSet,
    kin: &[ContactKin; MAX_ACTIVE],
    inertia: &Inertia,
    q_gen: &Vector3<f64>,
) -> Solution {
    let (t, n) = (kin[0].t, kin[0].n);
    let (j0, j1, jt) = (kin[0].j, kin[1].j, kin[0].jt);
    let slide = |v: &Vector3<f64>| t.x * v.x + t.y * v.y;
    let push = |v: &Vector3<f64>| n.x * v.x + n.y * v.y;
    let m = inertia.mass_kg;
    let mu = inertia.friction;
    let b = [slide(q_gen), push(q_gen), q_gen.z];
    let a = match set.friction[0] {
        Friction::Slide(sigma) => {
            let ms = mu * sigma;
            let (st, pt, rt) = (ms * slide(&jt), ms * push(&jt), ms * jt.z);
            [
                [
                    m * (t.x * t.x + t.y * t.y),
                    st - slide(&j0),
                    st - slide(&j1),
                ],
                [m * (n.x * t.x + n.y * t.y), pt - push(&j0), pt - push(&j1)],
                [0.0, rt - j0.z, rt - j1.z],
            ]
        }
        Friction::Stick => [
            [-slide(&j0), -slide(&j1), -slide(&jt)],
            [-push(&j0), -push(&j1), -push(&jt)],
            [-j0.z, -j1.z, -jt.z],
        ],
    };
    // Cramer's rule: z_k = det(A with column k replaced by b) / det(A).
    let det3 = |c0: [f64; 3], c1: [f64; 3], c2: [f64; 3]| {
        c0[0] * (c1[1] * c2[2] - c1[2] * c2[1]) - c1[0] * (c0[1] * c2[2] - c0[2] * c2[1])
            + c2[0] * (c0[1] * c1[2] - c0[2] * c1[1])
    };
    let col = |k: usize| [a[0][k], a[1][k], a[2][k]];
    let (c0, c1, c2) = (col(0), col(1), col(2));
    let det = det3(c0, c1, c2);
    let z = [
        det3(b, c1, c2) / det,
        det3(c0, b, c2) / det,
        det3(c0, c1, b) / det,
    ];
    let mut sol = Solution::NONE;
    match set.friction[0] {
        Friction::Slide(sigma) => {
            sol.acc = [t.x * z[0], t.y * z[0], 0.0];
            sol.lambda_n[0] = z[1];
            sol.lambda_n[1] = z[2];
            sol.friction_n[0] = -mu * sigma * (z[1] + z[2]);
        }
        Friction::Stick => {
            sol.lambda_n[0] = z[0];
            sol.lambda_n[1] = z[1];
            sol.friction_n[0] = z[2];
        }
    }
    sol.ok = det != 0.0 && z.iter().all(|v| v.is_finite());
    sol
}

/// [`solve`] for any active set: the partial velocities, the auxiliary directions and d of its
/// shape, then one 3x3 system in (u_ind', lambda, f_stick).
pub fn solve_general(
    set: &ActiveSet,
    kin: &[ContactKin; MAX_ACTIVE],
    inertia: &Inertia,
    u: &[f64; 3],
    q_gen: &Vector3<f64>,
) -> Solution {
    let mdiag = inertia.m();
    let mut sol = Solution::NONE;
    if set.len == 0 {
        let a = q_gen.component_div(&mdiag);
        sol.acc = [a.x, a.y, a.z];
        return sol;
    }
    let w = u[2];
    let vc = V2::new(u[0], u[1]);
    let stick0 = set.friction[0] == Friction::Stick;
    // Partial velocities (columns of N), auxiliary directions (B), and d.
    let mut cols = [Vector3::zeros(); 3];
    let k_ind;
    let mut d = Vector3::zeros();
    match set.shape {
        Shape::Free => unreachable!("len > 0"),
        Shape::Single => {
            let c0 = &kin[0];
            let (r, t, n) = (c0.r, c0.t, c0.n);
            // Rotation about the contact point: the CG moves by -w perp(r).
            let spin = Vector3::new(r.y, -r.x, 1.0);
            let slide = Vector3::new(t.x, t.y, 0.0);
            let push = Vector3::new(n.x, n.y, 0.0);
            if stick0 {
                cols = [spin, push, slide];
                k_ind = 1;
            } else {
                cols = [slide, spin, push];
                k_ind = 2;
            }
            let dc = match set.kinds[0] {
                // Corner: t fixed, r = R b turns with the body: d = w^2 r.
                Kind::Corner { .. } => r * (w * w),
                // Vertex: the face tangent turns (t' = w n_b) and r = V - c moves with -v_c.
                Kind::Vertex { .. } => {
                    let s = c0.slip_velocity(u);
                    n * (s * w) + perp(vc) * w
                }
            };
            d = Vector3::new(dc.x, dc.y, 0.0);
        }
        Shape::Flat { .. } => {
            // The face lies along the segment: u = v_s (t, 0); t is fixed and w = 0, so d = 0.
            let (t, n) = (kin[0].t, kin[0].n);
            let slide = Vector3::new(t.x, t.y, 0.0);
            let push = Vector3::new(n.x, n.y, 0.0);
            let turn = Vector3::new(0.0, 0.0, 1.0);
            cols = [slide, push, turn];
            k_ind = if stick0 { 0 } else { 1 };
        }
        Shape::General => {
            // Constrained rows: every normal, plus the tangent of sticking contacts.
            let mut rows = [Vector3::zeros(); 4];
            let mut cs = [0.0; 4];
            let mut m = 0;
            for i in 0..set.len {
                rows[m] = kin[i].j;
                cs[m] = kin[i].c;
                m += 1;
            }
            for k in 0..set.units {
                if set.friction[k] == Friction::Stick {
                    if m == 4 {
                        sol.ok = false;
                        return sol;
                    }
                    rows[m] = kin[set.unit_lead(k)].jt;
                    cs[m] = kin[set.unit_lead(k)].ct;
                    m += 1;
                }
            }
            if m > 3 {
                sol.ok = false;
                return sol;
            }
            // Minimum-norm particular solution of A d = -c, and the null space of A.
            let mut a = Matrix3::zeros();
            for i in 0..m {
                a.set_row(i, &rows[i].transpose());
            }
            let aat = a * a.transpose();
            let mut rhs = Vector3::zeros();
            for i in 0..m {
                rhs[i] = -cs[i];
            }
            let mut aat_m = Matrix3::identity();
            for i in 0..m {
                for j in 0..m {
                    aat_m[(i, j)] = aat[(i, j)];
                }
            }
            let Some(y) = aat_m.lu().solve(&rhs) else {
                sol.ok = false;
                return sol;
            };
            d = a.transpose() * y;
            k_ind = 3 - m;
            if m == 2 {
                cols[0] = rows[0].cross(&rows[1]);
                cols[1] = rows[0];
                cols[2] = rows[1];
            } else {
                cols = [rows[0], rows[1], rows[2]];
            }
        }
    }
    // Unknowns z = (u_ind' (k_ind), lambda (len), f of sticking units).
    let n_unknown = k_ind + set.len + set.stick_units();
    if n_unknown != 3 {
        sol.ok = false;
        return sol;
    }
    let mu = inertia.friction;
    let mut a = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for (row, wcol) in cols.iter().enumerate() {
        let mw = wcol.component_mul(&mdiag);
        for j in 0..k_ind {
            a[(row, j)] = mw.dot(&cols[j]);
        }
        for i in 0..set.len {
            let unit = set.unit_of(i);
            let mut coef = -wcol.dot(&kin[i].j);
            if let Friction::Slide(sigma) = set.friction[unit] {
                coef += mu * sigma * wcol.dot(&kin[set.unit_lead(unit)].jt);
            }
            a[(row, k_ind + i)] = coef;
        }
        let mut col = k_ind + set.len;
        for unit in 0..set.units {
            if set.friction[unit] == Friction::Stick {
                a[(row, col)] = -wcol.dot(&kin[set.unit_lead(unit)].jt);
                col += 1;
            }
        }
        b[row] = wcol.dot(&(q_gen - d.component_mul(&mdiag)));
    }
    // nalgebra inverts a 3x3 matrix in closed form (cofactors over the determinant): a
    // fraction of the cost of its pivoted LU, which was a sixth of a phase-1 run. The system
    // is the mass matrix in the independent speeds bordered by the constraint columns, of
    // moderate condition; the Kane vs Newton-Euler test bounds the round-off either way.
    let Some(z) = a.try_inverse().map(|inv| inv * b) else {
        sol.ok = false;
        return sol;
    };
    let mut acc = d;
    for j in 0..k_ind {
        acc += cols[j] * z[j];
    }
    sol.acc = [acc.x, acc.y, acc.z];
    for i in 0..set.len {
        sol.lambda_n[i] = z[k_ind + i];
    }
    let mut col = k_ind + set.len;
    for unit in 0..set.units {
        match set.friction[unit] {
            Friction::Stick => {
                sol.friction_n[unit] = z[col];
                col += 1;
            }
            Friction::Slide(sigma) => {
                let lam: f64 = (0..set.len)
                    .filter(|&i| set.unit_of(i) == unit)
                    .map(|i| sol.lambda_n[i])
                    .sum();
                sol.friction_n[unit] = -mu * sigma * lam;
            }
        }
    }
    sol.ok = acc.iter().all(|v| v.is_finite());
    sol
}

#[cfg(test)]
mod tests {
    //! The flat two-support path against the general assembly (a second formulation of the same
    //! equations) over random flat sets: both friction states, segments at any slope, supports
    //! anywhere under the face, applied loads of either sign.
    use super::*;
    use nalgebra::Matrix3;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn contact(t: V2, n: V2, r: V2) -> ContactKin {
        ContactKin {
            gap_m: 0.0,
            j: Vector3::new(n.x, n.y, r.x * n.y - r.y * n.x),
            c: 0.0,
            jt: Vector3::new(t.x, t.y, r.x * t.y - r.y * t.x),
            ct: 0.0,
            n,
            t,
            r,
            range_m: [1.0; 2],
            range_rate_mps: [0.0; 2],
        }
    }

    #[test]
    fn flat_pair_matches_the_general_assembly() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let mut set = ActiveSet::free();
        set.len = 2;
        set.ids = [0, 1, 0];
        set.kinds = [
            Kind::Corner { corner: 0, seg: 0 },
            Kind::Corner { corner: 1, seg: 0 },
            Kind::Corner { corner: 0, seg: 0 },
        ];
        set.shape = Shape::Flat { seg: 0 };
        set.units = 1;
        for case in 0..2000 {
            set.friction[0] = match case % 3 {
                0 => Friction::Stick,
                1 => Friction::Slide(1.0),
                _ => Friction::Slide(-1.0),
            };
            let phi: f64 = rng.random_range(-0.3..0.3);
            let (t, n) = (
                V2::new(phi.cos(), phi.sin()),
                V2::new(-phi.sin(), phi.cos()),
            );
            let (h, l) = (rng.random_range(0.5..2.5), rng.random_range(1.0..6.0));
            let xc = rng.random_range(0.2..0.8) * l;
            let r0 = t * (-xc) + n * (-0.5 * h);
            let r1 = t * (rng.random_range(0.1..1.0) * (l - xc)) + n * (-0.5 * h);
            let kin = [contact(t, n, r0), contact(t, n, r1), contact(t, n, r0)];
            let m = rng.random_range(500.0..20000.0);
            let inertia = Inertia {
                mass_kg: m,
                inertia_kgm2: m * (l * l + h * h) / 12.0,
                friction: rng.random_range(0.0..0.6),
            };
            let g = 9.80665 * m;
            let q = Vector3::new(
                rng.random_range(-2.0..2.0) * g,
                rng.random_range(-2.0..0.5) * g,
                rng.random_range(-3.0..3.0) * g,
            );
            let u = [rng.random_range(-10.0..10.0), 0.0, 0.0];
            let fast = solve_flat_pair(&set, &kin, &inertia, &q);
            let general = solve_general(&set, &kin, &inertia, &u, &q);
            assert!(fast.ok && general.ok, "case {case}");
            // Both solve one 3x3 system in double precision: they may differ by ~eps times
            // its condition number (estimated as |A|_F |A^-1|_F of the system the general
            // path assembles, rebuilt here from its definition) times the solution's size;
            // 64 times that. A wrong entry would differ by O(1) of the forces.
            let sl = Vector3::new(t.x, t.y, 0.0);
            let cols = [sl, Vector3::new(n.x, n.y, 0.0), Vector3::new(0.0, 0.0, 1.0)];
            let mdiag = inertia.m();
            let mut a = Matrix3::zeros();
            for (row, w) in cols.iter().enumerate() {
                match set.friction[0] {
                    Friction::Slide(s) => {
                        a[(row, 0)] = w.component_mul(&mdiag).dot(&sl);
                        for i in 0..2 {
                            a[(row, 1 + i)] =
                                -w.dot(&kin[i].j) + inertia.friction * s * w.dot(&kin[0].jt);
                        }
                    }
                    Friction::Stick => {
                        for i in 0..2 {
                            a[(row, i)] = -w.dot(&kin[i].j);
                        }
                        a[(row, 2)] = -w.dot(&kin[0].jt);
                    }
                }
            }
            let kappa = a.norm() * a.try_inverse().unwrap().norm();
            let scale = fast
                .lambda_n
                .iter()
                .chain(&fast.friction_n)
                .fold(0.0f64, |s, v| s.max(v.abs()));
            let tol_force = 64.0 * f64::EPSILON * kappa * scale;
            let tol_acc = tol_force / m;
            for k in 0..3 {
                assert!(
                    (fast.acc[k] - general.acc[k]).abs() <= tol_acc,
                    "case {case}: acc {:?} vs {:?}",
                    fast.acc,
                    general.acc
                );
                assert!(
                    (fast.lambda_n[k] - general.lambda_n[k]).abs() <= tol_force,
                    "case {case}: lambda {:?} vs {:?}",
                    fast.lambda_n,
                    general.lambda_n
                );
                assert!(
                    (fast.friction_n[k] - general.friction_n[k]).abs() <= tol_force,
                    "case {case}: friction {:?} vs {:?}",
                    fast.friction_n,
                    general.friction_n
                );
            }
        }
    }
}

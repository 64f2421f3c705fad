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
pub fn solve(
    set: &ActiveSet,
    kin: &[ContactKin; MAX_ACTIVE],
    inertia: &Inertia,
    u: &[f64; 3],
    q_gen: &Vector3<f64>,
) -> Solution {
    let mdiag = inertia.m();
    let mut sol = Solution {
        acc: [0.0; 3],
        lambda_n: [0.0; MAX_ACTIVE],
        friction_n: [0.0; MAX_ACTIVE],
        ok: true,
    };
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

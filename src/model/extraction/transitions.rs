//! Phase 1's transitions at an event (or at the start): impacts (a small LCP), the choice of
//! the next active set and of each contact unit's friction state (a small complementarity
//! problem by enumeration), and the projection of the state onto the chosen constraints.
//! Coulomb friction is judged here: kinetic friction enters Kane's equations (`kane`) as
//! `bay.friction`, and [`Dyn::stick_margin_n`] is the one stick test against
//! `bay.static_friction`.

use crate::outcome::Phase1Status;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use super::contact::{ContactKin, Kind};
use super::dynamics::{split, Dyn, State};
use super::events::{GAP_TOUCH_M, RANGE_TOL_M};
use super::geometry::{body_axes, TRAILING};
use super::kane::{flat_segment, ActiveSet, Friction, Shape, Solution, MAX_ACTIVE};

/// A touching contact closing faster than this takes an impact.
pub const V_IMPACT_MPS: f64 = 1e-9;
/// A touching contact separating slower than this is held (Zeno guard).
pub const V_HOLD_MPS: f64 = 1e-4;
/// A slip speed below this is zero: the friction state is chosen from stick/slide.
pub const V_SLIP_MPS: f64 = 1e-7;
/// Round-off allowance on accelerations in the complementarity checks.
pub const ACC_TOL_MPS2: f64 = 1e-8;
/// Relative allowance of the stick test |f| <= mu_s lambda: the tie K = mu_s sticks.
pub const STICK_REL_TOL: f64 = 1e-12;
/// After this many events in one step, impacts in that step are plastic (e = 0): chattering with
/// restitution can settle into bounces microseconds apart whose speed does not decay.
pub const PLASTIC_AFTER_EVENTS: usize = 8;
/// At most this many candidates touch at once (corner/vertex pairs over one place).
const MAX_TOUCH: usize = 6;

impl Dyn<'_> {
    /// The stick test of contact unit `unit` of `set` under solution `sol`: mu_s lambda - |f|
    /// (with lambda the unit's total normal force and the relative allowance
    /// [`STICK_REL_TOL`], so that the tie K = mu_s sticks); the unit sticks while it is >= 0.
    /// The one place static friction is judged: the choice of a friction state here and the
    /// sticking unit's event function ([`Dyn::events`]) both use it.
    pub fn stick_margin_n(&self, set: &ActiveSet, sol: &Solution, unit: usize) -> f64 {
        let lam: f64 = (0..set.len)
            .filter(|&b| set.unit_of(b) == unit)
            .map(|b| sol.lambda_n[b])
            .sum();
        self.m.static_friction * lam * (1.0 + STICK_REL_TOL) - sol.friction_n[unit].abs()
    }

    /// Impact (frictionless, restitution e) over the touching candidates `touch`: normal impulses
    /// P >= 0, post-impact normal velocities v+ >= -e min(v-, 0), complementary. Solved by
    /// enumerating the subsets that take impulse (largest first). Returns false if none fits.
    pub fn impact(&self, touch: &[usize], q: &[f64; 3], u: &mut [f64; 3], plastic: bool) -> bool {
        let e = if plastic { 0.0 } else { self.m.restitution };
        let n = touch.len();
        let minv = self.m.inertia().m().map(|x| 1.0 / x);
        let mut jrow = [Vector3::zeros(); MAX_TOUCH];
        let mut vminus = [0.0; MAX_TOUCH];
        let mut target = [0.0; MAX_TOUCH];
        for (a, &c) in touch.iter().enumerate() {
            let k = self.kin(c, q, u);
            jrow[a] = k.j;
            vminus[a] = k.normal_velocity(u);
            target[a] = -e * vminus[a].min(0.0);
        }
        let mut del = SMatrix::<f64, MAX_TOUCH, MAX_TOUCH>::zeros();
        for a in 0..n {
            for b in 0..n {
                del[(a, b)] = jrow[a].component_mul(&minv).dot(&jrow[b]);
            }
        }
        let scale = (0..n).map(|a| del[(a, a)]).fold(0.0, f64::max);
        let mut masks: [u32; 64] = [0; 64];
        let nm = 1usize << n;
        for (i, m) in masks.iter_mut().enumerate().take(nm) {
            *m = i as u32;
        }
        masks[..nm].sort_by_key(|m| std::cmp::Reverse(m.count_ones()));
        for &mask in &masks[..nm] {
            let mut sys = SMatrix::<f64, MAX_TOUCH, MAX_TOUCH>::identity();
            let mut rhs = SVector::<f64, MAX_TOUCH>::zeros();
            for a in 0..n {
                if mask & (1 << a) != 0 {
                    for b in 0..n {
                        sys[(a, b)] = if mask & (1 << b) != 0 {
                            del[(a, b)]
                        } else {
                            0.0
                        };
                    }
                    rhs[a] = target[a] - vminus[a];
                }
            }
            // Redundant supports make the Delassus block singular: skip that subset.
            let lu = sys.lu();
            if lu.determinant().abs() < 1e-12 * scale.powi(mask.count_ones() as i32) {
                continue;
            }
            let Some(p) = lu.solve(&rhs) else { continue };
            let mut ok = true;
            for a in 0..n {
                if mask & (1 << a) != 0 {
                    ok &= p[a] >= 0.0;
                } else {
                    let mut v = vminus[a];
                    for b in 0..n {
                        if mask & (1 << b) != 0 {
                            v += del[(a, b)] * p[b];
                        }
                    }
                    ok &= v >= target[a] - V_IMPACT_MPS;
                }
            }
            if ok {
                let mut du = Vector3::zeros();
                for a in 0..n {
                    if mask & (1 << a) != 0 {
                        du += jrow[a].component_mul(&minv) * p[a];
                    }
                }
                for i in 0..3 {
                    u[i] += du[i];
                }
                return true;
            }
        }
        false
    }

    /// Choose the active set at an event (or at the start): impact if a touching contact closes,
    /// then the largest touching set with lambda >= 0, consistent friction states, and
    /// non-penetrating accelerations of the touching contacts left out. Projects the state onto
    /// the chosen constraints. Err: no consistent choice.
    /// `plastic`: impacts use e = 0 (the Zeno guard, see [`PLASTIC_AFTER_EVENTS`]).
    pub fn select(&self, t: f64, y: &mut State, plastic: bool) -> Result<ActiveSet, String> {
        if self.m.candidates.is_empty() {
            return Ok(ActiveSet::free());
        }
        let (q, mut u) = split(y);
        let mut touch = [0usize; MAX_TOUCH];
        let mut nt = 0;
        for i in 0..self.m.candidates.len() {
            let k = self.kin(i, &q, &u);
            if k.in_range(RANGE_TOL_M) && k.gap_m <= GAP_TOUCH_M {
                if nt == MAX_TOUCH {
                    return Err(format!("more than {MAX_TOUCH} contacts touch at t = {t} s"));
                }
                touch[nt] = i;
                nt += 1;
            }
        }
        let closing = touch[..nt]
            .iter()
            .any(|&c| self.kin(c, &q, &u).normal_velocity(&u) < -V_IMPACT_MPS);
        if closing && !self.impact(&touch[..nt], &q, &mut u, plastic) {
            return Err(format!("no consistent impact at t = {t} s"));
        }
        // Candidates for the active set: touching, not separating faster than the hold speed.
        let mut cand = [0usize; MAX_TOUCH];
        let mut nc = 0;
        for &c in &touch[..nt] {
            if self.kin(c, &q, &u).normal_velocity(&u) < V_HOLD_MPS {
                cand[nc] = c;
                nc += 1;
            }
        }
        let yu: State = [q[0], q[1], q[2], u[0], u[1], u[2]];
        let nmask = 1usize << nc;
        let mut masks = [0u32; 1 << MAX_TOUCH];
        for (i, m) in masks.iter_mut().enumerate().take(nmask) {
            *m = i as u32;
        }
        masks[..nmask].sort_by_key(|m| std::cmp::Reverse(m.count_ones()));
        for &mask in &masks[..nmask] {
            if mask.count_ones() as usize > MAX_ACTIVE {
                continue;
            }
            let mut set = ActiveSet::free();
            for (a, &c) in cand[..nc].iter().enumerate() {
                if mask & (1 << a) != 0 {
                    set.ids[set.len] = c;
                    set.kinds[set.len] = self.m.candidates[c];
                    set.len += 1;
                }
            }
            set.shape = match set.len {
                0 => Shape::Free,
                1 => Shape::Single,
                2 => match flat_segment(set.kinds[0], set.kinds[1]) {
                    Some(seg) => Shape::Flat { seg },
                    None => Shape::General,
                },
                _ => {
                    // Three supports with two along one segment are redundant.
                    let k = set.kinds;
                    if flat_segment(k[0], k[1]).is_some()
                        || flat_segment(k[0], k[2]).is_some()
                        || flat_segment(k[1], k[2]).is_some()
                    {
                        continue;
                    }
                    Shape::General
                }
            };
            set.units = match set.shape {
                Shape::Free => 0,
                Shape::Flat { .. } => 1,
                _ => set.len,
            };
            if let Some(found) = self.choose_friction(t, &yu, set, &cand[..nc]) {
                let mut out = yu;
                // Touching contacts left out (separating after an impact) are put back on
                // g = 0 too: the event located them a hair past the crossing, and a gap
                // function starting below zero would hide their next crossing.
                let mut ids = [0usize; MAX_ACTIVE];
                ids[..found.len].copy_from_slice(&found.ids[..found.len]);
                let mut nids = found.len;
                for &c in &touch[..nt] {
                    if nids < MAX_ACTIVE
                        && !ids[..nids].contains(&c)
                        && self.kin(c, &q, &u).gap_m < 0.0
                    {
                        ids[nids] = c;
                        nids += 1;
                    }
                }
                self.project_positions(&ids[..nids], &mut out);
                self.project(&found, &mut out, true);
                *y = out;
                return Ok(found);
            }
        }
        Err(format!(
            "no consistent contact state at t = {t} s (a Painleve-type friction paradox)"
        ))
    }

    /// Try the friction states of `set` (a unit slipping keeps its direction; a unit at zero
    /// slip tries stick, then slide either way); the first consistent one.
    fn choose_friction(
        &self,
        t: f64,
        y: &State,
        mut set: ActiveSet,
        touching: &[usize],
    ) -> Option<ActiveSet> {
        let (q, u) = split(y);
        let kin = self.active_kin(&set, &q, &u);
        let mut options = [[Friction::Stick; 3]; MAX_ACTIVE];
        let mut nopt = [1usize; MAX_ACTIVE];
        for k in 0..set.units {
            let s = kin[set.unit_lead(k)].slip_velocity(&u);
            if s.abs() > V_SLIP_MPS {
                options[k][0] = Friction::Slide(s.signum());
            } else {
                options[k] = [Friction::Stick, Friction::Slide(1.0), Friction::Slide(-1.0)];
                nopt[k] = 3;
            }
        }
        let total: usize = (0..set.units).map(|k| nopt[k]).product();
        for combo in 0..total {
            let mut rest = combo;
            for k in 0..set.units {
                set.friction[k] = options[k][rest % nopt[k]];
                rest /= nopt[k];
            }
            let sol = self.solve(&set, t, y);
            if sol.ok && self.consistent(&set, &sol, &kin, &q, &u, touching, &nopt) {
                return Some(set);
            }
        }
        None
    }

    #[allow(clippy::too_many_arguments)]
    fn consistent(
        &self,
        set: &ActiveSet,
        sol: &Solution,
        kin: &[ContactKin; 3],
        q: &[f64; 3],
        u: &[f64; 3],
        touching: &[usize],
        nopt: &[usize; MAX_ACTIVE],
    ) -> bool {
        let acc = Vector3::from(sol.acc);
        if (0..set.len).any(|i| sol.lambda_n[i] < 0.0) {
            return false;
        }
        for &c in touching {
            if set.ids[..set.len].contains(&c) {
                continue;
            }
            let k = self.kin(c, q, u);
            if k.j.dot(&acc) + k.c < -ACC_TOL_MPS2 {
                return false;
            }
        }
        for unit in 0..set.units {
            match set.friction[unit] {
                Friction::Stick => {
                    // Exactly `|f| > mu_s lambda (1 + tol)`: a difference of finite doubles is
                    // negative if and only if the first is the smaller.
                    if self.stick_margin_n(set, sol, unit) < 0.0 {
                        return false;
                    }
                }
                Friction::Slide(sigma) => {
                    // Starting to slide from zero slip: the slip must grow in that direction.
                    if nopt[unit] > 1 {
                        let k = &kin[set.unit_lead(unit)];
                        if sigma * (k.jt.dot(&acc) + k.ct) < -ACC_TOL_MPS2 {
                            return false;
                        }
                    }
                }
            }
        }
        true
    }

    /// Project onto the active constraints: positions onto g = 0 (Newton, mass-weighted minimum
    /// change), velocities onto J u = 0 for the normals and sticking tangents (and, when
    /// `zero_slip`, for units starting to slide from rest).
    pub fn project(&self, set: &ActiveSet, y: &mut State, zero_slip: bool) {
        if set.len == 0 {
            return;
        }
        let minv = self.m.inertia().m().map(|x| 1.0 / x);
        self.project_positions(&set.ids[..set.len], y);
        let (q, u) = split(y);
        let mut rows = [Vector3::zeros(); 3];
        let mut res = [0.0; 3];
        let mut m = 0;
        let uv = Vector3::from(u);
        let axes = body_axes(q[2]);
        for i in 0..set.len {
            rows[m] = self.kin_with(set.ids[i], &q, &u, axes).j;
            m += 1;
        }
        for unit in 0..set.units {
            let lead = self.kin_with(set.ids[set.unit_lead(unit)], &q, &u, axes);
            let slip_small = lead.slip_velocity(&u).abs() <= V_SLIP_MPS;
            if (set.friction[unit] == Friction::Stick || (zero_slip && slip_small)) && m < 3 {
                rows[m] = lead.jt;
                m += 1;
            }
        }
        for i in 0..m {
            res[i] = rows[i].dot(&uv);
        }
        if let Some(du) = correction(&rows[..m], &res[..m], &minv) {
            for i in 0..3 {
                y[3 + i] -= du[i];
            }
        }
    }

    /// Positions onto g = 0 for the candidates `ids` (Newton, mass-weighted minimum change;
    /// skipped if their rows are dependent).
    pub fn project_positions(&self, ids: &[usize], y: &mut State) {
        let minv = self.m.inertia().m().map(|x| 1.0 / x);
        for _ in 0..2 {
            let (q, u) = split(y);
            let axes = body_axes(q[2]);
            let mut rows = [Vector3::zeros(); 3];
            let mut res = [0.0; 3];
            for (i, &c) in ids.iter().enumerate() {
                let k = self.kin_with(c, &q, &u, axes);
                rows[i] = k.j;
                res[i] = k.gap_m;
            }
            // A correction of a millimetre would be no drift but a wrong contact: skip it.
            let Some(dq) = correction(&rows[..ids.len()], &res[..ids.len()], &minv) else {
                break;
            };
            if dq.norm() >= 1e-3 {
                break;
            }
            for i in 0..3 {
                y[i] -= dq[i];
            }
            // Newton on the gaps: what a correction dq leaves is O(|dq|^2 / r) (r ~ 1 m, the
            // lever arms), below 1e-18 m after a step's drift (|dq| < 1e-9 m).
            if dq.norm() < 1e-9 {
                break;
            }
        }
    }
}

/// Minimum mass-weighted change dx with A dx = res: dx = M^-1 A^T (A M^-1 A^T)^-1 res.
fn correction(rows: &[Vector3<f64>], res: &[f64], minv: &Vector3<f64>) -> Option<Vector3<f64>> {
    let m = rows.len();
    if m == 0 {
        return None;
    }
    let mut w = Matrix3::identity();
    let mut r = Vector3::zeros();
    for a in 0..m {
        for b in 0..m {
            w[(a, b)] = rows[a].component_mul(minv).dot(&rows[b]);
        }
        r[a] = res[a];
    }
    // W = A M^-1 A^T (padded with the identity) is symmetric positive definite; nalgebra
    // inverts a 3x3 in closed form, far cheaper than its pivoted LU.
    let y = w.try_inverse()? * r;
    let mut dx = Vector3::zeros();
    for a in 0..m {
        dx += rows[a].component_mul(minv) * y[a];
    }
    dx.iter().all(|v| v.is_finite()).then_some(dx)
}

/// Status of an active set (docs/model.md table). `clear`: no contact and both bottom corners
/// aft of the sill.
pub fn status_name(
    set: &ActiveSet,
    floor_last_vertex: usize,
    horizontal: impl Fn(usize) -> bool,
    clear: bool,
) -> Phase1Status {
    match set.shape {
        Shape::Free => {
            if clear {
                Phase1Status::Clear
            } else {
                Phase1Status::Airborne
            }
        }
        Shape::Single => match set.kinds[0] {
            Kind::Vertex { vertex } if vertex == floor_last_vertex => Phase1Status::TipSill,
            Kind::Vertex { .. } => Phase1Status::TipBreak,
            Kind::Corner { corner, .. } if corner == TRAILING => Phase1Status::Heel,
            Kind::Corner { .. } => Phase1Status::Toe,
        },
        Shape::Flat { seg } => {
            if horizontal(seg) {
                Phase1Status::FlatFloor
            } else {
                Phase1Status::FlatRamp
            }
        }
        Shape::General => Phase1Status::Bridge,
    }
}

//! The hybrid integrator of phase 1: the equations of motion of the current status, RK4 steps,
//! event functions, event location inside the step by root finding, impacts (a small LCP) and
//! the choice of the next active set (a small complementarity problem by enumeration).

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use super::contact::{kinematics, kinematics_with_axes, ContactKin, Kind};
use super::geometry::{body_axes, cross, rotate_with, LEADING, TRAILING, V2};
use super::kane::{self, flat_segment, ActiveSet, Friction, Shape, Solution, MAX_ACTIVE};
use super::ExtractionModel;
use crate::model::wind::WindField;
use crate::solver::{OdeSystem, Rk4};

/// A state y = (x, y, theta, x', y', theta').
pub type State = [f64; 6];

// Tolerances (documented in docs/model.md, "Phase 1 / tolerances").
/// A candidate within this gap (or penetrating) is touching at an event.
pub const GAP_TOUCH_M: f64 = 1e-8;
/// Inactive gaps trigger an event when they fall below -GAP_EVENT_M (round-off margin).
pub const GAP_EVENT_M: f64 = 1e-10;
/// An active contact's opening event fires when its normal force falls below -this x m g, not
/// at exactly zero. The status chosen at an event has every lambda >= 0; a contact that opens
/// slowly (lambda' of a few N/s, the leaving corner's gap growing only as t^3) sits within the
/// round-off of lambda (~cond eps m g ~ 1e-9 N) of zero for longer than the event bracket, so a
/// zero threshold let the selection keep it (lambda = +round-off) and the event fire again at
/// once, without end. 1e-12 m g (7e-8 N for 7 t) is ~50x that round-off and delays an opening
/// by 1e-12 m g / lambda', ~1e-12 s at the first tip (lambda' ~ 5e4 N/s).
pub const FORCE_EVENT_REL: f64 = 1e-12;
/// Range functions within this distance of an end are judged by their rate (moving in/out).
pub const RANGE_TOL_M: f64 = 1e-9;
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
/// Event times are located to this bracket width.
pub const EVENT_TIME_TOL_S: f64 = 1e-13;
/// The exit from range in [`Dyn::missed_touch`] is bracketed to this width: a penetration that
/// starts closer to the exit than this is under 1e-8 m (the touch tolerance) at the closing
/// speeds of a payload (< 10 m/s), so a finer bracket would find nothing more.
pub const RANGE_EXIT_TIME_TOL_S: f64 = 1e-9;
/// More events than this in one step is a failure (a Zeno cascade the guards did not stop).
pub const MAX_EVENTS_PER_STEP: usize = 32;
/// After this many events in one step, impacts in that step are plastic (e = 0): chattering with
/// restitution can settle into bounces microseconds apart whose speed does not decay.
pub const PLASTIC_AFTER_EVENTS: usize = 8;
/// At most this many candidates touch at once (corner/vertex pairs over one place).
const MAX_TOUCH: usize = 6;

/// Slot of the CLEAR event function (after the 4 slots of each candidate).
pub fn clear_slot(n_candidates: usize) -> usize {
    4 * n_candidates
}

pub fn split(y: &State) -> ([f64; 3], [f64; 3]) {
    ([y[0], y[1], y[2]], [y[3], y[4], y[5]])
}

/// What [`Dyn::events`] learns besides the event functions.
#[derive(Clone, Copy, Debug, Default)]
pub struct EventEval {
    /// y' at the state, when the normal forces were solved for.
    pub derivative: Option<State>,
    /// Bit i: inactive candidate i (i < 64) is in range.
    pub in_range: u64,
}

/// Model + wind: everything the right-hand side needs.
pub struct Dyn<'a> {
    pub m: &'a ExtractionModel,
    pub wind: &'a WindField,
    /// The gust's x-component at the drop altitude, where phase 1 evaluates the wind: a
    /// constant of the run, computed once.
    gust_x_mps: f64,
}

/// Phase 1's equations of motion under one active set, as the integrator sees them.
pub struct Rhs<'d, 'a> {
    pub d: &'d Dyn<'a>,
    pub set: &'d ActiveSet,
}

impl OdeSystem<State> for Rhs<'_, '_> {
    #[inline(always)]
    fn derivative(&mut self, t: f64, y: &State, dydt: &mut State) {
        *dydt = self.d.derivative(self.set, t, y);
    }
}

impl<'a> Dyn<'a> {
    pub fn new(m: &'a ExtractionModel, wind: &'a WindField) -> Self {
        Dyn {
            m,
            wind,
            gust_x_mps: wind.gust_x(m.drop_altitude_m),
        }
    }

    /// Traction force magnitude at time t: 1/2 rho V_air^2 (CA)_e with V_air = V - w_x.
    pub fn traction_n(&self, t: f64) -> f64 {
        let w_x = self.gust_x_mps + self.wind.random_x(t);
        let v_air = self.m.airspeed_mps - w_x;
        0.5 * self.m.density_kgm3 * v_air * v_air * self.m.chute_drag_area_m2
    }

    /// Generalized applied force (F_x, F_y, moment about the CG): gravity and the pull at the
    /// leading bottom corner towards the chute point.
    pub fn applied(&self, t: f64, q: &[f64; 3]) -> Vector3<f64> {
        self.applied_with(t, q, body_axes(q[2]))
    }

    /// [`Dyn::applied`] with the body axes at q[2] given.
    pub fn applied_with(&self, t: f64, q: &[f64; 3], axes: (V2, V2)) -> Vector3<f64> {
        let m = self.m;
        let g = m.gravity_bay_mps2 * m.body.mass_kg;
        let mut f = Vector3::new(g.x, g.y, 0.0);
        let mag = self.traction_n(t);
        if mag != 0.0 {
            let r = rotate_with(axes, m.body.corners_body_m[LEADING]);
            let p = V2::new(q[0], q[1]) + r;
            let line = m.chute_bay_m - p;
            let e = line / line.norm();
            let ft = e * mag;
            f += Vector3::new(ft.x, ft.y, cross(r, ft));
        }
        f
    }

    pub fn kin(&self, cand: usize, q: &[f64; 3], u: &[f64; 3]) -> ContactKin {
        kinematics(self.m.candidates[cand], &self.m.floor, &self.m.body, q, u)
    }

    /// [`Dyn::kin`] with the body axes at q[2] given.
    #[inline(always)]
    pub fn kin_with(&self, cand: usize, q: &[f64; 3], u: &[f64; 3], axes: (V2, V2)) -> ContactKin {
        kinematics_with_axes(
            self.m.candidates[cand],
            &self.m.floor,
            &self.m.body,
            q,
            u,
            axes,
        )
    }

    pub fn active_kin(&self, set: &ActiveSet, q: &[f64; 3], u: &[f64; 3]) -> [ContactKin; 3] {
        self.active_kin_with(set, q, u, body_axes(q[2]))
    }

    fn active_kin_with(
        &self,
        set: &ActiveSet,
        q: &[f64; 3],
        u: &[f64; 3],
        axes: (V2, V2),
    ) -> [ContactKin; 3] {
        // Slots past set.len are never read (zeros: cheaper than copying a computed entry).
        // Each slot is written once, in place (no zero fill then copy over it).
        std::array::from_fn(|i| {
            if i < set.len {
                self.kin_with(set.ids[i], q, u, axes)
            } else {
                ContactKin::UNUSED
            }
        })
    }

    /// Kane's equations of `set` at (t, y).
    pub fn solve(&self, set: &ActiveSet, t: f64, y: &State) -> Solution {
        let (q, u) = split(y);
        let axes = body_axes(q[2]);
        if set.len == 0 {
            // Free flight: no contact kinematics to evaluate.
            let a = self
                .applied_with(t, &q, axes)
                .component_div(&self.m.inertia().m());
            return Solution {
                acc: [a.x, a.y, a.z],
                ..Solution::NONE
            };
        }
        let kin = self.active_kin_with(set, &q, &u, axes);
        kane::solve(
            set,
            &kin,
            &self.m.inertia(),
            &u,
            &self.applied_with(t, &q, axes),
        )
    }

    pub fn derivative(&self, set: &ActiveSet, t: f64, y: &State) -> State {
        let a = self.solve(set, t, y).acc;
        [y[3], y[4], y[5], a[0], a[1], a[2]]
    }

    /// A (sub-)step of length h from (t, y) under `set`, whose first stage `rk` holds already
    /// (the derivative at (t, y)): h may be any length, since RK4 is a smooth function of h,
    /// which the root finder relies on. Allocates nothing.
    pub fn sub_step(
        &self,
        rk: &mut Rk4<State>,
        set: &ActiveSet,
        t: f64,
        y: &State,
        h: f64,
    ) -> State {
        let mut o = *y;
        rk.advance(&mut Rhs { d: self, set }, t, &mut o, h);
        o
    }

    /// Both bottom corners aft of the sill.
    pub fn corners_aft_of_sill(&self, q: &[f64; 3]) -> f64 {
        let b = &self.m.body;
        let c = V2::new(q[0], q[1]);
        let xs = self.m.floor.sill().x;
        let xt = b.point(c, q[2], b.corners_body_m[TRAILING]).x;
        let xl = b.point(c, q[2], b.corners_body_m[LEADING]).x;
        xs - xt.min(xl)
    }

    /// A bottom corner is forward of the floor's first point (the forward bulkhead).
    pub fn forward_of_floor(&self, q: &[f64; 3]) -> bool {
        let b = &self.m.body;
        let c = V2::new(q[0], q[1]);
        let x0 = self.m.floor.points[0].x;
        b.corners_body_m.iter().any(|&k| b.point(c, q[2], k).x < x0)
    }

    /// Event functions of `set` at (t, y) into `out` (4 slots per candidate + CLEAR); each is
    /// non-negative while the status holds and an event happens where one falls below 0.
    /// Active contact: (lambda + 1e-12 m g, range to one end, range to the other, friction function).
    /// Inactive candidate in range: (gap + GAP_EVENT_M, 1, 1, 1). CLEAR slot (free only):
    /// x_S - min(x_T, x_L). Friction function: sliding sigma s; sticking mu_s lambda - |f|.
    /// Returns the derivative y' at (t, y) when it solved Kane's equations for the normal
    /// forces (contacts on, not cleared), so that the next step's first RK4 stage reuses it,
    /// and which inactive candidates are in range (bit i), for [`Dyn::missed_touch`].
    pub fn events(
        &self,
        set: &ActiveSet,
        cleared: bool,
        t: f64,
        y: &State,
        out: &mut [f64],
    ) -> EventEval {
        let mut in_range = 0u64;
        let (q, u) = split(y);
        let nc = self.m.candidates.len();
        for v in out.iter_mut() {
            *v = 1.0;
        }
        let mut derivative = None;
        if self.m.contacts_enabled && !cleared {
            let sol = self.solve(set, t, y);
            let a = sol.acc;
            derivative = Some([y[3], y[4], y[5], a[0], a[1], a[2]]);
            let axes = body_axes(q[2]);
            for i in 0..nc {
                let k = self.kin_with(i, &q, &u, axes);
                let (v, range) = self.candidate_slots(set, &sol, i, &k, &u);
                out[4 * i..4 * i + 4].copy_from_slice(&v);
                if range && i < 64 {
                    in_range |= 1 << i;
                }
            }
        }
        if set.len == 0 && !cleared {
            out[clear_slot(nc)] = self.corners_aft_of_sill(&q);
        }
        EventEval {
            derivative,
            in_range,
        }
    }

    /// The 4 event slots of candidate `i` (kinematics `k`) under `set` with solution `sol`,
    /// and whether an inactive candidate is in range (its gap then counts).
    fn candidate_slots(
        &self,
        set: &ActiveSet,
        sol: &Solution,
        i: usize,
        k: &ContactKin,
        u: &[f64; 3],
    ) -> ([f64; 4], bool) {
        let mut out = [1.0; 4];
        match (0..set.len).find(|&a| set.ids[a] == i) {
            Some(a) => {
                let force_margin_n = FORCE_EVENT_REL * self.m.body.mass_kg * self.m.gravity_mps2;
                out[0] = sol.lambda_n[a] + force_margin_n;
                out[1] = k.range_m[0];
                out[2] = k.range_m[1];
                let unit = set.unit_of(a);
                if set.unit_lead(unit) == a {
                    out[3] = match set.friction[unit] {
                        Friction::Slide(sigma) => sigma * k.slip_velocity(u),
                        Friction::Stick => {
                            let lam: f64 = (0..set.len)
                                .filter(|&b| set.unit_of(b) == unit)
                                .map(|b| sol.lambda_n[b])
                                .sum();
                            self.m.static_friction * lam * (1.0 + STICK_REL_TOL)
                                - sol.friction_n[unit].abs()
                        }
                    };
                }
                (out, false)
            }
            None => {
                let range = k.in_range(RANGE_TOL_M);
                if range {
                    out[0] = k.gap_m + GAP_EVENT_M;
                }
                (out, range)
            }
        }
    }

    /// One event function, `slot` of [`Dyn::events`], alone (the same value): the root finder
    /// needs only the one it brackets, and an inactive candidate's gap needs neither Kane's
    /// equations nor the other candidates' kinematics.
    pub fn event_slot(
        &self,
        set: &ActiveSet,
        cleared: bool,
        t: f64,
        y: &State,
        slot: usize,
    ) -> f64 {
        let nc = self.m.candidates.len();
        let (q, u) = split(y);
        if slot == clear_slot(nc) {
            return if set.len == 0 && !cleared {
                self.corners_aft_of_sill(&q)
            } else {
                1.0
            };
        }
        if !self.m.contacts_enabled || cleared {
            return 1.0;
        }
        let i = slot / 4;
        let active = set.ids[..set.len].contains(&i);
        let sol = if active {
            self.solve(set, t, y)
        } else {
            Solution::NONE
        };
        let k = self.kin_with(i, &q, &u, body_axes(q[2]));
        self.candidate_slots(set, &sol, i, &k, &u).0[slot % 4]
    }

    /// A touch that the step's end points cannot see: an inactive candidate in range at the
    /// start of the step, out of range at its end (a corner dropping onto the ramp a few cm
    /// before the sill and passing the sill within the step), has a positive event function
    /// at both ends (its gap counts only in range), so the penetration in between is missed.
    /// For such a candidate whose gap (to the extended line) is negative at the end, find
    /// where it leaves its range (bisection on the sub-step, RK4 from the step start); if it
    /// penetrates before it, locate the touch on that bracket ([`locate`]). Returns the
    /// earliest located touch over all such candidates: (sub-step length, gap slot).
    /// `rk`: holds the step's first stage; `start`, `end`: the event evaluations at the two
    /// ends of the step; `f0`: the event functions at its start.
    #[allow(clippy::too_many_arguments)]
    pub fn missed_touch(
        &self,
        rk: &mut Rk4<State>,
        set: &ActiveSet,
        cleared: bool,
        t: f64,
        y: &State,
        y1: &State,
        h: f64,
        start: &EventEval,
        end: &EventEval,
        f0: &[f64],
    ) -> Option<(f64, usize)> {
        // Inactive candidates in range at the start and not at the end (the mask holds the
        // first 64 candidates; any further ones, on floors of over 20 segments, are checked).
        let left = start.in_range & !end.in_range;
        let nc = self.m.candidates.len();
        if !self.m.contacts_enabled || cleared || (left == 0 && nc <= 64) {
            return None;
        }
        let (q0, u0) = split(y);
        let (q1, u1) = split(y1);
        let (a0, a1) = (body_axes(q0[2]), body_axes(q1[2]));
        let mut best: Option<(f64, usize)> = None;
        for i in 0..self.m.candidates.len() {
            if (i < 64 && left & (1 << i) == 0) || set.ids[..set.len].contains(&i) {
                continue;
            }
            let (k0, k1) = (
                self.kin_with(i, &q0, &u0, a0),
                self.kin_with(i, &q1, &u1, a1),
            );
            if !(k0.in_range(RANGE_TOL_M) && k0.gap_m + GAP_EVENT_M >= 0.0)
                || k1.in_range(RANGE_TOL_M)
                || k1.gap_m >= 0.0
            {
                continue;
            }
            // Bisection for the exit, stopped at the first sub-step found in range and
            // penetrating: that is already a bracket of the touch (locate refines it).
            let (mut lo, mut hi) = (0.0, h);
            let mut f_lo = k0.gap_m + GAP_EVENT_M;
            while hi - lo > RANGE_EXIT_TIME_TOL_S && f_lo >= 0.0 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                // The step's first RK4 stage is the same for every trial from (t, y).
                let ym = self.sub_step(rk, set, t, y, mid);
                let (qm, um) = split(&ym);
                let k = self.kin(i, &qm, &um);
                if k.in_range(RANGE_TOL_M) {
                    lo = mid;
                    f_lo = k.gap_m + GAP_EVENT_M;
                } else {
                    hi = mid;
                }
            }
            if f_lo < 0.0 {
                let slot = 4 * i;
                let hs = locate(self, rk, set, cleared, t, y, lo, slot, f0[slot], f_lo);
                if best.is_none_or(|(b, _)| hs < b) {
                    best = Some((hs, slot));
                }
            }
        }
        best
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
        if !self.m.contacts_enabled {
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
            let lam: f64 = (0..set.len)
                .filter(|&i| set.unit_of(i) == unit)
                .map(|i| sol.lambda_n[i])
                .sum();
            match set.friction[unit] {
                Friction::Stick => {
                    if sol.friction_n[unit].abs()
                        > self.m.static_friction * lam * (1.0 + STICK_REL_TOL)
                    {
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
}

impl Dyn<'_> {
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

/// Status name of an active set (docs/model.md table). `clear`: no contact and both bottom corners
/// aft of the sill.
pub fn status_name(
    set: &ActiveSet,
    floor_last_vertex: usize,
    horizontal: impl Fn(usize) -> bool,
    clear: bool,
) -> &'static str {
    match set.shape {
        Shape::Free => {
            if clear {
                "CLEAR"
            } else {
                "AIRBORNE"
            }
        }
        Shape::Single => match set.kinds[0] {
            Kind::Vertex { vertex } if vertex == floor_last_vertex => "TIP_SILL",
            Kind::Vertex { .. } => "TIP_BREAK",
            Kind::Corner { corner, .. } if corner == TRAILING => "HEEL",
            Kind::Corner { .. } => "TOE",
        },
        Shape::Flat { seg } => {
            if horizontal(seg) {
                "FLAT_FLOOR"
            } else {
                "FLAT_RAMP"
            }
        }
        Shape::General => "BRIDGE",
    }
}

/// Locate the crossing of event slot `slot` inside a (sub-)step from (t, y) of length h, where
/// it is >= 0 at the start (`f0`) and < 0 at the end (`f1`): Illinois on the sub-step length
/// (re-integrating RK4 from the start, whose first stage `rk` holds). Returns the sub-step
/// length just past the crossing (the function is < 0 there), so the new status is decided on
/// the far side.
#[allow(clippy::too_many_arguments)]
pub fn locate(
    d: &Dyn,
    rk: &mut Rk4<State>,
    set: &ActiveSet,
    cleared: bool,
    t: f64,
    y: &State,
    h: f64,
    slot: usize,
    f0: f64,
    f1: f64,
) -> f64 {
    let (mut a, mut fa) = (0.0, f0.max(f64::MIN_POSITIVE));
    let (mut b, mut fb) = (h, f1);
    let mut side = 0i8;
    // Every trial step starts from (t, y): its first RK4 stage is the same each time.
    for _ in 0..200 {
        if b - a <= EVENT_TIME_TOL_S {
            break;
        }
        let mut s = b - fb * (b - a) / (fb - fa);
        // Keep the trial strictly inside; fall back to bisection when the secant stalls.
        if !(s > a && s < b && s.is_finite()) {
            s = 0.5 * (a + b);
        }
        let ys = d.sub_step(rk, set, t, y, s);
        let fs = d.event_slot(set, cleared, t + s, &ys, slot);
        if fs < 0.0 {
            b = s;
            fb = fs;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = s;
            fa = fs.max(f64::MIN_POSITIVE);
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    b
}

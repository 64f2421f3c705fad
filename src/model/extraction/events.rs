//! Phase 1's events: the event functions of a status (one falls below zero where the status
//! stops holding), their location inside a step by root finding on the sub-step length, and
//! the touches the step's end points cannot see.

use super::contact::ContactKin;
use super::dynamics::{split, Dyn, State};
use super::geometry::body_axes;
use super::kane::{ActiveSet, Friction, Solution};
use crate::solver::Rk4;

// Tolerances (documented in docs/model.md, "Phase 1 / tolerances").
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
/// Event times are located to this bracket width.
pub const EVENT_TIME_TOL_S: f64 = 1e-13;
/// The exit from range in [`Dyn::missed_touch`] is bracketed to this width: a penetration that
/// starts closer to the exit than this is under 1e-8 m (the touch tolerance) at the closing
/// speeds of a payload (< 10 m/s), so a finer bracket would find nothing more.
pub const RANGE_EXIT_TIME_TOL_S: f64 = 1e-9;
/// More events than this in one step is a failure (a Zeno cascade the guards did not stop).
pub const MAX_EVENTS_PER_STEP: usize = 32;

/// Slot of the CLEAR event function (after the 4 slots of each candidate).
pub fn clear_slot(n_candidates: usize) -> usize {
    4 * n_candidates
}

/// What [`Dyn::events`] learns besides the event functions.
#[derive(Clone, Copy, Debug, Default)]
pub struct EventEval {
    /// y' at the state, when the normal forces were solved for.
    pub derivative: Option<State>,
    /// Bit i: inactive candidate i (i < 64) is in range.
    pub in_range: u64,
}

impl Dyn<'_> {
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
        if !self.m.candidates.is_empty() && !cleared {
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
                        Friction::Stick => self.stick_margin_n(set, sol, unit),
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
        if self.m.candidates.is_empty() || cleared {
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
        if self.m.candidates.is_empty() || cleared || (left == 0 && nc <= 64) {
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

//! Phase 1's equations of motion under one status: the applied forces (gravity, the pull of
//! the extraction chute), the contact kinematics of the active set, Kane's equations solved for
//! the accelerations and normal forces, and y' as the integrator sees it ([`Rhs`]).

use nalgebra::Vector3;

use super::contact::{kinematics, kinematics_with_axes, ContactKin};
use super::geometry::{body_axes, cross, rotate_with, LEADING, TRAILING, V2};
use super::kane::{self, ActiveSet, Solution};
use super::ExtractionModel;
use crate::model::wind::WindField;
use crate::solver::{OdeSystem, Rk4};

/// A state y = (x, y, theta, x', y', theta').
pub type State = [f64; 6];

pub fn split(y: &State) -> ([f64; 3], [f64; 3]) {
    ([y[0], y[1], y[2]], [y[3], y[4], y[5]])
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
}

//! Classic fourth-order Runge-Kutta with a fixed step. The integrator owns its stage buffers
//! (a `Vec` sized once by [`Rk4::resize`], or a fixed array for a small system on the stack)
//! and reuses them in every step, so stepping allocates nothing.
//!
//! The hooks the phases need:
//! - [`Rk4::first_stage`] / [`Rk4::set_first_stage`] then [`Rk4::advance`]: a step whose first
//!   stage is known (phase 1 evaluates it with its event functions, and re-integrates sub-steps
//!   of any length from the same start while it locates an event: RK4 is a smooth function of
//!   the step length, which the root finder relies on);
//! - [`Rk4::step_observed`]: a callback that sees the system and k1 before the later stages
//!   overwrite the system's scratch (phase 2 samples peaks and trace rows there).
//!
//! Every method is `#[inline(always)]` so that a caller compiled for a wider instruction set
//! (`#[target_feature]`) gets the stage loops in that set too; Rust never contracts a multiply
//! and an add into an FMA on its own, so the results are the same bits either way.

/// Storage for one state or stage.
pub trait Stages: Clone + AsRef<[f64]> + AsMut<[f64]> {}
impl Stages for Vec<f64> {}
impl<const N: usize> Stages for [f64; N] {}

/// A first-order system y' = f(t, y) whose states are stored as `V`.
pub trait OdeSystem<V> {
    /// Write f(t, y) into `dydt` (same length as `y`). Must not allocate.
    fn derivative(&mut self, t: f64, y: &V, dydt: &mut V);
}

/// RK4 stage buffers.
#[derive(Clone, Debug, Default)]
pub struct Rk4<V: Stages = Vec<f64>> {
    k1: V,
    k2: V,
    k3: V,
    k4: V,
    tmp: V,
}

impl Rk4<Vec<f64>> {
    pub fn new(n: usize) -> Self {
        let mut r = Rk4::default();
        r.resize(n);
        r
    }

    /// Size the buffers for `n` states (allocates only when growing past the capacity).
    pub fn resize(&mut self, n: usize) {
        for b in [
            &mut self.k1,
            &mut self.k2,
            &mut self.k3,
            &mut self.k4,
            &mut self.tmp,
        ] {
            b.clear();
            b.resize(n, 0.0);
        }
    }
}

impl<V: Stages> Rk4<V> {
    pub fn len(&self) -> usize {
        self.k1.as_ref().len()
    }

    pub fn is_empty(&self) -> bool {
        self.k1.as_ref().is_empty()
    }

    /// Evaluate the first stage k1 = f(t, y) of a step from (t, y).
    #[inline(always)]
    pub fn first_stage<S: OdeSystem<V> + ?Sized>(&mut self, sys: &mut S, t: f64, y: &V) {
        sys.derivative(t, y, &mut self.k1);
    }

    /// Take the first stage of a step from a derivative already evaluated at its start.
    #[inline(always)]
    pub fn set_first_stage(&mut self, k1: &V) {
        self.k1.as_mut().copy_from_slice(k1.as_ref());
    }

    /// The first stage of the current step: the derivative at its start.
    #[inline(always)]
    pub fn k1(&self) -> &V {
        &self.k1
    }

    /// The stages after the first (which must be set) and the update: `y` goes from `t` to
    /// `t + h` in place. k1 is left as it was, so several sub-steps of different lengths can
    /// start from the same (t, y). Returns whether every component of the new state is finite.
    #[inline(always)]
    pub fn advance<S: OdeSystem<V> + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut V,
        h: f64,
    ) -> bool {
        let hh = 0.5 * h;
        axpy(self.tmp.as_mut(), y.as_ref(), hh, self.k1.as_ref());
        sys.derivative(t + hh, &self.tmp, &mut self.k2);
        axpy(self.tmp.as_mut(), y.as_ref(), hh, self.k2.as_ref());
        sys.derivative(t + hh, &self.tmp, &mut self.k3);
        axpy(self.tmp.as_mut(), y.as_ref(), h, self.k3.as_ref());
        sys.derivative(t + h, &self.tmp, &mut self.k4);
        let h6 = h / 6.0;
        let y = y.as_mut();
        let len = y.len();
        let (k1, k2, k3, k4) = (
            &self.k1.as_ref()[..len],
            &self.k2.as_ref()[..len],
            &self.k3.as_ref()[..len],
            &self.k4.as_ref()[..len],
        );
        // Any NaN or infinity in the new state: an integer OR over the exponent bits, in the
        // same pass (vectorises, unlike a floating-point sum, whose order must be kept).
        const EXP: u64 = 0x7ff0_0000_0000_0000;
        let mut non_finite = 0u64;
        for i in 0..len {
            y[i] += h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
            non_finite |= u64::from(y[i].to_bits() & EXP == EXP);
        }
        non_finite == 0
    }

    /// Advance `y` in place from `t` to `t + h`; whether the new state is finite.
    #[inline(always)]
    pub fn step<S: OdeSystem<V> + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut V,
        h: f64,
    ) -> bool {
        self.first_stage(sys, t, y);
        self.advance(sys, t, y, h)
    }

    /// [`Rk4::step`] with `after_k1` called on the system, the state at `t` and k1, before
    /// the later stages.
    #[inline(always)]
    pub fn step_observed<S, F>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut V,
        h: f64,
        mut after_k1: F,
    ) -> bool
    where
        S: OdeSystem<V> + ?Sized,
        F: FnMut(&S, &V, &V),
    {
        self.first_stage(sys, t, y);
        after_k1(sys, y, &self.k1);
        self.advance(sys, t, y, h)
    }
}

/// out = y + a k, element by element.
#[inline(always)]
fn axpy(out: &mut [f64], y: &[f64], a: f64, k: &[f64]) {
    for ((o, &yi), &ki) in out.iter_mut().zip(y).zip(k) {
        *o = yi + a * ki;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Decay;
    impl OdeSystem<[f64; 1]> for Decay {
        fn derivative(&mut self, _t: f64, y: &[f64; 1], d: &mut [f64; 1]) {
            d[0] = -y[0];
        }
    }

    struct Oscillator;
    impl OdeSystem<Vec<f64>> for Oscillator {
        fn derivative(&mut self, _t: f64, y: &Vec<f64>, d: &mut Vec<f64>) {
            d[0] = y[1];
            d[1] = -y[0];
        }
    }

    fn error_at_one(h: f64) -> f64 {
        let mut rk = Rk4::new(2);
        let mut y = vec![1.0, 0.0];
        let n = (1.0 / h).round() as usize;
        for i in 0..n {
            rk.step(&mut Oscillator, i as f64 * h, &mut y, h);
        }
        ((y[0] - 1f64.cos()).powi(2) + (y[1] + 1f64.sin()).powi(2)).sqrt()
    }

    /// The global error of RK4 is O(h^4): halving h divides it by 16 (+- a few percent from the
    /// next term, O(h^5)).
    #[test]
    fn fourth_order_convergence() {
        let e1 = error_at_one(0.1);
        let e2 = error_at_one(0.05);
        let ratio = e1 / e2;
        assert!((ratio - 16.0).abs() < 1.0, "ratio {ratio}");
    }

    /// One step of RK4 on y' = -y reproduces the 4th-order Taylor polynomial of exp(-h) exactly.
    #[test]
    fn one_step_is_the_taylor_polynomial() {
        let mut rk = Rk4::<[f64; 1]>::default();
        let mut y = [1.0];
        let h = 0.3;
        rk.step(&mut Decay, 0.0, &mut y, h);
        let taylor = 1.0 - h + h * h / 2.0 - h.powi(3) / 6.0 + h.powi(4) / 24.0;
        assert!((y[0] - taylor).abs() < 1e-15);
    }

    /// The restart hook: a step from a first stage set by the caller, and sub-steps of other
    /// lengths from the same start, give the bits of plain steps from that start.
    #[test]
    fn a_given_first_stage_and_repeated_sub_steps_match_plain_steps() {
        let y0 = vec![0.3, -1.2];
        let mut plain = Rk4::new(2);
        let mut want = [y0.clone(), y0.clone()];
        plain.step(&mut Oscillator, 0.5, &mut want[0], 0.1);
        plain.step(&mut Oscillator, 0.5, &mut want[1], 0.037);
        let mut k1 = vec![0.0; 2];
        Oscillator.derivative(0.5, &y0, &mut k1);
        let mut rk = Rk4::new(2);
        rk.set_first_stage(&k1);
        for (h, w) in [0.1, 0.037].into_iter().zip(&want) {
            let mut y = y0.clone();
            assert!(rk.advance(&mut Oscillator, 0.5, &mut y, h));
            assert_eq!(&y, w);
            assert_eq!(rk.k1(), &k1);
        }
    }

    /// A non-finite state is reported by the step that makes it.
    #[test]
    fn a_non_finite_state_is_reported() {
        let mut rk = Rk4::<[f64; 1]>::default();
        let mut y = [f64::MAX];
        assert!(!rk.step(&mut Decay, 0.0, &mut y, -4.0));
        let mut y = [1.0];
        assert!(rk.step(&mut Decay, 0.0, &mut y, 0.1));
    }
}

//! Classic fourth-order Runge-Kutta with a fixed step. The integrator owns its stage buffers:
//! they are sized once by [`Rk4::resize`] and reused by every [`Rk4::step`], so stepping allocates
//! nothing.

/// A first-order system y' = f(t, y).
pub trait OdeSystem {
    /// Write f(t, y) into `dydt` (same length as `y`). Must not allocate in the hot loop.
    fn derivative(&mut self, t: f64, y: &[f64], dydt: &mut [f64]);
}

/// RK4 stage buffers.
#[derive(Clone, Debug, Default)]
pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
}

impl Rk4 {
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

    pub fn len(&self) -> usize {
        self.k1.len()
    }

    pub fn is_empty(&self) -> bool {
        self.k1.is_empty()
    }

    /// Advance `y` in place from `t` to `t + h`.
    pub fn step<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, y: &mut [f64], h: f64) {
        let n = y.len();
        debug_assert_eq!(
            n,
            self.k1.len(),
            "Rk4::resize was not called for this system"
        );
        sys.derivative(t, y, &mut self.k1);
        for i in 0..n {
            self.tmp[i] = y[i] + 0.5 * h * self.k1[i];
        }
        sys.derivative(t + 0.5 * h, &self.tmp, &mut self.k2);
        for i in 0..n {
            self.tmp[i] = y[i] + 0.5 * h * self.k2[i];
        }
        sys.derivative(t + 0.5 * h, &self.tmp, &mut self.k3);
        for i in 0..n {
            self.tmp[i] = y[i] + h * self.k3[i];
        }
        sys.derivative(t + h, &self.tmp, &mut self.k4);
        let h6 = h / 6.0;
        for i in 0..n {
            y[i] += h6 * (self.k1[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]);
        }
    }

    /// The derivative at the start of the last step (k1), e.g. for accelerations in traces.
    pub fn last_k1(&self) -> &[f64] {
        &self.k1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Decay;
    impl OdeSystem for Decay {
        fn derivative(&mut self, _t: f64, y: &[f64], d: &mut [f64]) {
            d[0] = -y[0];
        }
    }

    struct Oscillator;
    impl OdeSystem for Oscillator {
        fn derivative(&mut self, _t: f64, y: &[f64], d: &mut [f64]) {
            d[0] = y[1];
            d[1] = -y[0];
        }
    }

    fn error_at_one(h: f64) -> f64 {
        let mut rk = Rk4::new(2);
        let mut y = [1.0, 0.0];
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
        let mut rk = Rk4::new(1);
        let mut y = [1.0];
        let h = 0.3;
        rk.step(&mut Decay, 0.0, &mut y, h);
        let taylor = 1.0 - h + h * h / 2.0 - h.powi(3) / 6.0 + h.powi(4) / 24.0;
        assert!((y[0] - taylor).abs() < 1e-15);
    }
}

//! Importance sampling in standard normal space: each input's coordinate is drawn from
//! `N(shift_k, scale_k^2)` instead of `N(0, 1)`, and a run carries the weight
//! `w = prod_k phi(u_k) / (phi((u_k - shift_k) / scale_k) / scale_k)`.
//!
//! - The estimate `P = mean(w I)` with `I` the failure indicator (a failed run: `I = 0`,
//!   counted), its standard error `sd(w I) / sqrt(N)` and the 95 % interval `P +- 1.96 se`
//!   (clipped at 0).
//! - The effective sample size of the estimate, Kish's `(sum w I)^2 / sum (w I)^2`: the number
//!   of equally weighted failing runs the estimate is worth (its CoV is about `1 / sqrt(ESS)`
//!   when P is small).

use rand::RngCore;

use crate::campaign::stats::Z95;
use crate::rare::normal_space::standard_normal;

/// The proposal: a shift and a scale per input (standard normal units).
#[derive(Clone, Debug, PartialEq)]
pub struct Proposal {
    pub shift: Vec<f64>,
    pub scale: Vec<f64>,
}

impl Proposal {
    /// A run's point `u = shift + scale z`, one draw per input.
    pub fn draw(&self, stream: &mut impl RngCore, out: &mut Vec<f64>) {
        out.clear();
        for (m, s) in self.shift.iter().zip(&self.scale) {
            out.push(m + s * standard_normal(stream));
        }
    }

    /// `ln w` of the point `u`.
    pub fn log_weight(&self, u: &[f64]) -> f64 {
        let mut lw = 0.0;
        for ((x, m), s) in u.iter().zip(&self.shift).zip(&self.scale) {
            let z = (x - m) / s;
            lw += -0.5 * x * x + 0.5 * z * z + s.ln();
        }
        lw
    }
}

/// The importance-sampling estimate over `runs` runs.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IsEstimate {
    pub runs: u64,
    /// Runs in the failure domain.
    pub failures: u64,
    /// Runs without a limit-state value (counted as outside the domain).
    pub failed_runs: u64,
    pub probability: f64,
    pub std_error: f64,
    pub interval: (f64, f64),
    /// Kish's effective sample size of the failing runs' weights.
    pub ess: f64,
}

/// Accumulates `(weight, in failure domain)` of every run.
#[derive(Clone, Debug, Default)]
pub struct IsAccumulator {
    runs: u64,
    failures: u64,
    failed_runs: u64,
    sum: f64,
    sum_sq: f64,
}

impl IsAccumulator {
    /// One run: its weight and whether it fails (`None`: the run failed).
    pub fn add(&mut self, weight: f64, in_failure_domain: Option<bool>) {
        self.runs += 1;
        match in_failure_domain {
            None => self.failed_runs += 1,
            Some(true) => {
                self.failures += 1;
                self.sum += weight;
                self.sum_sq += weight * weight;
            }
            Some(false) => {}
        }
    }

    pub fn estimate(&self) -> IsEstimate {
        let n = self.runs as f64;
        if self.runs == 0 {
            return IsEstimate::default();
        }
        let p = self.sum / n;
        let var = if self.runs > 1 {
            ((self.sum_sq / n - p * p) * n / (n - 1.0)).max(0.0)
        } else {
            0.0
        };
        let se = (var / n).sqrt();
        IsEstimate {
            runs: self.runs,
            failures: self.failures,
            failed_runs: self.failed_runs,
            probability: p,
            std_error: se,
            interval: ((p - Z95 * se).max(0.0), p + Z95 * se),
            ess: if self.sum_sq > 0.0 {
                self.sum * self.sum / self.sum_sq
            } else {
                0.0
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The weight is the density ratio: with no shift and unit scale it is 1; for a shift m in
    /// one dimension, w(u) = exp(-m u + m^2 / 2).
    #[test]
    fn weights_are_density_ratios() {
        let p = Proposal {
            shift: vec![0.0, 0.0],
            scale: vec![1.0, 1.0],
        };
        assert_eq!(p.log_weight(&[0.3, -2.0]), 0.0);
        let q = Proposal {
            shift: vec![3.0],
            scale: vec![1.0],
        };
        let u = 2.5;
        assert!((q.log_weight(&[u]) - (-3.0 * u + 4.5)).abs() < 1e-12);
        let s = Proposal {
            shift: vec![0.0],
            scale: vec![2.0],
        };
        // phi(u) / (phi(u/2)/2) = 2 exp(-3u^2/8).
        assert!((s.log_weight(&[1.0]) - (2f64.ln() - 0.375)).abs() < 1e-12);
    }
}

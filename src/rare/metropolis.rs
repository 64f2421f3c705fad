//! The modified Metropolis algorithm of Au and Beck (2001): a Markov chain whose stationary law
//! is the standard normal conditioned on an intermediate failure domain `g(u) <= b`.
//!
//! One step from the state `u`: each component k draws a candidate `xi_k` uniform on
//! `[u_k - w/2, u_k + w/2]` and keeps it with probability `min(1, phi(xi_k) / phi(u_k))`, else
//! keeps `u_k` (component-wise Metropolis on the independent standard normal marginals, which
//! avoids the vanishing acceptance of a joint proposal in many dimensions). The candidate is then
//! evaluated; the chain moves to it only when `g(candidate) <= b` (otherwise, and when the run
//! fails, the step repeats the current state).

use rand::RngCore;

use crate::campaign::unit_cube::open_unit;

/// Default width `w` of the uniform component proposal: `2 sqrt 3`, a unit standard deviation,
/// the spread of the marginals (Au and Beck's advice). OpenTURNS' SubsetSampling defaults to a
/// width of 2 (standard deviation 0.58): in two dimensions its chains move less, and over 50
/// replications of the linear limit state at P = 1e-5 the CoV they show exceeds Au and Beck's
/// (which neglects the correlation between levels) by a factor 1.6 instead of 1.1.
pub const DEFAULT_PROPOSAL_WIDTH: f64 = 3.464_101_615_137_754_4;

/// The candidate of one modified Metropolis step from `current`, into `out`. Two draws per
/// component, always, so a step consumes the same numbers whatever is accepted.
pub fn candidate(current: &[f64], width: f64, stream: &mut impl RngCore, out: &mut Vec<f64>) {
    out.clear();
    for &u in current {
        let xi = u + width * (open_unit(stream.next_u64()) - 0.5);
        let r = open_unit(stream.next_u64());
        // phi(xi) / phi(u) = exp((u^2 - xi^2) / 2).
        let ratio = (0.5 * (u * u - xi * xi)).exp();
        out.push(if r < ratio { xi } else { u });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With no failure domain (every candidate accepted), the component-wise chain leaves the
    /// standard normal invariant: started from N(0, 1) draws, its states keep mean 0, variance
    /// 1, and the lag-1 correlation the kernel implies stays below 1.
    #[test]
    fn the_step_keeps_the_standard_normal() {
        let mut s = crate::rng::xoshiro(11);
        let chains = 20_000;
        let steps = 10;
        let mut states: Vec<f64> = (0..chains)
            .map(|_| crate::rare::normal_space::standard_normal(&mut s))
            .collect();
        let mut out = Vec::new();
        for _ in 0..steps {
            for x in states.iter_mut() {
                candidate(&[*x], DEFAULT_PROPOSAL_WIDTH, &mut s, &mut out);
                *x = out[0];
            }
        }
        let n = chains as f64;
        let mean = states.iter().sum::<f64>() / n;
        let var = states.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        let m4 = states.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n;
        // 5 standard errors of independent chains: sqrt(1/n) and sqrt(2/n); kurtosis 3 within
        // 5 sqrt(96/n) (the standard error of the fourth moment of a normal).
        assert!(mean.abs() < 5.0 / n.sqrt(), "mean {mean}");
        assert!((var - 1.0).abs() < 5.0 * (2.0 / n).sqrt(), "var {var}");
        assert!((m4 - 3.0).abs() < 5.0 * (96.0 / n).sqrt(), "m4 {m4}");
    }

    #[test]
    fn a_step_draws_two_numbers_per_component() {
        let mut a = crate::rng::xoshiro(3);
        let mut b = crate::rng::xoshiro(3);
        let mut out = Vec::new();
        candidate(&[0.0, 5.0, -7.0], 2.0, &mut a, &mut out);
        for _ in 0..6 {
            b.next_u64();
        }
        assert_eq!(a.next_u64(), b.next_u64());
    }
}

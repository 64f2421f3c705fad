//! The subset-simulation estimator (Au and Beck 2001, section 5): the probability as the product
//! of the levels' conditional probabilities, and its coefficient of variation from each level's,
//! with the correlation between the states of one Markov chain.
//!
//! For a level of `N = Nc * Ns` states (`Nc` chains of `Ns` states; level 0 is `N` chains of
//! one independent draw) and the indicator `I` of the next domain (`g <= b` of the next
//! threshold, or `g < 0` at the last level):
//! - `p = mean(I)`;
//! - `R(k) = sum_j sum_{l < Ns-k} I_{j,l} I_{j,l+k} / (N - k Nc) - p^2`, `rho(k) = R(k) / R(0)`;
//! - `gamma = 2 sum_{k=1}^{Ns-1} (1 - k/Ns) rho(k)`;
//! - `delta^2 = (1 - p) / (N p) (1 + gamma)`.
//!
//! The estimate's CoV is `sqrt(sum delta_i^2)`: Au and Beck's expression, which neglects the
//! correlation between levels (the seeds of a level come from the one before). The 95 %
//! interval is lognormal, `P exp(+-1.96 s)` with `s^2 = ln(1 + CoV^2)`: positive, and the usual
//! choice for a product of ratios.

use crate::campaign::stats::Z95;

/// One level's conditional probability and its statistics.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LevelEstimate {
    pub level: u32,
    /// The threshold `b` of the next domain (0 at the last level: the failure domain).
    pub threshold: f64,
    /// States of the level in the next domain, of `samples`.
    pub in_domain: u64,
    pub samples: u64,
    /// Conditional probability `in_domain / samples`.
    pub probability: f64,
    /// Correlation factor `gamma` of the level's chains (0 for independent draws).
    pub gamma: f64,
    /// The level's coefficient of variation `delta` (infinite when `probability` is 0).
    pub cov: f64,
}

/// The conditional probability of one level from its chains' indicators (`chains[j][l]`: state
/// `l` of chain `j` lies in the next domain; every chain the same length).
pub fn level_estimate(level: u32, threshold: f64, chains: &[Vec<bool>]) -> LevelEstimate {
    let nc = chains.len();
    let ns = chains.first().map_or(0, Vec::len);
    let n = (nc * ns) as f64;
    let hits: usize = chains
        .iter()
        .map(|c| c.iter().filter(|&&x| x).count())
        .sum();
    let p = hits as f64 / n;
    let r0 = p * (1.0 - p);
    let mut gamma = 0.0;
    if r0 > 0.0 {
        for k in 1..ns {
            let mut s = 0usize;
            for c in chains {
                for l in 0..ns - k {
                    s += (c[l] && c[l + k]) as usize;
                }
            }
            let r = s as f64 / (n - (k * nc) as f64) - p * p;
            gamma += 2.0 * (1.0 - k as f64 / ns as f64) * r / r0;
        }
    }
    let cov = if p > 0.0 {
        ((1.0 - p) / (n * p) * (1.0 + gamma)).max(0.0).sqrt()
    } else {
        f64::INFINITY
    };
    LevelEstimate {
        level,
        threshold,
        in_domain: hits as u64,
        samples: n as u64,
        probability: p,
        gamma,
        cov,
    }
}

/// The probability, its CoV and 95 % interval from the levels (the last one: the failure
/// domain).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Estimate {
    pub probability: f64,
    /// `None` when no state reached the failure domain (the estimate is then 0).
    pub cov: Option<f64>,
    pub interval: Option<(f64, f64)>,
}

pub fn combine(levels: &[LevelEstimate]) -> Estimate {
    let probability: f64 = levels.iter().map(|l| l.probability).product();
    let var: f64 = levels.iter().map(|l| l.cov * l.cov).sum();
    if probability > 0.0 && var.is_finite() {
        let cov = var.sqrt();
        Estimate {
            probability,
            cov: Some(cov),
            interval: Some(lognormal_interval(probability, cov)),
        }
    } else {
        Estimate {
            probability,
            cov: None,
            interval: None,
        }
    }
}

/// The 95 % interval `P exp(+-1.96 s)`, `s^2 = ln(1 + cov^2)`.
pub fn lognormal_interval(p: f64, cov: f64) -> (f64, f64) {
    let s = (1.0 + cov * cov).ln().sqrt();
    (p * (-Z95 * s).exp(), p * (Z95 * s).exp())
}

/// Two estimates agree within their combined intervals: `|p1 - p2| <= 1.96 sqrt(sd1^2 + sd2^2)`
/// with each standard deviation `p cov` (the tests' criterion against crude Monte Carlo and
/// OpenTURNS).
pub fn agree(p1: f64, sd1: f64, p2: f64, sd2: f64) -> bool {
    (p1 - p2).abs() <= Z95 * (sd1 * sd1 + sd2 * sd2).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Independent draws (chains of one state) have gamma 0 and the binomial CoV.
    #[test]
    fn independent_draws_have_the_binomial_cov() {
        let chains: Vec<Vec<bool>> = (0..1000).map(|i| vec![i % 10 == 0]).collect();
        let l = level_estimate(0, 1.0, &chains);
        assert_eq!(l.probability, 0.1);
        assert_eq!(l.gamma, 0.0);
        assert!((l.cov - (0.9f64 / 100.0).sqrt()).abs() < 1e-15);
    }

    /// Chains that never change state: every lag is fully correlated, rho(k) = 1, so
    /// gamma = 2 sum (1 - k/Ns) = Ns - 1 and the level is worth Nc independent draws.
    #[test]
    fn frozen_chains_count_as_one_draw_each() {
        let ns = 10;
        let chains: Vec<Vec<bool>> = (0..100).map(|j| vec![j % 10 == 0; ns]).collect();
        let l = level_estimate(1, 1.0, &chains);
        assert!((l.gamma - (ns as f64 - 1.0)).abs() < 1e-12, "{}", l.gamma);
        let as_nc = (0.9f64 / (100.0 * 0.1)).sqrt();
        assert!((l.cov - as_nc).abs() < 1e-12);
    }

    #[test]
    fn product_and_interval() {
        let a = level_estimate(0, 1.0, &[vec![true]]);
        assert_eq!(a.probability, 1.0);
        let e = combine(&[
            LevelEstimate {
                probability: 0.1,
                cov: 0.1,
                ..a.clone()
            },
            LevelEstimate {
                probability: 0.05,
                cov: 0.2,
                ..a
            },
        ]);
        assert!((e.probability - 0.005).abs() < 1e-15);
        assert!((e.cov.unwrap() - 0.05f64.sqrt()).abs() < 1e-15);
        let (lo, hi) = e.interval.unwrap();
        // Lognormal: the estimate is the geometric mean of the bounds.
        assert!(((lo * hi).sqrt() - 0.005).abs() < 1e-15);
        assert!(lo < 0.005 && hi > 0.005);
    }
}

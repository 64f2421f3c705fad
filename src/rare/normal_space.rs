//! Standard normal space: the coordinate `u ~ N(0, 1)` of an input and its physical value
//! `F^-1(Phi(u))`, where `F` is the input's distribution.

use rand::RngCore;

use crate::campaign::dist::Distribution;
use crate::campaign::normal::{normal_cdf, normal_quantile, normal_sf};
use crate::campaign::unit_cube::open_unit;

/// The physical value of standard normal coordinate `u` under `dist`. Normal and lognormal
/// inputs map exactly (`mean + sigma u`); the others go through `Phi`, in the tail that keeps
/// precision (the upper tail as `1 - (1 - Phi(u))`, which rounds only past u = 8).
pub fn to_physical(dist: &Distribution, u: f64) -> f64 {
    match dist {
        Distribution::Normal { mean, sigma } => mean + sigma * u,
        Distribution::Lognormal { mu, sigma } => (mu + sigma * u).exp(),
        _ => {
            let p = if u <= 0.0 {
                normal_cdf(u)
            } else {
                1.0 - normal_sf(u)
            };
            dist.quantile(p)
        }
    }
}

/// The physical inputs of the point `u` (one coordinate per distribution), into `out`.
pub fn map_point(dists: &[Distribution], u: &[f64], out: &mut Vec<f64>) {
    out.clear();
    out.extend(dists.iter().zip(u).map(|(d, &ui)| to_physical(d, ui)));
}

/// A standard normal draw by inversion of 53 random bits (one draw per call, so streams stay
/// aligned whatever the value; no rejection loop).
pub fn standard_normal(stream: &mut impl RngCore) -> f64 {
    normal_quantile(open_unit(stream.next_u64()))
}

/// The log density of the standard normal in `d` dimensions, up to its constant.
pub fn log_density(u: &[f64]) -> f64 {
    -0.5 * u.iter().map(|x| x * x).sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_inputs_map_exactly_and_others_by_their_quantile() {
        let n = Distribution::Normal {
            mean: 2.0,
            sigma: 0.5,
        };
        assert_eq!(to_physical(&n, 1.5), 2.75);
        let uni = Distribution::Uniform {
            low: 0.0,
            high: 10.0,
        };
        // Phi(0) = 1/2: the median.
        assert!((to_physical(&uni, 0.0) - 5.0).abs() < 1e-12);
        // Phi(-1.959963984540054) = 0.025.
        assert!((to_physical(&uni, -1.959_963_984_540_054) - 0.25).abs() < 1e-9);
        assert!((to_physical(&uni, 1.959_963_984_540_054) - 9.75).abs() < 1e-9);
        // Far in the tails the value stays inside the support.
        assert!(to_physical(&uni, 40.0) < 10.0 && to_physical(&uni, -40.0) >= 0.0);
    }

    #[test]
    fn draws_have_the_standard_normal_moments() {
        let mut s = crate::rng::xoshiro(7);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| standard_normal(&mut s)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        // 5 standard errors: 5 / sqrt(n) for the mean, 5 sqrt(2 / n) for the variance.
        assert!(mean.abs() < 5.0 / (n as f64).sqrt(), "mean {mean}");
        assert!(
            (var - 1.0).abs() < 5.0 * (2.0 / n as f64).sqrt(),
            "var {var}"
        );
    }
}

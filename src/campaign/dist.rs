//! Distributions of dispersed inputs, each sampled by its inverse CDF from one uniform number,
//! so the same code serves the random, Latin-hypercube and Sobol samplers (a quasi-random design
//! is a design in the unit cube; the inverse CDF carries it to the input's distribution).

use serde::Deserialize;

use crate::campaign::normal::{
    interval_mass, normal_pdf, normal_quantile, truncated_standard_quantile,
};
use crate::campaign::unit_cube::{MAX_DESIGN_RUNS, U_MIN};
use crate::error::InputError;

/// A `linspace` axis up to this long has every value probed on the model builder.
pub const LINSPACE_PROBE_ALL: u64 = 4096;

/// The distribution of one dispersed input (`dist = "..."` in `[dispersion]`).
#[derive(Deserialize, Clone, Debug, PartialEq)]
#[serde(tag = "dist", rename_all = "snake_case", deny_unknown_fields)]
pub enum Distribution {
    /// A constant (an override of the base scenario recorded with the inputs).
    Fixed { value: f64 },
    /// Uniform on [low, high).
    Uniform { low: f64, high: f64 },
    /// Normal with `mean` and standard deviation `sigma`.
    Normal { mean: f64, sigma: f64 },
    /// A normal restricted to [low, high] (either bound may be absent), by inverse CDF.
    TruncatedNormal {
        mean: f64,
        sigma: f64,
        low: Option<f64>,
        high: Option<f64>,
    },
    /// exp(N(mu, sigma)): `mu` and `sigma` of the logarithm (median e^mu).
    Lognormal { mu: f64, sigma: f64 },
    /// Triangular on [low, high] with its peak at `mode`.
    Triangular { low: f64, mode: f64, high: f64 },
    /// One of `values`, with `weights` (default: equal), normalised by their sum.
    Choice {
        values: Vec<f64>,
        weights: Option<Vec<f64>>,
    },
    /// `num` equally spaced values from `start` to `stop` inclusive (the `grid` sampler's axes).
    Linspace { start: f64, stop: f64, num: u64 },
}

/// How a probe value relates to the distribution (for messages).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ProbeKind {
    /// A value the distribution produces (a support end, a choice value, the constant).
    Attained,
    /// A stand-in for an unbounded side.
    Unbounded,
}

/// The value probed for an unbounded side: far beyond any physical parameter, still finite.
pub const UNBOUNDED_PROBE: f64 = 1.0e30;

impl Distribution {
    pub fn name(&self) -> &'static str {
        match self {
            Distribution::Fixed { .. } => "fixed",
            Distribution::Uniform { .. } => "uniform",
            Distribution::Normal { .. } => "normal",
            Distribution::TruncatedNormal { .. } => "truncated_normal",
            Distribution::Lognormal { .. } => "lognormal",
            Distribution::Triangular { .. } => "triangular",
            Distribution::Choice { .. } => "choice",
            Distribution::Linspace { .. } => "linspace",
        }
    }

    /// A one-line rendering with its parameters, for messages and metadata.
    pub fn describe(&self) -> String {
        fn opt(x: &Option<f64>) -> String {
            x.map_or("none".to_string(), |v| v.to_string())
        }
        match self {
            Distribution::Fixed { value } => format!("fixed(value = {value})"),
            Distribution::Uniform { low, high } => format!("uniform(low = {low}, high = {high})"),
            Distribution::Normal { mean, sigma } => {
                format!("normal(mean = {mean}, sigma = {sigma})")
            }
            Distribution::TruncatedNormal {
                mean,
                sigma,
                low,
                high,
            } => format!(
                "truncated_normal(mean = {mean}, sigma = {sigma}, low = {}, high = {})",
                opt(low),
                opt(high)
            ),
            Distribution::Lognormal { mu, sigma } => {
                format!("lognormal(mu = {mu}, sigma = {sigma})")
            }
            Distribution::Triangular { low, mode, high } => {
                format!("triangular(low = {low}, mode = {mode}, high = {high})")
            }
            Distribution::Choice { values, weights } => match weights {
                Some(w) => format!("choice(values = {values:?}, weights = {w:?})"),
                None => format!("choice(values = {values:?})"),
            },
            Distribution::Linspace { start, stop, num } => {
                format!("linspace(start = {start}, stop = {stop}, num = {num})")
            }
        }
    }

    /// Check the parameters on their own. `path` names the entry in messages.
    pub fn validate(&self, path: &str) -> Result<(), InputError> {
        let shown = self.describe();
        let bad = |rule: &str| Err(InputError::new(path, &shown, rule));
        let finite = |xs: &[f64]| xs.iter().all(|x| x.is_finite());
        match self {
            Distribution::Fixed { value } => {
                if !value.is_finite() {
                    return bad("value must be a finite number");
                }
            }
            Distribution::Uniform { low, high } => {
                if !finite(&[*low, *high]) {
                    return bad("low and high must be finite numbers");
                }
                if low >= high {
                    return bad("low must be < high");
                }
            }
            Distribution::Normal { mean, sigma } | Distribution::Lognormal { mu: mean, sigma } => {
                if !finite(&[*mean, *sigma]) {
                    return bad("parameters must be finite numbers");
                }
                if *sigma < 0.0 {
                    return bad("sigma must be >= 0");
                }
                if let Distribution::Lognormal { .. } = self {
                    // Its extreme quantiles (u clamped to [2^-53, 1 - 2^-53]) must stay normal,
                    // positive, finite numbers: exp underflows to 0, outside the support.
                    let (lo, hi) = (self.quantile(0.0), self.quantile(1.0));
                    if !(lo >= f64::MIN_POSITIVE && hi.is_finite()) {
                        return bad(&format!(
                            "its extreme quantiles exp(mu -+ 8.2 sigma) = {lo:e} and {hi:e} must \
                             be positive, normal and finite (|mu| + 8.2 sigma below about 708)"
                        ));
                    }
                }
            }
            Distribution::TruncatedNormal {
                mean,
                sigma,
                low,
                high,
            } => {
                let bounds: Vec<f64> = low.iter().chain(high.iter()).copied().collect();
                if !finite(&[*mean, *sigma]) || !finite(&bounds) {
                    return bad("parameters must be finite numbers");
                }
                if *sigma <= 0.0 {
                    return bad("sigma must be > 0 (use fixed for a constant)");
                }
                if low.is_none() && high.is_none() {
                    return bad("give low, high or both (without bounds it is a normal)");
                }
                if let (Some(l), Some(h)) = (low, high) {
                    if l >= h {
                        return bad("low must be < high");
                    }
                }
                let a = low.map_or(f64::NEG_INFINITY, |l| (l - mean) / sigma);
                let b = high.map_or(f64::INFINITY, |h| (h - mean) / sigma);
                let mass = interval_mass(a, b);
                if mass.is_nan() || mass <= 0.0 {
                    return bad("the interval [low, high] holds no probability mass of the normal");
                }
            }
            Distribution::Triangular { low, mode, high } => {
                if !finite(&[*low, *mode, *high]) {
                    return bad("parameters must be finite numbers");
                }
                if low >= high {
                    return bad("low must be < high");
                }
                if mode < low || mode > high {
                    return bad("mode must lie in [low, high]");
                }
            }
            Distribution::Choice { values, weights } => {
                if values.is_empty() {
                    return bad("values must not be empty");
                }
                if !finite(values) {
                    return bad("values must be finite numbers");
                }
                if let Some(w) = weights {
                    if w.len() != values.len() {
                        return bad("weights must have one entry per value");
                    }
                    if !finite(w) || w.iter().any(|x| *x < 0.0) {
                        return bad("weights must be finite and >= 0");
                    }
                    let sum: f64 = w.iter().sum();
                    if !(sum > 0.0 && sum.is_finite()) {
                        return bad("weights must sum to a positive finite number");
                    }
                }
            }
            Distribution::Linspace { start, stop, num } => {
                if !finite(&[*start, *stop]) {
                    return bad("start and stop must be finite numbers");
                }
                if *num == 0 {
                    return bad("num must be >= 1");
                }
                if *num > MAX_DESIGN_RUNS {
                    return Err(InputError::new(
                        path,
                        &shown,
                        format!(
                            "num must be <= {} (the most runs of a campaign)",
                            MAX_DESIGN_RUNS
                        ),
                    ));
                }
                if *num >= 2 && start >= stop {
                    return bad("start must be < stop");
                }
            }
        }
        Ok(())
    }

    /// Values to try on the model builder before any run: every support end, every value of a
    /// discrete distribution, and a huge value for each unbounded side.
    pub fn probes(&self) -> Vec<(f64, ProbeKind)> {
        use ProbeKind::{Attained, Unbounded};
        match self {
            Distribution::Fixed { value } => vec![(*value, Attained)],
            Distribution::Uniform { low, high } | Distribution::Triangular { low, high, .. } => {
                vec![(*low, Attained), (*high, Attained)]
            }
            Distribution::Normal { mean, sigma } => {
                if *sigma == 0.0 {
                    vec![(*mean, Attained)]
                } else {
                    vec![(-UNBOUNDED_PROBE, Unbounded), (UNBOUNDED_PROBE, Unbounded)]
                }
            }
            Distribution::TruncatedNormal { low, high, .. } => vec![
                low.map_or((-UNBOUNDED_PROBE, Unbounded), |l| (l, Attained)),
                high.map_or((UNBOUNDED_PROBE, Unbounded), |h| (h, Attained)),
            ],
            Distribution::Lognormal { mu, sigma } => {
                if *sigma == 0.0 {
                    vec![(mu.exp(), Attained)]
                } else {
                    // Positive values arbitrarily close to zero, and unbounded above.
                    vec![(f64::MIN_POSITIVE, Unbounded), (UNBOUNDED_PROBE, Unbounded)]
                }
            }
            Distribution::Choice { values, .. } => values.iter().map(|v| (*v, Attained)).collect(),
            // Every value of a short axis; the ends and their neighbours of a long one (the
            // model's rules are intervals, and probing is one build per value).
            Distribution::Linspace { num, .. } => {
                let n = *num;
                let ids: Vec<u64> = if n <= LINSPACE_PROBE_ALL {
                    (0..n).collect()
                } else {
                    vec![0, 1, n - 2, n - 1]
                };
                ids.into_iter()
                    .map(|i| (self.grid_value(i), Attained))
                    .collect()
            }
        }
    }

    /// Number of values of a grid dimension (`linspace`, `choice`, `fixed`; 0 otherwise),
    /// without building the axis.
    pub fn grid_len(&self) -> u64 {
        match self {
            Distribution::Linspace { num, .. } => *num,
            Distribution::Choice { values, .. } => values.len() as u64,
            Distribution::Fixed { .. } => 1,
            _ => 0,
        }
    }

    /// The `i`-th value of a grid dimension (`i < grid_len()`), as [`Self::grid_values`] has it.
    pub fn grid_value(&self, i: u64) -> f64 {
        match self {
            Distribution::Linspace { start, stop, num } => {
                if *num == 1 {
                    *start
                } else if i + 1 == *num {
                    *stop // exactly the given end, not start + (n-1) step
                } else {
                    start + i as f64 * ((stop - start) / (*num - 1) as f64)
                }
            }
            Distribution::Choice { values, .. } => values[i as usize],
            Distribution::Fixed { value } => *value,
            _ => f64::NAN,
        }
    }

    /// The axis values of a grid dimension (`linspace`, `choice`, `fixed`).
    pub fn grid_values(&self) -> Vec<f64> {
        (0..self.grid_len()).map(|i| self.grid_value(i)).collect()
    }

    /// The value at cumulative probability `u` (the inverse CDF). `u` is clamped into
    /// [2^-53, 1 - 2^-53] so that an unbounded side yields a finite extreme quantile.
    pub fn quantile(&self, u: f64) -> f64 {
        let u = u.clamp(U_MIN, 1.0 - U_MIN);
        match self {
            Distribution::Fixed { value } => *value,
            Distribution::Uniform { low, high } => (low + u * (high - low)).min(high.next_down()),
            Distribution::Normal { mean, sigma } => mean + sigma * normal_quantile(u),
            Distribution::TruncatedNormal {
                mean,
                sigma,
                low,
                high,
            } => {
                let a = low.map_or(f64::NEG_INFINITY, |l| (l - mean) / sigma);
                let b = high.map_or(f64::INFINITY, |h| (h - mean) / sigma);
                let x = mean + sigma * truncated_standard_quantile(a, b, u);
                // Only rounding can leave the interval (by an ulp); this is not clipping.
                x.clamp(
                    low.unwrap_or(f64::NEG_INFINITY),
                    high.unwrap_or(f64::INFINITY),
                )
            }
            Distribution::Lognormal { mu, sigma } => (mu + sigma * normal_quantile(u)).exp(),
            Distribution::Triangular { low, mode, high } => {
                let w = high - low;
                let fc = (mode - low) / w;
                if u < fc {
                    low + (u * w * (mode - low)).sqrt()
                } else {
                    high - ((1.0 - u) * w * (high - mode)).sqrt()
                }
            }
            Distribution::Choice { values, weights } => {
                let i = match weights {
                    None => ((u * values.len() as f64) as usize).min(values.len() - 1),
                    Some(w) => {
                        let total: f64 = w.iter().sum();
                        let target = u * total;
                        let mut acc = 0.0;
                        let mut pick = values.len() - 1;
                        for (i, wi) in w.iter().enumerate() {
                            acc += wi;
                            if target < acc && *wi > 0.0 {
                                pick = i;
                                break;
                            }
                        }
                        // A zero weight at the end must never be picked by rounding.
                        while w[pick] == 0.0 && pick > 0 {
                            pick -= 1;
                        }
                        pick
                    }
                };
                values[i]
            }
            // Not a random distribution: the grid sampler indexes its values instead.
            Distribution::Linspace { .. } => f64::NAN,
        }
    }

    /// Mean and variance (for tests and docs); `None` where not defined (linspace).
    pub fn moments(&self) -> Option<(f64, f64)> {
        Some(match self {
            Distribution::Fixed { value } => (*value, 0.0),
            Distribution::Uniform { low, high } => {
                ((low + high) / 2.0, (high - low).powi(2) / 12.0)
            }
            Distribution::Normal { mean, sigma } => (*mean, sigma * sigma),
            Distribution::TruncatedNormal {
                mean,
                sigma,
                low,
                high,
            } => {
                let a = low.map_or(f64::NEG_INFINITY, |l| (l - mean) / sigma);
                let b = high.map_or(f64::INFINITY, |h| (h - mean) / sigma);
                let z = interval_mass(a, b);
                let pa = normal_pdf(a);
                let pb = normal_pdf(b);
                let apa = if a.is_finite() { a * pa } else { 0.0 };
                let bpb = if b.is_finite() { b * pb } else { 0.0 };
                let m = (pa - pb) / z;
                (
                    mean + sigma * m,
                    sigma * sigma * (1.0 + (apa - bpb) / z - m * m),
                )
            }
            Distribution::Lognormal { mu, sigma } => {
                let s2 = sigma * sigma;
                (
                    (mu + s2 / 2.0).exp(),
                    (s2.exp() - 1.0) * (2.0 * mu + s2).exp(),
                )
            }
            Distribution::Triangular { low, mode, high } => {
                let (a, c, b) = (*low, *mode, *high);
                (
                    (a + b + c) / 3.0,
                    (a * a + b * b + c * c - a * b - a * c - b * c) / 18.0,
                )
            }
            Distribution::Choice { values, weights } => {
                let w: Vec<f64> = weights.clone().unwrap_or_else(|| vec![1.0; values.len()]);
                let total: f64 = w.iter().sum();
                let m: f64 = values.iter().zip(&w).map(|(v, w)| v * w).sum::<f64>() / total;
                let v: f64 = values
                    .iter()
                    .zip(&w)
                    .map(|(x, w)| w * (x - m).powi(2))
                    .sum::<f64>()
                    / total;
                (m, v)
            }
            Distribution::Linspace { .. } => return None,
        })
    }

    /// The support [lo, hi] (infinite where unbounded).
    pub fn support(&self) -> (f64, f64) {
        match self {
            Distribution::Fixed { value } => (*value, *value),
            Distribution::Uniform { low, high } | Distribution::Triangular { low, high, .. } => {
                (*low, *high)
            }
            Distribution::Normal { sigma, mean } if *sigma == 0.0 => (*mean, *mean),
            Distribution::Normal { .. } => (f64::NEG_INFINITY, f64::INFINITY),
            Distribution::TruncatedNormal { low, high, .. } => (
                low.unwrap_or(f64::NEG_INFINITY),
                high.unwrap_or(f64::INFINITY),
            ),
            Distribution::Lognormal { .. } => (0.0, f64::INFINITY),
            Distribution::Choice { values, .. } => (
                values.iter().copied().fold(f64::INFINITY, f64::min),
                values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            ),
            Distribution::Linspace { start, stop, .. } => (*start, *stop),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_rules() {
        let bad = [
            Distribution::Uniform {
                low: 1.0,
                high: 1.0,
            },
            Distribution::Normal {
                mean: 0.0,
                sigma: -1.0,
            },
            Distribution::Choice {
                values: vec![1.0, 2.0],
                weights: Some(vec![0.0, 0.0]),
            },
            Distribution::Choice {
                values: vec![1.0, 2.0],
                weights: Some(vec![1.0]),
            },
            Distribution::Choice {
                values: vec![1.0, 2.0],
                weights: Some(vec![1.0, -0.5]),
            },
            Distribution::TruncatedNormal {
                mean: 0.0,
                sigma: 1.0,
                low: None,
                high: None,
            },
            Distribution::TruncatedNormal {
                mean: 0.0,
                sigma: 1.0,
                low: Some(2.0),
                high: Some(1.0),
            },
            Distribution::TruncatedNormal {
                mean: 0.0,
                sigma: 1.0,
                low: Some(50.0),
                high: Some(60.0),
            },
            Distribution::Triangular {
                low: 0.0,
                mode: 2.0,
                high: 1.0,
            },
            Distribution::Linspace {
                start: 1.0,
                stop: 1.0,
                num: 3,
            },
            Distribution::Linspace {
                start: 0.0,
                stop: 1.0,
                num: 0,
            },
            Distribution::Fixed { value: f64::NAN },
        ];
        for d in bad {
            let e = d.validate("x").unwrap_err();
            assert_eq!(e.path, "x");
            assert!(!e.rule.is_empty() && e.value.contains(d.name()), "{e}");
        }
    }

    #[test]
    fn linspace_ends_exactly() {
        let d = Distribution::Linspace {
            start: 0.1,
            stop: 4.0,
            num: 40,
        };
        let v = d.grid_values();
        assert_eq!(v.len(), 40);
        assert_eq!(v[0], 0.1);
        assert_eq!(v[39], 4.0);
        assert!((v[1] - 0.2).abs() < 1e-15);
    }

    #[test]
    fn choice_never_picks_zero_weight() {
        let d = Distribution::Choice {
            values: vec![1.0, 2.0, 3.0],
            weights: Some(vec![1.0, 1.0, 0.0]),
        };
        for u in [0.0, 0.3, 0.5, 0.6, 0.999_999, 1.0] {
            assert_ne!(d.quantile(u), 3.0, "u {u}");
        }
        assert_eq!(d.quantile(0.25), 1.0);
        assert_eq!(d.quantile(0.75), 2.0);
    }
}

//! End-of-campaign statistics in memory bounded independently of the number of runs: status
//! counts, proportions with 95% Wilson intervals, and percentiles from a relative-error quantile
//! sketch (DDSketch, Masson et al. 2019): every reported percentile is within `SKETCH_ALPHA`
//! (relative) of the exact order statistic. Exact percentiles: query the Parquet parts.

use std::collections::BTreeMap;

/// Two-sided 95% normal quantile, z(0.975).
pub const Z95: f64 = 1.959_963_984_540_054;

/// Wilson score interval for `x` successes in `n` trials at normal quantile `z`:
/// centre (p + z^2/2n) / (1 + z^2/n), half-width z / (1 + z^2/n) sqrt(p(1-p)/n + z^2/4n^2).
/// `None` for n = 0.
pub fn wilson(x: u64, n: u64, z: f64) -> Option<(f64, f64)> {
    if n == 0 {
        return None;
    }
    let n_f = n as f64;
    let p = x as f64 / n_f;
    let z2 = z * z;
    let denom = 1.0 + z2 / n_f;
    let centre = (p + z2 / (2.0 * n_f)) / denom;
    let half = z / denom * (p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f)).sqrt();
    Some(((centre - half).max(0.0), (centre + half).min(1.0)))
}

/// Relative accuracy of the sketch's quantiles.
pub const SKETCH_ALPHA: f64 = 1.0e-3;

/// A DDSketch: logarithmic buckets of ratio gamma = (1 + a) / (1 - a); a bucket's estimate
/// 2 gamma^i / (gamma + 1) is within a (relative) of every value in it. Sparse maps keep only
/// occupied buckets, so the size depends on the value range, not on the count.
#[derive(Clone, Debug, Default)]
pub struct Sketch {
    pos: BTreeMap<i32, u64>,
    neg: BTreeMap<i32, u64>,
    zeros: u64,
    count: u64,
    min: f64,
    max: f64,
}

fn ln_gamma() -> f64 {
    ((1.0 + SKETCH_ALPHA) / (1.0 - SKETCH_ALPHA)).ln()
}

/// Magnitudes below this count as zero.
const ZERO_BELOW: f64 = 1.0e-300;

impl Sketch {
    pub fn new() -> Sketch {
        Sketch {
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            ..Default::default()
        }
    }

    pub fn count(&self) -> u64 {
        self.count
    }

    /// Add a value (non-finite values are ignored).
    pub fn add(&mut self, x: f64) {
        if !x.is_finite() {
            return;
        }
        self.count += 1;
        self.min = self.min.min(x);
        self.max = self.max.max(x);
        let a = x.abs();
        if a < ZERO_BELOW {
            self.zeros += 1;
            return;
        }
        let i = (a.ln() / ln_gamma()).ceil() as i32;
        let map = if x > 0.0 {
            &mut self.pos
        } else {
            &mut self.neg
        };
        *map.entry(i).or_insert(0) += 1;
    }

    fn estimate(i: i32) -> f64 {
        let g = ln_gamma();
        2.0 * (i as f64 * g).exp() / (g.exp() + 1.0)
    }

    /// The q-quantile: the order statistic of 0-based rank floor(q (n - 1)), to within
    /// `SKETCH_ALPHA` relative; the exact minimum and maximum at q = 0 and 1.
    pub fn quantile(&self, q: f64) -> Option<f64> {
        if self.count == 0 {
            return None;
        }
        if q <= 0.0 {
            return Some(self.min);
        }
        if q >= 1.0 {
            return Some(self.max);
        }
        let rank = (q * (self.count - 1) as f64).floor() as u64;
        let mut seen = 0u64;
        for (i, c) in self.neg.iter().rev() {
            seen += c;
            if seen > rank {
                return Some((-Sketch::estimate(*i)).clamp(self.min, self.max));
            }
        }
        seen += self.zeros;
        if seen > rank {
            return Some(0.0);
        }
        for (i, c) in &self.pos {
            seen += c;
            if seen > rank {
                return Some(Sketch::estimate(*i).clamp(self.min, self.max));
            }
        }
        Some(self.max)
    }
}

/// A proportion: `hits` out of `known` runs where the quantity is defined.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Proportion {
    pub hits: u64,
    pub known: u64,
}

impl Proportion {
    pub fn add(&mut self, v: Option<bool>) {
        if let Some(b) = v {
            self.known += 1;
            self.hits += b as u64;
        }
    }

    pub fn render(&self) -> String {
        match wilson(self.hits, self.known, Z95) {
            None => "n/a (no run defines it)".to_string(),
            Some((lo, hi)) => format!(
                "{:.4} ({} of {}), 95% Wilson interval [{:.4}, {:.4}]",
                self.hits as f64 / self.known as f64,
                self.hits,
                self.known,
                lo,
                hi
            ),
        }
    }
}

/// The metrics whose percentiles the end-of-campaign summary prints.
pub const MAIN_METRICS: &[&str] = &[
    "departure_time_s",
    "exit_velocity_mps",
    "max_pitch_deg",
    "danger_clearance_m",
    "line_stretch_time_s",
    "peak_line_tension_n",
    "tension_margin",
    "peak_line_overload_g",
    "line_sail_index",
];

/// Percentiles printed for each main metric.
pub const PERCENTILES: &[f64] = &[0.01, 0.05, 0.5, 0.95, 0.99];

/// Statistics of a set of rows.
#[derive(Clone, Debug)]
pub struct CampaignStats {
    pub rows: u64,
    pub status_counts: BTreeMap<String, u64>,
    pub metrics: Vec<(&'static str, Sketch)>,
    pub line_sail: Proportion,
    /// danger_clearance_m < 0.
    pub danger_strike: Proportion,
}

impl Default for CampaignStats {
    fn default() -> Self {
        CampaignStats {
            rows: 0,
            status_counts: BTreeMap::new(),
            metrics: MAIN_METRICS.iter().map(|m| (*m, Sketch::new())).collect(),
            line_sail: Proportion::default(),
            danger_strike: Proportion::default(),
        }
    }
}

impl CampaignStats {
    pub fn render(&self, title: &str) -> String {
        let mut s = format!("{title}\nruns: {}\n", self.rows);
        s.push_str("status:");
        for (k, v) in &self.status_counts {
            s.push_str(&format!(" {k} {v},"));
        }
        if s.ends_with(',') {
            s.pop();
        }
        s.push('\n');
        s.push_str(&format!(
            "line-sail probability: {}\n",
            self.line_sail.render()
        ));
        s.push_str(&format!(
            "danger-point strike probability (danger_clearance_m < 0): {}\n",
            self.danger_strike.render()
        ));
        s.push_str(&format!(
            "percentiles (within {} relative; exact values: query the parts):\n",
            SKETCH_ALPHA
        ));
        s.push_str(&format!("  {:<24} {:>7}", "metric", "n"));
        for p in PERCENTILES {
            s.push_str(&format!(" {:>12}", format!("p{}", p * 100.0)));
        }
        s.push('\n');
        for (name, sk) in &self.metrics {
            s.push_str(&format!("  {:<24} {:>7}", name, sk.count()));
            for p in PERCENTILES {
                let v = sk
                    .quantile(*p)
                    .map_or("-".to_string(), |x| format!("{x:.5}"));
                s.push_str(&format!(" {v:>12}"));
            }
            s.push('\n');
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand computation for 5 of 100, z = 1.959964 (z^2 = 3.841459):
    /// denominator 1 + 0.0384146 = 1.0384146; centre (0.05 + 0.0192073) / 1.0384146 = 0.0666482;
    /// root sqrt(0.05 * 0.95 / 100 + 3.841459 / 40000) = sqrt(0.000571036) = 0.0238963;
    /// half-width 1.959964 / 1.0384146 * 0.0238963 = 0.0451039; interval [0.021544, 0.111752].
    #[test]
    fn wilson_hand_computed() {
        let (lo, hi) = wilson(5, 100, Z95).unwrap();
        assert!((lo - 0.021_544).abs() < 2e-6, "{lo}");
        assert!((hi - 0.111_752).abs() < 2e-6, "{hi}");
        // Edge cases: 0 of n is [0, z^2/(n+z^2)]; n = 0 is undefined.
        let (lo0, hi0) = wilson(0, 10, Z95).unwrap();
        assert_eq!(lo0, 0.0);
        assert!((hi0 - Z95 * Z95 / (10.0 + Z95 * Z95)).abs() < 1e-12);
        assert!(wilson(0, 0, Z95).is_none());
    }

    #[test]
    fn sketch_quantiles_within_alpha_of_exact() {
        // Values of mixed sign spanning decades, plus zeros.
        let mut st = 12345u64;
        let mut xs: Vec<f64> = (0..5000)
            .map(|i| {
                let u = crate::rng::unit_f64(crate::rng::splitmix64(&mut st));
                if i % 50 == 0 {
                    0.0
                } else {
                    (u - 0.3) * 10f64.powf(6.0 * u - 2.0)
                }
            })
            .collect();
        let mut sk = Sketch::new();
        for x in &xs {
            sk.add(*x);
        }
        xs.sort_by(|a, b| a.partial_cmp(b).unwrap());
        for q in [0.0, 0.01, 0.1, 0.25, 0.5, 0.75, 0.9, 0.99, 1.0] {
            let exact = xs[(q * (xs.len() - 1) as f64).floor() as usize];
            let est = sk.quantile(q).unwrap();
            // SKETCH_ALPHA plus rounding of the bucket index (a few ulps).
            assert!(
                (est - exact).abs() <= SKETCH_ALPHA * exact.abs() * (1.0 + 1e-9),
                "q {q}: {est} vs {exact}"
            );
        }
        assert_eq!(Sketch::new().quantile(0.5), None);
    }
}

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
    // At x = 0 (x = n) the low (high) end is 0 (1) exactly; the formula leaves rounding there.
    let lo = if x == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if x == n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    Some((lo, hi))
}

/// Exact (Clopper-Pearson) two-sided interval for `x` successes in `n` trials at confidence
/// `conf`: the alpha/2 quantile of Beta(x, n - x + 1) and the 1 - alpha/2 quantile of
/// Beta(x + 1, n - x), with 0 at x = 0 and 1 at x = n. `None` for n = 0.
pub fn clopper_pearson(x: u64, n: u64, conf: f64) -> Option<(f64, f64)> {
    use statrs::distribution::{Beta, ContinuousCDF};
    if n == 0 || x > n {
        return None;
    }
    let alpha = 1.0 - conf;
    let (xf, nf) = (x as f64, n as f64);
    let lo = if x == 0 {
        0.0
    } else {
        Beta::new(xf, nf - xf + 1.0)
            .expect("positive shapes")
            .inverse_cdf(alpha / 2.0)
    };
    let hi = if x == n {
        1.0
    } else {
        Beta::new(xf + 1.0, nf - xf)
            .expect("positive shapes")
            .inverse_cdf(1.0 - alpha / 2.0)
    };
    Some((lo, hi))
}

/// One-sided upper confidence bound at `conf` for an event seen in none of `n` runs (the
/// exact Clopper-Pearson bound): 1 - (1 - conf)^(1/n). About 3/n at 95 % (the rule of three).
pub fn zero_event_upper_bound(n: u64, conf: f64) -> Option<f64> {
    (n > 0).then(|| -((1.0 - conf).ln() / n as f64).exp_m1())
}

/// Runs without a single event that demonstrate a probability below `p` at confidence `conf`:
/// the smallest n with (1 - p)^n <= 1 - conf, n = ceil(ln(1 - conf) / ln(1 - p)).
pub fn zero_failure_runs(p: f64, conf: f64) -> u64 {
    ((1.0 - conf).ln() / (-p).ln_1p()).ceil() as u64
}

/// Confidence of the intervals the summaries print.
pub const CONFIDENCE: f64 = 0.95;

/// Probabilities whose zero-failure demonstration the summary prints for events never seen.
pub const DEMONSTRATE_P: &[f64] = &[1e-2, 1e-3, 1e-4];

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

    /// The estimate hits / known (None when no run defines it).
    pub fn estimate(&self) -> Option<f64> {
        (self.known > 0).then(|| self.hits as f64 / self.known as f64)
    }

    pub fn render(&self) -> String {
        let (Some((wl, wh)), Some((cl, ch))) = (
            wilson(self.hits, self.known, Z95),
            clopper_pearson(self.hits, self.known, CONFIDENCE),
        ) else {
            return "n/a (no run defines it)".to_string();
        };
        let mut s = format!(
            "{:.4} ({} of {}); 95% Wilson [{:.4}, {:.4}], Clopper-Pearson [{:.4}, {:.4}]",
            self.hits as f64 / self.known as f64,
            self.hits,
            self.known,
            wl,
            wh,
            cl,
            ch
        );
        if self.hits == 0 {
            let ub = zero_event_upper_bound(self.known, CONFIDENCE).expect("known > 0");
            s.push_str(&format!(
                "\n    never seen: one-sided 95% upper bound {}; a zero-failure demonstration at 95% needs {}",
                sig(ub),
                DEMONSTRATE_P
                    .iter()
                    .map(|p| format!("{} runs for p <= {p:e}", zero_failure_runs(*p, CONFIDENCE)))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        s
    }

    /// Machine-readable form: counts, estimate, both intervals, and for an event never seen the
    /// one-sided upper bound and the zero-failure run counts.
    pub fn to_json(&self) -> serde_json::Value {
        let pair = |v: Option<(f64, f64)>| v.map(|(a, b)| serde_json::json!([a, b]));
        let mut j = serde_json::json!({
            "hits": self.hits,
            "known": self.known,
            "estimate": self.estimate(),
            "confidence": CONFIDENCE,
            "wilson": pair(wilson(self.hits, self.known, Z95)),
            "clopper_pearson": pair(clopper_pearson(self.hits, self.known, CONFIDENCE)),
        });
        if self.hits == 0 && self.known > 0 {
            j["upper_bound_one_sided"] =
                serde_json::json!(zero_event_upper_bound(self.known, CONFIDENCE));
            j["zero_failure_runs"] = DEMONSTRATE_P
                .iter()
                .map(|p| serde_json::json!({"p": p, "runs": zero_failure_runs(*p, CONFIDENCE)}))
                .collect();
        }
        j
    }
}

/// Four significant digits.
fn sig(x: f64) -> String {
    if x == 0.0 || (1e-3..1e4).contains(&x.abs()) {
        let d = if x == 0.0 {
            4
        } else {
            (3 - x.abs().log10().floor() as i32).max(0) as usize
        };
        format!("{x:.d$}")
    } else {
        format!("{x:.3e}")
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
    /// Rows by status name (`RunStatus::as_str`; a dry run's: accepted, refused).
    pub status_counts: BTreeMap<String, u64>,
    pub metrics: Vec<(&'static str, Sketch)>,
    pub line_sail: Proportion,
    /// danger_clearance_m < 0.
    pub danger_strike: Proportion,
    /// The campaign's events: (column `event_<name>`, proportion), in column order.
    pub events: Vec<(String, Proportion)>,
}

impl Default for CampaignStats {
    fn default() -> Self {
        CampaignStats {
            rows: 0,
            status_counts: BTreeMap::new(),
            metrics: MAIN_METRICS.iter().map(|m| (*m, Sketch::new())).collect(),
            line_sail: Proportion::default(),
            danger_strike: Proportion::default(),
            events: Vec::new(),
        }
    }
}

impl CampaignStats {
    /// The proportion of event column `column`, added if new.
    pub fn event_mut(&mut self, column: &str) -> &mut Proportion {
        let i = match self.events.iter().position(|(c, _)| c == column) {
            Some(i) => i,
            None => {
                self.events
                    .push((column.to_string(), Proportion::default()));
                self.events.len() - 1
            }
        };
        &mut self.events[i].1
    }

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
        for (column, p) in &self.events {
            s.push_str(&format!("event {column}: {}\n", p.render()));
        }
        s.push_str(&format!(
            "percentiles (approximate: within {} relative; exact ones: airdrop status DIR --json):\n",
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

/// The q-quantile of sorted values as the order statistic of 0-based rank floor(q (n - 1)) (the
/// sketch's definition, numpy's and polars' `lower` interpolation), exact.
pub fn exact_quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let rank = (q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64).floor() as usize;
    Some(sorted[rank])
}

/// Every finite value of each double summary field, for exact percentiles (memory: one double
/// per row and field; `airdrop status` reads every cell anyway).
#[derive(Clone, Debug, Default)]
pub struct ExactValues {
    /// (field, values) in `SUMMARY_FIELDS` order.
    pub fields: Vec<(&'static str, Vec<f64>)>,
}

impl ExactValues {
    pub fn new() -> ExactValues {
        ExactValues {
            fields: crate::summary::SUMMARY_FIELDS
                .iter()
                .filter(|f| f.kind == crate::summary::FieldKind::F64)
                .map(|f| (f.name, Vec::new()))
                .collect(),
        }
    }

    /// The slot of a column, if it is a double summary field.
    pub fn slot(&self, column: &str) -> Option<usize> {
        self.fields.iter().position(|(n, _)| *n == column)
    }

    pub fn add(&mut self, slot: usize, x: f64) {
        if x.is_finite() {
            self.fields[slot].1.push(x);
        }
    }

    /// `{"definition", "q", "fields": {name: {"n", "min", "max", "mean", "values"}}}` with the
    /// values at `PERCENTILES` (null where no run defines the field).
    pub fn to_json(&self) -> serde_json::Value {
        let mut fields = serde_json::Map::new();
        for (name, v) in &self.fields {
            let mut sorted = v.clone();
            sorted.sort_by(f64::total_cmp);
            let mean =
                (!sorted.is_empty()).then(|| sorted.iter().sum::<f64>() / sorted.len() as f64);
            fields.insert(
                name.to_string(),
                serde_json::json!({
                    "n": sorted.len(),
                    "min": sorted.first(),
                    "max": sorted.last(),
                    "mean": mean,
                    "values": PERCENTILES.iter().map(|q| exact_quantile(&sorted, *q)).collect::<Vec<_>>(),
                }),
            );
        }
        serde_json::json!({
            "definition": "exact: the order statistic of 0-based rank floor(q (n - 1)) over the runs that define the field",
            "q": PERCENTILES,
            "fields": fields,
        })
    }
}

impl CampaignStats {
    /// The summary as one JSON object: rows, counts by status, the built-in proportions and
    /// every event with both intervals, and the exact percentiles of `exact`.
    pub fn to_json(&self, exact: &ExactValues) -> serde_json::Value {
        let events: serde_json::Map<String, serde_json::Value> = self
            .events
            .iter()
            .map(|(c, p)| (c.clone(), p.to_json()))
            .collect();
        serde_json::json!({
            "rows": self.rows,
            "status_counts": self.status_counts,
            "line_sail": self.line_sail.to_json(),
            "danger_strike": self.danger_strike.to_json(),
            "events": events,
            "percentiles": exact.to_json(),
        })
    }
}

#[cfg(test)]
// Reference values keep the 17 digits mpmath printed.
#[allow(clippy::excessive_precision)]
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

    /// Reference values for 95 % intervals: Clopper-Pearson from a 40-digit bisection of the
    /// regularized incomplete beta function (mpmath 1.3, `scripts/interval_reference.py`;
    /// scipy 1.17 `beta.ppf` agrees to 1e-16), Wilson from scipy's
    /// `binomtest(k, n).proportion_ci(0.95, "wilson")`.
    /// (k, n, Wilson low, Wilson high, Clopper-Pearson low, Clopper-Pearson high)
    const REFERENCE: &[(u64, u64, f64, f64, f64, f64)] = &[
        (
            0,
            10,
            0.0,
            0.277_532_799_862_889_26,
            0.0,
            0.308_497_107_818_760_82,
        ),
        (
            1,
            10,
            0.017_876_213_095_072_896,
            0.404_150_026_795_238_5,
            0.002_528_578_544_461_784_5,
            0.445_016_117_028_195_42,
        ),
        (
            5,
            10,
            0.236_593_090_512_564,
            0.763_406_909_487_436_1,
            0.187_086_028_447_398_53,
            0.812_913_971_552_601_47,
        ),
        (
            0,
            1000,
            0.0,
            0.003_826_758_485_555_123_4,
            0.0,
            0.003_682_083_896_865_672_1,
        ),
        (
            3,
            1000,
            0.001_020_783_881_138_618_6,
            0.008_783_014_053_503_173,
            0.000_619_099_931_649_571_26,
            0.008_742_023_238_478_303_6,
        ),
        (
            500,
            1000,
            0.469_069_600_368_104_2,
            0.530_930_399_631_895_8,
            0.468_549_172_971_791_94,
            0.531_450_827_028_208_06,
        ),
    ];

    #[test]
    fn intervals_match_exact_reference_values() {
        for &(k, n, wl, wh, cl, ch) in REFERENCE {
            let (a, b) = wilson(k, n, Z95).unwrap();
            // Wilson is closed-form: a few ulps of rounding (1e-14 relative is ~50 ulps).
            assert!(
                (a - wl).abs() <= 1e-14 * wl.max(1e-300),
                "Wilson low ({k}, {n}): {a} vs {wl}"
            );
            assert!(
                (b - wh).abs() <= 1e-14 * wh,
                "Wilson high ({k}, {n}): {b} vs {wh}"
            );
            let (a, b) = clopper_pearson(k, n, CONFIDENCE).unwrap();
            // statrs inverts the incomplete beta iteratively: 1e-9 relative is three orders
            // finer than the four digits printed and coarse enough for its convergence test.
            assert!(
                (a - cl).abs() <= 1e-9 * cl,
                "CP low ({k}, {n}): {a} vs {cl}"
            );
            assert!(
                (b - ch).abs() <= 1e-9 * ch,
                "CP high ({k}, {n}): {b} vs {ch}"
            );
        }
        assert_eq!(clopper_pearson(0, 0, CONFIDENCE), None);
        assert_eq!(clopper_pearson(10, 10, CONFIDENCE).unwrap().1, 1.0);
    }

    #[test]
    fn exact_quantile_is_the_lower_order_statistic() {
        let v: Vec<f64> = (1..=11).map(f64::from).collect();
        assert_eq!(exact_quantile(&v, 0.5), Some(6.0));
        assert_eq!(exact_quantile(&v, 0.95), Some(10.0)); // floor(9.5) = 9
        assert_eq!(exact_quantile(&v, 0.0), Some(1.0));
        assert_eq!(exact_quantile(&v, 1.0), Some(11.0));
        assert_eq!(exact_quantile(&[], 0.5), None);
    }

    #[test]
    fn zero_event_bound_and_demonstration_runs() {
        // 1 - 0.05^(1/n): mpmath at 40 digits gives 0.25886555089305228 (n = 10) and
        // 0.0029912495450952962 (n = 1000); scipy's beta.ppf(0.95, 1, n) agrees.
        let b10 = zero_event_upper_bound(10, 0.95).unwrap();
        assert!((b10 - 0.258_865_550_893_052_21).abs() < 1e-15, "{b10}");
        let b1000 = zero_event_upper_bound(1000, 0.95).unwrap();
        assert!(
            (b1000 - 0.002_991_249_545_095_295_2).abs() < 1e-17,
            "{b1000}"
        );
        assert_eq!(zero_event_upper_bound(0, 0.95), None);
        // n = ln(0.05) / ln(1 - p): 298.07 -> 299 at p = 1e-2, 2994.2 -> 2995 at 1e-3,
        // 29955.8 -> 29956 at 1e-4 (ln 0.05 = -2.9957323); 0.99 at p = 1e-3: 4603.
        assert_eq!(zero_failure_runs(1e-2, 0.95), 299);
        assert_eq!(zero_failure_runs(1e-3, 0.95), 2995);
        assert_eq!(zero_failure_runs(1e-4, 0.95), 29956);
        assert_eq!(zero_failure_runs(1e-3, 0.99), 4603);
        // The two are inverse: n zero-failure runs bound p at the n's upper bound.
        for p in [1e-2, 1e-3, 1e-4] {
            let n = zero_failure_runs(p, 0.95);
            assert!(zero_event_upper_bound(n, 0.95).unwrap() <= p);
            assert!(zero_event_upper_bound(n - 1, 0.95).unwrap() > p);
        }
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

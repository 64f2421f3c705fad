//! The statistics behind the campaign charts: rank correlation (which input a scatter shows
//! by default) and the Dvoretzky-Kiefer-Wolfowitz band of an empirical CDF.

use super::data::Table;

/// Average ranks (1-based, ties sharing the mean of their positions).
pub fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[i]] {
            j += 1;
        }
        let mean = (i + j) as f64 / 2.0 + 1.0;
        for &k in &idx[i..=j] {
            r[k] = mean;
        }
        i = j + 1;
    }
    r
}

/// Spearman's rank correlation: Pearson's correlation of the average ranks. `None` with fewer
/// than three pairs or a constant side.
pub fn spearman(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() || x.len() < 3 {
        return None;
    }
    pearson(&ranks(x), &ranks(y))
}

fn pearson(x: &[f64], y: &[f64]) -> Option<f64> {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

/// Half-width of the Dvoretzky-Kiefer-Wolfowitz confidence band of an empirical CDF of `n`
/// values at level 1 - alpha (Massart's constant): P(sup |F_n - F| > eps) <= 2 exp(-2 n eps^2),
/// so eps = sqrt(ln(2 / alpha) / (2 n)).
pub fn dkw_half_width(n: usize, alpha: f64) -> f64 {
    ((2.0 / alpha).ln() / (2.0 * n as f64)).sqrt()
}

/// Row-aligned finite pairs of two columns.
fn pairs_of(t: &Table, x: &str, y: &str) -> (Vec<f64>, Vec<f64>) {
    let (Some(xs), Some(ys)) = (t.f64(x), t.f64(y)) else {
        return (Vec::new(), Vec::new());
    };
    xs.iter()
        .zip(&ys)
        .filter_map(|(a, b)| match (a, b) {
            (Some(a), Some(b)) if a.is_finite() && b.is_finite() => Some((*a, *b)),
            _ => None,
        })
        .unzip()
}

/// The input that drives `output` most: the largest |Spearman rank correlation| over the
/// varying inputs (ties: the first in column order), with the correlation.
pub fn strongest_input(t: &Table, inputs: &[String], output: &str) -> Option<(String, f64)> {
    let mut best: Option<(String, f64)> = None;
    for x in inputs {
        let (a, b) = pairs_of(t, x, output);
        if let Some(r) = spearman(&a, &b) {
            if best.as_ref().is_none_or(|(_, br)| r.abs() > br.abs()) {
                best = Some((x.clone(), r));
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{unit_f64, xoshiro};
    use rand::RngCore;

    #[test]
    fn ranks_average_ties() {
        assert_eq!(ranks(&[10.0, 20.0, 20.0, 5.0]), [2.0, 3.5, 3.5, 1.0]);
    }

    #[test]
    fn spearman_of_known_samples() {
        // Monotone: +1 and -1 whatever the shape.
        let x = [1.0, 2.0, 3.0, 4.0, 5.0];
        let y: Vec<f64> = x.iter().map(|v: &f64| v.exp()).collect();
        assert_eq!(spearman(&x, &y), Some(1.0));
        let y: Vec<f64> = x.iter().map(|v| -v * v * v).collect();
        assert_eq!(spearman(&x, &y), Some(-1.0));
        // Hand value without ties: 1 - 6 sum d^2 / (n (n^2 - 1)); ranks of y: 2 1 4 3 5,
        // d = -1 1 -1 1 0, sum d^2 = 4, rho = 1 - 24 / 120 = 0.8.
        let y = [2.0, 1.0, 4.0, 3.0, 5.0];
        assert!((spearman(&x, &y).unwrap() - 0.8).abs() < 1e-15);
        assert_eq!(spearman(&x, &[1.0; 5]), None);
    }

    #[test]
    fn dkw_band_covers_the_true_cdf() {
        // Uniform(0, 1) samples of 60: the true CDF is F(x) = x. The band must hold the true
        // CDF in at least 95 % of replications (DKW is conservative); 2000 replications put
        // a binomial standard error of 0.5 % on the observed rate.
        let (n, reps, alpha) = (60usize, 2000, 0.05);
        let eps = dkw_half_width(n, alpha);
        let mut rng = xoshiro(20261216);
        let mut covered = 0;
        for _ in 0..reps {
            let mut v: Vec<f64> = (0..n).map(|_| unit_f64(rng.next_u64())).collect();
            v.sort_by(f64::total_cmp);
            // sup |F_n - F| over a step function is reached at the jumps.
            let d = v
                .iter()
                .enumerate()
                .map(|(i, &x)| {
                    let (below, above) = (i as f64 / n as f64, (i + 1) as f64 / n as f64);
                    (x - below).abs().max((above - x).abs())
                })
                .fold(0.0f64, f64::max);
            covered += usize::from(d <= eps);
        }
        let rate = covered as f64 / reps as f64;
        assert!(rate >= 0.95 - 3.0 * 0.005, "coverage {rate}");
        // Kolmogorov's limit: P(sqrt(n) D <= 1.358) = 0.95; DKW's eps is sqrt(ln 40 / 2)
        // = 1.3581 / sqrt(n), the same to four digits.
        assert!((eps * (n as f64).sqrt() - 1.3581).abs() < 1e-4);
    }
}

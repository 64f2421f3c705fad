//! Correlation, partial correlation and standardised regression coefficients of one output on
//! the inputs, all from the correlation matrix of the columns (inputs first, the output last):
//! - correlation of input j with the output (Spearman's coefficient on ranks);
//! - partial correlation (PRCC on ranks): the correlation of the residuals of input j and of the
//!   output regressed on the other inputs, from the Schur complement of the other inputs' block;
//! - standardised regression coefficients (SRRC on ranks, SRC on values): the least-squares
//!   coefficients of the standardised output on the standardised inputs, C_xx beta = c_xy, with
//!   the model's R2 = c_xy . beta.
//!
//! The moments are weighted sums (bootstrap counts) of per-unit sums and cross products of the
//! standardised columns, so a replicate costs one pass over the units and no copy of the data.

use nalgebra::{DMatrix, DVector};

/// Most bootstrap units of a correlation analysis. Up to this many runs, each run is a unit;
/// beyond, consecutive runs (in run_id order) are summed into this many blocks of equal size and
/// the bootstrap resamples blocks. The runs of a random design are independent, so its blocks
/// are too, and a block's sums are the sums of its runs: the resampled moments have the
/// variance of a run-level bootstrap while a replicate costs a pass over 20,000 blocks instead
/// of every run (a million-run campaign: 300 replicates in a fraction of a second).
pub const MAX_BOOTSTRAP_UNITS: usize = 20_000;

/// Columns standardised to mean 0 and population standard deviation 1, as the sums and cross
/// products of each bootstrap unit.
#[derive(Clone, Debug)]
pub struct Standardised {
    /// Number of columns (inputs, then the output).
    pub p: usize,
    /// Per unit: the count of runs, the p sums, the p (p + 1) / 2 cross products (upper triangle).
    units: Vec<f64>,
}

impl Standardised {
    /// `columns` of equal length; none may be constant.
    pub fn new(columns: &[&[f64]]) -> Standardised {
        let p = columns.len();
        let n = columns.first().map_or(0, |c| c.len());
        let stats: Vec<(f64, f64)> = columns
            .iter()
            .map(|c| {
                let mean = c.iter().sum::<f64>() / n as f64;
                let var = c.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
                (mean, var.sqrt())
            })
            .collect();
        let per_unit = n.div_ceil(MAX_BOOTSTRAP_UNITS).max(1);
        let width = 1 + p + p * (p + 1) / 2;
        let mut units = vec![0.0; n.div_ceil(per_unit) * width];
        let mut z = vec![0.0; p];
        for i in 0..n {
            for (j, c) in columns.iter().enumerate() {
                z[j] = (c[i] - stats[j].0) / stats[j].1;
            }
            let u = &mut units[(i / per_unit) * width..][..width];
            u[0] += 1.0;
            let mut k = 1 + p;
            for a in 0..p {
                u[1 + a] += z[a];
                for b in a..p {
                    u[k] += z[a] * z[b];
                    k += 1;
                }
            }
        }
        Standardised { p, units }
    }

    /// Number of bootstrap units (runs, or blocks of runs).
    pub fn units(&self) -> usize {
        self.units.len() / (1 + self.p + self.p * (self.p + 1) / 2)
    }

    /// The correlation matrix with each unit weighted by `weights` (None: once).
    pub fn correlation(&self, weights: Option<&[u32]>) -> DMatrix<f64> {
        let p = self.p;
        let width = 1 + p + p * (p + 1) / 2;
        let mut acc = vec![0.0; width];
        for (i, u) in self.units.chunks_exact(width).enumerate() {
            let w = match weights {
                Some(w) if w[i] == 0 => continue,
                Some(w) => w[i] as f64,
                None => 1.0,
            };
            for (a, x) in acc.iter_mut().zip(u) {
                *a += w * x;
            }
        }
        let total = acc[0];
        let mean: Vec<f64> = acc[1..=p].iter().map(|s| s / total).collect();
        let mut cov = DMatrix::zeros(p, p);
        let mut k = 1 + p;
        for a in 0..p {
            for b in a..p {
                let c = acc[k] / total - mean[a] * mean[b];
                cov[(a, b)] = c;
                cov[(b, a)] = c;
                k += 1;
            }
        }
        let sd: Vec<f64> = (0..p).map(|a| cov[(a, a)].max(0.0).sqrt()).collect();
        DMatrix::from_fn(p, p, |a, b| {
            if a == b {
                1.0
            } else {
                cov[(a, b)] / (sd[a] * sd[b])
            }
        })
    }
}

/// The linear measures of the output (last column) on each input.
#[derive(Clone, Debug, PartialEq)]
pub struct Linear {
    pub correlation: Vec<Option<f64>>,
    pub partial: Vec<Option<f64>>,
    pub coefficient: Vec<Option<f64>>,
    pub r2: Option<f64>,
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// Measures from a correlation matrix whose last row and column are the output's.
pub fn linear(c: &DMatrix<f64>) -> Linear {
    let d = c.nrows() - 1;
    let correlation: Vec<Option<f64>> = (0..d).map(|j| finite(c[(j, d)])).collect();
    let cxx = c.view((0, 0), (d, d)).into_owned();
    let cxy: DVector<f64> = c.view((0, d), (d, 1)).column(0).into_owned();
    let (coefficient, r2) = match cxx.clone().cholesky() {
        Some(ch) => {
            let beta = ch.solve(&cxy);
            let r2 = cxy.dot(&beta);
            (beta.iter().map(|b| finite(*b)).collect(), finite(r2))
        }
        None => (vec![None; d], None),
    };
    let partial = (0..d).map(|j| partial_correlation(c, j)).collect();
    Linear {
        correlation,
        partial,
        coefficient,
        r2,
    }
}

/// Partial correlation of input j and the output (index p-1) given the other inputs.
fn partial_correlation(c: &DMatrix<f64>, j: usize) -> Option<f64> {
    let y = c.nrows() - 1;
    let others: Vec<usize> = (0..y).filter(|&k| k != j).collect();
    let pair = [j, y];
    let s = if others.is_empty() {
        DMatrix::from_fn(2, 2, |a, b| c[(pair[a], pair[b])])
    } else {
        let coo = DMatrix::from_fn(others.len(), others.len(), |a, b| c[(others[a], others[b])]);
        let cop = DMatrix::from_fn(others.len(), 2, |a, b| c[(others[a], pair[b])]);
        let cpp = DMatrix::from_fn(2, 2, |a, b| c[(pair[a], pair[b])]);
        let ch = coo.cholesky()?;
        cpp - cop.transpose() * ch.solve(&cop)
    };
    let r = s[(0, 1)] / (s[(0, 0)] * s[(1, 1)]).sqrt();
    finite(r).map(|r| r.clamp(-1.0, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    fn lcg_uniforms(n: usize, seed: u64) -> Vec<f64> {
        let mut r = crate::rng::xoshiro(seed);
        (0..n).map(|_| r.random::<f64>()).collect()
    }

    /// Least squares by nalgebra's SVD on the raw design (intercept column included) against
    /// the correlation-matrix route: the standardised coefficients b_j sd_j / sd_y agree, and
    /// the PRCC equals the correlation of the two regressions' residuals.
    #[test]
    fn coefficients_and_partial_correlations_match_a_direct_least_squares() {
        let n = 400;
        let x: Vec<Vec<f64>> = (0..3).map(|k| lcg_uniforms(n, 10 + k)).collect();
        let e = lcg_uniforms(n, 99);
        let y: Vec<f64> = (0..n)
            .map(|i| 2.0 * x[0][i] - 0.5 * x[1][i] + 0.1 * x[2][i] * x[0][i] + 0.3 * e[i])
            .collect();
        let cols: Vec<&[f64]> = x
            .iter()
            .map(|c| c.as_slice())
            .chain([y.as_slice()])
            .collect();
        let m = linear(&Standardised::new(&cols).correlation(None));

        let sd = |v: &[f64]| {
            let m = v.iter().sum::<f64>() / v.len() as f64;
            (v.iter().map(|a| (a - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
        };
        let fit = |target: &[f64], regressors: &[&[f64]]| {
            let a = DMatrix::from_fn(n, regressors.len() + 1, |i, k| {
                if k == 0 {
                    1.0
                } else {
                    regressors[k - 1][i]
                }
            });
            let b = DVector::from_column_slice(target);
            let coef = a.clone().svd(true, true).solve(&b, 1e-14).unwrap();
            let resid = b - a * &coef;
            (coef, resid)
        };
        let (coef, resid_y_all) = fit(&y, &[&x[0], &x[1], &x[2]]);
        let ss_res: f64 = resid_y_all.iter().map(|r| r * r).sum();
        let sy = sd(&y);
        assert!((m.r2.unwrap() - (1.0 - ss_res / (n as f64 * sy * sy))).abs() < 1e-12);
        for j in 0..3 {
            let src = coef[j + 1] * sd(&x[j]) / sy;
            assert!((m.coefficient[j].unwrap() - src).abs() < 1e-12, "src {j}");
            let others: Vec<&[f64]> = (0..3)
                .filter(|&k| k != j)
                .map(|k| x[k].as_slice())
                .collect();
            let (_, rx) = fit(&x[j], &others);
            let (_, ry) = fit(&y, &others);
            let pc = rx.dot(&ry) / (rx.norm() * ry.norm());
            assert!((m.partial[j].unwrap() - pc).abs() < 1e-12, "prcc {j}");
        }
    }

    /// Blocks of runs give the same point estimate as the runs themselves.
    #[test]
    fn blocks_of_runs_keep_the_correlation() {
        let n = 3 * MAX_BOOTSTRAP_UNITS + 7;
        let a = lcg_uniforms(n, 1);
        let b: Vec<f64> = lcg_uniforms(n, 2)
            .iter()
            .zip(&a)
            .map(|(e, x)| x + e)
            .collect();
        let s = Standardised::new(&[&a, &b]);
        // Blocks of 4 runs (the last one of 3).
        assert_eq!(s.units(), n.div_ceil(4));
        let c = s.correlation(None)[(0, 1)];
        // Pearson's r computed directly.
        let m = |v: &[f64]| v.iter().sum::<f64>() / n as f64;
        let (ma, mb) = (m(&a), m(&b));
        let sab: f64 = a.iter().zip(&b).map(|(x, y)| (x - ma) * (y - mb)).sum();
        let saa: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
        let sbb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
        assert!((c - sab / (saa * sbb).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn weights_are_repeated_rows() {
        let a = [1.0, 2.0, 4.0, 3.0];
        let b = [0.5, 0.1, 0.9, 0.3];
        let w = [2u32, 0, 1, 3];
        let rep_a: Vec<f64> = [1.0, 1.0, 4.0, 3.0, 3.0, 3.0].to_vec();
        let rep_b: Vec<f64> = [0.5, 0.5, 0.9, 0.3, 0.3, 0.3].to_vec();
        let weighted = Standardised::new(&[&a, &b]).correlation(Some(&w));
        let repeated = Standardised::new(&[&rep_a, &rep_b]).correlation(None);
        assert!((weighted[(0, 1)] - repeated[(0, 1)]).abs() < 1e-12);
    }

    #[test]
    fn collinear_inputs_give_no_coefficients_not_nan() {
        let a = [1.0, 2.0, 3.0, 4.0];
        let b = [2.0, 4.0, 6.0, 8.0];
        let y = [1.0, 3.0, 2.0, 5.0];
        let m = linear(&Standardised::new(&[&a, &b, &y]).correlation(None));
        assert!(m.correlation.iter().all(|c| c.is_some()));
        assert!(m
            .coefficient
            .iter()
            .all(|c| c.is_none_or(|c| c.is_finite())));
        assert!(m.partial.iter().all(|c| c.is_none_or(|c| c.is_finite())));
    }
}

//! Variance-based (Sobol') indices from a Saltelli design (`crate::campaign::saltelli`): per
//! base point k the block of outputs f(A_k), f(AB_1,k) ... f(AB_d,k), [f(BA_1,k) ... f(BA_d,k)],
//! f(B_k), in run order.
//!
//! With the outputs centred on their mean over the whole design and V the variance of the
//! A and B outputs together (the same normalisation and formulas as SALib's `sobol.analyze`):
//! - first order (Saltelli et al. 2010, table 2 (b)): S_i = mean(f_B (f_ABi - f_A)) / V;
//! - total order (Jansen 1999): ST_i = mean((f_A - f_ABi)^2) / (2 V);
//! - second order (Saltelli 2002): S_ij = mean(f_BAi f_ABj - f_A f_B) / V - S_i - S_j.
//!
//! Weights (bootstrap counts over base points) repeat whole blocks.

/// The layout of one base point's block of runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// Number of inputs d.
    pub d: usize,
    pub second_order: bool,
}

impl Layout {
    /// Runs per base point: d + 2, or 2d + 2 with the BA_i matrices.
    pub fn stride(&self) -> usize {
        if self.second_order {
            2 * self.d + 2
        } else {
            self.d + 2
        }
    }
    fn a(&self) -> usize {
        0
    }
    fn ab(&self, i: usize) -> usize {
        1 + i
    }
    fn ba(&self, i: usize) -> usize {
        1 + self.d + i
    }
    fn b(&self) -> usize {
        self.stride() - 1
    }
    /// The (i, j) pairs of the second-order indices, i < j, in row order.
    pub fn pairs(&self) -> Vec<(usize, usize)> {
        if !self.second_order {
            return Vec::new();
        }
        (0..self.d)
            .flat_map(|i| (i + 1..self.d).map(move |j| (i, j)))
            .collect()
    }
}

/// The indices of one output.
#[derive(Clone, Debug, PartialEq)]
pub struct Indices {
    pub first: Vec<f64>,
    pub total: Vec<f64>,
    /// In [`Layout::pairs`] order (empty without second order).
    pub second: Vec<f64>,
}

/// Indices of the outputs `y` (whole blocks, run order), centred on `centre`, each block
/// weighted by `weights[k]` (None: once). `None` when the A and B outputs have no variance.
pub fn indices(layout: Layout, y: &[f64], centre: f64, weights: Option<&[u32]>) -> Option<Indices> {
    let s = layout.stride();
    let d = layout.d;
    let blocks = y.len() / s;
    let mut total_w = 0.0;
    let (mut sum_ab, mut sum_ab2) = (0.0, 0.0);
    let mut first_num = vec![0.0; d];
    let mut total_num = vec![0.0; d];
    let pairs = layout.pairs();
    let mut second_num = vec![0.0; pairs.len()];
    for k in 0..blocks {
        let w = match weights {
            Some(w) if w[k] == 0 => continue,
            Some(w) => w[k] as f64,
            None => 1.0,
        };
        let f = &y[k * s..(k + 1) * s];
        let fa = f[layout.a()] - centre;
        let fb = f[layout.b()] - centre;
        total_w += w;
        sum_ab += w * (fa + fb);
        sum_ab2 += w * (fa * fa + fb * fb);
        for i in 0..d {
            let fabi = f[layout.ab(i)] - centre;
            first_num[i] += w * fb * (fabi - fa);
            total_num[i] += w * (fa - fabi).powi(2);
        }
        for (p, &(i, j)) in pairs.iter().enumerate() {
            let fbai = f[layout.ba(i)] - centre;
            let fabj = f[layout.ab(j)] - centre;
            second_num[p] += w * (fbai * fabj - fa * fb);
        }
    }
    if total_w == 0.0 {
        return None;
    }
    let mean_ab = sum_ab / (2.0 * total_w);
    let var = sum_ab2 / (2.0 * total_w) - mean_ab * mean_ab;
    if !(var > 0.0 && var.is_finite()) {
        return None;
    }
    let first: Vec<f64> = first_num.iter().map(|x| x / total_w / var).collect();
    let total = total_num.iter().map(|x| 0.5 * x / total_w / var).collect();
    let second = pairs
        .iter()
        .zip(&second_num)
        .map(|(&(i, j), x)| x / total_w / var - first[i] - first[j])
        .collect();
    Some(Indices {
        first,
        total,
        second,
    })
}

/// The analytic test functions' indices, for the tests of this module and of the campaigns.
pub mod analytic {
    /// Ishigami's function sin x1 + a sin^2 x2 + b x3^4 sin x1 on [-pi, pi]^3.
    pub fn ishigami(x: &[f64], a: f64, b: f64) -> f64 {
        x[0].sin() + a * x[1].sin().powi(2) + b * x[2].powi(4) * x[0].sin()
    }

    /// (first, total, S13) of Ishigami's function (Sobol' & Levitan 1999).
    pub fn ishigami_indices(a: f64, b: f64) -> ([f64; 3], [f64; 3], f64) {
        use std::f64::consts::PI;
        let v1 = 0.5 * (1.0 + b * PI.powi(4) / 5.0).powi(2);
        let v2 = a * a / 8.0;
        let v13 = b * b * PI.powi(8) * (1.0 / 18.0 - 1.0 / 50.0);
        let v = v1 + v2 + v13;
        (
            [v1 / v, v2 / v, 0.0],
            [(v1 + v13) / v, v2 / v, v13 / v],
            v13 / v,
        )
    }

    /// Sobol's G-function prod (|4 x_i - 2| + a_i) / (1 + a_i) on [0, 1]^d.
    pub fn g_function(x: &[f64], a: &[f64]) -> f64 {
        x.iter()
            .zip(a)
            .map(|(x, a)| ((4.0 * x - 2.0).abs() + a) / (1.0 + a))
            .product()
    }

    /// (first, total) of the G-function: V_i = 1 / (3 (1 + a_i)^2), V = prod(1 + V_i) - 1,
    /// S_i = V_i / V, ST_i = V_i prod_{j != i}(1 + V_j) / V.
    pub fn g_function_indices(a: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let vi: Vec<f64> = a.iter().map(|a| 1.0 / (3.0 * (1.0 + a).powi(2))).collect();
        let prod: f64 = vi.iter().map(|v| 1.0 + v).product();
        let v = prod - 1.0;
        let first = vi.iter().map(|x| x / v).collect();
        let total = vi.iter().map(|x| x * prod / (1.0 + x) / v).collect();
        (first, total)
    }
}

#[cfg(test)]
mod tests {
    use super::analytic::*;
    use super::*;
    use crate::campaign::saltelli::Design;

    /// Run the analytic function over a Saltelli design's unit points (mapped by `to_x`).
    fn outputs(design: &Design, f: impl Fn(&[f64]) -> f64, to_x: impl Fn(f64) -> f64) -> Vec<f64> {
        let mut u = vec![0.0; design.layout.d];
        (0..design.runs())
            .map(|r| {
                design.unit_point(r, &mut u);
                let x: Vec<f64> = u.iter().map(|&u| to_x(u)).collect();
                f(&x)
            })
            .collect()
    }

    fn mean(y: &[f64]) -> f64 {
        y.iter().sum::<f64>() / y.len() as f64
    }

    /// Tolerance: with N = 2^14 scrambled Sobol' base points the estimators' errors are well
    /// below 0.01 for these functions (Saltelli et al. 2010, fig. 3: the Ishigami estimates at
    /// N = 4096 are within 0.01); 0.01 is far tighter than the size of any index that matters.
    /// Every first-order and total index within `tol` of the analytic one.
    fn assert_first_and_total(ix: &Indices, s1: &[f64], st: &[f64], tol: f64) {
        for i in 0..s1.len() {
            let (f, t) = (ix.first[i], ix.total[i]);
            assert!((f - s1[i]).abs() < tol, "S{i} {f} vs {}", s1[i]);
            assert!((t - st[i]).abs() < tol, "ST{i} {t} vs {}", st[i]);
        }
    }

    #[test]
    fn ishigami_indices_from_plain_arrays() {
        let layout = Layout {
            d: 3,
            second_order: true,
        };
        let design = Design::new(layout, 1 << 14, 42);
        let pi = std::f64::consts::PI;
        let y = outputs(&design, |x| ishigami(x, 7.0, 0.1), |u| -pi + 2.0 * pi * u);
        let ix = indices(layout, &y, mean(&y), None).unwrap();
        let (s1, st, s13) = ishigami_indices(7.0, 0.1);
        assert!((s1[0] - 0.3139).abs() < 1e-4 && (st[2] - 0.2437).abs() < 1e-4);
        assert_first_and_total(&ix, &s1, &st, 0.01);
        // pairs (0,1), (0,2), (1,2)
        assert!((ix.second[1] - s13).abs() < 0.02, "S13 {}", ix.second[1]);
        assert!(ix.second[0].abs() < 0.02 && ix.second[2].abs() < 0.02);
    }

    #[test]
    fn g_function_indices_from_plain_arrays() {
        let a = [0.0, 1.0, 4.5, 9.0, 99.0, 99.0];
        let layout = Layout {
            d: 6,
            second_order: false,
        };
        let design = Design::new(layout, 1 << 14, 7);
        let y = outputs(&design, |x| g_function(x, &a), |u| u);
        let ix = indices(layout, &y, mean(&y), None).unwrap();
        let (s1, st) = g_function_indices(&a);
        assert_first_and_total(&ix, &s1, &st, 0.01);
    }

    #[test]
    fn weights_repeat_blocks_and_constant_outputs_give_none() {
        let layout = Layout {
            d: 2,
            second_order: false,
        };
        let y = [1.0, 2.0, 3.0, 4.0, 0.5, 1.5, 2.5, 5.0];
        let w = [2u32, 1];
        let twice: Vec<f64> = y[..4]
            .iter()
            .chain(&y[..4])
            .chain(&y[4..])
            .copied()
            .collect();
        let a = indices(layout, &y, 2.0, Some(&w)).unwrap();
        let b = indices(layout, &twice, 2.0, None).unwrap();
        for i in 0..2 {
            assert!((a.first[i] - b.first[i]).abs() < 1e-12);
            assert!((a.total[i] - b.total[i]).abs() < 1e-12);
        }
        assert_eq!(indices(layout, &[3.0; 8], 3.0, None), None);
    }
}

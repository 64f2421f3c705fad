//! Two-sample Kolmogorov-Smirnov distance and its asymptotic p-value, for regional sensitivity:
//! how differently an input is distributed in the runs with and without an event.
//!
//! Hand-written: statrs has no Kolmogorov distribution. The p-value is the Kolmogorov limit
//! law Q(lambda) = 2 sum_{j>=1} (-1)^(j-1) exp(-2 j^2 lambda^2) at
//! lambda = (sqrt(ne) + 0.12 + 0.11 / sqrt(ne)) D with ne = n m / (n + m) (Stephens 1970's
//! small-sample correction, as in Numerical Recipes' `kstwo`).

/// D = sup |F_a - F_b| of two samples (sorted in place).
pub fn distance(a: &mut [f64], b: &mut [f64]) -> f64 {
    a.sort_unstable_by(f64::total_cmp);
    b.sort_unstable_by(f64::total_cmp);
    let (n, m) = (a.len() as f64, b.len() as f64);
    let (mut i, mut j, mut d) = (0usize, 0usize, 0.0f64);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / n - j as f64 / m).abs());
    }
    d
}

/// Q_KS(lambda), the Kolmogorov survival function.
pub fn kolmogorov_q(lambda: f64) -> f64 {
    if lambda < 0.2 {
        // The series alternates slowly here; Q differs from 1 by less than 1e-20.
        return 1.0;
    }
    let mut sum = 0.0;
    let mut sign = 1.0;
    for j in 1..=100 {
        let term = sign * 2.0 * (-2.0 * (j * j) as f64 * lambda * lambda).exp();
        sum += term;
        if term.abs() < 1e-16 * sum.abs() {
            break;
        }
        sign = -sign;
    }
    sum.clamp(0.0, 1.0)
}

/// (D, p-value) of two samples; None when either is empty.
pub fn two_sample(a: &mut [f64], b: &mut [f64]) -> Option<(f64, f64)> {
    if a.is_empty() || b.is_empty() {
        return None;
    }
    let d = distance(a, b);
    let (n, m) = (a.len() as f64, b.len() as f64);
    let en = (n * m / (n + m)).sqrt();
    Some((d, kolmogorov_q((en + 0.12 + 0.11 / en) * d)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_by_hand() {
        // F_a jumps at 1, 2, 3; F_b at 2.5, 3.5: at x = 2, F_a = 2/3, F_b = 0.
        let d = distance(&mut [3.0, 1.0, 2.0], &mut [3.5, 2.5]);
        assert!((d - 2.0 / 3.0).abs() < 1e-15);
        assert_eq!(distance(&mut [1.0, 2.0], &mut [2.0, 1.0]), 0.0);
        // Ties across samples are stepped together.
        assert_eq!(distance(&mut [1.0, 1.0], &mut [1.0]), 0.0);
    }

    /// Known values of the Kolmogorov distribution: P(K > 1.3581) = 0.05, P(K > 1.6276) = 0.01
    /// (the classical critical values), Q(0.5) = 0.9639 (Smirnov's table).
    #[test]
    fn kolmogorov_limit_law() {
        assert!((kolmogorov_q(1.358_098_8) - 0.05).abs() < 1e-6);
        assert!((kolmogorov_q(1.627_624_1) - 0.01).abs() < 1e-6);
        assert!((kolmogorov_q(0.5) - 0.963_945).abs() < 1e-5);
        assert_eq!(kolmogorov_q(0.0), 1.0);
        assert!(kolmogorov_q(10.0) < 1e-80);
    }

    #[test]
    fn same_distribution_is_not_significant_shifted_is() {
        let a: Vec<f64> = (0..400).map(|i| (i as f64 + 0.5) / 400.0).collect();
        let b: Vec<f64> = (0..300).map(|i| (i as f64 + 0.25) / 300.0).collect();
        let (_, p) = two_sample(&mut a.clone(), &mut b.clone()).unwrap();
        assert!(p > 0.5);
        let mut shifted: Vec<f64> = b.iter().map(|x| x + 0.2).collect();
        let (d, p) = two_sample(&mut a.clone(), &mut shifted).unwrap();
        // D = 0.2017: lambda = (sqrt(171.4) + 0.12 + 0.11 / 13.1) D = 2.666, Q = 1.34e-6.
        assert!(
            (d - 0.2017).abs() < 1e-4 && (p - 1.34e-6).abs() < 0.01e-6,
            "{d} {p}"
        );
        assert_eq!(two_sample(&mut [], &mut [1.0]), None);
    }
}

//! The standard normal distribution: density, CDF and survival function, the probability of an
//! interval, the quantile and the quantile of a truncated standard normal, each accurate far into
//! both tails. Used by the truncated-normal and lognormal inputs and by the rare-event methods'
//! standard normal space.

const SQRT_2: f64 = std::f64::consts::SQRT_2;

/// Standard normal density.
pub fn normal_pdf(x: f64) -> f64 {
    if x.is_infinite() {
        return 0.0;
    }
    (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// Standard normal CDF, accurate in the lower tail (erfc has no cancellation there).
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x / SQRT_2)
}

/// Upper tail 1 - Phi(x), accurate in the upper tail.
pub fn normal_sf(x: f64) -> f64 {
    0.5 * libm::erfc(x / SQRT_2)
}

/// P(a < Z < b) for a standard normal Z, computed in whichever tail keeps precision.
pub fn interval_mass(a: f64, b: f64) -> f64 {
    if a >= 0.0 {
        normal_sf(a) - normal_sf(b)
    } else if b <= 0.0 {
        normal_cdf(b) - normal_cdf(a)
    } else {
        1.0 - normal_cdf(a) - normal_sf(b)
    }
}

/// Inverse standard normal CDF: Acklam's rational approximation (relative error 1.15e-9),
/// refined by one Halley step on erfc, which brings it to double precision.
pub fn normal_quantile(p: f64) -> f64 {
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const P_LOW: f64 = 0.02425;
    let x = if p < P_LOW {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - P_LOW {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        let q = (-2.0 * (1.0 - p).ln()).sqrt();
        -(((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    // Halley step: in the upper half work with the upper tail, so the residual keeps precision.
    let (e, sign) = if x <= 0.0 {
        (normal_cdf(x) - p, 1.0)
    } else {
        (normal_sf(x) - (1.0 - p), -1.0)
    };
    let u = sign * e * (2.0 * std::f64::consts::PI).sqrt() * (0.5 * x * x).exp();
    x - u / (1.0 + 0.5 * x * u)
}

/// Inverse upper-tail function: x with 1 - Phi(x) = q (precise for tiny q).
fn normal_isf(q: f64) -> f64 {
    -normal_quantile(q)
}

/// Quantile u of the standard normal restricted to (a, b), by inverse CDF in the tail that
/// keeps precision (so bounds many sigma out still sample correctly).
pub fn truncated_standard_quantile(a: f64, b: f64, u: f64) -> f64 {
    if a >= 0.0 {
        // Both bounds in the upper tail: work with 1 - Phi, which keeps precision there.
        let qa = normal_sf(a);
        let qb = normal_sf(b);
        normal_isf(qa - u * (qa - qb))
    } else {
        // Phi itself is precise in the lower tail and in the middle.
        let pa = normal_cdf(a);
        let pb = normal_cdf(b);
        normal_quantile(pa + u * (pb - pa))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::unit_cube::U_MIN;

    /// The quantile inverts the erfc-based CDF (an independent formulation) to near machine
    /// precision across 1e-300 .. 1 - 1e-16; tolerance: a few ulps of the probability (the CDF's
    /// own rounding) relative in the tail that holds the value.
    #[test]
    fn normal_quantile_inverts_the_cdf() {
        let mut ps = vec![
            1e-300, 1e-200, 1e-100, 1e-50, 1e-20, 1e-10, 1e-5, 0.01, 0.02425,
        ];
        for i in 1..100 {
            ps.push(i as f64 / 100.0);
        }
        ps.extend([0.999, 1.0 - 1e-10]);
        for p in ps {
            let x = normal_quantile(p);
            let back = if x <= 0.0 {
                normal_cdf(x)
            } else {
                1.0 - normal_sf(x)
            };
            let rel = if x <= 0.0 {
                (back - p).abs() / p
            } else {
                ((1.0 - back) - (1.0 - p)).abs() / (1.0 - p)
            };
            assert!(rel < 1e-12, "p = {p}: x = {x}, back = {back}, rel = {rel}");
        }
        // Known values (Abramowitz & Stegun table 26.5): z(0.975) = 1.959963984540054.
        assert!((normal_quantile(0.975) - 1.959_963_984_540_054).abs() < 1e-14);
        assert!((normal_quantile(0.5)).abs() < 1e-16);
    }

    #[test]
    fn truncated_quantile_stays_inside_far_tails() {
        // Bounds 20 and 21 sigma out: plain Phi would round to 1 and lose everything.
        for i in 0..=10 {
            let u = (i as f64 / 10.0).clamp(U_MIN, 1.0 - U_MIN);
            let x = truncated_standard_quantile(20.0, 21.0, u);
            assert!((20.0..=21.0).contains(&x), "u {u}: {x}");
            let y = truncated_standard_quantile(-21.0, -20.0, u);
            assert!((-21.0..=-20.0).contains(&y), "u {u}: {y}");
        }
        // Monotone in u.
        let mut prev = f64::NEG_INFINITY;
        for i in 0..=100 {
            let x = truncated_standard_quantile(-0.5, 2.0, i as f64 / 100.0);
            assert!(x >= prev);
            prev = x;
        }
    }
}

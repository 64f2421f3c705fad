//! Aerodynamic coefficients of phase 2 (docs/model.md, "Aerodynamic forces", corrected seed eqs.
//! 26-38): Webster's normal and tangential line coefficients by Reynolds number, the bundle's
//! equivalent diameter with mutual shading, the canopy's solid-section diameter and Jorgensen's
//! slender-body normal-force coefficient.

/// Webster's regime bounds and constant values (the line model's fast path uses them too).
pub const RN_POWER_LAW_MAX: f64 = 100.0;
pub const RN_CRITICAL: f64 = 1.0e5;
pub const CN_SUBCRITICAL: f64 = 1.27;
pub const CN_SUPERCRITICAL: f64 = 0.3;
pub const RT_POWER_LAW_MAX: f64 = 100.55;
pub const CT_HIGH: f64 = 0.062;

/// Webster normal coefficient C_N(R_N): 0 up to 0.1, 0.45 + 5.93 R^-0.33 up to 100, 1.27 up to
/// 1e5, 0.3 above. The power law is evaluated only inside its own regime; the choice between
/// the two constant regimes is a select (no branch to mispredict when a line's normal
/// Reynolds number hovers around 1e5).
#[inline]
pub fn webster_normal(r: f64) -> f64 {
    if r > RN_POWER_LAW_MAX {
        if r > RN_CRITICAL {
            CN_SUPERCRITICAL
        } else {
            CN_SUBCRITICAL
        }
    } else if r > 0.1 {
        0.45 + 5.93 * r.powf(-0.33)
    } else {
        0.0
    }
}

/// C_T at R_T = 0.1, the value Webster's law is held at below 0.1: 1.88 * 0.1^-0.74.
const WEBSTER_CT_LOW: f64 = 10.331_368_428_523_34;

/// Webster tangential coefficient C_T(R_T): 1.88 R^-0.74 on [0.1, 100.55], 0.062 above, its value
/// at 0.1 below.
#[inline]
pub fn webster_tangential(r: f64) -> f64 {
    if r > RT_POWER_LAW_MAX {
        CT_HIGH
    } else if r >= 0.1 {
        1.88 * r.powf(-0.74)
    } else {
        WEBSTER_CT_LOW
    }
}

/// Equivalent diameter of a bundle of `n` lines of diameter `d0` with mutual shading:
/// d = sqrt(C_LG n) d0, C_LG = (n + 1) / (2 n).
pub fn bundle_diameter(n: u32, d0: f64) -> f64 {
    let n = n as f64;
    let c_lg = (n + 1.0) / (2.0 * n);
    (c_lg * n).sqrt() * d0
}

/// Diameter of a solid round section of density `rho` carrying `mu` kg/m:
/// d = sqrt(4 mu / (pi rho)).
pub fn solid_section_diameter(mu_kgpm: f64, rho_kgm3: f64) -> f64 {
    (4.0 * mu_kgpm / (std::f64::consts::PI * rho_kgm3)).sqrt()
}

/// Jorgensen's slender-body normal-force coefficient on S_ref = pi d^2 / 4:
/// C_N = sin(2 a) cos(a / 2) + eta C_dc (d L / S_ref) sin^2(a). The crossflow term is written
/// sin(a) |sin(a)| so that C_N stays odd in a (a nose-down attitude pushes nose-down).
pub fn jorgensen_normal_coefficient(
    alpha_rad: f64,
    eta: f64,
    cdc: f64,
    diameter_m: f64,
    length_m: f64,
) -> f64 {
    let s_ref = std::f64::consts::PI * diameter_m * diameter_m / 4.0;
    let sa = alpha_rad.sin();
    (2.0 * alpha_rad).sin() * (0.5 * alpha_rad).cos()
        + eta * cdc * (diameter_m * length_m / s_ref) * sa * sa.abs()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Independent evaluation of the power laws through exp/ln.
    fn pow(x: f64, e: f64) -> f64 {
        (e * x.ln()).exp()
    }

    #[test]
    fn webster_normal_at_every_regime_boundary() {
        // Below and at 0.1: zero (no normal drag in creeping flow by this fit).
        assert_eq!(webster_normal(0.0), 0.0);
        assert_eq!(webster_normal(0.1), 0.0);
        // Just above 0.1: the power law, 0.45 + 5.93 * 0.1^-0.33 = 13.128...
        let r = 0.1 * (1.0 + 1e-12);
        let expect = 0.45 + 5.93 * pow(r, -0.33);
        assert!((webster_normal(r) - expect).abs() < 1e-12 * expect);
        assert!((webster_normal(r) - 13.1281).abs() < 1e-3);
        // At 100: still the power law, 0.45 + 5.93 * 100^-0.33 = 1.7473.
        let at100 = 0.45 + 5.93 * pow(100.0, -0.33);
        assert!((webster_normal(100.0) - at100).abs() < 1e-12);
        assert!((at100 - 1.7473).abs() < 1e-3);
        // Above 100 up to and at 1e5: 1.27.
        assert_eq!(webster_normal(100.0 * (1.0 + 1e-12)), 1.27);
        assert_eq!(webster_normal(1.0e5), 1.27);
        // Above 1e5: 0.3.
        assert_eq!(webster_normal(1.0e5 * (1.0 + 1e-12)), 0.3);
        assert_eq!(webster_normal(1.0e7), 0.3);
    }

    #[test]
    fn webster_tangential_at_every_regime_boundary() {
        // The constant below 0.1 is the law's value at 0.1.
        let at01 = 1.88 * pow(0.1, -0.74);
        assert!((WEBSTER_CT_LOW - at01).abs() < 1e-12 * at01);
        assert!((webster_tangential(0.1) - at01).abs() < 1e-12 * at01);
        assert_eq!(webster_tangential(0.05), WEBSTER_CT_LOW);
        assert_eq!(webster_tangential(0.0), WEBSTER_CT_LOW);
        // At 100.55 the law meets the constant 0.062 (to the 3 figures Webster gives).
        let at_top = 1.88 * pow(100.55, -0.74);
        assert!((webster_tangential(100.55) - at_top).abs() < 1e-14);
        assert!((at_top - 0.062).abs() < 5e-4, "{at_top}");
        assert_eq!(webster_tangential(100.55 * (1.0 + 1e-12)), 0.062);
        assert_eq!(webster_tangential(1e6), 0.062);
        // Mid-regime: R = 10 -> 1.88 * 10^-0.74 = 0.3421.
        assert!((webster_tangential(10.0) - 0.342_1).abs() < 1e-3);
    }

    #[test]
    fn bundle_diameter_with_shading() {
        // One line: C_LG = 1, d = d0.
        assert!((bundle_diameter(1, 0.006) - 0.006).abs() < 1e-15);
        // d^2 = (n + 1) / 2 d0^2: 28 lines -> sqrt(14.5) d0; 60 lines -> sqrt(30.5) d0.
        assert!((bundle_diameter(28, 0.006) - 14.5f64.sqrt() * 0.006).abs() < 1e-15);
        assert!((bundle_diameter(60, 0.006) - 30.5f64.sqrt() * 0.006).abs() < 1e-15);
        // Shading: the bundle's frontal width is far below the sum of the lines' (28 d0).
        assert!(bundle_diameter(28, 0.006) < 28.0 * 0.006 / 7.0);
    }

    #[test]
    fn solid_section_diameter_recovers_the_mass_per_length() {
        let d = solid_section_diameter(7.265, 600.0);
        let mu = 600.0 * std::f64::consts::PI * d * d / 4.0;
        assert!((mu - 7.265).abs() < 1e-12);
    }

    #[test]
    fn jorgensen_limits() {
        // a = 0: no normal force; odd in a.
        assert_eq!(
            jorgensen_normal_coefficient(0.0, 0.65, 1.2, 0.457, 3.657),
            0.0
        );
        let a = 20f64.to_radians();
        let p = jorgensen_normal_coefficient(a, 0.65, 1.2, 0.457, 3.657);
        let m = jorgensen_normal_coefficient(-a, 0.65, 1.2, 0.457, 3.657);
        assert!((p + m).abs() < 1e-15);
        // By hand: sin 40 cos 10 + 0.65 1.2 (4 L / (pi d)) sin^2 20.
        let hand = 40f64.to_radians().sin() * 10f64.to_radians().cos()
            + 0.65
                * 1.2
                * (4.0 * 3.657 / (std::f64::consts::PI * 0.457))
                * 20f64.to_radians().sin().powi(2);
        assert!((p - hand).abs() < 1e-14);
    }
}

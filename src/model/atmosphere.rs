//! US Standard Atmosphere 1976, from the ground to 20 km geometric altitude (troposphere and the
//! isothermal layer above it): temperature, pressure, density, speed of sound, and viscosity by
//! Sutherland's law. Altitudes above 20 km are refused by the model builder.

/// Sea-level temperature, K.
const T0: f64 = 288.15;
/// Sea-level pressure, Pa.
const P0: f64 = 101_325.0;
/// Troposphere lapse rate, K per geopotential metre.
const LAPSE: f64 = -0.0065;
/// Standard gravity as used by the 1976 standard, m/s^2.
const G0: f64 = 9.80665;
/// Gas constant of air R* / M0, J/(kg K) (8.31432 / 0.0289644).
const R_AIR: f64 = 287.052_874_247;
/// Ratio of specific heats.
const GAMMA: f64 = 1.4;
/// Effective Earth radius of the standard, m (geometric to geopotential altitude).
const R_EARTH: f64 = 6_356_766.0;
/// Sutherland's law constants of the standard.
const SUTHERLAND_BETA: f64 = 1.458e-6;
const SUTHERLAND_S: f64 = 110.4;
/// Geopotential height of the tropopause, m.
const H_TROPOPAUSE: f64 = 11_000.0;
/// Highest geometric altitude modelled, m.
pub const MAX_ALTITUDE_M: f64 = 20_000.0;

/// Air properties at one altitude.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Air {
    pub temperature_k: f64,
    pub pressure_pa: f64,
    pub density_kgm3: f64,
    pub speed_of_sound_mps: f64,
    /// Dynamic viscosity, Pa s.
    pub viscosity_pas: f64,
    /// Kinematic viscosity, m^2/s.
    pub kinematic_viscosity_m2s: f64,
}

/// Air at geometric altitude `h_m` above mean sea level (clamped below at -1000 m and above at
/// [`MAX_ALTITUDE_M`]; the builder refuses drop altitudes outside the range).
pub fn air(h_m: f64) -> Air {
    let h = h_m.clamp(-1000.0, MAX_ALTITUDE_M);
    let hg = R_EARTH * h / (R_EARTH + h); // geopotential altitude
    let (t, p) = if hg <= H_TROPOPAUSE {
        let t = T0 + LAPSE * hg;
        (t, P0 * (t / T0).powf(-G0 / (LAPSE * R_AIR)))
    } else {
        let t11 = T0 + LAPSE * H_TROPOPAUSE;
        let p11 = P0 * (t11 / T0).powf(-G0 / (LAPSE * R_AIR));
        (t11, p11 * (-G0 * (hg - H_TROPOPAUSE) / (R_AIR * t11)).exp())
    };
    let rho = p / (R_AIR * t);
    let mu = SUTHERLAND_BETA * t.powf(1.5) / (t + SUTHERLAND_S);
    Air {
        temperature_k: t,
        pressure_pa: p,
        density_kgm3: rho,
        speed_of_sound_mps: (GAMMA * R_AIR * t).sqrt(),
        viscosity_pas: mu,
        kinematic_viscosity_m2s: mu / rho,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values printed in the U.S. Standard Atmosphere 1976 tables (NOAA-S/T 76-1562), geometric
    /// altitude. The tables give 4-5 significant figures, so the tolerance is half a unit of the
    /// last printed digit, as a relative bound of 5e-4.
    #[test]
    fn matches_the_printed_1976_tables() {
        // h, T (K), p (Pa), rho (kg/m^3), a (m/s), mu (Pa s)
        let table = [
            (0.0, 288.150, 101_325.0, 1.2250, 340.294, 1.7894e-5),
            (600.0, 284.250, 94_322.0, 1.1560, 337.988, 1.7704e-5),
            (1000.0, 281.651, 89_876.0, 1.1117, 336.435, 1.7579e-5),
            (5000.0, 255.676, 54_048.0, 0.73643, 320.545, 1.6282e-5),
            (11_000.0, 216.774, 22_700.0, 0.36480, 295.154, 1.4216e-5),
            (15_000.0, 216.650, 12_111.0, 0.19476, 295.069, 1.4216e-5),
        ];
        for (h, t, p, rho, a, mu) in table {
            let air = air(h);
            let rel = |x: f64, y: f64| ((x - y) / y).abs();
            assert!(
                rel(air.temperature_k, t) < 5e-4,
                "T at {h}: {}",
                air.temperature_k
            );
            assert!(
                rel(air.pressure_pa, p) < 5e-4,
                "p at {h}: {}",
                air.pressure_pa
            );
            assert!(
                rel(air.density_kgm3, rho) < 5e-4,
                "rho at {h}: {}",
                air.density_kgm3
            );
            assert!(rel(air.speed_of_sound_mps, a) < 5e-4, "a at {h}");
            assert!(
                rel(air.viscosity_pas, mu) < 5e-4,
                "mu at {h}: {}",
                air.viscosity_pas
            );
        }
    }

    #[test]
    fn kinematic_viscosity_is_mu_over_rho() {
        let a = air(600.0);
        assert!((a.kinematic_viscosity_m2s - a.viscosity_pas / a.density_kgm3).abs() < 1e-18);
    }
}

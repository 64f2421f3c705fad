//! Wind (both phases): a steady directional 1-cosine gust over a height band plus a seeded random
//! wind drawn at knots in time. The planar model keeps the horizontal component along the flight
//! path only (x forward in the ground frame); the cross-track component leaves the plane.
//!
//! Direction convention (aerospace/meteorological): the angle the wind comes *from*, measured
//! from the flight direction. 0 deg is a headwind (the air moves aft, w_x = -A), 180 deg a
//! tailwind. A headwind adds to the extraction chute's airspeed.

use crate::rng;

/// Most knots a run keeps in its table (32 KiB); knots past it are computed when asked for,
/// with the same function, so the table changes only the cost, never a value.
pub const MAX_TABLE_KNOTS: usize = 4096;

#[derive(Debug, PartialEq)]
pub struct WindField {
    /// Gust plateau speed, m/s.
    pub gust_max_mps: f64,
    /// cos of the gust's from-direction.
    gust_dir_cos: f64,
    /// Top H of the gust band, m above ground.
    pub band_top_m: f64,
    /// Bound of the random amplitude, m/s.
    pub random_max_mps: f64,
    /// Knot spacing of the random wind, s.
    pub knot_spacing_s: f64,
    /// Seed of the random wind's knots.
    seed: u64,
    /// The run's knots 0, 1, ... (x-components, m/s), computed once when the field is made:
    /// every evaluation of the random wind would otherwise hash and take the cosine of two
    /// knots. Empty when there is no random wind.
    knots: Vec<f64>,
}

// By hand: the derived `clone_from` would allocate a new knot table instead of refilling the
// workspace's.
impl Clone for WindField {
    fn clone(&self) -> Self {
        let mut w = WindField::calm();
        w.clone_from(self);
        w
    }

    fn clone_from(&mut self, source: &Self) {
        self.gust_max_mps = source.gust_max_mps;
        self.gust_dir_cos = source.gust_dir_cos;
        self.band_top_m = source.band_top_m;
        self.random_max_mps = source.random_max_mps;
        self.knot_spacing_s = source.knot_spacing_s;
        self.seed = source.seed;
        self.knots.clone_from(&source.knots);
    }
}

impl Default for WindField {
    fn default() -> Self {
        WindField::calm()
    }
}

impl WindField {
    /// The field of one run, with a knot table covering `[0, horizon_s]` (the first
    /// [`MAX_TABLE_KNOTS`] knots at most).
    pub fn new(
        gust_max_mps: f64,
        gust_direction_deg: f64,
        band_top_m: f64,
        random_max_mps: f64,
        knot_spacing_s: f64,
        run_seed: u64,
    ) -> Self {
        let mut w = WindField {
            gust_max_mps: 0.0,
            gust_dir_cos: 1.0,
            band_top_m: 1.0,
            random_max_mps: 0.0,
            knot_spacing_s: 1.0,
            seed: 0,
            knots: Vec::new(),
        };
        w.reset(
            gust_max_mps,
            gust_direction_deg,
            band_top_m,
            random_max_mps,
            knot_spacing_s,
            run_seed,
            DEFAULT_HORIZON_S,
        );
        w
    }

    /// Re-make the field in place for another run (the knot table's buffer is reused, so a
    /// workspace's field allocates only when a run needs more knots than any before it).
    #[allow(clippy::too_many_arguments)]
    pub fn reset(
        &mut self,
        gust_max_mps: f64,
        gust_direction_deg: f64,
        band_top_m: f64,
        random_max_mps: f64,
        knot_spacing_s: f64,
        run_seed: u64,
        horizon_s: f64,
    ) {
        self.gust_max_mps = gust_max_mps;
        self.gust_dir_cos = gust_direction_deg.to_radians().cos();
        self.band_top_m = band_top_m;
        self.random_max_mps = random_max_mps;
        self.knot_spacing_s = knot_spacing_s;
        self.seed = rng::derive_seed(run_seed, rng::stream::WIND);
        self.knots.clear();
        if random_max_mps != 0.0 {
            // Knot k + 1 is read for t up to the horizon: floor(horizon / spacing) + 2 knots.
            let wanted = (horizon_s.max(0.0) / knot_spacing_s).floor() + 2.0;
            let count = if wanted < MAX_TABLE_KNOTS as f64 {
                wanted as usize
            } else {
                MAX_TABLE_KNOTS
            };
            for k in 0..count as u64 {
                let v = self.knot_computed(k);
                self.knots.push(v);
            }
        }
    }

    /// No wind at all.
    pub fn calm() -> Self {
        WindField::new(0.0, 0.0, 1.0, 0.0, 1.0, 0)
    }

    /// Whether the field is zero everywhere (no gust, no random wind).
    pub fn is_calm(&self) -> bool {
        self.gust_max_mps == 0.0 && self.random_max_mps == 0.0
    }

    /// Gust speed (magnitude) at height `h_m` above ground: the NASA 1-cosine shape, continuous.
    #[inline(always)]
    pub fn gust_speed(&self, h_m: f64) -> f64 {
        self.gust_max_mps * self.gust_shape(h_m)
    }

    /// The gust's shape at `h_m`: 0 up to H/4, 1/2 (1 - cos(pi (h - H/4) / (H/4))) up to H/2,
    /// 1 on the plateau up to 3H/4, 1/2 (1 + cos(pi (h - 3H/4) / (H/4))) up to H, 0 above.
    /// Written as one branch-free expression of the distance to the band's centre 5H/8 (the
    /// two ramps are mirror images), so the chain's per-node loop vectorizes.
    #[inline(always)]
    fn gust_shape(&self, h_m: f64) -> f64 {
        let q = 0.25 * self.band_top_m;
        let d = (h_m - 2.5 * q).abs();
        // x = 0 at the plateau's edge, 1 at the band's edge.
        let x = (d - 0.5 * q) * (1.0 / q);
        let xc = x.clamp(0.0, 1.0);
        // 1/2 (1 + cos(pi x)) = 1/2 - 1/2 sin(pi (x - 1/2)).
        let z = xc.mul_add(std::f64::consts::PI, -std::f64::consts::FRAC_PI_2);
        let ramp = 0.5 - 0.5 * sin_half_pi(z);
        if x <= 0.0 {
            1.0
        } else if x >= 1.0 {
            0.0
        } else {
            ramp
        }
    }

    /// x-component (ground frame, forward positive) of the random wind's knot `k`.
    fn knot_computed(&self, k: u64) -> f64 {
        let mut s = rng::derive_seed(self.seed, k);
        let amplitude = self.random_max_mps * rng::unit_f64(rng::splitmix64(&mut s));
        let from = std::f64::consts::TAU * rng::unit_f64(rng::splitmix64(&mut s));
        -amplitude * from.cos()
    }

    /// Knot `k`, from the table when it holds it.
    #[inline]
    fn knot(&self, k: u64) -> f64 {
        match self.knots.get(k as usize) {
            Some(&v) => v,
            None => self.knot_computed(k),
        }
    }

    /// x-component of the random wind at time `t_s` since the start of extraction: knots at
    /// k * spacing, joined by a cubic with zero end slopes (C1, never beyond the knot values,
    /// so the bound holds everywhere and RK4's stages see a smooth field).
    #[inline(always)]
    pub fn random_x(&self, t_s: f64) -> f64 {
        if self.random_max_mps == 0.0 {
            return 0.0;
        }
        let s = (t_s.max(0.0)) / self.knot_spacing_s;
        let k = s.floor();
        let f = s - k;
        let w = f * f * (3.0 - 2.0 * f);
        let (a, b) = (self.knot(k as u64), self.knot(k as u64 + 1));
        a + (b - a) * w
    }

    /// The gust's x-component at height `h_m`: `-gust_speed(h_m) cos(direction)`.
    #[inline(always)]
    pub fn gust_x(&self, h_m: f64) -> f64 {
        (-self.gust_max_mps * self.gust_dir_cos) * self.gust_shape(h_m)
    }

    /// `out[i] = velocity_x_given_random(h_m[i], random_x)` for every i (zipped: the loop
    /// vectorizes); without a gust every entry is the random wind.
    #[inline(always)]
    pub fn fill_velocity_x(&self, h_m: &[f64], random_x: f64, out: &mut [f64]) {
        if self.gust_max_mps == 0.0 {
            out.fill(random_x);
            return;
        }
        for (o, &h) in out.iter_mut().zip(h_m) {
            *o = self.velocity_x_given_random(h, random_x);
        }
    }

    /// Wind velocity x-component (ground frame, forward positive) at time `t_s` since the start
    /// of extraction and height `h_m` above ground. The vertical component is zero.
    pub fn velocity_x(&self, t_s: f64, h_m: f64) -> f64 {
        self.velocity_x_given_random(h_m, self.random_x(t_s))
    }

    /// [`WindField::velocity_x`] with the random part (`random_x(t_s)`, a function of time
    /// only) given: the chain's nodes share one instant, so phase 2 evaluates the random wind
    /// once per derivative, not once per node.
    #[inline(always)]
    pub fn velocity_x_given_random(&self, h_m: f64, random_x: f64) -> f64 {
        self.gust_x(h_m) + random_x
    }
}

/// sin z for |z| <= pi/2: its Taylor series to z^19 (the first omitted term is below
/// (pi/2)^21 / 21! = 2.6e-16, about the sum's rounding), evaluated by Horner's rule.
/// Hand-written rather than libm's `sin`: the chain evaluates the gust at every node and RK4
/// stage, and libm's call (argument reduction, branches) would not vectorize and was most of
/// a windy run's cost. Fused multiply-adds: one rounding each, the same whether the AVX2 + FMA
/// copy of the line step does them in hardware or the generic copy calls libm's `fma`
/// (correctly rounded), so the two agree bit for bit.
#[inline(always)]
fn sin_half_pi(z: f64) -> f64 {
    // 1 / (2k + 1)! for k = 1..=9.
    const C: [f64; 9] = [
        1.0 / 6.0,
        1.0 / 120.0,
        1.0 / 5040.0,
        1.0 / 362_880.0,
        1.0 / 39_916_800.0,
        1.0 / 6_227_020_800.0,
        1.0 / 1_307_674_368_000.0,
        1.0 / 355_687_428_096_000.0,
        1.0 / 121_645_100_408_832_000.0,
    ];
    // z (1 - z^2/3! + z^4/5! - ...) = z + z^3 (-1/3! + z^2 (1/5! + z^2 (-1/7! + ...))).
    let z2 = z * z;
    let mut p = -C[8];
    p = z2.mul_add(p, C[7]);
    p = z2.mul_add(p, -C[6]);
    p = z2.mul_add(p, C[5]);
    p = z2.mul_add(p, -C[4]);
    p = z2.mul_add(p, C[3]);
    p = z2.mul_add(p, -C[2]);
    p = z2.mul_add(p, C[1]);
    p = z2.mul_add(p, -C[0]);
    (z * z2).mul_add(p, z)
}

/// Knot horizon of [`WindField::new`]: enough for any run of the shipped scenarios' time
/// limits; later knots are computed when asked for.
const DEFAULT_HORIZON_S: f64 = 60.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gust_shape_is_continuous_and_hits_the_plateau() {
        let w = WindField::new(10.0, 0.0, 600.0, 0.0, 1.0, 1);
        assert_eq!(w.gust_speed(100.0), 0.0);
        assert_eq!(w.gust_speed(150.0), 0.0);
        assert!((w.gust_speed(225.0) - 5.0).abs() < 1e-12); // half way up the rise
        assert!((w.gust_speed(300.0) - 10.0).abs() < 1e-12);
        assert_eq!(w.gust_speed(400.0), 10.0);
        assert!((w.gust_speed(525.0) - 5.0).abs() < 1e-12);
        assert!(w.gust_speed(600.0).abs() < 1e-12); // the seed's release height: zero
                                                    // Continuity at each breakpoint.
        for h in [150.0, 300.0, 450.0, 600.0] {
            let d = (w.gust_speed(h + 1e-9) - w.gust_speed(h - 1e-9)).abs();
            assert!(d < 1e-6, "jump {d} at {h}");
        }
    }

    #[test]
    fn sine_series_matches_libm_to_an_ulp_or_two() {
        // The series' truncation (1.2e-18) is below the rounding of its 11 terms; each term
        // adds at most half an ulp of the partial sum, so a few ulps of 1 bound the difference.
        let mut worst = 0.0f64;
        for i in 0..=100_000 {
            let z = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * i as f64 / 1e5;
            worst = worst.max((sin_half_pi(z) - z.sin()).abs());
        }
        assert!(worst <= 4.0 * f64::EPSILON, "worst {worst:e}");
    }

    #[test]
    fn gust_shape_matches_the_cosine_formula() {
        // The branch-free shape against the piecewise 1-cosine written out with libm's cos.
        for big_h in [600.0, 1200.0, 3333.0] {
            let w = WindField::new(7.5, 0.0, big_h, 0.0, 1.0, 1);
            let q = big_h / 4.0;
            let pi = std::f64::consts::PI;
            for i in 0..=20_000 {
                let h = -10.0 + (big_h + 20.0) * i as f64 / 2e4;
                let exact = if h <= q || h > big_h {
                    0.0
                } else if h <= 2.0 * q {
                    0.5 * 7.5 * (1.0 - (pi * (h - q) / q).cos())
                } else if h <= 3.0 * q {
                    7.5
                } else {
                    0.5 * 7.5 * (1.0 + (pi * (h - 3.0 * q) / q).cos())
                };
                let d = (w.gust_speed(h) - exact).abs();
                // A few ulps of the plateau speed (the shape's argument is formed differently).
                assert!(d <= 8.0 * f64::EPSILON * 7.5, "H {big_h} h {h}: {d:e}");
            }
        }
    }

    #[test]
    fn headwind_blows_aft() {
        let w = WindField::new(10.0, 0.0, 1200.0, 0.0, 1.0, 1);
        assert!((w.velocity_x(0.0, 600.0) + 10.0).abs() < 1e-12);
        let w = WindField::new(10.0, 180.0, 1200.0, 0.0, 1.0, 1);
        assert!((w.velocity_x(0.0, 600.0) - 10.0).abs() < 1e-12);
    }

    #[test]
    fn random_wind_is_bounded_deterministic_and_seeded() {
        let a = WindField::new(0.0, 0.0, 600.0, 1.0, 0.5, 42);
        let b = WindField::new(0.0, 0.0, 600.0, 1.0, 0.5, 42);
        let c = WindField::new(0.0, 0.0, 600.0, 1.0, 0.5, 43);
        let mut differs = false;
        for i in 0..2000 {
            let t = i as f64 * 0.01;
            let v = a.random_x(t);
            assert!(v.abs() < 1.0);
            assert_eq!(v.to_bits(), b.random_x(t).to_bits());
            differs |= v != c.random_x(t);
        }
        assert!(differs);
    }

    #[test]
    fn knot_table_changes_no_value() {
        // A table of 3 knots (horizon 1 s), the default one and one refilled in place from a
        // calm field: the same bits at every time, inside and past the short table.
        let long = WindField::new(0.0, 0.0, 600.0, 0.7, 0.5, 11);
        let mut short = WindField::calm();
        short.reset(0.0, 0.0, 600.0, 0.7, 0.5, 11, 1.0);
        assert_eq!(short.knots.len(), 4);
        assert!(long.knots.len() > 100);
        for i in 0..5000 {
            let t = i as f64 * 0.013;
            assert_eq!(long.random_x(t).to_bits(), short.random_x(t).to_bits());
            assert_eq!(long.knot(i).to_bits(), long.knot_computed(i).to_bits());
        }
        let mut copy = WindField::calm();
        copy.clone_from(&long);
        assert_eq!(copy, long);
    }

    #[test]
    fn random_wind_passes_through_knots_and_is_c1() {
        let a = WindField::new(0.0, 0.0, 600.0, 1.0, 0.5, 9);
        for k in 0..10u64 {
            let t = k as f64 * 0.5;
            assert!((a.random_x(t) - a.knot(k)).abs() < 1e-15);
            // zero slope at knots: one-sided differences of O(h^2)
            let h = 1e-6;
            let slope = (a.random_x(t + h) - a.random_x(t)) / h;
            assert!(slope.abs() < 1e-4, "slope {slope}");
        }
    }
}

//! The Saltelli design (`sampler = "saltelli"`): N base points of an Owen-scrambled Sobol'
//! sequence in 2d dimensions; the first d coordinates of point k form row k of matrix A, the
//! last d row k of B. Base point k takes the runs k*s .. k*s + s - 1 (s = d + 2, or 2d + 2 with
//! `second_order = true`) in the order A, AB_1 .. AB_d, [BA_1 .. BA_d], B, where AB_i is A with
//! column i from B and BA_i is B with column i from A: SALib's `sobol.sample` order, so its
//! `sobol.analyze` reads the outputs in run_id order.
//!
//! A run's point is a pure function of (seed, run_id) like every sampler's: the digits below
//! 2^-32 come from a stream of the base point (not of the run), so A, B and every AB_i of one base
//! point share their coordinates bit for bit.

use rand::RngCore;

use crate::campaign::unit_cube::{open_unit, owen_scramble, sobol_u32, SOBOL_MAX_DIMS};
use crate::rng;
use crate::sensitivity::sobol::Layout;

const SCRAMBLE_KEY: u64 = 0x5341_4C54_0000_0000;
const FILL_KEY: u64 = 0x5341_4C46_0000_0000;

/// Most inputs of a Saltelli design (2d Sobol' dimensions).
pub const MAX_INPUTS: usize = SOBOL_MAX_DIMS / 2;

/// One Saltelli design.
#[derive(Clone, Debug, PartialEq)]
pub struct Design {
    pub layout: Layout,
    pub base_points: u64,
    scramble_seeds: Vec<u32>,
    fill_seed: u64,
}

impl Design {
    pub fn new(layout: Layout, base_points: u64, seed: u64) -> Design {
        Design {
            layout,
            base_points,
            scramble_seeds: (0..2 * layout.d)
                .map(|k| rng::derive_seed(seed, SCRAMBLE_KEY + k as u64) as u32)
                .collect(),
            fill_seed: rng::derive_seed(seed, FILL_KEY),
        }
    }

    /// Runs of the design: N (d + 2), or N (2d + 2).
    pub fn runs(&self) -> u64 {
        self.base_points * self.layout.stride() as u64
    }

    /// The runs of a design with `base_points` base points and `layout`, if it fits in u64.
    pub fn runs_for(layout: Layout, base_points: u64) -> Option<u64> {
        base_points.checked_mul(layout.stride() as u64)
    }

    /// Coordinate `dim` (of 2d) of base point k, in the open unit interval.
    fn coordinate(&self, k: u64, dim: usize, fill: &mut impl RngCore) -> f64 {
        let x = owen_scramble(sobol_u32(k as u32, dim), self.scramble_seeds[dim]);
        // The fill's bits below 2^-32 (53-bit open uniform scaled into one 2^-32 cell).
        (x as f64 + open_unit(fill.next_u64())) * (1.0 / 4_294_967_296.0)
    }

    /// The unit-cube point of `run_id` (d coordinates).
    pub fn unit_point(&self, run_id: u64, out: &mut [f64]) {
        let d = self.layout.d;
        debug_assert_eq!(out.len(), d);
        let s = self.layout.stride() as u64;
        let (k, j) = (run_id / s, (run_id % s) as usize);
        let mut fill = rng::xoshiro(rng::derive_seed(self.fill_seed, k));
        // Draw A's then B's coordinates in order, so each has one value per base point.
        let mut a = [0.0; MAX_INPUTS];
        let mut b = [0.0; MAX_INPUTS];
        for i in 0..d {
            a[i] = self.coordinate(k, i, &mut fill);
        }
        for i in 0..d {
            b[i] = self.coordinate(k, d + i, &mut fill);
        }
        let from_b = |i: usize| -> bool {
            if j == 0 {
                false
            } else if j <= d {
                i == j - 1
            } else if j <= 2 * d && self.layout.second_order {
                i != j - 1 - d
            } else {
                true
            }
        };
        for (i, u) in out.iter_mut().enumerate() {
            *u = if from_b(i) { b[i] } else { a[i] };
        }
    }

    /// The design's structure for the file metadata (`airdrop.saltelli`).
    pub fn metadata_json(&self) -> serde_json::Value {
        serde_json::json!({
            "base_points": self.base_points,
            "inputs": self.layout.d,
            "second_order": self.layout.second_order,
            "runs_per_base_point": self.layout.stride(),
            "order": if self.layout.second_order { "A, AB_1..AB_d, BA_1..BA_d, B" } else { "A, AB_1..AB_d, B" },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_share_a_and_b_columns_bit_for_bit() {
        let layout = Layout {
            d: 3,
            second_order: true,
        };
        let design = Design::new(layout, 16, 5);
        let s = layout.stride() as u64;
        assert_eq!(s, 8);
        assert_eq!(design.runs(), 128);
        let mut p = vec![vec![0.0; 3]; 8];
        for k in [0u64, 1, 15] {
            for (j, row) in p.iter_mut().enumerate() {
                design.unit_point(k * s + j as u64, row);
            }
            let (a, b) = (&p[0], &p[7]);
            for i in 0..3 {
                assert_ne!(a[i], b[i]);
                for c in 0..3 {
                    // AB_i: column i from B; BA_i: column i from A.
                    let ab = if c == i { b[c] } else { a[c] };
                    let ba = if c == i { a[c] } else { b[c] };
                    assert_eq!(p[1 + i][c].to_bits(), ab.to_bits());
                    assert_eq!(p[4 + i][c].to_bits(), ba.to_bits());
                }
            }
        }
    }

    #[test]
    fn base_points_are_stratified_in_every_dimension() {
        // 2^m points of a scrambled Sobol' sequence put exactly one point in each interval
        // [i/2^m, (i+1)/2^m) of every coordinate.
        let layout = Layout {
            d: 4,
            second_order: false,
        };
        let design = Design::new(layout, 64, 9);
        let s = layout.stride() as u64;
        let mut u = vec![0.0; 4];
        let mut seen_a = vec![[false; 64]; 4];
        let mut seen_b = vec![[false; 64]; 4];
        for k in 0..64 {
            design.unit_point(k * s, &mut u);
            for i in 0..4 {
                seen_a[i][(u[i] * 64.0) as usize] = true;
            }
            design.unit_point(k * s + s - 1, &mut u);
            for i in 0..4 {
                seen_b[i][(u[i] * 64.0) as usize] = true;
            }
        }
        assert!(seen_a.iter().chain(&seen_b).all(|d| d.iter().all(|&x| x)));
    }
}

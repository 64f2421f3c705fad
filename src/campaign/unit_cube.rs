//! The unit interval and the Sobol' sequence, below every sampler: a uniform in (0, 1) from
//! random bits, Kensler's hashed permutation (the LHS strata), Owen scrambling and the Sobol'
//! points of the embedded Joe-Kuo direction numbers, and the limits they set on a design.

use std::sync::OnceLock;

/// Number of Sobol dimensions available (the embedded Joe-Kuo table).
pub const SOBOL_MAX_DIMS: usize = 256;
/// Largest number of runs of a campaign (LHS and Sobol index runs with 32 bits).
pub const MAX_DESIGN_RUNS: u64 = u32::MAX as u64;

/// The smallest uniform the samplers feed to a quantile function (one 53-bit ulp).
pub const U_MIN: f64 = 1.0 / (1u64 << 53) as f64;

/// 2^-32: the value of the lowest bit of a 32-bit fraction.
pub const TWO_POW_M32: f64 = 1.0 / 4_294_967_296.0;

/// A uniform in the open interval (0, 1) from 53 random bits.
pub fn open_unit(bits: u64) -> f64 {
    ((bits >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// Kensler's hashed permutation of [0, l) (Pixar tech memo 13-01, "Correlated Multi-Jittered
/// Sampling"): every step is a bijection of the low bits, and cycle walking restricts it to
/// [0, l), so the result is a permutation for every key `p`.
pub fn permute(mut i: u32, l: u32, p: u32) -> u32 {
    debug_assert!(l >= 1 && i < l);
    let mut w = l - 1;
    w |= w >> 1;
    w |= w >> 2;
    w |= w >> 4;
    w |= w >> 8;
    w |= w >> 16;
    loop {
        i ^= p;
        i = i.wrapping_mul(0xe170_893d);
        i ^= p >> 16;
        i ^= (i & w) >> 4;
        i ^= p >> 8;
        i = i.wrapping_mul(0x0929_eb3f);
        i ^= p >> 23;
        i ^= (i & w) >> 1;
        i = i.wrapping_mul(1 | (p >> 27));
        i = i.wrapping_mul(0x6935_fa69);
        i ^= (i & w) >> 11;
        i = i.wrapping_mul(0x74dc_b303);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0x9e50_1cc3);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0xc860_a3df);
        i &= w;
        i ^= i >> 5;
        if i < l {
            break;
        }
    }
    ((i as u64 + p as u64) % l as u64) as u32
}

/// Owen (nested uniform) scrambling of a 32-bit fraction: a hash in which each bit depends only
/// on the bits below it, applied to the bit-reversed value, so each digit is flipped by a function
/// of the digits above it only (Burley 2020; hash constants from Vegard's "better LK hash").
pub fn owen_scramble(x: u32, seed: u32) -> u32 {
    let mut v = x.reverse_bits();
    v ^= v.wrapping_mul(0x3d20_adea);
    v = v.wrapping_add(seed);
    v = v.wrapping_mul((seed >> 16) | 1);
    v ^= v.wrapping_mul(0x0552_6c56);
    v ^= v.wrapping_mul(0x53a2_2864);
    v.reverse_bits()
}

/// The 32 direction numbers of each Sobol dimension (dimension 0: van der Corput).
fn sobol_directions() -> &'static Vec<[u32; 32]> {
    static TABLE: OnceLock<Vec<[u32; 32]>> = OnceLock::new();
    TABLE.get_or_init(|| {
        const TEXT: &str = include_str!("new-joe-kuo-6.256.txt");
        let mut out = Vec::with_capacity(SOBOL_MAX_DIMS);
        let mut v0 = [0u32; 32];
        for (i, v) in v0.iter_mut().enumerate() {
            *v = 1 << (31 - i);
        }
        out.push(v0);
        // Joe & Kuo's construction: v_i = m_i 2^(32-i) for i <= s, then the recurrence of the
        // primitive polynomial with coefficients a.
        for line in TEXT.lines().skip(1) {
            if out.len() == SOBOL_MAX_DIMS {
                break;
            }
            let nums: Vec<u32> = line
                .split_whitespace()
                .map(|t| t.parse().expect("direction-number table is numeric"))
                .collect();
            let (s, a, m) = (nums[1] as usize, nums[2], &nums[3..]);
            let mut v = [0u32; 32];
            for i in 0..s.min(32) {
                v[i] = m[i] << (31 - i);
            }
            for i in s..32 {
                v[i] = v[i - s] ^ (v[i - s] >> s);
                for k in 1..s {
                    if (a >> (s - 1 - k)) & 1 == 1 {
                        v[i] ^= v[i - k];
                    }
                }
            }
            out.push(v);
        }
        assert_eq!(
            out.len(),
            SOBOL_MAX_DIMS,
            "the embedded table has 256 dimensions"
        );
        out
    })
}

/// Coordinate `dim` of Sobol point `index` (plain, index order), as a 32-bit fraction.
pub fn sobol_u32(index: u32, dim: usize) -> u32 {
    let v = &sobol_directions()[dim];
    let mut x = 0u32;
    let mut i = index;
    let mut j = 0;
    while i != 0 {
        if i & 1 == 1 {
            x ^= v[j];
        }
        i >>= 1;
        j += 1;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permute_is_a_bijection() {
        for l in [1u32, 2, 3, 7, 8, 9, 100, 255, 256, 257, 1000, 4097] {
            for p in [0u32, 1, 0xdead_beef, 12345] {
                let mut seen = vec![false; l as usize];
                for i in 0..l {
                    let j = permute(i, l, p);
                    assert!(j < l);
                    assert!(!seen[j as usize], "l {l} p {p}: {j} twice");
                    seen[j as usize] = true;
                }
            }
        }
    }

    /// First points of the 2-D Sobol sequence in index (not Gray-code) order, worked by hand
    /// from the direction numbers: dimension 1 is van der Corput (0, 1/2, 1/4, 3/4, 1/8);
    /// dimension 2 has v = 1/2, 3/4, 5/8, so 0, 1/2, 3/4, 1/2 xor 3/4 = 1/4, 5/8.
    #[test]
    fn sobol_first_points() {
        let f = |x: u32| x as f64 * TWO_POW_M32;
        let d0: Vec<f64> = (0..5).map(|i| f(sobol_u32(i, 0))).collect();
        let d1: Vec<f64> = (0..5).map(|i| f(sobol_u32(i, 1))).collect();
        assert_eq!(d0, vec![0.0, 0.5, 0.25, 0.75, 0.125]);
        assert_eq!(d1, vec![0.0, 0.5, 0.75, 0.25, 0.625]);
    }

    #[test]
    fn owen_scramble_is_a_nested_permutation() {
        // Scrambling keeps every dyadic interval of width 2^-k onto one of the same width:
        // the top k bits of the result depend only on the top k bits of the input.
        for seed in [1u32, 0x1234_5678, 0xffff_ffff] {
            for k in [1u32, 3, 8] {
                let mask = !0u32 << (32 - k);
                for x in [0u32, 0x8000_0000, 0x1234_5678, 0xdead_beef] {
                    let a = owen_scramble(x, seed) & mask;
                    let b = owen_scramble((x & mask) | (!mask & 0x5555_5555), seed) & mask;
                    assert_eq!(a, b, "seed {seed} k {k} x {x:x}");
                }
            }
        }
    }
}

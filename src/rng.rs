//! Seed derivation. A run's randomness is a pure function of (campaign seed, run id): SplitMix64
//! expands the pair into the 256-bit state of a Xoshiro256++ stream, and sub-streams (the random
//! wind, the sampler) are keyed the same way, so nothing depends on thread count or run order.
//! SplitMix64 is hand-written (six lines) because it is the seeding function the Xoshiro authors
//! specify and rand's `seed_from_u64` uses a different expander.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// One step of SplitMix64 (Steele, Lea, Flood 2014).
pub fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A 64-bit seed for sub-stream `stream` of `seed` (mixes both through SplitMix64).
pub fn derive_seed(seed: u64, stream: u64) -> u64 {
    let mut s = seed ^ splitmix64(&mut stream.wrapping_mul(0xD1B5_4A32_D192_ED03));
    splitmix64(&mut s)
}

/// The run seed of `run_id` in a campaign with `campaign_seed`.
pub fn run_seed(campaign_seed: u64, run_id: u64) -> u64 {
    derive_seed(campaign_seed, run_id)
}

/// A Xoshiro256++ generator whose state is four SplitMix64 outputs of `seed`.
pub fn xoshiro(seed: u64) -> Xoshiro256PlusPlus {
    let mut s = seed;
    let mut bytes = [0u8; 32];
    for chunk in bytes.chunks_exact_mut(8) {
        chunk.copy_from_slice(&splitmix64(&mut s).to_le_bytes());
    }
    Xoshiro256PlusPlus::from_seed(bytes)
}

/// Sub-stream identifiers, so independent uses of one run seed never share numbers.
pub mod stream {
    /// Knots of the random wind.
    pub const WIND: u64 = 1;
    /// Campaign sampler draws for one run.
    pub const SAMPLER: u64 = 2;
}

/// Uniform in [0, 1) from 53 random bits.
pub fn unit_f64(bits: u64) -> f64 {
    (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference outputs of SplitMix64 seeded with 1234567 (from the reference C code).
    #[test]
    fn splitmix64_reference_values() {
        let mut s = 1_234_567u64;
        assert_eq!(splitmix64(&mut s), 6_457_827_717_110_365_317);
        assert_eq!(splitmix64(&mut s), 3_203_168_211_198_807_973);
        assert_eq!(splitmix64(&mut s), 9_817_491_932_198_370_423);
    }

    #[test]
    fn derived_seeds_differ_by_stream_and_run() {
        assert_ne!(derive_seed(7, 1), derive_seed(7, 2));
        assert_ne!(run_seed(7, 0), run_seed(7, 1));
        assert_ne!(run_seed(7, 0), run_seed(8, 0));
        assert_eq!(run_seed(7, 3), run_seed(7, 3));
    }
}

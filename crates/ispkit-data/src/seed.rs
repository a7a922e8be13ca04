//! The seeds of a campaign and the random generator of a seed: fixed
//! formulas, stable across versions of ispkit and of its dependencies, so
//! that a seed gives the same numbers on any machine and any thread count.
//! The simulator draws every experiment's environment and noise from them;
//! identification seeds its searches (GA, DE, ES) and its signals with them.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;

pub(crate) const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// The SplitMix64 output function (Steele, Lea & Flood 2014), a bijection of `u64`.
#[inline]
const fn splitmix64_mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of experiment `index` (0, 1, ...) of a campaign with `base_seed`.
///
/// `seed = mix(mix(base_seed) + (index + 1) · γ)` (wrapping), with `mix` the
/// SplitMix64 output function and `γ = 0x9E3779B97F4A7C15`: the `index`-th
/// output of a SplitMix64 generator whose state starts at `mix(base_seed)`,
/// computed directly. Distinct for every index of one base (both steps are
/// bijections); a fixed formula, stable across versions of ispkit and its
/// dependencies.
pub const fn experiment_seed(base_seed: u64, index: u64) -> u64 {
    let state = splitmix64_mix(base_seed);
    splitmix64_mix(state.wrapping_add(index.wrapping_add(1).wrapping_mul(GOLDEN_GAMMA)))
}

/// A ChaCha8 generator for `seed`, keyed by the first four outputs of
/// SplitMix64 seeded with `seed` (little-endian), stream 0. Fixed formula, so
/// independent of `rand_core`'s `seed_from_u64` algorithm.
pub fn rng(seed: u64) -> ChaCha8Rng {
    let mut key = [0u8; 32];
    let mut state = seed;
    for chunk in key.chunks_exact_mut(8) {
        state = state.wrapping_add(GOLDEN_GAMMA);
        chunk.copy_from_slice(&splitmix64_mix(state).to_le_bytes());
    }
    ChaCha8Rng::from_seed(key)
}

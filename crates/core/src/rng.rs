//! Reproducible random streams.
//!
//! Every random number in the pipeline comes from a stream derived by hashing
//! `(seed, stage, index)`: a stage never shares a generator across threads, so the result
//! does not depend on the number of threads or on scheduling. Never seed from entropy.

use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

/// The generator used everywhere (fast, small state, stable algorithm).
pub type Rng = Pcg64Mcg;

/// SplitMix64 finaliser: a good 64-bit mixing function.
#[inline]
pub fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A 64-bit key from a stage name (FNV-1a), so streams of different stages differ.
pub const fn stage_key(stage: &str) -> u64 {
    fnv1a(stage.as_bytes())
}

/// FNV-1a, 64 bits: a stable content hash (checkpoints' checksums, `--resume`'s
/// fingerprints), not for security.
pub const fn fnv1a(b: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut i = 0;
    while i < b.len() {
        h ^= b[i] as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01B3);
        i += 1;
    }
    h
}

/// The stream for item `index` of `stage` under the run's `seed`.
pub fn stream(seed: u64, stage: &str, index: u64) -> Rng {
    let s = mix64(seed ^ mix64(stage_key(stage) ^ mix64(index)));
    let s2 = mix64(s ^ 0x5851_F42D_4C95_7F2D);
    Rng::from_seed(((s as u128) << 64 | s2 as u128).to_le_bytes())
}

/// A uniform hash of `(seed, stage, index)` in `[0, 1)`, for stateless per-item randomness.
pub fn hash01(seed: u64, stage: &str, index: u64) -> f64 {
    (mix64(seed ^ mix64(stage_key(stage) ^ mix64(index))) >> 11) as f64
        * (1.0 / (1u64 << 53) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: u64 = stream(7, "accumulate", 3).random();
        let b: u64 = stream(7, "accumulate", 3).random();
        let c: u64 = stream(7, "accumulate", 4).random();
        let d: u64 = stream(7, "render", 3).random();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
        let h = hash01(1, "x", 2);
        assert!((0.0..1.0).contains(&h));
    }
}

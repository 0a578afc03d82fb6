//! Random streams derived from (seed, stream name), never from time or thread.
//!
//! Each sensor and each noise source draws from its own stream, so adding a draw to one
//! sensor does not shift the noise of another, and seed `k` gives every cell of a sweep
//! the same noise (common random numbers).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The generator behind every stream: ChaCha8, portable and reproducible bit for bit.
pub type Stream = ChaCha8Rng;

/// FNV-1a over the name, then SplitMix64 mixing with the seed: a stable 64-bit key.
fn stream_key(seed: u64, name: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.as_bytes() {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    let mut z = seed ^ h;
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A seed derived from a base seed and a run seed, for a named purpose.
pub fn derive_seed(base: u64, run_seed: u64, name: &str) -> u64 {
    stream_key(base ^ stream_key(run_seed, name), name)
}

/// The stream called `name` of run seed `seed`.
pub fn stream(seed: u64, name: &str) -> Stream {
    ChaCha8Rng::seed_from_u64(stream_key(seed, name))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: Vec<u64> = stream(7, "gps").random_iter().take(4).collect();
        let b: Vec<u64> = stream(7, "gps").random_iter().take(4).collect();
        let c: Vec<u64> = stream(7, "gyro").random_iter().take(4).collect();
        let d: Vec<u64> = stream(8, "gps").random_iter().take(4).collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
    }

    #[test]
    fn stream_keys_are_pinned() {
        // A change here changes every result ever published with paddysim: bump on purpose.
        // The values were computed independently (FNV-1a + SplitMix64 written in Python).
        assert_eq!(stream_key(0, ""), 0xc381_7c01_6ba4_ff30);
        assert_eq!(stream_key(7, "gps"), 0x552b_af4f_da1d_980f);
    }
}

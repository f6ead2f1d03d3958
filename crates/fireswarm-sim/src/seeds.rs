//! Named random streams from one seed: every consumer of randomness derives its own seed
//! from the run seed and a stream name, so adding a stream never shifts another.

/// A 64-bit seed for stream `name` of run `seed` (FNV-1a of the name, mixed with SplitMix64).
pub fn derive(seed: u64, name: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    splitmix64(seed ^ splitmix64(h))
}

/// The SplitMix64 finaliser (Steele et al., 2014).
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_differ_by_name_and_seed_and_are_stable() {
        assert_ne!(derive(1, "eval"), derive(1, "train"));
        assert_ne!(derive(1, "eval"), derive(2, "eval"));
        assert_eq!(derive(7, "eval"), derive(7, "eval"));
    }
}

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

    /// The first output of SplitMix64 seeded with 0 and 1, as published with the reference
    /// implementation (Vigna's `splitmix64.c`): the finaliser is the published one.
    #[test]
    fn splitmix64_matches_the_reference_sequence() {
        assert_eq!(splitmix64(0), 0xe220_a839_7b1d_cdaf);
        assert_eq!(splitmix64(1), 0x910a_2dec_8902_5cc1);
    }

    /// Pinned stream seeds: a change here reseeds every run, so it must be deliberate
    /// (values computed independently of this code, from the definition above).
    #[test]
    fn derived_seeds_are_pinned() {
        assert_eq!(derive(0, "eval"), 0x8dc4_5cb0_7a5d_d690);
        assert_eq!(derive(1, "train"), 0x8d07_2425_54d0_5788);
        assert_eq!(derive(42, "fleet"), 0x11f3_d23e_f1e4_ebc5);
        assert_eq!(derive(7, ""), 0x51d2_c1fa_2d95_49f9);
    }

    #[test]
    fn streams_differ_by_name_and_seed() {
        assert_ne!(derive(1, "eval"), derive(1, "train"));
        assert_ne!(derive(1, "eval"), derive(2, "eval"));
    }
}

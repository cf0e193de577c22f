//! A tiny deterministic random source (SplitMix64), so that generated data depends on the seed
//! alone and not on a crate version or platform.

/// SplitMix64 (Steele, Lea and Flood 2014): 64 bits of state, passes BigCrush, and every seed,
/// zero included, gives a good stream.
#[derive(Clone, Debug)]
pub(crate) struct SplitMix64(u64);

impl SplitMix64 {
    pub(crate) fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub(crate) fn unit(&mut self) -> f32 {
        // The top 24 bits fill an f32 mantissa exactly.
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// A bell-shaped (triangular) value with standard deviation 0.5, bounded by ±1.23: bounded,
    /// so that a variation never produces an implausible gait.
    pub(crate) fn symmetric(&mut self) -> f32 {
        (self.unit() + self.unit() - 1.0) * 1.224_745
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_reference_stream() {
        // First outputs of SplitMix64 seeded with 1234567 (from the reference C code).
        let mut r = SplitMix64::new(1_234_567);
        assert_eq!(r.next_u64(), 6_457_827_717_110_365_317);
        assert_eq!(r.next_u64(), 3_203_168_211_198_807_973);
    }

    #[test]
    fn values_stay_in_range() {
        let mut r = SplitMix64::new(7);
        let mut sum = 0.0;
        for _ in 0..10_000 {
            let u = r.unit();
            assert!((0.0..1.0).contains(&u));
            let s = r.symmetric();
            assert!((-1.23..=1.23).contains(&s));
            sum += s;
        }
        assert!((sum / 10_000.0f32).abs() < 0.05);
    }
}

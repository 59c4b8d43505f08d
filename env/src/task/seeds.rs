//! The stream of episode seeds of one environment: seeded once (Gymnasium's
//! `reset(seed=...)`), then each reset takes the next seed. Its whole state is two integers, so
//! it pickles and a batch of environments reproduces single ones exactly.

use serde::Serialize;

/// A counter-based stream of episode seeds: episode `k` after seeding with `base` gets
/// `splitmix64(base, k)`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct EpisodeSeeds {
    /// The seed given at the last seeding.
    pub base: u64,
    /// Episodes drawn since.
    pub drawn: u64,
}

impl EpisodeSeeds {
    /// A stream seeded with `base`.
    pub fn new(base: u64) -> Self {
        Self { base, drawn: 0 }
    }

    /// The next episode seed.
    pub fn next_seed(&mut self) -> u64 {
        let k = self.drawn;
        self.drawn += 1;
        splitmix64(self.base ^ splitmix64(k.wrapping_add(0x6861_6d6d_6572)))
    }
}

/// SplitMix64's output function of `x` (Steele, Lea and Flood 2014): a bijective mix.
fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_repeat_and_differ() {
        let (mut a, mut b, mut c) = (
            EpisodeSeeds::new(1),
            EpisodeSeeds::new(1),
            EpisodeSeeds::new(2),
        );
        let xa: Vec<u64> = (0..4).map(|_| a.next_seed()).collect();
        let xb: Vec<u64> = (0..4).map(|_| b.next_seed()).collect();
        let xc: Vec<u64> = (0..4).map(|_| c.next_seed()).collect();
        assert_eq!(xa, xb);
        assert_ne!(xa, xc);
        assert_eq!(a.drawn, 4);
        let mut all = xa.clone();
        all.dedup();
        assert_eq!(all.len(), 4);
    }
}

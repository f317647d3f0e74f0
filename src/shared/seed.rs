//! The one seeding rule: every random stream of wvb is a pure function of documented integers.
//!
//! A stream is named by a base seed, a purpose tag and an index, and its seed is
//!
//! `derive(base, tag, index) = splitmix64(splitmix64(base ^ tag) ^ index · 0xD6E8_FEB8_6659_FD93)`
//!
//! (wrapping arithmetic; `splitmix64` is Steele, Lea & Flood's SplitMix64 step: add
//! 0x9E37_79B9_7F4A_7C15, then the mix). Every generator is `ChaCha8Rng::seed_from_u64(seed)`
//! ([`rng`]). Sample `i` of a campaign with seed `S` draws
//! - its recorded seed (the `seed` column) from `derive(S, SAMPLE, i)`,
//! - its traffic window from `derive(S, TRAFFIC, i)`,
//! - its road roughness from `derive(S, ROUGHNESS, i)`,
//! - its turbulent wind from `derive(S, WIND, i)`,
//! - its random mean wind speed (`[campaign.wind] distribution`) from `derive(S, WIND_SPEED, i)`,
//! - its railway track irregularity from `derive(S, TRACK, i)`,
//! - its rail traffic (`[rail_traffic]`: entry times, compositions, speeds) from
//!   `derive(S, RAIL_TRAFFIC, i)`,
//!
//! so the streams of one sample never coincide, and every result is a function of (S, i) alone,
//! whatever the thread count, the order or the sharding. Sub-streams of a derived seed (the lanes
//! of a generated window, the rows of a record file completed from templates) use
//! [`substream`]`(seed, k) = derive(seed, 0, k)`.
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Purpose tag of a sample's recorded seed.
pub const SAMPLE: u64 = 0;
/// Purpose tag of a sample's traffic window ("TRAFFIC\0" in ASCII).
pub const TRAFFIC: u64 = 0x5452_4146_4649_4300;
/// Purpose tag of a sample's road roughness ("ROUGHNES" in ASCII).
pub const ROUGHNESS: u64 = 0x524f_5547_484e_4553;
/// Purpose tag of a sample's turbulent wind ("WINDFLD\0" in ASCII).
pub const WIND: u64 = 0x5749_4e44_464c_4400;
/// Purpose tag of a sample's random mean wind speed ("WINDSPD\0" in ASCII).
pub const WIND_SPEED: u64 = 0x5749_4e44_5350_4400;
/// Purpose tag of a sample's railway track irregularity ("TRACKIRR" in ASCII).
pub const TRACK: u64 = 0x5452_4143_4b49_5252;
/// Purpose tag of a sample's rail traffic ("RAILTRFC" in ASCII).
pub const RAIL_TRAFFIC: u64 = 0x5241_494c_5452_4643;

/// SplitMix64: one step of the generator started at `x` (a bijective 64-bit mix).
#[inline]
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of stream (`base`, `tag`, `index`) (see the module documentation).
#[inline]
pub fn derive(base: u64, tag: u64, index: u64) -> u64 {
    splitmix64(splitmix64(base ^ tag) ^ index.wrapping_mul(0xD6E8_FEB8_6659_FD93))
}

/// Sub-stream `k` of an already derived seed.
#[inline]
pub fn substream(seed: u64, k: u64) -> u64 {
    derive(seed, 0, k)
}

/// The generator of a seed (used by every random stream of wvb).
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_differ_by_purpose_and_index() {
        let s = 7;
        let seeds = [
            derive(s, SAMPLE, 0),
            derive(s, TRAFFIC, 0),
            derive(s, ROUGHNESS, 0),
            derive(s, WIND, 0),
            derive(s, WIND_SPEED, 0),
            derive(s, TRACK, 0),
            derive(s, RAIL_TRAFFIC, 0),
            derive(s, SAMPLE, 1),
        ];
        for i in 0..seeds.len() {
            for j in 0..i {
                assert_ne!(seeds[i], seeds[j]);
            }
        }
        // the documented formula, spelt out
        let k = 0xD6E8_FEB8_6659_FD93u64;
        assert_eq!(
            derive(s, TRAFFIC, 3),
            splitmix64(splitmix64(s ^ TRAFFIC) ^ 3u64.wrapping_mul(k))
        );
        // SplitMix64 of 0 (reference value of the published generator)
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
    }
}

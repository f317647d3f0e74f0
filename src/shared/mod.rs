//! The ground floor: words and rules that every layer of the pipeline shares. Nothing here
//! depends on any other wvb module.
//!
//! - [`GRAVITY`], [`DEFAULT_TRACK_WIDTH_M`]: physical constants and defaults used by several layers.
//! - [`Direction`]: the direction of travel along the deck axis.
//! - [`civil`]: civil dates (days since 1970-01-01) and UTC time stamps.
//! - [`seed`]: the one rule that derives every random stream from a campaign seed.
//! - [`text`]: reading text files (UTF-8 with its errors located, byte-order mark accepted) and
//!   tokenising CSV lines (quoted fields).
//! - [`fsio`]: atomic file writes whose errors name the file.
//! - [`os`]: CPU time of a thread or the process, host name, process liveness.
//! - [`pool`]: large buffers kept between samples (no fresh pages per sample).
//! - [`error`]: [`KeyError`], the error of a configuration value that names its key.
//! - [`fnv1a`]: the content hash of fingerprints.

pub mod civil;
pub mod error;
pub mod fsio;
pub mod os;
pub mod pool;
pub mod seed;
pub mod text;

use std::fmt;

use serde::{Deserialize, Serialize};

pub use error::KeyError;

/// Acceleration of gravity (m/s²), used for every weight ↔ mass conversion of the physics.
/// (Weigh-in-motion files convert kilograms with their writers' own factor, see
/// `traffic::wim::WIM_KG_TO_N`.)
pub const GRAVITY: f64 = 9.80665;

/// Track width (wheel centre to wheel centre, m) of a vehicle whose record does not give one,
/// and the spacing of the two roughness wheel paths of a lane.
pub const DEFAULT_TRACK_WIDTH_M: f64 = 1.8;

/// Direction of travel along the global X axis (the deck axis).
///
/// Record codes: CSV `increasing`/`inc`/`+` and `decreasing`/`dec`/`-`; MON and BeDIT `0` →
/// Increasing, `1` → Decreasing; CASTOR and DITIS `1` → Increasing, `2` → Decreasing.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, Default,
)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// Travelling towards +X (enters the deck at X = 0).
    #[default]
    Increasing,
    /// Travelling towards −X (enters the deck at X = L).
    Decreasing,
}

impl Direction {
    /// Both directions, increasing first.
    pub const ALL: [Direction; 2] = [Direction::Increasing, Direction::Decreasing];

    /// +1 or −1: the sign of dX/dt, and of the vehicle's left in global Y.
    pub fn sign(self) -> f64 {
        match self {
            Direction::Increasing => 1.0,
            Direction::Decreasing => -1.0,
        }
    }

    /// Lower-case name used in CSV, TOML and JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Direction::Increasing => "increasing",
            Direction::Decreasing => "decreasing",
        }
    }
}

impl fmt::Display for Direction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// FNV-1a 64-bit hash of bytes as 16 hex digits: stable across platforms and compiler versions,
/// used to fingerprint scenarios and input files (change detection, not security).
pub fn fnv1a(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

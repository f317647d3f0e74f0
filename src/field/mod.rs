//! Random fields: road roughness, track irregularity and turbulent wind, drawn per Monte Carlo sample from its seed.
//!
//! - [`roughness`]: ISO 8608 / Dodds–Robson road profiles on parallel wheel paths with exact
//!   exponential lateral coherence, returned as the shared [`RoadProfile`].
//! - [`wind`]: along-wind and vertical turbulence at deck points (AR(1) closed form) or arbitrary
//!   points (Cholesky), by the spectral representation method with FFT synthesis.
//! - [`track`]: railway track irregularity (FRA and German spectra) along both rails, returned
//!   as [`TrackProfile`].
//! - [`spectrum`]: the one-sided PSDs and their exact band integrals.
//! - [`synth`]: the shared frequency grid, random coefficients and FFT synthesis.
//!
//! All generators draw from `shared::seed::rng(seed)` (the one seeding rule: a campaign gives a
//! sample's roughness, track and wind different seeds), are single-threaded, and independent of
//! the rayon thread count.
pub mod profile;
pub mod roughness;
pub mod spectrum;
pub mod synth;
pub mod track;
pub mod wind;

pub use profile::RoadProfile;
pub use roughness::{RoughnessConfig, RoughnessPlan};
pub use synth::Amplitudes;
pub use track::{TrackConfig, TrackPlan, TrackProfile};
pub use wind::{WindConfig, WindField, WindLinePlan, WindPoints, WindPointsPlan};

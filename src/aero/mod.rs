//! Deck aerodynamics in modal coordinates: static coefficients, flutter derivatives, admittance,
//! rational approximations, the load grid and its modal projections, the static wind state,
//! buffeting forces (time and frequency domain), quasi-steady forces and flutter.
//!
//! `aero` sits between `field` and `solver`: it uses the bridge's modal basis and the wind field
//! and produces plain data (modal matrices, modal load series, station-wise force evaluations);
//! the glue that turns them into the solver's extras and loads is `scenario::wind`.
//!
//! Conventions (docs/wind.md, Conventions, stated once; `docs/wind.md`):
//! - SI units; angles in rad inside, degrees only in keys named `_deg`.
//! - Section axes (Scanlan): h down, p downwind, α nose-up; lift L down, drag D downwind,
//!   moment M nose-up; static coefficients C_L up, C_D downwind, C_M nose-up, referenced to the
//!   full width B (M to B²; drag optionally to the depth D).
//! - wvb axes: X along the deck, Y left, Z up; deck shapes w (up), v (+Y), θ (about +X). With the
//!   wind blowing towards s_w·Y (s_w = ±1): h = −w, p = s_w v, α = −s_w θ, and back
//!   F_Z = −L, F_Y = s_w D, M_X = −s_w M.
//! - q = ½ρU²; reduced frequency K = Bω/U (Theodorsen's k = K/2); flutter derivatives
//!   normalised with ½ρU²B (not 2B); time dependence e^{iωt}.
//! - Spectra one-sided per Hz.

pub mod admittance;
pub mod bessel;
pub mod buffeting;
pub mod coefficients;
pub mod csv;
pub mod deck;
pub mod derivatives;
pub mod flutter;
pub mod grid;
pub mod quasi_steady;
pub mod rfa;
pub mod section;
pub mod spectral;
pub mod thin_airfoil;

pub use admittance::Admittance;
pub use coefficients::{CoefficientTable, Coefficients};
pub use deck::{AeroLag, AeroMatrices, DeckAero, DeckSpec, Model, StaticSolve, WindState};
pub use derivatives::FlutterDerivatives;
pub use grid::LoadGrid;
pub use rfa::{Rfa, RfaSpec};
pub use section::{DragReference, Section};

//! wvb — Monte Carlo engine for coupled wind–vehicle–bridge simulations.
//!
//! Conventions used everywhere (stated once):
//! - SI units: m, s, kg, N, N·m, rad; frequencies in Hz only where a name says `_hz`.
//! - Global axes: X along the deck axis from the deck start, Y lateral (positive to the left when
//!   looking in +X), Z up. Structural displacements and vehicle DOFs are positive along these axes.
//! - Reported response quantities: `displacement` is the vertical *deflection, positive downward*
//!   (−u_Z); `moment` is the vertical bending moment of the deck, *sagging positive* (bottom fibre in
//!   tension). Both are positive under gravity loads at a mid-span, so static and dynamic peaks and
//!   the impact coefficient (1+I) read as in the literature.
//!
//! Pipeline: `scenario` → `bridge` (FE model → `ModalBasis`, built once) → `vehicle` models →
//! `field` (roughness, wind) → `aero` (deck wind loads as modal matrices and load series) →
//! `solver` (Newmark, vehicle–deck contact coupling) → `response` (peaks, impact coefficient) →
//! `output` (Parquet) → `campaign` (Monte Carlo runs) → `calibration` (sweeps of campaigns,
//! code-calibration tables and fits). Each module depends only on modules before it in this list.

// Numerical kernels index several arrays in step, and `!(x > 0.0)` is used on purpose to reject NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

pub mod aero;
pub mod benchmarks;
pub mod bridge;
pub mod calibration;
pub mod campaign;
pub mod field;
pub mod linalg;
pub mod output;
pub mod response;
pub mod scenario;
pub mod solver;
pub mod stats;
pub mod traffic;
pub mod validate;
pub mod vehicle;

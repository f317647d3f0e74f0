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
//! Pipeline, ground floor first; a module uses only modules on the lines above its own
//! (checked by tests/house.rs):
//! 1. `shared` — the words and rules of every layer: gravity, direction, civil dates, the
//!    seeding rule, text and CSV reading, atomic writes, key errors.
//! 2. `linalg`, `stats`, `response`, `field`, `bridge` — small dense algebra; statistics;
//!    response peaks; random fields; the FE model and its `ModalBasis` (built once).
//! 3. `traffic`, `vehicle`, `aero` — traffic records, fleet model and windows; vehicle models;
//!    deck aerodynamics (wind loads as modal matrices and load series).
//! 4. `solver` — Newmark integration and the vehicle–deck contact coupling.
//! 5. `scenario`, `output`, `validate` — the scenario schema; the table schemas, Parquet and
//!    plots; the benchmark suite.
//! 6. `campaign`, `benchmarks` — Monte Carlo campaigns; the reference problems of the benches.
//! 7. `calibration` — sweeps of campaigns, code-calibration tables and formula fits.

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
pub mod shared;
pub mod solver;
pub mod stats;
pub mod traffic;
pub mod validate;
pub mod vehicle;

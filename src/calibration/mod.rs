//! Code-calibration studies: sweeps of campaigns over bridge families, traffic, roughness, speed
//! or wind, the characteristic (1 + I) of every point beside the design codes, and fitted design
//! formulas (docs/calibration.md).
//!
//! | module | contents |
//! |---|---|
//! | `sweep` | the `[sweep]` section: factors, levels, grid/list expansion, TOML key-path edits |
//! | `runner` | running points as campaigns (resume, shards), `sweep.json`, merge |
//! | `table` | `calibration.parquet` from the points' fits and code tables |
//! | `curves` | the design-code (1 + I) of each row and plot |
//! | `expr`, `fit` | formula expressions; weighted Levenberg–Marquardt with parameter covariance |
//! | `calibrate` | `wvb calibrate`: grouping, fits, `calibration_fit.json`, plots (`plot`) |
//! | `slurm` | Slurm array over points × shards and the merge job |

pub mod calibrate;
pub mod curves;
pub mod expr;
pub mod fit;
pub mod plot;
pub mod runner;
pub mod slurm;
pub mod sweep;
pub mod table;

pub use runner::{SweepOptions, TABLE_FILE};
pub use sweep::Sweep;

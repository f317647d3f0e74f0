//! Traffic records, fleet model and stream sampling.
//!
//! - [`record`]: [`VehicleRecord`] (SI units), [`read_records`] for CSV and the WIM formats
//!   (MON, CASTOR, BeDIT, DITIS), [`write_records`].
//! - [`template`]: seed 004 Table 2 class templates that complete toll records.
//! - [`fleet`]: the [`FleetModel`] (TOML); [`generate()`] and [`fit()`].
//! - [`window`]: [`WindowConfig`] (the scenario's `[traffic]` table) and [`TrafficSampler`],
//!   whose [`TrafficSampler::window`] is a pure function of (campaign seed, sample index).
//!
//! Formats, model fields, modes and seeding are documented in `docs/traffic.md`.
pub mod csv;
pub mod dist;
pub mod fit;
pub mod fleet;
pub mod generate;
pub mod record;
pub mod summary;
pub mod template;
pub mod wim;
pub mod window;

pub use crate::shared::Direction;
pub use fit::{no_overlap_length_of_records, try_fit, FitOptions, HeadwayFit};
pub use fleet::{
    FleetModel, Headway, LaneModel, NoOverlap, PerBlock, Share, SpeedModel, VehicleClass,
};
pub use generate::{generate, min_headway_s, Generator};
pub use record::{
    read_records, read_str, write_records, FilledFields, Format, ReadOptions, ReadReport,
    RecordError, RecordSet, SkippedRow, VehicleRecord,
};
pub use summary::{summarize, Summary};
pub use window::{TrafficSampler, Window, WindowConfig, WindowMode, WindowSource};

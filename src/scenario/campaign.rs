//! The `[campaign]` section of a scenario: how many samples, the campaign seed, the vehicle model
//! built from each traffic record, batching, the characteristic fractile and its bootstrap (see
//! docs/campaign.md). `campaign` runs it.
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::vehicle::library::TruckSuspension;

/// How traffic records become vehicle models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum RecordModel {
    /// The 3-D truck of seed 004 (Table 3 suspension scaled with the axle loads), 2 to
    /// `vehicle::library::MAX_TRUCK_AXLES` axles.
    #[default]
    Truck3d,
    /// Moving forces (no vehicle dynamics).
    MovingForce,
}

impl RecordModel {
    /// The key's value as written in a scenario.
    pub fn as_str(self) -> &'static str {
        match self {
            RecordModel::Truck3d => "truck3d",
            RecordModel::MovingForce => "moving_force",
        }
    }
}

/// What the campaign does with a record the chosen vehicle model cannot build (checked for every
/// record, or every fleet class, before any sample runs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Unbuildable {
    /// Refuse to start, listing the records and the options (default).
    #[default]
    Refuse,
    /// Run those records as moving forces (counted in the manifest and the summary).
    MovingForce,
}

/// The `[campaign]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignConfig {
    /// Number of samples (traffic windows).
    pub samples: u64,
    /// Campaign seed.
    #[serde(default)]
    pub seed: u64,
    /// Output directory (default results/<scenario name>), relative to the working directory.
    pub out: Option<PathBuf>,
    /// Vehicle model built from each record.
    #[serde(default)]
    pub vehicle_model: RecordModel,
    /// Truck suspension (defaults: seed 004 Table 3).
    #[serde(default)]
    pub suspension: TruckSuspension,
    /// Finished samples written per part file.
    #[serde(default = "default_batch")]
    pub batch: usize,
    /// Fractile of the characteristic value (default 0.95).
    #[serde(default = "default_fractile")]
    pub characteristic_fractile: f64,
    /// Bootstrap resamples for its confidence interval (default 1000).
    #[serde(default = "default_bootstrap")]
    pub bootstrap: usize,
    /// Extra labels written as columns of the samples table (e.g. { case = "B-100" }).
    #[serde(default)]
    pub factors: std::collections::BTreeMap<String, String>,
    /// Largest share of failed samples (not ok and not empty) of a successful campaign; above it
    /// the run exits non-zero and the manifest says so (default 0.01).
    #[serde(default = "default_max_failed_share")]
    pub max_failed_share: f64,
    /// Records the vehicle model cannot build: `refuse` (default) or `moving_force`.
    #[serde(default)]
    pub unbuildable: Unbuildable,
}

fn default_max_failed_share() -> f64 {
    0.01
}

fn default_batch() -> usize {
    8
}
fn default_fractile() -> f64 {
    0.95
}
fn default_bootstrap() -> usize {
    1000
}

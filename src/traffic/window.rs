//! Traffic windows: the vehicle stream of one Monte Carlo sample.
//!
//! A sample is a window of `length_s` seconds (default 100 s as in seed 004: 36 an hour, 864 a
//! day). Window `k` of a record file covers [k·length_s, (k+1)·length_s) of the record clock.
//!
//! Sources:
//! - `consecutive`: sample i takes window i mod n_windows of the record file, in order (no
//!   randomness: the seed study's sampling).
//! - `bootstrap`: sample i takes a window drawn uniformly (with replacement) among the n_windows.
//! - `generator`: sample i is generated afresh from the fleet model over window
//!   i mod (profile period / length_s) of the model's clock, so 864 samples walk once through the
//!   day profile.
//!
//! Modes:
//! - `isolated` (the seed's definition): only vehicles whose front axle enters in the window; the
//!   bridge starts at rest and the sample is simulated until the last vehicle has left (peaks over
//!   the whole run).
//! - `continuous`: in addition, vehicles that entered before the window start and are still on
//!   the bridge at the start (entry time + (bridge length + body length)/speed > start) are
//!   included with negative times; peaks are to be taken within [0, length_s] only.
//!
//! In a [`Window`], `time_s` is the time (s, relative to the window start) at which the front axle
//! reaches the bridge's entry end — X = 0 for `Increasing`, X = L for `Decreasing` — the record's
//! reference section being identified with the entry end.
//!
//! Seeding: sample i of campaign seed S draws from
//! `derive(S, TRAFFIC, i)` (the rule of [`crate::shared::seed`]); a window is a
//! pure function of (S, i) and the configuration, whatever the thread count or order.
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

use crate::shared::seed::{derive, rng, TRAFFIC};
use crate::traffic::dist::Sampler;
use crate::traffic::fleet::FleetModel;
use crate::traffic::generate::{min_headway_s, Generator};
use crate::traffic::record::{
    read_records, Format, LaneMapEntry, ReadOptions, ReadReport, VehicleRecord,
};

fn default_length() -> f64 {
    100.0
}

/// Window mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WindowMode {
    /// Only vehicles entering in the window; bridge at rest at the start.
    #[default]
    Isolated,
    /// Vehicles already on the bridge at the start are included; peaks within the window.
    Continuous,
}

/// Where windows come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WindowSource {
    /// Consecutive windows of the record file.
    #[default]
    Consecutive,
    /// Windows of the record file drawn with replacement.
    Bootstrap,
    /// Windows generated from a fleet model.
    Generator,
}

/// The `[traffic]` table of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindowConfig {
    /// Window length (s), default 100.
    #[serde(default = "default_length")]
    pub length_s: f64,
    /// `isolated` (default) or `continuous`.
    #[serde(default)]
    pub mode: WindowMode,
    /// `consecutive` (default), `bootstrap` or `generator`.
    #[serde(default)]
    pub source: WindowSource,
    /// Record file for `consecutive` and `bootstrap` (relative to the scenario file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub records: Option<PathBuf>,
    /// Record format (default: from the extension).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub format: Option<Format>,
    /// Fleet model TOML for `generator` (relative to the scenario file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fleet: Option<PathBuf>,
    /// Number of lanes of the bridge (checks the records' lanes).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub n_lanes: Option<u32>,
    /// Skip malformed record rows (counted and reported).
    #[serde(default)]
    pub lenient: bool,
    /// Consecutive source: sample i takes window `first_window + i` (e.g. 324 starts at 9:00 with
    /// 100 s windows, as seed 004's 9:00–11:00 studies); default 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub first_window: u64,
    /// Give every vehicle this constant speed (m/s), as seed 004 did (80/100/120 km/h); record
    /// sources then re-apply the no-overlap rule at that speed (see [`TrafficSampler::adjusted`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_mps: Option<f64>,
    /// Explicit (direction, file lane) → deck lane map (default: the format's own numbering).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lane_map: Option<Vec<LaneMapEntry>>,
    /// Which vehicles take part (default: all).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub filter: Option<RecordFilter>,
}

/// The `[traffic.filter]` table: vehicles outside it are dropped before windows are cut (and
/// counted, [`TrafficSampler::filtered`]).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordFilter {
    /// Keep vehicles with at least this many axles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_axles: Option<usize>,
    /// Keep vehicles with at most this many axles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_axles: Option<usize>,
    /// Keep vehicles with a gross weight of at most this (N).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_gvw_n: Option<f64>,
    /// Drop vehicles of these classes.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub exclude_classes: Vec<String>,
}

impl RecordFilter {
    /// Does the vehicle pass?
    pub fn keeps(&self, r: &VehicleRecord) -> bool {
        let n = r.n_axles();
        self.min_axles.is_none_or(|m| n >= m)
            && self.max_axles.is_none_or(|m| n <= m)
            && self.max_gvw_n.is_none_or(|g| r.gvw_n() <= g)
            && !r
                .class
                .as_ref()
                .is_some_and(|c| self.exclude_classes.contains(c))
    }
}

/// Where the traffic of a sampler came from: what identifies it and what reading it did.
#[derive(Debug, Clone, Default)]
pub struct TrafficInput {
    /// The records or fleet file.
    pub file: Option<PathBuf>,
    /// FNV-1a hash of the file's bytes (the campaign's fingerprint includes it).
    pub content_hash: Option<String>,
    /// The reader's report (records sources).
    pub report: Option<ReadReport>,
}

impl Default for WindowConfig {
    fn default() -> Self {
        Self {
            length_s: 100.0,
            mode: WindowMode::Isolated,
            source: WindowSource::Consecutive,
            records: None,
            format: None,
            fleet: None,
            n_lanes: None,
            lenient: false,
            speed_mps: None,
            first_window: 0,
            lane_map: None,
            filter: None,
        }
    }
}

fn is_zero(v: &u64) -> bool {
    *v == 0
}

/// The traffic of one sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Window {
    /// Start of the window on the source clock (s).
    pub start_s: f64,
    /// Window length (s).
    pub length_s: f64,
    /// Mode the window was cut with.
    pub mode: WindowMode,
    /// Vehicles sorted by entry time, `time_s` relative to `start_s` (negative: already on the
    /// bridge at the start, continuous mode only).
    pub vehicles: Vec<VehicleRecord>,
}

enum Source {
    Records {
        records: Vec<VehicleRecord>,
        n_windows: u64,
        max_length_m: f64,
        min_speed: f64,
    },
    Generator {
        gen: Box<Generator>,
        model: Box<FleetModel>,
        windows_per_period: u64,
    },
}

/// Cuts windows from records or a fleet model.
pub struct TrafficSampler {
    cfg: WindowConfig,
    source: Source,
    adjusted: usize,
    filtered: usize,
    input: TrafficInput,
}

/// Applies the no-overlap rule lane by lane to time-sorted records (shifting followers later);
/// returns how many were moved. Records must be sorted by time.
pub fn enforce_no_overlap(records: &mut [VehicleRecord], length_m: f64) -> usize {
    use std::collections::HashMap;
    let mut last: HashMap<(u32, crate::traffic::Direction), (f64, f64, f64)> = HashMap::new();
    let mut moved = 0;
    for r in records.iter_mut() {
        let key = (r.lane, r.direction);
        if let Some(&(t, v, l)) = last.get(&key) {
            let t_min = t + min_headway_s(l, v, r.speed_mps, length_m);
            if r.time_s < t_min {
                r.time_s = (t_min * 1000.0).ceil() / 1000.0;
                moved += 1;
            }
        }
        last.insert(key, (r.time_s, r.speed_mps, r.length_m()));
    }
    records.sort_by(|a, b| a.time_s.total_cmp(&b.time_s).then(a.lane.cmp(&b.lane)));
    moved
}

impl TrafficSampler {
    /// Builds the sampler of a `[traffic]` table; paths are relative to `base_dir`.
    pub fn new(cfg: &WindowConfig, base_dir: &Path) -> Result<Self> {
        match cfg.source {
            WindowSource::Consecutive | WindowSource::Bootstrap => {
                let Some(p) = &cfg.records else {
                    bail!(
                        "[traffic] source = \"{:?}\" needs `records = \"file\"`",
                        cfg.source
                    );
                };
                let path = base_dir.join(p);
                let set = read_records(
                    &path,
                    cfg.format,
                    &ReadOptions {
                        n_lanes: cfg.n_lanes,
                        lenient: cfg.lenient,
                        lane_map: cfg.lane_map.clone(),
                    },
                )?;
                let mut s = Self::from_records(cfg, set.records)?;
                s.input = TrafficInput {
                    content_hash: Some(file_hash(&path)?),
                    file: Some(path),
                    report: Some(set.report),
                };
                Ok(s)
            }
            WindowSource::Generator => {
                let Some(p) = &cfg.fleet else {
                    bail!("[traffic] source = \"generator\" needs `fleet = \"fleet.toml\"`");
                };
                let path = base_dir.join(p);
                let m = FleetModel::load(&path)?;
                let mut s = Self::from_fleet(cfg, &m)?;
                s.input = TrafficInput {
                    content_hash: Some(file_hash(&path)?),
                    file: Some(path),
                    report: None,
                };
                Ok(s)
            }
        }
    }

    fn check(cfg: &WindowConfig) -> Result<()> {
        if !(cfg.length_s.is_finite() && cfg.length_s > 0.0) {
            bail!("[traffic] length_s = {} must be > 0", cfg.length_s);
        }
        if let Some(v) = cfg.speed_mps {
            if !(v.is_finite() && v > 0.0 && v < 100.0) {
                bail!("[traffic] speed_mps = {v} must be in (0, 100) m/s");
            }
        }
        Ok(())
    }

    /// A sampler over in-memory records (any order; sorted here). For `consecutive` and
    /// `bootstrap` sources.
    pub fn from_records(cfg: &WindowConfig, mut records: Vec<VehicleRecord>) -> Result<Self> {
        Self::check(cfg)?;
        if cfg.source == WindowSource::Generator {
            bail!("[traffic] source = \"generator\" needs a fleet model, not records");
        }
        if records.is_empty() {
            bail!("[traffic] the record file holds no vehicles");
        }
        let before = records.len();
        if let Some(f) = &cfg.filter {
            records.retain(|r| f.keeps(r));
        }
        let filtered = before - records.len();
        if records.is_empty() {
            bail!("[traffic.filter] leaves none of the {before} vehicles: relax the filter");
        }
        records.sort_by(|a, b| a.time_s.total_cmp(&b.time_s).then(a.lane.cmp(&b.lane)));
        let mut adjusted = 0;
        if let Some(v) = cfg.speed_mps {
            for r in records.iter_mut() {
                r.speed_mps = v;
            }
            adjusted = enforce_no_overlap(&mut records, 0.0);
        }
        let t_end = records.last().map_or(0.0, |r| r.time_s);
        let n_windows = ((t_end / cfg.length_s).floor() as u64 + 1).max(1);
        let max_length_m = records.iter().map(|r| r.length_m()).fold(0.0, f64::max);
        let min_speed = records
            .iter()
            .map(|r| r.speed_mps)
            .fold(f64::INFINITY, f64::min);
        Ok(Self {
            cfg: cfg.clone(),
            source: Source::Records {
                records,
                n_windows,
                max_length_m,
                min_speed,
            },
            adjusted,
            filtered,
            input: TrafficInput::default(),
        })
    }

    /// A sampler generating from a fleet model (`generator` source).
    pub fn from_fleet(cfg: &WindowConfig, model: &FleetModel) -> Result<Self> {
        Self::check(cfg)?;
        if cfg.source != WindowSource::Generator {
            bail!("[traffic] a fleet model needs source = \"generator\"");
        }
        let gen = Generator::new(model).context("invalid fleet model")?;
        let period = model.n_blocks() as f64 * model.block_s;
        let windows_per_period = ((period / cfg.length_s).floor() as u64).max(1);
        Ok(Self {
            cfg: cfg.clone(),
            source: Source::Generator {
                gen: Box::new(gen),
                model: Box::new(model.clone()),
                windows_per_period,
            },
            adjusted: 0,
            filtered: 0,
            input: TrafficInput::default(),
        })
    }

    /// Where the traffic came from.
    pub fn input(&self) -> &TrafficInput {
        &self.input
    }

    /// Record vehicles dropped by `[traffic.filter]`.
    pub fn filtered(&self) -> usize {
        self.filtered
    }

    /// The records of a record source (after the filter), sorted by time.
    pub fn records(&self) -> Option<&[VehicleRecord]> {
        match &self.source {
            Source::Records { records, .. } => Some(records),
            Source::Generator { .. } => None,
        }
    }

    /// The fleet model of a generator source.
    pub fn fleet(&self) -> Option<&FleetModel> {
        match &self.source {
            Source::Generator { model, .. } => Some(model),
            Source::Records { .. } => None,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &WindowConfig {
        &self.cfg
    }

    /// Distinct windows: those of the record file, or the windows of one profile period.
    pub fn n_windows(&self) -> u64 {
        match &self.source {
            Source::Records { n_windows, .. } => *n_windows,
            Source::Generator {
                windows_per_period, ..
            } => *windows_per_period,
        }
    }

    /// Record vehicles moved by the no-overlap rule after a `speed_mps` override.
    pub fn adjusted(&self) -> usize {
        self.adjusted
    }

    /// The window of campaign sample `sample_index` — a pure function of (campaign seed, sample
    /// index) for a given configuration. `bridge_length_m` (m) decides which earlier vehicles are
    /// still on the bridge in continuous mode.
    pub fn window(&self, sample_index: u64, campaign_seed: u64, bridge_length_m: f64) -> Window {
        let len = self.cfg.length_s;
        let continuous = self.cfg.mode == WindowMode::Continuous;
        let seed = derive(campaign_seed, TRAFFIC, sample_index);
        let on_bridge = |r: &VehicleRecord, start: f64| {
            r.time_s + (bridge_length_m + r.length_m()) / r.speed_mps > start
        };
        let vehicles_from =
            |start: f64, all: &[VehicleRecord], lookback: f64| -> Vec<VehicleRecord> {
                let from = if continuous { start - lookback } else { start };
                let a = all.partition_point(|r| r.time_s < from);
                let b = all.partition_point(|r| r.time_s < start + len);
                all[a..b]
                    .iter()
                    .filter(|r| r.time_s >= start || on_bridge(r, start))
                    .map(|r| {
                        let mut v = r.clone();
                        v.time_s -= start;
                        if let Some(s) = self.cfg.speed_mps {
                            v.speed_mps = s;
                        }
                        v
                    })
                    .collect()
            };
        match &self.source {
            Source::Records {
                records,
                n_windows,
                max_length_m,
                min_speed,
            } => {
                let k = match self.cfg.source {
                    WindowSource::Bootstrap => Sampler::new(rng(seed)).below(*n_windows),
                    _ => (self.cfg.first_window + sample_index) % n_windows,
                };
                let start = k as f64 * len;
                let lookback = (bridge_length_m + max_length_m) / min_speed;
                Window {
                    start_s: start,
                    length_s: len,
                    mode: self.cfg.mode,
                    vehicles: vehicles_from(start, records, lookback),
                }
            }
            Source::Generator {
                gen,
                windows_per_period,
                ..
            } => {
                let start = (sample_index % windows_per_period) as f64 * len;
                // Warm-up long enough for any vehicle still on the bridge at the start (bodies
                // are far shorter than 60 m).
                let lookback = if continuous {
                    (bridge_length_m + 60.0) / gen.min_speed_mps()
                } else {
                    0.0
                };
                let mut all = gen.interval(start - lookback, start + len, seed);
                if let Some(f) = &self.cfg.filter {
                    all.retain(|r| f.keeps(r));
                }
                if let Some(s) = self.cfg.speed_mps {
                    for r in all.iter_mut() {
                        r.speed_mps = s;
                    }
                    enforce_no_overlap(&mut all, 0.0);
                    all.retain(|r| r.time_s < start + len);
                }
                Window {
                    start_s: start,
                    length_s: len,
                    mode: self.cfg.mode,
                    vehicles: vehicles_from(start, &all, lookback),
                }
            }
        }
    }
}

/// FNV-1a hash of a file's bytes (16 hex digits).
pub fn file_hash(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    Ok(crate::shared::fnv1a(&bytes))
}

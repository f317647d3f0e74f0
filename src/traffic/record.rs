//! The vehicle record, the record set a reader returns, and the reader/writer entry points.
use std::fmt;
use std::path::Path;

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

use crate::shared::Direction;

/// Front overhang assumed ahead of the first axle when a body length is needed (m).
pub const FRONT_OVERHANG_M: f64 = 1.0;
/// Rear overhang assumed behind the last axle when a body length is needed (m).
pub const REAR_OVERHANG_M: f64 = 1.5;

/// Which fields of a record were not in the source and were filled by wvb (from the class
/// templates of seed 004 Table 2, or from defaults).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct FilledFields {
    /// Axle weights from a template (scaled to the recorded GVW when one was given).
    pub axle_weights: bool,
    /// Axle spacings from a template.
    pub axle_spacings: bool,
    /// Speed set to the default (`template::DEFAULT_SPEED_MPS`).
    pub speed: bool,
    /// Track width set to the default (`shared::DEFAULT_TRACK_WIDTH_M`).
    pub track_width: bool,
}

impl FilledFields {
    /// True when any field was filled.
    pub fn any(&self) -> bool {
        self.axle_weights || self.axle_spacings || self.speed || self.track_width
    }

    /// `;`-separated names of the filled fields (the CSV `filled` column), empty if none.
    pub fn to_csv(&self) -> String {
        let mut v = Vec::new();
        if self.axle_weights {
            v.push("axle_weights");
        }
        if self.axle_spacings {
            v.push("axle_spacings");
        }
        if self.speed {
            v.push("speed");
        }
        if self.track_width {
            v.push("track_width");
        }
        v.join(";")
    }

    /// Parses the CSV `filled` column; `Err` holds the unknown item.
    pub fn from_csv(s: &str) -> Result<Self, UnknownFilledField> {
        let mut f = Self::default();
        for item in s.split(';').map(str::trim).filter(|x| !x.is_empty()) {
            match item {
                "axle_weights" => f.axle_weights = true,
                "axle_spacings" => f.axle_spacings = true,
                "speed" => f.speed = true,
                "track_width" => f.track_width = true,
                other => return Err(UnknownFilledField(other.to_string())),
            }
        }
        Ok(f)
    }
}

/// An item of the CSV `filled` column that is not a field name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown filled field '{0}'")]
pub struct UnknownFilledField(pub String);

/// One vehicle passing the reference section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VehicleRecord {
    /// Time the front axle crosses the reference section (s from the start of the record day, or,
    /// inside a [`crate::traffic::Window`], from the window start — negative for a vehicle
    /// already on the bridge).
    pub time_s: f64,
    /// Lane, 1-based across the whole deck.
    pub lane: u32,
    /// Direction of travel.
    pub direction: Direction,
    /// Constant speed (m/s).
    pub speed_mps: f64,
    /// Axle weights, front to rear (N).
    pub axle_weights_n: Vec<f64>,
    /// Spacings between consecutive axles, front to rear (m); `len = axles − 1`.
    pub axle_spacings_m: Vec<f64>,
    /// Track width, centre to centre of the wheels of an axle (m).
    pub track_width_m: f64,
    /// Class label (e.g. `"3-axle"`), if known.
    pub class: Option<String>,
    /// Fields filled by wvb rather than read from the source.
    pub filled: FilledFields,
}

impl VehicleRecord {
    /// Gross vehicle weight, the sum of the axle weights (N).
    pub fn gvw_n(&self) -> f64 {
        self.axle_weights_n.iter().sum()
    }

    /// Wheelbase, first to last axle (m).
    pub fn wheelbase_m(&self) -> f64 {
        self.axle_spacings_m.iter().sum()
    }

    /// Number of axles.
    pub fn n_axles(&self) -> usize {
        self.axle_weights_n.len()
    }

    /// Body length used by the no-overlap rule: wheelbase + [`FRONT_OVERHANG_M`] +
    /// [`REAR_OVERHANG_M`] (m).
    pub fn length_m(&self) -> f64 {
        self.wheelbase_m() + FRONT_OVERHANG_M + REAR_OVERHANG_M
    }
}

/// Supported record formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// wvb's CSV (see docs/traffic.md).
    Csv,
    /// MON fixed-width WIM format.
    Mon,
    /// CASTOR fixed-width WIM format.
    Castor,
    /// BeDIT fixed-width WIM format.
    Bedit,
    /// DITIS fixed-width WIM format.
    Ditis,
}

impl Format {
    /// Lower-case name.
    pub fn as_str(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Mon => "mon",
            Format::Castor => "castor",
            Format::Bedit => "bedit",
            Format::Ditis => "ditis",
        }
    }

    /// How the format numbers its lanes: the deck lane (CSV) or the lane within the direction
    /// (MON, CASTOR, BeDIT, DITIS, as the reference simulator writes them).
    pub fn lane_numbering(self) -> LaneNumbering {
        match self {
            Format::Csv => LaneNumbering::Deck,
            _ => LaneNumbering::PerDirection,
        }
    }

    /// Format implied by a file extension (`.csv`, `.mon`, `.cas`/`.castor`, `.bdt`/`.bedit`,
    /// `.dit`/`.ditis`), if any.
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Some(match ext.as_str() {
            "csv" => Format::Csv,
            "mon" => Format::Mon,
            "cas" | "castor" => Format::Castor,
            "bdt" | "bedit" => Format::Bedit,
            "dit" | "ditis" => Format::Ditis,
            _ => return None,
        })
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// How a format numbers its lanes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LaneNumbering {
    /// The file's lane is the deck lane (wvb's CSV).
    Deck,
    /// The file's lane counts within the vehicle's direction (the WIM formats of the reference
    /// simulator): lane 1 of each direction is its kerb-side lane.
    PerDirection,
}

/// One entry of a scenario's lane map: vehicles of `direction` in the file's lane `lane` drive on
/// deck lane `deck_lane` (1-based index into `bridge.lanes`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaneMapEntry {
    pub direction: Direction,
    pub lane: u32,
    pub deck_lane: u32,
}

/// How many vehicles of (direction, file lane) were put on a deck lane.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct LaneAssignment {
    pub direction: Direction,
    /// The lane as the file writes it.
    pub file_lane: u32,
    pub deck_lane: u32,
    pub vehicles: usize,
}

/// Options of the readers.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ReadOptions {
    /// Number of lanes of the bridge; a deck lane outside 1..=n_lanes is an error. `None` accepts
    /// any lane ≥ 1.
    pub n_lanes: Option<u32>,
    /// Skip malformed rows (each is counted and listed in [`ReadReport::skipped`]) instead of
    /// failing on the first one.
    pub lenient: bool,
    /// Explicit (direction, file lane) → deck lane map; without it the format's own numbering
    /// applies ([`Format::lane_numbering`], docs/traffic.md).
    pub lane_map: Option<Vec<LaneMapEntry>>,
}

/// A row that was skipped in lenient mode, with the reason.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SkippedRow {
    /// 1-based line number.
    pub line: usize,
    /// The full error message (file, line, column, problem and fix).
    pub reason: String,
}

/// What a reader did besides returning records.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ReadReport {
    /// File read.
    pub file: String,
    /// Format used.
    pub format: String,
    /// Data rows seen (excluding header, comments and blank lines).
    pub rows: usize,
    /// Rows skipped in lenient mode.
    pub skipped: Vec<SkippedRow>,
    /// Records with axle weights filled from a template.
    pub filled_axle_weights: usize,
    /// Records with axle spacings filled from a template.
    pub filled_axle_spacings: usize,
    /// Records with the default speed.
    pub filled_speed: usize,
    /// Records with the default track width.
    pub filled_track_width: usize,
    /// Non-fatal remarks (e.g. a GVW field that differs from the sum of the axle weights by more
    /// than its rounding), at most one per line.
    pub warnings: Vec<String>,
    /// How the file numbers its lanes.
    pub lane_numbering: Option<LaneNumbering>,
    /// How (direction, file lane) became deck lanes, sorted by direction and file lane.
    pub lane_assignment: Vec<LaneAssignment>,
}

impl ReadReport {
    pub(crate) fn count_filled(&mut self, f: &FilledFields) {
        self.filled_axle_weights += f.axle_weights as usize;
        self.filled_axle_spacings += f.axle_spacings as usize;
        self.filled_speed += f.speed as usize;
        self.filled_track_width += f.track_width as usize;
    }
}

/// Records read from one file, sorted by time as in the file, and the reader's report.
#[derive(Debug, Clone, Default)]
pub struct RecordSet {
    /// The vehicles, in file order (non-decreasing time).
    pub records: Vec<VehicleRecord>,
    /// Skipped rows and filled fields.
    pub report: ReadReport,
}

/// A malformed-input error located in a file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}:{line}:{column}: {problem}; fix: {fix}")]
pub struct RecordError {
    /// File name as given.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column: the character position for fixed-width formats, the field number for CSV.
    pub column: usize,
    /// What is wrong.
    pub problem: String,
    /// How to fix it.
    pub fix: String,
}

/// Reads a record file. `format = None` infers it from the extension (or, failing that, treats a
/// first data line containing a comma as CSV).
pub fn read_records(path: &Path, format: Option<Format>, opts: &ReadOptions) -> Result<RecordSet> {
    let text = crate::shared::text::read_text(path).context("reading a record file")?;
    let format = match format.or_else(|| Format::from_path(path)) {
        Some(f) => f,
        None => {
            let first = text
                .lines()
                .find(|l| !l.trim().is_empty() && !l.starts_with('#'));
            match first {
                Some(l) if l.contains(',') => Format::Csv,
                _ => bail!(
                    "{}: cannot tell the record format from the file name; fix: pass \
                     --format csv|mon|castor|bedit|ditis",
                    path.display()
                ),
            }
        }
    };
    let name = path.display().to_string();
    read_str(&text, &name, format, opts)
}

/// Parses records from text (`file` is used in messages only).
pub fn read_str(text: &str, file: &str, format: Format, opts: &ReadOptions) -> Result<RecordSet> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let (mut set, parsed) = match format {
        Format::Csv => crate::traffic::csv::parse(text, file, opts)?,
        f => crate::traffic::wim::parse(text, file, f, opts)?,
    };
    set.report.file = file.to_string();
    set.report.format = format.as_str().to_string();
    assign_deck_lanes(&mut set, parsed, format, opts, file)?;
    Ok(set)
}

/// Where each parsed record came from: its line, and the 1-based column of its lane field.
pub(crate) struct Origins {
    pub lines: Vec<usize>,
    pub lane_columns: Vec<usize>,
}

/// Puts every record on its deck lane: through the lane map when one is given, else by the
/// format's numbering — CSV lanes are deck lanes; in the WIM formats lane `l` of the increasing
/// direction is deck lane `l` and lane `l` of the decreasing direction is deck lane `N − l + 1`
/// (the reference simulator's cumulative numbering), `N` the road's lanes: `n_lanes` when given,
/// else (most lanes the file uses in the increasing direction) + (most in the decreasing one).
/// Then checks the deck lanes against `n_lanes`.
fn assign_deck_lanes(
    set: &mut RecordSet,
    parsed: Origins,
    format: Format,
    opts: &ReadOptions,
    file: &str,
) -> Result<()> {
    let numbering = format.lane_numbering();
    set.report.lane_numbering = Some(numbering);
    let most = |d: Direction| {
        set.records
            .iter()
            .filter(|r| r.direction == d)
            .map(|r| r.lane)
            .max()
            .unwrap_or(0)
    };
    // the road's lanes: as given (the bridge's), else as many as the file uses
    let n_road = opts
        .n_lanes
        .unwrap_or(most(Direction::Increasing) + most(Direction::Decreasing));
    let mut counts: std::collections::BTreeMap<(Direction, u32, u32), usize> = Default::default();
    let mut keep = Vec::with_capacity(set.records.len());
    for (k, r) in set.records.iter_mut().enumerate() {
        let (line, column) = (parsed.lines[k], parsed.lane_columns[k]);
        let err = |problem: String, fix: String| RecordError {
            file: file.to_string(),
            line,
            column,
            problem,
            fix,
        };
        let deck = match &opts.lane_map {
            Some(map) => map
                .iter()
                .find(|e| e.direction == r.direction && e.lane == r.lane)
                .map(|e| e.deck_lane)
                .ok_or_else(|| {
                    err(
                        format!(
                            "no deck lane for lane {} of the {} direction in [traffic] lane_map",
                            r.lane, r.direction
                        ),
                        format!(
                            "add {{ direction = \"{}\", lane = {}, deck_lane = … }} to lane_map",
                            r.direction, r.lane
                        ),
                    )
                }),
            None => match (numbering, r.direction) {
                (LaneNumbering::PerDirection, Direction::Decreasing) => {
                    (n_road + 1).checked_sub(r.lane).ok_or_else(|| {
                        err(
                            format!(
                                "unknown lane {} of the decreasing direction: the road has {n_road} lanes",
                                r.lane
                            ),
                            "correct the lane, --lanes / [traffic] n_lanes, or map it with [traffic] lane_map".into(),
                        )
                    })
                }
                _ => Ok(r.lane),
            },
        };
        let deck = deck.and_then(|d| match opts.n_lanes {
            Some(n) if d == 0 || d > n => Err(err(
                if numbering == LaneNumbering::Deck || opts.lane_map.is_some() {
                    format!("unknown lane {d}: the deck has lanes 1..={n}")
                } else {
                    format!(
                        "unknown lane {} of the {} direction: it would be deck lane {d}, outside 1..={n}",
                        r.lane, r.direction
                    )
                },
                "correct the lane, --lanes / [traffic] n_lanes, or map it with [traffic] lane_map"
                    .into(),
            )),
            _ => Ok(d),
        });
        match deck {
            Ok(d) => {
                *counts.entry((r.direction, r.lane, d)).or_insert(0) += 1;
                r.lane = d;
                keep.push(true);
            }
            Err(e) if opts.lenient => {
                set.report.skipped.push(SkippedRow {
                    line,
                    reason: e.to_string(),
                });
                keep.push(false);
            }
            Err(e) => return Err(e.into()),
        }
    }
    if keep.iter().any(|k| !k) {
        let mut it = keep.iter();
        set.records.retain(|_| *it.next().unwrap_or(&true));
        set.report.skipped.sort_by_key(|s| s.line);
    }
    set.report.lane_assignment = counts
        .into_iter()
        .map(
            |((direction, file_lane, deck_lane), vehicles)| LaneAssignment {
                direction,
                file_lane,
                deck_lane,
                vehicles,
            },
        )
        .collect();
    Ok(())
}

/// Writes records in `format` (CSV writes every field exactly; the fixed-width formats round to
/// their resolution and fail on a value that does not fit).
pub fn write_records(path: &Path, format: Format, records: &[VehicleRecord]) -> Result<()> {
    let text = match format {
        Format::Csv => crate::traffic::csv::to_string(records)?,
        f => crate::traffic::wim::to_string(records, f)?,
    };
    Ok(crate::shared::fsio::write_atomic(path, text.as_bytes())?)
}

/// Checks that apply to a complete record whatever the format. Returns (column-name, problem, fix)
/// for the first violation.
pub(crate) fn check_record(r: &VehicleRecord) -> Option<(&'static str, String, String)> {
    if !(r.time_s.is_finite() && r.time_s >= 0.0) {
        return Some((
            "time",
            format!("time {} s is not a finite non-negative number", r.time_s),
            "give the pass time in seconds from the start of the record day".into(),
        ));
    }
    if r.lane == 0 {
        return Some((
            "lane",
            "lane 0: lanes are numbered from 1".into(),
            "correct the lane".into(),
        ));
    }
    if !(r.speed_mps.is_finite() && r.speed_mps > 0.0 && r.speed_mps < 100.0) {
        return Some((
            "speed",
            format!("speed {} m/s is outside (0, 100)", r.speed_mps),
            "give a positive speed (leave it empty to use the default)".into(),
        ));
    }
    if r.axle_weights_n.len() < 2 {
        return Some((
            "axles",
            format!(
                "{} axle(s); a vehicle needs at least 2",
                r.axle_weights_n.len()
            ),
            "correct the axle count".into(),
        ));
    }
    if let Some(w) = r
        .axle_weights_n
        .iter()
        .find(|w| !(w.is_finite() && **w >= 0.0))
    {
        return Some((
            "axle_weights",
            format!("negative or non-finite axle weight {w}"),
            "axle weights must be ≥ 0".into(),
        ));
    }
    if let Some(s) = r
        .axle_spacings_m
        .iter()
        .find(|s| !(s.is_finite() && **s > 0.0 && **s < 50.0))
    {
        return Some((
            "axle_spacings",
            format!("axle spacing {s} m is outside (0, 50)"),
            "axle spacings must be positive, in metres".into(),
        ));
    }
    if !(r.track_width_m.is_finite() && r.track_width_m > 0.5 && r.track_width_m < 4.0) {
        return Some((
            "track_width",
            format!("track width {} m is outside (0.5, 4)", r.track_width_m),
            "give the track width in metres (leave it empty for the default)".into(),
        ));
    }
    None
}

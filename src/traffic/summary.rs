//! The JSON summary printed by `wvb traffic summary`.
use std::collections::BTreeMap;

use serde::Serialize;

use crate::traffic::record::{LaneAssignment, LaneNumbering, ReadReport, VehicleRecord};

/// Summary of a record set. GVW in kN (human-facing); times in s.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// File summarised.
    pub file: String,
    /// Format read.
    pub format: String,
    /// Number of vehicles read.
    pub vehicle_count: usize,
    /// Vehicles per axle count (keys are the axle counts).
    pub counts_by_axle_count: BTreeMap<String, usize>,
    /// Mean GVW (kN); null without vehicles.
    pub mean_gvw_kn: Option<f64>,
    /// Maximum GVW (kN); null without vehicles.
    pub max_gvw_kn: Option<f64>,
    /// Vehicles per lane.
    pub counts_by_lane: BTreeMap<String, usize>,
    /// Vehicles per direction (`increasing`, `decreasing`).
    pub counts_by_direction: BTreeMap<String, usize>,
    /// Vehicles per `lane/direction` (deck lane).
    pub counts_by_lane_direction: BTreeMap<String, usize>,
    /// How the file numbers its lanes: `deck` (CSV) or `per_direction` (the WIM formats).
    pub lane_numbering: Option<LaneNumbering>,
    /// Per direction and lane as the file writes it: the deck lane it became and the count.
    pub lanes_by_direction: Vec<LaneAssignment>,
    /// First pass time (s).
    pub time_start_s: Option<f64>,
    /// Last pass time (s).
    pub time_end_s: Option<f64>,
    /// Time span covered, last − first (s).
    pub time_span_s: f64,
    /// Data rows in the file.
    pub rows: usize,
    /// Rows skipped in lenient mode.
    pub skipped_rows: usize,
    /// Records whose fields were filled, per field.
    pub filled: BTreeMap<String, usize>,
    /// Number of reader warnings.
    pub warnings: usize,
}

/// Summarises records read with `report`.
pub fn summarize(records: &[VehicleRecord], report: &ReadReport) -> Summary {
    let mut by_axles = BTreeMap::new();
    let mut by_lane = BTreeMap::new();
    let mut by_dir = BTreeMap::new();
    let mut by_ld = BTreeMap::new();
    let mut sum = 0.0;
    let mut max: Option<f64> = None;
    for r in records {
        *by_axles.entry(r.n_axles().to_string()).or_insert(0) += 1;
        *by_lane.entry(r.lane.to_string()).or_insert(0) += 1;
        *by_dir.entry(r.direction.as_str().to_string()).or_insert(0) += 1;
        *by_ld
            .entry(format!("{}/{}", r.lane, r.direction.as_str()))
            .or_insert(0) += 1;
        let g = r.gvw_n() / 1e3;
        sum += g;
        max = Some(max.map_or(g, |m: f64| m.max(g)));
    }
    let t0 = records.iter().map(|r| r.time_s).reduce(f64::min);
    let t1 = records.iter().map(|r| r.time_s).reduce(f64::max);
    let filled = BTreeMap::from([
        ("axle_weights".to_string(), report.filled_axle_weights),
        ("axle_spacings".to_string(), report.filled_axle_spacings),
        ("speed".to_string(), report.filled_speed),
        ("track_width".to_string(), report.filled_track_width),
    ]);
    Summary {
        file: report.file.clone(),
        format: report.format.clone(),
        vehicle_count: records.len(),
        counts_by_axle_count: by_axles,
        mean_gvw_kn: (!records.is_empty()).then(|| sum / records.len() as f64),
        max_gvw_kn: max,
        counts_by_lane: by_lane,
        counts_by_direction: by_dir,
        counts_by_lane_direction: by_ld,
        lane_numbering: report.lane_numbering,
        lanes_by_direction: report.lane_assignment.clone(),
        time_start_s: t0,
        time_end_s: t1,
        time_span_s: match (t0, t1) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        },
        rows: report.rows,
        skipped_rows: report.skipped.len(),
        filled,
        warnings: report.warnings.len(),
    }
}

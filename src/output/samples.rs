//! The samples table of a campaign (`samples.parquet`, and the part and shard files it is merged
//! from): one row per sample × response point × quantity, sorted by (sample_id, point, quantity).
//! The column list is documented in docs/campaign.md; this module builds the table from finished
//! samples and reads it back grouped by span × point × quantity (the one group-by shared by the
//! fits and the report).
//!
//! Invariant: a row with status `ok` holds finite `static_peak`, `dynamic_peak` and
//! `impact_factor`, and a non-zero static peak. A sample that finished but whose response is not a
//! usable (1 + I) gets the row status `non_finite` with the reason in `message`.

use std::collections::BTreeMap;

use anyhow::{anyhow, bail, Result};
use polars::prelude::{
    col, lit, DataType, LazyFrame, PlRefPath, ScanArgsParquet, SortMultipleOptions,
};
use serde::{Deserialize, Serialize};

use crate::bridge::Quantity;
use crate::output::table::{Column, Table};
use crate::response::comfort::comfort_level;
use crate::solver::record::VehicleOutcome;
use crate::stats::summary::{wilson_interval, Z_95};

/// Why a row is (or is not) a valid (1 + I).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SampleStatus {
    /// A valid (1 + I).
    Ok,
    /// No vehicle in the window (nothing to measure; not a failure).
    Empty,
    /// The contact coupling did not converge within `solver.max_iterations`.
    NotConverged,
    /// A state of the simulation became non-finite.
    Diverged,
    /// The simulation finished but this response gives no (1 + I) (zero static peak, or a
    /// non-finite peak).
    NonFinite,
    /// The sample could not be simulated (the message says why).
    Error,
}

impl SampleStatus {
    pub const ALL: [SampleStatus; 6] = [
        SampleStatus::Ok,
        SampleStatus::Empty,
        SampleStatus::NotConverged,
        SampleStatus::Diverged,
        SampleStatus::NonFinite,
        SampleStatus::Error,
    ];

    /// The name written in the `status` column.
    pub fn as_str(self) -> &'static str {
        match self {
            SampleStatus::Ok => "ok",
            SampleStatus::Empty => "empty",
            SampleStatus::NotConverged => "not_converged",
            SampleStatus::Diverged => "diverged",
            SampleStatus::NonFinite => "non_finite",
            SampleStatus::Error => "error",
        }
    }

    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|x| x.as_str() == s)
    }

    /// A failure (neither a valid result nor an empty window).
    pub fn is_failure(self) -> bool {
        !matches!(self, SampleStatus::Ok | SampleStatus::Empty)
    }
}

/// Peaks of one response of a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowPeaks {
    pub static_peak: f64,
    pub dynamic_peak: f64,
    /// Time of the dynamic peak from the start of the simulation (s).
    pub t_dynamic_peak_s: f64,
}

impl Default for RowPeaks {
    /// No response: zero peaks (an empty window loads nothing), no time.
    fn default() -> Self {
        Self {
            static_peak: 0.0,
            dynamic_peak: 0.0,
            t_dynamic_peak_s: f64::NAN,
        }
    }
}

/// One finished sample.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleRecord {
    pub sample_id: u64,
    /// The sample's recorded seed (`shared::seed`).
    pub seed: u64,
    pub window_start_s: f64,
    pub n_vehicles: u32,
    pub n_axles_total: u32,
    /// Mean vehicle speed (m/s; NaN without vehicles).
    pub mean_speed_mps: f64,
    pub status: SampleStatus,
    /// Why the sample failed (empty when it did not).
    pub message: String,
    /// CPU time of the sample on its worker thread (s).
    pub cpu_s: f64,
    /// Mean coupling iterations per time step (NaN when nothing was simulated).
    pub mean_iterations: f64,
    /// Largest body vertical acceleration of any vehicle of the sample (m/s²; NaN without one).
    pub max_body_acc_mps2: f64,
    /// Peaks per response of the basis, in basis order.
    pub peaks: Vec<RowPeaks>,
    /// The wind of a sample of a wind-on campaign (every sample of one has it).
    pub wind: Option<SampleWind>,
    /// Vehicle safety and comfort of a campaign with vehicle outputs (every sample of one has
    /// it: scenarios with `[vehicle_wind]` or `contact = "unilateral"`).
    pub vehicles: Option<SampleVehicles>,
    /// The trains and running-safety maxima of a sample of a rail campaign (every sample of one
    /// has it).
    pub rail: Option<SampleRail>,
}

/// The columns of a rail campaign's running-safety maxima (docs/rail.md §Indices and limits),
/// each with the name its exceedance has in `rail_exceeded`, in [`SampleRail::maxima`] order.
pub const RAIL_INDEX_COLUMNS: [(&str, &str); 8] = [
    ("max_derailment_qp", "derailment"),
    ("max_wheel_unloading", "unloading"),
    ("max_wheelset_lateral_n", "lateral_force"),
    ("max_overturning", "overturning"),
    ("max_body_acc_z_mps2", "body_acc_z"),
    ("max_body_acc_y_mps2", "body_acc_y"),
    ("max_sperling_z", "sperling_z"),
    ("max_sperling_y", "sperling_y"),
];

/// The trains of a rail campaign's sample and the maxima of the indices over its cars.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleRail {
    pub n_trains: u32,
    /// The trains' composition names in entry order joined by `+` (`none` without trains).
    pub compositions: String,
    /// Over the sample's cars: Q/P, ΔP/P̄, |H| (N), D, |body acceleration| vertical and
    /// lateral (m/s²), Sperling W_z and W_y (NaN when nothing was simulated).
    pub maxima: [f64; 8],
    /// The indices of [`RAIL_INDEX_COLUMNS`] that any car exceeded, joined by `+` (in that
    /// order), or `none`.
    pub exceeded: String,
}

impl SampleRail {
    /// No car simulated (an empty window, or a sample that failed).
    pub fn none(n_trains: u32, compositions: String) -> Self {
        Self {
            n_trains,
            compositions,
            maxima: [f64::NAN; 8],
            exceeded: "none".into(),
        }
    }
}

/// The vehicle safety and comfort of a sample over all its vehicles (docs/vehicles.md).
#[derive(Debug, Clone, PartialEq)]
pub struct SampleVehicles {
    /// Smallest wheel force of any vehicle (N; NaN when nothing was simulated).
    pub min_wheel_force_n: f64,
    /// A wheel force reached 0 (lift-off; with bilateral tyres: tension).
    pub lift_off: bool,
    /// Largest axle load-transfer ratio.
    pub max_ltr: f64,
    /// Largest ISO 2631-1 total value a_v at a driver's seat (m/s²) and its Annex C level (1–6).
    pub max_av_mps2: f64,
    pub comfort_level: u32,
    /// The accident types that occurred (`overturning`, `side_slip`, `yaw` joined by `+`, or
    /// `none`).
    pub accident: String,
    /// Largest |lane offset| (m) and |yaw| (rad) of the vehicles moving freely sideways
    /// (slip-angle tyres; columns `max_lane_offset_m`, `max_yaw_rad`); None without any.
    pub lateral: Option<[f64; 2]>,
}

impl SampleVehicles {
    /// The extremes over a sample's vehicles (`accident`: the types any vehicle had).
    pub fn of(v: &[VehicleOutcome]) -> Self {
        let finite_min = |a: f64, b: f64| if b.is_nan() { a } else { a.min(b) };
        let max_av = v.iter().map(|o| o.a_v).fold(f64::NAN, f64::max);
        Self {
            min_wheel_force_n: v
                .iter()
                .map(|o| o.min_wheel_force)
                .fold(f64::NAN, finite_min),
            lift_off: v.iter().any(|o| o.lift_off.is_some()),
            max_ltr: v.iter().map(|o| o.max_ltr).fold(f64::NAN, f64::max),
            max_av_mps2: max_av,
            comfort_level: if max_av.is_nan() {
                0
            } else {
                comfort_level(max_av) as u32
            },
            accident: accident_label(
                v.iter().any(|o| o.accidents.overturning),
                v.iter().any(|o| o.accidents.side_slip),
                v.iter().any(|o| o.accidents.yaw),
            ),
            lateral: v.iter().any(|o| o.free_lateral).then(|| {
                let free = || v.iter().filter(|o| o.free_lateral);
                [
                    free().map(|o| o.max_offset).fold(0.0, f64::max),
                    free().map(|o| o.max_yaw).fold(0.0, f64::max),
                ]
            }),
        }
    }

    /// With `free` (a campaign with slip-angle tyres, whose samples all carry the lateral
    /// columns): the lateral extremes, NaN for a sample that was not simulated or has no vehicle
    /// moving sideways; without, none.
    pub fn free_lateral(self, free: bool) -> Self {
        let lateral = free.then(|| self.lateral.unwrap_or([f64::NAN; 2]));
        Self { lateral, ..self }
    }

    /// Nothing simulated.
    pub fn none() -> Self {
        Self {
            min_wheel_force_n: f64::NAN,
            lift_off: false,
            max_ltr: f64::NAN,
            max_av_mps2: f64::NAN,
            comfort_level: 0,
            accident: "none".into(),
            lateral: None,
        }
    }
}

/// The `accident` label of a set of flags: the types in a fixed order joined by `+`, or `none`.
pub fn accident_label(overturning: bool, side_slip: bool, yaw: bool) -> String {
    let names: Vec<&str> = [
        (overturning, "overturning"),
        (side_slip, "side_slip"),
        (yaw, "yaw"),
    ]
    .into_iter()
    .filter_map(|(on, n)| on.then_some(n))
    .collect();
    if names.is_empty() {
        "none".into()
    } else {
        names.join("+")
    }
}

/// The wind-on numbers of a sample (docs/wind.md, docs/campaign.md).
#[derive(Debug, Clone, PartialEq)]
pub struct SampleWind {
    /// Mean wind speed at the deck (m/s).
    pub speed_mps: f64,
    /// Per response of the basis, in basis order.
    pub rows: Vec<WindPeaks>,
}

/// The wind-on peaks and wind-only statistics of one response of a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindPeaks {
    /// ext[R_wt − R_w] and ext[R_wt − R̄_w] on the side of the static peak.
    pub dynamic_peak_sub: f64,
    pub dynamic_peak_tot: f64,
    /// The wind-only response R_w over the peak window: mean, standard deviation, and extreme on
    /// the side of the static peak.
    pub mean: f64,
    pub rms: f64,
    pub peak: f64,
}

impl Default for WindPeaks {
    /// Nothing simulated: NaN.
    fn default() -> Self {
        Self {
            dynamic_peak_sub: f64::NAN,
            dynamic_peak_tot: f64::NAN,
            mean: f64::NAN,
            rms: f64::NAN,
            peak: f64::NAN,
        }
    }
}

/// A response of the basis as the table labels it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ResponseLabel {
    pub span: String,
    pub point: String,
    pub quantity: Quantity,
}

/// A column of scenario factors repeated on every row.
#[derive(Debug, Clone, PartialEq)]
pub enum Factor {
    /// A number (e.g. `speed_kmh`; NaN when it varies per vehicle).
    Number(f64),
    /// A categorical label (e.g. `roughness`, `[campaign.factors]`).
    Label(String),
}

/// The row status and (1 + I) of one response of a sample (see the module invariant).
fn judge(s: &SampleRecord, p: &RowPeaks) -> (SampleStatus, f64, String) {
    if s.status != SampleStatus::Ok {
        return (s.status, f64::NAN, s.message.clone());
    }
    if !(p.static_peak.is_finite() && p.dynamic_peak.is_finite()) {
        return (
            SampleStatus::NonFinite,
            f64::NAN,
            format!(
                "non-finite peak (static {}, dynamic {})",
                p.static_peak, p.dynamic_peak
            ),
        );
    }
    if p.static_peak == 0.0 {
        return (
            SampleStatus::NonFinite,
            f64::NAN,
            "the static peak is 0, so (1 + I) is undefined (no load reached this response)".into(),
        );
    }
    let i = p.dynamic_peak / p.static_peak;
    if !i.is_finite() {
        return (
            SampleStatus::NonFinite,
            f64::NAN,
            format!("(1 + I) = {i} is not finite"),
        );
    }
    (SampleStatus::Ok, i, String::new())
}

/// The rows of `samples` in table order: per sample, the responses in `order` (indices into the
/// basis order, sorted by point and quantity), then the factor columns.
pub fn samples_table(
    samples: &[SampleRecord],
    responses: &[ResponseLabel],
    order: &[usize],
    factors: &[(String, Factor)],
) -> Table {
    let n = samples.len() * order.len();
    let mut c = Rows::default();
    let windy = samples.iter().any(|s| s.wind.is_some());
    let mut w = WindRows::default();
    let vehicular = samples.iter().any(|s| s.vehicles.is_some());
    let lateral = samples
        .iter()
        .any(|s| s.vehicles.as_ref().is_some_and(|v| v.lateral.is_some()));
    let mut v = VehicleRows::default();
    let railway = samples.iter().any(|s| s.rail.is_some());
    let mut rail = RailRows::default();
    for s in samples {
        for &j in order {
            let r = &responses[j];
            let p = s.peaks.get(j).copied().unwrap_or_default();
            let (status, impact, message) = judge(s, &p);
            c.sample_id.push(s.sample_id);
            c.seed.push(s.seed);
            c.window_start_s.push(s.window_start_s);
            c.n_vehicles.push(s.n_vehicles);
            c.n_axles_total.push(s.n_axles_total);
            c.mean_speed_mps.push(s.mean_speed_mps);
            c.span.push(r.span.clone());
            c.point.push(r.point.clone());
            c.quantity.push(r.quantity.as_str().to_string());
            c.unit.push(r.quantity.unit().to_string());
            c.static_peak.push(p.static_peak);
            c.dynamic_peak.push(p.dynamic_peak);
            c.impact_factor.push(impact);
            c.t_dynamic_peak_s.push(p.t_dynamic_peak_s);
            c.status.push(status.as_str().to_string());
            c.message.push(message);
            c.cpu_s.push(s.cpu_s);
            c.mean_iterations.push(s.mean_iterations);
            c.max_body_acc.push(s.max_body_acc_mps2);
            if windy {
                let speed = s.wind.as_ref().map_or(f64::NAN, |x| x.speed_mps);
                let r = s
                    .wind
                    .as_ref()
                    .and_then(|x| x.rows.get(j).copied())
                    .unwrap_or_default();
                let ok = status == SampleStatus::Ok;
                let ratio = |d: f64| if ok { d / p.static_peak } else { f64::NAN };
                w.speed.push(speed);
                w.sub.push(ratio(r.dynamic_peak_sub));
                w.tot.push(ratio(r.dynamic_peak_tot));
                w.mean.push(r.mean);
                w.rms.push(r.rms);
                w.peak.push(r.peak);
            }
            if vehicular {
                let x = s.vehicles.clone().unwrap_or_else(SampleVehicles::none);
                v.min_force.push(x.min_wheel_force_n);
                v.lift_off.push(x.lift_off);
                v.max_ltr.push(x.max_ltr);
                v.max_av.push(x.max_av_mps2);
                v.level.push(x.comfort_level);
                v.accident.push(x.accident);
                let [offset, yaw] = x.lateral.unwrap_or([f64::NAN; 2]);
                v.max_offset.push(offset);
                v.max_yaw.push(yaw);
            }
            if railway {
                let x = s
                    .rail
                    .clone()
                    .unwrap_or_else(|| SampleRail::none(0, "none".into()));
                rail.n_trains.push(x.n_trains);
                rail.compositions.push(x.compositions);
                for (col, m) in rail.maxima.iter_mut().zip(x.maxima) {
                    col.push(m);
                }
                rail.exceeded.push(x.exceeded);
            }
        }
    }
    let mut t = Table::new()
        .with("sample_id", Column::U64(c.sample_id))
        .with("seed", Column::U64(c.seed))
        .with("window_start_s", Column::F64(c.window_start_s))
        .with("n_vehicles", Column::U32(c.n_vehicles))
        .with("n_axles_total", Column::U32(c.n_axles_total))
        .with("mean_speed_mps", Column::F64(c.mean_speed_mps))
        .with("span", Column::Cat(c.span))
        .with("point", Column::Cat(c.point))
        .with("quantity", Column::Cat(c.quantity))
        .with("unit", Column::Cat(c.unit))
        .with("static_peak", Column::F64(c.static_peak))
        .with("dynamic_peak", Column::F64(c.dynamic_peak))
        .with("impact_factor", Column::F64(c.impact_factor))
        .with("t_dynamic_peak_s", Column::F64(c.t_dynamic_peak_s))
        .with("status", Column::Cat(c.status))
        .with("message", Column::Str(c.message))
        .with("cpu_s", Column::F64(c.cpu_s))
        .with("mean_iterations", Column::F64(c.mean_iterations))
        .with("max_body_acc_mps2", Column::F64(c.max_body_acc));
    if windy {
        for (k, v) in [
            ("wind_speed_mps", w.speed),
            ("impact_factor_sub", w.sub),
            ("impact_factor_tot", w.tot),
            ("wind_mean", w.mean),
            ("wind_rms", w.rms),
            ("wind_peak", w.peak),
        ] {
            t.push(k, Column::F64(v));
        }
    }
    if vehicular {
        t.push("min_wheel_force_n", Column::F64(v.min_force));
        t.push("lift_off", Column::Bool(v.lift_off));
        t.push("max_ltr", Column::F64(v.max_ltr));
        t.push("max_av_mps2", Column::F64(v.max_av));
        t.push("comfort_level", Column::U32(v.level));
        t.push("accident", Column::Cat(v.accident));
        if lateral {
            t.push("max_lane_offset_m", Column::F64(v.max_offset));
            t.push("max_yaw_rad", Column::F64(v.max_yaw));
        }
    }
    if railway {
        t.push("n_trains", Column::U32(rail.n_trains));
        t.push("compositions", Column::Cat(rail.compositions));
        for ((name, _), m) in RAIL_INDEX_COLUMNS.iter().zip(rail.maxima) {
            t.push(name, Column::F64(m));
        }
        t.push("rail_exceeded", Column::Cat(rail.exceeded));
    }
    for (k, v) in factors {
        t.push(
            k,
            match v {
                Factor::Number(x) => Column::F64(vec![*x; n]),
                Factor::Label(s) => Column::Cat(vec![s.clone(); n]),
            },
        );
    }
    t
}

#[derive(Default)]
struct Rows {
    sample_id: Vec<u64>,
    seed: Vec<u64>,
    window_start_s: Vec<f64>,
    n_vehicles: Vec<u32>,
    n_axles_total: Vec<u32>,
    mean_speed_mps: Vec<f64>,
    span: Vec<String>,
    point: Vec<String>,
    quantity: Vec<String>,
    unit: Vec<String>,
    static_peak: Vec<f64>,
    dynamic_peak: Vec<f64>,
    impact_factor: Vec<f64>,
    t_dynamic_peak_s: Vec<f64>,
    status: Vec<String>,
    message: Vec<String>,
    cpu_s: Vec<f64>,
    mean_iterations: Vec<f64>,
    max_body_acc: Vec<f64>,
}

/// The rate of one accident type (or of lift-off) over the samples that finished `ok`, with its
/// Wilson score interval (95 %, `stats::summary::wilson_interval`).
#[derive(Debug, Clone, PartialEq)]
pub struct AccidentRate {
    /// `overturning`, `side_slip`, `yaw`, `any` (any of the three) or `lift_off`.
    pub kind: &'static str,
    pub events: u64,
    pub samples: u64,
    pub rate: f64,
    pub lower: f64,
    pub upper: f64,
}

/// Accident and lift-off rates per sample of a samples table with the vehicle columns (None
/// without them). A sample counts once (its rows repeat the sample's values) when its status is
/// `ok`.
pub fn accident_rates(t: &Table) -> Result<Option<Vec<AccidentRate>>> {
    if t.column("accident").is_none() {
        return Ok(None);
    }
    let lift = t.bools("lift_off")?;
    flag_rates(
        t,
        "accident",
        &["overturning", "side_slip", "yaw"],
        Some(lift),
    )
    .map(Some)
}

/// Rates of the rail limits exceeded per sample (`rail_exceeded`, per index of
/// [`RAIL_INDEX_COLUMNS`] and `any`) of a rail campaign's samples table (None without the
/// column), as [`accident_rates`] counts them.
pub fn rail_exceedance_rates(t: &Table) -> Result<Option<Vec<AccidentRate>>> {
    if t.column("rail_exceeded").is_none() {
        return Ok(None);
    }
    let kinds: Vec<&'static str> = RAIL_INDEX_COLUMNS.iter().map(|(_, k)| *k).collect();
    flag_rates(t, "rail_exceeded", &kinds, None).map(Some)
}

/// Per-sample rates of the `+`-joined flags of a text column over the `ok` samples: one per
/// kind, `any` (not `none`), and `lift_off` when its column is given.
fn flag_rates(
    t: &Table,
    column: &str,
    kinds: &[&'static str],
    lift: Option<&[bool]>,
) -> Result<Vec<AccidentRate>> {
    let (id, st, labels) = (t.u64s("sample_id")?, t.strs("status")?, t.strs(column)?);
    let mut names = kinds.to_vec();
    names.push("any");
    if lift.is_some() {
        names.push("lift_off");
    }
    let mut events = vec![0u64; names.len()];
    let mut n = 0u64;
    let mut k = 0;
    while k < id.len() {
        let mut e = k;
        let mut ok = true;
        while e < id.len() && id[e] == id[k] {
            ok &= st[e] == SampleStatus::Ok.as_str();
            e += 1;
        }
        if ok {
            n += 1;
            let types: Vec<&str> = labels[k].split('+').collect();
            for (j, kind) in kinds.iter().enumerate() {
                events[j] += types.contains(kind) as u64;
            }
            events[kinds.len()] += (labels[k] != "none") as u64;
            if let Some(l) = lift {
                events[kinds.len() + 1] += l[k] as u64;
            }
        }
        k = e;
    }
    Ok(names
        .iter()
        .zip(events)
        .map(|(&kind, ev)| {
            let (lower, upper) = wilson_interval(ev, n, Z_95);
            AccidentRate {
                kind,
                events: ev,
                samples: n,
                rate: if n > 0 {
                    ev as f64 / n as f64
                } else {
                    f64::NAN
                },
                lower,
                upper,
            }
        })
        .collect())
}

/// The vehicle columns (one value per row).
#[derive(Default)]
struct VehicleRows {
    min_force: Vec<f64>,
    lift_off: Vec<bool>,
    max_ltr: Vec<f64>,
    max_av: Vec<f64>,
    level: Vec<u32>,
    accident: Vec<String>,
    max_offset: Vec<f64>,
    max_yaw: Vec<f64>,
}

/// The rail columns (one value per row).
#[derive(Default)]
struct RailRows {
    n_trains: Vec<u32>,
    compositions: Vec<String>,
    maxima: [Vec<f64>; 8],
    exceeded: Vec<String>,
}

/// The wind-on columns (one value per row).
#[derive(Default)]
struct WindRows {
    speed: Vec<f64>,
    sub: Vec<f64>,
    tot: Vec<f64>,
    mean: Vec<f64>,
    rms: Vec<f64>,
    peak: Vec<f64>,
}

/// Per-sample facts of a samples table, gathered table by table (the shards of a merge): the
/// samples by status (a sample's worst row status) and the sum of their `cpu_s` (one value per
/// sample). The rows of a sample must be consecutive and in one table (true of every samples,
/// part and shard table: they are sorted by sample).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SampleTotals {
    pub by_status: BTreeMap<SampleStatus, u64>,
    pub samples: u64,
    pub cpu_s_sum: f64,
}

impl SampleTotals {
    /// The totals of one table.
    pub fn of(t: &Table) -> Result<Self> {
        let mut s = Self::default();
        s.add(t)?;
        Ok(s)
    }

    /// Adds the samples of `t`.
    pub fn add(&mut self, t: &Table) -> Result<()> {
        if t.n_rows() == 0 {
            return Ok(());
        }
        let (id, st, cpu) = (t.u64s("sample_id")?, t.strs("status")?, t.f64s("cpu_s")?);
        let mut k = 0;
        while k < id.len() {
            let mut worst = SampleStatus::Ok;
            let mut e = k;
            while e < id.len() && id[e] == id[k] {
                let s = SampleStatus::from_name(&st[e])
                    .ok_or_else(|| anyhow!("unknown status `{}` in the samples table", st[e]))?;
                worst = worst.max(s);
                e += 1;
            }
            *self.by_status.entry(worst).or_insert(0) += 1;
            self.samples += 1;
            self.cpu_s_sum += cpu[k];
            k = e;
        }
        Ok(())
    }

    /// Mean CPU time of a sample (s; 0 without samples).
    pub fn cpu_s_mean(&self) -> f64 {
        if self.samples > 0 {
            self.cpu_s_sum / self.samples as f64
        } else {
            0.0
        }
    }
}

/// The (1 + I) values of one span × point × quantity and the factors of their samples.
#[derive(Debug, Clone)]
pub struct Group {
    pub span: String,
    pub point: String,
    pub quantity: String,
    /// (1 + I) of the rows with status `ok`.
    pub values: Vec<f64>,
    /// `n_vehicles`, `n_axles_total` and `mean_speed_mps` of those rows.
    pub n_vehicles: Vec<f64>,
    pub n_axles_total: Vec<f64>,
    pub mean_speed_mps: Vec<f64>,
    /// Rows left out of the statistics, by status.
    pub excluded: BTreeMap<String, u64>,
}

impl Group {
    /// Rows left out (every status but ok).
    pub fn n_excluded(&self) -> u64 {
        self.excluded.values().sum()
    }

    /// Rows left out because they failed (every status but ok and empty).
    pub fn n_failed(&self) -> u64 {
        self.excluded
            .iter()
            .filter(|(s, _)| s.as_str() != SampleStatus::Empty.as_str())
            .map(|(_, n)| n)
            .sum()
    }
}

fn scan(pattern: &str) -> Result<LazyFrame> {
    let lf = LazyFrame::scan_parquet(PlRefPath::new(pattern), ScanArgsParquet::default())
        .map_err(|e| anyhow!("scanning {pattern}: {e}"))?;
    // categorical columns are compared as text
    Ok(lf.with_columns([
        col("span").cast(DataType::String),
        col("point").cast(DataType::String),
        col("quantity").cast(DataType::String),
        col("status").cast(DataType::String),
    ]))
}

/// Reads the groups of a samples table (a file or a glob over part/shard files) with a polars
/// lazy scan, sorted by (span, point, quantity).
pub fn groups(pattern: &str) -> Result<Vec<Group>> {
    groups_of(pattern, "impact_factor", None)
}

/// Whether a samples table has a column.
pub fn has_column(pattern: &str, name: &str) -> Result<bool> {
    let schema = LazyFrame::scan_parquet(PlRefPath::new(pattern), ScanArgsParquet::default())
        .map_err(|e| anyhow!("scanning {pattern}: {e}"))?
        .collect_schema()
        .map_err(|e| anyhow!("reading the schema of {pattern}: {e}"))?;
    Ok(schema.get(name).is_some())
}

/// The distinct `wind_speed_mps` of a wind-on samples table, increasing.
pub fn wind_speeds(pattern: &str) -> Result<Vec<f64>> {
    let df = scan(pattern)?
        .select([col("wind_speed_mps").unique().sort(Default::default())])
        .collect()
        .map_err(|e| anyhow!("reading the wind speeds of {pattern}: {e}"))?;
    Ok(df
        .column("wind_speed_mps")?
        .f64()?
        .into_no_null_iter()
        .filter(|v| v.is_finite())
        .collect())
}

/// As [`groups`], with the values of column `value` (an impact factor: `impact_factor`,
/// `impact_factor_sub`, `impact_factor_tot`) and, when `wind_speed` is given, only the rows at
/// that `wind_speed_mps`.
pub fn groups_of(pattern: &str, value: &str, wind_speed: Option<f64>) -> Result<Vec<Group>> {
    let ok = col("status").eq(lit(SampleStatus::Ok.as_str()));
    let keys = ["span", "point", "quantity"];
    let subset = |lf: LazyFrame| match wind_speed {
        Some(u) => lf.filter(col("wind_speed_mps").eq(lit(u))),
        None => lf,
    };
    let df = subset(scan(pattern)?)
        .group_by(keys.map(col))
        .agg([
            col(value).filter(ok.clone()).alias("values"),
            col("n_vehicles")
                .cast(DataType::Float64)
                .filter(ok.clone())
                .alias("nv"),
            col("n_axles_total")
                .cast(DataType::Float64)
                .filter(ok.clone())
                .alias("na"),
            col("mean_speed_mps").filter(ok.clone()).alias("speed"),
        ])
        .sort(keys, SortMultipleOptions::default())
        .collect()
        .map_err(|e| anyhow!("aggregating {pattern}: {e}"))?;
    let excluded = subset(scan(pattern)?)
        .filter(ok.not())
        .group_by([col("span"), col("point"), col("quantity"), col("status")])
        .agg([col("sample_id").count().alias("n")])
        .collect()
        .map_err(|e| anyhow!("counting the excluded rows of {pattern}: {e}"))?;
    let text = |df: &polars::prelude::DataFrame, name: &str| -> Result<Vec<String>> {
        let c = df.column(name)?.str()?.clone();
        Ok((0..df.height())
            .map(|i| c.get(i).unwrap_or("").to_string())
            .collect())
    };
    let lists = |name: &str| -> Result<Vec<Vec<f64>>> {
        let l = df.column(name)?.list()?.clone();
        (0..df.height())
            .map(|i| match l.get_as_series(i) {
                Some(s) => Ok(s.f64()?.into_no_null_iter().collect()),
                None => Ok(vec![]),
            })
            .collect()
    };
    let (span, point, quantity) = (
        text(&df, "span")?,
        text(&df, "point")?,
        text(&df, "quantity")?,
    );
    let (values, nv, na, speed) = (
        lists("values")?,
        lists("nv")?,
        lists("na")?,
        lists("speed")?,
    );
    let (es, ep, eq, est) = (
        text(&excluded, "span")?,
        text(&excluded, "point")?,
        text(&excluded, "quantity")?,
        text(&excluded, "status")?,
    );
    let en = excluded.column("n")?.cast(&DataType::UInt64)?;
    let en = en.u64()?.clone();
    let mut out = Vec::with_capacity(df.height());
    for i in 0..df.height() {
        if let Some(v) = values[i].iter().find(|v| !v.is_finite()) {
            bail!(
                "{pattern}: a row with status ok holds (1 + I) = {v} ({} {} {}): the table is corrupt",
                span[i],
                point[i],
                quantity[i]
            );
        }
        let mut ex = BTreeMap::new();
        for k in 0..excluded.height() {
            if (&es[k], &ep[k], &eq[k]) == (&span[i], &point[i], &quantity[i]) {
                *ex.entry(est[k].clone()).or_insert(0) += en.get(k).unwrap_or(0);
            }
        }
        out.push(Group {
            span: span[i].clone(),
            point: point[i].clone(),
            quantity: quantity[i].clone(),
            values: values[i].clone(),
            n_vehicles: nv[i].clone(),
            n_axles_total: na[i].clone(),
            mean_speed_mps: speed[i].clone(),
            excluded: ex,
        });
    }
    Ok(out)
}

/// Rows of a samples table (a file or a glob) whose float `column` is above `limit`, NaN not
/// counted (a lazy scan of that column).
pub fn rows_above(pattern: &str, column: &str, limit: f64) -> Result<u64> {
    let df = LazyFrame::scan_parquet(PlRefPath::new(pattern), ScanArgsParquet::default())?
        .filter(col(column).is_not_nan().and(col(column).gt(lit(limit))))
        .select([col(column).count().alias("n")])
        .collect()?;
    let n = df.column("n")?.cast(&DataType::UInt64)?;
    Ok(n.u64()?.get(0).unwrap_or(0))
}

/// Mean axles per vehicle over the samples of a table (one row per sample counted).
pub fn mean_axles_per_vehicle(pattern: &str) -> Result<f64> {
    let df = LazyFrame::scan_parquet(PlRefPath::new(pattern), ScanArgsParquet::default())?
        .group_by([col("sample_id")])
        .agg([col("n_axles_total").first(), col("n_vehicles").first()])
        .select([
            col("n_axles_total")
                .cast(DataType::Float64)
                .sum()
                .alias("a"),
            col("n_vehicles").cast(DataType::Float64).sum().alias("v"),
        ])
        .collect()?;
    let a = df.column("a")?.f64()?.get(0).unwrap_or(0.0);
    let v = df.column("v")?.f64()?.get(0).unwrap_or(0.0);
    Ok(if v > 0.0 { a / v } else { 2.0 })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(status: SampleStatus, peaks: Vec<RowPeaks>) -> SampleRecord {
        SampleRecord {
            sample_id: 0,
            seed: 1,
            window_start_s: 0.0,
            n_vehicles: 1,
            n_axles_total: 2,
            mean_speed_mps: 20.0,
            status,
            message: String::new(),
            cpu_s: 0.1,
            mean_iterations: 2.0,
            max_body_acc_mps2: 0.3,
            vehicles: None,
            rail: None,
            peaks,
            wind: None,
        }
    }

    #[test]
    fn no_ok_row_holds_a_non_finite_value() {
        let p = |s: f64, d: f64| RowPeaks {
            static_peak: s,
            dynamic_peak: d,
            t_dynamic_peak_s: 1.0,
        };
        let labels: Vec<ResponseLabel> = ["a", "b", "c", "d"]
            .iter()
            .map(|n| ResponseLabel {
                span: "1".into(),
                point: n.to_string(),
                quantity: Quantity::Displacement,
            })
            .collect();
        let s = sample(
            SampleStatus::Ok,
            vec![p(2.0, 2.2), p(0.0, 0.0), p(f64::NAN, 1.0), p(1e-300, 1e10)],
        );
        let t = samples_table(&[s], &labels, &[0, 1, 2, 3], &[]);
        let dir = tempfile::tempdir().unwrap();
        let m = dir.path().join("m.parquet");
        t.write_parquet(&m).unwrap();
        let (st, imp, msg) = (
            t.strs("status").unwrap(),
            t.f64s("impact_factor").unwrap(),
            t.strs("message").unwrap(),
        );
        assert_eq!(st, ["ok", "non_finite", "non_finite", "non_finite"]);
        assert!((imp[0] - 1.1).abs() < 1e-15);
        assert!(msg[1].contains("static peak is 0") && msg[2].contains("non-finite"));
        // a failed sample keeps its status on every row, with the message
        let mut f = sample(SampleStatus::NotConverged, vec![p(2.0, 2.2); 4]);
        f.message = "coupling not converged at t = 1 s".into();
        let t = samples_table(&[f], &labels, &[0, 1, 2, 3], &[]);
        assert!(t
            .strs("status")
            .unwrap()
            .iter()
            .all(|s| s == "not_converged"));
        assert!(t.f64s("impact_factor").unwrap().iter().all(|v| v.is_nan()));
        let p = dir.path().join("s.parquet");
        t.write_parquet(&p).unwrap();
        // NaN (1 + I) of the non-ok rows is never above a limit; (1 + I) = 1.1 is above 1.05
        let m = m.to_string_lossy().to_string();
        assert_eq!(rows_above(&m, "impact_factor", 1.05).unwrap(), 1);
        assert_eq!(rows_above(&m, "impact_factor", 1.2).unwrap(), 0);
        assert_eq!(
            rows_above(&p.to_string_lossy(), "impact_factor", 0.0).unwrap(),
            0
        );
        let totals = SampleTotals::of(&t).unwrap();
        assert_eq!(totals.by_status.get(&SampleStatus::NotConverged), Some(&1));
        assert_eq!((totals.samples, totals.cpu_s_mean()), (1, 0.1));
    }
}

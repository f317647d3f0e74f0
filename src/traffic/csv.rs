//! wvb's CSV record format (one vehicle a row; see docs/traffic.md for the field list).
//!
//! A header row names the columns (any order). Required: `time_s`, `lane`, `direction`,
//! `n_axles`. Optional: `speed_mps` or `speed_kmh`; `axle_weights_n` or `axle_weights_kn`
//! (`;`-separated, front to rear); `axle_spacings_m` (`;`-separated); `track_width_m`; `class`;
//! `gvw_n` or `gvw_kn`; `filled`. Empty optional cells are filled (templates or defaults) and
//! reported. Lines starting with `#` and blank lines are ignored.
use std::fmt::Write as _;

use anyhow::{bail, Result};

use crate::shared::text::{quote_field, split_fields};
use crate::shared::Direction;
use crate::traffic::record::{
    check_record, FilledFields, Origins, ReadOptions, RecordError, RecordSet, SkippedRow,
    VehicleRecord,
};
use crate::traffic::template;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Col {
    Time,
    Lane,
    Direction,
    Speed { kmh: bool },
    NAxles,
    Weights { kn: bool },
    Spacings,
    Track,
    Class,
    Gvw { kn: bool },
    Filled,
}

const KNOWN: &str = "time_s, lane, direction, speed_mps|speed_kmh, n_axles, \
                     axle_weights_n|axle_weights_kn, axle_spacings_m, track_width_m, class, \
                     gvw_n|gvw_kn, filled";

fn col_of(name: &str) -> Option<Col> {
    Some(match name {
        "time_s" => Col::Time,
        "lane" => Col::Lane,
        "direction" => Col::Direction,
        "speed_mps" => Col::Speed { kmh: false },
        "speed_kmh" => Col::Speed { kmh: true },
        "n_axles" => Col::NAxles,
        "axle_weights_n" => Col::Weights { kn: false },
        "axle_weights_kn" => Col::Weights { kn: true },
        "axle_spacings_m" => Col::Spacings,
        "track_width_m" => Col::Track,
        "class" => Col::Class,
        "gvw_n" => Col::Gvw { kn: false },
        "gvw_kn" => Col::Gvw { kn: true },
        "filled" => Col::Filled,
        _ => return None,
    })
}

fn same_kind(a: Col, b: Col) -> bool {
    std::mem::discriminant(&a) == std::mem::discriminant(&b)
}

/// Parses a time: seconds (`3725.5`) or a clock `HH:MM:SS[.fff]` (hours may exceed 23).
fn parse_time(s: &str) -> Option<f64> {
    if let Ok(v) = s.parse::<f64>() {
        return Some(v);
    }
    let p: Vec<&str> = s.split(':').collect();
    if p.len() != 3 {
        return None;
    }
    let h: u32 = p[0].parse().ok()?;
    let m: u32 = p[1].parse().ok()?;
    let sec: f64 = p[2].parse().ok()?;
    if m >= 60 || !(0.0..60.0).contains(&sec) {
        return None;
    }
    Some(h as f64 * 3600.0 + m as f64 * 60.0 + sec)
}

fn parse_direction(s: &str) -> Option<Direction> {
    match s.to_ascii_lowercase().as_str() {
        "increasing" | "inc" | "+" => Some(Direction::Increasing),
        "decreasing" | "dec" | "-" => Some(Direction::Decreasing),
        _ => None,
    }
}

struct Ctx<'a> {
    file: &'a str,
    line: usize,
}

impl Ctx<'_> {
    fn err(
        &self,
        column: usize,
        problem: impl Into<String>,
        fix: impl Into<String>,
    ) -> RecordError {
        RecordError {
            file: self.file.to_string(),
            line: self.line,
            column,
            problem: problem.into(),
            fix: fix.into(),
        }
    }
}

/// Parses CSV text (fields split by [`split_fields`]: a quoted field may hold commas).
pub(crate) fn parse(text: &str, file: &str, opts: &ReadOptions) -> Result<(RecordSet, Origins)> {
    let mut set = RecordSet::default();
    let mut parsed = Origins {
        lines: vec![],
        lane_columns: vec![],
    };
    let mut header: Option<Vec<Col>> = None;
    let mut prev_time: Option<(f64, usize)> = None;
    let mut data_row: u64 = 0;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim_end_matches('\r');
        if line.trim().is_empty() || line.starts_with('#') {
            continue;
        }
        let ctx = Ctx { file, line: i + 1 };
        let Some(cols) = &header else {
            let mut cols: Vec<Col> = Vec::new();
            let names = split_fields(line)
                .map_err(|e| ctx.err(e.field, e.problem, "close the quote of the header field"))?;
            for (j, name) in names.iter().enumerate() {
                let name = name.trim().to_ascii_lowercase();
                let Some(c) = col_of(&name) else {
                    return Err(ctx
                        .err(
                            j + 1,
                            format!("unknown column '{name}' in the header"),
                            format!("use the column names {KNOWN}"),
                        )
                        .into());
                };
                if cols.iter().any(|&o| same_kind(o, c)) {
                    return Err(ctx
                        .err(
                            j + 1,
                            format!("column '{name}' given twice"),
                            "keep one column per field",
                        )
                        .into());
                }
                cols.push(c);
            }
            for (need, name) in [
                (Col::Time, "time_s"),
                (Col::Lane, "lane"),
                (Col::Direction, "direction"),
                (Col::NAxles, "n_axles"),
            ] {
                if !cols.contains(&need) {
                    return Err(ctx
                        .err(
                            1,
                            format!("the header has no '{name}' column"),
                            format!("add a '{name}' column (required: time_s, lane, direction, n_axles)"),
                        )
                        .into());
                }
            }
            header = Some(cols);
            continue;
        };
        set.report.rows += 1;
        let row = data_row;
        data_row += 1;
        match parse_row(line, cols, &ctx, row, prev_time) {
            Ok(rec) => {
                prev_time = Some((rec.time_s, ctx.line));
                set.report.count_filled(&rec.filled);
                set.records.push(rec);
                parsed.lines.push(ctx.line);
                parsed
                    .lane_columns
                    .push(cols.iter().position(|&c| c == Col::Lane).unwrap_or(0) + 1);
            }
            Err(e) => {
                if opts.lenient {
                    set.report.skipped.push(SkippedRow {
                        line: ctx.line,
                        reason: e.to_string(),
                    });
                } else {
                    return Err(e.into());
                }
            }
        }
    }
    if header.is_none() {
        bail!("{file}: no header row; fix: start the file with a header such as `time_s,lane,direction,n_axles,...`");
    }
    Ok((set, parsed))
}

/// An item of a `;`-separated list that is not a number.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("'{0}' is not a number")]
struct NotANumber(String);

fn parse_list(s: &str, scale: f64) -> Result<Vec<f64>, NotANumber> {
    s.split(';')
        .map(|v| {
            let v = v.trim();
            v.parse::<f64>()
                .map(|x| x * scale)
                .map_err(|_| NotANumber(v.to_string()))
        })
        .collect()
}

fn parse_row(
    line: &str,
    cols: &[Col],
    ctx: &Ctx,
    row: u64,
    prev_time: Option<(f64, usize)>,
) -> Result<VehicleRecord, RecordError> {
    let fields = split_fields(line).map_err(|e| {
        ctx.err(
            e.field,
            e.problem,
            "close the quotes of quoted fields (a quote inside one is written \"\")",
        )
    })?;
    if fields.len() != cols.len() {
        return Err(ctx.err(
            fields.len().min(cols.len()) + 1,
            format!(
                "{} fields where the header has {}",
                fields.len(),
                cols.len()
            ),
            "give one value (possibly empty) per header column; lists inside a field are separated by ';'",
        ));
    }
    let pos = |c: Col| cols.iter().position(|&o| same_kind(o, c)).map(|p| p + 1);
    let mut r = template::empty_record();
    let mut n_axles = 0usize;
    let mut weights: Option<Vec<f64>> = None;
    let mut spacings: Option<Vec<f64>> = None;
    let mut gvw: Option<(f64, usize)> = None;
    let mut speed_given = false;
    let mut track_given = false;
    let mut flags = FilledFields::default();
    for (j, (&c, v)) in cols.iter().zip(&fields).enumerate() {
        let v: &str = v;
        let col = j + 1;
        let num = |what: &str, fix: &str| -> Result<f64, RecordError> {
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| ctx.err(col, format!("bad number '{v}' for {what}"), fix))
        };
        match c {
            Col::Time => {
                r.time_s = parse_time(v).ok_or_else(|| {
                    ctx.err(
                        col,
                        format!("bad time '{v}'"),
                        "give seconds from the start of the day (e.g. 3725.5) or HH:MM:SS[.fff]",
                    )
                })?;
            }
            Col::Lane => {
                r.lane = v.parse::<u32>().map_err(|_| {
                    ctx.err(
                        col,
                        format!("bad lane '{v}'"),
                        "give the lane as an integer ≥ 1",
                    )
                })?;
            }
            Col::Direction => {
                r.direction = parse_direction(v).ok_or_else(|| {
                    ctx.err(
                        col,
                        format!("bad direction '{v}'"),
                        "use increasing|inc|+ or decreasing|dec|-",
                    )
                })?;
            }
            Col::Speed { kmh } => {
                if !v.is_empty() {
                    let x = num("the speed", "give the speed as a number, or leave it empty")?;
                    r.speed_mps = if kmh { x / 3.6 } else { x };
                    speed_given = true;
                }
            }
            Col::NAxles => {
                n_axles = v
                    .parse::<usize>()
                    .ok()
                    .filter(|n| (2..=99).contains(n))
                    .ok_or_else(|| {
                        ctx.err(
                            col,
                            format!("bad axle count '{v}'"),
                            "give the number of axles as an integer 2–99",
                        )
                    })?;
            }
            Col::Weights { kn } => {
                if !v.is_empty() {
                    let w = parse_list(v, if kn { 1e3 } else { 1.0 }).map_err(|m| {
                        ctx.err(
                            col,
                            format!("bad axle weight: {m}"),
                            "give the axle weights as numbers separated by ';'",
                        )
                    })?;
                    if let Some(bad) = w.iter().find(|x| **x < 0.0 || !x.is_finite()) {
                        return Err(ctx.err(
                            col,
                            format!("negative axle weight {bad}"),
                            "axle weights must be ≥ 0",
                        ));
                    }
                    weights = Some(w);
                }
            }
            Col::Spacings => {
                if !v.is_empty() {
                    spacings = Some(parse_list(v, 1.0).map_err(|m| {
                        ctx.err(
                            col,
                            format!("bad axle spacing: {m}"),
                            "give the axle spacings in m separated by ';'",
                        )
                    })?);
                }
            }
            Col::Track => {
                if !v.is_empty() {
                    r.track_width_m = num(
                        "the track width",
                        "give the track width in m, or leave it empty",
                    )?;
                    track_given = true;
                }
            }
            Col::Class => {
                if !v.is_empty() {
                    r.class = Some(v.to_string());
                }
            }
            Col::Gvw { kn } => {
                if !v.is_empty() {
                    let x = num("the GVW", "give the GVW as a number, or leave it empty")?;
                    gvw = Some((if kn { x * 1e3 } else { x }, col));
                }
            }
            Col::Filled => {
                flags = FilledFields::from_csv(v).map_err(|item| {
                    ctx.err(
                        col,
                        item.to_string(),
                        "use axle_weights, axle_spacings, speed, track_width separated by ';'",
                    )
                })?;
            }
        }
    }
    let n_col = pos(Col::NAxles).unwrap_or(1);
    if let Some(w) = &weights {
        if w.len() != n_axles {
            return Err(ctx.err(
                pos(Col::Weights { kn: false }).unwrap_or(n_col),
                format!("{} axle weights for n_axles = {n_axles}", w.len()),
                format!("give exactly {n_axles} weights separated by ';', or correct n_axles"),
            ));
        }
    }
    if let Some(s) = &spacings {
        if s.len() + 1 != n_axles {
            return Err(ctx.err(
                pos(Col::Spacings).unwrap_or(n_col),
                format!("{} axle spacings for n_axles = {n_axles}", s.len()),
                format!(
                    "give exactly {} spacings (one fewer than the axles), or correct n_axles",
                    n_axles - 1
                ),
            ));
        }
    }
    if let Some((g, c)) = gvw {
        if g <= 0.0 {
            return Err(ctx.err(
                c,
                format!("GVW {g} N is not positive"),
                "give a positive GVW or leave it empty",
            ));
        }
    }
    let need_w = weights.is_none();
    let need_s = spacings.is_none();
    if let Some(w) = weights.take() {
        r.axle_weights_n = w;
    }
    if let Some(s) = spacings.take() {
        r.axle_spacings_m = s;
    }
    template::complete(&mut r, n_axles, need_w, need_s, gvw.map(|g| g.0), row).map_err(|m| {
        ctx.err(
            n_col,
            m.to_string(),
            "give the axle weights and spacings for this vehicle",
        )
    })?;
    r.filled.speed = !speed_given;
    r.filled.track_width = !track_given;
    r.filled.axle_weights |= flags.axle_weights;
    r.filled.axle_spacings |= flags.axle_spacings;
    r.filled.speed |= flags.speed;
    r.filled.track_width |= flags.track_width;
    if let (Some((g, c)), false) = (gvw, need_w) {
        let sum = r.gvw_n();
        // Tolerance: 0.5 % of the GVW, or 10 N per axle (rounding of the written weights).
        if (g - sum).abs() > (0.005 * sum).max(10.0 * n_axles as f64) {
            return Err(ctx.err(
                c,
                format!("GVW {g} N differs from the sum of the axle weights {sum} N"),
                "correct the axle weights or the GVW, or leave the GVW empty",
            ));
        }
    }
    if let Some((col_name, problem, fix)) = check_record(&r) {
        let col = match col_name {
            "time" => pos(Col::Time),
            "lane" => pos(Col::Lane),
            "speed" => pos(Col::Speed { kmh: false }),
            "axle_weights" => pos(Col::Weights { kn: false }),
            "axle_spacings" => pos(Col::Spacings),
            "track_width" => pos(Col::Track),
            _ => None,
        }
        .unwrap_or(n_col);
        return Err(ctx.err(col, problem, fix));
    }
    if let Some((t, l)) = prev_time {
        if r.time_s < t {
            return Err(ctx.err(
                pos(Col::Time).unwrap_or(1),
                format!(
                    "time {} s is before {} s of the previous record (line {l})",
                    r.time_s, t
                ),
                "sort the records by time",
            ));
        }
    }
    Ok(r)
}

fn join(v: &[f64]) -> String {
    let mut s = String::new();
    for (i, x) in v.iter().enumerate() {
        if i > 0 {
            s.push(';');
        }
        let _ = write!(s, "{x}");
    }
    s
}

/// Header written by [`to_string`].
pub const HEADER: &str = "time_s,lane,direction,speed_mps,n_axles,axle_weights_n,axle_spacings_m,track_width_m,class,gvw_n,filled";

/// Writes records as CSV with every value in its shortest exact decimal form (reading it back
/// gives the same `f64`s).
pub fn to_string(records: &[VehicleRecord]) -> Result<String> {
    let mut s = String::with_capacity(records.len() * 110 + 128);
    s.push_str(HEADER);
    s.push('\n');
    for r in records {
        let class = csv_class(r)?;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{}",
            r.time_s,
            r.lane,
            r.direction.as_str(),
            r.speed_mps,
            r.n_axles(),
            join(&r.axle_weights_n),
            join(&r.axle_spacings_m),
            r.track_width_m,
            class,
            r.gvw_n(),
            r.filled.to_csv()
        );
    }
    Ok(s)
}

/// Writes toll-station-style CSV: only `time_s,lane,direction,n_axles,class` (the reader fills
/// weights, spacings, speed and track width from the templates).
pub fn to_toll_string(records: &[VehicleRecord]) -> Result<String> {
    let mut s = String::with_capacity(records.len() * 40 + 64);
    s.push_str("time_s,lane,direction,n_axles,class\n");
    for r in records {
        let class = csv_class(r)?;
        let _ = writeln!(
            s,
            "{},{},{},{},{}",
            r.time_s,
            r.lane,
            r.direction.as_str(),
            r.n_axles(),
            class
        );
    }
    Ok(s)
}

/// The class label as a CSV field (quoted when it holds a comma or a quote).
fn csv_class(r: &VehicleRecord) -> Result<std::borrow::Cow<'_, str>> {
    let class = r.class.as_deref().unwrap_or("");
    if class.contains(['\n', '\r']) {
        bail!("class name {class:?} contains a line break; the CSV writer cannot store it");
    }
    Ok(quote_field(class))
}

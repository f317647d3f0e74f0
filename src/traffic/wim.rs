//! Fixed-width weigh-in-motion formats read by the reference simulator BTLS: MON, CASTOR, BeDIT
//! and DITIS. One vehicle a line; character columns below are 0-based and inclusive.
//!
//! MON (documented layout): head 0–8, day 9–10, month 11–12, year 13–16, hour 17–18,
//! minute 19–20, milliseconds within the minute 21–25, axle count 26–27, axle groups 28–29,
//! GVW (kg) 30–35, speed (km/h) 36–38, length = wheelbase (mm) 39–43, lane 44, direction 45
//! (0 increasing, 1 decreasing), transverse position (mm) 46–49, then per axle a 5-digit weight
//! (kg) and a 5-digit spacing (mm) to the next axle; the last axle's spacing is the rear overhang.
//!
//! CASTOR, BeDIT and DITIS: the reference lists their fields and resolutions (see
//! docs/traffic.md) but not the character positions; wvb lays the fields out in the order below,
//! zero-padded, and reads exactly that layout:
//! - CASTOR: head 0–3, DDMMYY 4–9, HHMMSS 10–15, 1/100 s 16–17, direction 18 (1/2), lane 19,
//!   speed (dm/s) 20–22, GVW (100 kg) 23–26, length (dm) 27–29, axle count 30 (1 digit, ≤ 9),
//!   then per axle weight (100 kg, 3 digits) and spacing (dm, 2 digits; `00` after the last axle).
//! - BeDIT: head 0–3, DDMMYY 4–9, time of day (1/100 s) 10–16, direction 17 (0/1), lane 18,
//!   speed (dm/s) 19–21, GVW (100 kg) 22–25, length (dm) 26–28, axle count 29–30 (≤ 20), then per
//!   axle weight (100 kg, 3) and spacing (dm, 3; `000` after the last axle).
//! - DITIS: head 0–3, DDMMYYYY 4–11, time of day (1/100 s) 12–18, direction 19 (1/2), lane 20,
//!   speed (dm/s) 21–23, GVW (100 kg) 24–27, length (dm) 28–30, axle count 31–32 (≤ 20), then per
//!   axle weight (100 kg, 3), track width (cm, 3) and spacing (dm, 3; `000` after the last axle).
//!
//! Times are seconds from 00:00 of the first record's date (a file spanning midnight continues
//! past 86 400 s). Weights convert with the writers' 9.81 N/kg ([`WIM_KG_TO_N`]). The GVW and length fields are checked
//! against the axle values and a mismatch beyond rounding is reported as a warning. Writers use
//! the date 01/01/2024 for day 0.
use std::fmt::Write as _;

use anyhow::{bail, Result};

use crate::shared::civil::{civil_from_days, days_from_civil, days_in_month};
use crate::shared::Direction;
use crate::shared::DEFAULT_TRACK_WIDTH_M;
use crate::traffic::record::{
    check_record, Format, Origins, ReadOptions, RecordError, RecordSet, SkippedRow, VehicleRecord,
};

/// Newtons per kilogram of a weight field: the reference simulator that writes these formats
/// converts with g = 9.81 m/s² (kg → kN × 9.81/1000, 100 kg → kN × 0.981), so its files read back
/// to the kN it simulated. (The physics uses [`crate::shared::GRAVITY`].)
pub const WIM_KG_TO_N: f64 = 9.81;

struct Line<'a> {
    file: &'a str,
    line: usize,
    text: &'a str,
    fmt: Format,
}

impl Line<'_> {
    fn err(&self, col0: usize, problem: impl Into<String>, fix: impl Into<String>) -> RecordError {
        RecordError {
            file: self.file.to_string(),
            line: self.line,
            column: col0 + 1,
            problem: problem.into(),
            fix: fix.into(),
        }
    }

    /// Unsigned integer in columns [a, a + len); spaces are padding.
    fn num(&self, a: usize, len: usize, what: &str) -> Result<u64, RecordError> {
        let b = a + len;
        if self.text.len() < b {
            return Err(self.err(
                self.text.len(),
                format!(
                    "line ends at column {} but the {what} field needs columns {}–{}",
                    self.text.len(),
                    a + 1,
                    b
                ),
                format!(
                    "pad the line to the {} layout (see docs/traffic.md)",
                    self.fmt
                ),
            ));
        }
        let s = self.text[a..b].trim();
        if s.is_empty() || !s.bytes().all(|c| c.is_ascii_digit()) {
            return Err(self.err(
                a,
                format!("bad number '{}' in the {what} field", &self.text[a..b]),
                format!("write the {what} as {len} digits (zero-padded)"),
            ));
        }
        Ok(s.parse::<u64>().expect("digits"))
    }
}

/// Parsed date/time fields before conversion.
struct Stamp {
    y: i64,
    m: u32,
    d: u32,
    sec_of_day: f64,
}

fn check_stamp(l: &Line, st: &Stamp, date_col: usize) -> Result<i64, RecordError> {
    if !(1..=12).contains(&st.m) || st.d == 0 || st.d > days_in_month(st.y, st.m) {
        return Err(l.err(
            date_col,
            format!("invalid date {:02}/{:02}/{}", st.d, st.m, st.y),
            "write a valid DD MM YY(YY) date",
        ));
    }
    Ok(days_from_civil(st.y, st.m, st.d))
}

fn year2(yy: u64) -> i64 {
    if yy < 70 {
        2000 + yy as i64
    } else {
        1900 + yy as i64
    }
}

fn hms(l: &Line, a: usize, hh: u64, mm: u64, ss: u64) -> Result<f64, RecordError> {
    if hh >= 24 || mm >= 60 || ss >= 60 {
        return Err(l.err(
            a,
            format!("invalid time {hh:02}:{mm:02}:{ss:02}"),
            "write hours < 24, minutes and seconds < 60",
        ));
    }
    Ok((hh * 3600 + mm * 60 + ss) as f64)
}

struct Parsed {
    stamp: Stamp,
    date_col: usize,
    rec: VehicleRecord,
    gvw_field_n: f64,
    gvw_tol_n: f64,
    length_field_m: f64,
    length_tol_m: f64,
}

fn dir_code(l: &Line, col: usize, code: u64, inc: u64, dec: u64) -> Result<Direction, RecordError> {
    if code == inc {
        Ok(Direction::Increasing)
    } else if code == dec {
        Ok(Direction::Decreasing)
    } else {
        Err(l.err(
            col,
            format!("unknown direction code {code}"),
            format!("use {inc} (increasing X) or {dec} (decreasing X)"),
        ))
    }
}

/// Where the (weight, spacing) pairs of a fixed-width record sit: axle i at column
/// `start + stride·i`, its weight in `weight_width` digits of `weight_unit_n` newtons, its spacing
/// to the next axle `spacing_offset` columns on in `spacing_width` digits, divided by `spacing_divisor`
/// to give metres (the last axle's spacing field — the overhang — is read and checked but not kept).
struct AxleLayout {
    start: usize,
    stride: usize,
    weight_width: usize,
    weight_unit_n: f64,
    spacing_offset: usize,
    spacing_width: usize,
    spacing_divisor: f64,
}

fn read_axles(
    l: &Line,
    rec: &mut VehicleRecord,
    n: usize,
    a: AxleLayout,
) -> Result<(), RecordError> {
    for i in 0..n {
        let c = a.start + a.stride * i;
        rec.axle_weights_n.push(
            l.num(c, a.weight_width, &format!("axle {} weight", i + 1))? as f64 * a.weight_unit_n,
        );
        let s = l.num(
            c + a.spacing_offset,
            a.spacing_width,
            &format!("axle {} spacing", i + 1),
        )? as f64
            / a.spacing_divisor;
        if i + 1 < n {
            rec.axle_spacings_m.push(s);
        }
    }
    Ok(())
}

fn blank(rec_time: f64, lane: u32, direction: Direction, speed: f64) -> VehicleRecord {
    VehicleRecord {
        time_s: rec_time,
        lane,
        direction,
        speed_mps: speed,
        axle_weights_n: Vec::new(),
        axle_spacings_m: Vec::new(),
        track_width_m: DEFAULT_TRACK_WIDTH_M,
        class: None,
        filled: Default::default(),
    }
}

fn axle_count(l: &Line, col: usize, n: u64, max: u64) -> Result<usize, RecordError> {
    if n < 2 || n > max {
        return Err(l.err(
            col,
            format!("axle count {n} outside 2–{max}"),
            "correct the axle count",
        ));
    }
    Ok(n as usize)
}

fn parse_mon(l: &Line) -> Result<Parsed, RecordError> {
    let d = l.num(9, 2, "day")? as u32;
    let m = l.num(11, 2, "month")? as u32;
    let y = l.num(13, 4, "year")? as i64;
    let hh = l.num(17, 2, "hour")?;
    let mi = l.num(19, 2, "minute")?;
    let ms = l.num(21, 5, "milliseconds")?;
    if ms >= 60_000 {
        return Err(l.err(
            21,
            format!("{ms} ms is not within a minute"),
            "write milliseconds 0–59999",
        ));
    }
    let sec = hms(l, 17, hh, mi, 0)? + ms as f64 / 1000.0;
    let n = axle_count(l, 26, l.num(26, 2, "axle count")?, 99)?;
    let _groups = l.num(28, 2, "axle groups")?;
    let gvw_kg = l.num(30, 6, "GVW")?;
    let kmh = l.num(36, 3, "speed")?;
    let len_mm = l.num(39, 5, "length")?;
    let lane = l.num(44, 1, "lane")? as u32;
    let dir = dir_code(l, 45, l.num(45, 1, "direction")?, 0, 1)?;
    let _trans = l.num(46, 4, "transverse position")?;
    let mut rec = blank(0.0, lane, dir, kmh as f64 / 3.6);
    read_axles(
        l,
        &mut rec,
        n,
        AxleLayout {
            start: 50,
            stride: 10,
            weight_width: 5,
            weight_unit_n: WIM_KG_TO_N,
            spacing_offset: 5,
            spacing_width: 5,
            spacing_divisor: 1000.0,
        },
    )?;
    rec.filled.track_width = true;
    Ok(Parsed {
        stamp: Stamp {
            y,
            m,
            d,
            sec_of_day: sec,
        },
        date_col: 9,
        rec,
        gvw_field_n: gvw_kg as f64 * WIM_KG_TO_N,
        gvw_tol_n: (n as f64 + 1.0) * 0.5 * WIM_KG_TO_N,
        length_field_m: len_mm as f64 / 1000.0,
        length_tol_m: (n as f64) * 0.0005,
    })
}

fn parse_castor(l: &Line) -> Result<Parsed, RecordError> {
    let d = l.num(4, 2, "day")? as u32;
    let m = l.num(6, 2, "month")? as u32;
    let y = year2(l.num(8, 2, "year")?);
    let sec = hms(
        l,
        10,
        l.num(10, 2, "hour")?,
        l.num(12, 2, "minute")?,
        l.num(14, 2, "second")?,
    )? + l.num(16, 2, "hundredths")? as f64 / 100.0;
    let dir = dir_code(l, 18, l.num(18, 1, "direction")?, 1, 2)?;
    let lane = l.num(19, 1, "lane")? as u32;
    let speed = l.num(20, 3, "speed")? as f64 / 10.0;
    let gvw = l.num(23, 4, "GVW")?;
    let len = l.num(27, 3, "length")?;
    let n = axle_count(l, 30, l.num(30, 1, "axle count")?, 9)?;
    let mut rec = blank(0.0, lane, dir, speed);
    read_axles(
        l,
        &mut rec,
        n,
        AxleLayout {
            start: 31,
            stride: 5,
            weight_width: 3,
            weight_unit_n: 100.0 * WIM_KG_TO_N,
            spacing_offset: 3,
            spacing_width: 2,
            spacing_divisor: 10.0,
        },
    )?;
    rec.filled.track_width = true;
    Ok(Parsed {
        stamp: Stamp {
            y,
            m,
            d,
            sec_of_day: sec,
        },
        date_col: 4,
        rec,
        gvw_field_n: gvw as f64 * 100.0 * WIM_KG_TO_N,
        gvw_tol_n: (n as f64 + 1.0) * 50.0 * WIM_KG_TO_N,
        length_field_m: len as f64 / 10.0,
        length_tol_m: n as f64 * 0.05,
    })
}

fn parse_bedit(l: &Line) -> Result<Parsed, RecordError> {
    let d = l.num(4, 2, "day")? as u32;
    let m = l.num(6, 2, "month")? as u32;
    let y = year2(l.num(8, 2, "year")?);
    let cs = l.num(10, 7, "time (1/100 s)")?;
    if cs >= 8_640_000 {
        return Err(l.err(
            10,
            format!("time {cs}/100 s is beyond one day"),
            "write the time of day in 1/100 s (< 8640000)",
        ));
    }
    let dir = dir_code(l, 17, l.num(17, 1, "direction")?, 0, 1)?;
    let lane = l.num(18, 1, "lane")? as u32;
    let speed = l.num(19, 3, "speed")? as f64 / 10.0;
    let gvw = l.num(22, 4, "GVW")?;
    let len = l.num(26, 3, "length")?;
    let n = axle_count(l, 29, l.num(29, 2, "axle count")?, 20)?;
    let mut rec = blank(0.0, lane, dir, speed);
    read_axles(
        l,
        &mut rec,
        n,
        AxleLayout {
            start: 31,
            stride: 6,
            weight_width: 3,
            weight_unit_n: 100.0 * WIM_KG_TO_N,
            spacing_offset: 3,
            spacing_width: 3,
            spacing_divisor: 10.0,
        },
    )?;
    rec.filled.track_width = true;
    Ok(Parsed {
        stamp: Stamp {
            y,
            m,
            d,
            sec_of_day: cs as f64 / 100.0,
        },
        date_col: 4,
        rec,
        gvw_field_n: gvw as f64 * 100.0 * WIM_KG_TO_N,
        gvw_tol_n: (n as f64 + 1.0) * 50.0 * WIM_KG_TO_N,
        length_field_m: len as f64 / 10.0,
        length_tol_m: n as f64 * 0.05,
    })
}

fn parse_ditis(l: &Line) -> Result<Parsed, RecordError> {
    let d = l.num(4, 2, "day")? as u32;
    let m = l.num(6, 2, "month")? as u32;
    let y = l.num(8, 4, "year")? as i64;
    let cs = l.num(12, 7, "time (1/100 s)")?;
    if cs >= 8_640_000 {
        return Err(l.err(
            12,
            format!("time {cs}/100 s is beyond one day"),
            "write the time of day in 1/100 s (< 8640000)",
        ));
    }
    let dir = dir_code(l, 19, l.num(19, 1, "direction")?, 1, 2)?;
    let lane = l.num(20, 1, "lane")? as u32;
    let speed = l.num(21, 3, "speed")? as f64 / 10.0;
    let gvw = l.num(24, 4, "GVW")?;
    let len = l.num(28, 3, "length")?;
    let n = axle_count(l, 31, l.num(31, 2, "axle count")?, 20)?;
    let mut rec = blank(0.0, lane, dir, speed);
    let mut track = 0.0;
    for i in 0..n {
        let a = 33 + 9 * i;
        rec.axle_weights_n
            .push(l.num(a, 3, &format!("axle {} weight", i + 1))? as f64 * 100.0 * WIM_KG_TO_N);
        track += l.num(a + 3, 3, &format!("axle {} track width", i + 1))? as f64 / 100.0;
        let s = l.num(a + 6, 3, &format!("axle {} spacing", i + 1))? as f64 / 10.0;
        if i + 1 < n {
            rec.axle_spacings_m.push(s);
        }
    }
    // One track width per vehicle: the mean of the axles' (cm resolution → round to mm).
    rec.track_width_m = (track / n as f64 * 1000.0).round() / 1000.0;
    Ok(Parsed {
        stamp: Stamp {
            y,
            m,
            d,
            sec_of_day: cs as f64 / 100.0,
        },
        date_col: 4,
        rec,
        gvw_field_n: gvw as f64 * 100.0 * WIM_KG_TO_N,
        gvw_tol_n: (n as f64 + 1.0) * 50.0 * WIM_KG_TO_N,
        length_field_m: len as f64 / 10.0,
        length_tol_m: n as f64 * 0.05,
    })
}

/// 0-based columns of the lane, speed and first axle fields of a format.
fn field_columns(fmt: Format) -> (usize, usize, usize) {
    match fmt {
        Format::Mon => (44, 36, 50),
        Format::Castor => (19, 20, 31),
        Format::Bedit => (18, 19, 31),
        _ => (20, 21, 33),
    }
}

/// Parses fixed-width text in `fmt` (not CSV). The records keep the file's lane within their
/// direction; `record::read_str` puts them on deck lanes.
pub(crate) fn parse(
    text: &str,
    file: &str,
    fmt: Format,
    opts: &ReadOptions,
) -> Result<(RecordSet, Origins)> {
    let mut set = RecordSet::default();
    let mut parsed = Origins {
        lines: vec![],
        lane_columns: vec![],
    };
    let (lane_col, speed_col, axle_col) = field_columns(fmt);
    let mut day0: Option<i64> = None;
    let mut prev: Option<(f64, usize)> = None;
    for (i, raw) in text.lines().enumerate() {
        let text = raw.trim_end_matches('\r');
        if text.trim().is_empty() || text.starts_with('#') {
            continue;
        }
        set.report.rows += 1;
        let l = Line {
            file,
            line: i + 1,
            text,
            fmt,
        };
        let res =
            (|| -> Result<(VehicleRecord, Option<String>), RecordError> {
                if let Some(p) = text.char_indices().find(|(_, c)| !c.is_ascii()) {
                    return Err(l.err(
                        p.0,
                        "non-ASCII character",
                        "fixed-width records are plain ASCII digits and spaces",
                    ));
                }
                let p = match fmt {
                    Format::Mon => parse_mon(&l)?,
                    Format::Castor => parse_castor(&l)?,
                    Format::Bedit => parse_bedit(&l)?,
                    Format::Ditis => parse_ditis(&l)?,
                    Format::Csv => unreachable!("CSV has its own parser"),
                };
                let day = check_stamp(&l, &p.stamp, p.date_col)?;
                let d0 = *day0.get_or_insert(day);
                let mut rec = p.rec;
                rec.time_s = (day - d0) as f64 * 86_400.0 + p.stamp.sec_of_day;
                if let Some((what, problem, fix)) = check_record(&rec) {
                    let col = match what {
                        "lane" => lane_col,
                        "speed" => speed_col,
                        "axle_weights" | "axle_spacings" | "track_width" => axle_col,
                        _ => 0,
                    };
                    return Err(l.err(col, problem, fix));
                }
                if let Some((t, pl)) = prev {
                    if rec.time_s < t {
                        return Err(l.err(
                            p.date_col,
                            format!(
                                "time {} s is before {} s of the previous record (line {pl})",
                                rec.time_s, t
                            ),
                            "sort the records by date and time",
                        ));
                    }
                }
                let mut warn = None;
                if (p.gvw_field_n - rec.gvw_n()).abs() > p.gvw_tol_n {
                    warn = Some(format!(
                    "{file}:{}: GVW field {:.0} N differs from the sum of the axle weights {:.0} N",
                    l.line, p.gvw_field_n, rec.gvw_n()
                ));
                } else if (p.length_field_m - rec.wheelbase_m()).abs() > p.length_tol_m {
                    warn =
                        Some(format!(
                    "{file}:{}: length field {} m differs from the sum of the spacings {} m",
                    l.line, p.length_field_m, rec.wheelbase_m()
                ));
                }
                Ok((rec, warn))
            })();
        match res {
            Ok((rec, warn)) => {
                if let Some(w) = warn {
                    set.report.warnings.push(w);
                }
                prev = Some((rec.time_s, i + 1));
                set.report.count_filled(&rec.filled);
                set.records.push(rec);
                parsed.lines.push(i + 1);
                parsed.lane_columns.push(lane_col + 1);
            }
            Err(e) => {
                if opts.lenient {
                    set.report.skipped.push(SkippedRow {
                        line: i + 1,
                        reason: e.to_string(),
                    });
                } else {
                    return Err(e.into());
                }
            }
        }
    }
    Ok((set, parsed))
}

/// The lane within its direction that the WIM formats write for each record: the inverse of the
/// reading rule (`record::read_str`). Deck lanes must follow the format's layout — increasing
/// lanes 1..=k, decreasing lanes k+1..=N — or the file would not read back to the same lanes.
fn lanes_in_direction(records: &[VehicleRecord], fmt: Format) -> Result<Vec<u32>> {
    let inc = records
        .iter()
        .filter(|r| r.direction == Direction::Increasing)
        .map(|r| r.lane);
    let dec = || {
        records
            .iter()
            .filter(|r| r.direction == Direction::Decreasing)
            .map(|r| r.lane)
    };
    let k = inc.max().unwrap_or(0);
    let n = records.iter().map(|r| r.lane).max().unwrap_or(0);
    if let Some(lowest) = dec().min() {
        if lowest != k + 1 {
            bail!(
                "the {fmt} format numbers lanes within each direction; deck lanes must be 1..={k} \
                 for the increasing direction and {}..={n} for the decreasing one, but the lowest \
                 decreasing lane is {lowest}: write CSV, or renumber the lanes",
                k + 1
            );
        }
    }
    Ok(records
        .iter()
        .map(|r| match r.direction {
            Direction::Increasing => r.lane,
            Direction::Decreasing => n + 1 - r.lane,
        })
        .collect())
}

/// Base day of the writers: 2024-01-01.
fn base_day() -> i64 {
    days_from_civil(2024, 1, 1)
}

fn put(s: &mut String, v: f64, width: usize, what: &str, fmt: Format, idx: usize) -> Result<()> {
    let r = v.round();
    if !(r >= 0.0 && r < 10f64.powi(width as i32)) {
        bail!(
            "vehicle {}: {what} = {v} does not fit the {width}-digit field of the {fmt} format",
            idx + 1
        );
    }
    let _ = write!(s, "{:0width$}", r as u64, width = width);
    Ok(())
}

/// Writes records in a fixed-width format (rounded to its resolution).
pub fn to_string(records: &[VehicleRecord], fmt: Format) -> Result<String> {
    let mut out = String::new();
    let local = lanes_in_direction(records, fmt)?;
    for (idx, r) in records.iter().enumerate() {
        // Round the time to the format's resolution first so the date follows the rounding.
        let res = if fmt == Format::Mon { 1000.0 } else { 100.0 };
        let t = (r.time_s * res).round() / res;
        if t < 0.0 {
            bail!(
                "vehicle {}: negative time {} s cannot be written",
                idx + 1,
                r.time_s
            );
        }
        let day = (t / 86_400.0).floor();
        let sod = t - day * 86_400.0;
        let (y, m, d) = civil_from_days(base_day() + day as i64);
        let n = r.n_axles();
        let dir_inc = r.direction == Direction::Increasing;
        let mut s = String::new();
        let p = &mut s;
        match fmt {
            Format::Mon => {
                p.push_str("MON000001");
                put(p, d as f64, 2, "day", fmt, idx)?;
                put(p, m as f64, 2, "month", fmt, idx)?;
                put(p, y as f64, 4, "year", fmt, idx)?;
                let ms_day = (sod * 1000.0).round();
                let minutes = (ms_day / 60_000.0).floor();
                put(p, (minutes / 60.0).floor(), 2, "hour", fmt, idx)?;
                put(p, minutes % 60.0, 2, "minute", fmt, idx)?;
                put(p, ms_day - minutes * 60_000.0, 5, "milliseconds", fmt, idx)?;
                put(p, n as f64, 2, "axle count", fmt, idx)?;
                put(p, n as f64, 2, "axle groups", fmt, idx)?;
                let w_kg: Vec<f64> = r
                    .axle_weights_n
                    .iter()
                    .map(|w| (w / WIM_KG_TO_N).round())
                    .collect();
                put(p, w_kg.iter().sum(), 6, "GVW (kg)", fmt, idx)?;
                put(p, r.speed_mps * 3.6, 3, "speed (km/h)", fmt, idx)?;
                let s_mm: Vec<f64> = r
                    .axle_spacings_m
                    .iter()
                    .map(|x| (x * 1000.0).round())
                    .collect();
                put(p, s_mm.iter().sum(), 5, "length (mm)", fmt, idx)?;
                put(p, local[idx] as f64, 1, "lane", fmt, idx)?;
                p.push(if dir_inc { '0' } else { '1' });
                p.push_str("0000");
                for i in 0..n {
                    put(p, w_kg[i], 5, "axle weight (kg)", fmt, idx)?;
                    let sp = if i + 1 < n { s_mm[i] } else { 0.0 };
                    put(p, sp, 5, "axle spacing (mm)", fmt, idx)?;
                }
            }
            Format::Castor | Format::Bedit | Format::Ditis => {
                let w_q: Vec<f64> = r
                    .axle_weights_n
                    .iter()
                    .map(|w| (w / (100.0 * WIM_KG_TO_N)).round())
                    .collect();
                let s_dm: Vec<f64> = r
                    .axle_spacings_m
                    .iter()
                    .map(|x| (x * 10.0).round())
                    .collect();
                p.push_str(match fmt {
                    Format::Castor => "CAS ",
                    Format::Bedit => "BDT ",
                    _ => "DIT ",
                });
                put(p, d as f64, 2, "day", fmt, idx)?;
                put(p, m as f64, 2, "month", fmt, idx)?;
                if fmt == Format::Ditis {
                    put(p, y as f64, 4, "year", fmt, idx)?;
                } else {
                    put(p, (y % 100) as f64, 2, "year", fmt, idx)?;
                }
                let cs = (sod * 100.0).round();
                if fmt == Format::Castor {
                    let secs = (cs / 100.0).floor();
                    put(p, (secs / 3600.0).floor(), 2, "hour", fmt, idx)?;
                    put(p, ((secs % 3600.0) / 60.0).floor(), 2, "minute", fmt, idx)?;
                    put(p, secs % 60.0, 2, "second", fmt, idx)?;
                    put(p, cs - secs * 100.0, 2, "hundredths", fmt, idx)?;
                    p.push(if dir_inc { '1' } else { '2' });
                } else {
                    put(p, cs, 7, "time (1/100 s)", fmt, idx)?;
                    p.push(match (fmt, dir_inc) {
                        (Format::Bedit, true) => '0',
                        (Format::Bedit, false) => '1',
                        (_, true) => '1',
                        (_, false) => '2',
                    });
                }
                put(p, local[idx] as f64, 1, "lane", fmt, idx)?;
                put(p, r.speed_mps * 10.0, 3, "speed (dm/s)", fmt, idx)?;
                put(p, w_q.iter().sum(), 4, "GVW (100 kg)", fmt, idx)?;
                put(p, s_dm.iter().sum(), 3, "length (dm)", fmt, idx)?;
                let (nw, sw) = match fmt {
                    Format::Castor => (1, 2),
                    _ => (2, 3),
                };
                put(p, n as f64, nw, "axle count", fmt, idx)?;
                for i in 0..n {
                    put(p, w_q[i], 3, "axle weight (100 kg)", fmt, idx)?;
                    if fmt == Format::Ditis {
                        put(p, r.track_width_m * 100.0, 3, "track width (cm)", fmt, idx)?;
                    }
                    let sp = if i + 1 < n { s_dm[i] } else { 0.0 };
                    put(p, sp, sw, "axle spacing (dm)", fmt, idx)?;
                }
            }
            Format::Csv => unreachable!("CSV has its own writer"),
        }
        out.push_str(&s);
        out.push('\n');
    }
    Ok(out)
}

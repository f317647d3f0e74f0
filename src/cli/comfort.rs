//! `wvb comfort FILE`: ISO 2631-1 weighted RMS, total value, VDV and comfort level of a
//! three-axis acceleration record (CSV with a header line, or Parquet) (docs/vehicles.md).
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use wvb::response::comfort::{assess, COMFORT_LEVELS};

#[derive(Debug, clap::Args)]
pub struct ComfortArgs {
    /// Acceleration record: CSV (header line, comma-separated) or Parquet.
    pub file: PathBuf,
    /// Columns: time (s) and the x, y, z accelerations (m/s²).
    #[arg(long, value_delimiter = ',', default_values_t = ["t_s".to_string(), "ax".to_string(), "ay".to_string(), "az".to_string()])]
    pub columns: Vec<String>,
    /// The record is at the seat surface of a seated person: also report the seated health
    /// value (k = 1.4, 1.4, 1; ISO 2631-1 §7.2).
    #[arg(long)]
    pub seat: bool,
}

pub fn run(a: ComfortArgs) -> Result<()> {
    if a.columns.len() != 4 {
        bail!(
            "--columns needs four names: time, x, y and z acceleration (e.g. t_s,ax,ay,az), got {}",
            a.columns.len()
        );
    }
    let cols = read_columns(&a.file, &a.columns)?;
    let t = &cols[0];
    if t.len() < 8 {
        bail!(
            "{}: {} samples are too few for a weighted RMS",
            a.file.display(),
            t.len()
        );
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if dt.is_nan() || dt <= 0.0 {
        bail!(
            "{}: column `{}` must increase (time in s)",
            a.file.display(),
            a.columns[0]
        );
    }
    if let Some(i) = t
        .windows(2)
        .position(|w| ((w[1] - w[0]) - dt).abs() > 1e-6 * dt)
    {
        bail!("{}: column `{}` is not uniformly sampled (row {}: step {} s, mean {dt} s); resample the record first", a.file.display(), a.columns[0], i + 2, t[i + 1] - t[i]);
    }
    let r = assess(&cols[1], &cols[2], &cols[3], dt);
    println!(
        "record: {} samples, dt = {dt:.6} s, {:.2} s",
        t.len(),
        dt * (t.len() - 1) as f64
    );
    for (k, axis) in ["x (Wd)", "y (Wd)", "z (Wk)"].iter().enumerate() {
        println!(
            "a_w {axis}: {:.5} m/s²   VDV {:.5} m/s^1.75",
            r.a_w[k], r.vdv[k]
        );
    }
    println!("a_v (k = 1): {:.5} m/s²", r.a_v);
    println!(
        "comfort level L{}: {} (ISO 2631-1 Annex C)",
        r.level,
        COMFORT_LEVELS[r.level - 1].0
    );
    if a.seat {
        println!(
            "seated health value (k = 1.4, 1.4, 1): {:.5} m/s²",
            r.a_v_health
        );
    }
    Ok(())
}

/// The named columns of a CSV or Parquet file as numbers.
fn read_columns(path: &Path, names: &[String]) -> Result<Vec<Vec<f64>>> {
    let is_parquet = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("parquet"));
    if is_parquet {
        let t = wvb::output::table::read_parquet(path)?;
        return names
            .iter()
            .map(|n| t.numbers(n).map_err(|e| anyhow!("{}: {e}", path.display())))
            .collect();
    }
    let text = wvb::shared::text::read_text(path).context("reading an acceleration record")?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines
        .next()
        .ok_or_else(|| anyhow!("{}: the file is empty", path.display()))?;
    let head = wvb::shared::text::split_fields(header)
        .map_err(|e| anyhow!("{}: line 1: {e}", path.display()))?;
    let idx: Vec<usize> = names
        .iter()
        .map(|n| {
            head.iter().position(|h| h == n).ok_or_else(|| {
                anyhow!(
                    "{}: no column `{n}` (columns: {}); choose with --columns",
                    path.display(),
                    head.join(", ")
                )
            })
        })
        .collect::<Result<_>>()?;
    let mut out = vec![Vec::new(); names.len()];
    for (i, line) in lines {
        let f = wvb::shared::text::split_fields(line)
            .map_err(|e| anyhow!("{}: line {}: {e}", path.display(), i + 1))?;
        for (k, &j) in idx.iter().enumerate() {
            let v: f64 = f
                .get(j)
                .ok_or_else(|| {
                    anyhow!("{}: line {} has no field {}", path.display(), i + 1, j + 1)
                })?
                .parse()
                .map_err(|_| {
                    anyhow!(
                        "{}: line {}, column `{}`: `{}` is not a number",
                        path.display(),
                        i + 1,
                        names[k],
                        f[j]
                    )
                })?;
            if !v.is_finite() {
                bail!(
                    "{}: line {}, column `{}` is not finite",
                    path.display(),
                    i + 1,
                    names[k]
                );
            }
            out[k].push(v);
        }
    }
    Ok(out)
}

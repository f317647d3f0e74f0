//! Running a sweep: every point is its own campaign (`Campaign::new` + `campaign::run`) in
//! `OUT/points/<point dir>/`, so it is resumable and shardable exactly like `wvb run`; the sweep
//! records its points in `OUT/sweep.json` and, once every point is complete, writes
//! `OUT/calibration.parquet`.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use serde::{Deserialize, Serialize};

use super::sweep::{Design, Sweep};
use super::table;
use crate::campaign::aggregate::Manifest;
use crate::campaign::store::Shard;
use crate::campaign::{self, Campaign, Overrides};
use crate::shared::fsio::write_atomic;

/// The sweep's record of itself.
pub const SWEEP_FILE: &str = "sweep.json";
/// The calibration table.
pub const TABLE_FILE: &str = "calibration.parquet";

/// Command-line choices of a sweep run.
#[derive(Debug, Clone, Default)]
pub struct SweepOptions {
    /// Points to run (default all).
    pub points: Option<Vec<usize>>,
    pub samples: Option<u64>,
    pub seed: Option<u64>,
    pub threads: Option<usize>,
    /// Sample shard of every selected point.
    pub shard: Option<Shard>,
    pub resume: bool,
    pub quiet: bool,
}

impl SweepOptions {
    /// The campaign overrides of point `k`.
    pub fn overrides(&self, sweep: &Sweep, k: usize) -> Overrides {
        Overrides {
            samples: self.samples,
            seed: self.seed,
            out: Some(sweep.point_dir(k)),
            threads: self.threads,
            shard: self.shard,
            resume: self.resume,
            quiet: self.quiet,
        }
    }

    /// The selected point indices, checked against the sweep.
    pub fn selected(&self, sweep: &Sweep) -> Result<Vec<usize>> {
        let n = sweep.points.len();
        match &self.points {
            None => Ok((0..n).collect()),
            Some(list) => {
                if let Some(k) = list.iter().find(|&&k| k >= n) {
                    bail!("--points: point {k} does not exist, the sweep has {n} points (0..{n})");
                }
                Ok(list.clone())
            }
        }
    }
}

/// Parses `--points`: `i`, `i..j` (j excluded), `i..=j`, or a comma list of these.
pub fn parse_points(s: &str) -> Result<Vec<usize>> {
    let num = |t: &str| -> Result<usize> {
        t.trim()
            .parse::<usize>()
            .map_err(|_| anyhow!("--points `{s}`: `{t}` is not a point index"))
    };
    let mut v = Vec::new();
    for part in s.split(',') {
        if let Some((a, b)) = part.split_once("..=") {
            let (a, b) = (num(a)?, num(b)?);
            if b < a {
                bail!("--points `{s}`: empty range {part}");
            }
            v.extend(a..=b);
        } else if let Some((a, b)) = part.split_once("..") {
            let (a, b) = (num(a)?, num(b)?);
            if b <= a {
                bail!("--points `{s}`: empty range {part} (i..j excludes j)");
            }
            v.extend(a..b);
        } else {
            v.push(num(part)?);
        }
    }
    v.sort_unstable();
    v.dedup();
    Ok(v)
}

/// A factor as recorded in sweep.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FactorRecord {
    pub name: String,
    pub key: String,
    pub labels: Vec<String>,
}

/// A point as recorded in sweep.json.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointRecord {
    pub index: usize,
    pub label: String,
    /// Directory relative to the sweep's output directory.
    pub dir: String,
    /// [factor, level label] pairs in factor order.
    pub levels: Vec<(String, String)>,
}

/// `sweep.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepRecord {
    pub wvb_version: String,
    pub name: String,
    pub sweep_file: String,
    pub design: Design,
    pub factors: Vec<FactorRecord>,
    pub points: Vec<PointRecord>,
}

impl SweepRecord {
    pub fn of(sweep: &Sweep) -> Self {
        Self {
            wvb_version: env!("CARGO_PKG_VERSION").into(),
            name: sweep.name.clone(),
            sweep_file: sweep.origin.clone(),
            design: sweep.design,
            factors: sweep
                .factors
                .iter()
                .map(|f| FactorRecord {
                    name: f.name.clone(),
                    key: f.key.clone(),
                    labels: f.levels.iter().map(|l| l.label.clone()).collect(),
                })
                .collect(),
            points: sweep
                .points
                .iter()
                .map(|p| PointRecord {
                    index: p.index,
                    label: p.label.clone(),
                    dir: format!("points/{}", p.dir),
                    levels: p.levels.clone(),
                })
                .collect(),
        }
    }

    pub fn read(dir: &Path) -> Result<Self> {
        let p = dir.join(SWEEP_FILE);
        let text = std::fs::read_to_string(&p).with_context(|| {
            format!(
                "cannot read {}: is {} a sweep directory (`wvb sweep` writes it)?",
                p.display(),
                dir.display()
            )
        })?;
        serde_json::from_str(&text)
            .with_context(|| format!("{} is not a wvb sweep record", p.display()))
    }
}

/// Writes sweep.json, or checks that the directory holds this sweep.
pub fn claim(sweep: &Sweep) -> Result<()> {
    std::fs::create_dir_all(&sweep.out)
        .with_context(|| format!("cannot create {}", sweep.out.display()))?;
    let rec = SweepRecord::of(sweep);
    if sweep.out.join(SWEEP_FILE).exists() {
        let old = SweepRecord::read(&sweep.out)?;
        if old.factors != rec.factors || old.points != rec.points {
            let diff = old
                .points
                .iter()
                .zip(&rec.points)
                .find(|(a, b)| a != b)
                .map(|(a, b)| format!("point {} was `{}`, now `{}`", a.index, a.label, b.label))
                .unwrap_or_else(|| {
                    format!(
                        "{} points before, {} now",
                        old.points.len(),
                        rec.points.len()
                    )
                });
            bail!(
                "{} holds another sweep ({diff}): choose another --out (or sweep.out)",
                sweep.out.display()
            );
        }
        if old.name == rec.name && old.sweep_file == rec.sweep_file {
            return Ok(());
        }
    }
    write_atomic(
        &sweep.out.join(SWEEP_FILE),
        serde_json::to_string_pretty(&rec)?.as_bytes(),
    )?;
    Ok(())
}

/// The campaign of point `k` (validated, modal basis built).
pub fn point_campaign(sweep: &Sweep, k: usize, opts: &SweepOptions) -> Result<Campaign> {
    let sc = sweep.point_scenario(k)?;
    Campaign::new(sc, &opts.overrides(sweep, k))
        .with_context(|| format!("sweep point {k} ({})", sweep.points[k].label))
}

/// Whether point `k`'s directory holds this point's finished campaign (its manifest, with the
/// run identity of the point's scenario and overrides).
pub fn point_complete(sweep: &Sweep, c: &Campaign, k: usize) -> Result<bool> {
    let m = sweep.point_dir(k).join("manifest.json");
    if !m.exists() {
        return Ok(false);
    }
    let man: Manifest = serde_json::from_str(&std::fs::read_to_string(&m)?)
        .with_context(|| format!("{} is not a wvb manifest", m.display()))?;
    if (man.scenario_hash.as_str(), man.campaign_seed, man.samples)
        != (c.run.scenario_hash.as_str(), c.run.seed, c.run.samples)
    {
        bail!(
            "{} holds the results of another campaign than sweep point {k} ({}) with these options (seed {}, {} samples there; {} samples asked): re-run the point or choose another --out",
            sweep.point_dir(k).display(),
            sweep.points[k].label,
            man.campaign_seed,
            man.samples,
            c.run.samples
        );
    }
    Ok(true)
}

/// What a sweep run did.
pub struct SweepSummary {
    /// (point, samples computed, samples already done, seconds).
    pub points: Vec<(usize, u64, u64, f64)>,
    /// Points (of the whole sweep) without a finished campaign (not checked for a shard run).
    pub incomplete: Vec<usize>,
    /// The table, when every point is complete.
    pub table: Option<PathBuf>,
    pub elapsed_s: f64,
}

/// Runs the selected points (each its own campaign), then writes calibration.parquet when every
/// point of the sweep is complete. With a shard the points' shard files are written and the table
/// is left to [`merge`] (the Slurm merge job), so concurrent tasks never write it.
pub fn run(sweep: &Sweep, opts: &SweepOptions) -> Result<SweepSummary> {
    let t0 = std::time::Instant::now();
    let selected = opts.selected(sweep)?;
    // every selected point is checked (scenario, traffic, basis, time step) before any runs
    for &k in &selected {
        point_campaign(sweep, k, opts)?;
    }
    claim(sweep)?;
    let mut done = Vec::new();
    for (i, &k) in selected.iter().enumerate() {
        let c = point_campaign(sweep, k, opts)?;
        if !opts.quiet {
            eprintln!(
                "wvb sweep: point {k} ({}/{}) {} → {}",
                i + 1,
                selected.len(),
                sweep.points[k].label,
                c.out.display()
            );
        }
        let s = campaign::run(&c, &opts.overrides(sweep, k))
            .with_context(|| format!("sweep point {k} ({})", sweep.points[k].label))?;
        done.push((k, s.computed, s.skipped, s.elapsed_s));
    }
    if opts.shard.is_some() {
        return Ok(SweepSummary {
            points: done,
            incomplete: vec![],
            table: None,
            elapsed_s: t0.elapsed().as_secs_f64(),
        });
    }
    finish(sweep, opts, done, t0)
}

/// Merges the shard files of every point not yet merged, then writes calibration.parquet.
/// Fails naming the points (and shards) that are missing.
pub fn merge(sweep: &Sweep, opts: &SweepOptions) -> Result<SweepSummary> {
    let t0 = std::time::Instant::now();
    claim(sweep)?;
    let mut problems = Vec::new();
    for k in 0..sweep.points.len() {
        let c = point_campaign(sweep, k, opts)?;
        if point_complete(sweep, &c, k)? {
            continue;
        }
        let dir = sweep.point_dir(k);
        let has_shards = std::fs::read_dir(&dir)
            .map(|rd| {
                rd.flatten().any(|e| {
                    let n = e.file_name().to_string_lossy().to_string();
                    n.starts_with("shard-") && n.ends_with(".json")
                })
            })
            .unwrap_or(false);
        if !has_shards {
            problems.push(format!("point {k} ({}): no results", sweep.points[k].label));
            continue;
        }
        if let Err(e) = campaign::finalize(&dir, std::slice::from_ref(&dir), None) {
            problems.push(format!("point {k} ({}): {e:#}", sweep.points[k].label));
        }
    }
    if !problems.is_empty() {
        bail!(
            "the sweep in {} is incomplete; run the missing points or shards (`wvb sweep … --points K [--shard i/n]`):\n  {}",
            sweep.out.display(),
            problems.join("\n  ")
        );
    }
    finish(sweep, opts, vec![], t0)
}

fn finish(
    sweep: &Sweep,
    opts: &SweepOptions,
    points: Vec<(usize, u64, u64, f64)>,
    t0: std::time::Instant,
) -> Result<SweepSummary> {
    let mut incomplete = Vec::new();
    let mut rows = table::Rows::default();
    for k in 0..sweep.points.len() {
        let c = point_campaign(sweep, k, opts)?;
        if point_complete(sweep, &c, k)? {
            rows.add_point(sweep, k, &c)?;
        } else {
            incomplete.push(k);
        }
    }
    let table = if incomplete.is_empty() {
        let path = sweep.out.join(TABLE_FILE);
        rows.into_table(sweep)?.write_parquet(&path)?;
        Some(path)
    } else {
        // a table of a previous, complete state would not describe these points
        std::fs::remove_file(sweep.out.join(TABLE_FILE)).ok();
        None
    };
    Ok(SweepSummary {
        points,
        incomplete,
        table,
        elapsed_s: t0.elapsed().as_secs_f64(),
    })
}

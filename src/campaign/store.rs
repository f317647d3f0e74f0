//! Campaign storage: resumable part files, shard files and their verified merge.
//!
//! Layout of a campaign directory:
//! - `lock-<i>-of-<n>.json` — the process writing shard i of n (see [`super::lock`]).
//! - `run-<i>-of-<n>.json` — identity of a (shard of a) run ([`RunId`]): scenario hash, traffic
//!   input hash, wvb version, seed, sample count, shard; a restarted run must match it.
//! - `parts/s<i>-of-<n>-<first>-<last>-<pid>.parquet` — finished samples, written in batches as
//!   they finish. Each part is a complete Parquet file written atomically and carries the run's
//!   fingerprint and shard in its key–value metadata, so a kill at any moment loses only the
//!   samples in flight and a foreign part is refused.
//! - `shard-<i>-of-<n>.parquet` and `.json` — a finished shard (all its samples, sorted; the
//!   Parquet file carries the fingerprint and shard too).
//! - `samples.parquet`, `fits.parquet`, `codes.parquet`, `manifest.json` — the merged campaign;
//!   the manifest is written last and marks the campaign complete.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use serde::{Deserialize, Serialize};

use crate::output::table::{read_parquet, Table};
use crate::shared::fsio::write_atomic;

/// Which samples a run covers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl Shard {
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Parses `i/n` (0-based i).
    pub fn parse(s: &str) -> Result<Self> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| anyhow!("--shard `{s}`: expected i/n, e.g. 0/4"))?;
        let (i, n): (u64, u64) = (
            i.trim()
                .parse()
                .map_err(|_| anyhow!("--shard `{s}`: `{i}` is not a shard index"))?,
            n.trim()
                .parse()
                .map_err(|_| anyhow!("--shard `{s}`: `{n}` is not a shard count"))?,
        );
        if n == 0 || i >= n {
            bail!("--shard `{s}`: the index must be in 0..{n} (0-based)");
        }
        Ok(Self { index: i, count: n })
    }

    /// The half-open sample range [a, b) of this shard out of `samples`.
    pub fn range(&self, samples: u64) -> (u64, u64) {
        let part = |k: u64| (samples as u128 * k as u128 / self.count as u128) as u64;
        (part(self.index), part(self.index + 1))
    }

    pub fn label(&self) -> String {
        format!("{}-of-{}", self.index, self.count)
    }
}

/// Identity of a run: everything that determines its samples, and the shard.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunId {
    pub scenario_name: String,
    /// Hash of the canonical scenario text with the run's seed and sample count.
    pub scenario_hash: String,
    /// The traffic input file (records or fleet model) and the hash of its bytes.
    pub traffic_file: Option<String>,
    pub traffic_hash: Option<String>,
    /// The wvb version that computes the samples.
    pub wvb_version: String,
    pub seed: u64,
    pub samples: u64,
    pub shard: Shard,
}

impl RunId {
    /// The campaign's fingerprint: a hash of everything but the shard (16 hex digits).
    pub fn fingerprint(&self) -> String {
        crate::shared::fnv1a(
            format!(
                "{}\n{}\n{}\n{}\n{}\n{}",
                self.scenario_hash,
                self.traffic_hash.as_deref().unwrap_or(""),
                self.wvb_version,
                self.seed,
                self.samples,
                self.scenario_name
            )
            .as_bytes(),
        )
    }

    /// What differs between the run in a directory (`self`) and the run asked for (`new`), in
    /// words; empty when they are the same campaign.
    pub fn differences(&self, new: &RunId) -> Vec<String> {
        let mut d = Vec::new();
        if self.traffic_hash != new.traffic_hash {
            d.push(format!(
                "the traffic input {} changed (hash {} → {})",
                new.traffic_file
                    .as_deref()
                    .or(self.traffic_file.as_deref())
                    .unwrap_or("?"),
                self.traffic_hash.as_deref().unwrap_or("none"),
                new.traffic_hash.as_deref().unwrap_or("none")
            ));
        }
        if self.scenario_hash != new.scenario_hash {
            d.push(format!(
                "the scenario (or its seed or sample count) changed (hash {} → {})",
                self.scenario_hash, new.scenario_hash
            ));
        }
        if self.wvb_version != new.wvb_version {
            d.push(format!(
                "the wvb version changed ({} → {})",
                self.wvb_version, new.wvb_version
            ));
        }
        if (self.seed, self.samples) != (new.seed, new.samples) {
            d.push(format!(
                "seed {} / {} samples → seed {} / {} samples",
                self.seed, self.samples, new.seed, new.samples
            ));
        }
        if self.scenario_name != new.scenario_name {
            d.push(format!(
                "scenario `{}` → `{}`",
                self.scenario_name, new.scenario_name
            ));
        }
        d
    }
}

/// Key–value metadata keys written into every campaign table.
pub const META_CAMPAIGN: &str = "wvb_campaign";
pub const META_SHARD: &str = "wvb_shard";

/// What a finished shard records about itself.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ShardInfo {
    pub run: RunId,
    pub first_sample: u64,
    pub end_sample: u64,
    pub rows: u64,
    pub threads: usize,
    pub start_time: String,
    pub end_time: String,
    /// Wall time of the samples computed by this shard's last run (s).
    pub elapsed_s: f64,
    /// Process CPU time (getrusage, all threads) of those samples (s).
    pub cpu_s: f64,
    /// Samples computed by this shard's last run.
    pub computed_samples: u64,
}

/// The samples of one run being written.
pub struct Store {
    pub dir: PathBuf,
    pub run: RunId,
    parts: PathBuf,
}

/// Reads a JSON record of a campaign directory into its type; the error names the file.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = crate::shared::text::read_text(path)?;
    serde_json::from_str(&text).with_context(|| {
        format!(
            "{} is not a wvb {} (damaged, or written by another program): remove it or choose another --out",
            path.display(),
            path.file_stem().map_or("record".into(), |s| s.to_string_lossy())
        )
    })
}

/// Writes a JSON record atomically.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    Ok(write_atomic(
        path,
        serde_json::to_string_pretty(value)?.as_bytes(),
    )?)
}

impl Store {
    /// Opens (or creates) the store of a run. Returns the sample ids already finished.
    pub fn open(dir: &Path, run: RunId, resume: bool) -> Result<(Self, BTreeSet<u64>)> {
        let parts = dir.join("parts");
        crate::shared::fsio::create_dir_all(&parts)?;
        let store = Self {
            dir: dir.to_path_buf(),
            run,
            parts,
        };
        let run_file = store.run_file();
        let shard_file = store.shard_parquet();
        if run_file.exists() {
            let old: RunId = read_json(&run_file)?;
            let diff = old.differences(&store.run);
            if !diff.is_empty() {
                bail!(
                    "{} holds (part of) another run of `{}`: {}; finished samples of the two cannot be mixed: restore the inputs to resume it, or start in another --out",
                    dir.display(),
                    old.scenario_name,
                    diff.join("; ")
                );
            }
            if !resume {
                bail!("{} already holds (part of) this run: add --resume to complete it, or choose another --out", dir.display());
            }
        } else if shard_file.exists() {
            bail!(
                "{} exists without its run file: remove it or choose another --out",
                shard_file.display()
            );
        }
        write_json(&run_file, &store.run)?;
        let mut done = BTreeSet::new();
        for path in store.part_files()? {
            let t = read_parquet(&path)
                .with_context(|| format!("reading part file {}", path.display()))?;
            store.check_own(&t, &path)?;
            done.extend(t.u64s("sample_id")?.iter().copied());
        }
        Ok((store, done))
    }

    /// Refuses a table that is not of this run and shard (its key–value metadata).
    fn check_own(&self, t: &Table, path: &Path) -> Result<()> {
        check_table_origin(t, path, &self.run.fingerprint(), &self.run.shard.label())
    }

    fn run_file(&self) -> PathBuf {
        self.dir
            .join(format!("run-{}.json", self.run.shard.label()))
    }

    pub fn shard_parquet(&self) -> PathBuf {
        self.dir
            .join(format!("shard-{}.parquet", self.run.shard.label()))
    }

    fn part_prefix(&self) -> String {
        format!("s{}-", self.run.shard.label())
    }

    /// Part files of this shard (removing this shard's stale temporary files of a killed
    /// writer; other shards' files are never touched, they may be running).
    fn part_files(&self) -> Result<Vec<PathBuf>> {
        let prefix = self.part_prefix();
        let mut out = Vec::new();
        let entries = std::fs::read_dir(&self.parts)
            .with_context(|| format!("cannot read {}", self.parts.display()))?;
        for e in entries {
            let p = e?.path();
            let name = p
                .file_name()
                .map(|n| n.to_string_lossy().to_string())
                .unwrap_or_default();
            if !name.starts_with(&prefix) {
                continue;
            }
            if name.ends_with(".tmp") {
                std::fs::remove_file(&p).ok();
            } else if name.ends_with(".parquet") {
                out.push(p);
            }
        }
        out.sort();
        Ok(out)
    }

    /// Writes a batch of finished samples as one part file (atomically). The error names the file
    /// and the reason (disk full, read-only, …).
    pub fn write_batch(&self, rows: &Table) -> Result<()> {
        let ids = rows.u64s("sample_id")?;
        let (Some(lo), Some(hi)) = (ids.iter().min(), ids.iter().max()) else {
            bail!("empty batch");
        };
        let path = self.parts.join(format!(
            "{}{lo:012}-{hi:012}-{:08x}.parquet",
            self.part_prefix(),
            std::process::id()
        ));
        Ok(rows.write_parquet(&path)?)
    }

    /// Joins this shard's parts into its shard file after checking that every sample of its
    /// range is present exactly once; removes the parts. Returns the sorted table.
    pub fn finish(&self, info: &mut ShardInfo) -> Result<Table> {
        let mut tables = Vec::new();
        for p in self.part_files()? {
            let t = read_parquet(&p)?;
            self.check_own(&t, &p)?;
            tables.push(t);
        }
        let table = sort_rows(concat(tables)?)?;
        let (a, b) = self.run.shard.range(self.run.samples);
        check_sample_ids(&table, a, b)
            .with_context(|| format!("shard {}", self.run.shard.label()))?;
        info.rows = table.n_rows() as u64;
        table.write_parquet(&self.shard_parquet())?;
        write_json(
            &self
                .dir
                .join(format!("shard-{}.json", self.run.shard.label())),
            info,
        )?;
        for p in self.part_files()? {
            std::fs::remove_file(&p).with_context(|| format!("cannot remove {}", p.display()))?;
        }
        std::fs::remove_file(self.run_file()).ok();
        // the parts directory is shared by the shards of a campaign: it goes with the merge
        Ok(table)
    }
}

/// Refuses a campaign table whose metadata names another campaign or shard.
pub fn check_table_origin(t: &Table, path: &Path, fingerprint: &str, shard: &str) -> Result<()> {
    let (f, s) = (t.metadata.get(META_CAMPAIGN), t.metadata.get(META_SHARD));
    if f.map(String::as_str) != Some(fingerprint) || s.map(String::as_str) != Some(shard) {
        bail!(
            "{} belongs to campaign {} shard {}, not to campaign {fingerprint} shard {shard}: a foreign or swapped file; move it away (or re-run that shard) and try again",
            path.display(),
            f.map_or("(none)", |x| x.as_str()),
            s.map_or("(none)", |x| x.as_str())
        );
    }
    Ok(())
}

/// Concatenates tables with identical columns (the metadata of the first is kept).
pub fn concat(tables: Vec<Table>) -> Result<Table> {
    let mut it = tables.into_iter();
    let Some(mut out) = it.next() else {
        return Ok(Table::new());
    };
    for t in it {
        if t.columns.len() != out.columns.len() {
            bail!("part files have different columns");
        }
        for ((name, col), (n2, c2)) in out.columns.iter_mut().zip(t.columns) {
            if *name != n2 {
                bail!("part files have different columns (`{name}` vs `{n2}`)");
            }
            col.extend(name, c2)?;
        }
    }
    Ok(out)
}

/// Sorts rows by (sample_id, point, quantity): the normal order of every samples table.
pub fn sort_rows(t: Table) -> Result<Table> {
    if t.n_rows() == 0 {
        return Ok(t);
    }
    let (id, pt, q) = (t.u64s("sample_id")?, t.strs("point")?, t.strs("quantity")?);
    let mut order: Vec<usize> = (0..t.n_rows()).collect();
    order.sort_by(|&i, &j| (id[i], &pt[i], &q[i]).cmp(&(id[j], &pt[j], &q[j])));
    Ok(Table {
        columns: t
            .columns
            .iter()
            .map(|(n, c)| (n.clone(), c.pick(&order)))
            .collect(),
        metadata: t.metadata.clone(),
    })
}

/// Checks that the sample ids of a sorted table are exactly a..b, each with the same row count.
pub fn check_sample_ids(t: &Table, a: u64, b: u64) -> Result<()> {
    let ids = match t.u64s("sample_id") {
        Ok(v) => v,
        _ if a == b => return Ok(()),
        Err(e) => return Err(e.into()),
    };
    let mut distinct: Vec<u64> = ids.to_vec();
    distinct.dedup();
    let per = if distinct.is_empty() {
        0
    } else {
        ids.len() / distinct.len()
    };
    let missing: Vec<u64> = (a..b)
        .filter(|i| distinct.binary_search(i).is_err())
        .take(10)
        .collect();
    if !missing.is_empty() {
        let n_missing =
            (b - a).saturating_sub(distinct.iter().filter(|i| (a..b).contains(*i)).count() as u64);
        let shown: Vec<String> = missing.iter().map(|i| i.to_string()).collect();
        bail!(
            "{n_missing} of the samples {a}..{b} are missing (first: {})",
            shown.join(", ")
        );
    }
    if let Some(x) = distinct.iter().find(|&&i| i < a || i >= b) {
        bail!("sample {x} is outside the range {a}..{b}");
    }
    if per * distinct.len() != ids.len() {
        bail!("some samples appear more than once");
    }
    let mut k = 0;
    for &d in &distinct {
        let c = ids[k..].iter().take_while(|&&i| i == d).count();
        if c != per {
            bail!("sample {d} has {c} rows, expected {per} (duplicate or truncated sample)");
        }
        k += c;
    }
    Ok(())
}

/// Finished shards (Parquet path, record) and the labels of unfinished runs found in directories.
type Found = (Vec<(PathBuf, ShardInfo)>, Vec<String>);

/// The finished shards found in `dirs` (their records and Parquet paths), and the unfinished
/// runs.
fn find_shards(dirs: &[PathBuf]) -> Result<Found> {
    let mut infos: Vec<(PathBuf, ShardInfo)> = Vec::new();
    let mut partial: Vec<String> = Vec::new();
    for d in dirs {
        let entries =
            std::fs::read_dir(d).with_context(|| format!("cannot read {}", d.display()))?;
        let mut names: Vec<PathBuf> = entries
            .map(|e| e.map(|e| e.path()))
            .collect::<std::io::Result<_>>()?;
        names.sort();
        for p in names {
            let name = p
                .file_name()
                .map(|n| n.to_string_lossy().to_string())
                .unwrap_or_default();
            if name.starts_with("shard-") && name.ends_with(".json") {
                let info: ShardInfo = read_json(&p)?;
                infos.push((p.with_extension("parquet"), info));
            } else if name.starts_with("run-") && name.ends_with(".json") {
                partial.push(format!(
                    "{} (unfinished: {})",
                    name.trim_start_matches("run-").trim_end_matches(".json"),
                    d.display()
                ));
            }
        }
    }
    Ok((infos, partial))
}

/// Whether `dirs` hold any finished shard file.
pub fn has_shards(dirs: &[PathBuf]) -> Result<bool> {
    Ok(!find_shards(dirs)?.0.is_empty())
}

/// Finds the finished shards of a campaign in `dirs` and merges them, checking they belong to
/// one campaign (same fingerprint and shard count), that each Parquet file is the shard its
/// record says (metadata), that no shard is missing or duplicated and that no sample is missing
/// or repeated. Returns the merged table and the shard records.
pub fn merge(dirs: &[PathBuf]) -> Result<(Table, Vec<ShardInfo>)> {
    let (infos, partial) = find_shards(dirs)?;
    if infos.is_empty() {
        bail!(
            "no finished shard (shard-*.json) in {}",
            dirs.iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let first = infos[0].1.run.clone();
    for (p, i) in &infos {
        let r = &i.run;
        if r.fingerprint() != first.fingerprint() || r.shard.count != first.shard.count {
            let mut diff = first.differences(r);
            if r.shard.count != first.shard.count {
                diff.push(format!(
                    "{} shards → {} shards",
                    first.shard.count, r.shard.count
                ));
            }
            bail!(
                "{} belongs to another campaign than the first shard ({}): {}",
                p.display(),
                infos[0].0.display(),
                diff.join("; ")
            );
        }
    }
    let n = first.shard.count;
    let mut by_index: BTreeMap<u64, Vec<&(PathBuf, ShardInfo)>> = BTreeMap::new();
    for s in &infos {
        by_index.entry(s.1.run.shard.index).or_default().push(s);
    }
    let dup: Vec<String> = by_index
        .iter()
        .filter(|(_, v)| v.len() > 1)
        .map(|(k, _)| k.to_string())
        .collect();
    if !dup.is_empty() {
        bail!("shards {} are present more than once", dup.join(", "));
    }
    let missing: Vec<String> = (0..n)
        .filter(|k| !by_index.contains_key(k))
        .map(|k| k.to_string())
        .collect();
    if !missing.is_empty() {
        let mut msg = format!(
            "campaign incomplete: shard(s) {} of {n} missing",
            missing.join(", ")
        );
        if !partial.is_empty() {
            msg += &format!("; unfinished runs: {}", partial.join(", "));
        }
        msg += "; re-run them (wvb run ... --shard i/n --resume, or wvb slurm ... --only <list>)";
        bail!(msg);
    }
    let fingerprint = first.fingerprint();
    let mut tables = Vec::new();
    let mut broken = Vec::new();
    for (k, v) in &by_index {
        let (path, info) = v[0];
        let shard = Shard {
            index: *k,
            count: n,
        };
        match read_parquet(path) {
            Ok(t) => {
                let (a, b) = shard.range(first.samples);
                if let Err(e) = check_table_origin(&t, path, &fingerprint, &shard.label()) {
                    broken.push(format!("shard {k}: {e:#}"));
                } else if let Err(e) = check_sample_ids(&t, a, b) {
                    broken.push(format!("shard {k}: {e:#}"));
                } else if t.n_rows() as u64 != info.rows {
                    broken.push(format!(
                        "shard {k}: {} rows, its record says {}",
                        t.n_rows(),
                        info.rows
                    ));
                }
                tables.push(t);
            }
            Err(e) => broken.push(format!("shard {k}: {e:#}")),
        }
    }
    if !broken.is_empty() {
        bail!("broken shard file(s): {}; re-run them", broken.join("; "));
    }
    let table = sort_rows(concat(tables)?)?;
    check_sample_ids(&table, 0, first.samples)?;
    let infos: Vec<ShardInfo> = by_index.values().map(|v| v[0].1.clone()).collect();
    Ok((table, infos))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::table::Column;

    #[test]
    fn shard_ranges_cover_the_samples_once() {
        let n = 10;
        let mut all = Vec::new();
        for i in 0..4 {
            let (a, b) = Shard { index: i, count: 4 }.range(n);
            all.extend(a..b);
        }
        assert_eq!(all, (0..n).collect::<Vec<_>>());
        assert!(Shard::parse("4/4").is_err());
        assert_eq!(Shard::parse("1/3").unwrap(), Shard { index: 1, count: 3 });
        // no overflow for huge sample counts
        let (a, b) = Shard { index: 2, count: 3 }.range(u64::MAX);
        assert!(a < b && b == u64::MAX);
    }

    #[test]
    fn sample_id_checks() {
        let t = |ids: Vec<u64>| Table::new().with("sample_id", Column::U64(ids));
        assert!(check_sample_ids(&t(vec![0, 0, 1, 1, 2, 2]), 0, 3).is_ok());
        assert!(check_sample_ids(&t(vec![0, 0, 2, 2]), 0, 3)
            .unwrap_err()
            .to_string()
            .contains("1 of the samples"));
        assert!(check_sample_ids(&t(vec![0, 0, 1, 1, 1, 2, 2]), 0, 3).is_err());
    }

    #[test]
    fn fingerprint_covers_the_inputs() {
        let r = RunId {
            scenario_name: "s".into(),
            scenario_hash: "a".into(),
            traffic_file: Some("r.csv".into()),
            traffic_hash: Some("1".into()),
            wvb_version: "0.1.0".into(),
            seed: 1,
            samples: 10,
            shard: Shard::WHOLE,
        };
        let other = RunId {
            traffic_hash: Some("2".into()),
            ..r.clone()
        };
        assert_ne!(r.fingerprint(), other.fingerprint());
        assert!(r.differences(&other)[0].contains("r.csv changed"));
        let shard = RunId {
            shard: Shard { index: 1, count: 2 },
            ..r.clone()
        };
        assert_eq!(r.fingerprint(), shard.fingerprint());
    }
}

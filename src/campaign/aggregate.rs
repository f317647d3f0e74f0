//! Aggregation of a campaign: the distribution fits of (1 + I) per span × point × quantity, the
//! design-code comparison, and the manifest.
//!
//! The samples are read grouped by [`crate::output::samples::groups`] (a polars lazy scan), so
//! the same code serves a merged `samples.parquet` and a glob of part or shard files. Only rows
//! with status `ok` enter the statistics; the others are counted per status and reported.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{anyhow, bail, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::store::{read_json, write_json, RunId, ShardInfo};
use crate::output::samples::{
    groups, groups_of, has_column, mean_axles_per_vehicle, wind_speeds, Group, SampleStatus,
    SampleTotals,
};
use crate::output::table::{Column, Table};
use crate::scenario::{CampaignConfig, Scenario};
use crate::stats::dist::ContinuousDistribution;
use crate::stats::gof::{AdResult, KsResult};
use crate::stats::summary::{summarise, Summary, SummaryOptions};
use crate::stats::{codes, gof};

/// The manifest's file name.
pub const MANIFEST: &str = "manifest.json";

/// `manifest.json` of a finished campaign (written last: its presence marks the campaign
/// complete). Read it with [`Manifest::read`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub wvb_version: String,
    pub scenario_name: String,
    pub scenario_hash: String,
    /// The campaign's fingerprint (scenario, traffic input, wvb version, seed, samples).
    pub fingerprint: String,
    /// The scenario as parsed (canonical TOML, with the run's overrides).
    pub scenario: String,
    /// Directory its relative paths resolve against.
    pub scenario_dir: String,
    /// The traffic input file and the hash of its bytes.
    pub traffic_file: Option<String>,
    pub traffic_hash: Option<String>,
    pub campaign_seed: u64,
    pub samples: u64,
    pub samples_ok: u64,
    pub samples_failed: u64,
    pub samples_empty: u64,
    /// Samples per status (`ok`, `empty`, `not_converged`, …).
    pub samples_by_status: BTreeMap<String, u64>,
    /// Failed share = samples_failed / samples, and the campaign's limit.
    pub failed_share: f64,
    pub max_failed_share: f64,
    /// True when failed_share > max_failed_share: the run exited non-zero.
    pub failed_share_exceeded: bool,
    /// Record rows skipped by `[traffic] lenient = true`, and by `[traffic.filter]`.
    pub records_skipped: u64,
    pub records_filtered: u64,
    /// Records (or fleet classes) run as moving forces by `[campaign] unbuildable`, by reason.
    pub vehicles_mapped: BTreeMap<String, u64>,
    pub shards: u64,
    /// CPU seconds per sample: the process CPU time (getrusage, all threads) of the sample loops
    /// over the samples they computed (the last run of each shard; `None` if it computed none).
    pub time_per_sample_s: Option<f64>,
    /// Total process CPU time of those sample loops (s).
    pub cpu_s: f64,
    /// Mean CPU time of one sample on its worker thread (the `cpu_s` column, every sample).
    pub sample_cpu_s_mean: f64,
    pub threads: Vec<usize>,
    pub start_time: String,
    pub end_time: String,
    /// First vertical bending frequency of the bridge (Hz) and the span lengths (m) used by the
    /// design-code comparison (so `wvb fit` needs no modal basis).
    pub f1_hz: Option<f64>,
    pub span_lengths_m: BTreeMap<String, f64>,
    /// Plausibility warnings about the inputs and results.
    pub warnings: Vec<String>,
    /// The deck wind of a wind-on campaign (absent without `[wind]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wind: Option<WindFacts>,
}

/// What the manifest records about the wind of a wind-on campaign.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WindFacts {
    /// `[wind.deck] model`.
    pub model: String,
    /// The flutter derivatives (flat plate or the table file).
    pub derivative_source: String,
    /// Largest per-entry error of the rational fit (max |Q_fit − Q| / max |Q|), models `lu`/`mbm`.
    pub rfa_fit_error: Option<f64>,
    /// Onset speed of the model's own system (m/s; the rational state space for `lu`/`mbm`).
    pub flutter_speed_mps: Option<f64>,
    /// Linear torsional divergence speed (m/s).
    pub divergence_speed_mps: Option<f64>,
    /// The mean speeds of the campaign (m/s).
    pub speeds_mps: Vec<f64>,
    /// `sub-campaigns` (`speeds`) or `random` (`distribution`).
    pub speed_choice: String,
    pub spin_up_s: f64,
}

/// What the campaign knows that the manifest records beyond the shard records.
#[derive(Debug, Clone, Default)]
pub struct CampaignFacts {
    pub scenario: String,
    pub scenario_dir: String,
    pub max_failed_share: f64,
    pub records_skipped: u64,
    pub records_filtered: u64,
    pub vehicles_mapped: BTreeMap<String, u64>,
    pub f1_hz: Option<f64>,
    pub span_lengths_m: BTreeMap<String, f64>,
    pub warnings: Vec<String>,
    pub wind: Option<WindFacts>,
}

impl Manifest {
    /// Reads a campaign directory's manifest.
    pub fn read(dir: &Path) -> Result<Manifest> {
        read_json(&dir.join(MANIFEST))
    }

    /// Writes it (atomically).
    pub fn write(&self, dir: &Path) -> Result<()> {
        write_json(&dir.join(MANIFEST), self)
    }

    /// The manifest of merged shards and the per-sample totals of their samples table.
    pub fn from_shards(infos: &[ShardInfo], facts: CampaignFacts, totals: &SampleTotals) -> Self {
        let run: &RunId = &infos[0].run;
        let counts = &totals.by_status;
        let get = |s: SampleStatus| counts.get(&s).copied().unwrap_or(0);
        let (ok, empty) = (get(SampleStatus::Ok), get(SampleStatus::Empty));
        let failed: u64 = counts
            .iter()
            .filter(|(s, _)| s.is_failure())
            .map(|(_, n)| n)
            .sum();
        let cpu: f64 = infos.iter().map(|i| i.cpu_s).sum();
        let computed: u64 = infos.iter().map(|i| i.computed_samples).sum();
        let failed_share = failed as f64 / run.samples.max(1) as f64;
        Self {
            wvb_version: run.wvb_version.clone(),
            scenario_name: run.scenario_name.clone(),
            scenario_hash: run.scenario_hash.clone(),
            fingerprint: run.fingerprint(),
            scenario: facts.scenario,
            scenario_dir: facts.scenario_dir,
            traffic_file: run.traffic_file.clone(),
            traffic_hash: run.traffic_hash.clone(),
            campaign_seed: run.seed,
            samples: run.samples,
            samples_ok: ok,
            samples_failed: failed,
            samples_empty: empty,
            samples_by_status: counts
                .iter()
                .map(|(s, n)| (s.as_str().to_string(), *n))
                .collect(),
            failed_share,
            max_failed_share: facts.max_failed_share,
            failed_share_exceeded: failed_share > facts.max_failed_share,
            records_skipped: facts.records_skipped,
            records_filtered: facts.records_filtered,
            vehicles_mapped: facts.vehicles_mapped,
            shards: run.shard.count,
            time_per_sample_s: (computed > 0).then(|| cpu / computed as f64),
            cpu_s: cpu,
            sample_cpu_s_mean: totals.cpu_s_mean(),
            threads: infos.iter().map(|i| i.threads).collect(),
            start_time: infos
                .iter()
                .map(|i| i.start_time.clone())
                .min()
                .unwrap_or_default(),
            end_time: infos
                .iter()
                .map(|i| i.end_time.clone())
                .max()
                .unwrap_or_default(),
            f1_hz: facts.f1_hz,
            span_lengths_m: facts.span_lengths_m,
            warnings: facts.warnings,
            wind: facts.wind,
        }
    }

    /// CPU seconds per sample for display: the process figure, else the per-sample mean.
    pub fn cpu_per_sample(&self) -> f64 {
        self.time_per_sample_s.unwrap_or(self.sample_cpu_s_mean)
    }

    /// The manifest's scenario (parsed, no modal basis built).
    pub fn parsed_scenario(&self) -> Result<Scenario> {
        Scenario::parse(&self.scenario, "the scenario recorded in manifest.json")
    }

    /// The `[campaign]` settings of the manifest's scenario.
    pub fn campaign_config(&self) -> Result<CampaignConfig> {
        self.parsed_scenario()?
            .campaign
            .ok_or_else(|| anyhow!("the manifest's scenario has no [campaign]"))
    }
}

/// Recomputes `fits.parquet` and `codes.parquet` of a campaign directory from its
/// `samples.parquet`, with the settings, first frequency and span lengths of its manifest.
pub fn fit_directory(dir: &Path) -> Result<()> {
    let m = Manifest::read(dir)?;
    write_fits(dir, &m, &provenance_of(&m))
}

/// The provenance metadata of a finished campaign's tables.
pub fn provenance_of(m: &Manifest) -> BTreeMap<String, String> {
    provenance_entries(
        &m.scenario_hash,
        m.traffic_hash.as_deref(),
        m.campaign_seed,
        &m.fingerprint,
    )
}

/// The provenance metadata of the merged tables of run `run` (the same as [`provenance_of`] its
/// manifest).
pub fn provenance_of_run(run: &RunId) -> BTreeMap<String, String> {
    provenance_entries(
        &run.scenario_hash,
        run.traffic_hash.as_deref(),
        run.seed,
        &run.fingerprint(),
    )
}

fn provenance_entries(
    scenario_hash: &str,
    traffic_hash: Option<&str>,
    seed: u64,
    fingerprint: &str,
) -> BTreeMap<String, String> {
    crate::output::table::provenance(&[
        ("wvb_scenario_hash", scenario_hash.to_string()),
        (
            "wvb_records_hash",
            traffic_hash.unwrap_or_default().to_string(),
        ),
        ("wvb_campaign_seed", seed.to_string()),
        (super::store::META_CAMPAIGN, fingerprint.to_string()),
    ])
}

/// Writes the fits and codes tables of `dir/samples.parquet` with the settings, first
/// frequency, span lengths and bridge of `manifest`.
pub fn write_fits(
    dir: &Path,
    manifest: &Manifest,
    provenance: &BTreeMap<String, String>,
) -> Result<()> {
    let scenario = manifest.parsed_scenario()?;
    let cfg = scenario
        .campaign
        .as_ref()
        .ok_or_else(|| anyhow!("the manifest's scenario has no [campaign]"))?;
    let samples = dir.join("samples.parquet");
    if !samples.exists() {
        bail!(
            "{} not found: run the campaign (or `wvb merge`) first",
            samples.display()
        );
    }
    let pattern = samples.to_string_lossy().to_string();
    let groups = groups(&pattern)?;
    let opts = SummaryOptions {
        fractile: cfg.characteristic_fractile,
        n_boot: cfg.bootstrap,
        ..Default::default()
    };
    let summaries = group_summaries(&groups, &opts)?;
    let mut fits = if has_column(&pattern, "impact_factor_sub")? {
        wind_fits_table(&pattern, cfg, &opts)?
    } else {
        windless_fits_table(fits_table(&groups, &summaries))
    };
    fits.metadata = provenance.clone();
    fits.write_parquet(&dir.join("fits.parquet"))?;
    let axles = mean_axles_per_vehicle(&pattern)?;
    // a rail campaign (its samples carry the rail columns) compares with EN 1991-2's factors
    let rail = has_column(&pattern, "max_derailment_qp")?.then_some(&scenario.bridge);
    let mut codes = codes_table(
        &groups,
        &summaries,
        manifest.f1_hz,
        &manifest.span_lengths_m,
        axles,
        rail,
    )?;
    codes.metadata = provenance.clone();
    codes.write_parquet(&dir.join("codes.parquet"))?;
    Ok(())
}

/// The groups' rows left out of the fits, in words ("3 not_converged, 12 empty"); empty when none.
pub fn excluded_text(g: &Group) -> String {
    g.excluded
        .iter()
        .map(|(s, n)| format!("{n} {s}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The summary of one group (fits, characteristic value, bootstrap interval) with the KS and
/// AD tests of each of its fits, in the order of `summary.fits`.
struct GroupSummary {
    summary: Summary,
    tests: Vec<(KsResult, AdResult)>,
}

/// The summaries of the groups with at least 3 values (`None` for the others), computed once for
/// the fits and the codes tables; the groups run in parallel (each result depends only on its
/// group and its seed, so the tables are the same whatever the thread count). Group `gi` seeds
/// its bootstrap with `opts.seed ^ gi`.
fn group_summaries(groups: &[Group], opts: &SummaryOptions) -> Result<Vec<Option<GroupSummary>>> {
    groups
        .par_iter()
        .enumerate()
        .map(|(gi, g)| {
            if g.values.len() < 3 {
                return Ok(None);
            }
            let o = SummaryOptions {
                seed: opts.seed ^ gi as u64,
                ..opts.clone()
            };
            let summary = summarise(&g.values, &o)
                .map_err(|e| anyhow!("{} {} {}: {e}", g.span, g.point, g.quantity))?;
            let mut sorted = g.values.clone();
            sorted.sort_by(f64::total_cmp);
            let tests = summary
                .fits
                .iter()
                .map(|f| {
                    (
                        gof::ks_test_sorted(&sorted, &f.dist),
                        gof::ad_test_sorted(&sorted, &f.dist),
                    )
                })
                .collect();
            Ok(Some(GroupSummary { summary, tests }))
        })
        .collect()
}

/// The fits of a wind-on campaign: per definition (`sub`: ext[R_wt − R_w]/ext[R_st], `tot`:
/// ext[R_wt − R̄_w]/ext[R_st]) and per mean speed of a campaign with `speeds` (all samples
/// together, `wind_speed_mps` NaN, for a random speed), the columns of [`fits_table`] after
/// `definition` and `wind_speed_mps`.
fn wind_fits_table(pattern: &str, cfg: &CampaignConfig, opts: &SummaryOptions) -> Result<Table> {
    let random = cfg.wind.as_ref().is_some_and(|w| w.distribution.is_some());
    let speeds: Vec<Option<f64>> = if random {
        vec![None]
    } else {
        wind_speeds(pattern)?.into_iter().map(Some).collect()
    };
    let mut out: Option<Table> = None;
    for (k, &speed) in speeds.iter().enumerate() {
        for (d, definition) in ["sub", "tot"].into_iter().enumerate() {
            let groups = groups_of(pattern, &format!("impact_factor_{definition}"), speed)?;
            let o = SummaryOptions {
                seed: opts.seed ^ ((2 * k + d) as u64) << 32,
                ..opts.clone()
            };
            let t = fits_table(&groups, &group_summaries(&groups, &o)?);
            let n = t.n_rows();
            let mut cols = vec![
                (
                    "definition".to_string(),
                    Column::Cat(vec![definition.into(); n]),
                ),
                (
                    "wind_speed_mps".to_string(),
                    Column::F64(vec![speed.unwrap_or(f64::NAN); n]),
                ),
            ];
            cols.extend(t.columns);
            let t = Table {
                columns: cols,
                metadata: BTreeMap::new(),
            };
            out = Some(match out {
                None => t,
                Some(mut acc) => {
                    for ((name, c), (_, more)) in acc.columns.iter_mut().zip(t.columns) {
                        c.extend(name, more).map_err(|e| anyhow!("{e}"))?;
                    }
                    acc
                }
            });
        }
    }
    out.ok_or_else(|| anyhow!("{pattern}: a wind-on table without speeds"))
}

/// The fits of a windless campaign: the columns of [`fits_table`] after `definition` =
/// `windless` (the values are those of the campaigns before the wind-on definitions existed).
fn windless_fits_table(t: Table) -> Table {
    let mut columns = vec![(
        "definition".to_string(),
        Column::Cat(vec!["windless".into(); t.n_rows()]),
    )];
    columns.extend(t.columns);
    Table { columns, ..t }
}

fn fits_table(groups: &[Group], summaries: &[Option<GroupSummary>]) -> Table {
    let mut t = FitRows::default();
    for (g, gs) in groups.iter().zip(summaries) {
        let Some(GroupSummary { summary: s, tests }) = gs else {
            continue;
        };
        for (f, (ks, ad)) in s.fits.iter().zip(tests) {
            let fam = f.dist.family();
            let names = fam.param_names();
            let params = f.dist.params();
            t.span.push(g.span.clone());
            t.point.push(g.point.clone());
            t.quantity.push(g.quantity.clone());
            t.distribution.push(fam.name().to_string());
            t.n.push(s.n as u64);
            t.n_excluded.push(g.n_excluded());
            t.n_failed.push(g.n_failed());
            t.excluded.push(excluded_text(g));
            for k in 0..3 {
                t.pname[k].push(names.get(k).map_or(String::new(), |s| s.to_string()));
                t.pval[k].push(params.get(k).copied().unwrap_or(f64::NAN));
            }
            t.loglik.push(f.log_likelihood);
            t.aic.push(f.aic);
            t.ks.push(ks.statistic);
            t.ks_p.push(ks.p_value);
            t.ad.push(ad.statistic);
            t.ad_p.push(ad.p_value);
            t.best.push(fam == s.best.dist.family());
            t.mean.push(s.mean);
            t.std.push(s.std);
            t.p50.push(s.p50);
            t.p95.push(s.p95);
            t.p99.push(s.p99);
            t.fractile.push(s.fractile);
            t.characteristic.push(s.characteristic);
            t.ci_lower.push(s.ci.map_or(f64::NAN, |c| c.lower));
            t.ci_upper.push(s.ci.map_or(f64::NAN, |c| c.upper));
            t.ci_level.push(s.ci.map_or(f64::NAN, |c| c.level));
        }
    }
    let mut tab = Table::new()
        .with("span", Column::Cat(t.span))
        .with("point", Column::Cat(t.point))
        .with("quantity", Column::Cat(t.quantity))
        .with("distribution", Column::Cat(t.distribution))
        .with("n", Column::U64(t.n))
        .with("n_excluded", Column::U64(t.n_excluded))
        .with("n_failed", Column::U64(t.n_failed))
        .with("excluded", Column::Str(t.excluded));
    for (k, (names, vals)) in t.pname.into_iter().zip(t.pval).enumerate() {
        tab.push(&format!("param{}_name", k + 1), Column::Cat(names));
        tab.push(&format!("param{}", k + 1), Column::F64(vals));
    }
    tab.with("log_likelihood", Column::F64(t.loglik))
        .with("aic", Column::F64(t.aic))
        .with("ks_statistic", Column::F64(t.ks))
        .with("ks_p_value", Column::F64(t.ks_p))
        .with("ad_statistic", Column::F64(t.ad))
        .with("ad_p_value", Column::F64(t.ad_p))
        .with("best", Column::Bool(t.best))
        .with("mean", Column::F64(t.mean))
        .with("std", Column::F64(t.std))
        .with("p50", Column::F64(t.p50))
        .with("p95", Column::F64(t.p95))
        .with("p99", Column::F64(t.p99))
        .with("characteristic_fractile", Column::F64(t.fractile))
        .with("characteristic", Column::F64(t.characteristic))
        .with("ci_lower", Column::F64(t.ci_lower))
        .with("ci_upper", Column::F64(t.ci_upper))
        .with("ci_level", Column::F64(t.ci_level))
}

#[derive(Default)]
struct FitRows {
    span: Vec<String>,
    point: Vec<String>,
    quantity: Vec<String>,
    distribution: Vec<String>,
    n: Vec<u64>,
    n_excluded: Vec<u64>,
    n_failed: Vec<u64>,
    excluded: Vec<String>,
    pname: [Vec<String>; 3],
    pval: [Vec<f64>; 3],
    loglik: Vec<f64>,
    aic: Vec<f64>,
    ks: Vec<f64>,
    ks_p: Vec<f64>,
    ad: Vec<f64>,
    ad_p: Vec<f64>,
    best: Vec<bool>,
    mean: Vec<f64>,
    std: Vec<f64>,
    p50: Vec<f64>,
    p95: Vec<f64>,
    p99: Vec<f64>,
    fractile: Vec<f64>,
    characteristic: Vec<f64>,
    ci_lower: Vec<f64>,
    ci_upper: Vec<f64>,
    ci_level: Vec<f64>,
}

/// span, point, quantity, span length, the five code values of (1 + I), characteristic, p95.
type CodeRow = (String, String, String, f64, [f64; 5], f64, f64);

/// Per span × point × quantity: code allowances as (1 + I) beside the simulated characteristic.
/// Inputs: the span length, the first vertical bending frequency of the bridge, and the mean
/// number of axles per vehicle. With `rail` (a rail campaign's bridge) also the determinant
/// length L_Φ of EN 1991-2 Table 6.2 and the railway dynamic factors Φ₂, Φ₃ (§6.4.5.2) at it,
/// the codes a railway bridge is designed to (the road columns stay, for the table's layout).
fn codes_table(
    groups: &[Group],
    summaries: &[Option<GroupSummary>],
    f1: Option<f64>,
    spans: &BTreeMap<String, f64>,
    axles: f64,
    rail: Option<&crate::bridge::config::BridgeConfig>,
) -> Result<Table> {
    let Some(f1) = f1.filter(|f| *f > 0.0 && f.is_finite()) else {
        bail!("the campaign records no first vertical frequency (f1_hz): the modal basis has no vertical mode");
    };
    let mut rows: Vec<CodeRow> = Vec::new();
    let mut railway: [Vec<f64>; 3] = Default::default();
    for (g, gs) in groups.iter().zip(summaries) {
        let Some(&len) = spans.get(&g.span) else {
            bail!(
                "span `{}` has no length: give `span_length` on its response points",
                g.span
            );
        };
        let c = codes::compare_codes(len, f1, axles.round().max(1.0) as u32)
            .map_err(|e| anyhow!("design codes for span {}: {e}", g.span))?;
        let vals = [0, 1, 2, 3, 4].map(|k| c[k].impact_coefficient);
        if let Some(bridge) = rail {
            let spans = bridge.determinant_spans(len)?;
            let l_phi = codes::eurocode_determinant_length(&spans)
                .map_err(|e| anyhow!("EN 1991-2 for span {}: {e}", g.span))?;
            let phi = |f: fn(f64) -> Result<f64, crate::stats::StatsError>| {
                f(l_phi).map_err(|e| anyhow!("EN 1991-2 for span {}: {e}", g.span))
            };
            let (p2, p3) = (
                phi(codes::eurocode_rail_phi2)?,
                phi(codes::eurocode_rail_phi3)?,
            );
            for (col, v) in railway.iter_mut().zip([l_phi, p2, p3]) {
                col.push(v);
            }
        }
        let (ch, p95) = gs.as_ref().map_or((f64::NAN, f64::NAN), |gs| {
            (gs.summary.characteristic, gs.summary.p95)
        });
        rows.push((
            g.span.clone(),
            g.point.clone(),
            g.quantity.clone(),
            len,
            vals,
            ch,
            p95,
        ));
    }
    let col = |f: &dyn Fn(&CodeRow) -> f64| Column::F64(rows.iter().map(f).collect());
    let text = |f: &dyn Fn(&CodeRow) -> String| Column::Cat(rows.iter().map(f).collect());
    let mut table = Table::new()
        .with("span", text(&|r| r.0.clone()))
        .with("point", text(&|r| r.1.clone()))
        .with("quantity", text(&|r| r.2.clone()))
        .with("span_length_m", col(&|r| r.3))
        .with("f1_hz", Column::F64(vec![f1; rows.len()]))
        .with(
            "mean_axles_per_vehicle",
            Column::F64(vec![axles; rows.len()]),
        )
        .with("aashto_1996", col(&|r| r.4[0]))
        .with("aashto_lrfd", col(&|r| r.4[1]))
        .with("jtg_d60_2004", col(&|r| r.4[2]))
        .with("ohbdc_1983", col(&|r| r.4[3]))
        .with("ohbdc_1991", col(&|r| r.4[4]))
        .with("simulated_characteristic", col(&|r| r.5))
        .with("simulated_p95", col(&|r| r.6));
    if rail.is_some() {
        let [l_phi, phi2, phi3] = railway;
        table = table
            .with("determinant_length_m", Column::F64(l_phi))
            .with("en1991_2_phi2", Column::F64(phi2))
            .with("en1991_2_phi3", Column::F64(phi3));
    }
    Ok(table)
}

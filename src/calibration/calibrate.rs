//! `wvb calibrate DIR`: fits a design formula to the characteristic (1 + I) of a finished sweep,
//! per quantity and per group of factor levels, writes `DIR/calibration_fit.json` and the plots
//! (`DIR/report/`).
//!
//! Groups: by default one fit per quantity and per combination of the factors that do not change
//! the bridge — a factor whose levels all see the same set of fundamental frequencies (roughness,
//! speed, traffic, wind) separates groups, a factor that changes the bridge (span, section family,
//! number of spans) is pooled along the fitted curve. `--by` names the grouping factors instead,
//! `--where factor=label` keeps only some rows.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use serde::{Deserialize, Serialize};

use super::expr::Vars;
use super::fit::{fit_best, form, starts, FitPoint, FitResult};
use super::runner::{SweepRecord, TABLE_FILE};

use crate::output::table::read_parquet;
use crate::stats::special::norm_ppf;

/// The fit file.
pub const FIT_FILE: &str = "calibration_fit.json";

/// Choices of `wvb calibrate`.
#[derive(Debug, Clone, Default)]
pub struct CalibrateOptions {
    /// `aashto`, `jtg`, `constant` or a formula in L and f1 (default aashto).
    pub form: Option<String>,
    /// Start values by parameter name.
    pub start: Vec<(String, f64)>,
    /// Grouping factors (None: the default rule; Some(empty): one group per quantity).
    pub by: Option<Vec<String>>,
    /// Keep only rows whose factor has this label.
    pub filters: Vec<(String, String)>,
    /// Quantities to fit (default all).
    pub quantities: Option<Vec<String>>,
    /// Also draw the railway factors Φ₂, Φ₃.
    pub rail: bool,
}

/// One row of the calibration table, as the fit and the plots use it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub sweep_point: u64,
    pub sweep_label: String,
    /// Factor labels in factor order.
    pub levels: Vec<String>,
    pub span: String,
    pub point: String,
    pub quantity: String,
    pub span_length_m: f64,
    pub f1_hz: f64,
    pub characteristic: f64,
    pub ci_lower: f64,
    pub ci_upper: f64,
    pub ci_level: f64,
    /// Code values in `CodeCurve::ALL` order.
    pub codes: Vec<f64>,
}

impl Row {
    /// σ of the characteristic value from its interval (normal half-width).
    pub fn sigma(&self) -> f64 {
        let z = norm_ppf((1.0 + self.ci_level) / 2.0);
        (self.ci_upper - self.ci_lower) / (2.0 * z)
    }
}

/// The calibration table of a sweep directory, with its factor names.
pub struct Study {
    pub dir: PathBuf,
    pub factors: Vec<String>,
    pub rows: Vec<Row>,
}

impl Study {
    pub fn load(dir: &Path) -> Result<Self> {
        let rec = SweepRecord::read(dir)?;
        let path = dir.join(TABLE_FILE);
        if !path.exists() {
            bail!(
                "{} not found: the sweep is not complete (run `wvb sweep SCENARIO` until every point is done, or `wvb sweep SCENARIO --merge` after sharded runs)",
                path.display()
            );
        }
        let t = read_parquet(&path)?;
        let factors: Vec<String> = rec.factors.iter().map(|f| f.name.clone()).collect();
        let ctx = || format!("{}", path.display());
        let fcols: Vec<&[String]> = factors
            .iter()
            .map(|f| t.strs(f))
            .collect::<Result<_, _>>()
            .with_context(ctx)?;
        let (label, span, point, q) = (
            t.strs("sweep_label")?,
            t.strs("span")?,
            t.strs("point")?,
            t.strs("quantity")?,
        );
        let num = |n: &str| t.numbers(n).with_context(ctx);
        let (sp, l, f1, ch, lo, hi, lvl) = (
            num("sweep_point")?,
            num("span_length_m")?,
            num("f1_hz")?,
            num("characteristic")?,
            num("ci_lower")?,
            num("ci_upper")?,
            num("ci_level")?,
        );
        let codes: Vec<Vec<f64>> = super::curves::CodeCurve::ALL
            .iter()
            .map(|c| num(c.column()))
            .collect::<Result<_>>()?;
        let rows = (0..t.n_rows())
            .map(|i| Row {
                sweep_point: sp[i] as u64,
                sweep_label: label[i].clone(),
                levels: fcols.iter().map(|c| c[i].clone()).collect(),
                span: span[i].clone(),
                point: point[i].clone(),
                quantity: q[i].clone(),
                span_length_m: l[i],
                f1_hz: f1[i],
                characteristic: ch[i],
                ci_lower: lo[i],
                ci_upper: hi[i],
                ci_level: lvl[i],
                codes: codes.iter().map(|c| c[i]).collect(),
            })
            .collect();
        Ok(Self {
            dir: dir.to_path_buf(),
            factors,
            rows,
        })
    }

    fn factor_index(&self, name: &str, flag: &str) -> Result<usize> {
        self.factors.iter().position(|f| f == name).ok_or_else(|| {
            anyhow!(
                "{flag} `{name}`: the sweep's factors are {}",
                self.factors.join(", ")
            )
        })
    }

    /// Factors whose levels leave the bridge unchanged (every level sees the same set of
    /// fundamental frequencies and spans).
    pub fn non_structural_factors(&self) -> Vec<String> {
        let key = |r: &Row| {
            (
                format!("{:.9e}", r.f1_hz),
                format!("{:.9e}", r.span_length_m),
            )
        };
        self.factors
            .iter()
            .enumerate()
            .filter(|(k, _)| {
                let levels: BTreeSet<&String> = self.rows.iter().map(|r| &r.levels[*k]).collect();
                let sets: Vec<BTreeSet<(String, String)>> = levels
                    .iter()
                    .map(|lv| {
                        self.rows
                            .iter()
                            .filter(|r| &&r.levels[*k] == lv)
                            .map(key)
                            .collect()
                    })
                    .collect();
                levels.len() > 1 && sets.windows(2).all(|w| w[0] == w[1])
            })
            .map(|(_, f)| f.clone())
            .collect()
    }
}

/// One fitted group.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupFit {
    pub quantity: String,
    /// Grouping factor → label.
    pub factors: BTreeMap<String, String>,
    /// Rows left out (no characteristic value or no interval).
    pub excluded_points: usize,
    pub fit: FitResult,
    /// The formula with the fitted values.
    pub fitted_formula: String,
    /// The fitted points: (sweep point, span, point, L, f₁, y, σ, fitted value).
    pub points: Vec<FittedPoint>,
}

/// A group whose fit failed (too few points, singular, …).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FailedGroup {
    pub quantity: String,
    pub factors: BTreeMap<String, String>,
    pub n_points: usize,
    pub error: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FittedPoint {
    pub sweep_point: u64,
    pub span: String,
    pub point: String,
    pub span_length_m: f64,
    pub f1_hz: f64,
    pub characteristic: f64,
    pub sigma: f64,
    pub fitted: f64,
}

/// `calibration_fit.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    pub form: String,
    pub formula: String,
    pub parameters: Vec<String>,
    pub start: Vec<f64>,
    /// What the fit's y, σ and variables are.
    pub definitions: BTreeMap<String, String>,
    pub by: Vec<String>,
    pub filters: BTreeMap<String, String>,
    pub groups: Vec<GroupFit>,
    /// Groups that could not be fitted (the command fails after writing the others).
    pub failed: Vec<FailedGroup>,
}

/// Fits the formula to every group of the study.
pub fn fit_study(study: &Study, opts: &CalibrateOptions) -> Result<FitReport> {
    let form_name = opts.form.clone().unwrap_or_else(|| "aashto".into());
    let (expr, mut start) = form(&form_name)?;
    for (name, v) in &opts.start {
        let k = expr.params.iter().position(|p| p == name).ok_or_else(|| {
            anyhow!(
                "--start {name}: `{}` has the parameters {}",
                expr.text,
                expr.params.join(", ")
            )
        })?;
        start[k] = *v;
    }
    let by: Vec<String> = match &opts.by {
        Some(b) => b.clone(),
        None => study.non_structural_factors(),
    };
    let by_idx: Vec<usize> = by
        .iter()
        .map(|b| study.factor_index(b, "--by"))
        .collect::<Result<_>>()?;
    let filt: Vec<(usize, String)> = opts
        .filters
        .iter()
        .map(|(f, v)| Ok((study.factor_index(f, "--where")?, v.clone())))
        .collect::<Result<_>>()?;
    for (k, v) in &filt {
        if !study.rows.iter().any(|r| &r.levels[*k] == v) {
            bail!(
                "--where {}={v}: no row has that level (levels: {})",
                study.factors[*k],
                study
                    .rows
                    .iter()
                    .map(|r| r.levels[*k].clone())
                    .collect::<BTreeSet<_>>()
                    .into_iter()
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }
    let rows: Vec<&Row> = study
        .rows
        .iter()
        .filter(|r| filt.iter().all(|(k, v)| &r.levels[*k] == v))
        .filter(|r| {
            opts.quantities
                .as_ref()
                .is_none_or(|q| q.contains(&r.quantity))
        })
        .collect();
    if rows.is_empty() {
        bail!("no rows left to fit (check --where and --quantity)");
    }
    // groups in order of first appearance
    let mut keys: Vec<(String, Vec<String>)> = Vec::new();
    for r in &rows {
        let k = (
            r.quantity.clone(),
            by_idx.iter().map(|&i| r.levels[i].clone()).collect(),
        );
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let mut groups = Vec::new();
    let mut failed = Vec::new();
    for (q, lv) in keys {
        let members: Vec<&&Row> = rows
            .iter()
            .filter(|r| r.quantity == q && by_idx.iter().zip(&lv).all(|(&i, l)| &r.levels[i] == l))
            .collect();
        let usable: Vec<&&Row> = members
            .iter()
            .copied()
            .filter(|r| r.characteristic.is_finite() && r.sigma() > 0.0 && r.sigma().is_finite())
            .collect();
        let pts: Vec<FitPoint> = usable
            .iter()
            .map(|r| FitPoint {
                x: Vars {
                    l: r.span_length_m,
                    f1: r.f1_hz,
                },
                y: r.characteristic,
                sigma: r.sigma(),
            })
            .collect();
        let label = format!(
            "{q}{}",
            by.iter()
                .zip(&lv)
                .map(|(f, l)| format!(", {f}={l}"))
                .collect::<String>()
        );
        let factors: BTreeMap<String, String> =
            by.iter().cloned().zip(lv.iter().cloned()).collect();
        // named forms try their extra starts unless the user gave start values
        let tries = if opts.start.is_empty() {
            starts(&form_name, &start, &pts)
        } else {
            vec![start.clone()]
        };
        let res = match fit_best(&expr, &pts, &tries) {
            Ok(r) => r,
            Err(e) => {
                failed.push(FailedGroup {
                    quantity: q.clone(),
                    factors,
                    n_points: pts.len(),
                    error: format!("fitting {label}: {e:#}"),
                });
                continue;
            }
        };
        let p = res.values();
        groups.push(GroupFit {
            quantity: q.clone(),
            factors,
            excluded_points: members.len() - usable.len(),
            fitted_formula: expr.with_values(&p),
            points: usable
                .iter()
                .zip(&pts)
                .map(|(r, q)| FittedPoint {
                    sweep_point: r.sweep_point,
                    span: r.span.clone(),
                    point: r.point.clone(),
                    span_length_m: r.span_length_m,
                    f1_hz: r.f1_hz,
                    characteristic: r.characteristic,
                    sigma: q.sigma,
                    fitted: expr.eval(q.x, &p),
                })
                .collect(),
            fit: res,
        });
    }
    Ok(FitReport {
        form: form_name,
        formula: expr.text.clone(),
        parameters: expr.params.clone(),
        start,
        definitions: [
            ("y".into(), "characteristic (1 + I): the characteristic_fractile of the best-fit distribution of each row (calibration.parquet)".into()),
            ("sigma".into(), "(ci_upper − ci_lower)/(2 z), z = Φ⁻¹((1 + ci_level)/2): the bootstrap interval as a normal standard error".into()),
            ("L".into(), "span_length_m (m)".into()),
            ("f1".into(), "f1_hz: first vertical bending frequency (Hz)".into()),
            ("std_error".into(), "from (JᵀWJ)⁻¹ with W = 1/σ² (absolute σ)".into()),
            ("std_error_scaled".into(), "std_error × √(χ²/dof)".into()),
        ]
        .into_iter()
        .collect(),
        by,
        filters: opts.filters.iter().cloned().collect(),
        groups,
        failed,
    })
}

/// Human-readable lines of a report (one per group).
pub fn describe(r: &FitReport) -> String {
    let mut s = format!("formula: 1 + I = {}\n", r.formula);
    for g in &r.groups {
        let f = g
            .factors
            .iter()
            .map(|(k, v)| format!(", {k}={v}"))
            .collect::<String>();
        let params = g
            .fit
            .parameters
            .iter()
            .map(|p| format!("{} = {:.5} ± {:.5}", p.name, p.value, p.std_error))
            .collect::<Vec<_>>()
            .join(", ");
        s += &format!(
            "  {}{f}: 1 + I = {}   [{params}; χ²/dof = {:.2} ({} points{})]\n",
            g.quantity,
            g.fitted_formula,
            g.fit.reduced_chi2,
            g.fit.n_points,
            if g.excluded_points > 0 {
                format!(", {} without interval left out", g.excluded_points)
            } else {
                String::new()
            }
        );
    }
    for f in &r.failed {
        s += &format!("  FAILED {}\n", f.error);
    }
    s
}

/// `wvb calibrate`: fits, writes calibration_fit.json and the plots; returns the report and
/// the files written.
pub fn run(dir: &Path, opts: &CalibrateOptions) -> Result<(FitReport, Vec<PathBuf>)> {
    let study = Study::load(dir)?;
    let report = fit_study(&study, opts)?;
    let path = dir.join(FIT_FILE);
    crate::shared::fsio::write_atomic(&path, serde_json::to_string_pretty(&report)?.as_bytes())?;
    let mut files = vec![path];
    files.extend(super::plot::write(&study, &report, opts.rail)?);
    Ok((report, files))
}

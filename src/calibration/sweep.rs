//! The `[sweep]` section: named factors that vary scenario keys, expanded into points.
//!
//! A sweep point is the base scenario (the file without its `[sweep]` section, or the file named
//! by `sweep.base`) with the point's level of every factor written into it by TOML key-path
//! edits, so any scenario key can be swept (`bridge.family.span`, `roughness.a`,
//! `traffic.speed_mps`, `wind.mean_speed_mps`, …) and each point is an ordinary scenario: run as
//! its own campaign it gives the same tables as the sweep (tested).
//!
//! ```toml
//! [sweep]
//! design = "grid"                 # full factorial (first factor slowest), or "list" (zipped)
//! out = "results/my_study"        # default results/<scenario name>
//! [[sweep.factors]]
//! name = "L"                      # column name in calibration.parquet
//! key = "bridge.family.span"      # scenario key path
//! range = { from = 20.0, to = 120.0, step = 10.0 }   # or values = [...], or n = 11 instead of step
//! [[sweep.factors]]
//! name = "roughness"
//! key = "roughness.a"
//! values = [16e-6, 64e-6]
//! labels = ["good", "average"]    # default: the values
//! # or several keys per level: patches = [{ traffic.speed_mps = 22.2, roughness.a = 16e-6 }, …]
//! ```

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use serde::{Deserialize, Serialize};

use crate::scenario::Scenario;

/// Most points a sweep may expand to.
pub const MAX_POINTS: usize = 10_000;

/// Columns of calibration.parquet a factor may not be named after.
pub const RESERVED_NAMES: &[&str] = &[
    "sweep_point",
    "sweep_label",
    "span",
    "point",
    "quantity",
    "span_length_m",
    "f1_hz",
    "n",
    "n_excluded",
    "mean",
    "std",
    "p95",
    "best_fit",
    "characteristic_fractile",
    "characteristic",
    "ci_lower",
    "ci_upper",
    "ci_level",
    "mean_axles_per_vehicle",
    "determinant_length_m",
    "samples",
    "cpu_s_per_sample",
    "aashto_1996",
    "aashto_lrfd",
    "jtg_d60_2004",
    "ohbdc_1983",
    "ohbdc_1991",
    "en1991_2_phi2",
    "en1991_2_phi3",
];

/// Full factorial or listed (zipped) design.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Design {
    #[default]
    Grid,
    List,
}

/// `range = { from, to, step }` or `{ from, to, n }` (inclusive of `to`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeSpec {
    pub from: toml::Value,
    pub to: toml::Value,
    pub step: Option<toml::Value>,
    pub n: Option<usize>,
}

/// One `[[sweep.factors]]` entry as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FactorSpec {
    pub name: String,
    /// Scenario key path (`bridge.family.span`); the root of the patches when given with them.
    pub key: Option<String>,
    pub values: Option<Vec<toml::Value>>,
    pub range: Option<RangeSpec>,
    /// Tables merged into the scenario (at `key`, or at the root), one per level.
    pub patches: Option<Vec<toml::Table>>,
    pub labels: Option<Vec<String>>,
}

/// The `[sweep]` section as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Base scenario file (relative to the sweep file) when the sweep file holds only `[sweep]`;
    /// a `[sweep]` section of the base is ignored.
    pub base: Option<PathBuf>,
    #[serde(default)]
    pub design: Design,
    /// Output directory (default results/<scenario name>), relative to the working directory.
    pub out: Option<PathBuf>,
    pub factors: Vec<FactorSpec>,
}

/// What a level does to the scenario.
#[derive(Debug, Clone, PartialEq)]
pub enum Edit {
    /// Replace the value at a key path.
    Set(Vec<String>, toml::Value),
    /// Merge a table at a key path (empty path: the root).
    Merge(Vec<String>, toml::Table),
}

/// One level of a factor.
#[derive(Debug, Clone, PartialEq)]
pub struct Level {
    pub label: String,
    pub edit: Edit,
}

/// A factor with its levels.
#[derive(Debug, Clone, PartialEq)]
pub struct Factor {
    pub name: String,
    /// The key path it edits (for messages; "" for root patches).
    pub key: String,
    pub levels: Vec<Level>,
}

/// One point of the sweep: a level index per factor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepPoint {
    pub index: usize,
    /// `L=20, roughness=good`.
    pub label: String,
    /// Directory name under `points/`: `000_L-20_roughness-good`.
    pub dir: String,
    /// Factor name → level label, in factor order.
    pub levels: Vec<(String, String)>,
    #[serde(skip)]
    pub level_index: Vec<usize>,
}

/// A parsed and expanded sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The sweep file (for messages) and the directory the base scenario's paths resolve against.
    pub origin: String,
    pub base_dir: PathBuf,
    /// The base scenario's name.
    pub name: String,
    pub design: Design,
    pub factors: Vec<Factor>,
    pub points: Vec<SweepPoint>,
    /// Output directory of the sweep.
    pub out: PathBuf,
    base: toml::Table,
}

/// Only the `[sweep]` section of a file (other keys are the scenario's).
#[derive(Deserialize)]
struct SweepSection {
    sweep: Option<SweepSpec>,
}

impl Sweep {
    /// Reads a scenario file with a `[sweep]` section (or a sweep file naming its `base`).
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read sweep {}", path.display()))?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::parse(&text, &path.display().to_string(), &dir)
    }

    /// Parses sweep text; `origin` names it in errors, `dir` resolves `sweep.base`.
    pub fn parse(text: &str, origin: &str, dir: &Path) -> Result<Self> {
        let section: SweepSection =
            toml::from_str(text).map_err(|e| anyhow!("{origin}: [sweep]: {e}"))?;
        let spec = section.sweep.ok_or_else(|| {
            anyhow!("{origin}: no [sweep] section: add `[sweep]` with `[[sweep.factors]]` (name, key, values) — see docs/calibration.md")
        })?;
        let mut base: toml::Table = toml::from_str(text).map_err(|e| anyhow!("{origin}: {e}"))?;
        base.remove("sweep");
        let (base, base_dir, base_origin) = match &spec.base {
            None => (base, dir.to_path_buf(), origin.to_string()),
            Some(p) => {
                if let Some(k) = base.keys().next() {
                    bail!("{origin}: a sweep file with `sweep.base` holds only [sweep], but it also has `{k}`: move the scenario keys into {}", p.display());
                }
                let path = dir.join(p);
                let t = std::fs::read_to_string(&path).with_context(|| {
                    format!("{origin}: sweep.base: cannot read {}", path.display())
                })?;
                let mut b: toml::Table =
                    toml::from_str(&t).map_err(|e| anyhow!("{}: {e}", path.display()))?;
                // a base that is itself a sweep lends its scenario, not its factors
                b.remove("sweep");
                let d = path.parent().map(Path::to_path_buf).unwrap_or_default();
                (b, d, path.display().to_string())
            }
        };
        let name = match base.get("name") {
            Some(toml::Value::String(s)) => s.clone(),
            _ => bail!("{base_origin}: the base scenario has no `name = \"…\"`"),
        };
        let factors = spec
            .factors
            .iter()
            .enumerate()
            .map(|(i, f)| expand_factor(i, f))
            .collect::<Result<Vec<_>>>()
            .map_err(|e| anyhow!("{origin}: {e}"))?;
        check_names(&factors).map_err(|e| anyhow!("{origin}: {e}"))?;
        let points = expand_points(&factors, spec.design).map_err(|e| anyhow!("{origin}: {e}"))?;
        let out = spec
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("results").join(&name));
        let sweep = Self {
            origin: origin.to_string(),
            base_dir,
            name,
            design: spec.design,
            factors,
            points,
            out,
            base,
        };
        // every point must be a valid scenario before anything runs
        for k in 0..sweep.points.len() {
            sweep.point_scenario(k)?;
        }
        Ok(sweep)
    }

    /// The TOML table of point `k`: the base with every factor's level applied.
    pub fn point_table(&self, k: usize) -> Result<toml::Table> {
        let p = self.points.get(k).ok_or_else(|| {
            anyhow!(
                "sweep point {k} does not exist: the sweep has {} points (0..{})",
                self.points.len(),
                self.points.len()
            )
        })?;
        let mut t = self.base.clone();
        for (f, &li) in self.factors.iter().zip(&p.level_index) {
            apply(&mut t, &f.levels[li].edit).map_err(|e| {
                anyhow!(
                    "{}: sweep factor `{}` (point {k}, {}): {e}",
                    self.origin,
                    f.name,
                    p.label
                )
            })?;
        }
        Ok(t)
    }

    /// The scenario text of point `k` (valid in the base scenario's directory).
    pub fn point_toml(&self, k: usize) -> Result<String> {
        toml::to_string(&self.point_table(k)?)
            .map_err(|e| anyhow!("cannot serialise sweep point {k}: {e}"))
    }

    /// The scenario of point `k`, validated; its relative paths resolve against the base's dir.
    pub fn point_scenario(&self, k: usize) -> Result<Scenario> {
        let text = self.point_toml(k)?;
        let p = &self.points[k];
        let keys: Vec<String> = self
            .factors
            .iter()
            .zip(&p.level_index)
            .map(|(f, &li)| edit_summary(&f.levels[li].edit))
            .collect();
        let origin = format!(
            "{} (sweep point {k}: {}; sets {})",
            self.origin,
            p.label,
            keys.join(", ")
        );
        let mut s = Scenario::parse(&text, &origin)?;
        s.base_dir = self.base_dir.clone();
        Ok(s)
    }

    /// The directory of point `k`'s campaign.
    pub fn point_dir(&self, k: usize) -> PathBuf {
        self.out.join("points").join(&self.points[k].dir)
    }

    /// Factor names, in order.
    pub fn factor_names(&self) -> Vec<String> {
        self.factors.iter().map(|f| f.name.clone()).collect()
    }
}

/// `key = value` or `key = {…}` of an edit, for messages.
fn edit_summary(e: &Edit) -> String {
    match e {
        Edit::Set(path, v) => format!("{} = {v}", path.join(".")),
        Edit::Merge(path, t) => {
            let inner = toml::Value::Table(t.clone()).to_string();
            let inner = inner.trim().replace('\n', "; ");
            if path.is_empty() {
                format!("{{{inner}}}")
            } else {
                format!("{} ← {{{inner}}}", path.join("."))
            }
        }
    }
}

fn key_path(what: &str, key: &str) -> Result<Vec<String>> {
    let segs: Vec<String> = key.split('.').map(str::to_string).collect();
    if segs.iter().any(|s| {
        s.is_empty()
            || !s
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    }) {
        bail!("{what}: key `{key}` is not a dotted key path like `bridge.family.span`");
    }
    match segs[0].as_str() {
        "sweep" => bail!("{what}: key `{key}`: a sweep cannot edit its own [sweep] section"),
        "campaign" if segs.get(1).map(String::as_str) == Some("out") => {
            bail!("{what}: key `{key}`: the sweep places every point in its own directory (OUT/points/…); set `sweep.out` instead")
        }
        _ => {}
    }
    Ok(segs)
}

/// Label of a level value: numbers in their shortest form, strings as they are, arrays joined.
fn value_label(v: &toml::Value) -> Option<String> {
    Some(match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Float(x) => format!("{x}"),
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::Array(a) => a
            .iter()
            .map(value_label)
            .collect::<Option<Vec<_>>>()?
            .join("-"),
        _ => return None,
    })
}

/// x rounded to 12 significant digits (so 0.1·3 is 0.3).
fn round12(x: f64) -> f64 {
    format!("{x:.11e}").parse().unwrap_or(x)
}

fn range_values(what: &str, r: &RangeSpec) -> Result<Vec<toml::Value>> {
    use toml::Value as V;
    let num = |k: &str, v: &V| -> Result<f64> {
        match v {
            V::Integer(i) => Ok(*i as f64),
            V::Float(x) if x.is_finite() => Ok(*x),
            _ => bail!("{what}: range.{k} must be a number, got {v}"),
        }
    };
    let (a, b) = (num("from", &r.from)?, num("to", &r.to)?);
    let integers = matches!((&r.from, &r.to), (V::Integer(_), V::Integer(_)))
        && r.step.as_ref().is_none_or(|s| matches!(s, V::Integer(_)));
    let xs: Vec<f64> = match (&r.step, r.n) {
        (Some(_), Some(_)) => bail!("{what}: range: give `step` or `n`, not both"),
        (None, None) => {
            bail!("{what}: range needs `step` (e.g. step = 10.0) or `n` (number of values)")
        }
        (Some(s), None) => {
            let h = num("step", s)?;
            if !(h > 0.0) || b < a {
                bail!("{what}: range needs from ≤ to and a positive step, got from = {a}, to = {b}, step = {h}");
            }
            let count = ((b - a) / h + 1e-9).floor() as usize + 1;
            if count > MAX_POINTS {
                bail!("{what}: range gives {count} values (limit {MAX_POINTS})");
            }
            (0..count).map(|k| round12(a + k as f64 * h)).collect()
        }
        (None, Some(n)) => {
            if n == 0 || n > MAX_POINTS {
                bail!("{what}: range.n must be in 1..={MAX_POINTS}, got {n}");
            }
            if n == 1 {
                vec![a]
            } else {
                (0..n)
                    .map(|k| round12(a + (b - a) * k as f64 / (n - 1) as f64))
                    .collect()
            }
        }
    };
    Ok(xs
        .into_iter()
        .map(|x| {
            if integers && x.fract() == 0.0 {
                V::Integer(x as i64)
            } else {
                V::Float(x)
            }
        })
        .collect())
}

fn expand_factor(i: usize, f: &FactorSpec) -> Result<Factor> {
    let what = format!("sweep.factors[{i}] (`{}`)", f.name);
    let given = [f.values.is_some(), f.range.is_some(), f.patches.is_some()]
        .iter()
        .filter(|b| **b)
        .count();
    if given != 1 {
        bail!("{what}: give exactly one of `values`, `range` or `patches`, found {given}");
    }
    let path = match &f.key {
        Some(k) => key_path(&what, k)?,
        None if f.patches.is_some() => vec![],
        None => bail!("{what}: `key` is missing: name the scenario key the factor sets, e.g. key = \"bridge.family.span\""),
    };
    let edits: Vec<Edit> = if let Some(p) = &f.patches {
        if path.is_empty() {
            for k in p.iter().flat_map(|t| t.keys()) {
                key_path(&what, k)?;
            }
        }
        p.iter()
            .map(|t| Edit::Merge(path.clone(), t.clone()))
            .collect()
    } else {
        let vals = match (&f.values, &f.range) {
            (Some(v), _) => v.clone(),
            (_, Some(r)) => range_values(&what, r)?,
            _ => unreachable!(),
        };
        vals.into_iter()
            .map(|v| Edit::Set(path.clone(), v))
            .collect()
    };
    if edits.is_empty() {
        bail!("{what}: no levels: give at least one value");
    }
    let labels: Vec<String> = match &f.labels {
        Some(l) => {
            if l.len() != edits.len() {
                bail!(
                    "{what}: {} labels for {} levels: give one label per level",
                    l.len(),
                    edits.len()
                );
            }
            l.clone()
        }
        None => edits
            .iter()
            .map(|e| match e {
                Edit::Set(_, v) => value_label(v),
                Edit::Merge(..) => None,
            })
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| anyhow!("{what}: levels that are tables need `labels = [\"…\", …]`"))?,
    };
    for (k, l) in labels.iter().enumerate() {
        if l.trim().is_empty() {
            bail!("{what}: label {k} is empty");
        }
        if labels[..k].contains(l) {
            bail!("{what}: the label `{l}` is used twice: levels need distinct labels");
        }
    }
    Ok(Factor {
        name: f.name.clone(),
        key: f.key.clone().unwrap_or_default(),
        levels: labels
            .into_iter()
            .zip(edits)
            .map(|(label, edit)| Level { label, edit })
            .collect(),
    })
}

fn check_names(factors: &[Factor]) -> Result<()> {
    if factors.is_empty() {
        bail!("[sweep] has no factors: add `[[sweep.factors]]` with name, key and values");
    }
    for (i, f) in factors.iter().enumerate() {
        let ok = !f.name.is_empty()
            && f.name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_')
            && !f.name.starts_with(|c: char| c.is_ascii_digit());
        if !ok {
            bail!("sweep.factors[{i}].name `{}` must be a column name (letters, digits, _; not starting with a digit)", f.name);
        }
        if RESERVED_NAMES.contains(&f.name.as_str()) {
            bail!("sweep.factors[{i}].name `{}` is a column of calibration.parquet: choose another name", f.name);
        }
        if factors[..i].iter().any(|g| g.name == f.name) {
            bail!("sweep.factors: the name `{}` is used twice", f.name);
        }
    }
    Ok(())
}

fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn expand_points(factors: &[Factor], design: Design) -> Result<Vec<SweepPoint>> {
    let sizes: Vec<usize> = factors.iter().map(|f| f.levels.len()).collect();
    let combos: Vec<Vec<usize>> = match design {
        Design::List => {
            if let Some(f) = factors.iter().find(|f| f.levels.len() != sizes[0]) {
                bail!("design = \"list\" pairs the k-th levels of all factors, but `{}` has {} levels and `{}` {}: give every factor the same number of levels, or use design = \"grid\"", factors[0].name, sizes[0], f.name, f.levels.len());
            }
            (0..sizes[0]).map(|k| vec![k; factors.len()]).collect()
        }
        Design::Grid => {
            let total = sizes
                .iter()
                .try_fold(1usize, |a, &s| a.checked_mul(s))
                .filter(|&t| t <= MAX_POINTS)
                .ok_or_else(|| {
                    anyhow!(
                        "the grid has more than {MAX_POINTS} points ({}): use fewer levels or design = \"list\"",
                        sizes
                            .iter()
                            .map(|s| s.to_string())
                            .collect::<Vec<_>>()
                            .join(" × ")
                    )
                })?;
            (0..total)
                .map(|mut k| {
                    let mut idx = vec![0; sizes.len()];
                    for j in (0..sizes.len()).rev() {
                        idx[j] = k % sizes[j];
                        k /= sizes[j];
                    }
                    idx
                })
                .collect()
        }
    };
    let width = combos.len().saturating_sub(1).to_string().len().max(3);
    Ok(combos
        .into_iter()
        .enumerate()
        .map(|(index, level_index)| {
            let levels: Vec<(String, String)> = factors
                .iter()
                .zip(&level_index)
                .map(|(f, &li)| (f.name.clone(), f.levels[li].label.clone()))
                .collect();
            let label = levels
                .iter()
                .map(|(n, l)| format!("{n}={l}"))
                .collect::<Vec<_>>()
                .join(", ");
            let dir = format!(
                "{index:0width$}_{}",
                levels
                    .iter()
                    .map(|(n, l)| format!("{}-{}", sanitize(n), sanitize(l)))
                    .collect::<Vec<_>>()
                    .join("_")
            );
            SweepPoint {
                index,
                label,
                dir,
                levels,
                level_index,
            }
        })
        .collect())
}

fn type_name(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a float",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a date-time",
        toml::Value::Array(_) => "an array",
        toml::Value::Table(_) => "a table",
    }
}

/// The table at `path` (created when missing).
fn table_at<'a>(root: &'a mut toml::Table, path: &[String]) -> Result<&'a mut toml::Table> {
    let mut t = root;
    for (i, seg) in path.iter().enumerate() {
        let v = t
            .entry(seg.clone())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        t = match v {
            toml::Value::Table(inner) => inner,
            other => bail!(
                "`{}` is {} in the scenario, not a table, so `{}` cannot be set inside it",
                path[..=i].join("."),
                type_name(other),
                path.join(".")
            ),
        };
    }
    Ok(t)
}

fn merge(dst: &mut toml::Table, src: &toml::Table) {
    for (k, v) in src {
        match (dst.get_mut(k), v) {
            (Some(toml::Value::Table(d)), toml::Value::Table(s)) => merge(d, s),
            _ => {
                dst.insert(k.clone(), v.clone());
            }
        }
    }
}

/// Applies one edit to a scenario table.
pub fn apply(t: &mut toml::Table, e: &Edit) -> Result<()> {
    match e {
        Edit::Set(path, v) => {
            let (leaf, parents) = path.split_last().ok_or_else(|| anyhow!("empty key path"))?;
            table_at(t, parents)?.insert(leaf.clone(), v.clone());
        }
        Edit::Merge(path, src) => merge(table_at(t, path)?, src),
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
name = "b"
[bridge]
lanes = [0.0]
[bridge.family]
kind = "concrete_box"
span = 30.0
width = 10.0
[solver]
dt = 0.005
"#;

    fn sweep(extra: &str) -> Result<Sweep> {
        Sweep::parse(&format!("{BASE}\n{extra}"), "t.toml", Path::new("."))
    }

    #[test]
    fn grid_and_list_expansion() {
        let s = sweep(
            r#"
[sweep]
[[sweep.factors]]
name = "L"
key = "bridge.family.span"
range = { from = 20.0, to = 40.0, step = 10.0 }
[[sweep.factors]]
name = "spans"
key = "bridge.family.n_spans"
values = [1, 2]
"#,
        )
        .unwrap();
        assert_eq!(s.points.len(), 6);
        assert_eq!(s.points[1].label, "L=20, spans=2");
        assert_eq!(s.points[5].dir, "005_L-40_spans-2");
        let t = s.point_table(3).unwrap();
        assert_eq!(t["bridge"]["family"]["span"].as_float(), Some(30.0));
        assert_eq!(t["bridge"]["family"]["n_spans"].as_integer(), Some(2));
        let s = sweep(
            r#"
[sweep]
design = "list"
[[sweep.factors]]
name = "L"
key = "bridge.family.span"
values = [20.0, 30.0]
[[sweep.factors]]
name = "speed"
patches = [{ solver.dt = 0.004 }, { solver.dt = 0.003 }]
labels = ["a", "b"]
"#,
        )
        .unwrap();
        assert_eq!(s.points.len(), 2);
        let t = s.point_table(1).unwrap();
        assert_eq!(t["solver"]["dt"].as_float(), Some(0.003));
        assert_eq!(t["bridge"]["family"]["kind"].as_str(), Some("concrete_box"));
    }

    #[test]
    fn range_rounding_and_integers() {
        let r = RangeSpec {
            from: toml::Value::Float(0.1),
            to: toml::Value::Float(0.3),
            step: Some(toml::Value::Float(0.1)),
            n: None,
        };
        let v = range_values("x", &r).unwrap();
        assert_eq!(v, vec![0.1.into(), 0.2.into(), 0.3.into()]);
        let r = RangeSpec {
            from: 1.into(),
            to: 3.into(),
            step: None,
            n: Some(3),
        };
        assert_eq!(
            range_values("x", &r).unwrap(),
            vec![1.into(), 2.into(), 3.into()]
        );
    }

    fn err(extra: &str) -> String {
        format!("{:#}", sweep(extra).unwrap_err())
    }

    #[test]
    fn bad_input_names_the_key() {
        let e = err("[sweep]\n[[sweep.factors]]\nname = \"L\"\nkey = \"bridge.family.spam\"\nvalues = [1.0]\n");
        assert!(e.contains("spam") && e.contains("sweep point 0"), "{e}");
        let e = err(
            "[sweep]\n[[sweep.factors]]\nname = \"L\"\nkey = \"bridge.lanes.x\"\nvalues = [1.0]\n",
        );
        assert!(e.contains("`bridge.lanes` is an array"), "{e}");
        let e = err("[sweep]\n[[sweep.factors]]\nname = \"L\"\nvalues = [1.0]\n");
        assert!(e.contains("`key` is missing"), "{e}");
        let e = err(
            "[sweep]\n[[sweep.factors]]\nname = \"mean\"\nkey = \"solver.dt\"\nvalues = [0.001]\n",
        );
        assert!(e.contains("column of calibration.parquet"), "{e}");
        let e = err("[sweep]\n[[sweep.factors]]\nname = \"a\"\nkey = \"solver.dt\"\nvalues = [0.001, 0.002]\nlabels = [\"x\"]\n");
        assert!(e.contains("1 labels for 2 levels"), "{e}");
        let e = err("[sweep]\ndesign = \"list\"\n[[sweep.factors]]\nname = \"a\"\nkey = \"solver.dt\"\nvalues = [0.001, 0.002]\n[[sweep.factors]]\nname = \"b\"\nkey = \"bridge.family.span\"\nvalues = [20.0]\n");
        assert!(e.contains("same number of levels"), "{e}");
        let e = err("[sweep]\nfactors = []\n");
        assert!(e.contains("no factors"), "{e}");
        let e =
            err("[sweep]\n[[sweep.factors]]\nname = \"a\"\nkey = \"solver.dt\"\nvalues = [-1.0]\n");
        assert!(
            e.contains("solver.dt") && e.contains("sweep point 0"),
            "{e}"
        );
        let e = err("[sweep]\nspam = 1\n[[sweep.factors]]\nname = \"a\"\nkey = \"solver.dt\"\nvalues = [0.001]\n");
        assert!(e.contains("spam"), "{e}");
    }
}

//! `calibration.parquet`: one row per sweep point × span × response point × quantity with the
//! point's factor levels, the code inputs (L, L_Φ, f₁, axles), the statistics of (1 + I) from
//! the point's `fits.parquet` (best-fit row: n, mean, std, p95, characteristic value and its
//! bootstrap interval) and the (1 + I) of every design code wvb knows.

use anyhow::{anyhow, Context, Result};

use super::curves::{CodeCurve, CodeInputs};
use super::sweep::Sweep;
use crate::campaign::aggregate::Manifest;
use crate::campaign::Campaign;

use crate::output::table::{read_parquet, Column, Table};
use crate::stats::codes;

/// The columns of the table, filled point by point.
#[derive(Default)]
pub struct Rows {
    sweep_point: Vec<u64>,
    sweep_label: Vec<String>,
    factors: Vec<Vec<String>>,
    span: Vec<String>,
    point: Vec<String>,
    quantity: Vec<String>,
    span_length_m: Vec<f64>,
    determinant_length_m: Vec<f64>,
    f1_hz: Vec<f64>,
    mean_axles: Vec<f64>,
    samples: Vec<u64>,
    cpu_s: Vec<f64>,
    n: Vec<u64>,
    n_excluded: Vec<u64>,
    mean: Vec<f64>,
    std: Vec<f64>,
    p95: Vec<f64>,
    best_fit: Vec<String>,
    fractile: Vec<f64>,
    characteristic: Vec<f64>,
    ci_lower: Vec<f64>,
    ci_upper: Vec<f64>,
    ci_level: Vec<f64>,
    codes: Vec<Vec<f64>>,
}

impl Rows {
    /// Adds the rows of finished point `k` (campaign `c`, already checked complete).
    pub fn add_point(&mut self, sweep: &Sweep, k: usize, c: &Campaign) -> Result<()> {
        let dir = sweep.point_dir(k);
        let ctx = || {
            format!(
                "sweep point {k} ({}) in {}",
                sweep.points[k].label,
                dir.display()
            )
        };
        let fits = read_parquet(&dir.join("fits.parquet")).with_context(ctx)?;
        let code = read_parquet(&dir.join("codes.parquet")).with_context(ctx)?;
        let man: Manifest =
            serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json"))?)
                .with_context(ctx)?;
        let (fspan, fpoint, fq, fdist) = (
            fits.strs("span")?,
            fits.strs("point")?,
            fits.strs("quantity")?,
            fits.strs("distribution")?,
        );
        let best = fits.bools("best").with_context(ctx)?;
        let fnum = |name: &str| fits.numbers(name).with_context(ctx);
        let (f_mean, f_std, f_p95, f_frac, f_char, f_lo, f_hi, f_lvl) = (
            fnum("mean")?,
            fnum("std")?,
            fnum("p95")?,
            fnum("characteristic_fractile")?,
            fnum("characteristic")?,
            fnum("ci_lower")?,
            fnum("ci_upper")?,
            fnum("ci_level")?,
        );
        // counts (u32 or u64 columns) as integers
        let count = |name: &str| -> Result<Vec<u64>> {
            Ok(fnum(name)?.iter().map(|&x| x as u64).collect())
        };
        let (f_n, f_excl) = (count("n")?, count("n_excluded")?);
        let (cspan, cpoint, cq) = (
            code.strs("span")?,
            code.strs("point")?,
            code.strs("quantity")?,
        );
        let (c_len, c_f1, c_axles) = (
            code.numbers("span_length_m")?,
            code.numbers("f1_hz")?,
            code.numbers("mean_axles_per_vehicle")?,
        );
        for i in 0..cspan.len() {
            let fi = (0..fspan.len()).find(|&j| {
                best[j] && fspan[j] == cspan[i] && fpoint[j] == cpoint[i] && fq[j] == cq[i]
            });
            // EN 1991-2 determinant length from the girder's spans (one span: L itself)
            let spans = c.scenario.bridge.determinant_spans(c_len[i])?;
            let l_phi = codes::eurocode_determinant_length(&spans).map_err(|e| anyhow!("{e}"))?;
            let inputs = CodeInputs {
                span_m: c_len[i],
                f1_hz: c_f1[i],
                mean_axles: c_axles[i],
                determinant_length_m: l_phi,
            };
            self.sweep_point.push(k as u64);
            self.sweep_label.push(sweep.points[k].label.clone());
            if self.factors.is_empty() {
                self.factors = vec![vec![]; sweep.factors.len()];
            }
            for (col, (_, label)) in self.factors.iter_mut().zip(&sweep.points[k].levels) {
                col.push(label.clone());
            }
            self.span.push(cspan[i].clone());
            self.point.push(cpoint[i].clone());
            self.quantity.push(cq[i].clone());
            self.span_length_m.push(c_len[i]);
            self.determinant_length_m.push(l_phi);
            self.f1_hz.push(c_f1[i]);
            self.mean_axles.push(c_axles[i]);
            self.samples.push(man.samples);
            self.cpu_s.push(man.cpu_per_sample());
            let pick = |v: &[f64]| fi.map_or(f64::NAN, |j| v[j]);
            self.n.push(fi.map_or(0, |j| f_n[j]));
            self.n_excluded.push(fi.map_or(0, |j| f_excl[j]));
            self.mean.push(pick(&f_mean));
            self.std.push(pick(&f_std));
            self.p95.push(pick(&f_p95));
            self.best_fit
                .push(fi.map_or(String::new(), |j| fdist[j].clone()));
            self.fractile.push(pick(&f_frac));
            self.characteristic.push(pick(&f_char));
            self.ci_lower.push(pick(&f_lo));
            self.ci_upper.push(pick(&f_hi));
            self.ci_level.push(pick(&f_lvl));
            if self.codes.is_empty() {
                self.codes = vec![vec![]; CodeCurve::ALL.len()];
            }
            for (col, code) in self.codes.iter_mut().zip(CodeCurve::ALL) {
                col.push(code.value(&inputs).with_context(ctx)?);
            }
        }
        Ok(())
    }

    /// The table, with one column per factor after `sweep_label`.
    pub fn into_table(self, sweep: &Sweep) -> Result<Table> {
        let n = self.sweep_point.len();
        let mut t = Table::new()
            .with("sweep_point", Column::U64(self.sweep_point))
            .with("sweep_label", Column::Str(self.sweep_label));
        let mut factors = self.factors;
        factors.resize(sweep.factors.len(), vec![]);
        for (f, col) in sweep.factors.iter().zip(factors) {
            t.push(&f.name, Column::Str(col));
        }
        let mut t = t
            .with("span", Column::Str(self.span))
            .with("point", Column::Str(self.point))
            .with("quantity", Column::Str(self.quantity))
            .with("span_length_m", Column::F64(self.span_length_m))
            .with(
                "determinant_length_m",
                Column::F64(self.determinant_length_m),
            )
            .with("f1_hz", Column::F64(self.f1_hz))
            .with("mean_axles_per_vehicle", Column::F64(self.mean_axles))
            .with("samples", Column::U64(self.samples))
            .with("cpu_s_per_sample", Column::F64(self.cpu_s))
            .with("n", Column::U64(self.n))
            .with("n_excluded", Column::U64(self.n_excluded))
            .with("mean", Column::F64(self.mean))
            .with("std", Column::F64(self.std))
            .with("p95", Column::F64(self.p95))
            .with("best_fit", Column::Str(self.best_fit))
            .with("characteristic_fractile", Column::F64(self.fractile))
            .with("characteristic", Column::F64(self.characteristic))
            .with("ci_lower", Column::F64(self.ci_lower))
            .with("ci_upper", Column::F64(self.ci_upper))
            .with("ci_level", Column::F64(self.ci_level));
        let mut codes = self.codes;
        codes.resize(CodeCurve::ALL.len(), vec![]);
        for (code, col) in CodeCurve::ALL.iter().zip(codes) {
            t.push(code.column(), Column::F64(col));
        }
        debug_assert!(t.columns.iter().all(|(_, c)| c.len() == n));
        Ok(t)
    }
}

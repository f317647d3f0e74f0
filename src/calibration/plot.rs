//! Plots of a calibration study (PNG and SVG, the campaign report's style and helpers), per
//! quantity, into `DIR/report/`:
//! - `L_<quantity>`: characteristic (1 + I) with its bootstrap interval against the span length,
//!   one colour per fit group, the fitted formula, AASHTO 1996 (a curve of L), LRFD and OHBDC 1991
//!   (constants), the frequency-based codes as markers at each point's f₁;
//! - `f1_<quantity>`: the same against f₁, with JTG D60 and OHBDC 1983 as curves of f₁;
//! - `ratio_<quantity>`: simulated characteristic / code value for every code, against L.

use std::path::PathBuf;

use anyhow::Result;
use plotters::coord::Shift;
use plotters::element::{Drawable, PointCollection};
use plotters::prelude::*;

use super::calibrate::{FitReport, Row, Study};
use super::curves::{CodeCurve, CodeInputs, Variable};
use super::expr::{Expr, Vars};
use crate::output::report::{range, register_font, save_png_svg, Figure, PlotResult, COLORS};

/// Colours of the codes (the tab10 palette after the five of the groups; black for AASHTO 1996).
fn code_color(c: CodeCurve) -> RGBColor {
    match c {
        CodeCurve::Aashto1996 => RGBColor(0, 0, 0),
        CodeCurve::AashtoLrfd => RGBColor(127, 127, 127),
        CodeCurve::JtgD60 => RGBColor(140, 86, 75),
        CodeCurve::Ohbdc1983 => RGBColor(227, 119, 194),
        CodeCurve::Ohbdc1991 => RGBColor(23, 190, 207),
        CodeCurve::En1991Phi2 => RGBColor(188, 189, 34),
        CodeCurve::En1991Phi3 => RGBColor(110, 110, 20),
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Span,
    Frequency,
    Ratio,
}

struct StudyPlot<'a> {
    kind: Kind,
    quantity: &'a str,
    /// Rows of the quantity with their fit group (None: not fitted).
    rows: Vec<(&'a Row, Option<usize>)>,
    report: &'a FitReport,
    expr: &'a Expr,
    codes: Vec<CodeCurve>,
}

/// The fit group a row belongs to.
fn group_of(study: &Study, report: &FitReport, r: &Row) -> Option<usize> {
    report.groups.iter().position(|g| {
        g.quantity == r.quantity
            && g.factors.iter().all(|(f, l)| {
                study
                    .factors
                    .iter()
                    .position(|n| n == f)
                    .is_some_and(|k| &r.levels[k] == l)
            })
            && g.points
                .iter()
                .any(|p| p.sweep_point == r.sweep_point && p.span == r.span && p.point == r.point)
    })
}

/// Writes the three plots of every quantity; returns the files.
pub fn write(study: &Study, report: &FitReport, rail: bool) -> Result<Vec<PathBuf>> {
    register_font()?;
    let out = study.dir.join("report");
    std::fs::create_dir_all(&out)?;
    let expr = Expr::parse(&report.formula)?;
    let codes: Vec<CodeCurve> = CodeCurve::ALL
        .into_iter()
        .filter(|c| rail || !c.rail())
        .collect();
    let mut quantities: Vec<&str> = Vec::new();
    for r in &study.rows {
        if !quantities.contains(&r.quantity.as_str()) {
            quantities.push(&r.quantity);
        }
    }
    let mut files = Vec::new();
    for q in quantities {
        let rows: Vec<(&Row, Option<usize>)> = study
            .rows
            .iter()
            .filter(|r| r.quantity == q)
            .map(|r| (r, group_of(study, report, r)))
            .collect();
        for (kind, name, size) in [
            (Kind::Span, "L", (900, 560)),
            (Kind::Frequency, "f1", (900, 560)),
            (Kind::Ratio, "ratio", (900, 560)),
        ] {
            let fig = StudyPlot {
                kind,
                quantity: q,
                rows: rows.clone(),
                report,
                expr: &expr,
                codes: codes.clone(),
            };
            let stem = out.join(format!("{name}_{q}"));
            files.extend(save_png_svg(&fig, &stem, size)?);
        }
    }
    Ok(files)
}

fn inputs(r: &Row, x: f64, kind: Kind) -> CodeInputs {
    // a smooth curve of the plotted variable (span or frequency) with the row's other inputs;
    // axle- and L_Φ-based codes are never drawn as curves of x (`StudyPlot::smooth`)
    CodeInputs {
        span_m: if kind == Kind::Span {
            x
        } else {
            r.span_length_m
        },
        f1_hz: if kind == Kind::Frequency { x } else { r.f1_hz },
        mean_axles: 0.0,
        determinant_length_m: r.span_length_m,
    }
}

impl StudyPlot<'_> {
    fn x(&self, r: &Row) -> f64 {
        match self.kind {
            Kind::Frequency => r.f1_hz,
            _ => r.span_length_m,
        }
    }

    /// Whether code `c` is a smooth curve of this plot's variable (or a constant).
    fn smooth(&self, c: CodeCurve, rows_const: bool) -> bool {
        match c.variable() {
            Variable::None => true,
            Variable::Axles => rows_const,
            Variable::Span => self.kind == Kind::Span,
            Variable::Frequency => self.kind == Kind::Frequency,
            Variable::DeterminantLength => false,
        }
    }

    /// The fit groups of this plot's quantity.
    fn quantity_groups(&self) -> Vec<usize> {
        (0..self.report.groups.len())
            .filter(|&g| self.report.groups[g].quantity == self.quantity)
            .collect()
    }

    /// A group's colour: its place among the groups of the quantity.
    fn group_color(&self, g: Option<usize>) -> RGBColor {
        match g.and_then(|g| self.quantity_groups().iter().position(|&k| k == g)) {
            Some(i) => COLORS[i % COLORS.len()],
            None => RGBColor(170, 170, 170),
        }
    }

    fn group_label(&self, g: usize) -> String {
        let gf = &self.report.groups[g];
        let f = gf
            .factors
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(", ");
        if f.is_empty() {
            "simulated (char. value, CI)".into()
        } else {
            format!("simulated, {f}")
        }
    }

    fn fitted_curve(&self, g: usize, xs: &[f64]) -> Option<Vec<(f64, f64)>> {
        let (uses_l, uses_f) = (self.expr.uses(0), self.expr.uses(1));
        let p = self.report.groups[g].fit.values();
        let along = match self.kind {
            Kind::Span if !uses_f => true,
            Kind::Frequency if !uses_l => false,
            _ => return None,
        };
        Some(
            xs.iter()
                .map(|&x| {
                    let v = if along {
                        Vars { l: x, f1: 1.0 }
                    } else {
                        Vars { l: 1.0, f1: x }
                    };
                    (x, self.expr.eval(v, &p))
                })
                .collect(),
        )
    }
}

/// The marker of fit group `m` (0 filled circle, 1 open circle, 2 cross, 3 triangle) at `p`,
/// in chart or in pixel coordinates.
fn group_marker<'a, DB: DrawingBackend, C: Clone + 'a>(
    p: C,
    m: usize,
    col: RGBColor,
) -> DynElement<'a, DB, C>
where
    Circle<C, i32>: Drawable<DB>,
    Cross<C, i32>: Drawable<DB>,
    TriangleMarker<C, i32>: Drawable<DB>,
    for<'b> &'b Circle<C, i32>: PointCollection<'b, C>,
    for<'b> &'b Cross<C, i32>: PointCollection<'b, C>,
    for<'b> &'b TriangleMarker<C, i32>: PointCollection<'b, C>,
{
    match m {
        0 => Circle::new(p, 4, col.filled()).into_dyn(),
        1 => Circle::new(p, 4, col.stroke_width(2)).into_dyn(),
        2 => Cross::new(p, 4, col.stroke_width(2)).into_dyn(),
        _ => TriangleMarker::new(p, 5, col.filled()).into_dyn(),
    }
}

impl Figure for StudyPlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> PlotResult
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let xs_all: Vec<f64> = self.rows.iter().map(|(r, _)| self.x(r)).collect();
        let (xlo, xhi) = range(&xs_all);
        let xlo = xlo.max(0.0);
        let grid: Vec<f64> = (0..=200)
            .map(|i| xlo + (xhi - xlo) * i as f64 / 200.0)
            .filter(|&x| x > 0.0)
            .collect();
        let code_idx = |c: CodeCurve| CodeCurve::ALL.iter().position(|&d| d == c).unwrap();
        let axles_const = {
            let k = code_idx(CodeCurve::Ohbdc1991);
            let v: Vec<f64> = self.rows.iter().map(|(r, _)| r.codes[k]).collect();
            v.iter().all(|x| (x - v[0]).abs() < 1e-12)
        };
        // everything drawn, for the y range
        let mut ys: Vec<f64> = Vec::new();
        let title;
        let x_desc;
        match self.kind {
            Kind::Ratio => {
                title = format!("simulated characteristic / code (1 + I): {}", self.quantity);
                x_desc = "span length L (m)";
                for (r, _) in &self.rows {
                    for &c in &self.codes {
                        ys.push(r.characteristic / r.codes[code_idx(c)]);
                    }
                }
                ys.push(1.0);
            }
            _ => {
                title = format!("characteristic (1 + I) and design codes: {}", self.quantity);
                x_desc = if self.kind == Kind::Span {
                    "span length L (m)"
                } else {
                    "first vertical frequency f1 (Hz)"
                };
                for (r, _) in &self.rows {
                    ys.extend([r.characteristic, r.ci_lower, r.ci_upper]);
                    for &c in &self.codes {
                        ys.push(r.codes[code_idx(c)]);
                    }
                }
                for g in self.quantity_groups() {
                    if let Some(c) = self.fitted_curve(g, &grid) {
                        ys.extend(c.iter().map(|p| p.1));
                    }
                }
            }
        }
        let ys: Vec<f64> = ys.into_iter().filter(|v| v.is_finite()).collect();
        let (ylo, yhi) = if ys.is_empty() {
            (0.9, 1.5)
        } else {
            range(&ys)
        };
        // head room above the data for the legend
        let yhi = yhi + 0.6 * (yhi - ylo);
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(xlo..xhi, ylo..yhi)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(if self.kind == Kind::Ratio {
                "simulated / code"
            } else {
                "1 + I"
            })
            .draw()?;

        if self.kind == Kind::Ratio {
            chart.draw_series(LineSeries::new(
                [(xlo, 1.0), (xhi, 1.0)],
                BLACK.stroke_width(1),
            ))?;
            // colour: the code; marker: the fit group (filled, open, cross, triangle)
            let groups = self.quantity_groups();
            let marker = |g: Option<usize>| -> usize {
                g.and_then(|g| groups.iter().position(|&k| k == g))
                    .map_or(3, |i| i.min(3))
            };
            for &c in &self.codes {
                let col = code_color(c);
                let k = code_idx(c);
                let pts: Vec<((f64, f64), usize)> = self
                    .rows
                    .iter()
                    .map(|(r, g)| ((self.x(r), r.characteristic / r.codes[k]), marker(*g)))
                    .filter(|(p, _)| p.1.is_finite())
                    .collect();
                chart
                    .draw_series(pts.iter().map(|&(p, m)| group_marker::<DB, _>(p, m, col)))?
                    .label(c.label())
                    .legend(move |(x, y)| Circle::new((x + 10, y), 4, col.filled()));
            }
            for (i, &g) in groups.iter().enumerate().take(4) {
                chart
                    .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
                    .label(self.group_label(g).replace("simulated, ", "marker: "))
                    .legend(move |(x, y)| group_marker::<DB, _>((x + 10, y), i, BLACK));
            }
        } else {
            // codes
            for &c in &self.codes {
                let col = code_color(c);
                let k = code_idx(c);
                if self.smooth(c, axles_const) {
                    let r0 = self.rows[0].0;
                    let curve: Vec<(f64, f64)> = grid
                        .iter()
                        .filter_map(|&x| {
                            let v = if c.variable() == Variable::Axles {
                                Some(r0.codes[k])
                            } else {
                                c.value(&inputs(r0, x, self.kind)).ok()
                            };
                            v.map(|v| (x, v))
                        })
                        .collect();
                    chart
                        .draw_series(LineSeries::new(curve, col.stroke_width(2)))?
                        .label(c.label())
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2))
                        });
                } else {
                    chart
                        .draw_series(
                            self.rows
                                .iter()
                                .map(|(r, _)| (self.x(r), r.codes[k]))
                                .filter(|p| p.1.is_finite())
                                .map(|p| TriangleMarker::new(p, 5, col.filled())),
                        )?
                        .label(format!("{} (at each point)", c.label()))
                        .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 5, col.filled()));
                }
            }
            // fitted formula per group
            for g in self.quantity_groups() {
                let col = self.group_color(Some(g));
                let label = format!("fit: {}", self.report.groups[g].fitted_formula);
                match self.fitted_curve(g, &grid) {
                    Some(c) => {
                        chart
                            .draw_series(DashedLineSeries::new(
                                c.into_iter().filter(|p| p.1.is_finite()),
                                8,
                                5,
                                col.stroke_width(2),
                            ))?
                            .label(label)
                            .legend(move |(x, y)| {
                                PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(1))
                            });
                    }
                    None => {
                        let pts: Vec<(f64, f64)> = self.report.groups[g]
                            .points
                            .iter()
                            .map(|p| {
                                let x = if self.kind == Kind::Frequency {
                                    p.f1_hz
                                } else {
                                    p.span_length_m
                                };
                                (x, p.fitted)
                            })
                            .collect();
                        chart
                            .draw_series(
                                pts.into_iter()
                                    .map(|p| Cross::new(p, 5, col.stroke_width(2))),
                            )?
                            .label(label)
                            .legend(move |(x, y)| Cross::new((x + 10, y), 5, col.stroke_width(2)));
                    }
                }
            }
        }
        // simulated characteristic values with their intervals
        let mut labelled = vec![false; self.report.groups.len() + 1];
        for (r, g) in &self.rows {
            if self.kind == Kind::Ratio || !r.characteristic.is_finite() {
                continue;
            }
            let col = self.group_color(*g);
            let x = self.x(r);
            let w = (xhi - xlo) * 0.006;
            if r.ci_lower.is_finite() && r.ci_upper.is_finite() {
                chart.draw_series([
                    PathElement::new(vec![(x, r.ci_lower), (x, r.ci_upper)], col.stroke_width(1)),
                    PathElement::new(
                        vec![(x - w, r.ci_lower), (x + w, r.ci_lower)],
                        col.stroke_width(1),
                    ),
                    PathElement::new(
                        vec![(x - w, r.ci_upper), (x + w, r.ci_upper)],
                        col.stroke_width(1),
                    ),
                ])?;
            }
            let s = chart.draw_series([Circle::new((x, r.characteristic), 4, col.filled())])?;
            let slot = g.unwrap_or(self.report.groups.len());
            if !labelled[slot] {
                labelled[slot] = true;
                let label = g.map_or("simulated (not fitted)".to_string(), |k| {
                    self.group_label(k)
                });
                s.label(label)
                    .legend(move |(x, y)| Circle::new((x + 10, y), 4, col.filled()));
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .border_style(BLACK)
            .background_style(WHITE.mix(0.85))
            .label_font(("sans-serif", 12))
            .draw()?;
        Ok(())
    }
}

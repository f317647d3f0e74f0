//! Plots of a campaign (PNG and SVG): per span × point × quantity, the histogram of (1 + I) with
//! the fitted densities, the empirical CDF with the fitted CDFs, and (1 + I) against the factors
//! that vary between samples (vehicles, axles and mean speed in the window). A wind-on campaign
//! gets these plots per (1 + I) definition (`sub`, `tot`) and per mean wind speed.

use std::path::{Path, PathBuf};

use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::output::samples;
use crate::output::table::{read_parquet, Table};
use crate::stats::dist::{ContinuousDistribution, Distribution, Family};

const FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
pub(crate) const COLORS: [RGBColor; 5] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
];

/// A fitted family of one group.
struct FitLine {
    name: String,
    dist: Distribution,
    best: bool,
}

/// One group's data: its (1 + I) values and factors (from [`samples::groups`]) and its fits.
struct Group {
    label: String,
    file_stem: String,
    values: Vec<f64>,
    factors: Vec<(String, Vec<f64>)>,
    fits: Vec<FitLine>,
}

/// A wind-on campaign's (definition, mean speed) of a set of fits (speed NaN: all speeds).
type WindKey = (String, f64);

/// The `definition` and `wind_speed_mps` columns of a wind-on campaign's fits table; `None` for
/// a windless campaign (every `definition` is `windless`, or a table written before the column
/// existed).
pub fn wind_fit_keys(fits: &Table) -> Result<Option<(&[String], &[f64])>> {
    let Ok(d) = fits.strs("definition") else {
        return Ok(None);
    };
    if d.iter().all(|d| d == "windless") {
        return Ok(None);
    }
    let u = fits.f64s("wind_speed_mps").map_err(|e| {
        anyhow!("fits.parquet: wind-on definitions (`sub`, `tot`) need `wind_speed_mps`: {e}")
    })?;
    Ok(Some((d, u)))
}

fn load(dir: &Path) -> Result<Vec<Group>> {
    let pattern = dir.join("samples.parquet").to_string_lossy().to_string();
    let f = read_parquet(&dir.join("fits.parquet"))?;
    let (fspan, fpoint, fq, fdist) = (
        f.strs("span")?,
        f.strs("point")?,
        f.strs("quantity")?,
        f.strs("distribution")?,
    );
    let params: Vec<&[f64]> = (1..=3)
        .map(|k| f.f64s(&format!("param{k}")))
        .collect::<Result<_, _>>()?;
    let best = f.bools("best")?;
    // a wind-on campaign: fits per definition and mean speed (NaN: all speeds together)
    let wind = wind_fit_keys(&f)?;
    let mut sets: Vec<(Option<WindKey>, Vec<samples::Group>)> = Vec::new();
    match wind {
        None => sets.push((None, samples::groups(&pattern)?)),
        Some((d, u)) => {
            let mut keys: Vec<(String, f64)> = Vec::new();
            for i in 0..d.len() {
                if !keys
                    .iter()
                    .any(|(a, b)| a == &d[i] && b.to_bits() == u[i].to_bits())
                {
                    keys.push((d[i].clone(), u[i]));
                }
            }
            for (def, speed) in keys {
                let g = samples::groups_of(
                    &pattern,
                    &format!("impact_factor_{def}"),
                    speed.is_finite().then_some(speed),
                )?;
                sets.push((Some((def, speed)), g));
            }
        }
    }
    let mut groups = Vec::new();
    for (key, set) in sets {
        for g in set {
            let same_set = |i: usize| match (&key, &wind) {
                (Some((def, speed)), Some((d, u))) => {
                    &d[i] == def && u[i].to_bits() == speed.to_bits()
                }
                _ => true,
            };
            let mut fits = Vec::new();
            for i in (0..fspan.len()).filter(|&i| {
                fspan[i] == g.span && fpoint[i] == g.point && fq[i] == g.quantity && same_set(i)
            }) {
                let fam = Family::from_name(&fdist[i]).ok_or_else(|| {
                    anyhow!("unknown distribution `{}` in fits.parquet", fdist[i])
                })?;
                let p: Vec<f64> = (0..fam.n_params()).map(|k| params[k][i]).collect();
                let dist = fam.from_params(&p).map_err(|e| anyhow!("{e}"))?;
                fits.push(FitLine {
                    name: fdist[i].clone(),
                    dist,
                    best: best[i],
                });
            }
            if fits.is_empty() {
                continue;
            }
            // factors that vary between the samples (a constant speed is left out)
            let factors = [
                ("n_vehicles", g.n_vehicles),
                ("n_axles_total", g.n_axles_total),
                ("mean_speed_mps", g.mean_speed_mps),
            ]
            .into_iter()
            .map(|(n, v)| (n.to_string(), v))
            .filter(|(_, v)| {
                let f: Vec<f64> = v.iter().cloned().filter(|x| x.is_finite()).collect();
                f.iter()
                    .any(|x| (x - f[0]).abs() > 1e-9 * f[0].abs().max(1.0))
            })
            .collect();
            let (label_wind, stem_wind) = match &key {
                None => (String::new(), String::new()),
                Some((def, u)) if u.is_finite() => (
                    format!(", U = {u} m/s, (1 + I) {def}"),
                    format!("_U{u}_{def}"),
                ),
                Some((def, _)) => (format!(", all speeds, (1 + I) {def}"), format!("_{def}")),
            };
            groups.push(Group {
                label: format!(
                    "span {}, point {}, {}{label_wind}",
                    g.span, g.point, g.quantity
                ),
                file_stem: format!("{}_{}_{}{stem_wind}", g.span, g.point, g.quantity).replace(
                    |c: char| !c.is_ascii_alphanumeric() && c != '_' && c != '-',
                    "_",
                ),
                values: g.values,
                factors,
                fits,
            });
        }
    }
    Ok(groups)
}

/// Writes the plots into `dir/report/` and returns the files written.
pub fn write_report(dir: &Path) -> Result<Vec<PathBuf>> {
    register_font()?;
    let groups = load(dir)?;
    let out = dir.join("report");
    std::fs::create_dir_all(&out)?;
    let mut files = Vec::new();
    for g in groups.iter().filter(|g| g.values.len() >= 2) {
        for kind in ["hist", "cdf", "factors"] {
            let size = if kind == "factors" {
                (1200, 400)
            } else {
                (800, 500)
            };
            let stem = out.join(format!("{kind}_{}", g.file_stem));
            files.extend(save_png_svg(&GroupPlot { kind, g }, &stem, size)?);
        }
    }
    Ok(files)
}

pub(crate) type PlotResult = std::result::Result<(), Box<dyn std::error::Error>>;

/// A figure that can be drawn on any plotters backend (PNG and SVG).
pub(crate) trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> PlotResult
    where
        DB::ErrorType: 'static;
}

/// Registers the embedded font as "sans-serif" (registering it again is harmless).
pub(crate) fn register_font() -> Result<()> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| anyhow!("the embedded font is invalid"))
}

/// Draws `fig` into `stem.png` and `stem.svg` (`size` in pixels) and returns the two paths.
pub(crate) fn save_png_svg(
    fig: &impl Figure,
    stem: &Path,
    size: (u32, u32),
) -> Result<[PathBuf; 2]> {
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        fig.draw(&root)
            .map_err(|e| anyhow!("plotting {}: {e}", png.display()))?;
        root.present()
            .map_err(|e| anyhow!("writing {}: {e}", png.display()))?;
    }
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        fig.draw(&root)
            .map_err(|e| anyhow!("plotting {}: {e}", svg.display()))?;
        root.present()
            .map_err(|e| anyhow!("writing {}: {e}", svg.display()))?;
    }
    Ok([png, svg])
}

/// One of the campaign plots of one group.
struct GroupPlot<'a> {
    kind: &'a str,
    g: &'a Group,
}

impl Figure for GroupPlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> PlotResult
    where
        DB::ErrorType: 'static,
    {
        draw(root, self.kind, self.g)
    }
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, kind: &str, g: &Group) -> PlotResult
where
    DB::ErrorType: 'static,
{
    match kind {
        "hist" => draw_hist(root, g),
        "cdf" => draw_cdf(root, g),
        _ => draw_factors(root, g),
    }
}

/// The span of `v` padded by 15 % (at least 1e-3) on each side.
pub(crate) fn range(v: &[f64]) -> (f64, f64) {
    let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let pad = ((hi - lo) * 0.15).max(1e-3);
    (lo - pad, hi + pad)
}

fn legend_name(f: &FitLine) -> String {
    if f.best {
        format!("{} (best)", f.name)
    } else {
        f.name.clone()
    }
}

fn draw_hist<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, g: &Group) -> PlotResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (lo, hi) = range(&g.values);
    let n = g.values.len();
    let bins = ((n as f64).sqrt().ceil() as usize).clamp(5, 40);
    let w = (hi - lo) / bins as f64;
    let mut counts = vec![0usize; bins];
    for &v in &g.values {
        counts[(((v - lo) / w) as usize).min(bins - 1)] += 1;
    }
    let dens: Vec<f64> = counts.iter().map(|&c| c as f64 / (n as f64 * w)).collect();
    let curves: Vec<(usize, Vec<(f64, f64)>)> = g
        .fits
        .iter()
        .enumerate()
        .map(|(k, f)| {
            (
                k,
                (0..=200)
                    .map(|i| lo + (hi - lo) * i as f64 / 200.0)
                    .map(|x| (x, f.dist.pdf(x)))
                    .collect(),
            )
        })
        .collect();
    let ymax = dens
        .iter()
        .cloned()
        .chain(curves.iter().flat_map(|(_, c)| c.iter().map(|p| p.1)))
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max)
        * 1.1;
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("(1+I) histogram: {} (n = {n})", g.label),
            ("sans-serif", 20),
        )
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(lo..hi, 0.0..ymax.max(1e-9))?;
    chart
        .configure_mesh()
        .x_desc("1 + I")
        .y_desc("density")
        .draw()?;
    chart.draw_series(dens.iter().enumerate().map(|(i, &d)| {
        let x0 = lo + i as f64 * w;
        Rectangle::new([(x0, 0.0), (x0 + w, d)], RGBColor(180, 180, 180).filled())
    }))?;
    for (k, c) in curves {
        let f = &g.fits[k];
        let style = COLORS[k % COLORS.len()].stroke_width(if f.best { 3 } else { 1 });
        chart
            .draw_series(LineSeries::new(
                c.into_iter().filter(|p| p.1.is_finite()),
                style,
            ))?
            .label(legend_name(f))
            .legend(move |(x, y)| {
                PathElement::new(
                    vec![(x, y), (x + 20, y)],
                    COLORS[k % COLORS.len()].stroke_width(2),
                )
            });
    }
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()?;
    Ok(())
}

fn draw_cdf<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, g: &Group) -> PlotResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (lo, hi) = range(&g.values);
    let mut v = g.values.clone();
    v.sort_by(f64::total_cmp);
    let n = v.len() as f64;
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("(1+I) empirical CDF: {}", g.label),
            ("sans-serif", 20),
        )
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(lo..hi, 0.0..1.0)?;
    chart
        .configure_mesh()
        .x_desc("1 + I")
        .y_desc("P(1+I ≤ x)")
        .draw()?;
    let steps: Vec<(f64, f64)> = v
        .iter()
        .enumerate()
        .flat_map(|(i, &x)| [(x, i as f64 / n), (x, (i + 1) as f64 / n)])
        .collect();
    chart
        .draw_series(LineSeries::new(steps, BLACK.stroke_width(2)))?
        .label("empirical")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    for (k, f) in g.fits.iter().enumerate() {
        let c: Vec<(f64, f64)> = (0..=200)
            .map(|i| lo + (hi - lo) * i as f64 / 200.0)
            .map(|x| (x, f.dist.cdf(x)))
            .filter(|p| p.1.is_finite())
            .collect();
        chart
            .draw_series(LineSeries::new(
                c,
                COLORS[k % COLORS.len()].stroke_width(if f.best { 3 } else { 1 }),
            ))?
            .label(legend_name(f))
            .legend(move |(x, y)| {
                PathElement::new(
                    vec![(x, y), (x + 20, y)],
                    COLORS[k % COLORS.len()].stroke_width(2),
                )
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()?;
    Ok(())
}

fn draw_factors<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, g: &Group) -> PlotResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    if g.factors.is_empty() {
        return Ok(());
    }
    let panels = root.split_evenly((1, g.factors.len()));
    let (ylo, yhi) = range(&g.values);
    for (area, (name, xs)) in panels.iter().zip(&g.factors) {
        let finite: Vec<f64> = xs.iter().cloned().filter(|x| x.is_finite()).collect();
        if finite.is_empty() {
            continue;
        }
        let (xlo, xhi) = range(&finite);
        let mut chart = ChartBuilder::on(area)
            .caption(format!("(1+I) vs {name}"), ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(35)
            .y_label_area_size(50)
            .build_cartesian_2d(xlo..xhi, ylo..yhi)?;
        chart
            .configure_mesh()
            .x_desc(name.as_str())
            .y_desc("1 + I")
            .draw()?;
        chart.draw_series(
            xs.iter()
                .zip(&g.values)
                .filter(|(x, _)| x.is_finite())
                .map(|(&x, &y)| Circle::new((x, y), 3, COLORS[0].mix(0.6).filled())),
        )?;
    }
    Ok(())
}

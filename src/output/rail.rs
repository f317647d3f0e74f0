//! Rail outputs (docs/rail.md): what `wvb field track` writes and the tables of a rail event.
//!
//! `wvb field track` (§Track irregularity):
//! - `track.parquet`, one row per sample along X: `x_m`, the four components `profile_m`,
//!   `cross_level_m`, `alignment_m`, `gauge_m`, and the rails they make, `z_left_m`,
//!   `z_right_m`, `y_left_m`, `y_right_m` (z up, y to the left, deviations from the nominal
//!   rail; `z_L,R = profile ± cross_level/2`, `y_L,R = alignment ± gauge/2`);
//! - `track_psd.parquet`, one row per component and line: `component` (`profile`,
//!   `cross_level`, `alignment`, `gauge`), `n_cpm` (cycle/m), `psd_m2_per_cpm` (the Hann-window
//!   averaged periodogram of the realisation, `field::track::psd_estimate`), `target_m2_per_cpm`
//!   (the spectrum), `segments` (periodograms averaged: each line's relative standard error is
//!   1/√segments);
//! - `track_psd.png` and `.svg`: both PSDs of each component on log axes within the band.
//!
//! `wvb simulate` with `[[trains]]` (§Outputs):
//! - `histories.parquet`: `t_s`; per response point and quantity
//!   `<point>_<quantity>_static_<unit>` and `_dynamic_<unit>` (as for road events); per car
//!   `<car>_x_front_m` (front wheelset), `<car>_on_deck` (any wheelset on the deck),
//!   `<car>_body_acc_z_mps2`, `<car>_body_acc_y_mps2` (car body at its centre of mass),
//!   `<car>_ws<k>_p_left_n`, `_p_right_n` (vertical wheel loads P, N, compression positive) and
//!   `<car>_ws<k>_h_n` (wheelset lateral force H = Q_L + Q_R, N, +y), k = 1 … 4 front to rear;
//!   0 before the car starts; with wind on the train also `<car>_wind_fy_n`, `<car>_wind_fz_n`
//!   (the wind's lateral and vertical force on the body, N) and `<car>_wind_mx_nm` (its roll
//!   moment about the body's centre of mass, N·m); with the deck wind, per response
//!   `<point>_<quantity>_wind_<unit>` (the wind-only response, as for road events);
//! - `summary.json`: `{ "responses": [...], "cars": [...] }`, one object per response (`point`,
//!   `span`, `quantity`, `unit`, `static_peak`, `dynamic_peak`, `impact_factor`,
//!   `t_dynamic_peak_s`) and per car (`car`, `derailment_q_over_p`, `load_reduction`,
//!   `wheelset_lateral_n`, `overturning`, `body_acc_vertical_mps2`, `body_acc_lateral_mps2`,
//!   `sperling_vertical`, `sperling_lateral`, `steps_on_deck`, `flags`: the limits exceeded),
//!   plus the run's `status`, `steps` and `mean_iterations`; with the deck wind each response
//!   also has `impact_factor_sub`, `impact_factor_tot`, `wind_mean`, `wind_rms` and `wind_peak`
//!   (docs/wind.md).

use std::path::{Path, PathBuf};

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::event::{name_unit, WindRow};
use super::report::{register_font, save_png_svg, Figure, PlotResult, COLORS};
use super::table::{provenance, Column, Table};
use crate::bridge::ModalBasis;
use crate::field::track::{psd_estimate, PsdEstimate, TrackConfig, TrackPlan};
use crate::solver::rail::{RailHistories, RailResult};

/// Component names in the generator's order.
pub const COMPONENTS: [&str; 4] = ["profile", "cross_level", "alignment", "gauge"];

/// The segment of the PSD estimate: at least four wavelengths of the band's longest (so the
/// window's leakage stays small at n_min), a power of two, at most the record.
pub fn psd_segment(n_samples: usize, cfg: &TrackConfig) -> usize {
    let want = (4.0 / (cfg.n_min * cfg.dx)).ceil() as usize;
    let mut s = want.next_power_of_two();
    while s > n_samples && s > 8 {
        s /= 2;
    }
    s
}

/// Writes the realisation `seed` of `plan` and its PSDs into `dir`; returns the files.
pub fn write_track(
    dir: &Path,
    cfg: &TrackConfig,
    plan: &TrackPlan,
    seed: u64,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let comps = plan.components(seed);
    let profile = plan.generate(seed);
    let n = profile.n_samples();
    let x: Vec<f64> = (0..n).map(|i| profile.x0 + i as f64 * profile.dx).collect();
    let mut t = Table::new().with("x_m", Column::F64(x));
    for (name, c) in COMPONENTS.iter().zip(&comps) {
        t = t.with(&format!("{name}_m"), Column::F64(c.clone()));
    }
    t = t
        .with("z_left_m", Column::F64(profile.z[0].clone()))
        .with("z_right_m", Column::F64(profile.z[1].clone()))
        .with("y_left_m", Column::F64(profile.y[0].clone()))
        .with("y_right_m", Column::F64(profile.y[1].clone()));
    t.metadata = provenance(&[("wvb_track_seed", seed.to_string())]);
    let mut files = vec![dir.join("track.parquet")];
    t.write_parquet(&files[0])?;

    let spectra = cfg.spectra()?;
    let seg = psd_segment(n, cfg);
    let est: Vec<PsdEstimate> = comps
        .iter()
        .map(|c| psd_estimate(c, cfg.dx, seg))
        .collect::<Result<_>>()?;
    let (mut comp, mut nn, mut ps, mut tg, mut segs) = (vec![], vec![], vec![], vec![], vec![]);
    for (k, e) in est.iter().enumerate() {
        let s = spectra.components()[k];
        for (&f, &p) in e.n.iter().zip(&e.psd) {
            comp.push(COMPONENTS[k].to_string());
            nn.push(f);
            ps.push(p);
            tg.push(if f >= cfg.n_min && f <= cfg.n_max {
                s.psd(f)
            } else {
                0.0
            });
            segs.push(e.segments as u32);
        }
    }
    let mut t = Table::new()
        .with("component", Column::Cat(comp))
        .with("n_cpm", Column::F64(nn))
        .with("psd_m2_per_cpm", Column::F64(ps))
        .with("target_m2_per_cpm", Column::F64(tg))
        .with("segments", Column::U32(segs));
    t.metadata = provenance(&[("wvb_track_seed", seed.to_string())]);
    files.push(dir.join("track_psd.parquet"));
    t.write_parquet(&files[1])?;

    register_font()?;
    let fig = PsdPlot {
        cfg,
        est: &est,
        target: std::array::from_fn(|k| {
            let s = spectra.components()[k];
            log_grid(cfg.n_min, cfg.n_max, 200)
                .into_iter()
                .map(|n| (n, s.psd(n)))
                .collect()
        }),
    };
    files.extend(save_png_svg(&fig, &dir.join("track_psd"), (1000, 760))?);
    Ok(files)
}

fn log_grid(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..=n)
        .map(|i| a * (b / a).powf(i as f64 / n as f64))
        .collect()
}

struct PsdPlot<'a> {
    cfg: &'a TrackConfig,
    est: &'a [PsdEstimate],
    target: [Vec<(f64, f64)>; 4],
}

impl Figure for PsdPlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> PlotResult
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let (lo, hi) = (self.cfg.n_min, self.cfg.n_max);
        for (k, area) in root.split_evenly((2, 2)).iter().enumerate() {
            let est: Vec<(f64, f64)> = self.est[k]
                .n
                .iter()
                .zip(&self.est[k].psd)
                .filter(|(n, p)| **n >= lo && **n <= hi && **p > 0.0)
                .map(|(&n, &p)| (n, p))
                .collect();
            let target = &self.target[k];
            let vals = est.iter().chain(target).map(|p| p.1).filter(|v| *v > 0.0);
            let (ymin, ymax) = vals.fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
            if !(ymin.is_finite() && ymax > 0.0) {
                continue;
            }
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!(
                        "{} ({} segments)",
                        COMPONENTS[k].replace('_', "-"),
                        self.est[k].segments
                    ),
                    ("sans-serif", 18),
                )
                .margin(8)
                .x_label_area_size(36)
                .y_label_area_size(64)
                .build_cartesian_2d((lo..hi).log_scale(), (0.5 * ymin..2.0 * ymax).log_scale())?;
            chart
                .configure_mesh()
                .x_desc("n (cycle/m)")
                .y_desc("PSD (m²/(cycle/m))")
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .draw()?;
            chart
                .draw_series(LineSeries::new(est, COLORS[0].stroke_width(1)))?
                .label("estimate (Hann, averaged)")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], COLORS[0]));
            chart
                .draw_series(LineSeries::new(
                    target.iter().copied(),
                    COLORS[3].stroke_width(2),
                ))?
                .label("target spectrum")
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], COLORS[3].stroke_width(2))
                });
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerLeft)
                .border_style(BLACK)
                .background_style(WHITE.mix(0.8))
                .draw()?;
        }
        Ok(())
    }
}

/// The histories table of a rail event; `car_name(i)` names car i.
pub fn rail_histories_table(
    basis: &ModalBasis,
    h: &RailHistories,
    car_name: &dyn Fn(usize) -> String,
) -> Table {
    let mut t = Table::new().with("t_s", Column::F64(h.t.clone()));
    for (j, s) in basis.responses.iter().enumerate() {
        let unit = name_unit(s.quantity);
        let q = s.quantity.as_str();
        t.push(
            &format!("{}_{q}_static_{unit}", s.point),
            Column::F64(h.static_responses[j].clone()),
        );
        t.push(
            &format!("{}_{q}_dynamic_{unit}", s.point),
            Column::F64(h.responses[j].clone()),
        );
    }
    for (c, ch) in h.cars.iter().enumerate() {
        let n = car_name(c);
        t.push(&format!("{n}_x_front_m"), Column::F64(ch.x_front.clone()));
        t.push(&format!("{n}_on_deck"), Column::Bool(ch.on_deck.clone()));
        t.push(
            &format!("{n}_body_acc_z_mps2"),
            Column::F64(ch.body_acc_vertical.clone()),
        );
        t.push(
            &format!("{n}_body_acc_y_mps2"),
            Column::F64(ch.body_acc_lateral.clone()),
        );
        for w in 0..4 {
            for (side, s) in ["left", "right"].iter().enumerate() {
                t.push(
                    &format!("{n}_ws{}_p_{s}_n", w + 1),
                    Column::F64(ch.wheel_loads[2 * w + side].clone()),
                );
            }
            t.push(
                &format!("{n}_ws{}_h_n", w + 1),
                Column::F64(ch.wheelset_lateral[w].clone()),
            );
        }
        if !ch.body_loads[0].is_empty() {
            for (col, v) in ["wind_fy_n", "wind_fz_n", "wind_mx_nm"]
                .iter()
                .zip(&ch.body_loads)
            {
                t.push(&format!("{n}_{col}"), Column::F64(v.clone()));
            }
        }
    }
    t
}

/// `summary.json` of a rail event; `wind`: one row per response shape of a wind-on run.
pub fn rail_summary_json(
    basis: &ModalBasis,
    r: &RailResult,
    wind: Option<&[WindRow]>,
    car_name: &dyn Fn(usize) -> String,
) -> serde_json::Value {
    let responses = super::event::response_rows(basis, &r.peaks, wind);
    let cars: Vec<serde_json::Value> = r
        .cars
        .iter()
        .enumerate()
        .map(|(c, s)| {
            serde_json::json!({
                "car": car_name(c),
                "derailment_q_over_p": s.derailment,
                "load_reduction": s.load_reduction,
                "wheelset_lateral_n": s.wheelset_lateral,
                "overturning": s.overturning,
                "body_acc_vertical_mps2": s.body_acc_vertical,
                "body_acc_lateral_mps2": s.body_acc_lateral,
                "sperling_vertical": s.sperling_vertical,
                "sperling_lateral": s.sperling_lateral,
                "steps_on_deck": s.steps_on_deck,
                "flags": s.flags,
            })
        })
        .collect();
    serde_json::json!({
        "status": r.status.label(),
        "steps": r.steps,
        "mean_iterations": r.mean_iterations,
        "responses": responses,
        "cars": cars,
    })
}

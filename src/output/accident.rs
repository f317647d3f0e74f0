//! `accident.parquet` and its plot (`wvb vehicle accident`): the quasi-static critical wind
//! speeds per vehicle class against the vehicle speed (docs/vehicles.md).
//!
//! Columns: `vehicle` (class name, categorical), `speed_kmh`, `overturn_wind_mps`,
//! `sideslip_wind_mps` (NaN where no critical wind exists below the search limit).

use std::path::{Path, PathBuf};

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::report::{register_font, save_png_svg, Figure, PlotResult, COLORS};
use super::table::{Column, Table};

/// One row: a vehicle class at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct AccidentRow {
    pub vehicle: String,
    pub speed_kmh: f64,
    pub overturn_wind_mps: f64,
    pub sideslip_wind_mps: f64,
}

/// The rows as a table.
pub fn accident_table(rows: &[AccidentRow]) -> Table {
    Table::new()
        .with(
            "vehicle",
            Column::Cat(rows.iter().map(|r| r.vehicle.clone()).collect()),
        )
        .with(
            "speed_kmh",
            Column::F64(rows.iter().map(|r| r.speed_kmh).collect()),
        )
        .with(
            "overturn_wind_mps",
            Column::F64(rows.iter().map(|r| r.overturn_wind_mps).collect()),
        )
        .with(
            "sideslip_wind_mps",
            Column::F64(rows.iter().map(|r| r.sideslip_wind_mps).collect()),
        )
}

struct AccidentPlot<'a> {
    rows: &'a [AccidentRow],
    caption: String,
}

impl Figure for AccidentPlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> PlotResult
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE)?;
        let finite = |v: f64| v.is_finite();
        let x_hi = self.rows.iter().map(|r| r.speed_kmh).fold(1.0, f64::max);
        let y_hi = self
            .rows
            .iter()
            .flat_map(|r| [r.overturn_wind_mps, r.sideslip_wind_mps])
            .filter(|v| finite(*v))
            .fold(1.0, f64::max)
            * 1.1;
        let mut chart = ChartBuilder::on(root)
            .caption(&self.caption, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..x_hi, 0.0..y_hi)?;
        chart
            .configure_mesh()
            .x_desc("vehicle speed (km/h)")
            .y_desc("critical wind speed (m/s)")
            .draw()?;
        let mut names: Vec<&str> = self.rows.iter().map(|r| r.vehicle.as_str()).collect();
        names.dedup();
        for (k, name) in names.iter().enumerate() {
            let color = COLORS[k % COLORS.len()];
            let mine: Vec<&AccidentRow> = self.rows.iter().filter(|r| r.vehicle == *name).collect();
            let over: Vec<(f64, f64)> = mine
                .iter()
                .filter(|r| finite(r.overturn_wind_mps))
                .map(|r| (r.speed_kmh, r.overturn_wind_mps))
                .collect();
            let slip: Vec<(f64, f64)> = mine
                .iter()
                .filter(|r| finite(r.sideslip_wind_mps))
                .map(|r| (r.speed_kmh, r.sideslip_wind_mps))
                .collect();
            chart
                .draw_series(LineSeries::new(over, color.stroke_width(2)))?
                .label(format!("{name}: overturning"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            chart
                .draw_series(DashedLineSeries::new(slip, 6, 4, color.stroke_width(2)))?
                .label(format!("{name}: side-slip"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(1))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .border_style(BLACK)
            .background_style(WHITE.mix(0.8))
            .draw()?;
        Ok(())
    }
}

/// Writes `dir/accident.parquet` and `dir/accident.png` / `.svg`; returns the files.
pub fn write_accident(
    dir: &Path,
    rows: &[AccidentRow],
    caption: &str,
    metadata: std::collections::BTreeMap<String, String>,
) -> Result<Vec<PathBuf>> {
    let mut table = accident_table(rows);
    table.metadata = metadata;
    let parquet = dir.join("accident.parquet");
    table.write_parquet(&parquet)?;
    register_font()?;
    let fig = AccidentPlot {
        rows,
        caption: caption.to_string(),
    };
    let [png, svg] = save_png_svg(&fig, &dir.join("accident"), (900, 600))?;
    Ok(vec![parquet, png, svg])
}

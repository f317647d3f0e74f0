//! `wvb vehicle accident SCENARIO`: quasi-static accident wind speeds of the scenario's
//! `[vehicle_wind]` classes against the vehicle speed (docs/vehicles.md).
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use wvb::output::accident::{write_accident, AccidentRow};
use wvb::output::table::provenance;
use wvb::scenario::Scenario;

/// Highest wind speed searched for a critical value (m/s).
const U_MAX_MPS: f64 = 100.0;

#[derive(Debug, clap::Subcommand)]
pub enum VehicleCmd {
    /// Critical overturning and side-slip wind speeds per vehicle class against vehicle speed
    /// (DIR/accident.parquet and a PNG/SVG plot).
    Accident(AccidentArgs),
}

#[derive(Debug, clap::Args)]
pub struct AccidentArgs {
    /// Scenario file (TOML) with a [vehicle_wind] section.
    pub scenario: PathBuf,
    /// Vehicle speeds (km/h), comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [0.0, 30.0, 60.0, 90.0, 120.0])]
    pub speeds_kmh: Vec<f64>,
    /// Angle between the vehicle's heading and the direction the wind comes from (degrees;
    /// 90 = crosswind, 0 = head wind).
    #[arg(long, default_value_t = 90.0)]
    pub wind_angle_deg: f64,
    /// Tyre–road friction coefficient μ of the side-slip criterion.
    #[arg(long, default_value_t = 0.5)]
    pub friction: f64,
    /// Output directory (default results/<scenario name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(c: VehicleCmd) -> Result<()> {
    match c {
        VehicleCmd::Accident(a) => accident(a),
    }
}

fn accident(a: AccidentArgs) -> Result<()> {
    let sc = Scenario::load(&a.scenario)?;
    let Some(cfg) = &sc.vehicle_wind else {
        bail!(
            "{}: no [vehicle_wind] section; add one with at least one class (docs/vehicles.md)",
            sc.origin
        );
    };
    if let Some(v) = a.speeds_kmh.iter().find(|v| !(**v >= 0.0 && v.is_finite())) {
        bail!("--speeds-kmh: {v} is not a speed ≥ 0 km/h");
    }
    if !(a.friction > 0.0 && a.friction.is_finite()) {
        bail!("--friction = {} must be positive", a.friction);
    }
    if !(a.wind_angle_deg > 0.0 && a.wind_angle_deg < 180.0) {
        bail!(
            "--wind-angle-deg = {} must be in (0, 180) degrees (90 = crosswind)",
            a.wind_angle_deg
        );
    }
    let vehicles = cfg.accident_vehicles().with_context(|| sc.origin.clone())?;
    let beta = a.wind_angle_deg.to_radians();
    let mut rows = Vec::new();
    println!(
        "{:<16} {:>10} {:>14} {:>14}",
        "vehicle", "V (km/h)", "overturn (m/s)", "side-slip (m/s)"
    );
    for v in &vehicles {
        for &kmh in &a.speeds_kmh {
            let speed = kmh / 3.6;
            let r = AccidentRow {
                vehicle: v.name.clone(),
                speed_kmh: kmh,
                overturn_wind_mps: v.overturn_wind(speed, beta, U_MAX_MPS).unwrap_or(f64::NAN),
                sideslip_wind_mps: v
                    .sideslip_wind(speed, beta, a.friction, U_MAX_MPS)
                    .unwrap_or(f64::NAN),
            };
            println!(
                "{:<16} {:>10.1} {:>14.3} {:>14.3}",
                r.vehicle, kmh, r.overturn_wind_mps, r.sideslip_wind_mps
            );
            rows.push(r);
        }
    }
    let out = a
        .out
        .unwrap_or_else(|| PathBuf::from("results").join(&sc.name));
    wvb::shared::fsio::create_dir_all(&out)?;
    let meta = provenance(&[
        ("wvb_scenario_hash", super::simulate::scenario_hash(&sc)?),
        ("wind_angle_deg", a.wind_angle_deg.to_string()),
        ("friction", a.friction.to_string()),
        ("air_density", cfg.air_density.to_string()),
    ]);
    let caption = format!(
        "{}: critical wind, {}° wind angle, μ = {}",
        sc.name, a.wind_angle_deg, a.friction
    );
    for f in write_accident(&out, &rows, &caption, meta)? {
        println!("wrote {}", f.display());
    }
    Ok(())
}

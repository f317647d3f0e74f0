//! `wvb modal <scenario> --out DIR`: the modal basis as a Parquet table and a printed summary.
use std::path::PathBuf;

use anyhow::{Context, Result};
use wvb::output::modes::{description, modes_table};
use wvb::output::table::provenance;
use wvb::scenario::Scenario;

#[derive(Debug, clap::Args)]
pub struct ModalArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Output directory (default results/<scenario name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write the basis in the JSON import format to this file.
    #[arg(long)]
    pub export: Option<PathBuf>,
}

pub fn run(a: ModalArgs) -> Result<()> {
    let sc = Scenario::load(&a.scenario)?;
    let basis = sc.modal_basis()?;
    let out = a
        .out
        .unwrap_or_else(|| PathBuf::from("results").join(&sc.name));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let m = &basis.modes;
    let mut table = modes_table(&basis);
    table.metadata = provenance(&[("wvb_scenario_hash", super::simulate::scenario_hash(&sc)?)]);
    let path = out.join("modes.parquet");
    table.write_parquet(&path)?;
    println!(
        "{:>5} {:>11} {:>10} {:>8}  description",
        "mode", "f (Hz)", "T (s)", "zeta"
    );
    for (i, x) in m.iter().enumerate() {
        println!(
            "{:>5} {:>11.5} {:>10.4} {:>8.4}  {}",
            i + 1,
            x.frequency_hz,
            1.0 / x.frequency_hz,
            basis.zeta[i],
            description(x)
        );
    }
    println!("wrote {}", path.display());
    if let Some(e) = a.export {
        let json = serde_json::to_string_pretty(&wvb::bridge::import::to_json(&basis))?;
        wvb::shared::fsio::write_atomic(&e, json.as_bytes())?;
        println!("wrote {}", e.display());
    }
    Ok(())
}

//! `wvb calibrate DIR`: fits a design formula to a finished sweep, writes calibration_fit.json
//! and the plots (DIR/report/).
use std::path::PathBuf;

use anyhow::{anyhow, Result};
use wvb::calibration::calibrate::{self, CalibrateOptions};

#[derive(Debug, clap::Args)]
pub struct CalibrateArgs {
    /// Sweep output directory (holding sweep.json and calibration.parquet).
    pub dir: PathBuf,
    /// Functional form: aashto (1 + a/(L + b)), jtg (1 + a*ln(f1) - b), constant (1 + a), or a
    /// formula in L (m) and f1 (Hz) with parameters named freely, e.g. "1 + a*f1^b".
    #[arg(long, default_value = "aashto")]
    pub form: String,
    /// Start values, e.g. a=0.2,b=-0.5 (named forms have their own; formulas 0.1).
    #[arg(long)]
    pub start: Option<String>,
    /// Fit one formula per combination of these factors (comma list, or `none`); default: the
    /// factors that do not change the bridge.
    #[arg(long)]
    pub by: Option<String>,
    /// Keep only rows with these factor levels, e.g. roughness=good (repeatable).
    #[arg(long = "where", value_name = "FACTOR=LABEL")]
    pub filters: Vec<String>,
    /// Quantities to fit (comma list; default all).
    #[arg(long)]
    pub quantity: Option<String>,
    /// Also draw the railway dynamic factors Φ2, Φ3 of EN 1991-2.
    #[arg(long)]
    pub rail: bool,
}

fn pair(flag: &str, s: &str) -> Result<(String, String)> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| anyhow!("{flag} `{s}`: expected NAME=VALUE"))?;
    Ok((k.trim().to_string(), v.trim().to_string()))
}

fn list(s: &str) -> Vec<String> {
    s.split(',')
        .map(|x| x.trim().to_string())
        .filter(|x| !x.is_empty())
        .collect()
}

pub fn run(a: CalibrateArgs) -> Result<()> {
    let start = match &a.start {
        None => vec![],
        Some(s) => s
            .split(',')
            .map(|p| {
                let (k, v) = pair("--start", p)?;
                let x = v
                    .parse::<f64>()
                    .map_err(|_| anyhow!("--start {k}={v}: `{v}` is not a number"))?;
                Ok((k, x))
            })
            .collect::<Result<_>>()?,
    };
    let opts = CalibrateOptions {
        form: Some(a.form.clone()),
        start,
        by: a
            .by
            .as_deref()
            .map(|b| if b == "none" { vec![] } else { list(b) }),
        filters: a
            .filters
            .iter()
            .map(|f| pair("--where", f))
            .collect::<Result<_>>()?,
        quantities: a.quantity.as_deref().map(list),
        rail: a.rail,
    };
    let (report, files) = calibrate::run(&a.dir, &opts)?;
    print!("{}", calibrate::describe(&report));
    println!(
        "wrote {} and {} plots into {}/report/",
        files[0].display(),
        files.len() - 1,
        a.dir.display()
    );
    if !report.failed.is_empty() {
        anyhow::bail!(
            "{} of {} fits failed (listed above and in calibration_fit.json `failed`)",
            report.failed.len(),
            report.failed.len() + report.groups.len()
        );
    }
    Ok(())
}

//! `wvb traffic …` (traffic tools).
use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use wvb::traffic::{
    self, csv, read_records, summarize, write_records, FitOptions, FleetModel, Format, HeadwayFit,
    ReadOptions, RecordSet,
};

#[derive(Debug, clap::Subcommand)]
pub enum TrafficCmd {
    /// Print a JSON summary of a record file (counts by axle count, lane and direction, mean and
    /// maximum GVW in kN, time span).
    Summary {
        /// Record file.
        file: PathBuf,
        #[command(flatten)]
        read: ReadArgs,
    },
    /// Estimate a fleet model (TOML) from a record file.
    Fit {
        /// Record file.
        records: PathBuf,
        /// Output fleet model (TOML).
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        read: ReadArgs,
        /// Headway model to fit.
        #[arg(long, value_enum, default_value = "free-flow")]
        headway: HeadwayFit,
        /// Largest number of mixture components for GVW and spacings.
        #[arg(long, default_value_t = 3)]
        max_components: usize,
        /// No-overlap length of the model (m): the length of the bridge the traffic is for.
        #[arg(long, conflicts_with = "scenario")]
        no_overlap_length: Option<f64>,
        /// Take the no-overlap length from this scenario's deck length.
        #[arg(long)]
        scenario: Option<PathBuf>,
    },
    /// Generate synthetic records from a fleet model.
    Generate {
        /// Fleet model (TOML).
        fleet: PathBuf,
        /// Hours of traffic from 00:00.
        #[arg(long)]
        hours: f64,
        /// Seed (same seed, same records).
        #[arg(long)]
        seed: u64,
        /// Output record file.
        #[arg(long)]
        out: PathBuf,
        /// Output format (default: from the extension, else CSV).
        #[arg(long, value_enum)]
        format: Option<Format>,
        /// Write toll-station-style CSV: time, lane, direction, axle count and class only.
        #[arg(long)]
        toll: bool,
    },
}

#[derive(Debug, clap::Args)]
pub struct ReadArgs {
    /// Record format (default: from the file extension).
    #[arg(long, value_enum)]
    format: Option<Format>,
    /// Number of lanes of the bridge (lanes outside 1..=N are errors).
    #[arg(long)]
    lanes: Option<u32>,
    /// Skip malformed rows (they are counted and listed on stderr) instead of stopping.
    #[arg(long)]
    lenient: bool,
}

fn read(path: &Path, a: &ReadArgs) -> Result<RecordSet> {
    let set = read_records(
        path,
        a.format,
        &ReadOptions {
            n_lanes: a.lanes,
            lenient: a.lenient,
            lane_map: None,
        },
    )?;
    let r = &set.report;
    if !r.skipped.is_empty() {
        eprintln!(
            "warning: skipped {} malformed row(s) of {} (--lenient):",
            r.skipped.len(),
            r.rows
        );
        for s in &r.skipped {
            eprintln!("  {}", s.reason);
        }
    }
    for w in &r.warnings {
        eprintln!("warning: {w}");
    }
    let filled = [
        ("axle weights", r.filled_axle_weights),
        ("axle spacings", r.filled_axle_spacings),
        ("speed", r.filled_speed),
        ("track width", r.filled_track_width),
    ];
    let f: Vec<String> = filled
        .iter()
        .filter(|(_, n)| *n > 0)
        .map(|(w, n)| format!("{w} for {n}"))
        .collect();
    if !f.is_empty() {
        eprintln!("note: filled from templates/defaults: {}", f.join(", "));
    }
    Ok(set)
}

pub fn run(cmd: TrafficCmd) -> Result<()> {
    match cmd {
        TrafficCmd::Summary { file, read: a } => {
            let set = read(&file, &a)?;
            let s = summarize(&set.records, &set.report);
            let mut out = std::io::stdout().lock();
            writeln!(out, "{}", serde_json::to_string_pretty(&s)?)
                .context("cannot write the summary to stdout")?;
            Ok(())
        }
        TrafficCmd::Fit {
            records,
            out,
            read: a,
            headway,
            max_components,
            no_overlap_length,
            scenario,
        } => {
            let set = read(&records, &a)?;
            let length = match (no_overlap_length, scenario) {
                (Some(d), _) => {
                    if !(d.is_finite() && d >= 0.0) {
                        bail!("--no-overlap-length {d} must be a length ≥ 0 (m)");
                    }
                    Some(d)
                }
                (None, Some(p)) => {
                    let sc = wvb::scenario::Scenario::load(&p)?;
                    Some(sc.modal_basis()?.deck.length())
                }
                (None, None) => None,
            };
            let opts = FitOptions {
                headway,
                max_components: max_components.max(1),
                no_overlap_length_m: length,
                ..FitOptions::default()
            };
            let m = traffic::try_fit(&set.records, &opts)
                .with_context(|| format!("cannot fit {}", records.display()))?;
            m.save(&out)?;
            eprintln!(
                "fitted {} classes and {} lanes from {} vehicles → {} (no-overlap length {:.1} m, {})",
                m.classes.len(),
                m.lanes.len(),
                set.records.len(),
                out.display(),
                m.no_overlap_length_m,
                if length.is_some() {
                    "as given"
                } else {
                    "the longest the records obey"
                }
            );
            Ok(())
        }
        TrafficCmd::Generate {
            fleet,
            hours,
            seed,
            out,
            format,
            toll,
        } => {
            if !(hours.is_finite() && hours > 0.0) {
                bail!("--hours {hours} must be > 0");
            }
            let m = FleetModel::load(&fleet)?;
            let g = traffic::Generator::new(&m)?;
            let recs = g.interval(0.0, hours * 3600.0, seed);
            let fmt = format
                .or_else(|| Format::from_path(&out))
                .unwrap_or(Format::Csv);
            if toll {
                if fmt != Format::Csv {
                    bail!("--toll writes CSV; drop --format {fmt} or use a .csv file");
                }
                wvb::shared::fsio::write_atomic(&out, csv::to_toll_string(&recs)?.as_bytes())?;
            } else {
                write_records(&out, fmt, &recs)?;
            }
            eprintln!(
                "generated {} vehicles over {hours} h (seed {seed}) → {}",
                recs.len(),
                out.display()
            );
            Ok(())
        }
    }
}

//! The `wvb` binary: argument parsing and error reporting only.
use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cli;

#[derive(Debug, Parser)]
#[command(
    name = "wvb",
    version,
    about = "Coupled wind–vehicle–bridge Monte Carlo engine"
)]
struct Args {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// Run a Monte Carlo campaign (the embedded quickstart when no scenario is given).
    Run(cli::run::RunArgs),
    /// Merge the shard files of a campaign and compute its fits (refuses incomplete sets).
    Merge(cli::run::MergeArgs),
    /// Write (and optionally submit) Slurm array and merge jobs for a sharded campaign.
    Slurm(cli::slurm::SlurmArgs),
    /// Recompute fits.parquet and codes.parquet of a campaign directory.
    Fit(cli::run::DirArgs),
    /// Print a campaign's statistics per span, point and quantity.
    Summary(cli::summary::SummaryArgs),
    /// Write PNG and SVG plots of a campaign into DIR/report/.
    Report(cli::run::DirArgs),
    /// Run a calibration sweep: every point of the scenario's [sweep] its own campaign, then
    /// calibration.parquet (also --merge, --list, --slurm).
    Sweep(cli::sweep::SweepArgs),
    /// Fit a design formula to a finished sweep and plot (1 + I) against L and f1 with the codes.
    Calibrate(cli::calibrate::CalibrateArgs),
    /// Build the modal basis of a scenario and write its modes (Parquet) and a table.
    Modal(cli::modal::ModalArgs),
    /// Simulate one event (the scenario's vehicles): histories and impact factors.
    Simulate(cli::simulate::SimulateArgs),
    /// Time the coupled reference problem (single thread), or with --campaign the quickstart
    /// campaign on 1 and 2 threads.
    Bench {
        /// Number of timed runs.
        #[arg(long, default_value_t = 10)]
        repeats: usize,
        /// Measure the quickstart campaign's throughput and thread scaling instead.
        #[arg(long)]
        campaign: bool,
        /// Samples of the campaign benchmark (default: the quickstart's; with --wind 4).
        #[arg(long)]
        samples: Option<u64>,
        /// The data-path benchmark instead: a synthetic sharded campaign of this many sample
        /// rows, then `wvb merge`, `fit` and `report` on it, timed with their peak memory.
        #[arg(long, value_name = "ROWS")]
        data: Option<u64>,
        /// Shards of the synthetic campaign (with --data; default 1000).
        #[arg(long, requires = "data")]
        shards: Option<u64>,
        /// Keep the synthetic campaign in this directory (with --data; default a temporary one,
        /// removed afterwards).
        #[arg(long, requires = "data")]
        out: Option<std::path::PathBuf>,
        /// Time Sutong samples without and with the 49.8 m/s deck wind instead.
        #[arg(long)]
        wind: bool,
        /// Time the Sutong rush-hour window (sutong_day_80, heaviest window) instead.
        #[arg(long)]
        sutong_rush: bool,
        /// With --sutong-rush: also time the window with a steady T1 crosswind of this speed
        /// (m/s) on every truck and unilateral tyres, interleaved with the other runs
        /// (docs/vehicles.md).
        #[arg(long, requires = "sutong_rush", value_name = "MPS")]
        unilateral_wind: Option<f64>,
        /// With --sutong-rush: also time the window with the 20 m/s vehicle wind, slip-angle
        /// tyres and a driver on every truck (free lateral motion, docs/vehicles.md).
        #[arg(long, requires = "sutong_rush")]
        lateral: bool,
    },
    /// Run the built-in validation suite (closed forms, published benchmarks, convergence).
    Validate,
    /// Random fields: road roughness and turbulent wind.
    #[command(subcommand)]
    Field(cli::field::FieldCmd),
    /// Traffic records: summaries, fleet fitting and generation.
    #[command(subcommand)]
    Traffic(cli::traffic::TrafficCmd),
    /// Deck aerodynamics: flutter and buffeting analyses of a scenario's [wind.deck].
    #[command(subcommand)]
    Wind(cli::wind::WindCmd),
    /// Vehicles in wind: quasi-static accident wind speeds of the [vehicle_wind] classes.
    #[command(subcommand)]
    Vehicle(cli::vehicle::VehicleCmd),
    /// ISO 2631-1 weighted RMS, a_v, VDV and comfort level of an acceleration record.
    Comfort(cli::comfort::ComfortArgs),
}

fn main() -> ExitCode {
    // A closed pipe (`wvb traffic summary … | head`) ends the program quietly, as it does any
    // Unix tool, instead of a panic on the next print.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of one signal before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let args = Args::parse();
    let result = match args.cmd {
        Cmd::Run(a) => cli::run::run(a),
        Cmd::Merge(a) => cli::run::merge(a),
        Cmd::Fit(a) => cli::run::fit(a),
        Cmd::Slurm(a) => cli::slurm::run(a),
        Cmd::Summary(a) => cli::summary::run(a),
        Cmd::Report(a) => cli::run::report(a),
        Cmd::Sweep(a) => cli::sweep::run(a),
        Cmd::Calibrate(a) => cli::calibrate::run(a),
        Cmd::Modal(a) => cli::modal::run(a),
        Cmd::Simulate(a) => cli::simulate::run(a),
        Cmd::Bench {
            data: Some(rows),
            shards,
            out,
            ..
        } => cli::bench_data::run(rows, shards, out),
        Cmd::Bench {
            wind: true,
            samples,
            ..
        } => cli::bench::wind(samples),
        Cmd::Bench {
            campaign: true,
            samples,
            ..
        } => cli::bench::campaign(samples),
        Cmd::Bench {
            sutong_rush: true,
            repeats,
            unilateral_wind,
            lateral,
            ..
        } => cli::bench::sutong_rush(repeats, unilateral_wind, lateral),
        Cmd::Bench { repeats, .. } => cli::bench::run(repeats),
        Cmd::Validate => cli::validate::run(),
        Cmd::Field(c) => cli::field::run(c),
        Cmd::Traffic(c) => cli::traffic::run(c),
        Cmd::Wind(c) => cli::wind::run(c),
        Cmd::Vehicle(c) => cli::vehicle::run(c),
        Cmd::Comfort(a) => cli::comfort::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            // 3: a campaign that finished with too many failed samples; 2: any other error
            if e.downcast_ref::<wvb::campaign::TooManyFailed>().is_some() {
                ExitCode::from(3)
            } else {
                ExitCode::from(2)
            }
        }
    }
}

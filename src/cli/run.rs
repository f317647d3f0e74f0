//! `wvb run`, `wvb merge`, `wvb fit`, `wvb report`: Monte Carlo campaigns.
use std::path::PathBuf;

use anyhow::Result;
use wvb::campaign::store::Shard;
use wvb::campaign::{self, Campaign, Overrides};
use wvb::scenario::Scenario;

#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Scenario file (TOML) with [campaign] and [traffic]; the embedded quickstart when omitted.
    pub scenario: Option<PathBuf>,
    /// Number of samples (overrides campaign.samples).
    #[arg(long)]
    pub samples: Option<u64>,
    /// Campaign seed (overrides campaign.seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output directory (default results/<scenario name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default SLURM_CPUS_PER_TASK, else all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Run only shard i of n (0-based), writing a shard file for `wvb merge`.
    #[arg(long)]
    pub shard: Option<String>,
    /// Complete an interrupted run in the same output directory.
    #[arg(long)]
    pub resume: bool,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(a: RunArgs) -> Result<()> {
    let sc = match &a.scenario {
        Some(p) => Scenario::load(p)?,
        None => Scenario::embedded_quickstart()?,
    };
    let ov = Overrides {
        samples: a.samples,
        seed: a.seed,
        out: a.out,
        threads: a.threads,
        shard: a.shard.as_deref().map(Shard::parse).transpose()?,
        resume: a.resume,
        quiet: a.quiet,
    };
    let c = Campaign::new(sc, &ov)?;
    for w in c.warnings() {
        eprintln!("warning: {w}");
    }
    for n in c.input_notes() {
        eprintln!("note: {n}");
    }
    let s = campaign::run(&c, &ov)?;
    println!(
        "{}: {} samples computed, {} already done, {:.1} s wall, {:.3} CPU-s per sample ({} threads)",
        c.scenario.name,
        s.computed,
        s.skipped,
        s.elapsed_s,
        s.cpu_s / s.computed.max(1) as f64,
        campaign::thread_count(ov.threads)
    );
    if s.merged {
        super::summary::print(&s.out)?;
        s.verdict()
    } else {
        println!(
            "shard {} written to {}; join the shards with `wvb merge {}`",
            c.run.shard.label(),
            s.out.display(),
            s.out.display()
        );
        Ok(())
    }
}

#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Directories holding shard files (shard-<i>-of-<n>.parquet/.json).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Output directory (default: the first directory); a different finished campaign there is
    /// never overwritten.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn merge(a: MergeArgs) -> Result<()> {
    let out = a.out.clone().unwrap_or_else(|| a.dirs[0].clone());
    let m = campaign::merge_dirs(&out, &a.dirs)?;
    println!(
        "merged {} into {}",
        a.dirs
            .iter()
            .map(|d| d.display().to_string())
            .collect::<Vec<_>>()
            .join(", "),
        out.display()
    );
    super::summary::print(&out)?;
    campaign::RunSummary {
        computed: 0,
        skipped: 0,
        out,
        merged: true,
        elapsed_s: 0.0,
        cpu_s: 0.0,
        manifest: Some(m),
    }
    .verdict()
}

#[derive(Debug, clap::Args)]
pub struct DirArgs {
    /// Campaign output directory.
    pub dir: PathBuf,
}

pub fn fit(a: DirArgs) -> Result<()> {
    wvb::campaign::aggregate::fit_directory(&a.dir)?;
    println!("wrote {}/fits.parquet and codes.parquet", a.dir.display());
    super::summary::print(&a.dir)
}

pub fn report(a: DirArgs) -> Result<()> {
    let files = wvb::output::report::write_report(&a.dir)?;
    println!(
        "wrote {} plots into {}/report/",
        files.len(),
        a.dir.display()
    );
    Ok(())
}

//! `wvb sweep SCENARIO`: runs a calibration sweep (every point its own campaign), merges its
//! shards, lists its points, or writes its Slurm jobs.
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use wvb::calibration::runner::{self, parse_points, SweepOptions, SweepSummary};
use wvb::calibration::slurm::SweepSlurmPlan;
use wvb::calibration::Sweep;
use wvb::campaign::slurm::{parse_only, submit};
use wvb::campaign::store::Shard;
use wvb::output::table::read_parquet;

#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// Scenario file with a [sweep] section (or a sweep file with `sweep.base`).
    pub scenario: PathBuf,
    /// Points to run: `i`, `i..j` (j excluded), `i..=j` or a comma list (default all).
    #[arg(long)]
    pub points: Option<String>,
    /// Run only sample shard i of n (0-based) of each selected point; join with --merge.
    #[arg(long)]
    pub shard: Option<String>,
    /// Complete interrupted points in the same output directory.
    #[arg(long)]
    pub resume: bool,
    /// Worker threads (default SLURM_CPUS_PER_TASK, else all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Samples per point (overrides campaign.samples).
    #[arg(long)]
    pub samples: Option<u64>,
    /// Campaign seed of every point (overrides campaign.seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output directory (default sweep.out, else results/<scenario name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
    /// Print the points (index, directory, levels, keys set) and exit.
    #[arg(long)]
    pub list: bool,
    /// Print the scenario of point K (TOML, valid beside the sweep file) and exit.
    #[arg(long, value_name = "K")]
    pub print_point: Option<usize>,
    /// Merge every point's shard files and write calibration.parquet.
    #[arg(long)]
    pub merge: bool,
    /// Write Slurm jobs: an array over points × shards and a merge job.
    #[arg(long)]
    pub slurm: bool,
    /// Sample shards per point of the Slurm array.
    #[arg(long, default_value_t = 1)]
    pub shards_per_point: u64,
    /// CPUs per Slurm task (the worker pool of each task).
    #[arg(long, default_value_t = 1)]
    pub cpus_per_task: u32,
    /// Slurm partition.
    #[arg(long)]
    pub partition: Option<String>,
    /// Time limit per task (Slurm format, e.g. 02:00:00).
    #[arg(long)]
    pub time: Option<String>,
    /// Re-run only these array tasks, e.g. 3,7.
    #[arg(long)]
    pub only: Option<String>,
    /// Submit the Slurm jobs with sbatch (otherwise only write them).
    #[arg(long)]
    pub submit: bool,
}

pub fn run(a: SweepArgs) -> Result<()> {
    let mut sweep = Sweep::load(&a.scenario)?;
    if let Some(o) = &a.out {
        sweep.out = o.clone();
    }
    if a.list {
        for p in &sweep.points {
            let toml = sweep.point_table(p.index)?;
            let sets: Vec<String> = sweep
                .factors
                .iter()
                .filter(|f| !f.key.is_empty())
                .map(|f| {
                    let mut v: Option<&toml::Value> = None;
                    let mut t = Some(&toml);
                    for seg in f.key.split('.') {
                        v = t.and_then(|t| t.get(seg));
                        t = v.and_then(|v| v.as_table());
                    }
                    format!("{} = {}", f.key, v.map_or("?".into(), |v| v.to_string()))
                })
                .collect();
            println!(
                "{:>4}  {}  {}  [{}]",
                p.index,
                sweep.point_dir(p.index).display(),
                p.label,
                sets.join("; ")
            );
        }
        return Ok(());
    }
    if let Some(k) = a.print_point {
        print!("{}", sweep.point_toml(k)?);
        return Ok(());
    }
    let opts = SweepOptions {
        points: a.points.as_deref().map(parse_points).transpose()?,
        samples: a.samples,
        seed: a.seed,
        threads: a.threads,
        shard: a.shard.as_deref().map(Shard::parse).transpose()?,
        resume: a.resume,
        quiet: a.quiet,
    };
    if a.slurm {
        return slurm(&a, &sweep, &opts);
    }
    if a.submit || a.only.is_some() {
        bail!("--submit and --only go with --slurm");
    }
    let s = if a.merge {
        if opts.points.is_some() || opts.shard.is_some() {
            bail!("--merge merges every point: leave out --points and --shard");
        }
        runner::merge(&sweep, &opts)?
    } else {
        runner::run(&sweep, &opts)?
    };
    report(&sweep, &opts, &s)
}

fn report(sweep: &Sweep, opts: &SweepOptions, s: &SweepSummary) -> Result<()> {
    let (computed, skipped): (u64, u64) =
        s.points.iter().fold((0, 0), |(c, k), p| (c + p.1, k + p.2));
    if !s.points.is_empty() {
        println!(
            "{}: {} points run, {computed} samples computed, {skipped} already done, {:.1} s",
            sweep.name,
            s.points.len(),
            s.elapsed_s
        );
    }
    if let Some(sh) = opts.shard {
        println!(
            "shard {} of the points written; when every shard of every point is done, join them with `wvb sweep {} --out {} --merge`",
            sh.label(),
            sweep.origin,
            sweep.out.display()
        );
        return Ok(());
    }
    match &s.table {
        Some(path) => {
            print_table(path)?;
            println!(
                "wrote {}; fit and plot with `wvb calibrate {}`",
                path.display(),
                sweep.out.display()
            );
        }
        None => println!(
            "{} of {} points not complete yet ({}); calibration.parquet is written when all are",
            s.incomplete.len(),
            sweep.points.len(),
            s.incomplete
                .iter()
                .map(|k| k.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
    Ok(())
}

/// Prints the calibration table: one line per row with the characteristic value, its interval
/// and the road codes.
fn print_table(path: &std::path::Path) -> Result<()> {
    let t = read_parquet(path)?;
    let ctx = || path.display().to_string();
    let s = |n: &str| -> Result<Vec<String>> { Ok(t.strs(n).with_context(ctx)?.to_vec()) };
    let f = |n: &str| -> Result<Vec<f64>> { Ok(t.f64s(n).with_context(ctx)?.to_vec()) };
    let (label, point, q) = (s("sweep_label")?, s("point")?, s("quantity")?);
    let (l, f1, ch, lo, hi) = (
        f("span_length_m")?,
        f("f1_hz")?,
        f("characteristic")?,
        f("ci_lower")?,
        f("ci_upper")?,
    );
    let codes: Vec<Vec<f64>> = [
        "aashto_1996",
        "aashto_lrfd",
        "jtg_d60_2004",
        "ohbdc_1983",
        "ohbdc_1991",
    ]
    .iter()
    .map(|c| f(c))
    .collect::<Result<_>>()
    .context("calibration.parquet")?;
    let w = label.iter().map(|x| x.len()).max().unwrap_or(5).max(5);
    println!(
        "{:<w$}  {:<6} {:<12} {:>6} {:>6}  {:>7} {:>17}  {:>6} {:>6} {:>6} {:>6} {:>6}",
        "point",
        "resp.",
        "quantity",
        "L (m)",
        "f1",
        "(1+I)k",
        "90% CI",
        "AASHTO",
        "LRFD",
        "JTG",
        "OH83",
        "OH91"
    );
    for i in 0..label.len() {
        println!(
            "{:<w$}  {:<6} {:<12} {:>6.1} {:>6.3}  {:>7.4} [{:>7.4}, {:>7.4}]  {:>6.3} {:>6.3} {:>6.3} {:>6.3} {:>6.3}",
            label[i], point[i], q[i], l[i], f1[i], ch[i], lo[i], hi[i],
            codes[0][i], codes[1][i], codes[2][i], codes[3][i], codes[4][i]
        );
    }
    Ok(())
}

fn slurm(a: &SweepArgs, sweep: &Sweep, opts: &SweepOptions) -> Result<()> {
    if opts.shard.is_some() || a.merge {
        bail!("--slurm writes the shard and merge jobs itself: leave out --shard and --merge");
    }
    let points = opts.selected(sweep)?;
    // every point is validated (and its sample count known) before anything is submitted
    let mut samples = u64::MAX;
    for &k in &points {
        let c = runner::point_campaign(sweep, k, opts)?;
        samples = samples.min(c.run.samples);
    }
    runner::claim(sweep)?;
    let abs = |p: &std::path::Path| {
        std::fs::canonicalize(p).with_context(|| format!("cannot resolve {}", p.display()))
    };
    let plan = SweepSlurmPlan {
        job_name: format!("wvb-sweep-{}", sweep.name),
        wvb: std::env::current_exe().context("cannot find the wvb binary")?,
        sweep_file: abs(&a.scenario)?,
        out: abs(&sweep.out)?,
        points,
        shards: a.shards_per_point,
        cpus_per_task: a.cpus_per_task,
        partition: a.partition.clone(),
        time: a.time.clone(),
        samples: a.samples,
        seed: a.seed,
        only: a.only.as_deref().map(parse_only).transpose()?,
    };
    plan.check(samples)?;
    let (array, merge) = plan.write()?;
    println!("wrote {} and {}", array.display(), merge.display());
    if a.submit {
        let (ja, jm) = submit(&array, &merge)?;
        println!(
            "submitted array job {ja} ({} tasks) and merge job {jm} (afterany:{ja})",
            plan.only
                .as_ref()
                .map_or(plan.tasks() as usize, |l| l.len())
        );
    } else {
        println!(
            "submit with: jid=$(sbatch --parsable {}) && sbatch --dependency=afterany:$jid {}",
            array.display(),
            merge.display()
        );
    }
    Ok(())
}

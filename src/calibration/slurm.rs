//! Slurm jobs for a sweep: one array over (point, sample shard) pairs — task k runs shard
//! k mod S of the k/S-th selected point with `wvb sweep --points P --shard s/S --resume` — and a
//! merge job (`--dependency=afterany`) running `wvb sweep --merge`, which merges every point's
//! shards and writes calibration.parquet, or fails naming the missing points and shards (re-run
//! those tasks with `--only`). Submission: `campaign::slurm::submit`.

use crate::shared::fsio::write_atomic;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};

use crate::campaign::slurm::{
    check_only, only_suffix, override_flags, sbatch_header, shell_quote as quote,
};

/// What the sweep's scripts run and where.
#[derive(Debug, Clone)]
pub struct SweepSlurmPlan {
    pub job_name: String,
    /// Absolute paths: the wvb binary, the sweep file, the sweep's output directory.
    pub wvb: PathBuf,
    pub sweep_file: PathBuf,
    pub out: PathBuf,
    /// Sweep points covered (the array's point list).
    pub points: Vec<usize>,
    /// Sample shards per point.
    pub shards: u64,
    pub cpus_per_task: u32,
    pub partition: Option<String>,
    pub time: Option<String>,
    pub samples: Option<u64>,
    pub seed: Option<u64>,
    /// Re-run only these array indices.
    pub only: Option<Vec<u64>>,
}

impl SweepSlurmPlan {
    /// Array tasks: points × shards.
    pub fn tasks(&self) -> u64 {
        self.points.len() as u64 * self.shards
    }

    /// Checks the plan against the sweep and the samples per point.
    pub fn check(&self, samples_per_point: u64) -> Result<()> {
        if self.shards == 0 {
            bail!("--shards-per-point must be at least 1");
        }
        if self.shards > samples_per_point {
            bail!("--shards-per-point {} exceeds the {samples_per_point} samples of a point: each shard must cover a range of samples", self.shards);
        }
        if self.points.is_empty() {
            bail!("no sweep points selected");
        }
        if self.tasks() > 1000 {
            bail!("{} points × {} shards = {} array tasks: Slurm's default MaxArraySize is 1001; use fewer shards per point or split the points (--points)", self.points.len(), self.shards, self.tasks());
        }
        check_only(self.only.as_deref(), self.tasks())
    }

    fn overrides(&self) -> String {
        override_flags(self.samples, self.seed)
    }

    fn suffix(&self) -> String {
        only_suffix(self.only.as_deref())
    }

    fn header(&self, name: &str, log: &str) -> String {
        sbatch_header(
            name,
            &self.out.join("slurm").join(log),
            self.partition.as_deref(),
            self.time.as_deref(),
        )
    }

    /// The array script.
    pub fn array_script(&self) -> String {
        let array = match &self.only {
            Some(l) => l.iter().map(u64::to_string).collect::<Vec<_>>().join(","),
            None => format!("0-{}", self.tasks() - 1),
        };
        let points = self
            .points
            .iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(" ");
        format!(
            "{}#SBATCH --array={array}\n#SBATCH --cpus-per-task={}\n#SBATCH --ntasks=1\nset -euo pipefail\n# task k: shard k mod S of point POINTS[k / S]; the worker pool is sized from SLURM_CPUS_PER_TASK\nPOINTS=({points})\nS={}\nk=$SLURM_ARRAY_TASK_ID\nexec {} sweep {} --out {} --points \"${{POINTS[$((k / S))]}}\" --shard \"$((k % S))/$S\"{} --resume --quiet\n",
            self.header(&format!("{}-points", self.job_name), "task-%a.log"),
            self.cpus_per_task,
            self.shards,
            quote(&self.wvb),
            quote(&self.sweep_file),
            quote(&self.out),
            self.overrides()
        )
    }

    /// The merge script.
    pub fn merge_script(&self) -> String {
        format!(
            "{}#SBATCH --cpus-per-task=1\n#SBATCH --ntasks=1\nset -euo pipefail\nexec {} sweep {} --out {} --merge{}\n",
            self.header(
                &format!("{}-merge", self.job_name),
                &format!("merge{}.log", self.suffix())
            ),
            quote(&self.wvb),
            quote(&self.sweep_file),
            quote(&self.out),
            self.overrides()
        )
    }

    /// Writes both scripts into OUT/slurm/ and returns their paths.
    pub fn write(&self) -> Result<(PathBuf, PathBuf)> {
        let dir = self.out.join("slurm");
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create {}", dir.display()))?;
        let s = self.suffix();
        let (a, m) = (
            dir.join(format!("array{s}.sbatch")),
            dir.join(format!("merge{s}.sbatch")),
        );
        write_atomic(&a, self.array_script().as_bytes())?;
        write_atomic(&m, self.merge_script().as_bytes())?;
        Ok((a, m))
    }
}

//! Slurm job arrays for a campaign: an array whose task k runs `wvb run --shard k/N` over its
//! range of samples, and a merge job (dependency `afterany`, so it runs even when a task failed)
//! that verifies every shard and writes the merged tables — or exits non-zero naming the shards
//! to re-run (`wvb slurm … --only 3,7`).

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{anyhow, bail, Context, Result};

use crate::shared::fsio::write_atomic;

/// What the scripts run and where.
#[derive(Debug, Clone)]
pub struct SlurmPlan {
    pub job_name: String,
    /// Absolute paths: the wvb binary, the scenario, the output directory.
    pub wvb: PathBuf,
    pub scenario: PathBuf,
    pub out: PathBuf,
    pub tasks: u64,
    pub cpus_per_task: u32,
    pub partition: Option<String>,
    pub time: Option<String>,
    pub samples: Option<u64>,
    pub seed: Option<u64>,
    /// Run only these array indices (re-runs).
    pub only: Option<Vec<u64>>,
}

/// `p` single-quoted for bash.
pub fn shell_quote(p: &Path) -> String {
    format!("'{}'", p.to_string_lossy().replace('\'', "'\\''"))
}

/// The `#!/bin/bash` and `#SBATCH` lines every wvb job starts with: job name, log file, and the
/// optional partition and time limit.
pub fn sbatch_header(
    name: &str,
    log: &Path,
    partition: Option<&str>,
    time: Option<&str>,
) -> String {
    let mut h = format!(
        "#!/bin/bash\n#SBATCH --job-name={name}\n#SBATCH --output={}\n",
        log.display()
    );
    if let Some(p) = partition {
        h += &format!("#SBATCH --partition={p}\n");
    }
    if let Some(t) = time {
        h += &format!("#SBATCH --time={t}\n");
    }
    h
}

/// The ` --samples N --seed S` flags every task passes on (empty when neither is set).
pub fn override_flags(samples: Option<u64>, seed: Option<u64>) -> String {
    let mut s = String::new();
    if let Some(n) = samples {
        s += &format!(" --samples {n}");
    }
    if let Some(x) = seed {
        s += &format!(" --seed {x}");
    }
    s
}

/// The script and log name suffix of a re-run of the array indices `only` (`-only-3_7`; empty
/// for the whole array).
pub fn only_suffix(only: Option<&[u64]>) -> String {
    only.map_or(String::new(), |l| {
        format!(
            "-only-{}",
            l.iter().map(u64::to_string).collect::<Vec<_>>().join("_")
        )
    })
}

/// Refuses an `--only` index outside the array's 0..tasks.
pub fn check_only(only: Option<&[u64]>, tasks: u64) -> Result<()> {
    if let Some(k) = only.and_then(|l| l.iter().find(|&&k| k >= tasks)) {
        bail!("--only {k}: tasks are numbered 0..{tasks}");
    }
    Ok(())
}

impl SlurmPlan {
    pub fn check(&self, total_samples: u64) -> Result<()> {
        if self.tasks == 0 {
            bail!("--tasks must be at least 1");
        }
        if self.tasks > total_samples {
            bail!("--tasks {} exceeds the {total_samples} samples: each task must cover a range of samples", self.tasks);
        }
        if self.tasks > 1000 {
            bail!(
                "--tasks {}: Slurm's default MaxArraySize is 1001; use fewer, larger tasks",
                self.tasks
            );
        }
        check_only(self.only.as_deref(), self.tasks)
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

    /// The array script: task k runs shard k of N (a requeued task resumes its own parts).
    pub fn array_script(&self) -> String {
        let array = match &self.only {
            Some(list) => list
                .iter()
                .map(|k| k.to_string())
                .collect::<Vec<_>>()
                .join(","),
            None => format!("0-{}", self.tasks - 1),
        };
        format!(
            "{}#SBATCH --array={array}\n#SBATCH --cpus-per-task={}\n#SBATCH --ntasks=1\nset -euo pipefail\n# the worker pool is sized from SLURM_CPUS_PER_TASK\nexec {} run {} --shard \"$SLURM_ARRAY_TASK_ID/{}\" --out {}{} --resume --quiet\n",
            self.header(&format!("{}-shards", self.job_name), "shard-%a.log"),
            self.cpus_per_task,
            shell_quote(&self.wvb),
            shell_quote(&self.scenario),
            self.tasks,
            shell_quote(&self.out),
            self.overrides()
        )
    }

    /// The merge script: verifies the shards and writes samples, fits, codes and the manifest.
    pub fn merge_script(&self) -> String {
        format!(
            "{}#SBATCH --cpus-per-task=1\n#SBATCH --ntasks=1\nset -euo pipefail\nexec {} merge {}\n",
            self.header(&format!("{}-merge", self.job_name), &format!("merge{}.log", self.suffix())),
            shell_quote(&self.wvb),
            shell_quote(&self.out)
        )
    }

    /// Writes both scripts into OUT/slurm/ and returns their paths.
    pub fn write(&self) -> Result<(PathBuf, PathBuf)> {
        let dir = self.out.join("slurm");
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create {}", dir.display()))?;
        let suffix = self.suffix();
        let (a, m) = (
            dir.join(format!("array{suffix}.sbatch")),
            dir.join(format!("merge{suffix}.sbatch")),
        );
        write_atomic(&a, self.array_script().as_bytes())?;
        write_atomic(&m, self.merge_script().as_bytes())?;
        Ok((a, m))
    }
}

/// Submits the array and the merge job (afterany); returns their job ids.
pub fn submit(array: &Path, merge: &Path) -> Result<(String, String)> {
    let sbatch = |args: &[&str]| -> Result<String> {
        let out = Command::new("sbatch").args(args).output().map_err(|e| {
            anyhow!("cannot run sbatch ({e}): is Slurm installed and SLURM_CONF set?")
        })?;
        if !out.status.success() {
            bail!(
                "sbatch {}: {}",
                args.join(" "),
                String::from_utf8_lossy(&out.stderr).trim()
            );
        }
        let text = String::from_utf8_lossy(&out.stdout);
        Ok(text.trim().split(';').next().unwrap_or("").to_string())
    };
    let a = sbatch(&["--parsable", &array.to_string_lossy()])?;
    let m = sbatch(&[
        "--parsable",
        &format!("--dependency=afterany:{a}"),
        &merge.to_string_lossy(),
    ])?;
    Ok((a, m))
}

/// Parses `--only 3,7`.
pub fn parse_only(s: &str) -> Result<Vec<u64>> {
    let mut v: Vec<u64> = s
        .split(',')
        .map(|x| {
            x.trim()
                .parse::<u64>()
                .map_err(|_| anyhow!("--only `{s}`: `{x}` is not a task index"))
        })
        .collect::<Result<_>>()?;
    v.sort_unstable();
    v.dedup();
    if v.is_empty() {
        bail!("--only needs at least one task index");
    }
    Ok(v)
}

//! `wvb bench --data N`: the data-path benchmark. Writes a synthetic sharded campaign of N sample
//! rows ([`wvb::campaign::synthetic`]: real shard files of the quickstart campaign, made-up
//! numbers), then runs `wvb merge`, `wvb fit` and `wvb report` on it, each as its own process
//! of this executable, and prints per step the wall time, the CPU time and the peak resident
//! memory (the child's `ru_maxrss`, as `/usr/bin/time -v` reports it).
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

use anyhow::{anyhow, bail, Context, Result};
use wvb::campaign::synthetic::write_synthetic;

/// Wall time (s), CPU time (user + system, s) and peak RSS (MB) of one child process.
struct Measured {
    wall_s: f64,
    cpu_s: f64,
    max_rss_mb: f64,
}

/// Runs `exe args…` with its standard output discarded and waits for it with `wait4`, which returns the
/// child's own resource usage.
fn run_measured(exe: &Path, args: &[&str]) -> Result<Measured> {
    let t = Instant::now();
    let child = Command::new(exe)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .with_context(|| format!("cannot start {}", exe.display()))?;
    let pid = child.id() as libc::pid_t;
    let mut status: libc::c_int = 0;
    // SAFETY: wait4 writes the status and the rusage struct it is given; the child is ours and
    // is reaped here (its `Child` handle is not waited on again).
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut ru) };
    let wall_s = t.elapsed().as_secs_f64();
    if r != pid {
        bail!(
            "waiting for `wvb {}`: {}",
            args.join(" "),
            std::io::Error::last_os_error()
        );
    }
    if !(libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0) {
        bail!(
            "`wvb {}` failed (wait status {status}; its messages are above)",
            args.join(" ")
        );
    }
    let tv = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    Ok(Measured {
        wall_s,
        cpu_s: tv(ru.ru_utime) + tv(ru.ru_stime),
        // Linux reports ru_maxrss in KiB
        max_rss_mb: ru.ru_maxrss as f64 / 1024.0,
    })
}

pub fn run(rows: u64, shards: Option<u64>, out: Option<PathBuf>) -> Result<()> {
    let keep = out.is_some();
    let dir = out.unwrap_or_else(|| {
        std::env::temp_dir().join(format!("wvb-bench-data-{}", std::process::id()))
    });
    let shards = shards.unwrap_or(1000);
    let t = Instant::now();
    let s = write_synthetic(&dir, rows, shards, 1)?;
    println!(
        "synthetic campaign: {} rows ({} samples x {} responses) in {} shards, written in {:.1} s to {}",
        s.rows,
        s.samples,
        s.responses,
        s.shards,
        t.elapsed().as_secs_f64(),
        dir.display()
    );
    let exe =
        std::env::current_exe().map_err(|e| anyhow!("cannot find the wvb executable: {e}"))?;
    let d = dir.to_string_lossy().to_string();
    let mut steps = Vec::new();
    println!(
        "{:<8} {:>9} {:>9} {:>12}",
        "step", "wall s", "CPU s", "peak RSS MB"
    );
    for step in ["merge", "fit", "report"] {
        let m = run_measured(&exe, &[step, &d])?;
        println!(
            "{step:<8} {:>9.2} {:>9.2} {:>12.0}",
            m.wall_s, m.cpu_s, m.max_rss_mb
        );
        steps.push((step, m));
    }
    let sum = |names: &[&str]| {
        steps
            .iter()
            .filter(|(s, _)| names.contains(s))
            .fold((0.0, 0.0), |(w, c), (_, m)| (w + m.wall_s, c + m.cpu_s))
    };
    let peak = steps.iter().map(|(_, m)| m.max_rss_mb).fold(0.0, f64::max);
    let (w3, c3) = sum(&["merge", "fit", "report"]);
    let (w2, c2) = sum(&["merge", "report"]);
    println!("merge + fit + report: {w3:.2} s wall, {c3:.2} CPU-s; peak RSS {peak:.0} MB");
    println!(
        "merge + report (the merge writes the fits; `wvb fit` recomputes them): {w2:.2} s wall, {c2:.2} CPU-s"
    );
    println!("targets at 1e6 rows in 1000 shards: <= 60 s wall, <= 2048 MB");
    if keep {
        println!("kept {}", dir.display());
    } else {
        std::fs::remove_dir_all(&dir).ok();
    }
    Ok(())
}

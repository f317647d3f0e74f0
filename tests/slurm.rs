//! Distributed campaigns on a real Slurm cluster (scripts/local-slurm.sh starts a one-node
//! cluster; .ci/run does so before the tests). Where no cluster answers, the tests say they were
//! skipped and why; in CI (CI set) a missing cluster is a failure.

mod common;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use common::{assert_same_results, tmp, wvb};
use wvb::output::table::read_parquet;

const SCENARIO: &str = "tests/data/campaign_small.toml";

fn cluster_up() -> bool {
    let ok = Command::new("sinfo")
        .args(["-h", "-o", "%t"])
        .output()
        .map(|o| o.status.success() && !o.stdout.is_empty())
        .unwrap_or(false);
    if !ok {
        assert!(std::env::var("CI").is_err(), "CI must run the Slurm tests: start the cluster with scripts/local-slurm.sh start (SLURM_CONF={:?})", std::env::var("SLURM_CONF"));
        eprintln!("skipped: no Slurm cluster answers `sinfo` (start one with `sudo scripts/local-slurm.sh start` and export SLURM_CONF)");
    }
    ok
}

/// Runs `wvb slurm … --submit` and returns the two job ids.
fn submit(out: &Path, extra: &[&str]) -> (String, String) {
    let o = wvb()
        .args([
            "slurm",
            SCENARIO,
            "--tasks",
            "4",
            "--cpus-per-task",
            "1",
            "--submit",
            "--out",
        ])
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        o.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let ids: Vec<String> = text
        .split_whitespace()
        .filter(|w| w.chars().all(|c| c.is_ascii_digit()) && !w.is_empty())
        .map(String::from)
        .collect();
    assert!(ids.len() >= 2, "no job ids in: {text}");
    (ids[0].clone(), ids[1].clone())
}

/// Polls squeue until the jobs are gone (timeout 300 s).
fn wait(ids: &[&str]) {
    let t0 = Instant::now();
    loop {
        let o = Command::new("squeue")
            .args(["-h", "-j", &ids.join(",")])
            .output()
            .unwrap();
        if String::from_utf8_lossy(&o.stdout).trim().is_empty() {
            return;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "jobs {ids:?} still queued after 300 s"
        );
        std::thread::sleep(Duration::from_millis(500));
    }
}

#[test]
fn array_campaign_matches_a_local_run_and_a_failed_shard_is_rerun() {
    if !cluster_up() {
        return;
    }
    // local reference
    let local = tmp("local");
    let o = wvb()
        .args(["run", SCENARIO, "--quiet", "--out"])
        .arg(&local)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let reference = read_parquet(&local.join("samples.parquet")).unwrap();

    // 1. a 4-task array and its merge job
    let out = tmp("array");
    let (a, m) = submit(&out, &[]);
    wait(&[&a, &m]);
    let merged = out.join("samples.parquet");
    assert!(
        merged.exists(),
        "merge job wrote no samples.parquet; log:\n{}",
        std::fs::read_to_string(out.join("slurm/merge.log")).unwrap_or_default()
    );
    assert_same_results(
        &reference,
        &read_parquet(&merged).unwrap(),
        "array vs local",
    );
    for f in ["fits.parquet", "codes.parquet", "manifest.json"] {
        assert!(out.join(f).exists(), "{f}");
    }
    let script = std::fs::read_to_string(out.join("slurm/array.sbatch")).unwrap();
    assert!(
        script.contains("#SBATCH --array=0-3")
            && script.contains("--shard \"$SLURM_ARRAY_TASK_ID/4\"")
    );
    assert!(std::fs::read_to_string(out.join("slurm/merge.sbatch"))
        .unwrap()
        .contains(" merge "));

    // 2. shard 2 fails (a stale run file of another campaign blocks it); the merge job reports it
    let out = tmp("failing");
    std::fs::create_dir_all(&out).unwrap();
    let stale = out.join("run-2-of-4.json");
    std::fs::write(&stale, r#"{"scenario_name":"other","scenario_hash":"0000000000000000","traffic_file":null,"traffic_hash":null,"wvb_version":"0.1.0","seed":1,"samples":12,"shard":{"index":2,"count":4}}"#).unwrap();
    let (a, m) = submit(&out, &[]);
    wait(&[&a, &m]);
    assert!(
        !out.join("samples.parquet").exists(),
        "merged despite a failed shard"
    );
    let log = std::fs::read_to_string(out.join("slurm/merge.log")).unwrap();
    assert!(
        log.contains("shard(s) 2 of 4 missing"),
        "merge log does not name the shard:\n{log}"
    );
    // re-running only that shard completes the campaign
    std::fs::remove_file(&stale).unwrap();
    let (a, m) = submit(&out, &["--only", "2"]);
    wait(&[&a, &m]);
    assert!(
        out.join("samples.parquet").exists(),
        "re-run did not complete; log:\n{}",
        std::fs::read_to_string(out.join("slurm/merge-only-2.log")).unwrap_or_default()
    );
    assert_same_results(
        &reference,
        &read_parquet(&out.join("samples.parquet")).unwrap(),
        "re-run shard vs local",
    );
}

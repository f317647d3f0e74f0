//! Campaigns through the real binary: determinism over threads and shards, kill and resume,
//! merge verification, the lock and the fingerprint, failed writes, the failed-share verdict,
//! third-party WIM records with 7- and 9-axle vehicles, and the tables as a second Parquet reader
//! (pyarrow) sees them.

mod common;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::{
    assert_same_results, fails, have_pyarrow, manifest, ok, ok_both, repo, samples,
    scenario_variant, tmp, tmp_dir, wvb,
};
use wvb::output::table::{read_parquet, Column};

const SCENARIO: &str = "tests/data/campaign_small.toml";

fn run(out: &Path, extra: &[&str]) -> String {
    ok(wvb()
        .args(["run", SCENARIO, "--quiet", "--out"])
        .arg(out)
        .args(extra))
}

fn run_cmd(scenario: &Path, out: &Path, extra: &[&str]) -> Command {
    let mut c = wvb();
    c.arg("run")
        .arg(scenario)
        .args(["--quiet", "--out"])
        .arg(out)
        .args(extra);
    c
}

/// Starts a 40-sample run and SIGKILLs it once a few batches are on disk.
fn start_and_kill(scenario: &Path, out: &Path) {
    let mut child: Child = run_cmd(scenario, out, &["--samples", "40", "--threads", "2"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    loop {
        let n = std::fs::read_dir(out.join("parts"))
            .map(|d| d.count())
            .unwrap_or(0);
        if n >= 3 || t0.elapsed() > Duration::from_secs(120) {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        !out.join("samples.parquet").exists(),
        "the run finished before it could be killed"
    );
}

#[test]
fn threads_and_shards_give_identical_samples() {
    let (a, b, c) = (tmp("t1"), tmp("t2"), tmp("shards"));
    let text = run(&a, &["--threads", "1"]);
    assert!(text.contains("samples computed"), "{text}");
    run(&b, &["--threads", "2"]);
    let ta = samples(&a);
    assert_eq!(ta.n_rows(), 12 * 6, "12 samples × 3 points × 2 quantities");
    assert_same_results(&ta, &samples(&b), "threads 1 vs 2");
    for i in 0..4 {
        let text = run(&c, &["--shard", &format!("{i}/4"), "--threads", "1"]);
        assert!(text.contains("wvb merge"), "{text}");
    }
    ok(wvb().arg("merge").arg(&c));
    assert_same_results(&ta, &samples(&c), "1 shard vs 4 shards merged");
    for f in ["fits.parquet", "codes.parquet", "manifest.json"] {
        assert!(a.join(f).exists() && c.join(f).exists(), "{f}");
    }
    let m = manifest(&a);
    assert_eq!(m["samples"], 12);
    assert_eq!(m["campaign_seed"], 7);
    assert_eq!(m["scenario_hash"].as_str().unwrap().len(), 16);
    assert_eq!(m["fingerprint"], manifest(&c)["fingerprint"]);
    // the first frequency and the spans travel in the manifest (wvb fit needs no basis)
    assert!(m["f1_hz"].as_f64().unwrap() > 1.0);
    assert_eq!(m["span_lengths_m"]["2"], 30.0);
    // the same seed in a fresh process reproduces the statistics exactly
    assert_same_results(
        &read_parquet(&a.join("fits.parquet")).unwrap(),
        &read_parquet(&c.join("fits.parquet")).unwrap(),
        "fits",
    );
    // a different seed gives different traffic
    let d = tmp("seed8");
    run(&d, &["--seed", "8"]);
    assert_ne!(samples(&d).column("seed"), ta.column("seed"));
}

#[test]
fn killed_run_resumes_to_the_same_tables() {
    let (reference, killed) = (tmp("ref"), tmp("killed"));
    run(&reference, &["--samples", "40", "--threads", "2"]);
    start_and_kill(&repo(SCENARIO), &killed);
    // the killed run's lock names a dead process: the next run takes it over, with a message;
    // without --resume it then refuses the directory
    let (_, err) = fails(&mut run_cmd(&repo(SCENARIO), &killed, &["--samples", "40"]));
    assert!(err.contains("taking over the stale lock"), "{err}");
    assert!(err.contains("--resume"), "{err}");
    let text = ok(&mut run_cmd(
        &repo(SCENARIO),
        &killed,
        &["--samples", "40", "--threads", "2", "--resume"],
    ));
    assert!(text.contains("already done"), "{text}");
    assert!(
        !text.contains(" 0 already done"),
        "nothing was kept from the killed run: {text}"
    );
    assert_same_results(
        &samples(&reference),
        &samples(&killed),
        "uninterrupted vs killed and resumed",
    );
}

#[test]
fn editing_the_records_between_kill_and_resume_is_refused() {
    let dir = tmp_dir("edited");
    let records = dir.join("records.csv");
    std::fs::copy(repo("traffic_data/sutong_day.csv"), &records).unwrap();
    let sc = scenario_variant(
        SCENARIO,
        &dir,
        "edited.toml",
        &[("../../traffic_data/sutong_day.csv", "records.csv")],
    );
    let out = dir.join("out");
    start_and_kill(&sc, &out);
    // one vehicle a little heavier: another campaign
    let text = std::fs::read_to_string(&records).unwrap();
    std::fs::write(&records, text.replacen("23390;", "23391;", 1)).unwrap();
    let (_, err) = fails(&mut run_cmd(&sc, &out, &["--samples", "40", "--resume"]));
    assert!(
        err.contains("records.csv changed") && err.contains("cannot be mixed"),
        "{err}"
    );
    // restoring the file lets the run resume
    std::fs::write(&records, text).unwrap();
    ok(&mut run_cmd(&sc, &out, &["--samples", "40", "--resume"]));
    // a part file of another campaign (another seed) in parts/ is refused, naming it
    let (other, seed99) = (dir.join("other"), dir.join("seed99"));
    start_and_kill(&sc, &other);
    let mut child = run_cmd(&sc, &seed99, &["--samples", "40", "--seed", "99"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while std::fs::read_dir(seed99.join("parts")).map_or(0, |d| d.count()) < 2
        && t0.elapsed() < Duration::from_secs(120)
    {
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let foreign = std::fs::read_dir(seed99.join("parts"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "parquet"))
        .unwrap();
    let planted = "s0-of-1-000000000000-000000000000-deadbeef.parquet";
    std::fs::copy(&foreign, other.join("parts").join(planted)).unwrap();
    let (_, err) = fails(&mut run_cmd(&sc, &other, &["--samples", "40", "--resume"]));
    assert!(
        err.contains(planted) && err.contains("foreign or swapped"),
        "{err}"
    );
}

#[test]
fn merge_refuses_incomplete_mixed_or_swapped_sets() {
    let dir = tmp("incomplete");
    for i in [0, 1, 3] {
        run(&dir, &["--shard", &format!("{i}/4")]);
    }
    let (_, err) = fails(wvb().arg("merge").arg(&dir));
    assert!(err.contains("shard(s) 2 of 4 missing"), "{err}");
    // a shard of another seed is refused
    let other = tmp("other");
    run(&other, &["--shard", "2/4", "--seed", "99"]);
    let (_, err) = fails(wvb().arg("merge").arg(&dir).arg(&other));
    assert!(err.contains("another campaign"), "{err}");
    // the right shard completes the campaign
    run(&dir, &["--shard", "2/4"]);
    // swapped shard files (1 ↔ 2) are refused by their metadata
    let (p1, p2) = (
        dir.join("shard-1-of-4.parquet"),
        dir.join("shard-2-of-4.parquet"),
    );
    let t = dir.join("swap.tmp");
    std::fs::rename(&p1, &t).unwrap();
    std::fs::rename(&p2, &p1).unwrap();
    std::fs::rename(&t, &p2).unwrap();
    let (_, err) = fails(wvb().arg("merge").arg(&dir));
    assert!(err.contains("foreign or swapped"), "{err}");
    std::fs::rename(&p1, &t).unwrap();
    std::fs::rename(&p2, &p1).unwrap();
    std::fs::rename(&t, &p2).unwrap();
    ok(wvb().arg("merge").arg(&dir));
    assert_eq!(samples(&dir).n_rows(), 72);
    // merging again reports the finished campaign
    let (_, err) = ok_both(wvb().arg("merge").arg(&dir));
    assert!(err.contains("already merged"), "{err}");
    // merge --out never overwrites a different finished campaign
    let finished = tmp("finished");
    run(&finished, &["--seed", "3"]);
    let before = std::fs::read(finished.join("samples.parquet")).unwrap();
    let shards = tmp("shards-again");
    for i in 0..2 {
        run(&shards, &["--shard", &format!("{i}/2")]);
    }
    let (_, err) = fails(wvb().arg("merge").arg(&shards).arg("--out").arg(&finished));
    assert!(err.contains("holds another finished campaign"), "{err}");
    assert_eq!(
        std::fs::read(finished.join("samples.parquet")).unwrap(),
        before
    );
}

/// A failed write stops the run naming the file; the finished samples stay and the run resumes;
/// a merge that could not write its tables is completed by the next `wvb merge`. Disk space is
/// limited with the shell's file-size limit (`ulimit -f`, SIGXFSZ ignored, so a write past it
/// fails with EFBIG exactly as on a full disk).
#[test]
fn failed_writes_stop_the_run_and_resume_cleanly() {
    let reference = tmp("write-ref");
    run(&reference, &[]);
    let limited = |out: &Path, kb: u64, args: &str| {
        Command::new("sh")
            .arg("-c")
            .arg(format!(
                "trap '' XFSZ; ulimit -f {kb}; exec \"$0\" {args} --quiet --out \"$1\"",
            ))
            .arg(env!("CARGO_BIN_EXE_wvb"))
            .arg(out)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap()
    };
    // ulimit -f counts 512-byte blocks (POSIX sh). A part file holds one sample (batch = 1), the
    // shard file all twelve: a limit of 3/4 of the finished table passes the parts and stops the
    // shard file.
    let full = std::fs::metadata(reference.join("samples.parquet"))
        .unwrap()
        .len();
    let out = tmp("write-full");
    let o = limited(&out, full * 3 / 4 / 512, &format!("run {SCENARIO}"));
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(!o.status.success(), "the limited run succeeded");
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        err.contains("cannot write") && err.contains("shard-0-of-1.parquet"),
        "the error names the file: {err}"
    );
    assert!(err.contains("--resume"), "{err}");
    let kept = std::fs::read_dir(out.join("parts")).unwrap().count();
    assert_eq!(kept, 12, "every finished sample is kept as a part file");
    let text = run(&out, &["--resume"]);
    assert!(
        text.contains("0 samples computed, 12 already done"),
        "{text}"
    );
    assert_same_results(&samples(&reference), &samples(&out), "after a failed write");
    // a merge that fails to write samples.parquet leaves the shard files; the next merge repairs
    let shards = tmp("write-merge");
    for i in 0..2 {
        run(&shards, &["--shard", &format!("{i}/2"), "--samples", "40"]);
    }
    let shard_size = std::fs::metadata(shards.join("shard-0-of-2.parquet"))
        .unwrap()
        .len();
    let o = limited(
        &shards,
        shard_size / 512 + 4,
        &format!("merge '{}'", shards.display()),
    );
    assert!(!o.status.success(), "the limited merge succeeded");
    assert!(!shards.join("manifest.json").exists());
    assert!(shards.join("shard-0-of-2.json").exists());
    ok(wvb().arg("merge").arg(&shards));
    let whole = tmp("write-merge-ref");
    run(&whole, &["--samples", "40"]);
    assert_same_results(&samples(&whole), &samples(&shards), "repaired merge");
}

#[test]
fn a_second_run_on_a_live_directory_refuses_at_once() {
    let out = tmp("locked");
    // ~3 s of work on one thread: time enough for the second run to meet the live lock
    let mut first = run_cmd(
        &repo(SCENARIO),
        &out,
        &["--samples", "150", "--threads", "1"],
    )
    .stdout(Stdio::null())
    .stderr(Stdio::null())
    .spawn()
    .unwrap();
    let t0 = Instant::now();
    while !out.join("lock-0-of-1.json").exists() && t0.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(5));
    }
    let t = Instant::now();
    let (_, err) = fails(&mut run_cmd(
        &repo(SCENARIO),
        &out,
        &["--samples", "150", "--resume"],
    ));
    assert!(
        t.elapsed() < Duration::from_secs(30),
        "refusal took {:?}",
        t.elapsed()
    );
    assert!(
        err.contains("is being written by pid") && err.contains(&first.id().to_string()),
        "{err}"
    );
    assert!(first.wait().unwrap().success(), "the first run was damaged");
    let m = manifest(&out);
    assert_eq!(
        m["samples_ok"].as_u64().unwrap() + m["samples_empty"].as_u64().unwrap(),
        150
    );
    assert!(
        !out.join("lock-0-of-1.json").exists(),
        "the lock was not released"
    );
}

#[test]
fn failed_share_above_the_limit_exits_non_zero() {
    let dir = tmp_dir("fail");
    let sc = scenario_variant(
        SCENARIO,
        &dir,
        "fail.toml",
        &[(
            "free_vibration = 0.5",
            "free_vibration = 0.5\nmax_iterations = 1",
        )],
    );
    let out = dir.join("out");
    let (code, err) = fails(&mut run_cmd(&sc, &out, &["--samples", "4"]));
    assert_eq!(code, 3, "{err}");
    assert!(
        err.contains("max_failed_share") && err.contains("samples failed"),
        "{err}"
    );
    let t = samples(&out);
    let st = t.strs("status").unwrap();
    let msg = t.strs("message").unwrap();
    for (s, m) in st.iter().zip(msg) {
        assert!(
            (s == "not_converged" && m.contains("not converged")) || (s == "empty" && m.is_empty()),
            "{s}: {m}"
        );
    }
    let m = manifest(&out);
    assert!(m["failed_share_exceeded"].as_bool().unwrap());
    assert_eq!(
        m["samples_failed"].as_u64().unwrap() + m["samples_empty"].as_u64().unwrap(),
        4
    );
    assert!(m["samples_by_status"]["not_converged"].as_u64().unwrap() > 0);
    // the summary says how many samples were left out and why
    let text = ok(wvb().arg("summary").arg(&out));
    assert!(
        text.contains("left out of the statistics") && text.contains("not_converged"),
        "{text}"
    );
    assert!(text.contains("FAILED"), "{text}");
    // with a limit of 100 % the same campaign succeeds
    let sc = scenario_variant(
        SCENARIO,
        &dir,
        "tolerant.toml",
        &[
            (
                "free_vibration = 0.5",
                "free_vibration = 0.5\nmax_iterations = 1",
            ),
            ("bootstrap = 200", "bootstrap = 200\nmax_failed_share = 1.0"),
        ],
    );
    ok(&mut run_cmd(
        &sc,
        &dir.join("tolerant"),
        &["--samples", "4"],
    ));
}

#[test]
fn bad_campaigns_fail_before_any_sample() {
    let dir = tmp_dir("bad");
    type Case<'a> = (&'a str, Vec<(&'a str, &'a str)>, &'a str);
    let cases: Vec<Case> = vec![
        (
            "missing_records",
            vec![("sutong_day.csv", "no_such_file.csv")],
            "no_such_file.csv",
        ),
        (
            "no_lanes",
            vec![(
                "lanes = [-9.375, -5.625, -1.875, 1.875, 5.625, 9.375]",
                "lanes = []",
            )],
            "bridge.lanes = [] defines no lane",
        ),
        (
            "one_lane",
            vec![("lanes = [-9.375, -5.625, -1.875, 1.875, 5.625, 9.375]\n", "")],
            "but the traffic uses lane 2",
        ),
        (
            "nan_point",
            vec![(
                "[bridge.girder]",
                "response_points = [{ name = \"P\", span = \"1\", x = nan }]\n\n[bridge.girder]",
            )],
            "`P` has x = NaN",
        ),
        (
            "support_point",
            vec![(
                "[bridge.girder]",
                "response_points = [{ name = \"S\", span = \"1\", x = 20.0 }, { name = \"M\", span = \"1\", x = 10.0 }]\n\n[bridge.girder]",
            )],
            "response point `S` at x = 20 m: its displacement is zero under any load",
        ),
        ("too_many", vec![("samples = 12", "samples = 100000000000")], "more than the 10000000"),
        ("dt", vec![("dt = 0.005", "dt = 0.05")], "largest admissible time step"),
    ];
    for (name, edits, expect) in cases {
        let sc = scenario_variant(SCENARIO, &dir, &format!("{name}.toml"), &edits);
        let out = dir.join(name);
        let (_, err) = fails(&mut run_cmd(&sc, &out, &[]));
        assert!(err.contains(expect), "{name}: {err}");
        assert!(!err.contains("probe"), "{name}: internal name in {err}");
        assert!(!out.exists(), "{name}: output written for a bad scenario");
    }
}

#[test]
fn a_day_of_mon_records_with_7_and_9_axle_vehicles_runs() {
    let out = tmp("mon");
    ok(wvb()
        .args(["run", "tests/data/campaign_mon.toml", "--quiet", "--out"])
        .arg(&out));
    let t = samples(&out);
    let (st, imp) = (t.strs("status").unwrap(), t.f64s("impact_factor").unwrap());
    assert!(st.iter().all(|s| s == "ok"), "{st:?}");
    assert!(
        imp.iter().all(|v| v.is_finite() && *v > 0.9 && *v < 1.5),
        "{imp:?}"
    );
    // 2-, 3-, 5-, 7- and 9-axle vehicles of both directions took part
    let axles: u32 = t.u32s("n_axles_total").unwrap().iter().step_by(6).sum();
    assert_eq!(axles, 2 + 7 + 9 + 5 + 7 + 2 + 9 + 5 + 3);
    // per-sample measurements
    let (cpu, it, tp, acc) = (
        t.f64s("cpu_s").unwrap(),
        t.f64s("mean_iterations").unwrap(),
        t.f64s("t_dynamic_peak_s").unwrap(),
        t.f64s("max_body_acc_mps2").unwrap(),
    );
    for i in 0..t.n_rows() {
        assert!(
            cpu[i] > 0.0 && it[i] >= 1.0,
            "row {i}: cpu {} iterations {}",
            cpu[i],
            it[i]
        );
        // the peak happens while the vehicles cross (the window plus the crossing)
        assert!(
            tp[i] > 0.0 && tp[i] < 30.0 + 100.0 / 20.0 + 0.5,
            "row {i}: t {}",
            tp[i]
        );
        assert!(
            acc[i] > 0.0 && acc[i] < 5.0,
            "row {i}: body acceleration {}",
            acc[i]
        );
    }
    let units = t.strs("unit").unwrap();
    for (q, u) in t.strs("quantity").unwrap().iter().zip(units) {
        assert_eq!(u, if q == "displacement" { "m" } else { "N·m" });
    }
}

#[test]
fn vehicles_the_model_cannot_build_are_refused_or_mapped() {
    let dir = tmp_dir("unbuildable");
    let heavy = [(
        "records = \"two_directions.mon\"",
        "records = \"heavy_haulage.mon\"",
    )];
    let sc = scenario_variant("tests/data/campaign_mon.toml", &dir, "refuse.toml", &heavy);
    let out = dir.join("refused");
    let (_, err) = fails(&mut run_cmd(&sc, &out, &[]));
    assert!(
        err.contains("1 of the 10 records cannot be built")
            && err.contains("has 24 axles")
            && err.contains("vehicle_model")
            && err.contains("[traffic.filter]")
            && err.contains("unbuildable"),
        "{err}"
    );
    assert!(!out.exists());
    // the mapping rule runs it as a moving force, and says so
    let sc = scenario_variant(
        "tests/data/campaign_mon.toml",
        &dir,
        "map.toml",
        &[
            heavy[0],
            (
                "bootstrap = 50",
                "bootstrap = 50\nunbuildable = \"moving_force\"",
            ),
        ],
    );
    let out = dir.join("mapped");
    let (_, err) = ok_both(&mut run_cmd(&sc, &out, &[]));
    assert!(err.contains("1 record(s) run as moving forces"), "{err}");
    let m = manifest(&out);
    assert_eq!(
        m["vehicles_mapped"]
            .as_object()
            .unwrap()
            .values()
            .next()
            .unwrap(),
        1
    );
    // a records filter drops it, and the manifest counts it
    let sc = scenario_variant(
        "tests/data/campaign_mon.toml",
        &dir,
        "filter.toml",
        &[
            heavy[0],
            (
                "first_window = 1200",
                "first_window = 1200\nfilter = { max_axles = 20 }",
            ),
        ],
    );
    let out = dir.join("filtered");
    ok(&mut run_cmd(&sc, &out, &[]));
    assert_eq!(manifest(&out)["records_filtered"], 1);
}

#[test]
fn lenient_rows_and_cpu_time_are_reported() {
    let dir = tmp_dir("lenient");
    let mut text = std::fs::read_to_string(repo("traffic_data/sutong_day.csv")).unwrap();
    let second = text.lines().nth(2).unwrap().to_string();
    text = text.replacen(&second, &format!("{second}\nnot,a,valid,row,,,,,,,"), 1);
    std::fs::write(dir.join("records.csv"), &text).unwrap();
    let sc = scenario_variant(
        SCENARIO,
        &dir,
        "lenient.toml",
        &[(
            "../../traffic_data/sutong_day.csv\"",
            "records.csv\"\nlenient = true",
        )],
    );
    let out = dir.join("out");
    let (_, err) = ok_both(&mut run_cmd(&sc, &out, &["--threads", "2"]));
    assert!(err.contains("skipped 1 malformed row(s)"), "{err}");
    let m = manifest(&out);
    assert_eq!(m["records_skipped"], 1);
    // CPU time is measured (getrusage), not wall × threads: the samples' own CPU time is a
    // share of the process's, which also counts the writer and the setup
    let t = samples(&out);
    let per_sample: f64 = t.f64s("cpu_s").unwrap().iter().step_by(6).sum();
    let total = m["cpu_s"].as_f64().unwrap();
    assert!(
        per_sample > 0.0 && per_sample <= total * 1.02 + 0.01,
        "{per_sample} vs {total}"
    );
    assert!(per_sample >= 0.5 * total, "{per_sample} vs {total}");
    let per = m["time_per_sample_s"].as_f64().unwrap();
    assert!((per - total / 12.0).abs() < 1e-12, "{per} vs {total}");
}

/// Reads the tables with pyarrow (a reader other than wvb's) and checks names, types, the
/// dictionary-encoded categories and the provenance metadata. CI installs pyarrow; elsewhere the
/// check is skipped with a message.
#[test]
fn tables_read_by_pyarrow_with_the_documented_schema() {
    if !have_pyarrow() {
        return;
    }
    let dir = tmp("pyarrow");
    run(&dir, &["--samples", "6"]);
    let script = r#"
import sys, pyarrow.parquet as pq
d = sys.argv[1]
s = pq.read_table(d + "/samples.parquet").schema
cat = "dictionary<values=string, indices=int32, ordered=0>"
want = {"sample_id": "uint64", "seed": "uint64", "window_start_s": "double", "n_vehicles": "uint32",
        "n_axles_total": "uint32", "span": cat, "point": cat, "quantity": cat, "unit": cat,
        "static_peak": "double", "dynamic_peak": "double", "impact_factor": "double",
        "t_dynamic_peak_s": "double", "status": cat, "message": "string", "cpu_s": "double",
        "mean_iterations": "double", "max_body_acc_mps2": "double", "speed_kmh": "double",
        "roughness": cat}
for k, v in want.items():
    assert str(s.field(k).type) == v, (k, s.field(k).type)
t = pq.read_table(d + "/samples.parquet").to_pydict()
assert set(t["quantity"]) <= {"displacement", "moment"}
assert {(q, u) for q, u in zip(t["quantity"], t["unit"])} <= {("displacement", "m"), ("moment", "N·m")}
assert len(t["sample_id"]) == 6 * 6
for i, st in enumerate(t["status"]):
    if st == "ok":
        assert t["impact_factor"][i] == t["impact_factor"][i], i   # finite, not NaN
f = pq.read_table(d + "/fits.parquet").to_pydict()
for k in ["distribution", "n_excluded", "n_failed", "excluded", "log_likelihood", "aic", "ks_statistic",
          "ks_p_value", "ad_statistic", "ad_p_value", "mean", "std", "p50", "p95", "p99",
          "characteristic", "ci_lower", "ci_upper"]:
    assert k in f, k
assert set(f["distribution"]) <= {"normal", "lognormal", "gumbel", "gev", "weibull"}
assert set(f["definition"]) == {"windless"}, set(f["definition"])
assert str(pq.read_table(d + "/fits.parquet").schema.field("definition").type) == cat
c = pq.read_table(d + "/codes.parquet").to_pydict()
for k in ["span", "aashto_1996", "aashto_lrfd", "jtg_d60_2004", "ohbdc_1983", "ohbdc_1991", "simulated_characteristic"]:
    assert k in c, k
for name in ["samples", "fits", "codes"]:
    md = pq.read_metadata(d + "/" + name + ".parquet").metadata
    for key in [b"wvb_version", b"wvb_scenario_hash", b"wvb_records_hash", b"wvb_campaign_seed", b"wvb_created"]:
        assert key in md and md[key], (name, key)
    assert md[b"wvb_campaign_seed"] == b"7", md[b"wvb_campaign_seed"]
print("pyarrow ok")
"#;
    let out = Command::new("python3")
        .args(["-c", script])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn implausible_results_are_flagged_and_fit_reads_the_manifest() {
    // ISO class H roughness (the worst class, an unpaved track) under trucks gives (1 + I) far
    // above road-bridge values: the run warns, naming the threshold
    let dir = tmp_dir("class_h");
    let sc = scenario_variant(
        SCENARIO,
        &dir,
        "h.toml",
        &[("class = \"B\"", "class = \"H\"")],
    );
    let out = dir.join("out");
    let text = ok(&mut run_cmd(&sc, &out, &["--samples", "4"]));
    assert!(
        text.contains("warning:") && text.contains("(1 + I) above 3"),
        "{text}"
    );
    let m = manifest(&out);
    assert!(
        m["warnings"][0].as_str().unwrap().contains("above 3"),
        "{m}"
    );
    // `wvb fit` takes the first frequency and the spans from the manifest (no modal basis): a
    // changed f1 in the manifest shows in the recomputed codes table
    let path = out.join("manifest.json");
    let mut j = m.clone();
    j["f1_hz"] = serde_json::json!(2.0);
    std::fs::write(&path, serde_json::to_string_pretty(&j).unwrap()).unwrap();
    ok(wvb().arg("fit").arg(&out));
    let codes = read_parquet(&out.join("codes.parquet")).unwrap();
    assert!(codes.f64s("f1_hz").unwrap().iter().all(|f| *f == 2.0));
}

/// A scenario without `[wind]` gives the tables it gave before wind-on campaigns existed
/// (tests/data/windless_reference, its README: regenerated at round-off changes of the coupled
/// step), value for value.
#[test]
fn windless_campaigns_are_unchanged_by_the_wind() {
    let out = tmp("windless_reference");
    run(&out, &["--threads", "2"]);
    for f in ["samples", "fits", "codes"] {
        let name = format!("{f}.parquet");
        let reference =
            read_parquet(&repo(&format!("tests/data/windless_reference/{name}"))).unwrap();
        let table = read_parquet(&out.join(&name)).unwrap();
        if f == "fits" {
            // the column wind-on campaigns added: `definition` = `windless` first
            let (first, definition) = &table.columns[0];
            assert_eq!(first, "definition");
            match definition {
                Column::Cat(d) => {
                    assert!(d.len() == table.n_rows() && d.iter().all(|d| d == "windless"))
                }
                other => panic!(
                    "`definition` is {}, expected categorical text",
                    other.kind()
                ),
            }
        }
        assert_same_results(&table, &reference, &name);
    }
    let m = manifest(&out);
    assert!(
        m.get("wind").is_none(),
        "a windless manifest has no wind: {m}"
    );
}

const WIND_SCENARIO: &str = "tests/data/campaign_wind.toml";

/// Wind-on campaigns (two sub-campaigns of 6 samples): the wind columns, the fits per definition
/// and speed, the manifest's wind record, common random numbers across the speeds; bit-identical
/// over 1 and 2 threads, 1 and 4 shards, and kill/resume.
#[test]
fn wind_on_campaigns_are_deterministic_over_threads_shards_and_resume() {
    let sc = repo(WIND_SCENARIO);
    let (a, b, c) = (tmp("wind_t1"), tmp("wind_t2"), tmp("wind_shards"));
    ok(&mut run_cmd(&sc, &a, &["--threads", "1"]));
    ok(&mut run_cmd(&sc, &b, &["--threads", "2"]));
    let ta = samples(&a);
    assert_eq!(
        ta.n_rows(),
        12 * 6,
        "2 speeds × 6 samples × 3 points × 2 quantities"
    );
    assert_same_results(&ta, &samples(&b), "wind: threads 1 vs 2");
    for i in 0..4 {
        ok(&mut run_cmd(
            &sc,
            &c,
            &["--shard", &format!("{i}/4"), "--threads", "1"],
        ));
    }
    ok(wvb().arg("merge").arg(&c));
    assert_same_results(&ta, &samples(&c), "wind: 1 shard vs 4 shards merged");
    // the columns, per response row
    let (speed, sub, tot, id) = (
        ta.f64s("wind_speed_mps").unwrap(),
        ta.f64s("impact_factor_sub").unwrap(),
        ta.f64s("impact_factor_tot").unwrap(),
        ta.u64s("sample_id").unwrap(),
    );
    let status = ta.strs("status").unwrap();
    for r in 0..ta.n_rows() {
        assert_eq!(speed[r], if id[r] < 6 { 20.0 } else { 35.0 });
        if status[r] == "ok" {
            assert!(sub[r].is_finite() && tot[r].is_finite());
            for k in ["wind_mean", "wind_rms", "wind_peak"] {
                assert!(ta.f64s(k).unwrap()[r].is_finite(), "{k}");
            }
            assert!(ta.f64s("wind_rms").unwrap()[r] > 0.0);
        }
    }
    // sub-campaigns share the traffic: sample j and 6 + j have the same seed and window
    let (seed, start) = (ta.u64s("seed").unwrap(), ta.f64s("window_start_s").unwrap());
    for r in 0..36 {
        assert_eq!((seed[r], start[r]), (seed[r + 36], start[r + 36]));
    }
    // fits per definition and speed
    let f = read_parquet(&a.join("fits.parquet")).unwrap();
    let (d, u) = (
        f.strs("definition").unwrap(),
        f.f64s("wind_speed_mps").unwrap(),
    );
    for def in ["sub", "tot"] {
        for s in [20.0, 35.0] {
            assert!(
                (0..d.len()).any(|i| d[i] == def && u[i] == s),
                "{def} at {s}"
            );
        }
    }
    assert_same_results(
        &f,
        &read_parquet(&c.join("fits.parquet")).unwrap(),
        "wind fits",
    );
    let m = manifest(&a);
    let w = &m["wind"];
    assert_eq!(w["model"], "lu");
    assert!(w["rfa_fit_error"].as_f64().unwrap() > 0.0);
    // the stiff girder has no flutter onset below the search limit (600 m/s): null
    assert!(
        w["flutter_speed_mps"].as_f64().is_none_or(|u| u > 35.0),
        "{w}"
    );
    assert!(w["divergence_speed_mps"].as_f64().unwrap() > 35.0);
    assert!(w["derivative_source"]
        .as_str()
        .unwrap()
        .contains("flat plate"));
    assert_eq!(m["samples"], 12);
    // the report plots per speed and definition
    ok(wvb().arg("report").arg(&a));
    assert!(a
        .join("report")
        .join("hist_2_mid2_displacement_U20_sub.png")
        .exists());
    // kill and resume
    let (reference, killed) = (tmp("wind_ref40"), tmp("wind_killed"));
    ok(&mut run_cmd(
        &sc,
        &reference,
        &["--samples", "40", "--threads", "2"],
    ));
    start_and_kill(&sc, &killed);
    ok(&mut run_cmd(
        &sc,
        &killed,
        &["--samples", "40", "--threads", "2", "--resume"],
    ));
    assert_same_results(
        &samples(&reference),
        &samples(&killed),
        "wind: uninterrupted vs killed and resumed",
    );
}

/// An unstable configuration is refused before any sample runs, with the numbers.
#[test]
fn unstable_wind_campaigns_are_refused_before_any_sample() {
    let dir = tmp_dir("wind_unstable");
    let sc = scenario_variant(
        WIND_SCENARIO,
        &dir,
        "unstable.toml",
        &[
            ("model = \"lu\"", "model = \"lqs\""),
            ("admittance = \"sears\"\n", ""),
            ("speeds = [20.0, 35.0]", "speeds = [20.0, 2500.0]"),
        ],
    );
    let out = dir.join("out");
    let (_, err) = fails(&mut run_cmd(&sc, &out, &[]));
    assert!(
        err.contains("U = 2500") && (err.contains("unstable") || err.contains("divergence")),
        "{err}"
    );
    assert!(!out.join("parts").exists(), "no sample may run");
}

/// The shipped wind-on campaign runs every sample at every speed, 49.8 m/s included (its
/// wind-only runs take the diagonal recurrence): a regression test for a recurrence that
/// diverged on the 49.8 m/s samples of `scenarios/wind_campaign.toml`.
#[test]
fn the_shipped_wind_campaign_runs_every_sample() {
    let out = tmp("wind_shipped");
    ok(&mut run_cmd(
        &repo("scenarios/wind_campaign.toml"),
        &out,
        &["--samples", "6"],
    ));
    let t = samples(&out);
    let (status, speed) = (t.strs("status").unwrap(), t.f64s("wind_speed_mps").unwrap());
    assert!((0..t.n_rows()).any(|r| speed[r] == 49.8 && status[r] == "ok"));
    for r in 0..t.n_rows() {
        assert!(
            status[r] == "ok" || status[r] == "empty",
            "row {r} at {} m/s: {}",
            speed[r],
            status[r]
        );
    }
}

/// `wvb simulate SCENARIO --sample N [--samples M]` re-runs sample N of the campaign `wvb run
/// SCENARIO [--samples M]` ran, with histories: its summary.json peaks are the sample's rows in
/// samples.parquet — bit for bit for a windless campaign; for a wind-on one the static peaks bit
/// for bit and the rest to 1e-10 of each value, because a run with histories takes the Newmark
/// wind-only step where the campaign takes the diagonalised recurrence, which reproduces it to
/// round-off (measured 6e-13 here). Peak times agree to the last bit of the step time (1e-9 s
/// asserted: the run with histories forms t along another path, measured 1 ulp). Bad sample
/// numbers and scenarios without a campaign are errors naming the fix.
#[test]
fn simulate_sample_reruns_a_campaign_sample_with_histories() {
    let row_of = |t: &wvb::output::table::Table, i: u64, point: &str, q: &str| {
        let (id, p, qq) = (
            t.u64s("sample_id").unwrap(),
            t.strs("point").unwrap(),
            t.strs("quantity").unwrap(),
        );
        (0..t.n_rows())
            .find(|&r| id[r] == i && p[r] == point && qq[r] == q)
            .unwrap()
    };
    for (scenario, n, windy) in [(SCENARIO, 3u64, false), (WIND_SCENARIO, 4, true)] {
        let dir = tmp(&format!("sample_{windy}"));
        let n_text = n.to_string();
        ok(&mut run_cmd(&repo(scenario), &dir, &["--samples", &n_text]));
        let t = samples(&dir);
        let total = if windy { 2 * n } else { n };
        for i in [0, total - 1] {
            let out = dir.join(format!("sample{i}"));
            ok(wvb()
                .args(["simulate", scenario, "--samples", &n_text, "--sample"])
                .arg(i.to_string())
                .arg("--out")
                .arg(&out));
            let h = read_parquet(&out.join("histories.parquet")).unwrap();
            assert!(h.n_rows() > 100, "sample {i}: {} history rows", h.n_rows());
            let s: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                    .unwrap();
            // an array of rows, or {"responses": rows, …} with vehicle outputs
            let rows = s.get("responses").unwrap_or(&s).as_array().unwrap();
            assert!(!rows.is_empty());
            for r in rows.iter().filter(|r| r.get("point").is_some()) {
                let k = row_of(
                    &t,
                    i,
                    r["point"].as_str().unwrap(),
                    r["quantity"].as_str().unwrap(),
                );
                // (1 + I) itself is the quotient of the two peaks, formed in two places
                let mut fields = vec!["static_peak", "dynamic_peak", "t_dynamic_peak_s"];
                if windy {
                    fields.extend(["impact_factor_sub", "impact_factor_tot", "wind_rms"]);
                }
                for f in fields {
                    let (a, b) = (t.f64s(f).unwrap()[k], r[f].as_f64().unwrap());
                    let exact = !windy || f == "static_peak";
                    if f == "t_dynamic_peak_s" {
                        assert!((a - b).abs() < 1e-9, "sample {i} {f}: {a} vs {b}");
                    } else if exact {
                        assert_eq!(a.to_bits(), b.to_bits(), "sample {i} {f}: {a} vs {b}");
                    } else {
                        assert!(
                            (a - b).abs() <= 1e-10 * a.abs(),
                            "sample {i} {f}: {a} vs {b}"
                        );
                    }
                }
            }
        }
        let (_, err) = fails(
            wvb()
                .args(["simulate", scenario, "--samples", &n_text, "--sample"])
                .arg(total.to_string()),
        );
        assert!(err.contains(&format!("samples 0..{total}")), "{err}");
    }
    let (_, err) = fails(wvb().args(["simulate", "scenarios/girder_trucks.toml", "--sample", "0"]));
    assert!(err.contains("needs a campaign scenario"), "{err}");
}

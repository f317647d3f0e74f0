//! Rail campaigns (`[rail_traffic]`, docs/campaign.md §Rail campaigns): a sample is the
//! `simulate_rail` / `wvb simulate` run of its trains on its own track, bit for bit; the tables
//! are independent of the thread count, the sharding and a kill with resume; compositions,
//! speeds and headways follow their stated laws; the exceedance flags follow the limits of
//! docs/rail.md; bad input is refused naming the key.

mod common;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use common::{
    assert_same_results, fails, have_pyarrow, ok, repo, samples, scenario_variant, tmp, tmp_dir,
    wvb,
};
use wvb::campaign::{Campaign, Overrides};
use wvb::output::samples::RAIL_INDEX_COLUMNS;
use wvb::output::table::Table;
use wvb::scenario::rail_traffic::RailTrafficConfig;
use wvb::scenario::Scenario;
use wvb::shared::seed::{derive, rng, RAIL_TRAFFIC, TRACK};
use wvb::solver::rail::{simulate_rail, RailOptions, RailResult};
use wvb::solver::ModalExtras;
use wvb::stats::special::norm_cdf;
use wvb::traffic::dist::Sampler;
use wvb::vehicle::rail::safety::limits;
use wvb::vehicle::rail::{RailCar, RailCarParams};

const SMALL: &str = "tests/data/rail_campaign_small.toml";

fn run_cmd(scenario: &Path, out: &Path, extra: &[&str]) -> std::process::Command {
    let mut c = wvb();
    c.arg("run")
        .arg(scenario)
        .args(["--quiet", "--out"])
        .arg(out)
        .args(extra);
    c
}

/// The maxima of the indices over a run's cars, in `RAIL_INDEX_COLUMNS` order.
fn car_maxima(r: &RailResult) -> [f64; 8] {
    let mut m = [f64::NEG_INFINITY; 8];
    for c in &r.cars {
        let v = [
            c.derailment,
            c.load_reduction,
            c.wheelset_lateral,
            c.overturning,
            c.body_acc_vertical,
            c.body_acc_lateral,
            c.sperling_vertical,
            c.sperling_lateral,
        ];
        for (a, b) in m.iter_mut().zip(v) {
            *a = a.max(b);
        }
    }
    m
}

/// The rows of sample `i`: (point, quantity) → row index.
fn rows_of(t: &Table, i: u64) -> BTreeMap<(String, String), usize> {
    let (id, p, q) = (
        t.u64s("sample_id").unwrap(),
        t.strs("point").unwrap(),
        t.strs("quantity").unwrap(),
    );
    (0..id.len())
        .filter(|&k| id[k] == i)
        .map(|k| ((p[k].clone(), q[k].clone()), k))
        .collect()
}

/// Sample rows equal to a run's peaks and car maxima, bit for bit.
fn assert_rows_are_the_run(t: &Table, i: u64, c: &Campaign, r: &RailResult, what: &str) {
    let rows = rows_of(t, i);
    assert_eq!(rows.len(), c.basis().responses.len(), "{what}");
    let (st, dy) = (
        t.f64s("static_peak").unwrap(),
        t.f64s("dynamic_peak").unwrap(),
    );
    for (s, p) in c.basis().responses.iter().zip(&r.peaks) {
        let k = rows[&(s.point.clone(), s.quantity.as_str().to_string())];
        assert_eq!(st[k].to_bits(), p.static_peak().to_bits(), "{what}: static");
        assert_eq!(
            dy[k].to_bits(),
            p.dynamic_peak().to_bits(),
            "{what}: dynamic"
        );
        assert_eq!(t.strs("status").unwrap()[k], "ok", "{what}");
        for ((col, _), m) in RAIL_INDEX_COLUMNS.iter().zip(car_maxima(r)) {
            assert_eq!(
                t.f64s(col).unwrap()[k].to_bits(),
                m.to_bits(),
                "{what}: {col}"
            );
        }
    }
}

/// Every sample of a campaign is `simulate_rail` of its drawn trains on the track of
/// `derive(S, TRACK, i)`; sample 0's trains written as `[[trains]]` and run by `wvb simulate
/// --seed S` (track stream `derive(S, TRACK, 0)`) give the same event and the same numbers.
#[test]
fn a_sample_is_the_simulate_run_of_its_trains() {
    let out = tmp("runs");
    ok(&mut run_cmd(&repo(SMALL), &out, &["--threads", "2"]));
    let t = samples(&out);
    let c = Campaign::new(Scenario::load(&repo(SMALL)).unwrap(), &Overrides::default()).unwrap();
    let seed = c.config.seed;
    let comps = t.strs("compositions").unwrap();
    let mut seen = BTreeMap::new();
    for i in 0..c.config.samples {
        let inp = c
            .rail_sample_inputs(i)
            .unwrap()
            .expect("track 1 runs a train every window");
        let r = simulate_rail(
            c.basis(),
            &ModalExtras::default(),
            &inp.event,
            &inp.track,
            &inp.opts,
        )
        .unwrap();
        assert_rows_are_the_run(&t, i, &c, &r, &format!("sample {i}"));
        // the row's description of the sample
        let k = *rows_of(&t, i).values().next().unwrap();
        let cfg = &c.rail_traffic().unwrap().config;
        let label: Vec<&str> = inp
            .drawn
            .iter()
            .map(|d| cfg.compositions[d.composition].name.as_str())
            .collect();
        assert_eq!(comps[k], label.join("+"));
        assert_eq!(t.u32s("n_trains").unwrap()[k] as usize, inp.drawn.len());
        assert_eq!(t.u32s("n_vehicles").unwrap()[k] as usize, inp.names.len());
        assert_eq!(
            t.u32s("n_axles_total").unwrap()[k] as usize,
            4 * inp.names.len()
        );
        let mean = inp.trains.iter().map(|x| x.speed).sum::<f64>() / inp.trains.len() as f64;
        assert_eq!(t.f64s("mean_speed_mps").unwrap()[k], mean);
        assert_eq!(t.strs("track").unwrap()[k], "FRA 6");
        // the track is the sample's own realisation
        let plan = c.scenario.track_plan(c.basis()).unwrap().unwrap();
        assert_eq!(inp.track, plan.generate(derive(seed, TRACK, i)));
        *seen.entry(label.len()).or_insert(0) += 1;
    }
    assert!(
        seen.len() > 1,
        "some windows carry trains on both tracks: {seen:?}"
    );

    // sample 0 as [[trains]]: the scenario without [rail_traffic] and [campaign]
    let inp = c.rail_sample_inputs(0).unwrap().unwrap();
    let text = std::fs::read_to_string(repo(SMALL)).unwrap();
    let base = &text[..text.find("[rail_traffic]").unwrap()];
    #[derive(serde::Serialize)]
    struct Trains<'a> {
        trains: &'a [wvb::scenario::track::TrainEntry],
    }
    let trains = toml::to_string(&Trains {
        trains: &inp.trains,
    })
    .unwrap();
    let dir = tmp_dir("simulate");
    let file = dir.join("sample0.toml");
    std::fs::write(&file, format!("{base}\n{trains}")).unwrap();
    let single = Scenario::load(&file).unwrap();
    let (ev, names) = single.rail_event().unwrap();
    assert_eq!(
        ev.placements, inp.event.placements,
        "the same cars, tracks, speeds and times"
    );
    assert_eq!(names, inp.names);
    let basis = single.modal_basis().unwrap();
    let opts = single.rail_options(&basis, &ev).unwrap();
    assert_eq!(
        opts,
        RailOptions {
            record_histories: true,
            ..inp.opts.clone()
        }
    );
    // what `wvb simulate --seed S` runs (histories on) equals the sample bit for bit
    let track = single
        .track_plan(&basis)
        .unwrap()
        .unwrap()
        .generate(derive(seed, TRACK, 0));
    assert_eq!(track, inp.track);
    let r = simulate_rail(&basis, &ModalExtras::default(), &ev, &track, &opts).unwrap();
    assert_rows_are_the_run(&t, 0, &c, &r, "sample 0 with histories");
    // and through the binary: summary.json's doubles read back exactly (serde_json's
    // `float_roundtrip`)
    let sim = dir.join("out");
    ok(wvb()
        .args(["simulate"])
        .arg(&file)
        .args(["--seed", &seed.to_string(), "--out"])
        .arg(&sim));
    assert_summary_is_the_rows(&sim, &t, 0, "wvb simulate of sample 0's trains");

    // `wvb simulate --sample 5` runs sample 5 again with histories: its peaks and its largest
    // Q/P are the rows' bit for bit
    let sim5 = out.join("sample5");
    ok(wvb()
        .args(["simulate", SMALL, "--sample", "5", "--out"])
        .arg(&sim5));
    assert_summary_is_the_rows(&sim5, &t, 5, "wvb simulate --sample 5");
    let h = wvb::output::table::read_parquet(&sim5.join("histories.parquet")).unwrap();
    assert!(
        h.n_rows() > 100,
        "the sample's histories: {} rows",
        h.n_rows()
    );
}

/// `dir/summary.json` of a rail event against sample i's rows: the static and dynamic peaks of
/// every response and the largest Q/P of its cars, bit for bit.
fn assert_summary_is_the_rows(dir: &Path, t: &Table, i: u64, what: &str) {
    let js: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let rows = rows_of(t, i);
    for resp in js["responses"].as_array().unwrap() {
        let k = rows[&(
            resp["point"].as_str().unwrap().to_string(),
            resp["quantity"].as_str().unwrap().to_string(),
        )];
        for col in ["static_peak", "dynamic_peak"] {
            let (a, b) = (resp[col].as_f64().unwrap(), t.f64s(col).unwrap()[k]);
            assert_eq!(
                a.to_bits(),
                b.to_bits(),
                "{what}: {col} {a} vs sample {i}'s {b}"
            );
        }
    }
    let qp = js["cars"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["derailment_q_over_p"].as_f64().unwrap())
        .fold(f64::NEG_INFINITY, f64::max);
    let k = *rows.values().next().unwrap();
    let want = t.f64s("max_derailment_qp").unwrap()[k];
    assert_eq!(qp.to_bits(), want.to_bits(), "{what}: Q/P {qp} vs {want}");
}

/// Starts an 80-sample run and SIGKILLs it once a few batches are on disk.
fn start_and_kill(out: &Path) {
    let mut child: Child = run_cmd(&repo(SMALL), out, &["--samples", "80", "--threads", "2"])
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
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        !out.join("samples.parquet").exists(),
        "the run finished before it could be killed"
    );
}

/// The tables are a function of (scenario, seed) alone: 1 or 2 threads, 3 shards merged, a
/// kill and resume; `wvb fit`, `summary` and `report` work on them.
#[test]
fn threads_shards_and_resume_give_identical_samples() {
    let (a, b, s) = (tmp("t1"), tmp("t2"), tmp("shards"));
    ok(&mut run_cmd(&repo(SMALL), &a, &["--threads", "1"]));
    ok(&mut run_cmd(&repo(SMALL), &b, &["--threads", "2"]));
    let ta = samples(&a);
    assert_eq!(ta.n_rows(), 12 * 2, "12 samples × 1 point × 2 quantities");
    assert_same_results(&ta, &samples(&b), "threads 1 vs 2");
    for i in 0..3 {
        ok(&mut run_cmd(
            &repo(SMALL),
            &s,
            &["--shard", &format!("{i}/3")],
        ));
    }
    ok(wvb().arg("merge").arg(&s));
    assert_same_results(&ta, &samples(&s), "1 shard vs 3 shards merged");
    // a different seed draws other trains
    let d = tmp("seed12");
    ok(&mut run_cmd(&repo(SMALL), &d, &["--seed", "12"]));
    assert_ne!(
        samples(&d).column("mean_speed_mps"),
        ta.column("mean_speed_mps")
    );

    let (reference, killed) = (tmp("ref80"), tmp("killed"));
    ok(&mut run_cmd(
        &repo(SMALL),
        &reference,
        &["--samples", "80", "--threads", "2"],
    ));
    start_and_kill(&killed);
    let text = ok(&mut run_cmd(
        &repo(SMALL),
        &killed,
        &["--samples", "80", "--threads", "2", "--resume"],
    ));
    assert!(
        text.contains("already done") && !text.contains(" 0 already done"),
        "nothing was kept from the killed run: {text}"
    );
    assert_same_results(
        &samples(&reference),
        &samples(&killed),
        "uninterrupted vs killed and resumed",
    );

    // the rail columns as a second Parquet reader sees them (docs/campaign.md)
    if have_pyarrow() {
        let script = r#"
import sys, pyarrow.parquet as pq
s = pq.read_table(sys.argv[1] + "/samples.parquet").schema
cat = "dictionary<values=string, indices=int32, ordered=0>"
names = [f.name for f in s]
rail = ["n_trains", "compositions", "max_derailment_qp", "max_wheel_unloading",
        "max_wheelset_lateral_n", "max_overturning", "max_body_acc_z_mps2", "max_body_acc_y_mps2",
        "max_sperling_z", "max_sperling_y", "rail_exceeded"]
i = names.index("max_body_acc_mps2")
assert names[i + 1:i + 1 + len(rail)] == rail, names
assert names[-2:] == ["speed_kmh", "track"], names
want = dict(n_trains="uint32", compositions=cat, rail_exceeded=cat, track=cat)
for k in rail + ["track"]:
    assert str(s.field(k).type) == want.get(k, "double"), (k, s.field(k).type)
assert "roughness" not in names
print("pyarrow ok")
"#;
        let out = std::process::Command::new("python3")
            .args(["-c", script])
            .arg(&a)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    ok(wvb().arg("fit").arg(&a));
    // the codes of a railway bridge: EN 1991-2 Φ₂, Φ₃ at the determinant length of the 30 m
    // simply supported girder (Table 6.2: L_Φ = L), 1.44/(√30 − 0.2) + 0.82 = 1.0929 and
    // 2.16/(√30 − 0.2) + 0.73 = 1.1393 (docs/validation.md §3); the road columns stay
    let codes = wvb::output::table::read_parquet(&a.join("codes.parquet")).unwrap();
    let d = 30f64.sqrt() - 0.2;
    for (col, want) in [
        ("determinant_length_m", 30.0),
        ("en1991_2_phi2", 1.44 / d + 0.82),
        ("en1991_2_phi3", 2.16 / d + 0.73),
    ] {
        let v = codes.f64s(col).unwrap();
        assert!(
            !v.is_empty() && v.iter().all(|x| (x - want).abs() < 1e-12),
            "{col}: {v:?} against {want}"
        );
    }
    assert!(codes.f64s("aashto_lrfd").is_ok());
    let summary = ok(wvb().arg("summary").arg(&a));
    assert!(
        summary.contains("EN Φ2") && !summary.contains("AASHTO"),
        "{summary}"
    );
    assert!(summary.contains("rail limits exceeded"), "{summary}");
    assert!(summary.contains("12 samples (12 ok"), "{summary}");
    ok(wvb().arg("report").arg(&a));
    assert!(a.join("report").read_dir().unwrap().count() > 0);
}

/// Compositions by their probabilities, speeds by their laws (fixed, uniform, truncated normal),
/// headways: a count per window with its minimum, Poisson traffic with a minimum headway started
/// stationary (mean count L/μ, mean entry-time sum L²/(2μ)), a timetable at a random phase.
/// Tolerances: 4σ of the estimators (false alarm ≈ 6e-5 each) and the Kolmogorov–Smirnov
/// critical value 1.95/√n (α = 0.001).
#[test]
fn compositions_speeds_and_headways_follow_their_laws() {
    let cfg: RailTrafficConfig = toml::from_str(
        r#"
window_s = 60.0
speed_kmh = { kind = "normal", mean = 90.0, std = 10.0, min = 75.0, max = 100.0 }
[[compositions]]
name = "a"
probability = 1.0
car_spacing = 19.0
speed_kmh = { kind = "fixed", value = 72.0 }
cars = [{ preset = "metro" }]
[[compositions]]
name = "b"
probability = 2.0
car_spacing = 19.0
speed_kmh = { kind = "uniform", min = 80.0, max = 100.0 }
cars = [{ preset = "metro", count = 2 }]
[[compositions]]
name = "c"
probability = 5.0
car_spacing = 19.0
cars = [{ preset = "metro", count = 3 }]
[[tracks]]
lane = 1
headway = { kind = "count", trains = 3, min_s = 5.0 }
[[tracks]]
lane = 2
headway = { kind = "exponential", mean_s = 20.0, min_s = 5.0 }
[[tracks]]
track_y = 0.0
headway = { kind = "fixed", headway_s = 25.0 }
"#,
    )
    .unwrap();
    let n = 20_000u64;
    let mut comp = [0u64; 3];
    let mut speeds: [Vec<f64>; 3] = Default::default();
    let mut counts: [Vec<f64>; 3] = Default::default();
    let mut time_sums = Vec::new();
    for i in 0..n {
        let d = cfg.draw(&mut Sampler::new(rng(derive(5, RAIL_TRAFFIC, i))));
        for (tr, count) in counts.iter_mut().enumerate() {
            let e: Vec<f64> = d
                .iter()
                .filter(|x| x.track == tr)
                .map(|x| x.entry_time)
                .collect();
            assert!(e.iter().all(|t| (0.0..60.0).contains(t)));
            assert!(e.windows(2).all(|w| w[1] > w[0]), "entry order");
            count.push(e.len() as f64);
            match tr {
                0 => assert!(e.windows(2).all(|w| w[1] - w[0] >= 5.0 - 1e-12)),
                1 => {
                    assert!(e.windows(2).all(|w| w[1] - w[0] >= 5.0 - 1e-12));
                    time_sums.push(e.iter().sum::<f64>());
                }
                _ => assert!(e.windows(2).all(|w| (w[1] - w[0] - 25.0).abs() < 1e-12)),
            }
        }
        for x in &d {
            comp[x.composition] += 1;
            speeds[x.composition].push(x.speed_mps * 3.6);
        }
    }
    let trains: u64 = comp.iter().sum();
    for (k, p) in [1.0 / 8.0, 2.0 / 8.0, 5.0 / 8.0].into_iter().enumerate() {
        let (mu, sd) = (trains as f64 * p, (trains as f64 * p * (1.0 - p)).sqrt());
        assert!(
            (comp[k] as f64 - mu).abs() < 4.0 * sd,
            "composition {k}: {} of {trains}, expected {mu:.0} ± {sd:.0}",
            comp[k]
        );
    }
    assert!(speeds[0].iter().all(|&v| (v - 72.0).abs() < 1e-12));
    let ks = |v: &mut Vec<f64>, cdf: &dyn Fn(f64) -> f64| {
        v.sort_by(f64::total_cmp);
        let m = v.len() as f64;
        let d = v
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                let f = cdf(x);
                (f - i as f64 / m).abs().max(((i + 1) as f64 / m - f).abs())
            })
            .fold(0.0, f64::max);
        (d, 1.95 / m.sqrt())
    };
    let (d, crit) = ks(&mut speeds[1], &|x| ((x - 80.0) / 20.0).clamp(0.0, 1.0));
    assert!(d < crit, "uniform speeds: KS {d} ≥ {crit}");
    let (a, b) = (norm_cdf(-1.5), norm_cdf(1.0));
    let (d, crit) = ks(&mut speeds[2], &|x| {
        ((norm_cdf((x - 90.0) / 10.0) - a) / (b - a)).clamp(0.0, 1.0)
    });
    assert!(d < crit, "truncated normal speeds: KS {d} ≥ {crit}");
    assert!(speeds[2].iter().all(|&v| (75.0..=100.0).contains(&v)));
    let mean_sd = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        let s = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
        (m, s / (v.len() as f64).sqrt())
    };
    assert!(counts[0].iter().all(|&c| c == 3.0));
    for (what, v, expected) in [
        ("Poisson count", &counts[1][..], 60.0 / 20.0),
        ("Poisson entry-time sum", &time_sums[..], 60.0 * 60.0 / 40.0),
        ("timetable count", &counts[2][..], 60.0 / 25.0),
    ] {
        let (m, se) = mean_sd(v);
        assert!(
            (m - expected).abs() < 4.0 * se,
            "{what}: {m} vs {expected} ± {se}"
        );
    }
}

/// The limits of docs/rail.md (solver::rail's flags): Q/P 0.8, ΔP/P̄ 0.6, H 0.85(10 kN + P₀/3),
/// D 0.8, body accelerations 1.3 / 1.0 m/s², Sperling 3.0. On rough track (FRA class 2, about
/// 110 km/h) a flag is set exactly when the sample's maximum is above its limit.
#[test]
fn exceedances_are_flagged_against_the_documented_limits() {
    let dir = tmp_dir("rough");
    let sc = scenario_variant(
        SMALL,
        &dir,
        "rough.toml",
        &[
            ("class = 6", "class = 2"),
            ("min = 80.0, max = 100.0", "min = 100.0, max = 120.0"),
            ("value = 72.0", "value = 110.0"),
        ],
    );
    let out = dir.join("out");
    ok(&mut run_cmd(&sc, &out, &[]));
    let t = samples(&out);
    let p0 = RailCar::new(&RailCarParams::metro())
        .unwrap()
        .contact
        .axle_load;
    let lim = [
        limits::DERAILMENT_EN14363,
        limits::LOAD_REDUCTION_TB10621,
        limits::wheelset_lateral(0.85, p0),
        limits::OVERTURNING_GB5599,
        limits::BODY_VERTICAL_ACC_TB10621,
        limits::BODY_LATERAL_ACC_TB10621,
        limits::SPERLING_GB5599[2],
        limits::SPERLING_GB5599[2],
    ];
    let flags = t.strs("rail_exceeded").unwrap();
    let mut both = [[false; 2]; 8];
    for (k, flag) in flags.iter().enumerate() {
        let set: Vec<&str> = flag.split('+').collect();
        let mut any = false;
        for (j, (col, name)) in RAIL_INDEX_COLUMNS.iter().enumerate() {
            let above = t.f64s(col).unwrap()[k] > lim[j];
            assert_eq!(set.contains(name), above, "row {k}: {col} vs {}", lim[j]);
            both[j][above as usize] = true;
            any |= above;
        }
        assert_eq!(flag == "none", !any, "row {k}: {flag}");
    }
    assert!(
        both.iter().filter(|b| b[0] && b[1]).count() >= 3,
        "at least three indices are both under and over their limit: {both:?}"
    );
    // wvb summary prints each rate as the table's share, with its Wilson interval
    let summary = ok(wvb().arg("summary").arg(&out));
    let n_q = (0..t.n_rows())
        .filter(|&k| t.strs("quantity").unwrap()[k] == "moment" && flags[k].contains("derailment"))
        .count();
    assert!(
        summary.contains(&format!("derailment    {n_q:>6} of 12")),
        "{summary}"
    );
}

/// Bad `[rail_traffic]` input fails before any sample, naming the key and the fix.
#[test]
fn bad_rail_traffic_is_refused_naming_the_key() {
    let dir = tmp_dir("bad");
    for (k, (edit, needle)) in [
        (
            ("window_s = 10.0", "windows_s = 10.0"),
            "unknown field `windows_s`",
        ),
        (
            ("probability = 0.25", "probability = -0.25"),
            "rail_traffic.compositions[0].probability = -0.25",
        ),
        (
            ("preset = \"metro\"", "preset = \"tram\""),
            "rail_traffic.compositions[0].cars[0].preset = \"tram\"",
        ),
        (
            ("car_spacing = 19.0", "car_spacing = 10.0"),
            "rail_traffic.compositions[0].car_spacing = 10",
        ),
        (
            ("trains = 1 }", "trains = 0 }"),
            "rail_traffic.tracks[0].headway.trains",
        ),
        (
            ("lane = 1\n", "lane = 3\n"),
            "rail_traffic.tracks[0].lane = 3",
        ),
        (
            ("min = 80.0, max = 100.0", "min = 100.0, max = 80.0"),
            "rail_traffic.speed_kmh",
        ),
        (
            ("mean_s = 30.0, min_s = 5.0", "mean_s = 5.0, min_s = 5.0"),
            "rail_traffic.tracks[1].headway",
        ),
        (
            (
                "speed_kmh = { kind = \"uniform\", min = 80.0, max = 100.0 }\n",
                "",
            ),
            "rail_traffic.compositions[0] (`single`) has no speed",
        ),
        (
            ("kind = \"count\"", "kind = \"counted\""),
            "unknown variant `counted`",
        ),
        (
            ("[campaign]", "[roughness]\nclass = \"B\"\n\n[campaign]"),
            "and so is [roughness]",
        ),
        (
            ("window_s = 10.0", "window_s = 1e6"),
            "shorten rail_traffic.window_s",
        ),
        (
            (
                "[campaign]",
                "[[trains]]\nspeed = 20.0\ncar_spacing = 19.0\ncars = [{ preset = \"metro\" }]\n\n[campaign]",
            ),
            "a campaign draws its trains from [rail_traffic]",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let sc = scenario_variant(SMALL, &dir, &format!("bad{k}.toml"), &[edit]);
        let out = dir.join(format!("out{k}"));
        let (code, err) = fails(&mut run_cmd(&sc, &out, &[]));
        assert_eq!(code, 2, "{err}");
        assert!(err.contains(needle), "`{needle}` not in: {err}");
        assert!(!out.exists(), "nothing is written before the checks pass");
    }
}

//! Window sampling: partition of the record day, continuous mode, determinism by (seed, index).

mod common;
use std::path::PathBuf;

use rayon::prelude::*;
use wvb::traffic::{
    read_records, FleetModel, ReadOptions, TrafficSampler, VehicleRecord, Window, WindowConfig,
    WindowMode, WindowSource,
};

fn data(p: &str) -> PathBuf {
    common::repo("traffic_data").join(p)
}

fn day() -> Vec<VehicleRecord> {
    read_records(
        &data("sutong_day.csv"),
        None,
        &ReadOptions {
            n_lanes: Some(6),
            lenient: false,
            lane_map: None,
        },
    )
    .unwrap()
    .records
}

const SUTONG_M: f64 = 2088.0;

fn cfg(source: WindowSource, mode: WindowMode) -> WindowConfig {
    WindowConfig {
        source,
        mode,
        ..WindowConfig::default()
    }
}

#[test]
fn consecutive_isolated_windows_partition_the_day() {
    let recs = day();
    let s = TrafficSampler::from_records(
        &cfg(WindowSource::Consecutive, WindowMode::Isolated),
        recs.clone(),
    )
    .unwrap();
    // 100 s windows: 36 an hour, 864 a day (seed 004).
    assert_eq!(s.n_windows(), 864);
    let mut all = Vec::new();
    for i in 0..s.n_windows() {
        let w = s.window(i, 0, SUTONG_M);
        assert_eq!(w.start_s, i as f64 * 100.0);
        for v in &w.vehicles {
            assert!((0.0..100.0).contains(&v.time_s), "{}", v.time_s);
            let mut v = v.clone();
            v.time_s += w.start_s;
            all.push(v);
        }
    }
    assert_eq!(all.len(), recs.len());
    for (a, b) in all.iter().zip(&recs) {
        assert!(
            (a.time_s - b.time_s).abs() < 1e-9
                && a.lane == b.lane
                && a.axle_weights_n == b.axle_weights_n
        );
    }
    // Sample indices beyond the day wrap around.
    assert_eq!(s.window(864 + 5, 0, SUTONG_M), s.window(5, 0, SUTONG_M));
}

#[test]
fn continuous_windows_add_exactly_the_vehicles_still_on_the_bridge() {
    let recs = day();
    let s = TrafficSampler::from_records(
        &cfg(WindowSource::Consecutive, WindowMode::Continuous),
        recs.clone(),
    )
    .unwrap();
    let mut carried = 0;
    for i in [0u64, 1, 200, 330, 331, 600, 863] {
        let w = s.window(i, 0, SUTONG_M);
        let start = w.start_s;
        // Brute force over the whole day.
        let expect: Vec<&VehicleRecord> = recs
            .iter()
            .filter(|r| {
                (r.time_s >= start && r.time_s < start + 100.0)
                    || (r.time_s < start
                        && r.time_s + (SUTONG_M + r.length_m()) / r.speed_mps > start)
            })
            .collect();
        assert_eq!(w.vehicles.len(), expect.len(), "window {i}");
        for (v, r) in w.vehicles.iter().zip(expect) {
            assert!((v.time_s + start - r.time_s).abs() < 1e-9);
        }
        carried += w.vehicles.iter().filter(|v| v.time_s < 0.0).count();
    }
    assert!(
        carried > 50,
        "continuous mode carried only {carried} vehicles"
    );
}

fn windows_seq(s: &TrafficSampler, seed: u64, n: u64) -> Vec<Window> {
    (0..n).map(|i| s.window(i, seed, SUTONG_M)).collect()
}

fn windows_par_reversed(s: &TrafficSampler, seed: u64, n: u64) -> Vec<Window> {
    let mut v: Vec<(u64, Window)> = (0..n)
        .rev()
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|i| (i, s.window(i, seed, SUTONG_M)))
        .collect();
    v.sort_by_key(|x| x.0);
    v.into_iter().map(|x| x.1).collect()
}

#[test]
fn bootstrap_is_a_pure_function_of_seed_and_index() {
    let recs = day();
    let s = TrafficSampler::from_records(
        &cfg(WindowSource::Bootstrap, WindowMode::Isolated),
        recs.clone(),
    )
    .unwrap();
    let c =
        TrafficSampler::from_records(&cfg(WindowSource::Consecutive, WindowMode::Isolated), recs)
            .unwrap();
    let a = windows_seq(&s, 17, 300);
    assert_eq!(a, windows_par_reversed(&s, 17, 300));
    assert_ne!(a, windows_seq(&s, 18, 300));
    // Each bootstrap window is one of the record's windows.
    for w in &a {
        let k = (w.start_s / 100.0) as u64;
        assert_eq!(w.start_s, k as f64 * 100.0);
        assert_eq!(w.vehicles, c.window(k, 0, SUTONG_M).vehicles);
    }
    // Draws with replacement cover many distinct windows: 300 draws of 864 hit ≈ 864·(1 − e^(−300/864)) ≈ 254.
    let mut ks: Vec<u64> = a.iter().map(|w| (w.start_s / 100.0) as u64).collect();
    ks.sort();
    ks.dedup();
    assert!(ks.len() > 220 && ks.len() < 290, "{} distinct", ks.len());
}

#[test]
fn generator_windows_are_deterministic_and_follow_the_profile() {
    let m = FleetModel::load(&data("sutong_fleet.toml")).unwrap();
    for mode in [WindowMode::Isolated, WindowMode::Continuous] {
        let s = TrafficSampler::from_fleet(&cfg(WindowSource::Generator, mode), &m).unwrap();
        assert_eq!(s.n_windows(), 864);
        let a = windows_seq(&s, 5, 120);
        assert_eq!(a, windows_par_reversed(&s, 5, 120));
        for w in &a {
            assert!(w.vehicles.windows(2).all(|p| p[0].time_s <= p[1].time_s));
            for v in &w.vehicles {
                assert!(v.time_s < 100.0);
                if mode == WindowMode::Isolated {
                    assert!(v.time_s >= 0.0);
                } else if v.time_s < 0.0 {
                    assert!(v.time_s + (SUTONG_M + v.length_m()) / v.speed_mps > 0.0);
                }
            }
        }
    }
    // Rush hour 9:00–10:00 is windows 324..360. Each window restarts the lanes empty; its mean
    // count must equal the long-run rate of the same process (20 generated days, hour 9).
    let s = TrafficSampler::from_fleet(&cfg(WindowSource::Generator, WindowMode::Isolated), &m)
        .unwrap();
    let reps = 20u64;
    let counts: Vec<f64> = (0..reps * 36)
        .map(|j| {
            s.window(324 + (j % 36) + 864 * (j / 36), 1, SUTONG_M)
                .vehicles
                .len() as f64
        })
        .collect();
    let (mean, sd) = wvb::stats::summary::mean_std(&counts);
    let days = wvb::traffic::generate(&m, 24.0 * reps as f64, 2);
    let n9 = days
        .iter()
        .filter(|r| ((r.time_s / 3600.0) as u64) % 24 == 9)
        .count() as f64;
    let rate = n9 / (reps * 36) as f64;
    // SE of the window mean sd/√720; the long-run rate's SE ≈ sd/√720 as well (same number of
    // 100 s intervals); 4 SE of the difference.
    let se = (2.0 * sd * sd / counts.len() as f64).sqrt();
    assert!((mean - rate).abs() < 4.0 * se, "{mean} vs {rate} ± {se}");
}

#[test]
fn speed_override_reapplies_the_no_overlap_rule() {
    let recs = day();
    let mut c = cfg(WindowSource::Consecutive, WindowMode::Isolated);
    c.speed_mps = Some(80.0 / 3.6);
    let s = TrafficSampler::from_records(&c, recs).unwrap();
    let w = s.window(330, 0, SUTONG_M);
    assert!(w.vehicles.iter().all(|v| v.speed_mps == 80.0 / 3.6));
    let mut lanes: std::collections::BTreeMap<u32, Vec<&VehicleRecord>> = Default::default();
    for v in &w.vehicles {
        lanes.entry(v.lane).or_default().push(v);
    }
    for rs in lanes.values() {
        for p in rs.windows(2) {
            let gap = p[0].speed_mps * (p[1].time_s - p[0].time_s) - p[0].length_m();
            assert!(gap >= 1.0 - 1e-6, "gap {gap}");
        }
    }
}

#[test]
fn traffic_table_parses_from_toml() {
    #[derive(serde::Deserialize)]
    struct Scenario {
        traffic: WindowConfig,
    }
    let s: Scenario = toml::from_str(
        "[traffic]\nlength_s = 100\nmode = \"continuous\"\nsource = \"bootstrap\"\nrecords = \"sutong_day.csv\"\nn_lanes = 6\n",
    )
    .unwrap();
    assert_eq!(s.traffic.mode, WindowMode::Continuous);
    let sampler = TrafficSampler::new(&s.traffic, &data("")).unwrap();
    assert_eq!(sampler.n_windows(), 864);
    let d: Scenario = toml::from_str("[traffic]\nrecords = \"x.csv\"\n").unwrap();
    assert_eq!(d.traffic.length_s, 100.0);
    assert_eq!(d.traffic.mode, WindowMode::Isolated);
    assert_eq!(d.traffic.source, WindowSource::Consecutive);
    let e = toml::from_str::<Scenario>("[traffic]\nlenght_s = 10\n")
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("lenght_s"), "{e}");
    let g = WindowConfig {
        source: WindowSource::Generator,
        ..WindowConfig::default()
    };
    assert!(TrafficSampler::new(&g, &data(""))
        .err()
        .unwrap()
        .to_string()
        .contains("fleet"));
}

#[test]
fn first_window_offsets_consecutive_windows() {
    let recs = day();
    let base = TrafficSampler::from_records(
        &cfg(WindowSource::Consecutive, WindowMode::Isolated),
        recs.clone(),
    )
    .unwrap();
    let off = WindowConfig {
        first_window: 324,
        ..cfg(WindowSource::Consecutive, WindowMode::Isolated)
    };
    let shifted = TrafficSampler::from_records(&off, recs).unwrap();
    for i in [0u64, 5, 71] {
        assert_eq!(
            shifted.window(i, 1, 2088.0),
            base.window(324 + i, 1, 2088.0)
        );
    }
    assert_eq!(shifted.window(0, 1, 2088.0).start_s, 32_400.0);
}

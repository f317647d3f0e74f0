//! The `wvb traffic` subcommands, driven through the real binary.

mod common;
use std::path::PathBuf;

use common::{json, wvb};

fn data(p: &str) -> PathBuf {
    common::repo("traffic_data").join(p)
}

#[test]
fn summary_of_a_mon_file() {
    let out = wvb()
        .args(["traffic", "summary"])
        .arg(data("examples/example.mon"))
        .args(["--format", "mon", "--lanes", "6"])
        .output()
        .unwrap();
    let j = json(&out);
    assert_eq!(j["vehicle_count"], 3);
    assert_eq!(j["counts_by_axle_count"]["2"], 1);
    assert_eq!(j["counts_by_axle_count"]["5"], 1);
    assert_eq!(j["counts_by_lane"]["4"], 1);
    assert_eq!(j["counts_by_direction"]["increasing"], 2);
    assert_eq!(j["counts_by_direction"]["decreasing"], 1);
    // GVW (kg → kN): 14 000, 47 500, 25 000 kg.
    let g = 9.81e-3; // the writers' kg → kN factor (traffic::wim::WIM_KG_TO_N)
    let mean = j["mean_gvw_kn"].as_f64().unwrap();
    assert!((mean - (14_000.0 + 47_500.0 + 25_000.0) / 3.0 * g).abs() < 1e-9);
    assert!((j["max_gvw_kn"].as_f64().unwrap() - 47_500.0 * g).abs() < 1e-9);
    assert_eq!(j["time_start_s"], 32405.25);
    assert_eq!(j["time_end_s"], 86401.0);
    assert!((j["time_span_s"].as_f64().unwrap() - (86401.0 - 32405.25)).abs() < 1e-9);
    assert_eq!(j["filled"]["track_width"], 3);
}

#[test]
fn summary_of_the_shipped_day() {
    let out = wvb()
        .args(["traffic", "summary"])
        .arg(data("sutong_day.csv"))
        .output()
        .unwrap();
    let j = json(&out);
    let n = j["vehicle_count"].as_u64().unwrap();
    assert!((10_000..20_000).contains(&n), "{n}");
    let by_dir = &j["counts_by_direction"];
    assert!(
        by_dir["increasing"].as_u64() > by_dir["decreasing"].as_u64(),
        "north carries more"
    );
    assert_eq!(j["counts_by_lane"].as_object().unwrap().len(), 6);
    let by_axles: u64 = j["counts_by_axle_count"]
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert_eq!(by_axles, n);
}

#[test]
fn malformed_input_fails_with_location_and_lenient_counts() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.csv");
    std::fs::write(&p, "time_s,lane,direction,n_axles,axle_weights_kn\n10,1,inc,2,40;100\n11,1,inc,2,40;-1\n12,1,inc,2,40;100\n").unwrap();
    let out = wvb().args(["traffic", "summary"]).arg(&p).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!("{}:3:5:", p.display()))
            && err.contains("negative")
            && err.contains("fix:"),
        "{err}"
    );
    let out = wvb()
        .args(["traffic", "summary", "--lenient"])
        .arg(&p)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    let j = json(&out);
    assert_eq!(j["vehicle_count"], 2);
    assert_eq!(j["skipped_rows"], 1);
    assert!(err.contains("skipped 1 malformed row"), "{err}");
}

#[test]
fn generate_fit_generate() {
    let dir = tempfile::tempdir().unwrap();
    let recs = dir.path().join("day.csv");
    let fleet = dir.path().join("fleet.toml");
    let again = dir.path().join("again.mon");
    let st = wvb()
        .args(["traffic", "generate"])
        .arg(data("sutong_fleet.toml"))
        .args(["--hours", "24", "--seed", "4", "--out"])
        .arg(&recs)
        .status()
        .unwrap();
    assert!(st.success());
    // Same seed, same file as the shipped day.
    assert_eq!(
        std::fs::read(&recs).unwrap(),
        std::fs::read(data("sutong_day.csv")).unwrap()
    );
    let st = wvb()
        .args(["traffic", "fit"])
        .arg(&recs)
        .arg("--out")
        .arg(&fleet)
        .status()
        .unwrap();
    assert!(st.success());
    let m = wvb::traffic::FleetModel::load(&fleet).unwrap();
    assert_eq!(m.lanes.len(), 6);
    assert_eq!(m.classes.len(), 5);
    let st = wvb()
        .args(["traffic", "generate"])
        .arg(&fleet)
        .args(["--hours", "2", "--seed", "1", "--out"])
        .arg(&again)
        .status()
        .unwrap();
    assert!(st.success());
    let j = json(
        &wvb()
            .args(["traffic", "summary"])
            .arg(&again)
            .output()
            .unwrap(),
    );
    assert_eq!(j["format"], "mon");
    assert!(j["vehicle_count"].as_u64().unwrap() > 100);
    // An unknown field in a fleet model is an error naming it.
    std::fs::write(
        &fleet,
        std::fs::read_to_string(&fleet)
            .unwrap()
            .replacen("block_s", "blok_s", 1),
    )
    .unwrap();
    let out = wvb()
        .args(["traffic", "generate"])
        .arg(&fleet)
        .args(["--hours", "1", "--seed", "1", "--out"])
        .arg(&again)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("blok_s"));
}

#[test]
fn summary_reports_lanes_per_direction() {
    let out = wvb()
        .args([
            "traffic",
            "summary",
            "tests/data/two_directions.mon",
            "--lanes",
            "6",
        ])
        .output()
        .unwrap();
    let j = json(&out);
    assert_eq!(j["lane_numbering"], "per_direction");
    assert_eq!(j["counts_by_direction"]["increasing"], 5);
    assert_eq!(j["counts_by_direction"]["decreasing"], 4);
    assert_eq!(j["counts_by_lane"]["6"], 1);
    let per: Vec<(String, u64, u64, u64)> = j["lanes_by_direction"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            (
                e["direction"].as_str().unwrap().to_string(),
                e["file_lane"].as_u64().unwrap(),
                e["deck_lane"].as_u64().unwrap(),
                e["vehicles"].as_u64().unwrap(),
            )
        })
        .collect();
    assert!(per.contains(&("decreasing".into(), 1, 6, 1)), "{per:?}");
    assert!(per.contains(&("decreasing".into(), 2, 5, 2)), "{per:?}");
    assert!(per.contains(&("increasing".into(), 1, 1, 3)), "{per:?}");
    assert_eq!(j["counts_by_axle_count"]["7"], 2);
    assert_eq!(j["counts_by_axle_count"]["9"], 2);
}

#[test]
fn fit_takes_constant_track_widths_and_the_bridge_length() {
    let dir = std::env::temp_dir().join(format!("wvb-traffic-fit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // every MON record lacks a track width (1.8 m filled): a degenerate track-width distribution
    let f = dir.join("mon.toml");
    let out = wvb()
        .args([
            "traffic",
            "fit",
            "tests/data/two_directions.mon",
            "--no-overlap-length",
            "70",
        ])
        .arg("--out")
        .arg(&f)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let m = wvb::traffic::FleetModel::load(&f).unwrap();
    assert_eq!(m.no_overlap_length_m, 70.0);
    for c in &m.classes {
        let t = &c.track_width_m;
        assert_eq!(
            (t.components.len(), t.mean(), t.sd()),
            (1, 1.8, 0.0),
            "{}",
            c.name
        );
    }
    // the toll-style day (all templates): the length from the scenario's deck (40 + 60 + 40 m)
    let f = dir.join("toll.toml");
    let out = wvb()
        .args(["traffic", "fit"])
        .arg(data("sutong_day_toll.csv"))
        .args(["--scenario", "scenarios/quickstart.toml", "--out"])
        .arg(&f)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let m = wvb::traffic::FleetModel::load(&f).unwrap();
    assert!(
        (m.no_overlap_length_m - 140.0).abs() < 1e-9,
        "{}",
        m.no_overlap_length_m
    );
    // and a model generated from the fit reads back
    let g = dir.join("gen.csv");
    let out = wvb()
        .args(["traffic", "generate"])
        .arg(&f)
        .args(["--hours", "1", "--seed", "2", "--out"])
        .arg(&g)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

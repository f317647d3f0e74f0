//! Record formats: hand-made fixtures (files wvb did not write), round trips, malformed input.

mod common;
use std::path::PathBuf;

use wvb::traffic::{
    csv, generate, read_records, read_str, wim::WIM_KG_TO_N as G, Direction, FleetModel, Format,
    ReadOptions, VehicleRecord,
};

fn data(p: &str) -> PathBuf {
    common::repo("traffic_data").join(p)
}

fn strict() -> ReadOptions {
    ReadOptions {
        n_lanes: Some(6),
        lenient: false,
        lane_map: None,
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

fn assert_vec(a: &[f64], b: &[f64], tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: {a:?} vs {b:?}");
    for (x, y) in a.iter().zip(b) {
        assert!(close(*x, *y, tol), "{what}: {a:?} vs {b:?}");
    }
}

struct Expect {
    t: f64,
    lane: u32,
    dir: Direction,
    v: f64,
    w_kg: Vec<f64>,
    s: Vec<f64>,
    track: Option<f64>,
}

fn check(recs: &[VehicleRecord], exp: &[Expect]) {
    assert_eq!(recs.len(), exp.len());
    for (r, e) in recs.iter().zip(exp) {
        assert!(close(r.time_s, e.t, 1e-9), "time {} vs {}", r.time_s, e.t);
        assert_eq!(r.lane, e.lane);
        assert_eq!(r.direction, e.dir);
        assert!(
            close(r.speed_mps, e.v, 1e-9),
            "speed {} vs {}",
            r.speed_mps,
            e.v
        );
        let w: Vec<f64> = e.w_kg.iter().map(|k| k * G).collect();
        assert_vec(&r.axle_weights_n, &w, 1e-6, "weights");
        assert_vec(&r.axle_spacings_m, &e.s, 1e-9, "spacings");
        match e.track {
            Some(t) => {
                assert!(close(r.track_width_m, t, 1e-9));
                assert!(!r.filled.track_width);
            }
            None => {
                assert_eq!(r.track_width_m, 1.8);
                assert!(
                    r.filled.track_width,
                    "MON/CASTOR/BeDIT carry no track width"
                );
            }
        }
        assert!(!r.filled.axle_weights && !r.filled.axle_spacings && !r.filled.speed);
    }
}

#[test]
fn mon_fixture() {
    let set = read_records(&data("examples/example.mon"), None, &strict()).unwrap();
    assert!(set.report.warnings.is_empty(), "{:?}", set.report.warnings);
    check(
        &set.records,
        &[
            Expect {
                t: 32405.25,
                lane: 1,
                dir: Direction::Increasing,
                v: 80.0 / 3.6,
                w_kg: vec![4000.0, 10000.0],
                s: vec![5.5],
                track: None,
            },
            Expect {
                t: 32407.9,
                lane: 2,
                dir: Direction::Increasing,
                v: 85.0 / 3.6,
                w_kg: vec![4500.0, 13000.0, 10000.0, 10000.0, 10000.0],
                s: vec![3.5, 4.0, 1.4, 1.4],
                track: None,
            },
            // Next day: the clock continues past 86 400 s.
            Expect {
                t: 86401.0,
                lane: 4,
                dir: Direction::Decreasing,
                v: 90.0 / 3.6,
                w_kg: vec![5000.0, 7000.0, 13000.0],
                s: vec![3.0, 5.0],
                track: None,
            },
        ],
    );
}

#[test]
fn castor_fixture() {
    let set = read_records(&data("examples/example.cas"), None, &strict()).unwrap();
    assert!(set.report.warnings.is_empty(), "{:?}", set.report.warnings);
    check(
        &set.records,
        &[
            Expect {
                t: 32405.25,
                lane: 1,
                dir: Direction::Increasing,
                v: 22.2,
                w_kg: vec![4000.0, 10000.0],
                s: vec![5.5],
                track: None,
            },
            Expect {
                t: 32410.0,
                lane: 4,
                dir: Direction::Decreasing,
                v: 23.6,
                w_kg: vec![5000.0, 7000.0, 13000.0],
                s: vec![3.0, 5.0],
                track: None,
            },
        ],
    );
}

#[test]
fn bedit_fixture() {
    let set = read_records(&data("examples/example.bdt"), None, &strict()).unwrap();
    assert!(set.report.warnings.is_empty(), "{:?}", set.report.warnings);
    check(
        &set.records,
        &[
            Expect {
                t: 32405.25,
                lane: 1,
                dir: Direction::Increasing,
                v: 22.2,
                w_kg: vec![4000.0, 10000.0],
                s: vec![5.5],
                track: None,
            },
            Expect {
                t: 32410.0,
                lane: 5,
                dir: Direction::Decreasing,
                v: 25.0,
                w_kg: vec![4500.0, 13000.0, 10000.0, 10000.0, 10000.0],
                s: vec![3.5, 4.0, 1.4, 1.4],
                track: None,
            },
        ],
    );
}

#[test]
fn ditis_fixture() {
    let set = read_records(&data("examples/example.dit"), None, &strict()).unwrap();
    assert!(set.report.warnings.is_empty(), "{:?}", set.report.warnings);
    check(
        &set.records,
        &[
            // Track: mean of the axles' 180 and 182 cm.
            Expect {
                t: 32405.25,
                lane: 1,
                dir: Direction::Increasing,
                v: 22.2,
                w_kg: vec![4000.0, 10000.0],
                s: vec![5.5],
                track: Some(1.81),
            },
            Expect {
                t: 32420.0,
                lane: 6,
                dir: Direction::Decreasing,
                v: 27.7,
                w_kg: vec![4500.0, 7500.0, 13000.0, 10000.0, 10000.0, 10000.0],
                s: vec![2.0, 2.5, 7.0, 1.4, 1.4],
                track: Some(1.85),
            },
        ],
    );
}

#[test]
fn csv_fixture_with_units_and_codes() {
    let set = read_records(&data("examples/wim.csv"), None, &strict()).unwrap();
    let r = &set.records;
    assert_eq!(r.len(), 3);
    assert_eq!(r[0].axle_weights_n, vec![40e3, 100e3]);
    assert!(close(r[0].speed_mps, 80.0 / 3.6, 1e-12));
    assert_eq!(r[0].class.as_deref(), Some("2-axle"));
    assert_eq!(r[1].direction, Direction::Increasing); // "inc"
    assert_eq!(r[1].class, None);
    assert_vec(
        &r[1].axle_spacings_m,
        &[3.5, 4.0, 1.4, 1.4],
        0.0,
        "spacings",
    );
    assert_eq!(r[2].direction, Direction::Decreasing); // "-"
    assert!(r[2].filled.track_width && r[2].track_width_m == 1.8);
    assert!(!r[0].filled.any());
    assert_eq!(set.report.filled_track_width, 1);
}

#[test]
fn toll_fixture_filled_from_table2() {
    let set = read_records(&data("examples/toll.csv"), None, &strict()).unwrap();
    let r = &set.records;
    assert_eq!(r.len(), 4);
    assert_eq!(r[0].time_s, 9.0 * 3600.0 + 5.0);
    assert_eq!(r[1].time_s, 9.0 * 3600.0 + 9.5);
    for v in r {
        assert!(
            v.filled.axle_weights
                && v.filled.axle_spacings
                && v.filled.speed
                && v.filled.track_width
        );
        assert!(close(v.speed_mps, 100.0 / 3.6, 1e-12));
    }
    assert_eq!(r[0].class.as_deref(), Some("2-axle"));
    assert_eq!(r[1].n_axles(), 6);
    assert_eq!(r[1].axle_spacings_m.len(), 5);
    // Spacings vary by at most ±3·5 % around Table 2's values.
    for (s, t) in r[1].axle_spacings_m.iter().zip([2.0, 2.5, 7.0, 1.4, 1.4]) {
        assert!((s / t - 1.0).abs() <= 0.15 + 1e-3, "{s} vs {t}");
    }
    assert_eq!(r[2].class.as_deref(), Some("4-axle"));
    assert_eq!(set.report.filled_axle_weights, 4);
    // Reading is reproducible (the variability stream depends on the data row only).
    let again = read_records(&data("examples/toll.csv"), None, &strict()).unwrap();
    assert_eq!(again.records, set.records);
}

/// k-th moment of the template factor f = exp(σZ − σ²/2), Z standard normal truncated to ±3:
/// E[f^k] = exp(k(k−1)σ²/2)·(Φ(3 − kσ) − Φ(−3 − kσ))/(Φ(3) − Φ(−3)).
fn factor_moment(cov: f64, k: f64) -> f64 {
    use wvb::stats::special::norm_cdf;
    let s = (1.0 + cov * cov).ln().sqrt();
    (0.5 * k * (k - 1.0) * s * s).exp() * (norm_cdf(3.0 - k * s) - norm_cdf(-3.0 - k * s))
        / (norm_cdf(3.0) - norm_cdf(-3.0))
}

#[test]
fn toll_day_gvw_matches_template_variability() {
    let set = read_records(&data("sutong_day_toll.csv"), None, &strict()).unwrap();
    let tmpl_gvw = [(2, 140e3), (3, 250e3), (4, 365e3), (5, 475e3), (6, 550e3)];
    let c = wvb::traffic::template::GVW_COV;
    let m_factor = factor_moment(c, 1.0);
    let cov_factor = (factor_moment(c, 2.0) / (m_factor * m_factor) - 1.0).sqrt();
    for (n, g) in tmpl_gvw {
        let x: Vec<f64> = set
            .records
            .iter()
            .filter(|r| r.n_axles() == n)
            .map(|r| r.gvw_n())
            .collect();
        let (m, sd) = wvb::stats::summary::mean_std(&x);
        // SE of the mean = CoV·g/√n; 4 SE.
        let se = 0.2 * g / (x.len() as f64).sqrt();
        assert!(
            (m - g * m_factor).abs() < 4.0 * se,
            "{n} axles: mean {m} vs {}",
            g * m_factor
        );
        // GVW = template GVW × factor (up to 10 N rounding), so its CoV is the factor's. SE of a
        // sample sd ≈ sd·√((κ − 1)/(4n)), κ the kurtosis (estimated from the sample); the SE of
        // the mean adds little to the CoV's; 4 SE.
        let cov = sd / m;
        let k4 = x.iter().map(|v| ((v - m) / sd).powi(4)).sum::<f64>() / x.len() as f64;
        let se_cov = cov * ((k4 - 1.0) / (4.0 * x.len() as f64)).sqrt();
        assert!(
            (cov - cov_factor).abs() < 4.0 * se_cov,
            "{n} axles: CoV {cov} vs {cov_factor}"
        );
    }
}

fn sutong() -> FleetModel {
    FleetModel::load(&data("sutong_fleet.toml")).unwrap()
}

#[test]
fn csv_round_trip_is_exact() {
    let recs = generate(&sutong(), 24.0, 99);
    assert!(recs.len() > 10_000);
    let text = csv::to_string(&recs).unwrap();
    let back = read_str(&text, "mem.csv", Format::Csv, &strict()).unwrap();
    assert_eq!(back.records, recs);
    assert!(back.report.skipped.is_empty());
    // The shipped day is what the README says: `generate sutong_fleet.toml --hours 24 --seed 4`.
    let shipped = read_records(&data("sutong_day.csv"), None, &strict()).unwrap();
    assert_eq!(shipped.records, generate(&sutong(), 24.0, 4));
}

#[test]
fn wim_round_trips_within_resolution() {
    let recs = generate(&sutong(), 2.0, 5);
    for (fmt, dt, dv, dw, ds, track) in [
        (Format::Mon, 0.0005, 0.5 / 3.6, 0.5 * G, 0.0005, false),
        (Format::Castor, 0.005, 0.05, 50.0 * G, 0.05, false),
        (Format::Bedit, 0.005, 0.05, 50.0 * G, 0.05, false),
        (Format::Ditis, 0.005, 0.05, 50.0 * G, 0.05, true),
    ] {
        let text = wvb::traffic::wim::to_string(&recs, fmt).unwrap();
        let back = read_str(&text, "mem", fmt, &strict()).unwrap();
        assert!(
            back.report.warnings.is_empty(),
            "{fmt}: {:?}",
            &back.report.warnings[..1]
        );
        assert_eq!(back.records.len(), recs.len(), "{fmt}");
        for (a, b) in recs.iter().zip(&back.records) {
            assert!(
                close(a.time_s, b.time_s, dt + 1e-9),
                "{fmt}: time {} vs {}",
                a.time_s,
                b.time_s
            );
            assert_eq!((a.lane, a.direction), (b.lane, b.direction), "{fmt}");
            assert!(close(a.speed_mps, b.speed_mps, dv + 1e-9), "{fmt}");
            assert_vec(&b.axle_weights_n, &a.axle_weights_n, dw + 1e-6, "weights");
            assert_vec(
                &b.axle_spacings_m,
                &a.axle_spacings_m,
                ds + 1e-9,
                "spacings",
            );
            if track {
                assert!(close(a.track_width_m, b.track_width_m, 0.005 + 1e-9));
            }
        }
    }
}

// ---------- malformed input ----------

fn err_of(text: &str, opts: &ReadOptions, fmt: Format) -> String {
    match read_str(text, "bad.txt", fmt, opts) {
        Ok(s) => panic!("expected an error, got {} records", s.records.len()),
        Err(e) => e.to_string(),
    }
}

const HDR: &str = "time_s,lane,direction,n_axles,axle_weights_kn,axle_spacings_m\n";

#[test]
fn csv_errors_name_line_column_and_fix() {
    let o = strict();
    let cases = [
        (
            format!("{HDR}10,1,inc,2,40;1x0,5.5\n"),
            "bad.txt:2:5:",
            "bad axle weight",
        ),
        (
            format!("{HDR}10,1,inc,3,40;100,5.5\n"),
            "bad.txt:2:5:",
            "2 axle weights for n_axles = 3",
        ),
        (
            format!("{HDR}10,1,inc,2,40;100,5.5;1\n"),
            "bad.txt:2:6:",
            "2 axle spacings for n_axles = 2",
        ),
        (
            format!("{HDR}10,1,inc,2,40;-100,5.5\n"),
            "bad.txt:2:5:",
            "negative axle weight",
        ),
        (
            format!("{HDR}10,7,inc,2,40;100,5.5\n"),
            "bad.txt:2:2:",
            "unknown lane 7",
        ),
        (
            format!("{HDR}10,1,inc,2,40;100,5.5\n# c\n9,1,inc,2,40;100,5.5\n"),
            "bad.txt:4:1:",
            "before",
        ),
        (
            format!("{HDR}ten,1,inc,2,40;100,5.5\n"),
            "bad.txt:2:1:",
            "bad time",
        ),
        (
            format!("{HDR}10,1,north,2,40;100,5.5\n"),
            "bad.txt:2:3:",
            "bad direction",
        ),
        (
            format!("{HDR}10,1,inc,2,40;100\n"),
            "bad.txt:2:6:",
            "5 fields where the header has 6",
        ),
        (
            "time_s,lane,dir,n_axles\n".to_string(),
            "bad.txt:1:3:",
            "unknown column 'dir'",
        ),
        (
            "time_s,lane,direction,n_axles\n10,1,inc,8\n".to_string(),
            "bad.txt:2:4:",
            "no class template for 8 axles",
        ),
    ];
    for (text, loc, what) in cases {
        let e = err_of(&text, &o, Format::Csv);
        assert!(e.starts_with(loc), "{e:?} should start with {loc}");
        assert!(e.contains(what), "{e:?} should mention {what}");
        assert!(e.contains("; fix: "), "{e:?} has no fix");
    }
}

#[test]
fn lenient_skips_counts_and_reports() {
    let text = format!(
        "{HDR}10,1,inc,2,40;100,5.5\n11,1,inc,2,40;x,5.5\n12,9,inc,2,40;100,5.5\n13,2,dec,2,40;100,5.5\n5,1,inc,2,40;100,5.5\n"
    );
    let set = read_str(
        &text,
        "bad.txt",
        Format::Csv,
        &ReadOptions {
            n_lanes: Some(6),
            lenient: true,
            lane_map: None,
        },
    )
    .unwrap();
    assert_eq!(set.records.len(), 2);
    assert_eq!(set.report.rows, 5);
    let lines: Vec<usize> = set.report.skipped.iter().map(|s| s.line).collect();
    assert_eq!(lines, vec![3, 4, 6]);
    assert!(set.report.skipped[1].reason.contains("unknown lane 9"));
    assert!(set.report.skipped[2].reason.contains("before"));
}

#[test]
fn wim_errors_name_line_column_and_fix() {
    let good = std::fs::read_to_string(data("examples/example.mon")).unwrap();
    let first = good.lines().next().unwrap().to_string();
    // GVW field is columns 31–36 (1-based).
    let mut bad_gvw = first.clone();
    bad_gvw.replace_range(30..36, "01A000");
    let e = err_of(&format!("{bad_gvw}\n"), &strict(), Format::Mon);
    assert!(
        e.starts_with("bad.txt:1:31:") && e.contains("GVW") && e.contains("fix:"),
        "{e}"
    );
    // Truncated line: the axle block is missing.
    let e = err_of(&format!("{}\n", &first[..55]), &strict(), Format::Mon);
    assert!(
        e.starts_with("bad.txt:1:56:") && e.contains("axle 1 spacing"),
        "{e}"
    );
    // Direction code 7.
    let mut bad_dir = first.clone();
    bad_dir.replace_range(45..46, "7");
    let e = err_of(&format!("{bad_dir}\n"), &strict(), Format::Mon);
    assert!(
        e.starts_with("bad.txt:1:46:") && e.contains("unknown direction code 7"),
        "{e}"
    );
    // Lane 8 on a six-lane bridge.
    let mut bad_lane = first.clone();
    bad_lane.replace_range(44..45, "8");
    let e = err_of(&format!("{bad_lane}\n"), &strict(), Format::Mon);
    assert!(
        e.starts_with("bad.txt:1:45:") && e.contains("unknown lane 8"),
        "{e}"
    );
    // Out of order: the second line moved before the first.
    let mut lines: Vec<&str> = good.lines().collect();
    lines.swap(0, 1);
    let e = err_of(&(lines.join("\n") + "\n"), &strict(), Format::Mon);
    assert!(
        e.starts_with("bad.txt:2:10:") && e.contains("before"),
        "{e}"
    );
    // CASTOR with a bad month.
    let cas = std::fs::read_to_string(data("examples/example.cas")).unwrap();
    let mut bad = cas.lines().next().unwrap().to_string();
    bad.replace_range(6..8, "13");
    let e = err_of(&format!("{bad}\n"), &strict(), Format::Castor);
    assert!(
        e.starts_with("bad.txt:1:5:") && e.contains("invalid date"),
        "{e}"
    );
}

#[test]
fn file_errors_name_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("toll_bad.csv");
    std::fs::write(&p, format!("{HDR}10,1,inc,2,40;100,abc\n")).unwrap();
    let e = read_records(&p, None, &strict()).unwrap_err().to_string();
    assert!(e.starts_with(&format!("{}:2:6:", p.display())), "{e}");
    let p2 = dir.path().join("noext");
    std::fs::write(&p2, "MON...\n").unwrap();
    let e = read_records(&p2, None, &strict()).unwrap_err().to_string();
    assert!(e.contains("--format"), "{e}");
}

/// The hand-made MON day with two directions (tests/data/two_directions.mon).
fn two_directions() -> std::path::PathBuf {
    common::repo("tests/data/two_directions.mon")
}

#[test]
fn mon_lanes_count_within_each_direction() {
    // the file's lanes 1–3 of each direction on a six-lane road: increasing l → deck lane l,
    // decreasing l → deck lane 7 − l (the reference simulator's cumulative numbering)
    let set = read_records(&two_directions(), None, &strict()).unwrap();
    let lanes: Vec<(Direction, u32)> = set.records.iter().map(|r| (r.direction, r.lane)).collect();
    use Direction::{Decreasing as D, Increasing as I};
    assert_eq!(
        lanes,
        vec![
            (I, 1),
            (D, 5),
            (D, 6),
            (I, 3),
            (I, 1),
            (D, 4),
            (I, 2),
            (D, 5),
            (I, 1)
        ]
    );
    let n_axles: Vec<usize> = set.records.iter().map(|r| r.n_axles()).collect();
    assert_eq!(n_axles, vec![2, 7, 9, 5, 7, 2, 9, 5, 3]);
    // without the road's lane count, the file's own (3 + 3) gives the same lanes
    let own = read_records(
        &two_directions(),
        None,
        &ReadOptions {
            n_lanes: None,
            ..strict()
        },
    )
    .unwrap();
    assert_eq!(
        own.records.iter().map(|r| r.lane).collect::<Vec<_>>(),
        lanes.iter().map(|l| l.1).collect::<Vec<_>>()
    );
    // an explicit map: both directions' lane 1 on the inner lanes 3 and 4, and so on
    let map = |d: Direction, lane: u32, deck: u32| wvb::traffic::record::LaneMapEntry {
        direction: d,
        lane,
        deck_lane: deck,
    };
    let mapped = read_records(
        &two_directions(),
        None,
        &ReadOptions {
            lane_map: Some(vec![
                map(I, 1, 3),
                map(I, 2, 2),
                map(I, 3, 1),
                map(D, 1, 4),
                map(D, 2, 5),
                map(D, 3, 6),
            ]),
            ..strict()
        },
    )
    .unwrap();
    assert_eq!(
        mapped.records.iter().map(|r| r.lane).collect::<Vec<_>>(),
        vec![3, 5, 4, 1, 3, 6, 2, 5, 3]
    );
    // a lane the map does not name is an error naming line and field
    let e = read_records(
        &two_directions(),
        None,
        &ReadOptions {
            lane_map: Some(vec![map(I, 1, 1)]),
            ..strict()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("two_directions.mon:4:45:") && e.contains("lane_map"),
        "{e}"
    );
    // writing MON and reading it back keeps the deck lanes
    let text = wvb::traffic::wim::to_string(&set.records, Format::Mon).unwrap();
    let back = read_str(&text, "back.mon", Format::Mon, &strict()).unwrap();
    assert_eq!(
        back.records
            .iter()
            .map(|r| (r.direction, r.lane))
            .collect::<Vec<_>>(),
        lanes
    );
    // deck lanes the format cannot express are refused, not written wrongly
    let mut odd = set.records.clone();
    odd[1].lane = 2; // a decreasing vehicle on an increasing-direction lane
    let e = wvb::traffic::wim::to_string(&odd, Format::Mon)
        .unwrap_err()
        .to_string();
    assert!(e.contains("numbers lanes within each direction"), "{e}");
}

#[test]
fn wim_weights_use_the_writers_kilogram_factor() {
    // the reference simulator converts kg with 9.81 N/kg: a 9-axle crane of 9 × 12 000 kg
    let set = read_records(&two_directions(), None, &strict()).unwrap();
    let crane = &set.records[2];
    assert_eq!(crane.n_axles(), 9);
    assert!(
        (crane.gvw_n() - 108_000.0 * 9.81).abs() < 1e-6,
        "{}",
        crane.gvw_n()
    );
    assert_eq!(G, 9.81);
    assert!(set.report.warnings.is_empty(), "{:?}", set.report.warnings);
}

#[test]
fn csv_quoted_fields_bom_and_bad_utf8() {
    let o = strict();
    let text = "\u{feff}time_s,lane,direction,n_axles,axle_weights_n,axle_spacings_m,class\n\
                10,1,inc,2,40000;100000,5.5,\"crane, 2-axle\"\n";
    let set = read_str(text, "q.csv", Format::Csv, &o).unwrap();
    assert_eq!(set.records[0].class.as_deref(), Some("crane, 2-axle"));
    // the writer quotes it, and reading back gives the same record
    let back = read_str(
        &csv::to_string(&set.records).unwrap(),
        "b.csv",
        Format::Csv,
        &o,
    )
    .unwrap();
    assert_eq!(back.records, set.records);
    // an unclosed quote names line and field
    let e = read_str(
        "time_s,lane,direction,n_axles,class\n10,1,inc,2,\"open\n",
        "u.csv",
        Format::Csv,
        &o,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("u.csv:2:5:") && e.contains("closing quote"),
        "{e}"
    );
    // a file that is not UTF-8: the line and column of the bad byte
    let d = std::env::temp_dir().join(format!("wvb-utf8-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join("latin1.csv");
    std::fs::write(
        &p,
        b"time_s,lane,direction,n_axles,class\n10,1,inc,2,Stra\xdfe\n",
    )
    .unwrap();
    let e = format!("{:#}", read_records(&p, None, &o).unwrap_err());
    assert!(e.contains("latin1.csv:2:16:") && e.contains("UTF-8"), "{e}");
}

//! The `wvb field …` subcommands, driven through the real binary.

mod common;

use std::path::Path;

use wvb::field::roughness::{self, RoadSpectrumKind, RoughnessConfig};
use wvb::field::wind::{self, WindConfig};
use wvb::output::table::{read_parquet, Table};

fn wvb(args: &[&str]) -> (bool, String) {
    let out = common::wvb().args(args).output().expect("run wvb");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn f64s<'a>(t: &'a Table, name: &str) -> &'a [f64] {
    t.f64s(name).unwrap()
}

fn u32s<'a>(t: &'a Table, name: &str) -> &'a [u32] {
    t.u32s(name).unwrap()
}

fn names(t: &Table) -> Vec<&str> {
    t.columns.iter().map(|(n, _)| n.as_str()).collect()
}

#[test]
fn roughness_writes_long_format_parquet_matching_the_library() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("r.parquet");
    let fs = f.to_str().unwrap();
    let args = [
        "field",
        "roughness",
        "--class",
        "B",
        "--length",
        "100",
        "--paths",
        "3",
        "--path-spacing",
        "1.8",
        "--dx",
        "0.1",
        "--seed",
        "5",
        "--out",
        fs,
    ];
    let (ok, err) = wvb(&args);
    assert!(ok, "{err}");
    let t = read_parquet(&f).unwrap();
    assert_eq!(names(&t), ["path", "y_m", "x_m", "z_m"]);
    assert_eq!(t.n_rows(), 3 * 1001);
    let (path, y, x, z) = (
        u32s(&t, "path"),
        f64s(&t, "y_m"),
        f64s(&t, "x_m"),
        f64s(&t, "z_m"),
    );
    assert_eq!((path[0], path[1001], path[3002]), (0, 1, 2));
    assert_eq!((y[0], y[1001], y[3002]), (-1.8, 0.0, 1.8));
    assert_eq!(x[0], 0.0);
    assert!((x[1000] - 100.0).abs() < 1e-9);
    let cfg = RoughnessConfig {
        dx: 0.1,
        approach_m: 0.0,
        ..Default::default()
    };
    let lib = roughness::generate(&cfg, 0.0, 100.0, &[-1.8, 0.0, 1.8], 5).unwrap();
    for p in 0..3 {
        assert_eq!(&z[p * 1001..(p + 1) * 1001], &lib.z[p][..]);
    }
    // Deterministic: the same command writes the same numbers (the provenance metadata holds
    // the creation time, so it is left out of the comparison).
    let (ok, _) = wvb(&args);
    assert!(ok);
    common::assert_same(&read_parquet(&f).unwrap(), &t, "second roughness run");

    // Dodds–Robson through --dodds-robson A.
    let (ok, err) = wvb(&[
        "field",
        "roughness",
        "--dodds-robson",
        "16e-6",
        "--length",
        "50",
        "--paths",
        "1",
        "--dx",
        "0.1",
        "--seed",
        "2",
        "--out",
        fs,
    ]);
    assert!(ok, "{err}");
    let t = read_parquet(&f).unwrap();
    let cfg = RoughnessConfig {
        spectrum: RoadSpectrumKind::DoddsRobson,
        a: Some(16e-6),
        dx: 0.1,
        approach_m: 0.0,
        ..Default::default()
    };
    let lib = roughness::generate(&cfg, 0.0, 50.0, &[0.0], 2).unwrap();
    assert_eq!(f64s(&t, "z_m"), &lib.z[0][..]);
}

#[test]
fn wind_writes_long_format_parquet_matching_the_library() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("w.parquet");
    let fs = f.to_str().unwrap();
    let base = [
        "field",
        "wind",
        "--mean",
        "30",
        "--height",
        "50",
        "--points",
        "4",
        "--spacing",
        "20",
        "--duration",
        "60",
        "--dt",
        "0.1",
        "--seed",
        "3",
        "--out",
        fs,
    ];
    let (ok, err) = wvb(&base);
    assert!(ok, "{err}");
    let t = read_parquet(&f).unwrap();
    assert_eq!(names(&t), ["point", "x_m", "t_s", "u_mps", "w_mps"]);
    assert_eq!(t.n_rows(), 4 * 600);
    let (pt, x, tt) = (u32s(&t, "point"), f64s(&t, "x_m"), f64s(&t, "t_s"));
    assert_eq!((pt[599], pt[600], x[600], x[2399]), (0, 1, 20.0, 60.0));
    assert!((tt[599] - 59.9).abs() < 1e-9 && tt[600] == 0.0);
    let cfg = WindConfig {
        mean_speed_mps: 30.0,
        reference_height_m: 50.0,
        duration_s: 60.0,
        dt_s: 0.1,
        ..Default::default()
    };
    let lib = wind::generate_line(&cfg, &[0.0, 20.0, 40.0, 60.0], 50.0, 3).unwrap();
    assert_eq!(f64s(&t, "u_mps"), &lib.u[..]);
    assert_eq!(f64s(&t, "w_mps"), &lib.w[..]);
    // The Cholesky method gives the same field to round-off.
    let mut chol = base.to_vec();
    chol.extend(["--method", "cholesky"]);
    let (ok, err) = wvb(&chol);
    assert!(ok, "{err}");
    let t2 = read_parquet(&f).unwrap();
    let d = f64s(&t2, "u_mps")
        .iter()
        .zip(&lib.u)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(d < 1e-10, "{d}");
    // Other spectra parse.
    let mut other = base.to_vec();
    other.extend([
        "--spectrum-u",
        "von-karman",
        "--spectrum-w",
        "lumley-panofsky",
        "--iu",
        "0.1",
    ]);
    let (ok, err) = wvb(&other);
    assert!(ok, "{err}");
}

fn fails_with(args: &[&str], needles: &[&str]) {
    let (ok, err) = wvb(args);
    assert!(!ok, "{args:?} should fail");
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{n}` not in: {err}");
    }
}

#[test]
fn bad_flags_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("x.parquet");
    let out = f.to_str().unwrap();
    // Base flags, with the ones under test replaced.
    let build = |sub: &'static str,
                 base: &[(&'static str, &'static str)],
                 over: &[(&'static str, &'static str)]| {
        let mut a = vec!["field", sub, "--out", out];
        for (k, v) in base
            .iter()
            .filter(|(k, _)| over.iter().all(|(o, _)| o != k))
        {
            a.extend([*k, *v]);
        }
        for (k, v) in over {
            a.extend([*k, *v]);
        }
        a
    };
    let wind_base = [
        ("--mean", "30"),
        ("--height", "50"),
        ("--points", "3"),
        ("--spacing", "10"),
        ("--duration", "60"),
    ];
    let wind = |over: &[(&'static str, &'static str)]| build("wind", &wind_base, over);
    fails_with(&wind(&[("--spacing", "-10")]), &["`--spacing`", "positive"]);
    fails_with(
        &wind(&[("--dt", "0.2"), ("--f-max", "5")]),
        &["`--dt`", "Nyquist", "`--f-max`", "0.1"],
    );
    fails_with(&wind(&[("--dt", "-1")]), &["`--dt`"]);
    fails_with(&wind(&[("--spectrum-u", "harris")]), &["harris", "kaimal"]);
    let rough_base = [("--length", "100")];
    let rough = |over: &[(&'static str, &'static str)]| build("roughness", &rough_base, over);
    fails_with(&rough(&[("--class", "Q")]), &["`--class`", "A, B, C"]);
    fails_with(&rough(&[("--dx", "-0.05")]), &["`--dx`", "positive"]);
    fails_with(
        &rough(&[("--dx", "0.1"), ("--n-max", "60")]),
        &["`--n-max`", "Nyquist", "`--dx`"],
    );
    fails_with(
        &rough(&[("--paths", "2"), ("--path-spacing", "-1")]),
        &["`--path-spacing`"],
    );
    fails_with(&rough(&[("--length", "-5")]), &["`--length`"]);
    assert!(!Path::new(out).exists());
}

//! Issue 15 part 2 (docs/rail.md §Validation): the `[track]` table and `wvb field track`, the
//! rail car coupled to the deck (`solver::rail`) and `[[trains]]` in `wvb simulate`.

mod common;

use wvb::field::track::{
    psd_estimate, TrackConfig, TrackPlan, TrackSpectrumKind, HANN_BIN_INFLATION,
};
use wvb::output::table::read_parquet;

// ---------------------------------------------------------------------------------------------
// Track irregularity: `[track]` and `wvb field track`
// ---------------------------------------------------------------------------------------------

/// The averaged periodogram of one long realisation against the target spectrum, per octave
/// band, all four components, FRA class 6 and German high disturbance.
///
/// Statistical error of the estimator: K non-overlapping Hann segments, M lines in the band.
/// Each line of a Gaussian record is the mean of K independent χ²₂/2 variables (relative
/// variance 1/K); adjacent Hann lines correlate (`HANN_BIN_INFLATION` = 1.944), so the band
/// mean has the relative standard error σ = √(1.944/(K·M)). The test allows 4σ (a false alarm
/// once in ~16 000 bands) plus the window's bias: the band starts at 2·n_min, 26 lines above the
/// segment's first, where the Hann leakage of an Ω⁻⁴ spectrum and its smoothing bias
/// (≈ ½ S''/S·Δn², < 0.5 % at 26 lines) stay below 1 %.
#[test]
fn long_track_psd_matches_the_target_within_the_estimators_error() {
    for (spectrum, seed) in [
        (TrackSpectrumKind::Fra, 3u64),
        (TrackSpectrumKind::GermanHigh, 11),
    ] {
        let cfg = TrackConfig {
            spectrum,
            approach_m: 0.0,
            ..TrackConfig::default()
        };
        let seg = 16_384; // 4096 m: 13.4 wavelengths of the longest (304.8 m)
        let k = 96;
        let length = (k * seg) as f64 * cfg.dx;
        let plan = TrackPlan::new(&cfg, 0.0, length).unwrap();
        let comps = plan.components(seed);
        let spectra = cfg.spectra().unwrap();
        let mut worst: f64 = 0.0;
        for (c, x) in comps.iter().enumerate() {
            let est = psd_estimate(x, cfg.dx, seg).unwrap();
            assert_eq!(est.segments, k);
            let target = spectra.components()[c];
            let mut lo = 2.0 * cfg.n_min;
            while lo * 2.0 <= cfg.n_max {
                let hi = lo * 2.0;
                let idx: Vec<usize> = (0..est.n.len())
                    .filter(|&i| est.n[i] >= lo && est.n[i] < hi)
                    .collect();
                let m = idx.len() as f64;
                let e: f64 = idx.iter().map(|&i| est.psd[i]).sum::<f64>() / m;
                let t: f64 = idx.iter().map(|&i| target.psd(est.n[i])).sum::<f64>() / m;
                let sigma = (HANN_BIN_INFLATION / (k as f64 * m)).sqrt();
                let err = e / t - 1.0;
                worst = worst.max(err.abs() / sigma);
                assert!(
                    err.abs() < 4.0 * sigma + 0.01,
                    "{spectrum:?} component {c} band {lo:.4}–{hi:.4}: estimate/target − 1 = {err:.4}, σ = {sigma:.4}"
                );
                lo = hi;
            }
        }
        eprintln!("{spectrum:?}: worst band error {worst:.2} σ");
        assert!(worst > 0.0);
    }
}

#[test]
fn track_is_deterministic_in_the_seed() {
    let cfg = TrackConfig::default();
    let plan = TrackPlan::new(&cfg, 0.0, 500.0).unwrap();
    let a = plan.components(7);
    let b = TrackPlan::new(&cfg, 0.0, 500.0).unwrap().components(7);
    assert_eq!(a, b);
    let c = plan.components(8);
    assert_ne!(a[0], c[0]);
}

#[test]
fn field_track_writes_the_rails_and_their_psds() {
    let dir = common::tmp_dir("field-track");
    let sc = common::repo("scenarios/rail_girder.toml");
    let run = |out: &std::path::Path, seed: &str| {
        common::ok(common::wvb().args([
            "field",
            "track",
            sc.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--seed",
            seed,
        ]))
    };
    run(&dir.join("a"), "5");
    run(&dir.join("b"), "5");
    for f in [
        "track.parquet",
        "track_psd.parquet",
        "track_psd.png",
        "track_psd.svg",
    ] {
        assert!(dir.join("a").join(f).is_file(), "{f}");
    }
    let t = read_parquet(&dir.join("a/track.parquet")).unwrap();
    let tb = read_parquet(&dir.join("b/track.parquet")).unwrap();
    common::assert_same(&t, &tb, "the same seed");
    // the library's realisation over the deck (40 m) and the approach (100 m)
    let scenario = wvb::scenario::Scenario::load(&sc).unwrap();
    let cfg = scenario.track.clone().unwrap();
    let plan = TrackPlan::new(&cfg, 0.0, 40.0).unwrap();
    let comps = plan.components(5);
    let x = t.f64s("x_m").unwrap();
    assert_eq!(x.len(), comps[0].len());
    assert!((x[0] + 100.0).abs() < 1e-12 && (x[x.len() - 1] - 40.0).abs() < 1e-9);
    for (name, c) in ["profile_m", "cross_level_m", "alignment_m", "gauge_m"]
        .iter()
        .zip(&comps)
    {
        assert_eq!(t.f64s(name).unwrap(), &c[..], "{name}");
    }
    let zl = t.f64s("z_left_m").unwrap();
    let zr = t.f64s("z_right_m").unwrap();
    let yl = t.f64s("y_left_m").unwrap();
    let yr = t.f64s("y_right_m").unwrap();
    for i in 0..x.len() {
        assert!((zl[i] - (comps[0][i] + 0.5 * comps[1][i])).abs() < 1e-15);
        assert!((zr[i] - (comps[0][i] - 0.5 * comps[1][i])).abs() < 1e-15);
        assert!((yl[i] - (comps[2][i] + 0.5 * comps[3][i])).abs() < 1e-15);
        assert!((yr[i] - (comps[2][i] - 0.5 * comps[3][i])).abs() < 1e-15);
    }
    let p = read_parquet(&dir.join("a/track_psd.parquet")).unwrap();
    for col in ["n_cpm", "psd_m2_per_cpm", "target_m2_per_cpm"] {
        assert!(p
            .f64s(col)
            .unwrap()
            .iter()
            .all(|v| v.is_finite() && *v >= 0.0));
    }
    // a bad key names itself; a bad value names `track.<key>`; no [track] says so
    let bad = common::scenario_variant(
        "scenarios/rail_girder.toml",
        &dir,
        "bad_key.toml",
        &[("class = 6", "clas = 6")],
    );
    let (_, err) = common::fails(common::wvb().args(["field", "track", bad.to_str().unwrap()]));
    assert!(err.contains("clas"), "{err}");
    let bad = common::scenario_variant(
        "scenarios/rail_girder.toml",
        &dir,
        "bad_class.toml",
        &[("class = 6", "class = 7")],
    );
    let (_, err) = common::fails(common::wvb().args(["field", "track", bad.to_str().unwrap()]));
    assert!(
        err.contains("`track.class`") && err.contains("1 (worst) to 6"),
        "{err}"
    );
    let (_, err) = common::fails(
        common::wvb().args([
            "field",
            "track",
            common::repo("scenarios/girder_trucks.toml")
                .to_str()
                .unwrap(),
        ]),
    );
    assert!(err.contains("no [track]"), "{err}");
}

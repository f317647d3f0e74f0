//! Statistical acceptance tests of the road-roughness generator.
//!
//! Most tests use records that are exactly one period of the synthesis (50 000 samples at
//! 0.05 m; the test asserts it), so the DFT of a record gives the random Fourier coefficients
//! without leakage and every estimate below is unbiased; its scatter is then pure sampling error,
//! which each test quantifies. Generic lengths (a window of a longer period) are covered by the
//! variance, smoothing and periodicity tests, whose estimators are window-insensitive.

mod common;

use std::sync::OnceLock;

use common::spectral::{
    band_interval, bands, bin_power, dft, max_lagged_slope_correlation, seed_offset, simpson_log,
};
use wvb::field::roughness::{self, RoadSpectrumKind, RoughnessConfig, RoughnessPlan};
use wvb::field::RoadProfile;

const N: usize = 50_000;
const DX: f64 = 0.05;
const N_MIN: f64 = 0.014;
/// Length giving exactly N samples (approach 0): (N − 1)·dx.
const LEN: f64 = (N - 1) as f64 * DX;
/// Paths 1.8 m and 3.75 m apart (and 1.95 m).
const PATHS: [f64; 3] = [0.0, 1.8, 3.75];
const G0_B: f64 = 64e-6;

/// ISO 8608 class B: G_d(n) = G0 (n/0.1)^-2, written out here independently of the library.
fn iso_b(n: f64) -> f64 {
    G0_B * (n / 0.1).powi(-2)
}

/// ∫_a^b of iso_b, closed form.
fn iso_b_power(a: f64, b: f64) -> f64 {
    G0_B * 0.01 * (1.0 / a - 1.0 / b)
}

fn cfg_b() -> RoughnessConfig {
    RoughnessConfig {
        class: "B".into(),
        dx: DX,
        n_min: N_MIN,
        approach_m: 0.0,
        ..Default::default()
    }
}

/// Per-bin ensemble sums over R realisations of the exact-period records.
struct Ensemble {
    r: usize,
    k_lo: usize,
    k_hi: usize,
    df: f64,
    n_max: f64,
    /// Σ_r I_p(k) per path, bins k_lo..=k_hi.
    power: Vec<Vec<f64>>,
    /// Σ_r Re(X_p X̄_q)·2/N² for the pairs (0,1), (1,2), (0,2).
    cross: Vec<Vec<f64>>,
    /// Σ_r mean_i z_p(i)² per path.
    mean_square: Vec<f64>,
}

fn ensemble(cfg: &RoughnessConfig, paths: &[f64], r: usize, seed0: u64) -> Ensemble {
    let plan = RoughnessPlan::new(cfg, 0.0, LEN, paths).unwrap();
    assert_eq!(plan.n_samples(), N);
    let seed0 = seed0 + seed_offset();
    let g = plan.grid().clone();
    assert_eq!(g.n_fft, N, "the test needs records of exactly one period");
    let nb = g.k_hi - g.k_lo + 1;
    let np = paths.len();
    let pairs: Vec<(usize, usize)> = [(0, 1), (1, 2), (0, 2)]
        .into_iter()
        .filter(|&(_, q)| q < np)
        .collect();
    let mut e = Ensemble {
        r,
        k_lo: g.k_lo,
        k_hi: g.k_hi,
        df: g.df,
        n_max: cfg.n_max(),
        power: vec![vec![0.0; nb]; np],
        cross: vec![vec![0.0; nb]; pairs.len()],
        mean_square: vec![0.0; np],
    };
    for s in 0..r {
        let prof = plan.generate(seed0 + s as u64);
        let xs: Vec<_> = prof.z.iter().map(|z| dft(z)).collect();
        for (p, x) in xs.iter().enumerate() {
            e.mean_square[p] += prof.z[p].iter().map(|v| v * v).sum::<f64>() / N as f64;
            for (acc, &xk) in e.power[p].iter_mut().zip(&x[g.k_lo..=g.k_hi]) {
                *acc += bin_power(xk, N);
            }
        }
        for (c, &(p, q)) in pairs.iter().enumerate() {
            for m in 0..nb {
                let k = g.k_lo + m;
                e.cross[c][m] += 2.0 * (xs[p][k] * xs[q][k].conj()).re / (N as f64 * N as f64);
            }
        }
    }
    e
}

/// Class B on three paths, R = 300 realisations (≈ 1 s).
fn iso_ensemble() -> &'static Ensemble {
    static E: OnceLock<Ensemble> = OnceLock::new();
    E.get_or_init(|| ensemble(&cfg_b(), &PATHS, 300, 1_000))
}

/// Octave-band PSD within ±5 % of the target over the whole generated band.
///
/// Sampling error: each bin's power is the target times an Exp(1) variable. The worst band is the
/// first octave, 35 bins with weights ∝ k⁻² (effective ≈ 30 independent bins), so one path of one
/// realisation has relative std ≈ 1/√30 = 0.18. The three paths are partly coherent at these
/// wavenumbers (r ≈ 0.4 → power correlation r² ≈ 0.16), worth ≈ 2.5 independent paths; with
/// R = 300 the band estimate has relative std ≈ 0.18/√750 ≈ 0.7 %: ±5 % is > 7σ. Higher bands
/// contain more bins and are tighter still.
#[test]
fn psd_per_octave_band_matches_iso_class_b() {
    let e = iso_ensemble();
    let bs = bands(e.k_lo, e.k_hi, e.df, N_MIN, 2.0);
    assert!(bs.len() >= 9, "0.014–10 cycle/m spans 9.5 octaves");
    let mut worst: f64 = 0.0;
    for (first, last) in bs {
        let (a, b) = band_interval(first, last, e.k_lo, e.k_hi, e.df, N_MIN, e.n_max);
        let target = iso_b_power(a, b);
        for p in 0..PATHS.len() {
            let est: f64 = e.power[p][first - e.k_lo..=last - e.k_lo]
                .iter()
                .sum::<f64>()
                / e.r as f64;
            let ratio = est / target;
            worst = worst.max((ratio - 1.0).abs());
            if std::env::var("WVB_FIELD_VERBOSE").is_ok() {
                eprintln!("  path {p} band {a:.4}–{b:.4}: {ratio:.4}");
            }
            assert!(
                (ratio - 1.0).abs() < 0.05,
                "path {p}, band {a:.4}–{b:.4} cycle/m: PSD ratio {ratio:.4}"
            );
        }
    }
    eprintln!(
        "roughness ISO B: worst octave-band PSD error {:.2} %",
        worst * 100.0
    );
}

/// σ_z within 2 % of the band-limited analytic value √(G0·0.01·(1/n_min − 1/n_max)).
///
/// Sampling error: the variance is dominated by the lowest bins (weights ∝ k⁻² from k = 35:
/// ≈ 105 effective bins), so one path's mean square has relative std ≈ 1/√105 ≈ 0.10; over
/// ≈ 750 effective path-realisations the std is 0.36 % in σ², 0.18 % in σ: 2 % is > 10σ.
#[test]
fn sigma_z_matches_band_limited_variance() {
    let e = iso_ensemble();
    let target = iso_b_power(N_MIN, e.n_max);
    let lib = cfg_b().band_variance().unwrap();
    assert!((lib / target - 1.0).abs() < 1e-12);
    for p in 0..PATHS.len() {
        let sigma = (e.mean_square[p] / e.r as f64).sqrt();
        let ratio = sigma / target.sqrt();
        eprintln!("roughness ISO B path {p}: σ_z ratio {ratio:.4}");
        assert!(
            (ratio - 1.0).abs() < 0.02,
            "path {p}: σ_z = {sigma:.6e} m vs {:.6e} m",
            target.sqrt()
        );
    }
}

/// Coherence between paths 1.8 m and 3.75 m apart within 0.03 RMS of exp(−ρ t 2πn).
///
/// Estimator: in each third-octave band, Σ Re(X_p X̄_q) / √(Σ|X_p|² Σ|X_q|²) pooled over bins
/// and realisations, against the same power-weighted average of the target (its expectation).
/// Using the real part (the target cross-spectrum is real) avoids the positive bias of |γ| at low
/// coherence. With M pooled ordinates its std is ≈ (1 − r²)/√(2M); the lowest band has ≈ 9 bins
/// × 300 realisations (fewer effective, weights ∝ k⁻²), std ≲ 0.02, and the higher bands are far
/// tighter, so the RMS over ≈ 30 bands is ≈ 0.005: 0.03 leaves a wide margin.
#[test]
fn lateral_coherence_matches_exponential_model() {
    let e = iso_ensemble();
    let cfg = cfg_b();
    let bs = bands(e.k_lo, e.k_hi, e.df, N_MIN, 2f64.powf(1.0 / 3.0));
    for (c, p, q) in [(0usize, 0usize, 1usize), (2, 0, 2)] {
        let t = PATHS[q] - PATHS[p];
        let mut sq = 0.0;
        let mut max_dev: f64 = 0.0;
        for &(first, last) in &bs {
            let (mut xy, mut xx, mut yy, mut tw, mut w) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for k in first..=last {
                let m = k - e.k_lo;
                xy += e.cross[c][m];
                xx += e.power[p][m];
                yy += e.power[q][m];
                let n = k as f64 * e.df;
                let s = iso_b(n);
                tw += s * (-4.0 * t * std::f64::consts::TAU * n).exp();
                w += s;
            }
            let est = xy / (xx * yy).sqrt();
            let dev = est - tw / w;
            sq += dev * dev;
            max_dev = max_dev.max(dev.abs());
        }
        let rms = (sq / bs.len() as f64).sqrt();
        eprintln!("roughness coherence t = {t} m: RMS {rms:.4}, max {max_dev:.4}");
        assert!(
            rms < 0.03,
            "t = {t} m: coherence RMS error {rms:.4} (max {max_dev:.4})"
        );
        // The library's own coherence function is the published one.
        assert!(
            (cfg.coherence(0.05, t) - (-4.0 * t * std::f64::consts::TAU * 0.05).exp()).abs()
                < 1e-15
        );
    }
    // The estimator can fail: the coherence is clearly non-trivial at the low end.
    let (first, last) = bs[0];
    let m = first - e.k_lo..=last - e.k_lo;
    let xy: f64 = e.cross[0][m.clone()].iter().sum();
    let xx: f64 = e.power[0][m.clone()].iter().sum();
    let yy: f64 = e.power[1][m].iter().sum();
    assert!(xy / (xx * yy).sqrt() > 0.3);
}

/// Dodds–Robson with two different exponents (w1 = 2.5 below n₀' = 1/(2π), w2 = 1.5 above): the
/// octave PSD within ±5 % and σ_z within 2 %.
///
/// One path, R = 400: the first octave has weights ∝ k^−2.5 (≈ 25 effective bins, relative std
/// 0.2 per record) → 0.2/√400 = 1 %: ±5 % is 5σ; σ² has ≈ 80 effective bins → 0.11/√400 =
/// 0.6 % (0.3 % in σ): 2 % is > 6σ.
#[test]
fn dodds_robson_psd_and_sigma() {
    let (a, w1, w2) = (16e-6, 2.5, 1.5);
    let n0 = 1.0 / std::f64::consts::TAU;
    let s = |n: f64| a * (n / n0).powf(if n <= n0 { -w1 } else { -w2 });
    let cfg = RoughnessConfig {
        spectrum: RoadSpectrumKind::DoddsRobson,
        a: Some(a),
        w1,
        w2,
        ..cfg_b()
    };
    let e = ensemble(&cfg, &[0.0], 400, 77);
    let mut worst: f64 = 0.0;
    // Integrals of the target by Simpson (independent of the library's closed form); split at
    // the kink n₀'.
    let power = |lo: f64, hi: f64| {
        let mut v = 0.0;
        if lo < n0 {
            v += simpson_log(s, lo, hi.min(n0), 400);
        }
        if hi > n0 {
            v += simpson_log(s, lo.max(n0), hi, 400);
        }
        v
    };
    for (first, last) in bands(e.k_lo, e.k_hi, e.df, N_MIN, 2.0) {
        let (lo, hi) = band_interval(first, last, e.k_lo, e.k_hi, e.df, N_MIN, e.n_max);
        let est: f64 = e.power[0][first - e.k_lo..=last - e.k_lo]
            .iter()
            .sum::<f64>()
            / e.r as f64;
        let ratio = est / power(lo, hi);
        worst = worst.max((ratio - 1.0).abs());
        assert!(
            (ratio - 1.0).abs() < 0.05,
            "band {lo:.4}–{hi:.4}: ratio {ratio:.4}"
        );
    }
    let target = power(N_MIN, e.n_max);
    assert!((cfg.band_variance().unwrap() / target - 1.0).abs() < 1e-8);
    let ratio = (e.mean_square[0] / e.r as f64 / target).sqrt();
    eprintln!(
        "roughness Dodds–Robson: worst octave PSD error {:.2} %, σ ratio {ratio:.4}",
        worst * 100.0
    );
    assert!((ratio - 1.0).abs() < 0.02, "σ ratio {ratio:.4}");
}

/// A generic deck (Sutong, 2088 m, with a 300 m approach; the record is a window of a longer
/// period) with tyre smoothing over 0.24 m: the mean square over the record equals
/// ∫ S(n)·H(n)² dn, H the moving-average transfer function, within 2 % in σ.
///
/// The mean square about zero is unbiased for any window (the process is stationary with zero
/// mean). Sampling: ≈ 100 effective bins (weights ∝ k⁻² from the lowest bin, k ≈ 34) per
/// record, relative std ≈ 0.1 in σ²; two paths 3.6 m apart (≈ independent), R = 250 →
/// 0.1/√500 = 0.45 % in σ², 0.22 % in σ: 2 % is ≈ 9σ. The unsmoothed σ is checked on the same records as a
/// control (the smoothing must remove variance, ≈ 1 % here for class B with 5-sample averaging).
#[test]
fn generic_length_with_smoothing_has_the_filtered_variance() {
    let dx = 0.05;
    let cfg = RoughnessConfig {
        class: "C".into(),
        dx,
        approach_m: 300.0,
        smoothing_m: Some(0.24),
        ..Default::default()
    };
    let raw_cfg = RoughnessConfig {
        smoothing_m: None,
        ..cfg.clone()
    };
    let paths = [-1.8, 1.8];
    let plan = RoughnessPlan::new(&cfg, 0.0, 2088.0, &paths).unwrap();
    let raw_plan = RoughnessPlan::new(&raw_cfg, 0.0, 2088.0, &paths).unwrap();
    assert!(plan.period_m() > 2388.0 + 0.24);
    let m = 5.0; // window: the odd sample count closest to 0.24/0.05 = 4.8
    let h2 = |n: f64| {
        let x = std::f64::consts::PI * n * dx;
        let v = (m * x).sin() / (m * x.sin());
        v * v
    };
    let g0 = 256e-6;
    let s = |n: f64| g0 * (n / 0.1).powi(-2);
    let n_max = 0.5 / dx;
    let target_smooth = simpson_log(|n| s(n) * h2(n), 0.014, n_max, 400);
    let target_raw = g0 * 0.01 * (1.0 / 0.014 - 1.0 / n_max);
    let (mut ms, mut ms_raw, mut count) = (0.0, 0.0, 0.0);
    for seed in (0..250u64).map(|s| s + seed_offset()) {
        let a = plan.generate(seed);
        let b = raw_plan.generate(seed);
        assert_eq!(a.x0, -300.0);
        assert_eq!(a.z[0].len(), (2388.0f64 / dx).round() as usize + 1);
        for p in 0..2 {
            ms += a.z[p].iter().map(|v| v * v).sum::<f64>() / a.z[p].len() as f64;
            ms_raw += b.z[p].iter().map(|v| v * v).sum::<f64>() / b.z[p].len() as f64;
            count += 1.0;
        }
    }
    let r_s = (ms / count / target_smooth).sqrt();
    let r_raw = (ms_raw / count / target_raw).sqrt();
    eprintln!("roughness generic length: σ ratio smoothed {r_s:.4}, raw {r_raw:.4}");
    assert!((r_s - 1.0).abs() < 0.02, "smoothed σ ratio {r_s:.4}");
    assert!((r_raw - 1.0).abs() < 0.02, "raw σ ratio {r_raw:.4}");
    assert!(ms < ms_raw);
}

/// No periodicity over the deck length (seed 004's profile repeated along its 2088 m deck).
///
/// For every lag from 1 m to (length − 500 m) the slope correlation over an overlap of ≥ 5000
/// samples has std ≤ 1/√5000 = 0.014; the largest of ≈ 2·10⁴ lags stays below ≈ 5σ = 0.07, so the
/// threshold 0.15 (> 10σ) never trips on a non-repeating profile, while a repeated one reaches ≈ 1
/// (checked below on a deliberately repeated profile, so the detector itself is tested).
#[test]
fn no_periodicity_over_the_deck() {
    let cfg = RoughnessConfig {
        dx: 0.1,
        approach_m: 300.0,
        ..Default::default()
    };
    let plan = RoughnessPlan::new(&cfg, 0.0, 2088.0, &[0.0]).unwrap();
    assert!(plan.period_m() >= 2388.0);
    for seed in [3u64, 4].map(|s| s + seed_offset()) {
        let z = &plan.generate(seed).z[0];
        let (r, lag) = max_lagged_slope_correlation(z, 10, 5000);
        eprintln!(
            "roughness periodicity seed {seed}: max |slope correlation| {:.3}",
            r.abs()
        );
        assert!(
            r.abs() < 0.15,
            "seed {seed}: slope correlation {r:.3} at lag {} m",
            lag as f64 * 0.1
        );
    }
    // The seed's artefact: a 600 m stretch repeated along the deck is detected at its period.
    let z = &plan.generate(3).z[0];
    let repeated: Vec<f64> = (0..z.len()).map(|i| z[i % 6000]).collect();
    let (r, lag) = max_lagged_slope_correlation(&repeated, 10, 5000);
    assert!(r > 0.9 && lag % 6000 == 0, "detector: r = {r}, lag {lag}");
}

#[test]
fn deterministic_in_seed_and_thread_count() {
    let cfg = RoughnessConfig::default();
    let y = roughness::wheel_paths(&[-1.875, 1.875], 1.8);
    assert_eq!(y, vec![-2.775, -0.975, 0.975, 2.775]);
    let a = roughness::generate(&cfg, 0.0, 300.0, &y, 42).unwrap();
    let b = roughness::generate(&cfg, 0.0, 300.0, &y, 42).unwrap();
    let c = roughness::generate(&cfg, 0.0, 300.0, &y, 43).unwrap();
    assert_eq!(a, b);
    assert_ne!(a.z[0], c.z[0]);
    let in_pool = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| roughness::generate(&cfg, 0.0, 300.0, &y, 42).unwrap())
    };
    assert_eq!(in_pool(1), a);
    assert_eq!(in_pool(2), a);
    // Shape: approach + deck, all paths, and the solver's look-up reproduces the samples.
    assert_eq!(a.x0, -100.0);
    assert_eq!(a.z.len(), 4);
    assert_eq!(a.z[0].len(), 8001);
    for (p, &yp) in a.y.iter().enumerate() {
        for i in [0usize, 1234, 8000] {
            let (z, _) = a.eval(a.x0 + i as f64 * a.dx, yp);
            assert!((z - a.z[p][i]).abs() < 1e-15);
        }
    }
    // Paths are different but correlated realisations; none is all zero.
    assert!(!a.is_smooth());
    assert_ne!(a.z[0], a.z[1]);
}

#[test]
fn bad_parameters_give_clear_errors() {
    let err = |cfg: RoughnessConfig, y: &[f64]| -> String {
        format!(
            "{:#}",
            roughness::generate(&cfg, 0.0, 100.0, y, 1).unwrap_err()
        )
    };
    let d = RoughnessConfig::default;
    let e = err(RoughnessConfig { dx: -0.05, ..d() }, &[0.0]);
    assert!(e.contains("`dx`") && e.contains("positive"), "{e}");
    let e = err(
        RoughnessConfig {
            class: "Z".into(),
            ..d()
        },
        &[0.0],
    );
    assert!(e.contains("`class`") && e.contains("A, B, C"), "{e}");
    let e = err(
        RoughnessConfig {
            n_max: Some(60.0),
            ..d()
        },
        &[0.0],
    );
    assert!(e.contains("`n_max`") && e.contains("Nyquist"), "{e}");
    let e = err(
        RoughnessConfig {
            spectrum: RoadSpectrumKind::DoddsRobson,
            ..d()
        },
        &[0.0],
    );
    assert!(e.contains("`a` is required"), "{e}");
    let e = err(RoughnessConfig { n_min: 20.0, ..d() }, &[0.0]);
    assert!(e.contains("band is empty"), "{e}");
    let e = err(d(), &[1.0, 0.0]);
    assert!(e.contains("strictly increasing"), "{e}");
    let e = format!(
        "{:#}",
        roughness::generate(&d(), 0.0, -5.0, &[0.0], 1).unwrap_err()
    );
    assert!(e.contains("length"), "{e}");
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Scenario {
    roughness: RoughnessConfig,
}

#[test]
fn embeds_as_a_toml_table_with_defaults() {
    let s: Scenario = toml::from_str(
        "[roughness]\nclass = \"C\"\nsmoothing_m = 0.24\ncoherence_wavenumber = \"cyclic\"\n",
    )
    .unwrap();
    assert_eq!(s.roughness.class, "C");
    assert_eq!(s.roughness.smoothing_m, Some(0.24));
    assert_eq!(s.roughness.dx, 0.05);
    assert_eq!(s.roughness.coherence_rho, 4.0);
    // cyclic: Ω = n.
    assert!((s.roughness.coherence(0.1, 2.0) - (-0.8f64).exp()).abs() < 1e-15);
    let e = toml::from_str::<Scenario>("[roughness]\nclas = \"C\"\n")
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("clas"), "{e}");
    let e = toml::from_str::<Scenario>("[roughness]\nspectrum = \"mira\"\n")
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("iso8608") && e.contains("dodds-robson"), "{e}");
}

/// The profile type is the shared one.
#[test]
fn returns_the_shared_road_profile() {
    let p: RoadProfile = roughness::generate(&cfg_b(), 10.0, 50.0, &[0.5], 9).unwrap();
    assert_eq!(p.y, vec![0.5]);
    assert!((p.x0 - 10.0).abs() < 1e-12);
}

//! Statistical acceptance tests of the wind-field generator.
//!
//! Records of 600 s at 10 Hz are 6000 samples, exactly one period of the synthesis (asserted),
//! so the DFT of a record returns its Fourier coefficients without leakage and every estimate is
//! unbiased; the tolerances below are set from the sampling error each test quantifies.

mod common;

use std::sync::OnceLock;

use common::spectral::{band_interval, bands, bin_power, forward, seed_offset, simpson_log};
use rustfft::num_complex::Complex64;
use wvb::field::wind::{
    self, USpectrumKind, WSpectrumKind, WindConfig, WindLinePlan, WindPointsPlan,
};
use wvb::field::Amplitudes;

const U: f64 = 20.0;
const Z: f64 = 50.0;
const Z0: f64 = 0.01;

/// Kaimal, written out independently of the library: n S/u*² = 200 f/(1 + 50 f)^(5/3).
fn kaimal(n: f64, us: f64, z: f64, u: f64) -> f64 {
    let f = n * z / u;
    us * us * 200.0 * f / (1.0 + 50.0 * f).powf(5.0 / 3.0) / n
}

/// Panofsky–McCormick: n S/u*² = 6 f/(1 + 4 f)².
fn panofsky(n: f64, us: f64, z: f64, u: f64) -> f64 {
    let f = n * z / u;
    us * us * 6.0 * f / (1.0 + 4.0 * f).powi(2) / n
}

fn u_star() -> f64 {
    0.4 * U / (Z / Z0).ln()
}

fn cfg() -> WindConfig {
    WindConfig {
        mean_speed_mps: U,
        reference_height_m: Z,
        z0_m: Some(Z0),
        dt_s: 0.1,
        duration_s: 600.0,
        ..Default::default()
    }
}

/// Per-bin ensemble sums of records that are one period long.
struct Ensemble {
    r: usize,
    n: usize,
    k_lo: usize,
    k_hi: usize,
    df: f64,
    f_min: f64,
    f_max: f64,
    /// Σ_r bin power per point, for u and for w: `pu[j][m]`.
    pu: Vec<Vec<f64>>,
    pw: Vec<Vec<f64>>,
    /// Σ_r Re(X_p X̄_q)·2/N² for the requested pairs.
    cu: Vec<Vec<f64>>,
    cw: Vec<Vec<f64>>,
    /// Σ_r mean square per point.
    msu: Vec<f64>,
    msw: Vec<f64>,
}

fn accumulate(
    e: &mut Ensemble,
    n_pts: usize,
    pairs: &[(usize, usize)],
    u: &[f64],
    w: &[f64],
    n_t: usize,
) {
    let n = e.n;
    assert_eq!(n_t, n);
    let fft = forward(n);
    let nb = e.k_hi - e.k_lo + 1;
    let zero = Complex64::new(0.0, 0.0);
    // Band coefficients of every point: xu[j·nb + m], from one complex FFT of u + i·w.
    let mut xu = vec![zero; n_pts * nb];
    let mut xw = vec![zero; n_pts * nb];
    let mut buf = vec![zero; n];
    for j in 0..n_pts {
        let (uj, wj) = (&u[j * n..(j + 1) * n], &w[j * n..(j + 1) * n]);
        e.msu[j] += uj.iter().map(|v| v * v).sum::<f64>() / n as f64;
        e.msw[j] += wj.iter().map(|v| v * v).sum::<f64>() / n as f64;
        for ((b, &a), &c) in buf.iter_mut().zip(uj).zip(wj) {
            *b = Complex64::new(a, c);
        }
        fft.process(&mut buf);
        for m in 0..nb {
            let k = e.k_lo + m;
            let (zk, zn) = (buf[k], buf[n - k].conj());
            let (a, b) = (0.5 * (zk + zn), Complex64::new(0.0, -0.5) * (zk - zn));
            e.pu[j][m] += bin_power(a, n);
            e.pw[j][m] += bin_power(b, n);
            xu[j * nb + m] = a;
            xw[j * nb + m] = b;
        }
    }
    let s = 2.0 / (n as f64 * n as f64);
    for (c, &(p, q)) in pairs.iter().enumerate() {
        for m in 0..nb {
            e.cu[c][m] += s * (xu[p * nb + m] * xu[q * nb + m].conj()).re;
            e.cw[c][m] += s * (xw[p * nb + m] * xw[q * nb + m].conj()).re;
        }
    }
}

fn new_ensemble(g: &wvb::field::synth::Grid, n_t: usize, n_pts: usize, n_pairs: usize) -> Ensemble {
    assert_eq!(g.n_fft, n_t, "the test needs records of exactly one period");
    let nb = g.k_hi - g.k_lo + 1;
    Ensemble {
        r: 0,
        n: n_t,
        k_lo: g.k_lo,
        k_hi: g.k_hi,
        df: g.df,
        f_min: g.f_min,
        f_max: g.f_max,
        pu: vec![vec![0.0; nb]; n_pts],
        pw: vec![vec![0.0; nb]; n_pts],
        cu: vec![vec![0.0; nb]; n_pairs],
        cw: vec![vec![0.0; nb]; n_pairs],
        msu: vec![0.0; n_pts],
        msw: vec![0.0; n_pts],
    }
}

/// Deck line: 0, 20, 120 m (pairs 20 m, 100 m, 120 m apart) plus three points ≥ 5 km further
/// on, practically independent of the others even at 1/600 Hz (coherence ≤ exp(−7·5000/(600·20))
/// = 0.05), which multiply the independent records for the single-point statistics.
const LINE: [f64; 6] = [0.0, 20.0, 120.0, 5120.0, 10120.0, 15120.0];
const PAIRS: [(usize, usize); 3] = [(0, 1), (1, 2), (0, 2)];

/// R = 3000 realisations of the line (≈ 3 s).
fn line_ensemble() -> &'static Ensemble {
    static E: OnceLock<Ensemble> = OnceLock::new();
    E.get_or_init(|| {
        let plan = WindLinePlan::new(&cfg(), &LINE, Z).unwrap();
        let mut e = new_ensemble(plan.grid(), 6000, LINE.len(), PAIRS.len());
        for s in 0..3000u64 {
            let f = plan.generate(10_000 + s + seed_offset());
            accumulate(&mut e, LINE.len(), &PAIRS, &f.u, &f.w, f.n_t);
            e.r += 1;
        }
        e
    })
}

/// Checks octave-band PSDs of all points against `target(lo, hi)` (band power); returns the
/// worst relative error.
fn check_psd(e: &Ensemble, p: &[Vec<f64>], target: impl Fn(f64, f64) -> f64, what: &str) -> f64 {
    let mut worst: f64 = 0.0;
    let bs = bands(e.k_lo, e.k_hi, e.df, e.f_min, 2.0);
    assert!(bs.len() >= 11, "1/600–5 Hz spans 11.5 octaves");
    for (first, last) in bs {
        let (lo, hi) = band_interval(first, last, e.k_lo, e.k_hi, e.df, e.f_min, e.f_max);
        let est: f64 = p
            .iter()
            .map(|pj| pj[first - e.k_lo..=last - e.k_lo].iter().sum::<f64>())
            .sum::<f64>()
            / (e.r * p.len()) as f64;
        let ratio = est / target(lo, hi);
        if std::env::var("WVB_FIELD_VERBOSE").is_ok() {
            eprintln!("  {what} band {lo:.5}–{hi:.5} Hz: {ratio:.4}");
        }
        worst = worst.max((ratio - 1.0).abs());
        assert!(
            (ratio - 1.0).abs() < 0.05,
            "{what}: band {lo:.5}–{hi:.5} Hz, PSD ratio {ratio:.4}"
        );
    }
    worst
}

/// PSD of u (Kaimal) and w (Panofsky–McCormick) within ±5 % per octave band, 1/600–5 Hz.
///
/// Sampling error: the first octave holds one bin (f = 1/600 Hz), whose power per record is the
/// target times an Exp(1) variable (relative std 1). Pooling the six points (≈ 4.1 independent
/// at that frequency: the three deck points are nearly fully coherent, the far ones independent)
/// over R = 3000 realisations gives ≈ 12 300 independent values, std 0.9 %: ±5 % is > 5σ. Every
/// higher octave holds at least twice as many bins and less coherence between points.
#[test]
fn psd_per_octave_band_matches_kaimal_and_panofsky_mccormick() {
    let e = line_ensemble();
    let us = u_star();
    let wu = check_psd(
        e,
        &e.pu,
        |a, b| simpson_log(|n| kaimal(n, us, Z, U), a, b, 400),
        "u",
    );
    let ww = check_psd(
        e,
        &e.pw,
        |a, b| simpson_log(|n| panofsky(n, us, Z, U), a, b, 400),
        "w",
    );
    eprintln!(
        "wind PSD worst octave error: u {:.2} %, w {:.2} %",
        wu * 100.0,
        ww * 100.0
    );
}

/// σ_u and σ_w within 2 % of the analytic band-limited values
/// σ_u² = 6u*²[(1 + 50 f₁)^(−2/3) − (1 + 50 f₂)^(−2/3)], σ_w² = 1.5u*²[(1 + 4f₁)⁻¹ − (1 + 4f₂)⁻¹],
/// f = n z/U over [1/600, 5] Hz (a few per cent below 6u*² and 1.5u*²: that is the band).
///
/// Sampling error: σ_u² of one record has ≈ 22 effective bins (flat Kaimal plateau up to
/// ≈ 0.008 Hz, then f^(−5/3)), relative std ≈ 0.21; pooled over ≈ 4 independent points × 3000
/// realisations the std is 0.2 % in σ², 0.1 % in σ: 2 % is > 10σ (σ_w is tighter).
#[test]
fn sigma_u_and_w_match_band_limited_variances() {
    let e = line_ensemble();
    let us = u_star();
    let (f1, f2) = (1.0 / 600.0, 5.0);
    let c = Z / U;
    let vu = 6.0
        * us
        * us
        * ((1.0 + 50.0 * c * f1).powf(-2.0 / 3.0) - (1.0 + 50.0 * c * f2).powf(-2.0 / 3.0));
    let vw = 1.5 * us * us * (1.0 / (1.0 + 4.0 * c * f1) - 1.0 / (1.0 + 4.0 * c * f2));
    // The band carries less than the full variance, as docs/validation.md §2.1 warns.
    assert!(vu < 6.0 * us * us * 0.97 && vw < 1.5 * us * us);
    let (lu, lw) = cfg().band_variances_at(Z);
    assert!((lu / vu - 1.0).abs() < 1e-12 && (lw / vw - 1.0).abs() < 1e-12);
    for j in 0..LINE.len() {
        let su = (e.msu[j] / e.r as f64 / vu).sqrt();
        let sw = (e.msw[j] / e.r as f64 / vw).sqrt();
        eprintln!("wind point {j}: σ_u ratio {su:.4}, σ_w ratio {sw:.4}");
        assert!((su - 1.0).abs() < 0.02, "point {j}: σ_u ratio {su:.4}");
        assert!((sw - 1.0).abs() < 0.02, "point {j}: σ_w ratio {sw:.4}");
    }
}

/// Pooled real-part coherence per octave band minus the power-weighted target; RMS over bands.
fn coherence_rms(
    e: &Ensemble,
    p: &[Vec<f64>],
    cross: &[f64],
    (a, b): (usize, usize),
    target: impl Fn(f64) -> f64,
    weight: impl Fn(f64) -> f64,
) -> f64 {
    let bs = bands(e.k_lo, e.k_hi, e.df, e.f_min, 2.0);
    let mut sq = 0.0;
    for &(first, last) in &bs {
        let (mut xy, mut xx, mut yy, mut tw, mut w) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for k in first..=last {
            let m = k - e.k_lo;
            xy += cross[m];
            xx += p[a][m];
            yy += p[b][m];
            let f = k as f64 * e.df;
            tw += weight(f) * target(f);
            w += weight(f);
        }
        let d = xy / (xx * yy).sqrt() - tw / w;
        sq += d * d;
    }
    (sq / bs.len() as f64).sqrt()
}

/// Davenport coherence exp(−C n Δ/U) at 20 m and 100 m (and 120 m) within 0.03 RMS, for u
/// (C_u = 7) and w (C_w = 6.5).
///
/// Estimator: real part of the pooled cross-spectrum over the pooled auto-spectra per octave
/// band, against the power-weighted mean target (its expectation). Its std is ≈ (1 − r²)/√(2M),
/// M pooled ordinates: ≥ 3000 in every band, so ≤ 0.013 per band and the RMS over 12 bands is
/// ≈ 0.005: 0.03 is a wide margin, while a wrong decay constant (e.g. 7 → 10) gives errors of
/// ≈ 0.1 in the bands where the coherence falls.
#[test]
fn coherence_matches_davenport_at_20_and_100_m() {
    let e = line_ensemble();
    let us = u_star();
    let c = cfg();
    for (pi, &(a, b)) in PAIRS.iter().enumerate() {
        let d = LINE[b] - LINE[a];
        let ru = coherence_rms(
            e,
            &e.pu,
            &e.cu[pi],
            (a, b),
            |f| (-c.coherence_cu * f * d / U).exp(),
            |f| kaimal(f, us, Z, U),
        );
        let rw = coherence_rms(
            e,
            &e.pw,
            &e.cw[pi],
            (a, b),
            |f| (-c.coherence_cw * f * d / U).exp(),
            |f| panofsky(f, us, Z, U),
        );
        // The same estimate against a wrong constant is far off: the test can fail.
        let wrong = coherence_rms(
            e,
            &e.pu,
            &e.cu[pi],
            (a, b),
            |f| (-10.0 * f * d / U).exp(),
            |f| kaimal(f, us, Z, U),
        );
        eprintln!("wind coherence Δ = {d} m: RMS u {ru:.4}, w {rw:.4} (vs C = 10: {wrong:.3})");
        assert!(
            ru < 0.03 && rw < 0.03,
            "Δ = {d} m: RMS u {ru:.4}, w {rw:.4}"
        );
        assert!(
            wrong > 0.04,
            "Δ = {d} m: the estimator cannot tell C = 7 from 10"
        );
    }
}

/// Other spectra (von Kármán u, Lumley–Panofsky w) with the turbulence-intensity input, at a
/// line above the reference height: octave PSD ±5 %, σ ±2 %.
///
/// Four independent points (5 km apart) × R = 2500 = 10 000 records: first-octave std 1 % (5σ
/// margin), σ² std ≈ 0.2 %.
#[test]
fn von_karman_and_lumley_panofsky_with_intensity() {
    let iu: f64 = 0.12;
    let z = 70.0;
    let (lu, alpha) = (150.0, 0.12);
    let c = WindConfig {
        turbulence_intensity_u: Some(iu),
        z0_m: None,
        spectrum_u: USpectrumKind::VonKarman,
        spectrum_w: WSpectrumKind::LumleyPanofsky,
        length_scale_u_m: lu,
        ..cfg()
    };
    let x = [0.0, 5000.0, 10000.0, 15000.0];
    let plan = WindLinePlan::new(&c, &x, z).unwrap();
    let mut e = new_ensemble(plan.grid(), 6000, x.len(), 0);
    for s in 0..2500u64 {
        let f = plan.generate(500_000 + s + seed_offset());
        assert!((f.mean - U * (z / Z).powf(alpha)).abs() < 1e-12);
        accumulate(&mut e, x.len(), &[], &f.u, &f.w, f.n_t);
        e.r += 1;
    }
    // u* from I_u (σ_u² = 6u*² at the reference height), constant with height.
    let us = iu * U / 6f64.sqrt();
    let um = U * (z / Z).powf(alpha);
    let vk = |n: f64| {
        let fl = n * lu / um;
        6.0 * us * us * 4.0 * fl / (1.0 + 70.8 * fl * fl).powf(5.0 / 6.0) / n
    };
    let lp = |n: f64| {
        let f = n * z / um;
        us * us * 3.36 * f / (1.0 + 10.0 * f.powf(5.0 / 3.0)) / n
    };
    let wu = check_psd(
        &e,
        &e.pu,
        |a, b| simpson_log(vk, a, b, 400),
        "u (von Kármán)",
    );
    let ww = check_psd(
        &e,
        &e.pw,
        |a, b| simpson_log(lp, a, b, 400),
        "w (Lumley–Panofsky)",
    );
    let (vu, vw) = (
        simpson_log(vk, 1.0 / 600.0, 5.0, 400),
        simpson_log(lp, 1.0 / 600.0, 5.0, 400),
    );
    let su = (e.msu.iter().sum::<f64>() / (e.r * x.len()) as f64 / vu).sqrt();
    let sw = (e.msw.iter().sum::<f64>() / (e.r * x.len()) as f64 / vw).sqrt();
    eprintln!(
        "wind vK/LP: worst octave error u {:.2} %, w {:.2} %; σ ratios {su:.4}, {sw:.4}",
        wu * 100.0,
        ww * 100.0
    );
    assert!((su - 1.0).abs() < 0.02 && (sw - 1.0).abs() < 0.02);
}

/// On a line, the general Cholesky path and the AR(1) closed form draw the same numbers and give
/// the same field to round-off (the AR(1) recursion *is* the Cholesky factor of the Markov
/// coherence matrix), on irregular spacing.
#[test]
fn cholesky_and_closed_form_agree_on_a_line() {
    let c = WindConfig {
        duration_s: 300.0,
        dt_s: 0.05,
        ..cfg()
    };
    let x: Vec<f64> = (0..40)
        .map(|i| i as f64 * 12.5 + if i % 3 == 0 { 3.1 } else { 0.0 })
        .collect();
    let line = wind::generate_line(&c, &x, Z, 7).unwrap();
    let pts: Vec<[f64; 3]> = x.iter().map(|&xi| [xi, 0.0, Z]).collect();
    let chol = wind::generate_points(&c, &pts, 7).unwrap();
    assert_eq!(line.u.len(), chol.u.len());
    let scale = (line.u.iter().map(|v| v * v).sum::<f64>() / line.u.len() as f64).sqrt();
    let du = line
        .u
        .iter()
        .zip(&chol.u)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let dw = line
        .w
        .iter()
        .zip(&chol.w)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "wind AR(1) vs Cholesky: max |Δu| = {du:.2e}, |Δw| = {dw:.2e} m/s (σ_u = {scale:.3})"
    );
    assert!(du < 1e-9 * scale && dw < 1e-9 * scale, "{du:e} {dw:e}");
    assert!(chol.mean.iter().all(|&m| (m - U).abs() < 1e-12));
}

/// The general path on a deck + tower layout (points at different heights): σ per point against
/// its own band variance (power-law mean speed, u* constant), and coherence between a deck point
/// and the tower points against exp(−C n Δ/Ū), Ū the mean of the two means.
///
/// R = 1500: σ² std ≈ 0.21/√1500 = 0.55 % (0.3 % in σ; 2 % is > 6σ); coherence M ≥ 1500 per
/// band, std ≤ 0.02 per band, RMS ≈ 0.007 (< 0.03).
#[test]
fn cholesky_path_statistics_on_a_tower() {
    let c = cfg();
    let pts = [
        [0.0, 0.0, 50.0],
        [0.0, 0.0, 100.0],
        [0.0, 0.0, 180.0],
        [60.0, 0.0, 50.0],
    ];
    let pairs = [(0, 1), (1, 2), (0, 3)];
    let plan = WindPointsPlan::new(&c, &pts).unwrap();
    let mut e = new_ensemble(plan.grid(), 6000, pts.len(), pairs.len());
    let mut means = Vec::new();
    for s in 0..1500u64 {
        let f = plan.generate(900_000 + s + seed_offset()).unwrap();
        means = f.mean.clone();
        accumulate(&mut e, pts.len(), &pairs, &f.u, &f.w, f.n_t);
        e.r += 1;
    }
    let us = u_star();
    for (j, p) in pts.iter().enumerate() {
        let um = U * (p[2] / Z).powf(0.12);
        assert!((means[j] - um).abs() < 1e-12);
        let vu = simpson_log(|n| kaimal(n, us, p[2], um), 1.0 / 600.0, 5.0, 400);
        let vw = simpson_log(|n| panofsky(n, us, p[2], um), 1.0 / 600.0, 5.0, 400);
        let su = (e.msu[j] / e.r as f64 / vu).sqrt();
        let sw = (e.msw[j] / e.r as f64 / vw).sqrt();
        eprintln!(
            "wind Cholesky point {j} (z = {}): σ ratios u {su:.4}, w {sw:.4}",
            p[2]
        );
        assert!(
            (su - 1.0).abs() < 0.02 && (sw - 1.0).abs() < 0.02,
            "point {j}: {su} {sw}"
        );
    }
    for (pi, &(a, b)) in pairs.iter().enumerate() {
        let d = ((pts[a][0] - pts[b][0]).powi(2) + (pts[a][2] - pts[b][2]).powi(2)).sqrt();
        let ubar = 0.5 * (means[a] + means[b]);
        let za = pts[a][2];
        let ru = coherence_rms(
            &e,
            &e.pu,
            &e.cu[pi],
            (a, b),
            |f| (-c.coherence_cu * f * d / ubar).exp(),
            |f| kaimal(f, us, za, means[a]),
        );
        let rw = coherence_rms(
            &e,
            &e.pw,
            &e.cw[pi],
            (a, b),
            |f| (-c.coherence_cw * f * d / ubar).exp(),
            |f| panofsky(f, us, za, means[a]),
        );
        eprintln!("wind Cholesky coherence {a}-{b} (Δ = {d} m): RMS u {ru:.4}, w {rw:.4}");
        assert!(ru < 0.03 && rw < 0.03, "{a}-{b}: {ru} {rw}");
    }
}

/// Random-phase coefficients: the first point's record carries exactly the band variance.
#[test]
fn random_phase_records_have_exact_variance() {
    let c = WindConfig {
        amplitudes: Amplitudes::RandomPhase,
        ..cfg()
    };
    let f = wind::generate_line(&c, &[0.0, 50.0], Z, 3).unwrap();
    let (vu, vw) = c.band_variances_at(Z);
    let n = f.n_t as f64;
    let mu = f.u_series(0).iter().map(|v| v * v).sum::<f64>() / n;
    let mw = f.w_series(0).iter().map(|v| v * v).sum::<f64>() / n;
    assert!((mu / vu - 1.0).abs() < 1e-9 && (mw / vw - 1.0).abs() < 1e-9);
    // The second point mixes two phases: its variance is random.
    let m2 = f.u_series(1).iter().map(|v| v * v).sum::<f64>() / n;
    assert!((m2 / vu - 1.0).abs() > 1e-6);
}

#[test]
fn deterministic_interpolation_and_layout() {
    let c = cfg();
    let x = [0.0, 10.0, 30.0];
    let a = wind::generate_line(&c, &x, Z, 11).unwrap();
    let b = wind::generate_line(&c, &x, Z, 11).unwrap();
    let d = wind::generate_line(&c, &x, Z, 12).unwrap();
    assert_eq!(a, b);
    assert_ne!(a.u, d.u);
    let pooled = |t| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .unwrap()
            .install(|| wind::generate_line(&c, &x, Z, 11).unwrap())
    };
    assert_eq!(pooled(1), a);
    assert_eq!(pooled(2), a);
    assert_eq!((a.n_t, a.u.len(), a.w.len()), (6000, 18000, 18000));
    // Point-major layout and interpolation.
    let (u, w) = a.at(10.0, 12.3);
    assert!((u - a.u[6000 + 123]).abs() < 1e-12 && (w - a.w[6000 + 123]).abs() < 1e-12);
    let (u, _) = a.at(20.0, 12.35);
    let i = 123;
    let expect = 0.25 * (a.u[6000 + i] + a.u[6000 + i + 1] + a.u[12000 + i] + a.u[12000 + i + 1]);
    assert!((u - expect).abs() < 1e-12);
    // A campaign sample's roughness and wind come from different seeds (the one seeding rule).
    use wvb::shared::seed::{derive, ROUGHNESS, WIND};
    assert_ne!(derive(7, ROUGHNESS, 3), derive(7, WIND, 3));
}

#[test]
fn bad_parameters_give_clear_errors() {
    let msg = |c: WindConfig| {
        format!(
            "{:#}",
            wind::generate_line(&c, &[0.0, 10.0], Z, 1).unwrap_err()
        )
    };
    let e = msg(WindConfig {
        dt_s: 0.2,
        f_max_hz: Some(5.0),
        ..cfg()
    });
    assert!(
        e.contains("Nyquist") && e.contains("`dt_s`") && e.contains("0.1"),
        "{e}"
    );
    let e = msg(WindConfig {
        dt_s: -0.1,
        ..cfg()
    });
    assert!(e.contains("`dt_s`"), "{e}");
    let e = msg(WindConfig {
        turbulence_intensity_u: Some(0.1),
        ..cfg()
    });
    assert!(
        e.contains("`z0_m`") && e.contains("`turbulence_intensity_u`"),
        "{e}"
    );
    let e = msg(WindConfig {
        z0_m: Some(80.0),
        ..cfg()
    });
    assert!(e.contains("below `reference_height_m`"), "{e}");
    let e = format!(
        "{:#}",
        wind::generate_line(&cfg(), &[0.0, -10.0], Z, 1).unwrap_err()
    );
    assert!(e.contains("strictly increasing"), "{e}");
    let e = format!(
        "{:#}",
        wind::generate_line(&cfg(), &[0.0], -5.0, 1).unwrap_err()
    );
    assert!(e.contains("height"), "{e}");
    let e = format!(
        "{:#}",
        wind::generate_points(&cfg(), &[[0.0, 0.0, 50.0], [0.0, 0.0, 50.0]], 1).unwrap_err()
    );
    assert!(e.contains("coincide"), "{e}");
    #[derive(serde::Deserialize, Debug)]
    #[serde(deny_unknown_fields)]
    struct Scenario {
        #[allow(dead_code)]
        wind: WindConfig,
    }
    let e = toml::from_str::<Scenario>("[wind]\nspectrum_u = \"harris\"\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("kaimal") && e.contains("von-karman"), "{e}");
    let e = toml::from_str::<Scenario>("[wind]\nmean_speed = 30\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("mean_speed"), "{e}");
    let ok: Scenario =
        toml::from_str("[wind]\nmean_speed_mps = 30.0\nspectrum_w = \"lumley-panofsky\"\n")
            .unwrap();
    assert_eq!(ok.wind.spectrum_w, WSpectrumKind::LumleyPanofsky);
    assert_eq!(ok.wind.profile_exponent, 0.12);
}

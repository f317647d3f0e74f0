//! Spectral-estimation helpers shared by the field tests (independent of the generators: they
//! only use the FFT and the published formulas).
#![allow(dead_code)]

use std::cell::RefCell;
use std::sync::Arc;

use rustfft::num_complex::Complex64;
use rustfft::{Fft, FftPlanner};

thread_local! {
    /// One planner per test thread: it caches the plans, so repeated transforms are not replanned.
    static PLANNER: RefCell<FftPlanner<f64>> = RefCell::new(FftPlanner::new());
}

/// The (cached) forward FFT of length n.
pub fn forward(n: usize) -> Arc<dyn Fft<f64>> {
    PLANNER.with(|p| p.borrow_mut().plan_fft_forward(n))
}

/// Forward DFT `X_k = Σ_m x_m e^{−i2πkm/N}` of a real record.
pub fn dft(x: &[f64]) -> Vec<Complex64> {
    let mut buf: Vec<Complex64> = x.iter().map(|&v| Complex64::new(v, 0.0)).collect();
    forward(x.len()).process(&mut buf);
    buf
}

/// DFTs of two real records of the same length with one complex FFT.
pub fn dft2(a: &[f64], b: &[f64]) -> (Vec<Complex64>, Vec<Complex64>) {
    let n = a.len();
    let mut buf: Vec<Complex64> = a
        .iter()
        .zip(b)
        .map(|(&x, &y)| Complex64::new(x, y))
        .collect();
    FftPlanner::<f64>::new()
        .plan_fft_forward(n)
        .process(&mut buf);
    let mut xa = vec![Complex64::new(0.0, 0.0); n];
    let mut xb = vec![Complex64::new(0.0, 0.0); n];
    for k in 0..n {
        let zk = buf[k];
        let zn = buf[(n - k) % n].conj();
        xa[k] = 0.5 * (zk + zn);
        xb[k] = Complex64::new(0.0, -0.5) * (zk - zn);
    }
    (xa, xb)
}

/// One-sided power of bin k of an N-point record that is one period of the process:
/// a component `Re(a e^{i2πkm/N})` has DFT `N a/2` at k, so its power `|a|²/2 = 2|X_k|²/N²`.
pub fn bin_power(x: Complex64, n: usize) -> f64 {
    2.0 * x.norm_sqr() / (n as f64 * n as f64)
}

/// Frequency bands as ranges of bins `[first, last]` (inclusive) of the band bins
/// `k_lo..=k_hi`: bin k belongs to band b when `f_min·r^b ≤ k·df < f_min·r^(b+1)`, `r` the band
/// ratio (2 for octaves, 2^(1/3) for third-octaves). The last (partial) band ends at k_hi.
pub fn bands(k_lo: usize, k_hi: usize, df: f64, f_min: f64, ratio: f64) -> Vec<(usize, usize)> {
    let mut out: Vec<(usize, usize)> = Vec::new();
    let mut cur: Option<(usize, usize, i64)> = None;
    for k in k_lo..=k_hi {
        let f = k as f64 * df;
        let b = ((f / f_min).ln() / ratio.ln() + 1e-9).floor() as i64;
        match cur {
            Some((first, _, cb)) if cb == b => cur = Some((first, k, b)),
            Some((first, last, _)) => {
                out.push((first, last));
                cur = Some((k, k, b));
            }
            None => cur = Some((k, k, b)),
        }
    }
    if let Some((first, last, _)) = cur {
        out.push((first, last));
    }
    out
}

/// The frequency interval covered by the cells of bins `first..=last` of a synthesis whose cells
/// partition `[f_min, f_max]` (cell k = [(k−½)df, (k+½)df] clipped to the band; the top bin
/// reaches f_max).
pub fn band_interval(
    first: usize,
    last: usize,
    k_lo: usize,
    k_hi: usize,
    df: f64,
    f_min: f64,
    f_max: f64,
) -> (f64, f64) {
    let lo = if first == k_lo {
        f_min
    } else {
        (first as f64 - 0.5) * df
    };
    let hi = if last == k_hi {
        f_max
    } else {
        (last as f64 + 0.5) * df
    };
    (lo, hi)
}

/// Simpson integration of a smooth function on log-spaced panels (independent of the library's
/// quadrature): `2·m` intervals per decade.
pub fn simpson_log(f: impl Fn(f64) -> f64, a: f64, b: f64, per_decade: usize) -> f64 {
    let decades = (b / a).log10();
    let m = ((decades * per_decade as f64).ceil() as usize).max(1) * 2;
    // Substitution n = a·e^s, dn = n ds.
    let (s0, s1) = (0.0, (b / a).ln());
    let h = (s1 - s0) / m as f64;
    let g = |s: f64| {
        let n = a * s.exp();
        f(n) * n
    };
    let mut sum = g(s0) + g(s1);
    for i in 1..m {
        sum += g(s0 + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    sum * h / 3.0
}

/// Offset added to the tests' fixed seeds, from `WVB_FIELD_SEED` (default 0): lets a reviewer
/// re-run the statistical tests on other seeds (`WVB_FIELD_SEED=12345 cargo test --release`).
pub fn seed_offset() -> u64 {
    std::env::var("WVB_FIELD_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0)
}

/// Normalised correlation of the slope (first difference) of a profile with itself shifted by
/// each lag, over the overlap: ≈ N(0, 1/overlap) for a non-repeating profile (the slope of a
/// w = 2 profile is close to white), ≈ 1 at the period of a repeating one.
pub fn max_lagged_slope_correlation(z: &[f64], min_lag: usize, min_overlap: usize) -> (f64, usize) {
    let d: Vec<f64> = z.windows(2).map(|w| w[1] - w[0]).collect();
    let n = d.len();
    let m = (2 * n).next_power_of_two();
    let mut buf: Vec<rustfft::num_complex::Complex64> = d
        .iter()
        .map(|&v| rustfft::num_complex::Complex64::new(v, 0.0))
        .chain(std::iter::repeat(rustfft::num_complex::Complex64::new(
            0.0, 0.0,
        )))
        .take(m)
        .collect();
    let mut planner = rustfft::FftPlanner::<f64>::new();
    planner.plan_fft_forward(m).process(&mut buf);
    for c in buf.iter_mut() {
        *c = rustfft::num_complex::Complex64::new(c.norm_sqr(), 0.0);
    }
    planner.plan_fft_inverse(m).process(&mut buf);
    // Prefix sums of d² for the overlap normalisation.
    let mut pre = vec![0.0; n + 1];
    for i in 0..n {
        pre[i + 1] = pre[i] + d[i] * d[i];
    }
    let mut best = (0.0f64, 0);
    for lag in min_lag..=n - min_overlap {
        let num = buf[lag].re / m as f64;
        let den = (pre[n - lag] * (pre[n] - pre[lag])).sqrt();
        let r = num / den;
        if r.abs() > best.0.abs() {
            best = (r, lag);
        }
    }
    best
}

//! Spectral-representation machinery shared by the roughness and wind generators: the discrete
//! frequency grid, the random Fourier coefficients and the FFT synthesis.
//!
//! A real stationary process sampled at step `h` is synthesised as one period of
//!
//! ```text
//! x_m = Σ_{k=k_lo}^{k_hi} Re( a_k · exp(i 2π k m / N) ),   E|a_k|² = 2 P_k,
//! ```
//!
//! where `N` is the FFT length (the period is `N·h`, never shorter than the requested record, so
//! nothing repeats inside it), `Δf = 1/(N h)` and `P_k = ∫_{cell k} S(f) df` is the target
//! variance of bin `k`. The cells partition the band `[f_min, f_max]` exactly: cell `k` is
//! `[(k − ½)Δf, (k + ½)Δf]` clipped to the band, and the top bin also takes the sliver up to
//! `f_max` when `f_max` is the Nyquist frequency. Hence `Σ P_k = ∫_{f_min}^{f_max} S df`: the
//! synthesised variance is the band-limited variance, exactly.
//!
//! Two real records come out of one complex FFT: bin `k` receives `(a + i b)/2` and bin `N − k`
//! receives `(ā + i b̄)/2`; then `Re` of the inverse transform is the record with coefficients
//! `a` and `Im` the one with `b`.

use std::sync::Arc;

use anyhow::{bail, Result};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rustfft::num_complex::Complex64;
use rustfft::{Fft, FftPlanner};
use serde::{Deserialize, Serialize};

/// How the random Fourier coefficients are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Amplitudes {
    /// Circular complex Gaussian coefficients (Rayleigh amplitude, uniform phase): the record is
    /// exactly a stationary Gaussian process with the target spectrum, and the sample-to-sample
    /// scatter of its variance is that of real turbulence/roughness. Default.
    #[default]
    Gaussian,
    /// Classical Shinozuka random-phase coefficients `e^{iφ}` with deterministic amplitude: every
    /// record of an independent component has exactly the target band variance; Gaussian only
    /// in the many-frequency limit.
    RandomPhase,
}

/// The discrete frequency grid of one synthesis.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// FFT length (= period in samples).
    pub n_fft: usize,
    /// Sample step (s or m).
    pub step: f64,
    /// Bin spacing Δf = 1/(n_fft·step) (Hz or cycle/m).
    pub df: f64,
    /// Band edges (Hz or cycle/m).
    pub f_min: f64,
    pub f_max: f64,
    /// First and last bin carrying power (inclusive).
    pub k_lo: usize,
    pub k_hi: usize,
}

/// The smallest integer ≥ n of the form 2^a·3^b·5^c (fast FFT sizes).
pub fn smooth_ceil(n: usize) -> usize {
    let n = n.max(1);
    let mut best = usize::MAX;
    let mut p2 = 1usize;
    while p2 < best {
        let mut p3 = p2;
        while p3 < best {
            let mut p5 = p3;
            while p5 < n {
                p5 *= 5;
            }
            best = best.min(p5);
            if p3 >= n {
                break;
            }
            p3 *= 3;
        }
        if p2 >= n {
            break;
        }
        p2 *= 2;
    }
    best
}

impl Grid {
    /// A grid covering at least `n_out` samples at `step`, with `Δf ≤ f_min / bins_below_fmin`
    /// so the lowest part of the band is resolved.
    pub fn new(
        n_out: usize,
        step: f64,
        f_min: f64,
        f_max: f64,
        bins_below_fmin: f64,
    ) -> Result<Grid> {
        let need = (bins_below_fmin / (f_min * step) - 1e-9).ceil();
        if !need.is_finite() || need > 1e9 || n_out > 1_000_000_000 {
            bail!(
                "the synthesis would need more than 1e9 samples (record of {n_out} samples, \
                 f_min = {f_min}, step = {step}); raise the lower band edge or the step"
            );
        }
        Self::of_period(
            smooth_ceil(n_out.max(need as usize).max(4)),
            step,
            f_min,
            f_max,
        )
    }

    /// The grid of one synthesis period of exactly `n_fft` samples at `step`, carrying the band
    /// `[f_min, f_max]`. Where the band reaches below the grid's resolution (f_min < 1.5 Δf),
    /// the lowest bin (Δf) carries the power of `[f_min, 1.5 Δf]`: the band's variance is kept
    /// whatever the period (a run's record, `WindLinePlan::periodic`).
    pub fn of_period(n_fft: usize, step: f64, f_min: f64, f_max: f64) -> Result<Grid> {
        let df = 1.0 / (n_fft as f64 * step);
        let k_lo = ((f_min / df + 0.5).floor() as usize).max(1);
        let k_hi = ((f_max / df + 0.5).floor() as usize).min((n_fft - 1) / 2);
        if k_hi < k_lo {
            bail!("the band [{f_min}, {f_max}] contains no frequency of the grid");
        }
        Ok(Grid {
            n_fft,
            step,
            df,
            f_min,
            f_max,
            k_lo,
            k_hi,
        })
    }

    /// Number of bins carrying power.
    pub fn n_bins(&self) -> usize {
        self.k_hi - self.k_lo + 1
    }

    /// Frequency of bin k (Hz or cycle/m).
    pub fn freq(&self, k: usize) -> f64 {
        k as f64 * self.df
    }

    /// The cell of bin k clipped to the band; the cells partition `[f_min, f_max]`.
    pub fn cell(&self, k: usize) -> (f64, f64) {
        let lo = if k == self.k_lo {
            self.f_min
        } else {
            (k as f64 - 0.5) * self.df
        };
        let hi = if k == self.k_hi {
            self.f_max
        } else {
            (k as f64 + 0.5) * self.df
        };
        (lo, hi)
    }

    /// `sqrt(2 P_k)` for every bin, `P_k` the band power of the cell.
    pub fn amplitudes(&self, band_power: impl Fn(f64, f64) -> f64) -> Vec<f64> {
        (self.k_lo..=self.k_hi)
            .map(|k| {
                let (a, b) = self.cell(k);
                (2.0 * band_power(a, b).max(0.0)).sqrt()
            })
            .collect()
    }
}

/// A planned inverse FFT with its scratch space.
pub struct Synth {
    fft: Arc<dyn Fft<f64>>,
    n: usize,
}

impl std::fmt::Debug for Synth {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Synth(n = {})", self.n)
    }
}

impl Clone for Synth {
    fn clone(&self) -> Self {
        Self {
            fft: Arc::clone(&self.fft),
            n: self.n,
        }
    }
}

impl Synth {
    pub fn new(n: usize) -> Self {
        let fft = FftPlanner::<f64>::new().plan_fft_inverse(n);
        Self { fft, n }
    }

    pub fn scratch_len(&self) -> usize {
        self.fft.get_inplace_scratch_len()
    }

    /// Writes the pair of records with coefficients `a` (→ `Re`) and `b` (→ `Im`) on bins
    /// `k_lo..=k_hi` into `buf` (length n), using `scratch`.
    pub fn pair(
        &self,
        k_lo: usize,
        a: &[Complex64],
        b: Option<&[Complex64]>,
        buf: &mut [Complex64],
        scratch: &mut [Complex64],
    ) {
        buf.fill(Complex64::new(0.0, 0.0));
        let i = Complex64::new(0.0, 1.0);
        for (m, &am) in a.iter().enumerate() {
            let k = k_lo + m;
            let bm = b.map_or(Complex64::new(0.0, 0.0), |b| b[m]);
            buf[k] = 0.5 * (am + i * bm);
            buf[self.n - k] = 0.5 * (am.conj() + i * bm.conj());
        }
        self.fft.process_with_scratch(buf, scratch);
    }
}

/// Fills `out` with independent coefficients of unit mean power, `E|ξ|² = 1`.
#[inline]
pub fn draw(rng: &mut ChaCha8Rng, kind: Amplitudes, out: &mut [Complex64]) {
    match kind {
        Amplitudes::Gaussian => complex_gaussians(rng, out),
        Amplitudes::RandomPhase => out.iter_mut().for_each(|z| {
            let phi = uniform01(rng) * std::f64::consts::TAU;
            *z = Complex64::new(phi.cos(), phi.sin());
        }),
    }
}

/// Uniform on [0, 1) with 53 random bits.
#[inline]
fn uniform01(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Circular complex Gaussian with `E|ξ|² = 1` (Marsaglia's polar method: `(a, b)` uniform in the
/// unit disc, `s = a² + b²`, then `(a, b)·sqrt(−ln s / s)` are two independent N(0, ½)).
#[inline]
pub fn complex_gaussian(rng: &mut ChaCha8Rng) -> Complex64 {
    polar_scale(disc_point(rng))
}

/// The first half of [`complex_gaussian`]: `(a, b)` uniform in the open unit disc (nonzero),
/// by rejection from the square.
#[inline]
pub fn disc_point(rng: &mut ChaCha8Rng) -> Complex64 {
    const SCALE: f64 = 1.0 / (1u64 << 31) as f64;
    loop {
        let r = rng.next_u64();
        let a = (r >> 32) as u32 as f64 * SCALE - 1.0;
        let b = (r as u32) as f64 * SCALE - 1.0;
        let s = a * a + b * b;
        if s < 1.0 && s > 0.0 {
            return Complex64::new(a, b);
        }
    }
}

/// The second half of [`complex_gaussian`]: `(a, b)·sqrt(−ln s / s)`. Kept apart so that a
/// batch draws all its disc points first (the rejection loop) and then scales them in a loop of
/// independent iterations, which the CPU overlaps (the same numbers as one call per value).
#[inline]
pub fn polar_scale(z: Complex64) -> Complex64 {
    polar_factor(z, minus_ln_norm(z))
}

/// −ln s, s = a² + b² of a disc point z = (a, b).
#[inline]
fn minus_ln_norm(z: Complex64) -> f64 {
    -(z.re * z.re + z.im * z.im).ln()
}

/// (a, b)·sqrt(l / s) with l = −ln s.
#[inline(always)]
fn polar_factor(z: Complex64, l: f64) -> Complex64 {
    let (a, b) = (z.re, z.im);
    let f = (l / (a * a + b * b)).sqrt();
    Complex64::new(a * f, b * f)
}

/// [`polar_scale`] of every disc point in `z`, `ln` (as long) scratch: the logarithms in one
/// loop (library calls), then the divisions and square roots in a loop that vectorises. The
/// same operations on the same values: the same numbers.
pub fn polar_scale_all(z: &mut [Complex64], ln: &mut [f64]) {
    let ln = &mut ln[..z.len()];
    for (l, z) in ln.iter_mut().zip(z.iter()) {
        *l = minus_ln_norm(*z);
    }
    for (z, &l) in z.iter_mut().zip(ln.iter()) {
        *z = polar_factor(*z, l);
    }
}

/// Fills `out` with [`complex_gaussian`] values in order, drawing all disc points first.
#[inline]
pub fn complex_gaussians(rng: &mut ChaCha8Rng, out: &mut [Complex64]) {
    out.iter_mut().for_each(|z| *z = disc_point(rng));
    out.iter_mut().for_each(|z| *z = polar_scale(*z));
}

/// Applies the AR(1) recursion of an exponential (Markov) coherence across a sorted line of
/// points, in place: `Z_j = ρ Z_{j−1} + sqrt(1 − ρ²) ξ_j`, bin by bin. `prev` is `Z_{j−1}`,
/// `cur` holds `ξ_j` on entry and `Z_j` on exit.
#[inline]
pub fn ar1_step(prev: &[Complex64], cur: &mut [Complex64], rho: impl Fn(usize) -> f64) {
    for (m, (c, &p)) in cur.iter_mut().zip(prev).enumerate() {
        let r = rho(m);
        let s = (1.0 - r * r).max(0.0).sqrt();
        *c = r * p + s * *c;
    }
}

/// In-place Cholesky factorisation of a symmetric positive-definite matrix stored as packed lower
/// triangle by rows (`a[i(i+1)/2 + j]`, j ≤ i). Returns the row of the first non-positive pivot.
pub fn cholesky_packed(a: &mut [f64], n: usize) -> std::result::Result<(), usize> {
    for i in 0..n {
        let ri = i * (i + 1) / 2;
        for j in 0..=i {
            let rj = j * (j + 1) / 2;
            let mut s = a[ri + j];
            for m in 0..j {
                s -= a[ri + m] * a[rj + m];
            }
            if j == i {
                if s <= 0.0 || !s.is_finite() {
                    return Err(i);
                }
                a[ri + i] = s.sqrt();
            } else {
                a[ri + j] = s / a[rj + j];
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn smooth_sizes() {
        assert_eq!(smooth_ceil(6000), 6000);
        assert_eq!(smooth_ceil(40001), 40500);
        assert_eq!(smooth_ceil(7), 8);
        assert_eq!(smooth_ceil(1), 1);
        assert_eq!(smooth_ceil(50000), 50000);
        for n in 1..2000 {
            let s = smooth_ceil(n);
            let mut m = s;
            for p in [2, 3, 5] {
                while m % p == 0 {
                    m /= p;
                }
            }
            assert!(s >= n && m == 1);
        }
    }

    #[test]
    fn cells_partition_the_band() {
        let g = Grid::new(6000, 0.1, 1.0 / 600.0, 5.0, 1.0).unwrap();
        assert_eq!((g.n_fft, g.k_lo, g.k_hi), (6000, 1, 2999));
        let mut edge = g.f_min;
        for k in g.k_lo..=g.k_hi {
            let (a, b) = g.cell(k);
            assert!((a - edge).abs() < 1e-12 && b > a);
            edge = b;
        }
        assert!((edge - g.f_max).abs() < 1e-12);
    }

    #[test]
    fn gaussian_moments() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let n = 200_000;
        let (mut p, mut re2, mut re4, mut reim) = (0.0, 0.0, 0.0, 0.0);
        for _ in 0..n {
            let z = complex_gaussian(&mut rng);
            p += z.norm_sqr();
            re2 += z.re * z.re;
            re4 += z.re.powi(4);
            reim += z.re * z.im;
        }
        let nf = n as f64;
        // E|ξ|² = 1, E Re² = ½, E Re⁴ = 3/4 (Gaussian kurtosis 3), E Re·Im = 0; the standard
        // errors are below 0.003 with 2e5 draws.
        assert!((p / nf - 1.0).abs() < 0.01);
        assert!((re2 / nf - 0.5).abs() < 0.005);
        assert!((re4 / nf - 0.75).abs() < 0.015);
        assert!((reim / nf).abs() < 0.005);
    }

    #[test]
    fn cholesky_of_markov_matrix_is_the_ar1_factor() {
        let x = [0.0f64, 1.0, 2.5, 6.0];
        let n = x.len();
        let c = 0.3;
        let mut a = vec![0.0; n * (n + 1) / 2];
        for i in 0..n {
            for j in 0..=i {
                a[i * (i + 1) / 2 + j] = (-c * (x[i] - x[j])).exp();
            }
        }
        cholesky_packed(&mut a, n).unwrap();
        // AR(1): L[i][j] = Π_{m=j+1..i} ρ_m · sqrt(1 − ρ_j²) (ρ_0 ≡ 0).
        for i in 0..n {
            for j in 0..=i {
                let rho_j = if j == 0 {
                    0.0
                } else {
                    (-c * (x[j] - x[j - 1])).exp()
                };
                let expect = (-c * (x[i] - x[j])).exp() * (1.0 - rho_j * rho_j).sqrt();
                assert!((a[i * (i + 1) / 2 + j] - expect).abs() < 1e-13);
            }
        }
    }
}

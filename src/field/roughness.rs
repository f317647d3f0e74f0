//! Road roughness on parallel wheel paths.
//!
//! Physics (docs/validation.md §2.2, `docs/fields.md`):
//! - Along each path the elevation is a zero-mean stationary Gaussian process with the one-sided
//!   displacement PSD `S(n)` (m³ = m² per cycle/m, n in cycle/m) of ISO 8608
//!   (`G_d(n) = G_d(n₀)(n/n₀)^(−2)`, n₀ = 0.1 cycle/m) or Dodds–Robson
//!   (`S(n) = A (n/n₀')^(−w₁ or −w₂)`, n₀' = 1/(2π) cycle/m), restricted to the band
//!   `[n_min, n_max]`.
//! - Two paths `t` apart laterally have the coherence (seed 000 eq. 31, after Bogsjö 2008)
//!   `r(Ω) = exp(−ρ_r · t · Ω)`, Ω the **angular** wavenumber 2πn (rad/m) by default
//!   (`coherence_wavenumber = "cyclic"` uses n in cycle/m instead). `r` is the (real) coherence
//!   function: the cross-spectrum is `r·S`. This exponential coherence is Markov across sorted
//!   paths, so the exact joint field is the AR(1) recursion
//!   `Z₁ = ξ₁, Z_j = r_j Z_{j−1} + sqrt(1 − r_j²) ξ_j` (the closed-form Cholesky factor).
//! - The profile is one stretch of a period `N·dx` at least as long as the generated length
//!   (approach + deck): nothing repeats along the deck.
//! - Optional tyre-footprint smoothing: a centred moving average of `m = 2h + 1` samples, the odd
//!   count closest to `smoothing_m/dx`, whose transfer function
//!   `|sin(π n m dx)/(m sin(π n dx))|²` multiplies the PSD.

use anyhow::{bail, Context, Result};
use rustfft::num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::shared::error::{positive, toml_key, KeyError, Names};

use super::profile::RoadProfile;
use super::spectrum::{iso8608_gd_n0, RoadSpectrum};
use super::synth::{ar1_step, draw, Amplitudes, Grid, Synth};

/// Low-wavenumber resolution: the FFT period is long enough for at least this many bins below
/// `n_min`, so the spectrum and the coherence are resolved at the low end of the band.
const BINS_BELOW_NMIN: f64 = 16.0;

/// Which roughness PSD.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RoadSpectrumKind {
    /// ISO 8608, from `class` or `gd_n0`.
    #[default]
    Iso8608,
    /// Dodds & Robson, from `a`, `w1`, `w2`.
    DoddsRobson,
}

/// The wavenumber Ω in the lateral coherence `exp(−ρ_r t Ω)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CoherenceWavenumber {
    /// Ω = 2πn in rad/m (ISO 8608's Ω). Default.
    #[default]
    Angular,
    /// Ω = n in cycle/m.
    Cyclic,
}

/// The `[roughness]` table of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RoughnessConfig {
    /// `"iso8608"` (default) or `"dodds-robson"`.
    pub spectrum: RoadSpectrumKind,
    /// ISO 8608 class A–H (geometric-mean G_d(n₀) of the class); default "B". Ignored when
    /// `gd_n0` is given.
    pub class: String,
    /// ISO 8608 G_d(n₀) at n₀ = 0.1 cycle/m, m³ (m² per cycle/m); overrides `class`.
    pub gd_n0: Option<f64>,
    /// Dodds–Robson roughness coefficient A at n₀' = 1/(2π) cycle/m, m³/cycle (required when
    /// `spectrum = "dodds-robson"`; the Sutong study used 16e-6 "good", 64e-6 "average").
    pub a: Option<f64>,
    /// Dodds–Robson exponent below n₀' (–); default 2.
    pub w1: f64,
    /// Dodds–Robson exponent above n₀' (–); default 2.
    pub w2: f64,
    /// Lower band edge, cycle/m; default 0.014 (seed 004: 0.5 Hz at 35 m/s).
    pub n_min: f64,
    /// Upper band edge, cycle/m; default the Nyquist wavenumber 1/(2·dx). Must not exceed it.
    pub n_max: Option<f64>,
    /// Sample spacing along X, m; default 0.05.
    pub dx: f64,
    /// ρ_r of the lateral coherence exp(−ρ_r t Ω) (–); default 4.0 (measured 3.1–5.5).
    pub coherence_rho: f64,
    /// Unit of Ω in the coherence: `"angular"` (rad/m, default) or `"cyclic"` (cycle/m).
    pub coherence_wavenumber: CoherenceWavenumber,
    /// Tyre-footprint length of the moving-average smoothing, m (e.g. 0.24); none by default.
    pub smoothing_m: Option<f64>,
    /// Run-in length generated before the deck start, m; default 100.
    pub approach_m: f64,
    /// `"gaussian"` (default) or `"random-phase"` Fourier coefficients.
    pub amplitudes: Amplitudes,
}

impl Default for RoughnessConfig {
    fn default() -> Self {
        Self {
            spectrum: RoadSpectrumKind::Iso8608,
            class: "B".to_string(),
            gd_n0: None,
            a: None,
            w1: 2.0,
            w2: 2.0,
            n_min: 0.014,
            n_max: None,
            dx: 0.05,
            coherence_rho: 4.0,
            coherence_wavenumber: CoherenceWavenumber::Angular,
            smoothing_m: None,
            approach_m: 100.0,
            amplitudes: Amplitudes::Gaussian,
        }
    }
}

impl RoughnessConfig {
    /// Checks every key with scenario key names; the message names the key and the fix.
    pub fn validate(&self) -> Result<(), KeyError> {
        self.validate_named(&toml_key)
    }

    /// Checks every key; messages name keys with `name` (scenario keys or command-line flags).
    pub fn validate_named(&self, name: Names) -> Result<(), KeyError> {
        positive(name, "dx", self.dx, "sample spacing along the deck, m")?;
        positive(name, "n_min", self.n_min, "lower band edge, cycle/m")?;
        let nyq = 0.5 / self.dx;
        if let Some(n_max) = self.n_max {
            positive(name, "n_max", n_max, "upper band edge, cycle/m")?;
            if n_max > nyq * (1.0 + 1e-9) {
                return Err(KeyError::new("n_max", format!(
                    "{n_n_max} = {n_max} cycle/m is above the Nyquist wavenumber 1/(2·{n_dx}) = {nyq} \
                     cycle/m; lower {n_n_max} or set {n_dx} ≤ {} m",
                    0.5 / n_max, n_dx = name("dx"), n_n_max = name("n_max"))));
            }
        }
        if BINS_BELOW_NMIN / (self.n_min * self.dx) > 1e8 {
            return Err(KeyError::new("n_min", format!(
                "{n_n_min} = {} cycle/m is too low for {n_dx} = {} m: resolving it needs a period of \
                 {:.1e} samples; raise {n_n_min} (wavelengths above 1/n_min do not excite vehicles)",
                self.n_min,
                self.dx,
                BINS_BELOW_NMIN / (self.n_min * self.dx), n_dx = name("dx"), n_n_min = name("n_min"))));
        }
        let n_max = self.n_max();
        if n_max <= self.n_min {
            return Err(KeyError::new("n_min", format!(
                "the band is empty: {n_n_min} = {} cycle/m must be below {n_n_max} = {n_max} cycle/m \
                 (default n_max is 1/(2·dx))",
                self.n_min, n_n_max = name("n_max"), n_n_min = name("n_min"))));
        }
        if !(self.coherence_rho.is_finite() && self.coherence_rho >= 0.0) {
            return Err(KeyError::new(
                "coherence_rho",
                format!(
                "{n_coherence_rho} = {} must be ≥ 0 (measured roads: 3.1–5.5; 0 = identical paths)",
                self.coherence_rho, n_coherence_rho = name("coherence_rho")),
            ));
        }
        if !(self.approach_m.is_finite() && self.approach_m >= 0.0) {
            return Err(KeyError::new(
                "approach_m",
                format!(
                    "{n_approach_m} = {} must be ≥ 0 (run-in length before the deck, m)",
                    self.approach_m,
                    n_approach_m = name("approach_m")
                ),
            ));
        }
        if let Some(b) = self.smoothing_m {
            if !(b.is_finite() && b >= 0.0) {
                return Err(KeyError::new("smoothing_m", format!(
                    "{n_smoothing_m} = {b} must be ≥ 0 (tyre-footprint length, m; typical 0.24)", n_smoothing_m = name("smoothing_m")
                )));
            }
        }
        match self.spectrum {
            RoadSpectrumKind::Iso8608 => match self.gd_n0 {
                Some(g) => positive(name, "gd_n0", g, "ISO 8608 G_d(0.1 cycle/m), m³")?,
                None => {
                    if iso8608_gd_n0(&self.class).is_none() {
                        return Err(KeyError::new("class", format!(
                            "{n_class} = \"{}\" is not an ISO 8608 class; use one of A, B, C, D, E, \
                             F, G, H, or give {n_gd_n0} (m³)",
                            self.class, n_class = name("class"), n_gd_n0 = name("gd_n0"))));
                    }
                }
            },
            RoadSpectrumKind::DoddsRobson => {
                let a = self.a.ok_or_else(|| {
                    KeyError::new("a", format!("{n_a} is required when {n_spectrum} = \"dodds-robson\" (roughness coefficient A, \
                     m³/cycle, e.g. 16e-6 for a good principal road)", n_a = name("a"), n_spectrum = name("spectrum")))
                })?;
                positive(name, "a", a, "Dodds–Robson coefficient A, m³/cycle")?;
                for (k, w) in [("w1", self.w1), ("w2", self.w2)] {
                    if !(w.is_finite() && w > 0.0 && w < 10.0) {
                        return Err(KeyError::new(
                            k,
                            format!(
                                "{} = {w} must be a waviness exponent in (0, 10) (typically 1.5–3)",
                                name(k)
                            ),
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// Refuses a profile of `paths` paths over `length` m (plus the approach) too large to hold
    /// (2e8 samples).
    pub fn check_paths(&self, name: Names, length: f64, paths: usize) -> Result<(), KeyError> {
        let total = self.approach_m + length;
        let n_out = (total / self.dx - 1e-9).ceil() + 1.0;
        if n_out * paths as f64 > 2e8 {
            return Err(KeyError::new(
                "dx",
                format!(
                    "roughness: {paths} paths × {n_out} samples ({total} m at {} = {} m) is too many; \
                     increase {} or use fewer paths",
                    name("dx"),
                    self.dx,
                    name("dx")
                ),
            ));
        }
        Ok(())
    }

    /// Upper band edge (cycle/m): `n_max` or the Nyquist wavenumber 1/(2·dx).
    pub fn n_max(&self) -> f64 {
        self.n_max.unwrap_or(0.5 / self.dx)
    }

    /// The displacement PSD (validate first).
    pub fn road_spectrum(&self) -> Result<RoadSpectrum> {
        self.validate()?;
        Ok(match self.spectrum {
            RoadSpectrumKind::Iso8608 => RoadSpectrum::iso8608(
                self.gd_n0
                    .or_else(|| iso8608_gd_n0(&self.class))
                    .context("ISO 8608 class")?,
            ),
            RoadSpectrumKind::DoddsRobson => {
                RoadSpectrum::dodds_robson(self.a.context("Dodds-Robson A")?, self.w1, self.w2)
            }
        })
    }

    /// Band-limited variance σ_z² = ∫_{n_min}^{n_max} S(n) dn of the unsmoothed profile, m².
    pub fn band_variance(&self) -> Result<f64> {
        Ok(self.road_spectrum()?.band_power(self.n_min, self.n_max()))
    }

    /// Lateral coherence r at wavenumber n (cycle/m) between paths `t` m apart.
    pub fn coherence(&self, n: f64, t: f64) -> f64 {
        let omega = match self.coherence_wavenumber {
            CoherenceWavenumber::Angular => std::f64::consts::TAU * n,
            CoherenceWavenumber::Cyclic => n,
        };
        (-self.coherence_rho * t.abs() * omega).exp()
    }
}

/// Everything that does not depend on the seed, built once per (config, deck, paths) and reused
/// for every Monte Carlo sample.
#[derive(Debug, Clone)]
pub struct RoughnessPlan {
    x0: f64,
    dx: f64,
    n_out: usize,
    half_window: usize,
    y: Vec<f64>,
    grid: Grid,
    /// sqrt(2 P_k) per bin.
    amp: Vec<f64>,
    /// Lateral coherence per gap (paths j−1, j) and bin: `rho[(j − 1)·n_bins + m]`.
    rho: Vec<f64>,
    amplitudes: Amplitudes,
    synth: Synth,
}

impl RoughnessPlan {
    /// Plans the profile over `[x_start − approach_m, x_start + length]` on the paths `paths_y`
    /// (m, strictly increasing).
    pub fn new(
        cfg: &RoughnessConfig,
        x_start: f64,
        length: f64,
        paths_y: &[f64],
    ) -> Result<RoughnessPlan> {
        cfg.validate()
            .map_err(|e| anyhow::anyhow!("invalid [roughness]: {e}"))?;
        let spectrum = cfg.road_spectrum()?;
        if !x_start.is_finite() {
            bail!("roughness: x_start = {x_start} must be finite (m)");
        }
        if !(length.is_finite() && length > 0.0) {
            bail!("roughness: length = {length} must be positive (deck length, m)");
        }
        if paths_y.is_empty() {
            bail!("roughness: give at least one wheel path (lateral positions y, m)");
        }
        if paths_y.iter().any(|y| !y.is_finite()) || paths_y.windows(2).any(|w| w[1] <= w[0]) {
            bail!(
                "roughness: wheel-path positions {paths_y:?} must be finite and strictly \
                 increasing (y lateral, m, positive to the left)"
            );
        }
        let dx = cfg.dx;
        let total = cfg.approach_m + length;
        let n_out = (total / dx - 1e-9).ceil() as usize + 1;
        let half_window = match cfg.smoothing_m {
            // The odd window of 2h + 1 samples closest to b/dx samples.
            Some(b) => ((b / dx - 1.0) / 2.0).round().max(0.0) as usize,
            None => 0,
        };
        cfg.check_paths(&toml_key, length, paths_y.len())?;
        let grid = Grid::new(
            n_out + 2 * half_window,
            dx,
            cfg.n_min,
            cfg.n_max(),
            BINS_BELOW_NMIN,
        )
        .context("roughness band")?;
        let amp = grid.amplitudes(|a, b| spectrum.band_power(a, b));
        let nb = grid.n_bins();
        let mut rho = Vec::with_capacity(nb * paths_y.len().saturating_sub(1));
        for w in paths_y.windows(2) {
            let t = w[1] - w[0];
            rho.extend((grid.k_lo..=grid.k_hi).map(|k| cfg.coherence(grid.freq(k), t)));
        }
        let synth = Synth::new(grid.n_fft);
        Ok(RoughnessPlan {
            x0: x_start - cfg.approach_m,
            dx,
            n_out,
            half_window,
            y: paths_y.to_vec(),
            grid,
            amp,
            rho,
            amplitudes: cfg.amplitudes,
            synth,
        })
    }

    /// Period of the synthesis (m): ≥ the generated length, so the profile never repeats.
    pub fn period_m(&self) -> f64 {
        self.grid.n_fft as f64 * self.dx
    }

    /// Samples per path.
    pub fn n_samples(&self) -> usize {
        self.n_out
    }

    /// The frequency grid (bins, cells) of the synthesis.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// One realisation for `seed` (deterministic, single-threaded).
    pub fn generate(&self, seed: u64) -> RoadProfile {
        let mut rng = crate::shared::seed::rng(seed);
        let nb = self.grid.n_bins();
        let n = self.grid.n_fft;
        let k = self.y.len();
        let zero = Complex64::new(0.0, 0.0);
        let mut prev = vec![zero; nb];
        let mut cur = vec![zero; nb];
        let mut row_a = vec![zero; nb];
        let mut row_b = vec![zero; nb];
        let mut buf = vec![zero; n];
        let mut scratch = vec![zero; self.synth.scratch_len()];
        let mut raw = vec![0.0; self.n_out + 2 * self.half_window];
        let mut z = Vec::with_capacity(k);
        for j in 0..k {
            draw(&mut rng, self.amplitudes, &mut cur);
            if j > 0 {
                let r = &self.rho[(j - 1) * nb..j * nb];
                ar1_step(&prev, &mut cur, |m| r[m]);
            }
            std::mem::swap(&mut prev, &mut cur);
            // `prev` holds Z_j. Paths go to the FFT in pairs: even j → Re, odd j → Im.
            let row = if j % 2 == 0 { &mut row_a } else { &mut row_b };
            for ((c, &zj), &a) in row.iter_mut().zip(&prev).zip(&self.amp) {
                *c = a * zj;
            }
            if j % 2 == 0 && j + 1 < k {
                continue;
            }
            let second = (j % 2 == 1).then_some(&row_b[..]);
            self.synth
                .pair(self.grid.k_lo, &row_a, second, &mut buf, &mut scratch);
            for (r, c) in raw.iter_mut().zip(&buf) {
                *r = c.re;
            }
            z.push(self.smooth(&raw));
            if j % 2 == 1 {
                for (r, c) in raw.iter_mut().zip(&buf) {
                    *r = c.im;
                }
                z.push(self.smooth(&raw));
            }
        }
        RoadProfile {
            x0: self.x0,
            dx: self.dx,
            y: self.y.clone(),
            z,
        }
    }

    /// Centred moving average of `2h + 1` samples (h = `half_window`), or a copy when h = 0.
    fn smooth(&self, raw: &[f64]) -> Vec<f64> {
        let h = self.half_window;
        if h == 0 {
            return raw[..self.n_out].to_vec();
        }
        let m = 2 * h + 1;
        let inv = 1.0 / m as f64;
        let mut out = Vec::with_capacity(self.n_out);
        let mut s: f64 = raw[..m].iter().sum();
        out.push(s * inv);
        for i in 1..self.n_out {
            s += raw[i + m - 1] - raw[i - 1];
            out.push(s * inv);
        }
        out
    }
}

/// Generates the roughness of one sample over `[x_start − cfg.approach_m, x_start + length]` on
/// the wheel paths `paths_y` (m, strictly increasing), deterministic in `seed`.
///
/// For many samples on the same deck build a [`RoughnessPlan`] once and call
/// [`RoughnessPlan::generate`]; this function does both.
pub fn generate(
    cfg: &RoughnessConfig,
    x_start: f64,
    length: f64,
    paths_y: &[f64],
    seed: u64,
) -> Result<RoadProfile> {
    Ok(RoughnessPlan::new(cfg, x_start, length, paths_y)?.generate(seed))
}

/// Default wheel paths: two per lane, at ±`track/2` about each lane centre (m), sorted.
pub fn wheel_paths(lane_centres: &[f64], track: f64) -> Vec<f64> {
    let mut y: Vec<f64> = lane_centres
        .iter()
        .flat_map(|&c| [c - 0.5 * track, c + 0.5 * track])
        .collect();
    y.sort_by(f64::total_cmp);
    y.dedup();
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_toml_round_trips() {
        let c = RoughnessConfig::default();
        c.validate().unwrap();
        let s = toml::to_string(&c).unwrap();
        let back: RoughnessConfig = toml::from_str(&s).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn smoothing_is_a_centred_moving_average() {
        let cfg = RoughnessConfig {
            smoothing_m: Some(0.3),
            dx: 0.1,
            approach_m: 0.0,
            ..Default::default()
        };
        let plan = RoughnessPlan::new(&cfg, 0.0, 1.0, &[0.0]).unwrap();
        assert_eq!(plan.half_window, 1);
        let raw: Vec<f64> = (0..plan.n_out + 2).map(|i| (i * i) as f64).collect();
        let out = plan.smooth(&raw);
        assert_eq!(out.len(), plan.n_out);
        for (i, v) in out.iter().enumerate() {
            let e: f64 = (i..i + 3).map(|j| (j * j) as f64).sum::<f64>() / 3.0;
            assert!((v - e).abs() < 1e-9);
        }
    }
}

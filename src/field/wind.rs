//! Turbulent wind: along-wind `u` and vertical `w` fluctuations at the deck points (or any set of
//! 3-D points), by the spectral representation method with FFT synthesis.
//!
//! Physics (docs/validation.md §2.1, `docs/fields.md`):
//! - Mean speed: power law `U(z) = U_ref (z/z_ref)^α` (seed 002 eq. 9, α = 0.12), `U_ref` at the
//!   reference (deck) height `z_ref`.
//! - Friction velocity `u* = κ U_ref / ln(z_ref/z₀)` (κ = 0.4), or from a given along-wind
//!   turbulence intensity `u* = I_u U_ref / sqrt(6)`; constant with height (surface layer).
//! - One-sided spectra per Hz: Kaimal or von Kármán for `u`; Panofsky–McCormick,
//!   Lumley–Panofsky or von Kármán for `w` (von Kármán variances σ_u² = 6u*², σ_w² = 1.5u*²).
//! - Davenport coherence between points `Δ` apart: `exp(−C n Δ / Ū)`, Ū the mean of the two mean
//!   speeds, with separate constants `C_u`, `C_w`; `u` and `w` are mutually independent.
//! - The field carries the variance of the band `[f_min, f_max]` (default `[1/T, 1/(2Δt)]`)
//!   exactly; it is one period `N·Δt ≥ T` of the synthesis, so nothing repeats within `T`.
//!
//! Two algorithms: for points on a line at one height the Davenport coherence is Markov along the
//! sorted points and the Cholesky factor is the AR(1) recursion (Cao, Xiang & Zhou 2000),
//! O(N) per frequency ([`WindLinePlan`]); for arbitrary points a Cholesky factorisation of the
//! coherence matrix per frequency, O(N³) ([`WindPointsPlan`]). Both draw the same random numbers
//! in the same order, so on a line they give the same field to round-off.

use anyhow::{bail, Result};
use rand_chacha::ChaCha8Rng;
use rustfft::num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::shared::error::{positive, toml_key, KeyError, Names};

use super::spectrum::{variance_ratio, TurbulenceModel, TurbulenceSpectrum, KARMAN};
use super::synth::{cholesky_packed, disc_point, polar_scale_all, Amplitudes, Grid, Synth};

/// Along-wind spectrum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum USpectrumKind {
    /// Kaimal (Simiu–Scanlan form). Default.
    #[default]
    Kaimal,
    /// von Kármán with length scale `length_scale_u_m`.
    VonKarman,
}

/// Vertical spectrum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WSpectrumKind {
    /// Panofsky–McCormick. Default.
    #[default]
    PanofskyMcCormick,
    /// Lumley–Panofsky.
    LumleyPanofsky,
    /// von Kármán with length scale `length_scale_w_m`.
    VonKarman,
}

/// The `[wind]` table of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WindConfig {
    /// Mean wind speed U_ref at the reference height, m/s; default 20.
    pub mean_speed_mps: f64,
    /// Reference height z_ref (deck height) where `mean_speed_mps` applies, m; default 50.
    pub reference_height_m: f64,
    /// Aerodynamic roughness length z₀, m (u* = κU_ref/ln(z_ref/z₀)); default 0.01 when
    /// `turbulence_intensity_u` is not given. Give one or the other.
    pub z0_m: Option<f64>,
    /// Along-wind turbulence intensity I_u at z_ref (–), alternative to `z0_m`
    /// (u* = I_u U_ref/√6).
    pub turbulence_intensity_u: Option<f64>,
    /// Vertical turbulence intensity I_w at z_ref (–), optional: scales the w spectrum so that
    /// its variance over all frequencies is (I_w U_ref)² (σ_w/u* of the chosen model kept as
    /// its shape). Without it σ_w follows from u*: I_u/2 for Panofsky–McCormick.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub turbulence_intensity_w: Option<f64>,
    /// `"kaimal"` (default) or `"von-karman"`.
    pub spectrum_u: USpectrumKind,
    /// `"panofsky-mccormick"` (default), `"lumley-panofsky"` or `"von-karman"`.
    pub spectrum_w: WSpectrumKind,
    /// von Kármán integral length scale of u, m; default 150.
    pub length_scale_u_m: f64,
    /// von Kármán integral length scale of w, m; default 75 (isotropic ratio ½).
    pub length_scale_w_m: f64,
    /// Davenport decay constant C_u of u (–); default 7 (Sutong study).
    pub coherence_cu: f64,
    /// Davenport decay constant C_w of w (–); default 6.5.
    pub coherence_cw: f64,
    /// Power-law exponent α of the mean profile (–); default 0.12 (seed 002).
    pub profile_exponent: f64,
    /// Lower band edge, Hz; default 1/`duration_s`.
    pub f_min_hz: Option<f64>,
    /// Upper band edge, Hz; default the Nyquist frequency 1/(2·`dt_s`). Must not exceed it.
    pub f_max_hz: Option<f64>,
    /// Time step, s; default 0.1.
    pub dt_s: f64,
    /// Record duration T, s; default 600. The record has round(T/Δt) samples at t = iΔt.
    pub duration_s: f64,
    /// `"gaussian"` (default) or `"random-phase"` Fourier coefficients.
    pub amplitudes: Amplitudes,
}

impl Default for WindConfig {
    fn default() -> Self {
        Self {
            mean_speed_mps: 20.0,
            reference_height_m: 50.0,
            z0_m: None,
            turbulence_intensity_u: None,
            turbulence_intensity_w: None,
            spectrum_u: USpectrumKind::Kaimal,
            spectrum_w: WSpectrumKind::PanofskyMcCormick,
            length_scale_u_m: 150.0,
            length_scale_w_m: 75.0,
            coherence_cu: 7.0,
            coherence_cw: 6.5,
            profile_exponent: 0.12,
            f_min_hz: None,
            f_max_hz: None,
            dt_s: 0.1,
            duration_s: 600.0,
            amplitudes: Amplitudes::Gaussian,
        }
    }
}

/// Largest number of samples per component a field may hold (2e8 ≈ 1.6 GB of f64 each).
const MAX_VALUES: f64 = 2e8;

/// Default roughness length when neither `z0_m` nor `turbulence_intensity_u` is given (m).
pub const DEFAULT_Z0_M: f64 = 0.01;

impl WindConfig {
    /// Checks every key with scenario key names; the message names the key and the fix.
    pub fn validate(&self) -> Result<(), KeyError> {
        self.validate_named(&toml_key)
    }

    /// Checks every key; messages name keys with `name` (scenario keys or command-line flags).
    pub fn validate_named(&self, name: Names) -> Result<(), KeyError> {
        positive(
            name,
            "mean_speed_mps",
            self.mean_speed_mps,
            "mean wind speed, m/s",
        )?;
        positive(
            name,
            "reference_height_m",
            self.reference_height_m,
            "height of the mean speed, m",
        )?;
        match (self.z0_m, self.turbulence_intensity_u) {
            (Some(_), Some(_)) => {
                return Err(KeyError::new(
                    "z0_m",
                    format!(
                    "give either {n_z0_m} or {n_turbulence_intensity_u}, not both (both set u*)",
                    n_turbulence_intensity_u = name("turbulence_intensity_u"),
                    n_z0_m = name("z0_m")
                ),
                ))
            }
            (Some(z0), None) => {
                positive(name, "z0_m", z0, "roughness length, m")?;
                if z0 >= self.reference_height_m {
                    return Err(KeyError::new(
                        "z0_m",
                        format!(
                            "{n_z0_m} = {z0} m must be below {n_reference_height_m} = {} m",
                            self.reference_height_m,
                            n_reference_height_m = name("reference_height_m"),
                            n_z0_m = name("z0_m")
                        ),
                    ));
                }
            }
            (None, Some(iu)) => {
                if !(iu.is_finite() && iu > 0.0 && iu < 1.0) {
                    return Err(KeyError::new(
                        "turbulence_intensity_u",
                        format!(
                            "{n_turbulence_intensity_u} = {iu} must be in (0, 1) (e.g. 0.12)",
                            n_turbulence_intensity_u = name("turbulence_intensity_u")
                        ),
                    ));
                }
            }
            (None, None) => {}
        }
        if let Some(iw) = self.turbulence_intensity_w {
            if !(iw.is_finite() && iw > 0.0 && iw < 1.0) {
                return Err(KeyError::new(
                    "turbulence_intensity_w",
                    format!(
                        "{n} = {iw} must be in (0, 1) (e.g. 0.06), or left out to take σ_w from u*",
                        n = name("turbulence_intensity_w")
                    ),
                ));
            }
        }
        positive(
            name,
            "length_scale_u_m",
            self.length_scale_u_m,
            "von Kármán L_u, m",
        )?;
        positive(
            name,
            "length_scale_w_m",
            self.length_scale_w_m,
            "von Kármán L_w, m",
        )?;
        positive(
            name,
            "coherence_cu",
            self.coherence_cu,
            "Davenport C_u, typically 7–16",
        )?;
        positive(
            name,
            "coherence_cw",
            self.coherence_cw,
            "Davenport C_w, typically 6.5–8",
        )?;
        if !(self.profile_exponent.is_finite()
            && self.profile_exponent >= 0.0
            && self.profile_exponent < 1.0)
        {
            return Err(KeyError::new(
                "profile_exponent",
                format!(
                    "{n_profile_exponent} = {} must be in [0, 1) (0.12 over water/open country)",
                    self.profile_exponent,
                    n_profile_exponent = name("profile_exponent")
                ),
            ));
        }
        positive(name, "dt_s", self.dt_s, "time step, s")?;
        positive(name, "duration_s", self.duration_s, "record length, s")?;
        if self.duration_s < 4.0 * self.dt_s {
            return Err(KeyError::new(
                "duration_s",
                format!(
                    "{n_duration_s} = {} s must cover at least 4 steps of {n_dt_s} = {} s",
                    self.duration_s,
                    self.dt_s,
                    n_dt_s = name("dt_s"),
                    n_duration_s = name("duration_s")
                ),
            ));
        }
        if self.duration_s / self.dt_s > 1e8 {
            return Err(KeyError::new("duration_s", format!(
                "{n_duration_s}/{n_dt_s} = {:.3e} samples per point is too many; increase {n_dt_s}",
                self.duration_s / self.dt_s, n_dt_s = name("dt_s"), n_duration_s = name("duration_s"))));
        }
        let nyq = 0.5 / self.dt_s;
        if let Some(f) = self.f_max_hz {
            positive(name, "f_max_hz", f, "upper band edge, Hz")?;
            if f > nyq * (1.0 + 1e-9) {
                return Err(KeyError::new(
                    "dt_s",
                    format!(
                    "{n_dt_s} = {} s is above the Nyquist limit of the band: {n_f_max_hz} = {f} Hz \
                     needs {n_dt_s} ≤ {} s (or lower {n_f_max_hz} to ≤ {nyq} Hz)",
                    self.dt_s,
                    0.5 / f, n_dt_s = name("dt_s"), n_f_max_hz = name("f_max_hz")),
                ));
            }
        }
        if let Some(f) = self.f_min_hz {
            positive(name, "f_min_hz", f, "lower band edge, Hz")?;
            if 1.0 / (f * self.dt_s) > 1e8 {
                return Err(KeyError::new("f_min_hz", format!(
                    "{n_f_min_hz} = {f} Hz is too low for {n_dt_s} = {} s: its period would need \
                     {:.1e} samples; raise {n_f_min_hz} (default 1/{n_duration_s})",
                    self.dt_s,
                    1.0 / (f * self.dt_s), n_dt_s = name("dt_s"), n_duration_s = name("duration_s"), n_f_min_hz = name("f_min_hz"))));
            }
        }
        let (f_min, f_max) = self.band();
        if f_min >= f_max {
            return Err(KeyError::new("f_min_hz", format!(
                "the band is empty: {n_f_min_hz} = {f_min} Hz must be below {n_f_max_hz} = {f_max} Hz", n_f_max_hz = name("f_max_hz"), n_f_min_hz = name("f_min_hz")
            )));
        }
        Ok(())
    }

    /// Refuses a field of `points` points too large to hold (more than [`MAX_VALUES`] samples per
    /// component).
    pub fn check_points(&self, name: Names, points: usize) -> Result<(), KeyError> {
        let n_t = self.n_t();
        let v = points as f64 * n_t as f64;
        if v > MAX_VALUES {
            return Err(KeyError::new(
                "duration_s",
                format!(
                    "wind: {points} points × {n_t} steps = {v:.2e} values per component ({:.1} GB for u \
                     and w) is too large; use fewer points, a shorter {} or a larger {}",
                    v * 16.0 / 1e9,
                    name("duration_s"),
                    name("dt_s")
                ),
            ));
        }
        Ok(())
    }

    /// The band `[f_min, f_max]` in Hz (defaults 1/T and 1/(2Δt)).
    pub fn band(&self) -> (f64, f64) {
        (
            self.f_min_hz.unwrap_or(1.0 / self.duration_s),
            self.f_max_hz.unwrap_or(0.5 / self.dt_s),
        )
    }

    /// Samples per record, round(T/Δt).
    pub fn n_t(&self) -> usize {
        (self.duration_s / self.dt_s).round() as usize
    }

    /// Friction velocity u* (m/s).
    pub fn u_star(&self) -> f64 {
        match self.turbulence_intensity_u {
            Some(iu) => iu * self.mean_speed_mps / 6f64.sqrt(),
            None => {
                let z0 = self.z0_m.unwrap_or(DEFAULT_Z0_M);
                KARMAN * self.mean_speed_mps / (self.reference_height_m / z0).ln()
            }
        }
    }

    /// Mean speed at height z (m/s), power law.
    pub fn mean_at(&self, z: f64) -> f64 {
        self.mean_speed_mps * (z / self.reference_height_m).powf(self.profile_exponent)
    }

    fn spectrum(&self, model: TurbulenceModel, z: f64, length: f64) -> TurbulenceSpectrum {
        let us = self.u_star();
        TurbulenceSpectrum {
            model,
            u_star: us,
            z,
            mean: self.mean_at(z),
            variance: variance_ratio(model) * us * us,
            length,
        }
    }

    /// The u spectrum at height z.
    pub fn spectrum_u_at(&self, z: f64) -> TurbulenceSpectrum {
        let model = match self.spectrum_u {
            USpectrumKind::Kaimal => TurbulenceModel::Kaimal,
            USpectrumKind::VonKarman => TurbulenceModel::VonKarmanU,
        };
        self.spectrum(model, z, self.length_scale_u_m)
    }

    /// The w spectrum at height z; with `turbulence_intensity_w` its u* and variance are those
    /// of σ_w = I_w U_ref (u*_w = σ_w/√(σ²/u*² of the model)).
    pub fn spectrum_w_at(&self, z: f64) -> TurbulenceSpectrum {
        let model = match self.spectrum_w {
            WSpectrumKind::PanofskyMcCormick => TurbulenceModel::PanofskyMcCormick,
            WSpectrumKind::LumleyPanofsky => TurbulenceModel::LumleyPanofsky,
            WSpectrumKind::VonKarman => TurbulenceModel::VonKarmanW,
        };
        let mut s = self.spectrum(model, z, self.length_scale_w_m);
        if let Some(iw) = self.turbulence_intensity_w {
            let sigma = iw * self.mean_speed_mps;
            s.u_star = sigma / variance_ratio(model).sqrt();
            s.variance = sigma * sigma;
        }
        s
    }

    /// Band-limited variances (σ_u², σ_w²) at height z, (m/s)²: what the field carries.
    pub fn band_variances_at(&self, z: f64) -> (f64, f64) {
        let (a, b) = self.band();
        (
            self.spectrum_u_at(z).band_power(a, b),
            self.spectrum_w_at(z).band_power(a, b),
        )
    }
}

/// u and w on a line of points at one height; time series point-major.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WindField {
    /// Time step (s); sample i is at t = i·dt.
    pub dt: f64,
    /// Samples per point.
    pub n_t: usize,
    /// Height of the line (m).
    pub z: f64,
    /// Mean speed at that height (m/s); u is the fluctuation about it.
    pub mean: f64,
    /// X of the points (m), strictly increasing.
    pub x: Vec<f64>,
    /// Along-wind fluctuation (m/s): `u[j·n_t + i]` at point j, time i·dt.
    pub u: Vec<f64>,
    /// Vertical fluctuation (m/s), same layout.
    pub w: Vec<f64>,
}

impl WindField {
    /// The u series of point j.
    pub fn u_series(&self, j: usize) -> &[f64] {
        &self.u[j * self.n_t..(j + 1) * self.n_t]
    }

    /// The w series of point j.
    pub fn w_series(&self, j: usize) -> &[f64] {
        &self.w[j * self.n_t..(j + 1) * self.n_t]
    }

    /// (u, w) at (x, t), bilinear in x and t; outside the points or the record the end values
    /// hold (t is clamped to [0, (n_t − 1)·dt]).
    pub fn at(&self, x: f64, t: f64) -> (f64, f64) {
        let s = (t / self.dt).clamp(0.0, (self.n_t - 1) as f64);
        let i = (s.floor() as usize).min(self.n_t - 2);
        let ft = s - i as f64;
        let np = self.x.len();
        let (j0, j1, fx) = if np == 1 || x <= self.x[0] {
            (0, 0, 0.0)
        } else if x >= self.x[np - 1] {
            (np - 1, np - 1, 0.0)
        } else {
            let k = self.x.partition_point(|&xk| xk <= x) - 1;
            (k, k + 1, (x - self.x[k]) / (self.x[k + 1] - self.x[k]))
        };
        let lerp = |v: &[f64]| {
            let a = v[j0 * self.n_t + i] + ft * (v[j0 * self.n_t + i + 1] - v[j0 * self.n_t + i]);
            let b = v[j1 * self.n_t + i] + ft * (v[j1 * self.n_t + i + 1] - v[j1 * self.n_t + i]);
            a + fx * (b - a)
        };
        (lerp(&self.u), lerp(&self.w))
    }
}

/// u and w at arbitrary 3-D points; time series point-major as in [`WindField`].
#[derive(Debug, Clone, PartialEq)]
pub struct WindPoints {
    pub dt: f64,
    pub n_t: usize,
    /// (X, Y, Z) of the points (m).
    pub points: Vec<[f64; 3]>,
    /// Mean speed at each point (m/s).
    pub mean: Vec<f64>,
    /// `u[j·n_t + i]` (m/s).
    pub u: Vec<f64>,
    /// `w[j·n_t + i]` (m/s).
    pub w: Vec<f64>,
}

/// Draws the coefficients of one point: for every bin, ξ_u then ξ_w (the order both algorithms
/// share); `ln` (as long as `u`) is scratch.
fn draw_point(
    rng: &mut ChaCha8Rng,
    kind: Amplitudes,
    u: &mut [Complex64],
    w: &mut [Complex64],
    ln: &mut [f64],
) {
    match kind {
        Amplitudes::Gaussian => {
            // the disc points in the draw order (ξ_u, ξ_w per bin), then their scaling
            // (`synth::polar_scale`): the values of one `complex_gaussian` call each
            for (a, b) in u.iter_mut().zip(w.iter_mut()) {
                *a = disc_point(rng);
                *b = disc_point(rng);
            }
            polar_scale_all(u, ln);
            polar_scale_all(w, ln);
        }
        Amplitudes::RandomPhase => {
            use rand::Rng;
            let mut phase = || {
                let v = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
                let p = v * std::f64::consts::TAU;
                Complex64::new(p.cos(), p.sin())
            };
            for (a, b) in u.iter_mut().zip(w.iter_mut()) {
                *a = phase();
                *b = phase();
            }
        }
    }
}

/// Seed-independent precomputation for a line of points at one height (AR(1) algorithm).
#[derive(Debug, Clone)]
pub struct WindLinePlan {
    grid: Grid,
    n_t: usize,
    dt: f64,
    z: f64,
    mean: f64,
    x: Vec<f64>,
    amp_u: Vec<f64>,
    amp_w: Vec<f64>,
    cu: f64,
    cw: f64,
    amplitudes: Amplitudes,
    synth: Synth,
}

impl WindLinePlan {
    /// Plans the field at the points `x` (m, strictly increasing) of a line at height `z` (m).
    pub fn new(cfg: &WindConfig, x: &[f64], z: f64) -> Result<WindLinePlan> {
        Self::build(cfg, x, z, false)
    }

    /// As [`WindLinePlan::new`], the record being exactly one synthesis period of `n_t` samples
    /// (`duration_s`/`dt_s`) that carries the band's variance even where the band reaches below
    /// 1/duration ([`Grid::of_period`]): a run's deck record
    /// ([`crate::aero::buffeting::periodic_record`]).
    pub fn periodic(cfg: &WindConfig, x: &[f64], z: f64) -> Result<WindLinePlan> {
        Self::build(cfg, x, z, true)
    }

    fn build(cfg: &WindConfig, x: &[f64], z: f64, periodic: bool) -> Result<WindLinePlan> {
        cfg.validate()
            .map_err(|e| anyhow::anyhow!("invalid [wind]: {e}"))?;
        if x.is_empty() {
            bail!("wind: give at least one point");
        }
        if x.iter().any(|v| !v.is_finite()) || x.windows(2).any(|w| w[1] <= w[0]) {
            bail!(
                "wind: the points' x must be finite and strictly increasing (m along the deck); \
                 for arbitrary points use WindPointsPlan"
            );
        }
        if !(z.is_finite() && z > 0.0) {
            bail!("wind: the line height z = {z} must be positive (m above the ground/water)");
        }
        let (f_min, f_max) = cfg.band();
        let n_t = cfg.n_t();
        cfg.check_points(&toml_key, x.len())?;
        let grid = if periodic {
            Grid::of_period(n_t, cfg.dt_s, f_min, f_max)?
        } else {
            Grid::new(n_t, cfg.dt_s, f_min, f_max, 1.0)?
        };
        let su = cfg.spectrum_u_at(z);
        let sw = cfg.spectrum_w_at(z);
        Ok(WindLinePlan {
            amp_u: grid.amplitudes(|a, b| su.band_power(a, b)),
            amp_w: grid.amplitudes(|a, b| sw.band_power(a, b)),
            synth: Synth::new(grid.n_fft),
            grid,
            n_t,
            dt: cfg.dt_s,
            z,
            mean: cfg.mean_at(z),
            x: x.to_vec(),
            cu: cfg.coherence_cu,
            cw: cfg.coherence_cw,
            amplitudes: cfg.amplitudes,
        })
    }

    /// The frequency grid of the synthesis.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// One realisation for `seed` (deterministic, single-threaded).
    pub fn generate(&self, seed: u64) -> WindField {
        let mut field = WindField::default();
        self.generate_into(seed, &mut field);
        field
    }

    /// [`WindLinePlan::generate`] into `field`, reusing its buffers (every value is written:
    /// the same record whatever `field` held).
    pub fn generate_into(&self, seed: u64, field: &mut WindField) {
        let mut rng = crate::shared::seed::rng(seed);
        let nb = self.grid.n_bins();
        let (n, n_t, np) = (self.grid.n_fft, self.n_t, self.x.len());
        let zero = Complex64::new(0.0, 0.0);
        let (mut pu, mut pw) = (vec![zero; nb], vec![zero; nb]);
        let (mut cu, mut cw) = (vec![zero; nb], vec![zero; nb]);
        let (mut au, mut aw) = (vec![zero; nb], vec![zero; nb]);
        let mut buf = vec![zero; n];
        let mut scratch = vec![zero; self.synth.scratch_len()];
        let mut ln = vec![0.0; nb];
        let (u, w) = (&mut field.u, &mut field.w);
        for v in [&mut *u, &mut *w] {
            v.truncate(np * n_t);
            v.resize(np * n_t, 0.0);
        }
        let df = self.grid.df;
        for j in 0..np {
            draw_point(&mut rng, self.amplitudes, &mut cu, &mut cw, &mut ln);
            if j > 0 {
                // ρ_k = exp(−C f_k Δx/U) = q^k with q = exp(−C Δf Δx/U).
                let gap = self.x[j] - self.x[j - 1];
                for (c, p, cc) in [(&mut cu, &pu, self.cu), (&mut cw, &pw, self.cw)] {
                    let q = (-cc * df * gap / self.mean).exp();
                    let mut rho = q.powi(self.grid.k_lo as i32);
                    for (zc, &zp) in c.iter_mut().zip(p.iter()) {
                        *zc = rho * zp + (1.0 - rho * rho).max(0.0).sqrt() * *zc;
                        rho *= q;
                    }
                }
            }
            std::mem::swap(&mut pu, &mut cu);
            std::mem::swap(&mut pw, &mut cw);
            for m in 0..nb {
                au[m] = self.amp_u[m] * pu[m];
                aw[m] = self.amp_w[m] * pw[m];
            }
            self.synth
                .pair(self.grid.k_lo, &au, Some(&aw), &mut buf, &mut scratch);
            for (i, c) in buf[..n_t].iter().enumerate() {
                u[j * n_t + i] = c.re;
                w[j * n_t + i] = c.im;
            }
        }
        (field.dt, field.n_t, field.z, field.mean) = (self.dt, n_t, self.z, self.mean);
        field.x.clone_from(&self.x);
    }
}

/// Generates u, w at the points `x` (m, strictly increasing) of a line at height `z` (m) with
/// the AR(1) closed form; deterministic in `seed`.
pub fn generate_line(cfg: &WindConfig, x: &[f64], z: f64, seed: u64) -> Result<WindField> {
    Ok(WindLinePlan::new(cfg, x, z)?.generate(seed))
}

/// Seed-independent precomputation for arbitrary 3-D points (general Cholesky algorithm).
#[derive(Debug, Clone)]
pub struct WindPointsPlan {
    grid: Grid,
    n_t: usize,
    dt: f64,
    points: Vec<[f64; 3]>,
    mean: Vec<f64>,
    /// sqrt(2 P_k) per point and bin: `amp_u[j·n_bins + m]`.
    amp_u: Vec<f64>,
    amp_w: Vec<f64>,
    cu: f64,
    cw: f64,
    amplitudes: Amplitudes,
    synth: Synth,
}

impl WindPointsPlan {
    /// Plans the field at `points` (X, Y, Z in m, Z > 0, pairwise distinct). Coherence decays
    /// with the Euclidean distance: `exp(−C n |p_j − p_l| / Ū_jl)`.
    pub fn new(cfg: &WindConfig, points: &[[f64; 3]]) -> Result<WindPointsPlan> {
        cfg.validate()
            .map_err(|e| anyhow::anyhow!("invalid [wind]: {e}"))?;
        if points.is_empty() {
            bail!("wind: give at least one point");
        }
        for (j, p) in points.iter().enumerate() {
            if p.iter().any(|v| !v.is_finite()) || p[2] <= 0.0 {
                bail!("wind: point {j} = {p:?} must be finite with Z > 0 (m)");
            }
            for (l, q) in points[..j].iter().enumerate() {
                if dist(p, q) < 1e-6 {
                    bail!("wind: points {l} and {j} coincide ({p:?}); remove the duplicate");
                }
            }
        }
        let (f_min, f_max) = cfg.band();
        let n_t = cfg.n_t();
        cfg.check_points(&toml_key, points.len())?;
        let grid = Grid::new(n_t, cfg.dt_s, f_min, f_max, 1.0)?;
        let mut amp_u = Vec::with_capacity(points.len() * grid.n_bins());
        let mut amp_w = Vec::with_capacity(points.len() * grid.n_bins());
        for p in points {
            let (su, sw) = (cfg.spectrum_u_at(p[2]), cfg.spectrum_w_at(p[2]));
            amp_u.extend(grid.amplitudes(|a, b| su.band_power(a, b)));
            amp_w.extend(grid.amplitudes(|a, b| sw.band_power(a, b)));
        }
        Ok(WindPointsPlan {
            synth: Synth::new(grid.n_fft),
            mean: points.iter().map(|p| cfg.mean_at(p[2])).collect(),
            grid,
            n_t,
            dt: cfg.dt_s,
            points: points.to_vec(),
            amp_u,
            amp_w,
            cu: cfg.coherence_cu,
            cw: cfg.coherence_cw,
            amplitudes: cfg.amplitudes,
        })
    }

    /// The frequency grid of the synthesis.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// One realisation for `seed` (deterministic, single-threaded). Cost O(N³) per frequency.
    pub fn generate(&self, seed: u64) -> Result<WindPoints> {
        let mut rng = crate::shared::seed::rng(seed);
        let nb = self.grid.n_bins();
        let (n, n_t, np) = (self.grid.n_fft, self.n_t, self.points.len());
        let zero = Complex64::new(0.0, 0.0);
        let mut xi_u = vec![zero; np * nb];
        let mut xi_w = vec![zero; np * nb];
        let mut ln = vec![0.0; nb];
        for j in 0..np {
            draw_point(
                &mut rng,
                self.amplitudes,
                &mut xi_u[j * nb..(j + 1) * nb],
                &mut xi_w[j * nb..(j + 1) * nb],
                &mut ln,
            );
        }
        // Distances and mean-speed averages, packed lower triangle.
        let npk = np * (np + 1) / 2;
        let mut d_over_u = vec![0.0; npk];
        for i in 0..np {
            for j in 0..=i {
                let ubar = 0.5 * (self.mean[i] + self.mean[j]);
                d_over_u[i * (i + 1) / 2 + j] = dist(&self.points[i], &self.points[j]) / ubar;
            }
        }
        let mut coef_u = vec![zero; np * nb];
        let mut coef_w = vec![zero; np * nb];
        let mut l = vec![0.0; npk];
        for m in 0..nb {
            let k = self.grid.k_lo + m;
            let f = self.grid.freq(k);
            for (c, xi, amp, out) in [
                (self.cu, &xi_u, &self.amp_u, &mut coef_u),
                (self.cw, &xi_w, &self.amp_w, &mut coef_w),
            ] {
                for (lv, &d) in l.iter_mut().zip(&d_over_u) {
                    *lv = (-c * f * d).exp();
                }
                if let Err(i) = cholesky_packed(&mut l, np) {
                    bail!(
                        "wind: the coherence matrix is not positive definite at {f} Hz (point \
                         {i}); points too close for the coherence model"
                    );
                }
                for i in 0..np {
                    let row = &l[i * (i + 1) / 2..i * (i + 1) / 2 + i + 1];
                    let mut s = zero;
                    for (jj, &lij) in row.iter().enumerate() {
                        s += lij * xi[jj * nb + m];
                    }
                    out[i * nb + m] = amp[i * nb + m] * s;
                }
            }
        }
        let mut buf = vec![zero; n];
        let mut scratch = vec![zero; self.synth.scratch_len()];
        let mut u = vec![0.0; np * n_t];
        let mut w = vec![0.0; np * n_t];
        for j in 0..np {
            self.synth.pair(
                self.grid.k_lo,
                &coef_u[j * nb..(j + 1) * nb],
                Some(&coef_w[j * nb..(j + 1) * nb]),
                &mut buf,
                &mut scratch,
            );
            for (i, c) in buf[..n_t].iter().enumerate() {
                u[j * n_t + i] = c.re;
                w[j * n_t + i] = c.im;
            }
        }
        Ok(WindPoints {
            dt: self.dt,
            n_t,
            points: self.points.clone(),
            mean: self.mean.clone(),
            u,
            w,
        })
    }
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Generates u, w at arbitrary 3-D points with the general Cholesky algorithm; deterministic in
/// `seed`.
pub fn generate_points(cfg: &WindConfig, points: &[[f64; 3]], seed: u64) -> Result<WindPoints> {
    WindPointsPlan::new(cfg, points)?.generate(seed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_draws_the_values_of_one_complex_gaussian_call_each() {
        // draw_point batches the polar method (disc points, then the scaling): the same bits
        // as the one-value-at-a-time method, ξ_u then ξ_w bin by bin
        use rand::Rng;
        let polar = |rng: &mut ChaCha8Rng| loop {
            const SCALE: f64 = 1.0 / (1u64 << 31) as f64;
            let r = rng.next_u64();
            let a = (r >> 32) as u32 as f64 * SCALE - 1.0;
            let b = (r as u32) as f64 * SCALE - 1.0;
            let s = a * a + b * b;
            if s < 1.0 && s > 0.0 {
                let f = (-s.ln() / s).sqrt();
                return Complex64::new(a * f, b * f);
            }
        };
        let nb = 301;
        let zero = Complex64::new(0.0, 0.0);
        let (mut u, mut w, mut ln) = (vec![zero; nb], vec![zero; nb], vec![0.0; nb]);
        let mut rng = crate::shared::seed::rng(7);
        draw_point(&mut rng, Amplitudes::Gaussian, &mut u, &mut w, &mut ln);
        let mut one = crate::shared::seed::rng(7);
        let bits = |z: Complex64| (z.re.to_bits(), z.im.to_bits());
        for m in 0..nb {
            assert_eq!(bits(u[m]), bits(polar(&mut one)), "bin {m}");
            assert_eq!(bits(w[m]), bits(polar(&mut one)), "bin {m}");
        }
        // and the streams stay in step
        assert_eq!(rng.next_u64(), one.next_u64());
    }

    #[test]
    fn defaults_validate_and_toml_round_trips() {
        let c = WindConfig::default();
        c.validate().unwrap();
        let back: WindConfig = toml::from_str(&toml::to_string(&c).unwrap()).unwrap();
        assert_eq!(back, c);
        // u* from z0 = 0.01 m at 50 m: κU/ln(5000).
        assert!((c.u_star() - 0.4 * 20.0 / 5000f64.ln()).abs() < 1e-12);
        assert!((c.mean_at(100.0) - 20.0 * 2f64.powf(0.12)).abs() < 1e-12);
    }

    #[test]
    fn turbulence_intensity_w_sets_the_w_variance() {
        // σ_w² over all frequencies = (I_w U)² for every w model; u and the default w unchanged
        for kind in [
            WSpectrumKind::PanofskyMcCormick,
            WSpectrumKind::LumleyPanofsky,
            WSpectrumKind::VonKarman,
        ] {
            let base = WindConfig {
                mean_speed_mps: 35.0,
                turbulence_intensity_u: Some(0.08),
                spectrum_w: kind,
                ..WindConfig::default()
            };
            let c = WindConfig {
                turbulence_intensity_w: Some(0.06),
                ..base.clone()
            };
            c.validate().unwrap();
            let s = c.spectrum_w_at(60.0);
            let target = (0.06f64 * 35.0).powi(2);
            if kind == WSpectrumKind::VonKarman {
                // parameterised by σ² directly; its rounded constants (755.2, 283.2) make the
                // form integrate to 0.99986 σ², and its n^(−5/3) tail above 10⁴ Hz holds 2e-4
                // more (∫ = 0.99967 σ² here), so 1e-3 on the integral
                assert!((s.variance - target).abs() < 1e-12 * target);
                let total = s.band_power(1e-9, 1e4);
                assert!(
                    (total - target).abs() < 1e-3 * target,
                    "{total} vs {target}"
                );
            } else {
                // surface-layer forms: σ² = (σ²/u*²) u*², the closed-form ratio
                let total = variance_ratio(s.model) * s.u_star * s.u_star;
                assert!((total - target).abs() < 1e-12 * target, "{kind:?}: {total}");
            }
            assert_eq!(c.spectrum_u_at(60.0), base.spectrum_u_at(60.0));
            // the band power scales as (I_w / I_w of u*)²
            let (a, b) = c.band();
            let ratio = s.band_power(a, b) / base.spectrum_w_at(60.0).band_power(a, b);
            let iw0 = (variance_ratio(s.model)).sqrt() * base.u_star() / 35.0;
            assert!(
                (ratio - (0.06 / iw0).powi(2)).abs() < 1e-9 * ratio,
                "{kind:?}"
            );
        }
        let bad = WindConfig {
            turbulence_intensity_w: Some(1.5),
            ..WindConfig::default()
        };
        let e = bad.validate().unwrap_err().to_string();
        assert!(
            e.contains("turbulence_intensity_w") && e.contains("(0, 1)"),
            "{e}"
        );
        // absent, the key is not serialised: scenario hashes stay as before
        assert!(!toml::to_string(&WindConfig::default())
            .unwrap()
            .contains("turbulence_intensity_w"));
    }

    #[test]
    fn interpolation_is_bilinear() {
        let f = WindField {
            dt: 0.5,
            n_t: 3,
            z: 10.0,
            mean: 10.0,
            x: vec![0.0, 10.0],
            u: vec![0.0, 1.0, 2.0, 10.0, 11.0, 12.0],
            w: vec![0.0, -1.0, -2.0, 0.0, -1.0, -2.0],
        };
        let (u, w) = f.at(5.0, 0.25);
        assert!((u - 5.5).abs() < 1e-12 && (w + 0.5).abs() < 1e-12);
        assert_eq!(f.at(-1.0, 9.0), (2.0, -2.0));
        assert_eq!(f.at(20.0, -1.0), (10.0, 0.0));
    }
}

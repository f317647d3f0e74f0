//! Track irregularity along both rails: vertical profile, alignment, cross-level and gauge as
//! random fields from the US FRA spectra (classes 1–6) or the German low/high-disturbance
//! spectra (`docs/rail.md` §Track irregularity).
//!
//! Conventions:
//! - The four components are zero-mean stationary Gaussian processes of X, mutually independent
//!   (the usual assumption of both spectrum families). With y positive to the left and z up:
//!   profile `z_v = (z_L + z_R)/2`, cross-level `c = z_L − z_R` (left rail higher is positive),
//!   alignment `y_a = (y_L + y_R)/2`, gauge deviation `g = y_L − y_R` (wider is positive). So
//!   `z_L,R = z_v ± c/2` and `y_L,R = y_a ± g/2`.
//! - The published spectra are one-sided and per **rad/m**, `S(Ω)` with Ω = 2πn; the variance of
//!   a band is `∫ S(Ω) dΩ`. In cycle/m (the unit of the shared synthesis grid, as for road
//!   roughness) `S(n) = 2π S(Ω = 2πn)` and the band integral is the same number.
//! - FRA (Hamid et al. 1983), with k = 0.25 and A in cm²·rad/m, Ω in rad/m, S in cm²/(rad/m):
//!   profile `k A_v Ω_c² / (Ω²(Ω² + Ω_c²))`, alignment the same with A_a, cross-level and gauge
//!   `4 k A_v Ω_c² / ((Ω² + Ω_c²)(Ω² + Ω_s²))`.
//! - German (ORE B176), A in m²·rad/m, S in m²/(rad/m): profile `A_v Ω_c²/((Ω² + Ω_r²)(Ω² + Ω_c²))`,
//!   alignment the same with A_a, gauge `A_g Ω_c² Ω² / ((Ω² + Ω_r²)(Ω² + Ω_c²)(Ω² + Ω_s²))`,
//!   cross-level angle `(A_v/b²) Ω_c² Ω² / (…)` of `c/(2b)`, i.e. `4 A_v Ω_c² Ω² / (…)` for `c`.
//! - Every spectrum is a rational function of Ω², so its band integral is exact (partial
//!   fractions, arctangents).
//!
//! The synthesis is that of the road roughness (`field::synth`): one period of `N·dx` at least
//! as long as the generated length (nothing repeats along the bridge), bin powers equal to the
//! exact cell integrals, Gaussian (or random-phase) coefficients from `shared::seed::rng(seed)`; a
//! campaign gives a sample's track its own seed `derive(S, TRACK, i)` (`shared::seed::TRACK`).

use anyhow::{bail, Result};
use rustfft::num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::shared::error::{positive, toml_key, KeyError, Names};

use super::synth::{draw, Amplitudes, Grid, Synth};

/// Low-wavenumber resolution: at least this many bins below `n_min` (as for roughness).
const BINS_BELOW_NMIN: f64 = 16.0;

/// FRA constants per class 1–6: (A_v, A_a, Ω_s, Ω_c), A in cm²·rad/m, Ω in rad/m.
const FRA: [(f64, f64, f64, f64); 6] = [
    (1.2107, 3.3634, 0.6046, 0.8245),
    (1.0181, 1.2107, 0.9308, 0.8245),
    (0.6816, 0.4128, 0.8520, 0.8245),
    (0.5376, 0.3027, 1.1312, 0.8245),
    (0.2095, 0.0762, 0.8209, 0.8245),
    (0.0339, 0.0339, 0.4380, 0.8245),
];

/// German constants: (A_a, A_v, A_g) in m²·rad/m for low and high disturbance.
const GERMAN_LOW: (f64, f64, f64) = (2.119e-7, 4.032e-7, 0.532e-7);
const GERMAN_HIGH: (f64, f64, f64) = (6.125e-7, 10.80e-7, 1.032e-7);
/// German Ω_c, Ω_r, Ω_s (rad/m).
const GERMAN_OMEGA: (f64, f64, f64) = (0.8246, 0.0206, 0.4380);

/// Which spectrum family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TrackSpectrumKind {
    /// US FRA, class `class` (1–6; 6 is the best track).
    #[default]
    Fra,
    /// German low-disturbance spectrum (high-speed lines).
    GermanLow,
    /// German high-disturbance spectrum.
    GermanHigh,
}

/// A one-sided PSD per rad/m, `S(Ω) = scale · Ω^(2p) / Π_i (Ω² + a_i²)` with p = 0 or 1 and
/// distinct `a_i ≥ 0` (m²/(rad/m), Ω in rad/m).
#[derive(Debug, Clone, PartialEq)]
pub struct RationalSpectrum {
    pub scale: f64,
    /// Numerator Ω² (p = 1) or 1 (p = 0).
    pub omega2_numerator: bool,
    /// The corner wavenumbers a_i (rad/m).
    pub poles: Vec<f64>,
}

impl RationalSpectrum {
    /// S(Ω), m²/(rad/m).
    pub fn psd_omega(&self, omega: f64) -> f64 {
        if omega <= 0.0 {
            return 0.0;
        }
        let w2 = omega * omega;
        let num = if self.omega2_numerator { w2 } else { 1.0 };
        self.scale * num / self.poles.iter().map(|a| w2 + a * a).product::<f64>()
    }

    /// S(n) = 2π S(2πn), m²/(cycle/m), n in cycle/m.
    pub fn psd(&self, n: f64) -> f64 {
        std::f64::consts::TAU * self.psd_omega(std::f64::consts::TAU * n)
    }

    /// Exact `∫_{Ω1}^{Ω2} S(Ω) dΩ` (m²), 0 < Ω1 ≤ Ω2, by partial fractions in s = Ω²:
    /// `S = scale Σ_i r_i/(Ω² + a_i²)`, `r_i = (−a_i²)^p / Π_{j≠i}(a_j² − a_i²)`, and
    /// `∫ dΩ/(Ω² + a²) = atan(Ω/a)/a` (`−1/Ω` for a = 0).
    pub fn band_power_omega(&self, w1: f64, w2: f64) -> f64 {
        if w2 <= w1 {
            return 0.0;
        }
        let w1 = w1.max(f64::MIN_POSITIVE);
        let mut sum = 0.0;
        for (i, &ai) in self.poles.iter().enumerate() {
            let ai2 = ai * ai;
            let num = if self.omega2_numerator { -ai2 } else { 1.0 };
            let den: f64 = self
                .poles
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, &aj)| aj * aj - ai2)
                .product();
            let anti = |w: f64| {
                if ai == 0.0 {
                    -1.0 / w
                } else {
                    (w / ai).atan() / ai
                }
            };
            sum += num / den * (anti(w2) - anti(w1));
        }
        self.scale * sum
    }

    /// Exact `∫_{n1}^{n2} S(n) dn` (m²), n in cycle/m: the same number as the Ω integral over
    /// `[2πn1, 2πn2]`.
    pub fn band_power(&self, n1: f64, n2: f64) -> f64 {
        let t = std::f64::consts::TAU;
        self.band_power_omega(t * n1, t * n2)
    }
}

/// The four component spectra of one track quality.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackSpectra {
    /// Vertical profile z_v.
    pub profile: RationalSpectrum,
    /// Cross-level c = z_L − z_R (a height difference).
    pub cross_level: RationalSpectrum,
    /// Alignment y_a.
    pub alignment: RationalSpectrum,
    /// Gauge deviation g = y_L − y_R.
    pub gauge: RationalSpectrum,
}

impl TrackSpectra {
    /// FRA class 1–6 with the factor k (0.25 in the usual form), converted to m².
    pub fn fra(class: u8, k: f64) -> Option<Self> {
        let &(av, aa, ws, wc) = FRA.get((class as usize).checked_sub(1)?)?;
        let cm2 = 1e-4;
        let corner = |a: f64| RationalSpectrum {
            scale: k * a * wc * wc * cm2,
            omega2_numerator: false,
            poles: vec![0.0, wc],
        };
        let level = RationalSpectrum {
            scale: 4.0 * k * av * wc * wc * cm2,
            omega2_numerator: false,
            poles: vec![wc, ws],
        };
        Some(Self {
            profile: corner(av),
            cross_level: level.clone(),
            alignment: corner(aa),
            gauge: level,
        })
    }

    /// German low (`high = false`) or high disturbance.
    pub fn german(high: bool) -> Self {
        let (aa, av, ag) = if high { GERMAN_HIGH } else { GERMAN_LOW };
        let (wc, wr, ws) = GERMAN_OMEGA;
        let two = |a: f64| RationalSpectrum {
            scale: a * wc * wc,
            omega2_numerator: false,
            poles: vec![wr, wc],
        };
        let three = |a: f64| RationalSpectrum {
            scale: a * wc * wc,
            omega2_numerator: true,
            poles: vec![wr, wc, ws],
        };
        Self {
            profile: two(av),
            cross_level: three(4.0 * av),
            alignment: two(aa),
            gauge: three(ag),
        }
    }

    /// The components in the generator's order: profile, cross-level, alignment, gauge.
    pub fn components(&self) -> [&RationalSpectrum; 4] {
        [
            &self.profile,
            &self.cross_level,
            &self.alignment,
            &self.gauge,
        ]
    }
}

/// The `[track]` table of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackConfig {
    /// `"fra"` (default), `"german-low"` or `"german-high"`.
    pub spectrum: TrackSpectrumKind,
    /// FRA class 1–6 (6 is the best; seed 002 used class 6). Default 6.
    pub class: u8,
    /// FRA factor k (–); default 0.25.
    pub fra_k: f64,
    /// Lower band edge, cycle/m; default 1/304.8 (1000 ft, the FRA spectra's longest wavelength).
    pub n_min: f64,
    /// Upper band edge, cycle/m; default 1/1.524 (5 ft, the FRA spectra's shortest wavelength).
    pub n_max: f64,
    /// Sample spacing along X, m; default 0.25. Must satisfy n_max ≤ 1/(2·dx).
    pub dx: f64,
    /// Run-in length generated before the start, m; default 100.
    pub approach_m: f64,
    /// `"gaussian"` (default) or `"random-phase"` Fourier coefficients.
    pub amplitudes: Amplitudes,
}

impl Default for TrackConfig {
    fn default() -> Self {
        Self {
            spectrum: TrackSpectrumKind::Fra,
            class: 6,
            fra_k: 0.25,
            n_min: 1.0 / 304.8,
            n_max: 1.0 / 1.524,
            dx: 0.25,
            approach_m: 100.0,
            amplitudes: Amplitudes::Gaussian,
        }
    }
}

impl TrackConfig {
    /// Checks every key with scenario key names; the message names the key and the fix.
    pub fn validate(&self) -> Result<(), KeyError> {
        self.validate_named(&toml_key)
    }

    /// Checks every key; messages name keys with `name` (scenario keys or command-line flags).
    pub fn validate_named(&self, name: Names) -> Result<(), KeyError> {
        positive(name, "dx", self.dx, "sample spacing along the track, m")?;
        positive(name, "n_min", self.n_min, "lower band edge, cycle/m")?;
        positive(name, "n_max", self.n_max, "upper band edge, cycle/m")?;
        if self.n_max <= self.n_min {
            return Err(KeyError::new(
                "n_min",
                format!(
                    "the band is empty: {} = {} cycle/m must be below {} = {} cycle/m",
                    name("n_min"),
                    self.n_min,
                    name("n_max"),
                    self.n_max
                ),
            ));
        }
        let nyq = 0.5 / self.dx;
        if self.n_max > nyq * (1.0 + 1e-9) {
            return Err(KeyError::new(
                "n_max",
                format!(
                    "{} = {} cycle/m is above the Nyquist wavenumber 1/(2·{}) = {nyq} cycle/m; \
                     lower {} or set {} ≤ {} m",
                    name("n_max"),
                    self.n_max,
                    name("dx"),
                    name("n_max"),
                    name("dx"),
                    0.5 / self.n_max
                ),
            ));
        }
        if BINS_BELOW_NMIN / (self.n_min * self.dx) > 1e8 {
            return Err(KeyError::new(
                "n_min",
                format!(
                    "{} = {} cycle/m is too low for {} = {} m (the period would need {:.1e} \
                     samples); raise {}",
                    name("n_min"),
                    self.n_min,
                    name("dx"),
                    self.dx,
                    BINS_BELOW_NMIN / (self.n_min * self.dx),
                    name("n_min")
                ),
            ));
        }
        if !(self.approach_m.is_finite() && self.approach_m >= 0.0) {
            return Err(KeyError::new(
                "approach_m",
                format!(
                    "{} = {} must be ≥ 0 (run-in length before the start, m)",
                    name("approach_m"),
                    self.approach_m
                ),
            ));
        }
        if self.spectrum == TrackSpectrumKind::Fra {
            if !(1..=6).contains(&self.class) {
                return Err(KeyError::new(
                    "class",
                    format!(
                        "{} = {} is not an FRA track class; use 1 (worst) to 6 (best)",
                        name("class"),
                        self.class
                    ),
                ));
            }
            positive(name, "fra_k", self.fra_k, "FRA factor k, usually 0.25")?;
        }
        Ok(())
    }

    /// The component spectra (validate first).
    pub fn spectra(&self) -> Result<TrackSpectra> {
        self.validate()
            .map_err(|e| anyhow::anyhow!("invalid [track]: {e}"))?;
        Ok(match self.spectrum {
            TrackSpectrumKind::Fra => TrackSpectra::fra(self.class, self.fra_k)
                .ok_or_else(|| anyhow::anyhow!("FRA class {}", self.class))?,
            TrackSpectrumKind::GermanLow => TrackSpectra::german(false),
            TrackSpectrumKind::GermanHigh => TrackSpectra::german(true),
        })
    }

    /// Band-limited variances σ² (m²) of profile, cross-level, alignment and gauge.
    pub fn band_variances(&self) -> Result<[f64; 4]> {
        let s = self.spectra()?;
        Ok(s.components().map(|c| c.band_power(self.n_min, self.n_max)))
    }
}

/// Rail positions along the track, the form in which vehicles consume the irregularity.
///
/// Samples at `x0 + i·dx` of the vertical (`z`) and lateral (`y`) deviation of each rail head
/// (index 0 left, 1 right), m. Between samples a natural cubic spline interpolates, so the
/// position, slope and curvature a wheelset sees are continuous (the wheelset's vertical
/// acceleration is V²·z''). Outside the samples the end values hold with zero slope.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackProfile {
    pub x0: f64,
    pub dx: f64,
    /// Vertical deviation of the left and right rail, m.
    pub z: [Vec<f64>; 2],
    /// Lateral deviation of the left and right rail (positive to the left), m.
    pub y: [Vec<f64>; 2],
    /// Spline second derivatives of z and y at the samples (1/m).
    z_xx: [Vec<f64>; 2],
    y_xx: [Vec<f64>; 2],
}

/// Rail geometry at one X: position, slope and curvature of each rail (index 0 left, 1 right).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RailGeometry {
    pub z: [f64; 2],
    pub z_x: [f64; 2],
    pub z_xx: [f64; 2],
    pub y: [f64; 2],
    pub y_x: [f64; 2],
}

impl TrackProfile {
    /// A perfect straight track.
    pub fn straight() -> Self {
        Self::from_samples(
            0.0,
            1.0,
            [vec![0.0; 2], vec![0.0; 2]],
            [vec![0.0; 2], vec![0.0; 2]],
        )
        .expect("two zero samples per rail")
    }

    /// A profile from given samples (e.g. measured irregularity), `z[rail][i]`, `y[rail][i]` at
    /// `x0 + i·dx`; all four series must have the same length ≥ 2 and be finite.
    pub fn from_samples(x0: f64, dx: f64, z: [Vec<f64>; 2], y: [Vec<f64>; 2]) -> Result<Self> {
        if !(dx.is_finite() && dx > 0.0 && x0.is_finite()) {
            bail!("track profile: dx = {dx} must be positive and x0 = {x0} finite (m)");
        }
        let n = z[0].len();
        if n < 2 || z[1].len() != n || y[0].len() != n || y[1].len() != n {
            bail!(
                "track profile: the four rail series need the same length ≥ 2, got {}, {}, {}, {}",
                z[0].len(),
                z[1].len(),
                y[0].len(),
                y[1].len()
            );
        }
        if z.iter().chain(&y).flatten().any(|v| !v.is_finite()) {
            bail!("track profile: a rail sample is not finite");
        }
        let z_xx = [spline_curvature(&z[0], dx), spline_curvature(&z[1], dx)];
        let y_xx = [spline_curvature(&y[0], dx), spline_curvature(&y[1], dx)];
        Ok(Self {
            x0,
            dx,
            z,
            y,
            z_xx,
            y_xx,
        })
    }

    /// Samples per rail.
    pub fn n_samples(&self) -> usize {
        self.z[0].len()
    }

    /// Position, slope and curvature of both rails at X (spline interpolation).
    #[inline]
    pub fn eval(&self, x: f64) -> RailGeometry {
        let n = self.n_samples();
        let s = (x - self.x0) / self.dx;
        let mut g = RailGeometry::default();
        if s <= 0.0 || s >= (n - 1) as f64 {
            let i = if s <= 0.0 { 0 } else { n - 1 };
            for r in 0..2 {
                g.z[r] = self.z[r][i];
                g.y[r] = self.y[r][i];
            }
            return g;
        }
        let i = (s.floor() as usize).min(n - 2);
        let t = s - i as f64;
        for r in 0..2 {
            (g.z[r], g.z_x[r], g.z_xx[r]) = spline_at(&self.z[r], &self.z_xx[r], i, t, self.dx);
            let (y, y_x, _) = spline_at(&self.y[r], &self.y_xx[r], i, t, self.dx);
            (g.y[r], g.y_x[r]) = (y, y_x);
        }
        g
    }
}

/// Natural cubic spline second derivatives M_i of equally spaced samples (M_0 = M_{n−1} = 0):
/// `M_{i−1} + 4 M_i + M_{i+1} = 6 (z_{i+1} − 2 z_i + z_{i−1}) / h²`, solved by the Thomas algorithm.
fn spline_curvature(z: &[f64], h: f64) -> Vec<f64> {
    let n = z.len();
    let mut m = vec![0.0; n];
    if n < 3 {
        return m;
    }
    // Forward elimination on the interior unknowns 1..n−2 (diagonal 4, off-diagonals 1).
    let mut c = vec![0.0; n];
    let inv_h2 = 6.0 / (h * h);
    for i in 1..n - 1 {
        let rhs = (z[i + 1] - 2.0 * z[i] + z[i - 1]) * inv_h2;
        let (cp, dp) = if i == 1 {
            (0.0, 0.0)
        } else {
            (c[i - 1], m[i - 1])
        };
        let den = 4.0 - cp;
        c[i] = 1.0 / den;
        m[i] = (rhs - dp) / den;
    }
    for i in (1..n - 2).rev() {
        m[i] -= c[i] * m[i + 1];
    }
    m
}

/// Value, slope and curvature of the spline on interval i at the fraction t ∈ [0, 1].
#[inline]
fn spline_at(z: &[f64], m: &[f64], i: usize, t: f64, h: f64) -> (f64, f64, f64) {
    let (z0, z1, m0, m1) = (z[i], z[i + 1], m[i], m[i + 1]);
    let u = 1.0 - t;
    let h2 = h * h;
    let v = u * z0 + t * z1 + h2 / 6.0 * ((u * u * u - u) * m0 + (t * t * t - t) * m1);
    let d = (z1 - z0) / h + h / 6.0 * ((1.0 - 3.0 * u * u) * m0 + (3.0 * t * t - 1.0) * m1);
    (v, d, u * m0 + t * m1)
}

/// Everything that does not depend on the seed, built once per (config, track length).
#[derive(Debug, Clone)]
pub struct TrackPlan {
    x0: f64,
    dx: f64,
    n_out: usize,
    grid: Grid,
    /// sqrt(2 P_k) per bin for profile, cross-level, alignment, gauge.
    amp: [Vec<f64>; 4],
    amplitudes: Amplitudes,
    synth: Synth,
}

impl TrackPlan {
    /// Plans the irregularity over `[x_start − approach_m, x_start + length]`.
    pub fn new(cfg: &TrackConfig, x_start: f64, length: f64) -> Result<TrackPlan> {
        cfg.validate()
            .map_err(|e| anyhow::anyhow!("invalid [track]: {e}"))?;
        if !x_start.is_finite() {
            bail!("track: x_start = {x_start} must be finite (m)");
        }
        if !(length.is_finite() && length > 0.0) {
            bail!("track: length = {length} must be positive (track length, m)");
        }
        let spectra = cfg.spectra()?;
        let total = cfg.approach_m + length;
        let n_out = (total / cfg.dx - 1e-9).ceil() as usize + 1;
        if n_out > 200_000_000 {
            bail!(
                "track: {n_out} samples ({total} m at dx = {} m) is too many; increase `dx`",
                cfg.dx
            );
        }
        let grid = Grid::new(n_out, cfg.dx, cfg.n_min, cfg.n_max, BINS_BELOW_NMIN)?;
        let amp = spectra
            .components()
            .map(|s| grid.amplitudes(|a, b| s.band_power(a, b)));
        let synth = Synth::new(grid.n_fft);
        Ok(TrackPlan {
            x0: x_start - cfg.approach_m,
            dx: cfg.dx,
            n_out,
            grid,
            amp,
            amplitudes: cfg.amplitudes,
            synth,
        })
    }

    /// Period of the synthesis (m): ≥ the generated length, so nothing repeats.
    pub fn period_m(&self) -> f64 {
        self.grid.n_fft as f64 * self.dx
    }

    /// Samples per rail.
    pub fn n_samples(&self) -> usize {
        self.n_out
    }

    /// The frequency grid of the synthesis.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The four components (profile, cross-level, alignment, gauge) of one realisation, m.
    pub fn components(&self, seed: u64) -> [Vec<f64>; 4] {
        let mut rng = crate::shared::seed::rng(seed);
        let nb = self.grid.n_bins();
        let zero = Complex64::new(0.0, 0.0);
        let mut coef = [
            vec![zero; nb],
            vec![zero; nb],
            vec![zero; nb],
            vec![zero; nb],
        ];
        for (c, amp) in coef.iter_mut().zip(&self.amp) {
            draw(&mut rng, self.amplitudes, c);
            for (z, &a) in c.iter_mut().zip(amp) {
                *z *= a;
            }
        }
        let mut buf = vec![zero; self.grid.n_fft];
        let mut scratch = vec![zero; self.synth.scratch_len()];
        let mut out: [Vec<f64>; 4] = Default::default();
        for pair in 0..2 {
            self.synth.pair(
                self.grid.k_lo,
                &coef[2 * pair],
                Some(&coef[2 * pair + 1]),
                &mut buf,
                &mut scratch,
            );
            out[2 * pair] = buf[..self.n_out].iter().map(|c| c.re).collect();
            out[2 * pair + 1] = buf[..self.n_out].iter().map(|c| c.im).collect();
        }
        out
    }

    /// One realisation for `seed` (deterministic, single-threaded), as rail positions.
    pub fn generate(&self, seed: u64) -> TrackProfile {
        let [zv, c, ya, g] = self.components(seed);
        let z = [
            zv.iter().zip(&c).map(|(v, c)| v + 0.5 * c).collect(),
            zv.iter().zip(&c).map(|(v, c)| v - 0.5 * c).collect(),
        ];
        let y = [
            ya.iter().zip(&g).map(|(a, g)| a + 0.5 * g).collect(),
            ya.iter().zip(&g).map(|(a, g)| a - 0.5 * g).collect(),
        ];
        TrackProfile::from_samples(self.x0, self.dx, z, y).expect("finite synthesised samples")
    }
}

/// Variance inflation of a sum of adjacent Hann-windowed periodogram bins: the windowed DFT
/// coefficient is `−¼X_{k−1} + ½X_k − ¼X_{k+1}`, so neighbouring coefficients correlate by
/// −2/3 and those two apart by 1/6; the powers of a Gaussian process correlate by the squares,
/// and a band of M bins has the variance of `M / (1 + 2·4/9 + 2·1/36) = M / 1.944` independent
/// ones (for M ≫ 1).
pub const HANN_BIN_INFLATION: f64 = 1.0 + 2.0 * 4.0 / 9.0 + 2.0 / 36.0;

/// An averaged-periodogram PSD estimate of a record (`psd_estimate`).
#[derive(Debug, Clone, PartialEq)]
pub struct PsdEstimate {
    /// Wavenumbers of the lines, cycle/m (k/(N_s·dx), k = 1 … N_s/2 − 1).
    pub n: Vec<f64>,
    /// One-sided PSD, m²/(cycle/m): its integral over n is the variance.
    pub psd: Vec<f64>,
    /// Number of segments averaged (K): each line's relative standard error is 1/√K for a
    /// Gaussian record, a band of M lines' `√(HANN_BIN_INFLATION/(K·M))`.
    pub segments: usize,
}

/// Bartlett's averaged periodogram with a Hann window: the record is cut into `len / segment`
/// non-overlapping segments of `segment` samples (spacing `dx`, m), each windowed, transformed
/// and scaled to `S_k = 2 dx |Σ w_i x_i e^{−2πiki/N_s}|² / Σ w_i²`, and the segments averaged.
/// The window keeps the leakage of the steep track spectra (Ω⁻⁴) below the statistical error
/// once a line lies a few lines above the lowest one.
pub fn psd_estimate(x: &[f64], dx: f64, segment: usize) -> Result<PsdEstimate> {
    if segment < 8 || x.len() < segment {
        bail!(
            "PSD estimate: a segment of {segment} samples needs at least 8 samples and a record \
             at least as long ({} samples)",
            x.len()
        );
    }
    let k_seg = x.len() / segment;
    let w: Vec<f64> = (0..segment)
        .map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / segment as f64).cos())
        .collect();
    let w2: f64 = w.iter().map(|v| v * v).sum();
    let fft = rustfft::FftPlanner::<f64>::new().plan_fft_forward(segment);
    let mut buf = vec![Complex64::new(0.0, 0.0); segment];
    let n_lines = segment / 2 - 1;
    let mut psd = vec![0.0; n_lines];
    for s in 0..k_seg {
        let seg = &x[s * segment..(s + 1) * segment];
        for ((b, &v), &wi) in buf.iter_mut().zip(seg).zip(&w) {
            *b = Complex64::new(v * wi, 0.0);
        }
        fft.process(&mut buf);
        for (k, p) in psd.iter_mut().enumerate() {
            *p += buf[k + 1].norm_sqr();
        }
    }
    let scale = 2.0 * dx / (w2 * k_seg as f64);
    psd.iter_mut().for_each(|p| *p *= scale);
    let df = 1.0 / (segment as f64 * dx);
    Ok(PsdEstimate {
        n: (1..=n_lines).map(|k| k as f64 * df).collect(),
        psd,
        segments: k_seg,
    })
}

/// Generates the irregularity over `[x_start − cfg.approach_m, x_start + length]` for `seed`.
pub fn generate(cfg: &TrackConfig, x_start: f64, length: f64, seed: u64) -> Result<TrackProfile> {
    Ok(TrackPlan::new(cfg, x_start, length)?.generate(seed))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::spectrum::integrate;

    #[test]
    fn band_powers_are_exact() {
        let mut all = vec![TrackSpectra::german(false), TrackSpectra::german(true)];
        all.extend((1..=6).map(|c| TrackSpectra::fra(c, 0.25).unwrap()));
        for s in &all {
            for c in s.components() {
                for (a, b) in [(0.003, 0.7), (0.01, 0.02), (0.1, 0.13), (0.3, 2.0)] {
                    let num = integrate(|n| c.psd(n), a, b);
                    let ex = c.band_power(a, b);
                    assert!(
                        (num / ex - 1.0).abs() < 1e-9,
                        "{c:?} {a} {b}: {num} vs {ex}"
                    );
                }
            }
        }
        assert!(TrackSpectra::fra(0, 0.25).is_none() && TrackSpectra::fra(7, 0.25).is_none());
    }

    #[test]
    fn short_wavelength_limit_is_independent_rails() {
        // At Ω ≫ Ω_c, Ω_s, Ω_r the rails are uncorrelated: the difference of two independent
        // rails has 4× the spectrum of their mean. Both families reproduce this.
        for s in [
            TrackSpectra::german(false),
            TrackSpectra::fra(5, 0.25).unwrap(),
        ] {
            let w = 200.0;
            let r = s.cross_level.psd_omega(w) / s.profile.psd_omega(w);
            assert!((r - 4.0).abs() < 1e-3, "{r}");
        }
    }

    #[test]
    fn spline_reproduces_a_cubic_inside() {
        // a natural spline reproduces samples exactly and a parabola's curvature away from the
        // (natural) ends up to the decaying end effect
        let h = 0.5;
        let z: Vec<f64> = (0..200).map(|i| (i as f64 * h).powi(2)).collect();
        let m = spline_curvature(&z, h);
        assert!((m[100] - 2.0).abs() < 1e-10);
        let (v, d, c) = spline_at(&z, &m, 100, 0.3, h);
        let x = 100.3 * h;
        assert!((v - x * x).abs() < 1e-9 && (d - 2.0 * x).abs() < 1e-9 && (c - 2.0).abs() < 1e-9);
    }
}

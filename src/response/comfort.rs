//! Whole-body vibration per ISO 2631-1:1997 (docs/vehicles.md): the frequency weightings W_k
//! (vertical), W_d (horizontal) and W_c (seat back) as the standard's analogue filters (Annex A),
//! weighted RMS, the total value a_v with k factors, the vibration dose value and the comfort
//! reactions of Annex C.
//!
//! Each weighting is the product, at p = i·2πf, of
//! - band limiting, high pass H_h = 1/(1 + √2 ω₁/p + (ω₁/p)²) and low pass
//!   H_l = 1/(1 + √2 p/ω₂ + (p/ω₂)²);
//! - the acceleration–velocity transition H_t = (1 + p/ω₃)/(1 + p/(Q₄ω₄) + (p/ω₄)²);
//! - the upward step H_s = (1 + p/(Q₅ω₅) + (p/ω₅)²)/(1 + p/(Q₆ω₆) + (p/ω₆)²)·(ω₅/ω₆)² (W_k only),
//!
//! with ω = 2πf and the parameters of the standard's Table A.2 ([`Weighting::parameters`]).
//! A record is weighted in the frequency domain: its discrete Fourier transform times W(f) at
//! each bin, transformed back (the record taken as periodic: exact for a record holding whole
//! periods; otherwise the ends see a wrap-around over the filter's memory, about 1/f₁ = 2.5 s).

use std::f64::consts::{PI, SQRT_2};

use rustfft::num_complex::Complex64;
use rustfft::FftPlanner;

/// An ISO 2631-1 frequency weighting.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Weighting {
    /// Vertical (z) at the seat surface, standing or recumbent.
    Wk,
    /// Horizontal (x, y).
    Wd,
    /// Seat back, x axis.
    Wc,
}

/// Table A.2 parameters (Hz, and the quality factors): f₁, f₂, f₃, f₄, Q₄, and the upward step
/// (f₅, Q₅, f₆, Q₆) if the weighting has one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeightingParameters {
    pub f1: f64,
    pub f2: f64,
    pub f3: f64,
    pub f4: f64,
    pub q4: f64,
    pub step: Option<(f64, f64, f64, f64)>,
}

impl Weighting {
    pub fn parameters(self) -> WeightingParameters {
        let (f3, step) = match self {
            Weighting::Wk => (12.5, Some((2.37, 0.91, 3.35, 0.91))),
            Weighting::Wd => (2.0, None),
            Weighting::Wc => (8.0, None),
        };
        WeightingParameters {
            f1: 0.4,
            f2: 100.0,
            f3,
            f4: f3,
            q4: 0.63,
            step,
        }
    }

    /// The complex weighting W(i·2πf) (f in Hz, f ≥ 0; W(0) = 0).
    pub fn response(self, f: f64) -> Complex64 {
        if f == 0.0 {
            return Complex64::new(0.0, 0.0);
        }
        let w = self.parameters();
        let p = Complex64::new(0.0, 2.0 * PI * f);
        let om = |f: f64| 2.0 * PI * f;
        let one = Complex64::new(1.0, 0.0);
        let (w1, w2, w3, w4) = (om(w.f1), om(w.f2), om(w.f3), om(w.f4));
        let hh = one / (one + SQRT_2 * w1 / p + (w1 / p) * (w1 / p));
        let hl = one / (one + SQRT_2 * p / w2 + (p / w2) * (p / w2));
        let ht = (one + p / w3) / (one + p / (w.q4 * w4) + (p / w4) * (p / w4));
        let hs = match w.step {
            Some((f5, q5, f6, q6)) => {
                let (w5, w6) = (om(f5), om(f6));
                (one + p / (q5 * w5) + (p / w5) * (p / w5))
                    / (one + p / (q6 * w6) + (p / w6) * (p / w6))
                    * (w5 / w6).powi(2)
            }
            None => one,
        };
        hh * hl * ht * hs
    }

    /// |W(f)|.
    pub fn magnitude(self, f: f64) -> f64 {
        self.response(f).norm()
    }
}

/// The record `x` sampled at `dt` (s) weighted by `w` (frequency domain, see the module).
pub fn weight(x: &[f64], dt: f64, w: Weighting) -> Vec<f64> {
    let n = x.len();
    if n == 0 {
        return vec![];
    }
    let mut planner = FftPlanner::<f64>::new();
    let fwd = planner.plan_fft_forward(n);
    let inv = planner.plan_fft_inverse(n);
    let mut buf: Vec<Complex64> = x.iter().map(|&v| Complex64::new(v, 0.0)).collect();
    fwd.process(&mut buf);
    let df = 1.0 / (n as f64 * dt);
    for (k, z) in buf.iter_mut().enumerate() {
        // bin k is +k·df for k ≤ n/2, −(n − k)·df above: W(−f) = conj W(f)
        let h = if k <= n / 2 {
            w.response(k as f64 * df)
        } else {
            w.response((n - k) as f64 * df).conj()
        };
        *z *= h;
    }
    // a Nyquist bin of an even record must stay real for a real signal
    if n % 2 == 0 {
        buf[n / 2] = Complex64::new(buf[n / 2].re, 0.0);
    }
    inv.process(&mut buf);
    buf.iter().map(|z| z.re / n as f64).collect()
}

/// Root mean square.
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

/// Vibration dose value (m/s^1.75): (∫ a_w⁴ dt)^¼ by the rectangle rule.
pub fn vdv(aw: &[f64], dt: f64) -> f64 {
    (aw.iter().map(|v| v.powi(4)).sum::<f64>() * dt).powf(0.25)
}

/// Total value a_v = √(Σ (k_i a_wi)²).
pub fn total_value(weighted: &[f64], k: &[f64]) -> f64 {
    weighted
        .iter()
        .zip(k)
        .map(|(a, k)| (a * k).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Annex C's comfort reactions, level 1 (not uncomfortable) to 6 (extremely uncomfortable), and
/// the lower bound of each level (m/s²). The standard's bands overlap (0.315–0.63, 0.5–1,
/// 0.8–1.6, 1.25–2.5, > 2); a value in an overlap takes the higher level (lower bounds).
pub const COMFORT_LEVELS: [(&str, f64); 6] = [
    ("not uncomfortable", 0.0),
    ("a little uncomfortable", 0.315),
    ("fairly uncomfortable", 0.5),
    ("uncomfortable", 0.8),
    ("very uncomfortable", 1.25),
    ("extremely uncomfortable", 2.0),
];

/// The comfort level (1 … 6) of a total value a_v (m/s²).
pub fn comfort_level(av: f64) -> usize {
    COMFORT_LEVELS
        .iter()
        .rposition(|(_, lo)| av >= *lo)
        .map_or(1, |i| i + 1)
}

/// ISO 2631-1 assessment of a three-axis translational record.
#[derive(Debug, Clone, PartialEq)]
pub struct Assessment {
    /// Weighted RMS a_wx, a_wy (W_d) and a_wz (W_k) (m/s²).
    pub a_w: [f64; 3],
    /// Vibration dose values per axis (m/s^1.75).
    pub vdv: [f64; 3],
    /// Total value for comfort (k = 1 on each axis, §8.2) (m/s²).
    pub a_v: f64,
    /// Annex C comfort level 1 … 6.
    pub level: usize,
    /// Seated health value √((1.4 a_wx)² + (1.4 a_wy)² + a_wz²) (§7.2, seat surface).
    pub a_v_health: f64,
}

/// Weights x, y (W_d) and z (W_k) accelerations (m/s², vehicle or body axes) sampled at `dt`.
pub fn assess(ax: &[f64], ay: &[f64], az: &[f64], dt: f64) -> Assessment {
    let w = [
        weight(ax, dt, Weighting::Wd),
        weight(ay, dt, Weighting::Wd),
        weight(az, dt, Weighting::Wk),
    ];
    let a_w = [rms(&w[0]), rms(&w[1]), rms(&w[2])];
    let a_v = total_value(&a_w, &[1.0, 1.0, 1.0]);
    Assessment {
        a_w,
        vdv: [vdv(&w[0], dt), vdv(&w[1], dt), vdv(&w[2], dt)],
        a_v,
        level: comfort_level(a_v),
        a_v_health: total_value(&a_w, &[1.4, 1.4, 1.0]),
    }
}

/// A second-order digital section y = (B₀ + B₁z⁻¹ + B₂z⁻²)/(1 + A₁z⁻¹ + A₂z⁻²) x, direct form II
/// transposed (two state values).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
    s: [f64; 2],
}

impl Biquad {
    /// The bilinear transform s = K(z − 1)/(z + 1) of the analogue section
    /// (b₀ + b₁s + b₂s²)/(a₀ + a₁s + a₂s²).
    fn bilinear(b: [f64; 3], a: [f64; 3], k: f64) -> Self {
        let k2 = k * k;
        let num = [
            b[0] + b[1] * k + b[2] * k2,
            2.0 * (b[0] - b[2] * k2),
            b[0] - b[1] * k + b[2] * k2,
        ];
        let den = [
            a[0] + a[1] * k + a[2] * k2,
            2.0 * (a[0] - a[2] * k2),
            a[0] - a[1] * k + a[2] * k2,
        ];
        Self {
            b: num.map(|v| v / den[0]),
            a: [den[1] / den[0], den[2] / den[0]],
            s: [0.0; 2],
        }
    }

    #[inline(always)]
    fn step(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.s[0];
        self.s[0] = self.b[1] * x - self.a[0] * y + self.s[1];
        self.s[1] = self.b[2] * x - self.a[1] * y;
        y
    }
}

/// A weighting as a causal digital filter for records too long to keep (the campaigns' driver
/// seats, weighted step by step): each analogue section of the module comment mapped by the
/// bilinear transform, prewarped at its own corner frequency (ω₁ for the high pass, ω₄ for the
/// transition, ω₆ for the step) so that the corners stay where the standard puts them. The low
/// pass at f₂ = 100 Hz is mapped without prewarping (it may lie at or above the Nyquist
/// frequency): below 20 Hz it changes |W| by less than 1e-3. The filter starts at rest, so
/// the first seconds (the high pass's memory, about 1/f₁) carry a start-up transient; elsewhere
/// it follows the frequency-domain weighting [`weight`] to the bilinear transform's frequency
/// warping (tests/comfort_online.rs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnlineWeighting {
    sections: [Biquad; 4],
    n: usize,
}

impl OnlineWeighting {
    /// The filter of `w` at time step `dt` (s).
    pub fn new(w: Weighting, dt: f64) -> Self {
        let p = w.parameters();
        let om = |f: f64| 2.0 * PI * f;
        let warp = |w: f64| w / (w * dt / 2.0).tan();
        let plain = 2.0 / dt;
        let (w1, w2, w3, w4) = (om(p.f1), om(p.f2), om(p.f3), om(p.f4));
        let mut sections = [Biquad::default(); 4];
        sections[0] = Biquad::bilinear([0.0, 0.0, 1.0], [w1 * w1, SQRT_2 * w1, 1.0], warp(w1));
        sections[1] = Biquad::bilinear([1.0, 0.0, 0.0], [1.0, SQRT_2 / w2, 1.0 / (w2 * w2)], plain);
        sections[2] = Biquad::bilinear(
            [1.0, 1.0 / w3, 0.0],
            [1.0, 1.0 / (p.q4 * w4), 1.0 / (w4 * w4)],
            warp(w4),
        );
        let mut n = 3;
        if let Some((f5, q5, f6, q6)) = p.step {
            let (w5, w6) = (om(f5), om(f6));
            let g = (w5 / w6).powi(2);
            sections[3] = Biquad::bilinear(
                [g, g / (q5 * w5), g / (w5 * w5)],
                [1.0, 1.0 / (q6 * w6), 1.0 / (w6 * w6)],
                warp(w6),
            );
            n = 4;
        }
        Self { sections, n }
    }

    /// The weighted value of the next sample `x`.
    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        let mut y = x;
        for s in &mut self.sections[..self.n] {
            y = s.step(y);
        }
        y
    }
}

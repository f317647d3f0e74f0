//! Railway running-safety and ride indices of one car, and the limits of the usual codes
//! (`docs/rail.md` §Indices and limits).
//!
//! - derailment coefficient Q/P per wheel: |lateral| / vertical wheel force;
//! - wheel-load reduction ΔP/P̄ per wheel: (P̄ − P)/P̄, P̄ the static wheel load;
//! - wheelset lateral (track-shifting) force H = Q_L + Q_R;
//! - overturning coefficient D per bogie: |P_left − P_right| / (P_left + P_right), each side's
//!   load summed over the bogie's two wheelsets;
//! - car-body accelerations (m/s²), and the Sperling ride index W_z per direction,
//!   `W = 3.57 (Σ_i A_i³ F(f_i)/f_i)^(1/10)` over the spectral lines A_i (m/s² amplitude) at
//!   f_i ∈ [0.5, 40] Hz of the record, with the frequency weighting F(f):
//!   vertical `0.325 f²` (0.5–5.9 Hz), `400/f²` (5.9–20 Hz), 1 above;
//!   lateral `0.8 f²` (0.5–5.4 Hz), `650/f²` (5.4–26 Hz), 1 above.
//!   (3.57 with A in m/s² is 0.896 with A in cm/s², the usual form.) A sine of amplitude A at f
//!   gives `3.57 (A³ F(f)/f)^(1/10)`; the multi-line sum is `(Σ W_i¹⁰)^(1/10)`.

use rustfft::num_complex::Complex64;
use rustfft::FftPlanner;

use super::car::WheelForces;

/// Direction of a ride index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RideDirection {
    Vertical,
    Lateral,
}

/// Sperling's frequency weighting F(f) (–), 0 outside 0.5–40 Hz (the band of the index).
pub fn sperling_weight(dir: RideDirection, f: f64) -> f64 {
    if !(0.5..=40.0).contains(&f) {
        return 0.0;
    }
    match dir {
        RideDirection::Vertical if f <= 5.9 => 0.325 * f * f,
        RideDirection::Vertical if f <= 20.0 => 400.0 / (f * f),
        RideDirection::Lateral if f <= 5.4 => 0.8 * f * f,
        RideDirection::Lateral if f <= 26.0 => 650.0 / (f * f),
        _ => 1.0,
    }
}

/// Sperling index of a sinusoidal acceleration of amplitude `a` (m/s²) at `f` Hz.
pub fn sperling_sine(dir: RideDirection, a: f64, f: f64) -> f64 {
    3.57 * (a.abs().powi(3) * sperling_weight(dir, f) / f).powf(0.1)
}

/// Sperling index of an acceleration record (m/s², step `dt` s): the spectral lines are the
/// DFT amplitudes of the whole record (rectangular window; a sine with a whole number of
/// periods falls on one line). The index depends on the record length (it sums amplitudes
/// cubed, not power): compare records of the same length (`docs/rail.md`).
pub fn sperling_index(dir: RideDirection, acc: &[f64], dt: f64) -> f64 {
    let n = acc.len();
    if n < 2 || !(dt > 0.0) {
        return 0.0;
    }
    let mut buf: Vec<Complex64> = acc.iter().map(|&a| Complex64::new(a, 0.0)).collect();
    FftPlanner::<f64>::new()
        .plan_fft_forward(n)
        .process(&mut buf);
    let df = 1.0 / (n as f64 * dt);
    let sum: f64 = (1..n.div_ceil(2))
        .map(|k| {
            let f = k as f64 * df;
            let amp = 2.0 * buf[k].norm() / n as f64;
            amp.powi(3) * sperling_weight(dir, f) / f
        })
        .sum();
    3.57 * sum.powf(0.1)
}

/// The running-safety indices of one instant of one car (four wheelsets, front first).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyIndices {
    /// Q/P per wheel, `[wheelset][left, right]`; infinite when the wheel unloads (P ≤ 0).
    pub derailment: [[f64; 2]; 4],
    /// ΔP/P̄ per wheel (positive when unloaded below the static load).
    pub load_reduction: [[f64; 2]; 4],
    /// Wheelset lateral force H (N).
    pub wheelset_lateral: [f64; 4],
    /// Overturning coefficient D per bogie (front, rear).
    pub overturning: [f64; 2],
}

impl SafetyIndices {
    /// The indices of the wheel forces `w`, `static_wheel_load` P̄ the static load of one wheel (N).
    pub fn new(w: &[WheelForces; 4], static_wheel_load: f64) -> Self {
        let qp = |f: &WheelForces, s: usize| {
            if f.vertical[s] > 0.0 {
                f.lateral[s].abs() / f.vertical[s]
            } else {
                f64::INFINITY
            }
        };
        let side = |b: usize, s: usize| w[2 * b].vertical[s] + w[2 * b + 1].vertical[s];
        Self {
            derailment: std::array::from_fn(|i| [qp(&w[i], 0), qp(&w[i], 1)]),
            load_reduction: std::array::from_fn(|i| {
                w[i].vertical
                    .map(|p| (static_wheel_load - p) / static_wheel_load)
            }),
            wheelset_lateral: std::array::from_fn(|i| w[i].lateral[0] + w[i].lateral[1]),
            overturning: std::array::from_fn(|b| {
                let (l, r) = (side(b, 0), side(b, 1));
                (l - r).abs() / (l + r)
            }),
        }
    }

    /// Largest Q/P, ΔP/P̄, |H| and D of this instant.
    pub fn maxima(&self) -> [f64; 4] {
        let m = |it: &mut dyn Iterator<Item = f64>| it.fold(f64::NEG_INFINITY, f64::max);
        [
            m(&mut self.derailment.iter().flatten().copied()),
            m(&mut self.load_reduction.iter().flatten().copied()),
            m(&mut self.wheelset_lateral.iter().map(|h| h.abs())),
            m(&mut self.overturning.iter().copied()),
        ]
    }
}

/// Limits of the usual codes (`docs/rail.md` §Indices and limits gives each source).
pub mod limits {
    /// Q/P, GB 5599-1985: allowable 1.2, preferred 1.0.
    pub const DERAILMENT_GB5599: f64 = 1.2;
    pub const DERAILMENT_GB5599_PREFERRED: f64 = 1.0;
    /// Q/P (Y/Q), EN 14363 for curves of radius ≥ 250 m: 0.8 (TB 10621 uses 0.8 as well).
    pub const DERAILMENT_EN14363: f64 = 0.8;
    /// ΔP/P̄, GB 5599-1985: allowable 0.65, preferred 0.60 (TB 10621: 0.6).
    pub const LOAD_REDUCTION_GB5599: f64 = 0.65;
    pub const LOAD_REDUCTION_TB10621: f64 = 0.6;
    /// Overturning coefficient D, GB 5599-1985: 0.8.
    pub const OVERTURNING_GB5599: f64 = 0.8;
    /// Car-body accelerations for passenger cars on bridges, TB 10621: 1.3 m/s² vertical,
    /// 1.0 m/s² lateral.
    pub const BODY_VERTICAL_ACC_TB10621: f64 = 1.3;
    pub const BODY_LATERAL_ACC_TB10621: f64 = 1.0;
    /// Sperling index of passenger cars, GB 5599-1985: < 2.5 excellent, < 2.75 good, < 3.0
    /// acceptable.
    pub const SPERLING_GB5599: [f64; 3] = [2.5, 2.75, 3.0];

    /// Wheelset lateral force limit (N) of the Prud'homme form `α (10 kN + P₀/3)` with P₀ the
    /// static axle load (N): α = 0.85 in GB 5599-1985, α = 1 for passenger vehicles in EN 14363.
    pub fn wheelset_lateral(alpha: f64, axle_load: f64) -> f64 {
        alpha * (10e3 + axle_load / 3.0)
    }
}

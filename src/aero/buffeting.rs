//! Time-domain buffeting: modal force series from a wind record on the load grid.
//!
//! Per component c ∈ {u, w}: Q_c(t) = B_c·c(t), with B_c (N × N_points) the columns
//! w_j Σ_f β_fc,j Ψ_f,j (β the quasi-steady gains of [`super::section::Section::buffeting_gains`]
//! at each point's mean angle), one matrix product over the whole record. The admittance χ(K)
//! depends only on frequency (U is uniform), so it is applied to each modal series by FFT:
//! bin k of Q_u + Q_w is multiplied by χ(Bω_k/U) (its mirror by the conjugate). This is exact when
//! the record is one period of the synthesis, which [`periodic_record`] guarantees.
//! [`ModalSeries`] interpolates the result linearly to the solver's times.

use anyhow::{bail, Result};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par};
use rustfft::num_complex::Complex64;
use rustfft::FftPlanner;

use crate::field::synth::smooth_ceil;
use crate::field::{WindConfig, WindField};

use super::deck::{DeckAero, WindState};
use super::grid::LoadGrid;

/// Per-point buffeting gains b_c,j = w_j Σ_f β_fc,j Ψ_f,j (N per point), row-major
/// N_points × N, for c = u (index 0) and w (index 1).
pub fn point_gains(aero: &DeckAero, state: &WindState) -> [Vec<f64>; 2] {
    let g: &LoadGrid = &aero.grid;
    let nm = g.n_modes;
    let mut out = [vec![0.0; g.len() * nm], vec![0.0; g.len() * nm]];
    for j in 0..g.len() {
        let beta = aero
            .spec
            .section
            .buffeting_gains(state.speed, &state.stations[j]);
        for (c, o) in out.iter_mut().enumerate() {
            let row = &mut o[j * nm..(j + 1) * nm];
            for (f, b) in beta.iter().enumerate() {
                let s = g.weight[j] * b[c];
                if s != 0.0 {
                    for (r, p) in row.iter_mut().zip(g.psi(j, f)) {
                        *r += s * p;
                    }
                }
            }
        }
    }
    out
}

/// A copy of the wind configuration for a run's deck record covering `length_s` seconds (from
/// its first sample): exactly one synthesis period of n_t samples, n_t the smallest
/// 2^a·3^b·5^c number ≥ length/Δt + 1, so the FFT length equals n_t and the admittance filter is
/// exact ([`crate::field::WindLinePlan::periodic`]). The record keeps the scenario's band
/// [f_min, f_max] (`f_min_hz`, by default 1/`duration_s` of the scenario: the cells of
/// `wvb wind buffeting`) whatever the run's length: a run shorter than 1/f_min carries the power
/// of [f_min, 1.5/T] in its lowest bin 1/T, where every response is quasi-static, so the
/// variance of each response is the frequency domain's (docs/wind.md, *Wind-on runs*). Before,
/// the band started at 1/T of the run: a 405 s run of a 600 s scenario lacked 3 % of σ_u² and its
/// responses 1–4 % of σ (tests/responses.rs).
pub fn periodic_record(cfg: &WindConfig, length_s: f64) -> WindConfig {
    let dt = cfg.dt_s;
    let need = (length_s / dt - 1e-9).ceil() as usize + 1;
    let n_t = smooth_ceil(need.max(4));
    WindConfig {
        duration_s: n_t as f64 * dt,
        f_min_hz: Some(cfg.band().0),
        ..cfg.clone()
    }
}

/// Modal forces on a uniform time grid, time-major.
#[derive(Debug, Clone, PartialEq)]
pub struct ModalSeries {
    /// Time of the first sample (s).
    pub t0: f64,
    pub dt: f64,
    pub n_t: usize,
    pub n_modes: usize,
    /// `data[i·N + n]`: mode n at t0 + i·dt.
    pub data: Vec<f64>,
}

impl ModalSeries {
    /// The forces at sample i.
    pub fn sample(&self, i: usize) -> &[f64] {
        &self.data[i * self.n_modes..(i + 1) * self.n_modes]
    }

    /// The samples (i, i₁) and the weight f of time t: the forces there are
    /// s_i + f·(s_{i₁} − s_i) (linear interpolation; the end samples hold outside).
    #[inline]
    pub fn weights(&self, t: f64) -> (usize, usize, f64) {
        let s = ((t - self.t0) / self.dt).clamp(0.0, (self.n_t - 1) as f64);
        let i = (s.floor() as usize).min(self.n_t.saturating_sub(2));
        (i, (i + 1).min(self.n_t - 1), s - i as f64)
    }

    /// Adds the forces at time t ([`ModalSeries::weights`]).
    #[inline]
    pub fn add_at(&self, t: f64, out: &mut [f64]) {
        let (i, i1, f) = self.weights(t);
        let (a, b) = (self.sample(i), self.sample(i1));
        for ((o, x), y) in out.iter_mut().zip(a).zip(b) {
            *o += x + f * (y - x);
        }
    }
}

/// The buffeting projection of a deck at one speed.
#[derive(Debug, Clone)]
pub struct BuffetingProjection {
    /// B_u, B_w (N × N_points).
    gains: [Mat<f64>; 2],
    chi_scale: f64,
    aero_admittance: super::admittance::Admittance,
}

impl BuffetingProjection {
    pub fn new(aero: &DeckAero, state: &WindState) -> Self {
        let nm = aero.n_modes();
        let np = aero.grid.len();
        let g = point_gains(aero, state);
        let gains = [0, 1].map(|c| Mat::from_fn(nm, np, |n, j| g[c][j * nm + n]));
        Self {
            gains,
            chi_scale: aero.spec.section.width / state.speed,
            aero_admittance: aero.spec.admittance.clone(),
        }
    }

    /// The modal buffeting forces of a wind record sampled at the load grid's points; the
    /// series starts at time `t0`.
    pub fn modal_forces(&self, field: &WindField, t0: f64) -> Result<ModalSeries> {
        let (nm, np) = (self.gains[0].nrows(), self.gains[0].ncols());
        if field.x.len() != np {
            bail!(
                "the wind record has {} points, the load grid {np}",
                field.x.len()
            );
        }
        let n_t = field.n_t;
        let mut q = Mat::<f64>::zeros(nm, n_t);
        for (c, data) in [&field.u, &field.w].into_iter().enumerate() {
            matmul(
                q.as_mut(),
                if c == 0 { Accum::Replace } else { Accum::Add },
                self.gains[c].as_ref(),
                MatRef::from_row_major_slice(data, np, n_t),
                1.0,
                Par::Seq,
            );
        }
        let mut data = vec![0.0; n_t * nm];
        if self.aero_admittance.is_unity() {
            for n in 0..nm {
                for i in 0..n_t {
                    data[i * nm + n] = q[(n, i)];
                }
            }
        } else {
            // χ per bin: bin k ↔ f_k = k/(n_t dt), K = Bω/U; mirror bins get the conjugate.
            let mut planner = FftPlanner::<f64>::new();
            let fwd = planner.plan_fft_forward(n_t);
            let inv = planner.plan_fft_inverse(n_t);
            let df = 1.0 / (n_t as f64 * field.dt);
            let chi: Vec<Complex64> = (0..=n_t / 2)
                .map(|k| {
                    let w = 2.0 * std::f64::consts::PI * k as f64 * df;
                    self.aero_admittance.chi(self.chi_scale * w)
                })
                .collect();
            let mut buf = vec![Complex64::new(0.0, 0.0); n_t];
            for n in 0..nm {
                for (i, b) in buf.iter_mut().enumerate() {
                    *b = Complex64::new(q[(n, i)], 0.0);
                }
                fwd.process(&mut buf);
                for k in 0..n_t {
                    let m = k.min(n_t - k);
                    let c = if k == m { chi[m] } else { chi[m].conj() };
                    // the Nyquist bin of an even length must stay real
                    let c = if 2 * k == n_t {
                        Complex64::new(c.re, 0.0)
                    } else {
                        c
                    };
                    buf[k] *= c;
                }
                inv.process(&mut buf);
                let s = 1.0 / n_t as f64;
                for i in 0..n_t {
                    data[i * nm + n] = buf[i].re * s;
                }
            }
        }
        Ok(ModalSeries {
            t0,
            dt: field.dt,
            n_t,
            n_modes: nm,
            data,
        })
    }
}

/// The deck's static-plus-buffeting force per unit length (L, D, M) at each load point, for
/// local corrections of the deck load (the deck–vehicle interference of docs/vehicles.md):
/// F_k(t) = F̄_k + β_k,u u_k(t) + β_k,w w_k(t), with F̄_k the static force of the point's
/// coefficients at the static state q̄ ([`WindState::stations`]) and β_k the quasi-steady
/// buffeting gains there. The admittance filters the modal series, not the point forces, so
/// these are the χ = 1 forces. Model `none` has no force, `static` no buffeting term.
#[derive(Debug, Clone, PartialEq)]
pub struct PointForces {
    /// F̄_k (N/m, N/m, N·m/m).
    mean: Vec<[f64; 3]>,
    /// β_k: per force (L, D, M) the factors of u and w.
    gains: Vec<[[f64; 2]; 3]>,
}

impl PointForces {
    pub fn new(aero: &DeckAero, state: &WindState) -> Self {
        let (s, model) = (&aero.spec.section, aero.spec.model);
        let np = aero.grid.len();
        let mean = if model == super::Model::None {
            vec![[0.0; 3]; np]
        } else {
            state
                .stations
                .iter()
                .map(|c| s.static_force_of(state.speed, c))
                .collect()
        };
        let gains = if model.has_buffeting() {
            state
                .stations
                .iter()
                .map(|c| s.buffeting_gains(state.speed, c))
                .collect()
        } else {
            vec![[[0.0; 2]; 3]; np]
        };
        Self { mean, gains }
    }

    /// F_k for the fluctuations (u, w) at point k.
    #[inline]
    pub fn at(&self, k: usize, u: f64, w: f64) -> [f64; 3] {
        let (m, g) = (&self.mean[k], &self.gains[k]);
        std::array::from_fn(|c| m[c] + g[c][0] * u + g[c][1] * w)
    }
}

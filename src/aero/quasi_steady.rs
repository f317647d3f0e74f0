//! Model `qs`: station-wise nonlinear quasi-steady forces (seed 001 eq. 2–4) from the wind at the
//! load points and the deck state, evaluated explicitly from the state at the start of each step
//! and projected on the modes: Q(t) = Σ_j w_j Ψ_jᵀ F_qs(α₀ + α_j, u_j, w_j, ḣ_j, ṗ_j). The force
//! includes the mean load, so a run in still air (u = w = 0) rests at the nonlinear static state.
//! Cost per evaluation: O(N_points · N).

use anyhow::{bail, Result};

use crate::field::WindField;

use super::deck::DeckAero;
use super::grid::{A, H, P};

/// The `qs` deck loads for one wind record.
#[derive(Debug, Clone)]
pub struct QuasiSteadyLoads<'a> {
    aero: &'a DeckAero,
    speed: f64,
    t0: f64,
    dt: f64,
    n_t: usize,
    /// u and w time-major: `u[i·N_points + j]`.
    u: Vec<f64>,
    w: Vec<f64>,
}

impl<'a> QuasiSteadyLoads<'a> {
    /// The loads of record `field` (sampled at the load grid's points, first sample at `t0`).
    pub fn new(aero: &'a DeckAero, field: &WindField, t0: f64) -> Result<Self> {
        let np = aero.grid.len();
        if field.x.len() != np {
            bail!(
                "the wind record has {} points, the load grid {np}",
                field.x.len()
            );
        }
        let n_t = field.n_t;
        let mut u = vec![0.0; n_t * np];
        let mut w = vec![0.0; n_t * np];
        for j in 0..np {
            for i in 0..n_t {
                u[i * np + j] = field.u[j * n_t + i];
                w[i * np + j] = field.w[j * n_t + i];
            }
        }
        Ok(Self {
            aero,
            speed: field.mean,
            t0,
            dt: field.dt,
            n_t,
            u,
            w,
        })
    }

    /// Adds the modal forces at time t for the deck state (q, q̇).
    pub fn add_modal(&self, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
        let g = &self.aero.grid;
        let np = g.len();
        let s = ((t - self.t0) / self.dt).clamp(0.0, (self.n_t - 1) as f64);
        let i = (s.floor() as usize).min(self.n_t.saturating_sub(2));
        let f = s - i as f64;
        let i1 = (i + 1).min(self.n_t - 1);
        let sec = &self.aero.spec.section;
        for j in 0..np {
            let u = self.u[i * np + j] + f * (self.u[i1 * np + j] - self.u[i * np + j]);
            let w = self.w[i * np + j] + f * (self.w[i1 * np + j] - self.w[i * np + j]);
            let x = g.motion(j, q);
            let v = g.motion(j, qd);
            let force = sec.quasi_steady_force(self.speed, sec.mean_angle + x[A], u, w, v[H], v[P]);
            for c in 0..3 {
                let s = g.weight[j] * force[c];
                for (o, p) in out.iter_mut().zip(g.psi(j, c)) {
                    *o += s * p;
                }
            }
        }
    }
}

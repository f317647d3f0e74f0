//! Frequency-domain multimode buffeting: the mean and the RMS of the response at the response
//! points, and their PSDs, with the same modes, load grid, coefficients, admittance and
//! (exact) flutter derivatives as the time domain.
//!
//! The frequency cells are those of the wind synthesis for the scenario's `[wind]` record
//! (bins n_k = k/T over the band, cell power P_c,k = ∫_cell S_c), so the result is what a
//! time-domain record carries in expectation. Per bin and component c:
//! - the point forces are b_c,j·c_j with the coherence matrix Γ_jl = exp(−C_c n |x_j − x_l|/U);
//!   its Cholesky factor is the AR(1) recursion along the line (docs/fields.md), so
//!   G_c = Lᵀ B_c is a backward recursion, O(N_points·N), and the modal force covariance is
//!   S_QQ,k = |χ(K)|² Σ_c P_c,k G_cᵀ G_c, O(N_points·N²);
//! - the modal response is q = H(ω) Q with H = (Ω² − ω²I + iωD − A(ω))⁻¹, A the modal
//!   aerodynamic matrix of the model: exact Q(K) for `lu` (zeroed for `mbm`), the constant
//!   matrices for `mqs`, `lqs`, `qs` (linearised), none for `buffeting`;
//! - a response r = Rq has the bin variance t_rᴴ S_QQ t_r with t_r = Hᵀ R_r.

use anyhow::{bail, Result};
use faer::linalg::matmul::matmul;
use faer::linalg::solvers::Solve;
use faer::{c64, Accum, Mat, MatRef, Par};
use rustfft::num_complex::Complex64;

use crate::bridge::{ModalBasis, Quantity};
use crate::field::synth::Grid;
use crate::field::WindConfig;

use super::buffeting::point_gains;
use super::deck::{DeckAero, Model, WindState};

/// A response as a combination of the modal coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct ResponseRow {
    pub point: String,
    /// `displacement` (vertical, down, m), `moment` (sagging, N·m), `lateral` (+Y, m) or
    /// `torsion` (about +X, rad).
    pub quantity: String,
    pub values: Vec<f64>,
}

/// The basis' response shapes, then per response point the lateral displacement and the torsion
/// of the deck there (unless the basis already records them).
pub fn response_rows(basis: &ModalBasis) -> Vec<ResponseRow> {
    let mut rows: Vec<ResponseRow> = basis
        .responses
        .iter()
        .map(|r| ResponseRow {
            point: r.point.clone(),
            quantity: r.quantity.as_str().to_string(),
            values: r.values.clone(),
        })
        .collect();
    let nm = basis.n_modes();
    let mut seen: Vec<&str> = Vec::new();
    for r in &basis.responses {
        if seen.contains(&r.point.as_str()) {
            continue;
        }
        seen.push(&r.point);
        let Some(loc) = basis.deck.locate(r.x) else {
            continue;
        };
        let (mut v, mut a, mut b, mut d) =
            (vec![0.0; nm], vec![0.0; nm], vec![0.0; nm], vec![0.0; nm]);
        basis.deck.lateral(loc, &mut v);
        basis.deck.vertical(loc, 0.0, &mut a, &mut d);
        basis.deck.vertical(loc, 1.0, &mut b, &mut d);
        let has = |q: Quantity| basis.response(&r.point, q).is_some();
        if !has(Quantity::Lateral) {
            rows.push(ResponseRow {
                point: r.point.clone(),
                quantity: "lateral".into(),
                values: v,
            });
        }
        if !has(Quantity::Torsion) {
            rows.push(ResponseRow {
                point: r.point.clone(),
                quantity: "torsion".into(),
                values: b.iter().zip(&a).map(|(b, a)| b - a).collect(),
            });
        }
    }
    rows
}

/// The frequency-domain result.
#[derive(Debug, Clone, PartialEq)]
pub struct BuffetingSpectrum {
    /// Bin frequencies (Hz) and cell widths (Hz).
    pub frequency_hz: Vec<f64>,
    pub cell_hz: Vec<f64>,
    /// Per response row: mean (static) value, variance, and PSD per bin (unit²/Hz).
    pub mean: Vec<f64>,
    pub variance: Vec<f64>,
    pub psd: Vec<Vec<f64>>,
}

/// Runs the frequency-domain analysis of `state` (at the `[wind]` mean speed) for `rows`.
pub fn spectral_response(
    aero: &DeckAero,
    state: &WindState,
    wind: &WindConfig,
    rows: &[ResponseRow],
) -> Result<BuffetingSpectrum> {
    let model = aero.spec.model;
    if model == Model::None {
        bail!("model \"none\" has no deck wind loads: nothing to analyse");
    }
    let z = wind.reference_height_m;
    let u = wind.mean_at(z);
    if (u - state.speed).abs() > 1e-9 * u {
        bail!(
            "the wind state is at U = {} m/s, the [wind] record at {u} m/s",
            state.speed
        );
    }
    let (f_min, f_max) = wind.band();
    let grid = Grid::new(wind.n_t(), wind.dt_s, f_min, f_max, 1.0)?;
    let (su, sw) = (wind.spectrum_u_at(z), wind.spectrum_w_at(z));
    let g = &aero.grid;
    let (nm, nr) = (aero.n_modes(), rows.len());
    let mean: Vec<f64> = rows
        .iter()
        .map(|r| {
            r.values
                .iter()
                .zip(&state.q_static)
                .map(|(a, b)| a * b)
                .sum::<f64>()
                + 0.0
        })
        .collect();
    let nb = grid.n_bins();
    let mut out = BuffetingSpectrum {
        frequency_hz: (grid.k_lo..=grid.k_hi).map(|k| grid.freq(k)).collect(),
        cell_hz: (grid.k_lo..=grid.k_hi)
            .map(|k| {
                let (a, b) = grid.cell(k);
                b - a
            })
            .collect(),
        mean,
        variance: vec![0.0; nr],
        psd: vec![vec![0.0; nb]; nr],
    };
    if !model.has_buffeting() {
        return Ok(out);
    }
    let gains = point_gains(aero, state);
    let b = aero.spec.section.width;
    let coherence = [wind.coherence_cu, wind.coherence_cw];
    let mut gmat = Vec::new();
    let mut s_qq = Mat::<f64>::zeros(nm, nm);
    let mut s_c = Mat::<f64>::zeros(nm, nm);
    let rt = Mat::<c64>::from_fn(nm, nr, |n, r| Complex64::new(rows[r].values[n], 0.0));
    for (m, k) in (grid.k_lo..=grid.k_hi).enumerate() {
        let f = grid.freq(k);
        let (lo, hi) = grid.cell(k);
        let power = [su.band_power(lo, hi), sw.band_power(lo, hi)];
        let w = 2.0 * std::f64::consts::PI * f;
        let chi2 = aero.spec.admittance.chi(b * w / u).norm_sqr();
        s_qq.fill(0.0);
        for c in 0..2 {
            if power[c] == 0.0 {
                continue;
            }
            coherent_gram(
                &g.x,
                &gains[c],
                nm,
                coherence[c] * f / u,
                &mut gmat,
                s_c.as_mut(),
            );
            let scale = chi2 * power[c];
            for i in 0..nm {
                for j in 0..nm {
                    s_qq[(i, j)] += scale * s_c[(i, j)];
                }
            }
        }
        // Zᵀ t_r = R_r, Z = Ω² − ω² I + iωD − A(ω)
        let (are, aim) = aero_matrix(aero, state, w)?;
        let zt = Mat::<c64>::from_fn(nm, nm, |i, j| {
            // transpose: element (i, j) of Zᵀ is Z(j, i)
            let mut v = Complex64::new(-are[(j, i)], -aim[(j, i)]);
            if i == j {
                let wn = aero.omega[i];
                v += Complex64::new(wn * wn - w * w, 2.0 * aero.zeta[i] * wn * w);
            }
            v
        });
        let t = zt.partial_piv_lu().solve(&rt);
        for r in 0..nr {
            let mut v = 0.0;
            for i in 0..nm {
                let ti = t[(i, r)];
                let mut si = Complex64::new(0.0, 0.0);
                for j in 0..nm {
                    si += s_qq[(i, j)] * t[(j, r)];
                }
                v += (ti.conj() * si).re;
            }
            out.variance[r] += v;
            out.psd[r][m] = v / out.cell_hz[m];
        }
    }
    Ok(out)
}

/// Bᵀ Γ B for per-point gain rows B (row-major N_points × N) at points `x` (increasing) and the
/// exponential coherence Γ_jl = exp(−decay·|x_j − x_l|) (decay = C n/U, 1/m), written into
/// `out` (N × N). Γ = L Lᵀ with L the AR(1) factor, so Bᵀ Γ B = Gᵀ G with G = Lᵀ B computed by
/// the backward recursion R_l = b_l + ρ_{l+1} R_{l+1}, g_l = s_l R_l (s_0 = 1,
/// s_l = √(1 − ρ_l²), ρ_l = exp(−decay (x_l − x_{l−1}))): O(N_points·N) for G, O(N_points·N²)
/// for the product. `scratch` is resized as needed.
pub fn coherent_gram(
    x: &[f64],
    gains: &[f64],
    nm: usize,
    decay: f64,
    scratch: &mut Vec<f64>,
    out: faer::MatMut<'_, f64>,
) {
    let np = x.len();
    scratch.resize(np * (nm + 1), 0.0);
    let (g, rho) = scratch.split_at_mut(np * nm);
    // ρ_l across the gap before point l (one exponential per distinct gap)
    let mut last = (f64::NAN, 0.0);
    for l in 1..np {
        let gap = x[l] - x[l - 1];
        if gap != last.0 {
            last = (gap, (-decay * gap).exp());
        }
        rho[l] = last.1;
    }
    g[(np - 1) * nm..].copy_from_slice(&gains[(np - 1) * nm..]);
    for l in (0..np - 1).rev() {
        let (head, tail) = g.split_at_mut((l + 1) * nm);
        let (row, next) = (&mut head[l * nm..], &tail[..nm]);
        for n in 0..nm {
            row[n] = gains[l * nm + n] + rho[l + 1] * next[n];
        }
    }
    for l in 1..np {
        let sl = (1.0 - rho[l] * rho[l]).max(0.0).sqrt();
        g[l * nm..(l + 1) * nm].iter_mut().for_each(|v| *v *= sl);
    }
    let gm = MatRef::from_row_major_slice(&g[..], np, nm);
    matmul(out, Accum::Replace, gm.transpose(), gm, 1.0, Par::Seq);
}

/// The modal aerodynamic matrix A(ω) = A_R + iA_I of the model at circular frequency ω.
fn aero_matrix(
    aero: &DeckAero,
    state: &WindState,
    w: f64,
) -> Result<(crate::linalg::DMat, crate::linalg::DMat)> {
    let nm = aero.n_modes();
    let zero = || crate::linalg::DMat::zeros(nm, nm);
    Ok(match aero.spec.model {
        Model::Lu | Model::Mbm => {
            let k = aero.spec.section.width * w / state.speed;
            aero.modal_transfer(state.speed, &aero.spec.derivatives.transfer(k))
        }
        Model::Mqs | Model::Lqs | Model::Qs => {
            let se = &state.self_excited;
            let mut im = se.c.clone().unwrap_or_else(zero);
            im.data.iter_mut().for_each(|v| *v *= w);
            (se.k.clone().unwrap_or_else(zero), im)
        }
        Model::Buffeting | Model::Static | Model::None => (zero(), zero()),
    })
}

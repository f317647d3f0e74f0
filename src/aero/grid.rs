//! The load grid: points along the deck axis where the wind is sampled and the section forces are
//! evaluated, with trapezoidal weights, and the modal shape rows Ψ_j there.
//!
//! Ψ_j is the 3 × N matrix of the section motions per unit modal coordinate in Scanlan's axes
//! (docs/wind.md, Conventions): h_n = −w_n (down), p_n = s_w v_n (downwind), α_n = −s_w θ_n (nose-up),
//! with the wind blowing towards s_w·Y; w and v by the deck's Hermite interpolation, θ linear.
//! A distributed force F(x) = (L, D, M) becomes the modal load Q = Σ_j w_j Ψ_jᵀ F_j.
//!
//! Spacing rule ("auto", docs/wind.md, Physics and numerics): C·f_s·Δx/U ≤ 0.25 with C the larger Davenport
//! constant and f_s the frequency up to which the point sampling must be unbiased: sampling the
//! coherence at points overestimates the modal force spectrum by about (a/2)coth(a/2),
//! a = C f Δx/U, i.e. ≤ 0.5 % at f_s.

use anyhow::{bail, Result};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par};

use crate::bridge::modal::DeckShapes;
use crate::linalg::DMat;

use super::section::Mat3;

/// Components of Ψ: h, p, α.
pub const H: usize = 0;
pub const P: usize = 1;
pub const A: usize = 2;

/// Largest spacing allowed by the coherence rule (m): 0.25·U/(C·f_s).
pub fn auto_spacing(speed: f64, coherence_c: f64, f_spacing_hz: f64) -> f64 {
    0.25 * speed / (coherence_c * f_spacing_hz)
}

/// Load points, weights and shape rows.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadGrid {
    /// X of the points (m), strictly increasing, on the deck.
    pub x: Vec<f64>,
    /// Trapezoidal weights (m).
    pub weight: Vec<f64>,
    pub n_modes: usize,
    /// Wind direction s_w = ±1 (wind towards s_w·Y).
    pub s_w: f64,
    /// Ψ rows, point-major: `rows[(j·3 + c)·N + n]`.
    rows: Vec<f64>,
}

impl LoadGrid {
    /// A uniform grid over the whole deck with spacing ≤ `dx_max` (m).
    pub fn uniform(deck: &DeckShapes, s_w: f64, dx_max: f64) -> Result<Self> {
        if !(dx_max.is_finite() && dx_max > 0.0) {
            bail!("the load spacing must be a positive length in m, got {dx_max}");
        }
        let (x0, len) = (deck.x[0], deck.length());
        let n_seg = ((len / dx_max) * (1.0 - 1e-12)).ceil().max(1.0);
        if n_seg > 1e6 {
            bail!("a load spacing of {dx_max:.3e} m gives {n_seg:.0} points on the {len} m deck: too many");
        }
        let n_seg = n_seg as usize;
        let x = (0..=n_seg)
            .map(|j| {
                if j == n_seg {
                    x0 + len
                } else {
                    x0 + len * j as f64 / n_seg as f64
                }
            })
            .collect();
        Self::at_points(deck, s_w, x)
    }

    /// A grid at the given points (strictly increasing, on the deck, at least two).
    pub fn at_points(deck: &DeckShapes, s_w: f64, x: Vec<f64>) -> Result<Self> {
        if x.len() < 2 || x.windows(2).any(|w| !(w[1] > w[0])) {
            bail!("the load grid needs at least two strictly increasing points");
        }
        if s_w.abs() != 1.0 {
            bail!("the wind direction s_w must be +1 or −1");
        }
        let nm = deck.n_modes;
        let np = x.len();
        let mut rows = vec![0.0; np * 3 * nm];
        let (mut phi, mut dphi, mut phi1) = (vec![0.0; nm], vec![0.0; nm], vec![0.0; nm]);
        for (j, &xj) in x.iter().enumerate() {
            let Some(loc) = deck.locate(xj) else {
                bail!(
                    "load point X = {xj} m is off the deck ({} to {} m)",
                    deck.x[0],
                    deck.x[deck.x.len() - 1]
                );
            };
            deck.vertical(loc, 0.0, &mut phi, &mut dphi);
            deck.vertical(loc, 1.0, &mut phi1, &mut dphi);
            let r = &mut rows[j * 3 * nm..(j + 1) * 3 * nm];
            for n in 0..nm {
                r[H * nm + n] = -phi[n];
                r[A * nm + n] = -s_w * (phi1[n] - phi[n]);
            }
            deck.lateral(loc, &mut phi);
            for n in 0..nm {
                r[P * nm + n] = s_w * phi[n];
            }
        }
        let weight = (0..np)
            .map(|j| {
                let lo = if j == 0 { x[0] } else { x[j - 1] };
                let hi = if j + 1 == np { x[np - 1] } else { x[j + 1] };
                0.5 * (hi - lo)
            })
            .collect();
        Ok(Self {
            x,
            weight,
            n_modes: nm,
            s_w,
            rows,
        })
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// The spacing if the grid is uniform (to 1e-9 relative).
    pub fn uniform_spacing(&self) -> Option<f64> {
        let h = (self.x[self.x.len() - 1] - self.x[0]) / (self.x.len() - 1) as f64;
        self.x
            .windows(2)
            .all(|w| ((w[1] - w[0]) - h).abs() <= 1e-9 * h)
            .then_some(h)
    }

    /// Ψ component c (0 = h, 1 = p, 2 = α) at point j, one value per mode.
    #[inline]
    pub fn psi(&self, j: usize, c: usize) -> &[f64] {
        let nm = self.n_modes;
        &self.rows[(j * 3 + c) * nm..(j * 3 + c + 1) * nm]
    }

    /// Section motion (h, p, α) at point j for modal coordinates q.
    #[inline]
    pub fn motion(&self, j: usize, q: &[f64]) -> [f64; 3] {
        std::array::from_fn(|c| self.psi(j, c).iter().zip(q).map(|(a, b)| a * b).sum())
    }

    /// Ψ component c as an N_points × N matrix view.
    pub fn psi_matrix(&self, c: usize) -> MatRef<'_, f64> {
        let nm = self.n_modes;
        MatRef::from_row_major_slice_with_stride(&self.rows[c * nm..], self.len(), nm, 3 * nm)
    }

    /// Modal load Σ_j w_j Ψ_jᵀ F_j of per-point forces F_j = (L, D, M).
    pub fn project_load(&self, f: impl Fn(usize) -> [f64; 3]) -> Vec<f64> {
        let mut q = vec![0.0; self.n_modes];
        for j in 0..self.len() {
            let fj = f(j);
            for c in 0..3 {
                let s = self.weight[j] * fj[c];
                for (qn, p) in q.iter_mut().zip(self.psi(j, c)) {
                    *qn += s * p;
                }
            }
        }
        q
    }

    /// Σ_j w_j Ψ_jᵀ S X_j T Ψ_j for per-point normalised matrices X_j (S = diag(1, 1, B),
    /// T = diag(1/B, 1/B, 1)): the modal matrix of forces qB·S·X·T·(h, p, α), without qB.
    pub fn project_matrix(&self, width: f64, x: impl Fn(usize) -> Mat3) -> DMat {
        let nm = self.n_modes;
        let (s, t) = ([1.0, 1.0, width], [1.0 / width, 1.0 / width, 1.0]);
        let mut out = DMat::zeros(nm, nm);
        for j in 0..self.len() {
            let xj = x(j);
            for a in 0..3 {
                for b in 0..3 {
                    let v = self.weight[j] * s[a] * xj[a][b] * t[b];
                    if v == 0.0 {
                        continue;
                    }
                    let (pa, pb) = (self.psi(j, a), self.psi(j, b));
                    for n in 0..nm {
                        let row = &mut out.data[n * nm..(n + 1) * nm];
                        let f = v * pa[n];
                        for (o, p) in row.iter_mut().zip(pb) {
                            *o += f * p;
                        }
                    }
                }
            }
        }
        out
    }

    /// The nine entry matrices E_ab = Σ_j w_j s_a t_b Ψ_a,jᵀ Ψ_b,j, so that a uniform X gives
    /// Σ_ab X_ab E_ab = [`Self::project_matrix`].
    pub fn entry_matrices(&self, width: f64) -> EntryMatrices {
        let nm = self.n_modes;
        let (s, t) = ([1.0, 1.0, width], [1.0 / width, 1.0 / width, 1.0]);
        // √w-scaled Ψ_c, then Gram products.
        let scaled: Vec<Mat<f64>> = (0..3)
            .map(|c| {
                let p = self.psi_matrix(c);
                Mat::from_fn(self.len(), nm, |j, n| self.weight[j].sqrt() * p[(j, n)])
            })
            .collect();
        let mut e = Vec::with_capacity(9);
        for a in 0..3 {
            for b in 0..3 {
                let mut g = Mat::<f64>::zeros(nm, nm);
                matmul(
                    g.as_mut(),
                    Accum::Replace,
                    scaled[a].transpose(),
                    scaled[b].as_ref(),
                    s[a] * t[b],
                    Par::Seq,
                );
                e.push(to_dmat(g.as_ref()));
            }
        }
        EntryMatrices { e }
    }
}

/// The nine modal entry matrices of a load grid (see [`LoadGrid::entry_matrices`]).
#[derive(Debug, Clone, PartialEq)]
pub struct EntryMatrices {
    e: Vec<DMat>,
}

impl EntryMatrices {
    /// Σ_ab X_ab E_ab.
    pub fn combine(&self, x: &Mat3) -> DMat {
        let nm = self.e[0].n_rows;
        let mut out = DMat::zeros(nm, nm);
        for a in 0..3 {
            for b in 0..3 {
                if x[a][b] != 0.0 {
                    out.add_scaled(x[a][b], &self.e[3 * a + b]);
                }
            }
        }
        out
    }

    /// Entry matrix (a, b).
    pub fn get(&self, a: usize, b: usize) -> &DMat {
        &self.e[3 * a + b]
    }
}

/// Copies a faer matrix into a row-major [`DMat`].
pub fn to_dmat(m: MatRef<'_, f64>) -> DMat {
    let mut d = DMat::zeros(m.nrows(), m.ncols());
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            d[(i, j)] = m[(i, j)];
        }
    }
    d
}

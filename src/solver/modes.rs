//! The bridge's modal equations with the extra terms of [`ModalExtras`], shared by both steppers:
//!
//!   (I + m) q̈ + (diag(2ζω) + c) q̇ + (diag(ω²) + k) q = Q_ext + Q_contact + Σ_l y_l,
//!   ẏ_l = −λ_l y_l + E_l q̇.
//!
//! Newmark average acceleration on q: q̈₁ = a₀q₁ − h_m, q̇₁ = a₁q₁ − h_c with the history terms
//! h_m = a₀q₀ + a₂q̇₀ + a₃q̈₀, h_c = a₁q₀ + a₄q̇₀ + a₅q̈₀ (a₄ = 1, a₅ = 0 for γ = ½, β = ¼).
//! Trapezoidal rule on y_l: y_l,₁ = c1_l y_l,₀ + c2_l E_l (q̇₁ + q̇₀) with c1 = (1 − λΔt/2)/(1 + λΔt/2)
//! and c2 = (Δt/2)/(1 + λΔt/2). Substituting q̇₁ gives
//!   Σ y_l,₁ = Σ_l [c1_l y_l,₀ + c2_l E_l (q̇₀ − h_c)] + a₁ Σ_l c2_l E_l q₁,
//! so the implicit step solves one constant (non-symmetric) system
//!   K_eff q₁ = Q + M h_m + C h_c + Σ_l [c1_l y_l,₀ + c2_l E_l (q̇₀ − h_c)],
//!   K_eff = K + a₀M + a₁C − a₁ Σ_l c2_l E_l,
//! with M = I + m, C = diag(2ζω) + c, K = diag(ω²) + k.
//!
//! Newmark average acceleration is the trapezoidal rule on (q, q̇), so the whole step is the
//! trapezoidal rule on the first-order system (q, q̇, y): its amplification matrix is the Cayley map
//! (I − AΔt/2)⁻¹(I + AΔt/2) of the continuous state matrix A, and the continuous stability
//! boundary is kept exactly (tests/stepper.rs).
//!
//! Explicit extras (`ModalExtras::explicit`): M, C, K stay diagonal and the load
//! Q_x = −m q̈₀ − c q̇₀ − k q₀ + Σ y_l,₀ is taken from the state at the start of the step.

use anyhow::Result;

use super::kernels::{fused_mul_add, padded, Fused};
use super::newmark::Newmark;
use super::ModalExtras;
use crate::bridge::ModalBasis;
use crate::linalg::{DMat, Lu};

/// Modal mass, damping and stiffness matrices (N×N).
#[derive(Debug, Clone)]
pub struct Matrices {
    pub mass: DMat,
    pub damping: DMat,
    pub stiffness: DMat,
}

/// The discretised modal equations: parameters fixed for a run.
#[derive(Debug, Clone)]
pub struct Modal<'a> {
    pub n: usize,
    pub nb: Newmark,
    /// 2ζω per mode.
    pub damp: Vec<f64>,
    /// The matrices of the Newmark effective matrix when extras enter it implicitly; None: it
    /// is diagonal (I, 2ζω, ω²).
    pub implicit: Option<Matrices>,
    extras: &'a ModalExtras,
    lags: Vec<Lag>,
    /// G = Σ_l c2_l E_l: the lag states' dependence on q̇₁ within a step (with lags).
    lag_gain: Option<DMat>,
}

/// Trapezoidal coefficients of one lag and c2·E.
#[derive(Debug, Clone)]
struct Lag {
    c1: f64,
    c2e: DMat,
}

impl<'a> Modal<'a> {
    pub fn new(basis: &ModalBasis, extras: &'a ModalExtras, nb: Newmark) -> Self {
        let n = basis.n_modes();
        let damp: Vec<f64> = (0..n)
            .map(|i| 2.0 * basis.zeta[i] * basis.omega[i])
            .collect();
        let implicit = (!extras.explicit && !extras.is_empty()).then(|| {
            let mut m = diagonal_matrices(basis, &damp);
            add_extras(&mut m, extras);
            m
        });
        let lags = extras
            .lags
            .iter()
            .map(|l| {
                let h = 0.5 * l.decay * nb.dt;
                let mut c2e = DMat::zeros(n, n);
                c2e.add_scaled(0.5 * nb.dt / (1.0 + h), &l.input);
                Lag {
                    c1: (1.0 - h) / (1.0 + h),
                    c2e,
                }
            })
            .collect::<Vec<Lag>>();
        let lag_gain = (!lags.is_empty()).then(|| {
            let mut g = DMat::zeros(n, n);
            for lag in &lags {
                g.add_scaled(1.0, &lag.c2e);
            }
            g
        });
        Self {
            n,
            nb,
            damp,
            implicit,
            extras,
            lags,
            lag_gain,
        }
    }

    /// True when the implicit mass matrix is not the identity.
    pub fn has_added_mass(&self) -> bool {
        self.implicit.is_some() && self.extras.m.is_some()
    }

    /// The matrices of the effective matrix, diagonal ones included (for the monolithic
    /// assembly).
    pub fn matrices(&self, basis: &ModalBasis) -> Matrices {
        match &self.implicit {
            Some(m) => m.clone(),
            None => diagonal_matrices(basis, &self.damp),
        }
    }

    pub fn n_lags(&self) -> usize {
        self.lags.len()
    }

    /// The physical matrices I + m, diag(2ζω) + c, diag(ω²) + k (whatever the discretisation).
    pub fn physical(&self, basis: &ModalBasis) -> Matrices {
        let mut m = diagonal_matrices(basis, &self.damp);
        add_extras(&mut m, self.extras);
        m
    }

    /// The effective matrix K + a₀M + a₁C − a₁Σ c2_l E_l of the implicit step (N×N); None when
    /// it is diagonal.
    pub fn effective(&self) -> Option<DMat> {
        let m = self.implicit.as_ref()?;
        let mut keff = m.stiffness.clone();
        keff.add_scaled(self.nb.a1, &m.damping);
        keff.add_scaled(self.nb.a0, &m.mass);
        self.add_lag_effective(&mut keff);
        Some(keff)
    }

    /// Adds −a₁G = −a₁Σ c2_l E_l to the leading N×N block of `keff` (implicit lags only).
    pub fn add_lag_effective(&self, keff: &mut DMat) {
        let Some(g) = self.lag_gain.as_ref().filter(|_| !self.extras.explicit) else {
            return;
        };
        for i in 0..self.n {
            for j in 0..self.n {
                keff[(i, j)] -= self.nb.a1 * g[(i, j)];
            }
        }
    }

    /// Adds the lag history Σ_l c1_l y_l + G (q̇₀ − h_c) to `rhs` (implicit lags only); `tmp`
    /// (N) is scratch.
    pub fn add_lag_history(
        &self,
        y: &[f64],
        qd0: &[f64],
        cpart: &[f64],
        tmp: &mut [f64],
        rhs: &mut [f64],
    ) {
        let Some(g) = self.lag_gain.as_ref().filter(|_| !self.extras.explicit) else {
            return;
        };
        let n = self.n;
        for i in 0..n {
            tmp[i] = qd0[i] - cpart[i];
        }
        for (l, lag) in self.lags.iter().enumerate() {
            let yl = &y[l * n..(l + 1) * n];
            for i in 0..n {
                rhs[i] += lag.c1 * yl[i];
            }
        }
        mul_add(g, &tmp[..n], &mut rhs[..n]);
    }

    /// Adds the explicit extra load −m q̈₀ − c q̇₀ − k q₀ + Σ y_l,₀ to `out` (explicit extras
    /// only); `tmp` (N) is scratch.
    #[inline]
    pub fn add_explicit_load(
        &self,
        state: (&[f64], &[f64], &[f64]),
        y: &[f64],
        tmp: &mut [f64],
        out: &mut [f64],
    ) {
        if self.extras.explicit {
            self.explicit_load(state, y, tmp, out);
        }
    }

    /// The body of `add_explicit_load`, out of line so that the windless step stays compact.
    #[inline(never)]
    fn explicit_load(
        &self,
        (q, qd, qdd): (&[f64], &[f64], &[f64]),
        y: &[f64],
        tmp: &mut [f64],
        out: &mut [f64],
    ) {
        let n = self.n;
        let e = self.extras;
        for (mat, x) in [(&e.m, qdd), (&e.c, qd), (&e.k, q)] {
            if let Some(mat) = mat {
                tmp[..n].iter_mut().for_each(|v| *v = 0.0);
                mul_add(mat, x, &mut tmp[..n]);
                for i in 0..n {
                    out[i] -= tmp[i];
                }
            }
        }
        for l in 0..self.lags.len() {
            for i in 0..n {
                out[i] += y[l * n + i];
            }
        }
    }

    /// Advances the lag states over the step: y_l ← c1_l y_l + c2_l E_l (q̇₀ + q̇₁); `tmp` (N)
    /// is scratch.
    #[inline]
    pub fn advance_lags(&self, y: &mut [f64], qd0: &[f64], qd1: &[f64], tmp: &mut [f64]) {
        if !self.lags.is_empty() {
            self.advance(y, qd0, qd1, tmp);
        }
    }

    /// The body of `advance_lags`, out of line so that the windless step stays compact.
    #[inline(never)]
    fn advance(&self, y: &mut [f64], qd0: &[f64], qd1: &[f64], tmp: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            tmp[i] = qd0[i] + qd1[i];
        }
        for (l, lag) in self.lags.iter().enumerate() {
            let yl = &mut y[l * n..(l + 1) * n];
            for v in yl.iter_mut() {
                *v *= lag.c1;
            }
            mul_add(&lag.c2e, &tmp[..n], yl);
        }
    }
}

/// The implicit step with dense extras as the partitioned step runs it. With the lag inputs
/// w_l = a₁c2_l E_l q of the displacement (γ = ½, β = ¼: q̇₀ − h_c = −a₁q₀ and
/// q̇₀ + q̇₁ = a₁(q₁ − q₀)) the equations of the module comment read
///   q₁ = K_eff⁻¹ [Q + M h_m + C h_c + Σ_l (c1_l y_l,₀ − w_l,₀)],   y_l,₁ = c1_l y_l,₀ + w_l,₁ − w_l,₀,
/// the same to round-off. Per step: one product [M | C]·(h_m, h_c) (C h_c alone without added
/// mass), per coupling pass one with K_eff⁻¹ (of the whole right-hand side: no separate
/// history solve), and after the step the stacked lag inputs times q₁; w_l,₀ is the product of
/// the step before (the same vector, so the same bits) and is recomputed only for a state whose
/// q it was not formed from. That is 2 + L + passes N² products a step, against 4 + L + passes
/// in the form of the module comment (`Modal::add_lag_history`, `Modal::advance_lags`, kept for
/// the monolithic and rail steps). The matrices are built once per run, rows zero-padded to a
/// multiple of eight for [`fused_mul_add`].
#[derive(Debug)]
pub struct DenseStep {
    n: usize,
    ld: usize,
    isa: Fused,
    /// K_eff⁻¹ (N × ld).
    inverse: Vec<f64>,
    /// [M | C] (N × 2ld), or C (N × ld) without added mass.
    history: Vec<f64>,
    added_mass: bool,
    /// a₁c2_l E_l of every lag, stacked (L·N × ld), and c1_l.
    lag_input: Vec<f64>,
    c1: Vec<f64>,
    /// (h_m, h_c) or h_c, padded; the step's constant right-hand side (N); the right-hand side
    /// of a pass (ld).
    hx: Vec<f64>,
    rhs: Vec<f64>,
    v: Vec<f64>,
    /// w of `w_of` (L·N), the end of the step's w, and a padded copy of the displacement w was
    /// formed from.
    w: Vec<f64>,
    w1: Vec<f64>,
    w_of: Vec<f64>,
}

impl DenseStep {
    /// None when the effective matrix is diagonal (no extras, or explicit ones).
    pub fn new(modal: &Modal, isa: Fused) -> Result<Option<Self>> {
        let (Some(keff), Some(m)) = (modal.effective(), modal.implicit.as_ref()) else {
            return Ok(None);
        };
        let n = modal.n;
        let ld = padded(n);
        let lu = Lu::new(&keff).map_err(|e| anyhow::anyhow!("the modal effective matrix: {e}"))?;
        let mut inverse = vec![0.0; n * ld];
        let (mut col, mut work) = (vec![0.0; n], vec![0.0; n]);
        for j in 0..n {
            col.iter_mut().for_each(|v| *v = 0.0);
            col[j] = 1.0;
            lu.solve_in_place(&mut col, &mut work);
            for i in 0..n {
                inverse[i * ld + j] = col[i];
            }
        }
        let added_mass = modal.has_added_mass();
        let history = if added_mass {
            side_by_side(&[&m.mass, &m.damping], ld)
        } else {
            side_by_side(&[&m.damping], ld)
        };
        let a1 = modal.nb.a1;
        let lag_input = modal
            .lags
            .iter()
            .flat_map(|l| {
                let mut e = DMat::zeros(n, n);
                e.add_scaled(a1, &l.c2e);
                side_by_side(&[&e], ld)
            })
            .collect();
        let nl = modal.lags.len() * n;
        Ok(Some(Self {
            n,
            ld,
            isa,
            inverse,
            hx: vec![0.0; history.len() / n.max(1)],
            history,
            added_mass,
            lag_input,
            c1: modal.lags.iter().map(|l| l.c1).collect(),
            rhs: vec![0.0; n],
            v: vec![0.0; ld],
            w: vec![f64::NAN; nl],
            w1: vec![0.0; nl],
            // NaN: no displacement yet (the padding stays zero)
            w_of: (0..ld)
                .map(|i| if i < n { f64::NAN } else { 0.0 })
                .collect(),
        }))
    }

    /// Runs the given build of the products (at most `Fused::detect()`).
    pub fn set_isa(&mut self, isa: Fused) {
        self.isa = isa.min(Fused::detect());
    }

    /// The step's constant right-hand side M h_m + C h_c + Σ_l (c1_l y_l,₀ − w_l,₀) from the
    /// displacement q and lag states y at its start and its history terms h_m, h_c.
    #[inline(never)]
    pub fn history(&mut self, q: &[f64], y: &[f64], hm: &[f64], hc: &[f64]) {
        let (n, ld) = (self.n, self.ld);
        let same = || {
            q.iter()
                .zip(&self.w_of)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        };
        if !self.c1.is_empty() && !same() {
            self.w_of[..n].copy_from_slice(q);
            self.w.iter_mut().for_each(|v| *v = 0.0);
            fused_mul_add(self.isa, &self.lag_input, &self.w_of, &mut self.w);
        }
        if self.added_mass {
            self.hx[..n].copy_from_slice(hm);
            self.hx[ld..ld + n].copy_from_slice(hc);
            self.rhs.iter_mut().for_each(|v| *v = 0.0);
        } else {
            self.hx[..n].copy_from_slice(hc);
            self.rhs.copy_from_slice(hm);
        }
        fused_mul_add(self.isa, &self.history, &self.hx, &mut self.rhs);
        for (l, &c1) in self.c1.iter().enumerate() {
            let (yl, wl) = (&y[l * n..(l + 1) * n], &self.w[l * n..(l + 1) * n]);
            for i in 0..n {
                self.rhs[i] += c1 * yl[i] - wl[i];
            }
        }
    }

    /// The end-of-step displacement q₁ = K_eff⁻¹ (f + the history right-hand side) under modal
    /// loads `f`.
    #[inline(never)]
    pub fn solve(&mut self, f: &[f64], q1: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            self.v[i] = self.rhs[i] + f[i];
        }
        q1.iter_mut().for_each(|v| *v = 0.0);
        fused_mul_add(self.isa, &self.inverse, &self.v, &mut q1[..n]);
    }

    /// Advances the lag states over the step to the end displacement q₁:
    /// y_l ← c1_l y_l + w_l(q₁) − w_l(q₀).
    #[inline(never)]
    pub fn advance_lags(&mut self, y: &mut [f64], q1: &[f64]) {
        if self.c1.is_empty() {
            return;
        }
        let n = self.n;
        self.w_of[..n].copy_from_slice(q1);
        self.w1.iter_mut().for_each(|v| *v = 0.0);
        fused_mul_add(self.isa, &self.lag_input, &self.w_of, &mut self.w1);
        for (l, &c1) in self.c1.iter().enumerate() {
            let r = l * n..(l + 1) * n;
            for ((yl, a), b) in y[r.clone()]
                .iter_mut()
                .zip(&self.w1[r.clone()])
                .zip(&self.w[r])
            {
                *yl = c1 * *yl + (a - b);
            }
        }
        std::mem::swap(&mut self.w, &mut self.w1);
    }
}

/// The rows of the N×N blocks side by side, each zero-padded to ld (N × blocks·ld, row-major).
fn side_by_side(blocks: &[&DMat], ld: usize) -> Vec<f64> {
    let n = blocks[0].n_rows;
    let width = blocks.len() * ld;
    let mut out = vec![0.0; n * width];
    for i in 0..n {
        for (b, m) in blocks.iter().enumerate() {
            out[i * width + b * ld..i * width + b * ld + m.n_cols]
                .copy_from_slice(&m.data[i * m.n_cols..(i + 1) * m.n_cols]);
        }
    }
    out
}

/// y += A x ([`kernels::mul_add_wide`](super::kernels::mul_add_wide): eight partial sums per
/// row, in the AVX2 build when the CPU has it, so the N² products of the extras path
/// vectorise wherever they are called from).
#[inline]
pub fn mul_add(a: &DMat, x: &[f64], y: &mut [f64]) {
    super::kernels::mul_add_wide(&a.data, &x[..a.n_cols], &mut y[..a.n_rows]);
}

/// I, diag(2ζω), diag(ω²).
fn diagonal_matrices(basis: &ModalBasis, damp: &[f64]) -> Matrices {
    let n = basis.n_modes();
    let mut damping = DMat::zeros(n, n);
    let mut stiffness = DMat::zeros(n, n);
    for i in 0..n {
        damping[(i, i)] = damp[i];
        stiffness[(i, i)] = basis.omega[i] * basis.omega[i];
    }
    Matrices {
        mass: DMat::identity(n),
        damping,
        stiffness,
    }
}

fn add_extras(m: &mut Matrices, e: &ModalExtras) {
    for (a, b) in [
        (&mut m.mass, &e.m),
        (&mut m.damping, &e.c),
        (&mut m.stiffness, &e.k),
    ] {
        if let Some(b) = b {
            a.add_scaled(1.0, b);
        }
    }
}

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

use super::newmark::Newmark;
use super::ModalExtras;
use crate::bridge::ModalBasis;
use crate::linalg::DMat;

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

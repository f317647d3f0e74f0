//! Roger's rational function approximation of the transfer matrix Q(K) for the time domain:
//!
//! ```text
//! Q(p) ≈ A₀ + A₁ p + A₂ p² + Σ_l A_{l+2} p/(p + d_l),   p = iK (reduced Laplace variable)
//! ```
//!
//! with given poles d_l > 0 (in K units), fitted entry by entry by linear least squares on the
//! real and imaginary parts at `points` reduced frequencies uniformly spaced over `fit_k`
//! (unweighted). A₂ = 0 without added mass. In the time domain p ↔ (B/U) d/dt, so each lag
//! becomes first-order states ψ̇_l = −(d_l U/B) ψ_l + A_{l+2} ẋ (docs/wind.md, Reference numbers).
//!
//! The fit reports, per entry, max_K |Q_fit − Q| / max_K |Q| on its grid; above 5 % it warns.
//! Defaults (2 lags d = 0.091, 0.6, added mass, K ∈ [0.05, 3], 120 points) reproduce the errors
//! of docs/wind.md, Reference numbers for the flat plate: 0.35, 1.83, 0.56, 2.32 % (Lh, Lα, Mh, Mα).

use crate::shared::error::KeyError;
use anyhow::{bail, Result};
use faer::linalg::solvers::SolveLstsq;
use faer::Mat;
use rustfft::num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::section::Mat3;
use super::thin_airfoil::Transfer;

/// Fit error above which the fit warns (relative to max |Q| of the entry).
pub const WARN_ERROR: f64 = 0.05;

/// Entry names for reports, rows (L, D, M) × columns (h, p, α).
pub const ENTRY_NAMES: [[&str; 3]; 3] =
    [["Lh", "Lp", "La"], ["Dh", "Dp", "Da"], ["Mh", "Mp", "Ma"]];

/// How to fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RfaSpec {
    /// Poles d_l (K units), positive and distinct; default [0.091, 0.6] (R. T. Jones).
    pub lags: Vec<f64>,
    /// Fit range [K_min, K_max]; default [0.05, 3].
    pub fit_k: [f64; 2],
    /// Fit A₂ (added mass); default true. Without it U_F of the Great Belt section comes out
    /// 6.8 % low (docs/wind.md, Reference numbers).
    pub added_mass: bool,
    /// Number of fit points; default 120.
    pub points: usize,
}

impl Default for RfaSpec {
    fn default() -> Self {
        Self {
            lags: vec![0.091, 0.6],
            fit_k: [0.05, 3.0],
            added_mass: true,
            points: 120,
        }
    }
}

impl RfaSpec {
    /// Checks the keys; messages name the key and the fix.
    pub fn validate(&self) -> Result<(), KeyError> {
        for (i, d) in self.lags.iter().enumerate() {
            if !(d.is_finite() && *d > 0.0) {
                return Err(KeyError::new(
                    "rfa",
                    format!("`rfa.lags[{i}]` = {d} must be a positive pole (K units, e.g. 0.091)"),
                ));
            }
            if self.lags[..i].iter().any(|e| (e - d).abs() <= 1e-9 * d) {
                return Err(KeyError::new(
                    "rfa",
                    format!("`rfa.lags` repeats the pole {d}: give distinct poles"),
                ));
            }
        }
        let [a, b] = self.fit_k;
        if !(a.is_finite() && b.is_finite() && a > 0.0 && b > a) {
            return Err(KeyError::new(
                "rfa",
                format!(
                    "`rfa.fit_k` = [{a}, {b}] must be an increasing range of positive reduced \
                     frequencies (e.g. [0.05, 3.0])"
                ),
            ));
        }
        let unknowns = self.unknowns();
        if self.points * 2 < unknowns + 1 || self.points < 2 {
            return Err(KeyError::new(
                "rfa",
                format!(
                    "`rfa.points` = {} is too few for {unknowns} coefficients per entry; use ≥ {}",
                    self.points,
                    unknowns.max(2) * 4
                ),
            ));
        }
        Ok(())
    }

    fn unknowns(&self) -> usize {
        2 + usize::from(self.added_mass) + self.lags.len()
    }

    /// The fit grid.
    pub fn grid(&self) -> Vec<f64> {
        let [a, b] = self.fit_k;
        let n = self.points;
        (0..n)
            .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
            .collect()
    }
}

/// A fitted rational approximation.
#[derive(Debug, Clone, PartialEq)]
pub struct Rfa {
    pub spec: RfaSpec,
    /// A₀, A₁, A₂ (zero without added mass), then A_{l+2} per lag.
    pub terms: Vec<Mat3>,
    /// Per entry: max error / max |Q| on the grid; None where Q is identically zero.
    pub errors: [[Option<f64>; 3]; 3],
}

impl Rfa {
    /// Fits Q(K) (given as a function of K) with `spec`.
    pub fn fit(spec: &RfaSpec, q: impl Fn(f64) -> Transfer) -> Result<Rfa> {
        spec.validate()
            .map_err(|e| anyhow::anyhow!("[wind.deck] {e}"))?;
        let ks = spec.grid();
        let np = ks.len();
        let qs: Vec<Transfer> = ks.iter().map(|&k| q(k)).collect();
        // basis functions of p = iK: 1, p, [p²], p/(p + d_l)
        let basis = |k: f64| -> Vec<Complex64> {
            let p = Complex64::new(0.0, k);
            let mut b = vec![Complex64::new(1.0, 0.0), p];
            if spec.added_mass {
                b.push(p * p);
            }
            b.extend(spec.lags.iter().map(|&d| p / (p + d)));
            b
        };
        let nu = spec.unknowns();
        let a = Mat::<f64>::from_fn(2 * np, nu, |r, c| {
            let v = basis(ks[r % np])[c];
            if r < np {
                v.re
            } else {
                v.im
            }
        });
        let rhs = Mat::<f64>::from_fn(2 * np, 9, |r, e| {
            let v = qs[r % np][e / 3][e % 3];
            if r < np {
                v.re
            } else {
                v.im
            }
        });
        let x = a.qr().solve_lstsq(&rhs);
        let mut terms = vec![[[0.0; 3]; 3]; 3 + spec.lags.len()];
        let mut errors = [[None; 3]; 3];
        for e in 0..9 {
            let (i, j) = (e / 3, e % 3);
            let qmax = qs.iter().map(|m| m[i][j].norm()).fold(0.0, f64::max);
            if qmax == 0.0 {
                continue;
            }
            let coef: Vec<f64> = (0..nu).map(|c| x[(c, e)]).collect();
            if coef.iter().any(|v| !v.is_finite()) {
                bail!(
                    "the rational fit of entry {} failed (non-finite coefficients): check \
                     `rfa.lags` and `rfa.fit_k`",
                    ENTRY_NAMES[i][j]
                );
            }
            let mut c = 0;
            for (t, term) in terms.iter_mut().enumerate() {
                if t == 2 && !spec.added_mass {
                    continue;
                }
                term[i][j] = coef[c];
                c += 1;
            }
            let err = ks
                .iter()
                .zip(&qs)
                .map(|(&k, m)| {
                    (basis(k)
                        .iter()
                        .zip(&coef)
                        .map(|(b, c)| b * c)
                        .sum::<Complex64>()
                        - m[i][j])
                        .norm()
                })
                .fold(0.0, f64::max);
            errors[i][j] = Some(err / qmax);
        }
        Ok(Rfa {
            spec: spec.clone(),
            terms,
            errors,
        })
    }

    pub fn a0(&self) -> &Mat3 {
        &self.terms[0]
    }
    pub fn a1(&self) -> &Mat3 {
        &self.terms[1]
    }
    pub fn a2(&self) -> &Mat3 {
        &self.terms[2]
    }
    /// A_{l+2}, the numerator of lag l.
    pub fn lag(&self, l: usize) -> &Mat3 {
        &self.terms[3 + l]
    }

    /// The approximation at p = iK.
    pub fn eval(&self, k: f64) -> Transfer {
        let p = Complex64::new(0.0, k);
        let mut f = vec![Complex64::new(1.0, 0.0), p, p * p];
        f.extend(self.spec.lags.iter().map(|&d| p / (p + d)));
        std::array::from_fn(|i| {
            std::array::from_fn(|j| f.iter().zip(&self.terms).map(|(f, t)| f * t[i][j]).sum())
        })
    }

    /// The largest entry error.
    pub fn max_error(&self) -> f64 {
        self.errors
            .iter()
            .flatten()
            .flatten()
            .fold(0.0, |a, &b| a.max(b))
    }

    /// "Lh 0.35 %, La 1.83 %, …" over the fitted entries.
    pub fn error_summary(&self) -> String {
        let mut parts = Vec::new();
        for i in 0..3 {
            for j in 0..3 {
                if let Some(e) = self.errors[i][j] {
                    parts.push(format!("{} {:.2} %", ENTRY_NAMES[i][j], 100.0 * e));
                }
            }
        }
        parts.join(", ")
    }

    /// Warnings for entries fitted worse than [`WARN_ERROR`].
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        for i in 0..3 {
            for j in 0..3 {
                if let Some(e) = self.errors[i][j].filter(|e| *e > WARN_ERROR) {
                    w.push(format!(
                        "the rational approximation of Q_{} errs by {:.1} % of its maximum on \
                         K ∈ [{}, {}] (above {:.0} %): add a lag, enable `rfa.added_mass` or \
                         narrow `rfa.fit_k`",
                        ENTRY_NAMES[i][j],
                        100.0 * e,
                        self.spec.fit_k[0],
                        self.spec.fit_k[1],
                        100.0 * WARN_ERROR
                    ));
                }
            }
        }
        w
    }
}

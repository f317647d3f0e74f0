//! The deck aerodynamics of a scenario on its modal basis: the model choice, the section, the
//! flutter derivatives, the admittance and the rational fit, projected on the load grid once
//! ([`DeckAero`]); and, per mean wind speed, the static solution with its aerostatic stiffness and
//! the self-excited modal matrices of the chosen model ([`WindState`]).
//!
//! Modal equations (mass-normalised modes, Ω = diag ω_n, D = diag 2ζ_nω_n):
//!
//! ```text
//! q̈ + D q̇ + Ω² q = Q̄ + Q_b(t) + Q_se + Q_contact
//! Q_se = M_a q̈ + C_a q̇ + K_a q + Σ_l y_l,   ẏ_l = −λ_l y_l + E_l q̇
//! ```
//!
//! acting on the motion about the static state q̄ (the self-excited forces are the
//! linearisation about it). With the rational fit (models `lu`, `mbm`), for T = diag(1/B, 1/B, 1)
//! and S = diag(1, 1, B): K_a = qB Σ_j w_j Ψ_jᵀ S A₀ T Ψ_j, C_a = qB (B/U) Σ … A₁ …,
//! M_a = qB (B/U)² Σ … A₂ …, E_l = qB Σ … A_{l+2} … and λ_l = d_l U/B (docs/wind.md, Physics and numerics;
//! here qB is folded into E_l). `mqs`: column n of K_a and C_a from the exact Q(K_n), K_n = Bω_n/U
//! (real part, and imaginary part over ω_n). `lqs` (and the linearisation of `qs`): the
//! quasi-steady A₀, A₁ of [`Section::quasi_steady_matrices`] at each station's mean angle.

use anyhow::{anyhow, bail, Result};
use serde::{Deserialize, Serialize};

use crate::bridge::ModalBasis;
use crate::linalg::{DMat, Lu};

use super::admittance::Admittance;
use super::coefficients::Coefficients;
use super::derivatives::FlutterDerivatives;
use super::grid::{EntryMatrices, LoadGrid, A};
use super::rfa::{Rfa, RfaSpec};
use super::section::{Mat3, Section};
use super::thin_airfoil::Transfer;

/// Seed 001's aerodynamic model set (docs/wind.md, Model set) plus `buffeting`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Model {
    /// No deck wind loads.
    None,
    /// The mean (static) wind load only.
    Static,
    /// Static + buffeting, no self-excited forces.
    Buffeting,
    /// Linear quasi-steady: buffeting with χ = 1 and constant aero damping/stiffness from the
    /// static coefficients' slopes.
    Lqs,
    /// Nonlinear quasi-steady, station-wise, from the relative wind and the deck state.
    Qs,
    /// Modified quasi-steady: frequency-independent matrices from the flutter derivatives at the
    /// structural frequencies.
    Mqs,
    /// Modified buffeting model: `lu` without aerodynamic coupling (H₂*, H₃*, H₅*, H₆* = 0).
    Mbm,
    /// Linear unsteady: flutter derivatives through the rational approximation (lag states and
    /// added mass), with admittance. Default.
    #[default]
    Lu,
}

impl Model {
    pub fn as_str(self) -> &'static str {
        match self {
            Model::None => "none",
            Model::Static => "static",
            Model::Buffeting => "buffeting",
            Model::Lqs => "lqs",
            Model::Qs => "qs",
            Model::Mqs => "mqs",
            Model::Mbm => "mbm",
            Model::Lu => "lu",
        }
    }

    /// Turbulence acts on the deck.
    pub fn has_buffeting(self) -> bool {
        !matches!(self, Model::None | Model::Static)
    }

    /// The time domain uses the rational approximation.
    pub fn uses_rfa(self) -> bool {
        matches!(self, Model::Lu | Model::Mbm)
    }

    /// The model is quasi-steady (no admittance, no flutter derivatives).
    pub fn is_quasi_steady(self) -> bool {
        matches!(self, Model::Lqs | Model::Qs)
    }
}

/// How the static wind state is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StaticSolve {
    /// (Ω² − K_st) q̄ = Q̄ with the coefficients and slopes at α₀. Default.
    #[default]
    Linear,
    /// Newton on the station-wise C(α₀ + α_j(q̄)).
    Nonlinear,
}

/// Everything the deck aerodynamics needs, as plain data.
#[derive(Debug, Clone, PartialEq)]
pub struct DeckSpec {
    pub model: Model,
    pub section: Section,
    pub derivatives: FlutterDerivatives,
    pub admittance: Admittance,
    pub rfa: RfaSpec,
    pub static_solve: StaticSolve,
}

/// Self-excited modal terms: Q_se = m q̈ + c q̇ + k q + Σ y_l, ẏ_l = −decay_l y_l + input_l q̇
/// (module doc; the solver's extras are their negatives for m, c, k and the lags as they are).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AeroMatrices {
    pub m: Option<DMat>,
    pub c: Option<DMat>,
    pub k: Option<DMat>,
    pub lags: Vec<AeroLag>,
}

/// One lag term: decay λ_l (1/s) and input matrix (N×N, qB folded in).
#[derive(Debug, Clone, PartialEq)]
pub struct AeroLag {
    pub decay: f64,
    pub input: DMat,
}

impl AeroMatrices {
    pub fn is_empty(&self) -> bool {
        self.m.is_none() && self.c.is_none() && self.k.is_none() && self.lags.is_empty()
    }
}

/// The deck aerodynamics of a scenario at one mean speed.
#[derive(Debug, Clone)]
pub struct WindState {
    /// Mean speed at the deck U (m/s).
    pub speed: f64,
    /// Coefficients and slopes per load point at its mean angle α₀ + ᾱ_j (B reference).
    pub stations: Vec<Coefficients>,
    /// Static modal coordinates q̄.
    pub q_static: Vec<f64>,
    /// Static modal load at q̄ (N·m per unit modal coordinate).
    pub static_load: Vec<f64>,
    /// Aerostatic stiffness K_st at q̄ (N×N): the static load's derivative.
    pub k_static: DMat,
    /// Newton iterations of the nonlinear static solution (0 for the linear one).
    pub static_iterations: usize,
    /// The self-excited terms of the model (empty for none/static/buffeting).
    pub self_excited: AeroMatrices,
}

/// The deck aerodynamics on a modal basis and load grid (built once per scenario).
#[derive(Debug, Clone)]
pub struct DeckAero {
    pub spec: DeckSpec,
    pub grid: LoadGrid,
    pub entries: EntryMatrices,
    /// ω_n (rad/s) and ζ_n of the basis.
    pub omega: Vec<f64>,
    pub zeta: Vec<f64>,
    /// The rational fit (models `lu` and `mbm`; see [`DeckAero::fit_rfa`] for the others).
    pub rfa: Option<Rfa>,
}

impl DeckAero {
    /// Checks the spec against the model, fits the rational approximation when the model uses
    /// it and projects the load grid.
    pub fn new(mut spec: DeckSpec, basis: &ModalBasis, grid: LoadGrid) -> Result<Self> {
        let s = &spec.section;
        for (key, v) in [("width_m", s.width), ("air_density", s.air_density)] {
            if !(v.is_finite() && v > 0.0) {
                bail!("[wind.deck] `{key}` = {v} must be positive");
            }
        }
        if s.drag_reference == super::section::DragReference::D && !(s.depth > 0.0) {
            bail!("[wind.deck] drag_reference = \"D\" needs a positive `depth_m`");
        }
        let (lo, hi) = s.coefficients.range();
        if s.mean_angle < lo || s.mean_angle > hi {
            bail!(
                "[wind.deck] `mean_angle_deg` = {:.3}° is outside the coefficient table \
                 ({:.3}° to {:.3}°): extend the table",
                s.mean_angle.to_degrees(),
                lo.to_degrees(),
                hi.to_degrees()
            );
        }
        if spec.model.is_quasi_steady() && !spec.admittance.is_unity() {
            bail!(
                "[wind.deck] `admittance` = {} is not part of model \"{}\" (quasi-steady, χ = 1): \
                 remove it, or use model = \"lu\"",
                spec.admittance.describe(),
                spec.model.as_str()
            );
        }
        if grid.n_modes != basis.n_modes() {
            bail!(
                "the load grid has {} modes, the basis {}",
                grid.n_modes,
                basis.n_modes()
            );
        }
        spec.derivatives.mbm = spec.model == Model::Mbm;
        let entries = grid.entry_matrices(spec.section.width);
        let mut aero = Self {
            spec,
            grid,
            entries,
            omega: basis.omega.clone(),
            zeta: basis.zeta.clone(),
            rfa: None,
        };
        if aero.spec.model.uses_rfa() {
            aero.rfa = Some(aero.fit_rfa()?);
        }
        Ok(aero)
    }

    pub fn n_modes(&self) -> usize {
        self.omega.len()
    }

    /// Fits the rational approximation to the deck's flutter derivatives.
    pub fn fit_rfa(&self) -> Result<Rfa> {
        Rfa::fit(&self.spec.rfa, |k| self.spec.derivatives.transfer(k))
    }

    /// The modal aerodynamic transfer matrix qB Σ_ab Q_ab(K) E_ab at speed U and K = Bω/U,
    /// (real, imaginary) parts.
    pub fn modal_transfer(&self, speed: f64, q: &Transfer) -> (DMat, DMat) {
        let qb = self.spec.section.dynamic_pressure(speed) * self.spec.section.width;
        let re: Mat3 = std::array::from_fn(|a| std::array::from_fn(|b| qb * q[a][b].re));
        let im: Mat3 = std::array::from_fn(|a| std::array::from_fn(|b| qb * q[a][b].im));
        (self.entries.combine(&re), self.entries.combine(&im))
    }

    /// Static modal load Σ_j w_j Ψ_jᵀ F̄(α_j) at angles α_j (rad, total).
    fn static_load(&self, speed: f64, alpha: &[f64]) -> Vec<f64> {
        self.grid
            .project_load(|j| self.spec.section.static_force(speed, alpha[j]))
    }

    /// Aerostatic stiffness at station coefficients.
    fn static_stiffness(&self, speed: f64, stations: &[Coefficients]) -> DMat {
        let s = &self.spec.section;
        let mut k = self
            .grid
            .project_matrix(s.width, |j| Section::static_stiffness(&stations[j]));
        scale(&mut k, s.dynamic_pressure(speed) * s.width);
        k
    }

    fn omega2_minus(&self, k: &DMat) -> DMat {
        let mut m = k.clone();
        scale(&mut m, -1.0);
        for (n, w) in self.omega.iter().enumerate() {
            m[(n, n)] += w * w;
        }
        m
    }

    /// The linear torsional divergence speed (m/s): the smallest U at which Ω² − K_st(U) with
    /// the slopes at α₀ becomes singular (K_st ∝ U²); None when the slopes never soften it.
    pub fn divergence_speed(&self) -> Result<Option<f64>> {
        let s = &self.spec.section;
        let c0 = s.coefficients_at(s.mean_angle);
        // K_st(U) = U² K̂; divergence where Ω⁻² K̂ has the eigenvalue 1/U².
        let mut kh = self
            .grid
            .project_matrix(s.width, |_| Section::static_stiffness(&c0));
        scale(&mut kh, 0.5 * s.air_density * s.width);
        let n = self.n_modes();
        let m =
            faer::Mat::<f64>::from_fn(n, n, |i, j| kh[(i, j)] / (self.omega[i] * self.omega[i]));
        let ev = m
            .eigenvalues()
            .map_err(|e| anyhow!("divergence eigenvalues failed: {e:?}"))?;
        let scale_ev = ev.iter().map(|v| v.norm()).fold(0.0, f64::max);
        Ok(ev
            .iter()
            .filter(|v| v.re > 1e-12 * scale_ev && v.im.abs() <= 1e-9 * scale_ev.max(1e-300))
            .map(|v| 1.0 / v.re.sqrt())
            .fold(None, |a: Option<f64>, u| Some(a.map_or(u, |a| a.min(u)))))
    }

    /// The deck aerodynamics at mean speed U (m/s): static solution and self-excited terms.
    pub fn at(&self, speed: f64) -> Result<WindState> {
        if !(speed.is_finite() && speed > 0.0) {
            bail!("the mean wind speed must be positive, got {speed} m/s");
        }
        let s = &self.spec.section;
        let np = self.grid.len();
        let nm = self.n_modes();
        let model = self.spec.model;
        let mut alpha = vec![s.mean_angle; np];
        let mut stations = vec![s.coefficients_at(s.mean_angle); np];
        let (mut q_static, mut static_load, mut k_static, mut iterations) =
            (vec![0.0; nm], vec![0.0; nm], DMat::zeros(nm, nm), 0);
        if model != Model::None {
            static_load = self.static_load(speed, &alpha);
            k_static = self.static_stiffness(speed, &stations);
            q_static = solve(&self.omega2_minus(&k_static), &static_load).map_err(|e| {
                anyhow!(
                    "no static wind state at U = {speed} m/s: Ω² − K_st is singular ({e}); the \
                     deck is at its divergence speed"
                )
            })?;
            let nonlinear = self.spec.static_solve == StaticSolve::Nonlinear || model == Model::Qs;
            if nonlinear {
                let scale_q = static_load.iter().map(|v| v.abs()).fold(0.0, f64::max);
                loop {
                    for (j, a) in alpha.iter_mut().enumerate() {
                        *a = s.mean_angle + self.grid.motion(j, &q_static)[A];
                    }
                    stations = alpha.iter().map(|&a| s.coefficients_at(a)).collect();
                    static_load = self.static_load(speed, &alpha);
                    k_static = self.static_stiffness(speed, &stations);
                    let r: Vec<f64> = (0..nm)
                        .map(|n| self.omega[n] * self.omega[n] * q_static[n] - static_load[n])
                        .collect();
                    let rn = r.iter().map(|v| v.abs()).fold(0.0, f64::max);
                    if rn <= 1e-11 * scale_q.max(f64::MIN_POSITIVE) {
                        break;
                    }
                    if iterations == 50 {
                        bail!(
                            "the nonlinear static wind state at U = {speed} m/s did not converge \
                             in 50 Newton iterations (residual {rn:.3e}): the deck is near \
                             divergence, or the coefficient table is too coarse"
                        );
                    }
                    let dq = solve(&self.omega2_minus(&k_static), &r)
                        .map_err(|e| anyhow!("static Newton step at U = {speed} m/s: {e}"))?;
                    for (q, d) in q_static.iter_mut().zip(dq) {
                        *q -= d;
                    }
                    iterations += 1;
                }
                let (lo, hi) = s.coefficients.range();
                if let Some(j) = alpha.iter().position(|&a| a < lo || a > hi) {
                    bail!(
                        "the static wind state at U = {speed} m/s twists the deck to α = {:.3}° \
                         at X = {:.1} m, outside the coefficient table ({:.3}° to {:.3}°): \
                         extend the table",
                        alpha[j].to_degrees(),
                        self.grid.x[j],
                        lo.to_degrees(),
                        hi.to_degrees()
                    );
                }
            }
        }
        let self_excited = self.self_excited(speed, &stations)?;
        Ok(WindState {
            speed,
            stations,
            q_static,
            static_load,
            k_static,
            static_iterations: iterations,
            self_excited,
        })
    }

    /// The self-excited terms of the model at speed U for the given station coefficients.
    pub fn self_excited(&self, speed: f64, stations: &[Coefficients]) -> Result<AeroMatrices> {
        let s = &self.spec.section;
        let (b, qb) = (s.width, s.dynamic_pressure(speed) * s.width);
        let tu = b / speed;
        Ok(match self.spec.model {
            Model::None | Model::Static | Model::Buffeting => AeroMatrices::default(),
            Model::Lu | Model::Mbm => {
                let rfa = self.rfa.as_ref().expect("the rational fit of lu/mbm");
                rfa_matrices(&self.entries, rfa, speed, b, qb)
            }
            Model::Lqs | Model::Qs => {
                let mats: Vec<(Mat3, Mat3)> = stations
                    .iter()
                    .map(|c| s.quasi_steady_matrices(c))
                    .collect();
                let mut k = self.grid.project_matrix(b, |j| mats[j].0);
                let mut c = self.grid.project_matrix(b, |j| mats[j].1);
                scale(&mut k, qb);
                scale(&mut c, qb * tu);
                AeroMatrices {
                    m: None,
                    c: Some(c),
                    k: Some(k),
                    lags: vec![],
                }
            }
            Model::Mqs => {
                let nm = self.n_modes();
                let (mut k, mut c) = (DMat::zeros(nm, nm), DMat::zeros(nm, nm));
                for (n, &w) in self.omega.iter().enumerate() {
                    let (re, im) =
                        self.modal_transfer(speed, &self.spec.derivatives.transfer(b * w / speed));
                    for i in 0..nm {
                        k[(i, n)] = re[(i, n)];
                        c[(i, n)] = im[(i, n)] / w;
                    }
                }
                AeroMatrices {
                    m: None,
                    c: Some(c),
                    k: Some(k),
                    lags: vec![],
                }
            }
        })
    }
}

/// The modal terms of a rational fit at speed U.
pub fn rfa_matrices(
    entries: &EntryMatrices,
    rfa: &Rfa,
    speed: f64,
    width: f64,
    qb: f64,
) -> AeroMatrices {
    let tu = width / speed;
    let mut k = entries.combine(rfa.a0());
    scale(&mut k, qb);
    let mut c = entries.combine(rfa.a1());
    scale(&mut c, qb * tu);
    let m = rfa.spec.added_mass.then(|| {
        let mut m = entries.combine(rfa.a2());
        scale(&mut m, qb * tu * tu);
        m
    });
    let lags = rfa
        .spec
        .lags
        .iter()
        .enumerate()
        .map(|(l, &d)| {
            let mut e = entries.combine(rfa.lag(l));
            scale(&mut e, qb);
            AeroLag {
                decay: d / tu,
                input: e,
            }
        })
        .collect();
    AeroMatrices {
        m,
        c: Some(c),
        k: Some(k),
        lags,
    }
}

fn scale(m: &mut DMat, s: f64) {
    m.data.iter_mut().for_each(|v| *v *= s);
}

/// Solves A x = b.
fn solve(a: &DMat, b: &[f64]) -> Result<Vec<f64>> {
    let lu = Lu::new(a)?;
    let mut x = b.to_vec();
    let mut w = vec![0.0; b.len()];
    lu.solve_in_place(&mut x, &mut w);
    Ok(x)
}

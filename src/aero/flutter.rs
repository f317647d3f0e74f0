//! Aeroelastic stability: eigenvalues of the modal system with its self-excited terms, the flutter
//! speed by root bracketing, p-k iteration on the exact flutter derivatives, and the stability
//! check that runs before any simulation.
//!
//! State space (x = [q, q̇, y₁…y_L], each N long; [`super::deck`] for the terms):
//!
//! ```text
//! (I − M_a) q̈ = −(Ω² − K_a) q − (D − C_a) q̇ + Σ_l y_l,    ẏ_l = −λ_l y_l + E_l q̇
//! ```
//!
//! An eigenvalue s = σ + iω_d gives the frequency ω_d/2π (Hz) and the damping ratio −σ/|s|.
//! Lag states add real eigenvalues near −λ_l; static divergence shows as a real eigenvalue
//! crossing 0. The flutter speed U_F is the lowest U at which an oscillatory eigenvalue
//! (ω_d > 0) crosses into Re s > 0, bracketed on a list of speeds and refined by bisection.
//!
//! p-k: for each branch, s² x + s (D − A_I(K)/ω) x + (Ω² − A_R(K)) x = 0 with the modal transfer
//! matrix A(K) = A_R + iA_I of the exact derivatives at K = B·Im(s)/U, iterated until K is
//! consistent (nonlinear inverse iteration on s and x, with K refreshed each step); exact where
//! Re s = 0, hence its zero-damping crossing is the exact flutter speed.

use anyhow::{anyhow, Result};
use faer::linalg::solvers::Solve;
use faer::{c64, Mat};
use rustfft::num_complex::Complex64;

use super::deck::{AeroMatrices, DeckAero, WindState};
use crate::linalg::DMat;

/// Largest speed searched for a flutter or divergence onset (m/s).
pub const MAX_SEARCH_SPEED: f64 = 600.0;

/// An eigenvalue with its reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Root {
    pub s: Complex64,
}

impl Root {
    /// Damped frequency Im(s)/2π (Hz).
    pub fn frequency_hz(&self) -> f64 {
        self.s.im.abs() / (2.0 * std::f64::consts::PI)
    }
    /// −Re(s)/|s|.
    pub fn damping_ratio(&self) -> f64 {
        -self.s.re / self.s.norm()
    }
}

/// The continuous state matrix of the modal system with self-excited terms.
pub fn state_matrix(omega: &[f64], zeta: &[f64], se: &AeroMatrices) -> Result<Mat<f64>> {
    let n = omega.len();
    let nl = se.lags.len();
    let ns = (2 + nl) * n;
    // blocks of the acceleration equation before (I − M_a)⁻¹: [−K_s, −C_s, I…I]
    let mut rhs = Mat::<f64>::zeros(n, (1 + 1 + nl) * n);
    for i in 0..n {
        rhs[(i, i)] = -omega[i] * omega[i];
        rhs[(i, n + i)] = -2.0 * zeta[i] * omega[i];
        for l in 0..nl {
            rhs[(i, (2 + l) * n + i)] = 1.0;
        }
        for j in 0..n {
            if let Some(k) = &se.k {
                rhs[(i, j)] += k[(i, j)];
            }
            if let Some(c) = &se.c {
                rhs[(i, n + j)] += c[(i, j)];
            }
        }
    }
    let acc = match &se.m {
        None => rhs,
        Some(m) => {
            let me = Mat::<f64>::from_fn(n, n, |i, j| f64::from(i == j) - m[(i, j)]);
            me.partial_piv_lu().solve(&rhs)
        }
    };
    let mut a = Mat::<f64>::zeros(ns, ns);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
        for j in 0..(2 + nl) * n {
            a[(n + i, j)] = acc[(i, j)];
        }
    }
    for (l, lag) in se.lags.iter().enumerate() {
        let r0 = (2 + l) * n;
        for i in 0..n {
            a[(r0 + i, r0 + i)] = -lag.decay;
            for j in 0..n {
                a[(r0 + i, n + j)] = lag.input[(i, j)];
            }
        }
    }
    Ok(a)
}

/// Eigenvalues of [`state_matrix`].
pub fn eigenvalues(omega: &[f64], zeta: &[f64], se: &AeroMatrices) -> Result<Vec<Complex64>> {
    state_matrix(omega, zeta, se)?
        .eigenvalues()
        .map_err(|e| anyhow!("the aeroelastic eigenvalue problem failed: {e:?}"))
}

/// The largest real part among oscillatory eigenvalues (Im s > 1e-6·ω_ref).
pub fn max_oscillatory_real(ev: &[Complex64], omega_ref: f64) -> f64 {
    ev.iter()
        .filter(|s| s.im > 1e-6 * omega_ref)
        .map(|s| s.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The oscillatory eigenvalue with the largest real part.
pub fn critical_root(ev: &[Complex64], omega_ref: f64) -> Option<Root> {
    ev.iter()
        .filter(|s| s.im > 1e-6 * omega_ref)
        .max_by(|a, b| a.re.total_cmp(&b.re))
        .map(|&s| Root { s })
}

/// The lowest speed at which `g` (a growth rate, negative when stable) becomes positive:
/// bracketed on increasing `scan` speeds, then bisected to 1e-10 relative. None when g stays
/// negative on the scan.
pub fn onset_speed(scan: &[f64], mut g: impl FnMut(f64) -> Result<f64>) -> Result<Option<f64>> {
    let mut prev: Option<f64> = None;
    for &u in scan {
        if g(u)? > 0.0 {
            let Some(mut lo) = prev else {
                return Ok(Some(u));
            };
            let mut hi = u;
            while hi - lo > 1e-10 * hi {
                let mid = 0.5 * (lo + hi);
                if g(mid)? > 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return Ok(Some(0.5 * (lo + hi)));
        }
        prev = Some(u);
    }
    Ok(None)
}

/// The onset speed (m/s) of the scenario model's own time-domain system, linear about α₀: the
/// rational state space for `lu`/`mbm`, the constant matrices for `lqs`/`qs`/`mqs` (any real
/// part > 0 counts for those, as in [`analyse`]); None for models without self-excited forces
/// or without an onset up to [`MAX_SEARCH_SPEED`]. The scan starts at `speeds` (m/s).
pub fn flutter_speed(aero: &DeckAero, speeds: &[f64]) -> Result<Option<f64>> {
    use super::deck::Model;
    let model = aero.spec.model;
    if matches!(model, Model::None | Model::Static | Model::Buffeting) {
        return Ok(None);
    }
    let s = &aero.spec.section;
    let stations = vec![s.coefficients_at(s.mean_angle); aero.grid.len()];
    let omega_ref = aero.omega[0];
    let oscillatory_only = model.uses_rfa();
    onset_speed(&scan_speeds(speeds), |u| {
        let ev = eigenvalues(&aero.omega, &aero.zeta, &aero.self_excited(u, &stations)?)?;
        Ok(if oscillatory_only {
            max_oscillatory_real(&ev, omega_ref)
        } else {
            ev.iter().map(|s| s.re).fold(f64::NEG_INFINITY, f64::max)
        })
    })
}

/// Speeds to scan for an onset: the given ones, then steps of 5 % above the last up to
/// [`MAX_SEARCH_SPEED`].
pub fn scan_speeds(speeds: &[f64]) -> Vec<f64> {
    let mut s: Vec<f64> = speeds.iter().copied().filter(|u| *u > 0.0).collect();
    s.sort_by(f64::total_cmp);
    let mut u = s.last().copied().unwrap_or(1.0);
    while u < MAX_SEARCH_SPEED {
        u = (u * 1.05).min(MAX_SEARCH_SPEED);
        s.push(u);
    }
    s
}

/// A branch root of the p-k iteration with its mode vector.
#[derive(Debug, Clone)]
pub struct PkRoot {
    pub s: Complex64,
    pub x: Vec<Complex64>,
    /// Iterations to convergence.
    pub iterations: usize,
}

/// p-k on the deck's exact flutter derivatives.
pub struct Pk<'a> {
    aero: &'a DeckAero,
}

impl<'a> Pk<'a> {
    pub fn new(aero: &'a DeckAero) -> Self {
        Self { aero }
    }

    /// The structural root of branch n (U = 0).
    pub fn structural(&self, n: usize) -> PkRoot {
        let (w, z) = (self.aero.omega[n], self.aero.zeta[n]);
        let mut x = vec![Complex64::new(0.0, 0.0); self.aero.n_modes()];
        x[n] = Complex64::new(1.0, 0.0);
        PkRoot {
            s: Complex64::new(-z * w, w * (1.0 - z * z).sqrt()),
            x,
            iterations: 0,
        }
    }

    fn matrices(&self, speed: f64, omega: f64) -> (DMat, DMat) {
        let k = self.aero.spec.section.width * omega / speed;
        let (re, im) = self
            .aero
            .modal_transfer(speed, &self.aero.spec.derivatives.transfer(k));
        let n = self.aero.n_modes();
        let mut kt = re;
        let mut ct = im;
        for i in 0..n {
            for j in 0..n {
                kt[(i, j)] = -kt[(i, j)];
                ct[(i, j)] = -ct[(i, j)] / omega;
            }
            let w = self.aero.omega[i];
            kt[(i, i)] += w * w;
            ct[(i, i)] += 2.0 * self.aero.zeta[i] * w;
        }
        (kt, ct)
    }

    /// The p-k root at `speed` continued from `start`; None if it does not converge.
    pub fn solve(&self, speed: f64, start: &PkRoot) -> Option<PkRoot> {
        let n = self.aero.n_modes();
        let omega_floor = 1e-6 * self.aero.omega[0];
        let (mut s, mut x) = (start.s, start.x.clone());
        let norm = |v: &[Complex64]| v.iter().map(|c| c.norm_sqr()).sum::<f64>().sqrt();
        let nx = norm(&x);
        x.iter_mut().for_each(|c| *c /= nx);
        for it in 1..=200 {
            let (kt, ct) = self.matrices(speed, s.im.abs().max(omega_floor));
            let t = Mat::<c64>::from_fn(n, n, |i, j| {
                let d = if i == j {
                    s * s
                } else {
                    Complex64::new(0.0, 0.0)
                };
                d + s * ct[(i, j)] + kt[(i, j)]
            });
            let tx = Mat::<c64>::from_fn(n, 1, |i, _| {
                (0..n).map(|j| ct[(i, j)] * x[j]).sum::<Complex64>() + 2.0 * s * x[i]
            });
            let u = t.partial_piv_lu().solve(&tx);
            // s_new = s − (xᴴx)/(xᴴu), x ← u/|u|
            let xu: Complex64 = (0..n).map(|i| x[i].conj() * u[(i, 0)]).sum();
            if !(xu.norm() > 0.0) || !xu.re.is_finite() {
                return None;
            }
            let ds = Complex64::new(1.0, 0.0) / xu;
            s -= ds;
            let nu: f64 = (0..n).map(|i| u[(i, 0)].norm_sqr()).sum::<f64>().sqrt();
            for i in 0..n {
                x[i] = u[(i, 0)] / nu;
            }
            if !s.re.is_finite() {
                return None;
            }
            if ds.norm() <= 1e-12 * s.norm() {
                return Some(PkRoot {
                    s,
                    x,
                    iterations: it,
                });
            }
        }
        None
    }

    /// Continues `root` from speed `from` to `to` in steps of at most `max_step` m/s.
    pub fn continue_to(&self, root: &PkRoot, from: f64, to: f64, max_step: f64) -> Option<PkRoot> {
        let steps = ((to - from).abs() / max_step).ceil().max(1.0) as usize;
        let mut r = root.clone();
        for i in 1..=steps {
            let u = from + (to - from) * i as f64 / steps as f64;
            if u <= 0.0 {
                continue;
            }
            r = self.solve(u, &r)?;
        }
        Some(r)
    }

    /// All branches at increasing `speeds`, continued from the structural roots (steps ≤ 5 m/s);
    /// `result[i][n]` is branch n at speeds[i], None where it failed to converge.
    pub fn sweep(&self, speeds: &[f64]) -> Vec<Vec<Option<PkRoot>>> {
        let n = self.aero.n_modes();
        let mut cur: Vec<Option<PkRoot>> = (0..n).map(|b| Some(self.structural(b))).collect();
        let mut from = 0.0;
        let mut out = Vec::with_capacity(speeds.len());
        for &u in speeds {
            cur = cur
                .iter()
                .map(|r| r.as_ref().and_then(|r| self.continue_to(r, from, u, 5.0)))
                .collect();
            out.push(cur.clone());
            from = u;
        }
        out
    }

    /// The zero-damping crossing of the first branch to go unstable on `scan` (increasing),
    /// with the flutter frequency (Hz); bisection to 1e-10 relative on that branch.
    pub fn flutter(&self, scan: &[f64]) -> Option<(f64, f64)> {
        let n = self.aero.n_modes();
        let mut cur: Vec<Option<PkRoot>> = (0..n).map(|b| Some(self.structural(b))).collect();
        let mut from = 0.0;
        for &u in scan {
            let next: Vec<Option<PkRoot>> = cur
                .iter()
                .map(|r| r.as_ref().and_then(|r| self.continue_to(r, from, u, 5.0)))
                .collect();
            let unstable = next
                .iter()
                .enumerate()
                .filter_map(|(b, r)| {
                    r.as_ref()
                        .filter(|r| r.s.re > 0.0 && r.s.im > 0.0)
                        .map(|_| b)
                })
                .next();
            if let Some(b) = unstable {
                let base = cur[b].clone()?;
                let (mut lo, mut hi) = (from, u);
                let mut at_lo = base;
                while hi - lo > 1e-10 * hi {
                    let mid = 0.5 * (lo + hi);
                    let r = self.continue_to(&at_lo, lo, mid, 5.0)?;
                    if r.s.re > 0.0 {
                        hi = mid;
                    } else {
                        lo = mid;
                        at_lo = r;
                    }
                }
                let r = self.continue_to(&at_lo, lo, hi, 5.0)?;
                return Some((0.5 * (lo + hi), Root { s: r.s }.frequency_hz()));
            }
            cur = next;
            from = u;
        }
        None
    }
}

/// The stability of the deck at its scenario speed, for the pre-run check.
#[derive(Debug, Clone)]
pub struct Stability {
    pub speed: f64,
    /// Eigenvalues of the model's system (empty for models without self-excited terms).
    pub roots: Vec<Root>,
    /// Linear torsional divergence speed (m/s).
    pub divergence_speed: Option<f64>,
    /// Why the configuration is unstable, with the numbers; None when stable.
    pub problem: Option<String>,
}

/// The stability of the deck model at the state's speed: the eigenvalues of its system
/// (flutter, or a quasi-steady model gone unstable) and the static divergence.
pub fn stability(aero: &DeckAero, state: &WindState) -> Result<Stability> {
    let u = state.speed;
    let model = aero.spec.model;
    let div = aero.divergence_speed()?;
    let se = &state.self_excited;
    let omega_ref = aero.omega[0];
    let mut problems = Vec::new();
    let mut roots = Vec::new();
    if !se.is_empty() {
        let ev = eigenvalues(&aero.omega, &aero.zeta, se)?;
        let tol = 1e-9 * aero.omega.iter().fold(0.0f64, |a, &b| a.max(b));
        let bad: Vec<Root> = ev
            .iter()
            .filter(|s| s.re > tol && s.im >= 0.0)
            .map(|&s| Root { s })
            .collect();
        if !bad.is_empty() {
            let list: Vec<String> = bad
                .iter()
                .map(|r| {
                    format!(
                        "s = {:+.5} {:+.5}i 1/s (f = {:.4} Hz, damping ratio {:.3} %)",
                        r.s.re,
                        r.s.im,
                        r.frequency_hz(),
                        100.0 * r.damping_ratio()
                    )
                })
                .collect();
            // the onset speed of this model below U, for the message
            let g = |v: f64| -> Result<f64> {
                let st = aero.self_excited(v, &state.stations)?;
                let ev = eigenvalues(&aero.omega, &aero.zeta, &st)?;
                Ok(ev.iter().map(|s| s.re).fold(f64::NEG_INFINITY, f64::max) - tol)
            };
            let scan: Vec<f64> = (1..=40).map(|i| u * i as f64 / 40.0).collect();
            let onset = onset_speed(&scan, g)?;
            let kind = if bad.iter().all(|r| r.s.im <= 1e-6 * omega_ref) {
                "divergence"
            } else {
                "flutter"
            };
            problems.push(format!(
                "the deck is aeroelastically unstable ({kind}) at U = {u} m/s with model \"{}\": \
                 {}{}",
                model.as_str(),
                list.join("; "),
                onset.map_or(String::new(), |o| format!(
                    "; this model becomes unstable at U = {o:.2} m/s"
                ))
            ));
        }
        roots = ev.into_iter().map(|s| Root { s }).collect();
    }
    if model != super::deck::Model::None {
        if let Some(d) = div.filter(|d| u >= *d) {
            problems.push(format!(
                "U = {u} m/s is above the static torsional divergence speed U_div = {d:.2} m/s"
            ));
        }
    }
    Ok(Stability {
        speed: u,
        roots,
        divergence_speed: div,
        problem: (!problems.is_empty()).then(|| problems.join("; ")),
    })
}

/// Assigns eigenvalues (upper half plane) to branches by nearest distance, greedily from the
/// closest pair; branches without a reference or a match get None.
pub fn match_branches(ev: &[Complex64], reference: &[Option<Complex64>]) -> Vec<Option<Root>> {
    let cand: Vec<Complex64> = ev.iter().copied().filter(|s| s.im > 0.0).collect();
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (b, r) in reference.iter().enumerate() {
        if let Some(r) = r {
            for (i, s) in cand.iter().enumerate() {
                pairs.push(((s - r).norm(), b, i));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = vec![None; reference.len()];
    let mut used = vec![false; cand.len()];
    for (_, b, i) in pairs {
        if out[b].is_none() && !used[i] {
            out[b] = Some(Root { s: cand[i] });
            used[i] = true;
        }
    }
    out
}

/// What `wvb wind flutter` reports.
#[derive(Debug, Clone)]
pub struct FlutterReport {
    pub speeds: Vec<f64>,
    /// `pk[i][n]`: branch n at speeds[i] by p-k on the exact derivatives.
    pub pk: Vec<Vec<Option<Root>>>,
    /// The rational-function state space, matched to the p-k branches.
    pub rfa: Vec<Vec<Option<Root>>>,
    /// The scenario model's own constant system (`lqs`, `qs`, `mqs`), matched likewise.
    pub model: Option<Vec<Vec<Option<Root>>>>,
    /// (U_F, f_F) of the rational-function state space and of p-k.
    pub flutter_rfa: Option<(f64, f64)>,
    pub flutter_pk: Option<(f64, f64)>,
    /// Onset speed of the model's own system (`lqs`, `qs`, `mqs`).
    pub model_onset: Option<f64>,
    pub divergence: Option<f64>,
    pub fit: super::rfa::Rfa,
}

/// Eigen-analysis of the deck at `speeds` (m/s, increasing) and the critical speeds.
pub fn analyse(aero: &DeckAero, speeds: &[f64]) -> Result<FlutterReport> {
    use super::deck::{rfa_matrices, Model};
    let fit = match &aero.rfa {
        Some(r) => r.clone(),
        None => aero.fit_rfa()?,
    };
    let s = &aero.spec.section;
    let omega_ref = aero.omega[0];
    let rfa_at = |u: f64| {
        let se = rfa_matrices(
            &aero.entries,
            &fit,
            u,
            s.width,
            s.dynamic_pressure(u) * s.width,
        );
        eigenvalues(&aero.omega, &aero.zeta, &se)
    };
    let own = matches!(aero.spec.model, Model::Lqs | Model::Qs | Model::Mqs);
    let model_at = |u: f64| -> Result<Vec<Complex64>> {
        let st = aero.at(u)?;
        eigenvalues(&aero.omega, &aero.zeta, &st.self_excited)
    };
    let pk = Pk::new(aero);
    let sweep = pk.sweep(speeds);
    let mut report = FlutterReport {
        speeds: speeds.to_vec(),
        pk: Vec::new(),
        rfa: Vec::new(),
        model: own.then(Vec::new),
        flutter_rfa: None,
        flutter_pk: None,
        model_onset: None,
        divergence: aero.divergence_speed()?,
        fit: fit.clone(),
    };
    for (i, &u) in speeds.iter().enumerate() {
        let reference: Vec<Option<Complex64>> =
            sweep[i].iter().map(|r| r.as_ref().map(|r| r.s)).collect();
        report.rfa.push(match_branches(&rfa_at(u)?, &reference));
        if let Some(m) = report.model.as_mut() {
            m.push(match_branches(&model_at(u)?, &reference));
        }
        report.pk.push(
            sweep[i]
                .iter()
                .map(|r| r.as_ref().map(|r| Root { s: r.s }))
                .collect(),
        );
    }
    let scan = scan_speeds(speeds);
    let onset = onset_speed(&scan, |u| Ok(max_oscillatory_real(&rfa_at(u)?, omega_ref)))?;
    report.flutter_rfa = match onset {
        Some(u) => critical_root(&rfa_at(u)?, omega_ref).map(|r| (u, r.frequency_hz())),
        None => None,
    };
    report.flutter_pk = pk.flutter(&scan);
    if own {
        report.model_onset = onset_speed(&scan, |u| {
            Ok(model_at(u)?
                .iter()
                .map(|s| s.re)
                .fold(f64::NEG_INFINITY, f64::max))
        })?;
    }
    Ok(report)
}

//! Maximum-likelihood fits, AIC and model selection.
//!
//! | family | estimator |
//! |---|---|
//! | Normal | closed form: μ̂ = x̄, σ̂² = Σ(xᵢ − x̄)²/n (the MLE, divisor n) |
//! | LogNormal | the Normal MLE of yᵢ = ln xᵢ; ln L = ln L_N(y) − Σ yᵢ |
//! | Gumbel | profile equation in β, g(β) = β − x̄ + Σxᵢe^(−xᵢ/β)/Σe^(−xᵢ/β) = 0, solved by Newton safeguarded by bisection on the bracket (0, x̄ − x_min] (g′ = 1 + Var_w(x)/β² > 0: unique root); μ̂ = −β̂ ln(Σe^(−xᵢ/β̂)/n) |
//! | Weibull | profile equation in k, h(k) = 1/k + mean(ln x) − Σxᵢᵏ ln xᵢ/Σxᵢᵏ = 0, safeguarded Newton (h′ = −1/k² − Var_w(ln x) < 0: unique root); λ̂ = (Σxᵢᵏ/n)^(1/k̂) |
//! | GEV | Nelder–Mead on (μ, ln σ, ξ) from the Gumbel MLE (ξ = 0), then Newton with the analytic gradient and a finite-difference Hessian; ξ restricted to (−1, 1) |
//!
//! All fits are deterministic. AIC = 2k − 2 ln L. [`select_best`] takes the lowest AIC but prefers
//! a model with fewer parameters whenever its AIC is within [`AIC_TIE`] (= 2) of the minimum, so the
//! 3-parameter GEV (which nests the Gumbel) is chosen only when it improves the AIC by more than 2.

use serde::{Deserialize, Serialize};

use super::dist::{
    log1p_ratio, ContinuousDistribution, Distribution, Family, Gev, Gumbel, LogNormal, Normal,
    Weibull,
};
use super::{check_data, special, StatsError};

/// AIC margin within which the model with fewer parameters is preferred.
pub const AIC_TIE: f64 = 2.0;

/// Range (open) allowed for the GEV shape ξ. For ξ ≤ −1 the GEV likelihood is unbounded (the upper
/// endpoint can approach the sample maximum), for ξ ≥ 1 the mean does not exist.
pub const GEV_XI_RANGE: (f64, f64) = (-1.0, 1.0);

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// A fitted distribution with its log-likelihood and AIC.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fit {
    /// The fitted distribution (its parameters are the MLE).
    pub dist: Distribution,
    /// ln L at the MLE.
    pub log_likelihood: f64,
    /// AIC = 2k − 2 ln L.
    pub aic: f64,
    /// Number of data points fitted.
    pub n: usize,
}

impl Fit {
    /// Wraps a distribution and its log-likelihood on `n` points.
    pub fn new(dist: Distribution, log_likelihood: f64, n: usize) -> Self {
        let k = dist.n_params() as f64;
        Self {
            dist,
            log_likelihood,
            aic: 2.0 * k - 2.0 * log_likelihood,
            n,
        }
    }

    pub fn family(&self) -> Family {
        self.dist.family()
    }

    pub fn params(&self) -> Vec<f64> {
        self.dist.params()
    }

    /// BIC = k ln n − 2 ln L (reported only; selection uses AIC).
    pub fn bic(&self) -> f64 {
        self.dist.n_params() as f64 * (self.n as f64).ln() - 2.0 * self.log_likelihood
    }
}

/// Fits `family` to `data` by maximum likelihood.
pub fn fit(family: Family, data: &[f64]) -> Result<Fit, StatsError> {
    match family {
        Family::Normal => fit_normal(data),
        Family::LogNormal => fit_lognormal(data),
        Family::Gumbel => fit_gumbel(data),
        Family::Gev => fit_gev(data),
        Family::Weibull => fit_weibull(data),
    }
}

/// Fits every family of `families` (results in the same order).
pub fn fit_all(data: &[f64], families: &[Family]) -> Vec<Result<Fit, StatsError>> {
    families.iter().map(|&f| fit(f, data)).collect()
}

/// Index of the selected fit: the lowest AIC, except that among the fits whose AIC is within
/// [`AIC_TIE`] of the lowest, the one with the fewest parameters wins (then the lowest AIC, then
/// the first). `None` for an empty slice.
pub fn select_best(fits: &[Fit]) -> Option<usize> {
    let min_aic = fits
        .iter()
        .map(|f| f.aic)
        .filter(|a| a.is_finite())
        .fold(f64::INFINITY, f64::min);
    if !min_aic.is_finite() {
        return None;
    }
    let mut best: Option<usize> = None;
    for (i, f) in fits.iter().enumerate() {
        if !(f.aic <= min_aic + AIC_TIE) {
            continue;
        }
        best = match best {
            None => Some(i),
            Some(b) => {
                let (kb, ki) = (fits[b].dist.n_params(), f.dist.n_params());
                if ki < kb || (ki == kb && f.aic < fits[b].aic) {
                    Some(i)
                } else {
                    Some(b)
                }
            }
        };
    }
    best
}

/// Data with optional integer-valued weights (bootstrap counts: a resample is the original points
/// weighted by how often each was drawn, which saves evaluating repeated points).
#[derive(Clone, Copy)]
struct Weighted<'a> {
    x: &'a [f64],
    w: Option<&'a [f64]>,
}

impl<'a> Weighted<'a> {
    fn total(&self) -> f64 {
        self.w
            .map_or(self.x.len() as f64, |w| w.iter().sum::<f64>())
    }
    #[inline]
    fn weight(&self, i: usize) -> f64 {
        self.w.map_or(1.0, |w| w[i])
    }
    fn iter(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.x.iter().enumerate().map(|(i, &x)| (x, self.weight(i)))
    }
}

fn unweighted(x: &[f64]) -> Weighted<'_> {
    Weighted { x, w: None }
}

/// Weighted mean and MLE standard deviation (divisor Σw), corrected two-pass (Chan, Golub &
/// LeVeque: the second sum removes the rounding of the mean).
fn mean_sd_mle(d: Weighted<'_>) -> (f64, f64) {
    let tw = d.total();
    let m = d.iter().map(|(x, w)| w * x).sum::<f64>() / tw;
    let (mut ss, mut c) = (0.0, 0.0);
    for (x, w) in d.iter() {
        ss += w * (x - m) * (x - m);
        c += w * (x - m);
    }
    let var = (ss - c * c / tw) / tw;
    (m, var.max(0.0).sqrt())
}

/// Normal MLE (closed form): μ̂ = x̄, σ̂ = √(Σ(x − x̄)²/n); ln L = −n(ln σ̂ + ½ ln 2π + ½).
pub fn fit_normal(data: &[f64]) -> Result<Fit, StatsError> {
    check_data(data, 2)?;
    normal_weighted(unweighted(data))
}

fn normal_weighted(d: Weighted<'_>) -> Result<Fit, StatsError> {
    let (m, s) = mean_sd_mle(d);
    if !(s > 0.0) {
        return Err(StatsError::ZeroSpread);
    }
    let tw = d.total();
    let ll = -tw * (s.ln() + 0.5 * LN_2PI + 0.5);
    Ok(Fit::new(Normal::new(m, s)?.into(), ll, tw as usize))
}

fn positive_data(data: &[f64], family: &'static str) -> Result<(), StatsError> {
    match data.iter().find(|&&v| !(v > 0.0)) {
        Some(&value) => Err(StatsError::OutsideSupport { family, value }),
        None => Ok(()),
    }
}

/// LogNormal MLE (closed form on ln x): μ̂ = mean(ln x), σ̂ = MLE sd of ln x;
/// ln L = −n(ln σ̂ + ½ ln 2π + ½) − Σ ln xᵢ. Requires x > 0.
pub fn fit_lognormal(data: &[f64]) -> Result<Fit, StatsError> {
    check_data(data, 2)?;
    positive_data(data, "lognormal")?;
    let logs: Vec<f64> = data.iter().map(|v| v.ln()).collect();
    lognormal_from_logs(unweighted(&logs))
}

fn lognormal_from_logs(logs: Weighted<'_>) -> Result<Fit, StatsError> {
    let f = normal_weighted(logs)?;
    let [m, s] = [f.params()[0], f.params()[1]];
    let sum_logs: f64 = logs.iter().map(|(l, w)| w * l).sum();
    Ok(Fit::new(
        LogNormal::new(m, s)?.into(),
        f.log_likelihood - sum_logs,
        f.n,
    ))
}

/// Gumbel (maxima) MLE: the profile equation in β solved by safeguarded Newton (see module docs).
pub fn fit_gumbel(data: &[f64]) -> Result<Fit, StatsError> {
    check_data(data, 2)?;
    gumbel_weighted(unweighted(data))
}

fn gumbel_weighted(d: Weighted<'_>) -> Result<Fit, StatsError> {
    let tw = d.total();
    let xmin = d.x.iter().copied().fold(f64::INFINITY, f64::min);
    // Shifted data y = x − x_min ≥ 0 keep the weights e^(−y/β) ≤ 1.
    let ybar = d.iter().map(|(x, w)| w * (x - xmin)).sum::<f64>() / tw;
    if !(ybar > 0.0) {
        return Err(StatsError::ZeroSpread);
    }
    let (_, sd) = mean_sd_mle(d);
    let sums = |beta: f64| {
        let (mut s0, mut s1, mut s2) = (0.0, 0.0, 0.0);
        let ib = 1.0 / beta;
        for (x, wi) in d.iter() {
            let y = x - xmin;
            let w = wi * (-y * ib).exp();
            s0 += w;
            s1 += w * y;
            s2 += w * y * y;
        }
        (s0, s1, s2)
    };
    // g(β) = β − ȳ + S1/S0 is increasing, g(0+) = −ȳ < 0, g(ȳ) ≥ 0.
    let (mut lo, mut hi) = (0.0, ybar);
    let mut beta = (sd * 6f64.sqrt() / std::f64::consts::PI).clamp(1e-3 * ybar, ybar);
    let mut converged = false;
    for _ in 0..200 {
        let (s0, s1, s2) = sums(beta);
        let wm = s1 / s0;
        let g = beta - ybar + wm;
        if g == 0.0 {
            converged = true;
            break;
        }
        if g < 0.0 {
            lo = beta;
        } else {
            hi = beta;
        }
        let dg = 1.0 + (s2 / s0 - wm * wm).max(0.0) / (beta * beta);
        let mut next = beta - g / dg;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        let done = (next - beta).abs() <= 1e-14 * beta || hi - lo <= 1e-15 * hi;
        beta = next;
        if done {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(StatsError::NoConvergence {
            family: "gumbel",
            reason: "profile equation in beta".into(),
        });
    }
    let (s0, _, _) = sums(beta);
    let mu = xmin - beta * (s0 / tw).ln();
    let g = Gumbel::new(mu, beta)?;
    let ll: f64 = d.iter().map(|(x, w)| w * g.ln_pdf(x)).sum();
    Ok(Fit::new(g.into(), ll, tw as usize))
}

/// Weibull (2-parameter) MLE: the profile equation in k solved by safeguarded Newton (see module
/// docs). Requires x > 0.
pub fn fit_weibull(data: &[f64]) -> Result<Fit, StatsError> {
    check_data(data, 2)?;
    positive_data(data, "weibull")?;
    let logs: Vec<f64> = data.iter().map(|v| v.ln()).collect();
    weibull_from_logs(unweighted(&logs))
}

fn weibull_from_logs(logs: Weighted<'_>) -> Result<Fit, StatsError> {
    let tw = logs.total();
    let lmax = logs.x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // s = ln x − ln x_max ≤ 0 keeps the weights e^(k s) ≤ 1.
    let sbar = logs.iter().map(|(l, w)| w * (l - lmax)).sum::<f64>() / tw;
    if !(sbar < 0.0) {
        return Err(StatsError::ZeroSpread);
    }
    let (_, sd) = mean_sd_mle(logs);
    let sums = |k: f64| {
        let (mut s0, mut s1, mut s2) = (0.0, 0.0, 0.0);
        for (l, wi) in logs.iter() {
            let s = l - lmax;
            let w = wi * (k * s).exp();
            s0 += w;
            s1 += w * s;
            s2 += w * s * s;
        }
        (s0, s1, s2)
    };
    // h(k) = 1/k + s̄ − S1/S0 is decreasing, h(0+) = +∞, h(∞) = s̄ < 0.
    let (mut lo, mut hi) = (0.0, f64::INFINITY);
    // ln x is Gumbel-for-minima with scale 1/k when x is Weibull: sd(ln x) = π/(k√6).
    let mut k = std::f64::consts::PI / (6f64.sqrt() * sd);
    let mut converged = false;
    for _ in 0..200 {
        let (s0, s1, s2) = sums(k);
        let wm = s1 / s0;
        let h = 1.0 / k + sbar - wm;
        if h == 0.0 {
            converged = true;
            break;
        }
        if h > 0.0 {
            lo = k;
        } else {
            hi = k;
        }
        let dh = -1.0 / (k * k) - (s2 / s0 - wm * wm).max(0.0);
        let mut next = k - h / dh;
        if !(next > lo && next < hi) {
            next = if hi.is_finite() {
                0.5 * (lo + hi)
            } else {
                2.0 * k
            };
        }
        let done = (next - k).abs() <= 1e-14 * k || hi - lo <= 1e-15 * hi;
        k = next;
        if done {
            converged = true;
            break;
        }
    }
    if !converged || !k.is_finite() {
        return Err(StatsError::NoConvergence {
            family: "weibull",
            reason: "profile equation in k".into(),
        });
    }
    let (s0, _, _) = sums(k);
    let ln_lambda = lmax + (s0 / tw).ln() / k;
    let d = Weibull::new(k, ln_lambda.exp())?;
    // ln f = ln k − k ln λ + (k − 1) ln x − e^(k(ln x − ln λ)), from the logs directly.
    let ll: f64 = logs
        .iter()
        .map(|(l, w)| w * (k.ln() - k * ln_lambda + (k - 1.0) * l - (k * (l - ln_lambda)).exp()))
        .sum();
    Ok(Fit::new(d.into(), ll, tw as usize))
}

// ---------------------------------------------------------------------------------------------
// GEV
// ---------------------------------------------------------------------------------------------

/// (ln(1 + v) − v/(1 + v))/v², continuous at v = 0 (= ½ − 2v/3 + 3v²/4 − …).
#[inline]
fn gev_psi(v: f64) -> f64 {
    if v.abs() < 1e-3 {
        0.5 + v
            * (-2.0 / 3.0
                + v * (0.75 + v * (-0.8 + v * (5.0 / 6.0 + v * (-6.0 / 7.0 + v * 0.875)))))
    } else {
        (v.ln_1p() - v / (1.0 + v)) / (v * v)
    }
}

fn gev_in_range(xi: f64) -> bool {
    xi > GEV_XI_RANGE.0 && xi < GEV_XI_RANGE.1
}

/// GEV ln L at θ = (μ, σ, ξ); −∞ outside the support or the ξ range.
fn gev_ll(data: &[f64], th: [f64; 3]) -> f64 {
    let [mu, sigma, xi] = th;
    if !(sigma > 0.0) || !gev_in_range(xi) {
        return f64::NEG_INFINITY;
    }
    let is = 1.0 / sigma;
    let mut acc = 0.0;
    for &x in data {
        let z = (x - mu) * is;
        let v = xi * z;
        if !(v > -1.0) {
            return f64::NEG_INFINITY;
        }
        let zr = z * log1p_ratio(v);
        acc += (1.0 + xi) * zr + (-zr).exp();
    }
    -(data.len() as f64) * sigma.ln() - acc
}

/// GEV ln L and its analytic gradient in (μ, σ, ξ):
/// ∂ℓ/∂μ = ((1 + ξ) − t)/(σu), ∂ℓ/∂σ = (−1 + ((1 + ξ) − t) z/u)/σ,
/// ∂ℓ/∂ξ = (1 − t) z² ψ(ξz) − z/u, with u = 1 + ξz, t = u^(−1/ξ), ψ as in [`gev_psi`].
fn gev_ll_grad(data: Weighted<'_>, th: [f64; 3]) -> Option<(f64, [f64; 3])> {
    let [mu, sigma, xi] = th;
    if !(sigma > 0.0) || !gev_in_range(xi) {
        return None;
    }
    let is = 1.0 / sigma;
    let (mut acc, mut gm, mut gs, mut gx) = (0.0, 0.0, 0.0, 0.0);
    for (i, &x) in data.x.iter().enumerate() {
        let wi = data.weight(i);
        let z = (x - mu) * is;
        let v = xi * z;
        if !(v > -1.0) {
            return None;
        }
        let u = 1.0 + v;
        // One ln(1 + v) serves both r = ln(1 + v)/v and ψ(v).
        let (r, psi) = if v.abs() < 1e-3 {
            (log1p_ratio(v), gev_psi(v))
        } else {
            let l = v.ln_1p();
            (l / v, (l - v / u) / (v * v))
        };
        let zr = z * r;
        let t = (-zr).exp();
        acc += wi * ((1.0 + xi) * zr + t);
        let a = wi * (1.0 + xi - t) / u;
        gm += a;
        gs += a * z;
        gx += wi * ((1.0 - t) * z * z * psi - z / u);
    }
    let nf = data.total();
    Some((-nf * sigma.ln() - acc, [gm * is, (gs - nf) * is, gx]))
}

/// Hessian of the GEV ln L by central differences of the analytic gradient (symmetrised).
fn gev_hessian(data: Weighted<'_>, th: [f64; 3]) -> Option<[[f64; 3]; 3]> {
    let h = [1e-4 * th[1], 1e-4 * th[1], 1e-4];
    let mut m = [[0.0; 3]; 3];
    for j in 0..3 {
        let mut p = th;
        let mut q = th;
        p[j] += h[j];
        q[j] -= h[j];
        let (_, gp) = gev_ll_grad(data, p)?;
        let (_, gq) = gev_ll_grad(data, q)?;
        for i in 0..3 {
            m[i][j] = (gp[i] - gq[i]) / (2.0 * h[j]);
        }
    }
    for i in 0..3 {
        for j in 0..i {
            let s = 0.5 * (m[i][j] + m[j][i]);
            m[i][j] = s;
            m[j][i] = s;
        }
    }
    Some(m)
}

/// Solves A x = b for a small dense system by Gaussian elimination with partial pivoting.
fn solve_small<const N: usize>(mut a: [[f64; N]; N], mut b: [f64; N]) -> Option<[f64; N]> {
    for c in 0..N {
        let p = (c..N).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if !(a[p][c].abs() > 0.0) || !a[p][c].is_finite() {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..N {
            let f = a[r][c] / a[c][c];
            for k in c..N {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; N];
    for c in (0..N).rev() {
        let mut s = b[c];
        for k in c + 1..N {
            s -= a[c][k] * x[k];
        }
        x[c] = s / a[c][c];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Is the symmetric 3×3 matrix negative definite (leading minors of −H positive)?
fn negative_definite(h: &[[f64; 3]; 3]) -> bool {
    let a = |i: usize, j: usize| -h[i][j];
    let m1 = a(0, 0);
    let m2 = a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0);
    let m3 = a(0, 0) * (a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1))
        - a(0, 1) * (a(1, 0) * a(2, 2) - a(1, 2) * a(2, 0))
        + a(0, 2) * (a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0));
    m1 > 0.0 && m2 > 0.0 && m3 > 0.0
}

/// ln L of the GEV at one θ: its value, gradient and, when the source computes it in the same
/// pass, its Hessian.
struct LlEval {
    ll: f64,
    grad: [f64; 3],
    hess: Option<[[f64; 3]; 3]>,
}

/// ln L and gradient by [`gev_ll_grad`] (the full-sample fits; Hessian by [`gev_hessian`]).
fn plain_eval(data: &[f64]) -> impl Fn([f64; 3]) -> Option<LlEval> + '_ {
    move |th| {
        gev_ll_grad(unweighted(data), th).map(|(ll, grad)| LlEval {
            ll,
            grad,
            hess: None,
        })
    }
}

/// Newton ascent from `th`, stopping once the step is below `tol` (relative to σ for μ and σ,
/// absolute for ξ); `None` if that is not reached in `max_iter` steps or the curvature is wrong.
/// `eval` gives ln L and its gradient at θ; the Hessian is the one `eval` returns, else
/// `fd_hessian` at θ. Steps that lower ln L are halved (down to 1e-6 of the Newton step).
fn gev_newton(
    eval: impl Fn([f64; 3]) -> Option<LlEval>,
    fd_hessian: impl Fn([f64; 3]) -> Option<[[f64; 3]; 3]>,
    mut th: [f64; 3],
    tol: f64,
    max_iter: usize,
) -> Option<([f64; 3], f64)> {
    let mut cur = eval(th)?;
    for _ in 0..max_iter {
        let h = match cur.hess {
            Some(h) => h,
            None => fd_hessian(th)?,
        };
        if !negative_definite(&h) {
            return None;
        }
        let step = solve_small(h.map(|r| r.map(|v| -v)), cur.grad)?;
        if step[0].abs() <= tol * th[1] && step[1].abs() <= tol * th[1] && step[2].abs() <= tol {
            return Some((th, cur.ll));
        }
        let mut alpha = 1.0;
        let mut accepted = false;
        while alpha > 1e-6 {
            let cand = [
                th[0] + alpha * step[0],
                th[1] + alpha * step[1],
                th[2] + alpha * step[2],
            ];
            if let Some(next) = eval(cand) {
                if next.ll >= cur.ll - 1e-12 * cur.ll.abs() {
                    th = cand;
                    cur = next;
                    accepted = true;
                    break;
                }
            }
            alpha *= 0.5;
        }
        if !accepted {
            return None;
        }
    }
    None
}

/// Points per block of the GEV pass: its per-point arrays stay in L1.
const GEV_BLOCK: usize = 128;
/// Partial sums per accumulated quantity (a fixed order, whatever the instruction set).
const GEV_LANES: usize = 4;
/// The per-point quantities a GEV pass sums (weighted).
const GEV_SUMS: usize = 10;

/// The unweighted per-point values of a block of points at one θ, one row per quantity.
type GevTerms = [[f64; GEV_BLOCK]; GEV_SUMS];

/// The partial sums of a pass: per quantity and lane, and the weights per lane.
#[derive(Default)]
struct GevSums {
    acc: [[f64; GEV_LANES]; GEV_SUMS],
    total_w: [f64; GEV_LANES],
}

/// Writes the per-point values at θ = (μ, σ, ξ) of `x[..m]` into `terms` (see
/// [`gev_counted_pass`]); returns the number of points outside the support.
///
/// Per point, with z = (x − μ)/σ, v = ξz, u = 1 + v, p = 1/u, g = ln(1 + v)/ξ, t = e^(−g),
/// a = t − (1 + ξ), G = ∂g/∂ξ = −z²ψ(v) and ∂²g/∂ξ² = z³χ(v), where
/// ψ(v) = (ln(1 + v) − v/(1 + v))/v² and χ(v) = (2ψ(v) − 1/(1 + v)²)/v (series below |v| = 1e-3):
/// ℓ = −ln σ − (1 + ξ)g − t, and with τ = 1/σ
/// - ∂ℓ/∂μ = −a p τ, ∂ℓ/∂σ = −τ − a z p τ, ∂ℓ/∂ξ = aG − g;
/// - ∂²ℓ/∂μ² = −τ²p²(t + aξ), ∂²ℓ/∂μ∂σ = τ²p²(a − tz), ∂²ℓ/∂σ² = τ²(1 + z p²(a(2 + v) − tz)),
///   ∂²ℓ/∂μ∂ξ = τ p q, ∂²ℓ/∂σ∂ξ = τ z p q with q = tG + 1 + a z p, ∂²ℓ/∂ξ² = −tG² − 2G + a z³χ.
///
/// The logarithm and exponential are [`special::ln_1p_bf`] and [`special::exp_bf`]: the loop has
/// no branch and no call, so it runs in vector registers.
#[inline(always)]
fn gev_point_terms(x: &[f64; GEV_BLOCK], m: usize, th: [f64; 3], terms: &mut GevTerms) -> u32 {
    let [mu, sigma, xi] = th;
    let tau = 1.0 / sigma;
    let inv_xi = 1.0 / xi;
    let mut bad = 0u32;
    for i in 0..m {
        let z = (x[i] - mu) * tau;
        let v0 = xi * z;
        let inside = v0 > -1.0;
        bad += (!inside) as u32;
        let v = if inside { v0 } else { 0.0 };
        let p = 1.0 / (1.0 + v);
        let l = special::ln_1p_bf_inv(v, p);
        let av = v.abs();
        // g = ln(1 + v)/ξ, by its series in v near ξz = 0 (1/ξ may be infinite there)
        let g = if av < 1e-8 {
            z * (1.0 - 0.5 * v + v * v / 3.0)
        } else {
            l * inv_xi
        };
        let iv = 1.0 / v;
        let (psi, chi) = if av < 1e-3 {
            (
                0.5 + v
                    * (-2.0 / 3.0
                        + v * (0.75 + v * (-0.8 + v * (5.0 / 6.0 + v * (-6.0 / 7.0 + v * 0.875))))),
                2.0 / 3.0
                    + v * (-1.5 + v * (2.4 + v * (-10.0 / 3.0 + v * (30.0 / 7.0 - v * 5.25)))),
            )
        } else {
            let psi = (l - v * p) * iv * iv;
            (psi, (2.0 * psi - p * p) * iv)
        };
        let t = special::exp_bf(-g);
        let a = t - (1.0 + xi);
        let gx = -z * z * psi;
        let q = t * gx + 1.0 + a * z * p;
        let p2 = p * p;
        terms[0][i] = (1.0 + xi) * g + t;
        terms[1][i] = -a * p;
        terms[2][i] = -a * p * z;
        terms[3][i] = a * gx - g;
        terms[4][i] = p2 * (t + a * xi);
        terms[5][i] = p2 * (a - t * z);
        terms[6][i] = p2 * z * (a * (2.0 + v) - t * z);
        terms[7][i] = p * q;
        terms[8][i] = z * p * q;
        terms[9][i] = -t * gx * gx - 2.0 * gx + a * z * z * z * chi;
    }
    bad
}

/// Adds the weighted values of a block (`m` a multiple of [`GEV_LANES`]) to the partial sums.
#[inline(always)]
fn gev_accumulate(terms: &GevTerms, w: &[f64; GEV_BLOCK], m: usize, sums: &mut GevSums) {
    // each partial sum takes its points in increasing order (point j in lane j mod GEV_LANES)
    for c in (0..m).step_by(GEV_LANES) {
        for l in 0..GEV_LANES {
            sums.total_w[l] += w[c + l];
        }
    }
    for k in 0..GEV_SUMS {
        let acc = &mut sums.acc[k];
        for c in (0..m).step_by(GEV_LANES) {
            for l in 0..GEV_LANES {
                acc[l] += w[c + l] * terms[k][c + l];
            }
        }
    }
}

/// ln L, gradient and Hessian at θ from the partial sums (lanes added in a fixed order).
fn gev_finish(sums: &GevSums, th: [f64; 3]) -> Option<LlEval> {
    let sum = |v: &[f64; GEV_LANES]| (v[0] + v[1]) + (v[2] + v[3]);
    let s: [f64; GEV_SUMS] = std::array::from_fn(|k| sum(&sums.acc[k]));
    let tw = sum(&sums.total_w);
    let tau = 1.0 / th[1];
    let t2 = tau * tau;
    let (hmm, hms, hss) = (-t2 * s[4], t2 * s[5], t2 * (tw + s[6]));
    let (hmx, hsx, hxx) = (tau * s[7], tau * s[8], s[9]);
    let ll = -tw * th[1].ln() - s[0];
    ll.is_finite().then_some(LlEval {
        ll,
        grad: [tau * s[1], tau * (s[2] - tw), s[3]],
        hess: Some([[hmm, hms, hmx], [hms, hss, hsx], [hmx, hsx, hxx]]),
    })
}

/// The blocks of a pass over `len` points: (start, n, m) with the block's points
/// `start..start + n`, padded to `m`, a whole number of lanes (the padding: points at μ of
/// weight 0, finite values times 0).
fn gev_blocks(len: usize) -> impl Iterator<Item = (usize, usize, usize)> {
    (0..len).step_by(GEV_BLOCK).map(move |start| {
        let n = (len - start).min(GEV_BLOCK);
        (start, n, n.div_ceil(GEV_LANES) * GEV_LANES)
    })
}

fn gev_feasible(th: [f64; 3]) -> bool {
    th[1] > 0.0 && gev_in_range(th[2])
}

/// ln L, gradient and analytic Hessian of the GEV over points `x` with weights `w` (a bootstrap
/// resample's distinct points and counts), in one pass; `None` outside the support or the ξ
/// range. The per-point values are those of [`gev_point_terms`]; the sums are taken in
/// [`GEV_LANES`] partial sums in a fixed order. Compiled for AVX-512F, AVX2 and the x86-64
/// baseline, the best one the CPU has chosen at run time: all give the same bits (elementwise
/// IEEE operations, no fused multiply–add, the same order of the sums).
fn gev_counted_pass(x: &[f64], w: &[f64], th: [f64; 3]) -> Option<LlEval> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F (checked just above).
            return unsafe { gev_counted_pass_avx512(x, w, th) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { gev_counted_pass_avx2(x, w, th) };
        }
    }
    gev_counted_pass_body(x, w, th)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn gev_counted_pass_avx512(x: &[f64], w: &[f64], th: [f64; 3]) -> Option<LlEval> {
    gev_counted_pass_body(x, w, th)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn gev_counted_pass_avx2(x: &[f64], w: &[f64], th: [f64; 3]) -> Option<LlEval> {
    gev_counted_pass_body(x, w, th)
}

#[inline(always)]
fn gev_counted_pass_body(x: &[f64], w: &[f64], th: [f64; 3]) -> Option<LlEval> {
    if !gev_feasible(th) || x.len() != w.len() {
        return None;
    }
    let mut sums = GevSums::default();
    let mut terms = [[0.0f64; GEV_BLOCK]; GEV_SUMS];
    let (mut bx, mut bw) = ([0.0f64; GEV_BLOCK], [0.0f64; GEV_BLOCK]);
    // (a loop, not a closure: a closure would be compiled without the caller's target features)
    for (start, n, m) in gev_blocks(x.len()) {
        bx[..n].copy_from_slice(&x[start..start + n]);
        bw[..n].copy_from_slice(&w[start..start + n]);
        bx[n..m].fill(th[0]);
        bw[n..m].fill(0.0);
        if gev_point_terms(&bx, m, th, &mut terms) > 0 {
            return None;
        }
        gev_accumulate(&terms, &bw, m, &mut sums);
    }
    gev_finish(&sums, th)
}

/// Data sets up to this size keep the per-point values of [`gev_values_at`] (2 MB).
const GEV_VALUES_MAX_POINTS: usize = 25_000;

/// The per-point values of every data point at one θ (the full-sample MLE), for the first
/// pass of every bootstrap refit: that pass is at the same θ for every resample, so only its
/// weights differ ([`gev_pass_from_values`]).
fn gev_values_at(x: &[f64], th: [f64; 3]) -> Option<Vec<[f64; GEV_SUMS]>> {
    if !gev_feasible(th) {
        return None;
    }
    let mut out = vec![[0.0; GEV_SUMS]; x.len()];
    let mut terms = [[0.0f64; GEV_BLOCK]; GEV_SUMS];
    let mut bx = [0.0f64; GEV_BLOCK];
    for (start, n, _) in gev_blocks(x.len()) {
        bx[..n].copy_from_slice(&x[start..start + n]);
        if gev_point_terms(&bx, n, th, &mut terms) > 0 {
            return None;
        }
        for (j, o) in out[start..start + n].iter_mut().enumerate() {
            *o = std::array::from_fn(|k| terms[k][j]);
        }
    }
    Some(out)
}

/// The pass at the θ of `values` ([`gev_values_at`]) over the points `idx` with weights `w`:
/// the same bits as [`gev_counted_pass`] over those points, without evaluating them again.
fn gev_pass_from_values(
    values: &[[f64; GEV_SUMS]],
    idx: &[usize],
    w: &[f64],
    th: [f64; 3],
) -> Option<LlEval> {
    // the partial sums of gev_accumulate, point by point: point j in lane j mod GEV_LANES, each
    // lane in increasing j, then the padding of the last block (weight 0 times the values of a
    // point at μ)
    let mut sums = GevSums::default();
    for (j, (&i, &wj)) in idx.iter().zip(w).enumerate() {
        let l = j % GEV_LANES;
        sums.total_w[l] += wj;
        for k in 0..GEV_SUMS {
            sums.acc[k][l] += wj * values[i][k];
        }
    }
    let mut at_mu = [0.0f64; GEV_BLOCK];
    at_mu[0] = th[0];
    let mut pad = [[0.0f64; GEV_BLOCK]; GEV_SUMS];
    gev_point_terms(&at_mu, 1, th, &mut pad);
    for j in idx.len()..idx.len().div_ceil(GEV_LANES) * GEV_LANES {
        let l = j % GEV_LANES;
        sums.total_w[l] += 0.0;
        for k in 0..GEV_SUMS {
            sums.acc[k][l] += 0.0 * pad[k][0];
        }
    }
    gev_finish(&sums, th)
}

/// Nelder–Mead minimiser (Lagarias et al. 1998 coefficients 1, 2, ½, ½). Stops when the spread of
/// the simplex values is below `ftol·(1 + |f_best|)` or after `max_eval` evaluations.
fn nelder_mead<const N: usize>(
    f: impl Fn(&[f64; N]) -> f64,
    x0: [f64; N],
    step: [f64; N],
    ftol: f64,
    max_eval: usize,
) -> ([f64; N], f64) {
    let mut pts: Vec<[f64; N]> = vec![x0];
    for i in 0..N {
        let mut p = x0;
        p[i] += step[i];
        pts.push(p);
    }
    let mut vals: Vec<f64> = pts.iter().map(&f).collect();
    let mut evals = N + 1;
    let nan_big = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
    loop {
        // Order: best first (stable sort keeps the outcome deterministic).
        let mut idx: Vec<usize> = (0..=N).collect();
        idx.sort_by(|&a, &b| nan_big(vals[a]).total_cmp(&nan_big(vals[b])));
        pts = idx.iter().map(|&i| pts[i]).collect();
        vals = idx.iter().map(|&i| vals[i]).collect();
        let (best, worst) = (vals[0], vals[N]);
        if (worst - best).abs() <= ftol * (1.0 + best.abs()) || evals >= max_eval {
            return (pts[0], best);
        }
        let mut c = [0.0; N];
        for p in &pts[..N] {
            for j in 0..N {
                c[j] += p[j] / N as f64;
            }
        }
        let along = |t: f64| {
            let mut p = [0.0; N];
            for j in 0..N {
                p[j] = c[j] + t * (pts[N][j] - c[j]);
            }
            p
        };
        let xr = along(-1.0);
        let fr = f(&xr);
        evals += 1;
        if fr < vals[0] {
            let xe = along(-2.0);
            let fe = f(&xe);
            evals += 1;
            if fe < fr {
                pts[N] = xe;
                vals[N] = fe;
            } else {
                pts[N] = xr;
                vals[N] = fr;
            }
            continue;
        }
        if fr < vals[N - 1] {
            pts[N] = xr;
            vals[N] = fr;
            continue;
        }
        let (xc, fc) = if fr < vals[N] {
            let x = along(-0.5);
            (x, f(&x))
        } else {
            let x = along(0.5);
            (x, f(&x))
        };
        evals += 1;
        if fc < fr.min(vals[N]) {
            pts[N] = xc;
            vals[N] = fc;
            continue;
        }
        // Shrink towards the best point.
        for i in 1..=N {
            for j in 0..N {
                pts[i][j] = pts[0][j] + 0.5 * (pts[i][j] - pts[0][j]);
            }
            vals[i] = f(&pts[i]);
        }
        evals += N;
    }
}

/// GEV MLE: Nelder–Mead on (μ, ln σ, ξ) started from the Gumbel MLE (ξ = 0), restarted once from
/// its best point, then polished by Newton (analytic gradient, finite-difference Hessian). The
/// shape is restricted to [`GEV_XI_RANGE`].
pub fn fit_gev(data: &[f64]) -> Result<Fit, StatsError> {
    check_data(data, 3)?;
    let start = fit_gumbel(data)?;
    let [mu0, beta0] = [start.params()[0], start.params()[1]];
    let nll = |p: &[f64; 3]| -gev_ll(data, [p[0], p[1].exp(), p[2]]);
    let (p1, _) = nelder_mead(
        nll,
        [mu0, beta0.ln(), 0.0],
        [0.3 * beta0, 0.2, 0.1],
        1e-9,
        2000,
    );
    let s1 = p1[1].exp();
    let (p2, _) = nelder_mead(nll, p1, [0.05 * s1, 0.05, 0.02], 1e-11, 2000);
    let th = [p2[0], p2[1].exp(), p2[2]];
    let (th, ll) = match gev_newton(
        plain_eval(data),
        |t| gev_hessian(unweighted(data), t),
        th,
        1e-10,
        50,
    ) {
        Some(r) => r,
        // At the ξ bound or with an indefinite Hessian, keep the simplex optimum.
        None => (th, gev_ll(data, th)),
    };
    if !ll.is_finite() {
        return Err(StatsError::NoConvergence {
            family: "gev",
            reason: "no feasible point found".into(),
        });
    }
    let d = Gev::new(th[0], th[1], th[2])?;
    Ok(Fit::new(d.into(), ll, data.len()))
}

/// GEV MLE started from `start` (a warm start, e.g. the full-sample fit for a bootstrap resample):
/// Newton from `start`, falling back to [`fit_gev`] when it fails or `start` is infeasible.
pub fn fit_gev_from(data: &[f64], start: &Gev) -> Result<Fit, StatsError> {
    check_data(data, 3)?;
    match gev_newton(
        plain_eval(data),
        |t| gev_hessian(unweighted(data), t),
        [start.mu, start.sigma, start.xi],
        1e-10,
        50,
    ) {
        Some((th, ll)) => Ok(Fit::new(
            Gev::new(th[0], th[1], th[2])?.into(),
            ll,
            data.len(),
        )),
        None => fit_gev(data),
    }
}

/// Repeated refits of one family on resamples of the same data set (the bootstrap).
///
/// A resample is given as multinomial counts over the original points ([`Refitter::fit_counts`]),
/// so every family fits a weighted likelihood over the distinct points, with the logarithms of the
/// data computed once. Normal and LogNormal are closed forms, Gumbel and Weibull the safeguarded
/// Newton of [`fit_gumbel`]/[`fit_weibull`]. For the GEV each refit is Newton's method from the
/// full-sample MLE (a resample's MLE is within a few standard errors of it) with the analytic
/// Hessian, one [`gev_counted_pass`] per step, converged to steps below 1e-9σ (μ, σ) and 1e-9
/// (ξ): about four passes from the warm start, the first of them (at the full-sample MLE, the
/// same θ for every resample) from per-point values computed once (for data sets of up to
/// [`GEV_VALUES_MAX_POINTS`]; the same bits either way); [`fit_gev`] on the expanded
/// resample is the fallback (a step that does not raise ln L, or a Hessian that is not negative
/// definite).
#[derive(Debug, Clone)]
pub struct Refitter {
    family: Family,
    logs: Vec<f64>,
    /// The full-sample GEV parameters (μ, σ, ξ), the refits' start.
    gev: Option<[f64; 3]>,
    /// The per-point values of the GEV pass at that start, for every data point (the first pass
    /// of every refit: [`gev_pass_from_values`]); empty when not a GEV.
    gev_values: Vec<[f64; GEV_SUMS]>,
}

impl Refitter {
    /// Prepares refits of `full.family()` around the full-sample fit `full` of `data`.
    pub fn new(full: &Fit, data: &[f64]) -> Self {
        let gev = match full.dist {
            Distribution::Gev(g) => Some([g.mu, g.sigma, g.xi]),
            _ => None,
        };
        // only while they stay in a core's L2 cache (2 MB, 80 bytes per point): from memory,
        // weighting the stored values is slower than evaluating the points again
        let gev_values = gev
            .filter(|_| data.len() <= GEV_VALUES_MAX_POINTS)
            .and_then(|th| gev_values_at(data, th))
            .unwrap_or_default();
        let logs = match full.family() {
            Family::LogNormal | Family::Weibull if data.iter().all(|&v| v > 0.0) => {
                data.iter().map(|v| v.ln()).collect()
            }
            _ => Vec::new(),
        };
        Self {
            family: full.family(),
            logs,
            gev,
            gev_values,
        }
    }

    pub fn family(&self) -> Family {
        self.family
    }

    /// Fits the family to the resample that holds `data[i]` `counts[i]` times; `data` must be the
    /// data set given to [`Refitter::new`]. Equivalent to [`fit`] on the expanded resample.
    pub fn fit_counts(&self, data: &[f64], counts: &[u32]) -> Result<Fit, StatsError> {
        assert_eq!(data.len(), counts.len(), "one count per data point");
        let n: usize = counts.iter().map(|&c| c as usize).sum();
        let needed = if self.family == Family::Gev { 3 } else { 2 };
        if n < needed {
            return Err(StatsError::TooFewPoints { needed, got: n });
        }
        // the drawn points, compacted without a branch per point (which of them is drawn is
        // random: a branch would be mispredicted a third of the time)
        let (mut xs, mut ws) = (vec![0.0; data.len()], vec![0.0; data.len()]);
        let mut ls = vec![0.0; self.logs.len()];
        let mut idx = vec![0usize; self.gev_values.len()];
        let mut k = 0;
        for (i, (&x, &c)) in data.iter().zip(counts).enumerate() {
            xs[k] = x;
            ws[k] = c as f64;
            if let Some(l) = self.logs.get(i) {
                ls[k] = *l;
            }
            if let Some(j) = idx.get_mut(k) {
                *j = i;
            }
            k += (c > 0) as usize;
        }
        xs.truncate(k);
        ws.truncate(k);
        ls.truncate(k.min(ls.len()));
        idx.truncate(k.min(idx.len()));
        check_data(&xs, 1)?;
        let sample = Weighted {
            x: &xs,
            w: Some(&ws),
        };
        let logs = Weighted {
            x: &ls,
            w: Some(&ws),
        };
        let expanded = || -> Vec<f64> {
            data.iter()
                .zip(counts)
                .flat_map(|(&x, &c)| std::iter::repeat_n(x, c as usize))
                .collect()
        };
        match self.family {
            Family::Normal => normal_weighted(sample),
            Family::Gumbel => gumbel_weighted(sample),
            Family::LogNormal | Family::Weibull if ls.is_empty() => fit(self.family, &expanded()),
            Family::LogNormal => lognormal_from_logs(logs),
            Family::Weibull => weibull_from_logs(logs),
            Family::Gev => {
                if let Some(th) = self.gev {
                    // the first pass is at the start θ: from the values computed once
                    let pass = |t: [f64; 3]| {
                        if t == th && idx.len() == xs.len() {
                            gev_pass_from_values(&self.gev_values, &idx, &ws, t)
                        } else {
                            gev_counted_pass(&xs, &ws, t)
                        }
                    };
                    if let Some((t, ll)) = gev_newton(pass, |_| None, th, 1e-9, 50) {
                        return Ok(Fit::new(Gev::new(t[0], t[1], t[2])?.into(), ll, n));
                    }
                }
                fit_gev(&expanded())
            }
        }
    }
}

/// Finite-difference steps for the observed information, per parameter.
fn info_steps(dist: &Distribution) -> Vec<f64> {
    match *dist {
        Distribution::Normal(d) => vec![1e-3 * d.sigma; 2],
        Distribution::LogNormal(d) => vec![1e-3 * d.sigma; 2],
        Distribution::Gumbel(d) => vec![1e-3 * d.beta; 2],
        Distribution::Gev(d) => vec![1e-3 * d.sigma, 1e-3 * d.sigma, 1e-3],
        Distribution::Weibull(d) => vec![1e-3 * d.k, 1e-3 * d.lambda / d.k],
    }
}

/// Asymptotic covariance of the MLE, the inverse of the observed information −∂²ln L/∂θ² at
/// `dist`'s parameters (central second differences of ln L). Rows/columns in parameter order.
pub fn covariance(dist: &Distribution, data: &[f64]) -> Result<Vec<Vec<f64>>, StatsError> {
    let fam = dist.family();
    let th = dist.params();
    let k = th.len();
    let h = info_steps(dist);
    let ll =
        |t: &[f64]| -> Result<f64, StatsError> { Ok(fam.from_params(t)?.log_likelihood(data)) };
    let f0 = ll(&th)?;
    let mut hess = [[0.0; 3]; 3];
    for i in 0..k {
        for j in 0..=i {
            let v = if i == j {
                let mut p = th.clone();
                p[i] += h[i];
                let fp = ll(&p)?;
                p[i] = th[i] - h[i];
                let fm = ll(&p)?;
                (fp - 2.0 * f0 + fm) / (h[i] * h[i])
            } else {
                let mut s = 0.0;
                for (si, sj, w) in [
                    (1.0, 1.0, 1.0),
                    (1.0, -1.0, -1.0),
                    (-1.0, 1.0, -1.0),
                    (-1.0, -1.0, 1.0),
                ] {
                    let mut p = th.clone();
                    p[i] += si * h[i];
                    p[j] += sj * h[j];
                    s += w * ll(&p)?;
                }
                s / (4.0 * h[i] * h[j])
            };
            hess[i][j] = v;
            hess[j][i] = v;
        }
    }
    let bad =
        || StatsError::InvalidParameter("observed information is not positive definite".into());
    let mut cov = vec![vec![0.0; k]; k];
    for c in 0..k {
        let col = if k == 2 {
            let a = [[-hess[0][0], -hess[0][1]], [-hess[1][0], -hess[1][1]]];
            let mut e = [0.0; 2];
            e[c] = 1.0;
            solve_small(a, e).ok_or_else(bad)?.to_vec()
        } else {
            let a = hess.map(|r| r.map(|v| -v));
            let mut e = [0.0; 3];
            e[c] = 1.0;
            solve_small(a, e).ok_or_else(bad)?.to_vec()
        };
        for r in 0..k {
            cov[r][c] = col[r];
        }
    }
    if (0..k).any(|i| !(cov[i][i] > 0.0)) {
        return Err(bad());
    }
    Ok(cov)
}

/// Asymptotic standard errors √diag([`covariance`]).
pub fn standard_errors(dist: &Distribution, data: &[f64]) -> Result<Vec<f64>, StatsError> {
    Ok(covariance(dist, data)?
        .iter()
        .enumerate()
        .map(|(i, r)| r[i].sqrt())
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn gev_gradient_matches_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let d = Gev::new(1.1, 0.04, -0.2).unwrap();
        let x = d.sample_n(300, &mut rng);
        for th in [
            [1.1, 0.04, -0.2],
            [1.09, 0.05, 0.1],
            [1.1, 0.045, 0.0],
            [1.1, 0.045, 1e-5],
        ] {
            let (_, g) = gev_ll_grad(unweighted(&x), th).unwrap();
            for j in 0..3 {
                let h = if j == 2 { 1e-6 } else { 1e-6 * th[1] };
                let mut p = th;
                let mut q = th;
                p[j] += h;
                q[j] -= h;
                let fd = (gev_ll(&x, p) - gev_ll(&x, q)) / (2.0 * h);
                assert!(
                    (fd - g[j]).abs() <= 1e-5 * (1.0 + g[j].abs()),
                    "θ={th:?} j={j}: {fd} vs {}",
                    g[j]
                );
            }
        }
    }

    /// The bootstrap's one-pass kernel against the libm gradient and the finite-difference
    /// Hessian of that gradient, on count-weighted points, across ξ = 0 and the series switches;
    /// and the AVX2 build of the kernel gives the bits of the baseline build.
    #[test]
    fn counted_pass_matches_gradient_and_hessian_and_every_build() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let d = Gev::new(1.1, 0.04, -0.15).unwrap();
        // 301 points: the last block is padded
        let x = d.sample_n(301, &mut rng);
        let w: Vec<f64> = (0..x.len()).map(|i| (i % 4) as f64).collect();
        let data = Weighted { x: &x, w: Some(&w) };
        for th in [
            [1.1, 0.04, -0.15],
            [1.095, 0.045, 0.1],
            [1.1, 0.04, 0.0],
            [1.1, 0.04, 2e-5],
            [1.1, 0.04, -3e-3],
        ] {
            let e = gev_counted_pass(&x, &w, th).unwrap();
            let (ll, g) = gev_ll_grad(data, th).unwrap();
            // the libm and branch-free functions differ by ≤ 2 ulp per point
            assert!(
                (e.ll - ll).abs() <= 1e-12 * ll.abs(),
                "θ={th:?}: {} vs {ll}",
                e.ll
            );
            for j in 0..3 {
                assert!(
                    (e.grad[j] - g[j]).abs() <= 1e-9 * (1.0 + g[j].abs()),
                    "θ={th:?} j={j}: {} vs {}",
                    e.grad[j],
                    g[j]
                );
            }
            // central differences of the gradient: truncation O(h²) with h = 1e-4σ, 1e-4
            let fd = gev_hessian(data, th).unwrap();
            let h = e.hess.unwrap();
            let scale = (0..3).map(|i| fd[i][i].abs()).fold(0.0, f64::max);
            for i in 0..3 {
                for j in 0..3 {
                    assert!(
                        (h[i][j] - fd[i][j]).abs() <= 1e-5 * scale,
                        "θ={th:?} H[{i}][{j}]: {} vs {}",
                        h[i][j],
                        fd[i][j]
                    );
                }
            }
            // every build the CPU runs, and the pass from precomputed values, give the bits of
            // the baseline build
            let same = |a: &LlEval, what: &str| {
                let bits = |e: &LlEval| {
                    let mut v = vec![e.ll.to_bits()];
                    v.extend(e.grad.iter().map(|g| g.to_bits()));
                    v.extend(e.hess.unwrap().iter().flatten().map(|h| h.to_bits()));
                    v
                };
                assert_eq!(bits(a), bits(&e), "θ={th:?}: {what}");
            };
            same(&gev_counted_pass_body(&x, &w, th).unwrap(), "baseline");
            #[cfg(target_arch = "x86_64")]
            {
                if std::arch::is_x86_feature_detected!("avx2") {
                    same(
                        &unsafe { gev_counted_pass_avx2(&x, &w, th) }.unwrap(),
                        "AVX2",
                    );
                }
                if std::arch::is_x86_feature_detected!("avx512f") {
                    same(
                        &unsafe { gev_counted_pass_avx512(&x, &w, th) }.unwrap(),
                        "AVX-512",
                    );
                }
            }
            let values = gev_values_at(&x, th).unwrap();
            let idx: Vec<usize> = (0..x.len()).collect();
            same(
                &gev_pass_from_values(&values, &idx, &w, th).unwrap(),
                "precomputed",
            );
        }
        // outside the support (a point below μ − σ/ξ for ξ > 0)
        assert!(gev_counted_pass(&x, &w, [1.2, 0.04, 0.5]).is_none());
    }

    #[test]
    fn psi_series_matches_direct() {
        for &v in &[-9e-4, -1e-4, 1e-4, 9.9e-4] {
            let direct = (f64::ln_1p(v) - v / (1.0 + v)) / (v * v);
            assert!((gev_psi(v) - direct).abs() < 1e-9);
        }
        assert!((gev_psi(0.5) - ((1.5f64).ln() - 1.0 / 3.0) / 0.25).abs() < 1e-15);
    }

    #[test]
    fn select_best_prefers_simpler_within_two() {
        let n = Normal::new(0.0, 1.0).unwrap().into();
        let g = Gev::new(0.0, 1.0, 0.0).unwrap().into();
        // GEV better by 1.5 in AIC: the 2-parameter model is kept.
        let fits = [Fit::new(n, -100.0, 50), Fit::new(g, -98.25, 50)];
        assert_eq!(select_best(&fits), Some(0));
        // Better by 2.5: the GEV is selected.
        let fits = [Fit::new(n, -100.0, 50), Fit::new(g, -97.75, 50)];
        assert_eq!(select_best(&fits), Some(1));
        assert_eq!(select_best(&[]), None);
    }

    #[test]
    fn fits_reject_bad_data() {
        assert!(matches!(
            fit_normal(&[1.0]),
            Err(StatsError::TooFewPoints { .. })
        ));
        assert!(matches!(
            fit_normal(&[1.0, f64::NAN]),
            Err(StatsError::NonFinite { index: 1 })
        ));
        assert!(matches!(
            fit_gumbel(&[1.0, 1.0, 1.0]),
            Err(StatsError::ZeroSpread)
        ));
        assert!(matches!(
            fit_weibull(&[1.0, -1.0]),
            Err(StatsError::OutsideSupport { .. })
        ));
        assert!(matches!(
            fit_lognormal(&[0.0, 1.0]),
            Err(StatsError::OutsideSupport { .. })
        ));
    }
}

//! Weighted least-squares fits of a design formula to the characteristic (1 + I) of the points.
//!
//! Each point i has the characteristic value yᵢ and a bootstrap interval at level γ; its standard
//! error is taken as σᵢ = (upper − lower)/(2 z), z = Φ⁻¹((1 + γ)/2) (the half-width of a normal
//! interval). The fit minimises χ² = Σ ((yᵢ − f(xᵢ; p))/σᵢ)² by Levenberg–Marquardt with the exact
//! Jacobian of the formula (`expr`), on parameters scaled to unit curvature. The parameter
//! covariance is (JᵀJ)⁻¹ of the weighted residuals at the minimum — the uncertainty implied by the
//! per-point intervals (scipy's `curve_fit(..., absolute_sigma=True)`). χ²/dof near 1 means the
//! formula fits within the intervals; the errors scaled by √(χ²/dof) are reported beside them
//! for formulas that do not.

use anyhow::{anyhow, bail, Result};
use serde::{Deserialize, Serialize};

use super::expr::{Expr, Vars};
use crate::linalg::{DMat, Lu};

/// Named forms: (name, formula, start values).
pub const FORMS: &[(&str, &str, &[f64])] = &[
    ("aashto", "1 + a/(L + b)", &[15.24, 38.1]),
    ("jtg", "1 + a*ln(f1) - b", &[0.1767, 0.0157]),
    ("constant", "1 + a", &[0.3]),
];

/// The formula of a named form, or the text itself as a user formula; start values (user
/// formulas: 0.1 for every parameter unless given).
pub fn form(name_or_formula: &str) -> Result<(Expr, Vec<f64>)> {
    if let Some((_, text, start)) = FORMS.iter().find(|(n, _, _)| *n == name_or_formula) {
        return Ok((Expr::parse(text)?, start.to_vec()));
    }
    let e = Expr::parse(name_or_formula).map_err(|err| {
        anyhow!(
            "{err} (--form takes {} or a formula in L and f1)",
            FORMS.iter().map(|f| f.0).collect::<Vec<_>>().join(", ")
        )
    })?;
    let n = e.params.len();
    Ok((e, vec![0.1; n]))
}

/// Start values to try for a named form on these points: its own start, and for `aashto` also a
/// hyperbola with its pole beyond the longest span (b = −2 L_max, a giving the points' mean
/// allowance at their mean span), which describes allowances that rise with L.
pub fn starts(name: &str, start: &[f64], pts: &[FitPoint]) -> Vec<Vec<f64>> {
    let mut v = vec![start.to_vec()];
    if name == "aashto" && !pts.is_empty() {
        let n = pts.len() as f64;
        let l_max = pts.iter().fold(0.0f64, |m, p| m.max(p.x.l));
        let l_mean = pts.iter().map(|p| p.x.l).sum::<f64>() / n;
        let m = pts.iter().map(|p| p.y - 1.0).sum::<f64>() / n;
        v.push(vec![m * (l_mean - 2.0 * l_max), -2.0 * l_max]);
    }
    v
}

/// The best (lowest χ²) of the fits from several starts; the first error when all fail.
pub fn fit_best(e: &Expr, pts: &[FitPoint], starts: &[Vec<f64>]) -> Result<FitResult> {
    let mut best: Option<FitResult> = None;
    let mut first_err = None;
    for s in starts {
        match fit(e, pts, s) {
            Ok(r) if best.as_ref().is_none_or(|b| r.chi2 < b.chi2) => best = Some(r),
            Ok(_) => {}
            Err(err) => {
                first_err.get_or_insert(err);
            }
        }
    }
    best.ok_or_else(|| first_err.unwrap_or_else(|| anyhow!("no start values")))
}

/// One point of a fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitPoint {
    pub x: Vars,
    pub y: f64,
    pub sigma: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FittedParameter {
    pub name: String,
    pub value: f64,
    /// From the per-point intervals.
    pub std_error: f64,
    /// Scaled by √(χ²/dof).
    pub std_error_scaled: f64,
}

/// The result of a fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitResult {
    pub parameters: Vec<FittedParameter>,
    pub covariance: Vec<Vec<f64>>,
    pub chi2: f64,
    pub dof: usize,
    pub reduced_chi2: f64,
    pub n_points: usize,
    pub iterations: usize,
}

impl FitResult {
    pub fn values(&self) -> Vec<f64> {
        self.parameters.iter().map(|p| p.value).collect()
    }
}

/// Weighted residuals rᵢ = (yᵢ − f)/σᵢ and Jacobian Jᵢⱼ = (∂f/∂pⱼ)/σᵢ.
fn residuals(e: &Expr, pts: &[FitPoint], p: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>, f64) {
    let mut r = Vec::with_capacity(pts.len());
    let mut j = Vec::with_capacity(pts.len());
    for q in pts {
        let (v, g) = e.eval_grad(q.x, p);
        r.push((q.y - v) / q.sigma);
        j.push(g.into_iter().map(|d| d / q.sigma).collect());
    }
    let chi2 = r.iter().map(|x| x * x).sum();
    (r, j, chi2)
}

/// JᵀJ and Jᵀr.
fn normal_equations(r: &[f64], j: &[Vec<f64>], m: usize) -> (DMat, Vec<f64>) {
    let mut a = DMat::zeros(m, m);
    let mut g = vec![0.0; m];
    for (ri, ji) in r.iter().zip(j) {
        for u in 0..m {
            g[u] += ji[u] * ri;
            for v in 0..m {
                a[(u, v)] += ji[u] * ji[v];
            }
        }
    }
    (a, g)
}

/// Solves (A + λ·diag A) δ = g on the parameters scaled by diag(A)^(−1/2); λ = 0 gives the
/// Gauss–Newton step. Returns δ, or None when the system is singular.
fn damped_step(a: &DMat, g: &[f64], lambda: f64) -> Option<Vec<f64>> {
    let m = g.len();
    let s: Vec<f64> = (0..m).map(|k| 1.0 / a[(k, k)].max(1e-300).sqrt()).collect();
    let mut b = DMat::zeros(m, m);
    for u in 0..m {
        for v in 0..m {
            b[(u, v)] = a[(u, v)] * s[u] * s[v];
        }
        b[(u, u)] += lambda;
    }
    let lu = Lu::new(&b).ok()?;
    let mut y: Vec<f64> = (0..m).map(|k| g[k] * s[k]).collect();
    let mut w = vec![0.0; m];
    lu.solve_in_place(&mut y, &mut w);
    Some((0..m).map(|k| y[k] * s[k]).collect())
}

/// (JᵀJ)⁻¹ through the scaled system.
fn inverse(a: &DMat) -> Option<Vec<Vec<f64>>> {
    let m = a.n_rows;
    let mut cov = vec![vec![0.0; m]; m];
    for k in 0..m {
        let mut e = vec![0.0; m];
        e[k] = 1.0;
        let col = damped_step(a, &e, 0.0)?;
        for u in 0..m {
            cov[u][k] = col[u];
        }
    }
    Some(cov)
}

/// Fits `e` to the points from `start`.
pub fn fit(e: &Expr, pts: &[FitPoint], start: &[f64]) -> Result<FitResult> {
    let m = e.params.len();
    if start.len() != m {
        bail!(
            "formula `{}` has {m} parameters ({}) but {} start values were given",
            e.text,
            e.params.join(", "),
            start.len()
        );
    }
    if pts.len() < m {
        bail!(
            "{} points cannot determine the {m} parameters of `{}`",
            pts.len(),
            e.text
        );
    }
    for (i, q) in pts.iter().enumerate() {
        if !(q.sigma > 0.0 && q.sigma.is_finite() && q.y.is_finite()) {
            bail!(
                "fit point {i} has no usable value and interval (y = {}, σ = {})",
                q.y,
                q.sigma
            );
        }
    }
    let mut p = start.to_vec();
    let (mut r, mut j, mut chi2) = residuals(e, pts, &p);
    if !chi2.is_finite() {
        bail!(
            "formula `{}` is not finite at the start values {:?}: give --start",
            e.text,
            start
        );
    }
    let mut lambda = 1e-3;
    let mut iterations = 0;
    while iterations < 500 {
        iterations += 1;
        let (a, g) = normal_equations(&r, &j, m);
        let Some(d) = damped_step(&a, &g, lambda) else {
            lambda *= 10.0;
            if lambda > 1e12 {
                break;
            }
            continue;
        };
        let trial: Vec<f64> = p.iter().zip(&d).map(|(x, dx)| x + dx).collect();
        let (r2, j2, c2) = residuals(e, pts, &trial);
        if c2.is_finite() && c2 <= chi2 {
            let small_step = d
                .iter()
                .zip(&trial)
                .all(|(dx, x)| dx.abs() <= 1e-12 * (x.abs() + 1e-12));
            let small_gain = chi2 - c2 <= 1e-14 * chi2.max(1e-300);
            p = trial;
            (r, j, chi2) = (r2, j2, c2);
            lambda = (lambda / 10.0).max(1e-15);
            if small_step || small_gain {
                break;
            }
        } else {
            lambda *= 10.0;
            if lambda > 1e12 {
                break;
            }
        }
    }
    let (a, _) = normal_equations(&r, &j, m);
    let cov = inverse(&a).ok_or_else(|| {
        anyhow!(
            "the fit of `{}` ended at {} where the points do not determine its parameters (singular normal equations): the formula does not describe these points from this start; try --start, another --form, or points spread over L and f1",
            e.text,
            e.params
                .iter()
                .zip(&p)
                .map(|(n, v)| format!("{n} = {v:.4e}"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    })?;
    let dof = pts.len() - m;
    let reduced = if dof > 0 { chi2 / dof as f64 } else { f64::NAN };
    let scale = if dof > 0 { reduced.sqrt() } else { f64::NAN };
    Ok(FitResult {
        parameters: e
            .params
            .iter()
            .enumerate()
            .map(|(k, name)| {
                let se = cov[k][k].max(0.0).sqrt();
                FittedParameter {
                    name: name.clone(),
                    value: p[k],
                    std_error: se,
                    std_error_scaled: se * scale,
                }
            })
            .collect(),
        covariance: cov,
        chi2,
        dof,
        reduced_chi2: reduced,
        n_points: pts.len(),
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A linear formula: LM must land on the closed-form weighted least-squares solution.
    #[test]
    fn linear_form_matches_the_normal_equations() {
        let (e, start) = form("jtg").unwrap();
        let pts: Vec<FitPoint> = [
            (1.6, 1.08, 0.01),
            (2.5, 1.15, 0.02),
            (4.0, 1.21, 0.015),
            (7.0, 1.33, 0.03),
        ]
        .iter()
        .map(|&(f1, y, sigma)| FitPoint {
            x: Vars { l: 0.0, f1 },
            y,
            sigma,
        })
        .collect();
        let r = fit(&e, &pts, &start).unwrap();
        // y − 1 = a·u − b, u = ln f1: weighted normal equations by hand
        let (mut sw, mut su, mut suu, mut sy, mut suy) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for q in &pts {
            let (w, u, y) = (1.0 / (q.sigma * q.sigma), q.x.f1.ln(), q.y - 1.0);
            sw += w;
            su += w * u;
            suu += w * u * u;
            sy += w * y;
            suy += w * u * y;
        }
        let det = sw * suu - su * su;
        let a = (sw * suy - su * sy) / det;
        let c = (suu * sy - su * suy) / det; // intercept = −b
        assert!((r.parameters[0].value - a).abs() < 1e-10, "{r:?}");
        assert!((r.parameters[1].value + c).abs() < 1e-10);
        assert!((r.parameters[0].std_error - (sw / det).sqrt()).abs() < 1e-10);
        assert!((r.parameters[1].std_error - (suu / det).sqrt()).abs() < 1e-10);
        assert_eq!(r.dof, 2);
    }

    #[test]
    fn errors() {
        let (e, start) = form("aashto").unwrap();
        let one = [FitPoint {
            x: Vars { l: 20.0, f1: 1.0 },
            y: 1.2,
            sigma: 0.01,
        }];
        assert!(fit(&e, &one, &start)
            .unwrap_err()
            .to_string()
            .contains("cannot determine"));
        let same = [one[0], one[0], one[0]];
        let err = fit(&e, &same, &start).unwrap_err().to_string();
        assert!(err.contains("do not determine its parameters"), "{err}");
        assert!(form("1 + q*").is_err());
    }
}

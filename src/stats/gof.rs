//! Goodness of fit: Kolmogorov–Smirnov and Anderson–Darling.
//!
//! Both statistics are computed against a fully specified continuous distribution F:
//! - KS: D = max(D⁺, D⁻), D⁺ = maxᵢ(i/n − F(x₍ᵢ₎)), D⁻ = maxᵢ(F(x₍ᵢ₎) − (i−1)/n).
//!   p-value P(Dₙ ≥ D) from the exact Kolmogorov distribution by the matrix method of Marsaglia,
//!   Tsang & Wang (2003, J. Stat. Softw. 8(18)) when its matrix order 2⌊nD⌋ + 1 ≤ 199 (always so
//!   for n ≤ 2600 unless the p-value is below ~1e-6); in the far tail (nD² > 7.24, or > 3.76 with
//!   n > 99) their closed approximation 2exp(−(2.000071 + 0.331/√n + 1.409/n) nD²); otherwise (large
//!   n) the Pelz & Good (1976) expansion K₀ + K₁/√n + K₂/n + K₃/n^1.5 of the Li-Chien/Korolyuk
//!   series (as in scipy's `kstwo`, Simard & L'Ecuyer 2011), accurate to about 1e-6. The classical
//!   asymptotic series Q(λ) with Stephens' (1970) correction λ = (√n + 0.12 + 0.11/√n)D is offered
//!   as [`ks_pvalue_stephens`] (error up to ~6e-3 at n = 200).
//! - AD: A² = −n − (1/n) Σᵢ (2i − 1)[ln F(x₍ᵢ₎) + ln(1 − F(x₍ₙ₊₁₋ᵢ₎))]; p-value from Marsaglia &
//!   Marsaglia (2004, J. Stat. Softw. 9(2)): the asymptotic cdf `adinf` (|error| < 2e-6) plus the
//!   finite-n correction `errfix` (accurate to about 1e-5 for n ≥ 5).
//!
//! With parameters estimated from the same data the statistics are smaller than for a fully
//! specified F, so these p-values are conservative (too large) and serve only as a screen; they are
//! exact (KS) or near-exact (AD) only for distributions fixed in advance.

use serde::{Deserialize, Serialize};

use super::dist::ContinuousDistribution;
use super::{check_data, StatsError};

/// How a KS p-value was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KsMethod {
    /// Exact Kolmogorov distribution (Marsaglia–Tsang–Wang matrix power).
    Exact,
    /// Marsaglia–Tsang–Wang right-tail approximation (p ≲ 1e-6, about 7 digits).
    Tail,
    /// Pelz–Good asymptotic expansion (large n, about 6 digits).
    PelzGood,
}

/// Result of a one-sample Kolmogorov–Smirnov test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KsResult {
    /// D = sup |Fₙ(x) − F(x)|.
    pub statistic: f64,
    /// P(Dₙ ≥ D) under H₀ (conservative with fitted parameters).
    pub p_value: f64,
    pub n: usize,
    pub method: KsMethod,
}

/// Result of a one-sample Anderson–Darling test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AdResult {
    /// A².
    pub statistic: f64,
    /// P(A²ₙ ≥ A²) under H₀ (conservative with fitted parameters).
    pub p_value: f64,
    pub n: usize,
}

fn sorted_copy(data: &[f64]) -> Vec<f64> {
    let mut s = data.to_vec();
    s.sort_by(f64::total_cmp);
    s
}

/// KS statistic D of ascending `sorted` data against `dist`.
pub fn ks_statistic_sorted<D: ContinuousDistribution + ?Sized>(sorted: &[f64], dist: &D) -> f64 {
    ks_statistic_sorted_by(sorted, |x| dist.cdf(x))
}

/// KS statistic D = sup |F_n − F| of ascending `sorted` data against the cdf `cdf`.
pub fn ks_statistic_sorted_by(sorted: &[f64], cdf: impl Fn(f64) -> f64) -> f64 {
    let nf = sorted.len() as f64;
    let mut d: f64 = 0.0;
    for (i, &x) in sorted.iter().enumerate() {
        let f = cdf(x);
        d = d.max((i + 1) as f64 / nf - f).max(f - i as f64 / nf);
    }
    d
}

/// KS statistic D of unsorted `data` against the cdf `cdf`.
pub fn ks_statistic(data: &[f64], cdf: impl Fn(f64) -> f64) -> f64 {
    ks_statistic_sorted_by(&sorted_copy(data), cdf)
}

/// One-sample KS test of `data` against `dist`.
pub fn ks_test<D: ContinuousDistribution + ?Sized>(
    data: &[f64],
    dist: &D,
) -> Result<KsResult, StatsError> {
    check_data(data, 1)?;
    Ok(ks_test_sorted(&sorted_copy(data), dist))
}

/// [`ks_test`] on data already sorted ascending.
pub fn ks_test_sorted<D: ContinuousDistribution + ?Sized>(sorted: &[f64], dist: &D) -> KsResult {
    let d = ks_statistic_sorted(sorted, dist);
    let (p_value, method) = ks_pvalue(sorted.len(), d);
    KsResult {
        statistic: d,
        p_value,
        n: sorted.len(),
        method,
    }
}

/// Largest matrix order used by the exact method (cost ∝ m³ log n).
const MTW_MAX_ORDER: usize = 199;

/// P(Dₙ ≥ d) for the two-sided one-sample KS statistic, with the method used (see module docs).
pub fn ks_pvalue(n: usize, d: f64) -> (f64, KsMethod) {
    if n == 0 || d.is_nan() {
        return (f64::NAN, KsMethod::Exact);
    }
    let nf = n as f64;
    if d <= 0.5 / nf {
        // Dₙ ≥ 1/(2n) always.
        return (1.0, KsMethod::Exact);
    }
    if d >= 1.0 {
        return (0.0, KsMethod::Exact);
    }
    let s = d * d * nf;
    if s > 7.24 || (s > 3.76 && n > 99) {
        let p = 2.0 * (-(2.000071 + 0.331 / nf.sqrt() + 1.409 / nf) * s).exp();
        return (p.min(1.0), KsMethod::Tail);
    }
    let k = (nf * d) as usize + 1;
    if 2 * k - 1 <= MTW_MAX_ORDER {
        (
            (1.0 - kolmogorov_cdf_exact(n, d)).clamp(0.0, 1.0),
            KsMethod::Exact,
        )
    } else {
        (
            (1.0 - kolmogorov_cdf_pelz_good(n, d)).clamp(0.0, 1.0),
            KsMethod::PelzGood,
        )
    }
}

/// Asymptotic p-value Q(λ) with Stephens' correction λ = (√n + 0.12 + 0.11/√n)·d.
pub fn ks_pvalue_stephens(n: usize, d: f64) -> f64 {
    let sn = (n as f64).sqrt();
    kolmogorov_sf((sn + 0.12 + 0.11 / sn) * d)
}

/// Survival function of the Kolmogorov distribution, Q(λ) = 2 Σₖ₌₁^∞ (−1)^(k−1) e^(−2k²λ²)
/// (for λ < 1.18 evaluated as 1 − (√(2π)/λ) Σₖ e^(−(2k−1)²π²/(8λ²))).
pub fn kolmogorov_sf(lambda: f64) -> f64 {
    if !(lambda > 0.0) {
        return 1.0;
    }
    if lambda < 1.18 {
        let c = -std::f64::consts::PI.powi(2) / (8.0 * lambda * lambda);
        let mut s = 0.0;
        for k in 1..=20 {
            let j = (2 * k - 1) as f64;
            let t = (c * j * j).exp();
            s += t;
            if t < 1e-17 * s {
                break;
            }
        }
        (1.0 - (2.0 * std::f64::consts::PI).sqrt() / lambda * s).clamp(0.0, 1.0)
    } else {
        let mut s = 0.0;
        let mut sign = 1.0;
        for k in 1..=100 {
            let kf = k as f64;
            let t = (-2.0 * kf * kf * lambda * lambda).exp();
            s += sign * t;
            sign = -sign;
            if t < 1e-17 * s.abs() {
                break;
            }
        }
        (2.0 * s).clamp(0.0, 1.0)
    }
}

/// P(Dₙ ≤ d) by the Pelz & Good (1976) expansion (port of the formulation in scipy's
/// `_kolmogn_PelzGood`): K₀(z) + K₁(z)/√n + K₂(z)/n + K₃(z)/n^1.5, z = d√n, each Kⱼ summed in
/// the Jacobi-theta form that converges fast for small z.
pub fn kolmogorov_cdf_pelz_good(n: usize, d: f64) -> f64 {
    use std::f64::consts::PI;
    if !(d > 0.0) {
        return 0.0;
    }
    if d >= 1.0 {
        return 1.0;
    }
    let nf = n as f64;
    let z = nf.sqrt() * d;
    let (z2, z3, z4, z6) = (z * z, z * z * z, z.powi(4), z.powi(6));
    let (pi2, pi4, pi6) = (PI * PI, PI.powi(4), PI.powi(6));
    let sqrt2pi = (2.0 * PI).sqrt();
    let qlog = -pi2 / 8.0 / z2;
    if qlog < -708.0 {
        return 0.0;
    }
    let q = qlog.exp();
    let k1a = -z2;
    let k1b = pi2 / 4.0;
    let k2a = 6.0 * z6 + 2.0 * z4;
    let k2b = (2.0 * z4 - 5.0 * z2) * pi2 / 4.0;
    let k2c = pi4 * (1.0 - 2.0 * z2) / 16.0;
    let k3d = pi6 * (5.0 - 30.0 * z2) / 64.0;
    let k3c = pi4 * (-60.0 * z2 + 212.0 * z4) / 16.0;
    let k3b = pi2 * (135.0 * z4 - 96.0 * z6) / 4.0;
    let k3a = -30.0 * z6 - 90.0 * z.powi(8);
    let maxk = (16.0 * z / PI).ceil().max(1.0) as usize;
    let mut kk = [0.0f64; 4];
    // Horner in q over odd m = 2k − 1: consecutive odd squares differ by 8k.
    for k in (1..=maxk).rev() {
        let m = (2 * k - 1) as f64;
        let (m2, m4, m6) = (m * m, m.powi(4), m.powi(6));
        let qp = q.powi(8 * k as i32);
        let c = [
            1.0,
            k1a + k1b * m2,
            k2a + k2b * m2 + k2c * m4,
            k3a + k3b * m2 + k3c * m4 + k3d * m6,
        ];
        for j in 0..4 {
            kk[j] = kk[j] * qp + c[j];
        }
    }
    let den = [z, 6.0 * z4, 72.0 * z.powi(7), 6480.0 * z.powi(10)];
    for j in 0..4 {
        kk[j] *= q * sqrt2pi / den[j];
    }
    // The sums over all integers k in K₂ and K₃.
    let q2 = (-pi2 / 2.0 / z2).exp();
    let (mut s2, mut s3) = (0.0, 0.0);
    for k in 1..=maxk {
        let kf = k as f64;
        let w = kf * kf * q2.powi((k * k) as i32);
        s2 += w;
        s3 += (3.0 * z2 - pi2 * kf * kf) * w;
    }
    kk[2] += s2 * pi2 * sqrt2pi / (-36.0 * z3);
    kk[3] += s3 * pi2 * sqrt2pi / (216.0 * z6);
    kk[0] + kk[1] / nf.sqrt() + kk[2] / nf + kk[3] / nf.powf(1.5)
}

/// Exact P(Dₙ < d) by Marsaglia, Tsang & Wang (2003): the (k, k) element of Hⁿ·n!/nⁿ, with
/// k = ⌊nd⌋ + 1, m = 2k − 1, h = k − nd and the m×m matrix H of their paper. Powers are scaled
/// by 10^±140 to stay in range. Cost O(m³ log n).
pub fn kolmogorov_cdf_exact(n: usize, d: f64) -> f64 {
    let nf = n as f64;
    if d <= 0.5 / nf {
        return 0.0;
    }
    if d >= 1.0 {
        return 1.0;
    }
    let k = (nf * d) as usize + 1;
    let m = 2 * k - 1;
    let h = k as f64 - nf * d;
    let mut hm = vec![0.0; m * m];
    for i in 0..m {
        for j in 0..m {
            hm[i * m + j] = if i + 1 >= j { 1.0 } else { 0.0 };
        }
    }
    for i in 0..m {
        hm[i * m] -= h.powi(i as i32 + 1);
        hm[(m - 1) * m + i] -= h.powi((m - i) as i32);
    }
    if 2.0 * h - 1.0 > 0.0 {
        hm[(m - 1) * m] += (2.0 * h - 1.0).powi(m as i32);
    }
    for i in 0..m {
        for j in 0..m {
            if i + 1 > j {
                for g in 1..=(i + 1 - j) {
                    hm[i * m + j] /= g as f64;
                }
            }
        }
    }
    let (q, mut eq) = mat_power(&hm, m, n);
    let mut s = q[(k - 1) * m + k - 1];
    for i in 1..=n {
        s = s * i as f64 / nf;
        if s < 1e-140 {
            s *= 1e140;
            eq -= 140;
        }
    }
    s * 10f64.powi(eq)
}

fn mat_mul(a: &[f64], b: &[f64], m: usize) -> Vec<f64> {
    let mut c = vec![0.0; m * m];
    for i in 0..m {
        for k in 0..m {
            let aik = a[i * m + k];
            if aik == 0.0 {
                continue;
            }
            let (row_c, row_b) = (&mut c[i * m..(i + 1) * m], &b[k * m..(k + 1) * m]);
            for (cj, bj) in row_c.iter_mut().zip(row_b) {
                *cj += aik * bj;
            }
        }
    }
    c
}

/// Aⁿ as (matrix, decimal exponent), rescaled by 1e-140 whenever the centre element exceeds 1e140.
fn mat_power(a: &[f64], m: usize, n: usize) -> (Vec<f64>, i32) {
    if n == 1 {
        return (a.to_vec(), 0);
    }
    let (v, ev) = mat_power(a, m, n / 2);
    let b = mat_mul(&v, &v, m);
    let eb = 2 * ev;
    let (mut v, mut ev) = if n % 2 == 0 {
        (b, eb)
    } else {
        (mat_mul(a, &b, m), eb)
    };
    if v[(m / 2) * m + m / 2] > 1e140 {
        for x in v.iter_mut() {
            *x *= 1e-140;
        }
        ev += 140;
    }
    (v, ev)
}

/// Anderson–Darling A² of ascending `sorted` data against `dist` (+∞ if a point has F = 0 or 1).
pub fn ad_statistic_sorted<D: ContinuousDistribution + ?Sized>(sorted: &[f64], dist: &D) -> f64 {
    let n = sorted.len();
    let nf = n as f64;
    let mut s = 0.0;
    for i in 0..n {
        let lf = dist.cdf(sorted[i]).ln();
        let ls = dist.sf(sorted[n - 1 - i]).ln();
        s += (2 * i + 1) as f64 * (lf + ls);
    }
    let a2 = -nf - s / nf;
    if a2.is_nan() {
        f64::INFINITY
    } else {
        a2
    }
}

/// One-sample Anderson–Darling test of `data` against `dist`.
pub fn ad_test<D: ContinuousDistribution + ?Sized>(
    data: &[f64],
    dist: &D,
) -> Result<AdResult, StatsError> {
    check_data(data, 1)?;
    Ok(ad_test_sorted(&sorted_copy(data), dist))
}

/// [`ad_test`] on data already sorted ascending.
pub fn ad_test_sorted<D: ContinuousDistribution + ?Sized>(sorted: &[f64], dist: &D) -> AdResult {
    let a2 = ad_statistic_sorted(sorted, dist);
    AdResult {
        statistic: a2,
        p_value: ad_pvalue(sorted.len(), a2),
        n: sorted.len(),
    }
}

/// Asymptotic cdf of A² (n → ∞), Marsaglia & Marsaglia (2004) `adinf`, |error| < 2e-6.
pub fn ad_cdf_asymptotic(z: f64) -> f64 {
    if !(z > 0.0) {
        return 0.0;
    }
    if z.is_infinite() {
        return 1.0;
    }
    if z < 2.0 {
        (-1.2337141 / z).exp() / z.sqrt()
            * (2.00012
                + (0.247105 - (0.0649821 - (0.0347962 - (0.011672 - 0.00168691 * z) * z) * z) * z)
                    * z)
    } else {
        (-(1.0776
            - (2.30695 - (0.43424 - (0.082433 - (0.008056 - 0.0003146 * z) * z) * z) * z) * z)
            .exp())
        .exp()
    }
}

/// Finite-n correction of Marsaglia & Marsaglia (2004) `errfix(n, x)`, x = `adinf(z)`.
fn ad_errfix(n: usize, x: f64) -> f64 {
    let nf = n as f64;
    if x > 0.8 {
        return (-130.2137
            + (745.2337 - (1705.091 - (1950.646 - (1116.360 - 255.7844 * x) * x) * x) * x) * x)
            / nf;
    }
    let c = 0.01265 + 0.1757 / nf;
    if x < c {
        let t = x / c;
        let t = t.sqrt() * (1.0 - t) * (49.0 * t - 102.0);
        return t * (0.0037 / (nf * nf) + 0.00078 / nf + 0.00006) / nf;
    }
    let t = (x - c) / (0.8 - c);
    let t = -0.00022633 + (6.54034 - (14.6538 - (14.458 - (8.259 - 1.91864 * t) * t) * t) * t) * t;
    t * (0.04213 / nf + 0.01365 / (nf * nf))
}

/// cdf of A² for sample size n: `adinf(z) + errfix(n, adinf(z))`, clamped to [0, 1].
pub fn ad_cdf(n: usize, z: f64) -> f64 {
    let x = ad_cdf_asymptotic(z);
    if n == 0 || x <= 0.0 || x >= 1.0 {
        return x;
    }
    (x + ad_errfix(n, x)).clamp(0.0, 1.0)
}

/// P(A²ₙ ≥ z) for a fully specified distribution.
pub fn ad_pvalue(n: usize, z: f64) -> f64 {
    1.0 - ad_cdf(n, z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kolmogorov_small_n_closed_forms() {
        // n = 1: P(D₁ < d) = 2d − 1 for ½ ≤ d ≤ 1.
        for &d in &[0.6, 0.75, 0.9] {
            assert!((kolmogorov_cdf_exact(1, d) - (2.0 * d - 1.0)).abs() < 1e-14);
        }
        // MTW paper's example: K(10, 0.274) = 0.6284796154565043.
        assert!((kolmogorov_cdf_exact(10, 0.274) - 0.628_479_615_456_504_3).abs() < 1e-12);
    }

    #[test]
    fn asymptotic_forms_match_exact_at_moderate_n() {
        for &(n, d) in &[(200usize, 0.06), (1000, 0.03), (2000, 0.02), (2000, 0.035)] {
            let exact = 1.0 - kolmogorov_cdf_exact(n, d);
            let pg = 1.0 - kolmogorov_cdf_pelz_good(n, d);
            let st = ks_pvalue_stephens(n, d);
            assert!(
                (exact - pg).abs() < 2e-6,
                "n={n} d={d}: {exact} vs Pelz-Good {pg}"
            );
            assert!(
                (exact - st).abs() < 1e-2,
                "n={n} d={d}: {exact} vs Stephens {st}"
            );
        }
        // scipy.stats.kstwo.sf(0.06, 200) (Pelz–Good there) = 0.45015844138021865.
        let pg = 1.0 - kolmogorov_cdf_pelz_good(200, 0.06);
        assert!((pg - 0.450_158_441_380_218_65).abs() < 1e-12);
    }

    #[test]
    fn ad_asymptotic_critical_values() {
        // Stephens (1974) / Marsaglia & Marsaglia (2004), case 0 (fully specified F), n → ∞:
        // upper 10 % 1.933, 5 % 2.492, 2.5 % 3.070, 1 % 3.857.
        for &(z, p) in &[(1.933, 0.10), (2.492, 0.05), (3.070, 0.025), (3.857, 0.01)] {
            let got = 1.0 - ad_cdf_asymptotic(z);
            assert!((got - p).abs() < 5e-4, "z={z}: {got} vs {p}");
        }
    }
}

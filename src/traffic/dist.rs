//! Probability distributions used by the fleet model: sampling, moments, fitting (maximum
//! likelihood / EM) and the Kolmogorov–Smirnov statistic. Written here (no `rand_distr`) so that
//! the streams are fixed by this crate alone.
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::stats::special::norm_cdf;
use crate::stats::summary::mean_std;

/// A random source with a cached second normal deviate (Marsaglia's polar method).
pub struct Sampler {
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

impl Sampler {
    /// Wraps a seeded generator.
    pub fn new(rng: ChaCha8Rng) -> Self {
        Self { rng, spare: None }
    }

    /// Uniform on [0, 1) with 53 random bits.
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }

    /// Uniform on the open interval (0, 1).
    #[inline]
    pub fn uniform_open(&mut self) -> f64 {
        ((self.rng.next_u64() >> 11) as f64 + 0.5) * (1.0 / 9_007_199_254_740_992.0)
    }

    /// Uniform integer in [0, n) (n > 0), Lemire's multiply-shift (bias < n/2^64).
    #[inline]
    pub fn below(&mut self, n: u64) -> u64 {
        ((self.rng.next_u64() as u128 * n as u128) >> 64) as u64
    }

    /// Standard normal deviate.
    #[inline]
    pub fn std_normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        loop {
            let u = 2.0 * self.uniform() - 1.0;
            let v = 2.0 * self.uniform() - 1.0;
            let s = u * u + v * v;
            if s > 0.0 && s < 1.0 {
                let f = (-2.0 * s.ln() / s).sqrt();
                self.spare = Some(v * f);
                return u * f;
            }
        }
    }

    /// Exponential deviate with unit mean.
    #[inline]
    pub fn std_exp(&mut self) -> f64 {
        -self.uniform_open().ln()
    }

    /// Normal(mean, sd) truncated to [lo, hi] by rejection; after 64 rejections (a window far in
    /// the tail) the last draw is clamped, so the call always terminates.
    #[inline]
    pub fn trunc_normal(&mut self, mean: f64, sd: f64, lo: f64, hi: f64) -> f64 {
        let mut x = mean;
        for _ in 0..64 {
            x = mean + sd * self.std_normal();
            if x >= lo && x <= hi {
                return x;
            }
        }
        x.clamp(lo, hi)
    }
}

/// Kind of a mixture component.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// Normal with the given mean and standard deviation.
    Normal,
    /// Lognormal whose *own* mean and standard deviation (not those of its logarithm) are given.
    Lognormal,
}

/// One component of a finite mixture. `mean` and `sd` are in the unit of the variable (N for a
/// GVW, m for a spacing) for both kinds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Component {
    /// `normal` or `lognormal`.
    pub dist: Kind,
    /// Mixing weight (the weights of a mixture are normalised to sum 1).
    pub weight: f64,
    /// Mean of the component.
    pub mean: f64,
    /// Standard deviation of the component (≥ 0).
    pub sd: f64,
}

impl Component {
    /// Parameters (μ, σ) of ln X for a lognormal component.
    pub fn ln_params(&self) -> (f64, f64) {
        let s2 = (1.0 + (self.sd / self.mean).powi(2)).ln();
        (self.mean.ln() - 0.5 * s2, s2.sqrt())
    }

    /// Probability density at x.
    pub fn pdf(&self, x: f64) -> f64 {
        match self.dist {
            Kind::Normal => normal_pdf(x, self.mean, self.sd),
            Kind::Lognormal => {
                if x <= 0.0 {
                    0.0
                } else {
                    let (m, s) = self.ln_params();
                    normal_pdf(x.ln(), m, s) / x
                }
            }
        }
    }

    /// Cumulative distribution at x.
    pub fn cdf(&self, x: f64) -> f64 {
        match self.dist {
            Kind::Normal => norm_cdf((x - self.mean) / self.sd),
            Kind::Lognormal => {
                if x <= 0.0 {
                    0.0
                } else {
                    let (m, s) = self.ln_params();
                    norm_cdf((x.ln() - m) / s)
                }
            }
        }
    }
}

/// A wrong parameter of a fleet model: where it is (e.g. `classes[2] ('6-axle').gvw_n`) and what
/// is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{at}: {problem}")]
pub struct ModelError {
    pub at: String,
    pub problem: String,
}

impl ModelError {
    pub fn new(at: &str, problem: impl Into<String>) -> Self {
        Self {
            at: at.to_string(),
            problem: problem.into(),
        }
    }
}

/// A finite mixture of normal / lognormal components, optionally truncated to [min, max].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mixture {
    /// Lower truncation bound (same unit as the variable); none if absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// Upper truncation bound; none if absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    /// The components (at least one).
    pub components: Vec<Component>,
}

impl Mixture {
    /// A single normal component.
    pub fn normal(mean: f64, sd: f64) -> Self {
        Self {
            min: None,
            max: None,
            components: vec![Component {
                dist: Kind::Normal,
                weight: 1.0,
                mean,
                sd,
            }],
        }
    }

    /// Untruncated mean Σ wₖ μₖ / Σ wₖ.
    pub fn mean(&self) -> f64 {
        let w: f64 = self.components.iter().map(|c| c.weight).sum();
        self.components
            .iter()
            .map(|c| c.weight * c.mean)
            .sum::<f64>()
            / w
    }

    /// Untruncated standard deviation √(Σ wₖ(σₖ² + μₖ²) − mean²).
    pub fn sd(&self) -> f64 {
        let w: f64 = self.components.iter().map(|c| c.weight).sum();
        let m = self.mean();
        let m2 = self
            .components
            .iter()
            .map(|c| c.weight * (c.sd * c.sd + c.mean * c.mean))
            .sum::<f64>()
            / w;
        (m2 - m * m).max(0.0).sqrt()
    }

    /// Untruncated CDF.
    pub fn cdf(&self, x: f64) -> f64 {
        let w: f64 = self.components.iter().map(|c| c.weight).sum();
        self.components
            .iter()
            .map(|c| c.weight * c.cdf(x))
            .sum::<f64>()
            / w
    }

    /// Checks parameters; `what` names the mixture in the message.
    pub fn validate(&self, what: &str) -> Result<(), ModelError> {
        if self.components.is_empty() {
            return Err(ModelError::new(
                what,
                "a mixture needs at least one component",
            ));
        }
        for (i, c) in self.components.iter().enumerate() {
            if !(c.weight.is_finite() && c.weight > 0.0) {
                return Err(ModelError::new(
                    what,
                    format!(
                        "component {} has weight {}; weights must be > 0",
                        i + 1,
                        c.weight
                    ),
                ));
            }
            if !(c.mean.is_finite() && c.sd.is_finite() && c.sd >= 0.0) {
                return Err(ModelError::new(
                    what,
                    format!(
                        "component {} has mean {} and sd {}; both must be finite, sd ≥ 0",
                        i + 1,
                        c.mean,
                        c.sd
                    ),
                ));
            }
            if c.dist == Kind::Lognormal && c.mean <= 0.0 {
                return Err(ModelError::new(
                    what,
                    format!("lognormal component {} needs mean > 0", i + 1),
                ));
            }
        }
        if let (Some(a), Some(b)) = (self.min, self.max) {
            if a >= b {
                return Err(ModelError::new(
                    what,
                    format!("min {a} must be below max {b}"),
                ));
            }
        }
        Ok(())
    }
}

/// A mixture prepared for fast sampling (cumulative weights, lognormal parameters).
#[derive(Debug, Clone)]
pub struct MixtureSampler {
    cum: Vec<f64>,
    /// (is_lognormal, location, scale) of each component in the sampling space.
    comps: Vec<(bool, f64, f64)>,
    lo: f64,
    hi: f64,
}

impl MixtureSampler {
    /// Prepares `m` (which must have passed `validate`).
    pub fn new(m: &Mixture) -> Self {
        let w: f64 = m.components.iter().map(|c| c.weight).sum();
        let mut acc = 0.0;
        let cum = m
            .components
            .iter()
            .map(|c| {
                acc += c.weight / w;
                acc
            })
            .collect();
        let comps = m
            .components
            .iter()
            .map(|c| match c.dist {
                Kind::Normal => (false, c.mean, c.sd),
                Kind::Lognormal => {
                    let (mu, s) = c.ln_params();
                    (true, mu, s)
                }
            })
            .collect();
        Self {
            cum,
            comps,
            lo: m.min.unwrap_or(f64::NEG_INFINITY),
            hi: m.max.unwrap_or(f64::INFINITY),
        }
    }

    #[inline]
    fn draw_once(&self, s: &mut Sampler) -> f64 {
        let k = if self.comps.len() == 1 {
            0
        } else {
            let u = s.uniform();
            self.cum
                .iter()
                .position(|&c| u < c)
                .unwrap_or(self.comps.len() - 1)
        };
        let (ln, a, b) = self.comps[k];
        let z = a + b * s.std_normal();
        if ln {
            z.exp()
        } else {
            z
        }
    }

    /// One draw from the truncated mixture (rejection; clamped after 64 rejections).
    #[inline]
    pub fn sample(&self, s: &mut Sampler) -> f64 {
        let mut x = 0.0;
        for _ in 0..64 {
            x = self.draw_once(s);
            if x >= self.lo && x <= self.hi {
                return x;
            }
        }
        x.clamp(self.lo, self.hi)
    }
}

/// Normal density.
pub fn normal_pdf(x: f64, m: f64, s: f64) -> f64 {
    let z = (x - m) / s;
    (-0.5 * z * z).exp() / (s * (2.0 * std::f64::consts::PI).sqrt())
}

/// Result of fitting a 1-D mixture by EM.
#[derive(Debug, Clone)]
pub struct EmFit {
    /// Components (weight, mean and sd of the variable itself), sorted by mean.
    pub mixture: Mixture,
    /// Log-likelihood at the optimum (x-space density).
    pub loglik: f64,
}

/// Data for EM: values with multiplicities. Large samples (> 1024 values) are binned into 1024
/// equal-width bins over [min, max] (bin centres weighted by counts): the binning adds h²/12 to
/// a component's variance, h = range/1024 (for a GVW range of 1 MN, h = 1 kN: +0.1 % on a
/// 30 kN sd), and makes an EM iteration cost O(1024·k) whatever n.
pub struct EmData {
    x: Vec<f64>,
    ln_x: Vec<f64>,
    w: Vec<f64>,
    n: f64,
}

impl EmData {
    /// Prepares `x` (finite values).
    pub fn new(x: &[f64]) -> Self {
        const BINS: usize = 1024;
        let n = x.len() as f64;
        let (lo, hi) = x
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let (xs, w) = if x.len() > BINS && hi > lo {
            let h = (hi - lo) / BINS as f64;
            let mut c = vec![0.0; BINS];
            for &v in x {
                c[(((v - lo) / h) as usize).min(BINS - 1)] += 1.0;
            }
            let (mut xs, mut w) = (Vec::new(), Vec::new());
            for (i, &k) in c.iter().enumerate() {
                if k > 0.0 {
                    xs.push(lo + (i as f64 + 0.5) * h);
                    w.push(k);
                }
            }
            (xs, w)
        } else {
            (x.to_vec(), vec![1.0; x.len()])
        };
        let ln_x = xs
            .iter()
            .map(|v| if *v > 0.0 { v.ln() } else { f64::NAN })
            .collect();
        Self { x: xs, ln_x, w, n }
    }
}

/// Maximum-likelihood mixture whose component `j` has kind `kinds[j]`, by EM (Dempster, Laird &
/// Rubin 1977): the M-step of a normal component is the weighted mean and variance of x, that of
/// a lognormal component the weighted mean and variance of ln x (its exact MLE). Started from
/// equal-count quantile groups; deterministic. Standard deviations (of x, or of ln x) are floored
/// at `sd_floor` (resp. `ln_sd_floor`) to keep the likelihood bounded. Lognormal kinds need x > 0.
pub fn em_mixed(d: &EmData, kinds: &[Kind], sd_floor: f64, ln_sd_floor: f64) -> EmFit {
    let k = kinds.len();
    let m = d.x.len();
    // Quantile start on the (weighted) sorted values.
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| d.x[a].total_cmp(&d.x[b]));
    // (weight, location, scale) in the component's own space (x or ln x).
    let mut par: Vec<(f64, f64, f64)> = Vec::with_capacity(k);
    {
        let mut acc = 0.0;
        let mut j = 0;
        let mut sums = vec![(0.0, 0.0, 0.0, 0.0, 0.0); k];
        for &i in &order {
            let w = d.w[i];
            while j + 1 < k && acc >= d.n * (j + 1) as f64 / k as f64 {
                j += 1;
            }
            acc += w;
            let s = &mut sums[j];
            s.0 += w;
            s.1 += w * d.x[i];
            s.2 += w * d.x[i] * d.x[i];
            s.3 += w * d.ln_x[i];
            s.4 += w * d.ln_x[i] * d.ln_x[i];
        }
        for (j, s) in sums.iter().enumerate() {
            let sw = s.0.max(1e-300);
            let (a, b, fl) = match kinds[j] {
                Kind::Normal => (s.1 / sw, s.2 / sw - (s.1 / sw).powi(2), sd_floor),
                Kind::Lognormal => (s.3 / sw, s.4 / sw - (s.3 / sw).powi(2), ln_sd_floor),
            };
            par.push((1.0 / k as f64, a, b.max(0.0).sqrt().max(fl)));
        }
    }
    let dens = |j: usize, p: &(f64, f64, f64), i: usize| -> f64 {
        match kinds[j] {
            Kind::Normal => normal_pdf(d.x[i], p.1, p.2),
            Kind::Lognormal => {
                if d.x[i] > 0.0 {
                    normal_pdf(d.ln_x[i], p.1, p.2) / d.x[i]
                } else {
                    0.0
                }
            }
        }
    };
    let mut resp = vec![0.0; m * k];
    let mut last = f64::NEG_INFINITY;
    let mut loglik = f64::NEG_INFINITY;
    for _ in 0..500 {
        loglik = 0.0;
        for i in 0..m {
            let r = &mut resp[i * k..(i + 1) * k];
            let mut tot = 0.0;
            for (j, p) in par.iter().enumerate() {
                r[j] = p.0 * dens(j, p, i);
                tot += r[j];
            }
            let tot = tot.max(f64::MIN_POSITIVE);
            for v in r.iter_mut() {
                *v /= tot;
            }
            loglik += d.w[i] * tot.ln();
        }
        for (j, p) in par.iter_mut().enumerate() {
            let (mut sw, mut s1, mut s2) = (0.0, 0.0, 0.0);
            let v = if kinds[j] == Kind::Normal {
                &d.x
            } else {
                &d.ln_x
            };
            for i in 0..m {
                let r = resp[i * k + j] * d.w[i];
                sw += r;
                s1 += r * v[i];
            }
            if sw < 1e-9 {
                continue;
            }
            let mu = s1 / sw;
            for i in 0..m {
                s2 += resp[i * k + j] * d.w[i] * (v[i] - mu) * (v[i] - mu);
            }
            let fl = if kinds[j] == Kind::Normal {
                sd_floor
            } else {
                ln_sd_floor
            };
            *p = (sw / d.n, mu, (s2 / sw).sqrt().max(fl));
        }
        if (loglik - last).abs() <= 1e-10 * loglik.abs().max(1.0) {
            break;
        }
        last = loglik;
    }
    let mut components: Vec<Component> = par
        .iter()
        .zip(kinds)
        .map(|(&(w, a, b), &kind)| match kind {
            Kind::Normal => Component {
                dist: kind,
                weight: w,
                mean: a,
                sd: b,
            },
            Kind::Lognormal => {
                let mean = (a + 0.5 * b * b).exp();
                Component {
                    dist: kind,
                    weight: w,
                    mean,
                    sd: mean * ((b * b).exp() - 1.0).sqrt(),
                }
            }
        })
        .collect();
    components.sort_by(|a, b| a.mean.total_cmp(&b.mean));
    EmFit {
        mixture: Mixture {
            min: None,
            max: None,
            components,
        },
        loglik,
    }
}

/// Fits a mixture of 1..=`max_k` components, each normal or lognormal (every combination of
/// kinds is tried; lognormal only for positive data; k > 1 needs ≥ 20 points per component),
/// keeping the smallest BIC = −2 ln L + (3k − 1) ln n. The truncation bounds are set to the
/// sample minimum and maximum.
pub fn fit_mixture(x: &[f64], max_k: usize) -> Mixture {
    let n = x.len();
    if let Some(&x0) = x.first() {
        if x.iter().all(|&v| v == x0) {
            // One value (e.g. a track width no record gives, filled with the default): a
            // degenerate, zero-width normal at exactly that value, untruncated.
            return Mixture::normal(x0, 0.0);
        }
    }
    let (m, s) = mean_std(x);
    if n < 2 || s <= 0.0 || !s.is_finite() {
        return Mixture::normal(if m.is_finite() { m } else { 0.0 }, 0.0);
    }
    let positive = x.iter().all(|&v| v > 0.0);
    let data = EmData::new(x);
    let ln_sd = if positive {
        let l: Vec<f64> = x.iter().map(|v| v.ln()).collect();
        mean_std(&l).1
    } else {
        1.0
    };
    let mut best: Option<(f64, Mixture)> = None;
    for k in 1..=max_k.max(1) {
        if k > 1 && n < 20 * k {
            break;
        }
        let combos = if positive { 1usize << k } else { 1 };
        for mask in 0..combos {
            let kinds: Vec<Kind> = (0..k)
                .map(|j| {
                    if mask >> j & 1 == 1 {
                        Kind::Lognormal
                    } else {
                        Kind::Normal
                    }
                })
                .collect();
            let fit = em_mixed(&data, &kinds, 1e-3 * s, 1e-3 * ln_sd.max(1e-12));
            let bic = -2.0 * fit.loglik + (3 * k - 1) as f64 * (n as f64).ln();
            if best.as_ref().is_none_or(|(b, _)| bic < *b) {
                best = Some((bic, fit.mixture));
            }
        }
    }
    let (_, mut mix) = best.expect("k = 1 always fits");
    mix.min = x.iter().copied().reduce(f64::min);
    mix.max = x.iter().copied().reduce(f64::max);
    mix
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shared::seed::rng;
    use crate::stats::gof::ks_statistic;

    #[test]
    fn std_normal_moments() {
        // n = 200 000: SE of the mean 1/√n = 0.0022, of the variance √(2/n) = 0.0032; 4 SE bounds.
        let mut s = Sampler::new(rng(7));
        let x: Vec<f64> = (0..200_000).map(|_| s.std_normal()).collect();
        let (m, sd) = mean_std(&x);
        assert!(m.abs() < 4.0 * 0.0022, "mean {m}");
        assert!((sd * sd - 1.0).abs() < 4.0 * 0.0032, "var {}", sd * sd);
        let d = ks_statistic(&x, norm_cdf);
        assert!(d * (x.len() as f64).sqrt() < 1.63, "KS D = {d}");
    }

    #[test]
    fn em_recovers_two_components() {
        // Well-separated components (6 sd apart): SE of a component mean ≈ σ/√(n w).
        let mut s = Sampler::new(rng(11));
        let n = 20_000;
        let x: Vec<f64> = (0..n)
            .map(|_| {
                if s.uniform() < 0.3 {
                    100.0 + 10.0 * s.std_normal()
                } else {
                    200.0 + 15.0 * s.std_normal()
                }
            })
            .collect();
        let mix = fit_mixture(&x, 3);
        assert_eq!(mix.components.len(), 2, "{mix:?}");
        let c = &mix.components;
        let se1 = 10.0 / (0.3 * n as f64).sqrt();
        let se2 = 15.0 / (0.7 * n as f64).sqrt();
        assert!((c[0].mean - 100.0).abs() < 5.0 * se1, "{c:?}");
        assert!((c[1].mean - 200.0).abs() < 5.0 * se2, "{c:?}");
        // SE of a weight ≈ √(w(1−w)/n) = 0.0032.
        assert!((c[0].weight - 0.3).abs() < 5.0 * 0.0032, "{c:?}");
    }
}

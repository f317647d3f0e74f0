//! Group summaries: moments, empirical quantiles, the best-fit family, the characteristic value
//! and its bootstrap confidence interval.
//!
//! - Empirical quantiles are Hyndman & Fan (1996) type 7 (numpy's and R's default): with the data
//!   sorted x₍₀₎ ≤ … ≤ x₍ₙ₋₁₎ and h = (n − 1)p, Q(p) = x₍⌊h⌋₎ + (h − ⌊h⌋)(x₍⌊h⌋₊₁₎ − x₍⌊h⌋₎).
//! - Standard deviation: the sample value with divisor n − 1.
//! - Best fit: [`select_best`] over the fitted families (lowest AIC, the simpler model preferred
//!   within ΔAIC ≤ 2).
//! - Characteristic value: the p-fractile F⁻¹(p) of the best-fit distribution (default p = 0.95).
//! - Confidence interval: percentile bootstrap. B resamples of size n drawn with replacement, the
//!   best family refitted to each (GEV: warm-started, see [`Refitter`]), the fractile of each
//!   refit computed; the interval is the type-7 (1 − level)/2 and (1 + level)/2 quantiles of the B
//!   fractiles. A resample is held as multinomial counts over the original points. Resample b
//!   draws its n indices from `shared::seed::rng(substream(seed, b))` (the one seeding rule),
//!   so the result depends only on (data, seed, B) and not on the order of evaluation. The family
//!   is not reselected on resamples (model uncertainty is not included).

use rand::RngExt;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::dist::{ContinuousDistribution, Family};
use super::fit::{fit, select_best, Fit, Refitter};
use super::gof::{ad_test_sorted, ks_test_sorted, AdResult, KsResult};
use super::{check_data, StatsError};

/// Options of [`summarise`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SummaryOptions {
    /// Non-exceedance probability p of the characteristic value (default 0.95).
    pub fractile: f64,
    /// Bootstrap resamples B (default 1000; 0 disables the interval).
    pub n_boot: usize,
    /// Two-sided confidence level of the bootstrap interval (default 0.90).
    pub level: f64,
    /// Seed of the bootstrap (default 0).
    pub seed: u64,
    /// Candidate families (default all five).
    pub families: Vec<Family>,
}

impl Default for SummaryOptions {
    fn default() -> Self {
        Self {
            fractile: 0.95,
            n_boot: 1000,
            level: 0.90,
            seed: 0,
            families: Family::ALL.to_vec(),
        }
    }
}

/// A percentile-bootstrap confidence interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ConfidenceInterval {
    pub lower: f64,
    pub upper: f64,
    /// Two-sided level, e.g. 0.90.
    pub level: f64,
    /// Resamples whose refit succeeded (those that enter the interval).
    pub n_boot: usize,
    /// Resamples whose refit failed (skipped).
    pub n_failed: usize,
}

/// A family that could not be fitted, with the reason.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitFailure {
    pub family: Family,
    pub error: String,
}

/// Summary statistics of one group of values (e.g. the (1 + I) of one response point).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub n: usize,
    pub mean: f64,
    /// Sample standard deviation (divisor n − 1).
    pub std: f64,
    pub min: f64,
    pub max: f64,
    /// Type-7 empirical quantiles.
    pub p50: f64,
    pub p95: f64,
    pub p99: f64,
    /// The successful fits, in the order of [`SummaryOptions::families`].
    pub fits: Vec<Fit>,
    pub failed_fits: Vec<FitFailure>,
    /// The selected fit.
    pub best: Fit,
    /// KS and AD tests of the data against the best fit (p-values conservative: fitted parameters).
    pub ks: KsResult,
    pub ad: AdResult,
    /// Probability p of the characteristic value.
    pub fractile: f64,
    /// F⁻¹(p) of the best fit.
    pub characteristic: f64,
    /// Bootstrap interval of the characteristic value (`None` when B = 0).
    pub ci: Option<ConfidenceInterval>,
}

/// Type-7 quantile of ascending `sorted` data (NaN for empty data or p outside [0, 1]).
pub fn quantile_sorted(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    if n == 0 || !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    let h = (n - 1) as f64 * p;
    let lo = (h.floor() as usize).min(n - 1);
    let hi = (lo + 1).min(n - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// Type-7 quantile of unsorted data.
pub fn quantile(data: &[f64], p: f64) -> f64 {
    let mut s = data.to_vec();
    s.sort_by(f64::total_cmp);
    quantile_sorted(&s, p)
}

/// Mean and sample standard deviation (divisor n − 1): (NaN, NaN) for no data, sd NaN for one
/// value. The one mean/sd helper of the crate.
pub fn mean_std(data: &[f64]) -> (f64, f64) {
    let n = data.len() as f64;
    let m = data.iter().sum::<f64>() / n;
    let ss: f64 = data.iter().map(|x| (x - m) * (x - m)).sum();
    (m, (ss / (n - 1.0)).sqrt())
}

fn check_prob(name: &str, p: f64) -> Result<(), StatsError> {
    if p > 0.0 && p < 1.0 {
        Ok(())
    } else {
        Err(StatsError::InvalidParameter(format!(
            "{name} must be in (0, 1), got {p}"
        )))
    }
}

/// Summarises one group of values (at least 3, all finite). See the module docs for the
/// definitions. Families that cannot be fitted (e.g. Weibull with x ≤ 0) are listed in
/// `failed_fits` and skipped.
pub fn summarise(data: &[f64], opts: &SummaryOptions) -> Result<Summary, StatsError> {
    check_data(data, 3)?;
    check_prob("fractile", opts.fractile)?;
    check_prob("level", opts.level)?;
    if opts.families.is_empty() {
        return Err(StatsError::InvalidParameter("no candidate family".into()));
    }
    let mut sorted = data.to_vec();
    sorted.sort_by(f64::total_cmp);
    let (mean, std) = mean_std(data);
    let mut fits = Vec::new();
    let mut failed_fits = Vec::new();
    for &family in &opts.families {
        match fit(family, data) {
            Ok(f) => fits.push(f),
            Err(e) => failed_fits.push(FitFailure {
                family,
                error: e.to_string(),
            }),
        }
    }
    let best = match select_best(&fits) {
        Some(i) => fits[i],
        None => {
            return Err(StatsError::NoConvergence {
                family: "all",
                reason: failed_fits
                    .iter()
                    .map(|f| format!("{}: {}", f.family, f.error))
                    .collect::<Vec<_>>()
                    .join("; "),
            })
        }
    };
    let ks = ks_test_sorted(&sorted, &best.dist);
    let ad = ad_test_sorted(&sorted, &best.dist);
    let characteristic = best.dist.ppf(opts.fractile);
    let ci = if opts.n_boot > 0 {
        Some(bootstrap_fractile(
            data,
            &best,
            opts.fractile,
            opts.n_boot,
            opts.level,
            opts.seed,
        )?)
    } else {
        None
    };
    Ok(Summary {
        n: data.len(),
        mean,
        std,
        min: sorted[0],
        max: sorted[sorted.len() - 1],
        p50: quantile_sorted(&sorted, 0.50),
        p95: quantile_sorted(&sorted, 0.95),
        p99: quantile_sorted(&sorted, 0.99),
        fits,
        failed_fits,
        best,
        ks,
        ad,
        fractile: opts.fractile,
        characteristic,
        ci,
    })
}

/// The bootstrap replicates of the `fractile` of `full.family()` refitted to `n_boot` resamples
/// of `data` (failed refits are `None`). Deterministic in `seed` (see module docs); the
/// resamples run in parallel on the current rayon pool.
pub fn bootstrap_replicates(
    data: &[f64],
    full: &Fit,
    fractile: f64,
    n_boot: usize,
    seed: u64,
) -> Vec<Option<f64>> {
    let n = data.len();
    let refitter = Refitter::new(full, data);
    // the resamples are independent (own seed each) and collected in order: the replicates are
    // the same whatever the thread count
    (0..n_boot)
        .into_par_iter()
        .map_init(
            || vec![0u32; n],
            |counts, b| {
                let mut rng =
                    crate::shared::seed::rng(crate::shared::seed::substream(seed, b as u64));
                counts.iter_mut().for_each(|c| *c = 0);
                for _ in 0..n {
                    counts[rng.random_range(0..n as u64) as usize] += 1;
                }
                refitter
                    .fit_counts(data, counts)
                    .ok()
                    .map(|f| f.dist.ppf(fractile))
                    .filter(|q| q.is_finite())
            },
        )
        .collect()
}

/// Percentile-bootstrap confidence interval of the `fractile` of the family of `full` (see the
/// module docs).
pub fn bootstrap_fractile(
    data: &[f64],
    full: &Fit,
    fractile: f64,
    n_boot: usize,
    level: f64,
    seed: u64,
) -> Result<ConfidenceInterval, StatsError> {
    check_data(data, 3)?;
    check_prob("fractile", fractile)?;
    check_prob("level", level)?;
    let reps = bootstrap_replicates(data, full, fractile, n_boot, seed);
    let mut ok: Vec<f64> = reps.iter().flatten().copied().collect();
    let n_failed = n_boot - ok.len();
    if ok.is_empty() {
        return Err(StatsError::NoConvergence {
            family: full.family().name(),
            reason: "every bootstrap refit failed".into(),
        });
    }
    ok.sort_by(f64::total_cmp);
    Ok(ConfidenceInterval {
        lower: quantile_sorted(&ok, 0.5 * (1.0 - level)),
        upper: quantile_sorted(&ok, 0.5 * (1.0 + level)),
        level,
        n_boot: ok.len(),
        n_failed,
    })
}

/// The Wilson score interval of a binomial proportion: k events in n trials at the two-sided
/// normal quantile z (1.959964 for 95 %): (k + z²/2)/(n + z²) ± z/(n + z²)·√(k(n − k)/n + z²/4).
/// Unlike the Wald interval it stays inside [0, 1] and is not empty at k = 0 or k = n (for
/// k = 0 the upper bound is z²/(n + z²)). Returns (lower, upper); (0, 1) for n = 0.
pub fn wilson_interval(k: u64, n: u64, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (k, n, z2) = (k as f64, n as f64, z * z);
    let centre = (k + z2 / 2.0) / (n + z2);
    let half = z / (n + z2) * (k * (n - k) / n + z2 / 4.0).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// The two-sided 95 % normal quantile.
pub const Z_95: f64 = 1.959_963_984_540_054;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_interval_matches_hand_values() {
        // k = 0, n = 100: upper = z²/(n + z²) = 3.8415/103.8415
        let (lo, hi) = wilson_interval(0, 100, Z_95);
        assert_eq!(lo, 0.0);
        assert!((hi - Z_95 * Z_95 / (100.0 + Z_95 * Z_95)).abs() < 1e-15);
        // k = 5, n = 20 by hand: centre 6.92073/23.8415, half-width 0.0822·2.1703 → 0.1119–0.4687
        let (lo, hi) = wilson_interval(5, 20, Z_95);
        assert!(
            (lo - 0.1119).abs() < 5e-5 && (hi - 0.4687).abs() < 5e-5,
            "{lo} {hi}"
        );
        assert_eq!(wilson_interval(0, 0, Z_95), (0.0, 1.0));
    }

    #[test]
    fn type7_matches_numpy() {
        // numpy.quantile([1, 2, 3, 4, 10], [0.5, 0.95, 0.99, 0.1]) = [3, 8.8, 9.76, 1.4]
        let s = [1.0, 2.0, 3.0, 4.0, 10.0];
        for &(p, q) in &[
            (0.5, 3.0),
            (0.95, 8.8),
            (0.99, 9.76),
            (0.1, 1.4),
            (0.0, 1.0),
            (1.0, 10.0),
        ] {
            assert!((quantile_sorted(&s, p) - q).abs() < 1e-12, "p={p}");
        }
        assert!((quantile(&[4.0, 1.0, 3.0, 2.0], 0.5) - 2.5).abs() < 1e-15);
    }

    #[test]
    fn rejects_bad_options() {
        let x = [1.0, 1.1, 1.2, 1.05];
        let mut o = SummaryOptions {
            fractile: 1.0,
            ..Default::default()
        };
        assert!(summarise(&x, &o).is_err());
        o.fractile = 0.95;
        o.families.clear();
        assert!(summarise(&x, &o).is_err());
    }
}

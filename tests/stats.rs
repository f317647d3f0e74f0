//! Acceptance tests of the statistics layer (`wvb::stats`): parameter recovery, model selection,
//! an independent cross-check against scipy, KS/AD p-values, design-code formulas, bootstrap
//! coverage, determinism and timing.

use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use wvb::stats::codes::{
    aashto_lrfd, aashto_standard_1996, compare_codes, eurocode_rail_phi2, eurocode_rail_phi3,
    impact_coefficient, jtg_d60, ohbdc_1983, ohbdc_1991, DesignCode,
};
use wvb::stats::dist::{Gev, Gumbel, LogNormal, Normal, Weibull};
use wvb::stats::fit::{fit, fit_gev_from, select_best, standard_errors, Refitter};
use wvb::stats::gof::{ad_pvalue, ad_statistic_sorted, ks_pvalue, ks_statistic_sorted, KsMethod};
use wvb::stats::special::norm_ppf;
use wvb::stats::{summarise, ContinuousDistribution, Distribution, Family, SummaryOptions};

/// The synthetic cases: impact-factor-like parameters, fixed seeds.
fn cases() -> Vec<(&'static str, Distribution, u64)> {
    vec![
        (
            "normal(1.12, 0.05)",
            Normal::new(1.12, 0.05).unwrap().into(),
            11,
        ),
        (
            "lognormal(ln 1.10, 0.08)",
            LogNormal::new(1.10f64.ln(), 0.08).unwrap().into(),
            12,
        ),
        (
            "gumbel(1.08, 0.03)",
            Gumbel::new(1.08, 0.03).unwrap().into(),
            13,
        ),
        (
            "gev(1.10, 0.04, -0.2)",
            Gev::new(1.10, 0.04, -0.2).unwrap().into(),
            14,
        ),
        (
            "gev(1.10, 0.04, +0.1)",
            Gev::new(1.10, 0.04, 0.1).unwrap().into(),
            15,
        ),
        (
            "weibull(k 20, lambda 1.15)",
            Weibull::new(20.0, 1.15).unwrap().into(),
            16,
        ),
    ]
}

fn sample(d: &Distribution, n: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    d.sample_n(n, &mut rng)
}

fn sorted(x: &[f64]) -> Vec<f64> {
    let mut s = x.to_vec();
    s.sort_by(f64::total_cmp);
    s
}

/// Every MLE lies within 4 asymptotic standard errors of the generating parameter (n = 2000).
/// The standard errors are √diag of the inverse observed information at the MLE.
#[test]
fn mle_recovers_parameters_within_4_standard_errors() {
    for (name, d, seed) in cases() {
        let x = sample(&d, 2000, seed);
        let f = fit(d.family(), &x).unwrap();
        let se = standard_errors(&f.dist, &x).unwrap();
        for (j, ((est, truth), s)) in f.params().iter().zip(d.params()).zip(&se).enumerate() {
            let z = (est - truth) / s;
            println!(
                "{name:28} {:6} true {truth:9.5} mle {est:9.5} se {s:.5} z {z:+.2}",
                d.param_names()[j]
            );
            assert!(
                z.abs() < 4.0,
                "{name}: {} off by {z:.2} SE",
                d.param_names()[j]
            );
        }
    }
}

/// AIC with the ΔAIC ≤ 2 simpler-model rule selects the generating family for each fixed-seed
/// case (n = 2000). Rates over 100 seeds: `aic_selection_rates_over_seeds`.
#[test]
fn aic_selects_the_generating_family() {
    for (name, d, seed) in cases() {
        let x = sample(&d, 2000, seed);
        let s = summarise(
            &x,
            &SummaryOptions {
                n_boot: 0,
                ..Default::default()
            },
        )
        .unwrap();
        let table: Vec<String> = s
            .fits
            .iter()
            .map(|f| format!("{} {:.1}", f.family(), f.aic))
            .collect();
        println!(
            "{name:28} best {:9} | {}",
            s.best.family().name(),
            table.join(", ")
        );
        assert_eq!(s.best.family(), d.family(), "{name}");
        // The fitted best model passes KS and AD (p-values conservative with fitted parameters).
        assert!(
            s.ks.p_value > 0.05 && s.ad.p_value > 0.05,
            "{name}: {:?} {:?}",
            s.ks,
            s.ad
        );
    }
}

/// Selection rates over 100 seeds per case (n = 2000). Slow (~5 s): run with
/// `cargo test --release --test stats -- --ignored aic_selection_rates --nocapture`.
#[test]
#[ignore]
fn aic_selection_rates_over_seeds() {
    let fams = Family::ALL;
    for (name, d, _) in cases() {
        let mut counts = [0usize; 5];
        for seed in 0..100u64 {
            let x = sample(&d, 2000, 1000 + seed);
            let fits: Vec<_> = fams.iter().filter_map(|&f| fit(f, &x).ok()).collect();
            let b = select_best(&fits).unwrap();
            counts[fams.iter().position(|&f| f == fits[b].family()).unwrap()] += 1;
        }
        let rate = counts[fams.iter().position(|&f| f == d.family()).unwrap()];
        println!(
            "{name:28} {:?}",
            fams.iter().zip(counts).collect::<Vec<_>>()
        );
        assert!(rate >= 85, "{name}: selected {rate}/100");
    }
}

/// The GEV nests the Gumbel: on Gumbel data its ξ̂ is near 0, its AIC is within ~2 of the
/// Gumbel's and the simpler Gumbel is kept.
#[test]
fn gev_on_gumbel_data_ties_and_simpler_model_wins() {
    let d: Distribution = Gumbel::new(1.08, 0.03).unwrap().into();
    let x = sample(&d, 2000, 13);
    let g = fit(Family::Gumbel, &x).unwrap();
    let e = fit(Family::Gev, &x).unwrap();
    let se = standard_errors(&e.dist, &x).unwrap();
    println!(
        "gumbel AIC {:.2}, gev AIC {:.2}, xi {:.4} ± {:.4}",
        g.aic,
        e.aic,
        e.params()[2],
        se[2]
    );
    assert!(e.log_likelihood >= g.log_likelihood - 1e-9);
    assert!(e.params()[2].abs() < 3.0 * se[2]);
    assert_eq!(select_best(&[g, e]), Some(0));
    // A warm start (here the true Gumbel as ξ = 0) reaches the same optimum.
    let w = fit_gev_from(&x, &Gev::new(1.08, 0.03, 0.0).unwrap()).unwrap();
    for (p, q) in w.params().iter().zip(e.params()) {
        assert!((p - q).abs() < 1e-7 * q.abs().max(0.01), "{p} vs {q}");
    }
}

// --------------------------------------------------------------------------------------------
// Independent check against scipy
// --------------------------------------------------------------------------------------------

const SCIPY_SCRIPT: &str = r#"
import json, sys
import numpy as np
from scipy import stats, optimize

def tight(func, x0, args=(), disp=0):
    # Tighter than scipy's default (1e-4) so that both sides reach the optimum; 1e-12 stalls.
    return optimize.fmin(func, x0, args=args, xtol=1e-10, ftol=1e-12,
                         maxiter=20000, maxfun=40000, disp=0)

def ad(cdf, sf, x):
    x = np.sort(x); n = len(x); i = np.arange(1, n + 1)
    return float(-n - np.sum((2 * i - 1) * (np.log(cdf(x)) + np.log(sf(x[::-1])))) / n)

out = {"datasets": {}, "kstwo": []}
for path in sys.argv[1:]:
    name = path.rsplit("/", 1)[-1][:-4]
    x = np.loadtxt(path)
    res = {}
    loc, scale = stats.norm.fit(x)
    res["normal"] = ([loc, scale], stats.norm(loc, scale))
    s, _, scale = stats.lognorm.fit(x, floc=0)
    res["lognormal"] = ([float(np.log(scale)), s], stats.lognorm(s, 0, scale))
    loc, scale = stats.gumbel_r.fit(x)
    res["gumbel"] = ([loc, scale], stats.gumbel_r(loc, scale))
    c, loc, scale = stats.genextreme.fit(x, optimizer=tight)
    res["gev"] = ([loc, scale, -c], stats.genextreme(c, loc, scale))
    c, _, scale = stats.weibull_min.fit(x, floc=0, optimizer=tight)
    res["weibull"] = ([c, scale], stats.weibull_min(c, 0, scale))
    d = {}
    for fam, (p, dist) in res.items():
        ks = stats.kstest(x, dist.cdf)
        d[fam] = {"params": [float(v) for v in p], "loglik": float(np.sum(dist.logpdf(x))),
                  "ks_d": float(ks.statistic), "ks_p": float(ks.pvalue),
                  "ad": ad(dist.cdf, dist.sf, x)}
    out["datasets"][name] = d
for n in [5, 10, 30, 100, 140, 500, 2000]:
    for p in [0.9, 0.5, 0.2, 0.05, 0.01, 0.001]:
        dn = float(stats.kstwo.isf(p, n))
        out["kstwo"].append([n, dn, float(stats.kstwo.sf(dn, n))])
print(json.dumps(out))
"#;

fn scipy_available() -> bool {
    std::process::Command::new("python3")
        .args(["-c", "import scipy, numpy"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

/// MLEs, log-likelihoods, KS and AD statistics and KS p-values against scipy on fixed datasets
/// written by this test (all five families fitted to each dataset, misspecified fits included).
/// Tolerances: parameters 1e-4 relative (ξ: 1e-4·max(|ξ|, 0.1)); ln L at each side's own optimum
/// 1e-6 relative, and ours ≥ scipy's; ln L, D and A² at scipy's parameters 1e-10; KS p-values
/// 1e-9 relative where scipy is exact (n ≤ 140) and 1e-5 absolute where scipy uses the Pelz–Good
/// approximation (n > 140). Skipped (with a message) without scipy; WVB_REQUIRE_SCIPY=1 fails.
#[test]
fn cross_check_against_scipy() {
    if !scipy_available() {
        if std::env::var("WVB_REQUIRE_SCIPY").is_ok_and(|v| v == "1") {
            panic!("scipy required (WVB_REQUIRE_SCIPY=1) but not importable");
        }
        println!("skipped: scipy not installed");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let sets: Vec<(&str, Vec<f64>)> = vec![
        (
            "normal",
            sample(&Normal::new(1.12, 0.05).unwrap().into(), 500, 101),
        ),
        (
            "lognormal",
            sample(&LogNormal::new(0.1, 0.07).unwrap().into(), 700, 102),
        ),
        (
            "gumbel",
            sample(&Gumbel::new(1.08, 0.03).unwrap().into(), 800, 103),
        ),
        (
            "gev_neg",
            sample(&Gev::new(1.1, 0.04, -0.2).unwrap().into(), 1000, 104),
        ),
        (
            "gev_pos",
            sample(&Gev::new(1.1, 0.04, 0.1).unwrap().into(), 600, 105),
        ),
        (
            "weibull",
            sample(&Weibull::new(20.0, 1.15).unwrap().into(), 120, 106),
        ),
    ];
    let mut paths = Vec::new();
    for (name, x) in &sets {
        let p = dir.path().join(format!("{name}.csv"));
        let text: String = x.iter().map(|v| format!("{v:.17e}\n")).collect();
        std::fs::write(&p, text).unwrap();
        paths.push(p.to_string_lossy().into_owned());
    }
    let script = dir.path().join("check.py");
    std::fs::write(&script, SCIPY_SCRIPT).unwrap();
    let out = std::process::Command::new("python3")
        .arg(&script)
        .args(&paths)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "python failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mut compared = 0;
    for (name, x) in &sets {
        let xs = sorted(x);
        for fam in Family::ALL {
            let r = &v["datasets"][name][fam.name()];
            let sp: Vec<f64> = r["params"]
                .as_array()
                .unwrap()
                .iter()
                .map(|p| p.as_f64().unwrap())
                .collect();
            let f = fit(fam, x).unwrap();
            let mine = f.params();
            for j in 0..sp.len() {
                let scale = if fam == Family::Gev && j == 2 {
                    sp[j].abs().max(0.1)
                } else {
                    sp[j].abs()
                };
                let rel = (mine[j] - sp[j]).abs() / scale;
                assert!(
                    rel < 1e-4,
                    "{name}/{fam}: param {j} wvb {} scipy {} (rel {rel:.1e})",
                    mine[j],
                    sp[j]
                );
            }
            let ll_sp = r["loglik"].as_f64().unwrap();
            let rel_ll = (f.log_likelihood - ll_sp).abs() / ll_sp.abs();
            assert!(
                rel_ll < 1e-6,
                "{name}/{fam}: lnL {} vs {ll_sp}",
                f.log_likelihood
            );
            assert!(
                f.log_likelihood >= ll_sp - 1e-9 * ll_sp.abs(),
                "{name}/{fam}: scipy better"
            );
            // Our density, KS and AD at scipy's parameters.
            let dsp = fam.from_params(&sp).unwrap();
            let ll_at_sp = dsp.log_likelihood(x);
            assert!(
                (ll_at_sp - ll_sp).abs() < 1e-10 * ll_sp.abs(),
                "{name}/{fam}: pdf"
            );
            let d_sp = r["ks_d"].as_f64().unwrap();
            let d = ks_statistic_sorted(&xs, &dsp);
            assert!((d - d_sp).abs() < 1e-10, "{name}/{fam}: KS D {d} vs {d_sp}");
            let a_sp = r["ad"].as_f64().unwrap();
            let a = ad_statistic_sorted(&xs, &dsp);
            assert!(
                (a - a_sp).abs() < 1e-10 * a_sp.abs().max(1.0),
                "{name}/{fam}: A² {a} vs {a_sp}"
            );
            let p_sp = r["ks_p"].as_f64().unwrap();
            let (p, _) = ks_pvalue(x.len(), d_sp);
            let ok = if x.len() <= 140 {
                (p - p_sp).abs() <= 1e-9 * p_sp.max(1e-300) + 1e-15
            } else {
                (p - p_sp).abs() <= 1e-5
            };
            assert!(ok, "{name}/{fam}: KS p {p} vs scipy {p_sp}");
            compared += 1;
            println!(
                "{name:9} {:9} params rel ≤ {:.1e}, lnL {:.6} (scipy {:.6}), D {d:.5}, p {p:.4} (scipy {p_sp:.4})",
                fam.name(),
                (0..sp.len())
                    .map(|j| (mine[j] - sp[j]).abs() / sp[j].abs().max(1e-12))
                    .fold(0.0, f64::max),
                f.log_likelihood,
                ll_sp
            );
        }
    }
    for row in v["kstwo"].as_array().unwrap() {
        let n = row[0].as_u64().unwrap() as usize;
        let (d, p_sp) = (row[1].as_f64().unwrap(), row[2].as_f64().unwrap());
        let (p, method) = ks_pvalue(n, d);
        let tol = match (n <= 140, method) {
            (true, KsMethod::Exact) => 1e-9 * p_sp,
            (true, _) => 1e-5 * p_sp,
            (false, _) => 1e-5,
        };
        assert!(
            (p - p_sp).abs() <= tol,
            "kstwo n={n} d={d}: {p} ({method:?}) vs {p_sp}"
        );
        compared += 1;
    }
    println!("compared {compared} quantities with scipy");
}

// --------------------------------------------------------------------------------------------
// p-values
// --------------------------------------------------------------------------------------------

/// AD p-values against the published case-0 (fully specified) critical values, Stephens (1974)
/// and Marsaglia & Marsaglia (2004): 2.492 at 5 %, 3.857 at 1 % (asymptotic; n = 1000 here).
#[test]
fn ad_pvalue_table_values() {
    for &(z, p) in &[(1.933, 0.10), (2.492, 0.05), (3.070, 0.025), (3.857, 0.01)] {
        let got = ad_pvalue(1000, z);
        println!("A² = {z}: p = {got:.5} (table {p})");
        assert!((got - p).abs() < 6e-4, "z = {z}: {got}");
    }
}

/// KS and AD p-values are uniform under H₀ for a fully specified F: Monte Carlo with 20 000
/// samples of n = 10 and n = 50 (seeded), rejection rates at 10/5/1 % within 4 binomial SE.
#[test]
fn ks_and_ad_pvalues_are_calibrated_by_simulation() {
    let d: Distribution = Normal::new(1.12, 0.05).unwrap().into();
    let reps = 20_000usize;
    for n in [10usize, 50] {
        let mut rng = ChaCha8Rng::seed_from_u64(77 + n as u64);
        let (mut ks_p, mut ad_p) = (Vec::with_capacity(reps), Vec::with_capacity(reps));
        for _ in 0..reps {
            let x = sorted(&d.sample_n(n, &mut rng));
            ks_p.push(ks_pvalue(n, ks_statistic_sorted(&x, &d)).0);
            ad_p.push(ad_pvalue(n, ad_statistic_sorted(&x, &d)));
        }
        for alpha in [0.10, 0.05, 0.01] {
            let se = (alpha * (1.0 - alpha) / reps as f64).sqrt();
            let rk = ks_p.iter().filter(|&&p| p <= alpha).count() as f64 / reps as f64;
            let ra = ad_p.iter().filter(|&&p| p <= alpha).count() as f64 / reps as f64;
            println!(
                "n = {n}, alpha = {alpha}: KS rejects {rk:.4}, AD rejects {ra:.4} (±{:.4})",
                4.0 * se
            );
            // KS on continuous data: P(p ≤ α) ≤ α exactly, equality up to the discreteness of D.
            assert!((rk - alpha).abs() < 4.0 * se, "KS n={n} α={alpha}: {rk}");
            assert!((ra - alpha).abs() < 4.0 * se, "AD n={n} α={alpha}: {ra}");
        }
    }
}

// --------------------------------------------------------------------------------------------
// Design codes (docs/validation.md §3)
// --------------------------------------------------------------------------------------------

#[test]
fn design_code_test_vectors() {
    // AASHTO Standard 1996: L = 30 m → 0.224, 100 m → 0.110; cap 0.30 for short spans.
    assert!((aashto_standard_1996(30.0).unwrap() - 0.224).abs() < 5e-4);
    assert!((aashto_standard_1996(100.0).unwrap() - 0.110).abs() < 5e-4);
    assert_eq!(aashto_standard_1996(5.0).unwrap(), 0.30);
    // Same formula in feet: 50/(L + 125).
    let l_ft = 30.0 / 0.3048;
    assert!((aashto_standard_1996(30.0).unwrap() - 50.0 / (l_ft + 125.0)).abs() < 1e-12);
    assert_eq!(aashto_lrfd(), 0.33);
    // JTG D60-2004: f = 2 → 0.1068, 5 → 0.2687, 10 → 0.3912; plateaus 0.05 and 0.45.
    assert!((jtg_d60(2.0).unwrap() - 0.1068).abs() < 5e-5);
    assert!((jtg_d60(5.0).unwrap() - 0.2687).abs() < 5e-5);
    assert!((jtg_d60(10.0).unwrap() - 0.3912).abs() < 5e-5);
    assert_eq!(jtg_d60(1.0).unwrap(), 0.05);
    assert_eq!(jtg_d60(20.0).unwrap(), 0.45);
    // OHBDC 1983 piecewise-linear in f.
    for &(f, i) in &[
        (0.5, 0.20),
        (1.0, 0.20),
        (1.75, 0.30),
        (2.5, 0.40),
        (4.5, 0.40),
        (5.25, 0.325),
        (6.0, 0.25),
        (10.0, 0.25),
    ] {
        assert!(
            (ohbdc_1983(f).unwrap() - i).abs() < 1e-12,
            "OHBDC 1983 f = {f}"
        );
    }
    // OHBDC 1991 by axles.
    assert_eq!(ohbdc_1991(1).unwrap(), 0.40);
    assert_eq!(ohbdc_1991(2).unwrap(), 0.30);
    assert_eq!(ohbdc_1991(5).unwrap(), 0.25);
    assert!(ohbdc_1991(0).is_err());
    // Eurocode railway: Φ₃(35 m) = 1.1079; bounds.
    assert!((eurocode_rail_phi3(35.0).unwrap() - 1.1079).abs() < 5e-5);
    assert_eq!(eurocode_rail_phi2(1.0).unwrap(), 1.67);
    assert_eq!(eurocode_rail_phi2(1000.0).unwrap(), 1.0);
    assert!(jtg_d60(0.0).is_err() && aashto_standard_1996(f64::NAN).is_err());
    // 1 + I and the Sutong-like comparison of docs/validation.md §3 (f₁ ≈ 0.18 Hz): JTG 1.05, OHBDC-1983 1.20.
    assert!((impact_coefficient(0.224) - 1.224).abs() < 1e-15);
    assert!(
        (DesignCode::JtgD60 { f_hz: 0.18 }
            .impact_coefficient()
            .unwrap()
            - 1.05)
            .abs()
            < 1e-12
    );
    let rows = compare_codes(1088.0, 0.18, 3).unwrap();
    assert_eq!(rows.len(), 5);
    assert!((rows[0].impact_coefficient - 1.0 - 15.24 / (1088.0 + 38.1)).abs() < 1e-12);
    assert!((rows[3].impact_coefficient - 1.20).abs() < 1e-12);
}

// --------------------------------------------------------------------------------------------
// Summary, bootstrap
// --------------------------------------------------------------------------------------------

/// Coverage of the percentile-bootstrap interval of the 0.95 fractile: 200 repetitions of
/// n = 300 from normal(1.12, 0.05), B = 200, level 0.90, family fixed to Normal. What it shows:
/// the interval of the parametric fractile covers the true x₀.₉₅ = μ + 1.6449σ at close to the
/// nominal rate (within 3 binomial SE, ±0.064). It does not cover model-selection uncertainty.
#[test]
fn bootstrap_interval_coverage_normal() {
    let d = Normal::new(1.12, 0.05).unwrap();
    let truth = 1.12 + 0.05 * norm_ppf(0.95);
    let reps = 200;
    let opts = SummaryOptions {
        n_boot: 200,
        level: 0.90,
        families: vec![Family::Normal],
        ..Default::default()
    };
    let mut covered = 0;
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let t = Instant::now();
    for r in 0..reps {
        let x = d.sample_n(300, &mut rng);
        let s = summarise(
            &x,
            &SummaryOptions {
                seed: r,
                ..opts.clone()
            },
        )
        .unwrap();
        let ci = s.ci.unwrap();
        if ci.lower <= truth && truth <= ci.upper {
            covered += 1;
        }
    }
    let cov = covered as f64 / reps as f64;
    let se = (0.9f64 * 0.1 / reps as f64).sqrt();
    println!(
        "coverage {cov:.3} (nominal 0.90 ± {:.3}) in {:?}",
        3.0 * se,
        t.elapsed()
    );
    assert!((cov - 0.90).abs() <= 3.0 * se, "coverage {cov}");
}

/// Same experiment with the family chosen by AIC on each sample (all five candidates): coverage
/// then also reflects model-selection error; reported, and checked only loosely (≥ 0.80).
#[test]
fn bootstrap_interval_coverage_with_model_selection() {
    let d = Normal::new(1.12, 0.05).unwrap();
    let truth = 1.12 + 0.05 * norm_ppf(0.95);
    let reps = 200;
    let mut covered = 0;
    let mut chosen = std::collections::BTreeMap::new();
    let mut rng = ChaCha8Rng::seed_from_u64(2025);
    for r in 0..reps {
        let x = d.sample_n(300, &mut rng);
        let s = summarise(
            &x,
            &SummaryOptions {
                n_boot: 200,
                seed: r,
                ..Default::default()
            },
        )
        .unwrap();
        *chosen.entry(s.best.family().name()).or_insert(0) += 1;
        let ci = s.ci.unwrap();
        if ci.lower <= truth && truth <= ci.upper {
            covered += 1;
        }
    }
    let cov = covered as f64 / reps as f64;
    println!("coverage with selection {cov:.3}; families chosen {chosen:?}");
    assert!(cov >= 0.80, "coverage {cov}");
}

#[test]
fn summary_fields_and_determinism() {
    let d: Distribution = Gev::new(1.10, 0.04, -0.2).unwrap().into();
    let x = sample(&d, 500, 5);
    let opts = SummaryOptions {
        n_boot: 200,
        seed: 42,
        ..Default::default()
    };
    let a = summarise(&x, &opts).unwrap();
    let b = summarise(&x, &opts).unwrap();
    assert_eq!(a, b, "same seed, same summary");
    let c = summarise(
        &x,
        &SummaryOptions {
            seed: 43,
            ..opts.clone()
        },
    )
    .unwrap();
    assert_eq!(a.characteristic, c.characteristic);
    assert_ne!(a.ci, c.ci, "another seed, another interval");
    let ci = a.ci.unwrap();
    assert!(ci.lower < a.characteristic && a.characteristic < ci.upper);
    assert_eq!((ci.n_boot, ci.n_failed), (200, 0));
    assert_eq!(a.n, 500);
    assert!(a.min <= a.p50 && a.p50 <= a.p95 && a.p95 <= a.p99 && a.p99 <= a.max);
    assert!((a.characteristic - a.best.dist.ppf(0.95)).abs() < 1e-15);
    let (m, _) = wvb::stats::summary::mean_std(&x);
    assert_eq!(a.mean, m);
    // The level widens the interval.
    let w95 = summarise(
        &x,
        &SummaryOptions {
            level: 0.95,
            ..opts.clone()
        },
    )
    .unwrap()
    .ci
    .unwrap();
    assert!(w95.upper - w95.lower > ci.upper - ci.lower);
    // Serialises for the output layer.
    let json = serde_json::to_string(&a).unwrap();
    assert!(json.contains("\"characteristic\""));
    // Non-positive data: the positive-support families are skipped, not fatal.
    let shifted: Vec<f64> = x.iter().map(|v| v - 1.1).collect();
    let s = summarise(
        &shifted,
        &SummaryOptions {
            n_boot: 0,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(s.failed_fits.len(), 2);
    assert!(summarise(&[1.0, f64::NAN, 1.2], &opts).is_err());
}

/// The count-weighted refits of the bootstrap equal a plain fit of the expanded resample.
#[test]
fn weighted_refits_match_plain_fits_of_expanded_resample() {
    for (name, d, seed) in cases() {
        let x = sample(&d, 400, seed);
        let full = fit(d.family(), &x).unwrap();
        let refit = Refitter::new(&full, &x);
        let mut rng = ChaCha8Rng::seed_from_u64(seed + 100);
        let mut counts = vec![0u32; x.len()];
        for _ in 0..x.len() {
            counts[rand::RngExt::random_range(&mut rng, 0..x.len())] += 1;
        }
        let expanded: Vec<f64> = x
            .iter()
            .zip(&counts)
            .flat_map(|(&v, &c)| std::iter::repeat_n(v, c as usize))
            .collect();
        let a = refit.fit_counts(&x, &counts).unwrap();
        let b = fit(d.family(), &expanded).unwrap();
        for (p, q) in a.params().iter().zip(b.params()) {
            assert!(
                (p - q).abs() <= 1e-7 * q.abs().max(0.01),
                "{name}: {p} vs {q}"
            );
        }
        assert!((a.log_likelihood - b.log_likelihood).abs() < 1e-8 * b.log_likelihood.abs());
        assert_eq!(a.n, b.n);
    }
}

/// Timing of `summarise` for 2000 values with B = 1000 (release build). Printed; the assertion is
/// loose (5 s) because the machine is shared. Recorded figures: docs/stats.md.
#[test]
fn summarise_timing_2000_values_1000_resamples() {
    for (name, d, seed) in cases() {
        let x = sample(&d, 2000, seed);
        let t = Instant::now();
        let s = summarise(&x, &SummaryOptions::default()).unwrap();
        let dt = t.elapsed();
        println!(
            "{name:28} best {:9} x95 {:.4} CI90 [{:.4}, {:.4}] in {:.0} ms",
            s.best.family().name(),
            s.characteristic,
            s.ci.unwrap().lower,
            s.ci.unwrap().upper,
            dt.as_secs_f64() * 1e3
        );
        assert!(dt.as_secs_f64() < 5.0, "{name}: {dt:?}");
    }
}

/// Small groups (n = 30) summarise without failures, and fits are equivariant under a change of
/// units (x → 10⁶x: locations and scales scale, shapes do not change).
#[test]
fn small_groups_and_change_of_units() {
    for (name, d, seed) in cases() {
        let x = sample(&d, 30, seed);
        let s = summarise(
            &x,
            &SummaryOptions {
                n_boot: 200,
                ..Default::default()
            },
        )
        .unwrap();
        let ci = s.ci.unwrap();
        println!(
            "{name:28} n=30 best {:9} x95 {:.4} CI90 [{:.4}, {:.4}] failed {}",
            s.best.family().name(),
            s.characteristic,
            ci.lower,
            ci.upper,
            ci.n_failed
        );
        assert!(s.failed_fits.is_empty(), "{name}: {:?}", s.failed_fits);
        assert!(ci.n_failed <= 2, "{name}: {} refits failed", ci.n_failed);
        assert!(ci.lower <= s.characteristic && s.characteristic <= ci.upper);
        // The GEV bootstrap (warm-started refits) on a small group.
        let g = summarise(
            &x,
            &SummaryOptions {
                n_boot: 200,
                families: vec![Family::Gev],
                ..Default::default()
            },
        )
        .unwrap();
        let gci = g.ci.unwrap();
        println!(
            "{:28} GEV-only xi {:+.3} x95 {:.4} CI90 [{:.4}, {:.4}] failed {}",
            "",
            g.best.params()[2],
            g.characteristic,
            gci.lower,
            gci.upper,
            gci.n_failed
        );
        assert!(
            gci.n_failed <= 2 && gci.lower <= g.characteristic && g.characteristic <= gci.upper
        );

        let big: Vec<f64> = sample(&d, 500, seed).iter().map(|v| v * 1e6).collect();
        let small = sample(&d, 500, seed);
        for fam in Family::ALL {
            let (a, b) = (fit(fam, &small).unwrap(), fit(fam, &big).unwrap());
            let (pa, pb) = (a.params(), b.params());
            let scaled: Vec<f64> = match fam {
                Family::Normal | Family::Gumbel => vec![pa[0] * 1e6, pa[1] * 1e6],
                Family::LogNormal => vec![pa[0] + 1e6f64.ln(), pa[1]],
                Family::Gev => vec![pa[0] * 1e6, pa[1] * 1e6, pa[2]],
                Family::Weibull => vec![pa[0], pa[1] * 1e6],
            };
            for (u, v) in scaled.iter().zip(&pb) {
                assert!(
                    (u - v).abs() <= 1e-6 * v.abs().max(0.01),
                    "{name}/{fam}: {u} vs {v}"
                );
            }
        }
    }
}

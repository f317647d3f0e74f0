//! `wvb summary DIR`: per span, point and quantity — n, mean, std, p95 of (1 + I), the best-fit
//! distribution, the characteristic value with its interval, and the design-code values; with
//! the samples left out of the statistics and why, and the failed-share verdict.
use std::path::Path;

use anyhow::Result;
use wvb::campaign::aggregate::Manifest;
use wvb::output::report::wind_fit_keys;
use wvb::output::table::read_parquet;

/// Prints the summary of a campaign directory.
pub fn print(dir: &Path) -> Result<()> {
    let m = Manifest::read(dir)?;
    let fits = read_parquet(&dir.join("fits.parquet"))?;
    let codes = read_parquet(&dir.join("codes.parquet"))?;
    println!(
        "{}: {} samples ({} ok, {} failed, {} without vehicles), seed {}, {:.3} CPU-s per sample",
        m.scenario_name,
        m.samples,
        m.samples_ok,
        m.samples_failed,
        m.samples_empty,
        m.campaign_seed,
        m.cpu_per_sample()
    );
    if m.samples_failed > 0 {
        let why: Vec<String> = m
            .samples_by_status
            .iter()
            .filter(|(s, _)| !matches!(s.as_str(), "ok" | "empty"))
            .map(|(s, n)| format!("{n} {s}"))
            .collect();
        println!(
            "left out of the statistics: {} failed sample(s) ({}; the `message` column says why){}",
            m.samples_failed,
            why.join(", "),
            if m.failed_share_exceeded {
                format!(
                    " — FAILED: {:.2} % is above max_failed_share = {:.2} %",
                    100.0 * m.failed_share,
                    100.0 * m.max_failed_share
                )
            } else {
                String::new()
            }
        );
    }
    if m.records_skipped + m.records_filtered > 0 || !m.vehicles_mapped.is_empty() {
        println!(
            "traffic: {} malformed record row(s) skipped (lenient), {} vehicle(s) dropped by [traffic.filter], {} run as moving forces",
            m.records_skipped,
            m.records_filtered,
            m.vehicles_mapped.values().sum::<u64>()
        );
    }
    for w in &m.warnings {
        println!("warning: {w}");
    }
    let samples = read_parquet(&dir.join("samples.parquet"))?;
    for (rates, what) in [
        (
            wvb::output::samples::accident_rates(&samples)?,
            "vehicle accidents",
        ),
        (
            wvb::output::samples::rail_exceedance_rates(&samples)?,
            "rail limits exceeded (docs/rail.md)",
        ),
    ] {
        let Some(rates) = rates else { continue };
        println!("{what} per sample (ok samples; 95 % Wilson score intervals):");
        let w = rates
            .iter()
            .map(|r| r.kind.len())
            .max()
            .unwrap_or(0)
            .max(12);
        for r in rates {
            println!(
                "  {:<w$} {:>6} of {:<6} {:.4}  [{:.4}, {:.4}]",
                r.kind, r.events, r.samples, r.rate, r.lower, r.upper
            );
        }
    }
    if let Some(w) = &m.wind {
        let opt = |v: Option<f64>| v.map_or("none".to_string(), |v| format!("{v:.2} m/s"));
        println!(
            "wind: model {}, {}, rational fit error {}, U_F {}, U_div {}, speeds {:?} m/s ({}), spin-up {} s",
            w.model,
            w.derivative_source,
            w.rfa_fit_error
                .map_or("–".to_string(), |e| format!("{:.2} %", 100.0 * e)),
            opt(w.flutter_speed_mps),
            opt(w.divergence_speed_mps),
            w.speeds_mps,
            w.speed_choice,
            w.spin_up_s
        );
        println!("(1 + I) sub = ext[R_wt − R_w]/ext[R_st], tot = ext[R_wt − mean R_w]/ext[R_st]");
    }
    // a wind-on campaign's fits: per definition and mean speed (NaN: all speeds)
    let wind_keys = wind_fit_keys(&fits)?;
    let wind_label = |i: usize| match wind_keys {
        Some((d, u)) => format!("{:<4} {:>6} ", d[i], format!("{:.1}", u[i])),
        None => String::new(),
    };
    let (span, point, quantity, dist) = (
        fits.strs("span")?,
        fits.strs("point")?,
        fits.strs("quantity")?,
        fits.strs("distribution")?,
    );
    let (best, n) = (fits.bools("best")?, fits.u64s("n")?);
    let (mean, std, p95, ch, lo, hi) = (
        fits.f64s("mean")?,
        fits.f64s("std")?,
        fits.f64s("p95")?,
        fits.f64s("characteristic")?,
        fits.f64s("ci_lower")?,
        fits.f64s("ci_upper")?,
    );
    let fr = fits.f64s("characteristic_fractile")?;
    let (cs, cp, cq) = (
        codes.strs("span")?,
        codes.strs("point")?,
        codes.strs("quantity")?,
    );
    // a rail campaign's table carries EN 1991-2's railway factors: those are its codes
    let rail = codes.column("en1991_2_phi2").is_some();
    let code_cols: &[(&str, &str)] = if rail {
        &[("en1991_2_phi2", "EN Φ2"), ("en1991_2_phi3", "EN Φ3")]
    } else {
        &[
            ("aashto_1996", "AASHTO"),
            ("aashto_lrfd", "LRFD"),
            ("jtg_d60_2004", "JTG"),
            ("ohbdc_1983", "OHBDC83"),
            ("ohbdc_1991", "OHBDC91"),
        ]
    };
    let code_vals: Vec<&[f64]> = code_cols
        .iter()
        .map(|(c, _)| codes.f64s(c))
        .collect::<Result<_, _>>()?;
    let code_heads: Vec<String> = code_cols.iter().map(|(_, h)| format!("{h:>7}")).collect();
    println!(
        "{}{:<7} {:<9} {:<12} {:>5} {:>7} {:>7} {:>7} {:<10} {:>23}   {}",
        if wind_keys.is_some() {
            "def  U m/s  "
        } else {
            ""
        },
        "span",
        "point",
        "quantity",
        "n",
        "mean",
        "std",
        "p95",
        "best fit",
        "characteristic [CI]",
        code_heads.join(" ")
    );
    for i in (0..dist.len()).filter(|&i| best[i]) {
        let k =
            (0..cs.len()).find(|&k| cs[k] == span[i] && cp[k] == point[i] && cq[k] == quantity[i]);
        let codes_txt = match k {
            Some(k) => code_vals
                .iter()
                .map(|v| format!("{:>7.4}", v[k]))
                .collect::<Vec<_>>()
                .join(" "),
            None => String::new(),
        };
        println!(
            "{}{:<7} {:<9} {:<12} {:>5} {:>7.4} {:>7.4} {:>7.4} {:<10} {:>7.4} [{:.4}, {:.4}]   {codes_txt}",
            wind_label(i),
            span[i], point[i], quantity[i], n[i], mean[i], std[i], p95[i], dist[i], ch[i], lo[i], hi[i]
        );
    }
    if let Some(f) = fr.first() {
        println!(
            "characteristic = {:.0} % fractile of the best fit (AIC); code values are 1 + I",
            f * 100.0
        );
    }
    Ok(())
}

#[derive(Debug, clap::Args)]
pub struct SummaryArgs {
    /// Campaign output directory.
    pub dir: std::path::PathBuf,
}

pub fn run(a: SummaryArgs) -> Result<()> {
    print(&a.dir)
}

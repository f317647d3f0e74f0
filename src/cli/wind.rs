//! `wvb wind flutter` and `wvb wind buffeting`: the deck aerodynamics tools (docs/wind.md).
//!
//! - `flutter SCENARIO [--speeds 10,20,…] [--out DIR]`: aeroelastic eigenvalues per speed and
//!   branch by p-k on the exact derivatives and by the rational-function state space (and the
//!   model's own system for lqs/qs/mqs); `DIR/flutter.json` with `flutter_speed_mps`,
//!   `flutter_frequency_hz` (rational functions), `flutter_speed_pk_mps`,
//!   `divergence_speed_mps`, `rfa_fit_error`; `DIR/aeroelastic.parquet` with `speed_mps`,
//!   `branch`, `frequency_hz`, `damping_ratio`, `method`.
//! - `buffeting SCENARIO [--out DIR]`: frequency-domain mean and RMS at the response points;
//!   `DIR/buffeting.json` (a list of {`point`, `quantity`, `mean`, `rms`}) and
//!   `DIR/buffeting_psd.parquet` (`point`, `quantity`, `frequency_hz`, `psd`).
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, bail, Context, Result};
use serde_json::json;
use wvb::aero::flutter::{self, Root};
use wvb::aero::spectral::{response_rows, spectral_response};
use wvb::aero::DeckAero;
use wvb::bridge::ModalBasis;
use wvb::output::table::{Column, Table};
use wvb::scenario::Scenario;

#[derive(Debug, clap::Subcommand)]
pub enum WindCmd {
    /// Aeroelastic eigenvalues against the wind speed; flutter and divergence speeds.
    Flutter(FlutterArgs),
    /// Frequency-domain buffeting response (mean, RMS, PSD) at the response points.
    Buffeting(BuffetingArgs),
}

#[derive(Debug, clap::Args)]
pub struct FlutterArgs {
    /// Scenario file with [wind] and [wind.deck].
    pub scenario: PathBuf,
    /// Wind speeds (m/s), comma separated; default 5, 10, …, 150 (and the scenario's speed).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub speeds: Option<Vec<f64>>,
    /// Output directory (default results/<scenario name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
pub struct BuffetingArgs {
    /// Scenario file with [wind] and [wind.deck].
    pub scenario: PathBuf,
    /// Output directory (default results/<scenario name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(c: WindCmd) -> Result<()> {
    match c {
        WindCmd::Flutter(a) => flutter_cmd(a),
        WindCmd::Buffeting(a) => buffeting_cmd(a),
    }
}

/// Loads the scenario, its basis and its deck aerodynamics.
fn load(path: &Path, out: Option<PathBuf>) -> Result<(Scenario, ModalBasis, DeckAero, PathBuf)> {
    let sc = Scenario::load(path)?;
    let Some(wind) = &sc.wind else {
        bail!(
            "{}: no [wind] table: the wind tools need [wind] and [wind.deck]",
            sc.origin
        );
    };
    if wind.deck.is_none() {
        bail!(
            "{}: no [wind.deck] table: add the deck aerodynamics (docs/wind.md)",
            sc.origin
        );
    }
    let basis = sc.modal_basis()?;
    let aero = sc
        .deck_aero(&basis)?
        .ok_or_else(|| anyhow!("{}: no deck aerodynamics", sc.origin))?;
    let out = out.unwrap_or_else(|| PathBuf::from("results").join(&sc.name));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    Ok((sc, basis, aero, out))
}

fn opt(v: Option<f64>) -> serde_json::Value {
    v.map_or(serde_json::Value::Null, |x| json!(x))
}

fn flutter_cmd(a: FlutterArgs) -> Result<()> {
    let t0 = Instant::now();
    let (sc, _basis, aero, out) = load(&a.scenario, a.out)?;
    let u_scenario = sc.wind.as_ref().unwrap().deck_speed();
    let mut speeds = match a.speeds {
        Some(s) => {
            if let Some(v) = s.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
                bail!("--speeds: {v} is not a positive speed in m/s");
            }
            s
        }
        None => {
            let mut s: Vec<f64> = (1..=30).map(|i| 5.0 * i as f64).collect();
            s.push(u_scenario);
            s
        }
    };
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let setup = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let r = flutter::analyse(&aero, &speeds)?;
    let analysis = t1.elapsed().as_secs_f64();
    for w in r.fit.warnings() {
        eprintln!("warning: {w}");
    }
    let model = aero.spec.model.as_str();
    let mut table = Table::new();
    let (mut sp, mut br, mut fr, mut dr, mut me) = (vec![], vec![], vec![], vec![], vec![]);
    let mut push = |u: f64, b: usize, r: &Root, m: &str| {
        sp.push(u);
        br.push(b as u32 + 1);
        fr.push(r.frequency_hz());
        dr.push(r.damping_ratio());
        me.push(m.to_string());
    };
    for (i, &u) in r.speeds.iter().enumerate() {
        for (b, root) in r.pk[i].iter().enumerate() {
            if let Some(x) = root {
                push(u, b, x, "pk");
            }
        }
        for (b, root) in r.rfa[i].iter().enumerate() {
            if let Some(x) = root {
                push(u, b, x, "rfa");
            }
        }
        if let Some(m) = &r.model {
            for (b, root) in m[i].iter().enumerate() {
                if let Some(x) = root {
                    push(u, b, x, model);
                }
            }
        }
    }
    table.push("speed_mps", Column::F64(sp));
    table.push("branch", Column::U32(br));
    table.push("frequency_hz", Column::F64(fr));
    table.push("damping_ratio", Column::F64(dr));
    table.push("method", Column::Str(me));
    let pq = out.join("aeroelastic.parquet");
    table.write_parquet(&pq)?;
    let mut errors = serde_json::Map::new();
    for i in 0..3 {
        for j in 0..3 {
            if let Some(e) = r.fit.errors[i][j] {
                errors.insert(wvb::aero::rfa::ENTRY_NAMES[i][j].into(), json!(e));
            }
        }
    }
    let report = json!({
        "scenario": sc.name,
        "model": model,
        "flutter_derivatives": aero.spec.derivatives.describe(),
        "flutter_speed_mps": opt(r.flutter_rfa.map(|x| x.0)),
        "flutter_frequency_hz": opt(r.flutter_rfa.map(|x| x.1)),
        "flutter_speed_pk_mps": opt(r.flutter_pk.map(|x| x.0)),
        "flutter_frequency_pk_hz": opt(r.flutter_pk.map(|x| x.1)),
        "divergence_speed_mps": opt(r.divergence),
        "rfa_fit_error": r.fit.max_error(),
        "rfa_fit_errors": errors,
        "rfa": { "lags": r.fit.spec.lags, "fit_k": r.fit.spec.fit_k, "added_mass": r.fit.spec.added_mass },
        "model_instability_speed_mps": opt(r.model_onset),
        "search_limit_mps": flutter::MAX_SEARCH_SPEED,
        "speeds_mps": r.speeds,
    });
    let js = out.join("flutter.json");
    wvb::shared::fsio::write_atomic(
        &js,
        (serde_json::to_string_pretty(&report)? + "\n").as_bytes(),
    )?;
    // print
    println!(
        "{}: model {model}, derivatives {}, {} modes, {} load points",
        sc.name,
        aero.spec.derivatives.describe(),
        aero.n_modes(),
        aero.grid.len()
    );
    println!(
        "rational fit ({} lags{}): {}",
        r.fit.spec.lags.len(),
        if r.fit.spec.added_mass {
            " + added mass"
        } else {
            ""
        },
        r.fit.error_summary()
    );
    let show = |v: Option<(f64, f64)>| {
        v.map_or(
            format!("none below {} m/s", flutter::MAX_SEARCH_SPEED),
            |(u, f)| format!("{u:.3} m/s at {f:.4} Hz"),
        )
    };
    println!("flutter (rational functions): {}", show(r.flutter_rfa));
    println!("flutter (p-k, exact derivatives): {}", show(r.flutter_pk));
    println!(
        "torsional divergence: {}",
        r.divergence
            .map_or("none".into(), |u| format!("{u:.3} m/s"))
    );
    if let Some(u) = r.model_onset {
        println!("model {model} becomes unstable at {u:.3} m/s");
    }
    println!(
        "{:>8} {:>6} {:>11} {:>10} {:>11} {:>10}",
        "U (m/s)", "branch", "f_pk (Hz)", "ζ_pk (%)", "f_rfa (Hz)", "ζ_rfa (%)"
    );
    let cell = |x: &Option<Root>| {
        x.map_or((f64::NAN, f64::NAN), |r| {
            (r.frequency_hz(), 100.0 * r.damping_ratio())
        })
    };
    for (i, &u) in r.speeds.iter().enumerate() {
        for b in 0..aero.n_modes() {
            let (fp, zp) = cell(&r.pk[i][b]);
            let (fr, zr) = cell(&r.rfa[i][b]);
            println!(
                "{u:>8.2} {:>6} {fp:>11.5} {zp:>10.3} {fr:>11.5} {zr:>10.3}",
                b + 1
            );
        }
    }
    println!(
        "wrote {} and {} (setup {setup:.2} s, analysis {analysis:.2} s for {} speeds)",
        js.display(),
        pq.display(),
        r.speeds.len()
    );
    Ok(())
}

fn buffeting_cmd(a: BuffetingArgs) -> Result<()> {
    let t0 = Instant::now();
    let (sc, basis, aero, out) = load(&a.scenario, a.out)?;
    let wind = sc.wind.as_ref().unwrap();
    let setup = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let state = aero.at(wind.deck_speed())?;
    let stab = flutter::stability(&aero, &state)?;
    if let Some(p) = &stab.problem {
        if !wind.deck.as_ref().unwrap().allow_unstable {
            bail!(
                "{}: {p}; set [wind.deck] allow_unstable = true to analyse it anyway",
                sc.origin
            );
        }
        eprintln!("warning: {p}");
    }
    let rows = response_rows(&basis);
    let spec = spectral_response(&aero, &state, &wind.field, &rows)?;
    let analysis = t1.elapsed().as_secs_f64();
    let list: Vec<serde_json::Value> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            json!({ "point": r.point, "quantity": r.quantity, "mean": spec.mean[i],
                    "rms": spec.variance[i].sqrt() })
        })
        .collect();
    let js = out.join("buffeting.json");
    wvb::shared::fsio::write_atomic(
        &js,
        (serde_json::to_string_pretty(&list)? + "\n").as_bytes(),
    )?;
    let nb = spec.frequency_hz.len();
    let mut t = Table::new();
    t.push(
        "point",
        Column::Str(
            rows.iter()
                .flat_map(|r| std::iter::repeat_n(r.point.clone(), nb))
                .collect(),
        ),
    );
    t.push(
        "quantity",
        Column::Str(
            rows.iter()
                .flat_map(|r| std::iter::repeat_n(r.quantity.clone(), nb))
                .collect(),
        ),
    );
    t.push(
        "frequency_hz",
        Column::F64(
            rows.iter()
                .flat_map(|_| spec.frequency_hz.iter().copied())
                .collect(),
        ),
    );
    t.push("psd", Column::F64(spec.psd.concat()));
    let pq = out.join("buffeting_psd.parquet");
    t.write_parquet(&pq)?;
    println!(
        "{}: U = {} m/s, model {}, admittance {}, {} modes, {} load points, {} frequencies ({:.4}–{:.4} Hz)",
        sc.name,
        state.speed,
        aero.spec.model.as_str(),
        aero.spec.admittance.describe(),
        aero.n_modes(),
        aero.grid.len(),
        nb,
        spec.frequency_hz[0],
        spec.frequency_hz[nb - 1]
    );
    if let Some(d) = stab.divergence_speed {
        println!("torsional divergence speed {d:.2} m/s");
    }
    println!(
        "{:>10} {:>13} {:>14} {:>14}",
        "point", "quantity", "mean", "rms"
    );
    for (i, r) in rows.iter().enumerate() {
        println!(
            "{:>10} {:>13} {:>14.6e} {:>14.6e}",
            r.point,
            r.quantity,
            spec.mean[i],
            spec.variance[i].sqrt()
        );
    }
    println!(
        "wrote {} and {} (setup {setup:.2} s, analysis {analysis:.2} s)",
        js.display(),
        pq.display()
    );
    Ok(())
}

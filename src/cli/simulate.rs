//! `wvb simulate [scenario] --out DIR`: one event; `histories.parquet` and `summary.json`.
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use wvb::field::RoadProfile;
use wvb::output::event::{
    add_vehicle_histories, add_wind_histories, histories_table, summary_json, WindRow,
};
use wvb::output::table::provenance;
use wvb::scenario::wind::{WindOutcome, WindSetup};
use wvb::scenario::{Scenario, DEFAULT_SCENARIO};
use wvb::shared::fsio::write_atomic;
use wvb::solver::{simulate, ModalExtras, NoLoads, Scratch, Status};

#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// Scenario file (TOML); the embedded default scenario when omitted.
    pub scenario: Option<PathBuf>,
    /// Output directory (default results/<scenario name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Seed of the road roughness realisation when the scenario has [roughness].
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

pub fn run(a: SimulateArgs) -> Result<()> {
    let sc = match &a.scenario {
        Some(p) => Scenario::load(p)?,
        None => Scenario::parse(
            DEFAULT_SCENARIO,
            "embedded default scenario (scenarios/girder_trucks.toml)",
        )?,
    };
    if !sc.trains.is_empty() {
        return run_trains(&sc, a);
    }
    if sc.vehicles.is_empty() {
        bail!("the scenario has no [[vehicles]] (or [[trains]]): `wvb simulate` runs the event they describe");
    }
    for w in sc.warnings() {
        eprintln!("warning: {w}");
    }
    let basis = sc.modal_basis()?;
    sc.check_responses(&basis)?;
    for w in sc.deck_warnings(&basis) {
        eprintln!("warning: {w}");
    }
    let event = sc.event()?;
    let mut opts = sc.solver_options(&basis, &event.models)?;
    opts.record_histories = true;
    sc.check_duration(&basis, &event, &opts)?;
    print_driver_report(&sc, &event, &opts)?;
    let road = match sc.roughness_plan(&basis)? {
        Some(plan) => plan.generate(a.seed),
        None => RoadProfile::smooth(),
    };
    let wind = WindSetup::new(&sc, &basis, None)?;
    let t0 = std::time::Instant::now();
    let (r, windy) = match &wind {
        None => (
            simulate(
                &basis,
                &ModalExtras::default(),
                &event,
                &road,
                &opts,
                &mut NoLoads,
            )?,
            None,
        ),
        Some(w) => {
            let plan = w.plan(w.run_length(&basis, &event, &opts))?;
            let seed = wvb::shared::seed::derive(a.seed, wvb::shared::seed::WIND, 0);
            let vehicles = wvb::scenario::wind::VehicleWind::for_scenario(&sc, &event)?;
            let o = w.run_event(
                &mut Scratch::default(),
                &basis,
                &w.extras(),
                &plan,
                seed,
                &event,
                &road,
                &opts,
                vehicles,
            )?;
            (o.coupled.clone(), Some(o))
        }
    };
    let elapsed = t0.elapsed().as_secs_f64();
    if r.status != Status::Ok {
        bail!("simulation failed: {}", r.status.label());
    }
    let wind_rows = windy.as_ref().map(wind_rows);
    let out = a
        .out
        .unwrap_or_else(|| PathBuf::from("results").join(&sc.name));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let h = r
        .histories
        .as_ref()
        .ok_or_else(|| anyhow::anyhow!("the solver recorded no histories"))?;
    let name = |v: usize| sc.vehicle_name(v);
    let mut table = histories_table(&basis, h, &name);
    if let Some(o) = &windy {
        let hw = o
            .wind_only
            .histories
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("the wind-only run recorded no histories"))?;
        add_wind_histories(&mut table, &basis, hw);
    }
    let models: Vec<&wvb::vehicle::VehicleModel> = event
        .placements
        .iter()
        .map(|p| &event.models[p.model])
        .collect();
    let vehicle_outputs = sc.vehicle_outputs();
    if vehicle_outputs {
        add_vehicle_histories(&mut table, h, &name);
    }
    let mut meta = vec![
        ("wvb_scenario_hash", scenario_hash(&sc)?),
        ("wvb_roughness_seed", a.seed.to_string()),
    ];
    if let Some(w) = &wind {
        meta.push(("wvb_wind_seed", a.seed.to_string()));
        meta.push(("wvb_wind_speed_mps", w.speed.to_string()));
    }
    table.metadata = provenance(&meta);
    table.write_parquet(&out.join("histories.parquet"))?;
    write_atomic(
        &out.join("summary.json"),
        serde_json::to_string_pretty(&summary_json(
            &basis,
            &r,
            wind_rows.as_deref(),
            &name,
            vehicle_outputs.then_some(&models[..]),
        ))?
        .as_bytes(),
    )?;
    println!(
        "{}: {} steps of {} s, {} modes, {:.3} s wall, {:.2} coupling iterations per step",
        sc.name,
        r.steps,
        opts.dt,
        basis.n_modes(),
        elapsed,
        r.mean_iterations
    );
    print_peaks(&basis, &r.peaks);
    for (v, acc) in r.max_vehicle_acceleration.iter().enumerate() {
        println!(
            "vehicle {:<12} max body acceleration {:.4} m/s²",
            sc.vehicle_name(v),
            acc
        );
    }
    for (s, p) in basis.responses.iter().zip(&r.peaks) {
        if p.impact_factor() > wvb::scenario::plausible::IMPACT {
            eprintln!(
                "warning: {} {}: (1 + I) = {:.3} is above {}: check the inputs",
                s.point,
                s.quantity.as_str(),
                p.impact_factor(),
                wvb::scenario::plausible::IMPACT
            );
        }
    }
    if let (Some(w), Some(rows)) = (&wind, &wind_rows) {
        println!(
            "wind at U = {} m/s, {} s of wind only before the event:",
            w.speed, w.spin_up_s
        );
        println!(
            "{:<12} {:<13} {:>8} {:>8} {:>14} {:>14} {:>14}",
            "point", "quantity", "1+I sub", "1+I tot", "wind mean", "wind rms", "wind peak"
        );
        for (s, row) in basis.responses.iter().zip(rows) {
            println!(
                "{:<12} {:<13} {:>8.4} {:>8.4} {:>14.6e} {:>14.6e} {:>14.6e}",
                s.point,
                s.quantity.as_str(),
                row.impact_factor_sub,
                row.impact_factor_tot,
                row.mean,
                row.rms,
                row.peak
            );
        }
    }
    println!("wrote {}/histories.parquet and summary.json", out.display());
    Ok(())
}

/// The wind-on rows of summary.json.
fn wind_rows(o: &WindOutcome) -> Vec<WindRow> {
    o.stats
        .iter()
        .enumerate()
        .map(|(j, st)| WindRow {
            impact_factor_sub: o.impact_factor_sub(j),
            impact_factor_tot: o.impact_factor_tot(j),
            mean: st.mean,
            rms: st.rms,
            peak: st.peak,
        })
        .collect()
}

/// The scenario's hash as campaigns record it (FNV-1a of its canonical TOML).
pub fn scenario_hash(sc: &Scenario) -> Result<String> {
    let text = toml::to_string(sc).context("cannot serialise the scenario")?;
    Ok(wvb::shared::fnv1a(text.as_bytes()))
}

/// The `[[trains]]` event (docs/rail.md): the cars over the deck on the scenario's `[track]`
/// (seeded by `--seed`, stream `TRACK`), `histories.parquet` and `summary.json`.
fn run_trains(sc: &Scenario, a: SimulateArgs) -> Result<()> {
    for w in sc.warnings() {
        eprintln!("warning: {w}");
    }
    let basis = sc.modal_basis()?;
    sc.check_responses(&basis)?;
    let (event, names) = sc.rail_event()?;
    let opts = sc.rail_options(&basis, &event)?;
    let seed = wvb::shared::seed::derive(a.seed, wvb::shared::seed::TRACK, 0);
    let track = match sc.track_plan(&basis)? {
        Some(plan) => plan.generate(seed),
        None => wvb::field::TrackProfile::straight(),
    };
    let t0 = std::time::Instant::now();
    let r =
        wvb::solver::rail::simulate_rail(&basis, &ModalExtras::default(), &event, &track, &opts)?;
    let elapsed = t0.elapsed().as_secs_f64();
    if r.status != Status::Ok {
        bail!("rail simulation failed: {}", r.status.label());
    }
    let out = a
        .out
        .unwrap_or_else(|| PathBuf::from("results").join(&sc.name));
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let h = r
        .histories
        .as_ref()
        .ok_or_else(|| anyhow::anyhow!("the rail run recorded no histories"))?;
    let name = |c: usize| names[c].clone();
    let mut table = wvb::output::rail::rail_histories_table(&basis, h, &name);
    table.metadata = provenance(&[
        ("wvb_scenario_hash", scenario_hash(sc)?),
        ("wvb_track_seed", a.seed.to_string()),
    ]);
    table.write_parquet(&out.join("histories.parquet"))?;
    write_atomic(
        &out.join("summary.json"),
        serde_json::to_string_pretty(&wvb::output::rail::rail_summary_json(&basis, &r, &name))?
            .as_bytes(),
    )?;
    println!(
        "{}: {} cars, {} steps of {} s, {} modes, {:.3} s wall, {:.2} coupling iterations per step",
        sc.name,
        names.len(),
        r.steps,
        opts.dt,
        basis.n_modes(),
        elapsed,
        r.mean_iterations
    );
    print_peaks(&basis, &r.peaks);
    println!(
        "{:<10} {:>6} {:>7} {:>8} {:>6} {:>8} {:>8} {:>5} {:>5}",
        "car", "Q/P", "ΔP/P̄", "H kN", "D", "a_z", "a_y", "W_z", "W_y"
    );
    for (c, s) in r.cars.iter().enumerate() {
        println!(
            "{:<10} {:>6.3} {:>7.3} {:>8.2} {:>6.3} {:>8.3} {:>8.3} {:>5.2} {:>5.2}",
            names[c],
            s.derailment,
            s.load_reduction,
            s.wheelset_lateral / 1e3,
            s.overturning,
            s.body_acc_vertical,
            s.body_acc_lateral,
            s.sperling_vertical,
            s.sperling_lateral
        );
        for f in &s.flags {
            eprintln!("warning: {}: {f}", names[c]);
        }
    }
    println!("wrote {}/histories.parquet and summary.json", out.display());
    Ok(())
}

/// The peak table of a run: static and dynamic peak and (1 + I) per response.
fn print_peaks(basis: &wvb::bridge::ModalBasis, peaks: &[wvb::response::Peaks]) {
    println!(
        "{:<12} {:<13} {:>14} {:>14} {:>8}",
        "point", "quantity", "static peak", "dynamic peak", "1+I"
    );
    for (s, p) in basis.responses.iter().zip(peaks) {
        println!(
            "{:<12} {:<13} {:>14.6e} {:>14.6e} {:>8.4}",
            s.point,
            s.quantity.as_str(),
            p.static_peak(),
            p.dynamic_peak(),
            p.impact_factor()
        );
    }
}

/// The closed-loop stability of each vehicle's equivalent bicycle with the driver (before the
/// run; an unstable loop stops it in the solver unless `[driver] allow_unstable = true`).
fn print_driver_report(
    sc: &Scenario,
    event: &wvb::solver::Event,
    opts: &wvb::solver::SolverOptions,
) -> Result<()> {
    let Some(d) = opts.driver else {
        return Ok(());
    };
    let loops = wvb::solver::driver_stability(event, opts)?;
    for (i, st) in loops.iter().enumerate() {
        let name = sc.vehicle_name(i);
        match st {
            Some(st) => {
                let (r, b) = (st.vehicle.roots[0], st.bicycle.roots[0]);
                println!(
                    "driver (lambda1 = {} rad/m, lambda2 = {} rad·s/m, delay_s = {} s): vehicle `{name}` rightmost root {:.4} ± {:.4}i 1/s (equivalent bicycle {:.4} ± {:.4}i): {}",
                    d.lambda1,
                    d.lambda2,
                    d.delay,
                    r.re,
                    r.im.abs(),
                    b.re,
                    b.im.abs(),
                    if st.stable() { "stable" } else { "UNSTABLE" }
                );
            }
            None => println!("driver: vehicle `{name}` has no slip-angle tyres (not steered)"),
        }
    }
    Ok(())
}

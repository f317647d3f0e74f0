//! `wvb simulate [scenario] --out DIR`: one event; `histories.parquet` and `summary.json`.
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use wvb::campaign::{Campaign, Overrides, SampleRun};
use wvb::field::RoadProfile;
use wvb::output::event::{
    add_vehicle_histories, add_wind_histories, histories_table, summary_json, WindRow,
};
use wvb::output::table::provenance;
use wvb::scenario::wind::{WindOutcome, WindPeaks, WindSetup};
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
    /// Seed of the road roughness (and wind, track) realisation (default 0); with --sample, the
    /// campaign seed, as `wvb run --seed` sets it (default: [campaign] seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Re-run sample N of the scenario's campaign (its traffic window, roughness and wind, as
    /// `wvb run` ran it) with histories, instead of the scenario's [[vehicles]].
    #[arg(long, value_name = "N")]
    pub sample: Option<u64>,
    /// With --sample: the campaign's sample count, as `wvb run --samples` sets it (it decides
    /// which wind speed and stream a sample of a wind-on campaign draws).
    #[arg(long, requires = "sample")]
    pub samples: Option<u64>,
}

pub fn run(a: SimulateArgs) -> Result<()> {
    let sc = match &a.scenario {
        Some(p) => Scenario::load(p)?,
        None => Scenario::parse(
            DEFAULT_SCENARIO,
            "embedded default scenario (scenarios/girder_trucks.toml)",
        )?,
    };
    if let Some(i) = a.sample {
        return run_sample(sc, i, a);
    }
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
    let seed = a.seed.unwrap_or(0);
    let mut opts = sc.solver_options(&basis, &event.models)?;
    opts.record_histories = true;
    sc.check_duration(&basis, &event, &opts)?;
    print_driver_report(&sc, &event, &opts)?;
    let road = match sc.roughness_plan(&basis)? {
        Some(plan) => plan.generate(seed),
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
            let seed = wvb::shared::seed::derive(seed, wvb::shared::seed::WIND, 0);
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
    let out = a
        .out
        .unwrap_or_else(|| PathBuf::from("results").join(&sc.name));
    let mut meta = vec![
        ("wvb_scenario_hash", scenario_hash(&sc)?),
        ("wvb_roughness_seed", seed.to_string()),
    ];
    if let Some(w) = &wind {
        meta.push(("wvb_wind_seed", seed.to_string()));
        meta.push(("wvb_wind_speed_mps", w.speed.to_string()));
    }
    write_event(
        &EventRun {
            sc: &sc,
            basis: &basis,
            event: &event,
            dt: opts.dt,
            elapsed,
            coupled: &r,
            windy: windy.as_ref(),
            wind: wind.as_ref().map(|w| (w.speed, w.spin_up_s)),
        },
        &|v| sc.vehicle_name(v),
        &out,
        &meta,
    )
}

/// `wvb simulate --sample N`: sample N of the scenario's campaign run again with histories. Its
/// peaks are those of its rows in samples.parquet, bit for bit (`Campaign::simulate_sample`).
fn run_sample(sc: Scenario, i: u64, a: SimulateArgs) -> Result<()> {
    if sc.campaign.is_none() || (sc.traffic.is_none() && sc.rail_traffic.is_none()) {
        bail!(
            "{}: --sample needs a campaign scenario ([campaign] and [traffic] or [rail_traffic])",
            sc.origin
        );
    }
    let ov = Overrides {
        samples: a.samples,
        seed: a.seed,
        ..Overrides::default()
    };
    let c = Campaign::new(sc, &ov)?;
    if i >= c.run.samples {
        bail!(
            "--sample {i}: the campaign has samples 0..{} ([campaign] samples{})",
            c.run.samples,
            if c.wind_runs().is_some() {
                " × wind speeds"
            } else {
                ""
            }
        );
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(format!("{}_sample{i}", c.scenario.name)));
    let meta = vec![
        ("wvb_campaign_hash", c.run.scenario_hash.clone()),
        ("wvb_campaign_seed", c.config.seed.to_string()),
        ("wvb_sample_id", i.to_string()),
    ];
    if c.rail_traffic().is_some() {
        return run_rail_sample(&c, i, &out, meta);
    }
    let t0 = std::time::Instant::now();
    let Some((event, ran, speed)) = c.simulate_sample(i)? else {
        bail!(
            "sample {i} of {} has no vehicle in its window: nothing to simulate",
            c.scenario.name
        );
    };
    let elapsed = t0.elapsed().as_secs_f64();
    let sc = &c.scenario;
    let mut meta = meta;
    if let Some(u) = speed {
        meta.push(("wvb_wind_speed_mps", u.to_string()));
    }
    let spin_up = c.wind_runs().map_or(0.0, |w| w.setups[0].spin_up_s);
    let axles = |v: usize| {
        let m = &event.models[event.placements[v].model];
        m.contacts.iter().map(|c| c.axle + 1).max().unwrap_or(0)
    };
    write_event(
        &EventRun {
            sc,
            basis: c.basis(),
            event: &event,
            dt: c.solver_options().dt,
            elapsed,
            coupled: ran.coupled(),
            windy: match &ran {
                SampleRun::Windy(o) => Some(&**o),
                SampleRun::Windless(_) => None,
            },
            wind: speed.map(|u| (u, spin_up)),
        },
        &|v| format!("v{}_{}ax", v + 1, axles(v)),
        &out,
        &meta,
    )
}

/// A finished event run and what its outputs are written from.
struct EventRun<'a> {
    sc: &'a Scenario,
    basis: &'a wvb::bridge::ModalBasis,
    event: &'a wvb::solver::Event,
    /// Time step (s) and wall time of the run (s).
    dt: f64,
    elapsed: f64,
    coupled: &'a wvb::solver::SimResult,
    windy: Option<&'a WindOutcome>,
    /// Wind speed at the deck (m/s) and wind-only spin-up (s) of a wind-on run.
    wind: Option<(f64, f64)>,
}

/// Writes `out`/histories.parquet (with the provenance `meta`) and summary.json, and prints the
/// peaks, the vehicles' accelerations and the wind statistics. `name` names vehicle v.
fn write_event(
    e: &EventRun,
    name: &dyn Fn(usize) -> String,
    out: &std::path::Path,
    meta: &[(&str, String)],
) -> Result<()> {
    let (sc, basis, event, r) = (e.sc, e.basis, e.event, e.coupled);
    let wind_rows = e.windy.map(wind_rows);
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let h = r
        .histories
        .as_ref()
        .ok_or_else(|| anyhow::anyhow!("the solver recorded no histories"))?;
    let mut table = histories_table(basis, h, name);
    if let Some(o) = e.windy {
        let hw = o
            .wind_only
            .histories
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("the wind-only run recorded no histories"))?;
        add_wind_histories(&mut table, basis, hw);
    }
    let models: Vec<&wvb::vehicle::VehicleModel> = event
        .placements
        .iter()
        .map(|p| &event.models[p.model])
        .collect();
    let vehicle_outputs = sc.vehicle_outputs();
    if vehicle_outputs {
        add_vehicle_histories(&mut table, h, name);
    }
    table.metadata = provenance(meta);
    table.write_parquet(&out.join("histories.parquet"))?;
    write_atomic(
        &out.join("summary.json"),
        serde_json::to_string_pretty(&summary_json(
            basis,
            r,
            wind_rows.as_deref(),
            name,
            vehicle_outputs.then_some(&models[..]),
        ))?
        .as_bytes(),
    )?;
    println!(
        "{}: {} steps of {} s, {} modes, {:.3} s wall, {:.2} coupling iterations per step",
        sc.name,
        r.steps,
        e.dt,
        basis.n_modes(),
        e.elapsed,
        r.mean_iterations
    );
    print_peaks(basis, &r.peaks);
    for (v, acc) in r.max_vehicle_acceleration.iter().enumerate() {
        println!(
            "vehicle {:<12} max body acceleration {:.4} m/s²",
            name(v),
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
    if let (Some((speed, spin_up)), Some(rows)) = (e.wind, &wind_rows) {
        print_wind_rows(basis, speed, spin_up, rows);
    }
    println!("wrote {}/histories.parquet and summary.json", out.display());
    Ok(())
}

/// The wind-on table of a run at U = `speed` with `spin_up` s of wind only: (1 + I) sub and
/// tot, and the wind-only response's mean, rms and peak per response.
fn print_wind_rows(basis: &wvb::bridge::ModalBasis, speed: f64, spin_up: f64, rows: &[WindRow]) {
    println!("wind at U = {speed} m/s, {spin_up} s of wind only before the event:");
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

/// The wind-on rows of summary.json, of a road or a rail event.
fn wind_rows<C: WindPeaks>(o: &WindOutcome<C>) -> Vec<WindRow> {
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

/// `wvb simulate --sample N` of a rail campaign: sample N's trains on its track irregularity
/// (`Campaign::rail_sample_inputs`, exactly what the campaign ran) again with histories; its
/// peaks and railway indices are those of its rows in samples.parquet, bit for bit.
fn run_rail_sample(c: &Campaign, i: u64, out: &Path, meta: Vec<(&str, String)>) -> Result<()> {
    let Some(inp) = c.rail_sample_inputs(i)? else {
        bail!(
            "sample {i} of {} has no train in its window: nothing to simulate",
            c.scenario.name
        );
    };
    let opts = wvb::solver::rail::RailOptions {
        record_histories: true,
        ..inp.opts.clone()
    };
    let t0 = std::time::Instant::now();
    let r = wvb::solver::rail::simulate_rail(
        c.basis(),
        &ModalExtras::default(),
        &inp.event,
        &inp.track,
        &opts,
    )?;
    let elapsed = t0.elapsed().as_secs_f64();
    if r.status != Status::Ok {
        bail!("rail sample {i} failed: {}", r.status.label());
    }
    write_rail_event(
        &RailRun {
            sc: &c.scenario,
            basis: c.basis(),
            r: &r,
            names: &inp.names,
            dt: opts.dt,
            elapsed,
            wind: None,
            seed: c.config.seed,
        },
        out,
        meta,
    )
}

/// The `[[trains]]` event (docs/rail.md): the cars over the deck on the scenario's `[track]`
/// (seeded by `--seed`, stream `TRACK`), with the deck wind of `[wind]` and `[wind.deck]` (seed
/// stream `WIND`, as road events) and the wind on the trains of `[trains.wind]`;
/// `histories.parquet` and `summary.json`.
fn run_trains(sc: &Scenario, a: SimulateArgs) -> Result<()> {
    for w in sc.warnings() {
        eprintln!("warning: {w}");
    }
    let basis = sc.modal_basis()?;
    sc.check_responses(&basis)?;
    let (event, names) = sc.rail_event()?;
    let opts = sc.rail_options(&basis, &event)?;
    let seed = a.seed.unwrap_or(0);
    let track_seed = wvb::shared::seed::derive(seed, wvb::shared::seed::TRACK, 0);
    let track = match sc.track_plan(&basis)? {
        Some(plan) => plan.generate(track_seed),
        None => wvb::field::TrackProfile::straight(),
    };
    let wind = WindSetup::new(sc, &basis, None)?;
    let t0 = std::time::Instant::now();
    let (r, windy) = match &wind {
        None => (
            wvb::solver::rail::simulate_rail(
                &basis,
                &ModalExtras::default(),
                &event,
                &track,
                &opts,
            )?,
            None,
        ),
        Some(w) => {
            use wvb::scenario::track::{rail_wind_length, run_rail_wind};
            let plan = w.plan(rail_wind_length(w, &basis, &event, &opts))?;
            let wind_seed = wvb::shared::seed::derive(seed, wvb::shared::seed::WIND, 0);
            let o = run_rail_wind(
                w,
                &mut Scratch::default(),
                &basis,
                &w.extras(),
                &plan,
                wind_seed,
                &event,
                &track,
                &opts,
                sc.train_winds()?,
            )?;
            (o.coupled.clone(), Some(o))
        }
    };
    let elapsed = t0.elapsed().as_secs_f64();
    if r.status != Status::Ok {
        bail!("rail simulation failed: {}", r.status.label());
    }
    let out = a
        .out
        .unwrap_or_else(|| PathBuf::from("results").join(&sc.name));
    let meta = vec![
        ("wvb_scenario_hash", scenario_hash(sc)?),
        ("wvb_track_seed", seed.to_string()),
    ];
    write_rail_event(
        &RailRun {
            sc,
            basis: &basis,
            r: &r,
            names: &names,
            dt: opts.dt,
            elapsed,
            wind: wind.as_ref().zip(windy.as_ref()),
            seed,
        },
        &out,
        meta,
    )
}

/// A finished rail event to write: the run, its cars' names and the wind runs of a wind-on event.
struct RailRun<'a> {
    sc: &'a Scenario,
    basis: &'a wvb::bridge::ModalBasis,
    r: &'a wvb::solver::rail::RailResult,
    names: &'a [String],
    dt: f64,
    elapsed: f64,
    wind: Option<(&'a WindSetup, &'a wvb::scenario::track::RailWindOutcome)>,
    /// The seed of the wind streams (recorded with a wind-on event).
    seed: u64,
}

/// `histories.parquet` and `summary.json` of a rail event (provenance `meta`), and its tables on
/// the terminal.
fn write_rail_event(run: &RailRun, out: &Path, mut meta: Vec<(&str, String)>) -> Result<()> {
    let RailRun {
        sc,
        basis,
        r,
        names,
        dt,
        elapsed,
        wind,
        seed,
    } = *run;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let h = r
        .histories
        .as_ref()
        .ok_or_else(|| anyhow::anyhow!("the rail run recorded no histories"))?;
    let name = |c: usize| names[c].clone();
    let mut table = wvb::output::rail::rail_histories_table(basis, h, &name);
    let wind_rows = wind.map(|(_, o)| wind_rows(o));
    if let Some((w, o)) = wind {
        meta.push(("wvb_wind_seed", seed.to_string()));
        meta.push(("wvb_wind_speed_mps", w.speed.to_string()));
        let hw = o
            .wind_only
            .histories
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("the wind-only run recorded no histories"))?;
        add_wind_histories(&mut table, basis, hw);
    }
    table.metadata = provenance(&meta);
    table.write_parquet(&out.join("histories.parquet"))?;
    write_atomic(
        &out.join("summary.json"),
        serde_json::to_string_pretty(&wvb::output::rail::rail_summary_json(
            basis,
            r,
            wind_rows.as_deref(),
            &name,
        ))?
        .as_bytes(),
    )?;
    println!(
        "{}: {} cars, {} steps of {} s, {} modes, {:.3} s wall, {:.2} coupling iterations per step",
        sc.name,
        names.len(),
        r.steps,
        dt,
        basis.n_modes(),
        elapsed,
        r.mean_iterations
    );
    print_peaks(basis, &r.peaks);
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
    if let (Some((w, _)), Some(rows)) = (wind, &wind_rows) {
        print_wind_rows(basis, w.speed, w.spin_up_s, rows);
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

//! `wvb bench`: times the coupled reference problem (single thread) and prints the figure;
//! `--sutong-rush` the Sutong rush-hour window; `--campaign` the quickstart campaign.
use std::path::Path;
use std::time::Instant;

use anyhow::Result;
use wvb::field::RoadProfile;
use wvb::solver::{simulate, ModalExtras, NoLoads};

pub fn run(repeats: usize) -> Result<()> {
    let (basis, event, opts) = wvb::benchmarks::coupled_case()?;
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        let r = simulate(
            &basis,
            &ModalExtras::default(),
            &event,
            &RoadProfile::smooth(),
            &opts,
            &mut NoLoads,
        )?;
        times.push(t.elapsed().as_secs_f64());
        last = Some(r);
    }
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let r = last.unwrap();
    println!("coupled benchmark: 30-40-30 m beam, {} modes, {} half-car vehicles, {} steps of {} s (single thread)", basis.n_modes(), event.placements.len(), r.steps, opts.dt);
    println!(
        "  status {}, mean coupling iterations {:.2} per step (max {})",
        r.status.label(),
        r.mean_iterations,
        r.max_iterations
    );
    println!(
        "  wall time: median {:.2} ms, best {:.2} ms over {} runs",
        1e3 * times[times.len() / 2],
        1e3 * times[0],
        times.len()
    );
    print_flops(&r, times[0]);
    Ok(())
}

/// `wvb bench --campaign`: the quickstart campaign on 1 and on 2 threads (temporary output),
/// samples per second and the scaling.
pub fn campaign(samples: Option<u64>) -> Result<()> {
    use wvb::campaign::{self, Campaign, Overrides};
    let mut rates = Vec::new();
    for threads in [1usize, 2] {
        let dir = std::env::temp_dir().join(format!(
            "wvb-bench-campaign-{}-{threads}",
            std::process::id()
        ));
        std::fs::remove_dir_all(&dir).ok();
        let ov = Overrides {
            samples,
            out: Some(dir.clone()),
            threads: Some(threads),
            quiet: true,
            ..Default::default()
        };
        let c = Campaign::new(wvb::scenario::Scenario::embedded_quickstart()?, &ov)?;
        let t = Instant::now();
        let s = campaign::run(&c, &ov)?;
        let wall = t.elapsed().as_secs_f64();
        std::fs::remove_dir_all(&dir).ok();
        let rate = s.computed as f64 / s.elapsed_s;
        println!("quickstart campaign, {threads} thread(s): {} samples in {:.2} s of sampling ({wall:.2} s with aggregation): {rate:.2} samples/s", s.computed, s.elapsed_s);
        rates.push(rate);
    }
    println!("scaling 1 -> 2 threads: {:.2}x", rates[1] / rates[0]);
    Ok(())
}

/// `wvb bench --wind`: samples of the Sutong day campaign (scenarios/sutong_day.toml) without
/// wind and with seed 004's 49.8 m/s deck wind (scenarios/sutong_day_wind.toml, the same traffic
/// and roughness), thread CPU seconds per sample and their ratio, and the cost of the deck wind
/// alone (field and modal loads, wind-only run: the diagonal recurrence where it applies, with
/// the condition number of its eigenvectors printed per speed).
pub fn wind(samples: Option<u64>) -> Result<()> {
    use wvb::campaign::{Campaign, Overrides};
    use wvb::scenario::Scenario;
    use wvb::solver::Scratch;
    let n = samples.unwrap_or(4).max(1);
    let ov = Overrides {
        quiet: true,
        ..Default::default()
    };
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let windless = Campaign::new(Scenario::load(&dir.join("sutong_day.toml"))?, &ov)?;
    let windy = Campaign::new(Scenario::load(&dir.join("sutong_day_wind.toml"))?, &ov)?;
    if let Some(w) = windy.wind_runs() {
        for s in &w.setups {
            match s.built_recurrence() {
                Some(d) => println!(
                    "U = {} m/s: wind-only run as the diagonal recurrence, κ₁(V) = {:.2e}",
                    s.speed, d.condition
                ),
                None => println!("U = {} m/s: wind-only run on the Newmark step", s.speed),
            }
        }
    }
    let mut scratch = Scratch::default();
    let (mut c0, mut c1, mut field, mut run, mut counted) = (0.0, 0.0, 0.0, 0.0, 0u64);
    println!(
        "{:>6} {:>9} {:>12} {:>10} {:>8} {:>9} {:>13}",
        "sample", "vehicles", "windless s", "windy s", "ratio", "field s", "wind-only s"
    );
    // the second sub-campaign (49.8 m/s): sample samples + i has the traffic of sample i
    let offset = windy.config.samples;
    for i in 0..n {
        let a = windless.sample(i, &mut scratch);
        let b = windy.sample(offset + i, &mut scratch);
        if a.n_vehicles == 0 {
            continue;
        }
        if b.status.is_failure() {
            anyhow::bail!("windy sample {i} failed: {}", b.message);
        }
        let (f, w) = windy
            .wind_only_cpu(offset + i, &mut scratch)?
            .ok_or_else(|| anyhow::anyhow!("sample {i} has no wind"))?;
        println!(
            "{i:>6} {:>9} {:>12.3} {:>10.3} {:>8.3} {f:>9.3} {w:>13.3}",
            a.n_vehicles,
            a.cpu_s,
            b.cpu_s,
            b.cpu_s / a.cpu_s
        );
        (c0, c1, field, run) = (c0 + a.cpu_s, c1 + b.cpu_s, field + f, run + w);
        counted += 1;
    }
    let k = counted.max(1) as f64;
    println!(
        "Sutong sample (thread CPU s, mean of {counted}): windless {:.3}, windy {:.3} (ratio {:.3}); deck wind field {:.3} + wind-only run {:.3} = {:.3}",
        c0 / k,
        c1 / k,
        c1 / c0,
        field / k,
        run / k,
        (field + run) / k
    );
    Ok(())
}

/// `wvb bench --sutong-rush`: the heaviest 100 s window of scenarios/sutong_day_80.toml (9–11 h,
/// 80 km/h, 70 modes, Δt = 0.01 s) exactly as its campaign sample runs it, on one thread: user
/// CPU seconds per run (best and median), steps and coupling iterations; then the same with
/// vehicle wind on every truck (issue 12's ≤ 20 % budget). With `unilateral_wind` = U also with
/// a steady U m/s crosswind and unilateral tyres (the cost of lift-off and landing; U above about
/// 40 m/s lifts the lighter trucks), each kind of run interleaved with the others. With
/// `lateral` also with the 20 m/s vehicle wind, slip-angle tyres and the driver
/// [`RUSH_DRIVER`] on every truck (run even where a truck's loop is unstable).
pub fn sutong_rush(repeats: usize, unilateral_wind: Option<f64>, lateral: bool) -> Result<()> {
    use wvb::campaign::{Campaign, Overrides};
    use wvb::shared::os::thread_cpu_seconds;
    use wvb::solver::{simulate_in, Scratch};
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/sutong_day_80.toml");
    let scenario = wvb::scenario::Scenario::load(&path)?;
    let c = Campaign::new(scenario, &Overrides::default())?;
    // the window with the most axles (the rush hour)
    let Some((axles, i, event, road)) = c.busiest_sample()? else {
        anyhow::bail!("{}: no window has vehicles", path.display());
    };
    let (basis, opts) = (c.basis(), c.solver_options());
    let mut scratch = Scratch::default();
    let mut cpu = Vec::new();
    let mut wall = Vec::new();
    let mut last = None;
    let mut vehicle_wind = rush_vehicle_wind(&event, 20.0)?;
    let mut cpu_wind = Vec::new();
    let unilateral = match unilateral_wind {
        Some(u) => Some((
            rush_vehicle_wind(&event, u)?,
            wvb::solver::SolverOptions {
                contact: wvb::solver::ContactLaw::Unilateral,
                vehicle_outputs: true,
                ..opts.clone()
            },
        )),
        None => None,
    };
    let mut cpu_unilateral = Vec::new();
    let lateral_opts = wvb::solver::SolverOptions {
        tyre_lateral: wvb::solver::TyreLateral::Slip,
        driver: Some(RUSH_DRIVER),
        allow_unstable_driver: true,
        vehicle_outputs: true,
        ..opts.clone()
    };
    let mut cpu_lateral = Vec::new();
    let mut run = |loads: &mut dyn wvb::solver::ExternalLoads,
                   opts: &wvb::solver::SolverOptions| {
        let extras = ModalExtras::default();
        simulate_in(&mut scratch, basis, &extras, &event, &road, opts, loads)
    };
    for _ in 0..repeats.max(1) {
        let (t, c0) = (Instant::now(), thread_cpu_seconds());
        let r = run(&mut NoLoads, opts)?;
        cpu.push(thread_cpu_seconds() - c0);
        wall.push(t.elapsed().as_secs_f64());
        last = Some(r);
        let c0 = thread_cpu_seconds();
        run(&mut vehicle_wind, opts)?;
        cpu_wind.push(thread_cpu_seconds() - c0);
        if let Some((loads, uopts)) = &unilateral {
            let c0 = thread_cpu_seconds();
            let r = run(&mut loads.clone(), uopts)?;
            cpu_unilateral.push((thread_cpu_seconds() - c0, r));
        }
        if lateral {
            let c0 = thread_cpu_seconds();
            let r = run(&mut vehicle_wind, &lateral_opts)?;
            cpu_lateral.push((thread_cpu_seconds() - c0, r));
        }
    }
    let r = last.unwrap();
    cpu.sort_by(f64::total_cmp);
    wall.sort_by(f64::total_cmp);
    cpu_wind.sort_by(f64::total_cmp);
    println!(
        "Sutong rush hour: sample {i} of sutong_day_80 (80 km/h), {} trucks, {axles} axles, {} modes, {} steps of {} s (single thread)",
        event.placements.len(),
        basis.n_modes(),
        r.steps,
        opts.dt
    );
    println!(
        "  status {}, mean coupling iterations {:.2} per step (max {})",
        r.status.label(),
        r.mean_iterations,
        r.max_iterations
    );
    println!(
        "  CPU time: best {:.3} s, median {:.3} s; wall: best {:.3} s over {} runs",
        cpu[0],
        cpu[cpu.len() / 2],
        wall[0],
        cpu.len()
    );
    print_flops(&r, cpu[0]);
    println!(
        "  with vehicle wind (T1 placeholder class on every vehicle, steady 20 m/s crosswind): CPU best {:.3} s, median {:.3} s: +{:.1} % (best against best)",
        cpu_wind[0],
        cpu_wind[cpu_wind.len() / 2],
        100.0 * (cpu_wind[0] / cpu[0] - 1.0)
    );
    if !cpu_unilateral.is_empty() {
        cpu_unilateral.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (best, r) = &cpu_unilateral[0];
        let lifted = r.vehicles.iter().filter(|o| o.lift_off.is_some()).count();
        println!(
            "  with a steady {} m/s crosswind and unilateral tyres: status {}, {:.2} iterations per step, {lifted} trucks lifted a wheel; CPU best {best:.3} s, median {:.3} s: {:+.1} % (best against best)",
            unilateral_wind.unwrap_or_default(),
            r.status.label(),
            r.mean_iterations,
            cpu_unilateral[cpu_unilateral.len() / 2].0,
            100.0 * (best / cpu[0] - 1.0)
        );
    }
    if !cpu_lateral.is_empty() {
        // the pre-run stability report of every truck (skipped by the runs: allow_unstable)
        let c0 = thread_cpu_seconds();
        let loops = wvb::solver::driver_stability(&event, &lateral_opts)?;
        let report = thread_cpu_seconds() - c0;
        let unstable = loops.iter().flatten().filter(|l| !l.stable()).count();
        println!(
            "  the driver's stability report of the {} trucks: {report:.3} CPU-s; {unstable} unstable",
            loops.len()
        );
        cpu_lateral.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (best, r) = &cpu_lateral[0];
        let offset = r.vehicles.iter().map(|o| o.max_offset).fold(0.0, f64::max);
        println!(
            "  with the 20 m/s vehicle wind, slip-angle tyres and the driver (lambda1 = {}, lambda2 = {}, delay_s = {}): status {}, {:.2} iterations per step, largest lane offset {offset:.3} m; CPU best {best:.3} s, median {:.3} s: {:+.1} % (best against best)",
            RUSH_DRIVER.lambda1,
            RUSH_DRIVER.lambda2,
            RUSH_DRIVER.delay,
            r.status.label(),
            r.mean_iterations,
            cpu_lateral[cpu_lateral.len() / 2].0,
            100.0 * (best / cpu[0] - 1.0)
        );
    }
    Ok(())
}

/// The driver of the rush-hour bench's lateral run (rad/m, rad·s/m, s).
const RUSH_DRIVER: wvb::vehicle::lateral::Driver = wvb::vehicle::lateral::Driver {
    lambda1: 0.005,
    lambda2: 0.01,
    delay: 0.1,
};

/// The vehicle-wind loads of the rush-hour bench: the T1 placeholder class (docs/vehicles.md)
/// on every placement, lane factor 1, a steady crosswind of `u` m/s towards +Y, quasi-static. Per
/// vehicle and step it does what the deck-record wind of `scenario::wind::VehicleWind` does but
/// for the record's bilinear interpolation (a binary search and six products).
fn rush_vehicle_wind(
    event: &wvb::solver::Event,
    u: f64,
) -> Result<wvb::scenario::vehicle_wind::SteadyVehicleWind> {
    use wvb::scenario::vehicle_wind::{SteadyVehicleWind, VehicleWindConfig};
    let cfg: VehicleWindConfig = toml::from_str("[classes.t1]\ncoefficients = \"T1\"\n")?;
    let n = event.placements.len();
    let classes = vec![Some("t1".to_string()); n];
    // the library trucks' centre-of-gravity height (m); the cost does not depend on it
    let cg = vec![1.5; event.models.len()];
    SteadyVehicleWind::for_event(&cfg, event, &classes, &vec![None; n], &cg, u, 1.0)
}

/// The run's flops by the model of docs/performance.md and the rate they imply in `seconds`
/// (the whole run: kinematics, coupling and recording).
fn print_flops(r: &wvb::solver::SimResult, seconds: f64) {
    println!(
        "  flop model: {:.3} GFLOP per run, {:.0} per step: {:.2} GFLOP/s in the best run",
        1e-9 * r.flops,
        r.flops / r.steps.max(1) as f64,
        1e-9 * r.flops / seconds
    );
}

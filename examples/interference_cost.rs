//! The cost of vehicle wind, seed 000's deck–vehicle interference and the wake rule on a
//! Sutong rush-hour wind-on sample (docs/vehicles.md, "Deck–vehicle interference in the deck
//! load"): scenarios/sutong_day_wind.toml at 30 m/s, the window with the most axles, every
//! truck a T1 class (length 12 m). Four runs of `WindSetup::run_event` (wind-only run and
//! coupled run), interleaved, each `--repeats` times, in thread CPU seconds:
//! deck wind only; + vehicle wind; + interference (R = 0.95 drag, 1.05 lift and moment on all
//! 21 segments, the worst case: every covered load point corrected; with `local`, only on the
//! three segments under each truck); + the wake rule (0.5).
//!
//! `cargo run --release --example interference_cost -- [repeats] [local]`

use anyhow::Result;
use wvb::campaign::{Campaign, Overrides};
use wvb::scenario::vehicle_wind::SteadyVehicleWind;
use wvb::scenario::wind::VehicleWind;
use wvb::scenario::Scenario;
use wvb::shared::os::thread_cpu_seconds;
use wvb::shared::seed::{derive, WIND};
use wvb::solver::Scratch;

fn main() -> Result<()> {
    let repeats: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(3);
    // `local`: factors ≠ 1 only on the three segments under each truck (j = −1, 0, 1)
    let local = std::env::args().nth(2).is_some_and(|a| a == "local");
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let seg = |v: &str| {
        let r: Vec<String> = (-10..=10)
            .map(|j: i32| {
                let v = if local && j.abs() > 1 { "1.0" } else { v };
                format!("[{v}, 0.0, 0.0]")
            })
            .collect();
        format!("[{}]", r.join(", "))
    };
    let text = std::fs::read_to_string(dir.join("sutong_day_wind.toml"))?
        .replace("speeds = [30.0, 49.8]", "speeds = [30.0]")
        + &format!(
            "\n[vehicle_wind]\n[vehicle_wind.classes.truck]\ncoefficients = \"T1\"\nlength_m = 12.0\n\
             deck_interference = {{ drag = {}, lift = {}, moment = {} }}\n",
            seg("0.95"),
            seg("1.05"),
            seg("1.05")
        );
    let mut sc = Scenario::parse(&text, "sutong_day_wind.toml + interference")?;
    sc.base_dir = dir.clone();
    let c = Campaign::new(sc.clone(), &Overrides::default())?;
    let seed = c.run.seed;
    let samples = sc.campaign.as_ref().unwrap().samples;
    let (axles, i, event, road) = c.busiest_sample()?.expect("a window with vehicles");
    let w = c.wind_runs().unwrap();
    let (k, j) = w.pick(seed, i, samples);
    let cfg = sc.vehicle_wind.as_ref().unwrap();
    let n = event.placements.len();
    let lanes: Vec<Option<usize>> = event
        .placements
        .iter()
        .map(|p| (1..=sc.bridge.lane_count()).find(|&l| sc.bridge.lane_y(l) == Some(p.lane_y)))
        .collect();
    let cg = vec![1.5; event.models.len()];
    let placed = |interference: bool| -> Result<VehicleWind> {
        let mut p = SteadyVehicleWind::for_event(
            cfg,
            &event,
            &vec![Some("truck".to_string()); n],
            &lanes,
            &cg,
            0.0,
            1.0,
        )?
        .placed;
        if !interference {
            p.iter_mut().flatten().for_each(|p| p.interference = None);
        }
        VehicleWind::new(&event, p)
    };
    let kinds = [
        "deck wind only",
        "+ vehicle wind",
        "+ interference",
        "+ wake 0.5",
    ];
    println!(
        "sample {i}: {n} trucks, {axles} axles, {} modes, {} load points, U = {} m/s",
        c.basis().n_modes(),
        w.setups[k].aero.grid.len(),
        w.setups[k].speed
    );
    let mut cpu = vec![Vec::new(); kinds.len()];
    let mut scratch = Scratch::default();
    for _ in 0..repeats {
        for (kind, times) in cpu.iter_mut().enumerate() {
            let vehicles = match kind {
                0 => None,
                1 => Some(placed(false)?),
                2 => Some(placed(true)?),
                _ => Some(placed(true)?.with_wake(Some(0.5))),
            };
            let t0 = thread_cpu_seconds();
            let o = w.setups[k].run_event(
                &mut scratch,
                c.basis(),
                &w.extras[k],
                &w.plans[k],
                derive(seed, WIND, j),
                &event,
                &road,
                c.solver_options(),
                vehicles,
            )?;
            times.push(thread_cpu_seconds() - t0);
            if times.len() == 1 {
                println!(
                    "  {:<16} {} steps, {:.2} coupling iterations per step",
                    kinds[kind], o.coupled.steps, o.coupled.mean_iterations
                );
            }
        }
    }
    let base = cpu[0].iter().copied().fold(f64::INFINITY, f64::min);
    for (kind, times) in cpu.iter().enumerate() {
        let best = times.iter().copied().fold(f64::INFINITY, f64::min);
        let list: Vec<String> = times.iter().map(|t| format!("{t:.3}")).collect();
        println!(
            "  {:<16} CPU-s {} (best {best:.3}, {:+.1} % on deck wind only)",
            kinds[kind],
            list.join(", "),
            100.0 * (best / base - 1.0)
        );
    }
    Ok(())
}

//! Vehicle wind in wind-on campaigns (`[campaign] vehicle_wind_classes`) and seed 000's
//! deck–vehicle interference in the deck load (docs/vehicles.md, issue 12).
//!
//! The campaign is tests/data/campaign_wind.toml (20–30–20 m girder, bootstrapped Sutong
//! records, deck wind at 20 and 35 m/s) with two T1 classes mapped by axle count.

mod common;

use std::path::{Path, PathBuf};

use wvb::campaign::{Campaign, Overrides};
use wvb::output::samples::SampleVehicles;
use wvb::scenario::vehicle_wind::SteadyVehicleWind;
use wvb::scenario::wind::{point_wind, VehicleWind};
use wvb::scenario::Scenario;
use wvb::shared::seed::{derive, WIND};
use wvb::solver::{Event, ExternalLoads, Scratch, SimResult};
use wvb::vehicle::library::TruckSuspension;
use wvb::vehicle::wind::{DeckInterference, RelativeWind, INTERFERENCE_SEGMENTS};

const SEED: u64 = 7;
const SAMPLES: u64 = 6;

const VEHICLE_WIND: &str = r#"
[vehicle_wind]
lane_factors = [1.0, 0.95, 0.9, 0.9, 0.95, 1.0]
[vehicle_wind.classes.light_truck]
coefficients = "T1"
[vehicle_wind.classes.truck]
coefficients = "T1"
area_m2 = 20.0
h_ref_m = 2.0
length_m = 12.0
"#;

const MAP: &str = r#"vehicle_wind_classes = { "2" = "light_truck", default = "truck" }"#;

/// The wind campaign with `map` in `[campaign]` (none if empty) and `extra` appended, written
/// to a scratch directory with the traffic path made absolute.
fn variant(name: &str, map: &str, extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(common::repo("tests/data/campaign_wind.toml"))
        .unwrap()
        .replace(
            "../../traffic_data/sutong_day.csv",
            common::repo("traffic_data/sutong_day.csv")
                .to_str()
                .unwrap(),
        )
        .replace("bootstrap = 200\n", &format!("bootstrap = 200\n{map}\n"));
    let dir = common::tmp_dir(name);
    let path = dir.join("scenario.toml");
    std::fs::write(&path, format!("{text}\n{extra}")).unwrap();
    path
}

fn campaign(path: &Path) -> anyhow::Result<Campaign> {
    Campaign::new(Scenario::load(path)?, &Overrides::default())
}

/// The axle count of a model (its contacts number their axles from 0).
fn axles(event: &Event, placement: usize) -> usize {
    let m = &event.models[event.placements[placement].model];
    m.contacts.iter().map(|c| c.axle).max().unwrap() + 1
}

/// The vehicle wind of `event` built as `wvb simulate` builds it for `[[vehicles]]` entries
/// (`SteadyVehicleWind::for_event` with each vehicle's class, lane and the campaign trucks'
/// centre-of-gravity height), the classes chosen here by hand from the axle counts.
fn library_vehicle_wind(sc: &Scenario, event: &Event) -> VehicleWind {
    let cfg = sc.vehicle_wind.as_ref().unwrap();
    let n = event.placements.len();
    let classes: Vec<Option<String>> = (0..n)
        .map(|i| {
            Some(
                if axles(event, i) == 2 {
                    "light_truck"
                } else {
                    "truck"
                }
                .to_string(),
            )
        })
        .collect();
    let lanes: Vec<Option<usize>> = event
        .placements
        .iter()
        .map(|p| (1..=sc.bridge.lane_count()).find(|&l| sc.bridge.lane_y(l) == Some(p.lane_y)))
        .collect();
    let cg = vec![TruckSuspension::default().cg_height; event.models.len()];
    let placed = SteadyVehicleWind::for_event(cfg, event, &classes, &lanes, &cg, 0.0, 1.0)
        .unwrap()
        .placed;
    VehicleWind::new(event, placed).unwrap()
}

/// Sample i of `c` run by hand: its inputs, the campaign's shared wind runs and the given
/// vehicle wind through `WindSetup::run_event`.
fn library_run(c: &Campaign, i: u64, vehicles: Option<VehicleWind>) -> SimResult {
    let w = c.wind_runs().unwrap();
    let (k, j) = w.pick(SEED, i, SAMPLES);
    let (event, road) = c.sample_inputs(i).unwrap().unwrap();
    w.setups[k]
        .run_event(
            &mut Scratch::default(),
            c.basis(),
            &w.extras[k],
            &w.plans[k],
            derive(SEED, WIND, j),
            &event,
            &road,
            c.solver_options(),
            vehicles,
        )
        .unwrap()
        .coupled
}

/// Debug text of a result's outcomes: equal text ⇔ equal bits (shortest round-trip floats).
fn outcome(r: &SimResult) -> String {
    format!(
        "{:?}\n{:?}\n{:?}\n{:?}\n{}",
        r.peaks, r.peaks_sub, r.vehicles, r.status, r.mean_iterations
    )
}

/// A wind-on campaign sample with the class map carries the vehicle wind of a library run of
/// the same sample with the same record (bitwise: vehicle columns and peaks), at both speeds;
/// the wind loads the trucks (larger load transfer than without the map).
#[test]
fn campaign_samples_carry_the_vehicle_wind_of_a_library_run() {
    let sc_path = variant("map", MAP, VEHICLE_WIND);
    let c = campaign(&sc_path).unwrap();
    let sc = Scenario::load(&sc_path).unwrap();
    for i in [4, 10] {
        let rec = c.sample(i, &mut Scratch::default());
        assert_eq!(rec.status.as_str(), "ok", "sample {i}: {}", rec.message);
        let (event, _) = c.sample_inputs(i).unwrap().unwrap();
        assert!(
            (0..event.placements.len()).any(|p| axles(&event, p) == 2)
                && (0..event.placements.len()).any(|p| axles(&event, p) > 2),
            "sample {i} should hold both classes"
        );
        let with = library_run(&c, i, Some(library_vehicle_wind(&sc, &event)));
        let expect = SampleVehicles::of(&with.vehicles);
        assert_eq!(
            format!("{:?}", rec.vehicles),
            format!("{:?}", Some(expect.clone())),
            "sample {i}: vehicle columns"
        );
        for (r, p) in rec.peaks.iter().zip(&with.peaks) {
            assert_eq!(r.dynamic_peak.to_bits(), p.dynamic_peak().to_bits());
            assert_eq!(r.static_peak.to_bits(), p.static_peak().to_bits());
        }
        let without = SampleVehicles::of(&library_run(&c, i, None).vehicles);
        assert!(
            expect.max_ltr > without.max_ltr,
            "sample {i}: the crosswind must raise the load transfer ({} vs {})",
            expect.max_ltr,
            without.max_ltr
        );
        eprintln!(
            "sample {i}: max LTR {:.4} with vehicle wind, {:.4} without; min wheel force {:.0} / {:.0} N",
            expect.max_ltr, without.max_ltr, expect.min_wheel_force_n, without.min_wheel_force_n
        );
    }
    // without the map the campaign's vehicles feel no wind: the samples equal the library run
    // without vehicle wind
    let plain = campaign(&variant("nomap", "", VEHICLE_WIND)).unwrap();
    let rec = plain.sample(1, &mut Scratch::default());
    assert_eq!(
        format!("{:?}", rec.vehicles),
        format!(
            "{:?}",
            Some(SampleVehicles::of(&library_run(&plain, 1, None).vehicles))
        )
    );
}

/// The campaign with the map over 1 and 2 threads: identical samples tables.
#[test]
fn campaign_vehicle_wind_is_independent_of_the_thread_count() {
    let sc = variant("threads", MAP, VEHICLE_WIND);
    let dir = sc.parent().unwrap().to_path_buf();
    let run = |threads: &str| {
        let out = dir.join(format!("t{threads}"));
        common::ok(
            common::wvb()
                .arg("run")
                .arg(&sc)
                .args(["--quiet", "--threads", threads, "--out"])
                .arg(&out),
        );
        common::samples(&out)
    };
    let (a, b) = (run("1"), run("2"));
    common::assert_same_results(&a, &b, "vehicle wind: threads 1 vs 2");
    // T1 at 35 m/s overturns trucks of this traffic (bilateral tyres: a windward wheel force
    // goes through 0 into tension), at 20 m/s none
    let (speed, acc) = (
        a.f64s("wind_speed_mps").unwrap(),
        a.strs("accident").unwrap(),
    );
    let (lift, fmin) = (
        a.bools("lift_off").unwrap(),
        a.f64s("min_wheel_force_n").unwrap(),
    );
    assert!((0..a.n_rows()).any(|r| speed[r] == 35.0 && acc[r] == "overturning"));
    assert!((0..a.n_rows()).all(|r| speed[r] == 35.0 || acc[r] == "none"));
    assert!((0..a.n_rows()).all(|r| lift[r] == (fmin[r] <= 0.0)));
}

/// Errors of the map name the key and the fix, before any sample runs.
#[test]
fn class_map_errors_name_the_key_and_the_fix() {
    let err = |name: &str, map: &str, extra: &str| {
        format!(
            "{:#}",
            campaign(&variant(name, map, extra))
                .err()
                .unwrap_or_else(|| panic!("{name}: the campaign must be refused"))
        )
    };
    let e = err(
        "unknown",
        r#"vehicle_wind_classes = { "3" = "bus", default = "truck" }"#,
        VEHICLE_WIND,
    );
    assert!(
        e.contains(r#"campaign.vehicle_wind_classes."3" = "bus""#)
            && e.contains("classes: light_truck, truck"),
        "{e}"
    );
    let e = err(
        "badkey",
        r#"vehicle_wind_classes = { two = "truck" }"#,
        VEHICLE_WIND,
    );
    assert!(
        e.contains(r#"the key "two""#) && e.contains("axle counts"),
        "{e}"
    );
    let e = err(
        "unmapped",
        r#"vehicle_wind_classes = { "2" = "light_truck" }"#,
        VEHICLE_WIND,
    );
    assert!(
        e.contains("campaign.vehicle_wind_classes has no class for")
            && e.contains("3 axles")
            && e.contains("default"),
        "{e}"
    );
    let e = err("nosection", MAP, "");
    assert!(e.contains("no [vehicle_wind] section"), "{e}");
    // a windless campaign: the vehicles would have no wind record to read
    let windless = variant("windless", MAP, VEHICLE_WIND);
    let text = std::fs::read_to_string(&windless).unwrap();
    let (head, rest) = text.split_at(text.find("[wind]").unwrap());
    let tail = &rest[rest.find("[vehicle_wind]").unwrap()..];
    std::fs::write(&windless, format!("{head}{tail}")).unwrap();
    let e = format!("{:#}", campaign(&windless).err().unwrap());
    assert!(e.contains("needs [wind] with [wind.deck]"), "{e}");
}

/// The interference factors of one deck force per segment.
fn table(f: impl Fn(usize, usize) -> [f64; 3]) -> DeckInterference {
    let force = |c: usize| (0..INTERFERENCE_SEGMENTS).map(|j| f(j, c)).collect();
    DeckInterference {
        drag: force(0),
        lift: force(1),
        moment: force(2),
    }
}

/// `event`'s vehicle wind with the interference `r` (segments of L_v = 12 m) on every vehicle.
fn with_interference(sc: &Scenario, event: &Event, r: &DeckInterference) -> VehicleWind {
    let mut vw = library_vehicle_wind(sc, event);
    for p in vw.placed.iter_mut().flatten() {
        p.interference = Some(r.clone());
        p.length = Some(12.0);
    }
    vw
}

/// With every factor 1 the interference leaves the coupled run bit for bit; a factor ≠ 1
/// changes it.
#[test]
fn neutral_interference_is_bit_identical() {
    let sc_path = variant("neutral", MAP, VEHICLE_WIND);
    let (c, sc) = (
        campaign(&sc_path).unwrap(),
        Scenario::load(&sc_path).unwrap(),
    );
    let (event, _) = c.sample_inputs(2).unwrap().unwrap();
    let plain = library_run(&c, 2, Some(library_vehicle_wind(&sc, &event)));
    let neutral = library_run(
        &c,
        2,
        Some(with_interference(&sc, &event, &DeckInterference::neutral())),
    );
    assert_eq!(outcome(&plain), outcome(&neutral));
    let raised = library_run(
        &c,
        2,
        Some(with_interference(
            &sc,
            &event,
            &table(|_, _| [1.3, 0.0, 0.0]),
        )),
    );
    assert_ne!(outcome(&plain), outcome(&raised));
}

/// The interference's modal load against a hand projection: per load point k the trapezoidal
/// cell [m_{k−1}, m_k] (midpoints; the ends at the end points), its overlap with each segment
/// [x_c + (j − ½)L_v/3, x_c + (j + ½)L_v/3] around each vehicle's centre x_c = X_front −
/// dir·L_wb/2 (the kinematics by hand: X_front = X_entry + dir·V·(t − t_entry)), and
/// ΔQ_n = Σ overlap·(R_j,c − 1)·F_k,c·Ψ_k,c,n with F_k the static force at α₀ plus the
/// quasi-steady buffeting force of the record at the point (the linear static state of this
/// deck has every station at α₀). Two tables: a uniform R per force (the deck load raised by R
/// under and around the vehicle), and factors that differ per segment and depend on α (the
/// relative yaw at x_c). Tolerance 1e-12 of the largest |ΔQ|: the same products summed in
/// another order.
#[test]
fn interference_load_equals_a_hand_projection() {
    let sc_path = variant("hand", MAP, VEHICLE_WIND);
    let (c, sc) = (
        campaign(&sc_path).unwrap(),
        Scenario::load(&sc_path).unwrap(),
    );
    let i = 4;
    let w = c.wind_runs().unwrap();
    let (k, j) = w.pick(SEED, i, SAMPLES);
    let setup = &w.setups[k];
    let (event, _) = c.sample_inputs(i).unwrap().unwrap();
    let basis = c.basis();
    let opts = setup.event_options(basis, &event, c.solver_options());
    let ts = opts.t_start.unwrap();
    let grid = &setup.aero.grid;
    let sec = &setup.aero.spec.section;
    let u_mean = setup.speed;
    let (x0, x1) = (basis.deck.x[0], *basis.deck.x.last().unwrap());
    let uniform = table(|_, c| [[1.1, 1.25, 0.8][c], 0.0, 0.0]);
    let varying = table(|j, c| {
        [
            1.0 + 0.02 * (j as f64 - 10.0) + 0.01 * c as f64,
            0.3,
            -0.2 * (c as f64 + 1.0),
        ]
    });
    let nm = basis.n_modes();
    let (mut checked, mut worst) = (0, 0.0f64);
    for r in [&uniform, &varying] {
        let mut vw = with_interference(&sc, &event, r);
        vw.locate(basis, &event, &opts);
        let mut sample = setup
            .sample(&w.plans[k], derive(SEED, WIND, j), ts)
            .unwrap();
        let (q, qd) = (vec![0.0; nm], vec![0.0; nm]);
        for t in [4.0, 6.0, 13.0, 16.0, 19.5, 23.0] {
            let mut base = vec![0.0; nm];
            sample.vehicles = None;
            sample.modal(t, &q, &qd, &mut base);
            let mut with = vec![0.0; nm];
            sample.vehicles = Some(vw.clone());
            sample.modal(t, &q, &qd, &mut with);
            let got: Vec<f64> = with.iter().zip(&base).map(|(a, b)| a - b).collect();
            // by hand
            let f = &sample.field;
            let s = ((t - sample.t0) / f.dt).clamp(0.0, (f.n_t - 1) as f64);
            let (i0, ft) = (s.floor() as usize, s - s.floor());
            let rec = |v: &[f64], p: usize| {
                v[p * f.n_t + i0] + ft * (v[p * f.n_t + i0 + 1] - v[p * f.n_t + i0])
            };
            let c0 = sec.coefficients_at(sec.mean_angle);
            let (fs, beta) = (
                sec.static_force(u_mean, sec.mean_angle),
                sec.buffeting_gains(u_mean, &c0),
            );
            let np = grid.x.len();
            let mut hand = vec![0.0; nm];
            let mut on_deck = 0;
            for p in &event.placements {
                let m = &event.models[p.model];
                let dir = p.direction.sign();
                let x_entry = if dir > 0.0 { x0 } else { x1 };
                let xc = x_entry + dir * p.speed * (t - p.entry_time) - dir * 0.5 * m.wheelbase();
                if xc < x0 || xc > x1 {
                    continue;
                }
                on_deck += 1;
                let (uc, wc) = point_wind(f, sample.t0, t, xc);
                let alpha =
                    RelativeWind::crosswind(p.speed, dir, grid.s_w, f.mean + uc, wc, 0.0, 0.0)
                        .yaw();
                let lv3 = 12.0 / 3.0;
                for kp in 0..np {
                    let a = if kp == 0 {
                        grid.x[0]
                    } else {
                        0.5 * (grid.x[kp - 1] + grid.x[kp])
                    };
                    let b = if kp + 1 == np {
                        grid.x[np - 1]
                    } else {
                        0.5 * (grid.x[kp] + grid.x[kp + 1])
                    };
                    let (uk, wk) = (rec(&f.u, kp), rec(&f.w, kp));
                    for jj in -10i32..=10 {
                        let lo = xc + (jj as f64 - 0.5) * lv3;
                        let hi = xc + (jj as f64 + 0.5) * lv3;
                        let overlap = b.min(hi) - a.max(lo);
                        if overlap <= 0.0 {
                            continue;
                        }
                        let [rd, rl, rm] = r.factors(jj, alpha);
                        // section order (L, D, M)
                        for (cmp, rr) in [(0, rl), (1, rd), (2, rm)] {
                            let force = fs[cmp] + beta[cmp][0] * uk + beta[cmp][1] * wk;
                            for (h, psi) in hand.iter_mut().zip(grid.psi(kp, cmp)) {
                                *h += overlap * (rr - 1.0) * force * psi;
                            }
                        }
                    }
                }
            }
            let scale = hand.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if on_deck == 0 {
                assert!(got.iter().all(|v| *v == 0.0));
                continue;
            }
            assert!(scale > 0.0);
            worst = got
                .iter()
                .zip(&hand)
                .fold(worst, |a, (g, h)| a.max((g - h).abs() / scale));
            for (g, h) in got.iter().zip(&hand) {
                assert!(
                    (g - h).abs() <= 1e-12 * scale,
                    "t = {t}: {g} vs {h} (scale {scale})"
                );
            }
            checked += 1;
        }
    }
    assert!(checked >= 8, "vehicles on the deck at too few of the times");
    eprintln!("{checked} (table, time) pairs with vehicles on the deck; largest |ΔQ − hand| = {worst:.1e} of max |ΔQ|");
}

/// The wake rule (`[vehicle_wind] wake_factor`): two equal trucks side by side, one in lane 3
/// (Y = −1.875 m, upwind of the other: the wind blows towards +Y) and one in lane 4, then the
/// downwind one alone further on. While their bodies overlap the downwind truck's wind loads
/// are the factor times those without the rule (to round-off: the roll DOF sums two scaled
/// loads), and the upwind truck's are unchanged; a factor of 1 changes nothing, bit for bit.
#[test]
fn wake_factor_scales_the_downwind_vehicle_while_overlapped() {
    let sc_path = variant("wake", MAP, VEHICLE_WIND);
    let (c, sc) = (
        campaign(&sc_path).unwrap(),
        Scenario::load(&sc_path).unwrap(),
    );
    let (sample_event, _) = c.sample_inputs(2).unwrap().unwrap();
    let w = c.wind_runs().unwrap();
    let setup = &w.setups[0];
    assert_eq!(setup.aero.grid.s_w, 1.0);
    let mut event = Event {
        models: vec![sample_event.models[sample_event.placements[0].model].clone()],
        placements: vec![],
    };
    for (lane_y, entry) in [(-1.875, 0.0), (1.875, 0.0), (1.875, 20.0)] {
        event.placements.push(wvb::solver::Placement {
            model: 0,
            lane_y,
            direction: wvb::solver::Direction::Increasing,
            speed: 20.0,
            entry_time: entry,
        });
    }
    let opts = setup.event_options(c.basis(), &event, c.solver_options());
    let mut sample = setup
        .sample(&w.plans[0], derive(SEED, WIND, 0), opts.t_start.unwrap())
        .unwrap();
    let n = event.models[0].n_dof();
    let loads = |sample: &mut wvb::scenario::wind::WindSample, t: f64, i: usize| {
        let mut f = vec![0.0; n];
        let x_front = c.basis().deck.x[0] + 20.0 * (t - event.placements[i].entry_time);
        sample.vehicle(t, i, x_front, &mut f);
        f
    };
    let build = |factor: Option<f64>| {
        let mut v = library_vehicle_wind(&sc, &event).with_wake(factor);
        v.locate(c.basis(), &event, &opts);
        v
    };
    let t = 1.5; // the first two side by side on the deck, the third on its approach
    let mut plain = Vec::new();
    sample.vehicles = Some(build(None));
    for i in 0..3 {
        plain.push(loads(&mut sample, t, i));
    }
    assert!(plain[1].iter().any(|v| *v != 0.0));
    sample.vehicles = Some(build(Some(0.4)));
    let waked: Vec<_> = (0..3).map(|i| loads(&mut sample, t, i)).collect();
    assert_eq!(waked[0], plain[0], "the upwind truck is not in a wake");
    // the roll DOF takes M_x + h_cg·F_y of the scaled loads: 0.4 times the sum to round-off
    let scale = plain[1].iter().fold(0.0f64, |a, v| a.max(v.abs()));
    for (w, p) in waked[1].iter().zip(&plain[1]) {
        assert!(
            (w - 0.4 * p).abs() <= 1e-15 * scale,
            "the downwind truck's loads times 0.4: {w} vs {p}"
        );
    }
    assert_eq!(waked[2], plain[2], "the third truck overlaps nobody upwind");
    sample.vehicles = Some(build(Some(1.0)));
    for (i, p) in plain.iter().enumerate() {
        assert_eq!(&loads(&mut sample, t, i), p);
    }
}

/// `deck_interference` needs the vehicle length, `wake_factor` a factor ≥ 0 and `entry_ramp_s`
/// a time ≥ 0: errors name the key.
#[test]
fn interference_and_wake_keys_are_checked() {
    let text = std::fs::read_to_string(common::repo("scenarios/vehicle_wind_deck.toml")).unwrap();
    let e = format!(
        "{:#}",
        Scenario::parse(&text.replace("length_m = 9.0\n", ""), "test.toml").unwrap_err()
    );
    assert!(
        e.contains("vehicle_wind.classes.light_truck.deck_interference needs vehicle_wind.classes.light_truck.length_m"),
        "{e}"
    );
    let e = format!(
        "{:#}",
        Scenario::parse(
            &text.replace(
                "lane_factors = [1.0, 0.9]",
                "lane_factors = [1.0, 0.9]\nwake_factor = -0.5"
            ),
            "test.toml"
        )
        .unwrap_err()
    );
    assert!(e.contains("vehicle_wind.wake_factor = -0.5"), "{e}");
    let e = format!(
        "{:#}",
        Scenario::parse(
            &text.replace(
                "lane_factors = [1.0, 0.9]",
                "lane_factors = [1.0, 0.9]\nentry_ramp_s = -3.0"
            ),
            "test.toml"
        )
        .unwrap_err()
    );
    assert!(e.contains("vehicle_wind.entry_ramp_s = -3"), "{e}");
}

/// The example scenario (scenarios/vehicle_wind_deck.toml) runs in `wvb simulate`; its
/// interference changes the bridge response against the same scenario without the factors,
/// and leaves the vehicle wind (the trucks' wheel forces) on the same footing.
#[test]
fn the_interference_example_simulates() {
    let sc = common::repo("scenarios/vehicle_wind_deck.toml");
    let dir = common::tmp_dir("example");
    let text = std::fs::read_to_string(&sc).unwrap();
    let start = text.find("deck_interference = ").unwrap();
    let end = start + text[start..].find('\n').unwrap() + 1;
    let plain = dir.join("plain.toml");
    std::fs::write(&plain, format!("{}{}", &text[..start], &text[end..])).unwrap();
    let run = |sc: &Path, out: &str| {
        let out = dir.join(out);
        common::ok(common::wvb().arg("simulate").arg(sc).arg("--out").arg(&out));
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        j
    };
    let (with, without) = (run(&sc, "with"), run(&plain, "without"));
    let rows = |j: &serde_json::Value| j.as_array().unwrap().clone();
    assert!(!rows(&with).is_empty());
    assert_ne!(with, without, "the interference must change the outputs");
}

/// A light truck entering a steady crosswind (30 m/s, I_u = 0.1 %) on a rigid road approach of
/// 250 m at 25 m/s (10 s), then a 40 m girder. Its slowest body mode, a roll–sway oscillation of
/// period T_n ≈ 2.2 s, is lightly damped. Without `entry_ramp_s` the truck meets the full wind at
/// once from its windless equilibrium, and its windward wheels overshoot their steady unloading
/// like a step response (1 + e^{−πζ/√(1−ζ²)}: more than 1.3 for damping ζ below 0.35). With a
/// 6 s raised-cosine ramp the overshoot is at most 1/((2T/T_n)² − 1) = 3.4 %, plus the 0.1 %
/// gusts: below 5 %. The steady unloading is the ramped run's mean over the last 2.2 s of the
/// approach (one period of the residual oscillation). On the deck both runs carry the same
/// wind loads.
#[test]
fn entry_ramp_removes_the_start_transient() {
    let text = std::fs::read_to_string(common::repo("scenarios/vehicle_wind_deck.toml")).unwrap();
    let head = text.split("[[vehicles]]").next().unwrap();
    let truck = &text[text.find("[[vehicles]]").unwrap()
        ..text.find("[[vehicles]]\nname = \"truck_30t\"").unwrap()];
    let wind = &text[text.find("[wind]").unwrap()..text.find("[vehicle_wind]").unwrap()];
    let base = format!(
        "{head}\napproach = 250.0\nfree_vibration = 0.5\n{truck}{}",
        wind.replace("mean_speed_mps = 20.0", "mean_speed_mps = 30.0")
            .replace(
                "turbulence_intensity_u = 0.12",
                "turbulence_intensity_u = 0.001"
            )
    );
    let run = |ramp: &str| {
        let dir = common::tmp_dir(&format!("entry_ramp{}", ramp.len()));
        let path = dir.join("scenario.toml");
        let vw = format!(
            "[vehicle_wind]\nair_density = 1.225\n{ramp}\n[vehicle_wind.classes.light_truck]\ncoefficients = \"T1\"\narea_m2 = 10.5\nh_ref_m = 1.5\nvehicles = [\"light_truck\"]\n"
        );
        std::fs::write(&path, format!("{base}\n{vw}")).unwrap();
        let out = dir.join("out");
        common::ok(
            common::wvb()
                .arg("simulate")
                .arg(&path)
                .arg("--out")
                .arg(&out),
        );
        wvb::output::table::read_parquet(&out.join("histories.parquet")).unwrap()
    };
    let (plain, ramped) = (run(""), run("entry_ramp_s = 6.0"));
    let col = |t: &wvb::output::table::Table, c: &str| -> Vec<f64> {
        match t.column(c) {
            Some(wvb::output::table::Column::F64(v)) => v.clone(),
            other => panic!("column {c}: {other:?}"),
        }
    };
    let t = col(&plain, "t_s");
    assert_eq!(t, col(&ramped, "t_s"));
    // wheel forces summed over the two axles of one side
    let side = |tab: &wvb::output::table::Table, s: &str| -> Vec<f64> {
        let (a, b) = (
            col(tab, &format!("light_truck_axle1_{s}_force_n")),
            col(tab, &format!("light_truck_axle2_{s}_force_n")),
        );
        a.iter().zip(&b).map(|(x, y)| x + y).collect()
    };
    let t_on = t[0];
    let approach: Vec<usize> = (0..t.len()).filter(|&i| t[i] - t_on < 9.95).collect();
    let last: Vec<usize> = approach
        .iter()
        .copied()
        .filter(|&i| t[i] - t_on > 9.95 - 2.2)
        .collect();
    // the windward side is the one the wind unloads
    let (l, r) = (side(&ramped, "left"), side(&ramped, "right"));
    let s = if l[last[0]] < r[last[0]] {
        "left"
    } else {
        "right"
    };
    // the ramped run's first step carries no wind load yet: the static wheel loads
    let static_load = side(&ramped, s)[0];
    let steady =
        last.iter().map(|&i| side(&ramped, s)[i]).sum::<f64>() / last.len() as f64 - static_load;
    assert!(
        steady < -5000.0,
        "the wind unloads the windward wheels: {steady} N"
    );
    let ratios: Vec<f64> = [&plain, &ramped]
        .iter()
        .map(|tab| {
            let w = side(tab, s);
            let low = approach.iter().map(|&i| w[i]).fold(f64::INFINITY, f64::min);
            (low - static_load) / steady
        })
        .collect();
    assert!(
        ratios[0] > 1.3,
        "a step in the wind overshoots: {}",
        ratios[0]
    );
    assert!(ratios[1] < 1.05, "the ramp's overshoot: {}", ratios[1]);
}

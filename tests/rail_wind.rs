//! Wind in rail runs (docs/rail.md §Wind on the train): the deck wind of road events in a rail
//! event, and the quasi-steady wind on the cars from the deck's record.
//!
//! `cargo test --release --test rail_wind`

mod common;

use wvb::bridge::ModalBasis;
use wvb::field::TrackProfile;
use wvb::linalg::Lu;
use wvb::scenario::track::{rail_wind_length, rail_wind_options, run_rail_wind, RailWindOutcome};
use wvb::scenario::wind::{point_wind, WindSetup};
use wvb::scenario::Scenario;
use wvb::shared::seed::{derive, TRACK, WIND};
use wvb::shared::GRAVITY;
use wvb::solver::rail::{simulate_rail, RailEvent, RailOptions};
use wvb::solver::{ModalExtras, Scratch, Status};
use wvb::vehicle::rail::car::{BODY, BOGIE, N_DOF, ROLL, WHEELSET, Y, Z};
use wvb::vehicle::rail::wind::{placeholder_table, TrainWindConfig};
use wvb::vehicle::rail::{RailCar, RailCarParams, RailInput, SafetyIndices};

const WIND_SCENARIO: &str = "scenarios/rail_girder_wind.toml";

/// The scenario's rail event, options, track (seed 0) and wind setup.
struct Case {
    sc: Scenario,
    basis: ModalBasis,
    ev: RailEvent,
    opts: RailOptions,
    track: TrackProfile,
    wind: WindSetup,
}

fn case(path: &std::path::Path) -> Case {
    let sc = Scenario::load(path).unwrap();
    let basis = sc.modal_basis().unwrap();
    let (ev, _) = sc.rail_event().unwrap();
    let opts = sc.rail_options(&basis, &ev).unwrap();
    let track = sc
        .track_plan(&basis)
        .unwrap()
        .unwrap()
        .generate(derive(0, TRACK, 0));
    let wind = WindSetup::new(&sc, &basis, None).unwrap().unwrap();
    Case {
        sc,
        basis,
        ev,
        opts,
        track,
        wind,
    }
}

impl Case {
    fn run(&self) -> RailWindOutcome {
        let plan = self
            .wind
            .plan(rail_wind_length(
                &self.wind,
                &self.basis,
                &self.ev,
                &self.opts,
            ))
            .unwrap();
        let o = run_rail_wind(
            &self.wind,
            &mut Scratch::default(),
            &self.basis,
            &self.wind.extras(),
            &plan,
            derive(0, WIND, 0),
            &self.ev,
            &self.track,
            &self.opts,
            self.sc.train_winds().unwrap(),
        )
        .unwrap();
        assert_eq!(o.coupled.status, Status::Ok, "{:?}", o.coupled.status);
        o
    }
}

/// The static equilibrium of a car on a perfect rigid track under the body forces `f`:
/// K q = f + the rails' forces (flange springs iterated, as `RailCar` starts a run).
fn static_state(car: &RailCar, v: f64, f: &[f64]) -> Vec<f64> {
    let (k, _) = car.matrices(v);
    let lu = Lu::new(&k).unwrap();
    let rails = [RailInput::default(); 4];
    let mut q = vec![0.0; N_DOF];
    let mut work = vec![0.0; N_DOF];
    for _ in 0..3 {
        let mut rhs = f.to_vec();
        car.add_rail_forces(v, &q, &rails, &mut rhs);
        lu.solve_in_place(&mut rhs, &mut work);
        q = rhs;
    }
    q
}

/// A steady side wind on a car on a rigid straight track: the rails' lateral forces carry the
/// side force, the wheel loads the weight less the lift, and the wheel-load transfer the
/// rolling moment about the rail-level axis plus the weight moved with the displaced centres of
/// mass, Σ b(P_L − P_R) = g Σ m_i y_i − M_x (statics of the whole car; the body's roll about
/// the suspension under its gravity moment is in the y_i), so the car's overturning
/// coefficient is |g Σ m_i y_i − M_x|/(b(W_car − F_z)). Without the geometric stiffness the
/// model balances −M_x alone (checked too, so the test tells the two apart). Exact statics of the linear model: 1e-9
/// relative (round-off of the 23 × 23 solve). Each bogie's D is that value to 1e-3: with no
/// pitching or yawing coefficient the body loads are front-rear symmetric, but the creep forces
/// share the side force between leading and trailing wheelsets by the direction of travel.
#[test]
fn steady_side_wind_on_a_car_is_the_static_closed_form() {
    let p = RailCarParams::metro();
    let cfg: TrainWindConfig = toml::from_str("turbulence = false").unwrap();
    let cw = cfg.car(&p).unwrap();
    let (v, u) = (25.0, 20.0);
    let l = cw.loads(v, 1.0, u, 0.0);
    // the placeholder at ψ = atan(20/25) = 38.66°: hand interpolation of the table
    let psi = (u / v).atan().to_degrees();
    let t = placeholder_table();
    let frac = (psi - 30.0) / 15.0;
    let cs = t.cs[2] + frac * (t.cs[3] - t.cs[2]);
    let qa = 0.5 * 1.225 * (u * u + v * v) * 55.0;
    assert!((l.fy - qa * cs).abs() < 1e-9 * l.fy, "{} {}", l.fy, qa * cs);
    assert!(l.mx_road < 0.0, "rolls towards leeward");
    let mut f = vec![0.0; N_DOF];
    cw.add(&l, &mut f);
    assert_eq!(f[BODY + Y], l.fy);
    assert_eq!(f[BODY + Z], l.fz);
    assert_eq!(f[BODY + ROLL], l.mx_road + p.body.height * l.fy);
    let b = p.wheel_rail.contact_half_distance;
    let mut d_of = [0.0; 2];
    for (gi, geometric) in [false, true].into_iter().enumerate() {
        let mut pg = p.clone();
        pg.geometric_stiffness = geometric;
        let car = RailCar::new(&pg).unwrap();
        let q = static_state(&car, v, &f);
        let rails = [RailInput::default(); 4];
        let w = car.wheel_forces(v, &q, &[0.0; N_DOF], &rails);
        let weight = 4.0 * car.contact.axle_load;
        let sum_h: f64 = w.iter().map(|f| f.lateral[0] + f.lateral[1]).sum();
        let sum_p: f64 = w.iter().map(|f| f.vertical[0] + f.vertical[1]).sum();
        let transfer: f64 = w.iter().map(|f| b * (f.vertical[0] - f.vertical[1])).sum();
        assert!(
            (sum_h + l.fy).abs() < 1e-9 * l.fy,
            "ΣH {sum_h}, F_y {}",
            l.fy
        );
        assert!(
            (sum_p - (weight - l.fz)).abs() < 1e-9 * weight,
            "ΣP {sum_p}"
        );
        // the weight moved with the centres of mass of body, bogies and wheelsets
        let moved = GRAVITY
            * (p.body.mass * q[BODY + Y]
                + p.bogie.mass * (q[BOGIE[0] + Y] + q[BOGIE[1] + Y])
                + p.wheelset.mass * WHEELSET.iter().map(|&k| q[k]).sum::<f64>());
        // statics: Σ b(P_L − P_R) = Σ m g y − M_x with the geometric terms; the linear
        // suspension model alone balances −M_x and misses the moved weight
        let expected = if geometric {
            moved - l.mx_road
        } else {
            -l.mx_road
        };
        assert!(
            (transfer - expected).abs() < 1e-9 * expected.abs(),
            "geometric {geometric}: Σb(P_L − P_R) = {transfer}, expected {expected} (moved weight {moved})"
        );
        let d = expected.abs() / (b * (weight - l.fz));
        let d_car = transfer.abs() / (b * sum_p);
        assert!(
            (d_car - d).abs() < 1e-9 * d,
            "car D = {d_car}, closed form {d}"
        );
        let s = SafetyIndices::new(&w, 0.5 * car.contact.axle_load);
        for (k, dk) in s.overturning.iter().enumerate() {
            assert!(
                (dk - d).abs() < 1e-3 * d,
                "bogie {k}: D = {dk}, closed form {d}"
            );
        }
        // the wind pushes towards +y: the leeward (left) wheels take the load
        assert!(w.iter().all(|f| f.vertical[0] > f.vertical[1]));
        println!(
            "geometric {geometric}: body y {:.2} mm, roll {:.3} mrad; moved weight {:.2} kN·m; D = {d:.4}, bogies {:?}",
            1e3 * q[BODY + Y],
            1e3 * q[BODY + ROLL],
            moved / 1e3,
            s.overturning
        );
        d_of[gi] = d;
    }
    assert!(
        d_of[1] > d_of[0],
        "the moved weight adds to the overturning"
    );
    let d = d_of[1];
    println!(
        "U = {u} m/s, V = {v} m/s: F_y = {:.1} kN, F_z = {:.1} kN, M_x = {:.1} kN·m, D = {d:.4}",
        l.fy / 1e3,
        l.fz / 1e3,
        l.mx_road / 1e3
    );
}

/// The car's wind loads are the quasi-steady loads of the deck's record at the car's centre
/// (`point_wind`, the relative wind with the train speed) at every step, to the bit; their
/// standard deviation is the linearised prediction |∂F_y/∂u| σ_u over the same samples, up to
/// the second-order term of the expansion F − F̄ = F′u + ½F″(u² − σ_u²): with ε = |F″|σ_u/|F′|,
/// σ_F/(|F′|σ_u) = 1 + ½ε·skew + O(ε²) for the samples' skewness; the bound used is
/// ½ε|skew| + ε² (w enters at second order as well, (σ_w/U)² ≈ 0.2 ε²).
#[test]
fn car_wind_follows_the_record_and_its_rms_is_quasi_steady() {
    let c = case(&common::repo(WIND_SCENARIO));
    let o = c.run();
    let h = o.coupled.histories.as_ref().unwrap();
    let road = rail_wind_options(&c.wind, &c.basis, &c.ev, &c.opts);
    let plan = c
        .wind
        .plan(rail_wind_length(&c.wind, &c.basis, &c.ev, &c.opts))
        .unwrap();
    let sample = c
        .wind
        .sample(&plan, derive(0, WIND, 0), road.t_start.unwrap())
        .unwrap();
    let winds = c.sc.train_winds().unwrap();
    let cw = winds[0].as_ref().unwrap();
    let v = c.ev.placements[0].speed;
    let s_w = c.wind.aero.grid.s_w;
    let mean = sample.field.mean;
    let ch = &h.cars[0];
    let (mut us, mut fs) = (Vec::new(), Vec::new());
    let mut checked = 0;
    for (i, &t) in h.t.iter().enumerate() {
        let xc = ch.x_front[i] - cw.centre_behind_front;
        if ch.body_loads[0][i] == 0.0 {
            continue; // not started
        }
        let (u, w) = point_wind(&sample.field, sample.t0, t, xc);
        let l = cw.loads(v, s_w, mean + u, w);
        assert_eq!(ch.body_loads[0][i], l.fy, "step {i}");
        assert_eq!(ch.body_loads[1][i], l.fz, "step {i}");
        assert_eq!(ch.body_loads[2][i], l.roll_about_cg(cw.dofs.cg_height));
        checked += 1;
        us.push(u);
        fs.push(l.fy);
    }
    assert!(checked > 1000, "{checked}");
    let stats = |x: &[f64]| {
        let n = x.len() as f64;
        let m = x.iter().sum::<f64>() / n;
        let var = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n;
        let skew = x.iter().map(|v| (v - m).powi(3)).sum::<f64>() / n / var.powf(1.5);
        (m, var.sqrt(), skew)
    };
    let (_, su, skew) = stats(&us);
    let (_, sf, _) = stats(&fs);
    // F′ and F″ by central differences of the load law at the mean (h = 0.05 m/s: truncation
    // ~ (h/U)² of F″, far below the bound)
    let fy = |du: f64| cw.loads(v, s_w, mean + du, 0.0).fy;
    let hh = 0.05;
    let d1 = (fy(hh) - fy(-hh)) / (2.0 * hh);
    let d2 = (fy(hh) - 2.0 * fy(0.0) + fy(-hh)) / (hh * hh);
    let eps = d2.abs() * su / d1.abs();
    let ratio = sf / (d1.abs() * su);
    let bound = 0.5 * eps * skew.abs() + eps * eps;
    println!(
        "σ_u = {su:.4} m/s (skew {skew:.3}), σ_Fy = {sf:.1} N, |F′|σ_u = {:.1} N: ratio {ratio:.5}, ε = {eps:.4}, bound {bound:.5}",
        d1.abs() * su
    );
    assert!((ratio - 1.0).abs() <= bound, "ratio {ratio}, bound {bound}");
    assert!(su > 0.5, "the record has turbulence: σ_u = {su}");
}

/// Wind on the train is deterministic and independent of the thread count (the record's
/// synthesis may run in parallel; the rail run is one thread).
#[test]
fn wind_on_the_train_is_deterministic_and_thread_independent() {
    let c = case(&common::repo(WIND_SCENARIO));
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| c.run())
    };
    let (a, b, a2) = (run(1), run(2), run(1));
    assert_eq!(a.coupled.histories, b.coupled.histories, "1 vs 2 threads");
    assert_eq!(a.coupled.histories, a2.coupled.histories, "repeated");
    assert_eq!(a.coupled.cars, b.coupled.cars);
    assert_eq!(
        a.wind_only.histories.as_ref().unwrap().dynamic_values,
        b.wind_only.histories.as_ref().unwrap().dynamic_values
    );
}

/// Before any wheelset reaches the deck, the deck of a wind-on rail run is the road path's
/// wind-only run: its modal state bit for bit with the `buffeting` model (no self-excited
/// terms: the same diagonal Newmark step; the road recorder's lane-wise dot product of the
/// response shape with it gives the road's response bits), to round-off with `lu` (the rail
/// step solves the effective matrix by LU, the road step by its inverse: a few ulp per step,
/// accumulated over the ~10⁴ steps of spin-up and approach, 1e-10 of the response's peak).
#[test]
fn the_deck_before_the_train_is_the_road_wind_only_run() {
    let dir = common::tmp_dir("rail_wind_deck");
    for (model, tol) in [("buffeting", 0.0), ("lu", 1e-10)] {
        let path = common::scenario_variant(
            WIND_SCENARIO,
            &dir,
            &format!("{model}.toml"),
            &[("model = \"lu\"", &format!("model = \"{model}\""))],
        );
        let c = case(&path);
        let o = c.run();
        let h = o.coupled.histories.as_ref().unwrap();
        let hw = o.wind_only.histories.as_ref().unwrap();
        assert_eq!(
            h.t.len(),
            hw.time.len(),
            "{model}: the same steps after the hand-over"
        );
        assert_eq!(h.t, hw.time, "{model}: the same grid");
        let before = (0..h.t.len())
            .take_while(|&i| h.cars.iter().all(|ch| !ch.on_deck[i]))
            .count();
        assert!(before > 1000, "{model}: {before} steps before the deck");
        for j in 0..c.basis.responses.len() {
            let peak = hw.dynamic_values[j]
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()));
            let n = c.basis.n_modes();
            let values = &c.basis.responses[j].values;
            for i in 0..before {
                let b = hw.dynamic_values[j][i];
                let a = wvb::solver::kernels::dot(values, &h.q[i * n..(i + 1) * n]);
                assert!(
                    (a - b).abs() <= tol * peak,
                    "{model}, response {j}, step {i}: {a} vs {b}"
                );
                let a = h.responses[j][i];
                assert!(
                    (a - b).abs() <= tol.max(1e-15) * peak,
                    "{model}: {a} vs {b}"
                );
            }
            // and the train's response is there once it is on the deck
            let after = (before..h.t.len())
                .map(|i| (h.responses[j][i] - hw.dynamic_values[j][i]).abs())
                .fold(0.0, f64::max);
            assert!(
                after > 0.1 * peak,
                "{model}: response {j}: {after} vs {peak}"
            );
        }
        // (1 + I) against the wind-only response and the mean wind response are reported
        assert_eq!(o.coupled.peaks_sub.len(), c.basis.responses.len());
        assert!(o.impact_factor_sub(0) > 0.9 && o.impact_factor_sub(0) < 1.5);
        assert!(o.stats[0].rms > 0.0);
    }
}

/// The windless rail run without the geometric stiffness and without spin creep is the run
/// before the wind was wired in, bit for bit: FNV-1a of every history value of
/// `scenarios/rail_girder.toml` (track seed 3), the number main f9ad01d gives (its CLI outputs
/// and this branch's, before the geometric stiffness, were compared byte for byte). So
/// `spin_creep = false` restores the model before spin creep exactly.
#[test]
fn windless_rail_runs_are_unchanged() {
    let sc = Scenario::load(&common::repo("scenarios/rail_girder.toml")).unwrap();
    let basis = sc.modal_basis().unwrap();
    let (mut ev, _) = sc.rail_event().unwrap();
    for car in ev.cars.iter_mut() {
        let mut p = car.params.clone();
        p.geometric_stiffness = false;
        p.spin_creep = false;
        *car = RailCar::new(&p).unwrap();
    }
    let opts = sc.rail_options(&basis, &ev).unwrap();
    let track = sc
        .track_plan(&basis)
        .unwrap()
        .unwrap()
        .generate(derive(3, TRACK, 0));
    let r = simulate_rail(&basis, &ModalExtras::default(), &ev, &track, &opts).unwrap();
    let h = r.histories.unwrap();
    let mut bytes = Vec::new();
    let mut put = |v: &[f64]| v.iter().for_each(|x| bytes.extend(x.to_le_bytes()));
    put(&h.t);
    h.responses.iter().for_each(|v| put(v));
    h.static_responses.iter().for_each(|v| put(v));
    for c in &h.cars {
        c.wheel_loads.iter().for_each(|v| put(v));
        c.wheelset_lateral.iter().for_each(|v| put(v));
        put(&c.body_acc_vertical);
        put(&c.body_acc_lateral);
        put(&c.x_front);
        assert!(c.body_loads.iter().all(|v| v.is_empty()));
    }
    let hash = wvb::shared::fnv1a(&bytes);
    println!("windless rail histories: {hash}");
    assert_eq!(hash, GOLDEN_WINDLESS);
}

const GOLDEN_WINDLESS: &str = "282c12703f05533e";

/// `wvb simulate` with `[[trains]]` in wind: the road events' wind columns and rows, the cars'
/// wind loads; the switches (no wind on the train, the mean wind alone on it); bad keys named.
#[test]
fn simulate_runs_trains_in_wind() {
    let dir = common::tmp_dir("rail_wind_cli");
    let out = dir.join("on");
    common::ok(common::wvb().args([
        "simulate",
        common::repo(WIND_SCENARIO).to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    let h = wvb::output::table::read_parquet(&out.join("histories.parquet")).unwrap();
    for col in [
        "mid1_displacement_wind_m",
        "mid1_moment_wind_nm",
        "metro_c1_wind_fy_n",
        "metro_c4_wind_mx_nm",
        "metro_c2_ws1_p_left_n",
    ] {
        assert!(h.f64s(col).is_ok(), "{col}");
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for k in [
        "impact_factor_sub",
        "impact_factor_tot",
        "wind_mean",
        "wind_rms",
        "wind_peak",
    ] {
        assert!(s["responses"][0][k].as_f64().is_some(), "{k}");
    }
    let d_on = s["cars"][0]["overturning"].as_f64().unwrap();
    // the library's run gives the same numbers
    let c = case(&common::repo(WIND_SCENARIO));
    let o = c.run();
    assert_eq!(
        h.f64s("metro_c1_wind_fy_n").unwrap(),
        &o.coupled.histories.as_ref().unwrap().cars[0].body_loads[0][..]
    );
    assert!((d_on - o.coupled.cars[0].overturning).abs() <= 1e-15 * d_on);
    // no wind on the train: the deck still feels the wind, the cars do not
    let run = |name: &str, edits: &[(&str, &str)]| {
        let p = common::scenario_variant(WIND_SCENARIO, &dir, &format!("{name}.toml"), edits);
        let o = dir.join(name);
        common::ok(common::wvb().args([
            "simulate",
            p.to_str().unwrap(),
            "--out",
            o.to_str().unwrap(),
        ]));
        let h = wvb::output::table::read_parquet(&o.join("histories.parquet")).unwrap();
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(o.join("summary.json")).unwrap())
                .unwrap();
        (h, s)
    };
    let (h_off, s_off) = run(
        "off",
        &[("[trains.wind]", "[trains.wind]\nenabled = false")],
    );
    assert!(h_off.f64s("metro_c1_wind_fy_n").is_err());
    assert!(h_off.f64s("mid1_displacement_wind_m").is_ok());
    assert_eq!(
        h_off.f64s("mid1_displacement_wind_m").unwrap(),
        h.f64s("mid1_displacement_wind_m").unwrap(),
        "the same deck wind"
    );
    let d_off = s_off["cars"][0]["overturning"].as_f64().unwrap();
    assert!(
        d_off < 0.5 * d_on,
        "D {d_off} without, {d_on} with wind on the train"
    );
    // the mean wind alone on the train: constant loads once the car runs
    let (h_mean, _) = run(
        "mean",
        &[("[trains.wind]", "[trains.wind]\nturbulence = false")],
    );
    let fy = h_mean.f64s("metro_c1_wind_fy_n").unwrap();
    let first = fy.iter().position(|v| *v != 0.0).unwrap();
    assert!(fy[first..].iter().all(|v| *v == fy[first]), "mean only");
    let fy_on = h.f64s("metro_c1_wind_fy_n").unwrap();
    assert!(fy_on[first..].iter().any(|v| *v != fy_on[first]));
    // bad keys are named
    for (edit, needle) in [
        (("area_m2 = 55.0", "areaa_m2 = 55.0"), "areaa_m2"),
        (
            ("area_m2 = 55.0", "area_m2 = -1.0"),
            "trains[0].wind.area_m2",
        ),
        (
            (
                "coefficients = \"light-rail-placeholder\"",
                "coefficients = \"tgv\"",
            ),
            "trains[0].wind.coefficients",
        ),
        (("[wind.deck]", "[wind.dekk]"), "dekk"),
    ] {
        let bad = common::scenario_variant(WIND_SCENARIO, &dir, "bad.toml", &[edit]);
        let (_, err) = common::fails(common::wvb().args(["simulate", bad.to_str().unwrap()]));
        assert!(err.contains(needle), "{needle}: {err}");
    }
    // [trains.wind] without the deck's wind record
    let text = std::fs::read_to_string(common::repo(WIND_SCENARIO)).unwrap();
    let cut = text.find("[wind]").unwrap();
    let end = text.find("[[trains]]").unwrap();
    let no_wind = dir.join("no_wind.toml");
    std::fs::write(&no_wind, format!("{}{}", &text[..cut], &text[end..])).unwrap();
    let (_, err) = common::fails(common::wvb().args(["simulate", no_wind.to_str().unwrap()]));
    assert!(
        err.contains("trains[0].wind") && err.contains("[wind.deck]"),
        "{err}"
    );
}

/// A car in a steady wind (the mean alone, `turbulence = false`) on the perfect rigid track of
/// the approach starts in its static state under the wind and stays in it: its wheel loads and
/// lateral forces at every approach step are those of the static solve of
/// `steady_side_wind_on_a_car_is_the_static_closed_form`, to round-off of the Newmark steps from
/// an exact equilibrium (1e-9 of the static wheel load).
#[test]
fn a_car_in_steady_wind_on_the_approach_keeps_its_static_state() {
    let dir = common::tmp_dir("rail_wind_steady");
    let text = std::fs::read_to_string(common::repo(WIND_SCENARIO)).unwrap();
    let cut = text.find("[track]").unwrap();
    let end = text.find("[wind]").unwrap();
    let steady = format!("{}{}", &text[..cut], &text[end..]).replacen(
        "[trains.wind]",
        "[trains.wind]\nturbulence = false",
        1,
    );
    let path = dir.join("steady.toml");
    std::fs::write(&path, steady).unwrap();
    let sc = Scenario::load(&path).unwrap();
    let basis = sc.modal_basis().unwrap();
    let (ev, _) = sc.rail_event().unwrap();
    let opts = sc.rail_options(&basis, &ev).unwrap();
    let wind = WindSetup::new(&sc, &basis, None).unwrap().unwrap();
    let plan = wind
        .plan(rail_wind_length(&wind, &basis, &ev, &opts))
        .unwrap();
    let o = run_rail_wind(
        &wind,
        &mut Scratch::default(),
        &basis,
        &wind.extras(),
        &plan,
        derive(0, WIND, 0),
        &ev,
        &TrackProfile::straight(),
        &opts,
        sc.train_winds().unwrap(),
    )
    .unwrap();
    let h = o.coupled.histories.as_ref().unwrap();
    let ch = &h.cars[0];
    let p = &ev.cars[0].params;
    let cw = sc.train_winds().unwrap()[0].clone().unwrap();
    let l = cw.loads(
        ev.placements[0].speed,
        wind.aero.grid.s_w,
        wind.field.mean_at(wind.field.reference_height_m),
        0.0,
    );
    let mut f = vec![0.0; N_DOF];
    cw.add(&l, &mut f);
    let car = &ev.cars[0];
    let v = ev.placements[0].speed;
    let q = static_state(car, v, &f);
    let w = car.wheel_forces(v, &q, &[0.0; N_DOF], &[RailInput::default(); 4]);
    let p_bar = 0.5 * car.contact.axle_load;
    let mut steps = 0;
    for i in 0..h.t.len() {
        if ch.body_loads[0][i] == 0.0 || ch.on_deck[i] || ch.x_front[i] >= basis.deck.x[0] {
            continue;
        }
        steps += 1;
        for (k, wk) in w.iter().enumerate() {
            for side in 0..2 {
                let e = (ch.wheel_loads[2 * k + side][i] - wk.vertical[side]).abs();
                assert!(
                    e < 1e-9 * p_bar,
                    "step {i}, wheelset {k}, side {side}: {e} N"
                );
            }
            let eh = (ch.wheelset_lateral[k][i] - (wk.lateral[0] + wk.lateral[1])).abs();
            assert!(eh < 1e-9 * p_bar, "step {i}, wheelset {k}: H off by {eh} N");
        }
    }
    assert!(steps > 1000, "{steps} approach steps");
    assert!(p.geometric_stiffness);
}

/// Without histories the wind-only run takes the diagonalised recurrence instead of the Newmark
/// step (as campaign samples do); the hand-over then gives the same deck state to round-off
/// (tests/aero.rs), so the rail run's peaks, (1 + I) and car indices agree with the histories
/// run to 1e-9 relative.
#[test]
fn peaks_without_histories_match_the_histories_run() {
    let c = case(&common::repo(WIND_SCENARIO));
    let with = c.run();
    let mut fast = case(&common::repo(WIND_SCENARIO));
    fast.opts.record_histories = false;
    let without = fast.run();
    assert!(without.coupled.histories.is_none());
    let close = |a: f64, b: f64, what: &str| {
        assert!(
            (a - b).abs() <= 1e-9 * a.abs().max(b.abs()),
            "{what}: {a} vs {b}"
        );
    };
    for j in 0..c.basis.responses.len() {
        close(
            with.coupled.peaks[j].dynamic_peak(),
            without.coupled.peaks[j].dynamic_peak(),
            "dynamic peak",
        );
        close(
            with.impact_factor_sub(j),
            without.impact_factor_sub(j),
            "(1 + I)_sub",
        );
        close(
            with.impact_factor_tot(j),
            without.impact_factor_tot(j),
            "(1 + I)_tot",
        );
        close(with.stats[j].rms, without.stats[j].rms, "wind rms");
    }
    for (a, b) in with.coupled.cars.iter().zip(&without.coupled.cars) {
        close(a.overturning, b.overturning, "D");
        close(a.derailment, b.derailment, "Q/P");
        close(a.body_acc_lateral, b.body_acc_lateral, "a_y");
    }
}

//! Vehicle safety and comfort outputs (docs/vehicles.md): the online ISO 2631-1 weighting
//! against its closed form and the standard's analogue filters, the load-transfer ratio of a
//! 3-D truck in a steady crosswind against statics, lift-off and the overturning flag in the
//! records, the campaign columns, and options off giving the outputs of before.

mod common;

use std::f64::consts::{PI, SQRT_2};

use common::rigid_road::Case;
use common::{assert_same, tmp, wvb};
use wvb::output::table::read_parquet;
use wvb::response::comfort::{OnlineWeighting, Weighting};
use wvb::scenario::Scenario;
use wvb::solver::{simulate, ModalExtras};
use wvb::vehicle::wind::{RelativeWind, VehicleAero};

/// |W| of the digital weighting at f (Hz) for time step dt, from the analogue sections of
/// ISO 2631-1 Annex A written out here: the bilinear transform s = K(z − 1)/(z + 1) maps
/// z = e^{i2πf dt} to s = iK tan(πf dt), so each section sees the analogue frequency
/// ω' = K tan(πf dt), with K = ω_p / tan(ω_p dt/2) for a section prewarped at ω_p and K = 2/dt
/// for the low pass.
fn digital_gain(w: Weighting, f: f64, dt: f64) -> f64 {
    let p = w.parameters();
    let om = |f: f64| 2.0 * PI * f;
    let seen = |k: f64| k * (PI * f * dt).tan();
    let warp = |wp: f64| wp / (wp * dt / 2.0).tan();
    let c = |re: f64, im: f64| rustfft::num_complex::Complex64::new(re, im);
    let (w1, w2, w3, w4) = (om(p.f1), om(p.f2), om(p.f3), om(p.f4));
    let s1 = c(0.0, seen(warp(w1)));
    let hh = s1 * s1 / (s1 * s1 + SQRT_2 * w1 * s1 + w1 * w1);
    let s2 = c(0.0, seen(2.0 / dt));
    let hl = 1.0 / (1.0 + SQRT_2 * s2 / w2 + s2 * s2 / (w2 * w2));
    let s4 = c(0.0, seen(warp(w4)));
    let ht = (1.0 + s4 / w3) / (1.0 + s4 / (p.q4 * w4) + s4 * s4 / (w4 * w4));
    let hs = match p.step {
        Some((f5, q5, f6, q6)) => {
            let (w5, w6) = (om(f5), om(f6));
            let s6 = c(0.0, seen(warp(w6)));
            (1.0 + s6 / (q5 * w5) + s6 * s6 / (w5 * w5))
                / (1.0 + s6 / (q6 * w6) + s6 * s6 / (w6 * w6))
                * (w5 / w6).powi(2)
        }
        None => c(1.0, 0.0),
    };
    (hh * hl * ht * hs).norm()
}

#[test]
fn online_weighting_matches_its_closed_form_and_the_standard() {
    let dt = 0.005;
    // five sines with whole periods in the 50 s after a 10 s start-up (the high pass decays
    // as e^{−ω₁t/√2}: 2e-8 after 10 s)
    let sines = [(0.5, 0.3), (1.2, 0.5), (2.5, 0.2), (5.0, 0.4), (8.0, 0.1)];
    let n = (60.0 / dt) as usize;
    let skip = (10.0 / dt) as usize;
    for w in [Weighting::Wk, Weighting::Wd] {
        let mut f = OnlineWeighting::new(w, dt);
        let mut ms = 0.0;
        for k in 0..n {
            let t = k as f64 * dt;
            let x: f64 = sines
                .iter()
                .map(|(fi, a)| a * (2.0 * PI * fi * t).sin())
                .sum();
            let y = f.step(x);
            if k >= skip {
                ms += y * y;
            }
        }
        ms /= (n - skip) as f64;
        let expect: f64 = sines
            .iter()
            .map(|(fi, a)| (a * digital_gain(w, *fi, dt)).powi(2) / 2.0)
            .sum();
        // exact but for the decayed start-up and round-off
        assert!(
            (ms / expect - 1.0).abs() < 1e-6,
            "{w:?}: mean square {ms} vs {expect}"
        );
        // the digital filter against the standard's analogue weighting at the one-third-octave
        // centres 0.5–16 Hz (the range of vehicle ride). The bilinear transform moves a
        // frequency f by the factor tan(πf dt)/(πf dt) (2.1 % at 16 Hz for dt = 5 ms) away from
        // the prewarped corners; a weighting falling as f⁻ⁿ (n ≤ 2 here) then changes by at most
        // n times that, plus 1e-3 for the low pass mapped without prewarping
        let (mut worst, mut worst8): (f64, f64) = (0.0, 0.0);
        for fc in [
            0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0, 10.0, 12.5, 16.0,
        ] {
            let e = (digital_gain(w, fc, dt) / w.magnitude(fc) - 1.0).abs();
            let x = PI * fc * dt;
            assert!(
                e <= 2.0 * (x.tan() / x - 1.0) + 1e-3,
                "{w:?} at {fc} Hz: {e}"
            );
            worst = worst.max(e);
            if fc <= 8.0 {
                worst8 = worst8.max(e);
            }
        }
        eprintln!(
            "{w:?} at dt = {dt} s: digital vs analogue |W| within {worst8:.2e} up to 8 Hz, {worst:.2e} up to 16 Hz"
        );
    }
}

#[test]
fn load_transfer_in_a_steady_crosswind_equals_statics() {
    let case = Case::new(&common::rigid_road::scenario("bilateral"), 200.0);
    let u = 30.0;
    let (r, loads) = case.crosswind(u, 1.0, (5.0, 65.0));
    let h = r.histories.as_ref().unwrap();
    // statics with the lateral springs at road level and proportional axles: each axle's
    // LTR = 2M_r/(b(W − F_z)), M_r = qAlC_R the road-level rolling moment, F_z the lift
    let aero: &VehicleAero = &loads.placed[0].as_ref().unwrap().aero;
    let l = aero.loads(&RelativeWind::crosswind(20.0, 1.0, 1.0, u, 0.0, 0.0, 0.0));
    let ltr = 2.0 * l.mx_road.abs() / (1.8 * (90e3 - l.fz));
    assert_eq!(h.ltr_labels, vec![(0, 0), (0, 1)]);
    for k in 0..2 {
        let got = *h.axle_ltr[k].last().unwrap();
        eprintln!("axle {}: LTR {got:.9} vs statics {ltr:.9}", k + 1);
        // the linear statics to the decayed ramp transient (as B-2: 1e-6)
        assert!((got - ltr).abs() < 1e-6 * ltr, "axle {k}: {got} vs {ltr}");
    }
    let o = &r.vehicles[0];
    // the maxima hold the ramp's small dynamic overshoot (a 60 s ramp against a roll period
    // below 1 s: 1e-3 is far above it)
    eprintln!(
        "max LTR {:.9}, max friction utilisation {:.9}",
        o.max_ltr, o.max_friction
    );
    assert!(o.max_ltr >= ltr * (1.0 - 1e-6) && o.max_ltr < ltr * (1.0 + 1e-3));
    assert!(
        o.lift_off.is_none() && !o.accidents.any() && o.min_wheel_force > 0.0,
        "{o:?}"
    );
    // friction utilisation: the lateral springs carry the side force, |ΣH|/ΣP = F_y/(W − F_z)
    let mu = l.fy.abs() / (90e3 - l.fz);
    let got = *h.friction_utilisation[0].last().unwrap();
    assert!((got - mu).abs() < 1e-6 * mu, "{got} vs {mu}");
    assert!(o.max_friction >= mu * (1.0 - 1e-6) && o.max_friction < mu * (1.0 + 1e-3));
    // steady: the seat sees no acceleration once the ramp has decayed
    assert!(h.seat_acceleration[0][2].last().unwrap().abs() < 1e-6);
}

#[test]
fn lift_off_sets_the_records_and_the_overturning_flag() {
    let case = Case::new(&common::rigid_road::scenario("unilateral"), 40.0);
    let event = &case.event;
    for toward in [1.0, -1.0] {
        let (r, _) = case.crosswind(46.0, toward, (5.0, 35.0));
        let h = r.histories.as_ref().unwrap();
        let o = &r.vehicles[0];
        let (c, t) = o.lift_off.expect("no lift-off");
        let k = h.time.iter().position(|&x| x == t).unwrap();
        assert_eq!(h.contact_force[c][k], 0.0);
        assert!((0..k).all(|j| h.contact_force.iter().all(|f| f[j] > 0.0)));
        // the wheel is windward: the wind comes from −toward·Y
        assert!(event.models[0].contacts[c].lateral * -toward > 0.0);
        assert!(o.accidents.overturning);
        assert_eq!(o.min_wheel_force, 0.0);
        assert_eq!(o.max_ltr, 1.0);
        eprintln!(
            "wind {toward}: lift-off of contact {c} at {t:.3} s; a_w = {:?} m/s², a_v {:.4}, level {}",
            o.a_w, o.a_v, o.comfort_level
        );
    }
}

/// Options off (no `[vehicle_wind]`, bilateral tyres, no driver): `wvb simulate` writes what it
/// wrote before the vehicle outputs existed (tests/data/options_off_reference, written by the
/// base of the `vehwindb` branch), value for value.
#[test]
fn options_off_simulate_outputs_are_unchanged() {
    let out = tmp("options_off");
    let st = wvb()
        .args([
            "simulate",
            "tests/data/options_off.toml",
            "--seed",
            "3",
            "--out",
        ])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    let reference = common::repo("tests/data/options_off_reference");
    let strip = |mut t: wvb::output::table::Table| {
        t.metadata = Default::default();
        // the wheels' deck and roughness columns came after the reference: every other column
        // must be the reference's, bit for bit
        t.columns
            .retain(|(n, _)| !n.ends_with("_deck_m") && !n.ends_with("_roughness_m"));
        t
    };
    assert_same(
        &strip(read_parquet(&out.join("histories.parquet")).unwrap()),
        &strip(read_parquet(&reference.join("histories.parquet")).unwrap()),
        "histories",
    );
    assert_eq!(
        std::fs::read_to_string(out.join("summary.json")).unwrap(),
        std::fs::read_to_string(reference.join("summary.json")).unwrap()
    );
}

/// A campaign with unilateral tyres (tests/data/campaign_small.toml, 6 samples): the vehicle
/// columns, one value per sample, sane values, identical over 1 and 2 threads, and the accident
/// rates with their Wilson intervals in `wvb summary`.
#[test]
fn campaign_vehicle_columns_and_accident_rates() {
    let text = std::fs::read_to_string(common::repo("tests/data/campaign_small.toml"))
        .unwrap()
        .replace(
            "free_vibration = 0.5",
            "free_vibration = 0.5\ncontact = \"unilateral\"",
        )
        .replace(
            "../../traffic_data/sutong_day.csv",
            common::repo("traffic_data/sutong_day.csv")
                .to_str()
                .unwrap(),
        );
    let dir = tmp("vehicle_campaign");
    std::fs::create_dir_all(&dir).unwrap();
    let sc = dir.join("scenario.toml");
    std::fs::write(&sc, text).unwrap();
    let run = |out: &str, threads: &str| {
        let out = dir.join(out);
        common::ok(
            wvb()
                .arg("run")
                .arg(&sc)
                .args(["--quiet", "--samples", "6", "--threads", threads, "--out"])
                .arg(&out),
        );
        out
    };
    let (a, b) = (run("t1", "1"), run("t2", "2"));
    let ta = common::samples(&a);
    common::assert_same_results(&ta, &common::samples(&b), "vehicle columns: threads 1 vs 2");
    let (id, status) = (ta.u64s("sample_id").unwrap(), ta.strs("status").unwrap());
    let (fmin, ltr) = (
        ta.f64s("min_wheel_force_n").unwrap(),
        ta.f64s("max_ltr").unwrap(),
    );
    let (av, level) = (
        ta.f64s("max_av_mps2").unwrap(),
        ta.u32s("comfort_level").unwrap(),
    );
    let (lift, acc) = (ta.bools("lift_off").unwrap(), ta.strs("accident").unwrap());
    for k in 0..ta.n_rows() {
        // one value per sample on all its rows
        let first = id.iter().position(|&i| i == id[k]).unwrap();
        assert_eq!(fmin[k].to_bits(), fmin[first].to_bits());
        if status[k] != "ok" {
            continue;
        }
        assert!(
            fmin[k] >= 0.0 && (ltr[k] >= 0.0 && ltr[k] <= 1.0),
            "row {k}"
        );
        assert_eq!(
            lift[k],
            fmin[k] == 0.0,
            "row {k}: lift-off iff a zero wheel force"
        );
        assert!(av[k] >= 0.0 && level[k] as usize == wvb::response::comfort::comfort_level(av[k]));
        // no vehicle wind in this windless campaign, no free lateral motion: no accident flag
        assert_eq!(acc[k], "none");
    }
    let text = common::ok(wvb().arg("summary").arg(&a));
    assert!(
        text.contains("Wilson") && text.contains("lift_off"),
        "{text}"
    );
    eprintln!("{text}");
    // `[campaign] seat_offset_m` moves only the comfort outputs: the seat 3 m ahead of the
    // centre of gravity sees the pitch (a_z + 3 m·θ̈), so a_v changes; wheel forces and peaks
    // stay bit for bit
    let base = std::fs::read_to_string(&sc).unwrap();
    let seated = |line: &str| base.replace("[campaign]\n", &format!("[campaign]\n{line}\n"));
    std::fs::write(&sc, seated("seat_offset_m = [3.0, 0.5, 1.0]")).unwrap();
    let tc = common::samples(&run("seat", "2"));
    for c in ["min_wheel_force_n", "max_ltr", "impact_factor"] {
        assert_eq!(
            tc.f64s(c)
                .unwrap()
                .iter()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>(),
            ta.f64s(c)
                .unwrap()
                .iter()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>(),
            "{c} does not depend on the seat"
        );
    }
    let av_seat = tc.f64s("max_av_mps2").unwrap();
    assert!(
        (0..ta.n_rows()).any(|k| status[k] == "ok" && av_seat[k] != av[k]),
        "the seat offset changes a_v"
    );
    std::fs::write(&sc, seated("seat_offset_m = [nan, 0.0, 1.0]")).unwrap();
    let (_, err) = common::fails(
        wvb()
            .arg("run")
            .arg(&sc)
            .args(["--out"])
            .arg(dir.join("bad")),
    );
    assert!(err.contains("campaign.seat_offset_m"), "{err}");
}

/// The recorder's seat comfort (online digital weighting over the vehicle's steps) against the
/// frequency-domain weighting of `wvb comfort` (`comfort::weight`, the analogue W(f) bin by bin)
/// of the recorded seat accelerations: a 3-D truck on a class B road, seat 2 m ahead of, 0.5 m
/// left of and 1 m above the centre of gravity.
#[test]
fn seat_comfort_agrees_with_the_frequency_domain_weighting() {
    let text = std::fs::read_to_string(common::repo("tests/data/options_off.toml"))
        .unwrap()
        .replace("dt = 0.005", "dt = 0.005\ncontact = \"unilateral\"")
        .replace("class = \"B\"", "class = \"B\"\napproach_m = 200.0")
        .replace(
            "track_width = 1.8\n\n[[vehicles]]",
            "track_width = 1.8\nseat_offset_m = [2.0, 0.5, 1.0]\n\n[[vehicles]]",
        );
    let sc = Scenario::parse(&text, "test").unwrap();
    assert!(sc.vehicle_outputs());
    let basis = sc.modal_basis().unwrap();
    let event = sc.event().unwrap();
    assert_eq!(event.models[0].seat, [2.0, 0.5, 1.0]);
    let mut opts = sc.solver_options(&basis, &event.models).unwrap();
    opts.record_histories = true;
    let road = sc.roughness_plan(&basis).unwrap().unwrap().generate(3);
    let r = simulate(
        &basis,
        &ModalExtras::default(),
        &event,
        &road,
        &opts,
        &mut wvb::solver::NoLoads,
    )
    .unwrap();
    let h = r.histories.as_ref().unwrap();
    let dt = opts.dt;
    for v in 0..2 {
        let o = &r.vehicles[v];
        // the vehicle's steps: where its seat history is not exactly 0
        let seat = &h.seat_acceleration[v];
        let on: Vec<usize> = (0..h.time.len())
            .filter(|&k| seat.iter().any(|a| a[k] != 0.0))
            .collect();
        let (k0, k1) = (on[0], on[on.len() - 1]);
        let n = k1 - k0 + 1;
        // the record followed by 60 s of zeros: the periodic DFT weighting is then the linear
        // (causal) filtering of the record, its wrap-around decayed (e^{−ω₁·60/√2})
        let pad = (60.0 / dt) as usize;
        let mut worst: f64 = 0.0;
        for (a, w) in [(0, Weighting::Wd), (1, Weighting::Wd), (2, Weighting::Wk)] {
            let mut x = seat[a][k0..=k1].to_vec();
            x.resize(n + pad, 0.0);
            let y = wvb::response::comfort::weight(&x, dt, w);
            let fd = (y[..n].iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
            if fd == 0.0 {
                // a seat at the centre of gravity (vehicle 1, the default offset) has
                // a_x = −r_z θ̈ − r_y ψ̈ = 0 exactly: both must read 0
                assert_eq!(o.a_w[a], 0.0, "vehicle {v}, axis {a}");
                continue;
            }
            let e = (o.a_w[a] / fd - 1.0).abs();
            worst = worst.max(e);
            eprintln!(
                "vehicle {v}, axis {a}: online a_w {:.6} vs frequency domain {fd:.6} m/s² ({e:.2e}) over {:.1} s",
                o.a_w[a],
                n as f64 * dt
            );
        }
        // the digital filter's gain is within 2.1 % of |W| up to 16 Hz at this dt (the test
        // above); the seat accelerations (body modes 1–3 Hz, wheel hop ~10 Hz) lie below that
        assert!(worst < 0.021, "vehicle {v}: {worst}");
        assert!(o.a_v > 0.0 && o.comfort_level >= 1);
    }
}

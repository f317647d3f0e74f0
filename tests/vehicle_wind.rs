//! Vehicles in crosswind, part A (docs/vehicles.md): signs of the relative wind and the loads
//! (B-3), the 3-D truck's wheel forces in a steady crosswind against hand statics (B-2), the
//! quasi-static accident tool against an independent root finder (B-1), ISO 2631-1 weightings
//! and weighted RMS (B-4), and the bicycle model with seed 000's driver (B.6).

mod common;

use std::f64::consts::PI;

use wvb::response::comfort::{self, Weighting};
use wvb::scenario::vehicle_wind::SteadyVehicleWind;
use wvb::scenario::Scenario;
use wvb::shared::GRAVITY as G;
use wvb::solver::{simulate, ModalExtras};
use wvb::vehicle::accident::AccidentVehicle;
use wvb::vehicle::lateral::{Bicycle, Driver};
use wvb::vehicle::wind::{CoefficientSet, RelativeWind, VehicleAero};

fn t1() -> VehicleAero {
    VehicleAero {
        coefficients: CoefficientSet::T1,
        area: 10.5,
        moment_length: 1.5,
        air_density: 1.225,
        factor: 1.0,
        vertical_slopes: false,
    }
}

// ---------------------------------------------------------------- B-3: signs

#[test]
fn side_force_points_downwind_for_both_travel_and_wind_directions() {
    let (v, u) = (25.0, 15.0);
    for dir in [1.0, -1.0] {
        for s_w in [1.0, -1.0] {
            let rw = RelativeWind::crosswind(v, dir, s_w, u, 0.0, 0.0, 0.0);
            assert!((rw.yaw() - (u / v).atan()).abs() < 1e-15, "ψ = atan(U/V)");
            assert!(
                (rw.speed2() - (u * u + v * v)).abs() < 1e-12,
                "V_r² = U² + V²"
            );
            let l = t1().loads(&rw);
            // vehicle y is dir·Y: the global lateral force dir·F_y has the sign of the wind
            let fy_global = dir * l.fy;
            assert!(
                fy_global * s_w > 0.0,
                "dir {dir}, wind {s_w}: F_Y = {fy_global}"
            );
            // the rolling moment about the road rolls the vehicle towards leeward (the downwind
            // side goes down): in global axes M_X = dir·M_x has the sign opposite to the wind's
            // (a force towards +Y above the road rolls about −X)
            assert!(dir * l.mx_road * s_w < 0.0);
            assert!(l.fz > 0.0, "T1 lift is upward");
        }
    }
}

// ---------------------------------------------------------------- B-1: accident tool

/// An independent root finder: the Illinois variant of regula falsi on a bracket grown by
/// doubling from 1 m/s (the library scans and bisects).
fn illinois(f: impl Fn(f64) -> f64) -> f64 {
    let (mut a, mut b) = (0.0, 1.0);
    while f(b) < 0.0 {
        a = b;
        b *= 2.0;
        assert!(b < 1e4, "no bracket");
    }
    let (mut fa, mut fb) = (f(a), f(b));
    let mut side = 0;
    for _ in 0..200 {
        let c = (a * fb - b * fa) / (fb - fa);
        let fc = f(c);
        if fc.abs() < 1e-12 * (1.0 + fa.abs().max(fb.abs())) || (b - a).abs() < 1e-13 {
            return c;
        }
        if fc * fb > 0.0 {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    0.5 * (a + b)
}

#[test]
fn accident_winds_match_an_independent_root_finder() {
    let truck = AccidentVehicle {
        name: "light".into(),
        aero: t1(),
        weight: 9.0e3 * G,
        track: 2.2,
    };
    let mut worst: f64 = 0.0;
    for beta_deg in [90.0, 60.0, 120.0] {
        let beta = f64::to_radians(beta_deg);
        for kmh in [0.0, 30.0, 60.0, 90.0, 120.0] {
            let v = kmh / 3.6;
            // the B-1 formulas written out here, not through the library
            let over = |u: f64| {
                let (ux, uy) = (v + u * beta.cos(), u * beta.sin());
                let psi = uy.atan2(ux);
                let q = 0.5 * 1.225 * (ux * ux + uy * uy) * 10.5;
                q * (1.5 * 4.0 * psi.sin() + 1.1 * (0.3 + 0.5 * psi.sin().powi(2)))
                    - 9.0e3 * G * 1.1
            };
            let slip = |u: f64| {
                let (ux, uy) = (v + u * beta.cos(), u * beta.sin());
                let psi = uy.atan2(ux);
                let q = 0.5 * 1.225 * (ux * ux + uy * uy) * 10.5;
                q * 3.0 * psi.sin() - 0.5 * (9.0e3 * G - q * (0.3 + 0.5 * psi.sin().powi(2)))
            };
            let (uo, us) = (illinois(over), illinois(slip));
            let lo = truck.overturn_wind(v, beta, 100.0).unwrap();
            let ls = truck.sideslip_wind(v, beta, 0.5, 100.0).unwrap();
            worst = worst.max((lo - uo).abs()).max((ls - us).abs());
            assert!(
                (lo - uo).abs() < 1e-6,
                "β {beta_deg}, V {kmh}: overturn {lo} vs {uo}"
            );
            assert!(
                (ls - us).abs() < 1e-6,
                "β {beta_deg}, V {kmh}: side-slip {ls} vs {us}"
            );
        }
    }
    eprintln!("B-1: largest |U_lib − U_root| = {worst:.2e} m/s");
    // closed form at standstill in a crosswind (ψ = 90°): ½ρU²A(4h + 0.8 b/2) = W b/2
    let u0 = (9.0e3 * G * 1.1 / (0.5 * 1.225 * 10.5 * (6.0 + 0.8 * 1.1))).sqrt();
    assert!((truck.overturn_wind(0.0, PI / 2.0, 100.0).unwrap() - u0).abs() < 1e-8);
}

#[test]
fn accident_command_writes_its_table_and_plot() {
    let dir = common::tmp_dir("accident");
    let sc = dir.join("s.toml");
    std::fs::write(
        &sc,
        format!("{SCENARIO}\nweight_n = 88290.0\ntrack_m = 2.2\n"),
    )
    .unwrap();
    let out = dir.join("out");
    common::ok(
        common::wvb()
            .args(["vehicle", "accident"])
            .arg(&sc)
            .args(["--speeds-kmh", "0,60,120", "--out"])
            .arg(&out),
    );
    let t = wvb::output::table::read_parquet(&out.join("accident.parquet")).unwrap();
    assert_eq!(t.strs("vehicle").unwrap(), &["t1", "t1", "t1"]);
    assert_eq!(t.f64s("speed_kmh").unwrap(), &[0.0, 60.0, 120.0]);
    let o = t.f64s("overturn_wind_mps").unwrap();
    // the accident wind falls with the vehicle speed (seed 001)
    assert!(o[0] > o[1] && o[1] > o[2], "{o:?}");
    assert!(t
        .f64s("sideslip_wind_mps")
        .unwrap()
        .iter()
        .all(|v| v.is_finite()));
    assert!(out.join("accident.png").exists() && out.join("accident.svg").exists());
    // without weight the tool names the missing key; unknown keys are refused by name
    std::fs::write(&sc, SCENARIO).unwrap();
    let (_, e) = common::fails(common::wvb().args(["vehicle", "accident"]).arg(&sc));
    assert!(e.contains("vehicle_wind.classes.t1.weight_n"), "{e}");
    std::fs::write(&sc, format!("{SCENARIO}\nwieght_n = 1.0\n")).unwrap();
    let (_, e) = common::fails(common::wvb().args(["vehicle", "accident"]).arg(&sc));
    assert!(e.contains("wieght_n"), "{e}");
}

// ---------------------------------------------------------------- B-2: 3-D truck statics

/// A single-span girder; the truck in lane 1 starts 6 km before the deck and stays on the
/// (rigid, smooth) approach road for the whole run, so the road under it does not move.
const SCENARIO: &str = r#"
name = "vehicle_wind_rigid_road"
[bridge]
lanes = [-1.75, 1.75]
[bridge.girder]
spans = [30.0]
elements_per_span = 10
[bridge.girder.section]
e = 3.45e10
a = 6.0
iy = 3.2
iz = 60.0
j = 8.0
mass_per_length = 16000.0
mass_inertia_per_length = 250000.0
[bridge.modes]
n_modes = 2
[bridge.damping]
type = "constant"
ratio = 0.02
[solver]
dt = 0.005
approach = 6000.0
[[vehicles]]
name = "truck"
lane = 1
speed = 20.0
entry_time = 300.0
[vehicles.model]
kind = "truck3d"
axle_weights = [60e3, 120e3]
axle_spacings = [5.0]
track_width = 1.8
[vehicle_wind]
[vehicle_wind.classes.t1]
coefficients = "T1"
vehicles = ["truck"]
"#;

/// Hand statics of the 3-D truck (docs/vehicles.md): a rigid body on per-wheel series springs
/// k_a (upper spring in series with the tyre, both scaled from Table 3 as the library does),
/// wheel sets that carry no moment, lateral springs at `lateral_spring_height`. With the body
/// loads F_z (at the CG), F_y, the roll moment M about the CG and no pitch moment:
///   Σ ΔP = −F_z,  Σ arm_a ΔP_a = 0,  Σ s·(b/2)·ΔP = h_s F_y − M  (h_s = h_cg − h_lat),
/// and ΔP_{a,s} = −k_a (Δz + arm_a Δθ + s (b/2) Δφ).
fn hand_statics(weights: &[f64], x: &[f64], track: f64, fz: f64, fy: f64, m_cg: f64) -> Vec<f64> {
    let s = wvb::vehicle::library::TruckSuspension::default();
    let n = weights.len();
    let wheel: Vec<f64> = weights.iter().map(|w| w / 2.0).collect();
    let mw: Vec<f64> = wheel
        .iter()
        .map(|w| s.wheel_mass * w / s.reference_wheel_load)
        .collect();
    let sprung: Vec<f64> = (0..n).map(|a| wheel[a] - mw[a] * G).collect();
    let ref_sprung = s.reference_wheel_load - s.wheel_mass * G;
    let cg = (0..n).map(|a| sprung[a] * x[a]).sum::<f64>() / sprung.iter().sum::<f64>();
    let k: Vec<f64> = (0..n)
        .map(|a| {
            let (ku, kt) = (
                sprung[a] / ref_sprung * s.upper_kz,
                wheel[a] / s.reference_wheel_load * s.tyre_kz,
            );
            ku * kt / (ku + kt)
        })
        .collect();
    let arm: Vec<f64> = x.iter().map(|xa| cg - xa).collect();
    let half = track / 2.0;
    let hs = s.cg_height - s.lateral_spring_height;
    // symmetric part: −2Σk(Δz + arm Δθ) = −F_z, −2Σ k arm (Δz + arm Δθ) = 0
    let (s0, s1, s2) = (
        2.0 * k.iter().sum::<f64>(),
        2.0 * (0..n).map(|a| k[a] * arm[a]).sum::<f64>(),
        2.0 * (0..n).map(|a| k[a] * arm[a] * arm[a]).sum::<f64>(),
    );
    let det = s0 * s2 - s1 * s1;
    let dz = fz * s2 / det;
    let dth = -fz * s1 / det;
    // antisymmetric part: Σ s half (−k s half Δφ) = hs F_y − M
    let dphi = -(hs * fy - m_cg) / (2.0 * half * half * k.iter().sum::<f64>());
    let mut out = Vec::new();
    for a in 0..n {
        for side in [1.0, -1.0] {
            out.push(-k[a] * (dz + arm[a] * dth + side * half * dphi));
        }
    }
    out
}

#[test]
fn truck_wheel_forces_in_a_steady_crosswind_equal_hand_statics() {
    let sc = Scenario::parse(SCENARIO, "test").unwrap();
    let basis = sc.modal_basis().unwrap();
    let event = sc.event().unwrap();
    let mut opts = sc.solver_options(&basis, &event.models).unwrap();
    opts.t_end = Some(200.0);
    opts.record_histories = true;
    let model = &event.models[0];
    let weights = &sc.vehicles[0].model.axle_weights;
    let x: Vec<f64> = vec![0.0, 5.0];
    let h_cg = sc.vehicles[0].model.suspension.cg_height;
    for toward in [1.0, -1.0] {
        let u = 25.0;
        let mut loads = SteadyVehicleWind::for_scenario(&sc, &event, u, toward).unwrap();
        loads.ramp = Some((5.0, 65.0));
        let r = simulate(
            &basis,
            &ModalExtras::default(),
            &event,
            &wvb::field::RoadProfile::smooth(),
            &opts,
            &mut loads,
        )
        .unwrap();
        let h = r.histories.unwrap();
        // the quasi-static loads at the full wind
        let rw = RelativeWind::crosswind(20.0, 1.0, toward, u, 0.0, 0.0, 0.0);
        let l = t1().loads(&rw);
        let hand = hand_statics(weights, &x, 1.8, l.fz, l.fy, l.roll_about_cg(h_cg));
        let scale = hand.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let mut worst: f64 = 0.0;
        for (c, contact) in model.contacts.iter().enumerate() {
            let p = *h.contact_force[c].last().unwrap();
            let dp = p - contact.static_load;
            // hand statics of the linear model: agreement to the coupling tolerance and the
            // decayed ramp transient, 1e-6 of the largest change
            worst = worst.max((dp - hand[c]).abs() / scale);
            assert!(
                (dp - hand[c]).abs() < 1e-6 * scale,
                "wind {toward}, contact {c} (axle {}, y {}): ΔP {dp} vs hand {}",
                contact.axle,
                contact.lateral,
                hand[c]
            );
        }
        eprintln!("B-2 wind {toward}: ΔP hand {hand:?} N; largest error {worst:.2e} of max |ΔP| {scale:.1} N");
        // leeward wheels (the side the wind blows to) gain load
        let lee = if toward > 0.0 { 0 } else { 1 };
        assert!(hand[lee] > 0.0 && hand[1 - lee] < 0.0);
    }
}

// ---------------------------------------------------------------- B-4: ISO 2631-1

/// ISO 2631-1:1997 Table 3 (principal weightings W_k and W_d) and Table 4 (W_c), factors × 1000,
/// at the nominal
/// one-third-octave centres 0.1 … 80 Hz; the standard computes them at the nominal frequencies).
/// Transcribed from a public transcription of the table, which gives W_d(10 Hz) = 212: out of line
/// with its neighbours (253 at 8 Hz, 161 at 12.5 Hz, W_d ∝ 1/f there) and 0.01 off the Annex A
/// filter (0.2017); the standard's entry is 202 (a transcription slip), which is used here.
const TABLE: [(f64, f64, f64, f64); 30] = [
    (0.1, 31.2, 62.4, 62.4),
    (0.125, 48.6, 97.3, 97.2),
    (0.16, 79.0, 158.0, 158.0),
    (0.2, 121.0, 243.0, 243.0),
    (0.25, 182.0, 365.0, 364.0),
    (0.315, 263.0, 530.0, 527.0),
    (0.4, 352.0, 713.0, 708.0),
    (0.5, 418.0, 853.0, 843.0),
    (0.63, 459.0, 944.0, 929.0),
    (0.8, 477.0, 992.0, 972.0),
    (1.0, 482.0, 1011.0, 991.0),
    (1.25, 484.0, 1008.0, 1000.0),
    (1.6, 494.0, 968.0, 1007.0),
    (2.0, 531.0, 890.0, 1012.0),
    (2.5, 631.0, 776.0, 1017.0),
    (3.15, 804.0, 642.0, 1022.0),
    (4.0, 967.0, 512.0, 1024.0),
    (5.0, 1039.0, 409.0, 1013.0),
    (6.3, 1054.0, 323.0, 974.0),
    (8.0, 1036.0, 253.0, 891.0),
    (10.0, 988.0, 202.0, 776.0),
    (12.5, 902.0, 161.0, 647.0),
    (16.0, 768.0, 125.0, 512.0),
    (20.0, 636.0, 100.0, 409.0),
    (25.0, 513.0, 80.0, 325.0),
    (31.5, 405.0, 63.2, 256.0),
    (40.0, 314.0, 49.4, 199.0),
    (50.0, 246.0, 38.8, 156.0),
    (63.0, 186.0, 29.5, 118.0),
    (80.0, 132.0, 21.1, 84.4),
];

#[test]
fn weightings_match_the_standard_table() {
    let mut worst: f64 = 0.0;
    for &(f, wk, wd, wc) in TABLE.iter() {
        for (w, table) in [
            (Weighting::Wk, wk),
            (Weighting::Wd, wd),
            (Weighting::Wc, wc),
        ] {
            let m = w.magnitude(f);
            // ± 1e-3 on the factor (the table is rounded to 3 digits ×1000)
            assert!(
                (m - table / 1000.0).abs() <= 1e-3,
                "{w:?} at {f:.4} Hz: {m:.5} vs table {}",
                table / 1000.0
            );
            worst = worst.max((m - table / 1000.0).abs());
        }
    }
    eprintln!("largest |W| − table: {worst:.2e}");
}

#[test]
fn weighted_rms_of_a_sum_of_sines() {
    // whole periods in a 20 s record at 200 Hz: Σ A_i² |W(f_i)|² / 2
    let (dt, n) = (0.005, 4000);
    let parts = [
        (0.35, 0.5),
        (1.2, 0.8),
        (4.0, 1.5),
        (8.25, 0.4),
        (16.0, 0.3),
    ];
    let x: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 * dt;
            parts
                .iter()
                .map(|&(f, a)| a * (2.0 * PI * f * t + f).sin())
                .sum()
        })
        .collect();
    for w in [Weighting::Wk, Weighting::Wd, Weighting::Wc] {
        let got = comfort::rms(&comfort::weight(&x, dt, w)).powi(2);
        let expect: f64 = parts
            .iter()
            .map(|&(f, a)| (a * w.magnitude(f)).powi(2) / 2.0)
            .sum();
        eprintln!("B-4 sines {w:?}: relative error {:.2e}", got / expect - 1.0);
        assert!(
            (got / expect - 1.0).abs() < 1e-4,
            "{w:?}: {got} vs {expect}"
        );
    }
}

#[test]
fn comfort_levels_follow_annex_c() {
    use comfort::comfort_level as l;
    assert_eq!(
        [l(0.2), l(0.4), l(0.6), l(0.9), l(1.3), l(2.2)],
        [1, 2, 3, 4, 5, 6]
    );
    let a = comfort::assess(&[0.0; 64], &[0.0; 64], &[0.0; 64], 0.01);
    assert_eq!((a.a_v, a.level), (0.0, 1));
}

#[test]
fn comfort_command_reads_a_csv_record() {
    let dir = common::tmp_dir("comfort");
    let f = dir.join("acc.csv");
    let mut s = String::from("t_s,ax,ay,az\n");
    for i in 0..2000 {
        let t = i as f64 * 0.01;
        s += &format!(
            "{t},0,{},{}\n",
            0.3 * (2.0 * PI * 1.0 * t).sin(),
            1.0 * (2.0 * PI * 5.0 * t).sin()
        );
    }
    std::fs::write(&f, s).unwrap();
    let out = common::ok(common::wvb().arg("comfort").arg(&f).arg("--seat"));
    let az = Weighting::Wk.magnitude(5.0) / 2f64.sqrt();
    assert!(out.contains(&format!("{az:.5}")), "{out}");
    assert!(out.contains("comfort level L"), "{out}");
    let (_, e) = common::fails(
        common::wvb()
            .arg("comfort")
            .arg(&f)
            .args(["--columns", "t_s,ax,ay,bz"]),
    );
    assert!(e.contains("no column `bz`"), "{e}");
}

// ---------------------------------------------------------------- B.6: bicycle model

fn bicycle() -> Bicycle {
    Bicycle {
        mass: 5000.0,
        yaw_inertia: 2e4,
        a: 3.0,
        b: 5.0,
        c_front: 1.2e5,
        c_rear: 2.4e5,
        speed: 25.0,
    }
}

#[test]
fn bicycle_steady_state_matches_the_closed_form_and_the_time_response() {
    // docs/vehicles.md (bicycle case): T1 at V = 25 m/s, U = 15 m/s crosswind; M_z = −0.5 F_S
    let rw = RelativeWind::crosswind(25.0, 1.0, 1.0, 15.0, 0.0, 0.0, 0.0);
    let fs = t1().loads(&rw).fy;
    assert!((fs - 8437.57).abs() < 0.01, "F_S = {fs}");
    assert!((rw.yaw().to_degrees() - 30.964).abs() < 1e-3);
    let mz = -0.5 * fs;
    let driver = Driver {
        lambda1: 0.2,
        lambda2: 0.7,
        delay: 0.05,
    };
    let b = bicycle();
    let ss = b.steady_state(&driver, fs, mz).unwrap();
    assert!(
        (ss.sideslip.to_degrees() - 0.88127).abs() < 1e-5,
        "β = {}°",
        ss.sideslip.to_degrees()
    );
    assert!(
        (ss.steer.to_degrees() + 1.38485).abs() < 1e-5,
        "δ = {}°",
        ss.steer.to_degrees()
    );
    let st = b.stability(&driver).unwrap();
    assert!(st.stable(), "ε = 0.05 s: {:?}", st.roots);
    // RK4 at 1 ms settles to the steady state (to 1e-5 in m and rad)
    let r = b.simulate(&driver, fs, mz, 1e-3, 120_000).unwrap();
    let x = r.states.last().unwrap();
    let v = b.speed;
    eprintln!(
        "B.6: β {:.6}° δ {:.6}° Y {:.6} m; RK4 errors β {:.1e} ψ {:.1e} Y {:.1e} δ {:.1e}",
        ss.sideslip.to_degrees(),
        ss.steer.to_degrees(),
        ss.offset,
        (x[0] / v - ss.sideslip).abs(),
        (x[2] - ss.heading).abs(),
        (x[3] - ss.offset).abs(),
        (r.steer.last().unwrap() - ss.steer).abs()
    );
    assert!(
        (x[0] / v - ss.sideslip).abs() < 1e-5,
        "β {} vs {}",
        x[0] / v,
        ss.sideslip
    );
    assert!((x[2] - ss.heading).abs() < 1e-5);
    assert!(
        (x[3] - ss.offset).abs() < 1e-5,
        "Y {} vs {}",
        x[3],
        ss.offset
    );
    assert!((r.steer.last().unwrap() - ss.steer).abs() < 1e-5);
    // the decay rate of the response agrees with the rightmost root: the error shrinks by
    // e^{σ Δt} between two times late in the run (the dominant root decays slowest)
    let err = |k: usize| (r.states[k][3] - ss.offset).abs();
    let (k1, k2) = (30_000, 40_000);
    let sigma = (err(k2) / err(k1)).ln() / ((k2 - k1) as f64 * 1e-3);
    eprintln!(
        "roots {:?}; decay fitted {sigma:.4} 1/s",
        &st.roots[..3.min(st.roots.len())]
    );
    assert!(
        (sigma - st.max_real).abs() < 0.05 * st.max_real.abs(),
        "fitted {sigma} vs root {}",
        st.max_real
    );
}

#[test]
fn bicycle_stability_report_agrees_with_the_time_response() {
    let b = bicycle();
    let rw = RelativeWind::crosswind(25.0, 1.0, 1.0, 15.0, 0.0, 0.0, 0.0);
    let fs = t1().loads(&rw).fy;
    // with the gains read in rad the loop loses stability as the reaction time grows
    let unstable = Driver {
        lambda1: 0.2,
        lambda2: 0.7,
        delay: 0.5,
    };
    let st = b.stability(&unstable).unwrap();
    assert!(!st.stable(), "ε = 0.5 s: {:?}", st.roots);
    let r = b.simulate(&unstable, fs, -0.5 * fs, 1e-3, 30_000).unwrap();
    let ss = b.steady_state(&unstable, fs, -0.5 * fs).unwrap();
    let dev = |k: usize| (r.states[k][3] - ss.offset).abs();
    eprintln!(
        "B.6 ε = 0.5 s: rightmost root {:?}; |Y − Y_ss| {:.3e} → {:.3e}",
        st.roots[0],
        dev(10_000),
        dev(30_000)
    );
    assert!(
        dev(30_000) > 10.0 * dev(10_000),
        "the unstable loop grows: {} → {}",
        dev(10_000),
        dev(30_000)
    );
    // the exact characteristic function vanishes at the reported roots
    for s in &st.roots {
        assert!(b.characteristic(&unstable, *s).norm() < 1e-6 * (1.0 + s.norm()).powi(4));
    }
}

#[test]
fn bicycle_stability_boundary_agrees_with_the_time_response() {
    // the reaction time at which the rightmost root crosses 0, by bisection on the report, and
    // the time response 10 % on either side of it: decaying below, growing above
    let b = bicycle();
    let at = |eps: f64| {
        let d = Driver {
            lambda1: 0.2,
            lambda2: 0.7,
            delay: eps,
        };
        (d, b.stability(&d).unwrap().max_real)
    };
    let (mut lo, mut hi) = (0.05, 0.5);
    assert!(at(lo).1 < 0.0 && at(hi).1 > 0.0);
    while hi - lo > 1e-6 {
        let m = 0.5 * (lo + hi);
        if at(m).1 < 0.0 {
            lo = m;
        } else {
            hi = m;
        }
    }
    let eps_c = 0.5 * (lo + hi);
    let envelope = |eps: f64| {
        let (d, sigma) = at(eps);
        let r = b.simulate(&d, 1000.0, 0.0, 1e-3, 60_000).unwrap();
        let ss = b.steady_state(&d, 1000.0, 0.0).unwrap();
        let peak = |k0: usize, k1: usize| {
            (k0..k1)
                .map(|k| (r.states[k][3] - ss.offset).abs())
                .fold(0.0, f64::max)
        };
        (sigma, peak(20_000, 40_000), peak(40_000, 60_000))
    };
    let (s_below, a1, a2) = envelope(0.9 * eps_c);
    assert!(
        s_below < 0.0 && a2 < a1,
        "ε = {:.4} s: σ {s_below}, envelope {a1} → {a2}",
        0.9 * eps_c
    );
    let (s_above, b1, b2) = envelope(1.1 * eps_c);
    assert!(
        s_above > 0.0 && b2 > b1,
        "ε = {:.4} s: σ {s_above}, envelope {b1} → {b2}",
        1.1 * eps_c
    );
    // the envelope ratio over 20 s follows the rightmost root's rate (within 10 % of the rate)
    for (sigma, e1, e2) in [(s_below, a1, a2), (s_above, b1, b2)] {
        let fitted = (e2 / e1).ln() / 20.0;
        assert!(
            (fitted - sigma).abs() < 0.1 * sigma.abs(),
            "fitted {fitted} vs root {sigma}"
        );
    }
    eprintln!("B.6: critical reaction time ε_c = {eps_c:.5} s (λ in rad/m, rad·s/m); σ at 0.9/1.1 ε_c = {s_below:.4}/{s_above:.4} 1/s");
}

#[test]
fn no_vehicle_wind_is_bit_identical_to_no_loads() {
    // B-6: vehicles without a class get nothing, and a scenario without [vehicle_wind]
    // serialises (and so hashes) as before
    let sc = Scenario::parse(SCENARIO, "test").unwrap();
    let basis = sc.modal_basis().unwrap();
    let mut event = sc.event().unwrap();
    event.placements[0].entry_time = 0.0;
    let mut opts = sc.solver_options(&basis, &event.models).unwrap();
    opts.approach = 0.0;
    opts.record_histories = true;
    let road = wvb::field::RoadProfile::smooth();
    let cfg = sc.vehicle_wind.as_ref().unwrap();
    let mut none =
        SteadyVehicleWind::for_event(cfg, &event, &[None], &[Some(1)], &[1.5], 30.0, 1.0).unwrap();
    let a = simulate(
        &basis,
        &ModalExtras::default(),
        &event,
        &road,
        &opts,
        &mut none,
    )
    .unwrap();
    let b = simulate(
        &basis,
        &ModalExtras::default(),
        &event,
        &road,
        &opts,
        &mut wvb::solver::NoLoads,
    )
    .unwrap();
    let (ha, hb) = (a.histories.unwrap(), b.histories.unwrap());
    assert_eq!(ha.contact_force, hb.contact_force);
    assert_eq!(ha.dynamic_values, hb.dynamic_values);
    let plain = SCENARIO.split("[vehicle_wind]").next().unwrap();
    let sc = Scenario::parse(plain, "test").unwrap();
    assert!(sc.vehicle_wind.is_none());
    assert!(!toml::to_string(&sc).unwrap().contains("[vehicle_wind"));
}

#[test]
fn a_table_class_loads_and_interpolates() {
    let text = format!(
        "{}{}",
        SCENARIO.split("[vehicle_wind]").next().unwrap(),
        r#"
[vehicle_wind]
lane_factors = [0.8]
[vehicle_wind.classes.tab]
area_m2 = 9.0
h_ref_m = 2.0
vehicles = ["truck"]
[vehicle_wind.classes.tab.table]
psi_deg = [0.0, 30.0, 90.0]
cs = [0.0, 1.5, 3.0]
cl = [0.3, 0.5, 0.8]
cr = [0.0, 2.0, 4.0]
"#
    );
    let sc = Scenario::parse(&text, "test").unwrap();
    let cfg = sc.vehicle_wind.as_ref().unwrap();
    assert_eq!(cfg.class_of("truck"), Some("tab"));
    let aero = cfg.aero("tab", cfg.lane_factor(1)).unwrap();
    let rw = RelativeWind::at_angle(0.0, 20.0, PI / 2.0); // ψ = 90°
    let l = aero.loads(&rw);
    let q = 0.5 * 1.225 * 400.0 * 9.0 * 0.8;
    assert!((l.fy - q * 3.0).abs() < 1e-9 && (l.mx_road + q * 2.0 * 4.0).abs() < 1e-9);
    // errors name the key
    let bad = text.replace("cr = [0.0, 2.0, 4.0]", "cr = [0.0, 2.0]");
    let e = Scenario::parse(&bad, "test").unwrap_err().to_string();
    assert!(
        e.contains("vehicle_wind.classes.tab.table") && e.contains("`cr`"),
        "{e}"
    );
    let bad = text.replace("vehicles = [\"truck\"]", "vehicles = [\"lorry\"]");
    let e = Scenario::parse(&bad, "test").unwrap_err().to_string();
    assert!(e.contains("lorry"), "{e}");
}

//! Core solver: validation suite, eigen-solver agreement, modal import, scenario errors and the
//! `wvb` binary's single-event interface.

mod common;

use std::path::{Path, PathBuf};

use wvb::bridge::config::{girder, GirderConfig};
use wvb::bridge::eigen::{self, EigenMethod, EigenRequest};
use wvb::bridge::{Damping, Quantity};
use wvb::field::RoadProfile;
use wvb::scenario::Scenario;
use wvb::solver::{simulate, ModalExtras, NoLoads};
use wvb::validate;

fn assert_checks(checks: Vec<validate::Check>) {
    let failed: Vec<String> = checks
        .iter()
        .filter(|c| !c.pass())
        .map(|c| {
            format!(
                "{} / {}: {} vs {} (error {:.3e} > {:.1e})",
                c.case,
                c.quantity,
                c.value,
                c.reference,
                c.error(),
                c.tolerance
            )
        })
        .collect();
    assert!(failed.is_empty(), "failed checks:\n{}", failed.join("\n"));
}

#[test]
fn fe_frequencies_match_closed_forms() {
    assert_checks(validate::ss_beam_frequencies().unwrap());
    assert_checks(validate::continuous_beam().unwrap());
}

#[test]
fn continuous_beam_reference_reduces_to_simple_beam() {
    // the characteristic-determinant solver itself, on one span: (jπ/L)²√(EI/μ)/2π
    let f = validate::continuous_beam_frequencies(&[25.0], 2.87e9 * 2.9, 2303.0, 3);
    for (j, fj) in f.iter().enumerate() {
        let exact = ((j + 1) as f64 * std::f64::consts::PI / 25.0).powi(2)
            * (2.87e9 * 2.9 / 2303.0f64).sqrt()
            / (2.0 * std::f64::consts::PI);
        assert!((fj - exact).abs() < 1e-9 * exact, "{fj} vs {exact}");
    }
}

#[test]
fn cable_structures_match_hand_calculations() {
    assert_checks(validate::cable_structures().unwrap());
}

#[test]
fn moving_force_daf_table_and_zero_residual() {
    assert_checks(validate::moving_force().unwrap());
}

#[test]
fn yang_yau_sprung_mass_and_convergence() {
    assert_checks(validate::yang_yau().unwrap());
}

#[test]
fn partitioned_coupling_matches_monolithic() {
    assert_checks(validate::coupling_check().unwrap());
}

/// A 3-D 30–40–30 m girder with `elements` per span, solved densely and by Lanczos.
fn dense_and_lanczos(
    elements: usize,
    n_modes: usize,
) -> (wvb::bridge::model::Assembled, eigen::Eigen, eigen::Eigen) {
    let cfg = GirderConfig {
        spans: vec![30.0, 40.0, 30.0],
        elements_per_span: Some(elements),
        element_length: None,
        section: validate::deck_section_3d(),
        planar: false,
    };
    let asm = girder(&cfg).unwrap().assemble().unwrap();
    let req = |method| EigenRequest {
        n_modes,
        f_max_hz: None,
        method,
    };
    let d = eigen::solve(&asm, &req(EigenMethod::Dense)).unwrap();
    let l = eigen::solve(&asm, &req(EigenMethod::Lanczos)).unwrap();
    (asm, d, l)
}

#[test]
fn lanczos_and_dense_agree_on_a_3d_girder() {
    let (asm, d, l) = dense_and_lanczos(12, 25);
    assert_eq!(d.omega2.len(), 25);
    assert_eq!(l.omega2.len(), 25);
    for (a, b) in d.omega2.iter().zip(&l.omega2) {
        assert!((a - b).abs() < 1e-8 * a, "ω² {a} vs {b}");
    }
    // mass-normalised shapes agree up to sign where the frequency is simple
    for k in 0..25 {
        let simple = (k == 0 || (d.omega2[k] - d.omega2[k - 1]).abs() > 1e-6 * d.omega2[k])
            && (k == 24 || (d.omega2[k + 1] - d.omega2[k]).abs() > 1e-6 * d.omega2[k]);
        if !simple {
            continue;
        }
        let dot: f64 = d.vectors[k]
            .iter()
            .zip(&l.vectors[k])
            .map(|(x, y)| x * y)
            .sum::<f64>();
        let n2: f64 = d.vectors[k].iter().map(|x| x * x).sum();
        assert!(
            (dot.abs() / n2 - 1.0).abs() < 1e-6,
            "mode {} shapes differ",
            k + 1
        );
    }
    // a frequency limit keeps exactly the modes below it
    let f_lim = (d.omega2[9].sqrt() + d.omega2[10].sqrt()) / (4.0 * std::f64::consts::PI);
    let lim = eigen::solve(
        &asm,
        &EigenRequest {
            n_modes: 200,
            f_max_hz: Some(f_lim),
            method: EigenMethod::Lanczos,
        },
    )
    .unwrap();
    assert_eq!(lim.omega2.len(), 10);
}

#[test]
fn lanczos_finds_a_few_hundred_modes() {
    let (_, d, l) = dense_and_lanczos(40, 200);
    assert_eq!(l.omega2.len(), 200);
    for (k, (a, b)) in d.omega2.iter().zip(&l.omega2).enumerate() {
        assert!((a - b).abs() < 1e-7 * a, "mode {}: ω² {a} vs {b}", k + 1);
    }
}

#[test]
fn modal_extras_and_external_loads_plug_in() {
    use wvb::linalg::DMat;
    use wvb::solver::{ExternalLoads, Status};
    let sc = Scenario::load(Path::new("scenarios/yang_yau.toml")).unwrap();
    let b = sc.modal_basis().unwrap();
    let ev = sc.event().unwrap();
    let opts = sc.solver_options(&b, &ev.models).unwrap();
    let n = b.n_modes();
    let road = RoadProfile::smooth();
    // zero extra matrices take the coupled (LU) path and must give the diagonal path's answer, to
    // round-off amplified by the coupling iteration (tolerance 1e-9 of the contact load): 1e-8
    let zero = ModalExtras {
        c: Some(DMat::zeros(n, n)),
        k: Some(DMat::zeros(n, n)),
        ..Default::default()
    };
    let a = simulate(&b, &ModalExtras::default(), &ev, &road, &opts, &mut NoLoads).unwrap();
    let z = simulate(&b, &zero, &ev, &road, &opts, &mut NoLoads).unwrap();
    assert!(
        (a.peaks[0].dynamic_peak() - z.peaks[0].dynamic_peak()).abs()
            < 1e-8 * a.peaks[0].dynamic_peak().abs()
    );
    // extra modal damping 2·0.05·ω on the diagonal equals a 5 % damped basis
    let mut c = DMat::zeros(n, n);
    for i in 0..n {
        c[(i, i)] = 2.0 * 0.05 * b.omega[i];
    }
    let mut damped = b.clone();
    damped.zeta = vec![0.05; n];
    let x = simulate(
        &b,
        &ModalExtras {
            c: Some(c),
            ..Default::default()
        },
        &ev,
        &road,
        &opts,
        &mut NoLoads,
    )
    .unwrap();
    let y = simulate(
        &damped,
        &ModalExtras::default(),
        &ev,
        &road,
        &opts,
        &mut NoLoads,
    )
    .unwrap();
    assert!(
        (x.peaks[0].dynamic_peak() - y.peaks[0].dynamic_peak()).abs()
            < 1e-8 * y.peaks[0].dynamic_peak().abs()
    );
    struct Extra(Vec<f64>);
    impl ExternalLoads for Extra {
        fn modal(&mut self, _: f64, _: &[f64], _: &[f64], q: &mut [f64]) {
            for (a, b) in q.iter_mut().zip(&self.0) {
                *a += b;
            }
        }
        fn vehicle(&mut self, _: f64, _: usize, _: f64, _: &mut [f64]) {}
    }
    // a constant modal load on mode 1 (shape value at mid-span) adds its static deflection at rest
    let mut f = vec![0.0; n];
    f[0] = -1e4;
    let r = simulate(
        &b,
        &ModalExtras::default(),
        &wvb::solver::Event::default(),
        &road,
        &wvb::solver::SolverOptions {
            free_vibration: 2.0,
            ..opts.clone()
        },
        &mut Extra(f),
    )
    .unwrap();
    assert_eq!(r.status, Status::Ok);
    let psi = b.responses[0].values[0];
    let static_defl = -1e4 / b.omega[0].powi(2) * psi;
    // undamped step load: the response swings between 0 and twice the static value
    assert!(
        (r.peaks[0].dynamic_max - 2.0 * static_defl).abs() < 1e-3 * static_defl.abs(),
        "{} vs {}",
        r.peaks[0].dynamic_max,
        2.0 * static_defl
    );
}

#[test]
fn unconverged_coupling_is_reported() {
    use wvb::solver::Status;
    let sc = Scenario::load(Path::new("scenarios/yang_yau.toml")).unwrap();
    let b = sc.modal_basis().unwrap();
    let ev = sc.event().unwrap();
    let mut opts = sc.solver_options(&b, &ev.models).unwrap();
    opts.max_iterations = 1;
    let r = simulate(
        &b,
        &ModalExtras::default(),
        &ev,
        &RoadProfile::smooth(),
        &opts,
        &mut NoLoads,
    )
    .unwrap();
    assert!(
        matches!(r.status, Status::NotConverged { .. }),
        "{:?}",
        r.status
    );
}

#[test]
fn convergence_with_number_of_modes() {
    // the Yang–Yau peak deflection changes by < 0.1 % from 10 to 20 modes
    let mut peaks = Vec::new();
    for n in [10, 20] {
        let sc = Scenario::parse(
            &std::fs::read_to_string("scenarios/yang_yau.toml")
                .unwrap()
                .replace("n_modes = 10", &format!("n_modes = {n}")),
            "yy",
        )
        .unwrap();
        let b = sc.modal_basis().unwrap();
        let ev = sc.event().unwrap();
        let opts = sc.solver_options(&b, &ev.models).unwrap();
        let r = simulate(
            &b,
            &ModalExtras::default(),
            &ev,
            &RoadProfile::smooth(),
            &opts,
            &mut NoLoads,
        )
        .unwrap();
        let j = b
            .responses
            .iter()
            .position(|s| s.quantity == Quantity::Displacement)
            .unwrap();
        peaks.push(r.peaks[j].dynamic_peak());
    }
    assert!((peaks[1] - peaks[0]).abs() < 1e-3 * peaks[0], "{peaks:?}");
}

/// A scratch directory that exists.
fn tmp(name: &str) -> PathBuf {
    common::tmp_dir(name)
}

/// Writes a two-station-per-2-m CSV modal basis of `n_modes` sine modes on a 20 m deck
/// (`modes.csv`, `deck.csv`) and the given `responses.csv`.
fn write_csv_basis(dir: &Path, n_modes: usize, responses: &str) {
    let mut modes = String::from("mode,frequency_hz,damping_ratio\n");
    let mut deck = String::from("mode,x,vertical\n");
    for n in 1..=n_modes {
        modes += &format!("{n},{},0.01\n", 2.0 * (n * n) as f64);
        for k in 0..=10 {
            let x = k as f64 * 2.0;
            deck += &format!(
                "{n},{x},{}\n",
                0.005 * (n as f64 * std::f64::consts::PI * x / 20.0).sin()
            );
        }
    }
    std::fs::write(dir.join("modes.csv"), modes).unwrap();
    std::fs::write(dir.join("deck.csv"), deck).unwrap();
    std::fs::write(dir.join("responses.csv"), responses).unwrap();
}

#[test]
fn modal_import_round_trip_reproduces_the_event() {
    let sc = Scenario::load(Path::new("scenarios/girder_trucks.toml")).unwrap();
    let basis = sc.modal_basis().unwrap();
    let dir = tmp("import");
    let file = dir.join("basis.json");
    std::fs::write(
        &file,
        serde_json::to_string(&wvb::bridge::import::to_json(&basis)).unwrap(),
    )
    .unwrap();
    let imported = wvb::bridge::import::load(&file, &Damping::default()).unwrap();
    assert_eq!(imported.n_modes(), basis.n_modes());
    let ev = sc.event().unwrap();
    let opts = sc.solver_options(&basis, &ev.models).unwrap();
    let a = simulate(
        &basis,
        &ModalExtras::default(),
        &ev,
        &RoadProfile::smooth(),
        &opts,
        &mut NoLoads,
    )
    .unwrap();
    let b = simulate(
        &imported,
        &ModalExtras::default(),
        &ev,
        &RoadProfile::smooth(),
        &opts,
        &mut NoLoads,
    )
    .unwrap();
    // slopes are re-estimated by finite differences (O(h²) with 1.5–2 m stations): 0.5 %
    for (pa, pb) in a.peaks.iter().zip(&b.peaks) {
        let (x, y) = (pa.dynamic_peak(), pb.dynamic_peak());
        assert!((x - y).abs() < 5e-3 * x.abs(), "{x} vs {y}");
    }
    // damping ratios travel with the file
    assert!(imported.zeta.iter().all(|z| (z - 0.02).abs() < 1e-12));
}

#[test]
fn modal_import_rejects_bad_files() {
    let sc = Scenario::load(Path::new("scenarios/yang_yau.toml")).unwrap();
    let basis = sc.modal_basis().unwrap();
    let good = wvb::bridge::import::to_json(&basis);
    let dir = tmp("badimport");
    let try_load = |v: &serde_json::Value| {
        let f = dir.join("b.json");
        std::fs::write(&f, v.to_string()).unwrap();
        wvb::bridge::import::load(&f, &Damping::default())
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let mut v = good.clone();
    v["modes"][2]["modal_mass"] = serde_json::json!(2303.0);
    assert!(try_load(&v).contains("mass-normalised"), "{}", try_load(&v));
    let mut v = good.clone();
    v["deck"]["vertical"][0].as_array_mut().unwrap().pop();
    assert!(try_load(&v).contains("expected one per station"));
    let mut v = good.clone();
    v["units"] = serde_json::json!("mm");
    assert!(try_load(&v).contains("SI"));
    // shapes in millimetres fail the deck-mass check
    let mut v = good.clone();
    for row in v["deck"]["vertical"].as_array_mut().unwrap() {
        for x in row.as_array_mut().unwrap() {
            *x = serde_json::json!(x.as_f64().unwrap() * 1000.0);
        }
    }
    v["deck_mass_per_length"] = serde_json::json!(2303.0);
    assert!(
        try_load(&v).contains("not mass-normalised"),
        "{}",
        try_load(&v)
    );
    let mut v = good;
    v["modes"][1]["frequency_hz"] = serde_json::json!(1.0);
    assert!(try_load(&v).contains("increasing"));
}

#[test]
fn modal_import_from_csv_directory() {
    let dir = tmp("csv");
    write_csv_basis(
        &dir,
        2,
        "point,span,x,quantity,mode,value\nA,1,10,moment,1,1e5\nA,1,10,moment,2,0\n",
    );
    let b = wvb::bridge::import::load(&dir, &Damping::default()).unwrap();
    assert_eq!(b.n_modes(), 2);
    let d = b.response("A", Quantity::Displacement).unwrap();
    assert!((d.values[0] + 0.005).abs() < 1e-12 && d.values[1].abs() < 1e-12);
    std::fs::write(dir.join("modes.csv"), "mode,frequency_hz\n1,2.0\n2,abc\n").unwrap();
    let e = wvb::bridge::import::load(&dir, &Damping::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("modes.csv:3") && e.contains("frequency_hz"),
        "{e}"
    );
}

/// Runs `wvb simulate SCENARIO` into a fresh directory; returns it and the parsed summary list.
fn simulate_summary(scenario: &str, name: &str) -> (PathBuf, Vec<serde_json::Value>) {
    let out = tmp(name);
    let st = common::wvb()
        .args(["simulate", scenario, "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (out, s.as_array().unwrap().clone())
}

#[test]
fn simulate_writes_histories_and_summary() {
    let (out, list) = simulate_summary("scenarios/yang_yau.toml", "sim");
    let disp = list
        .iter()
        .find(|o| o["point"] == "midspan" && o["quantity"] == "displacement")
        .unwrap();
    for k in [
        "static_peak",
        "dynamic_peak",
        "impact_factor",
        "t_dynamic_peak_s",
    ] {
        assert!(disp[k].is_f64(), "{k}");
    }
    assert_eq!(disp["unit"], "m");
    // the peak while the mass crosses the 25 m span at 100 km/h (0.9 s)
    let tp = disp["t_dynamic_peak_s"].as_f64().unwrap();
    assert!(tp > 0.3 && tp < 0.9, "{tp}");
    assert!((disp["static_peak"].as_f64().unwrap() - 2.2062e-3).abs() < 2e-3 * 2.2062e-3);
    assert!((disp["dynamic_peak"].as_f64().unwrap() - 2.4075e-3).abs() < 1e-2 * 2.4075e-3);
    let veh = list
        .iter()
        .find(|o| o.get("max_vehicle_acceleration").is_some())
        .unwrap();
    assert!((veh["max_vehicle_acceleration"].as_f64().unwrap() - 0.148).abs() < 0.03 * 0.148);
    let h = wvb::output::table::read_parquet(&out.join("histories.parquet")).unwrap();
    for c in [
        "t_s",
        "midspan_displacement_static_m",
        "midspan_displacement_dynamic_m",
        "midspan_moment_dynamic_nm",
        "sprung_mass_axle1_centre_force_n",
    ] {
        assert!(h.column(c).is_some(), "missing column {c}");
    }
    for k in [
        "wvb_version",
        "wvb_created",
        "wvb_scenario_hash",
        "wvb_roughness_seed",
    ] {
        assert!(h.metadata.contains_key(k), "histories.parquet lacks {k}");
    }
    // Fryba's scenario: DAF 1.7317 at α = 0.617
    let (_, s) = simulate_summary("scenarios/fryba_alpha_0617.toml", "fryba");
    let d = s.iter().find(|o| o["quantity"] == "displacement").unwrap();
    let dst = 56407.5 * 25.0f64.powi(3) / (48.0 * 2.87e9 * 2.9);
    assert!((d["dynamic_peak"].as_f64().unwrap() / dst - 1.7317).abs() < 5e-3 * 1.7317);
}

#[test]
fn modal_command_writes_the_mode_table() {
    let out = tmp("modal");
    let st = common::wvb()
        .args(["modal", "scenarios/girder_trucks.toml", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let t = wvb::output::table::read_parquet(&out.join("modes.parquet")).unwrap();
    assert_eq!(t.n_rows(), 20);
    let dirs = t.strs("direction").unwrap();
    assert_eq!(dirs[0], "vertical");
    assert!(dirs.iter().any(|d| d == "lateral") && dirs.iter().any(|d| d == "torsion"));
}

#[test]
fn validate_command_passes() {
    let st = common::wvb().arg("validate").output().unwrap();
    let text = String::from_utf8_lossy(&st.stdout);
    assert!(st.status.success(), "{text}");
    assert!(text.contains(" 0 failed"));
}

/// Runs `wvb simulate` on a modified copy of the Yang–Yau scenario; returns (success, stderr).
fn simulate_variant(name: &str, from: &str, to: &str) -> (bool, String) {
    let text = std::fs::read_to_string("scenarios/yang_yau.toml").unwrap();
    assert!(text.contains(from), "fixture: `{from}` not in the scenario");
    let dir = tmp(name);
    let f = dir.join(format!("{name}.toml"));
    std::fs::write(&f, text.replacen(from, to, 1)).unwrap();
    let st = common::wvb()
        .arg("simulate")
        .arg(&f)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&st.stderr).to_string();
    assert!(!err.contains("panicked"), "panic: {err}");
    (st.status.success(), err)
}

#[test]
fn bad_scenarios_give_clear_errors() {
    let cases = [
        (
            "unknown_key",
            "planar = true",
            "planar = true\nplanr = true",
            "unknown field `planr`",
        ),
        (
            "negative_mass",
            "mass = 5750.0",
            "mass = -5750.0",
            "vehicles[0].model.mass must be a non-negative number",
        ),
        (
            "zero_span",
            "spans = [25.0]",
            "spans = [0.0]",
            "spans[0] must be a positive length",
        ),
        (
            "dt_too_large",
            "dt = 0.0005",
            "dt = 0.2",
            "the limiting mode is bridge mode 2 at",
        ),
        (
            "late_entry",
            "speed = 27.777777777777778",
            "speed = 27.7\nentry_time = 1e7",
            "time steps of 0.0005 s (limit 2e7)",
        ),
        (
            "no_lanes",
            "[bridge.girder]",
            "[bridge]\nlanes = []\n\n[bridge.girder]",
            "bridge.lanes = [] defines no lane",
        ),
        (
            "nan_surface",
            "[bridge.girder]",
            "[bridge]\ndeck_surface_height_m = nan\n\n[bridge.girder]",
            "bridge.deck_surface_height_m = NaN must be a finite height",
        ),
        ("nan_point", "x = 12.5", "x = nan", "`midspan` has x = NaN"),
        (
            "support_point",
            "x = 12.5",
            "x = 0.0",
            "its displacement is zero under any load",
        ),
        ("missing_point", "x = 12.5", "x = 40.0", "off the deck"),
        (
            "bad_lane",
            "speed = 27.777777777777778",
            "speed = 27.7\nlane = 3",
            "lane = 3",
        ),
    ];
    for (name, from, to, expect) in cases {
        let (ok, err) = simulate_variant(name, from, to);
        assert!(!ok, "{name}: accepted");
        assert!(!err.contains("probe"), "{name}: internal name in {err}");
        assert!(
            err.contains(expect),
            "{name}: error does not say `{expect}`:\n{err}"
        );
        assert!(
            err.contains(&format!("{name}.toml")),
            "{name}: error does not name the file:\n{err}"
        );
    }
}

#[test]
fn time_step_errors_name_the_limiting_mode_and_the_largest_step() {
    let (ok, err) = simulate_variant("dt_message", "dt = 0.0005", "dt = 0.2");
    assert!(!ok);
    // one message: the limiting mode, its frequency and the admissible step, and the fixes
    assert!(
        err.contains("the limiting mode is bridge mode")
            && err.contains("Hz")
            && err.contains("the largest admissible time step is")
            && err.contains("n_modes"),
        "{err}"
    );
}

#[test]
fn implausible_inputs_are_warned_about() {
    // a 5000 t vehicle at 400 m/s in a lane 90 m off the axis of a 25 m deck: legal, but each
    // named with its key and the range
    let text = std::fs::read_to_string("scenarios/yang_yau.toml")
        .unwrap()
        .replace("mass = 5750.0", "mass = 5.0e6")
        .replace("k = 1595e3", "k = 1.3e12")
        .replace("speed = 27.777777777777778", "speed = 400.0\nlane = 1")
        .replace(
            "[bridge.girder]",
            "[bridge]\nlanes = [90.0]\n\n[bridge.girder]",
        )
        .replace("dt = 0.0005", "dt = 0.0005\nresolve_hz = 30.0");
    let dir = tmp("plausible");
    let f = dir.join("plausible.toml");
    std::fs::write(&f, text).unwrap();
    let st = common::wvb()
        .arg("simulate")
        .arg(&f)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&st.stderr).to_string();
    assert!(!err.contains("panicked"), "{err}");
    for needle in [
        "warning: bridge.lanes[0] = 90 m lies beyond ±30 m",
        "warning: vehicles[0].speed = 400 m/s is above 50 m/s",
        "warning: vehicles[0].model weighs 5000 t, above the 600 t",
    ] {
        assert!(err.contains(needle), "`{needle}` missing in:\n{err}");
    }
}

#[test]
fn a_scenario_with_a_byte_order_mark_loads_and_bad_utf8_names_the_line() {
    let dir = tmp("utf8");
    let text = std::fs::read_to_string("scenarios/yang_yau.toml").unwrap();
    let f = dir.join("bom.toml");
    std::fs::write(&f, format!("\u{feff}{text}")).unwrap();
    assert!(Scenario::load(&f).is_ok());
    let mut bytes = text.into_bytes();
    let at = bytes.iter().position(|&b| b == b'\n').unwrap() + 5;
    bytes[at] = 0xE9; // a Latin-1 "é" on line 2
    let g = dir.join("latin1.toml");
    std::fs::write(&g, bytes).unwrap();
    let e = format!("{:#}", Scenario::load(&g).unwrap_err());
    assert!(e.contains("latin1.toml:2:5:") && e.contains("UTF-8"), "{e}");
}

#[test]
fn modal_import_csv_reads_quoted_fields() {
    let dir = tmp("csv_quoted");
    // a point name with a comma, quoted as other programs write it
    write_csv_basis(
        &dir,
        1,
        "point,span,x,quantity,mode,value\n\"A, mid-span\",\"1\",10,moment,1,1e5\n",
    );
    let b = wvb::bridge::import::load(&dir, &Damping::default()).unwrap();
    assert!(b.response("A, mid-span", Quantity::Moment).is_some());
}

/// The coupled benchmark problem of `wvb bench` (benchmarks::coupled_case) against references:
/// the monolithic formulation of the same problem (independent coupling), and the peak static
/// mid-span deflection against the FE static solution of the axle loads at the same positions.
/// Tolerances: the coupling iteration stops at 1e-9 of the largest wheel load, so the two
/// couplings agree to ~1e-9; the 20 modes (about 7 per span) leave out the quasi-static remainder
/// of the higher modes of a point load, which falls like 1/j⁴: Σ_{j≥9} j⁻⁴ / Σ j⁻⁴ ≈ 3e-4, hence
/// 1e-3.
#[test]
fn the_benchmark_problem_matches_its_references() {
    let (basis, event, opts) = wvb::benchmarks::coupled_case().unwrap();
    let run = |coupling| {
        let o = wvb::solver::SolverOptions {
            coupling,
            ..opts.clone()
        };
        simulate(
            &basis,
            &ModalExtras::default(),
            &event,
            &RoadProfile::smooth(),
            &o,
            &mut NoLoads,
        )
        .unwrap()
    };
    let p = run(wvb::solver::Coupling::Partitioned);
    let m = run(wvb::solver::Coupling::Monolithic);
    assert_eq!(p.status, wvb::solver::Status::Ok);
    let j = basis
        .responses
        .iter()
        .position(|r| r.point == "mid2" && r.quantity == Quantity::Displacement)
        .unwrap();
    let (dp, dm) = (p.peaks[j].dynamic_peak(), m.peaks[j].dynamic_peak());
    // the coupling iteration stops at 1e-9 of the largest wheel load
    assert!((dp - dm).abs() < 1e-7 * dm.abs(), "{dp} vs {dm}");
    // the static peak: the largest static mid-span deflection of span 2 (X = 50 m) over the run,
    // from the full FE model: its influence line (by Maxwell's reciprocity, the deflected shape
    // under a unit load at X = 50 m) summed over the axles, at the instants when every axle is
    // on a node (every 0.025 s: 0.5 m at 20 m/s, all vehicles entering on whole seconds)
    let cfg = GirderConfig {
        spans: vec![30.0, 40.0, 30.0],
        elements_per_span: None,
        element_length: Some(0.5),
        section: wvb::validate::bench_section(),
        planar: true,
    };
    let model = girder(&cfg).unwrap();
    let mut f = vec![0.0; model.n_dof()];
    f[6 * 100 + 2] = -1.0; // node 100 at X = 50 m
    let u = model.assemble().unwrap().static_solve(&f).unwrap();
    let influence = |x: f64| -u[6 * (x / 0.5).round() as usize + 2];
    let mut best: f64 = 0.0;
    for step in 0..=2400 {
        let t = 0.025 * step as f64;
        let mut w = 0.0;
        for pl in &event.placements {
            for c in &event.models[pl.model].contacts {
                let x = pl.speed * (t - pl.entry_time) - c.offset;
                if (0.0..=100.0).contains(&x) {
                    w += c.static_load * influence(x);
                }
            }
        }
        best = best.max(w);
    }
    let st = p.peaks[j].static_peak();
    // measured 1.9e-4 (docs/validation.md)
    assert!(
        (st - best).abs() < 1e-3 * best,
        "modal static peak {st} vs FE {best}"
    );
}

#[test]
fn a_closed_pipe_ends_the_output_without_a_panic() {
    // the reader goes away before wvb prints its mode table (as `wvb modal … | head` does once
    // it has its lines): the program ends quietly, as any Unix tool
    let out = tmp("pipe");
    let mut child = common::wvb()
        .args(["modal", "scenarios/girder_trucks.toml", "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("panicked"), "{err}");
}

/// The wheels' `…_deck_m` and `…_roughness_m` histories (seed 004's "additional roughness" and
/// the roughness, Fig. 17 d): a 100 kN moving force at 25 m/s over a 25 m simply supported
/// girder on an ISO class B road. Under the force at mid-span (t = 0.5 s, x = 12.5 m, a deck
/// station) the deck term equals minus the mid-span deflection response (positive down) to 1e-9
/// of its peak (the same modal sum through the element's shape functions and through the
/// response shape); it is 0 off the deck. The roughness column is the road profile at the
/// contact, r(x = V·t, 0), to 1e-12 of its largest value.
#[test]
fn wheel_histories_hold_the_deck_motion_and_the_roughness_under_the_tyre() {
    let text = r#"
name = "deck_under_tyre"
[bridge.girder]
spans = [25.0]
elements_per_span = 40
planar = true
[bridge.girder.section]
e = 2.87e9
a = 1.0
iy = 2.9
mass_per_length = 2303.0
[bridge.modes]
n_modes = 8
[[bridge.response_points]]
name = "midspan"
span = "1"
x = 12.5
[roughness]
class = "B"
[solver]
dt = 0.002
free_vibration = 0.2
[[vehicles]]
name = "force"
speed = 25.0
[vehicles.model]
kind = "moving_force"
axle_weights = [100e3]
"#;
    let sc = Scenario::parse(text, "test").unwrap();
    let basis = sc.modal_basis().unwrap();
    let event = sc.event().unwrap();
    let mut opts = sc.solver_options(&basis, &event.models).unwrap();
    opts.record_histories = true;
    let road = sc.roughness_plan(&basis).unwrap().unwrap().generate(3);
    let r = simulate(
        &basis,
        &ModalExtras::default(),
        &event,
        &road,
        &opts,
        &mut NoLoads,
    )
    .unwrap();
    let h = r.histories.unwrap();
    let (deck, rough) = (&h.contact_deck[0], &h.contact_roughness[0]);
    let mid = &h.dynamic_values[0];
    let peak = mid.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let k = h.time.iter().position(|&t| (t - 0.5).abs() < 1e-9).unwrap();
    assert!(
        (deck[k] + mid[k]).abs() <= 1e-9 * peak,
        "deck {} vs mid-span deflection {}",
        deck[k],
        mid[k]
    );
    assert!(deck[k] < 0.0, "the deck sags under the force: {}", deck[k]);
    let (t_on, t_off) = (0.0, 25.0 / 25.0);
    let rmax = rough.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(rmax > 1e-4, "the class B road is rough: {rmax}");
    for (i, &t) in h.time.iter().enumerate() {
        if t < t_on - 1e-9 || t > t_off + 1e-9 {
            assert_eq!(deck[i], 0.0, "off the deck at t = {t}");
        }
        if rough[i] != 0.0 {
            let want = road.eval(25.0 * t, 0.0).0;
            assert!(
                (rough[i] - want).abs() <= 1e-12 * rmax,
                "t = {t}: {} vs {want}",
                rough[i]
            );
        }
    }
}

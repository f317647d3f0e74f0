//! Deck aerodynamics acceptance (issue 10; docs/wind.md, Reference numbers and
//! Validation): flat-plate derivatives, rational fits, flutter of the Great Belt section,
//! static wind, frequency-domain buffeting against closed forms, the load-grid bias, the
//! quasi-steady trap, the admittance filter and the `[wind]` schema.

// The numerical checks index several arrays in step.
#![allow(clippy::needless_range_loop)]

use std::f64::consts::PI;
use std::path::Path;
use std::process::Command;

use rustfft::num_complex::Complex64;
use wvb::aero::buffeting::{BuffetingProjection, ModalSeries};
use wvb::aero::derivatives::from_transfer;
use wvb::aero::flutter::{self, Pk};
use wvb::aero::quasi_steady::QuasiSteadyLoads;
use wvb::aero::spectral::{coherent_gram, response_rows, spectral_response};
use wvb::aero::thin_airfoil::{flat_plate, theodorsen};
use wvb::aero::{
    Admittance, CoefficientTable, DeckAero, DeckSpec, DragReference, FlutterDerivatives, LoadGrid,
    Model, Rfa, RfaSpec, Section, StaticSolve,
};
use wvb::bridge::modal::{DeckShapes, ModeDirection, ModeInfo, ResponseShape, Symmetry};
use wvb::bridge::{ModalBasis, Quantity};
use wvb::field::synth::Grid;
use wvb::field::{WindConfig, WindField};
use wvb::scenario::Scenario;

const GB: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/scenarios/wind_great_belt.toml"
);

/// A simply supported span of length L with exact sine modes: each mode (f Hz, ζ, [a_w, a_v, a_θ])
/// has w, v, θ = a·sin(πx/L) and exact slopes; response point "C" at mid-span.
fn sine_basis(l: f64, stations: usize, modes: &[(f64, f64, [f64; 3])]) -> ModalBasis {
    let nm = modes.len();
    let x: Vec<f64> = (0..stations)
        .map(|k| l * k as f64 / (stations - 1) as f64)
        .collect();
    let deck = DeckShapes::new(x.clone(), nm, |k, c, n| {
        let (s, d) = ((PI * x[k] / l).sin(), PI / l * (PI * x[k] / l).cos());
        let a = modes[n].2;
        match c {
            0 => a[0] * s,
            1 => a[0] * d,
            2 => a[1] * s,
            3 => a[1] * d,
            _ => a[2] * s,
        }
    });
    ModalBasis {
        omega: modes.iter().map(|m| 2.0 * PI * m.0).collect(),
        zeta: modes.iter().map(|m| m.1).collect(),
        deck,
        responses: vec![ResponseShape {
            point: "C".into(),
            span: "1".into(),
            x: l / 2.0,
            quantity: Quantity::Displacement,
            values: modes.iter().map(|m| -m.2[0]).collect(),
        }],
        modes: modes
            .iter()
            .map(|m| ModeInfo {
                frequency_hz: m.0,
                direction: if m.2[0] != 0.0 {
                    ModeDirection::Vertical
                } else if m.2[1] != 0.0 {
                    ModeDirection::Lateral
                } else {
                    ModeDirection::Torsion
                },
                symmetry: Symmetry::Symmetric,
                fractions: [0.0; 4],
            })
            .collect(),
    }
}

fn section(width: f64, rho: f64, coefficients: CoefficientTable) -> Section {
    Section {
        width,
        depth: 4.0,
        air_density: rho,
        drag_reference: DragReference::B,
        mean_angle: 0.0,
        drag_lift_term: true,
        coefficients,
    }
}

fn spec(model: Model, section: Section, admittance: Admittance) -> DeckSpec {
    DeckSpec {
        model,
        section,
        derivatives: FlutterDerivatives::flat_plate(),
        admittance,
        rfa: RfaSpec::default(),
        static_solve: StaticSolve::Linear,
    }
}

/// The Great Belt section (docs/wind.md, Conventions): m, I, f_h, f_α, ζ, L, B, ρ.
const GB_M: f64 = 22_740.0;
const GB_I: f64 = 2.47e6;
const GB_L: f64 = 1624.0;
const GB_B: f64 = 31.0;
const GB_RHO: f64 = 1.22;

fn gb_basis() -> ModalBasis {
    let ah = (2.0 / (GB_M * GB_L)).sqrt();
    let aa = (2.0 / (GB_I * GB_L)).sqrt();
    sine_basis(
        GB_L,
        161,
        &[
            (0.100, 0.003, [ah, 0.0, 0.0]),
            (0.278, 0.003, [0.0, 0.0, aa]),
        ],
    )
}

fn wvb(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_wvb"))
        .args(args)
        .output()
        .expect("run wvb")
}

// ---------------------------------------------------------------------------------------------
// A-1: flat-plate derivatives

#[test]
fn flat_plate_derivatives_at_k1_and_quasi_steady_limits() {
    // docs/wind.md, Reference numbers (½ρU²B): H1*…H4*, A1*…A4* at K = 1, printed to 4 decimals, so the
    // tolerance is half a unit of the last digit (≤ 2e-4 relative) or 1e-4 relative if larger.
    let table: [(usize, f64); 8] = [
        (0, -3.7569),
        (1, -1.5631),
        (2, -3.9937),
        (3, 0.6239),
        (12, 0.9392),
        (13, -0.3946),
        (14, 1.0475),
        (15, 0.2367),
    ];
    let d = from_transfer(1.0, &flat_plate(1.0));
    for (i, v) in table {
        let tol = (5e-5f64).max(1e-4 * v.abs());
        assert!((d[i] - v).abs() <= tol, "derivative {i}: {} vs {v}", d[i]);
    }
    // the drag and lateral derivatives of a flat plate vanish
    for i in [4, 5, 6, 7, 8, 9, 10, 11, 16, 17] {
        assert_eq!(d[i], 0.0);
    }
    // quasi-steady limits (½ρU²B): K H1* → −2π (−(C_L′ + C_D)), K² H3* → −2π (−C_L′),
    // K² A3* → π/2 (C_M′), K A1* → π/2 (C_M′). At K = 1e-6 Theodorsen's C(k) differs from 1 by
    // about k|ln k| ≈ 7e-6, inside 1e-4.
    let k = 1e-6;
    let d = from_transfer(k, &flat_plate(k));
    for (v, target) in [
        (k * d[0], -2.0 * PI),
        (k * k * d[2], -2.0 * PI),
        (k * k * d[14], PI / 2.0),
        (k * d[12], PI / 2.0),
    ] {
        eprintln!("quasi-steady limit: error {:.2e}", v / target - 1.0);
        assert!((v / target - 1.0).abs() < 1e-4, "{v} vs {target}");
    }
}

/// Independent formulation: Theodorsen's forces on a flat plate about the mid-chord
/// (h down, α nose-up, lift positive up; Fung 1955) for harmonic motion, projected on the
/// ½ρU²B normalisation, equal the closed-form transfer matrix to round-off.
#[test]
fn flat_plate_transfer_equals_theodorsen_forces() {
    let (rho, u, b) = (1.22, 30.0, 15.5); // b = B/2
    let q = 0.5 * rho * u * u;
    for kk in [0.05, 0.3, 1.0, 2.5, 8.0] {
        let w = kk * u / (2.0 * b);
        let c = theodorsen(kk / 2.0);
        let i = Complex64::i();
        // unit heave h = 1 (ḣ = iω, ḧ = −ω²) and unit twist α = 1 (α̇ = iω, α̈ = −ω²)
        let lift_up = |h: Complex64, a: Complex64| {
            let (hd, hdd, ad, add) = (i * w * h, -w * w * h, i * w * a, -w * w * a);
            PI * rho * b * b * (hdd + u * ad - 0.0 * add)
                + 2.0 * PI * rho * u * b * c * (hd + u * a + b * 0.5 * ad)
        };
        let moment = |h: Complex64, a: Complex64| {
            let (hd, _hdd, ad, add) = (i * w * h, -w * w * h, i * w * a, -w * w * a);
            PI * rho * b * b * (-u * b * 0.5 * ad - b * b / 8.0 * add)
                + 2.0 * PI * rho * u * b * b * 0.5 * c * (hd + u * a + b * 0.5 * ad)
        };
        let one = Complex64::new(1.0, 0.0);
        let zero = Complex64::new(0.0, 0.0);
        let big_b = 2.0 * b;
        // Scanlan: L (down) = qB [Q_Lh h/B + Q_Lα α], M = qB² [Q_Mh h/B + Q_Mα α]
        let q_lh = -lift_up(one, zero) / (q * big_b) * big_b;
        let q_la = -lift_up(zero, one) / (q * big_b);
        let q_mh = moment(one, zero) / (q * big_b * big_b) * big_b;
        let q_ma = moment(zero, one) / (q * big_b * big_b);
        let t = flat_plate(kk);
        for (a, e) in [
            (t[0][0], q_lh),
            (t[0][2], q_la),
            (t[2][0], q_mh),
            (t[2][2], q_ma),
        ] {
            assert!(
                (a - e).norm() <= 1e-12 * e.norm().max(1.0),
                "K = {kk}: {a} vs {e}"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// A-2: rational fits

#[test]
fn roger_fit_errors_match_the_reference_table() {
    let q = |k: f64| flat_plate(k);
    let err = |r: &Rfa| {
        [
            r.errors[0][0],
            r.errors[0][2],
            r.errors[2][0],
            r.errors[2][2],
        ]
        .map(|e| 100.0 * e.unwrap())
    };
    // docs/wind.md, Reference numbers, printed to 0.01 % (first row: tolerance half a unit) and to 0.1 % (other
    // rows: tolerance one unit, because the A₂-free Lh error comes out 47.65 % here against the
    // printed 47.7 %; the reference's grid for those rows is not stated, its first row is
    // reproduced to 0.005 %)
    let cases = [
        (RfaSpec::default(), [0.35, 1.83, 0.56, 2.32], 0.005),
        (
            RfaSpec {
                added_mass: false,
                ..RfaSpec::default()
            },
            [47.7, 1.9, 0.9, 15.9],
            0.1,
        ),
        (
            RfaSpec {
                lags: vec![0.3],
                ..RfaSpec::default()
            },
            [1.3, 1.9, 2.1, 2.4],
            0.1,
        ),
    ];
    for (spec, target, tol) in cases {
        let r = Rfa::fit(&spec, q).unwrap();
        let e = err(&r);
        for i in 0..4 {
            assert!(
                (e[i] - target[i]).abs() <= tol + 1e-9,
                "{spec:?}: {e:?} vs {target:?}"
            );
        }
        // no fit of the zero lateral/drag entries
        assert!(r.errors[1][1].is_none() && r.errors[0][1].is_none());
        // warnings above 5 % only (the A₂-free fit of Lh and Mα)
        assert_eq!(r.warnings().len(), if spec.added_mass { 0 } else { 2 });
    }
    // A-2 targets: entry errors ≤ 0.4, 1.9, 0.6, 2.4 %
    let e = err(&Rfa::fit(&RfaSpec::default(), q).unwrap());
    for (v, lim) in e.iter().zip([0.4, 1.9, 0.6, 2.4]) {
        assert!(*v <= lim);
    }
}

// ---------------------------------------------------------------------------------------------
// A-3, A-11: flutter of the Great Belt section

#[test]
fn great_belt_flutter_from_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let o = wvb(&[
        "wind",
        "flutter",
        GB,
        "--out",
        out,
        "--speeds",
        "20,40,60,70,76,78,80",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("flutter.json")).unwrap())
            .unwrap();
    let get = |k: &str| j[k].as_f64().unwrap_or_else(|| panic!("{k}: {}", j[k]));
    // docs/wind.md, Reference numbers: RFA (2 lags + A₂) 76.598 m/s at 0.1948 Hz; p-k 77.242 m/s; ± 0.3 %
    let (uf, ff, upk) = (
        get("flutter_speed_mps"),
        get("flutter_frequency_hz"),
        get("flutter_speed_pk_mps"),
    );
    assert!((uf / 76.60 - 1.0).abs() < 3e-3, "U_F = {uf}");
    assert!((ff / 0.1948 - 1.0).abs() < 3e-3, "f_F = {ff}");
    assert!((upk / 77.24 - 1.0).abs() < 3e-3, "U_F(p-k) = {upk}");
    // tighter, against the reference's printed digits (76.598, 77.242: ± 1e-4 relative)
    assert!((uf / 76.598 - 1.0).abs() < 1e-4 && (upk / 77.242 - 1.0).abs() < 1e-4);
    // divergence √(2 k_α/(ρ B² C_M′)), k_α = I ω_α² (sine shapes cancel). The load points fall
    // between the fixture's stations (4.06 m apart), where θ is interpolated linearly: ∫θ² errs
    // by about (πΔ/L)²/8 = 8e-6, U_div by half of it.
    let ka = GB_I * (2.0 * PI * 0.278f64).powi(2);
    let udiv = (2.0 * ka / (GB_RHO * GB_B * GB_B * PI / 2.0)).sqrt();
    assert!((get("divergence_speed_mps") / udiv - 1.0).abs() < 1e-5);
    assert!((get("rfa_fit_error") - 0.0232).abs() < 1e-4);
    let t = wvb::output::table::read_parquet(&dir.path().join("aeroelastic.parquet")).unwrap();
    for c in [
        "speed_mps",
        "branch",
        "frequency_hz",
        "damping_ratio",
        "method",
    ] {
        assert!(t.column(c).is_some(), "aeroelastic.parquet lacks {c}");
    }
    // 7 speeds × 2 branches × (pk, rfa)
    assert_eq!(t.n_rows(), 28);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("flutter (rational functions): 76.598 m/s"),
        "{text}"
    );
}

/// A-11: p-k on the exact derivatives and the rational state space agree to the fit error
/// (max 2.3 %) on both branches below flutter; the torsion branch damping crosses zero where
/// each method says.
#[test]
fn pk_and_rational_eigenvalues_agree_to_the_fit_error() {
    let basis = gb_basis();
    let grid = LoadGrid::uniform(&basis.deck, 1.0, 10.0).unwrap();
    let sec = section(GB_B, GB_RHO, CoefficientTable::flat_plate());
    let aero = DeckAero::new(spec(Model::Lu, sec, Admittance::None), &basis, grid).unwrap();
    let speeds = [20.0, 40.0, 60.0];
    let r = flutter::analyse(&aero, &speeds).unwrap();
    for i in 0..speeds.len() {
        for b in 0..2 {
            let (p, f) = (r.pk[i][b].unwrap().s, r.rfa[i][b].unwrap().s);
            assert!(
                (p - f).norm() <= 0.025 * p.norm(),
                "U = {}, branch {b}: {p} vs {f}",
                speeds[i]
            );
        }
    }
    // at 0.99 U_F and 1.01 U_F the torsion branch changes sign in both methods
    let (uf, upk) = (r.flutter_rfa.unwrap().0, r.flutter_pk.unwrap().0);
    let pk = Pk::new(&aero);
    let lo = pk
        .continue_to(&pk.structural(1), 0.0, 0.99 * upk, 5.0)
        .unwrap();
    let hi = pk.continue_to(&lo, 0.99 * upk, 1.01 * upk, 5.0).unwrap();
    assert!(lo.s.re < 0.0 && hi.s.re > 0.0);
    let rfa_at = |u: f64| {
        let s = aero.at(u).unwrap();
        flutter::max_oscillatory_real(
            &flutter::eigenvalues(&aero.omega, &aero.zeta, &s.self_excited).unwrap(),
            aero.omega[0],
        )
    };
    assert!(rfa_at(0.99 * uf) < 0.0 && rfa_at(1.01 * uf) > 0.0);
}

// ---------------------------------------------------------------------------------------------
// A-7: static wind

/// A 3-mode span (vertical, lateral, torsion sine modes) under uniform static coefficients:
/// mid-span responses against the single-mode closed forms, with the moment-slope stiffness
/// reduction 1/(1 − (U/U_div)²), U_div = √(2k_α/(ρB²C_M′)); both wind directions.
#[test]
fn static_response_matches_the_single_mode_closed_form() {
    let (l, m, i_m, b, rho): (f64, f64, f64, f64, f64) = (1000.0, 20_000.0, 2.0e6, 30.0, 1.25);
    let (fz, fy, fa) = (0.15, 0.12, 0.4);
    let a_w = (2.0 / (m * l)).sqrt();
    let a_t = (2.0 / (i_m * l)).sqrt();
    let basis = sine_basis(
        l,
        201,
        &[
            (fy, 0.01, [0.0, a_w, 0.0]),
            (fz, 0.01, [a_w, 0.0, 0.0]),
            (fa, 0.01, [0.0, 0.0, a_t]),
        ],
    );
    // C_D = 0.1 + 0.2α, C_L = 0.3 + 4α, C_M = 0.05 + 1.2α (α in rad), tabulated at ±5°
    let a = [-5.0f64, 5.0];
    let lin = |c0: f64, c1: f64| a.map(|d| c0 + c1 * d.to_radians());
    let t =
        CoefficientTable::new(&a, &lin(0.1, 0.2), &lin(0.3, 4.0), &lin(0.05, 1.2), "t").unwrap();
    let k_a = i_m * (2.0 * PI * fa).powi(2);
    let u_div = (2.0 * k_a / (rho * b * b * 1.2)).sqrt();
    for s_w in [1.0, -1.0] {
        // load points on the stations (5 m), where θ is exact; the trapezoidal rule integrates
        // sin² exactly over the span, sin itself to (πΔ/L)²/12 = 2e-5
        let grid = LoadGrid::uniform(&basis.deck, s_w, 5.0).unwrap();
        let aero = DeckAero::new(
            spec(Model::Static, section(b, rho, t.clone()), Admittance::None),
            &basis,
            grid,
        )
        .unwrap();
        assert!((aero.divergence_speed().unwrap().unwrap() / u_div - 1.0).abs() < 1e-9);
        for frac in [0.3, 0.6, 0.9] {
            let u = frac * u_div;
            let st = aero.at(u).unwrap();
            let q = 0.5 * rho * u * u;
            // torsion: (k_α − qB²C_M′) α_mid = (4/π) qB² C_M
            let alpha = 4.0 / PI * q * b * b * 0.05 / k_a / (1.0 - frac * frac);
            // heave (up): k_z z = (4/π) qB C_L + qB C_L′ α_mid (the twist's lift has the sine shape)
            let kz = m * (2.0 * PI * fz).powi(2);
            let z = (4.0 / PI * q * b * 0.3 + q * b * 4.0 * alpha) / kz;
            // downwind: k_y p = (4/π) qB C_D + qB C_D′ α_mid
            let ky = m * (2.0 * PI * fy).powi(2);
            let p = (4.0 / PI * q * b * 0.1 + q * b * 0.2 * alpha) / ky;
            // wvb's axes: v = s_w p, w = z, θ = −s_w α
            let qs = &st.q_static;
            let (v, w, th) = (a_w * qs[0], a_w * qs[1], a_t * qs[2]);
            for (got, want, what) in [(v, s_w * p, "v"), (w, z, "w"), (th, -s_w * alpha, "θ")] {
                eprintln!(
                    "U/U_div = {frac}, s_w = {s_w}, {what}: error {:.2e}",
                    got / want - 1.0
                );
                assert!(
                    (got / want - 1.0).abs() < 1e-3,
                    "U/U_div = {frac}, s_w = {s_w}, {what}: {got} vs {want}"
                );
            }
        }
    }
}

/// The nonlinear static state (Newton on C(α) along the deck) equals the linear one for a linear
/// table, and satisfies Ω² q̄ = Q̄(q̄) for a curved table.
#[test]
fn nonlinear_static_state_solves_the_station_wise_equations() {
    let basis = gb_basis();
    let grid = LoadGrid::uniform(&basis.deck, 1.0, 8.0).unwrap();
    let lin = CoefficientTable::new(
        &[-6.0, 6.0],
        &[0.08, 0.08],
        &[-0.5, 0.3],
        &[-0.05, 0.09],
        "lin",
    )
    .unwrap();
    let curved = CoefficientTable::new(
        &[-6.0, -3.0, 0.0, 3.0, 6.0],
        &[0.10, 0.085, 0.08, 0.085, 0.10],
        &[-0.6, -0.35, -0.1, 0.12, 0.3],
        &[-0.06, -0.02, 0.02, 0.05, 0.07],
        "curved",
    )
    .unwrap();
    for (table, nonlinear_equals_linear) in [(lin, true), (curved, false)] {
        let mk = |solve| {
            let mut s = spec(
                Model::Static,
                section(GB_B, GB_RHO, table.clone()),
                Admittance::None,
            );
            s.static_solve = solve;
            DeckAero::new(s, &basis, grid.clone()).unwrap()
        };
        let (a_lin, a_nl) = (mk(StaticSolve::Linear), mk(StaticSolve::Nonlinear));
        let (s_lin, s_nl) = (a_lin.at(45.0).unwrap(), a_nl.at(45.0).unwrap());
        let w2: Vec<f64> = basis.omega.iter().map(|w| w * w).collect();
        for n in 0..2 {
            let r = w2[n] * s_nl.q_static[n] - s_nl.static_load[n];
            assert!(
                r.abs() <= 1e-10 * s_nl.static_load[n].abs().max(1e-30),
                "residual {r}"
            );
            let d = (s_nl.q_static[n] - s_lin.q_static[n]).abs() / s_lin.q_static[n].abs();
            if nonlinear_equals_linear {
                assert!(d < 1e-10, "linear table: {d}");
            } else {
                assert!(s_nl.static_iterations >= 2);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// A-8, A-10: frequency-domain buffeting and the load grid

/// Joint acceptance of a sine mode under exp(−a|ξ − ξ′|) on [0, 1] (closed form).
fn joint_acceptance(a: f64) -> f64 {
    let d = a * a + PI * PI;
    a / d + 2.0 * PI * PI * (1.0 + (-a).exp()) / (d * d)
}

/// A-10: the discrete projection of the coherence (AR(1) factor) equals the direct double sum
/// to round-off; its bias against the continuous closed form is below 1e-3 when
/// C n Δx/U ≤ 0.1, and in the incoherent limit equals (a_x/2)coth(a_x/2), a_x = C n Δx/U.
#[test]
fn load_grid_bias_against_the_closed_form_joint_acceptance() {
    let l = 1000.0;
    for (a, n_seg) in [
        (0.5, 200),
        (3.0, 200),
        (30.0, 300),
        (300.0, 3000),
        (300.0, 1200),
    ] {
        let x: Vec<f64> = (0..=n_seg).map(|j| l * j as f64 / n_seg as f64).collect();
        let h = l / n_seg as f64;
        let gains: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(j, xj)| if j == 0 || j == n_seg { h / 2.0 } else { h } * (PI * xj / l).sin())
            .collect();
        let mut scratch = Vec::new();
        let mut out = faer::Mat::<f64>::zeros(1, 1);
        let decay = a / l;
        coherent_gram(&x, &gains, 1, decay, &mut scratch, out.as_mut());
        let wvb = out[(0, 0)];
        let mut direct = 0.0;
        for j in 0..x.len() {
            for k in 0..x.len() {
                direct += gains[j] * gains[k] * (-decay * (x[j] - x[k]).abs()).exp();
            }
        }
        assert!(
            (wvb / direct - 1.0).abs() < 1e-10,
            "a = {a}: {wvb} vs {direct}"
        );
        let ratio = wvb / (l * l * joint_acceptance(a));
        let ax = decay * h;
        eprintln!("a = {a}, a_x = {ax}: bias {:.2e}", ratio - 1.0);
        if ax <= 0.1 {
            assert!(
                (ratio - 1.0).abs() < 1e-3,
                "a = {a}, a_x = {ax}: bias {}",
                ratio - 1.0
            );
        }
        if a >= 300.0 {
            let predicted = 0.5 * ax / (0.5 * ax).tanh();
            assert!(
                (ratio / predicted - 1.0).abs() < 1e-4,
                "a_x = {ax}: {ratio} vs {predicted}"
            );
        }
    }
}

/// A-8: `wvb wind buffeting` against a spectral integration written here: the Great Belt span
/// (the scenario's imported sine basis), flat plate, w only (C_D = C_L = C_M = 0), modal forces
/// from the closed-form joint acceptance, H(ω) of the 2-DOF modal system with the exact
/// flat-plate matrix projected by hand (∫ sin² = L/2), the same frequency cells. ± 0.5 %.
#[test]
fn buffeting_matches_an_independent_spectral_integration() {
    let dir = tempfile::tempdir().unwrap();
    for (u, model, admittance) in [
        (20.0, "buffeting", "none"),
        (20.0, "lu", "sears"),
        (49.8, "lu", "sears"),
    ] {
        let text = std::fs::read_to_string(GB)
            .unwrap()
            .replace("mean_speed_mps = 20.0", &format!("mean_speed_mps = {u}"))
            .replace("model = \"lu\"", &format!("model = \"{model}\""))
            .replace(
                "admittance = \"sears\"",
                &format!("admittance = \"{admittance}\""),
            );
        let path = dir.path().join("gb.toml");
        std::fs::write(&path, text).unwrap();
        let mut sc = Scenario::load(&path).unwrap();
        sc.base_dir = Path::new(GB).parent().unwrap().to_path_buf();
        let basis = sc.modal_basis().unwrap();
        let aero = sc.deck_aero(&basis).unwrap().unwrap();
        let wind = sc.wind.as_ref().unwrap().field.clone();
        let state = aero.at(u).unwrap();
        let rows = response_rows(&basis);
        let res = spectral_response(&aero, &state, &wind, &rows).unwrap();
        let idx = |q: &str| rows.iter().position(|r| r.quantity == q).unwrap();
        let (sd_h, sd_a) = (
            res.variance[idx("displacement")].sqrt(),
            res.variance[idx("torsion")].sqrt(),
        );
        // independent: 2 DOF, heave a_h, torsion a_α amplitudes of the mass-normalised sines
        let (ah, aa) = ((2.0 / (GB_M * GB_L)).sqrt(), (2.0 / (GB_I * GB_L)).sqrt());
        let q = 0.5 * GB_RHO * u * u;
        let (b, l) = (GB_B, GB_L);
        let (beta_l, beta_m) = (-q * b * 2.0 * PI / u, q * b * b * (PI / 2.0) / u);
        let c = [-ah * beta_l, -aa * beta_m];
        let (wh, wa) = (2.0 * PI * 0.1, 2.0 * PI * 0.278);
        let z = wind.reference_height_m;
        let sw = wind.spectrum_w_at(z);
        let (f0, f1) = wind.band();
        let g = Grid::new(wind.n_t(), wind.dt_s, f0, f1, 1.0).unwrap();
        let (mut var_h, mut var_a) = (0.0, 0.0);
        for k in g.k_lo..=g.k_hi {
            let f = g.freq(k);
            let (lo, hi) = g.cell(k);
            let p = sw.band_power(lo, hi);
            let w = 2.0 * PI * f;
            let kk = b * w / u;
            let chi2 = if admittance == "sears" {
                wvb::aero::thin_airfoil::sears(kk / 2.0).norm_sqr()
            } else {
                1.0
            };
            let jj = l * l * joint_acceptance(wind.coherence_cw * f * l / u);
            let s = [[c[0] * c[0], c[0] * c[1]], [c[1] * c[0], c[1] * c[1]]]
                .map(|r| r.map(|v| v * jj * chi2 * p));
            let a_mat = if model == "lu" {
                let t = flat_plate(kk);
                [
                    [
                        q * t[0][0] * ah * ah * l / 2.0,
                        q * b * t[0][2] * ah * aa * l / 2.0,
                    ],
                    [
                        q * b * t[2][0] * aa * ah * l / 2.0,
                        q * b * b * t[2][2] * aa * aa * l / 2.0,
                    ],
                ]
            } else {
                [[Complex64::new(0.0, 0.0); 2]; 2]
            };
            let zz = |i: usize, j: usize| {
                let wn = [wh, wa][i];
                let d = if i == j {
                    Complex64::new(wn * wn - w * w, 2.0 * 0.003 * wn * w)
                } else {
                    Complex64::new(0.0, 0.0)
                };
                d - a_mat[i][j]
            };
            // H = Z⁻¹ (2 × 2), response rows r_h = [−a_h, 0], r_α = [0, a_α]: t = Hᵀ r
            let det = zz(0, 0) * zz(1, 1) - zz(0, 1) * zz(1, 0);
            let h = [
                [zz(1, 1) / det, -zz(0, 1) / det],
                [-zz(1, 0) / det, zz(0, 0) / det],
            ];
            for (r, acc) in [([-ah, 0.0], &mut var_h), ([0.0, aa], &mut var_a)] {
                let t = [
                    h[0][0] * r[0] + h[1][0] * r[1],
                    h[0][1] * r[0] + h[1][1] * r[1],
                ];
                let mut v = 0.0;
                for i in 0..2 {
                    for j in 0..2 {
                        v += (t[i].conj() * s[i][j] * t[j]).re;
                    }
                }
                *acc += v;
            }
        }
        let (eh, ea) = (sd_h / var_h.sqrt() - 1.0, sd_a / var_a.sqrt() - 1.0);
        eprintln!("U = {u}, {model}/{admittance}: σ_h {sd_h:.5} m ({eh:+.2e}), σ_α {sd_a:.6} rad ({ea:+.2e})");
        assert!(
            eh.abs() < 5e-3 && ea.abs() < 5e-3,
            "U = {u} {model}: {eh} {ea}"
        );
        // lateral responses vanish for the flat plate, and the mean is zero (C = 0 at α₀ = 0)
        assert_eq!(res.variance[idx("lateral")], 0.0);
        assert_eq!(res.mean[idx("displacement")], 0.0);
    }
}

/// The CLI writes buffeting.json with {point, quantity, mean, rms} and the PSD table whose
/// integral is the variance.
#[test]
fn buffeting_cli_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let o = wvb(&[
        "wind",
        "buffeting",
        GB,
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("buffeting.json")).unwrap())
            .unwrap();
    let list = j.as_array().unwrap();
    let disp = list
        .iter()
        .find(|r| r["point"] == "C" && r["quantity"] == "displacement")
        .unwrap();
    let rms = disp["rms"].as_f64().unwrap();
    assert!(rms > 0.05 && rms < 0.5, "σ_h = {rms}");
    let t = wvb::output::table::read_parquet(&dir.path().join("buffeting_psd.parquet")).unwrap();
    let (
        Some(wvb::output::table::Column::Str(q)),
        Some(wvb::output::table::Column::F64(f)),
        Some(wvb::output::table::Column::F64(p)),
    ) = (
        t.column("quantity"),
        t.column("frequency_hz"),
        t.column("psd"),
    )
    else {
        panic!("columns")
    };
    // Σ psd·(cell width) over the displacement rows = σ²; cells [f_min, f₁ + Δf/2], …,
    // [f_last − Δf/2, Nyquist], f_min = 1/T
    let rows: Vec<(f64, f64)> = q
        .iter()
        .zip(f.iter().zip(p))
        .filter(|(q, _)| *q == "displacement")
        .map(|(_, (f, p))| (*f, *p))
        .collect();
    let df = rows[1].0 - rows[0].0;
    let nyquist = 0.5 / 0.2;
    let var: f64 = rows
        .iter()
        .enumerate()
        .map(|(i, (f, p))| {
            let lo = if i == 0 { 1.0 / 1800.0 } else { f - 0.5 * df };
            let hi = if i + 1 == rows.len() {
                nyquist
            } else {
                f + 0.5 * df
            };
            p * (hi - lo)
        })
        .sum();
    assert!(
        (var.sqrt() / rms - 1.0).abs() < 1e-9,
        "{} vs {rms}",
        var.sqrt()
    );
}

// ---------------------------------------------------------------------------------------------
// A-12: the quasi-steady trap

#[test]
fn unstable_quasi_steady_configuration_is_refused_with_numbers() {
    let basis = gb_basis();
    let grid = LoadGrid::uniform(&basis.deck, 1.0, 10.0).unwrap();
    let sec = section(GB_B, GB_RHO, CoefficientTable::flat_plate());
    let lqs = DeckAero::new(
        spec(Model::Lqs, sec.clone(), Admittance::None),
        &basis,
        grid.clone(),
    )
    .unwrap();
    let lu = DeckAero::new(spec(Model::Lu, sec, Admittance::Sears), &basis, grid).unwrap();
    // at 40 m/s the flat plate's LQS (no α̇ damping) is unstable; the unsteady model is not
    let bad = flutter::stability(&lqs, &lqs.at(40.0).unwrap()).unwrap();
    let msg = bad.problem.expect("LQS at 40 m/s must be unstable");
    assert!(
        msg.contains("U = 40 m/s") && msg.contains("\"lqs\"") && msg.contains("damping ratio"),
        "{msg}"
    );
    assert!(
        msg.contains("becomes unstable at U = 23.6")
            || msg.contains("becomes unstable at U = 23.7"),
        "{msg}"
    );
    let good = flutter::stability(&lu, &lu.at(40.0).unwrap()).unwrap();
    assert!(good.problem.is_none(), "{:?}", good.problem);
    // and the CLI refuses it with the numbers
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(GB)
        .unwrap()
        .replace("mean_speed_mps = 20.0", "mean_speed_mps = 40.0")
        .replace("model = \"lu\"", "model = \"lqs\"")
        .replace("admittance = \"sears\"", "")
        .replace(
            "path = \"wind/",
            &format!("path = \"{}/scenarios/wind/", env!("CARGO_MANIFEST_DIR")),
        );
    let path = dir.path().join("lqs.toml");
    std::fs::write(&path, text).unwrap();
    let o = wvb(&[
        "wind",
        "buffeting",
        path.to_str().unwrap(),
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("aeroelastically unstable") && e.contains("allow_unstable"),
        "{e}"
    );
}

// ---------------------------------------------------------------------------------------------
// time-domain building blocks

/// The FFT admittance filter is exact on a periodic record: a single harmonic of the vertical
/// wind gives modal forces b·Re(χ e^{iωt}) (and Sears' phase, not only its magnitude).
#[test]
fn admittance_filter_is_exact_for_a_periodic_record() {
    let basis = gb_basis();
    let grid = LoadGrid::uniform(&basis.deck, 1.0, 20.0).unwrap();
    let sec = section(GB_B, GB_RHO, CoefficientTable::flat_plate());
    let aero = DeckAero::new(spec(Model::Lu, sec, Admittance::Sears), &basis, grid).unwrap();
    let u = 30.0;
    let st = aero.at(u).unwrap();
    let proj = BuffetingProjection::new(&aero, &st);
    let (n_t, dt) = (600usize, 0.5);
    let kbin = 17;
    let w = 2.0 * PI * kbin as f64 / (n_t as f64 * dt);
    let np = aero.grid.len();
    let mut field = WindField {
        dt,
        n_t,
        z: 60.0,
        mean: u,
        x: aero.grid.x.clone(),
        u: vec![0.0; np * n_t],
        w: vec![0.0; np * n_t],
    };
    for j in 0..np {
        for i in 0..n_t {
            field.w[j * n_t + i] = (w * i as f64 * dt).cos();
        }
    }
    let series: ModalSeries = proj.modal_forces(&field, -10.0).unwrap();
    let chi = wvb::aero::thin_airfoil::sears(0.5 * GB_B * w / u);
    // quasi-steady modal gains: Σ_j w_j Ψ_jᵀ β_w
    let qs = aero.grid.project_load(|_| {
        let b = aero.spec.section.buffeting_gains(u, &st.stations[0]);
        [b[0][1], b[1][1], b[2][1]]
    });
    for i in [0, 3, 250, 599] {
        let e = Complex64::new(0.0, w * i as f64 * dt).exp();
        for n in 0..2 {
            let want = qs[n] * (chi * e).re;
            assert!(
                (series.sample(i)[n] - want).abs() < 1e-10 * qs[n].abs(),
                "i = {i}, n = {n}"
            );
        }
    }
    let mut f = [0.0; 2];
    series.add_at(-10.0 + 0.25, &mut f);
    let want = 0.5 * (series.sample(0)[0] + series.sample(1)[0]);
    assert!((f[0] - want).abs() < 1e-12 * want.abs().max(1.0));
}

/// Model `qs`: in still air at the nonlinear static state the station-wise forces balance
/// Ω² q̄; small motions and gusts give the LQS matrices and the buffeting gains.
#[test]
fn quasi_steady_loads_rest_at_the_static_state_and_linearise_to_lqs() {
    let basis = gb_basis();
    let grid = LoadGrid::uniform(&basis.deck, 1.0, 20.0).unwrap();
    let t = CoefficientTable::new(
        &[-6.0, 6.0],
        &[0.06, 0.10],
        &[-0.5, 0.3],
        &[-0.05, 0.09],
        "t",
    )
    .unwrap();
    let aero = DeckAero::new(
        spec(Model::Qs, section(GB_B, GB_RHO, t), Admittance::None),
        &basis,
        grid,
    )
    .unwrap();
    let u = 35.0;
    let st = aero.at(u).unwrap();
    let np = aero.grid.len();
    let n_t = 4;
    let mk = |uu: f64, ww: f64| WindField {
        dt: 1.0,
        n_t,
        z: 60.0,
        mean: u,
        x: aero.grid.x.clone(),
        u: vec![uu; np * n_t],
        w: vec![ww; np * n_t],
    };
    let force = |field: &WindField, q: &[f64], qd: &[f64]| {
        let l = QuasiSteadyLoads::new(&aero, field, 0.0).unwrap();
        let mut out = vec![0.0; 2];
        l.add_modal(1.5, q, qd, &mut out);
        out
    };
    let still = mk(0.0, 0.0);
    let zero = [0.0; 2];
    let f0 = force(&still, &st.q_static, &zero);
    for n in 0..2 {
        let w2 = basis.omega[n] * basis.omega[n];
        assert!((f0[n] - w2 * st.q_static[n]).abs() <= 1e-9 * f0[n].abs().max(1e-6));
    }
    // linearisation: ∂Q/∂q̇ and ∂Q/∂q are the qs model's linearised matrices; central
    // differences with steps of 1e-5 m (or rad) of the largest section motion of the mode
    let (c, k) = (
        st.self_excited.c.as_ref().unwrap(),
        st.self_excited.k.as_ref().unwrap(),
    );
    let eps = 1.0;
    for m in 0..2 {
        let amp = (0..np)
            .flat_map(|j| (0..3).map(move |c| (j, c)))
            .map(|(j, c)| aero.grid.psi(j, c)[m].abs())
            .fold(0.0, f64::max);
        let scale = 1e-5 / amp;
        let mut qd = [0.0; 2];
        qd[m] = eps * scale;
        let (fp, fm) = (force(&still, &st.q_static, &qd), {
            qd[m] = -eps * scale;
            force(&still, &st.q_static, &qd)
        });
        let mut qp = st.q_static.clone();
        qp[m] += eps * scale;
        let mut qm = st.q_static.clone();
        qm[m] -= eps * scale;
        let (kp, km) = (force(&still, &qp, &zero), force(&still, &qm, &zero));
        for n in 0..2 {
            let dc = (fp[n] - fm[n]) / (2.0 * eps * scale);
            let dk = (kp[n] - km[n]) / (2.0 * eps * scale);
            let cs = c.data.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let ks = k.data.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            assert!(
                (dc - c[(n, m)]).abs() < 1e-5 * cs,
                "C[{n},{m}]: {dc} vs {}",
                c[(n, m)]
            );
            assert!(
                (dk - k[(n, m)]).abs() < 1e-5 * ks,
                "K[{n},{m}]: {dk} vs {}",
                k[(n, m)]
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// the [wind] schema

fn parse(extra: &str) -> anyhow::Result<Scenario> {
    let base = std::fs::read_to_string(GB).unwrap();
    Scenario::parse(&format!("{base}\n{extra}"), "test.toml")
}

#[test]
fn wind_schema_rejects_unknown_keys_and_bad_values_by_name() {
    let base = std::fs::read_to_string(GB).unwrap();
    let with = |from: &str, to: &str| Scenario::parse(&base.replace(from, to), "test.toml");
    let cases: [(&str, &str, &str); 10] = [
        (
            "dt_s = 0.2",
            "dt_s = 0.2\nspeed = 3",
            "unknown field `speed`",
        ),
        (
            "model = \"lu\"",
            "model = \"lu\"\nwidht_m = 3",
            "unknown field `widht_m`",
        ),
        (
            "model = \"lu\"",
            "model = \"vortex\"",
            "unknown variant `vortex`",
        ),
        (
            "width_m = 31.0",
            "width_m = -31.0",
            "`width_m` = -31 must be positive",
        ),
        (
            "dt_s = 0.2",
            "dt_s = 0.2\ndirection = \"north\"",
            "`direction` must be \"+y\" or \"-y\"",
        ),
        (
            "admittance = \"sears\"",
            "admittance = \"holmes\"",
            "`admittance` = \"holmes\" must be",
        ),
        (
            "flutter_derivatives = \"flat-plate\"",
            "flutter_derivatives = { file = \"fd.csv\", abscissa = \"K\" }",
            "explicit `normalisation",
        ),
        (
            "model = \"lu\"",
            "model = \"lqs\"",
            "`admittance` is not part of model \"lqs\"",
        ),
        (
            "dt_s = 0.2",
            "dt_s = 0.2\nspin_up_s = -1.0",
            "`spin_up_s` = -1 must be ≥ 0",
        ),
        (
            "model = \"lu\"",
            "model = \"lu\"\nload_spacing_m = \"fine\"",
            "\"auto\" or a positive spacing",
        ),
    ];
    for (from, to, want) in cases {
        let e = format!("{:#}", with(from, to).unwrap_err());
        assert!(e.contains(want), "{to}: {e}");
    }
    // a scenario with every key round-trips through TOML
    let full = parse("").unwrap();
    let back: Scenario = toml::from_str(&toml::to_string(&full).unwrap()).unwrap();
    assert_eq!(back.wind, full.wind);
    // without [wind] nothing is serialised (windless scenarios hash as before)
    let no_wind = Scenario::parse(&base[..base.find("[wind]").unwrap()], "test.toml").unwrap();
    assert!(!toml::to_string(&no_wind).unwrap().contains("[wind"));
}

/// Every key of the `[wind]` tables in docs/fields.md and docs/wind.md parses.
#[test]
fn documented_wind_keys_parse() {
    let docs = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/wind.md");
    let text = std::fs::read_to_string(docs).unwrap();
    // the full example between the markers
    let start = text
        .find("<!-- example:begin -->")
        .expect("docs/wind.md example marker");
    let end = text.find("<!-- example:end -->").unwrap();
    let block = &text[start..end];
    let toml_text = block
        .split("```toml")
        .nth(1)
        .and_then(|s| s.split("```").next())
        .unwrap();
    let base = std::fs::read_to_string(GB).unwrap();
    let head = &base[..base.find("[wind]").unwrap()];
    let sc = Scenario::parse(&format!("{head}\n{toml_text}"), "docs/wind.md example").unwrap();
    let w = sc.wind.unwrap();
    assert_eq!(w.direction.sign(), -1.0);
    let _ = WindConfig::default();
}

/// docs/fields.md's `[wind]` key table lists exactly the keys the parser takes.
#[test]
fn fields_md_wind_table_matches_the_parser() {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/fields.md")).unwrap();
    let start = text.find("### Configuration (`[wind]` table").unwrap();
    let end = start + text[start..].find("### Seeds").unwrap();
    let mut documented: Vec<String> = Vec::new();
    for line in text[start..end].lines().filter(|l| l.starts_with("| `")) {
        let first = line.split('|').nth(1).unwrap();
        documented.extend(first.split('`').skip(1).step_by(2).map(str::to_string));
    }
    let all = WindConfig {
        z0_m: Some(0.01),
        turbulence_intensity_u: Some(0.1),
        turbulence_intensity_w: Some(0.05),
        f_min_hz: Some(0.01),
        f_max_hz: Some(1.0),
        ..WindConfig::default()
    };
    let toml::Value::Table(t) = toml::Value::try_from(&all).unwrap() else {
        panic!()
    };
    let mut parser: Vec<String> = t.keys().cloned().collect();
    parser.extend(["direction".to_string(), "spin_up_s".to_string()]);
    documented.sort();
    parser.sort();
    assert_eq!(documented, parser);
}

/// Seed-level sanity on the Sutong model at 49.8 m/s (placeholder coefficients, seed 004 Fig. 16
/// text): at C the mean lateral displacement exceeds the mean vertical one, the vertical
/// buffeting exceeds the lateral, and the self-excited forces reduce the vertical buffeting.
#[test]
fn sutong_wind_seed_level_sanity() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/sutong_wind.toml");
    let mut sc = Scenario::load(Path::new(path)).unwrap();
    let basis = sc.modal_basis().unwrap();
    assert_eq!(basis.n_modes(), 70);
    let rows = response_rows(&basis);
    let at = |q: &str| {
        rows.iter()
            .position(|r| r.point == "C" && r.quantity == q)
            .unwrap()
    };
    let run = |sc: &Scenario| {
        let aero = sc.deck_aero(&basis).unwrap().unwrap();
        let w = sc.wind.as_ref().unwrap();
        let st = aero.at(w.deck_speed()).unwrap();
        spectral_response(&aero, &st, &w.field, &rows).unwrap()
    };
    let lu = run(&sc);
    let (mz, my) = (
        lu.mean[at("displacement")].abs(),
        lu.mean[at("lateral")].abs(),
    );
    let (sz, sy) = (
        lu.variance[at("displacement")].sqrt(),
        lu.variance[at("lateral")].sqrt(),
    );
    eprintln!("Sutong C: mean vertical {mz:.4} m, lateral {my:.4} m; σ vertical {sz:.4} m, lateral {sy:.4} m");
    assert!(my > mz && sz > sy);
    sc.wind.as_mut().unwrap().deck.as_mut().unwrap().model = Model::Buffeting;
    let no_se = run(&sc);
    let sz0 = no_se.variance[at("displacement")].sqrt();
    eprintln!(
        "σ vertical without self-excited forces {sz0:.4} m ({:.2}×)",
        sz0 / sz
    );
    assert!(sz0 > 1.3 * sz);
}

// ---------------------------------------------------------------------------------------------
// time domain (phase 2): the glue aero → solver extras and loads, through the solver's stepper

use wvb::field::RoadProfile;
use wvb::scenario::wind::{solver_extras, Spacing, WindSetup};
use wvb::solver::{
    simulate, Event, ModalExtras, NoLoads, PartitionedStepper, Scratch, SolverOptions, State,
    StepOutcome, Stepper,
};

/// The Great Belt scenario with its basis and deck aerodynamics.
fn gb_scenario() -> (Scenario, ModalBasis, DeckAero) {
    let sc = Scenario::load(Path::new(GB)).unwrap();
    let basis = sc.modal_basis().unwrap();
    let aero = sc.deck_aero(&basis).unwrap().unwrap();
    (sc, basis, aero)
}

fn free_options(dt: f64, t_end: f64) -> SolverOptions {
    SolverOptions {
        dt,
        t_start: Some(0.0),
        t_end: Some(t_end),
        ..Default::default()
    }
}

/// The one-step map of the solver's bridge step on the full state (q, q̇, q̈, y), column by column
/// from unit states (the step is linear without vehicles and loads), and its spectral radius.
fn spectral_radius(basis: &ModalBasis, extras: &ModalExtras, dt: f64) -> f64 {
    let (ev, road) = (Event::default(), RoadProfile::smooth());
    let opts = free_options(dt, 10.0 * dt);
    let mut st = PartitionedStepper::new(basis, extras, &ev, &road, &opts).unwrap();
    let n = basis.n_modes();
    let nl = extras.lags.len();
    let dim = 3 * n + nl * n;
    let flat = |s: &State| -> Vec<f64> {
        s.q.iter()
            .chain(&s.qd)
            .chain(&s.qdd)
            .chain(&s.y)
            .copied()
            .collect()
    };
    let mut a = faer::Mat::<f64>::zeros(dim, dim);
    for k in 0..dim {
        let mut s = st.zero_state(State::default());
        let slot = match k {
            k if k < n => &mut s.q[k],
            k if k < 2 * n => &mut s.qd[k - n],
            k if k < 3 * n => &mut s.qdd[k - 2 * n],
            k => &mut s.y[k - 3 * n],
        };
        *slot = 1.0;
        let out = st.step(&mut s, dt, &mut NoLoads);
        assert!(matches!(out, StepOutcome::Converged { .. }), "{out:?}");
        for (i, v) in flat(&s).into_iter().enumerate() {
            a[(i, k)] = v;
        }
    }
    a.eigenvalues()
        .unwrap()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// The speed where the spectral radius of the step map crosses 1, by bisection in [lo, hi].
fn radius_crossing(
    basis: &ModalBasis,
    aero: &DeckAero,
    explicit: bool,
    dt: f64,
    (mut lo, mut hi): (f64, f64),
) -> f64 {
    let excess = |u: f64| {
        let extras = solver_extras(&aero.at(u).unwrap().self_excited, explicit);
        spectral_radius(basis, &extras, dt) - 1.0
    };
    assert!(excess(lo) < 0.0 && excess(hi) > 0.0);
    while hi - lo > 1e-6 * hi {
        let mid = 0.5 * (lo + hi);
        if excess(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

/// A-4, A-6: the implicit Newmark step with the rational lag states has spectral radius 1 at the
/// state-space flutter speed (the trapezoidal rule maps the imaginary axis onto the unit circle,
/// so the crossing is exact up to the bisection, 1e-6); the explicit option (seed 004's
/// previous-step forces) moves it to 78.935 m/s at Δt = 0.05 s (docs/wind.md validation table).
#[test]
fn newmark_spectral_radius_crosses_one_at_the_flutter_speed() {
    let (_, basis, aero) = gb_scenario();
    let uf = flutter::analyse(&aero, &[70.0, 76.0, 78.0])
        .unwrap()
        .flutter_rfa
        .unwrap()
        .0;
    for dt in [0.01, 0.05] {
        let u = radius_crossing(&basis, &aero, false, dt, (70.0, 80.0));
        eprintln!("implicit Δt = {dt}: ρ = 1 at {u:.4} m/s, state space {uf:.4} m/s");
        assert!((u / uf - 1.0).abs() < 1e-3, "Δt = {dt}: {u} vs {uf}");
    }
    let u = radius_crossing(&basis, &aero, true, 0.05, (70.0, 85.0));
    eprintln!("explicit Δt = 0.05: ρ = 1 at {u:.4} m/s");
    assert!((u / 78.9 - 1.0).abs() < 5e-3, "explicit: {u}");
}

/// Free vibration of the modal coordinates from (q₀, 0) with the consistent acceleration.
fn free_vibration(
    basis: &ModalBasis,
    extras: &ModalExtras,
    dt: f64,
    q0: &[f64],
    t_end: f64,
) -> Vec<Vec<f64>> {
    let (ev, road) = (Event::default(), RoadProfile::smooth());
    let opts = free_options(dt, t_end);
    let mut st = PartitionedStepper::new(basis, extras, &ev, &road, &opts).unwrap();
    let mut s = st.zero_state(State::default());
    s.q.copy_from_slice(q0);
    st.problem_mut().start(&mut s, &mut NoLoads).unwrap();
    let n_steps = (t_end / dt).round() as usize;
    let mut out = Vec::with_capacity(n_steps);
    for i in 1..=n_steps {
        let out_step = st.step(&mut s, i as f64 * dt, &mut NoLoads);
        assert!(matches!(out_step, StepOutcome::Converged { .. }));
        out.push(s.q.clone());
    }
    out
}

/// A-5: free vibration (α₀ = 1e-3 rad at mid-span, implicit, Δt = 0.05 s) decays at 0.90 U_F and
/// grows at 1.05 U_F at the leading eigenvalue's rate: −0.04933 and +0.04434 s⁻¹ (docs/wind.md,
/// Reference numbers, where U_F is the exact flutter speed 77.242 m/s, the p-k one), ± 1 %. The rate is the least-squares slope of ln|α| at its peaks after
/// 100 s (the heave branch and the lag poles have decayed by then).
#[test]
fn free_vibration_decays_below_and_grows_above_the_flutter_speed() {
    let (_, basis, aero) = gb_scenario();
    let uf = flutter::analyse(&aero, &[70.0, 76.0, 78.0])
        .unwrap()
        .flutter_pk
        .unwrap()
        .0;
    let aa = (2.0 / (GB_I * GB_L)).sqrt();
    let dt = 0.05;
    for (ratio, rate_ref) in [(0.90, -0.04933), (1.05, 0.04434)] {
        let u = ratio * uf;
        let state = aero.at(u).unwrap();
        let extras = solver_extras(&state.self_excited, false);
        let q = free_vibration(&basis, &extras, dt, &[0.0, 1e-3 / aa], 350.0);
        let alpha: Vec<f64> = q.iter().map(|q| q[1] * aa).collect();
        let (mut ts, mut ls) = (Vec::new(), Vec::new());
        for i in 1..alpha.len() - 1 {
            let t = (i + 1) as f64 * dt;
            if t > 100.0 && alpha[i] > alpha[i - 1] && alpha[i] >= alpha[i + 1] {
                ts.push(t);
                ls.push(alpha[i].ln());
            }
        }
        let (tm, lm) = (
            ts.iter().sum::<f64>() / ts.len() as f64,
            ls.iter().sum::<f64>() / ls.len() as f64,
        );
        let slope = ts
            .iter()
            .zip(&ls)
            .map(|(t, l)| (t - tm) * (l - lm))
            .sum::<f64>()
            / ts.iter().map(|t| (t - tm) * (t - tm)).sum::<f64>();
        let ev = flutter::eigenvalues(&aero.omega, &aero.zeta, &state.self_excited).unwrap();
        let lead = flutter::critical_root(&ev, aero.omega[0]).unwrap();
        eprintln!(
            "U = {u:.3} m/s: envelope rate {slope:+.5} 1/s, eigenvalue {:+.5} 1/s, reference {rate_ref:+.5}",
            lead.s.re
        );
        assert!(
            (slope / rate_ref - 1.0).abs() < 1e-2,
            "{slope} vs {rate_ref}"
        );
        assert!((lead.s.re / rate_ref - 1.0).abs() < 1e-2);
    }
}

/// A-9: time domain against the frequency domain (Sears + flat-plate derivatives, 2 modes,
/// Δx_w = 8 m) at 20 and 49.8 m/s: σ of heave and twist at mid-span from records of 1843 s (one
/// synthesis period of the 1800-s record, 9216 samples of 0.2 s) within 3 % of
/// `spectral_response` on the same frequency cells. Statistics after 300 s (the response has
/// forgotten the start from rest: heave decays in ~20 s, torsion in ≤ 60 s). 64 records, not the
/// 24 of the acceptance: the measured standard error of σ is 1.2 % with 24 records at 20 m/s, so
/// a 3 % tolerance would be a 2.5-σ test; 64 records make it a 3.6-σ one or better (standard
/// errors 0.5–0.82 %, asserted ≤ 1 %). docs/wind.md lists the 24-, 64- and 96-record results
/// (`WVB_A9_RECORDS=N` runs N records).
#[test]
fn time_domain_buffeting_matches_the_frequency_domain() {
    let (mut sc, basis, _) = gb_scenario();
    sc.wind
        .as_mut()
        .unwrap()
        .deck
        .as_mut()
        .unwrap()
        .load_spacing_m = Spacing::Metres(8.0);
    let rows = response_rows(&basis);
    let idx = |q: &str| rows.iter().position(|r| r.quantity == q).unwrap();
    let (ih, ia) = (idx("displacement"), idx("torsion"));
    let dt = 0.05;
    for u in [20.0, 49.8] {
        let setup = WindSetup::new(&sc, &basis, Some(u)).unwrap().unwrap();
        let length = setup.field.duration_s;
        let plan = setup.plan(length).unwrap();
        let record = wvb::aero::buffeting::periodic_record(&setup.field, length);
        let fd = spectral_response(&setup.aero, &setup.state, &record, &rows).unwrap();
        let extras = setup.extras();
        let (ev, road) = (Event::default(), RoadProfile::smooth());
        let t_end = plan.duration - setup.field.dt_s;
        let opts = free_options(dt, t_end);
        let mut st = PartitionedStepper::new(&basis, &extras, &ev, &road, &opts).unwrap();
        // WVB_A9_RECORDS: more records for tighter statistics (docs/wind.md, Validation)
        let records: usize = std::env::var("WVB_A9_RECORDS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(64);
        let mut per_record = vec![[0.0f64; 2]; records];
        for (rec, var) in per_record.iter_mut().enumerate() {
            let mut wind = setup.sample(&plan, 1000 + rec as u64, 0.0).unwrap();
            let mut s = st.zero_state(State::default());
            s.q.copy_from_slice(&setup.state.q_static);
            st.problem_mut().start(&mut s, &mut wind).unwrap();
            let n_steps = (t_end / dt).floor() as usize;
            let (mut sum, mut sum2, mut count) = ([0.0f64; 2], [0.0f64; 2], 0.0);
            for i in 1..=n_steps {
                let t = i as f64 * dt;
                assert!(matches!(
                    st.step(&mut s, t, &mut wind),
                    StepOutcome::Converged { .. }
                ));
                if t > 300.0 {
                    for (k, r) in [ih, ia].into_iter().enumerate() {
                        let v: f64 = rows[r].values.iter().zip(&s.q).map(|(a, b)| a * b).sum();
                        sum[k] += v;
                        sum2[k] += v * v;
                    }
                    count += 1.0;
                }
            }
            for k in 0..2 {
                let m = sum[k] / count;
                var[k] = sum2[k] / count - m * m;
            }
        }
        for (k, r) in [ih, ia].into_iter().enumerate() {
            let vars: Vec<f64> = per_record.iter().map(|v| v[k]).collect();
            let mean_var = vars.iter().sum::<f64>() / records as f64;
            let sd_var = (vars.iter().map(|v| (v - mean_var).powi(2)).sum::<f64>()
                / (records - 1) as f64)
                .sqrt();
            // standard error of σ = ½ · standard error of σ² / σ²
            let se = 0.5 * sd_var / (records as f64).sqrt() / mean_var;
            let err = (mean_var / fd.variance[r]).sqrt() - 1.0;
            eprintln!(
                "U = {u}: σ {} time domain {:.5e}, frequency domain {:.5e} ({err:+.3e}, standard error {se:.2e})",
                rows[r].quantity,
                mean_var.sqrt(),
                fd.variance[r].sqrt()
            );
            assert!(se < 1e-2, "the statistics are too short: {se}");
            assert!(err.abs() < 3e-2, "U = {u} {}: {err}", rows[r].quantity);
        }
    }
}

/// A GB event with one moving force (300 kN at 25 m/s) and the `[wind]` at speed `u`.
fn gb_with_traffic(spacing: f64) -> Scenario {
    let mut sc = parse(
        "[[vehicles]]\nname = \"force\"\nspeed = 25.0\n[vehicles.model]\nkind = \"moving_force\"\naxle_weights = [300e3]\n",
    )
    .unwrap();
    sc.base_dir = Path::new(GB).parent().unwrap().to_path_buf();
    sc.wind
        .as_mut()
        .unwrap()
        .deck
        .as_mut()
        .unwrap()
        .load_spacing_m = Spacing::Metres(spacing);
    sc.wind.as_mut().unwrap().spin_up_s = 60.0;
    sc
}

/// A-13: with moving-force traffic the system is linear, so R_wt − R_w (the coupled run minus
/// the wind-only run on the same grid and initial state) is the traffic response with the same
/// aeroelastic matrices, starting at rest: equal to 1e-9 of the peak (round-off of ~1e4 steps).
/// At U → 0 (1e-3 m/s: the wind terms scale with U², 1e-9 of those at 20 m/s) both wind-on
/// impact factors equal the windless (1 + I) to 1e-6.
#[test]
fn moving_forces_with_wind_superpose_on_the_wind_only_run() {
    let sc = gb_with_traffic(8.0);
    let basis = sc.modal_basis().unwrap();
    let event = sc.event().unwrap();
    let base = sc.solver_options(&basis, &event.models).unwrap();
    let road = RoadProfile::smooth();
    let setup = WindSetup::new(&sc, &basis, None).unwrap().unwrap();
    let extras = setup.extras();
    let plan = setup.plan(setup.run_length(&basis, &event, &base)).unwrap();
    let o = setup
        .run_event(
            &mut Scratch::default(),
            &basis,
            &extras,
            &plan,
            7,
            &event,
            &road,
            &base,
            None,
        )
        .unwrap();
    // the traffic alone with the same matrices, on the same grid, from rest
    let mut opts = setup.event_options(&basis, &event, &base);
    opts.initial = None;
    let traffic = simulate(&basis, &extras, &event, &road, &opts, &mut NoLoads).unwrap();
    for j in 0..basis.responses.len() {
        let (a, b) = (o.coupled.peaks_sub[j], traffic.peaks[j]);
        let scale = b.static_peak().abs();
        assert!((a.dynamic_peak() - b.dynamic_peak()).abs() < 1e-9 * scale);
        assert!((a.static_peak() - b.static_peak()).abs() < 1e-12 * scale);
        assert!(o.stats[j].rms > 0.05 * scale, "the wind must matter here");
    }
    // U → 0 (1e-6 m/s: the buffeting loads, stiffness and lag terms scale with U², the damping
    // with U, 1e-13 and 1e-7 of those at 20 m/s there): the still-air added mass of the rational
    // A₂ term (½ρB³A₂, independent of U: Theodorsen's non-circulatory πρb² in heave) is all
    // that is left of the aeroelastic terms, so both wind-on definitions equal the windless
    // (1 + I) of the deck with that added mass; a model without unsteady terms (`lqs`) gives the
    // plain windless (1 + I).
    let windless = |extras: &ModalExtras| {
        simulate(&basis, extras, &event, &road, &base, &mut NoLoads).unwrap()
    };
    let plain = windless(&ModalExtras::default());
    for model in [Model::Lu, Model::Lqs] {
        let mut sc = sc.clone();
        let d = sc.wind.as_mut().unwrap().deck.as_mut().unwrap();
        d.model = model;
        if model == Model::Lqs {
            d.admittance = wvb::scenario::wind::AdmittanceConfig::None;
        }
        let calm = WindSetup::new(&sc, &basis, Some(1e-6)).unwrap().unwrap();
        let extras = calm.extras();
        let plan = calm.plan(calm.run_length(&basis, &event, &base)).unwrap();
        let o = calm
            .run_event(
                &mut Scratch::default(),
                &basis,
                &extras,
                &plan,
                7,
                &event,
                &road,
                &base,
                None,
            )
            .unwrap();
        let still_air = windless(&ModalExtras {
            m: extras.m.clone(),
            ..Default::default()
        });
        for j in 0..basis.responses.len() {
            let (i0, im) = (
                plain.peaks[j].impact_factor(),
                still_air.peaks[j].impact_factor(),
            );
            let (sub, tot) = (o.impact_factor_sub(j), o.impact_factor_tot(j));
            eprintln!(
                "{}, U → 0: (1 + I) windless {i0:.9}, with the still-air added mass {im:.9}; sub {sub:.9}, tot {tot:.9}",
                model.as_str()
            );
            assert!((sub - im).abs() < 1e-6 && (tot - im).abs() < 1e-6);
            if model == Model::Lqs {
                assert!(extras.m.is_none() && (sub - i0).abs() < 1e-6);
            }
        }
    }
}

/// The hand-over of the spin-up (`WindSetup::run_event`): the coupled run resumed from the
/// wind-only run's state one step before the event (q, q̇, q̈ and the lag states) equals, bit
/// for bit, the coupled run that spins up itself on the same grid with the full wind-only run
/// as its baseline: before the first vehicle starts the coupled step adds exact zeros. Checked
/// for a moving force and a sprung mass (coupling iterations), implicit and explicit
/// self-excited forces.
#[test]
fn the_handed_over_spin_up_gives_the_bits_of_a_coupled_spin_up() {
    let sprung = "[[vehicles]]\nname = \"sprung\"\nspeed = 25.0\n[vehicles.model]\nkind = \"sprung_mass\"\nmass = 20e3\nk = 2e6\n";
    for (vehicle, explicit) in [(None, false), (Some(sprung), false), (None, true)] {
        let mut sc = gb_with_traffic(8.0);
        if let Some(v) = vehicle {
            let mut other = parse(v).unwrap();
            other.base_dir = sc.base_dir.clone();
            other.wind = sc.wind.clone();
            sc = other;
        }
        sc.wind.as_mut().unwrap().spin_up_s = 20.0;
        if explicit {
            sc.wind.as_mut().unwrap().deck.as_mut().unwrap().coupling =
                wvb::scenario::wind::AeroCoupling::Explicit;
        }
        let basis = sc.modal_basis().unwrap();
        let event = sc.event().unwrap();
        let base = sc.solver_options(&basis, &event.models).unwrap();
        let road = RoadProfile::smooth();
        // the Newmark wind-only path (the recurrence is checked against it below)
        let setup = WindSetup::new(&sc, &basis, None)
            .unwrap()
            .unwrap()
            .newmark_wind_only();
        let extras = setup.extras();
        assert!(!extras.lags.is_empty() && setup.spin_up_steps(base.dt) > 2);
        let plan = setup.plan(setup.run_length(&basis, &event, &base)).unwrap();
        let o = setup
            .run_event(
                &mut Scratch::default(),
                &basis,
                &extras,
                &plan,
                7,
                &event,
                &road,
                &base,
                None,
            )
            .unwrap();
        // the same event without the hand-over: both runs over the whole spin-up
        let mut opts = setup.event_options(&basis, &event, &base);
        opts.record_responses = true;
        let mut wind = setup.sample(&plan, 7, opts.t_start.unwrap()).unwrap();
        let wind_only =
            wvb::solver::simulate_bridge_only(&basis, &extras, &opts, &mut wind).unwrap();
        opts.record_responses = false;
        opts.baselines = wvb::solver::Baselines {
            series: Some(wind_only.responses.clone()),
            offset: Some(setup.mean_response.clone()),
        };
        let coupled = simulate(&basis, &extras, &event, &road, &opts, &mut wind).unwrap();
        assert_eq!(o.wind_only.responses, wind_only.responses);
        assert_eq!(o.coupled.peaks, coupled.peaks);
        assert_eq!(o.coupled.peaks_sub, coupled.peaks_sub);
        assert_eq!(o.coupled.peaks_tot, coupled.peaks_tot);
        assert_eq!(
            o.coupled.max_vehicle_acceleration,
            coupled.max_vehicle_acceleration
        );
        assert_eq!(o.coupled.min_contact_force, coupled.min_contact_force);
        assert!(
            o.coupled.steps < coupled.steps,
            "the hand-over must save the spin-up steps"
        );
        assert!(o.stats[0].rms > 0.0);
    }
}

/// The wind-only run as the diagonalised recurrence (`solver::diagonal`) against the Newmark
/// step it is built from: the same linear map, so the wind-only response and the handed-over
/// state agree to round-off, and so do the coupled run's peaks (resumed from either state).
/// Checked for a moving force and a sprung mass. The bound: the two paths differ by the
/// round-off of the decomposition (κ₁(V)·ε of the state, κ₁(V) ≈ 15 here) and of the
/// steps (a few ε per step of a stable map, summed over the run's ~10³ steps): 1e-9 of the
/// wind response's RMS leaves over two orders of margin over the measured 2e-12 and fails at
/// any wrong term (a lost load step or a misplaced lag is O(1)). The recurrence's baseline and
/// AVX2 builds give the same bits.
#[test]
fn the_diagonal_wind_only_run_matches_the_newmark_one_to_round_off() {
    let sprung = "[[vehicles]]\nname = \"sprung\"\nspeed = 25.0\n[vehicles.model]\nkind = \"sprung_mass\"\nmass = 20e3\nk = 2e6\n";
    for vehicle in [None, Some(sprung)] {
        let mut sc = gb_with_traffic(8.0);
        if let Some(v) = vehicle {
            let mut other = parse(v).unwrap();
            other.base_dir = sc.base_dir.clone();
            other.wind = sc.wind.clone();
            sc = other;
        }
        sc.wind.as_mut().unwrap().spin_up_s = 20.0;
        let basis = sc.modal_basis().unwrap();
        let event = sc.event().unwrap();
        let base = sc.solver_options(&basis, &event.models).unwrap();
        let road = RoadProfile::smooth();
        let setup = WindSetup::new(&sc, &basis, None).unwrap().unwrap();
        let extras = setup.extras();
        let d = setup
            .wind_only_recurrence(&basis, &extras, base.dt)
            .expect("the recurrence is accepted here");
        let plan = setup.plan(setup.run_length(&basis, &event, &base)).unwrap();
        let run = |s: &WindSetup| {
            s.run_event(
                &mut Scratch::default(),
                &basis,
                &extras,
                &plan,
                7,
                &event,
                &road,
                &base,
                None,
            )
            .unwrap()
        };
        let fast = run(&setup);
        let reference = run(&setup.clone().newmark_wind_only());
        // the baseline build of the recurrence's step gives the AVX2 build's bits
        let baseline = run(&setup.clone().baseline_recurrence(&basis, &extras, base.dt));
        assert_eq!(baseline.wind_only.responses, fast.wind_only.responses);
        assert_eq!(baseline.coupled.peaks_sub, fast.coupled.peaks_sub);
        assert_eq!(baseline.coupled.peaks_tot, fast.coupled.peaks_tot);
        for j in 0..basis.responses.len() {
            let (a, b) = (
                &fast.wind_only.responses[j],
                &reference.wind_only.responses[j],
            );
            assert_eq!(a.len(), b.len());
            let rms = reference.stats[j].rms;
            let diff = a
                .iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            let (pf, pr) = (fast.coupled.peaks_sub[j], reference.coupled.peaks_sub[j]);
            let dpeak = (pf.dynamic_peak() - pr.dynamic_peak()).abs();
            eprintln!(
                "response {j}: κ₁(V) = {:.2e}, max |R_w(diagonal) − R_w(Newmark)| = {:.2e} of the wind RMS, coupled ext[R_wt − R_w] differs by {:.2e} of it",
                d.condition,
                diff / rms,
                dpeak / rms
            );
            assert!(rms > 0.0 && diff < 1e-9 * rms && dpeak < 1e-9 * rms);
            assert!((fast.stats[j].mean - reference.stats[j].mean).abs() < 1e-9 * rms);
            assert!((fast.stats[j].rms - rms).abs() < 1e-9 * rms);
        }
        assert!(fast.wind_only.histories.is_none());
    }
}

/// `SolverOptions::resume` refuses what it cannot continue, naming the problem: a state off the
/// grid, `initial` given as well, a vehicle that starts before the handed-over state.
#[test]
fn resume_refuses_states_it_cannot_continue() {
    let sc = gb_with_traffic(8.0);
    let basis = sc.modal_basis().unwrap();
    let event = sc.event().unwrap();
    let base = sc.solver_options(&basis, &event.models).unwrap();
    let setup = WindSetup::new(&sc, &basis, None).unwrap().unwrap();
    let extras = setup.extras();
    let opts = setup.event_options(&basis, &event, &base);
    let plan = setup.plan(setup.run_length(&basis, &event, &base)).unwrap();
    let mut wind = setup.sample(&plan, 7, opts.t_start.unwrap()).unwrap();
    let mut scratch = Scratch::default();
    let piece = SolverOptions {
        stop_after_step: Some(10),
        ..opts.clone()
    };
    wvb::solver::simulate_in(
        &mut scratch,
        &basis,
        &extras,
        &Event::default(),
        &RoadProfile::smooth(),
        &piece,
        &mut wind,
    )
    .unwrap();
    let handed = scratch.state().clone();
    assert_eq!(handed.t, opts.t_start.unwrap() + 10.0 * opts.dt);
    let err = |o: SolverOptions, ev: &Event| {
        wvb::solver::simulate(
            &basis,
            &extras,
            ev,
            &RoadProfile::smooth(),
            &o,
            &mut wind.clone(),
        )
        .unwrap_err()
        .to_string()
    };
    let mut off = handed.clone();
    off.t += 0.3 * opts.dt;
    let bridge = Event::default();
    let e = err(
        SolverOptions {
            resume: Some(off),
            initial: None,
            ..opts.clone()
        },
        &bridge,
    );
    assert!(e.contains("not a time t_start + k·Δt"), "{e}");
    let e = err(
        SolverOptions {
            resume: Some(handed.clone()),
            ..opts.clone()
        },
        &bridge,
    );
    assert!(
        e.contains("`initial` and `resume` exclude each other"),
        "{e}"
    );
    let mut late = handed.clone();
    late.t = opts.t_start.unwrap() + 1e4 * opts.dt;
    let e = err(
        SolverOptions {
            resume: Some(late),
            initial: None,
            ..opts.clone()
        },
        &event,
    );
    assert!(e.contains("not after the resumed state"), "{e}");
}

/// Issue 12, turbulent wind at the vehicle: a 3-D truck with the T1 class on the Great Belt deck
/// reads the deck's own record. In a steady uniform record (u = w = 0) its body loads are bit
/// for bit those of `SteadyVehicleWind` at the record's mean speed; in a record linear in X and t
/// (which the bilinear interpolation reproduces exactly) the loads at a fixed point and time are
/// those of the hand-evaluated relative wind U + u, w there.
#[test]
fn vehicles_read_the_deck_wind_record_at_their_position() {
    use wvb::scenario::vehicle_wind::SteadyVehicleWind;
    use wvb::scenario::wind::{point_wind, VehicleWind};
    use wvb::solver::ExternalLoads;
    use wvb::vehicle::wind::{BodyDofs, RelativeWind};
    let base = std::fs::read_to_string(GB)
        .unwrap()
        .replace("dt = 0.05", "dt = 0.02");
    let mut sc = Scenario::parse(&format!("{base}\n{}",
        "[[vehicles]]\nname = \"truck\"\nspeed = 20.0\ndirection = \"decreasing\"\n[vehicles.model]\nkind = \"truck3d\"\naxle_weights = [60e3, 120e3]\naxle_spacings = [5.0]\ntrack_width = 1.8\n[vehicle_wind]\n[vehicle_wind.classes.t1]\ncoefficients = \"T1\"\nvehicles = [\"truck\"]\n"), "test.toml")
    .unwrap();
    sc.base_dir = Path::new(GB).parent().unwrap().to_path_buf();
    sc.wind
        .as_mut()
        .unwrap()
        .deck
        .as_mut()
        .unwrap()
        .load_spacing_m = Spacing::Metres(50.0);
    let basis = sc.modal_basis().unwrap();
    let event = sc.event().unwrap();
    let opts = sc.solver_options(&basis, &event.models).unwrap();
    let setup = WindSetup::new(&sc, &basis, None).unwrap().unwrap();
    let plan = setup.plan(setup.run_length(&basis, &event, &opts)).unwrap();
    let t0 = -30.0;
    let mut wind = setup.sample(&plan, 3, t0).unwrap();
    wind.vehicles = VehicleWind::for_scenario(&sc, &event).unwrap();
    let n = event.models[0].n_dof();
    let (s_w, mean) = (setup.aero.grid.s_w, wind.field.mean);
    // steady and uniform: u = w = 0 everywhere
    wind.field.u.iter_mut().for_each(|v| *v = 0.0);
    wind.field.w.iter_mut().for_each(|v| *v = 0.0);
    let mut steady = SteadyVehicleWind::for_scenario(&sc, &event, mean, s_w).unwrap();
    for (t, x) in [(0.0, 800.0), (13.37, 1624.0), (40.0, -20.0)] {
        let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
        wind.vehicle(t, 0, x, &mut a);
        steady.vehicle(t, 0, x, &mut b);
        assert_eq!(a, b);
        assert!(a.iter().any(|v| *v != 0.0));
    }
    // a record linear in X and t: u = 2 + 0.003 X − 0.05 t', w = −1 + 0.001 X + 0.02 t'
    // (t' = t − t0, the record's own time)
    let (nt, dt) = (wind.field.n_t, wind.field.dt);
    let xs = wind.field.x.clone();
    let uf = |x: f64, tr: f64| 2.0 + 0.003 * x - 0.05 * tr;
    let wf = |x: f64, tr: f64| -1.0 + 0.001 * x + 0.02 * tr;
    for (j, &x) in xs.iter().enumerate() {
        for i in 0..nt {
            wind.field.u[j * nt + i] = uf(x, i as f64 * dt);
            wind.field.w[j * nt + i] = wf(x, i as f64 * dt);
        }
    }
    let half_base = 2.5; // half the 5 m wheelbase: the wind is read there
    let (t, x_front) = (17.3, 911.0);
    let x = x_front + half_base; // travelling towards −X: the middle of the wheelbase is behind, at larger X
    let (u, w) = point_wind(&wind.field, t0, t, x);
    let (uh, wh) = (uf(x, t - t0), wf(x, t - t0));
    assert!(
        (u - uh).abs() < 1e-12 && (w - wh).abs() < 1e-12,
        "{u} {uh} {w} {wh}"
    );
    let mut got = vec![0.0; n];
    wind.vehicle(t, 0, x_front, &mut got);
    let p = wind.vehicles.as_ref().unwrap().placed[0].clone().unwrap();
    let rw = RelativeWind::crosswind(20.0, -1.0, s_w, mean + uh, wh, 0.0, 0.0);
    // the hand relative wind: V from the front, the crosswind (U + u) towards s_w·Y seen in the
    // axes of a vehicle heading −X (its +y is −Y), w up
    assert_eq!((rw.ux, rw.uy), (20.0, -s_w * (mean + uh)));
    let mut want = vec![0.0; n];
    BodyDofs::of(&event.models[0], sc.vehicles[0].model.suspension.cg_height)
        .add(&p.aero.loads(&rw), &mut want);
    for (a, b) in got.iter().zip(&want) {
        assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "{got:?} {want:?}");
    }
    // the wind-on event carries it into the coupled run only: the wind-only run is unchanged,
    // the truck's wheels feel the crosswind
    let run = |vehicles: Option<VehicleWind>| {
        setup
            .run_event(
                &mut Scratch::default(),
                &basis,
                &setup.extras(),
                &plan,
                3,
                &event,
                &RoadProfile::smooth(),
                &opts,
                vehicles,
            )
            .unwrap()
    };
    let (calm, windy) = (
        run(None),
        run(VehicleWind::for_scenario(&sc, &event).unwrap()),
    );
    assert_eq!(calm.wind_only.responses, windy.wind_only.responses);
    assert!(windy.coupled.min_contact_force < calm.coupled.min_contact_force - 1e3);
}

/// `wvb simulate` with `[wind]`: summary rows carry the wind-on impact factors and wind-only
/// statistics, the histories the wind-only response.
#[test]
fn simulate_with_wind_writes_the_wind_on_fields() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(GB).unwrap().replace(
        "path = \"wind/great_belt_basis.json\"",
        &format!(
            "path = \"{}\"",
            Path::new(GB).parent().unwrap().join("wind/great_belt_basis.json").display()
        ),
    ) + "[[vehicles]]\nname = \"force\"\nspeed = 25.0\n[vehicles.model]\nkind = \"moving_force\"\naxle_weights = [300e3]\n";
    let text = text.replace(
        "coefficients = \"flat-plate\"",
        "coefficients = \"flat-plate\"\nload_spacing_m = 8.0",
    );
    let path = dir.path().join("gb_traffic.toml");
    std::fs::write(&path, text).unwrap();
    let out = dir.path().join("out");
    let o = wvb(&[
        "simulate",
        path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let row = &j[0];
    for k in [
        "impact_factor",
        "impact_factor_sub",
        "impact_factor_tot",
        "wind_mean",
        "wind_rms",
        "wind_peak",
    ] {
        assert!(row[k].as_f64().is_some_and(f64::is_finite), "{k}: {row}");
    }
    assert!(row["wind_rms"].as_f64().unwrap() > 0.0);
    let t = wvb::output::table::read_parquet(&out.join("histories.parquet")).unwrap();
    assert!(t.column("C_displacement_wind_m").is_some());
}

/// A run's deck record carries the scenario's band [f_min, f_max] (f_min = 1/`duration_s` by
/// default: the cells of `wvb wind buffeting`) whatever the run's length, and stays exactly one
/// synthesis period (the admittance filter's condition): its cells partition the band, so the
/// variance it carries is the band's to round-off. Before, a run's record started its band at
/// 1/T of the run: a 405 s run of a 600 s scenario lacked the u power of [1/600, 1/405] Hz
/// (≈ 3 % of σ_u² for Kaimal at 25 m/s and 60 m), and the time-domain σ of the girder of
/// tests/responses.rs came out 1.1 / 4.2 / 1.3 % low (vertical / lateral / torsion, 400
/// records: 2.3 / 4.7 / 2.2 standard errors); with the band kept +0.2 / +0.3 / +0.2 % (0.3–0.4
/// standard errors; docs/wind.md, *Wind-on runs*).
#[test]
fn a_runs_record_carries_the_scenarios_band_whatever_its_length() {
    use wvb::aero::buffeting::periodic_record;
    use wvb::field::WindLinePlan;
    let z = 60.0;
    let cfg = WindConfig {
        mean_speed_mps: 25.0,
        reference_height_m: z,
        turbulence_intensity_u: Some(0.1),
        turbulence_intensity_w: Some(0.06),
        dt_s: 0.05,
        duration_s: 600.0,
        ..WindConfig::default()
    };
    let (f_min, f_max) = cfg.band();
    let (su, sw) = (cfg.spectrum_u_at(z), cfg.spectrum_w_at(z));
    for length in [150.0, 402.5, 600.0, 1000.0] {
        let record = periodic_record(&cfg, length);
        let plan = WindLinePlan::periodic(&record, &[0.0, 10.0, 25.0], z).unwrap();
        let grid = plan.grid();
        assert_eq!(
            grid.n_fft,
            record.n_t(),
            "one synthesis period ({length} s)"
        );
        assert!(record.duration_s >= length);
        for s in [&su, &sw] {
            let want = s.band_power(f_min, f_max);
            let carried: f64 = (grid.k_lo..=grid.k_hi)
                .map(|k| {
                    let (a, b) = grid.cell(k);
                    s.band_power(a, b)
                })
                .sum();
            assert!(
                (carried / want - 1.0).abs() < 1e-12,
                "{length} s: {carried} of {want}"
            );
        }
    }
}

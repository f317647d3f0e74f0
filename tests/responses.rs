//! The response quantities `lateral` (deck +Y, m) and `torsion` (about +X, rad) of issue 14:
//! their shapes against the FE model's own static solution and an interpolation written here,
//! the `quantity` key, and the wind-only RMS of `wvb simulate` against `wvb wind buffeting`.

use std::path::Path;
use std::process::Command;

use wvb::bridge::{ModalBasis, Quantity};
use wvb::scenario::Scenario;

/// A 3-D girder: one 60 m span of 12 elements, fork supports; points `mid` (a station, three
/// quantities), `off` (between stations, torsion only) and `dflt` (no `quantity`).
const GIRDER: &str = r#"
name = "responses"
[bridge]
lanes = [-3.0, 3.0]
response_points = [
  { name = "mid", span = "1", x = 30.0, quantity = ["displacement", "lateral", "torsion"] },
  { name = "off", span = "1", x = 21.7, quantity = "torsion" },
  { name = "dflt", span = "1", x = 40.0 },
]
[bridge.girder]
spans = [60.0]
elements_per_span = 12
[bridge.girder.section]
e = 3.45e10
a = 6.0
iy = 3.2
iz = 20.0
j = 4.0
mass_per_length = 16000.0
mass_inertia_per_length = 2.5e5
[bridge.modes]
n_modes = 200
method = "dense"
[solver]
dt = 0.01
"#;

fn girder(text: &str) -> (Scenario, ModalBasis) {
    let sc = Scenario::parse(text, "responses.toml").unwrap();
    let basis = sc.modal_basis().unwrap();
    (sc, basis)
}

fn shape<'b>(b: &'b ModalBasis, point: &str, q: Quantity) -> &'b [f64] {
    &b.response(point, q).unwrap().values
}

/// With every mode of the model kept, the modal sum Σ r_n (φ_nᵀ f)/ω_n² is the static solution:
/// the lateral displacement, torsion and deflection at mid-span under a lateral force and an
/// eccentric vertical force, against `Assembled::static_solve` of the same FE model. The load's
/// modal forces are computed here from the deck's station values (not through the basis'
/// evaluation), so a sign or a component mix-up in either fails. Tolerance 1e-8 relative: the
/// round-off of a dense eigen-decomposition of ~70 DOFs (condition of K ~1e8).
#[test]
fn lateral_and_torsion_match_the_static_solution_under_eccentric_and_lateral_loads() {
    let (sc, b) = girder(GIRDER);
    let model = sc.bridge.fe_model().unwrap().unwrap();
    let asm = model.assemble().unwrap();
    assert_eq!(b.n_modes(), asm.n_free, "every mode kept");
    // the load at deck station 4 (X = 20 m): H = 50 kN towards +Y, P = 200 kN down at Y = e
    let (k, h, p, e) = (4usize, 50e3, 200e3, 2.5);
    let node = model.deck[k];
    assert!((model.nodes[node][0] - 20.0).abs() < 1e-9);
    let mut f = vec![0.0; 6 * model.nodes.len()];
    f[6 * node + 1] = h;
    f[6 * node + 2] = -p;
    f[6 * node + 3] = -p * e; // a downward force at +Y turns the deck about −X
    let u = asm.static_solve(&f).unwrap();
    let mid = model.deck[6];
    let exact = [
        (Quantity::Lateral, u[6 * mid + 1]),
        (Quantity::Torsion, u[6 * mid + 3]),
        (Quantity::Displacement, -u[6 * mid + 2]),
    ];
    // modal forces from the station values [w, w', v, v', θ] of mode n at station k
    let qs: Vec<f64> = (0..b.n_modes())
        .map(|n| {
            let [w, _, v, _, th] = b.deck.station(k, n);
            (h * v - p * (w + e * th)) / (b.omega[n] * b.omega[n])
        })
        .collect();
    for (q, want) in exact {
        let got: f64 = shape(&b, "mid", q)
            .iter()
            .zip(&qs)
            .map(|(r, q)| r * q)
            .sum();
        eprintln!(
            "{}: modal sum {got:.9e}, static solve {want:.9e}",
            q.as_str()
        );
        assert!(
            (got - want).abs() <= 1e-8 * want.abs(),
            "{}: {got} vs {want}",
            q.as_str()
        );
    }
    // signs as documented: the lateral force moves the deck towards +Y, the load at +Y lowers
    // the +Y edge (negative torsion) and deflects the deck downward (positive displacement)
    assert!(exact[0].1 > 0.0 && exact[1].1 < 0.0 && exact[2].1 > 0.0);
}

/// Between stations: the lateral shape is the cubic Hermite of v, v' and the torsion the linear
/// interpolation of θ, written here from the station values.
#[test]
fn torsion_between_stations_interpolates_linearly() {
    let (_, b) = girder(GIRDER);
    let loc = b.deck.locate(21.7).unwrap();
    let (x0, x1) = (b.deck.x[loc.k], b.deck.x[loc.k + 1]);
    let xi = (21.7 - x0) / (x1 - x0);
    let got = shape(&b, "off", Quantity::Torsion);
    for (n, g) in got.iter().enumerate() {
        let (a, c) = (b.deck.station(loc.k, n)[4], b.deck.station(loc.k + 1, n)[4]);
        let want = a + xi * (c - a);
        assert!(
            (g - want).abs() <= 1e-14 * want.abs().max(1e-300),
            "mode {n}"
        );
    }
    // the point lists only torsion; `dflt` keeps displacement and moment, in that order
    let of = |p: &str| -> Vec<Quantity> {
        b.responses
            .iter()
            .filter(|r| r.point == p)
            .map(|r| r.quantity)
            .collect()
    };
    assert_eq!(of("off"), [Quantity::Torsion]);
    assert_eq!(of("dflt"), [Quantity::Displacement, Quantity::Moment]);
    assert_eq!(
        of("mid"),
        [Quantity::Displacement, Quantity::Lateral, Quantity::Torsion]
    );
}

/// Bad `quantity` values are refused naming the key and the accepted names; a lateral point on
/// a planar girder (no lateral DOF) is refused with the fix.
#[test]
fn the_quantity_key_refuses_bad_values_by_name() {
    let bad = |from: &str, to: &str| -> String {
        let text = GIRDER.replace(from, to);
        match Scenario::parse(&text, "responses.toml").and_then(|sc| {
            let b = sc.modal_basis()?;
            sc.check_responses(&b)
        }) {
            Ok(()) => panic!("accepted {to}"),
            Err(e) => format!("{e:#}"),
        }
    };
    let e = bad(r#"quantity = "torsion""#, r#"quantity = "twist""#);
    assert!(
        e.contains("unknown response quantity `twist`") && e.contains("\"torsion\""),
        "{e}"
    );
    let e = bad(r#"quantity = "torsion""#, "quantity = 3");
    assert!(e.contains("`quantity` must be a name or a list"), "{e}");
    let e = bad(
        r#"quantity = "torsion""#,
        r#"quantity = ["torsion", "torsion"]"#,
    );
    assert!(e.contains("lists the quantity `torsion` twice"), "{e}");
    let planar = GIRDER
        .replace(
            "elements_per_span = 12",
            "elements_per_span = 12\nplanar = true",
        )
        .replace("n_modes = 200", "n_modes = 10");
    let e = match Scenario::parse(&planar, "responses.toml").and_then(|sc| {
        let b = sc.modal_basis()?;
        sc.check_responses(&b)
    }) {
        Ok(()) => panic!("a planar lateral point was accepted"),
        Err(e) => format!("{e:#}"),
    };
    assert!(
        e.contains("its lateral is zero in every mode") && e.contains("drop `lateral`"),
        "{e}"
    );
}

/// A 3-D girder of 300 m in wind (seed 001's placeholder deck coefficients, flat-plate
/// derivatives, Sears), first modes 0.4 Hz vertical, 1.0 Hz lateral, 0.8 Hz torsion, ζ = 2 %, and
/// a 1 N force crossing at 1 m/s (a 300 s event). `wvb wind buffeting` and `wvb simulate` read it.
const WINDY: &str = r#"
name = "responses_wind"
[bridge]
response_points = [{ name = "mid", span = "1", x = 150.0, quantity = ["displacement", "lateral", "torsion"] }]
[bridge.girder]
spans = [300.0]
elements_per_span = 20
[bridge.girder.section]
e = 2.1e11
g = 8.0e10
a = 2.0
iy = 50.0
iz = 300.0
j = 5.76
mass_per_length = 20000.0
mass_inertia_per_length = 2.0e6
[bridge.modes]
n_modes = 6
[bridge.damping]
type = "constant"
ratio = 0.02
[solver]
dt = 0.02
resolve_hz = 5.0
[wind]
mean_speed_mps = 25.0
reference_height_m = 60.0
turbulence_intensity_u = 0.1
turbulence_intensity_w = 0.06
coherence_cu = 7.0
coherence_cw = 7.0
dt_s = 0.05
duration_s = 600.0
direction = "+y"
spin_up_s = 100.0
[wind.deck]
model = "lu"
width_m = 20.0
air_density = 1.22
drag_reference = "B"
coefficients = { alpha_deg = [-6.0, 0.0, 6.0], cd = [0.08, 0.08, 0.08], cl = [-0.571238898, -0.10, 0.371238898], cm = [-0.084719755, 0.02, 0.124719755] }
flutter_derivatives = "flat-plate"
admittance = "sears"
[[vehicles]]
name = "probe"
speed = 1.0
[vehicles.model]
kind = "moving_force"
axle_weights = [1.0]
"#;

fn wvb(args: &[&str]) -> std::process::Output {
    let out = Command::new(env!("CARGO_BIN_EXE_wvb"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "wvb {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The wind-only RMS of lateral and torsion (and vertical) at mid-span from `wvb simulate`
/// (time domain, the 300 s event after 100 s of spin-up) against `wvb wind buffeting`
/// (frequency domain, the same record's cells), as docs/wind.md does for the vertical response
/// (Validation, time domain): the mean of σ² over 48 independent records (`--seed 1…48`), its
/// standard error from their scatter, and the difference within 3.5 standard errors (a
/// sampling fluctuation of that size has probability < 5e-4). The standard error must be
/// below 4 %, so a loose pass is impossible. σ² of a record is taken about the mean static wind
/// response (`buffeting.json`'s `mean`, equal to the run's R q̄), not about the record's own
/// mean: 300 s records would lose the variance of the slow gusts. The record's step is 0.05 s:
/// the time domain interpolates the buffeting series linearly between the record's samples,
/// which scales the load power at f by sinc⁴(fΔt) — at Δt = 0.2 s σ came out 1.6 / 6.5 / 3.5 %
/// low (vertical / lateral / torsion, 96 records). At 0.05 s it was still 1.1 / 4.2 / 1.3 % low
/// (400 records, 2.3 / 4.7 / 2.2 standard errors): the run's 405 s record started its band at
/// 1/405 Hz instead of the scenario's 1/600 Hz, losing the slowest u gusts; with the record
/// carrying the scenario's band (tests/aero.rs,
/// `a_runs_record_carries_the_scenarios_band_whatever_its_length`) +0.1 / +0.5 / +0.1 %
/// (standard errors 0.5 / 0.9 / 0.6 %).
#[test]
fn wind_only_rms_of_lateral_and_torsion_match_the_frequency_domain() {
    let dir = tempfile::tempdir().unwrap();
    let scen = dir.path().join("windy.toml");
    std::fs::write(&scen, WINDY).unwrap();
    let s = scen.to_str().unwrap();
    let fd_dir = dir.path().join("fd");
    wvb(&["wind", "buffeting", s, "--out", fd_dir.to_str().unwrap()]);
    let fd = json(&fd_dir.join("buffeting.json"));
    let fd_row = |q: &str| -> (f64, f64) {
        let rows = fd.as_array().unwrap();
        let hits: Vec<_> = rows
            .iter()
            .filter(|r| r["point"] == "mid" && r["quantity"] == q)
            .collect();
        assert_eq!(hits.len(), 1, "one {q} row in buffeting.json");
        (
            hits[0]["mean"].as_f64().unwrap(),
            hits[0]["rms"].as_f64().unwrap(),
        )
    };
    let quantities = ["displacement", "lateral", "torsion"];
    let records = 48;
    let mut var = vec![Vec::new(); 3];
    for seed in 1..=records {
        let out = dir.path().join(format!("td{seed}"));
        wvb(&[
            "simulate",
            s,
            "--seed",
            &seed.to_string(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let summary = json(&out.join("summary.json"));
        for (k, q) in quantities.iter().enumerate() {
            let row = summary
                .as_array()
                .unwrap()
                .iter()
                .find(|r| r["point"] == "mid" && r["quantity"] == *q)
                .unwrap();
            // σ² about the mean static wind response (the same R q̄ in both domains): the
            // record's own mean would take the gusts below 1/300 Hz out of its variance
            let dm = row["wind_mean"].as_f64().unwrap() - fd_row(q).0;
            var[k].push(row["wind_rms"].as_f64().unwrap().powi(2) + dm * dm);
            // (1 + I) of a 1 N force against the wind is meaningless but must not break the
            // summary: a number, or null (NaN) for an exactly zero static peak
            assert!(row["impact_factor"].is_null() || row["impact_factor"].is_f64());
        }
    }
    for (k, q) in quantities.iter().enumerate() {
        let n = records as f64;
        let mean = var[k].iter().sum::<f64>() / n;
        let sd = (var[k].iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let se = 0.5 * sd / n.sqrt() / mean; // relative standard error of σ
        let want = fd_row(q).1;
        let err = mean.sqrt() / want - 1.0;
        eprintln!(
            "{q}: time domain σ {:.5e}, frequency domain {want:.5e} ({err:+.3e}, standard error {se:.2e})",
            mean.sqrt()
        );
        assert!(se < 0.04, "{q}: the records are too short ({se})");
        assert!(err.abs() < 3.5 * se, "{q}: {err} against {se}");
    }
}

/// An exported basis (`bridge::import::to_json`) keeps the lateral and torsion response shapes:
/// imported again, every point and quantity has the same values, to the last bit or two
/// (serde_json's default float parser may round the shortest decimal one ulp off).
#[test]
fn lateral_and_torsion_survive_export_and_import() {
    let (_, b) = girder(&GIRDER.replace("n_modes = 200", "n_modes = 12"));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("basis.json");
    std::fs::write(&path, wvb::bridge::import::to_json(&b).to_string()).unwrap();
    let back = wvb::bridge::import::load(&path, &wvb::bridge::Damping::default()).unwrap();
    for r in &b.responses {
        let got = back
            .response(&r.point, r.quantity)
            .unwrap_or_else(|| panic!("{} {} lost", r.point, r.quantity.as_str()));
        assert!(
            got.values
                .iter()
                .zip(&r.values)
                .all(|(a, b)| (a - b).abs() <= 4.0 * f64::EPSILON * b.abs()),
            "{} {}",
            r.point,
            r.quantity.as_str()
        );
    }
    // import gives every point a displacement (from the deck shapes when the file has none):
    // `off`, exported with torsion only, gains one
    assert_eq!(back.responses.len(), b.responses.len() + 1);
    assert!(back.response("off", Quantity::Displacement).is_some());
}

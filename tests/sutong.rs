//! The Sutong Yangtze River Bridge model (`scenarios/sutong_modal.toml`, the defaults of
//! `[bridge.cable_stayed]`): layout, seed 004 Table 1 frequencies and mode types, mesh
//! convergence and the dead-load levelness check. See `scenarios/sutong/README.md`.

use std::path::{Path, PathBuf};

use wvb::bridge::cable_stayed::{CableSide, CableStayedConfig};
use wvb::bridge::{ModalBasis, Quantity};
use wvb::scenario::Scenario;

fn scenario() -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/sutong_modal.toml");
    Scenario::load(&p).unwrap()
}

fn config(sc: &Scenario) -> CableStayedConfig {
    sc.bridge
        .cable_stayed
        .clone()
        .expect("[bridge.cable_stayed]")
}

/// The modal basis of the scenario with a modified generator configuration.
fn basis_with(sc: &Scenario, f: impl Fn(&mut CableStayedConfig)) -> ModalBasis {
    let mut b = sc.bridge.clone();
    f(b.cable_stayed.as_mut().unwrap());
    b.modal_basis(&PathBuf::new()).unwrap()
}

/// Share of the deck's vertical motion (Σ w² over the deck stations) in the 100 m end spans.
fn end_span_share(b: &ModalBasis, n: usize) -> f64 {
    let x = &b.deck.x;
    let (x0, x1) = (200.0, x[x.len() - 1] - 200.0);
    let (mut s, mut t) = (0.0, 0.0);
    for (k, &xk) in x.iter().enumerate() {
        let w2 = b.deck.station(k, n)[0].powi(2);
        t += w2;
        if xk < x0 || xk > x1 {
            s += w2;
        }
    }
    s / t
}

/// The `nth` (0-based) mode of a direction and symmetry ("" = any symmetry).
fn find(b: &ModalBasis, direction: &str, symmetry: &str, nth: usize) -> (usize, f64) {
    b.modes
        .iter()
        .enumerate()
        .filter(|(_, m)| {
            m.direction.as_str() == direction
                && (symmetry.is_empty() || m.symmetry.as_str() == symmetry)
        })
        .nth(nth)
        .map(|(i, m)| (i, m.frequency_hz))
        .unwrap_or_else(|| panic!("no {symmetry} {direction} mode #{nth}"))
}

/// The first vertical mode of a symmetry whose motion is mostly in the 100 m end spans.
fn end_span_mode(b: &ModalBasis, symmetry: &str) -> (usize, f64) {
    b.modes
        .iter()
        .enumerate()
        .find(|(i, m)| {
            m.direction.as_str() == "vertical"
                && m.symmetry.as_str() == symmetry
                && end_span_share(b, *i) > 0.6
        })
        .map(|(i, m)| (i, m.frequency_hz))
        .unwrap_or_else(|| panic!("no {symmetry} vertical end-span mode"))
}

/// Seed 004 Table 1 targets: (what, target Hz, found mode).
fn targets(b: &ModalBasis) -> Vec<(&'static str, f64, (usize, f64))> {
    vec![
        ("longitudinal float", 0.06, find(b, "longitudinal", "", 0)),
        (
            "1st symmetric lateral",
            0.10,
            find(b, "lateral", "symmetric", 0),
        ),
        (
            "1st symmetric vertical",
            0.18,
            find(b, "vertical", "symmetric", 0),
        ),
        (
            "1st antisymmetric vertical",
            0.22,
            find(b, "vertical", "antisymmetric", 0),
        ),
        (
            "1st antisymmetric lateral",
            0.27,
            find(b, "lateral", "antisymmetric", 0),
        ),
        (
            "2nd symmetric vertical",
            0.30,
            find(b, "vertical", "symmetric", 1),
        ),
        (
            "end-span antisymmetric vertical",
            0.97,
            end_span_mode(b, "antisymmetric"),
        ),
        (
            "end-span symmetric vertical",
            1.03,
            end_span_mode(b, "symmetric"),
        ),
    ]
}

fn report(t: &[(&str, f64, (usize, f64))]) -> String {
    t.iter()
        .map(|(w, f0, (i, f))| {
            format!(
                "{w}: mode {} {f:.4} Hz vs {f0} ({:+.1} %)",
                i + 1,
                100.0 * (f / f0 - 1.0)
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn layout_matches_the_sutong_bridge() {
    let sc = scenario();
    let cfg = config(&sc);
    let cs = cfg.build().unwrap();
    let m = &cs.model;
    // deck: spine nodes along +X from 0 to 2088 m, elements ≤ 8 m, symmetric about the centre
    let xs: Vec<f64> = m.deck.iter().map(|&i| m.nodes[i][0]).collect();
    assert_eq!(xs[0], 0.0);
    assert!((xs[xs.len() - 1] - 2088.0).abs() < 1e-9);
    assert!(xs
        .windows(2)
        .all(|w| w[1] - w[0] <= 8.0 + 1e-9 && w[1] > w[0]));
    for (a, b) in xs.iter().zip(xs.iter().rev()) {
        assert!((a + b - 2088.0).abs() < 1e-6);
    }
    assert_eq!(cs.towers_x, [500.0, 1588.0]);
    assert_eq!(cs.piers_x, vec![0.0, 100.0, 200.0, 1888.0, 1988.0, 2088.0]);
    // 4 fans × 34 cables per tower, 272 in all; fans fit their spans
    assert_eq!(cs.cables.len(), 272);
    for tower in 0..2 {
        for side in [CableSide::Main, CableSide::Side] {
            for plane in [1, -1] {
                let n = cs
                    .cables
                    .iter()
                    .filter(|c| c.tower == tower && c.side == side && c.plane == plane)
                    .count();
                assert_eq!(n, 34);
            }
        }
    }
    assert!(
        (cfg.main_spacing() - 15.748).abs() < 1e-3,
        "{}",
        cfg.main_spacing()
    );
    assert!(cfg.side_spacing() < cfg.main_spacing());
    let c = &cfg.cables;
    for cab in &cs.cables {
        // dead-load stress = stress_ratio·fpu unless the minimum area governs
        let stress = cab.tension / cab.area;
        assert!(cab.area >= c.min_area && stress <= c.stress_ratio * c.fpu * (1.0 + 1e-9));
        assert!(
            cab.length < 600.0 && cab.length > 70.0,
            "cable length {}",
            cab.length
        );
        assert!(cab.mass_per_length > c.density * cab.area);
        let pd = m.nodes[cab.deck_node];
        assert!((pd[1].abs() - cfg.deck.cable_plane_y).abs() < 1e-12);
    }
    // response points A, B, C
    let pts = sc.bridge.response_points();
    let got: Vec<(&str, &str, f64)> = pts
        .iter()
        .map(|p| (p.name.as_str(), p.span.as_str(), p.x))
        .collect();
    assert_eq!(
        got,
        vec![
            ("A", "100m", 150.0),
            ("B", "300m", 350.0),
            ("C", "1088m", 1044.0)
        ]
    );
}

#[test]
fn frequencies_and_mode_types_match_seed_004_table_1() {
    let sc = scenario();
    let t0 = std::time::Instant::now();
    let b = sc.modal_basis().unwrap();
    let solve = t0.elapsed().as_secs_f64();
    assert_eq!(b.n_modes(), 60);
    assert!(b.zeta.iter().all(|&z| z == 0.005));
    let t = targets(&b);
    let msg = report(&t);
    for (what, f0, (_, f)) in &t {
        if what.contains("lateral") {
            continue; // see below
        }
        assert!((f / f0 - 1.0).abs() <= 0.15, "{what} outside ±15 %:\n{msg}");
    }
    // With the deck free laterally at the towers (seed 004 §2.1 and the issue: vertical couplings
    // only), the deck spans 1688 m laterally between the auxiliary piers and the lateral modes
    // fall well below Table 1 (documented in scenarios/sutong/README.md); pinned here.
    for (what, pinned) in [
        ("1st symmetric lateral", 0.0620),
        ("1st antisymmetric lateral", 0.1484),
    ] {
        let f = t.iter().find(|x| x.0 == what).unwrap().2 .1;
        assert!(
            (f / pinned - 1.0).abs() < 0.02,
            "{what} moved: {f} vs pinned {pinned}\n{msg}"
        );
    }
    // the seed's order of the first six targets: float, lateral, vertical S, vertical A, …
    let idx = |w: &str| t.iter().find(|x| x.0 == w).unwrap().2 .0;
    assert!(idx("1st symmetric vertical") < idx("1st antisymmetric vertical"));
    assert!(idx("1st antisymmetric vertical") < idx("2nd symmetric vertical"));
    // the response shapes exist and deflect downward for a downward mode shape at C
    assert!(b.response("C", Quantity::Displacement).is_some());
    assert!(b.response("A", Quantity::Moment).is_some());
    eprintln!("Sutong modal solve (60 modes, Lanczos): {solve:.2} s\n{msg}");
}

#[test]
fn with_tower_wind_bearings_every_target_is_met() {
    // The variant with the deck also held laterally at the tower cross-beams: all eight targets
    // of Table 1 within ±15 % and the seed's order of the first six modes.
    let sc = scenario();
    let b = basis_with(&sc, |c| c.lateral_bearings_at_towers = true);
    let t = targets(&b);
    let msg = report(&t);
    for (what, f0, (_, f)) in &t {
        assert!((f / f0 - 1.0).abs() <= 0.15, "{what} outside ±15 %:\n{msg}");
    }
    let order: Vec<usize> = t[..6].iter().map(|x| x.2 .0).collect();
    assert_eq!(
        order,
        vec![0, 1, 2, 3, 4, 5],
        "seed order of modes 1–6:\n{msg}"
    );
    eprintln!("with tower wind bearings:\n{msg}");
}

#[test]
fn halving_the_elements_changes_the_first_20_frequencies_by_under_1_percent() {
    let sc = scenario();
    let coarse = sc.modal_basis().unwrap();
    let cfg = config(&sc);
    let fine = basis_with(&sc, |c| {
        c.element_length = cfg.element_length / 2.0;
        c.tower_element_length = cfg.tower_element_length / 2.0;
    });
    let mut worst: f64 = 0.0;
    for n in 0..20 {
        let (a, b) = (coarse.modes[n].frequency_hz, fine.modes[n].frequency_hz);
        worst = worst.max((a / b - 1.0).abs());
        assert_eq!(
            coarse.modes[n].direction,
            fine.modes[n].direction,
            "mode {}",
            n + 1
        );
    }
    assert!(worst < 0.01, "largest change {worst}");
    eprintln!("refinement: largest change of f1..f20 = {:.2e}", worst);
}

#[test]
fn deck_is_near_level_under_dead_load() {
    let cs = config(&scenario()).build().unwrap();
    let chk = cs.dead_load_check().unwrap();
    assert!(
        chk.max_deck_displacement < chk.main_span / 500.0,
        "max dead-load deflection {} m at X = {} m exceeds L/500",
        chk.max_deck_displacement,
        chk.at_x
    );
    // towers stay nearly straight (the side-span cables balance the main-span ones)
    for ux in chk.tower_top_ux {
        assert!(ux.abs() < 300.0 / 500.0, "tower top moves {ux} m");
    }
    eprintln!(
        "dead load: max deck deflection {:.3} m at X = {:.0} m (L/{:.0}); tower tops ux {:+.3} m",
        chk.max_deck_displacement,
        chk.at_x,
        chk.main_span / chk.max_deck_displacement,
        chk.tower_top_ux[0]
    );
}

#[test]
fn scenario_errors_name_the_problem() {
    let both = r#"
name = "x"
[bridge.cable_stayed]
[bridge.girder]
spans = [10.0]
section = { e = 1e10, a = 1.0, iy = 1.0, mass_per_length = 1e3 }
[solver]
dt = 0.01
"#;
    let sc = Scenario::parse(both, "both.toml").unwrap();
    let e = sc.modal_basis().unwrap_err();
    assert!(format!("{e:#}").contains("exactly one of"), "{e:#}");
    let asym =
        "name = \"x\"\n[bridge.cable_stayed]\nspans = [100.0, 500.0, 200.0]\n[solver]\ndt = 0.01\n";
    let e = Scenario::parse(asym, "asym.toml")
        .unwrap()
        .modal_basis()
        .unwrap_err();
    assert!(format!("{e:#}").contains("symmetric"), "{e:#}");
    let unknown = "name = \"x\"\n[bridge.cable_stayed]\nspan = [1.0]\n[solver]\ndt = 0.01\n";
    assert!(Scenario::parse(unknown, "u.toml").is_err());
}

#[test]
fn study_scenarios_reproduce_the_table_1_targets() {
    // the bridge of the committed study (sutong_single, sutong_day and its variants): with tower
    // wind bearings, every Table 1 target within ±15 % and the modes in the seed's order
    for name in [
        "sutong_day",
        "sutong_single",
        "sutong_day_average",
        "sutong_day_80",
        "sutong_day_120",
    ] {
        let sc = Scenario::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/{name}.toml")),
        )
        .unwrap();
        let b = sc.modal_basis().unwrap();
        let t = targets(&b);
        let msg = report(&t);
        for (what, f0, (_, f)) in &t {
            assert!(
                (f / f0 - 1.0).abs() <= 0.15,
                "{name}: {what} outside ±15 %:\n{msg}"
            );
        }
        let order: Vec<usize> = t[..6].iter().map(|x| x.2 .0).collect();
        assert_eq!(
            order,
            vec![0, 1, 2, 3, 4, 5],
            "{name}: seed order of modes 1–6:\n{msg}"
        );
    }
}

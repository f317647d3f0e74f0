//! The suspension-bridge generator and its Great Belt East defaults (`scenarios/great_belt_modal.toml`,
//! `[bridge.suspension]`): seed 001's first frequencies identified by mode shape, the cable
//! elements against cable theory, the found dead-load state, mesh convergence. See
//! `scenarios/great_belt/README.md`.

use std::path::{Path, PathBuf};

use wvb::bridge::model::{Element, FeModel};
use wvb::bridge::suspension::SuspensionConfig;
use wvb::bridge::{ModalBasis, Quantity};
use wvb::scenario::Scenario;
use wvb::shared::GRAVITY as G;

fn scenario() -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/great_belt_modal.toml");
    Scenario::load(&p).unwrap()
}

fn config(sc: &Scenario) -> SuspensionConfig {
    sc.bridge.suspension.clone().expect("[bridge.suspension]")
}

/// The modal basis of the scenario with a modified generator configuration and mode count.
fn basis_with(sc: &Scenario, n_modes: usize, f: impl Fn(&mut SuspensionConfig)) -> ModalBasis {
    let mut b = sc.bridge.clone();
    b.modes.n_modes = n_modes;
    f(b.suspension.as_mut().unwrap());
    b.modal_basis(&PathBuf::new()).unwrap()
}

/// The first mode of a direction and symmetry: (index, Hz).
fn first(b: &ModalBasis, direction: &str, symmetry: &str) -> (usize, f64) {
    b.modes
        .iter()
        .enumerate()
        .find(|(_, m)| m.direction.as_str() == direction && m.symmetry.as_str() == symmetry)
        .map(|(i, m)| (i, m.frequency_hz))
        .unwrap_or_else(|| panic!("no {symmetry} {direction} mode in {} modes", b.n_modes()))
}

#[test]
fn layout_matches_the_great_belt_east_bridge() {
    let sc = scenario();
    let cfg = config(&sc);
    let s = cfg.build().unwrap();
    let m = &s.model;
    let xs: Vec<f64> = m.deck.iter().map(|&i| m.nodes[i][0]).collect();
    assert_eq!(xs[0], 0.0);
    assert!((xs[xs.len() - 1] - 2694.0).abs() < 1e-9);
    assert!(xs
        .windows(2)
        .all(|w| w[1] > w[0] && w[1] - w[0] <= cfg.element_length + 1e-9));
    for (a, b) in xs.iter().zip(xs.iter().rev()) {
        assert!((a + b - 2694.0).abs() < 1e-6, "deck mesh not symmetric");
    }
    assert_eq!(s.towers_x, [535.0, 2159.0]);
    // 212 hangers (the published count): 2 planes × (66 main-span + 2 × 20 side-span), 24 m apart
    assert_eq!(s.hangers.len(), 212);
    let left: Vec<f64> = s
        .hangers
        .iter()
        .filter(|h| h.plane == 1)
        .map(|h| h.x)
        .collect();
    let main = left.iter().filter(|&&x| x > 535.0 && x < 2159.0).count();
    assert_eq!(main, 66);
    for w in left.windows(2) {
        let gap = w[1] - w[0];
        // 24 m everywhere except across a pylon (32 m to each side of it)
        assert!(
            (gap - 24.0).abs() < 1e-9 || (gap - 64.0).abs() < 1e-9,
            "gap {gap}"
        );
    }
    for h in &s.hangers {
        assert!(
            h.length >= 1.0 && h.length < 184.0,
            "hanger length {}",
            h.length
        );
        let p = m.nodes[h.deck_node];
        assert!((p[1].abs() - 13.5).abs() < 1e-12 && p[2] == 0.0);
    }
    // response points: mid-spans of the three spans
    let pts = sc.bridge.response_points();
    let got: Vec<(&str, &str, f64)> = pts
        .iter()
        .map(|p| (p.name.as_str(), p.span.as_str(), p.x))
        .collect();
    assert_eq!(
        got,
        vec![
            ("side1_mid", "535m", 267.5),
            ("main_mid", "1624m", 1347.0),
            ("side2_mid", "535m", 2426.5)
        ]
    );
}

#[test]
fn first_frequencies_match_seed_001_by_mode_shape() {
    // Seed 001 gives the first lateral, vertical and torsional frequencies: 0.052, 0.100, 0.278 Hz.
    let sc = scenario();
    let t0 = std::time::Instant::now();
    let b = sc.modal_basis().unwrap();
    let solve = t0.elapsed().as_secs_f64();
    assert_eq!(b.n_modes(), 22);
    assert!(b.zeta.iter().all(|&z| z == 0.005));
    let rows = [
        ("lateral", "symmetric", 0.052),
        ("lateral", "antisymmetric", 0.052),
        ("vertical", "symmetric", 0.100),
        ("vertical", "antisymmetric", 0.100),
        ("torsion", "symmetric", 0.278),
        ("torsion", "antisymmetric", 0.278),
    ];
    let found: Vec<(usize, f64)> = rows
        .iter()
        .map(|(d, s, _)| {
            if *d == "torsion" && *s == "antisymmetric" {
                // the 22 modes stop just below it: look a few modes further
                first(&basis_with(&sc, 26, |_| {}), d, s)
            } else {
                first(&b, d, s)
            }
        })
        .collect();
    let msg: String = rows
        .iter()
        .zip(&found)
        .map(|((d, s, f0), (i, f))| {
            format!(
                "first {s} {d}: mode {} {f:.4} Hz vs {f0} ({:+.1} %)\n",
                i + 1,
                100.0 * (f / f0 - 1.0)
            )
        })
        .collect();
    for ((d, s, f0), (_, f)) in rows.iter().zip(&found) {
        if *d == "lateral" && *s == "antisymmetric" {
            continue; // see below
        }
        assert!(
            (f / f0 - 1.0).abs() <= 0.15,
            "{s} {d} outside ±15 %:\n{msg}"
        );
    }
    // The seed's lateral value is the first lateral mode: the symmetric one, and mode 1. The
    // antisymmetric lateral mode bends the main span in two half-waves (cable-tension term ×4,
    // deck bending ×16), so it sits at 2–2.6 times the first; pinned (±2 %).
    let (sl, al) = (found[0], found[1]);
    assert_eq!(
        sl.0, 0,
        "the first mode is the symmetric lateral one:\n{msg}"
    );
    let ratio = al.1 / sl.1;
    assert!(
        ratio > 2.0 && ratio < 2.6,
        "lateral A/S ratio {ratio}\n{msg}"
    );
    assert!(
        (al.1 / 0.1188 - 1.0).abs() < 0.02,
        "antisymmetric lateral moved\n{msg}"
    );
    // response shapes exist at the three mid-spans (vertical deflection and moment)
    for p in ["side1_mid", "main_mid", "side2_mid"] {
        assert!(b.response(p, Quantity::Displacement).is_some());
        assert!(b.response(p, Quantity::Moment).is_some());
    }
    eprintln!("Great Belt modal solve (22 modes, Lanczos): {solve:.2} s\n{msg}");
}

#[test]
fn taut_string_and_sagging_cable_match_cable_theory() {
    // One cable of truss elements, pinned at both ends, nodes uniformly spaced in X on the
    // parabola of a uniform load per horizontal length. Each element carries its tension's
    // geometric stiffness (T/l)(I − eeᵀ) and EA/l eeᵀ in the cable's equilibrium geometry: the
    // discrete linearised cable, in which a point load P is carried by the change of the cable's
    // shape and by the extra horizontal tension h that its elastic stretch allows. The closed
    // form is Irvine's linear theory with λ² = (wL/H)² L/(H L_e/EA):
    //   h = w P a(L−a)/(2H²) · EA/(L_e (1 + λ²/12)),  δ(a) = P a(L−a)/(H L) − (h w/H²) a(L−a)/2.
    // The taut string δ = P a(L−a)/(H L) is its λ² → 0 limit (a straight cable cannot be
    // stretched by a transverse load to first order), which the same elements must reproduce
    // exactly. Irvine's theory is a flat-sag theory: it drops terms of relative order (d/L)²,
    // which the elements keep (each has its true inclination), so the two differ by ≈ 4 (d/L)²
    // (5 % at the Great Belt's 1:9) and must agree better and better, to second order, as the sag
    // flattens at fixed λ² (Great Belt's ≈ 300: EA scaled with (L/d)²).
    let (l, h, ea0, p) = (1624.0_f64, 2.05e8_f64, 0.4239 * 2.0e11, 1.0e6);
    let cable = |n: usize, sag: f64, ea: f64| -> FeModel {
        let w = 8.0 * h * sag / (l * l);
        let mut m = FeModel::default();
        for i in 0..=n {
            let x = l * i as f64 / n as f64;
            m.nodes.push([x, 0.0, -(w / (2.0 * h)) * x * (l - x)]);
            let end = i == 0 || i == n;
            m.supports.push((i, [end, end, end, true, true, true]));
        }
        for i in 0..n {
            let (a, b) = (m.nodes[i], m.nodes[i + 1]);
            let len = ((b[0] - a[0]).powi(2) + (b[2] - a[2]).powi(2)).sqrt();
            m.elements.push(Element::Truss {
                nodes: [i, i + 1],
                e: ea,
                a: 1.0,
                mass_per_length: 0.0,
                tension: h * len / (b[0] - a[0]),
                ernst: false,
            });
        }
        m
    };
    let deflection = |m: &FeModel, k: usize| -> f64 {
        let mut f = vec![0.0; m.n_dof()];
        f[6 * k + 2] = -p;
        -m.static_displacements(&f).unwrap()[6 * k + 2]
    };
    // taut string: exact at every load position
    let n = 64;
    let m = cable(n, 0.0, ea0);
    for k in [1, 16, 32, 50] {
        let a = l * k as f64 / n as f64;
        let exact = p * a * (l - a) / (h * l);
        let got = deflection(&m, k);
        assert!(
            (got / exact - 1.0).abs() < 1e-12,
            "taut string at a = {a}: {got} vs {exact}"
        );
    }
    let irvine = |a: f64, sag: f64, ea: f64| -> (f64, f64) {
        let w = 8.0 * h * sag / (l * l);
        // L_e = ∫(ds/dx)³ dx of the parabola, Simpson's rule on 2000 panels
        let ds3 = |x: f64| (1.0 + ((w / h) * (l / 2.0 - x)).powi(2)).powf(1.5);
        let np = 2000;
        let le = (0..=np)
            .map(|i| {
                let c = match i {
                    0 => 1.0,
                    i if i == np => 1.0,
                    i if i % 2 == 1 => 4.0,
                    _ => 2.0,
                };
                c * ds3(l * i as f64 / np as f64)
            })
            .sum::<f64>()
            * l
            / (3.0 * np as f64);
        let lambda2 = (w * l / h).powi(2) * l / (h * le / ea);
        let dh = w * p * a * (l - a) / (2.0 * h * h) * ea / (le * (1.0 + lambda2 / 12.0));
        (
            p * a * (l - a) / (h * l) - dh * w / (h * h) * a * (l - a) / 2.0,
            lambda2,
        )
    };
    let n = 256;
    for frac in [0.25, 0.5] {
        let (k, a) = ((n as f64 * frac) as usize, l * frac);
        let mut errors = vec![];
        for halvings in 0..4 {
            let sag = 180.0 / 2f64.powi(halvings);
            let ea = ea0 * 4f64.powi(halvings);
            let (exact, lambda2) = irvine(a, sag, ea);
            let got = deflection(&cable(n, sag, ea), k);
            let string = p * a * (l - a) / (h * l);
            // the taut string is far off at λ² ≈ 300: the comparison discriminates
            assert!(
                string / exact > 1.3,
                "λ² = {lambda2}: string {string} vs {exact}"
            );
            eprintln!(
                "a = {a}, sag L/{:.0}, λ² = {lambda2:.0}: FE {got:.6e} m, Irvine {exact:.6e} m ({:+.2e}), taut string {string:.4e} m",
                l / sag,
                got / exact - 1.0
            );
            errors.push((got / exact - 1.0).abs());
        }
        assert!(errors[0] < 0.06, "a = {a}: FE vs Irvine at 1:9 {errors:?}");
        for w in errors.windows(2) {
            let r = w[0] / w[1];
            assert!(
                (3.3..4.7).contains(&r),
                "a = {a}: not second order in d/L: {errors:?}"
            );
        }
        assert!(
            errors[3] < 1.5e-3,
            "a = {a}: FE vs Irvine at 1:72 {errors:?}"
        );
    }
}

#[test]
fn the_found_geometry_is_in_equilibrium_under_its_dead_load() {
    let cfg = config(&scenario());
    let s = cfg.build().unwrap();
    let chk = s.dead_load_check().unwrap();
    // the form finding: every free cable node balanced (round-off of forces ~1e8 N), and the sag
    // is the requested one
    assert!(
        chk.cable_residual < 1e-10,
        "cable residual {}",
        chk.cable_residual
    );
    assert!(
        (chk.sag - cfg.sag).abs() < 1e-9 * cfg.sag,
        "sag {}",
        chk.sag
    );
    // balanced saddles: the side-span cable has the main span's horizontal tension
    let m = &s.model;
    for ti in 0..2 {
        let saddle = s.saddle_nodes[ti][0];
        let mut fx = 0.0;
        for e in &m.elements {
            if let Element::Truss { nodes, tension, .. } = e {
                if nodes[1] == saddle || nodes[0] == saddle {
                    let other = if nodes[0] == saddle {
                        nodes[1]
                    } else {
                        nodes[0]
                    };
                    let (p, q) = (m.nodes[saddle], m.nodes[other]);
                    let d = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2))
                        .sqrt();
                    fx += tension * (q[0] - p[0]) / d;
                }
            }
        }
        assert!(
            fx.abs() < 1e-9 * s.cable_h,
            "pylon {ti}: horizontal imbalance {fx} N"
        );
    }
    // What is left unbalanced in the linear dead-load solve is carried elastically by the pylons
    // (their weight and the saddle forces shorten the legs) and the deck between hangers. The
    // saddle drop is the legs' shortening ∫N dz/(EA) (closed form below, within 3 %: the legs are
    // inclined by 1.7° and the cross-beams and deck bearings carry a little of the leg force); the deck follows the saddles, its sag growing as
    // the saddles also move inwards, so its largest dead-load movement stays within 3 × the
    // saddle drop and within L/5000.
    let t = &cfg.tower;
    let leg = t
        .leg
        .section(t.e, t.e / (2.0 * (1.0 + t.poisson)), t.density);
    let saddle = s.saddle_nodes[0][0];
    let mut n_top = 0.0; // the main cables' pull and half their weight on the saddle (N)
    for e in &m.elements {
        if let Element::Truss {
            nodes,
            tension,
            mass_per_length,
            ..
        } = e
        {
            if nodes.contains(&saddle) {
                let (p, q) = (m.nodes[nodes[0]], m.nodes[nodes[1]]);
                let d =
                    ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2)).sqrt();
                n_top += tension * (q[2] - p[2]).abs() / d + mass_per_length * G * d / 2.0;
            }
        }
    }
    let h_leg = t.top_z - t.base_z;
    let w_leg = leg.mass_per_length * G;
    let w_cb = t.crossbeam.section(t.e, t.e, t.density).mass_per_length * G;
    let leg_y = |z: f64| t.base_y + (cfg.deck.cable_plane_y - t.base_y) * (z - t.base_z) / h_leg;
    // N(z) = n_top + leg weight above z + half of each cross-beam above z
    let mut shortening = (n_top * h_leg + w_leg * h_leg * h_leg / 2.0) / (t.e * leg.a);
    for &zc in &t.crossbeams_z {
        shortening += w_cb * leg_y(zc) * (zc - t.base_z) / (t.e * leg.a);
    }
    assert!(
        (-chk.saddle_uz / shortening - 1.0).abs() < 0.03,
        "saddle drop {} m vs leg shortening {shortening} m",
        chk.saddle_uz
    );
    assert!(
        chk.max_deck_displacement < 3.0 * chk.saddle_uz.abs()
            && chk.max_deck_displacement < chk.main_span / 5000.0,
        "deck moves {} m at X = {} m (saddle drop {} m)",
        chk.max_deck_displacement,
        chk.at_x,
        chk.saddle_uz
    );
    eprintln!(
        "dead load: cable residual {:.1e} H, sag {} m, saddle drop {:.4} m (legs {shortening:.4} m), saddles ux {:+.4} m, deck {:.3} m at X = {} m (L/{:.0}); H = {:.4e} N, {} iterations",
        chk.cable_residual,
        chk.sag,
        chk.saddle_uz,
        chk.saddle_ux[0],
        chk.uz_at_max,
        chk.at_x,
        chk.main_span / chk.max_deck_displacement,
        s.cable_h,
        s.form_iterations
    );
}

#[test]
fn halving_the_elements_changes_the_first_20_frequencies_by_under_half_a_percent() {
    let sc = scenario();
    let cfg = config(&sc);
    let coarse = basis_with(&sc, 20, |_| {});
    let fine = basis_with(&sc, 20, |c| {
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
    assert!(worst < 0.005, "largest change {worst}");
    eprintln!("refinement: largest change of f1..f20 = {worst:.2e}");
}

#[test]
fn scenario_errors_name_the_problem() {
    let bad = |body: &str| -> String {
        let text = format!("name = \"x\"\n[bridge.suspension]\n{body}\n[solver]\ndt = 0.01\n");
        match Scenario::parse(&text, "bad.toml") {
            Err(e) => format!("{e:#}"),
            Ok(sc) => format!("{:#}", sc.modal_basis().unwrap_err()),
        }
    };
    assert!(bad("spans = [500.0, 1600.0, 400.0]").contains("symmetric"));
    assert!(bad("spans = [1600.0]").contains("three spans"));
    assert!(bad("sag = 200.0").contains("bridge.suspension.sag"));
    assert!(bad("sag = -1.0").contains("bridge.suspension.sag"));
    assert!(bad("[bridge.suspension.hangers]\nspacing = 0.0").contains("hangers.spacing"));
    assert!(bad("[bridge.suspension.cables]\nanchor_z = -200.0").contains("passes"));
    assert!(bad("span = [1.0]").contains("span"));
}

#[test]
fn wvb_modal_prints_the_great_belt_table() {
    let out = tempfile::tempdir().unwrap();
    let scen = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/great_belt_modal.toml");
    let t0 = std::time::Instant::now();
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_wvb"))
        .args(["modal", scen.to_str().unwrap(), "--out"])
        .arg(out.path())
        .output()
        .unwrap();
    let wall = t0.elapsed().as_secs_f64();
    let text = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    // 22 mode rows; mode 1 the symmetric lateral one, the symmetric torsion mode among them
    let rows: Vec<&str> = text
        .lines()
        .filter(|l| l.trim_start().starts_with(|c: char| c.is_ascii_digit()))
        .collect();
    assert_eq!(rows.len(), 22, "{text}");
    assert!(rows[0].ends_with("symmetric lateral"), "{text}");
    assert!(
        rows.iter().any(|r| r.ends_with("symmetric torsion")),
        "{text}"
    );
    assert!(out.path().join("modes.parquet").exists());
    eprintln!("wvb modal scenarios/great_belt_modal.toml: {wall:.2} s wall\n{text}");
}

/// `[bridge.modes] min_deck_fraction = 0.4`: the lowest 22 modes with at least 40 % of their
/// kinetic energy in the deck, against a plain solve of 88 modes filtered here by their deck
/// share. Of the plain first 22, the ten cable and pylon lateral modes named in
/// scenarios/great_belt/README.md §3 (8–11, 13, 14, 16, 17, 19, 20) have deck shares ≤ 0.34 and
/// drop out; the deck's vertical and lateral modes have 0.60–0.85 and its torsion 0.47 (the
/// cables follow the deck edges), so 0.4 separates them, and the antisymmetric torsion
/// (0.279 Hz, plain mode 24) comes in. Without the key the basis is the plain one; bad values
/// are refused by name.
#[test]
fn min_deck_fraction_keeps_the_deck_modes_and_brings_in_the_antisymmetric_torsion() {
    use wvb::bridge::eigen::{self, EigenRequest};
    let sc = scenario();
    let mut bridge = sc.bridge.clone();
    bridge.modes.n_modes = 22;
    let plain = bridge.modal_basis(&PathBuf::new()).unwrap();
    let model = bridge.fe_model().unwrap().unwrap();
    let asm = model.assemble().unwrap();
    let req = EigenRequest {
        n_modes: 88,
        f_max_hz: None,
        method: bridge.modes.method,
    };
    let eig = eigen::solve(&asm, &req).unwrap();
    let share = wvb::bridge::modal::deck_energy_fractions(&model, &asm, &eig);
    let cables = [8, 9, 10, 11, 13, 14, 16, 17, 19, 20];
    for (k, m) in plain.modes.iter().enumerate() {
        assert_eq!(
            share[k] < 0.4,
            cables.contains(&(k + 1)),
            "plain mode {}",
            k + 1
        );
        eprintln!(
            "plain mode {:>2}: {:.4} Hz {:<9} {:<13} deck share {:.3}",
            k + 1,
            m.frequency_hz,
            m.direction.as_str(),
            m.symmetry.as_str(),
            share[k]
        );
    }
    bridge.modes.min_deck_fraction = Some(0.4);
    let sel = bridge.modal_basis(&PathBuf::new()).unwrap();
    let want: Vec<f64> = (0..share.len())
        .filter(|&k| share[k] >= 0.4)
        .take(22)
        .map(|k| eig.omega2[k].sqrt())
        .collect();
    assert_eq!(sel.omega, want);
    let torsion = |b: &ModalBasis, sym: &str| {
        b.modes
            .iter()
            .filter(|m| m.direction.as_str() == "torsion" && m.symmetry.as_str() == sym)
            .map(|m| m.frequency_hz)
            .collect::<Vec<_>>()
    };
    assert!(torsion(&plain, "antisymmetric").is_empty());
    let anti = torsion(&sel, "antisymmetric");
    assert!(
        anti.iter().any(|f| (f - 0.2791).abs() < 5e-4),
        "antisymmetric torsion: {anti:?}"
    );
    let lateral = |b: &ModalBasis| {
        b.modes
            .iter()
            .filter(|m| m.direction.as_str() == "lateral")
            .count()
    };
    for m in &sel.modes {
        eprintln!(
            "selected: {:.4} Hz {:<9} {}",
            m.frequency_hz,
            m.direction.as_str(),
            m.symmetry.as_str()
        );
    }
    eprintln!(
        "lateral modes: {} plain, {} selected",
        lateral(&plain),
        lateral(&sel)
    );
    assert!(lateral(&sel) < lateral(&plain));
    // the key absent: the plain basis, bit for bit
    bridge.modes.min_deck_fraction = None;
    assert_eq!(
        bridge.modal_basis(&PathBuf::new()).unwrap().omega,
        plain.omega
    );
    for bad in [0.0, 1.0, -0.2, f64::NAN] {
        bridge.modes.min_deck_fraction = Some(bad);
        let e = format!("{:#}", bridge.modal_basis(&PathBuf::new()).unwrap_err());
        assert!(e.contains("bridge.modes.min_deck_fraction"), "{e}");
    }
    bridge.modes.min_deck_fraction = Some(0.999);
    let e = format!("{:#}", bridge.modal_basis(&PathBuf::new()).unwrap_err());
    assert!(e.contains("lower min_deck_fraction or n_modes"), "{e}");
}

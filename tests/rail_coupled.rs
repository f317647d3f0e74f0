//! Issue 15 part 2 (docs/rail.md §Validation): the `[track]` table and `wvb field track`, the
//! rail car coupled to the deck (`solver::rail`) and `[[trains]]` in `wvb simulate`.

#![allow(clippy::needless_range_loop)] // the tests index several records in step

mod common;

use wvb::field::track::{
    psd_estimate, TrackConfig, TrackPlan, TrackSpectrumKind, HANN_BIN_INFLATION,
};
use wvb::output::table::read_parquet;

// ---------------------------------------------------------------------------------------------
// Track irregularity: `[track]` and `wvb field track`
// ---------------------------------------------------------------------------------------------

/// The averaged periodogram of one long realisation against the target spectrum, per octave
/// band, all four components, FRA class 6 and German high disturbance.
///
/// Statistical error of the estimator: K non-overlapping Hann segments, M lines in the band.
/// Each line of a Gaussian record is the mean of K independent χ²₂/2 variables (relative
/// variance 1/K); adjacent Hann lines correlate (`HANN_BIN_INFLATION` = 1.944), so the band
/// mean has the relative standard error σ = √(1.944/(K·M)). The test allows 4σ (a false alarm
/// once in ~16 000 bands) plus the window's bias: the band starts at 2·n_min, 26 lines above the
/// segment's first, where the Hann leakage of an Ω⁻⁴ spectrum and its smoothing bias
/// (≈ ½ S''/S·Δn², < 0.5 % at 26 lines) stay below 1 %.
#[test]
fn long_track_psd_matches_the_target_within_the_estimators_error() {
    for (spectrum, seed) in [
        (TrackSpectrumKind::Fra, 3u64),
        (TrackSpectrumKind::GermanHigh, 11),
    ] {
        let cfg = TrackConfig {
            spectrum,
            approach_m: 0.0,
            ..TrackConfig::default()
        };
        let seg = 16_384; // 4096 m: 13.4 wavelengths of the longest (304.8 m)
        let k = 96;
        let length = (k * seg) as f64 * cfg.dx;
        let plan = TrackPlan::new(&cfg, 0.0, length).unwrap();
        let comps = plan.components(seed);
        let spectra = cfg.spectra().unwrap();
        let mut worst: f64 = 0.0;
        for (c, x) in comps.iter().enumerate() {
            let est = psd_estimate(x, cfg.dx, seg).unwrap();
            assert_eq!(est.segments, k);
            let target = spectra.components()[c];
            let mut lo = 2.0 * cfg.n_min;
            while lo * 2.0 <= cfg.n_max {
                let hi = lo * 2.0;
                let idx: Vec<usize> = (0..est.n.len())
                    .filter(|&i| est.n[i] >= lo && est.n[i] < hi)
                    .collect();
                let m = idx.len() as f64;
                let e: f64 = idx.iter().map(|&i| est.psd[i]).sum::<f64>() / m;
                let t: f64 = idx.iter().map(|&i| target.psd(est.n[i])).sum::<f64>() / m;
                let sigma = (HANN_BIN_INFLATION / (k as f64 * m)).sqrt();
                let err = e / t - 1.0;
                worst = worst.max(err.abs() / sigma);
                assert!(
                    err.abs() < 4.0 * sigma + 0.01,
                    "{spectrum:?} component {c} band {lo:.4}–{hi:.4}: estimate/target − 1 = {err:.4}, σ = {sigma:.4}"
                );
                lo = hi;
            }
        }
        eprintln!("{spectrum:?}: worst band error {worst:.2} σ");
        assert!(worst > 0.0);
    }
}

#[test]
fn track_is_deterministic_in_the_seed() {
    let cfg = TrackConfig::default();
    let plan = TrackPlan::new(&cfg, 0.0, 500.0).unwrap();
    let a = plan.components(7);
    let b = TrackPlan::new(&cfg, 0.0, 500.0).unwrap().components(7);
    assert_eq!(a, b);
    let c = plan.components(8);
    assert_ne!(a[0], c[0]);
}

#[test]
fn field_track_writes_the_rails_and_their_psds() {
    let dir = common::tmp_dir("field-track");
    let sc = common::repo("scenarios/rail_girder.toml");
    let run = |out: &std::path::Path, seed: &str| {
        common::ok(common::wvb().args([
            "field",
            "track",
            sc.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--seed",
            seed,
        ]))
    };
    run(&dir.join("a"), "5");
    run(&dir.join("b"), "5");
    for f in [
        "track.parquet",
        "track_psd.parquet",
        "track_psd.png",
        "track_psd.svg",
    ] {
        assert!(dir.join("a").join(f).is_file(), "{f}");
    }
    let t = read_parquet(&dir.join("a/track.parquet")).unwrap();
    let tb = read_parquet(&dir.join("b/track.parquet")).unwrap();
    common::assert_same(&t, &tb, "the same seed");
    // the library's realisation over the approach (100 m), the deck (40 m) and the run-out
    let scenario = wvb::scenario::Scenario::load(&sc).unwrap();
    let cfg = scenario.track.clone().unwrap();
    let plan = TrackPlan::new(&cfg, 0.0, 40.0 + wvb::scenario::track::RUN_OUT_M).unwrap();
    let comps = plan.components(wvb::shared::seed::derive(5, wvb::shared::seed::TRACK, 0));
    let x = t.f64s("x_m").unwrap();
    assert_eq!(x.len(), comps[0].len());
    assert!((x[0] + 100.0).abs() < 1e-12 && (x[x.len() - 1] - 70.0).abs() < 1e-9);
    for (name, c) in ["profile_m", "cross_level_m", "alignment_m", "gauge_m"]
        .iter()
        .zip(&comps)
    {
        assert_eq!(t.f64s(name).unwrap(), &c[..], "{name}");
    }
    let zl = t.f64s("z_left_m").unwrap();
    let zr = t.f64s("z_right_m").unwrap();
    let yl = t.f64s("y_left_m").unwrap();
    let yr = t.f64s("y_right_m").unwrap();
    for i in 0..x.len() {
        assert!((zl[i] - (comps[0][i] + 0.5 * comps[1][i])).abs() < 1e-15);
        assert!((zr[i] - (comps[0][i] - 0.5 * comps[1][i])).abs() < 1e-15);
        assert!((yl[i] - (comps[2][i] + 0.5 * comps[3][i])).abs() < 1e-15);
        assert!((yr[i] - (comps[2][i] - 0.5 * comps[3][i])).abs() < 1e-15);
    }
    let p = read_parquet(&dir.join("a/track_psd.parquet")).unwrap();
    for col in ["n_cpm", "psd_m2_per_cpm", "target_m2_per_cpm"] {
        assert!(p
            .f64s(col)
            .unwrap()
            .iter()
            .all(|v| v.is_finite() && *v >= 0.0));
    }
    // a bad key names itself; a bad value names `track.<key>`; no [track] says so
    let bad = common::scenario_variant(
        "scenarios/rail_girder.toml",
        &dir,
        "bad_key.toml",
        &[("class = 6", "clas = 6")],
    );
    let (_, err) = common::fails(common::wvb().args(["field", "track", bad.to_str().unwrap()]));
    assert!(err.contains("clas"), "{err}");
    let bad = common::scenario_variant(
        "scenarios/rail_girder.toml",
        &dir,
        "bad_class.toml",
        &[("class = 6", "class = 7")],
    );
    let (_, err) = common::fails(common::wvb().args(["field", "track", bad.to_str().unwrap()]));
    assert!(
        err.contains("`track.class`") && err.contains("1 (worst) to 6"),
        "{err}"
    );
    let (_, err) = common::fails(
        common::wvb().args([
            "field",
            "track",
            common::repo("scenarios/girder_trucks.toml")
                .to_str()
                .unwrap(),
        ]),
    );
    assert!(err.contains("no [track]"), "{err}");
}

// ---------------------------------------------------------------------------------------------
// The rail car on the deck (`solver::rail`)
// ---------------------------------------------------------------------------------------------

use std::f64::consts::PI;

use wvb::bridge::modal::{DeckShapes, ModeInfo, ResponseShape};
use wvb::bridge::{ModalBasis, ModeDirection, Quantity, Symmetry};
use wvb::field::track::TrackProfile;
use wvb::linalg::{DMat, Lu};
use wvb::solver::rail::{simulate_rail, RailEvent, RailOptions, RailPlacement, RailResult};
use wvb::solver::ModalExtras;
use wvb::vehicle::rail::car;
use wvb::vehicle::rail::{RailCar, RailCarParams};

const MU: f64 = 1.5e4; // kg/m
const IP: f64 = 1.5e5; // kg·m²/m

/// A simply supported span of length `l`: vertical sine modes j = 1 … nv at ω₁j², then
/// optionally the first lateral and the first torsion sine mode; mass-normalised for MU and IP.
/// Responses: mid-span deflection (positive down).
fn beam(l: f64, nv: usize, f1: f64, lateral_torsion: Option<(f64, f64)>, zeta: f64) -> ModalBasis {
    let mut kinds: Vec<(usize, f64)> = (1..=nv)
        .map(|j| (0, 2.0 * PI * f1 * (j * j) as f64))
        .collect();
    if let Some((fl, ft)) = lateral_torsion {
        kinds.push((2, 2.0 * PI * fl));
        kinds.push((4, 2.0 * PI * ft));
    }
    let n = kinds.len();
    let x: Vec<f64> = (0..=(2.0 * l) as usize).map(|i| 0.5 * i as f64).collect();
    let xs = x.clone();
    let harmonic = |m: usize| if kinds[m].0 == 0 { m + 1 } else { 1 };
    let deck = DeckShapes::new(x, n, |k, c, m| {
        let kind = kinds[m].0;
        let kk = harmonic(m) as f64 * PI / l;
        let a = if kind == 4 {
            (2.0 / (IP * l)).sqrt()
        } else {
            (2.0 / (MU * l)).sqrt()
        };
        let (s, co) = ((kk * xs[k]).sin(), (kk * xs[k]).cos());
        match (kind, c) {
            (0, 0) | (2, 2) | (4, 4) => a * s,
            (0, 1) | (2, 3) => a * kk * co,
            _ => 0.0,
        }
    });
    let responses = vec![ResponseShape {
        point: "mid".into(),
        span: "1".into(),
        x: l / 2.0,
        quantity: Quantity::Displacement,
        values: (0..n)
            .map(|m| match kinds[m].0 {
                0 => -(2.0 / (MU * l)).sqrt() * (harmonic(m) as f64 * PI / 2.0).sin(),
                _ => 0.0,
            })
            .collect(),
    }];
    ModalBasis {
        omega: kinds.iter().map(|k| k.1).collect(),
        zeta: vec![zeta; n],
        deck,
        responses,
        modes: kinds
            .iter()
            .map(|k| ModeInfo {
                frequency_hz: k.1 / (2.0 * PI),
                direction: ModeDirection::Vertical,
                symmetry: Symmetry::Mixed,
                fractions: [0.0, 0.0, 1.0, 0.0],
            })
            .collect(),
    }
}

/// One car at `v` whose front wheelset enters the deck (x = 0) at approach/v: the run starts
/// at t = 0 with the car `approach` before the deck.
fn one_car(p: &RailCarParams, v: f64, approach: f64) -> RailEvent {
    RailEvent {
        cars: vec![RailCar::new(p).unwrap()],
        placements: vec![RailPlacement {
            model: 0,
            track_y: 0.0,
            speed: v,
            entry_time: approach / v,
        }],
    }
}

fn run(
    basis: &ModalBasis,
    ev: &RailEvent,
    track: &TrackProfile,
    dt: f64,
    approach: f64,
) -> RailResult {
    let opts = RailOptions {
        dt,
        approach,
        free_vibration: 0.5,
        tolerance: 1e-10,
        max_iterations: 200,
        record_histories: true,
        ..RailOptions::default()
    };
    let r = simulate_rail(basis, &ModalExtras::default(), ev, track, &opts).unwrap();
    assert_eq!(r.status, wvb::solver::Status::Ok, "{:?}", r.status);
    r
}

/// The car with every suspension stiffness and damping scaled by `s`, without the geometric
/// stiffness (the independent vertical-plane model has none).
fn scaled(s: f64) -> RailCarParams {
    let mut p = RailCarParams::metro();
    p.geometric_stiffness = false;
    for st in [&mut p.primary, &mut p.secondary] {
        st.k = st.k.map(|k| k * s);
        st.c = st.c.map(|c| c * s);
    }
    p
}

/// An independent solve of the same car on the same beam in its vertical plane (smooth track,
/// centred track, vertical modes only, so lateral, roll and yaw stay zero by symmetry): body and
/// bogies z, θ (6 DOF) and the modes, assembled here from the suspension geometry and solved
/// monolithically by Newmark average acceleration at every step (wheelsets on the rails,
/// z_w = Φq, ż_w = Φq̇ + VΦ'q, z̈_w = Φq̈, as `solver::rail` states). Returns the mid-span
/// deflection and the total wheel load of each wheelset at every step.
fn vertical_plane_solve(
    p: &RailCarParams,
    basis: &ModalBasis,
    v: f64,
    approach: f64,
    dt: f64,
    n_steps: usize,
) -> (Vec<f64>, Vec<[f64; 4]>) {
    let nm = basis.n_modes();
    let nd = 6 + nm;
    let (lc, lt) = (p.bogie_half_spacing, p.wheelbase_half);
    let (hc, ht, hs, hp) = (
        p.body.height,
        p.bogie.height,
        p.secondary.height,
        p.primary.height,
    );
    let (ksz, csz, ksx, csx) = (
        2.0 * p.secondary.k[2],
        2.0 * p.secondary.c[2],
        2.0 * p.secondary.k[0],
        2.0 * p.secondary.c[0],
    );
    let (kpz, cpz, kpx, cpx) = (
        2.0 * p.primary.k[2],
        2.0 * p.primary.c[2],
        2.0 * p.primary.k[0],
        2.0 * p.primary.c[0],
    );
    // car matrices on [z_c, θ_c, z_t1, θ_t1, z_t2, θ_t2] (wheelsets held at the rails)
    let mut kc = DMat::zeros(6, 6);
    let mut cc = DMat::zeros(6, 6);
    let add = |g: &[(usize, f64)], k: f64, c: f64, kc: &mut DMat, cc: &mut DMat| {
        for &(i, a) in g {
            for &(j, b) in g {
                kc[(i, j)] += k * a * b;
                cc[(i, j)] += c * a * b;
            }
        }
    };
    for (t, xt) in [(0usize, lc), (1, -lc)] {
        let (zt, th) = (2 + 2 * t, 3 + 2 * t);
        add(&[(0, 1.0), (1, xt), (zt, -1.0)], ksz, csz, &mut kc, &mut cc);
        add(
            &[(1, -(hs - hc)), (th, hs - ht)],
            ksx,
            csx,
            &mut kc,
            &mut cc,
        );
        for xa in [lt, -lt] {
            add(&[(zt, 1.0), (th, xa)], kpz, cpz, &mut kc, &mut cc);
            add(&[(th, -(hp - ht))], kpx, cpx, &mut kc, &mut cc);
        }
    }
    let mc = [
        p.body.mass,
        p.body.pitch_inertia,
        p.bogie.mass,
        p.bogie.pitch_inertia,
        p.bogie.mass,
        p.bogie.pitch_inertia,
    ];
    // the bogie row G_w (z_t + x_a θ_t) of each wheelset
    let g_of = |w: usize| -> [(usize, f64); 2] {
        let t = w / 2;
        let xa = if w % 2 == 0 { lt } else { -lt };
        [(2 + 2 * t, 1.0), (3 + 2 * t, xa)]
    };
    let w_axle = p.axle_load();
    let mw = p.wheelset.mass;
    let nb = wvb::solver::newmark::Newmark::average_acceleration(dt);
    let (mut u, mut ud, mut udd) = (vec![0.0; nd], vec![0.0; nd], vec![0.0; nd]);
    let (mut phi, mut dphi) = (vec![vec![0.0; nm]; 4], vec![vec![0.0; nm]; 4]);
    let mut mid = Vec::with_capacity(n_steps);
    let mut loads = Vec::with_capacity(n_steps);
    let resp = &basis.responses[0].values;
    for step in 1..=n_steps {
        let t = step as f64 * dt;
        // the library's formula x₀ + V(t − t_entry): a wheelset meets the support rotation φ'·q
        // at x = 0 exactly, so the two must round alike
        let xf = v * (t - approach / v);
        for w in 0..4 {
            let x = xf + (car::wheelset_x(p, w) - car::wheelset_x(p, 0));
            match basis.deck.locate(x) {
                Some(loc) => basis.deck.vertical(loc, 0.0, &mut phi[w], &mut dphi[w]),
                None => {
                    phi[w].iter_mut().for_each(|v| *v = 0.0);
                    dphi[w].iter_mut().for_each(|v| *v = 0.0);
                }
            }
        }
        // assemble M, C, K, F at t
        let mut m = DMat::zeros(nd, nd);
        let mut c = DMat::zeros(nd, nd);
        let mut k = DMat::zeros(nd, nd);
        let mut f = vec![0.0; nd];
        for i in 0..6 {
            m[(i, i)] = mc[i];
            for j in 0..6 {
                k[(i, j)] = kc[(i, j)];
                c[(i, j)] = cc[(i, j)];
            }
        }
        for n in 0..nm {
            m[(6 + n, 6 + n)] = 1.0;
            c[(6 + n, 6 + n)] = 2.0 * basis.zeta[n] * basis.omega[n];
            k[(6 + n, 6 + n)] = basis.omega[n].powi(2);
        }
        for w in 0..4 {
            let g = g_of(w);
            for a in 0..nm {
                f[6 + a] -= w_axle * phi[w][a];
                for b in 0..nm {
                    let pp = phi[w][a] * phi[w][b];
                    m[(6 + a, 6 + b)] += mw * pp;
                    c[(6 + a, 6 + b)] += cpz * pp;
                    k[(6 + a, 6 + b)] += kpz * pp + cpz * v * phi[w][a] * dphi[w][b];
                }
                for &(i, gi) in &g {
                    // deck row: −Φᵀ(−2k G x − 2c G ẋ); car row: −2k Gᵀ Φ q − 2c Gᵀ(Φ q̇ + VΦ' q)
                    k[(6 + a, i)] -= kpz * phi[w][a] * gi;
                    c[(6 + a, i)] -= cpz * phi[w][a] * gi;
                    k[(i, 6 + a)] -= kpz * gi * phi[w][a] + cpz * v * gi * dphi[w][a];
                    c[(i, 6 + a)] -= cpz * gi * phi[w][a];
                }
            }
        }
        // Newmark: (a0 M + a1 C + K) u1 = F + M(a0 u + a2 u̇ + a3 ü) + C(a1 u + a4 u̇ + a5 ü)
        let mut keff = k.clone();
        keff.add_scaled(nb.a0, &m);
        keff.add_scaled(nb.a1, &c);
        let (hm, hc): (Vec<f64>, Vec<f64>) =
            (0..nd).map(|i| nb.history(u[i], ud[i], udd[i])).unzip();
        let mut rhs = f.clone();
        m.mul_vec_add(&hm, &mut rhs);
        c.mul_vec_add(&hc, &mut rhs);
        let mut work = vec![0.0; nd];
        Lu::new(&keff).unwrap().solve_in_place(&mut rhs, &mut work);
        for i in 0..nd {
            (ud[i], udd[i]) = {
                let (a, b) = nb.update(u[i], ud[i], udd[i], rhs[i]);
                (a, b)
            };
            u[i] = rhs[i];
        }
        let q = &u[6..];
        mid.push(resp.iter().zip(q).map(|(a, b)| a * b).sum());
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        loads.push(std::array::from_fn(|w| {
            let g = g_of(w);
            let zw = dot(&phi[w], q);
            let zwd = dot(&phi[w], &ud[6..]) + v * dot(&dphi[w], q);
            let zwdd = dot(&phi[w], &udd[6..]);
            let gx: f64 = g.iter().map(|&(i, a)| a * u[i]).sum();
            let gxd: f64 = g.iter().map(|&(i, a)| a * ud[i]).sum();
            w_axle + mw * zwdd - kpz * (gx - zw) - cpz * (gxd - zwd)
        }));
    }
    (mid, loads)
}

/// The 3-D coupled run against the independent vertical-plane solve, for the nominal car
/// (sprung masses) and a car whose suspensions are 100× stiffer (the moving-mass limit: the car
/// follows the beam). Both solve the same discrete equations (same grid, same positions, same
/// Newmark rule), so they agree to the coupling tolerance, 1e-10 of the wheel load: allowed 1e-9
/// of the peak deflection and of the axle load (measured 2e-11).
#[test]
fn car_on_a_beam_matches_an_independent_vertical_plane_solve() {
    let (l, v, approach, dt) = (40.0, 25.0, 10.0, 1e-3);
    let basis = beam(l, 4, 3.0, None, 0.02);
    let track = TrackProfile::straight();
    for s in [1.0, 100.0] {
        let p = scaled(s);
        let r = run(&basis, &one_car(&p, v, approach), &track, dt, approach);
        let h = r.histories.as_ref().unwrap();
        let (mid, loads) = vertical_plane_solve(&p, &basis, v, approach, dt, h.t.len());
        let peak = mid.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let w = p.axle_load();
        let (mut e_mid, mut e_load): (f64, f64) = (0.0, 0.0);
        for i in 0..h.t.len() {
            e_mid = e_mid.max((h.responses[0][i] - mid[i]).abs() / peak);
            let c = &h.cars[0];
            for ws in 0..4 {
                let p3 = c.wheel_loads[2 * ws][i] + c.wheel_loads[2 * ws + 1][i];
                let e = (p3 - loads[i][ws]).abs() / w;
                e_load = e_load.max(e);
            }
        }
        let dyn_load = loads
            .iter()
            .flat_map(|l| l.iter().map(|x| (x - w).abs() / w))
            .fold(0.0, f64::max);
        eprintln!(
            "suspension ×{s}: mid-span peak {:.4} mm, (1+I) {:.4}, max |ΔP|/W {dyn_load:.4}; \
             3-D vs vertical plane: deflection {e_mid:.1e} of the peak, wheelset load {e_load:.1e} \
             of W; {:.2} iterations per step (max {})",
            peak * 1e3,
            r.peaks[0].impact_factor(),
            r.mean_iterations,
            r.max_iterations
        );
        assert!(e_mid < 1e-9 && e_load < 1e-9, "{e_mid} {e_load}");
        // the wheel loads vary: the comparison is not between two static solutions
        assert!(dyn_load > 1e-3, "{dyn_load}");
        let lat = h.cars[0]
            .wheelset_lateral
            .iter()
            .flatten()
            .fold(0.0f64, |a, b| a.max(b.abs()));
        assert!(lat < 1e-6, "lateral force without lateral input: {lat}");
    }
}

/// The car on a rigid track, integrated here by RK4 as in tests/rail.rs (part 1): from rest in
/// its static equilibrium at x_front = −approach, the rails the irregularity alone. Returns the
/// body's vertical and lateral accelerations every `every` steps of `dt`.
fn rigid_track_rk4(
    p: &RailCarParams,
    track: &TrackProfile,
    v: f64,
    approach: f64,
    dt: f64,
    n_steps: usize,
    every: usize,
) -> (Vec<f64>, Vec<f64>) {
    let car = RailCar::new(p).unwrap();
    let n = car::N_DOF;
    let (k, c) = car.matrices(v);
    let rails_at = |t: f64| -> [wvb::vehicle::rail::RailInput; 4] {
        std::array::from_fn(|w| {
            let x = v * (t - approach / v) + (car::wheelset_x(p, w) - car::wheelset_x(p, 0));
            let g = track.eval(x);
            wvb::vehicle::rail::RailInput {
                y: g.y,
                z: g.z,
                z_rate: g.z_x.map(|s| v * s),
                z_acc: g.z_xx.map(|s| v * v * s),
                support_lateral_velocity: 0.0,
            }
        })
    };
    let accel = |t: f64, q: &[f64], qd: &[f64], out: &mut [f64]| {
        let mut f = vec![0.0; n];
        car.add_rail_forces(v, q, &rails_at(t), &mut f);
        for i in 0..n {
            let mut s = f[i];
            for j in 0..n {
                s -= k[(i, j)] * q[j] + c[(i, j)] * qd[j];
            }
            out[i] = s / car.m[(i, i)];
        }
    };
    // static equilibrium K q = f(rails, q) (two passes for the flange, as the stepper)
    let lu = Lu::new(&k).unwrap();
    let mut q = vec![0.0; n];
    for _ in 0..2 {
        let mut f = vec![0.0; n];
        car.add_rail_forces(v, &q, &rails_at(0.0), &mut f);
        let mut work = vec![0.0; n];
        lu.solve_in_place(&mut f, &mut work);
        q = f;
    }
    let mut qd = vec![0.0; n];
    let (mut az, mut ay) = (Vec::new(), Vec::new());
    let mut a = vec![0.0; n];
    for step in 0..n_steps {
        let t = step as f64 * dt;
        let k1v = qd.clone();
        accel(t, &q, &qd, &mut a);
        let k1a = a.clone();
        let stage = |h: f64, kv: &[f64], ka: &[f64]| -> (Vec<f64>, Vec<f64>) {
            let qs: Vec<f64> = (0..n).map(|i| q[i] + h * kv[i]).collect();
            let vs: Vec<f64> = (0..n).map(|i| qd[i] + h * ka[i]).collect();
            let mut acc = vec![0.0; n];
            accel(t + h, &qs, &vs, &mut acc);
            (vs, acc)
        };
        let (k2v, k2a) = stage(0.5 * dt, &k1v, &k1a);
        let (k3v, k3a) = stage(0.5 * dt, &k2v, &k2a);
        let (k4v, k4a) = stage(dt, &k3v, &k3a);
        for i in 0..n {
            q[i] += dt / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i]);
            qd[i] += dt / 6.0 * (k1a[i] + 2.0 * k2a[i] + 2.0 * k3a[i] + k4a[i]);
        }
        if (step + 1) % every == 0 {
            accel(t + dt, &q, &qd, &mut a);
            az.push(a[car::BODY + car::Z]);
            ay.push(a[car::BODY + car::Y]);
        }
    }
    (az, ay)
}

/// rms(a − b) / rms(b) over the common length.
fn rel_rms(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let d: f64 = (0..n).map(|i| (a[i] - b[i]).powi(2)).sum();
    let s: f64 = b[..n].iter().map(|x| x * x).sum();
    (d / s).sqrt()
}

/// On a deck that is (nearly) rigid — every mode at 1 kHz and above, so its deflection under
/// the car is ~1.5e-8 m against millimetres of irregularity (at 100 Hz the 1.5e-6 m deflection
/// already shows as an error floor of ~3e-5) — the coupled run is part 1's car on a rigid
/// track. The reference is RK4 at Δt = 0.125 ms (fourth order: its error is far below
/// Newmark's). The coupled run's body accelerations converge to it at second order (Newmark
/// average acceleration): the error ratio at halved Δt must be 4 within [3, 5], and at
/// Δt = 0.5 ms the error must be below Newmark's period error (ωΔt)²/12 = 0.3 % at the 20 Hz the
/// body acceleration still carries.
#[test]
fn rigid_deck_limit_is_the_car_on_a_rigid_track() {
    let (l, v, approach) = (100.0, 25.0, 100.0);
    let basis = beam(l, 3, 1000.0, Some((1500.0, 2000.0)), 0.02);
    // the irregularity under every wheelset from the start (the end values held beyond the
    // samples make a slope jump, a forcing discontinuity that costs Newmark its second order)
    let cfg = TrackConfig {
        approach_m: approach + 20.0,
        ..TrackConfig::default()
    };
    let track = wvb::field::track::generate(&cfg, 0.0, l + 40.0, 42).unwrap();
    let p = RailCarParams::metro();
    let ev = one_car(&p, v, approach);
    let dt_ref = 1.25e-4;
    let mut errs = Vec::new();
    for dt in [2e-3, 1e-3, 5e-4] {
        let r = run(&basis, &ev, &track, dt, approach);
        let h = r.histories.as_ref().unwrap();
        let every = (dt / dt_ref).round() as usize;
        let (az, ay) = rigid_track_rk4(&p, &track, v, approach, dt_ref, h.t.len() * every, every);
        let c = &h.cars[0];
        let (ez, ey) = (
            rel_rms(&c.body_acc_vertical, &az),
            rel_rms(&c.body_acc_lateral, &ay),
        );
        let defl = h.responses[0].iter().fold(0.0f64, |a, b| a.max(b.abs()));
        eprintln!(
            "rigid deck, Δt = {dt}: body acceleration vs RK4 rms error {ez:.2e} vertical, \
             {ey:.2e} lateral; deck deflection peak {defl:.2e} m; Q/P {:.3}, W_z {:.2}",
            r.cars[0].derailment, r.cars[0].sperling_vertical
        );
        errs.push((ez, ey));
    }
    for w in errs.windows(2) {
        for (a, b) in [(w[0].0, w[1].0), (w[0].1, w[1].1)] {
            let ratio = a / b;
            assert!(
                (3.0..=5.0).contains(&ratio),
                "error ratio {ratio}: {errs:?}"
            );
        }
    }
    assert!(errs[2].0 < 3e-3 && errs[2].1 < 3e-3, "{errs:?}");
}

/// Δt convergence of the coupled run on a flexible beam (first vertical mode 3 Hz, lateral 2 Hz,
/// torsion 5 Hz; the track 1 m off the axis, so torsion and lateral deck motion enter), against
/// the same run at Δt = 0.125 ms: second order (ratio 4 within [3, 5] at halved Δt) for the
/// mid-span deflection and the body accelerations.
#[test]
fn coupled_run_converges_at_second_order_in_the_time_step() {
    let (l, v, approach) = (40.0, 25.0, 50.0);
    let basis = beam(l, 4, 3.0, Some((2.0, 5.0)), 0.02);
    let cfg = TrackConfig {
        approach_m: approach + 20.0,
        ..TrackConfig::default()
    };
    let track = wvb::field::track::generate(&cfg, 0.0, l + 40.0, 7).unwrap();
    let p = RailCarParams::metro();
    let mut ev = one_car(&p, v, approach);
    ev.placements[0].track_y = 1.0;
    let reference = run(&basis, &ev, &track, 1.25e-4, approach);
    let hr = reference.histories.as_ref().unwrap();
    let mut errs = Vec::new();
    for dt in [2e-3, 1e-3, 5e-4] {
        let r = run(&basis, &ev, &track, dt, approach);
        let h = r.histories.as_ref().unwrap();
        let every = (dt / 1.25e-4).round() as usize;
        let pick = |x: &[f64]| -> Vec<f64> {
            (0..h.t.len())
                .filter_map(|i| x.get((i + 1) * every - 1).copied())
                .collect()
        };
        let e: Vec<f64> = [
            (&h.responses[0], &hr.responses[0]),
            (&h.cars[0].body_acc_vertical, &hr.cars[0].body_acc_vertical),
            (&h.cars[0].body_acc_lateral, &hr.cars[0].body_acc_lateral),
        ]
        .iter()
        .map(|(a, b)| rel_rms(a, &pick(b)))
        .collect();
        eprintln!(
            "flexible deck, Δt = {dt}: rms error vs Δt = 0.125 ms: deflection {:.2e}, body \
             acceleration {:.2e} vertical, {:.2e} lateral; {:.2} iterations per step",
            e[0], e[1], e[2], r.mean_iterations
        );
        errs.push(e);
    }
    for w in errs.windows(2) {
        for k in 0..3 {
            let ratio = w[0][k] / w[1][k];
            assert!(
                (3.0..=5.0).contains(&ratio),
                "quantity {k}: ratio {ratio}: {errs:?}"
            );
        }
    }
}

/// `wvb simulate` with `[[trains]]`: the tables, their agreement with the library run, and
/// bad train keys named.
#[test]
fn simulate_runs_trains_and_reports_the_safety_indices() {
    let dir = common::tmp_dir("simulate-trains");
    let sc = common::repo("scenarios/rail_girder.toml");
    let out = dir.join("run");
    common::ok(common::wvb().args([
        "simulate",
        sc.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--seed",
        "3",
    ]));
    let h = read_parquet(&out.join("histories.parquet")).unwrap();
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let cars = s["cars"].as_array().unwrap();
    assert_eq!(cars.len(), 4);
    // the library's run of the same scenario, seed and options
    let scenario = wvb::scenario::Scenario::load(&sc).unwrap();
    let basis = scenario.modal_basis().unwrap();
    let (ev, names) = scenario.rail_event().unwrap();
    assert_eq!(names, ["metro_c1", "metro_c2", "metro_c3", "metro_c4"]);
    assert_eq!(ev.placements[1].entry_time, 19.0 / 25.0);
    let opts = scenario.rail_options(&basis, &ev).unwrap();
    let track = scenario
        .track_plan(&basis)
        .unwrap()
        .unwrap()
        .generate(wvb::shared::seed::derive(3, wvb::shared::seed::TRACK, 0));
    let r = simulate_rail(&basis, &ModalExtras::default(), &ev, &track, &opts).unwrap();
    let r2 = simulate_rail(&basis, &ModalExtras::default(), &ev, &track, &opts).unwrap();
    assert_eq!(r.histories, r2.histories, "deterministic");
    let lh = r.histories.as_ref().unwrap();
    assert_eq!(h.f64s("t_s").unwrap(), &lh.t[..]);
    assert_eq!(
        h.f64s("metro_c2_body_acc_z_mps2").unwrap(),
        &lh.cars[1].body_acc_vertical[..]
    );
    assert_eq!(
        h.f64s("metro_c4_ws3_p_right_n").unwrap(),
        &lh.cars[3].wheel_loads[5][..]
    );
    assert_eq!(
        h.f64s("mid1_displacement_dynamic_m").unwrap(),
        &lh.responses[0][..]
    );
    for (c, js) in cars.iter().enumerate() {
        let q = js["derailment_q_over_p"].as_f64().unwrap();
        // serde_json's parser is not correctly rounded: equal to the last bits
        assert!((q - r.cars[c].derailment).abs() <= 1e-15 * q, "{q}");
        // a class-6 track at 90 km/h is far from every limit: nothing flagged
        assert!(q > 0.0 && q < 0.8, "{js}");
        assert!(js["flags"].as_array().unwrap().is_empty(), "{js}");
        assert!(js["sperling_vertical"].as_f64().unwrap() > 1.0);
    }
    let imp = s["responses"][0]["impact_factor"].as_f64().unwrap();
    assert!(imp > 1.0 && imp < 1.3, "{imp}");
    // bad train inputs name their key
    for (edit, needle) in [
        (("count = 4", "cout = 4"), "cout"),
        (
            ("car_spacing = 19.0", "car_spacing = 10.0"),
            "trains[0].car_spacing",
        ),
        (
            ("preset = \"metro\"", "preset = \"tram\""),
            "trains[0].cars[0].preset",
        ),
        (("speed = 25.0 ", "speed = -1.0 "), "trains[0].speed"),
    ] {
        let bad = common::scenario_variant("scenarios/rail_girder.toml", &dir, "bad.toml", &[edit]);
        let (_, err) = common::fails(common::wvb().args(["simulate", bad.to_str().unwrap()]));
        assert!(err.contains(needle), "{needle}: {err}");
    }
    // a campaign does not run trains: refused, not run as road traffic without them
    let text = std::fs::read_to_string(&sc).unwrap();
    let camp = dir.join("campaign.toml");
    std::fs::write(&camp, format!("{text}\n[campaign]\nsamples = 2\n")).unwrap();
    let (_, err) = common::fails(common::wvb().args(["run", camp.to_str().unwrap()]));
    assert!(
        err.contains("[[trains]]") && err.contains("wvb simulate"),
        "{err}"
    );
}

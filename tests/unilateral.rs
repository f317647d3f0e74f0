//! Unilateral tyres (`[solver] contact = "unilateral"`, docs/vehicles.md): lift-off of a 3-D
//! truck on a rigid road in a slowly ramped crosswind at the quasi-static overturning wind of the
//! accident tool; the vehicle's vertical momentum balance and its energy over bounces; results
//! independent of the thread count; the partitioned coupling against the monolithic active-set
//! check through lift-off on the deck.

mod common;

use common::rigid_road::Case;

use rayon::prelude::*;
use wvb::scenario::Scenario;
use wvb::solver::{
    simulate, ContactLaw, ExternalLoads, ModalExtras, PartitionedStepper, State, StepOutcome,
    Stepper,
};
use wvb::vehicle::DofRole;

/// The rigid-road truck with unilateral tyres (tests/common/rigid_road.rs).
fn scenario() -> String {
    common::rigid_road::scenario("unilateral")
}

/// The ramp of the crosswind: U(t) = U_max (1 − cos πτ)/2, τ = (t − t₀)/(t₁ − t₀).
const RAMP: (f64, f64) = (5.0, 125.0);

#[test]
fn lift_off_in_a_ramped_crosswind_at_the_quasi_static_wind() {
    let mut case = Case::new(&scenario(), 0.0);
    assert_eq!(case.sc.solver.contact, ContactLaw::Unilateral);
    let truck = &case
        .sc
        .vehicle_wind
        .as_ref()
        .unwrap()
        .accident_vehicles()
        .unwrap()[0];
    // the accident tool's quasi-static overturning wind in a crosswind at the truck's speed
    let u_c = truck
        .overturn_wind(20.0, std::f64::consts::FRAC_PI_2, 100.0)
        .unwrap();
    let model = case.event.models[0].clone();
    for toward in [1.0, -1.0] {
        let u_max = 1.2 * u_c;
        // stop a little after the critical wind (the truck then overturns)
        let tau = |u: f64| (1.0 - 2.0 * u / u_max).acos() / std::f64::consts::PI;
        case.opts.t_end = Some(RAMP.0 + (RAMP.1 - RAMP.0) * tau(1.03 * u_c));
        let (r, loads) = case.crosswind(u_max, toward, RAMP);
        assert_eq!(r.status, wvb::solver::Status::Ok, "{}", r.status.label());
        let h = r.histories.unwrap();
        // first step with a wheel force at zero (the clamp gives exactly 0)
        let (step, wheel) = (0..h.time.len())
            .find_map(|k| {
                (0..model.contacts.len())
                    .find_map(|c| (h.contact_force[c][k] == 0.0).then_some((k, c)))
            })
            .expect("no wheel lifted off");
        let u_lift = loads.speed_at(h.time[step]);
        // windward side in vehicle axes: the wind comes from −toward·Y, the truck runs towards +X
        let windward = -toward;
        assert!(
            model.contacts[wheel].lateral * windward > 0.0,
            "wind {toward}: the first wheel to lift ({wheel}) is not windward"
        );
        let err = (u_lift - u_c) / u_c;
        eprintln!(
            "wind {toward}: lift-off of wheel {wheel} at t = {:.3} s, U = {u_lift:.4} m/s; quasi-static {u_c:.4} m/s; error {:.2e}; mean iterations {:.2}, max {}",
            h.time[step], err, r.mean_iterations, r.max_iterations
        );
        // ± 0.5 % (issue 12): the ramp is 120 s against a roll period below 1 s, so the dynamic
        // lag of the roll is a few 1e-4 of the load; a step of 5 ms moves U by < 1e-3 m/s
        assert!(err.abs() < 5e-3, "lift-off at {u_lift} m/s vs {u_c} m/s");
    }
}

/// A roll-moment pulse on the truck's body (N·m): M₀ sin²(π(t − t₀)/T) on [t₀, t₀ + T].
struct RollPulse {
    m0: f64,
    t0: f64,
    width: f64,
    roll_dof: usize,
}

impl ExternalLoads for RollPulse {
    fn modal(&mut self, _: f64, _: &[f64], _: &[f64], _: &mut [f64]) {}
    fn vehicle(&mut self, t: f64, _: usize, _: f64, force: &mut [f64]) {
        let s = (t - self.t0) / self.width;
        if (0.0..=1.0).contains(&s) {
            force[self.roll_dof] += self.m0 * (std::f64::consts::PI * s).sin().powi(2);
        }
    }
}

/// What a bounce test measured.
struct Bounce {
    /// Steps with a lifted wheel, lift-off and landing events.
    lifted_steps: usize,
    transitions: usize,
    /// Vertical momentum Σ m u̇ at the end against Σ_steps Δt/2 (F₀ + F₁) (N·s), and a bound of
    /// the coupling tolerance's share of it.
    momentum: (f64, f64, f64),
    /// Energy just after the pulse and at the end (J), and the trapezoid bound Σ k Δu²/8 of the
    /// steps in which a tyre changed state.
    energy: (f64, f64, f64),
}

/// Runs the truck of `scenario()` under a roll pulse on the rigid road with the partitioned
/// stepper, step by step (`damped`: the library's dampers, else every damper 0).
fn bounce(damped: bool) -> Bounce {
    let text = if damped {
        scenario()
    } else {
        scenario().replace(
            "lateral_spring_height = 0.0",
            "lateral_spring_height = 0.0\nupper_cz = 0.0\nupper_cy = 0.0\ntyre_cz = 0.0\ntyre_cy = 0.0",
        )
    };
    let sc = Scenario::parse(&text, "test").unwrap();
    let basis = sc.modal_basis().unwrap();
    let event = sc.event().unwrap();
    let mut opts = sc.solver_options(&basis, &event.models).unwrap();
    opts.dt = 0.001;
    let model = &event.models[0];
    let roll_dof = model
        .dof_names
        .iter()
        .position(|n| n == "body_roll")
        .unwrap();
    // the static overturning moment about a wheel line is W b/2 = 81 kN·m; a 0.3 s pulse of
    // 250 kN·m lifts one side for a while, and gravity (the constant moment W b/2 about the
    // other wheel line) brings it back
    let mut loads = RollPulse {
        m0: 250e3,
        t0: 0.2,
        width: 0.3,
        roll_dof,
    };
    let extras = ModalExtras::default();
    let road = wvb::field::RoadProfile::smooth();
    let mut st = PartitionedStepper::new(&basis, &extras, &event, &road, &opts).unwrap();
    let mut s = st.zero_state(State::default());
    let t_start = s.t;
    let n = model.n_dof();
    let vertical: Vec<usize> = (0..n)
        .filter(|&i| model.dof_roles[i] == DofRole::Vertical)
        .collect();
    let tyres: Vec<(usize, f64, f64)> = model
        .contacts
        .iter()
        .map(|c| {
            let sp = c.vertical.unwrap();
            (sp.dof, sp.k, c.static_load)
        })
        .collect();
    // K without the tyres' vertical springs (their potential is V_t below)
    let mut k_inner = model.k.clone();
    for &(d, k, _) in &tyres {
        k_inner[(d, d)] -= k;
    }
    // energy about equilibrium on the rigid road: ½u̇ᵀMu̇ + ½uᵀK'u + Σ V_t(u_w), with the tyre's
    // potential V_t(u) = ½ku² for u ≤ W/k (in contact) and ½k(W/k)² + W(u − W/k) above
    let energy = |s: &State| {
        let (u, ud) = (&s.u[..n], &s.ud[..n]);
        let mut e = 0.0;
        for i in 0..n {
            e += 0.5 * model.m[(i, i)] * ud[i] * ud[i];
            for j in 0..n {
                e += 0.5 * u[i] * k_inner[(i, j)] * u[j];
            }
        }
        for &(d, k, w) in &tyres {
            let lim = w / k;
            e += if u[d] <= lim {
                0.5 * k * u[d] * u[d]
            } else {
                0.5 * k * lim * lim + w * (u[d] - lim)
            };
        }
        e
    };
    // the vertical force on the vehicle from its tyres about equilibrium: Σ (P_c − W)
    let tyre_force =
        |s: &State| -> f64 { (0..tyres.len()).map(|c| s.p[c] - tyres[c].2).sum::<f64>() };
    let t_end = 4.0;
    let steps = ((t_end - t_start) / opts.dt).round() as usize;
    let (mut impulse, mut f0) = (0.0, 0.0);
    let (mut lifted_steps, mut transitions, mut bound) = (0, 0, 0.0);
    let mut e_after = None;
    let mut was: Vec<bool> = vec![false; tyres.len()];
    for k in 1..=steps {
        let t1 = t_start + k as f64 * opts.dt;
        let u0: Vec<f64> = tyres.iter().map(|&(d, _, _)| s.u[d]).collect();
        match st.step(&mut s, t1, &mut loads) {
            StepOutcome::Converged { .. } => {}
            o => panic!("step at t = {t1}: {o:?}"),
        }
        let f1 = tyre_force(&s);
        impulse += 0.5 * opts.dt * (f0 + f1);
        f0 = f1;
        let mut any = false;
        for (c, &(d, kt, _)) in tyres.iter().enumerate() {
            let now = s.p[c] == 0.0;
            any |= now;
            if now != was[c] {
                transitions += 1;
                // the trapezoidal rule's error on a force with a slope change k inside the step
                bound += kt * (s.u[d] - u0[c]).powi(2) / 8.0;
                was[c] = now;
            }
        }
        lifted_steps += any as usize;
        if e_after.is_none() && t1 > loads.t0 + loads.width + 1e-9 {
            e_after = Some((energy(&s), bound));
        }
    }
    let momentum: f64 = vertical.iter().map(|&i| model.m[(i, i)] * s.ud[i]).sum();
    // the vehicle sees the iterate, the record the converged forces: they differ by at most the
    // tolerance per tyre and step
    let tol_share = steps as f64 * opts.dt * tyres.len() as f64 * opts.tolerance * 60e3 / 2.0;
    let (e0, bound0) = e_after.unwrap();
    Bounce {
        lifted_steps,
        transitions,
        momentum: (momentum, impulse, tol_share),
        energy: (e0, energy(&s), bound - bound0),
    }
}

#[test]
fn a_bounce_keeps_the_momentum_balance_and_gains_no_energy() {
    for damped in [false, true] {
        let b = bounce(damped);
        let (p, imp, tol) = b.momentum;
        let (e0, e1, eb) = b.energy;
        eprintln!(
            "damped {damped}: {} steps with a wheel in the air, {} lift-offs and landings; momentum {p:.6e} vs impulse {imp:.6e} N·s (difference {:.2e}); energy after the pulse {e0:.6} J, at the end {e1:.6} J (change {:.3e}, kink bound {eb:.3e} J)",
            b.lifted_steps,
            b.transitions,
            p - imp,
            e1 - e0
        );
        assert!(b.lifted_steps > 20 && b.transitions >= 4, "no bounce");
        // the trapezoidal rule gives the momentum balance exactly, up to the coupling
        // tolerance and round-off
        assert!(
            (p - imp).abs() <= tol + 1e-9 * imp.abs().max(1.0),
            "momentum {p} vs impulse {imp}"
        );
        if damped {
            // the dampers dissipate; a clamped force never adds work
            assert!(e1 < e0, "energy grew over the bounces: {e0} → {e1}");
        } else {
            // undamped: energy is conserved but for the trapezoid error of the steps in which a
            // tyre lifts off or lands (bounded by k Δu²/8 each)
            assert!(
                (e1 - e0).abs() <= eb + 1e-9 * e0,
                "energy {e0} → {e1}, bound {eb}"
            );
        }
    }
}

#[test]
fn lift_off_runs_are_bit_identical_over_thread_counts() {
    let case = Case::new(&scenario(), 40.0);
    let run = |u: f64| {
        let (r, _) = case.crosswind(u, 1.0, (5.0, 35.0));
        let h = r.histories.unwrap();
        let lifted = h.contact_force.iter().flatten().any(|&p| p == 0.0);
        let bits = h
            .contact_force
            .iter()
            .flatten()
            .chain(&h.body_acceleration[0])
            .map(|v| v.to_bits())
            .collect::<Vec<u64>>();
        (lifted, bits)
    };
    // winds around the critical one: some runs lift off, some do not
    let winds: Vec<f64> = (0..6).map(|i| 36.0 + 2.0 * i as f64).collect();
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| winds.par_iter().map(|&u| run(u)).collect::<Vec<_>>())
    };
    let one = on(1);
    assert!(one.iter().any(|r| r.0), "no run lifted off");
    assert!(!one.iter().all(|r| r.0), "every run lifted off");
    assert_eq!(one, on(3));
}

/// The truck of `scenario()` on the deck (entering at t = 0, no approach) under the roll pulse,
/// with coupling `coupling`: its contact forces and the bridge responses, step by step.
fn on_deck_bounce(coupling: &str) -> (Vec<Vec<f64>>, Vec<Vec<f64>>, usize) {
    let text = scenario()
        .replace("approach = 6000.0", "approach = 0.0")
        .replace("entry_time = 300.0", "entry_time = 0.0")
        .replace(
            "contact = \"unilateral\"",
            &format!("contact = \"unilateral\"\ncoupling = \"{coupling}\""),
        );
    let sc = Scenario::parse(&text, "test").unwrap();
    let basis = sc.modal_basis().unwrap();
    let event = sc.event().unwrap();
    let mut opts = sc.solver_options(&basis, &event.models).unwrap();
    opts.dt = 0.001;
    opts.t_end = Some(1.6);
    opts.record_histories = true;
    let roll_dof = event.models[0]
        .dof_names
        .iter()
        .position(|n| n == "body_roll")
        .unwrap();
    let mut loads = RollPulse {
        m0: 250e3,
        t0: 0.2,
        width: 0.3,
        roll_dof,
    };
    let r = simulate(
        &basis,
        &ModalExtras::default(),
        &event,
        &wvb::field::RoadProfile::smooth(),
        &opts,
        &mut loads,
    )
    .unwrap();
    assert_eq!(r.status, wvb::solver::Status::Ok, "{}", r.status.label());
    let h = r.histories.unwrap();
    let lifted = (0..h.time.len())
        .filter(|&k| h.contact_force.iter().any(|f| f[k] == 0.0))
        .count();
    (h.contact_force, h.dynamic_values, lifted)
}

#[test]
fn partitioned_and_monolithic_agree_through_lift_off_on_the_deck() {
    let (pf, pr, lifted) = on_deck_bounce("partitioned");
    let (mf, mr, mlifted) = on_deck_bounce("monolithic");
    assert!(lifted > 20, "no lift-off on the deck ({lifted} steps)");
    let scale_f = 30e3;
    let df = pf
        .iter()
        .flatten()
        .zip(mf.iter().flatten())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let (mut dr, mut scale_r) = (0.0f64, 0.0f64);
    for (a, b) in pr.iter().zip(&mr) {
        let s = a.iter().map(|v| v.abs()).fold(0.0, f64::max);
        scale_r = scale_r.max(s);
        dr = dr.max(
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs() / s.max(f64::MIN_POSITIVE))
                .fold(0.0, f64::max),
        );
    }
    eprintln!(
        "on the deck: {lifted} / {mlifted} steps with a wheel in the air (partitioned / monolithic); largest force difference {df:.2e} N ({:.2e} of the largest static wheel load), response difference {dr:.2e} of each response's peak",
        df / scale_f
    );
    // the same discrete equations: the partitioned forces converge to 1e-9 of the largest
    // static wheel load per step; 1e-6 leaves room for their accumulation over 1600 steps
    assert_eq!(lifted, mlifted);
    assert!(df < 1e-6 * scale_f, "forces differ by {df} N");
    assert!(dr < 1e-6, "responses differ by {dr}");
}

#[test]
fn an_unknown_contact_law_names_the_choices() {
    let bad = scenario().replace("contact = \"unilateral\"", "contact = \"sticky\"");
    let e = Scenario::parse(&bad, "test").unwrap_err();
    assert!(format!("{e:#}").contains("unilateral"), "{e:#}");
}

//! Free lateral motion of the 3-D truck on slip-angle tyres with seed 000's driver in the
//! coupled solver (docs/vehicles.md, "Free lateral motion with the driver"): the steady state
//! against the bicycle closed form, the closed loop's decay against the stability report,
//! partitioned vs monolithic coupling, options off and thread-count identity.

mod common;

use wvb::bridge::ModalBasis;
use wvb::field::RoadProfile;
use wvb::scenario::Scenario;
use wvb::solver::kinematics::Kinematics;
use wvb::solver::{
    driver_stability, simulate, Coupling, Event, ExternalLoads, ModalExtras, SimResult,
    SolverOptions,
};
use wvb::vehicle::lateral::Bicycle;

/// The test truck (2 axles, 30 + 60 kN, 5 m, track 1.8 m, 20 m/s) on a 30 m girder, in lane 1,
/// with the lines `solver` (at least `dt`) in `[solver]` and `extra` appended (e.g. a
/// `[driver]`). It starts `approach` m before the deck and enters it at `entry` s.
fn scenario(solver: &str, extra: &str, approach: f64, entry: f64) -> String {
    format!(
        r#"
name = "lateral_truck"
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
n_modes = 4
[bridge.damping]
type = "constant"
ratio = 0.02
[solver]
approach = {approach}
{solver}
[[vehicles]]
name = "truck"
lane = 1
speed = 20.0
entry_time = {entry}
[vehicles.model]
kind = "truck3d"
axle_weights = [30e3, 60e3]
axle_spacings = [5.0]
track_width = 1.8
{extra}
"#
    )
}

/// A driver stable on the test truck: its equivalent bicycle's rightmost roots −0.266 ± 0.822i
/// 1/s, the next −0.97 1/s (the truck's own −0.296 ± 0.876i). The delay is 20.5 steps of 5 ms, so the delayed offset is interpolated.
const DRIVER: &str = "[driver]\nlambda1 = 0.005\nlambda2 = 0.01\ndelay_s = 0.1025\n";

const SLIP: &str = "dt = 0.005\ntyre_lateral = \"slip\"";

struct Case {
    basis: ModalBasis,
    event: Event,
    opts: SolverOptions,
}

impl Case {
    fn new(text: &str, t_end: f64) -> Self {
        let sc = Scenario::parse(text, "test").unwrap();
        let basis = sc.modal_basis().unwrap();
        let event = sc.event().unwrap();
        let mut opts = sc.solver_options(&basis, &event.models).unwrap();
        opts.t_end = Some(t_end);
        opts.record_histories = true;
        Self { basis, event, opts }
    }

    fn run(&self, loads: &mut dyn ExternalLoads) -> SimResult {
        let r = simulate(
            &self.basis,
            &ModalExtras::default(),
            &self.event,
            &RoadProfile::smooth(),
            &self.opts,
            loads,
        )
        .unwrap();
        assert_eq!(r.status, wvb::solver::Status::Ok);
        r
    }
}

/// A side force F_S (N, +y of the vehicle) at the body's centre of gravity and a yaw moment M_z
/// (N·m, turning left) on the 3-D truck's body (DOFs body_y = 1, body_yaw = 4), ramped in
/// smoothly, F(t) = F·(1 − cos πτ)/2 over [t₀, t₁], then held; or a pulse (`pulse`: on over
/// [t₀, t₁] only).
struct BodyLoad {
    fs: f64,
    mz: f64,
    t: (f64, f64),
    pulse: bool,
}

impl ExternalLoads for BodyLoad {
    fn modal(&mut self, _: f64, _: &[f64], _: &[f64], _: &mut [f64]) {}
    fn vehicle(&mut self, t: f64, _: usize, _: f64, force: &mut [f64]) {
        let (t0, t1) = self.t;
        let s = if self.pulse {
            if (t0..=t1).contains(&t) {
                1.0
            } else {
                0.0
            }
        } else if t <= t0 {
            0.0
        } else if t >= t1 {
            1.0
        } else {
            (1.0 - (std::f64::consts::PI * (t - t0) / (t1 - t0)).cos()) / 2.0
        };
        force[1] += s * self.fs;
        force[4] += s * self.mz;
    }
}

/// The body's lane offset Y and yaw ψ at the end of the run (from the histories).
fn last(r: &SimResult) -> (f64, f64) {
    let h = r.histories.as_ref().unwrap();
    (
        *h.lateral_offset[0].last().unwrap(),
        *h.yaw[0].last().unwrap(),
    )
}

/// (a) The truck on the rigid approach road (it never reaches the deck) in a side force and
/// yaw moment ramped over 60 s and held to 200 s: the steady lane offset, heading, sideslip and
/// steer equal the bicycle closed form with the truck's own a, b, C_f, C_r.
///
/// Why the 3-D truck's suspension does not change it: in the steady state every velocity is 0,
/// so each tyre's force is C_α·(ψ + δ_axle) with the wheel's heading the body's yaw (the wheel
/// sets have no yaw DOF and no roll steer), and the springs only pass the forces on. The whole
/// vehicle's force and yaw-moment balance is then ΣF = F_S, Σ x_i F_i = M_z about the centre
/// of gravity, the bicycle's two equations with C_f, C_r the axle sums; the driver's δ = −λ₁Y
/// fixes Y. Roll and the wheel sets' spring deflections take up the rest without entering the
/// slip angles. Tolerance: the coupling tolerance (1e-9 of the largest wheel load on the forces,
/// 1e-9 relative) and the transient left after 140 s of hold, e^{σ·140 s} with the report's
/// σ (below 1e-15 here): 1e-7 of each value.
#[test]
fn steady_state_equals_the_bicycle_closed_form() {
    let text = scenario(SLIP, DRIVER, 6000.0, 300.0);
    let case = Case::new(&text, 200.0);
    let m = &case.event.models[0];
    let bike = Bicycle::of_model(m, 20.0).unwrap();
    // the truck's own geometry: centre of gravity at the load centroid 10/3 m behind the front
    // axle, C_α of each tyre 4e5·W/73 550
    let ref_w = 30e3 * wvb::shared::GRAVITY / 4.0;
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();
    assert!(close(bike.a, 10.0 / 3.0) && close(bike.b, 5.0 - 10.0 / 3.0));
    assert!(close(bike.c_front, 2.0 * 4e5 * 15e3 / ref_w));
    assert!(close(bike.c_rear, 2.0 * 4e5 * 30e3 / ref_w));
    let st = driver_stability(&case.event, &case.opts).unwrap()[0]
        .clone()
        .unwrap();
    assert!(
        st.stable(),
        "the test loop must be stable: {:?}",
        st.vehicle.roots[0]
    );
    let (fs, mz) = (3000.0, -1200.0);
    let mut loads = BodyLoad {
        fs,
        mz,
        t: (0.0, 60.0),
        pulse: false,
    };
    let r = case.run(&mut loads);
    let driver = case.opts.driver.unwrap();
    let ss = bike.steady_state(&driver, fs, mz).unwrap();
    assert!(
        ss.offset.abs() > 0.05 && ss.steer.abs() > 1e-4,
        "a non-trivial steady state"
    );
    let (y, yaw) = last(&r);
    let steer = -driver.lambda1 * y; // Ẏ = 0 in the steady state
    println!(
        "bicycle: offset {:.9} m, heading {:.9e} rad, sideslip {:.9e}, steer {:.9e}; truck: offset {y:.9} m, yaw {yaw:.9e} rad, steer {steer:.9e}; rightmost root {:.5}",
        ss.offset, ss.heading, ss.sideslip, ss.steer, st.vehicle.roots[0]
    );
    for (what, got, want) in [
        ("offset", y, ss.offset),
        ("heading", yaw, ss.heading),
        ("sideslip", -yaw, ss.sideslip),
        ("steer", steer, ss.steer),
    ] {
        let rel = (got - want).abs() / want.abs();
        println!("{what}: relative difference {rel:.2e}");
        assert!(rel <= 1e-7, "{what}: {got} vs the closed form {want}");
    }
}

/// Times and values of the local extrema of a sampled series within [t0, t1], each refined by
/// the parabola through the three samples around it.
fn extrema(t: &[f64], y: &[f64], (t0, t1): (f64, f64)) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for k in 1..y.len() - 1 {
        if t[k] < t0 || t[k] > t1 {
            continue;
        }
        let (a, b, c) = (y[k - 1], y[k], y[k + 1]);
        if (b - a) * (c - b) < 0.0 {
            let h = t[k + 1] - t[k];
            let den = a - 2.0 * b + c;
            let x = 0.5 * (a - c) / den;
            out.push((t[k] + x * h, b - 0.25 * (a - c) * x));
        }
    }
    out
}

/// The decay rate σ and angular frequency ω of a damped oscillation from its extrema: spaced by
/// π/ω, each |Y| e^{σπ/ω} times the one before.
fn fit_oscillation(ext: &[(f64, f64)]) -> (f64, f64) {
    let n = ext.len() - 1;
    let half = (ext[n].0 - ext[0].0) / n as f64;
    let sigma = (ext[n].1.abs() / ext[0].1.abs()).ln() / (ext[n].0 - ext[0].0);
    (sigma, std::f64::consts::PI / half)
}

/// (b) The closed loop's free decay after a side-force pulse against the stability report's
/// rightmost root, fitted from the lane offset's extrema between 15 and 45 s.
///
/// The report is the rigid bicycle; the 3-D truck's lateral suspension makes it a different
/// system: with the slip law each wheel set hangs on its upper lateral spring k with the tyre's
/// dashpot C_α/V to the road, a first-order lag of τ = C_α/(V k) in the tyre force (0.067 s for
/// seed 004's springs at 20 m/s, comparable with the driver's delay), and the lateral springs
/// below the centre of gravity couple the roll. So this check stiffens the lateral suspension
/// 100-fold (τ = 6.7e-4 s) and puts the lateral springs at the centre of gravity (no roll
/// coupling), with Δt = 2.5 ms. Tolerance 1 % on σ and ω: the remaining lag τ/ε = 0.7 % of the
/// delay, the faster root (−0.97 1/s) left at 15 s below 2e-5 of the slow one, and Newmark's
/// period error (ωΔt)²/12 = 4e-7. Seed 004's own suspension is run too, and its fitted root is
/// printed (docs/vehicles.md records it): the lag moves the root, which is why the report is
/// called an equivalent-bicycle estimate there.
#[test]
fn closed_loop_decay_agrees_with_the_stability_report() {
    let stiff = "[vehicles.model.suspension]\nlateral_spring_height = 1.5\nupper_ky = 299e5\n";
    let mut fitted = Vec::new();
    for (susp, dt) in [(stiff, 0.0025), ("", 0.005)] {
        let solver = format!("dt = {dt}\ntyre_lateral = \"slip\"");
        let text = scenario(&solver, &format!("{DRIVER}{susp}"), 6000.0, 300.0);
        let case = Case::new(&text, 45.0);
        let st = driver_stability(&case.event, &case.opts).unwrap()[0]
            .clone()
            .unwrap();
        let (bike, root) = (st.bicycle.roots[0], st.vehicle.roots[0]);
        let mut loads = BodyLoad {
            fs: 3000.0,
            mz: 0.0,
            t: (0.0, 0.5),
            pulse: true,
        };
        let r = case.run(&mut loads);
        let h = r.histories.as_ref().unwrap();
        let ext = extrema(&h.time, &h.lateral_offset[0], (15.0, 45.0));
        assert!(ext.len() >= 6, "{} extrema", ext.len());
        let (sigma, omega) = fit_oscillation(&ext);
        println!(
            "suspension {:?}: bicycle {bike:.5}, vehicle {root:.5}, fitted σ = {sigma:.5} 1/s, ω = {omega:.5} rad/s from {} extrema",
            if susp.is_empty() { "seed 004" } else { "stiff" },
            ext.len()
        );
        fitted.push((bike, root, sigma, omega));
    }
    let close = |fit: f64, root: f64, tol: f64| (fit - root.abs()).abs() <= tol * root.abs();
    // the stiff truck: the bicycle (1 %, above) and the vehicle's own roots
    let (bike, root, sigma, omega) = fitted[0];
    for (r, tol) in [(bike, 0.01), (root, 1e-3)] {
        assert!(
            close(-sigma, r.re, tol) && close(omega, r.im, tol),
            "{r} vs σ {sigma}, ω {omega}"
        );
    }
    // seed 004's suspension: the vehicle's own roots; tolerance 1e-3: Newmark's period error
    // (ωΔt)²/12 = 2e-6 and the faster roots left after 15 s
    let (_, root, sigma, omega) = fitted[1];
    assert!(
        close(-sigma, root.re, 1e-3) && close(omega, root.im, 1e-3),
        "{root} vs σ {sigma}, ω {omega}"
    );
}

/// (c) Partitioned vs monolithic coupling with the slip law and the driver on the deck (8
/// modes, lateral ones among them), a side-force and yaw-moment pulse while the truck crosses
/// and a friction coefficient low enough that all tyres saturate (|ΣH|/ΣP reaches μ), with the
/// tyres' vertical forces changing under the deck's motion: both solve
/// the same equations. Tolerance 1e-6 of the largest static wheel load on the wheel forces and
/// of each peak on the responses, offset and yaw (the couplings converge to 1e-9 of it).
#[test]
fn monolithic_agrees_with_partitioned_with_the_slip_law() {
    let extra = format!("{DRIVER}[vehicles.model.suspension]\ntyre_friction = 0.05\n");
    let text = scenario(SLIP, &extra, 20.0, 1.0).replace("n_modes = 4", "n_modes = 8");
    let mut case = Case::new(&text, 3.0);
    let mut run = |c: Coupling| {
        case.opts.coupling = c;
        case.run(&mut BodyLoad {
            fs: 30e3,
            mz: 3e3,
            t: (1.2, 1.8),
            pulse: true,
        })
    };
    let (p, m) = (run(Coupling::Partitioned), run(Coupling::Monolithic));
    let (hp, hm) = (p.histories.unwrap(), m.histories.unwrap());
    let mu_max = hp.friction_utilisation[0]
        .iter()
        .fold(0.0f64, |a, &b| a.max(b));
    println!("largest friction utilisation {mu_max}");
    assert!((mu_max - 0.05).abs() < 1e-9, "the tyres must saturate");
    let w_max = 30e3 / 2.0;
    let diff = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    let peak = |a: &[f64]| a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut worst_force = 0.0f64;
    for (a, b) in hp.contact_force.iter().zip(&hm.contact_force) {
        worst_force = worst_force.max(diff(a, b));
    }
    let mut worst = 0.0f64;
    let series = hp.dynamic_values.iter().zip(&hm.dynamic_values).chain([
        (&hp.lateral_offset[0], &hm.lateral_offset[0]),
        (&hp.yaw[0], &hm.yaw[0]),
        (&hp.friction_utilisation[0], &hm.friction_utilisation[0]),
    ]);
    for (a, b) in series {
        worst = worst.max(diff(a, b) / peak(a));
    }
    println!(
        "wheel forces {worst_force:.2e} N ({:.1e} of W), responses, offset, yaw, friction {worst:.2e}; offset peak {:.4e} m",
        worst_force / w_max,
        peak(&hp.lateral_offset[0])
    );
    assert!(worst_force <= 1e-6 * w_max && worst <= 1e-6);
}

/// (d) Options off. Without the new keys a scenario serialises (and so hashes) as before; an
/// explicit `tyre_lateral = "spring"` is the default; and the slip law leaves models without
/// lateral tyre DOFs (moving forces) bit for bit. That the spring law computes what main did is
/// `options_off_simulate_outputs_are_unchanged` (tests/vehicle_safety.rs) against main's files.
#[test]
fn options_off_are_unchanged() {
    let plain = scenario("dt = 0.005", "", 20.0, 1.0);
    let sc = Scenario::parse(&plain, "test").unwrap();
    let toml = toml::to_string(&sc).unwrap();
    for key in [
        "tyre_lateral",
        "driver",
        "tyre_cornering_stiffness",
        "tyre_friction",
    ] {
        assert!(!toml.contains(key), "`{key}` serialised");
    }
    let spring = Scenario::parse(
        &scenario("dt = 0.005\ntyre_lateral = \"spring\"", "", 20.0, 1.0),
        "test",
    )
    .unwrap();
    assert_eq!(spring.solver, sc.solver);
    let forces = |solver: &str| {
        let text = scenario(solver, "", 20.0, 1.0)
            .replace("kind = \"truck3d\"", "kind = \"moving_force\"");
        let case = Case::new(&text, 3.0);
        case.run(&mut wvb::solver::NoLoads)
    };
    let (a, b) = (forces("dt = 0.005"), forces(SLIP));
    for (x, y) in a
        .histories
        .unwrap()
        .dynamic_values
        .iter()
        .zip(&b.histories.unwrap().dynamic_values)
    {
        assert!(x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()));
    }
}

/// Bad inputs are errors naming the key and the fix.
#[test]
fn bad_driver_inputs_name_their_key() {
    let err = |solver: &str, extra: &str| {
        let text = scenario(solver, extra, 20.0, 1.0);
        format!("{:#}", Scenario::parse(&text, "test").unwrap_err())
    };
    let e = err("dt = 0.005", DRIVER);
    assert!(e.contains("tyre_lateral") && e.contains("[driver]"), "{e}");
    let e = err(
        SLIP,
        "[driver]\nlambda1 = 0.2\nlambda2 = 0.7\ndelay_s = 0.001\n",
    );
    assert!(e.contains("delay_s") && e.contains("solver.dt"), "{e}");
    let e = err(
        SLIP,
        "[driver]\nlambda1 = -0.2\nlambda2 = 0.7\ndelay_s = 0.05\n",
    );
    assert!(e.contains("lambda1"), "{e}");
    let e = err(
        SLIP,
        "[driver]\nlambda1 = 0.2\nlambda2 = 0.7\ndelay = 0.05\n",
    );
    assert!(e.contains("delay"), "{e}");
    let e = err(SLIP, "[vehicles.model.suspension]\ntyre_friction = 0.0\n");
    assert!(e.contains("tyre_friction"), "{e}");
    // an unstable loop (seed 000's gains read in rad with a 0.5 s reaction time) stops the run
    let text = scenario(
        SLIP,
        "[driver]\nlambda1 = 0.2\nlambda2 = 0.7\ndelay_s = 0.5\n",
        20.0,
        1.0,
    );
    let case = Case::new(&text, 3.0);
    let e = simulate(
        &case.basis,
        &ModalExtras::default(),
        &case.event,
        &RoadProfile::smooth(),
        &case.opts,
        &mut wvb::solver::NoLoads,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("unstable") && e.contains("allow_unstable") && e.contains("delay_s"),
        "{e}"
    );
}

/// The stability report against roots found independently: Newton's method on the exact
/// characteristic function from a grid of starting points over Re s ∈ [−2, 1], Im s ∈ [0, 10]
/// 1/s. For these drivers the report used to miss the slow oscillatory pair (the unbalanced
/// Padé matrix lost it) and called loops stable that the time response shows unstable.
#[test]
fn stability_report_finds_the_slow_roots() {
    use rustfft::num_complex::Complex64 as C;
    let text = scenario(SLIP, DRIVER, 6000.0, 300.0);
    let case = Case::new(&text, 1.0);
    let bike = Bicycle::of_model(&case.event.models[0], 20.0).unwrap();
    for (l1, l2, eps) in [
        (0.02, 0.02, 0.2),
        (0.01, 0.01, 0.2),
        (0.005, 0.01, 0.1025),
        (0.2, 0.7, 0.05),
    ] {
        let d = wvb::vehicle::lateral::Driver {
            lambda1: l1,
            lambda2: l2,
            delay: eps,
        };
        let mut best: Option<C> = None;
        for i in 0..=12 {
            for j in 0..=20 {
                let mut s = C::new(-2.0 + 0.25 * i as f64, 0.5 * j as f64);
                for _ in 0..100 {
                    let f = bike.characteristic(&d, s);
                    let h = 1e-6 * (1.0 + s.norm());
                    let df = (bike.characteristic(&d, s + h) - bike.characteristic(&d, s - h))
                        / (2.0 * h);
                    let step = f / df;
                    s -= step;
                    if step.norm() < 1e-13 * (1.0 + s.norm()) {
                        break;
                    }
                }
                let converged = bike.characteristic(&d, s).norm() < 1e-9;
                if converged && s.re.is_finite() && best.is_none_or(|b| s.re > b.re + 1e-9) {
                    best = Some(s);
                }
            }
        }
        let best = best.unwrap();
        let st = bike.stability(&d).unwrap();
        println!(
            "({l1}, {l2}, {eps}): report {:.6}, grid {best:.6}",
            st.roots[0]
        );
        assert!(
            (st.max_real - best.re).abs() <= 1e-8 * (1.0 + best.norm())
                && (st.roots[0].im.abs() - best.im.abs()).abs() <= 1e-8 * (1.0 + best.norm()),
            "report {} vs {best}",
            st.roots[0]
        );
    }
}

/// (e) A small campaign (tests/data/campaign_small.toml, 6 samples, 3-D trucks on a rough deck)
/// with the slip law and the driver: identical over 1 and 2 threads, and the lane offset and yaw
/// columns present, one value per sample, finite and ≥ 0 for samples that ran. (Without
/// `allow_unstable` that sample stops with the stability error naming the `[driver]` keys.)
#[test]
fn slip_campaign_is_identical_over_thread_counts() {
    let text = std::fs::read_to_string(common::repo("tests/data/campaign_small.toml"))
        .unwrap()
        .replace(
            "free_vibration = 0.5",
            "free_vibration = 0.5\ntyre_lateral = \"slip\"",
        )
        .replace(
            "../../traffic_data/sutong_day.csv",
            common::repo("traffic_data/sutong_day.csv")
                .to_str()
                .unwrap(),
        );
    // the campaign's trucks at their own speeds are not all stable with this driver (one sample
    // has a truck with a root at +0.035 ± 1.22i 1/s, slow against the 30 s windows): run anyway
    let text = format!("{text}\n{DRIVER}allow_unstable = true\n");
    let dir = common::tmp("lateral_campaign");
    std::fs::create_dir_all(&dir).unwrap();
    let sc = dir.join("scenario.toml");
    std::fs::write(&sc, text).unwrap();
    let run = |out: &str, threads: &str| {
        let out = dir.join(out);
        common::ok(
            common::wvb()
                .arg("run")
                .arg(&sc)
                .args(["--quiet", "--samples", "6", "--threads", threads, "--out"])
                .arg(&out),
        );
        out
    };
    let (a, b) = (run("t1", "1"), run("t2", "2"));
    let ta = common::samples(&a);
    common::assert_same_results(&ta, &common::samples(&b), "slip campaign: threads 1 vs 2");
    let (id, status) = (ta.u64s("sample_id").unwrap(), ta.strs("status").unwrap());
    let (off, yaw) = (
        ta.f64s("max_lane_offset_m").unwrap(),
        ta.f64s("max_yaw_rad").unwrap(),
    );
    let mut ran = 0;
    for k in 0..ta.n_rows() {
        let first = id.iter().position(|&i| i == id[k]).unwrap();
        assert_eq!(off[k].to_bits(), off[first].to_bits());
        if status[k] == "ok" {
            ran += 1;
            assert!(
                off[k] >= 0.0 && off[k].is_finite() && yaw[k] >= 0.0,
                "row {k}"
            );
        }
    }
    println!(
        "rows ok {ran}; largest offset {:?} m",
        off.iter().cloned().fold(0.0f64, f64::max)
    );
    assert!(ran > 0);
}

/// Why the report takes the whole vehicle's roots (docs/vehicles.md): seed 000's gains read in
/// rad/m and rad·s/m with ε = 0.05 s give a stable equivalent bicycle (rightmost root −0.287
/// 1/s), but the 3-D truck on seed 004's lateral suspension (its tyre-force lag C_α/(V k) =
/// 0.067 s and the roll) is unstable: its own roots have a pair in the right half-plane, and
/// after a small side-force pulse the lane offset grows.
#[test]
fn seed000_gains_are_unstable_on_the_compliant_truck() {
    let driver = "[driver]\nlambda1 = 0.2\nlambda2 = 0.7\ndelay_s = 0.05\n";
    let mut case = Case::new(&scenario(SLIP, driver, 6000.0, 300.0), 12.0);
    case.opts.allow_unstable_driver = true;
    let st = driver_stability(&case.event, &case.opts).unwrap()[0]
        .clone()
        .unwrap();
    assert!(
        st.bicycle.stable() && (st.bicycle.max_real + 0.287).abs() < 1e-3,
        "{:?}",
        st.bicycle.roots[0]
    );
    println!("the vehicle's rightmost root {:.5}", st.vehicle.roots[0]);
    assert!(!st.stable(), "the vehicle's own roots say unstable");
    let r = case.run(&mut BodyLoad {
        fs: 300.0,
        mz: 0.0,
        t: (0.0, 0.2),
        pulse: true,
    });
    let h = r.histories.as_ref().unwrap();
    let peak = |t0: f64, t1: f64| {
        h.time
            .iter()
            .zip(&h.lateral_offset[0])
            .filter(|(t, _)| (t0..t1).contains(*t))
            .fold(0.0f64, |m, (_, y)| m.max(y.abs()))
    };
    let (early, late) = (peak(1.0, 3.0), peak(10.0, 12.0));
    println!(
        "|Y| peak 1–3 s {early:.3e} m, 10–12 s {late:.3e} m: growth {:.1}×",
        late / early
    );
    assert!(late > 10.0 * early);
}

/// Contact positions with the slip law: every contact sits at its wheel's lateral displacement
/// (the step's start), so a uniform wheel displacement of 0.5 m (vehicle axes) puts the deck
/// shapes and the contact Y where a lane 0.5·d further along Y puts them (d the travel
/// direction), for both directions; without offsets (the spring law) they stay on the lane.
#[test]
fn contacts_follow_the_wheels_lateral_offsets() {
    use wvb::solver::kinematics::Kinematics;
    for dir in ["increasing", "decreasing"] {
        let text = scenario(SLIP, "", 0.0, 0.2)
            .replace("lane = 1", &format!("lane = 1\ndirection = \"{dir}\""))
            .replace("n_modes = 4", "n_modes = 8");
        let case = Case::new(&text, 3.0);
        let d = if dir == "increasing" { 1.0 } else { -1.0 };
        let m = &case.event.models[0];
        let mut u = vec![0.0; m.n_dof()];
        for c in &m.contacts {
            u[c.lateral_spring.unwrap().dof] = 0.5;
        }
        let road = RoadProfile::smooth();
        let mut moved = Kinematics::new(&case.basis, &case.event, &case.opts);
        moved.update(&case.basis, &case.event, &road, 1.0, Some(&u));
        moved.form_shapes(&case.basis, &case.event);
        let mut shifted_event = case.event.clone();
        shifted_event.placements[0].lane_y += d * 0.5;
        let mut shifted = Kinematics::new(&case.basis, &shifted_event, &case.opts);
        shifted.update(&case.basis, &shifted_event, &road, 1.0, None);
        shifted.form_shapes(&case.basis, &shifted_event);
        let mut lane = Kinematics::new(&case.basis, &case.event, &case.opts);
        lane.update(&case.basis, &case.event, &road, 1.0, None);
        lane.form_shapes(&case.basis, &case.event);
        assert!(moved.geom.iter().all(|g| g.on_deck));
        for (a, b) in moved.geom.iter().zip(&shifted.geom) {
            assert!((a.y - b.y).abs() < 1e-12, "{dir}: y {} vs {}", a.y, b.y);
        }
        let scale = shifted.phi.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let diff = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        };
        assert!(diff(&moved.phi, &shifted.phi) <= 1e-12 * scale);
        // and the offset matters: the torsion-carrying shapes differ from the lane's
        let change = diff(&moved.phi, &lane.phi) / scale;
        println!("{dir}: largest change of φ from the lane position {change:.3e} of the largest φ");
        assert!(change > 1e-3);
    }
}

/// `wvb simulate` with the slip law and the driver: it prints each vehicle's closed-loop report
/// before the run, writes the lane offset and yaw histories, and refuses an unstable loop
/// naming the `[driver]` keys unless `allow_unstable = true`.
#[test]
fn simulate_prints_the_report_and_writes_the_lateral_histories() {
    let dir = common::tmp("lateral_simulate");
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, driver: &str| {
        let path = dir.join(name);
        std::fs::write(&path, scenario(SLIP, driver, 20.0, 1.0)).unwrap();
        path
    };
    let sc = write("stable.toml", DRIVER);
    let out = dir.join("out");
    let text = common::ok(
        common::wvb()
            .arg("simulate")
            .arg(&sc)
            .arg("--out")
            .arg(&out),
    );
    assert!(
        text.contains("(equivalent bicycle -0.2662 ± 0.8218i): stable"),
        "{text}"
    );
    let h = wvb::output::table::read_parquet(&out.join("histories.parquet")).unwrap();
    for c in ["truck_lateral_offset_m", "truck_yaw_rad"] {
        assert!(h.f64s(c).unwrap().iter().all(|v| v.is_finite()), "{c}");
    }
    let unstable = "[driver]\nlambda1 = 0.2\nlambda2 = 0.7\ndelay_s = 0.5\n";
    let sc = write("unstable.toml", unstable);
    let o = common::wvb()
        .arg("simulate")
        .arg(&sc)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("allow_unstable"),
        "{err}"
    );
    let sc = write(
        "allowed.toml",
        &format!("{unstable}allow_unstable = true\n"),
    );
    let text = common::ok(
        common::wvb()
            .arg("simulate")
            .arg(&sc)
            .arg("--out")
            .arg(&out),
    );
    assert!(text.contains("UNSTABLE"), "{text}");
}

/// `[bridge] deck_surface_height_m = z`: the contacts' lateral shapes are those of the running
/// surface, ψ_n = v_n − z·θ_n, so the deck's torsion moves the tyres sideways. Checked against the
/// basis's own v and θ at each on-deck contact (θ linear between the stations, as the vertical
/// surface shapes read it), and z absent is z = 0 bit for bit. Tolerance 1e-12 of the largest
/// shape value: the same products summed in another order.
#[test]
fn contacts_read_the_torsion_at_the_running_surface() {
    let z = 1.5;
    let plain = scenario("dt = 0.005", "", 20.0, 1.0).replace("n_modes = 4", "n_modes = 8");
    let raised = plain.replace(
        "[bridge]\n",
        &format!("[bridge]\ndeck_surface_height_m = {z}\n"),
    );
    let (a, b) = (Case::new(&plain, 3.0), Case::new(&raised, 3.0));
    assert_eq!(b.opts.deck_surface_height, z);
    let road = RoadProfile::smooth();
    let (mut ka, mut kb) = (
        Kinematics::new(&a.basis, &a.event, &a.opts),
        Kinematics::new(&b.basis, &b.event, &b.opts),
    );
    let n = a.basis.n_modes();
    let (mut v, mut th0, mut th1) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut checked, mut torsion_part) = (0, 0.0f64);
    for t in [1.3, 1.8, 2.2] {
        ka.update(&a.basis, &a.event, &road, t, None);
        kb.update(&b.basis, &b.event, &road, t, None);
        ka.form_shapes(&a.basis, &a.event);
        kb.form_shapes(&b.basis, &b.event);
        for (ci, g) in kb.geom.iter().enumerate() {
            let model = &b.event.models[kb.instances[g.instance].model];
            if !g.on_deck || model.contacts[g.contact].lateral_spring.is_none() {
                continue;
            }
            let loc = b.basis.deck.locate(g.x).unwrap();
            b.basis.deck.lateral(loc, &mut v);
            // θ at the contact from the vertical surface shapes at Y = 0 and Y = 1
            let mut d = vec![0.0; n];
            b.basis.deck.vertical(loc, 0.0, &mut th0, &mut d);
            b.basis.deck.vertical(loc, 1.0, &mut th1, &mut d);
            let (pa, pb) = (ka.shapes().psi(ci), kb.shapes().psi(ci));
            let scale = v.iter().fold(1e-300f64, |m, x| m.max(x.abs()));
            for m in 0..n {
                assert_eq!(
                    pa[m].to_bits(),
                    v[m].to_bits(),
                    "z absent: contact {ci} mode {m}"
                );
                let want = v[m] - z * (th1[m] - th0[m]);
                torsion_part = torsion_part.max((z * (th1[m] - th0[m])).abs() / scale);
                assert!(
                    (pb[m] - want).abs() <= 1e-12 * scale.max(z * (th1[m] - th0[m]).abs()),
                    "contact {ci} mode {m}: {} vs {want}",
                    pb[m]
                );
            }
            checked += 1;
        }
    }
    assert!(checked >= 4, "only {checked} contacts on the deck");
    // the girder's torsion modes make the surface shapes differ from the spine's
    assert!(torsion_part > 1e-3, "torsion part {torsion_part}");
}

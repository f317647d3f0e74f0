//! Standalone validation of the rail vehicle (docs/rail.md §Validation): kinematic hunting of a
//! wheelset, the car's linear critical speed against an eigenvalue analysis written here
//! independently, the rigid-mass limit of a stiff car, the track irregularity spectra, and the
//! safety and ride indices on hand cases.

mod common;

use std::f64::consts::TAU;

use common::spectral::{
    band_interval, bands, bin_power, dft, max_lagged_slope_correlation, seed_offset, simpson_log,
};
use faer::Mat;
use wvb::field::track::{self, TrackConfig, TrackPlan, TrackSpectrumKind};
use wvb::linalg::{DMat, Lu};
use wvb::shared::GRAVITY;
use wvb::vehicle::rail::car::{self, N_DOF};
use wvb::vehicle::rail::safety::{self, limits, sperling_index, sperling_sine};
use wvb::vehicle::rail::{
    RailCar, RailCarParams, RailInput, RideDirection, SafetyIndices, WheelForces, WheelsetContact,
};

// ---------------------------------------------------------------------------------------------
// Kinematic hunting of a single wheelset
// ---------------------------------------------------------------------------------------------

/// A free wheelset (no suspension) of the metro car on a rigid straight track: its library
/// contact law, the mass and yaw inertia of the car's wheelsets.
struct FreeWheelset {
    m: [f64; 2],
    k: [[f64; 2]; 2],
    c: [[f64; 2]; 2],
}

fn free_wheelset(v: f64, spin: bool) -> (FreeWheelset, WheelsetContact) {
    let p = RailCarParams::metro();
    let law = WheelsetContact::new(&p.wheel_rail, p.axle_load()).unwrap();
    let law = if spin { law } else { law.without_spin() };
    let (k, c) = law.matrices(v);
    let m = [p.wheelset.mass, p.wheelset.yaw_inertia];
    (FreeWheelset { m, k, c }, law)
}

/// Eigenvalues of the first-order form of `M q̈ + C q̇ + K q = 0` (diagonal M).
fn state_eigenvalues(
    m: &[f64],
    k: &dyn Fn(usize, usize) -> f64,
    c: &dyn Fn(usize, usize) -> f64,
) -> Vec<faer::c64> {
    let n = m.len();
    let a = Mat::<f64>::from_fn(2 * n, 2 * n, |i, j| {
        if i < n {
            f64::from(j == n + i)
        } else if j < n {
            -k(i - n, j) / m[i - n]
        } else {
            -c(i - n, j - n) / m[i - n]
        }
    });
    a.eigenvalues().unwrap()
}

/// Wavelength (m) of the oscillatory eigenvalue pair of the free wheelset at speed v.
fn wheelset_eigen_wavelength(v: f64, spin: bool) -> f64 {
    let (w, _) = free_wheelset(v, spin);
    let ev = state_eigenvalues(&w.m, &|i, j| w.k[i][j], &|i, j| w.c[i][j]);
    let osc: Vec<_> = ev.iter().filter(|z| z.im > 1e-9).collect();
    assert_eq!(osc.len(), 1, "one oscillatory pair: {ev:?}");
    TAU * v / osc[0].im
}

/// Klingel: a free wheelset of cone λ, radius r₀, contact half distance b snakes with
/// wavelength 2π√(r₀ b/λ) in the kinematic limit (inertia negligible, V → 0).
///
/// Without spin creep, from the eigenvalues: without inertia, the gravitational stiffness
/// k_g = Wλ/b turns the kinematic equations into s² + (k_g V/(2f₂₂)) s + V²λ/(b r₀) = 0, whose
/// wavelength 2π/√(λ/(b r₀) − (k_g/(4f₂₂))²) differs from Klingel's by ½(k_g/(4f₂₂))² b r₀/λ
/// ≈ 1.6e-7; inertia enters through ε = m V ω/(2f₂₂) ≈ 5e-4 at 4 m/s and shifts the frequency at
/// second order, ε² ≈ 2.5e-7: the eigenvalue wavelength is within 5e-7 of that massless value up
/// to 4 m/s and within 1e-6 of Klingel's. From a time simulation (RK4, Δt = 20 µs, well inside
/// the stability of the creep-damped modes, rate 2f₂₂/(mV) ≈ 6000/s at 2 m/s): the distance
/// between alternate zero crossings of y over three wavelengths matches the eigenvalue wavelength
/// to 1e-4 (the crossing interpolation error at 2 m/s·20 µs steps is < 1e-6 m).
///
/// With spin creep the massless law is not Klingel's: per unit length (s = d/dx) the lateral
/// balance 2f₂₂(sy − ψ) + k_g y + 2f₂₃ sψ = 0 and the yaw balance
/// 2f₁₁bλy/r₀ + 2(f₁₁b² + f₃₃) sψ − 2f₂₃(sy − ψ) = 0 give (the f₂₂f₂₃ s terms cancel)
/// c₂s² + c₁s + c₀ = 0 with c₂ = (f₁₁b² + f₃₃)f₂₂ + f₂₃², c₁ = (f₁₁b² + f₃₃)k_g/2 − f₁₁bλf₂₃/r₀,
/// c₀ = f₁₁bλf₂₂/r₀ + f₂₃k_g/2. Spin moves c₀/c₂ from λ/(br₀) by the relative amounts
/// f₂₃Wr₀/(2f₁₁f₂₂b²) − f₃₃/(f₁₁b²) − f₂₃²/(f₁₁b²f₂₂), each of order (contact size / gauge)²
/// ≈ 1e-5, and its f₂₃ term in c₁ changes the creep damping (c₁/(2c₂))² (3e-7 of λ/(br₀)): the
/// kinematic wavelength of a coned wheelset with spin is Klingel's to order 1e-5, not to 1e-6,
/// whatever the creep coefficients' scale (4.4e-6 for the metro wheel). Inertia now enters at
/// first order, through the term m V² f₂₃ s² of the characteristic equation (relative shift
/// m V² f₂₃/(4c₂), 2.4e-6 at 4 m/s, falling as V²): the eigenvalues approach this massless law
/// with spin as V → 0, within 5e-7 at 1 m/s.
/// Twice the first-order inertia shift m V² f₂₃/(4c₂) of the wavelength with spin (above).
fn law_inertia(v: f64, f23: f64, c2: f64) -> f64 {
    let m = RailCarParams::metro().wheelset.mass;
    m * v * v * f23 / (2.0 * c2)
}

#[test]
fn wheelset_hunting_wavelength_is_klingels() {
    let (_, law) = free_wheelset(1.0, true);
    let klingel = TAU * (law.r0 * law.b / law.conicity).sqrt();
    let p = RailCarParams::metro();
    assert!((p.wheel_rail.klingel_wavelength() / klingel - 1.0).abs() < 1e-15);
    let kg = law.axle_load * law.conicity / law.b;
    let massless = TAU / (law.conicity / (law.b * law.r0) - (kg / (4.0 * law.f22)).powi(2)).sqrt();
    // the massless law with spin (documentation above)
    let (f11, f22, f23, f33) = (law.f11, law.f22, law.f23, law.f33);
    let yaw = f11 * law.b * law.b + f33;
    let c2 = yaw * f22 + f23 * f23;
    let c1 = yaw * kg / 2.0 - f11 * law.b * law.conicity * f23 / law.r0;
    let c0 = f11 * law.b * law.conicity * f22 / law.r0 + f23 * kg / 2.0;
    let massless_spin = TAU / (c0 / c2 - (c1 / (2.0 * c2)).powi(2)).sqrt();
    let shift = massless_spin / massless - 1.0;
    // first order: the spin terms of c₀/c₂ and the change of the squared creep damping
    // (c₁/(2c₂))² from (k_g/(4f₂₂))², both relative to λ/(br₀)
    let omega2 = law.conicity / (law.b * law.r0);
    let damping2 = (c1 / (2.0 * c2)).powi(2) - (kg / (4.0 * f22)).powi(2);
    let predicted = -0.5
        * (f23 * law.axle_load * law.r0 / (2.0 * f11 * f22 * law.b * law.b)
            - f33 / (f11 * law.b * law.b)
            - f23 * f23 / (f11 * law.b * law.b * f22)
            - damping2 / omega2);
    eprintln!(
        "rail: spin creep f23 = {f23:.1} N·m, f33 = {f33:.2} N·m²: massless wavelength \
         {massless_spin:.6} m with spin, {massless:.6} m without (shift {shift:.2e}, first order \
         {predicted:.2e})"
    );
    // the closed form's first-order shift (its second order is ~(1e-5)²)
    assert!((shift - predicted).abs() < 1e-9, "{shift} vs {predicted}");
    let speeds = [4.0, 2.0, 1.0];
    for spin in [false, true] {
        let reference = if spin { massless_spin } else { massless };
        let klingel_errs: Vec<f64> = speeds
            .iter()
            .map(|&v| (wheelset_eigen_wavelength(v, spin) / klingel - 1.0).abs())
            .collect();
        let errs: Vec<f64> = speeds
            .iter()
            .map(|&v| (wheelset_eigen_wavelength(v, spin) / reference - 1.0).abs())
            .collect();
        eprintln!(
            "rail: spin {spin}: Klingel wavelength {klingel:.4} m; eigenvalue wavelength vs \
             Klingel at 4 / 2 / 1 m/s: {:.2e} / {:.2e} / {:.2e}; vs the massless law {:.2e} / \
             {:.2e} / {:.2e}",
            klingel_errs[0], klingel_errs[1], klingel_errs[2], errs[0], errs[1], errs[2]
        );
        if spin {
            // inertia enters at first order through the spin coupling: the m V² f₂₃ s² term of
            // the characteristic equation shifts the wavelength by m V² f₂₃/(4c₂) (2.4e-6 at
            // 4 m/s); bound: twice that, and the massless limit at 1 m/s within 5e-7
            for (&v, &e) in speeds.iter().zip(&errs) {
                let bound = law_inertia(v, f23, c2);
                assert!(e < bound, "{v} m/s: {e} vs {bound}");
            }
            assert!(errs[2] < 5e-7, "{errs:?}");
        } else {
            assert!(errs.iter().all(|&e| e < 5e-7), "{errs:?}");
            assert!(klingel_errs.iter().all(|&e| e < 1e-6), "{klingel_errs:?}");
        }
    }
    // with spin, Klingel's to the order of the spin terms above
    assert!(shift.abs() < 2e-5, "{shift}");

    // Time simulation at 2 m/s from a lateral offset of 1 mm.
    let v = 2.0;
    for spin in [false, true] {
        let (w, _) = free_wheelset(v, spin);
        let accel = |s: &[f64; 4]| -> [f64; 4] {
            let mut d = [s[2], s[3], 0.0, 0.0];
            for i in 0..2 {
                let f =
                    -(w.k[i][0] * s[0] + w.k[i][1] * s[1] + w.c[i][0] * s[2] + w.c[i][1] * s[3]);
                d[2 + i] = f / w.m[i];
            }
            d
        };
        let dt = 2e-5;
        let mut s = [1e-3, 0.0, 0.0, 0.0];
        let mut t = 0.0;
        let mut crossings = Vec::new();
        let lambda_eig = wheelset_eigen_wavelength(v, spin);
        while crossings.len() < 7 && t < 10.0 * lambda_eig / v {
            let k1 = accel(&s);
            let add = |a: &[f64; 4], b: &[f64; 4], h: f64| std::array::from_fn(|i| a[i] + h * b[i]);
            let k2 = accel(&add(&s, &k1, 0.5 * dt));
            let k3 = accel(&add(&s, &k2, 0.5 * dt));
            let k4 = accel(&add(&s, &k3, dt));
            let next: [f64; 4] = std::array::from_fn(|i| {
                s[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
            if s[0] != 0.0 && s[0].signum() != next[0].signum() {
                let frac = s[0] / (s[0] - next[0]);
                crossings.push(v * (t + frac * dt));
            }
            s = next;
            t += dt;
        }
        assert_eq!(crossings.len(), 7, "three wavelengths simulated");
        let lambda_sim = (crossings[6] - crossings[0]) / 3.0;
        eprintln!(
            "rail: spin {spin}: simulated wavelength at 2 m/s {lambda_sim:.5} m, eigenvalues \
             {lambda_eig:.5} m"
        );
        assert!((lambda_sim / lambda_eig - 1.0).abs() < 1e-4);
        assert!((lambda_sim / klingel - 1.0).abs() < 1e-4);
    }
}

// ---------------------------------------------------------------------------------------------
// Critical speed of the car: an independent lateral model
// ---------------------------------------------------------------------------------------------

/// The lateral equations of the car on a straight rigid track, written out by hand from the
/// spring deflections (lateral, roll and yaw only: on a symmetric straight track they decouple
/// from bounce and pitch). DOFs: body y, φ, ψ (0–2); bogie j y, φ, ψ (3 + 3j …); wheelset k y, ψ
/// (9 + 2k, 10 + 2k). Returns (M diagonal, K, C) at speed v.
fn lateral_model(p: &RailCarParams, law: &WheelsetContact, v: f64) -> (Vec<f64>, DMat, DMat) {
    let n = 17;
    let mut k = DMat::zeros(n, n);
    let mut c = DMat::zeros(n, n);
    // spring of stiffness ks and damping cs on the deflection g·q
    let mut add = |g: &[(usize, f64)], ks: f64, cs: f64| {
        for &(i, gi) in g {
            for &(j, gj) in g {
                k[(i, j)] += ks * gi * gj;
                c[(i, j)] += cs * gi * gj;
            }
        }
    };
    let (s, pr) = (&p.secondary, &p.primary);
    let e1 = p.body.height - s.height; // body centre above the secondary springs
    let e2 = s.height - p.bogie.height; // secondary springs above the bogie centre
    let e3 = p.bogie.height - pr.height; // bogie centre above the primary springs
    let (lc, lt) = (p.bogie_half_spacing, p.wheelbase_half);
    let (ds, dp) = (s.half_spacing, pr.half_spacing);
    for j in 0..2 {
        let sj = if j == 0 { 1.0 } else { -1.0 };
        let (ty, tr, tw) = (3 + 3 * j, 4 + 3 * j, 5 + 3 * j);
        // secondary lateral, two sides: y_c + e1 φ_c + s lc ψ_c − (y_t − e2 φ_t)
        let g = [(0, 1.0), (1, e1), (2, sj * lc), (ty, -1.0), (tr, e2)];
        add(&g, 2.0 * s.k[1], 2.0 * s.c[1]);
        // secondary vertical, side ±ds: ±ds (φ_c − φ_t); both sides give 2·ds²
        add(&[(1, ds), (tr, -ds)], 2.0 * s.k[2], 2.0 * s.c[2]);
        // secondary longitudinal, side ±ds: ∓ds (ψ_c − ψ_t)
        add(&[(2, ds), (tw, -ds)], 2.0 * s.k[0], 2.0 * s.c[0]);
        for a in 0..2 {
            let sa = if a == 0 { 1.0 } else { -1.0 };
            let (wy, wpsi) = (9 + 2 * (2 * j + a), 10 + 2 * (2 * j + a));
            // primary lateral, two sides: y_t + e3 φ_t + s lt ψ_t − y_w
            add(
                &[(ty, 1.0), (tr, e3), (tw, sa * lt), (wy, -1.0)],
                2.0 * pr.k[1],
                2.0 * pr.c[1],
            );
            // primary vertical: ±dp φ_t (the wheelset does not roll on a perfect track)
            add(&[(tr, dp)], 2.0 * pr.k[2], 2.0 * pr.c[2]);
            // primary longitudinal: ∓dp (ψ_t − ψ_w)
            add(&[(tw, dp), (wpsi, -dp)], 2.0 * pr.k[0], 2.0 * pr.c[0]);
        }
    }
    // Wheel–rail: F_y = −2f22 (ẏ/V − ψ) − W λ y / b, M_z = −2 f11 b (λ y / r0 + b ψ̇ / V).
    let w = law.axle_load;
    for ws in 0..4 {
        let (wy, wpsi) = (9 + 2 * ws, 10 + 2 * ws);
        c[(wy, wy)] += 2.0 * law.f22 / v;
        k[(wy, wpsi)] -= 2.0 * law.f22;
        k[(wy, wy)] += w * law.conicity / law.b;
        k[(wpsi, wy)] += 2.0 * law.f11 * law.b * law.conicity / law.r0;
        c[(wpsi, wpsi)] += 2.0 * law.f11 * law.b * law.b / v;
        // Spin, per wheel: ξ_sp = ψ̇/V ∓ sin δ/r0 (its constant part is a static force pair that
        // cancels), F_y = −f23 ξ_sp, M_z = f23 ξ_y − f33 ξ_sp with ξ_y = ẏ/V − ψ.
        for _wheel in 0..2 {
            c[(wy, wpsi)] += law.f23 / v;
            c[(wpsi, wy)] -= law.f23 / v;
            k[(wpsi, wpsi)] += law.f23;
            c[(wpsi, wpsi)] += law.f33 / v;
        }
    }
    let mut m = vec![p.body.mass, p.body.roll_inertia, p.body.yaw_inertia];
    for _ in 0..2 {
        m.extend([p.bogie.mass, p.bogie.roll_inertia, p.bogie.yaw_inertia]);
    }
    for _ in 0..4 {
        m.extend([p.wheelset.mass, p.wheelset.yaw_inertia]);
    }
    (m, k, c)
}

fn lateral_growth(p: &RailCarParams, law: &WheelsetContact, v: f64) -> f64 {
    let (m, k, c) = lateral_model(p, law, v);
    state_eigenvalues(&m, &|i, j| k[(i, j)], &|i, j| c[(i, j)])
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The library's critical speed (23-DOF assembly from 3-D point kinematics and constraint
/// projection) against the hand-written lateral model above, for three conicities, with and
/// without spin creep.
///
/// Both are the same linear physics, so their hunting eigenvalues agree to round-off (checked at
/// 1.2 V_cr to 1e-9 relative) and the two critical speeds, each found by bisection to 1e-4 m/s,
/// agree to 2e-4 m/s. Bounce and pitch modes are the library's only extra eigenvalues; they stay
/// damped, so they do not move the crossing.
#[test]
fn critical_speed_matches_an_independent_lateral_eigenanalysis() {
    for lambda in [0.05, 0.1, 0.2] {
        for spin in [false, true] {
            let mut p = RailCarParams::metro();
            p.wheel_rail.conicity = lambda;
            p.spin_creep = spin;
            // the geometric terms' own number (the hand model has none)
            let v_geo = RailCar::new(&p)
                .unwrap()
                .critical_speed(1.0, 200.0, 80, 1e-4)
                .expect("hunting below 200 m/s");
            eprintln!(
                "rail: λ = {lambda}, spin {spin}: critical speed with the geometric stiffness \
                 {v_geo:.4} m/s"
            );
            p.geometric_stiffness = false;
            let car = RailCar::new(&p).unwrap();
            assert_eq!(car.contact.f23 > 0.0, spin);
            let v_lib = car
                .critical_speed(1.0, 200.0, 80, 1e-4)
                .expect("hunting below 200 m/s");
            // independent bisection on the hand-written model
            let (mut lo, mut hi) = (1.0, 200.0);
            assert!(lateral_growth(&p, &car.contact, lo) < 0.0);
            assert!(lateral_growth(&p, &car.contact, hi) > 0.0);
            // the hand model is stable up to the crossing on this coarse grid (single crossing)
            let grid: Vec<f64> = (1..80).map(|i| 200.0 * i as f64 / 80.0).collect();
            let first_unstable = grid
                .iter()
                .copied()
                .find(|&v| lateral_growth(&p, &car.contact, v) > 0.0)
                .unwrap();
            hi = hi.min(first_unstable);
            lo = lo.max(first_unstable - 2.5);
            while hi - lo > 1e-4 {
                let mid = 0.5 * (lo + hi);
                if lateral_growth(&p, &car.contact, mid) > 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            let v_test = 0.5 * (lo + hi);
            let g_lib = car.max_growth_rate(1.2 * v_test);
            let g_test = lateral_growth(&p, &car.contact, 1.2 * v_test);
            eprintln!(
                "rail: λ = {lambda}, spin {spin}: critical speed library {v_lib:.4} m/s \
                 ({:.1} km/h), independent {v_test:.4} m/s; growth at 1.2 V_cr {g_lib:.6} vs \
                 {g_test:.6} 1/s",
                v_lib * 3.6
            );
            assert!((v_lib - v_test).abs() < 2e-4, "{v_lib} vs {v_test}");
            assert!((g_lib / g_test - 1.0).abs() < 1e-9, "{g_lib} vs {g_test}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Stiff suspensions: the car becomes a rigid mass
// ---------------------------------------------------------------------------------------------

/// The static contact-angle forces of the rail on each wheel of a centred wheelset [left,
/// right] (N): the spin creep force −f₂₃ξ_sp with ξ_sp = ∓sin δ/r₀, δ = arctan λ (outwards on
/// both wheels), plus the lateral part ∓(W/2) sin δ of the static normal force (inwards).
fn static_spin_forces(car: &RailCar) -> [f64; 2] {
    let wr = &car.params.wheel_rail;
    let sin_d = wr.conicity.atan().sin();
    let spin = car.contact.f23 * sin_d / wr.wheel_radius;
    assert!(spin > 2e3, "{spin} N: spin creep on");
    let f = spin - 0.5 * car.params.axle_load() * sin_d;
    [f, -f]
}

/// The metro car with every suspension stiffness multiplied by `s` and no damping (without the
/// geometric stiffness, which does not scale with the springs).
fn stiff_car(s: f64) -> RailCar {
    let mut p = RailCarParams::metro();
    p.geometric_stiffness = false;
    for st in [&mut p.primary, &mut p.secondary] {
        st.k = st.k.map(|k| k * s);
        st.c = [0.0; 3];
    }
    RailCar::new(&p).unwrap()
}

fn rails_uniform(z: f64, z_acc: f64) -> [RailInput; 4] {
    [RailInput {
        z: [z, z],
        z_acc: [z_acc, z_acc],
        ..Default::default()
    }; 4]
}

/// At rest the wheel loads are the weight shares exactly: every wheel carries 1/8 of the car.
/// Under a harmonic vertical motion of the rails z = A cos ωt (all wheels in phase, the support
/// motion the deck will impose), the total contact force of an undamped car is W − Ω(ω) ω²A·m,
/// which tends to the rigid mass's W + m_total z̈ as the suspensions stiffen: the elastic
/// correction is x + O(x²) with x ∝ (ω/ω_n)² ∝ 1/s, so from s = 10³ (x ≈ 3·10⁻³) to 10⁵ it falls
/// 100·(1 + O(x)) times (checked to ±1 %), and every natural frequency rises as √s (to
/// round-off: K scales exactly).
#[test]
fn stiff_car_is_a_rigid_mass() {
    let car = stiff_car(1.0);
    let p = &car.params;
    let zero = [0.0; N_DOF];
    let f = car.wheel_forces(20.0, &zero, &zero, &rails_uniform(0.0, 0.0));
    let share = GRAVITY * p.total_mass() / 8.0;
    let spin = static_spin_forces(&car);
    for w in &f {
        for s in 0..2 {
            assert!((w.vertical[s] / share - 1.0).abs() < 1e-14, "{w:?}");
            assert!(
                (w.lateral[s] - spin[s]).abs() < 1e-12 * spin[0].abs(),
                "{w:?}"
            );
        }
    }
    let (a, omega) = (1e-3, TAU * 2.0);
    let mut corrections = Vec::new();
    let mut freqs = Vec::new();
    for s in [1e3, 1e5] {
        let car = stiff_car(s);
        // (K_s − ω²M) q = K_r r: the in-phase steady state of the undamped car.
        let mut dyn_k = car.k_s.clone();
        dyn_k.add_scaled(-omega * omega, &car.m);
        let mut q = vec![0.0; N_DOF];
        car.k_r.mul_vec(&[a; car::N_RAIL], &mut q);
        let lu = Lu::new(&dyn_k).unwrap();
        let mut work = vec![0.0; N_DOF];
        lu.solve_in_place(&mut q, &mut work);
        let rails = rails_uniform(a, -omega * omega * a);
        let total: f64 = car
            .wheel_forces(20.0, &q, &zero, &rails)
            .iter()
            .map(|w| w.vertical[0] + w.vertical[1])
            .sum();
        let rigid = -p.total_mass() * omega * omega * a;
        let dynamic = total - GRAVITY * p.total_mass();
        corrections.push(dynamic / rigid - 1.0);
        // bounce frequency: lowest nonzero frequency of (K_s, M) restricted to the vertical DOFs
        let vert: Vec<usize> = [0, 5, 10]
            .iter()
            .flat_map(|&b| [b + 1, b + 2, b + 4])
            .collect();
        let n = vert.len();
        let kv = Mat::<f64>::from_fn(n, n, |i, j| {
            car.k_s[(vert[i], vert[j])] / car.m[(vert[i], vert[i])]
        });
        let mut ev: Vec<f64> = kv
            .eigenvalues()
            .unwrap()
            .iter()
            .map(|z| z.re.sqrt() / TAU)
            .collect();
        ev.sort_by(|x, y| x.partial_cmp(y).unwrap());
        freqs.push(ev);
    }
    eprintln!(
        "rail: stiff car, elastic correction of the total wheel load at 2 Hz: s = 1e3 {:.3e}, \
         s = 1e5 {:.3e}; bounce {:.2} Hz → {:.2} Hz",
        corrections[0], corrections[1], freqs[0][0], freqs[1][0]
    );
    assert!(corrections[0] > 0.0 && corrections[0] < 0.01);
    let ratio = corrections[0] / corrections[1];
    assert!((ratio / 100.0 - 1.0).abs() < 0.01, "ratio {ratio}");
    for (f0, f1) in freqs[0].iter().zip(&freqs[1]) {
        assert!((f1 / f0 / 10.0 - 1.0).abs() < 1e-9, "{f0} → {f1}");
    }
}

/// Rigid-body invariance of the rail inputs: rails shifted by d laterally and lifted by h under
/// every wheelset move the whole car by (d, h) with no suspension deflection, and the wheel forces
/// stay the static ones (to round-off of the 23-DOF solve).
#[test]
fn uniform_rail_shift_moves_the_car_rigidly() {
    let p = RailCarParams::metro();
    let car = RailCar::new(&p).unwrap();
    let v = 10.0;
    let (k, _) = car.matrices(v);
    let (d, h) = (3e-3, -2e-3);
    let rails = [RailInput {
        y: [d, d],
        z: [h, h],
        ..Default::default()
    }; 4];
    let mut q = vec![0.0; N_DOF];
    car.add_rail_forces(v, &[d; N_DOF], &rails, &mut q);
    let lu = Lu::new(&k).unwrap();
    let mut work = vec![0.0; N_DOF];
    lu.solve_in_place(&mut q, &mut work);
    for (i, name) in RailCar::dof_names().iter().enumerate() {
        let expect = if name.ends_with("_y") {
            d
        } else if name.ends_with("_z") {
            h
        } else {
            0.0
        };
        assert!(
            (q[i] - expect).abs() < 1e-12,
            "{name}: {} vs {expect}",
            q[i]
        );
    }
    let share = 0.5 * p.axle_load();
    let spin = static_spin_forces(&car);
    for w in car.wheel_forces(v, &q, &[0.0; N_DOF], &rails) {
        for ((load, lateral), spin) in w.vertical.iter().zip(&w.lateral).zip(spin) {
            assert!((load / share - 1.0).abs() < 1e-9, "{w:?}");
            assert!((lateral - spin).abs() < 1e-9 * share, "{w:?}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Track irregularity
// ---------------------------------------------------------------------------------------------

/// FRA spectra (per rad/m, cm²) written out here: class 6 constants.
fn fra6(component: usize, omega: f64) -> f64 {
    let (av, aa, ws, wc, k) = (0.0339, 0.0339, 0.4380, 0.8245, 0.25);
    let w2 = omega * omega;
    1e-4 * match component {
        0 => k * av * wc * wc / (w2 * (w2 + wc * wc)),
        2 => k * aa * wc * wc / (w2 * (w2 + wc * wc)),
        _ => 4.0 * k * av * wc * wc / ((w2 + wc * wc) * (w2 + ws * ws)),
    }
}

/// German low-disturbance spectra (per rad/m, m²).
fn german_low(component: usize, omega: f64) -> f64 {
    let (aa, av, ag) = (2.119e-7, 4.032e-7, 0.532e-7);
    let (wc, wr, ws) = (0.8246, 0.0206, 0.4380);
    let w2 = omega * omega;
    let two = (w2 + wr * wr) * (w2 + wc * wc);
    let three = two * (w2 + ws * ws);
    match component {
        0 => av * wc * wc / two,
        1 => 4.0 * av * wc * wc * w2 / three,
        2 => aa * wc * wc / two,
        _ => ag * wc * wc * w2 / three,
    }
}

/// Octave-band PSD of the four components (profile, cross-level, alignment, gauge) within ±5 %
/// of the published spectra (integrated here by Simpson's rule in cycle/m: S(n) = 2π S(Ω = 2πn)),
/// the roughness tests' tolerance (docs/fields.md).
///
/// Records are exactly one synthesis period, so bin powers are unbiased Exp(1)×target. The
/// octaves start at the first bin k_lo = 16 (n_min·N·dx = 16.1), so the first holds bins 16–31;
/// with their unequal weights (between ∝ k⁻² and ∝ k² across the components) ≥ 10 are effective, a
/// per-record relative std ≤ 0.32; with R = 1000 records the band estimate has std ≤ 1 %: ±5 %
/// is ≥ 5σ, and higher octaves hold 2×, 4×… more bins. (Seed offsets via WVB_FIELD_SEED.)
#[test]
fn track_psd_per_octave_matches_fra_and_german_spectra() {
    type Psd = fn(usize, f64) -> f64;
    let families: [(TrackSpectrumKind, Psd, u64); 2] = [
        (TrackSpectrumKind::Fra, fra6, 10_000),
        (TrackSpectrumKind::GermanLow, german_low, 20_000),
    ];
    for (kind, target_fn, seed0) in families {
        let mut cfg = TrackConfig {
            spectrum: kind,
            approach_m: 0.0,
            ..Default::default()
        };
        cfg.class = 6;
        let n = TrackPlan::new(&cfg, 0.0, 100.0).unwrap().grid().n_fft;
        let plan = TrackPlan::new(&cfg, 0.0, (n - 1) as f64 * cfg.dx).unwrap();
        let g = plan.grid().clone();
        assert_eq!((g.n_fft, plan.n_samples()), (n, n), "one period per record");
        assert_eq!(g.k_lo, 16, "the first octave holds 16 bins");
        let r = 1000;
        let nb = g.k_hi - g.k_lo + 1;
        let mut power = vec![vec![0.0; nb]; 4];
        for s in 0..r {
            let comps = plan.components(seed0 + s as u64 + seed_offset());
            for (c, x) in comps.iter().enumerate() {
                let xk = dft(x);
                for (acc, &z) in power[c].iter_mut().zip(&xk[g.k_lo..=g.k_hi]) {
                    *acc += bin_power(z, n);
                }
            }
        }
        let mut worst: f64 = 0.0;
        // octaves of bins from the first bin (k_lo·df is within half a bin of n_min)
        for (first, last) in bands(g.k_lo, g.k_hi, g.df, g.k_lo as f64 * g.df, 2.0) {
            let (a, b) = band_interval(first, last, g.k_lo, g.k_hi, g.df, cfg.n_min, cfg.n_max);
            for (c, pc) in power.iter().enumerate() {
                let target = simpson_log(|nn| TAU * target_fn(c, TAU * nn), a, b, 400);
                let est: f64 = pc[first - g.k_lo..=last - g.k_lo].iter().sum::<f64>() / r as f64;
                let ratio = est / target;
                worst = worst.max((ratio - 1.0).abs());
                assert!(
                    (ratio - 1.0).abs() < 0.05,
                    "{kind:?} component {c}, band {a:.4}–{b:.4} cycle/m: ratio {ratio:.4}"
                );
            }
        }
        eprintln!(
            "rail: track {kind:?}: worst octave-band PSD error {:.2} %",
            worst * 100.0
        );
    }
}

/// The rails are the documented combinations of the components, the generator is deterministic
/// in the seed and independent of the thread count, and the rail geometry look-up reproduces
/// the samples.
#[test]
fn track_rails_are_deterministic_combinations() {
    let cfg = TrackConfig::default();
    let plan = TrackPlan::new(&cfg, 0.0, 300.0).unwrap();
    let a = plan.generate(42);
    assert_eq!(a, track::generate(&cfg, 0.0, 300.0, 42).unwrap());
    let in_pool = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| plan.generate(42))
    };
    assert_eq!(in_pool(1), a);
    assert_eq!(in_pool(2), a);
    assert_ne!(plan.generate(43).z[0], a.z[0]);
    let [zv, c, ya, g] = plan.components(42);
    assert_eq!(a.x0, -100.0);
    assert_eq!(a.n_samples(), 1601);
    for i in [0, 17, 800, 1600] {
        assert!((a.z[0][i] - (zv[i] + 0.5 * c[i])).abs() < 1e-15);
        assert!((a.z[1][i] - (zv[i] - 0.5 * c[i])).abs() < 1e-15);
        assert!((a.y[0][i] - (ya[i] + 0.5 * g[i])).abs() < 1e-15);
        assert!((a.y[1][i] - (ya[i] - 0.5 * g[i])).abs() < 1e-15);
        let geo = a.eval(a.x0 + i as f64 * a.dx);
        for rail in 0..2 {
            assert!((geo.z[rail] - a.z[rail][i]).abs() < 1e-15);
            assert!((geo.y[rail] - a.y[rail][i]).abs() < 1e-15);
        }
    }
    // the perfect track (seed 002's cases without irregularity) is zero everywhere
    let flat = wvb::field::TrackProfile::straight();
    assert_eq!(flat.eval(123.4), wvb::field::track::RailGeometry::default());
    // the slope of the interpolation is the derivative of its value
    let x = 37.3;
    let (g0, g1) = (a.eval(x - 1e-5), a.eval(x + 1e-5));
    let mid = a.eval(x);
    assert!(((g1.z[0] - g0.z[0]) / 2e-5 - mid.z_x[0]).abs() < 1e-6 * mid.z_x[0].abs().max(1e-4));
}

/// No repetition along a 1.5 km bridge (plus the 100 m approach): the largest normalised
/// correlation of the curvature (second difference) of each component with itself at any lag
/// from 10 m to (length − 500 m), over overlaps of ≥ 2000 samples, stays below 0.3, while a
/// deliberately repeated profile reaches > 0.9 at its period (the detector works).
///
/// Sampling error: the field is band-limited to n_max = 1/1.524 cycle/m, a third of the Nyquist
/// wavenumber at dx = 0.25 m, so an overlap of M samples holds ≈ M/3 independent ones: the
/// correlation's std is ≤ √(3/2000) = 0.039, and the largest of ≈ 5000 lags is ≈ 4.5σ ≈ 0.17
/// (measured 0.12–0.17 over four seeds); 0.3 is ≈ 7.7σ.
#[test]
fn track_does_not_repeat_along_a_long_bridge() {
    let cfg = TrackConfig::default();
    let plan = TrackPlan::new(&cfg, 0.0, 1500.0).unwrap();
    assert!(plan.period_m() >= 1600.0);
    let comps = plan.components(7 + seed_offset());
    let diff = |z: &[f64]| -> Vec<f64> { z.windows(2).map(|w| w[1] - w[0]).collect() };
    for (i, z) in comps.iter().enumerate() {
        let (r, lag) = max_lagged_slope_correlation(&diff(z), 40, 2000);
        eprintln!(
            "rail: track component {i}: max |curvature correlation| {:.3}",
            r.abs()
        );
        assert!(
            r.abs() < 0.3,
            "component {i}: {r:.3} at lag {} m",
            lag as f64 * cfg.dx
        );
    }
    let repeated: Vec<f64> = (0..comps[0].len()).map(|i| comps[0][i % 2000]).collect();
    let (r, lag) = max_lagged_slope_correlation(&diff(&repeated), 40, 2000);
    assert!(r > 0.9 && lag % 2000 == 0, "detector: {r} at {lag}");
}

#[test]
fn track_bad_parameters_name_their_key() {
    let bad = |cfg: TrackConfig, key: &str| {
        let e = cfg.validate().unwrap_err();
        assert_eq!(e.key, key, "{e}");
        assert!(e.message.contains(&format!("`{key}`")), "{e}");
        let err = TrackPlan::new(&cfg, 0.0, 100.0).unwrap_err().to_string();
        assert!(err.contains("[track]"), "{err}");
    };
    bad(
        TrackConfig {
            class: 7,
            ..Default::default()
        },
        "class",
    );
    bad(
        TrackConfig {
            dx: 1.0,
            ..Default::default()
        },
        "n_max",
    );
    bad(
        TrackConfig {
            dx: -1.0,
            ..Default::default()
        },
        "dx",
    );
    bad(
        TrackConfig {
            n_min: 1.0,
            ..Default::default()
        },
        "n_min",
    );
    bad(
        TrackConfig {
            approach_m: f64::NAN,
            ..Default::default()
        },
        "approach_m",
    );
    let toml_cfg: TrackConfig = toml::from_str("spectrum = \"german-high\"\ndx = 0.2").unwrap();
    assert_eq!(toml_cfg.spectrum, TrackSpectrumKind::GermanHigh);
    assert!(toml::from_str::<TrackConfig>("clas = 6").is_err());
}

// ---------------------------------------------------------------------------------------------
// Indices
// ---------------------------------------------------------------------------------------------

/// Sperling on sines: W = 3.57 (A³ F(f)/f)^0.1 with A in m/s², i.e. 0.896 (A³ F/f)^0.1 with A in
/// cm/s². Hand values: vertical 0.5 m/s² at 2 Hz, F = 0.325·4 = 1.3:
/// 3.57·(0.125·1.3/2)^0.1 = 3.57·0.08125^0.1 = 2.7774; lateral 0.3 m/s² at 1 Hz, F = 0.8:
/// 3.57·(0.027·0.8)^0.1 = 3.57·0.0216^0.1 = 3.57·0.68146 = 2.4328; vertical 1 m/s² at 10 Hz,
/// F = 400/100 = 4: 3.57·0.4^0.1 = 3.57·0.91244 = 3.2574.
#[test]
fn sperling_index_on_sines() {
    let cases = [
        (RideDirection::Vertical, 0.5, 2.0, 2.7774),
        (RideDirection::Lateral, 0.3, 1.0, 2.4328),
        (RideDirection::Vertical, 1.0, 10.0, 3.2574),
    ];
    for (dir, a, f, hand) in cases {
        let w = sperling_sine(dir, a, f);
        assert!(
            (w - hand).abs() < 1e-4,
            "{dir:?} {a} m/s² {f} Hz: {w} vs {hand}"
        );
        // the cm/s² form
        let cm = 0.896 * ((100.0 * a).powi(3) * safety::sperling_weight(dir, f) / f).powf(0.1);
        assert!((cm / w - 1.0).abs() < 1e-3);
        // a record of whole periods puts the sine on one spectral line
        let dt = 1.0 / 200.0;
        let n = 4000; // 20 s
        let x: Vec<f64> = (0..n)
            .map(|i| a * (TAU * f * i as f64 * dt + 0.3).sin())
            .collect();
        let wr = sperling_index(dir, &x, dt);
        assert!((wr / w - 1.0).abs() < 1e-9, "record {wr} vs {w}");
    }
    // two lines combine as (W₁¹⁰ + W₂¹⁰)^0.1
    let dt = 1.0 / 200.0;
    let x: Vec<f64> = (0..4000)
        .map(|i| {
            let t = i as f64 * dt;
            0.5 * (TAU * 2.0 * t).sin() + 1.0 * (TAU * 10.0 * t).cos()
        })
        .collect();
    let both = sperling_index(RideDirection::Vertical, &x, dt);
    let hand = (2.7774f64.powi(10) + 3.2574f64.powi(10)).powf(0.1);
    assert!((both - hand).abs() < 1e-3, "{both} vs {hand}");
    // outside 0.5–40 Hz the weighting is zero; it is continuous at the corners to 3 %
    assert_eq!(safety::sperling_weight(RideDirection::Vertical, 0.3), 0.0);
    assert_eq!(safety::sperling_weight(RideDirection::Lateral, 45.0), 0.0);
    for (dir, f) in [
        (RideDirection::Vertical, 5.9),
        (RideDirection::Lateral, 5.4),
    ] {
        let (lo, hi) = (
            safety::sperling_weight(dir, f - 1e-9),
            safety::sperling_weight(dir, f + 1e-9),
        );
        assert!((lo / hi - 1.0).abs() < 0.05, "{dir:?}: {lo} / {hi}");
    }
}

/// Q/P, ΔP/P̄, H and D on hand numbers: a wheelset with P = 40 / 80 kN and Q = 30 / −10 kN,
/// the others at the static 60 kN.
#[test]
fn safety_indices_on_hand_cases() {
    let still = WheelForces {
        vertical: [60e3, 60e3],
        lateral: [0.0, 0.0],
    };
    let hit = WheelForces {
        vertical: [40e3, 80e3],
        lateral: [30e3, -10e3],
    };
    let s = SafetyIndices::new(&[hit, still, still, still], 60e3);
    assert_eq!(s.derailment[0], [0.75, 0.125]);
    assert!((s.load_reduction[0][0] - 1.0 / 3.0).abs() < 1e-15);
    assert!((s.load_reduction[0][1] + 1.0 / 3.0).abs() < 1e-15);
    assert_eq!(s.wheelset_lateral[0], 20e3);
    // front bogie: left 100 kN, right 140 kN → D = 40/240
    assert!((s.overturning[0] - 1.0 / 6.0).abs() < 1e-15);
    assert_eq!(s.overturning[1], 0.0);
    assert_eq!(s.maxima(), [0.75, 1.0 / 3.0, 20e3, 1.0 / 6.0]);
    // a lifted wheel is an infinite Q/P
    let lift = WheelForces {
        vertical: [0.0, 120e3],
        lateral: [5e3, 0.0],
    };
    assert!(SafetyIndices::new(&[lift, still, still, still], 60e3).derailment[0][0].is_infinite());
    // Prud'homme: P0 = 120 kN → 0.85 (10 + 40) = 42.5 kN
    assert!((limits::wheelset_lateral(0.85, 120e3) - 42.5e3).abs() < 1e-9);
}

// ---------------------------------------------------------------------------------------------
// A run over a generated track: Newton's law for the whole car, and the indices
// ---------------------------------------------------------------------------------------------

/// The car at 90 km/h (seed 002's speed) over 250 m of FRA class 6 track, integrated here by
/// RK4 (Δt = 0.5 ms: the stiffest eigenvalue of the car at this speed has |λ|Δt ≈ 0.6 (printed),
/// inside RK4's stability region |λΔt| < 2.78).
///
/// Checked at every step: the wheel forces returned by `wheel_forces` satisfy Newton's law for
/// the whole car, ΣP − W_car = Σ m z̈ and ΣH = Σ m ÿ over all seven bodies (the suspension
/// forces are internal), to round-off (1e-9 of the weight). The indices of the run are printed
/// for docs/rail.md; the assertion on them is only that a class-6 track at 90 km/h is far from
/// every safety limit (Q/P < 0.8, ΔP/P̄ < 0.6, D < 0.8) with a body acceleration below 1 m/s².
#[test]
fn run_over_fra6_track_obeys_newton_and_stays_safe() {
    let p = RailCarParams::metro();
    let car = RailCar::new(&p).unwrap();
    let v = 25.0;
    let (k, c) = car.matrices(v);
    let cfg = TrackConfig::default();
    let length = 250.0;
    let prof = track::generate(&cfg, 0.0, length + 20.0, 2026 + seed_offset()).unwrap();
    let dt = 5e-4;
    // stiffest eigenvalue of the car
    let n = N_DOF;
    let minv: Vec<f64> = (0..n).map(|i| 1.0 / car.m[(i, i)]).collect();
    let ev = state_eigenvalues(
        &(0..n).map(|i| car.m[(i, i)]).collect::<Vec<_>>(),
        &|i, j| k[(i, j)],
        &|i, j| c[(i, j)],
    );
    let stiffest = ev.iter().map(|z| z.norm()).fold(0.0, f64::max);
    assert!(
        stiffest * dt < 2.0,
        "RK4 step too long: |λ|Δt = {}",
        stiffest * dt
    );
    let rails_at = |t: f64| -> [RailInput; 4] {
        std::array::from_fn(|w| {
            let x = 10.0 + v * t + car::wheelset_x(&p, w);
            let g = prof.eval(x);
            RailInput {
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
            out[i] = s * minv[i];
        }
    };
    let mut q = vec![0.0; n];
    let mut qd = vec![0.0; n];
    let steps = (length / v / dt) as usize;
    let w_car = GRAVITY * p.total_mass();
    let mut worst_newton: f64 = 0.0;
    let (mut qp, mut dp, mut hh, mut dd): (f64, f64, f64, f64) = (0.0, f64::MIN, 0.0, 0.0);
    let (mut acc_z, mut acc_y) = (Vec::new(), Vec::new());
    let mut a = vec![0.0; n];
    let static_wheel = 0.5 * p.axle_load();
    for step in 0..steps {
        let t = step as f64 * dt;
        accel(t, &q, &qd, &mut a);
        // Newton for the whole car at this instant
        let rails = rails_at(t);
        let wf = car.wheel_forces(v, &q, &qd, &rails);
        let sum_p: f64 = wf.iter().map(|w| w.vertical[0] + w.vertical[1]).sum();
        let sum_h: f64 = wf.iter().map(|w| w.lateral[0] + w.lateral[1]).sum();
        let mut mz = p.body.mass * a[car::BODY + car::Z];
        let mut my = p.body.mass * a[car::BODY + car::Y];
        for b in car::BOGIE {
            mz += p.bogie.mass * a[b + car::Z];
            my += p.bogie.mass * a[b + car::Y];
        }
        for (wi, &ws) in car::WHEELSET.iter().enumerate() {
            mz += p.wheelset.mass * 0.5 * (rails[wi].z_acc[0] + rails[wi].z_acc[1]);
            my += p.wheelset.mass * a[ws];
        }
        worst_newton = worst_newton
            .max((sum_p - w_car - mz).abs() / w_car)
            .max((sum_h - my).abs() / w_car);
        if t > 2.0 {
            // after the run-in from rest
            let s = SafetyIndices::new(&wf, static_wheel);
            let [m1, m2, m3, m4] = s.maxima();
            (qp, dp, hh, dd) = (qp.max(m1), dp.max(m2), hh.max(m3), dd.max(m4));
            acc_z.push(a[car::BODY + car::Z]);
            acc_y.push(a[car::BODY + car::Y]);
        }
        // RK4 on (q, q̇)
        let k1 = (qd.clone(), a.clone());
        let stage = |h: f64, kk: &(Vec<f64>, Vec<f64>)| -> (Vec<f64>, Vec<f64>) {
            let qs: Vec<f64> = (0..n).map(|i| q[i] + h * kk.0[i]).collect();
            let vs: Vec<f64> = (0..n).map(|i| qd[i] + h * kk.1[i]).collect();
            let mut acc = vec![0.0; n];
            accel(t + h, &qs, &vs, &mut acc);
            (vs, acc)
        };
        let k2 = stage(0.5 * dt, &k1);
        let k3 = stage(0.5 * dt, &k2);
        let k4 = stage(dt, &k3);
        for i in 0..n {
            q[i] += dt / 6.0 * (k1.0[i] + 2.0 * k2.0[i] + 2.0 * k3.0[i] + k4.0[i]);
            qd[i] += dt / 6.0 * (k1.1[i] + 2.0 * k2.1[i] + 2.0 * k3.1[i] + k4.1[i]);
        }
    }
    let peak = |x: &[f64]| x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let wz = sperling_index(RideDirection::Vertical, &acc_z, dt);
    let wy = sperling_index(RideDirection::Lateral, &acc_y, dt);
    eprintln!(
        "rail: FRA 6 at 90 km/h, 250 m: |λ|max Δt = {:.2}; Newton residual {worst_newton:.1e} of \
         the weight; max Q/P {qp:.3}, ΔP/P̄ {dp:.3}, |H| {:.2} kN, D {dd:.3}; body acc peak \
         vertical {:.3} / lateral {:.3} m/s²; Sperling W_z {wz:.2}, W_y {wy:.2}",
        stiffest * dt,
        hh / 1e3,
        peak(&acc_z),
        peak(&acc_y)
    );
    assert!(worst_newton < 1e-9, "{worst_newton}");
    assert!(qp < limits::DERAILMENT_EN14363 && dp < limits::LOAD_REDUCTION_TB10621);
    assert!(dd < limits::OVERTURNING_GB5599);
    assert!(peak(&acc_z) < 1.0 && peak(&acc_y) < 1.0);
    assert!(hh < limits::wheelset_lateral(0.85, p.axle_load()));
}

#[test]
fn bad_car_parameters_name_their_key() {
    let check = |edit: &dyn Fn(&mut RailCarParams), key: &str| {
        let mut p = RailCarParams::metro();
        edit(&mut p);
        let e = RailCar::new(&p).unwrap_err();
        assert_eq!(e.key, key, "{e}");
        assert!(
            e.message.contains(&format!("`{key}`")) && e.message.contains("metro"),
            "{e}"
        );
    };
    check(&|p| p.body.mass = -1.0, "mass");
    check(&|p| p.wheelbase_half = 7.0, "wheelbase_half");
    check(&|p| p.primary.k[1] = f64::NAN, "k");
    check(&|p| p.wheel_rail.conicity = 0.0, "conicity");
    check(&|p| p.wheel_rail.poisson_ratio = 0.6, "poisson_ratio");
    check(
        &|p| p.wheel_rail.spin_creep_coefficients = Some([0.0, 50.0]),
        "spin_creep_coefficients",
    );
    assert_eq!(RailCar::dof_names().len(), N_DOF);
    let json = serde_json::to_string(&RailCarParams::metro()).unwrap();
    let back: RailCarParams = serde_json::from_str(&json).unwrap();
    assert_eq!(back, RailCarParams::metro());
    // parameters written before spin creep (no `spin_creep`, no `spin_creep_coefficients`) read
    // as the default, spin creep on
    let mut old: serde_json::Value = serde_json::from_str(&json).unwrap();
    old.as_object_mut().unwrap().remove("spin_creep");
    old["wheel_rail"]
        .as_object_mut()
        .unwrap()
        .remove("spin_creep_coefficients");
    let back: RailCarParams = serde_json::from_value(old).unwrap();
    assert_eq!(back, RailCarParams::metro());
}

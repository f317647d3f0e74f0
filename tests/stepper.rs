//! The coupled stepper with modal extras (added mass, damping, stiffness, lag states), its initial
//! state and time span, the bridge-only path and the response baselines, on small hand-built
//! modal bases (no aerodynamics needed).
//!
//! Conventions: mass-normalised modes, so the modal mass matrix is I + m; the continuous
//! first-order state is x = (q, q̇, y₁, …, y_L) with
//!   ẋ = A x,  A = [[0, I, 0…], [−M⁻¹K, −M⁻¹C, M⁻¹ …], [0, E_l, −λ_l I]] (M = I + m, C, K full).

// The recurrences below index several arrays in step, as the library's kernels do.
#![allow(clippy::needless_range_loop)]

use std::f64::consts::PI;

use faer::prelude::*;
use wvb::bridge::modal::{DeckShapes, ModeInfo, ResponseShape};
use wvb::bridge::{ModalBasis, ModeDirection, Quantity, Symmetry};
use wvb::field::RoadProfile;
use wvb::linalg::DMat;
use wvb::solver::{
    simulate, simulate_bridge_only, Baselines, Coupling, Direction, Event, ExternalLoads, Isa,
    ModalExtras, ModalLag, MonolithicStepper, NoLoads, PartitionedStepper, Placement,
    SolverOptions, Space, State, Status, StepOutcome, Stepper,
};
use wvb::vehicle::library::{ModelKind, VehicleSpec};

// ---------------------------------------------------------------------------------------------
// helpers

/// Counts the allocations made by the current thread while it is armed (to check that steps
/// allocate nothing; other test threads are not counted).
struct CountingAlloc;

thread_local! {
    static ARMED: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
    static COUNT: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

unsafe impl std::alloc::GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        if ARMED.with(|a| a.get()) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        unsafe { std::alloc::System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: std::alloc::Layout, size: usize) -> *mut u8 {
        if ARMED.with(|a| a.get()) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        unsafe { std::alloc::System.realloc(ptr, layout, size) }
    }
}

#[global_allocator]
static ALLOC: CountingAlloc = CountingAlloc;

/// Allocations made by `f` on this thread.
fn allocations(f: impl FnOnce()) -> usize {
    COUNT.with(|c| c.set(0));
    ARMED.with(|a| a.set(true));
    f();
    ARMED.with(|a| a.set(false));
    COUNT.with(|c| c.get())
}

/// A small deterministic generator (SplitMix64) for reproducible "random" matrices in [−1, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    fn mat(&mut self, n: usize, scale: f64) -> DMat {
        let mut m = DMat::zeros(n, n);
        for v in m.data.iter_mut() {
            *v = scale * self.next();
        }
        m
    }
}

/// A simply supported span of length L with `n` modes: modes 0, 1, … alternate as the vertical
/// sine modes j = 1, 2, … unless `lateral_torsion`, in which case the last two modes are the first
/// lateral sine mode and the first torsion sine mode. Mass-normalised for μ = 10 t/m (vertical,
/// lateral) and a polar inertia of 2e5 kg·m²/m (torsion). Responses: mid-span displacement, and
/// each modal coordinate (`q1`, `q2`, …) as a "displacement" shape e_j.
fn sine_basis(n: usize, l: f64, omega: &[f64], zeta: &[f64], lateral_torsion: bool) -> ModalBasis {
    let (mu, ip) = (1e4, 2e5);
    let kinds: Vec<(usize, usize)> = (0..n)
        .map(|j| {
            if lateral_torsion && j == n - 2 {
                (2, 1) // lateral, first sine
            } else if lateral_torsion && j == n - 1 {
                (4, 1) // torsion, first sine
            } else {
                (0, j + 1) // vertical, sine j + 1
            }
        })
        .collect();
    let x: Vec<f64> = (0..=(2.0 * l) as usize).map(|i| 0.5 * i as f64).collect();
    let xs = x.clone();
    let deck = DeckShapes::new(x, n, |k, c, j| {
        let (kind, h) = kinds[j];
        let kk = h as f64 * PI / l;
        let a = if kind == 4 {
            (2.0 / (ip * l)).sqrt()
        } else {
            (2.0 / (mu * l)).sqrt()
        };
        let (s, co) = ((kk * xs[k]).sin(), (kk * xs[k]).cos());
        match (kind, c) {
            (0, 0) | (2, 2) | (4, 4) => a * s,
            (0, 1) | (2, 3) => a * kk * co,
            _ => 0.0,
        }
    });
    let mut responses = vec![ResponseShape {
        point: "mid".into(),
        span: "1".into(),
        x: l / 2.0,
        quantity: Quantity::Displacement,
        values: (0..n)
            .map(|j| match kinds[j] {
                (0, h) => -(2.0 / (mu * l)).sqrt() * (h as f64 * PI / 2.0).sin(),
                _ => 0.0,
            })
            .collect(),
    }];
    for j in 0..n {
        let mut values = vec![0.0; n];
        values[j] = 1.0;
        responses.push(ResponseShape {
            point: format!("q{}", j + 1),
            span: "1".into(),
            x: l / 2.0,
            quantity: Quantity::Displacement,
            values,
        });
    }
    ModalBasis {
        omega: omega.to_vec(),
        zeta: zeta.to_vec(),
        deck,
        responses,
        modes: omega
            .iter()
            .map(|w| ModeInfo {
                frequency_hz: w / (2.0 * PI),
                direction: ModeDirection::Vertical,
                symmetry: Symmetry::Mixed,
                fractions: [0.0, 0.0, 1.0, 0.0],
            })
            .collect(),
    }
}

/// Extras of moderate size for modes with circular frequencies ω: m ~ 5 %, c ~ 0.02 ω₁,
/// k ~ 3 % ω₁², and lags with the given decays and inputs E ~ 0.05 ω₁ (all non-symmetric).
fn extras(rng: &mut Rng, omega: &[f64], decays: &[f64], explicit: bool) -> ModalExtras {
    let n = omega.len();
    let w1 = omega[0];
    ModalExtras {
        m: Some(rng.mat(n, 0.05)),
        c: Some(rng.mat(n, 0.02 * w1)),
        k: Some(rng.mat(n, 0.03 * w1 * w1)),
        lags: decays
            .iter()
            .map(|&decay| ModalLag {
                decay,
                input: rng.mat(n, 0.05 * w1 * decay),
            })
            .collect(),
        explicit,
    }
}

fn to_faer(a: &DMat) -> Mat<f64> {
    Mat::from_fn(a.n_rows, a.n_cols, |i, j| a[(i, j)])
}

/// The continuous state matrix A of x = (q, q̇, y₁ … y_L).
fn state_matrix(basis: &ModalBasis, e: &ModalExtras) -> Mat<f64> {
    let n = basis.n_modes();
    let nl = e.lags.len();
    let dim = (2 + nl) * n;
    let mut m = Mat::<f64>::identity(n, n);
    let mut c = Mat::<f64>::zeros(n, n);
    let mut k = Mat::<f64>::zeros(n, n);
    for i in 0..n {
        c[(i, i)] = 2.0 * basis.zeta[i] * basis.omega[i];
        k[(i, i)] = basis.omega[i] * basis.omega[i];
    }
    for (dst, src) in [(&mut m, &e.m), (&mut c, &e.c), (&mut k, &e.k)] {
        if let Some(s) = src {
            *dst = &*dst + to_faer(s);
        }
    }
    let lu = m.partial_piv_lu();
    let mk = lu.solve(&k);
    let mc = lu.solve(&c);
    let minv = lu.solve(Mat::<f64>::identity(n, n));
    let mut a = Mat::<f64>::zeros(dim, dim);
    for i in 0..n {
        a[(i, n + i)] = 1.0;
        for j in 0..n {
            a[(n + i, j)] = -mk[(i, j)];
            a[(n + i, n + j)] = -mc[(i, j)];
            for l in 0..nl {
                a[(n + i, (2 + l) * n + j)] = minv[(i, j)];
                a[((2 + l) * n + i, n + j)] = e.lags[l].input[(i, j)];
            }
        }
        for l in 0..nl {
            a[((2 + l) * n + i, (2 + l) * n + i)] = -e.lags[l].decay;
        }
    }
    a
}

/// The Cayley map (I − AΔt/2)⁻¹(I + AΔt/2).
fn cayley(a: &Mat<f64>, dt: f64) -> Mat<f64> {
    let d = a.nrows();
    let i = Mat::<f64>::identity(d, d);
    let minus = &i - a * Scale(dt / 2.0);
    let plus = &i + a * Scale(dt / 2.0);
    minus.partial_piv_lu().solve(&plus)
}

fn spectral_radius(a: &Mat<f64>) -> f64 {
    a.eigenvalues()
        .unwrap()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

fn max_re(a: &Mat<f64>) -> f64 {
    a.eigenvalues()
        .unwrap()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The one-step amplification matrix of a stepper on x = (q, q̇, y), built column by column:
/// each unit state (with its consistent q̈) is stepped once with no loads.
fn amplification<'a, S: Stepper<'a>>(stepper: &mut S, dt: f64) -> Mat<f64> {
    let z = stepper.zero_state(State::default());
    let n = z.q.len();
    let nl = z.y.len() / n;
    let dim = (2 + nl) * n;
    let mut g = Mat::<f64>::zeros(dim, dim);
    for col in 0..dim {
        let mut s = z.clone();
        match col {
            c if c < n => s.q[c] = 1.0,
            c if c < 2 * n => s.qd[c - n] = 1.0,
            c => s.y[c - 2 * n] = 1.0,
        }
        stepper.problem_mut().start(&mut s, &mut NoLoads).unwrap();
        let t1 = s.t + dt;
        assert_eq!(
            stepper.step(&mut s, t1, &mut NoLoads),
            StepOutcome::Converged { iterations: 1 }
        );
        for (r, v) in s.q.iter().chain(&s.qd).chain(&s.y).enumerate() {
            g[(r, col)] = *v;
        }
    }
    g
}

fn bridge_opts(dt: f64, t_end: f64) -> SolverOptions {
    SolverOptions {
        dt,
        t_start: Some(0.0),
        t_end: Some(t_end),
        ..Default::default()
    }
}

fn max_abs(a: &Mat<f64>) -> f64 {
    let mut m = 0.0f64;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            m = m.max(a[(i, j)].abs());
        }
    }
    m
}

/// Modal loads Q_j(t) = a_j sin(2π f_j t + φ_j), recording the bridge state handed to the hook.
struct Harmonic {
    amp: Vec<f64>,
    freq: Vec<f64>,
    seen: Vec<(f64, Vec<f64>, Vec<f64>)>,
}

impl Harmonic {
    fn new(amp: Vec<f64>, freq: Vec<f64>) -> Self {
        Self {
            amp,
            freq,
            seen: Vec::new(),
        }
    }
    fn at(&self, t: f64, j: usize) -> f64 {
        self.amp[j] * (2.0 * PI * self.freq[j] * t + 0.3 * j as f64).sin()
    }
}

impl ExternalLoads for Harmonic {
    fn modal(&mut self, t: f64, q: &[f64], qd: &[f64], f: &mut [f64]) {
        self.seen.push((t, q.to_vec(), qd.to_vec()));
        for j in 0..f.len() {
            f[j] += self.at(t, j);
        }
    }
    fn vehicle(&mut self, _: f64, _: usize, _: f64, _: &mut [f64]) {}
}

/// Index of the response shape of modal coordinate j (see `sine_basis`).
fn q_resp(j: usize) -> usize {
    1 + j
}

// ---------------------------------------------------------------------------------------------
// implicit scheme = trapezoidal rule on the first-order system

#[test]
fn implicit_step_is_the_cayley_map_of_the_state_matrix() {
    let mut rng = Rng(7);
    let omega = [2.0 * PI * 0.8, 2.0 * PI * 1.9, 2.0 * PI * 3.1];
    let zeta = [0.01, 0.02, 0.015];
    let basis = sine_basis(3, 40.0, &omega, &zeta, false);
    let ex = extras(&mut rng, &omega, &[0.7, 2.3], false);
    let dt = 0.02;
    let opts = bridge_opts(dt, 1.0);
    let (ev, road) = (Event::default(), RoadProfile::smooth());
    let g_ref = cayley(&state_matrix(&basis, &ex), dt);
    let scale = max_abs(&g_ref);
    let mut part = PartitionedStepper::new(&basis, &ex, &ev, &road, &opts).unwrap();
    let mut mono = MonolithicStepper::new(&basis, &ex, &ev, &road, &opts).unwrap();
    for (name, g) in [
        ("partitioned", amplification(&mut part, dt)),
        ("monolithic", amplification(&mut mono, dt)),
    ] {
        let err = max_abs(&(&g - &g_ref)) / scale;
        println!("{name}: max |G − Cayley(A)| / max |G| = {err:.2e}");
        // both are the same linear map evaluated through different round-off paths (a 12×12
        // system with entries up to ~ω₃²Δt ≈ 0.15 and a condition number ~10): 1e-12
        assert!(err < 1e-12, "{name}: {err:.3e}");
    }
}

#[test]
fn spectral_radius_crosses_one_where_the_continuous_system_loses_stability() {
    // family: extra damping c(s) = c₀ − s·D with D destabilising mode 1 (negative aerodynamic
    // damping); s* where max Re λ(A) = 0 and where ρ(G) = 1 must coincide.
    let mut rng = Rng(11);
    let omega = [2.0 * PI * 0.6, 2.0 * PI * 1.4];
    let zeta = [0.01, 0.01];
    let basis = sine_basis(2, 40.0, &omega, &zeta, false);
    let base = extras(&mut rng, &omega, &[0.5, 1.7], false);
    let mut d = DMat::zeros(2, 2);
    d[(0, 0)] = 2.0 * omega[0];
    d[(0, 1)] = 0.3 * omega[0];
    d[(1, 0)] = 0.1 * omega[0];
    let family = |s: f64| {
        let mut e = base.clone();
        e.c.as_mut().unwrap().add_scaled(-s, &d);
        e
    };
    let dt = 0.05;
    let opts = bridge_opts(dt, 1.0);
    let (ev, road) = (Event::default(), RoadProfile::smooth());
    let rho = |s: f64| {
        let e = family(s);
        let mut st = PartitionedStepper::new(&basis, &e, &ev, &road, &opts).unwrap();
        spectral_radius(&amplification(&mut st, dt)) - 1.0
    };
    let growth = |s: f64| max_re(&state_matrix(&basis, &family(s)));
    let bisect = |f: &dyn Fn(f64) -> f64| {
        let (mut lo, mut hi) = (0.0, 0.2);
        assert!(f(lo) < 0.0 && f(hi) > 0.0, "the family must cross");
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if f(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    let s_cont = bisect(&growth);
    let s_disc = bisect(&rho);
    let rel = (s_disc - s_cont).abs() / s_cont;
    println!(
        "s* continuous {s_cont:.12}, Newmark ρ = 1 at {s_disc:.12}: rel. difference {rel:.2e}"
    );
    // the Cayley map sends the imaginary axis onto the unit circle exactly; both crossings are
    // found by bisection to 2⁻⁶⁰ and the eigenvalues near the crossing are simple, so the only
    // difference is eigenvalue round-off (~1e-14 on ρ, slope dρ/ds ~ 0.1): 1e-9
    assert!(rel < 1e-9, "{rel:.3e}");
}

// ---------------------------------------------------------------------------------------------
// free vibration with extras

/// Peaks of a sampled signal (parabolic refinement) at times > t_min: (time, value).
fn peaks(t0: f64, dt: f64, x: &[f64], t_min: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for i in 1..x.len() - 1 {
        if x[i] > x[i - 1] && x[i] >= x[i + 1] && t0 + i as f64 * dt > t_min {
            let (a, b, c) = (x[i - 1], x[i], x[i + 1]);
            let den = a - 2.0 * b + c;
            let off = 0.5 * (a - c) / den;
            out.push((t0 + (i as f64 + off) * dt, b - 0.25 * (a - c) * off));
        }
    }
    out
}

/// Least-squares slope of ln(value) against time.
fn log_slope(p: &[(f64, f64)]) -> f64 {
    let n = p.len() as f64;
    let (mt, ml) = p
        .iter()
        .fold((0.0, 0.0), |(a, b), (t, v)| (a + t / n, b + v.ln() / n));
    let (mut num, mut den) = (0.0, 0.0);
    for (t, v) in p {
        num += (t - mt) * (v.ln() - ml);
        den += (t - mt) * (t - mt);
    }
    num / den
}

#[test]
fn free_vibration_decays_at_the_leading_eigenvalue() {
    let mut rng = Rng(3);
    let omega = [2.0 * PI * 0.5, 2.0 * PI * 2.0];
    let zeta = [0.03, 0.25];
    let basis = sine_basis(2, 40.0, &omega, &zeta, false);
    let ex = extras(&mut rng, &omega, &[3.0], false);
    let a = state_matrix(&basis, &ex);
    let eig = a.eigenvalues().unwrap();
    let lead = eig
        .iter()
        .max_by(|x, y| x.re.partial_cmp(&y.re).unwrap())
        .unwrap();
    assert!(
        lead.im.abs() > 1.0 && lead.re < 0.0,
        "leading pair {lead:?}"
    );
    let dt = 0.01;
    // the discrete rate of that eigenvector under the Cayley map: ln|μ|/Δt
    let mu = (c64::new(1.0, 0.0) + lead * (dt / 2.0)) / (c64::new(1.0, 0.0) - lead * (dt / 2.0));
    let discrete = mu.norm().ln() / dt;
    let t_end = 60.0;
    let opts = SolverOptions {
        initial: Some((vec![1e-3, 0.0], vec![0.0, 0.0])),
        record_responses: true,
        ..bridge_opts(dt, t_end)
    };
    let r = simulate_bridge_only(&basis, &ex, &opts, &mut NoLoads).unwrap();
    assert_eq!(r.status, Status::Ok);
    // after 10 s the other eigenvalues (Re ≤ −2.5/s) have decayed by e⁻²⁵
    let p = peaks(0.0, dt, &r.responses[q_resp(0)], 10.0);
    assert!(p.len() > 20);
    let rate = log_slope(&p);
    let cayley_shift = (discrete - lead.re).abs();
    println!(
        "Re λ = {:.6e} /s, Cayley ln|μ|/Δt = {discrete:.6e} /s, measured {rate:.6e} /s: {:.1e} from the discrete rate, {:.1e} from Re λ (relative)",
        lead.re,
        ((rate - discrete) / discrete).abs(),
        ((rate - lead.re) / lead.re).abs()
    );
    // measured against the discrete rate: parabolic peak refinement leaves O((ωΔt)⁴) ≈ 1e-7 in
    // ln(peak), over ~1.4 in ln across the window: 1e-5 relative
    assert!(
        (rate - discrete).abs() < 1e-5 * discrete.abs(),
        "{rate} vs {discrete}"
    );
    // against Re λ: the Cayley map's rate error, O((|λ|Δt)²)·|Re λ|, plus the above
    assert!(
        (rate - lead.re).abs() < cayley_shift + 1e-5 * discrete.abs(),
        "{rate} vs {}",
        lead.re
    );
    assert!(cayley_shift < 1e-3 * lead.re.abs());
}

// ---------------------------------------------------------------------------------------------
// explicit extras against an independent recurrence

#[test]
fn explicit_extras_follow_the_previous_step_recurrence() {
    let mut rng = Rng(5);
    let omega = [2.0 * PI * 0.7, 2.0 * PI * 1.6, 2.0 * PI * 2.9];
    let zeta = [0.01, 0.02, 0.03];
    let n = 3;
    let basis = sine_basis(n, 40.0, &omega, &zeta, false);
    let ex = extras(&mut rng, &omega, &[0.9, 2.5], true);
    let dt = 0.01;
    let t_end = 8.0;
    let (q0, v0) = (vec![1e-3, -5e-4, 2e-4], vec![0.0, 2e-3, -1e-3]);
    let opts = SolverOptions {
        initial: Some((q0.clone(), v0.clone())),
        record_responses: true,
        ..bridge_opts(dt, t_end)
    };
    let mut loads = Harmonic::new(vec![2e-3, -1e-3, 1.5e-3], vec![0.55, 1.3, 2.2]);
    let r = simulate_bridge_only(&basis, &ex, &opts, &mut loads).unwrap();
    assert_eq!(r.status, Status::Ok);

    // Independent recurrence in the predictor–corrector (acceleration) form of Newmark average
    // acceleration on the diagonal system, the extras as a load from the previous step:
    //   F = Q(t₁) − m a₀ − c v₀ − k q₀ + Σ y₀,
    //   (1 + Δt/2·2ζω + Δt²/4·ω²) a₁ = F − 2ζω ṽ − ω² q̃, q̃ = q₀ + Δt v₀ + Δt²/4 a₀, ṽ = v₀ + Δt/2 a₀,
    //   q₁ = q̃ + Δt²/4 a₁, v₁ = ṽ + Δt/2 a₁, y₁ = c1 y₀ + c2 E (v₀ + v₁).
    let mv = |m: &Option<DMat>, x: &[f64]| -> Vec<f64> {
        let m = m.as_ref().unwrap();
        (0..n)
            .map(|i| (0..n).map(|j| m[(i, j)] * x[j]).sum())
            .collect()
    };
    let nl = ex.lags.len();
    let (mut q, mut v) = (q0.clone(), v0.clone());
    let mut y = vec![vec![0.0; n]; nl];
    // consistent initial acceleration: (I + m) a = Q(0) − (2ζω + c) v − (ω² + k) q
    let reference = Harmonic::new(loads.amp.clone(), loads.freq.clone());
    let mut a = {
        let (cv, kq) = (mv(&ex.c, &v), mv(&ex.k, &q));
        let rhs = Mat::<f64>::from_fn(n, 1, |i, _| {
            reference.at(0.0, i)
                - 2.0 * zeta[i] * omega[i] * v[i]
                - omega[i] * omega[i] * q[i]
                - cv[i]
                - kq[i]
        });
        let mut mass = to_faer(ex.m.as_ref().unwrap());
        for i in 0..n {
            mass[(i, i)] += 1.0;
        }
        let sol = mass.partial_piv_lu().solve(&rhs);
        (0..n).map(|i| sol[(i, 0)]).collect::<Vec<f64>>()
    };
    let mut worst = 0.0f64;
    let mut scale = 0.0f64;
    let mut hook_err = 0.0f64;
    for step in 1..=r.responses[0].len() {
        let t1 = step as f64 * dt;
        // the hook received the state at the start of the step
        let (ts, qs, vs) = &loads.seen[step]; // seen[0] is the initial-state call at t = 0
        assert_eq!(*ts, t1);
        for i in 0..n {
            hook_err = hook_err
                .max((qs[i] - q[i]).abs())
                .max((vs[i] - v[i]).abs() * dt);
        }
        let (ma, cv, kq) = (mv(&ex.m, &a), mv(&ex.c, &v), mv(&ex.k, &q));
        let mut a1 = vec![0.0; n];
        let (mut q1, mut v1) = (vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            let mut f = reference.at(t1, i) - ma[i] - cv[i] - kq[i];
            for yl in &y {
                f += yl[i];
            }
            let qt = q[i] + dt * v[i] + dt * dt / 4.0 * a[i];
            let vt = v[i] + dt / 2.0 * a[i];
            let d = 2.0 * zeta[i] * omega[i];
            let w2 = omega[i] * omega[i];
            a1[i] = (f - d * vt - w2 * qt) / (1.0 + dt / 2.0 * d + dt * dt / 4.0 * w2);
            q1[i] = qt + dt * dt / 4.0 * a1[i];
            v1[i] = vt + dt / 2.0 * a1[i];
        }
        for (l, lag) in ex.lags.iter().enumerate() {
            let h = lag.decay * dt / 2.0;
            let (c1, c2) = ((1.0 - h) / (1.0 + h), (dt / 2.0) / (1.0 + h));
            let sv: Vec<f64> = (0..n).map(|i| v[i] + v1[i]).collect();
            let ev = mv(&Some(lag.input.clone()), &sv);
            for i in 0..n {
                y[l][i] = c1 * y[l][i] + c2 * ev[i];
            }
        }
        (q, v, a) = (q1, v1, a1);
        for j in 0..n {
            worst = worst.max((r.responses[q_resp(j)][step - 1] - q[j]).abs());
            scale = scale.max(q[j].abs());
        }
    }
    println!(
        "explicit extras: max |q − q_recurrence| / max |q| = {:.2e} over {} steps; hook state error {hook_err:.1e}",
        worst / scale,
        r.responses[0].len()
    );
    // the displacement and acceleration forms of the same recurrence differ by round-off,
    // accumulated over 800 steps of a stable system: 1e-11
    assert!(worst < 1e-11 * scale, "{:.3e}", worst / scale);
    assert!(hook_err < 1e-11 * scale, "{hook_err:.3e}");
}

// ---------------------------------------------------------------------------------------------
// partitioned vs monolithic with extras and vehicles on a rough road

fn traffic_event() -> Event {
    let axle = (10_000.0 + 800.0) * wvb::shared::GRAVITY;
    let half = VehicleSpec {
        axle_weights: vec![axle, axle],
        axle_spacings: vec![5.0],
        mass: Some(20_000.0),
        k: Some(1.2e6),
        c: Some(3e4),
        unsprung_mass: Some(800.0),
        tyre_k: Some(3.5e6),
        pitch_inertia: Some(1.5e5),
        ..VehicleSpec::of(ModelKind::HalfCar)
    };
    let mut truck = VehicleSpec::of(ModelKind::Truck3d);
    truck.axle_weights = vec![50e3, 70e3, 130e3];
    truck.axle_spacings = vec![3.0, 5.0];
    truck.track_width = Some(1.8);
    let mut mass = VehicleSpec::of(ModelKind::MovingMass);
    mass.axle_weights = vec![60e3];
    let models = vec![
        half.build("half").unwrap(),
        truck.build("truck").unwrap(),
        mass.build("mass").unwrap(),
    ];
    let place = |model, lane_y, direction, speed, entry_time| Placement {
        model,
        lane_y,
        direction,
        speed,
        entry_time,
    };
    Event {
        models,
        placements: vec![
            place(0, 1.75, Direction::Increasing, 20.0, 0.0),
            place(1, -1.75, Direction::Decreasing, 24.0, 0.3),
            place(2, 1.75, Direction::Increasing, 17.0, 0.6),
        ],
    }
}

/// The four-mode 40 m deck (vertical, lateral and torsional shapes, 2 % damping), its modal
/// circular frequencies, the three-vehicle event, a rough road with four wheel paths and the
/// base solver options (Δt = 2 ms, 5 m approach) shared by the traffic tests below.
fn traffic_case() -> ([f64; 4], ModalBasis, Event, RoadProfile, SolverOptions) {
    let omega = [2.2, 8.1, 1.6, 3.4].map(|f| 2.0 * PI * f);
    let basis = sine_basis(4, 40.0, &omega, &[0.02; 4], true);
    let road = wvb::validate::synthetic_road(-20.0, 60.0, &[-2.65, -0.85, 0.85, 2.65]);
    let opts = SolverOptions {
        dt: 2e-3,
        approach: 5.0,
        ..Default::default()
    };
    (omega, basis, traffic_event(), road, opts)
}

#[test]
fn partitioned_and_monolithic_agree_with_extras_and_vehicles() {
    let mut rng = Rng(13);
    let (omega, basis, ev, road, base) = traffic_case();
    let ex = extras(&mut rng, &omega, &[1.2, 4.0], false);
    let opts = SolverOptions {
        free_vibration: 0.5,
        record_histories: true,
        ..base
    };
    let rp = simulate(&basis, &ex, &ev, &road, &opts, &mut NoLoads).unwrap();
    let rm = simulate(
        &basis,
        &ex,
        &ev,
        &road,
        &SolverOptions {
            coupling: Coupling::Monolithic,
            ..opts.clone()
        },
        &mut NoLoads,
    )
    .unwrap();
    assert_eq!(rp.status, Status::Ok);
    assert_eq!(rm.status, Status::Ok);
    // the extras change the response (the check is not vacuous)
    let plain = simulate(
        &basis,
        &ModalExtras::default(),
        &ev,
        &road,
        &opts,
        &mut NoLoads,
    )
    .unwrap();
    let mut worst = 0.0f64;
    for j in 0..basis.responses.len() {
        let (hp, hm) = (
            &rp.histories.as_ref().unwrap().dynamic_values[j],
            &rm.histories.as_ref().unwrap().dynamic_values[j],
        );
        let scale = hm.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = hp
            .iter()
            .zip(hm)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        worst = worst.max(diff / scale);
    }
    let mut acc = 0.0f64;
    for (a, b) in rp
        .max_vehicle_acceleration
        .iter()
        .zip(&rm.max_vehicle_acceleration)
    {
        if *b > 0.0 {
            acc = acc.max((a - b).abs() / b);
        }
    }
    let change = (rp.peaks[0].dynamic_peak() - plain.peaks[0].dynamic_peak()).abs()
        / plain.peaks[0].dynamic_peak().abs();
    println!(
        "partitioned vs monolithic with extras: responses {worst:.2e}, vehicle accelerations {acc:.2e}; extras change the mid-span peak by {change:.2e}"
    );
    assert!(change > 1e-3);
    // the partitioned iteration stops when the contact forces change by < 1e-9 of the largest
    // wheel load, so responses and accelerations agree to that order relative: 1e-9
    assert!(worst < 1e-9, "{worst:.3e}");
    assert!(acc < 1e-9, "{acc:.3e}");
}

#[test]
fn the_dense_step_matches_the_monolithic_equations_to_round_off() {
    // Without vehicles both steppers solve the same Newmark equations with added mass, damping,
    // stiffness and two lags: the partitioned one in the rearranged form of
    // `modes::DenseStep` (K_eff⁻¹ formed once, lag inputs w_l = a₁c2_l E_l q, fused
    // multiply–adds), the monolithic one in the form of the `modes` module comment (M h_m,
    // C h_c, G(q̇₀ − h_c) and an LU solve every step). They differ by round-off only.
    let (omega, basis, _, _, base) = traffic_case();
    let ex = extras(&mut Rng(37), &omega, &[1.2, 4.0], false);
    let opts = SolverOptions {
        t_start: Some(0.0),
        t_end: Some(5.0),
        initial: Some((vec![1e-3, -4e-4, 5e-4, 2e-4], vec![0.0, 2e-3, 0.0, -1e-3])),
        record_histories: true,
        ..base
    };
    let wind = || Harmonic::new(vec![0.3, 0.1, 0.2, 0.05], vec![0.4, 1.1, 0.7, 1.9]);
    let run = |ex: &ModalExtras, coupling: Coupling| {
        let opts = SolverOptions {
            coupling,
            ..opts.clone()
        };
        let r = simulate_bridge_only(&basis, ex, &opts, &mut wind()).unwrap();
        assert_eq!(r.status, Status::Ok);
        r.histories.unwrap().dynamic_values
    };
    let (hp, hm) = (
        run(&ex, Coupling::Partitioned),
        run(&ex, Coupling::Monolithic),
    );
    let plain = run(&ModalExtras::default(), Coupling::Partitioned);
    let (mut worst, mut change) = (0.0f64, 0.0f64);
    let steps = hp[0].len();
    for j in 0..basis.responses.len() {
        let scale = hm[j].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        };
        worst = worst.max(diff(&hp[j], &hm[j]) / scale);
        change = change.max(diff(&plain[j], &hm[j]) / scale);
    }
    println!(
        "dense step vs monolithic equations, {steps} steps: {worst:.2e} of the response; the extras change it by {change:.2e}"
    );
    // a formulation error (a lag term, a sign) would show at the size of the extras' effect
    assert!(change > 1e-2);
    // each step of either form rounds its sums of O(10) terms and its solve (K_eff of this
    // 4-mode case is well conditioned): a few ulp per step, accumulated at most linearly over
    // the 2500 steps of a damped system: ≲ 2500 · 10 · 1.1e-16 ≈ 3e-12 of the response
    assert!(worst < 1e-11, "{worst:.3e}");
}

#[test]
fn a_step_is_a_function_of_its_start_state() {
    // the dense step keeps its lag inputs w_l = a₁c2_l E_l q between steps; a caller that steps
    // another state in between, or repeats a step, must get the bits of a fresh stepper
    let (omega, basis, ev, road, opts) = traffic_case();
    let ex = extras(&mut Rng(41), &omega, &[1.0, 3.0], false);
    let mut st = PartitionedStepper::new(&basis, &ex, &ev, &road, &opts).unwrap();
    let mut s = st.zero_state(State::default());
    let t = |i: usize| -0.25 + i as f64 * opts.dt;
    let wind = || Harmonic::new(vec![0.3, 0.1, 0.2, 0.05], vec![0.4, 1.1, 0.7, 1.9]);
    for i in 1..=400 {
        assert!(matches!(
            st.step(&mut s, t(i), &mut wind()),
            StepOutcome::Converged { .. }
        ));
    }
    assert!(s.active.iter().any(|&a| a), "vehicles are on the deck");
    let start = s.clone();
    let mut once = start.clone();
    st.step(&mut once, t(401), &mut wind());
    // the same start again (the stepper has just formed w of `once`), then another state
    let mut again = start.clone();
    st.step(&mut again, t(401), &mut wind());
    let mut other = start.clone();
    other.q[1] += 1e-6;
    st.step(&mut other, t(401), &mut wind());
    let mut third = start.clone();
    st.step(&mut third, t(401), &mut wind());
    let mut fresh_stepper = PartitionedStepper::new(&basis, &ex, &ev, &road, &opts).unwrap();
    let mut fresh = start.clone();
    fresh_stepper.step(&mut fresh, t(401), &mut wind());
    assert_ne!(other.y, once.y);
    for r in [&again, &third, &fresh] {
        assert_eq!(r, &once);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&r.q), bits(&once.q));
        assert_eq!(bits(&r.y), bits(&once.y));
    }
}

#[test]
fn steps_allocate_nothing() {
    let (omega, basis, ev, road, opts) = traffic_case();
    let mut rng = Rng(29);
    for ex in [
        ModalExtras::default(),
        extras(&mut rng, &omega, &[1.0, 3.0], false),
        extras(&mut rng, &omega, &[1.0, 3.0], true),
    ] {
        let mut part = PartitionedStepper::new(&basis, &ex, &ev, &road, &opts).unwrap();
        let mut mono = MonolithicStepper::new(&basis, &ex, &ev, &road, &opts).unwrap();
        let (mut sp, mut sm) = (
            part.zero_state(State::default()),
            mono.zero_state(State::default()),
        );
        let n = allocations(|| {
            for i in 1..=1000 {
                let t = -0.25 + i as f64 * opts.dt;
                assert!(matches!(
                    part.step(&mut sp, t, &mut NoLoads),
                    StepOutcome::Converged { .. }
                ));
                assert!(matches!(
                    mono.step(&mut sm, t, &mut NoLoads),
                    StepOutcome::Converged { .. }
                ));
            }
        });
        assert_eq!(n, 0, "allocations in 2 × 1000 steps");
        assert!(sp.active.iter().any(|&a| a), "vehicles were on the deck");
    }
    // the counter does count
    assert!(allocations(|| drop(std::hint::black_box(vec![0.0f64; 8]))) > 0);
}

#[test]
fn every_build_of_the_partitioned_step_gives_the_same_bits() {
    // the step is compiled for the x86-64 baseline and with AVX2; the kernels fix the order of
    // every sum, so the states must agree bit for bit (on a CPU without AVX2 both run the
    // baseline build and the test checks determinism only)
    let (omega, basis, ev, road, opts) = traffic_case();
    let mut rng = Rng(31);
    for (ex, space) in [
        (ModalExtras::default(), Space::Stations),
        (ModalExtras::default(), Space::Contacts),
        (extras(&mut rng, &omega, &[1.0, 3.0], false), Space::Auto),
    ] {
        let run = |isa: Isa| {
            let st = PartitionedStepper::new(&basis, &ex, &ev, &road, &opts).unwrap();
            traffic_steps(st.with_isa(isa).with_space(space), opts.dt)
        };
        let (a, b) = (run(Isa::Baseline), run(Isa::Avx2));
        assert!(a.active.iter().any(|&x| x), "vehicles were on the deck");
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for (x, y) in [
            (&a.q, &b.q),
            (&a.qdd, &b.qdd),
            (&a.u, &b.u),
            (&a.p, &b.p),
            (&a.y, &b.y),
        ] {
            assert_eq!(bits(x), bits(y));
        }
    }
}

/// 1500 converged steps of Δt from t = −0.25 s (the traffic case's vehicles on the deck), from
/// rest; the end state.
fn traffic_steps(mut st: PartitionedStepper, dt: f64) -> State {
    let mut s = st.zero_state(State::default());
    for i in 1..=1500 {
        let t = -0.25 + i as f64 * dt;
        assert!(matches!(
            st.step(&mut s, t, &mut NoLoads),
            StepOutcome::Converged { .. }
        ));
    }
    s
}

/// The coupling in station space (the contacts' shapes as weights on the touched stations'
/// component vectors) and on the contacts' own shape vectors solves the same equations: the
/// three-vehicle traffic (half car, 3-D truck with lateral springs, moving mass) on the rough
/// road, 1500 steps each way.
#[test]
fn station_space_and_contact_shapes_give_the_same_step() {
    let (_, basis, ev, road, opts) = traffic_case();
    let ex = ModalExtras::default();
    let run = |space: Space| {
        let st = PartitionedStepper::new(&basis, &ex, &ev, &road, &opts).unwrap();
        traffic_steps(st.with_space(space), opts.dt)
    };
    let (a, b) = (run(Space::Stations), run(Space::Contacts));
    assert!(a.active.iter().any(|&x| x), "vehicles were on the deck");
    let mut worst = 0.0f64;
    for (x, y) in [(&a.q, &b.q), (&a.u, &b.u), (&a.p, &b.p)] {
        let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = x
            .iter()
            .zip(y)
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        worst = worst.max(diff / scale);
    }
    println!("station space vs contact shapes: largest relative difference {worst:.2e}");
    // the sums run in another order, and the iteration stops when the forces change by less
    // than 1e-9 of the largest wheel load, so the two agree to that order relative: 1e-9
    assert!(worst < 1e-9, "{worst:.3e}");
}

// ---------------------------------------------------------------------------------------------
// initial state, time span, bridge-only path

#[test]
fn initial_state_gives_the_free_vibration_with_the_newmark_phase() {
    let omega = [2.0 * PI * 1.3];
    let basis = sine_basis(1, 30.0, &omega, &[0.0], false);
    let (q0, v0) = (2e-3, -0.01);
    let dt = 0.01;
    let (t_start, t_end) = (-3.0, 7.0);
    let opts = SolverOptions {
        dt,
        t_start: Some(t_start),
        t_end: Some(t_end),
        initial: Some((vec![q0], vec![v0])),
        record_responses: true,
        record_histories: true,
        ..Default::default()
    };
    let r = simulate_bridge_only(&basis, &ModalExtras::default(), &opts, &mut NoLoads).unwrap();
    let h = r.histories.as_ref().unwrap();
    let n_steps = ((t_end - t_start) / dt).ceil() as usize;
    assert_eq!(h.time.len(), n_steps);
    assert_eq!(h.time[0], t_start + dt);
    assert_eq!(h.time[n_steps - 1], t_start + n_steps as f64 * dt);
    // Newmark average acceleration = trapezoidal rule: eigenvalues e^{±iω̃Δt} with
    // tan(ω̃Δt/2) = ωΔt/2 and the eigenvectors of the continuous system, so the discrete solution
    // is q₀ cos ω̃t + (v₀/ω) sin ω̃t exactly; against the analytic solution the phase error
    // |ω − ω̃|·t·amplitude remains.
    let w = omega[0];
    let wt = 2.0 / dt * (w * dt / 2.0).atan();
    let amp = (q0 * q0 + (v0 / w).powi(2)).sqrt();
    let (mut e_disc, mut e_anal, mut bound) = (0.0f64, 0.0f64, 0.0f64);
    for (i, q) in r.responses[q_resp(0)].iter().enumerate() {
        let t = (i + 1) as f64 * dt;
        e_disc = e_disc.max((q - (q0 * (wt * t).cos() + v0 / w * (wt * t).sin())).abs());
        e_anal = e_anal.max((q - (q0 * (w * t).cos() + v0 / w * (w * t).sin())).abs());
        bound = bound.max(amp * (w - wt) * t);
    }
    println!(
        "free vibration: vs discrete solution {:.2e}, vs analytic {:.2e} (phase-error bound {:.2e}) of the amplitude",
        e_disc / amp,
        e_anal / amp,
        bound / amp
    );
    // round-off over 1000 steps of a unit-modulus recurrence: 1e-11
    assert!(e_disc < 1e-11 * amp, "{:.3e}", e_disc / amp);
    assert!(e_anal <= bound * (1.0 + 1e-6) + 1e-11 * amp);
    // and the phase error is really there (the check above is not vacuous)
    assert!(e_anal > 0.5 * bound);
}

#[test]
fn bridge_only_run_matches_the_coupled_run_before_the_traffic() {
    let (omega, basis, ev, road, base) = traffic_case();
    let ex = extras(&mut Rng(17), &omega, &[1.5], false);
    let opts = SolverOptions {
        t_start: Some(-2.0),
        t_end: Some(3.0),
        initial: Some((vec![1e-3, 0.0, 5e-4, -2e-4], vec![0.0, 0.0, 1e-3, 0.0])),
        record_histories: true,
        record_responses: true,
        ..base
    };
    let wind = || Harmonic::new(vec![0.3, 0.1, 0.2, 0.05], vec![0.4, 1.1, 0.7, 1.9]);
    let coupled = simulate(&basis, &ex, &ev, &road, &opts, &mut wind()).unwrap();
    let alone = simulate_bridge_only(&basis, &ex, &opts, &mut wind()).unwrap();
    let empty = simulate(
        &basis,
        &ex,
        &Event::default(),
        &RoadProfile::smooth(),
        &opts,
        &mut wind(),
    )
    .unwrap();
    let (hc, ha, he) = (
        coupled.histories.as_ref().unwrap(),
        alone.histories.as_ref().unwrap(),
        empty.histories.as_ref().unwrap(),
    );
    // the same grid, bit for bit
    assert_eq!(hc.time, ha.time);
    assert_eq!(ha.time, he.time);
    // the vehicle-less event is the bridge-only path
    assert_eq!(ha.dynamic_values, he.dynamic_values);
    // before the first axle reaches the deck (the first vehicle starts its 5 m approach at
    // −0.25 s and enters at t = 0) the coupled run solves exactly the bridge-only equations
    let before = hc.time.iter().filter(|&&t| t < 0.0).count();
    assert!(before > 900);
    for j in 0..basis.responses.len() {
        assert_eq!(
            hc.dynamic_values[j][..before],
            ha.dynamic_values[j][..before]
        );
        assert!(hc.dynamic_values[j][before..] != ha.dynamic_values[j][before..]);
    }
    assert!(ha.dynamic_values[q_resp(0)][..before]
        .iter()
        .any(|v| v.abs() > 1e-4));
}

#[test]
fn vehicles_starting_before_t_start_are_refused() {
    let basis = sine_basis(1, 30.0, &[2.0 * PI], &[0.0], false);
    let ev = traffic_event();
    let opts = SolverOptions {
        t_start: Some(0.1),
        ..Default::default()
    };
    let err = simulate(
        &basis,
        &ModalExtras::default(),
        &ev,
        &RoadProfile::smooth(),
        &opts,
        &mut NoLoads,
    )
    .unwrap_err();
    assert!(err.to_string().contains("t_start"), "{err}");
    let bad = ModalExtras {
        k: Some(DMat::zeros(2, 2)),
        ..Default::default()
    };
    let err =
        simulate_bridge_only(&basis, &bad, &SolverOptions::default(), &mut NoLoads).unwrap_err();
    assert!(err.to_string().contains("ModalExtras.k"), "{err}");
}

// ---------------------------------------------------------------------------------------------
// response baselines

#[test]
fn baseline_peaks_reproduce_the_windless_peaks_by_superposition() {
    let omega = [2.0 * PI * 2.0, 2.0 * PI * 7.5, 2.0 * PI * 16.0];
    let basis = sine_basis(3, 30.0, &omega, &[0.02; 3], false);
    let ex = extras(&mut Rng(23), &omega, &[0.8, 3.0], false);
    let mut force = VehicleSpec::of(ModelKind::MovingForce);
    force.axle_weights = vec![100e3, 150e3];
    force.axle_spacings = vec![4.0];
    let ev = Event {
        models: vec![force.build("force").unwrap()],
        placements: vec![Placement {
            model: 0,
            lane_y: 0.0,
            direction: Direction::Increasing,
            speed: 25.0,
            entry_time: 0.0,
        }],
    };
    let road = RoadProfile::smooth();
    let base = SolverOptions {
        dt: 2e-3,
        t_start: Some(-1.0),
        t_end: Some(2.5),
        peak_window: Some((0.0, 2.5)),
        ..Default::default()
    };
    let wind = || Harmonic::new(vec![40.0, 20.0, 10.0], vec![0.9, 2.1, 3.3]);
    // the windless run with the same (aeroelastic) modal matrices
    let windless = simulate(&basis, &ex, &ev, &road, &base, &mut NoLoads).unwrap();
    // the wind-only run on the same grid gives the baseline series
    let wind_only = simulate_bridge_only(
        &basis,
        &ex,
        &SolverOptions {
            record_responses: true,
            ..base.clone()
        },
        &mut wind(),
    )
    .unwrap();
    let offset: Vec<f64> = (0..basis.responses.len())
        .map(|j| 1e-4 * (j as f64 + 1.0))
        .collect();
    let both = SolverOptions {
        baselines: Baselines {
            series: Some(wind_only.responses.clone()),
            offset: Some(offset.clone()),
        },
        record_responses: true,
        ..base.clone()
    };
    let coupled = simulate(&basis, &ex, &ev, &road, &both, &mut wind()).unwrap();
    assert_eq!(coupled.peaks_sub.len(), basis.responses.len());
    let mut worst = 0.0f64;
    for j in 0..basis.responses.len() {
        let (a, b) = (&coupled.peaks_sub[j], &windless.peaks[j]);
        assert_eq!(a.static_peak(), b.static_peak());
        let scale = b.dynamic_max.abs().max(b.dynamic_min.abs());
        for (x, y) in [
            (a.dynamic_max, b.dynamic_max),
            (a.dynamic_min, b.dynamic_min),
        ] {
            worst = worst.max((x - y).abs() / scale);
        }
        // R − offset: the extremes of the coupled series shifted by the offset
        let s = &coupled.responses[j];
        let max = s
            .iter()
            .fold(f64::NEG_INFINITY, |m, v| m.max(v - offset[j]));
        let min = s.iter().fold(f64::INFINITY, |m, v| m.min(v - offset[j]));
        assert_eq!(coupled.peaks_tot[j].dynamic_max, max);
        assert_eq!(coupled.peaks_tot[j].dynamic_min, min);
    }
    // the wind really moves the bridge, so the subtraction is doing something
    let raw = (coupled.peaks[0].dynamic_peak() - windless.peaks[0].dynamic_peak()).abs()
        / windless.peaks[0].dynamic_peak().abs();
    println!(
        "R − baseline vs windless peaks: {worst:.2e} relative (raw peaks differ by {raw:.2e})"
    );
    assert!(raw > 1e-2);
    // linear superposition of the same discrete linear system: round-off only, 1e-9
    assert!(worst < 1e-9, "{worst:.3e}");
    assert!(windless.peaks_sub.is_empty() && windless.peaks_tot.is_empty());
    assert!(windless.responses.is_empty());

    // a baseline from another grid is refused with the reason
    let mut short = wind_only.responses.clone();
    short.iter_mut().for_each(|s| {
        s.pop();
    });
    let err = simulate(
        &basis,
        &ex,
        &ev,
        &road,
        &SolverOptions {
            baselines: Baselines {
                series: Some(short),
                offset: None,
            },
            ..base
        },
        &mut NoLoads,
    )
    .unwrap_err();
    assert!(err.to_string().contains("same dt, t_start"), "{err}");
}

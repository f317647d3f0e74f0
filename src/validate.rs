//! The built-in benchmark suite run by `wvb validate` and the test suite: closed forms and
//! published values of `docs/validation.md`, an independent formulation (monolithic vs partitioned
//! coupling, a transcendental solution of continuous beams) and convergence checks.
//! Each case states its tolerance and why.

use std::f64::consts::PI;

use anyhow::Result;

use crate::bridge::config::{girder, midspan_points, GirderConfig, SectionConfig};
use crate::bridge::eigen::{self, EigenMethod, EigenRequest};
use crate::bridge::model::{Element, FeModel, Link, PointMass};
use crate::bridge::{Damping, ModalBasis, Quantity, ResponsePoint};
use crate::field::RoadProfile;
use crate::linalg::{determinant, DMat};
use crate::shared::GRAVITY as G;
use crate::solver::{
    simulate, Coupling, Direction, Event, ModalExtras, NoLoads, Placement, SimResult, SolverOptions,
};
use crate::vehicle::library::{ModelKind, VehicleSpec};

/// One line of the validation table.
#[derive(Debug, Clone)]
pub struct Check {
    pub case: String,
    pub quantity: String,
    pub value: f64,
    pub reference: f64,
    /// Allowed relative error (or absolute, when `absolute`).
    pub tolerance: f64,
    pub absolute: bool,
}

impl Check {
    fn rel(case: &str, quantity: &str, value: f64, reference: f64, tolerance: f64) -> Self {
        Self {
            case: case.into(),
            quantity: quantity.into(),
            value,
            reference,
            tolerance,
            absolute: false,
        }
    }
    pub fn error(&self) -> f64 {
        if self.absolute {
            (self.value - self.reference).abs()
        } else {
            (self.value - self.reference).abs() / self.reference.abs()
        }
    }
    pub fn pass(&self) -> bool {
        self.error() <= self.tolerance && self.value.is_finite()
    }
}

/// The Yang & Yau (1997) beam: L = 25 m, E = 2.87 GPa, I = 2.9 m⁴, μ = 2303 kg/m.
pub fn yang_yau_section() -> SectionConfig {
    SectionConfig {
        e: 2.87e9,
        g: None,
        a: 1.0,
        iy: 2.9,
        iz: None,
        j: None,
        mass_per_length: 2303.0,
        mass_inertia_per_length: None,
    }
}

/// A planar girder basis with mid-span response points.
pub fn planar_girder(
    spans: &[f64],
    section: SectionConfig,
    elements_per_span: usize,
    n_modes: usize,
    damping: Damping,
) -> Result<ModalBasis> {
    let cfg = GirderConfig {
        spans: spans.to_vec(),
        elements_per_span: Some(elements_per_span),
        element_length: None,
        section,
        planar: true,
    };
    basis_of(&girder(&cfg)?, n_modes, damping, &midspan_points(spans))
}

fn basis_of(
    model: &FeModel,
    n_modes: usize,
    damping: Damping,
    points: &[ResponsePoint],
) -> Result<ModalBasis> {
    let asm = model.assemble()?;
    let eig = eigen::solve(
        &asm,
        &EigenRequest {
            n_modes,
            f_max_hz: None,
            method: EigenMethod::Auto,
        },
    )?;
    ModalBasis::from_fe(model, &asm, &eig, &damping, points)
}

fn single(model: crate::vehicle::VehicleModel, speed: f64) -> Event {
    Event {
        models: vec![model],
        placements: vec![Placement {
            model: 0,
            lane_y: 0.0,
            direction: Direction::Increasing,
            speed,
            entry_time: 0.0,
        }],
    }
}

fn run(
    basis: &ModalBasis,
    ev: &Event,
    road: &RoadProfile,
    opts: &SolverOptions,
) -> Result<SimResult> {
    let r = simulate(basis, &ModalExtras::default(), ev, road, opts, &mut NoLoads)?;
    if r.status != crate::solver::Status::Ok {
        anyhow::bail!("simulation failed: {}", r.status.label());
    }
    Ok(r)
}

fn peak_of(basis: &ModalBasis, r: &SimResult, point: &str, q: Quantity) -> (f64, f64) {
    let j = basis
        .responses
        .iter()
        .position(|s| s.point == point && s.quantity == q)
        .unwrap();
    (r.peaks[j].static_peak(), r.peaks[j].dynamic_peak())
}

/// FE frequencies of a simply supported beam vs (jπ/L)²√(EI/μ)/2π. Tolerance 0.1 % (issue);
/// 40 consistent-mass elements put the first five modes within 1e-5.
pub fn ss_beam_frequencies() -> Result<Vec<Check>> {
    let s = yang_yau_section();
    let b = planar_girder(&[25.0], s, 40, 5, Damping::default())?;
    let c = (s.e * s.iy / s.mass_per_length).sqrt();
    Ok((1..=5)
        .map(|j| {
            let exact = (j as f64 * PI / 25.0).powi(2) * c / (2.0 * PI);
            Check::rel(
                "fe_simple_beam",
                &format!("f{j} (Hz)"),
                b.omega[j - 1] / (2.0 * PI),
                exact,
                1e-3,
            )
        })
        .collect())
}

/// Natural frequencies of a continuous Euler–Bernoulli beam on pinned supports, from the roots of
/// the exact characteristic determinant (w = A sin βx + B cos βx + C sinh βx + D cosh βx per
/// span; zero deflection at supports, continuous slope and moment, zero end moments).
pub fn continuous_beam_frequencies(spans: &[f64], ei: f64, mu: f64, count: usize) -> Vec<f64> {
    let n = spans.len();
    let det = |beta: f64| -> f64 {
        let mut a = DMat::zeros(4 * n, 4 * n);
        let (mut row, b2) = (0, beta * beta);
        let w = |x: f64| {
            [
                (beta * x).sin(),
                (beta * x).cos(),
                (beta * x).sinh(),
                (beta * x).cosh(),
            ]
        };
        let wd = |x: f64| {
            [
                beta * (beta * x).cos(),
                -beta * (beta * x).sin(),
                beta * (beta * x).cosh(),
                beta * (beta * x).sinh(),
            ]
        };
        let wdd = |x: f64| {
            [
                -b2 * (beta * x).sin(),
                -b2 * (beta * x).cos(),
                b2 * (beta * x).sinh(),
                b2 * (beta * x).cosh(),
            ]
        };
        let mut put = |row: usize, span: usize, v: [f64; 4], s: f64| {
            for k in 0..4 {
                a[(row, 4 * span + k)] += s * v[k];
            }
        };
        put(row, 0, w(0.0), 1.0);
        row += 1;
        put(row, 0, wdd(0.0), 1.0 / b2);
        row += 1;
        for (i, &l) in spans.iter().enumerate() {
            put(row, i, w(l), 1.0);
            row += 1;
            if i + 1 < n {
                put(row, i + 1, w(0.0), 1.0);
                row += 1;
                put(row, i, wd(l), 1.0 / beta);
                put(row, i + 1, wd(0.0), -1.0 / beta);
                row += 1;
                put(row, i, wdd(l), 1.0 / b2);
                put(row, i + 1, wdd(0.0), -1.0 / b2);
                row += 1;
            }
        }
        put(row, n - 1, wdd(spans[n - 1]), 1.0 / b2);
        // normalise each row so the determinant stays O(1)
        for r in 0..4 * n {
            let m = (0..4 * n)
                .map(|c| a[(r, c)].abs())
                .fold(0.0, f64::max)
                .max(1e-300);
            for c in 0..4 * n {
                a[(r, c)] /= m;
            }
        }
        determinant(&a)
    };
    let lmax = spans.iter().cloned().fold(0.0, f64::max);
    let mut roots = Vec::new();
    let step = 0.002 * PI / lmax;
    let (mut b0, mut d0) = (step, det(step));
    while roots.len() < count {
        let b1 = b0 + step;
        let d1 = det(b1);
        if d0 == 0.0 || d0.signum() != d1.signum() {
            let (mut lo, mut hi, mut dlo) = (b0, b1, d0);
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                let dm = det(mid);
                if dm.signum() == dlo.signum() {
                    lo = mid;
                    dlo = dm;
                } else {
                    hi = mid;
                }
            }
            roots.push(0.5 * (lo + hi));
        }
        b0 = b1;
        d0 = d1;
    }
    roots
        .iter()
        .map(|b| b * b * (ei / mu).sqrt() / (2.0 * PI))
        .collect()
}

/// FE frequencies of the 30–40–30 m continuous beam against the characteristic equation.
pub fn continuous_beam() -> Result<Vec<Check>> {
    let s = bench_section();
    let b = planar_girder(&[30.0, 40.0, 30.0], s, 40, 5, Damping::default())?;
    let exact = continuous_beam_frequencies(&[30.0, 40.0, 30.0], s.e * s.iy, s.mass_per_length, 5);
    Ok((0..5)
        .map(|j| {
            Check::rel(
                "fe_continuous_30_40_30",
                &format!("f{} (Hz)", j + 1),
                b.omega[j] / (2.0 * PI),
                exact[j],
                1e-3,
            )
        })
        .collect())
}

/// The benchmark girder section: E = 2.943e10 Pa, I = 2.9 m⁴, 2303 kg/m.
pub fn bench_section() -> SectionConfig {
    SectionConfig {
        e: 2.943e10,
        g: None,
        a: 1.0,
        iy: 2.9,
        iz: None,
        j: None,
        mass_per_length: 2303.0,
        mass_inertia_per_length: None,
    }
}

/// Cable-supported structures with hand answers:
/// (a) a simple beam propped at mid-span by a vertical cable: δ = P / (48EI/L³ + EA/L_c);
/// (b) a mass held by two taut horizontal cables (tension T, length a each, Ernst modulus):
///     f_axial = √(2E_eqA/a / m)/2π, f_transverse = √(2T/a / m)/2π, m the point mass plus the
///     lumped half-cable masses. Both exact for the discretisation used, so the tolerance is 1e-6.
pub fn cable_structures() -> Result<Vec<Check>> {
    let mut out = Vec::new();
    // (a)
    let (l, lc, ei, ea, p) = (20.0, 10.0, 2.0e9, 4.0e8, 1.0e5);
    let sec = SectionConfig {
        e: 2e11,
        g: None,
        a: 0.1,
        iy: ei / 2e11,
        iz: None,
        j: None,
        mass_per_length: 1000.0,
        mass_inertia_per_length: None,
    };
    let mut m = girder(&GirderConfig {
        spans: vec![l],
        elements_per_span: Some(4),
        element_length: None,
        section: sec,
        planar: false,
    })?;
    let anchor = m.nodes.len();
    m.nodes.push([l / 2.0, 0.0, lc]);
    m.supports.push((anchor, [true; 6]));
    m.elements.push(Element::Truss {
        nodes: [2, anchor],
        e: 2e11,
        a: ea / 2e11,
        mass_per_length: 0.0,
        tension: 0.0,
        ernst: false,
    });
    let mut f = vec![0.0; 6 * m.nodes.len()];
    f[6 * 2 + 2] = -p;
    let u = m.assemble()?.static_solve(&f)?;
    let exact = p / (48.0 * ei / l.powi(3) + ea / lc);
    out.push(Check::rel(
        "cable_propped_beam",
        "mid-span deflection (m)",
        -u[6 * 2 + 2],
        exact,
        1e-6,
    ));
    // (b)
    let (a, e, area, mu, t, mass) = (100.0, 1.95e11, 0.005, 40.0, 2.0e6, 2.0e4);
    let mut m = FeModel {
        nodes: vec![[0.0, 0.0, 0.0], [a, 0.0, 0.0], [2.0 * a, 0.0, 0.0]],
        ..Default::default()
    };
    for n in [0, 2] {
        m.supports.push((n, [true; 6]));
    }
    m.supports
        .push((1, [false, false, false, true, true, true]));
    for nodes in [[0, 1], [1, 2]] {
        m.elements.push(Element::Truss {
            nodes,
            e,
            a: area,
            mass_per_length: mu,
            tension: t,
            ernst: true,
        });
    }
    m.masses.push(PointMass {
        node: 1,
        mass,
        inertia: [0.0; 3],
    });
    let eig = eigen::solve(
        &m.assemble()?,
        &EigenRequest {
            n_modes: 3,
            f_max_hz: None,
            method: EigenMethod::Dense,
        },
    )?;
    let m_eff = mass + mu * a;
    let e_eq = e / (1.0 + (mu * G * a).powi(2) * e * area / (12.0 * t.powi(3)));
    let ft = (2.0 * t / a / m_eff).sqrt() / (2.0 * PI);
    let fa = (2.0 * e_eq * area / a / m_eff).sqrt() / (2.0 * PI);
    let f: Vec<f64> = eig.omega2.iter().map(|w| w.sqrt() / (2.0 * PI)).collect();
    out.push(Check::rel(
        "cable_held_mass",
        "transverse f (Hz)",
        f[0],
        ft,
        1e-6,
    ));
    out.push(Check::rel(
        "cable_held_mass",
        "transverse f, 2nd plane (Hz)",
        f[1],
        ft,
        1e-6,
    ));
    out.push(Check::rel(
        "cable_held_mass",
        "axial f, Ernst modulus (Hz)",
        f[2],
        fa,
        1e-6,
    ));
    // (c) a rigid link: a vertical load P on an arm 5 m to the side of mid-span gives the beam
    //     deflection PL³/48EI plus the twist P·e/k_t (k_t = 2GJ/(L/2)) times the arm e.
    let mut m = girder(&GirderConfig {
        spans: vec![l],
        elements_per_span: Some(4),
        element_length: None,
        section: sec,
        planar: false,
    })?;
    let (arm, e_arm) = (m.nodes.len(), 5.0);
    m.nodes.push([l / 2.0, e_arm, 0.0]);
    m.links.push(Link {
        master: 2,
        slave: arm,
        dofs: [true; 6],
    });
    let asm = m.assemble()?;
    let s = sec.to_section();
    let mut f = vec![0.0; 6 * m.nodes.len()];
    f[6 * arm + 2] = -p;
    let u = asm.static_solve(&f)?;
    let exact =
        p * l.powi(3) / (48.0 * s.e * s.iy) + e_arm * p * e_arm / (2.0 * s.g * s.j / (l / 2.0));
    out.push(Check::rel(
        "rigid_link_arm",
        "arm-end deflection (m)",
        -u[6 * arm + 2],
        exact,
        1e-6,
    ));
    Ok(out)
}

/// Moving-force dynamic amplification at mid-span of a simple beam (docs/validation.md §1.1, full
/// series): 20 modes and Δt = T₁/400 reproduce the series within 0.5 % (issue tolerance).
pub fn moving_force() -> Result<Vec<Check>> {
    let s = yang_yau_section();
    let l = 25.0;
    let b = planar_girder(&[l], s, 40, 20, Damping::default())?;
    let f1 = b.omega[0] / (2.0 * PI);
    let p = 5750.0 * G;
    let dst = p * l.powi(3) / (48.0 * s.e * s.iy);
    let mut out = Vec::new();
    let mut force = VehicleSpec::of(ModelKind::MovingForce);
    force.axle_weights = vec![p];
    let model = force.build("P")?;
    for (alpha, daf) in [(0.1, 1.0965), (0.3, 1.4105), (0.617, 1.7317), (1.0, 1.5481)] {
        let v = 2.0 * f1 * l * alpha;
        let opts = SolverOptions {
            dt: 1.0 / f1 / 400.0,
            free_vibration: 2.0 / f1,
            ..Default::default()
        };
        let r = run(&b, &single(model.clone(), v), &RoadProfile::smooth(), &opts)?;
        let (_, dynamic) = peak_of(&b, &r, "mid1", Quantity::Displacement);
        out.push(Check::rel(
            "moving_force",
            &format!("DAF at α = {alpha}"),
            dynamic / dst,
            daf,
            5e-3,
        ));
    }
    // α = 1/3: no residual vibration after exit (docs/validation.md §1.1)
    let v = 2.0 * f1 * l / 3.0;
    let opts = SolverOptions {
        dt: 1.0 / f1 / 400.0,
        free_vibration: 3.0 / f1,
        record_histories: true,
        ..Default::default()
    };
    let r = run(&b, &single(model, v), &RoadProfile::smooth(), &opts)?;
    let h = r.histories.as_ref().unwrap();
    let j = b
        .responses
        .iter()
        .position(|s| s.point == "mid1" && s.quantity == Quantity::Displacement)
        .unwrap();
    let t_exit = l / v;
    let resid = h
        .time
        .iter()
        .zip(&h.dynamic_values[j])
        .filter(|(t, _)| **t > t_exit + 1e-9)
        .map(|(_, w)| w.abs())
        .fold(0.0, f64::max);
    out.push(Check {
        case: "moving_force".into(),
        quantity: "residual amplitude / δst at α = 1/3".into(),
        value: resid / dst,
        reference: 0.0,
        tolerance: 0.01,
        absolute: true,
    });
    Ok(out)
}

/// The Yang & Yau sprung mass (docs/validation.md §1.2): static 2.2062 mm (±0.2 %), peak 2.4075 mm (±1 %),
/// vehicle peak acceleration 0.148 m/s² (±3 %); plus Δt convergence and energy conservation.
pub fn yang_yau() -> Result<Vec<Check>> {
    let b = planar_girder(&[25.0], yang_yau_section(), 40, 10, Damping::default())?;
    let mut sm = VehicleSpec::of(ModelKind::SprungMass);
    sm.mass = Some(5750.0);
    sm.k = Some(1595e3);
    let ev = single(sm.build("sprung")?, 100.0 / 3.6);
    let run_dt = |dt: f64, hist: bool| {
        let opts = SolverOptions {
            dt,
            free_vibration: 2.0,
            record_histories: hist,
            ..Default::default()
        };
        run(&b, &ev, &RoadProfile::smooth(), &opts)
    };
    let r = run_dt(5e-4, true)?;
    let (st, dy) = peak_of(&b, &r, "mid1", Quantity::Displacement);
    let mut out = vec![
        Check::rel(
            "yang_yau",
            "static mid-span deflection (mm)",
            st * 1e3,
            2.2062,
            2e-3,
        ),
        Check::rel(
            "yang_yau",
            "peak mid-span deflection (mm)",
            dy * 1e3,
            2.4075,
            1e-2,
        ),
        Check::rel(
            "yang_yau",
            "vehicle peak acceleration (m/s²)",
            r.max_vehicle_acceleration[0],
            0.148,
            3e-2,
        ),
    ];
    // Δt convergence: halving the step changes the peak by < 0.2 % (issue)
    let r2 = run_dt(2.5e-4, false)?;
    let (_, dy2) = peak_of(&b, &r2, "mid1", Quantity::Displacement);
    out.push(Check {
        case: "convergence".into(),
        quantity: "peak change, Δt 0.5 → 0.25 ms".into(),
        value: (dy2 - dy).abs() / dy,
        reference: 0.0,
        tolerance: 2e-3,
        absolute: true,
    });
    // energy of the undamped bridge in free vibration after the vehicle has left: drift per period
    let h = r.histories.as_ref().unwrap();
    let t_exit = 25.0 / (100.0 / 3.6);
    let e: Vec<f64> = h
        .time
        .iter()
        .zip(&h.modal_energy)
        .filter(|(t, _)| **t > t_exit + 1e-3)
        .map(|(_, e)| *e)
        .collect();
    let (e0, e1) = (e[0], e[e.len() - 1]);
    let periods = (h.time[h.time.len() - 1] - t_exit) * b.omega[0] / (2.0 * PI);
    out.push(Check {
        case: "convergence".into(),
        quantity: "free-vibration energy drift per period".into(),
        value: ((e1 - e0) / e0).abs() / periods,
        reference: 0.0,
        tolerance: 1e-6,
        absolute: true,
    });
    Ok(out)
}

/// A 12 m wide concrete deck section with vertical, lateral and torsional stiffness, for 3-D
/// girder checks.
pub fn deck_section_3d() -> SectionConfig {
    SectionConfig {
        e: 3.45e10,
        g: None,
        a: 5.0,
        iy: 2.5,
        iz: Some(40.0),
        j: Some(6.0),
        mass_per_length: 12000.0,
        mass_inertia_per_length: Some(12000.0 * 12.0f64.powi(2) / 12.0),
    }
}

/// A 3-D girder (two lanes, torsion and lateral modes) crossed by three 3-D trucks in both
/// directions on a rough road: partitioned iteration vs the monolithic solve, peaks within 0.1 %.
pub fn coupling_check() -> Result<Vec<Check>> {
    let sec = deck_section_3d();
    let spans = [30.0, 40.0];
    let model = girder(&GirderConfig {
        spans: spans.to_vec(),
        elements_per_span: Some(20),
        element_length: None,
        section: sec,
        planar: false,
    })?;
    let b = basis_of(
        &model,
        12,
        Damping::Constant { ratio: 0.02 },
        &midspan_points(&spans),
    )?;
    let trucks = [
        (vec![40e3, 100e3], vec![5.5]),
        (vec![50e3, 70e3, 130e3], vec![3.0, 5.0]),
        (
            vec![45e3, 130e3, 100e3, 100e3, 100e3],
            vec![3.5, 4.0, 1.4, 1.4],
        ),
    ];
    let mut ev = Event::default();
    for (i, (w, s)) in trucks.iter().enumerate() {
        let mut t = VehicleSpec::of(ModelKind::Truck3d);
        t.axle_weights = w.clone();
        t.axle_spacings = s.clone();
        t.track_width = Some(1.8);
        ev.models.push(t.build(&format!("truck{}", i + 1))?);
    }
    ev.placements = vec![
        Placement {
            model: 0,
            lane_y: 1.75,
            direction: Direction::Increasing,
            speed: 20.0,
            entry_time: 0.0,
        },
        Placement {
            model: 1,
            lane_y: -1.75,
            direction: Direction::Decreasing,
            speed: 25.0,
            entry_time: 0.4,
        },
        Placement {
            model: 2,
            lane_y: 5.25,
            direction: Direction::Increasing,
            speed: 22.0,
            entry_time: 1.0,
        },
    ];
    let road = synthetic_road(-30.0, 110.0, &[-2.65, -0.85, 0.85, 2.65, 4.35, 6.15]);
    let mut out = Vec::new();
    let opts = SolverOptions {
        dt: 2e-3,
        free_vibration: 0.5,
        approach: 10.0,
        ..Default::default()
    };
    let rp = run(&b, &ev, &road, &opts)?;
    let rm = run(
        &b,
        &ev,
        &road,
        &SolverOptions {
            coupling: Coupling::Monolithic,
            ..opts
        },
    )?;
    for (j, shape) in b.responses.iter().enumerate() {
        let (p, m) = (rp.peaks[j].dynamic_peak(), rm.peaks[j].dynamic_peak());
        out.push(Check::rel(
            "partitioned_vs_monolithic",
            &format!("{} {} peak", shape.point, shape.quantity.as_str()),
            p,
            m,
            1e-3,
        ));
    }
    for (i, (p, m)) in rp
        .max_vehicle_acceleration
        .iter()
        .zip(&rm.max_vehicle_acceleration)
        .enumerate()
    {
        out.push(Check::rel(
            "partitioned_vs_monolithic",
            &format!("truck{} peak body acceleration", i + 1),
            *p,
            *m,
            1e-3,
        ));
    }
    Ok(out)
}

/// A deterministic rough profile (sum of sines with incommensurate wavelengths, a few mm), used
/// where a test needs roughness independent of the random-field generator.
pub fn synthetic_road(x0: f64, x1: f64, paths: &[f64]) -> RoadProfile {
    let dx = 0.05;
    let n = ((x1 - x0) / dx) as usize + 1;
    let z = paths
        .iter()
        .enumerate()
        .map(|(k, _)| {
            (0..n)
                .map(|i| {
                    let x = x0 + i as f64 * dx;
                    let ph = k as f64 * 0.7;
                    2e-3 * (2.0 * PI * x / 7.3 + ph).sin()
                        + 1e-3 * (2.0 * PI * x / 2.9 + 2.0 * ph).sin()
                        + 5e-4 * (2.0 * PI * x / 0.83 + ph).sin()
                })
                .collect()
        })
        .collect();
    RoadProfile {
        x0,
        dx,
        y: paths.to_vec(),
        z,
    }
}

/// Every case of the suite, in order.
pub fn run_all() -> Result<Vec<Check>> {
    let mut out = Vec::new();
    for f in [
        ss_beam_frequencies,
        continuous_beam,
        cable_structures,
        moving_force,
        yang_yau,
        coupling_check,
    ] {
        out.extend(f()?);
    }
    Ok(out)
}

//! Free lateral motion of vehicles on slip-angle tyres (`[solver] tyre_lateral = "slip"`,
//! docs/vehicles.md): each placement's matrices with the slip law's linear part (module
//! `contact`), and seed 000's driver δ(t) = −λ₁·Y(t − ε) − λ₂·Ẏ(t − ε) on the front axle, fed by
//! a ring buffer of each placement's committed lane offsets (allocated once per run).
//!
//! The lane offset Y is the body's centre-of-gravity lateral displacement (vehicle axes, +y the
//! vehicle's left; the DOF `body_y`), Ẏ its velocity. The delayed value at t_{n+1} − ε, with
//! ε/Δt = m + f (m ≥ 1 an integer, 0 ≤ f < 1), is interpolated linearly between the committed
//! steps n + 1 − m and n − m: Y = (1 − f)·Y_{n+1−m} + f·Y_{n−m}, so a delay that is a multiple of
//! Δt reads a stored step exactly. Before the run every vehicle is at rest in its lane (Y = 0).
//! Both integrators read the steer at the start of a step and store the offsets after its
//! commit, so they steer identically.

use super::kinematics::Kinematics;
use super::state::State;
use super::{Event, SolverOptions};
use crate::vehicle::lateral::Driver;
use crate::vehicle::{ContactSpring, VehicleModel};
use rustfft::num_complex::Complex64;

/// A model's matrices with the slip law at speed V (m/s): each slip tyre's lateral spring
/// (k_y, c_y) out of K and C, the law's dashpot C_α/V into C, −C_α at (wheel y, body yaw) into K
/// (the wheel's force C_α·ψ moved to the left), and the contact's lateral spring set to
/// (0, C_α/V), the dashpot to the deck. Tyres without cornering data are left as they are.
pub fn slip_model(m: &VehicleModel, speed: f64) -> VehicleModel {
    let mut s = m.clone();
    for c in &mut s.contacts {
        let (Some(sp), Some(k)) = (c.lateral_spring, c.cornering) else {
            continue;
        };
        let (dy, cs) = (sp.dof, k.stiffness / speed);
        s.k[(dy, dy)] -= sp.k;
        s.c[(dy, dy)] += cs - sp.c;
        s.k[(dy, k.yaw_dof)] -= k.stiffness;
        c.lateral_spring = Some(ContactSpring {
            dof: dy,
            k: 0.0,
            c: cs,
        });
    }
    s
}

/// The slip law's per-placement data and the driver's delay line.
pub struct Steering {
    /// Per placement: its model with the slip law at its speed ([`slip_model`]).
    pub models: Vec<VehicleModel>,
    /// Per placement: the steer angle δ of the step being computed (rad; 0 without a driver).
    pub steer: Vec<f64>,
    /// Per placement: the global index of its body's lateral DOF, for models with slip tyres.
    body_y: Vec<Option<usize>>,
    delay: Option<DelayLine>,
}

/// The driver's gains and the ring buffer of committed (Y, Ẏ), placement-major.
struct DelayLine {
    driver: Driver,
    /// ε/Δt = lag + frac.
    lag: usize,
    frac: f64,
    /// Slots per placement (lag + 2).
    len: usize,
    ring: Vec<[f64; 2]>,
    /// Steps committed so far.
    committed: usize,
}

impl Steering {
    /// The slip models and the delay line of a run (the driver's delay ≥ Δt is checked by
    /// `solver::simulate`).
    pub fn new(kin: &Kinematics, event: &Event, opts: &SolverOptions) -> Self {
        let models: Vec<VehicleModel> = kin
            .instances
            .iter()
            .map(|inst| slip_model(&event.models[inst.model], inst.speed))
            .collect();
        let body_y = kin
            .instances
            .iter()
            .zip(&models)
            .map(|(inst, m)| {
                let slip = m.contacts.iter().any(|c| c.cornering.is_some());
                let dof = m.dof_names.iter().position(|n| n == "body_y");
                dof.filter(|_| slip).map(|d| inst.first_dof + d)
            })
            .collect();
        let delay = opts.driver.map(|driver| {
            let r = driver.delay / opts.dt;
            let near = r.round();
            let (lag, frac) = if (r - near).abs() <= 1e-9 * near.max(1.0) {
                (near as usize, 0.0)
            } else {
                (r.floor() as usize, r - r.floor())
            };
            let len = lag + 2;
            DelayLine {
                driver,
                lag,
                frac,
                len,
                ring: vec![[0.0; 2]; len * kin.instances.len()],
                committed: 0,
            }
        });
        Self {
            steer: vec![0.0; models.len()],
            models,
            body_y,
            delay,
        }
    }

    /// The steer angles of the next step from the delayed offsets.
    #[inline]
    pub fn update(&mut self) {
        let Some(d) = &self.delay else {
            return;
        };
        let j1 = d.committed as isize + 1 - d.lag as isize;
        let at = |ii: usize, j: isize| -> [f64; 2] {
            if j <= 0 {
                [0.0; 2]
            } else {
                d.ring[ii * d.len + j as usize % d.len]
            }
        };
        for (ii, b) in self.body_y.iter().enumerate() {
            if b.is_none() {
                continue;
            }
            let (a, b) = (at(ii, j1), at(ii, j1 - 1));
            let y = (1.0 - d.frac) * a[0] + d.frac * b[0];
            let yd = (1.0 - d.frac) * a[1] + d.frac * b[1];
            self.steer[ii] = -d.driver.lambda1 * y - d.driver.lambda2 * yd;
        }
    }

    /// Stores the offsets of a committed step.
    #[inline]
    pub fn commit(&mut self, s: &State) {
        let Some(d) = &mut self.delay else {
            return;
        };
        d.committed += 1;
        let slot = d.committed % d.len;
        for (ii, b) in self.body_y.iter().enumerate() {
            if let Some(i) = *b {
                d.ring[ii * d.len + slot] = [s.u[i], s.ud[i]];
            }
        }
    }
}

/// The roots of a placement's whole vehicle on a rigid road with the driver: the zeros of
///   χ(s) = det(s²M + sC + K + e^{−sε}(λ₁ + λ₂s)·b·e_yᵀ),
/// with M (diagonal), C, K the placement's slip model, b the steer input (C_α on each steered
/// tyre's wheel DOF) and e_y the body's lateral DOF. The guesses are the eigenvalues of the
/// first-order loop (u, u̇) with the delay's Padé approximant
/// ([`crate::vehicle::lateral::delayed_loop_eigenvalues`]) with real part above −10 1/s (the
/// region where a loop loses its stability); each is refined by Newton's method on χ'/χ (a
/// central difference of the determinant's ratio, the rows scaled by their masses and the
/// determinant carried as mantissa and exponent, so large models do not overflow). Returns the
/// distinct converged roots, rightmost first; empty for a model without steered slip tyres or
/// a body lateral DOF.
pub fn vehicle_roots(m: &VehicleModel, driver: &Driver) -> anyhow::Result<Vec<Complex64>> {
    let n = m.n_dof();
    let Some(ey) = m.dof_names.iter().position(|x| x == "body_y") else {
        return Ok(Vec::new());
    };
    let mut b = vec![0.0; n];
    for c in &m.contacts {
        if let (Some(sp), Some(k)) = (c.lateral_spring, c.cornering) {
            if k.steered {
                b[sp.dof] += k.stiffness;
            }
        }
    }
    if b.iter().all(|v| *v == 0.0) {
        return Ok(Vec::new());
    }
    // ẋ = [[0, I], [−M⁻¹K, −M⁻¹C]] x + [0; M⁻¹b] δ,  δ = −(λ₁ Y + λ₂ Ẏ)(t − ε)
    let mut plant = faer::Mat::<f64>::zeros(2 * n, 2 * n);
    let (mut bx, mut kx) = (vec![0.0; 2 * n], vec![0.0; 2 * n]);
    for i in 0..n {
        let mi = m.m[(i, i)];
        plant[(i, n + i)] = 1.0;
        for j in 0..n {
            plant[(n + i, j)] = -m.k[(i, j)] / mi;
            plant[(n + i, n + j)] = -m.c[(i, j)] / mi;
        }
        bx[n + i] = b[i] / mi;
    }
    (kx[ey], kx[n + ey]) = (driver.lambda1, driver.lambda2);
    let guesses: Vec<Complex64> =
        crate::vehicle::lateral::delayed_loop_eigenvalues(&plant, &bx, &kx, driver.delay)?
            .into_iter()
            .filter(|g| g.re > -10.0)
            .collect();
    let mut work = vec![Complex64::new(0.0, 0.0); n * n];
    let mut det = |s: Complex64| -> (Complex64, i64) {
        let fb = (-s * driver.delay).exp() * (driver.lambda1 + driver.lambda2 * s);
        for i in 0..n {
            let scale = 1.0 / m.m[(i, i)];
            for j in 0..n {
                let mut v = s * s * m.m[(i, j)] + s * m.c[(i, j)] + m.k[(i, j)];
                if j == ey {
                    v += fb * b[i];
                }
                work[i * n + j] = v * scale;
            }
        }
        scaled_det(&mut work, n)
    };
    let mut roots: Vec<Complex64> = Vec::new();
    for g in guesses {
        let mut s = g;
        let mut converged = false;
        for _ in 0..100 {
            let h = 1e-6 * (1.0 + s.norm());
            let (d0, e0) = det(s);
            let (dp, ep) = det(s + h);
            let (dm, em) = det(s - h);
            if d0.norm() == 0.0 {
                converged = true;
                break;
            }
            let ratio = |d: Complex64, e: i64| d / d0 * 2f64.powi((e - e0) as i32);
            let g = (ratio(dp, ep) - ratio(dm, em)) / (2.0 * h);
            if g.norm() == 0.0 || !g.norm().is_finite() {
                break;
            }
            let step = 1.0 / g;
            s -= step;
            if step.norm() < 1e-10 * (1.0 + s.norm()) {
                converged = true;
                break;
            }
        }
        if converged
            && s.re.is_finite()
            && !roots
                .iter()
                .any(|r| (r - s).norm() < 1e-6 * (1.0 + s.norm()))
        {
            roots.push(s);
        }
    }
    roots.sort_by(|a, b| b.re.total_cmp(&a.re));
    Ok(roots)
}

/// The determinant of the complex n×n matrix `a` (row-major, overwritten) by Gaussian
/// elimination with partial pivoting, as (mantissa, exponent of 2).
fn scaled_det(a: &mut [Complex64], n: usize) -> (Complex64, i64) {
    let (mut mant, mut exp) = (Complex64::new(1.0, 0.0), 0i64);
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i * n + c].norm().total_cmp(&a[j * n + c].norm()))
            .unwrap_or(c);
        let piv = a[p * n + c];
        if piv.norm() == 0.0 {
            return (Complex64::new(0.0, 0.0), 0);
        }
        if p != c {
            for k in 0..n {
                a.swap(p * n + k, c * n + k);
            }
            mant = -mant;
        }
        mant *= piv;
        let e = mant.norm().log2().floor();
        mant /= 2f64.powi(e as i32);
        exp += e as i64;
        for r in c + 1..n {
            let f = a[r * n + c] / piv;
            if f.norm() == 0.0 {
                continue;
            }
            for k in c..n {
                let v = a[c * n + k];
                a[r * n + k] -= f * v;
            }
        }
    }
    (mant, exp)
}

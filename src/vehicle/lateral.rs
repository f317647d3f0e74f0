//! The linear bicycle model of a road vehicle's lateral motion with seed 000's driver
//! δ(t) = −λ₁·Y(t − ε) − λ₂·Ẏ(t − ε) (docs/vehicles.md), on a straight rigid
//! road at constant speed V, under a side force F_S and a yawing moment M_z (the crosswind).
//!
//! Vehicle axes as in [`crate::vehicle`] (x forward, y left, z up; yaw positive turning left).
//! State x = (v, r, ψ, Y): lateral velocity of the centre of gravity in vehicle axes (m/s), yaw
//! rate (rad/s), heading relative to the lane (rad), lateral offset from the lane centre (m, +y):
//!   m(v̇ + V r) = F_f + F_r + F_S,   I_z ṙ = a F_f − b F_r + M_z,   ψ̇ = r,   Ẏ = v + V ψ,
//!   F_f = −C_f α_f, α_f = (v + a r)/V − δ;   F_r = −C_r α_r, α_r = (v − b r)/V,
//! with the steer δ on the front axle. Units of the driver: λ₁ in rad/m, λ₂ in rad·s/m, ε in s
//! (seed 000 prints (0.2, 0.7) without units and no ε).
//!
//! Steady state (r = 0, Ẏ = 0): body sideslip β = v/V and δ from C_f(β − δ) + C_r β = F_S and
//! a C_f(β − δ) − b C_r β = M_z; heading ψ = −β; offset Y = −δ/λ₁.
//!
//! Closed-loop stability: the characteristic equation det(sI − A + e^{−sε} B K) = 0 of the
//! delayed loop. Its roots are found from the eigenvalues of the loop with the delay replaced
//! by its [6/6] Padé approximant, each refined by Newton's method on the exact characteristic
//! function (the roots a delay adds far out at large |Im s| lie deep in the left half-plane for
//! this retarded loop; the rightmost root is among the refined ones).

use anyhow::{anyhow, bail, Result};
use faer::Mat;
use rustfft::num_complex::Complex64;

/// Bicycle-model parameters (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bicycle {
    /// Mass (kg).
    pub mass: f64,
    /// Yaw inertia about the centre of gravity (kg·m²).
    pub yaw_inertia: f64,
    /// Distances from the centre of gravity to the front and rear axles (m).
    pub a: f64,
    pub b: f64,
    /// Cornering stiffnesses of the front and rear axles (N/rad).
    pub c_front: f64,
    pub c_rear: f64,
    /// Speed (m/s).
    pub speed: f64,
}

/// Seed 000's driver: δ = −λ₁ Y(t − ε) − λ₂ Ẏ(t − ε).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Driver {
    /// rad/m.
    pub lambda1: f64,
    /// rad·s/m.
    pub lambda2: f64,
    /// Reaction time ε (s).
    pub delay: f64,
}

/// Steady state under a constant side force and yaw moment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyState {
    /// Body sideslip β = v/V (rad).
    pub sideslip: f64,
    /// Front steer δ (rad).
    pub steer: f64,
    /// Heading ψ = −β (rad).
    pub heading: f64,
    /// Lateral offset Y = −δ/λ₁ (m).
    pub offset: f64,
}

/// A time history of the closed loop.
#[derive(Debug, Clone, PartialEq)]
pub struct Response {
    pub dt: f64,
    /// States (v, r, ψ, Y) at t = k·dt, k = 0 … n.
    pub states: Vec<[f64; 4]>,
    /// Steer at each t (rad).
    pub steer: Vec<f64>,
}

/// The closed loop's roots and their verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct Stability {
    /// Roots of the exact characteristic equation (refined), rightmost first.
    pub roots: Vec<Complex64>,
    /// Largest real part (1/s): the loop is stable when it is negative.
    pub max_real: f64,
}

impl Stability {
    pub fn stable(&self) -> bool {
        self.max_real < 0.0
    }
}

impl Bicycle {
    /// The equivalent bicycle of a vehicle model with slip-angle tyres at speed V (m/s); None
    /// when it has none, or no steered or no unsteered tyre.
    ///
    /// - mass: the laterally moving masses (the DOFs with role `Lateral`: body and wheel sets);
    /// - centre of gravity: the centroid of the static wheel loads (for the 3-D truck the body's
    ///   and the wheel sets' centre alike, since both scale with the wheel loads);
    /// - yaw inertia: the body's (DOF `body_yaw`) plus each wheel set's m·x², x its axle's
    ///   distance from the centre of gravity;
    /// - front axle: the steered tyres, C_f their C_α summed, a their distance ahead of the
    ///   centre of gravity; rear: the other tyres, C_r summed, b their C_α-weighted mean distance
    ///   behind it. Exact for two axles; with more, the rear axles' yaw damping Σ C_i b_i² is
    ///   taken as C_r b².
    pub fn of_model(m: &crate::vehicle::VehicleModel, speed: f64) -> Option<Self> {
        let slip: Vec<_> = m
            .contacts
            .iter()
            .filter_map(|c| c.cornering.map(|k| (c, k)))
            .collect();
        if slip.is_empty() {
            return None;
        }
        let w: f64 = m.contacts.iter().map(|c| c.static_load).sum();
        let x_cg = m
            .contacts
            .iter()
            .map(|c| c.static_load * c.offset)
            .sum::<f64>()
            / w;
        let lateral = crate::vehicle::DofRole::Lateral;
        let mass: f64 = (0..m.n_dof())
            .filter(|&i| m.dof_roles[i] == lateral)
            .map(|i| m.m[(i, i)])
            .sum();
        let yaw = m.dof_names.iter().position(|n| n == "body_yaw")?;
        let mut yaw_inertia = m.m[(yaw, yaw)];
        let (mut cf, mut cfa, mut cr, mut crb) = (0.0, 0.0, 0.0, 0.0);
        for (c, k) in &slip {
            let x = c.offset - x_cg;
            if let Some(sp) = c.lateral_spring {
                yaw_inertia += m.m[(sp.dof, sp.dof)] * x * x;
            }
            if k.steered {
                cf += k.stiffness;
                cfa -= k.stiffness * x;
            } else {
                cr += k.stiffness;
                crb += k.stiffness * x;
            }
        }
        if cf == 0.0 || cr == 0.0 {
            return None;
        }
        Some(Self {
            mass,
            yaw_inertia,
            a: cfa / cf,
            b: crb / cr,
            c_front: cf,
            c_rear: cr,
            speed,
        })
    }

    fn check(&self) -> Result<()> {
        for (k, v) in [
            ("mass", self.mass),
            ("yaw_inertia", self.yaw_inertia),
            ("a", self.a),
            ("b", self.b),
            ("c_front", self.c_front),
            ("c_rear", self.c_rear),
            ("speed", self.speed),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                bail!("bicycle model: `{k}` must be positive, got {v}");
            }
        }
        Ok(())
    }

    /// The state matrix A, the steer input B and the wind input E (columns F_S, M_z).
    pub fn matrices(&self) -> ([[f64; 4]; 4], [f64; 4], [[f64; 2]; 4]) {
        let (m, iz, a, b, cf, cr, v) = (
            self.mass,
            self.yaw_inertia,
            self.a,
            self.b,
            self.c_front,
            self.c_rear,
            self.speed,
        );
        let am = [
            [
                -(cf + cr) / (m * v),
                -(a * cf - b * cr) / (m * v) - v,
                0.0,
                0.0,
            ],
            [
                -(a * cf - b * cr) / (iz * v),
                -(a * a * cf + b * b * cr) / (iz * v),
                0.0,
                0.0,
            ],
            [0.0, 1.0, 0.0, 0.0],
            [1.0, 0.0, v, 0.0],
        ];
        let bm = [cf / m, a * cf / iz, 0.0, 0.0];
        let em = [[1.0 / m, 0.0], [0.0, 1.0 / iz], [0.0, 0.0], [0.0, 0.0]];
        (am, bm, em)
    }

    /// The steady state under side force `fs` (N, +y) and yaw moment `mz` (N·m, turning left).
    pub fn steady_state(&self, driver: &Driver, fs: f64, mz: f64) -> Result<SteadyState> {
        self.check()?;
        if driver.lambda1 == 0.0 {
            bail!("bicycle model: the driver's λ₁ is 0, so there is no steady lane offset");
        }
        let (a, b) = (self.a, self.b);
        // front force share F_f' = C_f(β − δ), rear C_r β
        let front = (mz + b * fs) / (a + b);
        let rear = fs - front;
        let beta = rear / self.c_rear;
        let delta = beta - front / self.c_front;
        Ok(SteadyState {
            sideslip: beta,
            steer: delta,
            heading: -beta,
            offset: -delta / driver.lambda1,
        })
    }

    fn feedback(driver: &Driver, v: f64) -> [f64; 4] {
        [driver.lambda2, 0.0, driver.lambda2 * v, driver.lambda1]
    }

    /// Classical RK4 from rest in the lane (the history before t = 0 is that state), with the
    /// wind (fs, mz) applied from t = 0, over `steps` steps of `dt`. The delayed state is a cubic
    /// Hermite interpolation of the stored steps (fourth order, like RK4); ε must be 0 or ≥ dt.
    pub fn simulate(
        &self,
        driver: &Driver,
        fs: f64,
        mz: f64,
        dt: f64,
        steps: usize,
    ) -> Result<Response> {
        self.check()?;
        if !(dt > 0.0) || !(driver.delay == 0.0 || driver.delay >= dt) {
            bail!("bicycle model: the time step must be positive and the delay 0 or ≥ dt (dt = {dt}, ε = {})", driver.delay);
        }
        let (am, bm, em) = self.matrices();
        let k = Self::feedback(driver, self.speed);
        let rhs = |x: &[f64; 4], delta: f64| -> [f64; 4] {
            let mut d = [0.0; 4];
            for i in 0..4 {
                d[i] = (0..4).map(|j| am[i][j] * x[j]).sum::<f64>()
                    + bm[i] * delta
                    + em[i][0] * fs
                    + em[i][1] * mz;
            }
            d
        };
        let steer_of = |x: &[f64; 4]| -(0..4).map(|j| k[j] * x[j]).sum::<f64>();
        let mut states = Vec::with_capacity(steps + 1);
        let mut derivs: Vec<[f64; 4]> = Vec::with_capacity(steps + 1);
        let mut steer = Vec::with_capacity(steps + 1);
        let x0 = [0.0; 4];
        states.push(x0);
        steer.push(steer_of(&x0));
        derivs.push(rhs(&x0, steer[0]));
        // delayed state at time τ from the stored steps (constant history before 0)
        let delayed = |states: &[[f64; 4]], derivs: &[[f64; 4]], tau: f64| -> [f64; 4] {
            if tau <= 0.0 {
                return x0;
            }
            let s = tau / dt;
            let i = (s.floor() as usize).min(states.len() - 1);
            if i + 1 >= states.len() {
                return states[i];
            }
            let t = s - i as f64;
            let (h00, h10, h01, h11) = (
                (1.0 + 2.0 * t) * (1.0 - t) * (1.0 - t),
                t * (1.0 - t) * (1.0 - t),
                t * t * (3.0 - 2.0 * t),
                t * t * (t - 1.0),
            );
            let mut x = [0.0; 4];
            for j in 0..4 {
                x[j] = h00 * states[i][j]
                    + h10 * dt * derivs[i][j]
                    + h01 * states[i + 1][j]
                    + h11 * dt * derivs[i + 1][j];
            }
            x
        };
        for n in 0..steps {
            let t = n as f64 * dt;
            let x = states[n];
            let input = |tt: f64, xs: &[f64; 4]| -> f64 {
                if driver.delay == 0.0 {
                    steer_of(xs)
                } else {
                    steer_of(&delayed(&states, &derivs, tt - driver.delay))
                }
            };
            let add = |x: &[f64; 4], d: &[f64; 4], h: f64| -> [f64; 4] {
                std::array::from_fn(|j| x[j] + h * d[j])
            };
            let k1 = rhs(&x, input(t, &x));
            let x2 = add(&x, &k1, 0.5 * dt);
            let k2 = rhs(&x2, input(t + 0.5 * dt, &x2));
            let x3 = add(&x, &k2, 0.5 * dt);
            let k3 = rhs(&x3, input(t + 0.5 * dt, &x3));
            let x4 = add(&x, &k3, dt);
            let k4 = rhs(&x4, input(t + dt, &x4));
            let x1: [f64; 4] = std::array::from_fn(|j| {
                x[j] + dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
            });
            let d1 = input(t + dt, &x1);
            states.push(x1);
            steer.push(d1);
            derivs.push(rhs(&x1, d1));
        }
        Ok(Response { dt, states, steer })
    }

    /// The exact characteristic function χ(s) = det(sI − A + e^{−sε} B K).
    pub fn characteristic(&self, driver: &Driver, s: Complex64) -> Complex64 {
        let (am, bm, _) = self.matrices();
        let k = Self::feedback(driver, self.speed);
        let e = (-s * driver.delay).exp();
        let mut m = [[Complex64::new(0.0, 0.0); 4]; 4];
        for i in 0..4 {
            for j in 0..4 {
                let id = if i == j { s } else { Complex64::new(0.0, 0.0) };
                m[i][j] = id - am[i][j] + e * bm[i] * k[j];
            }
        }
        det4(m)
    }

    /// Roots of the closed loop (see the module documentation for the method).
    pub fn stability(&self, driver: &Driver) -> Result<Stability> {
        self.check()?;
        let (am, bm, _) = self.matrices();
        let k = Self::feedback(driver, self.speed);
        let mut plant = Mat::<f64>::zeros(4, 4);
        for i in 0..4 {
            for j in 0..4 {
                plant[(i, j)] = am[i][j];
            }
        }
        let mut guesses = delayed_loop_eigenvalues(&plant, &bm, &k, driver.delay)?;
        let mut roots: Vec<Complex64> = Vec::new();
        for g in guesses.drain(..) {
            if let Some(r) = self.newton(driver, g) {
                if !roots
                    .iter()
                    .any(|x| (x - r).norm() < 1e-7 * (1.0 + r.norm()))
                {
                    roots.push(r);
                }
            }
        }
        if roots.is_empty() {
            bail!("bicycle model: no root of the characteristic equation converged");
        }
        roots.sort_by(|a, b| b.re.total_cmp(&a.re));
        Ok(Stability {
            max_real: roots[0].re,
            roots,
        })
    }

    /// Newton's method on χ(s) with a central-difference derivative; None if it does not
    /// converge in 50 iterations.
    fn newton(&self, driver: &Driver, mut s: Complex64) -> Option<Complex64> {
        for _ in 0..50 {
            let f = self.characteristic(driver, s);
            let h = 1e-6 * (1.0 + s.norm());
            let df = (self.characteristic(driver, s + h) - self.characteristic(driver, s - h))
                / (2.0 * h);
            if df.norm() == 0.0 || !df.norm().is_finite() {
                return None;
            }
            let step = f / df;
            s -= step;
            if step.norm() < 1e-12 * (1.0 + s.norm()) {
                return Some(s);
            }
        }
        None
    }
}

/// The eigenvalues of the loop ẋ = A x + B δ, δ(t) = −K x(t − ε) with the delay replaced by its
/// [6/6] Padé approximant P/Q (P = Σ c_j (−sε)^j, Q = Σ c_j (sε)^j) in controllable canonical
/// form, H = d + C_d (sI − A_d)⁻¹ B_d for the monic Q: the guesses for the exact roots. The loop
/// matrix is balanced first (its companion row spans ten orders of magnitude). ε = 0: the
/// eigenvalues of A − BK.
pub fn delayed_loop_eigenvalues(
    plant: &Mat<f64>,
    b: &[f64],
    k: &[f64],
    delay: f64,
) -> Result<Vec<Complex64>> {
    const N: usize = 6;
    let m = plant.nrows();
    let mut a = if delay > 0.0 {
        let mut c = [0.0; N + 1];
        for (j, cj) in c.iter_mut().enumerate() {
            *cj = fact(2 * N - j) * fact(N) / (fact(2 * N) * fact(j) * fact(N - j));
        }
        let qn = c[N] * delay.powi(N as i32);
        let q: Vec<f64> = (0..=N).map(|j| c[j] * delay.powi(j as i32) / qn).collect();
        let p: Vec<f64> = (0..=N)
            .map(|j| c[j] * (-delay).powi(j as i32) / qn)
            .collect();
        let d = p[N];
        let cd: Vec<f64> = (0..N).map(|j| p[j] - d * q[j]).collect();
        let mut a = Mat::<f64>::zeros(m + N, m + N);
        // plant with δ = −(d K x + C_d ξ)
        for i in 0..m {
            for j in 0..m {
                a[(i, j)] = plant[(i, j)] - b[i] * d * k[j];
            }
            for j in 0..N {
                a[(i, m + j)] = -b[i] * cd[j];
            }
        }
        // ξ' = A_d ξ + e_N (K x): companion rows
        for j in 0..N - 1 {
            a[(m + j, m + j + 1)] = 1.0;
        }
        for j in 0..N {
            a[(m + N - 1, m + j)] = -q[j];
        }
        for j in 0..m {
            a[(m + N - 1, j)] = k[j];
        }
        a
    } else {
        let mut a = Mat::<f64>::zeros(m, m);
        for i in 0..m {
            for j in 0..m {
                a[(i, j)] = plant[(i, j)] - b[i] * k[j];
            }
        }
        a
    };
    balance(&mut a);
    a.eigenvalues()
        .map_err(|e| anyhow!("the driver loop's eigenvalue problem failed: {e:?}"))
}

/// Balances a square matrix in place by a diagonal similarity D⁻¹AD with powers of 2 (the
/// Parlett–Reinsch iteration: each row and column pair scaled until their off-diagonal 1-norms
/// agree within a factor 2), which leaves the eigenvalues unchanged and makes them accurate.
fn balance(a: &mut Mat<f64>) {
    let n = a.nrows();
    loop {
        let mut done = true;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for j in 0..n {
                if j != i {
                    c += a[(j, i)].abs();
                    r += a[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let (s, mut f) = (c + r, 1.0);
            let (mut c2, mut r2) = (c, r);
            while c2 < r2 / 2.0 {
                f *= 2.0;
                c2 *= 4.0;
            }
            while c2 > r2 * 2.0 {
                f /= 2.0;
                r2 *= 4.0;
            }
            if (c2 + r2) / f < 0.95 * s {
                done = false;
                for j in 0..n {
                    a[(i, j)] /= f;
                    a[(j, i)] *= f;
                }
            }
        }
        if done {
            return;
        }
    }
}

fn fact(n: usize) -> f64 {
    (1..=n).map(|k| k as f64).product()
}

/// Determinant of a complex 4×4 matrix by Gaussian elimination with partial pivoting.
fn det4(mut m: [[Complex64; 4]; 4]) -> Complex64 {
    let mut det = Complex64::new(1.0, 0.0);
    for c in 0..4 {
        let p = (c..4)
            .max_by(|&i, &j| m[i][c].norm().total_cmp(&m[j][c].norm()))
            .unwrap();
        if m[p][c].norm() == 0.0 {
            return Complex64::new(0.0, 0.0);
        }
        if p != c {
            m.swap(p, c);
            det = -det;
        }
        det *= m[c][c];
        for r in c + 1..4 {
            let f = m[r][c] / m[c][c];
            for k in c..4 {
                let v = m[c][k];
                m[r][k] -= f * v;
            }
        }
    }
    det
}

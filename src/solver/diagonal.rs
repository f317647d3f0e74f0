//! The vehicle-free bridge with its aeroelastic extras as a diagonalised linear recurrence: the
//! wind-only run of a wind-on sample in O((2+L)·N) per step instead of the Newmark step's
//! O(7N²).
//!
//! Without vehicles the bridge step of [`PartitionedStepper`] (implicit extras, lag states) is a
//! linear time-invariant map of the state (q, q̇, q̈, y) and of the step's load f_{k+1} (the load
//! hook is called once per step, at its end). Every equation holds at the end of a step, so
//! q̈_k = M⁻¹(f_k + Σ_l y_l,k − C q̇_k − K q_k) ([`Lift`]) and the reduced state z = (q, q̇, y)
//! ((2+L)·N values) follows
//!
//!   z_{k+1} = A z_k + B₀ f_k + B₁ f_{k+1}.
//!
//! A, B₀ and B₁ are not derived again: their columns are the existing step applied to lifted unit
//! states and unit loads, so the recurrence is the same discretisation (to round-off, not an
//! approximation of it). A = V D V⁻¹ with V real (a complex pair λ = a ± ib takes the columns
//! Re v, Im v and the block [[a, b], [−b, a]] of D), so ξ = V⁻¹z advances by 2×2 blocks:
//!
//!   ξ_{k+1} = D ξ_k + W₀ f_k + W₁ f_{k+1},   W = V⁻¹B.
//!
//! The load is a constant plus a modal series on a uniform grid interpolated linearly in time
//! ([`ModalSeries`]); interpolation commutes with W, so the series is projected once per run
//! (one matrix product over its samples) and each step interpolates the projected values.
//! Responses are R q = (R V_q) ξ. A decomposition whose eigenvector matrix has a 1-norm
//! condition number above [`MAX_CONDITION`] is refused (the caller keeps the Newmark step).

use anyhow::{bail, Result};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors};
use faer::linalg::matmul::matmul;
use faer::linalg::solvers::{PartialPivLu, Solve};
use faer::{Accum, Mat, MatRef, Par};

use super::kernels::{fused_mul_add, padded, Fused};
use super::kinematics::Kinematics;
use super::modes::Matrices;
use super::partitioned::PartitionedStepper;
use super::state::State;
use super::stepper::{Grid, StepOutcome, Stepper};
use super::{Event, ExternalLoads, ModalExtras, NoLoads, SimResult, SolverOptions, Status};
use crate::aero::buffeting::ModalSeries;
use crate::bridge::ModalBasis;
use crate::field::RoadProfile;
use crate::linalg::Lu;
use crate::response::Peaks;
use crate::shared::pool::Pool;

/// Largest accepted 1-norm condition number κ₁(V) = ‖V‖₁‖V⁻¹‖₁ of the eigenvector matrix (unit
/// columns, a complex pair's two columns scaled together). The projection and the
/// reconstruction lose up to κ₁·ε of relative accuracy: 1e8 keeps that below ~2e-8 of the
/// state's size, well inside every tolerance the wind-only response feeds.
pub const MAX_CONDITION: f64 = 1e8;

/// q̈ from the rest of the state and the load: M q̈ = f + Σ_l y_l − C q̇ − K q.
struct Lift {
    mass: Lu,
    mats: Matrices,
    lags: usize,
}

impl Lift {
    fn acceleration(&self, q: &[f64], qd: &[f64], y: &[f64], f: &[f64], qdd: &mut [f64]) {
        let n = q.len();
        let mut tmp = vec![0.0; n];
        qdd.copy_from_slice(f);
        for l in 0..self.lags {
            for i in 0..n {
                qdd[i] += y[l * n + i];
            }
        }
        for (mat, x) in [(&self.mats.damping, qd), (&self.mats.stiffness, q)] {
            mat.mul_vec(x, &mut tmp);
            for i in 0..n {
                qdd[i] -= tmp[i];
            }
        }
        let mut work = vec![0.0; n];
        self.mass.solve_in_place(qdd, &mut work);
    }
}

/// Adds a unit load on mode j.
struct UnitLoad(usize);

impl ExternalLoads for UnitLoad {
    fn modal(&mut self, _: f64, _: &[f64], _: &[f64], q_force: &mut [f64]) {
        q_force[self.0] += 1.0;
    }
    fn vehicle(&mut self, _: f64, _: usize, _: f64, _: &mut [f64]) {}
}

/// The diagonalised wind-only recurrence of one (basis, extras, Δt): built once per mean speed.
pub struct DiagonalBridge {
    /// Time step (s) it was built for.
    pub dt: f64,
    /// κ₁(V) of the accepted decomposition.
    pub condition: f64,
    n: usize,
    lags: usize,
    /// Reduced state size (2+L)·N.
    ns: usize,
    /// ξ_{k+1,i} = diag_i ξ_{k,i} + off_i ξ_{k,partner(i)} (+ loads), in the step's layout
    /// ([`Layout`]).
    diag: Vec<f64>,
    off: Vec<f64>,
    layout: Layout,
    /// V (ns × ns), columns in the decomposition's order, and its LU factors (ξ₀ = V⁻¹z₀ per run).
    v: Mat<f64>,
    v_lu: PartialPivLu<f64>,
    /// [W₀; W₁] (2ns × N), rows in the step's layout.
    w: Mat<f64>,
    /// R V_q (responses × ld), row-major, columns in the step's layout, rows zero-padded to
    /// ld = [`padded`]`(ns)` for [`fused_mul_add`].
    resp: Vec<f64>,
    /// Run the AVX2 build of the step (detected; [`DiagonalBridge::baseline`] turns it off).
    avx2: bool,
    /// The runs' projected load series [W₀; W₁]·series (2ns × samples, megabytes), kept
    /// between runs.
    projected: Pool<Mat<f64>>,
    lift: Lift,
}

impl std::fmt::Debug for DiagonalBridge {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DiagonalBridge")
            .field("dt", &self.dt)
            .field("condition", &self.condition)
            .field("states", &self.ns)
            .finish()
    }
}

impl DiagonalBridge {
    /// The recurrence of the vehicle-free step with `extras` at time step `dt`. Fails for
    /// explicit extras (their step is not a map of (q, q̇, y) alone), when a probing step fails,
    /// when the eigen-decomposition fails, or when κ₁(V) > [`MAX_CONDITION`] (the message gives
    /// it).
    pub fn new(basis: &ModalBasis, extras: &ModalExtras, dt: f64) -> Result<Self> {
        if extras.explicit {
            bail!("explicit extras: the step is not a map of (q, q̇, y) alone");
        }
        let opts = SolverOptions {
            dt,
            ..SolverOptions::default()
        };
        let (event, road) = (Event::default(), RoadProfile::smooth());
        let mut st = PartitionedStepper::new(basis, extras, &event, &road, &opts)?;
        let sizes = st.problem().sizes();
        let (n, lags) = (sizes.modes, sizes.lags);
        let ns = (2 + lags) * n;
        let lift = Lift {
            mass: Lu::new(&st.problem().modal.physical(basis).mass)?,
            mats: st.problem().modal.physical(basis),
            lags,
        };
        let t0 = st.problem().kin.t_start;
        let mut state = State::default();
        // one probing step from state z (q̈ lifted with load f0), load f1 by `loads`: the new z
        let mut probe =
            |z: &[f64], f0: &[f64], loads: &mut dyn ExternalLoads| -> Result<Vec<f64>> {
                let mut s = st.zero_state(std::mem::take(&mut state));
                s.q.copy_from_slice(&z[..n]);
                s.qd.copy_from_slice(&z[n..2 * n]);
                s.y.copy_from_slice(&z[2 * n..]);
                let mut qdd = vec![0.0; n];
                lift.acceleration(&s.q, &s.qd, &s.y, f0, &mut qdd);
                s.qdd.copy_from_slice(&qdd);
                let outcome = st.step(&mut s, t0 + dt, loads);
                if !matches!(outcome, StepOutcome::Converged { .. }) {
                    bail!("a probing step of the wind-only recurrence failed: {outcome:?}");
                }
                let mut out = Vec::with_capacity(ns);
                out.extend_from_slice(&s.q);
                out.extend_from_slice(&s.qd);
                out.extend_from_slice(&s.y);
                state = s;
                Ok(out)
            };
        let zero_f = vec![0.0; n];
        let zero_z = vec![0.0; ns];
        let mut a = Mat::<f64>::zeros(ns, ns);
        let mut b = Mat::<f64>::zeros(ns, 2 * n);
        let mut e = vec![0.0; ns];
        for j in 0..ns {
            e[j] = 1.0;
            let col = probe(&e, &zero_f, &mut NoLoads)?;
            e[j] = 0.0;
            for i in 0..ns {
                a[(i, j)] = col[i];
            }
        }
        let mut ef = vec![0.0; n];
        for j in 0..n {
            ef[j] = 1.0;
            let c0 = probe(&zero_z, &ef, &mut NoLoads)?;
            ef[j] = 0.0;
            let c1 = probe(&zero_z, &zero_f, &mut UnitLoad(j))?;
            for i in 0..ns {
                b[(i, j)] = c0[i];
                b[(i, n + j)] = c1[i];
            }
        }
        let (mut v, diag, off, partner) = decompose(a.as_ref())?;
        // unit columns, a pair's two columns by one factor (keeps its 2×2 block)
        let mut j = 0;
        while j < ns {
            let w = if partner[j] == j { 1 } else { 2 };
            let norm = (j..j + w)
                .map(|c| (0..ns).map(|i| v[(i, c)] * v[(i, c)]).sum::<f64>())
                .sum::<f64>()
                .sqrt();
            for c in j..j + w {
                for i in 0..ns {
                    v[(i, c)] /= norm;
                }
            }
            j += w;
        }
        let lu = v.partial_piv_lu();
        let vinv = lu.solve(Mat::<f64>::identity(ns, ns));
        let norm1 = |m: MatRef<'_, f64>| {
            (0..m.ncols())
                .map(|c| (0..m.nrows()).map(|i| m[(i, c)].abs()).sum::<f64>())
                .fold(0.0, f64::max)
        };
        let condition = norm1(v.as_ref()) * norm1(vinv.as_ref());
        if !(condition <= MAX_CONDITION) {
            bail!(
                "the eigenvector matrix of the wind-only step has κ₁ = {condition:.3e} > {MAX_CONDITION:.0e}"
            );
        }
        let mut wb = Mat::<f64>::zeros(ns, 2 * n);
        matmul(
            wb.as_mut(),
            Accum::Replace,
            vinv.as_ref(),
            b.as_ref(),
            1.0,
            Par::Seq,
        );
        // stacked [W₀; W₁]: rows 0..ns the f_k gain, ns..2ns the f_{k+1} gain
        let w = Mat::from_fn(2 * ns, n, |i, j| {
            if i < ns {
                wb[(i, j)]
            } else {
                wb[(i - ns, n + j)]
            }
        });
        let nr = basis.responses.len();
        let mut resp = vec![0.0; nr * ns];
        for (r, shape) in basis.responses.iter().enumerate() {
            for c in 0..ns {
                resp[r * ns + c] = (0..n).map(|i| shape.values[i] * v[(i, c)]).sum();
            }
        }
        // the step's layout: the same numbers, moved
        let layout = Layout::new(&partner);
        let order = &layout.order;
        let w = Mat::from_fn(2 * ns, n, |i, j| {
            let (half, k) = (i / ns, i % ns);
            w[(half * ns + order[k], j)]
        });
        let ld = padded(ns);
        let resp = (0..nr * ld)
            .map(|i| match i % ld {
                c if c < ns => resp[(i / ld) * ns + order[c]],
                _ => 0.0,
            })
            .collect();
        Ok(Self {
            dt,
            condition,
            n,
            lags,
            ns,
            diag: order.iter().map(|&k| diag[k]).collect(),
            off: order.iter().map(|&k| off[k]).collect(),
            layout,
            v,
            v_lu: lu,
            w,
            resp,
            lift,
            avx2: avx2(),
            projected: Pool::default(),
        })
    }

    /// This recurrence with the baseline build of its step and of the responses' product
    /// (the same bits as the AVX2 build, tests/aero.rs).
    pub fn baseline(mut self) -> Self {
        self.avx2 = false;
        self
    }

    /// The wind-only run of [`super::simulate_bridge_only`] with `opts` (its grid, initial
    /// state — required — and peak window) under the load `hold` + `series`(t): peaks and, when
    /// `opts.record_responses`, the response series over the peak window (no histories: those
    /// need the Newmark path). With `handover` = Some(k), also the state after grid step k (q,
    /// q̇, q̈ and the lag states, for [`SolverOptions::resume`]).
    pub fn run(
        &self,
        basis: &ModalBasis,
        opts: &SolverOptions,
        hold: &[f64],
        series: Option<&ModalSeries>,
        handover: Option<usize>,
    ) -> Result<(SimResult, Option<State>)> {
        let (n, ns) = (self.n, self.ns);
        if opts.dt != self.dt {
            bail!(
                "the recurrence was built for Δt = {} s, the run has {} s",
                self.dt,
                opts.dt
            );
        }
        if opts.resume.is_some() || opts.stop_after_step.is_some() || opts.record_histories {
            bail!("the diagonal wind-only run starts from `initial`, runs to the end and records no histories");
        }
        let Some((q0, qd0)) = &opts.initial else {
            bail!("the diagonal wind-only run needs an initial state");
        };
        if let Some(s) = series {
            if s.n_modes != n || s.n_t == 0 {
                bail!(
                    "the modal series has {} modes and {} samples, the bridge {n} modes",
                    s.n_modes,
                    s.n_t
                );
            }
        }
        let kin = Kinematics::new(basis, &Event::default(), opts);
        let grid = Grid::of(&kin, opts.dt);
        // constant part of W₀f_k + W₁f_{k+1} and the projected series [W₀s_i; W₁s_i] (column i)
        let hold_m = MatRef::from_column_major_slice(hold, n, 1);
        let mut c2 = Mat::<f64>::zeros(2 * ns, 1);
        matmul(
            c2.as_mut(),
            Accum::Replace,
            self.w.as_ref(),
            hold_m,
            1.0,
            Par::Seq,
        );
        let cst: Vec<f64> = (0..ns).map(|i| c2[(i, 0)] + c2[(ns + i, 0)]).collect();
        let projected = series.map(|s| {
            let data = MatRef::from_column_major_slice(&s.data, n, s.n_t);
            let mut g = self.projected.lease(|old| {
                old.filter(|g| g.nrows() == 2 * ns && g.ncols() == s.n_t)
                    .unwrap_or_else(|| Mat::zeros(2 * ns, s.n_t))
            });
            matmul(
                g.as_mut(),
                Accum::Replace,
                self.w.as_ref(),
                data,
                1.0,
                Par::Seq,
            );
            g
        });
        // ξ₀ = V⁻¹ z₀
        let mut z0 = Mat::<f64>::zeros(ns, 1);
        for i in 0..n {
            z0[(i, 0)] = q0[i];
            z0[(n + i, 0)] = qd0[i];
        }
        let xi0 = self.v_lu.solve(z0);
        // ξ zero-padded to ld for the responses' product
        let ld = padded(ns);
        let mut xi = vec![0.0; ld];
        for (x, &k) in xi.iter_mut().zip(&self.layout.order) {
            *x = xi0[(k, 0)];
        }
        let mut next = vec![0.0; ld];
        let nr = basis.responses.len();
        let mut peaks = vec![Peaks::default(); nr];
        let mut responses = vec![Vec::new(); if opts.record_responses { nr } else { 0 }];
        let mut handed = None;
        let mut t_prev = grid.time(0);
        let mut rv = vec![0.0; nr];
        let (avx2, isa) = if self.avx2 {
            (true, Fused::detect())
        } else {
            (false, Fused::Portable)
        };
        for k in 1..=grid.n_steps {
            let t = grid.time(k);
            let loads = match (&projected, series) {
                (Some(g), Some(s)) => {
                    let ((a0, b0, f0), (a1, b1, f1)) = (s.weights(t_prev), s.weights(t));
                    Some(Loads {
                        at: [
                            &g.col_as_slice(a0)[..ns],
                            &g.col_as_slice(b0)[..ns],
                            &g.col_as_slice(a1)[ns..],
                            &g.col_as_slice(b1)[ns..],
                        ],
                        f0,
                        f1,
                    })
                }
                _ => None,
            };
            let finite = self.step(avx2, &xi, &cst, loads, &mut next);
            std::mem::swap(&mut xi, &mut next);
            if !finite {
                return Ok((
                    self.result(peaks, responses, Status::Diverged { t }, k),
                    None,
                ));
            }
            if opts.peak_window.is_none_or(|(a, b)| t >= a && t <= b) {
                rv.iter_mut().for_each(|v| *v = 0.0);
                fused_mul_add(isa, &self.resp, &xi, &mut rv);
                for (r, &dv) in rv.iter().enumerate() {
                    peaks[r].record(t, 0.0, dv);
                    if opts.record_responses {
                        responses[r].push(dv);
                    }
                }
            }
            if handover == Some(k) {
                handed = Some(self.state_at(t, &xi, hold, series));
            }
            t_prev = t;
        }
        Ok((
            self.result(peaks, responses, Status::Ok, grid.n_steps),
            handed,
        ))
    }

    /// The full state (q, q̇, q̈, y) at time t from ξ.
    fn state_at(&self, t: f64, xi: &[f64], hold: &[f64], series: Option<&ModalSeries>) -> State {
        let (n, ns) = (self.n, self.ns);
        // ξ back in the decomposition's order, so z sums in the order of V's columns
        let mut x = vec![0.0; ns];
        for (&k, &v) in self.layout.order.iter().zip(xi) {
            x[k] = v;
        }
        let xi = &x;
        let z: Vec<f64> = (0..ns)
            .map(|i| (0..ns).map(|c| self.v[(i, c)] * xi[c]).sum())
            .collect();
        let mut f = hold.to_vec();
        if let Some(s) = series {
            s.add_at(t, &mut f);
        }
        let mut qdd = vec![0.0; n];
        self.lift
            .acceleration(&z[..n], &z[n..2 * n], &z[2 * n..], &f, &mut qdd);
        State {
            t,
            q: z[..n].to_vec(),
            qd: z[n..2 * n].to_vec(),
            qdd,
            y: z[2 * n..(2 + self.lags) * n].to_vec(),
            ..State::default()
        }
    }

    fn result(
        &self,
        peaks: Vec<Peaks>,
        responses: Vec<Vec<f64>>,
        status: Status,
        steps: usize,
    ) -> SimResult {
        SimResult {
            status,
            peaks,
            peaks_sub: Vec::new(),
            peaks_tot: Vec::new(),
            responses,
            max_vehicle_acceleration: Vec::new(),
            histories: None,
            steps,
            mean_iterations: 0.0,
            max_iterations: 0,
            min_contact_force: 0.0,
            flops: 0.0,
            vehicles: Vec::new(),
        }
    }
}

/// The order of ξ in the step: the first components of the complex pairs, then their second
/// components in the same order, then the real eigenvalues (np pairs, nr reals), so a partner
/// is at a fixed distance and the step runs over contiguous slices. ξ is only relabelled: every
/// component is computed as in the decomposition's order, from the same numbers.
#[derive(Debug, Clone)]
struct Layout {
    /// Decomposition index of each position.
    order: Vec<usize>,
    pairs: usize,
}

impl Layout {
    fn new(partner: &[usize]) -> Self {
        let firsts: Vec<usize> = (0..partner.len()).filter(|&j| partner[j] > j).collect();
        let mut order: Vec<usize> = firsts.clone();
        order.extend(firsts.iter().map(|&j| partner[j]));
        order.extend((0..partner.len()).filter(|&j| partner[j] == j));
        Self {
            order,
            pairs: firsts.len(),
        }
    }
}

/// A step's buffeting loads: the projected series' columns (W₀ at the samples around t_k, W₁
/// around t_k+1) and the interpolation weights.
struct Loads<'a> {
    at: [&'a [f64]; 4],
    f0: f64,
    f1: f64,
}

/// True when the CPU runs the AVX2 build of the step.
fn avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

impl DiagonalBridge {
    /// One step ξ → `next`; false when a new value is not finite. The AVX2 build has wider
    /// vectors only (no fused multiply–add): the same bits.
    #[inline]
    fn step(
        &self,
        avx2: bool,
        xi: &[f64],
        cst: &[f64],
        loads: Option<Loads>,
        next: &mut [f64],
    ) -> bool {
        #[cfg(target_arch = "x86_64")]
        if avx2 {
            // SAFETY: the CPU has AVX2 (`avx2()`)
            return unsafe { self.step_avx2(xi, cst, loads, next) };
        }
        let _ = avx2;
        self.step_body(xi, cst, loads, next)
    }

    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn step_avx2(
        &self,
        xi: &[f64],
        cst: &[f64],
        loads: Option<Loads>,
        next: &mut [f64],
    ) -> bool {
        self.step_body(xi, cst, loads, next)
    }

    /// ξ'_i = (d_i ξ_i + o_i ξ_partner(i) + c_i) + (W₀f_k)_i + (W₁f_k+1)_i, with the loads
    /// interpolated linearly between their samples.
    #[inline(always)]
    fn step_body(&self, xi: &[f64], cst: &[f64], loads: Option<Loads>, next: &mut [f64]) -> bool {
        let (ns, np) = (self.ns, self.layout.pairs);
        let (x, nx) = (&xi[..ns], &mut next[..ns]);
        let (d, o, c) = (&self.diag[..ns], &self.off[..ns], &cst[..ns]);
        let (xa, xb, xr) = (&x[..np], &x[np..2 * np], &x[2 * np..]);
        // (own, partner) per position, segment by segment
        for (range, own, other) in [(0..np, xa, xb), (np..2 * np, xb, xa), (2 * np..ns, xr, xr)] {
            let r = range.clone();
            for ((((v, &d), &o), &c), (&a, &b)) in nx[r.clone()]
                .iter_mut()
                .zip(&d[r.clone()])
                .zip(&o[r.clone()])
                .zip(&c[r])
                .zip(own.iter().zip(other))
            {
                *v = d * a + o * b + c;
            }
        }
        if let Some(Loads { at, f0, f1 }) = loads {
            let [a0, b0, a1, b1] = at.map(|s| &s[..ns]);
            for ((((v, &x), &y), &p), &q) in nx.iter_mut().zip(a0).zip(b0).zip(a1).zip(b1) {
                *v = (*v + (x + f0 * (y - x))) + (p + f1 * (q - p));
            }
        }
        !nx.iter().fold(false, |bad, v| bad | !v.is_finite())
    }
}

/// V and the 2×2-block D of A = V D V⁻¹ as (V, diag, off, partner).
type Decomposition = (Mat<f64>, Vec<f64>, Vec<f64>, Vec<usize>);

/// A = V D V⁻¹ with V real (faer's dense non-symmetric eigen-decomposition, sequential so the
/// result does not depend on threads).
fn decompose(a: MatRef<'_, f64>) -> Result<Decomposition> {
    let ns = a.nrows();
    let mut v = Mat::<f64>::zeros(ns, ns);
    let mut s_re = faer::diag::Diag::<f64>::zeros(ns);
    let mut s_im = faer::diag::Diag::<f64>::zeros(ns);
    let par = Par::Seq;
    let mut mem = MemBuffer::new(evd::evd_scratch::<f64>(
        ns,
        ComputeEigenvectors::No,
        ComputeEigenvectors::Yes,
        par,
        Default::default(),
    ));
    evd::evd_real(
        a,
        s_re.as_mut(),
        s_im.as_mut(),
        None,
        Some(v.as_mut()),
        par,
        MemStack::new(&mut mem),
        Default::default(),
    )
    .map_err(|e| anyhow::anyhow!("the eigen-decomposition of the wind-only step failed: {e:?}"))?;
    let (mut diag, mut off, mut partner) =
        (vec![0.0; ns], vec![0.0; ns], (0..ns).collect::<Vec<_>>());
    let mut j = 0;
    while j < ns {
        let (re, im) = (s_re[j], s_im[j]);
        diag[j] = re;
        if im == 0.0 {
            j += 1;
            continue;
        }
        if j + 1 >= ns {
            bail!(
                "the eigen-decomposition of the wind-only step left a complex eigenvalue unpaired"
            );
        }
        // columns j = Re v, j+1 = Im v of λ = re + i·im: A Re v = re Re v − im Im v,
        // A Im v = im Re v + re Im v
        diag[j + 1] = re;
        off[j] = im;
        off[j + 1] = -im;
        partner[j] = j + 1;
        partner[j + 1] = j;
        j += 2;
    }
    Ok((v, diag, off, partner))
}

//! The stepper interface, what both integrators share (the problem, its contact geometry, tyres
//! and modal equations), the consistent initial state and the time-loop driver.

use anyhow::{bail, Result};

use super::contact::{DeckMotion, Tyre, TyreLateral};
use super::kinematics::Kinematics;
use super::modes::Modal;
use super::newmark::Newmark;
use super::record::Recorder;
use super::state::{Sizes, State};
use super::steering::Steering;
use super::{Event, ExternalLoads, ModalExtras, SimResult, SolverOptions, Status};
use crate::bridge::ModalBasis;
use crate::field::RoadProfile;
use crate::linalg::Lu;
use crate::vehicle::VehicleModel;

/// How one step ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepOutcome {
    /// The state was advanced; coupling iterations used.
    Converged { iterations: usize },
    /// The coupling iteration stopped at `max_iterations` with this residual (relative to the
    /// largest static contact load); the state was not advanced.
    NotConverged { residual: f64 },
    /// The new state was not finite; the state was not advanced.
    Diverged,
}

/// The problem both integrators solve: basis, event and road, the per-step contact geometry,
/// the tyres and the discretised modal equations.
pub struct Problem<'a> {
    pub basis: &'a ModalBasis,
    pub event: &'a Event,
    pub road: &'a RoadProfile,
    pub kin: Kinematics,
    pub tyres: Vec<Tyre>,
    pub modal: Modal<'a>,
    /// The slip-angle tyre law's placement models and the driver (`tyre_lateral = "slip"`).
    pub steering: Option<Steering>,
}

impl<'a> Problem<'a> {
    pub fn new(
        basis: &'a ModalBasis,
        extras: &'a ModalExtras,
        event: &'a Event,
        road: &'a RoadProfile,
        opts: &SolverOptions,
    ) -> Self {
        let kin = Kinematics::new(basis, event, opts);
        let steering =
            (opts.tyre_lateral == TyreLateral::Slip).then(|| Steering::new(&kin, event, opts));
        let tyres = match &steering {
            Some(st) => Tyre::all(&kin, &st.models, true),
            None => Tyre::all(&kin, &event.models, false),
        };
        Self {
            basis,
            event,
            road,
            kin,
            tyres,
            modal: Modal::new(basis, extras, Newmark::average_acceleration(opts.dt)),
            steering,
        }
    }

    /// The matrices of placement `ii`: its slip model with the slip law, else its model.
    #[inline(always)]
    pub fn model(&self, ii: usize) -> &VehicleModel {
        match &self.steering {
            Some(st) => &st.models[ii],
            None => &self.event.models[self.kin.instances[ii].model],
        }
    }

    /// The steer angle of each placement for the step being computed (empty without the slip
    /// law: no tyre reads it).
    #[inline(always)]
    pub fn steer(&self) -> &[f64] {
        self.steering.as_ref().map_or(&[], |st| &st.steer[..])
    }

    /// After a step's commit: the driver stores the offsets of `s`.
    #[inline(always)]
    pub fn commit(&mut self, s: &State) {
        if let Some(st) = &mut self.steering {
            st.commit(s);
        }
    }

    pub fn sizes(&self) -> Sizes {
        Sizes {
            modes: self.basis.n_modes(),
            vehicle_dofs: self.kin.n_vehicle_dofs,
            contacts: self.kin.geom.len(),
            lags: self.modal.n_lags(),
        }
    }

    /// Contact geometry at time t, the contacts of slip tyres at the lateral positions of the
    /// vehicle displacements `u` (the state at the step's start), and the driver's steer.
    #[inline(always)]
    pub fn update(&mut self, t: f64, u: &[f64]) {
        let offsets = self.steering.is_some().then_some(u);
        self.kin
            .update(self.basis, self.event, self.road, t, offsets);
        if let Some(st) = &mut self.steering {
            st.update();
        }
    }

    /// Sets q̈ of `state` from the modal equations at its time with the loads at that time
    /// (consistent initial acceleration): (I + m + Σ m_c φφᵀ) q̈ = Q_ext + Q_contact + Σ y − C q̇ − K q,
    /// the contact forces from the contact law with the vehicles as they are in `state` (at rest
    /// in equilibrium at the start of a run) and the moving-mass inertia on the left.
    pub fn start(&mut self, state: &mut State, loads: &mut dyn ExternalLoads) -> Result<()> {
        let t0 = state.t;
        self.update(t0, &state.u);
        let n = self.modal.n;
        let mut rhs = vec![0.0; n];
        loads.modal(t0, &state.q, &state.qd, &mut rhs);
        let mats = self.modal.physical(self.basis);
        let mut tmp = vec![0.0; n];
        for (mat, x) in [(&mats.damping, &state.qd), (&mats.stiffness, &state.q)] {
            mat.mul_vec(x, &mut tmp);
            for i in 0..n {
                rhs[i] -= tmp[i];
            }
        }
        for l in 0..self.modal.n_lags() {
            for i in 0..n {
                rhs[i] += state.y[l * n + i];
            }
        }
        let mut mass = mats.mass;
        let zero = vec![0.0; n];
        self.kin.form_shapes(self.basis, self.event);
        let kin = &self.kin;
        let shapes = kin.shapes();
        for (ci, g) in kin.geom.iter().enumerate() {
            if !(g.active && g.on_deck) {
                continue;
            }
            let tyre = &self.tyres[ci];
            let lateral = tyre.lateral.is_some();
            let d = DeckMotion::under(g, &shapes, ci, lateral, (&state.q, &state.qd, &zero));
            let (pv, pl) = tyre.forces(&d, &state.u, &state.ud, self.steer());
            let pl = tyre.saturated(pv, pl);
            let phi = &kin.phi[ci * n..(ci + 1) * n];
            let psi = &kin.phil[ci * n..(ci + 1) * n];
            for i in 0..n {
                rhs[i] -= pv * phi[i];
                if pl != 0.0 {
                    rhs[i] += pl * psi[i];
                }
                for j in 0..n {
                    mass[(i, j)] += tyre.mass * phi[i] * phi[j];
                }
            }
        }
        let mut work = vec![0.0; n];
        Lu::new(&mass)?.solve_in_place(&mut rhs, &mut work);
        if !rhs.iter().all(|v| v.is_finite()) {
            bail!("the initial acceleration is not finite");
        }
        state.qdd.copy_from_slice(&rhs);
        Ok(())
    }
}

/// A coupled integrator: parameters and scratch fixed for a run, advancing a [`State`] one
/// step at a time. A step is a function of the state at its start (and of the loads), so a
/// caller can drive it, repeat it or inspect the state between steps.
pub trait Stepper<'a> {
    fn problem(&self) -> &Problem<'a>;
    fn problem_mut(&mut self) -> &mut Problem<'a>;

    /// Advances `state` from `state.t` to `t1` = `state.t` + Δt (the step the stepper was built
    /// for); on anything but `Converged` the state is left as it was.
    fn step(&mut self, state: &mut State, t1: f64, loads: &mut dyn ExternalLoads) -> StepOutcome;

    /// Floating-point operations of the steps taken so far by the flop model of
    /// docs/performance.md (0 for a stepper without one).
    fn flops(&self) -> f64 {
        0.0
    }

    /// A zero state at the start of the run, built on the allocations of `reuse`.
    fn zero_state(&self, reuse: State) -> State {
        let pb = self.problem();
        reuse.reset(pb.kin.t_start, pb.sizes())
    }
}

/// The run's time grid: t_i = t_start + (first + i)·Δt, i = 1 … n_steps. A run from `t_start`
/// has `first` = 0; a resumed run (`SolverOptions::resume`) continues at grid step `first`, so
/// its times are the same floating-point numbers as those of the run it was handed over from.
#[derive(Debug, Clone, Copy)]
pub struct Grid {
    pub t_start: f64,
    pub dt: f64,
    pub first: usize,
    pub n_steps: usize,
}

impl Grid {
    /// The whole grid of a run from `t_start` to `t_end`.
    pub fn of(kin: &Kinematics, dt: f64) -> Self {
        Self {
            t_start: kin.t_start,
            dt,
            first: 0,
            n_steps: ((kin.t_end - kin.t_start) / dt).ceil() as usize,
        }
    }

    /// The part of the grid after the step whose time is `t` (a resumed state's time; an error
    /// when `t` is not a grid time) up to `stop` (a grid step; None: the end).
    pub fn part(self, t: Option<f64>, stop: Option<usize>) -> Result<Self> {
        let first = match t {
            None => 0,
            Some(t) => {
                let k = ((t - self.t_start) / self.dt).round();
                if !(k >= 0.0) || self.t_start + k * self.dt != t {
                    bail!(
                        "the resumed state's t = {t} s is not a time t_start + k·Δt of this run's grid (t_start = {} s, Δt = {} s)",
                        self.t_start,
                        self.dt
                    );
                }
                k as usize
            }
        };
        let last = stop.map_or(self.n_steps, |s| s.min(self.n_steps));
        if last < first {
            bail!("the run would stop at grid step {last}, before its start at step {first}");
        }
        Ok(Self {
            first,
            n_steps: last - first,
            ..self
        })
    }

    #[inline]
    pub fn time(&self, step: usize) -> f64 {
        self.t_start + (self.first + step) as f64 * self.dt
    }
}

/// The time loop: the initial state (from `opts.initial`, or the bridge part of `opts.resume`),
/// then steps and records until the end of the grid (or `opts.stop_after_step`) or a failed step. Returns the result and the state (whose allocations the caller
/// may keep).
pub fn drive<'a, S: Stepper<'a>>(
    stepper: &mut S,
    reuse: State,
    opts: &SolverOptions,
    loads: &mut dyn ExternalLoads,
) -> (Result<SimResult>, State) {
    let mut state = stepper.zero_state(reuse);
    if let Some((q0, qd0)) = &opts.initial {
        state.q.copy_from_slice(q0);
        state.qd.copy_from_slice(qd0);
        if let Err(e) = stepper.problem_mut().start(&mut state, loads) {
            return (Err(e), state);
        }
    }
    let pb = stepper.problem();
    let grid = match Grid::of(&pb.kin, opts.dt)
        .part(opts.resume.as_ref().map(|r| r.t), opts.stop_after_step)
    {
        Ok(g) => g,
        Err(e) => return (Err(e), state),
    };
    if let Some(r) = &opts.resume {
        state.t = r.t;
        for (to, from) in [
            (&mut state.q, &r.q),
            (&mut state.qd, &r.qd),
            (&mut state.qdd, &r.qdd),
            (&mut state.y, &r.y),
        ] {
            to.copy_from_slice(from);
        }
    }
    let windward: Vec<Option<f64>> = (0..pb.kin.instances.len())
        .map(|i| loads.windward(i))
        .collect();
    let mut rec = match Recorder::new(pb.basis, &pb.kin, pb.event, opts, &grid, &windward) {
        Ok(r) => r,
        Err(e) => return (Err(e), state),
    };
    let mut status = Status::Ok;
    for step in 1..=grid.n_steps {
        let t1 = grid.time(step);
        match stepper.step(&mut state, t1, loads) {
            StepOutcome::Converged { iterations } => {
                let pb = stepper.problem();
                rec.record(pb.basis, &pb.kin, pb.event, &state, iterations);
            }
            StepOutcome::NotConverged { residual } => {
                status = Status::NotConverged { t: t1, residual };
                break;
            }
            StepOutcome::Diverged => {
                status = Status::Diverged { t: t1 };
                break;
            }
        }
    }
    let mut r = rec.finish(status);
    r.flops = stepper.flops();
    (Ok(r), state)
}

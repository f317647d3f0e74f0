//! Rail cars coupled to the deck (docs/rail.md §Coupling to the deck): the 23-DOF cars of
//! `vehicle::rail` run along a track on the bridge's modal basis.
//!
//! Deck: the modal equations of [`Modal`] (the road steppers' discretisation, Newmark average
//! acceleration, with the implicit or explicit extras and lag states of [`ModalExtras`]).
//! Car: `M q̈ + C(V) q̇ + K(V) q = f(rails)` with `(K, C) = RailCar::matrices(V)`, the same
//! Newmark rule; its effective matrix is constant per car, inverted once per run.
//!
//! Contact (the seed's no-jump assumption): the rail under each wheel is the deck plus the
//! irregularity. For wheelset w at X(t) = X_front(t) + x_w and rail r at Y_r = Y_track ± b
//! (left +, the cars run towards +X, so the car's y is the deck's Y):
//! `z_r = z_irr,r(X) + φ(X, Y_r)·q`, `ż_r = V z'_irr,r + φ·q̇ + V φ'·q`,
//! `z̈_r = V² z''_irr,r + φ·q̈` (the convective deck terms 2Vφ'·q̇ + V²φ''·q are neglected, as
//! for the road contact), `y_r = y_irr,r(X) + ψ(X)·q` and the rail material's lateral velocity
//! `ψ·q̇` (the lateral creepage; torsion's lateral motion at the rail head is left out). Off the
//! deck only the irregularity remains (a rigid track). The wheel forces of
//! `RailCar::wheel_forces` (P down on the rail, Q the rail's lateral push on the wheel) load the
//! deck as `−P φ(X, Y_r) − Q ψ(X)` per wheel.
//!
//! Coupling: a fixed-point iteration on the wheel forces within each step, with Aitken's
//! relaxation, to `tolerance` × the static wheel load. Why not monolithic: the flange springs
//! are nonlinear and the wheel loads come from the constrained rows of the car, so a
//! monolithic step would need a new (N + 23 n_cars)² factorisation per step and per flange
//! state; the iteration keeps the deck solve diagonal (or one solve with the factored
//! effective matrix) and each car solve one 23×23 solve with its factors, and it converges in a few
//! iterations because the wheelsets' mass is small against the deck's modal masses. The
//! flange forces are evaluated at the car's latest iterate, so they are converged with the rest.
//!
//! External loads ([`ExternalLoads`], the road solver's hook): the deck's modal loads of the
//! step ending at t₁ from the deck state at its start (the deck wind), and forces on each car's
//! DOFs at t₁ with its front wheelset at X (the wind on the train), constant within the step's
//! iteration. A car starts in its static equilibrium under the loads at its start. With
//! [`RailOptions::resume`] a run continues the bridge state of another run on the same grid
//! (the wind-only run's hand-over, `scenario::wind`); peaks are then taken in the peak window
//! and against the [`Baselines`] as the road recorder takes them.
//!
//! Cars are independent (no coupler: the seed's cars have no longitudinal DOF). A car enters
//! the run `approach` before the deck at rest in its static equilibrium on the track there,
//! and its safety indices and ride records are taken while any of its wheelsets is on the deck.
//! The time loop allocates nothing; the result is deterministic (one thread per run).

use anyhow::{bail, Result};

use super::modes::{mul_add, Modal};
use super::newmark::Newmark;
use super::{Baselines, ExternalLoads, ModalExtras, NoLoads, State, Status};
use crate::bridge::ModalBasis;
use crate::field::track::TrackProfile;
use crate::linalg::{DMat, Lu};
use crate::response::Peaks;
use crate::vehicle::rail::car::{wheelset_x, BODY, N_DOF, ROLL, Y, Z};
use crate::vehicle::rail::safety::{limits, sperling_index};
use crate::vehicle::rail::{RailCar, RailInput, RideDirection, SafetyIndices, WheelForces};

/// Longest run in time steps (as for road events).
const MAX_STEPS: f64 = 2e7;

/// One car's run: which model, on which track, how fast and when.
#[derive(Debug, Clone, PartialEq)]
pub struct RailPlacement {
    /// Index into `RailEvent::cars`.
    pub model: usize,
    /// Lateral position Y of the track centreline on the deck (m).
    pub track_y: f64,
    /// Speed (m/s, towards +X).
    pub speed: f64,
    /// Time the car's front wheelset passes the deck start (s).
    pub entry_time: f64,
}

/// Rail cars (each assembled once) and their runs.
#[derive(Debug, Clone, Default)]
pub struct RailEvent {
    pub cars: Vec<RailCar>,
    pub placements: Vec<RailPlacement>,
}

/// Options of a rail run.
#[derive(Debug, Clone, PartialEq)]
pub struct RailOptions {
    /// Time step (s).
    pub dt: f64,
    /// Track before the deck on which each car starts (m).
    pub approach: f64,
    /// Free vibration after the last car leaves the deck (s).
    pub free_vibration: f64,
    /// Coupling tolerance on the wheel forces, relative to the largest static wheel load.
    pub tolerance: f64,
    pub max_iterations: usize,
    /// Keep time histories (deck responses and per-car records).
    pub record_histories: bool,
    /// With histories: also the external loads on each car body (`CarHistory::body_loads`).
    pub car_load_histories: bool,
    /// Start of the run's grid t_start + i·Δt (s); None: the earliest car start. No car may
    /// start before it.
    pub t_start: Option<f64>,
    /// End of the run (s); None: the last car's exit plus `free_vibration`.
    pub t_end: Option<f64>,
    /// Continue from the bridge part (q, q̇, q̈, lag states) of a state of a run on the same
    /// grid (same `dt`, `t_start`; its time a grid time): the wind-only run's hand-over. None:
    /// the deck starts at rest.
    pub resume: Option<State>,
    /// Take peaks only within [t0, t1] (s); None: over the whole run.
    pub peak_window: Option<(f64, f64)>,
    /// Baselines of the extra peaks (`RailResult::peaks_sub`, `peaks_tot`), one series value
    /// per step of the peak window.
    pub baselines: Baselines,
}

impl Default for RailOptions {
    fn default() -> Self {
        Self {
            dt: 0.002,
            approach: 100.0,
            free_vibration: 1.0,
            tolerance: 1e-9,
            max_iterations: 100,
            record_histories: false,
            car_load_histories: false,
            t_start: None,
            t_end: None,
            resume: None,
            peak_window: None,
            baselines: Baselines::default(),
        }
    }
}

/// The running-safety and ride summary of one car while on the deck (docs/rail.md §Indices).
#[derive(Debug, Clone, PartialEq)]
pub struct CarSummary {
    /// Largest Q/P of any wheel.
    pub derailment: f64,
    /// Largest ΔP/P̄ of any wheel.
    pub load_reduction: f64,
    /// Largest |H| of any wheelset (N).
    pub wheelset_lateral: f64,
    /// Largest overturning coefficient of either bogie.
    pub overturning: f64,
    /// Largest |car-body acceleration| at its centre of mass, vertical and lateral (m/s²).
    pub body_acc_vertical: f64,
    pub body_acc_lateral: f64,
    /// Sperling index of the body accelerations over the time on the deck.
    pub sperling_vertical: f64,
    pub sperling_lateral: f64,
    /// Time steps on the deck.
    pub steps_on_deck: usize,
    /// The limits exceeded, each naming its index, value, limit and code.
    pub flags: Vec<String>,
}

/// Per-car records at every step (0 before the car starts).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CarHistory {
    /// Vertical wheel loads P (N) per wheel: wheelset-major, left then right (8 series).
    pub wheel_loads: Vec<Vec<f64>>,
    /// Wheelset lateral forces H (N), front to rear (4 series).
    pub wheelset_lateral: Vec<Vec<f64>>,
    /// Car-body accelerations at the centre of mass (m/s²).
    pub body_acc_vertical: Vec<f64>,
    pub body_acc_lateral: Vec<f64>,
    /// Position of the front wheelset (m).
    pub x_front: Vec<f64>,
    /// Whether any wheelset is on the deck.
    pub on_deck: Vec<bool>,
    /// External (wind) loads on the body: lateral force (N), vertical force (N) and the roll
    /// moment about its centre of mass (N·m); empty unless `RailOptions::car_load_histories`.
    pub body_loads: [Vec<f64>; 3],
}

/// Histories of a rail run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RailHistories {
    pub t: Vec<f64>,
    /// Dynamic value of every response shape of the basis.
    pub responses: Vec<Vec<f64>>,
    /// Static value (the static wheel loads at the same positions) of every response shape.
    pub static_responses: Vec<Vec<f64>>,
    /// Modal displacements per step (N per step, step-major).
    pub q: Vec<f64>,
    pub cars: Vec<CarHistory>,
}

/// Result of a rail run.
#[derive(Debug, Clone)]
pub struct RailResult {
    pub status: Status,
    pub steps: usize,
    pub mean_iterations: f64,
    pub max_iterations: usize,
    /// Peaks per response shape (static: the static wheel loads at the same positions).
    pub peaks: Vec<Peaks>,
    /// Peaks of R − the baseline series and of R − the baseline offset per response shape
    /// (empty without them), as `SimResult::peaks_sub` and `peaks_tot`.
    pub peaks_sub: Vec<Peaks>,
    pub peaks_tot: Vec<Peaks>,
    pub cars: Vec<CarSummary>,
    pub histories: Option<RailHistories>,
}

/// A car's per-run data and state.
struct CarRun {
    model: usize,
    v: f64,
    entry_time: f64,
    t_on: f64,
    /// Y of the left and right rail.
    y_rail: [f64; 2],
    /// x of each wheelset behind the front one (≤ 0).
    dx: [f64; 4],
    /// M⁻¹ diagonal, C and K (full), and the factors of K_eff and K.
    minv: Vec<f64>,
    c: DMat,
    k: DMat,
    keff_lu: Lu,
    k_lu: Lu,
    active: bool,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    q1: Vec<f64>,
    qd1: Vec<f64>,
    qdd1: Vec<f64>,
    /// M h_m + C h_c of the step, and the right-hand side.
    base: Vec<f64>,
    rhs: Vec<f64>,
    tmp: Vec<f64>,
    /// Shapes at each wheelset: φ left, φ' left, φ right, φ' right, ψ (N each), and whether
    /// on the deck.
    shapes: Vec<f64>,
    on: [bool; 4],
    /// Irregularity at each wheelset for the step: z, z_rate, z_acc, y per rail.
    irr: [[[f64; 2]; 4]; 4],
    rails: [RailInput; 4],
    forces: [WheelForces; 4],
    /// External forces on the car of the step, and whether any is non-zero.
    ext: Vec<f64>,
    has_ext: bool,
    static_wheel: f64,
    // accumulators
    maxima: [f64; 4],
    acc_peak: [f64; 2],
    acc_z: Vec<f64>,
    acc_y: Vec<f64>,
    history: CarHistory,
}

impl CarRun {
    fn x_front(&self, t: f64, x0: f64) -> f64 {
        x0 + self.v * (t - self.entry_time)
    }

    /// Shapes and irregularity of the four wheelsets with the front one at `xf`.
    fn locate(&mut self, basis: &ModalBasis, track: &TrackProfile, xf: f64) {
        let n = basis.n_modes();
        for w in 0..4 {
            let x = xf + self.dx[w];
            let g = track.eval(x);
            for r in 0..2 {
                self.irr[w][0][r] = g.z[r];
                self.irr[w][1][r] = self.v * g.z_x[r];
                self.irr[w][2][r] = self.v * self.v * g.z_xx[r];
                self.irr[w][3][r] = g.y[r];
            }
            let s = &mut self.shapes[w * 5 * n..(w + 1) * 5 * n];
            match basis.deck.locate(x) {
                Some(loc) => {
                    self.on[w] = true;
                    let (a, rest) = s.split_at_mut(n);
                    let (b, rest) = rest.split_at_mut(n);
                    let (c, rest) = rest.split_at_mut(n);
                    let (d, e) = rest.split_at_mut(n);
                    basis
                        .deck
                        .vertical_pair(loc, (self.y_rail[0], self.y_rail[1]), (a, b), (c, d));
                    basis.deck.lateral(loc, e);
                }
                None => {
                    self.on[w] = false;
                    s.iter_mut().for_each(|v| *v = 0.0);
                }
            }
        }
    }

    /// Rails under the wheelsets for the deck state (q, q̇, q̈).
    fn rails_from(&mut self, n: usize, q: &[f64], qd: &[f64], qdd: &[f64]) {
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        for w in 0..4 {
            let ir = &self.irr[w];
            let mut rail = RailInput {
                y: ir[3],
                z: ir[0],
                z_rate: ir[1],
                z_acc: ir[2],
                support_lateral_velocity: 0.0,
            };
            if self.on[w] {
                let s = &self.shapes[w * 5 * n..(w + 1) * 5 * n];
                for r in 0..2 {
                    let (phi, dphi) = (
                        &s[2 * r * n..(2 * r + 1) * n],
                        &s[(2 * r + 1) * n..(2 * r + 2) * n],
                    );
                    rail.z[r] += dot(phi, q);
                    rail.z_rate[r] += dot(phi, qd) + self.v * dot(dphi, q);
                    rail.z_acc[r] += dot(phi, qdd);
                }
                let psi = &s[4 * n..5 * n];
                let v = dot(psi, q);
                rail.y[0] += v;
                rail.y[1] += v;
                rail.support_lateral_velocity = dot(psi, qd);
            }
            self.rails[w] = rail;
        }
    }

    /// Adds the modal forces of the current wheel forces to `f`.
    fn load_deck(&self, n: usize, f: &mut [f64]) {
        for w in 0..4 {
            if !self.on[w] {
                continue;
            }
            let s = &self.shapes[w * 5 * n..(w + 1) * 5 * n];
            let wf = &self.forces[w];
            let psi = &s[4 * n..5 * n];
            for r in 0..2 {
                let phi = &s[2 * r * n..(2 * r + 1) * n];
                let (p, h) = (wf.vertical[r], wf.lateral[r]);
                for i in 0..n {
                    f[i] -= p * phi[i] + h * psi[i];
                }
            }
        }
    }

    /// Static equilibrium on the current rails (at rest): K q = f(rails).
    fn rest_on_rails(&mut self, car: &RailCar) {
        // the flange springs depend on q: a second pass settles a car that starts in the flange
        for _ in 0..2 {
            self.rhs.iter_mut().for_each(|v| *v = 0.0);
            car.add_rail_forces(self.v, &self.q, &self.rails, &mut self.rhs);
            self.add_ext();
            self.k_lu.solve_in_place(&mut self.rhs, &mut self.tmp);
            self.q.copy_from_slice(&self.rhs);
        }
        self.qd.iter_mut().for_each(|v| *v = 0.0);
        // q̈ = M⁻¹(f − K q), zero up to the flange's change between the passes
        self.k.mul_vec(&self.q, &mut self.tmp);
        self.rhs.iter_mut().for_each(|v| *v = 0.0);
        car.add_rail_forces(self.v, &self.q, &self.rails, &mut self.rhs);
        self.add_ext();
        for i in 0..N_DOF {
            self.qdd[i] = (self.rhs[i] - self.tmp[i]) * self.minv[i];
        }
        self.forces = car.wheel_forces(self.v, &self.q, &self.qd, &self.rails);
    }

    /// The external forces on car `c` at time t, its front wheelset at `xf` (`ext`).
    fn take_loads(&mut self, loads: &mut dyn ExternalLoads, c: usize, t: f64, xf: f64) {
        self.ext.iter_mut().for_each(|v| *v = 0.0);
        loads.vehicle(t, c, xf, &mut self.ext);
        self.has_ext = self.ext.iter().any(|v| *v != 0.0);
    }

    /// Adds the external forces to the right-hand side (nothing without any, so a run without
    /// loads keeps its bits).
    fn add_ext(&mut self) {
        if self.has_ext {
            for (r, e) in self.rhs.iter_mut().zip(&self.ext) {
                *r += e;
            }
        }
    }

    /// The step's constant part M h_m + C h_c + f_ext.
    fn history(&mut self, nb: &Newmark) {
        for i in 0..N_DOF {
            let (hm, hc) = nb.history(self.q[i], self.qd[i], self.qdd[i]);
            self.base[i] = hm / self.minv[i];
            self.tmp[i] = hc;
        }
        self.c.mul_vec_add(&self.tmp, &mut self.base);
        if self.has_ext {
            for (b, e) in self.base.iter_mut().zip(&self.ext) {
                *b += e;
            }
        }
    }

    /// Solves the car for the current rails (its end-of-step state) and its wheel forces.
    fn solve(&mut self, car: &RailCar, nb: &Newmark) {
        self.rhs.copy_from_slice(&self.base);
        car.add_rail_forces(self.v, &self.q1, &self.rails, &mut self.rhs);
        self.keff_lu.solve_in_place(&mut self.rhs, &mut self.tmp);
        for i in 0..N_DOF {
            self.q1[i] = self.rhs[i];
            (self.qd1[i], self.qdd1[i]) = nb.update(self.q[i], self.qd[i], self.qdd[i], self.q1[i]);
        }
        self.forces = car.wheel_forces(self.v, &self.q1, &self.qd1, &self.rails);
    }
}

/// The LU factors of `a` (once per run), the error naming `what`.
fn factor(a: &DMat, what: &str) -> Result<Lu> {
    Lu::new(a).map_err(|e| anyhow::anyhow!("{what}: {e}"))
}

/// Runs the cars of `event` over `track` on the deck of `basis` (extras: aeroelastic terms of
/// the deck, none for a plain run), without external loads.
pub fn simulate_rail(
    basis: &ModalBasis,
    extras: &ModalExtras,
    event: &RailEvent,
    track: &TrackProfile,
    opts: &RailOptions,
) -> Result<RailResult> {
    simulate_rail_with(basis, extras, event, track, opts, &mut NoLoads)
}

/// The span [t₀, t₁] of a run of `event` from its own start (s): the earliest car start
/// (`approach` before the deck) to the last car's exit plus `free_vibration` (valid placements
/// assumed; [`simulate_rail`] checks them).
pub fn rail_span(basis: &ModalBasis, event: &RailEvent, opts: &RailOptions) -> (f64, f64) {
    let x0 = basis.deck.x[0];
    let x1 = basis.deck.x[basis.deck.x.len() - 1];
    let (mut t_start, mut t_end) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in &event.placements {
        let Some(car) = event.cars.get(p.model) else {
            continue;
        };
        let cp = &car.params;
        let extent = wheelset_x(cp, 3) - wheelset_x(cp, 0);
        t_start = t_start.min(p.entry_time - opts.approach / p.speed);
        t_end = t_end.max(p.entry_time + (x1 - x0 - extent) / p.speed);
    }
    (t_start, t_end + opts.free_vibration)
}

/// Whether time t is inside the peak window (the road recorder's rule).
fn in_window(window: Option<(f64, f64)>, t: f64) -> bool {
    window.is_none_or(|(t0, t1)| t >= t0 && t <= t1)
}

/// As [`simulate_rail`], with external loads on the deck and the cars (`loads.modal` and
/// `loads.vehicle` with the car's index and its front wheelset's X).
pub fn simulate_rail_with(
    basis: &ModalBasis,
    extras: &ModalExtras,
    event: &RailEvent,
    track: &TrackProfile,
    opts: &RailOptions,
    loads: &mut dyn ExternalLoads,
) -> Result<RailResult> {
    if !(opts.dt > 0.0 && opts.dt.is_finite()) {
        bail!("rail run: the time step must be positive, got {}", opts.dt);
    }
    if !(opts.approach >= 0.0 && opts.free_vibration >= 0.0) {
        bail!("rail run: approach and free_vibration must be ≥ 0");
    }
    if event.placements.is_empty() {
        bail!("rail run: no cars");
    }
    let n = basis.n_modes();
    if n == 0 {
        bail!("rail run: the modal basis has no modes");
    }
    let x0 = basis.deck.x[0];
    let x1 = basis.deck.x[basis.deck.x.len() - 1];
    let modal = Modal::new(basis, extras, Newmark::average_acceleration(opts.dt));
    let nb = modal.nb;
    let mut runs = Vec::with_capacity(event.placements.len());
    let (mut t_start, mut t_end) = rail_span(basis, event, opts);
    let resume_t = opts.resume.as_ref().map(|r| r.t);
    for (i, p) in event.placements.iter().enumerate() {
        let Some(car) = event.cars.get(p.model) else {
            bail!(
                "rail car {i} refers to model {} of {}",
                p.model,
                event.cars.len()
            );
        };
        if !(p.speed > 0.0 && p.speed.is_finite()) {
            bail!(
                "rail car {i}: the speed must be positive (m/s), got {}",
                p.speed
            );
        }
        if !(p.track_y.is_finite() && p.entry_time.is_finite()) {
            bail!("rail car {i}: track_y and entry_time must be finite");
        }
        let cp = &car.params;
        let b = cp.wheel_rail.contact_half_distance;
        let dx: [f64; 4] = std::array::from_fn(|w| wheelset_x(cp, w) - wheelset_x(cp, 0));
        let (k, c) = car.matrices(p.speed);
        let mut keff = k.clone();
        keff.add_scaled(nb.a1, &c);
        for d in 0..N_DOF {
            keff[(d, d)] += nb.a0 * car.m[(d, d)];
        }
        let t_on = p.entry_time - opts.approach / p.speed;
        if let Some(tr) = resume_t {
            if t_on <= tr {
                bail!("rail car {i} starts at t = {t_on} s, not after the resumed state's t = {tr} s: hand over earlier");
            }
        }
        runs.push(CarRun {
            model: p.model,
            v: p.speed,
            entry_time: p.entry_time,
            t_on,
            y_rail: [p.track_y + b, p.track_y - b],
            dx,
            minv: (0..N_DOF).map(|d| 1.0 / car.m[(d, d)]).collect(),
            keff_lu: factor(&keff, &format!("rail car {i}: the effective matrix"))?,
            k_lu: factor(&k, &format!("rail car {i}: the stiffness matrix"))?,
            c,
            k,
            active: false,
            q: vec![0.0; N_DOF],
            qd: vec![0.0; N_DOF],
            qdd: vec![0.0; N_DOF],
            q1: vec![0.0; N_DOF],
            qd1: vec![0.0; N_DOF],
            qdd1: vec![0.0; N_DOF],
            base: vec![0.0; N_DOF],
            rhs: vec![0.0; N_DOF],
            tmp: vec![0.0; N_DOF],
            shapes: vec![0.0; 20 * n],
            on: [false; 4],
            irr: [[[0.0; 2]; 4]; 4],
            rails: [RailInput::default(); 4],
            forces: [WheelForces::default(); 4],
            ext: vec![0.0; N_DOF],
            has_ext: false,
            static_wheel: 0.5 * car.contact.axle_load,
            maxima: [0.0; 4],
            acc_peak: [0.0; 2],
            acc_z: Vec::new(),
            acc_y: Vec::new(),
            history: CarHistory::default(),
        });
    }
    if let Some(t) = opts.t_start {
        if !(t.is_finite() && t <= t_start + 1e-9 * opts.dt) {
            bail!("rail run: a car starts at t = {t_start} s, before the run's t_start = {t} s: start the run earlier");
        }
        t_start = t;
    }
    if let Some(t) = opts.t_end {
        if !(t.is_finite() && t > t_start) {
            bail!("rail run: t_end = {t} s must be later than t_start = {t_start} s");
        }
        t_end = t;
    }
    let n_steps = ((t_end - t_start) / opts.dt).ceil() as usize;
    if n_steps as f64 > MAX_STEPS {
        bail!("rail run: {n_steps} time steps is too many; check the speeds, entry times and dt");
    }
    // the grid step the run continues from (0: from t_start)
    let first = match &opts.resume {
        None => 0,
        Some(r) => {
            let k = ((r.t - t_start) / opts.dt).round();
            if !(k >= 0.0 && k <= n_steps as f64) || t_start + k * opts.dt != r.t {
                bail!(
                    "rail run: the resumed state's t = {} s is not a time t_start + k·Δt of this run's grid (t_start = {t_start} s, Δt = {} s)",
                    r.t,
                    opts.dt
                );
            }
            k as usize
        }
    };
    let time = |step: usize| t_start + (first + step) as f64 * opts.dt;
    let n_in = (1..=n_steps - first)
        .filter(|&s| in_window(opts.peak_window, time(s)))
        .count();
    let n_resp = basis.responses.len();
    if let Some(series) = &opts.baselines.series {
        if series.len() != n_resp || series.iter().any(|s| s.len() != n_in) {
            bail!(
                "rail run: the baseline series must give {n_resp} responses of {n_in} values (one per step of the peak window): run the baseline with the same dt, t_start, t_end and peak_window"
            );
        }
    }
    if opts
        .baselines
        .offset
        .as_ref()
        .is_some_and(|o| o.len() != n_resp)
    {
        bail!("rail run: the baseline offsets must give {n_resp} responses");
    }
    let p_ref = runs.iter().map(|r| r.static_wheel).fold(0.0, f64::max);
    for r in runs.iter_mut() {
        let on_steps = ((x1 - x0 - r.dx[3]) / r.v / opts.dt).ceil() as usize + 2;
        r.acc_z.reserve(on_steps);
        r.acc_y.reserve(on_steps);
        if opts.record_histories {
            let h = &mut r.history;
            h.wheel_loads = (0..8).map(|_| Vec::with_capacity(n_steps)).collect();
            h.wheelset_lateral = (0..4).map(|_| Vec::with_capacity(n_steps)).collect();
            for v in [
                &mut h.body_acc_vertical,
                &mut h.body_acc_lateral,
                &mut h.x_front,
            ] {
                v.reserve(n_steps);
            }
            h.on_deck.reserve(n_steps);
            if opts.car_load_histories {
                h.body_loads.iter_mut().for_each(|v| v.reserve(n_steps));
            }
        }
    }
    // deck state and scratch
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut q1, mut qd1, mut qdd1) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut y = vec![0.0; modal.n_lags() * n];
    if let Some(r) = &opts.resume {
        if r.q.len() != n || r.qd.len() != n || r.qdd.len() != n || r.y.len() != y.len() {
            bail!(
                "rail run: the resumed state has {}, {}, {} modal values and {} lag values, the run has {n} modes and {} lag values: resume a run of the same basis and extras",
                r.q.len(),
                r.qd.len(),
                r.qdd.len(),
                r.y.len(),
                y.len()
            );
        }
        q.copy_from_slice(&r.q);
        qd.copy_from_slice(&r.qd);
        qdd.copy_from_slice(&r.qdd);
        y.copy_from_slice(&r.y);
    }
    let (mut mpart, mut cpart) = (vec![0.0; n], vec![0.0; n]);
    let (mut hist, mut work) = (vec![0.0; n], vec![0.0; n]);
    let mut f_ext = vec![0.0; n];
    let mut f = vec![0.0; n];
    let mut f_static = vec![0.0; n];
    let inv_k: Vec<f64> = (0..n)
        .map(|i| 1.0 / (basis.omega[i].powi(2) + nb.a0 + nb.a1 * modal.damp[i]))
        .collect();
    let full = match modal.effective() {
        Some(k) => Some(factor(&k, "the modal effective matrix")?),
        None => None,
    };
    // relaxation on the flat wheel forces (P then Q per wheel, 16 per car)
    let nf = 16 * runs.len();
    let (mut fk, mut fnew, mut r_old, mut r_new) =
        (vec![0.0; nf], vec![0.0; nf], vec![0.0; nf], vec![0.0; nf]);
    let mut peaks = vec![Peaks::default(); n_resp];
    let mut peaks_sub = vec![Peaks::default(); n_resp * opts.baselines.series.is_some() as usize];
    let mut peaks_tot = vec![Peaks::default(); n_resp * opts.baselines.offset.is_some() as usize];
    let mut k_in = 0;
    let mut hist_out = opts.record_histories.then(|| RailHistories {
        t: Vec::with_capacity(n_steps),
        responses: (0..basis.responses.len())
            .map(|_| Vec::with_capacity(n_steps))
            .collect(),
        static_responses: (0..basis.responses.len())
            .map(|_| Vec::with_capacity(n_steps))
            .collect(),
        q: Vec::with_capacity(n_steps * n),
        cars: Vec::new(),
    });
    let mut status = Status::Ok;
    let (mut iter_sum, mut iter_max, mut steps) = (0usize, 0usize, 0usize);
    let flat = |runs: &[CarRun], out: &mut [f64]| {
        for (c, r) in runs.iter().enumerate() {
            for w in 0..4 {
                for s in 0..2 {
                    out[16 * c + 4 * w + s] = r.forces[w].vertical[s];
                    out[16 * c + 4 * w + 2 + s] = r.forces[w].lateral[s];
                }
            }
        }
    };
    let unflat = |runs: &mut [CarRun], from: &[f64]| {
        for (c, r) in runs.iter_mut().enumerate() {
            for w in 0..4 {
                for s in 0..2 {
                    r.forces[w].vertical[s] = from[16 * c + 4 * w + s];
                    r.forces[w].lateral[s] = from[16 * c + 4 * w + 2 + s];
                }
            }
        }
    };
    'time: for step in 1..=n_steps - first {
        let t0 = time(step - 1);
        let t1 = time(step);
        // cars starting now: at rest in equilibrium on the track at t0 under the loads at t0
        for (c, r) in runs.iter_mut().enumerate() {
            if !r.active && t0 >= r.t_on - 1e-9 * opts.dt {
                r.active = true;
                let xf = r.x_front(t0, x0);
                r.locate(basis, track, xf);
                r.rails_from(n, &q, &qd, &qdd);
                r.take_loads(loads, c, t0, xf);
                let car = &event.cars[r.model];
                r.rest_on_rails(car);
            }
        }
        // deck history
        for i in 0..n {
            (mpart[i], cpart[i]) = nb.history(q[i], qd[i], qdd[i]);
        }
        f_ext.iter_mut().for_each(|v| *v = 0.0);
        loads.modal(t1, &q, &qd, &mut f_ext);
        modal.add_explicit_load((&q, &qd, &qdd), &y, &mut work, &mut f_ext);
        if let (Some(_), Some(m)) = (&full, &modal.implicit) {
            hist.iter_mut().for_each(|v| *v = 0.0);
            mul_add(&m.mass, &mpart, &mut hist);
            mul_add(&m.damping, &cpart, &mut hist);
            modal.add_lag_history(&y, &qd, &cpart, &mut work, &mut hist);
        }
        for (c, r) in runs.iter_mut().enumerate().filter(|(_, r)| r.active) {
            let xf = r.x_front(t1, x0);
            r.locate(basis, track, xf);
            r.take_loads(loads, c, t1, xf);
            r.history(&nb);
            r.q1.copy_from_slice(&r.q);
        }
        // predictor: the forces of the step before, at the new positions
        flat(&runs, &mut fk);
        let mut omega = 1.0;
        let mut converged = false;
        let mut residual = f64::INFINITY;
        let mut it = 0;
        while it < opts.max_iterations {
            it += 1;
            unflat(&mut runs, &fk);
            f.copy_from_slice(&f_ext);
            for r in runs.iter().filter(|r| r.active) {
                r.load_deck(n, &mut f);
            }
            match &full {
                None => {
                    for i in 0..n {
                        q1[i] = (f[i] + mpart[i] + modal.damp[i] * cpart[i]) * inv_k[i];
                    }
                }
                Some(lu) => {
                    for i in 0..n {
                        q1[i] = f[i] + hist[i];
                    }
                    lu.solve_in_place(&mut q1, &mut work);
                }
            }
            for i in 0..n {
                (qd1[i], qdd1[i]) = nb.update(q[i], qd[i], qdd[i], q1[i]);
            }
            for r in runs.iter_mut().filter(|r| r.active) {
                r.rails_from(n, &q1, &qd1, &qdd1);
                r.solve(&event.cars[r.model], &nb);
            }
            flat(&runs, &mut fnew);
            residual = 0.0;
            for j in 0..nf {
                r_new[j] = fnew[j] - fk[j];
                residual = residual.max(r_new[j].abs());
            }
            residual /= p_ref;
            if residual <= opts.tolerance {
                converged = true;
                break;
            }
            if it > 1 {
                let (mut num, mut den) = (0.0, 0.0);
                for j in 0..nf {
                    let d = r_new[j] - r_old[j];
                    num += r_old[j] * d;
                    den += d * d;
                }
                if den > 0.0 {
                    omega = (-omega * num / den).clamp(-2.0, 2.0);
                }
            }
            for j in 0..nf {
                fk[j] += omega * r_new[j];
            }
            r_old.copy_from_slice(&r_new);
        }
        if !converged {
            status = Status::NotConverged { t: t1, residual };
            break 'time;
        }
        // the converged forces are those of the last solve (fnew), consistent with the states
        if !q1.iter().chain(&qd1).all(|v| v.is_finite()) {
            status = Status::Diverged { t: t1 };
            break 'time;
        }
        modal.advance_lags(&mut y, &qd, &qd1, &mut work);
        q.copy_from_slice(&q1);
        qd.copy_from_slice(&qd1);
        qdd.copy_from_slice(&qdd1);
        iter_sum += it;
        iter_max = iter_max.max(it);
        steps += 1;
        // static deck response under the static wheel loads at the same positions
        f_static.iter_mut().for_each(|v| *v = 0.0);
        for r in runs.iter_mut() {
            if r.active {
                r.q.copy_from_slice(&r.q1);
                r.qd.copy_from_slice(&r.qd1);
                r.qdd.copy_from_slice(&r.qdd1);
                for w in 0..4 {
                    if r.on[w] {
                        let s = &r.shapes[w * 5 * n..(w + 1) * 5 * n];
                        for side in 0..2 {
                            let phi = &s[2 * side * n..(2 * side + 1) * n];
                            for i in 0..n {
                                f_static[i] -= r.static_wheel * phi[i];
                            }
                        }
                    }
                }
            }
            let on_deck = r.active && r.on.iter().any(|&o| o);
            let (az, ay) = (r.qdd[BODY + Z], r.qdd[BODY + Y]);
            if on_deck {
                let s = SafetyIndices::new(&r.forces, r.static_wheel).maxima();
                for k in 0..4 {
                    r.maxima[k] = r.maxima[k].max(s[k]);
                }
                r.acc_peak[0] = r.acc_peak[0].max(az.abs());
                r.acc_peak[1] = r.acc_peak[1].max(ay.abs());
                if r.acc_z.len() < r.acc_z.capacity() {
                    r.acc_z.push(az);
                    r.acc_y.push(ay);
                }
            }
            if opts.record_histories {
                let x_front = r.x_front(t1, x0);
                let h = &mut r.history;
                for w in 0..4 {
                    for side in 0..2 {
                        h.wheel_loads[2 * w + side].push(if r.active {
                            r.forces[w].vertical[side]
                        } else {
                            0.0
                        });
                    }
                    h.wheelset_lateral[w].push(if r.active {
                        r.forces[w].lateral[0] + r.forces[w].lateral[1]
                    } else {
                        0.0
                    });
                }
                h.body_acc_vertical.push(if r.active { az } else { 0.0 });
                h.body_acc_lateral.push(if r.active { ay } else { 0.0 });
                h.x_front.push(x_front);
                h.on_deck.push(on_deck);
                if opts.car_load_histories {
                    for (v, d) in h.body_loads.iter_mut().zip([Y, Z, ROLL]) {
                        v.push(if r.active { r.ext[BODY + d] } else { 0.0 });
                    }
                }
            }
        }
        for (j, resp) in basis.responses.iter().enumerate() {
            let dynamic: f64 = resp.values.iter().zip(&q).map(|(a, b)| a * b).sum();
            let stat: f64 = (0..n)
                .map(|i| resp.values[i] * f_static[i] / basis.omega[i].powi(2))
                .sum();
            if in_window(opts.peak_window, t1) {
                peaks[j].record(t1, stat, dynamic);
                if let Some(series) = &opts.baselines.series {
                    peaks_sub[j].record(t1, stat, dynamic - series[j][k_in]);
                }
                if let Some(offset) = &opts.baselines.offset {
                    peaks_tot[j].record(t1, stat, dynamic - offset[j]);
                }
            }
            if let Some(h) = hist_out.as_mut() {
                h.responses[j].push(dynamic);
                h.static_responses[j].push(stat);
            }
        }
        if in_window(opts.peak_window, t1) {
            k_in += 1;
        }
        if let Some(h) = hist_out.as_mut() {
            h.t.push(t1);
            h.q.extend_from_slice(&q);
        }
    }
    let cars: Vec<CarSummary> = runs
        .iter()
        .map(|r| summary(r, &event.cars[r.model], opts.dt))
        .collect();
    if let Some(h) = hist_out.as_mut() {
        h.cars = runs.into_iter().map(|r| r.history).collect();
    }
    Ok(RailResult {
        status,
        steps,
        mean_iterations: if steps > 0 {
            iter_sum as f64 / steps as f64
        } else {
            0.0
        },
        max_iterations: iter_max,
        peaks,
        peaks_sub,
        peaks_tot,
        cars,
        histories: hist_out,
    })
}

/// The summary of one car, with the limits it exceeds (docs/rail.md §Indices and limits):
/// Q/P 0.8 (EN 14363, TB 10621), ΔP/P̄ 0.6 (TB 10621), H 0.85(10 kN + P₀/3) (GB 5599-1985),
/// D 0.8 (GB 5599-1985), body accelerations 1.3 / 1.0 m/s² (TB 10621), Sperling 3.0
/// (GB 5599-1985, "acceptable").
fn summary(r: &CarRun, car: &RailCar, dt: f64) -> CarSummary {
    let wz = sperling_index(RideDirection::Vertical, &r.acc_z, dt);
    let wy = sperling_index(RideDirection::Lateral, &r.acc_y, dt);
    let h_lim = limits::wheelset_lateral(0.85, car.contact.axle_load);
    let mut flags = Vec::new();
    for (name, v, lim, code) in [
        (
            "Q/P",
            r.maxima[0],
            limits::DERAILMENT_EN14363,
            "EN 14363 / TB 10621",
        ),
        (
            "ΔP/P̄",
            r.maxima[1],
            limits::LOAD_REDUCTION_TB10621,
            "TB 10621",
        ),
        (
            "H (N)",
            r.maxima[2],
            h_lim,
            "GB 5599-1985, 0.85(10 kN + P₀/3)",
        ),
        ("D", r.maxima[3], limits::OVERTURNING_GB5599, "GB 5599-1985"),
        (
            "vertical body acceleration (m/s²)",
            r.acc_peak[0],
            limits::BODY_VERTICAL_ACC_TB10621,
            "TB 10621",
        ),
        (
            "lateral body acceleration (m/s²)",
            r.acc_peak[1],
            limits::BODY_LATERAL_ACC_TB10621,
            "TB 10621",
        ),
        (
            "Sperling W_z",
            wz,
            limits::SPERLING_GB5599[2],
            "GB 5599-1985",
        ),
        (
            "Sperling W_y",
            wy,
            limits::SPERLING_GB5599[2],
            "GB 5599-1985",
        ),
    ] {
        if !(v <= lim) {
            flags.push(format!("{name} = {v:.4} exceeds {lim:.4} ({code})"));
        }
    }
    CarSummary {
        derailment: r.maxima[0],
        load_reduction: r.maxima[1],
        wheelset_lateral: r.maxima[2],
        overturning: r.maxima[3],
        body_acc_vertical: r.acc_peak[0],
        body_acc_lateral: r.acc_peak[1],
        sperling_vertical: wz,
        sperling_lateral: wy,
        steps_on_deck: r.acc_z.len(),
        flags,
    }
}

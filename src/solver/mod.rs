//! The coupled vehicle–bridge time integration.
//!
//! Bridge: modal equations with mass-normalised modes and optional extra terms ([`ModalExtras`]):
//! (I + m) q̈ + (diag(2ζω) + c) q̇ + (diag(ω²) + k) q = Q_ext + Q_contact + Σ_l y_l,
//! ẏ_l = −λ_l y_l + E_l q̇. Vehicles: M ü + C u̇ + K u = f_road + f_ext about static equilibrium.
//! Contact ([`contact`]): each tyre is a spring–dashpot to the deck surface z = Σφ_n(X, Y) q_n +
//! r(X, Y) (r the roughness), with ż = φ·q̇ + Ẋ(φ'·q + r'); a moving mass adds m z̈, a moving force
//! is its static load alone; 3-D trucks add lateral tyre springs to the deck's lateral motion
//! v = Σψ_n q_n. The force P on the deck (downward) enters the modal loads as −P·φ_n.
//!
//! Layout: a [`State`] (bridge, vehicles, contact forces, lag states) is advanced by a
//! [`Stepper`] — [`PartitionedStepper`] iterates the contact forces within each step (Aitken
//! relaxation); [`MonolithicStepper`] solves the fully coupled time-varying system and serves to
//! verify it. Both use Newmark average acceleration with every equation satisfied at the end of
//! the step, the same contact law, the same modal equations ([`modes`]) and the same extras. The
//! time loop ([`stepper::drive`]) is a short driver that feeds the [`record::Recorder`].

pub mod contact;
pub mod diagonal;
pub mod kernels;
pub mod kinematics;
pub mod modes;
pub mod monolithic;
pub mod newmark;
pub mod partitioned;
pub mod rail;
pub mod record;
pub mod state;
pub mod steering;
pub mod stepper;

use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};

use crate::bridge::ModalBasis;
use crate::field::RoadProfile;
use crate::linalg::DMat;
use crate::response::{Histories, Peaks};
use crate::vehicle::lateral::{Bicycle, Driver, Stability};
use crate::vehicle::VehicleModel;

pub use crate::shared::Direction;
pub use contact::{ContactLaw, TyreLateral};
pub use monolithic::MonolithicStepper;
pub use partitioned::{Isa, PartitionedStepper, Space};
pub use state::State;
pub use stepper::{StepOutcome, Stepper};

/// A vehicle's run across the deck.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    /// Index into `Event::models`.
    pub model: usize,
    /// Lateral position of the vehicle centreline (m).
    pub lane_y: f64,
    pub direction: Direction,
    /// Speed (m/s).
    pub speed: f64,
    /// Time the front axle passes the deck end where the vehicle enters (s).
    pub entry_time: f64,
}

/// One event: vehicle models (each factored once) and their placements. An event without
/// placements is a bridge-only run (see [`simulate_bridge_only`]).
#[derive(Debug, Clone, Default)]
pub struct Event {
    pub models: Vec<VehicleModel>,
    pub placements: Vec<Placement>,
}

/// Coupling scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Coupling {
    #[default]
    Partitioned,
    Monolithic,
}

/// Response baselines subtracted from the dynamic response before extra peaks are taken (the
/// wind-on impact factors): R − series (e.g. the wind-only response on the same grid) into
/// `SimResult::peaks_sub`, R − offset (e.g. the mean static wind response) into
/// `SimResult::peaks_tot`. Peaks in the sense of the static extreme, as the raw ones.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Baselines {
    /// Per response shape (basis order): one value per step inside the peak window, as
    /// `SimResult::responses` of a run on the same grid returns them.
    pub series: Option<Vec<Vec<f64>>>,
    /// Per response shape: a constant.
    pub offset: Option<Vec<f64>>,
}

/// Options of a simulation.
#[derive(Debug, Clone)]
pub struct SolverOptions {
    /// Time step (s).
    pub dt: f64,
    /// Free vibration after the last vehicle leaves the deck (s), when `t_end` is not given.
    pub free_vibration: f64,
    /// Distance before the deck at which vehicles start, in equilibrium (m).
    pub approach: f64,
    /// Height of the running surface above the deck axis of the modal model (m, `[bridge]
    /// deck_surface_height_m`): the lateral deck motion under a contact is v − z·θ there, so the
    /// deck's torsion moves the tyres sideways. 0: the spine's own lateral motion, as before.
    pub deck_surface_height: f64,
    /// Contact-force tolerance of the coupling iteration, relative to the largest static contact load.
    pub tolerance: f64,
    pub max_iterations: usize,
    pub coupling: Coupling,
    /// Record full time histories (single events); campaigns keep only peaks.
    pub record_histories: bool,
    /// Take peaks only within [t0, t1] (s); None: over the whole run.
    pub peak_window: Option<(f64, f64)>,
    /// Start of the run (s); None: the earliest vehicle start, or 0 if that is later. It must not
    /// be later than any vehicle's start (the start of its approach).
    pub t_start: Option<f64>,
    /// End of the run (s); None: the last vehicle's exit plus `free_vibration`. The grid is
    /// t_start + i·dt, i = 1 … ⌈(t_end − t_start)/dt⌉, the same for every run with the same span.
    pub t_end: Option<f64>,
    /// Initial bridge state (q₀, q̇₀) at t_start; q̈₀ then follows from the equations at t_start
    /// with the loads at t_start (consistent acceleration), and the lag states start at 0.
    /// None: the bridge at rest (q₀ = q̇₀ = q̈₀ = 0) and no load evaluated at t_start.
    pub initial: Option<(Vec<f64>, Vec<f64>)>,
    /// Return the dynamic response series of every response shape over the peak window
    /// (`SimResult::responses`), e.g. to serve as the baseline of another run.
    pub record_responses: bool,
    pub baselines: Baselines,
    /// Continue from a state of a run on the same grid (same `dt` and `t_start`) instead of
    /// starting at `t_start`: the hand-over of the wind-only run to the coupled run. Its time
    /// must be a grid time t_start + k·Δt (as that run's steps set it) and the run takes steps
    /// k + 1, …; the bridge part (q, q̇, q̈ and the lag states y) is taken exactly, so the run
    /// continues bit for bit as the run it came from would have; every vehicle must start after
    /// it (they start at rest in equilibrium, as in a run from `t_start`). Excludes `initial`.
    pub resume: Option<State>,
    /// Stop after grid step k (t_start + k·Δt) instead of at `t_end`: the first piece of a run
    /// that is handed over (`resume`). None: run to `t_end`.
    pub stop_after_step: Option<usize>,
    /// Vertical tyre law: bilateral springs (default) or unilateral tyres that lift off.
    pub contact: ContactLaw,
    /// Track each vehicle's safety and comfort (`SimResult::vehicles`, the vehicle histories);
    /// off (default), `vehicles` is empty and the recorder skips that work.
    pub vehicle_outputs: bool,
    /// Lateral tyre law of the 3-D truck: lateral springs (default) or the slip-angle law with
    /// free lateral motion (docs/vehicles.md).
    pub tyre_lateral: TyreLateral,
    /// Seed 000's driver on the front axle of every vehicle with slip tyres (needs
    /// `tyre_lateral = Slip`; delay ≥ `dt`); None: no steering.
    pub driver: Option<Driver>,
    /// Run even when a vehicle's closed loop with the driver is unstable (otherwise an error).
    pub allow_unstable_driver: bool,
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self {
            dt: 0.005,
            free_vibration: 1.0,
            approach: 0.0,
            deck_surface_height: 0.0,
            tolerance: 1e-9,
            max_iterations: 100,
            coupling: Coupling::Partitioned,
            record_histories: false,
            peak_window: None,
            t_start: None,
            t_end: None,
            initial: None,
            record_responses: false,
            baselines: Baselines::default(),
            resume: None,
            stop_after_step: None,
            contact: ContactLaw::Bilateral,
            vehicle_outputs: false,
            tyre_lateral: TyreLateral::Spring,
            driver: None,
            allow_unstable_driver: false,
        }
    }
}

/// Extra modal terms (aeroelastic): (I + m) q̈ + (diag(2ζω) + c) q̇ + (diag(ω²) + k) q
///   = Q_ext + Q_contact + Σ_l y_l,   ẏ_l = −decay_l · y_l + input_l · q̇
///
/// All matrices are N×N on the modal coordinates and may be non-symmetric. Implicit (default):
/// Newmark (β = ¼, γ = ½) on q and the trapezoidal rule on y,
/// y₁ = c1·y₀ + c2·E(q̇₁ + q̇₀), c1 = (1 − λΔt/2)/(1 + λΔt/2), c2 = (Δt/2)/(1 + λΔt/2), fold into
/// one constant effective matrix factored once per run; the scheme is the trapezoidal rule on the
/// first-order system, so it keeps the continuous stability boundary exactly.
#[derive(Debug, Clone, Default)]
pub struct ModalExtras {
    /// Added mass (N×N).
    pub m: Option<DMat>,
    /// Added damping (N×N).
    pub c: Option<DMat>,
    /// Added stiffness (N×N).
    pub k: Option<DMat>,
    pub lags: Vec<ModalLag>,
    /// false (default): all terms implicit in the Newmark effective matrix (trapezoidal rule
    /// on y_l). true: seed 004's scheme — m, c, k and the lag forces evaluated from the state
    /// at the start of the step and applied as a load, Q = −m q̈₀ − c q̇₀ − k q₀ + Σ y_l,₀ (for
    /// comparison only); y is then advanced after the step by the same trapezoidal rule.
    pub explicit: bool,
}

impl ModalExtras {
    /// True when no extra term is present (the diagonal fast path).
    pub fn is_empty(&self) -> bool {
        self.m.is_none() && self.c.is_none() && self.k.is_none() && self.lags.is_empty()
    }
}

/// One lag state vector y (N): ẏ = −decay · y + input · q̇, its force y on the modal equations.
#[derive(Debug, Clone)]
pub struct ModalLag {
    /// Decay rate λ (1/s), > 0.
    pub decay: f64,
    /// E (N×N).
    pub input: DMat,
}

/// External loads: modal forces on the bridge and forces on vehicle DOFs (wind, for instance).
pub trait ExternalLoads {
    /// Adds the modal forces of the step ending at t to `q_force`; (q, q̇) is the bridge state at
    /// the start of that step (at t itself when called for the initial state).
    fn modal(&mut self, t: f64, q: &[f64], qd: &[f64], q_force: &mut [f64]);
    /// Adds forces on vehicle `instance`'s DOFs at time t, its front axle at X.
    fn vehicle(&mut self, t: f64, instance: usize, x_front: f64, force: &mut [f64]);
    /// The side the wind comes from for vehicle `instance`, in vehicle axes (+1 its left, −1
    /// its right), when these loads put wind on it: the windward wheels of the overturning flag.
    fn windward(&self, _instance: usize) -> Option<f64> {
        None
    }
}

/// No external loads.
pub struct NoLoads;

impl ExternalLoads for NoLoads {
    fn modal(&mut self, _: f64, _: &[f64], _: &[f64], _: &mut [f64]) {}
    fn vehicle(&mut self, _: f64, _: usize, _: f64, _: &mut [f64]) {}
}

/// How a simulation ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    Ok,
    /// The coupling iteration did not reach the tolerance at time t (s).
    NotConverged {
        t: f64,
        residual: f64,
    },
    /// A state became non-finite at time t (s).
    Diverged {
        t: f64,
    },
}

impl Status {
    pub fn label(&self) -> String {
        match self {
            Status::Ok => "ok".into(),
            Status::NotConverged { t, residual } => {
                format!("coupling not converged at t = {t:.4} s (residual {residual:.2e})")
            }
            Status::Diverged { t } => format!("diverged at t = {t:.4} s"),
        }
    }
}

/// Result of one simulation.
#[derive(Debug, Clone)]
pub struct SimResult {
    pub status: Status,
    /// Peaks per response shape of the basis, in its order.
    pub peaks: Vec<Peaks>,
    /// Peaks of R − baseline series per response shape; empty without `Baselines::series`.
    pub peaks_sub: Vec<Peaks>,
    /// Peaks of R − offset per response shape; empty without `Baselines::offset`.
    pub peaks_tot: Vec<Peaks>,
    /// Dynamic response per response shape at each step inside the peak window; empty unless
    /// `record_responses`.
    pub responses: Vec<Vec<f64>>,
    /// Largest |ü| of each placement's body vertical DOF (m/s²); 0 for models without one.
    pub max_vehicle_acceleration: Vec<f64>,
    pub histories: Option<Histories>,
    pub steps: usize,
    /// Mean and maximum coupling iterations per step.
    pub mean_iterations: f64,
    pub max_iterations: usize,
    /// Smallest contact force seen (N): negative means a wheel would have lifted off.
    pub min_contact_force: f64,
    /// Floating-point operations of the coupled steps by the flop model of
    /// docs/performance.md (partitioned coupling; 0 for the monolithic check).
    pub flops: f64,
    /// Safety and comfort of each placement (docs/vehicles.md), in placement order; empty
    /// unless `SolverOptions::vehicle_outputs`.
    pub vehicles: Vec<record::VehicleOutcome>,
}

/// Working memory kept between runs: a worker running many samples reuses the allocations of
/// the state and of the partitioned iteration (each run takes them, resizes and zeroes them).
#[derive(Debug, Default)]
pub struct Scratch {
    state: State,
    work: partitioned::Work,
}

impl Scratch {
    /// The final state of the last run (the state to hand over with `SolverOptions::resume`).
    pub fn state(&self) -> &State {
        &self.state
    }
}

/// Runs one event with the chosen coupling.
pub fn simulate(
    basis: &ModalBasis,
    extras: &ModalExtras,
    event: &Event,
    road: &RoadProfile,
    opts: &SolverOptions,
    loads: &mut dyn ExternalLoads,
) -> Result<SimResult> {
    simulate_in(
        &mut Scratch::default(),
        basis,
        extras,
        event,
        road,
        opts,
        loads,
    )
}

/// The bridge alone under `loads` (a wind-only run): exactly [`simulate`] with an event without
/// vehicles on a smooth road, so with the same `t_start`, `t_end`, `dt` and `initial` it runs on
/// the grid of the coupled run and its responses subtract from it step by step.
pub fn simulate_bridge_only(
    basis: &ModalBasis,
    extras: &ModalExtras,
    opts: &SolverOptions,
    loads: &mut dyn ExternalLoads,
) -> Result<SimResult> {
    simulate(
        basis,
        extras,
        &Event::default(),
        &RoadProfile::smooth(),
        opts,
        loads,
    )
}

/// As [`simulate`], reusing the working vectors in `scratch` (one per worker thread).
pub fn simulate_in(
    scratch: &mut Scratch,
    basis: &ModalBasis,
    extras: &ModalExtras,
    event: &Event,
    road: &RoadProfile,
    opts: &SolverOptions,
    loads: &mut dyn ExternalLoads,
) -> Result<SimResult> {
    check(basis, extras, event, opts)?;
    let state = std::mem::take(&mut scratch.state);
    match opts.coupling {
        Coupling::Partitioned => {
            let work = std::mem::take(&mut scratch.work);
            let mut s = PartitionedStepper::with_work(basis, extras, event, road, opts, work)?;
            let (r, state) = stepper::drive(&mut s, state, opts, loads);
            scratch.state = state;
            scratch.work = s.into_work();
            r
        }
        Coupling::Monolithic => {
            let mut s = MonolithicStepper::new(basis, extras, event, road, opts)?;
            let (r, state) = stepper::drive(&mut s, state, opts, loads);
            scratch.state = state;
            r
        }
    }
}

fn check(
    basis: &ModalBasis,
    extras: &ModalExtras,
    event: &Event,
    opts: &SolverOptions,
) -> Result<()> {
    if !(opts.dt > 0.0 && opts.dt.is_finite()) {
        bail!("time step must be positive, got {}", opts.dt);
    }
    if opts.free_vibration < 0.0 || opts.approach < 0.0 {
        bail!("free_vibration and approach must be ≥ 0");
    }
    let n = basis.n_modes();
    if n == 0 {
        bail!("the modal basis has no modes");
    }
    for (i, p) in event.placements.iter().enumerate() {
        if p.model >= event.models.len() {
            bail!(
                "vehicle {i} refers to model {} of {}",
                p.model,
                event.models.len()
            );
        }
        if !(p.speed > 0.0 && p.speed.is_finite()) {
            bail!("vehicle {i}: speed must be positive (m/s), got {}", p.speed);
        }
        if let Some(t0) = opts.t_start {
            let t_on = p.entry_time - opts.approach / p.speed;
            if t_on < t0 {
                bail!("vehicle {i} starts at t = {t_on} s, before the run's t_start = {t0} s: start the run earlier");
            }
        }
    }
    for (name, t) in [("t_start", opts.t_start), ("t_end", opts.t_end)] {
        if t.is_some_and(|t| !t.is_finite()) {
            bail!("solver option {name} must be finite");
        }
    }
    if let (Some(a), Some(b)) = (opts.t_start, opts.t_end) {
        if b <= a {
            bail!("solver option t_end = {b} s must be later than t_start = {a} s");
        }
    }
    let square = |name: &str, m: &DMat| -> Result<()> {
        if m.n_rows != n || m.n_cols != n {
            bail!(
                "{name} is {}×{}, the basis has {n} modes (expected {n}×{n})",
                m.n_rows,
                m.n_cols
            );
        }
        if !m.data.iter().all(|v| v.is_finite()) {
            bail!("{name} has non-finite entries");
        }
        Ok(())
    };
    for (name, m) in [
        ("ModalExtras.m", &extras.m),
        ("ModalExtras.c", &extras.c),
        ("ModalExtras.k", &extras.k),
    ] {
        if let Some(m) = m {
            square(name, m)?;
        }
    }
    for (l, lag) in extras.lags.iter().enumerate() {
        if !(lag.decay > 0.0 && lag.decay.is_finite()) {
            bail!(
                "ModalExtras.lags[{l}].decay must be positive (1/s), got {}",
                lag.decay
            );
        }
        square(&format!("ModalExtras.lags[{l}].input"), &lag.input)?;
    }
    if let Some((q, qd)) = &opts.initial {
        if q.len() != n || qd.len() != n {
            bail!(
                "initial state has {} displacements and {} velocities, the basis has {n} modes",
                q.len(),
                qd.len()
            );
        }
        if !q.iter().chain(qd).all(|v| v.is_finite()) {
            bail!("initial state has non-finite values");
        }
    }
    if let Some(r) = &opts.resume {
        if opts.initial.is_some() {
            bail!("solver options `initial` and `resume` exclude each other: a resumed run continues from the resumed state");
        }
        let ny = extras.lags.len() * n;
        if r.q.len() != n || r.qd.len() != n || r.qdd.len() != n || r.y.len() != ny {
            bail!(
                "the resumed state has {}, {}, {} modal values and {} lag values, the run has {n} modes and {ny} lag values: resume a run of the same basis and extras",
                r.q.len(),
                r.qd.len(),
                r.qdd.len(),
                r.y.len()
            );
        }
        let all = [&r.q, &r.qd, &r.qdd, &r.y];
        if !(r.t.is_finite() && all.iter().all(|v| v.iter().all(|x| x.is_finite()))) {
            bail!("the resumed state has non-finite values");
        }
        for (i, p) in event.placements.iter().enumerate() {
            let t_on = p.entry_time - opts.approach / p.speed;
            if t_on <= r.t {
                bail!("vehicle {i} starts at t = {t_on} s, not after the resumed state's t = {} s: hand over earlier", r.t);
            }
        }
    }
    check_driver(event, opts)?;
    let n_resp = basis.responses.len();
    if let Some(s) = &opts.baselines.series {
        if s.len() != n_resp {
            bail!(
                "baseline series given for {} responses, the basis has {n_resp}",
                s.len()
            );
        }
    }
    if let Some(o) = &opts.baselines.offset {
        if o.len() != n_resp {
            bail!(
                "baseline offsets given for {} responses, the basis has {n_resp}",
                o.len()
            );
        }
    }
    Ok(())
}

/// A placement's closed loop with the driver: its equivalent bicycle's roots and the whole
/// vehicle's on a rigid road near them ([`steering::vehicle_roots`]; the bicycle's when none
/// converges). The vehicle's decide.
#[derive(Debug, Clone, PartialEq)]
pub struct DriverLoop {
    pub bicycle: Stability,
    pub vehicle: Stability,
}

impl DriverLoop {
    pub fn stable(&self) -> bool {
        self.vehicle.stable()
    }
}

/// The closed loop of each placement with the driver ([`Bicycle::of_model`] and the placement's
/// slip model at its speed), in placement order: None for a placement without slip tyres, and
/// for every placement without a driver or the slip law.
pub fn driver_stability(event: &Event, opts: &SolverOptions) -> Result<Vec<Option<DriverLoop>>> {
    event
        .placements
        .iter()
        .map(|p| {
            let (Some(driver), TyreLateral::Slip) = (opts.driver, opts.tyre_lateral) else {
                return Ok(None);
            };
            let model = &event.models[p.model];
            let Some(bike) = Bicycle::of_model(model, p.speed) else {
                return Ok(None);
            };
            let bicycle = bike.stability(&driver)?;
            let slip = steering::slip_model(model, p.speed);
            let roots = steering::vehicle_roots(&slip, &driver)?;
            let vehicle = match roots.first() {
                Some(r) => Stability {
                    max_real: r.re,
                    roots,
                },
                None => bicycle.clone(),
            };
            Ok(Some(DriverLoop { bicycle, vehicle }))
        })
        .collect()
}

/// The driver's inputs, and the stability of every placement's closed loop unless
/// `allow_unstable_driver`.
fn check_driver(event: &Event, opts: &SolverOptions) -> Result<()> {
    let Some(d) = opts.driver else {
        return Ok(());
    };
    if opts.tyre_lateral != TyreLateral::Slip {
        bail!("[driver] steers slip-angle tyres: set [solver] tyre_lateral = \"slip\" or remove [driver]");
    }
    for (key, v) in [("lambda1", d.lambda1), ("lambda2", d.lambda2)] {
        if !(v >= 0.0 && v.is_finite()) {
            bail!("[driver] {key} = {v} must be a finite gain ≥ 0 (lambda1 in rad/m, lambda2 in rad·s/m)");
        }
    }
    if !(d.delay.is_finite() && d.delay >= opts.dt * (1.0 - 1e-9)) {
        bail!(
            "[driver] delay_s = {} s must be finite and at least the time step solver.dt = {} s",
            d.delay,
            opts.dt
        );
    }
    if opts.allow_unstable_driver {
        return Ok(());
    }
    for (i, st) in driver_stability(event, opts)?.into_iter().enumerate() {
        if let Some(st) = st.filter(|s| !s.stable()) {
            let r = st.vehicle.roots[0];
            bail!(
                "vehicle {i}: the driver's closed loop is unstable (rightmost root {:.4} ± {:.4}i 1/s; equivalent bicycle {:.4} 1/s) with [driver] lambda1 = {}, lambda2 = {}, delay_s = {}: shorten delay_s or change the gains, or set [driver] allow_unstable = true to run it anyway",
                r.re,
                r.im.abs(),
                st.bicycle.max_real,
                d.lambda1,
                d.lambda2,
                d.delay
            );
        }
    }
    Ok(())
}

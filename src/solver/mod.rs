//! The coupled vehicle–bridge time integration.
//!
//! Bridge: modal equations q̈ + (2ζω + C_extra) q̇ + (ω² + K_extra) q = Q_contact + Q_ext, with
//! mass-normalised modes. Vehicles: M ü + C u̇ + K u = f_road + f_ext about static equilibrium.
//! Contact: each tyre is a spring–dashpot to the deck surface z = Σφ_n(X, Y) q_n + r(X, Y) (r the
//! roughness), with ż = φ·q̇ + Ẋ(φ'·q + r'). The contact force on the deck (downward) is
//! P = W + k(z − u_w) + c(ż − u̇_w) for a spring contact, W + m z̈ for a moving mass and W for a
//! moving force; it enters the modal loads as −P·φ_n. 3-D trucks add lateral tyre springs to the
//! deck's lateral motion v = Σψ_n q_n (deck lateral velocity without the convective term).
//! Both integrators use Newmark average acceleration with every equation satisfied at the end
//! of the step: [`partitioned`] iterates the contact forces to a tolerance (Aitken relaxation);
//! [`monolithic`] solves the fully coupled time-varying system and serves to verify it.

pub mod kinematics;
pub mod monolithic;
pub mod newmark;
pub mod partitioned;
pub mod record;

use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};

use crate::bridge::ModalBasis;
use crate::field::RoadProfile;
use crate::linalg::DMat;
use crate::response::{Histories, Peaks};
use crate::vehicle::VehicleModel;

pub use crate::shared::Direction;
pub use partitioned::Scratch;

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

/// One event: vehicle models (each factored once) and their placements.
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

/// Options of a simulation.
#[derive(Debug, Clone)]
pub struct SolverOptions {
    /// Time step (s).
    pub dt: f64,
    /// Free vibration after the last vehicle leaves the deck (s).
    pub free_vibration: f64,
    /// Distance before the deck at which vehicles start, in equilibrium (m).
    pub approach: f64,
    /// Contact-force tolerance of the coupling iteration, relative to the largest static contact load.
    pub tolerance: f64,
    pub max_iterations: usize,
    pub coupling: Coupling,
    /// Record full time histories (single events); campaigns keep only peaks.
    pub record_histories: bool,
    /// Take peaks only within [t0, t1] (s); None: over the whole run.
    pub peak_window: Option<(f64, f64)>,
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self {
            dt: 0.005,
            free_vibration: 1.0,
            approach: 0.0,
            tolerance: 1e-9,
            max_iterations: 100,
            coupling: Coupling::Partitioned,
            record_histories: false,
            peak_window: None,
        }
    }
}

/// Extra modal damping and stiffness (e.g. aeroelastic terms), N×N on the modal coordinates.
#[derive(Debug, Clone, Default)]
pub struct ModalExtras {
    pub c: Option<DMat>,
    pub k: Option<DMat>,
}

/// External loads: modal forces on the bridge and forces on vehicle DOFs (wind, for instance).
pub trait ExternalLoads {
    /// Adds modal forces at time t to `q_force`.
    fn modal(&mut self, t: f64, q_force: &mut [f64]);
    /// Adds forces on vehicle `instance`'s DOFs at time t, its front axle at X.
    fn vehicle(&mut self, t: f64, instance: usize, x_front: f64, force: &mut [f64]);
}

/// No external loads.
pub struct NoLoads;

impl ExternalLoads for NoLoads {
    fn modal(&mut self, _: f64, _: &mut [f64]) {}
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
    /// Largest |ü| of each placement's body vertical DOF (m/s²); 0 for models without one.
    pub max_vehicle_acceleration: Vec<f64>,
    pub histories: Option<Histories>,
    pub steps: usize,
    /// Mean and maximum coupling iterations per step.
    pub mean_iterations: f64,
    pub max_iterations: usize,
    /// Smallest contact force seen (N): negative means a wheel would have lifted off.
    pub min_contact_force: f64,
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
    check(basis, event, opts)?;
    match opts.coupling {
        Coupling::Partitioned => partitioned::run(basis, extras, event, road, opts, loads, scratch),
        Coupling::Monolithic => monolithic::run(basis, extras, event, road, opts, loads),
    }
}

fn check(basis: &ModalBasis, event: &Event, opts: &SolverOptions) -> Result<()> {
    if !(opts.dt > 0.0 && opts.dt.is_finite()) {
        bail!("time step must be positive, got {}", opts.dt);
    }
    if opts.free_vibration < 0.0 || opts.approach < 0.0 {
        bail!("free_vibration and approach must be ≥ 0");
    }
    if basis.n_modes() == 0 {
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
    }
    Ok(())
}

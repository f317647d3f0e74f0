//! Rail vehicles: the 23-DOF four-axle car, the wheel–rail contact law and the railway
//! running-safety and ride indices (`docs/rail.md`).
//!
//! - [`car`]: parameters, DOF layout and the constant matrices of the car, its rail inputs and
//!   wheel forces, and the linear critical (hunting) speed on a rigid track.
//! - [`contact`]: conical wheels on rails, Hertz ellipse, Kalker creep coefficients, the
//!   flange spring and the linear wheelset law ([`RailInput`] is what a track or a deck gives
//!   each wheelset).
//! - [`safety`]: Q/P, ΔP/P̄, wheelset lateral force, overturning coefficient, Sperling index,
//!   and the code limits.
//! - [`wind`]: quasi-steady static and buffeting wind loads on the car body (seed 002 §2.5).
//!
//! The car's stiffness is not symmetric (creep forces), so it is not a
//! [`VehicleModel`](super::VehicleModel); its coupling to a deck uses [`RailInput`] per
//! wheelset and returns [`WheelForces`] per wheel.

pub mod car;
pub mod contact;
pub mod safety;
pub mod wind;

pub use car::{RailCar, RailCarParams, WheelForces};
pub use contact::{RailInput, WheelRail, WheelsetContact};
pub use safety::{RideDirection, SafetyIndices};

//! The structural model: FE elements and assembly, the eigen-solver, the shared `ModalBasis`,
//! girder, cable-stayed and suspension-bridge generators, bridge families (girders proportioned
//! from the span) and modal import.

pub mod cable_stayed;
pub mod config;
pub mod eigen;
pub mod elements;
pub mod family;
pub mod import;
pub mod modal;
pub mod model;
mod spine;
pub mod suspension;

pub use config::BridgeConfig;
pub use modal::{Damping, ModalBasis, ModeDirection, Quantity, ResponsePoint, Symmetry};

//! Wind on a rail car (seed 002 §2.5, docs/rail.md §Wind on the train): quasi-steady static
//! and buffeting forces on the car body from aerodynamic coefficients measured with the vehicle
//! on the deck, no self-excited force (the seed's argument: a 3 m wide light-rail car).
//!
//! The loads reuse the road vehicle's quasi-steady law (`vehicle::wind`, docs/vehicles.md): the
//! relative wind in car axes (the train speed V from the front, the deck wind U + u across and
//! w up, the body's own velocity not subtracted), the yaw angle ψ = atan2(√(uy² + uz²), V), the
//! coefficients against ψ, q = ½ρV_r², `F_y = σ q A C_S`, `F_z = q A C_L`,
//! `M_x = −σ q A l C_R` about the rail-level axis under the body's centre of mass (σ the side the
//! wind blows towards), `M_y = q A l C_P` nose-up, `M_z = σ q A l C_Y`. They act on the body's
//! `y, z, φ, θ, ψ` DOFs, the roll moment taken about the body's centre of mass
//! (`M_x + h_c F_y`, h_c the centre's height above the rail top). Nothing acts on the bogies or
//! wheelsets.

use serde::{Deserialize, Serialize};

use super::car::{RailCarParams, BODY, PITCH, ROLL, Y, YAW, Z};
use crate::shared::error::KeyError;
use crate::vehicle::wind::{
    BodyDofs, BodyLoads, CoefficientSet, CoefficientTable, RelativeWind, VehicleAero,
};

/// The built-in placeholder coefficient set's name.
pub const PLACEHOLDER: &str = "light-rail-placeholder";

/// The **placeholder** coefficients of a light-rail car on a deck (`"light-rail-placeholder"`,
/// docs/rail.md): values of the usual magnitude for a train on a bridge deck, not measured (seed
/// 002 prints none). Against the yaw angle ψ (0 … 90°, mirrored above): C_S rises to 1.3 at 90°,
/// C_L to 0.6 and C_R (about the rail-level axis, referred to A·h_ref) is 0.6 C_S; C_P = C_Y = 0.
pub fn placeholder_table() -> CoefficientTable {
    let shape = [0.0, 0.35, 0.65, 0.85, 0.95, 1.0, 1.0];
    CoefficientTable {
        psi_deg: vec![0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0],
        cs: shape.iter().map(|s| 1.3 * s).collect(),
        cl: vec![0.0, 0.15, 0.35, 0.5, 0.55, 0.6, 0.6],
        cr: shape.iter().map(|s| 0.6 * 1.3 * s).collect(),
        cp: Vec::new(),
        cy: Vec::new(),
        cd: Vec::new(),
    }
}

/// `[trains.wind]`: the wind on one train's cars.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainWindConfig {
    /// false: the train feels no wind while the deck does (seed 002's case "bridge buffeting
    /// without wind on the train"); default true.
    #[serde(default = "yes")]
    pub enabled: bool,
    /// false: the mean wind alone on the train (u = w = 0; seed 002's case "mean wind");
    /// default true (the record's turbulence).
    #[serde(default = "yes")]
    pub turbulence: bool,
    /// The built-in set `"light-rail-placeholder"` (default; not measured), unless `table`.
    pub coefficients: Option<String>,
    /// Measured coefficients against the yaw angle (`psi_deg`, `cs`, `cl`, `cr`, optional `cp`,
    /// `cy`; docs/vehicles.md).
    pub table: Option<CoefficientTable>,
    /// Reference area A (m²): the car's side area; default 55.
    #[serde(default = "default_area")]
    pub area_m2: f64,
    /// Moment reference length l (m): the car's height above the rail top; default 3.7.
    #[serde(default = "default_h_ref")]
    pub h_ref_m: f64,
    /// ρ (kg/m³); default 1.225.
    #[serde(default = "default_rho")]
    pub air_density: f64,
}

fn yes() -> bool {
    true
}
fn default_area() -> f64 {
    55.0
}
fn default_h_ref() -> f64 {
    3.7
}
fn default_rho() -> f64 {
    1.225
}

impl TrainWindConfig {
    /// Checks the values; the key is named without its table (the caller prefixes
    /// `trains[i].wind.`).
    pub fn validate(&self) -> Result<(), KeyError> {
        for (key, v, what) in [
            ("area_m2", self.area_m2, "the car's side area, m²"),
            ("h_ref_m", self.h_ref_m, "the car's height, m"),
            ("air_density", self.air_density, "kg/m³, e.g. 1.225"),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(KeyError::new(
                    key,
                    format!("`{key}` = {v} must be positive ({what})"),
                ));
            }
        }
        match (&self.coefficients, &self.table) {
            (Some(_), Some(_)) => Err(KeyError::new(
                "table",
                "give `coefficients` (a built-in set) or `table`, not both",
            )),
            (Some(c), None) if c != PLACEHOLDER => Err(KeyError::new(
                "coefficients",
                format!(
                    "`coefficients` = \"{c}\" is not a built-in set: use \"{PLACEHOLDER}\" or \
                     give `table`"
                ),
            )),
            (_, Some(t)) => t
                .validate()
                .map_err(|e| KeyError::new("table", format!("`table.{}`: {}", e.key, e.message))),
            _ => Ok(()),
        }
    }

    /// The wind on a car of parameters `p` (validate first); None when `enabled` is false.
    pub fn car(&self, p: &RailCarParams) -> Option<CarWind> {
        if !self.enabled {
            return None;
        }
        let table = self.table.clone().unwrap_or_else(placeholder_table);
        Some(CarWind {
            aero: VehicleAero {
                coefficients: CoefficientSet::Table(table),
                area: self.area_m2,
                moment_length: self.h_ref_m,
                air_density: self.air_density,
                factor: 1.0,
                vertical_slopes: false,
            },
            dofs: BodyDofs {
                z: Some(BODY + Z),
                y: Some(BODY + Y),
                roll: Some(BODY + ROLL),
                pitch: Some(BODY + PITCH),
                yaw: Some(BODY + YAW),
                cg_height: p.body.height,
            },
            turbulence: self.turbulence,
            centre_behind_front: super::car::wheelset_x(p, 0),
        })
    }
}

/// The wind loads of one car.
#[derive(Debug, Clone, PartialEq)]
pub struct CarWind {
    pub aero: VehicleAero,
    /// The body DOFs the loads act on and the body's centre-of-mass height.
    pub dofs: BodyDofs,
    /// Whether the record's u, w reach the car (false: the mean wind alone).
    pub turbulence: bool,
    /// Distance from the front wheelset back to the car's centre (m): where the wind is read.
    pub centre_behind_front: f64,
}

impl CarWind {
    /// The body loads of a car at speed `v` (towards +X) in a wind blowing towards `s_w`·Y at
    /// `u_total` (mean plus u) with vertical turbulence `w` (u and w ignored without
    /// turbulence: pass the mean as `u_total` then).
    pub fn loads(&self, v: f64, s_w: f64, u_total: f64, w: f64) -> BodyLoads {
        self.aero
            .loads(&RelativeWind::crosswind(v, 1.0, s_w, u_total, w, 0.0, 0.0))
    }

    /// Adds the generalised forces of `l` to the car's 23-DOF force vector.
    pub fn add(&self, l: &BodyLoads, force: &mut [f64]) {
        self.dofs.add(l, force);
    }
}

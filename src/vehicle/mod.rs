//! Vehicle models: constant mass, damping and stiffness matrices and their contact points.
//!
//! Vehicle-local axes: x forward (direction of travel), y to the driver's left, z up; pitch θ is
//! positive nose-up, roll φ positive when the left side rises, yaw ψ positive turning left.
//! DOFs are motions about the static equilibrium, so a vehicle starts at rest with u = 0 and its
//! weight is carried by the static contact loads. Tyre (or, for the sprung mass, suspension)
//! springs connect a DOF to the deck surface; their stiffness is part of K, and the deck motion
//! enters the vehicle equations as the force k·z_deck + c·ż_deck.

pub mod accident;
pub mod lateral;
pub mod library;
pub mod rail;
pub mod wind;

use crate::linalg::DMat;

/// What a vehicle DOF is: gravity acts on the vertical translations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DofRole {
    /// Vertical translation (positive up), m.
    Vertical,
    /// Lateral translation (positive to the vehicle's left), m.
    Lateral,
    /// A rotation (roll, pitch or yaw), rad.
    Rotation,
}

/// A vehicle that cannot be built: which vehicle, which key of its description (if one is to
/// blame) and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("vehicle `{vehicle}`: {}{problem}", key.map(|k| format!("`{k}` ")).unwrap_or_default())]
pub struct VehicleError {
    pub vehicle: String,
    pub key: Option<&'static str>,
    pub problem: String,
}

/// A spring–dashpot between a vehicle DOF and the deck surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactSpring {
    pub dof: usize,
    /// Stiffness (N/m).
    pub k: f64,
    /// Viscous damping (N·s/m).
    pub c: f64,
}

/// A wheel (or axle) contact point.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// Axle number (0 = front).
    pub axle: usize,
    /// Distance behind the front axle (m).
    pub offset: f64,
    /// Lateral offset from the vehicle centreline, positive to the vehicle's left (m).
    pub lateral: f64,
    /// Static load on the deck (N, downward).
    pub static_load: f64,
    /// Vertical coupling (tyre); None for a moving force or a moving mass.
    pub vertical: Option<ContactSpring>,
    /// Lateral coupling (tyre sideways stiffness), 3-D models only.
    pub lateral_spring: Option<ContactSpring>,
    /// Mass that follows the deck surface (moving-mass model), kg.
    pub mass: f64,
    /// The tyre's slip-angle data (3-D models), used with `[solver] tyre_lateral = "slip"`.
    pub cornering: Option<Cornering>,
}

/// A tyre's slip-angle law F_y = −C_α·α, |F_y| ≤ μ·F_z (docs/vehicles.md): its cornering
/// stiffness, friction coefficient, the body yaw DOF that sets the wheel's heading and whether it
/// is steered (the front axle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cornering {
    /// C_α (N/rad).
    pub stiffness: f64,
    /// μ.
    pub friction: f64,
    /// The body's yaw DOF.
    pub yaw_dof: usize,
    /// The driver's steer angle acts on this wheel.
    pub steered: bool,
}

/// A vehicle model.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleModel {
    pub name: String,
    pub dof_names: Vec<String>,
    /// Role of each DOF (same order as `dof_names`).
    pub dof_roles: Vec<DofRole>,
    pub m: DMat,
    pub c: DMat,
    pub k: DMat,
    pub contacts: Vec<Contact>,
    /// The body's vertical DOF (for ride acceleration), if the model has one.
    pub body_vertical: Option<usize>,
    /// The driver's seat from the body's centre of gravity, vehicle axes (m).
    pub seat: [f64; 3],
}

impl VehicleModel {
    pub fn n_dof(&self) -> usize {
        self.m.n_rows
    }

    /// Total static weight (N).
    pub fn weight(&self) -> f64 {
        self.contacts.iter().map(|c| c.static_load).sum()
    }

    /// Distance from the front to the rear contact (m).
    pub fn wheelbase(&self) -> f64 {
        self.contacts.iter().map(|c| c.offset).fold(0.0, f64::max)
    }

    /// Natural frequencies (Hz) of the vehicle on a rigid road (undamped), from the eigenvalues of
    /// M⁻¹K by inverse-free Jacobi iteration on the symmetric form.
    pub fn natural_frequencies(&self) -> Vec<f64> {
        let n = self.n_dof();
        if n == 0 {
            return vec![];
        }
        // symmetric form: S = D^{-1/2} K D^{-1/2} with D = diag(M) (vehicle masses are diagonal)
        let d: Vec<f64> = (0..n).map(|i| self.m[(i, i)]).collect();
        let mut s = DMat::zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                s[(i, j)] = self.k[(i, j)] / (d[i] * d[j]).sqrt();
            }
        }
        jacobi_eigenvalues(&mut s)
            .into_iter()
            .map(|l| l.max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
            .collect()
    }

    /// Checks the matrices: sizes, symmetry, positive masses, contact DOFs in range.
    pub fn check(&self) -> Result<(), VehicleError> {
        let fail = |problem: String| VehicleError {
            vehicle: self.name.clone(),
            key: None,
            problem,
        };
        let n = self.n_dof();
        if self.dof_names.len() != n || self.dof_roles.len() != n {
            return Err(fail(format!("{n} DOFs need {n} names and roles")));
        }
        for (name, a) in [("M", &self.m), ("C", &self.c), ("K", &self.k)] {
            if a.n_rows != n || a.n_cols != n {
                return Err(fail(format!("{name} is not {n}×{n}")));
            }
            if a.asymmetry() > 1e-12 {
                return Err(fail(format!("{name} is not symmetric")));
            }
        }
        for i in 0..n {
            if !(self.m[(i, i)] > 0.0) {
                return Err(fail(format!(
                    "DOF `{}` has no positive mass",
                    self.dof_names[i]
                )));
            }
        }
        for c in &self.contacts {
            if !(c.static_load >= 0.0 && c.static_load.is_finite()) {
                return Err(fail(format!("negative static load on axle {}", c.axle + 1)));
            }
            for s in [c.vertical, c.lateral_spring].into_iter().flatten() {
                if s.dof >= n || s.k < 0.0 || s.c < 0.0 {
                    return Err(fail(format!("bad contact spring on axle {}", c.axle + 1)));
                }
            }
        }
        Ok(())
    }
}

/// Eigenvalues of a symmetric matrix by cyclic Jacobi rotations (small matrices only).
fn jacobi_eigenvalues(a: &mut DMat) -> Vec<f64> {
    let n = a.n_rows;
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .filter(|(i, j)| i != j)
            .map(|(i, j)| a[(i, j)].powi(2))
            .sum();
        let diag: f64 = (0..n).map(|i| a[(i, i)].powi(2)).sum();
        if off <= 1e-24 * diag {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[(p, q)].abs() < 1e-300 {
                    continue;
                }
                let theta = (a[(q, q)] - a[(p, p)]) / (2.0 * a[(p, q)]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[(k, p)], a[(k, q)]);
                    a[(k, p)] = c * akp - s * akq;
                    a[(k, q)] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[(p, k)], a[(q, k)]);
                    a[(p, k)] = c * apk - s * aqk;
                    a[(q, k)] = s * apk + c * aqk;
                }
            }
        }
    }
    let mut ev: Vec<f64> = (0..n).map(|i| a[(i, i)]).collect();
    ev.sort_by(|x, y| x.partial_cmp(y).unwrap());
    ev
}

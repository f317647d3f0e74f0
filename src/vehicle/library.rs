//! The vehicle library: moving force, moving mass, sprung mass, quarter car, planar half car and the
//! 3-D multi-axle truck of seed 004, all built from a [`VehicleSpec`].
//!
//! Static contact loads are obtained by solving the model's own static equilibrium on a rigid road
//! (K u = −g·m on the DOFs whose role is a vertical translation), so every spring-supported model
//! starts exactly in equilibrium.
//!
//! The 3-D truck covers 2 to [`MAX_TRUCK_AXLES`] axles: one rigid body (bounce, sway, roll, pitch,
//! yaw) carried by every axle through its own upper spring–dashpots, each axle two wheel sets
//! (lateral and vertical) on their tyres. Tandem and tridem groups are axles at their (short)
//! recorded spacings under the same body, as seed 004 models its 4- to 6-axle trucks; no bogie or
//! load-sharing beam and no tractor–trailer articulation is modelled (a semi-trailer is taken as
//! one rigid body over all its axles). The body's inertias are those of a uniform box over the
//! wheelbase plus [`TruckSuspension::overhang`]; with the scaling below the static axle loads
//! equal the recorded axle weights for any axle count.
//!
//! Truck suspension (seed 004 Table 3, per wheel): upper spring 399 / 299 kN/m (vertical /
//! lateral), upper damper 23.21 / 5.18 kN·s/m, tyre 351 / 121 kN/m, tyre damper 0.8 / 0.8 kN·s/m,
//! wheel-set mass 800 kg, body centre of gravity 1.5 m above the road. The table is for the seed's
//! 30 t two-axle vehicle, i.e. a reference wheel load of 73.6 kN. Wheel-set masses, upper springs
//! and dampers and tyres all scale with each wheel's static load relative to that reference (the
//! unsprung share stays Table 3's 10.7 %): the natural frequencies and damping ratios are then
//! exactly those of the seed's vehicle whatever the axle loads (body inertias scale with the body
//! mass), and a body whose centre of gravity sits at the centroid of the sprung loads settles
//! without pitch, so the static axle loads equal the given axle weights.

use serde::{Deserialize, Serialize};

use super::{Contact, ContactSpring, Cornering, DofRole, VehicleError, VehicleModel};
use crate::linalg::{DMat, Lu};
use crate::shared::GRAVITY as G;

/// Most axles the 3-D truck is built for (the most a BeDIT, DITIS or fleet-model vehicle carries).
pub const MAX_TRUCK_AXLES: usize = 20;

type Result<T> = std::result::Result<T, VehicleError>;

fn bad(vehicle: &str, key: &'static str, problem: String) -> VehicleError {
    VehicleError {
        vehicle: vehicle.to_string(),
        key: Some(key),
        problem,
    }
}

/// Which model to build.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    MovingForce,
    MovingMass,
    SprungMass,
    QuarterCar,
    HalfCar,
    Truck3d,
}

/// Suspension parameters of the 3-D truck, per wheel (SI units), at the reference wheel load.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TruckSuspension {
    pub upper_kz: f64,
    pub upper_ky: f64,
    pub upper_cz: f64,
    pub upper_cy: f64,
    pub tyre_kz: f64,
    pub tyre_ky: f64,
    pub tyre_cz: f64,
    pub tyre_cy: f64,
    /// Wheel-set mass per wheel (kg).
    pub wheel_mass: f64,
    /// Wheel load (N) at which the stiffness and damping values above apply.
    pub reference_wheel_load: f64,
    /// Height of the body's centre of gravity above the road (m).
    pub cg_height: f64,
    /// Height of the lateral suspension springs above the road (wheel centre, m).
    pub lateral_spring_height: f64,
    /// Body overhang added to the wheelbase for the body's inertia (m).
    pub overhang: f64,
    /// Body width and height for the body's inertia (m).
    pub body_width: f64,
    pub body_height: f64,
    /// Cornering stiffness C_α of one tyre at `reference_wheel_load` (N/rad), scaled with the
    /// wheel load like the other tyre values; for `[solver] tyre_lateral = "slip"`. Default
    /// [`DEFAULT_CORNERING_STIFFNESS`], a placeholder. Not serialised when absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tyre_cornering_stiffness: Option<f64>,
    /// Tyre–road friction coefficient μ of the slip law's saturation |F_y| ≤ μ·F_z. Default
    /// [`DEFAULT_TYRE_FRICTION`], a placeholder. Not serialised when absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tyre_friction: Option<f64>,
}

/// Placeholder cornering stiffness per tyre at the reference wheel load (N/rad): C_α/W = 5.44 /rad
/// at seed 004's 73.6 kN wheel (a heavy-truck tyre has roughly 5–9 /rad). Not measured.
pub const DEFAULT_CORNERING_STIFFNESS: f64 = 4.0e5;

/// Placeholder tyre–road friction coefficient (a wet road; the accident tool's default).
pub const DEFAULT_TYRE_FRICTION: f64 = 0.5;

impl Default for TruckSuspension {
    fn default() -> Self {
        Self {
            upper_kz: 399e3,
            upper_ky: 299e3,
            upper_cz: 23.21e3,
            upper_cy: 5.18e3,
            tyre_kz: 351e3,
            tyre_ky: 121e3,
            tyre_cz: 0.8e3,
            tyre_cy: 0.8e3,
            wheel_mass: 800.0,
            reference_wheel_load: 30e3 * G / 4.0,
            cg_height: 1.5,
            lateral_spring_height: 0.5,
            overhang: 2.5,
            body_width: 2.5,
            body_height: 2.5,
            tyre_cornering_stiffness: None,
            tyre_friction: None,
        }
    }
}

/// A vehicle as the scenario describes it. Which keys are needed depends on `model`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleSpec {
    pub kind: ModelKind,
    /// Axle weights front to rear (N): moving force, moving mass, half car and truck.
    #[serde(default)]
    pub axle_weights: Vec<f64>,
    /// Axle spacings front to rear (m), one fewer than the axles.
    #[serde(default)]
    pub axle_spacings: Vec<f64>,
    /// Distance between the wheels of an axle (m). Truck: required; moving force/mass: if given,
    /// each axle load is split onto two wheels, otherwise it acts on the centreline.
    #[serde(default)]
    pub track_width: Option<f64>,
    /// Sprung mass (kg): sprung mass and quarter car; body mass of the half car (default: axle
    /// weights / g minus the unsprung masses).
    #[serde(default)]
    pub mass: Option<f64>,
    /// Suspension stiffness (N/m) and damping (N·s/m): the sprung mass's spring; quarter car and
    /// half car per axle.
    #[serde(default)]
    pub k: Option<f64>,
    #[serde(default)]
    pub c: Option<f64>,
    /// Unsprung mass per axle (kg), tyre stiffness (N/m) and damping (N·s/m): quarter and half car.
    #[serde(default)]
    pub unsprung_mass: Option<f64>,
    #[serde(default)]
    pub tyre_k: Option<f64>,
    #[serde(default)]
    pub tyre_c: Option<f64>,
    /// Half car: pitch inertia of the body about its centre of gravity (kg·m²).
    #[serde(default)]
    pub pitch_inertia: Option<f64>,
    /// Truck suspension (defaults: seed 004 Table 3).
    #[serde(default)]
    pub suspension: TruckSuspension,
    /// The driver's seat from the body's centre of gravity in vehicle axes (x forward, y left,
    /// z up; m), for the seat accelerations and ISO 2631-1 comfort (default: at the centre of
    /// gravity).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seat_offset_m: Option<[f64; 3]>,
}

impl VehicleSpec {
    /// A spec of the given kind with no geometry or parameters yet (fill in what the kind needs).
    pub fn of(kind: ModelKind) -> Self {
        Self {
            kind,
            axle_weights: vec![],
            axle_spacings: vec![],
            track_width: None,
            mass: None,
            k: None,
            c: None,
            unsprung_mass: None,
            tyre_k: None,
            tyre_c: None,
            pitch_inertia: None,
            suspension: TruckSuspension::default(),
            seat_offset_m: None,
        }
    }

    /// A vehicle from its axles (weights in N, spacings in m, track width in m).
    pub fn from_axles(
        kind: ModelKind,
        weights: &[f64],
        spacings: &[f64],
        track: f64,
        suspension: TruckSuspension,
    ) -> Self {
        Self {
            axle_weights: weights.to_vec(),
            axle_spacings: spacings.to_vec(),
            track_width: Some(track),
            suspension,
            ..Self::of(kind)
        }
    }

    /// Builds the model; errors name the missing or wrong key.
    pub fn build(&self, name: &str) -> Result<VehicleModel> {
        let need = |v: Option<f64>, key: &'static str| -> Result<f64> {
            match v {
                Some(x) if x.is_finite() && x >= 0.0 => Ok(x),
                Some(x) => Err(bad(
                    name,
                    key,
                    format!("must be a non-negative number, got {x}"),
                )),
                None => Err(bad(
                    name,
                    key,
                    format!("is required by the model kind {:?}", self.kind),
                )),
            }
        };
        let positive = |v: f64, key: &'static str| -> Result<f64> {
            if v > 0.0 && v.is_finite() {
                Ok(v)
            } else {
                Err(bad(name, key, format!("must be positive, got {v}")))
            }
        };
        let model = match self.kind {
            ModelKind::MovingForce | ModelKind::MovingMass => {
                let offsets = self.axle_offsets(name)?;
                let mass = self.kind == ModelKind::MovingMass;
                let mut contacts = Vec::new();
                for (a, (&w, &x)) in self.axle_weights.iter().zip(&offsets).enumerate() {
                    let wheels: Vec<(f64, f64)> = match self.track_width {
                        Some(t) => vec![(t / 2.0, w / 2.0), (-t / 2.0, w / 2.0)],
                        None => vec![(0.0, w)],
                    };
                    for (y, load) in wheels {
                        contacts.push(Contact {
                            axle: a,
                            offset: x,
                            lateral: y,
                            static_load: load,
                            vertical: None,
                            lateral_spring: None,
                            mass: if mass { load / G } else { 0.0 },
                            cornering: None,
                        });
                    }
                }
                VehicleModel {
                    name: name.into(),
                    dof_names: vec![],
                    dof_roles: vec![],
                    m: DMat::zeros(0, 0),
                    c: DMat::zeros(0, 0),
                    k: DMat::zeros(0, 0),
                    contacts,
                    body_vertical: None,
                    seat: [0.0; 3],
                }
            }
            ModelKind::SprungMass => {
                let m = positive(need(self.mass, "mass")?, "mass")?;
                let k = positive(need(self.k, "k")?, "k")?;
                let c = need(self.c.or(Some(0.0)), "c")?;
                let mut b = Builder::new(&[("body_z", DofRole::Vertical)], &[m]);
                b.contact(0, 0.0, 0.0, 0, k, c);
                b.finish(name, Some(0))?
            }
            ModelKind::QuarterCar => {
                let ms = positive(need(self.mass, "mass")?, "mass")?;
                let mu = positive(need(self.unsprung_mass, "unsprung_mass")?, "unsprung_mass")?;
                let (k, c) = (
                    positive(need(self.k, "k")?, "k")?,
                    need(self.c.or(Some(0.0)), "c")?,
                );
                let kt = positive(need(self.tyre_k, "tyre_k")?, "tyre_k")?;
                let ct = need(self.tyre_c.or(Some(0.0)), "tyre_c")?;
                let mut b = Builder::new(
                    &[("body_z", DofRole::Vertical), ("axle_z", DofRole::Vertical)],
                    &[ms, mu],
                );
                b.spring(k, c, &[(1, 1.0), (0, -1.0)]);
                b.contact(0, 0.0, 0.0, 1, kt, ct);
                b.finish(name, Some(0))?
            }
            ModelKind::HalfCar => self.half_car(name, &need, &positive)?,
            ModelKind::Truck3d => self.truck(name)?,
        };
        let mut model = model;
        if let Some(seat) = self.seat_offset_m {
            if !seat.iter().all(|v| v.is_finite()) {
                return Err(bad(
                    name,
                    "seat_offset_m",
                    format!("must be finite (m), got {seat:?}"),
                ));
            }
            model.seat = seat;
        }
        model.check()?;
        Ok(model)
    }

    /// Axle positions behind the front axle (m), checking weights and spacings.
    fn axle_offsets(&self, name: &str) -> Result<Vec<f64>> {
        let n = self.axle_weights.len();
        if n == 0 {
            return Err(bad(
                name,
                "axle_weights",
                "is empty (give one weight in N per axle)".into(),
            ));
        }
        if self.axle_spacings.len() + 1 != n {
            return Err(bad(
                name,
                "axle_spacings",
                format!(
                    "has {} values, but {n} axle weights need {}",
                    self.axle_spacings.len(),
                    n - 1
                ),
            ));
        }
        for (i, &w) in self.axle_weights.iter().enumerate() {
            if !(w > 0.0 && w.is_finite()) {
                return Err(bad(
                    name,
                    "axle_weights",
                    format!("[{i}] must be positive (N), got {w}"),
                ));
            }
        }
        let mut x = vec![0.0];
        for (i, &s) in self.axle_spacings.iter().enumerate() {
            if !(s > 0.0 && s.is_finite()) {
                return Err(bad(
                    name,
                    "axle_spacings",
                    format!("[{i}] must be positive (m), got {s}"),
                ));
            }
            x.push(x[i] + s);
        }
        Ok(x)
    }

    fn half_car(
        &self,
        name: &str,
        need: &dyn Fn(Option<f64>, &'static str) -> Result<f64>,
        positive: &dyn Fn(f64, &'static str) -> Result<f64>,
    ) -> Result<VehicleModel> {
        let x = self.axle_offsets(name)?;
        let n = x.len();
        if n < 2 {
            return Err(bad(
                name,
                "axle_weights",
                "the half car needs at least two axles".into(),
            ));
        }
        let mu = positive(need(self.unsprung_mass, "unsprung_mass")?, "unsprung_mass")?;
        let ks = positive(need(self.k, "k")?, "k")?;
        let cs = need(self.c.or(Some(0.0)), "c")?;
        let kt = positive(need(self.tyre_k, "tyre_k")?, "tyre_k")?;
        let ct = need(self.tyre_c.or(Some(0.0)), "tyre_c")?;
        let iy = positive(need(self.pitch_inertia, "pitch_inertia")?, "pitch_inertia")?;
        let total: f64 = self.axle_weights.iter().sum::<f64>() / G;
        let body = match self.mass {
            Some(m) => positive(m, "mass")?,
            None => positive(
                total - n as f64 * mu,
                "mass (axle weights / g minus the unsprung masses)",
            )?,
        };
        // centre of gravity at the centroid of the sprung loads
        let sprung: Vec<f64> = self.axle_weights.iter().map(|w| w - mu * G).collect();
        let cg =
            sprung.iter().zip(&x).map(|(s, x)| s * x).sum::<f64>() / sprung.iter().sum::<f64>();
        let mut dofs = vec![
            ("body_z".to_string(), DofRole::Vertical),
            ("body_pitch".to_string(), DofRole::Rotation),
        ];
        let mut masses = vec![body, iy];
        for a in 0..n {
            dofs.push((format!("axle{}_z", a + 1), DofRole::Vertical));
            masses.push(mu);
        }
        let dof_refs: Vec<(&str, DofRole)> = dofs.iter().map(|(s, r)| (s.as_str(), *r)).collect();
        let mut b = Builder::new(&dof_refs, &masses);
        for (a, &xa) in x.iter().enumerate() {
            let arm = cg - xa; // forward of the centre of gravity
            b.spring(ks, cs, &[(2 + a, 1.0), (0, -1.0), (1, -arm)]);
            b.contact(a, xa, 0.0, 2 + a, kt, ct);
        }
        b.finish(name, Some(0))
    }

    fn truck(&self, name: &str) -> Result<VehicleModel> {
        let x = self.axle_offsets(name)?;
        let n = x.len();
        if !(2..=MAX_TRUCK_AXLES).contains(&n) {
            return Err(bad(
                name,
                "axle_weights",
                format!("has {n} axles; the 3-D truck is built for 2 to {MAX_TRUCK_AXLES}"),
            ));
        }
        let Some(track) = self.track_width.filter(|t| *t > 0.0 && t.is_finite()) else {
            return Err(bad(
                name,
                "track_width",
                "must be positive (m) for the 3-D truck".into(),
            ));
        };
        let s = &self.suspension;
        let c_alpha = s
            .tyre_cornering_stiffness
            .unwrap_or(DEFAULT_CORNERING_STIFFNESS);
        let mu = s.tyre_friction.unwrap_or(DEFAULT_TYRE_FRICTION);
        for (key, v) in [
            ("suspension.tyre_cornering_stiffness", c_alpha),
            ("suspension.tyre_friction", mu),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(bad(
                    name,
                    key,
                    format!("must be a positive number, got {v}"),
                ));
            }
        }
        let wheel_loads: Vec<f64> = self.axle_weights.iter().map(|w| w / 2.0).collect();
        if !(s.wheel_mass * G < s.reference_wheel_load) {
            return Err(bad(
                name,
                "suspension.wheel_mass",
                format!(
                    "({} kg) weighs more than suspension.reference_wheel_load ({} N)",
                    s.wheel_mass, s.reference_wheel_load
                ),
            ));
        }
        // wheel-set masses scale with the wheel load like the springs (Table 3: 800 kg at 73.6 kN)
        let wheel_mass: Vec<f64> = wheel_loads
            .iter()
            .map(|w| s.wheel_mass * w / s.reference_wheel_load)
            .collect();
        let sprung: Vec<f64> = wheel_loads
            .iter()
            .zip(&wheel_mass)
            .map(|(w, m)| w - m * G)
            .collect();
        let ref_sprung = s.reference_wheel_load - s.wheel_mass * G;
        let body = 2.0 * sprung.iter().sum::<f64>() / G;
        let cg =
            sprung.iter().zip(&x).map(|(w, x)| w * x).sum::<f64>() / sprung.iter().sum::<f64>();
        let (lb, wb, hb) = (x[n - 1] + s.overhang, s.body_width, s.body_height);
        let mut dofs: Vec<(String, DofRole)> = [
            ("body_z", DofRole::Vertical),
            ("body_y", DofRole::Lateral),
            ("body_roll", DofRole::Rotation),
            ("body_pitch", DofRole::Rotation),
            ("body_yaw", DofRole::Rotation),
        ]
        .map(|(n, r)| (n.to_string(), r))
        .to_vec();
        let mut masses = vec![
            body,
            body,
            body * (wb * wb + hb * hb) / 12.0,
            body * (lb * lb + hb * hb) / 12.0,
            body * (lb * lb + wb * wb) / 12.0,
        ];
        for a in 0..n {
            for side in ["left", "right"] {
                dofs.push((format!("axle{}_{side}_y", a + 1), DofRole::Lateral));
                dofs.push((format!("axle{}_{side}_z", a + 1), DofRole::Vertical));
                masses.push(wheel_mass[a]);
                masses.push(wheel_mass[a]);
            }
        }
        let dof_refs: Vec<(&str, DofRole)> = dofs.iter().map(|(s, r)| (s.as_str(), *r)).collect();
        let mut b = Builder::new(&dof_refs, &masses);
        let (half, hs) = (track / 2.0, s.cg_height - s.lateral_spring_height);
        for (a, &xa) in x.iter().enumerate() {
            let arm = cg - xa;
            let fu = sprung[a] / ref_sprung;
            let ft = wheel_loads[a] / s.reference_wheel_load;
            for (w, side) in [1.0, -1.0].into_iter().enumerate() {
                let (dy, dz) = (5 + 4 * a + 2 * w, 6 + 4 * a + 2 * w);
                // upper vertical: z_w − (z_b + x θ + s b φ)
                b.spring(
                    fu * s.upper_kz,
                    fu * s.upper_cz,
                    &[(dz, 1.0), (0, -1.0), (3, -arm), (2, -side * half)],
                );
                // upper lateral: y_w − (y_b + x ψ + h φ)
                b.spring(
                    fu * s.upper_ky,
                    fu * s.upper_cy,
                    &[(dy, 1.0), (1, -1.0), (4, -arm), (2, -hs)],
                );
                b.contact(a, xa, side * half, dz, ft * s.tyre_kz, ft * s.tyre_cz);
                let last = b.contacts.len() - 1;
                b.contacts[last].lateral_spring = Some(ContactSpring {
                    dof: dy,
                    k: ft * s.tyre_ky,
                    c: ft * s.tyre_cy,
                });
                b.contacts[last].cornering = Some(Cornering {
                    stiffness: ft * c_alpha,
                    friction: mu,
                    yaw_dof: 4,
                    steered: a == 0,
                });
                b.k[(dy, dy)] += ft * s.tyre_ky;
                b.c[(dy, dy)] += ft * s.tyre_cy;
            }
        }
        b.finish(name, Some(0))
    }
}

/// Assembles diagonal-mass spring–dashpot vehicle models.
struct Builder {
    names: Vec<String>,
    roles: Vec<DofRole>,
    m: DMat,
    k: DMat,
    c: DMat,
    contacts: Vec<Contact>,
}

impl Builder {
    fn new(dofs: &[(&str, DofRole)], masses: &[f64]) -> Self {
        let n = dofs.len();
        let mut m = DMat::zeros(n, n);
        for (i, &v) in masses.iter().enumerate() {
            m[(i, i)] = v;
        }
        Self {
            names: dofs.iter().map(|(s, _)| s.to_string()).collect(),
            roles: dofs.iter().map(|(_, r)| *r).collect(),
            m,
            k: DMat::zeros(n, n),
            c: DMat::zeros(n, n),
            contacts: vec![],
        }
    }

    /// A spring–dashpot whose elongation is Σ coef·u_dof.
    fn spring(&mut self, k: f64, c: f64, terms: &[(usize, f64)]) {
        for &(i, a) in terms {
            for &(j, b) in terms {
                self.k[(i, j)] += k * a * b;
                self.c[(i, j)] += c * a * b;
            }
        }
    }

    /// A vertical contact spring from `dof` to the deck (static load filled in by `finish`).
    fn contact(&mut self, axle: usize, offset: f64, lateral: f64, dof: usize, k: f64, c: f64) {
        self.k[(dof, dof)] += k;
        self.c[(dof, dof)] += c;
        self.contacts.push(Contact {
            axle,
            offset,
            lateral,
            static_load: 0.0,
            vertical: Some(ContactSpring { dof, k, c }),
            lateral_spring: None,
            mass: 0.0,
            cornering: None,
        });
    }

    /// Solves the static equilibrium on a rigid road for the contact loads: gravity acts on
    /// the DOFs whose role is a vertical translation.
    fn finish(mut self, name: &str, body_vertical: Option<usize>) -> Result<VehicleModel> {
        let n = self.names.len();
        let mut f = vec![0.0; n];
        for (i, fi) in f.iter_mut().enumerate() {
            if self.roles[i] == DofRole::Vertical {
                *fi = -self.m[(i, i)] * G;
            }
        }
        let lu = Lu::new(&self.k).map_err(|e| VehicleError {
            vehicle: name.to_string(),
            key: None,
            problem: format!("the stiffness matrix is singular ({e})"),
        })?;
        let mut w = vec![0.0; n];
        lu.solve_in_place(&mut f, &mut w);
        for c in &mut self.contacts {
            let s = c.vertical.unwrap();
            c.static_load = -s.k * f[s.dof];
        }
        Ok(VehicleModel {
            name: name.into(),
            dof_names: self.names,
            dof_roles: self.roles,
            m: self.m,
            c: self.c,
            k: self.k,
            contacts: self.contacts,
            body_vertical,
            seat: [0.0; 3],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn truck(weights: &[f64], spacings: &[f64]) -> VehicleModel {
        VehicleSpec::from_axles(
            ModelKind::Truck3d,
            weights,
            spacings,
            1.8,
            TruckSuspension::default(),
        )
        .build("t")
        .unwrap()
    }

    /// The static loads of each axle's wheels sum to its weight (to round-off of the solve).
    fn assert_axle_loads(t: &VehicleModel, w: &[f64]) {
        for (a, &wa) in w.iter().enumerate() {
            let load: f64 = t
                .contacts
                .iter()
                .filter(|c| c.axle == a)
                .map(|c| c.static_load)
                .sum();
            assert!(
                (load - wa).abs() < 1e-6 * wa,
                "{} axles, axle {a}: {load} vs {wa}",
                w.len()
            );
        }
    }

    #[test]
    fn truck_static_loads_equal_axle_weights() {
        // seed 004 Table 2, 6-axle truck
        let w = [45e3, 75e3, 130e3, 100e3, 100e3, 100e3];
        let t = truck(&w, &[2.0, 2.5, 7.0, 1.4, 1.4]);
        assert_eq!(t.n_dof(), 5 + 4 * 6);
        assert_axle_loads(&t, &w);
        assert!((t.weight() - w.iter().sum::<f64>()).abs() < 1e-6);
    }

    #[test]
    fn trucks_of_2_to_6_axles_are_the_seed_model_unchanged() {
        // natural frequencies (Hz) of the seed 004 Table 2 2- and 6-axle trucks with Table 3
        // suspension as the 2–6-axle model computed them before it was generalised (kept to
        // round-off: campaign outputs of existing scenarios must not move)
        let two = [
            0.4165578926897174,
            0.5677564251848559,
            0.825971877731607,
            0.8473981991421045,
            0.9444588924847626,
            3.646697869724997,
            3.6466978697250028,
            3.7640570589537927,
            3.8624595738285894,
            4.873105007710482,
            4.944698018686292,
            4.957156312288577,
            4.961836459959348,
        ];
        let f = truck(&[40e3, 100e3], &[5.5]).natural_frequencies();
        assert!(
            f.iter().zip(&two).all(|(a, b)| (a - b).abs() < 1e-12 * b),
            "{f:?}"
        );
        let f6 = truck(
            &[45e3, 75e3, 130e3, 100e3, 100e3, 100e3],
            &[2.0, 2.5, 7.0, 1.4, 1.4],
        )
        .natural_frequencies();
        let six_low = [
            0.41655789268971793,
            0.581795124853938,
            0.8259718777316087,
            0.8689626674297012,
            0.9444588924847646,
        ];
        assert!(
            f6.iter()
                .zip(&six_low)
                .all(|(a, b)| (a - b).abs() < 1e-12 * b),
            "{f6:?}"
        );
        assert!((f6[28] - 4.966697106961523).abs() < 1e-11, "{f6:?}");
    }

    #[test]
    fn long_vehicles_carry_their_axle_weights() {
        // a 7-axle tractor–semitrailer (2 + 2 + 3), a 9-axle crane, a 12- and a 20-axle
        // modular transport: one body on every axle; the static loads equal the weights for any
        // axle count (each wheel's springs and wheel-set mass scale with its load)
        let cases: Vec<(Vec<f64>, Vec<f64>)> = vec![
            (
                vec![63e3, 93e3, 93e3, 78e3, 78e3, 78e3, 78e3],
                vec![3.6, 1.35, 5.8, 1.31, 1.31, 1.31],
            ),
            (
                vec![118e3; 9],
                vec![1.65, 2.4, 1.65, 2.0, 1.65, 2.4, 1.65, 1.65],
            ),
            (vec![110e3; 12], vec![1.5; 11]),
            (vec![118e3; 20], vec![1.5; 19]),
        ];
        let reference = truck(&[40e3, 100e3], &[5.5]).natural_frequencies();
        for (w, s) in cases {
            let t = truck(&w, &s);
            assert_eq!(t.n_dof(), 5 + 4 * w.len());
            assert_axle_loads(&t, &w);
            // wheel hop (the highest mode) is that of the seed's wheel set, whatever the length
            let f = t.natural_frequencies();
            let (hi, hi_ref) = (f[f.len() - 1], reference[reference.len() - 1]);
            assert!(
                (hi - hi_ref).abs() < 0.02 * hi_ref,
                "{} axles: {hi} vs {hi_ref}",
                w.len()
            );
        }
        let e = VehicleSpec::from_axles(
            ModelKind::Truck3d,
            &[50e3; 21],
            &[1.5; 20],
            1.8,
            TruckSuspension::default(),
        )
        .build("t")
        .unwrap_err();
        assert_eq!(e.key, Some("axle_weights"));
        assert!(e.to_string().contains("has 21 axles"), "{e}");
    }

    #[test]
    fn gravity_acts_on_the_vertical_dofs_by_role() {
        // the body rises by the same static deflection under each axle and does not pitch or
        // roll: only vertical translations carry weight
        let t = truck(&[60e3, 120e3, 120e3], &[4.0, 1.3]);
        assert_eq!(t.dof_roles[0], DofRole::Vertical);
        assert_eq!(t.dof_roles[3], DofRole::Rotation);
        let body = t.m[(0, 0)];
        let unsprung: f64 = (5..t.n_dof())
            .filter(|&i| t.dof_roles[i] == DofRole::Vertical)
            .map(|i| t.m[(i, i)])
            .sum();
        assert!(((body + unsprung) * G - t.weight()).abs() < 1e-9 * t.weight());
    }

    #[test]
    fn truck_frequencies_do_not_depend_on_axle_load() {
        let a = truck(&[40e3, 100e3], &[5.5]).natural_frequencies();
        let b = truck(&[80e3, 200e3], &[5.5]).natural_frequencies();
        // body bounce of the Table 3 vehicle is about 1 Hz and wheel hop a few Hz; masses,
        // springs and dampers all scale with the loads, so the frequencies are identical
        assert!(a[0] > 0.3 && a[0] < 2.0, "{a:?}");
        assert!(
            a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-9 * x),
            "{a:?} vs {b:?}"
        );
    }

    #[test]
    fn missing_key_is_named() {
        let s = VehicleSpec {
            kind: ModelKind::SprungMass,
            ..spec_force()
        };
        let e = s.build("v1").unwrap_err().to_string();
        assert!(e.contains("`mass`"), "{e}");
    }

    fn spec_force() -> VehicleSpec {
        VehicleSpec {
            axle_weights: vec![10e3],
            ..VehicleSpec::of(ModelKind::MovingForce)
        }
    }

    #[test]
    fn half_car_carries_its_axle_weights() {
        let s = VehicleSpec {
            kind: ModelKind::HalfCar,
            axle_weights: vec![60e3, 140e3],
            axle_spacings: vec![5.0],
            unsprung_mass: Some(800.0),
            k: Some(1.2e6),
            c: Some(3e4),
            tyre_k: Some(3.5e6),
            pitch_inertia: Some(1.5e5),
            ..spec_force()
        };
        let v = s.build("h").unwrap();
        assert!(
            (v.contacts[0].static_load - 60e3).abs() < 1e-6
                && (v.contacts[1].static_load - 140e3).abs() < 1e-6
        );
    }
}

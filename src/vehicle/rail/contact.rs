//! Wheel–rail contact: conical wheels on rails, the Hertz contact ellipse, Kalker's linear creep
//! coefficients, the flange spring, and the linear wheelset law with its rail inputs
//! ([`RailInput`], [`WheelsetContact`]).
//!
//! Geometry (straight cone on knife-edge rails, `docs/rail.md` §Contact): a wheelset displaced
//! `Δy = y_w − y_a` to the left of the rails' centreline `y_a` rolls on radii `r₀ ± λΔy`
//! (left/right) and its axle rolls by `λΔy/b` on top of the track cant `c/(2b)` (c the
//! cross-level); its normal forces turn with the axle, so their lateral resultant is
//! `−W (λΔy + c/2)/b` (W the axle load): the gravitational stiffness `Wλ/b`. The wheelset centre
//! height does not change to first order.
//!
//! Creep (Kalker's linear theory, forces of the rail on the wheel): per wheel `F_x = −f₁₁ ξ_x`,
//! `F_y = −f₂₂ ξ_y − f₂₃ ξ_sp`, `M_z = f₂₃ ξ_y − f₃₃ ξ_sp`, `f₁₁ = G a b C₁₁`, `f₂₂ = G a b C₂₂`,
//! `f₂₃ = G (ab)^{3/2} C₂₃`, `f₃₃ = G (ab)² C₃₃`, with a (rolling direction) and b (lateral) the
//! semi-axes of the Hertz ellipse under the static wheel load and C_ij from Kalker's table
//! (ν = 0.25). The creepages at speed V are `ξ_x = ∓(λΔy/r₀ + b ψ̇/V)` (left/right),
//! `ξ_y = (ẏ_w − v_s)/V − ψ` (v_s the lateral velocity of the rail material, i.e. of the deck)
//! and the spin `ξ_sp = ψ̇/V ∓ sin δ/r₀` (the normal component of the wheel's angular velocity
//! over V; δ = arctan λ the contact angle of the straight cone, constant), so on one wheelset the
//! static spin parts ±f₂₃ sin δ/r₀, ±f₃₃ sin δ/r₀ cancel and
//!
//! `F_y = −2f₂₂ (ẏ_w − v_s)/V + 2f₂₂ ψ − 2f₂₃ ψ̇/V − W (λΔy + c/2)/b + flange`,
//! `M_z = −2f₁₁ b (λΔy/r₀ + b ψ̇/V) + 2f₂₃ ((ẏ_w − v_s)/V − ψ) − 2f₃₃ ψ̇/V`.

use serde::{Deserialize, Serialize};

use crate::shared::error::{positive, KeyError, Names};

/// Kalker's creep coefficients C₁₁, C₂₂, C₂₃ and C₃₃ for Poisson's ratio 0.25 (Kalker 1967, as
/// reproduced in Garg & Dukkipati 1984, Table 5.1), at x = a/b for a/b ≤ 1 (x = 0.1 … 1.0) and
/// x = 2 − b/a for a/b > 1 (x = 1.1 … 1.9, i.e. b/a = 0.9 … 0.1); a along the rolling direction.
const KALKER_X0: f64 = 0.1;
const KALKER_C11: [f64; 19] = [
    3.31, 3.37, 3.44, 3.53, 3.62, 3.72, 3.81, 3.91, 4.01, 4.12, 4.22, 4.36, 4.54, 4.78, 5.10, 5.57,
    6.34, 7.78, 11.7,
];
// (3.14 is a table entry, not π)
#[allow(clippy::approx_constant)]
const KALKER_C22: [f64; 19] = [
    2.52, 2.63, 2.75, 2.88, 3.01, 3.14, 3.28, 3.41, 3.54, 3.67, 3.81, 3.99, 4.21, 4.50, 4.90, 5.48,
    6.40, 8.14, 12.8,
];
const KALKER_C23: [f64; 19] = [
    0.473, 0.603, 0.715, 0.823, 0.929, 1.03, 1.14, 1.25, 1.36, 1.47, 1.59, 1.75, 1.95, 2.23, 2.62,
    3.24, 4.32, 6.63, 14.6,
];
const KALKER_C33: [f64; 19] = [
    8.28, 4.27, 2.96, 2.32, 1.93, 1.68, 1.50, 1.37, 1.27, 1.19, 1.11, 1.04, 0.965, 0.892, 0.819,
    0.747, 0.674, 0.601, 0.526,
];

/// Kalker's [C₁₁, C₂₂, C₂₃, C₃₃] (ν = 0.25) at the semi-axis ratio a/b (a rolling direction),
/// linearly interpolated in the table's coordinate; `None` outside 0.1 ≤ a/b ≤ 10.
pub fn kalker_coefficients(a_over_b: f64) -> Option<[f64; 4]> {
    if !(a_over_b.is_finite() && a_over_b > 0.0) {
        return None;
    }
    let x = if a_over_b <= 1.0 {
        a_over_b
    } else {
        2.0 - 1.0 / a_over_b
    };
    let s = (x - KALKER_X0) / 0.1;
    if !(-1e-9..=18.0 + 1e-9).contains(&s) {
        return None;
    }
    let s = s.clamp(0.0, 18.0);
    let i = (s.floor() as usize).min(17);
    let t = s - i as f64;
    let lerp = |c: &[f64; 19]| c[i] + t * (c[i + 1] - c[i]);
    Some([
        lerp(&KALKER_C11),
        lerp(&KALKER_C22),
        lerp(&KALKER_C23),
        lerp(&KALKER_C33),
    ])
}

/// Complete elliptic integrals K(m) and E(m) of the parameter m = e² ∈ [0, 1), by the
/// arithmetic–geometric mean.
pub fn elliptic_ke(m: f64) -> (f64, f64) {
    let (mut a, mut b) = (1.0f64, (1.0 - m).sqrt());
    let mut sum = 0.5 * m; // Σ 2^(n−1) c_n², c_0² = m
    let mut pow = 0.5;
    for _ in 0..40 {
        let c = 0.5 * (a - b);
        let (an, bn) = (0.5 * (a + b), (a * b).sqrt());
        pow *= 2.0;
        sum += pow * c * c;
        a = an;
        b = bn;
        if c.abs() < 1e-17 * a {
            break;
        }
    }
    let k = std::f64::consts::FRAC_PI_2 / a;
    (k, k * (1.0 - sum))
}

/// The Hertz contact ellipse of two bodies with curvature sums `A` (rolling direction) and `B`
/// (lateral), gap `A x² + B y²`, pressed together by `load` (N), equivalent modulus `e_star`
/// (Pa): semi-axes (a, b) in m, a along the rolling direction (Johnson 1985, §4.2).
pub fn hertz_ellipse(curv_a: f64, curv_b: f64, load: f64, e_star: f64) -> (f64, f64) {
    // Major axis along the smaller curvature sum; e² = 1 − (minor/major)².
    let (small, large) = (curv_a.min(curv_b), curv_a.max(curv_b));
    let ratio = large / small;
    // B'/A' = [(1/(1 − e²)) E − K]/(K − E), increasing in e² from 1 at e = 0.
    let f = |m: f64| {
        let (k, e) = elliptic_ke(m);
        (e / (1.0 - m) - k) / (k - e)
    };
    let (major, minor) = if ratio < 1.0 + 1e-9 {
        let a = (3.0 * load / (8.0 * small * e_star)).cbrt();
        (a, a)
    } else {
        let (mut lo, mut hi) = (1e-6, 1.0 - 1e-15);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if f(mid) < ratio {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let m = 0.5 * (lo + hi);
        let (k, e) = elliptic_ke(m);
        let a = (3.0 * load * (k - e) / (2.0 * std::f64::consts::PI * e_star * m * small)).cbrt();
        (a, a * (1.0 - m).sqrt())
    };
    if curv_a <= curv_b {
        (major, minor)
    } else {
        (minor, major)
    }
}

/// Wheel and rail of one wheel–rail contact (SI units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WheelRail {
    /// Nominal rolling radius r₀ (m).
    pub wheel_radius: f64,
    /// Conicity λ of the (straight-cone) tread (–): 0.05 for a 1:20 cone.
    pub conicity: f64,
    /// Half the lateral distance between the two contact points b (m).
    pub contact_half_distance: f64,
    /// Lateral clearance between flange and rail, each side (m).
    pub flange_clearance: f64,
    /// Lateral stiffness of the rail against the flange (N/m).
    pub flange_stiffness: f64,
    /// Transverse radius of the rail head (m).
    pub rail_head_radius: f64,
    /// Young's modulus (Pa) and Poisson's ratio (–) of wheel and rail steel.
    pub young_modulus: f64,
    pub poisson_ratio: f64,
    /// Creep coefficients [f₁₁, f₂₂] (N) per wheel, overriding Hertz + Kalker.
    pub creep_coefficients: Option<[f64; 2]>,
    /// Spin creep coefficients [f₂₃ (N·m), f₃₃ (N·m²)] per wheel, overriding Hertz + Kalker
    /// (each pair independently of the other).
    pub spin_creep_coefficients: Option<[f64; 2]>,
}

impl Default for WheelRail {
    /// A 1:20 coned tread of 840 mm diameter on a 60 kg/m rail at standard gauge.
    fn default() -> Self {
        Self {
            wheel_radius: 0.42,
            conicity: 0.05,
            contact_half_distance: 0.7465,
            flange_clearance: 0.009,
            flange_stiffness: 14.6e6,
            rail_head_radius: 0.3,
            young_modulus: 210e9,
            poisson_ratio: 0.28,
            creep_coefficients: None,
            spin_creep_coefficients: None,
        }
    }
}

/// The linear creep coefficients of one wheel and the ellipse they come from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Creep {
    /// Longitudinal and lateral creep coefficients (N).
    pub f11: f64,
    pub f22: f64,
    /// Lateral–spin coefficient (N·m) and spin coefficient (N·m²).
    pub f23: f64,
    pub f33: f64,
    /// Contact ellipse semi-axes (m), a along the rolling direction; 0 when every coefficient
    /// is given explicitly.
    pub a: f64,
    pub b: f64,
}

impl WheelRail {
    /// Checks every key; messages name keys with `name` (e.g. prefixed by the table).
    pub fn validate_named(&self, name: Names) -> Result<(), KeyError> {
        positive(name, "wheel_radius", self.wheel_radius, "m, e.g. 0.42")?;
        positive(name, "conicity", self.conicity, "–, 0.05 for a 1:20 cone")?;
        positive(
            name,
            "contact_half_distance",
            self.contact_half_distance,
            "m, 0.7465 at standard gauge",
        )?;
        positive(name, "flange_stiffness", self.flange_stiffness, "N/m")?;
        positive(
            name,
            "rail_head_radius",
            self.rail_head_radius,
            "m, 0.3 for 60 kg/m rails",
        )?;
        positive(name, "young_modulus", self.young_modulus, "Pa")?;
        if !(self.flange_clearance.is_finite() && self.flange_clearance >= 0.0) {
            return Err(KeyError::new(
                "flange_clearance",
                format!(
                    "{} = {} must be ≥ 0 (m, ≈ 0.009 at standard gauge)",
                    name("flange_clearance"),
                    self.flange_clearance
                ),
            ));
        }
        if !(self.poisson_ratio > 0.0 && self.poisson_ratio < 0.5) {
            return Err(KeyError::new(
                "poisson_ratio",
                format!(
                    "{} = {} must be in (0, 0.5) (0.28 for steel)",
                    name("poisson_ratio"),
                    self.poisson_ratio
                ),
            ));
        }
        if self.conicity >= 1.0 {
            return Err(KeyError::new(
                "conicity",
                format!(
                    "{} = {} is not a small cone angle (use 0.02–0.5)",
                    name("conicity"),
                    self.conicity
                ),
            ));
        }
        if let Some(f) = self.creep_coefficients {
            positive(name, "creep_coefficients", f[0], "f11 (first entry), N")?;
            positive(name, "creep_coefficients", f[1], "f22 (second entry), N")?;
        }
        if let Some(f) = self.spin_creep_coefficients {
            positive(
                name,
                "spin_creep_coefficients",
                f[0],
                "f23 (first entry), N·m",
            )?;
            positive(
                name,
                "spin_creep_coefficients",
                f[1],
                "f33 (second entry), N·m²",
            )?;
        }
        Ok(())
    }

    /// Shear modulus G = E / (2(1 + ν)) (Pa).
    pub fn shear_modulus(&self) -> f64 {
        self.young_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Creep coefficients under the wheel load `load` (N, > 0): Hertz ellipse of the wheel
    /// (radius r₀ along the rolling direction, straight across) on the rail (straight along,
    /// crown radius across), Kalker's C_ij at its a/b; or the explicit `creep_coefficients`
    /// (f₁₁, f₂₂) and `spin_creep_coefficients` (f₂₃, f₃₃).
    pub fn creep(&self, load: f64) -> Result<Creep, KeyError> {
        if let (Some([f11, f22]), Some([f23, f33])) =
            (self.creep_coefficients, self.spin_creep_coefficients)
        {
            return Ok(Creep {
                f11,
                f22,
                f23,
                f33,
                a: 0.0,
                b: 0.0,
            });
        }
        if !(load.is_finite() && load > 0.0) {
            return Err(KeyError::new(
                "wheel_radius",
                format!("the static wheel load {load} N must be positive to form a contact"),
            ));
        }
        let nu = self.poisson_ratio;
        let e_star = self.young_modulus / (2.0 * (1.0 - nu * nu));
        let (a, b) = hertz_ellipse(
            0.5 / self.wheel_radius,
            0.5 / self.rail_head_radius,
            load,
            e_star,
        );
        let [c11, c22, c23, c33] = kalker_coefficients(a / b).ok_or_else(|| {
            KeyError::new(
                "rail_head_radius",
                format!(
                    "contact ellipse a/b = {:.3} is outside Kalker's table (0.1–10); check \
                     `wheel_radius` and `rail_head_radius` or give `creep_coefficients` and \
                     `spin_creep_coefficients`",
                    a / b
                ),
            )
        })?;
        let g = self.shear_modulus();
        let ab = a * b;
        let gab = g * ab;
        let [f11, f22] = self.creep_coefficients.unwrap_or([gab * c11, gab * c22]);
        let [f23, f33] = self
            .spin_creep_coefficients
            .unwrap_or([gab * ab.sqrt() * c23, gab * ab * c33]);
        Ok(Creep {
            f11,
            f22,
            f23,
            f33,
            a,
            b,
        })
    }

    /// sin δ of the contact angle δ = arctan λ of the straight cone (–).
    pub fn sin_contact_angle(&self) -> f64 {
        self.conicity / (1.0 + self.conicity * self.conicity).sqrt()
    }

    /// Kinematic (Klingel) wavelength of a free wheelset 2π√(r₀ b/λ) (m).
    pub fn klingel_wavelength(&self) -> f64 {
        std::f64::consts::TAU
            * (self.wheel_radius * self.contact_half_distance / self.conicity).sqrt()
    }

    /// Flange forces on the wheelset (N, +y) from the left and right rail: the rail pushes back
    /// with `flange_stiffness` once the wheel's lateral offset from that rail exceeds the
    /// clearance. `y_rel` = (wheelset lateral − rail lateral) for [left, right] (m).
    #[inline]
    pub fn flange_forces(&self, y_rel: [f64; 2]) -> [f64; 2] {
        let d = self.flange_clearance;
        let k = self.flange_stiffness;
        [-k * (y_rel[0] - d).max(0.0), k * (-y_rel[1] - d).max(0.0)]
    }
}

/// What the track gives one wheelset: the two rail heads under it (index 0 left, 1 right), as
/// the sum of the track irregularity and the motion of the support (deck) at the wheelset.
///
/// Rates are total time derivatives seen by the moving wheelset (`V ∂/∂x + ∂/∂t`); the
/// lateral creepage uses only the velocity of the rail material, `support_lateral_velocity`
/// (the deck's ∂y/∂t: irregularity is geometry, it does not move the rail under the wheel).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RailInput {
    /// Lateral position of each rail head (m, positive to the left).
    pub y: [f64; 2],
    /// Vertical position of each rail head (m, up).
    pub z: [f64; 2],
    /// d/dt of `z` (m/s).
    pub z_rate: [f64; 2],
    /// d²/dt² of `z` (m/s²): enters the wheel loads through the wheelset's inertia.
    pub z_acc: [f64; 2],
    /// Lateral velocity of the rail material under the wheelset (m/s), 0 on a rigid track.
    pub support_lateral_velocity: f64,
}

impl RailInput {
    /// Alignment: the lateral position of the rails' centreline (m).
    #[inline]
    pub fn alignment(&self) -> f64 {
        0.5 * (self.y[0] + self.y[1])
    }

    /// Cross-level: left rail minus right rail height (m).
    #[inline]
    pub fn cross_level(&self) -> f64 {
        self.z[0] - self.z[1]
    }
}

/// The linear wheel–rail law of one wheelset under its static axle load (module documentation):
/// the forces on its lateral `y` and yaw `ψ` DOFs, split into what its own motion makes
/// ([`matrices`](Self::matrices), part of the vehicle's K and C) and what the rails impose
/// ([`input_forces`](Self::input_forces)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelsetContact {
    /// Creep coefficients per wheel: f₁₁, f₂₂ (N), f₂₃ (N·m), f₃₃ (N·m²); f₂₃ = f₃₃ = 0 without
    /// spin creep ([`without_spin`](Self::without_spin)).
    pub f11: f64,
    pub f22: f64,
    pub f23: f64,
    pub f33: f64,
    /// Static axle load W (N).
    pub axle_load: f64,
    pub r0: f64,
    pub conicity: f64,
    /// Contact-point half distance b (m).
    pub b: f64,
    /// Static spin creepage magnitude sin δ / r₀ (1/m) of each wheel (left −, right +).
    pub spin0: f64,
    /// Lateral component (W/2) sin δ (N) of each wheel's static normal force on the cone's
    /// tilted contact, inwards on both wheels (left −y, right +y); 0 without spin creep.
    pub normal0: f64,
}

impl WheelsetContact {
    /// The law of `wheel_rail` under the static axle load `axle_load` (N), spin creep included.
    pub fn new(wheel_rail: &WheelRail, axle_load: f64) -> Result<Self, KeyError> {
        let c = wheel_rail.creep(0.5 * axle_load)?;
        Ok(Self {
            f11: c.f11,
            f22: c.f22,
            f23: c.f23,
            f33: c.f33,
            axle_load,
            r0: wheel_rail.wheel_radius,
            conicity: wheel_rail.conicity,
            b: wheel_rail.contact_half_distance,
            spin0: wheel_rail.sin_contact_angle() / wheel_rail.wheel_radius,
            normal0: 0.5 * axle_load * wheel_rail.sin_contact_angle(),
        })
    }

    /// The same law without spin creep (f₂₃ = f₃₃ = 0) and without the static contact-angle
    /// parts of each wheel's Q: every force is then that of the lateral and longitudinal creep
    /// alone, bit for bit the model before spin creep.
    pub fn without_spin(self) -> Self {
        Self {
            f23: 0.0,
            f33: 0.0,
            normal0: 0.0,
            ..self
        }
    }

    /// Stiffness and damping (rows: force on y, moment on ψ; columns: y, ψ) of the contact at
    /// speed `v` (m/s, > 0): the forces are `−K [y, ψ] − C [ẏ, ψ̇]`. K is not symmetric (creep
    /// forces are not conservative): that is what makes hunting possible.
    pub fn matrices(&self, v: f64) -> ([[f64; 2]; 2], [[f64; 2]; 2]) {
        let (f11, f22, f23, b) = (self.f11, self.f22, self.f23, self.b);
        let k = [
            [self.axle_load * self.conicity / b, -2.0 * f22],
            [2.0 * f11 * b * self.conicity / self.r0, 2.0 * f23],
        ];
        let c = [
            [2.0 * f22 / v, 2.0 * f23 / v],
            [-2.0 * f23 / v, 2.0 * f11 * b * b / v + 2.0 * self.f33 / v],
        ];
        (k, c)
    }

    /// The forces the rails impose on (y, ψ) at speed `v`: alignment through the gravitational
    /// stiffness and the rolling-radius difference, cant through gravity, and the support's
    /// lateral velocity through the lateral creepage (with its spin coupling f₂₃ on ψ).
    #[inline]
    pub fn input_forces(&self, v: f64, rail: &RailInput) -> [f64; 2] {
        let ya = rail.alignment();
        let w = self.axle_load;
        let vs = rail.support_lateral_velocity;
        [
            w * (self.conicity * ya - 0.5 * rail.cross_level()) / self.b + 2.0 * self.f22 * vs / v,
            2.0 * self.f11 * self.b * self.conicity * ya / self.r0 - 2.0 * self.f23 * vs / v,
        ]
    }

    /// Lateral force of each rail on its wheel ([left, right], N, +y) without the flange: half
    /// of the lateral creep and gravitational force each (the two wheels' lateral creepages
    /// are equal), that wheel's spin creep force −f₂₃ ξ_sp, whose static parts ±f₂₃ sin δ/r₀
    /// push both wheels outwards, and the lateral part ∓(W/2) sin δ of its static normal force
    /// on the tilted contact, which pulls both inwards. Both static pairs cancel in the sum; per
    /// wheel they leave sin δ (f₂₃/r₀ − W/2) outwards (−0.58 kN for the metro preset: inwards).
    #[inline]
    pub fn lateral_forces_per_wheel(
        &self,
        v: f64,
        y: f64,
        yd: f64,
        psi: f64,
        psid: f64,
        rail: &RailInput,
    ) -> [f64; 2] {
        let dy = y - rail.alignment();
        let creep = -2.0 * self.f22 * ((yd - rail.support_lateral_velocity) / v - psi);
        let gravity = -self.axle_load * (self.conicity * dy + 0.5 * rail.cross_level()) / self.b;
        let half = 0.5 * (creep + gravity);
        let spin = psid / v;
        [
            half - self.f23 * (spin - self.spin0) - self.normal0,
            half - self.f23 * (spin + self.spin0) + self.normal0,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elliptic_integrals_match_known_values() {
        // K(0) = E(0) = π/2; K(0.5) = 1.854074677301372, E(0.5) = 1.350643881047675.
        let (k, e) = elliptic_ke(0.0);
        assert!((k - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!((e - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        let (k, e) = elliptic_ke(0.5);
        assert!((k - 1.854_074_677_301_372).abs() < 1e-13);
        assert!((e - 1.350_643_881_047_675).abs() < 1e-13);
    }

    #[test]
    fn hertz_reduces_to_the_sphere_and_satisfies_its_relations() {
        // Equal curvatures: a = b = (3PR/(4E*))^(1/3) with A = B = 1/(2R).
        let (p, e_star, r) = (70e3, 115e9, 0.4);
        let (a, b) = hertz_ellipse(0.5 / r, 0.5 / r, p, e_star);
        let a0 = (3.0 * p * r / (4.0 * e_star)).cbrt();
        assert!((a / a0 - 1.0).abs() < 1e-12 && (b / a0 - 1.0).abs() < 1e-12);
        // Elliptic case: Johnson's two relations hold, with the major axis along the smaller
        // curvature sum, and the mean pressure gives the load.
        let (ca, cb) = (1.0 / 0.84, 1.0 / 0.6);
        let (a, b) = hertz_ellipse(ca, cb, p, e_star);
        assert!(a > b);
        let m = 1.0 - (b / a).powi(2);
        let (k, e) = elliptic_ke(m);
        let p0 = 3.0 * p / (2.0 * std::f64::consts::PI * a * b);
        let aa = p0 / e_star * b / (m * a * a) * (k - e);
        let bb = p0 / e_star * b / (m * a * a) * (a * a / (b * b) * e - k);
        assert!((aa / ca - 1.0).abs() < 1e-9 && (bb / cb - 1.0).abs() < 1e-9);
        // swapping the curvatures swaps the axes
        let (a2, b2) = hertz_ellipse(cb, ca, p, e_star);
        assert!((a2 - b).abs() < 1e-15 && (b2 - a).abs() < 1e-15);
    }

    #[test]
    fn kalker_table_limits_and_interpolation() {
        // Narrow contact (a/b → 0): C₁₁ → π²/(4(1 − ν)), C₂₂ → π²/4 (Kalker); the table at a/b =
        // 0.1 lies just above these limits.
        let [c11, c22, ..] = kalker_coefficients(0.1).unwrap();
        let pi2 = std::f64::consts::PI.powi(2);
        let (l11, l22) = (pi2 / (4.0 * 0.75), pi2 / 4.0);
        assert!(c11 > l11 && c11 < 1.02 * l11, "{c11} vs {l11}");
        assert!(c22 > l22 && c22 < 1.03 * l22, "{c22} vs {l22}");
        // the circular contact's row of the table
        assert_eq!(kalker_coefficients(1.0), Some([4.12, 3.67, 1.47, 1.19]));
        // at a node the interpolation returns the table entry (to the round-off of 2 − 1/(a/b))
        let c = kalker_coefficients(2.0).unwrap();
        for (x, t) in c.iter().zip([5.10, 4.90, 2.62, 0.819]) {
            assert!((x - t).abs() < 1e-12, "{c:?}");
        }
        let [m11, _, m23, m33] = kalker_coefficients(0.55).unwrap();
        assert!((m11 - 0.5 * (3.62 + 3.72)).abs() < 1e-12);
        assert!((m23 - 0.5 * (0.929 + 1.03)).abs() < 1e-12);
        assert!((m33 - 0.5 * (1.93 + 1.68)).abs() < 1e-12);
        assert!(kalker_coefficients(0.05).is_none() && kalker_coefficients(11.0).is_none());
        // C₁₁, C₂₂, C₂₃ grow and C₃₃ falls as the ellipse lengthens along the rolling direction
        for w in KALKER_C11
            .windows(2)
            .chain(KALKER_C22.windows(2))
            .chain(KALKER_C23.windows(2))
        {
            assert!(w[1] > w[0]);
        }
        assert!(KALKER_C33.windows(2).all(|w| w[1] < w[0]));
    }

    #[test]
    fn default_contact_gives_usual_creep_coefficients() {
        // ≈ 10 MN per wheel for a 60–70 kN wheel load (the usual order for such wheels).
        let w = WheelRail::default();
        let c = w.creep(65e3).unwrap();
        assert!(c.a > c.b && c.a < 0.01 && c.b > 0.003, "{c:?}");
        assert!(
            c.f11 > 5e6 && c.f11 < 2e7 && c.f22 > 5e6 && c.f22 < 2e7,
            "{c:?}"
        );
        // the spin coefficients by hand from the same ellipse and the interpolated table
        let [c11, c22, c23, c33] = kalker_coefficients(c.a / c.b).unwrap();
        let (g, ab) = (w.shear_modulus(), c.a * c.b);
        assert!((c.f11 / (g * ab * c11) - 1.0).abs() < 1e-15);
        assert!((c.f22 / (g * ab * c22) - 1.0).abs() < 1e-15);
        assert!((c.f23 / (g * ab.powf(1.5) * c23) - 1.0).abs() < 1e-14);
        assert!((c.f33 / (g * ab * ab * c33) - 1.0).abs() < 1e-14);
        assert!(WheelRail::default().creep(-1.0).is_err());
    }

    #[test]
    fn creep_overrides_replace_their_own_pair_only() {
        let base = WheelRail::default();
        let c0 = base.creep(57e3).unwrap();
        let w = WheelRail {
            creep_coefficients: Some([1e7, 9e6]),
            ..base.clone()
        };
        let c = w.creep(57e3).unwrap();
        assert_eq!((c.f11, c.f22, c.f23, c.f33), (1e7, 9e6, c0.f23, c0.f33));
        let w = WheelRail {
            spin_creep_coefficients: Some([2e4, 60.0]),
            ..base.clone()
        };
        let c = w.creep(57e3).unwrap();
        assert_eq!((c.f11, c.f22, c.f23, c.f33), (c0.f11, c0.f22, 2e4, 60.0));
        let w = WheelRail {
            creep_coefficients: Some([1e7, 9e6]),
            spin_creep_coefficients: Some([2e4, 60.0]),
            ..base.clone()
        };
        // every coefficient given: no ellipse, any load
        let c = w.creep(-1.0).unwrap();
        assert_eq!(
            (c.f11, c.f22, c.f23, c.f33, c.a),
            (1e7, 9e6, 2e4, 60.0, 0.0)
        );
        let bad = WheelRail {
            spin_creep_coefficients: Some([2e4, -1.0]),
            ..base
        };
        let e = bad.validate_named(&|k| format!("`{k}`")).unwrap_err();
        assert!(e.to_string().contains("spin_creep_coefficients"), "{e}");
    }

    /// Per wheel: F_y = −f₂₂ξ_y − f₂₃ξ_sp and M_z = f₂₃ξ_y − f₃₃ξ_sp with ξ_sp = ψ̇/V ∓ sin δ/r₀,
    /// written out for the two wheels and summed, against the wheelset law.
    #[test]
    fn wheelset_law_is_the_sum_of_the_two_wheels_kalker_forces() {
        let w = WheelRail::default();
        let law = WheelsetContact::new(&w, 114e3).unwrap();
        assert!(law.f23 > 0.0 && law.f33 > 0.0);
        let (v, y, yd, psi, psid) = (20.0, 2e-3, 0.01, 1e-3, 4e-3);
        let rail = RailInput {
            support_lateral_velocity: 3e-3,
            ..RailInput::default()
        };
        let xi_y = (yd - 3e-3) / v - psi;
        let delta = w.conicity.atan();
        let (mut fy, mut mz) = (0.0, 0.0);
        let mut q = [0.0; 2];
        for (side, sign) in [(0, -1.0), (1, 1.0)] {
            let xi_sp = psid / v + sign * delta.sin() / w.wheel_radius;
            let fy_wheel = -law.f22 * xi_y - law.f23 * xi_sp;
            fy += fy_wheel;
            mz += law.f23 * xi_y - law.f33 * xi_sp;
            // the gravitational stiffness shares its force equally; the static normal force
            // on the tilted contact pulls each wheel inwards by (W/2) sin δ
            q[side] = fy_wheel - 0.5 * law.axle_load * law.conicity * y / law.b
                + sign * 0.5 * law.axle_load * delta.sin();
            // longitudinal creep F_x = −f₁₁ξ_x at y = ±b, ξ_x = ∓(λy/r₀ + bψ̇/V): M_z = −y F_x
            let xi_x = sign * (w.conicity * y / w.wheel_radius + law.b * psid / v);
            mz -= -sign * law.b * (-law.f11 * xi_x);
        }
        fy -= law.axle_load * law.conicity * y / law.b;
        let (k, c) = law.matrices(v);
        let inp = law.input_forces(v, &rail);
        let lib = [
            -(k[0][0] * y + k[0][1] * psi + c[0][0] * yd + c[0][1] * psid) + inp[0],
            -(k[1][0] * y + k[1][1] * psi + c[1][0] * yd + c[1][1] * psid) + inp[1],
        ];
        assert!((lib[0] - fy).abs() < 1e-9 * fy.abs(), "{lib:?} vs {fy}");
        assert!((lib[1] - mz).abs() < 1e-9 * mz.abs(), "{lib:?} vs {mz}");
        let per_wheel = law.lateral_forces_per_wheel(v, y, yd, psi, psid, &rail);
        for s in 0..2 {
            assert!(
                (per_wheel[s] - q[s]).abs() < 1e-9 * q[s].abs(),
                "{per_wheel:?} vs {q:?}"
            );
        }
        // the static spin forces point outwards, the normal forces' lateral parts inwards; both
        // pairs cancel in the sum (the metro preset: net inwards)
        let still = law.lateral_forces_per_wheel(v, 0.0, 0.0, 0.0, 0.0, &RailInput::default());
        let net = delta.sin() * (law.f23 / w.wheel_radius - 0.5 * law.axle_load);
        assert!(net < 0.0 && (still[0] + still[1]).abs() < 1e-9);
        assert!((still[0] - net).abs() < 1e-9 && (still[1] + net).abs() < 1e-9);
        // without spin the forces are the lateral creep alone
        let off = law.without_spin();
        let (k0, c0) = off.matrices(v);
        assert_eq!((k0[1][1], c0[0][1], c0[1][0]), (0.0, 0.0, 0.0));
        assert_eq!(c0[1][1], 2.0 * law.f11 * law.b * law.b / v);
    }

    #[test]
    fn flange_spring_acts_beyond_the_clearance_only() {
        let w = WheelRail::default();
        assert_eq!(w.flange_forces([0.005, 0.005]), [0.0, 0.0]);
        let f = w.flange_forces([0.010, 0.010]);
        assert!((f[0] + 14.6e6 * 0.001).abs() < 1e-6 && f[1] == 0.0);
        let f = w.flange_forces([-0.012, -0.012]);
        assert!(f[0] == 0.0 && (f[1] - 14.6e6 * 0.003).abs() < 1e-6);
    }
}

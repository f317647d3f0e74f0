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
//! Creep (Kalker's linear theory; spin neglected, see `docs/rail.md`): per wheel `F_x = −f₁₁ ξ_x`,
//! `F_y = −f₂₂ ξ_y`, `f₁₁ = G a b C₁₁`, `f₂₂ = G a b C₂₂`, with a (rolling direction) and b
//! (lateral) the semi-axes of the Hertz ellipse under the static wheel load and C₁₁, C₂₂ from
//! Kalker's table (ν = 0.25). The creepages at speed V are `ξ_x = ∓(λΔy/r₀ + b ψ̇/V)` (left/right)
//! and `ξ_y = (ẏ_w − v_s)/V − ψ` (v_s the lateral velocity of the rail material, i.e. of the
//! deck), so on one wheelset
//!
//! `F_y = −2f₂₂ (ẏ_w − v_s)/V + 2f₂₂ ψ − W (λΔy + c/2)/b + flange`,
//! `M_z = −2f₁₁ b (λΔy/r₀ + b ψ̇/V)`.

use serde::{Deserialize, Serialize};

use crate::shared::error::{positive, KeyError, Names};

/// Kalker's creep coefficients C₁₁ and C₂₂ for Poisson's ratio 0.25 (Kalker 1967, as reproduced
/// in Garg & Dukkipati 1984, Table 5.1), at x = a/b for a/b ≤ 1 (x = 0.1 … 1.0) and x = 2 − b/a
/// for a/b > 1 (x = 1.1 … 1.9, i.e. b/a = 0.9 … 0.1); a along the rolling direction.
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

/// Kalker's C₁₁, C₂₂ (ν = 0.25) at the semi-axis ratio a/b (a rolling direction), linearly
/// interpolated in the table's coordinate; `None` outside 0.1 ≤ a/b ≤ 10.
pub fn kalker_c11_c22(a_over_b: f64) -> Option<(f64, f64)> {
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
    Some((lerp(&KALKER_C11), lerp(&KALKER_C22)))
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
        }
    }
}

/// The linear creep coefficients of one wheel and the ellipse they come from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Creep {
    /// Longitudinal and lateral creep coefficients (N).
    pub f11: f64,
    pub f22: f64,
    /// Contact ellipse semi-axes (m), a along the rolling direction; 0 when given explicitly.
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
        Ok(())
    }

    /// Shear modulus G = E / (2(1 + ν)) (Pa).
    pub fn shear_modulus(&self) -> f64 {
        self.young_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }

    /// Creep coefficients under the wheel load `load` (N, > 0): Hertz ellipse of the wheel
    /// (radius r₀ along the rolling direction, straight across) on the rail (straight along,
    /// crown radius across), Kalker's C₁₁, C₂₂ at its a/b; or the explicit `creep_coefficients`.
    pub fn creep(&self, load: f64) -> Result<Creep, KeyError> {
        if let Some([f11, f22]) = self.creep_coefficients {
            return Ok(Creep {
                f11,
                f22,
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
        let (c11, c22) = kalker_c11_c22(a / b).ok_or_else(|| {
            KeyError::new(
                "rail_head_radius",
                format!(
                    "contact ellipse a/b = {:.3} is outside Kalker's table (0.1–10); check \
                     `wheel_radius` and `rail_head_radius` or give `creep_coefficients`",
                    a / b
                ),
            )
        })?;
        let gab = self.shear_modulus() * a * b;
        Ok(Creep {
            f11: gab * c11,
            f22: gab * c22,
            a,
            b,
        })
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
    /// Creep coefficients per wheel (N).
    pub f11: f64,
    pub f22: f64,
    /// Static axle load W (N).
    pub axle_load: f64,
    pub r0: f64,
    pub conicity: f64,
    /// Contact-point half distance b (m).
    pub b: f64,
}

impl WheelsetContact {
    /// The law of `wheel_rail` under the static axle load `axle_load` (N).
    pub fn new(wheel_rail: &WheelRail, axle_load: f64) -> Result<Self, KeyError> {
        let c = wheel_rail.creep(0.5 * axle_load)?;
        Ok(Self {
            f11: c.f11,
            f22: c.f22,
            axle_load,
            r0: wheel_rail.wheel_radius,
            conicity: wheel_rail.conicity,
            b: wheel_rail.contact_half_distance,
        })
    }

    /// Stiffness and damping (rows: force on y, moment on ψ; columns: y, ψ) of the contact at
    /// speed `v` (m/s, > 0): the forces are `−K [y, ψ] − C [ẏ, ψ̇]`. K is not symmetric (creep
    /// forces are not conservative): that is what makes hunting possible.
    pub fn matrices(&self, v: f64) -> ([[f64; 2]; 2], [[f64; 2]; 2]) {
        let (f11, f22, b) = (self.f11, self.f22, self.b);
        let k = [
            [self.axle_load * self.conicity / b, -2.0 * f22],
            [2.0 * f11 * b * self.conicity / self.r0, 0.0],
        ];
        let c = [[2.0 * f22 / v, 0.0], [0.0, 2.0 * f11 * b * b / v]];
        (k, c)
    }

    /// The forces the rails impose on (y, ψ) at speed `v`: alignment through the gravitational
    /// stiffness and the rolling-radius difference, cant through gravity, and the support's
    /// lateral velocity through the lateral creepage.
    #[inline]
    pub fn input_forces(&self, v: f64, rail: &RailInput) -> [f64; 2] {
        let ya = rail.alignment();
        let w = self.axle_load;
        [
            w * (self.conicity * ya - 0.5 * rail.cross_level()) / self.b
                + 2.0 * self.f22 * rail.support_lateral_velocity / v,
            2.0 * self.f11 * self.b * self.conicity * ya / self.r0,
        ]
    }

    /// Lateral force of each rail on its wheel (N, +y) without the flange: half of
    /// the creep and gravitational force each (the two wheels' creepages are equal).
    #[inline]
    pub fn lateral_force_per_wheel(
        &self,
        v: f64,
        y: f64,
        yd: f64,
        psi: f64,
        rail: &RailInput,
    ) -> f64 {
        let dy = y - rail.alignment();
        let creep = -2.0 * self.f22 * ((yd - rail.support_lateral_velocity) / v - psi);
        let gravity = -self.axle_load * (self.conicity * dy + 0.5 * rail.cross_level()) / self.b;
        0.5 * (creep + gravity)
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
        let (c11, c22) = kalker_c11_c22(0.1).unwrap();
        let pi2 = std::f64::consts::PI.powi(2);
        let (l11, l22) = (pi2 / (4.0 * 0.75), pi2 / 4.0);
        assert!(c11 > l11 && c11 < 1.02 * l11, "{c11} vs {l11}");
        assert!(c22 > l22 && c22 < 1.03 * l22, "{c22} vs {l22}");
        assert_eq!(kalker_c11_c22(1.0), Some((4.12, 3.67)));
        // at a node the interpolation returns the table entry (to the round-off of 2 − 1/(a/b))
        let (c11, c22) = kalker_c11_c22(2.0).unwrap();
        assert!((c11 - 5.10).abs() < 1e-12 && (c22 - 4.90).abs() < 1e-12);
        let (m11, _) = kalker_c11_c22(0.55).unwrap();
        assert!((m11 - 0.5 * (3.62 + 3.72)).abs() < 1e-12);
        assert!(kalker_c11_c22(0.05).is_none() && kalker_c11_c22(11.0).is_none());
        for w in KALKER_C11.windows(2).chain(KALKER_C22.windows(2)) {
            assert!(w[1] > w[0]);
        }
    }

    #[test]
    fn default_contact_gives_usual_creep_coefficients() {
        // ≈ 10 MN per wheel for a 60–70 kN wheel load (the usual order for such wheels).
        let c = WheelRail::default().creep(65e3).unwrap();
        assert!(c.a > c.b && c.a < 0.01 && c.b > 0.003, "{c:?}");
        assert!(
            c.f11 > 5e6 && c.f11 < 2e7 && c.f22 > 5e6 && c.f22 < 2e7,
            "{c:?}"
        );
        assert!(WheelRail::default().creep(-1.0).is_err());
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

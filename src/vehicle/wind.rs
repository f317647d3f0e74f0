//! Quasi-steady wind loads on a road vehicle (docs/vehicles.md): the relative wind in vehicle
//! axes, aerodynamic coefficient sets against the yaw angle, the generalised forces on the 3-D
//! truck's body DOFs, and the deck-interference factor table R_ij(α) of seed 000 (a data type with
//! its local correction rule; coupling it into the deck forces is the deck-wind code's job).
//!
//! Conventions (stated once; the vehicle axes of [`crate::vehicle`]):
//! - Vehicle axes: x forward, y to the vehicle's left (= dir·Y for travel towards dir·X), z up.
//! - Relative wind (air velocity relative to the vehicle, in vehicle axes): `ux` is the component
//!   coming from the front (V in still air), `uy` the component blowing towards +y, `uz` up.
//!   V_r² = ux² + uy² + uz², yaw ψ = atan2(√(uy² + uz²), ux) (seed 000 eq. 2b; atan(U/V) in a
//!   pure crosswind), vertical angle β_w = atan(uz/uy) (eq. 2c).
//! - Coefficients are positive as follows, whatever side the wind comes from: C_S pushes
//!   downwind, C_L lifts, C_R rolls the vehicle towards leeward about the road-level axis under
//!   the centre of gravity, C_P pitches nose-up, C_Y turns the nose downwind. Forces are
//!   q·A·C, moments q·A·l·C with q = ½ρV_r², A the reference area and l the moment length
//!   (`h_ref`, or the vehicle length as seed 000 uses).
//! - Loads in vehicle axes, moments about the point on the road under the centre of gravity:
//!   F_y = σ q A C_S, F_z = q A C_L, M_x = −σ q A l C_R, M_y = q A l C_P, M_z = σ q A l C_Y with
//!   σ = sign(uy). No longitudinal force (no longitudinal DOF) and nothing on unsprung masses.

use serde::{Deserialize, Serialize};

use crate::shared::error::KeyError;

/// The relative wind seen by a vehicle, in vehicle axes (m/s) and its angles (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelativeWind {
    /// Component coming from the front (m/s).
    pub ux: f64,
    /// Component blowing towards the vehicle's left (+y, m/s).
    pub uy: f64,
    /// Upward component (m/s).
    pub uz: f64,
}

impl RelativeWind {
    /// A vehicle at speed `v` (m/s, > 0) travelling towards `dir`·X (dir = ±1) in a wind whose
    /// horizontal part blows towards `s_w`·Y (s_w = ±1) at `u_total` (mean plus along-wind
    /// turbulence, m/s), with vertical turbulence `w` (m/s, up), minus the body's own lateral and
    /// vertical velocities (vehicle axes, m/s; 0 for the quasi-static form).
    pub fn crosswind(
        v: f64,
        dir: f64,
        s_w: f64,
        u_total: f64,
        w: f64,
        body_vy: f64,
        body_vz: f64,
    ) -> Self {
        Self {
            ux: v,
            uy: dir * s_w * u_total - body_vy,
            uz: w - body_vz,
        }
    }

    /// A vehicle at speed `v` in a horizontal wind of speed `u` coming from the angle `beta`
    /// (rad) measured from the vehicle's heading towards its right: β = 0 is a head wind, β = π/2
    /// a crosswind from the right (blowing towards +y). V_r² = V² + U² + 2VU cos β and
    /// tan ψ = U sin β / (V + U cos β) (docs/vehicles.md, check B-1).
    pub fn at_angle(v: f64, u: f64, beta: f64) -> Self {
        Self {
            ux: v + u * beta.cos(),
            uy: u * beta.sin(),
            uz: 0.0,
        }
    }

    /// V_r² (m²/s²).
    #[inline]
    pub fn speed2(&self) -> f64 {
        self.ux * self.ux + self.uy * self.uy + self.uz * self.uz
    }

    /// Yaw angle ψ ∈ [0, π] (rad).
    #[inline]
    pub fn yaw(&self) -> f64 {
        self.uy.hypot(self.uz).atan2(self.ux)
    }

    /// Vertical angle β_w = atan(uz/uy) (rad); 0 without lateral wind.
    #[inline]
    pub fn vertical_angle(&self) -> f64 {
        if self.uy == 0.0 {
            0.0
        } else {
            (self.uz / self.uy).atan()
        }
    }

    /// +1 when the wind blows towards +y, −1 towards −y, 0 without lateral wind.
    #[inline]
    pub fn side(&self) -> f64 {
        if self.uy > 0.0 {
            1.0
        } else if self.uy < 0.0 {
            -1.0
        } else {
            0.0
        }
    }
}

/// The five load coefficients at one yaw angle (side, lift, roll, pitch, yaw).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Coefficients {
    pub cs: f64,
    pub cl: f64,
    pub cr: f64,
    pub cp: f64,
    pub cy: f64,
}

impl Coefficients {
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Self {
            cs: f(self.cs),
            cl: f(self.cl),
            cr: f(self.cr),
            cp: f(self.cp),
            cy: f(self.cy),
        }
    }
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Self {
            cs: f(self.cs, o.cs),
            cl: f(self.cl, o.cl),
            cr: f(self.cr, o.cr),
            cp: f(self.cp, o.cp),
            cy: f(self.cy, o.cy),
        }
    }
}

/// Coefficients tabulated against the yaw angle, linearly interpolated. Above the last angle (if
/// it is below 180°) the table is mirrored about 90°: ψ → 180° − ψ with C_P and C_Y changing sign
/// (a body symmetric front to rear).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoefficientTable {
    /// Yaw angles (degrees, increasing, from 0).
    pub psi_deg: Vec<f64>,
    pub cs: Vec<f64>,
    pub cl: Vec<f64>,
    pub cr: Vec<f64>,
    #[serde(default)]
    pub cp: Vec<f64>,
    #[serde(default)]
    pub cy: Vec<f64>,
    /// Drag (not applied: no longitudinal DOF); accepted so that measured tables load whole.
    #[serde(default)]
    pub cd: Vec<f64>,
}

impl CoefficientTable {
    /// Checks lengths and the angle grid; the message names the column.
    pub fn validate(&self) -> Result<(), KeyError> {
        let n = self.psi_deg.len();
        let psi = |m: String| Err(KeyError::new("psi_deg", m));
        if n < 2 {
            return psi("`psi_deg` needs at least two yaw angles (degrees)".into());
        }
        if self.psi_deg[0] != 0.0 {
            return psi(format!(
                "`psi_deg` must start at 0°, got {}",
                self.psi_deg[0]
            ));
        }
        if self.psi_deg.windows(2).any(|w| !(w[1] > w[0])) || !(self.psi_deg[n - 1] <= 180.0) {
            return psi("`psi_deg` must increase strictly and end at or below 180°".into());
        }
        if self.psi_deg[n - 1] < 90.0 {
            return psi(
                "`psi_deg` must reach at least 90° (the table is mirrored above its last angle)"
                    .into(),
            );
        }
        for (name, col, optional) in [
            ("cs", &self.cs, false),
            ("cl", &self.cl, false),
            ("cr", &self.cr, false),
            ("cp", &self.cp, true),
            ("cy", &self.cy, true),
            ("cd", &self.cd, true),
        ] {
            if col.is_empty() && optional {
                continue;
            }
            if col.len() != n {
                return Err(KeyError::new(
                    name,
                    format!("`{name}` has {} values, `psi_deg` has {n}", col.len()),
                ));
            }
            if col.iter().any(|v| !v.is_finite()) {
                return Err(KeyError::new(
                    name,
                    format!("`{name}` has a non-finite value"),
                ));
            }
        }
        Ok(())
    }

    fn column(col: &[f64], k: usize, t: f64) -> f64 {
        if col.is_empty() {
            0.0
        } else {
            col[k] + t * (col[k + 1] - col[k])
        }
    }

    fn at_deg(&self, psi: f64) -> Coefficients {
        let last = *self.psi_deg.last().unwrap();
        let (psi, mirror) = if psi > last {
            (180.0 - psi, -1.0)
        } else {
            (psi, 1.0)
        };
        let psi = psi.clamp(0.0, last);
        let k = self
            .psi_deg
            .partition_point(|&p| p <= psi)
            .clamp(1, self.psi_deg.len() - 1)
            - 1;
        let t = (psi - self.psi_deg[k]) / (self.psi_deg[k + 1] - self.psi_deg[k]);
        Coefficients {
            cs: Self::column(&self.cs, k, t),
            cl: Self::column(&self.cl, k, t),
            cr: Self::column(&self.cr, k, t),
            cp: mirror * Self::column(&self.cp, k, t),
            cy: mirror * Self::column(&self.cy, k, t),
        }
    }
}

/// Seed 000 eq. 3: C_i(ψ) = c₀ + c₁ψ + c₂ψ² + c₃ψ³ with ψ in rad (the seed prints no values).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoefficientPolynomials {
    pub cs: [f64; 4],
    pub cl: [f64; 4],
    pub cr: [f64; 4],
    #[serde(default)]
    pub cp: [f64; 4],
    #[serde(default)]
    pub cy: [f64; 4],
}

fn cubic(c: &[f64; 4], x: f64) -> f64 {
    c[0] + x * (c[1] + x * (c[2] + x * c[3]))
}

fn cubic_slope(c: &[f64; 4], x: f64) -> f64 {
    c[1] + x * (2.0 * c[2] + x * 3.0 * c[3])
}

/// Where a vehicle class's coefficients come from.
#[derive(Debug, Clone, PartialEq)]
pub enum CoefficientSet {
    /// The built-in placeholder "T1" (docs/vehicles.md), **not measured**, for tests and examples:
    /// C_S = 3 sin ψ, C_L = 0.3 + 0.5 sin²ψ, C_R = 4 sin ψ, C_P = C_Y = 0.
    T1,
    Table(CoefficientTable),
    Polynomials(CoefficientPolynomials),
}

impl CoefficientSet {
    /// The built-in sets by name.
    pub fn builtin(name: &str) -> Option<Self> {
        (name == "T1").then_some(Self::T1)
    }

    /// Coefficients at yaw ψ (rad, in [0, π]).
    pub fn at(&self, psi: f64) -> Coefficients {
        match self {
            Self::T1 => {
                let s = psi.sin();
                Coefficients {
                    cs: 3.0 * s,
                    cl: 0.3 + 0.5 * s * s,
                    cr: 4.0 * s,
                    cp: 0.0,
                    cy: 0.0,
                }
            }
            Self::Table(t) => t.at_deg(psi.to_degrees()),
            Self::Polynomials(p) => Coefficients {
                cs: cubic(&p.cs, psi),
                cl: cubic(&p.cl, psi),
                cr: cubic(&p.cr, psi),
                cp: cubic(&p.cp, psi),
                cy: cubic(&p.cy, psi),
            },
        }
    }

    /// dC/dψ (per rad): analytic for T1 and the polynomials, a central difference of the
    /// interpolant (±0.5°) for a table.
    pub fn slope(&self, psi: f64) -> Coefficients {
        match self {
            Self::T1 => {
                let (s, c) = psi.sin_cos();
                Coefficients {
                    cs: 3.0 * c,
                    cl: s * c,
                    cr: 4.0 * c,
                    cp: 0.0,
                    cy: 0.0,
                }
            }
            Self::Table(_) => {
                let h = 0.5f64.to_radians();
                let (lo, hi) = ((psi - h).max(0.0), (psi + h).min(std::f64::consts::PI));
                self.at(hi).zip(self.at(lo), |a, b| (a - b) / (hi - lo))
            }
            Self::Polynomials(p) => Coefficients {
                cs: cubic_slope(&p.cs, psi),
                cl: cubic_slope(&p.cl, psi),
                cr: cubic_slope(&p.cr, psi),
                cp: cubic_slope(&p.cp, psi),
                cy: cubic_slope(&p.cy, psi),
            },
        }
    }
}

/// Wind loads on the body in vehicle axes; moments about the road point under the centre of
/// gravity (N, N·m; signs in the module documentation).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BodyLoads {
    pub fy: f64,
    pub fz: f64,
    /// Rolling moment about the road-level x axis under the centre of gravity (right-handed).
    pub mx_road: f64,
    /// Pitching moment, positive nose-up.
    pub my: f64,
    /// Yawing moment, positive turning left (right-handed about z).
    pub mz: f64,
}

impl BodyLoads {
    /// Rolling moment about the centre of gravity at `cg_height` (m) above the road:
    /// M_x + h_cg F_y.
    #[inline]
    pub fn roll_about_cg(&self, cg_height: f64) -> f64 {
        self.mx_road + cg_height * self.fy
    }

    /// Every load times `f` (a wake factor).
    pub fn scaled(&self, f: f64) -> Self {
        Self {
            fy: f * self.fy,
            fz: f * self.fz,
            mx_road: f * self.mx_road,
            my: f * self.my,
            mz: f * self.mz,
        }
    }
}

/// A vehicle class's aerodynamics: coefficients, reference area and moment length.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleAero {
    pub coefficients: CoefficientSet,
    /// Reference area A (m²).
    pub area: f64,
    /// Moment reference length l (m): h_ref, or the vehicle length (seed 000).
    pub moment_length: f64,
    /// Air density ρ (kg/m³).
    pub air_density: f64,
    /// Multiplier on every coefficient (lane factor: deck speed-up, shielding, wind screens).
    pub factor: f64,
    /// Seed 000's attitude form C(ψ) + C′(ψ)·β_w instead of C(ψ).
    pub vertical_slopes: bool,
}

impl VehicleAero {
    /// Coefficients at the relative wind (with the attitude term if enabled), times the factor.
    pub fn coefficients_at(&self, rw: &RelativeWind) -> Coefficients {
        let psi = rw.yaw();
        let mut c = self.coefficients.at(psi);
        if self.vertical_slopes {
            let b = rw.vertical_angle();
            c = c.zip(self.coefficients.slope(psi), |a, d| a + d * b);
        }
        if self.factor != 1.0 {
            c = c.map(|v| v * self.factor);
        }
        c
    }

    /// The body loads of the relative wind.
    pub fn loads(&self, rw: &RelativeWind) -> BodyLoads {
        let c = self.coefficients_at(rw);
        let qa = 0.5 * self.air_density * rw.speed2() * self.area;
        let (l, side) = (self.moment_length, rw.side());
        BodyLoads {
            fy: side * qa * c.cs,
            fz: qa * c.cl,
            mx_road: -side * qa * l * c.cr,
            my: qa * l * c.cp,
            mz: side * qa * l * c.cy,
        }
    }
}

/// The body DOFs of a vehicle model that receive wind loads, and the height of its centre of
/// gravity. Only the 3-D truck has them all; a model without a lateral DOF takes lift alone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyDofs {
    pub z: Option<usize>,
    pub y: Option<usize>,
    pub roll: Option<usize>,
    pub pitch: Option<usize>,
    pub yaw: Option<usize>,
    /// Height of the centre of gravity above the road (m).
    pub cg_height: f64,
}

impl BodyDofs {
    /// The DOFs named `body_z`, `body_y`, `body_roll`, `body_pitch`, `body_yaw` of `model`.
    pub fn of(model: &super::VehicleModel, cg_height: f64) -> Self {
        let find = |n: &str| model.dof_names.iter().position(|d| d == n);
        Self {
            z: find("body_z"),
            y: find("body_y"),
            roll: find("body_roll"),
            pitch: find("body_pitch"),
            yaw: find("body_yaw"),
            cg_height,
        }
    }

    /// Adds the generalised forces of `l` to the model's force vector: body_z ← F_z,
    /// body_y ← F_y, body_roll ← M_x + h_cg F_y (about the centre of gravity), body_pitch ← M_y,
    /// body_yaw ← M_z (the DOF signs of the 3-D truck are those of the vehicle axes).
    pub fn add(&self, l: &BodyLoads, force: &mut [f64]) {
        let roll = l.roll_about_cg(self.cg_height);
        for (dof, v) in [
            (self.z, l.fz),
            (self.y, l.fy),
            (self.roll, roll),
            (self.pitch, l.my),
            (self.yaw, l.mz),
        ] {
            if let Some(d) = dof {
                force[d] += v;
            }
        }
    }
}

/// Number of deck segments of seed 000's interference model (j = −10 … 10, each L_v/3 long).
pub const INTERFERENCE_SEGMENTS: usize = 21;

/// Seed 000's deck-interference factors (eq. 6–10): for each deck segment j = −10 … 10 around a
/// vehicle (segment j centred at x_c + j·L_v/3 along +X, x_c the vehicle's mid-length, so j = −1,
/// 0, 1 lie under it) and each deck force (drag, lift, moment), R_j(α) = c₀ + c₁α + c₂α² with α
/// the vehicle's relative yaw angle (rad). The deck's static plus buffeting force F of a station
/// in segment j becomes R·F (ΔF = (R − 1)·F); flutter derivatives are unchanged. Outside the 21
/// segments, or with R = 1, F is returned unchanged (bit for bit).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeckInterference {
    pub drag: Vec<[f64; 3]>,
    pub lift: Vec<[f64; 3]>,
    pub moment: Vec<[f64; 3]>,
}

impl DeckInterference {
    /// Every factor 1 (no interference).
    pub fn neutral() -> Self {
        let one = vec![[1.0, 0.0, 0.0]; INTERFERENCE_SEGMENTS];
        Self {
            drag: one.clone(),
            lift: one.clone(),
            moment: one,
        }
    }

    /// Checks that each force has 21 finite segment polynomials.
    pub fn validate(&self) -> Result<(), KeyError> {
        for (name, v) in [
            ("drag", &self.drag),
            ("lift", &self.lift),
            ("moment", &self.moment),
        ] {
            if v.len() != INTERFERENCE_SEGMENTS {
                return Err(KeyError::new(name, format!(
                    "`{name}` has {} segments; seed 000's model has {INTERFERENCE_SEGMENTS} (j = -10 … 10), each [c0, c1, c2]",
                    v.len()
                )));
            }
            if v.iter().flatten().any(|c| !c.is_finite()) {
                return Err(KeyError::new(
                    name,
                    format!("`{name}` has a non-finite coefficient"),
                ));
            }
        }
        Ok(())
    }

    /// The factors (drag, lift, moment) of segment j at relative yaw α (rad).
    pub fn factors(&self, j: i32, alpha: f64) -> [f64; 3] {
        let k = (j + 10) as usize;
        let r = |c: &[f64; 3]| c[0] + alpha * (c[1] + alpha * c[2]);
        [r(&self.drag[k]), r(&self.lift[k]), r(&self.moment[k])]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t1() -> VehicleAero {
        VehicleAero {
            coefficients: CoefficientSet::T1,
            area: 10.5,
            moment_length: 1.5,
            air_density: 1.225,
            factor: 1.0,
            vertical_slopes: false,
        }
    }

    #[test]
    fn t1_roll_about_the_cg_is_the_reference_value() {
        // docs/vehicles.md: with h_cg = h_ref = 1.5 m, M_cg = −σ·½ρV_r²A·1.5·sin ψ
        let rw = RelativeWind::crosswind(25.0, 1.0, 1.0, 15.0, 0.0, 0.0, 0.0);
        let l = t1().loads(&rw);
        let q = 0.5 * 1.225 * rw.speed2() * 10.5;
        let expect = -q * 1.5 * rw.yaw().sin();
        assert!((l.roll_about_cg(1.5) - expect).abs() < 1e-9 * q);
    }

    #[test]
    fn table_interpolates_and_mirrors() {
        let t = CoefficientTable {
            psi_deg: vec![0.0, 45.0, 90.0],
            cs: vec![0.0, 2.0, 3.0],
            cl: vec![0.3, 0.5, 0.8],
            cr: vec![0.0, 2.5, 4.0],
            cp: vec![0.0, 0.2, 0.1],
            cy: vec![0.0, 0.4, 0.0],
            cd: vec![],
        };
        t.validate().unwrap();
        let s = CoefficientSet::Table(t);
        let c = s.at(22.5f64.to_radians());
        assert!((c.cs - 1.0).abs() < 1e-12 && (c.cl - 0.4).abs() < 1e-12);
        let m = s.at(135f64.to_radians());
        let d = s.at(45f64.to_radians());
        assert!(
            (m.cs - d.cs).abs() < 1e-12
                && (m.cp + d.cp).abs() < 1e-12
                && (m.cy + d.cy).abs() < 1e-12
        );
    }

    #[test]
    fn uniform_interference_is_a_local_coefficient_increase() {
        // R = 1.1 on all 21 segments: every segment's factors are 1.1 at any yaw, i.e. the deck
        // coefficients raised by 10 % under the vehicle (the load hook multiplies by them)
        let k = [1.1, 0.0, 0.0];
        let r = DeckInterference {
            drag: vec![k; INTERFERENCE_SEGMENTS],
            lift: vec![k; INTERFERENCE_SEGMENTS],
            moment: vec![k; INTERFERENCE_SEGMENTS],
        };
        for j in -10..=10 {
            assert_eq!(r.factors(j, 0.4), [1.1, 1.1, 1.1]);
        }
        // a yaw-dependent factor: c0 + α(c1 + α c2)
        let q = DeckInterference {
            drag: vec![[1.0, 0.5, -0.25]; INTERFERENCE_SEGMENTS],
            ..r
        };
        assert!((q.factors(3, 0.4)[0] - (1.0 + 0.4 * (0.5 - 0.4 * 0.25))).abs() < 1e-15);
    }

    #[test]
    fn lane_factor_scales_every_load() {
        let rw = RelativeWind::crosswind(20.0, -1.0, 1.0, 12.0, 1.0, 0.0, 0.0);
        let (a, b) = (
            t1(),
            VehicleAero {
                factor: 0.9,
                ..t1()
            },
        );
        let (la, lb) = (a.loads(&rw), b.loads(&rw));
        for (x, y) in [(la.fy, lb.fy), (la.fz, lb.fz), (la.mx_road, lb.mx_road)] {
            assert!((0.9 * x - y).abs() <= 1e-12 * x.abs());
        }
    }

    #[test]
    fn neutral_interference_changes_nothing() {
        let r = DeckInterference::neutral();
        r.validate().unwrap();
        for j in -10..=10 {
            assert_eq!(r.factors(j, 0.3), [1.0, 1.0, 1.0]);
        }
    }
}

//! Quasi-static accident wind speeds of a road vehicle (docs/vehicles.md, check B-1):
//! - overturning about the leeward wheel line when the wind's moment about it,
//!   q·A·(l·C_R(ψ) + (b/2)·C_L(ψ)), reaches the restoring moment W·b/2;
//! - side-slip when the side force q·A·C_S(ψ) reaches μ·(W − q·A·C_L(ψ));
//!
//! with q = ½ρV_r², V_r² = V² + U² + 2VU cos β, tan ψ = U sin β / (V + U cos β) (β = 90° a
//! crosswind) — [`RelativeWind::at_angle`]. The critical wind U is the smallest U ≥ 0 at which the
//! margin changes sign, found by a scan in steps of [`SCAN_STEP_MPS`] and bisection to 1e-10 m/s.

use super::wind::{RelativeWind, VehicleAero};

/// Scan step of the critical-wind search (m/s).
pub const SCAN_STEP_MPS: f64 = 0.25;

/// A vehicle for the quasi-static accident analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct AccidentVehicle {
    pub name: String,
    pub aero: VehicleAero,
    /// Weight W (N).
    pub weight: f64,
    /// Track b between the wheel lines (m).
    pub track: f64,
}

impl AccidentVehicle {
    /// Overturning margin (N·m): wind moment about the leeward wheel line minus W·b/2; ≥ 0 means
    /// the windward wheels are unloaded.
    pub fn overturn_margin(&self, v: f64, u: f64, beta: f64) -> f64 {
        let rw = RelativeWind::at_angle(v, u, beta);
        let c = self.aero.coefficients_at(&rw);
        let qa = 0.5 * self.aero.air_density * rw.speed2() * self.aero.area;
        qa * (self.aero.moment_length * c.cr + 0.5 * self.track * c.cl)
            - 0.5 * self.weight * self.track
    }

    /// Side-slip margin (N): side force minus μ times the remaining wheel load.
    pub fn sideslip_margin(&self, v: f64, u: f64, beta: f64, friction: f64) -> f64 {
        let rw = RelativeWind::at_angle(v, u, beta);
        let c = self.aero.coefficients_at(&rw);
        let qa = 0.5 * self.aero.air_density * rw.speed2() * self.aero.area;
        qa * c.cs - friction * (self.weight - qa * c.cl)
    }

    /// Critical overturning wind (m/s) at vehicle speed `v` (m/s) and wind angle `beta` (rad);
    /// None when the margin stays negative up to `u_max`.
    pub fn overturn_wind(&self, v: f64, beta: f64, u_max: f64) -> Option<f64> {
        first_root(|u| self.overturn_margin(v, u, beta), u_max)
    }

    /// Critical side-slip wind (m/s) at friction coefficient `friction`.
    pub fn sideslip_wind(&self, v: f64, beta: f64, friction: f64, u_max: f64) -> Option<f64> {
        first_root(|u| self.sideslip_margin(v, u, beta, friction), u_max)
    }
}

/// The smallest U in [0, u_max] where `f` turns from negative to ≥ 0 (0 if f(0) ≥ 0).
fn first_root(f: impl Fn(f64) -> f64, u_max: f64) -> Option<f64> {
    let mut a = 0.0;
    if f(a) >= 0.0 {
        return Some(0.0);
    }
    while a < u_max {
        let b = (a + SCAN_STEP_MPS).min(u_max);
        let fb = f(b);
        if fb >= 0.0 {
            let (mut lo, mut hi) = (a, b);
            while hi - lo > 1e-10 {
                let m = 0.5 * (lo + hi);
                if f(m) >= 0.0 {
                    hi = m;
                } else {
                    lo = m;
                }
            }
            return Some(0.5 * (lo + hi));
        }
        a = b;
    }
    None
}

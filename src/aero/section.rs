//! The deck section per unit length: geometry, air density and the quasi-steady force laws in
//! Scanlan's section axes (h down, p downwind, α nose-up; L down, D downwind, M nose-up;
//! docs/wind.md, Conventions).
//!
//! Linear laws are written as 3 × 3 real matrices X in the normalised form of
//! [`super::derivatives`]: (L, D, M) = qB·S·X·(h/B, p/B, α) with S = diag(1, 1, B) and
//! q = ½ρU², so that they combine with the flutter-derivative transfer matrix Q(K).

use serde::{Deserialize, Serialize};

use super::coefficients::{CoefficientTable, Coefficients};

/// A real 3 × 3 matrix, rows (L, D, M), columns (h/B, p/B, α).
pub type Mat3 = [[f64; 3]; 3];

/// What the drag coefficient is referenced to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum DragReference {
    /// The deck width B (seeds 000, 001). Default.
    #[default]
    B,
    /// The depth D (projected height, seed 002): C_D is rescaled by D/B.
    D,
}

/// The deck section.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// Full deck width B (m).
    pub width: f64,
    /// Depth D (m), used when drag is referenced to it.
    pub depth: f64,
    /// Air density ρ (kg/m³).
    pub air_density: f64,
    pub drag_reference: DragReference,
    /// Mean angle of attack α₀ (rad).
    pub mean_angle: f64,
    /// Include −C_L w/U in the buffeting drag (and its nonlinear counterpart); seed 000 omits it.
    pub drag_lift_term: bool,
    pub coefficients: CoefficientTable,
}

impl Section {
    /// q = ½ρU² (Pa).
    pub fn dynamic_pressure(&self, speed: f64) -> f64 {
        0.5 * self.air_density * speed * speed
    }

    /// Coefficients and slopes at the total angle α (rad), all referenced to B.
    pub fn coefficients_at(&self, alpha: f64) -> Coefficients {
        let mut c = self.coefficients.at(alpha);
        if self.drag_reference == DragReference::D {
            let r = self.depth / self.width;
            c.cd *= r;
            c.dcd *= r;
        }
        c
    }

    fn lift_in_drag(&self) -> f64 {
        if self.drag_lift_term {
            1.0
        } else {
            0.0
        }
    }

    /// Static forces (L, D, M) per unit length at wind speed U and total angle α (rad).
    pub fn static_force(&self, speed: f64, alpha: f64) -> [f64; 3] {
        self.static_force_of(speed, &self.coefficients_at(alpha))
    }

    /// Static forces (L, D, M) per unit length at wind speed U for the coefficients `c` (those
    /// of [`Self::coefficients_at`]).
    pub fn static_force_of(&self, speed: f64, c: &Coefficients) -> [f64; 3] {
        let qb = self.dynamic_pressure(speed) * self.width;
        [-qb * c.cl, qb * c.cd, qb * self.width * c.cm]
    }

    /// Aerostatic stiffness in normalised form: only the α column, [−C_L′, C_D′, C_M′].
    pub fn static_stiffness(c: &Coefficients) -> Mat3 {
        [[0.0, 0.0, -c.dcl], [0.0, 0.0, c.dcd], [0.0, 0.0, c.dcm]]
    }

    /// Linear quasi-steady self-excited forces (seed 001 LQS, no α̇ lever): the stiffness
    /// matrix A₀ (= [`Self::static_stiffness`]) and the damping matrix A₁ multiplying
    /// (B/U)·d/dt(h/B, p/B, α): L = −qB[(C_L′ + C_D) ḣ/U − 2C_L ṗ/U],
    /// D = qB[(C_D′ − C_L) ḣ/U − 2C_D ṗ/U], M = qB²[C_M′ ḣ/U − 2C_M ṗ/U]. They are the
    /// linearisation of [`Self::quasi_steady_force`] about the mean state.
    pub fn quasi_steady_matrices(&self, c: &Coefficients) -> (Mat3, Mat3) {
        let a1 = [
            [-(c.dcl + c.cd), 2.0 * c.cl, 0.0],
            [c.dcd - self.lift_in_drag() * c.cl, -2.0 * c.cd, 0.0],
            [c.dcm, -2.0 * c.cm, 0.0],
        ];
        (Self::static_stiffness(c), a1)
    }

    /// Quasi-steady buffeting gains β (docs/wind.md, Conventions, before admittance): per force
    /// (L, D, M) the factors of u and w, so that F = β_u u + β_w w per unit length, with
    /// L_b = −qB[2C_L u/U + (C_L′ + C_D) w/U], D_b = qB[2C_D u/U + (C_D′ − C_L) w/U],
    /// M_b = qB²[2C_M u/U + C_M′ w/U].
    pub fn buffeting_gains(&self, speed: f64, c: &Coefficients) -> [[f64; 2]; 3] {
        let qb_u = self.dynamic_pressure(speed) * self.width / speed;
        let b = self.width;
        [
            [-qb_u * 2.0 * c.cl, -qb_u * (c.dcl + c.cd)],
            [
                qb_u * 2.0 * c.cd,
                qb_u * (c.dcd - self.lift_in_drag() * c.cl),
            ],
            [qb_u * b * 2.0 * c.cm, qb_u * b * c.dcm],
        ]
    }

    /// Nonlinear quasi-steady forces (seed 001 eq. 2–4, without the α̇ lever) per unit length
    /// at mean speed U: relative wind U_r = U + u − ṗ along-wind and W_r = w + ḣ upward (h is
    /// positive down), inflow angle φ = atan2(W_r, U_r), q_r = ½ρ(U_r² + W_r²), coefficients at
    /// α_e = α_struct + φ (α_struct includes α₀), rotated from wind to section axes:
    /// L = −q_r B (C_L cos φ + C_D sin φ), D = q_r B (C_D cos φ − C_L sin φ), M = q_r B² C_M.
    pub fn quasi_steady_force(
        &self,
        speed: f64,
        alpha_struct: f64,
        u: f64,
        w: f64,
        h_dot: f64,
        p_dot: f64,
    ) -> [f64; 3] {
        let (ur, wr) = (speed + u - p_dot, w + h_dot);
        let phi = wr.atan2(ur);
        let qr_b = 0.5 * self.air_density * (ur * ur + wr * wr) * self.width;
        let c = self.coefficients_at(alpha_struct + phi);
        let (s, co) = phi.sin_cos();
        [
            -qr_b * (c.cl * co + c.cd * s),
            qr_b * (c.cd * co - self.lift_in_drag() * c.cl * s),
            qr_b * self.width * c.cm,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn section() -> Section {
        let t = CoefficientTable::new(
            &[-6.0, 0.0, 6.0],
            &[0.06, 0.08, 0.1],
            &[-0.5, -0.1, 0.3],
            &[-0.04, 0.02, 0.08],
            "t",
        )
        .unwrap();
        Section {
            width: 41.0,
            depth: 4.0,
            air_density: 1.22,
            drag_reference: DragReference::B,
            mean_angle: 0.0,
            drag_lift_term: true,
            coefficients: t,
        }
    }

    /// The linear laws are the derivatives of the nonlinear one (central differences with a
    /// step of 1e-5 of U: truncation ~1e-10 relative). The table is linear in α so that its
    /// slope rule and the derivative of its interpolant agree.
    #[test]
    fn linear_laws_are_the_linearisation_of_the_nonlinear_one() {
        let s = section();
        let (u0, a0) = (30.0, 0.01);
        let c = s.coefficients_at(a0);
        let (stiff, damp) = s.quasi_steady_matrices(&c);
        let beta = s.buffeting_gains(u0, &c);
        let qb = s.dynamic_pressure(u0) * s.width;
        let scale = [qb, qb, qb * s.width];
        let h = 1e-5 * u0;
        let f = |da: f64, u: f64, w: f64, hd: f64, pd: f64| {
            s.quasi_steady_force(u0, a0 + da, u, w, hd, pd)
        };
        let d = |fp: [f64; 3], fm: [f64; 3], i: usize| (fp[i] - fm[i]) / (2.0 * h);
        for i in 0..3 {
            let tol = 1e-7 * scale[i];
            // ∂F/∂α (per rad; da = h/U so divide by 1/U)
            let dfa = d(
                f(h / u0, 0.0, 0.0, 0.0, 0.0),
                f(-h / u0, 0.0, 0.0, 0.0, 0.0),
                i,
            ) * u0;
            assert!((dfa - scale[i] * stiff[i][2]).abs() < tol, "alpha {i}");
            let dfu = d(f(0.0, h, 0.0, 0.0, 0.0), f(0.0, -h, 0.0, 0.0, 0.0), i);
            assert!((dfu - beta[i][0]).abs() < tol / u0, "u {i}");
            let dfw = d(f(0.0, 0.0, h, 0.0, 0.0), f(0.0, 0.0, -h, 0.0, 0.0), i);
            assert!((dfw - beta[i][1]).abs() < tol / u0, "w {i}");
            // ḣ acts as w; ṗ enters A₁ through (B/U)·d(p/B)/dt = ṗ/U
            let dfh = d(f(0.0, 0.0, 0.0, h, 0.0), f(0.0, 0.0, 0.0, -h, 0.0), i);
            assert!(
                (dfh - scale[i] * damp[i][0] / u0).abs() < tol / u0,
                "hdot {i}"
            );
            let dfp = d(f(0.0, 0.0, 0.0, 0.0, h), f(0.0, 0.0, 0.0, 0.0, -h), i);
            assert!(
                (dfp - scale[i] * damp[i][1] / u0).abs() < tol / u0,
                "pdot {i}"
            );
        }
        // static force = the nonlinear law at rest
        let st = s.static_force(u0, a0);
        let qs = s.quasi_steady_force(u0, a0, 0.0, 0.0, 0.0, 0.0);
        for i in 0..3 {
            assert!((st[i] - qs[i]).abs() < 1e-9 * scale[i]);
        }
    }

    #[test]
    fn drag_on_depth_rescales_and_seed000_option_drops_the_lift_term() {
        let mut s = section();
        let cb = s.coefficients_at(0.0);
        s.drag_reference = DragReference::D;
        let cd = s.coefficients_at(0.0);
        assert!((cd.cd - cb.cd * 4.0 / 41.0).abs() < 1e-15);
        s.drag_lift_term = false;
        let b = s.buffeting_gains(20.0, &cd);
        let qb_u = s.dynamic_pressure(20.0) * 41.0 / 20.0;
        assert!((b[1][1] - qb_u * cd.dcd).abs() < 1e-12);
    }
}

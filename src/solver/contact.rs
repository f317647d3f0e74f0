//! The tyre–deck contact law, the one place where contact forces are written: the partitioned
//! iteration evaluates it, the monolithic assembly takes its linear coefficients, and both hand
//! the resulting forces to the recorder.
//!
//! Deck motion under a contact at X(t), Y (on the deck; off it only the road r):
//!   z = φ·q + r,   ż = φ·q̇ + Ẋ(φ'·q + r'),   z̈ = φ·q̈ (the convective terms of z̈ neglected),
//!   v = ψ·q,       v̇ = ψ·q̇ (lateral deck motion, without the convective term),
//! with φ, φ', ψ the vertical surface shapes, their X-slopes and the lateral shapes at the contact.
//! Forces on the deck, with the wheel's vertical DOF u_w and lateral DOF u_y (vehicle axes, d = ±1
//! the direction of travel along X):
//!   P = W + m z̈ + k_z (z − u_w) + c_z (ż − u̇_w)                 (downward, N)
//!   H = d [k_y (u_y − d v) + c_y (u̇_y − d v̇)]                   (along +Y, N)
//! A moving force has only W, a moving mass W + m z̈; a spring contact has no m. The tyre's spring
//! and dashpot are part of the vehicle's own K and C, so the deck enters the vehicle equations as
//! the input k_z z + c_z ż on the wheel and d(k_y v + c_y v̇) on the lateral DOF.
//!
//! The monolithic assembly reads the law's linear coefficients from [`Tyre`] (W, m, k_z, c_z,
//! k_y, c_y, d).
//!
//! Unilateral tyres ([`ContactLaw::Unilateral`], `[solver] contact = "unilateral"`): the vertical
//! force of a tyre with a vertical spring is P_c = max(P, 0). The linear law above stays the
//! iterate of the partitioned coupling; a lifted tyre (P < 0) loads the deck with 0 and its wheel
//! with the correction P_c − P = −P on top of the linear spring force in K ([`Tyre::release`]),
//! so the wheel is free until P is positive again. The lateral spring stays attached while the
//! wheel is in the air (a spring has no memory-free way to re-grip on landing; a slip-angle law
//! would replace it here and nowhere else). Moving forces and moving masses have no spring and
//! never lift. The monolithic check takes a lifted tyre's spring and dashpot out of its system
//! and its static load off the wheel, in an active-set iteration per step.

use super::kernels::{dot, dots};
use super::kinematics::{ContactGeom, ContactShapes, Kinematics};
use super::newmark::Newmark;
use crate::vehicle::{Contact, ContactSpring};

/// Vertical tyre law: a bilateral spring (tension allowed: the default, the model of every
/// earlier result) or a unilateral one that lifts off at P = 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactLaw {
    #[default]
    Bilateral,
    Unilateral,
}

impl ContactLaw {
    pub fn is_bilateral(&self) -> bool {
        *self == ContactLaw::Bilateral
    }
}

/// Deck motion under one contact (m, m/s, m/s²).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DeckMotion {
    pub z: f64,
    pub zd: f64,
    pub zdd: f64,
    pub v: f64,
    pub vd: f64,
}

impl DeckMotion {
    /// The motion under active contact `ci` (geometry `g`) for the modal state (q, q̇, q̈); the
    /// lateral motion only when the tyre has a lateral spring.
    #[inline]
    pub fn under(
        g: &ContactGeom,
        shapes: &ContactShapes,
        ci: usize,
        lateral: bool,
        (q, qd, qdd): (&[f64], &[f64], &[f64]),
    ) -> Self {
        if !g.on_deck {
            return Self::off_deck(g);
        }
        let (phi, dphi) = (shapes.phi(ci), shapes.dphi(ci));
        let [z, zd, zdd, slope] = dots([phi, phi, phi, dphi], [q, qd, qdd, q]);
        let [v, vd] = if lateral {
            let psi = shapes.psi(ci);
            dots([psi, psi], [q, qd])
        } else {
            [0.0, 0.0]
        };
        Self {
            z: z + g.r,
            zd: zd + g.vx * (slope + g.r_x),
            zdd,
            v,
            vd,
        }
    }

    /// The road alone (a contact off the deck).
    #[inline]
    fn off_deck(g: &ContactGeom) -> Self {
        Self {
            z: g.r,
            zd: g.vx * g.r_x,
            ..Self::default()
        }
    }

    /// The motion at the end of a Newmark step from the end-of-step displacement's shape dots
    /// `d` and the step's history dots `h`: with q̇₁ = a₁q₁ − h_c and q̈₁ = a₀q₁ − h_m,
    /// φ·q̇₁ = a₁ φ·q₁ − φ·h_c and φ·q̈₁ = a₀ φ·q₁ − φ·h_m (the same motion as [`DeckMotion::under`]
    /// of the updated state, to round-off, at three dot products per contact instead of six).
    #[inline(always)]
    pub fn in_step(g: &ContactGeom, d: &ShapeDots, h: &HistoryDots, nb: &Newmark) -> Self {
        if !g.on_deck {
            return Self::off_deck(g);
        }
        Self {
            z: d.phi + g.r,
            zd: nb.a1 * d.phi - h.phi_hc + g.vx * (d.dphi + g.r_x),
            zdd: nb.a0 * d.phi - h.phi_hm,
            v: d.psi,
            vd: nb.a1 * d.psi - h.psi_hc,
        }
    }
}

/// φ·x, φ'·x and ψ·x at one contact for a modal vector x (ψ·x = 0 without a lateral spring).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ShapeDots {
    pub phi: f64,
    pub dphi: f64,
    pub psi: f64,
}

impl ShapeDots {
    #[inline(always)]
    pub fn of(shapes: &ContactShapes, ci: usize, lateral: bool, x: &[f64]) -> Self {
        let (phi, dphi) = (shapes.phi(ci), shapes.dphi(ci));
        if lateral {
            let [phi, dphi, psi] = dots([phi, dphi, shapes.psi(ci)], [x, x, x]);
            Self { phi, dphi, psi }
        } else {
            let [phi, dphi] = dots([phi, dphi], [x, x]);
            Self {
                phi,
                dphi,
                psi: 0.0,
            }
        }
    }
}

/// A step's history terms at one contact: φ·h_c, φ·h_m (moving masses only, else 0), ψ·h_c
/// (lateral springs only, else 0), with h_m, h_c the modal Newmark history vectors.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HistoryDots {
    pub phi_hc: f64,
    pub phi_hm: f64,
    pub psi_hc: f64,
}

impl HistoryDots {
    #[inline(always)]
    pub fn of(shapes: &ContactShapes, ci: usize, tyre: &Tyre, hm: &[f64], hc: &[f64]) -> Self {
        let phi = shapes.phi(ci);
        let [phi_hc, phi_hm] = if tyre.mass != 0.0 {
            dots([phi, phi], [hc, hm])
        } else {
            [dot(phi, hc), 0.0]
        };
        let psi_hc = if tyre.lateral.is_some() {
            dot(shapes.psi(ci), hc)
        } else {
            0.0
        };
        Self {
            phi_hc,
            phi_hm,
            psi_hc,
        }
    }
}

/// One tyre of a placed vehicle: the coefficients of its law (static load W, moving mass m,
/// vertical and lateral springs as (local DOF, k, c)), the placement's direction and where the
/// vehicle's DOFs start in the global vehicle DOF vector.
#[derive(Debug, Clone, Copy)]
pub struct Tyre {
    pub static_load: f64,
    pub mass: f64,
    pub vertical: Option<ContactSpring>,
    pub lateral: Option<ContactSpring>,
    /// Direction of travel along X (±1).
    pub dir: f64,
    /// First DOF of the vehicle in the global vehicle DOF vector.
    pub first_dof: usize,
}

impl Tyre {
    pub fn new(c: &Contact, dir: f64, first_dof: usize) -> Self {
        Self {
            static_load: c.static_load,
            mass: c.mass,
            vertical: c.vertical,
            lateral: c.lateral_spring,
            dir,
            first_dof,
        }
    }

    /// The tyres of every contact of the kinematics, in its flat contact order.
    pub fn all(kin: &Kinematics, event: &super::Event) -> Vec<Self> {
        kin.geom
            .iter()
            .map(|g| {
                let inst = &kin.instances[g.instance];
                let c = &event.models[inst.model].contacts[g.contact];
                Self::new(c, inst.dir, inst.first_dof)
            })
            .collect()
    }

    /// Vertical (downward) and lateral (+Y) forces on the deck (N) for deck motion `d` and the
    /// global vehicle displacements and velocities (u, u̇).
    #[inline]
    pub fn forces(&self, d: &DeckMotion, u: &[f64], ud: &[f64]) -> (f64, f64) {
        let s = self.first_dof;
        let mut pv = self.static_load + self.mass * d.zdd;
        if let Some(sp) = self.vertical {
            pv += sp.k * (d.z - u[s + sp.dof]) + sp.c * (d.zd - ud[s + sp.dof]);
        }
        let pl = match self.lateral {
            Some(sp) => {
                self.dir
                    * (sp.k * (u[s + sp.dof] - self.dir * d.v)
                        + sp.c * (ud[s + sp.dof] - self.dir * d.vd))
            }
            None => 0.0,
        };
        (pv, pl)
    }

    /// True when a unilateral tyre with linear vertical force `pv` (N) is in the air.
    #[inline(always)]
    pub fn lifted(&self, pv: f64) -> bool {
        self.vertical.is_some() && pv < 0.0
    }

    /// A unilateral tyre's correction to its wheel's right-hand side `rhs` (local DOF numbering)
    /// for the linear vertical force `pv`: −pv when lifted (the wheel then feels P_c − W = −W on
    /// top of its springs), nothing in contact.
    #[inline(always)]
    pub fn release(&self, pv: f64, rhs: &mut [f64]) {
        if let Some(sp) = self.vertical {
            if pv < 0.0 {
                rhs[sp.dof] -= pv;
            }
        }
    }

    /// Adds the deck-motion input to the vehicle's right-hand side `rhs` (the vehicle's local
    /// DOF numbering).
    #[inline]
    pub fn load_vehicle(&self, d: &DeckMotion, rhs: &mut [f64]) {
        if let Some(sp) = self.vertical {
            rhs[sp.dof] += sp.k * d.z + sp.c * d.zd;
        }
        if let Some(sp) = self.lateral {
            rhs[sp.dof] += self.dir * (sp.k * d.v + sp.c * d.vd);
        }
    }
}

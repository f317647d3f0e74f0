//! The tyre–deck contact law, the one place where contact forces are written: the partitioned
//! iteration evaluates it, the monolithic assembly takes its linear coefficients, and both hand
//! the resulting forces to the recorder.
//!
//! Deck motion under a contact at X(t), Y (on the deck; off it only the road r):
//!   z = φ·q + r,   ż = φ·q̇ + Ẋ(φ'·q + r'),   z̈ = φ·q̈ (the convective terms of z̈ neglected),
//!   v = ψ·q,       v̇ = ψ·q̇ (lateral deck motion, without the convective term),
//! with φ, φ', ψ the vertical surface shapes, their X-slopes and the lateral shapes at the contact:
//! ψ = v − z·θ at the running surface z = `SolverOptions::deck_surface_height` above the deck
//! axis (the deck's lateral and torsional motion; ψ = v for z = 0).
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
//!
//! Slip-angle law ([`TyreLateral::Slip`], `[solver] tyre_lateral = "slip"`, 3-D trucks): the
//! lateral spring is replaced by F_y = −C_α·α on the wheel (vehicle axes, +y the vehicle's left),
//! saturated at |F_y| ≤ μ·max(P, 0). The slip angle is the wheel's direction of motion relative
//! to the deck surface minus its heading, both relative to the lane (small angles):
//!   α = (u̇_y − d v̇)/V − ψ − δ,
//! u̇_y the wheel's lateral velocity (vehicle axes, relative to the lane), d v̇ the deck's lateral
//! velocity at the contact in vehicle axes (v along +Y, y = d·Y), V the vehicle's speed, ψ the
//! body yaw (positive turning left; the wheel sets share it) and δ the driver's steer (front axle
//! only, positive turning left). On the deck, along +Y:
//!   H = −d·F_y = d·C_α[(u̇_y − d v̇)/V − ψ − δ].
//! Its linear part is a dashpot c = C_α/V between wheel and deck (the lateral "spring" (0, c) of
//! the tyre), a stiffness −C_α from the yaw DOF into the wheel's row (non-symmetric) and the steer
//! input C_α·δ; these live in the placement's own matrices and right-hand side
//! (`steering::slip_model`), so both integrators take them exactly. The saturation is a
//! correction −d·(H_sat − H) to the wheel inside the coupling iteration ([`Tyre::saturate`]),
//! like the unilateral release; the deck is loaded with H_sat.

use super::kernels::{dot, dots};
use super::kinematics::{weighted, ContactGeom, ContactShapes, Kinematics};
use super::newmark::Newmark;
use crate::bridge::modal::ShapeWeights;
use crate::vehicle::{Contact, ContactSpring, VehicleModel};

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

/// Lateral tyre law of the 3-D truck: lateral springs to the lane (the default, every earlier
/// result) or the slip-angle law with free lateral motion (`[solver] tyre_lateral`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TyreLateral {
    #[default]
    Spring,
    Slip,
}

impl TyreLateral {
    pub fn is_spring(&self) -> bool {
        *self == TyreLateral::Spring
    }
}

/// A tyre's slip-angle law in the coupling: cornering stiffness C_α (N/rad), friction μ, the
/// vehicle-local yaw DOF and whether the driver's steer acts on it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slip {
    pub c_alpha: f64,
    pub mu: f64,
    pub yaw_dof: usize,
    pub steered: bool,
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
    /// From the contact's shape vectors.
    #[inline(always)]
    pub fn of_vectors(shapes: &ContactShapes, ci: usize, lateral: bool, x: &[f64]) -> Self {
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

    /// From the contact's shape weights `w` and the station dots `d` of x at its slot
    /// (`kinematics::station_dots`): φ·x = Σ_j w_j (S_j·x), O(1) per contact.
    #[inline(always)]
    pub fn of(w: &ShapeWeights, lateral: bool, d: &[f64]) -> Self {
        Self {
            phi: weighted(&w.phi, d),
            dphi: weighted(&w.dphi, d),
            psi: if lateral { weighted(&w.psi, d) } else { 0.0 },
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
    /// From the contact's shape vectors.
    #[inline(always)]
    pub fn of_vectors(
        shapes: &ContactShapes,
        ci: usize,
        tyre: &Tyre,
        hm: &[f64],
        hc: &[f64],
    ) -> Self {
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

    /// From the contact's shape weights `w` and the station dots of h_c and h_m at its slot
    /// (`dhm` read only for a moving mass).
    #[inline(always)]
    pub fn of(w: &ShapeWeights, tyre: &Tyre, dhm: &[f64], dhc: &[f64]) -> Self {
        Self {
            phi_hc: weighted(&w.phi, dhc),
            phi_hm: if tyre.mass != 0.0 {
                weighted(&w.phi, dhm)
            } else {
                0.0
            },
            psi_hc: if tyre.lateral.is_some() {
                weighted(&w.psi, dhc)
            } else {
                0.0
            },
        }
    }
}

/// One tyre of a placed vehicle: the coefficients of its law (static load W, moving mass m,
/// vertical and lateral springs as (local DOF, k, c), the slip law), the placement's direction,
/// its index and where the vehicle's DOFs start in the global vehicle DOF vector. With the slip
/// law the lateral "spring" is the law's dashpot (0, C_α/V).
#[derive(Debug, Clone, Copy)]
pub struct Tyre {
    pub static_load: f64,
    pub mass: f64,
    pub vertical: Option<ContactSpring>,
    pub lateral: Option<ContactSpring>,
    pub slip: Option<Slip>,
    /// Direction of travel along X (±1).
    pub dir: f64,
    /// The placement (index into the per-placement steer angles).
    pub instance: usize,
    /// First DOF of the vehicle in the global vehicle DOF vector.
    pub first_dof: usize,
}

impl Tyre {
    /// The tyre of contact `c` of placement `instance`; `slip`: with the slip-angle law (then
    /// `c` is a contact of the placement's slip model, `steering::slip_model`).
    pub fn new(c: &Contact, dir: f64, instance: usize, first_dof: usize, slip: bool) -> Self {
        Self {
            static_load: c.static_load,
            mass: c.mass,
            vertical: c.vertical,
            lateral: c.lateral_spring,
            slip: c.cornering.filter(|_| slip).map(|k| Slip {
                c_alpha: k.stiffness,
                mu: k.friction,
                yaw_dof: k.yaw_dof,
                steered: k.steered,
            }),
            dir,
            instance,
            first_dof,
        }
    }

    /// The tyres of every contact of the kinematics, in its flat contact order, from each
    /// placement's model in `models` (indexed by placement with the slip law, else by model).
    pub fn all(kin: &Kinematics, models: &[VehicleModel], slip: bool) -> Vec<Self> {
        kin.geom
            .iter()
            .map(|g| {
                let inst = &kin.instances[g.instance];
                let m = &models[if slip { g.instance } else { inst.model }];
                let c = &m.contacts[g.contact];
                Self::new(c, inst.dir, g.instance, inst.first_dof, slip)
            })
            .collect()
    }

    /// The steer angle on this tyre (rad): its vehicle's δ in `steer` (per placement) on a
    /// steered slip tyre, else 0.
    #[inline(always)]
    pub fn delta(&self, steer: &[f64]) -> f64 {
        match self.slip {
            Some(sl) if sl.steered => steer[self.instance],
            _ => 0.0,
        }
    }

    /// Vertical (downward) and lateral (+Y) forces on the deck (N) for deck motion `d`, the
    /// global vehicle displacements and velocities (u, u̇) and the steer angles `steer` (per
    /// placement; read by steered slip tyres only). The lateral force is the linear law (the
    /// slip law before its saturation, [`Tyre::saturated`]).
    #[inline]
    pub fn forces(&self, d: &DeckMotion, u: &[f64], ud: &[f64], steer: &[f64]) -> (f64, f64) {
        let s = self.first_dof;
        let mut pv = self.static_load + self.mass * d.zdd;
        if let Some(sp) = self.vertical {
            pv += sp.k * (d.z - u[s + sp.dof]) + sp.c * (d.zd - ud[s + sp.dof]);
        }
        let mut pl = match self.lateral {
            Some(sp) => {
                self.dir
                    * (sp.k * (u[s + sp.dof] - self.dir * d.v)
                        + sp.c * (ud[s + sp.dof] - self.dir * d.vd))
            }
            None => 0.0,
        };
        if let Some(sl) = self.slip {
            // H = d·C_α[(u̇_y − d v̇)/V − ψ − δ]: the dashpot above and the heading terms
            pl -= self.dir * sl.c_alpha * (u[s + sl.yaw_dof] + self.delta(steer));
        }
        (pv, pl)
    }

    /// The slip law's lateral force on the deck for the linear forces (P, H): H clamped to
    /// ±μ·max(P, 0), so a lifted tyre carries none; H itself without the slip law.
    #[inline(always)]
    pub fn saturated(&self, pv: f64, pl: f64) -> f64 {
        match self.slip {
            Some(sl) => {
                let bound = sl.mu * pv.max(0.0);
                pl.max(-bound).min(bound)
            }
            None => pl,
        }
    }

    /// A slip tyre's saturation correction to its wheel's right-hand side `rhs` (local DOF
    /// numbering) for the linear forces (P, H): the wheel feels −d·H, so −d·(H_sat − H) on top
    /// of the linear law in the vehicle's matrices.
    #[inline(always)]
    pub fn saturate(&self, pv: f64, pl: f64, rhs: &mut [f64]) {
        if let (Some(_), Some(sp)) = (self.slip, self.lateral) {
            let h = self.saturated(pv, pl);
            if h != pl {
                rhs[sp.dof] -= self.dir * (h - pl);
            }
        }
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

    /// Adds the deck-motion input (and a steered slip tyre's steer input C_α·δ) to the vehicle's
    /// right-hand side `rhs` (the vehicle's local DOF numbering).
    #[inline]
    pub fn load_vehicle(&self, d: &DeckMotion, steer: &[f64], rhs: &mut [f64]) {
        if let Some(sp) = self.vertical {
            rhs[sp.dof] += sp.k * d.z + sp.c * d.zd;
        }
        if let Some(sp) = self.lateral {
            rhs[sp.dof] += self.dir * (sp.k * d.v + sp.c * d.vd);
            if let Some(sl) = self.slip {
                rhs[sp.dof] += sl.c_alpha * self.delta(steer);
            }
        }
    }
}

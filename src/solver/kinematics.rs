//! Where every contact is at a given time, and the deck shapes and roughness it sees there.
//! Shared by both integrators so that they solve the same discrete equations.

use super::{Event, SolverOptions};
use crate::bridge::ModalBasis;
use crate::field::RoadProfile;

/// A placed vehicle's timing and geometry.
#[derive(Debug, Clone)]
pub struct Instance {
    pub model: usize,
    /// dX/dt sign (+1 increasing, −1 decreasing).
    pub dir: f64,
    pub speed: f64,
    pub lane_y: f64,
    /// Front-axle X at the time `entry_time`.
    pub x_entry: f64,
    pub entry_time: f64,
    /// Simulated from `t_on` (start of the approach) to `t_off` (last axle leaves the deck).
    pub t_on: f64,
    pub t_off: f64,
    /// First index of its contacts in the flat contact list.
    pub first_contact: usize,
    /// First index of its DOFs in a global vehicle DOF vector.
    pub first_dof: usize,
}

impl Instance {
    #[inline]
    pub fn x_front(&self, t: f64) -> f64 {
        self.x_entry + self.dir * self.speed * (t - self.entry_time)
    }
    #[inline]
    pub fn active(&self, t: f64) -> bool {
        t >= self.t_on && t <= self.t_off
    }
}

/// Geometry of one contact at the current time.
#[derive(Debug, Clone, Copy, Default)]
pub struct ContactGeom {
    pub instance: usize,
    pub contact: usize,
    pub active: bool,
    pub on_deck: bool,
    pub x: f64,
    pub y: f64,
    /// Roughness elevation (m) and its X-slope.
    pub r: f64,
    pub r_x: f64,
    /// dX/dt of the contact (m/s).
    pub vx: f64,
}

/// Per-step contact geometry with preallocated shape buffers (no allocation per step).
pub struct Kinematics {
    pub n_modes: usize,
    pub instances: Vec<Instance>,
    pub geom: Vec<ContactGeom>,
    /// φ (vertical surface shapes), φ' (their X-derivatives) and ψ (lateral shapes), contact-major.
    pub phi: Vec<f64>,
    pub dphi: Vec<f64>,
    pub phil: Vec<f64>,
    /// Contact ci leads a pair: contact ci + 1 is on the same vehicle at the same offset (the
    /// other wheel of its axle), so both shapes come from one pass (`DeckShapes::vertical_pair`).
    pub pair: Vec<bool>,
    pub n_vehicle_dofs: usize,
    /// Height of the running surface above the deck axis (m): the lateral shapes ψ of the
    /// contacts are v − z·θ there (`SolverOptions::deck_surface_height`).
    pub surface_height: f64,
    /// The run's time span (s): `SolverOptions::t_start`/`t_end`, or the vehicles' defaults.
    pub t_end: f64,
    pub t_start: f64,
}

impl Kinematics {
    pub fn new(basis: &ModalBasis, event: &Event, opts: &SolverOptions) -> Self {
        let n = basis.n_modes();
        let (x0, x1) = (basis.deck.x[0], basis.deck.x[basis.deck.x.len() - 1]);
        let mut instances = Vec::with_capacity(event.placements.len());
        let mut geom = Vec::new();
        let mut dofs = 0;
        for (i, p) in event.placements.iter().enumerate() {
            let m = &event.models[p.model];
            let dir = p.direction.sign();
            let x_entry = if dir > 0.0 { x0 } else { x1 };
            let inst = Instance {
                model: p.model,
                dir,
                speed: p.speed,
                lane_y: p.lane_y,
                x_entry,
                entry_time: p.entry_time,
                t_on: p.entry_time - opts.approach / p.speed,
                t_off: p.entry_time + (x1 - x0 + m.wheelbase()) / p.speed,
                first_contact: geom.len(),
                first_dof: dofs,
            };
            for c in 0..m.contacts.len() {
                geom.push(ContactGeom {
                    instance: i,
                    contact: c,
                    ..Default::default()
                });
            }
            dofs += m.n_dof();
            instances.push(inst);
        }
        let t_start = opts
            .t_start
            .unwrap_or_else(|| instances.iter().map(|i| i.t_on).fold(0.0, f64::min));
        let t_last = instances.iter().map(|i| i.t_off).fold(t_start, f64::max);
        let nc = geom.len();
        let pair = (0..nc)
            .map(|ci| {
                let Some(b) = geom.get(ci + 1) else {
                    return false;
                };
                let a = &geom[ci];
                let cs = &event.models[instances[a.instance].model].contacts;
                a.instance == b.instance && cs[a.contact].offset == cs[b.contact].offset
            })
            .collect();
        Self {
            n_modes: n,
            instances,
            geom,
            phi: vec![0.0; nc * n],
            dphi: vec![0.0; nc * n],
            phil: vec![0.0; nc * n],
            pair,
            n_vehicle_dofs: dofs,
            surface_height: opts.deck_surface_height,
            t_end: opts.t_end.unwrap_or(t_last + opts.free_vibration),
            t_start,
        }
    }

    /// Updates every contact for time t. With `offsets` (the global vehicle displacements of the
    /// step's start; slip-angle tyres), a contact with a lateral tyre DOF sits at its wheel's
    /// lateral displacement: Y = lane_y + d·(lateral + u_y), explicit by one step; otherwise on
    /// its lane, Y = lane_y + d·lateral.
    #[inline(always)]
    pub fn update(
        &mut self,
        basis: &ModalBasis,
        event: &Event,
        road: &RoadProfile,
        t: f64,
        offsets: Option<&[f64]>,
    ) {
        let n = self.n_modes;
        let smooth = road.is_smooth();
        let nc = self.geom.len();
        let mut ci = 0;
        while ci < nc {
            // a pair's second wheel shares the first's X, activity and location
            let both = self.pair[ci];
            let g = &self.geom[ci];
            let inst = &self.instances[g.instance];
            let active = inst.active(t);
            let width = if both { 2 } else { 1 };
            if !active {
                for g in &mut self.geom[ci..ci + width] {
                    g.active = false;
                    g.on_deck = false;
                }
                ci += width;
                continue;
            }
            let contacts = &event.models[inst.model].contacts;
            let c = &contacts[g.contact];
            let x = inst.x_front(t) - inst.dir * c.offset;
            let loc = basis.deck.locate(x);
            let lateral = c.lateral_spring.is_some();
            for g in &mut self.geom[ci..ci + width] {
                let c = &contacts[g.contact];
                g.active = true;
                g.x = x;
                g.y = inst.lane_y + inst.dir * c.lateral;
                if let (Some(u), Some(sp)) = (offsets, c.lateral_spring) {
                    g.y += inst.dir * u[inst.first_dof + sp.dof];
                }
                g.vx = inst.dir * inst.speed;
                (g.r, g.r_x) = if smooth {
                    (0.0, 0.0)
                } else {
                    road.eval(g.x, g.y)
                };
                g.on_deck = loc.is_some();
            }
            if let Some(loc) = loc {
                let span = ci * n..(ci + width) * n;
                let (phi, dphi) = (&mut self.phi[span.clone()], &mut self.dphi[span.clone()]);
                let psi = &mut self.phil[span];
                if both {
                    let (pa, pb) = phi.split_at_mut(n);
                    let (da, db) = dphi.split_at_mut(n);
                    let ys = (self.geom[ci].y, self.geom[ci + 1].y);
                    basis.deck.vertical_pair(loc, ys, (pa, da), (pb, db));
                } else {
                    basis.deck.vertical(loc, self.geom[ci].y, phi, dphi);
                }
                if lateral {
                    basis
                        .deck
                        .lateral_at(loc, self.surface_height, &mut psi[..n]);
                }
                let second = contacts[self.geom[ci + width - 1].contact].lateral_spring;
                if both && second.is_some() {
                    let (a, b) = psi.split_at_mut(n);
                    if lateral {
                        b.copy_from_slice(a);
                    } else {
                        basis.deck.lateral_at(loc, self.surface_height, b);
                    }
                }
            }
            ci += width;
        }
    }

    /// The contacts' shape buffers as slices.
    #[inline]
    pub fn shapes(&self) -> ContactShapes<'_> {
        ContactShapes {
            n: self.n_modes,
            phi: &self.phi,
            dphi: &self.dphi,
            psi: &self.phil,
        }
    }

    /// Quasi-static modal coordinates of the static axle loads: q_s = −Σ W φ / ω².
    pub fn static_modal(&self, basis: &ModalBasis, event: &Event, qs: &mut [f64]) {
        let n = self.n_modes;
        qs.iter_mut().for_each(|v| *v = 0.0);
        for (ci, g) in self.geom.iter().enumerate() {
            if !g.on_deck {
                continue;
            }
            let w = event.models[self.instances[g.instance].model].contacts[g.contact].static_load;
            for (q, p) in qs.iter_mut().zip(&self.phi[ci * n..(ci + 1) * n]) {
                *q -= w * p;
            }
        }
        for (q, w) in qs.iter_mut().zip(&basis.omega) {
            *q /= w * w;
        }
    }
}

/// The shape buffers of every contact (N values per contact, contact-major): vertical surface
/// shapes φ, their X-slopes φ' and lateral shapes ψ.
#[derive(Debug, Clone, Copy)]
pub struct ContactShapes<'k> {
    pub n: usize,
    pub phi: &'k [f64],
    pub dphi: &'k [f64],
    pub psi: &'k [f64],
}

impl<'k> ContactShapes<'k> {
    #[inline]
    pub fn phi(&self, ci: usize) -> &'k [f64] {
        &self.phi[ci * self.n..(ci + 1) * self.n]
    }
    #[inline]
    pub fn dphi(&self, ci: usize) -> &'k [f64] {
        &self.dphi[ci * self.n..(ci + 1) * self.n]
    }
    #[inline]
    pub fn psi(&self, ci: usize) -> &'k [f64] {
        &self.psi[ci * self.n..(ci + 1) * self.n]
    }
}

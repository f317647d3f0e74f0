//! Where every contact is at a given time, and the deck shapes and roughness it sees there: the
//! shapes as weights on the station components of its deck segment (the partitioned step works
//! with those, in station space), and as vectors over the modes on request
//! ([`Kinematics::form_shapes`]: the monolithic assembly, the initial acceleration). Shared by
//! both integrators so that they solve the same discrete equations.

use super::kernels::{add_scaled_rows, mul_in};
use super::{Event, SolverOptions};
use crate::bridge::modal::{DeckLocation, DeckShapes, ShapeWeights, STATION_COMPONENTS};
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
    /// φ (vertical surface shapes), φ' (their X-derivatives) and ψ (lateral shapes), contact-major,
    /// as formed by the last [`Kinematics::form_shapes`].
    pub phi: Vec<f64>,
    pub dphi: Vec<f64>,
    pub phil: Vec<f64>,
    /// Contact ci leads a pair: contact ci + 1 is on the same vehicle at the same offset (the
    /// other wheel of its axle), so both shapes come from one pass (`DeckShapes::vertical_pair`).
    pub pair: Vec<bool>,
    /// Per contact on the deck (stale off it): its segment, its shapes as weights on the
    /// station components of the segment, and the slot of station k in `stations` (station
    /// k + 1 is at the next slot).
    pub loc: Vec<DeckLocation>,
    pub weights: Vec<ShapeWeights>,
    pub slot: Vec<usize>,
    /// The deck stations under the contacts on the deck (each contact's k and k + 1),
    /// ascending, rebuilt without allocating by every update that chooses station space
    /// (`in_stations`; empty otherwise) with the contacts' `slot`s.
    pub stations: Vec<usize>,
    /// Per deck station: the update that last touched it (`stamp`, the current one's number),
    /// and its slot in `stations`.
    touched: Vec<u64>,
    stamp: u64,
    slot_of: Vec<usize>,
    /// Some contact has a lateral tyre spring: the station-space products take v and v' too.
    pub lateral: bool,
    /// Contacts on the deck and distinct stations under them at the current time.
    pub n_on_deck: usize,
    pub n_touched: usize,
    /// Where the partitioned coupling works ([`Space`]), and the choice of the last update.
    pub space: Space,
    pub in_stations: bool,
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
        let n_st = basis.deck.n_stations();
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
            loc: vec![DeckLocation::default(); nc],
            weights: vec![ShapeWeights::default(); nc],
            slot: vec![0; nc],
            stations: Vec::with_capacity(n_st),
            touched: vec![0; n_st],
            stamp: 0,
            slot_of: vec![0; n_st],
            lateral: event
                .models
                .iter()
                .any(|m| m.contacts.iter().any(|c| c.lateral_spring.is_some())),
            n_on_deck: 0,
            n_touched: 0,
            space: Space::Auto,
            in_stations: false,
            n_vehicle_dofs: dofs,
            surface_height: opts.deck_surface_height,
            t_end: opts.t_end.unwrap_or(t_last + opts.free_vibration),
            t_start,
        }
    }

    /// Updates every contact for time t: its geometry and, on the deck, its segment and shape
    /// weights ([`ShapeWeights`]) and the touched stations (`stations`, `slot`); the shape vectors
    /// themselves only in [`Kinematics::form_shapes`]. With `offsets` (the global vehicle
    /// displacements of the step's start; slip-angle tyres), a contact with a lateral tyre DOF
    /// sits at its wheel's lateral displacement: Y = lane_y + d·(lateral + u_y), explicit by one
    /// step; otherwise on its lane, Y = lane_y + d·lateral.
    #[inline(always)]
    pub fn update(
        &mut self,
        basis: &ModalBasis,
        event: &Event,
        road: &RoadProfile,
        t: f64,
        offsets: Option<&[f64]>,
    ) {
        let smooth = road.is_smooth();
        let nc = self.geom.len();
        let (mut k_lo, mut k_hi) = (usize::MAX, 0);
        self.stamp += 1;
        (self.n_on_deck, self.n_touched) = (0, 0);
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
            for (j, g) in self.geom[ci..ci + width].iter_mut().enumerate() {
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
                if let Some(loc) = loc {
                    self.loc[ci + j] = loc;
                    self.weights[ci + j] = basis.deck.weights(loc, g.y, self.surface_height);
                }
            }
            if let Some(loc) = loc {
                self.n_on_deck += width;
                for k in [loc.k, loc.k + 1] {
                    if self.touched[k] != self.stamp {
                        self.touched[k] = self.stamp;
                        self.n_touched += 1;
                    }
                }
                k_lo = k_lo.min(loc.k);
                k_hi = k_hi.max(loc.k + 1);
            }
            ci += width;
        }
        self.in_stations = match self.space {
            Space::Auto => self.prefers_stations(),
            Space::Stations => true,
            Space::Contacts => false,
        };
        // in station space: the touched stations in ascending order, each deck contact's slot
        self.stations.clear();
        if !self.in_stations || k_lo > k_hi {
            return;
        }
        for k in k_lo..=k_hi {
            if self.touched[k] == self.stamp {
                self.slot_of[k] = self.stations.len();
                self.stations.push(k);
            }
        }
        for (ci, g) in self.geom.iter().enumerate() {
            if g.on_deck {
                self.slot[ci] = self.slot_of[self.loc[ci].k];
            }
        }
    }

    /// Station components per touched station in the station-space products: w, w', θ, and
    /// v, v' with lateral springs.
    pub fn rows_per_station(&self) -> usize {
        if self.lateral {
            5
        } else {
            3
        }
    }

    /// Whether the coupling is cheaper in station space at the current time: its products
    /// pass over `rows_per_station` N-long rows per touched station, the contacts' own shape
    /// vectors over about three per contact on the deck (φ·q₁, φ'·q₁ and the projection) after
    /// forming them. Contacts that share stations (heavy traffic) favour the stations, a few
    /// vehicles spread over a finely meshed deck their own shapes.
    pub fn prefers_stations(&self) -> bool {
        self.n_touched * self.rows_per_station() < 3 * self.n_on_deck
    }

    /// Forms the shape vectors φ, φ' and ψ of every contact on the deck at its location of the
    /// last [`Kinematics::update`] (for the monolithic assembly and the initial acceleration;
    /// the partitioned step works in station space and does not form them). The two wheels of
    /// a pair come from one pass (`DeckShapes::vertical_pair`), the second copies ψ. Inlined,
    /// so the partitioned step's builds compile it too.
    #[inline(always)]
    pub fn form_shapes(&mut self, basis: &ModalBasis, event: &Event) {
        let n = self.n_modes;
        let nc = self.geom.len();
        let mut ci = 0;
        while ci < nc {
            let both = self.pair[ci];
            let width = if both { 2 } else { 1 };
            let g = &self.geom[ci];
            if !g.on_deck {
                ci += width;
                continue;
            }
            let contacts = &event.models[self.instances[g.instance].model].contacts;
            let lateral = contacts[g.contact].lateral_spring.is_some();
            let loc = self.loc[ci];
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

    /// φ·x at contact `ci` on the deck for a modal vector x, from its weights (10 station dots).
    pub fn phi_dot(&self, basis: &ModalBasis, ci: usize, x: &[f64]) -> f64 {
        let k = self.loc[ci].k;
        let mut d = [0.0; 10];
        station_dots(&basis.deck, &[k, k + 1], (false, false), x, &mut d);
        weighted(&self.weights[ci].phi, &d)
    }
}

/// The dots of the component vectors of each deck station in `stations` (ascending) with the
/// modal vector x: out[5·s + c] = S_{k,c}·x for k = stations[s], every component with
/// `lateral`, else w, w' and θ (v and v' left as they are). With `lateral` a run of consecutive
/// stations is one row-major block of the stored data, so each run is one matrix–vector
/// product (`kernels::mul_in`, the AVX2 kernel with `avx2`: the same bits).
#[inline(always)]
pub fn station_dots(
    deck: &DeckShapes,
    stations: &[usize],
    (lateral, avx2): (bool, bool),
    x: &[f64],
    out: &mut [f64],
) {
    let (nm, s) = (deck.n_modes, STATION_COMPONENTS);
    if !lateral {
        for (o, &k) in out.chunks_exact_mut(s).zip(stations) {
            let rows = deck.station_rows(k, k + 1);
            mul_in(avx2, &rows[..2 * nm], x, &mut o[W..=WX]);
            mul_in(avx2, &rows[TH * nm..], x, &mut o[TH..]);
        }
        return;
    }
    let mut a = 0;
    while a < stations.len() {
        let k0 = stations[a];
        let mut b = a + 1;
        while b < stations.len() && stations[b] == k0 + (b - a) {
            b += 1;
        }
        let rows = deck.station_rows(k0, k0 + b - a);
        mul_in(avx2, rows, x, &mut out[a * s..b * s]);
        a = b;
    }
}

/// Adds station forces to the modal vector: q += Σ_s Σ_c f[5·s + c]·S_{k,c} over the deck
/// stations k = stations[s] in order, all components with `lateral`, else w, w' and θ
/// (`kernels::add_scaled_rows`, one pass over q per station).
#[inline(always)]
pub fn project(deck: &DeckShapes, stations: &[usize], lateral: bool, f: &[f64], q: &mut [f64]) {
    let nm = deck.n_modes;
    for (f, &k) in f.chunks_exact(STATION_COMPONENTS).zip(stations) {
        let rows = deck.station_rows(k, k + 1);
        let r = |c: usize| &rows[c * nm..(c + 1) * nm];
        if lateral {
            add_scaled_rows(
                [f[W], f[WX], f[V], f[VX], f[TH]],
                [r(W), r(WX), r(V), r(VX), r(TH)],
                q,
            );
        } else {
            add_scaled_rows([f[W], f[WX], f[TH]], [r(W), r(WX), r(TH)], q);
        }
    }
}

/// Station components (w, w', v, v', θ) in the order `DeckShapes` stores them.
const W: usize = 0;
const WX: usize = 1;
const V: usize = 2;
const VX: usize = 3;
const TH: usize = 4;

/// Where the partitioned coupling of a step works: in station space (the touched deck
/// stations' component vectors, the contacts' shapes as weights on them), on the contacts' own
/// shape vectors φ, φ', ψ (formed per step), or in whichever passes over fewer rows at the step
/// ([`Kinematics::prefers_stations`]). Both solve the same equations; their sums differ in
/// order, so results differ at round-off.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Space {
    Auto,
    Stations,
    Contacts,
}

/// Σ_j w_j d_j over a contact's ten station weights and the ten station dots of its segment
/// (`d` from its slot: station k's five components, then station k + 1's), in order.
#[inline(always)]
pub fn weighted(w: &[f64; 10], d: &[f64]) -> f64 {
    let d = &d[..10];
    let mut s = 0.0;
    for j in 0..10 {
        s += w[j] * d[j];
    }
    s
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The station dots and the projection against the station components one by one, on
    /// three stations of six modes, with and without the lateral components.
    #[test]
    fn station_dots_and_projection_match_the_components() {
        let nm = 6;
        let d = DeckShapes::new(vec![0.0, 1.5, 4.0], nm, |k, c, n| {
            ((((k * 5 + c) * nm + n) as f64) * 0.77).sin() * 10f64.powi(c as i32 - 2)
        });
        let x: Vec<f64> = (0..nm).map(|n| (0.3 * n as f64 + 0.2).cos()).collect();
        let comp =
            |k: usize, c: usize| -> Vec<f64> { (0..nm).map(|n| d.station(k, n)[c]).collect() };
        for (stations, lateral) in [
            (vec![0, 1, 2], true),
            (vec![0, 2], true),
            (vec![1, 2], false),
        ] {
            for avx2 in [false, true] {
                let mut out = vec![7.0; 5 * stations.len()];
                station_dots(&d, &stations, (lateral, avx2), &x, &mut out);
                for (s, &k) in stations.iter().enumerate() {
                    for c in 0..5 {
                        let want = if lateral || c == W || c == WX || c == TH {
                            crate::solver::kernels::dot(&comp(k, c), &x)
                        } else {
                            7.0
                        };
                        assert_eq!(out[5 * s + c].to_bits(), want.to_bits(), "{stations:?} {c}");
                    }
                }
            }
            let f: Vec<f64> = (0..5 * stations.len())
                .map(|j| (j as f64 - 4.5) * 0.3)
                .collect();
            let mut q = vec![0.25; nm];
            project(&d, &stations, lateral, &f, &mut q);
            let mut want = vec![0.25; nm];
            for (s, &k) in stations.iter().enumerate() {
                for c in 0..5 {
                    if lateral || c == W || c == WX || c == TH {
                        for (w, v) in want.iter_mut().zip(comp(k, c)) {
                            *w += f[5 * s + c] * v;
                        }
                    }
                }
            }
            assert_eq!(q, want, "{stations:?}");
        }
    }
}

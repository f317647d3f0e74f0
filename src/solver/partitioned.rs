//! Partitioned coupling: within each Newmark step the contact forces are iterated between the
//! bridge modes and the vehicles until they change by less than `tolerance` × the largest static
//! contact load, with Aitken's dynamic relaxation; the predictor extrapolates the last two
//! converged forces linearly (a contact entering the simulation starts from its static load).
//! A step that does not converge in `max_iterations` returns `StepOutcome::NotConverged`.
//! A step allocates nothing.
//!
//! Unilateral tyres (`ContactLaw::Unilateral`, module `contact`): the iterate stays the linear
//! vertical force P; a tyre with P < 0 loads the deck with 0 and its wheel with −P
//! (`Tyre::release`), and the vertical forces of tyres off the deck are iterated too (their
//! wheel correction depends on the iterate). The fixed point is the clamped law at the end of
//! the step; the committed forces are max(P, 0).
//!
//! Station space (docs/performance.md, *The coupled step*): a contact's shapes φ, φ', ψ are
//! fixed combinations of the component vectors (w, w', v, v', θ over the modes) of its deck
//! segment's two stations (`bridge::modal::ShapeWeights`), so the step never forms them. Per
//! step the dots of the touched stations' components with the history vectors h_c (and h_m),
//! from which each contact's φ·h_c, ψ·h_c follow in O(1), and the vehicles' history products;
//! per iteration the contact forces gathered on the stations (O(1) per contact) and projected,
//! Q = Q_ext + Σ_station Σ_component F·S, the bridge solve, the stations' dots with q₁ and from
//! them each contact's φ·q₁, φ'·q₁, ψ·q₁ (the deck velocity and acceleration follow with the
//! history dots, [`DeckMotion::in_step`]), and one product with each vehicle's inverted
//! effective matrix. The whole step is compiled
//! twice, for the x86-64 baseline and for AVX2 ([`Isa`]); the kernels fix the order of every
//! sum, so both give the same bits, and the AVX2 one runs when the CPU has it.

use anyhow::Result;

use super::contact::{ContactLaw, DeckMotion, HistoryDots, ShapeDots, Tyre, TyreLateral};
use super::kernels::{self, Fused};
pub use super::kinematics::Space;
use super::kinematics::{project, station_dots};
use super::modes::{DenseStep, Modal};
use super::state::{zero, State};
use super::stepper::{Problem, StepOutcome, Stepper};
use super::{Event, ExternalLoads, ModalExtras, SolverOptions};
use crate::bridge::modal::STATION_COMPONENTS;
use crate::bridge::ModalBasis;
use crate::field::RoadProfile;
use crate::linalg::Lu;

/// Newmark step of the modal equations: the diagonal fast path, or the dense one
/// ([`DenseStep`]: K_eff⁻¹ formed once per run, one vectorised N×N product per coupling
/// iteration) when extras enter the effective matrix.
struct BridgeSolve {
    /// 1 / (ω² + a₀ + a₁·2ζω) per mode (diagonal path).
    inv_k: Vec<f64>,
    /// History terms h_m, h_c of the step.
    mpart: Vec<f64>,
    cpart: Vec<f64>,
    dense: Option<DenseStep>,
}

impl BridgeSolve {
    fn new(basis: &ModalBasis, modal: &Modal, isa: Isa) -> Result<Self> {
        let n = modal.n;
        let nb = modal.nb;
        let inv_k = (0..n)
            .map(|i| 1.0 / (basis.omega[i].powi(2) + nb.a0 + nb.a1 * modal.damp[i]))
            .collect();
        Ok(Self {
            inv_k,
            mpart: vec![0.0; n],
            cpart: vec![0.0; n],
            dense: DenseStep::new(modal, isa.fused())?,
        })
    }

    /// Prepares the history terms of the step from the state at its start.
    #[inline(always)]
    fn history(&mut self, modal: &Modal, s: &State) {
        for i in 0..modal.n {
            (self.mpart[i], self.cpart[i]) = modal.nb.history(s.q[i], s.qd[i], s.qdd[i]);
        }
        if let Some(d) = &mut self.dense {
            d.history(&s.q, &s.y, &self.mpart, &self.cpart);
        }
    }

    /// Solves for the end-of-step displacement under modal loads `f`.
    #[inline(always)]
    fn solve(&mut self, modal: &Modal, f: &[f64], q1: &mut [f64]) {
        match &mut self.dense {
            None => {
                let (mpart, cpart, inv_k) = (&self.mpart[..], &self.cpart[..], &self.inv_k[..]);
                let damp = &modal.damp[..];
                for i in 0..q1.len() {
                    q1[i] = (f[i] + mpart[i] + damp[i] * cpart[i]) * inv_k[i];
                }
            }
            Some(d) => d.solve(f, q1),
        }
    }
}

/// Working vectors of the partitioned step (kept in `solver::Scratch` between runs).
#[derive(Debug, Default)]
pub struct Work {
    q1: Vec<f64>,
    qd1: Vec<f64>,
    qdd1: Vec<f64>,
    qext: Vec<f64>,
    qf: Vec<f64>,
    u1: Vec<f64>,
    ud1: Vec<f64>,
    udd1: Vec<f64>,
    /// Per vehicle DOF: the step's constant right-hand side (history terms and external forces).
    ghist: Vec<f64>,
    tmp_m: Vec<f64>,
    tmp_c: Vec<f64>,
    rhs: Vec<f64>,
    /// The contact-force iterate, the forces implied by it, residuals.
    p: Vec<f64>,
    pn: Vec<f64>,
    res: Vec<f64>,
    res_old: Vec<f64>,
    /// The next state's p_prev and active flags, written by the predictor.
    p_prev: Vec<f64>,
    active: Vec<bool>,
    deck: Vec<DeckMotion>,
    hdots: Vec<HistoryDots>,
    /// Station space (5 values per touched deck station, `Kinematics::stations`): the dots of
    /// the station components with q₁, h_c and h_m, and the contact forces gathered on them.
    sq: Vec<f64>,
    shc: Vec<f64>,
    shm: Vec<f64>,
    fst: Vec<f64>,
    /// The step's active contacts and active vehicles with DOFs (ascending; capacity for all,
    /// so building them allocates nothing): the iteration visits only these.
    act: Vec<usize>,
    insts: Vec<usize>,
}

/// The working vectors as slices for one step (so the hot loops keep their pointers in
/// registers).
struct Slices<'w> {
    q1: &'w mut [f64],
    qd1: &'w mut [f64],
    qdd1: &'w mut [f64],
    qext: &'w mut [f64],
    qf: &'w mut [f64],
    u1: &'w mut [f64],
    ud1: &'w mut [f64],
    udd1: &'w mut [f64],
    ghist: &'w mut [f64],
    tmp_m: &'w mut [f64],
    tmp_c: &'w mut [f64],
    rhs: &'w mut [f64],
    p: &'w mut [f64],
    pn: &'w mut [f64],
    res: &'w mut [f64],
    res_old: &'w mut [f64],
    p_prev: &'w mut [f64],
    active: &'w mut [bool],
    deck: &'w mut [DeckMotion],
    hdots: &'w mut [HistoryDots],
    sq: &'w mut [f64],
    shc: &'w mut [f64],
    shm: &'w mut [f64],
    fst: &'w mut [f64],
    act: &'w mut Vec<usize>,
    insts: &'w mut Vec<usize>,
}

impl Work {
    #[inline(always)]
    fn slices(&mut self) -> Slices<'_> {
        Slices {
            q1: &mut self.q1,
            qd1: &mut self.qd1,
            qdd1: &mut self.qdd1,
            qext: &mut self.qext,
            qf: &mut self.qf,
            u1: &mut self.u1,
            ud1: &mut self.ud1,
            udd1: &mut self.udd1,
            ghist: &mut self.ghist,
            tmp_m: &mut self.tmp_m,
            tmp_c: &mut self.tmp_c,
            rhs: &mut self.rhs,
            p: &mut self.p,
            pn: &mut self.pn,
            res: &mut self.res,
            res_old: &mut self.res_old,
            p_prev: &mut self.p_prev,
            active: &mut self.active,
            deck: &mut self.deck,
            hdots: &mut self.hdots,
            sq: &mut self.sq,
            shc: &mut self.shc,
            shm: &mut self.shm,
            fst: &mut self.fst,
            act: &mut self.act,
            insts: &mut self.insts,
        }
    }
}

/// The partitioned integrator.
pub struct PartitionedStepper<'a> {
    pb: Problem<'a>,
    bridge: BridgeSolve,
    /// Inverse of each vehicle model's Newmark effective matrix K + a₀M + a₁C (row-major n×n),
    /// from its LU factors once per run: a vehicle solve is one vectorised matrix–vector
    /// product. Empty for models without DOFs.
    vinv: Vec<Vec<f64>>,
    /// Largest static contact load (N, at least 1) and the absolute force tolerance.
    w_max: f64,
    tol: f64,
    max_iterations: usize,
    /// Unilateral tyres (`ContactLaw::Unilateral`).
    unilateral: bool,
    /// Slip-angle tyres (`TyreLateral::Slip`): `vinv` is per placement, and the tyres' lateral
    /// forces off the deck are iterated too (their saturation depends on the iterate).
    slip: bool,
    /// Some tyre is a moving mass: the step needs the station dots of h_m.
    masses: bool,
    /// The build of the step to run (the widest the CPU has).
    isa: Isa,

    /// Floating-point operations of the steps so far, by the flop model of docs/performance.md.
    flops: f64,
    w: Work,
}

impl<'a> PartitionedStepper<'a> {
    pub fn new(
        basis: &'a ModalBasis,
        extras: &'a ModalExtras,
        event: &'a Event,
        road: &'a RoadProfile,
        opts: &SolverOptions,
    ) -> Result<Self> {
        Self::with_work(basis, extras, event, road, opts, Work::default())
    }

    /// As `new`, building the working vectors on the allocations of `w`.
    pub fn with_work(
        basis: &'a ModalBasis,
        extras: &'a ModalExtras,
        event: &'a Event,
        road: &'a RoadProfile,
        opts: &SolverOptions,
        mut w: Work,
    ) -> Result<Self> {
        let pb = Problem::new(basis, extras, event, road, opts);
        let nb = pb.modal.nb;
        let isa = Isa::detect();
        let bridge = BridgeSolve::new(basis, &pb.modal, isa)?;
        // the slip law's placement models carry their own (speed-dependent) matrices
        let models = match &pb.steering {
            Some(st) => &st.models,
            None => &event.models,
        };
        let vinv = models
            .iter()
            .map(|m| {
                let n = m.n_dof();
                if n == 0 {
                    return Ok(Vec::new());
                }
                let mut a = m.k.clone();
                a.add_scaled(nb.a0, &m.m);
                a.add_scaled(nb.a1, &m.c);
                let lu = Lu::new(&a).map_err(|e| {
                    anyhow::anyhow!("vehicle `{}`: the Newmark effective matrix: {e}", m.name)
                })?;
                let mut inv = vec![0.0; n * n];
                let (mut col, mut work) = (vec![0.0; n], vec![0.0; n]);
                for j in 0..n {
                    col.iter_mut().for_each(|v| *v = 0.0);
                    col[j] = 1.0;
                    lu.solve_in_place(&mut col, &mut work);
                    for i in 0..n {
                        inv[i * n + j] = col[i];
                    }
                }
                Ok(inv)
            })
            .collect::<Result<_>>()?;
        let w_max = event
            .models
            .iter()
            .flat_map(|m| m.contacts.iter().map(|c| c.static_load))
            .fold(0.0, f64::max)
            .max(1.0);
        let (nm, nd, nc) = (basis.n_modes(), pb.kin.n_vehicle_dofs, pb.kin.geom.len());
        let max_dof = event.models.iter().map(|m| m.n_dof()).max().unwrap_or(0);
        let n_st = STATION_COMPONENTS * basis.deck.n_stations();
        let masses = pb.tyres.iter().any(|t| t.mass != 0.0);
        for (v, n) in [
            (&mut w.q1, nm),
            (&mut w.qd1, nm),
            (&mut w.qdd1, nm),
            (&mut w.qext, nm),
            (&mut w.qf, nm),
            (&mut w.u1, nd),
            (&mut w.ud1, nd),
            (&mut w.udd1, nd),
            (&mut w.ghist, nd),
            (&mut w.tmp_m, max_dof),
            (&mut w.tmp_c, max_dof),
            (&mut w.rhs, max_dof),
            (&mut w.p, 2 * nc),
            (&mut w.pn, 2 * nc),
            (&mut w.res, 2 * nc),
            (&mut w.res_old, 2 * nc),
            (&mut w.p_prev, 2 * nc),
            (&mut w.sq, n_st),
            (&mut w.shc, n_st),
            (&mut w.shm, n_st),
            (&mut w.fst, n_st),
        ] {
            zero(v, n);
        }
        w.active.clear();
        w.active.resize(nc, false);
        w.deck.clear();
        w.deck.resize(nc, DeckMotion::default());
        w.hdots.clear();
        w.hdots.resize(nc, HistoryDots::default());
        w.act.clear();
        w.act.reserve(nc);
        w.insts.clear();
        w.insts.reserve(pb.kin.instances.len());
        Ok(Self {
            pb,
            bridge,
            vinv,
            w_max,
            tol: opts.tolerance * w_max,
            max_iterations: opts.max_iterations,
            unilateral: opts.contact == ContactLaw::Unilateral,
            slip: opts.tyre_lateral == TyreLateral::Slip,
            masses,
            isa,
            flops: 0.0,
            w,
        })
    }

    /// The working vectors, for the next run.
    pub fn into_work(self) -> Work {
        self.w
    }

    /// Runs the given build of the step, if the CPU has it (to check that every build gives
    /// the same bits); the baseline build always runs.
    pub fn with_isa(mut self, isa: Isa) -> Self {
        if isa <= Isa::detect() {
            self.isa = isa;
            if let Some(d) = &mut self.bridge.dense {
                d.set_isa(isa.fused());
            }
        }
        self
    }

    /// Runs the coupling in the given space every step instead of the cheaper one
    /// (`Space::Auto`), to check that both solve the same equations.
    pub fn with_space(mut self, space: Space) -> Self {
        self.pb.kin.space = space;
        self
    }

    /// The step compiled with AVX2 enabled.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn advance_avx2(
        &mut self,
        s: &mut State,
        t1: f64,
        loads: &mut dyn ExternalLoads,
    ) -> StepOutcome {
        self.advance(s, t1, loads)
    }

    /// One step (see the module comment); inlined into both builds.
    #[inline(always)]
    fn advance(&mut self, s: &mut State, t1: f64, loads: &mut dyn ExternalLoads) -> StepOutcome {
        self.pb.update(t1, &s.u);
        let in_stations = self.pb.kin.in_stations;
        if !in_stations {
            let (basis, event) = (self.pb.basis, self.pb.event);
            self.pb.kin.form_shapes(basis, event);
        }
        let pb = &self.pb;
        let Problem {
            kin, tyres, modal, ..
        } = pb;
        let steer = pb.steer();
        let bridge = &mut self.bridge;
        let nm = modal.n;
        let nc = kin.geom.len();
        let nbk = modal.nb;
        let (unilateral, slip) = (self.unilateral, self.slip);
        // which linear forces of an active contact off the deck are iterated (vertical, lateral):
        // a unilateral tyre's vertical force (its release), a slip tyre's both (its saturation)
        let off_deck = |t: &Tyre| {
            let st = slip && t.slip.is_some();
            (unilateral || st, st)
        };
        let vinv_of = |ii: usize, model: usize| if slip { ii } else { model };
        // every buffer as a slice, so the hot loops keep their pointers in registers
        let (geom, instances) = (&kin.geom[..], &kin.instances[..]);
        // station space: the touched stations, each deck contact's weights and slot there
        let (shapes, stations, lateral) = (&pb.basis.deck, &kin.stations[..], kin.lateral);
        let (weights, slot) = (&kin.weights[..], &kin.slot[..]);
        // (empty with the contacts' shape vectors)
        let ns = stations.len() * STATION_COMPONENTS;
        // or the contacts' shape vectors
        let vectors = kin.shapes();
        let avx2 = self.isa == Isa::Avx2;
        let tyres: &[Tyre] = tyres;
        let Slices {
            q1,
            qd1,
            qdd1,
            qext,
            qf,
            u1,
            ud1,
            udd1,
            ghist,
            tmp_m,
            tmp_c,
            rhs,
            p,
            pn,
            res,
            res_old,
            p_prev,
            active,
            deck,
            hdots,
            sq,
            shc,
            shm,
            fst,
            act,
            insts,
        } = self.w.slices();
        let (sq, shc, shm, fst) = (
            &mut sq[..ns],
            &mut shc[..ns],
            &mut shm[..ns],
            &mut fst[..ns],
        );
        let (q, qd, qdd) = (&s.q[..], &s.qd[..], &s.qdd[..]);
        let (u, ud, udd) = (&s.u[..], &s.ud[..], &s.udd[..]);
        qext.iter_mut().for_each(|v| *v = 0.0);
        loads.modal(t1, q, qd, qext);
        modal.add_explicit_load((q, qd, qdd), &s.y, qf, qext);
        bridge.history(modal, s);
        let (hm, hc) = (&bridge.mpart[..], &bridge.cpart[..]);
        if in_stations {
            station_dots(shapes, stations, (lateral, avx2), hc, shc);
            if self.masses {
                station_dots(shapes, stations, (lateral, avx2), hm, shm);
            }
        }
        // the flop model's counts of this step (docs/performance.md)
        let mut count = Counts {
            in_stations,
            stations: stations.len(),
            rows: kin.rows_per_station(),
            masses: self.masses,
            ..Counts::default()
        };
        // vehicle history terms and external forces: the constant part of each right-hand side
        insts.clear();
        for (ii, inst) in instances.iter().enumerate() {
            let m = pb.model(ii);
            let n = m.n_dof();
            if n == 0 || !inst.active(t1) {
                continue;
            }
            insts.push(ii);
            let o = inst.first_dof;
            for i in 0..n {
                (tmp_m[i], tmp_c[i]) = nbk.history(u[o + i], ud[o + i], udd[o + i]);
            }
            let g = &mut ghist[o..o + n];
            g.iter_mut().for_each(|v| *v = 0.0);
            loads.vehicle(t1, ii, inst.x_front(t1), g);
            kernels::mul_add(&m.m.data, &tmp_m[..n], g);
            kernels::mul_add(&m.c.data, &tmp_c[..n], g);
            count.dofs += n;
            count.dofs2 += n * n;
        }
        // predictor: linear extrapolation of converged forces; static load for new contacts
        // (whose "previous" force is then the static load too); the next state's p_prev;
        // the step's history dots of the contacts on the deck
        act.clear();
        for (ci, g) in geom.iter().enumerate() {
            active[ci] = g.active;
            if !g.active {
                continue;
            }
            act.push(ci);
            if !s.active[ci] {
                p[ci] = tyres[ci].static_load;
                p[nc + ci] = 0.0;
                p_prev[ci] = p[ci];
                p_prev[nc + ci] = 0.0;
            } else {
                for k in [ci, nc + ci] {
                    p[k] = 2.0 * s.p[k] - s.p_prev[k];
                    p_prev[k] = s.p[k];
                }
            }
            if g.on_deck {
                let t = &tyres[ci];
                hdots[ci] = if in_stations {
                    let o = slot[ci] * STATION_COMPONENTS;
                    HistoryDots::of(&weights[ci], t, &shm[o..], &shc[o..])
                } else {
                    HistoryDots::of_vectors(&vectors, ci, t, hm, hc)
                };
                let follower = ci > 0 && kin.pair[ci - 1];
                count.deck += 1;
                count.pairs += kin.pair[ci] as usize;
                count.lateral_shapes += (t.lateral.is_some() && !follower) as usize;
                count.lateral += t.lateral.is_some() as usize;
                count.mass += (t.mass != 0.0) as usize;
            }
        }
        let mut omega_relax = 1.0;
        let mut converged = false;
        let mut last_res = 0.0;
        let mut iters = 0;
        for it in 1..=self.max_iterations {
            iters = it;
            // bridge under the current contact forces, gathered on the stations first (or
            // projected contact by contact)
            fst.iter_mut().for_each(|v| *v = 0.0);
            qf.copy_from_slice(qext);
            for &ci in act.iter() {
                if !geom[ci].on_deck {
                    continue;
                }
                let (mut pv, mut pl) = (p[ci], p[nc + ci]);
                if slip {
                    pl = tyres[ci].saturated(pv, pl);
                }
                if unilateral && tyres[ci].lifted(pv) {
                    pv = 0.0;
                }
                if !in_stations {
                    let phi = vectors.phi(ci);
                    if pl != 0.0 {
                        let psi = vectors.psi(ci);
                        for ((f, a), b) in qf.iter_mut().zip(phi).zip(psi) {
                            *f += pl * b - pv * a;
                        }
                    } else {
                        for (f, a) in qf.iter_mut().zip(phi) {
                            *f -= pv * a;
                        }
                    }
                    continue;
                }
                let o = slot[ci] * STATION_COMPONENTS;
                let (f, w) = (&mut fst[o..o + 10], &weights[ci]);
                if pl != 0.0 {
                    for j in 0..10 {
                        f[j] += pl * w.psi[j] - pv * w.phi[j];
                    }
                } else {
                    for j in 0..10 {
                        f[j] -= pv * w.phi[j];
                    }
                }
            }
            if in_stations {
                project(shapes, stations, lateral, fst, qf);
            }
            bridge.solve(modal, qf, q1);
            if in_stations {
                station_dots(shapes, stations, (lateral, avx2), q1, sq);
            }
            // deck motion under each contact
            for &ci in act.iter() {
                let g = &geom[ci];
                let lat = tyres[ci].lateral.is_some();
                let d = if g.on_deck && in_stations {
                    let o = slot[ci] * STATION_COMPONENTS;
                    ShapeDots::of(&weights[ci], lat, &sq[o..])
                } else if g.on_deck {
                    ShapeDots::of_vectors(&vectors, ci, lat, q1)
                } else {
                    ShapeDots::default()
                };
                deck[ci] = DeckMotion::in_step(g, &d, &hdots[ci], &nbk);
            }
            // vehicles under the deck motion
            for &ii in insts.iter() {
                let inst = &instances[ii];
                let m = pb.model(ii);
                let n = m.n_dof();
                let o = inst.first_dof;
                let rhs = &mut rhs[..n];
                rhs.copy_from_slice(&ghist[o..o + n]);
                for k in 0..m.contacts.len() {
                    let ci = inst.first_contact + k;
                    tyres[ci].load_vehicle(&deck[ci], steer, rhs);
                    if unilateral {
                        tyres[ci].release(p[ci], rhs);
                    }
                    if slip {
                        tyres[ci].saturate(p[ci], p[nc + ci], rhs);
                    }
                }
                kernels::mul(&self.vinv[vinv_of(ii, inst.model)], rhs, &mut u1[o..o + n]);
                for i in o..o + n {
                    (ud1[i], udd1[i]) = nbk.update(u[i], ud[i], udd[i], u1[i]);
                }
            }
            // contact forces implied by the new states, and the residual
            let mut r_max = 0.0f64;
            for &ci in act.iter() {
                let g = &geom[ci];
                let (pv, pl) = tyres[ci].forces(&deck[ci], u1, ud1, steer);
                pn[ci] = pv;
                pn[nc + ci] = pl;
                if g.on_deck {
                    r_max = r_max.max((pv - p[ci]).abs()).max((pl - p[nc + ci]).abs());
                } else {
                    let (iv, il) = off_deck(&tyres[ci]);
                    if iv {
                        r_max = r_max.max((pv - p[ci]).abs());
                    }
                    if il {
                        r_max = r_max.max((pl - p[nc + ci]).abs());
                    }
                }
            }
            last_res = r_max;
            if r_max <= self.tol {
                converged = true;
                break;
            }
            // Aitken relaxation on the on-deck residual (the contacts out of the simulation are
            // not iterated and would add nothing)
            let (mut num, mut den) = (0.0, 0.0);
            for &ci in act.iter() {
                // off the deck only the forces of `off_deck` are iterated
                let (iv, il) = if geom[ci].on_deck {
                    (true, true)
                } else {
                    off_deck(&tyres[ci])
                };
                for (k, iterated) in [(ci, iv), (nc + ci, il)] {
                    res[k] = if iterated { pn[k] - p[k] } else { 0.0 };
                    if it > 1 {
                        let d = res[k] - res_old[k];
                        num += res_old[k] * d;
                        den += d * d;
                    }
                }
            }
            if it > 1 && den > 0.0 {
                omega_relax = -omega_relax * num / den;
            }
            for &ci in act.iter() {
                for k in [ci, nc + ci] {
                    p[k] = if res[k] != 0.0 {
                        p[k] + omega_relax * res[k]
                    } else {
                        pn[k]
                    };
                    res_old[k] = res[k];
                }
            }
        }
        self.flops += count.flops(nm, iters);
        if !converged {
            return StepOutcome::NotConverged {
                residual: last_res / self.w_max,
            };
        }
        // without early exit, so the test vectorises
        let finite = |v: &[f64]| v.iter().fold(true, |ok, x| ok & x.is_finite());
        if !(finite(q1) && finite(u1)) {
            return StepOutcome::Diverged;
        }
        if slip {
            for &ci in act.iter() {
                pn[nc + ci] = tyres[ci].saturated(pn[ci], pn[nc + ci]);
            }
        }
        if unilateral {
            for &ci in act.iter() {
                if tyres[ci].lifted(pn[ci]) {
                    pn[ci] = 0.0;
                }
            }
        }
        // commit: bridge velocities and accelerations, lag states (from q̇₀ and q̇₁), bridge,
        // active vehicles, contact forces
        for i in 0..nm {
            (qd1[i], qdd1[i]) = nbk.update(q[i], qd[i], qdd[i], q1[i]);
        }
        match &mut bridge.dense {
            Some(d) => d.advance_lags(&mut s.y, q1),
            None => modal.advance_lags(&mut s.y, &s.qd, qd1, qf),
        }
        for &ii in insts.iter() {
            let inst = &instances[ii];
            let n = pb.event.models[inst.model].n_dof();
            let o = inst.first_dof;
            s.u[o..o + n].copy_from_slice(&u1[o..o + n]);
            s.ud[o..o + n].copy_from_slice(&ud1[o..o + n]);
            s.udd[o..o + n].copy_from_slice(&udd1[o..o + n]);
        }
        let w = &mut self.w;
        std::mem::swap(&mut s.p, &mut w.pn);
        std::mem::swap(&mut s.p_prev, &mut w.p_prev);
        std::mem::swap(&mut s.active, &mut w.active);
        std::mem::swap(&mut s.q, &mut w.q1);
        std::mem::swap(&mut s.qd, &mut w.qd1);
        std::mem::swap(&mut s.qdd, &mut w.qdd1);
        s.t = t1;
        self.pb.commit(s);
        StepOutcome::Converged { iterations: iters }
    }
}

/// The builds of the partitioned step: the same source compiled for the x86-64 baseline (SSE2)
/// and with AVX2 (wider vectors only, no fused multiply–add: the same bits). An AVX-512F build
/// was measured slower on the development machine (docs/performance.md) and is not kept.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Isa {
    Baseline,
    Avx2,
}

impl Isa {
    /// The build of the dense extras' products that goes with this build of the step: the
    /// portable one with the baseline, the widest the CPU has otherwise (all give the same
    /// bits, `kernels::fused_mul_add`).
    fn fused(self) -> Fused {
        match self {
            Isa::Baseline => Fused::Portable,
            Isa::Avx2 => Fused::detect(),
        }
    }

    /// The widest build this CPU runs.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            return Isa::Avx2;
        }
        Isa::Baseline
    }
}

/// What one step did, for the flop model (docs/performance.md): whether it worked in station
/// space, the touched deck stations and the component rows per station (3: w, w', θ; 5 with
/// lateral springs), whether the station dots of h_m are formed (moving masses); contacts on
/// the deck, of them pairs (two wheels of an axle, shapes in one pass), with a lateral spring,
/// lateral shapes evaluated (a pair's second wheel copies the first's), with a moving mass; the
/// active vehicles' DOFs n and n².
#[derive(Debug, Default, Clone, Copy)]
struct Counts {
    in_stations: bool,
    stations: usize,
    rows: usize,
    masses: bool,
    deck: usize,
    pairs: usize,
    lateral: usize,
    lateral_shapes: usize,
    mass: usize,
    dofs: usize,
    dofs2: usize,
}

impl Counts {
    /// Flops of the step with N modes and `iters` coupling iterations (the table of
    /// docs/performance.md). Both spaces: the bridge history and update (16N) and solve (4N
    /// per iteration); per vehicle of n DOFs 4n² and 12n per step (history products and
    /// terms), 2n² and 10n per iteration (product and Newmark update).
    ///
    /// Station space, per step: the station dots of h_c (2N per row of a touched station,
    /// again for h_m with moving masses) and the history dots from them (20 per deck contact,
    /// another 20 each for a lateral spring and a moving mass); per iteration: the projection
    /// (2N per row; 20 per deck contact, another 20 per lateral spring, to gather the forces),
    /// the station dots (2N per row) and the contacts' dots from them (40 per deck contact,
    /// another 20 per lateral spring).
    ///
    /// Contact shape vectors, per step: φ, φ' (23N per single deck contact, 27N per pair), ψ
    /// (7N per evaluation), the history dots (2N per deck contact, another 2N each for a
    /// lateral spring and a moving mass); per iteration: the projection (2N per deck contact,
    /// another 2N per lateral spring) and the shape dots (4N per deck contact, another 2N per
    /// lateral spring).
    fn flops(&self, n_modes: usize, iters: usize) -> f64 {
        let nm = n_modes as f64;
        let (d, l, m) = (self.deck as f64, self.lateral as f64, self.mass as f64);
        let (v, v2) = (self.dofs as f64, self.dofs2 as f64);
        let (step, iteration) = if self.in_stations {
            let rows = (self.stations * self.rows) as f64;
            let h_m = if self.masses { 2.0 * rows } else { 0.0 };
            (
                nm * (2.0 * rows + h_m) + 20.0 * (d + l + m),
                nm * 4.0 * rows + 20.0 * (d + l) + 20.0 * (2.0 * d + l),
            )
        } else {
            let (pairs, ls) = (self.pairs as f64, self.lateral_shapes as f64);
            let shapes = 23.0 * (d - 2.0 * pairs) + 27.0 * pairs + 7.0 * ls;
            (
                nm * (shapes + 2.0 * d + 2.0 * l + 2.0 * m),
                nm * (2.0 * d + 2.0 * l + 4.0 * d + 2.0 * l),
            )
        };
        let step = step + 16.0 * nm + 4.0 * v2 + 12.0 * v;
        let iteration = iteration + 4.0 * nm + 2.0 * v2 + 10.0 * v;
        step + iters as f64 * iteration
    }
}

impl<'a> Stepper<'a> for PartitionedStepper<'a> {
    fn problem(&self) -> &Problem<'a> {
        &self.pb
    }

    fn problem_mut(&mut self) -> &mut Problem<'a> {
        &mut self.pb
    }

    fn step(&mut self, s: &mut State, t1: f64, loads: &mut dyn ExternalLoads) -> StepOutcome {
        #[cfg(target_arch = "x86_64")]
        match self.isa {
            // SAFETY: `isa` is never wider than `Isa::detect()` reports for this CPU.
            Isa::Avx2 => return unsafe { self.advance_avx2(s, t1, loads) },
            Isa::Baseline => {}
        }
        self.advance(s, t1, loads)
    }

    fn flops(&self) -> f64 {
        self.flops
    }
}

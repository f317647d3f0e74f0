//! Monolithic coupling: bridge modes and all vehicle DOFs in one time-varying system
//! M(t) ẍ + C(t) ẋ + K(t) x = F(t), x = (q, u), assembled each step from the contact geometry
//! at the end of the step and the contact law's linear coefficients, and solved directly (dense
//! LU). The modal block carries the same extras as the partitioned step (added mass, damping,
//! stiffness, implicit lag states or the explicit load). It solves the same discrete equations as
//! the partitioned scheme without iteration, and exists to verify it.
//!
//! Unilateral tyres: an active-set iteration per step. A tyre in the air has its spring and
//! dashpot taken out of the system and its static load taken off its wheel (the wheel then feels
//! max(P, 0) − W = −W), and loads the deck with nothing; the set starts from the step before and
//! is updated to the tyres whose linear force P at the solution is negative until it holds
//! (`Converged { iterations }` counts the passes).
//!
//! Slip-angle tyres: the law's linear part is in the assembled system (the placement's slip
//! model, the yaw coupling and the steer input on the bridge rows); its saturation is a
//! correction H_sat − H per tyre, a load on the wheel (−d·(H_sat − H)) and the deck
//! ((H_sat − H)·ψ), iterated with the active set: each pass solves with the corrections of the
//! pass before (0 at the first) until they change by no more than the coupling tolerance × the
//! largest static contact load, the fixed point the partitioned iteration converges to.

use anyhow::Result;

use super::contact::{ContactLaw, DeckMotion, TyreLateral};
use super::modes::Matrices;
use super::state::State;
use super::stepper::{Problem, StepOutcome, Stepper};
use super::{Event, ExternalLoads, ModalExtras, SolverOptions};
use crate::bridge::ModalBasis;
use crate::field::RoadProfile;
use crate::linalg::{DMat, Lu};

/// The monolithic integrator (allocates its system matrices once per run).
pub struct MonolithicStepper<'a> {
    pb: Problem<'a>,
    /// The modal blocks: mass, damping, stiffness of the effective matrix.
    bm: Matrices,
    mt: DMat,
    ct: DMat,
    kt: DMat,
    keff: DMat,
    lu: Lu,
    f: Vec<f64>,
    /// The step's external loads (modal and vehicle), evaluated once per step.
    fext: Vec<f64>,
    hm: Vec<f64>,
    hc: Vec<f64>,
    work: Vec<f64>,
    /// The solved end-of-step state (x, ẋ, ẍ), committed once the active set holds.
    x: Vec<f64>,
    xd: Vec<f64>,
    xdd: Vec<f64>,
    qd0: Vec<f64>,
    tmp: Vec<f64>,
    /// Unilateral tyres, and which tyres are in the air in the current pass.
    unilateral: bool,
    lifted: Vec<bool>,
    /// Slip-angle tyres, and each tyre's saturation correction H_sat − H of the current pass.
    slip: bool,
    corr: Vec<f64>,
    /// The saturation's convergence tolerance (N).
    tol: f64,
}

impl<'a> MonolithicStepper<'a> {
    pub fn new(
        basis: &'a ModalBasis,
        extras: &'a ModalExtras,
        event: &'a Event,
        road: &'a RoadProfile,
        opts: &SolverOptions,
    ) -> Result<Self> {
        let pb = Problem::new(basis, extras, event, road, opts);
        let nm = basis.n_modes();
        let nt = nm + pb.kin.n_vehicle_dofs;
        let nc = pb.kin.geom.len();
        Ok(Self {
            bm: pb.modal.matrices(basis),
            pb,
            mt: DMat::zeros(nt, nt),
            ct: DMat::zeros(nt, nt),
            kt: DMat::zeros(nt, nt),
            keff: DMat::zeros(nt, nt),
            lu: Lu::new(&DMat::identity(nt))?,
            f: vec![0.0; nt],
            fext: vec![0.0; nt],
            hm: vec![0.0; nt],
            hc: vec![0.0; nt],
            work: vec![0.0; nt],
            x: vec![0.0; nt],
            xd: vec![0.0; nt],
            xdd: vec![0.0; nt],
            qd0: vec![0.0; nm],
            tmp: vec![0.0; nm],
            unilateral: opts.contact == ContactLaw::Unilateral,
            lifted: vec![false; nc],
            slip: opts.tyre_lateral == TyreLateral::Slip,
            corr: vec![0.0; nc],
            tol: opts.tolerance
                * event
                    .models
                    .iter()
                    .flat_map(|m| m.contacts.iter().map(|c| c.static_load))
                    .fold(0.0, f64::max)
                    .max(1.0),
        })
    }

    /// Assembles the step's system with the tyres in `lifted` in the air and solves it: the
    /// end-of-step (x, ẋ, ẍ) into `x`, `xd`, `xdd`. False when it is singular or not finite.
    fn solve(&mut self, s: &State) -> bool {
        let pb = &self.pb;
        let Problem {
            kin, tyres, modal, ..
        } = pb;
        let steer = pb.steer();
        let (mt, ct, kt, f) = (&mut self.mt, &mut self.ct, &mut self.kt, &mut self.f);
        let nm = modal.n;
        let nt = f.len();
        let nb = modal.nb;
        let bm = &self.bm;
        // constant parts: bridge and vehicle matrices
        for a in [&mut *mt, &mut *ct, &mut *kt] {
            a.data.iter_mut().for_each(|v| *v = 0.0);
        }
        f.copy_from_slice(&self.fext);
        for i in 0..nm {
            for j in 0..nm {
                mt[(i, j)] = bm.mass[(i, j)];
                ct[(i, j)] = bm.damping[(i, j)];
                kt[(i, j)] = bm.stiffness[(i, j)];
            }
        }
        for (ii, inst) in kin.instances.iter().enumerate() {
            let m = pb.model(ii);
            let o = nm + inst.first_dof;
            for i in 0..m.n_dof() {
                for j in 0..m.n_dof() {
                    mt[(o + i, o + j)] = m.m[(i, j)];
                    ct[(o + i, o + j)] = m.c[(i, j)];
                    kt[(o + i, o + j)] = m.k[(i, j)];
                }
            }
        }
        // contact coupling: the law's linear form
        for (ci, g) in kin.geom.iter().enumerate() {
            if !g.active {
                continue;
            }
            let law = &tyres[ci];
            let o = nm + law.first_dof;
            let phi = &kin.phi[ci * nm..(ci + 1) * nm];
            let dphi = &kin.dphi[ci * nm..(ci + 1) * nm];
            let psi = &kin.phil[ci * nm..(ci + 1) * nm];
            let road_k = |sp: crate::vehicle::ContactSpring| sp.k * g.r + sp.c * g.vx * g.r_x;
            let lifted = self.lifted[ci];
            if lifted {
                // a wheel in the air: its tyre spring and dashpot (part of K and C) taken out,
                // the static load W taken off the wheel; the deck feels nothing vertically
                let sp = law.vertical.expect("only tyres with a spring lift off");
                let wd = o + sp.dof;
                kt[(wd, wd)] -= sp.k;
                ct[(wd, wd)] -= sp.c;
                f[wd] -= law.static_load;
            }
            if let (Some(sl), Some(sp)) = (law.slip, law.lateral) {
                // the steer input C_α·δ and the saturation correction −d·(H_sat − H) on the wheel
                f[o + sp.dof] += sl.c_alpha * law.delta(steer) - law.dir * self.corr[ci];
            }
            if !g.on_deck {
                if let (Some(sp), false) = (law.vertical, lifted) {
                    f[o + sp.dof] += road_k(sp);
                }
                continue;
            }
            if !lifted {
                // bridge rows: P = W + k(φq + r − u_w) + c(φq̇ + vx φ'q + vx r' − u̇_w) + m φq̈,
                // load −Pφ
                for i in 0..nm {
                    f[i] -= phi[i] * law.static_load;
                    for j in 0..nm {
                        mt[(i, j)] += law.mass * phi[i] * phi[j];
                    }
                }
                if let Some(sp) = law.vertical {
                    let wd = o + sp.dof;
                    for i in 0..nm {
                        f[i] -= phi[i] * road_k(sp);
                        for j in 0..nm {
                            ct[(i, j)] += sp.c * phi[i] * phi[j];
                            kt[(i, j)] += sp.k * phi[i] * phi[j] + sp.c * g.vx * phi[i] * dphi[j];
                        }
                        kt[(i, wd)] -= sp.k * phi[i];
                        ct[(i, wd)] -= sp.c * phi[i];
                        // vehicle row: − k z − c ż moved to the left
                        kt[(wd, i)] -= sp.k * phi[i] + sp.c * g.vx * dphi[i];
                        ct[(wd, i)] -= sp.c * phi[i];
                    }
                    f[wd] += road_k(sp);
                }
            }
            if let Some(sp) = law.lateral {
                // H = dir(k(u_y − dir v) + c(u̇_y − dir v̇)), load +Hψ; vehicle input dir(k v + c v̇)
                let yd = o + sp.dof;
                let d = law.dir;
                for i in 0..nm {
                    for j in 0..nm {
                        kt[(i, j)] += sp.k * psi[i] * psi[j];
                        ct[(i, j)] += sp.c * psi[i] * psi[j];
                    }
                    kt[(i, yd)] -= d * sp.k * psi[i];
                    ct[(i, yd)] -= d * sp.c * psi[i];
                    kt[(yd, i)] -= d * sp.k * psi[i];
                    ct[(yd, i)] -= d * sp.c * psi[i];
                }
                if let Some(sl) = law.slip {
                    // H's heading terms −d·C_α(ψ + δ) and the saturation correction on the deck
                    let yaw = o + sl.yaw_dof;
                    let known = self.corr[ci] - d * sl.c_alpha * law.delta(steer);
                    for i in 0..nm {
                        kt[(i, yaw)] += d * sl.c_alpha * psi[i];
                        f[i] += known * psi[i];
                    }
                }
            }
        }
        // Newmark step of the whole system (the lag states folded into the modal block)
        let (hm, hc) = (&mut self.hm, &mut self.hc);
        for i in 0..nt {
            let (x, xd, xdd) = if i < nm {
                (s.q[i], s.qd[i], s.qdd[i])
            } else {
                (s.u[i - nm], s.ud[i - nm], s.udd[i - nm])
            };
            (hm[i], hc[i]) = nb.history(x, xd, xdd);
        }
        mt.mul_vec_add(hm, f);
        ct.mul_vec_add(hc, f);
        modal.add_lag_history(&s.y, &s.qd, &hc[..nm], &mut self.tmp, &mut f[..nm]);
        self.keff.data.copy_from_slice(&kt.data);
        self.keff.add_scaled(nb.a0, mt);
        self.keff.add_scaled(nb.a1, ct);
        modal.add_lag_effective(&mut self.keff);
        if self.lu.refactor(&self.keff).is_err() {
            return false;
        }
        self.lu.solve_in_place(f, &mut self.work);
        if !f.iter().all(|v| v.is_finite()) {
            return false;
        }
        for i in 0..nt {
            let (x, xd, xdd) = if i < nm {
                (s.q[i], s.qd[i], s.qdd[i])
            } else {
                (s.u[i - nm], s.ud[i - nm], s.udd[i - nm])
            };
            let (v, a) = nb.update(x, xd, xdd, f[i]);
            (self.x[i], self.xd[i], self.xdd[i]) = (f[i], v, a);
        }
        true
    }

    /// The linear contact forces (P, H) of active contact `ci` at the solved end of the step.
    fn forces(&self, ci: usize) -> (f64, f64) {
        let kin = &self.pb.kin;
        let nm = self.pb.modal.n;
        let tyre = &self.pb.tyres[ci];
        let d = DeckMotion::under(
            &kin.geom[ci],
            &kin.shapes(),
            ci,
            tyre.lateral.is_some(),
            (&self.x[..nm], &self.xd[..nm], &self.xdd[..nm]),
        );
        tyre.forces(&d, &self.x[nm..], &self.xd[nm..], self.pb.steer())
    }
}

/// Passes of the active-set iteration for unilateral tyres before a step gives up.
const MAX_ACTIVE_SET_PASSES: usize = 50;

impl<'a> Stepper<'a> for MonolithicStepper<'a> {
    fn problem(&self) -> &Problem<'a> {
        &self.pb
    }

    fn problem_mut(&mut self) -> &mut Problem<'a> {
        &mut self.pb
    }

    fn step(&mut self, s: &mut State, t1: f64, loads: &mut dyn ExternalLoads) -> StepOutcome {
        self.pb.update(t1, &s.u);
        let (basis, event) = (self.pb.basis, self.pb.event);
        self.pb.kin.form_shapes(basis, event);
        let nm = self.pb.modal.n;
        // the external loads of the step, once
        self.fext.iter_mut().for_each(|v| *v = 0.0);
        loads.modal(t1, &s.q, &s.qd, &mut self.fext[..nm]);
        self.pb.modal.add_explicit_load(
            (&s.q, &s.qd, &s.qdd),
            &s.y,
            &mut self.tmp,
            &mut self.fext[..nm],
        );
        for (ii, inst) in self.pb.kin.instances.iter().enumerate() {
            let n = self.pb.event.models[inst.model].n_dof();
            if inst.active(t1) && n > 0 {
                let o = nm + inst.first_dof;
                loads.vehicle(t1, ii, inst.x_front(t1), &mut self.fext[o..o + n]);
            }
        }
        // unilateral tyres: an active-set iteration from the set of the step before, until
        // the tyres in the air are those whose linear force is negative
        let nc = self.pb.kin.geom.len();
        for ci in 0..nc {
            self.lifted[ci] = self.unilateral
                && s.active[ci]
                && self.pb.tyres[ci].vertical.is_some()
                && s.p[ci] == 0.0;
        }
        self.corr.iter_mut().for_each(|c| *c = 0.0);
        let mut pass = 0;
        loop {
            if !self.solve(s) {
                return StepOutcome::Diverged;
            }
            if !self.unilateral && !self.slip {
                break;
            }
            let mut changed = 0.0f64;
            let mut moved = 0.0f64;
            for ci in 0..nc {
                if !self.pb.kin.geom[ci].active {
                    continue;
                }
                let tyre = self.pb.tyres[ci];
                let (pv, pl) = self.forces(ci);
                if self.unilateral && tyre.vertical.is_some() {
                    let now = pv < 0.0;
                    if now != self.lifted[ci] {
                        self.lifted[ci] = now;
                        changed = changed.max(pv.abs());
                    }
                }
                if self.slip && tyre.slip.is_some() {
                    let c = tyre.saturated(pv, pl) - pl;
                    moved = moved.max((c - self.corr[ci]).abs());
                    self.corr[ci] = c;
                }
            }
            if changed == 0.0 && moved <= self.tol {
                break;
            }
            let changed = changed.max(moved);
            pass += 1;
            if pass == MAX_ACTIVE_SET_PASSES {
                let w_max = self
                    .pb
                    .tyres
                    .iter()
                    .map(|t| t.static_load)
                    .fold(1.0, f64::max);
                return StepOutcome::NotConverged {
                    residual: changed / w_max,
                };
            }
        }
        // commit
        self.qd0.copy_from_slice(&s.qd);
        let nt = self.x.len();
        for i in 0..nt {
            let (x, xd, xdd) = if i < nm {
                (&mut s.q[i], &mut s.qd[i], &mut s.qdd[i])
            } else {
                (&mut s.u[i - nm], &mut s.ud[i - nm], &mut s.udd[i - nm])
            };
            (*x, *xd, *xdd) = (self.x[i], self.xd[i], self.xdd[i]);
        }
        self.pb
            .modal
            .advance_lags(&mut s.y, &self.qd0, &s.qd, &mut self.tmp);
        // contact forces for the record, from the law (clamped for tyres in the air)
        let kin = &self.pb.kin;
        let shapes = kin.shapes();
        for (ci, g) in kin.geom.iter().enumerate() {
            s.active[ci] = g.active;
            if g.active {
                let tyre = &self.pb.tyres[ci];
                let lateral = tyre.lateral.is_some();
                let d = DeckMotion::under(g, &shapes, ci, lateral, (&s.q, &s.qd, &s.qdd));
                let (pv, pl) = tyre.forces(&d, &s.u, &s.ud, self.pb.steer());
                s.p[ci] = if self.lifted[ci] { 0.0 } else { pv };
                s.p[nc + ci] = tyre.saturated(pv, pl);
            }
        }
        s.t = t1;
        self.pb.commit(s);
        StepOutcome::Converged {
            iterations: pass + 1,
        }
    }
}

//! Per-step recording shared by both integrators: response peaks, histories, vehicle accelerations
//! and contact-force extremes.

use super::kinematics::{dot, Kinematics};
use super::{Event, SimResult, Status};
use crate::bridge::ModalBasis;
use crate::response::{Histories, Peaks};

pub struct Recorder {
    peaks: Vec<Peaks>,
    max_acc: Vec<f64>,
    hist: Option<Histories>,
    qs: Vec<f64>,
    min_force: f64,
    total_iter: usize,
    worst_iter: usize,
    steps: usize,
    window: Option<(f64, f64)>,
}

impl Recorder {
    pub fn new(
        basis: &ModalBasis,
        kin: &Kinematics,
        event: &Event,
        histories: bool,
        window: Option<(f64, f64)>,
    ) -> Self {
        let n_resp = basis.responses.len();
        let nc = kin.geom.len();
        let hist = histories.then(|| Histories {
            static_values: vec![Vec::new(); n_resp],
            dynamic_values: vec![Vec::new(); n_resp],
            contact_force: vec![Vec::new(); nc],
            contact_labels: kin
                .geom
                .iter()
                .map(|g| {
                    let c = &event.models[kin.instances[g.instance].model].contacts[g.contact];
                    (g.instance, c.axle, c.lateral)
                })
                .collect(),
            body_acceleration: vec![Vec::new(); kin.instances.len()],
            ..Default::default()
        });
        Self {
            peaks: vec![Peaks::default(); n_resp],
            max_acc: vec![0.0; kin.instances.len()],
            hist,
            qs: vec![0.0; basis.n_modes()],
            min_force: f64::INFINITY,
            total_iter: 0,
            worst_iter: 0,
            steps: 0,
            window,
        }
    }

    /// Records the committed state at time t: modal displacements and velocities, vehicle accelerations
    /// `udd` (global vehicle DOF vector) and vertical contact forces `p` (flat contact list).
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &mut self,
        basis: &ModalBasis,
        kin: &Kinematics,
        event: &Event,
        t: f64,
        (q, qd): (&[f64], &[f64]),
        udd: &[f64],
        p: &[f64],
        iterations: usize,
    ) {
        self.steps += 1;
        self.total_iter += iterations;
        self.worst_iter = self.worst_iter.max(iterations);
        kin.static_modal(basis, event, &mut self.qs);
        let in_window = self.window.is_none_or(|(t0, t1)| t >= t0 && t <= t1);
        for (j, r) in basis.responses.iter().enumerate() {
            let (sv, dv) = (dot(&r.values, &self.qs), dot(&r.values, q));
            if in_window {
                self.peaks[j].record(t, sv, dv);
            }
            if let Some(h) = self.hist.as_mut() {
                h.static_values[j].push(sv);
                h.dynamic_values[j].push(dv);
            }
        }
        for (ii, inst) in kin.instances.iter().enumerate() {
            let a = match event.models[inst.model].body_vertical {
                Some(b) if inst.active(t) => udd[inst.first_dof + b],
                _ => 0.0,
            };
            self.max_acc[ii] = self.max_acc[ii].max(a.abs());
            if let Some(h) = self.hist.as_mut() {
                h.body_acceleration[ii].push(a);
            }
        }
        for (ci, g) in kin.geom.iter().enumerate() {
            if g.on_deck {
                self.min_force = self.min_force.min(p[ci]);
            }
            if let Some(h) = self.hist.as_mut() {
                h.contact_force[ci].push(if g.active { p[ci] } else { 0.0 });
            }
        }
        if let Some(h) = self.hist.as_mut() {
            h.time.push(t);
            let e: f64 = (0..q.len())
                .map(|i| 0.5 * (qd[i] * qd[i] + (basis.omega[i] * q[i]).powi(2)))
                .sum();
            h.modal_energy.push(e);
        }
    }

    pub fn finish(self, status: Status) -> SimResult {
        SimResult {
            status,
            peaks: self.peaks,
            max_vehicle_acceleration: self.max_acc,
            histories: self.hist,
            steps: self.steps,
            mean_iterations: self.total_iter as f64 / self.steps.max(1) as f64,
            max_iterations: self.worst_iter,
            min_contact_force: if self.min_force.is_finite() {
                self.min_force
            } else {
                0.0
            },
        }
    }
}

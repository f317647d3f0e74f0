//! Per-step recording shared by both integrators: response peaks (raw and against baselines),
//! response series, histories, vehicle accelerations and contact-force extremes.

use anyhow::{bail, Result};

use super::kernels::dot;
use super::kinematics::Kinematics;
use super::state::State;
use super::stepper::Grid;
use super::{Event, SimResult, SolverOptions, Status};
use crate::bridge::ModalBasis;
use crate::response::{Histories, Peaks};

pub struct Recorder<'o> {
    peaks: Vec<Peaks>,
    peaks_sub: Vec<Peaks>,
    peaks_tot: Vec<Peaks>,
    series: Option<&'o [Vec<f64>]>,
    offset: Option<&'o [f64]>,
    responses: Vec<Vec<f64>>,
    record_responses: bool,
    /// Steps recorded inside the peak window so far.
    in_window_steps: usize,
    max_acc: Vec<f64>,
    hist: Option<Histories>,
    qs: Vec<f64>,
    min_force: f64,
    total_iter: usize,
    worst_iter: usize,
    steps: usize,
    window: Option<(f64, f64)>,
}

impl<'o> Recorder<'o> {
    /// Fails when a baseline series does not have one value per step of the peak window.
    pub fn new(
        basis: &ModalBasis,
        kin: &Kinematics,
        event: &Event,
        opts: &'o SolverOptions,
        grid: &Grid,
    ) -> Result<Self> {
        let n_resp = basis.responses.len();
        let nc = kin.geom.len();
        let window = opts.peak_window;
        let series = opts.baselines.series.as_deref();
        if let Some(series) = series {
            let n_in = (1..=grid.n_steps)
                .filter(|&i| in_window(window, grid.time(i)))
                .count();
            for (j, s) in series.iter().enumerate() {
                if s.len() != n_in {
                    bail!(
                        "the baseline series of response {j} ({} {}) has {} values, the peak window of this run has {n_in} steps: run the baseline with the same dt, t_start, t_end and peak_window",
                        basis.responses[j].point,
                        basis.responses[j].quantity.as_str(),
                        s.len()
                    );
                }
            }
        }
        let hist = opts.record_histories.then(|| Histories {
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
        let peaks_if = |on: bool| vec![Peaks::default(); if on { n_resp } else { 0 }];
        Ok(Self {
            peaks: vec![Peaks::default(); n_resp],
            peaks_sub: peaks_if(series.is_some()),
            peaks_tot: peaks_if(opts.baselines.offset.is_some()),
            series,
            offset: opts.baselines.offset.as_deref(),
            responses: vec![Vec::new(); if opts.record_responses { n_resp } else { 0 }],
            record_responses: opts.record_responses,
            in_window_steps: 0,
            max_acc: vec![0.0; kin.instances.len()],
            hist,
            qs: vec![0.0; basis.n_modes()],
            min_force: f64::INFINITY,
            total_iter: 0,
            worst_iter: 0,
            steps: 0,
            window,
        })
    }

    /// Records the committed state (at `s.t`) with its contact geometry.
    pub fn record(
        &mut self,
        basis: &ModalBasis,
        kin: &Kinematics,
        event: &Event,
        s: &State,
        iterations: usize,
    ) {
        let t = s.t;
        self.steps += 1;
        self.total_iter += iterations;
        self.worst_iter = self.worst_iter.max(iterations);
        kin.static_modal(basis, event, &mut self.qs);
        let in_window = in_window(self.window, t);
        let k = self.in_window_steps;
        let extras = self.series.is_some() || self.offset.is_some() || self.record_responses;
        for (j, r) in basis.responses.iter().enumerate() {
            let (sv, dv) = (dot(&r.values, &self.qs), dot(&r.values, &s.q));
            if in_window {
                self.peaks[j].record(t, sv, dv);
                if extras {
                    self.record_extras(j, k, t, sv, dv);
                }
            }
            if let Some(h) = self.hist.as_mut() {
                h.static_values[j].push(sv);
                h.dynamic_values[j].push(dv);
            }
        }
        if in_window {
            self.in_window_steps += 1;
        }
        for (ii, inst) in kin.instances.iter().enumerate() {
            let a = match event.models[inst.model].body_vertical {
                Some(b) if inst.active(t) => s.udd[inst.first_dof + b],
                _ => 0.0,
            };
            self.max_acc[ii] = self.max_acc[ii].max(a.abs());
            if let Some(h) = self.hist.as_mut() {
                h.body_acceleration[ii].push(a);
            }
        }
        for (ci, g) in kin.geom.iter().enumerate() {
            if g.on_deck {
                self.min_force = self.min_force.min(s.p[ci]);
            }
            if let Some(h) = self.hist.as_mut() {
                h.contact_force[ci].push(if g.active { s.p[ci] } else { 0.0 });
            }
        }
        if let Some(h) = self.hist.as_mut() {
            h.time.push(t);
            let e: f64 = (0..s.q.len())
                .map(|i| 0.5 * (s.qd[i] * s.qd[i] + (basis.omega[i] * s.q[i]).powi(2)))
                .sum();
            h.modal_energy.push(e);
        }
    }

    /// Baseline peaks and the response series of response j at in-window step k (time t, s).
    fn record_extras(&mut self, j: usize, k: usize, t: f64, sv: f64, dv: f64) {
        if let Some(series) = self.series {
            self.peaks_sub[j].record(t, sv, dv - series[j][k]);
        }
        if let Some(offset) = self.offset {
            self.peaks_tot[j].record(t, sv, dv - offset[j]);
        }
        if self.record_responses {
            self.responses[j].push(dv);
        }
    }

    pub fn finish(self, status: Status) -> SimResult {
        SimResult {
            status,
            peaks: self.peaks,
            peaks_sub: self.peaks_sub,
            peaks_tot: self.peaks_tot,
            responses: self.responses,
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
            flops: 0.0,
        }
    }
}

#[inline]
fn in_window(window: Option<(f64, f64)>, t: f64) -> bool {
    window.is_none_or(|(t0, t1)| t >= t0 && t <= t1)
}

//! Per-step recording shared by both integrators: response peaks (raw and against baselines),
//! response series, histories, vehicle accelerations and contact-force extremes, and each
//! vehicle's safety and comfort ([`VehicleOutcome`], docs/vehicles.md).

use anyhow::{bail, Result};

use super::kernels::add_scaled_rows;
use super::kernels::dot;
use super::kinematics::{station_dots, Kinematics};
use super::state::State;
use super::stepper::Grid;
use super::{Event, SimResult, SolverOptions, Status, TyreLateral};
use crate::bridge::modal::STATION_COMPONENTS;
use crate::bridge::ModalBasis;
use crate::response::comfort::{comfort_level, total_value, OnlineWeighting, Weighting};
use crate::response::{Histories, Peaks};
use crate::vehicle::VehicleModel;

/// Accident thresholds (Coleman & Baker, seed 001): lateral offset (m) and yaw (rad).
pub const SIDE_SLIP_OFFSET_M: f64 = 0.5;
pub const YAW_LIMIT_RAD: f64 = 0.2;

/// Accident flags of one vehicle.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Accidents {
    /// A windward wheel's force reached 0 (only with vehicle wind, which names the windward side).
    pub overturning: bool,
    /// |lateral offset| > 0.5 m.
    pub side_slip: bool,
    /// |yaw| > 0.2 rad.
    pub yaw: bool,
}

impl Accidents {
    pub fn any(&self) -> bool {
        self.overturning || self.side_slip || self.yaw
    }
}

/// Safety and comfort of one vehicle over the steps it is in the simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleOutcome {
    /// Smallest force of any of its wheels with a tyre spring (N; NaN without such wheels or
    /// steps).
    pub min_wheel_force: f64,
    /// The first wheel force ≤ 0 (lifted, or in tension with bilateral tyres): the contact's
    /// index in the model and the time (s).
    pub lift_off: Option<(usize, f64)>,
    /// Largest load-transfer ratio |P_l − P_r|/(P_l + P_r) of its axles with two wheels (0
    /// without such axles).
    pub max_ltr: f64,
    /// Largest friction utilisation |ΣH|/ΣP (the friction coefficient its tyres need against
    /// the lateral forces; 0 without lateral tyre springs).
    pub max_friction: f64,
    /// Largest |lane offset| (m; the body's centre-of-gravity lateral displacement from the
    /// lane centre) and |yaw| (rad) of a vehicle moving freely sideways on slip-angle tyres
    /// (`TyreLateral::Slip`). 0 with lateral tyre springs: the truck's sway on its springs is
    /// not a lane offset. The side-slip and yaw flags read these.
    pub max_offset: f64,
    pub max_yaw: f64,
    /// The vehicle moved freely sideways (slip-angle tyres), so `max_offset` and `max_yaw` are
    /// measured, not 0 by construction.
    pub free_lateral: bool,
    /// ISO 2631-1 weighted RMS a_wx, a_wy (W_d) and a_wz (W_k) at the seat (m/s²), the total
    /// value a_v (k = 1) and its Annex C level.
    pub a_w: [f64; 3],
    pub a_v: f64,
    pub comfort_level: usize,
    pub accidents: Accidents,
}

/// The body DOFs the seat acceleration reads (model-local indices, by name).
#[derive(Debug, Clone, Copy, Default)]
struct BodyIndex {
    z: Option<usize>,
    y: Option<usize>,
    roll: Option<usize>,
    pitch: Option<usize>,
    yaw: Option<usize>,
}

impl BodyIndex {
    fn of(m: &VehicleModel) -> Self {
        let find = |name: &str| m.dof_names.iter().position(|n| n == name);
        Self {
            z: find("body_z"),
            y: find("body_y"),
            roll: find("body_roll"),
            pitch: find("body_pitch"),
            yaw: find("body_yaw"),
        }
    }
}

/// Per placement: what the outcome accumulates (allocated once per run).
#[derive(Debug, Clone)]
struct VehicleTrack {
    body: BodyIndex,
    /// Contact pairs (model-local indices: left, right) of the axles with two wheels.
    axles: Vec<(usize, usize)>,
    /// The windward side in vehicle axes (+1 left), if vehicle wind names it.
    windward: Option<f64>,
    /// The vehicle moves freely sideways (slip-angle tyres): its body y and yaw are the lane
    /// offset and yaw.
    free: bool,
    filters: [OnlineWeighting; 3],
    sum_sq: [f64; 3],
    n: usize,
    out: VehicleOutcome,
}

impl VehicleTrack {
    fn new(m: &VehicleModel, windward: Option<f64>, slip: bool, dt: f64) -> Self {
        let mut axles = Vec::new();
        for (i, a) in m.contacts.iter().enumerate() {
            if a.lateral > 0.0 {
                if let Some(j) = m
                    .contacts
                    .iter()
                    .position(|b| b.axle == a.axle && b.lateral < 0.0)
                {
                    axles.push((i, j));
                }
            }
        }
        let free = slip && m.contacts.iter().any(|c| c.cornering.is_some());
        Self {
            body: BodyIndex::of(m),
            axles,
            windward,
            free,
            filters: [
                OnlineWeighting::new(Weighting::Wd, dt),
                OnlineWeighting::new(Weighting::Wd, dt),
                OnlineWeighting::new(Weighting::Wk, dt),
            ],
            sum_sq: [0.0; 3],
            n: 0,
            out: VehicleOutcome {
                min_wheel_force: f64::INFINITY,
                lift_off: None,
                max_ltr: 0.0,
                max_friction: 0.0,
                max_offset: 0.0,
                max_yaw: 0.0,
                free_lateral: free,
                a_w: [0.0; 3],
                a_v: 0.0,
                comfort_level: 1,
                accidents: Accidents::default(),
            },
        }
    }

    /// The seat acceleration in vehicle axes from the body's translations and small rotations
    /// ω = (roll, −pitch, yaw) (pitch nose-up): a = ü_cg + ω̈ × r, r the seat offset.
    fn seat(&self, m: &VehicleModel, udd: &[f64]) -> [f64; 3] {
        let g = |i: Option<usize>| i.map_or(0.0, |i| udd[i]);
        let b = &self.body;
        let (roll, pitch, yaw) = (g(b.roll), g(b.pitch), g(b.yaw));
        let [x, y, z] = m.seat;
        [
            -z * pitch - y * yaw,
            g(b.y) + x * yaw - z * roll,
            g(b.z) + y * roll + x * pitch,
        ]
    }
}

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
    /// Per deck station k, component c and response j (index (5k + c)·n_resp + j):
    /// S_{k,c}·(r_j/ω²) (r_j the response's modal values), so that a static axle load W at a
    /// contact with shape weights w adds −W Σ w·S·(r_j/ω²) to the quasi-static response r_j·q_s,
    /// q_s = −Σ W φ / ω², without forming q_s; and the static responses of the step.
    static_table: Vec<f64>,
    sv: Vec<f64>,
    min_force: f64,
    total_iter: usize,
    worst_iter: usize,
    steps: usize,
    window: Option<(f64, f64)>,
    tracks: Vec<VehicleTrack>,
}

impl<'o> Recorder<'o> {
    /// Fails when a baseline series does not have one value per step of the peak window.
    /// `windward`: per placement, the side the wind comes from (`ExternalLoads::windward`).
    pub fn new(
        basis: &ModalBasis,
        kin: &Kinematics,
        event: &Event,
        opts: &'o SolverOptions,
        grid: &Grid,
        windward: &[Option<f64>],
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
            contact_deck: vec![Vec::new(); nc],
            contact_roughness: vec![Vec::new(); nc],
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
        let tracks: Vec<VehicleTrack> = if opts.vehicle_outputs {
            kin.instances
                .iter()
                .enumerate()
                .map(|(i, inst)| {
                    VehicleTrack::new(
                        &event.models[inst.model],
                        windward.get(i).copied().flatten(),
                        opts.tyre_lateral == TyreLateral::Slip,
                        opts.dt,
                    )
                })
                .collect()
        } else {
            Vec::new()
        };
        let mut hist = hist;
        if let (Some(h), true) = (hist.as_mut(), opts.vehicle_outputs) {
            for (i, t) in tracks.iter().enumerate() {
                for &(l, _) in &t.axles {
                    h.ltr_labels
                        .push((i, event.models[kin.instances[i].model].contacts[l].axle));
                    h.axle_ltr.push(Vec::new());
                }
            }
            let nv = kin.instances.len();
            h.friction_utilisation = vec![Vec::new(); nv];
            h.lateral_offset = vec![Vec::new(); nv];
            h.yaw = vec![Vec::new(); nv];
            h.seat_acceleration = vec![[Vec::new(), Vec::new(), Vec::new()]; nv];
        }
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
            static_table: static_table(basis),
            sv: vec![0.0; n_resp],
            min_force: f64::INFINITY,
            total_iter: 0,
            worst_iter: 0,
            steps: 0,
            window,
            tracks,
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
        self.static_responses(kin, event);
        let in_window = in_window(self.window, t);
        let k = self.in_window_steps;
        let extras = self.series.is_some() || self.offset.is_some() || self.record_responses;
        for (j, r) in basis.responses.iter().enumerate() {
            let (sv, dv) = (self.sv[j], dot(&r.values, &s.q));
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
                let deck = if g.active && g.on_deck {
                    kin.phi_dot(basis, ci, &s.q)
                } else {
                    0.0
                };
                h.contact_deck[ci].push(deck);
                h.contact_roughness[ci].push(if g.active { g.r } else { 0.0 });
            }
        }
        if !self.tracks.is_empty() {
            self.record_vehicles(kin, event, s);
        }
        if let Some(h) = self.hist.as_mut() {
            h.time.push(t);
            let e: f64 = (0..s.q.len())
                .map(|i| 0.5 * (s.qd[i] * s.qd[i] + (basis.omega[i] * s.q[i]).powi(2)))
                .sum();
            h.modal_energy.push(e);
        }
    }

    /// The quasi-static responses r_j·q_s of the static axle loads on the deck (`sv`), contact by
    /// contact from `static_table`: per contact the six rows of its φ weights (w, w', θ of its
    /// two stations), each scaled into all responses at once.
    fn static_responses(&mut self, kin: &Kinematics, event: &Event) {
        let nr = self.sv.len();
        self.sv.iter_mut().for_each(|v| *v = 0.0);
        for (ci, g) in kin.geom.iter().enumerate() {
            if !g.on_deck {
                continue;
            }
            let w = event.models[kin.instances[g.instance].model].contacts[g.contact].static_load;
            let t = &self.static_table[kin.loc[ci].k * STATION_COMPONENTS * nr..];
            let phi = &kin.weights[ci].phi;
            let rows = PHI_ROWS.map(|j| &t[j * nr..(j + 1) * nr]);
            add_scaled_rows(PHI_ROWS.map(|j| -w * phi[j]), rows, &mut self.sv);
        }
    }

    /// Each vehicle's wheel forces, load transfer, friction, offset, yaw and seat acceleration
    /// at the committed state (no allocation but the histories' own).
    fn record_vehicles(&mut self, kin: &Kinematics, event: &Event, s: &State) {
        let t = s.t;
        let nc = kin.geom.len();
        let mut ltr_k = 0;
        for (ii, inst) in kin.instances.iter().enumerate() {
            let m = &event.models[inst.model];
            let tr = &mut self.tracks[ii];
            let active = inst.active(t);
            let fc = inst.first_contact;
            let (mut sum_p, mut sum_h) = (0.0, 0.0);
            let mut seat = [0.0; 3];
            // lane offset and yaw of a vehicle moving freely sideways (`VehicleOutcome::max_offset`)
            // (0 while the vehicle is not in the simulation)
            let (offset, yaw) = match (tr.free && active, tr.body.y, tr.body.yaw) {
                (true, Some(y), Some(r)) => (s.u[inst.first_dof + y], s.u[inst.first_dof + r]),
                _ => (0.0f64, 0.0f64),
            };
            if active {
                let o = &mut tr.out;
                for (k, c) in m.contacts.iter().enumerate() {
                    let (pv, pl) = (s.p[fc + k], s.p[nc + fc + k]);
                    sum_p += pv;
                    sum_h += pl;
                    if c.vertical.is_none() {
                        continue;
                    }
                    o.min_wheel_force = o.min_wheel_force.min(pv);
                    if pv <= 0.0 {
                        if o.lift_off.is_none() {
                            o.lift_off = Some((k, t));
                        }
                        if tr.windward.is_some_and(|w| w * c.lateral > 0.0) {
                            o.accidents.overturning = true;
                        }
                    }
                }
                let udd = &s.udd[inst.first_dof..inst.first_dof + m.n_dof()];
                o.max_offset = o.max_offset.max(offset.abs());
                o.max_yaw = o.max_yaw.max(yaw.abs());
                o.accidents.side_slip |= offset.abs() > SIDE_SLIP_OFFSET_M;
                o.accidents.yaw |= yaw.abs() > YAW_LIMIT_RAD;
                seat = tr.seat(m, udd);
                for a in 0..3 {
                    let w = tr.filters[a].step(seat[a]);
                    tr.sum_sq[a] += w * w;
                }
                tr.n += 1;
            }
            let friction = if active && sum_p > 0.0 {
                sum_h.abs() / sum_p
            } else {
                0.0
            };
            tr.out.max_friction = tr.out.max_friction.max(friction);
            for &(l, r) in &tr.axles {
                let (pl, pr) = (s.p[fc + l], s.p[fc + r]);
                let ltr = if active && pl + pr > 0.0 {
                    (pl - pr).abs() / (pl + pr)
                } else {
                    0.0
                };
                tr.out.max_ltr = tr.out.max_ltr.max(ltr);
                if let Some(h) = self.hist.as_mut() {
                    h.axle_ltr[ltr_k].push(ltr);
                }
                ltr_k += 1;
            }
            if let Some(h) = self.hist.as_mut() {
                h.friction_utilisation[ii].push(friction);
                h.lateral_offset[ii].push(offset);
                h.yaw[ii].push(yaw);
                for a in 0..3 {
                    h.seat_acceleration[ii][a].push(seat[a]);
                }
            }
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
            vehicles: self
                .tracks
                .into_iter()
                .map(|tr| {
                    let mut o = tr.out;
                    if tr.n > 0 {
                        o.a_w = tr.sum_sq.map(|v| (v / tr.n as f64).sqrt());
                    }
                    o.a_v = total_value(&o.a_w, &[1.0, 1.0, 1.0]);
                    o.comfort_level = comfort_level(o.a_v);
                    if !o.min_wheel_force.is_finite() {
                        o.min_wheel_force = f64::NAN;
                    }
                    o
                })
                .collect(),
        }
    }
}

/// The entries of a contact's ten station weights that φ uses: w, w', θ of station k, then of
/// station k + 1.
const PHI_ROWS: [usize; 6] = [0, 1, 4, 5, 6, 9];

/// The recorder's `static_table` of the basis: the dots of every deck station's components
/// with each response's modal values over ω².
fn static_table(basis: &ModalBasis) -> Vec<f64> {
    let n_st = basis.deck.n_stations();
    let nr = basis.responses.len();
    let stations: Vec<usize> = (0..n_st).collect();
    let mut table = vec![0.0; nr * n_st * STATION_COMPONENTS];
    let mut dots = vec![0.0; n_st * STATION_COMPONENTS];
    for (j, r) in basis.responses.iter().enumerate() {
        let x: Vec<f64> = r
            .values
            .iter()
            .zip(&basis.omega)
            .map(|(v, w)| v / (w * w))
            .collect();
        station_dots(&basis.deck, &stations, (false, true), &x, &mut dots);
        for (row, d) in dots.iter().enumerate() {
            table[row * nr + j] = *d;
        }
    }
    table
}

#[inline]
fn in_window(window: Option<(f64, f64)>, t: f64) -> bool {
    window.is_none_or(|(t0, t1)| t >= t0 && t <= t1)
}

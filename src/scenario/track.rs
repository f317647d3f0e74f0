//! The rail part of a scenario: the `[track]` table (track irregularity, `field::track`) and
//! the `[[trains]]` of a single rail event (`solver::rail`).
//!
//! `[track]` takes the keys of [`TrackConfig`] (`docs/rail.md` §Track irregularity); an unknown
//! key is refused by the schema with its name, a bad value with `track.<key>` and the fix. The
//! irregularity covers the deck, `approach_m` before it and [`RUN_OUT_M`] after it, along both
//! rails; every track of the deck carries the same realisation.
//!
//! Wind (docs/rail.md §Wind on the train): with `[wind]` and `[wind.deck]` a rail event runs the
//! road events' deck wind ([`WindSetup`]: the wind-only spin-up, its hand-over, the wind-only
//! response as the baseline of (1 + I)), and each train with a `[trains.wind]` table feels the
//! quasi-steady wind of the deck's record at its cars ([`RailWindLoads`]).

use anyhow::{anyhow, bail, Context, Result};
use serde::{Deserialize, Serialize};

use super::wind::{point_wind, DeckWindPlan, WindOutcome, WindPeaks, WindSample, WindSetup};
use super::Scenario;
use crate::bridge::ModalBasis;
use crate::field::track::{TrackConfig, TrackPlan, TrackProfile};
use crate::solver::rail::{
    rail_span, simulate_rail_with, RailEvent, RailOptions, RailPlacement, RailResult,
};
use crate::solver::{Baselines, ExternalLoads, ModalExtras, Scratch, SolverOptions};
use crate::vehicle::rail::wind::{CarWind, TrainWindConfig};
use crate::vehicle::rail::{RailCar, RailCarParams};

/// Scenario key names of `[track]`: `` `track.dx` ``.
fn track_key(key: &'static str) -> String {
    format!("`track.{key}`")
}

/// Checks `[track]`, naming the key and the fix.
pub fn validate(cfg: &TrackConfig) -> Result<()> {
    cfg.validate_named(&track_key)
        .map_err(|e| anyhow!("[track]: {e}"))
}

impl Scenario {
    /// The track irregularity generator over the deck, `track.approach_m` before it and
    /// [`RUN_OUT_M`] after it; None without `[track]` (a perfect track).
    pub fn track_plan(&self, basis: &ModalBasis) -> Result<Option<TrackPlan>> {
        let Some(cfg) = &self.track else {
            return Ok(None);
        };
        let plan = TrackPlan::new(cfg, basis.deck.x[0], basis.deck.length() + RUN_OUT_M)
            .with_context(|| format!("{}: [track]", self.origin))?;
        Ok(Some(plan))
    }
}

/// Length of irregularity generated beyond the deck end (m): the rear wheelset of a car is
/// still on the deck while its front one runs up to the car's wheelset extent beyond it, and
/// past the samples the track holds its end values (a slope jump), so every car's extent must
/// fit (checked by [`Scenario::rail_event`]).
pub const RUN_OUT_M: f64 = 30.0;

/// One kind of car in a train's composition: `count` cars of the preset `preset` (`"metro"`,
/// the default) or of the parameters `params` (docs/rail.md §Parameters, every key required).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CarEntry {
    pub preset: Option<String>,
    pub params: Option<RailCarParams>,
    #[serde(default = "one")]
    pub count: usize,
}

fn one() -> usize {
    1
}

/// One train of a single-event scenario (`[[trains]]`): its cars front to rear, independent
/// (no coupler, docs/rail.md), the distance between the front wheelsets of consecutive cars,
/// speed (towards +X), the time its front wheelset enters the deck, and the track: a lane
/// centreline `lane` (1-based, `bridge.lanes`) or a lateral position `track_y` (m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainEntry {
    /// Name used in outputs (default `t1`, `t2`, …); cars are `<name>_c1`, `<name>_c2`, …
    pub name: Option<String>,
    pub cars: Vec<CarEntry>,
    /// Distance between the front wheelsets of consecutive cars (m).
    pub car_spacing: f64,
    /// Speed (m/s).
    pub speed: f64,
    /// Time the front wheelset of the first car passes the deck start (s).
    #[serde(default)]
    pub entry_time: f64,
    pub lane: Option<usize>,
    pub track_y: Option<f64>,
    /// `[trains.wind]`: the wind on this train's cars (needs `[wind]` with `[wind.deck]`);
    /// none when absent (the deck alone feels the wind).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wind: Option<TrainWindConfig>,
}

impl CarEntry {
    /// The car's parameters (validated).
    fn build(&self, key: &str) -> Result<RailCarParams> {
        let p = match (&self.preset, &self.params) {
            (Some(_), Some(_)) => bail!("{key}: give `preset` or `params`, not both"),
            (_, Some(p)) => p.clone(),
            (Some(name), None) if name == "metro" => RailCarParams::metro(),
            (Some(name), None) => {
                bail!("{key}.preset = \"{name}\" is not a rail car preset; use \"metro\" or give `params`")
            }
            (None, None) => RailCarParams::metro(),
        };
        p.validate()
            .map_err(|e| anyhow!("{key}.params.{}: {e}", e.key))?;
        Ok(p)
    }
}

impl Scenario {
    /// Name of train `i`.
    pub fn train_name(&self, i: usize) -> String {
        self.trains[i]
            .name
            .clone()
            .unwrap_or_else(|| format!("t{}", i + 1))
    }

    /// Checks `[[trains]]`, naming the key and the fix.
    pub fn validate_trains(&self) -> Result<()> {
        if !self.trains.is_empty() && !self.vehicles.is_empty() {
            bail!("give [[trains]] or [[vehicles]], not both: a rail event and a road event are simulated separately");
        }
        let n_lanes = self.bridge.lane_count();
        for (i, t) in self.trains.iter().enumerate() {
            let key = format!("trains[{i}]");
            if t.cars.is_empty() {
                bail!("{key}.cars is empty: list the cars front to rear, e.g. [[trains.cars]] with preset = \"metro\" and count = 4");
            }
            if !(t.speed > 0.0 && t.speed.is_finite()) {
                bail!("{key}.speed must be positive (m/s), got {}", t.speed);
            }
            if !(t.entry_time >= 0.0 && t.entry_time.is_finite()) {
                bail!(
                    "{key}.entry_time must be a finite time ≥ 0 s, got {}",
                    t.entry_time
                );
            }
            match (t.lane, t.track_y) {
                (Some(_), Some(_)) => bail!("{key}: give `lane` or `track_y`, not both"),
                (Some(l), None) if l == 0 || l > n_lanes => {
                    bail!("{key}.lane = {l}, but bridge.lanes defines {n_lanes} lane(s) (numbered from 1)")
                }
                (None, Some(y)) if !y.is_finite() => {
                    bail!("{key}.track_y = {y} must be a finite lateral position (m)")
                }
                _ => {}
            }
            let mut longest: f64 = 0.0;
            for (k, c) in t.cars.iter().enumerate() {
                let ck = format!("{key}.cars[{k}]");
                if c.count == 0 {
                    bail!("{ck}.count must be at least 1");
                }
                let p = c.build(&ck)?;
                let extent = 2.0 * (p.bogie_half_spacing + p.wheelbase_half);
                longest = longest.max(extent);
                if extent > RUN_OUT_M {
                    bail!("{ck}: the car's wheelsets span {extent} m, more than the {RUN_OUT_M} m of track generated beyond the deck");
                }
            }
            if let Some(w) = &t.wind {
                w.validate()
                    .map_err(|e| anyhow!("{key}.wind.{}: {}", e.key, e.message))?;
                if self.wind.as_ref().and_then(|w| w.deck.as_ref()).is_none() {
                    bail!("{key}.wind: the train reads the deck's wind record, so it needs [wind] with [wind.deck]; add them, or remove [trains.wind]");
                }
            }
            if !(t.car_spacing.is_finite() && t.car_spacing > longest) {
                bail!(
                    "{key}.car_spacing = {} m must exceed the longest car's wheelset extent {longest} m (front wheelset to front wheelset of consecutive cars)",
                    t.car_spacing
                );
            }
        }
        Ok(())
    }

    /// The rail event of `[[trains]]` ([`Scenario::rail_event_of`] of the scenario's trains).
    pub fn rail_event(&self) -> Result<(RailEvent, Vec<String>)> {
        self.rail_event_of(&self.trains)
    }

    /// The rail event of `trains` (validated as `[[trains]]` are): one assembled model per car
    /// kind, one placement per car (car k of a train enters k·car_spacing/speed after its
    /// first). Also returns each car's name (`<train>_c<k>`, train `i` unnamed: `t<i+1>`).
    pub fn rail_event_of(&self, trains: &[TrainEntry]) -> Result<(RailEvent, Vec<String>)> {
        let mut ev = RailEvent::default();
        let mut names = Vec::new();
        for (i, t) in trains.iter().enumerate() {
            let train = t.name.clone().unwrap_or_else(|| format!("t{}", i + 1));
            let track_y = match (t.lane, t.track_y) {
                (_, Some(y)) => y,
                (Some(l), None) => self.lane_y(l),
                (None, None) => self.lane_y(1),
            };
            let mut k = 0;
            for (j, c) in t.cars.iter().enumerate() {
                let key = format!("trains[{i}].cars[{j}]");
                let p = c.build(&key)?;
                ev.cars
                    .push(RailCar::new(&p).map_err(|e| anyhow!("{key}.params.{}: {e}", e.key))?);
                for _ in 0..c.count {
                    ev.placements.push(RailPlacement {
                        model: ev.cars.len() - 1,
                        track_y,
                        speed: t.speed,
                        entry_time: t.entry_time + k as f64 * t.car_spacing / t.speed,
                    });
                    k += 1;
                    names.push(format!("{train}_c{k}"));
                }
            }
        }
        Ok((ev, names))
    }

    /// Options of the rail run: `solver.dt`, `solver.tolerance` and `max_iterations`; the cars
    /// start `solver.approach` before the deck, or (when 0) as far before it as the generated
    /// track reaches with the car's wheelsets all on it (`track.approach_m` − the longest
    /// wheelset extent); the free vibration is `solver.free_vibration` or one fundamental period.
    pub fn rail_options(&self, basis: &ModalBasis, ev: &RailEvent) -> Result<RailOptions> {
        let sv = &self.solver;
        super::check_time_step(sv.dt, sv.resolve_hz, basis, &[])
            .with_context(|| format!("{}: [solver]", self.origin))?;
        let extent = ev
            .cars
            .iter()
            .map(|c| 2.0 * (c.params.bogie_half_spacing + c.params.wheelbase_half))
            .fold(0.0, f64::max);
        let available = self.track.as_ref().map_or(f64::INFINITY, |t| t.approach_m) - extent;
        let approach = if sv.approach == 0.0 {
            available.clamp(0.0, 100.0)
        } else {
            sv.approach
        };
        if approach > available + 1e-9 {
            bail!(
                "{}: solver.approach = {approach} m, but the track is generated only track.approach_m = {} m before the deck and a car spans {extent} m: raise track.approach_m to at least {} m",
                self.origin,
                self.track.as_ref().map_or(0.0, |t| t.approach_m),
                approach + extent
            );
        }
        Ok(RailOptions {
            dt: sv.dt,
            approach,
            free_vibration: sv
                .free_vibration
                .unwrap_or(2.0 * std::f64::consts::PI / basis.omega[0]),
            tolerance: sv.tolerance,
            max_iterations: sv.max_iterations,
            record_histories: true,
            ..RailOptions::default()
        })
    }
}

impl Scenario {
    /// The wind on each car of [`Scenario::rail_event`] (its placement order): the car's
    /// `[trains.wind]`, None without one or with `enabled = false`.
    pub fn train_winds(&self) -> Result<Vec<Option<CarWind>>> {
        let mut out = Vec::new();
        for (i, t) in self.trains.iter().enumerate() {
            for (j, c) in t.cars.iter().enumerate() {
                let p = c.build(&format!("trains[{i}].cars[{j}]"))?;
                let w = t.wind.as_ref().and_then(|w| w.car(&p));
                out.extend((0..c.count).map(|_| w.clone()));
            }
        }
        Ok(out)
    }
}

/// The external loads of a wind-on rail event: the deck's wind (its record's modal loads, as for
/// road events) and the quasi-steady wind on each car with a [`CarWind`], read from the same
/// record at the car's centre (`point_wind`: linear in X between the load-grid points, the end
/// points' wind holding off the deck, and linear in time), the mean speed that of the record's
/// line (the deck height), the relative wind with the train's speed.
pub struct RailWindLoads<'s, 'a> {
    pub sample: &'s mut WindSample<'a>,
    /// Per placement: its wind and speed (m/s); None: no wind on that car.
    cars: Vec<Option<(CarWind, f64)>>,
}

impl<'s, 'a> RailWindLoads<'s, 'a> {
    /// The loads of `sample` with `cars[i]` on placement i of `event` (one entry per placement).
    pub fn new(
        sample: &'s mut WindSample<'a>,
        event: &RailEvent,
        cars: Vec<Option<CarWind>>,
    ) -> Result<Self> {
        if cars.len() != event.placements.len() {
            bail!(
                "train wind given for {} cars, the rail event has {}",
                cars.len(),
                event.placements.len()
            );
        }
        let cars = cars
            .into_iter()
            .zip(&event.placements)
            .map(|(w, p)| w.map(|w| (w, p.speed)))
            .collect();
        Ok(Self { sample, cars })
    }
}

impl ExternalLoads for RailWindLoads<'_, '_> {
    fn modal(&mut self, t: f64, q: &[f64], qd: &[f64], q_force: &mut [f64]) {
        self.sample.add_modal(t, q, qd, q_force);
    }

    fn vehicle(&mut self, t: f64, instance: usize, x_front: f64, force: &mut [f64]) {
        let Some(Some((w, v))) = self.cars.get(instance) else {
            return;
        };
        let field = &self.sample.field;
        let (u, vw) = if w.turbulence {
            point_wind(field, self.sample.t0, t, x_front - w.centre_behind_front)
        } else {
            (0.0, 0.0)
        };
        let s_w = self.sample.setup().aero.grid.s_w;
        let loads = w.loads(*v, s_w, field.mean + u, vw);
        w.add(&loads, force);
    }
}

/// One wind-on rail event: the coupled rail run, the deck's wind-only run on the same grid and
/// its statistics, as `scenario::wind::WindOutcome` for road events.
pub type RailWindOutcome = WindOutcome<RailResult>;

impl WindPeaks for RailResult {
    fn peaks(&self) -> &[crate::response::Peaks] {
        &self.peaks
    }
    fn peaks_sub(&self) -> &[crate::response::Peaks] {
        &self.peaks_sub
    }
    fn peaks_tot(&self) -> &[crate::response::Peaks] {
        &self.peaks_tot
    }
}

/// The road solver's options of the wind-only run of a rail event run with `opts`: its span
/// ([`rail_span`]) preceded by the spin-up ([`WindSetup::span_options`]).
pub fn rail_wind_options(
    setup: &WindSetup,
    basis: &ModalBasis,
    event: &RailEvent,
    opts: &RailOptions,
) -> SolverOptions {
    let base = SolverOptions {
        dt: opts.dt,
        record_histories: opts.record_histories,
        ..SolverOptions::default()
    };
    setup.span_options(basis, rail_span(basis, event, opts), &base)
}

/// The run length (s) of a wind-on rail event, spin-up included: what [`WindSetup::plan`] must
/// cover.
pub fn rail_wind_length(
    setup: &WindSetup,
    basis: &ModalBasis,
    event: &RailEvent,
    opts: &RailOptions,
) -> f64 {
    let o = rail_wind_options(setup, basis, event, opts);
    o.t_end.unwrap() - o.t_start.unwrap()
}

/// One wind-on rail event with the deck wind of seed `seed` (`plan` covering the run), exactly
/// the road events' path ([`WindSetup::run_event`]): the deck's wind-only run with its spin-up
/// ([`WindSetup::wind_only_run`], deck starting in the static state q̄), its state one step
/// before the event's start handed over to the coupled rail run (`RailOptions::resume`), the
/// wind-only response and R̄_w as the baselines of the peaks in [t₀, t₁]. `cars`: the wind on
/// each car (Scenario::train_winds). Histories when `opts.record_histories` (then with the
/// cars' wind loads).
#[allow(clippy::too_many_arguments)]
pub fn run_rail_wind(
    setup: &WindSetup,
    scratch: &mut Scratch,
    basis: &ModalBasis,
    extras: &ModalExtras,
    plan: &DeckWindPlan,
    seed: u64,
    event: &RailEvent,
    track: &TrackProfile,
    opts: &RailOptions,
    cars: Vec<Option<CarWind>>,
) -> Result<RailWindOutcome> {
    let road = rail_wind_options(setup, basis, event, opts);
    let (ts, te) = (road.t_start.unwrap(), road.t_end.unwrap());
    if te - ts > plan.duration + 1e-9 {
        bail!(
            "the deck wind record covers {:.1} s, the wind-on rail run lasts {:.1} s (spin-up \
             included): build the plan for the longest run",
            plan.duration,
            te - ts
        );
    }
    let mut wind = setup.sample(plan, seed, ts)?;
    let (wind_only, handed) = setup.wind_only_run(scratch, basis, extras, &road, &mut wind)?;
    let Some(state) = handed else {
        bail!(
            "[wind] spin_up_s = {} s is shorter than two time steps ({} s): a rail run takes the wind-only run's state over before its cars start; raise spin_up_s",
            setup.spin_up_s,
            2.0 * opts.dt
        );
    };
    let with_loads = cars.iter().any(Option::is_some);
    let ropts = RailOptions {
        t_start: Some(ts),
        t_end: Some(te),
        resume: Some(state),
        peak_window: road.peak_window,
        baselines: Baselines {
            series: Some(wind_only.responses.clone()),
            offset: Some(setup.mean_response.clone()),
        },
        car_load_histories: opts.record_histories && with_loads,
        ..opts.clone()
    };
    let mut loads = RailWindLoads::new(&mut wind, event, cars)?;
    let coupled = simulate_rail_with(basis, extras, event, track, &ropts, &mut loads)?;
    Ok(WindOutcome::new(coupled, wind_only))
}

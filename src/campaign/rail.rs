//! Rail campaigns (docs/campaign.md §Rail campaigns): samples of `[rail_traffic]` run by
//! `solver::rail::simulate_rail`, one window of rail traffic per sample.
//!
//! Sample i of campaign seed S draws its trains from `derive(S, RAIL_TRAFFIC, i)`
//! (`scenario::rail_traffic`) and its track irregularity from `derive(S, TRACK, i)`; its trains
//! become `[[trains]]` entries and the rail event of `Scenario::rail_event_of`, run with the
//! options of `Scenario::rail_options` (no histories). So a sample is bit for bit the event
//! `wvb simulate` runs for those `[[trains]]` with that track: `wvb simulate --seed S` uses
//! `derive(S, TRACK, 0)`, sample 0's track.

use anyhow::{anyhow, bail, Context, Result};

use super::Campaign;
use crate::bridge::ModalBasis;
use crate::field::track::{TrackPlan, TrackProfile};
use crate::output::samples::{
    RowPeaks, SampleRail, SampleRecord, SampleStatus, RAIL_INDEX_COLUMNS,
};
use crate::scenario::rail_traffic::{DrawnTrain, RailTrafficConfig};
use crate::scenario::track::TrainEntry;
use crate::scenario::Scenario;
use crate::shared::os::thread_cpu_seconds;
use crate::shared::seed::{derive, rng, RAIL_TRAFFIC, SAMPLE, TRACK};
use crate::solver::rail::{simulate_rail, CarSummary, RailEvent, RailOptions};
use crate::solver::{ModalExtras, Status};
use crate::traffic::dist::Sampler;

/// The names `solver::rail` gives the indices in a car's flags (`"<name> = <value> exceeds
/// <limit> (<code>)"`), in [`RAIL_INDEX_COLUMNS`] order.
const FLAG_NAMES: [&str; 8] = [
    "Q/P",
    "ΔP/P̄",
    "H (N)",
    "D",
    "vertical body acceleration (m/s²)",
    "lateral body acceleration (m/s²)",
    "Sperling W_z",
    "Sperling W_y",
];

/// The rail traffic shared by the samples of a rail campaign.
pub struct RailTraffic {
    pub config: RailTrafficConfig,
    /// The track irregularity generator (None: a perfect track).
    track: Option<TrackPlan>,
}

/// What sample i of a rail campaign runs: its drawn trains, as `[[trains]]` entries, their
/// event and car names, the run's options and the track.
pub struct RailSampleInputs {
    pub drawn: Vec<DrawnTrain>,
    pub trains: Vec<TrainEntry>,
    pub event: RailEvent,
    pub names: Vec<String>,
    pub opts: RailOptions,
    pub track: TrackProfile,
}

impl RailTraffic {
    /// Checks `[rail_traffic]` and the run options of each composition, builds the track
    /// generator, and returns it with a bound on a sample's duration (s) for the step limit.
    pub fn new(scenario: &Scenario, basis: &ModalBasis) -> Result<(Self, f64)> {
        let origin = &scenario.origin;
        let Some(config) = scenario.rail_traffic.clone() else {
            bail!("{origin}: no [rail_traffic] section");
        };
        scenario
            .validate_rail_traffic(&config)
            .with_context(|| origin.clone())?;
        // every composition once, as [[trains]]: the run options hold for any sample (the
        // approach depends on the longest car's extent)
        let probe: Vec<DrawnTrain> = (0..config.compositions.len())
            .map(|c| DrawnTrain {
                composition: c,
                track: 0,
                speed_mps: 1.0,
                entry_time: 0.0,
            })
            .collect();
        let (event, _) = scenario.rail_event_of(&config.trains(&probe))?;
        let opts = scenario.rail_options(basis, &event)?;
        // a sample's approach is `solver.approach`, or at most 100 m (docs/rail.md)
        let approach = match scenario.solver.approach {
            a if a > 0.0 => a,
            _ => 100.0,
        };
        let longest = config.window_s
            + (approach + basis.deck.length() + config.max_train_length_m())
                / config.min_speed_mps()
            + opts.free_vibration;
        let track = scenario.track_plan(basis)?;
        Ok((Self { config, track }, longest))
    }

    /// The trains of sample i of campaign seed `seed`.
    pub fn draw(&self, seed: u64, i: u64) -> Vec<DrawnTrain> {
        self.config
            .draw(&mut Sampler::new(rng(derive(seed, RAIL_TRAFFIC, i))))
    }

    /// The track of sample i (its own realisation, or a perfect track).
    pub fn track(&self, seed: u64, i: u64) -> TrackProfile {
        match &self.track {
            Some(plan) => plan.generate(derive(seed, TRACK, i)),
            None => TrackProfile::straight(),
        }
    }

    /// The `compositions` label of drawn trains.
    fn label(&self, drawn: &[DrawnTrain]) -> String {
        if drawn.is_empty() {
            return "none".into();
        }
        let names: Vec<&str> = drawn
            .iter()
            .map(|d| self.config.compositions[d.composition].name.as_str())
            .collect();
        names.join("+")
    }
}

/// The maxima of the indices over the cars, and the indices any car's flags exceed (an error
/// for a flag no index matches).
fn maxima(cars: &[CarSummary]) -> Result<([f64; 8], String)> {
    let mut m = [f64::NEG_INFINITY; 8];
    let mut hit = [false; 8];
    for c in cars {
        let v = [
            c.derailment,
            c.load_reduction,
            c.wheelset_lateral,
            c.overturning,
            c.body_acc_vertical,
            c.body_acc_lateral,
            c.sperling_vertical,
            c.sperling_lateral,
        ];
        for (a, b) in m.iter_mut().zip(v) {
            *a = a.max(b);
        }
        for f in &c.flags {
            let k = FLAG_NAMES
                .iter()
                .position(|n| f.starts_with(&format!("{n} = ")))
                .ok_or_else(|| {
                    anyhow!("the rail run flagged `{f}`, which no rail_exceeded index names")
                })?;
            hit[k] = true;
        }
    }
    let names: Vec<&str> = RAIL_INDEX_COLUMNS
        .iter()
        .zip(hit)
        .filter_map(|((_, n), h)| h.then_some(*n))
        .collect();
    let exceeded = if names.is_empty() {
        "none".into()
    } else {
        names.join("+")
    };
    Ok((m, exceeded))
}

impl Campaign {
    /// The rail traffic of a rail campaign (None for road traffic).
    pub fn rail_traffic(&self) -> Option<&RailTraffic> {
        match &self.source {
            super::Source::Rail(r) => Some(r),
            super::Source::Road(_) => None,
        }
    }

    /// What sample i of a rail campaign runs (exactly as [`Campaign::sample`] runs it); None for
    /// a window without trains.
    pub fn rail_sample_inputs(&self, i: u64) -> Result<Option<RailSampleInputs>> {
        let rail = self
            .rail_traffic()
            .ok_or_else(|| anyhow!("{}: not a rail campaign", self.scenario.origin))?;
        let drawn = rail.draw(self.config.seed, i);
        if drawn.is_empty() {
            return Ok(None);
        }
        self.rail_inputs(rail, i, drawn).map(Some)
    }

    fn rail_inputs(
        &self,
        rail: &RailTraffic,
        i: u64,
        drawn: Vec<DrawnTrain>,
    ) -> Result<RailSampleInputs> {
        let trains = rail.config.trains(&drawn);
        let (event, names) = self.scenario.rail_event_of(&trains)?;
        let opts = RailOptions {
            record_histories: false,
            ..self.scenario.rail_options(&self.basis, &event)?
        };
        Ok(RailSampleInputs {
            drawn,
            trains,
            event,
            names,
            opts,
            track: rail.track(self.config.seed, i),
        })
    }

    /// Sample i of a rail campaign (never panics on bad data: failures become the status).
    pub(super) fn rail_sample(&self, rail: &RailTraffic, i: u64) -> SampleRecord {
        let cpu0 = thread_cpu_seconds();
        let drawn = rail.draw(self.config.seed, i);
        let n_cars = |d: &DrawnTrain| -> u32 {
            rail.config.compositions[d.composition]
                .cars
                .iter()
                .map(|c| c.count as u32)
                .sum()
        };
        let n_vehicles: u32 = drawn.iter().map(n_cars).sum();
        let mut res = SampleRecord {
            sample_id: i,
            seed: derive(self.config.seed, SAMPLE, i),
            window_start_s: 0.0,
            n_vehicles,
            n_axles_total: 4 * n_vehicles,
            mean_speed_mps: if drawn.is_empty() {
                f64::NAN
            } else {
                drawn.iter().map(|d| d.speed_mps).sum::<f64>() / drawn.len() as f64
            },
            status: SampleStatus::Ok,
            message: String::new(),
            cpu_s: 0.0,
            mean_iterations: f64::NAN,
            max_body_acc_mps2: f64::NAN,
            peaks: vec![RowPeaks::default(); self.basis.responses.len()],
            wind: None,
            vehicles: None,
            rail: Some(SampleRail::none(drawn.len() as u32, rail.label(&drawn))),
        };
        if drawn.is_empty() {
            res.status = SampleStatus::Empty;
        } else {
            let outcome = (|| -> Result<Status> {
                let inp = self.rail_inputs(rail, i, drawn)?;
                let r = simulate_rail(
                    &self.basis,
                    &ModalExtras::default(),
                    &inp.event,
                    &inp.track,
                    &inp.opts,
                )?;
                for (row, p) in res.peaks.iter_mut().zip(&r.peaks) {
                    *row = RowPeaks {
                        static_peak: p.static_peak(),
                        dynamic_peak: p.dynamic_peak(),
                        t_dynamic_peak_s: p.t_dynamic_peak(),
                    };
                }
                res.mean_iterations = r.mean_iterations;
                let (m, exceeded) = maxima(&r.cars)?;
                res.max_body_acc_mps2 = m[4];
                if let Some(x) = res.rail.as_mut() {
                    x.maxima = m;
                    x.exceeded = exceeded;
                }
                Ok(r.status)
            })();
            (res.status, res.message) = match outcome {
                Ok(Status::Ok) => (SampleStatus::Ok, String::new()),
                Ok(s @ Status::NotConverged { .. }) => (SampleStatus::NotConverged, s.label()),
                Ok(s @ Status::Diverged { .. }) => (SampleStatus::Diverged, s.label()),
                Err(e) => (SampleStatus::Error, format!("{e:#}")),
            };
        }
        res.cpu_s = thread_cpu_seconds() - cpu0;
        res
    }
}

/// The `track` label of the rows of a rail campaign: the spectrum (and FRA class), or
/// `perfect` without `[track]`.
pub fn track_label(scenario: &Scenario) -> String {
    use crate::field::track::TrackSpectrumKind;
    match &scenario.track {
        None => "perfect".into(),
        Some(t) => match t.spectrum {
            TrackSpectrumKind::Fra => format!("FRA {}", t.class),
            TrackSpectrumKind::GermanLow => "german-low".into(),
            TrackSpectrumKind::GermanHigh => "german-high".into(),
        },
    }
}

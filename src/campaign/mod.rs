//! Monte Carlo campaigns: the sample plan, the checks before any sample runs, the parallel
//! fan-out, progress, the lock, resume and shards (see [`store`]), and the failed-share verdict.
//!
//! A sample is the unit of parallelism, randomness, failure and restart. Sample i of campaign
//! seed S draws its streams by the rule of [`crate::shared::seed`] (recorded seed, traffic
//! window, roughness), so every result is a pure function of (scenario, S, i), whatever the
//! thread count, order or sharding. The modal basis is built once per campaign and shared
//! read-only by all samples. A rail campaign (`[rail_traffic]`, [`rail`]) draws trains instead
//! of road traffic windows and shares everything else.

pub mod aggregate;
pub mod lock;
pub mod preflight;
pub mod rail;
pub mod slurm;
pub mod store;
pub mod synthetic;
pub mod wind;

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context, Result};
use rayon::prelude::*;

use crate::bridge::{ModalBasis, ModeDirection};
use crate::field::roughness::RoughnessPlan;
use crate::field::RoadProfile;
use crate::output::samples::{
    has_column, rows_above, samples_table, Factor, ResponseLabel, RowPeaks, SampleRecord,
    SampleStatus, SampleVehicles, SampleWind, WindPeaks,
};
use crate::output::table::Table;
use crate::scenario::{plausible, CampaignConfig, Scenario};
use crate::shared::os::{process_cpu_seconds, thread_cpu_seconds};
use crate::shared::seed::{derive, ROUGHNESS, SAMPLE, WIND};
use crate::solver::{
    simulate_in, Event, ModalExtras, NoLoads, Placement, Scratch, SimResult, SolverOptions, Status,
};
use crate::traffic::record::LaneNumbering;
use crate::traffic::window::{TrafficSampler, WindowMode};
use crate::traffic::{Format, VehicleRecord};
use aggregate::{CampaignFacts, Manifest};
use lock::Lock;
use preflight::{VehicleCheck, VehiclePlan};
use store::{RunId, Shard, ShardInfo, Store};

/// Most samples a campaign may have (the merged table is held in memory): split larger studies
/// into several campaigns with different seeds.
pub const MAX_SAMPLES: u64 = 10_000_000;
/// Most rows (samples × responses) a campaign's table may have.
pub const MAX_ROWS: u64 = 60_000_000;

/// Refuses a campaign whose table (samples × responses rows) would exceed [`MAX_ROWS`].
fn check_rows(origin: &str, total: u64, responses: usize) -> Result<()> {
    let rows = total.saturating_mul(responses as u64);
    if rows > MAX_ROWS {
        bail!(
            "{origin}: {total} samples × {responses} responses = {rows} rows, more than the {MAX_ROWS} a campaign table can hold in memory: fewer samples or response points, or several campaigns"
        );
    }
    Ok(())
}

/// Command-line overrides of a run.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    pub samples: Option<u64>,
    pub seed: Option<u64>,
    pub out: Option<PathBuf>,
    pub threads: Option<usize>,
    pub shard: Option<Shard>,
    pub resume: bool,
    pub quiet: bool,
}

/// Worker threads: `--threads`, else SLURM_CPUS_PER_TASK, else every core.
pub fn thread_count(requested: Option<usize>) -> usize {
    if let Some(t) = requested.filter(|&t| t > 0) {
        return t;
    }
    if let Some(t) = std::env::var("SLURM_CPUS_PER_TASK")
        .ok()
        .and_then(|s| s.trim().parse::<usize>().ok())
        .filter(|&t| t > 0)
    {
        return t;
    }
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

/// A campaign ready to run: everything shared by the samples.
pub struct Campaign {
    pub scenario: Scenario,
    pub config: CampaignConfig,
    pub basis: ModalBasis,
    source: Source,
    roughness: Option<RoughnessPlan>,
    opts: SolverOptions,
    plan: VehiclePlan,
    pub run: RunId,
    pub out: PathBuf,
    deck_length: f64,
    labels: Vec<ResponseLabel>,
    order: Vec<usize>,
    facts: CampaignFacts,
    /// The wind of a wind-on campaign (`[wind]`), built once per mean speed.
    wind: Option<wind::CampaignWindRuns>,
}

/// Where a campaign's samples come from.
enum Source {
    /// Road traffic windows (`[traffic]`).
    Road(Box<TrafficSampler>),
    /// Rail traffic windows (`[rail_traffic]`).
    Rail(Box<rail::RailTraffic>),
}

/// What the traffic source contributes to a campaign (see [`Campaign::assemble`]).
struct Parts {
    /// Samples in all (a wind-on campaign's sub-campaigns included).
    total: u64,
    traffic_file: Option<String>,
    traffic_hash: Option<String>,
    records_skipped: u64,
    records_filtered: u64,
    vehicles_mapped: BTreeMap<String, u64>,
    warnings: Vec<String>,
    roughness: Option<RoughnessPlan>,
    opts: SolverOptions,
    plan: VehiclePlan,
    wind: Option<wind::CampaignWindRuns>,
    source: Source,
}

/// A campaign that finished but whose failed-sample share is above its limit.
#[derive(Debug, thiserror::Error)]
#[error("{failed} of {samples} samples failed ({:.2} %), above [campaign] max_failed_share = {:.2} %: the statistics describe only the other samples; see the `status` and `message` columns of {}/samples.parquet", 100.0 * *failed as f64 / *samples as f64, 100.0 * limit, out.display())]
pub struct TooManyFailed {
    pub failed: u64,
    pub samples: u64,
    pub limit: f64,
    pub out: PathBuf,
}

/// One sample's coupled run: windless, or wind-on with its wind-only run and statistics.
#[derive(Debug, Clone)]
pub enum SampleRun {
    Windless(Box<SimResult>),
    Windy(Box<crate::scenario::wind::WindOutcome>),
}

impl SampleRun {
    /// The coupled run (with traffic).
    pub fn coupled(&self) -> &SimResult {
        match self {
            SampleRun::Windless(r) => r,
            SampleRun::Windy(o) => &o.coupled,
        }
    }
}

impl Campaign {
    /// The vehicles move freely sideways on slip-angle tyres: the samples carry the lateral
    /// columns.
    fn free_lateral(&self) -> bool {
        self.scenario.solver.tyre_lateral == crate::solver::TyreLateral::Slip
    }

    /// Validates the scenario's campaign sections, checks the traffic against the vehicle model
    /// and the bridge, and builds the shared parts (the modal basis once). Fails before any
    /// sample runs.
    pub fn new(scenario: Scenario, ov: &Overrides) -> Result<Self> {
        let origin = scenario.origin.clone();
        let mut config = scenario.campaign.clone().ok_or_else(|| {
            anyhow!("{origin}: no [campaign] section: add `[campaign]` with `samples = N`")
        })?;
        if let Some(s) = ov.samples {
            config.samples = s;
        }
        if let Some(s) = ov.seed {
            config.seed = s;
        }
        if !scenario.trains.is_empty() {
            bail!(
                "{origin}: [[trains]] is set, but [[trains]] is the single rail event of `wvb simulate`; a campaign draws its trains from [rail_traffic] (docs/campaign.md §Rail campaigns): remove [[trains]]"
            );
        }
        if config.samples == 0 {
            bail!("{origin}: campaign.samples must be at least 1");
        }
        if config.samples > MAX_SAMPLES {
            bail!(
                "{origin}: campaign.samples = {} is more than the {MAX_SAMPLES} one campaign can hold: split the study into campaigns of different seeds (each a few hundred thousand samples at most)",
                config.samples
            );
        }
        if config.batch == 0 {
            bail!("{origin}: campaign.batch must be at least 1");
        }
        if !(config.characteristic_fractile > 0.0 && config.characteristic_fractile < 1.0) {
            bail!("{origin}: campaign.characteristic_fractile must be in (0, 1)");
        }
        if let Some(seat) = config.seat_offset_m {
            if !seat.iter().all(|v| v.is_finite()) {
                bail!("{origin}: campaign.seat_offset_m = {seat:?} must be three finite lengths (m), e.g. [3.0, 0.5, 1.0]");
            }
        }
        if !(0.0..=1.0).contains(&config.max_failed_share) {
            bail!(
                "{origin}: campaign.max_failed_share = {} must be a share in [0, 1] (0.01 = 1 %)",
                config.max_failed_share
            );
        }
        if scenario.rail_traffic.is_some() {
            return Self::new_rail(scenario, config, ov);
        }
        let traffic = scenario.traffic.clone().ok_or_else(|| {
            anyhow!("{origin}: no [traffic] section: a campaign needs a traffic source ([traffic], or [rail_traffic] for trains)")
        })?;
        // formats that number lanes within each direction count the road's lanes from the
        // bridge unless [traffic] n_lanes says otherwise
        let mut reading = traffic.clone();
        let per_direction = traffic
            .format
            .or_else(|| traffic.records.as_deref().and_then(Format::from_path))
            .is_some_and(|f| f.lane_numbering() == LaneNumbering::PerDirection);
        if per_direction && reading.n_lanes.is_none() && reading.lane_map.is_none() {
            reading.n_lanes = Some(scenario.bridge.lane_count() as u32);
        }
        let sampler = TrafficSampler::new(&reading, &scenario.base_dir)
            .with_context(|| format!("{origin}: [traffic]"))?;
        let basis = scenario.modal_basis()?;
        scenario.check_responses(&basis)?;
        let speeds = match (&scenario.wind, &config.wind) {
            (Some(_), Some(cw)) => Some(cw.plan().map_err(|e| anyhow!("{origin}: {e}"))?),
            _ => None,
        };
        let total = speeds
            .as_ref()
            .map_or(config.samples, |p| p.total_samples(config.samples));
        check_rows(&origin, total, basis.responses.len())?;
        let deck_length = basis.deck.length();
        let plan = VehiclePlan::new(&config);
        let mut warnings = scenario.warnings();
        warnings.extend(scenario.deck_warnings(&basis));
        let check: VehicleCheck = match (sampler.records(), sampler.fleet()) {
            (Some(records), _) => {
                let mut used: BTreeMap<u32, u64> = BTreeMap::new();
                for r in records {
                    *used.entry(r.lane).or_insert(0) += 1;
                }
                preflight::check_lanes(&scenario, &used).with_context(|| origin.clone())?;
                warnings.extend(preflight::record_warnings(records));
                preflight::check_records(records, &config, &plan)
                    .with_context(|| format!("{origin}: the traffic records"))?
            }
            (None, Some(model)) => {
                let used = model.lanes.iter().map(|l| (l.lane, 0)).collect();
                preflight::check_lanes(&scenario, &used).with_context(|| origin.clone())?;
                preflight::check_fleet(model, &config, &plan)
                    .with_context(|| format!("{origin}: the fleet model"))?
            }
            (None, None) => bail!("{origin}: [traffic] has neither records nor a fleet model"),
        };
        let mut opts = scenario.solver_options(&basis, &check.representatives)?;
        if traffic.mode == WindowMode::Continuous {
            opts.peak_window = Some((0.0, traffic.length_s));
        }
        // the longest sample: a full window, then the slowest body across the deck and the
        // free vibration
        let slowest = sampler
            .records()
            .map(|r| r.iter().map(|v| v.speed_mps).fold(f64::INFINITY, f64::min))
            .or_else(|| {
                sampler.fleet().map(|m| {
                    m.lanes
                        .iter()
                        .map(|l| l.speed.min_mps)
                        .fold(f64::INFINITY, f64::min)
                })
            })
            .map(|v| traffic.speed_mps.unwrap_or(v))
            .unwrap_or(1.0);
        let longest =
            traffic.length_s + (deck_length + opts.approach + 60.0) / slowest + opts.free_vibration;
        let spin_up = scenario.wind.as_ref().map_or(0.0, |w| w.spin_up_s);
        let steps = (longest + spin_up) / opts.dt;
        if !(steps <= crate::scenario::MAX_STEPS) {
            bail!(
                "{origin}: a sample would run {steps:.3e} time steps of {} s (limit {:e}): shorten traffic.length_s, or check solver.dt and the speeds",
                opts.dt,
                crate::scenario::MAX_STEPS
            );
        }
        let wind = wind::CampaignWindRuns::new(&scenario, &basis, &config, longest, opts.dt)?;
        if let Some(map) = wind.as_ref().and_then(|w| w.vehicles.as_ref()) {
            let mut counts: BTreeMap<usize, u64> = BTreeMap::new();
            let what = match (sampler.records(), sampler.fleet()) {
                (Some(records), _) => {
                    for r in records {
                        *counts.entry(r.n_axles()).or_insert(0) += 1;
                    }
                    "records"
                }
                (None, Some(model)) => {
                    for c in &model.classes {
                        *counts.entry(c.n_axles).or_insert(0) += 1;
                    }
                    "fleet classes"
                }
                (None, None) => "",
            };
            map.check(&counts, what).with_context(|| origin.clone())?;
        }
        let input = sampler.input();
        let traffic_file = input.file.as_ref().map(|p| {
            std::fs::canonicalize(p)
                .unwrap_or_else(|_| p.clone())
                .display()
                .to_string()
        });
        let parts = Parts {
            total,
            traffic_file,
            traffic_hash: input.content_hash.clone(),
            records_skipped: input.report.as_ref().map_or(0, |r| r.skipped.len() as u64),
            records_filtered: sampler.filtered() as u64,
            vehicles_mapped: check.mapped.clone(),
            warnings,
            roughness: scenario.roughness_plan(&basis)?,
            opts,
            plan,
            wind,
            source: Source::Road(Box::new(sampler)),
        };
        Self::assemble(scenario, config, basis, ov, parts)
    }

    /// A rail campaign (`[rail_traffic]`): checks what it cannot combine with, the rail
    /// traffic and the step limit, then builds the shared parts as a road campaign does.
    fn new_rail(scenario: Scenario, config: CampaignConfig, ov: &Overrides) -> Result<Self> {
        let origin = scenario.origin.clone();
        for (set, what) in [
            (scenario.traffic.is_some(), "[traffic] (road traffic)"),
            (
                scenario.roughness.is_some(),
                "[roughness] (road roughness; the rails take [track])",
            ),
            (
                scenario.wind.is_some(),
                "[wind] (wind on rail campaigns is not yet done)",
            ),
            (!scenario.vehicles.is_empty(), "[[vehicles]]"),
            (config.wind.is_some(), "[campaign.wind]"),
            (
                config.vehicle_wind_classes.is_some(),
                "[campaign] vehicle_wind_classes",
            ),
        ] {
            if set {
                bail!("{origin}: [rail_traffic] is set, and so is {what}: a rail campaign runs the trains of [rail_traffic] alone; remove {what}, or [rail_traffic] for a road campaign");
            }
        }
        let basis = scenario.modal_basis()?;
        scenario.check_responses(&basis)?;
        check_rows(&origin, config.samples, basis.responses.len())?;
        let (rail, longest) = rail::RailTraffic::new(&scenario, &basis)?;
        let steps = longest / scenario.solver.dt;
        if !(steps <= crate::scenario::MAX_STEPS) {
            bail!(
                "{origin}: a sample would run up to {steps:.3e} time steps of {} s (limit {:e}): shorten rail_traffic.window_s, or check solver.dt and the train speeds",
                scenario.solver.dt,
                crate::scenario::MAX_STEPS
            );
        }
        let mut warnings = scenario.warnings();
        warnings.extend(scenario.deck_warnings(&basis));
        let parts = Parts {
            total: config.samples,
            traffic_file: None,
            traffic_hash: None,
            records_skipped: 0,
            records_filtered: 0,
            vehicles_mapped: BTreeMap::new(),
            warnings,
            roughness: None,
            opts: scenario.solver_options(&basis, &[])?,
            plan: VehiclePlan::new(&config),
            wind: None,
            source: Source::Rail(Box::new(rail)),
        };
        Self::assemble(scenario, config, basis, ov, parts)
    }

    /// The campaign of checked inputs: its identity, output directory, row order and facts.
    fn assemble(
        scenario: Scenario,
        config: CampaignConfig,
        basis: ModalBasis,
        ov: &Overrides,
        parts: Parts,
    ) -> Result<Self> {
        let shard = ov.shard.unwrap_or(Shard::WHOLE);
        let canonical = toml::to_string(&scenario)
            .map_err(|e| anyhow!("cannot serialise the scenario: {e}"))?;
        let scenario = Scenario {
            campaign: Some(config.clone()),
            ..scenario
        };
        let run = RunId {
            scenario_name: scenario.name.clone(),
            scenario_hash: crate::shared::fnv1a(
                format!(
                    "{canonical}\nseed={}\nsamples={}",
                    config.seed, config.samples
                )
                .as_bytes(),
            ),
            traffic_file: parts.traffic_file,
            traffic_hash: parts.traffic_hash,
            wvb_version: env!("CARGO_PKG_VERSION").to_string(),
            seed: config.seed,
            samples: parts.total,
            shard,
        };
        let out = ov
            .out
            .clone()
            .or(config.out.clone())
            .unwrap_or_else(|| PathBuf::from("results").join(&scenario.name));
        let labels: Vec<ResponseLabel> = basis
            .responses
            .iter()
            .map(|r| ResponseLabel {
                span: r.span.clone(),
                point: r.point.clone(),
                quantity: r.quantity,
            })
            .collect();
        let mut order: Vec<usize> = (0..labels.len()).collect();
        order.sort_by(|&a, &b| {
            (&labels[a].point, labels[a].quantity.as_str())
                .cmp(&(&labels[b].point, labels[b].quantity.as_str()))
        });
        let f1_hz = basis
            .modes
            .iter()
            .find(|m| m.direction == ModeDirection::Vertical)
            .map(|m| m.frequency_hz);
        let facts = CampaignFacts {
            scenario: toml::to_string(&scenario)
                .map_err(|e| anyhow!("cannot serialise the scenario: {e}"))?,
            scenario_dir: std::fs::canonicalize(&scenario.base_dir)
                .unwrap_or_else(|_| scenario.base_dir.clone())
                .to_string_lossy()
                .to_string(),
            max_failed_share: config.max_failed_share,
            records_skipped: parts.records_skipped,
            records_filtered: parts.records_filtered,
            vehicles_mapped: parts.vehicles_mapped,
            f1_hz,
            span_lengths_m: scenario.bridge.span_lengths(),
            warnings: parts.warnings,
            wind: parts.wind.as_ref().map(|w| w.facts()).transpose()?,
        };
        Ok(Self {
            scenario,
            config,
            deck_length: basis.deck.length(),
            basis,
            source: parts.source,
            roughness: parts.roughness,
            opts: parts.opts,
            plan: parts.plan,
            run,
            out,
            labels,
            order,
            facts,
            wind: parts.wind,
        })
    }

    /// The scenario as TOML with the run's overrides applied (what the manifest records).
    pub fn canonical_scenario(&self) -> &str {
        &self.facts.scenario
    }

    /// Warnings about the inputs (printed before the run, recorded in the manifest).
    pub fn warnings(&self) -> &[String] {
        &self.facts.warnings
    }

    /// What the checks before the run did (skipped, filtered and mapped records), in words.
    pub fn input_notes(&self) -> Vec<String> {
        let mut notes = Vec::new();
        let Source::Road(sampler) = &self.source else {
            return notes;
        };
        if let Some(r) = &sampler.input().report {
            if !r.skipped.is_empty() {
                notes.push(format!(
                    "skipped {} malformed row(s) of {} ([traffic] lenient = true), e.g. {}",
                    r.skipped.len(),
                    r.file,
                    r.skipped[0].reason
                ));
            }
        }
        if sampler.filtered() > 0 {
            notes.push(format!(
                "[traffic.filter] dropped {} vehicle(s)",
                sampler.filtered()
            ));
        }
        for (why, n) in &self.facts.vehicles_mapped {
            notes.push(format!(
                "{n} record(s) run as moving forces ([campaign] unbuildable): {why}"
            ));
        }
        notes
    }

    /// The provenance written into every table of this campaign.
    fn provenance(&self) -> BTreeMap<String, String> {
        crate::output::table::provenance(&[
            ("wvb_scenario_hash", self.run.scenario_hash.clone()),
            (
                "wvb_records_hash",
                self.run.traffic_hash.clone().unwrap_or_default(),
            ),
            ("wvb_campaign_seed", self.run.seed.to_string()),
            (store::META_CAMPAIGN, self.run.fingerprint()),
            (store::META_SHARD, self.run.shard.label()),
        ])
    }

    /// Runs one sample (never panics on bad data: failures become the status and message).
    pub fn sample(&self, i: u64, scratch: &mut Scratch) -> SampleRecord {
        let sampler = match &self.source {
            Source::Road(s) => s,
            Source::Rail(r) => return self.rail_sample(r, i),
        };
        let cpu0 = thread_cpu_seconds();
        // the speed of a wind-on sample, and the index its random streams are drawn from
        let (speed, j) = match &self.wind {
            Some(w) => {
                let (k, j) = w.pick(self.config.seed, i, self.config.samples);
                (Some(k), j)
            }
            None => (None, i),
        };
        let seed = derive(self.config.seed, SAMPLE, j);
        let window = sampler.window(j, self.config.seed, self.deck_length);
        let n_vehicles = window.vehicles.len() as u32;
        let n_axles_total = window.vehicles.iter().map(|v| v.n_axles() as u32).sum();
        let mean_speed = if window.vehicles.is_empty() {
            f64::NAN
        } else {
            window.vehicles.iter().map(|v| v.speed_mps).sum::<f64>() / n_vehicles as f64
        };
        let mut res = SampleRecord {
            sample_id: i,
            seed,
            window_start_s: window.start_s,
            n_vehicles,
            n_axles_total,
            mean_speed_mps: mean_speed,
            status: SampleStatus::Ok,
            message: String::new(),
            cpu_s: 0.0,
            mean_iterations: f64::NAN,
            max_body_acc_mps2: f64::NAN,
            peaks: vec![RowPeaks::default(); self.basis.responses.len()],
            wind: speed.zip(self.wind.as_ref()).map(|(k, w)| SampleWind {
                speed_mps: w.setups[k].speed,
                rows: vec![WindPeaks::default(); self.basis.responses.len()],
            }),
            vehicles: self
                .scenario
                .vehicle_outputs()
                .then(|| SampleVehicles::none().free_lateral(self.free_lateral())),
            rail: None,
        };
        if window.vehicles.is_empty() {
            res.status = SampleStatus::Empty;
        } else {
            let outcome = (|| -> Result<Status> {
                let event = self.event(&window.vehicles)?;
                let road = self.road(j);
                let ran = self.run_window(
                    speed,
                    j,
                    &window.vehicles,
                    &event,
                    &road,
                    scratch,
                    &self.opts,
                )?;
                if let (Some(sw), SampleRun::Windy(o)) = (res.wind.as_mut(), &ran) {
                    for (jr, row) in sw.rows.iter_mut().enumerate() {
                        let st = o.stats[jr];
                        *row = WindPeaks {
                            dynamic_peak_sub: o.coupled.peaks_sub[jr].dynamic_peak(),
                            dynamic_peak_tot: o.coupled.peaks_tot[jr].dynamic_peak(),
                            mean: st.mean,
                            rms: st.rms,
                            peak: st.peak,
                        };
                    }
                }
                let r = ran.coupled();
                for (j, p) in r.peaks.iter().enumerate() {
                    res.peaks[j] = RowPeaks {
                        static_peak: p.static_peak(),
                        dynamic_peak: p.dynamic_peak(),
                        t_dynamic_peak_s: p.t_dynamic_peak(),
                    };
                }
                res.mean_iterations = r.mean_iterations;
                if let Some(v) = res.vehicles.as_mut() {
                    *v = SampleVehicles::of(&r.vehicles).free_lateral(self.free_lateral());
                }
                if event.models.iter().any(|m| m.body_vertical.is_some()) {
                    res.max_body_acc_mps2 = r
                        .max_vehicle_acceleration
                        .iter()
                        .copied()
                        .fold(0.0, f64::max);
                }
                Ok(r.status.clone())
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

    /// The coupled run of a window, as every sample runs it: windless, or (speed index `speed`)
    /// the deck wind of stream `j` with the vehicle wind of its records, through
    /// `WindSetup::run_event`. `opts` are the campaign's solver options, or those with
    /// histories for `wvb simulate --sample`.
    #[allow(clippy::too_many_arguments)]
    fn run_window(
        &self,
        speed: Option<usize>,
        j: u64,
        records: &[VehicleRecord],
        event: &Event,
        road: &RoadProfile,
        scratch: &mut Scratch,
        opts: &SolverOptions,
    ) -> Result<SampleRun> {
        Ok(match (speed, &self.wind) {
            (Some(k), Some(w)) => {
                let vehicles = w
                    .vehicles
                    .as_ref()
                    .map(|m| m.wind(records, event))
                    .transpose()?;
                SampleRun::Windy(Box::new(w.setups[k].run_event(
                    scratch,
                    &self.basis,
                    &w.extras[k],
                    &w.plans[k],
                    derive(self.config.seed, WIND, j),
                    event,
                    road,
                    opts,
                    vehicles,
                )?))
            }
            _ => SampleRun::Windless(Box::new(simulate_in(
                scratch,
                &self.basis,
                &ModalExtras::default(),
                event,
                road,
                opts,
                &mut NoLoads,
            )?)),
        })
    }

    /// Sample i run again as the campaign ran it, with histories (`wvb simulate --sample`): its
    /// event, the run (the same peaks, bit for bit, as its rows in samples.parquet), and its
    /// wind speed; None for an empty window.
    pub fn simulate_sample(&self, i: u64) -> Result<Option<(Event, SampleRun, Option<f64>)>> {
        let (speed, j) = match &self.wind {
            Some(w) => {
                let (k, j) = w.pick(self.config.seed, i, self.config.samples);
                (Some(k), j)
            }
            None => (None, i),
        };
        let window = self
            .road_sampler()?
            .window(j, self.config.seed, self.deck_length);
        if window.vehicles.is_empty() {
            return Ok(None);
        }
        let event = self.event(&window.vehicles)?;
        let opts = SolverOptions {
            record_histories: true,
            ..self.opts.clone()
        };
        let ran = self.run_window(
            speed,
            j,
            &window.vehicles,
            &event,
            &self.road(j),
            &mut Scratch::default(),
            &opts,
        )?;
        let u = speed
            .zip(self.wind.as_ref())
            .map(|(k, w)| w.setups[k].speed);
        Ok(Some((event, ran, u)))
    }

    /// The wind runs shared by the wind-on samples (None for a windless campaign).
    pub fn wind_runs(&self) -> Option<&wind::CampaignWindRuns> {
        self.wind.as_ref()
    }

    /// Thread CPU seconds of sample i's deck wind: the field and its modal loads, and the
    /// wind-only run on the sample's grid (what a wind-on sample adds besides the extras in the
    /// coupled run); None for a windless campaign or an empty window. For `wvb bench --wind`.
    pub fn wind_only_cpu(&self, i: u64, scratch: &mut Scratch) -> Result<Option<(f64, f64)>> {
        let Some(w) = &self.wind else { return Ok(None) };
        let (k, j) = w.pick(self.config.seed, i, self.config.samples);
        let window = self
            .road_sampler()?
            .window(j, self.config.seed, self.deck_length);
        if window.vehicles.is_empty() {
            return Ok(None);
        }
        let event = self.event(&window.vehicles)?;
        let setup = &w.setups[k];
        let opts = setup.event_options(&self.basis, &event, &self.opts);
        let c0 = thread_cpu_seconds();
        let mut loads = setup.sample(
            &w.plans[k],
            derive(self.config.seed, WIND, j),
            opts.t_start.unwrap_or(0.0),
        )?;
        let c1 = thread_cpu_seconds();
        setup.wind_only_run(scratch, &self.basis, &w.extras[k], &opts, &mut loads)?;
        Ok(Some((c1 - c0, thread_cpu_seconds() - c1)))
    }

    /// The traffic sampler of a road campaign (an error for a rail campaign, whose samples
    /// [`Campaign::rail_sample_inputs`] describes).
    fn road_sampler(&self) -> Result<&TrafficSampler> {
        match &self.source {
            Source::Road(s) => Ok(s),
            Source::Rail(_) => bail!(
                "{}: a rail campaign's samples are trains, not road traffic windows: use `Campaign::rail_sample_inputs`",
                self.scenario.origin
            ),
        }
    }

    /// Sample i's road profile (its own roughness realisation, or smooth).
    fn road(&self, i: u64) -> RoadProfile {
        match &self.roughness {
            Some(plan) => plan.generate(derive(self.config.seed, ROUGHNESS, i)),
            None => RoadProfile::smooth(),
        }
    }

    /// What sample i simulates — its event (None for an empty window) and road — for timing
    /// the solver alone (`wvb bench --sutong-rush`); with [`Campaign::basis`] and
    /// [`Campaign::solver_options`] it is exactly the sample's `simulate` call.
    /// (For a wind-on campaign: the traffic and road of the index the sample draws them from.)
    pub fn sample_inputs(&self, i: u64) -> Result<Option<(Event, RoadProfile)>> {
        let j = match &self.wind {
            Some(w) => w.pick(self.config.seed, i, self.config.samples).1,
            None => i,
        };
        let window = self
            .road_sampler()?
            .window(j, self.config.seed, self.deck_length);
        if window.vehicles.is_empty() {
            return Ok(None);
        }
        Ok(Some((self.event(&window.vehicles)?, self.road(j))))
    }

    /// The sample with the most axles on the deck (the rush hour of a traffic day), as
    /// (axles, sample index, event, road); None when no window has vehicles. For benches.
    pub fn busiest_sample(&self) -> Result<Option<(usize, u64, Event, RoadProfile)>> {
        let mut best: Option<(usize, u64, Event, RoadProfile)> = None;
        for i in 0..self.config.samples {
            if let Some((event, road)) = self.sample_inputs(i)? {
                let axles: usize = event
                    .models
                    .iter()
                    .map(|m| m.contacts.iter().map(|c| c.axle + 1).max().unwrap_or(0))
                    .sum();
                if best.as_ref().is_none_or(|(a, ..)| axles > *a) {
                    best = Some((axles, i, event, road));
                }
            }
        }
        Ok(best)
    }

    /// The campaign's modal basis (shared by every sample).
    pub fn basis(&self) -> &ModalBasis {
        &self.basis
    }

    /// The solver options of a windless sample.
    pub fn solver_options(&self) -> &SolverOptions {
        &self.opts
    }

    /// The vehicles of a window as an event (their models and deck lanes were checked before
    /// the run).
    fn event(&self, vehicles: &[VehicleRecord]) -> Result<Event> {
        let mut ev = Event::default();
        for (k, v) in vehicles.iter().enumerate() {
            let (model, _) = self.plan.build(v, &format!("vehicle {k}"))?;
            ev.models.push(model);
            let lane = v.lane as usize;
            let Some(lane_y) = self.scenario.bridge.lane_y(lane) else {
                bail!(
                    "vehicle {k} is in deck lane {lane}, but bridge.lanes defines {} lane(s)",
                    self.scenario.bridge.lane_count()
                );
            };
            ev.placements.push(Placement {
                model: k,
                lane_y,
                direction: v.direction,
                speed: v.speed_mps,
                entry_time: v.time_s,
            });
        }
        Ok(ev)
    }

    /// Column values that describe the scenario factors of every row.
    fn factor_columns(&self) -> Vec<(String, Factor)> {
        let mut f: Vec<(String, Factor)> = Vec::new();
        let speed = self
            .scenario
            .traffic
            .as_ref()
            .and_then(|t| t.speed_mps)
            .map_or(f64::NAN, |v| v * 3.6);
        f.push(("speed_kmh".into(), Factor::Number(speed)));
        match &self.source {
            Source::Road(_) => {
                let rough = match &self.scenario.roughness {
                    None => "smooth".to_string(),
                    Some(r) => roughness_label(r),
                };
                f.push(("roughness".into(), Factor::Label(rough)));
            }
            Source::Rail(_) => f.push((
                "track".into(),
                Factor::Label(rail::track_label(&self.scenario)),
            )),
        }
        for (k, v) in &self.config.factors {
            f.push((k.clone(), Factor::Label(v.clone())));
        }
        f
    }

    /// Rows of a batch of samples (one per sample × response point × quantity), with the
    /// campaign's provenance.
    pub fn rows(&self, batch: &[SampleRecord]) -> Table {
        let mut t = samples_table(batch, &self.labels, &self.order, &self.factor_columns());
        t.metadata = self.provenance();
        t
    }
}

/// A short label of a roughness setting: the ISO class, or the Dodds–Robson coefficient.
fn roughness_label(r: &crate::field::roughness::RoughnessConfig) -> String {
    use crate::field::roughness::RoadSpectrumKind;
    match (r.spectrum, r.gd_n0, r.a) {
        (RoadSpectrumKind::Iso8608, Some(g), _) => format!("Gd(n0)={g:e}"),
        (RoadSpectrumKind::Iso8608, None, _) => format!("ISO {}", r.class),
        (_, _, Some(a)) => format!("A={a:e}"),
        _ => "dodds-robson".into(),
    }
}

/// The scenario file stored beside the results of every run.
pub const SCENARIO_FILE: &str = "scenario.json";

/// The scenario of a run and the directory its relative paths resolve against, with the facts
/// the manifest needs (so `wvb merge` needs no modal basis).
#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct ScenarioRecord {
    scenario: String,
    dir: String,
    max_failed_share: f64,
    records_skipped: u64,
    records_filtered: u64,
    vehicles_mapped: BTreeMap<String, u64>,
    f1_hz: Option<f64>,
    span_lengths_m: BTreeMap<String, f64>,
    warnings: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    wind: Option<aggregate::WindFacts>,
}

impl ScenarioRecord {
    fn of(f: &CampaignFacts) -> Self {
        Self {
            scenario: f.scenario.clone(),
            dir: f.scenario_dir.clone(),
            max_failed_share: f.max_failed_share,
            records_skipped: f.records_skipped,
            records_filtered: f.records_filtered,
            vehicles_mapped: f.vehicles_mapped.clone(),
            f1_hz: f.f1_hz,
            span_lengths_m: f.span_lengths_m.clone(),
            warnings: f.warnings.clone(),
            wind: f.wind.clone(),
        }
    }

    fn facts(self) -> CampaignFacts {
        CampaignFacts {
            scenario: self.scenario,
            scenario_dir: self.dir,
            max_failed_share: self.max_failed_share,
            records_skipped: self.records_skipped,
            records_filtered: self.records_filtered,
            vehicles_mapped: self.vehicles_mapped,
            f1_hz: self.f1_hz,
            span_lengths_m: self.span_lengths_m,
            warnings: self.warnings,
            wind: self.wind,
        }
    }
}

/// What a run did.
pub struct RunSummary {
    pub computed: u64,
    pub skipped: u64,
    pub out: PathBuf,
    pub merged: bool,
    pub elapsed_s: f64,
    /// Process CPU time of the computed samples (s).
    pub cpu_s: f64,
    /// The merged campaign's manifest (unsharded runs).
    pub manifest: Option<Manifest>,
}

impl RunSummary {
    /// The failed-share verdict of a merged campaign: an error when the share is above the limit.
    pub fn verdict(&self) -> Result<()> {
        match &self.manifest {
            Some(m) if m.failed_share_exceeded => Err(TooManyFailed {
                failed: m.samples_failed,
                samples: m.samples,
                limit: m.max_failed_share,
                out: self.out.clone(),
            }
            .into()),
            _ => Ok(()),
        }
    }
}

/// Runs (a shard of) a campaign: takes the shard's lock, resumes what is on disk, fans the
/// pending samples out over a rayon pool and writes finished samples in batches; at the end the
/// shard is finished and, for an unsharded run, merged and aggregated. The first failed write
/// stops the run (finished samples stay on disk for `--resume`).
pub fn run(campaign: &Campaign, ov: &Overrides) -> Result<RunSummary> {
    let threads = thread_count(ov.threads);
    let mut lock = Lock::acquire(&campaign.out, &campaign.run.shard.label())?;
    if let Some(done) = already_complete(campaign)? {
        return Ok(done);
    }
    let start_time = crate::shared::civil::utc_now();
    let (store, done) = Store::open(&campaign.out, campaign.run.clone(), ov.resume)?;
    // the scenario travels with the results, so `wvb merge` and `wvb fit` can use it
    store::write_json(
        &campaign.out.join(SCENARIO_FILE),
        &ScenarioRecord::of(&campaign.facts),
    )?;
    let (a, b) = campaign.run.shard.range(campaign.run.samples);
    let pending: Vec<u64> = (a..b).filter(|i| !done.contains(i)).collect();
    let skipped = (b - a) - pending.len() as u64;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| anyhow!("cannot start {threads} threads: {e}"))?;
    let t0 = Instant::now();
    let cpu0 = process_cpu_seconds();
    let progress = Progress::new(pending.len() as u64, ov.quiet);
    let (tx, rx) = mpsc::channel::<SampleRecord>();
    let batch = campaign.config.batch;
    let abort = AtomicBool::new(false);
    let written = std::thread::scope(|scope| -> Result<u64> {
        let abort = &abort;
        let lock = &mut lock;
        let handle = scope.spawn(move || -> Result<u64> {
            let mut buf: Vec<SampleRecord> = Vec::with_capacity(batch);
            let mut count = 0u64;
            let mut last_flush = Instant::now();
            let mut failure: Option<anyhow::Error> = None;
            loop {
                let r = match rx.recv_timeout(Duration::from_secs(5)) {
                    Ok(r) => r,
                    Err(mpsc::RecvTimeoutError::Timeout) => {
                        lock.heartbeat();
                        continue;
                    }
                    Err(mpsc::RecvTimeoutError::Disconnected) => break,
                };
                if failure.is_some() {
                    continue; // drain the samples still in flight
                }
                buf.push(r);
                count += 1;
                progress.tick(count);
                lock.heartbeat();
                if buf.len() >= batch || last_flush.elapsed().as_secs_f64() > 30.0 {
                    if let Err(e) = store.write_batch(&campaign.rows(&buf)) {
                        abort.store(true, Ordering::Relaxed);
                        failure = Some(e);
                        continue;
                    }
                    buf.clear();
                    last_flush = Instant::now();
                }
            }
            if let Some(e) = failure {
                return Err(e);
            }
            if !buf.is_empty() {
                store.write_batch(&campaign.rows(&buf))?;
            }
            progress.finish(count);
            Ok(count)
        });
        pool.install(|| {
            // one sender and one solver scratch per worker, reused over its samples
            pending.par_iter().for_each_init(
                || (tx.clone(), Scratch::default()),
                |(tx, scratch), &i| {
                    if !abort.load(Ordering::Relaxed) {
                        tx.send(campaign.sample(i, scratch)).ok();
                    }
                },
            )
        });
        drop(tx);
        handle
            .join()
            .map_err(|_| anyhow!("the writer thread panicked"))?
    });
    let computed = written.map_err(|e| {
        e.context(format!(
            "the run stopped at the first failed write; the samples already written are kept in {}: fix the cause (free disk space, make the directory writable) and run again with --resume",
            campaign.out.join("parts").display()
        ))
    })?;
    let elapsed = t0.elapsed().as_secs_f64();
    let cpu = process_cpu_seconds() - cpu0;
    let (store, _) = Store::open(&campaign.out, campaign.run.clone(), true)?;
    let mut info = ShardInfo {
        run: campaign.run.clone(),
        first_sample: a,
        end_sample: b,
        rows: 0,
        threads,
        start_time,
        end_time: crate::shared::civil::utc_now(),
        elapsed_s: elapsed,
        cpu_s: cpu,
        computed_samples: computed,
    };
    store.finish(&mut info).map_err(|e| {
        e.context(format!(
            "every sample is computed and kept in {}, but the shard file could not be written: fix the cause (free disk space, make the directory writable) and run again with --resume",
            campaign.out.join("parts").display()
        ))
    })?;
    let merged = campaign.run.shard.count == 1;
    let manifest = if merged {
        // the fits (parallel bootstrap) run on the campaign's pool too: `--threads N` holds
        Some(pool.install(|| {
            finalize(
                &campaign.out,
                std::slice::from_ref(&campaign.out),
                Some(campaign),
            )
        })?)
    } else {
        None
    };
    Ok(RunSummary {
        computed,
        skipped,
        out: campaign.out.clone(),
        merged,
        elapsed_s: elapsed,
        cpu_s: cpu,
        manifest,
    })
}

/// A run whose results are already in its directory: the merged campaign (unsharded), or the
/// finished shard file (an unsharded run killed during its final merge is merged again here).
/// Results of a different campaign in the directory are an error.
fn already_complete(c: &Campaign) -> Result<Option<RunSummary>> {
    let done = RunSummary {
        computed: 0,
        skipped: 0,
        out: c.out.clone(),
        merged: c.run.shard.count == 1,
        elapsed_s: 0.0,
        cpu_s: 0.0,
        manifest: None,
    };
    if c.out.join(aggregate::MANIFEST).exists() {
        let m = Manifest::read(&c.out)?;
        if m.fingerprint != c.run.fingerprint() {
            bail!(
                "{} holds the results of another campaign ({}, seed {}, {} samples, fingerprint {} vs {}{}): choose another --out",
                c.out.display(),
                m.scenario_name,
                m.campaign_seed,
                m.samples,
                m.fingerprint,
                c.run.fingerprint(),
                if m.traffic_hash != c.run.traffic_hash {
                    "; its traffic input differs"
                } else {
                    ""
                }
            );
        }
        eprintln!(
            "wvb: the campaign is already complete in {}",
            c.out.display()
        );
        return Ok(Some(RunSummary {
            skipped: c.run.samples,
            manifest: Some(m),
            ..done
        }));
    }
    let shard_json = c.out.join(format!("shard-{}.json", c.run.shard.label()));
    if shard_json.exists() {
        let info: ShardInfo = store::read_json(&shard_json)?;
        if info.run.fingerprint() != c.run.fingerprint() || info.run.shard != c.run.shard {
            bail!(
                "{} belongs to another campaign ({}): choose another --out",
                shard_json.display(),
                info.run.differences(&c.run).join("; ")
            );
        }
        let (a, b) = c.run.shard.range(c.run.samples);
        if c.run.shard.count == 1 {
            eprintln!(
                "wvb: the samples are complete in {}; finishing the interrupted merge",
                c.out.display()
            );
            let m = finalize(&c.out, std::slice::from_ref(&c.out), Some(c))?;
            return Ok(Some(RunSummary {
                skipped: b - a,
                manifest: Some(m),
                ..done
            }));
        }
        eprintln!(
            "wvb: shard {} is already complete in {}",
            c.run.shard.label(),
            c.out.display()
        );
        return Ok(Some(RunSummary {
            skipped: b - a,
            merged: false,
            ..done
        }));
    }
    Ok(None)
}

/// Merges the finished shards found in `dirs` into `out`: samples.parquet, fits, codes, then the
/// manifest (last: a kill before it leaves the shard files for the next attempt). Refuses to
/// write over a different finished campaign in `out`. `campaign` (when known) supplies the facts
/// of the manifest; otherwise they are read from the shard records' scenario file.
pub fn finalize(out: &Path, dirs: &[PathBuf], campaign: Option<&Campaign>) -> Result<Manifest> {
    let set = store::find_set(dirs)?;
    let fingerprint = set.run().fingerprint();
    if out.join(aggregate::MANIFEST).exists() {
        let m = Manifest::read(out)?;
        if m.fingerprint != fingerprint {
            bail!(
                "{} holds another finished campaign ({}, seed {}, {} samples, fingerprint {}): merge into an empty --out",
                out.display(),
                m.scenario_name,
                m.campaign_seed,
                m.samples,
                m.fingerprint
            );
        }
    }
    crate::shared::fsio::create_dir_all(out)?;
    let _lock = Lock::acquire(out, "merge")?;
    let facts = match campaign {
        Some(c) => c.facts.clone(),
        None => {
            let p = dirs[0].join(SCENARIO_FILE);
            store::read_json::<ScenarioRecord>(&p)?.facts()
        }
    };
    let mut facts = facts;
    facts.scenario_dir = std::fs::canonicalize(&facts.scenario_dir)
        .map(|p| p.to_string_lossy().to_string())
        .unwrap_or(facts.scenario_dir);
    // the shards stream into samples.parquet one at a time (checked as they are read)
    let samples = out.join("samples.parquet");
    let provenance = aggregate::provenance_of_run(set.run());
    let totals = store::write_merged(&set, &samples, &provenance)?;
    let infos = set.infos();
    let mut manifest = Manifest::from_shards(&infos, facts, &totals);
    // a wind-on campaign's (1 + I) is the `sub` definition (the raw one holds the wind response)
    let samples_path = samples.to_string_lossy();
    let judged = if has_column(&samples_path, "impact_factor_sub")? {
        "impact_factor_sub"
    } else {
        "impact_factor"
    };
    let high = rows_above(&samples_path, judged, plausible::IMPACT)?;
    if high > 0 {
        manifest.warnings.push(format!(
            "{high} row(s) have (1 + I) above {}: check the inputs (roughness, speeds, response points) before using them",
            plausible::IMPACT
        ));
    }
    aggregate::write_fits(out, &manifest, &provenance)?;
    manifest.write(out)?;
    // the shard files are now in samples.parquet; the shared parts directory is empty
    if dirs.len() == 1 && dirs[0] == out {
        std::fs::remove_dir(out.join("parts")).ok();
        for i in &infos {
            let l = i.run.shard.label();
            std::fs::remove_file(out.join(format!("shard-{l}.parquet"))).ok();
            std::fs::remove_file(out.join(format!("shard-{l}.json"))).ok();
        }
    }
    Ok(manifest)
}

/// `wvb merge DIR… --out OUT`: merges shards, or (when OUT already holds this finished campaign
/// and no shard files remain) reports it complete.
pub fn merge_dirs(out: &Path, dirs: &[PathBuf]) -> Result<Manifest> {
    if !store::has_shards(dirs)? && out.join(aggregate::MANIFEST).exists() {
        eprintln!("wvb: the campaign in {} is already merged", out.display());
        return Manifest::read(out);
    }
    finalize(out, dirs, None)
}

/// A progress bar on a terminal, periodic log lines otherwise.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    total: u64,
    start: Instant,
    last: std::sync::Mutex<Instant>,
    quiet: bool,
}

impl Progress {
    fn new(total: u64, quiet: bool) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = indicatif::ProgressBar::new(total);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} samples  {per_sec}  ETA {eta}  [{elapsed_precise}]",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        });
        Self {
            bar,
            total,
            start: Instant::now(),
            last: std::sync::Mutex::new(Instant::now()),
            quiet,
        }
    }

    fn tick(&self, done: u64) {
        if let Some(b) = &self.bar {
            b.set_position(done);
            return;
        }
        let mut last = self.last.lock().unwrap_or_else(|p| p.into_inner());
        if !self.quiet && last.elapsed().as_secs_f64() >= 10.0 {
            *last = Instant::now();
            let rate = done as f64 / self.start.elapsed().as_secs_f64();
            let eta = (self.total - done) as f64 / rate.max(1e-9);
            eprintln!(
                "wvb: {done}/{} samples, {rate:.2} samples/s, ETA {eta:.0} s",
                self.total
            );
        }
    }

    fn finish(&self, done: u64) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
        if !self.quiet {
            eprintln!(
                "wvb: {done} samples in {:.1} s",
                self.start.elapsed().as_secs_f64()
            );
        }
    }
}

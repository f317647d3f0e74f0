//! Wind-on campaigns (`[wind]` with `[campaign.wind]`, docs/campaign.md and docs/wind.md): the
//! deck aerodynamics, stability verdict, solver extras and wind plans built once per distinct
//! mean speed before any sample runs, and the per-sample choice of the speed.
//!
//! Sample i of a campaign with seed S: with `speeds = [U₀, U₁, …]` (sub-campaign k of
//! `samples` samples) it runs at U_k with k = i / samples and draws its traffic, roughness and
//! turbulence from the index j = i mod samples, so the sub-campaigns share their random inputs
//! (the differences between speeds are the wind's); with a random speed it draws U from
//! `derive(S, WIND_SPEED, i)` and everything else from i. The turbulence is
//! `derive(S, WIND, j)`, independent of the traffic and roughness streams.

use std::collections::BTreeMap;

use anyhow::{anyhow, bail, Context, Result};
use rand::RngExt;

use crate::bridge::ModalBasis;
use crate::scenario::vehicle_wind::{SteadyVehicleWind, VehicleWindConfig};
use crate::scenario::wind::{DeckWindPlan, VehicleWind, WindSetup};
use crate::scenario::{CampaignConfig, Scenario, SpeedPlan};
use crate::shared::seed::{derive, rng, WIND_SPEED};
use crate::solver::{Event, ModalExtras};
use crate::traffic::VehicleRecord;

use super::aggregate::WindFacts;

/// Everything the wind-on samples share, per distinct mean speed.
pub struct CampaignWindRuns {
    pub plan: SpeedPlan,
    pub setups: Vec<WindSetup>,
    pub extras: Vec<ModalExtras>,
    pub plans: Vec<DeckWindPlan>,
    /// `[campaign] vehicle_wind_classes`: the wind on the samples' vehicles (None: the deck
    /// carries the wind alone).
    pub vehicles: Option<VehicleWindMap>,
}

impl CampaignWindRuns {
    /// The wind of a campaign, or None for a scenario without `[wind]` (or without
    /// `[wind.deck]`). Builds the setups of every speed (refusing an unstable one with its
    /// numbers) and their wind plans covering `longest_s` (s) of run after the spin-up.
    pub fn new(
        sc: &Scenario,
        basis: &ModalBasis,
        config: &CampaignConfig,
        longest_s: f64,
        dt: f64,
    ) -> Result<Option<Self>> {
        let origin = &sc.origin;
        let vehicles = VehicleWindMap::new(sc, config)?;
        let Some(w) = &sc.wind else {
            if config.wind.is_some() {
                bail!("{origin}: [campaign.wind] needs a [wind] table with [wind.deck] (docs/wind.md)");
            }
            return Ok(None);
        };
        if w.deck.is_none() {
            if config.wind.is_some() {
                bail!("{origin}: [campaign.wind] needs [wind.deck]: without it the wind loads nothing on the deck");
            }
            return Ok(None);
        }
        let plan = match &config.wind {
            Some(cw) => cw.plan().map_err(|e| anyhow!("{origin}: {e}"))?,
            None => SpeedPlan::Fixed(vec![w.deck_speed()]),
        };
        let spin = (w.spin_up_s / dt - 1e-9).ceil().max(0.0) * dt;
        let (mut setups, mut extras, mut plans) = (Vec::new(), Vec::new(), Vec::new());
        for &u in plan.speeds() {
            let s = WindSetup::new(sc, basis, Some(u))
                .with_context(|| format!("[campaign.wind] at U = {u} m/s"))?
                .expect("[wind.deck] present");
            plans.push(
                s.plan(spin + longest_s)
                    .with_context(|| format!("{origin}: the deck wind plan at U = {u} m/s"))?,
            );
            let e = s.extras();
            // the wind-only recurrence, built here once per speed rather than by a sample
            s.wind_only_recurrence(basis, &e, dt);
            extras.push(e);
            setups.push(s);
        }
        Ok(Some(Self {
            plan,
            setups,
            extras,
            plans,
            vehicles,
        }))
    }

    /// (speed index, stream index) of sample i of a campaign of `samples` samples per speed.
    pub fn pick(&self, seed: u64, i: u64, samples: u64) -> (usize, u64) {
        let u = match self.plan {
            SpeedPlan::Fixed(_) => 0.0,
            SpeedPlan::Random { .. } => rng(derive(seed, WIND_SPEED, i)).random::<f64>(),
        };
        self.plan.pick(i, samples, u)
    }

    /// What the manifest records about the wind.
    pub fn facts(&self) -> Result<WindFacts> {
        let s = &self.setups[0];
        let spec = &s.aero.spec;
        let fit_error = s.aero.rfa.as_ref().map(|r| r.max_error());
        let flutter = crate::aero::flutter::flutter_speed(&s.aero, self.plan.speeds())?;
        Ok(WindFacts {
            model: spec.model.as_str().to_string(),
            derivative_source: spec.derivatives.describe(),
            rfa_fit_error: fit_error,
            flutter_speed_mps: flutter,
            divergence_speed_mps: s.aero.divergence_speed()?,
            speeds_mps: self.plan.speeds().to_vec(),
            speed_choice: match self.plan {
                SpeedPlan::Fixed(_) => "sub-campaigns".into(),
                SpeedPlan::Random { .. } => "random".into(),
            },
            spin_up_s: s.spin_up_s,
        })
    }
}

/// `[campaign] vehicle_wind_classes`: the `[vehicle_wind.classes.NAME]` coefficient set of each
/// traffic record (or fleet class) by its axle count, with an optional `default` for the axle
/// counts not listed (docs/campaign.md, docs/vehicles.md). A wind-on sample puts the deck's wind
/// record on its vehicles with these sets (`scenario::wind::VehicleWind`), each with the lane
/// factor of its deck lane, as `wvb simulate` does for `[[vehicles]]` entries.
#[derive(Debug, Clone)]
pub struct VehicleWindMap {
    cfg: VehicleWindConfig,
    by_axles: BTreeMap<usize, String>,
    default: Option<String>,
    /// Centre-of-gravity height of the campaign's trucks (`[campaign.suspension]`, m).
    cg_height: f64,
}

/// The key of the map in messages.
const MAP_KEY: &str = "campaign.vehicle_wind_classes";

impl VehicleWindMap {
    /// The map of a campaign, or None without `vehicle_wind_classes`. Errors name the key and the
    /// fix: the map needs `[vehicle_wind]` and deck wind (`[wind]` with `[wind.deck]`, whose
    /// record the vehicles read), keys are axle counts ≥ 1 or `default`, values are classes.
    pub fn new(sc: &Scenario, config: &CampaignConfig) -> Result<Option<Self>> {
        let Some(map) = &config.vehicle_wind_classes else {
            return Ok(None);
        };
        let origin = &sc.origin;
        let Some(cfg) = &sc.vehicle_wind else {
            bail!("{origin}: {MAP_KEY} names [vehicle_wind] classes, but the scenario has no [vehicle_wind] section: add it with the classes (docs/vehicles.md), or remove {MAP_KEY}");
        };
        if sc.wind.as_ref().is_none_or(|w| w.deck.is_none()) {
            bail!("{origin}: {MAP_KEY} loads the vehicles with the deck's wind record, which needs [wind] with [wind.deck] (docs/wind.md): add them, or remove {MAP_KEY}");
        }
        if map.is_empty() {
            bail!("{origin}: {MAP_KEY} is empty: map axle counts to classes, e.g. {{ \"2\" = \"light_truck\", default = \"truck\" }}");
        }
        let classes = || cfg.classes.keys().cloned().collect::<Vec<_>>().join(", ");
        let (mut by_axles, mut default) = (BTreeMap::new(), None);
        for (k, class) in map {
            if !cfg.classes.contains_key(class) {
                bail!(
                    "{origin}: {MAP_KEY}.\"{k}\" = \"{class}\" is not a class of [vehicle_wind.classes] (classes: {}): name one of them, or add [vehicle_wind.classes.{class}]",
                    classes()
                );
            }
            if k == "default" {
                default = Some(class.clone());
                continue;
            }
            match k.parse::<usize>() {
                Ok(n) if n >= 1 => {
                    by_axles.insert(n, class.clone());
                }
                _ => bail!("{origin}: {MAP_KEY} has the key \"{k}\": keys are axle counts (\"2\", \"3\", …) or `default`"),
            }
        }
        Ok(Some(Self {
            cfg: cfg.clone(),
            by_axles,
            default,
            cg_height: config.suspension.cg_height,
        }))
    }

    /// The class of a vehicle with `n_axles` axles.
    pub fn class_of(&self, n_axles: usize) -> Option<&str> {
        self.by_axles
            .get(&n_axles)
            .or(self.default.as_ref())
            .map(String::as_str)
    }

    /// Refuses axle counts of the traffic (`counts`: axle count → number of records or fleet
    /// classes) that have no class and no `default`.
    pub fn check(&self, counts: &BTreeMap<usize, u64>, what: &str) -> Result<()> {
        let unmapped: Vec<String> = counts
            .iter()
            .filter(|(n, _)| self.class_of(**n).is_none())
            .map(|(n, c)| format!("{n} axles ({c} {what})"))
            .collect();
        if !unmapped.is_empty() {
            bail!(
                "{MAP_KEY} has no class for {}: add them (e.g. \"N\" = \"CLASS\") or a `default = \"CLASS\"`",
                unmapped.join(", ")
            );
        }
        Ok(())
    }

    /// The wind on the vehicles of `event`, built from `records` in the same order (each
    /// placement's axle count gives its class, its deck lane the lane factor).
    pub fn wind(&self, records: &[VehicleRecord], event: &Event) -> Result<VehicleWind> {
        let classes: Vec<Option<String>> = records
            .iter()
            .map(|r| self.class_of(r.n_axles()).map(str::to_string))
            .collect();
        let lanes: Vec<Option<usize>> = records.iter().map(|r| Some(r.lane as usize)).collect();
        let cg = vec![self.cg_height; event.models.len()];
        let placed =
            SteadyVehicleWind::for_event(&self.cfg, event, &classes, &lanes, &cg, 0.0, 1.0)?.placed;
        VehicleWind::new(event, placed).map(|v| v.with_config(&self.cfg))
    }
}

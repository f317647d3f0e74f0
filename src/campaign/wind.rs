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

use anyhow::{anyhow, bail, Context, Result};
use rand::RngExt;

use crate::bridge::ModalBasis;
use crate::scenario::wind::{DeckWindPlan, WindSetup};
use crate::scenario::{CampaignConfig, Scenario, SpeedPlan};
use crate::shared::seed::{derive, rng, WIND_SPEED};
use crate::solver::ModalExtras;

use super::aggregate::WindFacts;

/// Everything the wind-on samples share, per distinct mean speed.
pub struct CampaignWindRuns {
    pub plan: SpeedPlan,
    pub setups: Vec<WindSetup>,
    pub extras: Vec<ModalExtras>,
    pub plans: Vec<DeckWindPlan>,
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

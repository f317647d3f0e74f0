//! The rail part of a scenario: the `[track]` table (track irregularity, `field::track`).
//!
//! `[track]` takes the keys of [`TrackConfig`] (`docs/rail.md` §Track irregularity); an unknown
//! key is refused by the schema with its name, a bad value with `track.<key>` and the fix. The
//! irregularity covers the deck and `approach_m` before it, along both rails of every track.

use anyhow::{anyhow, Context, Result};

use super::Scenario;
use crate::bridge::ModalBasis;
use crate::field::track::{TrackConfig, TrackPlan};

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
    /// The track irregularity generator over the deck and `track.approach_m` before it; None
    /// without `[track]` (a perfect track).
    pub fn track_plan(&self, basis: &ModalBasis) -> Result<Option<TrackPlan>> {
        let Some(cfg) = &self.track else {
            return Ok(None);
        };
        let plan = TrackPlan::new(cfg, basis.deck.x[0], basis.deck.length())
            .with_context(|| format!("{}: [track]", self.origin))?;
        Ok(Some(plan))
    }
}

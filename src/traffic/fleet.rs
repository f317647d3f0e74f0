//! The fleet model: what `wvb traffic fit` estimates and `wvb traffic generate` samples.
//! TOML, SI units (N, m, m/s, s); every table denies unknown fields. See docs/traffic.md for an
//! annotated example.
use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

use crate::shared::Direction;
use crate::traffic::dist::Mixture;

fn default_block_s() -> f64 {
    3600.0
}
fn default_true() -> bool {
    true
}

/// The whole fleet: vehicle classes shared by all lanes, and one stream per lane.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FleetModel {
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Length of one block of the flow/speed profiles (s); the profile of `n` blocks repeats
    /// every `n · block_s` (24 × 3600 s by default: one day).
    #[serde(default = "default_block_s")]
    pub block_s: f64,
    /// Length over which a faster follower must not catch up with its leader (m): the length of
    /// the bridge the traffic is for (required: there is no universal default).
    pub no_overlap_length_m: f64,
    /// How the no-overlap rule resolves a follower that would catch up: `delay` (default, as in
    /// BTLS: its headway is lengthened) or `follow` (it takes its leader's speed).
    #[serde(default)]
    pub no_overlap: NoOverlap,
    /// Vehicle classes.
    pub classes: Vec<VehicleClass>,
    /// Lane streams.
    pub lanes: Vec<LaneModel>,
}

/// Resolution of the no-overlap rule (see [`crate::traffic::generate`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NoOverlap {
    /// Lengthen the follower's headway to the minimum (BTLS). Keeps the speed distribution; with
    /// speed scatter over a long bridge it lowers the realised flow below the profile.
    #[default]
    Delay,
    /// A faster follower that would catch up within `no_overlap_length_m` takes its leader's
    /// speed (platooning; no overtaking in a lane); then only the 1 m + 0.1 s gap at entry is
    /// enforced. Keeps the flow profile; lowers the speeds of followers in dense traffic.
    Follow,
}

/// Statistics of one vehicle class.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleClass {
    /// Name referred to by `lanes.class_shares` and written to the records' `class`.
    pub name: String,
    /// Number of axles (2–20).
    pub n_axles: usize,
    /// Gross vehicle weight (N): finite mixture of normal/lognormal components.
    pub gvw_n: Mixture,
    /// Share of the GVW carried by each axle, front to rear (`n_axles` entries). Drawn
    /// independently, floored at 0.005 and renormalised to sum 1.
    pub axle_shares: Vec<Share>,
    /// Spacing of each consecutive axle pair (m), `n_axles − 1` mixtures.
    pub axle_spacings_m: Vec<Mixture>,
    /// Track width (m).
    pub track_width_m: Mixture,
}

/// Normal share of the GVW.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Share {
    /// Mean share (–).
    pub mean: f64,
    /// Standard deviation of the share (–).
    pub sd: f64,
}

/// A value per block, or one value for all blocks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum PerBlock {
    /// The same value in every block.
    Constant(f64),
    /// One value per block.
    Blocks(Vec<f64>),
}

impl PerBlock {
    /// Value in block `b`.
    pub fn at(&self, b: usize) -> f64 {
        match self {
            PerBlock::Constant(v) => *v,
            PerBlock::Blocks(v) => v[b],
        }
    }
    fn check_len(&self, n: usize) -> bool {
        match self {
            PerBlock::Constant(_) => true,
            PerBlock::Blocks(v) => v.len() == n,
        }
    }
}

/// Speed of each vehicle: normal per block, truncated to [min, max] (m/s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeedModel {
    /// Mean speed per block (m/s).
    pub mean_mps: PerBlock,
    /// Standard deviation per block (m/s); 0 gives a constant speed.
    pub sd_mps: PerBlock,
    /// Lower truncation (m/s).
    pub min_mps: f64,
    /// Upper truncation (m/s).
    pub max_mps: f64,
}

/// Headway (time from one front axle to the next in the same lane) model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum Headway {
    /// Shifted exponential: h = `min_s` + Exp with mean 3600/Q − `min_s`, Q the block's flow
    /// (veh/h); arrivals are exact across blocks of different flow (piecewise-constant hazard).
    FreeFlow {
        /// Shift (s): the smallest headway.
        min_s: f64,
    },
    /// Congested: h = leader length / leader speed + gap, gap ~ Normal(`gap_mean_s`, `gap_sd_s`)
    /// truncated at `gap_min_s`. The flow then follows from the gaps; blocks with zero flow stay
    /// empty.
    Congested {
        /// Mean gap (s).
        gap_mean_s: f64,
        /// Standard deviation of the gap (s).
        gap_sd_s: f64,
        /// Smallest gap (s).
        gap_min_s: f64,
    },
    /// Constant headway 3600/Q of the block.
    Constant,
    /// Headways resampled uniformly from a recorded list (s).
    Empirical {
        /// Recorded headways (s), at least one, all > 0.
        headways_s: Vec<f64>,
        /// Scale the drawn headway by (3600/Q)/mean(headways_s) so the block's flow holds.
        #[serde(default = "default_true")]
        scale_to_flow: bool,
    },
}

/// One lane stream.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaneModel {
    /// Lane number (1-based across the deck).
    pub lane: u32,
    /// Direction of travel.
    pub direction: Direction,
    /// Flow per block (veh/h); all lanes have the same number of blocks.
    pub flow_veh_per_h: Vec<f64>,
    /// Speeds.
    pub speed: SpeedModel,
    /// Share of each class (names from `classes`); normalised to sum 1.
    pub class_shares: BTreeMap<String, f64>,
    /// Headway model.
    pub headway: Headway,
}

impl FleetModel {
    /// Reads and validates a fleet TOML file.
    pub fn load(path: &Path) -> Result<FleetModel> {
        let text = crate::shared::text::read_text(path).context("reading a fleet model")?;
        let m: FleetModel =
            toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        m.validate()
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        Ok(m)
    }

    /// Writes the model as TOML.
    pub fn save(&self, path: &Path) -> Result<()> {
        let text = toml::to_string(self).context("cannot serialise the fleet model")?;
        Ok(crate::shared::fsio::write_atomic(path, text.as_bytes())?)
    }

    /// Number of blocks of the profiles.
    pub fn n_blocks(&self) -> usize {
        self.lanes.first().map_or(0, |l| l.flow_veh_per_h.len())
    }

    /// Checks every parameter; the message names the offending field and how to fix it.
    pub fn validate(&self) -> Result<()> {
        if !(self.block_s.is_finite() && self.block_s > 0.0) {
            bail!("block_s = {} must be > 0", self.block_s);
        }
        if !(self.no_overlap_length_m.is_finite() && self.no_overlap_length_m >= 0.0) {
            bail!(
                "no_overlap_length_m = {} must be ≥ 0",
                self.no_overlap_length_m
            );
        }
        if self.classes.is_empty() {
            bail!("no [[classes]]; define at least one vehicle class");
        }
        if self.lanes.is_empty() {
            bail!("no [[lanes]]; define at least one lane stream");
        }
        for (i, c) in self.classes.iter().enumerate() {
            let what = format!("classes[{}] ('{}')", i + 1, c.name);
            if c.name.is_empty() || c.name.contains([',', '\n', '\r', ';']) {
                bail!("{what}: class names must be non-empty without ',' ';' or line breaks");
            }
            if self.classes[..i].iter().any(|o| o.name == c.name) {
                bail!("{what}: the name is used twice");
            }
            if !(2..=20).contains(&c.n_axles) {
                bail!("{what}: n_axles = {} must be 2–20", c.n_axles);
            }
            if c.axle_shares.len() != c.n_axles {
                bail!(
                    "{what}: axle_shares has {} entries for {} axles",
                    c.axle_shares.len(),
                    c.n_axles
                );
            }
            if c.axle_spacings_m.len() + 1 != c.n_axles {
                bail!(
                    "{what}: axle_spacings_m has {} entries; {} axles need {}",
                    c.axle_spacings_m.len(),
                    c.n_axles,
                    c.n_axles - 1
                );
            }
            c.gvw_n.validate(&format!("{what}.gvw_n"))?;
            c.track_width_m.validate(&format!("{what}.track_width_m"))?;
            for (j, s) in c.axle_spacings_m.iter().enumerate() {
                s.validate(&format!("{what}.axle_spacings_m[{}]", j + 1))?;
            }
            for (j, s) in c.axle_shares.iter().enumerate() {
                if !(s.mean > 0.0 && s.mean.is_finite() && s.sd >= 0.0 && s.sd.is_finite()) {
                    bail!("{what}.axle_shares[{}]: mean must be > 0 and sd ≥ 0", j + 1);
                }
            }
        }
        let nb = self.lanes[0].flow_veh_per_h.len();
        for (i, l) in self.lanes.iter().enumerate() {
            let what = format!("lanes[{}] (lane {})", i + 1, l.lane);
            if l.lane == 0 {
                bail!("{what}: lanes are numbered from 1");
            }
            if self.lanes[..i].iter().any(|o| o.lane == l.lane) {
                bail!("{what}: lane {} is defined twice", l.lane);
            }
            if l.flow_veh_per_h.len() != nb || nb == 0 {
                bail!("{what}: flow_veh_per_h has {} blocks; every lane needs the same number (≥ 1), here {nb}", l.flow_veh_per_h.len());
            }
            if let Some(q) = l
                .flow_veh_per_h
                .iter()
                .find(|q| !(q.is_finite() && **q >= 0.0))
            {
                bail!("{what}: flow {q} veh/h must be ≥ 0");
            }
            let sp = &l.speed;
            if !sp.mean_mps.check_len(nb) || !sp.sd_mps.check_len(nb) {
                bail!("{what}: speed.mean_mps and speed.sd_mps need one value or {nb} values");
            }
            if !(sp.min_mps > 0.0 && sp.min_mps <= sp.max_mps && sp.max_mps < 100.0) {
                bail!("{what}: speed needs 0 < min_mps ≤ max_mps < 100");
            }
            for b in 0..nb {
                if !(sp.mean_mps.at(b) > 0.0 && sp.sd_mps.at(b) >= 0.0) {
                    bail!("{what}: speed block {} needs mean > 0 and sd ≥ 0", b + 1);
                }
            }
            if l.class_shares.is_empty() {
                bail!("{what}: class_shares is empty");
            }
            for (name, s) in &l.class_shares {
                if !self.classes.iter().any(|c| &c.name == name) {
                    bail!("{what}: class_shares names unknown class '{name}'");
                }
                if !(s.is_finite() && *s >= 0.0) {
                    bail!("{what}: class share of '{name}' must be ≥ 0");
                }
            }
            if l.class_shares.values().sum::<f64>() <= 0.0 {
                bail!("{what}: class shares sum to 0");
            }
            match &l.headway {
                Headway::FreeFlow { min_s } => {
                    if min_s.is_nan() || *min_s < 0.0 {
                        bail!("{what}: headway.min_s must be ≥ 0");
                    }
                    if let Some(q) = l
                        .flow_veh_per_h
                        .iter()
                        .find(|q| **q > 0.0 && 3600.0 / **q <= *min_s)
                    {
                        bail!(
                            "{what}: flow {q} veh/h has a mean headway {:.3} s not above headway.min_s = {min_s} s; lower the flow or min_s",
                            3600.0 / q
                        );
                    }
                }
                Headway::Congested {
                    gap_mean_s,
                    gap_sd_s,
                    gap_min_s,
                } => {
                    if !(*gap_min_s >= 0.0 && *gap_sd_s >= 0.0 && *gap_mean_s > 0.0) {
                        bail!("{what}: congested headway needs gap_mean_s > 0, gap_sd_s ≥ 0, gap_min_s ≥ 0");
                    }
                }
                Headway::Constant => {}
                Headway::Empirical { headways_s, .. } => {
                    if headways_s.is_empty()
                        || headways_s.iter().any(|h| !(h.is_finite() && *h > 0.0))
                    {
                        bail!("{what}: empirical headways_s must be a non-empty list of positive values");
                    }
                }
            }
        }
        Ok(())
    }
}

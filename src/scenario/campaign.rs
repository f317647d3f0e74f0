//! The `[campaign]` section of a scenario: how many samples, the campaign seed, the vehicle model
//! built from each traffic record, batching, the characteristic fractile and its bootstrap (see
//! docs/campaign.md). `campaign` runs it.
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::vehicle::library::TruckSuspension;

/// How traffic records become vehicle models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum RecordModel {
    /// The 3-D truck of seed 004 (Table 3 suspension scaled with the axle loads), 2 to
    /// `vehicle::library::MAX_TRUCK_AXLES` axles.
    #[default]
    Truck3d,
    /// Moving forces (no vehicle dynamics).
    MovingForce,
}

impl RecordModel {
    /// The key's value as written in a scenario.
    pub fn as_str(self) -> &'static str {
        match self {
            RecordModel::Truck3d => "truck3d",
            RecordModel::MovingForce => "moving_force",
        }
    }
}

/// What the campaign does with a record the chosen vehicle model cannot build (checked for every
/// record, or every fleet class, before any sample runs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Unbuildable {
    /// Refuse to start, listing the records and the options (default).
    #[default]
    Refuse,
    /// Run those records as moving forces (counted in the manifest and the summary).
    MovingForce,
}

/// The `[campaign]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignConfig {
    /// Number of samples (traffic windows).
    pub samples: u64,
    /// Campaign seed.
    #[serde(default)]
    pub seed: u64,
    /// Output directory (default results/<scenario name>), relative to the working directory.
    pub out: Option<PathBuf>,
    /// Vehicle model built from each record.
    #[serde(default)]
    pub vehicle_model: RecordModel,
    /// Truck suspension (defaults: seed 004 Table 3).
    #[serde(default)]
    pub suspension: TruckSuspension,
    /// The driver's seat from each truck's centre of gravity (x forward, y left, z up; m), for
    /// the seat accelerations and ISO 2631-1 comfort of vehicle outputs (default: at the centre of
    /// gravity), as `seat_offset_m` of a `[[vehicles]]` model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seat_offset_m: Option<[f64; 3]>,
    /// Finished samples written per part file.
    #[serde(default = "default_batch")]
    pub batch: usize,
    /// Fractile of the characteristic value (default 0.95).
    #[serde(default = "default_fractile")]
    pub characteristic_fractile: f64,
    /// Bootstrap resamples for its confidence interval (default 1000).
    #[serde(default = "default_bootstrap")]
    pub bootstrap: usize,
    /// Extra labels written as columns of the samples table (e.g. { case = "B-100" }).
    #[serde(default)]
    pub factors: std::collections::BTreeMap<String, String>,
    /// Largest share of failed samples (not ok and not empty) of a successful campaign; above it
    /// the run exits non-zero and the manifest says so (default 0.01).
    #[serde(default = "default_max_failed_share")]
    pub max_failed_share: f64,
    /// Records the vehicle model cannot build: `refuse` (default) or `moving_force`.
    #[serde(default)]
    pub unbuildable: Unbuildable,
    /// `[campaign.wind]`: the mean wind speed of the samples of a scenario with `[wind]`
    /// (docs/campaign.md); without it every sample runs at `[wind] mean_speed_mps`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wind: Option<CampaignWind>,
    /// The `[vehicle_wind.classes]` coefficient set of each traffic record by its axle count
    /// (`{ "2" = "light_truck", default = "truck" }`, docs/campaign.md): wind-on samples then
    /// load their vehicles with the deck's wind record; without it the vehicles feel no wind.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle_wind_classes: Option<std::collections::BTreeMap<String, String>>,
}

/// `[campaign.wind]`: fixed speeds (labelled sub-campaigns) or a random speed per sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignWind {
    /// Mean speeds at the deck (m/s): one sub-campaign of `samples` samples per speed, sample
    /// ids k·samples + j for speed k, sample j of each drawing the same traffic, roughness and
    /// wind streams (common random numbers across the speeds).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speeds: Option<Vec<f64>>,
    /// A random mean speed per sample, drawn from `derive(seed, WIND_SPEED, i)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distribution: Option<SpeedDistribution>,
}

/// A random mean wind speed, on a finite set of speeds so that the aerodynamic matrices and the
/// wind plans are built once per speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum SpeedDistribution {
    /// Weibull, P(U > u) = exp(−(u/scale_mps)^shape), restricted to [min_mps, max_mps] and
    /// discretised into bins of `step_mps` (default 1 m/s), each speed its bin's centre with the
    /// bin's probability.
    Weibull {
        scale_mps: f64,
        shape: f64,
        min_mps: f64,
        max_mps: f64,
        #[serde(default = "default_step")]
        step_mps: f64,
    },
    /// Speeds with relative weights (normalised).
    Table {
        speeds_mps: Vec<f64>,
        weights: Vec<f64>,
    },
}

fn default_step() -> f64 {
    1.0
}

/// The speeds of a wind-on campaign and how a sample picks one.
#[derive(Debug, Clone, PartialEq)]
pub enum SpeedPlan {
    /// Sub-campaign k of `samples` samples at speed k.
    Fixed(Vec<f64>),
    /// Speed k with cumulative probability `cumulative[k]` (the last is 1).
    Random {
        speeds: Vec<f64>,
        cumulative: Vec<f64>,
    },
}

impl SpeedPlan {
    /// The distinct speeds (m/s).
    pub fn speeds(&self) -> &[f64] {
        match self {
            SpeedPlan::Fixed(s) | SpeedPlan::Random { speeds: s, .. } => s,
        }
    }

    /// Samples of the campaign: `samples` per fixed speed, `samples` in all for a random speed.
    pub fn total_samples(&self, samples: u64) -> u64 {
        match self {
            SpeedPlan::Fixed(s) => samples.saturating_mul(s.len() as u64),
            SpeedPlan::Random { .. } => samples,
        }
    }

    /// (speed index, index of the sample's random streams) of sample `i`; `u` a uniform number
    /// in [0, 1) drawn for it (used by the random plan only).
    pub fn pick(&self, i: u64, samples: u64, u: f64) -> (usize, u64) {
        match self {
            SpeedPlan::Fixed(_) => ((i / samples) as usize, i % samples),
            SpeedPlan::Random { cumulative, .. } => {
                let k = cumulative.partition_point(|&c| c <= u);
                (k.min(cumulative.len() - 1), i)
            }
        }
    }
}

fn speed_ok(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

impl CampaignWind {
    /// Checks the keys and returns the speed plan; messages name the key and the fix.
    pub fn plan(&self) -> Result<SpeedPlan, crate::shared::error::KeyError> {
        use crate::shared::error::KeyError;
        match (&self.speeds, &self.distribution) {
            (Some(_), Some(_)) | (None, None) => Err(KeyError::new(
                "speeds",
                "[campaign.wind] needs exactly one of `speeds = [20.0, 30.0]` (sub-campaigns) or \
                 `distribution = { kind = \"weibull\", … }` (a random speed per sample)",
            )),
            (Some(s), None) => {
                if s.is_empty() || !s.iter().all(|&v| speed_ok(v)) {
                    return Err(KeyError::new(
                        "speeds",
                        format!(
                            "[campaign.wind] `speeds` = {s:?} must be positive mean speeds in m/s"
                        ),
                    ));
                }
                let mut sorted = s.clone();
                sorted.sort_by(f64::total_cmp);
                if sorted.windows(2).any(|w| w[0] == w[1]) {
                    return Err(KeyError::new(
                        "speeds",
                        format!("[campaign.wind] `speeds` = {s:?} repeats a speed: list each once"),
                    ));
                }
                Ok(SpeedPlan::Fixed(s.clone()))
            }
            (
                None,
                Some(SpeedDistribution::Table {
                    speeds_mps,
                    weights,
                }),
            ) => {
                if speeds_mps.is_empty()
                    || speeds_mps.len() != weights.len()
                    || !speeds_mps.iter().all(|&v| speed_ok(v))
                    || !weights.iter().all(|&w| w.is_finite() && w >= 0.0)
                    || !(weights.iter().sum::<f64>() > 0.0)
                {
                    return Err(KeyError::new(
                        "distribution",
                        "[campaign.wind] distribution = { kind = \"table\" } needs `speeds_mps` \
                         (positive, m/s) and as many non-negative `weights`, not all zero",
                    ));
                }
                Ok(random(speeds_mps.clone(), weights.clone()))
            }
            (
                None,
                Some(SpeedDistribution::Weibull {
                    scale_mps,
                    shape,
                    min_mps,
                    max_mps,
                    step_mps,
                }),
            ) => {
                let (a, b, k, c, st) = (*min_mps, *max_mps, *shape, *scale_mps, *step_mps);
                if !(speed_ok(a)
                    && speed_ok(c)
                    && speed_ok(k)
                    && speed_ok(st)
                    && b > a
                    && b.is_finite())
                {
                    return Err(KeyError::new(
                        "distribution",
                        format!(
                            "[campaign.wind] Weibull: `scale_mps` = {c}, `shape` = {k} and \
                             `step_mps` = {st} must be positive and 0 < `min_mps` = {a} < \
                             `max_mps` = {b}"
                        ),
                    ));
                }
                let n = ((b - a) / st - 1e-9).ceil().max(1.0) as usize;
                if n > 200 {
                    return Err(KeyError::new(
                        "distribution",
                        format!("[campaign.wind] Weibull: {n} speed bins of `step_mps` = {st} m/s: use at most 200 (a larger step)"),
                    ));
                }
                let cdf = |u: f64| 1.0 - (-(u / c).powf(k)).exp();
                let (mut speeds, mut weights) = (Vec::new(), Vec::new());
                for i in 0..n {
                    let lo = a + i as f64 * st;
                    let hi = (lo + st).min(b);
                    speeds.push(0.5 * (lo + hi));
                    weights.push(cdf(hi) - cdf(lo));
                }
                if !(weights.iter().sum::<f64>() > 0.0) {
                    return Err(KeyError::new(
                        "distribution",
                        format!("[campaign.wind] Weibull: no probability between `min_mps` = {a} and `max_mps` = {b} m/s"),
                    ));
                }
                Ok(random(speeds, weights))
            }
        }
    }
}

/// The random plan of speeds with weights (zero-weight speeds dropped).
fn random(speeds: Vec<f64>, weights: Vec<f64>) -> SpeedPlan {
    let total: f64 = weights.iter().sum();
    let (mut s, mut cumulative, mut acc) = (Vec::new(), Vec::new(), 0.0);
    for (u, w) in speeds.into_iter().zip(weights) {
        if w > 0.0 {
            acc += w / total;
            s.push(u);
            cumulative.push(acc);
        }
    }
    if let Some(last) = cumulative.last_mut() {
        *last = 1.0;
    }
    SpeedPlan::Random {
        speeds: s,
        cumulative,
    }
}

fn default_max_failed_share() -> f64 {
    0.01
}

fn default_batch() -> usize {
    8
}
fn default_fractile() -> f64 {
    0.95
}
fn default_bootstrap() -> usize {
    1000
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wind(text: &str) -> CampaignWind {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn wind_speed_plans() {
        // sub-campaigns: sample i of 10 per speed runs at speed i / 10 with the streams of i % 10
        let p = wind("speeds = [20.0, 30.0]").plan().unwrap();
        assert_eq!(p.total_samples(10), 20);
        assert_eq!(p.pick(13, 10, 0.0), (1, 3));
        // a table: weights normalised, a zero weight dropped, u picks by the cumulative weights
        let p = wind(
            "distribution = { kind = \"table\", speeds_mps = [10.0, 20.0, 30.0], weights = [1.0, 0.0, 3.0] }",
        )
        .plan()
        .unwrap();
        assert_eq!(p.speeds(), &[10.0, 30.0]);
        assert_eq!(p.total_samples(10), 10);
        assert_eq!(p.pick(4, 10, 0.2), (0, 4));
        assert_eq!(p.pick(4, 10, 0.3), (1, 4));
        // Weibull on [10, 20] in 1 m/s bins: bin centres, probabilities of the truncated law
        let p = wind(
            "distribution = { kind = \"weibull\", scale_mps = 12.0, shape = 2.0, min_mps = 10.0, max_mps = 20.0 }",
        )
        .plan()
        .unwrap();
        let SpeedPlan::Random { speeds, cumulative } = &p else {
            panic!("random")
        };
        assert_eq!(speeds.len(), 10);
        assert_eq!((speeds[0], speeds[9]), (10.5, 19.5));
        let f = |u: f64| 1.0 - (-(u / 12.0f64).powi(2)).exp();
        let p0 = (f(11.0) - f(10.0)) / (f(20.0) - f(10.0));
        assert!((cumulative[0] - p0).abs() < 1e-12);
        assert_eq!(cumulative[9], 1.0);
        // refusals name the key
        for bad in [
            "speeds = []",
            "speeds = [20.0, 20.0]",
            "",
            "speeds = [20.0]\ndistribution = { kind = \"table\", speeds_mps = [1.0], weights = [1.0] }",
            "distribution = { kind = \"weibull\", scale_mps = 12.0, shape = 2.0, min_mps = 20.0, max_mps = 10.0 }",
        ] {
            let e = wind(bad).plan().unwrap_err();
            assert!(e.message.contains("[campaign.wind]"), "{bad}: {e}");
        }
    }
}

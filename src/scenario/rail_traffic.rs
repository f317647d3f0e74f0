//! `[rail_traffic]`: the rail traffic of a campaign (docs/campaign.md §Rail campaigns). One
//! sample is one window of `window_s` seconds: per track, trains enter the deck (front wheelset
//! at the deck start, towards +X) at the times of its headway model; each train draws its
//! composition by the compositions' probabilities and its speed from its composition's speed
//! distribution (or the section's). The trains of a sample become `[[trains]]` entries
//! ([`TrainEntry`]), so a sample is the rail event `wvb simulate` runs for those entries.
//!
//! Draws (all from one generator per sample, `derive(S, RAIL_TRAFFIC, i)`), in this order: the
//! entry times of track 1, track 2, …; then per train in that order its composition (one
//! uniform number against the cumulative probabilities) and its speed.

use anyhow::{anyhow, bail, Result};
use serde::{Deserialize, Serialize};

use super::track::{CarEntry, TrainEntry};
use super::Scenario;
use crate::stats::special::{norm_cdf, norm_ppf};
use crate::traffic::dist::Sampler;

/// The `[rail_traffic]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RailTrafficConfig {
    /// Length of a sample's window (s): trains whose front wheelset enters the deck in
    /// [0, window_s).
    pub window_s: f64,
    /// Speed of the trains (km/h) of the compositions without their own `speed_kmh`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_kmh: Option<TrainSpeed>,
    /// The train compositions (`[[rail_traffic.compositions]]`).
    pub compositions: Vec<Composition>,
    /// The tracks (`[[rail_traffic.tracks]]`), each with its headway model.
    pub tracks: Vec<RailTrack>,
}

/// A train speed distribution in km/h (railway practice).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum TrainSpeed {
    /// Every train at `value` km/h.
    Fixed { value: f64 },
    /// Uniform on [min, max] km/h.
    Uniform { min: f64, max: f64 },
    /// Normal(mean, std) km/h truncated to [min, max] (drawn by inversion of the truncated
    /// distribution function, so exactly that law).
    Normal {
        mean: f64,
        std: f64,
        min: f64,
        max: f64,
    },
}

/// One composition: a train of `cars` (front to rear, as `[[trains.cars]]`) with the front
/// wheelsets of consecutive cars `car_spacing` m apart, drawn with relative weight
/// `probability`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Composition {
    /// Name (written in the `compositions` column; cars are `<name>_<k>_c<j>` in a sample).
    pub name: String,
    /// Relative weight (normalised over the compositions).
    pub probability: f64,
    /// Front wheelset to front wheelset of consecutive cars (m).
    pub car_spacing: f64,
    pub cars: Vec<CarEntry>,
    /// This composition's speed (km/h); default `[rail_traffic] speed_kmh`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_kmh: Option<TrainSpeed>,
}

/// One track of the deck: its centreline (`lane`, 1-based in `bridge.lanes`, or `track_y` in
/// m; default lane 1) and its headway model. Trains run towards +X.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RailTrack {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lane: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub track_y: Option<f64>,
    pub headway: Headway,
}

/// When the trains of a track enter the deck (times between consecutive front wheelsets).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Headway {
    /// A regular interval `headway_s` (a timetable) at a uniformly random phase.
    Fixed { headway_s: f64 },
    /// Headways `min_s` + exponential of mean `mean_s − min_s` (Poisson traffic with a minimum
    /// headway), started in the renewal process' stationary state: the first train enters
    /// uniformly in [0, min_s) with probability min_s/mean_s, else at min_s + an exponential.
    Exponential {
        mean_s: f64,
        #[serde(default)]
        min_s: f64,
    },
    /// Exactly `trains` trains per window, uniformly placed with headways of at least `min_s`
    /// (sorted uniform numbers on [0, window_s − (trains − 1)·min_s), the k-th shifted by
    /// k·min_s).
    Count {
        trains: usize,
        #[serde(default)]
        min_s: f64,
    },
}

/// A train drawn for a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrawnTrain {
    /// Index into `compositions`.
    pub composition: usize,
    /// Index into `tracks`.
    pub track: usize,
    /// Speed (m/s).
    pub speed_mps: f64,
    /// Time its front wheelset passes the deck start (s, from the window start).
    pub entry_time: f64,
}

fn positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

impl TrainSpeed {
    /// Checks the values; `key` names the key in messages.
    fn validate(&self, key: &str) -> Result<()> {
        match *self {
            TrainSpeed::Fixed { value } if !positive(value) => {
                bail!("{key} = {{ kind = \"fixed\", value = {value} }}: the speed must be positive (km/h)")
            }
            TrainSpeed::Uniform { min, max }
                if !(positive(min) && max.is_finite() && max > min) =>
            {
                bail!("{key} = {{ kind = \"uniform\", min = {min}, max = {max} }}: give 0 < min < max (km/h)")
            }
            TrainSpeed::Normal {
                mean,
                std,
                min,
                max,
            } => {
                if !(positive(std)
                    && mean.is_finite()
                    && positive(min)
                    && max.is_finite()
                    && max > min)
                {
                    bail!("{key} = {{ kind = \"normal\", … }}: give a finite mean, std > 0 and 0 < min < max (km/h), got mean = {mean}, std = {std}, min = {min}, max = {max}");
                }
                let (a, b) = ((min - mean) / std, (max - mean) / std);
                if !(norm_cdf(b) - norm_cdf(a) > 1e-12) {
                    bail!("{key}: [min, max] = [{min}, {max}] km/h lies more than 7 standard deviations from the mean {mean} km/h: widen it or move the mean");
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// A speed (m/s) from `s`.
    fn draw(&self, s: &mut Sampler) -> f64 {
        let kmh = match *self {
            TrainSpeed::Fixed { value } => value,
            TrainSpeed::Uniform { min, max } => min + s.uniform() * (max - min),
            TrainSpeed::Normal {
                mean,
                std,
                min,
                max,
            } => {
                let (pa, pb) = (norm_cdf((min - mean) / std), norm_cdf((max - mean) / std));
                let p = pa + s.uniform_open() * (pb - pa);
                (mean + std * norm_ppf(p)).clamp(min, max)
            }
        };
        kmh / 3.6
    }
}

impl Headway {
    /// Checks the values against the window length; `key` names the key.
    fn validate(&self, key: &str, window_s: f64) -> Result<()> {
        match *self {
            Headway::Fixed { headway_s } if !positive(headway_s) => {
                bail!("{key} = {{ kind = \"fixed\", headway_s = {headway_s} }}: the headway must be positive (s)")
            }
            Headway::Exponential { mean_s, min_s }
                if !(min_s >= 0.0 && mean_s.is_finite() && mean_s > min_s) =>
            {
                bail!("{key} = {{ kind = \"exponential\", mean_s = {mean_s}, min_s = {min_s} }}: give 0 ≤ min_s < mean_s (s); a constant headway is kind = \"fixed\"")
            }
            Headway::Count { trains, min_s } => {
                if trains == 0 {
                    bail!("{key}.trains must be at least 1 (a track without trains is left out)");
                }
                if !(min_s >= 0.0 && (trains as f64 - 1.0) * min_s < window_s) {
                    bail!("{key}: {trains} trains with headways of at least min_s = {min_s} s do not fit in rail_traffic.window_s = {window_s} s: lower min_s or trains, or lengthen the window");
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// Entry times in [0, window_s), increasing.
    fn draw(&self, s: &mut Sampler, window_s: f64, out: &mut Vec<f64>) {
        match *self {
            Headway::Fixed { headway_s } => {
                let mut t = s.uniform() * headway_s;
                while t < window_s {
                    out.push(t);
                    t += headway_s;
                }
            }
            Headway::Exponential { mean_s, min_s } => {
                let tail = mean_s - min_s;
                let mut t = if s.uniform() * mean_s < min_s {
                    s.uniform() * min_s
                } else {
                    min_s + tail * s.std_exp()
                };
                while t < window_s {
                    out.push(t);
                    t += min_s + tail * s.std_exp();
                }
            }
            Headway::Count { trains, min_s } => {
                let free = window_s - (trains as f64 - 1.0) * min_s;
                let start = out.len();
                out.extend((0..trains).map(|_| s.uniform() * free));
                out[start..].sort_by(f64::total_cmp);
                for (k, t) in out[start..].iter_mut().enumerate() {
                    *t += k as f64 * min_s;
                }
            }
        }
    }
}

impl RailTrafficConfig {
    /// The trains of the sample drawn from `s`: track by track, in entry order.
    pub fn draw(&self, s: &mut Sampler) -> Vec<DrawnTrain> {
        let mut times = Vec::new();
        let mut trains = Vec::new();
        for (k, tr) in self.tracks.iter().enumerate() {
            times.clear();
            tr.headway.draw(s, self.window_s, &mut times);
            trains.extend(times.iter().map(|&t| DrawnTrain {
                composition: 0,
                track: k,
                speed_mps: 0.0,
                entry_time: t,
            }));
        }
        let total: f64 = self.compositions.iter().map(|c| c.probability).sum();
        for t in &mut trains {
            let u = s.uniform() * total;
            let mut acc = 0.0;
            // u < total, so this fallback (the last weighted composition) only meets round-off
            t.composition = self
                .compositions
                .iter()
                .rposition(|c| c.probability > 0.0)
                .unwrap_or(0);
            for (j, c) in self.compositions.iter().enumerate() {
                acc += c.probability;
                if u < acc {
                    t.composition = j;
                    break;
                }
            }
            let c = &self.compositions[t.composition];
            // validated: every composition has a speed, its own or the section's
            t.speed_mps = c.speed_kmh.or(self.speed_kmh).map_or(0.0, |v| v.draw(s));
        }
        trains
    }

    /// The drawn trains as `[[trains]]` entries: train k is named `<composition>_<k+1>`.
    pub fn trains(&self, drawn: &[DrawnTrain]) -> Vec<TrainEntry> {
        drawn
            .iter()
            .enumerate()
            .map(|(k, d)| {
                let c = &self.compositions[d.composition];
                let tr = &self.tracks[d.track];
                TrainEntry {
                    name: Some(format!("{}_{}", c.name, k + 1)),
                    cars: c.cars.clone(),
                    car_spacing: c.car_spacing,
                    speed: d.speed_mps,
                    entry_time: d.entry_time,
                    lane: tr.lane,
                    track_y: tr.track_y,
                    // rail campaigns are windless (`[wind]` is refused beside `[rail_traffic]`)
                    wind: None,
                }
            })
            .collect()
    }

    /// Slowest train speed any composition can draw (m/s).
    pub fn min_speed_mps(&self) -> f64 {
        self.compositions
            .iter()
            .filter_map(|c| c.speed_kmh.or(self.speed_kmh))
            .map(|v| match v {
                TrainSpeed::Fixed { value } => value,
                TrainSpeed::Uniform { min, .. } | TrainSpeed::Normal { min, .. } => min,
            })
            .fold(f64::INFINITY, f64::min)
            / 3.6
    }

    /// A bound on the longest train (m): cars × car_spacing (a car's wheelsets span less than
    /// its spacing).
    pub fn max_train_length_m(&self) -> f64 {
        self.compositions
            .iter()
            .map(|c| c.cars.iter().map(|e| e.count).sum::<usize>() as f64 * c.car_spacing)
            .fold(0.0, f64::max)
    }
}

impl Scenario {
    /// Checks `[rail_traffic]`, naming the key and the fix; the compositions' cars are checked
    /// as `[[trains]]` are (their messages name `rail_traffic.compositions[i]`).
    pub fn validate_rail_traffic(&self, cfg: &RailTrafficConfig) -> Result<()> {
        let key = "rail_traffic";
        if !positive(cfg.window_s) {
            bail!(
                "{key}.window_s = {} must be a positive window length (s)",
                cfg.window_s
            );
        }
        if cfg.compositions.is_empty() {
            bail!("{key}.compositions is empty: add [[rail_traffic.compositions]] with name, probability, car_spacing and [[rail_traffic.compositions.cars]]");
        }
        if cfg.tracks.is_empty() {
            bail!("{key}.tracks is empty: add [[rail_traffic.tracks]] with lane (or track_y) and headway = {{ kind = \"count\", trains = 1 }}");
        }
        if let Some(v) = &cfg.speed_kmh {
            v.validate(&format!("{key}.speed_kmh"))?;
        }
        let mut names = std::collections::BTreeSet::new();
        for (i, c) in cfg.compositions.iter().enumerate() {
            let ck = format!("{key}.compositions[{i}]");
            if c.name.is_empty() || c.name.contains('+') || !names.insert(c.name.as_str()) {
                bail!(
                    "{ck}.name = \"{}\": give each composition its own non-empty name without `+`",
                    c.name
                );
            }
            if !(c.probability.is_finite() && c.probability >= 0.0) {
                bail!(
                    "{ck}.probability = {} must be a relative weight ≥ 0",
                    c.probability
                );
            }
            match &c.speed_kmh {
                Some(v) => v.validate(&format!("{ck}.speed_kmh"))?,
                None if cfg.speed_kmh.is_none() => bail!(
                    "{ck} (`{}`) has no speed: give {ck}.speed_kmh or rail_traffic.speed_kmh, e.g. {{ kind = \"fixed\", value = 90.0 }} (km/h)",
                    c.name
                ),
                None => {}
            }
        }
        if !(cfg.compositions.iter().map(|c| c.probability).sum::<f64>() > 0.0) {
            bail!(
                "{key}.compositions: every probability is 0; give at least one a positive weight"
            );
        }
        let n_lanes = self.bridge.lane_count();
        for (k, t) in cfg.tracks.iter().enumerate() {
            let tk = format!("{key}.tracks[{k}]");
            match (t.lane, t.track_y) {
                (Some(_), Some(_)) => bail!("{tk}: give `lane` or `track_y`, not both"),
                (Some(l), None) if l == 0 || l > n_lanes => {
                    bail!("{tk}.lane = {l}, but bridge.lanes defines {n_lanes} lane(s) (numbered from 1)")
                }
                (None, Some(y)) if !y.is_finite() => {
                    bail!("{tk}.track_y = {y} must be a finite lateral position (m)")
                }
                _ => {}
            }
            t.headway.validate(&format!("{tk}.headway"), cfg.window_s)?;
        }
        // the cars, spacings and presets as [[trains]] (one probe train per composition)
        let probe = Scenario {
            vehicles: Vec::new(),
            trains: cfg
                .compositions
                .iter()
                .map(|c| TrainEntry {
                    name: Some(c.name.clone()),
                    cars: c.cars.clone(),
                    car_spacing: c.car_spacing,
                    speed: 1.0,
                    entry_time: 0.0,
                    lane: None,
                    track_y: Some(0.0),
                    wind: None,
                })
                .collect(),
            ..self.clone()
        };
        probe.validate_trains().map_err(|e| {
            anyhow!(
                "{}",
                format!("{e:#}")
                    .replace("[[trains.cars]]", "[[rail_traffic.compositions.cars]]")
                    .replace("trains[", "rail_traffic.compositions[")
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shared::seed::rng;

    fn config(headway: &str) -> RailTrafficConfig {
        toml::from_str(&format!(
            r#"
window_s = 600.0
speed_kmh = {{ kind = "normal", mean = 90.0, std = 10.0, min = 80.0, max = 95.0 }}
[[compositions]]
name = "a"
probability = 1.0
car_spacing = 19.0
[[compositions.cars]]
preset = "metro"
[[tracks]]
track_y = 0.0
headway = {headway}
"#
        ))
        .unwrap()
    }

    #[test]
    fn headways_respect_their_minimum_and_window() {
        for h in [
            r#"{ kind = "fixed", headway_s = 50.0 }"#,
            r#"{ kind = "exponential", mean_s = 60.0, min_s = 30.0 }"#,
            r#"{ kind = "count", trains = 5, min_s = 100.0 }"#,
        ] {
            let c = config(h);
            let min = match c.tracks[0].headway {
                Headway::Fixed { headway_s } => headway_s,
                Headway::Exponential { min_s, .. } | Headway::Count { min_s, .. } => min_s,
            };
            for seed in 0..50 {
                let d = c.draw(&mut Sampler::new(rng(seed)));
                assert!(
                    d.iter().all(|t| (0.0..600.0).contains(&t.entry_time)),
                    "{h}"
                );
                // consecutive trains are at least the minimum headway apart (fixed: the headway)
                assert!(
                    d.windows(2)
                        .all(|w| w[1].entry_time - w[0].entry_time >= min * (1.0 - 1e-12)),
                    "{h}"
                );
                assert!(d
                    .iter()
                    .all(|t| (80.0 / 3.6..=95.0 / 3.6).contains(&t.speed_mps)));
                if let Headway::Count { trains, .. } = c.tracks[0].headway {
                    assert_eq!(d.len(), trains);
                }
            }
        }
    }
}

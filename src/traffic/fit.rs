//! Estimating a [`FleetModel`] from records.
//!
//! - Lanes: one stream per recorded lane (its direction must be unique).
//! - Flow of block b (veh/h) = vehicles in block b over all covered periods / (number of periods
//!   × block length in hours), the periods being [k·P, (k+1)·P), P = n_blocks·block_s, from 0 to
//!   the period holding the last record (the maximum-likelihood rate of a piecewise Poisson
//!   process).
//! - Speed per block: sample mean and standard deviation (maximum likelihood of the normal up to
//!   the n−1 factor; blocks with fewer than 2 vehicles take the lane's overall values); truncation
//!   at the observed minimum and maximum.
//! - Headway: free flow with shift `min_s` = the smallest observed headway in the lane (the
//!   maximum-likelihood shift of a shifted exponential; the exponential mean follows from the
//!   block flow), or, with [`HeadwayFit::Empirical`], the list of observed headways.
//! - Classes: records are grouped by `class` (or `"<n>-axle"` when absent). Per class, the GVW
//!   and each spacing are fitted by EM as normal and lognormal mixtures of 1–`max_components`
//!   components and the smallest BIC wins ([`crate::traffic::dist::fit_mixture`]); axle shares
//!   by their sample mean and sd; track width as a single component.
//! - Class shares per lane: relative counts.
use std::collections::BTreeMap;

use anyhow::{bail, Result};

use crate::stats::summary::mean_std;
use crate::traffic::dist::{fit_mixture, Mixture};
use crate::traffic::fleet::{
    FleetModel, Headway, LaneModel, PerBlock, Share, SpeedModel, VehicleClass,
};
use crate::traffic::record::VehicleRecord;

/// Headway model to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum HeadwayFit {
    /// Shifted exponential.
    #[default]
    FreeFlow,
    /// Resample the recorded headways (scaled to the block flow).
    Empirical,
}

/// Options of [`try_fit`].
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// Number of profile blocks (24).
    pub n_blocks: usize,
    /// Block length (s) (3600).
    pub block_s: f64,
    /// Largest number of mixture components tried (3).
    pub max_components: usize,
    /// Headway model.
    pub headway: HeadwayFit,
    /// No-overlap length of the fitted model (m): the bridge length. `None`: the longest length
    /// the records themselves obey ([`no_overlap_length_of_records`]).
    pub no_overlap_length_m: Option<f64>,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            n_blocks: 24,
            block_s: 3600.0,
            max_components: 3,
            headway: HeadwayFit::FreeFlow,
            no_overlap_length_m: None,
        }
    }
}

fn class_key(r: &VehicleRecord) -> String {
    r.class
        .clone()
        .unwrap_or_else(|| format!("{}-axle", r.n_axles()))
}

fn mixture_or_const(x: &[f64], k: usize) -> Mixture {
    fit_mixture(x, k)
}

/// The longest no-overlap length D (m) that every recorded pair of consecutive vehicles of a
/// lane obeys: for a follower faster than its leader, the rule h ≥ (D + 1 m + L)/v_l − D/v_f + 0.1 s
/// bounds D by (h − 0.1 s − (1 m + L)/v_l) / (1/v_l − 1/v_f) (floored at 0). `None` when no
/// follower is faster than its leader (the records do not constrain D).
pub fn no_overlap_length_of_records(records: &[VehicleRecord]) -> Option<f64> {
    let mut by_lane: BTreeMap<(u32, crate::shared::Direction), Vec<&VehicleRecord>> =
        BTreeMap::new();
    for r in records {
        by_lane.entry((r.lane, r.direction)).or_default().push(r);
    }
    let mut d: Option<f64> = None;
    for rs in by_lane.values_mut() {
        rs.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        for w in rs.windows(2) {
            let (l, f) = (w[0], w[1]);
            if f.speed_mps > l.speed_mps {
                let h = f.time_s - l.time_s;
                let bound = (h - 0.1 - (1.0 + l.length_m()) / l.speed_mps)
                    / (1.0 / l.speed_mps - 1.0 / f.speed_mps);
                let bound = bound.max(0.0);
                d = Some(d.map_or(bound, |x| x.min(bound)));
            }
        }
    }
    d
}

/// Fits a fleet model to time-sorted or unsorted records.
pub fn try_fit(records: &[VehicleRecord], opt: &FitOptions) -> Result<FleetModel> {
    if records.is_empty() {
        bail!("no records to fit");
    }
    let no_overlap_length_m = match opt.no_overlap_length_m {
        Some(d) => d,
        None => no_overlap_length_of_records(records).ok_or_else(|| {
            anyhow::anyhow!(
                "the records do not tell the no-overlap length (no vehicle is faster than the one \
                 ahead of it in its lane): give the bridge length with --no-overlap-length M or \
                 --scenario FILE"
            )
        })?,
    };
    let nb = opt.n_blocks.max(1);
    let period = nb as f64 * opt.block_s;
    let t_max = records
        .iter()
        .map(|r| r.time_s)
        .fold(f64::NEG_INFINITY, f64::max);
    let n_periods = ((t_max / period).floor() + 1.0).max(1.0);
    let block_of = |t: f64| ((t / opt.block_s).floor() as i64).rem_euclid(nb as i64) as usize;

    // Classes, keyed by label then axle count.
    let mut groups: BTreeMap<(String, usize), Vec<&VehicleRecord>> = BTreeMap::new();
    for r in records {
        groups
            .entry((class_key(r), r.n_axles()))
            .or_default()
            .push(r);
    }
    let mut label_count: BTreeMap<&str, usize> = BTreeMap::new();
    for (label, _) in groups.keys() {
        *label_count.entry(label.as_str()).or_default() += 1;
    }
    let name_of = |label: &str, n: usize| {
        if label_count[label] > 1 {
            format!("{label}/{n}")
        } else {
            label.to_string()
        }
    };
    let mut classes = Vec::new();
    for ((label, n), rs) in &groups {
        let gvw: Vec<f64> = rs.iter().map(|r| r.gvw_n()).collect();
        let axle_shares = (0..*n)
            .map(|i| {
                let sh: Vec<f64> = rs
                    .iter()
                    .filter(|r| r.gvw_n() > 0.0)
                    .map(|r| r.axle_weights_n[i] / r.gvw_n())
                    .collect();
                let (m, s) = mean_std(&sh);
                Share {
                    mean: if m.is_finite() && m > 0.0 {
                        m
                    } else {
                        1.0 / *n as f64
                    },
                    sd: if s.is_finite() { s } else { 0.0 },
                }
            })
            .collect();
        let axle_spacings_m = (0..n - 1)
            .map(|j| {
                let x: Vec<f64> = rs.iter().map(|r| r.axle_spacings_m[j]).collect();
                mixture_or_const(&x, opt.max_components)
            })
            .collect();
        let tw: Vec<f64> = rs.iter().map(|r| r.track_width_m).collect();
        classes.push(VehicleClass {
            name: name_of(label, *n),
            n_axles: *n,
            gvw_n: mixture_or_const(&gvw, opt.max_components),
            axle_shares,
            axle_spacings_m,
            track_width_m: mixture_or_const(&tw, 1),
        });
    }

    // Lanes.
    let mut by_lane: BTreeMap<u32, Vec<&VehicleRecord>> = BTreeMap::new();
    for r in records {
        by_lane.entry(r.lane).or_default().push(r);
    }
    let mut lanes = Vec::new();
    for (lane, mut rs) in by_lane {
        let dir = rs[0].direction;
        if rs.iter().any(|r| r.direction != dir) {
            bail!("lane {lane} carries vehicles in both directions; each lane stream needs one direction");
        }
        rs.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        let mut counts = vec![0usize; nb];
        let mut speeds: Vec<Vec<f64>> = vec![Vec::new(); nb];
        for r in &rs {
            let b = block_of(r.time_s);
            counts[b] += 1;
            speeds[b].push(r.speed_mps);
        }
        let hours = opt.block_s / 3600.0;
        let flow: Vec<f64> = counts
            .iter()
            .map(|&c| c as f64 / (n_periods * hours))
            .collect();
        let all_v: Vec<f64> = rs.iter().map(|r| r.speed_mps).collect();
        let (vm, vs) = mean_std(&all_v);
        let vs = if vs.is_finite() { vs } else { 0.0 };
        let (mut mean, mut sd) = (Vec::with_capacity(nb), Vec::with_capacity(nb));
        for v in &speeds {
            if v.len() >= 2 {
                let (m, s) = mean_std(v);
                mean.push(m);
                sd.push(s);
            } else {
                mean.push(vm);
                sd.push(vs);
            }
        }
        let vmin = all_v.iter().copied().fold(f64::INFINITY, f64::min);
        let vmax = all_v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let heads: Vec<f64> = rs
            .windows(2)
            .map(|w| w[1].time_s - w[0].time_s)
            .filter(|h| *h > 0.0)
            .collect();
        let headway = match opt.headway {
            HeadwayFit::FreeFlow => {
                let qmax = flow.iter().copied().fold(0.0, f64::max);
                let mut min_s = heads.iter().copied().fold(f64::INFINITY, f64::min);
                if !min_s.is_finite() {
                    min_s = 0.0;
                }
                if qmax > 0.0 {
                    // Keep the exponential part's mean positive in the busiest block.
                    min_s = min_s.min(0.9 * 3600.0 / qmax);
                }
                Headway::FreeFlow { min_s }
            }
            HeadwayFit::Empirical => {
                if heads.is_empty() {
                    Headway::Constant
                } else {
                    Headway::Empirical {
                        headways_s: heads,
                        scale_to_flow: true,
                    }
                }
            }
        };
        let mut shares: BTreeMap<String, f64> = BTreeMap::new();
        for r in &rs {
            *shares
                .entry(name_of(&class_key(r), r.n_axles()))
                .or_default() += 1.0;
        }
        let tot = rs.len() as f64;
        for v in shares.values_mut() {
            *v /= tot;
        }
        let same = |v: &Vec<f64>| v.iter().all(|x| *x == v[0]);
        lanes.push(LaneModel {
            lane,
            direction: dir,
            flow_veh_per_h: flow,
            speed: SpeedModel {
                mean_mps: if same(&mean) {
                    PerBlock::Constant(mean[0])
                } else {
                    PerBlock::Blocks(mean)
                },
                sd_mps: if same(&sd) {
                    PerBlock::Constant(sd[0])
                } else {
                    PerBlock::Blocks(sd)
                },
                min_mps: vmin,
                max_mps: vmax,
            },
            class_shares: shares,
            headway,
        });
    }
    let m = FleetModel {
        description: Some(format!(
            "fitted by wvb from {} records over {} period(s) of {} s",
            records.len(),
            n_periods,
            period
        )),
        block_s: opt.block_s,
        no_overlap_length_m,
        no_overlap: Default::default(),
        classes,
        lanes,
    };
    m.validate()?;
    Ok(m)
}

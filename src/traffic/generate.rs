//! Synthetic traffic from a [`FleetModel`].
//!
//! Each lane is an independent stream drawn from `seed::rng(seed::substream(seed,
//! lane))` (see [`crate::shared::seed`]), so adding a lane does not change the others and the
//! result does not depend on the number of threads. Per vehicle, in this order: headway, class,
//! GVW, axle shares, spacings, track width, speed. Then the no-overlap rule (after BTLS): the
//! follower's headway is at least
//! `max((L_lead + 1 m)/v_follow, (D + 1 m + L_lead)/v_lead − D/v_follow) + 0.1 s`,
//! `L_lead` the leader's body length ([`VehicleRecord::length_m`]) and `D` the model's
//! `no_overlap_length_m`: the first term keeps 1 m between bodies at the reference section, the
//! second keeps a faster follower from closing that gap within `D`. With `no_overlap = "delay"`
//! (default) a headway shorter than that is lengthened to it; with `"follow"` a faster follower
//! whose catch-up term binds first takes its leader's speed (then only the first term applies).
//!
//! Values are quantised to measurement resolution, so that the CSV written from them is exact and
//! short: time up to 1 ms (rounded up, so the rule still holds), speed 0.01 m/s, axle weights
//! 10 N, spacings and track width 1 mm. A GVW draw below 1 kN is raised to 1 kN.
use crate::shared::seed::{rng, substream};
use crate::traffic::dist::{MixtureSampler, Sampler};
use crate::traffic::fleet::{FleetModel, Headway, PerBlock};
use crate::traffic::record::{FilledFields, VehicleRecord, FRONT_OVERHANG_M, REAR_OVERHANG_M};

/// Minimum headway (s) of a follower behind a leader of body length `l_lead` (m) and speed
/// `v_lead` (m/s), the follower at `v_follow`, over a catch-up length `d` (m). See the module
/// documentation.
#[inline]
pub fn min_headway_s(l_lead: f64, v_lead: f64, v_follow: f64, d: f64) -> f64 {
    ((l_lead + 1.0) / v_follow).max((d + 1.0 + l_lead) / v_lead - d / v_follow) + 0.1
}

struct ClassGen {
    name: String,
    gvw: MixtureSampler,
    shares: Vec<(f64, f64)>,
    spacings: Vec<MixtureSampler>,
    track: MixtureSampler,
}

struct LaneGen {
    lane: u32,
    direction: crate::traffic::Direction,
    /// (cumulative share, class index).
    classes: Vec<(f64, usize)>,
    flows: Vec<f64>,
    speed_mean: PerBlock,
    speed_sd: PerBlock,
    speed_min: f64,
    speed_max: f64,
    headway: Headway,
    empirical_mean: f64,
}

/// A fleet model prepared for sampling.
pub struct Generator {
    classes: Vec<ClassGen>,
    lanes: Vec<LaneGen>,
    block_s: f64,
    nb: usize,
    d: f64,
    follow: bool,
}

/// Previous vehicle in a lane: (time, speed, body length).
type Prev = (f64, f64, f64);

impl Generator {
    /// Validates and prepares `model`.
    pub fn new(model: &FleetModel) -> anyhow::Result<Self> {
        model.validate()?;
        let classes = model
            .classes
            .iter()
            .map(|c| ClassGen {
                name: c.name.clone(),
                gvw: MixtureSampler::new(&c.gvw_n),
                shares: c.axle_shares.iter().map(|s| (s.mean, s.sd)).collect(),
                spacings: c.axle_spacings_m.iter().map(MixtureSampler::new).collect(),
                track: MixtureSampler::new(&c.track_width_m),
            })
            .collect();
        let lanes = model
            .lanes
            .iter()
            .map(|l| {
                let tot: f64 = l.class_shares.values().sum();
                let mut acc = 0.0;
                let classes = l
                    .class_shares
                    .iter()
                    .filter(|(_, s)| **s > 0.0)
                    .map(|(name, s)| {
                        acc += s / tot;
                        let idx = model
                            .classes
                            .iter()
                            .position(|c| &c.name == name)
                            .expect("validated");
                        (acc, idx)
                    })
                    .collect();
                let empirical_mean = match &l.headway {
                    Headway::Empirical { headways_s, .. } => {
                        headways_s.iter().sum::<f64>() / headways_s.len() as f64
                    }
                    _ => 0.0,
                };
                LaneGen {
                    lane: l.lane,
                    direction: l.direction,
                    classes,
                    flows: l.flow_veh_per_h.clone(),
                    speed_mean: l.speed.mean_mps.clone(),
                    speed_sd: l.speed.sd_mps.clone(),
                    speed_min: l.speed.min_mps,
                    speed_max: l.speed.max_mps,
                    headway: l.headway.clone(),
                    empirical_mean,
                }
            })
            .collect();
        Ok(Self {
            classes,
            lanes,
            block_s: model.block_s,
            nb: model.n_blocks(),
            d: model.no_overlap_length_m,
            follow: model.no_overlap == crate::traffic::fleet::NoOverlap::Follow,
        })
    }

    /// Lowest truncation speed over all lanes (m/s).
    pub fn min_speed_mps(&self) -> f64 {
        self.lanes
            .iter()
            .map(|l| l.speed_min)
            .fold(f64::INFINITY, f64::min)
    }

    #[inline]
    fn block(&self, t: f64) -> usize {
        ((t / self.block_s).floor() as i64).rem_euclid(self.nb as i64) as usize
    }

    #[inline]
    fn block_end(&self, t: f64) -> f64 {
        ((t / self.block_s).floor() + 1.0) * self.block_s
    }

    /// First time ≥ t in a block with positive flow (None if every block is empty).
    fn next_active(&self, l: &LaneGen, t: f64) -> Option<f64> {
        if l.flows[self.block(t)] > 0.0 {
            return Some(t);
        }
        let mut a = self.block_end(t);
        for _ in 0..self.nb {
            if l.flows[self.block(a)] > 0.0 {
                return Some(a);
            }
            a += self.block_s;
        }
        None
    }

    /// Next candidate arrival after `prev` (or from `t0`), before the no-overlap rule.
    fn candidate(
        &self,
        l: &LaneGen,
        prev: Option<Prev>,
        t0: f64,
        t1: f64,
        s: &mut Sampler,
    ) -> Option<f64> {
        match &l.headway {
            Headway::FreeFlow { min_s } => {
                // Piecewise-constant hazard λ_b = 1/(3600/Q_b − min_s) of the exponential part.
                let mut a = prev.map_or(t0, |p| p.0 + min_s);
                let mut u = s.std_exp();
                let mut empty = 0;
                while a < t1 {
                    let q = l.flows[self.block(a)];
                    let end = self.block_end(a);
                    if q > 0.0 {
                        empty = 0;
                        let lam = 1.0 / (3600.0 / q - min_s);
                        if u <= lam * (end - a) {
                            return Some(a + u / lam);
                        }
                        u -= lam * (end - a);
                    } else {
                        empty += 1;
                        if empty > self.nb {
                            return None;
                        }
                    }
                    a = end;
                }
                None
            }
            Headway::Constant => match prev {
                None => {
                    let a = self.next_active(l, t0)?;
                    Some(a + s.uniform() * 3600.0 / l.flows[self.block(a)])
                }
                Some(p) => {
                    let q = l.flows[self.block(p.0)];
                    if q > 0.0 {
                        self.next_active(l, p.0 + 3600.0 / q)
                    } else {
                        self.next_active(l, p.0)
                    }
                }
            },
            Headway::Congested {
                gap_mean_s,
                gap_sd_s,
                gap_min_s,
            } => {
                let t = match prev {
                    None => t0 + s.uniform() * gap_mean_s,
                    Some(p) => {
                        p.0 + p.2 / p.1
                            + s.trunc_normal(*gap_mean_s, *gap_sd_s, *gap_min_s, f64::INFINITY)
                    }
                };
                self.next_active(l, t)
            }
            Headway::Empirical {
                headways_s,
                scale_to_flow,
            } => {
                let h0 = headways_s[s.below(headways_s.len() as u64) as usize];
                let base = match prev {
                    None => t0,
                    Some(p) => p.0,
                };
                let a = self.next_active(l, base)?;
                let h = if *scale_to_flow {
                    h0 * (3600.0 / l.flows[self.block(a)]) / l.empirical_mean
                } else {
                    h0
                };
                match prev {
                    None => Some(a + s.uniform() * h),
                    Some(_) => self.next_active(l, a + h),
                }
            }
        }
    }

    fn vehicle(&self, l: &LaneGen, t: f64, s: &mut Sampler) -> VehicleRecord {
        let u = s.uniform();
        let ci = l
            .classes
            .iter()
            .find(|(c, _)| u < *c)
            .or(l.classes.last())
            .map(|x| x.1)
            .expect("validated: at least one class");
        let c = &self.classes[ci];
        let gvw = c.gvw.sample(s).max(1000.0);
        let mut shares: Vec<f64> = c
            .shares
            .iter()
            .map(|&(m, sd)| (m + sd * s.std_normal()).max(0.005))
            .collect();
        let tot: f64 = shares.iter().sum();
        for w in shares.iter_mut() {
            *w = (*w / tot * gvw / 10.0).round() * 10.0;
        }
        let spacings: Vec<f64> = c
            .spacings
            .iter()
            .map(|m| (m.sample(s).max(0.1) * 1000.0).round() / 1000.0)
            .collect();
        let track = (c.track.sample(s).clamp(0.6, 3.5) * 1000.0).round() / 1000.0;
        let b = self.block(t);
        let v = s.trunc_normal(
            l.speed_mean.at(b),
            l.speed_sd.at(b),
            l.speed_min,
            l.speed_max,
        );
        let v = ((v * 100.0).round() / 100.0).max(0.01);
        VehicleRecord {
            time_s: t,
            lane: l.lane,
            direction: l.direction,
            speed_mps: v,
            axle_weights_n: shares,
            axle_spacings_m: spacings,
            track_width_m: track,
            class: Some(c.name.clone()),
            filled: FilledFields::default(),
        }
    }

    fn lane_stream(&self, l: &LaneGen, t0: f64, t1: f64, seed: u64, out: &mut Vec<VehicleRecord>) {
        let mut s = Sampler::new(rng(substream(seed, l.lane as u64)));
        let mut prev: Option<Prev> = None;
        while let Some(cand) = self.candidate(l, prev, t0, t1, &mut s) {
            if cand >= t1 {
                break;
            }
            let mut r = self.vehicle(l, cand, &mut s);
            let mut t = cand;
            if let Some(p) = prev {
                let h = min_headway_s(p.2, p.1, r.speed_mps, self.d);
                if self.follow && r.speed_mps > p.1 && t < p.0 + h {
                    r.speed_mps = p.1;
                }
                t = t.max(p.0 + min_headway_s(p.2, p.1, r.speed_mps, self.d));
            }
            let t = (t * 1000.0).ceil() / 1000.0;
            if t >= t1 {
                break;
            }
            r.time_s = t;
            let len = r.wheelbase_m() + FRONT_OVERHANG_M + REAR_OVERHANG_M;
            prev = Some((t, r.speed_mps, len));
            out.push(r);
        }
    }

    /// All vehicles whose front axle passes the reference section in [t0, t1) (s, on the model's
    /// clock: block `b` covers [b·block_s, (b+1)·block_s) modulo the profile period), sorted by
    /// time then lane. The lanes start empty at `t0`.
    pub fn interval(&self, t0: f64, t1: f64, seed: u64) -> Vec<VehicleRecord> {
        let mut out = Vec::new();
        for l in &self.lanes {
            self.lane_stream(l, t0, t1, seed, &mut out);
        }
        out.sort_by(|a, b| a.time_s.total_cmp(&b.time_s).then(a.lane.cmp(&b.lane)));
        out
    }
}

/// `hours` hours of traffic from t = 0 (s), sorted by time — a pure function of (model, hours,
/// seed).
///
/// # Panics
/// If `model` fails [`FleetModel::validate`] (models from [`FleetModel::load`] and
/// [`crate::traffic::fit`] always pass); use [`Generator::new`] to get the error instead.
pub fn generate(model: &FleetModel, hours: f64, seed: u64) -> Vec<VehicleRecord> {
    let g = Generator::new(model).unwrap_or_else(|e| panic!("invalid fleet model: {e}"));
    g.interval(0.0, hours * 3600.0, seed)
}

//! Checks made before any sample runs: every traffic record (or every fleet class) against the
//! chosen vehicle model and the bridge's lanes, and the plausibility of the inputs.
//!
//! A record the model cannot build is refused with the list of reasons and the options
//! (`vehicle_model`, `[traffic.filter]`, `[campaign] unbuildable = "moving_force"`), unless the
//! mapping rule maps it to a moving force. Plausibility checks only warn, naming the key and the
//! range.

use std::collections::BTreeMap;

use anyhow::{bail, Result};

use crate::scenario::{plausible, CampaignConfig, RecordModel, Scenario, Unbuildable};
use crate::shared::GRAVITY;
use crate::traffic::{FleetModel, VehicleRecord};
use crate::vehicle::library::{ModelKind, VehicleSpec};
use crate::vehicle::{VehicleError, VehicleModel};

/// How a record becomes a vehicle model: the chosen model, or the moving force for records it
/// cannot build when the mapping rule says so.
#[derive(Debug, Clone, Copy)]
pub struct VehiclePlan {
    primary: ModelKind,
    fallback: Option<ModelKind>,
    suspension: crate::vehicle::library::TruckSuspension,
    seat: Option<[f64; 3]>,
}

fn kind_of(m: RecordModel) -> ModelKind {
    match m {
        RecordModel::Truck3d => ModelKind::Truck3d,
        RecordModel::MovingForce => ModelKind::MovingForce,
    }
}

impl VehiclePlan {
    pub fn new(cfg: &CampaignConfig) -> Self {
        let primary = kind_of(cfg.vehicle_model);
        Self {
            primary,
            fallback: (cfg.unbuildable == Unbuildable::MovingForce
                && primary != ModelKind::MovingForce)
                .then_some(ModelKind::MovingForce),
            suspension: cfg.suspension,
            seat: cfg.seat_offset_m,
        }
    }

    fn spec(&self, kind: ModelKind, r: &VehicleRecord) -> VehicleSpec {
        VehicleSpec {
            seat_offset_m: self.seat,
            ..VehicleSpec::from_axles(
                kind,
                &r.axle_weights_n,
                &r.axle_spacings_m,
                r.track_width_m,
                self.suspension,
            )
        }
    }

    /// The model of a record, and whether the mapping rule replaced the chosen model.
    pub fn build(
        &self,
        r: &VehicleRecord,
        name: &str,
    ) -> std::result::Result<(VehicleModel, bool), VehicleError> {
        match self.spec(self.primary, r).build(name) {
            Ok(m) => Ok((m, false)),
            Err(e) => match self.fallback {
                Some(k) => self.spec(k, r).build(name).map(|m| (m, true)),
                None => Err(e),
            },
        }
    }
}

/// What the vehicle check found.
#[derive(Debug, Clone, Default)]
pub struct VehicleCheck {
    /// Records (or classes) mapped to moving forces, by reason.
    pub mapped: BTreeMap<String, u64>,
    /// One model per distinct vehicle shape class (axle count), for the time-step check.
    pub representatives: Vec<VehicleModel>,
}

impl VehicleCheck {
    pub fn n_mapped(&self) -> u64 {
        self.mapped.values().sum()
    }
}

/// A short description of a record for messages.
fn describe(r: &VehicleRecord) -> String {
    format!(
        "t = {} s, lane {}, {} axles, {:.1} kN",
        r.time_s,
        r.lane,
        r.n_axles(),
        r.gvw_n() / 1e3
    )
}

/// The problem of a failed build without the vehicle's name (so equal problems group).
fn problem(e: &VehicleError) -> String {
    match e.key {
        Some(k) => format!("`{k}` {}", e.problem),
        None => e.problem.clone(),
    }
}

fn refusal(
    what: &str,
    total: usize,
    cfg: &CampaignConfig,
    failures: &BTreeMap<String, (u64, Vec<String>)>,
) -> anyhow::Error {
    let n: u64 = failures.values().map(|(n, _)| n).sum();
    let mut msg = format!(
        "{n} of the {total} {what} cannot be built as vehicle_model = \"{}\":",
        cfg.vehicle_model.as_str()
    );
    for (p, (count, examples)) in failures {
        msg += &format!("\n  - {count} × {p} (e.g. {})", examples.join("; "));
    }
    msg +=
        "\noptions: [campaign] vehicle_model = \"moving_force\" (every vehicle a moving force); \
            [traffic.filter] (e.g. max_axles, min_axles, max_gvw_n, exclude_classes) to drop them; \
            or [campaign] unbuildable = \"moving_force\" to run just these as moving forces \
            (counted in the manifest)";
    anyhow::anyhow!(msg)
}

/// Checks every record against the vehicle plan.
pub fn check_records(
    records: &[VehicleRecord],
    cfg: &CampaignConfig,
    plan: &VehiclePlan,
) -> Result<VehicleCheck> {
    let mut check = VehicleCheck::default();
    let mut failures: BTreeMap<String, (u64, Vec<String>)> = BTreeMap::new();
    let mut seen_axles: BTreeMap<usize, ()> = BTreeMap::new();
    for (k, r) in records.iter().enumerate() {
        match plan.build(r, &format!("record {}", k + 1)) {
            Ok((m, mapped)) => {
                if mapped {
                    let why = plan
                        .spec(plan.primary, r)
                        .build("")
                        .err()
                        .map(|e| problem(&e))
                        .unwrap_or_default();
                    *check.mapped.entry(why).or_insert(0) += 1;
                }
                if seen_axles.insert(r.n_axles(), ()).is_none() {
                    let mut m = m;
                    m.name = format!("{}-axle vehicle ({})", r.n_axles(), describe(r));
                    check.representatives.push(m);
                }
            }
            Err(e) => {
                let f = failures.entry(problem(&e)).or_default();
                f.0 += 1;
                if f.1.len() < 3 {
                    f.1.push(describe(r));
                }
            }
        }
    }
    if !failures.is_empty() {
        return Err(refusal("records", records.len(), cfg, &failures));
    }
    Ok(check)
}

/// A vehicle of a fleet class at its mean values.
fn class_vehicle(c: &crate::traffic::VehicleClass) -> VehicleRecord {
    let gvw = c.gvw_n.mean();
    let shares: f64 = c.axle_shares.iter().map(|s| s.mean).sum();
    VehicleRecord {
        time_s: 0.0,
        lane: 1,
        direction: Default::default(),
        speed_mps: 25.0,
        axle_weights_n: c
            .axle_shares
            .iter()
            .map(|s| gvw * s.mean / shares)
            .collect(),
        axle_spacings_m: c.axle_spacings_m.iter().map(|m| m.mean()).collect(),
        track_width_m: c.track_width_m.mean(),
        class: Some(c.name.clone()),
        filled: Default::default(),
    }
}

/// Checks every class of a fleet model (at its mean values) against the vehicle plan, and that
/// its lanes exist on the bridge.
pub fn check_fleet(
    model: &FleetModel,
    cfg: &CampaignConfig,
    plan: &VehiclePlan,
) -> Result<VehicleCheck> {
    let mut check = VehicleCheck::default();
    let mut failures: BTreeMap<String, (u64, Vec<String>)> = BTreeMap::new();
    for c in &model.classes {
        let r = class_vehicle(c);
        match plan.build(&r, &format!("class {}", c.name)) {
            Ok((mut m, mapped)) => {
                if mapped {
                    *check.mapped.entry(format!("class {}", c.name)).or_insert(0) += 1;
                }
                m.name = format!("class `{}` ({} axles)", c.name, c.n_axles);
                check.representatives.push(m);
            }
            Err(e) => {
                let f = failures.entry(problem(&e)).or_default();
                f.0 += 1;
                f.1.push(format!("class `{}`", c.name));
            }
        }
    }
    if !failures.is_empty() {
        return Err(refusal(
            "fleet classes",
            model.classes.len(),
            cfg,
            &failures,
        ));
    }
    Ok(check)
}

/// Checks that every deck lane used by the traffic is one of `bridge.lanes`.
pub fn check_lanes(scenario: &Scenario, used: &BTreeMap<u32, u64>) -> Result<()> {
    let n = scenario.bridge.lane_count();
    let bad: Vec<String> = used
        .iter()
        .filter(|(l, _)| **l == 0 || **l as usize > n)
        .map(|(l, c)| format!("lane {l} ({c} vehicles)"))
        .collect();
    if !bad.is_empty() {
        let defined = if scenario.bridge.lanes.is_some() {
            format!("bridge.lanes defines {n} lane(s)")
        } else {
            "bridge.lanes is not given (one lane at Y = 0)".to_string()
        };
        bail!(
            "{defined}, but the traffic uses {}: give bridge.lanes one centreline Y (m) per deck \
             lane, or map the traffic's lanes with [traffic] lane_map",
            bad.join(", ")
        );
    }
    Ok(())
}

/// Warnings for records outside engineering ranges ([`plausible`]), naming the field and the
/// range, with the first offending record.
pub fn record_warnings(records: &[VehicleRecord]) -> Vec<String> {
    let t = |n: f64| n / GRAVITY / 1e3;
    type Check = (String, Box<dyn Fn(&VehicleRecord) -> bool>);
    let checks: [Check; 3] = [
        (
            format!(
                "a gross weight above {:.0} t (the heaviest road transports)",
                t(plausible::GVW_N)
            ),
            Box::new(|r| r.gvw_n() > plausible::GVW_N),
        ),
        (
            format!("an axle above {:.0} t", t(plausible::AXLE_N)),
            Box::new(|r| r.axle_weights_n.iter().any(|w| *w > plausible::AXLE_N)),
        ),
        (
            format!("a speed above {} m/s (180 km/h)", plausible::SPEED_MPS),
            Box::new(|r| r.speed_mps > plausible::SPEED_MPS),
        ),
    ];
    checks
        .iter()
        .filter_map(|(what, bad)| {
            let n = records.iter().filter(|r| bad(r)).count();
            records.iter().find(|r| bad(r)).map(|first| {
                format!(
                    "traffic records: {n} vehicle(s) with {what}, e.g. {}: are the weights in N and the speeds in m/s?",
                    describe(first)
                )
            })
        })
        .collect()
}

//! The `[vehicle_wind]` section of a scenario (docs/vehicles.md): air density, per-lane factors,
//! and the aerodynamic vehicle classes (coefficients, reference area and moment length, weight
//! and track for the accident tool, the `[[vehicles]]` entries they apply to, optional deck
//! interference factors). And [`SteadyVehicleWind`], external loads that put a steady (optionally
//! slowly ramped) crosswind on the body DOFs of placed vehicles through the solver's vehicle hook.
//!
//! ```toml
//! [vehicle_wind]
//! air_density = 1.225          # kg/m³
//! lane_factors = [1.0, 0.9]    # per bridge lane, multiplies the coefficients
//! [vehicle_wind.classes.light_truck]
//! coefficients = "T1"          # built-in placeholder (not measured); or a [..table] / [..polynomials]
//! area_m2 = 10.5
//! h_ref_m = 1.5
//! moment_length = "h_ref"      # or "length" (seed 000: the vehicle length `length_m`)
//! weight_n = 88290.0           # for `wvb vehicle accident`
//! track_m = 2.2
//! vehicles = ["v1"]            # [[vehicles]] names that carry these coefficients
//! ```

use std::collections::BTreeMap;

use anyhow::{anyhow, bail, Result};
use serde::{Deserialize, Serialize};

use crate::solver::{Event, ExternalLoads};
use crate::vehicle::accident::AccidentVehicle;
use crate::vehicle::wind::{
    BodyDofs, CoefficientPolynomials, CoefficientSet, CoefficientTable, DeckInterference,
    RelativeWind, VehicleAero,
};

/// Default air density (kg/m³, ISA sea level).
pub const AIR_DENSITY: f64 = 1.225;

/// Which length the moment coefficients are referenced to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum MomentLength {
    /// `h_ref_m` (the vehicle height h_v by convention; seeds 001, 004).
    #[default]
    HRef,
    /// `length_m` (seed 000).
    Length,
}

/// One aerodynamic vehicle class.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleClass {
    /// A built-in set (`"T1"`); or give `table` or `polynomials`.
    pub coefficients: Option<String>,
    pub table: Option<CoefficientTable>,
    pub polynomials: Option<CoefficientPolynomials>,
    /// Reference area A (m²).
    #[serde(default = "default_area")]
    pub area_m2: f64,
    /// Reference height h_ref (m).
    #[serde(default = "default_h_ref")]
    pub h_ref_m: f64,
    /// Vehicle length (m), needed when `moment_length = "length"`.
    pub length_m: Option<f64>,
    #[serde(default)]
    pub moment_length: MomentLength,
    /// Seed 000's attitude form C(ψ) + C′(ψ)·β_w.
    #[serde(default)]
    pub vertical_slopes: bool,
    /// Weight W (N) and track b (m) for the accident tool.
    pub weight_n: Option<f64>,
    pub track_m: Option<f64>,
    /// Names of `[[vehicles]]` entries with these coefficients.
    #[serde(default)]
    pub vehicles: Vec<String>,
    /// Seed 000's deck-interference factors (21 segments of [c0, c1, c2] per deck force).
    pub deck_interference: Option<DeckInterference>,
}

fn default_area() -> f64 {
    10.5
}
fn default_h_ref() -> f64 {
    1.5
}
fn default_rho() -> f64 {
    AIR_DENSITY
}

/// The `[vehicle_wind]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleWindConfig {
    #[serde(default = "default_rho")]
    pub air_density: f64,
    /// Coefficient multiplier per bridge lane (lane 1 first); 1 for lanes not listed.
    #[serde(default)]
    pub lane_factors: Vec<f64>,
    /// Wake factor: multiplies the wind loads of a vehicle while an upwind-lane vehicle overlaps
    /// it along the deck (docs/vehicles.md, "Wake"); None: no wake rule.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wake_factor: Option<f64>,
    /// Entry ramp (s): in wind-on runs each vehicle's wind loads rise as a raised cosine over
    /// the first `entry_ramp_s` after it enters the simulation (the start of its approach), as if
    /// it drove out of a sheltered approach, so that it does not meet the full wind at once from
    /// its windless equilibrium (docs/vehicles.md, "Entry ramp"); 0: no ramp.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub entry_ramp_s: f64,
    pub classes: BTreeMap<String, VehicleClass>,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// The raised cosine ½(1 − cos πτ) of τ ∈ [0, 1]: 0 below, 1 above (smooth start and end).
pub fn raised_cosine(tau: f64) -> f64 {
    if tau <= 0.0 {
        0.0
    } else if tau >= 1.0 {
        1.0
    } else {
        0.5 * (1.0 - (std::f64::consts::PI * tau).cos())
    }
}

impl VehicleWindConfig {
    /// Checks values the schema cannot; errors name the key as `vehicle_wind.…`.
    pub fn validate(&self, vehicle_names: &[String]) -> Result<()> {
        if !(self.air_density > 0.0 && self.air_density.is_finite()) {
            bail!(
                "vehicle_wind.air_density = {} must be a positive density (kg/m³)",
                self.air_density
            );
        }
        if let Some((i, f)) = self
            .lane_factors
            .iter()
            .enumerate()
            .find(|(_, f)| !(**f >= 0.0 && f.is_finite()))
        {
            bail!("vehicle_wind.lane_factors[{i}] = {f} must be a finite factor ≥ 0");
        }
        if !(self.entry_ramp_s >= 0.0 && self.entry_ramp_s.is_finite()) {
            bail!(
                "vehicle_wind.entry_ramp_s = {} must be a finite time ≥ 0 s (e.g. 3, shorter than the approach takes), or 0 for no ramp",
                self.entry_ramp_s
            );
        }
        if let Some(f) = self.wake_factor {
            if !(f >= 0.0 && f.is_finite()) {
                bail!("vehicle_wind.wake_factor = {f} must be a finite factor ≥ 0 (e.g. 0.5), or left out for no wake rule");
            }
        }
        if self.classes.is_empty() {
            bail!("vehicle_wind.classes is empty: define at least one class, e.g. [vehicle_wind.classes.light_truck] with coefficients = \"T1\"");
        }
        let mut owner: BTreeMap<&str, &str> = BTreeMap::new();
        for (name, c) in &self.classes {
            let key = |k: &str| format!("vehicle_wind.classes.{name}.{k}");
            let given = [
                c.coefficients.is_some(),
                c.table.is_some(),
                c.polynomials.is_some(),
            ];
            if given.iter().filter(|g| **g).count() != 1 {
                bail!("vehicle_wind.classes.{name}: give exactly one of `coefficients` (a built-in set: \"T1\"), `table` or `polynomials`");
            }
            if let Some(b) = &c.coefficients {
                if CoefficientSet::builtin(b).is_none() {
                    bail!("{} = \"{b}\" is not a built-in set; the built-in set is \"T1\" (a placeholder, not measured)", key("coefficients"));
                }
            }
            if let Some(t) = &c.table {
                t.validate().map_err(|e| anyhow!("{}: {e}", key("table")))?;
            }
            for (k, v) in [
                ("area_m2", Some(c.area_m2)),
                ("h_ref_m", Some(c.h_ref_m)),
                ("length_m", c.length_m),
                ("weight_n", c.weight_n),
                ("track_m", c.track_m),
            ] {
                if let Some(v) = v {
                    if !(v > 0.0 && v.is_finite()) {
                        bail!("{} = {v} must be positive", key(k));
                    }
                }
            }
            if c.moment_length == MomentLength::Length && c.length_m.is_none() {
                bail!(
                    "{} is required by moment_length = \"length\"",
                    key("length_m")
                );
            }
            if let Some(r) = &c.deck_interference {
                r.validate()
                    .map_err(|e| anyhow!("{}: {e}", key("deck_interference")))?;
                if c.length_m.is_none() {
                    bail!("{} needs {}: the vehicle length L_v, whose thirds are the 21 deck segments of the factors", key("deck_interference"), key("length_m"));
                }
            }
            for v in &c.vehicles {
                if !vehicle_names.contains(v) {
                    bail!(
                        "{} names `{v}`, which is not a [[vehicles]] entry (names: {})",
                        key("vehicles"),
                        vehicle_names.join(", ")
                    );
                }
                if let Some(o) = owner.insert(v, name) {
                    bail!("vehicle `{v}` is in two classes, `{o}` and `{name}`");
                }
            }
        }
        Ok(())
    }

    /// The class's aerodynamics with the lane factor `factor`.
    pub fn aero(&self, class: &str, factor: f64) -> Result<VehicleAero> {
        let c = self
            .classes
            .get(class)
            .ok_or_else(|| anyhow!("vehicle_wind.classes has no class `{class}`"))?;
        let coefficients = match (&c.coefficients, &c.table, &c.polynomials) {
            (Some(b), _, _) => {
                CoefficientSet::builtin(b).ok_or_else(|| anyhow!("unknown built-in set `{b}`"))?
            }
            (_, Some(t), _) => CoefficientSet::Table(t.clone()),
            (_, _, Some(p)) => CoefficientSet::Polynomials(p.clone()),
            _ => bail!("vehicle_wind.classes.{class} has no coefficients"),
        };
        Ok(VehicleAero {
            coefficients,
            area: c.area_m2,
            moment_length: match c.moment_length {
                MomentLength::HRef => c.h_ref_m,
                MomentLength::Length => c.length_m.unwrap_or(c.h_ref_m),
            },
            air_density: self.air_density,
            factor,
            vertical_slopes: c.vertical_slopes,
        })
    }

    /// Every class as an accident-tool vehicle (needs `weight_n` and `track_m`).
    pub fn accident_vehicles(&self) -> Result<Vec<AccidentVehicle>> {
        self.classes
            .iter()
            .map(|(name, c)| {
                let need = |v: Option<f64>, k: &str| {
                    v.ok_or_else(|| {
                        anyhow!(
                            "vehicle_wind.classes.{name}.{k} is required by `wvb vehicle accident`"
                        )
                    })
                };
                Ok(AccidentVehicle {
                    name: name.clone(),
                    aero: self.aero(name, 1.0)?,
                    weight: need(c.weight_n, "weight_n")?,
                    track: need(c.track_m, "track_m")?,
                })
            })
            .collect()
    }

    /// The class of a `[[vehicles]]` entry, if any.
    pub fn class_of(&self, vehicle: &str) -> Option<&str> {
        self.classes
            .iter()
            .find(|(_, c)| c.vehicles.iter().any(|v| v == vehicle))
            .map(|(n, _)| n.as_str())
    }

    /// The factor of lane `lane` (1-based).
    pub fn lane_factor(&self, lane: usize) -> f64 {
        lane.checked_sub(1)
            .and_then(|i| self.lane_factors.get(i))
            .copied()
            .unwrap_or(1.0)
    }
}

/// The wind on one placed vehicle.
#[derive(Debug, Clone)]
pub struct PlacedWind {
    pub aero: VehicleAero,
    pub dofs: BodyDofs,
    /// Direction of travel (±1) and speed (m/s).
    pub dir: f64,
    pub speed: f64,
    /// The class's vehicle length L_v (m, `length_m`): the deck-interference segments are L_v/3
    /// long, and the wake rule takes the body as L_v long.
    pub length: Option<f64>,
    /// The class's deck-interference factors, applied to the deck forces by a wind-on run
    /// (`scenario::wind::VehicleWind`); they need `length`.
    pub interference: Option<DeckInterference>,
}

/// A steady, spatially uniform crosswind of mean speed `speed` blowing towards `toward`·Y
/// (±1), ramped in from 0 over [t0, t1] by U(t) = U·(1 − cos πτ)/2, τ = (t − t0)/(t1 − t0), and
/// applied as quasi-static loads (no body-velocity terms) to the body DOFs of the vehicles that
/// have a [`PlacedWind`]. No modal loads: the deck's own wind is the deck-wind code's.
#[derive(Debug, Clone)]
pub struct SteadyVehicleWind {
    pub speed: f64,
    pub toward: f64,
    pub ramp: Option<(f64, f64)>,
    /// One entry per placement of the event (in its order).
    pub placed: Vec<Option<PlacedWind>>,
}

impl SteadyVehicleWind {
    /// The wind speed at time t (m/s).
    pub fn speed_at(&self, t: f64) -> f64 {
        match self.ramp {
            Some((t0, t1)) if t < t1 => self.speed * raised_cosine((t - t0) / (t1 - t0)),
            _ => self.speed,
        }
    }

    /// The loads of `event`'s vehicles that belong to a class of `cfg`; `cg_height` gives each
    /// model's centre-of-gravity height (m) and `lane` each placement's lane (1-based) if known.
    pub fn for_event(
        cfg: &VehicleWindConfig,
        event: &Event,
        classes: &[Option<String>],
        lanes: &[Option<usize>],
        cg_height: &[f64],
        speed: f64,
        toward: f64,
    ) -> Result<Self> {
        let mut placed = Vec::with_capacity(event.placements.len());
        for (i, p) in event.placements.iter().enumerate() {
            placed.push(match classes.get(i).cloned().flatten() {
                Some(c) => {
                    let factor = lanes
                        .get(i)
                        .copied()
                        .flatten()
                        .map_or(1.0, |l| cfg.lane_factor(l));
                    Some(PlacedWind {
                        aero: cfg.aero(&c, factor)?,
                        dofs: BodyDofs::of(&event.models[p.model], cg_height[p.model]),
                        dir: p.direction.sign(),
                        speed: p.speed,
                        length: cfg.classes.get(&c).and_then(|k| k.length_m),
                        interference: cfg
                            .classes
                            .get(&c)
                            .and_then(|k| k.deck_interference.clone()),
                    })
                }
                None => None,
            });
        }
        Ok(Self {
            speed,
            toward,
            ramp: None,
            placed,
        })
    }
}

impl SteadyVehicleWind {
    /// The steady crosswind of a scenario's `[vehicle_wind]` on its `[[vehicles]]` event (built
    /// by `Scenario::event`, same order): each entry's class, lane factor (an entry placed by `y`
    /// gets 1) and the centre-of-gravity height of its truck suspension.
    pub fn for_scenario(
        sc: &super::Scenario,
        event: &Event,
        speed: f64,
        toward: f64,
    ) -> Result<Self> {
        let Some(cfg) = &sc.vehicle_wind else {
            bail!("{}: no [vehicle_wind] section", sc.origin);
        };
        let n = sc.vehicles.len();
        if event.placements.len() != n {
            bail!(
                "the event has {} placements, the scenario {n} [[vehicles]]",
                event.placements.len()
            );
        }
        let classes: Vec<Option<String>> = (0..n)
            .map(|i| cfg.class_of(&sc.vehicle_name(i)).map(str::to_string))
            .collect();
        let lanes: Vec<Option<usize>> = sc
            .vehicles
            .iter()
            .map(|v| match (v.lane, v.y) {
                (_, Some(_)) => None,
                (l, None) => Some(l.unwrap_or(1)),
            })
            .collect();
        let cg: Vec<f64> = sc
            .vehicles
            .iter()
            .map(|v| v.model.suspension.cg_height)
            .collect();
        Self::for_event(cfg, event, &classes, &lanes, &cg, speed, toward)
    }
}

impl ExternalLoads for SteadyVehicleWind {
    fn modal(&mut self, _: f64, _: &[f64], _: &[f64], _: &mut [f64]) {}

    fn vehicle(&mut self, t: f64, instance: usize, _x_front: f64, force: &mut [f64]) {
        let u = self.speed_at(t);
        if let Some(Some(p)) = self.placed.get(instance) {
            let rw = RelativeWind::crosswind(p.speed, p.dir, self.toward, u, 0.0, 0.0, 0.0);
            p.dofs.add(&p.aero.loads(&rw), force);
        }
    }

    /// The wind comes from −toward·Y, which is −dir·toward in the vehicle's y.
    fn windward(&self, instance: usize) -> Option<f64> {
        match self.placed.get(instance) {
            Some(Some(p)) => Some(-p.dir * self.toward),
            _ => None,
        }
    }
}

impl super::Scenario {
    /// Whether runs of this scenario report vehicle safety and comfort (simulate's vehicle
    /// histories and summary keys, the campaign's vehicle columns): with `[vehicle_wind]`,
    /// unilateral tyres or slip-angle tyres. Without any the outputs are as before these existed.
    pub fn vehicle_outputs(&self) -> bool {
        self.vehicle_wind.is_some()
            || self.solver.contact == crate::solver::ContactLaw::Unilateral
            || self.solver.tyre_lateral == crate::solver::TyreLateral::Slip
    }
}

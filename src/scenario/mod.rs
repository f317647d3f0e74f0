//! Scenario files (TOML): schema, loading with file/key context, validation, and construction of
//! the modal basis, vehicles and solver options. Unknown keys are rejected. SI units throughout
//! (see the crate documentation for axes and signs).

pub mod campaign;
pub mod rail_traffic;
pub mod track;
pub mod vehicle_wind;
pub mod wind;

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use serde::{Deserialize, Serialize};

use crate::bridge::{BridgeConfig, ModalBasis, Quantity};
use crate::field::roughness::{wheel_paths, RoughnessConfig, RoughnessPlan};
use crate::shared::{Direction, DEFAULT_TRACK_WIDTH_M};
use crate::solver::{ContactLaw, Coupling, Event, Placement, SolverOptions, TyreLateral};
use crate::traffic::WindowConfig;
use crate::vehicle::lateral::Driver;
use crate::vehicle::library::VehicleSpec;
use crate::vehicle::VehicleModel;

pub use campaign::{
    CampaignConfig, CampaignWind, RecordModel, SpeedDistribution, SpeedPlan, Unbuildable,
};

/// The `[solver]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverConfig {
    /// Time step (s).
    pub dt: f64,
    /// Free vibration after the last vehicle leaves (s); default one fundamental period.
    pub free_vibration: Option<f64>,
    /// Approach length before the deck (m) on which vehicles start, in equilibrium; default 0.
    #[serde(default)]
    pub approach: f64,
    /// Coupling tolerance on contact forces, relative to the largest static contact load.
    #[serde(default = "default_tol")]
    pub tolerance: f64,
    #[serde(default = "default_iter")]
    pub max_iterations: usize,
    #[serde(default)]
    pub coupling: Coupling,
    /// Frequency (Hz) up to which bridge modes must be resolved by the time step (ω·Δt ≤ 1);
    /// default max(30 Hz, 1.5 × the highest vehicle frequency).
    pub resolve_hz: Option<f64>,
    /// Vertical tyre law: `"bilateral"` (default) or `"unilateral"` (wheels lift off at zero
    /// force; docs/vehicles.md). Left out of the serialised scenario when bilateral, so the
    /// hashes of earlier scenarios stay.
    #[serde(default, skip_serializing_if = "ContactLaw::is_bilateral")]
    pub contact: ContactLaw,
    /// Lateral tyre law of the 3-D truck: `"spring"` (default) or `"slip"` (the slip-angle law
    /// with free lateral motion; docs/vehicles.md). Left out of the serialised scenario when
    /// `"spring"`.
    #[serde(default, skip_serializing_if = "TyreLateral::is_spring")]
    pub tyre_lateral: TyreLateral,
}

/// The `[driver]` section: seed 000's driver δ = −λ₁·Y(t − ε) − λ₂·Ẏ(t − ε) on the front axle of
/// every 3-D truck (needs `[solver] tyre_lateral = "slip"`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriverConfig {
    /// λ₁ (rad/m).
    pub lambda1: f64,
    /// λ₂ (rad·s/m).
    pub lambda2: f64,
    /// Reaction time ε (s), ≥ `solver.dt`.
    pub delay_s: f64,
    /// Run even when a vehicle's closed loop is unstable (default false: an error).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub allow_unstable: bool,
}

impl DriverConfig {
    pub fn driver(&self) -> Driver {
        Driver {
            lambda1: self.lambda1,
            lambda2: self.lambda2,
            delay: self.delay_s,
        }
    }
}

fn default_tol() -> f64 {
    1e-9
}
fn default_iter() -> usize {
    100
}

/// One vehicle of a single-event scenario: where and how fast it runs, and its model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleEntry {
    /// Name used in outputs (default `v1`, `v2`, …).
    pub name: Option<String>,
    /// Lane number (1-based, from `bridge.lanes`), or an explicit lateral position `y` (m).
    pub lane: Option<usize>,
    pub y: Option<f64>,
    #[serde(default)]
    pub direction: Direction,
    /// Speed (m/s).
    pub speed: f64,
    /// Time the front axle enters the deck (s).
    #[serde(default)]
    pub entry_time: f64,
    pub model: VehicleSpec,
}

/// A scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub bridge: BridgeConfig,
    pub solver: SolverConfig,
    /// Vehicles of a single event (`wvb simulate`).
    #[serde(default)]
    pub vehicles: Vec<VehicleEntry>,
    /// Road roughness (`field::roughness`); smooth when absent.
    pub roughness: Option<RoughnessConfig>,
    /// Traffic windows of a campaign (`traffic::window`).
    pub traffic: Option<WindowConfig>,
    /// Monte Carlo campaign settings (`wvb run`).
    pub campaign: Option<CampaignConfig>,
    /// Wind field and deck aerodynamics (`scenario::wind`, docs/wind.md); no wind when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wind: Option<wind::WindSection>,
    /// Wind on vehicles: coefficient classes, lane factors (`scenario::vehicle_wind`, docs/vehicles.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle_wind: Option<vehicle_wind::VehicleWindConfig>,
    /// Seed 000's driver (docs/vehicles.md); no steering when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub driver: Option<DriverConfig>,
    /// Rail track irregularity (`field::track`, docs/rail.md); a perfect track when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub track: Option<crate::field::track::TrackConfig>,
    /// Trains of a single rail event (`wvb simulate`, docs/rail.md).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub trains: Vec<track::TrainEntry>,
    /// Rail traffic of a campaign (`wvb run`, docs/campaign.md §Rail campaigns).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rail_traffic: Option<rail_traffic::RailTrafficConfig>,
    /// Directory for relative paths (not a key: set on load).
    #[serde(skip)]
    pub base_dir: PathBuf,
    /// Where the scenario came from, for error messages (not a key).
    #[serde(skip)]
    pub origin: String,
}

/// The single-event scenario `wvb simulate` runs when no file is given.
pub const DEFAULT_SCENARIO: &str = include_str!("../../scenarios/girder_trucks.toml");

/// The campaign the README's main command (`wvb run`) runs when no file is given.
pub const QUICKSTART_SCENARIO: &str = include_str!("../../scenarios/quickstart.toml");

/// Plausibility ranges: inputs outside them are legal but almost certainly a unit or typing
/// mistake, so they are reported as warnings naming the key and the range.
pub mod plausible {
    use crate::shared::GRAVITY;
    /// Heaviest gross weight of a road vehicle (N): 600 t, beyond the heaviest permitted transports.
    pub const GVW_N: f64 = 600e3 * GRAVITY;
    /// Heaviest axle (N): 40 t.
    pub const AXLE_N: f64 = 40e3 * GRAVITY;
    /// Fastest vehicle (m/s): 50 m/s = 180 km/h.
    pub const SPEED_MPS: f64 = 50.0;
    /// Farthest lane centreline from the deck axis (m): a 60 m wide deck.
    pub const LANE_Y_M: f64 = 30.0;
    /// Largest (1 + I) of a road bridge response.
    pub const IMPACT: f64 = 3.0;
}

/// Longest event a scenario may describe, in time steps (a single event or one campaign sample).
pub const MAX_STEPS: f64 = 2e7;

impl Scenario {
    /// Reads and validates a scenario file (UTF-8; a byte-order mark is accepted).
    pub fn load(path: &Path) -> Result<Self> {
        let text = crate::shared::text::read_text(path).context("reading a scenario")?;
        let mut s = Self::parse(&text, &path.display().to_string())?;
        s.base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Ok(s)
    }

    /// The embedded quickstart campaign; its relative paths resolve against the source tree's
    /// `scenarios/` directory.
    pub fn embedded_quickstart() -> Result<Self> {
        let mut s = Self::parse(
            QUICKSTART_SCENARIO,
            "embedded quickstart scenario (scenarios/quickstart.toml)",
        )?;
        s.base_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        Ok(s)
    }

    /// Parses scenario text; `origin` names the source in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut s: Scenario = toml::from_str(text).map_err(|e| anyhow!("{origin}: {e}"))?;
        s.origin = origin.to_string();
        s.validate().map_err(|e| anyhow!("{origin}: {e}"))?;
        Ok(s)
    }

    /// Checks values that the schema cannot (signs, ranges, references).
    pub fn validate(&self) -> Result<()> {
        let sv = &self.solver;
        if !(sv.dt > 0.0 && sv.dt.is_finite()) {
            bail!("solver.dt must be a positive time step in s, got {}", sv.dt);
        }
        if let Some(f) = sv.free_vibration {
            if !(f >= 0.0 && f.is_finite()) {
                bail!("solver.free_vibration must be a finite time ≥ 0 s, got {f}");
            }
        }
        if !(sv.approach >= 0.0 && sv.approach.is_finite()) {
            bail!(
                "solver.approach must be a finite length ≥ 0 m, got {}",
                sv.approach
            );
        }
        if !(sv.tolerance > 0.0 && sv.tolerance < 1e-2) {
            bail!(
                "solver.tolerance must be in (0, 0.01), got {}",
                sv.tolerance
            );
        }
        if sv.max_iterations == 0 {
            bail!("solver.max_iterations must be at least 1");
        }
        if let Some(d) = &self.driver {
            if sv.tyre_lateral != TyreLateral::Slip {
                bail!("[driver] steers slip-angle tyres: set [solver] tyre_lateral = \"slip\" or remove [driver]");
            }
            for (key, v) in [("lambda1", d.lambda1), ("lambda2", d.lambda2)] {
                if !(v >= 0.0 && v.is_finite()) {
                    bail!("[driver] {key} = {v} must be a finite gain ≥ 0 (lambda1 in rad/m, lambda2 in rad·s/m)");
                }
            }
            if !(d.delay_s.is_finite() && d.delay_s >= sv.dt) {
                bail!(
                    "[driver] delay_s = {} s must be finite and at least solver.dt = {} s",
                    d.delay_s,
                    sv.dt
                );
            }
        }
        if self.bridge.modes.n_modes == 0 {
            bail!("bridge.modes.n_modes must be at least 1");
        }
        if let Some(z) = self.bridge.deck_surface_height_m {
            if !z.is_finite() {
                bail!("bridge.deck_surface_height_m = {z} must be a finite height (m) of the running surface above the deck axis");
            }
        }
        if let Some(l) = &self.bridge.lanes {
            if l.is_empty() {
                bail!("bridge.lanes = [] defines no lane: list the lane centrelines Y (m), lane 1 first, or remove the key for one lane at Y = 0");
            }
            if let Some((k, y)) = l.iter().enumerate().find(|(_, y)| !y.is_finite()) {
                bail!("bridge.lanes[{k}] = {y} must be a finite lateral position (m)");
            }
        }
        let points = self.bridge.response_points();
        for (i, p) in points.iter().enumerate() {
            if !p.x.is_finite() {
                bail!(
                    "bridge.response_points: `{}` has x = {}; give its position along the deck in m",
                    p.name,
                    p.x
                );
            }
            if points[..i].iter().any(|q| q.name == p.name) {
                bail!(
                    "bridge.response_points: the name `{}` is used twice",
                    p.name
                );
            }
        }
        if let Some(r) = &self.roughness {
            r.validate().map_err(|e| anyhow!("[roughness]: {e}"))?;
        }
        if let Some(w) = &self.wind {
            w.validate()?;
        }
        if let Some(t) = &self.track {
            track::validate(t)?;
        }
        self.validate_trains()?;
        if let Some(w) = &self.vehicle_wind {
            let names: Vec<String> = (0..self.vehicles.len())
                .map(|i| self.vehicle_name(i))
                .collect();
            w.validate(&names)?;
        }
        let n_lanes = self.bridge.lane_count();
        for (i, v) in self.vehicles.iter().enumerate() {
            if !(v.speed > 0.0 && v.speed.is_finite()) {
                bail!(
                    "vehicles[{i}].speed must be positive (m/s), got {}",
                    v.speed
                );
            }
            if !(v.entry_time >= 0.0 && v.entry_time.is_finite()) {
                bail!(
                    "vehicles[{i}].entry_time must be a finite time ≥ 0 s, got {}",
                    v.entry_time
                );
            }
            match (v.lane, v.y) {
                (Some(_), Some(_)) => bail!("vehicles[{i}]: give `lane` or `y`, not both"),
                (Some(l), None) if l == 0 || l > n_lanes => {
                    bail!("vehicles[{i}].lane = {l}, but bridge.lanes defines {n_lanes} lane(s) (numbered from 1)")
                }
                (None, Some(y)) if !y.is_finite() => {
                    bail!("vehicles[{i}].y = {y} must be a finite lateral position (m)")
                }
                _ => {}
            }
            v.model
                .build(&self.vehicle_name(i))
                .map_err(|e| match e.key {
                    Some(k) => anyhow!("vehicles[{i}].model.{k} {}", e.problem),
                    None => anyhow!("vehicles[{i}].model: {}", e.problem),
                })?;
        }
        Ok(())
    }

    /// Inputs outside engineering ranges (see [`plausible`]), each naming its key and the range.
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        for (k, y) in self.bridge.lanes.iter().flatten().enumerate() {
            if y.abs() > plausible::LANE_Y_M {
                w.push(format!(
                    "bridge.lanes[{k}] = {y} m lies beyond ±{} m of the deck axis (a 60 m wide deck): is it in the right unit?",
                    plausible::LANE_Y_M
                ));
            }
        }
        if let Some(v) = self.traffic.as_ref().and_then(|t| t.speed_mps) {
            if v > plausible::SPEED_MPS {
                w.push(format!(
                    "traffic.speed_mps = {v} m/s is above {} m/s (180 km/h): is it in km/h?",
                    plausible::SPEED_MPS
                ));
            }
        }
        for (i, v) in self.vehicles.iter().enumerate() {
            if v.speed > plausible::SPEED_MPS {
                w.push(format!(
                    "vehicles[{i}].speed = {} m/s is above {} m/s (180 km/h): is it in km/h?",
                    v.speed,
                    plausible::SPEED_MPS
                ));
            }
            let weight = v.model.axle_weights.iter().sum::<f64>()
                + v.model.mass.unwrap_or(0.0) * crate::shared::GRAVITY;
            if weight > plausible::GVW_N {
                w.push(format!(
                    "vehicles[{i}].model weighs {:.0} t, above the {:.0} t of the heaviest road transports: are the axle weights in N?",
                    weight / crate::shared::GRAVITY / 1e3,
                    plausible::GVW_N / crate::shared::GRAVITY / 1e3
                ));
            }
        }
        w
    }

    /// Warnings that need the deck: lanes farther from the axis than the deck is long.
    pub fn deck_warnings(&self, basis: &ModalBasis) -> Vec<String> {
        let half = 0.5 * basis.deck.length();
        self.bridge
            .lanes
            .iter()
            .flatten()
            .enumerate()
            .filter(|(_, y)| y.abs() > half && y.abs() <= plausible::LANE_Y_M)
            .map(|(k, y)| {
                format!(
                    "bridge.lanes[{k}] = {y} m is farther from the deck axis than half the deck length ({half:.1} m): a deck wider than it is long is unusual"
                )
            })
            .collect()
    }

    pub fn vehicle_name(&self, i: usize) -> String {
        self.vehicles[i]
            .name
            .clone()
            .unwrap_or_else(|| format!("v{}", i + 1))
    }

    /// Lateral position of deck lane `lane` (1-based; validated by [`Scenario::validate`] and the
    /// campaign's lane check, 0.0 otherwise).
    pub fn lane_y(&self, lane: usize) -> f64 {
        self.bridge.lane_y(lane).unwrap_or(0.0)
    }

    /// Builds the modal basis (once per scenario) and checks that its response points lie on the
    /// deck.
    pub fn modal_basis(&self) -> Result<ModalBasis> {
        let basis = self
            .bridge
            .modal_basis(&self.base_dir)
            .with_context(|| format!("{}: building the modal basis", self.origin))?;
        let (x0, x1) = (basis.deck.x[0], basis.deck.x[basis.deck.x.len() - 1]);
        for r in &basis.responses {
            if !(r.x >= x0 && r.x <= x1) {
                bail!(
                    "{}: response point `{}` at x = {} m is off the deck [{x0}, {x1}] m",
                    self.origin,
                    r.point,
                    r.x
                );
            }
        }
        Ok(basis)
    }

    /// Refuses responses that are zero for every load (a deflection point on a support, a moment
    /// at a pinned end, a lateral or torsion point of a planar model): their (1 + I) would be 0/0.
    pub fn check_responses(&self, basis: &ModalBasis) -> Result<()> {
        for q in Quantity::ALL {
            let largest = basis
                .responses
                .iter()
                .filter(|r| r.quantity == q)
                .flat_map(|r| r.values.iter().map(|v| v.abs()))
                .fold(0.0, f64::max);
            for r in basis.responses.iter().filter(|r| r.quantity == q) {
                let own = r.values.iter().map(|v| v.abs()).fold(0.0, f64::max);
                // relative to the largest response of its kind: round-off of an exact zero
                if !(own > 1e-9 * largest) {
                    let fix = match q {
                        Quantity::Lateral | Quantity::Torsion => format!(
                            "is zero in every mode (a planar model, or a point on a support), so it reads 0 under any load; drop `{}` from the point's `quantity`",
                            q.as_str()
                        ),
                        _ => "is zero under any load (the point is on a support), so its (1 + I) is undefined; move the point into the span (a point just beside a support gives its hogging moment)".into(),
                    };
                    bail!(
                        "{}: response point `{}` at x = {} m: its {} {fix}",
                        self.origin,
                        r.point,
                        r.x,
                        q.as_str()
                    );
                }
            }
        }
        Ok(())
    }

    /// Builds the single event of `[[vehicles]]`: one model per entry.
    pub fn event(&self) -> Result<Event> {
        let mut ev = Event::default();
        for (i, v) in self.vehicles.iter().enumerate() {
            ev.models.push(
                v.model
                    .build(&self.vehicle_name(i))
                    .with_context(|| format!("{}: vehicles[{i}].model", self.origin))?,
            );
            let y = match (v.lane, v.y) {
                (_, Some(y)) => y,
                (Some(l), None) => self.lane_y(l),
                (None, None) => self.lane_y(1),
            };
            ev.placements.push(Placement {
                model: i,
                lane_y: y,
                direction: v.direction,
                speed: v.speed,
                entry_time: v.entry_time,
            });
        }
        Ok(ev)
    }

    /// Refuses an event longer than [`MAX_STEPS`] time steps: the last vehicle's exit plus the
    /// free vibration, at `opts.dt`.
    pub fn check_duration(
        &self,
        basis: &ModalBasis,
        event: &Event,
        opts: &SolverOptions,
    ) -> Result<()> {
        let length = basis.deck.length() + opts.approach;
        let mut end: f64 = 0.0;
        for p in &event.placements {
            let wheelbase = event.models[p.model].wheelbase();
            end = end.max(p.entry_time + (length + wheelbase) / p.speed);
        }
        let steps = (end + opts.free_vibration) / opts.dt;
        if !(steps <= MAX_STEPS) {
            bail!(
                "{}: the event lasts {:.4e} s, {steps:.3e} time steps of {} s (limit {MAX_STEPS:e}): check vehicles[].entry_time and speed, or solver.dt",
                self.origin,
                end + opts.free_vibration,
                opts.dt
            );
        }
        Ok(())
    }

    /// The roughness generator over the deck and its approach, on two wheel paths per lane
    /// (±half the default track width about each lane centreline); None for a smooth road.
    pub fn roughness_plan(&self, basis: &ModalBasis) -> Result<Option<RoughnessPlan>> {
        let Some(cfg) = &self.roughness else {
            return Ok(None);
        };
        let paths = wheel_paths(&self.bridge.lane_ys(), DEFAULT_TRACK_WIDTH_M);
        let plan = RoughnessPlan::new(
            cfg,
            basis.deck.x[0],
            basis.deck.length() + cfg.approach_m,
            &paths,
        )
        .with_context(|| format!("{}: [roughness]", self.origin))?;
        Ok(Some(plan))
    }

    /// Solver options, checking the time step against the modes that must be resolved. With
    /// roughness and no explicit `solver.approach`, vehicles start `roughness.approach_m` before
    /// the deck so that they enter in dynamic steady state.
    pub fn solver_options(
        &self,
        basis: &ModalBasis,
        models: &[VehicleModel],
    ) -> Result<SolverOptions> {
        let sv = &self.solver;
        check_time_step(sv.dt, sv.resolve_hz, basis, models)
            .with_context(|| format!("{}: [solver]", self.origin))?;
        let t1 = 2.0 * std::f64::consts::PI / basis.omega[0];
        Ok(SolverOptions {
            dt: sv.dt,
            free_vibration: sv.free_vibration.unwrap_or(t1),
            approach: if sv.approach == 0.0 {
                self.roughness.as_ref().map_or(0.0, |r| r.approach_m)
            } else {
                sv.approach
            },
            tolerance: sv.tolerance,
            max_iterations: sv.max_iterations,
            coupling: sv.coupling,
            contact: sv.contact,
            vehicle_outputs: self.vehicle_outputs(),
            deck_surface_height: self.bridge.deck_surface_height_m.unwrap_or(0.0),
            tyre_lateral: sv.tyre_lateral,
            driver: self.driver.map(|d| d.driver()),
            allow_unstable_driver: self.driver.is_some_and(|d| d.allow_unstable),
            ..Default::default()
        })
    }
}

/// The mode that limits the time step.
enum Limiting {
    Vehicle { name: String, f: f64 },
    Bridge { mode: usize, f: f64, limit_hz: f64 },
}

/// Newmark average acceleration is unconditionally stable; its period error is about (ωΔt)²/12.
/// Δt must satisfy ω·Δt ≤ 1 (error ≤ 8 %) for every vehicle mode and every bridge mode up to
/// `resolve_hz` (default max(30 Hz, 1.5 × the highest vehicle frequency)); higher bridge modes
/// respond quasi-statically to vehicle loads, which the scheme reproduces for any Δt. A time step
/// that is too large is refused naming the limiting mode and the largest admissible Δt.
pub fn check_time_step(
    dt: f64,
    resolve_hz: Option<f64>,
    basis: &ModalBasis,
    models: &[VehicleModel],
) -> Result<()> {
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut fv_max: f64 = 0.0;
    let mut limit: Option<(f64, Limiting)> = None;
    let mut consider = |f: f64, what: Limiting| {
        if limit.as_ref().is_none_or(|(g, _)| f > *g) {
            limit = Some((f, what));
        }
    };
    for m in models {
        for f in m.natural_frequencies() {
            fv_max = fv_max.max(f);
            consider(
                f,
                Limiting::Vehicle {
                    name: m.name.clone(),
                    f,
                },
            );
        }
    }
    let limit_hz = resolve_hz.unwrap_or((1.5 * fv_max).max(30.0));
    for (n, w) in basis.omega.iter().enumerate() {
        let f = w / two_pi;
        if f <= limit_hz {
            consider(
                f,
                Limiting::Bridge {
                    mode: n + 1,
                    f,
                    limit_hz,
                },
            );
        }
    }
    let Some((f, what)) = limit else {
        return Ok(());
    };
    let dt_max = 1.0 / (two_pi * f);
    if dt > dt_max {
        let (mode, fix) = match what {
            Limiting::Vehicle { name, f } => (
                format!("a mode of the vehicle {name} at {f:.2} Hz"),
                "lower solver.dt".to_string(),
            ),
            Limiting::Bridge { mode, f, limit_hz } => (
                format!("bridge mode {mode} at {f:.2} Hz (kept, and below the {limit_hz:.1} Hz that must be resolved)"),
                "lower solver.dt, or keep fewer bridge modes (bridge.modes.n_modes / f_max_hz), or lower solver.resolve_hz".to_string(),
            ),
        };
        bail!(
            "solver.dt = {dt} s is too large: the limiting mode is {mode}, which needs ω·dt ≤ 1, so the largest admissible time step is {dt_max:.3e} s; {fix}"
        );
    }
    Ok(())
}

//! Scenario files (TOML): schema, loading with file/key context, validation, and construction of
//! the modal basis, vehicles and solver options. Unknown keys are rejected. SI units throughout
//! (see the crate documentation for axes and signs).

pub mod wind;

use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};
use serde::{Deserialize, Serialize};

use crate::bridge::{BridgeConfig, ModalBasis};
use crate::campaign::CampaignConfig;
use crate::field::roughness::{wheel_paths, RoughnessConfig, RoughnessPlan};
use crate::solver::{Coupling, Direction, Event, Placement, SolverOptions};
use crate::traffic::WindowConfig;
use crate::vehicle::library::VehicleSpec;
use crate::vehicle::VehicleModel;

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

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read scenario {}", path.display()))?;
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
            if !(f >= 0.0) {
                bail!("solver.free_vibration must be ≥ 0 s, got {f}");
            }
        }
        if sv.approach < 0.0 {
            bail!("solver.approach must be ≥ 0 m, got {}", sv.approach);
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
        if self.bridge.modes.n_modes == 0 {
            bail!("bridge.modes.n_modes must be at least 1");
        }
        let points = self.bridge.response_points();
        for (i, p) in points.iter().enumerate() {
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
        for (i, v) in self.vehicles.iter().enumerate() {
            if !(v.speed > 0.0 && v.speed.is_finite()) {
                bail!(
                    "vehicles[{i}].speed must be positive (m/s), got {}",
                    v.speed
                );
            }
            match (v.lane, v.y) {
                (Some(_), Some(_)) => bail!("vehicles[{i}]: give `lane` or `y`, not both"),
                (Some(l), None) if l == 0 || l > self.bridge.lanes.len().max(1) => {
                    bail!("vehicles[{i}].lane = {l}, but bridge.lanes defines {} lane(s) (numbered from 1)", self.bridge.lanes.len().max(1))
                }
                _ => {}
            }
            v.model
                .build(&self.vehicle_name(i))
                .map_err(|e| anyhow!("vehicles[{i}].model: {e}"))?;
        }
        Ok(())
    }

    pub fn vehicle_name(&self, i: usize) -> String {
        self.vehicles[i]
            .name
            .clone()
            .unwrap_or_else(|| format!("v{}", i + 1))
    }

    /// Lateral position of a lane (m).
    pub fn lane_y(&self, lane: usize) -> f64 {
        self.bridge.lanes.get(lane - 1).copied().unwrap_or(0.0)
    }

    /// Builds the modal basis (once per scenario).
    pub fn modal_basis(&self) -> Result<ModalBasis> {
        self.bridge
            .modal_basis(&self.base_dir)
            .with_context(|| format!("{}: building the modal basis", self.origin))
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

    /// The roughness generator over the deck and its approach, on two wheel paths per lane
    /// (±0.9 m about each lane centreline, the 1.8 m track of the trucks); None for a smooth road.
    pub fn roughness_plan(&self, basis: &ModalBasis) -> Result<Option<RoughnessPlan>> {
        let Some(cfg) = &self.roughness else {
            return Ok(None);
        };
        let lanes = if self.bridge.lanes.is_empty() {
            vec![0.0]
        } else {
            self.bridge.lanes.clone()
        };
        let paths = wheel_paths(&lanes, 1.8);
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
            record_histories: false,
            peak_window: None,
        })
    }
}

/// Newmark average acceleration is unconditionally stable; its period error is about (ωΔt)²/12.
/// Δt must satisfy ω·Δt ≤ 1 (error ≤ 8 %) for every vehicle mode and every bridge mode up to
/// `resolve_hz` (default max(30 Hz, 1.5 × the highest vehicle frequency)); higher bridge modes
/// respond quasi-statically to vehicle loads, which the scheme reproduces for any Δt.
pub fn check_time_step(
    dt: f64,
    resolve_hz: Option<f64>,
    basis: &ModalBasis,
    models: &[VehicleModel],
) -> Result<()> {
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut fv_max: f64 = 0.0;
    for m in models {
        for f in m.natural_frequencies() {
            fv_max = fv_max.max(f);
            if two_pi * f * dt > 1.0 {
                bail!(
                    "solver.dt = {dt} s is too large for vehicle `{}` (a mode at {f:.2} Hz needs dt ≤ {:.2e} s, ω·dt ≤ 1)",
                    m.name,
                    1.0 / (two_pi * f)
                );
            }
        }
    }
    let limit = resolve_hz.unwrap_or((1.5 * fv_max).max(30.0));
    for (n, w) in basis.omega.iter().enumerate() {
        let f = w / two_pi;
        if f <= limit && w * dt > 1.0 {
            bail!(
                "solver.dt = {dt} s is too large for bridge mode {} ({f:.2} Hz, kept and below {limit:.1} Hz): use dt ≤ {:.2e} s, or fewer modes (bridge.modes.n_modes / f_max_hz)",
                n + 1,
                1.0 / w
            );
        }
    }
    Ok(())
}

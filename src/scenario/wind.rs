//! The `[wind]` table of a scenario: the wind field keys of `field::wind::WindConfig` plus
//! `direction` and `spin_up_s`, and `[wind.deck]` with the deck aerodynamics (docs/wind.md);
//! and the glue from the `aero` module's plain data to the solver.
//!
//! Unknown keys are rejected; every message names the key and the fix. Relative file paths
//! (`coefficients.file`, `flutter_derivatives.file`, `admittance.table`) resolve against the
//! scenario's directory. The deck line is at the `[wind]` reference height (`reference_height_m`
//! is the deck height), so the deck's mean speed U is `mean_speed_mps`.

use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use anyhow::{bail, Context, Result};
use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::aero::buffeting::PointForces;
use crate::aero::derivatives::{Abscissa, DerivativeTable, Normalisation, Source};
use crate::aero::{
    grid, Admittance, AeroMatrices, CoefficientTable, DeckAero, DeckSpec, DragReference,
    FlutterDerivatives, LoadGrid, Model, RfaSpec, Section, StaticSolve,
};
use crate::bridge::ModalBasis;
use crate::field::{RoadProfile, WindConfig};
use crate::linalg::DMat;
use crate::shared::error::KeyError;
use crate::shared::pool::Pool;
use crate::solver::diagonal::DiagonalBridge;
use crate::solver::kinematics::{Instance, Kinematics};
use crate::solver::{
    simulate_in, Baselines, Coupling, Event, ExternalLoads, ModalExtras, ModalLag, Scratch,
    SimResult, SolverOptions, State, Status,
};

use super::vehicle_wind::PlacedWind;
use super::Scenario;
use crate::vehicle::wind::{RelativeWind, INTERFERENCE_SEGMENTS};

/// The `[wind]` table.
#[derive(Debug, Clone, PartialEq)]
pub struct WindSection {
    /// The field keys (docs/fields.md).
    pub field: WindConfig,
    /// The wind blows towards +Y (`"+y"`, default) or −Y (`"-y"`), perpendicular to the deck.
    pub direction: WindDirection,
    /// Wind-only lead-in before t = 0 of an event (s), the same in every run of a sample;
    /// default 120.
    pub spin_up_s: f64,
    /// `[wind.deck]`: deck aerodynamics; without it the wind loads nothing on the deck.
    pub deck: Option<DeckConfig>,
}

/// Where the wind blows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum WindDirection {
    #[default]
    #[serde(rename = "+y")]
    PlusY,
    #[serde(rename = "-y")]
    MinusY,
}

impl WindDirection {
    /// s_w = ±1.
    pub fn sign(self) -> f64 {
        match self {
            WindDirection::PlusY => 1.0,
            WindDirection::MinusY => -1.0,
        }
    }
}

/// Default spin-up (s).
pub const DEFAULT_SPIN_UP_S: f64 = 120.0;

const SECTION_KEYS: [&str; 3] = ["direction", "spin_up_s", "deck"];

impl<'de> Deserialize<'de> for WindSection {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let mut t = toml::Table::deserialize(d)?;
        let direction = match t.remove("direction") {
            None => WindDirection::default(),
            Some(v) => WindDirection::deserialize(v).map_err(|_| {
                D::Error::custom(
                    "`direction` must be \"+y\" or \"-y\" (the wind blows towards +Y or −Y)",
                )
            })?,
        };
        let spin_up_s = match t.remove("spin_up_s") {
            None => DEFAULT_SPIN_UP_S,
            Some(v) => number(&v).ok_or_else(|| {
                D::Error::custom("`spin_up_s` must be a number of seconds (e.g. 120.0)")
            })?,
        };
        let deck = match t.remove("deck") {
            None => None,
            Some(v) => Some(
                DeckConfig::deserialize(v)
                    .map_err(|e| D::Error::custom(format!("[wind.deck]: {e}")))?,
            ),
        };
        let field = WindConfig::deserialize(toml::Value::Table(t)).map_err(|e| {
            D::Error::custom(format!(
                "{e} (besides the field keys of docs/fields.md, [wind] takes {SECTION_KEYS:?})"
            ))
        })?;
        Ok(Self {
            field,
            direction,
            spin_up_s,
            deck,
        })
    }
}

impl Serialize for WindSection {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::Error as _;
        let mut t = match toml::Value::try_from(&self.field).map_err(S::Error::custom)? {
            toml::Value::Table(t) => t,
            _ => return Err(S::Error::custom("the wind field keys are not a table")),
        };
        t.insert(
            "direction".into(),
            toml::Value::try_from(self.direction).map_err(S::Error::custom)?,
        );
        t.insert("spin_up_s".into(), toml::Value::Float(self.spin_up_s));
        if let Some(d) = &self.deck {
            t.insert(
                "deck".into(),
                toml::Value::try_from(d).map_err(S::Error::custom)?,
            );
        }
        t.serialize(s)
    }
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// `[wind.deck]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeckConfig {
    /// none | static | buffeting | lqs | qs | mqs | mbm | lu (default lu).
    #[serde(default)]
    pub model: Model,
    /// Deck width B (m).
    pub width_m: f64,
    /// Deck depth D (m), for `drag_reference = "D"`.
    pub depth_m: Option<f64>,
    /// ρ (kg/m³); default 1.225.
    #[serde(default = "default_density")]
    pub air_density: f64,
    /// "B" (default) or "D".
    #[serde(default)]
    pub drag_reference: DragReference,
    /// Load/wind grid spacing along the deck (m), or "auto" (default): C·f_s·Δx/U ≤ 0.25.
    #[serde(default)]
    pub load_spacing_m: Spacing,
    /// f_s of the "auto" spacing rule (Hz); default 0.5.
    #[serde(default = "default_spacing_f")]
    pub spacing_f_hz: f64,
    /// none (default) | sears | liepmann | { table = "chi.csv" }.
    #[serde(default)]
    pub admittance: AdmittanceConfig,
    /// Include −C_L w/U in the buffeting drag; default true (false reproduces seed 000).
    #[serde(default = "yes")]
    pub drag_lift_term: bool,
    /// Static coefficients: { alpha_deg, cd, cl, cm }, { file = "coef.csv" } or "flat-plate".
    pub coefficients: CoefficientsConfig,
    /// α₀ (degrees); default 0.
    #[serde(default)]
    pub mean_angle_deg: f64,
    /// "linear" (default) or "nonlinear".
    #[serde(default, rename = "static")]
    pub static_solve: StaticSolve,
    /// "flat-plate" (default) or { file, normalisation, abscissa }.
    #[serde(default)]
    pub flutter_derivatives: DerivativesConfig,
    /// Roger RFA: { lags, fit_k, added_mass, points }.
    #[serde(default)]
    pub rfa: RfaSpec,
    /// "implicit" (default) or "explicit" (seed 004's previous-step forces, for comparison).
    #[serde(default)]
    pub coupling: AeroCoupling,
    /// Run even if the pre-run stability check finds the configuration unstable.
    #[serde(default)]
    pub allow_unstable: bool,
}

fn default_density() -> f64 {
    1.225
}
fn default_spacing_f() -> f64 {
    0.5
}
fn yes() -> bool {
    true
}

/// How the self-excited forces enter the time integration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AeroCoupling {
    /// In the Newmark effective matrix (exact RFA stability boundary). Default.
    #[default]
    Implicit,
    /// From the previous step's state, as a load (seed 004 §2.3; shifts U_F).
    Explicit,
}

/// `load_spacing_m`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Spacing {
    #[default]
    Auto,
    Metres(f64),
}

impl<'de> Deserialize<'de> for Spacing {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = toml::Value::deserialize(d)?;
        match (&v, number(&v)) {
            (toml::Value::String(s), _) if s == "auto" => Ok(Spacing::Auto),
            (_, Some(x)) if x > 0.0 && x.is_finite() => Ok(Spacing::Metres(x)),
            _ => Err(D::Error::custom(format!(
                "`load_spacing_m` = {v} must be \"auto\" or a positive spacing in m"
            ))),
        }
    }
}

impl Serialize for Spacing {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Spacing::Auto => s.serialize_str("auto"),
            Spacing::Metres(x) => s.serialize_f64(*x),
        }
    }
}

/// `admittance`.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum AdmittanceConfig {
    #[default]
    None,
    Sears,
    Liepmann,
    Table(PathBuf),
}

impl<'de> Deserialize<'de> for AdmittanceConfig {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = toml::Value::deserialize(d)?;
        let bad = || {
            D::Error::custom(format!(
                "`admittance` = {v} must be \"none\", \"sears\", \"liepmann\" or \
                 {{ table = \"chi.csv\" }}"
            ))
        };
        match &v {
            toml::Value::String(s) => match s.as_str() {
                "none" => Ok(Self::None),
                "sears" => Ok(Self::Sears),
                "liepmann" => Ok(Self::Liepmann),
                _ => Err(bad()),
            },
            toml::Value::Table(t) if t.len() == 1 => match t.get("table") {
                Some(toml::Value::String(p)) => Ok(Self::Table(PathBuf::from(p))),
                _ => Err(bad()),
            },
            _ => Err(bad()),
        }
    }
}

impl Serialize for AdmittanceConfig {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::None => s.serialize_str("none"),
            Self::Sears => s.serialize_str("sears"),
            Self::Liepmann => s.serialize_str("liepmann"),
            Self::Table(p) => {
                let mut t = toml::Table::new();
                t.insert("table".into(), toml::Value::String(p.display().to_string()));
                t.serialize(s)
            }
        }
    }
}

/// `coefficients`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum CoefficientsConfig {
    Inline(InlineCoefficients),
    File(FileRef),
    Named(NamedCoefficients),
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InlineCoefficients {
    pub alpha_deg: Vec<f64>,
    pub cd: Vec<f64>,
    pub cl: Vec<f64>,
    pub cm: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileRef {
    pub file: PathBuf,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum NamedCoefficients {
    /// C_D = 0, C_L = 2πα, C_M = (π/2)α.
    #[serde(rename = "flat-plate")]
    FlatPlate,
}

/// `flutter_derivatives`.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum DerivativesConfig {
    #[default]
    FlatPlate,
    Table {
        file: PathBuf,
        normalisation: Normalisation,
        abscissa: Abscissa,
    },
}

impl<'de> Deserialize<'de> for DerivativesConfig {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = toml::Value::deserialize(d)?;
        match &v {
            toml::Value::String(s) if s == "flat-plate" => Ok(Self::FlatPlate),
            toml::Value::Table(t) => {
                if let Some(k) = t
                    .keys()
                    .find(|k| !["file", "normalisation", "abscissa"].contains(&k.as_str()))
                {
                    return Err(D::Error::custom(format!(
                        "`flutter_derivatives`: unknown key `{k}` (expected file, normalisation, abscissa)"
                    )));
                }
                let file = match t.get("file") {
                    Some(toml::Value::String(p)) => PathBuf::from(p),
                    _ => {
                        return Err(D::Error::custom(
                            "`flutter_derivatives` needs `file = \"fd.csv\"`",
                        ))
                    }
                };
                let normalisation = match t.get("normalisation") {
                    Some(v) => Normalisation::deserialize(v.clone()).map_err(|_| {
                        D::Error::custom(
                            "`flutter_derivatives.normalisation` must be \"B\" (½ρU²B) or \"2B\" (½ρU²(2B))",
                        )
                    })?,
                    None => {
                        return Err(D::Error::custom(
                            "`flutter_derivatives` needs an explicit `normalisation = \"B\"` or \
                             \"2B\" (tables use both; values differ by a factor 2)",
                        ))
                    }
                };
                let abscissa = match t.get("abscissa") {
                    Some(v) => Abscissa::deserialize(v.clone()).map_err(|_| {
                        D::Error::custom(
                            "`flutter_derivatives.abscissa` must be \"K\" (Bω/U) or \"U/(nB)\"",
                        )
                    })?,
                    None => return Err(D::Error::custom(
                        "`flutter_derivatives` needs an explicit `abscissa = \"K\"` or \"U/(nB)\"",
                    )),
                };
                Ok(Self::Table {
                    file,
                    normalisation,
                    abscissa,
                })
            }
            _ => Err(D::Error::custom(format!(
                "`flutter_derivatives` = {v} must be \"flat-plate\" or {{ file = \"fd.csv\", \
                 normalisation = \"B\" | \"2B\", abscissa = \"K\" | \"U/(nB)\" }}"
            ))),
        }
    }
}

impl Serialize for DerivativesConfig {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::Error as _;
        match self {
            Self::FlatPlate => s.serialize_str("flat-plate"),
            Self::Table {
                file,
                normalisation,
                abscissa,
            } => {
                let mut t = toml::Table::new();
                t.insert(
                    "file".into(),
                    toml::Value::String(file.display().to_string()),
                );
                t.insert(
                    "normalisation".into(),
                    toml::Value::try_from(normalisation).map_err(S::Error::custom)?,
                );
                t.insert(
                    "abscissa".into(),
                    toml::Value::try_from(abscissa).map_err(S::Error::custom)?,
                );
                t.serialize(s)
            }
        }
    }
}

fn positive(key: &'static str, v: f64, what: &str) -> Result<(), KeyError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(KeyError::new(
            key,
            format!("[wind.deck] `{key}` = {v} must be positive ({what})"),
        ))
    }
}

impl WindSection {
    /// Checks the keys (file contents are checked when the deck is built); the error names the
    /// key and the fix.
    pub fn validate(&self) -> Result<(), KeyError> {
        self.field
            .validate()
            .map_err(|e| KeyError::new(e.key, format!("[wind]: {e}")))?;
        if !(self.spin_up_s.is_finite() && self.spin_up_s >= 0.0) {
            return Err(KeyError::new(
                "spin_up_s",
                format!("[wind] `spin_up_s` = {} must be ≥ 0 s", self.spin_up_s),
            ));
        }
        let Some(d) = &self.deck else { return Ok(()) };
        positive("width_m", d.width_m, "deck width B, m")?;
        positive("air_density", d.air_density, "kg/m³, e.g. 1.225")?;
        positive("spacing_f_hz", d.spacing_f_hz, "Hz, e.g. 0.5")?;
        if let Some(h) = d.depth_m {
            positive("depth_m", h, "deck depth D, m")?;
        }
        if d.drag_reference == DragReference::D && d.depth_m.is_none() {
            return Err(KeyError::new(
                "depth_m",
                "[wind.deck] drag_reference = \"D\" needs `depth_m` (the deck depth, m)",
            ));
        }
        if !(d.mean_angle_deg.is_finite() && d.mean_angle_deg.abs() < 45.0) {
            return Err(KeyError::new(
                "mean_angle_deg",
                format!(
                    "[wind.deck] `mean_angle_deg` = {} must be a small angle in degrees",
                    d.mean_angle_deg
                ),
            ));
        }
        d.rfa
            .validate()
            .map_err(|e| KeyError::new("rfa", format!("[wind.deck] {e}")))?;
        if d.model.is_quasi_steady() && d.admittance != AdmittanceConfig::None {
            return Err(KeyError::new(
                "admittance",
                format!(
                    "[wind.deck] `admittance` is not part of model \"{}\" (quasi-steady, χ = 1): \
                     remove it, or use model = \"lu\"",
                    d.model.as_str()
                ),
            ));
        }
        if d.coupling == AeroCoupling::Explicit
            && !d.model.uses_rfa()
            && !matches!(d.model, Model::Mqs | Model::Lqs)
        {
            return Err(KeyError::new(
                "coupling",
                format!(
                    "[wind.deck] coupling = \"explicit\" applies to self-excited forces: model \
                     \"{}\" has none to couple (use it with lu, mbm, mqs or lqs)",
                    d.model.as_str()
                ),
            ));
        }
        Ok(())
    }

    /// s_w = ±1.
    pub fn sign(&self) -> f64 {
        self.direction.sign()
    }

    /// The mean speed at the deck (m/s).
    pub fn deck_speed(&self) -> f64 {
        self.field.mean_at(self.field.reference_height_m)
    }

    /// The plain-data deck description (reads the table files relative to `base`).
    pub fn deck_spec(&self, base: &Path) -> Result<Option<DeckSpec>> {
        let Some(d) = &self.deck else { return Ok(None) };
        let path = |p: &Path| base.join(p);
        let coefficients = match &d.coefficients {
            CoefficientsConfig::Inline(c) => CoefficientTable::new(
                &c.alpha_deg,
                &c.cd,
                &c.cl,
                &c.cm,
                "[wind.deck] coefficients",
            )?,
            CoefficientsConfig::File(f) => CoefficientTable::from_csv(&path(&f.file))
                .context("[wind.deck] coefficients.file")?,
            CoefficientsConfig::Named(NamedCoefficients::FlatPlate) => {
                CoefficientTable::flat_plate()
            }
        };
        let derivatives = match &d.flutter_derivatives {
            DerivativesConfig::FlatPlate => FlutterDerivatives::flat_plate(),
            DerivativesConfig::Table {
                file,
                normalisation,
                abscissa,
            } => FlutterDerivatives {
                source: Source::Table(
                    DerivativeTable::from_csv(&path(file), *normalisation, *abscissa)
                        .context("[wind.deck] flutter_derivatives.file")?,
                ),
                mbm: false,
            },
        };
        let admittance = match &d.admittance {
            AdmittanceConfig::None => Admittance::None,
            AdmittanceConfig::Sears => Admittance::Sears,
            AdmittanceConfig::Liepmann => Admittance::Liepmann,
            AdmittanceConfig::Table(p) => {
                Admittance::from_csv(&path(p)).context("[wind.deck] admittance.table")?
            }
        };
        Ok(Some(DeckSpec {
            model: d.model,
            section: Section {
                width: d.width_m,
                depth: d.depth_m.unwrap_or(0.0),
                air_density: d.air_density,
                drag_reference: d.drag_reference,
                mean_angle: d.mean_angle_deg.to_radians(),
                drag_lift_term: d.drag_lift_term,
                coefficients,
            },
            derivatives,
            admittance,
            rfa: d.rfa.clone(),
            static_solve: d.static_solve,
        }))
    }

    /// The load grid on the deck: `load_spacing_m`, or the "auto" coherence rule at the deck's
    /// mean speed.
    pub fn load_grid(&self, basis: &ModalBasis) -> Result<Option<LoadGrid>> {
        let Some(d) = &self.deck else { return Ok(None) };
        let dx = match d.load_spacing_m {
            Spacing::Metres(x) => x,
            Spacing::Auto => {
                let c = self.field.coherence_cu.max(self.field.coherence_cw);
                let dx = grid::auto_spacing(self.deck_speed(), c, d.spacing_f_hz);
                let n = basis.deck.length() / dx;
                if n > 20_000.0 {
                    bail!(
                        "[wind.deck] load_spacing_m = \"auto\" gives Δx = {dx:.3} m ({n:.0} points) \
                         at U = {} m/s: set `load_spacing_m` explicitly or lower `spacing_f_hz`",
                        self.deck_speed()
                    );
                }
                dx
            }
        };
        Ok(Some(LoadGrid::uniform(&basis.deck, self.sign(), dx)?))
    }
}

impl Scenario {
    /// The deck aerodynamics of the scenario on `basis` (None without `[wind.deck]`).
    pub fn deck_aero(&self, basis: &ModalBasis) -> Result<Option<DeckAero>> {
        let Some(w) = &self.wind else { return Ok(None) };
        let (Some(spec), Some(grid)) = (w.deck_spec(&self.base_dir)?, w.load_grid(basis)?) else {
            return Ok(None);
        };
        DeckAero::new(spec, basis, grid)
            .map(Some)
            .with_context(|| format!("{}: [wind.deck]", self.origin))
    }
}

/// The wind of a scenario at one mean speed, built once per (scenario, U) and shared by its
/// samples: the deck aerodynamics, the static state q̄ and its response, the stability verdict
/// and the buffeting projection.
#[derive(Debug, Clone)]
pub struct WindSetup {
    /// Mean speed at the deck (m/s).
    pub speed: f64,
    pub aero: DeckAero,
    pub state: crate::aero::WindState,
    pub stability: crate::aero::flutter::Stability,
    /// The `[wind]` field keys at this speed.
    pub field: WindConfig,
    pub spin_up_s: f64,
    /// Seed 004's explicit coupling of the self-excited forces.
    pub explicit: bool,
    /// The mean static response R̄_w = R q̄ per response shape of the basis.
    pub mean_response: Vec<f64>,
    projection: Option<crate::aero::buffeting::BuffetingProjection>,
    /// The static-plus-buffeting force per unit length at the load points (the deck–vehicle
    /// interference corrects them locally).
    point_forces: PointForces,
    /// The wind-only run as a diagonalised recurrence ([`WindSetup::wind_only_recurrence`]),
    /// built on first use; None: the wind-only run keeps the Newmark step.
    recurrence: OnceLock<Option<Arc<DiagonalBridge>>>,
    /// The samples' deck wind records, given back when a sample is dropped (megabytes each).
    fields: Pool<crate::field::WindField>,
}

/// The deck wind record of a run: the plan on the load grid and the record length it covers.
#[derive(Debug, Clone)]
pub struct DeckWindPlan {
    pub plan: crate::field::WindLinePlan,
    /// Length of the record (s): one synthesis period.
    pub duration: f64,
}

impl WindSetup {
    /// The scenario's wind at mean speed `speed` (default: `[wind] mean_speed_mps` at the deck),
    /// or None without `[wind.deck]`. Refuses an unstable configuration (flutter, divergence or
    /// an unstable quasi-steady model) with the numbers unless `allow_unstable`.
    pub fn new(sc: &Scenario, basis: &ModalBasis, speed: Option<f64>) -> Result<Option<Self>> {
        let Some(w) = &sc.wind else { return Ok(None) };
        let Some(d) = &w.deck else { return Ok(None) };
        let mut section = w.clone();
        if let Some(u) = speed {
            // U at the deck height = reference height
            section.field.mean_speed_mps = u;
        }
        let speed = section.deck_speed();
        let spec = section.deck_spec(&sc.base_dir)?.expect("[wind.deck]");
        let grid = section.load_grid(basis)?.expect("[wind.deck]");
        let aero = DeckAero::new(spec, basis, grid)
            .with_context(|| format!("{}: [wind.deck]", sc.origin))?;
        for warning in aero.rfa.iter().flat_map(|r| r.warnings()) {
            eprintln!("warning: {}: {warning}", sc.origin);
        }
        let state = aero
            .at(speed)
            .with_context(|| format!("{}: [wind.deck]", sc.origin))?;
        let stability = crate::aero::flutter::stability(&aero, &state)?;
        if let Some(p) = &stability.problem {
            if !d.allow_unstable {
                bail!(
                    "{}: {p}; set [wind.deck] allow_unstable = true to run it anyway",
                    sc.origin
                );
            }
            eprintln!("warning: {}: {p} (allow_unstable = true)", sc.origin);
        }
        let mean_response = basis
            .responses
            .iter()
            .map(|r| {
                r.values
                    .iter()
                    .zip(&state.q_static)
                    .map(|(a, b)| a * b)
                    .sum()
            })
            .collect();
        let projection = (aero.spec.model.has_buffeting() && aero.spec.model != Model::Qs)
            .then(|| crate::aero::buffeting::BuffetingProjection::new(&aero, &state));
        let point_forces = PointForces::new(&aero, &state);
        Ok(Some(Self {
            speed,
            aero,
            state,
            stability,
            field: section.field,
            spin_up_s: section.spin_up_s,
            explicit: d.coupling == AeroCoupling::Explicit,
            mean_response,
            projection,
            point_forces,
            recurrence: OnceLock::new(),
            fields: Pool::default(),
        }))
    }

    /// The deck wind plan for runs of `length_s` seconds (spin-up included): one synthesis
    /// period covering them ([`crate::aero::buffeting::periodic_record`]) on the load grid at the
    /// deck height. Build once per distinct run length and reuse it for every sample.
    pub fn plan(&self, length_s: f64) -> Result<DeckWindPlan> {
        let cfg = crate::aero::buffeting::periodic_record(&self.field, length_s);
        let plan =
            crate::field::WindLinePlan::periodic(&cfg, &self.aero.grid.x, cfg.reference_height_m)?;
        Ok(DeckWindPlan {
            plan,
            duration: cfg.duration_s,
        })
    }
}

/// One sample's deck wind: its record (the unfiltered point wind, which vehicles read) and the
/// modal loads it makes, on the run's time axis.
#[derive(Debug, Clone)]
pub struct WindSample<'a> {
    setup: &'a WindSetup,
    /// The deck wind record on the load grid; sample i at t0 + i·dt.
    pub field: crate::field::WindField,
    pub t0: f64,
    series: Option<crate::aero::buffeting::ModalSeries>,
    qs: Option<crate::aero::quasi_steady::QuasiSteadyLoads<'a>>,
    /// The constant modal load that holds the deck at q̄: (Ω² − K_a) q̄ for the linear models
    /// (the self-excited forces act on the motion about q̄), 0 for `qs` (its forces include the
    /// mean load).
    hold: Vec<f64>,
    /// The wind on the vehicles (`[vehicle_wind]`); None: the deck carries the wind alone.
    pub vehicles: Option<VehicleWind>,
    /// Per load point, the corrected lengths e_k,c of the deck–vehicle interference summed
    /// over the vehicles (m; zero between steps), allocated with the sample.
    corrected: Vec<[f64; 3]>,
    /// The points' forces F_k at the two record samples (i, i₁) around the current time, 2 per
    /// point, and that (i, i₁): refreshed when the time enters the next record interval, so a
    /// step reads no record series (they are point-major, one cache line per point).
    forces_at: Vec<[f64; 3]>,
    forces_interval: Option<(usize, usize)>,
}

/// The wind on the vehicles of a wind-on event, read from the deck's own wind record
/// (docs/vehicles.md, "Turbulent wind at the vehicle"): each vehicle with a class feels the mean
/// speed of the record's line (the deck height) plus the record's u and w at the middle of its
/// wheelbase, interpolated linearly in X between the load-grid points (the end points' wind
/// holds off the deck, on the approach) and linearly in time between the record's samples, as
/// the deck's buffeting series are. Quasi-static: the body velocities are not subtracted (the
/// solver's vehicle hook does not see the vehicle state). Yaw angle, vertical angle and the body
/// loads follow `vehicle::wind` (seed 000 eq. 1–3).
#[derive(Debug, Clone, Default)]
pub struct VehicleWind {
    /// One entry per placement of the event (None: no class, no wind).
    pub placed: Vec<Option<PlacedWind>>,
    /// Half the wheelbase per placement (m): the point behind the front axle where the wind is read.
    half_base: Vec<f64>,
    /// The placements' kinematics ([`VehicleWind::locate`]): where the vehicles are when the
    /// deck load is evaluated (the deck–vehicle interference) and where their neighbours are
    /// (the wake rule).
    instances: Vec<Instance>,
    /// `[vehicle_wind] wake_factor` (None: no wake rule).
    wake: Option<f64>,
    /// `[vehicle_wind] entry_ramp_s` (s; 0: none).
    entry_ramp: f64,
    /// Body length per placement for the wake rule (m): the class's `length_m`, else the
    /// wheelbase.
    body: Vec<f64>,
}

impl VehicleWind {
    /// The classes of `event`'s placements, as
    /// [`SteadyVehicleWind::for_event`](super::vehicle_wind::SteadyVehicleWind::for_event)
    /// builds them.
    pub fn new(event: &Event, placed: Vec<Option<PlacedWind>>) -> Result<Self> {
        if placed.len() != event.placements.len() {
            bail!(
                "vehicle wind given for {} placements, the event has {}",
                placed.len(),
                event.placements.len()
            );
        }
        let half_base = event
            .placements
            .iter()
            .map(|p| 0.5 * event.models[p.model].wheelbase())
            .collect();
        let body = event
            .placements
            .iter()
            .zip(&placed)
            .map(|(p, w)| {
                w.as_ref()
                    .and_then(|w| w.length)
                    .unwrap_or_else(|| event.models[p.model].wheelbase())
            })
            .collect();
        Ok(Self {
            placed,
            half_base,
            instances: Vec::new(),
            wake: None,
            entry_ramp: 0.0,
            body,
        })
    }

    /// With the wake rule of factor `factor` (`[vehicle_wind] wake_factor`; None: none).
    pub fn with_wake(self, factor: Option<f64>) -> Self {
        Self {
            wake: factor,
            ..self
        }
    }

    /// With the wake rule and the entry ramp of `cfg` (`wake_factor`, `entry_ramp_s`).
    pub fn with_config(self, cfg: &super::vehicle_wind::VehicleWindConfig) -> Self {
        Self {
            entry_ramp: cfg.entry_ramp_s,
            ..self.with_wake(cfg.wake_factor)
        }
    }

    /// Whether the loads need the vehicles' positions ([`VehicleWind::locate`]): a class with
    /// deck-interference factors, the wake rule or the entry ramp (which needs the times the
    /// vehicles enter).
    pub fn needs_positions(&self) -> bool {
        self.wake.is_some()
            || self.entry_ramp > 0.0
            || self
                .placed
                .iter()
                .any(|p| p.as_ref().is_some_and(|p| p.interference.is_some()))
    }

    /// Whether placement i is in the wake of another at time t: a vehicle in the simulation
    /// (approach or deck) on a lane upwind of i's (s_w·(Y_k − Y_i) < 0, the wind blowing
    /// towards s_w·Y) whose body overlaps i's along X, the bodies centred at the middle of the
    /// wheelbase: |x_c,i − x_c,k| < (L_i + L_k)/2.
    fn in_wake(&self, i: usize, t: f64, s_w: f64) -> bool {
        let Some(a) = self.instances.get(i) else {
            return false;
        };
        let xa = a.x_front(t) - a.dir * self.half_base[i];
        self.instances.iter().enumerate().any(|(k, b)| {
            k != i
                && b.active(t)
                && s_w * (b.lane_y - a.lane_y) < 0.0
                && (xa - (b.x_front(t) - b.dir * self.half_base[k])).abs()
                    < 0.5 * (self.body[i] + self.body[k])
        })
    }

    /// Takes the vehicles' positions from the kinematics of the run of `event` with `opts` (the
    /// solver's own [`Kinematics`]), so that the deck load hook knows where they are. Run by
    /// [`WindSetup::run_event`] when a vehicle interferes.
    pub fn locate(&mut self, basis: &ModalBasis, event: &Event, opts: &SolverOptions) {
        self.instances = Kinematics::new(basis, event, opts).instances;
    }

    /// The wind on a scenario's `[[vehicles]]` event (`Scenario::event`) from its
    /// `[vehicle_wind]` classes and lane factors; None without `[vehicle_wind]`.
    pub fn for_scenario(sc: &Scenario, event: &Event) -> Result<Option<Self>> {
        let Some(cfg) = &sc.vehicle_wind else {
            return Ok(None);
        };
        let placed =
            super::vehicle_wind::SteadyVehicleWind::for_scenario(sc, event, 0.0, 1.0)?.placed;
        Self::new(event, placed).map(|v| Some(v.with_config(cfg)))
    }
}

/// The along-wind and vertical fluctuations (u, w) of `field` at X = x and time t (its sample i
/// at t0 + i·dt): linear in X between the line's points (the end points hold outside) and linear
/// in time (the end samples hold outside).
pub fn point_wind(field: &crate::field::WindField, t0: f64, t: f64, x: f64) -> (f64, f64) {
    let xs = &field.x;
    let np = xs.len();
    let (j, fx) = if np < 2 || x <= xs[0] {
        (0, 0.0)
    } else if x >= xs[np - 1] {
        (np - 2, 1.0)
    } else {
        let j = xs.partition_point(|&v| v <= x).clamp(1, np - 1) - 1;
        (j, (x - xs[j]) / (xs[j + 1] - xs[j]))
    };
    let tw = RecordTime::new(field, t0, t);
    let j1 = (j + 1).min(np - 1);
    let both = |v: &[f64]| {
        let (a, b) = (tw.at(field, v, j), tw.at(field, v, j1));
        a + fx * (b - a)
    };
    (both(&field.u), both(&field.w))
}

/// The samples (i, i₁) and the weight of time t in a wind record whose sample i is at
/// t0 + i·dt: linear between them, the end samples holding outside.
#[derive(Debug, Clone, Copy)]
struct RecordTime {
    i: usize,
    i1: usize,
    f: f64,
}

impl RecordTime {
    fn new(field: &crate::field::WindField, t0: f64, t: f64) -> Self {
        let nt = field.n_t;
        let s = ((t - t0) / field.dt).clamp(0.0, (nt - 1) as f64);
        let i = (s.floor() as usize).min(nt.saturating_sub(2));
        Self {
            i,
            i1: (i + 1).min(nt - 1),
            f: s - i as f64,
        }
    }

    /// The series `v` (u or w) of point j at this time.
    #[inline]
    fn at(&self, field: &crate::field::WindField, v: &[f64], j: usize) -> f64 {
        let nt = field.n_t;
        let (a, b) = (v[j * nt + self.i], v[j * nt + self.i1]);
        a + self.f * (b - a)
    }
}

impl WindSetup {
    /// The deck wind of the sample with seed `seed` (the wind stream of `field::wind`, so it is
    /// independent of the traffic and roughness drawn from the same seed), its first sample at
    /// time `t0` (the start of the run).
    pub fn sample<'a>(&'a self, plan: &DeckWindPlan, seed: u64, t0: f64) -> Result<WindSample<'a>> {
        let mut field = self.fields.take().unwrap_or_default();
        plan.plan.generate_into(seed, &mut field);
        let model = self.aero.spec.model;
        let (series, qs) = if model == Model::Qs {
            (
                None,
                Some(crate::aero::quasi_steady::QuasiSteadyLoads::new(
                    &self.aero, &field, t0,
                )?),
            )
        } else {
            let s = match &self.projection {
                Some(p) => Some(p.modal_forces(&field, t0)?),
                None => None,
            };
            (s, None)
        };
        let hold = if model == Model::Qs {
            vec![0.0; self.aero.n_modes()]
        } else {
            let q = &self.state.q_static;
            (0..q.len())
                .map(|n| {
                    let w2 = self.aero.omega[n] * self.aero.omega[n];
                    let ka: f64 = self
                        .state
                        .self_excited
                        .k
                        .as_ref()
                        .map_or(0.0, |k| (0..q.len()).map(|m| k[(n, m)] * q[m]).sum());
                    w2 * q[n] - ka
                })
                .collect()
        };
        Ok(WindSample {
            setup: self,
            field,
            t0,
            series,
            qs,
            hold,
            vehicles: None,
            corrected: vec![[0.0; 3]; self.aero.grid.len()],
            forces_at: vec![[0.0; 3]; 2 * self.aero.grid.len()],
            forces_interval: None,
        })
    }
}

/// The record goes back to its setup's pool for the next sample.
impl Drop for WindSample<'_> {
    fn drop(&mut self) {
        self.setup.fields.put(std::mem::take(&mut self.field));
    }
}

impl WindSample<'_> {
    /// Adds the deck's modal wind loads at time t for the deck state (q, q̇) at the start of the
    /// step: the holding load, the buffeting series, or the `qs` station-wise forces.
    pub fn add_modal(&self, t: f64, q: &[f64], qd: &[f64], out: &mut [f64]) {
        for (o, h) in out.iter_mut().zip(&self.hold) {
            *o += h;
        }
        if let Some(s) = &self.series {
            s.add_at(t, out);
        }
        if let Some(l) = &self.qs {
            l.add_modal(t, q, qd, out);
        }
    }

    /// The setup this sample belongs to.
    pub fn setup(&self) -> &WindSetup {
        self.setup
    }

    /// Seed 000's deck–vehicle interference (eq. 6–10, docs/vehicles.md) at time t, added to the
    /// modal load `out`. For each vehicle with factors whose centre x_c (the middle of its
    /// wheelbase) is on the deck: its relative yaw α from the record's wind at x_c (as its own
    /// loads), the factors R_j,c(α) of the 21 segments [x_c + (j ∓ ½)L_v/3], and the corrected
    /// lengths e_k,c = Σ_j |cell_k ∩ segment_j| (R_j,c − 1) of the load points' trapezoidal cells
    /// (w_k (R_j,c − 1) for a cell wholly inside segment j), summed over the vehicles. Then, once
    /// per corrected point, ΔQ = Σ_k Σ_c e_k,c F_k,c(t) Ψ_k,c, c ∈ (L, D, M), with F_k the point's
    /// static-plus-buffeting force ([`PointForces`]). Factors of exactly 1 add nothing, so a
    /// neutral table leaves the load bit for bit.
    fn add_interference(&mut self, t: f64, out: &mut [f64]) {
        let Some(vw) = &self.vehicles else { return };
        let grid = &self.setup.aero.grid;
        let xs = &grid.x;
        let np = xs.len();
        let (x0, x1) = (xs[0], xs[np - 1]);
        let corrected = &mut self.corrected;
        let (mut first, mut last) = (np, 0);
        for (i, inst) in vw.instances.iter().enumerate() {
            let Some(Some(p)) = vw.placed.get(i) else {
                continue;
            };
            let (Some(table), Some(length)) = (&p.interference, p.length) else {
                continue;
            };
            let xc = inst.x_front(t) - inst.dir * vw.half_base[i];
            if !(xc >= x0 && xc <= x1) {
                continue;
            }
            let (u, w) = point_wind(&self.field, self.t0, t, xc);
            let rw =
                RelativeWind::crosswind(p.speed, p.dir, grid.s_w, self.field.mean + u, w, 0.0, 0.0);
            let alpha = rw.yaw();
            // R − 1 per segment in the section's force order (L, D, M)
            let mut r = [[0.0; 3]; INTERFERENCE_SEGMENTS];
            let mut any = false;
            for (j, rj) in r.iter_mut().enumerate() {
                let [d, l, m] = table.factors(j as i32 - 10, alpha);
                *rj = [l - 1.0, d - 1.0, m - 1.0];
                any |= rj.iter().any(|v| *v != 0.0);
            }
            if !any {
                continue;
            }
            let s = length / 3.0;
            let (lo, hi) = (xc - 10.5 * s, xc + 10.5 * s);
            let k0 = xs.partition_point(|&x| x < lo).saturating_sub(1);
            let k1 = xs.partition_point(|&x| x <= hi).min(np - 1);
            (first, last) = (first.min(k0), last.max(k1));
            let seg = |x: f64| ((x - xc) / s).round().clamp(-10.0, 10.0) as i32;
            for (k, e) in corrected.iter_mut().enumerate().take(k1 + 1).skip(k0) {
                let a = if k == 0 {
                    x0
                } else {
                    0.5 * (xs[k - 1] + xs[k])
                }
                .max(lo);
                let b = if k + 1 == np {
                    x1
                } else {
                    0.5 * (xs[k] + xs[k + 1])
                }
                .min(hi);
                if !(b > a) {
                    continue;
                }
                for j in seg(a)..=seg(b) {
                    let c = xc + j as f64 * s;
                    let overlap = b.min(c + 0.5 * s) - a.max(c - 0.5 * s);
                    if overlap > 0.0 {
                        for (e, r) in e.iter_mut().zip(&r[(j + 10) as usize]) {
                            *e += overlap * r;
                        }
                    }
                }
            }
        }
        if first > last {
            return;
        }
        let tw = RecordTime::new(&self.field, self.t0, t);
        let field = &self.field;
        if self.forces_interval != Some((tw.i, tw.i1)) {
            let nt = field.n_t;
            for (k, f) in self.forces_at.chunks_exact_mut(2).enumerate() {
                for (f, i) in f.iter_mut().zip([tw.i, tw.i1]) {
                    *f = self
                        .setup
                        .point_forces
                        .at(k, field.u[k * nt + i], field.w[k * nt + i]);
                }
            }
            self.forces_interval = Some((tw.i, tw.i1));
        }
        let nm = grid.n_modes;
        for (k, e) in corrected.iter_mut().enumerate().take(last + 1).skip(first) {
            if *e == [0.0; 3] {
                continue;
            }
            // F_k(t), linear in time between the record samples as the wind is
            let (fa, fb) = (self.forces_at[2 * k], self.forces_at[2 * k + 1]);
            let f: [f64; 3] = std::array::from_fn(|c| fa[c] + tw.f * (fb[c] - fa[c]));
            let g = [e[0] * f[0], e[1] * f[1], e[2] * f[2]];
            *e = [0.0; 3];
            let (ph, pp, pa) = (grid.psi(k, 0), grid.psi(k, 1), grid.psi(k, 2));
            for (((o, h), p), a) in out[..nm].iter_mut().zip(ph).zip(pp).zip(pa) {
                *o += g[0] * h + g[1] * p + g[2] * a;
            }
        }
    }
}

/// The solver's extra modal terms for self-excited terms Q_se = M_a q̈ + C_a q̇ + K_a q + Σ y_l:
/// they move to the left of the modal equations, so m = −M_a, c = −C_a, k = −K_a; the lag
/// states keep their decay and input (their force y_l stays on the right).
pub fn solver_extras(se: &AeroMatrices, explicit: bool) -> ModalExtras {
    let neg = |m: &Option<DMat>| {
        m.as_ref().map(|m| {
            let mut m = m.clone();
            m.data.iter_mut().for_each(|v| *v = -*v);
            m
        })
    };
    ModalExtras {
        m: neg(&se.m),
        c: neg(&se.c),
        k: neg(&se.k),
        lags: se
            .lags
            .iter()
            .map(|l| ModalLag {
                decay: l.decay,
                input: l.input.clone(),
            })
            .collect(),
        explicit,
    }
}

/// Statistics of the wind-only response of one response shape over the event's peak window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindStats {
    /// Time mean of R_w (m or N·m).
    pub mean: f64,
    /// Standard deviation of R_w about its mean.
    pub rms: f64,
    /// Extreme of R_w on the side of the static traffic peak (its maximum when the static peak
    /// is positive, its minimum otherwise), as the dynamic peaks are taken.
    pub peak: f64,
}

/// A coupled wind-on run's peaks against its two baselines, per response shape: `peaks_sub`
/// = ext[R_wt − R_w] (the wind-only series subtracted), `peaks_tot` = ext[R_wt − R̄_w] (the mean
/// static wind response subtracted). Road runs ([`SimResult`]) and rail runs have them.
pub trait WindPeaks {
    /// The plain peaks (their static peaks scale the wind-only statistics).
    fn peaks(&self) -> &[crate::response::Peaks];
    fn peaks_sub(&self) -> &[crate::response::Peaks];
    fn peaks_tot(&self) -> &[crate::response::Peaks];
}

impl WindPeaks for SimResult {
    fn peaks(&self) -> &[crate::response::Peaks] {
        &self.peaks
    }
    fn peaks_sub(&self) -> &[crate::response::Peaks] {
        &self.peaks_sub
    }
    fn peaks_tot(&self) -> &[crate::response::Peaks] {
        &self.peaks_tot
    }
}

/// One wind-on event: the coupled run `C` (a road [`SimResult`] by default, or a rail run), the
/// deck's wind-only run on the same grid and the wind-only statistics.
#[derive(Debug, Clone)]
pub struct WindOutcome<C = SimResult> {
    pub coupled: C,
    pub wind_only: SimResult,
    /// Per response shape of the basis.
    pub stats: Vec<WindStats>,
}

impl<C: WindPeaks> WindOutcome<C> {
    /// The outcome of `coupled` beside `wind_only`, with the wind-only statistics of each
    /// response shape against the coupled run's static peak.
    pub fn new(coupled: C, wind_only: SimResult) -> Self {
        let stats = wind_only
            .responses
            .iter()
            .zip(coupled.peaks())
            .map(|(r, p)| wind_stats(r, p.static_peak()))
            .collect();
        Self {
            coupled,
            wind_only,
            stats,
        }
    }

    /// ext[R_wt − R_w] / ext[R_st] per response shape (seed 004 §3.4).
    pub fn impact_factor_sub(&self, j: usize) -> f64 {
        self.coupled.peaks_sub()[j].impact_factor()
    }

    /// ext[R_wt − R̄_w] / ext[R_st] per response shape.
    pub fn impact_factor_tot(&self, j: usize) -> f64 {
        self.coupled.peaks_tot()[j].impact_factor()
    }
}

impl WindSetup {
    /// The solver extras of this setup: the self-excited terms of the model (implicit, or
    /// explicit as seed 004); none for `qs`, whose forces are evaluated from the deck state in
    /// the load hook.
    pub fn extras(&self) -> ModalExtras {
        if self.aero.spec.model == Model::Qs {
            return ModalExtras::default();
        }
        solver_extras(&self.state.self_excited, self.explicit)
    }

    /// The options of a wind-on run of `event`: the windless run's span [t₀, t₁] (`base`'s
    /// rules) preceded by ⌈spin_up_s/Δt⌉ steps of wind only, so the grid
    /// t₀ − n·Δt + i·Δt passes through the windless grid; the deck starts at rest in the static
    /// state q̄; peaks (and the response series) are taken over [t₀, t₁] only.
    pub fn event_options(
        &self,
        basis: &ModalBasis,
        event: &Event,
        base: &SolverOptions,
    ) -> SolverOptions {
        let kin = Kinematics::new(basis, event, base);
        self.span_options(basis, (kin.t_start, kin.t_end), base)
    }

    /// [`WindSetup::event_options`] for a windless run spanning [t₀, t₁] (a rail event's span).
    pub fn span_options(
        &self,
        basis: &ModalBasis,
        (t0, t1): (f64, f64),
        base: &SolverOptions,
    ) -> SolverOptions {
        let n_spin = self.spin_up_steps(base.dt) as f64;
        SolverOptions {
            t_start: Some(t0 - n_spin * base.dt),
            t_end: Some(t1),
            initial: Some((self.state.q_static.clone(), vec![0.0; basis.n_modes()])),
            peak_window: Some(base.peak_window.map_or((t0, t1), |(a, b)| (a.max(t0), b))),
            ..base.clone()
        }
    }

    /// The run length (s) of a wind-on run of `event`, spin-up included: what [`WindSetup::plan`]
    /// must cover.
    pub fn run_length(&self, basis: &ModalBasis, event: &Event, base: &SolverOptions) -> f64 {
        let o = self.event_options(basis, event, base);
        o.t_end.unwrap() - o.t_start.unwrap()
    }

    /// One wind-on event with the wind of seed `seed` (`plan` covering the run): the wind-only
    /// run of the bridge, then the coupled run on the same grid with the wind-only response and
    /// R̄_w as baselines. `extras` are [`WindSetup::extras`] (built once per setup). Histories
    /// are recorded when `base.record_histories`. `vehicles`: the wind on the vehicles of the
    /// coupled run (None: the deck carries the wind alone).
    ///
    /// The spin-up is run once ([`WindSetup::wind_only_run`]): the wind-only run hands its
    /// state one step before the event's start t₀ (q, q̇, q̈ and the lag states) over to the
    /// coupled run ([`SolverOptions::resume`]). No vehicle is on the deck before t₀, so with the
    /// Newmark wind-only path the coupled run that spins up itself takes the same steps with
    /// exact zeros for the contact forces: the hand-over gives the same bits; the diagonalised
    /// recurrence gives the same state to round-off (tests/aero.rs). Responses, peaks and
    /// histories of the coupled run cover the steps after the hand-over, [t₀, t₁].
    #[allow(clippy::too_many_arguments)]
    pub fn run_event(
        &self,
        scratch: &mut Scratch,
        basis: &ModalBasis,
        extras: &ModalExtras,
        plan: &DeckWindPlan,
        seed: u64,
        event: &Event,
        road: &RoadProfile,
        base: &SolverOptions,
        vehicles: Option<VehicleWind>,
    ) -> Result<WindOutcome> {
        let mut opts = self.event_options(basis, event, base);
        let (ts, te) = (opts.t_start.unwrap(), opts.t_end.unwrap());
        if te - ts > plan.duration + 1e-9 {
            bail!(
                "the deck wind record covers {:.1} s, the wind-on run lasts {:.1} s (spin-up \
                 included): build the plan for the longest run",
                plan.duration,
                te - ts
            );
        }
        let mut wind = self.sample(plan, seed, ts)?;
        let (wind_only, handed) = self.wind_only_run(scratch, basis, extras, &opts, &mut wind)?;
        if let Some(state) = handed {
            opts.resume = Some(state);
            opts.initial = None;
        }
        opts.baselines = Baselines {
            series: Some(wind_only.responses.clone()),
            offset: Some(self.mean_response.clone()),
        };
        wind.vehicles = vehicles.map(|mut v| {
            if v.needs_positions() {
                v.locate(basis, event, &opts);
            }
            v
        });
        let coupled = simulate_in(scratch, basis, extras, event, road, &opts, &mut wind)?;
        Ok(WindOutcome::new(coupled, wind_only))
    }

    /// The wind-only run of a wind-on run with options `opts` ([`WindSetup::event_options`])
    /// under `wind`, its response series recorded, and the state it hands over one step before
    /// the event's start t₀ (None for a spin-up of fewer than two steps: nothing to hand over).
    /// The diagonalised recurrence ([`WindSetup::wind_only_recurrence`]) where it applies and no
    /// histories are asked for; otherwise the Newmark step, the spin-up stopped one step before
    /// t₀ and continued from its state. A failed run is an error.
    pub fn wind_only_run(
        &self,
        scratch: &mut Scratch,
        basis: &ModalBasis,
        extras: &ModalExtras,
        opts: &SolverOptions,
        wind: &mut WindSample,
    ) -> Result<(SimResult, Option<State>)> {
        let failed = |r: SimResult| -> Result<SimResult> {
            if r.status != Status::Ok {
                bail!(
                    "the wind-only run at U = {} m/s failed: {}",
                    self.speed,
                    r.status.label()
                );
            }
            Ok(r)
        };
        let handover = self.spin_up_steps(opts.dt);
        let handover = (handover >= 2).then(|| handover - 1);
        let mut opts = SolverOptions {
            record_responses: true,
            ..opts.clone()
        };
        let recurrence = (!opts.record_histories && opts.coupling == Coupling::Partitioned)
            .then(|| self.wind_only_recurrence(basis, extras, opts.dt))
            .flatten();
        if let Some(d) = recurrence {
            let (r, handed) = d.run(basis, &opts, &wind.hold, wind.series.as_ref(), handover)?;
            return Ok((failed(r)?, handed));
        }
        let mut bridge_only = |scratch: &mut Scratch, opts: &SolverOptions| {
            simulate_in(
                scratch,
                basis,
                extras,
                &Event::default(),
                &RoadProfile::smooth(),
                opts,
                wind,
            )
        };
        let mut handed = None;
        if let Some(k) = handover {
            let spin = SolverOptions {
                stop_after_step: Some(k),
                record_histories: false,
                record_responses: false,
                ..opts.clone()
            };
            failed(bridge_only(scratch, &spin)?)?;
            let state = scratch.state().clone();
            opts.resume = Some(state.clone());
            opts.initial = None;
            handed = Some(state);
        }
        Ok((failed(bridge_only(scratch, &opts)?)?, handed))
    }

    /// The diagonalised wind-only recurrence of this setup at time step `dt`
    /// ([`DiagonalBridge`]) for `extras` = [`WindSetup::extras`], built once and cached (a
    /// campaign builds it with its setups, so that no sample pays for it); None where the
    /// wind-only run keeps the Newmark step: the `qs` model (its loads depend on the deck
    /// state), explicit coupling, or a decomposition refused by its condition number (a note
    /// says so).
    pub fn wind_only_recurrence(
        &self,
        basis: &ModalBasis,
        extras: &ModalExtras,
        dt: f64,
    ) -> Option<Arc<DiagonalBridge>> {
        if self.aero.spec.model == Model::Qs || extras.explicit {
            return None;
        }
        let build = || match DiagonalBridge::new(basis, extras, dt) {
            Ok(d) => Some(Arc::new(d)),
            Err(e) => {
                eprintln!(
                    "note: the wind-only run at U = {} m/s keeps the Newmark step: {e:#}",
                    self.speed
                );
                None
            }
        };
        match self.recurrence.get_or_init(build) {
            Some(d) if d.dt == dt => Some(d.clone()),
            Some(_) => build(),
            None => None,
        }
    }

    /// The recurrence built so far by [`WindSetup::wind_only_recurrence`] (None: not built, or
    /// refused).
    pub fn built_recurrence(&self) -> Option<Arc<DiagonalBridge>> {
        self.recurrence.get().cloned().flatten()
    }

    /// This setup with the wind-only run on the Newmark step (spin-up and continuation, as
    /// before the recurrence): the reference the recurrence is checked against (tests/aero.rs).
    pub fn newmark_wind_only(mut self) -> Self {
        self.recurrence = OnceLock::from(None);
        self
    }

    /// This setup with the baseline build of the wind-only recurrence at time step `dt` (no
    /// AVX2; None where [`WindSetup::wind_only_recurrence`] refuses it): the check that both
    /// builds give the same bits (tests/aero.rs).
    pub fn baseline_recurrence(
        mut self,
        basis: &ModalBasis,
        extras: &ModalExtras,
        dt: f64,
    ) -> Self {
        let d = self
            .wind_only_recurrence(basis, extras, dt)
            .and_then(|_| DiagonalBridge::new(basis, extras, dt).ok())
            .map(|d| Arc::new(d.baseline()));
        self.recurrence = OnceLock::from(d);
        self
    }

    /// Steps of wind only before an event's start: ⌈spin_up_s/Δt⌉.
    pub fn spin_up_steps(&self, dt: f64) -> usize {
        (self.spin_up_s / dt - 1e-9).ceil().max(0.0) as usize
    }
}

/// Mean, standard deviation and the extreme on the side of `static_peak` of a response series.
pub fn wind_stats(r: &[f64], static_peak: f64) -> WindStats {
    let n = r.len().max(1) as f64;
    let mean = r.iter().sum::<f64>() / n;
    let var = r.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
    let peak = if static_peak >= 0.0 {
        r.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    } else {
        r.iter().copied().fold(f64::INFINITY, f64::min)
    };
    WindStats {
        mean,
        rms: var.sqrt(),
        peak,
    }
}

impl ExternalLoads for WindSample<'_> {
    fn modal(&mut self, t: f64, q: &[f64], qd: &[f64], q_force: &mut [f64]) {
        self.add_modal(t, q, qd, q_force);
        if self
            .vehicles
            .as_ref()
            .is_some_and(|v| !v.instances.is_empty())
        {
            self.add_interference(t, q_force);
        }
    }

    /// The quasi-steady loads of [`VehicleWind`] on a vehicle with a class (none without).
    fn vehicle(&mut self, t: f64, instance: usize, x_front: f64, force: &mut [f64]) {
        let Some(vw) = &self.vehicles else { return };
        let Some(Some(p)) = vw.placed.get(instance) else {
            return;
        };
        let x = x_front - p.dir * vw.half_base[instance];
        let (u, w) = point_wind(&self.field, self.t0, t, x);
        let s_w = self.setup.aero.grid.s_w;
        let rw = RelativeWind::crosswind(p.speed, p.dir, s_w, self.field.mean + u, w, 0.0, 0.0);
        let mut loads = p.aero.loads(&rw);
        if let Some(f) = vw.wake {
            if vw.in_wake(instance, t, s_w) {
                loads = loads.scaled(f);
            }
        }
        if vw.entry_ramp > 0.0 {
            if let Some(inst) = vw.instances.get(instance) {
                loads = loads.scaled(super::vehicle_wind::raised_cosine(
                    (t - inst.t_on) / vw.entry_ramp,
                ));
            }
        }
        p.dofs.add(&loads, force);
    }

    /// The mean wind comes from −s_w·Y: −dir·s_w in the vehicle's y (vehicles with a class).
    fn windward(&self, instance: usize) -> Option<f64> {
        let vw = self.vehicles.as_ref()?;
        let p = vw.placed.get(instance)?.as_ref()?;
        Some(-p.dir * self.setup.aero.grid.s_w)
    }
}

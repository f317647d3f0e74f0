//! The `[bridge]` section of a scenario and how it becomes a `ModalBasis`.
//!
//! Exactly one of `[bridge.girder]` (generator for simply supported and continuous girders),
//! `[bridge.cable_stayed]` (generator for cable-stayed bridges, `bridge::cable_stayed`),
//! `[bridge.suspension]` (generator for suspension bridges, `bridge::suspension`),
//! `[bridge.family]` (girders whose section follows from the span, `bridge::family`),
//! `[bridge.frame]` (explicit nodes and elements) or `[bridge.import]` (a basis exported from
//! another FE program) describes the structure.

use std::collections::HashMap;
use std::path::Path;

use anyhow::{anyhow, bail, Context, Result};
use serde::{Deserialize, Serialize};

use super::cable_stayed::CableStayedConfig;
use super::eigen::{self, EigenMethod, EigenRequest};
use super::elements::BeamSection;
use super::family::FamilyConfig;
use super::import;
use super::modal::{Damping, ModalBasis, ResponsePoint};
use super::model::{Element, FeModel, Link, PointMass};
use super::suspension::SuspensionConfig;

/// A beam section as written in a scenario (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SectionConfig {
    /// Young's modulus (Pa).
    pub e: f64,
    /// Shear modulus (Pa); default E / 2.6 (ν = 0.3).
    pub g: Option<f64>,
    /// Area (m²).
    pub a: f64,
    /// Vertical-bending second moment (m⁴).
    pub iy: f64,
    /// Lateral-bending second moment (m⁴); default 10·iy.
    pub iz: Option<f64>,
    /// Torsion constant (m⁴); default 2·iy.
    pub j: Option<f64>,
    /// Mass per length (kg/m).
    pub mass_per_length: f64,
    /// Polar mass moment of inertia per length (kg·m²/m); default from a 10 m wide deck.
    pub mass_inertia_per_length: Option<f64>,
}

impl SectionConfig {
    pub fn to_section(&self) -> BeamSection {
        BeamSection {
            e: self.e,
            g: self.g.unwrap_or(self.e / 2.6),
            a: self.a,
            iy: self.iy,
            iz: self.iz.unwrap_or(10.0 * self.iy),
            j: self.j.unwrap_or(2.0 * self.iy),
            mass_per_length: self.mass_per_length,
            mass_inertia_per_length: self
                .mass_inertia_per_length
                .unwrap_or(self.mass_per_length * 100.0 / 12.0),
        }
    }
}

/// A girder on point supports along X, by span lengths.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GirderConfig {
    /// Span lengths (m), e.g. [30, 40, 30]; one span is a simply supported beam.
    pub spans: Vec<f64>,
    /// Beam elements per span (default 20), or a target element length with `element_length`.
    pub elements_per_span: Option<usize>,
    pub element_length: Option<f64>,
    pub section: SectionConfig,
    /// Only vertical bending (u_Z, θ_Y free; everything else fixed): a planar girder.
    #[serde(default)]
    pub planar: bool,
}

/// A node of an explicit frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeConfig {
    pub id: u32,
    pub x: f64,
    #[serde(default)]
    pub y: f64,
    #[serde(default)]
    pub z: f64,
}

/// An element of an explicit frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "lowercase", tag = "type")]
pub enum ElementConfig {
    Beam {
        nodes: [u32; 2],
        section: String,
        /// Orientation vector fixing the local z axis (default global Z, or X for vertical members).
        orientation: Option<[f64; 3]>,
    },
    /// A truss or cable: E (Pa), A (m²), mass per length (kg/m), dead-load tension (N).
    Truss {
        nodes: [u32; 2],
        e: f64,
        a: f64,
        #[serde(default)]
        mass_per_length: f64,
        #[serde(default)]
        tension: f64,
        /// Use the Ernst equivalent modulus for cable sag.
        #[serde(default)]
        ernst: bool,
    },
}

/// Fixed or linked DOFs: "all", "pinned" (translations), or a list of "ux", "uy", "uz", "rx", "ry", "rz".
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum DofSet {
    Named(String),
    List(Vec<String>),
}

impl DofSet {
    fn flags(&self) -> Result<[bool; 6]> {
        let names = ["ux", "uy", "uz", "rx", "ry", "rz"];
        let mut f = [false; 6];
        match self {
            DofSet::Named(s) if s == "all" => f = [true; 6],
            DofSet::Named(s) if s == "pinned" => f = [true, true, true, false, false, false],
            DofSet::Named(s) => bail!(
                "unknown DOF set `{s}`: use \"all\", \"pinned\" or a list like [\"uy\", \"uz\"]"
            ),
            DofSet::List(l) => {
                for s in l {
                    let i = names
                        .iter()
                        .position(|n| n == s)
                        .ok_or_else(|| anyhow!("unknown DOF `{s}`: use one of {names:?}"))?;
                    f[i] = true;
                }
            }
        }
        Ok(f)
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupportConfig {
    pub node: u32,
    pub fix: DofSet,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkConfig {
    pub master: u32,
    pub slave: u32,
    /// DOFs of the slave that follow the master rigidly (default "all": a rigid link).
    #[serde(default = "all_dofs")]
    pub dofs: DofSet,
}

fn all_dofs() -> DofSet {
    DofSet::Named("all".into())
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassConfig {
    pub node: u32,
    pub mass: f64,
    #[serde(default)]
    pub inertia: [f64; 3],
}

/// An explicit 3-D frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameConfig {
    pub nodes: Vec<NodeConfig>,
    pub sections: HashMap<String, SectionConfig>,
    pub elements: Vec<ElementConfig>,
    #[serde(default)]
    pub masses: Vec<MassConfig>,
    #[serde(default)]
    pub supports: Vec<SupportConfig>,
    #[serde(default)]
    pub links: Vec<LinkConfig>,
    /// Node ids along the deck axis, in increasing X.
    pub deck: Vec<u32>,
}

/// A modal basis from files (see `bridge::import`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImportConfig {
    /// A JSON basis file, or a directory with `modes.csv`, `deck.csv` and `responses.csv`.
    pub path: String,
}

/// How many modes, and how.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModesConfig {
    /// Number of modes kept (default 20).
    #[serde(default = "default_modes")]
    pub n_modes: usize,
    /// Keep only modes below this frequency (Hz).
    pub f_max_hz: Option<f64>,
    #[serde(default)]
    pub method: EigenMethod,
    /// Consistent element mass (default) or lumped.
    #[serde(default = "yes")]
    pub consistent_mass: bool,
    /// Keep only modes with at least this share (0–1) of their kinetic energy in the deck
    /// (`modal::deck_energy_fractions`): the lowest `n_modes` such modes among the lowest
    /// 4·`n_modes`. Absent: the lowest `n_modes` modes (every earlier result).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_deck_fraction: Option<f64>,
}

fn default_modes() -> usize {
    20
}
fn yes() -> bool {
    true
}

impl Default for ModesConfig {
    fn default() -> Self {
        Self {
            n_modes: 20,
            f_max_hz: None,
            method: EigenMethod::Auto,
            consistent_mass: true,
            min_deck_fraction: None,
        }
    }
}

/// The `[bridge]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BridgeConfig {
    pub girder: Option<GirderConfig>,
    /// Cable-stayed bridge generator (all keys optional; defaults: the Sutong bridge).
    pub cable_stayed: Option<CableStayedConfig>,
    /// Suspension bridge generator (all keys optional; defaults: the Great Belt East Bridge).
    pub suspension: Option<SuspensionConfig>,
    /// Girder of a bridge family: section from the span by documented rules.
    pub family: Option<FamilyConfig>,
    pub frame: Option<FrameConfig>,
    pub import: Option<ImportConfig>,
    #[serde(default)]
    pub modes: ModesConfig,
    #[serde(default)]
    pub damping: Damping,
    /// Response points; default: the middle of every span of a girder.
    #[serde(default)]
    pub response_points: Vec<ResponsePoint>,
    /// Lateral positions of the lane centrelines (m), lane 1 first (absent: one lane at Y = 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lanes: Option<Vec<f64>>,
    /// Height of the running surface above the deck axis of the modal model (m; absent: 0, the
    /// spine's own lateral motion under the tyres): the tyres' lateral deck motion is v − z·θ.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deck_surface_height_m: Option<f64>,
}

impl BridgeConfig {
    /// Number of deck lanes (1 when `lanes` is absent).
    pub fn lane_count(&self) -> usize {
        self.lanes.as_ref().map_or(1, Vec::len)
    }

    /// Centreline Y (m) of deck lane `lane` (1-based), if it exists.
    pub fn lane_y(&self, lane: usize) -> Option<f64> {
        match &self.lanes {
            None => (lane == 1).then_some(0.0),
            Some(l) => lane.checked_sub(1).and_then(|i| l.get(i)).copied(),
        }
    }

    /// The lane centrelines (m): `lanes`, or one lane at Y = 0.
    pub fn lane_ys(&self) -> Vec<f64> {
        self.lanes.clone().unwrap_or_else(|| vec![0.0])
    }

    /// Builds the FE model (girder or frame); None for an imported basis.
    pub fn fe_model(&self) -> Result<Option<FeModel>> {
        let n_kinds = [
            self.girder.is_some(),
            self.cable_stayed.is_some(),
            self.suspension.is_some(),
            self.family.is_some(),
            self.frame.is_some(),
            self.import.is_some(),
        ]
        .iter()
        .filter(|b| **b)
        .count();
        if n_kinds != 1 {
            bail!("[bridge] needs exactly one of [bridge.girder], [bridge.cable_stayed], [bridge.suspension], [bridge.family], [bridge.frame] or [bridge.import], found {n_kinds}");
        }
        let mut model = if let Some(g) = &self.girder {
            girder(g)?
        } else if let Some(c) = &self.cable_stayed {
            c.fe_model()?
        } else if let Some(s) = &self.suspension {
            s.fe_model()?
        } else if let Some(f) = &self.family {
            f.fe_model(&self.lane_ys())?
        } else if let Some(f) = &self.frame {
            frame(f)?
        } else {
            return Ok(None);
        };
        model.consistent_mass = self.modes.consistent_mass;
        Ok(Some(model))
    }

    /// The response points: given, or the mid-spans of a girder (named `mid1`, `mid2`, …), or
    /// A, B, C of a cable-stayed bridge (`CableStayedConfig::response_points`), or the three
    /// mid-spans of a suspension bridge (`SuspensionConfig::response_points`).
    pub fn response_points(&self) -> Vec<ResponsePoint> {
        if !self.response_points.is_empty() {
            return self.response_points.clone();
        }
        if let Some(c) = &self.cable_stayed {
            return c.response_points();
        }
        if let Some(s) = &self.suspension {
            return s.response_points();
        }
        if let Some(f) = &self.family {
            return f.response_points();
        }
        match &self.girder {
            Some(g) => midspan_points(&g.spans),
            None => vec![],
        }
    }

    /// The spans that set a response's EN 1991-2 determinant length (Table 6.2,
    /// `stats::codes::eurocode_determinant_length`) for a response on a span of `span_m`: the
    /// girder's (or family's) spans, continuous ones together; on other bridges (cable-stayed,
    /// suspension, imported) the span alone.
    pub fn determinant_spans(&self, span_m: f64) -> Result<Vec<f64>> {
        Ok(match (&self.girder, &self.family) {
            (Some(g), _) => g.spans.clone(),
            (_, Some(f)) => f.span_lengths()?,
            _ => vec![span_m],
        })
    }

    /// Span label → span length (m): from the response points' `span_length`, or the girder
    /// (or family) spans labelled "1", "2", ….
    pub fn span_lengths(&self) -> std::collections::BTreeMap<String, f64> {
        let mut m = std::collections::BTreeMap::new();
        let family_spans = self.family.as_ref().and_then(|f| f.span_lengths().ok());
        if let Some(spans) = self
            .girder
            .as_ref()
            .map(|g| &g.spans)
            .or(family_spans.as_ref())
        {
            for (i, l) in spans.iter().enumerate() {
                m.insert(format!("{}", i + 1), *l);
            }
        }
        for p in self.response_points() {
            if let Some(l) = p.span_length {
                m.insert(p.span.clone(), l);
            }
        }
        m
    }

    /// Builds the modal basis. `base` resolves relative import paths.
    pub fn modal_basis(&self, base: &Path) -> Result<ModalBasis> {
        let points = self.response_points();
        if points.is_empty() && self.import.is_none() {
            bail!("[bridge] has no response points: add `response_points = [{{ name = \"A\", span = \"1\", x = 50.0 }}]`");
        }
        match self.fe_model()? {
            Some(model) => {
                let asm = model.assemble()?;
                let n = self.modes.n_modes;
                let min = self.modes.min_deck_fraction;
                if let Some(m) = min {
                    if !(m > 0.0 && m < 1.0) {
                        bail!("bridge.modes.min_deck_fraction = {m} must be a share between 0 and 1 (exclusive), e.g. 0.5");
                    }
                }
                let req = EigenRequest {
                    n_modes: if min.is_some() {
                        (4 * n).min(asm.n_free)
                    } else {
                        n
                    },
                    f_max_hz: self.modes.f_max_hz,
                    method: self.modes.method,
                };
                let mut eig = eigen::solve(&asm, &req)?;
                if let Some(m) = min {
                    let share = super::modal::deck_energy_fractions(&model, &asm, &eig);
                    let keep: Vec<usize> = (0..share.len())
                        .filter(|&k| share[k] >= m)
                        .take(n)
                        .collect();
                    if keep.len() < n {
                        bail!(
                            "bridge.modes.min_deck_fraction = {m}: only {} of the lowest {} modes have that share of their kinetic energy in the deck, {n} are asked for (n_modes): lower min_deck_fraction or n_modes",
                            keep.len(),
                            share.len()
                        );
                    }
                    eig.omega2 = keep.iter().map(|&k| eig.omega2[k]).collect();
                    eig.vectors = keep.iter().map(|&k| eig.vectors[k].clone()).collect();
                }
                ModalBasis::from_fe(&model, &asm, &eig, &self.damping, &points)
            }
            None => {
                let imp = self.import.as_ref().unwrap();
                let path = base.join(&imp.path);
                import::load(&path, &self.damping)
                    .with_context(|| format!("importing the modal basis {}", path.display()))
            }
        }
    }
}

/// Response points `mid1`, `mid2`, … at the middle of each span (span labels "1", "2", …).
pub fn midspan_points(spans: &[f64]) -> Vec<ResponsePoint> {
    let mut x0 = 0.0;
    spans
        .iter()
        .enumerate()
        .map(|(i, &l)| {
            let p = ResponsePoint {
                name: format!("mid{}", i + 1),
                span: format!("{}", i + 1),
                x: x0 + l / 2.0,
                span_length: Some(l),
                quantity: Vec::new(),
            };
            x0 += l;
            p
        })
        .collect()
}

/// Generates a girder: nodes along X at Y = Z = 0, supports at the span ends (vertical, lateral
/// and torsion fixed at every support, longitudinal at the first).
pub fn girder(g: &GirderConfig) -> Result<FeModel> {
    if g.spans.is_empty() {
        bail!("bridge.girder.spans is empty: give the span lengths in m, e.g. spans = [30.0, 40.0, 30.0]");
    }
    for (i, &l) in g.spans.iter().enumerate() {
        if !(l > 0.0 && l.is_finite()) {
            bail!("bridge.girder.spans[{i}] must be a positive length in m, got {l}");
        }
    }
    let s = &g.section;
    for (k, v) in [
        ("e", s.e),
        ("a", s.a),
        ("iy", s.iy),
        ("mass_per_length", s.mass_per_length),
    ] {
        if !(v > 0.0 && v.is_finite()) {
            bail!("bridge.girder.section.{k} must be positive, got {v}");
        }
    }
    let section = s.to_section();
    let mut model = FeModel::default();
    let mut x0 = 0.0;
    model.nodes.push([0.0, 0.0, 0.0]);
    let mut support_nodes = vec![0];
    for &l in &g.spans {
        let ne = match (g.elements_per_span, g.element_length) {
            (Some(n), _) if n > 0 => n,
            (Some(_), _) => bail!("bridge.girder.elements_per_span must be at least 1"),
            (None, Some(h)) if h > 0.0 => (l / h).ceil().max(1.0) as usize,
            (None, Some(h)) => bail!("bridge.girder.element_length must be positive, got {h}"),
            (None, None) => 20,
        };
        for e in 1..=ne {
            let i = model.nodes.len();
            model.nodes.push([x0 + l * e as f64 / ne as f64, 0.0, 0.0]);
            model.elements.push(Element::Beam {
                nodes: [i - 1, i],
                section,
                orientation: None,
            });
        }
        x0 += l;
        support_nodes.push(model.nodes.len() - 1);
    }
    for (k, &n) in support_nodes.iter().enumerate() {
        model
            .supports
            .push((n, [k == 0, true, true, true, false, false]));
    }
    if g.planar {
        for n in 0..model.nodes.len() {
            model
                .supports
                .push((n, [true, true, false, true, false, true]));
        }
    }
    model.deck = (0..model.nodes.len()).collect();
    Ok(model)
}

/// Builds an explicit frame, mapping node ids to indices.
pub fn frame(f: &FrameConfig) -> Result<FeModel> {
    let mut index = HashMap::new();
    let mut model = FeModel::default();
    for n in &f.nodes {
        if index.insert(n.id, model.nodes.len()).is_some() {
            bail!("bridge.frame.nodes: node id {} appears twice", n.id);
        }
        model.nodes.push([n.x, n.y, n.z]);
    }
    let node = |id: u32, what: &str| -> Result<usize> {
        index
            .get(&id)
            .copied()
            .ok_or_else(|| anyhow!("bridge.frame.{what}: unknown node id {id}"))
    };
    for (k, e) in f.elements.iter().enumerate() {
        model.elements.push(match e {
            ElementConfig::Beam {
                nodes,
                section,
                orientation,
            } => {
                let s = f.sections.get(section).ok_or_else(|| {
                    anyhow!("bridge.frame.elements[{k}]: unknown section `{section}`")
                })?;
                Element::Beam {
                    nodes: [node(nodes[0], "elements")?, node(nodes[1], "elements")?],
                    section: s.to_section(),
                    orientation: *orientation,
                }
            }
            ElementConfig::Truss {
                nodes,
                e,
                a,
                mass_per_length,
                tension,
                ernst,
            } => Element::Truss {
                nodes: [node(nodes[0], "elements")?, node(nodes[1], "elements")?],
                e: *e,
                a: *a,
                mass_per_length: *mass_per_length,
                tension: *tension,
                ernst: *ernst,
            },
        });
    }
    for m in &f.masses {
        model.masses.push(PointMass {
            node: node(m.node, "masses")?,
            mass: m.mass,
            inertia: m.inertia,
        });
    }
    for s in &f.supports {
        model.supports.push((
            node(s.node, "supports")?,
            s.fix.flags().context("bridge.frame.supports")?,
        ));
    }
    for l in &f.links {
        model.links.push(Link {
            master: node(l.master, "links")?,
            slave: node(l.slave, "links")?,
            dofs: l.dofs.flags().context("bridge.frame.links")?,
        });
    }
    model.deck = f
        .deck
        .iter()
        .map(|&id| node(id, "deck"))
        .collect::<Result<_>>()?;
    Ok(model)
}

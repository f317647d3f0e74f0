//! Generator for a three-span earth-anchored suspension bridge (`[bridge.suspension]`): a
//! continuous spine-beam deck hung from two main cables by vertical hangers, portal pylons, main
//! cables anchored at the anchor blocks. Every default is the Great Belt East Bridge model
//! documented in `scenarios/great_belt/README.md` (535 + 1624 + 535 m).
//!
//! Model (axes as everywhere: X along the deck from the first anchor block, Y left, Z up; the deck
//! axis at Z = 0):
//! - deck: 12-DOF beams on the deck axis (the `deck` node list, X = 0 … total length), nodes at
//!   every hanger, pylon and mid-span, subdivided to at most `element_length`; mesh symmetric
//!   about the centre;
//! - hanger anchorages at Y = ±`deck.cable_plane_y`, reached from the spine by massless rigid arms;
//! - main cables (one per plane, in vertical planes Y = ±cable_plane_y): chains of truss elements
//!   from the anchorage (X = 0, Z = `cables.anchor_z`) over the saddle at each pylon top to the
//!   other anchorage, a node at every hanger (and at mid-span), subdivided to at most
//!   `element_length`; each segment carries its dead-load tension (geometric stiffness) and
//!   EA/L. Cable nodes have no rotational stiffness: their rotations are fixed;
//! - hangers: one vertical truss each, with its dead-load tension;
//! - pylons: two straight legs from fixed bases (Y = ±`tower.base_y`, Z = `tower.base_z`) to the
//!   saddles (Y = ±cable_plane_y, Z = `tower.top_z`), cross-beams at `tower.crossbeams_z`;
//!   concrete hollow boxes;
//! - bearings and joints: at the anchor blocks (deck ends, expansion joints to the approach
//!   spans) the deck is held vertically, laterally and in torsion (a pair of bearings) and free to
//!   rotate in bending; longitudinally it is held by the hydraulic buffers (`buffers = true`:
//!   locked at the rates of wind and traffic, as shock transmitters are) or free. At the pylons
//!   there is no vertical support (the deck passes the pylons continuously); lateral wind bearings
//!   couple the deck to both legs (`lateral_bearings_at_towers`).
//!
//! Dead-load state (form finding). Each hanger carries the deck weight tributary to it (half the
//! distance to each neighbouring hanger or deck end; the deck ends rest on the anchor-block
//! bearings) plus its own weight. Under these point loads and its own weight (per length of
//! cable), each main cable is a funicular polygon: with the horizontal tension H constant (all loads
//! vertical), Z(X) = chord(X) − M(X)/H, M the moment of a simply supported beam under the same
//! loads. H is the one that gives the requested mid-span `sag` below the saddles; the side spans
//! take the same H, so the saddles are balanced and the pylons are not bent by the dead load.
//! Since the cable's self-weight depends on its found length, the profile is iterated to a
//! fixed point. Segment tensions are H·l/ΔX. The geometric stiffness of the pylons and deck from
//! their own axial dead-load force is neglected.

use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};

use super::cable_stayed::BoxSection;
use super::elements::{norm, BeamSection};
use super::modal::ResponsePoint;
use super::model::{Element, FeModel, Link};
use super::spine::{self, subdivide};
use crate::shared::GRAVITY;

/// The `[bridge.suspension]` section (every key optional; defaults: Great Belt East).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SuspensionConfig {
    /// Side span, main span, side span (m), symmetric: anchor block – pylon – pylon – anchor block.
    pub spans: Vec<f64>,
    /// Sag of the main cables at mid-span below the saddles (m).
    pub sag: f64,
    /// Largest deck and main-cable element length (m).
    pub element_length: f64,
    /// Largest pylon element length (m).
    pub tower_element_length: f64,
    /// Deck held longitudinally at the anchor blocks (hydraulic buffers locked); false: floating.
    pub buffers: bool,
    /// Deck coupled laterally to both pylon legs at deck level (wind bearings).
    pub lateral_bearings_at_towers: bool,
    pub hangers: HangerConfig,
    pub deck: SuspendedDeckConfig,
    pub tower: PylonConfig,
    pub cables: MainCableConfig,
}

/// Hanger layout and material. Main-span hangers stand at mid-span ± (`centre_offset` +
/// k·`spacing`) as long as they are at least `tower_clearance` from the pylon; the side-span ones
/// continue the same pattern across the pylon (first one as far from the pylon as the last
/// main-span one) every `spacing` while at least `anchor_clearance` from the anchor block.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HangerConfig {
    pub spacing: f64,
    pub centre_offset: f64,
    pub tower_clearance: f64,
    pub anchor_clearance: f64,
    /// Young's modulus (Pa), metallic area (m²), mass per length (kg/m) of one hanger.
    pub e: f64,
    pub area: f64,
    pub mass_per_length: f64,
}

/// The steel box deck, as a spine beam.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SuspendedDeckConfig {
    /// Young's and shear modulus (Pa).
    pub e: f64,
    pub g: f64,
    /// Area (m²), vertical and lateral bending second moments (m⁴), torsion constant (m⁴).
    pub a: f64,
    pub iy: f64,
    pub iz: f64,
    pub j: f64,
    /// Structural steel mass per length (kg/m).
    pub steel_mass_per_length: f64,
    /// Superimposed dead mass per length (pavement, barriers, railings, services) (kg/m).
    pub superimposed_mass_per_length: f64,
    /// Polar mass moment of inertia of the deck per length about its axis (kg·m²/m), without
    /// the cables (they are modelled at their planes).
    pub mass_inertia_per_length: f64,
    /// Lateral position of the hanger and main-cable planes (m): Y = ±cable_plane_y.
    pub cable_plane_y: f64,
}

/// Portal pylons. Heights are Z relative to the deck axis (m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PylonConfig {
    /// Z of the fixed leg bases (m, negative: below the deck).
    pub base_z: f64,
    /// Z of the saddles, where the main cables pass over the leg tops (m).
    pub top_z: f64,
    /// Lateral position of the leg bases (m): Y = ±base_y; the legs run straight to the saddles.
    pub base_y: f64,
    /// Z of the cross-beams between the legs (m).
    pub crossbeams_z: Vec<f64>,
    /// Concrete Young's modulus (Pa), Poisson ratio, density (kg/m³, reinforced).
    pub e: f64,
    pub poisson: f64,
    pub density: f64,
    /// Leg: depth along X, width along Y. Cross-beam: depth along Z, width along X.
    pub leg: BoxSection,
    pub crossbeam: BoxSection,
}

/// The two main cables.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MainCableConfig {
    /// Steel area of one cable (m²), Young's modulus of the parallel-wire cable (Pa).
    pub area: f64,
    pub e: f64,
    /// Steel density (kg/m³) and the factor on the wire mass for wrapping, paint and clamps.
    pub density: f64,
    pub mass_factor: f64,
    /// Z of the cable where it enters the anchor block (m), at X = 0 and X = total length.
    pub anchor_z: f64,
}

impl Default for SuspensionConfig {
    fn default() -> Self {
        Self {
            spans: vec![535.0, 1624.0, 535.0],
            sag: 180.0,
            element_length: 12.0,
            tower_element_length: 12.0,
            buffers: true,
            lateral_bearings_at_towers: true,
            hangers: HangerConfig::default(),
            deck: SuspendedDeckConfig::default(),
            tower: PylonConfig::default(),
            cables: MainCableConfig::default(),
        }
    }
}

impl Default for HangerConfig {
    fn default() -> Self {
        Self {
            spacing: 24.0,
            centre_offset: 12.0,
            tower_clearance: 30.0,
            anchor_clearance: 40.0,
            e: 1.6e11,
            area: 4.0e-3,
            mass_per_length: 35.0,
        }
    }
}

impl Default for SuspendedDeckConfig {
    fn default() -> Self {
        Self {
            e: 2.1e11,
            g: 8.1e10,
            a: 1.26,
            iy: 4.4,
            iz: 106.0,
            j: 10.0,
            steel_mass_per_length: 11_400.0,
            superimposed_mass_per_length: 4_200.0,
            mass_inertia_per_length: 1.2e6,
            cable_plane_y: 13.5,
        }
    }
}

impl Default for PylonConfig {
    fn default() -> Self {
        Self {
            base_z: -67.0,
            top_z: 184.0,
            base_y: 21.0,
            crossbeams_z: vec![92.0, 184.0],
            e: 3.5e10,
            poisson: 0.2,
            density: 2500.0,
            leg: BoxSection {
                depth: 9.0,
                width: 7.0,
                wall: 1.2,
            },
            crossbeam: BoxSection {
                depth: 7.0,
                width: 6.0,
                wall: 0.7,
            },
        }
    }
}

impl Default for MainCableConfig {
    fn default() -> Self {
        Self {
            area: 0.4239,
            e: 2.0e11,
            density: 7850.0,
            mass_factor: 1.05,
            anchor_z: 0.0,
        }
    }
}

/// A hanger of the generated model.
#[derive(Debug, Clone, PartialEq)]
pub struct HangerInfo {
    pub x: f64,
    /// +1 left plane, −1 right plane.
    pub plane: i8,
    /// Deck arm node (bottom) and cable node (top).
    pub deck_node: usize,
    pub cable_node: usize,
    /// Length (m) and dead-load tension (N).
    pub length: f64,
    pub tension: f64,
}

/// A generated suspension bridge: the FE model and what the generator knows about it.
#[derive(Debug, Clone)]
pub struct Suspension {
    pub model: FeModel,
    /// X of the two pylons (m).
    pub towers_x: [f64; 2],
    /// Horizontal component of the dead-load tension of one main cable (N).
    pub cable_h: f64,
    /// Per plane (left first): the cable's nodes in increasing X, anchorage to anchorage.
    pub cable_nodes: [Vec<usize>; 2],
    pub hangers: Vec<HangerInfo>,
    /// Leg-top (saddle) nodes: [pylon][left, right].
    pub saddle_nodes: [[usize; 2]; 2],
    /// Fixed-point iterations the form finding took.
    pub form_iterations: usize,
}

/// The dead-load check: the found state under its own dead load (linear static solution).
#[derive(Debug, Clone)]
pub struct DeadLoadCheck {
    /// Largest unbalanced force at a main-cable or hanger node of the found state, relative to
    /// the cable's horizontal tension H (the form-finding residual; 0 for an exact funicular).
    pub cable_residual: f64,
    /// Mid-span sag of the found profile below the saddles (m).
    pub sag: f64,
    /// Largest vertical deck displacement magnitude (m), at X (m), with its sign (up positive).
    pub max_deck_displacement: f64,
    pub at_x: f64,
    pub uz_at_max: f64,
    /// Vertical displacement of the saddles (m) and their longitudinal displacement (m).
    pub saddle_uz: f64,
    pub saddle_ux: [f64; 2],
    /// Main span (m), for L/n statements.
    pub main_span: f64,
}

fn positive(v: f64, key: &str) -> Result<()> {
    spine::positive("suspension", key, v)
}

/// Bending moment of a simply supported beam on [x₀, xₙ] under point loads `p` at `x` (the
/// ends carry none), at every point of `x`.
fn beam_moments(x: &[f64], p: &[f64]) -> Vec<f64> {
    let n = x.len() - 1;
    let span = x[n] - x[0];
    let ra: f64 = (1..n).map(|i| p[i] * (x[n] - x[i]) / span).sum();
    (0..=n)
        .map(|j| ra * (x[j] - x[0]) - (1..j).map(|i| p[i] * (x[j] - x[i])).sum::<f64>())
        .collect()
}

/// A cable span for the form finding: node positions X, end heights, the hanger load at each
/// node (N, 0 where there is no hanger; hanger weights are added in the iteration).
struct Span {
    x: Vec<f64>,
    z_ends: [f64; 2],
    deck_load: Vec<f64>,
    z: Vec<f64>,
}

impl Span {
    fn new(x: Vec<f64>, z_ends: [f64; 2], hangers: &[(f64, f64)]) -> Self {
        let deck_load = x
            .iter()
            .map(|&xi| {
                hangers
                    .iter()
                    .find(|h| (h.0 - xi).abs() < 1e-6)
                    .map_or(0.0, |h| h.1)
            })
            .collect();
        let n = x.len() - 1;
        let z = x
            .iter()
            .map(|&xi| z_ends[0] + (z_ends[1] - z_ends[0]) * (xi - x[0]) / (x[n] - x[0]))
            .collect();
        Self {
            x,
            z_ends,
            deck_load,
            z,
        }
    }

    /// Vertical loads at the nodes: hanger (deck share plus the hanger's weight, its length
    /// being the cable height above the deck axis) and the cable's weight (half of each adjacent
    /// segment, `w` N per m of cable).
    fn loads(&self, w: f64, w_hanger: f64) -> Vec<f64> {
        let n = self.x.len() - 1;
        let seg = |k: usize| norm([self.x[k + 1] - self.x[k], 0.0, self.z[k + 1] - self.z[k]]);
        (0..=n)
            .map(|i| {
                if i == 0 || i == n {
                    return 0.0;
                }
                let hanger = if self.deck_load[i] > 0.0 {
                    self.deck_load[i] + w_hanger * self.z[i]
                } else {
                    0.0
                };
                hanger + w * (seg(i - 1) + seg(i)) / 2.0
            })
            .collect()
    }

    /// New profile for horizontal tension h; returns the largest change of Z.
    fn update(&mut self, moments: &[f64], h: f64) -> f64 {
        let n = self.x.len() - 1;
        let mut change: f64 = 0.0;
        for i in 0..=n {
            let chord = self.z_ends[0]
                + (self.z_ends[1] - self.z_ends[0]) * (self.x[i] - self.x[0])
                    / (self.x[n] - self.x[0]);
            let z = chord - moments[i] / h;
            change = change.max((z - self.z[i]).abs());
            self.z[i] = z;
        }
        change
    }
}

impl SuspensionConfig {
    fn validate(&self) -> Result<()> {
        let s = &self.spans;
        if s.len() != 3 {
            bail!(
                "bridge.suspension.spans needs three spans [side, main, side], got {}",
                s.len()
            );
        }
        for (i, &l) in s.iter().enumerate() {
            positive(l, &format!("spans[{i}]"))?;
        }
        if (s[0] - s[2]).abs() > 1e-9 * s[0].max(s[2]) {
            bail!(
                "bridge.suspension.spans must be symmetric: side spans {} and {} differ",
                s[0],
                s[2]
            );
        }
        positive(self.sag, "sag")?;
        positive(self.element_length, "element_length")?;
        positive(self.tower_element_length, "tower_element_length")?;
        let h = &self.hangers;
        for (k, v) in [
            ("hangers.spacing", h.spacing),
            ("hangers.tower_clearance", h.tower_clearance),
            ("hangers.anchor_clearance", h.anchor_clearance),
            ("hangers.e", h.e),
            ("hangers.area", h.area),
        ] {
            positive(v, k)?;
        }
        if !(h.centre_offset >= 0.0 && h.centre_offset < h.spacing) {
            bail!(
                "bridge.suspension.hangers.centre_offset must be in [0, spacing), got {}",
                h.centre_offset
            );
        }
        if h.mass_per_length < 0.0 {
            bail!("bridge.suspension.hangers.mass_per_length must be ≥ 0");
        }
        let d = &self.deck;
        for (k, v) in [
            ("deck.e", d.e),
            ("deck.g", d.g),
            ("deck.a", d.a),
            ("deck.iy", d.iy),
            ("deck.iz", d.iz),
            ("deck.j", d.j),
            ("deck.steel_mass_per_length", d.steel_mass_per_length),
            ("deck.mass_inertia_per_length", d.mass_inertia_per_length),
            ("deck.cable_plane_y", d.cable_plane_y),
        ] {
            positive(v, k)?;
        }
        if d.superimposed_mass_per_length < 0.0 {
            bail!("bridge.suspension.deck.superimposed_mass_per_length must be ≥ 0");
        }
        let t = &self.tower;
        for (k, v) in [
            ("tower.e", t.e),
            ("tower.density", t.density),
            ("tower.base_y", t.base_y),
            ("tower.top_z", t.top_z),
        ] {
            positive(v, k)?;
        }
        if !(t.base_z < 0.0) {
            bail!(
                "bridge.suspension.tower.base_z must be below the deck (negative), got {}",
                t.base_z
            );
        }
        if !(t.poisson >= 0.0 && t.poisson < 0.5) {
            bail!("bridge.suspension.tower.poisson must be in [0, 0.5)");
        }
        for &z in &t.crossbeams_z {
            if !(z > t.base_z && z <= t.top_z && z.abs() > 1e-6) {
                bail!("bridge.suspension.tower.crossbeams_z: {z} must lie between base_z and top_z, away from the deck level Z = 0");
            }
        }
        t.leg.check("bridge.suspension.tower.leg")?;
        t.crossbeam.check("bridge.suspension.tower.crossbeam")?;
        let c = &self.cables;
        for (k, v) in [
            ("cables.area", c.area),
            ("cables.e", c.e),
            ("cables.density", c.density),
            ("cables.mass_factor", c.mass_factor),
        ] {
            positive(v, k)?;
        }
        if !(c.anchor_z < t.top_z) {
            bail!("bridge.suspension.cables.anchor_z must be below tower.top_z");
        }
        if self.sag >= t.top_z {
            bail!(
                "bridge.suspension.sag ({}) must be less than tower.top_z ({}): the cable would pass below the deck",
                self.sag,
                t.top_z
            );
        }
        Ok(())
    }

    /// Deck mass per length, steel plus superimposed (kg/m).
    pub fn deck_mass_per_length(&self) -> f64 {
        self.deck.steel_mass_per_length + self.deck.superimposed_mass_per_length
    }

    /// Mass per length of one main cable (kg/m).
    pub fn cable_mass_per_length(&self) -> f64 {
        self.cables.density * self.cables.area * self.cables.mass_factor
    }

    /// X of the pylons and of the deck centre (m).
    fn layout(&self) -> ([f64; 2], f64, f64) {
        let total: f64 = self.spans.iter().sum();
        ([self.spans[0], total - self.spans[2]], total / 2.0, total)
    }

    /// Hanger positions X (m) in increasing order, the same in both planes.
    pub fn hanger_positions(&self) -> Result<Vec<f64>> {
        let h = &self.hangers;
        let ([t0, _], centre, total) = self.layout();
        let half = self.spans[1] / 2.0;
        let mut main_d = vec![]; // distances from the centre
        let mut d = h.centre_offset;
        while half - d >= h.tower_clearance - 1e-9 {
            main_d.push(d);
            d += h.spacing;
        }
        if main_d.is_empty() {
            bail!(
                "bridge.suspension.hangers: no main-span hanger fits with tower_clearance = {}",
                h.tower_clearance
            );
        }
        let first_side = half - main_d[main_d.len() - 1]; // from the pylon
        let mut side_d = vec![];
        let mut s = first_side;
        while self.spans[0] - s >= h.anchor_clearance - 1e-9 {
            side_d.push(s);
            s += h.spacing;
        }
        if side_d.is_empty() {
            bail!(
                "bridge.suspension.hangers: no side-span hanger fits with anchor_clearance = {}",
                h.anchor_clearance
            );
        }
        let mut left: Vec<f64> = side_d.iter().map(|s| t0 - s).collect();
        left.extend(main_d.iter().rev().map(|d| centre - d));
        left.sort_by(|a, b| a.partial_cmp(b).unwrap());
        left.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        let mut all = left.clone();
        let mid = if left.last().is_some_and(|&x| (x - centre).abs() < 1e-9) {
            left.len() - 1
        } else {
            left.len()
        };
        all.extend(left[..mid].iter().rev().map(|x| total - x));
        Ok(all)
    }

    /// Default response points: the mid-spans of the first side span (`side1_mid`), the main
    /// span (`main_mid`) and the second side span (`side2_mid`); span labels "535m", "1624m".
    pub fn response_points(&self) -> Vec<ResponsePoint> {
        let mut x0 = 0.0;
        let mut pts = vec![];
        for (k, name) in ["side1_mid", "main_mid", "side2_mid"].iter().enumerate() {
            let Some(&l) = self.spans.get(k) else {
                break;
            };
            pts.push(ResponsePoint {
                name: (*name).into(),
                span: format!("{l}m"),
                x: x0 + l / 2.0,
                span_length: Some(l),
                quantity: Vec::new(),
            });
            x0 += l;
        }
        pts
    }

    /// The FE model.
    pub fn fe_model(&self) -> Result<FeModel> {
        Ok(self.build()?.model)
    }

    /// Builds the model: form finding, then nodes, elements, supports and links.
    pub fn build(&self) -> Result<Suspension> {
        self.validate()?;
        let d = &self.deck;
        let t = &self.tower;
        let c = &self.cables;
        let hc = &self.hangers;
        let (towers_x, centre, total) = self.layout();
        let hangers_x = self.hanger_positions()?;

        // deck stations: left half mirrored, so the mesh is symmetric about the centre
        let mut keys: Vec<f64> = vec![0.0, towers_x[0], centre, self.spans[0] / 2.0];
        keys.extend(hangers_x.iter().filter(|&&x| x <= centre + 1e-9));
        let deck_x = spine::mirrored(
            &subdivide(&spine::sorted_keys(keys), self.element_length),
            total,
        );

        // tributary deck weight per hanger and plane (N)
        let wd = self.deck_mass_per_length() * GRAVITY;
        let n_h = hangers_x.len();
        let trib: Vec<(f64, f64)> = (0..n_h)
            .map(|k| {
                let lo = if k == 0 { 0.0 } else { hangers_x[k - 1] };
                let hi = if k + 1 == n_h {
                    total
                } else {
                    hangers_x[k + 1]
                };
                (hangers_x[k], wd * (hi - lo) / 4.0)
            })
            .collect();

        // form finding on the left half (side span and main span; the rest mirrors)
        let cable_keys = |a: f64, b: f64| -> Vec<f64> {
            let mut k: Vec<f64> = vec![a, b];
            k.extend(hangers_x.iter().filter(|&&x| x > a + 1e-9 && x < b - 1e-9));
            spine::sorted_keys(k)
        };
        let side_keys = cable_keys(0.0, towers_x[0]);
        let main_x = spine::mirrored(
            &subdivide(&cable_keys(towers_x[0], centre), self.element_length),
            total,
        );
        let mut side = Span::new(
            subdivide(&side_keys, self.element_length),
            [c.anchor_z, t.top_z],
            &trib,
        );
        let mut main = Span::new(main_x, [t.top_z, t.top_z], &trib);
        let w_cable = self.cable_mass_per_length() * GRAVITY;
        let w_hanger = hc.mass_per_length * GRAVITY;
        let i_mid = main
            .x
            .iter()
            .position(|&x| (x - centre).abs() < 1e-6)
            .unwrap();
        let mut form_iterations = 0;
        let cable_h = loop {
            form_iterations += 1;
            let mm = beam_moments(&main.x, &main.loads(w_cable, w_hanger));
            let h = mm[i_mid] / self.sag;
            let ms = beam_moments(&side.x, &side.loads(w_cable, w_hanger));
            let change = main.update(&mm, h).max(side.update(&ms, h));
            if change < 1e-12 * self.sag {
                break h;
            }
            if form_iterations >= 200 {
                bail!("bridge.suspension: the cable form finding did not converge (last change {change:.3e} m)");
            }
        };
        let min_hanger = 1.0;
        for sp in [&side, &main] {
            for (i, &x) in sp.x.iter().enumerate() {
                if sp.deck_load[i] > 0.0 && sp.z[i] < min_hanger {
                    bail!("bridge.suspension: the main cable passes {:.2} m above the deck axis at the hanger X = {x:.1} m (at least {min_hanger} m needed): raise tower.top_z or cables.anchor_z, or reduce sag", sp.z[i]);
                }
            }
        }
        // the whole cable, anchorage to anchorage
        let mut cx: Vec<f64> = side.x.clone();
        let mut cz: Vec<f64> = side.z.clone();
        cx.extend(&main.x[1..]);
        cz.extend(&main.z[1..]);
        let nr = side.x.len();
        for k in (0..nr - 1).rev() {
            cx.push(total - side.x[k]);
            cz.push(side.z[k]);
        }

        let deck_section = BeamSection {
            e: d.e,
            g: d.g,
            a: d.a,
            iy: d.iy,
            iz: d.iz,
            j: d.j,
            mass_per_length: self.deck_mass_per_length(),
            mass_inertia_per_length: d.mass_inertia_per_length,
        };
        let mut model = spine::spine_model(&deck_x, deck_section);
        let deck_node = |x: f64| spine::station(&deck_x, x);
        let n_end = deck_x.len() - 1;
        for n in [0, n_end] {
            model
                .supports
                .push((n, [self.buffers, true, true, true, false, false]));
        }

        // pylons
        let gt = t.e / (2.0 * (1.0 + t.poisson));
        let leg_s = t.leg.section(t.e, gt, t.density);
        let cb_s = t.crossbeam.section(t.e, gt, t.density);
        let along_x = Some([1.0, 0.0, 0.0]);
        let mut saddle_nodes = [[0usize; 2]; 2];
        for (ti, &xt) in towers_x.iter().enumerate() {
            let mut level_nodes: Vec<[usize; 2]> = vec![];
            let mut zs: Vec<f64> = vec![t.base_z, 0.0, t.top_z];
            zs.extend(&t.crossbeams_z);
            zs.sort_by(|a, b| a.partial_cmp(b).unwrap());
            zs.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
            let zs_leg = subdivide(&zs, self.tower_element_length);
            for (li, sy) in [1.0, -1.0].into_iter().enumerate() {
                let y_at = |z: f64| {
                    sy * (t.base_y
                        + (d.cable_plane_y - t.base_y) * (z - t.base_z) / (t.top_z - t.base_z))
                };
                let mut prev = usize::MAX;
                let mut at_level = vec![];
                for &z in &zs_leg {
                    model.nodes.push([xt, y_at(z), z]);
                    let node = model.nodes.len() - 1;
                    if prev == usize::MAX {
                        model.supports.push((node, [true; 6]));
                    } else {
                        model.elements.push(Element::Beam {
                            nodes: [prev, node],
                            section: leg_s,
                            orientation: along_x,
                        });
                    }
                    if zs.iter().any(|&k| (k - z).abs() < 1e-6) {
                        at_level.push((z, node));
                    }
                    prev = node;
                }
                saddle_nodes[ti][li] = prev;
                for (k, &(_, node)) in at_level.iter().enumerate() {
                    if level_nodes.len() <= k {
                        level_nodes.push([0, 0]);
                    }
                    level_nodes[k][li] = node;
                }
            }
            for (k, &z) in zs.iter().enumerate() {
                let [l, r] = level_nodes[k];
                if z.abs() < 1e-6 {
                    if self.lateral_bearings_at_towers {
                        let spine = deck_node(xt)?;
                        for leg in [l, r] {
                            model.links.push(Link {
                                master: spine,
                                slave: leg,
                                dofs: [false, true, false, false, false, false],
                            });
                        }
                    }
                } else if t.crossbeams_z.iter().any(|&c| (c - z).abs() < 1e-6) {
                    let (yl, yr) = (model.nodes[l][1], model.nodes[r][1]);
                    let ys = subdivide(&[yr, yl], self.tower_element_length);
                    let mut prev = r;
                    for (e, &y) in ys.iter().enumerate().skip(1) {
                        let node = if e == ys.len() - 1 {
                            l
                        } else {
                            model.nodes.push([xt, y, z]);
                            model.nodes.len() - 1
                        };
                        model.elements.push(Element::Beam {
                            nodes: [prev, node],
                            section: cb_s,
                            orientation: None,
                        });
                        prev = node;
                    }
                }
            }
        }

        // main cables and hangers
        let a_mass = self.cable_mass_per_length();
        let mut cable_nodes = [vec![], vec![]];
        let mut hangers = vec![];
        let n_c = cx.len();
        for (pi, sy) in [1i8, -1i8].into_iter().enumerate() {
            let y = sy as f64 * d.cable_plane_y;
            let mut nodes = Vec::with_capacity(n_c);
            for k in 0..n_c {
                let saddle = towers_x
                    .iter()
                    .position(|&xt| (xt - cx[k]).abs() < 1e-6 && (cz[k] - t.top_z).abs() < 1e-9);
                let node = if let Some(ti) = saddle {
                    saddle_nodes[ti][pi]
                } else {
                    model.nodes.push([cx[k], y, cz[k]]);
                    let node = model.nodes.len() - 1;
                    let anchored = k == 0 || k == n_c - 1;
                    model
                        .supports
                        .push((node, [anchored, anchored, anchored, true, true, true]));
                    node
                };
                nodes.push(node);
            }
            for k in 0..n_c - 1 {
                let (dx, dz) = (cx[k + 1] - cx[k], cz[k + 1] - cz[k]);
                model.elements.push(Element::Truss {
                    nodes: [nodes[k], nodes[k + 1]],
                    e: c.e,
                    a: c.area,
                    mass_per_length: a_mass,
                    tension: cable_h * (dx * dx + dz * dz).sqrt() / dx,
                    ernst: false,
                });
            }
            for &(x, deck_share) in &trib {
                let k = cx.partition_point(|&s| s < x - 1e-6);
                let length = cz[k];
                let spine = deck_node(x)?;
                model.nodes.push([x, y, 0.0]);
                let arm = model.nodes.len() - 1;
                model.links.push(Link {
                    master: spine,
                    slave: arm,
                    dofs: [true; 6],
                });
                let tension = deck_share + w_hanger * length / 2.0;
                model.elements.push(Element::Truss {
                    nodes: [arm, nodes[k]],
                    e: hc.e,
                    a: hc.area,
                    mass_per_length: hc.mass_per_length,
                    tension,
                    ernst: false,
                });
                hangers.push(HangerInfo {
                    x,
                    plane: sy,
                    deck_node: arm,
                    cable_node: nodes[k],
                    length,
                    tension,
                });
            }
            cable_nodes[pi] = nodes;
        }
        Ok(Suspension {
            model,
            towers_x,
            cable_h,
            cable_nodes,
            hangers,
            saddle_nodes,
            form_iterations,
        })
    }
}

impl Suspension {
    /// Mid-span sag of the main cables in the model's geometry (m): saddle Z minus the cable's Z
    /// at the deck centre (linear between cable nodes).
    pub fn sag(&self) -> f64 {
        let m = &self.model;
        let centre = 0.5 * (self.towers_x[0] + self.towers_x[1]);
        let nodes = &self.cable_nodes[0];
        let k = nodes.partition_point(|&n| m.nodes[n][0] < centre) - 1;
        let (p, q) = (m.nodes[nodes[k]], m.nodes[nodes[k + 1]]);
        let z = p[2] + (q[2] - p[2]) * (centre - p[0]) / (q[0] - p[0]);
        m.nodes[self.saddle_nodes[0][0]][2] - z
    }

    /// The dead-load check (see `DeadLoadCheck`).
    pub fn dead_load_check(&self) -> Result<DeadLoadCheck> {
        let m = &self.model;
        let f = m.dead_loads();
        // unbalanced force at the free main-cable nodes (anchorages and saddles excluded)
        let mut residual: f64 = 0.0;
        for nodes in &self.cable_nodes {
            for &n in &nodes[1..nodes.len() - 1] {
                if self.saddle_nodes.iter().flatten().any(|&s| s == n) {
                    continue;
                }
                for i in 0..3 {
                    residual = residual.max(f[6 * n + i].abs());
                }
            }
        }
        let u = m.static_displacements(&f)?;
        let (mut best, mut at, mut uz) = (0.0f64, 0.0, 0.0);
        for &i in &m.deck {
            let w = u[6 * i + 2];
            if w.abs() > best {
                best = w.abs();
                at = m.nodes[i][0];
                uz = w;
            }
        }
        let s = self.saddle_nodes;
        Ok(DeadLoadCheck {
            cable_residual: residual / self.cable_h,
            sag: self.sag(),
            max_deck_displacement: best,
            at_x: at,
            uz_at_max: uz,
            saddle_uz: u[6 * s[0][0] + 2],
            saddle_ux: [u[6 * s[0][0]], u[6 * s[1][0]]],
            main_span: self.towers_x[1] - self.towers_x[0],
        })
    }
}

//! Generator for a cable-stayed bridge with a spine-beam deck, inverted-Y towers and four cable
//! fans per tower (`[bridge.cable_stayed]`). Every default is the Sutong Yangtze River Bridge model
//! documented in `scenarios/sutong/README.md` (spans 2×100 + 300 + 1088 + 300 + 2×100 m).
//!
//! Model (axes as everywhere: X along the deck, Y left, Z up; the deck axis is at Z = 0):
//! - deck: 12-DOF beams on the deck axis (the `deck` node list, X = 0 … total length), nodes at
//!   every pier, tower and cable anchorage, subdivided to at most `element_length`;
//! - cable anchorages at Y = ±`cable_plane_y`, reached from the spine by massless rigid arms;
//! - towers: inclined legs from fixed bases at Y = ±`base_y` meeting at `junction_z`, a single
//!   column above it carrying the cable anchorages (rigid arms to Y = ±`anchor_y`), and one
//!   cross-beam below the deck; concrete hollow rectangular sections;
//! - supports: at the piers (span ends other than the towers) the deck is held vertically,
//!   laterally and in torsion (pairs of bearings); at the towers it rests on the cross-beam through
//!   two vertical couplings at Y = ±`bearing_y` (vertical only, so the torsion of the deck is held
//!   by the pair); nothing restrains it longitudinally (a floating deck);
//! - cables: one truss element each, Ernst equivalent modulus and the geometric stiffness of their
//!   dead-load tension. The geometric stiffness of the towers and deck from their own axial
//!   dead-load force is neglected.
//!
//! Dead-load cable forces (per cable plane): the vertical component of each main-span cable (its
//! chord force) balances the deck weight tributary to its anchorage (half the distance to each
//! neighbour; the first cable takes half the length to the tower, the last the length to mid-span)
//! plus half the cable's own weight; the side-span cable anchored at the same tower level has the
//! same horizontal component, so the tower stays straight under dead load (the surplus or deficit
//! of vertical force in the side span goes to the piers). Areas follow from the dead-load stress
//! `stress_ratio · fpu`, with a minimum area.

use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};

use super::elements::{norm, BeamSection};
use super::modal::ResponsePoint;
use super::model::{Element, FeModel, Link};
use super::spine;
use crate::shared::GRAVITY;

/// The `[bridge.cable_stayed]` section (every key optional; defaults: Sutong).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CableStayedConfig {
    /// Span lengths (m), symmetric, an odd number ≥ 3; the towers stand at the ends of the middle
    /// (main) span, piers at every other span end.
    pub spans: Vec<f64>,
    /// Largest deck element length (m).
    pub element_length: f64,
    /// Largest tower element length (m).
    pub tower_element_length: f64,
    /// Also couple the deck laterally to the tower cross-beams (wind bearings); default false:
    /// vertical couplings only, as in seed 004's model.
    pub lateral_bearings_at_towers: bool,
    pub deck: DeckConfig,
    pub tower: TowerConfig,
    pub cables: CableConfig,
}

/// The steel box deck, as a spine beam.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DeckConfig {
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
    /// Superimposed dead mass per length (pavement, barriers, fairings, services) (kg/m).
    pub superimposed_mass_per_length: f64,
    /// Polar mass moment of inertia per length (kg·m²/m), steel and superimposed.
    pub mass_inertia_per_length: f64,
    /// Lateral position of the cable planes at the deck (m): anchorages at Y = ±cable_plane_y.
    pub cable_plane_y: f64,
    /// Lateral position of the vertical bearings on the tower cross-beams (m).
    pub bearing_y: f64,
}

/// A hollow rectangular (box) concrete section: `depth` along the member's local z, `width`
/// along its local y, uniform `wall` thickness (m). Tower legs and column: depth along X
/// (longitudinal), width along Y. Cross-beam: depth along Z, width along X.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSection {
    pub depth: f64,
    pub width: f64,
    pub wall: f64,
}

/// Inverted-Y towers. Heights are Z relative to the deck axis (m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TowerConfig {
    /// Z of the fixed tower bases (m, negative: below the deck).
    pub base_z: f64,
    /// Z of the tower top (m).
    pub top_z: f64,
    /// Z where the legs meet and the single column begins (m).
    pub junction_z: f64,
    /// Lateral position of the leg bases (m): Y = ±base_y.
    pub base_y: f64,
    /// Z of the cross-beam under the deck (m).
    pub crossbeam_z: f64,
    /// Concrete Young's modulus (Pa), Poisson ratio, density (kg/m³, reinforced).
    pub e: f64,
    pub poisson: f64,
    pub density: f64,
    pub leg: BoxSection,
    pub column: BoxSection,
    pub crossbeam: BoxSection,
    /// Z of the highest cable anchorage (m) and vertical spacing of the anchorages (m).
    pub anchor_top_z: f64,
    pub anchor_spacing_z: f64,
    /// Lateral position of the anchorages in the column (m): Y = ±anchor_y.
    pub anchor_y: f64,
}

/// Cable layout and material.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CableConfig {
    /// Cables per fan (per tower, per plane, per side).
    pub per_fan: usize,
    /// Distance (m) from the tower axis to the first main-span / side-span deck anchorage.
    pub main_first: f64,
    pub side_first: f64,
    /// Cable-free length at mid-span (m): the last main-span anchorages stand ±gap/2 from the centre.
    pub main_mid_gap: f64,
    /// Distance (m) from the deck end to the outermost side-span anchorage.
    pub side_end: f64,
    /// Young's modulus (Pa), ultimate strength fpu (Pa), dead-load stress as a fraction of fpu.
    pub e: f64,
    pub fpu: f64,
    pub stress_ratio: f64,
    /// Smallest cable area (m²).
    pub min_area: f64,
    /// Steel density (kg/m³) and the factor on the steel mass for sheath and filler.
    pub density: f64,
    pub sheath_factor: f64,
}

impl Default for CableStayedConfig {
    fn default() -> Self {
        Self {
            spans: vec![100.0, 100.0, 300.0, 1088.0, 300.0, 100.0, 100.0],
            element_length: 8.0,
            tower_element_length: 10.0,
            lateral_bearings_at_towers: false,
            deck: DeckConfig::default(),
            tower: TowerConfig::default(),
            cables: CableConfig::default(),
        }
    }
}

impl Default for DeckConfig {
    fn default() -> Self {
        Self {
            e: 2.06e11,
            g: 7.9e10,
            a: 1.9,
            iy: 4.6,
            iz: 230.0,
            j: 8.0,
            steel_mass_per_length: 19_300.0,
            superimposed_mass_per_length: 6_000.0,
            mass_inertia_per_length: 3.6e6,
            cable_plane_y: 17.5,
            bearing_y: 12.0,
        }
    }
}

impl Default for TowerConfig {
    fn default() -> Self {
        Self {
            base_z: -68.0,
            top_z: 232.4,
            junction_z: 150.0,
            base_y: 34.0,
            crossbeam_z: -6.0,
            e: 3.45e10,
            poisson: 0.2,
            density: 2600.0,
            leg: BoxSection {
                depth: 12.0,
                width: 7.0,
                wall: 1.2,
            },
            column: BoxSection {
                depth: 12.0,
                width: 9.0,
                wall: 1.2,
            },
            crossbeam: BoxSection {
                depth: 8.0,
                width: 8.0,
                wall: 0.8,
            },
            anchor_top_z: 228.4,
            anchor_spacing_z: 2.2,
            anchor_y: 2.5,
        }
    }
}

impl Default for CableConfig {
    fn default() -> Self {
        Self {
            per_fan: 34,
            main_first: 16.2,
            side_first: 16.2,
            main_mid_gap: 16.2,
            side_end: 12.0,
            e: 1.95e11,
            fpu: 1770e6,
            stress_ratio: 0.3,
            min_area: 0.0053,
            density: 7850.0,
            sheath_factor: 1.12,
        }
    }
}

impl BoxSection {
    /// Beam section of this box in a material (E, G, density).
    pub fn section(&self, e: f64, g: f64, density: f64) -> BeamSection {
        let (d, w, t) = (self.depth, self.width, self.wall);
        let (di, wi) = (d - 2.0 * t, w - 2.0 * t);
        let a = d * w - di * wi;
        let iy = (w * d.powi(3) - wi * di.powi(3)) / 12.0;
        let iz = (d * w.powi(3) - di * wi.powi(3)) / 12.0;
        let am = (d - t) * (w - t);
        let j = 4.0 * am * am * t / (2.0 * ((d - t) + (w - t)));
        BeamSection {
            e,
            g,
            a,
            iy,
            iz,
            j,
            mass_per_length: density * a,
            mass_inertia_per_length: density * (iy + iz),
        }
    }

    /// Refuses a box that is not one; `key` is its full scenario key (`bridge.….tower.leg`).
    pub(super) fn check(&self, key: &str) -> Result<()> {
        if !(self.depth > 0.0 && self.width > 0.0 && self.wall > 0.0)
            || 2.0 * self.wall >= self.depth.min(self.width)
        {
            bail!("{key}: depth and width must be positive and wall < half of each");
        }
        Ok(())
    }
}

/// Which side of its tower a cable is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CableSide {
    Main,
    Side,
}

/// A cable of the generated model (for reporting and checks).
#[derive(Debug, Clone, PartialEq)]
pub struct CableInfo {
    /// Tower (0 or 1), side, plane (+1 left, −1 right), index in its fan (0 nearest the tower).
    pub tower: usize,
    pub side: CableSide,
    pub plane: i8,
    pub index: usize,
    /// Deck anchorage node and tower anchorage node.
    pub deck_node: usize,
    pub tower_node: usize,
    /// Chord length (m), area (m²), dead-load tension (N), mass per length (kg/m).
    pub length: f64,
    pub area: f64,
    pub tension: f64,
    pub mass_per_length: f64,
}

/// A generated cable-stayed bridge: the FE model and what the generator knows about it.
#[derive(Debug, Clone)]
pub struct CableStayed {
    pub model: FeModel,
    pub cables: Vec<CableInfo>,
    /// X of the two towers and of the piers (m).
    pub towers_x: [f64; 2],
    pub piers_x: Vec<f64>,
    /// The top node of each tower column.
    pub tower_top_nodes: [usize; 2],
}

/// Result of the linear dead-load check: deck weight, tower and cable weight and the cable forces
/// (equal and opposite at the two ends of each cable) on the structure.
#[derive(Debug, Clone)]
pub struct DeadLoadCheck {
    /// Largest vertical deck displacement magnitude (m), where (X, m) and its sign (up positive).
    pub max_deck_displacement: f64,
    pub at_x: f64,
    pub uz_at_max: f64,
    /// Largest in the main span only (m).
    pub max_main_span_displacement: f64,
    /// Longitudinal displacement of the tower tops (m).
    pub tower_top_ux: [f64; 2],
    /// Main span length (m), for L/n statements.
    pub main_span: f64,
}

fn positive(v: f64, key: &str) -> Result<()> {
    spine::positive("cable_stayed", key, v)
}

impl CableStayedConfig {
    fn validate(&self) -> Result<()> {
        let s = &self.spans;
        if s.len() < 3 || s.len() % 2 == 0 {
            bail!("bridge.cable_stayed.spans needs an odd number (≥ 3) of spans with the main span in the middle, got {}", s.len());
        }
        for (i, &l) in s.iter().enumerate() {
            positive(l, &format!("spans[{i}]"))?;
            let m = s[s.len() - 1 - i];
            if (l - m).abs() > 1e-9 * l.max(m) {
                bail!("bridge.cable_stayed.spans must be symmetric: spans[{i}] = {l} but its mirror is {m}");
            }
        }
        positive(self.element_length, "element_length")?;
        positive(self.tower_element_length, "tower_element_length")?;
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
            ("deck.bearing_y", d.bearing_y),
        ] {
            positive(v, k)?;
        }
        if d.superimposed_mass_per_length < 0.0 {
            bail!("bridge.cable_stayed.deck.superimposed_mass_per_length must be ≥ 0");
        }
        let t = &self.tower;
        for (k, v) in [
            ("tower.e", t.e),
            ("tower.density", t.density),
            ("tower.base_y", t.base_y),
            ("tower.anchor_spacing_z", t.anchor_spacing_z),
            ("tower.anchor_y", t.anchor_y),
        ] {
            positive(v, k)?;
        }
        if !(t.poisson >= 0.0 && t.poisson < 0.5) {
            bail!("bridge.cable_stayed.tower.poisson must be in [0, 0.5)");
        }
        t.leg.check("bridge.cable_stayed.tower.leg")?;
        t.column.check("bridge.cable_stayed.tower.column")?;
        t.crossbeam.check("bridge.cable_stayed.tower.crossbeam")?;
        let c = &self.cables;
        if c.per_fan < 2 {
            bail!("bridge.cable_stayed.cables.per_fan must be at least 2");
        }
        let lowest = t.anchor_top_z - (c.per_fan - 1) as f64 * t.anchor_spacing_z;
        if !(t.base_z < t.crossbeam_z
            && t.crossbeam_z < 0.0
            && 0.0 < t.junction_z
            && t.junction_z < lowest
            && t.anchor_top_z < t.top_z)
        {
            bail!("bridge.cable_stayed.tower: need base_z < crossbeam_z < 0 (deck) < junction_z < lowest anchorage ({lowest:.2}) ≤ anchor_top_z < top_z");
        }
        let leg_y_deck = t.base_y * t.junction_z / (t.junction_z - t.base_z);
        if leg_y_deck <= d.cable_plane_y.max(d.bearing_y) {
            bail!("bridge.cable_stayed.tower: the legs pass the deck at Y = ±{leg_y_deck:.2} m, inside the deck (cable planes at ±{})", d.cable_plane_y);
        }
        for (k, v) in [
            ("cables.e", c.e),
            ("cables.fpu", c.fpu),
            ("cables.stress_ratio", c.stress_ratio),
            ("cables.min_area", c.min_area),
            ("cables.density", c.density),
            ("cables.sheath_factor", c.sheath_factor),
            ("cables.main_first", c.main_first),
            ("cables.side_first", c.side_first),
        ] {
            positive(v, k)?;
        }
        if c.main_mid_gap < 0.0 || c.side_end < 0.0 {
            bail!("bridge.cable_stayed.cables.main_mid_gap and side_end must be ≥ 0");
        }
        let (side, half) = self.side_and_half_main();
        if self.main_spacing() <= 0.0 || c.main_first + c.main_mid_gap / 2.0 >= half {
            bail!(
                "bridge.cable_stayed.cables: main-span anchorages do not fit in the half main span"
            );
        }
        if self.side_spacing() <= 0.0 || c.side_first + c.side_end >= side {
            bail!("bridge.cable_stayed.cables: side-span anchorages do not fit in the side span");
        }
        Ok(())
    }

    /// Length from the deck start to the first tower, and half the main span (m).
    fn side_and_half_main(&self) -> (f64, f64) {
        let n = self.spans.len();
        let side: f64 = self.spans[..n / 2].iter().sum();
        (side, self.spans[n / 2] / 2.0)
    }

    /// Spacing of the main-span deck anchorages (m).
    pub fn main_spacing(&self) -> f64 {
        let c = &self.cables;
        let (_, half) = self.side_and_half_main();
        (half - c.main_first - c.main_mid_gap / 2.0) / (c.per_fan - 1) as f64
    }

    /// Spacing of the side-span deck anchorages (m).
    pub fn side_spacing(&self) -> f64 {
        let c = &self.cables;
        let (side, _) = self.side_and_half_main();
        (side - c.side_first - c.side_end) / (c.per_fan - 1) as f64
    }

    /// Total deck mass per length (kg/m).
    pub fn deck_mass_per_length(&self) -> f64 {
        self.deck.steel_mass_per_length + self.deck.superimposed_mass_per_length
    }

    /// Default response points: A mid-span of the second span (a 100 m span for Sutong), B of
    /// the span next to the main span (300 m), C of the main span (1088 m); labels "100m", ….
    pub fn response_points(&self) -> Vec<ResponsePoint> {
        let n = self.spans.len();
        let mid = |k: usize| self.spans[..k].iter().sum::<f64>() + self.spans[k] / 2.0;
        let label = |k: usize| format!("{}m", self.spans[k]);
        let a = if n >= 5 { 1 } else { 0 };
        let mut pts = vec![];
        let mut push = |name: &str, k: usize| {
            if !pts.iter().any(|p: &ResponsePoint| p.x == mid(k)) {
                pts.push(ResponsePoint {
                    name: name.into(),
                    span: label(k),
                    x: mid(k),
                    span_length: Some(self.spans[k]),
                    quantity: Vec::new(),
                });
            }
        };
        push("A", a);
        push("B", n / 2 - 1);
        push("C", n / 2);
        pts
    }

    /// The FE model.
    pub fn fe_model(&self) -> Result<FeModel> {
        Ok(self.build()?.model)
    }

    /// Builds the model with its cable table.
    pub fn build(&self) -> Result<CableStayed> {
        self.validate()?;
        let d = &self.deck;
        let t = &self.tower;
        let c = &self.cables;
        let total: f64 = self.spans.iter().sum();
        let centre = total / 2.0;
        let (side, half) = self.side_and_half_main();
        let towers_x = [side, total - side];
        let n = c.per_fan;
        let (sm, ss) = (self.main_spacing(), self.side_spacing());
        // deck anchorage distances from the tower (index 0 nearest)
        let main_d: Vec<f64> = (0..n).map(|k| c.main_first + k as f64 * sm).collect();
        let side_d: Vec<f64> = (0..n).map(|k| c.side_first + k as f64 * ss).collect();
        // piers: every span end that is not a tower
        let mut ends = vec![0.0];
        for l in &self.spans {
            ends.push(ends.last().unwrap() + l);
        }
        let piers_x: Vec<f64> = ends
            .iter()
            .copied()
            .filter(|x| towers_x.iter().all(|t| (t - x).abs() > 1e-6))
            .collect();

        // key points of the left half, mirrored, so the deck mesh is symmetric about the centre
        let mut keys: Vec<f64> = vec![0.0, centre, side];
        keys.extend(piers_x.iter().filter(|&&x| x < centre));
        keys.extend(main_d.iter().map(|dd| side + dd));
        keys.extend(side_d.iter().map(|dd| side - dd));
        keys.retain(|&x| x <= centre + 1e-9);
        let all = spine::mirrored(
            &spine::subdivide(&spine::sorted_keys(keys), self.element_length),
            total,
        );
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
        let mut model = spine::spine_model(&all, deck_section);
        let deck_node = |x: f64| spine::station(&all, x);
        for &x in &piers_x {
            model
                .supports
                .push((deck_node(x)?, [false, true, true, true, false, false]));
        }

        // towers
        let gt = t.e / (2.0 * (1.0 + t.poisson));
        let leg_s = t.leg.section(t.e, gt, t.density);
        let col_s = t.column.section(t.e, gt, t.density);
        let cb_s = t.crossbeam.section(t.e, gt, t.density);
        let along_x = Some([1.0, 0.0, 0.0]);
        let h = self.tower_element_length;
        let anchors_z: Vec<f64> = (0..n)
            .map(|k| t.anchor_top_z - (n - 1 - k) as f64 * t.anchor_spacing_z)
            .collect();
        let mut tower_top_nodes = [0; 2];
        let mut tower_anchor: Vec<Vec<[usize; 2]>> = vec![]; // [tower][k] -> [left, right] arm nodes
        let mut cables = vec![];
        for (ti, &xt) in towers_x.iter().enumerate() {
            let add = |m: &mut FeModel, p: [f64; 3]| {
                m.nodes.push(p);
                m.nodes.len() - 1
            };
            // legs: base → junction, with a node at the cross-beam
            let junction = add(&mut model, [xt, 0.0, t.junction_z]);
            let frac_cb = (t.crossbeam_z - t.base_z) / (t.junction_z - t.base_z);
            let mut cb_nodes = [0usize; 2];
            for (li, sy) in [1.0, -1.0].into_iter().enumerate() {
                let p0 = [xt, sy * t.base_y, t.base_z];
                let p1 = [xt, 0.0, t.junction_z];
                let at = |f: f64| [xt, p0[1] + f * (p1[1] - p0[1]), p0[2] + f * (p1[2] - p0[2])];
                let len = norm([0.0, p1[1] - p0[1], p1[2] - p0[2]]);
                let base = add(&mut model, p0);
                model.supports.push((base, [true; 6]));
                let mut prev = base;
                for (f0, f1, is_last) in [(0.0, frac_cb, false), (frac_cb, 1.0, true)] {
                    let ne = ((f1 - f0) * len / h - 1e-9).ceil().max(1.0) as usize;
                    for e in 1..=ne {
                        let f = f0 + (f1 - f0) * e as f64 / ne as f64;
                        let node = if is_last && e == ne {
                            junction
                        } else {
                            add(&mut model, at(f))
                        };
                        model.elements.push(Element::Beam {
                            nodes: [prev, node],
                            section: leg_s,
                            orientation: along_x,
                        });
                        prev = node;
                    }
                    if !is_last {
                        cb_nodes[li] = prev;
                    }
                }
            }
            // cross-beam from the left leg to the right leg, nodes at the bearings
            let y_leg = model.nodes[cb_nodes[0]][1];
            let ys = [y_leg, d.bearing_y, -d.bearing_y, -y_leg];
            let mut prev = cb_nodes[0];
            let mut bearings = vec![];
            for w in ys.windows(2) {
                let ne = ((w[0] - w[1]) / h - 1e-9).ceil().max(1.0) as usize;
                for e in 1..=ne {
                    let node = if w[1] == -y_leg && e == ne {
                        cb_nodes[1]
                    } else {
                        add(
                            &mut model,
                            [
                                xt,
                                w[0] + (w[1] - w[0]) * e as f64 / ne as f64,
                                t.crossbeam_z,
                            ],
                        )
                    };
                    model.elements.push(Element::Beam {
                        nodes: [prev, node],
                        section: cb_s,
                        orientation: None,
                    });
                    prev = node;
                }
                if w[1].abs() == d.bearing_y {
                    bearings.push(prev);
                }
            }
            let spine = deck_node(xt)?;
            for b in bearings {
                let mut dofs = [false; 6];
                dofs[2] = true;
                dofs[1] = self.lateral_bearings_at_towers;
                model.links.push(Link {
                    master: spine,
                    slave: b,
                    dofs,
                });
            }
            // column: junction → top, nodes at every anchorage level
            let mut zs = vec![t.junction_z];
            zs.extend(anchors_z.iter());
            zs.push(t.top_z);
            let mut prev = junction;
            let mut arms = vec![[0usize; 2]; n];
            for (k, w) in zs.windows(2).enumerate() {
                let ne = ((w[1] - w[0]) / h - 1e-9).ceil().max(1.0) as usize;
                for e in 1..=ne {
                    let z = w[0] + (w[1] - w[0]) * e as f64 / ne as f64;
                    let node = add(&mut model, [xt, 0.0, z]);
                    model.elements.push(Element::Beam {
                        nodes: [prev, node],
                        section: col_s,
                        orientation: along_x,
                    });
                    prev = node;
                }
                if k < n {
                    for (pi, sy) in [1.0, -1.0].into_iter().enumerate() {
                        let arm = add(&mut model, [xt, sy * t.anchor_y, anchors_z[k]]);
                        model.links.push(Link {
                            master: prev,
                            slave: arm,
                            dofs: [true; 6],
                        });
                        arms[k][pi] = arm;
                    }
                }
            }
            tower_top_nodes[ti] = prev;
            tower_anchor.push(arms);
        }

        // cables: main-span cables first (their forces fix the side-span ones)
        let mu_g = self.deck_mass_per_length() * GRAVITY;
        let sigma = c.stress_ratio * c.fpu;
        let w_per_area = c.density * c.sheath_factor * GRAVITY; // N/m per m² of area
        for (ti, &xt) in towers_x.iter().enumerate() {
            // direction from the tower into the main span and into the side span
            let (dir_main, dir_side) = if ti == 0 { (1.0, -1.0) } else { (-1.0, 1.0) };
            for (pi, sy) in [1i8, -1i8].into_iter().enumerate() {
                for k in 0..n {
                    let tn = tower_anchor[ti][k][pi];
                    let pt = model.nodes[tn];
                    // main-span cable: tributary deck length
                    let lo = if k == 0 {
                        main_d[0] / 2.0
                    } else {
                        0.5 * (main_d[k - 1] + main_d[k])
                    };
                    let hi = if k + 1 == n {
                        half
                    } else {
                        0.5 * (main_d[k] + main_d[k + 1])
                    };
                    let w_trib = mu_g * (hi - lo) / 2.0; // per plane
                    let pm = [xt + dir_main * main_d[k], sy as f64 * d.cable_plane_y, 0.0];
                    let chord = [pt[0] - pm[0], pt[1] - pm[1], pt[2] - pm[2]];
                    let len = norm(chord);
                    let sin = chord[2] / len;
                    let mut tension = w_trib / sin;
                    let mut area = c.min_area;
                    for _ in 0..50 {
                        area = (tension / sigma).max(c.min_area);
                        let next = (w_trib + 0.5 * w_per_area * area * len) / sin;
                        if (next - tension).abs() < 1e-10 * next {
                            tension = next;
                            break;
                        }
                        tension = next;
                    }
                    let h_force = tension * chord[0].abs() / len;
                    // side-span cable at the same tower level: the same horizontal force
                    let ps = [xt + dir_side * side_d[k], sy as f64 * d.cable_plane_y, 0.0];
                    let chord_s = [pt[0] - ps[0], pt[1] - ps[1], pt[2] - ps[2]];
                    let len_s = norm(chord_s);
                    let tension_s = h_force * len_s / chord_s[0].abs();
                    let area_s = (tension_s / sigma).max(c.min_area);
                    for (side_kind, p, l, tn_, a) in [
                        (CableSide::Main, pm, len, tension, area),
                        (CableSide::Side, ps, len_s, tension_s, area_s),
                    ] {
                        let spine = deck_node(p[0])?;
                        model.nodes.push(p);
                        let dn = model.nodes.len() - 1;
                        model.links.push(Link {
                            master: spine,
                            slave: dn,
                            dofs: [true; 6],
                        });
                        let mpl = c.density * c.sheath_factor * a;
                        model.elements.push(Element::Truss {
                            nodes: [dn, tn],
                            e: c.e,
                            a,
                            mass_per_length: mpl,
                            tension: tn_,
                            ernst: true,
                        });
                        cables.push(CableInfo {
                            tower: ti,
                            side: side_kind,
                            plane: sy,
                            index: k,
                            deck_node: dn,
                            tower_node: tn,
                            length: l,
                            area: a,
                            tension: tn_,
                            mass_per_length: mpl,
                        });
                    }
                }
            }
        }
        Ok(CableStayed {
            model,
            cables,
            towers_x,
            piers_x,
            tower_top_nodes,
        })
    }
}

impl CableStayed {
    /// Nodal dead loads (full DOF vector): the weight of every beam and cable and the dead-load
    /// cable tensions as equal and opposite forces at the two ends of each cable
    /// (`FeModel::dead_loads`).
    pub fn dead_loads(&self) -> Vec<f64> {
        self.model.dead_loads()
    }

    /// Linear static solution of the dead loads (full DOF displacements).
    pub fn dead_load_displacements(&self) -> Result<Vec<f64>> {
        self.model.static_displacements(&self.model.dead_loads())
    }

    /// The dead-load levelness check.
    pub fn dead_load_check(&self) -> Result<DeadLoadCheck> {
        let u = self.dead_load_displacements()?;
        let m = &self.model;
        let (mut best, mut at, mut uz, mut main) = (0.0f64, 0.0, 0.0, 0.0f64);
        for &i in &m.deck {
            let w = u[6 * i + 2];
            let x = m.nodes[i][0];
            if w.abs() > best {
                best = w.abs();
                at = x;
                uz = w;
            }
            if x > self.towers_x[0] && x < self.towers_x[1] {
                main = main.max(w.abs());
            }
        }
        Ok(DeadLoadCheck {
            max_deck_displacement: best,
            at_x: at,
            uz_at_max: uz,
            max_main_span_displacement: main,
            tower_top_ux: self.tower_top_nodes.map(|t| u[6 * t]),
            main_span: self.towers_x[1] - self.towers_x[0],
        })
    }
}

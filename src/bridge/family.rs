//! Bridge families (`[bridge.family]`): girders whose cross-section follows from the span by
//! documented rules, so that a sweep over the span length is a sweep over physical bridges.
//!
//! A family member is a girder of 1, 2 or 3 spans (simply supported or continuous) with one
//! prismatic spine-beam section, built by the girder generator (`config::girder`). The section is
//! proportioned from the governing (longest) span L and the deck width B by the rules below; all
//! of them are rules of thumb of practice, not a design (no stress, fatigue or deflection check).
//! Sources are named at each constant; docs/calibration.md collects them.
//!
//! - **Depth** h = ratio · L (AASHTO LRFD Table 2.5.2.6.3-1, traditional minimum depths of
//!   constant-depth superstructures): cast-in-place prestressed concrete box 0.045 L simple /
//!   0.040 L continuous; overall depth of a steel–concrete composite I-girder 0.040 L / 0.032 L.
//! - **Concrete box** (`concrete_box`): multi-cell box, top slab 0.25 m over the full width B,
//!   cantilevers of min(0.25 B, 3 m), bottom slab 0.20 m, vertical webs 0.40 m thick at most 5 m
//!   apart (AASHTO LRFD minimum thicknesses of cast-in-place boxes are 0.18 m top, 0.14 m bottom,
//!   0.30 m webs with ducts). C50 concrete, E = 34.5 GPa, ν = 0.2, 2500 kg/m³.
//! - **Composite** (`composite`): concrete slab 0.25 m over B on n_g steel I-girders at most
//!   3.5 m apart (overhangs min(1.2 m, 0.1 B)); steel depth D = h − 0.25 m; top flange
//!   b = max(0.40 m, D/6), t = max(20 mm, b/24) (AASHTO LRFD 6.10.2.2: b_f ≥ D/6, b_f/2t_f ≤ 12);
//!   web t_w = max(12 mm, D_w/150) (6.10.2.1.1: D/t_w ≤ 150); bottom flange from the flange-area
//!   formula A_f = M/(f_a·d) − A_w/6 with the allowable stress f_a = 0.55 f_y, f_y = 345 MPa
//!   (AASHTO Standard Specifications 10.32.1), lever arm d from the bottom flange to the slab
//!   mid-plane, M the girder's share of the dead load and of the JTG D60-2015 §4.3.1 lane load
//!   (q_k = 10.5 kN/m, P_k = 2(L + 130) kN in [270, 360] kN, lateral reduction of Table 4.3.1-4),
//!   ×0.8 for continuous girders; b_f/t_f = 20. Steel E = 206 GPa, ν = 0.3, 7850 kg/m³; the slab
//!   enters transformed by E_c/E_s. Torsion: Saint-Venant constants of the slab and plates plus
//!   the girders' differential bending as an equivalent constant (E/G)·I_w·(π/L)², I_w = (I_y/n_g)·Σ y_i²,
//!   which gives the first torsional frequency of a fork-supported span with warping stiffness.
//! - **Superimposed dead load** (both): 0.08 m asphalt (2400 kg/m³) over B − 1 m and two concrete
//!   barriers of 0.35 m² (2500 kg/m³) at the edges; mass and rotary inertia only.
//! - **User rule** (`user`): a table of section properties against span (`[bridge.family.rule]`),
//!   interpolated linearly in the span.
//!
//! Section properties of the rectangles (transformed to the reference modulus): A, the vertical
//! centroid, I_y (vertical bending), I_z (lateral bending), mass per length and polar mass moment
//! of inertia about the centroid. The box's torsion constant is Bredt's for the outer cell.

use std::f64::consts::PI;

use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};

use super::config::{girder, midspan_points, GirderConfig, SectionConfig};
use super::modal::ResponsePoint;
use super::model::FeModel;
use crate::shared::GRAVITY as G;

/// C50 concrete (JTG 3362-2018 Table 3.1.5), Pa.
pub const E_CONCRETE: f64 = 3.45e10;
/// Poisson's ratio of concrete.
pub const NU_CONCRETE: f64 = 0.2;
/// Reinforced/prestressed concrete density (kg/m³; JTG D60 Table 4.2.1 gives 25–26 kN/m³).
pub const RHO_CONCRETE: f64 = 2500.0;
/// Structural steel (Q345 / Grade 50), Pa.
pub const E_STEEL: f64 = 2.06e11;
pub const NU_STEEL: f64 = 0.3;
pub const RHO_STEEL: f64 = 7850.0;
/// Yield stress of the girder steel (Pa) and the allowable bending stress 0.55 f_y.
pub const FY_STEEL: f64 = 345e6;
pub const ALLOWABLE_STRESS_RATIO: f64 = 0.55;
/// Lane width (m) used for the default deck width, and the barrier width (m) at each edge.
pub const LANE_WIDTH: f64 = 3.75;
pub const BARRIER_WIDTH: f64 = 0.5;

/// Section family of `[bridge.family]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FamilyKind {
    /// Cast-in-place prestressed concrete multi-cell box.
    ConcreteBox,
    /// Steel I-girders with a composite concrete slab.
    Composite,
    /// Section properties from the table `[bridge.family.rule]`.
    User,
}

impl FamilyKind {
    /// Depth/span ratio h/L (AASHTO LRFD Table 2.5.2.6.3-1) for a simple or continuous girder.
    pub fn depth_ratio(self, continuous: bool) -> Option<f64> {
        match (self, continuous) {
            (FamilyKind::ConcreteBox, false) => Some(0.045),
            (FamilyKind::ConcreteBox, true) => Some(0.040),
            (FamilyKind::Composite, false) => Some(0.040),
            (FamilyKind::Composite, true) => Some(0.032),
            (FamilyKind::User, _) => None,
        }
    }
}

/// A user's section rule: properties at listed spans, interpolated linearly in the span. Keys as
/// in `[bridge.girder.section]`; `e` and `g` are single values, the others lists as long as `span`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UserRule {
    /// Governing span lengths (m), increasing.
    pub span: Vec<f64>,
    /// Young's modulus (Pa) and shear modulus (Pa, default e/2.6).
    pub e: f64,
    pub g: Option<f64>,
    /// Area (m²), vertical-bending second moment (m⁴), mass per length (kg/m).
    pub a: Vec<f64>,
    pub iy: Vec<f64>,
    pub mass_per_length: Vec<f64>,
    /// Optional: lateral second moment, torsion constant (m⁴), polar mass inertia (kg·m²/m).
    pub iz: Option<Vec<f64>>,
    pub j: Option<Vec<f64>>,
    pub mass_inertia_per_length: Option<Vec<f64>>,
}

/// The `[bridge.family]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FamilyConfig {
    pub kind: FamilyKind,
    /// Governing span L (m); with `n_spans` the spans are [L], [L, L] or [r·L, L, r·L].
    pub span: Option<f64>,
    /// Number of spans with `span` (1, 2 or 3; default 1).
    pub n_spans: Option<usize>,
    /// Side-span ratio r of a 3-span girder (default 0.8, a common proportion that balances the
    /// span moments; a rule of thumb).
    pub side_ratio: Option<f64>,
    /// Explicit span lengths (m) instead of `span`/`n_spans`.
    pub spans: Option<Vec<f64>>,
    /// Deck width B (m); default 2·max|lane Y| + one lane width (3.75 m) + two barriers (0.5 m).
    pub width: Option<f64>,
    /// Depth/span ratio h/L overriding the family's rule.
    pub depth_ratio: Option<f64>,
    /// Beam elements per span (default 20).
    pub elements_per_span: Option<usize>,
    /// The section table of `kind = "user"`.
    pub rule: Option<UserRule>,
}

/// The section of a family member and the quantities it was proportioned from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FamilySection {
    /// The spine-beam section (SI).
    pub section: SectionConfig,
    /// Governing span L (m), deck width B (m), depth h (m; NaN for a user rule).
    pub span_m: f64,
    pub width_m: f64,
    pub depth_m: f64,
    /// Webs (box) or girders (composite); 0 for a user rule.
    pub n_webs: usize,
    /// Structural steel mass per length (kg/m; composite only, else 0).
    pub steel_mass_per_length: f64,
    /// Height of the transformed section's centroid above its bottom fibre (m; NaN for a user
    /// rule).
    pub centroid_height_m: f64,
    /// Closed-form first vertical bending frequency of a simply supported span L with this
    /// section, (π/2L²)·√(EI/m) (Hz); for continuous girders a reference only.
    pub f1_simple_hz: f64,
}

impl FamilyConfig {
    /// The span lengths (m).
    pub fn span_lengths(&self) -> Result<Vec<f64>> {
        let spans = match (&self.spans, self.span) {
            (Some(_), Some(_)) => {
                bail!("bridge.family: give `span` (with `n_spans`) or `spans`, not both")
            }
            (Some(s), None) => {
                if self.n_spans.is_some() || self.side_ratio.is_some() {
                    bail!("bridge.family: `n_spans` and `side_ratio` go with `span`, not with `spans`");
                }
                s.clone()
            }
            (None, Some(l)) => {
                let r = self.side_ratio.unwrap_or(0.8);
                if !(r > 0.0 && r.is_finite()) {
                    bail!("bridge.family.side_ratio must be positive, got {r}");
                }
                match self.n_spans.unwrap_or(1) {
                    1 => vec![l],
                    2 => vec![l, l],
                    3 => vec![r * l, l, r * l],
                    n => bail!("bridge.family.n_spans must be 1, 2 or 3, got {n} (give `spans` for other layouts)"),
                }
            }
            (None, None) => bail!(
                "bridge.family needs the span length: `span = 40.0` (m), or `spans = [30.0, 40.0, 30.0]`"
            ),
        };
        if spans.is_empty() {
            bail!("bridge.family.spans is empty: give the span lengths in m");
        }
        for (i, &l) in spans.iter().enumerate() {
            if !(l > 0.0 && l.is_finite()) {
                bail!(
                    "bridge.family span {} must be a positive length in m, got {l}",
                    i + 1
                );
            }
        }
        Ok(spans)
    }

    /// Deck width (m): given, or from the lanes.
    pub fn deck_width(&self, lanes: &[f64]) -> Result<f64> {
        let b = match self.width {
            Some(b) => b,
            None => {
                let y = lanes.iter().fold(0.0f64, |m, y| m.max(y.abs()));
                2.0 * y + LANE_WIDTH + 2.0 * BARRIER_WIDTH
            }
        };
        if !(b > 2.0 * BARRIER_WIDTH + 1.0 && b.is_finite()) {
            bail!("bridge.family.width must exceed 2 m (carriageway plus barriers), got {b}");
        }
        if let Some(y) = lanes.iter().find(|y| y.abs() > b / 2.0) {
            bail!("bridge.lanes: a lane at Y = {y} m lies outside the {b} m wide deck of bridge.family (set bridge.family.width)");
        }
        Ok(b)
    }

    /// The section of this family member for a deck with lanes at `lanes` (Y, m).
    pub fn section(&self, lanes: &[f64]) -> Result<FamilySection> {
        let spans = self.span_lengths()?;
        let l = spans.iter().cloned().fold(0.0, f64::max);
        let continuous = spans.len() > 1;
        let b = self.deck_width(lanes)?;
        let n_lanes = lanes.len().max(1);
        if self.kind != FamilyKind::User && self.rule.is_some() {
            bail!("bridge.family.rule is only used with kind = \"user\"");
        }
        let ratio = match (self.depth_ratio, self.kind.depth_ratio(continuous)) {
            (Some(r), _) if self.kind == FamilyKind::User => {
                bail!("bridge.family.depth_ratio = {r} has no meaning with kind = \"user\" (the rule table gives the section)")
            }
            (Some(r), _) if !(r > 0.0 && r < 0.5) => {
                bail!("bridge.family.depth_ratio (h/L) must be in (0, 0.5), got {r}")
            }
            (Some(r), _) => r,
            (None, Some(r)) => r,
            (None, None) => f64::NAN,
        };
        let h = ratio * l;
        let s = match self.kind {
            FamilyKind::ConcreteBox => concrete_box(l, b, h)?,
            FamilyKind::Composite => composite(l, b, h, continuous, n_lanes)?,
            FamilyKind::User => {
                let rule = self.rule.as_ref().ok_or_else(|| {
                    anyhow::anyhow!("bridge.family: kind = \"user\" needs a [bridge.family.rule] table (span, e, a, iy, mass_per_length)")
                })?;
                user_section(rule, l, b)?
            }
        };
        Ok(s)
    }

    /// The girder this family member is.
    pub fn girder(&self, lanes: &[f64]) -> Result<GirderConfig> {
        let s = self.section(lanes)?;
        Ok(GirderConfig {
            spans: self.span_lengths()?,
            elements_per_span: Some(self.elements_per_span.unwrap_or(20)),
            element_length: None,
            section: s.section,
            planar: false,
        })
    }

    /// The FE model (the girder generator on the family's section).
    pub fn fe_model(&self, lanes: &[f64]) -> Result<FeModel> {
        girder(&self.girder(lanes)?)
    }

    /// Mid-span response points `mid1`, `mid2`, … (spans "1", "2", …), as for a girder.
    pub fn response_points(&self) -> Vec<ResponsePoint> {
        self.span_lengths()
            .map(|s| midspan_points(&s))
            .unwrap_or_default()
    }
}

/// A rectangle of a cross-section: width `b` along Y, height `h` along Z, centre (y, z) (m);
/// modulus `e` (Pa; 0 for non-structural mass) and density `rho` (kg/m³).
#[derive(Debug, Clone, Copy)]
struct Rect {
    b: f64,
    h: f64,
    y: f64,
    z: f64,
    e: f64,
    rho: f64,
}

/// Elastic properties transformed to `e_ref` (about the transformed centroid), and the mass
/// properties (about the same point), of a set of rectangles.
struct Props {
    a: f64,
    z_c: f64,
    iy: f64,
    iz: f64,
    mass: f64,
    mass_inertia: f64,
}

fn properties(rects: &[Rect], e_ref: f64) -> Props {
    let n = |r: &Rect| r.e / e_ref;
    let area = |r: &Rect| r.b * r.h;
    let a: f64 = rects.iter().map(|r| n(r) * area(r)).sum();
    let z_c = rects.iter().map(|r| n(r) * area(r) * r.z).sum::<f64>() / a;
    let iy = rects
        .iter()
        .map(|r| n(r) * (r.b * r.h.powi(3) / 12.0 + area(r) * (r.z - z_c).powi(2)))
        .sum();
    let iz = rects
        .iter()
        .map(|r| n(r) * (r.h * r.b.powi(3) / 12.0 + area(r) * r.y * r.y))
        .sum();
    let mass = rects.iter().map(|r| r.rho * area(r)).sum();
    let mass_inertia = rects
        .iter()
        .map(|r| {
            r.rho * area(r) * ((r.b * r.b + r.h * r.h) / 12.0 + r.y * r.y + (r.z - z_c).powi(2))
        })
        .sum();
    Props {
        a,
        z_c,
        iy,
        iz,
        mass,
        mass_inertia,
    }
}

/// Asphalt surfacing (0.08 m, 2400 kg/m³, over B − 1 m) and two 0.35 m² concrete barriers on top
/// of a deck whose top surface is at `z_top`: non-structural rectangles.
fn superimposed(b: f64, z_top: f64) -> [Rect; 3] {
    let surf = Rect {
        b: b - 2.0 * BARRIER_WIDTH,
        h: 0.08,
        y: 0.0,
        z: z_top + 0.04,
        e: 0.0,
        rho: 2400.0,
    };
    let barrier = |side: f64| Rect {
        b: BARRIER_WIDTH,
        h: 0.70,
        y: side * (b / 2.0 - BARRIER_WIDTH / 2.0),
        z: z_top + 0.35,
        e: 0.0,
        rho: RHO_CONCRETE,
    };
    [surf, barrier(1.0), barrier(-1.0)]
}

fn simple_frequency(l: f64, e: f64, iy: f64, mass: f64) -> f64 {
    PI / (2.0 * l * l) * (e * iy / mass).sqrt()
}

/// Concrete box rule: top slab, bottom slab, webs (see the module documentation).
fn concrete_box(l: f64, b: f64, h: f64) -> Result<FamilySection> {
    let (t_top, t_bot, t_web) = (0.25, 0.20, 0.40);
    if !(h >= t_top + t_bot + 0.30) {
        bail!("bridge.family: a concrete box of depth {h:.2} m (span {l} m) leaves no web between its slabs: the concrete_box rule needs h ≥ 0.75 m, i.e. spans ≥ 17 m simply supported (19 m continuous)");
    }
    let cant = (0.25 * b).min(3.0);
    let b_bot = b - 2.0 * cant;
    let n_webs = ((b_bot - t_web) / 5.0).ceil().max(1.0) as usize + 1;
    let web_h = h - t_top - t_bot;
    let mut rects = vec![
        Rect {
            b,
            h: t_top,
            y: 0.0,
            z: h - t_top / 2.0,
            e: E_CONCRETE,
            rho: RHO_CONCRETE,
        },
        Rect {
            b: b_bot,
            h: t_bot,
            y: 0.0,
            z: t_bot / 2.0,
            e: E_CONCRETE,
            rho: RHO_CONCRETE,
        },
    ];
    let y_out = b_bot / 2.0 - t_web / 2.0;
    for k in 0..n_webs {
        rects.push(Rect {
            b: t_web,
            h: web_h,
            y: -y_out + 2.0 * y_out * k as f64 / (n_webs - 1) as f64,
            z: t_bot + web_h / 2.0,
            e: E_CONCRETE,
            rho: RHO_CONCRETE,
        });
    }
    rects.extend(superimposed(b, h));
    let p = properties(&rects, E_CONCRETE);
    // Bredt: J = 4 A_m² / ∮ ds/t over the outer cell's wall centrelines
    let (w, d) = (2.0 * y_out, h - (t_top + t_bot) / 2.0);
    let j_cell = 4.0 * (w * d).powi(2) / (w / t_top + w / t_bot + 2.0 * d / t_web);
    let j_open = 2.0 * cant * t_top.powi(3) / 3.0;
    let g = E_CONCRETE / (2.0 * (1.0 + NU_CONCRETE));
    Ok(FamilySection {
        section: SectionConfig {
            e: E_CONCRETE,
            g: Some(g),
            a: p.a,
            iy: p.iy,
            iz: Some(p.iz),
            j: Some(j_cell + j_open),
            mass_per_length: p.mass,
            mass_inertia_per_length: Some(p.mass_inertia),
        },
        span_m: l,
        width_m: b,
        depth_m: h,
        n_webs,
        steel_mass_per_length: 0.0,
        centroid_height_m: p.z_c,
        f1_simple_hz: simple_frequency(l, E_CONCRETE, p.iy, p.mass),
    })
}

/// JTG D60-2015 Table 4.3.1-4: lateral (multi-lane) reduction factor for n loaded lanes.
pub fn jtg_lane_factor(n_lanes: usize) -> f64 {
    match n_lanes {
        0 | 1 => 1.20,
        2 => 1.00,
        3 => 0.78,
        4 => 0.67,
        5 => 0.60,
        6 => 0.55,
        7 => 0.52,
        _ => 0.50,
    }
}

/// Mid-span moment (N·m) of one JTG D60-2015 §4.3.1 lane load on a simple span L (m):
/// q_k L²/8 + P_k L/4, q_k = 10.5 kN/m, P_k = 2(L + 130) kN within [270, 360] kN.
pub fn jtg_lane_moment(l: f64) -> f64 {
    let pk = (2.0 * (l + 130.0)).clamp(270.0, 360.0) * 1e3;
    10.5e3 * l * l / 8.0 + pk * l / 4.0
}

/// Composite I-girder rule (see the module documentation).
fn composite(l: f64, b: f64, h: f64, continuous: bool, n_lanes: usize) -> Result<FamilySection> {
    let t_slab = 0.25;
    let d = h - t_slab;
    if !(d >= 0.5) {
        bail!("bridge.family: a composite girder of overall depth {h:.2} m (span {l} m) leaves {d:.2} m of steel: the composite rule needs ≥ 0.5 m, i.e. spans ≥ 19 m simply supported (24 m continuous)");
    }
    let overhang = (0.1 * b).min(1.2);
    let n_g = (((b - 2.0 * overhang) / 3.5).ceil() as usize + 1).max(2);
    let spacing = (b - 2.0 * overhang) / (n_g - 1) as f64;
    let b_tf = (d / 6.0).max(0.40);
    let t_tf = (b_tf / 24.0).max(0.020);
    // bottom flange from the flange-area formula, iterated on the steel self-weight
    let continuity = if continuous { 0.8 } else { 1.0 };
    let live = n_lanes as f64 * jtg_lane_factor(n_lanes) * jtg_lane_moment(l) / n_g as f64;
    let sdl: f64 = superimposed(b, 0.0).iter().map(|r| r.rho * r.b * r.h).sum();
    let deck_mass = (RHO_CONCRETE * t_slab * b + sdl) / n_g as f64;
    let f_a = ALLOWABLE_STRESS_RATIO * FY_STEEL;
    let (mut t_bf, mut b_bf, mut t_w) = (0.020, b_tf, 0.012);
    for _ in 0..20 {
        let d_w = d - t_tf - t_bf;
        t_w = (d_w / 150.0).max(0.012);
        let a_w = t_w * d_w;
        let steel = RHO_STEEL * (b_tf * t_tf + a_w + b_bf * t_bf);
        let m = continuity * ((deck_mass + steel) * G * l * l / 8.0 + live);
        let lever = h - t_slab / 2.0 - t_bf / 2.0;
        let a_bf = (m / (f_a * lever) - a_w / 6.0).max(b_tf * t_tf);
        t_bf = (a_bf / 20.0).sqrt().max(0.020);
        b_bf = a_bf / t_bf;
    }
    let d_w = d - t_tf - t_bf;
    let mut rects = vec![Rect {
        b,
        h: t_slab,
        y: 0.0,
        z: h - t_slab / 2.0,
        e: E_CONCRETE,
        rho: RHO_CONCRETE,
    }];
    let ys: Vec<f64> = (0..n_g)
        .map(|k| -(b / 2.0 - overhang) + spacing * k as f64)
        .collect();
    for &y in &ys {
        for (bw, hh, z) in [
            (b_bf, t_bf, t_bf / 2.0),
            (t_w, d_w, t_bf + d_w / 2.0),
            (b_tf, t_tf, d - t_tf / 2.0),
        ] {
            rects.push(Rect {
                b: bw,
                h: hh,
                y,
                z,
                e: E_STEEL,
                rho: RHO_STEEL,
            });
        }
    }
    let steel_mass = RHO_STEEL * n_g as f64 * (b_bf * t_bf + t_w * d_w + b_tf * t_tf);
    rects.extend(superimposed(b, h));
    let p = properties(&rects, E_STEEL);
    let (g_s, g_c) = (
        E_STEEL / (2.0 * (1.0 + NU_STEEL)),
        E_CONCRETE / (2.0 * (1.0 + NU_CONCRETE)),
    );
    let plates = n_g as f64 * (b_bf * t_bf.powi(3) + d_w * t_w.powi(3) + b_tf * t_tf.powi(3)) / 3.0;
    let j_sv = g_c / g_s * b * t_slab.powi(3) / 3.0 + plates;
    let i_w = p.iy / n_g as f64 * ys.iter().map(|y| y * y).sum::<f64>();
    let j = j_sv + E_STEEL / g_s * i_w * (PI / l).powi(2);
    Ok(FamilySection {
        section: SectionConfig {
            e: E_STEEL,
            g: Some(g_s),
            a: p.a,
            iy: p.iy,
            iz: Some(p.iz),
            j: Some(j),
            mass_per_length: p.mass,
            mass_inertia_per_length: Some(p.mass_inertia),
        },
        span_m: l,
        width_m: b,
        depth_m: h,
        n_webs: n_g,
        steel_mass_per_length: steel_mass,
        centroid_height_m: p.z_c,
        f1_simple_hz: simple_frequency(l, E_STEEL, p.iy, p.mass),
    })
}

/// Linear interpolation of a user rule at span `l`.
fn user_section(r: &UserRule, l: f64, b: f64) -> Result<FamilySection> {
    let n = r.span.len();
    if n < 2 {
        bail!("bridge.family.rule.span needs at least two spans to interpolate between, got {n}");
    }
    if r.span.windows(2).any(|w| !(w[1] > w[0])) || !(r.span[0] > 0.0) {
        bail!("bridge.family.rule.span must be positive and strictly increasing");
    }
    let lists: [(&str, Option<&Vec<f64>>); 6] = [
        ("a", Some(&r.a)),
        ("iy", Some(&r.iy)),
        ("mass_per_length", Some(&r.mass_per_length)),
        ("iz", r.iz.as_ref()),
        ("j", r.j.as_ref()),
        (
            "mass_inertia_per_length",
            r.mass_inertia_per_length.as_ref(),
        ),
    ];
    for (k, v) in &lists {
        if let Some(v) = v {
            if v.len() != n {
                bail!(
                    "bridge.family.rule.{k} has {} values but rule.span has {n}: give one per span",
                    v.len()
                );
            }
            if let Some(x) = v.iter().find(|x| !(**x > 0.0 && x.is_finite())) {
                bail!("bridge.family.rule.{k} must be positive, got {x}");
            }
        }
    }
    if !(r.e > 0.0 && r.e.is_finite()) {
        bail!(
            "bridge.family.rule.e must be a positive modulus in Pa, got {}",
            r.e
        );
    }
    let (lo, hi) = (r.span[0], r.span[n - 1]);
    if l < lo || l > hi {
        bail!("bridge.family: span {l} m is outside the rule's spans [{lo}, {hi}] m: extend bridge.family.rule.span");
    }
    let k = (0..n - 1).find(|&k| l <= r.span[k + 1]).unwrap_or(n - 2);
    let t = (l - r.span[k]) / (r.span[k + 1] - r.span[k]);
    let at = |v: &Vec<f64>| v[k] + t * (v[k + 1] - v[k]);
    let (iy, mass) = (at(&r.iy), at(&r.mass_per_length));
    Ok(FamilySection {
        section: SectionConfig {
            e: r.e,
            g: r.g,
            a: at(&r.a),
            iy,
            iz: r.iz.as_ref().map(at),
            j: r.j.as_ref().map(at),
            mass_per_length: mass,
            mass_inertia_per_length: r.mass_inertia_per_length.as_ref().map(at),
        },
        span_m: l,
        width_m: b,
        depth_m: f64::NAN,
        n_webs: 0,
        steel_mass_per_length: 0.0,
        centroid_height_m: f64::NAN,
        f1_simple_hz: simple_frequency(l, r.e, iy, mass),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn family(kind: FamilyKind, span: f64) -> FamilyConfig {
        FamilyConfig {
            kind,
            span: Some(span),
            n_spans: None,
            side_ratio: None,
            spans: None,
            width: Some(12.0),
            depth_ratio: None,
            elements_per_span: None,
            rule: None,
        }
    }

    /// Hand calculation of the 40 m simply supported box, B = 12 m: h = 1.8 m, cantilevers 3 m,
    /// bottom 6 m, three webs (0.4 × 1.35 m; the outer ones 5.6 m apart, so two cells of 2.8 m);
    /// slabs 12 × 0.25 and 6 × 0.20.
    #[test]
    fn concrete_box_matches_hand_values() {
        let s = family(FamilyKind::ConcreteBox, 40.0).section(&[]).unwrap();
        assert_eq!(s.n_webs, 3);
        assert!((s.depth_m - 1.8).abs() < 1e-12);
        let (a_t, a_b, a_w): (f64, f64, f64) = (3.0, 1.2, 3.0 * 0.4 * 1.35);
        let a = a_t + a_b + a_w;
        let zc = (a_t * 1.675 + a_b * 0.1 + a_w * 0.875) / a;
        let iy = 12.0 * 0.25f64.powi(3) / 12.0
            + a_t * (1.675 - zc).powi(2)
            + 6.0 * 0.2f64.powi(3) / 12.0
            + a_b * (0.1 - zc).powi(2)
            + 3.0 * 0.4 * 1.35f64.powi(3) / 12.0
            + a_w * (0.875 - zc).powi(2);
        let sdl = 0.08 * 11.0 * 2400.0 + 2.0 * 0.35 * 2500.0;
        assert!((s.section.a - a).abs() < 1e-12, "{}", s.section.a);
        assert!(
            (s.section.iy - iy).abs() < 1e-12 * iy,
            "{} {iy}",
            s.section.iy
        );
        assert!((s.section.mass_per_length - (a * 2500.0 + sdl)).abs() < 1e-9);
        // Bredt on the cell 5.6 m × 1.575 m
        let j = 4.0 * (5.6f64 * 1.575).powi(2) / (5.6 / 0.25 + 5.6 / 0.2 + 2.0 * 1.575 / 0.4)
            + 2.0 * 3.0 * 0.25f64.powi(3) / 3.0;
        assert!((s.section.j.unwrap() - j).abs() < 1e-12 * j);
    }

    /// The composite rule sizes the bottom flange for the allowable stress: the elastic
    /// bottom-fibre stress of the transformed section under the proportioning moment (the whole
    /// deck's dead load and the JTG lane loads of six lanes) is f_a = 0.55 f_y within the
    /// accuracy of the flange-area formula (its lever arm to the slab mid-plane ignores the
    /// web's and the slab's exact stress distribution).
    #[test]
    fn composite_section_follows_its_rules() {
        let mut last_steel = 0.0;
        for l in [20.0, 40.0, 80.0, 120.0] {
            let f = FamilyConfig {
                width: None,
                ..family(FamilyKind::Composite, l)
            };
            let lanes = [-9.375, -5.625, -1.875, 1.875, 5.625, 9.375];
            let s = f.section(&lanes).unwrap();
            assert!((s.width_m - 23.5).abs() < 1e-12);
            assert!((s.depth_m - 0.04 * l).abs() < 1e-12);
            assert_eq!(s.n_webs, 8, "girders at ≤ 3.5 m over 23.5 − 2.4 m");
            let m = s.section.mass_per_length * G * l * l / 8.0
                + 6.0 * jtg_lane_factor(6) * jtg_lane_moment(l);
            let sigma = m * s.centroid_height_m / s.section.iy;
            let ratio = sigma / (ALLOWABLE_STRESS_RATIO * FY_STEEL);
            assert!((ratio - 1.0).abs() < 0.2, "L = {l}: σ/f_a = {ratio}");
            assert!(s.steel_mass_per_length > last_steel);
            last_steel = s.steel_mass_per_length;
        }
    }

    #[test]
    fn spans_and_errors() {
        let mut f = family(FamilyKind::ConcreteBox, 50.0);
        f.n_spans = Some(3);
        assert_eq!(f.span_lengths().unwrap(), vec![40.0, 50.0, 40.0]);
        f.n_spans = Some(4);
        let e = f.span_lengths().unwrap_err().to_string();
        assert!(e.contains("n_spans"), "{e}");
        let short = family(FamilyKind::ConcreteBox, 12.0)
            .section(&[])
            .unwrap_err();
        assert!(short.to_string().contains("h ≥ 0.75 m"), "{short}");
        let user = family(FamilyKind::User, 30.0).section(&[]).unwrap_err();
        assert!(user.to_string().contains("[bridge.family.rule]"), "{user}");
    }

    #[test]
    fn user_rule_interpolates_and_checks_its_range() {
        let mut f = family(FamilyKind::User, 30.0);
        f.rule = Some(UserRule {
            span: vec![20.0, 40.0],
            e: 3.45e10,
            g: None,
            a: vec![6.0, 8.0],
            iy: vec![1.0, 5.0],
            mass_per_length: vec![20e3, 30e3],
            iz: None,
            j: None,
            mass_inertia_per_length: None,
        });
        let s = f.section(&[]).unwrap();
        assert_eq!(
            (s.section.a, s.section.iy, s.section.mass_per_length),
            (7.0, 3.0, 25e3)
        );
        f.span = Some(50.0);
        let e = f.section(&[]).unwrap_err().to_string();
        assert!(e.contains("outside the rule's spans [20, 40]"), "{e}");
    }
}

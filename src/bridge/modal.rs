//! The modal basis shared read-only by every simulation: ω, ζ, deck shapes and response shapes.
//!
//! Deck shapes are stored at deck stations (the deck-axis nodes) as vertical displacement w and
//! slope w' = dw/dX, lateral displacement v and slope v', and torsion θ (about X) per mode, and are
//! evaluated anywhere on the deck with the beam element's own shape functions: cubic Hermite for w
//! and v, linear for θ. The vertical displacement of the deck surface at (X, Y) is w(X) + Y·θ(X).
//!
//! Axes: X along the deck, Y lateral, Z up, right-handed; θ is the rotation about +X, so a positive
//! θ lifts the +Y edge. The response quantities: `displacement` −w (down positive), `moment`
//! EI·w″ (sagging positive), `lateral` v (+Y positive) and `torsion` θ (about +X, +Y edge up).

use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};

use super::eigen::Eigen;
use super::model::{Assembled, Element, FeModel};

/// A response quantity at a response point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Quantity {
    /// Vertical deflection, positive downward (m).
    Displacement,
    /// Vertical bending moment of the deck, sagging positive (N·m).
    Moment,
    /// Lateral displacement of the deck axis, positive along +Y (m).
    Lateral,
    /// Rotation of the deck about +X, positive when the +Y edge rises (rad).
    Torsion,
}

impl Quantity {
    pub fn as_str(self) -> &'static str {
        match self {
            Quantity::Displacement => "displacement",
            Quantity::Moment => "moment",
            Quantity::Lateral => "lateral",
            Quantity::Torsion => "torsion",
        }
    }

    /// SI unit of the quantity as written in the tables' `unit` column: `m`, `N·m` or `rad`.
    pub fn unit(self) -> &'static str {
        match self {
            Quantity::Displacement | Quantity::Lateral => "m",
            Quantity::Moment => "N·m",
            Quantity::Torsion => "rad",
        }
    }

    /// Every quantity, in the order a response point lists them by default and otherwise.
    pub const ALL: [Quantity; 4] = [
        Quantity::Displacement,
        Quantity::Moment,
        Quantity::Lateral,
        Quantity::Torsion,
    ];
}

/// `quantity = "lateral"` or `quantity = ["displacement", "torsion"]`: one name or a list.
fn one_or_many<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<Quantity>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum OneOrMany {
        One(String),
        Many(Vec<String>),
    }
    let names = match OneOrMany::deserialize(d).map_err(|_| {
        serde::de::Error::custom(
            "`quantity` must be a name or a list of names among \"displacement\", \"moment\", \"lateral\", \"torsion\"",
        )
    })? {
        OneOrMany::One(s) => vec![s],
        OneOrMany::Many(v) => v,
    };
    names
        .iter()
        .map(|n| {
            Quantity::ALL
                .into_iter()
                .find(|q| q.as_str() == n)
                .ok_or_else(|| {
                    serde::de::Error::custom(format!(
                        "unknown response quantity `{n}`: use \"displacement\", \"moment\", \"lateral\" or \"torsion\""
                    ))
                })
        })
        .collect()
}

/// A named point on the deck where responses are recorded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResponsePoint {
    /// Name used in the output tables (e.g. "A", "midspan_2").
    pub name: String,
    /// The span the point belongs to (label used to group statistics).
    #[serde(default)]
    pub span: String,
    /// Position along the deck axis (m).
    pub x: f64,
    /// Length of the span (m), for the design-code comparison (default: the girder span).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub span_length: Option<f64>,
    /// The quantities recorded here (`quantity = "lateral"` or a list; empty: displacement and
    /// moment).
    #[serde(
        default,
        deserialize_with = "one_or_many",
        skip_serializing_if = "Vec::is_empty"
    )]
    pub quantity: Vec<Quantity>,
}

impl ResponsePoint {
    /// The quantities this point records, in the order given (default: displacement, moment).
    pub fn quantities(&self) -> &[Quantity] {
        if self.quantity.is_empty() {
            &Quantity::ALL[..2]
        } else {
            &self.quantity
        }
    }
}

/// A response quantity as a linear combination of the modal coordinates: r = Σ values[n]·q_n.
#[derive(Debug, Clone, PartialEq)]
pub struct ResponseShape {
    pub point: String,
    pub span: String,
    pub x: f64,
    pub quantity: Quantity,
    pub values: Vec<f64>,
}

/// Per-mode damping model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "lowercase", tag = "type")]
pub enum Damping {
    /// The same ratio ζ for every mode.
    Constant { ratio: f64 },
    /// Rayleigh C = a₀M + a₁K fitted to ratios ζ_i, ζ_j at modes i and j (1-based), seed 000
    /// eq. 21–22: ζ_n = a₀/(2ω_n) + a₁ω_n/2.
    Rayleigh { modes: [usize; 2], ratios: [f64; 2] },
}

impl Default for Damping {
    fn default() -> Self {
        Damping::Constant { ratio: 0.0 }
    }
}

impl Damping {
    /// Ratios for the given circular frequencies.
    pub fn ratios(&self, omega: &[f64]) -> Result<Vec<f64>> {
        match self {
            Damping::Constant { ratio } => {
                if !(0.0..1.0).contains(ratio) {
                    bail!("damping ratio must be in [0, 1), got {ratio}");
                }
                Ok(vec![*ratio; omega.len()])
            }
            Damping::Rayleigh {
                modes: [i, j],
                ratios: [zi, zj],
            } => {
                if *i == 0 || *j == 0 || *i > omega.len() || *j > omega.len() || i == j {
                    bail!("Rayleigh damping modes must be two different modes in 1..={}, got [{i}, {j}]", omega.len());
                }
                let (wi, wj) = (omega[i - 1], omega[j - 1]);
                let d = wj * wj - wi * wi;
                if d.abs() < 1e-12 * wj * wj {
                    bail!("Rayleigh damping modes {i} and {j} have the same frequency");
                }
                let a0 = 2.0 * wi * wj * (zi * wj - zj * wi) / d;
                let a1 = 2.0 * (zj * wj - zi * wi) / d;
                Ok(omega
                    .iter()
                    .map(|w| a0 / (2.0 * w) + a1 * w / 2.0)
                    .collect())
            }
        }
    }
}

/// The dominant motion of a mode (largest share of its kinetic energy).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModeDirection {
    Longitudinal,
    Lateral,
    Vertical,
    Torsion,
}

impl ModeDirection {
    /// Lower-case name used in tables.
    pub fn as_str(self) -> &'static str {
        match self {
            ModeDirection::Longitudinal => "longitudinal",
            ModeDirection::Lateral => "lateral",
            ModeDirection::Vertical => "vertical",
            ModeDirection::Torsion => "torsion",
        }
    }

    /// The direction with the largest of the energy fractions [longitudinal, lateral, vertical,
    /// torsion].
    pub fn dominant(fractions: &[f64; 4]) -> Self {
        let k = (0..4)
            .max_by(|&a, &b| fractions[a].total_cmp(&fractions[b]))
            .unwrap_or(2);
        [
            Self::Longitudinal,
            Self::Lateral,
            Self::Vertical,
            Self::Torsion,
        ][k]
    }
}

/// Symmetry of a mode's dominant deck component about the deck centre.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Symmetry {
    Symmetric,
    Antisymmetric,
    /// Neither dominates (or not determined).
    Mixed,
}

impl Symmetry {
    /// Name used in tables ("" for mixed).
    pub fn as_str(self) -> &'static str {
        match self {
            Symmetry::Symmetric => "symmetric",
            Symmetry::Antisymmetric => "antisymmetric",
            Symmetry::Mixed => "",
        }
    }
}

/// What a mode mostly does.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeInfo {
    pub frequency_hz: f64,
    /// Dominant direction.
    pub direction: ModeDirection,
    /// Symmetry about the deck centre.
    pub symmetry: Symmetry,
    /// Kinetic-energy fractions in [longitudinal, lateral, vertical, torsion].
    pub fractions: [f64; 4],
}

/// Deck shapes at stations, laid out per station as five contiguous mode vectors
/// [w, w', v, v', θ] for fast evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct DeckShapes {
    pub x: Vec<f64>,
    pub n_modes: usize,
    data: Vec<f64>,
}

/// Position of a point in the deck stations: segment index, local coordinate ξ ∈ [0, 1], length.
#[derive(Debug, Clone, Copy, Default)]
pub struct DeckLocation {
    pub k: usize,
    pub xi: f64,
    pub h: f64,
}

const W: usize = 0;
const WX: usize = 1;
const V: usize = 2;
const VX: usize = 3;
const TH: usize = 4;

/// Components [w, w', v, v', θ] stored per deck station.
pub const STATION_COMPONENTS: usize = 5;

/// The shapes at one point of the deck as weights on the components of the segment's two
/// stations k, k + 1: entry 5·s + c weighs component c (w, w', v, v', θ) of station k + s, so
/// φ = Σ_j phi[j]·S_j with S_j the station component vectors over the modes (and likewise φ',
/// ψ). [`DeckShapes::vertical`] and [`DeckShapes::lateral_at`] evaluate the same sums mode by
/// mode.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ShapeWeights {
    /// Vertical surface displacement φ = w + Y·θ.
    pub phi: [f64; 10],
    /// Its X-slope φ' = w' + Y·θ' (1/m).
    pub dphi: [f64; 10],
    /// Lateral displacement ψ = v − z·θ at the running surface z above the axis.
    pub psi: [f64; 10],
}

impl DeckShapes {
    /// Builds from per-station, per-mode components `[w, w', v, v', θ]`.
    pub fn new(x: Vec<f64>, n_modes: usize, comp: impl Fn(usize, usize, usize) -> f64) -> Self {
        let mut data = vec![0.0; x.len() * 5 * n_modes];
        for k in 0..x.len() {
            for c in 0..5 {
                for n in 0..n_modes {
                    data[(k * 5 + c) * n_modes + n] = comp(k, c, n);
                }
            }
        }
        Self { x, n_modes, data }
    }

    #[inline]
    fn comp(&self, k: usize, c: usize) -> &[f64] {
        let s = (k * 5 + c) * self.n_modes;
        &self.data[s..s + self.n_modes]
    }

    pub fn length(&self) -> f64 {
        self.x[self.x.len() - 1] - self.x[0]
    }

    /// The segment containing X, or None off the deck.
    #[inline]
    pub fn locate(&self, x: f64) -> Option<DeckLocation> {
        let n = self.x.len();
        if x < self.x[0] || x > self.x[n - 1] {
            return None;
        }
        let k = (self.x.partition_point(|&s| s <= x).max(1) - 1).min(n - 2);
        let h = self.x[k + 1] - self.x[k];
        Some(DeckLocation {
            k,
            xi: (x - self.x[k]) / h,
            h,
        })
    }

    /// Number of deck stations.
    pub fn n_stations(&self) -> usize {
        self.x.len()
    }

    /// The weights of φ, φ' at (X, Y) and ψ at height `z` above the axis (m) on the station
    /// components of the segment at `loc`: cubic Hermite in w and v, θ linear.
    #[inline(always)]
    pub fn weights(&self, loc: DeckLocation, y: f64, z: f64) -> ShapeWeights {
        let DeckLocation { xi, h, .. } = loc;
        let (h1, h2, h3, h4) = hermite(xi, h);
        // hermite_d with one division
        let (inv_h, x2) = (1.0 / h, xi * xi);
        let (d1, d2, d3, d4) = (
            (-6.0 * xi + 6.0 * x2) * inv_h,
            1.0 - 4.0 * xi + 3.0 * x2,
            (6.0 * xi - 6.0 * x2) * inv_h,
            3.0 * x2 - 2.0 * xi,
        );
        let (t0, t1) = (1.0 - xi, xi);
        let mut w = ShapeWeights::default();
        let s = STATION_COMPONENTS;
        for (o, (a, b, t, dt)) in [(0, (h1, h2, t0, -inv_h)), (s, (h3, h4, t1, inv_h))] {
            w.phi[o + W] = a;
            w.phi[o + WX] = b;
            w.phi[o + TH] = y * t;
            w.psi[o + V] = a;
            w.psi[o + VX] = b;
            w.psi[o + TH] = -z * t;
            w.dphi[o + TH] = y * dt;
        }
        (w.dphi[W], w.dphi[WX], w.dphi[s + W], w.dphi[s + WX]) = (d1, d2, d3, d4);
        w
    }

    /// The stored components of stations k0..k1 as one row-major block of N-long rows: row
    /// 5·(k − k0) + c is component c (w, w', v, v', θ) of station k.
    #[inline(always)]
    pub fn station_rows(&self, k0: usize, k1: usize) -> &[f64] {
        let s = STATION_COMPONENTS * self.n_modes;
        &self.data[k0 * s..k1 * s]
    }

    /// Vertical surface displacement shapes φ_n(X, Y) = w_n + Y·θ_n and their X-derivatives.
    #[inline(always)]
    pub fn vertical(&self, loc: DeckLocation, y: f64, phi: &mut [f64], dphi: &mut [f64]) {
        let DeckLocation { k, xi, h } = loc;
        let (h1, h2, h3, h4) = hermite(xi, h);
        let (d1, d2, d3, d4) = hermite_d(xi, h);
        let (w0, s0, t0) = (self.comp(k, W), self.comp(k, WX), self.comp(k, TH));
        let (w1, s1, t1) = (
            self.comp(k + 1, W),
            self.comp(k + 1, WX),
            self.comp(k + 1, TH),
        );
        let nm = self.n_modes;
        // equal lengths up front, so the loop runs without bounds checks and vectorises
        let (phi, dphi) = (&mut phi[..nm], &mut dphi[..nm]);
        let (w0, s0, t0, w1, s1, t1) = (
            &w0[..nm],
            &s0[..nm],
            &t0[..nm],
            &w1[..nm],
            &s1[..nm],
            &t1[..nm],
        );
        for n in 0..nm {
            let w = h1 * w0[n] + h2 * s0[n] + h3 * w1[n] + h4 * s1[n];
            let wd = d1 * w0[n] + d2 * s0[n] + d3 * w1[n] + d4 * s1[n];
            let th = t0[n] + xi * (t1[n] - t0[n]);
            phi[n] = w + y * th;
            dphi[n] = wd + y * (t1[n] - t0[n]) / h;
        }
    }

    /// [`DeckShapes::vertical`] at two lateral positions `ya`, `yb` of one X (the two wheels of
    /// an axle) in one pass: the same values, sharing w, w' and θ.
    #[inline(always)]
    pub fn vertical_pair(
        &self,
        loc: DeckLocation,
        (ya, yb): (f64, f64),
        (phi_a, dphi_a): (&mut [f64], &mut [f64]),
        (phi_b, dphi_b): (&mut [f64], &mut [f64]),
    ) {
        let DeckLocation { k, xi, h } = loc;
        let (h1, h2, h3, h4) = hermite(xi, h);
        let (d1, d2, d3, d4) = hermite_d(xi, h);
        let nm = self.n_modes;
        let (w0, s0, t0) = (
            &self.comp(k, W)[..nm],
            &self.comp(k, WX)[..nm],
            &self.comp(k, TH)[..nm],
        );
        let (w1, s1, t1) = (
            &self.comp(k + 1, W)[..nm],
            &self.comp(k + 1, WX)[..nm],
            &self.comp(k + 1, TH)[..nm],
        );
        let (phi_a, dphi_a, phi_b, dphi_b) = (
            &mut phi_a[..nm],
            &mut dphi_a[..nm],
            &mut phi_b[..nm],
            &mut dphi_b[..nm],
        );
        for n in 0..nm {
            let w = h1 * w0[n] + h2 * s0[n] + h3 * w1[n] + h4 * s1[n];
            let wd = d1 * w0[n] + d2 * s0[n] + d3 * w1[n] + d4 * s1[n];
            let dt = t1[n] - t0[n];
            let th = t0[n] + xi * dt;
            phi_a[n] = w + ya * th;
            dphi_a[n] = wd + ya * dt / h;
            phi_b[n] = w + yb * th;
            dphi_b[n] = wd + yb * dt / h;
        }
    }

    /// Lateral displacement shapes v_n(X).
    #[inline(always)]
    pub fn lateral(&self, loc: DeckLocation, phi: &mut [f64]) {
        let DeckLocation { k, xi, h } = loc;
        let (h1, h2, h3, h4) = hermite(xi, h);
        let (v0, s0, v1, s1) = (
            self.comp(k, V),
            self.comp(k, VX),
            self.comp(k + 1, V),
            self.comp(k + 1, VX),
        );
        let nm = self.n_modes;
        let (phi, v0, s0, v1, s1) = (&mut phi[..nm], &v0[..nm], &s0[..nm], &v1[..nm], &s1[..nm]);
        for n in 0..nm {
            phi[n] = h1 * v0[n] + h2 * s0[n] + h3 * v1[n] + h4 * s1[n];
        }
    }

    /// Lateral (+Y) displacement shapes of the deck at height `z` above its axis (m):
    /// v_n − z·θ_n (a rotation θ about +X moves a point z above the axis by −z·θ along Y), θ
    /// interpolated linearly as in [`DeckShapes::vertical`]. At z = 0 exactly
    /// [`DeckShapes::lateral`].
    pub fn lateral_at(&self, loc: DeckLocation, z: f64, phi: &mut [f64]) {
        self.lateral(loc, phi);
        if z != 0.0 {
            let DeckLocation { k, xi, .. } = loc;
            let nm = self.n_modes;
            let (t0, t1) = (&self.comp(k, TH)[..nm], &self.comp(k + 1, TH)[..nm]);
            for (n, p) in phi[..nm].iter_mut().enumerate() {
                *p -= z * (t0[n] + xi * (t1[n] - t0[n]));
            }
        }
    }

    /// Torsion shapes θ_n(X) (rad per unit modal coordinate), linear between stations as in
    /// [`DeckShapes::vertical`].
    pub fn torsion(&self, loc: DeckLocation, phi: &mut [f64]) {
        let DeckLocation { k, xi, .. } = loc;
        let nm = self.n_modes;
        let (t0, t1) = (&self.comp(k, TH)[..nm], &self.comp(k + 1, TH)[..nm]);
        for (n, p) in phi[..nm].iter_mut().enumerate() {
            *p = t0[n] + xi * (t1[n] - t0[n]);
        }
    }

    /// The shape of a kinematic response quantity at a location: −w (`displacement`), v
    /// (`lateral`) or θ (`torsion`); None for `moment`, which needs the section's stiffness.
    pub fn response_values(&self, loc: DeckLocation, q: Quantity) -> Option<Vec<f64>> {
        let nm = self.n_modes;
        let mut phi = vec![0.0; nm];
        match q {
            Quantity::Displacement => {
                let mut dphi = vec![0.0; nm];
                self.vertical(loc, 0.0, &mut phi, &mut dphi);
                phi.iter_mut().for_each(|v| *v = -*v);
            }
            Quantity::Lateral => self.lateral(loc, &mut phi),
            Quantity::Torsion => self.torsion(loc, &mut phi),
            Quantity::Moment => return None,
        }
        Some(phi)
    }

    /// Curvature w'' of mode n at a location (1/m per unit modal coordinate).
    pub fn curvature(&self, loc: DeckLocation, n: usize) -> f64 {
        let DeckLocation { k, xi, h } = loc;
        let (c1, c2, c3, c4) = hermite_dd(xi, h);
        c1 * self.comp(k, W)[n]
            + c2 * self.comp(k, WX)[n]
            + c3 * self.comp(k + 1, W)[n]
            + c4 * self.comp(k + 1, WX)[n]
    }

    /// Component values of mode n at station k: [w, w', v, v', θ].
    pub fn station(&self, k: usize, n: usize) -> [f64; 5] {
        [0, 1, 2, 3, 4].map(|c| self.comp(k, c)[n])
    }
}

/// Cubic Hermite basis on a segment of length h at ξ.
#[inline]
fn hermite(xi: f64, h: f64) -> (f64, f64, f64, f64) {
    let (x2, x3) = (xi * xi, xi * xi * xi);
    (
        1.0 - 3.0 * x2 + 2.0 * x3,
        h * (xi - 2.0 * x2 + x3),
        3.0 * x2 - 2.0 * x3,
        h * (x3 - x2),
    )
}

/// d/dX of the Hermite basis.
#[inline]
fn hermite_d(xi: f64, h: f64) -> (f64, f64, f64, f64) {
    let x2 = xi * xi;
    (
        (-6.0 * xi + 6.0 * x2) / h,
        1.0 - 4.0 * xi + 3.0 * x2,
        (6.0 * xi - 6.0 * x2) / h,
        3.0 * x2 - 2.0 * xi,
    )
}

/// d²/dX² of the Hermite basis.
#[inline]
fn hermite_dd(xi: f64, h: f64) -> (f64, f64, f64, f64) {
    (
        (-6.0 + 12.0 * xi) / (h * h),
        (-4.0 + 6.0 * xi) / h,
        (6.0 - 12.0 * xi) / (h * h),
        (-2.0 + 6.0 * xi) / h,
    )
}

/// The shared modal basis.
#[derive(Debug, Clone)]
pub struct ModalBasis {
    /// Circular frequencies ω_n (rad/s), increasing.
    pub omega: Vec<f64>,
    /// Damping ratios ζ_n.
    pub zeta: Vec<f64>,
    pub deck: DeckShapes,
    pub responses: Vec<ResponseShape>,
    pub modes: Vec<ModeInfo>,
}

impl ModalBasis {
    pub fn n_modes(&self) -> usize {
        self.omega.len()
    }

    /// Builds the basis from an FE model and its eigen-solution.
    pub fn from_fe(
        model: &FeModel,
        asm: &Assembled,
        eig: &Eigen,
        damping: &Damping,
        points: &[ResponsePoint],
    ) -> Result<Self> {
        model.check_deck()?;
        if let Some(i) = eig.omega2.iter().position(|&w| w < 1e-12) {
            bail!("mode {} has zero frequency: the structure is a mechanism (check supports and links)", i + 1);
        }
        let omega: Vec<f64> = eig.omega2.iter().map(|w| w.sqrt()).collect();
        let nm = omega.len();
        let zeta = damping.ratios(&omega)?;
        let full: Vec<Vec<f64>> = eig.vectors.iter().map(|v| asm.expand(v)).collect();
        let xs: Vec<f64> = model.deck.iter().map(|&i| model.nodes[i][0]).collect();
        let deck = DeckShapes::new(xs, nm, |k, c, n| {
            let d = 6 * model.deck[k];
            let u = &full[n];
            match c {
                W => u[d + 2],
                WX => -u[d + 4],
                V => u[d + 1],
                VX => u[d + 5],
                _ => u[d + 3],
            }
        });
        // bending stiffness EI_y of each deck segment, from the beam joining its two stations
        let mut ei = vec![None; model.deck.len() - 1];
        for e in &model.elements {
            if let Element::Beam { nodes, section, .. } = e {
                for k in 0..ei.len() {
                    let (a, b) = (model.deck[k], model.deck[k + 1]);
                    if (nodes[0] == a && nodes[1] == b) || (nodes[0] == b && nodes[1] == a) {
                        ei[k] = Some(section.e * section.iy);
                    }
                }
            }
        }
        let mut responses = Vec::new();
        for p in points {
            let Some(loc) = deck.locate(p.x) else {
                bail!(
                    "response point `{}` at X = {} m is off the deck ({} to {} m)",
                    p.name,
                    p.x,
                    deck.x[0],
                    deck.x[deck.x.len() - 1]
                );
            };
            let qs = p.quantities();
            if let Some(q) = qs
                .iter()
                .enumerate()
                .find_map(|(i, q)| qs[..i].contains(q).then_some(q))
            {
                bail!(
                    "response point `{}` lists the quantity `{}` twice",
                    p.name,
                    q.as_str()
                );
            }
            for &q in qs {
                let values = match deck.response_values(loc, q) {
                    Some(v) => v,
                    None => moment_values(&deck, &ei, loc, p)?,
                };
                responses.push(ResponseShape {
                    point: p.name.clone(),
                    span: p.span.clone(),
                    x: p.x,
                    quantity: q,
                    values,
                });
            }
        }
        let modes = describe(model, &full, &omega, &deck);
        Ok(Self {
            omega,
            zeta,
            deck,
            responses,
            modes,
        })
    }

    /// The response shape of a point and quantity.
    pub fn response(&self, point: &str, q: Quantity) -> Option<&ResponseShape> {
        self.responses
            .iter()
            .find(|r| r.point == point && r.quantity == q)
    }
}

/// Sagging moment shapes EI·w″ at a response point, from the element's Hermite field, which equals
/// the linear interpolation of the element end moments k_e·u_e; at a station, the mean of both
/// sides. `ei`: the bending stiffness EI_y of each deck segment (None: no beam element).
fn moment_values(
    deck: &DeckShapes,
    ei: &[Option<f64>],
    loc: DeckLocation,
    p: &ResponsePoint,
) -> Result<Vec<f64>> {
    let sides: Vec<DeckLocation> = if loc.xi < 1e-9 && loc.k > 0 {
        vec![
            DeckLocation {
                k: loc.k - 1,
                xi: 1.0,
                h: deck.x[loc.k] - deck.x[loc.k - 1],
            },
            loc,
        ]
    } else if loc.xi > 1.0 - 1e-9 && loc.k + 2 < deck.x.len() {
        vec![
            loc,
            DeckLocation {
                k: loc.k + 1,
                xi: 0.0,
                h: deck.x[loc.k + 2] - deck.x[loc.k + 1],
            },
        ]
    } else {
        vec![loc]
    };
    let mut values = vec![0.0; deck.n_modes];
    for s in &sides {
        let Some(eik) = ei[s.k] else {
            bail!(
                "response point `{}`: deck segment {} has no beam element to take a moment from",
                p.name,
                s.k
            );
        };
        for (n, v) in values.iter_mut().enumerate() {
            *v += eik * deck.curvature(*s, n) / sides.len() as f64;
        }
    }
    Ok(values)
}

/// Nodal translational mass and torsional inertia about X (kg, kg·m²), lumped half to each node
/// from the elements' mass per length, plus the point masses.
fn lumped_masses(model: &FeModel) -> (Vec<f64>, Vec<f64>) {
    let nn = model.nodes.len();
    let mut mt = vec![0.0; nn];
    let mut it = vec![0.0; nn];
    for e in &model.elements {
        let (nodes, mu, im) = match e {
            Element::Beam { nodes, section, .. } => (
                nodes,
                section.mass_per_length,
                section.mass_inertia_per_length,
            ),
            Element::Truss {
                nodes,
                mass_per_length,
                ..
            } => (nodes, *mass_per_length, 0.0),
        };
        let (p, q) = (model.nodes[nodes[0]], model.nodes[nodes[1]]);
        let l = super::elements::norm([q[0] - p[0], q[1] - p[1], q[2] - p[2]]);
        for &nd in nodes {
            mt[nd] += mu * l / 2.0;
            it[nd] += im * l / 2.0;
        }
    }
    for pm in &model.masses {
        mt[pm.node] += pm.mass;
        it[pm.node] += pm.inertia[0];
    }
    (mt, it)
}

/// The deck's share of each mode's kinetic energy: Σ over the deck-axis nodes of
/// m(u_x² + u_y² + u_z²) + I_x θ_x² over the same sum over every node, with the lumped masses of
/// [`lumped_masses`] (the cable and pylon modes of a suspension bridge have small shares).
pub fn deck_energy_fractions(model: &FeModel, asm: &Assembled, eig: &Eigen) -> Vec<f64> {
    let (mt, it) = lumped_masses(model);
    let energy = |u: &[f64], i: usize| {
        mt[i] * (u[6 * i].powi(2) + u[6 * i + 1].powi(2) + u[6 * i + 2].powi(2))
            + it[i] * u[6 * i + 3].powi(2)
    };
    eig.vectors
        .iter()
        .map(|v| {
            let u = asm.expand(v);
            let all: f64 = (0..model.nodes.len()).map(|i| energy(&u, i)).sum();
            let deck: f64 = model.deck.iter().map(|&i| energy(&u, i)).sum();
            deck / all.max(f64::MIN_POSITIVE)
        })
        .collect()
}

/// Dominant direction from nodal kinetic-energy fractions (diagonal mass estimate) and deck symmetry.
fn describe(model: &FeModel, full: &[Vec<f64>], omega: &[f64], deck: &DeckShapes) -> Vec<ModeInfo> {
    let nn = model.nodes.len();
    let (mt, it) = lumped_masses(model);
    let mirror = mirror_pairs(model, &mt);
    let mid = 0.5 * (deck.x[0] + deck.x[deck.x.len() - 1]);
    full.iter()
        .zip(omega)
        .enumerate()
        .map(|(n, (u, w))| {
            let mut f = [0.0; 4];
            for i in 0..nn {
                f[0] += mt[i] * u[6 * i].powi(2);
                f[1] += mt[i] * u[6 * i + 1].powi(2);
                f[3] += it[i] * u[6 * i + 3].powi(2);
                match mirror[i] {
                    // the pair's mean vertical motion is vertical, the half-difference torsion
                    Some(j) if j > i => {
                        let (a, b) = (u[6 * i + 2], u[6 * j + 2]);
                        f[2] += 2.0 * mt[i] * (0.5 * (a + b)).powi(2);
                        f[3] += 2.0 * mt[i] * (0.5 * (a - b)).powi(2);
                    }
                    Some(_) => {}
                    None => f[2] += mt[i] * u[6 * i + 2].powi(2),
                }
            }
            let total: f64 = f.iter().sum::<f64>().max(f64::MIN_POSITIVE);
            f.iter_mut().for_each(|v| *v /= total);
            let dir = ModeDirection::dominant(&f);
            let c = match dir {
                ModeDirection::Longitudinal => None,
                ModeDirection::Lateral => Some(V),
                ModeDirection::Vertical => Some(W),
                ModeDirection::Torsion => Some(TH),
            };
            // symmetry of the dominant deck component about the deck centre
            let symmetry = c.map_or(Symmetry::Mixed, |c| {
                let (mut s, mut a) = (0.0, 0.0);
                for k in 0..deck.x.len() {
                    let xm = 2.0 * mid - deck.x[k];
                    let kk = deck
                        .x
                        .partition_point(|&x| x < xm - 1e-6)
                        .min(deck.x.len() - 1);
                    if (deck.x[kk] - xm).abs() > 1e-6 {
                        continue;
                    }
                    let (p, q) = (deck.station(k, n)[c], deck.station(kk, n)[c]);
                    s += (p + q).powi(2);
                    a += (p - q).powi(2);
                }
                if s > 4.0 * a {
                    Symmetry::Symmetric
                } else if a > 4.0 * s {
                    Symmetry::Antisymmetric
                } else {
                    Symmetry::Mixed
                }
            });
            ModeInfo {
                frequency_hz: w / (2.0 * std::f64::consts::PI),
                direction: dir,
                symmetry,
                fractions: f,
            }
        })
        .collect()
}

/// For every node off the X–Z plane, its mirror node (same X and Z, opposite Y, same lumped
/// mass), if any. Opposite vertical motions of such a pair (e.g. the two cable planes of a
/// suspension or cable-stayed bridge) are a rotation about X: `describe` counts them as torsion.
fn mirror_pairs(model: &FeModel, mt: &[f64]) -> Vec<Option<usize>> {
    let key = |p: [f64; 3]| {
        let r = |v: f64| (v * 1e6).round() as i64;
        (r(p[0]), r(p[1].abs()), r(p[2]))
    };
    let mut by_key: std::collections::HashMap<(i64, i64, i64), Vec<usize>> =
        std::collections::HashMap::new();
    for (i, p) in model.nodes.iter().enumerate() {
        if p[1].abs() > 1e-6 && mt[i] > 0.0 {
            by_key.entry(key(*p)).or_default().push(i);
        }
    }
    let mut out = vec![None; model.nodes.len()];
    for nodes in by_key.values() {
        if let [a, b] = nodes[..] {
            let (pa, pb) = (model.nodes[a], model.nodes[b]);
            if pa[1] * pb[1] < 0.0 && (mt[a] - mt[b]).abs() <= 1e-9 * mt[a] {
                out[a] = Some(b);
                out[b] = Some(a);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rayleigh_hits_its_two_modes() {
        let w = [1.0, 2.0, 5.0];
        let z = Damping::Rayleigh {
            modes: [1, 3],
            ratios: [0.02, 0.03],
        }
        .ratios(&w)
        .unwrap();
        assert!((z[0] - 0.02).abs() < 1e-12 && (z[2] - 0.03).abs() < 1e-12);
        assert!(z[1] < 0.03);
    }

    #[test]
    fn hermite_reproduces_cubics() {
        // w = x³ on a segment [0, 2]: stations (0, 0) and (8, 12)
        let d = DeckShapes::new(vec![0.0, 2.0], 1, |k, c, _| match (k, c) {
            (1, 0) => 8.0,
            (1, 1) => 12.0,
            _ => 0.0,
        });
        let loc = d.locate(1.5).unwrap();
        let (mut p, mut dp) = ([0.0], [0.0]);
        d.vertical(loc, 0.0, &mut p, &mut dp);
        assert!((p[0] - 3.375).abs() < 1e-12 && (dp[0] - 6.75).abs() < 1e-12);
        assert!((d.curvature(loc, 0) - 9.0).abs() < 1e-12);
        assert!(d.locate(2.1).is_none());
    }

    #[test]
    fn station_weights_give_the_interpolated_shapes() {
        // 3 stations, 6 modes, components of mixed signs and sizes
        let nm = 6;
        let d = DeckShapes::new(vec![0.0, 1.5, 4.0], nm, |k, c, n| {
            ((((k * 5 + c) * nm + n) as f64) * 0.77).sin() * 10f64.powi(c as i32 - 2)
        });
        let (y, z) = (0.8, 1.3);
        for xp in [0.0, 0.2, 1.5, 3.1, 4.0] {
            let loc = d.locate(xp).unwrap();
            let w = d.weights(loc, y, z);
            let (mut phi, mut dphi, mut psi) = (vec![0.0; nm], vec![0.0; nm], vec![0.0; nm]);
            d.vertical(loc, y, &mut phi, &mut dphi);
            d.lateral_at(loc, z, &mut psi);
            // the weighted station components, mode by mode
            let comb = |wt: &[f64; 10], n: usize| -> f64 {
                (0..10)
                    .map(|j| wt[j] * d.station(loc.k + j / 5, n)[j % 5])
                    .sum()
            };
            for (want, wt) in [(&phi, &w.phi), (&dphi, &w.dphi), (&psi, &w.psi)] {
                // sums of ten terms of the size of the largest: 10 ulps of that
                let scale = (0..nm)
                    .flat_map(|n| (0..10).map(move |j| (j, n)))
                    .map(|(j, n)| (wt[j] * d.station(loc.k + j / 5, n)[j % 5]).abs())
                    .fold(0.0, f64::max);
                for n in 0..nm {
                    let got = comb(wt, n);
                    assert!(
                        (got - want[n]).abs() <= 10.0 * f64::EPSILON * scale,
                        "X {xp} mode {n}: {got} vs {}",
                        want[n]
                    );
                }
            }
        }
    }

    #[test]
    fn lateral_at_a_height_adds_the_torsion() {
        // v = 0.5, θ from 0.1 to 0.3 along a segment [0, 2]
        let d = DeckShapes::new(vec![0.0, 2.0], 1, |k, c, _| match (k, c) {
            (_, V) => 0.5,
            (0, TH) => 0.1,
            (1, TH) => 0.3,
            _ => 0.0,
        });
        let loc = d.locate(0.5).unwrap();
        let (mut a, mut b) = ([0.0], [0.0]);
        d.lateral(loc, &mut a);
        d.lateral_at(loc, 0.0, &mut b);
        assert_eq!(a[0].to_bits(), b[0].to_bits());
        d.lateral_at(loc, 2.0, &mut b);
        // θ(0.5) = 0.15: 0.5 − 2·0.15
        assert!((b[0] - 0.2).abs() < 1e-15, "{}", b[0]);
    }
}

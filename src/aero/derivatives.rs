//! Flutter derivatives (Scanlan's 18: H₁*…H₆*, P₁*…P₆*, A₁*…A₆*) and the aerodynamic transfer
//! matrix Q(K) they define, in wvb's normalisation ½ρU²B (docs/wind.md, Conventions):
//!
//! ```text
//! L = qB [K H₁* ḣ/U + K H₂* Bα̇/U + K² H₃* α + K² H₄* h/B + K H₅* ṗ/U + K² H₆* p/B]
//! D = qB [K P₁* ṗ/U + K P₂* Bα̇/U + K² P₃* α + K² P₄* p/B + K P₅* ḣ/U + K² P₆* h/B]
//! M = qB²[K A₁* ḣ/U + K A₂* Bα̇/U + K² A₃* α + K² A₄* h/B + K A₅* ṗ/U + K² A₆* p/B]
//! ```
//!
//! with q = ½ρU², K = Bω/U. For harmonic motion ẋ = iωx = iK(U/B)x, so the forces are
//! (L, D, M) = qB·S·Q(K)·(h/B, p/B, α) with S = diag(1, 1, B) and
//! Q_Lh = K²(H₄* + iH₁*), Q_Lp = K²(H₆* + iH₅*), Q_Lα = K²(H₃* + iH₂*),
//! Q_Dh = K²(P₆* + iP₅*), Q_Dp = K²(P₄* + iP₁*), Q_Dα = K²(P₃* + iP₂*),
//! Q_Mh = K²(A₄* + iA₁*), Q_Mp = K²(A₆* + iA₅*), Q_Mα = K²(A₃* + iA₂*).
//!
//! Sources: the Theodorsen flat plate in closed form ([`super::thin_airfoil::flat_plate`]) or a
//! table read from CSV with an explicit normalisation (B or 2B: tables published with ½ρU²(2B)
//! hold half of wvb's values) and abscissa (K = Bω/U, or the reduced velocity U/(nB) = 2π/K).
//! Tables are interpolated linearly in K; outside their K range the end rows hold. Model `mbm`
//! (seed 001) zeroes H₂*, H₃*, H₅*, H₆*: no lift from twist or sway.

use std::path::Path;

use anyhow::{bail, Result};
use rustfft::num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::csv::{bracket, NumericTable};
use super::thin_airfoil::{flat_plate, Transfer};

/// Derivatives in the order [H₁*…H₆*, P₁*…P₆*, A₁*…A₆*].
pub type Derivatives = [f64; 18];

/// The normalisation a derivative table was published with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Normalisation {
    /// ½ρU²B (wvb's).
    #[serde(rename = "B")]
    B,
    /// ½ρU²(2B): the values are half of wvb's.
    #[serde(rename = "2B")]
    TwoB,
}

/// The abscissa of a derivative table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Abscissa {
    /// Reduced frequency K = Bω/U.
    #[serde(rename = "K")]
    K,
    /// Reduced velocity U/(nB) = 2π/K.
    #[serde(rename = "U/(nB)")]
    ReducedVelocity,
}

/// (real-part index, imaginary-part index), 1-based derivative numbers, of entry (row, col):
/// rows 0 = L (H*), 1 = D (P*), 2 = M (A*); columns 0 = h, 1 = p, 2 = α.
fn entry_index(row: usize, col: usize) -> (usize, usize) {
    match (col, row == 1) {
        (2, _) => (3, 2),
        (0, false) | (1, true) => (4, 1),
        _ => (6, 5),
    }
}

/// Q(K) from the 18 derivatives at K.
pub fn to_transfer(k: f64, d: &Derivatives) -> Transfer {
    let mut q = [[Complex64::new(0.0, 0.0); 3]; 3];
    for (r, row) in q.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            let (re, im) = entry_index(r, c);
            *v = k * k * Complex64::new(d[6 * r + re - 1], d[6 * r + im - 1]);
        }
    }
    q
}

/// The 18 derivatives at K > 0 from Q(K).
pub fn from_transfer(k: f64, q: &Transfer) -> Derivatives {
    let mut d = [0.0; 18];
    for (r, row) in q.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            let (re, im) = entry_index(r, c);
            d[6 * r + re - 1] = v.re / (k * k);
            d[6 * r + im - 1] = v.im / (k * k);
        }
    }
    d
}

/// Names of the derivative columns of a table file, in [`Derivatives`] order.
pub const COLUMN_NAMES: [&str; 18] = [
    "h1", "h2", "h3", "h4", "h5", "h6", "p1", "p2", "p3", "p4", "p5", "p6", "a1", "a2", "a3", "a4",
    "a5", "a6",
];

/// A tabulated set of flutter derivatives, ½ρU²B-normalised, on increasing K.
#[derive(Debug, Clone, PartialEq)]
pub struct DerivativeTable {
    pub k: Vec<f64>,
    pub values: Vec<Derivatives>,
    /// Where it came from, for reports.
    pub origin: String,
}

impl DerivativeTable {
    /// A table on increasing K > 0 (values already ½ρU²B-normalised).
    pub fn new(k: Vec<f64>, values: Vec<Derivatives>, origin: &str) -> Result<Self> {
        if k.is_empty() || k.len() != values.len() {
            bail!("{origin}: a derivative table needs one row of values per K (at least one)");
        }
        if k.iter().any(|v| !(v.is_finite() && *v > 0.0)) || k.windows(2).any(|w| w[1] <= w[0]) {
            bail!("{origin}: K must be positive and strictly increasing");
        }
        Ok(Self {
            k,
            values,
            origin: origin.to_string(),
        })
    }

    /// Reads a CSV file: the first column is the abscissa (`abscissa` says which), the others
    /// are named h1…h6, p1…p6, a1…a6 (case-insensitive, an optional trailing `*`); missing
    /// derivatives are zero.
    pub fn from_csv(path: &Path, normalisation: Normalisation, abscissa: Abscissa) -> Result<Self> {
        let t = NumericTable::read(path)?;
        Self::from_table(&t, normalisation, abscissa)
    }

    /// As [`Self::from_csv`] from a parsed table.
    pub fn from_table(
        t: &NumericTable,
        normalisation: Normalisation,
        abscissa: Abscissa,
    ) -> Result<Self> {
        let mut map = Vec::new();
        for (i, c) in t.columns.iter().enumerate().skip(1) {
            let name = c.trim_end_matches('*').to_ascii_lowercase();
            let Some(d) = COLUMN_NAMES.iter().position(|n| *n == name) else {
                bail!(
                    "{}: column `{c}` is not a flutter derivative: use h1…h6, p1…p6, a1…a6 \
                     (the first column is the abscissa)",
                    t.origin
                );
            };
            if map.iter().any(|&(_, e)| e == d) {
                bail!("{}: column `{c}` appears twice", t.origin);
            }
            map.push((i, d));
        }
        if map.is_empty() {
            bail!("{}: no derivative columns (h1…h6, p1…p6, a1…a6)", t.origin);
        }
        let scale = match normalisation {
            Normalisation::B => 1.0,
            Normalisation::TwoB => 2.0,
        };
        let mut rows: Vec<(f64, Derivatives)> = Vec::with_capacity(t.rows.len());
        for (r, row) in t.rows.iter().enumerate() {
            let a = row[0];
            if !(a > 0.0) {
                bail!(
                    "{}:{}: the abscissa `{}` must be positive, got {a}",
                    t.origin,
                    t.lines[r],
                    t.columns[0]
                );
            }
            let k = match abscissa {
                Abscissa::K => a,
                Abscissa::ReducedVelocity => 2.0 * std::f64::consts::PI / a,
            };
            let mut d = [0.0; 18];
            for &(i, j) in &map {
                d[j] = scale * row[i];
            }
            rows.push((k, d));
        }
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        if let Some(w) = rows.windows(2).find(|w| w[1].0 <= w[0].0) {
            bail!("{}: the abscissa repeats (K = {})", t.origin, w[0].0);
        }
        Self::new(
            rows.iter().map(|r| r.0).collect(),
            rows.iter().map(|r| r.1).collect(),
            &t.origin,
        )
    }

    /// The derivatives at K, linear in K; the end rows hold outside the table.
    pub fn at(&self, k: f64) -> Derivatives {
        let (i, f) = bracket(&self.k, k);
        if self.k.len() == 1 {
            return self.values[0];
        }
        let (a, b) = (&self.values[i], &self.values[i + 1]);
        std::array::from_fn(|j| a[j] + f * (b[j] - a[j]))
    }
}

/// Where the derivatives come from.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// Theodorsen flat plate, closed form.
    FlatPlate,
    Table(DerivativeTable),
}

/// The flutter derivatives the deck uses.
#[derive(Debug, Clone, PartialEq)]
pub struct FlutterDerivatives {
    pub source: Source,
    /// Model `mbm`: H₂* = H₃* = H₅* = H₆* = 0.
    pub mbm: bool,
}

impl FlutterDerivatives {
    pub fn flat_plate() -> Self {
        Self {
            source: Source::FlatPlate,
            mbm: false,
        }
    }

    /// Q(K), K ≥ 0. The flat plate is exact down to K = 0; a table gives K² times its
    /// interpolated derivatives, which vanishes at K = 0.
    pub fn transfer(&self, k: f64) -> Transfer {
        let mut q = match &self.source {
            Source::FlatPlate => flat_plate(k),
            Source::Table(t) => to_transfer(k, &t.at(k)),
        };
        if self.mbm {
            q[0][1] = Complex64::new(0.0, 0.0);
            q[0][2] = Complex64::new(0.0, 0.0);
        }
        q
    }

    /// The 18 derivatives at K > 0.
    pub fn at(&self, k: f64) -> Derivatives {
        from_transfer(k, &self.transfer(k))
    }

    /// One line for reports.
    pub fn describe(&self) -> String {
        let s = match &self.source {
            Source::FlatPlate => "flat plate (Theodorsen)".to_string(),
            Source::Table(t) => format!(
                "table {} (K {:.3}–{:.3}, {} rows)",
                t.origin,
                t.k[0],
                t.k[t.k.len() - 1],
                t.k.len()
            ),
        };
        if self.mbm {
            format!("{s}, H2* = H3* = H5* = H6* = 0 (mbm)")
        } else {
            s
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transfer_and_derivatives_round_trip() {
        let d: Derivatives = std::array::from_fn(|i| (i as f64 + 1.0) * 0.1);
        let back = from_transfer(1.7, &to_transfer(1.7, &d));
        for i in 0..18 {
            assert!((back[i] - d[i]).abs() < 1e-14);
        }
        // Q_Dp = K²(P4 + iP1), Q_Mp = K²(A6 + iA5)
        let q = to_transfer(2.0, &d);
        assert!((q[1][1] - Complex64::new(4.0 * d[9], 4.0 * d[6])).norm() < 1e-14);
        assert!((q[2][1] - Complex64::new(4.0 * d[17], 4.0 * d[16])).norm() < 1e-14);
    }

    #[test]
    fn table_normalisation_and_abscissa() {
        let text = "U/(nB),H1*,A2\n6.283185307179586,-1.0,0.5\n3.141592653589793,-2.0,0.25\n";
        let t = NumericTable::parse(text, "fd.csv").unwrap();
        let tab = DerivativeTable::from_table(&t, Normalisation::TwoB, Abscissa::ReducedVelocity)
            .unwrap();
        assert!((tab.k[0] - 1.0).abs() < 1e-12 && (tab.k[1] - 2.0).abs() < 1e-12);
        assert_eq!(tab.values[0][0], -2.0);
        assert_eq!(tab.values[1][13], 0.5);
        let mid = tab.at(1.5);
        assert!((mid[0] + 3.0).abs() < 1e-12);
        assert_eq!(tab.at(9.0)[0], -4.0);
        let bad = NumericTable::parse("K,x1\n1,2\n", "fd.csv").unwrap();
        let e = DerivativeTable::from_table(&bad, Normalisation::B, Abscissa::K).unwrap_err();
        assert!(e.to_string().contains("`x1`"), "{e}");
    }
}

//! Static aerodynamic coefficients of the deck section against the angle of attack α.
//!
//! C_D (downwind), C_L (up) and C_M (nose-up), as published: drag referenced to B or to the
//! depth D (the [`super::section::Section`] rescales it), lift to B, moment to B².
//!
//! Interpolation rule (stated once): the value is piecewise linear between the table rows; the
//! slope C′(α) is the piecewise-linear interpolation of nodal slopes, each the secant through
//! the two neighbouring rows (one-sided at the first and last row). Outside the table the end
//! segment extends linearly and the end slope holds. A table that is linear in α therefore gives
//! the exact slope everywhere.

use std::path::Path;

use anyhow::{bail, Result};

use super::csv::{bracket, NumericTable};

/// Coefficients and their slopes (per rad) at one angle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Coefficients {
    pub cd: f64,
    pub cl: f64,
    pub cm: f64,
    pub dcd: f64,
    pub dcl: f64,
    pub dcm: f64,
}

/// A table of C_D, C_L, C_M against α.
#[derive(Debug, Clone, PartialEq)]
pub struct CoefficientTable {
    /// α (rad), strictly increasing.
    alpha: Vec<f64>,
    /// Values [C_D, C_L, C_M] per row.
    values: Vec<[f64; 3]>,
    /// Nodal slopes per rad.
    slopes: Vec<[f64; 3]>,
    /// Where it came from, for reports.
    pub origin: String,
}

impl CoefficientTable {
    /// From rows of α in degrees and the three coefficients (at least two rows).
    pub fn new(
        alpha_deg: &[f64],
        cd: &[f64],
        cl: &[f64],
        cm: &[f64],
        origin: &str,
    ) -> Result<Self> {
        let n = alpha_deg.len();
        if n < 2 {
            bail!("{origin}: give at least two angles `alpha_deg` (slopes need two rows)");
        }
        for (name, v) in [("cd", cd), ("cl", cl), ("cm", cm)] {
            if v.len() != n {
                bail!(
                    "{origin}: `{name}` has {} values but `alpha_deg` has {n}: give one per angle",
                    v.len()
                );
            }
            if v.iter().any(|x| !x.is_finite()) {
                bail!("{origin}: `{name}` has a non-finite value");
            }
        }
        if alpha_deg.iter().any(|a| !a.is_finite()) || alpha_deg.windows(2).any(|w| w[1] <= w[0]) {
            bail!("{origin}: `alpha_deg` must be finite and strictly increasing");
        }
        let alpha: Vec<f64> = alpha_deg.iter().map(|a| a.to_radians()).collect();
        let values: Vec<[f64; 3]> = (0..n).map(|i| [cd[i], cl[i], cm[i]]).collect();
        let slopes = (0..n)
            .map(|i| {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
                std::array::from_fn(|c| (values[b][c] - values[a][c]) / (alpha[b] - alpha[a]))
            })
            .collect();
        Ok(Self {
            alpha,
            values,
            slopes,
            origin: origin.to_string(),
        })
    }

    /// Reads a CSV file with columns `alpha_deg`, `cd`, `cl`, `cm`.
    pub fn from_csv(path: &Path) -> Result<Self> {
        let t = NumericTable::read(path)?;
        let a = t.required("alpha_deg")?;
        Self::new(
            &a,
            &t.required("cd")?,
            &t.required("cl")?,
            &t.required("cm")?,
            &t.origin,
        )
    }

    /// The thin flat plate: C_D = 0, C_L = 2πα, C_M = (π/2)α (referenced to B), tabulated on
    /// ±10° (linear, so the slopes 2π and π/2 are exact at every angle).
    pub fn flat_plate() -> Self {
        let pi = std::f64::consts::PI;
        let a = [-10.0f64, 10.0];
        let r = |f: f64| a.map(|d| f * d.to_radians());
        Self::new(&a, &[0.0, 0.0], &r(2.0 * pi), &r(0.5 * pi), "flat plate").unwrap()
    }

    /// The angle range of the table (rad).
    pub fn range(&self) -> (f64, f64) {
        (self.alpha[0], self.alpha[self.alpha.len() - 1])
    }

    /// Coefficients and slopes at α (rad).
    pub fn at(&self, alpha: f64) -> Coefficients {
        let n = self.alpha.len();
        let (k, f) = if alpha < self.alpha[0] || alpha > self.alpha[n - 1] {
            // linear extension of the end segment; slope = that segment's
            let k = if alpha < self.alpha[0] { 0 } else { n - 2 };
            let f = (alpha - self.alpha[k]) / (self.alpha[k + 1] - self.alpha[k]);
            let v: [f64; 3] = std::array::from_fn(|c| {
                self.values[k][c] + f * (self.values[k + 1][c] - self.values[k][c])
            });
            let s: [f64; 3] = std::array::from_fn(|c| {
                (self.values[k + 1][c] - self.values[k][c]) / (self.alpha[k + 1] - self.alpha[k])
            });
            return pack(v, s);
        } else {
            bracket(&self.alpha, alpha)
        };
        let lerp = |t: &[[f64; 3]], c: usize| t[k][c] + f * (t[k + 1][c] - t[k][c]);
        pack(
            std::array::from_fn(|c| lerp(&self.values, c)),
            std::array::from_fn(|c| lerp(&self.slopes, c)),
        )
    }
}

fn pack(v: [f64; 3], s: [f64; 3]) -> Coefficients {
    Coefficients {
        cd: v[0],
        cl: v[1],
        cm: v[2],
        dcd: s[0],
        dcl: s[1],
        dcm: s[2],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_table_has_exact_slopes_and_curved_table_the_stated_rule() {
        let fp = CoefficientTable::flat_plate();
        let c = fp.at(0.03);
        let pi = std::f64::consts::PI;
        assert!((c.cl - 2.0 * pi * 0.03).abs() < 1e-14 && (c.dcl - 2.0 * pi).abs() < 1e-12);
        assert!((c.dcm - 0.5 * pi).abs() < 1e-12 && c.cd == 0.0);
        // beyond the table: linear extension
        assert!((fp.at(0.5).cl - pi).abs() < 1e-12);
        // C = α² (degrees) sampled at −2, 0, 2, 4: nodal slopes are central secants
        let a = [-2.0, 0.0, 2.0, 4.0];
        let sq: Vec<f64> = a.iter().map(|x| x * x).collect();
        let t = CoefficientTable::new(&a, &sq, &sq, &sq, "t").unwrap();
        let per_rad = 180.0 / pi;
        // at 0°: secant (4 − 4)/4° = 0; at 2°: (16 − 0)/4° = 4 per degree
        assert!(t.at(0.0).dcl.abs() < 1e-12);
        assert!((t.at(2f64.to_radians()).dcl - 4.0 * per_rad).abs() < 1e-9);
        assert!((t.at(1f64.to_radians()).dcl - 2.0 * per_rad).abs() < 1e-9);
        assert!((t.at(1f64.to_radians()).cl - 2.0).abs() < 1e-12);
        let e = CoefficientTable::new(&[0.0], &[0.0], &[0.0], &[0.0], "t").unwrap_err();
        assert!(e.to_string().contains("at least two"));
    }
}

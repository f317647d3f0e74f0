//! Aerodynamic admittance χ(K), K = Bω/U: the filter between the quasi-steady buffeting forces
//! and the actual ones. One χ applies to every force and both turbulence components.
//!
//! - `None`: χ = 1 (quasi-steady; seed 000's case study).
//! - `Sears`: Sears' function at k = K/2, complex (mid-chord reference, e^{iωt}).
//! - `Liepmann`: |χ|² = 1/(1 + 2πk), zero phase (Liepmann's approximation of |Sears|²).
//! - `Table`: tabulated χ against K, linear interpolation, the end values hold outside; either
//!   |χ|² with zero phase (columns `K`, `chi2`) or complex (columns `K`, `chi_re`, `chi_im`).

use std::path::Path;

use anyhow::{bail, Result};
use rustfft::num_complex::Complex64;

use super::csv::{bracket, NumericTable};
use super::thin_airfoil::sears;

#[derive(Debug, Clone, PartialEq, Default)]
pub enum Admittance {
    #[default]
    None,
    Sears,
    Liepmann,
    Table {
        k: Vec<f64>,
        chi: Vec<Complex64>,
        origin: String,
    },
}

impl Admittance {
    /// Reads a table (module doc for the columns).
    pub fn from_csv(path: &Path) -> Result<Self> {
        let t = NumericTable::read(path)?;
        let ik = t.find("K").ok_or_else(|| {
            anyhow::anyhow!("{}: no column `K` (reduced frequency Bω/U)", t.origin)
        })?;
        t.check_increasing(ik)?;
        let k = t.column(ik);
        if k[0] < 0.0 {
            bail!("{}: K must be ≥ 0", t.origin);
        }
        let chi: Vec<Complex64> = match (t.find("chi2"), t.find("chi_re"), t.find("chi_im")) {
            (Some(i), None, None) => {
                let v = t.column(i);
                if let Some(r) = v.iter().position(|x| *x < 0.0) {
                    bail!("{}:{}: chi2 = |χ|² must be ≥ 0", t.origin, t.lines[r]);
                }
                v.iter().map(|x| Complex64::new(x.sqrt(), 0.0)).collect()
            }
            (None, Some(a), Some(b)) => t
                .column(a)
                .iter()
                .zip(t.column(b))
                .map(|(re, im)| Complex64::new(*re, im))
                .collect(),
            _ => bail!(
                "{}: give either a column `chi2` (|χ|², zero phase) or the columns `chi_re` \
                 and `chi_im`",
                t.origin
            ),
        };
        Ok(Admittance::Table {
            k,
            chi,
            origin: t.origin.clone(),
        })
    }

    /// χ at reduced frequency K = Bω/U ≥ 0.
    pub fn chi(&self, k_red: f64) -> Complex64 {
        match self {
            Admittance::None => Complex64::new(1.0, 0.0),
            Admittance::Sears => sears(0.5 * k_red),
            Admittance::Liepmann => {
                Complex64::new(1.0 / (1.0 + std::f64::consts::PI * k_red).sqrt(), 0.0)
            }
            Admittance::Table { k, chi, .. } => {
                if k.len() == 1 {
                    return chi[0];
                }
                let (i, f) = bracket(k, k_red);
                chi[i] + f * (chi[i + 1] - chi[i])
            }
        }
    }

    pub fn is_unity(&self) -> bool {
        matches!(self, Admittance::None)
    }

    /// One word for reports.
    pub fn describe(&self) -> String {
        match self {
            Admittance::None => "none".into(),
            Admittance::Sears => "sears".into(),
            Admittance::Liepmann => "liepmann".into(),
            Admittance::Table { origin, .. } => format!("table {origin}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn liepmann_and_sears_at_k_01() {
        // docs/wind.md, Reference numbers: at k = 0.1 (K = 0.2) |Sears|² = 0.7012, Liepmann 0.6141.
        assert!((Admittance::Sears.chi(0.2).norm_sqr() - 0.7012).abs() < 5e-5);
        assert!((Admittance::Liepmann.chi(0.2).norm_sqr() - 0.6141).abs() < 5e-5);
        assert_eq!(Admittance::None.chi(3.0), Complex64::new(1.0, 0.0));
        let t = Admittance::Table {
            k: vec![0.0, 2.0],
            chi: vec![Complex64::new(1.0, 0.0), Complex64::new(0.0, -1.0)],
            origin: "t".into(),
        };
        assert!((t.chi(1.0) - Complex64::new(0.5, -0.5)).norm() < 1e-15);
        assert!((t.chi(7.0) - Complex64::new(0.0, -1.0)).norm() < 1e-15);
    }
}

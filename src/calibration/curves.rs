//! The design-code values of (1 + I) a calibration table carries and its plots draw, each from
//! the quantity it depends on (formulas, units and sources: `stats::codes`, docs/stats.md).

use anyhow::{anyhow, Result};

use crate::stats::codes;

/// What a code's (1 + I) depends on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variable {
    /// Loaded span length L (m).
    Span,
    /// Fundamental (first vertical bending) frequency f₁ (Hz).
    Frequency,
    /// Axles of the design vehicle (here: the mean axles per vehicle of the traffic, rounded).
    Axles,
    /// EN 1991-2 determinant length L_Φ (m).
    DeterminantLength,
    /// Nothing (a constant).
    None,
}

/// A design code's (1 + I).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CodeCurve {
    Aashto1996,
    AashtoLrfd,
    JtgD60,
    Ohbdc1983,
    Ohbdc1991,
    En1991Phi2,
    En1991Phi3,
}

/// The inputs of the code formulas for one row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CodeInputs {
    pub span_m: f64,
    pub f1_hz: f64,
    pub mean_axles: f64,
    pub determinant_length_m: f64,
}

impl CodeCurve {
    pub const ALL: [CodeCurve; 7] = [
        CodeCurve::Aashto1996,
        CodeCurve::AashtoLrfd,
        CodeCurve::JtgD60,
        CodeCurve::Ohbdc1983,
        CodeCurve::Ohbdc1991,
        CodeCurve::En1991Phi2,
        CodeCurve::En1991Phi3,
    ];

    /// Column of calibration.parquet (the same names as codes.parquet).
    pub fn column(self) -> &'static str {
        match self {
            CodeCurve::Aashto1996 => "aashto_1996",
            CodeCurve::AashtoLrfd => "aashto_lrfd",
            CodeCurve::JtgD60 => "jtg_d60_2004",
            CodeCurve::Ohbdc1983 => "ohbdc_1983",
            CodeCurve::Ohbdc1991 => "ohbdc_1991",
            CodeCurve::En1991Phi2 => "en1991_2_phi2",
            CodeCurve::En1991Phi3 => "en1991_2_phi3",
        }
    }

    /// Legend label.
    pub fn label(self) -> &'static str {
        match self {
            CodeCurve::Aashto1996 => "AASHTO 1996",
            CodeCurve::AashtoLrfd => "AASHTO LRFD",
            CodeCurve::JtgD60 => "JTG D60-2004",
            CodeCurve::Ohbdc1983 => "OHBDC 1983",
            CodeCurve::Ohbdc1991 => "OHBDC 1991",
            CodeCurve::En1991Phi2 => "EN 1991-2 Φ2",
            CodeCurve::En1991Phi3 => "EN 1991-2 Φ3",
        }
    }

    pub fn variable(self) -> Variable {
        match self {
            CodeCurve::Aashto1996 => Variable::Span,
            CodeCurve::AashtoLrfd => Variable::None,
            CodeCurve::JtgD60 | CodeCurve::Ohbdc1983 => Variable::Frequency,
            CodeCurve::Ohbdc1991 => Variable::Axles,
            CodeCurve::En1991Phi2 | CodeCurve::En1991Phi3 => Variable::DeterminantLength,
        }
    }

    /// Railway factors (EN 1991-2 Φ₂, Φ₃), shown only for rail sweeps.
    pub fn rail(self) -> bool {
        matches!(self, CodeCurve::En1991Phi2 | CodeCurve::En1991Phi3)
    }

    /// (1 + I) of the code for these inputs.
    pub fn value(self, x: &CodeInputs) -> Result<f64> {
        let e = |e: crate::stats::StatsError| anyhow!("{}: {e}", self.label());
        Ok(match self {
            CodeCurve::Aashto1996 => 1.0 + codes::aashto_standard_1996(x.span_m).map_err(e)?,
            CodeCurve::AashtoLrfd => 1.0 + codes::aashto_lrfd(),
            CodeCurve::JtgD60 => 1.0 + codes::jtg_d60(x.f1_hz).map_err(e)?,
            CodeCurve::Ohbdc1983 => 1.0 + codes::ohbdc_1983(x.f1_hz).map_err(e)?,
            CodeCurve::Ohbdc1991 => {
                1.0 + codes::ohbdc_1991(x.mean_axles.round().max(1.0) as u32).map_err(e)?
            }
            CodeCurve::En1991Phi2 => {
                codes::eurocode_rail_phi2(x.determinant_length_m).map_err(e)?
            }
            CodeCurve::En1991Phi3 => {
                codes::eurocode_rail_phi3(x.determinant_length_m).map_err(e)?
            }
        })
    }
}

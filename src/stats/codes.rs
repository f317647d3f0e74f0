//! Design-code dynamic allowances, for comparison with simulated impact coefficients (1 + I).
//!
//! Each function returns the allowance I (a fraction: 0.30 = 30 %); [`impact_coefficient`] and
//! [`DesignCode::impact_coefficient`] give 1 + I. The Eurocode railway factors Φ₂, Φ₃ are
//! multipliers already (the analogue of 1 + I). Formulas and test values: docs/validation.md §3.
//!
//! | code | allowance |
//! |---|---|
//! | AASHTO Standard (1996/2002) §3.8.2.1 | I = 50/(L + 125) ≤ 0.30, L in ft; SI: 15.24/(L + 38.1), L in m |
//! | AASHTO LRFD Table 3.6.2.1-1 | IM = 0.33 (0.15 fatigue, 0.75 deck joints), truck/tandem only |
//! | JTG D60-2004 / -2015 §4.3.2 | μ = 0.05 (f < 1.5 Hz); 0.1767 ln f − 0.0157 (1.5 ≤ f ≤ 14 Hz); 0.45 (f > 14 Hz) |
//! | OHBDC 1983 | 0.20 (f ≤ 1 Hz), linear to 0.40 at 2.5 Hz, 0.40 to 4.5 Hz, linear to 0.25 at 6 Hz, 0.25 above |
//! | OHBDC 1991 / CHBDC | 0.40 one axle, 0.30 two axles, 0.25 three or more |
//! | EN 1991-2 railway | Φ₂ = 1.44/(√L_Φ − 0.2) + 0.82 ∈ [1.00, 1.67]; Φ₃ = 2.16/(√L_Φ − 0.2) + 0.73 ∈ [1.00, 2.00] |
//! | EN 1991-2 Table 6.2 | L_Φ = L (one span); k·L_m ≥ max Lᵢ, k = 1.2/1.3/1.4/1.5 for 2/3/4/≥5 continuous spans |

use serde::{Deserialize, Serialize};

use super::StatsError;

/// AASHTO LRFD dynamic load allowance IM for all limit states but fatigue (Table 3.6.2.1-1).
pub const AASHTO_LRFD_IM: f64 = 0.33;
/// AASHTO LRFD IM for the fatigue and fracture limit state.
pub const AASHTO_LRFD_IM_FATIGUE: f64 = 0.15;
/// AASHTO LRFD IM for deck joints.
pub const AASHTO_LRFD_IM_DECK_JOINTS: f64 = 0.75;

fn positive(name: &str, v: f64) -> Result<(), StatsError> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(StatsError::InvalidParameter(format!(
            "{name} must be positive and finite, got {v}"
        )))
    }
}

/// AASHTO Standard Specifications (1996) §3.8.2.1: I = 15.24/(L + 38.1) ≤ 0.30, L = loaded span
/// length in m (the SI form of 50/(L + 125), L in ft).
pub fn aashto_standard_1996(span_m: f64) -> Result<f64, StatsError> {
    positive("span length", span_m)?;
    Ok((15.24 / (span_m + 38.1)).min(0.30))
}

/// AASHTO LRFD dynamic load allowance for the truck or tandem, strength/service limit states: 0.33.
pub fn aashto_lrfd() -> f64 {
    AASHTO_LRFD_IM
}

/// China JTG D60-2004 (and -2015) §4.3.2 impact coefficient μ from the fundamental frequency f (Hz):
/// 0.05 for f < 1.5; 0.1767 ln f − 0.0157 for 1.5 ≤ f ≤ 14; 0.45 for f > 14.
pub fn jtg_d60(f_hz: f64) -> Result<f64, StatsError> {
    positive("frequency", f_hz)?;
    Ok(if f_hz < 1.5 {
        0.05
    } else if f_hz <= 14.0 {
        0.1767 * f_hz.ln() - 0.0157
    } else {
        0.45
    })
}

/// OHBDC 1983 dynamic load allowance from the first flexural frequency f (Hz): 0.20 for f ≤ 1,
/// linear to 0.40 at 2.5, 0.40 up to 4.5, linear down to 0.25 at 6, 0.25 above.
pub fn ohbdc_1983(f_hz: f64) -> Result<f64, StatsError> {
    positive("frequency", f_hz)?;
    Ok(if f_hz <= 1.0 {
        0.20
    } else if f_hz < 2.5 {
        0.20 + 0.20 * (f_hz - 1.0) / 1.5
    } else if f_hz <= 4.5 {
        0.40
    } else if f_hz < 6.0 {
        0.40 - 0.15 * (f_hz - 4.5) / 1.5
    } else {
        0.25
    })
}

/// OHBDC 1991 (and CHBDC) dynamic load allowance by the number of axles of the design load:
/// 0.40 for one axle, 0.30 for two, 0.25 for three or more.
pub fn ohbdc_1991(axles: u32) -> Result<f64, StatsError> {
    match axles {
        0 => Err(StatsError::InvalidParameter(
            "number of axles must be at least 1".into(),
        )),
        1 => Ok(0.40),
        2 => Ok(0.30),
        _ => Ok(0.25),
    }
}

/// EN 1991-2 §6.4.5.2 railway dynamic factor for carefully maintained track,
/// Φ₂ = 1.44/(√L_Φ − 0.2) + 0.82, clamped to [1.00, 1.67]; L_Φ = determinant length in m.
pub fn eurocode_rail_phi2(l_phi_m: f64) -> Result<f64, StatsError> {
    positive("determinant length", l_phi_m)?;
    let d = l_phi_m.sqrt() - 0.2;
    Ok(if d <= 0.0 {
        1.67
    } else {
        (1.44 / d + 0.82).clamp(1.0, 1.67)
    })
}

/// EN 1991-2 §6.4.5.2 railway dynamic factor for standard maintenance,
/// Φ₃ = 2.16/(√L_Φ − 0.2) + 0.73, clamped to [1.00, 2.00].
pub fn eurocode_rail_phi3(l_phi_m: f64) -> Result<f64, StatsError> {
    positive("determinant length", l_phi_m)?;
    let d = l_phi_m.sqrt() - 0.2;
    Ok(if d <= 0.0 {
        2.0
    } else {
        (2.16 / d + 0.73).clamp(1.0, 2.0)
    })
}

/// EN 1991-2 Table 6.2 (cases 5.1 and 5.2): determinant length L_Φ (m) of a girder of one span
/// (L_Φ = L) or of n continuous spans: L_Φ = k·L_m with L_m the mean span and k = 1.2, 1.3, 1.4,
/// 1.5 for n = 2, 3, 4, ≥ 5, but not less than the longest span.
pub fn eurocode_determinant_length(spans_m: &[f64]) -> Result<f64, StatsError> {
    if spans_m.is_empty() {
        return Err(StatsError::InvalidParameter(
            "a determinant length needs at least one span".into(),
        ));
    }
    for &l in spans_m {
        positive("span length", l)?;
    }
    let n = spans_m.len();
    let max = spans_m.iter().cloned().fold(0.0, f64::max);
    if n == 1 {
        return Ok(max);
    }
    let k = match n {
        2 => 1.2,
        3 => 1.3,
        4 => 1.4,
        _ => 1.5,
    };
    let mean = spans_m.iter().sum::<f64>() / n as f64;
    Ok((k * mean).max(max))
}

/// 1 + I for an allowance I.
pub fn impact_coefficient(allowance: f64) -> f64 {
    1.0 + allowance
}

/// A road-bridge design code with the input its allowance depends on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "code", rename_all = "snake_case")]
pub enum DesignCode {
    /// AASHTO Standard 1996, by loaded span length (m).
    AashtoStandard1996 { span_m: f64 },
    /// AASHTO LRFD, IM = 0.33.
    AashtoLrfd,
    /// JTG D60-2004/2015, by fundamental frequency (Hz).
    JtgD60 { f_hz: f64 },
    /// OHBDC 1983, by first flexural frequency (Hz).
    Ohbdc1983 { f_hz: f64 },
    /// OHBDC 1991 / CHBDC, by number of axles.
    Ohbdc1991 { axles: u32 },
}

impl DesignCode {
    /// Short name for tables.
    pub fn name(&self) -> &'static str {
        match self {
            DesignCode::AashtoStandard1996 { .. } => "AASHTO-1996",
            DesignCode::AashtoLrfd => "AASHTO-LRFD",
            DesignCode::JtgD60 { .. } => "JTG-D60",
            DesignCode::Ohbdc1983 { .. } => "OHBDC-1983",
            DesignCode::Ohbdc1991 { .. } => "OHBDC-1991",
        }
    }

    /// The allowance I.
    pub fn allowance(&self) -> Result<f64, StatsError> {
        match *self {
            DesignCode::AashtoStandard1996 { span_m } => aashto_standard_1996(span_m),
            DesignCode::AashtoLrfd => Ok(aashto_lrfd()),
            DesignCode::JtgD60 { f_hz } => jtg_d60(f_hz),
            DesignCode::Ohbdc1983 { f_hz } => ohbdc_1983(f_hz),
            DesignCode::Ohbdc1991 { axles } => ohbdc_1991(axles),
        }
    }

    /// 1 + I.
    pub fn impact_coefficient(&self) -> Result<f64, StatsError> {
        self.allowance().map(impact_coefficient)
    }
}

/// One row of a code-comparison table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CodeAllowance {
    pub code: DesignCode,
    /// I.
    pub allowance: f64,
    /// 1 + I.
    pub impact_coefficient: f64,
}

/// The allowances of all road codes for one bridge: loaded span `span_m` (m), fundamental
/// (flexural) frequency `f1_hz` (Hz) and `axles` axles on the design vehicle.
pub fn compare_codes(
    span_m: f64,
    f1_hz: f64,
    axles: u32,
) -> Result<Vec<CodeAllowance>, StatsError> {
    [
        DesignCode::AashtoStandard1996 { span_m },
        DesignCode::AashtoLrfd,
        DesignCode::JtgD60 { f_hz: f1_hz },
        DesignCode::Ohbdc1983 { f_hz: f1_hz },
        DesignCode::Ohbdc1991 { axles },
    ]
    .into_iter()
    .map(|code| {
        let allowance = code.allowance()?;
        Ok(CodeAllowance {
            code,
            allowance,
            impact_coefficient: impact_coefficient(allowance),
        })
    })
    .collect()
}

//! Class templates for records that carry only an axle class (toll records): seed 004 Table 2's
//! typical Chinese trucks (national survey of ~70 000 vehicles), with documented variability.
//!
//! | axles | axle weights (kN), front to rear | spacings (m) | GVW (kN) |
//! |---|---|---|---|
//! | 2 | 40 / 100 | 5.5 | 140 |
//! | 3 | 50 / 70 / 130 | 3 / 5 | 250 |
//! | 4 | 45 / 100 / 110 / 110 | 3 / 6.5 / 1.4 | 365 |
//! | 5 | 45 / 130 / 100 / 100 / 100 | 3.5 / 4 / 1.4 / **1.4** | 475 |
//! | 6 | 45 / 75 / 130 / 100 / 100 / 100 | 2 / 2.5 / 7 / 1.4 / 1.4 | 550 |
//!
//! The seed lost one of the four 5-axle spacings; wvb takes the missing one as 1.4 m (the last three
//! axles carry equal 100 kN loads, i.e. a tridem at 1.4 m like the 6-axle truck's).
//!
//! Variability applied when a record is completed (so that a day of toll records is not 15 000
//! identical trucks): GVW × a lognormal factor of mean 1 and coefficient of variation
//! [`GVW_COV`] (its normal deviate truncated to ±3, the factor clamped to [0.4, 1.8]) unless the record gives its GVW; each axle's share of the
//! GVW × (1 + [`SHARE_COV`]·z) (renormalised); each spacing × (1 + [`SPACING_COV`]·z), z standard
//! normal truncated to ±3. The draw for data row `k` of a file uses
//! `seed::rng(seed::substream(TEMPLATE_SEED, k))` (`crate::shared::seed`), so reading is reproducible.
use crate::shared::seed::{rng, substream};
use crate::shared::DEFAULT_TRACK_WIDTH_M;
use crate::traffic::dist::Sampler;
use crate::traffic::record::{FilledFields, VehicleRecord};

/// Default speed given to a record without one: 100 km/h, the seed study's reference speed (m/s).
pub const DEFAULT_SPEED_MPS: f64 = 100.0 / 3.6;
/// Coefficient of variation of the template GVW factor.
pub const GVW_COV: f64 = 0.20;
/// Coefficient of variation of each axle's share of the GVW.
pub const SHARE_COV: f64 = 0.05;
/// Coefficient of variation of each axle spacing.
pub const SPACING_COV: f64 = 0.05;
/// Base seed of the template variability.
pub const TEMPLATE_SEED: u64 = 0x0004_7AB1_E200_0002;

/// A typical vehicle of one axle class.
#[derive(Debug, Clone, PartialEq)]
pub struct Template {
    /// Class label.
    pub class: &'static str,
    /// Axle weights, front to rear (N).
    pub axle_weights_n: Vec<f64>,
    /// Axle spacings (m).
    pub axle_spacings_m: Vec<f64>,
}

/// Seed 004 Table 2's template for `n_axles` (2–6), if any.
pub fn table2(n_axles: usize) -> Option<Template> {
    let (class, w, s): (&str, &[f64], &[f64]) = match n_axles {
        2 => ("2-axle", &[40.0, 100.0], &[5.5]),
        3 => ("3-axle", &[50.0, 70.0, 130.0], &[3.0, 5.0]),
        4 => ("4-axle", &[45.0, 100.0, 110.0, 110.0], &[3.0, 6.5, 1.4]),
        5 => (
            "5-axle",
            &[45.0, 130.0, 100.0, 100.0, 100.0],
            &[3.5, 4.0, 1.4, 1.4],
        ),
        6 => (
            "6-axle",
            &[45.0, 75.0, 130.0, 100.0, 100.0, 100.0],
            &[2.0, 2.5, 7.0, 1.4, 1.4],
        ),
        _ => return None,
    };
    Some(Template {
        class,
        axle_weights_n: w.iter().map(|kn| kn * 1e3).collect(),
        axle_spacings_m: s.to_vec(),
    })
}

fn trunc_z(s: &mut Sampler) -> f64 {
    s.trunc_normal(0.0, 1.0, -3.0, 3.0)
}

/// Completes missing weights and/or spacings of `r` (which has `n_axles` axles) from the Table 2
/// template with the variability above, drawn from the stream of data row `row`. `gvw_n`, when
/// given, fixes the GVW instead of the random factor. Sets `r.filled` accordingly. Returns `Err`
/// when there is no template for that axle count.
pub fn complete(
    r: &mut VehicleRecord,
    n_axles: usize,
    need_weights: bool,
    need_spacings: bool,
    gvw_n: Option<f64>,
    row: u64,
) -> Result<(), NoTemplate> {
    if !need_weights && !need_spacings {
        return Ok(());
    }
    let t = table2(n_axles).ok_or(NoTemplate { n_axles })?;
    let mut s = Sampler::new(rng(substream(TEMPLATE_SEED, row)));
    // Always draw in the same order so a row's values do not depend on which fields are missing.
    let lnf = {
        let s2 = (1.0 + GVW_COV * GVW_COV).ln();
        let z = trunc_z(&mut s);
        (-0.5 * s2 + s2.sqrt() * z).exp().clamp(0.4, 1.8)
    };
    let t_gvw: f64 = t.axle_weights_n.iter().sum();
    let shares: Vec<f64> = t
        .axle_weights_n
        .iter()
        .map(|w| (w / t_gvw * (1.0 + SHARE_COV * trunc_z(&mut s))).max(1e-3))
        .collect();
    let spacings: Vec<f64> = t
        .axle_spacings_m
        .iter()
        .map(|d| d * (1.0 + SPACING_COV * trunc_z(&mut s)))
        .collect();
    if need_weights {
        let gvw = gvw_n.unwrap_or(t_gvw * lnf);
        let tot: f64 = shares.iter().sum();
        r.axle_weights_n = shares
            .iter()
            .map(|sh| (sh / tot * gvw / 10.0).round() * 10.0)
            .collect();
        r.filled.axle_weights = true;
    }
    if need_spacings {
        r.axle_spacings_m = spacings
            .iter()
            .map(|d| (d * 1000.0).round() / 1000.0)
            .collect();
        r.filled.axle_spacings = true;
    }
    if r.class.is_none() {
        r.class = Some(t.class.to_string());
    }
    Ok(())
}

/// A toll record whose axle count has no Table 2 template.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("no class template for {n_axles} axles (templates exist for 2–6 axles)")]
pub struct NoTemplate {
    pub n_axles: usize,
}

/// A record skeleton whose weights/spacings are to be completed.
pub(crate) fn empty_record() -> VehicleRecord {
    VehicleRecord {
        time_s: 0.0,
        lane: 1,
        direction: crate::traffic::Direction::Increasing,
        speed_mps: DEFAULT_SPEED_MPS,
        axle_weights_n: Vec::new(),
        axle_spacings_m: Vec::new(),
        track_width_m: DEFAULT_TRACK_WIDTH_M,
        class: None,
        filled: FilledFields::default(),
    }
}

//! The outputs of one simulated event (`wvb simulate`).
//!
//! `histories.parquet`: `t_s` (s); per response point and quantity
//! `<point>_<quantity>_static_<unit>` and `<point>_<quantity>_dynamic_<unit>` (unit `m` for
//! displacement, `nm` for moment, N·m); per wheel `<vehicle>_axle<k>_<left|right|centre>_force_n`
//! (force on the deck, N, downward, 0 while the wheel is off the simulated road); per vehicle
//! `<vehicle>_body_acc_mps2` (body vertical acceleration, m/s²).
//!
//! With `[wind]` the histories gain `<point>_<quantity>_wind_<unit>`: the wind-only response R_w
//! on the same grid (the run starts `spin_up_s` before the event; docs/wind.md).
//!
//! `summary.json`: a list with one object per response point and quantity (`point`, `span`,
//! `quantity`, `unit`, `static_peak`, `dynamic_peak`, `impact_factor`, `t_dynamic_peak_s`; with
//! `[wind]` also `impact_factor_sub`, `impact_factor_tot`, `wind_mean`, `wind_rms`, `wind_peak`)
//! and one per vehicle (`vehicle`, `max_vehicle_acceleration` in m/s²).
use crate::bridge::{ModalBasis, Quantity};
use crate::output::table::{Column, Table};
use crate::response::Histories;
use crate::solver::SimResult;

/// Unit of a response quantity in column names (`m`, `nm`).
pub(crate) fn name_unit(q: Quantity) -> &'static str {
    match q {
        Quantity::Displacement => "m",
        Quantity::Moment => "nm",
    }
}

/// The histories table; `vehicle_name(i)` names vehicle i.
pub fn histories_table(
    basis: &ModalBasis,
    h: &Histories,
    vehicle_name: &dyn Fn(usize) -> String,
) -> Table {
    let mut t = Table::new().with("t_s", Column::F64(h.time.clone()));
    for (j, s) in basis.responses.iter().enumerate() {
        let unit = name_unit(s.quantity);
        t.push(
            &format!("{}_{}_static_{unit}", s.point, s.quantity.as_str()),
            Column::F64(h.static_values[j].clone()),
        );
        t.push(
            &format!("{}_{}_dynamic_{unit}", s.point, s.quantity.as_str()),
            Column::F64(h.dynamic_values[j].clone()),
        );
    }
    for (c, &(v, axle, lat)) in h.contact_labels.iter().enumerate() {
        let side = if lat > 0.0 {
            "left"
        } else if lat < 0.0 {
            "right"
        } else {
            "centre"
        };
        t.push(
            &format!("{}_axle{}_{side}_force_n", vehicle_name(v), axle + 1),
            Column::F64(h.contact_force[c].clone()),
        );
    }
    for (v, acc) in h.body_acceleration.iter().enumerate() {
        t.push(
            &format!("{}_body_acc_mps2", vehicle_name(v)),
            Column::F64(acc.clone()),
        );
    }
    t
}

/// Adds the wind-only response R_w of every response shape (`h`: the wind-only run's histories
/// on the grid of the coupled run).
pub fn add_wind_histories(t: &mut Table, basis: &ModalBasis, h: &Histories) {
    for (j, s) in basis.responses.iter().enumerate() {
        t.push(
            &format!(
                "{}_{}_wind_{}",
                s.point,
                s.quantity.as_str(),
                name_unit(s.quantity)
            ),
            Column::F64(h.dynamic_values[j].clone()),
        );
    }
}

/// The wind-on numbers of one response shape (docs/wind.md): (1 + I) = ext[R_wt − R_w]/ext[R_st]
/// (`sub`) and ext[R_wt − R̄_w]/ext[R_st] (`tot`), and the wind-only response's mean, standard
/// deviation and extreme on the side of the static peak.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindRow {
    pub impact_factor_sub: f64,
    pub impact_factor_tot: f64,
    pub mean: f64,
    pub rms: f64,
    pub peak: f64,
}

/// The summary list of `summary.json`; `wind`: one row per response shape of a wind-on run.
pub fn summary_json(
    basis: &ModalBasis,
    r: &SimResult,
    wind: Option<&[WindRow]>,
    vehicle_name: &dyn Fn(usize) -> String,
) -> serde_json::Value {
    let mut summary: Vec<serde_json::Value> = basis
        .responses
        .iter()
        .zip(&r.peaks)
        .enumerate()
        .map(|(j, (s, p))| {
            let mut row = serde_json::json!({
                "point": s.point, "span": s.span, "quantity": s.quantity.as_str(),
                "unit": s.quantity.unit(),
                "static_peak": p.static_peak(), "dynamic_peak": p.dynamic_peak(),
                "impact_factor": p.impact_factor(), "t_dynamic_peak_s": p.t_dynamic_peak(),
            });
            if let Some(w) = wind.and_then(|w| w.get(j)) {
                for (k, v) in [
                    ("impact_factor_sub", w.impact_factor_sub),
                    ("impact_factor_tot", w.impact_factor_tot),
                    ("wind_mean", w.mean),
                    ("wind_rms", w.rms),
                    ("wind_peak", w.peak),
                ] {
                    row[k] = serde_json::json!(v);
                }
            }
            row
        })
        .collect();
    for (v, acc) in r.max_vehicle_acceleration.iter().enumerate() {
        summary.push(
            serde_json::json!({ "vehicle": vehicle_name(v), "max_vehicle_acceleration": acc }),
        );
    }
    serde_json::Value::Array(summary)
}

//! The outputs of one simulated event (`wvb simulate`).
//!
//! `histories.parquet`: `t_s` (s); per response point and quantity
//! `<point>_<quantity>_static_<unit>` and `<point>_<quantity>_dynamic_<unit>` (unit `m` for
//! displacement, `nm` for moment, N·m); per wheel `<vehicle>_axle<k>_<left|right|centre>_force_n`
//! (force on the deck, N, downward, 0 while the wheel is off the simulated road); per vehicle
//! `<vehicle>_body_acc_mps2` (body vertical acceleration, m/s²).
//!
//! `summary.json`: a list with one object per response point and quantity (`point`, `span`,
//! `quantity`, `unit`, `static_peak`, `dynamic_peak`, `impact_factor`, `t_dynamic_peak_s`) and
//! one per vehicle (`vehicle`, `max_vehicle_acceleration` in m/s²).
use crate::bridge::{ModalBasis, Quantity};
use crate::output::table::{Column, Table};
use crate::response::Histories;
use crate::solver::SimResult;

/// Unit of a response quantity in column names (`m`, `nm`).
fn name_unit(q: Quantity) -> &'static str {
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

/// The summary list of `summary.json`.
pub fn summary_json(
    basis: &ModalBasis,
    r: &SimResult,
    vehicle_name: &dyn Fn(usize) -> String,
) -> serde_json::Value {
    let mut summary: Vec<serde_json::Value> = basis
        .responses
        .iter()
        .zip(&r.peaks)
        .map(|(s, p)| {
            serde_json::json!({
                "point": s.point, "span": s.span, "quantity": s.quantity.as_str(),
                "unit": s.quantity.unit(),
                "static_peak": p.static_peak(), "dynamic_peak": p.dynamic_peak(),
                "impact_factor": p.impact_factor(), "t_dynamic_peak_s": p.t_dynamic_peak(),
            })
        })
        .collect();
    for (v, acc) in r.max_vehicle_acceleration.iter().enumerate() {
        summary.push(
            serde_json::json!({ "vehicle": vehicle_name(v), "max_vehicle_acceleration": acc }),
        );
    }
    serde_json::Value::Array(summary)
}

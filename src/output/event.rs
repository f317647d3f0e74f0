//! The outputs of one simulated event (`wvb simulate`).
//!
//! `histories.parquet`: `t_s` (s); per response point and quantity
//! `<point>_<quantity>_static_<unit>` and `<point>_<quantity>_dynamic_<unit>` (unit `m` for
//! displacement and lateral, `nm` for moment, N·m, `rad` for torsion); per wheel `<vehicle>_axle<k>_<left|right|centre>_force_n`
//! (force on the deck, N, downward, 0 while the wheel is off the simulated road); per vehicle
//! `<vehicle>_body_acc_mps2` (body vertical acceleration, m/s²); per axle with two wheels
//! `<vehicle>_axle<k>_ltr` (load-transfer ratio |P_l − P_r|/(P_l + P_r)); per vehicle
//! `<vehicle>_friction_utilisation` (|ΣH|/ΣP), `<vehicle>_lateral_offset_m`, `<vehicle>_yaw_rad`
//! (body; 0 for models without the DOF) and `<vehicle>_seat_acc_{x,y,z}_mps2` (unweighted, vehicle
//! axes, at the seat offset); these vehicle columns only with vehicle outputs (`[vehicle_wind]`
//! or `contact = "unilateral"`). Columns of vehicles never in the simulation read 0.
//!
//! With `[wind]` the histories gain `<point>_<quantity>_wind_<unit>`: the wind-only response R_w
//! on the same grid (the run starts `spin_up_s` before the event; docs/wind.md).
//!
//! `summary.json`: a list with one object per response point and quantity (`point`, `span`,
//! `quantity`, `unit`, `static_peak`, `dynamic_peak`, `impact_factor`, `t_dynamic_peak_s`; with
//! `[wind]` also `impact_factor_sub`, `impact_factor_tot`, `wind_mean`, `wind_rms`, `wind_peak`)
//! and one per vehicle (`vehicle`, `max_vehicle_acceleration` in m/s², and its safety and
//! comfort: `min_wheel_force_n`, `lift_off_wheel` (`axle<k>_<side>` or null), `lift_off_t_s`,
//! `max_ltr`, `max_friction_utilisation`, `max_lateral_offset_m`, `max_yaw_rad`, `a_wx_mps2`,
//! `a_wy_mps2`, `a_wz_mps2`, `a_v_mps2`, `comfort_level`, `accident_overturning`,
//! `accident_side_slip`, `accident_yaw`; docs/vehicles.md; with vehicle outputs only).
use crate::bridge::{ModalBasis, Quantity};
use crate::output::table::{Column, Table};
use crate::response::Histories;
use crate::solver::SimResult;
use crate::vehicle::VehicleModel;

/// Unit of a response quantity in column names (`m`, `nm`, `rad`).
pub(crate) fn name_unit(q: Quantity) -> &'static str {
    match q {
        Quantity::Displacement | Quantity::Lateral => "m",
        Quantity::Moment => "nm",
        Quantity::Torsion => "rad",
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
        let side = side_name(lat);
        let wheel = format!("{}_axle{}_{side}", vehicle_name(v), axle + 1);
        t.push(
            &format!("{wheel}_force_n"),
            Column::F64(h.contact_force[c].clone()),
        );
        t.push(
            &format!("{wheel}_deck_m"),
            Column::F64(h.contact_deck[c].clone()),
        );
        t.push(
            &format!("{wheel}_roughness_m"),
            Column::F64(h.contact_roughness[c].clone()),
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

/// Adds the vehicle safety and comfort histories (scenarios with vehicle outputs: `[vehicle_wind]`
/// or unilateral tyres).
pub fn add_vehicle_histories(t: &mut Table, h: &Histories, vehicle_name: &dyn Fn(usize) -> String) {
    for (k, &(v, axle)) in h.ltr_labels.iter().enumerate() {
        t.push(
            &format!("{}_axle{}_ltr", vehicle_name(v), axle + 1),
            Column::F64(h.axle_ltr[k].clone()),
        );
    }
    for v in 0..h.friction_utilisation.len() {
        let name = vehicle_name(v);
        for (key, x) in [
            ("friction_utilisation", &h.friction_utilisation[v]),
            ("lateral_offset_m", &h.lateral_offset[v]),
            ("yaw_rad", &h.yaw[v]),
            ("seat_acc_x_mps2", &h.seat_acceleration[v][0]),
            ("seat_acc_y_mps2", &h.seat_acceleration[v][1]),
            ("seat_acc_z_mps2", &h.seat_acceleration[v][2]),
        ] {
            t.push(&format!("{name}_{key}"), Column::F64(x.clone()));
        }
    }
}

/// `left`, `right` or `centre` for a wheel's lateral offset (vehicle axes).
fn side_name(lat: f64) -> &'static str {
    if lat > 0.0 {
        "left"
    } else if lat < 0.0 {
        "right"
    } else {
        "centre"
    }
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

/// The per-response rows of `summary.json` (road and rail events): point, span, quantity,
/// unit, the static and dynamic peaks, (1 + I) and its time; with `wind` (one row per response
/// shape of a wind-on run) also (1 + I) sub and tot and the wind-only mean, RMS and peak.
pub fn response_rows(
    basis: &ModalBasis,
    peaks: &[crate::response::Peaks],
    wind: Option<&[WindRow]>,
) -> Vec<serde_json::Value> {
    basis
        .responses
        .iter()
        .zip(peaks)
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
        .collect()
}

/// The summary list of `summary.json`; `wind`: one row per response shape of a wind-on run;
/// `models`: with vehicle outputs, each placement's vehicle model (for the wheel names).
pub fn summary_json(
    basis: &ModalBasis,
    r: &SimResult,
    wind: Option<&[WindRow]>,
    vehicle_name: &dyn Fn(usize) -> String,
    models: Option<&[&VehicleModel]>,
) -> serde_json::Value {
    let mut summary = response_rows(basis, &r.peaks, wind);
    for (v, acc) in r.max_vehicle_acceleration.iter().enumerate() {
        let mut row =
            serde_json::json!({ "vehicle": vehicle_name(v), "max_vehicle_acceleration": acc });
        if let (Some(o), Some(m)) = (r.vehicles.get(v), models.and_then(|m| m.get(v))) {
            let wheel = o.lift_off.map(|(c, _)| {
                let c = &m.contacts[c];
                format!("axle{}_{}", c.axle + 1, side_name(c.lateral))
            });
            let a = o.accidents;
            for (k, x) in [
                ("min_wheel_force_n", serde_json::json!(o.min_wheel_force)),
                ("lift_off_wheel", serde_json::json!(wheel)),
                (
                    "lift_off_t_s",
                    serde_json::json!(o.lift_off.map(|(_, t)| t)),
                ),
                ("max_ltr", serde_json::json!(o.max_ltr)),
                (
                    "max_friction_utilisation",
                    serde_json::json!(o.max_friction),
                ),
                ("max_lateral_offset_m", serde_json::json!(o.max_offset)),
                ("max_yaw_rad", serde_json::json!(o.max_yaw)),
                ("a_wx_mps2", serde_json::json!(o.a_w[0])),
                ("a_wy_mps2", serde_json::json!(o.a_w[1])),
                ("a_wz_mps2", serde_json::json!(o.a_w[2])),
                ("a_v_mps2", serde_json::json!(o.a_v)),
                ("comfort_level", serde_json::json!(o.comfort_level)),
                ("accident_overturning", serde_json::json!(a.overturning)),
                ("accident_side_slip", serde_json::json!(a.side_slip)),
                ("accident_yaw", serde_json::json!(a.yaw)),
            ] {
                row[k] = x;
            }
        }
        summary.push(row);
    }
    serde_json::Value::Array(summary)
}

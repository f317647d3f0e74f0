//! The modes table (`modes.parquet` of `wvb modal`): one row per mode of a modal basis.
//!
//! Columns: `mode` (u32, from 1), `frequency_hz`, `period_s`, `damping_ratio`, `direction`
//! (categorical: longitudinal, lateral, vertical, torsion), `symmetry` (categorical: symmetric,
//! antisymmetric or empty), the kinetic-energy fractions `frac_longitudinal`, `frac_lateral`,
//! `frac_vertical`, `frac_torsion`, and `description` ("symmetric vertical").
use crate::bridge::ModalBasis;
use crate::output::table::{Column, Table};

/// The modes table of a basis.
pub fn modes_table(basis: &ModalBasis) -> Table {
    let m = &basis.modes;
    let f = |g: &dyn Fn(usize) -> f64| Column::F64((0..m.len()).map(g).collect());
    Table::new()
        .with("mode", Column::U32((1..=m.len() as u32).collect()))
        .with("frequency_hz", f(&|i| m[i].frequency_hz))
        .with("period_s", f(&|i| 1.0 / m[i].frequency_hz))
        .with("damping_ratio", f(&|i| basis.zeta[i]))
        .with(
            "direction",
            Column::Cat(m.iter().map(|x| x.direction.as_str().into()).collect()),
        )
        .with(
            "symmetry",
            Column::Cat(m.iter().map(|x| x.symmetry.as_str().into()).collect()),
        )
        .with("frac_longitudinal", f(&|i| m[i].fractions[0]))
        .with("frac_lateral", f(&|i| m[i].fractions[1]))
        .with("frac_vertical", f(&|i| m[i].fractions[2]))
        .with("frac_torsion", f(&|i| m[i].fractions[3]))
        .with(
            "description",
            Column::Str(m.iter().map(description).collect()),
        )
}

/// "symmetric vertical", "lateral", …
pub fn description(m: &crate::bridge::modal::ModeInfo) -> String {
    format!("{} {}", m.symmetry.as_str(), m.direction.as_str())
        .trim()
        .to_string()
}

//! Reference problems shared by the criterion benchmarks and `wvb bench`.

use anyhow::Result;

use crate::bridge::config::midspan_points;
use crate::bridge::config::{girder, GirderConfig};
use crate::bridge::eigen::{self, EigenMethod, EigenRequest};
use crate::bridge::{Damping, ModalBasis};
use crate::shared::GRAVITY as G;
use crate::solver::{Direction, Event, Placement, SolverOptions};
use crate::validate::bench_section;
use crate::vehicle::library::{ModelKind, VehicleSpec};

/// The coupled benchmark: a 30–40–30 m continuous beam (pinned, E = 2.943e10 Pa,
/// I = 2.9 m⁴, 2303 kg/m, undamped; 200 elements, 20 modes) crossed by 20 planar two-axle
/// vehicles (body 20 t, pitch inertia 1.5e5 kg·m², axle spacing 5 m, suspension 1.2e6 N/m and
/// 3e4 N·s/m, unsprung 800 kg per axle, tyre 3.5e6 N/m) 40 m apart at 20 m/s, smooth road,
/// 60 s at Δt = 0.005 s.
pub fn coupled_case() -> Result<(ModalBasis, Event, SolverOptions)> {
    let spans = [30.0, 40.0, 30.0];
    let cfg = GirderConfig {
        spans: spans.to_vec(),
        elements_per_span: None,
        element_length: Some(0.5),
        section: bench_section(),
        planar: true,
    };
    let model = girder(&cfg)?;
    debug_assert_eq!(model.elements.len(), 200);
    let asm = model.assemble()?;
    let eig = eigen::solve(
        &asm,
        &EigenRequest {
            n_modes: 20,
            f_max_hz: None,
            method: EigenMethod::Auto,
        },
    )?;
    let basis = ModalBasis::from_fe(
        &model,
        &asm,
        &eig,
        &Damping::default(),
        &midspan_points(&spans),
    )?;
    let axle = (10_000.0 + 800.0) * G;
    let spec = VehicleSpec {
        axle_weights: vec![axle, axle],
        axle_spacings: vec![5.0],
        mass: Some(20_000.0),
        k: Some(1.2e6),
        c: Some(3e4),
        unsprung_mass: Some(800.0),
        tyre_k: Some(3.5e6),
        pitch_inertia: Some(1.5e5),
        ..VehicleSpec::of(ModelKind::HalfCar)
    };
    let event = Event {
        models: vec![spec.build("half_car")?],
        placements: (0..20)
            .map(|i| Placement {
                model: 0,
                lane_y: 0.0,
                direction: Direction::Increasing,
                speed: 20.0,
                entry_time: 2.0 * i as f64,
            })
            .collect(),
    };
    // the last vehicle leaves at 38 + 105/20 s; free vibration fills the 60 s
    let opts = SolverOptions {
        dt: 0.005,
        free_vibration: 60.0 - (38.0 + 105.0 / 20.0),
        ..Default::default()
    };
    Ok((basis, event, opts))
}

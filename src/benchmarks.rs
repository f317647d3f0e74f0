//! Reference problems shared by the criterion benchmarks and `wvb bench`.

use anyhow::Result;

use crate::bridge::config::midspan_points;
use crate::bridge::config::{girder, GirderConfig};
use crate::bridge::eigen::{self, EigenMethod, EigenRequest};
use crate::bridge::{Damping, ModalBasis};
use crate::linalg::DMat;
use crate::shared::GRAVITY as G;
use crate::solver::{Direction, Event, ModalExtras, ModalLag, Placement, SolverOptions};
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

/// Extras of aeroelastic size for a basis (the wind case's solver cost): full non-symmetric N×N
/// added mass (≈ 1 % of the modal mass), damping (≈ 0.2 % critical of mode 1) and stiffness
/// (≈ 1 % of ω₁²) and two lag states (decays 0.5 and 2 /s), with deterministic entries.
pub fn coupled_extras(basis: &ModalBasis) -> ModalExtras {
    let n = basis.n_modes();
    let w1 = basis.omega[0];
    let pattern = |scale: f64, seed: f64| {
        let mut m = DMat::zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                m[(i, j)] = scale * (seed + 7.0 * i as f64 + 3.0 * j as f64).sin() / n as f64;
            }
        }
        m
    };
    ModalExtras {
        m: Some(pattern(0.01, 0.1)),
        c: Some(pattern(0.004 * w1, 0.2)),
        k: Some(pattern(0.01 * w1 * w1, 0.3)),
        lags: [0.5, 2.0]
            .iter()
            .enumerate()
            .map(|(l, &decay)| ModalLag {
                decay,
                input: pattern(0.01 * w1 * decay, 0.4 + l as f64),
            })
            .collect(),
        explicit: false,
    }
}

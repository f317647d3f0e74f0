//! The rigid-road 3-D truck of the vehicle tests (tests/unilateral.rs, tests/vehicle_safety.rs).

/// The scenario with tyre law `contact` (`bilateral` or `unilateral`). A single-span girder;
/// the truck (lane 1, 20 m/s) starts 6 km before the deck and stays on the rigid, smooth
/// approach road for the whole run. The lateral springs sit at road level
/// (`lateral_spring_height = 0`), so the side force reaches the road where the accident tool's
/// moment is taken (docs/vehicles.md, B-2 note), and the axle stiffnesses scale with the axle
/// loads, so every windward wheel unloads in proportion to its static load.
/// The driver's seat is 2 m ahead of, 0.5 m left of and 1 m above the centre of gravity.
pub fn scenario(contact: &str) -> String {
    format!(
        r#"
name = "rigid_road_truck"
[bridge]
lanes = [-1.75, 1.75]
[bridge.girder]
spans = [30.0]
elements_per_span = 10
[bridge.girder.section]
e = 3.45e10
a = 6.0
iy = 3.2
iz = 60.0
j = 8.0
mass_per_length = 16000.0
mass_inertia_per_length = 250000.0
[bridge.modes]
n_modes = 2
[bridge.damping]
type = "constant"
ratio = 0.02
[solver]
dt = 0.005
approach = 6000.0
contact = "{contact}"
[[vehicles]]
name = "truck"
lane = 1
speed = 20.0
entry_time = 300.0
[vehicles.model]
kind = "truck3d"
axle_weights = [30e3, 60e3]
axle_spacings = [5.0]
track_width = 1.8
seat_offset_m = [2.0, 0.5, 1.0]
[vehicles.model.suspension]
lateral_spring_height = 0.0
[vehicle_wind]
[vehicle_wind.classes.t1]
coefficients = "T1"
weight_n = 90e3
track_m = 1.8
vehicles = ["truck"]
"#
    )
}

use wvb::bridge::ModalBasis;
use wvb::scenario::vehicle_wind::SteadyVehicleWind;
use wvb::scenario::Scenario;
use wvb::solver::{simulate, Event, ModalExtras, SimResult, SolverOptions};

/// A scenario with its modal basis, event and solver options (histories on, run to `t_end`).
pub struct Case {
    pub sc: Scenario,
    pub basis: ModalBasis,
    pub event: Event,
    pub opts: SolverOptions,
}

impl Case {
    pub fn new(text: &str, t_end: f64) -> Self {
        let sc = Scenario::parse(text, "test").unwrap();
        let basis = sc.modal_basis().unwrap();
        let event = sc.event().unwrap();
        let mut opts = sc.solver_options(&basis, &event.models).unwrap();
        opts.t_end = Some(t_end);
        opts.record_histories = true;
        Self {
            sc,
            basis,
            event,
            opts,
        }
    }

    /// The event on the smooth road under the scenario's steady vehicle wind of `u` m/s towards
    /// `toward`·Y, ramped in over `ramp` (s): the result and the loads.
    pub fn crosswind(
        &self,
        u: f64,
        toward: f64,
        ramp: (f64, f64),
    ) -> (SimResult, SteadyVehicleWind) {
        let mut loads = SteadyVehicleWind::for_scenario(&self.sc, &self.event, u, toward).unwrap();
        loads.ramp = Some(ramp);
        let r = simulate(
            &self.basis,
            &ModalExtras::default(),
            &self.event,
            &wvb::field::RoadProfile::smooth(),
            &self.opts,
            &mut loads,
        )
        .unwrap();
        (r, loads)
    }
}

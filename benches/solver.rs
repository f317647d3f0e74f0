//! Criterion benchmarks of the coupled reference problem (see `wvb::benchmarks::coupled_case`):
//! 12 000 Newmark steps, 20 modes, 20 half-car vehicles, single thread (target: under 50 ms),
//! and the same with aeroelastic-size modal extras (`wvb::benchmarks::coupled_extras`: full
//! added mass, damping, stiffness and two lag states), the cost of the wind case's full
//! effective-matrix path.
use criterion::{criterion_group, criterion_main, Criterion};
use wvb::field::RoadProfile;
use wvb::solver::{simulate, ModalExtras, NoLoads, Status};

fn coupled(c: &mut Criterion) {
    let (basis, event, opts) = wvb::benchmarks::coupled_case().expect("benchmark case");
    let road = RoadProfile::smooth();
    let extras = wvb::benchmarks::coupled_extras(&basis);
    for (name, ex) in [
        ("coupled_30_40_30_20_vehicles_60s", ModalExtras::default()),
        ("coupled_30_40_30_20_vehicles_60s_with_extras", extras),
    ] {
        let r = simulate(&basis, &ex, &event, &road, &opts, &mut NoLoads).expect("simulation");
        assert_eq!(r.status, Status::Ok, "{name}");
        println!(
            "{name}: {:.2} coupling iterations per step",
            r.mean_iterations
        );
        c.bench_function(name, |b| {
            b.iter(|| {
                simulate(&basis, &ex, &event, &road, &opts, &mut NoLoads).expect("simulation")
            })
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = coupled
}
criterion_main!(benches);

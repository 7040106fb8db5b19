//! The tire law: one tire (`TireModel::forces`, which runs the four-lane
//! law with the tire in every lane, plus the kinematic slip) and four tires
//! side by side (`TireLanes::stage_forces`, what an element's ground contact
//! runs 4 times a step: once per RK4 stage); a driven rear tire of the
//! tractor at work, 10 % slip, 2 degrees of slip angle, in every lane.
//! `cargo bench -p mechanics`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use mechanics::tire::{ContactKinematics, ContactLanes, ExpMemo, TireLanes, TireModel};
use mechanics::{Ground, Tire};

fn tire_law(c: &mut Criterion) {
    let tire = TireModel::new(&Tire::default(), &Ground::default());
    let contact = ContactKinematics {
        deflection: 0.07,
        deflection_rate: 0.001,
        vx: 2.8,
        vy: -0.1,
        omega: 3.0,
        slip_state: 0.1,
        lateral_state: 0.035,
    };
    c.bench_function("tire law", |b| b.iter(|| tire.forces(black_box(&contact))));
    let four = TireLanes::new([&tire; 4]);
    let lanes = ContactLanes::splat(&contact);
    let mut memo = ExpMemo::default();
    c.bench_function("tire law, four lanes", |b| {
        b.iter(|| four.stage_forces(black_box(&lanes), &mut memo))
    });
}

criterion_group!(benches, tire_law);
criterion_main!(benches);

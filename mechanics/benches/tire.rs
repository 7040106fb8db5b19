//! One evaluation of the tire law (`TireModel::forces`), which an element's
//! step runs 16 times (4 wheels x 4 RK4 stages): a driven rear tire of the
//! tractor at work, 10 % slip, 2 degrees of slip angle.
//! `cargo bench -p mechanics`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use mechanics::tire::{ContactKinematics, TireModel};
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
}

criterion_group!(benches, tire_law);
criterion_main!(benches);

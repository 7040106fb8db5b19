//! One `do_step` of 1 ms of the seeder at work: 2.8 m/s with the openers in
//! and the cart hitch's pull of the default layout at 30 s held on D_hf.
//! `cargo bench -p fmu-seeder`; `master bench` measures the same step
//! through fmi2DoStep (docs/master.md, Speed).

use criterion::{Criterion, criterion_group, criterion_main};
use element::testing::Harness;

fn do_step(c: &mut Criterion) {
    let mut h = Harness::new(fmu_seeder::definition(), &[("v0", 2.8)]).unwrap();
    h.set("lowered", 1.0);
    h.set("D_hf.Fx", 31_931.0);
    h.set("D_hf.Fz", -1_739.0);
    h.run(2000, 1e-3);
    c.bench_function("seeder do_step 1 ms", |b| {
        b.iter_custom(|n| h.time_steps(n, 1e-3))
    });
}

criterion_group!(benches, do_step);
criterion_main!(benches);

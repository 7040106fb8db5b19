//! One `do_step` of 1 ms of the tractor at work: 2.8 m/s with the drawbar
//! pull of the default layout at 30 s (the hopper and seeder behind it)
//! held on D_hr. `cargo bench -p fmu-tractor`; `master bench` measures the
//! same step through fmi2DoStep (docs/master.md, Speed).

use criterion::{Criterion, criterion_group, criterion_main};
use element::testing::Harness;

fn do_step(c: &mut Criterion) {
    let mut h = Harness::new(fmu_tractor::definition(), &[("v0", 2.8)]).unwrap();
    h.set("speed_ref", 2.8);
    h.set("D_hr.Fx", -51_037.0);
    h.set("D_hr.Fz", 5_586.0);
    h.run(2000, 1e-3);
    c.bench_function("tractor do_step 1 ms", |b| {
        b.iter_custom(|n| h.time_steps(n, 1e-3))
    });
}

criterion_group!(benches, do_step);
criterion_main!(benches);

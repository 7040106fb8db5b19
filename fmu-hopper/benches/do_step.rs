//! One `do_step` of 1 ms of the hopper at work: 2.8 m/s, seed flowing out,
//! with the hitch forces of the default layout at 30 s held on its ports
//! (the drawbar pulling D_hf, the seeder holding D_hr back).
//! `cargo bench -p fmu-hopper`; `master bench` measures the same step
//! through fmi2DoStep (docs/master.md, Speed).

use criterion::{Criterion, criterion_group, criterion_main};
use element::testing::Harness;

fn do_step(c: &mut Criterion) {
    let mut h = Harness::new(fmu_hopper::definition(), &[("v0", 2.8)]).unwrap();
    h.set("seed_outflow", 0.37);
    h.set("D_hf.Fx", 51_037.0);
    h.set("D_hf.Fz", -5_586.0);
    h.set("D_hr.Fx", -31_931.0);
    h.set("D_hr.Fz", 1_739.0);
    h.run(2000, 1e-3);
    c.bench_function("hopper do_step 1 ms", |b| {
        b.iter_custom(|n| h.time_steps(n, 1e-3))
    });
}

criterion_group!(benches, do_step);
criterion_main!(benches);

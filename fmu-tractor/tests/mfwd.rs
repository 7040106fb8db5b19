//! Declutching the front axle (`mfwd` false): rear-wheel drive, front wheels
//! rolling freely, as seed 001's model has its tractor.

use element::testing::Harness;
use fmu_tractor::{Tractor, definition};

/// The tractor alone at a steady 2.5 m/s on level ground after 15 s.
fn cruising(mfwd: bool) -> Harness<Tractor> {
    let mut h = Harness::new(
        definition(),
        &[("v0", 2.5), ("mfwd", f64::from(u8::from(mfwd)))],
    )
    .unwrap();
    h.set("speed_ref", 2.5);
    h.run(15_000, 1e-3);
    h
}

#[test]
fn a_declutched_front_axle_only_rolls() {
    // A wheel on its own bearing carries no torque, so in steady rolling
    // its traction force is zero (no slip) and its ground force is the
    // rolling resistance alone, Fx = -f Fz (which this model applies at the
    // hub, not through the spin). Tolerances: the governor's residual
    // oscillation after 15 s leaves ~1e-5 of the load.
    let h = cruising(false);
    let f = h.get("ground.f");
    assert!((h.get("speed") - 2.5).abs() < 1e-3, "{}", h.get("speed"));
    for i in [1, 2] {
        let fx = h.get(&format!("wheel[{i}].Fx"));
        let fz = h.get(&format!("wheel[{i}].Fz"));
        let slip = h.get(&format!("wheel[{i}].slip"));
        assert!(
            (fx / fz + f).abs() < 1e-4,
            "wheel[{i}]: Fx/Fz = {}",
            fx / fz
        );
        assert!(slip.abs() < 1e-4, "wheel[{i}]: slip {slip}");
    }
    // the rear axle pulls the whole rolling resistance: sum Fx = 0
    let total: f64 = (1..=4).map(|i| h.get(&format!("wheel[{i}].Fx"))).sum();
    let weight: f64 = (1..=4).map(|i| h.get(&format!("wheel[{i}].Fz"))).sum();
    assert!(total.abs() < 1e-4 * weight, "sum Fx = {total} N");
}

#[test]
fn engaged_the_front_axle_drives() {
    // With the MFWD's 3 % lead the front tires run faster than the ground
    // and push: positive slip, Fx above the rolling resistance.
    let h = cruising(true);
    let f = h.get("ground.f");
    for i in [1, 2] {
        let fx = h.get(&format!("wheel[{i}].Fx"));
        let fz = h.get(&format!("wheel[{i}].Fz"));
        assert!(fx / fz > -f + 0.01, "wheel[{i}]: Fx/Fz = {}", fx / fz);
        assert!(h.get(&format!("wheel[{i}].slip")) > 0.0);
    }
}

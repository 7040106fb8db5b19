//! The hopper against independent truths: statics on its tires, conservation
//! of product mass, free fall when carried with nothing holding it.

use approx::assert_relative_eq;
use element::testing::Harness;
use fmu_hopper::{EMPTY_MASS, FULL_MASS, Hopper, definition};
use mechanics::GRAVITY;

fn hopper(params: &[(&str, f64)]) -> Harness<Hopper> {
    Harness::new(definition(), params).unwrap()
}

#[test]
fn full_cart_rests_on_its_tires_with_deflection_load_over_stiffness() {
    let mut h = hopper(&[]);
    // 2 s of rest at 10 ms communication steps: the placement was static, so
    // nothing may move; checks of equilibrium in element::testing.
    h.run(200, 0.01);
    let front = h.assert_static_equilibrium(1e-4);
    assert_relative_eq!(h.get("total_mass"), FULL_MASS, max_relative = 1e-12);
    // Lever rule without the pitch: the product (13862 kg at tank.x = -0.5 m)
    // puts the centre of mass at x_c = -0.3699 m; axles at +2.0 / -1.8 m give
    // (x_c + 1.8) / 3.8 = 0.3763. The ~6 mrad pitch of the body (rear tires
    // sink more) moves the 2 m high centre of mass ~12 mm, 1 % of this share.
    let xc = (FULL_MASS - EMPTY_MASS) * -0.5 / FULL_MASS;
    assert_relative_eq!(front, (xc + 1.8) / 3.8, max_relative = 0.02);
    // 2 s later still at rest (within 0.1 mm/s)
    let speed = (h.get("vx").powi(2) + h.get("vy").powi(2) + h.get("vz").powi(2)).sqrt();
    assert!(speed < 1e-4, "speed {speed}");
}

#[test]
fn product_falls_by_the_integral_of_seed_outflow() {
    let mut h = hopper(&[]);
    let m0 = h.get("product_mass");
    assert_eq!(m0, FULL_MASS - EMPTY_MASS);
    // 20 kg/s for 5 s, then 4 kg/s for 2.5 s: 100 + 10 kg leave
    h.set("seed_outflow", 20.0);
    h.run(500, 0.01);
    h.set("seed_outflow", 4.0);
    h.run(250, 0.01);
    // then none for 10 s, so the lighter body settles (while the mass falls
    // it rises slowly on its tires; the stop of the flow leaves a bounce of
    // ~1e-5 of the load that decays with the tires' ~3 % damping ratio)
    h.set("seed_outflow", 0.0);
    h.run(1000, 0.01);
    assert_relative_eq!(h.get("product_mass"), m0 - 110.0, max_relative = 1e-12);
    assert_relative_eq!(h.get("total_mass"), FULL_MASS - 110.0, max_relative = 1e-12);
    // the body integrates with that mass, and still rests on its tires
    let chassis = h.model.chassis();
    assert_relative_eq!(
        chassis.params().mass,
        FULL_MASS - 110.0,
        max_relative = 1e-12
    );
    let (_, _, com) = h.model.physics().mass_properties();
    assert_eq!(chassis.params().com, com);
    h.assert_static_equilibrium(1e-4);
    assert!(h.events.is_empty());
}

#[test]
fn product_clamps_at_zero_and_the_event_is_logged_once() {
    let mut h = hopper(&[("product_mass0", 100.0)]);
    h.set("seed_outflow", 30.0);
    h.run(100, 0.1); // 10 s: 300 kg asked for, 100 kg there
    assert_eq!(h.get("product_mass"), 0.0);
    assert_relative_eq!(h.get("total_mass"), EMPTY_MASS, max_relative = 1e-12);
    assert_eq!(h.events.len(), 1, "{:?}", h.events);
    assert!(h.events[0].contains("empty"), "{}", h.events[0]);
    // empty: the centre of mass is back at the empty cart's
    let (mass, _, com) = h.model.physics().mass_properties();
    assert_eq!((mass, com.norm()), (EMPTY_MASS, 0.0));
}

#[test]
fn product_level_sinks_as_it_empties() {
    // Half full, the product fills the lower half of the tank box: its centre
    // of mass is a quarter of the box height below the box centre.
    let full = FULL_MASS - EMPTY_MASS;
    let h = hopper(&[("product_mass0", 0.5 * full)]);
    let (mass, _, com) = h.model.physics().mass_properties();
    let product_z = 0.9 - 1.65 / 4.0;
    assert_relative_eq!(mass, EMPTY_MASS + 0.5 * full, max_relative = 1e-12);
    assert_relative_eq!(com.z, 0.5 * full * product_z / mass, max_relative = 1e-12);
    assert_relative_eq!(com.x, 0.5 * full * -0.5 / mass, max_relative = 1e-12);
}

#[test]
fn carried_hopper_has_no_tire_forces_and_falls_freely_unheld() {
    let mut h = hopper(&[("carried", 1.0), ("h_cg", 2.5)]);
    // with no ground contact the centre of mass of cart + product starts at h_cg
    assert_eq!(h.get("z"), 2.5);
    let t = 0.5;
    h.run(50, 0.01);
    for i in 1..=4 {
        for f in ["Fx", "Fy", "Fz", "deflection"] {
            assert_eq!(h.get(&format!("wheel[{i}].{f}")), 0.0, "wheel[{i}].{f}");
        }
    }
    // nothing holds it: free fall, z = h_cg - g t^2 / 2 (RK4 is exact on it)
    assert_relative_eq!(h.get("z"), 2.5 - 0.5 * GRAVITY * t * t, max_relative = 1e-9);
}

#[test]
fn more_product_than_the_tank_holds_is_rejected_by_name() {
    let err = Harness::<Hopper>::new(definition(), &[("product_mass0", 20_000.0)])
        .err()
        .unwrap();
    // the hopper's own error, with the numbers
    let overfull = err.downcast_ref::<fmu_hopper::HopperError>();
    assert!(
        matches!(overfull, Some(fmu_hopper::HopperError::Overfull { product, .. }) if *product == 20_000.0),
        "{err:?}"
    );
    let msg = err.to_string();
    assert!(msg.contains("product_mass0") && msg.contains("product_capacity"));
}

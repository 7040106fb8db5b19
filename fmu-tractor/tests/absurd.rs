//! What makes no physical sense is refused: parameters beyond their
//! declared range (a tire 1e4 times too stiff once made the tractor fly
//! 28 m up in 2 s with status OK), and a step that ends in an absurd state
//! returns an error instead of fmi2OK.

use element::testing::Harness;
use fmu_tractor::{Tractor, definition};

#[test]
fn parameters_beyond_their_declared_range_are_refused() {
    for (name, value) in [
        ("tire_f.stiffness", 1e12),
        ("tire_r.damping", 1e9),
        ("tire_f.radius", 30.0),
        ("mass", 1e9),
        ("D_hr.px", -500.0),
        ("axle_f.track", 100.0),
    ] {
        let e = match Harness::<Tractor>::new(definition(), &[(name, value)]) {
            Ok(_) => panic!("{name} = {value} accepted"),
            Err(e) => e.to_string(),
        };
        assert!(e.contains(name), "{name}: {e}");
    }
}

#[test]
fn a_step_into_an_absurd_state_is_an_error() {
    // 1 MN pulling the front hitch up (six times the tractor's weight): the
    // body leaves the ground; once every wheel is more than its diameter
    // above it the step fails instead of integrating the flight
    let mut h = Harness::<Tractor>::new(definition(), &[]).unwrap();
    h.set("D_hf.Fz", 1e6);
    let mut failed = None;
    for _ in 0..300 {
        if let Err(e) = h.step(0.01) {
            failed = Some(e.to_string());
            break;
        }
    }
    let e = failed.expect("the tractor flew for 3 s with status OK");
    assert!(
        e.contains("absurd state") && e.contains("left the ground"),
        "{e}"
    );
    assert!(h.get("z") < 10.0, "z = {}", h.get("z"));
}

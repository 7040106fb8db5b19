//! Where the draft points: against the opener's velocity (default) or along
//! the opener line (`draft.along_axis`, seed 001's working resistance).

use element::testing::Harness;
use fmu_seeder::definition;

/// A drill rolling at 2.5 m/s with no side force from tires or soil,
/// given a sideways velocity by a 0.2 s lateral push on both ports (10 kN
/// at D_hf 6 m ahead, 20 kN at D_hr 3 m behind: no yaw moment); returns the
/// world lateral speed right after the push and 2 s later.
fn slide(along_axis: bool) -> (f64, f64) {
    let mut h = Harness::new(
        definition(),
        &[
            ("v0", 2.5),
            ("lowered", 1.0),
            ("tire_f.cornering", 0.0),
            ("tire_r.cornering", 0.0),
            ("soil.lateral_coefficient", 0.0),
            ("draft.along_axis", f64::from(u8::from(along_axis))),
            // keep it rolling: pull it with its draft + rolling resistance
            ("ground.f", 0.0),
        ],
    )
    .unwrap();
    let pull = h.get("rows") * h.get("draft.A");
    h.set("D_hf.Fx", pull);
    h.set("D_hf.Fy", 10e3);
    h.set("D_hr.Fy", 20e3);
    h.run(200, 1e-3);
    h.set("D_hf.Fy", 0.0);
    h.set("D_hr.Fy", 0.0);
    let v0 = h.get("vy");
    h.run(2000, 1e-3);
    (v0, h.get("vy"))
}

#[test]
fn draft_along_the_axis_leaves_a_sideways_slide_alone() {
    // Nothing acts across the body: the lateral momentum stays (to the
    // tire relaxation's transients, 1e-3 of it).
    let (v0, v2) = slide(true);
    assert!(v0 > 0.05, "{v0}");
    assert!((v2 / v0 - 1.0).abs() < 1e-2, "{v0} -> {v2}");
}

#[test]
fn draft_against_the_velocity_damps_a_sideways_slide() {
    // The draft's lateral part is -D v_y / v: the slide decays as
    // exp(-D t / (m v)), D = 52 rows x (300 N + 8 N s^2/m^2 v^2) = 18.2 kN,
    // m 13.5 t, v 2.5 m/s: time constant 1.85 s, 0.34 of the start after
    // 2 s (measured 0.32; 10 %: the slide angle of ~10 deg is not small and
    // the speed falls a little as the draft drags).
    let (v0, v2) = slide(false);
    let tau = 13_500.0 * 2.5 / (52.0 * (300.0 + 8.0 * 2.5 * 2.5));
    let expected = (-2.0f64 / tau).exp();
    assert!(
        (v2 / v0 / expected - 1.0).abs() < 0.1,
        "{v0} -> {v2}, expected ratio {expected}"
    );
}

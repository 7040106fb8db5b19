//! The seeder against independent truths: statics on its tires, the ASAE
//! D497 draft formula, the lateral soil law, and seed_demand.

use approx::assert_relative_eq;
use element::testing::Harness;
use fmu_seeder::{Seeder, definition};

fn seeder(params: &[(&str, f64)]) -> Harness<Seeder> {
    Harness::new(definition(), params).unwrap()
}

#[test]
fn drill_rests_on_its_wheels_with_deflection_load_over_stiffness() {
    let mut h = seeder(&[]);
    h.run(200, 0.01);
    let front = h.assert_static_equilibrium(1e-4);
    // lever rule without pitch: axles at +1.0 / -1.5 m, centre of mass at 0:
    // 1.5 / 2.5 = 0.6 on the front; the pitch (~1 mrad) moves it < 0.1 %.
    assert_relative_eq!(front, 0.6, max_relative = 2e-3);
    // lowered at standstill: no soil force, the drill stays at rest
    let mut h = seeder(&[("lowered", 1.0)]);
    h.run(200, 0.01);
    assert_eq!(h.get("draft"), 0.0);
    h.assert_static_equilibrium(1e-4);
}

#[test]
fn draft_is_the_asae_d497_formula_while_lowered() {
    // At the start the body rolls at v0 with no rotation, so the opener point
    // moves at v0 too: D = F (A + B v + C v^2) rows, times tanh(v / 0.1 m/s)
    // = 1 - 4e-22 at 2.5 m/s. Exact but for rounding.
    let (a, b, c, f, rows, v) = (300.0, 20.0, 8.0, 0.9, 52.0, 2.5);
    let params = [
        ("lowered", 1.0),
        ("v0", v),
        ("draft.A", a),
        ("draft.B", b),
        ("draft.C", c),
        ("draft.F", f),
        ("rows", rows),
    ];
    let h = seeder(&params);
    let expected = f * (a + b * v + c * v * v) * rows;
    assert_relative_eq!(h.get("draft"), expected, max_relative = 1e-12);
    assert_eq!(h.get("soil_lateral"), 0.0);
    // lifted: no draft at all
    let h = seeder(&[("lowered", 0.0), ("v0", v)]);
    assert_eq!(h.get("draft"), 0.0);
}

#[test]
fn draft_slows_the_drill_and_lifting_stops_it() {
    // Coasting from 2.5 m/s for 0.2 s, lowered vs lifted: the difference in
    // speed lost is the draft impulse over the effective mass, D t / m_eff,
    // with m_eff = m + sum I_w / r^2 (4 x 8 / 0.44^2 = 165 kg). Tolerance 2 %:
    // the draft changes ~1 % with the speed over the interval.
    let v = 2.5;
    let run = |lowered: f64| {
        let mut h = seeder(&[("lowered", lowered), ("v0", v)]);
        h.run(20, 0.01);
        (h.get("speed"), h.get("draft"))
    };
    let (v_lifted, _) = run(0.0);
    let (v_lowered, draft) = run(1.0);
    let m_eff = 13_500.0 + 4.0 * 8.0 / 0.44f64.powi(2);
    assert_relative_eq!(
        v_lifted - v_lowered,
        draft * 0.2 / m_eff,
        max_relative = 0.02
    );
}

#[test]
fn lateral_soil_resistance_follows_the_documented_law() {
    // Push the rolling, lowered drill sideways at its centre of mass; the
    // opener line then slides at a slip angle beta, and the reported lateral
    // force must be -r D tanh(c beta / r) for the opener point's velocity.
    let mut h = seeder(&[("lowered", 1.0), ("v0", 2.5)]);
    h.set("D_hf.Fx", 20_000.0);
    h.set("D_hf.Fy", 8_000.0);
    h.run(100, 0.01);
    let chassis = h.model.chassis();
    let openers = &h.model.physics().openers;
    let kin = chassis.kinematics();
    let vel = kin.point_velocity(&openers.point);
    let (yaw_c, yaw_s) = (h.get("yaw").cos(), h.get("yaw").sin());
    let (vx, vy) = (
        vel.x * yaw_c + vel.y * yaw_s,
        -vel.x * yaw_s + vel.y * yaw_c,
    );
    let beta = vy.atan2(vx.abs());
    assert!(
        beta.abs() > 1e-3,
        "the opener line should slide: beta {beta}"
    );
    let speed = vx.hypot(vy);
    let draft = openers.d497(speed) * (speed / 0.1).tanh();
    assert_relative_eq!(h.get("draft"), draft, max_relative = 1e-6);
    let expected = -draft * (10.0 * beta).tanh(); // r = 1: -r D tanh(c beta / r)
    // yaw outputs roll/pitch-free heading: the drill's roll and pitch are
    // ~1e-3 rad, so the opener line is the heading within 1e-6 relative
    assert_relative_eq!(h.get("soil_lateral"), expected, max_relative = 1e-4);
}

#[test]
fn seed_demand_is_rate_times_width_times_forward_speed() {
    // 100 kg/ha = 0.01 kg/m^2, x 13.2 m x 2.5 m/s = 0.33 kg/s
    let h = seeder(&[("lowered", 1.0), ("v0", 2.5)]);
    assert_relative_eq!(
        h.get("seed_demand"),
        0.01 * 13.2 * 2.5,
        max_relative = 1e-12
    );
    let h = seeder(&[
        ("lowered", 1.0),
        ("v0", 2.5),
        ("seeding_rate", 180.0),
        ("working_width", 3.6),
    ]);
    assert_relative_eq!(
        h.get("seed_demand"),
        0.018 * 3.6 * 2.5,
        max_relative = 1e-12
    );
    // lifted, or reversing: nothing is sown
    assert_eq!(
        seeder(&[("lowered", 0.0), ("v0", 2.5)]).get("seed_demand"),
        0.0
    );
    assert_eq!(
        seeder(&[("lowered", 1.0), ("v0", -1.0)]).get("seed_demand"),
        0.0
    );
    // lowering during the run switches it on
    let mut h = seeder(&[("v0", 2.5)]);
    h.run(1, 0.01);
    assert_eq!(h.get("seed_demand"), 0.0);
    h.set("lowered", 1.0);
    h.run(1, 0.01);
    assert_relative_eq!(
        h.get("seed_demand"),
        0.01 * 13.2 * h.get("speed"),
        max_relative = 1e-12
    );
}

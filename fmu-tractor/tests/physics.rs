//! The tractor against independent truths: statics on its tires, the gear
//! ratio of its front-wheel drive, Ackermann geometry and the kinematic yaw
//! rate, the engine's power and the transmission's force limits, momentum
//! balance under a drawbar load, and the governor's specification.

use approx::assert_relative_eq;
use element::testing::Harness;
use fmu_tractor::{Tractor, ackermann, definition};

fn tractor(params: &[(&str, f64)]) -> Harness<Tractor> {
    Harness::new(definition(), params).unwrap()
}

/// A start value of the tractor's variable table.
fn start(name: &str) -> f64 {
    tractor(&[]).get(name)
}

#[test]
fn tractor_rests_on_its_tires_with_deflection_load_over_stiffness() {
    let mut h = tractor(&[]);
    // 2 s at rest, speed_ref 0: the governor commands nothing, nothing moves
    h.run(200, 0.01);
    let front = h.assert_static_equilibrium(1e-4);
    // Lever rule without the pitch: the centre of mass at x = 0 between the
    // axles at +1.68 / -1.37 m puts 1.37 / 3.05 = 0.449 of the weight on the
    // front axle. The body pitches slightly under the unequal deflections,
    // which moves the hubs (below the centre of mass) horizontally and
    // shifts the lever arms by well under 0.05 %: tolerance 5e-4.
    let (l_f, l_r) = (start("axle_f.x"), -start("axle_r.x"));
    eprintln!("front share {front}, lever rule {}", l_r / (l_f + l_r));
    assert_relative_eq!(front, l_r / (l_f + l_r), max_relative = 5e-4);
    let speed = (h.get("vx").powi(2) + h.get("vy").powi(2) + h.get("vz").powi(2)).sqrt();
    assert!(speed < 1e-4, "speed {speed}");
    // the governor sees only the residual motion of the settled body
    assert!(
        h.get("drive_force").abs() < 1e-6,
        "{}",
        h.get("drive_force")
    );
}

#[test]
fn the_front_axle_is_geared_to_the_rear_with_its_lead() {
    // The drivetrain maps one carrier coordinate q0 onto both axles:
    // rear wheels q0 +- q1, front wheels i q0 +- q2 with
    // i = (R_rear / R_front) (1 + lead). Whatever the slip and the
    // differentials, the mean front spin over the mean rear spin is i:
    // exact but for rounding (1e-12).
    for lead in [0.0, 0.03, -0.02] {
        let mut h = tractor(&[("mfwd_lead", lead), ("v0", 2.0)]);
        h.set("speed_ref", 2.8);
        h.run(500, 0.01);
        let omega = |i: usize| h.get(&format!("wheel[{i}].omega"));
        let i = start("tire_r.radius") / start("tire_f.radius") * (1.0 + lead);
        let ratio = (omega(1) + omega(2)) / (omega(3) + omega(4));
        assert_relative_eq!(ratio, i, max_relative = 1e-12);
        assert!(omega(3) > 1.0, "lead {lead}: the wheels turn");
    }
}

#[test]
fn the_front_wheels_point_at_one_turn_centre() {
    // Ackermann's condition: both front wheels perpendicular to the lines to
    // one centre on the rear axle's line, at distance R from the axle's
    // middle with tan(steer) = L / R, so cot(outer) - cot(inner) = t / L and
    // their mean cotangent is the bicycle angle's, cot(steer) = R / L.
    // Exact geometry: 1e-12.
    let (l, t) = (3.05, 2.3);
    for steer in [0.02, 0.1, 0.3, 0.6, -0.2] {
        let [left, right] = ackermann(steer, l, t);
        let (inner, outer) = if steer > 0.0 {
            (left, right)
        } else {
            (right, left)
        };
        assert!(
            inner.abs() > outer.abs(),
            "steer {steer}: the inner wheel turns more"
        );
        let cot = |a: f64| 1.0 / a.tan();
        assert_relative_eq!(
            cot(outer) - cot(inner),
            t / l * steer.signum(),
            max_relative = 1e-12
        );
        assert_relative_eq!(
            0.5 * (cot(outer) + cot(inner)),
            cot(steer),
            max_relative = 1e-12
        );
    }
    assert_eq!(ackermann(0.0, l, t), [0.0, 0.0]);
}

#[test]
fn at_walking_pace_the_yaw_rate_is_kinematic() {
    // Steady turn at 1 m/s, steer 0.1 rad: the kinematic yaw rate
    // r = v tan(steer) / L. With cornering stiffness proportional to the
    // load on both axles the bicycle model is neutral (K = 0), and the
    // lateral acceleration (0.03 m/s^2) asks almost no slip angle; what is
    // left is the longitudinal force on the steered wheels (MFWD lead,
    // rolling resistance), worth 0.5-1.2 % of the yaw rate: tolerance 2 %.
    let mut h = tractor(&[("v0", 1.0)]);
    h.set("speed_ref", 1.0);
    h.set("steer", 0.1);
    h.run(4000, 0.01);
    let r = h.get("yaw_rate");
    h.run(100, 0.01);
    assert_relative_eq!(h.get("yaw_rate"), r, max_relative = 1e-4);
    let l = start("axle_f.x") - start("axle_r.x");
    let kinematic = h.get("speed") * 0.1f64.tan() / l;
    eprintln!(
        "yaw rate {r}, kinematic {kinematic}: {:+.3} %",
        100.0 * (r / kinematic - 1.0)
    );
    assert_relative_eq!(r, kinematic, max_relative = 0.02);
}

#[test]
fn a_drawbar_load_is_pulled_within_the_engine_power_and_force_limits() {
    // 60 kN on the drawbar with a 100 kW engine: the governor asks for
    // 2.8 m/s, the engine gives at most eta P = 85 kW, so the tractor slows
    // to ~1.1 m/s, power-limited.
    let (power, eta, max_force) = (100e3, 0.85, start("max_drive_force"));
    let pull = 60e3;
    let mut h = tractor(&[("engine_power", power), ("v0", 2.0)]);
    h.set("speed_ref", 2.8);
    h.set("D_hr.Fx", -pull);
    for _ in 0..4000 {
        h.run(1, 0.01);
        // the limits hold at every step (rounding: 1e-12)
        assert!(h.get("drive_power") <= eta * power * (1.0 + 1e-12));
        assert!(h.get("drive_force").abs() <= max_force);
    }
    let v = h.get("speed");
    h.run(100, 0.01);
    let dv_dt = (h.get("speed") - v) / 1.0;
    assert!(dv_dt.abs() < 1e-5, "steady: dv/dt = {dv_dt}");
    assert!(h.get("speed") < 2.0, "power-limited, below speed_ref");
    // at the limit: all the available power goes to the axles
    assert_relative_eq!(h.get("drive_power"), eta * power, max_relative = 1e-9);
    // Momentum balance at steady speed on flat ground: the ground's forces
    // along the heading (traction less rolling resistance, wheel[i].Fx) carry
    // the drawbar pull. What is left is m dv/dt, below 16 t x 1e-5 m/s^2 =
    // 0.16 N by the check above: tolerance 1e-5 of the pull.
    let ground: f64 = (1..=4).map(|i| h.get(&format!("wheel[{i}].Fx"))).sum();
    eprintln!(
        "speed {} m/s, drive force {} N, ground forces {ground} N against {pull} N",
        h.get("speed"),
        h.get("drive_force")
    );
    assert_relative_eq!(ground, pull, max_relative = 1e-5);
    // and the rear wheels slip more than at free rolling, the drive pulls
    assert!(h.get("wheel[3].slip") > 0.01);
}

#[test]
fn the_governor_brings_the_tractor_to_speed_ref_and_holds_it() {
    // Its specification: from rest to speed_ref at most at max_accel, then
    // hold the ground speed within 1 % (the slip trim makes the rim speed
    // exceed the ground speed by the tires' slip).
    let mut h = tractor(&[]);
    h.set("speed_ref", 2.8);
    h.run(200, 0.01);
    // 2 s in: the set point has ramped at 1 m/s^2 to 2 m/s; the unit lags it
    assert!(h.get("speed") < 2.0 + 1e-9, "{}", h.get("speed"));
    h.run(1800, 0.01);
    for _ in 0..100 {
        h.run(1, 0.01);
        assert_relative_eq!(h.get("speed"), 2.8, max_relative = 0.01);
    }
}

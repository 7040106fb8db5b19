//! Checks of the chassis against independent truths: statics, conservation
//! laws, and the kinematics of rolling.

use approx::assert_relative_eq;
use mechanics::chassis::WHEELS;
use mechanics::math::{Mat3, Matrix4, Vec3, Vector4};
use mechanics::{
    Chassis, ChassisError, ChassisParams, Ground, Inputs, SpinMap, Tire, WheelSpec, Wrench,
};

fn box_body(ground_contact: bool, damping: f64) -> ChassisParams {
    let tire = Tire {
        damping,
        ..Tire::default()
    };
    let wheel = |x: f64, y: f64| WheelSpec::new(Vec3::new(x, y, -0.4), tire.clone());
    ChassisParams {
        mass: 12_000.0,
        inertia: Mat3::from_diagonal(&Vec3::new(9_000.0, 30_000.0, 34_000.0)),
        com: Vec3::zeros(),
        wheels: [
            wheel(1.8, 1.0),
            wheel(1.8, -1.0),
            wheel(-1.2, 1.0),
            wheel(-1.2, -1.0),
        ],
        spin: SpinMap::independent(),
        ground: Ground::default(),
        ground_contact,
        ports: [Vec3::new(3.0, 0.0, 0.0), Vec3::new(-2.0, 0.0, 0.0)],
        max_step: 1e-3,
    }
}

#[test]
fn static_equilibrium_loads_each_tire_by_weight_share_and_holds_still() {
    // Statics: with the CoM 1.2 m ahead of the rear and 1.8 m behind the front
    // axle, W_f = m g l_r / L = 0.4 m g. Each deflection must be its load over
    // the radial stiffness, and the body placed there must not move.
    let mut c = Chassis::new(box_body(true, 3e3)).unwrap();
    c.place(0.0, 0.0, 0.3, 0.0, 0.0);
    let z0 = c.kinematics().position.z;
    for _ in 0..2000 {
        c.step(1e-3, &Inputs::default(), |_| Wrench::default())
            .unwrap();
    }
    let w = c.wheels();
    let total: f64 = w.iter().map(|w| w.fz).sum();
    let mg = 12_000.0 * 9.81;
    assert_relative_eq!(total, mg, max_relative = 1e-6);
    // The body pitches ~5.6 mrad under the unequal loads, which moves the CoM
    // 0.4 m * 5.6 mrad = 2 mm over the ground, i.e. 7e-4 of the load split.
    assert_relative_eq!(w[0].fz + w[1].fz, 0.4 * mg, max_relative = 3e-3);
    for wheel in w {
        assert_relative_eq!(wheel.deflection, wheel.fz / 700e3, max_relative = 1e-9);
    }
    // 2 s later it is where it was placed (within 0.1 mm): placement was at equilibrium
    assert!((c.kinematics().position.z - z0).abs() < 1e-4);
    assert!(c.kinematics().velocity.norm() < 1e-4);
}

#[test]
fn energy_is_conserved_without_dissipation() {
    // Bouncing on undamped tires, no horizontal motion (so no slip or rolling
    // losses): kinetic + gravity + spring energy stays constant. RK4 at 1 ms
    // on a ~12 rad/s mode drifts ~1e-9 relative per period: allow 1e-5 over 5 s.
    // Hubs at CoM height and no rolling resistance or tread damping: pitch and
    // bounce then move the hubs fore-aft only to second order, so no slip work.
    let mut p = box_body(true, 0.0);
    p.ground.rolling_resistance = 0.0;
    for w in &mut p.wheels {
        w.position.z = 0.0;
        w.tire.transient_damping = 0.0;
    }
    let mut c = Chassis::new(p).unwrap();
    c.place(0.0, 0.0, 0.0, 0.0, 0.0);
    let mut kick = Inputs::default();
    kick.ports[0].force = Vec3::new(0.0, 0.0, -15_000.0);
    for _ in 0..100 {
        c.step(1e-3, &kick, |_| Wrench::default()).unwrap();
    }
    let energy = |c: &Chassis| {
        let k = c.kinematics();
        let p = c.params();
        let w_body = k.rotation.inverse() * k.angular_velocity;
        let kinetic =
            0.5 * p.mass * k.velocity.norm_squared() + 0.5 * w_body.dot(&(p.inertia * w_body));
        let spring: f64 = c
            .wheels()
            .iter()
            .map(|w| 0.5 * 700e3 * w.deflection.powi(2))
            .sum();
        kinetic + p.mass * 9.81 * k.position.z + spring
    };
    let e0 = energy(&c);
    let mut worst: f64 = 0.0;
    for _ in 0..5000 {
        c.step(1e-3, &Inputs::default(), |_| Wrench::default())
            .unwrap();
        worst = worst.max((energy(&c) - e0).abs() / e0.abs());
    }
    assert!(
        c.wheels().iter().all(|w| w.fz > 0.0),
        "must stay in contact for the energy check"
    );
    assert!(worst < 1e-5, "relative energy drift {worst}");
}

#[test]
fn free_rigid_body_keeps_energy_and_angular_momentum() {
    // Torque-free motion with the full (non-diagonal) inertia tensor: Euler's
    // equations conserve kinetic energy and world angular momentum exactly;
    // RK4 at 1 ms keeps both within 1e-8 over 10 s.
    let mut p = box_body(false, 0.0);
    p.inertia = Mat3::new(
        9_000.0, 300.0, -500.0, 300.0, 30_000.0, 800.0, -500.0, 800.0, 34_000.0,
    );
    let mut c = Chassis::new(p).unwrap();
    c.place(0.0, 0.0, 0.0, 0.0, 5.0);
    // spin it up with a moment for 0.1 s, then let go (gravity acts at the CoM: no torque)
    let mut spin = Inputs::default();
    spin.ports[0].moment = Vec3::new(20_000.0, 50_000.0, 60_000.0);
    for _ in 0..100 {
        c.step(1e-3, &spin, |_| Wrench::default()).unwrap();
    }
    let inv = |c: &Chassis| {
        let k = c.kinematics();
        let inertia = c.params().inertia;
        let w_body = k.rotation.inverse() * k.angular_velocity;
        let l_world = k.rotation * (inertia * w_body);
        (0.5 * w_body.dot(&(inertia * w_body)), l_world)
    };
    let (e0, l0) = inv(&c);
    for _ in 0..10_000 {
        c.step(1e-3, &Inputs::default(), |_| Wrench::default())
            .unwrap();
    }
    let (e1, l1) = inv(&c);
    assert_relative_eq!(e1, e0, max_relative = 1e-8);
    assert!((l1 - l0).norm() / l0.norm() < 1e-8);
}

#[test]
fn towed_body_rolls_with_omega_equal_speed_over_dynamic_radius() {
    // A free-rolling body pulled at constant force: in steady motion each wheel
    // spins at v / r_dyn (slip ~ rolling resistance / slip stiffness ~ 1e-3 at most)
    // and the pull balances rolling resistance f * W.
    let mut c = Chassis::new(box_body(true, 3e3)).unwrap();
    c.place(0.0, 0.0, 0.0, 2.0, 0.0);
    let pull = 0.10 * 12_000.0 * 9.81;
    let mut inputs = Inputs::default();
    inputs.ports[0].force = Vec3::new(pull, 0.0, 0.0);
    for _ in 0..10_000 {
        c.step(1e-3, &inputs, |_| Wrench::default()).unwrap();
    }
    let v = c.kinematics().forward_speed();
    assert!((v - 2.0).abs() < 0.02, "speed {v}");
    assert!(c.kinematics().velocity.y.abs() < 1e-6);
    for i in 0..WHEELS {
        let w = c.wheels()[i];
        assert_relative_eq!(w.omega * w.r_dyn, v, max_relative = 2e-3);
    }
}

#[test]
fn a_step_too_large_to_integrate_is_refused_not_run() {
    // 1e6 s at max_step = 1 ms would be 1e9 RK4 steps: refused with a message naming max_step.
    let mut c = Chassis::new(box_body(true, 3e3)).unwrap();
    c.place(0.0, 0.0, 0.0, 0.0, 0.0);
    let err = c
        .step(1e6, &Inputs::default(), |_| Wrench::default())
        .unwrap_err();
    assert!(
        matches!(err, ChassisError::TooManySubsteps { n, .. } if n == 1_000_000_000),
        "{err:?}"
    );
    assert!(err.to_string().contains("max_step"), "{err}");
}

#[test]
fn reusing_the_end_of_step_contact_changes_nothing() {
    // Each step reuses the ground contact evaluated at the end of the previous
    // one as its first RK4 stage. Dropping that cache (as a mass change does)
    // must give bit-identical states: it is a pure function of the state.
    let run = |drop_cache: bool| {
        let mut c = Chassis::new(box_body(true, 3e3)).unwrap();
        c.place(0.0, 0.0, 0.2, 1.5, 0.0);
        let mut inputs = Inputs {
            steer: [0.1, 0.1, 0.0, 0.0],
            ..Inputs::default()
        };
        for k in 0..500 {
            inputs.ports[0].force = Vec3::new(1000.0 + k as f64, 50.0, -200.0);
            if drop_cache {
                let p = c.params().clone();
                c.set_mass_properties(p.mass, p.inertia, p.com).unwrap();
            }
            c.step(1e-3, &inputs, |_| Wrench::default()).unwrap();
        }
        (c.kinematics().position, c.kinematics().velocity, c.spin())
    };
    assert_eq!(run(false), run(true));
}

#[test]
fn a_restored_state_steps_as_the_original() {
    // An FMU's state goes through serde (fmi2SerializeFMUstate): a chassis
    // serialised at work, steered and pulled, and read back must take the
    // next steps exactly as the original, to the bit (the tire laws' kept
    // expansion points, per wheel in lanes, travel with the state; the
    // caches left out of it are rebuilt). Expanding about other points
    // would change only the rounding, which this run need not show: what
    // it pins is that nothing the step depends on is lost.
    let mut a = Chassis::new(box_body(true, 3e3)).unwrap();
    a.place(0.0, 0.0, 0.0, 2.8, 0.0);
    let inputs = Inputs {
        steer: [0.1, 0.12, 0.0, 0.0],
        ports: [
            Wrench::default(),
            Wrench {
                force: Vec3::new(-20_000.0, 1_000.0, 0.0),
                moment: Vec3::zeros(),
            },
        ],
        ..Inputs::default()
    };
    for _ in 0..500 {
        a.step(1e-3, &inputs, |_| Wrench::default()).unwrap();
    }
    let bytes = postcard::to_allocvec(&a).unwrap();
    let mut b: Chassis = postcard::from_bytes(&bytes).unwrap();
    for _ in 0..500 {
        a.step(1e-3, &inputs, |_| Wrench::default()).unwrap();
        b.step(1e-3, &inputs, |_| Wrench::default()).unwrap();
    }
    let (ka, kb) = (a.kinematics(), b.kinematics());
    assert_eq!(ka.position, kb.position);
    assert_eq!(ka.velocity, kb.velocity);
    assert_eq!(a.spin(), b.spin());
    assert_eq!(a.wheels(), b.wheels());
    // it did turn (0.047 rad in 1 s), with side forces on every wheel:
    // the check covers steered, loaded, sliding tires
    assert!(a.euler().2 > 0.03);
    assert!(
        a.wheels()
            .iter()
            .all(|w| w.fy.abs() > 500.0 && w.fz > 10_000.0)
    );
}

#[test]
fn free_wheels_step_as_the_general_spin_map_does() {
    // Free wheels (G = I) take the spin products wheel by wheel, without
    // the terms in zeros; the general products are the truth they shortcut.
    // The same four free wheels with their coordinates swapped pairwise
    // (G a permutation: omega = G q, drive torques G^T tau) take the general
    // path and are the same machine, so over a driven, steered second the
    // motion must be the same to the bit (the products differ only in the
    // zeros they add).
    let swap = Matrix4::new(
        0.0, 1.0, 0.0, 0.0, //
        1.0, 0.0, 0.0, 0.0, //
        0.0, 0.0, 0.0, 1.0, //
        0.0, 0.0, 1.0, 0.0,
    );
    let tau = Vector4::new(3_000.0, -1_000.0, 2_000.0, 500.0);
    let run = |g: Matrix4<f64>| {
        let mut p = box_body(true, 3e3);
        p.spin = SpinMap {
            g,
            inertia: Vector4::zeros(),
        };
        let mut c = Chassis::new(p).unwrap();
        c.place(0.0, 0.0, 0.3, 2.0, 0.0);
        let inputs = Inputs {
            steer: [0.1, 0.12, 0.0, 0.0],
            spin_torque: g.transpose() * tau,
            ..Inputs::default()
        };
        for _ in 0..1000 {
            c.step(1e-3, &inputs, |_| Wrench::default()).unwrap();
        }
        (c.kinematics(), c.wheels())
    };
    let ((free, free_wheels), (swapped, swapped_wheels)) = (run(Matrix4::identity()), run(swap));
    assert_eq!(free.position, swapped.position);
    assert_eq!(free.velocity, swapped.velocity);
    assert_eq!(free.angular_velocity, swapped.angular_velocity);
    assert_eq!(free_wheels, swapped_wheels);
}

#[test]
fn yaw_stays_continuous_over_whole_turns_either_way() {
    // A body without ground contact spun about its vertical principal axis
    // turns at a constant rate once the spin-up moment is gone (w x I w = 0
    // about a principal axis): its yaw must be the placed yaw plus the
    // angle turned, through three and more turns either way and from a
    // placed yaw beyond pi. The angle turned is the RK4 integral of a
    // quaternion's kinematics at 1 ms and 2 rad/s, whose truncation error is
    // ~1e-15 rad a step; 1e-9 rad over 12 s is far above it and far below
    // the 2 pi a missed or extra turn would give.
    for (yaw0, moment) in [(0.3, 680_000.0), (7.0, -680_000.0), (-3.0, 680_000.0)] {
        let mut c = Chassis::new(box_body(false, 0.0)).unwrap();
        c.place(0.0, 0.0, yaw0, 0.0, 5.0);
        assert_eq!(c.euler().2, yaw0);
        let (h, spin_up, izz) = (1e-3, 100, 34_000.0);
        let rate = moment * (spin_up as f64 * h) / izz; // +-2 rad/s
        let mut last = yaw0;
        for k in 1..=12_000 {
            let m = if k <= spin_up { moment } else { 0.0 };
            // held up against gravity (it would pass the absurd speed)
            let spin = Wrench {
                force: Vec3::new(0.0, 0.0, 12_000.0 * 9.81),
                moment: Vec3::new(0.0, 0.0, m),
            };
            c.step(h, &Inputs::default(), |_| spin).unwrap();
            let yaw = c.euler().2;
            assert!(
                (yaw - last).abs() < 0.01,
                "yaw jumped from {last} to {yaw} at step {k}"
            );
            last = yaw;
        }
        // constant angular acceleration for 0.1 s, then the rate it reached
        let t_spin = spin_up as f64 * h;
        let turned = 0.5 * rate * t_spin + rate * (12.0 - t_spin);
        assert!(turned.abs() > 3.0 * std::f64::consts::TAU);
        let (roll, pitch, yaw) = c.euler();
        assert!(
            (yaw - (yaw0 + turned)).abs() < 1e-9,
            "yaw {yaw} vs {}",
            yaw0 + turned
        );
        assert!(
            roll.abs() < 1e-12 && pitch.abs() < 1e-12,
            "roll {roll}, pitch {pitch}"
        );
    }
}

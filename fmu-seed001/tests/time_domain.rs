//! The FMU's time-domain response against the analytic transfer function.
//!
//! The model is driven in-process through its FMI-side interface (the
//! variable table and `CoSimModel`), with alpha = A sin(w t) held over each
//! communication step as a co-simulation master holds it, from rest. Over
//! whole periods after a settling time, heading and input are fitted with
//! a sin(w t) + b cos(w t) + c + d t; the ratio is compared with W(j w).
//!
//! Tolerances: RK4 at 1e-2 s against modes below 2.2 rad/s errs by
//! ~(w h)^4 / 120 < 1e-10; the zero-order hold of the input delays it by
//! h/2 on average (w h / 2: 0.11 deg at 0.4 rad/s, expected in the phase)
//! and scales it by sinc(w h / 2), 1 - 2e-6; what remains is the free
//! oscillation of the two undamped modes, started by switching the input
//! on, which the fit over whole input periods does not remove exactly:
//! measured below 7e-4 of the amplitude and 0.015 deg (largest with the
//! arm's slower mode), asserted at 2e-3 and 0.03 deg.

use fmi2::{CoSimModel, Definition, Experiment, Log, Values};
use fmu_seed001::PaperModel;
use fmu_seed001::linear::LinearModel;
use fmu_seed001::params::PaperParams;
use fmu_seed001::response::transfer;
use nalgebra::{Matrix4, Vector4};
use std::f64::consts::PI;

fn def() -> &'static Definition<PaperModel> {
    fmu_seed001::definition()
}

fn set(values: &mut Values, name: &str, v: f64) {
    let vr = def().table.find(name).unwrap_or_else(|| panic!("{name}"));
    values[vr] = v;
}

fn get(values: &Values, name: &str) -> f64 {
    values[def().table.find(name).unwrap()]
}

/// Least-squares amplitude and phase (rad) of `a sin + b cos + c + d t`.
fn fit(t: &[f64], y: &[f64], w: f64) -> (f64, f64) {
    let mut m = Matrix4::zeros();
    let mut r = Vector4::zeros();
    let t0 = t[t.len() / 2];
    for (&ti, &yi) in t.iter().zip(y) {
        let b = Vector4::new((w * ti).sin(), (w * ti).cos(), 1.0, ti - t0);
        m += b * b.transpose();
        r += b * yi;
    }
    let x = m.lu().solve(&r).unwrap();
    (x[0].hypot(x[1]), x[1].atan2(x[0]))
}

/// AFR and PFR (deg) of the FMU at `w`, parameters `params` by name.
const H: f64 = 0.01;

fn measure(w: f64, params: &[(&str, f64)]) -> (f64, f64) {
    let h = H;
    let amplitude = 0.01;
    let mut values = def().table.start_values();
    for (n, v) in params {
        set(&mut values, n, *v);
    }
    let mut model = PaperModel::initialize(&def().vars, &values, &Experiment::default()).unwrap();
    let period = 2.0 * PI / w;
    let settle = 30f64.max(period);
    let n = ((settle + 2.0 * period) / h).round() as usize;
    let first = ((settle) / h).round() as usize;
    let (mut t, mut u, mut y) = (Vec::new(), Vec::new(), Vec::new());
    let mut log = Log::default();
    for k in 0..n {
        let time = k as f64 * h;
        let alpha = amplitude * (w * time).sin();
        set(&mut values, "steer", alpha);
        if k >= first {
            t.push(time);
            u.push(alpha);
            y.push(get(&values, "yaw"));
        }
        model
            .do_step(&def().vars, &mut values, time, h, &mut log)
            .unwrap();
    }
    let (au, pu) = fit(&t, &u, w);
    let (ay, py) = fit(&t, &y, w);
    let mut phase = (py - pu).to_degrees();
    phase -= 360.0 * ((phase + 180.0) / 360.0).ceil();
    (ay / au, phase + 360.0 * f64::from(phase < -270.0))
}

#[test]
fn simulated_response_equals_the_transfer_function() {
    for (w, params) in [
        (0.1, vec![]),
        (0.2, vec![("f", 0.10)]),
        (0.2, vec![("f", 0.16)]),
        (0.4, vec![("l2", 4.15)]),
        (
            0.3,
            vec![("m3", 300.0), ("J3", 80.0), ("a3", 0.6), ("l3", 1.2)],
        ),
    ] {
        let mut p = PaperParams::default();
        for (n, v) in &params {
            p.set(n, *v);
        }
        let expected = transfer(&LinearModel::new(&p), w).unwrap();
        let (afr, pfr) = measure(w, &params);
        let hold = (0.5 * w * H).to_degrees();
        eprintln!(
            "w {w} {params:?}: AFR {afr:.6} vs {:.6} ({:+.1e}), PFR {pfr:.4} vs {:.4}",
            expected.abs(),
            afr / expected.abs() - 1.0,
            -180.0 - hold
        );
        assert!(
            (afr / expected.abs() - 1.0).abs() < 2e-3,
            "w {w} {params:?}: AFR {afr} vs {}",
            expected.abs()
        );
        assert!(
            (pfr + 180.0 + hold).abs() < 0.03,
            "w {w} {params:?}: PFR {pfr}"
        );
    }
}

#[test]
fn lateral_reactions_push_the_unit_as_the_generalised_forces_say() {
    // A constant lateral force on the tractor's front axle from rest: the
    // first instant's accelerations are M^-1 P F (no displacement yet), so
    // after a short step y1 = a t^2 / 2 to O(t^3).
    let mut values = def().table.start_values();
    set(&mut values, "F_delta1f", 1000.0);
    let mut model = PaperModel::initialize(&def().vars, &values, &Experiment::default()).unwrap();
    let lm = model.linear().clone();
    let acc = lm.mass_inverse().unwrap() * (lm.reactions * Vector4::new(1000.0, 0.0, 0.0, 0.0));
    let dt = 1e-3;
    model
        .do_step(&def().vars, &mut values, 0.0, dt, &mut Log::default())
        .unwrap();
    let y1 = get(&values, "y1");
    assert!((y1 / (0.5 * acc[0] * dt * dt) - 1.0).abs() < 1e-4, "{y1}");
    // a push on the front axle turns the tractor to the left
    assert!(get(&values, "yaw_rate") > 0.0);
}

#[test]
fn bad_parameters_are_refused_with_their_name() {
    let mut values = def().table.start_values();
    set(&mut values, "G1f", 1e6);
    let e = PaperModel::initialize(&def().vars, &values, &Experiment::default())
        .err()
        .unwrap();
    assert!(
        matches!(
            e.downcast_ref::<fmu_seed001::params::ParamError>(),
            Some(fmu_seed001::params::ParamError::FrontLoad { .. })
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("G1f"), "{e}");
    let mut values = def().table.start_values();
    set(&mut values, "m3", 100.0); // mass at the front joint, no inertia about it
    let e = PaperModel::initialize(&def().vars, &values, &Experiment::default())
        .err()
        .unwrap();
    assert!(
        matches!(
            e.downcast_ref::<fmu_seed001::PaperError>(),
            Some(fmu_seed001::PaperError::SingularInertia)
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("singular"), "{e}");
}

//! The governor does not depend on the last bit of the step size.
//!
//! A master that keeps time as `t_{k+1} - t_k` hands the FMU steps of
//! `(k+1) h - k h`, which differ from `h` in the last bits. The speed set
//! point climbs to `speed_ref` by `max_accel * h` per step, so it arrives
//! after a whole number of steps: the step where the remaining distance
//! equals the climb, to rounding. Where the governor decided "arrived" by
//! comparing the two exactly, one bit of `h` moved the arrival (and the
//! start of the slip filter) by a step, and the drive force jumped by
//! about 2 N (289 N on a ramp at `max_accel`). Now the filter is phased in over the last 1 % of a step's
//! climb, so the force is a continuous function of the step size.

use element::testing::Harness;
use fmu_tractor::{Tractor, definition};

/// Drive force at every step of a start from rest to `speed_ref` (the set
/// point climbing at `max_accel` = 1 m/s^2 and arriving after 2 / h steps),
/// and 1.5 s beyond, with steps of `step`.
fn drive_forces(speed_ref: f64, step: f64) -> Vec<f64> {
    let mut h = Harness::<Tractor>::new(definition(), &[]).unwrap();
    h.set("speed_ref", speed_ref);
    let n = ((speed_ref + 1.5) / 1e-3) as usize;
    (0..n)
        .map(|_| {
            h.step(step).unwrap();
            h.get("drive_force")
        })
        .collect()
}

/// Drive force at every step of a run on a master's time grid `t_k = k h`:
/// each step is `t_{k+1} - t_k = (k+1) h - k h` (a few bits off `h`), and
/// `speed_ref` ramps at exactly `max_accel` (1 m/s^2) to `top`, so the set
/// point's remaining distance equals its climb at every step of the ramp.
/// `grid`: false steps exactly `h` instead, with the same ramp.
fn ramp_forces(top: f64, grid: bool) -> Vec<f64> {
    let h = 1e-3;
    let mut m = Harness::<Tractor>::new(definition(), &[]).unwrap();
    let n = ((top + 1.5) / h) as usize;
    (0..n)
        .map(|k| {
            let t = k as f64 * h;
            m.set("speed_ref", t.min(top));
            let step = if grid { (k + 1) as f64 * h - t } else { h };
            m.step(step).unwrap();
            m.get("drive_force")
        })
        .collect()
}

fn largest_difference(a: &[f64], b: &[f64]) -> (f64, usize) {
    a.iter()
        .zip(b)
        .enumerate()
        .map(|(i, (a, b))| ((a - b).abs(), i))
        .fold((0.0, 0), |w, d| if d.0 > w.0 { d } else { w })
}

#[test]
fn a_ramp_at_max_accel_on_a_masters_time_grid_gives_the_drive_force_of_steps_of_h() {
    // What is compared: the drive force at every step of the ramp and 1.5 s
    // beyond, steps of exactly h against the master's grid steps. Why 1e-6
    // N: the grid steps are within 1e-15 of h over these 3500 steps, which
    // moves a smooth model's force by well under 1e-8 N (measured 8e-9 N);
    // the exact comparison of the gap with the climb gave 289 N here.
    let (worst, at) = largest_difference(&ramp_forces(2.0, false), &ramp_forces(2.0, true));
    eprintln!("ramp: largest difference {worst:e} N at step {at}");
    assert!(worst <= 1e-6, "drive forces {worst} N apart at step {at}");
}

#[test]
fn a_step_of_h_and_one_of_k_plus_1_h_minus_k_h_give_the_same_drive_force() {
    // What is compared: the drive force of two runs of constant steps that
    // differ in the last bits (k h up to a minute's time grid), at every
    // step. Why the tolerance: two different steps are two
    // discretizations, and the force moves smoothly with the step, most
    // at the arrival (it comes after 2 / h steps, a time that moves by
    // 2000 dh): measured dF / d(ln h) up to 3e5 N, so 1e6 N |dh / h|, plus
    // 1e-8 N of rounding (1e-10 N measured where dh / h is 1e-15). Deciding
    // the arrival by one bit moved the force by ~2 N (289 N on the ramp).
    let h = 1e-3;
    let mut compared = 0;
    for speed_ref in [2.0, 2.8, 1.7] {
        let reference = drive_forces(speed_ref, h);
        for k in [1.0, 3.0, 7.0, 10.0, 29.0, 999.0, 4095.0, 59_999.0] {
            let other = (k + 1.0) * h - k * h;
            if other == h {
                continue;
            }
            compared += 1;
            let forces = drive_forces(speed_ref, other);
            let (worst, at) = largest_difference(&reference, &forces);
            eprintln!(
                "speed_ref {speed_ref}, step {other:e} ({:+e}): largest difference {worst:e} N at step {at}",
                other - h
            );
            let tolerance = 1e-8 + 1e6 * ((other - h) / h).abs();
            assert!(
                worst <= tolerance,
                "speed_ref {speed_ref}, step {other:e}: drive forces {worst} N apart at step {at}"
            );
        }
    }
    // the test needs steps that differ from h
    assert!(compared >= 6, "only {compared} steps differ from h");
}

//! Seed 000's studies (studies/seed000/*.xml) on the real FMUs: the key
//! numbers the paper reports for the JD 8345R + 1910 + 1895 unit, checked
//! on our model through the master's library API (the same path as
//! `master run`).
//!
//! - acceleration from rest to 2.8 m/s (10 km/h) and holding it (Fig. 7);
//! - a harmonic speed command: all three elements' speeds oscillate at the
//!   command frequency (Fig. 6), with amplitude and phase of the linear
//!   speed loop computed here from the parameters;
//! - wheel speeds: front and rear of the tractor differ, left and right
//!   agree on a straight run (Fig. 8);
//! - tire deflection of the driven wheels under traction near the paper's
//!   0.06-0.09 m, r_dyn = R0 - deflection/3 (rolling radius) and hub_height
//!   = R0 - deflection (the paper's dynamic radius) (Fig. 9).
//!
//! Run with `--nocapture` to see the measured numbers (docs/seed000.md
//! quotes them). These tests need the packaged FMUs (`cargo xtask package`);
//! they fail, not skip, without them.

mod fmus;

use nalgebra::Complex;
use std::f64::consts::PI;

use fmus::{Record, run_with};
use master::analysis::fit::wrap_degrees;
use master::analysis::fit_harmonic;
use master::resolved::Resolved;
use master::slave::Slave;

/// A study's layout, checked, with its slaves.
fn load(name: &str) -> (Resolved, Vec<Box<dyn Slave>>) {
    let layout = fmus::load_layout(&format!("studies/seed000/{name}.xml"));
    let (resolved, slaves) = fmus::instantiate(&layout).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        resolved.warnings.is_empty(),
        "{name}: {:?}",
        resolved.warnings
    );
    (resolved, slaves)
}

/// Run a study to its stop time; also returns the default (start) value of
/// each element's parameters, by "element.name".
fn run(name: &str) -> (Record, impl Fn(&str) -> f64) {
    let (resolved, slaves) = load(name);
    let params: Vec<(String, f64)> = resolved
        .elements
        .iter()
        .flat_map(|e| {
            e.md.model_variables
                .variables
                .iter()
                .filter_map(|v| {
                    v.start_value()
                        .map(|s| (format!("{}.{}", e.name, v.name), s))
                })
                .collect::<Vec<_>>()
        })
        .collect();
    // the studies keep every physical parameter at its default
    for e in &resolved.elements {
        for (_, _, n) in &e.params {
            assert!(
                matches!(n.as_str(), "x0" | "y0" | "yaw0"),
                "{name}: {}.{n} set",
                e.name
            );
        }
    }
    let (rec, _) = run_with::<Record>(resolved, slaves, name);
    let param = move |n: &str| {
        params
            .iter()
            .find(|(k, _)| k == n)
            .unwrap_or_else(|| panic!("no parameter {n}"))
            .1
    };
    (rec, param)
}

/// The least-squares fit of sine + cosine + offset + drift at the known
/// frequency `f` (Hz), the one `master freqresp` uses (tested against
/// synthetic signals in tests/analysis.rs): (amplitude, phase rad, offset at
/// the window's centre, rms residual).
fn fit_sine(t: &[f64], y: &[f64], f: f64) -> (f64, f64, f64, f64) {
    let fit = fit_harmonic(t, y, 2.0 * PI * f).expect("fit matrix singular");
    (fit.amplitude(), fit.phase(), fit.offset, fit.rms_residual)
}

/// Frequency (Hz) in [lo, hi] at which the fitted sine amplitude is largest:
/// the signal's dominant frequency, found without assuming the command's.
fn dominant_frequency(t: &[f64], y: &[f64], lo: f64, hi: f64) -> f64 {
    let n = 400;
    (0..=n)
        .map(|k| lo + (hi - lo) * k as f64 / n as f64)
        .map(|f| (f, fit_sine(t, y, f).0))
        .fold((lo, -1.0), |best, x| if x.1 > best.1 { x } else { best })
        .0
}

const V_WORK: f64 = 2.8;

#[test]
fn the_unit_accelerates_from_rest_to_2_8_m_s_and_holds_it() {
    // Fig. 7: the driver sets 2.8 m/s at t = 1 s, openers up.
    let (rec, _) = run("acceleration");
    let (t, v) = rec.window("tractor.speed", 0.0, 60.0);
    let reach = t[v
        .iter()
        .position(|&x| x >= V_WORK)
        .expect("never reached 2.8 m/s")];
    let (i_max, v_max) = v
        .iter()
        .enumerate()
        .fold((0, 0.0), |b, (i, &x)| if x > b.1 { (i, x) } else { b });
    let (_, tail) = rec.window("tractor.speed", 40.0, 60.0);
    let dev = tail.iter().map(|x| (x - V_WORK).abs()).fold(0.0, f64::max);
    println!(
        "acceleration: 2.8 m/s reached at t = {reach:.2} s ({:.2} s after the command), \
         peak {v_max:.3} m/s at t = {:.2} s, |v - 2.8| <= {dev:.4} m/s over 40-60 s",
        reach - 1.0,
        t[i_max]
    );
    // reaches it: the 257 kW engine and ~75 kN traction bring 48 t
    // (+ drivetrain) up in well under 15 s
    assert!(reach - 1.0 < 15.0, "2.8 m/s only at t = {reach}");
    // holds it: the governor's integral action leaves no steady error; the
    // 0.01 m/s band (0.36 %) covers what is left of the PI loop's settling
    // (overshoot and a slow tail, see docs/seed000.md) after 40 s
    assert!(
        dev < 0.01,
        "tractor speed off 2.8 m/s by {dev} m/s after 40 s"
    );
    // the towed elements move with the tractor (hinge stiffness 1e7 N/m)
    for e in ["hopper", "seeder"] {
        let ve = rec.mean(&format!("{e}.speed"), 40.0, 60.0);
        assert!((ve - V_WORK).abs() < 0.01, "{e} at {ve} m/s");
    }
}

#[test]
fn under_draft_the_tractor_holds_2_8_m_s() {
    // the straight run: ramp to 2.8 m/s over 4 s, openers in from 5 s
    let (rec, _) = run("straight-run");
    let (_, tail) = rec.window("tractor.speed", 40.0, 60.0);
    let dev = tail.iter().map(|x| (x - V_WORK).abs()).fold(0.0, f64::max);
    let draft = rec.mean("seeder.draft", 40.0, 60.0);
    let pull = -rec.mean("drawbar.Fx", 40.0, 60.0);
    println!(
        "straight run: |v - 2.8| <= {dev:.4} m/s over 40-60 s; draft {:.1} kN, drawbar pull {:.1} kN",
        draft / 1e3,
        pull / 1e3
    );
    // same band as in the acceleration test: integral action, loop settled
    assert!(dev < 0.01, "tractor speed off 2.8 m/s by {dev} m/s");
    assert!(draft > 1e3, "the openers draw no draft: {draft} N");
}

#[test]
fn a_harmonic_speed_command_makes_every_element_oscillate_at_its_frequency() {
    // Fig. 6: speed_ref = 2.8 + 0.05 sin(2 pi 0.1 (t - 40)) m/s
    let (f_cmd, a_cmd, t_on) = (0.1, 0.05, 40.0);
    let (rec, param) = run("hand-speed-control");
    // two periods after the command starts the start transient has decayed
    // (the speed loop's time constant is ~5 s); fit six periods
    let (t0, t1) = (t_on + 20.0, 120.0);
    let (tc, rc) = rec.window("tractor.speed_ref", t0, t1);
    let (a_ref, ph_ref, _, _) = fit_sine(&tc, &rc, f_cmd);
    assert!((a_ref - a_cmd).abs() < 1e-9, "command amplitude {a_ref}");

    // The linear speed loop, from the parameters alone (fmu-tractor's
    // governor, mechanics' tire law), small signals about the working point:
    //   rim side    m_d s V_r = F_g - F_t      (drivetrain + tractor wheels)
    //   ground side m_b s V   = F_t - c_d V    (the three bodies + free wheels;
    //               c_d = dD/dv = F_i (B + 2 C v0) rows, the draft's speed term)
    //   tires       (v0 + sigma s) F_t = C_s (V_r - V) - C_sv V
    //               (the relaxation equation sigma s' + v s = v_rim - v,
    //               linearised: Brixius slip stiffness C_s summed over the
    //               driven wheels, C_sv = sum of C_i s0_i at working slip s0)
    //   governor    F_g = m_T (kp + ki/s)(R + c - V_r), with the slip
    //               velocity filtered: c = k_o/(s + k_o) (V_r - V)
    // Rolling resistance f Fz does not depend on speed, so it drops out.
    // Eliminating V_r and F_t:
    //   V/R = K / (B + K A - K k_o (A - 1)/(s + k_o)),  K = m_T (kp + ki/s),
    //   A = 1 + ((m_b s + c_d)(v0 + sigma s) + C_sv) / C_s,  B = m_d s A + m_b s + c_d.
    let v0 = rec.mean("tractor.speed", t0, t1);
    let spin_mass = |e: &str, i: usize| -> f64 {
        let axle = if i <= 2 { "tire_f" } else { "tire_r" };
        let ratio = rec.mean(&format!("{e}.wheel[{i}].omega"), t0, t1) / v0;
        param(&format!("{e}.{axle}.spin_inertia")) * ratio * ratio
    };
    let mut m_b = param("tractor.mass")
        + param("hopper.mass")
        + rec.mean("hopper.product_mass", t0, t1)
        + param("seeder.mass");
    for e in ["hopper", "seeder"] {
        m_b += (1..=4).map(|i| spin_mass(e, i)).sum::<f64>();
    }
    let rear = 0.5
        * (rec.mean("tractor.wheel[3].omega", t0, t1) + rec.mean("tractor.wheel[4].omega", t0, t1))
        / v0;
    let m_d = param("tractor.drivetrain_inertia") * rear * rear
        + (1..=4).map(|i| spin_mass("tractor", i)).sum::<f64>();
    let ci = param("tractor.ground.cone_index");
    // (C_i, C_i s0_i) per driven wheel: slip stiffness and its product with
    // the working slip state s0 (the |v| s term of the relaxation equation)
    let stiffness: Vec<(f64, f64)> = (1..=4)
        .map(|i| {
            let axle = if i <= 2 { "tire_f" } else { "tire_r" };
            let (b, d) = (
                param(&format!("tractor.{axle}.width")),
                2.0 * param(&format!("tractor.{axle}.radius")),
            );
            let h = param(&format!("tractor.{axle}.section_height"));
            let fz = rec.mean(&format!("tractor.wheel[{i}].Fz"), t0, t1);
            let delta = rec.mean(&format!("tractor.wheel[{i}].deflection"), t0, t1);
            let slip = rec.mean(&format!("tractor.wheel[{i}].slip"), t0, t1);
            let bn = ci * b * d / fz * (1.0 + 5.0 * delta / h) / (1.0 + 3.0 * b / d);
            let mu = 0.88 * (1.0 - (-0.1 * bn).exp());
            // F = mu Fz (1 - exp(-7.5 s_b)), s_b = s / (1 + s): dF/ds
            let s_state = slip / (1.0 - slip);
            let c = mu * fz * 7.5 * (-7.5 * slip).exp() / (1.0 + s_state).powi(2);
            (c, c * s_state)
        })
        .collect();
    let c_s: f64 = stiffness.iter().map(|(c, _)| c).sum();
    let c_sv: f64 = stiffness.iter().map(|(_, cs)| cs).sum();
    let sigma = param("tractor.tire_r.relaxation_long");
    let m_t = param("tractor.mass");
    let (kp, ki) = (param("tractor.governor.kp"), param("tractor.governor.ki"));
    let k_o = param("tractor.governor.ground_gain");
    let s = Complex::new(0.0, 2.0 * PI * f_cmd);
    let k = (s * kp + ki) * m_t / s;
    let c_d = param("seeder.draft.F")
        * (param("seeder.draft.B") + 2.0 * param("seeder.draft.C") * v0)
        * param("seeder.rows");
    let ground = s * m_b + c_d;
    let a = (ground * (s * sigma + v0) + c_sv) / c_s + 1.0;
    let b = s * m_d * a + ground;
    let response = k / (b + k * a - k * k_o * (a - 1.0) / (s + k_o));
    let m_eff = m_b + m_d;
    let gain_lin = response.norm();
    let phase_lin = response.arg();
    println!(
        "harmonic command {a_cmd} m/s at {f_cmd} Hz; linear speed loop (m_eff = {:.0} kg): \
         gain {gain_lin:.4}, phase {:.2} deg",
        m_eff,
        phase_lin.to_degrees()
    );

    let mut amps = Vec::new();
    for e in ["tractor", "hopper", "seeder"] {
        let (t, v) = rec.window(&format!("{e}.speed"), t0, t1);
        let f_dom = dominant_frequency(&t, &v, 0.02, 0.5);
        let (a, ph, mean, rms) = fit_sine(&t, &v, f_cmd);
        let phase = wrap_degrees((ph - ph_ref).to_degrees());
        println!(
            "  {e:8}: dominant {f_dom:.4} Hz, amplitude {a:.5} m/s (gain {:.4}), \
             phase {phase:.2} deg, mean {mean:.4} m/s, rms residual {rms:.2e} m/s",
            a / a_cmd
        );
        // at the command frequency: the scan's resolution is 0.0012 Hz
        assert!((f_dom - f_cmd).abs() < 0.003, "{e}: dominant {f_dom} Hz");
        // harmonic: a sine at that frequency leaves < 2 % of the amplitude
        // (the governor's power limit would clip the peaks and distort it)
        assert!(rms < 0.02 * a, "{e}: residual {rms} of amplitude {a}");
        // the mean stays at the offset 2.8 m/s (no clipping, integral action)
        assert!((mean - V_WORK).abs() < 0.005, "{e}: mean {mean}");
        // amplitude and phase of the linear loop: 2 % and 2 degrees cover
        // what the linear model leaves out (the tread damping, the hinges'
        // compliance, pitch and load transfer, the free wheels' spin modes;
        // measured: 0.5 % and 0.4 degrees)
        assert!(
            (a / a_cmd / gain_lin - 1.0).abs() < 0.02,
            "{e}: gain {} vs linear {gain_lin}",
            a / a_cmd
        );
        assert!(
            (phase - phase_lin.to_degrees()).abs() < 2.0,
            "{e}: phase {phase} vs linear {}",
            phase_lin.to_degrees()
        );
        amps.push(a);
    }
    // the elements move together: hinges of 1e7 N/m let them differ only by
    // the hinges' millimetre stretch; 1 % of the amplitude
    for a in &amps[1..] {
        assert!((a / amps[0] - 1.0).abs() < 0.01, "amplitudes {amps:?}");
    }
}

#[test]
fn tractor_front_and_rear_wheel_speeds_differ_and_the_sides_agree() {
    // Fig. 8 on the straight run, at steady 2.8 m/s
    let (rec, param) = run("straight-run");
    let (t0, t1) = (40.0, 60.0);
    let w: Vec<f64> = (1..=4)
        .map(|i| rec.mean(&format!("tractor.wheel[{i}].omega"), t0, t1))
        .collect();
    let (front, rear) = (0.5 * (w[0] + w[1]), 0.5 * (w[2] + w[3]));
    // the MFWD gears the front axle to the rear at i = (R_r / R_f)(1 + lead)
    let ratio = param("tractor.tire_r.radius") / param("tractor.tire_f.radius")
        * (1.0 + param("tractor.mfwd_lead"));
    println!(
        "wheel speeds at 2.8 m/s: front {:.4} / {:.4}, rear {:.4} / {:.4} rad/s (left / right); \
         front/rear {:.4}, gear ratio {ratio:.4}",
        w[0],
        w[1],
        w[2],
        w[3],
        front / rear
    );
    // the sides agree: straight ahead, symmetric unit; 1e-4 relative is
    // rounding and start-up asymmetry of the order of the solver tolerance
    // (a real difference, e.g. in a turn, is percent)
    assert!((w[0] - w[1]).abs() < 1e-4 * front, "front sides {w:?}");
    assert!((w[2] - w[3]).abs() < 1e-4 * rear, "rear sides {w:?}");
    // front and rear differ: by the gear ratio (1.33), to 0.1 %
    assert!(front / rear > 1.2, "front {front} rear {rear}");
    assert!((front / rear / ratio - 1.0).abs() < 1e-3);
    // and every row of the run agrees side to side, not only the mean
    let (_, w1) = rec.window("tractor.wheel[1].omega", 0.0, 60.0);
    let (_, w2) = rec.window("tractor.wheel[2].omega", 0.0, 60.0);
    let worst = w1
        .iter()
        .zip(&w2)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-3, "front sides differ by {worst} rad/s");
}

#[test]
fn driven_tires_deflect_near_the_papers_band_and_r_dyn_is_r0_minus_a_third() {
    // Fig. 9: deflection and dynamic radius of the driven wheels (the
    // 8345R's MFWD drives all four) on the straight run, openers in
    let (rec, param) = run("straight-run");
    let g = 9.81;
    let m = param("tractor.mass");
    let (xf, xr) = (param("tractor.axle_f.x"), param("tractor.axle_r.x"));
    let l = xf - xr;
    let (kf, kr) = (
        param("tractor.tire_f.stiffness"),
        param("tractor.tire_r.stiffness"),
    );
    // static deflection at rest: axle loads m g l_r / L, m g l_f / L shared
    // by two tires, delta = W / k (the body starts at its static ride
    // height, so t = 0 is the analytic value to 1 %)
    let static_f = m * g * (-xr) / l / 2.0 / kf;
    let static_r = m * g * xf / l / 2.0 / kr;
    let d: Vec<f64> = (1..=4)
        .map(|i| rec.at(&format!("tractor.wheel[{i}].deflection"), 0.0))
        .collect();
    println!(
        "static deflection: front {:.4} m (analytic {static_f:.4}), rear {:.4} m (analytic {static_r:.4})",
        d[0], d[2]
    );
    assert!((d[0] / static_f - 1.0).abs() < 0.01);
    assert!((d[2] / static_r - 1.0).abs() < 0.01);

    // under traction, steady 2.8 m/s, openers in
    let (t0, t1) = (40.0, 60.0);
    let dw: Vec<f64> = (1..=4)
        .map(|i| rec.mean(&format!("tractor.wheel[{i}].deflection"), t0, t1))
        .collect();
    let rd: Vec<f64> = (1..=4)
        .map(|i| rec.mean(&format!("tractor.wheel[{i}].r_dyn"), t0, t1))
        .collect();
    let (_, all_f) = rec.window("tractor.wheel[1].deflection", 0.0, 60.0);
    let (_, all_r) = rec.window("tractor.wheel[3].deflection", 0.0, 60.0);
    let span = |v: &[f64]| {
        v.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            })
    };
    let (sf, sr) = (span(&all_f), span(&all_r));
    println!(
        "under traction: deflection front {:.4} m, rear {:.4} m; r_dyn front {:.4} m, rear {:.4} m; \
         over the run front {:.4}..{:.4} m, rear {:.4}..{:.4} m (paper: 0.06-0.09 m)",
        dw[0], dw[2], rd[0], rd[2], sf.0, sf.1, sr.0, sr.1
    );
    // the rear (the larger, most loaded driven tires) fall inside the band
    for x in &dw[2..] {
        assert!((0.06..=0.09).contains(x), "rear deflection {x} m");
    }
    // every driven tire is near it: within 0.02 m (the front axle is
    // unloaded by the pull's pitching moment, see docs/seed000.md)
    for x in &dw {
        assert!((0.04..=0.11).contains(x), "deflection {x} m");
    }
    // vertical equilibrium at steady state: the four tires carry the
    // tractor's weight less the drawbar's upward pull on the hitch, 0.5 %
    let fz: f64 = (1..=4)
        .map(|i| rec.mean(&format!("tractor.wheel[{i}].Fz"), t0, t1))
        .sum();
    let hitch = rec.mean("drawbar.Fz", t0, t1);
    println!(
        "tractor tires carry {:.1} kN = m g {:.1} kN - drawbar Fz {:.1} kN",
        fz / 1e3,
        m * g / 1e3,
        hitch / 1e3
    );
    assert!((fz / (m * g - hitch) - 1.0).abs() < 5e-3);

    // r_dyn = R0 - delta / 3 (rolling radius) and hub_height = R0 - delta
    // (seed 000's dynamic radius: flat ground, the tire always in contact)
    // on every recorded row of every wheel; 1e-9 m is rounding
    for i in 1..=4 {
        let r0 = param(&format!(
            "tractor.{}.radius",
            if i <= 2 { "tire_f" } else { "tire_r" }
        ));
        let (_, dl) = rec.window(&format!("tractor.wheel[{i}].deflection"), 0.0, 60.0);
        let (_, r) = rec.window(&format!("tractor.wheel[{i}].r_dyn"), 0.0, 60.0);
        let (_, h) = rec.window(&format!("tractor.wheel[{i}].hub_height"), 0.0, 60.0);
        for ((d, r), h) in dl.iter().zip(&r).zip(&h) {
            assert!(
                (r - (r0 - d.max(0.0) / 3.0)).abs() < 1e-9,
                "wheel {i}: r_dyn {r} vs {}",
                r0 - d / 3.0
            );
            assert!(
                (h - (r0 - d)).abs() < 1e-9,
                "wheel {i}: hub_height {h} vs {}",
                r0 - d
            );
        }
    }
    let hh: Vec<f64> = (1..=4)
        .map(|i| rec.mean(&format!("tractor.wheel[{i}].hub_height"), t0, t1))
        .collect();
    println!(
        "under traction: hub_height (seed 000's dynamic radius) front {:.4} m, rear {:.4} m",
        hh[0], hh[2]
    );
}

/// The tractor's pitch balance at steady traction: traction acts on the line
/// r_dyn below the hubs (its lever on the wheels, 2 delta / 3 under the
/// contact patches: the forward shift of the normal force a driven tire
/// carries), rolling resistance f Fz at the hubs (it is the
/// normal force's offset inside the tire, which puts the ground force of a
/// freely rolling wheel through its hub), the drawbar at the hitch, so the
/// axle loads follow from statics alone (the drivetrain torque is internal to
/// tractor + wheels). Measured: front axle 60.3 kN (statics 60.3 kN; 70.5 kN
/// at rest), front tires 0.060 m, rear 0.074 m. The 2 % tolerance covers the
/// small pitch of the body (lever arms taken level).
///
/// This test found the chassis counting the traction's pitching moment twice
/// (ground force at the contact *and* the full rim-torque reaction on the
/// body), which left the front axle only 47.3 kN under traction.
#[test]
fn tractor_axle_loads_under_traction_follow_from_statics() {
    let (rec, param) = run("straight-run");
    let (t0, t1) = (40.0, 60.0);
    let m = param("tractor.mass");
    let (xf, xr) = (param("tractor.axle_f.x"), param("tractor.axle_r.x"));
    let (hx, hz) = (param("tractor.D_hr.px"), param("tractor.D_hr.pz"));
    let z_cg = rec.mean("tractor.z", t0, t1);
    let (fx_h, fz_h) = (
        rec.mean("drawbar.Fx", t0, t1),
        rec.mean("drawbar.Fz", t0, t1),
    );
    let f = param("tractor.ground.f");
    // moments about the centre of mass (y, r x F): traction on the line
    // r_dyn below the hub (z = hub_height - r_dyn), rolling resistance at
    // the hub, hitch at (hx, hz); the axle loads Nf + Nr = m g - Fz_h at
    // the contacts close the sum
    let ground_moment: f64 = (1..=4)
        .map(|i| {
            let mean = |v: &str| rec.mean(&format!("tractor.wheel[{i}].{v}"), t0, t1);
            let (fx, fz) = (mean("Fx"), mean("Fz"));
            let (hub, r_dyn) = (mean("hub_height"), mean("r_dyn"));
            let rolling = -f * fz;
            (hub - r_dyn - z_cg) * (fx - rolling) + (hub - z_cg) * rolling
        })
        .sum();
    let m_other = ground_moment + hz * fx_h - hx * fz_h;
    let total = m * 9.81 - fz_h;
    // -xf Nf - xr (total - Nf) + m_other = 0
    let nf = (m_other - xr * total) / (xf - xr);
    let nf_model: f64 = (1..=2)
        .map(|i| rec.mean(&format!("tractor.wheel[{i}].Fz"), t0, t1))
        .sum();
    println!(
        "front axle load: statics {:.1} kN, model {:.1} kN",
        nf / 1e3,
        nf_model / 1e3
    );
    assert!((nf_model / nf - 1.0).abs() < 0.02);
}

//! The analyses (master::analysis): the harmonic fit against synthetic
//! signals, the frequency response of the real tractor FMU against an
//! independent linear single-track model (docs/models.md), the phase
//! behaviour, and the sweep machinery on seed 001's unit (table shape,
//! checks of the overrides, parallel = serial). Seed 001's study itself:
//! tests/seed001.rs.
//!
//! The FMU tests need the packaged FMUs (target/fmu/*.fmu, built by
//! `cargo xtask package`); they fail, naming the command, when missing.

mod fmus;

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use fmus::{fmu_path, require_fmus};

use master::analysis::cases::parse_values;
use master::analysis::fit::{unity_crossing, wrap_degrees};
use master::analysis::{
    AnalysisError, CaseHost, Combine, FreqOptions, FreqReport, SetAxis, SweepOptions, cases,
    fit_harmonic, frequency_response, parse_frequencies, sweep,
};
use master::fmu::Fmu;
use master::import::FmuSet;
use master::layout::{Layout, VarRef};

fn var(s: &str) -> VarRef {
    VarRef::parse(s).unwrap()
}

// ---------------------------------------------------------------- fitting

#[test]
fn harmonic_fit_recovers_a_synthetic_signal_exactly() {
    // y = 0.37 sin(w t + 0.9) + 1.25 - 0.04 t, sampled at 100 Hz over 2.3
    // periods (not whole: least squares does not need them) from t = 17 s
    let w = 0.35;
    let t: Vec<f64> = (0..)
        .map(|i| 17.0 + 0.01 * f64::from(i))
        .take_while(|&t| t <= 17.0 + 2.3 * 2.0 * PI / w)
        .collect();
    let y: Vec<f64> = t
        .iter()
        .map(|&t| 0.37 * (w * t + 0.9).sin() + 1.25 - 0.04 * t)
        .collect();
    let f = fit_harmonic(&t, &y, w).unwrap();
    assert!((f.amplitude() - 0.37).abs() < 1e-11, "{f:?}");
    assert!((f.phase() - 0.9).abs() < 1e-11, "{f:?}");
    assert!((f.drift + 0.04).abs() < 1e-12, "{f:?}");
    // offset is the value at the window's centre
    assert!((f.offset - (1.25 - 0.04 * f.t_mid)).abs() < 1e-10, "{f:?}");
    assert!(f.rms_residual < 1e-12, "{f:?}");
}

#[test]
fn amplitude_and_phase_ratio_of_two_synthetic_signals_are_exact() {
    // input 0.01 sin(w t); output 0.05 sin(w t - 1.2) + offset + drift:
    // AFR = 5, PFR = -68.754935 deg
    let w = 0.2;
    let t: Vec<f64> = (0..6284).map(|i| 30.0 + 0.01 * f64::from(i)).collect();
    let u: Vec<f64> = t.iter().map(|&t| 0.01 * (w * t).sin()).collect();
    let y: Vec<f64> = t
        .iter()
        .map(|&t| 0.05 * (w * t - 1.2).sin() - 0.3 + 0.002 * t)
        .collect();
    let (fu, fy) = (
        fit_harmonic(&t, &u, w).unwrap(),
        fit_harmonic(&t, &y, w).unwrap(),
    );
    let afr = fy.amplitude() / fu.amplitude();
    let pfr = wrap_degrees((fy.phase() - fu.phase()).to_degrees());
    assert!((afr - 5.0).abs() < 1e-10, "AFR {afr}");
    assert!((pfr - (-1.2f64).to_degrees()).abs() < 1e-9, "PFR {pfr}");
}

#[test]
fn phase_wrapping_and_unity_crossing() {
    assert_eq!(wrap_degrees(190.0), -170.0);
    assert_eq!(wrap_degrees(-180.0), 180.0);
    assert!((wrap_degrees(-450.0) - (-90.0)).abs() < 1e-12);
    // AFR 2 at w = 0.1, 0.5 at w = 0.4: crosses 1 at 0.1 + (1/1.5) 0.3 = 0.3
    let w = unity_crossing(&[(0.05, 3.0), (0.1, 2.0), (0.4, 0.5), (0.5, 0.3)]).unwrap();
    assert!((w - 0.3).abs() < 1e-12, "{w}");
    assert_eq!(unity_crossing(&[(0.1, 3.0), (0.2, 2.0)]), None);
}

#[test]
fn frequency_lists_ranges_and_units() {
    let w = parse_frequencies("0.05:0.5:0.01").unwrap();
    assert_eq!(w.len(), 46);
    assert_eq!(w[0], 0.05);
    assert_eq!(w[15], 0.2);
    assert_eq!(*w.last().unwrap(), 0.5);
    assert_eq!(parse_frequencies("0.2,0.3").unwrap(), vec![0.2, 0.3]);
    let hz = parse_frequencies("0.5Hz").unwrap();
    assert!(
        (hz[0] - PI).abs() < 1e-15,
        "0.5 Hz is 3.14 rad/s, as seed 001 says"
    );
    assert!(parse_frequencies("0.1:0.05:0.01").is_err());
    assert!(parse_frequencies("-1").is_err());
    assert_eq!(
        parse_values("0.10:0.16:0.02").unwrap(),
        ["0.1", "0.12", "0.14", "0.16"]
    );
}

#[test]
fn cases_are_the_product_or_the_zip_of_the_axes() {
    let a = SetAxis::parse("tractor.ground.f=0.1,0.12,0.14").unwrap();
    let b = SetAxis::parse("*.D_hf.px=1,2").unwrap();
    assert_eq!(a.target, var("tractor.ground.f"));
    assert_eq!(b.target.element, "*");
    let p = cases(&[a.clone(), b.clone()], Combine::Product).unwrap();
    assert_eq!(p.len(), 6);
    // the last axis varies fastest
    let vals: Vec<(String, String)> = p
        .iter()
        .map(|c| (c.sets[0].1.clone(), c.sets[1].1.clone()))
        .collect();
    assert_eq!(vals[0], ("0.1".into(), "1".into()));
    assert_eq!(vals[1], ("0.1".into(), "2".into()));
    assert_eq!(vals[5], ("0.14".into(), "2".into()));
    assert!(cases(&[a.clone(), b], Combine::Zip).is_err());
    let c = SetAxis::parse("drill.mass=1,2,3").unwrap();
    let z = cases(&[a, c], Combine::Zip).unwrap();
    assert_eq!(z.len(), 3);
    assert_eq!(z[2].sets[1].1, "3");
    assert!(SetAxis::parse("tractor.mass").is_err());
    assert!(SetAxis::parse("mass=1").is_err());
}

// ------------------------------------------------ the tractor and a model

/// The tractor alone at 2.8 m/s, steering held at 0 (freqresp replaces it).
/// Rolling resistance f = 0.02, so the drive force (and with it the load
/// transfer off the front axle and the traction share of the friction
/// ellipse) is small, as the linear model assumes.
fn tractor_layout(dir: &Path) -> Layout {
    let fmu = fmu_path("tractor");
    let xml = format!(
        r#"<layout name="tractor-alone">
  <element name="tractor" fmu="{}">
    <param name="v0" value="2.8"/>
    <param name="ground.f" value="0.02"/>
  </element>
  <signal to="tractor.speed_ref" kind="constant" value="2.8"/>
  <signal to="tractor.steer" kind="constant" value="0"/>
  <run start="0" stop="10" step="0.001">
    <record interval="0.01" variables="tractor.x tractor.y tractor.yaw tractor.speed"/>
  </run>
</layout>"#,
        fmu.display()
    );
    let path = dir.join("tractor.xml");
    std::fs::write(&path, xml).unwrap();
    Layout::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Frequencies (rad/s) of the tractor's response test.
const TRACTOR_OMEGAS: [f64; 5] = [0.2, 0.5, 1.0, 2.0, 4.0];
/// Steering amplitude, rad (0.29 deg): slip angles stay ~1e-3 rad, far in
/// the linear part of the tires' tanh law.
const TRACTOR_AMPLITUDE: f64 = 0.005;

fn tractor_response() -> &'static FreqReport {
    static REPORT: OnceLock<FreqReport> = OnceLock::new();
    REPORT.get_or_init(|| {
        require_fmus();
        let dir = tempfile::tempdir().unwrap();
        let layout = tractor_layout(dir.path());
        let mut opts = FreqOptions::new(
            var("tractor.steer"),
            var("tractor.yaw"),
            TRACTOR_OMEGAS.to_vec(),
            TRACTOR_AMPLITUDE,
        );
        // the tractor's own transients (yaw poles ~15 rad/s, governor) die
        // out in a few seconds
        opts.settle = 10.0;
        opts.periods = 2;
        opts.plot = None;
        let mut fmus = FmuSet::default();
        frequency_response(&layout, &opts, &mut fmus).unwrap_or_else(|e| panic!("{e}"))
    })
}

/// Start values of the tractor FMU's parameters.
fn tractor_parameter(name: &str) -> f64 {
    static FMU: OnceLock<std::sync::Arc<Fmu>> = OnceLock::new();
    let fmu = FMU.get_or_init(|| {
        require_fmus();
        Fmu::open(&fmu_path("tractor")).unwrap()
    });
    fmu.model_description()
        .variable(name)
        .and_then(|v| v.start_value())
        .unwrap_or_else(|| panic!("no start value for {name}"))
}

/// The linear single-track (bicycle) model of docs/models.md, built
/// here from the FMU's parameters, without the hitch axle:
/// r/delta = (b1 s + b0) / (s^2 + a1 s + a0), heading = r / s.
/// Returns (|psi/delta|, arg(psi/delta) in degrees) at w.
fn bicycle_heading_response(w: f64, v: f64) -> (f64, f64) {
    let g = 9.81;
    let m = tractor_parameter("mass");
    let iz = tractor_parameter("Jzz");
    let lf = tractor_parameter("axle_f.x");
    let lr = -tractor_parameter("axle_r.x");
    let l = lf + lr;
    // axle cornering stiffness = coefficient (per unit load, per wheel) x
    // the axle's static load (its two wheels)
    let cf = tractor_parameter("tire_f.cornering") * m * g * lr / l;
    let cr = tractor_parameter("tire_r.cornering") * m * g * lf / l;
    // sums over the axles at x_f = +lf, x_r = -lr
    let sc = cf + cr;
    let scx = cf * lf - cr * lr;
    let scx2 = cf * lf * lf + cr * lr * lr;
    let a1 = sc / (m * v) + scx2 / (iz * v);
    let a0 = (sc * scx2 - scx * scx) / (m * iz * v * v) - scx / iz;
    let b1 = lf * cf / iz;
    let b0 = cf * cr * l / (m * iz * v);
    // check against the C_h = 0 forms docs/models.md gives
    let a0_alt = cf * cr * l * l / (m * iz * v * v) + (lr * cr - lf * cf) / iz;
    assert!((a0 - a0_alt).abs() < 1e-9 * a0.abs());
    // G(jw) = (b0 + j b1 w) / (a0 - w^2 + j a1 w); heading: G / (j w)
    let num = (b0, b1 * w);
    let den = (a0 - w * w, a1 * w);
    let mag = num.0.hypot(num.1) / den.0.hypot(den.1) / w;
    let phase = (num.1.atan2(num.0) - den.1.atan2(den.0)).to_degrees() - 90.0;
    (mag, phase)
}

#[test]
fn tractor_heading_response_approaches_the_linear_single_track_model() {
    // Tolerances: the FMU is not the linear model. It has lateral
    // relaxation lengths (0.6 m, a lag sigma/v = 0.21 s on the side forces)
    // with tread damping on the rate of the slip state (a lead on the side
    // force), longitudinal forces (the MFWD front axle runs 3 % ahead; the
    // drive force moves load to the rear axle: with f = 0.02 about 2 % of
    // the front load), roll and pitch on the tire springs, and a speed
    // governor. At low frequency the response is quasi-static and the two
    // agree closely (measured: AFR +1.2 % at 0.2 rad/s, +2.3 % at 1 rad/s,
    // PFR within 0.2 deg); the tire dynamics make the gap grow with
    // frequency (+5.5 % at 2 rad/s, +17 % and -5.7 deg at 4 rad/s, where the
    // comparison is printed, not asserted). Asserted: AFR within 3 % and
    // PFR within 1 deg for w <= 1 rad/s, 8 % and 2 deg at 2 rad/s, and the
    // gap shrinking as w falls (the FMU approaches the model).
    let r = tractor_response();
    let c = &r.curves[0];
    let v = 2.8;
    let mut lines = Vec::new();
    let mut gaps = Vec::new();
    for p in &c.points {
        assert!(p.error.is_none(), "w = {}: {:?}", p.omega, p.error);
        let (afr_ref, pfr_ref) = bicycle_heading_response(p.omega, v);
        let rel = p.afr / afr_ref - 1.0;
        let dphi = p.pfr_deg - pfr_ref;
        lines.push(format!(
            "w {:.2}: AFR {:.4} (model {:.4}, {:+.2} %), PFR {:.2} deg (model {:.2}, {:+.2})",
            p.omega,
            p.afr,
            afr_ref,
            100.0 * rel,
            p.pfr_deg,
            pfr_ref,
            dphi
        ));
        let (tol_afr, tol_phase) = match p.omega {
            w if w <= 1.0 => (0.03, 1.0),
            w if w <= 2.0 => (0.08, 2.0),
            _ => (f64::INFINITY, f64::INFINITY),
        };
        assert!(
            rel.abs() < tol_afr && dphi.abs() < tol_phase,
            "{}",
            lines.join("\n")
        );
        gaps.push(rel.abs());
    }
    eprintln!("{}", lines.join("\n"));
    assert!(
        gaps.windows(2).all(|g| g[0] < g[1]),
        "the relative AFR gap should shrink towards low frequency: {gaps:?}"
    );
}

#[test]
fn tractor_heading_lags_more_as_the_frequency_rises() {
    // heading = integral of the yaw rate: -90 deg at low frequency, more lag
    // as the tire and yaw dynamics come in
    let r = tractor_response();
    let p = &r.curves[0].points;
    assert!(p[0].pfr_deg < -89.0 && p[0].pfr_deg > -95.0, "{p:?}");
    for w in p.windows(2) {
        assert!(
            w[1].pfr_deg < w[0].pfr_deg,
            "PFR {} at {} rad/s, {} at {} rad/s",
            w[0].pfr_deg,
            w[0].omega,
            w[1].pfr_deg,
            w[1].omega
        );
        // and the heading amplitude falls (an integrator: ~1/w)
        assert!(w[1].afr < w[0].afr);
    }
    // the drift term took the heading's trend; the residual is small
    for q in p {
        let fy = q.output.unwrap();
        assert!(fy.rms_residual < 0.02 * fy.amplitude(), "{q:?}");
    }
}

// ------------------------------------------------------- seed 001's unit

fn seed001_layout() -> Layout {
    fmus::load_layout("studies/seed001/distributor-drill.xml")
}

// ------------------------------------------------------------------ sweep

fn sweep_opts(out: Option<PathBuf>, jobs: Option<usize>) -> SweepOptions {
    SweepOptions {
        axes: vec![
            SetAxis::parse("*.ground.f=0.10,0.16").unwrap(),
            SetAxis::parse("distributor.D_hf.px=2.15,3.15").unwrap(),
            SetAxis::parse("tractor.tire_f.cornering=4,5,6").unwrap(),
        ],
        combine: Combine::Product,
        out,
        per_run_csv: true,
        finals: vec!["*.x".into(), "*.y".into(), "tractor.yaw".into()],
        jobs,
        stop: Some(3.0),
        progress: false,
        host: CaseHost::default(),
    }
}

#[test]
fn sweep_writes_one_row_per_combination_and_parallel_equals_serial() {
    let mut layout = seed001_layout();
    // a steady turn, so the steering side of the model does something
    layout
        .signals
        .iter_mut()
        .filter(|s| s.to == var("tractor.steer"))
        .for_each(|s| s.shape = master::layout::Shape::Constant { value: 0.05 });
    let dir = tempfile::tempdir().unwrap();
    let mut fmus = FmuSet::default();
    let par = sweep(
        &layout,
        &sweep_opts(Some(dir.path().to_path_buf()), None),
        &mut fmus,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let ser = sweep(&layout, &sweep_opts(None, Some(1)), &mut fmus).unwrap();

    // shape: 2 x 2 x 3 rows, the set values in product order
    assert_eq!(par.rows.len(), 12);
    assert_eq!(
        par.set_names,
        [
            "*.ground.f",
            "distributor.D_hf.px",
            "tractor.tire_f.cornering"
        ]
    );
    assert_eq!(par.rows[0].sets, ["0.10", "2.15", "4"]);
    assert_eq!(par.rows[1].sets, ["0.10", "2.15", "5"]);
    assert_eq!(par.rows[11].sets, ["0.16", "3.15", "6"]);
    assert_eq!(par.hinge_names, ["drawbar", "rear_joint"]);
    // final x of 3 elements + their ports' x (D_hf.x, D_hr.x), y likewise,
    // and the tractor's yaw
    assert!(par.final_names.contains(&"tractor.yaw".to_string()));
    assert!(par.final_names.contains(&"drill.x".to_string()));
    for r in &par.rows {
        assert_eq!(r.status, "ok");
        assert!((r.end - 3.0).abs() < 1e-9);
        assert!(r.finals.iter().all(|v| v.is_finite()));
        assert!(r.max_gaps.iter().all(|&g| g > 0.0 && g < 0.01), "{r:?}");
        assert!(r.csv.as_ref().unwrap().is_file());
    }
    // the runs differ (the overrides took effect)
    let yaw = par
        .final_names
        .iter()
        .position(|n| n == "tractor.yaw")
        .unwrap();
    assert_ne!(par.rows[0].finals[yaw], par.rows[2].finals[yaw]);
    assert_ne!(par.rows[0].finals[yaw], par.rows[6].finals[yaw]);
    // the table on disk: header + 12 rows
    let text = std::fs::read_to_string(dir.path().join("sweep.csv")).unwrap();
    assert_eq!(text.lines().count(), 13);
    assert!(text.lines().next().unwrap().starts_with(
        "run,*.ground.f,distributor.D_hf.px,tractor.tire_f.cornering,status,end_s,wall_s,final."
    ));

    // parallel and serial, and each case in a child process (as `master
    // sweep` runs them): bit-identical
    let mut opts = sweep_opts(None, None);
    opts.host.program = Some(env!("CARGO_BIN_EXE_master").into());
    let hosted = sweep(&layout, &opts, &mut fmus).unwrap();
    for other in [&ser, &hosted] {
        assert_eq!(other.rows.len(), par.rows.len());
        for (a, b) in par.rows.iter().zip(&other.rows) {
            assert_eq!(a.sets, b.sets);
            assert_eq!(b.status, "ok");
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a.finals), bits(&b.finals), "run {}", a.run);
            assert_eq!(bits(&a.max_gaps), bits(&b.max_gaps), "run {}", a.run);
        }
    }
}

#[test]
fn an_unknown_parameter_or_element_in_set_is_an_error_naming_it() {
    let layout = seed001_layout();
    let mut fmus = FmuSet::default();
    let mut opts = sweep_opts(None, Some(1));
    opts.axes = vec![SetAxis::parse("tractor.no_such_param=1,2").unwrap()];
    let e = sweep(&layout, &opts, &mut fmus).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, AnalysisError::Layout { .. }), "{msg}");
    assert!(
        msg.contains("no_such_param") && msg.contains("unknown variable"),
        "{msg}"
    );
    assert!(msg.contains("--set tractor.no_such_param=1"), "{msg}");

    opts.axes = vec![SetAxis::parse("plough.mass=1").unwrap()];
    let msg = sweep(&layout, &opts, &mut fmus).unwrap_err().to_string();
    assert!(msg.contains("unknown element 'plough'"), "{msg}");
    assert!(msg.contains("tractor, distributor, drill"), "{msg}");

    // an output is not a parameter
    opts.axes = vec![SetAxis::parse("tractor.speed=1").unwrap()];
    let msg = sweep(&layout, &opts, &mut fmus).unwrap_err().to_string();
    assert!(
        msg.contains("'speed'") && msg.contains("cannot be set"),
        "{msg}"
    );

    // a value that is not a number
    opts.axes = vec![SetAxis::parse("drill.mass=heavy").unwrap()];
    let msg = sweep(&layout, &opts, &mut fmus).unwrap_err().to_string();
    assert!(msg.contains("\"heavy\" is not a valid Real"), "{msg}");

    // freqresp on something that is not an input
    let o = FreqOptions::new(var("tractor.yaw"), var("tractor.yaw"), vec![1.0], 0.01);
    let msg = frequency_response(&layout, &o, &mut fmus)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("yaw"), "{msg}");
}

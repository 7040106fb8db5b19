//! Seed 001's study (docs/seed001.md): the paper-model FMU measured by
//! `master freqresp` against its analytic transfer function, the
//! co-simulated unit under the paper's assumptions against the same model
//! with the same machines, the unit with full tires against kinematic
//! steering, and that the layouts describe the paper model's machines.
//!
//! The FMU tests need the packaged FMUs (target/fmu/*.fmu, built by
//! `cargo xtask package`); they fail, naming the command, when missing.

mod fmus;

use fmu_seed001::linear::LinearModel;
use fmu_seed001::params::PaperParams;
use fmu_seed001::response::transfer;
use master::analysis::{FreqOptions, FreqReport, SetAxis, frequency_response};
use master::import::FmuSet;
use master::layout::{Layout, VarRef};

fn var(s: &str) -> VarRef {
    VarRef::parse(s).unwrap()
}

fn freqresp(
    layout: &str,
    input: &str,
    output: &str,
    omegas: &[f64],
    amplitude: f64,
    sets: &[&str],
) -> FreqReport {
    let layout = fmus::load_layout(layout);
    let mut opts = FreqOptions::new(var(input), var(output), omegas.to_vec(), amplitude);
    opts.axes = sets.iter().map(|s| SetAxis::parse(s).unwrap()).collect();
    opts.plot = None;
    frequency_response(&layout, &opts, &mut FmuSet::default()).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_paper_model_fmu_measured_by_freqresp_is_its_transfer_function() {
    // studies/seed001/paper-model.xml, unchanged `master freqresp`: the
    // time-domain response of the FMU against W(j w) of the same model.
    // Tolerance 2e-3: the undamped modes (1.1 and 2.2 rad/s) are started
    // by switching the input on and never decay; over two input periods
    // the fit leaves up to 7e-4 of them in the amplitude below 0.4 rad/s
    // (1e-2 near the anti-resonance at 0.6: not tested). The phase: W is
    // real and negative, -180 deg; the fit of the input held over each
    // 10 ms macro step and the free modes leave 0.1 deg.
    let omegas = [0.1, 0.2, 0.3, 0.4];
    let r = freqresp(
        "studies/seed001/paper-model.xml",
        "paper.steer",
        "paper.yaw",
        &omegas,
        0.01,
        &["paper.f=0.10,0.16"],
    );
    for (curve, f) in r.curves.iter().zip([0.10, 0.16]) {
        let model = LinearModel::new(&PaperParams {
            f,
            ..PaperParams::default()
        });
        for p in &curve.points {
            let w = transfer(&model, p.omega).unwrap();
            assert!(w < 0.0);
            let d = p.afr / w.abs() - 1.0;
            eprintln!(
                "f {f}, w {}: AFR {:.5} vs {:.5} ({d:+.1e}), PFR {:.3}",
                p.omega,
                p.afr,
                w.abs(),
                p.pfr_deg
            );
            assert!(
                d.abs() < 2e-3,
                "f {f}, w {}: {} vs {}",
                p.omega,
                p.afr,
                w.abs()
            );
            assert!((p.pfr_deg + 180.0).abs() < 0.15, "{p:?}");
        }
    }
}

/// A parameter of an element of a layout, as written.
fn param(layout: &Layout, element: &str, name: &str) -> f64 {
    let e = layout
        .elements
        .iter()
        .find(|e| e.name == element)
        .unwrap_or_else(|| panic!("no element {element}"));
    let p = e
        .params
        .iter()
        .find(|p| p.name == name)
        .unwrap_or_else(|| panic!("{element}.{name} is not set in {}", layout.path.display()));
    p.value.parse().unwrap()
}

#[test]
fn the_layouts_describe_the_paper_models_machines() {
    // "The same machines": every figure the paper's coefficients use, read
    // from the layouts, equals the paper model's default (docs/seed001.md).
    let p = PaperParams::default();
    for path in [
        "studies/seed001/paper-assumptions.xml",
        "studies/seed001/distributor-drill.xml",
        "layouts/seed001-distributor-drill.xml",
    ] {
        let l = fmus::load_layout(path);
        let t = |n| param(&l, "tractor", n);
        let d = |n| param(&l, "distributor", n);
        let s = |n| param(&l, "drill", n);
        let close = |what: &str, layout: f64, model: f64| {
            assert!(
                (layout - model).abs() <= 1e-9 * model.abs().max(1.0),
                "{path}: {what} = {layout} in the layout, {model} in the paper model"
            );
        };
        close("m1", t("mass"), p.m1);
        close("J1", t("Jzz"), p.J1);
        close("l1 - a1", -t("D_hr.px"), p.l1 - p.a1);
        close("a1", t("axle_f.x"), p.a1);
        close("h1", t("axle_f.x"), p.h1);
        close("h2", -t("axle_r.x"), p.h2);
        // static front axle load by the lever rule
        let share = -t("axle_r.x") / (t("axle_f.x") - t("axle_r.x"));
        // (9.81 m/s^2: the models' standard gravity)
        assert!(
            (share * p.m1 * 9.81 / p.G1f - 1.0).abs() < 1e-3,
            "{path}: G1f"
        );
        close("m2", d("mass"), p.m2);
        close("J2", d("Jzz"), p.J2);
        close("a2", d("D_hf.px"), p.a2);
        close("l2", d("D_hf.px") - d("D_hr.px"), p.l2);
        close("h3", d("D_hf.px") - d("opener.x"), p.h3);
        close("R2", d("rows") * d("draft.A"), p.R2);
        close("m4", s("mass"), p.m4);
        close("J4", s("Jzz"), p.J4);
        close("a4", s("D_hf.px"), p.a4);
        close("l4", s("D_hf.px") - s("opener.x"), p.l4);
        close("R4", s("rows") * s("draft.A"), p.R4);
    }
}

#[test]
fn full_tires_and_paper_assumptions_differ_only_in_the_assumptions() {
    // distributor-drill.xml is paper-assumptions.xml with the paper's
    // simplifications switched back on: the same lines but for these.
    let read = |p: &str| std::fs::read_to_string(fmus::root().join(p)).unwrap();
    let body = |text: &str| -> Vec<String> {
        let start = text.find("<layout").unwrap();
        text[start..]
            .lines()
            .map(str::trim)
            .filter(|l| {
                !(l.contains("cornering\" value=\"0\"")
                    || l.contains("soil.lateral_coefficient\" value=\"0\"")
                    || l.contains("draft.along_axis\" value=\"true\"")
                    || l.contains("mfwd\" value=\"false\"")
                    || l.starts_with("<layout name="))
            })
            .map(String::from)
            .collect()
    };
    let paper = body(&read("studies/seed001/paper-assumptions.xml"));
    let full = body(&read("studies/seed001/distributor-drill.xml"));
    assert_eq!(paper, full);
    // and the shipped layout is the full-tire study, from its own folder
    let shipped = read("layouts/seed001-distributor-drill.xml")
        .replace("../target/fmu/", "../../target/fmu/");
    assert_eq!(body(&shipped), full);
}

#[test]
fn under_the_papers_assumptions_the_unit_follows_the_paper_model_with_its_load_in_work() {
    // The co-simulated unit without cornering forces, lateral soil
    // reactions or front drive has the paper model's structure, but its
    // steering force is where the steered wheels are: the model with
    // `steer_at_axle` (same machines, checked above). Its front axle in
    // work carries less than the static load (the drawbar pull lifts it),
    // and the steering force scales with that load, so the model gets the
    // load the co-simulation measures. Tolerance 5 %: what remains is the
    // 3D unit's own (tire springs, penalty hinges, two steered wheels of
    // different angles, slip relaxation); measured 3-4 %. PFR: W real and
    // positive (the wheels' rolling resistance pushes away from the
    // steered side), 0 deg within 0.5 deg.
    let f = 0.12;
    let layout = fmus::load_layout("studies/seed001/paper-assumptions.xml");
    let (resolved, slaves) = fmus::instantiate(&layout).unwrap();
    let (last, _) = fmus::run_with::<fmus::Last>(resolved, slaves, "paper-assumptions.xml");
    let front_load = last.get("tractor.wheel[1].Fz") + last.get("tractor.wheel[2].Fz");
    let params = PaperParams {
        f,
        G1f: front_load,
        steer_at_axle: true,
        ..PaperParams::default()
    };
    assert!(
        front_load < 0.9 * PaperParams::default().G1f,
        "{front_load} N"
    );
    let model = LinearModel::new(&params);
    let r = freqresp(
        "studies/seed001/paper-assumptions.xml",
        "tractor.steer",
        "tractor.yaw",
        &[0.15, 0.3],
        0.002,
        &[&format!("*.ground.f={f}")],
    );
    for p in &r.curves[0].points {
        let w = transfer(&model, p.omega).unwrap();
        let d = p.afr / w.abs() - 1.0;
        eprintln!(
            "w {}: AFR {:.4} vs model {:.4} ({d:+.3}), PFR {:.2}",
            p.omega,
            p.afr,
            w.abs(),
            p.pfr_deg
        );
        assert!(w > 0.0);
        assert!(d.abs() < 0.05, "{p:?} vs {w}");
        assert!(p.pfr_deg.abs() < 0.5, "{p:?}");
    }
}

#[test]
fn with_full_tires_the_unit_steers_kinematically() {
    // With cornering tires the heading follows the yaw rate of kinematic
    // steering, r = v alpha / L: heading / alpha = (v / L) / (j w), AFR =
    // v / (L w), PFR = -90 deg (docs/seed001.md). v = 2.5 m/s, L = 2.45 m.
    // Tolerance 5 % and 2 deg: understeer (the drawbar pull unloads the
    // front axle), the towed machines' side forces and the tire relaxation
    // (measured: -1.8 %, -0.46 deg at 0.2 rad/s; -1.5 %, -0.95 deg at 0.4).
    let r = freqresp(
        "studies/seed001/distributor-drill.xml",
        "tractor.steer",
        "tractor.yaw",
        &[0.2, 0.4],
        0.002,
        &[],
    );
    let (v, wheelbase) = (2.5, 1.47 + 0.98);
    for p in &r.curves[0].points {
        let kinematic = v / (wheelbase * p.omega);
        let d = p.afr / kinematic - 1.0;
        eprintln!(
            "w {}: AFR {:.4} vs v/(L w) {kinematic:.4} ({d:+.3}), PFR {:.2}",
            p.omega, p.afr, p.pfr_deg
        );
        assert!(d.abs() < 0.05, "{p:?}");
        assert!((p.pfr_deg + 90.0).abs() < 2.0, "{p:?}");
    }
}

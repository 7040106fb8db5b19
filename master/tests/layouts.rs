//! The shipped layouts (layouts/*.xml) on the real FMUs in target/fmu/.
//!
//! These tests need the packaged FMUs; they fail (not skip) when the .fmu
//! files are missing, with the command that builds them.

mod fmus;

use fmus::{Last, run_with};
use master::layout::Algorithm;
use master::resolved::Resolved;
use master::slave::Slave;

/// Every layout shipped in layouts/ (by file name, without `.xml`).
fn shipped() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(fmus::root().join("layouts"))
        .unwrap()
        .filter_map(|e| {
            let name = e.ok()?.file_name().into_string().ok()?;
            name.strip_suffix(".xml").map(String::from)
        })
        .collect();
    names.sort();
    assert!(names.len() >= 5, "{names:?}");
    names
}

/// Largest gap a hinge may open during these runs: the hinges' stiffness is
/// 1e7 N/m, so 10 mm is 100 kN, well above the drawbar pull of these units
/// (~50-60 kN at 2.8 m/s with the openers in).
const MAX_GAP: f64 = 0.010;

fn load(name: &str, stop: f64) -> (Resolved, Vec<Box<dyn Slave>>) {
    let mut layout = fmus::load_layout(&format!("layouts/{name}.xml"));
    layout.run.stop = stop;
    fmus::instantiate(&layout).unwrap_or_else(|e| panic!("{e}"))
}

/// The speed the layout asks of its tractor at time `t`.
fn speed_ref(name: &str, t: f64) -> f64 {
    let layout = fmus::load_layout(&format!("layouts/{name}.xml"));
    let s = layout
        .signals
        .iter()
        .find(|s| s.to.variable == "speed_ref")
        .unwrap_or_else(|| panic!("{name}: no speed_ref signal"));
    s.shape.at(t)
}

#[test]
fn every_shipped_layout_checks_and_runs_with_closed_hinges() {
    for name in shipped() {
        let name = name.as_str();
        let (resolved, slaves) = load(name, 30.0);
        assert!(
            resolved.warnings.is_empty(),
            "{name}: {:?}",
            resolved.warnings
        );
        let tractor_speed = format!("{}.speed", resolved.elements[0].name);
        let (last, summary) = run_with::<Last>(resolved, slaves, name);
        assert_eq!(summary.steps, 30_000);
        for h in &summary.hinges {
            assert!(
                h.initial_gap < 0.002,
                "{name}: hinge {} opens {} m after placement",
                h.name,
                h.initial_gap
            );
            assert!(
                h.max_gap < MAX_GAP,
                "{name}: hinge {} opened {:.4} m at t = {}",
                h.name,
                h.max_gap,
                h.max_gap_time
            );
        }
        // the governor brought the unit to its speed (2.8 m/s, seed 001's 2.5)
        let v = last.get(&tractor_speed);
        let target = speed_ref(name, 30.0);
        assert!(
            (v - target).abs() < 0.05,
            "{name}: tractor at {v} m/s, asked {target}"
        );
    }
}

#[test]
fn gauss_seidel_runs_every_shipped_layout_as_jacobi_does() {
    // Gauss-Seidel predicts the side of a hinge that has not stepped yet
    // (coupling/algorithm.rs); without it these layouts diverged within
    // 2-7 s. Over 10 s both algorithms agree to first order in h: the
    // tractor's position within 2 cm. (Gauss-Seidel's two hinge forces
    // come from different times, an O(h) error: on the default layout
    // 11.7, 5.7 and 2.9 mm at 1, 0.5 and 0.25 ms, while Jacobi moves by
    // 0.1 mm; the other layouts differ by less.)
    for name in shipped() {
        let name = name.as_str();
        let mut ends = Vec::new();
        for algorithm in [Algorithm::Jacobi, Algorithm::GaussSeidel] {
            let mut layout = fmus::load_layout(&format!("layouts/{name}.xml"));
            layout.run.stop = 10.0;
            layout.run.algorithm = algorithm;
            let (resolved, slaves) = fmus::instantiate(&layout).unwrap_or_else(|e| panic!("{e}"));
            let x = format!("{}.x", resolved.elements[0].name);
            let (last, summary) = run_with::<Last>(resolved, slaves, name);
            assert_eq!(summary.steps, 10_000, "{name} {algorithm:?}");
            for h in &summary.hinges {
                assert!(
                    h.max_gap < MAX_GAP,
                    "{name} {algorithm:?}: hinge {} opened {} m",
                    h.name,
                    h.max_gap
                );
            }
            ends.push(last.get(&x));
        }
        eprintln!(
            "{name}: tractor x jacobi {} gauss-seidel {} ({:+.2e} m)",
            ends[0],
            ends[1],
            ends[1] - ends[0]
        );
        assert!(
            (ends[0] - ends[1]).abs() < 0.02,
            "{name}: tractor x {ends:?}"
        );
    }
}

#[test]
fn the_elements_follow_each_other_in_layout_chain_order() {
    // tractor -> hopper -> seeder: each follower's centre is behind its leader
    let (resolved, slaves) = load("tractor-hopper-seeder", 2.0);
    let (last, _) = run_with::<Last>(resolved, slaves, "tractor-hopper-seeder");
    let (t, h, s) = (
        last.get("tractor.x"),
        last.get("hopper.x"),
        last.get("seeder.x"),
    );
    assert!(t > h && h > s, "x: tractor {t}, hopper {h}, seeder {s}");
    // the seed flow empties the cart once the openers are in
    let (resolved, slaves) = load("tractor-hopper-seeder", 10.0);
    let m0 = resolved.elements[1]
        .md
        .variable("product_mass0")
        .and_then(|v| v.start_value())
        .unwrap();
    let (last, _) = run_with::<Last>(resolved, slaves, "tractor-hopper-seeder");
    let demand = last.get("seeder.seed_demand");
    assert!(demand > 0.0, "seed_demand {demand}");
    assert!(
        last.get("hopper.product_mass") < m0,
        "the hopper did not empty"
    );
}

#[test]
fn an_fmu_packaged_before_its_sources_changed_is_refused() {
    // The guard every FMU test goes through (fmus::fmu_path): an FMU older
    // than a file its `.inputs` list names is stale, and so is one without
    // the list. Mtimes are set explicitly, so the order is certain.
    use std::fs::{File, FileTimes};
    use std::time::{Duration, SystemTime};
    let dir = tempfile::tempdir().unwrap();
    let (fmu, source) = (dir.path().join("x.fmu"), dir.path().join("lib.rs"));
    let at = |path: &std::path::Path, secs: u64| {
        let t = SystemTime::UNIX_EPOCH + Duration::from_secs(secs);
        File::options()
            .write(true)
            .open(path)
            .unwrap()
            .set_times(FileTimes::new().set_modified(t))
            .unwrap();
    };
    std::fs::write(&fmu, b"zip").unwrap();
    std::fs::write(&source, b"fn main() {}").unwrap();
    let why = fmus::packaged_from_current_sources(&fmu, dir.path()).unwrap_err();
    assert!(why.contains("no list of its sources"), "{why}");
    std::fs::write(dir.path().join("x.inputs"), "lib.rs\n").unwrap();
    at(&source, 2_000_000_000);
    at(&fmu, 1_000_000_000);
    let why = fmus::packaged_from_current_sources(&fmu, dir.path()).unwrap_err();
    assert!(why.contains("lib.rs"), "{why}");
    at(&fmu, 2_000_000_001);
    assert_eq!(
        fmus::packaged_from_current_sources(&fmu, dir.path()),
        Ok(())
    );
    // a listed source that is gone counts as changed
    std::fs::remove_file(&source).unwrap();
    assert!(fmus::packaged_from_current_sources(&fmu, dir.path()).is_err());
}

/// Every layout file under `layouts/` and `studies/` with a hinge.
fn shipped_layouts_with_hinges() -> Vec<String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut out = Vec::new();
    for dir in ["layouts", "studies/seed000", "studies/seed001"] {
        for e in std::fs::read_dir(root.join(dir)).unwrap() {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            let rel = format!("{dir}/{name}");
            if name.ends_with(".xml") && !fmus::load_layout(&rel).hinges.is_empty() {
                out.push(rel);
            }
        }
    }
    out.sort();
    assert!(out.len() >= 9, "{out:?}");
    out
}

#[test]
fn the_stability_estimate_is_conservative_for_every_shipped_layout() {
    // The limit is estimated from the effective reduced mass at the ports
    // (coupling/stability.rs); what is compared is the estimate against
    // the real, nonlinear unit: at the largest macro step `check` accepts
    // without a warning (half the smallest hinge limit) the layout must run
    // its whole stop time with its hinges closed, and twice that step must
    // be refused. (Measured: the default unit runs at 6 ms and diverges at
    // 8 ms; its estimate is 5.9 ms, so it runs at 2.9 ms and refuses 5.9.)
    for rel in shipped_layouts_with_hinges() {
        let layout = fmus::load_layout(&rel);
        let (resolved, _) = fmus::instantiate(&layout).unwrap_or_else(|e| panic!("{rel}: {e}"));
        let limit = resolved
            .stability
            .iter()
            .map(|s| s.h_max.min(s.h_max_rot.unwrap_or(f64::INFINITY)))
            .fold(f64::INFINITY, f64::min);
        let quiet = limit / 2.0;
        // the largest step that is at most that and divides the run into
        // whole steps (a few parts in 1e5 below it)
        let span = layout.run.stop - layout.run.start;
        let mut at = layout.clone();
        at.run.step = span / (span / quiet).ceil();
        // rows on that step's grid, about every 10 ms
        at.run.record.every =
            master::layout::Every::Steps(((0.01 / at.run.step).round() as u32).max(1));
        let (resolved, slaves) =
            fmus::instantiate(&at).unwrap_or_else(|e| panic!("{rel} at {quiet} s: {e}"));
        assert!(
            resolved.warnings.is_empty(),
            "{rel} at {quiet} s: {:?}",
            resolved.warnings
        );
        let (_, summary) = run_with::<Last>(resolved, slaves, &format!("{rel} at {quiet} s"));
        assert!(
            (summary.end - layout.run.stop).abs() < quiet,
            "{rel}: ended at {}",
            summary.end
        );
        for h in &summary.hinges {
            assert!(
                h.max_gap < 0.05,
                "{rel} at {quiet} s: {} opened {} m",
                h.name,
                h.max_gap
            );
        }
        let mut edge = layout.clone();
        edge.run.step = quiet;
        edge.run.record.every = master::layout::Every::Steps(1);
        let (resolved, _) = fmus::instantiate(&edge).unwrap_or_else(|e| panic!("{rel}: {e}"));
        // (that step does not divide the run: a warning says the last
        // step is shorter; no other warning)
        assert!(
            resolved
                .warnings
                .iter()
                .all(|w| w.to_string().contains("shorter step")),
            "{rel}: {:?}",
            resolved.warnings
        );
        let mut twice = layout.clone();
        twice.run.step = 2.0 * quiet;
        let e = match fmus::instantiate(&twice) {
            Ok(_) => panic!("{rel}: {} s accepted", 2.0 * quiet),
            Err(e) => e.to_string(),
        };
        assert!(
            e.contains("beyond the explicit-coupling stability limit"),
            "{rel}: {e}"
        );
    }
}

//! The shipped layouts (layouts/*.xml) on the real FMUs in target/fmu/.
//!
//! These tests need the packaged FMUs; they fail (not skip) when the .fmu
//! files are missing, with the command that builds them.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use master::execution::{Execution, RunOptions};
use master::fmu::Fmu;
use master::layout::{self, Layout, Resolved};
use master::observe::Observer;
use master::slave::Slave;

const LAYOUTS: [&str; 4] = [
    "tractor-hopper-seeder",
    "tractor-seeder-hopper",
    "hopper-on-tractor",
    "seed001-distributor-drill",
];

/// Largest gap a hinge may open during these runs: the hinges' stiffness is
/// 1e7 N/m, so 10 mm is 100 kN, well above the drawbar pull of these units
/// (~50-60 kN at 2.8 m/s with the openers in).
const MAX_GAP: f64 = 0.010;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn require_fmus() {
    let missing: Vec<String> = ["tractor", "hopper", "seeder"]
        .iter()
        .map(|n| root().join("target/fmu").join(format!("{n}.fmu")))
        .filter(|p| !p.exists())
        .map(|p| p.display().to_string())
        .collect();
    assert!(
        missing.is_empty(),
        "missing FMU(s): {}\nbuild them with `cargo xtask package` (from the workspace root), then run the tests again",
        missing.join(", ")
    );
}

fn load(name: &str, stop: f64) -> (Resolved, Vec<Box<dyn Slave>>) {
    require_fmus();
    let path = root().join("layouts").join(format!("{name}.xml"));
    let mut layout = Layout::load(&path).unwrap_or_else(|e| panic!("{e}"));
    layout.run.stop = stop;
    let mut fmus: Vec<(PathBuf, Arc<Fmu>)> = Vec::new();
    let resolved = layout::resolve(&layout, &mut |p: &Path| {
        let fmu = Fmu::open(p).map_err(|e| e.to_string())?;
        let md = Arc::new(fmu.model_description().clone());
        fmus.push((p.to_path_buf(), fmu));
        Ok(md)
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let slaves = resolved
        .elements
        .iter()
        .map(|e| {
            let fmu = &fmus.iter().find(|(p, _)| *p == e.fmu).unwrap().1;
            Box::new(fmu.instantiate(&e.name, false).unwrap()) as Box<dyn Slave>
        })
        .collect();
    (resolved, slaves)
}

#[derive(Default)]
struct Last {
    names: Vec<String>,
    row: Vec<f64>,
    rows: usize,
}

impl Observer for Last {
    fn start(&mut self, names: &[String]) -> std::io::Result<()> {
        self.names = names.to_vec();
        Ok(())
    }
    fn sample(&mut self, _t: f64, row: &[f64]) -> std::io::Result<()> {
        self.row = row.to_vec();
        self.rows += 1;
        Ok(())
    }
    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Last {
    fn get(&self, name: &str) -> f64 {
        let i = self
            .names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no column {name}"));
        self.row[i]
    }
}

#[test]
fn every_shipped_layout_checks_and_runs_with_closed_hinges() {
    for name in LAYOUTS {
        let (resolved, slaves) = load(name, 30.0);
        assert!(
            resolved.warnings.is_empty(),
            "{name}: {:?}",
            resolved.warnings
        );
        let tractor_speed = format!("{}.speed", resolved.elements[0].name);
        let mut exec = Execution::new(resolved, slaves, &[]);
        let mut last = Last::default();
        let summary = {
            let mut observers: Vec<&mut dyn Observer> = vec![&mut last];
            exec.run(&mut observers, &RunOptions::default())
                .unwrap_or_else(|f| panic!("{name}: {f}"))
        };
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
        // the governor brought the unit to 2.8 m/s
        let v = last.get(&tractor_speed);
        assert!((v - 2.8).abs() < 0.05, "{name}: tractor at {v} m/s");
    }
}

#[test]
fn the_elements_follow_each_other_in_layout_chain_order() {
    // tractor -> hopper -> seeder: each follower's centre is behind its leader
    let (resolved, slaves) = load("tractor-hopper-seeder", 2.0);
    let mut exec = Execution::new(resolved, slaves, &[]);
    let mut last = Last::default();
    {
        let mut observers: Vec<&mut dyn Observer> = vec![&mut last];
        exec.run(&mut observers, &RunOptions::default()).unwrap();
    }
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
    let mut exec = Execution::new(resolved, slaves, &[]);
    let mut last = Last::default();
    {
        let mut observers: Vec<&mut dyn Observer> = vec![&mut last];
        exec.run(&mut observers, &RunOptions::default()).unwrap();
    }
    let demand = last.get("seeder.seed_demand");
    assert!(demand > 0.0, "seed_demand {demand}");
    assert!(
        last.get("hopper.product_mass") < m0,
        "the hopper did not empty"
    );
}

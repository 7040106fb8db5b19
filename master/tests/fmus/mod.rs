//! The real FMUs (target/fmu/*.fmu, built by `cargo xtask package`) for the
//! tests that run them: where they are, the check that they exist, loading
//! and instantiating a layout on them, and observers that record a run.
//!
//! Used as `mod fmus;` by layouts.rs, seed000.rs, unit_physics.rs and
//! analysis.rs. The tests fail (not skip) when the FMUs are missing or were
//! packaged before their sources last changed, naming the command that
//! builds them.

// Every test file is its own crate and uses only part of this module; the
// rest would warn as dead code in each of them.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use master::execution::{Execution, RunOptions};
use master::import::FmuSet;
use master::layout::{Layout, LayoutError};
use master::observe::{Observer, Summary};
use master::resolved::Resolved;
use master::slave::Slave;

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The packaged FMU `name` (tractor, hopper, seeder, seed001), checked to
/// be built from the current sources.
pub fn fmu_path(name: &str) -> PathBuf {
    let path = root().join("target/fmu").join(format!("{name}.fmu"));
    assert_packaged(&path);
    path
}

/// Panics, naming the command that builds them, when a packaged FMU is
/// missing or older than its sources.
pub fn require_fmus() {
    for name in ["tractor", "hopper", "seeder", "seed001"] {
        fmu_path(name);
    }
}

/// Panics unless `fmu` exists and is newer than every file its
/// `<id>.inputs` (written by `cargo xtask package`) lists: an FMU built
/// from older sources would test those, not the current ones.
pub fn assert_packaged(fmu: &Path) {
    if let Err(why) = packaged_from_current_sources(fmu, &root()) {
        panic!(
            "{}: {why}\nbuild it with `cargo xtask package` (from the workspace root), then run the tests again",
            fmu.display()
        );
    }
}

/// Whether `fmu` is at least as new as each input its `.inputs` file lists
/// (paths relative to `root`); the reason if not.
pub fn packaged_from_current_sources(fmu: &Path, root: &Path) -> Result<(), String> {
    let modified = |p: &Path| std::fs::metadata(p).and_then(|m| m.modified());
    let packaged = modified(fmu).map_err(|e| format!("missing FMU ({e})"))?;
    let list = fmu.with_extension("inputs");
    let inputs = std::fs::read_to_string(&list)
        .map_err(|e| format!("no list of its sources {} ({e})", list.display()))?;
    let newer: Vec<&str> = inputs
        .lines()
        .filter(|l| !l.is_empty())
        .filter(|l| modified(&root.join(l)).map_or(true, |m| m > packaged))
        .collect();
    if newer.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "packaged before its sources changed ({} newer or missing: {})",
            newer.len(),
            newer.iter().take(5).copied().collect::<Vec<_>>().join(", ")
        ))
    }
}

/// The layout file at `rel` below the workspace root, after checking that
/// the packaged FMUs it names are current.
pub fn load_layout(rel: &str) -> Layout {
    require_fmus();
    let layout = Layout::load(&root().join(rel)).unwrap_or_else(|e| panic!("{e}"));
    for e in &layout.elements {
        if e.fmu.extension().is_some_and(|x| x == "fmu") {
            assert_packaged(&e.fmu);
        }
    }
    layout
}

/// Check `layout` against its FMUs' model descriptions and instantiate one
/// slave per element, in the order of `resolved.elements`.
pub fn instantiate(layout: &Layout) -> Result<(Resolved, Vec<Box<dyn Slave>>), LayoutError> {
    let mut fmus = FmuSet::default();
    let resolved = fmus.resolve(layout)?;
    let slaves = fmus
        .instantiate(&resolved, false)
        .unwrap_or_else(|e| panic!("{e}"));
    Ok((resolved, slaves))
}

/// Run to the stop time with one observer `O`; `label` prefixes a failure.
pub fn run_with<O: Observer + Default>(
    resolved: Resolved,
    slaves: Vec<Box<dyn Slave>>,
    label: &str,
) -> (O, Summary) {
    let mut exec = Execution::new(resolved, slaves, &[]);
    let mut obs = O::default();
    let summary = {
        let mut observers: Vec<&mut dyn Observer> = vec![&mut obs];
        exec.run(&mut observers, &RunOptions::default())
            .unwrap_or_else(|f| panic!("{label}: {f}"))
    };
    (obs, summary)
}

/// The last recorded row of a run.
#[derive(Default)]
pub struct Last {
    pub names: Vec<String>,
    pub row: Vec<f64>,
    pub rows: usize,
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
    pub fn get(&self, name: &str) -> f64 {
        self.row[column(&self.names, name)]
    }
}

/// Every recorded row of a run.
#[derive(Default)]
pub struct Record {
    pub names: Vec<String>,
    pub t: Vec<f64>,
    pub rows: Vec<Vec<f64>>,
}

impl Observer for Record {
    fn start(&mut self, names: &[String]) -> std::io::Result<()> {
        self.names = names.to_vec();
        Ok(())
    }
    fn sample(&mut self, t: f64, row: &[f64]) -> std::io::Result<()> {
        self.t.push(t);
        self.rows.push(row.to_vec());
        Ok(())
    }
    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn column(names: &[String], name: &str) -> usize {
    names
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no column {name} in {names:?}"))
}

impl Record {
    pub fn col(&self, name: &str) -> usize {
        column(&self.names, name)
    }

    /// A column over the whole run.
    pub fn series(&self, name: &str) -> Vec<f64> {
        let i = self.col(name);
        self.rows.iter().map(|r| r[i]).collect()
    }

    /// Indices of the rows with t0 <= t <= t1.
    pub fn rows_in(&self, t0: f64, t1: f64) -> Vec<usize> {
        (0..self.t.len())
            .filter(|&k| self.t[k] >= t0 - 1e-9 && self.t[k] <= t1 + 1e-9)
            .collect()
    }

    /// A column's values for t0 <= t <= t1.
    pub fn pick(&self, name: &str, t0: f64, t1: f64) -> Vec<f64> {
        let i = self.col(name);
        self.rows_in(t0, t1)
            .iter()
            .map(|&k| self.rows[k][i])
            .collect()
    }

    /// (t, value) of a column for t0 <= t <= t1.
    pub fn window(&self, name: &str, t0: f64, t1: f64) -> (Vec<f64>, Vec<f64>) {
        let i = self.col(name);
        self.rows_in(t0, t1)
            .iter()
            .map(|&k| (self.t[k], self.rows[k][i]))
            .unzip()
    }

    /// Mean of a column over t0 <= t <= t1.
    pub fn mean(&self, name: &str, t0: f64, t1: f64) -> f64 {
        let v = self.pick(name, t0, t1);
        v.iter().sum::<f64>() / v.len() as f64
    }

    /// Largest minus smallest value in the window.
    pub fn spread(&self, name: &str, t0: f64, t1: f64) -> f64 {
        let v = self.pick(name, t0, t1);
        v.iter().copied().fold(f64::MIN, f64::max) - v.iter().copied().fold(f64::MAX, f64::min)
    }

    /// A column's value at the first row with time >= t (the last row if
    /// there is none).
    pub fn at(&self, name: &str, t: f64) -> f64 {
        let i = self.col(name);
        let k = self
            .t
            .iter()
            .position(|&s| s >= t - 1e-9)
            .unwrap_or(self.t.len() - 1);
        self.rows[k][i]
    }

    /// Sum over wheels `wheels` of the window means of `elem.wheel[i].q`.
    pub fn wheels(&self, elem: &str, wheels: &[usize], q: &str, t0: f64, t1: f64) -> f64 {
        wheels
            .iter()
            .map(|i| self.mean(&format!("{elem}.wheel[{i}].{q}"), t0, t1))
            .sum()
    }
}

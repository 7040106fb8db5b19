//! The real FMUs (target/fmu/*.fmu, built by `cargo xtask package`) for the
//! tests that run them: where they are, the check that they exist, loading
//! and instantiating a layout on them, and observers that record a run.
//!
//! Used as `mod fmus;` by layouts.rs, seed000.rs, unit_physics.rs and
//! analysis.rs. The tests fail (not skip) when the FMUs are missing, naming
//! the command that builds them.

// Every test file is its own crate and uses only part of this module; the
// rest would warn as dead code in each of them.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::Arc;

use master::execution::{Execution, RunOptions};
use master::fmu::Fmu;
use master::layout::{self, Layout, LayoutError, Resolved};
use master::observe::{Observer, Summary};
use master::slave::Slave;

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The packaged FMU `name` (tractor, hopper, seeder, seed001).
pub fn fmu_path(name: &str) -> PathBuf {
    root().join("target/fmu").join(format!("{name}.fmu"))
}

/// Panics, naming the command that builds them, when a packaged FMU is
/// missing.
pub fn require_fmus() {
    let missing: Vec<String> = ["tractor", "hopper", "seeder", "seed001"]
        .iter()
        .map(|n| fmu_path(n))
        .filter(|p| !p.exists())
        .map(|p| p.display().to_string())
        .collect();
    assert!(
        missing.is_empty(),
        "missing FMU(s): {}\nbuild them with `cargo xtask package` (from the workspace root), then run the tests again",
        missing.join(", ")
    );
}

/// The layout file at `rel` below the workspace root, after checking that
/// the FMUs exist.
pub fn load_layout(rel: &str) -> Layout {
    require_fmus();
    Layout::load(&root().join(rel)).unwrap_or_else(|e| panic!("{e}"))
}

/// Check `layout` against its FMUs' model descriptions and instantiate one
/// slave per element, in the order of `resolved.elements`.
pub fn instantiate(layout: &Layout) -> Result<(Resolved, Vec<Box<dyn Slave>>), LayoutError> {
    let mut fmus: Vec<(PathBuf, Arc<Fmu>)> = Vec::new();
    let resolved = layout::resolve(layout, &mut |p: &Path| {
        let fmu = Fmu::open(p).map_err(|e| e.to_string())?;
        let md = Arc::new(fmu.model_description().clone());
        fmus.push((p.to_path_buf(), fmu));
        Ok(md)
    })?;
    let slaves = resolved
        .elements
        .iter()
        .map(|e| {
            let fmu = &fmus.iter().find(|(p, _)| *p == e.fmu).unwrap().1;
            Box::new(fmu.instantiate(&e.name, false).unwrap()) as Box<dyn Slave>
        })
        .collect();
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

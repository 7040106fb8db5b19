//! Parameter sweeps (`master sweep`): one run per case of the `--set`
//! axes, in parallel, tabulated.
//!
//! ```text
//! --set tractor.ground.f=0.10,0.12   --set '*.ground.f=0.10:0.16:0.02'
//!        |                                  |
//!   SetAxis (target, values)  ->  cases(axes, Product | Zip)  ->  Vec<Case>
//!   resolve_cases             ->  apply_sets + the layout's own checks
//!                                 (unknown variable, not settable, bad value)
//!   run_plans(plans)          ->  rayon's threads, longest case first: each
//!                                 run instantiates its own FMU instances
//!                                 from the shared, opened FMUs and runs an
//!                                 Execution to its end
//!   SweepTable                ->  DIR/sweep.csv, DIR/runs/run_NNN.csv
//! ```

use std::path::{Path, PathBuf};

use super::cases::{SetAxis, cases, format_value};
use super::runs::{CaseHost, RunPlan, resolve_cases, run_plans};
use super::{AnalysisError, Combine, create_dir, write_csv};
use crate::import::FmuSet;
use crate::layout::{Layout, glob_match};

/// Options of [`sweep`].
#[derive(Debug, Clone, Default)]
pub struct SweepOptions {
    pub axes: Vec<SetAxis>,
    pub combine: Combine,
    /// Folder for `sweep.csv` and `runs/run_NNNN.csv`; `None`: write nothing.
    pub out: Option<PathBuf>,
    /// Write a CSV per run (under `out/runs/`).
    pub per_run_csv: bool,
    /// Patterns (`*.x`, `tractor.yaw`) of the recorded columns whose final
    /// values go into the table; empty: [`DEFAULT_FINALS`].
    pub finals: Vec<String>,
    /// Threads (`None`: one per core).
    pub jobs: Option<usize>,
    /// Stop time override, s.
    pub stop: Option<f64>,
    /// Progress bar on a terminal.
    pub progress: bool,
    /// Where the runs run (this process, or each in a child process).
    pub host: CaseHost,
}

/// Final values reported by default.
pub const DEFAULT_FINALS: [&str; 4] = ["*.x", "*.y", "*.yaw", "*.speed"];

/// One row of the summary table.
#[derive(Debug, Clone)]
pub struct SweepRow {
    pub run: usize,
    /// The set values, one per axis.
    pub sets: Vec<String>,
    /// `ok`, or why the run stopped early.
    pub status: String,
    /// Time reached, s.
    pub end: f64,
    /// Wall time, s.
    pub wall: f64,
    /// One per [`SweepTable::final_names`] (NaN if the column is missing).
    pub finals: Vec<f64>,
    /// Largest gap of each hinge, m.
    pub max_gaps: Vec<f64>,
    pub csv: Option<PathBuf>,
}

/// The summary table of a sweep: one row per run.
#[derive(Debug, Clone)]
pub struct SweepTable {
    pub set_names: Vec<String>,
    pub final_names: Vec<String>,
    pub hinge_names: Vec<String>,
    pub rows: Vec<SweepRow>,
    /// Where the table was written.
    pub path: Option<PathBuf>,
}

impl SweepTable {
    /// The header of the CSV.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["run".to_string()];
        h.extend(self.set_names.iter().cloned());
        h.extend(["status", "end_s", "wall_s"].map(String::from));
        h.extend(self.final_names.iter().map(|n| format!("final.{n}")));
        h.extend(self.hinge_names.iter().map(|n| format!("max_gap.{n}")));
        h
    }

    /// A row as CSV fields.
    pub fn fields(&self, row: &SweepRow) -> Vec<String> {
        let mut f = vec![row.run.to_string()];
        f.extend(row.sets.iter().cloned());
        f.push(row.status.clone());
        f.push(format_value(row.end));
        f.push(format!("{:.3}", row.wall));
        f.extend(row.finals.iter().map(|&v| format_value(v)));
        f.extend(row.max_gaps.iter().map(|&v| format_value(v)));
        f
    }

    pub fn write_csv(&self, path: &Path) -> Result<(), AnalysisError> {
        let records =
            std::iter::once(self.header()).chain(self.rows.iter().map(|r| self.fields(r)));
        write_csv(path, records)
    }
}

/// Run `layout` once per case of `opts.axes` and tabulate the results.
pub fn sweep(
    layout: &Layout,
    opts: &SweepOptions,
    fmus: &mut FmuSet,
) -> Result<SweepTable, AnalysisError> {
    let cases = cases(&opts.axes, opts.combine)?;
    let stop = opts.stop;
    let resolved = resolve_cases(fmus, layout, &cases, &|l: &mut Layout, _| {
        if let Some(s) = stop {
            l.run.stop = s;
        }
    })?;
    let runs_dir = opts.out.as_ref().map(|d| d.join("runs"));
    if let Some(d) = &opts.out {
        create_dir(d)?;
    }
    if opts.per_run_csv
        && let Some(d) = &runs_dir
    {
        create_dir(d)?;
    }
    let width = cases.len().to_string().len().max(3);
    let plans: Vec<RunPlan> = resolved
        .into_iter()
        .zip(&cases)
        .map(|(r, c)| RunPlan {
            resolved: r,
            csv: runs_dir
                .as_ref()
                .filter(|_| opts.per_run_csv)
                .map(|d| d.join(format!("run_{:0width$}.csv", c.index))),
            keep: Vec::new(),
        })
        .collect();
    let patterns: Vec<String> = if opts.finals.is_empty() {
        DEFAULT_FINALS.iter().map(|s| s.to_string()).collect()
    } else {
        opts.finals.clone()
    };
    let final_names: Vec<String> = plans
        .first()
        .map(|p| {
            p.resolved
                .columns
                .iter()
                .map(|c| c.name().to_string())
                .filter(|n| patterns.iter().any(|pat| glob_match(pat, n)))
                .collect()
        })
        .unwrap_or_default();
    if final_names.is_empty() {
        return Err(AnalysisError::NoFinals(patterns.join(",")));
    }
    let hinge_names: Vec<String> = plans
        .first()
        .map(|p| {
            p.resolved
                .hinges
                .iter()
                .map(|h| h.spec.name.clone())
                .collect()
        })
        .unwrap_or_default();
    let outcomes = run_plans(&plans, fmus, opts.jobs, opts.progress, &opts.host)?;
    let rows = outcomes
        .iter()
        .zip(&cases)
        .zip(&plans)
        .map(|((o, c), p)| SweepRow {
            run: c.index,
            sets: c.sets.iter().map(|(_, v)| v.clone()).collect(),
            status: o.error.clone().unwrap_or_else(|| "ok".into()),
            end: o.summary.as_ref().map_or(f64::NAN, |s| s.end),
            wall: o.wall,
            finals: final_names
                .iter()
                .map(|n| o.final_value(n).unwrap_or(f64::NAN))
                .collect(),
            max_gaps: hinge_names
                .iter()
                .map(|n| {
                    o.summary
                        .as_ref()
                        .and_then(|s| s.hinges.iter().find(|h| &h.name == n))
                        .map_or(f64::NAN, |h| h.max_gap)
                })
                .collect(),
            csv: p.csv.clone(),
        })
        .collect();
    let mut table = SweepTable {
        set_names: opts.axes.iter().map(SetAxis::name).collect(),
        final_names,
        hinge_names,
        rows,
        path: None,
    };
    if let Some(d) = &opts.out {
        let path = d.join("sweep.csv");
        table.write_csv(&path)?;
        table.path = Some(path);
    }
    Ok(table)
}

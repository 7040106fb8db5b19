//! Parameter sweeps: many independent runs of one layout, in parallel.
//!
//! ```text
//! --set tractor.ground.f=0.10,0.12   --set '*.ground.f=0.10:0.16:0.02'
//!        |                                  |
//!   SetAxis (target, values)  ->  cases(axes, Product | Zip)  ->  Vec<Case>
//!   apply_sets(layout, case)  ->  layout::resolve  (the layout's own checks:
//!                                  unknown variable, not settable, bad value)
//!   run_plans(plans)          ->  rayon par_iter: each run instantiates its
//!                                  own FMU instances from the shared, opened
//!                                  FMUs and runs an Execution to its end
//! ```
//!
//! Every case is resolved before anything runs, so a wrong `--set` fails at
//! once. Runs are independent (their own instances, no shared state), so a
//! parallel sweep gives the same numbers as a serial one, bit for bit
//! (tests/analysis.rs checks it).

use std::collections::HashMap;
use std::fmt;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use rayon::prelude::*;

use crate::execution::{Execution, RunOptions};
use crate::fmu::Fmu;
use crate::layout::check::glob_match;
use crate::layout::{Layout, LayoutError, ParamSpec, Resolved, VarRef};
use crate::observe::{CsvObserver, Observer, Summary};
use crate::slave::Slave;

/// What went wrong before or around the runs (a run that fails is a row of
/// the table, not an error).
#[derive(Debug)]
pub enum AnalysisError {
    /// The command line asks for something impossible.
    Usage(String),
    /// A case's layout does not pass the checks; `sets` names the overrides.
    Layout { sets: String, error: LayoutError },
    /// Writing results.
    Io(String),
}

impl fmt::Display for AnalysisError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AnalysisError::Usage(m) | AnalysisError::Io(m) => f.write_str(m),
            AnalysisError::Layout { sets, error } if sets.is_empty() => write!(f, "{error}"),
            AnalysisError::Layout { sets, error } => write!(f, "with {sets}:\n{error}"),
        }
    }
}

impl std::error::Error for AnalysisError {}

/// One `--set TARGET=VALUES` axis. `TARGET` is `element.variable`, or
/// `*.variable` for every element of the layout. `VALUES` is a comma list
/// (`0.10,0.12`) or an inclusive range `start:stop:step` (`0.10:0.16:0.02`);
/// values stay text until the layout's checks parse them as the variable's
/// type.
#[derive(Debug, Clone, PartialEq)]
pub struct SetAxis {
    pub target: VarRef,
    pub values: Vec<String>,
}

impl SetAxis {
    pub fn parse(text: &str) -> Result<SetAxis, String> {
        let (name, values) = text
            .split_once('=')
            .ok_or_else(|| format!("--set {text}: expected ELEMENT.PARAM=V1,V2,..."))?;
        let target = VarRef::parse(name.trim())
            .ok_or_else(|| format!("--set {text}: '{name}' is not ELEMENT.PARAM"))?;
        let values = parse_values(values.trim()).map_err(|e| format!("--set {text}: {e}"))?;
        Ok(SetAxis { target, values })
    }

    pub fn name(&self) -> String {
        self.target.to_string()
    }
}

/// `a,b,c` or `start:stop:step` (inclusive; the count is rounded, so
/// `0.1:0.16:0.02` gives 4 values).
pub fn parse_values(text: &str) -> Result<Vec<String>, String> {
    if text.is_empty() {
        return Err("no values".into());
    }
    let parts: Vec<&str> = text.split(':').collect();
    if parts.len() == 3 {
        let n: Vec<f64> = parts
            .iter()
            .map(|p| p.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| format!("'{text}' is not START:STOP:STEP"))?;
        return Ok(range(n[0], n[1], n[2])?
            .into_iter()
            .map(format_value)
            .collect());
    }
    let values: Vec<String> = text.split(',').map(|v| v.trim().to_string()).collect();
    if values.iter().any(String::is_empty) {
        return Err(format!("empty value in '{text}'"));
    }
    Ok(values)
}

/// Inclusive range `start, start + step, ... stop`.
pub fn range(start: f64, stop: f64, step: f64) -> Result<Vec<f64>, String> {
    if step.is_nan() || step <= 0.0 || !start.is_finite() || !stop.is_finite() || stop < start {
        return Err(format!(
            "range {start}:{stop}:{step}: needs start <= stop and a positive step"
        ));
    }
    let n = ((stop - start) / step + 1e-9).floor() as usize + 1;
    if n > 100_000 {
        return Err(format!(
            "range {start}:{stop}:{step}: {n} values is too many"
        ));
    }
    // start + i step, rounded to 12 significant digits so 0.1 + 2*0.01
    // reads as 0.12
    Ok((0..n)
        .map(|i| {
            let v = start + i as f64 * step;
            format!("{v:.12e}").parse::<f64>().unwrap_or(v)
        })
        .collect())
}

/// Shortest text that reads back as `v`.
pub fn format_value(v: f64) -> String {
    let mut b = ryu::Buffer::new();
    let s = b.format(v);
    s.strip_suffix(".0").unwrap_or(s).to_string()
}

/// How the axes combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Combine {
    /// Every combination (the Cartesian product), the first axis slowest.
    #[default]
    Product,
    /// Axes of equal length vary together: case i takes value i of each.
    Zip,
}

/// One run's overrides.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    pub index: usize,
    /// (target, value) per axis, in axis order.
    pub sets: Vec<(VarRef, String)>,
}

impl Case {
    /// `a.b=1 c.d=2`, for messages.
    pub fn label(&self) -> String {
        self.sets
            .iter()
            .map(|(t, v)| format!("{t}={v}"))
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// The cases of a sweep. No axes: one case without overrides.
pub fn cases(axes: &[SetAxis], combine: Combine) -> Result<Vec<Case>, String> {
    if axes.is_empty() {
        return Ok(vec![Case {
            index: 0,
            sets: Vec::new(),
        }]);
    }
    let mut out = Vec::new();
    match combine {
        Combine::Zip => {
            let n = axes[0].values.len();
            if let Some(a) = axes.iter().find(|a| a.values.len() != n) {
                return Err(format!(
                    "--zip needs axes of equal length: {} has {} values, {} has {n}",
                    a.name(),
                    a.values.len(),
                    axes[0].name()
                ));
            }
            for i in 0..n {
                out.push(Case {
                    index: i,
                    sets: axes
                        .iter()
                        .map(|a| (a.target.clone(), a.values[i].clone()))
                        .collect(),
                });
            }
        }
        Combine::Product => {
            let total: usize = axes.iter().map(|a| a.values.len()).product();
            for i in 0..total {
                // mixed-radix digits, the last axis fastest
                let mut rest = i;
                let mut sets = vec![(axes[0].target.clone(), String::new()); axes.len()];
                for (k, a) in axes.iter().enumerate().rev() {
                    let n = a.values.len();
                    sets[k] = (a.target.clone(), a.values[rest % n].clone());
                    rest /= n;
                }
                out.push(Case { index: i, sets });
            }
        }
    }
    Ok(out)
}

/// Put a case's overrides into the layout as parameters (replacing a value
/// the layout sets, else adding one); `*` as the element means every
/// element. The layout's checks then treat them as any parameter.
pub fn apply_sets(layout: &mut Layout, sets: &[(VarRef, String)]) -> Result<(), String> {
    for (target, value) in sets {
        let indices: Vec<usize> = if target.element == "*" {
            (0..layout.elements.len()).collect()
        } else {
            match layout.element_index(&target.element) {
                Some(i) => vec![i],
                None => {
                    let known: Vec<&str> =
                        layout.elements.iter().map(|e| e.name.as_str()).collect();
                    return Err(format!(
                        "--set {target}: unknown element '{}' (the layout has: {})",
                        target.element,
                        known.join(", ")
                    ));
                }
            }
        };
        for i in indices {
            let e = &mut layout.elements[i];
            match e.params.iter_mut().find(|p| p.name == target.variable) {
                Some(p) => p.value = value.clone(),
                None => e.params.push(ParamSpec {
                    name: target.variable.clone(),
                    value: value.clone(),
                    line: e.line,
                }),
            }
        }
    }
    Ok(())
}

/// The FMUs a sweep opened, by path: each is unpacked and loaded once and
/// shared by all runs (every run makes its own instances).
#[derive(Default)]
pub struct FmuSet {
    fmus: HashMap<PathBuf, Arc<Fmu>>,
}

impl FmuSet {
    /// Check `layout` against its FMUs (opening those not open yet).
    pub fn resolve(&mut self, layout: &Layout) -> Result<Resolved, LayoutError> {
        let fmus = &mut self.fmus;
        crate::layout::resolve(layout, &mut |p: &Path| {
            if let Some(f) = fmus.get(p) {
                return Ok(Arc::new(f.model_description().clone()));
            }
            let fmu = Fmu::open(p).map_err(|e| e.to_string())?;
            let md = Arc::new(fmu.model_description().clone());
            fmus.insert(p.to_path_buf(), fmu);
            Ok(md)
        })
    }

    /// Resolve `layout` with each case's overrides; the first failing case
    /// stops it.
    pub fn resolve_cases(
        &mut self,
        layout: &Layout,
        cases: &[Case],
        adjust: &dyn Fn(&mut Layout, &Case),
    ) -> Result<Vec<Resolved>, AnalysisError> {
        let mut out = Vec::with_capacity(cases.len());
        for c in cases {
            let mut l = layout.clone();
            apply_sets(&mut l, &c.sets).map_err(AnalysisError::Usage)?;
            adjust(&mut l, c);
            let r = self.resolve(&l).map_err(|error| AnalysisError::Layout {
                sets: c
                    .sets
                    .iter()
                    .map(|(t, v)| format!("--set {t}={v}"))
                    .collect::<Vec<_>>()
                    .join(" "),
                error,
            })?;
            out.push(r);
        }
        Ok(out)
    }

    /// Fresh instances of every element of `resolved`.
    pub fn instantiate(&self, resolved: &Resolved) -> Result<Vec<Box<dyn Slave>>, String> {
        resolved
            .elements
            .iter()
            .map(|e| {
                let fmu = self
                    .fmus
                    .get(&e.fmu)
                    .ok_or_else(|| format!("{}: not opened", e.fmu.display()))?;
                let s = fmu
                    .instantiate(&e.name, false)
                    .map_err(|x| format!("element '{}': {x}", e.name))?;
                Ok(Box::new(s) as Box<dyn Slave>)
            })
            .collect()
    }
}

/// One run to do.
pub struct RunPlan {
    pub resolved: Resolved,
    /// Write the recorded columns here.
    pub csv: Option<PathBuf>,
    /// Columns to keep in memory, every recorded sample (see
    /// [`RunOutcome::series`]).
    pub keep: Vec<String>,
}

/// What one run gave.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// `None` if the run failed before it started.
    pub summary: Option<Summary>,
    /// Why the run did not reach its stop time.
    pub error: Option<String>,
    /// Wall time of the whole run (instantiation to the end), s.
    pub wall: f64,
    /// Names of the sampled columns.
    pub names: Vec<String>,
    /// The last recorded row (same order as `names`).
    pub last: Vec<f64>,
    /// Times of the recorded rows.
    pub times: Vec<f64>,
    /// The kept columns, one series per [`RunPlan::keep`] name.
    pub series: Vec<Vec<f64>>,
}

impl RunOutcome {
    /// The last recorded value of a column.
    pub fn final_value(&self, name: &str) -> Option<f64> {
        let i = self.names.iter().position(|n| n == name)?;
        self.last.get(i).copied()
    }
}

/// Keeps some columns in memory, and the last row of all.
struct Capture {
    keep: Vec<String>,
    index: Vec<usize>,
    names: Vec<String>,
    times: Vec<f64>,
    series: Vec<Vec<f64>>,
    last: Vec<f64>,
}

impl Observer for Capture {
    fn start(&mut self, names: &[String]) -> std::io::Result<()> {
        self.names = names.to_vec();
        self.index.clear();
        for k in &self.keep {
            let i = names
                .iter()
                .position(|n| n == k)
                .ok_or_else(|| std::io::Error::other(format!("column '{k}' is not recorded")))?;
            self.index.push(i);
        }
        self.series = vec![Vec::new(); self.keep.len()];
        Ok(())
    }

    fn expect_rows(&mut self, rows: u64) {
        let rows = usize::try_from(rows).unwrap_or(0).min(1 << 22);
        self.times.reserve(rows);
        for s in &mut self.series {
            s.reserve(rows);
        }
    }

    fn sample(&mut self, t: f64, row: &[f64]) -> std::io::Result<()> {
        self.times.push(t);
        for (s, &i) in self.series.iter_mut().zip(&self.index) {
            s.push(row[i]);
        }
        self.last.clear();
        self.last.extend_from_slice(&row[..self.names.len()]);
        Ok(())
    }

    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn run_one(plan: &RunPlan, fmus: &FmuSet) -> RunOutcome {
    let started = Instant::now();
    let mut capture = Capture {
        keep: plan.keep.clone(),
        index: Vec::new(),
        names: Vec::new(),
        times: Vec::new(),
        series: Vec::new(),
        last: Vec::new(),
    };
    let failed = |error: String, started: Instant| RunOutcome {
        summary: None,
        error: Some(error),
        wall: started.elapsed().as_secs_f64(),
        names: Vec::new(),
        last: Vec::new(),
        times: Vec::new(),
        series: Vec::new(),
    };
    let slaves = match fmus.instantiate(&plan.resolved) {
        Ok(s) => s,
        Err(e) => return failed(e, started),
    };
    let n_recorded = plan.resolved.columns.len();
    let mut csv = match &plan.csv {
        Some(path) => match CsvObserver::create(path, Some(n_recorded)) {
            Ok(c) => Some(c),
            Err(e) => return failed(format!("{}: {e}", path.display()), started),
        },
        None => None,
    };
    let mut exec = Execution::new(plan.resolved.clone(), slaves, &[]);
    let mut observers: Vec<&mut dyn Observer> = vec![&mut capture];
    if let Some(c) = csv.as_mut() {
        observers.push(c);
    }
    let result = exec.run(&mut observers, &RunOptions::default());
    drop(observers);
    let (summary, error) = match result {
        Ok(s) => (s, None),
        Err(f) => (*f.summary, Some(f.error.to_string())),
    };
    RunOutcome {
        summary: Some(summary),
        error,
        wall: started.elapsed().as_secs_f64(),
        names: capture.names,
        last: capture.last,
        times: capture.times,
        series: capture.series,
    }
}

/// Run every plan, in parallel on `jobs` threads (`None`: rayon's global
/// pool, one thread per core; `Some(1)`: one after the other). Outcomes come
/// back in plan order.
pub fn run_plans(
    plans: &[RunPlan],
    fmus: &FmuSet,
    jobs: Option<usize>,
    progress: bool,
) -> Result<Vec<RunOutcome>, AnalysisError> {
    let bar = if progress && std::io::stderr().is_terminal() && plans.len() > 1 {
        let b = indicatif::ProgressBar::new(plans.len() as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} runs, {elapsed} elapsed, ~{eta} left",
        ) {
            b.set_style(style);
        }
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let work = || -> Vec<RunOutcome> {
        plans
            .par_iter()
            .map(|p| {
                let o = run_one(p, fmus);
                bar.inc(1);
                o
            })
            .collect()
    };
    let out = match jobs {
        None => work(),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
            .map_err(|e| AnalysisError::Usage(format!("thread pool: {e}")))?
            .install(work),
    };
    bar.finish_and_clear();
    Ok(out)
}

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
        let io = |e: csv::Error| AnalysisError::Io(format!("{}: {e}", path.display()));
        let mut w = csv::Writer::from_path(path).map_err(io)?;
        w.write_record(self.header()).map_err(io)?;
        for r in &self.rows {
            w.write_record(self.fields(r)).map_err(io)?;
        }
        w.flush()
            .map_err(|e| AnalysisError::Io(format!("{}: {e}", path.display())))
    }
}

/// Create `dir` (and parents).
pub fn create_dir(dir: &Path) -> Result<(), AnalysisError> {
    std::fs::create_dir_all(dir).map_err(|e| AnalysisError::Io(format!("{}: {e}", dir.display())))
}

/// Run `layout` once per case of `opts.axes` and tabulate the results.
pub fn sweep(
    layout: &Layout,
    opts: &SweepOptions,
    fmus: &mut FmuSet,
) -> Result<SweepTable, AnalysisError> {
    let cases = cases(&opts.axes, opts.combine).map_err(AnalysisError::Usage)?;
    let stop = opts.stop;
    let resolved = fmus.resolve_cases(layout, &cases, &|l: &mut Layout, _| {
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
        return Err(AnalysisError::Usage(format!(
            "--final {}: matches none of the recorded columns",
            patterns.join(",")
        )));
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
    let outcomes = run_plans(&plans, fmus, opts.jobs, opts.progress)?;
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

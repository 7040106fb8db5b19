//! Running the cases of an analysis: each case's layout resolved before
//! anything runs (so a wrong `--set` fails at once), then every run an
//! independent execution with its own FMU instances, in parallel on
//! rayon's pool, the longest cases first. Runs share no state, so a
//! parallel analysis gives the same numbers as a serial one, bit for bit
//! (tests/analysis.rs checks it).

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use super::AnalysisError;
use super::cases::{Case, apply_sets};
use crate::execution::{Execution, RunOptions};
use crate::import::FmuSet;
use crate::layout::Layout;
use crate::observe::{CsvObserver, Observer, Summary};
use crate::resolved::Resolved;

/// Resolve `layout` with each case's overrides (and `adjust`); the first
/// failing case stops it.
pub fn resolve_cases(
    fmus: &mut FmuSet,
    layout: &Layout,
    cases: &[Case],
    adjust: &dyn Fn(&mut Layout, &Case),
) -> Result<Vec<Resolved>, AnalysisError> {
    let mut out = Vec::with_capacity(cases.len());
    for c in cases {
        let mut l = layout.clone();
        apply_sets(&mut l, &c.sets)?;
        adjust(&mut l, c);
        let r = fmus.resolve(&l).map_err(|error| AnalysisError::Layout {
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
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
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
#[derive(Default)]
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

/// Run one plan here; `interrupt` stops it at the next macro step;
/// `fault_notes`: the fault reports of this process name its CSV.
pub(super) fn run_one(
    plan: &RunPlan,
    fmus: &FmuSet,
    interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    fault_notes: bool,
) -> RunOutcome {
    let started = Instant::now();
    let failed = |error: String| RunOutcome {
        error: Some(error),
        wall: started.elapsed().as_secs_f64(),
        ..RunOutcome::default()
    };
    let slaves = match fmus.instantiate(&plan.resolved, false) {
        Ok(s) => s,
        Err(e) => return failed(e.to_string()),
    };
    let n_recorded = plan.resolved.columns.len();
    let mut csv = match &plan.csv {
        Some(path) => match CsvObserver::create(path, Some(n_recorded)) {
            Ok(mut c) => {
                if fault_notes {
                    c.note_in_fault_reports();
                }
                Some(c)
            }
            Err(e) => return failed(e.to_string()),
        },
        None => None,
    };
    let mut capture = Capture {
        keep: plan.keep.clone(),
        ..Capture::default()
    };
    let mut exec = Execution::new(plan.resolved.clone(), slaves, &[]);
    let mut observers: Vec<&mut dyn Observer> = vec![&mut capture];
    if let Some(c) = csv.as_mut() {
        observers.push(c);
    }
    let options = RunOptions {
        interrupt,
        ..RunOptions::default()
    };
    let result = exec.run(&mut observers, &options);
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

/// Where the cases of an analysis run.
#[derive(Debug, Clone, Default)]
pub struct CaseHost {
    /// Each case in a child process of this program (the master binary:
    /// `PROGRAM __case`), so a case that crashes, exits or hangs is a row
    /// with its message while the others finish; `None`: in this process.
    pub program: Option<PathBuf>,
    /// Stop the cases at their next macro step (and start no more) when
    /// this is requested (a signal); the table of what finished is kept.
    pub stop: Option<crate::supervise::Stop>,
}

/// Run every plan, in parallel on `jobs` threads (`None`: rayon's global
/// pool, one thread per core; `Some(1)`: one after the other), here or in
/// child processes (`host`). The plans with the most macro steps start
/// first, each thread taking the next plan when it is free, so no thread
/// is left with a long case at the end while the others idle. Outcomes
/// come back in plan order. A case with `parallel="true"` steps on the
/// CPUs the running cases leave (CPUs / cases running, at least 1: with
/// the cores full, every step is serial and no case starts a worker
/// thread).
pub fn run_plans(
    plans: &[RunPlan],
    fmus: &FmuSet,
    jobs: Option<usize>,
    progress: bool,
    host: &CaseHost,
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
    // the cases fill the cores: parallel steps inside a case get what is
    // left (with as many cases running as cores, none: no case starts a
    // worker thread)
    let running = jobs
        .unwrap_or_else(rayon::current_num_threads)
        .clamp(1, plans.len().max(1));
    let step_threads = (crate::coupling::worker::threads_available() / running).max(1);
    let children = super::child::Children::default();
    let stop_flag = host.stop.as_ref().map(|s| s.flag());
    let run = |k: usize| -> RunOutcome {
        let p = &plans[k];
        let o = if host.stop.as_ref().is_some_and(|s| s.requested()) {
            RunOutcome {
                error: Some("not run: the analysis was interrupted".into()),
                ..RunOutcome::default()
            }
        } else if let Some(program) = &host.program {
            children.run(k, p, fmus, program, step_threads)
        } else {
            run_one(p, fmus, stop_flag.clone(), false)
        };
        bar.inc(1);
        o
    };
    // longest first, each worker taking the next case when it is free
    // (cases of a frequency response differ in length by 10x: in plan
    // order the longest could start last and keep one core busy alone)
    let order = longest_first(plans);
    let next = AtomicUsize::new(0);
    let done: Vec<OnceLock<RunOutcome>> = plans.iter().map(|_| OnceLock::new()).collect();
    let worker = || {
        while let Some(&k) = order.get(next.fetch_add(1, Ordering::Relaxed)) {
            let _ = done[k].set(run(k));
        }
    };
    let work = || {
        let n = rayon::current_num_threads().min(plans.len()).max(1);
        rayon::scope(|s| {
            for _ in 0..n {
                s.spawn(|_| worker());
            }
        });
    };
    let limit = crate::coupling::worker::set_thread_limit(Some(step_threads));
    let out = std::thread::scope(|scope| {
        if let Some(stop) = &host.stop {
            scope.spawn(|| children.stop_when(stop));
        }
        let out = match jobs {
            None => {
                work();
                Ok(())
            }
            Some(n) => rayon::ThreadPoolBuilder::new()
                .num_threads(n.max(1))
                .build()
                .map(|pool| pool.install(work)),
        };
        children.finished();
        out
    });
    crate::coupling::worker::set_thread_limit(limit);
    out?;
    bar.finish_and_clear();
    Ok(done
        .into_iter()
        .map(|o| {
            o.into_inner().unwrap_or_else(|| RunOutcome {
                error: Some("not run".into()),
                ..RunOutcome::default()
            })
        })
        .collect())
}

/// The plans' indices, the most macro steps first (the order in which
/// they are started; ties keep plan order).
fn longest_first(plans: &[RunPlan]) -> Vec<usize> {
    let work: Vec<f64> = plans
        .iter()
        .map(|p| {
            let r = &p.resolved.layout.run;
            let n = ((r.stop - r.start) / r.step).round();
            let n = if n.is_finite() { n.max(0.0) } else { 0.0 };
            n * p.resolved.elements.len().max(1) as f64
        })
        .collect();
    order_by_work(&work)
}

/// Indices of `work`, the largest first; ties keep their order.
fn order_by_work(work: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..work.len()).collect();
    order.sort_by(|&a, &b| work[b].total_cmp(&work[a]));
    order
}

#[cfg(test)]
mod tests {
    use super::order_by_work;

    /// A frequency response's cases (simulated seconds, low frequencies
    /// first) start longest first; equal ones in plan order.
    #[test]
    fn cases_start_longest_first() {
        let work = [37.7, 18.85, 5.1, 12.6, 18.85, 5.1, 9.4];
        assert_eq!(order_by_work(&work), vec![0, 1, 4, 3, 6, 2, 5]);
        assert!(order_by_work(&[]).is_empty());
    }
}

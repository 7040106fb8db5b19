//! The run settings, after any command-line override (`--stop NaN` is
//! caught here as a NaN in the file is when it is read), and an estimate
//! of what the run will cost: macro steps, wall time, CSV size. A run
//! beyond [`MAX_STEPS`] or [`MAX_CSV_BYTES`] is refused unless forced
//! (`--force`): `stop="1e9"` at `step="1e-6"` is a typing error far more
//! often than a plan.

use super::Checker;
use crate::layout::{At, Every, RunSpec, whole};
use crate::resolved::Estimate;

/// More macro steps than this are refused unless forced.
pub const MAX_STEPS: f64 = 1e8;
/// A bigger results CSV than this is refused unless forced, bytes.
pub const MAX_CSV_BYTES: f64 = 20e9;
/// Wall time of one element's step at a 1 ms macro step (set, doStep,
/// get; the shipped FMUs measure 1.4-2 us, `master bench`), s. The
/// estimate scales it with the macro step (an FMU integrates internally
/// at 1 ms).
const ELEMENT_STEP_S: f64 = 2e-6;
/// Bytes of one recorded value in the CSV (shortest round-trip text and
/// a comma).
const BYTES_PER_VALUE: f64 = 19.0;

/// The estimate for a run of `n_elements` recording `n_columns`.
pub fn estimate(run: &RunSpec, n_elements: usize, n_columns: usize) -> Option<Estimate> {
    if !run.problems().is_empty() {
        return None;
    }
    let steps = run.n_steps() as f64;
    let internal = (run.step / 1e-3).max(1.0);
    let rows = steps / run.record.every.decimation(run.step) as f64 + 1.0;
    Some(Estimate {
        steps,
        wall: steps * n_elements as f64 * ELEMENT_STEP_S * internal,
        rows,
        csv_bytes: rows * (n_columns + 1) as f64 * BYTES_PER_VALUE,
    })
}

/// The run settings, and a refusal of runs beyond the limits.
pub(super) fn check(ck: &mut Checker<'_>, n_elements: usize, n_columns: usize) -> Option<Estimate> {
    let run = &ck.layout.run;
    let at = At {
        line: run.line,
        ..At::default()
    };
    for problem in run.problems() {
        ck.diags.error(at, problem);
    }
    if run.problems().is_empty() {
        step_grid(ck, at);
    }
    let e = estimate(&ck.layout.run, n_elements, n_columns)?;
    if !ck.layout.run.force && (e.steps > MAX_STEPS || e.csv_bytes > MAX_CSV_BYTES) {
        ck.diags.error(
            at,
            format!(
                "the run would take {:.3e} macro steps (about {}) and write a CSV of about {}; \
                 the limits are {MAX_STEPS:.0e} steps and {:.0} GB: check stop and step, or \
                 pass --force",
                e.steps,
                human_time(e.wall),
                human_bytes(e.csv_bytes),
                MAX_CSV_BYTES / 1e9
            ),
        );
    }
    Some(e)
}

/// A stop time that is no whole number of macro steps after the start
/// needs a shorter last step: refused unless every element's FMU declares
/// canHandleVariableCommunicationStepSize. A record interval that is no
/// whole number of steps is refused when the file gives it, rounded with
/// a warning when it is the default.
fn step_grid(ck: &mut Checker<'_>, at: At<'_>) {
    let run = &ck.layout.run;
    if let (n, Some(last)) = run.step_plan() {
        let span = run.stop - run.start;
        let fixed: Vec<String> = ck
            .layout
            .elements
            .iter()
            .zip(&ck.models)
            .filter(|(_, md)| {
                md.as_ref().is_some_and(|md| {
                    !md.co_simulation
                        .as_ref()
                        .is_some_and(|cs| cs.can_handle_variable_communication_step_size)
                })
            })
            .map(|(e, _)| format!("'{}' ({})", e.name, e.fmu.display()))
            .collect();
        let (below, above) = (
            run.start + n as f64 * run.step,
            run.start + (n + 1) as f64 * run.step,
        );
        if fixed.is_empty() {
            ck.diags.warn(
                at,
                format!(
                    "stop - start = {span} s is not a whole number of macro steps of {} s: \
                     the run ends with a shorter step of {} s to reach stop = {} s",
                    run.step,
                    crate::execution::tidy_time(last),
                    run.stop
                ),
            );
        } else {
            ck.diags.error(
                at,
                format!(
                    "stop - start = {span} s is not a whole number of macro steps of {} s, \
                     and a shorter last step of {} s is not possible: element{} {} \
                     do{} not declare canHandleVariableCommunicationStepSize; \
                     choose stop = {} or {} s, or a step that divides {span} s",
                    run.step,
                    crate::execution::tidy_time(last),
                    if fixed.len() == 1 { "" } else { "s" },
                    fixed.join(", "),
                    if fixed.len() == 1 { "es" } else { "" },
                    crate::execution::tidy_time(below),
                    crate::execution::tidy_time(above),
                ),
            );
        }
    }
    if let Every::Interval(dt) = run.record.every
        && whole(dt / run.step).is_none()
    {
        let n = run.record.every.decimation(run.step);
        let used = crate::execution::tidy_time(n as f64 * run.step);
        let at = At {
            line: run.record.line.or(at.line),
            ..At::default()
        };
        if run.record.given {
            ck.diags.error(
                at,
                format!(
                    "record interval {dt} s is not a whole number of macro steps of {} s \
                     (rows are taken at communication points only): give interval=\"{used}\" \
                     or every=\"{n}\"",
                    run.step
                ),
            );
        } else if run.step < dt {
            ck.diags.warn(
                at,
                format!(
                    "the default record interval {dt} s is not a whole number of macro steps \
                     of {} s: recording every {n} steps ({used} s)",
                    run.step
                ),
            );
        }
    }
}

/// `3.2 s`, `12 min`, `5.1 h`, `3.0e3 days`.
pub fn human_time(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.1} s")
    } else if s < 7200.0 {
        format!("{:.0} min", s / 60.0)
    } else if s < 172_800.0 {
        format!("{:.1} h", s / 3600.0)
    } else {
        format!("{:.1e} days", s / 86_400.0)
    }
}

/// `12 kB`, `3.4 MB`, `2.0e3 GB`.
pub fn human_bytes(b: f64) -> String {
    if b < 1e6 {
        format!("{:.0} kB", b / 1e3)
    } else if b < 1e9 {
        format!("{:.1} MB", b / 1e6)
    } else {
        format!("{:.1} GB", b / 1e9)
    }
}

//! `master bench`: the default layout (or another), serial and parallel
//! Jacobi, wall time, real-time factor and the master's overhead.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use clap::Args;

use master::execution::{Execution, RunOptions};
use master::observe::{CsvObserver, Observer, Summary};

use crate::{Failure, instantiate, load};

#[derive(Args)]
pub struct BenchArgs {
    /// The layout [default: layouts/tractor-hopper-seeder.xml].
    layout: Option<PathBuf>,
    /// Simulated time, s.
    #[arg(long, default_value_t = 100.0)]
    stop: f64,
    /// Macro step, s.
    #[arg(long, default_value_t = 1e-3)]
    step: f64,
    /// Runs; the fastest is reported.
    #[arg(long, default_value_t = 3)]
    repeat: u32,
    /// Record nothing (measures the coupling alone).
    #[arg(long)]
    no_record: bool,
    /// Only the parallel Jacobi steps.
    #[arg(long, conflicts_with = "serial")]
    parallel: bool,
    /// Only the serial Jacobi steps.
    #[arg(long, conflicts_with = "isolated")]
    serial: bool,
    /// Only the serial Jacobi steps with every FMU hosted in a child
    /// process (`run --isolate`), and the cost of that against serial.
    #[arg(long, conflicts_with = "parallel")]
    isolated: bool,
    #[command(flatten)]
    chains: super::bench_chains::ChainsArgs,
}

/// How the elements are stepped.
#[derive(Clone, Copy, PartialEq)]
enum Mode {
    Serial,
    Parallel,
    Isolated,
}

pub fn cmd_bench(a: BenchArgs) -> Result<(), Failure> {
    if a.chains.chains {
        return super::bench_chains::cmd_chains(&a.chains, a.repeat);
    }
    let layout = a.layout.clone().unwrap_or_else(default_layout);
    let modes = match (a.parallel, a.serial, a.isolated) {
        (true, _, _) => vec![Mode::Parallel],
        (_, true, _) => vec![Mode::Serial],
        (_, _, true) => vec![Mode::Serial, Mode::Isolated],
        _ => vec![Mode::Serial, Mode::Parallel, Mode::Isolated],
    };
    let mut serial = None;
    for mode in modes {
        let s = bench(&layout, &a, mode)?;
        match mode {
            Mode::Serial => serial = Some(s),
            Mode::Isolated => {
                if let Some(base) = &serial {
                    isolation_cost(base, &s)?;
                }
            }
            Mode::Parallel => {}
        }
    }
    Ok(())
}

/// What hosting every FMU in a child process costs, against the serial run
/// measured just before.
fn isolation_cost(serial: &Summary, isolated: &Summary) -> Result<(), Failure> {
    let per_step = |s: &Summary| s.wall.as_secs_f64() * 1e6 / s.steps.max(1) as f64;
    let extra = per_step(isolated) - per_step(serial);
    let n = isolated.per_element.len().max(1) as f64;
    outln!(
        "isolation cost    {extra:.2} us per macro step = {:.2} us per element and step \
         ({:.1}x the serial wall time; replies are awaited once per element and step)",
        extra / n,
        per_step(isolated) / per_step(serial)
    )?;
    outln!()
}

fn default_layout() -> PathBuf {
    let rel = PathBuf::from("layouts/tractor-hopper-seeder.xml");
    if rel.exists() {
        return rel;
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
}

fn bench(path: &Path, a: &BenchArgs, mode: Mode) -> Result<Summary, Failure> {
    let (stop, step, repeat, no_record) = (a.stop, a.step, a.repeat, a.no_record);
    let parallel = mode == Mode::Parallel;
    let mut best: Option<Summary> = None;
    let tmp = tempfile::tempdir().map_err(|e| Failure::new(e.to_string()))?;
    for _ in 0..repeat.max(1) {
        let (mut resolved, mut fmus) = load(path, |l| {
            l.run.start = 0.0;
            l.run.stop = stop;
            l.run.step = step;
            if parallel {
                l.run.parallel = true;
            }
        })?;
        if no_record {
            resolved.columns.clear();
        }
        fmus.isolate_all = mode == Mode::Isolated;
        let slaves = instantiate(&resolved, &fmus, false)?;
        let mut csv = CsvObserver::create(&tmp.path().join("bench.csv"), None)
            .map_err(|e| Failure::new(e.to_string()))?;
        let mut exec = Execution::new(resolved, slaves, &[]);
        let mut observers: Vec<&mut dyn Observer> = if no_record {
            Vec::new()
        } else {
            vec![&mut csv]
        };
        let options = RunOptions {
            interrupt: None,
            progress: std::io::stderr().is_terminal(),
        };
        let summary = exec
            .run(&mut observers, &options)
            .map_err(|f| Failure::new(f.to_string()))?;
        if best.as_ref().is_none_or(|b| summary.wall < b.wall) {
            best = Some(summary);
        }
    }
    let Some(s) = best else {
        return Err(Failure::new("no run".into()));
    };
    let us = |d: std::time::Duration| d.as_secs_f64() * 1e6 / s.steps.max(1) as f64;
    outln!(
        "bench: {} ({}{}), {} s simulated at a {} s macro step = {} steps, best of {}",
        path.display(),
        s.algorithm,
        match mode {
            Mode::Parallel => format!(", parallel: {}", s.parallel_use()),
            Mode::Serial => ", serial".into(),
            Mode::Isolated => ", serial, every FMU in a child process".into(),
        },
        s.simulated(),
        s.step,
        s.steps,
        repeat.max(1)
    )?;
    outln!("wall time         {:.4} s", s.wall.as_secs_f64())?;
    outln!(
        "real-time factor  {:.1}x (target >= 200x: {})",
        s.real_time_factor(),
        if s.real_time_factor() >= 200.0 {
            "met"
        } else {
            "NOT met"
        }
    )?;
    outln!(
        "{}{:.4} s = {:.3} us per step ({})",
        if parallel {
            "in the FMUs      "
        } else {
            "inside doStep     "
        },
        s.step_phase.as_secs_f64(),
        us(s.step_phase),
        s.per_element
            .iter()
            .map(|(n, d)| format!("{n} {:.3} us", us(*d)))
            .collect::<Vec<_>>()
            .join(", ")
    )?;
    outln!(
        "master overhead   {:.4} s = {:.3} us per step = {:.1}% of total (target < 10%: {})",
        s.overhead().as_secs_f64(),
        us(s.overhead()),
        100.0 * s.overhead_fraction(),
        if s.overhead_fraction() < 0.10 {
            "met"
        } else {
            "NOT met"
        }
    )?;
    outln!("recorded          {} rows", s.rows)?;
    for h in &s.hinges {
        outln!("max hinge gap     {}: {:.3} mm", h.name, h.max_gap * 1e3)?;
    }
    if parallel {
        outln!(
            "(parallel: the FMU time is the wall time of set inputs + doStep + get outputs on both threads)"
        )?;
    }
    if mode == Mode::Isolated {
        outln!(
            "(isolated: doStep is sent without waiting; its time is counted in the getter that waits for the reply)"
        )?;
    }
    outln!()?;
    Ok(s)
}

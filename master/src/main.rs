//! `master`: run, check and benchmark co-simulation layouts; describe FMUs.

#![forbid(unsafe_code)]

#[macro_use]
mod cli;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};

use cli::analysis::{FreqArgs, SweepArgs, cmd_freqresp, cmd_sweep};
use cli::animate::{AnimateArgs, cmd_animate, print_page};
use cli::bench::{BenchArgs, cmd_bench};
use master::analysis::AnalysisError;
use master::animate::{AnimateObserver, RecordPlan, Scene};
use master::coupling::worker::{step_threads, threads_available};
use master::execution::{Execution, RunOptions};
use master::fmu;
use master::import::FmuSet;
use master::layout::{Algorithm, Layout, LayoutError};
use master::observe::decimate::Decimate;
use master::observe::plot::{PlotObserver, plot_columns};
use master::observe::{CsvObserver, CsvWriter, Observer, PlotFormat, writer};
use master::resolved::Resolved;
use master::slave::Slave;
use master::supervise::{Stop, output};

/// Generic FMI 2.0 co-simulation master for combined sowing units.
///
/// A layout file (XML) names the elements (FMUs) and their parameters, the
/// hinges between their ports, signal connections, input signals and run
/// settings; the master checks it, places the elements so every hinge
/// closes, couples them through the hinge forces and writes the results.
#[derive(Parser)]
#[command(name = "master", version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a layout and write its results.
    ///
    /// Checks the layout against its FMUs, instantiates and places the
    /// elements, and runs the fixed-step algorithm from the layout's <run>
    /// settings (overridable here). Results go to a CSV file (`time`, then
    /// `element.variable` columns) written as the run goes, every row whole
    /// in the file before the next step, so a failed, crashed or
    /// interrupted (Ctrl-C, SIGTERM, SIGHUP: exit 130, 143, 129) run leaves
    /// a valid CSV of what was computed. A crash, exit() or hang inside an
    /// FMU call is named (element, call, simulated time) and exits 1. A
    /// summary (simulated and wall time, real-time factor, doStep time vs
    /// master overhead, largest hinge gaps) goes to stderr.
    ///
    /// FMI 2.0: start values go to parameters, inputs and variables with
    /// initial="exact"/"approx"; in initialization mode values pass
    /// through chains of connections until they settle (an algebraic loop
    /// is an error naming its connections); an FMU that ends the
    /// simulation (fmi2DoStep: fmi2Discard, fmi2Terminated true) ends the
    /// run at the time it reached, with that row, every element
    /// terminated, exit 0.
    Run(RunArgs),
    /// Check a layout without running it.
    ///
    /// Reads the layout and the modelDescription.xml of each FMU, and
    /// reports every problem with its file and line: malformed XML, unknown
    /// tags or attributes, unknown elements or variables, output-to-output
    /// or input-to-input connections, type or unit mismatches, inputs driven
    /// twice, hinges on elements without the port variables, loops of
    /// hinges, missing FMU files, parameters and signal values outside the
    /// declared min/max, macro steps beyond the stability limit of the
    /// explicit hinge coupling (from the effective masses at the ports),
    /// and runs beyond the estimate's limits (1e8 steps, a 20 GB CSV)
    /// unless --force; a stop time that is no whole number of macro steps
    /// when an FMU does not declare canHandleVariableCommunicationStepSize
    /// (else: a warning, the last step is shorter); a record interval that
    /// is no whole number of steps; signal values not of the input's type
    /// (true into a Real, 0.5 into a Boolean); FMUs whose modelDescription
    /// has two variables of one name. Prints each hinge's limit and the
    /// estimate of steps, wall time and CSV size.
    Check {
        /// The layout (connection) file.
        layout: PathBuf,
        /// Accept a run beyond the limits of the estimate (steps, CSV
        /// size).
        #[arg(long)]
        force: bool,
    },
    /// Describe an FMU: its variables and co-simulation capabilities.
    Info {
        /// A .fmu archive or an unpacked FMU folder.
        fmu: PathBuf,
    },
    /// Benchmark a layout: by default the shipped tractor-hopper-seeder
    /// layout, 100 s of simulated time at a 1 ms macro step.
    ///
    /// Prints the wall time, the real-time factor, each element's doStep,
    /// the time in the FMUs' get/set calls and the master's own overhead
    /// (wall time outside the FMUs' calls) per step and as a share of the
    /// total, for serial Jacobi steps, parallel ones (`--parallel`: the
    /// threads used and the share of the steps that used them) and isolated
    /// ones; for serial steps also what the get/set calls and the
    /// coupling's arithmetic cost at best (back to back on the initialized
    /// layout, no doStep between); what a recorded row costs (per row and
    /// per value); then the
    /// throughput of `master sweep` and `master freqresp` on 1 and 2
    /// threads (`--analyses`: only that). `--chains`: serial against
    /// parallel steps on chains of 2-16 tractor-cost elements, CPUs free,
    /// pinned to one CPU and beside a competing process.
    /// Targets: at least 300x real time, master overhead at most 5 %, a row
    /// at most 5 us. The layout's recorded columns are written to a
    /// temporary CSV, as a real run would.
    Bench(BenchArgs),
    /// Run a layout for every combination of parameter values, in parallel.
    ///
    /// Each --set ELEMENT.PARAM=VALUES is an axis; VALUES is a comma list
    /// (`0.10,0.12`) or an inclusive range START:STOP:STEP (`0.10:0.16:0.02`);
    /// ELEMENT `*` sets the parameter on every element. The runs are the
    /// Cartesian product of the axes (--zip: axes of equal length vary
    /// together), each an independent execution with its own FMU instances,
    /// run on all cores. Overrides go through the layout's checks (an unknown
    /// or unsettable variable is an error naming it, before anything runs).
    /// Writes DIR/sweep.csv (one row per run: the set values, status, final
    /// values of the --final columns, each hinge's largest gap, wall time)
    /// and DIR/runs/run_NNN.csv (the recorded columns of each run).
    Sweep(SweepArgs),
    /// Frequency response (AFR, PFR) of an output to a harmonic input.
    ///
    /// For each angular frequency w (rad/s = s^-1, the unit of seed 001; a
    /// list with the suffix Hz is converted, w = 2 pi f) the input is driven
    /// with OFFSET + A sin(w t) (OFFSET: the value of the constant signal
    /// the layout had on the input, else 0), the run lasts
    /// max(--settle, --settle-periods * 2 pi/w) + --periods * 2 pi/w, and
    /// over the last --periods whole periods input and output are each fitted
    /// by least squares with sine + cosine + offset + linear drift (the drift
    /// takes up the trend of a heading, which integrates the yaw rate). AFR =
    /// output amplitude / input amplitude, PFR = output phase - input phase
    /// (degrees, unwrapped along frequency). One run per frequency (and per
    /// --set case: one curve each), in parallel. Writes DIR/freqresp.csv
    /// (w, f, AFR, PFR, fit details), DIR/afr_unity.csv (the frequency where
    /// AFR = 1, per curve) and DIR/bode.svg (AFR and PFR against w).
    Freqresp(FreqArgs),
    /// Make the 3D playback page of a run from its CSV and its layout.
    ///
    /// One self-contained HTML file (three.js inlined, no network): each
    /// element a box of its body.length/.width/.height at its centre of
    /// mass, its wheels as tires at the hubs (spinning, deflected,
    /// steered), the hitches as links, the hinge forces as arrows; play,
    /// time slider, playback speed, orbit/zoom and follow camera. The CSV
    /// must hold the pose columns the page needs (a run with --animate
    /// records them); a missing one is an error naming it. Frames are the
    /// CSV's rows at 25 per simulated second (all of them when it has
    /// fewer).
    Animate(AnimateArgs),
    /// Run one case of a sweep or frequency response (started by the
    /// master itself; the case on stdin, its outcome on stdout).
    #[command(name = "__case", hide = true)]
    Case,
    /// Host one FMU instance for an isolated element (started by the
    /// master itself; requests on stdin, replies on stdout).
    #[command(name = "__host", hide = true)]
    Host {
        fmu: PathBuf,
        instance: String,
        #[arg(long)]
        log: bool,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum Format {
    Svg,
    Png,
}

impl From<Format> for PlotFormat {
    fn from(f: Format) -> PlotFormat {
        match f {
            Format::Svg => PlotFormat::Svg,
            Format::Png => PlotFormat::Png,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum Alg {
    Jacobi,
    GaussSeidel,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(a) => cmd_run(a),
        Command::Check { layout, force } => cmd_check(&layout, force),
        Command::Info { fmu } => match fmu::info_text(&fmu) {
            Ok(text) => outln!("{}", text.trim_end_matches('\n')),
            Err(e) => Err(Failure::new(e.to_string())),
        },
        Command::Bench(a) => cmd_bench(a),
        Command::Sweep(a) => cmd_sweep(a),
        Command::Freqresp(a) => cmd_freqresp(a),
        Command::Animate(a) => cmd_animate(a),
        Command::Case => return ExitCode::from(master::analysis::serve_case() as u8),
        Command::Host { fmu, instance, log } => {
            return ExitCode::from(master::supervise::host::serve(&fmu, &instance, log) as u8);
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            if !f.message.is_empty() {
                eprintln!("error: {}", f.message);
            }
            ExitCode::from(f.code)
        }
    }
}

pub(crate) struct Failure {
    message: String,
    code: u8,
}

impl Failure {
    fn new(message: String) -> Self {
        Failure { message, code: 1 }
    }

    /// Standard output is a closed pipe: stop without a message, with the
    /// status a process ended by SIGPIPE has (128 + 13).
    fn broken_pipe() -> Self {
        Failure {
            message: String::new(),
            code: 141,
        }
    }
}

impl From<LayoutError> for Failure {
    fn from(e: LayoutError) -> Self {
        let n = e.0.len();
        Failure {
            message: format!(
                "the layout has {n} problem{}:\n{e}",
                if n == 1 { "" } else { "s" }
            ),
            code: 2,
        }
    }
}

/// The layout, checked (after `adjust`), and the FMUs it opened.
fn load(path: &Path, adjust: impl FnOnce(&mut Layout)) -> Result<(Resolved, FmuSet), Failure> {
    let mut fmus = FmuSet::default();
    load_with(&mut fmus, path, adjust).map(|r| (r, fmus))
}

/// [`load`] into a given set.
fn load_with(
    fmus: &mut FmuSet,
    path: &Path,
    adjust: impl FnOnce(&mut Layout),
) -> Result<Resolved, Failure> {
    Ok(fmus.load(path, adjust)?)
}

/// One fresh slave per element.
fn instantiate(
    resolved: &Resolved,
    fmus: &FmuSet,
    log: bool,
) -> Result<Vec<Box<dyn Slave>>, Failure> {
    fmus.instantiate(resolved, log)
        .map_err(|e| Failure::new(e.to_string()))
}

fn print_warnings(resolved: &Resolved) {
    for w in &resolved.warnings {
        eprintln!("warning: {w}");
    }
}

#[derive(Args)]
struct RunArgs {
    /// The layout (connection) file.
    layout: PathBuf,
    /// Results CSV [default: results/<layout name>.csv].
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Write plots (trajectories, speeds, wheel speeds, tyre deflections,
    /// hinge forces) into this folder.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Image format of the plots.
    #[arg(long, value_enum, default_value = "svg")]
    plot_format: Format,
    /// Stop time, s (overrides the layout's). One that is no whole
    /// number of macro steps after the start is reached by a shorter last
    /// step when every FMU declares canHandleVariableCommunicationStepSize,
    /// and refused by the checks otherwise.
    #[arg(long)]
    stop: Option<f64>,
    /// Macro (communication) step, s (overrides the layout's; checked
    /// against the hinges' stability limit).
    #[arg(long)]
    step: Option<f64>,
    /// Coupling algorithm (overrides the layout's).
    #[arg(long, value_enum)]
    algorithm: Option<Alg>,
    /// Step the elements of a Jacobi step in parallel: on up to as many
    /// threads as the process may use CPUs (its affinity: `taskset -c 1`
    /// gives one, so every step serial), each a range of the elements
    /// balanced by their measured cost, whenever the run measures that
    /// faster than one thread (it probes both as it goes and switches).
    /// Results are the same bits either way.
    #[arg(long)]
    parallel: bool,
    /// No progress bar, no summary.
    #[arg(long, short)]
    quiet: bool,
    /// Turn the FMUs' logging on (fmi2Instantiate loggingOn) and write
    /// each message to stderr as it comes ("log ELEMENT: [status]
    /// [category] text"; at most 16 MiB per run, then a note of how many
    /// were left out).
    #[arg(long)]
    log: bool,
    /// Also write the run's 3D playback page, one self-contained HTML file
    /// (poses at 25 frames per simulated second, whatever the CSV's
    /// interval). The CSV also records the page's columns, so `master
    /// animate` can make the page again from it.
    #[arg(long, value_name = "PAGE.html")]
    animate: Option<PathBuf>,
    /// The longest one FMU call may take, s: a call still running then is
    /// reported as hung (element, call, simulated time) and the run ends
    /// with its results kept. 0: no limit.
    #[arg(long, value_name = "SECONDS", default_value_t = 60.0)]
    call_timeout: f64,
    /// Host every FMU in a child process of its own, so that the master
    /// survives any fault of an FMU (a crash, exit(), a hang) and reports
    /// it with the results so far (plots included). Costs about 7 us per
    /// element and step (`master bench --isolated`); one element:
    /// isolate="true" in the layout.
    #[arg(long)]
    isolate: bool,
    /// Run even beyond the limits of the estimate (1e8 macro steps, a
    /// 20 GB CSV).
    #[arg(long)]
    force: bool,
}

/// `--call-timeout` as a limit (`None` for 0).
fn call_limit(seconds: f64) -> Result<Option<std::time::Duration>, Failure> {
    if seconds == 0.0 {
        return Ok(None);
    }
    std::time::Duration::try_from_secs_f64(seconds)
        .map(Some)
        .map_err(|_| Failure {
            message: format!("--call-timeout {seconds}: expected a number of seconds >= 0"),
            code: 2,
        })
}

fn cmd_run(a: RunArgs) -> Result<(), Failure> {
    let mut fmus = FmuSet::default();
    fmus.call_limit = call_limit(a.call_timeout)?;
    fmus.isolate_all = a.isolate;
    let mut resolved = load_with(&mut fmus, &a.layout, |l| {
        if let Some(s) = a.stop {
            l.run.stop = s;
        }
        if let Some(h) = a.step {
            l.run.step = h;
        }
        match a.algorithm {
            Some(Alg::Jacobi) => l.run.algorithm = Algorithm::Jacobi,
            Some(Alg::GaussSeidel) => l.run.algorithm = Algorithm::GaussSeidel,
            None => {}
        }
        if a.parallel {
            l.run.parallel = true;
        }
        l.run.force = a.force;
    })?;
    print_warnings(&resolved);
    let out = a.out.unwrap_or_else(|| {
        let stem = a
            .layout
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "results".into());
        PathBuf::from("results").join(format!("{stem}.csv"))
    });
    // results never go onto an input, and every folder is usable before
    // anything runs
    let mut outputs = vec![("--out", out.as_path())];
    if let Some(page) = &a.animate {
        outputs.push(("--animate", page.as_path()));
    }
    output::check_outputs(&outputs, &output::inputs(&resolved))?;
    output::prepare_parent(&out)?;
    if let Some(dir) = &a.plot {
        output::prepare_dir(dir)?;
    }
    if let Some(page) = &a.animate {
        output::prepare_parent(page)?;
    }
    fmu::guard::install();
    let stop = Stop::install().map_err(|e| Failure::new(format!("signal handlers: {e}")))?;
    let slaves = instantiate(&resolved, &fmus, a.log)?;
    let extra = if a.plot.is_some() {
        plot_columns(&resolved)
    } else {
        Vec::new()
    };
    // the page samples poses at its frame rate; CSV and plots keep theirs
    let mut csv_keep = 1;
    let mut page = match &a.animate {
        Some(path) => {
            let scene = Scene::new(&resolved).map_err(Failure::from)?;
            for w in &scene.warnings {
                eprintln!("warning: {w}");
            }
            scene.record_in(&mut resolved);
            let plan = RecordPlan::apply(&mut resolved);
            csv_keep = plan.csv_keep;
            let interval = plan.frame_steps as f64 * resolved.layout.run.step;
            Some(AnimateObserver::new(scene, path, interval))
        }
        None => None,
    };
    let n_recorded = resolved.columns.len();
    let mut plotter = a.plot.as_ref().map(|dir| {
        let plots = PlotObserver::new(dir, a.plot_format.into(), &resolved);
        Decimate::new(plots, csv_keep)
    });
    let mut csv =
        CsvObserver::create(&out, Some(n_recorded)).map_err(|e| Failure::new(e.to_string()))?;
    csv.note_in_fault_reports();
    let stepping = if resolved.layout.run.parallel {
        step_threads(resolved.layout.elements.len())
    } else {
        1
    };
    let on_thread = writer::thread_wanted(threads_available(), stepping);
    let mut csv = Decimate::new(CsvWriter::new(csv, on_thread), csv_keep);
    let mut exec = Execution::new(resolved, slaves, &extra);

    let options = RunOptions {
        interrupt: Some(stop.flag()),
        progress: !a.quiet,
    };
    let mut observers: Vec<&mut dyn Observer> = vec![&mut csv];
    if let Some(p) = plotter.as_mut() {
        observers.push(p);
    }
    if let Some(p) = page.as_mut() {
        observers.push(p);
    }
    let result = exec.run(&mut observers, &options);
    drop(observers);
    let (summary, failure) = match result {
        Ok(s) => (s, None),
        Err(f) => (*f.summary, Some(f.error)),
    };
    if !a.quiet {
        eprint!("{summary}");
        let rows = csv.inner().rows();
        let how = match csv.inner().thread_busy() {
            Some(busy) => format!(
                ", written by a thread of their own in {:.2} ms",
                busy.as_secs_f64() * 1e3
            ),
            None => String::new(),
        };
        eprintln!("results     {} ({rows} rows{how})", out.display());
        if let Some(p) = &plotter {
            for f in &p.inner().written {
                eprintln!("plot        {}", f.display());
            }
        }
        if let Some(stats) = page.as_ref().and_then(|p| p.written.as_ref()) {
            print_page(stats);
        }
    } else if let Some(s) = &summary.stopped_by {
        // the run ended before its stop time: said even when quiet
        eprintln!(
            "stopped at t = {} s by element '{}' (it ended the simulation)",
            s.time, s.element
        );
    }
    if let Some(note) = fmu::stream_note() {
        eprintln!("note: {note}");
    }
    match failure {
        None => Ok(()),
        Some(e) => {
            let place = match csv.inner().written_until() {
                Some(t) => format!("the results up to t = {t} s are in {}", out.display()),
                None => format!(
                    "{} holds the header only (no row was computed)",
                    out.display()
                ),
            };
            Err(if e.interrupted() {
                Failure {
                    message: format!("{e} by {}\n{place}", stop.signal_name()),
                    code: stop.exit_code(),
                }
            } else {
                Failure::new(format!("{e}\n{place}"))
            })
        }
    }
}

fn cmd_check(path: &Path, force: bool) -> Result<(), Failure> {
    let (resolved, _fmus) = load(path, |l| l.run.force = force)?;
    print_warnings(&resolved);
    let l = &resolved.layout;
    outln!(
        "{}: ok: {} elements, {} hinges, {} connections, {} signals, {} recorded columns",
        path.display(),
        l.elements.len(),
        l.hinges.len(),
        l.connections.len(),
        l.signals.len(),
        resolved.columns.len()
    )?;
    outln!(
        "run: t = {} .. {} s, macro step {} s, {}{}",
        l.run.start,
        l.run.stop,
        l.run.step,
        l.run.algorithm.as_str(),
        if l.run.parallel { " (parallel)" } else { "" }
    )?;
    for a in &resolved.stability {
        let mu = a
            .reduced_mass
            .map(|m| format!("reduced mass {m:.0} kg"))
            .unwrap_or_else(|| "masses unknown".into());
        let rot = a
            .h_max_rot
            .map(|r| format!(", rotational limit {r:.3e} s"))
            .unwrap_or_default();
        outln!(
            "hinge {}: stability limit of the explicit coupling h < {:.3e} s ({mu}){rot}; margin {:.1}x",
            a.hinge,
            a.h_max,
            a.h_max.min(a.h_max_rot.unwrap_or(f64::INFINITY)) / a.step
        )?;
    }
    if let Some(e) = &resolved.estimate {
        use master::check::run::{human_bytes, human_time};
        outln!(
            "estimate: {:.0} macro steps, about {} of wall time, {:.0} rows ({} of CSV)",
            e.steps,
            human_time(e.wall),
            e.rows,
            human_bytes(e.csv_bytes)
        )?;
    }
    Ok(())
}

impl From<output::OutputError> for Failure {
    fn from(e: output::OutputError) -> Self {
        Failure {
            message: e.to_string(),
            code: 2,
        }
    }
}

impl From<AnalysisError> for Failure {
    fn from(e: AnalysisError) -> Self {
        Failure {
            message: e.to_string(),
            code: if e.is_usage() { 2 } else { 1 },
        }
    }
}

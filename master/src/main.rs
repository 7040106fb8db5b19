//! `master`: run, check and benchmark co-simulation layouts; describe FMUs.

use std::collections::HashMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::{Args, Parser, Subcommand, ValueEnum};

use master::analysis::sweep::AnalysisError;
use master::analysis::{self, Combine, FmuSet, FreqOptions, SetAxis, SweepOptions};
use master::animate::{self, AnimateError, AnimateObserver, PageStats, RecordPlan, Scene};
use master::execution::{Execution, RunOptions};
use master::fmu::{self, Fmu};
use master::layout::{self, Algorithm, Layout, LayoutError, Resolved, VarRef};
use master::observe::decimate::Decimate;
use master::observe::plot::{PlotFormat, PlotObserver, plot_columns};
use master::observe::{CsvObserver, Observer};
use master::slave::Slave;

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
    /// `element.variable` columns) written as the run goes, so a failed or
    /// interrupted (Ctrl-C) run leaves a valid CSV of what was computed. A
    /// summary (simulated and wall time, real-time factor, doStep time vs
    /// master overhead, largest hinge gaps) goes to stderr.
    Run(RunArgs),
    /// Check a layout without running it.
    ///
    /// Reads the layout and the modelDescription.xml of each FMU, and
    /// reports every problem with its file and line: malformed XML, unknown
    /// tags or attributes, unknown elements or variables, output-to-output
    /// or input-to-input connections, type or unit mismatches, inputs driven
    /// twice, hinges on elements without the port variables, missing FMU
    /// files, and macro steps beyond the stability limit of the explicit
    /// hinge coupling.
    Check {
        /// The layout (connection) file.
        layout: PathBuf,
    },
    /// Describe an FMU: its variables and co-simulation capabilities.
    Info {
        /// A .fmu archive or an unpacked FMU folder.
        fmu: PathBuf,
    },
    /// Benchmark a layout: by default the shipped tractor-hopper-seeder
    /// layout, 100 s of simulated time at a 1 ms macro step.
    ///
    /// Prints the wall time, the real-time factor and the master's overhead
    /// (wall time outside the FMUs' calls) per step and as a share of the
    /// total, for serial Jacobi steps and for parallel ones (two threads,
    /// each setting, stepping and reading its share of the elements).
    /// Targets: at least 200x real time, overhead under 10%. The layout's
    /// recorded columns are written to a temporary CSV, as a real run would.
    Bench {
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
        #[arg(long)]
        serial: bool,
    },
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
}

#[derive(Args)]
struct AnimateArgs {
    /// The run's results CSV.
    csv: PathBuf,
    /// The layout the run was made from.
    layout: PathBuf,
    /// The page [default: the CSV's path with .html].
    #[arg(long, short)]
    out: Option<PathBuf>,
}

#[derive(Clone, Copy, ValueEnum)]
enum Format {
    Svg,
    Png,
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
        Command::Check { layout } => cmd_check(&layout),
        Command::Info { fmu } => match fmu::info_text(&fmu) {
            Ok(text) => {
                print!("{text}");
                Ok(())
            }
            Err(e) => Err(Failure::new(e.to_string())),
        },
        Command::Bench {
            layout,
            stop,
            step,
            repeat,
            no_record,
            parallel,
            serial,
        } => {
            let layout = layout.unwrap_or_else(default_layout);
            let modes = match (parallel, serial) {
                (true, _) => vec![true],
                (_, true) => vec![false],
                _ => vec![false, true],
            };
            modes
                .into_iter()
                .try_for_each(|p| cmd_bench(&layout, stop, step, repeat, no_record, p))
        }
        Command::Sweep(a) => cmd_sweep(a),
        Command::Freqresp(a) => cmd_freqresp(a),
        Command::Animate(a) => cmd_animate(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

struct Failure {
    message: String,
    code: u8,
}

impl Failure {
    fn new(message: String) -> Self {
        Failure { message, code: 1 }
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

/// The layout, checked, and the opened FMUs by path.
fn load(
    path: &Path,
    adjust: impl FnOnce(&mut Layout),
) -> Result<(Resolved, HashMap<PathBuf, Arc<Fmu>>), Failure> {
    let mut layout = Layout::load(path)?;
    adjust(&mut layout);
    let mut fmus: HashMap<PathBuf, Arc<Fmu>> = HashMap::new();
    let resolved = layout::resolve(&layout, &mut |p: &Path| {
        let fmu = Fmu::open(p).map_err(|e| e.to_string())?;
        let md = Arc::new(fmu.model_description().clone());
        fmus.insert(p.to_path_buf(), fmu);
        Ok(md)
    })?;
    Ok((resolved, fmus))
}

fn instantiate(
    resolved: &Resolved,
    fmus: &HashMap<PathBuf, Arc<Fmu>>,
    log: bool,
) -> Result<Vec<Box<dyn Slave>>, Failure> {
    resolved
        .elements
        .iter()
        .map(|e| {
            let fmu = fmus
                .get(&e.fmu)
                .ok_or_else(|| Failure::new(format!("{}: not opened", e.fmu.display())))?;
            let s = fmu
                .instantiate(&e.name, log)
                .map_err(|x| Failure::new(format!("element '{}': {x}", e.name)))?;
            Ok(Box::new(s) as Box<dyn Slave>)
        })
        .collect()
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
    /// Also write the run's 3D playback page, one self-contained HTML file
    /// (poses at 25 frames per simulated second, whatever the CSV's
    /// interval). The CSV also records the page's columns, so `master
    /// animate` can make the page again from it.
    #[arg(long, value_name = "PAGE.html")]
    animate: Option<PathBuf>,
    /// Stop time, s (overrides the layout's).
    #[arg(long)]
    stop: Option<f64>,
    /// Macro (communication) step, s (overrides the layout's; checked
    /// against the hinges' stability limit).
    #[arg(long)]
    step: Option<f64>,
    /// Coupling algorithm (overrides the layout's).
    #[arg(long, value_enum)]
    algorithm: Option<Alg>,
    /// Step the elements of a Jacobi step in parallel.
    #[arg(long)]
    parallel: bool,
    /// No progress bar, no summary.
    #[arg(long, short)]
    quiet: bool,
    /// Pass logging on to the FMUs (their log goes to stderr).
    #[arg(long)]
    log: bool,
}

fn cmd_run(a: RunArgs) -> Result<(), Failure> {
    let (mut resolved, fmus) = load(&a.layout, |l| {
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
    })?;
    if resolved.layout.run.stop <= resolved.layout.run.start || resolved.layout.run.step <= 0.0 {
        return Err(Failure::new(
            "--stop must be after the start time and --step positive".into(),
        ));
    }
    print_warnings(&resolved);
    let out = a.out.unwrap_or_else(|| {
        let stem = a
            .layout
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "results".into());
        PathBuf::from("results").join(format!("{stem}.csv"))
    });
    if let Some(dir) = out.parent()
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir)
            .map_err(|e| Failure::new(format!("{}: {e}", dir.display())))?;
    }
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
        let format = match a.plot_format {
            Format::Svg => PlotFormat::Svg,
            Format::Png => PlotFormat::Png,
        };
        Decimate::new(PlotObserver::new(dir, format, &resolved), csv_keep)
    });
    let mut csv = Decimate::new(
        CsvObserver::create(&out, Some(n_recorded)).map_err(|e| Failure::new(e.to_string()))?,
        csv_keep,
    );
    let mut exec = Execution::new(resolved, slaves, &extra);

    let interrupt = Arc::new(AtomicBool::new(false));
    {
        let flag = Arc::clone(&interrupt);
        // a second Ctrl-C while stopping kills as usual
        let _ = ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::Relaxed) {
                std::process::exit(130);
            }
        });
    }
    let options = RunOptions {
        interrupt: Some(interrupt),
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
        eprintln!(
            "results     {} ({} rows)",
            out.display(),
            csv.inner().rows()
        );
        if let Some(p) = &plotter {
            for f in &p.inner().written {
                eprintln!("plot        {}", f.display());
            }
        }
        if let Some(stats) = page.as_ref().and_then(|p| p.written.as_ref()) {
            print_page(stats);
        }
    }
    match failure {
        None => Ok(()),
        Some(e) => Err(Failure {
            message: format!(
                "{e}\nthe results up to t = {} s are in {}",
                summary.end,
                out.display()
            ),
            code: if e.interrupted { 130 } else { 1 },
        }),
    }
}

fn cmd_check(path: &Path) -> Result<(), Failure> {
    let (resolved, _fmus) = load(path, |_| {})?;
    print_warnings(&resolved);
    let l = &resolved.layout;
    println!(
        "{}: ok: {} elements, {} hinges, {} connections, {} signals, {} recorded columns",
        path.display(),
        l.elements.len(),
        l.hinges.len(),
        l.connections.len(),
        l.signals.len(),
        resolved.columns.len()
    );
    println!(
        "run: t = {} .. {} s, macro step {} s, {}{}",
        l.run.start,
        l.run.stop,
        l.run.step,
        l.run.algorithm.as_str(),
        if l.run.parallel { " (parallel)" } else { "" }
    );
    for a in &resolved.stability {
        let mu = a
            .reduced_mass
            .map(|m| format!("reduced mass {m:.0} kg"))
            .unwrap_or_else(|| "masses unknown".into());
        let rot = a
            .h_max_rot
            .map(|r| format!(", rotational limit {r:.3e} s"))
            .unwrap_or_default();
        println!(
            "hinge {}: stability limit of the explicit coupling h < {:.3e} s ({mu}){rot}; margin {:.1}x",
            a.hinge,
            a.h_max,
            a.h_max.min(a.h_max_rot.unwrap_or(f64::INFINITY)) / a.step
        );
    }
    Ok(())
}

fn default_layout() -> PathBuf {
    let rel = PathBuf::from("layouts/tractor-hopper-seeder.xml");
    if rel.exists() {
        return rel;
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
}

fn cmd_bench(
    path: &Path,
    stop: f64,
    step: f64,
    repeat: u32,
    no_record: bool,
    parallel: bool,
) -> Result<(), Failure> {
    let mut best: Option<master::observe::Summary> = None;
    let tmp = tempfile::tempdir().map_err(|e| Failure::new(e.to_string()))?;
    for _ in 0..repeat.max(1) {
        let (mut resolved, fmus) = load(path, |l| {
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
    let Some(s) = best else { return Ok(()) };
    let us = |d: std::time::Duration| d.as_secs_f64() * 1e6 / s.steps.max(1) as f64;
    println!(
        "bench: {} ({}{}), {} s simulated at a {} s macro step = {} steps, best of {}",
        path.display(),
        s.algorithm,
        if parallel {
            ", parallel: 2 threads"
        } else {
            ", serial"
        },
        s.simulated(),
        s.step,
        s.steps,
        repeat.max(1)
    );
    println!("wall time         {:.4} s", s.wall.as_secs_f64());
    println!(
        "real-time factor  {:.1}x (target >= 200x: {})",
        s.real_time_factor(),
        if s.real_time_factor() >= 200.0 {
            "met"
        } else {
            "NOT met"
        }
    );
    println!(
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
    );
    println!(
        "master overhead   {:.4} s = {:.3} us per step = {:.1}% of total (target < 10%: {})",
        s.overhead().as_secs_f64(),
        us(s.overhead()),
        100.0 * s.overhead_fraction(),
        if s.overhead_fraction() < 0.10 {
            "met"
        } else {
            "NOT met"
        }
    );
    println!("recorded          {} rows", s.rows);
    for h in &s.hinges {
        println!("max hinge gap     {}: {:.3} mm", h.name, h.max_gap * 1e3);
    }
    if parallel {
        println!(
            "(parallel: the FMU time is the wall time of set inputs + doStep + get outputs on both threads)"
        );
    }
    println!();
    Ok(())
}

impl From<AnalysisError> for Failure {
    fn from(e: AnalysisError) -> Self {
        let code = match e {
            AnalysisError::Layout { .. } | AnalysisError::Usage(_) => 2,
            AnalysisError::Io(_) => 1,
        };
        Failure {
            message: e.to_string(),
            code,
        }
    }
}

fn layout_stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "layout".into())
}

fn parse_axes(sets: &[String]) -> Result<Vec<SetAxis>, Failure> {
    sets.iter()
        .map(|s| {
            SetAxis::parse(s).map_err(|m| Failure {
                message: m,
                code: 2,
            })
        })
        .collect()
}

#[derive(Args)]
struct SweepArgs {
    /// The layout (connection) file.
    layout: PathBuf,
    /// ELEMENT.PARAM=V1,V2,... or ELEMENT.PARAM=START:STOP:STEP (repeatable).
    #[arg(long = "set", value_name = "ELEMENT.PARAM=VALUES")]
    sets: Vec<String>,
    /// Vary the --set axes together instead of taking their product.
    #[arg(long)]
    zip: bool,
    /// Output folder [default: results/sweep-<layout name>].
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Recorded columns whose final values go into the table (patterns,
    /// comma or space separated) [default: *.x,*.y,*.yaw,*.speed].
    #[arg(long = "final", value_name = "PATTERNS")]
    finals: Option<String>,
    /// Stop time, s (overrides the layout's).
    #[arg(long)]
    stop: Option<f64>,
    /// Threads [default: one per core]; 1 runs one after the other.
    #[arg(long, short)]
    jobs: Option<usize>,
    /// Do not write the per-run CSVs.
    #[arg(long)]
    no_runs: bool,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

fn cmd_sweep(a: SweepArgs) -> Result<(), Failure> {
    let layout = Layout::load(&a.layout)?;
    let out = a.out.unwrap_or_else(|| {
        PathBuf::from("results").join(format!("sweep-{}", layout_stem(&a.layout)))
    });
    let opts = SweepOptions {
        axes: parse_axes(&a.sets)?,
        combine: if a.zip {
            Combine::Zip
        } else {
            Combine::Product
        },
        out: Some(out),
        per_run_csv: !a.no_runs,
        finals: a
            .finals
            .map(|f| {
                f.split(|c: char| c == ',' || c.is_whitespace())
                    .filter(|s| !s.is_empty())
                    .map(String::from)
                    .collect()
            })
            .unwrap_or_default(),
        jobs: a.jobs,
        stop: a.stop,
        progress: !a.quiet,
    };
    let mut fmus = FmuSet::default();
    let table = analysis::sweep(&layout, &opts, &mut fmus)?;
    let failed = table.rows.iter().filter(|r| r.status != "ok").count();
    if !a.quiet {
        let header = table.header();
        let shown = header.len().min(3 + table.set_names.len() + 4);
        println!("{}", header[..shown].join("  "));
        for r in &table.rows {
            let f = table.fields(r);
            println!("{}", f[..shown].join("  "));
        }
        if let Some(p) = &table.path {
            eprintln!(
                "{} runs ({} failed); table {}",
                table.rows.len(),
                failed,
                p.display()
            );
        }
    }
    if failed > 0 {
        return Err(Failure::new(format!(
            "{failed} of {} runs failed (see the status column)",
            table.rows.len()
        )));
    }
    Ok(())
}

#[derive(Args)]
struct FreqArgs {
    /// The layout (connection) file.
    layout: PathBuf,
    /// The driven input, ELEMENT.VARIABLE.
    #[arg(long)]
    input: String,
    /// The measured output, ELEMENT.VARIABLE.
    #[arg(long)]
    output: String,
    /// Frequencies: START:STOP:STEP or W1,W2,... in rad/s; append Hz for
    /// cycles per second (e.g. 0.01:0.08:0.01Hz).
    #[arg(long)]
    freq: String,
    /// Amplitude of the input, in its unit (rad for a steering angle).
    #[arg(long)]
    amplitude: f64,
    /// Shortest settling time before the fitted window, s.
    #[arg(long, default_value_t = 30.0)]
    settle: f64,
    /// Settle at least this many periods.
    #[arg(long, default_value_t = 1.0)]
    settle_periods: f64,
    /// Whole periods fitted.
    #[arg(long, default_value_t = 2)]
    periods: u32,
    /// ELEMENT.PARAM=VALUES, as for `sweep`: one response curve per case.
    #[arg(long = "set", value_name = "ELEMENT.PARAM=VALUES")]
    sets: Vec<String>,
    /// Vary the --set axes together instead of taking their product.
    #[arg(long)]
    zip: bool,
    /// Output folder [default: results/freqresp-<layout name>].
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Image format of the Bode plot.
    #[arg(long, value_enum, default_value = "svg")]
    plot_format: Format,
    /// Also write each run's CSV (DIR/runs/).
    #[arg(long)]
    runs: bool,
    /// Threads [default: one per core].
    #[arg(long, short)]
    jobs: Option<usize>,
    /// No progress bar, no table on stdout.
    #[arg(long, short)]
    quiet: bool,
}

fn cmd_freqresp(a: FreqArgs) -> Result<(), Failure> {
    let usage = |m: String| Failure {
        message: m,
        code: 2,
    };
    let var = |flag: &str, s: &str| {
        VarRef::parse(s).ok_or_else(|| usage(format!("--{flag} {s}: expected ELEMENT.VARIABLE")))
    };
    let input = var("input", &a.input)?;
    let output = var("output", &a.output)?;
    let omegas = analysis::parse_frequencies(&a.freq).map_err(usage)?;
    let layout = Layout::load(&a.layout)?;
    let out = a.out.unwrap_or_else(|| {
        PathBuf::from("results").join(format!("freqresp-{}", layout_stem(&a.layout)))
    });
    let mut opts = FreqOptions::new(input, output, omegas, a.amplitude);
    opts.settle = a.settle;
    opts.settle_periods = a.settle_periods;
    opts.periods = a.periods;
    opts.axes = parse_axes(&a.sets)?;
    opts.combine = if a.zip {
        Combine::Zip
    } else {
        Combine::Product
    };
    opts.jobs = a.jobs;
    opts.out = Some(out);
    opts.runs_csv = a.runs;
    opts.plot = Some(match a.plot_format {
        Format::Svg => PlotFormat::Svg,
        Format::Png => PlotFormat::Png,
    });
    opts.progress = !a.quiet;
    let mut fmus = FmuSet::default();
    let report = analysis::frequency_response(&layout, &opts, &mut fmus)?;
    let mut failed = 0;
    for c in &report.curves {
        failed += c.points.iter().filter(|p| p.error.is_some()).count();
        if a.quiet {
            continue;
        }
        println!("# {}", c.label());
        println!("omega_rad_s  AFR  PFR_deg");
        for p in &c.points {
            match &p.error {
                None => println!("{:.4}  {:.4}  {:.2}", p.omega, p.afr, p.pfr_deg),
                Some(e) => println!("{:.4}  failed: {e}", p.omega),
            }
        }
        match c.omega_unity {
            Some(w) => println!("AFR = 1 at omega = {w:.4} rad/s"),
            None => println!("AFR does not cross 1 in this range"),
        }
    }
    if !a.quiet {
        for f in &report.written {
            eprintln!("wrote       {}", f.display());
        }
    }
    if failed > 0 {
        return Err(Failure::new(format!("{failed} frequency runs failed")));
    }
    Ok(())
}

impl From<AnimateError> for Failure {
    fn from(e: AnimateError) -> Self {
        let code = match e {
            AnimateError::Io(_) => 1,
            _ => 2,
        };
        Failure {
            message: e.to_string(),
            code,
        }
    }
}

fn print_page(stats: &PageStats) {
    eprintln!(
        "page        {} ({} frames over {} s = {:.1} per simulated second, {:.0} kB)",
        stats.path.display(),
        stats.frames,
        master::execution::tidy_time(stats.duration),
        stats.frame_rate(),
        stats.bytes as f64 / 1e3
    );
}

fn cmd_animate(a: AnimateArgs) -> Result<(), Failure> {
    let (resolved, _fmus) = load(&a.layout, |_| {})?;
    let out = a.out.unwrap_or_else(|| a.csv.with_extension("html"));
    let stats = animate::page_from_csv(&a.csv, &resolved, &out)?;
    print_page(&stats);
    Ok(())
}

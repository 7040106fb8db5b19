//! `master sweep` and `master freqresp`: many runs of one layout.

use std::path::{Path, PathBuf};

use clap::Args;

use master::analysis::{self, CaseHost, Combine, FreqOptions, SetAxis, SweepOptions};
use master::import::FmuSet;
use master::layout::{Layout, VarRef};
use master::observe::PlotFormat;
use master::supervise::Stop;

use crate::{Failure, Format, call_limit};

fn layout_stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "layout".into())
}

/// The parameter axes of an analysis.
#[derive(Args)]
pub struct CaseArgs {
    /// ELEMENT.PARAM=V1,V2,... or ELEMENT.PARAM=START:STOP:STEP (repeatable).
    #[arg(long = "set", value_name = "ELEMENT.PARAM=VALUES")]
    sets: Vec<String>,
    /// Vary the --set axes together instead of taking their product.
    #[arg(long)]
    zip: bool,
}

impl CaseArgs {
    fn axes(&self) -> Result<Vec<SetAxis>, Failure> {
        self.sets
            .iter()
            .map(|s| SetAxis::parse(s).map_err(|e| usage(e.to_string())))
            .collect()
    }

    fn combine(&self) -> Combine {
        if self.zip {
            Combine::Zip
        } else {
            Combine::Product
        }
    }
}

/// A command line that asks for something impossible.
fn usage(message: String) -> Failure {
    Failure { message, code: 2 }
}

#[derive(Args)]
pub struct SweepArgs {
    /// The layout (connection) file.
    layout: PathBuf,
    #[command(flatten)]
    cases: CaseArgs,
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
    /// The longest one FMU call may take, s (0: no limit): a case whose
    /// FMU hangs longer is stopped and reported in its row.
    #[arg(long, value_name = "SECONDS", default_value_t = 60.0)]
    call_timeout: f64,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

pub fn cmd_sweep(a: SweepArgs) -> Result<(), Failure> {
    let layout = Layout::load(&a.layout)?;
    let out = a.out.unwrap_or_else(|| {
        PathBuf::from("results").join(format!("sweep-{}", layout_stem(&a.layout)))
    });
    let opts = SweepOptions {
        axes: a.cases.axes()?,
        combine: a.cases.combine(),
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
        host: case_host()?,
    };
    let mut fmus = FmuSet::default();
    fmus.call_limit = call_limit(a.call_timeout)?;
    let table = analysis::sweep(&layout, &opts, &mut fmus)?;
    let interrupted = interrupted(
        &opts.host,
        table.rows.iter().filter(|r| r.status == "ok").count(),
    );
    let failed = table.rows.iter().filter(|r| r.status != "ok").count();
    if !a.quiet {
        let header = table.header();
        let shown = header.len().min(3 + table.set_names.len() + 4);
        outln!("{}", header[..shown].join("  "))?;
        for r in &table.rows {
            let f = table.fields(r);
            outln!("{}", f[..shown].join("  "))?;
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
    if let Some(f) = interrupted {
        return Err(f);
    }
    if failed > 0 {
        return Err(Failure::new(format!(
            "{failed} of {} runs failed (see the status column)",
            table.rows.len()
        )));
    }
    Ok(())
}

/// Every case in a child process of this program, stopped by SIGINT,
/// SIGTERM or SIGHUP.
fn case_host() -> Result<CaseHost, Failure> {
    let program =
        std::env::current_exe().map_err(|e| Failure::new(format!("the master's program: {e}")))?;
    let stop = Stop::install().map_err(|e| Failure::new(format!("signal handlers: {e}")))?;
    Ok(CaseHost {
        program: Some(program),
        stop: Some(stop),
    })
}

/// The failure of an analysis stopped by a signal (its table is written).
fn interrupted(host: &CaseHost, finished: usize) -> Option<Failure> {
    let stop = host.stop.as_ref().filter(|s| s.requested())?;
    Some(Failure {
        message: format!(
            "interrupted by {}: the table holds the {finished} runs that finished, the others say \
             where they stopped",
            stop.signal_name()
        ),
        code: stop.exit_code(),
    })
}

#[derive(Args)]
pub struct FreqArgs {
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
    /// One response curve per case of the --set axes.
    #[command(flatten)]
    cases: CaseArgs,
    /// Output folder [default: results/freqresp-<layout name>].
    #[arg(long, short)]
    out: Option<PathBuf>,
    /// Image format of the Bode plot.
    #[arg(long, value_enum, default_value = "svg")]
    plot_format: Format,
    /// Also write each run's CSV (DIR/runs/).
    #[arg(long)]
    runs: bool,
    /// The longest one FMU call may take, s (0: no limit): a run whose
    /// FMU hangs longer is stopped and reported at its frequency.
    #[arg(long, value_name = "SECONDS", default_value_t = 60.0)]
    call_timeout: f64,
    /// Threads [default: one per core].
    #[arg(long, short)]
    jobs: Option<usize>,
    /// No progress bar, no table on stdout.
    #[arg(long, short)]
    quiet: bool,
}

pub fn cmd_freqresp(a: FreqArgs) -> Result<(), Failure> {
    let var = |flag: &str, s: &str| {
        VarRef::parse(s).ok_or_else(|| usage(format!("--{flag} {s}: expected ELEMENT.VARIABLE")))
    };
    let input = var("input", &a.input)?;
    let output = var("output", &a.output)?;
    let omegas = analysis::parse_frequencies(&a.freq).map_err(|e| usage(e.to_string()))?;
    let layout = Layout::load(&a.layout)?;
    let out = a.out.unwrap_or_else(|| {
        PathBuf::from("results").join(format!("freqresp-{}", layout_stem(&a.layout)))
    });
    let mut opts = FreqOptions::new(input, output, omegas, a.amplitude);
    opts.settle = a.settle;
    opts.settle_periods = a.settle_periods;
    opts.periods = a.periods;
    opts.axes = a.cases.axes()?;
    opts.combine = a.cases.combine();
    opts.jobs = a.jobs;
    opts.out = Some(out);
    opts.runs_csv = a.runs;
    opts.plot = Some(PlotFormat::from(a.plot_format));
    opts.progress = !a.quiet;
    opts.host = case_host()?;
    let mut fmus = FmuSet::default();
    fmus.call_limit = call_limit(a.call_timeout)?;
    let report = analysis::frequency_response(&layout, &opts, &mut fmus)?;
    let finished = report
        .curves
        .iter()
        .flat_map(|c| &c.points)
        .filter(|p| p.error.is_none())
        .count();
    let mut failed = 0;
    for c in &report.curves {
        failed += c.points.iter().filter(|p| p.error.is_some()).count();
        if a.quiet {
            continue;
        }
        outln!("# {}", c.label())?;
        outln!("omega_rad_s  AFR  PFR_deg")?;
        for p in &c.points {
            match &p.error {
                None => outln!("{:.4}  {:.4}  {:.2}", p.omega, p.afr, p.pfr_deg)?,
                Some(e) => outln!("{:.4}  failed: {e}", p.omega)?,
            }
        }
        match c.omega_unity {
            Some(w) => outln!("AFR = 1 at omega = {w:.4} rad/s")?,
            None => outln!("AFR does not cross 1 in this range")?,
        }
    }
    if !a.quiet {
        for f in &report.written {
            eprintln!("wrote       {}", f.display());
        }
    }
    if let Some(f) = interrupted(&opts.host, finished) {
        return Err(f);
    }
    if failed > 0 {
        return Err(Failure::new(format!("{failed} frequency runs failed")));
    }
    Ok(())
}

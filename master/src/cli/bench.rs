//! `master bench`: the default layout (or another), serial and parallel
//! Jacobi, wall time, real-time factor and the master's overhead; what a
//! recorded row costs, and the CSV's writer thread against formatting in
//! the run's thread (free and beside a CPU-bound process); the throughput
//! of `master sweep` and `master freqresp` on one and on two threads.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use clap::Args;

use master::analysis::{self, CaseHost, Combine, FreqOptions, SetAxis, SweepOptions};
use master::coupling::worker::threads_available;
use master::execution::{Execution, RunOptions};
use master::import::FmuSet;
use master::layout::{Layout, VarRef};
use master::observe::{CsvObserver, CsvWriter, Observer, Summary, writer};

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
    /// Only the serial Jacobi steps (recording: with an unrecorded run
    /// after each recorded one, for what a recorded row costs).
    #[arg(long, conflicts_with = "isolated")]
    serial: bool,
    /// Only the serial Jacobi steps with every FMU hosted in a child
    /// process (`run --isolate`), and the cost of that against serial.
    #[arg(long, conflicts_with = "parallel")]
    isolated: bool,
    /// Only the throughput of `master sweep` and `master freqresp` (runs
    /// per second on one and on two threads, each case in a child process
    /// as those commands run them) on the default layout.
    #[arg(long, conflicts_with_all = ["parallel", "serial", "isolated"])]
    analyses: bool,
    /// Simulated time of each sweep case, s.
    #[arg(long, default_value_t = 10.0)]
    sweep_stop: f64,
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
    // as `run` does: the results file's rows then wait in blocks, which
    // the fault handlers write out
    master::fmu::guard::install();
    let modes = match (a.parallel, a.serial, a.isolated, a.analyses) {
        (true, ..) => vec![Mode::Parallel],
        (_, true, ..) => vec![Mode::Serial],
        (_, _, true, _) => vec![Mode::Serial, Mode::Isolated],
        (.., true) => vec![],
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
    if a.analyses || !(a.parallel || a.serial || a.isolated) {
        analyses_throughput(&a)?;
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

/// What a recorded row costs: the best recorded run against the best
/// unrecorded one of the same session, and the CSV writer's own share
/// (timed around its calls in the recorded run).
fn recording_cost(
    rec: &Summary,
    writer: Writer,
    columns: usize,
    on_thread: bool,
    unrec: &Summary,
    repeat: u32,
) -> Result<(), Failure> {
    let rows = rec.rows.max(1) as f64;
    let values = columns + 1;
    let per_row = (rec.wall.as_secs_f64() - unrec.wall.as_secs_f64()) * 1e6 / rows;
    let (best, writer) = (
        writer.best_batch * 1e6,
        writer.total.as_secs_f64() * 1e6 / rows,
    );
    outln!(
        "recording         {per_row:.2} us per row = {:.1} ns per value ({} rows of {values} \
         values; the best recorded run less the best of {repeat} unrecorded ones run in turn: \
         {:.1}x real time unrecorded) (target <= 5 us: {})",
        per_row * 1e3 / values as f64,
        rec.rows,
        unrec.real_time_factor(),
        if per_row <= 5.0 { "met" } else { "NOT met" }
    )?;
    let what = if on_thread {
        "copying the row into the writer thread's queue".to_string()
    } else {
        format!(
            "formatting, and one write per block of {} KiB of rows",
            master::observe::csv::BLOCK / 1024
        )
    };
    outln!(
        "  of which CSV   {writer:.2} us per row = {:.1} ns per value ({what}, timed around \
         the writer; {best:.2} us per row = {:.1} ns per value in its fastest {BATCH} rows); \
         the rest is fetching the values (one fmi2GetReal per element) and the hinges' forces",
        writer * 1e3 / values as f64,
        best * 1e3 / values as f64
    )
}

/// The writer thread against the rows formatted in the run's thread: the
/// best recorded runs of each, `with_thread` and `in_run_thread`, then
/// both again beside a CPU-bound process (the thread must not lose where
/// the spare CPU is taken).
fn writer_thread_gain(
    path: &Path,
    a: &BenchArgs,
    with_thread: &Summary,
    in_run_thread: &Summary,
    dir: &Path,
) -> Result<(), Failure> {
    let repeat = a.repeat.max(1);
    let us = |s: &Summary| s.overhead().as_secs_f64() * 1e6 / s.steps.max(1) as f64;
    let line = |what: &str, t: &Summary, h: &Summary| {
        let (x, y) = (t.real_time_factor(), h.real_time_factor());
        outln!(
            "{what}{x:.1}x real time against {y:.1}x with the rows formatted in the run's thread \
             = {:.2}x (best of {repeat} each, run in turn; master overhead {:.3} against {:.3} us \
             per step)",
            x / y,
            us(t),
            us(h)
        )
    };
    line("writer thread     ", with_thread, in_run_thread)?;
    let _competitor = super::bench_chains::Competitor::start()?;
    std::thread::sleep(Duration::from_millis(100));
    let (mut t, mut h) = (None, None);
    for _ in 0..repeat {
        keep_best(
            &mut t,
            run_once(path, a, Mode::Serial, Record::OnWriterThread, dir)?,
        );
        keep_best(
            &mut h,
            run_once(path, a, Mode::Serial, Record::InRunThread, dir)?,
        );
    }
    let (Some(t), Some(h)) = (t, h) else {
        return Err(Failure::new("no run".into()));
    };
    line("  beside load     ", &t.summary, &h.summary)?;
    outln!(
        "  (beside one CPU-bound process; pinned to one CPU the writer stays in the run's \
         thread)"
    )
}

fn default_layout() -> PathBuf {
    let rel = PathBuf::from("layouts/tractor-hopper-seeder.xml");
    if rel.exists() {
        return rel;
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
}

/// What a bench run records.
#[derive(Clone, Copy, PartialEq)]
enum Record {
    Nothing,
    /// The layout's columns to a CSV file, formatted in the run's thread.
    InRunThread,
    /// The same, formatted and written by a thread of their own.
    OnWriterThread,
}

/// One run of the layout at the bench's stop time and step; `record`: the
/// layout's columns to a CSV file in `dir`.
fn run_once(
    path: &Path,
    a: &BenchArgs,
    mode: Mode,
    record: Record,
    dir: &Path,
) -> Result<Run, Failure> {
    run_for(path, a.stop, a.step, mode, record, dir)
}

/// One run of the layout for `stop` s at a step of `step`; see
/// [`run_once`].
fn run_for(
    path: &Path,
    stop: f64,
    step: f64,
    mode: Mode,
    record: Record,
    dir: &Path,
) -> Result<Run, Failure> {
    let (mut resolved, mut fmus) = load(path, |l| {
        l.run.start = 0.0;
        l.run.stop = stop;
        l.run.step = step;
        if mode == Mode::Parallel {
            l.run.parallel = true;
        }
    })?;
    if record == Record::Nothing {
        resolved.columns.clear();
    }
    fmus.isolate_all = mode == Mode::Isolated;
    let slaves = instantiate(&resolved, &fmus, false)?;
    let mut csv = CsvObserver::create(&dir.join("bench.csv"), None)
        .map_err(|e| Failure::new(e.to_string()))?;
    csv.note_in_fault_reports();
    let mut csv = CsvWriter::new(csv, record == Record::OnWriterThread);
    let mut timed = Timed {
        inner: &mut csv,
        time: Duration::ZERO,
        values: 0,
        batch: (Duration::ZERO, 0),
        best_batch: f64::INFINITY,
    };
    let mut exec = Execution::new(resolved, slaves, &[]);
    let mut observers: Vec<&mut dyn Observer> = if record == Record::Nothing {
        Vec::new()
    } else {
        vec![&mut timed]
    };
    let options = RunOptions {
        interrupt: None,
        progress: std::io::stderr().is_terminal(),
    };
    let summary = exec
        .run(&mut observers, &options)
        .map_err(|f| Failure::new(f.to_string()))?;
    drop(observers);
    Ok(Run {
        summary,
        writer: Writer {
            total: timed.time,
            best_batch: timed.best_batch,
        },
        values: timed.values,
        on_thread: csv.on_thread(),
    })
}

/// What one step's exchange costs at best, us: the inputs set and the
/// outputs read (with the master's check that they are finite), then the
/// inputs worked out from the outputs, each back to back on the initialized
/// layout; the fastest of three blocks of each. A block is 20 000 passes,
/// fewer where a pass is slow (elements hosted in child processes): about
/// 20 ms a block at most.
fn coupling_floor(path: &Path) -> Result<(f64, f64), Failure> {
    let (resolved, fmus) = load(path, |_| {})?;
    let slaves = instantiate(&resolved, &fmus, false)?;
    let mut exec = Execution::new(resolved, slaves, &[]);
    let fail = |e: &dyn std::fmt::Display| Failure::new(format!("bench: {e}"));
    exec.initialize().map_err(|e| fail(&e))?;
    let t = exec.layout().run.start;
    let system = exec.system_mut();
    // `passes` of each, wall seconds
    let mut time = |passes: u32| -> Result<(f64, f64), Failure> {
        let started = Instant::now();
        for _ in 0..passes {
            system.write_all().map_err(|e| fail(&e))?;
            system.read_all().map_err(|e| fail(&e))?;
        }
        let calls = started.elapsed().as_secs_f64();
        let started = Instant::now();
        for _ in 0..passes {
            system.couple_all(t).map_err(|e| fail(&e))?;
        }
        Ok((calls, started.elapsed().as_secs_f64()))
    };
    let (probe, _) = time(100)?;
    let passes = (0.02 / (probe / 100.0).max(1e-9)).clamp(100.0, 20_000.0) as u32;
    let (mut calls, mut coupling) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..3 {
        let (a, b) = time(passes)?;
        (calls, coupling) = (calls.min(a), coupling.min(b));
    }
    let us = |s: f64| s * 1e6 / f64::from(passes);
    Ok((us(calls), us(coupling)))
}

/// An observer that times another's `sample` calls.
struct Timed<'a> {
    inner: &'a mut dyn Observer,
    time: Duration,
    /// Values per row after `time`.
    values: usize,
    /// The time and rows of the batch being timed.
    batch: (Duration, u32),
    /// The fastest batch's time per row, s (a busy machine's preemptions
    /// and the other core's work inflate the mean, not the best batch).
    best_batch: f64,
}

/// Rows per timed batch.
const BATCH: u32 = 100;

impl Observer for Timed<'_> {
    fn start(&mut self, names: &[String]) -> std::io::Result<()> {
        self.values = names.len();
        self.inner.start(names)
    }
    fn expect_rows(&mut self, rows: u64) {
        self.inner.expect_rows(rows);
    }
    fn sample(&mut self, t: f64, row: &[f64]) -> std::io::Result<()> {
        let t0 = Instant::now();
        let r = self.inner.sample(t, row);
        let dt = t0.elapsed();
        self.time += dt;
        self.batch.0 += dt;
        self.batch.1 += 1;
        if self.batch.1 == BATCH {
            let per_row = self.batch.0.as_secs_f64() / f64::from(BATCH);
            self.best_batch = self.best_batch.min(per_row);
            self.batch = (Duration::ZERO, 0);
        }
        r
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.inner.finish()
    }
}

/// A run, and what recording cost in it.
struct Run {
    summary: Summary,
    /// Time spent in the CSV writer (formatting and writing the rows).
    writer: Writer,
    /// Values per row after `time`.
    values: usize,
    /// The rows went to a writer thread.
    on_thread: bool,
}

/// The CSV writer's time in a run.
#[derive(Clone, Copy)]
struct Writer {
    total: Duration,
    /// Per row in the fastest batch of rows, s.
    best_batch: f64,
}

/// Keep the fastest run.
fn keep_best(best: &mut Option<Run>, run: Run) {
    if best
        .as_ref()
        .is_none_or(|b| run.summary.wall < b.summary.wall)
    {
        *best = Some(run);
    }
}

fn bench(path: &Path, a: &BenchArgs, mode: Mode) -> Result<Summary, Failure> {
    let (repeat, no_record) = (a.repeat, a.no_record);
    let parallel = mode == Mode::Parallel;
    let tmp = tempfile::tempdir().map_err(|e| Failure::new(e.to_string()))?;
    // serial and recording: an unrecorded run after each recorded one, so
    // that the difference (what recording costs) is taken in one session
    let paired = mode == Mode::Serial && !no_record;
    // a serial run with a CPU to spare records as `master run` does, on a
    // writer thread, and is compared with the rows formatted in its own
    // thread, run in turn
    let threaded = paired && writer::thread_wanted(threads_available(), 1);
    let record = match (no_record, threaded) {
        (true, _) => Record::Nothing,
        (false, true) => Record::OnWriterThread,
        (false, false) => Record::InRunThread,
    };
    let (mut best, mut unrecorded, mut in_run_thread) = (None, None, None);
    for _ in 0..repeat.max(1) {
        keep_best(&mut best, run_once(path, a, mode, record, tmp.path())?);
        if paired {
            keep_best(
                &mut unrecorded,
                run_once(path, a, mode, Record::Nothing, tmp.path())?,
            );
        }
        if threaded {
            keep_best(
                &mut in_run_thread,
                run_once(path, a, mode, Record::InRunThread, tmp.path())?,
            );
        }
    }
    let Some(Run {
        summary: s,
        writer,
        values,
        on_thread,
    }) = best
    else {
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
        "real-time factor  {:.1}x (target >= 300x: {})",
        s.real_time_factor(),
        if s.real_time_factor() >= 300.0 {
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
    if !parallel {
        outln!(
            "in FMU get/set    {:.4} s = {:.3} us per step = {:.1}% of total (the fmi2Get*/fmi2Set* calls of the coupling{}: FMU code outside doStep)",
            s.exchange.as_secs_f64(),
            us(s.exchange),
            100.0 * s.exchange.as_secs_f64() / s.wall.as_secs_f64().max(1e-12),
            if s.rows > 1 { " and the recording" } else { "" }
        )?;
    }
    outln!(
        "master overhead   {:.4} s = {:.3} us per step = {:.1}% of total (target <= 5%: {})",
        s.overhead().as_secs_f64(),
        us(s.overhead()),
        100.0 * s.overhead_fraction(),
        if s.overhead_fraction() <= 0.05 {
            "met"
        } else {
            "NOT met"
        }
    )?;
    if !parallel {
        outln!(
            "clock reading     {:.1} ns, taken off each interval the split above times (the readings themselves are the master's)",
            master::coupling::clock::reading().as_secs_f64() * 1e9
        )?;
    }
    if mode == Mode::Serial {
        let (calls, coupling) = coupling_floor(path)?;
        outln!(
            "at best           {calls:.3} us per step in the get/set calls, {coupling:.3} us in the \
             coupling's arithmetic (hinges, connections, signals): each done back to back after \
             initialization, no doStep between (code and data in cache, no output written on \
             demand); floors for the get/set and master overhead lines"
        )?;
    }
    if no_record {
        outln!("recorded          nothing (--no-record)")?;
    } else {
        outln!(
            "recorded          {} rows{}",
            s.rows,
            if on_thread {
                " (formatted and written by a thread of their own, as `master run` does with a CPU to spare)"
            } else {
                ""
            }
        )?;
    }
    if let Some(u) = &unrecorded {
        recording_cost(&s, writer, values, on_thread, &u.summary, repeat.max(1))?;
    }
    if let Some(h) = &in_run_thread {
        writer_thread_gain(path, a, &s, &h.summary, tmp.path())?;
    }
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

/// The sweep's cases: 8 friction coefficients of the default layout.
const SWEEP_SET: &str = "tractor.ground.f=0.10:0.17:0.01";
/// The frequency response's: the tractor's steering to its yaw at 8
/// frequencies (runs of 5 to 38 s simulated: the longest first matters).
const FREQ_INPUT: &str = "tractor.steer";
const FREQ_OUTPUT: &str = "tractor.yaw";
const FREQ_OMEGAS: &str = "0.5:4:0.5";

/// `master sweep` and `master freqresp` on the default layout, each case in
/// a child process (as those commands run them), on one thread and on two,
/// run in turn `repeat` times; the best of each.
fn analyses_throughput(a: &BenchArgs) -> Result<(), Failure> {
    let path = default_layout();
    let layout = Layout::load(&path)?;
    let program =
        std::env::current_exe().map_err(|e| Failure::new(format!("the master's program: {e}")))?;
    let host = CaseHost {
        program: Some(program),
        stop: None,
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let tmp = tempfile::tempdir().map_err(|e| Failure::new(e.to_string()))?;
    let fail = |e: analysis::AnalysisError| Failure::new(e.to_string());
    let axis = SetAxis::parse(SWEEP_SET).map_err(|e| Failure::new(e.to_string()))?;

    let sweep = |jobs: usize| -> Result<(usize, f64), Failure> {
        let opts = SweepOptions {
            axes: vec![axis.clone()],
            combine: Combine::Product,
            out: Some(tmp.path().join(format!("sweep-{jobs}"))),
            per_run_csv: true,
            finals: Vec::new(),
            jobs: Some(jobs),
            stop: Some(a.sweep_stop),
            progress: false,
            host: host.clone(),
        };
        let started = Instant::now();
        let table = analysis::sweep(&layout, &opts, &mut FmuSet::default()).map_err(fail)?;
        let wall = started.elapsed().as_secs_f64();
        if let Some(r) = table.rows.iter().find(|r| r.status != "ok") {
            return Err(Failure::new(format!(
                "bench sweep: run {} failed: {}",
                r.run, r.status
            )));
        }
        Ok((table.rows.len(), wall))
    };
    let omegas =
        analysis::parse_frequencies(FREQ_OMEGAS).map_err(|e| Failure::new(e.to_string()))?;
    let var = |s: &str| VarRef::parse(s).ok_or_else(|| Failure::new(format!("{s}: not E.V")));
    let (input, output) = (var(FREQ_INPUT)?, var(FREQ_OUTPUT)?);
    let freqresp = |jobs: usize| -> Result<(usize, f64), Failure> {
        let mut opts = FreqOptions::new(input.clone(), output.clone(), omegas.clone(), 0.02);
        opts.settle = 2.0;
        opts.jobs = Some(jobs);
        opts.plot = None;
        opts.host = host.clone();
        let started = Instant::now();
        let report =
            analysis::frequency_response(&layout, &opts, &mut FmuSet::default()).map_err(fail)?;
        let wall = started.elapsed().as_secs_f64();
        let points: Vec<_> = report.curves.iter().flat_map(|c| &c.points).collect();
        if let Some(p) = points.iter().find(|p| p.error.is_some()) {
            return Err(Failure::new(format!(
                "bench freqresp: the run at {} rad/s failed: {}",
                p.omega,
                p.error.as_deref().unwrap_or("")
            )));
        }
        Ok((points.len(), wall))
    };

    outln!(
        "analyses: {}, each case in a child process (`master __case`), on 1 thread and on 2 \
         ({cores} cores here), run in turn, best of {}",
        path.display(),
        a.repeat.max(1)
    )?;
    // what this machine gives two independent runs now (other work on it
    // takes its share of the cores)
    let (d1, d2) = (tmp.path().join("one"), tmp.path().join("two"));
    for d in [&d1, &d2] {
        std::fs::create_dir_all(d).map_err(|e| Failure::new(e.to_string()))?;
    }
    let one_run = |d: &Path| {
        run_for(
            &path,
            a.sweep_stop,
            a.step,
            Mode::Serial,
            Record::InRunThread,
            d,
        )
    };
    throughput(
        &format!(
            "reference         the layout for {} s in this process, one run and two at once \
             (the most 2 threads can give here)",
            a.sweep_stop
        ),
        false,
        a.repeat,
        &|jobs: usize| -> Result<(usize, f64), Failure> {
            let started = Instant::now();
            if jobs == 1 {
                one_run(&d1)?;
            } else {
                at_once(|| one_run(&d1), || one_run(&d2))?;
            }
            Ok((jobs, started.elapsed().as_secs_f64()))
        },
    )?;
    throughput(
        &format!(
            "sweep             --set {SWEEP_SET}, {} s each",
            a.sweep_stop
        ),
        true,
        a.repeat,
        &sweep,
    )?;
    throughput(
        &format!(
            "freqresp          {FREQ_INPUT} -> {FREQ_OUTPUT} at {FREQ_OMEGAS} rad/s, settle 2 s + 2 periods"
        ),
        true,
        a.repeat,
        &freqresp,
    )?;
    outln!()
}

/// `here` on this thread and `there` on another, at the same time: what
/// this machine gives two independent runs now.
pub(crate) fn at_once<R: Send>(
    here: impl FnOnce() -> Result<R, Failure>,
    there: impl FnOnce() -> Result<R, Failure> + Send,
) -> Result<(R, R), Failure> {
    std::thread::scope(|scope| {
        let other = scope.spawn(there);
        let mine = here();
        let other = other
            .join()
            .unwrap_or_else(|_| Err(Failure::new("a bench thread panicked".into())));
        Ok((mine?, other?))
    })
}

/// Runs per second of `analysis` (returns runs and wall seconds) on one
/// and on two threads, and their ratio.
fn throughput(
    what: &str,
    target: bool,
    repeat: u32,
    analysis: &dyn Fn(usize) -> Result<(usize, f64), Failure>,
) -> Result<(), Failure> {
    let (mut one, mut two) = (f64::INFINITY, f64::INFINITY);
    let (mut n1, mut n2) = (0, 0);
    for _ in 0..repeat.max(1) {
        let (n, w) = analysis(1)?;
        (n1, one) = (n, one.min(w));
        let (n, w) = analysis(2)?;
        (n2, two) = (n, two.min(w));
    }
    let (r1, r2) = (n1 as f64 / one, n2 as f64 / two);
    outln!("{what}")?;
    outln!(
        "                  1 thread {r1:.2} runs/s ({n1} in {one:.3} s), 2 threads {r2:.2} \
         runs/s ({n2} in {two:.3} s) = {:.2}x{}",
        r2 / r1,
        if target {
            if r2 / r1 >= 1.8 {
                " (target >= 1.8x: met)"
            } else {
                " (target >= 1.8x: NOT met)"
            }
        } else {
            ""
        }
    )
}

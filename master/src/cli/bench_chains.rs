//! `master bench --chains`: serial against parallel Jacobi steps on chains
//! of 2, 4, 8 and 16 elements of the tractor's cost, with the CPUs free,
//! pinned to one CPU (`taskset -c 1`, the bench runs itself under it) and
//! beside a competing CPU-bound process it starts itself (a shell busy
//! loop), each condition in its own table with the ratios.
//!
//! A chain of N elements is N / 2 tractors each towing a hopper (the two
//! cost about the same per step, ~1.4 us; one hinge per pair), side by side
//! 10 m apart. Every configuration runs `--chain-steps` macro steps of 1 ms
//! with nothing recorded, `--repeat` times (the fastest counts), in turn:
//! serial, parallel as `parallel="true"` runs it (the governor chooses),
//! and every step parallel (what the governor saves).
//!
//! With the CPUs free, the table starts with what the machine gives two
//! threads at that moment, the ceiling of any two-thread step: two
//! independent serial runs of the 2-element chain at once against one
//! alone, and a round trip between two threads through shared memory
//! (on a virtual machine both change from minute to minute with the
//! host's load and where it places the virtual CPUs), and what the two
//! leave for N = 2 when every step also waits one round trip.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use clap::{Args, ValueEnum};
use crossbeam_utils::CachePadded;

use master::coupling::ParallelPolicy;
use master::execution::{Execution, RunOptions};
use master::observe::Summary;

use crate::cli::bench::at_once;
use crate::{Failure, instantiate, load};

#[derive(Args, Clone)]
pub struct ChainsArgs {
    /// Serial against parallel steps on chains of 2, 4, 8, 16 tractor-cost
    /// elements: free, pinned to one CPU and beside a competing process.
    #[arg(long)]
    pub chains: bool,
    /// Macro steps of each chains run.
    #[arg(long, default_value_t = 10_000)]
    pub chain_steps: u64,
    /// Only these conditions of `--chains` [default: all three].
    #[arg(long, value_enum, value_delimiter = ',')]
    pub only: Vec<Condition>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum, Debug)]
pub enum Condition {
    /// Nothing else started by the bench.
    Free,
    /// `taskset -c 1`: one CPU for the whole process.
    Pinned,
    /// Beside one CPU-bound process (a shell busy loop) the bench starts.
    Load,
    /// The pinned table, inside `taskset` (how the bench runs it).
    #[value(hide = true)]
    PinnedChild,
}

const SIZES: [usize; 4] = [2, 4, 8, 16];

fn fmu(name: &str) -> PathBuf {
    let rel = PathBuf::from("target/fmu").join(format!("{name}.fmu"));
    let path = if rel.exists() {
        rel
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
    };
    std::fs::canonicalize(&path).unwrap_or(path)
}

/// The layout of a chain of `n` elements (n / 2 tractor-hopper pairs).
fn chain_layout(n: usize) -> String {
    let (tractor, hopper) = (fmu("tractor"), fmu("hopper"));
    let mut x = String::from("<layout name=\"chain\">\n");
    for p in 0..n / 2 {
        let _ = writeln!(
            x,
            "  <element name=\"t{p}\" fmu=\"{}\"><param name=\"y0\" value=\"{}\"/></element>\n  \
             <element name=\"h{p}\" fmu=\"{}\"/>\n  \
             <hinge name=\"bar{p}\" kind=\"ball\" from=\"t{p}.D_hr\" to=\"h{p}.D_hf\" stiffness=\"1e7\" damping=\"2e5\"/>\n  \
             <signal to=\"t{p}.speed_ref\" kind=\"ramp\" t0=\"0\" t1=\"4\" v0=\"0\" v1=\"2.8\"/>",
            tractor.display(),
            10 * p,
            hopper.display()
        );
    }
    x.push_str("  <run start=\"0\" stop=\"1\" step=\"0.001\" algorithm=\"jacobi\"><record variables=\"t0.x\"/></run>\n</layout>\n");
    x
}

#[derive(Clone, Copy, PartialEq)]
enum Mode {
    Serial,
    Governed,
    Always,
}

/// One run of the chain in `path`.
fn run(path: &Path, steps: u64, mode: Mode) -> Result<Summary, Failure> {
    let (mut resolved, fmus) = load(path, |l| {
        l.run.stop = steps as f64 * l.run.step;
        l.run.parallel = mode != Mode::Serial;
    })?;
    resolved.columns.clear();
    let slaves = instantiate(&resolved, &fmus, false)?;
    let mut exec = Execution::new(resolved, slaves, &[]);
    if mode == Mode::Always {
        exec.set_parallel_policy(ParallelPolicy::Always);
    }
    exec.run(&mut [], &RunOptions::default())
        .map_err(|f| Failure::new(f.to_string()))
}

/// The fastest of `repeat` runs of each mode, the modes taking turns (so a
/// change of the machine's load meets all three alike).
fn fastest(path: &Path, steps: u64, repeat: u32) -> Result<[Summary; 3], Failure> {
    let modes = [Mode::Serial, Mode::Governed, Mode::Always];
    let mut best: [Option<Summary>; 3] = [None, None, None];
    for _ in 0..repeat.max(1) {
        for (m, b) in modes.iter().zip(best.iter_mut()) {
            let s = run(path, steps, *m)?;
            if b.as_ref().is_none_or(|x| s.wall < x.wall) {
                *b = Some(s);
            }
        }
    }
    let [Some(s), Some(g), Some(a)] = best else {
        return Err(Failure::new("no run".into()));
    };
    Ok([s, g, a])
}

/// What two threads get from the machine now (see the module's doc).
struct Capacity {
    /// us per step of the serial chain alone, and of each of two at once.
    alone: f64,
    together: f64,
    /// us for a value to go to another thread and one to come back.
    round_trip: f64,
}

impl Capacity {
    /// The most a step on two threads can gain: each thread does half
    /// the step's work at the speed of two at once.
    fn ceiling(&self) -> f64 {
        2.0 * self.alone / self.together
    }

    /// The most a two-thread step of the 2-element chain can gain when
    /// each step also waits one round trip between the threads (the order
    /// out, the done back): half the serial step, at the speed of two at
    /// once, plus the round trip.
    fn ceiling_with_round_trip(&self) -> f64 {
        self.alone / (self.together / 2.0 + self.round_trip)
    }
}

/// The chain in `path` (2 elements) alone and two at once, in turn, the
/// fastest of `repeat` each; then the round trip.
fn capacity(path: &Path, steps: u64, repeat: u32) -> Result<Capacity, Failure> {
    let (mut alone, mut together) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..repeat.max(1) {
        alone = alone.min(us_per_step(&run(path, steps, Mode::Serial)?));
        let serial = || run(path, steps, Mode::Serial).map(|s| us_per_step(&s));
        let (mine, other) = at_once(serial, serial)?;
        together = together.min(mine.max(other));
    }
    Ok(Capacity {
        alone,
        together,
        round_trip: round_trip(),
    })
}

/// The fastest of three: two threads pass a counter back and forth 10^5
/// times through two cache lines.
fn round_trip() -> f64 {
    const TRIPS: u64 = 100_000;
    let (ping, pong) = (
        CachePadded::new(AtomicU64::new(0)),
        CachePadded::new(AtomicU64::new(0)),
    );
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        ping.store(0, Ordering::SeqCst);
        pong.store(0, Ordering::SeqCst);
        let start = Instant::now();
        std::thread::scope(|scope| {
            scope.spawn(|| {
                for i in 1..=TRIPS {
                    while ping.load(Ordering::Acquire) != i {
                        std::hint::spin_loop();
                    }
                    pong.store(i, Ordering::Release);
                }
            });
            for i in 1..=TRIPS {
                ping.store(i, Ordering::Release);
                while pong.load(Ordering::Acquire) != i {
                    std::hint::spin_loop();
                }
            }
        });
        best = best.min(start.elapsed().as_secs_f64() * 1e6 / TRIPS as f64);
    }
    best
}

fn us_per_step(s: &Summary) -> f64 {
    s.wall.as_secs_f64() * 1e6 / s.steps.max(1) as f64
}

/// A CPU-bound process beside the bench, ended when dropped.
pub(crate) struct Competitor(Child);

impl Competitor {
    pub(crate) fn start() -> Result<Competitor, Failure> {
        Command::new("sh")
            .args(["-c", "while :; do :; done"])
            .stdin(Stdio::null())
            .spawn()
            .map(Competitor)
            .map_err(|e| Failure::new(format!("cannot start the competing process (sh): {e}")))
    }
}

impl Drop for Competitor {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The table of one condition, measured here; with the CPUs free
/// (`free`), what two threads get first.
fn table(a: &ChainsArgs, repeat: u32, label: &str, free: bool) -> Result<(), Failure> {
    let dir = tempfile::tempdir().map_err(|e| Failure::new(e.to_string()))?;
    let layout = |n: usize| -> Result<PathBuf, Failure> {
        let path = dir.path().join(format!("chain{n}.xml"));
        std::fs::write(&path, chain_layout(n)).map_err(|e| Failure::new(e.to_string()))?;
        Ok(path)
    };
    outln!(
        "chains, {label}: {} CPU(s) for this process, {} macro steps of 1 ms per run, best of {}",
        master::coupling::worker::cpus(),
        a.chain_steps,
        repeat.max(1)
    )?;
    if free && master::coupling::worker::cpus() > 1 {
        let c = capacity(&layout(2)?, a.chain_steps, repeat)?;
        outln!(
            "two threads now: two serial N = 2 runs at once {:.2} us/step each, one alone {:.2} \
             (a two-thread step gains at most {:.2}x); a round trip between two threads {:.3} us \
             (with one a step, N = 2 gains at most {:.2}x)",
            c.together,
            c.alone,
            c.ceiling(),
            c.round_trip,
            c.ceiling_with_round_trip()
        )?;
    }
    outln!(
        "{:>3}  {:>10}  {:>10}  {:>6}  {:>22}  {:>13}  {:>6}",
        "N",
        "serial",
        "parallel",
        "ratio",
        "(governor: threads,",
        "every step ||",
        "ratio"
    )?;
    outln!(
        "{:>3}  {:>10}  {:>10}  {:>6}  {:>22}  {:>13}  {:>6}",
        "",
        "us/step",
        "us/step",
        "s/p",
        "steps in parallel)",
        "us/step",
        "s/p"
    )?;
    for n in SIZES {
        let [serial, governed, always] = fastest(&layout(n)?, a.chain_steps, repeat)?;
        let (s, g, w) = (
            us_per_step(&serial),
            us_per_step(&governed),
            us_per_step(&always),
        );
        outln!(
            "{n:>3}  {s:>10.2}  {g:>10.2}  {:>6.2}  {:>22}  {w:>13.2}  {:>6.2}",
            s / g,
            format!(
                "{}, {:.0}%",
                governed.threads,
                100.0 * governed.parallel_steps as f64 / governed.steps.max(1) as f64
            ),
            s / w
        )?;
    }
    outln!("(load average after: {})", loadavg())?;
    outln!()
}

/// `master bench --chains`.
pub fn cmd_chains(a: &ChainsArgs, repeat: u32) -> Result<(), Failure> {
    if a.only == [Condition::PinnedChild] {
        return table(a, repeat, "pinned to one CPU (taskset)", false);
    }
    let all = [Condition::Free, Condition::Pinned, Condition::Load];
    let conditions: Vec<Condition> = if a.only.is_empty() {
        all.to_vec()
    } else {
        all.into_iter().filter(|c| a.only.contains(c)).collect()
    };
    outln!(
        "ratio s/p: serial wall time over parallel (> 1: parallel is faster); the machine's load \
         average before: {}. Pinned, all three columns run one thread: their ratios show the \
         run-to-run noise.",
        loadavg()
    )?;
    outln!()?;
    for c in conditions {
        match c {
            Condition::Free => table(a, repeat, "CPUs free", true)?,
            Condition::PinnedChild => {}
            Condition::Load => {
                let _competitor = Competitor::start()?;
                std::thread::sleep(Duration::from_millis(100));
                table(a, repeat, "beside one CPU-bound process", false)?;
            }
            Condition::Pinned => {
                // this bench again, under taskset: the affinity covers every
                // thread of the process from its start
                let exe = std::env::current_exe().map_err(|e| Failure::new(e.to_string()))?;
                let cpu = if master::coupling::worker::cpus() > 1 {
                    "1"
                } else {
                    "0"
                };
                let status = Command::new("taskset")
                    .args(["-c", cpu])
                    .arg(exe)
                    .args(["bench", "--chains", "--only", "pinned-child"])
                    .args(["--chain-steps", &a.chain_steps.to_string()])
                    .args(["--repeat", &repeat.to_string()])
                    .status();
                match status {
                    Ok(s) if s.success() => {}
                    Ok(s) => return Err(Failure::new(format!("taskset -c {cpu}: {s}"))),
                    Err(e) => {
                        outln!("chains, pinned: not measured (taskset: {e})")?;
                        outln!()?;
                    }
                }
            }
        }
    }
    Ok(())
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

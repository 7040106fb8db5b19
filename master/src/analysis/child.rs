//! The cases of an analysis in child processes: `master sweep` and `master
//! freqresp` run each case as `master __case` ([`serve`]), so a case whose
//! FMU crashes, calls `exit()` or hangs (its own watchdog ends it) becomes
//! a row with that message, while every other case finishes and the table
//! is written.
//!
//! The parent writes the case (its checked layout, with the overrides, in
//! postcard's binary serde format: every f64 bit for bit, NaN included) to
//! the child's stdin and keeps stdin open: closing it asks the
//! child to stop at its next macro step (an interrupted analysis), and a
//! parent that dies closes it too. The child answers with its outcome
//! (postcard again) on stdout; what it says on stderr (a crash report) is the row's
//! status when there is no outcome. Each child has its own process group,
//! so Ctrl-C on the terminal reaches the parent, which stops them all.

use std::collections::HashMap;
use std::io::{Read, Write};
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{ChildStdin, Command, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use super::runs::{RunOutcome, RunPlan, run_one};
use crate::import::FmuSet;
use crate::layout::Layout;
use crate::supervise::Stop;

/// One case, as the child gets it.
#[derive(serde::Serialize, serde::Deserialize)]
struct Request {
    layout: Layout,
    csv: Option<PathBuf>,
    keep: Vec<String>,
    call_limit: Option<Duration>,
    isolate_all: bool,
    /// Threads the case's parallel steps may use (the cases running beside
    /// it have the other CPUs).
    step_threads: usize,
}

/// The running children's stdins, by case.
#[derive(Default)]
pub(super) struct Children {
    stdins: Mutex<HashMap<usize, ChildStdin>>,
    stopping: AtomicBool,
    done: AtomicBool,
}

impl Children {
    /// Run case `k` in a child process of `program`.
    pub(super) fn run(
        &self,
        k: usize,
        plan: &RunPlan,
        fmus: &FmuSet,
        program: &Path,
        step_threads: usize,
    ) -> RunOutcome {
        let started = Instant::now();
        let failed = |error: String| RunOutcome {
            error: Some(error),
            wall: started.elapsed().as_secs_f64(),
            ..RunOutcome::default()
        };
        let request = Request {
            layout: plan.resolved.layout.clone(),
            csv: plan.csv.clone(),
            keep: plan.keep.clone(),
            call_limit: fmus.call_limit,
            isolate_all: fmus.isolate_all,
            step_threads,
        };
        let json = match postcard::to_stdvec(&request) {
            Ok(j) => j,
            Err(e) => return failed(format!("the case cannot be handed over: {e}")),
        };
        let mut child = match Command::new(program)
            .arg("__case")
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .process_group(0)
            .spawn()
        {
            Ok(c) => c,
            Err(e) => return failed(format!("cannot start {}: {e}", program.display())),
        };
        let mut stdin = child.stdin.take().expect("piped");
        let sent = stdin
            .write_all(&(json.len() as u64).to_le_bytes())
            .and_then(|()| stdin.write_all(&json))
            .and_then(|()| stdin.flush());
        if sent.is_ok() {
            let mut map = self.stdins.lock().unwrap_or_else(|e| e.into_inner());
            if !self.stopping.load(Ordering::Acquire) {
                map.insert(k, stdin);
            }
        }
        let mut err = child.stderr.take().expect("piped");
        let stderr = std::thread::spawn(move || {
            let mut s = String::new();
            let _ = err.read_to_string(&mut s);
            s
        });
        let mut out = Vec::new();
        let _ = child.stdout.take().expect("piped").read_to_end(&mut out);
        let status = child.wait();
        self.stdins
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .remove(&k);
        let stderr = stderr.join().unwrap_or_default();
        if let Ok(outcome) = postcard::from_bytes::<RunOutcome>(&out) {
            return outcome;
        }
        // no outcome: the child's own report, or how it ended
        let said: Vec<&str> = stderr
            .lines()
            .map(|l| l.strip_prefix("error: ").unwrap_or(l))
            .filter(|l| !l.trim().is_empty())
            .collect();
        let how = match status {
            Ok(s) if s.signal().is_some() => format!(
                "the case's process was killed by signal {}",
                s.signal().unwrap_or(0)
            ),
            Ok(s) => format!(
                "the case's process ended with status {} and no report (as an FMU that calls \
                 _exit() ends it)",
                s.code().unwrap_or(-1)
            ),
            Err(e) => format!("the case's process is lost: {e}"),
        };
        failed(if said.is_empty() {
            how
        } else {
            said.join("; ")
        })
    }

    /// Close every child's stdin (asking it to stop) once `stop` is
    /// requested; returns when the analysis is done.
    pub(super) fn stop_when(&self, stop: &Stop) {
        while !self.done.load(Ordering::Acquire) {
            if stop.requested() {
                self.stopping.store(true, Ordering::Release);
                self.stdins
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .clear();
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Every case is done.
    pub(super) fn finished(&self) {
        self.done.store(true, Ordering::Release);
    }
}

/// `master __case`: read a case from stdin, run it here, write its
/// outcome to stdout. Stops at the next macro step when stdin closes.
pub fn serve() -> i32 {
    let mut stdin = std::io::stdin();
    let mut len = [0u8; 8];
    if stdin.read_exact(&mut len).is_err() {
        return 2;
    }
    let mut json = vec![0u8; u64::from_le_bytes(len) as usize];
    if stdin.read_exact(&mut json).is_err() {
        return 2;
    }
    let request: Request = match postcard::from_bytes(&json) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: not a case: {e}");
            return 2;
        }
    };
    crate::fmu::guard::install();
    crate::coupling::worker::set_thread_limit(Some(request.step_threads));
    let stop = Stop::never();
    {
        let stop = stop.clone();
        std::thread::spawn(move || {
            let mut byte = [0u8; 1];
            let _ = std::io::stdin().read(&mut byte);
            stop.request(signal_hook::consts::SIGINT);
        });
    }
    let mut fmus = FmuSet::default();
    fmus.call_limit = request.call_limit;
    fmus.isolate_all = request.isolate_all;
    let outcome = match fmus.resolve(&request.layout) {
        Ok(resolved) => {
            let plan = RunPlan {
                resolved,
                csv: request.csv,
                keep: request.keep,
            };
            run_one(&plan, &fmus, Some(stop.flag()), true)
        }
        Err(e) => RunOutcome {
            error: Some(e.to_string()),
            ..RunOutcome::default()
        },
    };
    let Ok(bytes) = postcard::to_stdvec(&outcome) else {
        return 1;
    };
    let mut out = std::io::stdout().lock();
    match out.write_all(&bytes).and_then(|()| out.flush()) {
        Ok(()) => 0,
        Err(_) => 1,
    }
}

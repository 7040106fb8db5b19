//! Stopping by a signal: SIGINT (Ctrl-C), SIGTERM (what `timeout`, CI
//! cancellation and systemd send) and SIGHUP (a closed terminal) all ask
//! the run to stop at the next macro step, with its files complete; the
//! process then exits with 128 + the signal's number (130, 143, 129), as a
//! shell reports a process ended by that signal. A second signal while
//! stopping ends the process at once with the same code, after writing
//! the rows the results file holds in memory (`fmu::guard::shutdown_on`).
//!
//! signal-hook's handlers only store into atomics (async-signal-safe);
//! the run polls the flag once per macro step.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM, SIGXFSZ};

/// The signals that stop a run.
pub const STOP_SIGNALS: [i32; 3] = [SIGINT, SIGTERM, SIGHUP];

/// The stop request of this process.
#[derive(Debug, Clone)]
pub struct Stop {
    flag: Arc<AtomicBool>,
    signal: Arc<AtomicUsize>,
}

impl Stop {
    /// Register the handlers (once per process is enough; each call adds
    /// another set that sets its own flag).
    pub fn install() -> std::io::Result<Stop> {
        let stop = Stop {
            flag: Arc::new(AtomicBool::new(false)),
            signal: Arc::new(AtomicUsize::new(0)),
        };
        for sig in STOP_SIGNALS {
            // order matters: the shutdown fires only if the flag was
            // already set by an earlier signal; it writes the rows the
            // results file holds in memory first
            crate::fmu::guard::shutdown_on(sig, 128 + sig, Arc::clone(&stop.flag))?;
            signal_hook::flag::register_usize(sig, Arc::clone(&stop.signal), sig as usize)?;
            signal_hook::flag::register(sig, Arc::clone(&stop.flag))?;
        }
        // A file size limit (ulimit -f) makes a write fail with EFBIG, an
        // I/O error the CSV writer reports with the rows it kept, instead
        // of SIGXFSZ ending the process mid-row.
        signal_hook::flag::register(SIGXFSZ, Arc::new(AtomicBool::new(false)))?;
        Ok(stop)
    }

    /// A stop request no signal sets (for runs that cannot be stopped).
    pub fn never() -> Stop {
        Stop {
            flag: Arc::new(AtomicBool::new(false)),
            signal: Arc::new(AtomicUsize::new(0)),
        }
    }

    /// The flag a run polls.
    pub fn flag(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.flag)
    }

    /// Ask to stop as if `signal` had come.
    pub fn request(&self, signal: i32) {
        self.signal.store(signal as usize, Ordering::Relaxed);
        self.flag.store(true, Ordering::Release);
    }

    pub fn requested(&self) -> bool {
        self.flag.load(Ordering::Acquire)
    }

    /// The signal that asked to stop, if any.
    pub fn signal(&self) -> Option<i32> {
        match self.signal.load(Ordering::Relaxed) {
            0 if self.requested() => Some(SIGINT),
            0 => None,
            s => Some(s as i32),
        }
    }

    /// The exit status after stopping: 128 + the signal's number.
    pub fn exit_code(&self) -> u8 {
        (128 + self.signal().unwrap_or(SIGINT)) as u8
    }

    /// `SIGTERM` etc., for messages.
    pub fn signal_name(&self) -> &'static str {
        signal_name(self.signal().unwrap_or(SIGINT))
    }
}

/// The name of a stop signal.
pub fn signal_name(sig: i32) -> &'static str {
    match sig {
        SIGINT => "SIGINT (Ctrl-C)",
        SIGTERM => "SIGTERM",
        SIGHUP => "SIGHUP",
        _ => "a signal",
    }
}

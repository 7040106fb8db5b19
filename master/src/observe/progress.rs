//! A progress bar for runs longer than a moment: it appears after half a
//! second of wall time, on a terminal only, and costs one integer compare
//! per step otherwise.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

pub struct Progress {
    bar: Option<ProgressBar>,
    enabled: bool,
    total: u64,
    next: u64,
    stride: u64,
    started: Instant,
}

/// Show the bar once a run has taken this long.
const DELAY: Duration = Duration::from_millis(500);

impl Progress {
    /// A bar over `total` steps; `enabled` false (or stderr not a terminal)
    /// hides it.
    pub fn new(total: u64, enabled: bool) -> Self {
        let stride = (total / 500).max(1);
        Progress {
            bar: None,
            enabled: enabled && std::io::stderr().is_terminal(),
            total,
            next: stride,
            stride,
            started: Instant::now(),
        }
    }

    pub fn hidden() -> Self {
        Progress::new(0, false)
    }

    /// `done` steps are finished.
    #[inline]
    pub fn update(&mut self, done: u64) {
        if done < self.next {
            return;
        }
        self.next = done + self.stride;
        if !self.enabled {
            return;
        }
        if self.bar.is_none() && self.started.elapsed() >= DELAY {
            let bar = ProgressBar::with_draw_target(Some(self.total), ProgressDrawTarget::stderr());
            bar.set_style(
                ProgressStyle::with_template(
                    "{bar:40} {percent:>3}% {msg} [{elapsed_precise} < {eta}]",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            self.bar = Some(bar);
        }
        if let Some(bar) = &self.bar {
            bar.set_position(done);
        }
    }

    pub fn set_message(&self, msg: String) {
        if let Some(bar) = &self.bar {
            bar.set_message(msg);
        }
    }

    pub fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

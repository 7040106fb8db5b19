//! Choosing serial or parallel Jacobi steps while a run goes.
//!
//! Parallel steps pay off only when the other threads get CPUs at once:
//! pinned to one CPU, beside a CPU-bound process or with elements too
//! cheap for the hand-over, they lose. The governor measures both, in the
//! run itself, and uses the faster:
//!
//! - **probe**: blocks of at least [`PROBE_BLOCK`] steps and
//!   [`PROBE_MIN`] s, serial and parallel in turn, [`PROBE_PAIRS`] of
//!   each; a block's cost is its wall time per step (everything between
//!   steps included: coupling, recording). A parallel block whose steps
//!   already cost [`ABORT`] times those of the serial block before it ends
//!   at once (it has lost), so a probe where parallel is hopeless costs
//!   little.
//! - **run** the faster (the median of its blocks; parallel only when it
//!   is at least [`MARGIN`] faster, since it also takes a core from
//!   everyone else), timing blocks of [`WATCH_BLOCK`] steps with one clock
//!   reading each. The next probe comes after [`FIRST_INTERVAL`], doubling
//!   while the choice stays the same up to [`MAX_INTERVAL`] (back to the
//!   first after a change), and at once when [`WATCH_STREAK`] blocks in a
//!   row cost [`DRIFT`] times more (or less) than when the choice was
//!   made: a competing process has started or stopped.
//!
//! Serial and parallel Jacobi steps compute the same numbers (each element
//! steps from the same inputs either way), so switching changes only the
//! speed, never a result.

use std::time::{Duration, Instant};

/// Steps of one probe block, at least, and its wall time, at least, s
/// (blocks of cheap elements are longer, so a timer tick or a preemption
/// weighs less).
pub const PROBE_BLOCK: u32 = 16;
pub const PROBE_MIN: f64 = 250e-6;
/// Serial and parallel blocks of one probe, each.
pub const PROBE_PAIRS: usize = 3;
/// A parallel probe block ends when it took this much more than the
/// serial block before it.
pub const ABORT: f64 = 2.0;
/// Parallel must be this much faster (cost ratio) to be chosen.
pub const MARGIN: f64 = 0.95;
/// Steps between clock readings while running the choice.
pub const WATCH_BLOCK: u32 = 64;
/// Consecutive watch blocks off by [`DRIFT`] that start a probe.
pub const WATCH_STREAK: u32 = 3;
pub const DRIFT: f64 = 1.3;
pub const FIRST_INTERVAL: Duration = Duration::from_millis(20);
pub const MAX_INTERVAL: Duration = Duration::from_secs(2);

/// How Jacobi steps are spread over threads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParallelPolicy {
    /// Measure and use the faster (`parallel="true"`).
    Governed,
    /// Every step in parallel while there are threads for it (tests, and
    /// `master bench --chains` to show what the governor avoids).
    Always,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// Probing: block `k` of `2 * PROBE_PAIRS` (even: serial, odd:
    /// parallel).
    Probe(usize),
    /// Running the choice until `until` (or drift).
    Run,
}

pub struct Governor {
    policy: ParallelPolicy,
    phase: Phase,
    /// The current step runs in parallel.
    parallel: bool,
    /// The choice of the last probe.
    chosen_parallel: bool,
    /// Steps done in the current block, and when it started.
    block_steps: u32,
    block_start: Option<Instant>,
    serial_costs: [f64; PROBE_PAIRS],
    parallel_costs: [f64; PROBE_PAIRS],
    /// Cost per step of the choice when it was made, s.
    chosen_cost: f64,
    streak: u32,
    interval: Duration,
    until: Option<Instant>,
    /// Steps run in parallel, and serially, so far.
    pub parallel_steps: u64,
    pub serial_steps: u64,
    /// Probes so far, and the choice changes.
    pub probes: u64,
    pub switches: u64,
}

fn median(x: &[f64; PROBE_PAIRS]) -> f64 {
    let mut v = *x;
    v.sort_by(f64::total_cmp);
    v[PROBE_PAIRS / 2]
}

impl Governor {
    pub fn new(policy: ParallelPolicy) -> Governor {
        Governor {
            policy,
            phase: Phase::Probe(0),
            parallel: false,
            chosen_parallel: false,
            block_steps: 0,
            block_start: None,
            serial_costs: [0.0; PROBE_PAIRS],
            parallel_costs: [0.0; PROBE_PAIRS],
            chosen_cost: 0.0,
            streak: 0,
            interval: FIRST_INTERVAL,
            until: None,
            parallel_steps: 0,
            serial_steps: 0,
            probes: 0,
            switches: 0,
        }
    }

    pub fn policy(&self) -> ParallelPolicy {
        self.policy
    }

    /// Whether the next step runs in parallel.
    pub fn next_parallel(&mut self) -> bool {
        if self.policy == ParallelPolicy::Always {
            return true;
        }
        if self.block_start.is_none() {
            self.block_start = Some(Instant::now());
            self.block_steps = 0;
        }
        self.parallel = match self.phase {
            Phase::Probe(k) => k % 2 == 1,
            Phase::Run => self.chosen_parallel,
        };
        self.parallel
    }

    /// The next step is the first of a parallel probe block.
    pub fn starts_parallel_probe(&self) -> bool {
        matches!(self.phase, Phase::Probe(k) if k % 2 == 1) && self.block_steps == 0
    }

    /// A step is done (run as [`Self::next_parallel`] said).
    pub fn step_done(&mut self) {
        if self.parallel || self.policy == ParallelPolicy::Always {
            self.parallel_steps += 1;
        } else {
            self.serial_steps += 1;
        }
        if self.policy == ParallelPolicy::Always {
            return;
        }
        self.block_steps += 1;
        match self.phase {
            Phase::Probe(k) => {
                // every step of a probe is timed, so a losing parallel
                // block ends early
                let now = Instant::now();
                let Some(start) = self.block_start else {
                    return;
                };
                let elapsed = (now - start).as_secs_f64();
                let per_step = elapsed / f64::from(self.block_steps);
                let full = self.block_steps >= PROBE_BLOCK && elapsed >= PROBE_MIN;
                let lost = k % 2 == 1
                    && self.block_steps >= 2
                    && per_step > ABORT * self.serial_costs[k / 2];
                if !(full || lost) {
                    return;
                }
                if k % 2 == 0 {
                    self.serial_costs[k / 2] = per_step;
                } else {
                    self.parallel_costs[k / 2] = per_step;
                }
                self.block_start = Some(now);
                self.block_steps = 0;
                if k + 1 < 2 * PROBE_PAIRS {
                    self.phase = Phase::Probe(k + 1);
                } else {
                    self.decide(now);
                }
            }
            Phase::Run => {
                if self.block_steps < WATCH_BLOCK {
                    return;
                }
                let now = Instant::now();
                let Some(start) = self.block_start else {
                    return;
                };
                let per_step = (now - start).as_secs_f64() / f64::from(self.block_steps);
                self.block_start = Some(now);
                self.block_steps = 0;
                let off =
                    per_step > DRIFT * self.chosen_cost || per_step * DRIFT < self.chosen_cost;
                self.streak = if off { self.streak + 1 } else { 0 };
                if self.streak >= WATCH_STREAK || self.until.is_some_and(|u| now >= u) {
                    self.phase = Phase::Probe(0);
                    self.streak = 0;
                }
            }
        }
    }

    fn decide(&mut self, now: Instant) {
        self.probes += 1;
        let serial = median(&self.serial_costs);
        let parallel = median(&self.parallel_costs);
        let choose_parallel = parallel < MARGIN * serial;
        if self.probes > 1 && choose_parallel != self.chosen_parallel {
            self.switches += 1;
            self.interval = FIRST_INTERVAL;
        } else if self.probes > 1 {
            self.interval = (self.interval * 2).min(MAX_INTERVAL);
        }
        self.chosen_parallel = choose_parallel;
        self.chosen_cost = if choose_parallel { parallel } else { serial };
        self.phase = Phase::Run;
        self.until = Some(now + self.interval);
        self.streak = 0;
    }

    /// The costs per step measured by the last probe (serial, parallel), s.
    pub fn last_probe(&self) -> (f64, f64) {
        (median(&self.serial_costs), median(&self.parallel_costs))
    }
}

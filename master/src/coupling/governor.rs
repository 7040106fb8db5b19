//! Choosing serial or parallel Jacobi steps while a run goes.
//!
//! Parallel steps pay off only when the other threads get CPUs at once:
//! pinned to one CPU, beside a CPU-bound process or with elements too
//! cheap for the hand-over, they lose. The governor measures both, in the
//! run itself, and uses the faster:
//!
//! - **probe**: blocks of at least [`PROBE_BLOCK`] steps and
//!   [`PROBE_MIN`] s, serial and parallel in turn, [`PROBE_PAIRS`] of
//!   each, or fewer when the blocks still to come could not change the
//!   choice (two pairs that agree by more than the margin); a block's
//!   cost is its wall time per step (everything between steps included:
//!   coupling, recording). A block's first step is not
//!   counted, and a parallel block counts only once every worker has
//!   taken a step of its own, at most [`WAKE_LIMIT`] after it starts
//!   (workers wake slowly from their block during the serial steps). A
//!   parallel block whose steps already cost [`ABORT`] times those of the
//!   serial block before it ends at once (it has lost); two such blocks
//!   (of serial blocks alike) end the probe, so a probe where parallel is
//!   hopeless costs little.
//! - **run** the faster by the median of its blocks (one stall does not
//!   decide; parallel only when it is at least [`MARGIN`] faster, since it
//!   also takes a core from everyone else), timing blocks of
//!   [`WATCH_BLOCK`] steps with one clock reading each. Parallel steps
//!   that have cost more since the choice than serial ones did at the
//!   probe, over at least [`GIVE_WAY_WINDOW`] (stalls the probe missed,
//!   frequent enough to matter), give way to serial ones at once, until a
//!   probe [`GIVE_WAY_PAUSE`] later (doubling while they keep giving way),
//!   so one long stall does not cost the rest of the parallel period.
//! - **probe again** after [`FIRST_INTERVAL`], doubling while the choice
//!   stays the same up to [`MAX_INTERVAL`] (back to the first after a
//!   change; at least [`PARALLEL_INTERVAL`] while parallel steps run, as
//!   the watch sees what would make them lose), and, when parallel was
//!   chosen, at once when [`WATCH_STREAK`] blocks in a row cost [`DRIFT`]
//!   times more than when the choice was made (a competing process has
//!   started).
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
/// How long a probe block waits for the workers to wake before it counts,
/// at most, s (a thread blocked on a condition variable takes 10-100 us to
/// run again on a virtual machine).
pub const WAKE_LIMIT: f64 = 1e-3;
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
/// Parallel steps give way to serial ones only on their mean over at
/// least this long, s: a single stall (a worker preempted once for a
/// fraction of a millisecond) outweighs a few hundred steps, not tens of
/// milliseconds of them; stalls frequent enough to matter show within it.
pub const GIVE_WAY_WINDOW: f64 = 0.02;
pub const FIRST_INTERVAL: Duration = Duration::from_millis(20);
/// Serial steps after parallel ones gave way, before the next probe:
/// one long stall (the host took a worker's CPU for tens of
/// milliseconds) then costs this much serial running, not the rest of
/// the parallel period. Doubled each time parallel steps give way again
/// before their period ends (stalls that keep coming), up to
/// [`MAX_INTERVAL`].
pub const GIVE_WAY_PAUSE: Duration = Duration::from_millis(50);
/// The least time to the next probe while parallel steps run: what would
/// make serial ones better (a competing process, stalls) makes parallel
/// ones dearer, which the watch sees at once.
pub const PARALLEL_INTERVAL: Duration = Duration::from_millis(250);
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
    /// Steps done in the current block, and when it started; whether its
    /// first (uncounted) step is done, in a probe.
    warmed: bool,
    block_steps: u32,
    block_start: Option<Instant>,
    serial_costs: [f64; PROBE_PAIRS],
    parallel_costs: [f64; PROBE_PAIRS],
    /// The pairs of blocks the last probe ran before its choice was
    /// certain.
    probe_pairs: usize,
    /// Cost per step of the choice when it was made, and of serial steps
    /// at the last probe, s.
    chosen_cost: f64,
    serial_cost: f64,
    /// Since the choice: time and steps (parallel chosen).
    run_time: f64,
    run_steps: u64,
    streak: u32,
    /// Parallel steps gave way to serial ones since the last probe.
    gave_way: bool,
    /// The serial steps after the next give-way ([`GIVE_WAY_PAUSE`]).
    pause: Duration,
    interval: Duration,
    until: Option<Instant>,
    /// Steps run in parallel, and serially, so far.
    pub parallel_steps: u64,
    pub serial_steps: u64,
    /// Probes so far, and the choice changes.
    pub probes: u64,
    pub switches: u64,
}

/// The median cost per step of a probe's blocks: one block with a stall
/// (a worker preempted by another process) or a preemption of the main
/// thread does not decide; stalls frequent enough to matter show in the
/// mean of the run that follows, which then gives way to serial steps.
/// Of the blocks measured so far when a probe ends early (the middle
/// two's mean for an even count).
fn median(x: &[f64]) -> f64 {
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The least and the greatest value the median of all [`PROBE_PAIRS`]
/// blocks can take, whatever the blocks still to come measure, given
/// those measured so far (`x`, at least one).
fn median_bounds(x: &[f64]) -> (f64, f64) {
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    let (middle, unknown) = (PROBE_PAIRS / 2, PROBE_PAIRS - v.len());
    let low = middle
        .checked_sub(unknown)
        .map_or(f64::NEG_INFINITY, |i| v[i]);
    let high = v.get(middle).copied().unwrap_or(f64::INFINITY);
    (low, high)
}

/// After `pairs` pairs of blocks, whether the probe's choice is already
/// the one all its pairs would make: the blocks to come cannot move
/// the medians across the margin, so they are not run (their serial
/// blocks are what a probe costs when parallel steps win).
fn decided(serial: &[f64], parallel: &[f64]) -> bool {
    let (serial_low, serial_high) = median_bounds(serial);
    let (parallel_low, parallel_high) = median_bounds(parallel);
    parallel_high < MARGIN * serial_low || parallel_low >= MARGIN * serial_high
}

impl Governor {
    pub fn new(policy: ParallelPolicy) -> Governor {
        Governor {
            policy,
            phase: Phase::Probe(0),
            parallel: false,
            chosen_parallel: false,
            warmed: false,
            block_steps: 0,
            block_start: None,
            serial_costs: [0.0; PROBE_PAIRS],
            parallel_costs: [0.0; PROBE_PAIRS],
            probe_pairs: 0,
            chosen_cost: 0.0,
            serial_cost: 0.0,
            run_time: 0.0,
            run_steps: 0,
            streak: 0,
            gave_way: false,
            pause: GIVE_WAY_PAUSE,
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
        self.next_parallel_at(Instant::now)
    }

    /// A step is done (run as [`Self::next_parallel`] said).
    pub fn step_done(&mut self) {
        self.step_done_at(Instant::now, true);
    }

    /// A parallel step is done; `running`: every worker has taken a step
    /// of its own since the run of parallel steps began (until then, and
    /// at most [`WAKE_LIMIT`], a probe block does not count: the workers
    /// are waking from their block during the serial steps, and the main
    /// thread takes their steps meanwhile).
    pub fn parallel_step_done(&mut self, running: bool) {
        self.step_done_at(Instant::now, running);
    }

    /// [`Self::next_parallel`] with the clock given (the tests' own).
    fn next_parallel_at(&mut self, clock: impl Fn() -> Instant) -> bool {
        if self.policy == ParallelPolicy::Always {
            return true;
        }
        if self.block_start.is_none() {
            self.block_start = Some(clock());
            self.block_steps = 0;
        }
        self.parallel = match self.phase {
            Phase::Probe(k) => k % 2 == 1,
            Phase::Run => self.chosen_parallel,
        };
        self.parallel
    }

    fn step_done_at(&mut self, clock: impl Fn() -> Instant, running: bool) {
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
                let now = clock();
                if !self.warmed {
                    // a block's first steps are not counted: they wake the
                    // workers (blocked during a serial block), a cost paid
                    // once per switch, not per step; a worker that has not
                    // come within WAKE_LIMIT has no CPU, which counts
                    let waking = self
                        .block_start
                        .is_some_and(|s| (now - s).as_secs_f64() < WAKE_LIMIT);
                    if !running && waking {
                        return;
                    }
                    self.warmed = true;
                    self.block_start = Some(now);
                    self.block_steps = 0;
                    return;
                }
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
                self.warmed = false;
                let pairs = k / 2 + 1; // with this block's, if it ends a pair
                let done = k % 2 == 1
                    && (pairs == PROBE_PAIRS
                        || decided(&self.serial_costs[..pairs], &self.parallel_costs[..pairs]));
                if done {
                    self.decide(now, pairs);
                } else {
                    self.phase = Phase::Probe(k + 1);
                }
            }
            Phase::Run => {
                if self.block_steps < WATCH_BLOCK {
                    return;
                }
                let now = clock();
                let Some(start) = self.block_start else {
                    return;
                };
                let elapsed = (now - start).as_secs_f64();
                let per_step = elapsed / f64::from(self.block_steps);
                self.run_time += elapsed;
                self.run_steps += u64::from(self.block_steps);
                self.block_start = Some(now);
                self.block_steps = 0;
                if self.chosen_parallel
                    && self.run_steps >= u64::from(4 * WATCH_BLOCK)
                    && self.run_time >= GIVE_WAY_WINDOW
                    && self.run_time > self.serial_cost * self.run_steps as f64
                {
                    // parallel steps have cost more than serial ones would
                    // since the choice (stalls the probe did not see): serial
                    // until the next probe
                    self.chosen_parallel = false;
                    self.chosen_cost = self.serial_cost;
                    self.switches += 1;
                    self.streak = 0;
                    // and the probes that would choose parallel again come
                    // less often, as when serial won
                    self.gave_way = true;
                    // the next probe after a pause, not at the end of the
                    // parallel period: a stall that came once is gone then
                    let soon = now + self.pause;
                    self.until = Some(self.until.map_or(soon, |u| u.min(soon)));
                    self.pause = (self.pause * 2).min(MAX_INTERVAL);
                    return;
                }
                // parallel steps that got dearer: a competing process has
                // started (serial steps that change cost do not tell that
                // parallel ones would be better: the periodic probe finds
                // CPUs that came free)
                let off = self.chosen_parallel && per_step > DRIFT * self.chosen_cost;
                self.streak = if off { self.streak + 1 } else { 0 };
                if self.streak >= WATCH_STREAK || self.until.is_some_and(|u| now >= u) {
                    self.phase = Phase::Probe(0);
                    self.warmed = false;
                    self.streak = 0;
                }
            }
        }
    }

    /// The probe's choice from its first `pairs` pairs of blocks.
    fn decide(&mut self, now: Instant, pairs: usize) {
        self.probes += 1;
        self.probe_pairs = pairs;
        if self.chosen_parallel && !self.gave_way {
            // parallel steps ran their whole period: stalls, if any, went
            self.pause = GIVE_WAY_PAUSE;
        }
        let serial = median(&self.serial_costs[..pairs]);
        let parallel = median(&self.parallel_costs[..pairs]);
        let choose_parallel = parallel < MARGIN * serial;
        let changed = self.probes > 1 && choose_parallel != self.chosen_parallel;
        if changed && !(self.gave_way && choose_parallel) {
            self.switches += 1;
            self.interval = FIRST_INTERVAL;
        } else if self.probes > 1 {
            self.interval = (self.interval * 2).min(MAX_INTERVAL);
        }
        self.gave_way = false;
        self.chosen_parallel = choose_parallel;
        self.chosen_cost = if choose_parallel { parallel } else { serial };
        self.serial_cost = serial;
        self.run_time = 0.0;
        self.run_steps = 0;
        self.phase = Phase::Run;
        let wait = if choose_parallel {
            self.interval.max(PARALLEL_INTERVAL)
        } else {
            self.interval
        };
        self.until = Some(now + wait);
        self.streak = 0;
    }

    /// The costs per step measured by the last probe (serial, parallel), s.
    pub fn last_probe(&self) -> (f64, f64) {
        let pairs = self.probe_pairs.max(1);
        (
            median(&self.serial_costs[..pairs]),
            median(&self.parallel_costs[..pairs]),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run of `steps` steps on a made-up clock: a serial step costs
    /// `serial` us, a parallel one `parallel(k)` us (k the step). Returns
    /// the run's time, us, and the share of the steps run in parallel.
    fn simulate(steps: u64, serial: f64, parallel: impl Fn(u64) -> f64) -> (f64, f64) {
        simulate_waking(steps, serial, |k, _| (parallel(k), true))
    }

    /// [`simulate`] with the parallel steps' cost and whether the workers
    /// run from `parallel(k, n)`, `n` the parallel steps since the last
    /// serial one.
    fn simulate_waking(
        steps: u64,
        serial: f64,
        parallel: impl Fn(u64, u64) -> (f64, bool),
    ) -> (f64, f64) {
        let start = Instant::now();
        let mut t = 0.0f64;
        let mut since = 0;
        let mut g = Governor::new(ParallelPolicy::Governed);
        for k in 0..steps {
            let now = || start + Duration::from_secs_f64(t * 1e-6);
            let p = g.next_parallel_at(now);
            let running = if p {
                let (cost, running) = parallel(k, since);
                t += cost;
                since += 1;
                running
            } else {
                t += serial;
                since = 0;
                true
            };
            let now = || start + Duration::from_secs_f64(t * 1e-6);
            g.step_done_at(now, running);
        }
        (t, g.parallel_steps as f64 / steps as f64)
    }

    /// Workers blocked during serial steps wake slowly: the first 20
    /// parallel steps after serial ones cost 10 us (the main thread takes
    /// the workers' lanes and wakes them), then 2.2 us. Counting those
    /// steps, a probe would find parallel steps no faster than serial ones
    /// (4 us) and stay serial; waiting for the workers, it runs parallel.
    #[test]
    fn a_probe_waits_for_the_workers_to_wake() {
        let waking = |_, since| {
            if since < 20 {
                (10.0, false)
            } else {
                (2.2, true)
            }
        };
        let (t, share) = simulate_waking(400_000, 4.0, waking);
        let serial = 4.0 * 400_000.0;
        eprintln!(
            "waking workers: {:.3} of serial, {:.0} % parallel",
            t / serial,
            100.0 * share
        );
        assert!(
            share > 0.9 && t < 0.6 * serial,
            "{:.0} % parallel",
            100.0 * share
        );
        // the same costs with the workers said to run at once: serial
        let (_, blind) = simulate_waking(400_000, 4.0, |k, since| (waking(k, since).0, true));
        assert!(blind < 0.1, "{:.0} % parallel", 100.0 * blind);
    }

    /// A probe that ends after two pairs of blocks makes the choice that
    /// all three would have made, whatever the third pair measures
    /// (costs drawn at random over two orders of magnitude, each third
    /// pair tried from far below to far above the first two); and it
    /// does end early when both pairs agree by more than the margin.
    #[test]
    fn a_probe_ends_only_when_its_choice_is_certain() {
        // splitmix64: `noise` of consecutive k is nearly a lattice
        let draw = |k: u64| {
            let mut z = k.wrapping_add(1).wrapping_mul(0x9e37_79b9_7f4a_7c15);
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        };
        let cost = |k: u64| 0.1 * 100f64.powf(draw(k));
        let mut early = 0;
        for trial in 0..20_000u64 {
            let s = [cost(4 * trial), cost(4 * trial + 1)];
            let p = [cost(4 * trial + 2), cost(4 * trial + 3)];
            if !decided(&s, &p) {
                continue;
            }
            early += 1;
            let choice = median(&p) < MARGIN * median(&s);
            for third_s in [0.0, 0.05, 0.5, 1.0, 5.0, 20.0, f64::MAX] {
                for third_p in [0.0, 0.05, 0.5, 1.0, 5.0, 20.0, f64::MAX] {
                    let full_s = [s[0], s[1], third_s];
                    let full_p = [p[0], p[1], third_p];
                    assert_eq!(
                        median(&full_p) < MARGIN * median(&full_s),
                        choice,
                        "serial {full_s:?}, parallel {full_p:?}"
                    );
                }
            }
        }
        assert!(early > 5_000, "only {early} of 20000 probes decided early");
        // free cores: parallel blocks at half the serial ones' cost
        assert!(decided(&[4.0, 4.1], &[2.2, 2.3]));
        // one pair each way: the third decides
        assert!(!decided(&[4.0, 4.0], &[2.2, 4.5]));
    }

    /// A deterministic "random" number in [0, 1) for step `k`.
    fn noise(k: u64) -> f64 {
        let x = k
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (x >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The governor's choices, on a made-up clock (no timing of this
    /// machine: these are its rules against cost models). The bound asked
    /// of parallel runs: never more than 10 % slower than the better of
    /// serial and every-step-parallel, in each model (for a load that
    /// leaves: than serial, the free cores being found at a later probe);
    /// and with parallel faster, most steps parallel.
    #[test]
    fn the_governor_runs_the_faster_and_loses_little() {
        let steps = 400_000; // 4 us a step: 1.6 s, several probe intervals
        let serial = 4.0;
        let best = |p: &dyn Fn(u64) -> f64| {
            let all: f64 = (0..steps).map(p).sum();
            all.min(serial * steps as f64)
        };
        type Model = Box<dyn Fn(u64) -> f64>;
        let models: Vec<(&str, Model)> = vec![
            // two free cores: parallel 1.8x faster
            ("free", Box::new(|_| 2.2)),
            // a competitor on the other core: parallel 3x slower
            ("beside a competitor", Box::new(|_| 12.0)),
            // the worker is preempted now and then: 1 step in 300 stalls
            // 3 ms (the scheduler's slice), else fast
            (
                "stalls",
                Box::new(|k| if noise(k) < 1.0 / 300.0 { 3000.0 } else { 2.2 }),
            ),
            // one stall of 700 us just after the first probe's choice:
            // parallel steps go on (a stall that rare costs less than
            // serial steps would)
            (
                "one stall",
                Box::new(|k| if k == 600 { 700.0 } else { 2.2 }),
            ),
            // one stall of 30 ms (the host took the worker's CPU for a
            // while) soon after the first probe's choice: it makes the
            // parallel steps give way, and the next probe, soon after,
            // finds them fast again
            (
                "one long stall",
                Box::new(|k| if k == 600 { 30_000.0 } else { 2.2 }),
            ),
            // a stall of 30 ms every 25 000 steps (55 ms of them): a host
            // that keeps taking the worker's CPU for a while; parallel
            // steps still win on average (3.4 us against 4)
            (
                "long stalls that keep coming",
                Box::new(|k| if k % 25_000 == 600 { 30_000.0 } else { 2.2 }),
            ),
            // free for the first half, a competitor in the second
            (
                "load arrives",
                Box::new(move |k| if k < steps / 2 { 2.2 } else { 12.0 }),
            ),
            // the other way round
            (
                "load leaves",
                Box::new(move |k| if k < steps / 2 { 12.0 } else { 2.2 }),
            ),
            // noisy: each parallel step 1.5-6.5 us (no better on average)
            ("noisy", Box::new(|k| 1.5 + 5.0 * noise(k))),
        ];
        for (name, cost) in &models {
            let (t, share) = simulate(steps, serial, cost);
            let b = best(cost.as_ref());
            let b = match *name {
                // the better way in each half: parallel gives way at once
                "load arrives" => (2.2 + serial) * (steps / 2) as f64,
                // free cores are found at the next probe, up to
                // MAX_INTERVAL later: against serial
                "load leaves" => {
                    assert!(share > 0.2, "load leaves: {:.0} % parallel", 100.0 * share);
                    serial * steps as f64 / 1.1
                }
                _ => b,
            };
            let serial_total = serial * steps as f64;
            eprintln!(
                "{name}: {:.3} of serial, {:.3} of the best, {:.0} % of the steps parallel",
                t / serial_total,
                t / b,
                100.0 * share
            );
            assert!(
                t <= 1.10 * b,
                "{name}: {t:.0} us against {b:.0} us at best ({:.1} % more), {:.0} % parallel",
                100.0 * (t / b - 1.0),
                100.0 * share
            );
            if *name == "free" || *name == "one stall" || *name == "one long stall" {
                assert!(share > 0.9, "{name}: only {:.0} % parallel", 100.0 * share);
            }
            if *name == "beside a competitor" {
                assert!(share < 0.05, "competitor: {:.0} % parallel", 100.0 * share);
            }
        }
    }
}

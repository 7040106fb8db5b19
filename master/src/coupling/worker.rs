//! The threads of parallel Jacobi steps: a pool of workers beside the
//! thread that runs the system, each serving one lane (`lane.rs`), and
//! how many threads a process may use.
//!
//! While a run of parallel steps goes on, every lane holds its elements;
//! lane 0 is the main thread's, the others have a worker each. A lane may
//! take step `k` once the main thread has allowed it (`go`) and every lane
//! has published its outputs of step `k - 1` without a failure or a stop
//! request. The main thread allows step `k + 1` as soon as its own lane
//! has done step `k` and it knows the run goes on in parallel, so a
//! worker starts the next step the moment the last outputs it needs reach
//! its core. Between runs of parallel steps (serial steps, recording, the
//! end) the main thread takes the lanes back ([`Pool::settle`]).
//!
//! Whoever claims a worker's lane step runs it: its worker, or the main
//! thread when its own lane is done and a worker has not claimed its step
//! within [`STEAL_AFTER`] (a worker whose CPU is taken costs that step
//! little). Lane 0 only the main thread runs: the pool holds it, with no
//! lock or claim, and the main thread's stores on the path of a step
//! (lane 0's progress, the allowance of the next step) are plain, with the
//! one fence the wake needs placed where it waits for the workers anyway
//! (a locked instruction or a fence waits for every earlier store to take
//! its line from the core that last read it: a crossing each).
//! The main thread touches no line a worker writes every step but the
//! worker's progress, so a worker's step never waits for a line to come
//! back (a crossing between the cores costs ~0.1-0.4 us here, as the host places them).
//!
//! Waiting is a short spin (a worker: twice its last step's time, up to
//! [`SPIN`]; the main thread [`SPIN_ONLY`]), then spinning with the CPU
//! yielded between looks up to [`SPIN`] (a thread the scheduler put on the
//! same CPU, as it places a woken thread beside its waker, runs at once),
//! then a block on a condition variable, so a worker costs nothing while
//! the steps are serial, the run records or has ended. Whoever moves a
//! counter wakes those blocked (a flag says who is; no system call
//! otherwise).
//!
//! A worker exits when the system that owns the pool is dropped; a worker
//! that panics marks its lane dead and the step fails with an error.

use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crossbeam_utils::CachePadded;

use super::algorithm::{StepError, StopRequest};
use super::lane::{Boards, Lane, LaneOutcome, ROW_RANK, Rank};
use crate::slave::SlaveError;

/// How long a waiting thread spins before it blocks.
pub const SPIN: Duration = Duration::from_micros(50);
/// Within [`SPIN`], how long it only spins; then it yields its CPU
/// between looks.
pub const SPIN_ONLY: Duration = Duration::from_micros(10);
/// How long the main thread, its own lane's step done, waits for a worker
/// to claim its step before it runs that step itself. Longer than a
/// worker on a free core takes to see a step is ready (< 1 us here),
/// short beside a step (~1-2 us) and a worker woken from its block
/// (10-100 us).
const STEAL_AFTER: Duration = Duration::from_micros(2);

/// The most threads parallel steps may use in this process (0: no limit
/// beyond the CPUs). Set by the analyses, whose cases already fill the
/// cores ([`set_thread_limit`]).
static THREAD_LIMIT: AtomicUsize = AtomicUsize::new(0);

/// Limit the threads of parallel steps in this process (`None`: only the
/// CPUs this process may use). Returns the previous limit.
pub fn set_thread_limit(limit: Option<usize>) -> Option<usize> {
    let old = THREAD_LIMIT.swap(limit.map_or(0, |n| n.max(1)), Ordering::Relaxed);
    (old != 0).then_some(old)
}

/// The CPUs this process may run on: its affinity mask and cgroup quota
/// (`taskset -c 1` gives 1), as `std::thread::available_parallelism` reads
/// them.
pub fn cpus() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The threads a parallel step may use here: the CPUs, within the
/// process's limit.
pub fn threads_available() -> usize {
    match THREAD_LIMIT.load(Ordering::Relaxed) {
        0 => cpus(),
        limit => cpus().min(limit),
    }
}

/// The threads parallel steps of `elements` elements take: one per
/// element, up to [`threads_available`].
pub fn step_threads(elements: usize) -> usize {
    threads_available().min(elements)
}

/// A lane's last step went through.
const OK: u32 = 0;
/// It failed or an element asked to stop: no lane takes the next step.
const HALTED: u32 = 1;
/// Its worker died.
const DEAD: u32 = 2;

/// What others read of a lane each step, in one cache line: how far it
/// is, and in lane 0's (the main thread's) also the steps allowed and
/// what they are, so a worker finds all it needs to start a step in the
/// one line the main thread last wrote.
#[repr(C)]
#[derive(Default)]
struct Hot {
    /// Steps done (their outputs on the board).
    done: AtomicU64,
    /// Lane 0's: steps allowed so far.
    go: AtomicU64,
    /// How the last done step ended ([`OK`], [`HALTED`], [`DEAD`]).
    status: AtomicU32,
    /// Lane 0's: steps `k` (even, odd) are from `t` by `h`, with `weight`,
    /// and end at a row or not.
    weight: [AtomicU32; 2],
    row: [AtomicBool; 2],
    t: [AtomicU64; 2],
    h: [AtomicU64; 2],
}

/// One lane as the threads share it.
struct LaneSlot {
    hot: CachePadded<Hot>,
    cold: CachePadded<Cold>,
    sleep: CachePadded<Sleep>,
}

/// What only the lane's stepper touches each step.
struct Cold {
    lane: Mutex<Lane>,
    /// Steps claimed (being run or done).
    claimed: AtomicU64,
    /// Its worker has taken a step since the lanes were lent.
    running: AtomicBool,
}

/// How a worker blocks. Apart from the lines written every step: whoever
/// moves a counter reads `blocked` then, and a line the other core wrote
/// last costs a crossing (~0.1-0.4 us here) on the path to the next step.
struct Sleep {
    /// Its worker is blocked on `wake`.
    blocked: AtomicBool,
    lock: Mutex<()>,
    wake: Condvar,
}

impl Sleep {
    fn new() -> Sleep {
        Sleep {
            blocked: AtomicBool::new(false),
            lock: Mutex::new(()),
            wake: Condvar::new(),
        }
    }
}

/// Whom a worker's lane step wakes when it is done (lane 0's wakes with
/// the allowance of the next step, [`Shared::run_own`]).
#[derive(Clone, Copy)]
enum Wake {
    /// All but the lane's own worker (which ran it).
    Others,
    /// Everyone: the main thread ran a worker's step, and that worker now
    /// waits for the next.
    All,
}

/// What a step is: from `t` by `h`, timed with `weight` (see
/// [`ElementRt::exchange_and_step`](super::element::ElementRt)); `row`: a
/// recorded row follows it, so the lanes read their elements' recorded
/// values after it.
#[derive(Debug, Clone, Copy)]
pub struct StepOrder {
    pub t: f64,
    pub h: f64,
    pub weight: u32,
    pub row: bool,
}

/// What the main thread and the workers share.
struct Shared {
    lanes: Vec<LaneSlot>,
    boards: Boards,
    /// How the main thread blocks.
    main_sleep: CachePadded<Sleep>,
    exit: AtomicBool,
}

fn relock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl Shared {
    /// Every lane may take step `k`: allowed, and every lane has done step
    /// `k - 1` without a halt (a lane already past it went through it).
    fn ready(&self, k: u64) -> bool {
        self.head().go.load(Ordering::SeqCst) > k
            && self.lanes.iter().all(|l| {
                // done before status: the status read is then that of
                // step done - 1 or a later one
                let done = l.hot.done.load(Ordering::SeqCst);
                let status = l.hot.status.load(Ordering::SeqCst);
                status != DEAD && (done > k || (done == k && status == OK))
            })
    }

    /// Lane 0's line: the steps allowed and what they are.
    fn head(&self) -> &Hot {
        &self.lanes[0].hot
    }

    fn order(&self, k: u64) -> StepOrder {
        let (o, i) = (self.head(), (k % 2) as usize);
        StepOrder {
            t: f64::from_bits(o.t[i].load(Ordering::Relaxed)),
            h: f64::from_bits(o.h[i].load(Ordering::Relaxed)),
            weight: o.weight[i].load(Ordering::Relaxed),
            row: o.row[i].load(Ordering::Relaxed),
        }
    }

    /// Allow step `k`, which is `order`, without waking anyone: the
    /// caller wakes ([`Shared::wake_all`]) when it next waits.
    ///
    /// The stores are plain (x86 keeps stores in order, so a worker that
    /// sees `go` sees the order and lane 0's outputs): a fence here would
    /// wait for each of them to take its line from the worker's cache,
    /// which spins on it, a crossing (~0.06-0.2 us here) on the path of
    /// every step. The fence the wake needs comes where the main thread
    /// waits for the workers anyway.
    fn allow_quietly(&self, k: u64, order: StepOrder) {
        let (o, i) = (self.head(), (k % 2) as usize);
        o.t[i].store(order.t.to_bits(), Ordering::Relaxed);
        o.h[i].store(order.h.to_bits(), Ordering::Relaxed);
        o.weight[i].store(order.weight, Ordering::Relaxed);
        o.row[i].store(order.row, Ordering::Relaxed);
        o.go.store(k + 1, Ordering::Release);
    }

    /// Allow step `k`, which is `order`, and wake whoever is blocked.
    fn allow(&self, k: u64, order: StepOrder) {
        self.allow_quietly(k, order);
        self.wake_all(usize::MAX);
    }

    /// Lane 0's step `k` (the main thread's own lane, which no other
    /// thread runs, so it needs neither a claim nor a lock), then its
    /// progress for the others, stored as [`Shared::allow_quietly`]
    /// stores: the wake comes with the allowance of the next step.
    fn run_own(&self, lane: &mut Lane, k: u64) {
        lane.step(&self.boards, k, self.order(k));
        let status = match lane.outcome {
            Some(LaneOutcome::Done) => OK,
            _ => HALTED,
        };
        let hot = self.head();
        hot.status.store(status, Ordering::Release);
        hot.done.store(k + 1, Ordering::Release);
    }

    /// Claim step `k` of lane `j` and run it; then wake whoever waits for
    /// it ([`Wake`]).
    fn try_run(&self, j: usize, k: u64, wake: Wake) -> bool {
        let slot = &self.lanes[j];
        // a look first: the exchange takes the line from the core that
        // claimed the step, which then waits for it back
        if slot.cold.claimed.load(Ordering::SeqCst) != k
            || slot
                .cold
                .claimed
                .compare_exchange(k, k + 1, Ordering::SeqCst, Ordering::SeqCst)
                .is_err()
        {
            return false;
        }
        let order = self.order(k);
        let status = {
            let mut lane = relock(&slot.cold.lane);
            lane.step(&self.boards, k, order);
            match lane.outcome {
                Some(LaneOutcome::Done) => OK,
                _ => HALTED,
            }
        };
        slot.hot.status.store(status, Ordering::SeqCst);
        slot.hot.done.store(k + 1, Ordering::SeqCst);
        match wake {
            Wake::Others => self.wake_all(j),
            Wake::All => self.wake_all(usize::MAX),
        }
        true
    }

    /// The main thread waits until `done()` (see [`wait`]).
    fn main_wait(&self, done: impl Fn() -> bool) {
        wait(
            done,
            SPIN_ONLY,
            &self.main_sleep.blocked,
            &self.main_sleep.lock,
            &self.main_sleep.wake,
        );
    }

    /// Wake whoever is blocked (but lane `except`'s worker). A fence
    /// first: a thread about to block sets its flag, then looks once more
    /// at what it waits for, so one of the two sees the other's store.
    fn wake_all(&self, except: usize) {
        std::sync::atomic::fence(Ordering::SeqCst);
        for (i, l) in self.lanes.iter().enumerate() {
            if i != except && l.sleep.blocked.load(Ordering::SeqCst) {
                let _guard = relock(&l.sleep.lock);
                l.sleep.wake.notify_one();
            }
        }
        if self.main_sleep.blocked.load(Ordering::SeqCst) {
            let _guard = relock(&self.main_sleep.lock);
            self.main_sleep.wake.notify_one();
        }
    }
}

/// Spin for `spin_only`, then yielding up to [`SPIN`] (at least
/// `spin_only`), then block on `cv` (with `blocked` set), until `done()`.
fn wait(
    done: impl Fn() -> bool,
    spin_only: Duration,
    blocked: &AtomicBool,
    lock: &Mutex<()>,
    cv: &Condvar,
) {
    let spin = SPIN.max(spin_only);
    let start = Instant::now();
    let mut spins = 0u32;
    let mut yielding = false;
    loop {
        if done() {
            return;
        }
        spins += 1;
        if yielding {
            // the other thread may be waiting for this CPU (both on
            // one, as the scheduler places a woken thread beside its
            // waker): let it run
            std::thread::yield_now();
            if spins.is_multiple_of(8) && start.elapsed() > spin {
                break;
            }
        } else if spins.is_multiple_of(64) && start.elapsed() > spin_only {
            yielding = true;
        } else {
            std::hint::spin_loop();
        }
    }
    let mut guard = relock(lock);
    blocked.store(true, Ordering::SeqCst);
    while !done() {
        guard = cv.wait(guard).unwrap_or_else(|e| e.into_inner());
    }
    blocked.store(false, Ordering::SeqCst);
}

/// Marks the lane dead if its worker unwinds (so nobody waits for it
/// forever).
struct DeathNotice<'a>(&'a Shared, usize);

impl Drop for DeathNotice<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            let slot = &self.0.lanes[self.1];
            slot.hot.status.store(DEAD, Ordering::SeqCst);
            slot.hot.done.store(u64::MAX, Ordering::SeqCst);
            self.0.wake_all(self.1);
        }
    }
}

fn work(shared: &Shared, j: usize) {
    let _notice = DeathNotice(shared, j);
    let (slot, sleep) = (&shared.lanes[j].cold, &shared.lanes[j].sleep);
    // the next step comes about as long after the last as that one took
    // (the other lanes step meanwhile): spin that long, twice over,
    // before yielding the CPU
    let mut spin_only = SPIN_ONLY;
    loop {
        let exit = || shared.exit.load(Ordering::Relaxed);
        // the step found ready (claimed then, by this worker or, if it is
        // late, by the main thread)
        let ready = std::cell::Cell::new(None);
        wait(
            || {
                let k = slot.claimed.load(Ordering::SeqCst);
                let go = shared.ready(k);
                ready.set(go.then_some(k));
                go || exit()
            },
            spin_only,
            &sleep.blocked,
            &sleep.lock,
            &sleep.wake,
        );
        if exit() {
            return;
        }
        let Some(k) = ready.get() else { continue };
        // the step's time on every 16th (a clock read is ~30 ns here)
        let started = k.is_multiple_of(16).then(Instant::now);
        if shared.try_run(j, k, Wake::Others) {
            if !slot.running.load(Ordering::Relaxed) {
                slot.running.store(true, Ordering::Relaxed);
            }
            if let Some(started) = started {
                spin_only = (started.elapsed() * 2).clamp(SPIN_ONLY, SPIN);
            }
        }
    }
}

/// A halted lane's failure; its stop request goes into `step`.
fn outcome(lane: &mut Lane, step: &mut PoolStep) -> Option<(Rank, StepError)> {
    match lane.outcome.take() {
        Some(LaneOutcome::Stopped(st)) => {
            StopRequest::keep_earliest(&mut step.stop, st.element, st.time);
            None
        }
        Some(LaneOutcome::Failed(rank, error)) => Some((rank, error)),
        _ => None,
    }
}

/// The worker threads of one system and the lanes they serve.
pub struct Pool {
    shared: Arc<Shared>,
    threads: Vec<JoinHandle<()>>,
    /// The next step's number (the board's set is its parity).
    next: u64,
    /// The lanes hold the elements.
    lent: bool,
    /// Every worker has taken a step of its own since the lend.
    running: bool,
    /// Runs of parallel steps so far (lends).
    lends: u64,
    /// Lane 0, the main thread's, while the lanes are lent (only the main
    /// thread runs it; its slot's `cold.lane` stays empty).
    own: Lane,
}

/// What one parallel step gave.
#[derive(Default)]
pub struct PoolStep {
    /// The failure a serial step would have met first.
    pub error: Option<StepError>,
    /// The earliest stop request (FMI 2.0).
    pub stop: Option<StopRequest>,
    /// The failure is one of the row after the step (its recorded values),
    /// which the record then meets again.
    pub row_failed: bool,
}

impl Pool {
    /// Start up to `workers` threads (fewer if the system will not start
    /// more) for a system whose elements have the coupling outputs and
    /// recorded values of `boards`.
    pub(super) fn start(workers: usize, boards: Boards) -> Pool {
        let lane = || LaneSlot {
            hot: CachePadded::new(Hot::default()),
            cold: CachePadded::new(Cold {
                lane: Mutex::new(Lane::default()),
                claimed: AtomicU64::new(0),
                running: AtomicBool::new(false),
            }),
            sleep: CachePadded::new(Sleep::new()),
        };
        let shared = Arc::new(Shared {
            lanes: (0..=workers).map(|_| lane()).collect(),
            boards,
            main_sleep: CachePadded::new(Sleep::new()),
            exit: AtomicBool::new(false),
        });
        let mut threads = Vec::with_capacity(workers);
        for j in 1..=workers {
            let s = Arc::clone(&shared);
            match std::thread::Builder::new()
                .name(format!("jacobi-worker-{j}"))
                .spawn(move || work(&s, j))
            {
                Ok(t) => threads.push(t),
                Err(_) => break,
            }
        }
        // a lane whose thread did not start is stepped by the main thread
        // (it takes every step no worker has claimed)
        Pool {
            shared,
            threads,
            next: 0,
            lent: false,
            running: false,
            lends: 0,
            own: Lane::default(),
        }
    }

    /// The threads of a step: the workers and the main thread.
    pub fn threads(&self) -> usize {
        self.shared.lanes.len()
    }

    /// Runs of parallel steps so far: the times the lanes were handed the
    /// elements.
    pub fn lends(&self) -> u64 {
        self.lends
    }

    /// The lanes hold the elements (a run of parallel steps is on).
    pub fn lent(&self) -> bool {
        self.lent
    }

    /// Hand `lanes` (one per thread, lane 0 the main thread's) their
    /// elements and allow the first step, `order`.
    pub(super) fn lend(&mut self, lanes: Vec<Lane>, order: StepOrder) {
        debug_assert!(!self.lent && lanes.len() == self.threads());
        let parity = (self.next % 2) as usize;
        for (j, (slot, lane)) in self.shared.lanes.iter().zip(lanes).enumerate() {
            for (k, e) in lane.elements.iter().enumerate() {
                self.shared
                    .boards
                    .outputs
                    .publish(lane.first + k, parity, &e.outputs);
            }
            if j == 0 {
                self.own = lane;
            } else {
                *relock(&slot.cold.lane) = lane;
            }
            slot.cold.running.store(false, Ordering::Relaxed);
            slot.hot.status.store(OK, Ordering::SeqCst);
        }
        self.lent = true;
        self.lends += 1;
        self.running = false;
        self.shared.allow(self.next, order);
    }

    /// The main thread's part of the next step: its own lane's step (once
    /// the others' outputs are in), then `then(running)` (`running`: every
    /// worker has taken a step of its own since the lend; it gives the
    /// next step, if the run of parallel steps goes on), then the wait for
    /// every lane, in which it runs the step of any lane whose worker has
    /// not claimed it within [`STEAL_AFTER`].
    pub(super) fn step(&mut self, then: impl FnOnce(bool) -> Option<StepOrder>) -> PoolStep {
        let s = &*self.shared;
        let k = self.next;
        let mut done = PoolStep::default();
        if !s.ready(k) {
            s.main_wait(|| {
                s.ready(k)
                    || s.lanes
                        .iter()
                        .any(|l| l.hot.status.load(Ordering::SeqCst) == DEAD)
            });
        }
        // lane 0's step: nobody waits for its outcome alone (a worker
        // waits for the next step to be allowed too), so the wake comes
        // with the allowance
        s.run_own(&mut self.own, k);
        self.next = k + 1;
        // every worker has taken a step of its own since the lend (read
        // until it is so: a line each worker writes)
        if !self.running {
            self.running = s.lanes[1..]
                .iter()
                .all(|l| l.cold.running.load(Ordering::Relaxed));
        }
        // the next step may start on the workers now: a lane takes it only
        // once every lane has done this one without a halt
        if let Some(order) = then(self.running) {
            s.allow_quietly(k + 1, order);
        }
        let all_done = || {
            s.lanes
                .iter()
                .all(|l| l.hot.done.load(Ordering::SeqCst) > k)
        };
        // the wake after the first look at the others' progress: a worker
        // blocked now has done this step (it waits for the next), so the
        // wake is due only once every lane has, and the look (a line from
        // the other core) and the fence's wait for the allowance to leave
        // this core overlap
        let finished = all_done();
        s.wake_all(0);
        if !finished && !all_done() {
            // a lane whose worker has not claimed its step within
            // STEAL_AFTER (its CPU is taken, or it is waking) is run here
            let waiting = Instant::now();
            let mut spins = 0u32;
            let stealing = |spins: u32| spins.is_multiple_of(16) && waiting.elapsed() > STEAL_AFTER;
            while !(all_done() || stealing(spins)) {
                spins += 1;
                std::hint::spin_loop();
            }
            if !all_done() {
                for j in 1..s.lanes.len() {
                    s.try_run(j, k, Wake::All);
                }
                s.main_wait(all_done);
            }
        }
        let mut first: Option<(Rank, StepError)> = None;
        for (j, slot) in s.lanes.iter().enumerate() {
            let failed = match slot.hot.status.load(Ordering::SeqCst) {
                OK => None,
                DEAD => Some((
                    (1, 0),
                    StepError::Slave {
                        element: format!("jacobi-worker-{j}"),
                        error: SlaveError::refused(
                            "jacobi-worker",
                            "fmi2DoStep",
                            "a parallel stepping thread died",
                        ),
                    },
                )),
                _ if j == 0 => outcome(&mut self.own, &mut done),
                _ => outcome(&mut relock(&slot.cold.lane), &mut done),
            };
            if let Some((rank, error)) = failed
                && first.as_ref().is_none_or(|(r, _)| rank < *r)
            {
                first = Some((rank, error));
            }
        }
        done.row_failed = first.as_ref().is_some_and(|(r, _)| r.0 == ROW_RANK);
        done.error = first.map(|(_, e)| e);
        done
    }

    /// The boards, and the set that holds the outputs and recorded values
    /// of the last step done: a row taken while the lanes hold the elements
    /// reads them there (the next step, which may be running, writes the
    /// other set, and the one after it is not allowed before the main
    /// thread's next [`Pool::step`]).
    pub(super) fn last_step(&self) -> (&Boards, usize) {
        (&self.shared.boards, (self.next % 2) as usize)
    }

    /// End the run of parallel steps: no lane takes another step; the
    /// lanes come back (in order) with their elements.
    pub(super) fn settle(&mut self) -> Vec<Lane> {
        let s = &*self.shared;
        // what was allowed and not claimed is claimed here and never run
        // (so no worker claims it once the lanes are back): only a run
        // that ends while a step is allowed (it was stopped from outside,
        // or halted) has such steps
        let allowed = s.head().go.load(Ordering::SeqCst);
        loop {
            let mut settled = true;
            for l in &s.lanes[1..] {
                let done = l.hot.done.load(Ordering::SeqCst);
                let claimed = l.cold.claimed.load(Ordering::SeqCst);
                if (claimed == done && claimed >= allowed)
                    || l.hot.status.load(Ordering::SeqCst) == DEAD
                {
                    continue;
                }
                settled = false;
                // not running (claimed == done): claim the rest
                if claimed == done
                    && l.cold
                        .claimed
                        .compare_exchange(claimed, allowed, Ordering::SeqCst, Ordering::SeqCst)
                        .is_ok()
                {
                    l.hot.done.store(allowed, Ordering::SeqCst);
                }
            }
            if settled {
                break;
            }
            std::thread::yield_now();
        }
        // lane 0 is the main thread's, here: what was allowed of it is
        // never run; its progress moves on only now, so no worker takes
        // such a step as soon as lane 0 seems past it (after a halt of lane
        // 0 a worker would otherwise step once more)
        s.head().done.store(allowed, Ordering::SeqCst);
        self.next = allowed;
        self.lent = false;
        let mut lanes = vec![std::mem::take(&mut self.own)];
        lanes.extend(
            s.lanes[1..]
                .iter()
                .map(|slot| std::mem::take(&mut *relock(&slot.cold.lane))),
        );
        lanes
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        self.shared.exit.store(true, Ordering::SeqCst);
        self.shared.wake_all(usize::MAX);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

//! The threads of parallel Jacobi steps: a pool of workers beside the
//! thread that runs the system, and how many threads it may use.
//!
//! Each step the main thread hands each worker a contiguous range of the
//! elements (a move of their handles, no copy of any FMU state), sets,
//! steps and reads its own range, then waits for the workers' ranges to
//! come back. Each thread touches only its own elements' FMU data.
//!
//! Waiting is a short spin ([`SPIN_ONLY`]; a worker waiting for its next
//! job: twice its last job's time, up to [`SPIN`]), then spinning with the
//! CPU yielded between looks up to [`SPIN`] (a thread the scheduler put on
//! the same CPU, as it places a woken thread beside its waker, runs at
//! once), then a block:
//!
//! - a worker spins for [`SPIN`] after each step for the next one (an
//!   element steps in microseconds, and waking a blocked thread costs
//!   ~10-50 us), then blocks on a condition variable: when the governor
//!   (`governor.rs`) has chosen serial steps, or the run is recording or
//!   has ended, the worker costs nothing;
//! - the main thread, once its own range is done, takes back any range a
//!   worker has not started yet (a worker that is not running because its
//!   CPU is taken costs that step nothing), spins for [`SPIN`] for the
//!   others, then blocks, so a worker that shares the main thread's CPU
//!   gets it.
//!
//! A worker exits when the system that owns the pool is dropped; a worker
//! that panicked hands its range back with an error.

use std::sync::atomic::{AtomicBool, AtomicU32, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::algorithm::StopRequest;
use super::element::{ElementRt, Stepped};
use crate::slave::SlaveError;

/// How long a waiting thread spins before it blocks.
pub const SPIN: Duration = Duration::from_micros(50);
/// Within [`SPIN`], how long it only spins; then it yields its CPU
/// between looks.
pub const SPIN_ONLY: Duration = Duration::from_micros(10);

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

const IDLE: u32 = 0;
const POSTED: u32 = 1;
const CLAIMED: u32 = 2;
const DONE: u32 = 3;
const DEAD: u32 = 4;

/// One step's work for a worker: its elements and, on return, each
/// element's result.
#[derive(Default)]
struct Job {
    // boxed on purpose: the range moves between the threads as pointers
    // (see `System::elements`)
    #[allow(clippy::vec_box)]
    elements: Vec<Box<ElementRt>>,
    t: f64,
    h: f64,
    /// Not 0: time each element's step, a sampled step that stands for
    /// `weight` steps (see `algorithm.rs`).
    weight: u32,
    results: Vec<Result<Stepped, SlaveError>>,
}

impl Job {
    fn run(&mut self) {
        self.results.clear();
        for e in &mut self.elements {
            self.results
                .push(e.exchange_and_step(self.t, self.h, self.weight));
        }
    }
}

/// What a worker and the main thread share.
struct Shared {
    state: AtomicU32,
    job: Mutex<Job>,
    /// Blocking: the worker waits on `wake_worker` for a job, the main
    /// thread on `wake_main` for the result; the flags say who is blocked,
    /// so a step notifies only a thread that is (no system call otherwise).
    lock: Mutex<()>,
    wake_worker: Condvar,
    wake_main: Condvar,
    worker_blocked: AtomicBool,
    main_blocked: AtomicBool,
    exit: AtomicBool,
}

fn relock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl Shared {
    /// Spin for `spin_only`, then yielding up to [`SPIN`] (at least
    /// `spin_only`), then block, until `done(state)`; `blocked` and `cv`
    /// are the waiting side's.
    fn wait(
        &self,
        done: impl Fn(u32) -> bool,
        spin_only: Duration,
        blocked: &AtomicBool,
        cv: &Condvar,
    ) -> u32 {
        let spin = SPIN.max(spin_only);
        let start = Instant::now();
        let mut spins = 0u32;
        let mut yielding = false;
        loop {
            let s = self.state.load(Ordering::Acquire);
            if done(s) {
                return s;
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
        let mut guard = relock(&self.lock);
        blocked.store(true, Ordering::SeqCst);
        loop {
            let s = self.state.load(Ordering::SeqCst);
            if done(s) {
                blocked.store(false, Ordering::Relaxed);
                return s;
            }
            guard = cv.wait(guard).unwrap_or_else(|e| e.into_inner());
        }
    }

    /// Set the state and wake the other side if it is blocked.
    fn signal(&self, state: u32, blocked: &AtomicBool, cv: &Condvar) {
        self.state.store(state, Ordering::SeqCst);
        if blocked.load(Ordering::SeqCst) {
            let _guard = relock(&self.lock);
            cv.notify_one();
        }
    }
}

/// Marks the worker dead if it unwinds (so the main thread does not wait
/// for it forever).
struct DeathNotice<'a>(&'a Shared);

impl Drop for DeathNotice<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.signal(DEAD, &self.0.main_blocked, &self.0.wake_main);
        }
    }
}

fn work(shared: &Shared) {
    let _notice = DeathNotice(shared);
    // the next job comes about as long after the last as that one took
    // (the main thread steps a balanced share meanwhile): spin that long,
    // twice over, before yielding the CPU
    let mut spin_only = SPIN_ONLY;
    loop {
        shared.wait(
            |s| s == POSTED || shared.exit.load(Ordering::Relaxed),
            spin_only,
            &shared.worker_blocked,
            &shared.wake_worker,
        );
        if shared.exit.load(Ordering::Acquire) {
            return;
        }
        // the main thread may take the job back first
        if shared
            .state
            .compare_exchange(POSTED, CLAIMED, Ordering::AcqRel, Ordering::Acquire)
            .is_err()
        {
            continue;
        }
        let started = Instant::now();
        relock(&shared.job).run();
        spin_only = (started.elapsed() * 2).clamp(SPIN_ONLY, SPIN);
        shared.signal(DONE, &shared.main_blocked, &shared.wake_main);
    }
}

struct WorkerThread {
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
    /// Where this step's range starts, and whether the main thread took
    /// it back (this step).
    start: usize,
    taken_back: bool,
}

/// The worker threads of one system.
pub struct Pool {
    workers: Vec<WorkerThread>,
}

/// What one parallel step gave.
pub struct PoolStep {
    /// The first error, with its element's index.
    pub error: Option<(usize, SlaveError)>,
    /// Ranges the main thread stepped itself because their worker had not
    /// started them.
    pub taken_back: usize,
    /// The earliest stop request (FMI 2.0).
    pub stop: Option<StopRequest>,
}

/// Keep the first error and the earliest stop request of a step.
fn note(
    r: Result<Stepped, SlaveError>,
    i: usize,
    error: &mut Option<(usize, SlaveError)>,
    stop: &mut Option<StopRequest>,
) {
    match r {
        Err(e) => {
            error.get_or_insert((i, e));
        }
        Ok(Stepped { stop: Some(ts), .. }) => StopRequest::keep_earliest(stop, i, ts),
        Ok(_) => {}
    }
}

impl Pool {
    /// Start up to `workers` threads (fewer if the system will not start
    /// more).
    pub fn start(workers: usize) -> Pool {
        let mut started = Vec::with_capacity(workers);
        for k in 0..workers {
            let shared = Arc::new(Shared {
                state: AtomicU32::new(IDLE),
                job: Mutex::new(Job::default()),
                lock: Mutex::new(()),
                wake_worker: Condvar::new(),
                wake_main: Condvar::new(),
                worker_blocked: AtomicBool::new(false),
                main_blocked: AtomicBool::new(false),
                exit: AtomicBool::new(false),
            });
            let s = Arc::clone(&shared);
            let Ok(thread) = std::thread::Builder::new()
                .name(format!("jacobi-worker-{}", k + 1))
                .spawn(move || work(&s))
            else {
                break;
            };
            started.push(WorkerThread {
                shared,
                thread: Some(thread),
                start: 0,
                taken_back: false,
            });
        }
        Pool { workers: started }
    }

    /// The threads of a step: the workers and the main thread.
    pub fn threads(&self) -> usize {
        self.workers.len() + 1
    }

    /// Set the inputs, step from `t` by `h` and read the outputs of every
    /// element: `elements[bounds[k]..bounds[k + 1]]` on worker `k` (the
    /// main thread has `..bounds[0]`); `bounds` has one entry per worker
    /// and one more, ascending, the last `elements.len()`. `weight`: as
    /// [`ElementRt::exchange_and_step`]'s. Allocates nothing once the first steps have sized the
    /// workers' buffers.
    pub fn step(
        &mut self,
        elements: &mut Vec<Box<ElementRt>>,
        bounds: &[usize],
        t: f64,
        h: f64,
        weight: u32,
    ) -> PoolStep {
        debug_assert_eq!(bounds.len(), self.workers.len() + 1);
        debug_assert_eq!(bounds.last(), Some(&elements.len()));
        // hand out the ranges from the tail, so each is a drain of the end
        for (k, w) in self.workers.iter_mut().enumerate().rev() {
            w.start = bounds[k];
            w.taken_back = false;
            let mut job = relock(&w.shared.job);
            job.elements.extend(elements.drain(bounds[k]..));
            job.t = t;
            job.h = h;
            job.weight = weight;
            drop(job);
            w.shared
                .signal(POSTED, &w.shared.worker_blocked, &w.shared.wake_worker);
        }
        let (mut first_error, mut stop) = (None, None);
        for (i, e) in elements.iter_mut().enumerate() {
            note(
                e.exchange_and_step(t, h, weight),
                i,
                &mut first_error,
                &mut stop,
            );
        }
        // step here what no worker has started
        let mut taken_back = 0;
        for w in &mut self.workers {
            let s = &w.shared;
            if s.state
                .compare_exchange(POSTED, IDLE, Ordering::AcqRel, Ordering::Acquire)
                .is_ok()
            {
                relock(&s.job).run();
                w.taken_back = true;
                taken_back += 1;
            }
        }
        // collect every range, in order: the elements go back where they
        // were
        for w in &self.workers {
            let s = &w.shared;
            let end = if w.taken_back {
                DONE
            } else {
                s.wait(
                    |x| x == DONE || x == DEAD,
                    SPIN_ONLY,
                    &s.main_blocked,
                    &s.wake_main,
                )
            };
            let mut job = relock(&s.job);
            if end == DEAD {
                // its elements are still in the job: they come back, and
                // the step fails
                first_error.get_or_insert((
                    w.start,
                    SlaveError::refused(
                        "jacobi-worker",
                        "fmi2DoStep",
                        "a parallel stepping thread died",
                    ),
                ));
            } else {
                s.state.store(IDLE, Ordering::Release);
            }
            for (k, r) in job.results.drain(..).enumerate() {
                note(r, w.start + k, &mut first_error, &mut stop);
            }
            elements.append(&mut job.elements);
        }
        PoolStep {
            error: first_error,
            taken_back,
            stop,
        }
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        for w in &self.workers {
            w.shared.exit.store(true, Ordering::SeqCst);
            w.shared
                .signal(IDLE, &w.shared.worker_blocked, &w.shared.wake_worker);
        }
        for w in &mut self.workers {
            if let Some(t) = w.thread.take() {
                let _ = t.join();
            }
        }
    }
}

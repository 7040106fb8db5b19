//! The results CSV formatted and written on a thread of its own, where the
//! process has a CPU to spare: the run's thread only copies each row into
//! a queue (about 0.1 us for the default layout's 106 values, where
//! formatting them takes 3.6-4.0 us), and the writer thread feeds the rows
//! to the same [`CsvObserver`], so the file's text is the same byte for
//! byte.
//!
//! The guarantee of [`super::csv`] stays: every end of the process that
//! writes the held rows (a crash or `exit()` inside an FMU call, a hung
//! call, a second stop signal, a crash of the master's own code) first asks
//! the writer thread to write out its queue and waits for it
//! (`fmu::guard::spawn_writer`); stop signals never interrupt the writer
//! thread. SIGKILL and an FMU's `_exit()` lose what is in memory: the queue
//! (rows of at most the last [`POLL`] unless the writer was starved of
//! CPU) and one block, as before.
//!
//! Where there is no CPU to spare (one CPU, `taskset -c 1`, parallel steps
//! using them all) the writer stays in the run's thread: a second thread
//! there only takes turns with the run, paying the switches on top.
//! `MASTER_CSV_THREAD=0` or `1` overrides the choice (the tests run both).

use std::io;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crossbeam_utils::CachePadded;

use super::{CsvObserver, Observer};
use crate::fmu::guard;

/// The queue's size in bytes (rows of the default layout: about 1 200,
/// 40 ms of a run at 300x real time with rows every 10 ms of simulated
/// time).
const QUEUE_BYTES: usize = 1 << 20;
/// How often the writer thread looks at the queue.
pub const POLL: Duration = Duration::from_millis(1);
/// How long the run's thread sleeps while the queue is full.
const FULL_WAIT: Duration = Duration::from_micros(100);

/// Rows from the run's thread to the writer: `slots` slots of `width`
/// words (the time the row came, in ns after `base`; its `time`; its
/// values), f64 bits in relaxed atomics, made visible by `head`.
struct Queue {
    words: Box<[AtomicU64]>,
    width: usize,
    slots: u64,
    base: Instant,
    /// Rows pushed (the run's thread writes it).
    head: CachePadded<AtomicU64>,
    /// Rows taken (the writer writes it).
    tail: CachePadded<AtomicU64>,
    /// The run is over: write what is left and end.
    finish: AtomicBool,
    /// The writer ended (an error, or a panic).
    ended: AtomicBool,
}

impl Queue {
    fn slot(&self, row: u64) -> &[AtomicU64] {
        let at = (row % self.slots) as usize * self.width;
        &self.words[at..at + self.width]
    }
}

/// What the writer thread hands back: the observer and how its last write
/// went.
struct Ended {
    csv: CsvObserver,
    result: io::Result<()>,
    /// Time spent formatting and writing rows.
    busy: Duration,
}

struct Running {
    queue: Arc<Queue>,
    thread: JoinHandle<Ended>,
    /// Rows pushed (the run's own copy of `queue.head`).
    head: u64,
    /// The writer was woken for a queue more than half full.
    nudged: bool,
}

enum Mode {
    Here(CsvObserver),
    Thread(Running),
    /// The writer thread panicked.
    Lost,
}

/// The results CSV, written in the run's thread or on a thread of its own.
pub struct CsvWriter {
    mode: Mode,
    /// A thread is wanted (taken at [`Observer::start`], if the observer
    /// holds its rows for the fault handlers).
    wants_thread: bool,
    /// The time the writer thread spent on the rows, once it ended.
    thread_busy: Option<Duration>,
}

/// Whether a run whose parallel steps use `step_threads` of the process's
/// `cpus` has a CPU left for the writer (`MASTER_CSV_THREAD=0/1` decides
/// instead where it is set).
pub fn thread_wanted(cpus: usize, step_threads: usize) -> bool {
    match std::env::var("MASTER_CSV_THREAD").as_deref() {
        Ok("0") => false,
        Ok("1") => true,
        _ => cpus > step_threads,
    }
}

impl CsvWriter {
    /// `csv` written on a thread of its own if `thread` (see
    /// [`thread_wanted`]).
    pub fn new(csv: CsvObserver, thread: bool) -> Self {
        CsvWriter {
            mode: Mode::Here(csv),
            wants_thread: thread,
            thread_busy: None,
        }
    }

    /// The rows are (or were) formatted and written on a thread of their
    /// own.
    pub fn on_thread(&self) -> bool {
        matches!(self.mode, Mode::Thread(_)) || self.thread_busy.is_some()
    }

    /// The time the writer thread spent formatting and writing the rows
    /// (`None` before it ended, or without one): what the run's thread
    /// did not spend.
    pub fn thread_busy(&self) -> Option<Duration> {
        self.thread_busy
    }

    /// The observer, once the writer thread (if any) has ended.
    fn csv(&self) -> Option<&CsvObserver> {
        match &self.mode {
            Mode::Here(c) => Some(c),
            _ => None,
        }
    }

    /// Rows complete in the file (after [`Observer::finish`]: all).
    pub fn rows(&self) -> u64 {
        self.csv().map_or(0, CsvObserver::rows)
    }

    /// The time of the last row complete in the file.
    pub fn written_until(&self) -> Option<f64> {
        self.csv().and_then(CsvObserver::written_until)
    }

    fn spawn(&mut self) {
        let Mode::Here(csv) = &self.mode else { return };
        let Some(n) = csv.columns() else { return };
        if !csv.holds_rows() {
            return;
        }
        let width = n + 2;
        let slots = (QUEUE_BYTES / (8 * width)).max(16);
        let queue = Arc::new(Queue {
            words: (0..slots * width).map(|_| AtomicU64::new(0)).collect(),
            width,
            slots: slots as u64,
            base: Instant::now(),
            head: CachePadded::new(AtomicU64::new(0)),
            tail: CachePadded::new(AtomicU64::new(0)),
            finish: AtomicBool::new(false),
            ended: AtomicBool::new(false),
        });
        let Mode::Here(csv) = std::mem::replace(&mut self.mode, Mode::Lost) else {
            unreachable!()
        };
        // the observer comes back if the thread cannot start
        let (tx, rx) = std::sync::mpsc::channel();
        let q = queue.clone();
        let spawned = guard::spawn_writer("csv-writer", move |mark| {
            let Ok(csv) = rx.recv() else {
                unreachable!("the observer is sent once the thread is made")
            };
            write_rows(&q, csv, mark)
        });
        self.mode = match spawned {
            Some(Ok(thread)) => {
                let _ = tx.send(csv);
                Mode::Thread(Running {
                    queue,
                    thread,
                    head: 0,
                    nudged: false,
                })
            }
            _ => Mode::Here(csv),
        };
    }

    /// Wait for the writer thread to end and take the observer back.
    fn join(&mut self) -> io::Result<()> {
        if !matches!(self.mode, Mode::Thread(_)) {
            return Ok(());
        }
        let Mode::Thread(r) = std::mem::replace(&mut self.mode, Mode::Lost) else {
            unreachable!()
        };
        r.queue.finish.store(true, Ordering::Release);
        r.thread.thread().unpark();
        match r.thread.join() {
            Ok(ended) => {
                self.mode = Mode::Here(ended.csv);
                self.thread_busy = Some(ended.busy);
                ended.result
            }
            Err(_) => Err(io::Error::other("the CSV writer thread panicked")),
        }
    }

    /// Copy a row into the queue (waiting while it is full).
    fn push(&mut self, t: f64, row: &[f64]) -> io::Result<()> {
        let Mode::Thread(r) = &mut self.mode else {
            unreachable!()
        };
        let q = &*r.queue;
        loop {
            if q.ended.load(Ordering::Acquire) {
                // its error (or a panic) is the run's
                return self
                    .join()
                    .and(Err(io::Error::other("the CSV writer ended")));
            }
            if r.head - q.tail.load(Ordering::Acquire) < q.slots {
                break;
            }
            r.thread.thread().unpark();
            std::thread::sleep(FULL_WAIT);
        }
        let slot = q.slot(r.head);
        slot[0].store(q.base.elapsed().as_nanos() as u64, Ordering::Relaxed);
        slot[1].store(t.to_bits(), Ordering::Relaxed);
        for (word, v) in slot[2..].iter().zip(row) {
            word.store(v.to_bits(), Ordering::Relaxed);
        }
        r.head += 1;
        q.head.store(r.head, Ordering::Release);
        // a writer that wakes every POLL keeps up with any run this side
        // of the full queue; one that slept through half of it is woken
        let queued = r.head - q.tail.load(Ordering::Relaxed);
        if queued > q.slots / 2 {
            if !r.nudged {
                r.thread.thread().unpark();
                r.nudged = true;
            }
        } else {
            r.nudged = false;
        }
        Ok(())
    }
}

/// The writer thread: feed the queued rows to `csv` until the run ends,
/// the file fails or an ending process asks for them all.
fn write_rows(q: &Queue, mut csv: CsvObserver, mark: &guard::WriterThread) -> Ended {
    let mut row = vec![0.0; q.width - 2];
    let mut tail = 0;
    let mut busy = Duration::ZERO;
    let result = loop {
        let halt = mark.halt_asked();
        let finish = q.finish.load(Ordering::Acquire);
        let head = q.head.load(Ordering::Acquire);
        let mut failed = None;
        let started = (tail < head).then(Instant::now);
        while tail < head {
            let slot = q.slot(tail);
            let at = q.base + Duration::from_nanos(slot[0].load(Ordering::Relaxed));
            let t = f64::from_bits(slot[1].load(Ordering::Relaxed));
            for (v, word) in row.iter_mut().zip(&slot[2..]) {
                *v = f64::from_bits(word.load(Ordering::Relaxed));
            }
            tail += 1;
            q.tail.store(tail, Ordering::Release);
            if let Err(e) = csv.sample_at(t, &row, at) {
                failed = Some(e);
                break;
            }
        }
        if let Some(t0) = started {
            busy += t0.elapsed();
        }
        if let Some(e) = failed {
            break Err(e);
        }
        if halt {
            // the process ends once this is said; nothing more is written
            let _ = csv.finish();
            mark.drained();
            loop {
                std::thread::park();
            }
        }
        if finish {
            let t0 = Instant::now();
            let r = csv.finish();
            busy += t0.elapsed();
            break r;
        }
        if let Err(e) = csv.write_if_old(Instant::now()) {
            break Err(e);
        }
        std::thread::park_timeout(POLL);
    };
    q.ended.store(true, Ordering::Release);
    Ended { csv, result, busy }
}

impl Observer for CsvWriter {
    fn start(&mut self, names: &[String]) -> io::Result<()> {
        match &mut self.mode {
            Mode::Here(csv) => csv.start(names)?,
            _ => return Ok(()),
        }
        if self.wants_thread {
            self.spawn();
        }
        Ok(())
    }

    fn sample(&mut self, t: f64, row: &[f64]) -> io::Result<()> {
        match &mut self.mode {
            Mode::Here(csv) => csv.sample(t, row),
            Mode::Thread(_) => self.push(t, row),
            Mode::Lost => Err(io::Error::other("the CSV writer thread panicked")),
        }
    }

    fn finish(&mut self) -> io::Result<()> {
        match &mut self.mode {
            Mode::Here(csv) => csv.finish(),
            Mode::Thread(_) => self.join(),
            Mode::Lost => Ok(()),
        }
    }
}

impl Drop for CsvWriter {
    /// A run that did not finish (a panic): the queue goes out.
    fn drop(&mut self) {
        let _ = self.join();
    }
}

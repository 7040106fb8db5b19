//! A second thread for parallel Jacobi steps.
//!
//! Each thread sets the inputs of its elements, steps them and reads their
//! outputs, so the FMUs' data stay in one core's cache.
//!
//! The elements of one macro step take microseconds each, so waking a
//! sleeping thread (a futex round trip, ~10-20 us) would cost more than it
//! saves. The worker instead spins while a run is going: each step the
//! main thread moves the worker's share of the elements over a channel
//! (a move of their handles, no copy of any FMU state), steps its own
//! share, and spins until they come back. The worker exits when the
//! system that owns it is dropped.

use std::sync::mpsc::{Receiver, Sender, TryRecvError, channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::element::ElementRt;
use crate::slave::SlaveError;

type StepResults = Vec<Result<(), SlaveError>>;

/// One step's work: elements and the step, and on return each result.
struct Job {
    elements: Vec<ElementRt>,
    t: f64,
    h: f64,
    results: StepResults,
}

pub struct Worker {
    to_worker: Option<Sender<Job>>,
    from_worker: Receiver<Job>,
    thread: Option<JoinHandle<()>>,
    /// Reused buffers, so a step allocates nothing.
    spare: Option<(Vec<ElementRt>, StepResults)>,
}

/// Wait for a message, spinning (see the module comment).
fn spin_recv(rx: &Receiver<Job>) -> Option<Job> {
    loop {
        match rx.try_recv() {
            Ok(job) => return Some(job),
            Err(TryRecvError::Empty) => std::hint::spin_loop(),
            Err(TryRecvError::Disconnected) => return None,
        }
    }
}

impl Worker {
    pub fn start() -> Worker {
        let (to_worker, jobs) = channel::<Job>();
        let (done, from_worker) = channel::<Job>();
        let thread = std::thread::Builder::new()
            .name("jacobi-worker".into())
            .spawn(move || {
                while let Some(mut job) = spin_recv(&jobs) {
                    job.results.clear();
                    for e in &mut job.elements {
                        job.results.push(e.exchange_and_step(job.t, job.h));
                    }
                    if done.send(job).is_err() {
                        return;
                    }
                }
            })
            .expect("spawning the Jacobi worker thread");
        Worker {
            to_worker: Some(to_worker),
            from_worker,
            thread: Some(thread),
            spare: Some((Vec::new(), Vec::new())),
        }
    }

    /// Set the inputs, step from `t` by `h` and read the outputs of
    /// `elements[split..]` on the worker and of `elements[..split]` here
    /// (each thread touches only its own elements' FMU data). Returns the
    /// phase's wall time and the first error with its element's index.
    pub fn step(
        &mut self,
        elements: &mut Vec<ElementRt>,
        split: usize,
        t: f64,
        h: f64,
    ) -> (Duration, Option<(usize, SlaveError)>) {
        let start = Instant::now();
        let (mut moved, results) = self.spare.take().unwrap_or_default();
        moved.extend(elements.drain(split..));
        let sent = self.to_worker.as_ref().map(|tx| {
            tx.send(Job {
                elements: moved,
                t,
                h,
                results,
            })
        });
        let mut first_error = None;
        for (i, e) in elements.iter_mut().enumerate() {
            if let Err(error) = e.exchange_and_step(t, h) {
                first_error.get_or_insert((i, error));
            }
        }
        let job = match sent {
            Some(Ok(())) => spin_recv(&self.from_worker),
            // the worker is gone (it panicked): its elements are lost with it
            _ => None,
        };
        let Some(mut job) = job else {
            // the worker thread is gone (it panicked): its elements with it
            let error = SlaveError::refused(
                "jacobi-worker",
                "fmi2DoStep",
                "the parallel stepping thread died",
            );
            return (start.elapsed(), Some((split, error)));
        };
        for (k, r) in job.results.drain(..).enumerate() {
            if let Err(error) = r {
                first_error.get_or_insert((split + k, error));
            }
        }
        elements.append(&mut job.elements);
        self.spare = Some((job.elements, job.results));
        (start.elapsed(), first_error)
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        self.to_worker = None; // disconnects: the worker's loop ends
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

//! The execution facade: set a checked layout's slaves up, place them, run
//! the fixed-step algorithm to the stop time, feed the observers, and say
//! what happened.
//!
//! ```text
//! Execution::new(resolved, slaves, extra_columns)
//!     .initialize()?    setup_experiment, parameters, initialization mode,
//!                       placement, first wrenches, exit initialization
//!     .run(observers)   macro steps t_n = start + n h (no drift), records
//!                       every `decimation` steps, checks for divergence
//! ```

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::coupling::placement::{self, PlaceError, Placement};
use crate::coupling::{Planned, StepError, System};
use crate::layout::{Algorithm, Layout};
use crate::observe::{HingeSummary, Observer, Progress, StoppedBy, Summary};
use crate::resolved::{Column, Resolved, Value};
use crate::slave::{Slave, SlaveError};

/// A run that stopped: when, where and why.
#[derive(Debug, Clone, thiserror::Error)]
#[error("at t = {} s: {cause}", tidy_time(*.time))]
pub struct RunError {
    /// Simulated time at which the problem showed, s.
    pub time: f64,
    pub element: Option<String>,
    pub variable: Option<String>,
    #[source]
    pub cause: Box<RunCause>,
}

/// What stopped a run.
#[derive(Debug, Clone, thiserror::Error)]
pub enum RunCause {
    /// A step (or the set-up) failed: an element's call, a non-finite
    /// output, a hinge gap beyond `max_gap`.
    #[error(transparent)]
    Step(StepError),
    #[error("placing the elements: {0}")]
    Placement(PlaceError),
    /// An observer could not write (a full disk, a closed pipe).
    #[error("writing results: {0}")]
    Results(Arc<std::io::Error>),
    /// The user stopped it (Ctrl-C).
    #[error("interrupted")]
    Interrupted,
    /// Initialization found no settled values through the connections.
    #[error("{0}")]
    AlgebraicLoop(String),
}

impl RunError {
    fn new(time: f64, cause: RunCause) -> Self {
        let (element, variable) = match &cause {
            RunCause::Step(StepError::Slave { element, .. }) => (Some(element.clone()), None),
            RunCause::Step(StepError::NonFinite { element, variable }) => {
                (Some(element.clone()), Some(variable.clone()))
            }
            RunCause::Placement(PlaceError::NotPlaced { element, .. }) => {
                (Some(element.clone()), None)
            }
            _ => (None, None),
        };
        RunError {
            time,
            element,
            variable,
            cause: Box::new(cause),
        }
    }

    fn from_step(time: f64, e: StepError) -> Self {
        RunError::new(time, RunCause::Step(e))
    }

    fn results(time: f64, e: std::io::Error) -> Self {
        RunError::new(time, RunCause::Results(Arc::new(e)))
    }

    /// Stopped by the user (Ctrl-C), not by a failure.
    pub fn interrupted(&self) -> bool {
        matches!(*self.cause, RunCause::Interrupted)
    }
}

/// A run that did not reach its stop time, with the summary of what it did.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{error}")]
pub struct RunFailure {
    #[source]
    pub error: RunError,
    pub summary: Box<Summary>,
}

/// Options of [`Execution::run`].
#[derive(Default, Clone)]
pub struct RunOptions {
    /// Set to stop the run at the next macro step (Ctrl-C).
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Show a progress bar for long runs (on a terminal only).
    pub progress: bool,
}

/// Round a communication time for display and CSV (t = start + n h carries
/// the rounding of n h).
pub fn tidy_time(t: f64) -> f64 {
    let scale = 1e9;
    let r = (t * scale).round() / scale;
    if (r - t).abs() <= 1e-12 * t.abs().max(1.0) {
        r
    } else {
        t
    }
}

/// A layout being run.
pub struct Execution {
    resolved: Resolved,
    system: System,
    names: Vec<String>,
    placement: Placement,
    init_wall: Duration,
    initialized: bool,
}

impl Execution {
    /// `slaves[i]` runs `resolved.elements[i]` (instantiated, nothing called
    /// yet). `extra_columns` are sampled after the layout's recorded columns
    /// (for plots); a CSV observer writes only the recorded ones.
    pub fn new(resolved: Resolved, slaves: Vec<Box<dyn Slave>>, extra_columns: &[Column]) -> Self {
        assert_eq!(
            slaves.len(),
            resolved.elements.len(),
            "one slave per element"
        );
        let mut columns = resolved.columns.clone();
        for c in extra_columns {
            if !columns.iter().any(|k| k.name() == c.name()) {
                columns.push(c.clone());
            }
        }
        let names = columns.iter().map(|c| c.name().to_string()).collect();
        let system = System::new(&resolved, slaves, &columns);
        Execution {
            resolved,
            system,
            names,
            placement: Placement::default(),
            init_wall: Duration::ZERO,
            initialized: false,
        }
    }

    /// How parallel Jacobi steps are chosen (`parallel="true"`; before
    /// the run): measured and the faster used (the default), or always.
    pub fn set_parallel_policy(&mut self, policy: crate::coupling::ParallelPolicy) {
        self.system.set_parallel_policy(policy);
    }

    pub fn layout(&self) -> &Layout {
        &self.resolved.layout
    }

    pub fn resolved(&self) -> &Resolved {
        &self.resolved
    }

    /// Names of all sampled columns (recorded first).
    pub fn column_names(&self) -> &[String] {
        &self.names
    }

    /// How many of the sampled columns the layout records.
    pub fn recorded_columns(&self) -> usize {
        self.resolved.columns.len()
    }

    pub fn placement(&self) -> &Placement {
        &self.placement
    }

    pub fn system(&self) -> &System {
        &self.system
    }

    /// The coupled elements, for measuring the parts of a step (`master
    /// bench`).
    pub fn system_mut(&mut self) -> &mut System {
        &mut self.system
    }

    /// Set up, place and initialize every element.
    pub fn initialize(&mut self) -> Result<(), RunError> {
        let started = Instant::now();
        let run = &self.resolved.layout.run;
        let (start, stop) = (run.start, run.stop);
        let at_start = |e: StepError| RunError::from_step(start, e);
        let slave_err = |name: &str, e: SlaveError| {
            at_start(StepError::Slave {
                element: name.to_string(),
                error: e,
            })
        };
        for (e, re) in self.system.elements.iter_mut().zip(&self.resolved.elements) {
            e.slave
                .setup_experiment(start, Some(stop), None)
                .map_err(|x| slave_err(&e.name, x))?;
            set_values(e.slave.as_mut(), &re.params).map_err(|x| slave_err(&e.name, x))?;
        }
        // initial values of the signal-driven inputs (hinge wrenches are
        // still zero, connection sources unknown)
        self.system
            .set_signal_start_values(start)
            .map_err(at_start)?;
        for e in &mut self.system.elements {
            e.slave
                .enter_initialization_mode()
                .map_err(|x| slave_err(&e.name, x))?;
        }
        {
            let mut slaves = self.system.slaves_mut();
            self.placement =
                placement::place(&mut slaves, &self.resolved.elements, &self.resolved.hinges)
                    .map_err(|e| RunError::new(start, RunCause::Placement(e)))?;
        }
        self.propagate_initial(start)?;
        for e in &mut self.system.elements {
            e.slave
                .exit_initialization_mode()
                .map_err(|x| slave_err(&e.name, x))?;
        }
        self.system.read_all().map_err(at_start)?;
        self.init_wall = started.elapsed();
        self.initialized = true;
        Ok(())
    }

    /// In initialization mode: pass outputs to inputs until the connected
    /// values settle, so a chain A -> B -> C carries A's initial output
    /// to C (one pass per link, plus one that finds nothing changed). Values
    /// that still change after one pass more than there are elements go
    /// round a loop of connections whose outputs depend on their inputs
    /// (an algebraic loop): an error naming the loop.
    fn propagate_initial(&mut self, start: f64) -> Result<(), RunError> {
        let at_start = |e: StepError| RunError::from_step(start, e);
        let passes = self.system.elements.len() + 2;
        let (mut before, mut now) = (Vec::new(), Vec::new());
        for pass in 0..passes {
            self.system.read_all().map_err(at_start)?;
            self.system.couple_all(start).map_err(at_start)?;
            self.system.connection_values(&mut now);
            self.system.write_all().map_err(at_start)?;
            let same = pass > 0
                && before.len() == now.len()
                && before
                    .iter()
                    .zip(&now)
                    .all(|(a, b): (&f64, &f64)| a.to_bits() == b.to_bits());
            if same || self.resolved.connections.is_empty() {
                return Ok(());
            }
            std::mem::swap(&mut before, &mut now);
        }
        let changing: Vec<usize> = (0..now.len())
            .filter(|&i| before[i].to_bits() != now[i].to_bits())
            .collect();
        Err(RunError::new(
            start,
            RunCause::AlgebraicLoop(self.loop_text(&changing, passes)),
        ))
    }

    /// The connections of a loop through the still-changing ones, as text.
    fn loop_text(&self, changing: &[usize], passes: usize) -> String {
        let conns = &self.resolved.connections;
        let name = |i: usize| {
            let line = conns[i].line;
            match self
                .resolved
                .layout
                .connections
                .iter()
                .find(|c| c.line == line)
            {
                Some(c) => format!("{} -> {} (line {line})", c.from, c.to),
                None => format!("the connection at line {line}"),
            }
        };
        // a cycle of elements along connections, from a changing one
        let cycle = changing.iter().find_map(|&first| {
            let mut path = vec![first];
            let target = conns[first].from.element;
            let mut seen = vec![false; self.resolved.elements.len()];
            fn walk(
                conns: &[crate::resolved::ResolvedConnection],
                at: usize,
                target: usize,
                path: &mut Vec<usize>,
                seen: &mut [bool],
            ) -> bool {
                if at == target {
                    return true;
                }
                if std::mem::replace(&mut seen[at], true) {
                    return false;
                }
                for (i, c) in conns.iter().enumerate() {
                    if c.from.element == at {
                        path.push(i);
                        if walk(conns, c.to.element, target, path, seen) {
                            return true;
                        }
                        path.pop();
                    }
                }
                false
            }
            walk(conns, conns[first].to.element, target, &mut path, &mut seen).then_some(path)
        });
        let list: Vec<String> = cycle
            .as_deref()
            .unwrap_or(changing)
            .iter()
            .map(|&i| name(i))
            .collect();
        format!(
            "algebraic loop in initialization: the connected values still change after {passes} \
             passes through the connections {}",
            list.join(", ")
        )
    }

    fn summary(
        &self,
        end: f64,
        steps: u64,
        wall: Duration,
        step_phase: Duration,
        rows: u64,
    ) -> Summary {
        let run = &self.resolved.layout.run;
        let mut notes: Vec<String> = self
            .resolved
            .warnings
            .iter()
            .map(|w| w.to_string())
            .collect();
        for m in &self.placement.moves {
            if m.dx.abs() > 0.0 || m.dy.abs() > 0.0 || m.dyaw.abs() > 0.0 || m.dz_port != 0.0 {
                let h = &self.resolved.hinges[m.hinge];
                let port = h.port_name(m.element);
                let mut what = vec![format!("moved it by ({:.3}, {:.3}) m", m.dx, m.dy)];
                if m.dyaw != 0.0 {
                    what.push(format!("turned it by {:.4} rad", m.dyaw));
                }
                if m.dz_port != 0.0 {
                    what.push(format!(
                        "moved its port {port} by {:+.4} m in height ({port}.pz)",
                        m.dz_port
                    ));
                }
                notes.push(format!(
                    "placement of '{}' for hinge '{}': {}",
                    self.resolved.elements[m.element].name,
                    h.spec.name,
                    what.join(", ")
                ));
            }
        }
        Summary {
            layout: self
                .resolved
                .layout
                .name
                .clone()
                .unwrap_or_else(|| self.resolved.layout.path.display().to_string()),
            algorithm: run.algorithm.as_str().to_string(),
            parallel: run.parallel && run.algorithm == Algorithm::Jacobi,
            threads: self.system.parallel_use().0,
            parallel_steps: self.system.parallel_use().1,
            parallel_runs: self.system.parallel_use().2,
            start: run.start,
            end: tidy_time(end),
            steps,
            step: run.step,
            wall,
            init_wall: self.init_wall,
            step_phase,
            exchange: self.system.exchange_time,
            stopped_by: self.system.stop_request.map(|s| StoppedBy {
                element: self.resolved.elements[s.element].name.clone(),
                time: tidy_time(s.time),
            }),
            per_element: self
                .system
                .elements
                .iter()
                .map(|e| (e.name.clone(), e.step_time))
                .collect(),
            hinges: self
                .system
                .hinges
                .iter()
                .enumerate()
                .map(|(k, h)| HingeSummary {
                    name: h.name.clone(),
                    max_gap: h.max_gap(),
                    max_gap_time: tidy_time(h.max_gap_time),
                    initial_gap: self.placement.gaps.get(k).copied().unwrap_or(0.0),
                })
                .collect(),
            rows,
            notes,
        }
    }

    /// Run from start to stop. Observers see every recorded row, and
    /// `finish` whatever happens, so their files hold what was computed.
    pub fn run(
        &mut self,
        observers: &mut [&mut dyn Observer],
        options: &RunOptions,
    ) -> Result<Summary, RunFailure> {
        let run = self.resolved.layout.run.clone();
        let (t0, h) = (run.start, run.step);
        // n_full steps of h, then maybe one shorter step that ends at stop
        // (check refuses it unless every FMU can vary its step)
        let (n_full, last) = run.step_plan();
        let n_steps = n_full + u64::from(last.is_some());
        // the length of step n (from 0): h, the last one maybe shorter
        let step_len = |n: u64| match last {
            Some(rest) if n == n_full => rest,
            _ => h,
        };
        let time_after = move |done: u64| {
            if done > n_full {
                run.stop
            } else {
                t0 + done as f64 * h
            }
        };
        let fail = |this: &Self, error: RunError, end: f64, n: u64, wall, phase, rows| RunFailure {
            summary: Box::new(this.summary(end, n, wall, phase, rows)),
            error,
        };
        let decimation = run.record.every.decimation(h);
        // a row follows the step that makes `done` steps
        let row_after = |done: u64| done.is_multiple_of(decimation) || done == n_steps;
        let parallel = run.parallel && run.algorithm == Algorithm::Jacobi;
        let mut row = vec![0.0; self.names.len()];
        let mut rows = 0u64;
        let mut progress = Progress::new(n_steps, options.progress);

        let mut error: Option<RunError> = None;
        for o in observers.iter_mut() {
            if let Err(e) = o.start(&self.names) {
                error.get_or_insert(RunError::results(t0, e));
            }
            o.expect_rows(n_steps / decimation + 2);
        }
        // observers start first: a run that fails to initialize leaves
        // their headers
        if error.is_none()
            && !self.initialized
            && let Err(e) = self.initialize()
        {
            error = Some(e);
        }
        let mut record = |this: &mut Self,
                          t: f64,
                          observers: &mut [&mut dyn Observer],
                          rows: &mut u64|
         -> Result<(), RunError> {
            this.system
                .record(t, &mut row)
                .map_err(|e| RunError::from_step(t, e))?;
            let tt = tidy_time(t);
            for o in observers.iter_mut() {
                o.sample(tt, &row).map_err(|e| RunError::results(t, e))?;
            }
            *rows += 1;
            Ok(())
        };
        if error.is_none()
            && let Err(e) = record(self, t0, observers, &mut rows)
        {
            error = Some(e);
        }

        // the summary's get/set time is that of the stepping loop
        self.system.exchange_time = Duration::ZERO;
        let started = Instant::now();
        let mut phase = Duration::ZERO;
        let mut done = 0u64;
        let mut end = t0;
        // step n as the loop plans it (the parallel steps' lanes are told
        // a step ahead)
        let plan = |n: u64| Planned {
            t: time_after(n),
            h: step_len(n),
            row: row_after(n + 1),
        };
        let mut planned = plan(0);
        if error.is_none() {
            for n in 0..n_steps {
                if let Some(flag) = &options.interrupt
                    && flag.load(Ordering::Relaxed)
                {
                    error = Some(RunError::new(end, RunCause::Interrupted));
                    break;
                }
                let t = end;
                let hn = step_len(n);
                // the step after this one, which the run takes right after
                // (a run of parallel steps goes on without a hand-back,
                // also over a row: the lanes read the recorded values)
                let this = planned;
                let after = n + 1;
                if after < n_steps {
                    planned = plan(after);
                }
                let next = (after < n_steps
                    && !options
                        .interrupt
                        .as_ref()
                        .is_some_and(|f| f.load(Ordering::Relaxed)))
                .then_some(planned);
                let stepped = match run.algorithm {
                    Algorithm::Jacobi => self.system.step_jacobi(this, parallel, next),
                    Algorithm::GaussSeidel => self.system.step_gauss_seidel(t, hn),
                };
                match stepped {
                    Ok(p) => phase += p,
                    Err(e) => {
                        // a slave failing in the step from t, or outputs at
                        // t + h not finite, or a gap at t
                        let when = match e {
                            StepError::NonFinite { .. } => t + hn,
                            _ => t,
                        };
                        error = Some(RunError::from_step(when, e));
                        break;
                    }
                }
                done = n + 1;
                end = time_after(done);
                if let Some(stop) = self.system.stop_request {
                    // an element ended the simulation: the last row is at
                    // the time it reached
                    end = stop.time.clamp(t, end);
                    if let Err(e) = record(self, end, observers, &mut rows) {
                        error = Some(e);
                    }
                    progress.update(done);
                    break;
                }
                if row_after(done)
                    && let Err(e) = record(self, end, observers, &mut rows)
                {
                    error = Some(e);
                    break;
                }
                progress.update(done);
            }
        }
        // the elements come back from a run of parallel steps that a
        // stop from outside ended
        self.system.settle();
        let wall = started.elapsed();
        progress.finish();
        for o in observers.iter_mut() {
            if let Err(e) = o.finish()
                && error.is_none()
            {
                error = Some(RunError::results(end, e));
            }
        }
        match error {
            None => {
                // every element, also after a stop request (FMI 2.0: the
                // master calls fmi2Terminate after fmi2Terminated); the
                // first failure is reported after all were asked
                let mut first = None;
                for e in &mut self.system.elements {
                    if let Err(x) = e.slave.terminate() {
                        first.get_or_insert(RunError::from_step(
                            end,
                            StepError::Slave {
                                element: e.name.clone(),
                                error: x,
                            },
                        ));
                    }
                }
                if let Some(err) = first {
                    return Err(fail(self, err, end, done, wall, phase, rows));
                }
                Ok(self.summary(end, done, wall, phase, rows))
            }
            Some(err) => {
                if err.interrupted() {
                    for e in &mut self.system.elements {
                        let _ = e.slave.terminate();
                    }
                }
                Err(fail(self, err, end, done, wall, phase, rows))
            }
        }
    }
}

/// Set typed values, grouped into one call per type.
fn set_values(s: &mut dyn Slave, values: &[(u32, Value, String)]) -> crate::slave::SlaveResult<()> {
    let (mut rv, mut rx) = (Vec::new(), Vec::new());
    let (mut iv, mut ix) = (Vec::new(), Vec::new());
    let (mut bv, mut bx) = (Vec::new(), Vec::new());
    for (vr, v, _) in values {
        match *v {
            Value::Real(x) => {
                rv.push(*vr);
                rx.push(x);
            }
            Value::Integer(x) => {
                iv.push(*vr);
                ix.push(x);
            }
            Value::Boolean(x) => {
                bv.push(*vr);
                bx.push(x);
            }
        }
    }
    if !rv.is_empty() {
        s.set_real(&rv, &rx)?;
    }
    if !iv.is_empty() {
        s.set_integer(&iv, &ix)?;
    }
    if !bv.is_empty() {
        s.set_boolean(&bv, &bx)?;
    }
    Ok(())
}

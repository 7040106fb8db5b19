//! The coupled system at run time and the two fixed-step algorithms.
//!
//! Everything a macro step touches is resolved once into flat arrays
//! (`element.rs`): per element the value references of the outputs it must
//! read each step (hinge port kinematics, connection sources) and of the
//! inputs it must set (hinge wrenches, connection targets, signals), with
//! value buffers beside them; hinges, connections and signals hold slots in
//! those buffers. A macro step is then one `get_real` and one `set_real`
//! per element (plus Integer / Boolean calls when there are such
//! connections), with no allocation.
//!
//! - **Jacobi**: all outputs are at `t`; every hinge wrench, connection and
//!   signal is computed from them, all inputs are set, and all elements step
//!   (with `parallel`, on up to as many threads as the process has CPUs,
//!   each a contiguous range of the elements balanced by their measured
//!   cost, see `worker.rs`, when the governor finds that faster than one
//!   thread, see `governor.rs`).
//! - **Gauss-Seidel**: elements step one after the other in layout order;
//!   each one's inputs are computed from the latest outputs, so later
//!   elements see the earlier ones at `t + h`, and their own side of such a
//!   hinge is predicted to `t + h` at its velocity so the gap is taken at
//!   one time. A hinge's two sides still get forces from different steps
//!   and are not exactly opposite: momentum drifts by O(h).

use std::time::{Duration, Instant};

use super::clock;
use super::element::{ElementRt, Slot};
use super::governor::{Governor, ParallelPolicy};
use super::hinge::{HingeLaw, HingeWrench, PortState};
use super::lane::{Board, Boards, Lane};
use super::worker::{Pool, StepOrder, step_threads};
use crate::layout::{HingeKind, HingeSpec, Shape};
use crate::resolved::{Column, HingeEnd, HingeQuantity, Resolved};
use crate::slave::{Slave, SlaveError};

/// An element that ended the simulation: its fmi2DoStep returned
/// fmi2Discard and fmi2Terminated said true (FMI 2.0, 4.2.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopRequest {
    /// The element's index.
    pub element: usize,
    /// The time it reached (fmi2LastSuccessfulTime), s.
    pub time: f64,
}

impl StopRequest {
    /// Keep in `slot` the earliest request: the one there or element
    /// `element`'s at `time`.
    pub(super) fn keep_earliest(slot: &mut Option<StopRequest>, element: usize, time: f64) {
        if slot.is_none_or(|s| time < s.time) {
            *slot = Some(StopRequest { element, time });
        }
    }
}

/// Where a hinge port's values live.
#[derive(Debug, Clone, Copy)]
pub(super) struct PortSlot {
    pub(super) elem: usize,
    pub(super) out: usize,
    pub(super) inp: usize,
}

/// One hinge at run time.
#[derive(Clone)]
pub struct HingeRt {
    pub name: String,
    pub law: HingeLaw,
    pub(super) from: PortSlot,
    pub(super) to: PortSlot,
    /// The wrench computed last (on the `from` port).
    pub last: HingeWrench,
    /// Largest gap so far, squared (see [`HingeWrench::gap_sq`]; the root
    /// of the largest square is the largest root), and when.
    max_gap_sq: f64,
    pub max_gap_time: f64,
}

#[derive(Clone, Copy)]
pub(super) struct ConnRt {
    pub(super) from_elem: usize,
    pub(super) src: Slot,
    pub(super) to_elem: usize,
    pub(super) dst: Slot,
}

#[derive(Clone)]
pub(super) struct SignalRt {
    pub(super) shape: Shape,
    pub(super) elem: usize,
    pub(super) dst: Slot,
}

impl HingeRt {
    /// Take `other`'s record (last wrench, largest gap and when): the same
    /// hinge's, kept elsewhere meanwhile.
    pub(super) fn take_record(&mut self, other: &HingeRt) {
        self.last = other.last;
        self.max_gap_sq = other.max_gap_sq;
        self.max_gap_time = other.max_gap_time;
    }

    /// Keep `w`, computed at `t`, as the hinge's last wrench, and its gap if
    /// the largest so far.
    pub(super) fn note(&mut self, w: HingeWrench, t: f64) {
        self.last = w;
        if w.gap_sq > self.max_gap_sq || w.gap_sq.is_nan() {
            self.max_gap_sq = w.gap_sq;
            self.max_gap_time = t;
        }
    }

    /// The largest gap so far, m.
    pub fn max_gap(&self) -> f64 {
        self.max_gap_sq.sqrt()
    }

    /// The error of a gap beyond `max_gap` (or NaN) in the last wrench.
    pub(super) fn gap_error(&self, elements: [&str; 2], max_gap: f64) -> Option<StepError> {
        // a square this far below max_gap^2 has its root below max_gap
        // whatever the roundings: no root taken (NaN goes on)
        if self.last.gap_sq < 0.999_999 * max_gap * max_gap {
            return None;
        }
        let g = self.last.gap();
        (g.is_nan() || g > max_gap).then(|| StepError::Gap {
            hinge: self.name.clone(),
            ports: format!("{}.port - {}.port", elements[0], elements[1]),
            gap: g,
            max_gap,
        })
    }
}

/// The wrench of a hinge on its `from` port from both ports' outputs at
/// one time (`x y z vx vy vz`, and for a rigid mount `qw qx qy qz wx wy
/// wz` after them).
pub(super) fn hinge_wrench(law: &HingeLaw, from: &[f64], to: &[f64]) -> HingeWrench {
    if law.kind == HingeKind::Ball {
        law.ball_wrench(from, to)
    } else {
        law.wrench(
            &PortState::from_slice(from, true),
            &PortState::from_slice(to, true),
        )
    }
}

/// Put a hinge's wrench, times `sign` (+1 on `from`, -1 on `to`), into a
/// port's inputs (`Fx Fy Fz`, and `Mx My Mz` for a rigid mount).
pub(super) fn put_wrench(inputs: &mut [f64], w: &HingeWrench, sign: f64, rigid: bool) {
    for (x, f) in inputs.iter_mut().zip(w.f) {
        *x = sign * f;
    }
    if rigid {
        for (x, m) in inputs[3..].iter_mut().zip(w.m) {
            *x = sign * m;
        }
    }
}

#[derive(Clone, Copy)]
enum ColumnRt {
    Var(usize, Slot),
    Hinge(usize, HingeQuantity),
}

/// The recorded columns in order, in runs: columns that are consecutive
/// Real values of one element's recorded buffer are one copy (the default
/// layout's 105 columns are 32 runs: 24 of 1 to 7 values of an element,
/// 8 hinge quantities), the others one column each.
#[derive(Clone, Copy)]
enum ColumnRun {
    Reals {
        element: usize,
        from: usize,
        len: usize,
    },
    One(ColumnRt),
}

/// [`ColumnRun`]s of `columns`.
fn column_runs(columns: &[ColumnRt]) -> Vec<ColumnRun> {
    let mut runs: Vec<ColumnRun> = Vec::new();
    for &c in columns {
        if let ColumnRt::Var(e, Slot::Real(i)) = c {
            if let Some(ColumnRun::Reals { element, from, len }) = runs.last_mut()
                && *element == e
                && *from + *len == i
            {
                *len += 1;
            } else {
                runs.push(ColumnRun::Reals {
                    element: e,
                    from: i,
                    len: 1,
                });
            }
        } else {
            runs.push(ColumnRun::One(c));
        }
    }
    runs
}

/// Why a step failed.
#[derive(Debug, Clone, thiserror::Error)]
pub enum StepError {
    /// A call into an element failed.
    #[error("{error}")]
    Slave {
        element: String,
        #[source]
        error: SlaveError,
    },
    #[error(
        "element '{element}', variable '{variable}': the output is not finite; the run diverged"
    )]
    NonFinite { element: String, variable: String },
    #[error(
        "hinge '{hinge}' ({ports}): the gap between the ports is {gap:.4} m, beyond max_gap = {max_gap} m; the coupling diverged"
    )]
    Gap {
        hinge: String,
        ports: String,
        gap: f64,
        max_gap: f64,
    },
}

impl StepError {
    fn slave(element: &ElementRt, error: SlaveError) -> StepError {
        StepError::Slave {
            element: element.name.clone(),
            error,
        }
    }
}

/// The coupled system: elements, hinges, connections, signals, columns.
pub struct System {
    /// Boxed: a parallel step moves a worker's range to it as pointers,
    /// not as the elements' buffers' headers (~0.5 kB each, which would
    /// cross between the cores every step).
    pub elements: Vec<Box<ElementRt>>,
    pub hinges: Vec<HingeRt>,
    conns: Vec<ConnRt>,
    signals: Vec<SignalRt>,
    columns: Vec<ColumnRun>,
    /// Per element, for Gauss-Seidel: (hinge, true if the element is `from`).
    hinges_of: Vec<Vec<(usize, bool)>>,
    conns_into: Vec<Vec<usize>>,
    signals_into: Vec<Vec<usize>>,
    max_gap: f64,
    /// Set by a step in which an element ended the simulation (the
    /// earliest time reached if several did); the other elements finished
    /// that macro step.
    pub stop_request: Option<StopRequest>,
    /// Wall time inside the elements' fmi2Get* / fmi2Set* calls of the
    /// steps and the recording (serial steps, sampled as the doStep times
    /// are; a parallel step books its exchange in its stepping phase).
    pub exchange_time: Duration,
    /// Jacobi steps so far (every [`SAMPLE_EVERY`]-th is timed).
    steps: u64,
    policy: ParallelPolicy,
    /// Parallel Jacobi steps: set up on the first step asked for in
    /// parallel. Boxed: each step takes it out and puts it back (it and
    /// the system are borrowed apart), a pointer instead of ~600 bytes.
    parallel: Option<Box<Parallel>>,
}

/// One Jacobi step in this many is timed, element by element, and counts
/// for all of them in the elements' `step_time` and the stepping phase: a
/// clock reading costs about as much as the master's own work for an
/// element, so reading it around every call would double that work. A
/// sampled step of the default layout reads it 12 times (~30 ns each): one
/// step in 32 costs 0.35 % of the run, one in 8 cost 1.4 %, and a 100 s
/// run at 1 ms still times 3 125 steps of each element. The timed step is
/// the middle one of each block of 32 (the 17th, the 49th, ...): the first
/// step of a run, with its cold caches and first-call work, took up to 15
/// times a later one, and stood for 32 steps.
pub const SAMPLE_EVERY: u32 = 32;

/// The threads of parallel Jacobi steps and who chooses them.
struct Parallel {
    governor: Governor,
    /// Threads a step may use (1: every step is serial).
    threads: usize,
    pool: Option<Pool>,
    /// Where each thread's range of the elements ends (the main thread's
    /// first).
    bounds: Vec<usize>,
    /// The lanes of `bounds` while the system holds the elements (their
    /// coupling, without elements; empty until the first run of parallel
    /// steps).
    lanes: Vec<Lane>,
    /// The weight of the step the lanes are allowed to take, and what it
    /// is (the caller's next step must be that one).
    weight: u32,
    allowed: Planned,
}

/// A macro step as the run plans it: from `t` by `h`, and whether a
/// recorded row follows it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Planned {
    pub t: f64,
    pub h: f64,
    pub row: bool,
}

/// Take the lanes of `par` back if they hold the elements: the elements
/// into `elements`, in order, and the hinge records the lanes kept into
/// `hinges`.
#[allow(clippy::vec_box)]
fn settle(par: &mut Parallel, elements: &mut Vec<Box<ElementRt>>, hinges: &mut [HingeRt]) {
    let Some(pool) = par.pool.as_mut().filter(|p| p.lent()) else {
        return;
    };
    par.lanes = pool.settle();
    for lane in &mut par.lanes {
        for (k, record) in lane.hinge_records() {
            hinges[k].take_record(record);
        }
        elements.append(&mut lane.elements);
    }
}

/// The weight of the next of `steps` Jacobi steps, counted: [`SAMPLE_EVERY`]
/// for the sampled ones (the middle of each block), 0 for the others.
fn count_step(steps: &mut u64) -> u32 {
    let period = u64::from(SAMPLE_EVERY);
    let sampled = *steps % period == period / 2;
    *steps += 1;
    if sampled { SAMPLE_EVERY } else { 0 }
}

/// A new split is taken only when its costliest range costs this much
/// less than the current one's: an element that moves to another core
/// leaves its data in the old one's cache, and the costs measured on
/// different cores differ by more than the gain of a near tie.
const RESPLIT_GAIN: f64 = 0.9;

/// The cost of the costliest range of `bounds` (see [`split`]).
fn costliest(bounds: &[usize], cost: impl Fn(usize) -> f64) -> f64 {
    let mut start = 0;
    let mut worst = 0.0f64;
    for &end in bounds {
        worst = worst.max((start..end).map(&cost).sum());
        start = end;
    }
    worst
}

/// Split `n` elements of cost `cost(i)` into `bounds.len()` contiguous
/// non-empty ranges (`bounds[k]` the end of range `k`) so the most costly
/// range costs as little as it can: the least capacity a greedy fill fits
/// in, by bisection. Equal counts when nothing is measured yet.
fn split(n: usize, cost: impl Fn(usize) -> f64, bounds: &mut [usize]) {
    let parts = bounds.len();
    let total: f64 = (0..n).map(&cost).sum();
    let fill = |cap: f64, bounds: &mut [usize]| -> bool {
        let mut start = 0;
        for (p, b) in bounds.iter_mut().enumerate() {
            let left = parts - 1 - p;
            if left == 0 {
                *b = n;
                return (start..n).map(&cost).sum::<f64>() <= cap;
            }
            let mut end = start + 1;
            let mut sum = cost(start);
            while end < n - left && sum + cost(end) <= cap {
                sum += cost(end);
                end += 1;
            }
            *b = end;
            start = end;
        }
        true
    };
    if parts == 0 {
        return;
    }
    if total.is_nan() || total <= 0.0 {
        for (p, b) in bounds.iter_mut().enumerate() {
            *b = (p + 1) * n / parts;
        }
        return;
    }
    let (mut lo, mut hi) = ((0..n).map(&cost).fold(0.0, f64::max), total);
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if fill(mid, bounds) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    fill(hi, bounds);
}

fn hinge_law(h: &HingeSpec) -> HingeLaw {
    HingeLaw {
        kind: h.kind,
        k: h.stiffness,
        c: h.damping,
        k_rot: h.rot_stiffness,
        c_rot: h.rot_damping,
    }
}

impl System {
    /// Lay out the buffers for `resolved`; `slaves[i]` runs element `i`.
    /// `columns` are the recorded columns (the layout's, plus any a plot
    /// needs).
    pub fn new(resolved: &Resolved, slaves: Vec<Box<dyn Slave>>, columns: &[Column]) -> System {
        let mut elements: Vec<Box<ElementRt>> = resolved
            .elements
            .iter()
            .zip(slaves)
            .map(|(e, s)| Box::new(ElementRt::new(e.name.clone(), s)))
            .collect();
        let n = elements.len();
        let mut hinges = Vec::new();
        let mut hinges_of = vec![Vec::new(); n];
        for (k, h) in resolved.hinges.iter().enumerate() {
            let mut slot = |end: &HingeEnd| {
                let e = &mut elements[end.element];
                PortSlot {
                    elem: end.element,
                    out: e.outputs.reals(&end.port.kinematics()),
                    inp: e.inputs.reals(&end.port.wrench()),
                }
            };
            let from = slot(&h.from);
            let to = slot(&h.to);
            hinges_of[from.elem].push((k, true));
            hinges_of[to.elem].push((k, false));
            hinges.push(HingeRt {
                name: h.spec.name.clone(),
                law: hinge_law(&h.spec),
                from,
                to,
                last: HingeWrench::default(),
                max_gap_sq: 0.0,
                max_gap_time: resolved.layout.run.start,
            });
        }
        let mut conns = Vec::new();
        let mut conns_into = vec![Vec::new(); n];
        for c in &resolved.connections {
            let src = elements[c.from.element].outputs.slot(c.from.vr, c.from.ty);
            let dst = elements[c.to.element].inputs.slot(c.to.vr, c.to.ty);
            conns_into[c.to.element].push(conns.len());
            conns.push(ConnRt {
                from_elem: c.from.element,
                src,
                to_elem: c.to.element,
                dst,
            });
        }
        let mut signals = Vec::new();
        let mut signals_into = vec![Vec::new(); n];
        for s in &resolved.signals {
            let dst = elements[s.to.element].inputs.slot(s.to.vr, s.to.ty);
            signals_into[s.to.element].push(signals.len());
            signals.push(SignalRt {
                shape: s.shape.clone(),
                elem: s.to.element,
                dst,
            });
        }
        let columns: Vec<ColumnRt> = columns
            .iter()
            .map(|c| match c {
                Column::Var { id, .. } => {
                    ColumnRt::Var(id.element, elements[id.element].recorded.slot(id.vr, id.ty))
                }
                Column::Hinge {
                    hinge, quantity, ..
                } => ColumnRt::Hinge(*hinge, *quantity),
            })
            .collect();
        let columns = column_runs(&columns);
        for e in &mut elements {
            e.allocate();
        }
        System {
            elements,
            hinges,
            conns,
            signals,
            columns,
            hinges_of,
            conns_into,
            signals_into,
            max_gap: resolved.layout.run.max_gap,
            stop_request: None,
            exchange_time: Duration::ZERO,
            steps: 0,
            policy: ParallelPolicy::Governed,
            parallel: None,
        }
    }

    fn port_state(&self, p: PortSlot, rot: bool) -> PortState {
        let e = &self.elements[p.elem];
        PortState::from_slice(&e.outputs.real.values[p.out..], rot)
    }

    /// Compute hinge `k`'s wrench from the current outputs; tracks its
    /// largest gap (at time `t`).
    fn compute_hinge(&mut self, k: usize, t: f64) -> HingeWrench {
        self.compute_hinge_predicted(k, t, None)
    }

    /// As [`Self::compute_hinge`], with one side (`Some((is_from, dt))`)
    /// first predicted `dt` ahead: Gauss-Seidel's element about to step,
    /// whose partner has already stepped, so both sides meet at `t + h`.
    fn compute_hinge_predicted(
        &mut self,
        k: usize,
        t: f64,
        predict: Option<(bool, f64)>,
    ) -> HingeWrench {
        let h = &self.hinges[k];
        let w = if predict.is_none() {
            let at = |p: PortSlot| &self.elements[p.elem].outputs.real.values[p.out..];
            hinge_wrench(&h.law, at(h.from), at(h.to))
        } else {
            let rot = h.law.kind == HingeKind::Rigid;
            let (mut from, mut to) = (self.port_state(h.from, rot), self.port_state(h.to, rot));
            match predict {
                Some((true, dt)) => from = from.predicted(dt),
                Some((false, dt)) => to = to.predicted(dt),
                None => {}
            }
            h.law.wrench(&from, &to)
        };
        self.hinges[k].note(w, t);
        w
    }

    fn apply_hinge(&mut self, k: usize, from_side: bool, to_side: bool) {
        let h = &self.hinges[k];
        let (w, from, to, rot) = (h.last, h.from, h.to, h.law.kind == HingeKind::Rigid);
        let mut put = |p: PortSlot, sign: f64| {
            put_wrench(
                &mut self.elements[p.elem].inputs.real.values[p.inp..],
                &w,
                sign,
                rot,
            );
        };
        if from_side {
            put(from, 1.0);
        }
        if to_side {
            put(to, -1.0);
        }
    }

    fn apply_connection(&mut self, i: usize) {
        let c = &self.conns[i];
        // the types agree (checked); Integers and Booleans pass exactly
        // through an f64
        let v = self.elements[c.from_elem].outputs.get(c.src);
        self.elements[c.to_elem].inputs.put(c.dst, v);
    }

    fn apply_signal(&mut self, i: usize, t: f64) {
        let s = &self.signals[i];
        let v = s.shape.at(t);
        self.elements[s.elem].inputs.put(s.dst, v);
    }

    /// Set only the signal-driven inputs, to their values at `t` (before
    /// initialization mode, when nothing else is known yet).
    pub fn set_signal_start_values(&mut self, t: f64) -> Result<(), StepError> {
        for s in &self.signals {
            let e = &mut self.elements[s.elem];
            e.inputs
                .write_one(e.slave.as_mut(), s.dst, s.shape.at(t))
                .map_err(|error| StepError::slave(e, error))?;
        }
        Ok(())
    }

    /// Compute every input from the current outputs (Jacobi, and start).
    pub fn couple_all(&mut self, t: f64) -> Result<(), StepError> {
        for k in 0..self.hinges.len() {
            self.compute_hinge(k, t);
            self.apply_hinge(k, true, true);
        }
        for i in 0..self.conns.len() {
            self.apply_connection(i);
        }
        for i in 0..self.signals.len() {
            self.apply_signal(i, t);
        }
        self.check_gaps()
    }

    fn check_gaps(&self) -> Result<(), StepError> {
        for h in &self.hinges {
            let names = [h.from.elem, h.to.elem].map(|i| self.elements[i].name.as_str());
            if let Some(e) = h.gap_error(names, self.max_gap) {
                return Err(e);
            }
        }
        Ok(())
    }

    /// The value each connection last put on its input, in connection
    /// order (into `out`).
    pub fn connection_values(&self, out: &mut Vec<f64>) {
        out.clear();
        out.extend(
            self.conns
                .iter()
                .map(|c| self.elements[c.to_elem].inputs.get(c.dst)),
        );
    }

    /// Read the coupling outputs of every element and check them.
    pub fn read_all(&mut self) -> Result<(), StepError> {
        for e in &mut self.elements {
            e.read_outputs()
                .map_err(|error| StepError::slave(e, error))?;
        }
        self.check_finite()
    }

    fn check_finite(&self) -> Result<(), StepError> {
        self.elements.iter().try_for_each(|e| finite(e))
    }

    /// Set every element's inputs.
    pub fn write_all(&mut self) -> Result<(), StepError> {
        for e in &mut self.elements {
            e.write_inputs()
                .map_err(|error| StepError::slave(e, error))?;
        }
        Ok(())
    }

    /// How parallel Jacobi steps are chosen (before the first step).
    pub fn set_parallel_policy(&mut self, policy: ParallelPolicy) {
        self.policy = policy;
        self.parallel = None;
    }

    /// Threads the parallel steps used (1 when every step was serial), how
    /// many steps ran in parallel, and in how many runs (the elements
    /// handed to the lanes and back).
    pub fn parallel_use(&self) -> (usize, u64, u64) {
        match &self.parallel {
            Some(p) if p.governor.parallel_steps > 0 => (
                p.pool.as_ref().map_or(1, Pool::threads),
                p.governor.parallel_steps,
                p.pool.as_ref().map_or(0, Pool::lends),
            ),
            _ => (1, 0, 0),
        }
    }

    /// The weight of the next Jacobi step, counting it.
    fn next_weight(&mut self) -> u32 {
        count_step(&mut self.steps)
    }

    /// One Jacobi macro step, `step` (outputs at its start already read).
    /// `next`: the step after this one, when the run takes it right after
    /// (a row between is taken from the lanes, [`Self::record`]): a run of
    /// parallel steps then goes on without the elements coming back to
    /// this thread.
    /// Returns the wall time of the stepping phase (of sampled steps, each
    /// counted [`SAMPLE_EVERY`] times; zero for the others).
    pub fn step_jacobi(
        &mut self,
        step: Planned,
        parallel: bool,
        next: Option<Planned>,
    ) -> Result<Duration, StepError> {
        let Planned { t, h, row } = step;
        if parallel && self.elements.len() > 1 || self.lent() {
            let mut par = self.parallel.take().unwrap_or_else(|| {
                let threads = step_threads(self.elements.len());
                Box::new(Parallel {
                    governor: Governor::new(self.policy),
                    threads,
                    pool: None,
                    bounds: vec![0; threads],
                    lanes: Vec::new(),
                    weight: 0,
                    allowed: step,
                })
            });
            let r = if par.pool.as_ref().is_some_and(Pool::lent) {
                // the last step allowed this one on the lanes
                debug_assert_eq!(par.allowed, step, "the step the last one announced");
                self.step_lanes(&mut par, next)
            } else if par.threads > 1 && par.governor.next_parallel() {
                let weight = self.next_weight();
                par.weight = weight;
                self.lend(&mut par, StepOrder { t, h, weight, row });
                self.step_lanes(&mut par, next)
            } else {
                let r = self.couple_all(t).and_then(|()| {
                    let weight = self.next_weight();
                    self.step_serial(t, h, weight)
                });
                // one thread (one CPU): nothing to choose, nothing to time
                if par.threads > 1 {
                    par.governor.step_done();
                }
                r
            };
            self.parallel = Some(par);
            return r;
        }
        self.couple_all(t)?;
        let weight = self.next_weight();
        self.step_serial(t, h, weight)
    }

    /// A run of parallel steps holds the elements (see [`Self::settle`]).
    fn lent(&self) -> bool {
        self.parallel
            .as_ref()
            .and_then(|p| p.pool.as_ref())
            .is_some_and(Pool::lent)
    }

    /// End a run of parallel steps: the elements come back from the lanes
    /// (with the hinges' records). Every other use of the elements needs
    /// them here; `step_jacobi` settles when the run does not go on.
    pub fn settle(&mut self) {
        if let Some(par) = &mut self.parallel {
            settle(par, &mut self.elements, &mut self.hinges);
        }
    }

    /// Start a run of parallel steps: split the elements by their measured
    /// cost, hand each lane its range, allow the first step, `order`.
    fn lend(&mut self, par: &mut Parallel, order: StepOrder) {
        let n = self.elements.len();
        let pool = par.pool.get_or_insert_with(|| {
            let boards = Boards {
                outputs: Board::new(&self.elements, |e| &e.outputs),
                rows: Board::new(&self.elements, |e| &e.recorded),
            };
            Pool::start(par.threads - 1, boards)
        });
        let threads = pool.threads();
        let cost = |i: usize| self.elements[i].cost;
        let mut bounds = vec![0; threads];
        split(n, cost, &mut bounds);
        let fresh = par.bounds.len() != threads || par.bounds.last() != Some(&n);
        if fresh || costliest(&bounds, cost) < RESPLIT_GAIN * costliest(&par.bounds, cost) {
            par.bounds = bounds;
            par.lanes.clear();
        }
        if par.lanes.is_empty() {
            let names: Vec<&str> = self.elements.iter().map(|e| e.name.as_str()).collect();
            let mut first = 0;
            for &end in &par.bounds {
                par.lanes.push(Lane::new(
                    first..end,
                    &self.hinges,
                    &names,
                    &self.conns,
                    &self.signals,
                    self.max_gap,
                ));
                first = end;
            }
        }
        // hand out the ranges from the tail, so each is a drain of the end
        for lane in par.lanes.iter_mut().rev() {
            lane.elements.extend(self.elements.drain(lane.first..));
            lane.refresh_records(&self.hinges);
        }
        pool.lend(std::mem::take(&mut par.lanes), order);
    }

    /// The main thread's part of a parallel step on the lanes (see
    /// `worker.rs`); the stepping phase is the wall time of all of it.
    fn step_lanes(
        &mut self,
        par: &mut Parallel,
        next: Option<Planned>,
    ) -> Result<Duration, StepError> {
        // the clock only on sampled steps (a read costs ~30 ns here, on
        // the path every lane waits for)
        let start = (par.weight > 0).then(Instant::now);
        let Parallel { governor, pool, .. } = par;
        let pool = pool.as_mut().expect("lent to a pool");
        let steps = &mut self.steps;
        let mut goes_on = false;
        let mut next_weight = 0;
        let done = pool.step(|running| {
            governor.parallel_step_done(running);
            let Planned { t, h, row } = next?;
            if !governor.next_parallel() {
                return None;
            }
            goes_on = true;
            let weight = count_step(steps);
            next_weight = weight;
            Some(StepOrder { t, h, weight, row })
        });
        if goes_on {
            par.weight = next_weight;
            par.allowed = next.unwrap_or_default();
        }
        if !goes_on || done.error.is_some() || done.stop.is_some() {
            settle(par, &mut self.elements, &mut self.hinges);
        }
        // a failure of the row after the step: the record, on the elements
        // now back here, meets it again (as a serial run's record does)
        if let Some(error) = done.error
            && !done.row_failed
        {
            return Err(error);
        }
        if let Some(stop) = done.stop {
            StopRequest::keep_earliest(&mut self.stop_request, stop.element, stop.time);
        }
        Ok(start.map_or(Duration::ZERO, |s| {
            clock::less_readings(s.elapsed(), 1) * SAMPLE_EVERY
        }))
    }

    /// Set, step and read every element here, in order; the stepping phase
    /// is the time inside doStep.
    fn step_serial(&mut self, t: f64, h: f64, weight: u32) -> Result<Duration, StepError> {
        let mut phase = Duration::ZERO;
        for (i, e) in self.elements.iter_mut().enumerate() {
            let stepped = e
                .exchange_and_step(t, h, weight)
                .map_err(|error| StepError::slave(e, error))?;
            // (zero but on the timed steps: no sums of durations then)
            if weight > 0 {
                phase += stepped.step;
                self.exchange_time += stepped.exchange;
            }
            if let Some(ts) = stepped.stop {
                StopRequest::keep_earliest(&mut self.stop_request, i, ts);
            }
        }
        self.check_finite()?;
        Ok(phase)
    }

    /// One Gauss-Seidel macro step from `t`, elements in layout order.
    ///
    /// A hinge to an element that has already stepped sees that side at
    /// `t + h`; this element's side is then predicted to `t + h` at its
    /// velocity, so the two meet at one time. Without the prediction the
    /// gap would hold the partner's whole motion over the step (2.8 mm at
    /// 2.8 m/s and 1 ms: 28 kN through a 1e7 N/m hitch) and the coupling
    /// would ring up and diverge.
    pub fn step_gauss_seidel(&mut self, t: f64, h: f64) -> Result<Duration, StepError> {
        let mut phase = Duration::ZERO;
        for i in 0..self.elements.len() {
            for j in 0..self.hinges_of[i].len() {
                let (k, is_from) = self.hinges_of[i][j];
                let partner = if is_from {
                    self.hinges[k].to.elem
                } else {
                    self.hinges[k].from.elem
                };
                let predict = (partner < i).then_some((is_from, h));
                self.compute_hinge_predicted(k, t, predict);
                self.apply_hinge(k, is_from, !is_from);
            }
            for j in 0..self.conns_into[i].len() {
                self.apply_connection(self.conns_into[i][j]);
            }
            for j in 0..self.signals_into[i].len() {
                self.apply_signal(self.signals_into[i][j], t);
            }
            self.check_gaps()?;
            let e = &mut self.elements[i];
            let set = Instant::now();
            e.write_inputs().map_err(|x| StepError::slave(e, x))?;
            let before = e.step_time;
            let stepped = e.timed_step(t, h);
            let stepping = e.step_time - before;
            phase += stepping;
            let stop = e.after_step(stepped).map_err(|x| StepError::slave(e, x))?;
            // the interval holds its own reading and the two of the timed
            // step, of which `stepping` already has one taken off
            self.exchange_time += clock::less_readings(set.elapsed().saturating_sub(stepping), 3);
            finite(&self.elements[i])?;
            if let Some(ts) = stop {
                StopRequest::keep_earliest(&mut self.stop_request, i, ts);
            }
        }
        Ok(phase)
    }

    /// Fill `row` with the recorded columns at the current state (hinge
    /// quantities from the current outputs; `t` is the row's time).
    pub fn record(&mut self, t: f64, row: &mut [f64]) -> Result<(), StepError> {
        let lent = self
            .parallel
            .as_ref()
            .and_then(|p| p.pool.as_ref())
            .filter(|p| p.lent());
        if let Some(pool) = lent {
            // the lanes read the recorded values after the step (it was
            // planned as one a row follows) and published them with the
            // outputs; the hinges' wrenches at t are those the lanes work
            // out, and note, as the next step starts
            let (boards, parity) = pool.last_step();
            let wrench = |k: usize| {
                let h = &self.hinges[k];
                let n = h.law.port_len();
                let (mut a, mut b) = ([0.0; 13], [0.0; 13]);
                let from = boards.outputs.port(h.from, n, parity, &mut a);
                let to = boards.outputs.port(h.to, n, parity, &mut b);
                hinge_wrench(&h.law, from, to)
            };
            fill_row(
                &self.columns,
                row,
                |e, from, out| {
                    for (k, x) in out.iter_mut().enumerate() {
                        *x = boards.rows.real(e, parity, from + k);
                    }
                },
                |e, slot| boards.rows.get(e, parity, slot),
                wrench,
            );
            return Ok(());
        }
        let read = Instant::now();
        for e in &mut self.elements {
            recorded(e)?;
        }
        self.exchange_time += clock::less_readings(read.elapsed(), 1);
        for k in 0..self.hinges.len() {
            self.compute_hinge(k, t);
        }
        let elements = &self.elements;
        fill_row(
            &self.columns,
            row,
            |e, from, out| {
                out.copy_from_slice(&elements[e].recorded.real.values[from..][..out.len()])
            },
            |e, slot| elements[e].recorded.get(slot),
            |k| self.hinges[k].last,
        );
        Ok(())
    }

    /// The slaves, mutably, indexed like the elements.
    pub fn slaves_mut(&mut self) -> Vec<&mut dyn Slave> {
        self.elements
            .iter_mut()
            .map(|e| &mut *e.slave as &mut dyn Slave)
            .collect()
    }
}

/// Fill `row` by `columns`: `reals(element, from, out)` copies a run of an
/// element's recorded Reals into `out`, `var(element, slot)` gives one
/// recorded value, `wrench(k)` hinge `k`'s wrench at the row's time (asked
/// once for the consecutive quantities of one hinge).
fn fill_row(
    columns: &[ColumnRun],
    row: &mut [f64],
    reals: impl Fn(usize, usize, &mut [f64]),
    var: impl Fn(usize, Slot) -> f64,
    wrench: impl Fn(usize) -> HingeWrench,
) {
    let mut at = 0;
    let mut last: Option<(usize, HingeWrench)> = None;
    for run in columns {
        match *run {
            ColumnRun::Reals { element, from, len } => {
                reals(element, from, &mut row[at..at + len]);
                at += len;
            }
            ColumnRun::One(c) => {
                row[at] = match c {
                    ColumnRt::Var(e, slot) => var(e, slot),
                    ColumnRt::Hinge(k, q) => {
                        let w = match last {
                            Some((j, w)) if j == k => w,
                            _ => wrench(k),
                        };
                        last = Some((k, w));
                        match q {
                            HingeQuantity::Fx => w.f[0],
                            HingeQuantity::Fy => w.f[1],
                            HingeQuantity::Fz => w.f[2],
                            HingeQuantity::Mx => w.m[0],
                            HingeQuantity::My => w.m[1],
                            HingeQuantity::Mz => w.m[2],
                            HingeQuantity::Gap => w.gap(),
                        }
                    }
                };
                at += 1;
            }
        }
    }
}

/// Read `e`'s recorded values and check that they are finite, as a row
/// does.
pub(super) fn recorded(e: &mut ElementRt) -> Result<(), StepError> {
    e.read_recorded()
        .map_err(|error| StepError::slave(e, error))?;
    match e.non_finite_recorded() {
        None => Ok(()),
        Some(v) => Err(StepError::NonFinite {
            element: e.name.clone(),
            variable: v.to_string(),
        }),
    }
}

/// An element's Real outputs are all finite, or which one is not.
pub(super) fn finite(e: &ElementRt) -> Result<(), StepError> {
    match e.non_finite() {
        None => Ok(()),
        Some(v) => Err(StepError::NonFinite {
            element: e.name.clone(),
            variable: v.to_string(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::{ColumnRt, ColumnRun, HingeQuantity, Slot, column_runs};
    use super::{HingeRt, HingeWrench, PortSlot, SAMPLE_EVERY, count_step, split};
    use crate::coupling::hinge::HingeLaw;
    use crate::layout::HingeKind;

    /// The gap check compares squares and takes the root only near the
    /// limit: it must say what `gap > max_gap` (or a NaN gap) says of the
    /// root itself, also for squares within an ulp or two of max_gap^2, for
    /// limits from a micrometre to a kilometre; and the largest gap kept is
    /// the root of the largest square.
    #[test]
    fn the_gap_check_on_squares_is_the_check_on_the_gap() {
        let port = PortSlot {
            elem: 0,
            out: 0,
            inp: 0,
        };
        let mut hinge = HingeRt {
            name: "h".into(),
            law: HingeLaw {
                kind: HingeKind::Ball,
                k: 1.0,
                c: 1.0,
                k_rot: 0.0,
                c_rot: 0.0,
            },
            from: port,
            to: port,
            last: HingeWrench::default(),
            max_gap_sq: 0.0,
            max_gap_time: 0.0,
        };
        let mut checked = 0;
        for max_gap in [1e-6_f64, 3e-3, 0.05, 0.1, 1.0, 7.3, 1e3] {
            let m2 = max_gap * max_gap;
            let mut squares = vec![0.0, 0.5 * m2, 0.999_998 * m2, 1.000_002 * m2, 4.0 * m2];
            // every double from 64 ulps below max_gap^2 to 64 above
            let mut s = m2;
            for _ in 0..64 {
                s = s.next_down();
            }
            for _ in 0..129 {
                squares.push(s);
                s = s.next_up();
            }
            squares.push(f64::NAN);
            squares.push(f64::INFINITY);
            for (i, &gap_sq) in squares.iter().enumerate() {
                hinge.note(
                    HingeWrench {
                        gap_sq,
                        ..HingeWrench::default()
                    },
                    i as f64,
                );
                let g = gap_sq.sqrt();
                let beyond = g.is_nan() || g > max_gap;
                assert_eq!(
                    hinge.gap_error(["a", "b"], max_gap).is_some(),
                    beyond,
                    "max_gap {max_gap}, gap^2 {gap_sq:e}"
                );
                checked += usize::from(beyond);
            }
        }
        // the near ones were on both sides
        assert!(checked > 7 * 64, "{checked}");
        // NaN, once seen, stays the largest (as a NaN root did)
        assert!(hinge.max_gap().is_nan());
        hinge.max_gap_sq = 0.0;
        for (i, g) in [0.3, 2.0, 1.5].into_iter().enumerate() {
            hinge.note(
                HingeWrench {
                    gap_sq: g * g,
                    ..HingeWrench::default()
                },
                i as f64,
            );
        }
        assert_eq!((hinge.max_gap(), hinge.max_gap_time), (2.0, 1.0));
    }

    /// The timed steps are the middles of the blocks of [`SAMPLE_EVERY`]:
    /// never the first step of a run (its cold start stood for 32 steps),
    /// and their weights add up to the steps run within half a block.
    #[test]
    fn the_timed_steps_stand_for_the_steps_run() {
        let mut steps = 0;
        let mut counted = 0u64;
        for n in 1..=100_000u64 {
            let weight = count_step(&mut steps);
            assert_eq!(
                weight > 0,
                n == 17 || (n > 17 && (n - 17) % 32 == 0),
                "step {n}"
            );
            counted += u64::from(weight);
            let half = u64::from(SAMPLE_EVERY / 2);
            assert!(counted.abs_diff(n) <= half, "{counted} for {n} steps");
        }
        assert_eq!(counted, 100_000);
    }

    /// Consecutive Real slots of one element make one run; anything else
    /// (another element, a gap, a hinge, an Integer) starts a new one, and
    /// the runs cover the columns in order.
    #[test]
    fn column_runs_join_consecutive_reals_of_one_element() {
        let columns = [
            ColumnRt::Var(0, Slot::Real(0)),
            ColumnRt::Var(0, Slot::Real(1)),
            ColumnRt::Var(0, Slot::Real(2)),
            ColumnRt::Var(1, Slot::Real(3)),
            ColumnRt::Hinge(0, HingeQuantity::Fx),
            ColumnRt::Var(1, Slot::Real(4)),
            ColumnRt::Var(1, Slot::Real(6)),
            ColumnRt::Var(1, Slot::Integer(0)),
            ColumnRt::Var(1, Slot::Real(7)),
        ];
        let runs: Vec<String> = column_runs(&columns)
            .iter()
            .map(|r| match r {
                ColumnRun::Reals { element, from, len } => format!("{element}:{from}+{len}"),
                ColumnRun::One(ColumnRt::Hinge(..)) => "hinge".into(),
                ColumnRun::One(ColumnRt::Var(..)) => "var".into(),
            })
            .collect();
        assert_eq!(
            runs,
            ["0:0+3", "1:3+1", "hinge", "1:4+1", "1:6+1", "var", "1:7+1"]
        );
    }

    /// The ranges of the parallel steps: contiguous, non-empty, covering
    /// every element, the costliest as cheap as a contiguous split allows
    /// (checked against every split by brute force).
    #[test]
    fn split_balances_the_measured_costs() {
        let cases: [&[f64]; 5] = [
            &[1.0, 1.0],
            &[1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
            &[3.0, 1.0, 1.0, 1.0],
            &[1.4, 1.3, 1.5, 5.0, 0.2, 0.2, 0.9],
            &[0.0, 0.0, 0.0],
        ];
        for costs in cases {
            let n = costs.len();
            for parts in 1..=n.min(3) {
                let mut bounds = vec![0; parts];
                split(n, |i| costs[i], &mut bounds);
                assert_eq!(bounds[parts - 1], n);
                let mut start = 0;
                let mut worst = 0.0f64;
                for &b in &bounds {
                    assert!(b > start, "{costs:?} into {parts}: {bounds:?}");
                    worst = worst.max(costs[start..b].iter().sum());
                    start = b;
                }
                // the best contiguous split, by brute force (parts <= 3)
                let mut best = f64::INFINITY;
                let sum = |a: usize, b: usize| costs[a..b].iter().sum::<f64>();
                match parts {
                    1 => best = sum(0, n),
                    2 => {
                        for a in 1..n {
                            best = best.min(sum(0, a).max(sum(a, n)));
                        }
                    }
                    _ => {
                        for a in 1..n - 1 {
                            for b in a + 1..n {
                                best = best.min(sum(0, a).max(sum(a, b)).max(sum(b, n)));
                            }
                        }
                    }
                }
                assert!(
                    worst <= best * (1.0 + 1e-9) + 1e-12,
                    "{costs:?} into {parts}: {bounds:?} costs {worst}, best {best}"
                );
            }
        }
    }
}

//! A lane: one thread's contiguous range of the elements in a run of
//! parallel Jacobi steps, coupled and stepped by that thread on its own.
//!
//! Each lane computes its own elements' inputs (the hinges with an end in
//! the lane, the connections and signals into it) from the outputs of
//! every element at the step's start: its own from their buffers, the
//! others' from the [`Board`], where every lane publishes its elements'
//! outputs after each step. A lane may take step `k` once every lane has
//! published the outputs of step `k - 1`, so the threads meet once per
//! step, each waiting only for the others' outputs to cross to its core,
//! instead of handing the whole coupling to one thread and back (twice
//! the crossing, plus the coupling, every step). The values, and so the
//! results, are those of serial Jacobi steps: every input is computed by
//! the same functions from the same outputs.
//!
//! The board holds two sets of outputs, for even and odd steps: step `k`
//! reads set `k % 2` and writes set `(k + 1) % 2`, which nobody reads
//! until every lane is past step `k`.
//!
//! A step that a recorded row follows is planned as one ([`StepOrder`]'s
//! `row`): each lane then also reads its elements' recorded values and
//! publishes them on a second board of the same shape, from which the
//! main thread fills the row while the lanes take the next step (which
//! writes the other set), so a row does not hand the elements back.

use std::sync::atomic::{AtomicU64, Ordering};

use crossbeam_utils::CachePadded;

use super::algorithm::{
    ConnRt, HingeRt, PortSlot, SignalRt, StepError, StopRequest, finite, hinge_wrench, put_wrench,
    recorded,
};
use super::element::{ElementRt, Slot, Values};
use super::worker::StepOrder;
use crate::layout::HingeKind;

/// Every element's coupling outputs (or, for the rows, its recorded
/// values), for even and odd steps, as bits of `f64` (Integers and
/// Booleans as the numbers `Values::get` gives).
pub(super) struct Board {
    /// Per element, its two sets, each in lines of its own: the sets one
    /// lane writes in a step never share a line with another lane's (as
    /// separate allocations side by side on the heap would at their ends),
    /// which would cost a crossing each way and step.
    cells: Vec<[Vec<Line>; 2]>,
    /// Per element, where its Integer and its Boolean outputs start.
    offsets: Vec<(usize, usize)>,
}

/// 16 values, 128 bytes: the pair of cache lines a CPU fetches together.
type Line = CachePadded<[AtomicU64; LINE]>;
const LINE: usize = 16;

impl Board {
    /// Port `p`'s `n` outputs in set `parity`, copied into `buf`.
    pub(super) fn port<'b>(
        &self,
        p: PortSlot,
        n: usize,
        parity: usize,
        buf: &'b mut [f64; 13],
    ) -> &'b [f64] {
        for (k, x) in buf[..n].iter_mut().enumerate() {
            *x = self.real(p.elem, parity, p.out + k);
        }
        &buf[..n]
    }

    /// The board of each element's `which` values.
    pub(super) fn new(elements: &[Box<ElementRt>], which: fn(&ElementRt) -> &Values) -> Board {
        let mut cells = Vec::with_capacity(elements.len());
        let mut offsets = Vec::with_capacity(elements.len());
        for e in elements {
            let o = which(e);
            let (nr, ni, nb) = (
                o.real.values.len(),
                o.int.values.len(),
                o.boolean.values.len(),
            );
            let lines = (nr + ni + nb).div_ceil(LINE);
            let set = || {
                (0..lines)
                    .map(|_| CachePadded::new(std::array::from_fn(|_| AtomicU64::new(0))))
                    .collect()
            };
            cells.push([set(), set()]);
            offsets.push((nr, nr + ni));
        }
        Board { cells, offsets }
    }

    /// Write element `i`'s values `o` into set `parity`.
    pub(super) fn publish(&self, i: usize, parity: usize, o: &Values) {
        let cell = &self.cells[i][parity];
        let values = o
            .real
            .values
            .iter()
            .copied()
            .chain(o.int.values.iter().map(|&v| f64::from(v)))
            .chain(o.boolean.values.iter().map(|&b| f64::from(u8::from(b))));
        for (c, v) in cell.iter().flat_map(|line| line.iter()).zip(values) {
            c.store(v.to_bits(), Ordering::Relaxed);
        }
    }

    pub(super) fn real(&self, i: usize, parity: usize, at: usize) -> f64 {
        let line = &self.cells[i][parity][at / LINE];
        f64::from_bits(line[at % LINE].load(Ordering::Relaxed))
    }

    pub(super) fn get(&self, i: usize, parity: usize, slot: Slot) -> f64 {
        let (ints, bools) = self.offsets[i];
        let at = match slot {
            Slot::Real(k) => k,
            Slot::Integer(k) => ints + k,
            Slot::Boolean(k) => bools + k,
        };
        self.real(i, parity, at)
    }
}

/// A hinge with at least one end in the lane.
struct LaneHinge {
    /// Its index in the system.
    index: usize,
    /// Its name, law and ports, and, when the lane has its `from` end, its
    /// record (last wrench, largest gap): the lane checks its gap.
    hinge: HingeRt,
    owner: bool,
    /// The ends in this lane, which it sets.
    set_from: bool,
    set_to: bool,
    /// The names of both ends' elements, for a gap error.
    names: [String; 2],
}

/// What one lane step gave.
pub(super) enum LaneOutcome {
    Done,
    /// An element ended the simulation (the earliest in the lane).
    Stopped(StopRequest),
    /// The first failure, and how it ranks against other lanes' (see
    /// [`Lane::step`]).
    Failed(Rank, StepError),
}

/// Which of several failures in one step a serial step would have met
/// first: a hinge gap (found before any element steps), then a failing
/// element (in element order), then a non-finite output (checked once all
/// have stepped), then, at a row, a recorded value that could not be read
/// or is not finite ([`ROW_RANK`], in element order).
pub(super) type Rank = (u8, usize);

/// The rank of a failure of the row after a step: the record that follows
/// meets it again, in the main thread, as a serial run would.
pub(super) const ROW_RANK: u8 = 3;

/// The boards of a pool: the coupling outputs of every step, and the
/// recorded values of the steps that end at a row.
pub(super) struct Boards {
    pub(super) outputs: Board,
    pub(super) rows: Board,
}

/// One thread's share of the elements and of the coupling.
#[derive(Default)]
pub(super) struct Lane {
    /// The index of its first element in the system.
    pub(super) first: usize,
    #[allow(clippy::vec_box)] // moved between threads as pointers
    pub(super) elements: Vec<Box<ElementRt>>,
    hinges: Vec<LaneHinge>,
    conns: Vec<ConnRt>,
    signals: Vec<SignalRt>,
    max_gap: f64,
    /// What the last step gave.
    pub(super) outcome: Option<LaneOutcome>,
}

/// The source of the outputs at a step's start: the lane's own buffers or
/// the board.
struct Outputs<'a> {
    first: usize,
    own: &'a [Box<ElementRt>],
    board: &'a Board,
    parity: usize,
}

impl Outputs<'_> {
    fn own(&self, i: usize) -> Option<&ElementRt> {
        i.checked_sub(self.first)
            .and_then(|k| self.own.get(k))
            .map(|e| &**e)
    }

    /// A port's outputs (6, or 13 for a rigid mount) into `buf`.
    fn port<'b>(&'b self, p: PortSlot, n: usize, buf: &'b mut [f64; 13]) -> &'b [f64] {
        match self.own(p.elem) {
            Some(e) => &e.outputs.real.values[p.out..p.out + n],
            None => self.board.port(p, n, self.parity, buf),
        }
    }

    fn get(&self, i: usize, slot: Slot) -> f64 {
        match self.own(i) {
            Some(e) => e.outputs.get(slot),
            None => self.board.get(i, self.parity, slot),
        }
    }
}

impl Lane {
    /// The lane of elements `range` of a system with these hinges
    /// (`names`: of its elements), connections and signals; its elements
    /// come when it is lent.
    pub(super) fn new(
        range: std::ops::Range<usize>,
        hinges: &[HingeRt],
        names: &[&str],
        conns: &[ConnRt],
        signals: &[SignalRt],
        max_gap: f64,
    ) -> Lane {
        let first = range.start;
        let hinges = hinges
            .iter()
            .enumerate()
            .filter_map(|(index, h)| {
                let (set_from, set_to) = (range.contains(&h.from.elem), range.contains(&h.to.elem));
                (set_from || set_to).then(|| LaneHinge {
                    index,
                    hinge: h.clone(),
                    owner: set_from,
                    set_from,
                    set_to,
                    names: [names[h.from.elem].to_string(), names[h.to.elem].to_string()],
                })
            })
            .collect();
        Lane {
            first,
            elements: Vec::new(),
            hinges,
            conns: conns
                .iter()
                .filter(|c| range.contains(&c.to_elem))
                .copied()
                .collect(),
            signals: signals
                .iter()
                .filter(|s| range.contains(&s.elem))
                .cloned()
                .collect(),
            max_gap,
            outcome: None,
        }
    }

    /// Take the records of the hinges this lane checks from the system's.
    pub(super) fn refresh_records(&mut self, hinges: &[HingeRt]) {
        for lh in self.hinges.iter_mut().filter(|h| h.owner) {
            lh.hinge.take_record(&hinges[lh.index]);
        }
    }

    /// The records of the hinges this lane checked, by their index in the
    /// system (to merge back when the run of parallel steps ends).
    pub(super) fn hinge_records(&self) -> impl Iterator<Item = (usize, &HingeRt)> {
        self.hinges
            .iter()
            .filter(|h| h.owner)
            .map(|h| (h.index, &h.hinge))
    }

    /// Step `k` (`order`): set the lane's inputs from the outputs in set
    /// `k % 2` of `boards.outputs` (and its own), step its elements, check
    /// their outputs and publish them into set `(k + 1) % 2`; at a row
    /// (`order.row`) also read, check and publish the elements' recorded
    /// values into `boards.rows`, for the main thread to record. Failures
    /// rank as a serial step and the row after it would meet them
    /// ([`Rank`]); the lane stops at its first.
    pub(super) fn step(&mut self, boards: &Boards, k: u64, order: StepOrder) {
        self.outcome = Some(self.run(boards, k, order));
    }

    /// The outputs at the start of a step reading set `parity`.
    fn outputs<'a>(&'a self, board: &'a Board, parity: usize) -> Outputs<'a> {
        Outputs {
            first: self.first,
            own: &self.elements,
            board,
            parity,
        }
    }

    fn run(&mut self, boards: &Boards, k: u64, order: StepOrder) -> LaneOutcome {
        let StepOrder { t, h, weight, row } = order;
        let board = &boards.outputs;
        let parity = (k % 2) as usize;
        for j in 0..self.hinges.len() {
            // the wrench from the outputs (borrowed), then into the inputs
            let w = {
                let src = self.outputs(board, parity);
                let law = &self.hinges[j].hinge.law;
                let n = law.port_len();
                let (mut a, mut b) = ([0.0; 13], [0.0; 13]);
                let from = src.port(self.hinges[j].hinge.from, n, &mut a);
                let to = src.port(self.hinges[j].hinge.to, n, &mut b);
                hinge_wrench(law, from, to)
            };
            let lh = &mut self.hinges[j];
            if lh.owner {
                lh.hinge.note(w, t);
                let names = [lh.names[0].as_str(), lh.names[1].as_str()];
                if let Some(e) = lh.hinge.gap_error(names, self.max_gap) {
                    return LaneOutcome::Failed((0, lh.index), e);
                }
            }
            let rigid = lh.hinge.law.kind == HingeKind::Rigid;
            let (from, to) = (lh.hinge.from, lh.hinge.to);
            if lh.set_from {
                let e = &mut self.elements[from.elem - self.first];
                put_wrench(&mut e.inputs.real.values[from.inp..], &w, 1.0, rigid);
            }
            if lh.set_to {
                let e = &mut self.elements[to.elem - self.first];
                put_wrench(&mut e.inputs.real.values[to.inp..], &w, -1.0, rigid);
            }
        }
        for c in 0..self.conns.len() {
            let ConnRt {
                from_elem,
                src,
                to_elem,
                dst,
            } = self.conns[c];
            let v = self.outputs(board, parity).get(from_elem, src);
            self.elements[to_elem - self.first].inputs.put(dst, v);
        }
        for s in &self.signals {
            self.elements[s.elem - self.first]
                .inputs
                .put(s.dst, s.shape.at(t));
        }
        let mut stop = None;
        for (k, e) in self.elements.iter_mut().enumerate() {
            let i = self.first + k;
            match e.exchange_and_step(t, h, weight) {
                Ok(stepped) => {
                    if let Some(ts) = stepped.stop {
                        StopRequest::keep_earliest(&mut stop, i, ts);
                    }
                }
                Err(error) => {
                    return LaneOutcome::Failed(
                        (1, i),
                        StepError::Slave {
                            element: e.name.clone(),
                            error,
                        },
                    );
                }
            }
        }
        for (k, e) in self.elements.iter().enumerate() {
            if let Err(error) = finite(e) {
                return LaneOutcome::Failed((2, self.first + k), error);
            }
        }
        if row {
            for (k, e) in self.elements.iter_mut().enumerate() {
                if let Err(error) = recorded(e) {
                    return LaneOutcome::Failed((ROW_RANK, self.first + k), error);
                }
            }
        }
        let next = 1 - parity;
        for (k, e) in self.elements.iter().enumerate() {
            board.publish(self.first + k, next, &e.outputs);
            if row {
                boards.rows.publish(self.first + k, next, &e.recorded);
            }
        }
        match stop {
            Some(s) => LaneOutcome::Stopped(s),
            None => LaneOutcome::Done,
        }
    }
}

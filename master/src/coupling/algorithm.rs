//! The coupled system at run time and the two fixed-step algorithms.
//!
//! Everything a macro step touches is resolved once into flat arrays: per
//! element the value references of the outputs it must read each step (hinge
//! port kinematics, connection sources) and of the inputs it must set (hinge
//! wrenches, connection targets, signals), with value buffers beside them;
//! hinges, connections and signals hold indices into those buffers. A macro
//! step is then one `get_real` and one `set_real` per element (plus Integer /
//! Boolean calls when there are such connections), with no allocation.
//!
//! - **Jacobi**: all outputs are at `t`; every hinge wrench, connection and
//!   signal is computed from them, all inputs are set, and all elements step
//!   (optionally in parallel: half of them on a spinning worker thread, see
//!   `worker.rs`).
//! - **Gauss-Seidel**: elements step one after the other in layout order;
//!   each one's inputs are computed from the latest outputs, so later
//!   elements see the earlier ones at `t + h`. A hinge's two sides are then
//!   computed at different times and are not exactly opposite.

use std::time::{Duration, Instant};

use super::hinge::{HingeLaw, HingeWrench, PortState};
use super::worker::Worker;
use crate::layout::HingeKind;
use crate::layout::Shape;
use crate::layout::check::{Column, HingeQuantity, PortVrs, Resolved, VarType};
use crate::slave::{Slave, SlaveError};

/// A slot in one of an element's typed buffers.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Slot {
    Real(usize),
    Integer(usize),
    Boolean(usize),
}

/// One element at run time: its slave and its step buffers.
pub struct ElementRt {
    pub name: String,
    pub slave: Box<dyn Slave>,
    real_out_vrs: Vec<u32>,
    real_out: Vec<f64>,
    real_out_names: Vec<String>,
    int_out_vrs: Vec<u32>,
    int_out: Vec<i32>,
    bool_out_vrs: Vec<u32>,
    bool_out: Vec<bool>,
    real_in_vrs: Vec<u32>,
    real_in: Vec<f64>,
    int_in_vrs: Vec<u32>,
    int_in: Vec<i32>,
    bool_in_vrs: Vec<u32>,
    bool_in: Vec<bool>,
    // recorded variables, read at recording steps only
    rec_real_vrs: Vec<u32>,
    rec_real: Vec<f64>,
    rec_int_vrs: Vec<u32>,
    rec_int: Vec<i32>,
    rec_bool_vrs: Vec<u32>,
    rec_bool: Vec<bool>,
    /// Time spent inside this element's `do_step`.
    pub step_time: Duration,
}

fn slot_of(vrs: &mut Vec<u32>, vr: u32) -> usize {
    match vrs.iter().position(|&v| v == vr) {
        Some(i) => i,
        None => {
            vrs.push(vr);
            vrs.len() - 1
        }
    }
}

impl ElementRt {
    fn new(name: String, slave: Box<dyn Slave>) -> Self {
        ElementRt {
            name,
            slave,
            real_out_vrs: Vec::new(),
            real_out: Vec::new(),
            real_out_names: Vec::new(),
            int_out_vrs: Vec::new(),
            int_out: Vec::new(),
            bool_out_vrs: Vec::new(),
            bool_out: Vec::new(),
            real_in_vrs: Vec::new(),
            real_in: Vec::new(),
            int_in_vrs: Vec::new(),
            int_in: Vec::new(),
            bool_in_vrs: Vec::new(),
            bool_in: Vec::new(),
            rec_real_vrs: Vec::new(),
            rec_real: Vec::new(),
            rec_int_vrs: Vec::new(),
            rec_int: Vec::new(),
            rec_bool_vrs: Vec::new(),
            rec_bool: Vec::new(),
            step_time: Duration::ZERO,
        }
    }

    fn out_slot(&mut self, vr: u32, ty: VarType) -> Slot {
        match ty {
            VarType::Real => Slot::Real(slot_of(&mut self.real_out_vrs, vr)),
            VarType::Integer => Slot::Integer(slot_of(&mut self.int_out_vrs, vr)),
            VarType::Boolean => Slot::Boolean(slot_of(&mut self.bool_out_vrs, vr)),
        }
    }

    fn in_slot(&mut self, vr: u32, ty: VarType) -> Slot {
        match ty {
            VarType::Real => Slot::Real(slot_of(&mut self.real_in_vrs, vr)),
            VarType::Integer => Slot::Integer(slot_of(&mut self.int_in_vrs, vr)),
            VarType::Boolean => Slot::Boolean(slot_of(&mut self.bool_in_vrs, vr)),
        }
    }

    fn rec_slot(&mut self, vr: u32, ty: VarType) -> Slot {
        match ty {
            VarType::Real => Slot::Real(slot_of(&mut self.rec_real_vrs, vr)),
            VarType::Integer => Slot::Integer(slot_of(&mut self.rec_int_vrs, vr)),
            VarType::Boolean => Slot::Boolean(slot_of(&mut self.rec_bool_vrs, vr)),
        }
    }

    /// Contiguous output slots for a port's kinematics; returns the first.
    fn port_outputs(&mut self, p: &PortVrs, rot: bool) -> usize {
        let base = self.real_out_vrs.len();
        self.real_out_vrs.extend(p.pos);
        self.real_out_vrs.extend(p.vel);
        if rot {
            self.real_out_vrs.extend(p.quat.unwrap_or([u32::MAX; 4]));
            self.real_out_vrs.extend(p.omega.unwrap_or([u32::MAX; 3]));
        }
        base
    }

    fn port_inputs(&mut self, p: &PortVrs, rot: bool) -> usize {
        let base = self.real_in_vrs.len();
        self.real_in_vrs.extend(p.force);
        if rot {
            self.real_in_vrs.extend(p.moment.unwrap_or([u32::MAX; 3]));
        }
        base
    }

    fn finish_buffers(&mut self) {
        self.real_out = vec![0.0; self.real_out_vrs.len()];
        self.int_out = vec![0; self.int_out_vrs.len()];
        self.bool_out = vec![false; self.bool_out_vrs.len()];
        self.real_in = vec![0.0; self.real_in_vrs.len()];
        self.int_in = vec![0; self.int_in_vrs.len()];
        self.bool_in = vec![false; self.bool_in_vrs.len()];
        self.rec_real = vec![0.0; self.rec_real_vrs.len()];
        self.rec_int = vec![0; self.rec_int_vrs.len()];
        self.rec_bool = vec![false; self.rec_bool_vrs.len()];
    }

    /// Read the outputs the coupling needs.
    pub fn read_outputs(&mut self) -> Result<(), SlaveError> {
        if !self.real_out_vrs.is_empty() {
            self.slave
                .get_real(&self.real_out_vrs, &mut self.real_out)?;
        }
        if !self.int_out_vrs.is_empty() {
            self.slave
                .get_integer(&self.int_out_vrs, &mut self.int_out)?;
        }
        if !self.bool_out_vrs.is_empty() {
            self.slave
                .get_boolean(&self.bool_out_vrs, &mut self.bool_out)?;
        }
        Ok(())
    }

    /// Set the inputs the coupling computed.
    pub fn write_inputs(&mut self) -> Result<(), SlaveError> {
        if !self.real_in_vrs.is_empty() {
            self.slave.set_real(&self.real_in_vrs, &self.real_in)?;
        }
        if !self.int_in_vrs.is_empty() {
            self.slave.set_integer(&self.int_in_vrs, &self.int_in)?;
        }
        if !self.bool_in_vrs.is_empty() {
            self.slave.set_boolean(&self.bool_in_vrs, &self.bool_in)?;
        }
        Ok(())
    }

    fn read_recorded(&mut self) -> Result<(), SlaveError> {
        if !self.rec_real_vrs.is_empty() {
            self.slave
                .get_real(&self.rec_real_vrs, &mut self.rec_real)?;
        }
        if !self.rec_int_vrs.is_empty() {
            self.slave
                .get_integer(&self.rec_int_vrs, &mut self.rec_int)?;
        }
        if !self.rec_bool_vrs.is_empty() {
            self.slave
                .get_boolean(&self.rec_bool_vrs, &mut self.rec_bool)?;
        }
        Ok(())
    }

    /// Set the inputs, step, read the outputs: one element's share of a
    /// parallel Jacobi step.
    pub(super) fn exchange_and_step(&mut self, t: f64, h: f64) -> Result<(), SlaveError> {
        self.write_inputs()?;
        self.timed_step(t, h)?;
        self.read_outputs()
    }

    fn timed_step(&mut self, t: f64, h: f64) -> Result<(), SlaveError> {
        let t0 = Instant::now();
        let r = self.slave.do_step(t, h);
        self.step_time += t0.elapsed();
        r
    }

    /// The first non-finite Real output, by name.
    fn non_finite(&self) -> Option<&str> {
        self.real_out
            .iter()
            .position(|v| !v.is_finite())
            .map(|i| self.real_out_names[i].as_str())
    }
}

/// Where a hinge port's values live.
#[derive(Debug, Clone, Copy)]
struct PortSlot {
    elem: usize,
    out: usize,
    inp: usize,
}

/// One hinge at run time.
pub struct HingeRt {
    pub name: String,
    pub law: HingeLaw,
    from: PortSlot,
    to: PortSlot,
    /// The wrench computed last (on the `from` port).
    pub last: HingeWrench,
    /// Largest gap so far, and when.
    pub max_gap: f64,
    pub max_gap_time: f64,
}

struct ConnRt {
    from_elem: usize,
    src: Slot,
    to_elem: usize,
    dst: Slot,
}

struct SignalRt {
    shape: Shape,
    elem: usize,
    dst: Slot,
}

enum ColumnRt {
    Var(usize, Slot),
    Hinge(usize, HingeQuantity),
}

/// Why a step failed.
#[derive(Debug, Clone)]
pub enum StepError {
    Slave {
        element: String,
        error: SlaveError,
    },
    NonFinite {
        element: String,
        variable: String,
    },
    Gap {
        hinge: String,
        ports: String,
        gap: f64,
        max_gap: f64,
    },
}

impl std::fmt::Display for StepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StepError::Slave { error, .. } => write!(f, "{error}"),
            StepError::NonFinite { element, variable } => write!(
                f,
                "element '{element}', variable '{variable}': the output is not finite; the run diverged"
            ),
            StepError::Gap {
                hinge,
                ports,
                gap,
                max_gap,
            } => write!(
                f,
                "hinge '{hinge}' ({ports}): the gap between the ports is {gap:.4} m, beyond max_gap = {max_gap} m; the coupling diverged"
            ),
        }
    }
}

/// The coupled system: elements, hinges, connections, signals, columns.
pub struct System {
    pub elements: Vec<ElementRt>,
    pub hinges: Vec<HingeRt>,
    conns: Vec<ConnRt>,
    signals: Vec<SignalRt>,
    columns: Vec<ColumnRt>,
    /// Per element, for Gauss-Seidel: (hinge, true if the element is `from`).
    hinges_of: Vec<Vec<(usize, bool)>>,
    conns_into: Vec<Vec<usize>>,
    signals_into: Vec<Vec<usize>>,
    max_gap: f64,
    /// The second thread of parallel Jacobi steps, started on first use.
    worker: Option<Worker>,
}

fn hinge_law(h: &crate::layout::HingeSpec) -> HingeLaw {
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
        let mut elements: Vec<ElementRt> = resolved
            .elements
            .iter()
            .zip(slaves)
            .map(|(e, s)| ElementRt::new(e.name.clone(), s))
            .collect();
        let n = elements.len();
        let mut hinges = Vec::new();
        let mut hinges_of = vec![Vec::new(); n];
        for (k, h) in resolved.hinges.iter().enumerate() {
            let rot = h.spec.kind == HingeKind::Rigid;
            let mut slot = |(e, p): &(usize, PortVrs)| PortSlot {
                elem: *e,
                out: elements[*e].port_outputs(p, rot),
                inp: elements[*e].port_inputs(p, rot),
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
                max_gap: 0.0,
                max_gap_time: resolved.layout.run.start,
            });
        }
        let mut conns = Vec::new();
        let mut conns_into = vec![Vec::new(); n];
        for c in &resolved.connections {
            let src = elements[c.from.element].out_slot(c.from.vr, c.from.ty);
            let dst = elements[c.to.element].in_slot(c.to.vr, c.to.ty);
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
            let dst = elements[s.to.element].in_slot(s.to.vr, s.to.ty);
            signals_into[s.to.element].push(signals.len());
            signals.push(SignalRt {
                shape: s.shape.clone(),
                elem: s.to.element,
                dst,
            });
        }
        let columns = columns
            .iter()
            .map(|c| match c {
                Column::Var { id, .. } => {
                    ColumnRt::Var(id.element, elements[id.element].rec_slot(id.vr, id.ty))
                }
                Column::Hinge {
                    hinge, quantity, ..
                } => ColumnRt::Hinge(*hinge, *quantity),
            })
            .collect();
        for (e, re) in elements.iter_mut().zip(&resolved.elements) {
            let md = &re.md;
            e.real_out_names = e
                .real_out_vrs
                .iter()
                .map(|&vr| {
                    md.model_variables
                        .variables
                        .iter()
                        .find(|v| v.value_reference == vr && v.type_name() == "Real")
                        .map(|v| v.name.clone())
                        .unwrap_or_else(|| format!("#{vr}"))
                })
                .collect();
            e.finish_buffers();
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
            worker: None,
        }
    }

    fn port_state(&self, p: PortSlot, rot: bool) -> PortState {
        let e = &self.elements[p.elem];
        PortState::from_slice(&e.real_out[p.out..], rot)
    }

    /// Compute hinge `k`'s wrench from the current outputs; tracks its
    /// largest gap (at time `t`).
    fn compute_hinge(&mut self, k: usize, t: f64) -> HingeWrench {
        let h = &self.hinges[k];
        let rot = h.law.kind == HingeKind::Rigid;
        let w = h
            .law
            .wrench(&self.port_state(h.from, rot), &self.port_state(h.to, rot));
        let h = &mut self.hinges[k];
        h.last = w;
        if w.gap > h.max_gap || w.gap.is_nan() {
            h.max_gap = w.gap;
            h.max_gap_time = t;
        }
        w
    }

    fn apply_hinge(&mut self, k: usize, from_side: bool, to_side: bool) {
        let h = &self.hinges[k];
        let (w, from, to, rot) = (h.last, h.from, h.to, h.law.kind == HingeKind::Rigid);
        let mut put = |p: PortSlot, sign: f64| {
            let inp = &mut self.elements[p.elem].real_in[p.inp..];
            for (x, f) in inp.iter_mut().zip(w.f) {
                *x = sign * f;
            }
            if rot {
                for (x, m) in inp[3..].iter_mut().zip(w.m) {
                    *x = sign * m;
                }
            }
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
        let src = &self.elements[c.from_elem];
        // types agree (checked); Integer and Boolean are copied exactly
        let (real, int, boolean) = match c.src {
            Slot::Real(j) => (src.real_out[j], 0, false),
            Slot::Integer(j) => (0.0, src.int_out[j], false),
            Slot::Boolean(j) => (0.0, 0, src.bool_out[j]),
        };
        let e = &mut self.elements[c.to_elem];
        match c.dst {
            Slot::Real(d) => e.real_in[d] = real,
            Slot::Integer(d) => e.int_in[d] = int,
            Slot::Boolean(d) => e.bool_in[d] = boolean,
        }
    }

    fn apply_signal(&mut self, i: usize, t: f64) {
        let s = &self.signals[i];
        let v = s.shape.at(t);
        let (elem, dst) = (s.elem, s.dst);
        put_slot(&mut self.elements[elem], dst, v);
    }

    /// Set only the signal-driven inputs, to their values at `t` (before
    /// initialization mode, when nothing else is known yet).
    pub fn set_signal_start_values(&mut self, t: f64) -> Result<(), StepError> {
        for s in &self.signals {
            let v = s.shape.at(t);
            let e = &mut self.elements[s.elem];
            let r = match s.dst {
                Slot::Real(d) => e.slave.set_real(&[e.real_in_vrs[d]], &[v]),
                Slot::Integer(d) => e.slave.set_integer(&[e.int_in_vrs[d]], &[v.round() as i32]),
                Slot::Boolean(d) => e.slave.set_boolean(&[e.bool_in_vrs[d]], &[v != 0.0]),
            };
            r.map_err(|error| StepError::Slave {
                element: e.name.clone(),
                error,
            })?;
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
            let g = h.last.gap;
            if g.is_nan() || g > self.max_gap {
                return Err(StepError::Gap {
                    hinge: h.name.clone(),
                    ports: format!(
                        "{}.port - {}.port",
                        self.elements[h.from.elem].name, self.elements[h.to.elem].name
                    ),
                    gap: g,
                    max_gap: self.max_gap,
                });
            }
        }
        Ok(())
    }

    /// Read the coupling outputs of every element and check them.
    pub fn read_all(&mut self) -> Result<(), StepError> {
        for e in &mut self.elements {
            e.read_outputs().map_err(|error| StepError::Slave {
                element: e.name.clone(),
                error,
            })?;
        }
        self.check_finite()
    }

    fn check_finite(&self) -> Result<(), StepError> {
        for e in &self.elements {
            if let Some(v) = e.non_finite() {
                return Err(StepError::NonFinite {
                    element: e.name.clone(),
                    variable: v.to_string(),
                });
            }
        }
        Ok(())
    }

    /// Set every element's inputs.
    pub fn write_all(&mut self) -> Result<(), StepError> {
        for e in &mut self.elements {
            e.write_inputs().map_err(|error| StepError::Slave {
                element: e.name.clone(),
                error,
            })?;
        }
        Ok(())
    }

    /// One Jacobi macro step from `t` (outputs at `t` already read).
    /// Returns the wall time of the stepping phase.
    pub fn step_jacobi(&mut self, t: f64, h: f64, parallel: bool) -> Result<Duration, StepError> {
        self.couple_all(t)?;
        if parallel && self.elements.len() > 1 {
            // each thread sets, steps and reads its own share of the elements
            let split = self.elements.len() / 2;
            let worker = self.worker.get_or_insert_with(Worker::start);
            let (phase, error) = worker.step(&mut self.elements, split, t, h);
            if let Some((i, error)) = error {
                let element = self
                    .elements
                    .get(i)
                    .map_or("jacobi-worker".into(), |e| e.name.clone());
                return Err(StepError::Slave { element, error });
            }
            self.check_finite()?;
            return Ok(phase);
        }
        self.write_all()?;
        let start = Instant::now();
        // one clock reading between consecutive steps (n + 1 per macro step
        // instead of 2 n)
        let mut last = start;
        for e in &mut self.elements {
            let r = e.slave.do_step(t, h);
            let now = Instant::now();
            e.step_time += now - last;
            last = now;
            r.map_err(|error| StepError::Slave {
                element: e.name.clone(),
                error,
            })?;
        }
        self.read_all()?;
        Ok(last - start)
    }

    /// One Gauss-Seidel macro step from `t`, elements in layout order.
    pub fn step_gauss_seidel(&mut self, t: f64, h: f64) -> Result<Duration, StepError> {
        let mut phase = Duration::ZERO;
        for i in 0..self.elements.len() {
            for j in 0..self.hinges_of[i].len() {
                let (k, is_from) = self.hinges_of[i][j];
                self.compute_hinge(k, t);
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
            let slave_err = |e: &ElementRt, error| StepError::Slave {
                element: e.name.clone(),
                error,
            };
            e.write_inputs().map_err(|x| slave_err(e, x))?;
            let before = e.step_time;
            e.timed_step(t, h).map_err(|x| slave_err(e, x))?;
            phase += e.step_time - before;
            e.read_outputs().map_err(|x| slave_err(e, x))?;
            if let Some(v) = e.non_finite() {
                return Err(StepError::NonFinite {
                    element: e.name.clone(),
                    variable: v.to_string(),
                });
            }
        }
        Ok(phase)
    }

    /// Fill `row` with the recorded columns at the current state (hinge
    /// quantities from the current outputs; `t` is the row's time).
    pub fn record(&mut self, t: f64, row: &mut [f64]) -> Result<(), StepError> {
        for e in &mut self.elements {
            e.read_recorded().map_err(|error| StepError::Slave {
                element: e.name.clone(),
                error,
            })?;
        }
        for k in 0..self.hinges.len() {
            self.compute_hinge(k, t);
        }
        for (c, out) in self.columns.iter().zip(row.iter_mut()) {
            *out = match *c {
                ColumnRt::Var(e, Slot::Real(i)) => self.elements[e].rec_real[i],
                ColumnRt::Var(e, Slot::Integer(i)) => f64::from(self.elements[e].rec_int[i]),
                ColumnRt::Var(e, Slot::Boolean(i)) => {
                    f64::from(u8::from(self.elements[e].rec_bool[i]))
                }
                ColumnRt::Hinge(k, q) => {
                    let w = &self.hinges[k].last;
                    match q {
                        HingeQuantity::Fx => w.f[0],
                        HingeQuantity::Fy => w.f[1],
                        HingeQuantity::Fz => w.f[2],
                        HingeQuantity::Mx => w.m[0],
                        HingeQuantity::My => w.m[1],
                        HingeQuantity::Mz => w.m[2],
                        HingeQuantity::Gap => w.gap,
                    }
                }
            };
        }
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

fn put_slot(e: &mut ElementRt, dst: Slot, v: f64) {
    match dst {
        Slot::Real(d) => e.real_in[d] = v,
        Slot::Integer(d) => e.int_in[d] = v.round() as i32,
        Slot::Boolean(d) => e.bool_in[d] = v != 0.0,
    }
}

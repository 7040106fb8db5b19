//! One element at run time: its slave and the values a macro step
//! exchanges with it, resolved once into value-reference arrays with value
//! buffers beside them (so a step is one `get_real` and one `set_real` per
//! element, plus Integer / Boolean calls only where there are such
//! variables, and allocates nothing).

use std::time::{Duration, Instant};

use super::clock;
use crate::resolved::VarType;
use crate::slave::{Slave, SlaveError, SlaveResult, Status};

/// A sampled doStep this many times the element's average counts as the
/// average (see [`ElementRt::exchange_and_step`]).
pub(super) const OUTLIER: f64 = 8.0;

/// What one element's share of a Jacobi step gave.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Stepped {
    /// Time inside doStep counted for it (a sampled step's times its
    /// weight, zero for the others).
    pub step: Duration,
    /// Time inside its setters and getters, counted likewise.
    pub exchange: Duration,
    /// `Some(t)`: it ended the simulation at `t`.
    pub stop: Option<f64>,
}

/// A value's place in one of an element's typed buffers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Slot {
    Real(usize),
    Integer(usize),
    Boolean(usize),
}

/// Values of one type exchanged with an element: their value references
/// and a buffer of the same length.
#[derive(Default)]
pub(super) struct Exchange<T> {
    pub(super) vrs: Vec<u32>,
    pub(super) values: Vec<T>,
    /// The values last set on the slave, for the inputs that are set only
    /// when they change (Integers, Booleans); `None` before the first set.
    sent: Option<Vec<T>>,
}

impl<T: Copy + Default> Exchange<T> {
    /// The index of `vr`, added if new.
    fn slot(&mut self, vr: u32) -> usize {
        match self.vrs.iter().position(|&v| v == vr) {
            Some(i) => i,
            None => {
                self.vrs.push(vr);
                self.vrs.len() - 1
            }
        }
    }

    /// Append `vrs` as contiguous slots; returns the first.
    fn extend(&mut self, vrs: &[u32]) -> usize {
        let base = self.vrs.len();
        self.vrs.extend_from_slice(vrs);
        base
    }

    fn allocate(&mut self) {
        self.values = vec![T::default(); self.vrs.len()];
        self.sent = None;
    }
}

impl<T: Copy + PartialEq> Exchange<T> {
    /// The values differ from those last set (or none were set yet); if so
    /// they are remembered as set.
    fn changed(&mut self) -> bool {
        match &mut self.sent {
            Some(sent) if *sent == self.values => false,
            Some(sent) => {
                sent.copy_from_slice(&self.values);
                true
            }
            None => {
                self.sent = Some(self.values.clone());
                true
            }
        }
    }

    /// Forget what was set (it failed, or was set by other means).
    fn forget(&mut self) {
        self.sent = None;
    }

    /// `set` the values when there are some and they changed since last
    /// set; a failed set is forgotten, so the next write tries again.
    fn set_if_changed(
        &mut self,
        set: impl FnOnce(&[u32], &[T]) -> SlaveResult<()>,
    ) -> SlaveResult<()> {
        if self.vrs.is_empty() || !self.changed() {
            return Ok(());
        }
        let r = set(&self.vrs, &self.values);
        if r.is_err() {
            self.forget();
        }
        r
    }
}

/// An element's Real, Integer and Boolean values of one direction (the
/// outputs a step reads, the inputs it sets, or the recorded values).
#[derive(Default)]
pub(super) struct Values {
    pub(super) real: Exchange<f64>,
    pub(super) int: Exchange<i32>,
    pub(super) boolean: Exchange<bool>,
}

impl Values {
    /// The slot of variable `vr` of type `ty`, added if new.
    pub(super) fn slot(&mut self, vr: u32, ty: VarType) -> Slot {
        match ty {
            VarType::Real => Slot::Real(self.real.slot(vr)),
            VarType::Integer => Slot::Integer(self.int.slot(vr)),
            VarType::Boolean => Slot::Boolean(self.boolean.slot(vr)),
        }
    }

    /// Contiguous Real slots for `vrs` (a port's kinematics or wrench);
    /// returns the first.
    pub(super) fn reals(&mut self, vrs: &[u32]) -> usize {
        self.real.extend(vrs)
    }

    /// Size the buffers once every slot is known.
    pub(super) fn allocate(&mut self) {
        self.real.allocate();
        self.int.allocate();
        self.boolean.allocate();
    }

    /// The value in `slot`, as a number (Booleans 0/1; an `i32` is exact in
    /// an `f64`).
    pub(super) fn get(&self, slot: Slot) -> f64 {
        match slot {
            Slot::Real(i) => self.real.values[i],
            Slot::Integer(i) => f64::from(self.int.values[i]),
            Slot::Boolean(i) => f64::from(u8::from(self.boolean.values[i])),
        }
    }

    /// Put `v` into `slot`: Integers rounded, Booleans true unless zero.
    pub(super) fn put(&mut self, slot: Slot, v: f64) {
        match slot {
            Slot::Real(i) => self.real.values[i] = v,
            Slot::Integer(i) => self.int.values[i] = v.round() as i32,
            Slot::Boolean(i) => self.boolean.values[i] = v != 0.0,
        }
    }

    /// Get every value from the slave. At least one getter is called, even
    /// with no variables: a slave in another process answers its pending
    /// calls there (so a failed step is found in that step).
    #[inline]
    fn read(&mut self, s: &mut dyn Slave) -> SlaveResult<()> {
        let none = self.int.vrs.is_empty() && self.boolean.vrs.is_empty();
        if !self.real.vrs.is_empty() || none {
            s.get_real(&self.real.vrs, &mut self.real.values)?;
        }
        if !self.int.vrs.is_empty() {
            s.get_integer(&self.int.vrs, &mut self.int.values)?;
        }
        if !self.boolean.vrs.is_empty() {
            s.get_boolean(&self.boolean.vrs, &mut self.boolean.values)?;
        }
        Ok(())
    }

    /// Set every value on the slave: the Reals each time (one call), the
    /// Integers and Booleans when they changed since they were last set
    /// (an FMU keeps an input until it is set again; a signal like
    /// `seeder.lowered` changes a few times a run, so this saves a call per
    /// step).
    #[inline]
    fn write(&mut self, s: &mut dyn Slave) -> SlaveResult<()> {
        if !self.real.vrs.is_empty() {
            s.set_real(&self.real.vrs, &self.real.values)?;
        }
        self.int.set_if_changed(|vrs, v| s.set_integer(vrs, v))?;
        self.boolean.set_if_changed(|vrs, v| s.set_boolean(vrs, v))
    }

    /// Set only the value in `slot` on the slave, to `v`.
    pub(super) fn write_one(&mut self, s: &mut dyn Slave, slot: Slot, v: f64) -> SlaveResult<()> {
        // the next write sets every Integer and Boolean again
        self.int.forget();
        self.boolean.forget();
        match slot {
            Slot::Real(i) => s.set_real(&[self.real.vrs[i]], &[v]),
            Slot::Integer(i) => s.set_integer(&[self.int.vrs[i]], &[v.round() as i32]),
            Slot::Boolean(i) => s.set_boolean(&[self.boolean.vrs[i]], &[v != 0.0]),
        }
    }
}

/// One element at run time: its slave and its step buffers.
pub struct ElementRt {
    pub name: String,
    pub slave: Box<dyn Slave>,
    /// The outputs the coupling reads each step.
    pub(super) outputs: Values,
    /// The inputs the coupling sets each step.
    pub(super) inputs: Values,
    /// The recorded variables, read at recording steps only.
    pub(super) recorded: Values,
    /// The names of the Real outputs, for divergence errors.
    pub(super) output_names: Vec<String>,
    /// The names of the recorded Real variables, likewise.
    pub(super) recorded_names: Vec<String>,
    /// Time spent inside this element's `do_step` (sampled steps, each
    /// counted for the steps it stands for; see `algorithm.rs`).
    pub step_time: Duration,
    /// Recent cost of one sampled doStep, s, a moving average: how the
    /// parallel steps split the elements.
    pub(super) cost: f64,
}

impl ElementRt {
    pub(super) fn new(name: String, slave: Box<dyn Slave>) -> Self {
        ElementRt {
            name,
            slave,
            outputs: Values::default(),
            inputs: Values::default(),
            recorded: Values::default(),
            output_names: Vec::new(),
            recorded_names: Vec::new(),
            step_time: Duration::ZERO,
            cost: 0.0,
        }
    }

    /// Size the buffers and name the Real outputs, once every slot is laid
    /// out.
    pub(super) fn allocate(&mut self) {
        let md = self.slave.model_description();
        let names = |vrs: &[u32]| -> Vec<String> {
            vrs.iter()
                .map(|&vr| {
                    md.model_variables
                        .variables
                        .iter()
                        .find(|v| v.value_reference == vr && v.var_type() == Some(VarType::Real))
                        .map(|v| v.name.clone())
                        .unwrap_or_else(|| format!("#{vr}"))
                })
                .collect()
        };
        self.output_names = names(&self.outputs.real.vrs);
        self.recorded_names = names(&self.recorded.real.vrs);
        self.outputs.allocate();
        self.inputs.allocate();
        self.recorded.allocate();
    }

    /// Read the outputs the coupling needs.
    #[inline]
    pub fn read_outputs(&mut self) -> Result<(), SlaveError> {
        self.outputs.read(self.slave.as_mut())
    }

    /// Set the inputs the coupling computed.
    #[inline]
    pub fn write_inputs(&mut self) -> Result<(), SlaveError> {
        self.inputs.write(self.slave.as_mut())
    }

    pub(super) fn read_recorded(&mut self) -> Result<(), SlaveError> {
        self.recorded.read(self.slave.as_mut())
    }

    /// Set the inputs, step, read the outputs: one element's share of a
    /// Jacobi step. `weight` > 0: time the doStep and the exchange, a
    /// sampled step that stands for `weight` steps, and return the times
    /// counted for it.
    ///
    /// A sampled doStep that took over [`OUTLIER`] times the element's
    /// recent average was most likely preempted (a busy machine): it counts
    /// as that average, since multiplied by `weight` it would stand for
    /// far more time than was lost.
    pub(super) fn exchange_and_step(
        &mut self,
        t: f64,
        h: f64,
        weight: u32,
    ) -> Result<Stepped, SlaveError> {
        if weight == 0 {
            self.write_inputs()?;
            let r = self.slave.do_step(t, h);
            let stop = self.after_step(r)?;
            return Ok(Stepped {
                stop,
                ..Stepped::default()
            });
        }
        let t0 = Instant::now();
        self.write_inputs()?;
        let t1 = Instant::now();
        let r = self.slave.do_step(t, h);
        let t2 = Instant::now();
        let stop = self.after_step(r)?;
        let mut dt = clock::less_readings(t2 - t1, 1).as_secs_f64();
        if self.cost > 0.0 && dt > OUTLIER * self.cost {
            dt = self.cost;
        } else {
            self.note_cost(dt);
        }
        let counted = Duration::from_secs_f64(dt) * weight;
        self.step_time += counted;
        Ok(Stepped {
            step: counted,
            exchange: (clock::less_readings(t1 - t0, 1) + clock::less_readings(t2.elapsed(), 1))
                * weight,
            stop,
        })
    }

    /// The outputs after a step that gave `stepped`, and whether the element
    /// asked to end the simulation: `Some(t)` when fmi2DoStep gave
    /// fmi2Discard and fmi2Terminated is true (FMI 2.0), `t` the time it
    /// reached, its outputs read at that time. A hosted FMU's step replies with the
    /// next getter (`supervise::host`), so its fmi2Discard comes from
    /// reading the outputs; the outputs are read again then.
    #[inline]
    pub(super) fn after_step(
        &mut self,
        stepped: SlaveResult<()>,
    ) -> Result<Option<f64>, SlaveError> {
        let stop = match stepped {
            Ok(()) => None,
            Err(e) => Some(self.stop_asked(&e).ok_or(e)?),
        };
        match self.read_outputs() {
            Ok(()) => Ok(stop),
            Err(e) if stop.is_none() => {
                let reached = self.stop_asked(&e).ok_or(e)?;
                self.read_outputs()?;
                Ok(Some(reached))
            }
            Err(e) => Err(e),
        }
    }

    /// `Some(time reached)` when `error` is a step's fmi2Discard with which
    /// the element asks to end the simulation.
    pub(super) fn stop_asked(&mut self, error: &SlaveError) -> Option<f64> {
        if error.status() == Some(Status::Discard) && error.call == "fmi2DoStep" {
            self.slave.stop_requested()
        } else {
            None
        }
    }

    /// Step, timed (every step of Gauss-Seidel).
    pub(super) fn timed_step(&mut self, t: f64, h: f64) -> Result<(), SlaveError> {
        let t0 = Instant::now();
        let r = self.slave.do_step(t, h);
        let dt = clock::less_readings(t0.elapsed(), 1);
        self.step_time += dt;
        self.note_cost(dt.as_secs_f64());
        r
    }

    fn note_cost(&mut self, secs: f64) {
        self.cost = if self.cost == 0.0 {
            secs
        } else {
            0.9 * self.cost + 0.1 * secs
        };
    }

    /// The first non-finite recorded Real value, by name (garbage from an
    /// FMU is an error, not a row of the results).
    pub(super) fn non_finite_recorded(&self) -> Option<&str> {
        self.recorded
            .real
            .values
            .iter()
            .position(|v| !v.is_finite())
            .map(|i| self.recorded_names[i].as_str())
    }

    /// The first non-finite Real output, by name. Every step: a scan
    /// without branches first (an exponent of all ones, 0x7ff, is an
    /// infinity or a NaN; plus one it carries into bit 11), the search only
    /// when it finds one.
    pub(super) fn non_finite(&self) -> Option<&str> {
        let carry = self
            .outputs
            .real
            .values
            .iter()
            .fold(0u64, |acc, v| acc | (((v.to_bits() >> 52) & 0x7ff) + 1));
        if carry >> 11 == 0 {
            return None;
        }
        self.outputs
            .real
            .values
            .iter()
            .position(|v| !v.is_finite())
            .map(|i| self.output_names[i].as_str())
    }
}

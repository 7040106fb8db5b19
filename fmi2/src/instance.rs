//! One FMU instance and the FMI 2.0 co-simulation state machine, in safe Rust.
//!
//! Every method returns the FMI status to report, or an error message; the ABI
//! layer (`abi.rs`) turns errors into fmi2Error and forwards messages to the
//! logger. Any error puts the instance in the error state, from which only
//! getters, fmi2SetDebugLogging, the FMU state functions (get, set, free,
//! serialize), fmi2Reset and fmi2FreeInstance are accepted.

use crate::error::{CallError, CallResult};
use crate::model::{CoSimModel, Definition, Experiment, LOG_CATEGORIES, Log};
use crate::table::{SetPhase, Values, VarType};
use serde::{Deserialize, Serialize};

/// The status values of the standard (fmi2Status).
pub use fmi2_sys::Status;

pub use crate::state::State;

/// A message for the logger: status, category, text.
#[derive(Debug, Clone, PartialEq)]
pub struct Message {
    pub status: Status,
    pub category: &'static str,
    pub text: String,
}

/// Everything an FMU state (fmi2GetFMUstate) must restore.
#[derive(Clone, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Snapshot<M: CoSimModel> {
    guid: String,
    /// [`CoSimModel::STATE_FORMAT`] of the build that took it.
    format: u32,
    state: State,
    values: Values,
    model: Option<M>,
    experiment: Experiment,
    time: f64,
    dirty: bool,
}

pub struct Instance<M: CoSimModel> {
    def: &'static Definition<M>,
    state: State,
    values: Values,
    /// The model exists from initialization mode on.
    model: Option<M>,
    experiment: Experiment,
    time: f64,
    /// A parameter changed in initialization mode: rebuild the model before use.
    dirty: bool,
    /// Which log categories are on, in the order of [`LOG_CATEGORIES`].
    categories: [bool; LOG_CATEGORIES.len()],
    outbox: Vec<Message>,
    /// The messages of the step under way (kept: no new one each step).
    log: Log,
    /// The output groups written since the last step (bits of
    /// [`crate::group_bit`]); a getter has the others written first.
    fresh: u32,
}

#[inline]
fn expect_state(call: &str, state: State, allowed: &[State]) -> Result<(), CallError> {
    if allowed.contains(&state) {
        Ok(())
    } else {
        Err(not_allowed(call, state))
    }
}

#[cold]
fn not_allowed(call: &str, state: State) -> CallError {
    CallError::NotAllowed {
        call: call.to_string(),
        state,
    }
}

/// A value of one FMI type as the getters and setters pass it (every
/// value is kept as an `f64`: an `i32` is exact in one, Booleans are 0/1).
pub trait Scalar: Copy {
    const TYPE: VarType;
    fn to_f64(self) -> f64;
    fn from_f64(v: f64) -> Self;
}

/// Relative tolerance on communication points: the master and the FMU may sum
/// step sizes in different orders.
fn same_time(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

impl<M: CoSimModel> Instance<M> {
    pub fn new(def: &'static Definition<M>, logging_on: bool) -> Self {
        Instance {
            def,
            state: State::Instantiated,
            values: def.table.start_values(),
            model: None,
            experiment: Experiment::default(),
            time: 0.0,
            dirty: false,
            categories: [logging_on; LOG_CATEGORIES.len()],
            outbox: Vec::new(),
            log: Log::default(),
            fresh: 0,
        }
    }

    pub fn state(&self) -> State {
        self.state
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    /// Enter the error state (after any failed call).
    pub fn fail(&mut self) {
        self.state = State::Error;
    }

    /// Messages produced since the last call, to be sent to the logger.
    pub fn take_messages(&mut self) -> Vec<Message> {
        std::mem::take(&mut self.outbox)
    }

    /// Whether the logger should receive messages of this category.
    pub fn category_on(&self, category: &str) -> bool {
        LOG_CATEGORIES
            .iter()
            .position(|(name, _)| *name == category)
            .is_some_and(|i| self.categories[i] || self.categories[LOG_CATEGORIES.len() - 1])
    }

    /// Whether every call is to be logged (category logAll).
    pub fn log_all(&self) -> bool {
        self.categories[LOG_CATEGORIES.len() - 1]
    }

    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> CallResult {
        if categories.is_empty() {
            self.categories = [on; LOG_CATEGORIES.len()];
            return Ok(Status::Ok);
        }
        for name in categories {
            let i = LOG_CATEGORIES
                .iter()
                .position(|(c, _)| c == name)
                .ok_or_else(|| {
                    let known: Vec<_> = LOG_CATEGORIES.iter().map(|(c, _)| *c).collect();
                    CallError::UnknownCategory {
                        name: name.to_string(),
                        known: known.join(", "),
                    }
                })?;
            self.categories[i] = on;
        }
        Ok(Status::Ok)
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> CallResult {
        expect_state("fmi2SetupExperiment", self.state, &[State::Instantiated])?;
        if !start.is_finite() {
            return Err(CallError::StartTime(start));
        }
        if let Some(tol) = tolerance
            && !(tol.is_finite() && tol > 0.0)
        {
            return Err(CallError::Tolerance(tol));
        }
        if let Some(stop) = stop
            && !(stop.is_finite() && stop >= start)
        {
            return Err(CallError::StopTime { start, stop });
        }
        self.experiment = Experiment {
            start_time: start,
            stop_time: stop,
            tolerance,
        };
        self.time = start;
        Ok(Status::Ok)
    }

    fn rebuild_model(&mut self) -> Result<(), CallError> {
        let model = M::initialize(&self.def.vars, &self.values, &self.experiment)
            .map_err(CallError::Parameters)?;
        model.outputs(&self.def.vars, &mut self.values);
        self.model = Some(model);
        self.fresh = u32::MAX;
        self.dirty = false;
        Ok(())
    }

    pub fn enter_initialization_mode(&mut self) -> CallResult {
        expect_state(
            "fmi2EnterInitializationMode",
            self.state,
            &[State::Instantiated],
        )?;
        self.time = self.experiment.start_time;
        self.rebuild_model()?;
        self.state = State::InitializationMode;
        Ok(Status::Ok)
    }

    pub fn exit_initialization_mode(&mut self) -> CallResult {
        expect_state(
            "fmi2ExitInitializationMode",
            self.state,
            &[State::InitializationMode],
        )?;
        if self.dirty {
            self.rebuild_model()?;
        }
        self.state = State::StepComplete;
        Ok(Status::Ok)
    }

    pub fn terminate(&mut self) -> CallResult {
        expect_state("fmi2Terminate", self.state, &[State::StepComplete])?;
        self.state = State::Terminated;
        Ok(Status::Ok)
    }

    pub fn reset(&mut self) -> CallResult {
        let categories = self.categories;
        *self = Instance::new(self.def, false);
        self.categories = categories;
        Ok(Status::Ok)
    }

    /// Read variables of `T`'s type into `out` (as long as `vrs`).
    pub fn get<T: Scalar>(&mut self, call: &str, vrs: &[u32], out: &mut [T]) -> CallResult {
        if !matches!(
            self.state,
            State::InitializationMode | State::StepComplete | State::Terminated | State::Error
        ) {
            return Err(not_allowed(call, self.state));
        }
        if self.dirty && self.state == State::InitializationMode {
            self.rebuild_model()?;
        }
        // one length for both (the same, as made): one bounds check a value
        let n = self.def.access.len().min(self.values.0.len());
        let (access, values) = (&self.def.access[..n], &self.values.0[..n]);
        let mut groups = 0;
        for (&vr, out) in vrs.iter().zip(out.iter_mut()) {
            let i = vr as usize;
            if i < n && access[i].ty == T::TYPE {
                *out = T::from_f64(values[i]);
                groups |= access[i].groups;
            } else {
                // the error that names it
                return Err(self
                    .variable(vr, T::TYPE)
                    .err()
                    .unwrap_or(CallError::UnknownVr(vr)));
            }
        }
        let stale = groups & !self.fresh;
        if stale != 0 {
            // outputs of groups not written since the step: write them,
            // and read again (every reference was checked above)
            self.write_groups(stale)?;
            let values = &self.values.0;
            for (&vr, out) in vrs.iter().zip(out) {
                *out = T::from_f64(values[vr as usize]);
            }
        }
        Ok(Status::Ok)
    }

    /// Have the model write the outputs of `groups` and check them: an
    /// output that is not finite is an error naming it.
    #[inline(never)]
    fn write_groups(&mut self, groups: u32) -> Result<(), CallError> {
        let Some(model) = &self.model else {
            return Ok(());
        };
        model.write_outputs(&self.def.vars, &mut self.values, groups);
        self.fresh |= groups;
        let values = &self.values.0;
        let finite = self
            .def
            .group_runs
            .iter()
            .filter(|(bit, _)| bit & groups != 0)
            .all(|(_, run)| crate::table::all_finite(&values[run.clone()]));
        if finite {
            return Ok(());
        }
        let access = &self.def.access;
        let name = self
            .def
            .outputs
            .iter()
            .find(|vr| {
                access[vr.0 as usize].groups & groups != 0 && !values[vr.0 as usize].is_finite()
            })
            .and_then(|vr| self.def.table.get(vr.0))
            .map_or("?", |v| v.name.as_str());
        Err(CallError::OutputNotFinite {
            t: self.time,
            name: name.to_string(),
        })
    }

    /// Write variables of `T`'s type from `values` (as long as `vrs`).
    pub fn set<T: Scalar>(&mut self, call: &str, vrs: &[u32], values: &[T]) -> CallResult {
        let ty = T::TYPE;
        let phase = match self.state {
            State::Instantiated => SetPhase::Instantiated,
            State::InitializationMode => SetPhase::Initialization,
            State::StepComplete => SetPhase::Stepping,
            state => return Err(not_allowed(call, state)),
        };
        // Check everything first, so a rejected call changes nothing: the
        // packed access table for all, the full variable for the error
        let access = &self.def.access;
        let mut all_fine = true;
        let mut parameters = false;
        for (&vr, &v) in vrs.iter().zip(values) {
            let Some(a) = access.get(vr as usize) else {
                all_fine = false;
                break;
            };
            parameters |= a.parameter;
            all_fine &= a.ty == ty && a.settable[phase as usize] && a.accepts(v.to_f64());
        }
        if !all_fine {
            for (&vr, &v) in vrs.iter().zip(values) {
                let var = self.variable(vr, ty)?;
                if !var.settable(phase) {
                    return Err(CallError::NotSettable {
                        name: var.name.clone(),
                        causality: var.causality,
                        variability: var.variability,
                        ty,
                        state: self.state,
                    });
                }
                var.check(v.to_f64())?;
            }
        }
        let slots = &mut self.values.0;
        if parameters {
            // a changed parameter rebuilds the model before it is used
            for (&vr, &v) in vrs.iter().zip(values) {
                let (slot, v) = (&mut slots[vr as usize], v.to_f64());
                if *slot != v && access[vr as usize].parameter {
                    self.dirty = true;
                }
                *slot = v;
            }
        } else {
            // the inputs of a step: every one checked above
            for (&vr, &v) in vrs.iter().zip(values) {
                slots[vr as usize] = v.to_f64();
            }
        }
        Ok(Status::Ok)
    }

    fn variable(&self, vr: u32, ty: VarType) -> Result<&'static crate::table::Variable, CallError> {
        let var = self.def.table.get(vr).ok_or(CallError::UnknownVr(vr))?;
        if var.ty != ty {
            return Err(CallError::WrongType {
                name: var.name.clone(),
                vr,
                actual: var.ty,
                asked: ty,
            });
        }
        Ok(var)
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> CallResult {
        expect_state("fmi2DoStep", self.state, &[State::StepComplete])?;
        if !(h.is_finite() && h > 0.0) {
            return Err(CallError::StepSize(h));
        }
        if !same_time(t, self.time) {
            return Err(CallError::CommunicationPoint { t, time: self.time });
        }
        if let Some(stop) = self.experiment.stop_time
            && t + h > stop
            && !same_time(t + h, stop)
        {
            return Err(CallError::PastStop { end: t + h, stop });
        }
        let model = self.model.as_mut().ok_or_else(|| CallError::NoModel)?;
        let result = model.do_step(&self.def.vars, &mut self.values, t, h, &mut self.log);
        let warned = !self.log.warnings.is_empty();
        if warned || !self.log.events.is_empty() {
            self.take_log();
        }
        result.map_err(|source| CallError::Step { t, source })?;
        // the grouped outputs are written when read
        self.fresh = 0;
        // a branch-free pass over the runs of the outputs written by the
        // step; only if that finds a value that is not finite, look for its
        // output
        let values = &self.values.0;
        let access = &self.def.access;
        if !self
            .def
            .output_runs
            .iter()
            .all(|run| crate::table::all_finite(&values[run.clone()]))
            && let Some(vr) =
                self.def.outputs.iter().find(|vr| {
                    access[vr.0 as usize].groups == 0 && !values[vr.0 as usize].is_finite()
                })
        {
            return Err(CallError::NotFinite {
                t,
                name: self
                    .def
                    .table
                    .get(vr.0)
                    .map_or("?", |v| v.name.as_str())
                    .to_string(),
            });
        }
        self.time = t + h;
        Ok(if warned { Status::Warning } else { Status::Ok })
    }

    /// A step's messages into the outbox (out of line: most steps have none).
    #[cold]
    fn take_log(&mut self) {
        for text in self.log.events.drain(..) {
            self.outbox.push(Message {
                status: Status::Ok,
                category: "logEvents",
                text,
            });
        }
        for text in self.log.warnings.drain(..) {
            self.outbox.push(Message {
                status: Status::Warning,
                category: "logStatusWarning",
                text,
            });
        }
    }

    /// Whether a call left messages for the logger.
    pub fn has_messages(&self) -> bool {
        !self.outbox.is_empty()
    }

    /// fmi2GetRealStatus(fmi2LastSuccessfulTime).
    pub fn last_successful_time(&self) -> f64 {
        self.time
    }

    pub fn may_get_fmu_state(&self) -> CallResult {
        // only validates the state; the ABI layer stores the snapshot.
        // FMI 2.0 (section 4.2.4) allows fmi2GetFMUstate in the error state
        // too, e.g. for a master to keep the failed state for debugging.
        expect_state(
            "fmi2GetFMUstate",
            self.state,
            &[
                State::Instantiated,
                State::InitializationMode,
                State::StepComplete,
                State::Terminated,
                State::Error,
            ],
        )?;
        Ok(Status::Ok)
    }

    pub fn to_snapshot(&self) -> Snapshot<M> {
        Snapshot {
            guid: self.def.guid.clone(),
            format: M::STATE_FORMAT,
            state: self.state,
            values: self.values.clone(),
            model: self.model.clone(),
            experiment: self.experiment,
            time: self.time,
            dirty: self.dirty,
        }
    }

    pub fn restore(&mut self, snap: &Snapshot<M>) -> CallResult {
        if snap.guid != self.def.guid
            || snap.format != M::STATE_FORMAT
            || snap.values.0.len() != self.values.0.len()
        {
            return Err(CallError::ForeignState);
        }
        self.state = snap.state;
        self.values = snap.values.clone();
        self.model = snap.model.clone();
        self.experiment = snap.experiment;
        self.time = snap.time;
        self.dirty = snap.dirty;
        // the grouped outputs are written from the restored model when read
        self.fresh = 0;
        Ok(Status::Ok)
    }

    pub fn serialize(snap: &Snapshot<M>) -> Result<Vec<u8>, CallError> {
        postcard::to_allocvec(snap).map_err(CallError::Serialize)
    }

    pub fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot<M>, CallError> {
        let snap: Snapshot<M> = postcard::from_bytes(bytes).map_err(CallError::Deserialize)?;
        if snap.guid != self.def.guid || snap.format != M::STATE_FORMAT {
            return Err(CallError::ForeignSerializedState);
        }
        Ok(snap)
    }
}

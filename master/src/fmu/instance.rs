//! One FMU co-simulation instance as a [`Slave`]: instantiation, the one
//! path every call takes ([`FmuSlave::call`]), the typed getters and
//! setters, and freeing.

use std::ffi::CString;
use std::ptr::NonNull;
use std::sync::Arc;
use std::sync::atomic::Ordering;

use fmi2_schema::ModelDescription;
use fmi2_sys::{
    Boolean, CallbackFunctions, Component, FALSE, Fmi2String, RawStatus, Status, TRUE,
    ValueReference, status_kind,
};

use super::binding::{Binding, Functions, c_string};
use super::guard::{self, Callee};
use super::logging::{LogMessage, LogSink, fmu_master_logger, quote};
use super::state::StateRegistry;
use super::{Fmu, FmuError};
use crate::slave::{CallError, Slave, SlaveError, SlaveResult};

unsafe extern "C" {
    /// C's `calloc`, for `allocateMemory` (FMI 2.0 requires zeroed memory).
    fn calloc(nobj: usize, size: usize) -> *mut std::ffi::c_void;
    /// C's `free`, for `freeMemory`.
    fn free(obj: *mut std::ffi::c_void);
}

/// The instance pointer fmi2Instantiate returned.
struct ComponentPtr(NonNull<std::ffi::c_void>);

// SAFETY: FMI 2.0 lets an instance be called from any thread as long as
// calls to one instance are not concurrent. ComponentPtr is only used by
// FmuSlave methods taking `&mut self` (and its Drop), so calls are
// serialised; it is deliberately not Sync.
unsafe impl Send for ComponentPtr {}

/// The boxed `fmi2CallbackFunctions` the FMU may keep a pointer to.
struct CallbacksPtr(NonNull<CallbackFunctions>);

// SAFETY: the struct is immutable after creation; its environment pointer
// targets a LogSink, which is Sync. Freed only in FmuSlave::drop.
unsafe impl Send for CallbacksPtr {}

/// The call time limit of a new instance (see [`FmuSlave::set_call_limit`]).
pub const DEFAULT_CALL_LIMIT: std::time::Duration = std::time::Duration::from_secs(60);

fn boolean(b: bool) -> Boolean {
    if b { TRUE } else { FALSE }
}

/// An FMI 2.0 co-simulation instance of an [`Fmu`].
///
/// Implements [`Slave`]; every call whose status is not fmi2OK or
/// fmi2Warning is a [`SlaveError`] naming the instance, the call and what
/// the FMU logged. Dropping it calls fmi2FreeInstance.
pub struct FmuSlave {
    name: String,
    component: ComponentPtr,
    callbacks: CallbacksPtr,
    pub(super) states: Arc<StateRegistry>,
    bool_scratch: Vec<Boolean>,
    no_set_fmu_state_prior: bool,
    /// Who this is in fault reports, and its call time limit.
    callee: Callee,
    /// The simulated time (the last communication point), for reports.
    time: f64,
    // Fields drop in declaration order, after `Drop::drop` freed the
    // instance: the library handle before the last `Arc<Fmu>` (in `sink` and
    // `fmu`), whose drop deletes an unpacked archive's folder.
    binding: Arc<Binding>,
    sink: Arc<LogSink>,
    fmu: Arc<Fmu>,
}

impl std::fmt::Debug for FmuSlave {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FmuSlave")
            .field("name", &self.name)
            .field("fmu", &self.fmu.path())
            .finish()
    }
}

impl FmuSlave {
    pub(super) fn new(
        fmu: Arc<Fmu>,
        instance_name: &str,
        logging_on: bool,
    ) -> Result<FmuSlave, FmuError> {
        let binding = Arc::clone(fmu.binding());
        let md = fmu.model_description();
        let fail = |log: String| FmuError::Instantiate {
            path: fmu.path().to_path_buf(),
            instance: instance_name.to_string(),
            log,
        };
        if binding.fatal.load(Ordering::Acquire) {
            return Err(fail(
                "an earlier call returned fmi2Fatal, the FMU can no longer be used".into(),
            ));
        }
        let once = md
            .co_simulation
            .as_ref()
            .is_some_and(|cs| cs.can_be_instantiated_only_once_per_process);
        let nul = |what: &str| fail(format!("the {what} contains a NUL byte"));
        let c_name = CString::new(instance_name).map_err(|_| nul("instance name"))?;
        let c_guid = CString::new(md.guid.as_str()).map_err(|_| nul("GUID"))?;
        let c_resources = CString::new(fmu.resource_uri()).map_err(|_| nul("resource path"))?;

        if binding.live_instances.fetch_add(1, Ordering::AcqRel) > 0 && once {
            binding.live_instances.fetch_sub(1, Ordering::AcqRel);
            return Err(fail(
                "the FMU declares canBeInstantiatedOnlyOncePerProcess and is already instantiated"
                    .into(),
            ));
        }

        let sink = LogSink::new(Arc::clone(&fmu), logging_on);
        let callbacks = Box::new(CallbackFunctions {
            logger: Some(fmu_master_logger),
            allocate_memory: Some(calloc),
            free_memory: Some(free),
            step_finished: None,
            component_environment: sink.environment(),
        });
        let callbacks = CallbacksPtr(NonNull::from(Box::leak(callbacks)));

        let callee = Callee::new(guard::label(instance_name), Some(DEFAULT_CALL_LIMIT), 0);
        let in_call = guard::enter(&callee, "fmi2Instantiate", 0.0);
        // SAFETY: all strings are NUL-terminated and live across the call;
        // the callbacks struct and the sink it points to stay alive until
        // after fmi2FreeInstance (FmuSlave::drop), as FMI 2.0 requires.
        let component = unsafe {
            (binding.functions.instantiate)(
                c_name.as_ptr(),
                fmi2_sys::CO_SIMULATION,
                c_guid.as_ptr(),
                c_resources.as_ptr(),
                callbacks.0.as_ptr(),
                FALSE,
                boolean(logging_on),
            )
        };
        drop(in_call);
        let Some(component) = NonNull::new(component) else {
            binding.live_instances.fetch_sub(1, Ordering::AcqRel);
            // SAFETY: the FMU returned no instance, so nothing refers to the
            // callbacks any more; the pointer came from Box::leak above.
            drop(unsafe { Box::from_raw(callbacks.0.as_ptr()) });
            let log = quote(&sink.take());
            return Err(fail(if log.is_empty() {
                "(fmi2Instantiate returned NULL, the FMU logged nothing)".into()
            } else {
                log
            }));
        };
        Ok(FmuSlave {
            name: instance_name.to_string(),
            component: ComponentPtr(component),
            callbacks,
            states: Arc::new(StateRegistry::default()),
            bool_scratch: Vec::new(),
            no_set_fmu_state_prior: false,
            callee,
            time: 0.0,
            binding,
            sink,
            fmu,
        })
    }

    /// The FMU this is an instance of.
    pub fn fmu(&self) -> &Arc<Fmu> {
        &self.fmu
    }

    /// The messages the FMU logged since the last call (oldest first; at
    /// most the last 10 000 and 1 MiB are kept). With logging on
    /// (`logging_on` at instantiation, `master run --log`) each message
    /// also goes to stderr as it comes.
    pub fn take_log(&mut self) -> Vec<LogMessage> {
        self.sink.take()
    }

    /// The longest any one call may take before the watchdog (when
    /// installed, [`guard::install`]) reports it hung; `None`: no limit.
    pub fn set_call_limit(&mut self, limit: Option<std::time::Duration>) {
        self.callee.set_limit(limit);
    }

    /// The `noSetFMUStatePriorToCurrentPoint` argument of fmi2DoStep; false
    /// (the default) keeps rollback with [`FmuSlave::set_fmu_state`]
    /// possible.
    pub fn set_no_rollback(&mut self, no_set_fmu_state_prior: bool) {
        self.no_set_fmu_state_prior = no_set_fmu_state_prior;
    }

    /// A call refused by the master before it reached the FMU.
    #[cold]
    pub(super) fn refuse(&self, call: &str, reason: impl Into<String>) -> SlaveError {
        SlaveError::refused(&self.name, call, reason)
    }

    /// The one path of every call into the instance. Refused after
    /// fmi2Fatal; otherwise `f` makes the call with the instance pointer and
    /// the function table, and a status other than fmi2OK / fmi2Warning
    /// becomes an error quoting what the FMU logged during the call.
    ///
    /// `f` is where the `unsafe` FFI call is, each with its own argument
    /// contract; calls are serialised by `&mut self`.
    pub(super) fn call(
        &mut self,
        call: &'static str,
        f: impl FnOnce(Component, &Functions) -> RawStatus,
    ) -> SlaveResult<Status> {
        if self.binding.fatal.load(Ordering::Acquire) {
            return Err(self.refuse(
                call,
                "not called: an earlier call returned fmi2Fatal, the FMU can no longer be used",
            ));
        }
        let mark = self.sink.mark();
        let in_call = guard::enter(&self.callee, call, self.time);
        let raw = f(self.component.0.as_ptr(), &self.binding.functions);
        drop(in_call);
        match Status::from_raw(raw) {
            Some(s) if s.is_success() => Ok(s),
            _ => Err(self.failed(call, raw, mark)),
        }
    }

    /// The error of a call that returned `raw`, not fmi2OK / fmi2Warning,
    /// quoting what the FMU logged since `mark`; after fmi2Fatal no call
    /// reaches the FMU again. Out of line: the path of every call stays
    /// short.
    #[cold]
    #[inline(never)]
    fn failed(&self, call: &'static str, raw: RawStatus, mark: u64) -> SlaveError {
        let log = self.sink.quote_since(mark);
        let cause = match Status::from_raw(raw) {
            Some(status) => {
                if status == Status::Fatal {
                    self.binding.fatal.store(true, Ordering::Release);
                }
                CallError::Status { status, log }
            }
            None => CallError::NotAStatus { raw, log },
        };
        SlaveError {
            instance: self.name.clone(),
            call: call.to_string(),
            cause,
        }
    }

    /// A call that takes only the instance.
    fn call_plain(
        &mut self,
        call: &'static str,
        f: impl FnOnce(&Functions) -> unsafe extern "C" fn(Component) -> RawStatus,
    ) -> SlaveResult<()> {
        // SAFETY: the function takes the live instance only.
        self.call(call, |c, fns| unsafe { f(fns)(c) }).map(drop)
    }

    pub(super) fn check_len(&self, call: &str, vrs: usize, values: usize) -> SlaveResult<()> {
        if vrs == values {
            Ok(())
        } else {
            Err(self.refuse(call, format!("{vrs} value references but {values} values")))
        }
    }

    /// Refuse a call the FMU does not declare it supports.
    pub(super) fn require(&self, call: &str, ok: bool, flag: &str) -> SlaveResult<()> {
        if ok {
            Ok(())
        } else {
            Err(self.refuse(call, format!("the FMU does not declare {flag}")))
        }
    }

    /// The FMU's `<CoSimulation>` capabilities.
    pub(super) fn cs(&self) -> &fmi2_schema::CoSimulation {
        // Fmu::open refuses FMUs without <CoSimulation>.
        static NONE: std::sync::OnceLock<fmi2_schema::CoSimulation> = std::sync::OnceLock::new();
        self.fmu
            .model_description()
            .co_simulation
            .as_ref()
            .unwrap_or_else(|| NONE.get_or_init(Default::default))
    }

    /// fmi2Reset: back to the state right after fmi2Instantiate.
    pub fn reset(&mut self) -> SlaveResult<()> {
        self.call_plain("fmi2Reset", |f| f.reset)
    }

    /// fmi2CancelStep (only meaningful for asynchronous doStep).
    pub fn cancel_step(&mut self) -> SlaveResult<()> {
        self.call_plain("fmi2CancelStep", |f| f.cancel_step)
    }

    /// fmi2SetDebugLogging with the given categories (empty: all).
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> SlaveResult<()> {
        const CALL: &str = "fmi2SetDebugLogging";
        let owned = categories
            .iter()
            .map(|c| CString::new(*c))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|_| self.refuse(CALL, "a category contains a NUL byte"))?;
        let ptrs: Vec<Fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        let list = if ptrs.is_empty() {
            std::ptr::null()
        } else {
            ptrs.as_ptr()
        };
        // SAFETY: list holds ptrs.len() NUL-terminated strings alive for the
        // call (or is NULL for none).
        self.call(CALL, |c, f| unsafe {
            (f.set_debug_logging)(c, boolean(on), ptrs.len(), list)
        })
        .map(drop)
    }

    /// fmi2DoStep with an explicit `noSetFMUStatePriorToCurrentPoint`;
    /// returns the status, so fmi2Warning can be told from fmi2OK.
    pub fn do_step_status(
        &mut self,
        t: f64,
        h: f64,
        no_set_fmu_state_prior: bool,
    ) -> SlaveResult<Status> {
        self.time = t;
        // SAFETY: scalar arguments only.
        let status = self.call("fmi2DoStep", |c, f| unsafe {
            (f.do_step)(c, t, h, boolean(no_set_fmu_state_prior))
        })?;
        self.time = t + h;
        Ok(status)
    }

    /// fmi2GetRealStatus(fmi2LastSuccessfulTime), e.g. after a discarded
    /// step.
    pub fn last_successful_time(&mut self) -> SlaveResult<f64> {
        let mut value = 0.0;
        // SAFETY: value is a valid out pointer for an fmi2Real.
        self.call("fmi2GetRealStatus(fmi2LastSuccessfulTime)", |c, f| unsafe {
            (f.get_real_status)(c, status_kind::LAST_SUCCESSFUL_TIME, &mut value)
        })?;
        Ok(value)
    }

    /// fmi2GetStatus(fmi2DoStepStatus), for asynchronous doStep.
    pub fn do_step_status_query(&mut self) -> SlaveResult<Status> {
        const CALL: &str = "fmi2GetStatus(fmi2DoStepStatus)";
        let mut value: RawStatus = 0;
        // SAFETY: value is a valid out pointer for an fmi2Status.
        self.call(CALL, |c, f| unsafe {
            (f.get_status)(c, status_kind::DO_STEP_STATUS, &mut value)
        })?;
        Status::from_raw(value)
            .ok_or_else(|| self.refuse(CALL, format!("gave {value}, which is not an fmi2Status")))
    }

    /// fmi2GetBooleanStatus(fmi2Terminated): the FMU wants to stop.
    pub fn terminated(&mut self) -> SlaveResult<bool> {
        let mut value: Boolean = FALSE;
        // SAFETY: value is a valid out pointer for an fmi2Boolean.
        self.call("fmi2GetBooleanStatus(fmi2Terminated)", |c, f| unsafe {
            (f.get_boolean_status)(c, status_kind::TERMINATED, &mut value)
        })?;
        Ok(value != FALSE)
    }

    /// fmi2GetString; the strings are copied before the next call.
    pub fn get_string(&mut self, vrs: &[u32]) -> SlaveResult<Vec<String>> {
        if vrs.is_empty() {
            return Ok(Vec::new());
        }
        let mut ptrs: Vec<Fmi2String> = vec![std::ptr::null(); vrs.len()];
        let out = (ptrs.as_mut_ptr(), ptrs.len());
        self.values_call("fmi2GetString", vrs, out, |f| f.get_string)?;
        // SAFETY: the FMU returned NULL or NUL-terminated strings valid until
        // its next call, and we copy them now.
        Ok(ptrs.iter().map(|p| unsafe { c_string(*p) }).collect())
    }

    /// fmi2SetString.
    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> SlaveResult<()> {
        const CALL: &str = "fmi2SetString";
        self.check_len(CALL, vrs.len(), values.len())?;
        let owned = values
            .iter()
            .map(|v| CString::new(*v))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|_| self.refuse(CALL, "a value contains a NUL byte"))?;
        let ptrs: Vec<Fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        self.values_call(CALL, vrs, (ptrs.as_ptr(), ptrs.len()), |f| f.set_string)
    }

    /// Refuse a call the FMU does not declare (`declared` is its
    /// capability `flag`) or whose slices do not pair up (`lengths`: value
    /// references against values).
    fn preconditions(
        &self,
        call: &str,
        (declared, flag): (bool, &str),
        lengths: &[(usize, usize)],
    ) -> SlaveResult<()> {
        self.require(call, declared, flag)?;
        for &(vrs, values) in lengths {
            self.check_len(call, vrs, values)?;
        }
        Ok(())
    }

    /// fmi2GetDirectionalDerivative: `dv_unknown = J * dv_known`.
    pub fn get_directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> SlaveResult<()> {
        const CALL: &str = "fmi2GetDirectionalDerivative";
        let flag = self.cs().provides_directional_derivative;
        self.preconditions(
            CALL,
            (flag, "providesDirectionalDerivative"),
            &[
                (knowns.len(), dv_known.len()),
                (unknowns.len(), dv_unknown.len()),
            ],
        )?;
        // SAFETY: each pointer/length pair comes from one slice.
        self.call(CALL, |c, f| unsafe {
            (f.get_directional_derivative)(
                c,
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                dv_known.as_ptr(),
                dv_unknown.as_mut_ptr(),
            )
        })
        .map(drop)
    }

    /// fmi2SetRealInputDerivatives (`order[i]`-th time derivative of input
    /// `vrs[i]`).
    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[u32],
        order: &[i32],
        values: &[f64],
    ) -> SlaveResult<()> {
        const CALL: &str = "fmi2SetRealInputDerivatives";
        let flag = self.cs().can_interpolate_inputs;
        let lengths = [(vrs.len(), values.len()), (vrs.len(), order.len())];
        self.preconditions(CALL, (flag, "canInterpolateInputs"), &lengths)?;
        let (n, vrs, order, values) = (vrs.len(), vrs.as_ptr(), order.as_ptr(), values.as_ptr());
        // SAFETY: the three slices have n elements.
        self.call(CALL, |c, f| unsafe {
            (f.set_real_input_derivatives)(c, vrs, n, order, values)
        })
        .map(drop)
    }

    /// fmi2GetRealOutputDerivatives.
    pub fn get_real_output_derivatives(
        &mut self,
        vrs: &[u32],
        order: &[i32],
        values: &mut [f64],
    ) -> SlaveResult<()> {
        const CALL: &str = "fmi2GetRealOutputDerivatives";
        let max = self.cs().max_output_derivative_order;
        let flag = format!("maxOutputDerivativeOrder >= the requested order (it declares {max})");
        let declared = order.iter().all(|&o| o >= 1 && o as u32 <= max);
        let lengths = [(vrs.len(), values.len()), (vrs.len(), order.len())];
        self.preconditions(CALL, (declared, &flag), &lengths)?;
        let (n, vrs, order, values) =
            (vrs.len(), vrs.as_ptr(), order.as_ptr(), values.as_mut_ptr());
        // SAFETY: the three slices have n elements.
        self.call(CALL, |c, f| unsafe {
            (f.get_real_output_derivatives)(c, vrs, n, order, values)
        })
        .map(drop)
    }

    /// One getter or setter call (fmi2GetReal / SetReal / ... by the
    /// function `f` picks, `values` its value array of `n_values`): lengths
    /// checked, nothing called for no variables.
    fn values_call<P>(
        &mut self,
        call: &'static str,
        vrs: &[u32],
        (values, n_values): (P, usize),
        f: impl FnOnce(&Functions) -> ValuesFn<P>,
    ) -> SlaveResult<()> {
        self.check_len(call, vrs.len(), n_values)?;
        if vrs.is_empty() {
            return Ok(());
        }
        // SAFETY: `f` picks this library's getter or setter for the element
        // type behind P; `values` points to vrs.len() elements (checked).
        self.call(call, |c, fns| unsafe {
            f(fns)(c, vrs.as_ptr(), vrs.len(), values)
        })
        .map(drop)
    }
}

/// A getter (`P = *mut T`) or setter (`P = *const T`) of fmi2-sys.
type ValuesFn<P> = unsafe extern "C" fn(Component, *const ValueReference, usize, P) -> RawStatus;

impl Drop for FmuSlave {
    fn drop(&mut self) {
        self.free_dropped_states();
        self.states.close();
        self.binding.live_instances.fetch_sub(1, Ordering::AcqRel);
        if self.binding.fatal.load(Ordering::Acquire) {
            // After fmi2Fatal the standard forbids every call, including
            // fmi2FreeInstance: the instance is leaked, and so are the
            // callbacks and the log sink it may still point to.
            std::mem::forget(Arc::clone(&self.sink));
            return;
        }
        let in_call = guard::enter(&self.callee, "fmi2FreeInstance", self.time);
        // SAFETY: the instance is live and freed exactly once. This also
        // frees the FMU states still held by FmuState handles (the registry
        // is closed above, so they are not freed again).
        unsafe { (self.binding.functions.free_instance)(self.component.0.as_ptr()) };
        drop(in_call);
        // SAFETY: the pointer came from Box::leak in FmuSlave::new, and the
        // instance that could use it is gone.
        drop(unsafe { Box::from_raw(self.callbacks.0.as_ptr()) });
    }
}

impl Slave for FmuSlave {
    fn instance_name(&self) -> &str {
        &self.name
    }

    fn model_description(&self) -> &ModelDescription {
        self.fmu.model_description()
    }

    fn setup_experiment(
        &mut self,
        start: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> SlaveResult<()> {
        self.time = start;
        // SAFETY: scalar arguments only.
        self.call("fmi2SetupExperiment", |c, f| unsafe {
            (f.setup_experiment)(
                c,
                boolean(tolerance.is_some()),
                tolerance.unwrap_or(0.0),
                start,
                boolean(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        })
        .map(drop)
    }

    fn enter_initialization_mode(&mut self) -> SlaveResult<()> {
        self.call_plain("fmi2EnterInitializationMode", |f| {
            f.enter_initialization_mode
        })
    }

    fn exit_initialization_mode(&mut self) -> SlaveResult<()> {
        self.call_plain("fmi2ExitInitializationMode", |f| f.exit_initialization_mode)
    }

    fn do_step(&mut self, t: f64, h: f64) -> SlaveResult<()> {
        let no_prior = self.no_set_fmu_state_prior;
        self.do_step_status(t, h, no_prior).map(drop)
    }

    fn terminate(&mut self) -> SlaveResult<()> {
        self.call_plain("fmi2Terminate", |f| f.terminate)
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> SlaveResult<()> {
        let out = (values.as_mut_ptr(), values.len());
        self.values_call("fmi2GetReal", vrs, out, |f| f.get_real)
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> SlaveResult<()> {
        let input = (values.as_ptr(), values.len());
        self.values_call("fmi2SetReal", vrs, input, |f| f.set_real)
    }

    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> SlaveResult<()> {
        let out = (values.as_mut_ptr(), values.len());
        self.values_call("fmi2GetInteger", vrs, out, |f| f.get_integer)
    }

    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> SlaveResult<()> {
        let input = (values.as_ptr(), values.len());
        self.values_call("fmi2SetInteger", vrs, input, |f| f.set_integer)
    }

    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> SlaveResult<()> {
        // fmi2Boolean is a C int: go through a reused scratch buffer
        self.check_len("fmi2GetBoolean", vrs.len(), values.len())?;
        let mut scratch = std::mem::take(&mut self.bool_scratch);
        scratch.clear();
        scratch.resize(vrs.len(), FALSE);
        let out = (scratch.as_mut_ptr(), scratch.len());
        let result = self.values_call("fmi2GetBoolean", vrs, out, |f| f.get_boolean);
        if result.is_ok() {
            for (v, b) in values.iter_mut().zip(&scratch) {
                *v = *b != FALSE;
            }
        }
        self.bool_scratch = scratch;
        result
    }

    fn stop_requested(&mut self) -> Option<f64> {
        // an FMU that cannot answer (fmi2Discard for the status kind) does
        // not ask to stop
        if !self.terminated().unwrap_or(false) {
            return None;
        }
        let reached = self
            .last_successful_time()
            .ok()
            .filter(|t| t.is_finite() && *t >= self.time);
        Some(reached.unwrap_or(self.time))
    }

    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> SlaveResult<()> {
        self.check_len("fmi2SetBoolean", vrs.len(), values.len())?;
        let mut scratch = std::mem::take(&mut self.bool_scratch);
        scratch.clear();
        scratch.extend(values.iter().map(|&b| boolean(b)));
        let input = (scratch.as_ptr(), scratch.len());
        let result = self.values_call("fmi2SetBoolean", vrs, input, |f| f.set_boolean);
        self.bool_scratch = scratch;
        result
    }
}

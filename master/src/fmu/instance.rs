//! One FMU co-simulation instance as a [`Slave`], with its callbacks, its
//! log sink and its FMU states.

use std::collections::VecDeque;
use std::ffi::{CString, c_char, c_int, c_void};
use std::ptr::NonNull;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use fmi2_schema::{ModelDescription, VariableKind};

use super::binding::{
    self, Binding, Boolean, CallbackFunctions, Component, FMI2_COSIMULATION, FMI2_FALSE, FMI2_TRUE,
    Fmi2String, FmuStatePtr, RawStatus, Status, ValueReference,
};
use super::{Fmu, FmuError};
use crate::slave::{Slave, SlaveError, SlaveResult};

/// The most messages kept per instance; older ones are dropped first.
const LOG_CAPACITY: usize = 10_000;
/// The most log messages quoted in one error.
const MAX_QUOTED: usize = 8;

/// One message an FMU passed to the logger callback.
#[derive(Debug, Clone, PartialEq)]
pub struct LogMessage {
    /// The instance name the FMU gave (normally the one we instantiated).
    pub instance: String,
    pub status: Status,
    pub category: String,
    /// The formatted text, with `#r12#`-style references replaced by the
    /// variable names.
    pub message: String,
}

impl std::fmt::Display for LogMessage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "[{}]", self.status.name())?;
        if !self.category.is_empty() {
            write!(f, " [{}]", self.category)?;
        }
        write!(f, " {}", self.message)
    }
}

/// Where the logger callback puts an instance's messages. The instance's
/// `componentEnvironment` points here.
struct LogSink {
    fmu: Arc<Fmu>,
    /// Messages ever logged; lets a call find the ones logged during it
    /// without taking the lock.
    total: AtomicU64,
    messages: Mutex<VecDeque<LogMessage>>,
}

impl LogSink {
    fn push(&self, message: LogMessage) {
        let mut q = self.messages.lock().unwrap_or_else(|e| e.into_inner());
        if q.len() >= LOG_CAPACITY {
            q.pop_front();
        }
        q.push_back(message);
        self.total.fetch_add(1, Ordering::Release);
    }

    /// The messages logged since `mark` (a value of `total`), as far as
    /// they are still kept.
    fn since(&self, mark: u64) -> Vec<LogMessage> {
        let q = self.messages.lock().unwrap_or_else(|e| e.into_inner());
        let new = self.total.load(Ordering::Acquire).saturating_sub(mark) as usize;
        let skip = q.len().saturating_sub(new);
        q.iter().skip(skip).cloned().collect()
    }

    fn take(&self) -> Vec<LogMessage> {
        let mut q = self.messages.lock().unwrap_or_else(|e| e.into_inner());
        q.drain(..).collect()
    }
}

/// Called by the C shim `fmu_master_logger` (logger.c) with the formatted
/// text.
///
/// # Safety
/// `env` is NULL or the `componentEnvironment` of a live [`FmuSlave`] (an
/// `Arc<LogSink>` pointer); the strings are NULL or NUL-terminated.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmu_master_log_message(
    env: *mut c_void,
    instance: Fmi2String,
    status: c_int,
    category: Fmi2String,
    message: Fmi2String,
) {
    // SAFETY: the strings are NULL or NUL-terminated, valid for this call
    // (FMI 2.0 logger contract).
    let (instance, category, text) = unsafe {
        (
            binding::c_string(instance),
            binding::c_string(category),
            binding::c_string(message),
        )
    };
    let status = Status::from_raw(status).unwrap_or(Status::Error);
    if env.is_null() {
        // A non-conforming FMU that dropped our componentEnvironment: do not
        // lose the message.
        eprintln!("{instance}: [{}] [{category}] {text}", status.name());
        return;
    }
    // SAFETY: env is the Arc<LogSink> pointer we passed in the callbacks;
    // the FmuSlave keeps that Arc alive until after fmi2FreeInstance, and
    // LogSink is Sync (the FMU may log from any thread).
    let sink = unsafe { &*(env as *const LogSink) };
    // Never unwind into C.
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let message = expand_references(&text, sink.fmu.model_description());
        sink.push(LogMessage {
            instance,
            status,
            category,
            message,
        });
    }));
}

/// Replace FMI 2.0 variable references in a log message, `#r12#` (type
/// letter r/i/b/s and value reference), by the variable's name; `##` is a
/// literal `#`. Anything else is left as it is.
fn expand_references(text: &str, md: &ModelDescription) -> String {
    if !text.contains('#') {
        return text.to_string();
    }
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find('#') {
        out.push_str(&rest[..start]);
        let after = &rest[start + 1..];
        if let Some(tail) = after.strip_prefix('#') {
            out.push('#');
            rest = tail;
            continue;
        }
        let name = after.find('#').and_then(|end| {
            let token = &after[..end];
            let kind = token.chars().next()?;
            let vr: u32 = token.get(1..)?.parse().ok()?;
            md.model_variables
                .variables
                .iter()
                .find(|v| {
                    v.value_reference == vr
                        && matches!(
                            (kind, &v.kind),
                            ('r', VariableKind::Real(_))
                                | ('i', VariableKind::Integer(_))
                                | ('i', VariableKind::Enumeration(_))
                                | ('b', VariableKind::Boolean(_))
                                | ('s', VariableKind::String(_))
                        )
                })
                .map(|v| (v.name.as_str(), end))
        });
        match name {
            Some((name, end)) => {
                out.push_str(name);
                rest = &after[end + 1..];
            }
            None => {
                out.push('#');
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

/// The instance pointer fmi2Instantiate returned.
struct ComponentPtr(NonNull<c_void>);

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

/// An FMI 2.0 co-simulation instance of an [`Fmu`].
///
/// Implements [`Slave`]; every call whose status is not fmi2OK or
/// fmi2Warning is a [`SlaveError`] naming the instance, the call and what
/// the FMU logged. Dropping it calls fmi2FreeInstance.
pub struct FmuSlave {
    name: String,
    component: ComponentPtr,
    callbacks: CallbacksPtr,
    states: Arc<StateRegistry>,
    bool_scratch: Vec<Boolean>,
    no_set_fmu_state_prior: bool,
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

        let sink = Arc::new(LogSink {
            fmu: Arc::clone(&fmu),
            total: AtomicU64::new(0),
            messages: Mutex::new(VecDeque::new()),
        });
        let callbacks = Box::new(CallbackFunctions {
            logger: Some(binding::fmu_master_logger),
            allocate_memory: Some(binding::calloc),
            free_memory: Some(binding::free),
            step_finished: None,
            component_environment: Arc::as_ptr(&sink) as *mut c_void,
        });
        let callbacks = CallbacksPtr(NonNull::from(Box::leak(callbacks)));

        // SAFETY: all strings are NUL-terminated and live across the call;
        // the callbacks struct and the sink it points to stay alive until
        // after fmi2FreeInstance (FmuSlave::drop), as FMI 2.0 requires.
        let component = unsafe {
            (binding.functions.instantiate)(
                c_name.as_ptr(),
                FMI2_COSIMULATION,
                c_guid.as_ptr(),
                c_resources.as_ptr(),
                callbacks.0.as_ptr(),
                FMI2_FALSE,
                if logging_on { FMI2_TRUE } else { FMI2_FALSE },
            )
        };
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
    /// most the last 10 000 are kept).
    pub fn take_log(&mut self) -> Vec<LogMessage> {
        self.sink.take()
    }

    /// The `noSetFMUStatePriorToCurrentPoint` argument of fmi2DoStep; false
    /// (the default) keeps rollback with [`FmuSlave::set_fmu_state`]
    /// possible.
    pub fn set_no_rollback(&mut self, no_set_fmu_state_prior: bool) {
        self.no_set_fmu_state_prior = no_set_fmu_state_prior;
    }

    fn c(&self) -> Component {
        self.component.0.as_ptr()
    }

    fn error(&self, call: &str, message: String) -> SlaveError {
        SlaveError {
            instance: self.name.clone(),
            call: call.to_string(),
            message,
        }
    }

    /// Refuse calls after fmi2Fatal; returns the log mark for `finish`.
    fn begin(&self, call: &str) -> SlaveResult<u64> {
        if self.binding.fatal.load(Ordering::Acquire) {
            return Err(self.error(
                call,
                "not called: an earlier call returned fmi2Fatal, the FMU can no longer be used"
                    .into(),
            ));
        }
        Ok(self.sink.total.load(Ordering::Acquire))
    }

    /// Turn a returned status into a result, quoting the FMU's messages.
    fn finish(&self, call: &str, raw: RawStatus, mark: u64) -> SlaveResult<Status> {
        let status = match Status::from_raw(raw) {
            Some(s) if s.is_success() => return Ok(s),
            Some(s) => s,
            None => {
                return Err(self.error(
                    call,
                    format!(
                        "returned {raw}, which is not an fmi2Status{}",
                        self.log_since(mark)
                    ),
                ));
            }
        };
        if status == Status::Fatal {
            self.binding.fatal.store(true, Ordering::Release);
        }
        Err(self.error(
            call,
            format!("returned {}{}", status.name(), self.log_since(mark)),
        ))
    }

    /// "; the FMU logged: ..." with the error messages logged since `mark`
    /// (or all messages, if none is an error).
    fn log_since(&self, mark: u64) -> String {
        let new = self.sink.since(mark);
        let errors: Vec<LogMessage> = new
            .iter()
            .filter(|m| m.status >= Status::Error)
            .cloned()
            .collect();
        let quoted = quote(if errors.is_empty() { &new } else { &errors });
        if quoted.is_empty() {
            " (the FMU logged no message)".into()
        } else {
            format!("; the FMU logged: {quoted}")
        }
    }

    fn check_len(&self, call: &str, vrs: usize, values: usize) -> SlaveResult<()> {
        if vrs == values {
            Ok(())
        } else {
            Err(self.error(call, format!("{vrs} value references but {values} values")))
        }
    }

    fn capability(&self, call: &str, ok: bool, flag: &str) -> SlaveResult<()> {
        if ok {
            Ok(())
        } else {
            Err(self.error(call, format!("the FMU does not declare {flag}")))
        }
    }

    fn cs(&self) -> &fmi2_schema::CoSimulation {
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
        let mark = self.begin("fmi2Reset")?;
        // SAFETY: live instance, calls serialised by &mut self.
        let raw = unsafe { (self.binding.functions.reset)(self.c()) };
        self.finish("fmi2Reset", raw, mark).map(drop)
    }

    /// fmi2CancelStep (only meaningful for asynchronous doStep).
    pub fn cancel_step(&mut self) -> SlaveResult<()> {
        let mark = self.begin("fmi2CancelStep")?;
        // SAFETY: live instance, calls serialised by &mut self.
        let raw = unsafe { (self.binding.functions.cancel_step)(self.c()) };
        self.finish("fmi2CancelStep", raw, mark).map(drop)
    }

    /// fmi2SetDebugLogging with the given categories (empty: all).
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> SlaveResult<()> {
        const CALL: &str = "fmi2SetDebugLogging";
        let owned = categories
            .iter()
            .map(|c| CString::new(*c))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|_| self.error(CALL, "a category contains a NUL byte".into()))?;
        let ptrs: Vec<Fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        let mark = self.begin(CALL)?;
        // SAFETY: ptrs holds ptrs.len() NUL-terminated strings alive for the
        // call; live instance, calls serialised by &mut self.
        let raw = unsafe {
            (self.binding.functions.set_debug_logging)(
                self.c(),
                if on { FMI2_TRUE } else { FMI2_FALSE },
                ptrs.len(),
                if ptrs.is_empty() {
                    std::ptr::null()
                } else {
                    ptrs.as_ptr()
                },
            )
        };
        self.finish(CALL, raw, mark).map(drop)
    }

    /// fmi2DoStep with an explicit `noSetFMUStatePriorToCurrentPoint`;
    /// returns the status, so fmi2Warning can be told from fmi2OK.
    pub fn do_step_status(
        &mut self,
        t: f64,
        h: f64,
        no_set_fmu_state_prior: bool,
    ) -> SlaveResult<Status> {
        let mark = self.begin("fmi2DoStep")?;
        // SAFETY: live instance, calls serialised by &mut self.
        let raw = unsafe {
            (self.binding.functions.do_step)(
                self.c(),
                t,
                h,
                if no_set_fmu_state_prior {
                    FMI2_TRUE
                } else {
                    FMI2_FALSE
                },
            )
        };
        self.finish("fmi2DoStep", raw, mark)
    }

    /// fmi2GetRealStatus(fmi2LastSuccessfulTime), e.g. after a discarded
    /// step.
    pub fn last_successful_time(&mut self) -> SlaveResult<f64> {
        const CALL: &str = "fmi2GetRealStatus(fmi2LastSuccessfulTime)";
        let mut value = 0.0;
        let mark = self.begin(CALL)?;
        // SAFETY: value is a valid out pointer; kind 2 is
        // fmi2LastSuccessfulTime; live instance, serialised by &mut self.
        let raw = unsafe { (self.binding.functions.get_real_status)(self.c(), 2, &mut value) };
        self.finish(CALL, raw, mark)?;
        Ok(value)
    }

    /// fmi2GetStatus(fmi2DoStepStatus), for asynchronous doStep.
    pub fn do_step_status_query(&mut self) -> SlaveResult<Status> {
        const CALL: &str = "fmi2GetStatus(fmi2DoStepStatus)";
        let mut value: RawStatus = 0;
        let mark = self.begin(CALL)?;
        // SAFETY: value is a valid out pointer; kind 0 is fmi2DoStepStatus;
        // live instance, serialised by &mut self.
        let raw = unsafe { (self.binding.functions.get_status)(self.c(), 0, &mut value) };
        self.finish(CALL, raw, mark)?;
        Status::from_raw(value)
            .ok_or_else(|| self.error(CALL, format!("gave {value}, which is not an fmi2Status")))
    }

    /// fmi2GetBooleanStatus(fmi2Terminated): the FMU wants to stop.
    pub fn terminated(&mut self) -> SlaveResult<bool> {
        const CALL: &str = "fmi2GetBooleanStatus(fmi2Terminated)";
        let mut value: Boolean = FMI2_FALSE;
        let mark = self.begin(CALL)?;
        // SAFETY: value is a valid out pointer; kind 3 is fmi2Terminated;
        // live instance, serialised by &mut self.
        let raw = unsafe { (self.binding.functions.get_boolean_status)(self.c(), 3, &mut value) };
        self.finish(CALL, raw, mark)?;
        Ok(value != FMI2_FALSE)
    }

    /// fmi2GetString; the strings are copied before the next call.
    pub fn get_string(&mut self, vrs: &[u32]) -> SlaveResult<Vec<String>> {
        if vrs.is_empty() {
            return Ok(Vec::new());
        }
        let mut ptrs: Vec<Fmi2String> = vec![std::ptr::null(); vrs.len()];
        let mark = self.begin("fmi2GetString")?;
        // SAFETY: vrs and ptrs both hold vrs.len() elements; live instance,
        // serialised by &mut self.
        let raw = unsafe {
            (self.binding.functions.get_string)(
                self.c(),
                vrs.as_ptr(),
                vrs.len(),
                ptrs.as_mut_ptr(),
            )
        };
        self.finish("fmi2GetString", raw, mark)?;
        // SAFETY: the FMU returned NULL or NUL-terminated strings valid until
        // its next call, and we copy them now.
        Ok(ptrs
            .iter()
            .map(|p| unsafe { binding::c_string(*p) })
            .collect())
    }

    /// fmi2SetString.
    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> SlaveResult<()> {
        const CALL: &str = "fmi2SetString";
        self.check_len(CALL, vrs.len(), values.len())?;
        if vrs.is_empty() {
            return Ok(());
        }
        let owned = values
            .iter()
            .map(|v| CString::new(*v))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|_| self.error(CALL, "a value contains a NUL byte".into()))?;
        let ptrs: Vec<Fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        let mark = self.begin(CALL)?;
        // SAFETY: vrs and ptrs hold vrs.len() elements, strings alive for the
        // call; live instance, serialised by &mut self.
        let raw = unsafe {
            (self.binding.functions.set_string)(self.c(), vrs.as_ptr(), vrs.len(), ptrs.as_ptr())
        };
        self.finish(CALL, raw, mark).map(drop)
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
        self.capability(
            CALL,
            self.cs().provides_directional_derivative,
            "providesDirectionalDerivative",
        )?;
        self.check_len(CALL, knowns.len(), dv_known.len())?;
        self.check_len(CALL, unknowns.len(), dv_unknown.len())?;
        let mark = self.begin(CALL)?;
        // SAFETY: each pointer/length pair comes from one slice; live
        // instance, serialised by &mut self.
        let raw = unsafe {
            (self.binding.functions.get_directional_derivative)(
                self.c(),
                unknowns.as_ptr(),
                unknowns.len(),
                knowns.as_ptr(),
                knowns.len(),
                dv_known.as_ptr(),
                dv_unknown.as_mut_ptr(),
            )
        };
        self.finish(CALL, raw, mark).map(drop)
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
        self.capability(
            CALL,
            self.cs().can_interpolate_inputs,
            "canInterpolateInputs",
        )?;
        self.check_len(CALL, vrs.len(), values.len())?;
        self.check_len(CALL, vrs.len(), order.len())?;
        let mark = self.begin(CALL)?;
        // SAFETY: the three slices have vrs.len() elements; live instance,
        // serialised by &mut self.
        let raw = unsafe {
            (self.binding.functions.set_real_input_derivatives)(
                self.c(),
                vrs.as_ptr(),
                vrs.len(),
                order.as_ptr(),
                values.as_ptr(),
            )
        };
        self.finish(CALL, raw, mark).map(drop)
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
        self.capability(
            CALL,
            order.iter().all(|&o| o >= 1 && o as u32 <= max),
            &format!("maxOutputDerivativeOrder >= the requested order (it declares {max})"),
        )?;
        self.check_len(CALL, vrs.len(), values.len())?;
        self.check_len(CALL, vrs.len(), order.len())?;
        let mark = self.begin(CALL)?;
        // SAFETY: the three slices have vrs.len() elements; live instance,
        // serialised by &mut self.
        let raw = unsafe {
            (self.binding.functions.get_real_output_derivatives)(
                self.c(),
                vrs.as_ptr(),
                vrs.len(),
                order.as_ptr(),
                values.as_mut_ptr(),
            )
        };
        self.finish(CALL, raw, mark).map(drop)
    }

    // ---- FMU states ------------------------------------------------------

    fn own_state(&self, call: &str, state: &FmuState) -> SlaveResult<FmuStatePtr> {
        match &state.ptr {
            Some(p) if Arc::ptr_eq(&state.owner, &self.states) => Ok(p.0),
            Some(_) => Err(self.error(call, "the state belongs to another instance".into())),
            None => Err(self.error(call, "the state was already freed".into())),
        }
    }

    /// Free the states whose handles were dropped since the last call.
    fn free_dropped_states(&mut self) {
        let pending = std::mem::take(
            &mut *self
                .states
                .pending_free
                .lock()
                .unwrap_or_else(|e| e.into_inner()),
        );
        for p in pending {
            if self.binding.fatal.load(Ordering::Acquire) {
                return;
            }
            let mut ptr = p.0;
            // SAFETY: ptr came from this instance's fmi2GetFMUstate or
            // fmi2DeSerializeFMUstate and its handle is gone, so it is freed
            // once; live instance, serialised by &mut self.
            let raw = unsafe { (self.binding.functions.free_fmu_state)(self.c(), &mut ptr) };
            let _ = Status::from_raw(raw);
        }
    }

    /// fmi2GetFMUstate: a copy of the instance's state, freed (with
    /// fmi2FreeFMUstate) when the handle drops, at the instance's next
    /// state call or when the instance is freed.
    pub fn get_fmu_state(&mut self) -> SlaveResult<FmuState> {
        const CALL: &str = "fmi2GetFMUstate";
        self.capability(
            CALL,
            self.cs().can_get_and_set_fmu_state,
            "canGetAndSetFMUstate",
        )?;
        self.free_dropped_states();
        let mut ptr: FmuStatePtr = std::ptr::null_mut();
        let mark = self.begin(CALL)?;
        // SAFETY: a NULL *ptr asks the FMU for a new state; live instance,
        // serialised by &mut self.
        let raw = unsafe { (self.binding.functions.get_fmu_state)(self.c(), &mut ptr) };
        self.finish(CALL, raw, mark)?;
        self.wrap_state(CALL, ptr)
    }

    fn wrap_state(&self, call: &str, ptr: FmuStatePtr) -> SlaveResult<FmuState> {
        if ptr.is_null() {
            return Err(self.error(call, "returned OK but no state (NULL)".into()));
        }
        Ok(FmuState {
            ptr: Some(StatePtr(ptr)),
            owner: Arc::clone(&self.states),
        })
    }

    /// fmi2GetFMUstate into an existing state (the FMU overwrites it in
    /// place, no new allocation).
    pub fn update_fmu_state(&mut self, state: &mut FmuState) -> SlaveResult<()> {
        const CALL: &str = "fmi2GetFMUstate";
        self.capability(
            CALL,
            self.cs().can_get_and_set_fmu_state,
            "canGetAndSetFMUstate",
        )?;
        let mut ptr = self.own_state(CALL, state)?;
        let mark = self.begin(CALL)?;
        // SAFETY: ptr is a live state of this instance; the FMU may update
        // it in place or replace it; live instance, serialised by &mut self.
        let raw = unsafe { (self.binding.functions.get_fmu_state)(self.c(), &mut ptr) };
        let result = self.finish(CALL, raw, mark);
        if !ptr.is_null() {
            state.ptr = Some(StatePtr(ptr));
        }
        result.map(drop)
    }

    /// fmi2SetFMUstate: roll the instance back (or forward) to `state`.
    pub fn set_fmu_state(&mut self, state: &FmuState) -> SlaveResult<()> {
        const CALL: &str = "fmi2SetFMUstate";
        self.capability(
            CALL,
            self.cs().can_get_and_set_fmu_state,
            "canGetAndSetFMUstate",
        )?;
        let ptr = self.own_state(CALL, state)?;
        let mark = self.begin(CALL)?;
        // SAFETY: ptr is a live state of this instance; live instance,
        // serialised by &mut self.
        let raw = unsafe { (self.binding.functions.set_fmu_state)(self.c(), ptr) };
        self.finish(CALL, raw, mark).map(drop)
    }

    /// fmi2FreeFMUstate now (dropping the handle frees it later).
    pub fn free_fmu_state(&mut self, mut state: FmuState) -> SlaveResult<()> {
        const CALL: &str = "fmi2FreeFMUstate";
        let mut ptr = self.own_state(CALL, &state)?;
        state.ptr = None;
        let mark = self.begin(CALL)?;
        // SAFETY: ptr is a live state of this instance, freed exactly once
        // (the handle no longer holds it); serialised by &mut self.
        let raw = unsafe { (self.binding.functions.free_fmu_state)(self.c(), &mut ptr) };
        self.finish(CALL, raw, mark).map(drop)
    }

    /// fmi2SerializedFMUstateSize + fmi2SerializeFMUstate.
    pub fn serialize_fmu_state(&mut self, state: &FmuState) -> SlaveResult<Vec<u8>> {
        const CALL: &str = "fmi2SerializeFMUstate";
        self.capability(
            CALL,
            self.cs().can_serialize_fmu_state,
            "canSerializeFMUstate",
        )?;
        let ptr = self.own_state(CALL, state)?;
        let mut size = 0usize;
        let mark = self.begin("fmi2SerializedFMUstateSize")?;
        // SAFETY: ptr is a live state of this instance, size a valid out
        // pointer; serialised by &mut self.
        let raw =
            unsafe { (self.binding.functions.serialized_fmu_state_size)(self.c(), ptr, &mut size) };
        self.finish("fmi2SerializedFMUstateSize", raw, mark)?;
        let mut bytes = vec![0u8; size];
        let mark = self.begin(CALL)?;
        // SAFETY: bytes holds `size` bytes as the FMU asked; ptr is a live
        // state of this instance; serialised by &mut self.
        let raw = unsafe {
            (self.binding.functions.serialize_fmu_state)(
                self.c(),
                ptr,
                bytes.as_mut_ptr() as *mut c_char,
                size,
            )
        };
        self.finish(CALL, raw, mark)?;
        Ok(bytes)
    }

    /// fmi2DeSerializeFMUstate: a state from bytes of
    /// [`FmuSlave::serialize_fmu_state`] (of this FMU, maybe another
    /// instance or process).
    pub fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> SlaveResult<FmuState> {
        const CALL: &str = "fmi2DeSerializeFMUstate";
        self.capability(
            CALL,
            self.cs().can_serialize_fmu_state,
            "canSerializeFMUstate",
        )?;
        self.free_dropped_states();
        let mut ptr: FmuStatePtr = std::ptr::null_mut();
        let mark = self.begin(CALL)?;
        // SAFETY: bytes is readable for its length; a NULL *ptr asks for a
        // new state; serialised by &mut self.
        let raw = unsafe {
            (self.binding.functions.deserialize_fmu_state)(
                self.c(),
                bytes.as_ptr() as *const c_char,
                bytes.len(),
                &mut ptr,
            )
        };
        self.finish(CALL, raw, mark)?;
        self.wrap_state(CALL, ptr)
    }
}

impl Drop for FmuSlave {
    fn drop(&mut self) {
        self.free_dropped_states();
        self.states.closed.store(true, Ordering::Release);
        self.binding.live_instances.fetch_sub(1, Ordering::AcqRel);
        if self.binding.fatal.load(Ordering::Acquire) {
            // After fmi2Fatal the standard forbids every call, including
            // fmi2FreeInstance: the instance is leaked, and so are the
            // callbacks and the log sink it may still point to.
            std::mem::forget(Arc::clone(&self.sink));
            return;
        }
        // SAFETY: the instance is live and freed exactly once. This also
        // frees the FMU states still held by FmuState handles (the registry
        // is closed above, so they are not freed again).
        unsafe { (self.binding.functions.free_instance)(self.c()) };
        // SAFETY: the pointer came from Box::leak in FmuSlave::new, and the
        // instance that could use it is gone.
        drop(unsafe { Box::from_raw(self.callbacks.0.as_ptr()) });
    }
}

/// An `fmi2FMUstate` pointer; only ever passed back to the FMU.
struct StatePtr(FmuStatePtr);

// SAFETY: the pointer is never dereferenced by Rust; it is only handed to
// the owning instance's functions by FmuSlave under &mut self.
unsafe impl Send for StatePtr {}
// SAFETY: as above; a shared FmuState exposes nothing.
unsafe impl Sync for StatePtr {}

/// The states of one instance whose handles were dropped, to be freed by
/// the instance (the FMU needs the instance for fmi2FreeFMUstate).
#[derive(Default)]
struct StateRegistry {
    closed: std::sync::atomic::AtomicBool,
    pending_free: Mutex<Vec<StatePtr>>,
}

/// A saved FMU state of one [`FmuSlave`] (fmi2GetFMUstate). Dropping it
/// frees it at its instance's next state call; freeing the instance frees
/// it too.
pub struct FmuState {
    ptr: Option<StatePtr>,
    owner: Arc<StateRegistry>,
}

impl std::fmt::Debug for FmuState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FmuState")
            .field("live", &self.ptr.is_some())
            .finish()
    }
}

impl Drop for FmuState {
    fn drop(&mut self) {
        if let Some(p) = self.ptr.take()
            && !self.owner.closed.load(Ordering::Acquire)
        {
            self.owner
                .pending_free
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(p);
        }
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
        let mark = self.begin("fmi2SetupExperiment")?;
        // SAFETY: scalar arguments only; live instance, serialised by &mut
        // self.
        let raw = unsafe {
            (self.binding.functions.setup_experiment)(
                self.c(),
                if tolerance.is_some() {
                    FMI2_TRUE
                } else {
                    FMI2_FALSE
                },
                tolerance.unwrap_or(0.0),
                start,
                if stop.is_some() {
                    FMI2_TRUE
                } else {
                    FMI2_FALSE
                },
                stop.unwrap_or(0.0),
            )
        };
        self.finish("fmi2SetupExperiment", raw, mark).map(drop)
    }

    fn enter_initialization_mode(&mut self) -> SlaveResult<()> {
        let mark = self.begin("fmi2EnterInitializationMode")?;
        // SAFETY: live instance, serialised by &mut self.
        let raw = unsafe { (self.binding.functions.enter_initialization_mode)(self.c()) };
        self.finish("fmi2EnterInitializationMode", raw, mark)
            .map(drop)
    }

    fn exit_initialization_mode(&mut self) -> SlaveResult<()> {
        let mark = self.begin("fmi2ExitInitializationMode")?;
        // SAFETY: live instance, serialised by &mut self.
        let raw = unsafe { (self.binding.functions.exit_initialization_mode)(self.c()) };
        self.finish("fmi2ExitInitializationMode", raw, mark)
            .map(drop)
    }

    fn do_step(&mut self, t: f64, h: f64) -> SlaveResult<()> {
        let no_prior = self.no_set_fmu_state_prior;
        self.do_step_status(t, h, no_prior).map(drop)
    }

    fn terminate(&mut self) -> SlaveResult<()> {
        let mark = self.begin("fmi2Terminate")?;
        // SAFETY: live instance, serialised by &mut self.
        let raw = unsafe { (self.binding.functions.terminate)(self.c()) };
        self.finish("fmi2Terminate", raw, mark).map(drop)
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> SlaveResult<()> {
        let f = self.binding.functions.get_real;
        self.get_values("fmi2GetReal", f, vrs, values)
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> SlaveResult<()> {
        let f = self.binding.functions.set_real;
        self.set_values("fmi2SetReal", f, vrs, values)
    }

    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> SlaveResult<()> {
        let f = self.binding.functions.get_integer;
        self.get_values("fmi2GetInteger", f, vrs, values)
    }

    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> SlaveResult<()> {
        let f = self.binding.functions.set_integer;
        self.set_values("fmi2SetInteger", f, vrs, values)
    }

    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> SlaveResult<()> {
        // fmi2Boolean is a C int: go through a reused scratch buffer
        self.check_len("fmi2GetBoolean", vrs.len(), values.len())?;
        let mut scratch = std::mem::take(&mut self.bool_scratch);
        scratch.clear();
        scratch.resize(vrs.len(), FMI2_FALSE);
        let f = self.binding.functions.get_boolean;
        let result = self.get_values("fmi2GetBoolean", f, vrs, &mut scratch);
        if result.is_ok() {
            for (v, b) in values.iter_mut().zip(&scratch) {
                *v = *b != FMI2_FALSE;
            }
        }
        self.bool_scratch = scratch;
        result
    }

    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> SlaveResult<()> {
        self.check_len("fmi2SetBoolean", vrs.len(), values.len())?;
        let mut scratch = std::mem::take(&mut self.bool_scratch);
        scratch.clear();
        scratch.extend(
            values
                .iter()
                .map(|&b| if b { FMI2_TRUE } else { FMI2_FALSE }),
        );
        let f = self.binding.functions.set_boolean;
        let result = self.set_values("fmi2SetBoolean", f, vrs, &scratch);
        self.bool_scratch = scratch;
        result
    }
}

/// fmi2GetReal / fmi2GetInteger / fmi2GetBoolean, by element type.
type GetFn<T> = unsafe extern "C" fn(Component, *const ValueReference, usize, *mut T) -> RawStatus;
/// fmi2SetReal / fmi2SetInteger / fmi2SetBoolean, by element type.
type SetFn<T> =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *const T) -> RawStatus;

impl FmuSlave {
    /// One typed getter call: lengths checked, status and log turned into a result.
    fn get_values<T>(
        &mut self,
        call: &str,
        f: GetFn<T>,
        vrs: &[u32],
        values: &mut [T],
    ) -> SlaveResult<()> {
        self.check_len(call, vrs.len(), values.len())?;
        if vrs.is_empty() {
            return Ok(());
        }
        let mark = self.begin(call)?;
        // SAFETY: `f` is this library's getter for element type T; vrs and
        // values have the same length; live instance, serialised by &mut self.
        let raw = unsafe { f(self.c(), vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        self.finish(call, raw, mark).map(drop)
    }

    /// One typed setter call, as [`FmuSlave::get_values`].
    fn set_values<T>(
        &mut self,
        call: &str,
        f: SetFn<T>,
        vrs: &[u32],
        values: &[T],
    ) -> SlaveResult<()> {
        self.check_len(call, vrs.len(), values.len())?;
        if vrs.is_empty() {
            return Ok(());
        }
        let mark = self.begin(call)?;
        // SAFETY: `f` is this library's setter for element type T; vrs and
        // values have the same length; live instance, serialised by &mut self.
        let raw = unsafe { f(self.c(), vrs.as_ptr(), vrs.len(), values.as_ptr()) };
        self.finish(call, raw, mark).map(drop)
    }
}

/// The messages as one line: "[fmi2Error] [cat] text | ...".
fn quote(messages: &[LogMessage]) -> String {
    let skip = messages.len().saturating_sub(MAX_QUOTED);
    let mut parts: Vec<String> = messages[skip..].iter().map(|m| m.to_string()).collect();
    if skip > 0 {
        parts.insert(0, format!("({skip} earlier messages)"));
    }
    parts.join(" | ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn md() -> ModelDescription {
        ModelDescription::from_xml(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g">
  <CoSimulation modelIdentifier="m"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="3"><Real/></ScalarVariable>
    <ScalarVariable name="n" valueReference="3" causality="parameter" variability="fixed"><Integer start="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#,
        )
        .unwrap()
    }

    #[test]
    fn references_in_messages_become_names() {
        let md = md();
        assert_eq!(expand_references("#r3# < 0", &md), "x < 0");
        assert_eq!(
            expand_references("n=#i3#, ## #b3# #r9#", &md),
            "n=n, # #b3# #r9#"
        );
        assert_eq!(expand_references("100 # trailing", &md), "100 # trailing");
        assert_eq!(expand_references("no refs", &md), "no refs");
    }
}

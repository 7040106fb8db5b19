//! The FMI 2.0 C ABI, written once for every model: the only unsafe code of
//! the FMU side.
//!
//! Each exported function goes through [`guard`]: a null check on the
//! component, `catch_unwind` so no panic crosses into the host, the call into
//! the safe [`Instance`], then the status and any messages to the logger.
//! `export_fmu!` generates the `#[no_mangle]` functions as one-line forwards.
//!
//! One file on purpose: it is every line of unsafe code on the FMU side
//! (the crate denies unsafe code elsewhere), to be reviewed as a whole.

use crate::error::{CallError, CallResult};
use crate::instance::{Instance, Message, Scalar, Snapshot, State, Status};
use crate::model::{CoSimModel, Definition};
use crate::table::VarType;
use fmi2_sys::{
    Boolean, CallbackFunctions, CallbackLogger, Component as Fmi2Component, RawStatus, StatusKind,
    status_kind,
};
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

pub mod faster;

/// The C declarations this layer implements, for the export macro.
pub use fmi2_sys as sys;

/// The host's logger, with the instance name it is called with.
struct Logger {
    callback: Option<CallbackLogger>,
    env: *mut c_void,
    name: CString,
}

impl Logger {
    fn emit(&self, status: Status, category: &str, text: &str) {
        let Some(callback) = self.callback else {
            return;
        };
        let category = CString::new(category).unwrap_or_default();
        let text = CString::new(text.replace('\0', " ")).unwrap_or_default();
        // SAFETY: the host gave us this logger and environment at instantiation
        // and they stay valid until fmi2FreeInstance; every pointer passed is
        // a NUL-terminated string that lives across the call, and "%s" makes
        // the message a plain argument, never a format.
        unsafe {
            callback(
                self.env,
                self.name.as_ptr(),
                status.raw(),
                category.as_ptr(),
                c"%s".as_ptr(),
                text.as_ptr(),
            );
        }
    }
}

/// What fmi2Component points to.
pub struct Component<M: CoSimModel> {
    instance: Instance<M>,
    logger: Logger,
}

impl<M: CoSimModel> Component<M> {
    fn flush(&mut self, messages: Vec<Message>) {
        for m in messages {
            // Errors always reach the host; the rest only when their category is on.
            if m.status >= Status::Error || self.instance.category_on(m.category) {
                self.logger.emit(m.status, m.category, &m.text);
            }
        }
    }
}

fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// The one guard every call on an instance goes through.
///
/// # Safety
/// `c` must be null or a pointer returned by this layer's fmi2Instantiate
/// for model `M` and not yet freed.
pub unsafe fn guard<M: CoSimModel>(
    c: Fmi2Component,
    call: &str,
    f: impl FnOnce(&mut Instance<M>) -> CallResult,
) -> RawStatus {
    if c.is_null() {
        return Status::Error.raw();
    }
    // SAFETY: the caller guarantees `c` came from fmi2Instantiate for `M`;
    // FMI 2.0 forbids concurrent calls on one instance, so this is the only
    // reference while the call runs.
    let component = unsafe { &mut *(c as *mut Component<M>) };
    let outcome = catch_unwind(AssertUnwindSafe(|| f(&mut component.instance)));
    // the common case: done, nothing to log
    if let Ok(Ok(status)) = outcome
        && !component.instance.has_messages()
        && !component.instance.log_all()
    {
        return status.raw();
    }
    let mut messages = component.instance.take_messages();
    let status = match outcome {
        Ok(Ok(status)) => status,
        Ok(Err(error)) => {
            component.instance.fail();
            messages.push(Message {
                status: Status::Error,
                category: "logStatusError",
                text: format!("{call}: {error}"),
            });
            Status::Error
        }
        Err(payload) => {
            component.instance.fail();
            messages.push(Message {
                status: Status::Error,
                category: "logStatusError",
                text: format!("{call}: internal error: {}", panic_text(&*payload)),
            });
            Status::Error
        }
    };
    if component.instance.log_all() {
        messages.push(Message {
            status,
            category: "logAll",
            text: format!("{call} -> {status:?}"),
        });
    }
    component.flush(messages);
    status.raw()
}

/// A slice from a C array, or an error for a null array with a non-zero length.
///
/// # Safety
/// `ptr` must be null or point to `n` valid elements.
unsafe fn slice<'a, T>(ptr: *const T, n: usize, what: &'static str) -> Result<&'a [T], CallError> {
    if n == 0 {
        Ok(&[])
    } else if ptr.is_null() {
        Err(CallError::NullPointer(what))
    } else {
        // SAFETY: non-null and, by the caller's contract, `n` elements long.
        Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
    }
}

/// # Safety
/// As [`slice`], for a mutable array.
unsafe fn slice_mut<'a, T>(
    ptr: *mut T,
    n: usize,
    what: &'static str,
) -> Result<&'a mut [T], CallError> {
    if n == 0 {
        Ok(&mut [])
    } else if ptr.is_null() {
        Err(CallError::NullPointer(what))
    } else {
        // SAFETY: non-null and, by the caller's contract, `n` elements long.
        Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
    }
}

/// # Safety
/// `s` must be null or a NUL-terminated string.
unsafe fn string(s: *const c_char) -> Option<String> {
    // SAFETY: non-null strings are NUL-terminated by the caller's contract.
    (!s.is_null()).then(|| unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned())
}

pub fn types_platform() -> *const c_char {
    // fmi2_sys::TYPES_PLATFORM, as a C string
    c"default".as_ptr()
}

pub fn version() -> *const c_char {
    // fmi2_sys::VERSION, as a C string
    c"2.0".as_ptr()
}

/// # Safety
/// Pointers as the FMI 2.0 standard defines them for fmi2Instantiate.
pub unsafe fn instantiate<M: CoSimModel>(
    def: &'static Definition<M>,
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    functions: *const CallbackFunctions,
    logging_on: Boolean,
) -> Fmi2Component {
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the host passes a valid fmi2CallbackFunctions or null.
        let callbacks = unsafe { functions.as_ref() };
        // SAFETY: strings from the host are NUL-terminated or null.
        let name = unsafe { string(instance_name) };
        let logger = Logger {
            callback: callbacks.and_then(|f| f.logger),
            env: callbacks.map_or(std::ptr::null_mut(), |f| f.component_environment),
            name: CString::new(name.clone().unwrap_or_default().replace('\0', " "))
                .unwrap_or_default(),
        };
        let refuse = |text: String| {
            logger.emit(
                Status::Error,
                "logStatusError",
                &format!("fmi2Instantiate: {text}"),
            );
            std::ptr::null_mut()
        };
        if callbacks.is_none() {
            return std::ptr::null_mut();
        }
        let Some(name) = name.filter(|n| !n.is_empty()) else {
            return refuse("instanceName must be a non-empty string".into());
        };
        if fmu_type != fmi2_sys::CO_SIMULATION {
            return refuse(format!(
                "{name}: this FMU supports co-simulation (fmi2CoSimulation = 1) only, not fmuType {fmu_type}"
            ));
        }
        // SAFETY: as above.
        let given = unsafe { string(guid) }.unwrap_or_default();
        if given != def.guid {
            return refuse(format!(
                "{name}: GUID {given} does not match this FMU's {}; the modelDescription.xml and binary are from different builds",
                def.guid
            ));
        }
        let component = Component {
            instance: Instance::new(def, logging_on != 0),
            logger,
        };
        if logging_on != 0 {
            component
                .logger
                .emit(Status::Ok, "logEvents", &format!("{name}: {}", build()));
        }
        Box::into_raw(Box::new(component)) as Fmi2Component
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// Which build of the FMU runs, for the log of each instance.
fn build() -> String {
    if cfg!(target_feature = "avx2") {
        "runs the build for x86-64-v3 CPUs (AVX2, FMA)".into()
    } else {
        match faster::choice() {
            faster::Choice::Baseline(why) => format!("runs the baseline x86-64 build ({why})"),
            // not reached: the faster build made this instance
            faster::Choice::Faster(_) => "runs the baseline x86-64 build".into(),
        }
    }
}

/// # Safety
/// `c` as for [`guard`]; it is invalid afterwards.
pub unsafe fn free_instance<M: CoSimModel>(c: Fmi2Component) {
    if c.is_null() {
        return;
    }
    // SAFETY: `c` came from Box::into_raw in `instantiate` and is freed once.
    let _ = catch_unwind(AssertUnwindSafe(|| {
        drop(unsafe { Box::from_raw(c as *mut Component<M>) })
    }));
}

/// # Safety
/// Pointers as the standard defines them for fmi2SetDebugLogging.
pub unsafe fn set_debug_logging<M: CoSimModel>(
    c: Fmi2Component,
    on: Boolean,
    n: usize,
    categories: *const *const c_char,
) -> RawStatus {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, "fmi2SetDebugLogging", |inst| {
            let raw = slice(categories, n, "categories")?;
            let mut names = Vec::with_capacity(n);
            for &p in raw {
                names.push(string(p).ok_or(CallError::NullPointer("a category name"))?);
            }
            let names: Vec<&str> = names.iter().map(String::as_str).collect();
            inst.set_debug_logging(on != 0, &names)
        })
    }
}

/// # Safety
/// `c` as for [`guard`].
pub unsafe fn setup_experiment<M: CoSimModel>(
    c: Fmi2Component,
    tolerance_defined: Boolean,
    tolerance: f64,
    start: f64,
    stop_defined: Boolean,
    stop: f64,
) -> RawStatus {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, "fmi2SetupExperiment", |inst| {
            inst.setup_experiment(
                (tolerance_defined != 0).then_some(tolerance),
                start,
                (stop_defined != 0).then_some(stop),
            )
        })
    }
}

/// The calls that take only the instance.
#[derive(Clone, Copy)]
pub enum Transition {
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    CancelStep,
}

/// # Safety
/// `c` as for [`guard`].
pub unsafe fn transition<M: CoSimModel>(c: Fmi2Component, which: Transition) -> RawStatus {
    let call = match which {
        Transition::EnterInitializationMode => "fmi2EnterInitializationMode",
        Transition::ExitInitializationMode => "fmi2ExitInitializationMode",
        Transition::Terminate => "fmi2Terminate",
        Transition::Reset => "fmi2Reset",
        Transition::CancelStep => "fmi2CancelStep",
    };
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, call, |inst| match which {
            Transition::EnterInitializationMode => inst.enter_initialization_mode(),
            Transition::ExitInitializationMode => inst.exit_initialization_mode(),
            Transition::Terminate => inst.terminate(),
            Transition::Reset => inst.reset(),
            Transition::CancelStep => Err(CallError::Unsupported(
                "doStep never runs asynchronously, so there is nothing to cancel",
            )),
        })
    }
}

/// The C element types of the getters and setters.
pub trait CValue: Scalar {
    const CALL_GET: &'static str;
    const CALL_SET: &'static str;
}

impl Scalar for f64 {
    const TYPE: VarType = VarType::Real;
    fn to_f64(self) -> f64 {
        self
    }
    fn from_f64(v: f64) -> Self {
        v
    }
}

impl CValue for f64 {
    const CALL_GET: &'static str = "fmi2GetReal";
    const CALL_SET: &'static str = "fmi2SetReal";
}

/// fmi2Integer and fmi2Boolean are both C int; the marker picks the FMI type.
#[derive(Clone, Copy)]
#[repr(transparent)]
pub struct CInteger(pub c_int);
#[derive(Clone, Copy)]
#[repr(transparent)]
pub struct CBoolean(pub c_int);

impl Scalar for CInteger {
    const TYPE: VarType = VarType::Integer;
    fn to_f64(self) -> f64 {
        f64::from(self.0)
    }
    fn from_f64(v: f64) -> Self {
        CInteger(v as c_int)
    }
}

impl CValue for CInteger {
    const CALL_GET: &'static str = "fmi2GetInteger";
    const CALL_SET: &'static str = "fmi2SetInteger";
}

impl Scalar for CBoolean {
    const TYPE: VarType = VarType::Boolean;
    fn to_f64(self) -> f64 {
        if self.0 != 0 { 1.0 } else { 0.0 }
    }
    fn from_f64(v: f64) -> Self {
        CBoolean(c_int::from(v != 0.0))
    }
}

impl CValue for CBoolean {
    const CALL_GET: &'static str = "fmi2GetBoolean";
    const CALL_SET: &'static str = "fmi2SetBoolean";
}

/// Out of line, as [`set`] and [`do_step`]: the exported function of a
/// call made every step is then the choice of build and a jump.
///
/// # Safety
/// `vr` and `value` must be null or arrays of `nvr` elements.
#[inline(never)]
pub unsafe fn get<M: CoSimModel, T: CValue>(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *mut T,
) -> RawStatus {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, T::CALL_GET, |inst| {
            let vrs = slice(vr, nvr, "the value reference array")?;
            let out = slice_mut(value, nvr, "the value array")?;
            inst.get(T::CALL_GET, vrs, out)
        })
    }
}

/// # Safety
/// `vr` and `value` must be null or arrays of `nvr` elements.
#[inline(never)]
pub unsafe fn set<M: CoSimModel, T: CValue>(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *const T,
) -> RawStatus {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, T::CALL_SET, |inst| {
            let vrs = slice(vr, nvr, "the value reference array")?;
            let values = slice(value, nvr, "the value array")?;
            inst.set(T::CALL_SET, vrs, values)
        })
    }
}

/// fmi2GetString / fmi2SetString: these FMUs have no String variables.
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn strings<M: CoSimModel>(c: Fmi2Component, call: &str, nvr: usize) -> RawStatus {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, call, |_| {
            if nvr == 0 {
                Ok(Status::Ok)
            } else {
                Err(CallError::Unsupported("this FMU has no String variables"))
            }
        })
    }
}

/// Calls a standard function the FMU does not provide (its capability flag is false).
///
/// # Safety
/// `c` as for [`guard`].
pub unsafe fn unsupported<M: CoSimModel>(
    c: Fmi2Component,
    call: &str,
    why: &'static str,
) -> RawStatus {
    // SAFETY: forwarded contract.
    unsafe { guard::<M>(c, call, |_| Err(CallError::Unsupported(why))) }
}

/// # Safety
/// `c` as for [`guard`].
#[inline(never)]
pub unsafe fn do_step<M: CoSimModel>(c: Fmi2Component, t: f64, h: f64) -> RawStatus {
    // SAFETY: forwarded contract.
    unsafe { guard::<M>(c, "fmi2DoStep", |inst| inst.do_step(t, h)) }
}

/// fmi2GetStatus / GetRealStatus / ...; `kind` is fmi2StatusKind.
///
/// # Safety
/// `value` must be null or point to one element of the call's type.
pub unsafe fn get_status<M: CoSimModel, T>(
    c: Fmi2Component,
    call: &str,
    kind: StatusKind,
    value: *mut T,
    answer: impl FnOnce(&Instance<M>, StatusKind) -> Option<T>,
) -> RawStatus {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, call, |inst| {
            let out = value.as_mut().ok_or(CallError::NullPointer("value"))?;
            match answer(inst, kind) {
                Some(v) => {
                    *out = v;
                    Ok(Status::Ok)
                }
                // Asking for a status this FMU never has is a discard, not an error.
                None => Ok(Status::Discard),
            }
        })
    }
}

/// fmi2GetStatus: only fmi2DoStepStatus is known, always fmi2OK (doStep
/// never runs asynchronously).
pub fn do_step_status<M: CoSimModel>(_: &Instance<M>, kind: StatusKind) -> Option<RawStatus> {
    (kind == status_kind::DO_STEP_STATUS).then_some(Status::Ok.raw())
}

/// fmi2GetRealStatus: only fmi2LastSuccessfulTime is known.
pub fn real_status<M: CoSimModel>(inst: &Instance<M>, kind: StatusKind) -> Option<f64> {
    (kind == status_kind::LAST_SUCCESSFUL_TIME).then(|| inst.last_successful_time())
}

/// fmi2GetBooleanStatus: only fmi2Terminated is known.
pub fn boolean_status<M: CoSimModel>(inst: &Instance<M>, kind: StatusKind) -> Option<Boolean> {
    (kind == status_kind::TERMINATED).then(|| Boolean::from(inst.state() == State::Terminated))
}

/// # Safety
/// `state` must be null or point to an fmi2FMUstate that is null or was made by this layer for `M`.
pub unsafe fn get_fmu_state<M: CoSimModel>(
    c: Fmi2Component,
    state: *mut fmi2_sys::FmuState,
) -> RawStatus {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, "fmi2GetFMUstate", |inst| {
            let slot = state.as_mut().ok_or(CallError::NullPointer("FMUstate"))?;
            inst.may_get_fmu_state()?;
            let snap = inst.to_snapshot();
            if let Some(existing) = (*slot as *mut Snapshot<M>).as_mut() {
                *existing = snap; // the standard lets a master reuse a state
            } else {
                *slot = Box::into_raw(Box::new(snap)) as fmi2_sys::FmuState;
            }
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// `state` must be null or an fmi2FMUstate made by this layer for `M`.
pub unsafe fn set_fmu_state<M: CoSimModel>(
    c: Fmi2Component,
    state: fmi2_sys::FmuState,
) -> RawStatus {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, "fmi2SetFMUstate", |inst| {
            let snap = (state as *const Snapshot<M>)
                .as_ref()
                .ok_or(CallError::NullPointer("FMUstate"))?;
            inst.restore(snap)
        })
    }
}

/// # Safety
/// `state` must be null or point to an fmi2FMUstate that is null or made by this layer for `M`.
pub unsafe fn free_fmu_state<M: CoSimModel>(
    c: Fmi2Component,
    state: *mut fmi2_sys::FmuState,
) -> RawStatus {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, "fmi2FreeFMUstate", |_| {
            if let Some(slot) = state.as_mut()
                && !slot.is_null()
            {
                drop(Box::from_raw(*slot as *mut Snapshot<M>));
                *slot = std::ptr::null_mut();
            }
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// `state` as for [`set_fmu_state`]; `size` null or valid.
pub unsafe fn serialized_size<M: CoSimModel>(
    c: Fmi2Component,
    state: fmi2_sys::FmuState,
    size: *mut usize,
) -> RawStatus {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, "fmi2SerializedFMUstateSize", |_| {
            let snap = (state as *const Snapshot<M>)
                .as_ref()
                .ok_or(CallError::NullPointer("FMUstate"))?;
            let out = size.as_mut().ok_or(CallError::NullPointer("size"))?;
            *out = Instance::serialize(snap)?.len();
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// `state` as for [`set_fmu_state`]; `bytes` null or `size` bytes long.
pub unsafe fn serialize<M: CoSimModel>(
    c: Fmi2Component,
    state: fmi2_sys::FmuState,
    bytes: *mut u8,
    size: usize,
) -> RawStatus {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, "fmi2SerializeFMUstate", |_| {
            let snap = (state as *const Snapshot<M>)
                .as_ref()
                .ok_or(CallError::NullPointer("FMUstate"))?;
            let data = Instance::serialize(snap)?;
            if data.len() > size {
                return Err(CallError::BufferTooSmall {
                    size,
                    needed: data.len(),
                });
            }
            slice_mut(bytes, data.len(), "serializedState")?.copy_from_slice(&data);
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// `bytes` null or `size` bytes long; `state` as for [`get_fmu_state`].
pub unsafe fn deserialize<M: CoSimModel>(
    c: Fmi2Component,
    bytes: *const u8,
    size: usize,
    state: *mut fmi2_sys::FmuState,
) -> RawStatus {
    // SAFETY: forwarded contract.
    unsafe {
        guard::<M>(c, "fmi2DeSerializeFMUstate", |inst| {
            let data = slice(bytes, size, "serializedState")?;
            let slot = state.as_mut().ok_or(CallError::NullPointer("FMUstate"))?;
            let snap = inst.deserialize(data)?;
            if let Some(existing) = (*slot as *mut Snapshot<M>).as_mut() {
                *existing = snap;
            } else {
                *slot = Box::into_raw(Box::new(snap)) as fmi2_sys::FmuState;
            }
            Ok(Status::Ok)
        })
    }
}

/// The start of every exported function (but the version and platform
/// queries) in the baseline build: pass the call on to the faster build
/// when this process uses it ([`faster`]). Compiled out of the faster
/// build itself.
#[doc(hidden)]
#[macro_export]
macro_rules! forward_to_faster {
    // fmi2Instantiate makes the choice (once per process)
    (instantiate ( $($arg:expr),* )) => {
        #[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
        if let Some(f) = $crate::abi::faster::get() {
            // SAFETY: the same function of the faster build of this FMU,
            // with the caller's arguments and under the caller's contract.
            return unsafe { (f.instantiate)($($arg),*) };
        }
    };
    // every other call has a component, so fmi2Instantiate chose already:
    // one load and a jump, no call into the choice
    ($field:ident ( $($arg:expr),* )) => {
        #[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
        if let Some(f) = $crate::abi::faster::chosen() {
            // SAFETY: as above.
            return unsafe { (f.$field)($($arg),*) };
        }
    };
}

/// Export every FMI 2.0 co-simulation function for a model type, plus
/// `definition()` and `model_description_xml()` for the crate's own use.
/// Each function is checked at compile time against its prototype in
/// `fmi2-sys`, the declarations the master's binding uses too.
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        mod fmi2_exports {
            use super::*;
            use $crate::abi::{self, CBoolean, CInteger, Transition};
            use $crate::abi::sys::{Boolean, Byte, Component, FmuState, Fmi2String, Integer, RawStatus, StatusKind, ValueReference};
            use std::ffi::c_int;
            type M = $model;

            static DEFINITION: std::sync::OnceLock<$crate::Definition<M>> = std::sync::OnceLock::new();

            /// The model's table, value references, GUID and description.
            pub fn definition() -> &'static $crate::Definition<M> {
                DEFINITION.get_or_init($crate::Definition::new)
            }

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> Fmi2String { abi::types_platform() }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> Fmi2String { abi::version() }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetDebugLogging(c: Component, on: Boolean, n: usize, cats: *const Fmi2String) -> RawStatus { $crate::forward_to_faster!(set_debug_logging(c, on, n, cats)); unsafe { abi::set_debug_logging::<M>(c, on, n, cats) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(name: Fmi2String, ty: c_int, guid: Fmi2String, _resources: Fmi2String, functions: *const abi::sys::CallbackFunctions, _visible: Boolean, logging_on: Boolean) -> Component { $crate::forward_to_faster!(instantiate(name, ty, guid, _resources, functions, _visible, logging_on)); unsafe { abi::instantiate::<M>(definition(), name, ty, guid, functions, logging_on) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: Component) { $crate::forward_to_faster!(free_instance(c)); unsafe { abi::free_instance::<M>(c) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetupExperiment(c: Component, tol_defined: Boolean, tol: f64, start: f64, stop_defined: Boolean, stop: f64) -> RawStatus { $crate::forward_to_faster!(setup_experiment(c, tol_defined, tol, start, stop_defined, stop)); unsafe { abi::setup_experiment::<M>(c, tol_defined, tol, start, stop_defined, stop) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Component) -> RawStatus { $crate::forward_to_faster!(enter_initialization_mode(c)); unsafe { abi::transition::<M>(c, Transition::EnterInitializationMode) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Component) -> RawStatus { $crate::forward_to_faster!(exit_initialization_mode(c)); unsafe { abi::transition::<M>(c, Transition::ExitInitializationMode) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Terminate(c: Component) -> RawStatus { $crate::forward_to_faster!(terminate(c)); unsafe { abi::transition::<M>(c, Transition::Terminate) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Reset(c: Component) -> RawStatus { $crate::forward_to_faster!(reset(c)); unsafe { abi::transition::<M>(c, Transition::Reset) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetReal(c: Component, vr: *const ValueReference, n: usize, v: *mut f64) -> RawStatus { $crate::forward_to_faster!(get_real(c, vr, n, v)); unsafe { abi::get::<M, f64>(c, vr, n, v) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetInteger(c: Component, vr: *const ValueReference, n: usize, v: *mut Integer) -> RawStatus { $crate::forward_to_faster!(get_integer(c, vr, n, v)); unsafe { abi::get::<M, CInteger>(c, vr, n, v.cast()) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBoolean(c: Component, vr: *const ValueReference, n: usize, v: *mut Boolean) -> RawStatus { $crate::forward_to_faster!(get_boolean(c, vr, n, v)); unsafe { abi::get::<M, CBoolean>(c, vr, n, v.cast()) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetString(c: Component, _vr: *const ValueReference, n: usize, _v: *mut Fmi2String) -> RawStatus { $crate::forward_to_faster!(get_string(c, _vr, n, _v)); unsafe { abi::strings::<M>(c, "fmi2GetString", n) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetReal(c: Component, vr: *const ValueReference, n: usize, v: *const f64) -> RawStatus { $crate::forward_to_faster!(set_real(c, vr, n, v)); unsafe { abi::set::<M, f64>(c, vr, n, v) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetInteger(c: Component, vr: *const ValueReference, n: usize, v: *const Integer) -> RawStatus { $crate::forward_to_faster!(set_integer(c, vr, n, v)); unsafe { abi::set::<M, CInteger>(c, vr, n, v.cast()) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetBoolean(c: Component, vr: *const ValueReference, n: usize, v: *const Boolean) -> RawStatus { $crate::forward_to_faster!(set_boolean(c, vr, n, v)); unsafe { abi::set::<M, CBoolean>(c, vr, n, v.cast()) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetString(c: Component, _vr: *const ValueReference, n: usize, _v: *const Fmi2String) -> RawStatus { $crate::forward_to_faster!(set_string(c, _vr, n, _v)); unsafe { abi::strings::<M>(c, "fmi2SetString", n) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetFMUstate(c: Component, s: *mut FmuState) -> RawStatus { $crate::forward_to_faster!(get_fmu_state(c, s)); unsafe { abi::get_fmu_state::<M>(c, s) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetFMUstate(c: Component, s: FmuState) -> RawStatus { $crate::forward_to_faster!(set_fmu_state(c, s)); unsafe { abi::set_fmu_state::<M>(c, s) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeFMUstate(c: Component, s: *mut FmuState) -> RawStatus { $crate::forward_to_faster!(free_fmu_state(c, s)); unsafe { abi::free_fmu_state::<M>(c, s) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: Component, s: FmuState, size: *mut usize) -> RawStatus { $crate::forward_to_faster!(serialized_fmu_state_size(c, s, size)); unsafe { abi::serialized_size::<M>(c, s, size) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(c: Component, s: FmuState, bytes: *mut Byte, size: usize) -> RawStatus { $crate::forward_to_faster!(serialize_fmu_state(c, s, bytes, size)); unsafe { abi::serialize::<M>(c, s, bytes.cast(), size) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(c: Component, bytes: *const Byte, size: usize, s: *mut FmuState) -> RawStatus { $crate::forward_to_faster!(deserialize_fmu_state(c, bytes, size, s)); unsafe { abi::deserialize::<M>(c, bytes.cast(), size, s) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(c: Component, _u: *const ValueReference, _nu: usize, _k: *const ValueReference, _nk: usize, _dk: *const f64, _du: *mut f64) -> RawStatus { $crate::forward_to_faster!(get_directional_derivative(c, _u, _nu, _k, _nk, _dk, _du)); unsafe { abi::unsupported::<M>(c, "fmi2GetDirectionalDerivative", "directional derivatives are not provided (providesDirectionalDerivative=false)") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(c: Component, _vr: *const ValueReference, _n: usize, _o: *const Integer, _v: *const f64) -> RawStatus { $crate::forward_to_faster!(set_real_input_derivatives(c, _vr, _n, _o, _v)); unsafe { abi::unsupported::<M>(c, "fmi2SetRealInputDerivatives", "inputs are not interpolated (canInterpolateInputs=false)") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(c: Component, _vr: *const ValueReference, _n: usize, _o: *const Integer, _v: *mut f64) -> RawStatus { $crate::forward_to_faster!(get_real_output_derivatives(c, _vr, _n, _o, _v)); unsafe { abi::unsupported::<M>(c, "fmi2GetRealOutputDerivatives", "output derivatives are not provided (maxOutputDerivativeOrder=0)") } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DoStep(c: Component, t: f64, h: f64, _no_set_prior: Boolean) -> RawStatus { $crate::forward_to_faster!(do_step(c, t, h, _no_set_prior)); unsafe { abi::do_step::<M>(c, t, h) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CancelStep(c: Component) -> RawStatus { $crate::forward_to_faster!(cancel_step(c)); unsafe { abi::transition::<M>(c, Transition::CancelStep) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStatus(c: Component, kind: StatusKind, v: *mut RawStatus) -> RawStatus { $crate::forward_to_faster!(get_status(c, kind, v)); unsafe { abi::get_status::<M, RawStatus>(c, "fmi2GetStatus", kind, v, abi::do_step_status::<M>) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealStatus(c: Component, kind: StatusKind, v: *mut f64) -> RawStatus { $crate::forward_to_faster!(get_real_status(c, kind, v)); unsafe { abi::get_status::<M, f64>(c, "fmi2GetRealStatus", kind, v, abi::real_status::<M>) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(c: Component, kind: StatusKind, v: *mut Integer) -> RawStatus { $crate::forward_to_faster!(get_integer_status(c, kind, v)); unsafe { abi::get_status::<M, Integer>(c, "fmi2GetIntegerStatus", kind, v, |_, _| None) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(c: Component, kind: StatusKind, v: *mut Boolean) -> RawStatus { $crate::forward_to_faster!(get_boolean_status(c, kind, v)); unsafe { abi::get_status::<M, Boolean>(c, "fmi2GetBooleanStatus", kind, v, abi::boolean_status::<M>) } }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStringStatus(c: Component, kind: StatusKind, v: *mut Fmi2String) -> RawStatus { $crate::forward_to_faster!(get_string_status(c, kind, v)); unsafe { abi::get_status::<M, Fmi2String>(c, "fmi2GetStringStatus", kind, v, |_, _| None) } }

            // Each export has exactly the prototype fmi2-sys declares (a
            // function coerces to the pointer type only if it does).
            use $crate::abi::sys as p;
            const _: () = {
                let _: p::GetTypesPlatform = fmi2GetTypesPlatform;
                let _: p::GetVersion = fmi2GetVersion;
                let _: p::SetDebugLogging = fmi2SetDebugLogging;
                let _: p::Instantiate = fmi2Instantiate;
                let _: p::FreeInstance = fmi2FreeInstance;
                let _: p::SetupExperiment = fmi2SetupExperiment;
                let _: p::EnterInitializationMode = fmi2EnterInitializationMode;
                let _: p::ExitInitializationMode = fmi2ExitInitializationMode;
                let _: p::Terminate = fmi2Terminate;
                let _: p::Reset = fmi2Reset;
                let _: p::GetReal = fmi2GetReal;
                let _: p::GetInteger = fmi2GetInteger;
                let _: p::GetBoolean = fmi2GetBoolean;
                let _: p::GetString = fmi2GetString;
                let _: p::SetReal = fmi2SetReal;
                let _: p::SetInteger = fmi2SetInteger;
                let _: p::SetBoolean = fmi2SetBoolean;
                let _: p::SetString = fmi2SetString;
                let _: p::GetFmuState = fmi2GetFMUstate;
                let _: p::SetFmuState = fmi2SetFMUstate;
                let _: p::FreeFmuState = fmi2FreeFMUstate;
                let _: p::SerializedFmuStateSize = fmi2SerializedFMUstateSize;
                let _: p::SerializeFmuState = fmi2SerializeFMUstate;
                let _: p::DeserializeFmuState = fmi2DeSerializeFMUstate;
                let _: p::GetDirectionalDerivative = fmi2GetDirectionalDerivative;
                let _: p::SetRealInputDerivatives = fmi2SetRealInputDerivatives;
                let _: p::GetRealOutputDerivatives = fmi2GetRealOutputDerivatives;
                let _: p::DoStep = fmi2DoStep;
                let _: p::CancelStep = fmi2CancelStep;
                let _: p::GetStatus = fmi2GetStatus;
                let _: p::GetRealStatus = fmi2GetRealStatus;
                let _: p::GetIntegerStatus = fmi2GetIntegerStatus;
                let _: p::GetBooleanStatus = fmi2GetBooleanStatus;
                let _: p::GetStringStatus = fmi2GetStringStatus;
            };
        }
        pub use fmi2_exports::definition;
    };
}

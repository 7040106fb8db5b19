//! The FMI 2.0 C interface as Rust declarations: the types of
//! `fmi2TypesPlatform.h` (default platform), the callback struct and status
//! values of `fmi2FunctionTypes.h`, and the prototype of every common and
//! co-simulation function.
//!
//! Both sides of the ABI use these declarations: the FMU export layer
//! (`fmi2::export_fmu!` checks each exported function against its prototype
//! here at compile time) and the master's binding, which resolves the
//! functions of a loaded library by [`for_each_function!`]. Nothing here runs
//! unsafe code; the `unsafe extern "C" fn` types only say that calling such a
//! pointer is unsafe.

#![forbid(unsafe_code)]

use std::ffi::{c_char, c_int, c_uint, c_void};

/// `fmi2Component`: the instance pointer fmi2Instantiate returns.
pub type Component = *mut c_void;
/// `fmi2ComponentEnvironment`: the master's pointer handed back to callbacks.
pub type ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`: an opaque saved state.
pub type FmuState = *mut c_void;
/// `fmi2ValueReference`.
pub type ValueReference = c_uint;
/// `fmi2Real`.
pub type Real = f64;
/// `fmi2Integer`.
pub type Integer = c_int;
/// `fmi2Boolean`: a C `int` (4 bytes) on the default types platform.
pub type Boolean = c_int;
/// `fmi2String`: a NUL-terminated string (`const char *`).
pub type Fmi2String = *const c_char;
/// `fmi2Byte`, for serialized FMU states.
pub type Byte = c_char;
/// `fmi2Status` as the C `int` it is on the wire; see [`Status::from_raw`].
pub type RawStatus = c_int;
/// `fmi2StatusKind` as the C `int` it is on the wire.
pub type StatusKind = c_int;

/// `fmi2True`.
pub const TRUE: Boolean = 1;
/// `fmi2False`.
pub const FALSE: Boolean = 0;

/// `fmi2Type`: model exchange.
pub const MODEL_EXCHANGE: c_int = 0;
/// `fmi2Type`: co-simulation.
pub const CO_SIMULATION: c_int = 1;

/// `fmi2StatusKind` values.
pub mod status_kind {
    use super::StatusKind;
    /// `fmi2DoStepStatus`, asked with fmi2GetStatus.
    pub const DO_STEP_STATUS: StatusKind = 0;
    /// `fmi2PendingStatus`, asked with fmi2GetStringStatus.
    pub const PENDING_STATUS: StatusKind = 1;
    /// `fmi2LastSuccessfulTime`, asked with fmi2GetRealStatus.
    pub const LAST_SUCCESSFUL_TIME: StatusKind = 2;
    /// `fmi2Terminated`, asked with fmi2GetBooleanStatus.
    pub const TERMINATED: StatusKind = 3;
}

/// The name of the types platform (`fmi2TypesPlatform`) these types follow.
pub const TYPES_PLATFORM: &str = "default";
/// The FMI version (`fmi2Version`).
pub const VERSION: &str = "2.0";

/// `fmi2Status`, ordered by severity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(i32)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
    Pending = 5,
}

impl Status {
    /// The status for a C value; anything outside 0..=5 is not a status.
    pub fn from_raw(raw: RawStatus) -> Option<Status> {
        Some(match raw {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            4 => Status::Fatal,
            5 => Status::Pending,
            _ => return None,
        })
    }

    /// The C value.
    pub fn raw(self) -> RawStatus {
        self as RawStatus
    }

    /// The C enumerator's name, e.g. `fmi2Error`.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "fmi2OK",
            Status::Warning => "fmi2Warning",
            Status::Discard => "fmi2Discard",
            Status::Error => "fmi2Error",
            Status::Fatal => "fmi2Fatal",
            Status::Pending => "fmi2Pending",
        }
    }

    /// OK and Warning let the simulation go on.
    pub fn is_success(self) -> bool {
        matches!(self, Status::Ok | Status::Warning)
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `fmi2CallbackLogger`: variadic, printf-style (`message` is the format).
pub type CallbackLogger = unsafe extern "C" fn(
    env: ComponentEnvironment,
    instance_name: Fmi2String,
    status: RawStatus,
    category: Fmi2String,
    message: Fmi2String,
    ...
);
/// `fmi2CallbackAllocateMemory`: `calloc`-like, zeroed memory.
pub type CallbackAllocateMemory = unsafe extern "C" fn(nobj: usize, size: usize) -> *mut c_void;
/// `fmi2CallbackFreeMemory`.
pub type CallbackFreeMemory = unsafe extern "C" fn(obj: *mut c_void);
/// `fmi2StepFinished`, for asynchronous doStep.
pub type StepFinished = unsafe extern "C" fn(env: ComponentEnvironment, status: RawStatus);

/// `fmi2CallbackFunctions`, as the master passes it to fmi2Instantiate.
#[repr(C)]
pub struct CallbackFunctions {
    pub logger: Option<CallbackLogger>,
    pub allocate_memory: Option<CallbackAllocateMemory>,
    pub free_memory: Option<CallbackFreeMemory>,
    pub step_finished: Option<StepFinished>,
    pub component_environment: ComponentEnvironment,
}

/// Calls `$callback! { field: "fmi2Name" = Prototype; ... }` with every FMI
/// 2.0 common and co-simulation function, in the order of the standard's
/// header, each with the name of its prototype type in this crate. The
/// master builds its function table from this one list.
#[macro_export]
macro_rules! for_each_function {
    ($callback:ident) => {
        $callback! {
            get_types_platform: "fmi2GetTypesPlatform" = GetTypesPlatform;
            get_version: "fmi2GetVersion" = GetVersion;
            set_debug_logging: "fmi2SetDebugLogging" = SetDebugLogging;
            instantiate: "fmi2Instantiate" = Instantiate;
            free_instance: "fmi2FreeInstance" = FreeInstance;
            setup_experiment: "fmi2SetupExperiment" = SetupExperiment;
            enter_initialization_mode: "fmi2EnterInitializationMode" = EnterInitializationMode;
            exit_initialization_mode: "fmi2ExitInitializationMode" = ExitInitializationMode;
            terminate: "fmi2Terminate" = Terminate;
            reset: "fmi2Reset" = Reset;
            get_real: "fmi2GetReal" = GetReal;
            get_integer: "fmi2GetInteger" = GetInteger;
            get_boolean: "fmi2GetBoolean" = GetBoolean;
            get_string: "fmi2GetString" = GetString;
            set_real: "fmi2SetReal" = SetReal;
            set_integer: "fmi2SetInteger" = SetInteger;
            set_boolean: "fmi2SetBoolean" = SetBoolean;
            set_string: "fmi2SetString" = SetString;
            get_fmu_state: "fmi2GetFMUstate" = GetFmuState;
            set_fmu_state: "fmi2SetFMUstate" = SetFmuState;
            free_fmu_state: "fmi2FreeFMUstate" = FreeFmuState;
            serialized_fmu_state_size: "fmi2SerializedFMUstateSize" = SerializedFmuStateSize;
            serialize_fmu_state: "fmi2SerializeFMUstate" = SerializeFmuState;
            deserialize_fmu_state: "fmi2DeSerializeFMUstate" = DeserializeFmuState;
            get_directional_derivative: "fmi2GetDirectionalDerivative" = GetDirectionalDerivative;
            set_real_input_derivatives: "fmi2SetRealInputDerivatives" = SetRealInputDerivatives;
            get_real_output_derivatives: "fmi2GetRealOutputDerivatives" = GetRealOutputDerivatives;
            do_step: "fmi2DoStep" = DoStep;
            cancel_step: "fmi2CancelStep" = CancelStep;
            get_status: "fmi2GetStatus" = GetStatus;
            get_real_status: "fmi2GetRealStatus" = GetRealStatus;
            get_integer_status: "fmi2GetIntegerStatus" = GetIntegerStatus;
            get_boolean_status: "fmi2GetBooleanStatus" = GetBooleanStatus;
            get_string_status: "fmi2GetStringStatus" = GetStringStatus;
        }
    };
}

// The prototypes of fmi2FunctionTypes.h, one per function above.

pub type GetTypesPlatform = unsafe extern "C" fn() -> Fmi2String;
pub type GetVersion = unsafe extern "C" fn() -> Fmi2String;
pub type SetDebugLogging = unsafe extern "C" fn(
    c: Component,
    logging_on: Boolean,
    n_categories: usize,
    categories: *const Fmi2String,
) -> RawStatus;
pub type Instantiate = unsafe extern "C" fn(
    instance_name: Fmi2String,
    fmu_type: c_int,
    guid: Fmi2String,
    resource_location: Fmi2String,
    functions: *const CallbackFunctions,
    visible: Boolean,
    logging_on: Boolean,
) -> Component;
pub type FreeInstance = unsafe extern "C" fn(c: Component);
pub type SetupExperiment = unsafe extern "C" fn(
    c: Component,
    tolerance_defined: Boolean,
    tolerance: Real,
    start_time: Real,
    stop_time_defined: Boolean,
    stop_time: Real,
) -> RawStatus;
pub type EnterInitializationMode = unsafe extern "C" fn(c: Component) -> RawStatus;
pub type ExitInitializationMode = unsafe extern "C" fn(c: Component) -> RawStatus;
pub type Terminate = unsafe extern "C" fn(c: Component) -> RawStatus;
pub type Reset = unsafe extern "C" fn(c: Component) -> RawStatus;
/// fmi2GetReal / fmi2GetInteger / fmi2GetBoolean / fmi2GetString, by
/// element type.
pub type GetValues<T> = unsafe extern "C" fn(
    c: Component,
    vr: *const ValueReference,
    nvr: usize,
    value: *mut T,
) -> RawStatus;
/// fmi2SetReal / fmi2SetInteger / fmi2SetBoolean / fmi2SetString, by
/// element type.
pub type SetValues<T> = unsafe extern "C" fn(
    c: Component,
    vr: *const ValueReference,
    nvr: usize,
    value: *const T,
) -> RawStatus;
pub type GetReal = GetValues<Real>;
pub type GetInteger = GetValues<Integer>;
pub type GetBoolean = GetValues<Boolean>;
pub type GetString = GetValues<Fmi2String>;
pub type SetReal = SetValues<Real>;
pub type SetInteger = SetValues<Integer>;
pub type SetBoolean = SetValues<Boolean>;
pub type SetString = SetValues<Fmi2String>;
pub type GetFmuState = unsafe extern "C" fn(c: Component, state: *mut FmuState) -> RawStatus;
pub type SetFmuState = unsafe extern "C" fn(c: Component, state: FmuState) -> RawStatus;
pub type FreeFmuState = unsafe extern "C" fn(c: Component, state: *mut FmuState) -> RawStatus;
pub type SerializedFmuStateSize =
    unsafe extern "C" fn(c: Component, state: FmuState, size: *mut usize) -> RawStatus;
pub type SerializeFmuState = unsafe extern "C" fn(
    c: Component,
    state: FmuState,
    serialized_state: *mut Byte,
    size: usize,
) -> RawStatus;
pub type DeserializeFmuState = unsafe extern "C" fn(
    c: Component,
    serialized_state: *const Byte,
    size: usize,
    state: *mut FmuState,
) -> RawStatus;
pub type GetDirectionalDerivative = unsafe extern "C" fn(
    c: Component,
    v_unknown_ref: *const ValueReference,
    n_unknown: usize,
    v_known_ref: *const ValueReference,
    n_known: usize,
    dv_known: *const Real,
    dv_unknown: *mut Real,
) -> RawStatus;
pub type SetRealInputDerivatives = unsafe extern "C" fn(
    c: Component,
    vr: *const ValueReference,
    nvr: usize,
    order: *const Integer,
    value: *const Real,
) -> RawStatus;
pub type GetRealOutputDerivatives = unsafe extern "C" fn(
    c: Component,
    vr: *const ValueReference,
    nvr: usize,
    order: *const Integer,
    value: *mut Real,
) -> RawStatus;
pub type DoStep = unsafe extern "C" fn(
    c: Component,
    current_communication_point: Real,
    communication_step_size: Real,
    no_set_fmu_state_prior_to_current_point: Boolean,
) -> RawStatus;
pub type CancelStep = unsafe extern "C" fn(c: Component) -> RawStatus;
/// fmi2GetStatus / fmi2GetRealStatus / ..., by value type.
pub type GetStatusOf<T> =
    unsafe extern "C" fn(c: Component, kind: StatusKind, value: *mut T) -> RawStatus;
pub type GetStatus = GetStatusOf<RawStatus>;
pub type GetRealStatus = GetStatusOf<Real>;
pub type GetIntegerStatus = GetStatusOf<Integer>;
pub type GetBooleanStatus = GetStatusOf<Boolean>;
pub type GetStringStatus = GetStatusOf<Fmi2String>;

#[cfg(test)]
mod tests {
    use super::*;

    macro_rules! names {
        ($($field:ident : $name:literal = $ty:ident;)*) => { [$($name),*] };
    }

    #[test]
    fn statuses_match_the_c_enum() {
        for raw in 0..=5 {
            assert_eq!(Status::from_raw(raw).map(Status::raw), Some(raw));
        }
        assert_eq!(Status::from_raw(3), Some(Status::Error));
        assert_eq!(Status::from_raw(6), None);
        assert_eq!(Status::from_raw(-1), None);
        assert!(Status::Warning.is_success());
        assert!(!Status::Discard.is_success());
        assert!(Status::Error < Status::Fatal);
        assert_eq!(std::mem::size_of::<Boolean>(), 4);
    }

    #[test]
    fn every_function_of_the_standard_is_listed_once() {
        let names = for_each_function!(names);
        // 34 = fmi2Functions.h's common and co-simulation functions
        assert_eq!(names.len(), 34);
        let mut sorted = names.to_vec();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), names.len());
        assert!(names.iter().all(|n| n.starts_with("fmi2")));
    }
}

//! The FMI 2.0 C ABI: types from `fmi2TypesPlatform.h` / `fmi2FunctionTypes.h`
//! and the table of every common and co-simulation function, resolved from
//! an FMU's shared library.

use std::ffi::{CStr, c_char, c_int, c_uint, c_void};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize};

use super::FmuError;

/// The `binaries/` subfolder for this platform.
pub const PLATFORM: &str = "linux64";
/// The shared library file name suffix on this platform.
pub const LIB_SUFFIX: &str = ".so";

pub type Component = *mut c_void;
pub type ComponentEnvironment = *mut c_void;
pub type FmuStatePtr = *mut c_void;
pub type ValueReference = c_uint;
pub type Real = f64;
pub type Integer = c_int;
/// `fmi2Boolean` is a C `int` (4 bytes) in the default types platform.
pub type Boolean = c_int;
pub type Fmi2String = *const c_char;
pub type Byte = c_char;
/// `fmi2Status` as the C `int` it is on the wire; see [`Status::from_raw`].
pub type RawStatus = c_int;
pub type StatusKind = c_int;

pub const FMI2_TRUE: Boolean = 1;
pub const FMI2_FALSE: Boolean = 0;
/// `fmi2Type`: `fmi2ModelExchange = 0`, `fmi2CoSimulation = 1`.
pub const FMI2_COSIMULATION: c_int = 1;

/// `fmi2Status`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
    Pending,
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

/// `fmi2CallbackLogger`: variadic, printf-style.
pub type CallbackLogger =
    unsafe extern "C" fn(ComponentEnvironment, Fmi2String, RawStatus, Fmi2String, Fmi2String, ...);
pub type CallbackAllocateMemory = unsafe extern "C" fn(usize, usize) -> *mut c_void;
pub type CallbackFreeMemory = unsafe extern "C" fn(*mut c_void);
pub type StepFinished = unsafe extern "C" fn(ComponentEnvironment, RawStatus);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    pub logger: Option<CallbackLogger>,
    pub allocate_memory: Option<CallbackAllocateMemory>,
    pub free_memory: Option<CallbackFreeMemory>,
    pub step_finished: Option<StepFinished>,
    pub component_environment: ComponentEnvironment,
}

unsafe extern "C" {
    /// The C shim in `logger.c`: formats the message with vsnprintf and
    /// hands it to [`super::instance::fmu_master_log_message`].
    pub fn fmu_master_logger(
        env: ComponentEnvironment,
        instance: Fmi2String,
        status: RawStatus,
        category: Fmi2String,
        message: Fmi2String,
        ...
    );
    /// C's `calloc`, for `allocateMemory` (FMI 2.0 requires zeroed memory).
    pub fn calloc(nobj: usize, size: usize) -> *mut c_void;
    /// C's `free`, for `freeMemory`.
    pub fn free(obj: *mut c_void);
}

macro_rules! fmi2_functions {
    ($($field:ident : $name:literal = fn($($arg:ty),*) $(-> $ret:ty)?;)*) => {
        /// Every FMI 2.0 common and co-simulation function of one library.
        /// (Not all are called: the integer and string status queries have
        /// no status kind in FMI 2.0 that uses them, but the standard
        /// requires them and a missing one marks a broken binary.)
        #[allow(dead_code)]
        pub struct Functions {
            $(pub $field: unsafe extern "C" fn($($arg),*) $(-> $ret)?,)*
        }

        impl Functions {
            /// Names of all functions the table holds.
            pub const NAMES: &[&str] = &[$($name),*];

            /// Resolve every function, or name all that are missing.
            fn resolve(lib: &libloading::Library) -> Result<Functions, Vec<String>> {
                let mut missing = Vec::new();
                $(
                    // SAFETY: the symbol's type is the prototype
                    // fmi2FunctionTypes.h gives this name; a library that
                    // exports the name with another signature is not an FMI
                    // 2.0 binary. The fn pointer is copied out of the Symbol
                    // and stays valid while `Binding::_library` is loaded,
                    // which outlives every use (callers hold Arc<Binding>).
                    let $field = unsafe {
                        lib.get::<unsafe extern "C" fn($($arg),*) $(-> $ret)?>(
                            concat!($name, "\0").as_bytes(),
                        )
                    }
                    .map(|s| *s)
                    .ok();
                    if $field.is_none() {
                        missing.push($name.to_string());
                    }
                )*
                match ($($field,)*) {
                    ($(Some($field),)*) => Ok(Functions { $($field,)* }),
                    _ => Err(missing),
                }
            }
        }
    };
}

fmi2_functions! {
    get_types_platform: "fmi2GetTypesPlatform" = fn() -> Fmi2String;
    get_version: "fmi2GetVersion" = fn() -> Fmi2String;
    set_debug_logging: "fmi2SetDebugLogging" = fn(Component, Boolean, usize, *const Fmi2String) -> RawStatus;
    instantiate: "fmi2Instantiate" = fn(Fmi2String, c_int, Fmi2String, Fmi2String, *const CallbackFunctions, Boolean, Boolean) -> Component;
    free_instance: "fmi2FreeInstance" = fn(Component);
    setup_experiment: "fmi2SetupExperiment" = fn(Component, Boolean, Real, Real, Boolean, Real) -> RawStatus;
    enter_initialization_mode: "fmi2EnterInitializationMode" = fn(Component) -> RawStatus;
    exit_initialization_mode: "fmi2ExitInitializationMode" = fn(Component) -> RawStatus;
    terminate: "fmi2Terminate" = fn(Component) -> RawStatus;
    reset: "fmi2Reset" = fn(Component) -> RawStatus;
    get_real: "fmi2GetReal" = fn(Component, *const ValueReference, usize, *mut Real) -> RawStatus;
    get_integer: "fmi2GetInteger" = fn(Component, *const ValueReference, usize, *mut Integer) -> RawStatus;
    get_boolean: "fmi2GetBoolean" = fn(Component, *const ValueReference, usize, *mut Boolean) -> RawStatus;
    get_string: "fmi2GetString" = fn(Component, *const ValueReference, usize, *mut Fmi2String) -> RawStatus;
    set_real: "fmi2SetReal" = fn(Component, *const ValueReference, usize, *const Real) -> RawStatus;
    set_integer: "fmi2SetInteger" = fn(Component, *const ValueReference, usize, *const Integer) -> RawStatus;
    set_boolean: "fmi2SetBoolean" = fn(Component, *const ValueReference, usize, *const Boolean) -> RawStatus;
    set_string: "fmi2SetString" = fn(Component, *const ValueReference, usize, *const Fmi2String) -> RawStatus;
    get_fmu_state: "fmi2GetFMUstate" = fn(Component, *mut FmuStatePtr) -> RawStatus;
    set_fmu_state: "fmi2SetFMUstate" = fn(Component, FmuStatePtr) -> RawStatus;
    free_fmu_state: "fmi2FreeFMUstate" = fn(Component, *mut FmuStatePtr) -> RawStatus;
    serialized_fmu_state_size: "fmi2SerializedFMUstateSize" = fn(Component, FmuStatePtr, *mut usize) -> RawStatus;
    serialize_fmu_state: "fmi2SerializeFMUstate" = fn(Component, FmuStatePtr, *mut Byte, usize) -> RawStatus;
    deserialize_fmu_state: "fmi2DeSerializeFMUstate" = fn(Component, *const Byte, usize, *mut FmuStatePtr) -> RawStatus;
    get_directional_derivative: "fmi2GetDirectionalDerivative" = fn(Component, *const ValueReference, usize, *const ValueReference, usize, *const Real, *mut Real) -> RawStatus;
    set_real_input_derivatives: "fmi2SetRealInputDerivatives" = fn(Component, *const ValueReference, usize, *const Integer, *const Real) -> RawStatus;
    get_real_output_derivatives: "fmi2GetRealOutputDerivatives" = fn(Component, *const ValueReference, usize, *const Integer, *mut Real) -> RawStatus;
    do_step: "fmi2DoStep" = fn(Component, Real, Real, Boolean) -> RawStatus;
    cancel_step: "fmi2CancelStep" = fn(Component) -> RawStatus;
    get_status: "fmi2GetStatus" = fn(Component, StatusKind, *mut RawStatus) -> RawStatus;
    get_real_status: "fmi2GetRealStatus" = fn(Component, StatusKind, *mut Real) -> RawStatus;
    get_integer_status: "fmi2GetIntegerStatus" = fn(Component, StatusKind, *mut Integer) -> RawStatus;
    get_boolean_status: "fmi2GetBooleanStatus" = fn(Component, StatusKind, *mut Boolean) -> RawStatus;
    get_string_status: "fmi2GetStringStatus" = fn(Component, StatusKind, *mut Fmi2String) -> RawStatus;
}

/// A loaded FMU binary and its function table.
pub struct Binding {
    pub functions: Functions,
    pub binary: PathBuf,
    /// Set once any call returned fmi2Fatal: the standard then forbids
    /// every further call into any instance of this FMU.
    pub fatal: AtomicBool,
    /// Live instances, for `canBeInstantiatedOnlyOncePerProcess`.
    pub live_instances: AtomicUsize,
    // Last, so the table is never used after the library is unloaded.
    _library: libloading::Library,
}

impl Binding {
    /// Load the shared library, resolve all functions and check version
    /// and types platform.
    pub fn load(binary: &Path) -> Result<Binding, FmuError> {
        let library = open_library(binary).map_err(|e| FmuError::Load {
            binary: binary.to_path_buf(),
            message: e.to_string(),
        })?;
        let functions =
            Functions::resolve(&library).map_err(|functions| FmuError::MissingFunctions {
                binary: binary.to_path_buf(),
                functions,
            })?;
        // SAFETY: both functions take no arguments and return a pointer to a
        // static NUL-terminated string (or, in a broken FMU, NULL, which
        // c_string handles).
        let version = unsafe { c_string((functions.get_version)()) };
        if version != "2.0" {
            return Err(FmuError::Incompatible {
                binary: binary.to_path_buf(),
                function: "fmi2GetVersion",
                found: version,
                expected: "2.0",
            });
        }
        // SAFETY: as above.
        let platform = unsafe { c_string((functions.get_types_platform)()) };
        if platform != "default" {
            return Err(FmuError::Incompatible {
                binary: binary.to_path_buf(),
                function: "fmi2GetTypesPlatform",
                found: platform,
                expected: "default",
            });
        }
        Ok(Binding {
            functions,
            binary: binary.to_path_buf(),
            fatal: AtomicBool::new(false),
            live_instances: AtomicUsize::new(0),
            _library: library,
        })
    }
}

#[cfg(unix)]
fn open_library(binary: &Path) -> Result<libloading::Library, libloading::Error> {
    use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};
    // SAFETY: loading runs the library's initialisers; an FMU binary is
    // trusted code by the nature of co-simulation. RTLD_LOCAL keeps the
    // fmi2* symbols of different FMUs apart; RTLD_NOW reports unresolved
    // symbols now rather than in the middle of a run.
    unsafe { Library::open(Some(binary), RTLD_NOW | RTLD_LOCAL) }.map(Into::into)
}

#[cfg(not(unix))]
fn open_library(binary: &Path) -> Result<libloading::Library, libloading::Error> {
    // SAFETY: as above; an FMU binary is trusted code.
    unsafe { libloading::Library::new(binary) }
}

/// Copy a C string the FMU returned; NULL becomes "".
///
/// # Safety
/// `p` is NULL or points to a NUL-terminated string valid for this call.
pub unsafe fn c_string(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: non-null and NUL-terminated by the caller's contract.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statuses_match_the_c_enum() {
        assert_eq!(Status::from_raw(0), Some(Status::Ok));
        assert_eq!(Status::from_raw(3), Some(Status::Error));
        assert_eq!(Status::from_raw(5), Some(Status::Pending));
        assert_eq!(Status::from_raw(6), None);
        assert!(Status::Warning.is_success());
        assert!(!Status::Discard.is_success());
        assert_eq!(std::mem::size_of::<Boolean>(), 4);
        assert_eq!(Functions::NAMES.len(), 34);
    }
}

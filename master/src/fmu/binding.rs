//! The table of every common and co-simulation `fmi2*` function, resolved
//! from an FMU's shared library. The prototypes and C types are
//! `fmi2-sys`'s, the declarations the FMU side is checked against too.

use std::ffi::{CStr, c_char};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize};

use super::FmuError;

/// The `binaries/` subfolder for this platform.
pub const PLATFORM: &str = "linux64";
/// The shared library file name suffix on this platform.
pub const LIB_SUFFIX: &str = ".so";

macro_rules! function_table {
    ($($field:ident : $name:literal = $ty:ident;)*) => {
        /// Every FMI 2.0 common and co-simulation function of one library.
        /// (Not all are called: the integer and string status queries have
        /// no status kind in FMI 2.0 that uses them, but the standard
        /// requires them and a missing one marks a broken binary.)
        #[allow(dead_code)]
        pub struct Functions {
            $(pub $field: fmi2_sys::$ty,)*
        }

        impl Functions {
            /// Names of all functions the table holds.
            pub const NAMES: &[&str] = &[$($name),*];

            /// Resolve every function, or name all that are missing.
            fn resolve(lib: &libloading::Library) -> Result<Functions, Vec<String>> {
                let mut missing = Vec::new();
                $(
                    // SAFETY: the symbol's type is the prototype fmi2-sys
                    // declares for this name (fmi2FunctionTypes.h); a library
                    // that exports the name with another signature is not an
                    // FMI 2.0 binary. The fn pointer is copied out of the
                    // Symbol and stays valid while `Binding::_library` is
                    // loaded, which outlives every use (callers hold
                    // Arc<Binding>).
                    let $field = unsafe {
                        lib.get::<fmi2_sys::$ty>(concat!($name, "\0").as_bytes())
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

fmi2_sys::for_each_function!(function_table);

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
        let library = open_library(binary).map_err(|source| FmuError::Load {
            binary: binary.to_path_buf(),
            source,
        })?;
        let functions =
            Functions::resolve(&library).map_err(|functions| FmuError::MissingFunctions {
                binary: binary.to_path_buf(),
                functions,
            })?;
        let checks = [
            ("fmi2GetVersion", functions.get_version, fmi2_sys::VERSION),
            (
                "fmi2GetTypesPlatform",
                functions.get_types_platform,
                fmi2_sys::TYPES_PLATFORM,
            ),
        ];
        for (function, get, expected) in checks {
            // SAFETY: both functions take no arguments and return a pointer
            // to a static NUL-terminated string (or, in a broken FMU, NULL,
            // which c_string handles).
            let found = unsafe { c_string(get()) };
            if found != expected {
                return Err(FmuError::Incompatible {
                    binary: binary.to_path_buf(),
                    function,
                    found,
                    expected,
                });
            }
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
    fn the_table_holds_every_function() {
        assert_eq!(Functions::NAMES.len(), 34);
        assert!(Functions::NAMES.contains(&"fmi2DeSerializeFMUstate"));
    }
}

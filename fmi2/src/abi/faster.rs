//! The build of the same FMU for x86-64-v3 CPUs (AVX2, FMA; every x86-64
//! CPU since about 2015), shipped beside the baseline library as
//! `binaries/linux64/<id>.x86-64-v3.so`. The tire law's four wheel lanes
//! (`wide::f64x4`) are then one 256-bit register instead of two 128-bit
//! halves: about a fifth less time per step, with the same bits (Rust forms
//! no fused multiply-add and reorders no sum; `cargo xtask test` compares
//! the two builds' results byte for byte).
//!
//! The baseline library, `<id>.so`, is what FMI tools load. At its first
//! fmi2Instantiate it decides, once per process, whether to pass its calls
//! on: where the CPU has every x86-64-v3 feature, the faster build is
//! beside it and `SOWING_FMI_BASELINE` is not set, it loads that library
//! and every `fmi2*` call of the process goes there (instances included: a
//! component always belongs to the library that made it; the calls that
//! take one read the choice with one load, [`chosen`]). The faster build
//! itself is compiled without this step (`target_feature = "avx2"`).

use std::ffi::{CStr, c_void};
use std::path::PathBuf;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicPtr, Ordering};

/// The file name of the faster build, after the model identifier.
pub const SUFFIX: &str = ".x86-64-v3.so";
/// Set (to anything but `0`) to run the baseline build whatever the CPU.
pub const BASELINE_ENV: &str = "SOWING_FMI_BASELINE";

macro_rules! table {
    ($($field:ident : $name:literal = $ty:ident;)*) => {
        /// Every fmi2 function of the faster build.
        pub struct Faster {
            $(pub $field: fmi2_sys::$ty,)*
        }

        impl Faster {
            /// All of them, or none.
            fn resolve(lib: &libloading::Library) -> Option<Faster> {
                Some(Faster {
                    $(
                        // SAFETY: the symbol's type is fmi2-sys's prototype
                        // for this name, which the faster build (this crate's
                        // `export_fmu!`) is checked against at compile time;
                        // the library is never unloaded.
                        $field: unsafe {
                            *lib.get::<fmi2_sys::$ty>(concat!($name, "\0").as_bytes()).ok()?
                        },
                    )*
                })
            }
        }
    };
}

fmi2_sys::for_each_function!(table);

/// Which build runs this process's calls, and why.
pub enum Choice {
    Faster(Box<Faster>),
    Baseline(&'static str),
}

/// The faster build's table once it is chosen; null before and for the
/// baseline.
static CHOSEN: AtomicPtr<Faster> = AtomicPtr::new(std::ptr::null_mut());

/// The decision of this process, made at its first fmi2Instantiate.
pub fn choice() -> &'static Choice {
    static CHOICE: OnceLock<Choice> = OnceLock::new();
    CHOICE.get_or_init(|| {
        // no panic may leave an exported function: one here keeps the baseline
        let choice = std::panic::catch_unwind(choose)
            .unwrap_or(Choice::Baseline("choosing the build failed"));
        if let Choice::Faster(f) = &choice {
            // the box moves into CHOICE, its contents stay where they are
            CHOSEN.store(
                std::ptr::from_ref::<Faster>(f).cast_mut(),
                Ordering::Release,
            );
        }
        choice
    })
}

/// The faster build's functions, if this library passes its calls on
/// (choosing first if no one has yet).
pub fn get() -> Option<&'static Faster> {
    match choice() {
        Choice::Faster(f) => Some(f),
        Choice::Baseline(_) => None,
    }
}

/// As [`get`], for the calls that take a component: fmi2Instantiate,
/// which made it, chose already (and the host's hand-over of the component
/// to another thread orders that before this load).
#[inline]
pub fn chosen() -> Option<&'static Faster> {
    let f = CHOSEN.load(Ordering::Acquire);
    // SAFETY: null, or the table boxed in CHOICE, which lives as long as
    // the process and is never written again.
    unsafe { f.as_ref() }
}

fn choose() -> Choice {
    if std::env::var_os(BASELINE_ENV).is_some_and(|v| !v.is_empty() && v != "0") {
        return Choice::Baseline("SOWING_FMI_BASELINE is set");
    }
    if !cpu_is_x86_64_v3() {
        return Choice::Baseline("this CPU lacks AVX2, FMA or another x86-64-v3 feature");
    }
    let Some(path) = faster_path() else {
        return Choice::Baseline("no faster build beside this library");
    };
    // SAFETY: the faster build of this very FMU, from the same archive:
    // trusted as this library is. RTLD_LOCAL keeps its fmi2* symbols out of
    // the process's namespace; RTLD_NOW resolves everything now.
    let lib = unsafe {
        use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};
        Library::open(Some(&path), RTLD_NOW | RTLD_LOCAL)
    };
    let Ok(lib) = lib.map(libloading::Library::from) else {
        return Choice::Baseline("the faster build beside this library does not load");
    };
    match Faster::resolve(&lib) {
        Some(f) => {
            // loaded for the rest of the process: the table points into it
            std::mem::forget(lib);
            Choice::Faster(Box::new(f))
        }
        None => Choice::Baseline("the faster build beside this library lacks fmi2 functions"),
    }
}

#[cfg(target_arch = "x86_64")]
fn cpu_is_x86_64_v3() -> bool {
    use std::arch::is_x86_feature_detected as has;
    has!("avx")
        && has!("avx2")
        && has!("fma")
        && has!("bmi1")
        && has!("bmi2")
        && has!("lzcnt")
        && has!("movbe")
        && has!("f16c")
}

#[cfg(not(target_arch = "x86_64"))]
fn cpu_is_x86_64_v3() -> bool {
    false
}

/// `<dir>/<id>.x86-64-v3.so` beside this library `<dir>/<id>.so`, if it
/// is there.
fn faster_path() -> Option<PathBuf> {
    // SAFETY: Dl_info is plain C data (pointers and integers): all zeros
    // is a valid value, which dladdr overwrites.
    let mut info: libc::Dl_info = unsafe { std::mem::zeroed() };
    // SAFETY: dladdr fills `info` for an address inside a loaded object;
    // `choose` is in this library.
    let found = unsafe { libc::dladdr(choose as *const () as *const c_void, &mut info) };
    if found == 0 || info.dli_fname.is_null() {
        return None;
    }
    // SAFETY: dli_fname is a NUL-terminated path owned by the loader.
    let own = PathBuf::from(unsafe { CStr::from_ptr(info.dli_fname) }.to_str().ok()?);
    let id = own.file_name()?.to_str()?.strip_suffix(".so")?;
    let path = own.with_file_name(format!("{id}{SUFFIX}"));
    path.is_file().then_some(path)
}

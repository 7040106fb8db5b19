//! ABI abuse tests of the FMI 2.0 export layer.
//!
//! A tiny model (a 1-DOF mass on a spring) is exported with `export_fmu!`
//! into this test binary, and the exported `extern "C"` functions are called
//! directly, the way a (careless) host would call them from C: null pointers,
//! calls out of order, bad values, FMU states, panics, threads.
//!
//! One file on purpose: `export_fmu!` defines the `fmi2*` symbols once per
//! binary, so every case that calls them lives in this test binary.
//!
//! # The logger callback
//!
//! `fmi2CallbackLogger` is variadic in C, and stable Rust cannot define a
//! variadic function. The layer always calls it as
//! `logger(env, name, status, category, "%s", message)`, so [`record`] takes
//! the message as a fixed sixth argument and is transmuted to
//! [`fmi2_sys::CallbackLogger`]. On x86_64 (System V and Windows) and AArch64
//! Linux the first variadic arguments travel exactly like fixed ones, so this
//! works for these calls; Apple's AArch64 ABI puts variadic arguments on the
//! stack, so the file is compiled out there. It is test-only code.
//!
//! `unsafe` appears only in the small wrapper layer ([`Fmu`] and friends), so
//! every test reads as safe code.

// These tests call the exported C functions as a host does.
#![allow(unsafe_code)]
#![cfg(not(all(target_arch = "aarch64", target_vendor = "apple")))]

use fmi2::abi::sys::{
    CallbackFunctions, CallbackLogger as LoggerFn, Component as Fmi2Component,
    FmuState as Fmi2FmuState,
};
use fmi2::{
    CoSimModel, Experiment, Log, ModelError, ModelInfo, Values, Variable, VariableTable, Vr,
};
use fmi2_schema::Variability;
use serde::{Deserialize, Serialize};
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::sync::Mutex;

// ---------------------------------------------------------------------------
// The test model
// ---------------------------------------------------------------------------

pub struct OscVars {
    mass: Vr,
    stiffness: Vr,
    x0: Vr,
    gain: Vr,
    force: Vr,
    explode: Vr,
    x: Vr,
    v: Vr,
    energy: Vr,
    momentum: Vr,
}

/// Groups of the outputs written when read (`Variable::in_group`).
const ENERGY_GROUP: u8 = 1;
const MOMENTUM_GROUP: u8 = 2;

thread_local! {
    /// Calls of `write_outputs` on this thread (each test drives its
    /// instances from its own thread).
    static GROUP_WRITES: std::cell::Cell<u32> = const { std::cell::Cell::new(0) };
}

/// m x'' = gain F - k x, integrated with symplectic Euler substeps of 1 ms.
/// The Boolean input `explode` makes `do_step` panic (to test that no panic
/// crosses the ABI).
#[derive(Clone, Serialize, Deserialize)]
pub struct Oscillator {
    mass: f64,
    stiffness: f64,
    x: f64,
    v: f64,
}

impl CoSimModel for Oscillator {
    type Vars = OscVars;

    fn info() -> ModelInfo {
        ModelInfo {
            identifier: "oscillator",
            name: "Test oscillator",
            description: "1-DOF mass on a spring, for the ABI tests",
            default_start: 0.0,
            default_stop: 10.0,
            default_step: 0.01,
        }
    }

    fn declare(t: &mut VariableTable) -> OscVars {
        let mut gain = Variable::param("gain", 1.0, "", "force gain (tunable)");
        gain.variability = Variability::Tunable;
        OscVars {
            mass: t.add(Variable::param("mass", 2.0, "kg", "mass").min(1.0)),
            stiffness: t.add(Variable::param("stiffness", 50.0, "N/m", "spring").min(0.0)),
            x0: t.add(Variable::param("x0", 0.1, "m", "initial position")),
            gain: t.add(gain),
            force: t.add(Variable::input("force", 0.0, "N", "applied force")),
            explode: t.add(Variable::bool_input("explode", false, "panic in do_step")),
            x: t.add(Variable::output("x", "m", "position")),
            v: t.add(Variable::output("v", "m/s", "velocity")),
            energy: t.add(
                Variable::output("energy", "N.m", "kinetic and spring energy")
                    .in_group(ENERGY_GROUP),
            ),
            momentum: t
                .add(Variable::output("momentum", "", "momentum, N.s").in_group(MOMENTUM_GROUP)),
        }
    }

    fn initialize(v: &OscVars, values: &Values, _: &Experiment) -> Result<Self, ModelError> {
        Ok(Oscillator {
            mass: values[v.mass],
            stiffness: values[v.stiffness],
            x: values[v.x0],
            v: 0.0,
        })
    }

    fn outputs(&self, v: &OscVars, values: &mut Values) {
        values[v.x] = self.x;
        values[v.v] = self.v;
        self.write_outputs(v, values, u32::MAX);
    }

    // only the groups asked for, so the tests see which were
    fn write_outputs(&self, v: &OscVars, values: &mut Values, groups: u32) {
        GROUP_WRITES.set(GROUP_WRITES.get() + 1);
        if groups & fmi2::group_bit(ENERGY_GROUP) != 0 {
            values[v.energy] =
                0.5 * self.mass * self.v * self.v + 0.5 * self.stiffness * self.x * self.x;
        }
        if groups & fmi2::group_bit(MOMENTUM_GROUP) != 0 {
            values[v.momentum] = self.mass * self.v;
        }
    }

    fn do_step(
        &mut self,
        v: &OscVars,
        values: &mut Values,
        _time: f64,
        step: f64,
        log: &mut Log,
    ) -> Result<(), ModelError> {
        if values.bool(v.explode) {
            panic!("the oscillator was told to explode");
        }
        let f = values[v.gain] * values[v.force];
        if f.abs() > 100.0 {
            log.warning(format!("force {f} N is large for this oscillator"));
            log.event("large force applied");
        }
        let n = (step / 1e-3).ceil().max(1.0) as usize;
        let dt = step / n as f64;
        for _ in 0..n {
            self.v += (f - self.stiffness * self.x) / self.mass * dt;
            self.x += self.v * dt;
        }
        // group 0; the others are written when read
        values[v.x] = self.x;
        values[v.v] = self.v;
        Ok(())
    }
}

fmi2::export_fmu!(Oscillator);

use fmi2_exports as fmi;

// ---------------------------------------------------------------------------
// A thin wrapper: the only unsafe code of the tests
// ---------------------------------------------------------------------------

const OK: c_int = 0;
const WARNING: c_int = 1;
const DISCARD: c_int = 2;
const ERROR: c_int = 3;

/// One logger call: status, instance name, category, message.
#[derive(Debug, Clone)]
struct Record {
    status: c_int,
    instance: String,
    category: String,
    message: String,
}

#[derive(Default)]
struct Sink(Mutex<Vec<Record>>);

/// The logger, with the message as a fixed sixth argument (see the module docs).
unsafe extern "C" fn record(
    env: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    format: *const c_char,
    message: *const c_char,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            "<null>".to_string()
        } else {
            // SAFETY: the layer passes NUL-terminated strings that live across the call.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    assert_eq!(
        text(format),
        "%s",
        "the layer must never pass a message as format"
    );
    // SAFETY: env is the &Sink the test passed as componentEnvironment.
    let sink = unsafe { &*(env as *const Sink) };
    sink.0.lock().unwrap().push(Record {
        status,
        instance: text(instance),
        category: text(category),
        message: text(message),
    });
}

type FixedLogger = unsafe extern "C" fn(
    *mut c_void,
    *const c_char,
    c_int,
    *const c_char,
    *const c_char,
    *const c_char,
);

fn logger() -> LoggerFn {
    // SAFETY: see the module docs: the layer always calls with exactly
    // six arguments, the sixth a `const char*`, which the SysV ABI passes
    // identically to a variadic or a fixed callee.
    unsafe { std::mem::transmute::<FixedLogger, LoggerFn>(record) }
}

fn vr(name: &str) -> u32 {
    fmi::definition()
        .table
        .find(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .0
}

fn guid() -> CString {
    CString::new(fmi::definition().guid.clone()).unwrap()
}

/// The raw outcome of fmi2Instantiate, with the logger's records.
struct Attempt {
    component: Fmi2Component,
    sink: Box<Sink>,
    callbacks: Box<CallbackFunctions>,
}

fn try_instantiate(
    name: Option<&str>,
    fmu_type: c_int,
    guid: Option<&CStr>,
    with_callbacks: bool,
) -> Attempt {
    let sink = Box::<Sink>::default();
    let callbacks = Box::new(CallbackFunctions {
        logger: Some(logger()),
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: &*sink as *const Sink as *mut c_void,
    });
    let name = name.map(|n| CString::new(n).unwrap());
    let ptr = |s: Option<&CStr>| s.map_or(std::ptr::null(), CStr::as_ptr);
    let functions: *const CallbackFunctions = if with_callbacks {
        &*callbacks
    } else {
        std::ptr::null()
    };
    // SAFETY: every pointer is null or valid for the call.
    let component = unsafe {
        fmi::fmi2Instantiate(
            ptr(name.as_deref()),
            fmu_type,
            ptr(guid),
            c"file:///nonexistent".as_ptr(),
            functions,
            0,
            0,
        )
    };
    Attempt {
        component,
        sink,
        callbacks,
    }
}

/// A live instance; freed on drop.
struct Fmu {
    c: Fmi2Component,
    sink: Box<Sink>,
    _callbacks: Box<CallbackFunctions>,
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: c came from fmi2Instantiate and is freed once.
        unsafe { fmi::fmi2FreeInstance(self.c) }
    }
}

impl Fmu {
    fn new(name: &str) -> Fmu {
        let a = try_instantiate(Some(name), 1, Some(&guid()), true);
        assert!(!a.component.is_null(), "instantiate failed");
        Fmu {
            c: a.component,
            sink: a.sink,
            _callbacks: a.callbacks,
        }
    }

    /// Instantiated, set up for [0, stop], initialized: ready to step.
    fn ready(name: &str, stop: Option<f64>) -> Fmu {
        let f = Fmu::new(name);
        assert_eq!(f.setup(0.0, stop), OK);
        assert_eq!(f.enter_init(), OK);
        assert_eq!(f.exit_init(), OK);
        f
    }

    fn records(&self) -> Vec<Record> {
        self.sink.0.lock().unwrap().clone()
    }

    /// The text of the last error message, or "" if none.
    fn last_error(&self) -> String {
        self.records()
            .iter()
            .rev()
            .find(|r| r.status == ERROR)
            .map(|r| r.message.clone())
            .unwrap_or_default()
    }

    fn setup(&self, start: f64, stop: Option<f64>) -> c_int {
        // SAFETY: c is live.
        unsafe {
            fmi::fmi2SetupExperiment(
                self.c,
                0,
                0.0,
                start,
                c_int::from(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        }
    }

    fn enter_init(&self) -> c_int {
        // SAFETY: c is live.
        unsafe { fmi::fmi2EnterInitializationMode(self.c) }
    }

    fn exit_init(&self) -> c_int {
        // SAFETY: c is live.
        unsafe { fmi::fmi2ExitInitializationMode(self.c) }
    }

    fn terminate(&self) -> c_int {
        // SAFETY: c is live.
        unsafe { fmi::fmi2Terminate(self.c) }
    }

    fn reset(&self) -> c_int {
        // SAFETY: c is live.
        unsafe { fmi::fmi2Reset(self.c) }
    }

    fn step(&self, t: f64, h: f64) -> c_int {
        // SAFETY: c is live.
        unsafe { fmi::fmi2DoStep(self.c, t, h, 1) }
    }

    fn get_reals(&self, vrs: &[u32]) -> (c_int, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        // SAFETY: both arrays hold vrs.len() elements.
        let s = unsafe { fmi::fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }

    fn get_real(&self, vr: u32) -> (c_int, f64) {
        let (s, v) = self.get_reals(&[vr]);
        (s, v[0])
    }

    fn set_reals(&self, vrs: &[u32], values: &[f64]) -> c_int {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays hold vrs.len() elements.
        unsafe { fmi::fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    fn set_real(&self, vr: u32, value: f64) -> c_int {
        self.set_reals(&[vr], &[value])
    }

    fn get_bool(&self, vr: u32) -> (c_int, bool) {
        let mut out: c_int = 7;
        // SAFETY: one element each.
        let s = unsafe { fmi::fmi2GetBoolean(self.c, &vr, 1, &mut out) };
        (s, out != 0)
    }

    fn set_bool(&self, vr: u32, value: bool) -> c_int {
        let v = c_int::from(value);
        // SAFETY: one element each.
        unsafe { fmi::fmi2SetBoolean(self.c, &vr, 1, &v) }
    }

    fn get_state(&self, state: &mut Fmi2FmuState) -> c_int {
        // SAFETY: state is null or made by this instance's model.
        unsafe { fmi::fmi2GetFMUstate(self.c, state) }
    }

    fn set_state(&self, state: Fmi2FmuState) -> c_int {
        // SAFETY: as above.
        unsafe { fmi::fmi2SetFMUstate(self.c, state) }
    }

    fn free_state(&self, state: &mut Fmi2FmuState) -> c_int {
        // SAFETY: as above.
        unsafe { fmi::fmi2FreeFMUstate(self.c, state) }
    }

    fn serialize(&self, state: Fmi2FmuState) -> (c_int, Vec<u8>) {
        let mut size = 0usize;
        // SAFETY: state made by this model; size is a valid out pointer.
        let s = unsafe { fmi::fmi2SerializedFMUstateSize(self.c, state, &mut size) };
        if s != OK {
            return (s, Vec::new());
        }
        let mut bytes = vec![0u8; size];
        // SAFETY: the buffer holds `size` bytes.
        let s =
            unsafe { fmi::fmi2SerializeFMUstate(self.c, state, bytes.as_mut_ptr().cast(), size) };
        (s, bytes)
    }

    fn deserialize(&self, bytes: &[u8], state: &mut Fmi2FmuState) -> c_int {
        // SAFETY: the buffer holds bytes.len() bytes; state is null or ours.
        unsafe { fmi::fmi2DeSerializeFMUstate(self.c, bytes.as_ptr().cast(), bytes.len(), state) }
    }

    /// Steps of `h` from `t` while the status is OK; the final x.
    fn run(&self, t: f64, h: f64, n: usize) -> f64 {
        for k in 0..n {
            assert_eq!(self.step(t + k as f64 * h, h), OK, "step {k}");
        }
        self.get_real(vr("x")).1
    }
}

fn assert_error_naming(f: &Fmu, status: c_int, needle: &str) {
    assert_eq!(status, ERROR, "expected fmi2Error; log: {:?}", f.records());
    let msg = f.last_error();
    assert!(
        msg.contains(needle),
        "the message {msg:?} should name {needle:?}"
    );
}

// ---------------------------------------------------------------------------
// The tests
// ---------------------------------------------------------------------------

#[test]
fn version_and_platform() {
    let s = |p: *const c_char| {
        // SAFETY: static strings of the layer.
        unsafe { CStr::from_ptr(p) }.to_str().unwrap().to_string()
    };
    assert_eq!(s(fmi::fmi2GetVersion()), "2.0");
    assert_eq!(s(fmi::fmi2GetTypesPlatform()), "default");
}

#[test]
fn null_component_is_an_error_on_every_function() {
    let n: Fmi2Component = std::ptr::null_mut();
    let vr = [0u32];
    let mut r = [0.0f64];
    let mut i: [c_int; 1] = [0];
    let mut b: [c_int; 1] = [0];
    let mut s: [*const c_char; 1] = [std::ptr::null()];
    let mut st: Fmi2FmuState = std::ptr::null_mut();
    let mut size = 0usize;
    let mut bytes = [0u8; 4];
    let mut status: c_int = 0;
    let mut ok_int: c_int = 0;
    let order = [0 as c_int];
    // SAFETY: every call gets a null component; the other pointers are valid.
    let statuses = unsafe {
        fmi::fmi2FreeInstance(n); // must simply return
        [
            (
                "fmi2SetDebugLogging",
                fmi::fmi2SetDebugLogging(n, 1, 0, std::ptr::null()),
            ),
            (
                "fmi2SetupExperiment",
                fmi::fmi2SetupExperiment(n, 0, 0.0, 0.0, 0, 0.0),
            ),
            (
                "fmi2EnterInitializationMode",
                fmi::fmi2EnterInitializationMode(n),
            ),
            (
                "fmi2ExitInitializationMode",
                fmi::fmi2ExitInitializationMode(n),
            ),
            ("fmi2Terminate", fmi::fmi2Terminate(n)),
            ("fmi2Reset", fmi::fmi2Reset(n)),
            (
                "fmi2GetReal",
                fmi::fmi2GetReal(n, vr.as_ptr(), 1, r.as_mut_ptr()),
            ),
            (
                "fmi2GetInteger",
                fmi::fmi2GetInteger(n, vr.as_ptr(), 1, i.as_mut_ptr()),
            ),
            (
                "fmi2GetBoolean",
                fmi::fmi2GetBoolean(n, vr.as_ptr(), 1, b.as_mut_ptr()),
            ),
            (
                "fmi2GetString",
                fmi::fmi2GetString(n, vr.as_ptr(), 1, s.as_mut_ptr()),
            ),
            (
                "fmi2SetReal",
                fmi::fmi2SetReal(n, vr.as_ptr(), 1, r.as_ptr()),
            ),
            (
                "fmi2SetInteger",
                fmi::fmi2SetInteger(n, vr.as_ptr(), 1, i.as_ptr()),
            ),
            (
                "fmi2SetBoolean",
                fmi::fmi2SetBoolean(n, vr.as_ptr(), 1, b.as_ptr()),
            ),
            (
                "fmi2SetString",
                fmi::fmi2SetString(n, vr.as_ptr(), 1, s.as_ptr()),
            ),
            ("fmi2GetFMUstate", fmi::fmi2GetFMUstate(n, &mut st)),
            ("fmi2SetFMUstate", fmi::fmi2SetFMUstate(n, st)),
            ("fmi2FreeFMUstate", fmi::fmi2FreeFMUstate(n, &mut st)),
            (
                "fmi2SerializedFMUstateSize",
                fmi::fmi2SerializedFMUstateSize(n, st, &mut size),
            ),
            (
                "fmi2SerializeFMUstate",
                fmi::fmi2SerializeFMUstate(n, st, bytes.as_mut_ptr().cast(), 4),
            ),
            (
                "fmi2DeSerializeFMUstate",
                fmi::fmi2DeSerializeFMUstate(n, bytes.as_ptr().cast(), 4, &mut st),
            ),
            (
                "fmi2GetDirectionalDerivative",
                fmi::fmi2GetDirectionalDerivative(
                    n,
                    vr.as_ptr(),
                    1,
                    vr.as_ptr(),
                    1,
                    r.as_ptr(),
                    r.as_mut_ptr(),
                ),
            ),
            (
                "fmi2SetRealInputDerivatives",
                fmi::fmi2SetRealInputDerivatives(n, vr.as_ptr(), 1, order.as_ptr(), r.as_ptr()),
            ),
            (
                "fmi2GetRealOutputDerivatives",
                fmi::fmi2GetRealOutputDerivatives(
                    n,
                    vr.as_ptr(),
                    1,
                    order.as_ptr(),
                    r.as_mut_ptr(),
                ),
            ),
            ("fmi2DoStep", fmi::fmi2DoStep(n, 0.0, 0.1, 1)),
            ("fmi2CancelStep", fmi::fmi2CancelStep(n)),
            ("fmi2GetStatus", fmi::fmi2GetStatus(n, 0, &mut status)),
            (
                "fmi2GetRealStatus",
                fmi::fmi2GetRealStatus(n, 2, r.as_mut_ptr()),
            ),
            (
                "fmi2GetIntegerStatus",
                fmi::fmi2GetIntegerStatus(n, 0, &mut ok_int),
            ),
            (
                "fmi2GetBooleanStatus",
                fmi::fmi2GetBooleanStatus(n, 3, &mut ok_int),
            ),
            (
                "fmi2GetStringStatus",
                fmi::fmi2GetStringStatus(n, 0, s.as_mut_ptr()),
            ),
        ]
    };
    for (call, status) in statuses {
        assert_eq!(status, ERROR, "{call}(NULL, ...) must return fmi2Error");
    }
    assert!(
        st.is_null(),
        "nothing may be written through a null instance"
    );
}

#[test]
fn null_arrays_with_a_nonzero_length() {
    let vrs = [vr("x")];
    let mut out = [0.0];
    for call in ["get vr", "get values", "set vr", "set values"] {
        let f = Fmu::ready("nulls", None);
        // SAFETY: the null array is the point; the other array is valid.
        let s = unsafe {
            match call {
                "get vr" => fmi::fmi2GetReal(f.c, std::ptr::null(), 1, out.as_mut_ptr()),
                "get values" => fmi::fmi2GetReal(f.c, vrs.as_ptr(), 1, std::ptr::null_mut()),
                "set vr" => fmi::fmi2SetReal(f.c, std::ptr::null(), 1, out.as_ptr()),
                _ => fmi::fmi2SetReal(f.c, [vr("force")].as_ptr(), 1, std::ptr::null()),
            }
        };
        assert_error_naming(&f, s, "null pointer");
    }
    // nvr = 0 with null arrays is a legal no-op
    let f = Fmu::ready("empty", None);
    // SAFETY: zero-length arrays are never read.
    let s = unsafe { fmi::fmi2GetReal(f.c, std::ptr::null(), 0, std::ptr::null_mut()) };
    assert_eq!(s, OK);
    // SAFETY: as above.
    let s = unsafe { fmi::fmi2SetReal(f.c, std::ptr::null(), 0, std::ptr::null()) };
    assert_eq!(s, OK);
}

#[test]
fn unknown_value_reference() {
    let f = Fmu::ready("unknown", None);
    let (s, _) = f.get_reals(&[vr("x"), 9999]);
    assert_error_naming(&f, s, "unknown value reference 9999");
    let f = Fmu::ready("unknown-set", None);
    assert_error_naming(&f, f.set_real(u32::MAX, 1.0), "unknown value reference");
}

#[test]
fn wrong_type() {
    // GetReal on a Boolean, GetBoolean on a Real, GetInteger on anything
    let f = Fmu::ready("types", None);
    assert_error_naming(&f, f.get_real(vr("explode")).0, "explode");
    assert!(f.last_error().contains("Boolean"), "{}", f.last_error());
    let f = Fmu::ready("types2", None);
    assert_error_naming(&f, f.get_bool(vr("x")).0, "x (value reference");
    let f = Fmu::ready("types3", None);
    let mut i: c_int = 0;
    let r = vr("mass");
    // SAFETY: one element each.
    let s = unsafe { fmi::fmi2GetInteger(f.c, &r, 1, &mut i) };
    assert_error_naming(&f, s, "mass");
    // the right type works
    let f = Fmu::ready("types4", None);
    assert_eq!(f.get_bool(vr("explode")), (OK, false));
    assert_eq!(f.set_bool(vr("explode"), false), OK);
}

#[test]
fn fixed_parameter_after_initialization() {
    // allowed before and during initialization ...
    let f = Fmu::new("fixed");
    assert_eq!(f.set_real(vr("mass"), 3.0), OK);
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.set_real(vr("mass"), 4.0), OK);
    assert_eq!(f.exit_init(), OK);
    assert_eq!(f.get_real(vr("mass")), (OK, 4.0));
    // ... refused after, naming the variable, and the value is unchanged
    assert_error_naming(&f, f.set_real(vr("mass"), 5.0), "mass");
    assert_eq!(f.get_real(vr("mass")), (OK, 4.0));
    // a tunable parameter and an input may change while stepping
    let f = Fmu::ready("tunable", None);
    assert_eq!(f.set_real(vr("gain"), 2.0), OK);
    assert_eq!(f.set_real(vr("force"), 1.0), OK);
    assert_eq!(f.step(0.0, 0.1), OK);
}

#[test]
fn set_of_an_output() {
    for phase in ["instantiated", "init", "stepping"] {
        let f = Fmu::new("output");
        if phase != "instantiated" {
            assert_eq!(f.enter_init(), OK);
        }
        if phase == "stepping" {
            assert_eq!(f.exit_init(), OK);
        }
        assert_error_naming(&f, f.set_real(vr("x"), 1.0), "x (output");
    }
}

#[test]
fn do_step_before_initialization() {
    let f = Fmu::new("early");
    assert_error_naming(
        &f,
        f.step(0.0, 0.1),
        "fmi2DoStep is not allowed in state Instantiated",
    );
    let f = Fmu::new("early2");
    assert_eq!(f.enter_init(), OK);
    assert_error_naming(&f, f.step(0.0, 0.1), "InitializationMode");
    // getters before initialization mode are refused too
    let f = Fmu::new("early3");
    assert_eq!(f.get_real(vr("x")).0, ERROR);
}

#[test]
fn step_size_must_be_positive() {
    for h in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        let f = Fmu::ready("h", None);
        assert_error_naming(&f, f.step(0.0, h), "communicationStepSize");
    }
}

#[test]
fn communication_point_must_match() {
    let f = Fmu::ready("t", None);
    assert_eq!(f.step(0.0, 0.1), OK);
    assert_error_naming(&f, f.step(0.3, 0.1), "does not match the FMU's time");
    // summing steps in another order is not a mismatch
    let f = Fmu::ready("t2", None);
    let mut t = 0.0;
    for _ in 0..10 {
        assert_eq!(f.step(t, 0.1), OK);
        t += 0.1;
    }
    assert_eq!(f.step(1.0, 0.1), OK, "1e-9 relative slack on the time");
    // the start time of fmi2SetupExperiment is honoured
    let f = Fmu::new("t3");
    assert_eq!(f.setup(5.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK);
    assert_eq!(f.step(5.0, 0.1), OK);
}

#[test]
fn step_past_stop_time() {
    let f = Fmu::ready("stop", Some(1.0));
    f.run(0.0, 0.25, 4); // up to stopTime exactly is fine
    assert_error_naming(&f, f.step(1.0, 0.1), "past stopTime");
    // a stop time before the start time is refused at setup
    let f = Fmu::new("stop2");
    assert_error_naming(&f, f.setup(2.0, Some(1.0)), "stopTime");
}

#[test]
fn nan_and_infinite_inputs() {
    for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let f = Fmu::ready("nan", None);
        assert_error_naming(&f, f.set_real(vr("force"), v), "force");
        assert!(f.last_error().contains("finite"), "{}", f.last_error());
        let f = Fmu::new("nan-param");
        assert_error_naming(&f, f.set_real(vr("x0"), v), "x0");
    }
    // a rejected array call changes nothing, not even the good entries
    let f = Fmu::ready("atomic", None);
    let vrs = [vr("force"), vr("gain")];
    assert_eq!(f.set_reals(&vrs, &[3.0, 3.0]), OK);
    assert_eq!(f.set_reals(&vrs, &[5.0, f64::NAN]), ERROR);
    assert_eq!(f.get_reals(&vrs), (OK, vec![3.0, 3.0]));
}

#[test]
fn a_step_to_an_output_that_is_not_finite_is_an_error_naming_it() {
    // finite inputs whose product overflows: the force is infinite, and so
    // are the velocity and the position after the step; the check after
    // the step names the first such output in the table (x)
    let f = Fmu::ready("overflow", None);
    assert_eq!(f.set_reals(&[vr("force"), vr("gain")], &[1e308, 10.0]), OK);
    assert_error_naming(&f, f.step(0.0, 0.01), "output x is not finite");
    // and a finite step still passes the check
    let f = Fmu::ready("finite", None);
    assert_eq!(f.set_reals(&[vr("force")], &[1e3]), OK);
    assert_eq!(f.step(0.0, 0.01), WARNING);
}

/// The oscillator's energy at `x`, `v` with the default mass (2 kg) and
/// stiffness (50 N/m), in the model's own order of operations.
fn energy(x: f64, v: f64) -> f64 {
    0.5 * 2.0 * v * v + 0.5 * 50.0 * x * x
}

/// Outputs in a group are written when a getter first reads one of them
/// after a step, once per step and group, for the state after the step
/// (here the energy and momentum of x and v as the getters read them);
/// outputs of group 0 are the step's own and ask for no write.
#[test]
fn grouped_outputs_are_written_when_first_read_after_a_step() {
    let writes = || GROUP_WRITES.get();
    let f = Fmu::ready("grouped", None);
    assert_eq!(f.set_real(vr("force"), 2.0), OK);
    let mass = 2.0;
    for k in 0..3 {
        assert_eq!(f.step(k as f64 * 0.1, 0.1), OK);
        let before = writes();
        let (status, xv) = f.get_reals(&[vr("x"), vr("v")]);
        assert_eq!(status, OK);
        assert_eq!(writes(), before, "x and v are the step's own");
        // energy and momentum in one call: both groups in one write
        let (status, em) = f.get_reals(&[vr("energy"), vr("x"), vr("momentum")]);
        assert_eq!(status, OK);
        assert_eq!(writes(), before + 1);
        assert_eq!(em[0].to_bits(), energy(xv[0], xv[1]).to_bits());
        assert_eq!(em[1], xv[0]);
        assert_eq!(em[2].to_bits(), (mass * xv[1]).to_bits());
        // read again: nothing written
        assert_eq!(f.get_real(vr("energy")), (OK, em[0]));
        assert_eq!(f.get_real(vr("momentum")), (OK, em[2]));
        assert_eq!(writes(), before + 1);
    }
    // a step after which only one group is read writes only that one
    assert_eq!(f.step(0.3, 0.1), OK);
    let before = writes();
    let (_, x) = f.get_real(vr("x"));
    let (_, v) = f.get_real(vr("v"));
    assert_eq!(f.get_real(vr("momentum")), (OK, mass * v));
    assert_eq!(writes(), before + 1);
    assert_eq!(f.get_real(vr("energy")), (OK, energy(x, v)));
    assert_eq!(writes(), before + 2);
}

/// A restored FMU state has its grouped outputs written again from the
/// restored model, not left as they were before the restore.
#[test]
fn grouped_outputs_after_a_restored_state_are_the_restored_ones() {
    let f = Fmu::ready("grouped-state", None);
    assert_eq!(f.set_real(vr("force"), 2.0), OK);
    f.run(0.0, 0.1, 5);
    // taken while the energy of the last step is not written yet
    let mut s: Fmi2FmuState = std::ptr::null_mut();
    assert_eq!(f.get_state(&mut s), OK);
    let (_, xv) = f.get_reals(&[vr("x"), vr("v")]);
    let saved_energy = energy(xv[0], xv[1]);
    f.run(0.5, 0.1, 5);
    let later = f.get_real(vr("energy")).1;
    assert_ne!(later, saved_energy);
    assert_eq!(f.set_state(s), OK);
    assert_eq!(f.get_real(vr("energy")), (OK, saved_energy));
    assert_eq!(f.free_state(&mut s), OK);
}

/// A grouped output that is not finite is an error naming it when it is
/// read (the step wrote only group 0, which is finite here: x = 1e200 m,
/// but the spring energy 0.5 k x^2 overflows); the getters of the error
/// state still answer for the rest.
#[test]
fn a_grouped_output_that_is_not_finite_is_an_error_when_read() {
    let f = Fmu::new("grouped-inf");
    assert_eq!(f.set_real(vr("x0"), 1e200), OK);
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK);
    assert_eq!(f.step(0.0, 0.01), OK, "{}", f.last_error());
    let (status, x) = f.get_real(vr("x"));
    assert_eq!(status, OK);
    assert!(x.is_finite() && x > 1e199);
    assert_error_naming(
        &f,
        f.get_reals(&[vr("x"), vr("energy")]).0,
        "output energy is not finite",
    );
    assert_eq!(
        f.get_real(vr("x")).0,
        OK,
        "getters answer in the error state"
    );
}

#[test]
fn negative_mass_is_an_error_naming_the_variable() {
    let f = Fmu::new("negative");
    let s = f.set_real(vr("mass"), -5.0);
    assert_error_naming(&f, s, "mass = -5 is below its minimum 1");
    let r = f.records();
    let last = r.last().unwrap();
    assert_eq!(last.category, "logStatusError");
    assert_eq!(last.instance, "negative");
    assert!(last.message.starts_with("fmi2SetReal"), "{}", last.message);
    // also in initialization mode
    let f = Fmu::new("negative2");
    assert_eq!(f.enter_init(), OK);
    assert_error_naming(&f, f.set_real(vr("mass"), 0.5), "mass");
}

#[test]
fn guid_mismatch_gives_no_instance_and_a_message() {
    let a = try_instantiate(
        Some("guid"),
        1,
        Some(c"{00000000-0000-0000-0000-000000000000}"),
        true,
    );
    assert!(a.component.is_null());
    let r = a.sink.0.lock().unwrap().clone();
    assert_eq!(r.len(), 1, "{r:?}");
    assert_eq!(r[0].status, ERROR);
    assert!(r[0].message.contains("GUID"), "{}", r[0].message);
    // a null GUID is a mismatch too
    let a = try_instantiate(Some("guid"), 1, None, true);
    assert!(a.component.is_null());
    assert!(a.sink.0.lock().unwrap()[0].message.contains("GUID"));
}

#[test]
fn wrong_fmu_type_name_or_callbacks() {
    // fmi2ModelExchange = 0
    let a = try_instantiate(Some("me"), 0, Some(&guid()), true);
    assert!(a.component.is_null());
    let r = a.sink.0.lock().unwrap().clone();
    assert!(r[0].message.contains("co-simulation"), "{r:?}");
    let a = try_instantiate(Some("bad"), 42, Some(&guid()), true);
    assert!(a.component.is_null());
    // no or empty instance name
    for name in [None, Some("")] {
        let a = try_instantiate(name, 1, Some(&guid()), true);
        assert!(a.component.is_null());
        assert!(a.sink.0.lock().unwrap()[0].message.contains("instanceName"));
    }
    // no callback struct: no instance, no crash
    let a = try_instantiate(Some("nocb"), 1, Some(&guid()), false);
    assert!(a.component.is_null());
    // a null logger is fine
    let cb = CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    };
    let g = guid();
    // SAFETY: valid strings and callbacks.
    unsafe {
        let c = fmi::fmi2Instantiate(
            c"quiet".as_ptr(),
            1,
            g.as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            1,
        );
        assert!(!c.is_null());
        assert_eq!(
            fmi::fmi2DoStep(c, 0.0, 0.1, 1),
            ERROR,
            "errors without a logger"
        );
        fmi::fmi2FreeInstance(c);
    }
}

#[test]
fn fmu_state_round_trip_is_bit_exact() {
    let f = Fmu::ready("state", None);
    assert_eq!(f.set_real(vr("force"), 2.0), OK);
    f.run(0.0, 0.1, 10);
    let mut s: Fmi2FmuState = std::ptr::null_mut();
    assert_eq!(f.get_state(&mut s), OK);
    assert!(!s.is_null());
    let (status, bytes) = f.serialize(s);
    assert_eq!(status, OK);
    assert!(!bytes.is_empty());

    // reference: go on from t = 1 with another input
    assert_eq!(f.set_real(vr("force"), -1.0), OK);
    let reference = f.run(1.0, 0.1, 5);
    let reference_v = f.get_real(vr("v")).1;

    // restore into the same instance: same future, bit for bit
    assert_eq!(f.set_state(s), OK);
    assert_eq!(
        f.get_real(vr("force")),
        (OK, 2.0),
        "inputs are part of the state"
    );
    assert_eq!(f.set_real(vr("force"), -1.0), OK);
    assert_eq!(f.run(1.0, 0.1, 5).to_bits(), reference.to_bits());
    assert_eq!(f.get_real(vr("v")).1.to_bits(), reference_v.to_bits());

    // reuse the state handle: overwrite with the state at t = 1.5
    assert_eq!(f.get_state(&mut s), OK);
    let at_15 = f.get_real(vr("x")).1;
    f.run(1.5, 0.1, 3);
    assert_eq!(f.set_state(s), OK);
    assert_eq!(f.get_real(vr("x")).1.to_bits(), at_15.to_bits());
    assert_eq!(f.free_state(&mut s), OK);
    assert!(s.is_null(), "fmi2FreeFMUstate sets the handle to NULL");
    assert_eq!(f.free_state(&mut s), OK, "freeing NULL is a no-op");

    // deserialize into another, fresh instance (another process could do this)
    let g = Fmu::ready("state-copy", None);
    let mut s2: Fmi2FmuState = std::ptr::null_mut();
    assert_eq!(g.deserialize(&bytes, &mut s2), OK);
    assert_eq!(g.set_state(s2), OK);
    assert_eq!(g.set_real(vr("force"), -1.0), OK);
    assert_eq!(g.run(1.0, 0.1, 5).to_bits(), reference.to_bits());
    let (_, again) = g.serialize(s2);
    assert_eq!(again, bytes, "serialize(deserialize(b)) == b");
    assert_eq!(g.free_state(&mut s2), OK);
}

#[test]
fn state_restores_the_state_machine_too() {
    // a state taken while initializing puts the instance back in initialization mode
    let f = Fmu::new("init-state");
    assert_eq!(f.enter_init(), OK);
    let mut s: Fmi2FmuState = std::ptr::null_mut();
    assert_eq!(f.get_state(&mut s), OK);
    assert_eq!(f.exit_init(), OK);
    f.run(0.0, 0.1, 3);
    assert_eq!(f.set_state(s), OK);
    assert_eq!(f.step(0.0, 0.1), ERROR, "back in initialization mode");
    assert_eq!(
        f.set_state(s),
        OK,
        "fmi2SetFMUstate is allowed in the error state"
    );
    assert_eq!(f.exit_init(), OK);
    assert_eq!(f.step(0.0, 0.1), OK);
    assert_eq!(f.free_state(&mut s), OK);
}

#[test]
fn deserialize_garbage_is_an_error() {
    let f = Fmu::ready("garbage", None);
    let mut s: Fmi2FmuState = std::ptr::null_mut();
    for bytes in [
        vec![0u8; 0],
        vec![0xff; 64],
        b"definitely not an FMU state".to_vec(),
        vec![0x80; 1000], // an endless varint
    ] {
        let st = f.deserialize(&bytes, &mut s);
        assert_error_naming(&f, st, "fmi2DeSerializeFMUstate");
        assert!(s.is_null(), "no state made from garbage");
        assert_eq!(f.reset(), OK);
    }
    // a state of another build: the same interface (GUID), another
    // layout of the model's state (CoSimModel::STATE_FORMAT), read as
    // postcard lays it out: the GUID's length and bytes, then the format
    let f = Fmu::ready("other-build", None);
    let mut good: Fmi2FmuState = std::ptr::null_mut();
    assert_eq!(f.get_state(&mut good), OK);
    let (_, mut bytes) = f.serialize(good);
    let guid_len = usize::from(bytes[0]);
    assert!(guid_len < 128, "one-byte length");
    assert_eq!(bytes[1 + guid_len], 0, "the test model's format, 0");
    bytes[1 + guid_len] = 1;
    let st = f.deserialize(&bytes, &mut s);
    assert_error_naming(&f, st, "fmi2DeSerializeFMUstate");
    assert!(s.is_null(), "no state made from another build's");
    assert_eq!(f.free_state(&mut good), OK);
    // a truncated real state
    let f = Fmu::ready("truncated", None);
    let mut good: Fmi2FmuState = std::ptr::null_mut();
    assert_eq!(f.get_state(&mut good), OK);
    let (_, bytes) = f.serialize(good);
    assert_eq!(f.deserialize(&bytes[..bytes.len() / 2], &mut s), ERROR);
    assert!(s.is_null());
    // a buffer too small for fmi2SerializeFMUstate
    let mut small = [0u8; 4];
    // SAFETY: the buffer holds 4 bytes, and we say so.
    let st =
        unsafe { fmi::fmi2SerializeFMUstate(f.c, good, small.as_mut_ptr().cast(), small.len()) };
    assert_error_naming(&f, st, "the buffer holds 4 bytes");
    // null state pointers
    assert_eq!(f.set_state(std::ptr::null_mut()), ERROR);
    // SAFETY: null out pointer is the point.
    let st = unsafe { fmi::fmi2GetFMUstate(f.c, std::ptr::null_mut()) };
    assert_eq!(st, ERROR);
    assert_eq!(f.free_state(&mut good), OK);
}

#[test]
fn the_error_state_allows_only_the_allowed_calls() {
    let f = Fmu::ready("err", None);
    assert_eq!(f.step(0.0, 0.1), OK);
    let mut before: Fmi2FmuState = std::ptr::null_mut();
    assert_eq!(f.get_state(&mut before), OK);
    assert_eq!(f.step(7.0, 0.1), ERROR); // into the error state
    let x = f.get_real(vr("x"));
    assert_eq!(x.0, OK, "getters work in the error state (for debugging)");
    // refused in the error state
    assert_eq!(f.step(0.1, 0.1), ERROR);
    assert_eq!(f.set_real(vr("force"), 1.0), ERROR);
    assert_eq!(f.set_bool(vr("explode"), false), ERROR);
    assert_eq!(f.setup(0.0, None), ERROR);
    assert_eq!(f.enter_init(), ERROR);
    assert_eq!(f.exit_init(), ERROR);
    assert_eq!(f.terminate(), ERROR);
    // allowed in the error state
    assert_eq!(f.get_bool(vr("explode")).0, OK);
    let cats = [c"logEvents".as_ptr()];
    // SAFETY: one valid category name.
    assert_eq!(
        unsafe { fmi::fmi2SetDebugLogging(f.c, 1, 1, cats.as_ptr()) },
        OK
    );
    let mut in_error: Fmi2FmuState = std::ptr::null_mut();
    assert_eq!(
        f.get_state(&mut in_error),
        OK,
        "fmi2GetFMUstate is allowed in the error state"
    );
    assert_eq!(f.free_state(&mut in_error), OK);
    // restoring an earlier state recovers
    assert_eq!(f.set_state(before), OK);
    assert_eq!(f.step(0.1, 0.1), OK);
    assert_eq!(f.free_state(&mut before), OK);
}

#[test]
fn reset_returns_to_the_instantiated_state_with_start_values() {
    let f = Fmu::ready("reset", None);
    let fresh = f.run(0.0, 0.1, 10);
    assert_eq!(f.terminate(), OK);
    assert_eq!(f.reset(), OK);
    // parameters are back at their start values; run again: same result
    assert_eq!(f.set_real(vr("mass"), 3.0), OK);
    assert_eq!(f.reset(), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.get_real(vr("mass")), (OK, 2.0));
    assert_eq!(f.exit_init(), OK);
    assert_eq!(f.run(0.0, 0.1, 10).to_bits(), fresh.to_bits());
    // reset out of the error state
    assert_eq!(f.step(99.0, 0.1), ERROR);
    assert_eq!(f.reset(), OK);
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK);
    assert_eq!(f.run(0.0, 0.1, 10).to_bits(), fresh.to_bits());
}

#[test]
fn a_panicking_model_returns_an_error_not_an_abort() {
    let f = Fmu::ready("panic", None);
    assert_eq!(f.step(0.0, 0.1), OK);
    assert_eq!(f.set_bool(vr("explode"), true), OK);
    assert_error_naming(&f, f.step(0.1, 0.1), "the oscillator was told to explode");
    assert!(f.last_error().starts_with("fmi2DoStep"));
    assert_eq!(f.get_real(vr("x")).0, OK, "still usable for debugging");
    assert_eq!(f.reset(), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK);
    assert_eq!(f.step(0.0, 0.1), OK, "and usable after fmi2Reset");
}

#[test]
fn unsupported_and_status_functions() {
    let f = Fmu::ready("unsupported", None);
    let mut status: c_int = -1;
    // SAFETY: valid out pointers.
    unsafe {
        assert_eq!(fmi::fmi2GetStatus(f.c, 0, &mut status), OK);
        let mut t = -1.0;
        assert_eq!(fmi::fmi2GetRealStatus(f.c, 2, &mut t), OK);
        assert_eq!(t, 0.0, "fmi2LastSuccessfulTime");
        assert_eq!(fmi::fmi2GetRealStatus(f.c, 0, &mut t), DISCARD);
        let mut term: c_int = -1;
        assert_eq!(fmi::fmi2GetBooleanStatus(f.c, 3, &mut term), OK);
        assert_eq!(term, 0);
        assert_eq!(fmi::fmi2GetRealStatus(f.c, 2, std::ptr::null_mut()), ERROR);
    }
    let f = Fmu::ready("cancel", None);
    // SAFETY: plain call.
    assert_eq!(unsafe { fmi::fmi2CancelStep(f.c) }, ERROR);
    let f = Fmu::ready("dd", None);
    let (u, mut out) = ([vr("x")], [0.0]);
    // SAFETY: one element each.
    let s = unsafe {
        fmi::fmi2GetDirectionalDerivative(
            f.c,
            u.as_ptr(),
            1,
            u.as_ptr(),
            1,
            out.as_ptr(),
            out.as_mut_ptr(),
        )
    };
    assert_error_naming(&f, s, "providesDirectionalDerivative=false");
    // unknown log category
    let f = Fmu::ready("cats", None);
    let cats = [c"logNonsense".as_ptr()];
    // SAFETY: one valid string.
    let s = unsafe { fmi::fmi2SetDebugLogging(f.c, 1, 1, cats.as_ptr()) };
    assert_error_naming(&f, s, "logNonsense");
    // strings: none exist
    let f = Fmu::ready("strings", None);
    let r = [0u32];
    let mut p: [*const c_char; 1] = [std::ptr::null()];
    // SAFETY: one element each.
    assert_eq!(
        unsafe { fmi::fmi2GetString(f.c, r.as_ptr(), 1, p.as_mut_ptr()) },
        ERROR
    );
}

#[test]
fn two_instances_are_independent() {
    let a = Fmu::ready("a", None);
    let b = Fmu::new("b");
    assert_eq!(b.set_real(vr("mass"), 8.0), OK);
    assert_eq!(b.enter_init(), OK);
    assert_eq!(b.exit_init(), OK);
    assert_eq!(a.set_real(vr("force"), 1.0), OK);
    let xa = a.run(0.0, 0.1, 5);
    assert_eq!(b.get_real(vr("x")), (OK, 0.1), "b did not move");
    assert_eq!(b.get_real(vr("force")), (OK, 0.0), "a's input is not b's");
    let xb = b.run(0.0, 0.1, 5);
    assert_ne!(xa, xb);
    // an error in one leaves the other alone
    assert_eq!(a.step(42.0, 0.1), ERROR);
    assert_eq!(b.step(0.5, 0.1), OK);
    assert!(
        b.last_error().is_empty(),
        "a's message went to a's logger only"
    );
    assert!(a.records().iter().all(|r| r.instance == "a"));
    drop(a);
    assert_eq!(b.step(0.6, 0.1), OK, "freeing a does not touch b");
}

/// One full simulation; every output after every step.
fn trajectory(name: &str, mass: f64) -> Vec<u64> {
    let f = Fmu::new(name);
    assert_eq!(f.set_real(vr("mass"), mass), OK);
    assert_eq!(f.setup(0.0, Some(5.0)), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK);
    let mut out = Vec::new();
    for k in 0..500 {
        let t = k as f64 * 0.01;
        assert_eq!(f.set_real(vr("force"), (3.0 * t).sin()), OK);
        assert_eq!(f.step(t, 0.01), OK);
        let (_, xv) = f.get_reals(&[vr("x"), vr("v")]);
        out.extend(xv.iter().map(|v| v.to_bits()));
    }
    out
}

#[test]
fn parallel_threads_give_the_serial_results() {
    let masses = [1.0, 2.0, 3.5, 5.0, 8.0, 13.0];
    let serial: Vec<_> = masses
        .iter()
        .enumerate()
        .map(|(i, &m)| trajectory(&format!("serial{i}"), m))
        .collect();
    let parallel: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = masses
            .iter()
            .enumerate()
            .map(|(i, &m)| scope.spawn(move || trajectory(&format!("thread{i}"), m)))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (i, (s, p)) in serial.iter().zip(&parallel).enumerate() {
        assert!(s == p, "instance {i}: parallel run differs from serial");
    }
    assert_ne!(serial[0], serial[1]);
}

#[test]
fn instances_created_concurrently_in_threads_have_their_own_loggers() {
    std::thread::scope(|scope| {
        for i in 0..4 {
            scope.spawn(move || {
                let f = Fmu::ready(&format!("logger{i}"), None);
                for k in 0..20 {
                    assert_eq!(f.step(100.0 + k as f64, 0.1), ERROR);
                    assert_eq!(f.reset(), OK);
                    assert_eq!(f.enter_init(), OK);
                    assert_eq!(f.exit_init(), OK);
                }
                let r = f.records();
                assert_eq!(r.len(), 20);
                assert!(r.iter().all(|r| r.instance == format!("logger{i}")));
            });
        }
    });
}

#[test]
fn warnings_and_events_follow_the_log_categories() {
    // logging off: fmi2Warning is returned, but nothing is logged
    let f = Fmu::ready("quiet", None);
    assert_eq!(f.set_real(vr("force"), 500.0), OK);
    assert_eq!(f.step(0.0, 0.1), WARNING);
    assert!(f.records().is_empty(), "{:?}", f.records());
    assert_eq!(
        f.step(0.1, 0.1),
        WARNING,
        "a warning does not stop the simulation"
    );
    // only the warnings category on
    let cats = [c"logStatusWarning".as_ptr()];
    // SAFETY: one valid category name.
    assert_eq!(
        unsafe { fmi::fmi2SetDebugLogging(f.c, 1, 1, cats.as_ptr()) },
        OK
    );
    assert_eq!(f.step(0.2, 0.1), WARNING);
    let r = f.records();
    assert_eq!(r.len(), 1, "{r:?}");
    assert_eq!(
        (r[0].status, r[0].category.as_str()),
        (WARNING, "logStatusWarning")
    );
    assert!(r[0].message.contains("force 500 N"));
    // everything on (n = 0 means all categories)
    // SAFETY: no category array is read for n = 0.
    assert_eq!(
        unsafe { fmi::fmi2SetDebugLogging(f.c, 1, 0, std::ptr::null()) },
        OK
    );
    assert_eq!(f.step(0.3, 0.1), WARNING);
    let r = f.records();
    let categories: Vec<_> = r[1..].iter().map(|r| r.category.as_str()).collect();
    // logAll adds one line per call, the fmi2SetDebugLogging that turned it on included
    assert_eq!(
        categories,
        ["logAll", "logEvents", "logStatusWarning", "logAll"],
        "{r:?}"
    );
    assert!(r[4].message.contains("fmi2DoStep -> Warning"), "{r:?}");
    // and off again
    // SAFETY: as above.
    assert_eq!(
        unsafe { fmi::fmi2SetDebugLogging(f.c, 0, 0, std::ptr::null()) },
        OK
    );
    assert_eq!(f.step(0.4, 0.1), WARNING);
    assert_eq!(f.records().len(), 5);
}

#[test]
fn setup_experiment_checks_its_arguments() {
    let setup = |tol_defined: c_int, tol: f64, start: f64, stop_defined: c_int, stop: f64| {
        let f = Fmu::new("setup");
        // SAFETY: c is live.
        let s =
            unsafe { fmi::fmi2SetupExperiment(f.c, tol_defined, tol, start, stop_defined, stop) };
        (s, f.last_error())
    };
    assert_eq!(setup(1, 1e-6, 0.0, 1, 10.0).0, OK);
    assert_eq!(
        setup(0, f64::NAN, 0.0, 0, f64::NAN).0,
        OK,
        "undefined values are ignored"
    );
    for (tol, start, stop, needle) in [
        (0.0, 0.0, 1.0, "tolerance"),
        (-1.0, 0.0, 1.0, "tolerance"),
        (f64::NAN, 0.0, 1.0, "tolerance"),
        (1e-6, f64::NAN, 1.0, "startTime"),
        (1e-6, f64::INFINITY, 1.0, "startTime"),
        (1e-6, 0.0, f64::INFINITY, "stopTime"),
        (1e-6, 2.0, 1.0, "stopTime"),
    ] {
        let (s, msg) = setup(1, tol, start, 1, stop);
        assert_eq!(s, ERROR, "{tol} {start} {stop}");
        assert!(msg.contains(needle), "{msg}");
    }
}

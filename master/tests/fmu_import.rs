//! The FMU loading layer against small standard FMUs that the tests build
//! themselves (C sources in tests/fixtures, compiled with the system C
//! compiler and packaged both as a folder and as a .fmu archive).
//!
//! One file: the C fixtures are compiled and packaged once per test
//! binary (`built()`), and every case here uses them.

use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use master::fmu::{
    ExtractLimits, Fmu, FmuError, FmuSlave, Status, extract_fmu, file_uri, info_text,
};
use master::slave::Slave;

mod cfmu;
use cfmu::{fixtures_src, make_folder, raw_zip, scratch, zip_folder};

struct Built {
    oscillator_dir: PathBuf,
    oscillator_fmu: PathBuf,
    counter_dir: PathBuf,
    counter_fmu: PathBuf,
}

fn built() -> &'static Built {
    static B: OnceLock<Built> = OnceLock::new();
    B.get_or_init(|| {
        let oscillator_dir = make_folder("Oscillator", "oscillator", "Oscillator", &[], |x| x);
        let oscillator_fmu = zip_folder(&oscillator_dir);
        let counter_dir = make_folder("Counter", "counter", "Counter", &[], |x| x);
        let counter_fmu = zip_folder(&counter_dir);
        Built {
            oscillator_dir,
            oscillator_fmu,
            counter_dir,
            counter_fmu,
        }
    })
}

fn open_err(path: &Path) -> FmuError {
    match Fmu::open(path) {
        Ok(_) => panic!("{} opened, expected an error", path.display()),
        Err(e) => e,
    }
}

// ---- the oscillator and its analytic solution ---------------------------

const M: u32 = 0;
const K: u32 = 1;
const C: u32 = 2;
const X0: u32 = 3;
const V0: u32 = 4;
const XMAX: u32 = 5;
const F: u32 = 6;
const X: u32 = 7;
const V: u32 = 8;
const A: u32 = 9;

/// Closed-form solution of m x'' + c x' + k x = f (constant f, underdamped).
fn analytic(m: f64, k: f64, c: f64, f: f64, x0: f64, v0: f64, t: f64) -> (f64, f64) {
    let w0 = (k / m).sqrt();
    let zeta = c / (2.0 * (k * m).sqrt());
    assert!(zeta < 1.0);
    let wd = w0 * (1.0 - zeta * zeta).sqrt();
    let s = zeta * w0;
    let y0 = x0 - f / k;
    let b = (v0 + s * y0) / wd;
    let e = (-s * t).exp();
    let (sn, cs) = (wd * t).sin_cos();
    let y = e * (y0 * cs + b * sn);
    let v = e * (-s * (y0 * cs + b * sn) + (-y0 * wd * sn + b * wd * cs));
    (y + f / k, v)
}

/// Set up and initialise an oscillator instance with (m, k, c, f, x0, v0).
fn start_oscillator(fmu: &Arc<Fmu>, name: &str, p: [f64; 6]) -> FmuSlave {
    let mut s = fmu.instantiate(name, false).unwrap();
    s.setup_experiment(0.0, Some(10.0), None).unwrap();
    s.set_real(&[M, K, C, F, X0, V0], &p).unwrap();
    s.enter_initialization_mode().unwrap();
    s.exit_initialization_mode().unwrap();
    s
}

/// Largest deviation of (x, v) from the closed form over `steps` steps of h.
fn run_against_analytic(s: &mut FmuSlave, p: [f64; 6], h: f64, steps: usize) -> f64 {
    let [m, k, c, f, x0, v0] = p;
    let mut worst: f64 = 0.0;
    let mut out = [0.0; 3];
    for i in 0..steps {
        let t = i as f64 * h;
        s.do_step(t, h).unwrap();
        s.get_real(&[X, V, A], &mut out).unwrap();
        let (x, v) = analytic(m, k, c, f, x0, v0, t + h);
        worst = worst.max((out[0] - x).abs()).max((out[1] - v).abs());
        // The acceleration output is the equation of motion itself.
        let a = (f - c * out[1] - k * out[0]) / m;
        assert!(
            (out[2] - a).abs() < 1e-12,
            "a = {} but (F - c v - k x)/m = {a}",
            out[2]
        );
    }
    worst
}

/// The FMU integrates with RK4 at an internal step of 1 ms. RK4's global
/// error is about (w h)^4 w T / 120 relative to the amplitude: with
/// w = 2 rad/s, h = 1e-3 s and T = 10 s that is ~3e-12. 1e-8 leaves a wide
/// margin for rounding yet catches any wrong value reference, parameter or
/// time bookkeeping (those give errors of order 1e-2 or more).
const TOL: f64 = 1e-8;

#[test]
fn oscillator_matches_the_closed_form_as_folder_and_as_archive() {
    let b = built();
    let p = [1.0, 4.0, 0.4, 0.5, 1.0, 0.3];
    for path in [&b.oscillator_dir, &b.oscillator_fmu] {
        let fmu = Fmu::open(path).unwrap();
        assert_eq!(fmu.path(), path.as_path());
        assert_eq!(fmu.model_description().model_name, "Oscillator");
        assert!(
            fmu.binary_path()
                .ends_with("binaries/linux64/Oscillator.so")
        );
        let mut s = start_oscillator(&fmu, "osc", p);
        assert_eq!(s.instance_name(), "osc");
        let err = run_against_analytic(&mut s, p, 0.01, 1000);
        assert!(err < TOL, "{}: max error {err:e}", path.display());
        // The run really moved: x(10) is far from x0.
        let mut x = [0.0];
        s.get_real(&[X], &mut x).unwrap();
        assert!((x[0] - 1.0).abs() > 0.1);
        s.terminate().unwrap();
    }
}

#[test]
fn an_archive_is_loaded_from_the_unpack_cache() {
    let fmu = Fmu::open(&built().oscillator_fmu).unwrap();
    let dir = fmu.unpacked_dir().to_path_buf();
    assert_ne!(dir, built().oscillator_dir);
    let cache = master::fmu::cache::cache_dir().unwrap();
    assert!(
        dir.starts_with(&cache),
        "{} not in {}",
        dir.display(),
        cache.display()
    );
    assert!(dir.join("modelDescription.xml").is_file());
    assert!(dir.join("binaries/linux64/Oscillator.so").is_file());
    let s = fmu.instantiate("a", false).unwrap();
    drop(fmu);
    drop(s);
    // the entry stays for the next run, and no temporary folder is left
    assert!(dir.is_dir());
    let again = Fmu::open(&built().oscillator_fmu).unwrap();
    assert_eq!(again.unpacked_dir(), dir);
}

#[test]
fn instances_of_one_fmu_are_independent_and_survive_each_other() {
    let fmu = Fmu::open(&built().oscillator_dir).unwrap();
    let p1 = [1.0, 4.0, 0.4, 0.0, 1.0, 0.0];
    let p2 = [2.0, 9.0, 0.1, -1.0, 0.0, 1.0];
    let mut a = start_oscillator(&fmu, "a", p1);
    let mut b = start_oscillator(&fmu, "b", p2);
    assert!(run_against_analytic(&mut a, p1, 0.01, 100) < TOL);
    assert!(run_against_analytic(&mut b, p2, 0.02, 50) < TOL);
    drop(a);
    let mut out = [0.0];
    b.do_step(1.0, 0.5).unwrap();
    b.get_real(&[X], &mut out).unwrap();
    let (x, _) = analytic(2.0, 9.0, 0.1, -1.0, 0.0, 1.0, 1.5);
    assert!((out[0] - x).abs() < TOL);
}

#[test]
fn a_slave_can_run_on_another_thread() {
    fn assert_send<T: Send>() {}
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send::<FmuSlave>();
    assert_send::<master::fmu::FmuState>();
    // One Fmu is shared by instances stepping on several threads.
    assert_send_sync::<Fmu>();
    let fmu = Fmu::open(&built().oscillator_dir).unwrap();
    let p = [1.0, 4.0, 0.4, 0.5, 1.0, 0.3];
    let mut s = start_oscillator(&fmu, "threaded", p);
    let err = std::thread::spawn(move || run_against_analytic(&mut s, p, 0.01, 200))
        .join()
        .unwrap();
    assert!(err < TOL);
}

// ---- integers, booleans, strings, logging ---------------------------------

const START: u32 = 0;
const INCREMENT: u32 = 1;
const ENABLE: u32 = 2;
const COUNT: u32 = 3;
const EVEN: u32 = 4;
const LIMIT: u32 = 5;
const WRAP: u32 = 6;
const LABEL: u32 = 7;
const RESOURCES: u32 = 8;

fn start_counter(path: &Path, logging: bool) -> FmuSlave {
    let fmu = Fmu::open(path).unwrap();
    let mut s = fmu.instantiate("counter", logging).unwrap();
    s.setup_experiment(0.0, None, None).unwrap();
    s
}

#[test]
fn integers_and_booleans_round_trip() {
    for path in [&built().counter_dir, &built().counter_fmu] {
        let mut s = start_counter(path, false);
        s.set_integer(&[START, INCREMENT], &[1, 3]).unwrap();
        s.set_boolean(&[ENABLE, WRAP], &[true, false]).unwrap();
        s.enter_initialization_mode().unwrap();
        s.exit_initialization_mode().unwrap();
        let mut ints = [0; 3];
        let mut bools = [false; 3];
        s.get_integer(&[COUNT, INCREMENT, START], &mut ints)
            .unwrap();
        assert_eq!(ints, [1, 3, 1]);
        s.get_boolean(&[EVEN, ENABLE, WRAP], &mut bools).unwrap();
        assert_eq!(bools, [false, true, false]);
        let mut t = 0.0;
        for expected in [4, 7, 10] {
            s.do_step(t, 0.1).unwrap();
            t += 0.1;
            s.get_integer(&[COUNT], &mut ints[..1]).unwrap();
            s.get_boolean(&[EVEN], &mut bools[..1]).unwrap();
            assert_eq!(ints[0], expected);
            assert_eq!(bools[0], expected % 2 == 0);
        }
        s.set_boolean(&[ENABLE], &[false]).unwrap();
        s.do_step(t, 0.1).unwrap();
        s.get_integer(&[COUNT], &mut ints[..1]).unwrap();
        assert_eq!(ints[0], 10, "disabled counter moved");
        s.get_boolean(&[ENABLE], &mut bools[..1]).unwrap();
        assert!(!bools[0]);
    }
}

#[test]
fn strings_and_the_resource_location() {
    for path in [&built().counter_dir, &built().counter_fmu] {
        let mut s = start_counter(path, false);
        assert_eq!(s.get_string(&[LABEL]).unwrap(), ["counter"]);
        s.set_string(&[LABEL], &["my counter"]).unwrap();
        let got = s.get_string(&[LABEL, RESOURCES]).unwrap();
        assert_eq!(got[0], "my counter");
        let resources = s.fmu().unpacked_dir().join("resources");
        assert_eq!(got[1], file_uri(&resources));
        assert!(got[1].starts_with("file:///"));
        // The fixture folder's name has spaces; they must be encoded.
        assert!(!got[1].contains(' '), "{}", got[1]);
        assert!(resources.join("readme.txt").is_file());
        assert!(s.set_string(&[LABEL], &["a\0b"]).is_err());
    }
    assert!(file_uri(&built().counter_dir).contains("%20"));
}

#[test]
fn warnings_pass_and_are_logged() {
    let mut s = start_counter(&built().counter_dir, false);
    s.set_integer(&[LIMIT], &[2]).unwrap();
    s.enter_initialization_mode().unwrap();
    s.exit_initialization_mode().unwrap();
    assert!(s.take_log().is_empty(), "logging off: no OK messages");
    for i in 0..4 {
        let status = s.do_step_status(i as f64, 1.0, false).unwrap();
        assert_eq!(status, if i < 2 { Status::Ok } else { Status::Warning });
    }
    let log = s.take_log();
    assert_eq!(log.len(), 2, "{log:?}");
    assert_eq!(log[0].status, Status::Warning);
    assert_eq!(log[0].category, "logStatusWarning");
    assert_eq!(log[0].instance, "counter");
    assert_eq!(log[0].message, "counter: count 3 is past the limit 2");
    assert!(s.take_log().is_empty(), "take_log drains");
}

#[test]
fn debug_logging_reaches_take_log() {
    let fmu = Fmu::open(&built().oscillator_dir).unwrap();
    let mut s = fmu.instantiate("verbose", true).unwrap();
    let log = s.take_log();
    assert_eq!(log.len(), 1, "{log:?}");
    assert_eq!(log[0].status, Status::Ok);
    assert_eq!(log[0].category, "logAll");
    assert_eq!(log[0].message, "instantiated Oscillator");
    assert_eq!(log[0].instance, "verbose");
    s.set_debug_logging(false, &[]).unwrap();
    s.reset().unwrap();
}

#[test]
fn reset_returns_to_the_start_values() {
    let fmu = Fmu::open(&built().counter_dir).unwrap();
    let mut s = fmu.instantiate("r", false).unwrap();
    s.setup_experiment(0.0, None, None).unwrap();
    s.set_integer(&[INCREMENT], &[5]).unwrap();
    s.enter_initialization_mode().unwrap();
    s.exit_initialization_mode().unwrap();
    s.do_step(0.0, 1.0).unwrap();
    s.reset().unwrap();
    s.setup_experiment(0.0, None, None).unwrap();
    s.enter_initialization_mode().unwrap();
    s.exit_initialization_mode().unwrap();
    s.do_step(0.0, 1.0).unwrap();
    let mut n = [0];
    s.get_integer(&[COUNT], &mut n).unwrap();
    assert_eq!(n[0], 1, "increment should be back to its start value 1");
}

// ---- FMU states ----------------------------------------------------------

fn x_of(s: &mut FmuSlave) -> f64 {
    let mut x = [0.0];
    s.get_real(&[X], &mut x).unwrap();
    x[0]
}

fn step_to(s: &mut FmuSlave, from: f64, to: f64, h: f64) {
    let n = ((to - from) / h).round() as usize;
    for i in 0..n {
        s.do_step(from + i as f64 * h, h).unwrap();
    }
}

#[test]
fn fmu_state_rolls_back() {
    let fmu = Fmu::open(&built().oscillator_fmu).unwrap();
    let p = [1.0, 4.0, 0.4, 0.0, 1.0, 0.0];
    let mut s = start_oscillator(&fmu, "roll", p);
    step_to(&mut s, 0.0, 1.0, 0.1);
    let x1 = x_of(&mut s);
    let mut state = s.get_fmu_state().unwrap();
    step_to(&mut s, 1.0, 2.0, 0.1);
    let x2 = x_of(&mut s);
    assert_ne!(x1, x2);
    assert_eq!(s.last_successful_time().unwrap(), 2.0);

    s.set_fmu_state(&state).unwrap();
    assert_eq!(x_of(&mut s), x1);
    assert!((s.last_successful_time().unwrap() - 1.0).abs() < 1e-12);
    // The FMU checks the communication point against its own time, so
    // this only passes if its time was rolled back too.
    step_to(&mut s, 1.0, 2.0, 0.1);
    assert_eq!(x_of(&mut s), x2, "replay after rollback differs");

    // Overwrite the state in place at t = 2, go on, roll back again.
    s.update_fmu_state(&mut state).unwrap();
    step_to(&mut s, 2.0, 2.5, 0.1);
    s.set_fmu_state(&state).unwrap();
    assert_eq!(x_of(&mut s), x2);

    // Many states, dropped (freed later) or freed now.
    let states: Vec<_> = (0..10).map(|_| s.get_fmu_state().unwrap()).collect();
    drop(states);
    let extra = s.get_fmu_state().unwrap();
    s.free_fmu_state(extra).unwrap();
    s.free_fmu_state(state).unwrap();
    // A state outliving its instance is harmless.
    let orphan = s.get_fmu_state().unwrap();
    drop(s);
    drop(orphan);
}

#[test]
fn fmu_state_serializes_and_moves_between_instances() {
    let fmu = Fmu::open(&built().oscillator_dir).unwrap();
    let p = [1.0, 4.0, 0.4, 0.2, -0.5, 1.0];
    let mut a = start_oscillator(&fmu, "a", p);
    step_to(&mut a, 0.0, 1.0, 0.05);
    let state = a.get_fmu_state().unwrap();
    let bytes = a.serialize_fmu_state(&state).unwrap();
    assert!(!bytes.is_empty());
    step_to(&mut a, 1.0, 2.0, 0.05);
    let x2 = x_of(&mut a);

    // A fresh instance with other parameters takes the state over whole.
    let mut b = start_oscillator(&fmu, "b", [3.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    let restored = b.deserialize_fmu_state(&bytes).unwrap();
    b.set_fmu_state(&restored).unwrap();
    step_to(&mut b, 1.0, 2.0, 0.05);
    assert_eq!(x_of(&mut b), x2);

    // A state of one instance is refused by another.
    let e = b.set_fmu_state(&state).unwrap_err().to_string();
    assert!(e.contains("another instance") && e.contains("b:"), "{e}");

    // Garbage bytes: the FMU's own message comes back.
    let e = b
        .deserialize_fmu_state(b"not a state")
        .unwrap_err()
        .to_string();
    assert!(e.contains("fmi2DeSerializeFMUstate"), "{e}");
    assert!(e.contains("fmi2Error"), "{e}");
    assert!(e.contains("not a Oscillator state (11 bytes)"), "{e}");
}

// ---- errors -----------------------------------------------------------------

#[test]
fn do_step_error_carries_the_fmu_message() {
    let fmu = Fmu::open(&built().oscillator_fmu).unwrap();
    let mut s = fmu.instantiate("osc1", false).unwrap();
    s.setup_experiment(0.0, None, None).unwrap();
    s.set_real(&[XMAX], &[0.5]).unwrap();
    s.enter_initialization_mode().unwrap();
    s.exit_initialization_mode().unwrap();
    let mut t = 0.0;
    let err = loop {
        match s.do_step(t, 0.01) {
            Ok(()) => t += 0.01,
            Err(e) => break e,
        }
        assert!(t < 5.0, "x never exceeded x_max");
    };
    assert_eq!(err.instance, "osc1");
    assert_eq!(err.call, "fmi2DoStep");
    // the FMU's status is kept, and the error's source says it
    assert_eq!(err.status(), Some(Status::Error));
    let source = std::error::Error::source(&err).map(|s| s.to_string());
    assert!(
        source.is_some_and(|s| s.starts_with("returned fmi2Error")),
        "{err:?}"
    );
    let text = err.to_string();
    assert!(
        text.starts_with("osc1: fmi2DoStep failed: returned fmi2Error"),
        "{text}"
    );
    // "#r7#" in the FMU's message is expanded to the variable's name.
    assert!(text.contains("[logStatusError] x = "), "{text}");
    assert!(text.contains("exceeds x_max = 0.5"), "{text}");
    // It also stays in the log.
    assert!(s.take_log().iter().any(|m| m.status == Status::Error));

    // A wrong communication point is the FMU's error too.
    let mut s = start_oscillator(&fmu, "osc2", [1.0, 4.0, 0.4, 0.0, 1.0, 0.0]);
    let e = s.do_step(3.0, 0.1).unwrap_err().to_string();
    assert!(e.contains("communication point 3 differs"), "{e}");
}

#[test]
fn bad_calls_are_errors_not_panics() {
    let fmu = Fmu::open(&built().oscillator_dir).unwrap();
    let mut s = start_oscillator(&fmu, "bad", [1.0, 4.0, 0.4, 0.0, 1.0, 0.0]);
    let e = s.get_real(&[X, V], &mut [0.0]).unwrap_err();
    assert_eq!(e.call, "fmi2GetReal");
    assert!(e.to_string().contains("2 value references but 1 values"));
    assert_eq!(e.status(), None, "refused before calling the FMU");
    let e = s.get_real(&[99], &mut [0.0]).unwrap_err().to_string();
    assert!(e.contains("unknown value reference 99"), "{e}");
    let e = s.get_integer(&[0], &mut [0]).unwrap_err().to_string();
    assert!(e.contains("fmi2GetInteger"), "{e}");
    // Capabilities the FMU does not declare are refused before calling.
    let e = s
        .get_directional_derivative(&[X], &[F], &[1.0], &mut [0.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("providesDirectionalDerivative"), "{e}");
    // Empty calls are fine.
    s.get_real(&[], &mut []).unwrap();
    s.set_boolean(&[], &[]).unwrap();
}

#[test]
fn missing_model_description() {
    let dir = scratch().join("no-md");
    std::fs::create_dir_all(dir.join("binaries/linux64")).unwrap();
    let e = open_err(&dir).to_string();
    assert!(
        e.contains(&dir.display().to_string()) && e.contains("no modelDescription.xml"),
        "{e}"
    );

    let fmu = raw_zip("no-md.fmu", &[("binaries/linux64/x.so", b"")], &[]);
    let e = open_err(&fmu);
    assert!(
        matches!(e, FmuError::MissingModelDescription { .. }),
        "{e:?}"
    );
    assert!(e.to_string().contains("no-md.fmu"), "{e}");
}

#[test]
fn malformed_model_description() {
    let fmu = raw_zip(
        "malformed.fmu",
        &[(
            "modelDescription.xml",
            b"<fmiModelDescription fmiVersion=\"2.0\" <ModelVariables>",
        )],
        &[],
    );
    let e = open_err(&fmu).to_string();
    assert!(
        e.contains("malformed.fmu") && e.contains("malformed modelDescription.xml"),
        "{e}"
    );

    let dir = make_folder("no-cs", "oscillator", "Oscillator", &[], |x| {
        let start = x.find("<CoSimulation").unwrap();
        let end = start + x[start..].find("/>").unwrap() + 2;
        format!("{}{}", &x[..start], &x[end..])
    });
    let e = open_err(&dir).to_string();
    assert!(e.contains("does not support co-simulation"), "{e}");
}

#[test]
fn missing_binary() {
    let dir = make_folder("wrong-id", "oscillator", "Oscillator", &[], |x| {
        x.replace(
            "modelIdentifier=\"Oscillator\"",
            "modelIdentifier=\"Other\"",
        )
    });
    let e = open_err(&dir).to_string();
    assert!(e.contains(&dir.display().to_string()), "{e}");
    assert!(
        e.contains("binaries/linux64/Other.so does not exist"),
        "{e}"
    );
}

#[test]
fn missing_function_is_named() {
    let dir = make_folder(
        "no-dostep",
        "oscillator",
        "Oscillator",
        &["OMIT_DOSTEP"],
        |x| x,
    );
    match open_err(&dir) {
        FmuError::MissingFunctions { binary, functions } => {
            assert_eq!(functions, ["fmi2DoStep"]);
            assert!(binary.ends_with("binaries/linux64/Oscillator.so"));
        }
        other => panic!("{other:?}"),
    }
    let e = open_err(&zip_folder(&dir)).to_string();
    assert!(e.contains("missing FMI 2.0 function(s): fmi2DoStep"), "{e}");
    assert!(e.contains("Oscillator.so"), "{e}");
}

#[test]
fn wrong_version_and_not_a_library() {
    let dir = make_folder("v1", "oscillator", "Oscillator", &["BAD_VERSION"], |x| x);
    let e = open_err(&dir).to_string();
    assert!(
        e.contains("fmi2GetVersion returned '1.0', expected '2.0'"),
        "{e}"
    );

    let dir = make_folder("junk-so", "oscillator", "Oscillator", &[], |x| x);
    std::fs::write(
        dir.join("binaries/linux64/Oscillator.so"),
        b"not an ELF file",
    )
    .unwrap();
    let e = open_err(&dir).to_string();
    assert!(e.contains("cannot load the shared library"), "{e}");
}

#[test]
fn wrong_guid_is_reported_with_the_fmu_message() {
    let dir = make_folder("bad-guid", "oscillator", "Oscillator", &[], |x| {
        x.replace(
            "{5d4c8a61-0e5b-4c8e-9a57-0b5d0c1f7a01}",
            "{00000000-0000-0000-0000-000000000000}",
        )
    });
    let fmu = Fmu::open(&dir).unwrap();
    let e = fmu.instantiate("g", false).unwrap_err().to_string();
    assert!(e.contains("fmi2Instantiate of 'g' failed"), "{e}");
    assert!(
        e.contains("wrong GUID '{00000000-0000-0000-0000-000000000000}'"),
        "{e}"
    );
    assert!(e.contains("bad-guid"), "{e}");
}

#[test]
fn not_a_zip() {
    let path = scratch().join("garbage.fmu");
    std::fs::write(&path, b"PK garbage, not really a zip").unwrap();
    let e = open_err(&path).to_string();
    assert!(
        e.contains("garbage.fmu") && e.contains("not a readable .fmu"),
        "{e}"
    );
    let e = open_err(&scratch().join("does-not-exist.fmu")).to_string();
    assert!(e.contains("does-not-exist.fmu"), "{e}");
}

#[test]
fn zip_slip_entries_are_refused() {
    let md = std::fs::read(fixtures_src().join("oscillator/modelDescription.xml")).unwrap();
    for (i, evil) in [
        "../evil",
        "resources/../../evil",
        "/abs",
        "C:/windows/evil",
        "..\\evil",
    ]
    .iter()
    .enumerate()
    {
        let fmu = raw_zip(
            &format!("slip{i}.fmu"),
            &[("modelDescription.xml", &md), (evil, b"owned")],
            &[],
        );
        match open_err(&fmu) {
            FmuError::UnsafeEntry {
                archive,
                entry,
                reason,
            } => {
                assert_eq!(archive, fmu);
                assert_eq!(entry, *evil);
                assert!(!reason.is_empty());
            }
            other => panic!("{evil}: {other:?}"),
        }
        let text = open_err(&fmu).to_string();
        assert!(
            text.contains(&format!("slip{i}.fmu")) && text.contains(evil),
            "{text}"
        );
    }
    assert!(!scratch().join("evil").exists());
    assert!(!Path::new("/abs").exists());
}

#[test]
fn symlink_entries_are_refused() {
    let md = std::fs::read(fixtures_src().join("oscillator/modelDescription.xml")).unwrap();
    let fmu = raw_zip(
        "symlink.fmu",
        &[("modelDescription.xml", &md)],
        &[("resources/passwd", "/etc/passwd")],
    );
    let e = open_err(&fmu).to_string();
    assert!(
        e.contains("symlink.fmu") && e.contains("resources/passwd"),
        "{e}"
    );
    assert!(e.contains("symbolic links"), "{e}");
}

#[test]
fn oversized_archives_are_refused() {
    let fmu = &built().oscillator_fmu;
    let small = ExtractLimits {
        max_total_size: 1000,
        ..ExtractLimits::default()
    };
    let e = extract_fmu(fmu, &small).unwrap_err();
    assert!(matches!(e, FmuError::TooLarge { .. }), "{e:?}");
    assert!(e.to_string().contains("exceeds 1000 bytes"), "{e}");
    let few = ExtractLimits {
        max_entries: 2,
        ..ExtractLimits::default()
    };
    let e = extract_fmu(fmu, &few).unwrap_err().to_string();
    assert!(
        e.contains("entries, the limit is 2") && e.contains("Oscillator.fmu"),
        "{e}"
    );
    // Within the defaults the same archive unpacks.
    let dir = extract_fmu(fmu, &ExtractLimits::default()).unwrap();
    assert!(dir.path().join("modelDescription.xml").is_file());
}

#[test]
fn a_highly_compressed_entry_is_cut_at_the_limit() {
    // 4 MiB of zeros deflate to a few KiB: the limit is on what an archive
    // unpacks to, not on its file size.
    let zeros = vec![0u8; 4 << 20];
    let fmu = raw_zip("bomb.fmu", &[("resources/zeros.bin", &zeros)], &[]);
    assert!(std::fs::metadata(&fmu).unwrap().len() < 100_000);
    let limits = ExtractLimits {
        max_total_size: 1 << 20,
        ..ExtractLimits::default()
    };
    let e = extract_fmu(&fmu, &limits).unwrap_err().to_string();
    assert!(
        e.contains("bomb.fmu") && e.contains("resources/zeros.bin"),
        "{e}"
    );
}

/// Set the uncompressed size every header of `archive` declares to
/// `size` (local headers at offset 22, central directory at 24).
fn lie_about_sizes(archive: &Path, size: u32) {
    let mut bytes = std::fs::read(archive).unwrap();
    let mut patched = 0;
    for i in 0..bytes.len().saturating_sub(30) {
        let at = match &bytes[i..i + 4] {
            [0x50, 0x4b, 0x03, 0x04] => i + 22,
            [0x50, 0x4b, 0x01, 0x02] => i + 24,
            _ => continue,
        };
        bytes[at..at + 4].copy_from_slice(&size.to_le_bytes());
        patched += 1;
    }
    assert_eq!(patched, 2, "one local and one central header");
    std::fs::write(archive, bytes).unwrap();
}

#[test]
fn an_entry_that_holds_more_than_it_declares_is_refused() {
    // declares 1000 B, holds 8 MiB (deflated to a few KiB): the limits
    // count the bytes written, so the lie stops the unpacking at 1001
    let zeros = vec![0u8; 8 << 20];
    let fmu = raw_zip("liar.fmu", &[("resources/zeros.bin", &zeros)], &[]);
    lie_about_sizes(&fmu, 1000);
    let e = extract_fmu(&fmu, &ExtractLimits::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("liar.fmu") && e.contains("resources/zeros.bin"),
        "{e}"
    );
    assert!(e.contains("more than the 1000 bytes it declares"), "{e}");
}

#[test]
fn archives_unpack_once_into_the_content_addressed_cache() {
    let cache = scratch().join("cache");
    let fmu = &built().oscillator_fmu;
    let limits = ExtractLimits::default();
    let a = master::fmu::cache::unpacked(fmu, &cache, &limits).unwrap();
    let b = master::fmu::cache::unpacked(fmu, &cache, &limits).unwrap();
    assert_eq!(a, b);
    assert!(a.join("modelDescription.xml").is_file());
    // a copy under another name is the same content, the same entry
    let copy = scratch().join("copy of Oscillator.fmu");
    std::fs::copy(fmu, &copy).unwrap();
    assert_eq!(
        master::fmu::cache::unpacked(&copy, &cache, &limits).unwrap(),
        a
    );
    // nothing but the one entry: no half-unpacked folder is left
    let names: Vec<String> = std::fs::read_dir(&cache)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
    assert_eq!(names[0].len(), 64, "a SHA-256 in hex: {names:?}");
}

// ---- info -----------------------------------------------------------------

#[test]
fn info_lists_capabilities_and_variables() {
    for path in [&built().oscillator_dir, &built().oscillator_fmu] {
        let text = info_text(path).unwrap();
        assert!(text.contains("model name:     Oscillator"), "{text}");
        assert!(
            text.contains("{5d4c8a61-0e5b-4c8e-9a57-0b5d0c1f7a01}"),
            "{text}"
        );
        assert!(
            text.contains("canGetAndSetFMUstate                    true"),
            "{text}"
        );
        assert!(
            text.contains("providesDirectionalDerivative           false"),
            "{text}"
        );
        assert!(
            text.contains("loads; all 34 FMI 2.0 functions found"),
            "{text}"
        );
        assert!(text.contains("10 variables:"), "{text}");
        let row = text
            .lines()
            .find(|l| l.starts_with("x0 "))
            .unwrap_or_else(|| panic!("no x0 row in\n{text}"));
        let cells: Vec<&str> = row.split_whitespace().collect();
        assert_eq!(
            cells,
            [
                "x0",
                "3",
                "Real",
                "parameter",
                "fixed",
                "exact",
                "1",
                "m",
                "initial",
                "position"
            ]
        );
        let header = text.lines().find(|l| l.starts_with("name ")).unwrap();
        assert!(header.contains("causality") && header.ends_with("description"));
    }
    let dir = make_folder(
        "info-no-dostep",
        "oscillator",
        "Oscillator",
        &["OMIT_DOSTEP"],
        |x| x,
    );
    let text = info_text(&dir).unwrap();
    assert!(
        text.contains("does not load") && text.contains("fmi2DoStep"),
        "{text}"
    );
    let text = info_text(&built().counter_fmu).unwrap();
    assert!(
        text.contains("label") && text.contains("\"counter\""),
        "{text}"
    );
}

#[test]
fn tolerates_what_other_exporters_write() {
    // Elements this master does not use but other tools write: a
    // ModelExchange part, SourceFiles, TypeDefinitions, DisplayUnits,
    // VendorAnnotations, per-variable Annotations, dependenciesKind, and an
    // ISO-8859-1 document with a non-ASCII character.
    let dir = make_folder("foreign", "oscillator", "Oscillator", &[], |x| {
        x.replace("encoding=\"UTF-8\"", "encoding=\"ISO-8859-1\"")
            .replace(
                "  <CoSimulation",
                "  <ModelExchange modelIdentifier=\"Oscillator\">\n    \
                 <SourceFiles><File name=\"oscillator.c\"/></SourceFiles>\n  </ModelExchange>\n  \
                 <CoSimulation",
            )
            .replace(
                "canSerializeFMUstate=\"true\"/>",
                "canSerializeFMUstate=\"true\">\n    \
                 <SourceFiles><File name=\"oscillator.c\"/></SourceFiles>\n  </CoSimulation>",
            )
            .replace(
                "<Unit name=\"m\"><BaseUnit m=\"1\"/></Unit>",
                "<Unit name=\"m\"><BaseUnit m=\"1\"/><DisplayUnit name=\"mm\" factor=\"1000\"/></Unit>",
            )
            .replace(
                "  <LogCategories>",
                "  <TypeDefinitions>\n    <SimpleType name=\"Position\"><Real quantity=\"Position\" \
                 unit=\"m\"/></SimpleType>\n  </TypeDefinitions>\n  <LogCategories>",
            )
            .replace(
                "  <ModelVariables>",
                "  <VendorAnnotations><Tool name=\"other\"><x y=\"z\"/></Tool></VendorAnnotations>\n  \
                 <ModelVariables>",
            )
            .replace(
                "<Real unit=\"m\"/></ScalarVariable>",
                "<Real declaredType=\"Position\" unit=\"m\" reinit=\"false\"/>\
                 <Annotations><Tool name=\"other\"><Plot on=\"true\"/></Tool></Annotations></ScalarVariable>",
            )
            .replace("dependencies=\"7\"/>", "dependencies=\"7\" dependenciesKind=\"fixed\"/>")
            .replace("description=\"position\"", "description=\"Position (L\u{e4}nge)\"")
    });
    // Re-encode as Latin-1, as the declaration now says.
    let md_path = dir.join("modelDescription.xml");
    let text = std::fs::read_to_string(&md_path).unwrap();
    assert!(text.contains("<Annotations>") && text.contains("ISO-8859-1"));
    let latin1: Vec<u8> = text
        .chars()
        .map(|c| u8::try_from(c as u32).unwrap())
        .collect();
    std::fs::write(&md_path, latin1).unwrap();

    let fmu = Fmu::open(&dir).unwrap();
    let x = fmu.model_description().variable("x").unwrap();
    assert_eq!(x.description.as_deref(), Some("Position (L\u{e4}nge)"));
    assert_eq!(x.value_reference, X);
    let p = [1.0, 4.0, 0.4, 0.5, 1.0, 0.3];
    let mut s = start_oscillator(&fmu, "foreign", p);
    assert!(run_against_analytic(&mut s, p, 0.01, 100) < TOL);
}

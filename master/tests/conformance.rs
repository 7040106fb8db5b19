//! FMI 2.0 conformance of the master (issue 11): the cases where it used
//! to depart from the standard or from fmpy / libcosim, each on a C
//! fixture of tests/fixtures built like the Reference FMUs it stands for:
//!
//! - `stair` (Reference Stair): ends the simulation with fmi2Discard and
//!   fmi2Terminated;
//! - `ball` (Reference BouncingBall without the floor): outputs with
//!   initial="exact", units on <TypeDefinitions>, an exact free fall at any
//!   step size;
//! - `passthrough` (Reference Feedthrough): outputs that follow their
//!   inputs directly, for chains and loops of connections, and Integer /
//!   Boolean inputs for the type checks.
//!
//! Expected values come from the fixtures' equations, not from the
//! master's output. tests/python/test_conformance.py runs fmpy on the same
//! fixtures.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;

mod cfmu;

/// Standard gravity of the ball fixture, m/s^2.
const G: f64 = 9.81;

/// The fixture `model` as a .fmu archive (`variant` names a build with an
/// edited modelDescription).
fn fmu(model: &str, variant: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let ident = match model {
        "stair" => "Stair",
        "ball" => "Ball",
        _ => "Passthrough",
    };
    let dir = cfmu::make_folder(&format!("{model}{variant}"), model, ident, &[], edit);
    cfmu::zip_folder(&dir)
}

fn stair() -> &'static Path {
    static F: OnceLock<PathBuf> = OnceLock::new();
    F.get_or_init(|| fmu("stair", "", |x| x))
}

fn ball() -> &'static Path {
    static F: OnceLock<PathBuf> = OnceLock::new();
    F.get_or_init(|| fmu("ball", "", |x| x))
}

fn passthrough() -> &'static Path {
    static F: OnceLock<PathBuf> = OnceLock::new();
    F.get_or_init(|| fmu("passthrough", "", |x| x))
}

/// A scratch folder of one test.
fn scratch(name: &str) -> PathBuf {
    let d = cfmu::scratch().join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `dir/layout.xml` with this body (elements, connections, signals, run).
fn layout(dir: &Path, body: &str) -> PathBuf {
    let path = dir.join("layout.xml");
    std::fs::write(
        &path,
        format!("<layout name=\"conformance\">\n{body}\n</layout>\n"),
    )
    .unwrap();
    path
}

fn master(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_master"))
        .args(args)
        .env("MASTER_FMU_CACHE", cfmu::scratch().join("fmu-cache"))
        .stdin(Stdio::null())
        .output()
        .expect("run master")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// `master run LAYOUT --out dir/out.csv ARGS`: exit code, stderr, CSV.
fn run(dir: &Path, layout: &Path, args: &[&str]) -> (Option<i32>, String, Csv) {
    let out = dir.join("out.csv");
    let mut all = vec![
        "run",
        layout.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    all.extend_from_slice(args);
    let o = master(&all);
    let csv = Csv::read(&out);
    (o.status.code(), text(&o.stderr), csv)
}

/// A results CSV: header and rows.
struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Csv {
    fn read(path: &Path) -> Csv {
        let body = std::fs::read_to_string(path).unwrap_or_default();
        let mut lines = body.lines();
        let header = lines
            .next()
            .unwrap_or_default()
            .split(',')
            .map(str::to_string)
            .collect();
        let rows = lines
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        Csv { header, rows }
    }

    fn col(&self, name: &str) -> Vec<f64> {
        let i = self
            .header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header));
        self.rows.iter().map(|r| r[i]).collect()
    }

    fn last(&self, name: &str) -> f64 {
        *self.col(name).last().expect("a row")
    }
}

/// The ball's height at `t` from h0, v0 under gravity alone.
fn fall(h0: f64, v0: f64, t: f64) -> f64 {
    h0 + v0 * t - 0.5 * G * t * t
}

// ---------------------------------------------------------------- item 1

#[test]
fn a_stop_request_ends_the_run_at_the_time_reached_with_its_row() {
    // in process and hosted in a child process (--isolate: the step's
    // reply comes with the next getter, and the host asks the FMU)
    for (mode, args) in [("in-process", &[][..]), ("isolated", &["--isolate"][..])] {
        let dir = scratch(&format!("stop-request-{mode}"));
        let l = layout(
            &dir,
            &format!(
                r#"<element name="st" fmu="{}"/>
<run stop="2" step="0.1"><record every="1"/></run>"#,
                stair().display()
            ),
        );
        let (code, stderr, csv) = run(&dir, &l, args);
        // fmpy: exit 0, the last sample at fmi2LastSuccessfulTime
        assert_eq!(code, Some(0), "{mode}: {stderr}");
        let t = csv.col("time");
        // steps to 0.1 .. 1.2 complete; the one from 1.2 stops at t_end = 1.25
        assert_eq!(t.len(), 14, "{mode}: rows 0, 0.1, ..., 1.2 and 1.25: {t:?}");
        assert_eq!(csv.last("time"), 1.25, "{mode}");
        assert_eq!(
            csv.last("st.t"),
            1.25,
            "{mode}: the FMU's own time in that row"
        );
        assert_eq!(csv.last("st.counter"), 12.0, "{mode}: 12 whole steps");
        assert!(
            stderr.contains("stopped     at t = 1.25 s by element 'st'"),
            "{mode}: {stderr}"
        );
        assert!(!stderr.contains("failed"), "{mode}: {stderr}");
    }
}

#[test]
fn a_stop_request_ends_a_coupled_run_and_terminates_every_element() {
    // the stair beside the ball, in both algorithms: the run ends with the
    // stair's request; the ball finished the macro step it was in (from
    // 1.2 to 1.3), and is terminated too (exit 0: no call failed)
    for alg in ["jacobi", "gauss-seidel"] {
        let dir = scratch(&format!("stop-coupled-{alg}"));
        let l = layout(
            &dir,
            &format!(
                r#"<element name="b" fmu="{}"/>
<element name="st" fmu="{}"/>
<run stop="2" step="0.1" algorithm="{alg}"><record every="1"/></run>"#,
                ball().display(),
                stair().display()
            ),
        );
        let (code, stderr, csv) = run(&dir, &l, &[]);
        assert_eq!(code, Some(0), "{alg}: {stderr}");
        assert_eq!(csv.last("time"), 1.25, "{alg}");
        assert_eq!(csv.last("st.counter"), 12.0, "{alg}");
        // 13 steps of 0.1 s of exact free fall (rounding of 13 updates)
        let h = csv.last("b.h");
        assert!((h - fall(1.0, 0.0, 1.3)).abs() < 1e-12, "{alg}: {h}");
        assert!(stderr.contains("by element 'st'"), "{alg}: {stderr}");
    }
}

// ---------------------------------------------------------------- item 2

#[test]
fn units_on_type_definitions_are_the_variables_units() {
    let o = master(&["info", ball().to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let info = text(&o.stdout);
    let line = |name: &str| {
        info.lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no line for {name} in\n{info}"))
            .to_string()
    };
    assert!(line("h").split_whitespace().any(|w| w == "m"), "{info}");
    assert!(line("a_ext").contains("m/s2"), "{info}");
    assert!(line("g").contains("m/s2"), "{info}");

    // a signal in the input's unit is accepted, in another refused
    let dir = scratch("typedef-units");
    let with_unit = |unit: &str| {
        layout(
            &dir,
            &format!(
                r#"<element name="b" fmu="{}"/>
<signal to="b.a_ext" value="1" unit="{unit}"/>
<run stop="1" step="0.01"/>"#,
                ball().display()
            ),
        )
    };
    let l = with_unit("m/s2");
    let o = master(&["check", l.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let l = with_unit("m");
    let o = master(&["check", l.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let e = text(&o.stderr);
    assert!(
        e.contains("unit mismatch: the signal is in 'm', the input in 'm/s2'"),
        "{e}"
    );
}

// ---------------------------------------------------------------- item 3

#[test]
fn start_values_of_initial_exact_variables_are_set() {
    let dir = scratch("initial-exact");
    let l = layout(
        &dir,
        &format!(
            r#"<element name="b" fmu="{}"><param name="h" value="5"/><param name="v" value="2"/></element>
<run stop="1" step="0.01"><record every="10"/></run>"#,
            ball().display()
        ),
    );
    let (code, stderr, csv) = run(&dir, &l, &[]);
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(csv.col("b.h")[0], 5.0, "the start value set before init");
    // exact kinematics per step; 100 steps of rounding
    let h = csv.last("b.h");
    assert!((h - fall(5.0, 2.0, 1.0)).abs() < 1e-12, "{h}");

    // a calculated output cannot be set: named
    let l = layout(
        &dir,
        &format!(
            r#"<element name="b" fmu="{}"><param name="steps" value="3"/></element>
<run stop="1" step="0.01"/>"#,
            ball().display()
        ),
    );
    let o = master(&["check", l.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let e = text(&o.stderr);
    assert!(
        e.contains("variable 'steps'") && e.contains("initial=\"calculated\""),
        "{e}"
    );
}

// ---------------------------------------------------------------- item 4

fn chain(dir: &Path, extra: &str) -> PathBuf {
    let p = passthrough().display();
    layout(
        dir,
        &format!(
            r#"<element name="a" fmu="{p}"><param name="offset" value="2"/></element>
<element name="b" fmu="{p}"><param name="offset" value="1"/></element>
<element name="c" fmu="{p}"><param name="offset" value="1"/></element>
<connect from="a.y" to="b.u"/>
<connect from="b.y" to="c.u"/>
{extra}
<run stop="0.05" step="0.01"><record variables="a.y b.y c.y" every="1"/></run>"#
        ),
    )
}

#[test]
fn initialization_passes_values_through_a_chain_of_connections() {
    // y = u + offset: a.y = 2, b.y = 2 + 1, c.y = 3 + 1 from t = 0 on (a
    // single pass leaves c.y = 1 in row 0, libcosim has 4)
    for alg in ["jacobi", "gauss-seidel"] {
        let dir = scratch(&format!("chain-{alg}"));
        let l = chain(&dir, "");
        let (code, stderr, csv) = run(&dir, &l, &["--algorithm", alg]);
        assert_eq!(code, Some(0), "{stderr}");
        assert_eq!(csv.rows.len(), 6);
        for (name, v) in [("a.y", 2.0), ("b.y", 3.0), ("c.y", 4.0)] {
            assert!(
                csv.col(name).iter().all(|&x| x == v),
                "{alg} {name}: {:?}",
                csv.col(name)
            );
        }
    }
}

#[test]
fn a_loop_of_connections_without_direct_feedthrough_is_no_algebraic_loop() {
    // b.n_out depends on b.n only (ModelStructure), not on b.u: the loop
    // a.y -> b.u, b.n_out -> a.n has no algebraic part; a chain has none
    let dir = scratch("no-algebraic-loop");
    let p = passthrough().display();
    let l = layout(
        &dir,
        &format!(
            r#"<element name="a" fmu="{p}"><param name="offset" value="1"/></element>
<element name="b" fmu="{p}"/>
<connect from="a.y" to="b.u"/>
<connect from="b.n_out" to="a.n"/>
<run stop="0.05" step="0.01"/>"#
        ),
    );
    let o = master(&["check", l.to_str().unwrap()]);
    assert!(o.status.success());
    assert!(
        !text(&o.stderr).contains("algebraic loop"),
        "{}",
        text(&o.stderr)
    );
    let (code, stderr, _) = run(&dir, &l, &[]);
    assert_eq!(code, Some(0), "{stderr}");
    let l = chain(&dir, "");
    let o = master(&["check", l.to_str().unwrap()]);
    assert!(
        !text(&o.stderr).contains("algebraic loop"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn an_algebraic_loop_in_initialization_is_named() {
    // a.y -> b.u and b.y -> a.u with offsets 1: y grows by 2 each pass,
    // the values never settle
    let dir = scratch("algebraic-loop");
    let p = passthrough().display();
    let l = layout(
        &dir,
        &format!(
            r#"<element name="a" fmu="{p}"><param name="offset" value="1"/></element>
<element name="b" fmu="{p}"><param name="offset" value="1"/></element>
<connect from="a.y" to="b.u"/>
<connect from="b.y" to="a.u"/>
<run stop="0.05" step="0.01"/>"#
        ),
    );
    // check names it beforehand, from the FMUs' ModelStructure (y
    // depends on u)
    let o = master(&["check", l.to_str().unwrap()]);
    assert!(o.status.success());
    let w = text(&o.stderr);
    assert!(
        w.contains("algebraic loop: the connections a.y -> b.u (line 4), b.y -> a.u (line 5)"),
        "{w}"
    );
    let (code, stderr, _) = run(&dir, &l, &[]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("algebraic loop in initialization"),
        "{stderr}"
    );
    assert!(stderr.contains("a.y -> b.u (line 4)"), "{stderr}");
    assert!(stderr.contains("b.y -> a.u (line 5)"), "{stderr}");
}

// ---------------------------------------------------------------- item 5

#[test]
fn a_stop_time_off_the_step_grid_is_reached_by_a_shorter_last_step() {
    let dir = scratch("last-step");
    let l = layout(
        &dir,
        &format!(
            r#"<element name="b" fmu="{}"/>
<run stop="1" step="0.4"><record every="1"/></run>"#,
            ball().display()
        ),
    );
    let (code, stderr, csv) = run(&dir, &l, &[]);
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(csv.col("time"), vec![0.0, 0.4, 0.8, 1.0]);
    assert!((csv.last("b.last_step") - 0.2).abs() < 1e-15);
    assert!((csv.last("b.h") - fall(1.0, 0.0, 1.0)).abs() < 1e-12);
    assert!(
        stderr.contains("shorter step"),
        "a warning says so: {stderr}"
    );

    // 333 steps of 3 ms and one of 1 ms: the run ends at 1 s, not 0.999 s
    let (code, stderr, csv) = run(&dir, &l, &["--step", "0.003"]);
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(csv.last("time"), 1.0);
    assert_eq!(csv.last("b.steps"), 334.0);
    assert!((csv.last("b.last_step") - 0.001).abs() < 1e-12);
    assert!((csv.last("b.h") - fall(1.0, 0.0, 1.0)).abs() < 1e-12);
}

#[test]
fn a_stop_time_off_the_grid_is_refused_for_an_fmu_of_fixed_steps() {
    let fixed = fmu("ball", "-fixed", |x| {
        x.replace(
            "canHandleVariableCommunicationStepSize=\"true\"",
            "canHandleVariableCommunicationStepSize=\"false\"",
        )
    });
    let dir = scratch("fixed-step");
    let l = layout(
        &dir,
        &format!(
            r#"<element name="fixed" fmu="{}"/>
<run stop="1" step="0.4"/>"#,
            fixed.display()
        ),
    );
    let o = master(&["check", l.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let e = text(&o.stderr);
    assert!(e.contains("element 'fixed'"), "{e}");
    assert!(e.contains("canHandleVariableCommunicationStepSize"), "{e}");
    assert!(e.contains("choose stop = 0.8 or 1.2 s"), "{e}");
    // on the grid it runs
    let (code, stderr, csv) = run(&dir, &l, &["--stop", "1.2"]);
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(csv.last("time"), 1.2);
}

#[test]
fn a_record_interval_off_the_step_grid_is_refused() {
    let dir = scratch("record-grid");
    let l = layout(
        &dir,
        &format!(
            r#"<element name="b" fmu="{}"/>
<run stop="1" step="0.007"><record interval="0.01"/></run>"#,
            ball().display()
        ),
    );
    let o = master(&["check", l.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let e = text(&o.stderr);
    assert!(
        e.contains("record interval 0.01 s is not a whole number of macro steps of 0.007 s"),
        "{e}"
    );
    assert!(e.contains("every=\"1\""), "{e}");
}

// ---------------------------------------------------------------- item 6

/// The milliseconds of a summary line `label  12.34 ms (..`.
fn summary_ms(stderr: &str, label: &str) -> f64 {
    let line = stderr
        .lines()
        .find(|l| l.starts_with(label))
        .unwrap_or_else(|| panic!("no '{label}' line in\n{stderr}"));
    let rest = line[label.len()..].trim_start();
    let (value, unit) = rest.split_once(' ').unwrap();
    let v: f64 = value.parse().unwrap();
    if unit.starts_with("ms") { v } else { v * 1e3 }
}

#[test]
fn time_inside_get_and_set_is_booked_to_the_fmus_not_the_master() {
    // fmi2GetReal of y spins 2 ms: recorded every step and read as a
    // connection source, 40 steps hold at least 40 such reads (a lower
    // bound: a busy machine only makes the calls longer); the steps' split
    // is timed on one step in 32, from the 17th
    let dir = scratch("get-set-time");
    let p = passthrough().display();
    let l = layout(
        &dir,
        &format!(
            r#"<element name="a" fmu="{p}"><param name="get_delay" value="0.002"/></element>
<element name="b" fmu="{p}"/>
<connect from="a.y" to="b.u"/>
<run stop="0.04" step="0.001"><record variables="a.y" every="1"/></run>"#
        ),
    );
    let (code, stderr, _) = run(&dir, &l, &[]);
    assert_eq!(code, Some(0), "{stderr}");
    let getset = summary_ms(&stderr, "fmu get/set");
    assert!(getset >= 80.0, "{getset} ms\n{stderr}");
    let master = summary_ms(&stderr, "master");
    assert!(master < getset, "master {master} ms vs get/set {getset} ms");
}

#[test]
fn log_streams_fmu_messages_to_stderr_within_a_byte_bound() {
    let dir = scratch("log");
    let body = |burst: u32| {
        format!(
            r#"<element name="b" fmu="{}"><param name="log_burst" value="{burst}"/></element>
<run stop="0.04" step="0.01"/>"#,
            ball().display()
        )
    };
    let l = layout(&dir, &body(0));
    let (code, stderr, _) = run(&dir, &l, &["--log"]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(
        stderr.contains("log b: [fmi2OK] [logAll] step 1 to t = 0.010000: h = 0.999510"),
        "{stderr}"
    );
    assert!(stderr.contains("step 4 to t = 0.040000"), "{stderr}");
    // without --log, nothing of it
    let (_, quiet, _) = run(&dir, &l, &[]);
    assert!(!quiet.contains("log b:"), "{quiet}");

    // 4 steps of 6000 messages of 1000 characters (24 MB): at most 16 MiB
    // reach stderr, and a note says how many did not
    let l = layout(&dir, &body(6000));
    let (code, stderr, _) = run(&dir, &l, &["--log", "--quiet"]);
    assert_eq!(code, Some(0));
    let limit = master::fmu::LOG_STREAM_BYTES as usize;
    assert!(stderr.len() <= limit + 1000, "{} bytes", stderr.len());
    assert!(stderr.len() > limit - 2000, "{} bytes", stderr.len());
    let note = stderr.lines().last().unwrap_or_default();
    assert!(note.contains("FMU log messages not shown"), "{note}");
}

#[test]
fn bench_without_recording_says_so() {
    let dir = scratch("bench-no-record");
    let l = layout(
        &dir,
        &format!(
            r#"<element name="b" fmu="{}"/>
<run stop="1" step="0.01"/>"#,
            ball().display()
        ),
    );
    let o = master(&[
        "bench",
        l.to_str().unwrap(),
        "--serial",
        "--no-record",
        "--stop",
        "0.1",
        "--step",
        "0.01",
    ]);
    let out = text(&o.stdout);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        out.contains("recorded          nothing (--no-record)"),
        "{out}"
    );
    // the floors of a serial bench: two figures in us, whatever they are
    let line = out
        .lines()
        .find(|l| l.starts_with("at best "))
        .unwrap_or_else(|| panic!("no floor line:\n{out}"));
    let figures: Vec<f64> = line
        .split(" us ")
        .filter_map(|part| part.rsplit(' ').next()?.parse().ok())
        .collect();
    assert_eq!(figures.len(), 2, "{line}");
    assert!(figures.iter().all(|f| f.is_finite() && *f >= 0.0), "{line}");
}

/// `bench --chains` runs its tables end to end (what it prints, not how
/// fast: no test times anything): with the CPUs free, first what two
/// threads get, then a row per chain size; pinned, one CPU.
#[test]
fn bench_chains_prints_its_tables() {
    let o = master(&[
        "bench",
        "--chains",
        "--chain-steps",
        "20",
        "--repeat",
        "1",
        "--only",
        "free,pinned",
    ]);
    let out = text(&o.stdout);
    assert!(o.status.success(), "{}\n{out}", text(&o.stderr));
    assert!(out.contains("chains, CPUs free"), "{out}");
    if std::thread::available_parallelism().map_or(1, |n| n.get()) > 1 {
        let line = out
            .lines()
            .find(|l| l.starts_with("two threads now:"))
            .unwrap_or_else(|| panic!("no line on what two threads get:\n{out}"));
        assert!(
            line.contains("gains at most") && line.contains("round trip"),
            "{line}"
        );
    }
    // a row per size in each table: N, then serial, governed and every
    // step's us per step, all positive
    for n in ["2", "4", "8", "16"] {
        let rows: Vec<&str> = out
            .lines()
            .filter(|l| l.split_whitespace().next() == Some(n))
            .collect();
        assert!(!rows.is_empty(), "no row for N = {n}:\n{out}");
        for row in rows {
            let numbers: Vec<f64> = row
                .split_whitespace()
                .filter_map(|w| w.parse().ok())
                .collect();
            assert!(
                numbers.len() >= 6 && numbers[1..].iter().all(|&x| x > 0.0),
                "{row}"
            );
        }
    }
    if !out.contains("pinned: not measured") {
        assert!(
            out.contains("pinned to one CPU (taskset): 1 CPU(s)"),
            "{out}"
        );
    }
}

// ---------------------------------------------------------------- item 7

#[test]
fn signal_values_must_be_of_the_inputs_type() {
    let dir = scratch("signal-types");
    let p = passthrough().display();
    let check = |signal: &str| {
        let l = layout(
            &dir,
            &format!(
                r#"<element name="a" fmu="{p}"/>
{signal}
<run stop="1" step="0.01"/>"#
            ),
        );
        let o = master(&["check", l.to_str().unwrap()]);
        (o.status.code(), text(&o.stderr))
    };
    for (signal, message) in [
        (
            r#"<signal to="a.u" value="true"/>"#,
            "value=\"true\" is a Boolean value; the input is Real",
        ),
        (
            r#"<signal to="a.flag" value="0.5"/>"#,
            "the value 0.5 is not a Boolean",
        ),
        (
            r#"<signal to="a.flag" kind="ramp" t0="0" t1="1" v1="1"/>"#,
            "a ramp signal cannot drive a Boolean",
        ),
        (
            r#"<signal to="a.n" kind="step" t0="0.5" v1="1.5"/>"#,
            "the value 1.5 is not an Integer",
        ),
        (
            r#"<signal to="a.n" value="false"/>"#,
            "value=\"false\" is a Boolean value; the input is Integer",
        ),
    ] {
        let (code, e) = check(signal);
        assert_eq!(code, Some(2), "{signal}: {e}");
        assert!(e.contains(message), "{signal}: {e}");
        assert!(e.contains("layout.xml:3:"), "{signal}: line 3: {e}");
    }
    for ok in [
        r#"<signal to="a.flag" kind="step" t0="0.5" v1="true"/>"#,
        r#"<signal to="a.flag" value="1"/>"#,
        r#"<signal to="a.n" value="3"/>"#,
        r#"<signal to="a.u" value="0.5"/>"#,
    ] {
        let (code, e) = check(ok);
        assert_eq!(code, Some(0), "{ok}: {e}");
    }
}

#[test]
fn duplicate_names_and_conflicting_aliases_in_a_model_description_are_errors() {
    let twice = fmu("passthrough", "-twice", |x| {
        x.replace("name=\"n_out\"", "name=\"n\"")
    });
    let alias = fmu("passthrough", "-alias", |x| {
        // offset onto u's value reference: both give a start value
        x.replace(
            "name=\"offset\" valueReference=\"2\"",
            "name=\"offset\" valueReference=\"0\"",
        )
    });
    for (f, message) in [
        (&twice, "two variables are named 'n' (variables 4 and 5"),
        (
            &alias,
            "variables 'u' and 'offset' have the same Real valueReference 0",
        ),
    ] {
        let o = master(&["info", f.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(1));
        let e = text(&o.stderr);
        assert!(e.contains(message), "{e}");
        assert!(e.contains(&f.display().to_string()), "names the file: {e}");
    }
}

#[test]
fn a_repeated_sweep_axis_is_an_error() {
    let dir = scratch("sweep-repeat");
    let l = chain(&dir, "");
    let out = dir.join("sweep");
    let o = master(&[
        "sweep",
        l.to_str().unwrap(),
        "--set",
        "a.offset=1,2",
        "--set",
        "a.offset=3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = text(&o.stderr);
    assert!(
        e.contains("--set a.offset repeats --set a.offset: both set a.offset"),
        "{e}"
    );
}

/// The rows of a run, in memory.
#[derive(Default)]
struct Rows {
    names: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl master::observe::Observer for Rows {
    fn start(&mut self, names: &[String]) -> std::io::Result<()> {
        self.names = names.to_vec();
        Ok(())
    }
    fn sample(&mut self, t: f64, row: &[f64]) -> std::io::Result<()> {
        self.rows
            .push(std::iter::once(t).chain(row.iter().copied()).collect());
        Ok(())
    }
    fn finish(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn a_stop_request_ends_a_run_of_parallel_steps() {
    // the stair between two balls, every Jacobi step on the worker pool
    // where the machine has a second CPU (the stair's range on a worker or
    // on the main thread): the same end as serially, at the time the stair
    // reached, the stair's request named; recording every step, and every
    // 3rd, where the request comes in a run of parallel steps whose next
    // step is already allowed (no lane may take it)
    use master::coupling::ParallelPolicy;
    use master::execution::{Execution, RunOptions};
    use master::import::FmuSet;
    let dir = scratch("stop-parallel");
    let l = |every: u32| {
        layout(
            &dir,
            &format!(
                r#"<element name="b1" fmu="{ball}"/>
<element name="st" fmu="{stair}"/>
<element name="b2" fmu="{ball}"/>
<run stop="2" step="0.1" algorithm="jacobi" parallel="true"><record every="{every}"/></run>"#,
                ball = ball().display(),
                stair = stair().display()
            ),
        )
    };
    for (policy, every) in [
        (ParallelPolicy::Always, 1),
        (ParallelPolicy::Governed, 1),
        (ParallelPolicy::Always, 3),
    ] {
        let l = l(every);
        let mut fmus = FmuSet::default();
        let resolved = fmus.load(&l, |_| {}).unwrap_or_else(|e| panic!("{e}"));
        let slaves = fmus.instantiate(&resolved, false).unwrap();
        let mut exec = Execution::new(resolved, slaves, &[]);
        exec.set_parallel_policy(policy);
        let mut rows = Rows::default();
        let summary = {
            let mut observers: Vec<&mut dyn master::observe::Observer> = vec![&mut rows];
            exec.run(&mut observers, &RunOptions::default())
                .unwrap_or_else(|e| panic!("{policy:?}: {e}"))
        };
        let stopped = summary.stopped_by.expect("the stair's request");
        assert_eq!(stopped.element, "st", "{policy:?}");
        assert_eq!(stopped.time, 1.25, "{policy:?}");
        let last = rows.rows.last().unwrap();
        assert_eq!(
            last[0], 1.25,
            "{policy:?}: the last row at the time reached"
        );
        let counter = 1 + rows.names.iter().position(|n| n == "st.counter").unwrap();
        assert_eq!(last[counter], 12.0, "{policy:?}: 12 whole steps");
    }
}

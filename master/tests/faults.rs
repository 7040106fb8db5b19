//! No fault loses a result: the master binary (built from these sources)
//! against an FMU that misbehaves on command (tests/fixtures/faulty:
//! segfault, abort, exit, hang, garbage, log flood, in any call) and
//! against the operating system's events (signals, a file size limit,
//! closed pipes, two runs on one file).
//!
//! Each case runs `master` as a child process with a deadline (every
//! command here ends in seconds; one that does not is killed and the test
//! fails, so nothing can hang the suite). What is checked each time: the
//! exit status, a message that names the element, the fmi2 call and the
//! simulated time, and a results CSV whose every row is whole and whose
//! last row is the time the message says.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

mod cfmu;

/// The faulty FMU, as an unpacked folder and as a .fmu archive.
fn faulty() -> &'static (PathBuf, PathBuf) {
    static F: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    F.get_or_init(|| {
        let dir = cfmu::make_folder("Faulty", "faulty", "Faulty", &[], |x| x);
        let fmu = cfmu::zip_folder(&dir);
        (dir, fmu)
    })
}

/// A scratch folder of one test.
fn scratch(name: &str) -> PathBuf {
    let d = cfmu::scratch().join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Fault codes of tests/fixtures/faulty/faulty.c.
mod fault {
    pub const SEGFAULT: i32 = 1;
    pub const ABORT: i32 = 2;
    pub const EXIT: i32 = 3;
    pub const HANG: i32 = 4;
    pub const GARBAGE: i32 = 5;
    pub const LOG_FLOOD: i32 = 6;
    pub const LOG_PERCENT_N: i32 = 7;
    pub const SIGFPE: i32 = 8;
    pub const BAD_STATUS: i32 = 10;
    pub const STACK_OVERFLOW: i32 = 11;
    pub const SLOW: i32 = 12;
}
/// The call a fault happens in (faulty.c's `call`).
mod call {
    pub const DO_STEP: i32 = 0;
    pub const TERMINATE: i32 = 1;
    pub const EXIT_INIT: i32 = 2;
    pub const GET_REAL: i32 = 3;
}

/// A layout with one faulty element `bad` (and `extra` elements' XML),
/// recording `bad.x` every 1 ms step.
fn layout(dir: &Path, fault: i32, call: i32, at: f64, stop: f64, extra: &str) -> PathBuf {
    layout_of(&faulty().1, dir, fault, call, at, stop, extra)
}

/// [`layout`] with the FMU at `fmu` (archive or folder).
fn layout_of(
    fmu: &Path,
    dir: &Path,
    fault: i32,
    call: i32,
    at: f64,
    stop: f64,
    extra: &str,
) -> PathBuf {
    let text = format!(
        r#"<layout name="faulty">
  <element name="good" fmu="{fmu}"/>
  <element name="bad" fmu="{fmu}">
    <param name="fault" value="{fault}"/><param name="call" value="{call}"/><param name="at" value="{at}"/>
  </element>{extra}
  <run stop="{stop}" step="0.001"><record variables="good.x bad.x" every="1"/></run>
</layout>"#,
        fmu = fmu.display()
    );
    let path = dir.join("layout.xml");
    std::fs::write(&path, text).unwrap();
    path
}

fn master() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_master"));
    c.env("MASTER_FMU_CACHE", cfmu::scratch().join("fmu-cache"))
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    c
}

struct Ended {
    /// Exit status (None: killed by a signal).
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

/// Wait for `child`, killing it (and failing) after `limit`.
fn wait(mut child: Child, limit: Duration) -> Ended {
    let started = Instant::now();
    fn reader(pipe: Option<impl Read + Send + 'static>) -> std::thread::JoinHandle<String> {
        std::thread::spawn(move || {
            let mut s = String::new();
            if let Some(mut p) = pipe {
                let _ = p.read_to_string(&mut s);
            }
            s
        })
    }
    let readers = (reader(child.stdout.take()), reader(child.stderr.take()));
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("master did not end within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    Ended {
        code: status.code(),
        stdout: readers.0.join().unwrap(),
        stderr: readers.1.join().unwrap(),
    }
}

fn run(args: &[&str]) -> Ended {
    run_writing(None, args)
}

/// The two ways the CSV is written (`MASTER_CSV_THREAD`): in the run's
/// thread, and formatted on a writer thread of its own (what a run with a
/// CPU to spare does). Every case that checks that no row is lost runs
/// with both: a writer thread's queue holds rows a block does not yet.
const CSV_WRITERS: [&str; 2] = ["0", "1"];

/// `run` with the CSV written as `csv_thread` says (`None`: as the
/// machine decides).
fn run_writing(csv_thread: Option<&str>, args: &[&str]) -> Ended {
    let mut c = master();
    if let Some(w) = csv_thread {
        c.env("MASTER_CSV_THREAD", w);
    }
    wait(c.args(args).spawn().unwrap(), Duration::from_secs(60))
}

/// The CSV's rows: every one whole (a number per column); returns the
/// times.
fn rows(csv: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(csv).unwrap();
    assert!(text.is_empty() || text.ends_with('\n'), "cut row: {text:?}");
    let mut lines = text.lines();
    let header = lines.next().expect("a header");
    let width = header.split(',').count();
    lines
        .map(|l| {
            let f: Vec<f64> = l
                .split(',')
                .map(|x| x.parse().unwrap_or_else(|_| panic!("bad row {l:?}")))
                .collect();
            assert_eq!(f.len(), width, "row {l:?}");
            f[0]
        })
        .collect()
}

fn run_faulty(name: &str, fault: i32, call: i32, at: f64, more: &[&str]) -> (Ended, PathBuf) {
    run_faulty_writing(None, name, fault, call, at, more)
}

fn run_faulty_writing(
    csv_thread: Option<&str>,
    name: &str,
    fault: i32,
    call: i32,
    at: f64,
    more: &[&str],
) -> (Ended, PathBuf) {
    let name = format!("{name}-csv{}", csv_thread.unwrap_or("auto"));
    let dir = scratch(&name);
    let l = layout(&dir, fault, call, at, 0.1, "");
    let out = dir.join("r.csv");
    let mut args = vec![
        "run",
        l.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ];
    args.extend_from_slice(more);
    (run_writing(csv_thread, &args), out)
}

#[test]
fn crashes_inside_do_step_are_named_and_keep_every_row() {
    for (f, what) in [
        (fault::SEGFAULT, "SIGSEGV"),
        (fault::ABORT, "SIGABRT"),
        (fault::SIGFPE, "SIGFPE"),
        (fault::STACK_OVERFLOW, "SIGSEGV"),
    ] {
        for w in CSV_WRITERS {
            crash_keeps_every_row(f, what, w);
        }
    }
}

fn crash_keeps_every_row(f: i32, what: &str, w: &str) {
    let (e, out) = run_faulty_writing(Some(w), &format!("crash-{f}"), f, call::DO_STEP, 0.05, &[]);
    assert_eq!(e.code, Some(1), "fault {f}, writer {w}: {}", e.stderr);
    let expected = format!("element 'bad': fmi2DoStep crashed at t = 0.05 s: {what}");
    assert!(e.stderr.contains(&expected), "fault {f}: {}", e.stderr);
    let path = out.display().to_string();
    assert!(
        e.stderr
            .contains(&format!("the results up to t = 0.05 s are in {path}")),
        "{}",
        e.stderr
    );
    // the rows at 0, 1 ms, ..., 50 ms, all whole
    let t = rows(&out);
    assert_eq!(t.len(), 51, "fault {f}, writer {w}");
    assert_eq!(*t.last().unwrap(), 0.05);
}

#[test]
fn exit_inside_an_fmu_is_an_error_not_success() {
    for w in CSV_WRITERS {
        let (e, out) = run_faulty_writing(Some(w), "exit", fault::EXIT, call::DO_STEP, 0.02, &[]);
        assert_eq!(e.code, Some(1), "{}", e.stderr);
        assert!(
            e.stderr.contains(
                "element 'bad': fmi2DoStep ended the process (the FMU called exit()) at t = 0.02 s"
            ),
            "{}",
            e.stderr
        );
        assert_eq!(rows(&out).len(), 21, "writer {w}");
    }
}

#[test]
fn a_hang_is_caught_by_the_watchdog() {
    for (c, name, t, w) in [
        (call::DO_STEP, "fmi2DoStep", "0.03", "0"),
        (call::DO_STEP, "fmi2DoStep", "0.03", "1"),
        (call::TERMINATE, "fmi2Terminate", "0.1", "1"),
    ] {
        let (e, out) = run_faulty_writing(
            Some(w),
            &format!("hang-{c}"),
            fault::HANG,
            c,
            0.03,
            &["--call-timeout", "0.3"],
        );
        assert_eq!(e.code, Some(1), "{}", e.stderr);
        let expected =
            format!("element 'bad': {name} did not return within 0.3 s (the call time limit");
        assert!(e.stderr.contains(&expected), "{}", e.stderr);
        assert!(e.stderr.contains(&format!("at t = {t} s")), "{}", e.stderr);
        let n = rows(&out).len();
        assert_eq!(n, if c == call::DO_STEP { 31 } else { 101 }, "writer {w}");
    }
}

#[test]
fn faults_in_other_calls_name_the_call() {
    let (e, out) = run_faulty("init-crash", fault::SEGFAULT, call::EXIT_INIT, 0.0, &[]);
    assert_eq!(e.code, Some(1), "{}", e.stderr);
    assert!(
        e.stderr
            .contains("element 'bad': fmi2ExitInitializationMode crashed at t = 0 s"),
        "{}",
        e.stderr
    );
    // the header is there, and the message says it is all
    assert!(e.stderr.contains("holds the header only"), "{}", e.stderr);
    assert_eq!(rows(&out).len(), 0);
    assert!(
        std::fs::read_to_string(&out)
            .unwrap()
            .starts_with("time,good.x,bad.x\n")
    );

    let (e, _) = run_faulty("get-crash", fault::ABORT, call::GET_REAL, 0.04, &[]);
    assert_eq!(e.code, Some(1), "{}", e.stderr);
    assert!(
        e.stderr
            .contains("element 'bad': fmi2GetReal crashed at t = 0.04 s"),
        "{}",
        e.stderr
    );
    let (e, _) = run_faulty("term-crash", fault::SEGFAULT, call::TERMINATE, 0.0, &[]);
    assert!(
        e.stderr
            .contains("element 'bad': fmi2Terminate crashed at t = 0.1 s"),
        "{}",
        e.stderr
    );
}

#[test]
fn garbage_and_bad_statuses_are_errors() {
    let (e, out) = run_faulty("garbage", fault::GARBAGE, call::DO_STEP, 0.05, &[]);
    assert_eq!(e.code, Some(1), "{}", e.stderr);
    assert!(
        e.stderr
            .contains("at t = 0.051 s: element 'bad', variable 'x': the output is not finite"),
        "{}",
        e.stderr
    );
    assert_eq!(*rows(&out).last().unwrap(), 0.05);
    let (e, _) = run_faulty("status", fault::BAD_STATUS, call::DO_STEP, 0.05, &[]);
    assert_eq!(e.code, Some(1));
    assert!(
        e.stderr.contains(
            "at t = 0.05 s: bad: fmi2DoStep failed: returned 42, which is not an fmi2Status"
        ),
        "{}",
        e.stderr
    );
}

#[test]
fn a_log_flood_and_a_hostile_format_do_no_harm() {
    // 20 000 warnings of 200 bytes in each of 50 steps: kept in a bounded
    // log, the run goes on to its end
    let (e, out) = run_faulty("flood", fault::LOG_FLOOD, call::DO_STEP, 0.05, &[]);
    assert_eq!(e.code, Some(0), "{}", e.stderr);
    assert_eq!(rows(&out).len(), 101);
    // "%s%n" with no arguments: the logger shim passes it on unformatted
    let (e, out) = run_faulty("percent-n", fault::LOG_PERCENT_N, call::DO_STEP, 0.0, &[]);
    assert_eq!(e.code, Some(0), "{}", e.stderr);
    assert_eq!(rows(&out).len(), 101);
}

/// `master run LAYOUT --out OUT -q`, to spawn.
fn run_to(layout: &Path, out: &Path) -> Command {
    let mut c = master();
    c.arg("run").arg(layout).arg("--out").arg(out).arg("-q");
    c
}

/// Start a slow run (1 ms of sleep per step of `bad`), with `dir/tmp` as
/// its TMPDIR, and wait until its CSV has rows.
fn slow_run(dir: &Path, out: &Path) -> Child {
    let l = layout(dir, fault::SLOW, call::DO_STEP, 0.0, 100.0, "");
    let tmp = dir.join("tmp");
    std::fs::create_dir_all(&tmp).unwrap();
    let child = run_to(&l, out).env("TMPDIR", &tmp).spawn().unwrap();
    let started = Instant::now();
    while std::fs::read_to_string(out).map_or(0, |t| t.lines().count()) < 20 {
        assert!(started.elapsed() < Duration::from_secs(20), "no rows");
        std::thread::sleep(Duration::from_millis(10));
    }
    child
}

fn kill(child: &Child, signal: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok);
}

#[test]
fn stop_signals_end_the_run_at_a_macro_step_with_whole_files() {
    for (signal, code, name) in [
        ("TERM", 143, "SIGTERM"),
        ("HUP", 129, "SIGHUP"),
        ("INT", 130, "SIGINT"),
    ] {
        let dir = scratch(&format!("signal-{signal}"));
        let out = dir.join("r.csv");
        let child = slow_run(&dir, &out);
        kill(&child, signal);
        let e = wait(child, Duration::from_secs(20));
        assert_eq!(e.code, Some(code), "{signal}: {}", e.stderr);
        assert!(
            e.stderr.contains(&format!("interrupted by {name}")),
            "{}",
            e.stderr
        );
        let t = rows(&out);
        let last = *t.last().unwrap();
        assert!(
            e.stderr
                .contains(&format!("the results up to t = {last} s are in")),
            "{}",
            e.stderr
        );
        let left: Vec<_> = std::fs::read_dir(dir.join("tmp")).unwrap().collect();
        assert!(left.is_empty(), "{signal}: left in TMPDIR: {left:?}");
    }
}

/// A second stop signal ends the process at once, also when the run is
/// stuck in an FMU call and cannot reach its next macro step; the rows
/// its CSV held in memory (a fast run holds them in blocks) are written
/// first. Without that the file would end at the row at t = 0, the only
/// one written when it came.
#[test]
fn a_second_signal_ends_a_stuck_run_at_once_with_its_rows() {
    for w in CSV_WRITERS {
        second_signal_keeps_the_rows(w);
    }
}

fn second_signal_keeps_the_rows(w: &str) {
    let dir = scratch(&format!("second-signal-csv{w}"));
    let l = layout(&dir, fault::HANG, call::DO_STEP, 0.03, 1.0, "");
    let out = dir.join("r.csv");
    let child = run_to(&l, &out)
        .env("MASTER_CSV_THREAD", w)
        .spawn()
        .unwrap();
    // the row at t = 0 is written when it comes (the header and it: two
    // lines); the hang comes 30 fast steps later. The first signal asks
    // for a stop at a macro step the run never reaches
    let started = Instant::now();
    while std::fs::read_to_string(&out).map_or(0, |t| t.lines().count()) < 2 {
        assert!(started.elapsed() < Duration::from_secs(20), "no row");
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(300));
    kill(&child, "TERM");
    std::thread::sleep(Duration::from_millis(200));
    kill(&child, "TERM");
    let e = wait(child, Duration::from_secs(20));
    assert_eq!(e.code, Some(143), "{}", e.stderr);
    // the rows at 0, 1 ms, ..., 30 ms: the doStep from 30 ms hangs
    let t = rows(&out);
    assert_eq!(t.len(), 31, "writer {w}: {t:?}");
    assert_eq!(*t.last().unwrap(), 0.03);
}

#[test]
fn an_element_may_have_its_own_call_limit() {
    // the run's limit is 60 s; `bad` has 0.2 s of its own
    let dir = scratch("element-limit");
    let l = layout(&dir, fault::HANG, call::DO_STEP, 0.01, 0.1, "");
    let text = std::fs::read_to_string(&l).unwrap().replace(
        r#"<element name="bad""#,
        r#"<element name="bad" call_timeout="0.2""#,
    );
    std::fs::write(&l, text).unwrap();
    let out = dir.join("r.csv");
    let e = run(&[
        "run",
        l.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(e.code, Some(1), "{}", e.stderr);
    assert!(
        e.stderr.contains("did not return within 0.2 s"),
        "{}",
        e.stderr
    );
    assert_eq!(rows(&out).len(), 11);
}

#[test]
fn two_runs_never_write_one_file() {
    let dir = scratch("two-runs");
    let out = dir.join("r.csv");
    let mut first = slow_run(&dir, &out);
    let l = layout(&dir, 0, 0, 0.0, 0.1, "");
    let second = run(&["run", l.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(second.code, Some(1), "{}", second.stderr);
    assert!(
        second.stderr.contains("another run is writing this file"),
        "{}",
        second.stderr
    );
    first.kill().unwrap();
    first.wait().unwrap();
    rows(&out);
}

#[test]
fn results_never_overwrite_an_input() {
    let dir = scratch("inputs");
    let l = layout(&dir, 0, 0, 0.0, 0.1, "");
    let before = std::fs::read(&l).unwrap();
    let e = run(&["run", l.to_str().unwrap(), "--out", l.to_str().unwrap()]);
    assert_eq!(e.code, Some(2), "{}", e.stderr);
    assert!(e.stderr.contains("is the layout"), "{}", e.stderr);
    let fmu = faulty().1.to_str().unwrap();
    let e = run(&["run", l.to_str().unwrap(), "--out", fmu]);
    assert_eq!(e.code, Some(2));
    assert!(
        e.stderr.contains("is the FMU of element 'good'"),
        "{}",
        e.stderr
    );
    assert_eq!(std::fs::read(&l).unwrap(), before);
    // an unusable plot folder is found before the run
    let blocker = dir.join("file");
    std::fs::write(&blocker, "x").unwrap();
    let plots = blocker.join("plots");
    let out = dir.join("r.csv");
    let e = run(&[
        "run",
        l.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--plot",
        plots.to_str().unwrap(),
    ]);
    assert_eq!(e.code, Some(2), "{}", e.stderr);
    assert!(
        e.stderr.contains("cannot write results there"),
        "{}",
        e.stderr
    );
    assert!(!out.exists(), "nothing ran");
}

#[test]
fn a_file_size_limit_leaves_whole_rows_and_the_true_time() {
    for w in CSV_WRITERS {
        file_size_limit(w);
    }
}

fn file_size_limit(w: &str) {
    let dir = scratch(&format!("fsize-csv{w}"));
    // the unpacked folder: nothing to extract under the limit
    let l = layout_of(&faulty().0, &dir, 0, 0, 0.0, 10.0, "");
    let out = dir.join("r.csv");
    // 4 kB: the header and a hundred rows or so
    let child = Command::new("prlimit")
        .args(["--fsize=4000", env!("CARGO_BIN_EXE_master"), "run"])
        .args([l.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"])
        .env("MASTER_CSV_THREAD", w)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let e = wait(child, Duration::from_secs(60));
    assert_eq!(e.code, Some(1), "{}", e.stderr);
    let t = rows(&out);
    let last = *t.last().unwrap();
    assert!(last < 1.0, "{last}");
    assert!(
        e.stderr
            .contains(&format!("the results up to t = {last} s are in")),
        "{}",
        e.stderr
    );
    assert!(e.stderr.contains("File too large"), "{}", e.stderr);
}

#[test]
fn a_closed_pipe_ends_quietly() {
    let dir = scratch("pipe");
    let l = layout(&dir, 0, 0, 0.0, 0.1, "");
    let mut child = master()
        .args(["check", l.to_str().unwrap()])
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // the reader is gone before anything is read
    let e = wait(child, Duration::from_secs(20));
    assert!(!e.stderr.contains("panicked"), "{}", e.stderr);
    assert!(matches!(e.code, Some(0) | Some(141)), "{:?}", e.code);
    assert!(e.stdout.is_empty());
}

/// [`run_faulty`] with `bad` hosted in a child process
/// (`isolate="true"`), plotting into `plots/`.
fn run_isolated(name: &str, fault: i32, call: i32, at: f64, more: &[&str]) -> (Ended, PathBuf) {
    let dir = scratch(name);
    let l = layout(&dir, fault, call, at, 0.1, "");
    let text = std::fs::read_to_string(&l).unwrap().replace(
        r#"<element name="bad""#,
        r#"<element name="bad" isolate="true""#,
    );
    std::fs::write(&l, text).unwrap();
    let out = dir.join("r.csv");
    let plots = dir.join("plots");
    let mut args = vec![
        "run",
        l.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--plot",
        plots.to_str().unwrap(),
        "-q",
    ];
    args.extend_from_slice(more);
    let ended = run(&args);
    (ended, out)
}

#[test]
fn an_isolated_fmu_cannot_take_the_master_with_it() {
    for (f, how) in [
        (
            fault::SEGFAULT,
            "the FMU crashed: its host process was killed by SIGSEGV",
        ),
        (
            fault::ABORT,
            "the FMU crashed: its host process was killed by SIGABRT",
        ),
        (fault::EXIT, "the FMU ended its host process (exit status 0"),
        (9, "the FMU ended its host process (exit status 3"),
        (fault::HANG, "did not return within 0.3 s"),
    ] {
        let (e, out) = run_isolated(
            &format!("isolated-{f}"),
            f,
            call::DO_STEP,
            0.05,
            &["--call-timeout", "0.3"],
        );
        assert_eq!(e.code, Some(1), "fault {f}: {}", e.stderr);
        assert!(
            e.stderr
                .contains(&format!("at t = 0.05 s: bad: fmi2DoStep failed: {how}")),
            "fault {f}: {}",
            e.stderr
        );
        let t = rows(&out);
        assert_eq!(*t.last().unwrap(), 0.05, "fault {f}");
        // the master lived on to draw the plots of the rows it has
        let plots = out.parent().unwrap().join("plots");
        assert!(
            std::fs::read_dir(&plots).unwrap().count() > 0,
            "fault {f}: no plots"
        );
    }
    // in any call, with the same results as in the master's own process
    let (e, _) = run_isolated("isolated-get", fault::SEGFAULT, call::GET_REAL, 0.02, &[]);
    assert!(
        e.stderr
            .contains("bad: fmi2GetReal failed: the FMU crashed"),
        "{}",
        e.stderr
    );
    let (ok, out) = run_isolated("isolated-ok", 0, call::DO_STEP, 0.0, &[]);
    assert_eq!(ok.code, Some(0), "{}", ok.stderr);
    let (inproc, out2) = run_faulty("in-process-ok", 0, call::DO_STEP, 0.0, &[]);
    assert_eq!(inproc.code, Some(0));
    assert_eq!(
        std::fs::read_to_string(out).unwrap(),
        std::fs::read_to_string(out2).unwrap(),
        "hosted and in-process runs give the same numbers"
    );
}

#[test]
fn a_sweep_reports_each_failing_case_in_its_row_and_finishes_the_others() {
    let dir = scratch("sweep");
    let l = layout(&dir, 0, call::DO_STEP, 0.05, 0.1, "");
    let out = dir.join("sweep");
    let e = run(&[
        "sweep",
        l.to_str().unwrap(),
        "--set",
        "bad.fault=0,1,3,4,9,0",
        "--final",
        "bad.x",
        "--call-timeout",
        "0.3",
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(e.code, Some(1), "{}", e.stderr);
    let mut table = csv::Reader::from_path(out.join("sweep.csv")).unwrap();
    let table: Vec<csv::StringRecord> = table.records().map(|r| r.unwrap()).collect();
    assert_eq!(table.len(), 6);
    let status = |k: usize| table[k][2].to_string();
    for k in [0, 5] {
        assert_eq!(status(k), "ok");
        let x: f64 = table[k][5].parse().unwrap();
        assert!((x - 0.1).abs() < 1e-9, "final bad.x {x}");
    }
    assert!(
        status(1).starts_with("element 'bad': fmi2DoStep crashed at t = 0.05 s: SIGSEGV"),
        "{}",
        status(1)
    );
    assert!(status(2).contains("called exit()"), "{}", status(2));
    assert!(
        status(3).contains("did not return within 0.3 s"),
        "{}",
        status(3)
    );
    assert!(status(4).contains("ended with status 3"), "{}", status(4));
    // every per-run CSV whole, the failed ones up to the fault; `_exit()`
    // (run 4) ends its case's process where no handler runs, so the rows
    // its block held in memory are lost (observe/csv.rs), not the file's
    // shape
    for k in 0..6 {
        let t = rows(&out.join(format!("runs/run_{k:03}.csv")));
        let last = *t.last().unwrap();
        if k == 4 {
            assert!(last <= 0.05, "run {k}: {last}");
        } else {
            let fault = if [0, 5].contains(&k) { 0.1 } else { 0.05 };
            assert_eq!(last, fault, "run {k}");
        }
    }
}

/// Send SIGINT once the child has written `file`, and wait for it.
fn interrupt_when(child: Child, file: &Path) -> Ended {
    let started = Instant::now();
    while !file.exists() {
        assert!(started.elapsed() < Duration::from_secs(20), "never started");
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(300));
    kill(&child, "INT");
    wait(child, Duration::from_secs(30))
}

#[test]
fn ctrl_c_on_sweep_and_freqresp_writes_the_table_of_what_finished() {
    let dir = scratch("sweep-int");
    // slow cases (1 ms per step of `bad`): 100 s each, stopped after ~0.3 s
    let l = layout(&dir, fault::SLOW, call::DO_STEP, 0.0, 100.0, "");
    let out = dir.join("sweep");
    let child = master()
        .args(["sweep", l.to_str().unwrap(), "--set", "bad.u=1,2,3,4"])
        .args([
            "--final",
            "bad.x",
            "--jobs",
            "2",
            "--out",
            out.to_str().unwrap(),
            "-q",
        ])
        .spawn()
        .unwrap();
    let e = interrupt_when(child, &out.join("runs/run_000.csv"));
    assert_eq!(e.code, Some(130), "{}", e.stderr);
    assert!(e.stderr.contains("interrupted by SIGINT"), "{}", e.stderr);
    let mut table = csv::Reader::from_path(out.join("sweep.csv")).unwrap();
    let statuses: Vec<String> = table.records().map(|r| r.unwrap()[2].to_string()).collect();
    assert_eq!(statuses.len(), 4);
    // the two started cases stopped at a macro step, the others never ran
    for (k, s) in statuses.iter().enumerate() {
        assert!(
            s.contains("interrupted"),
            "run {k}: {s} (all of {statuses:?})"
        );
        let csv = out.join(format!("runs/run_{k:03}.csv"));
        if csv.exists() {
            rows(&csv);
        }
    }

    let out = dir.join("freq");
    let child = master()
        .args([
            "freqresp",
            l.to_str().unwrap(),
            "--input",
            "bad.u",
            "--output",
            "bad.x",
        ])
        .args([
            "--freq",
            "1,2",
            "--amplitude",
            "0.1",
            "--settle",
            "50",
            "--runs",
        ])
        .args(["--out", out.to_str().unwrap(), "-q"])
        .spawn()
        .unwrap();
    let e = interrupt_when(child, &out.join("runs/case00_w1.csv"));
    assert_eq!(e.code, Some(130), "{}", e.stderr);
    assert!(e.stderr.contains("interrupted by SIGINT"), "{}", e.stderr);
    let table = std::fs::read_to_string(out.join("freqresp.csv")).unwrap();
    assert_eq!(table.lines().count(), 3, "{table}");
    // the runs' CSVs whole, with the pose the faulty FMU has (x)
    let csv = out.join("runs/case00_w1.csv");
    rows(&csv);
    let header = std::fs::read_to_string(&csv).unwrap();
    assert!(header.starts_with("time,") && header.lines().next().unwrap().contains("good.x"));
}

#[test]
fn a_stopped_run_leaves_no_host_process_behind() {
    // SIGTERM to a run whose FMUs are hosted in child processes: the run
    // stops at a macro step, terminates and frees the hosts, and none is
    // left (their command lines name this test's own copy of the FMU)
    let dir = scratch("signal-isolated");
    let fmu = dir.join("Faulty.fmu");
    std::fs::copy(&faulty().1, &fmu).unwrap();
    let out = dir.join("r.csv");
    let l = layout_of(&fmu, &dir, fault::SLOW, call::DO_STEP, 0.0, 100.0, "");
    let child = master()
        .args(["run", l.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .args(["-q", "--isolate"])
        .spawn()
        .unwrap();
    let started = Instant::now();
    while std::fs::read_to_string(&out).map_or(0, |t| t.lines().count()) < 20 {
        assert!(started.elapsed() < Duration::from_secs(20), "no rows");
        std::thread::sleep(Duration::from_millis(10));
    }
    let hosts = || {
        let o = Command::new("pgrep")
            .args(["-f", &format!("__host {}", fmu.display())])
            .output()
            .unwrap();
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .map(String::from)
            .collect::<Vec<_>>()
    };
    assert_eq!(hosts().len(), 2, "one host per element while it runs");
    kill(&child, "TERM");
    let e = wait(child, Duration::from_secs(20));
    assert_eq!(e.code, Some(143), "{}", e.stderr);
    rows(&out);
    let deadline = Instant::now() + Duration::from_secs(5);
    while !hosts().is_empty() {
        assert!(Instant::now() < deadline, "hosts left: {:?}", hosts());
        std::thread::sleep(Duration::from_millis(20));
    }
}

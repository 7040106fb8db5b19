//! Hosting an FMU in a child process, so that nothing the FMU does (a
//! crash, `exit()`, `_exit()`, a hang, a corrupted heap) can take the
//! master with it: the master re-executes itself as `master __host FMU
//! NAME` ([`serve`]), and [`HostedSlave`] is the [`Slave`] that talks to it
//! over the child's stdin and stdout.
//!
//! The protocol is a few bytes per call, little-endian: a request is an
//! op code and its arguments, a reply a status byte and the values (or
//! the error). Setters and `fmi2DoStep` are **pipelined**: the master
//! writes them without waiting (`fmi2DoStep` is sent at once, so the
//! hosted elements of a Jacobi step all step at the same time, each in its
//! own process) and reads their replies at the next getter, which waits;
//! an error of a pipelined call is reported there, under that call's name.
//! A wait is an FMU call for `fmu::guard`'s watchdog: past the call limit
//! it kills the child, and the wait reports the hang.
//!
//! When the child ends during a call, the call fails with how it ended
//! (the signal that killed it, or its exit status) and the run stops
//! there with its results, plots included, as for any failing call.
//!
//! One file: both ends of the protocol (the child's [`serve`] loop and the
//! master's [`HostedSlave`]) share its op codes and framing, and are read
//! side by side when either changes.

use std::collections::VecDeque;
use std::io::{self, BufReader, Read, Write};
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::Path;
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use fmi2_schema::ModelDescription;

use crate::fmu::guard::{self, Callee};
use crate::fmu::{Fmu, FmuError, Status};
use crate::slave::{CallError, Slave, SlaveError, SlaveResult};

mod op {
    pub const SETUP: u8 = 1;
    pub const ENTER_INIT: u8 = 2;
    pub const EXIT_INIT: u8 = 3;
    pub const DO_STEP: u8 = 4;
    pub const TERMINATE: u8 = 5;
    /// After a doStep's fmi2Discard: does the FMU ask to end the run?
    pub const STOP_REQUESTED: u8 = 6;
    pub const GET_REAL: u8 = 10;
    pub const SET_REAL: u8 = 11;
    pub const GET_INTEGER: u8 = 12;
    pub const SET_INTEGER: u8 = 13;
    pub const GET_BOOLEAN: u8 = 14;
    pub const SET_BOOLEAN: u8 = 15;
}

const OK: u8 = 0;
const FAILED: u8 = 1;

// ---- encoding -------------------------------------------------------------

fn put_u32(b: &mut Vec<u8>, v: u32) {
    b.extend_from_slice(&v.to_le_bytes());
}

fn put_f64(b: &mut Vec<u8>, v: f64) {
    b.extend_from_slice(&v.to_le_bytes());
}

fn put_str(b: &mut Vec<u8>, s: &str) {
    put_u32(b, s.len() as u32);
    b.extend_from_slice(s.as_bytes());
}

fn get_bytes<const N: usize>(r: &mut impl Read) -> io::Result<[u8; N]> {
    let mut a = [0u8; N];
    r.read_exact(&mut a)?;
    Ok(a)
}

fn get_u32(r: &mut impl Read) -> io::Result<u32> {
    get_bytes::<4>(r).map(u32::from_le_bytes)
}

fn get_f64(r: &mut impl Read) -> io::Result<f64> {
    get_bytes::<8>(r).map(f64::from_le_bytes)
}

fn get_str(r: &mut impl Read) -> io::Result<String> {
    let n = get_u32(r)? as usize;
    let mut v = vec![0u8; n];
    r.read_exact(&mut v)?;
    Ok(String::from_utf8_lossy(&v).into_owned())
}

fn get_vrs(r: &mut impl Read, vrs: &mut Vec<u32>) -> io::Result<usize> {
    let n = get_u32(r)? as usize;
    vrs.clear();
    for _ in 0..n {
        vrs.push(get_u32(r)?);
    }
    Ok(n)
}

fn put_error(b: &mut Vec<u8>, e: &SlaveError) {
    b.push(FAILED);
    put_str(b, &e.call);
    match &e.cause {
        CallError::Status { status, log } => {
            b.push(0);
            put_u32(b, *status as u32);
            put_str(b, log);
        }
        CallError::NotAStatus { raw, log } => {
            b.push(1);
            put_u32(b, *raw as u32);
            put_str(b, log);
        }
        other => {
            b.push(2);
            put_str(b, &other.to_string());
        }
    }
}

fn get_error(r: &mut impl Read, instance: &str) -> io::Result<SlaveError> {
    let call = get_str(r)?;
    let kind = get_bytes::<1>(r)?[0];
    let cause = match kind {
        0 => {
            let raw = get_u32(r)? as i32;
            let log = get_str(r)?;
            match Status::from_raw(raw) {
                Some(status) => CallError::Status { status, log },
                None => CallError::NotAStatus { raw, log },
            }
        }
        1 => CallError::NotAStatus {
            raw: get_u32(r)? as i32,
            log: get_str(r)?,
        },
        _ => CallError::Refused(get_str(r)?),
    };
    Ok(SlaveError {
        instance: instance.to_string(),
        call,
        cause,
    })
}

// ---- the child ------------------------------------------------------------

/// `master __host FMU NAME [--log]`: open the FMU, instantiate it as NAME,
/// answer requests on stdin until it closes. Returns the exit status.
pub fn serve(fmu: &Path, instance: &str, logging: bool) -> i32 {
    let stdin = io::stdin().lock();
    let stdout = io::stdout().lock();
    let mut input = BufReader::with_capacity(1 << 16, stdin);
    let mut output = io::BufWriter::with_capacity(1 << 16, stdout);
    let opened = Fmu::open(fmu).and_then(|f| f.instantiate(instance, logging));
    let mut slave = match opened {
        Ok(s) => s,
        Err(e) => {
            let mut b = vec![FAILED];
            put_str(&mut b, &e.to_string());
            let _ = output.write_all(&b).and_then(|()| output.flush());
            return 1;
        }
    };
    if output
        .write_all(&[OK])
        .and_then(|()| output.flush())
        .is_err()
    {
        return 1;
    }
    let mut vrs = Vec::new();
    let mut reals = Vec::new();
    let mut ints = Vec::new();
    let mut bools = Vec::new();
    let mut reply = Vec::with_capacity(1 << 12);
    loop {
        // answer everything read so far before blocking for more
        if input.buffer().is_empty() && output.flush().is_err() {
            return 1;
        }
        let Ok([code]) = get_bytes::<1>(&mut input) else {
            return 0; // the master closed the pipe: free the instance, end
        };
        reply.clear();
        let done = handle(
            code,
            &mut input,
            &mut slave,
            (&mut vrs, &mut reals, &mut ints, &mut bools),
            &mut reply,
        );
        if done.is_err() || output.write_all(&reply).is_err() {
            return 1;
        }
    }
}

type Scratch<'a> = (
    &'a mut Vec<u32>,
    &'a mut Vec<f64>,
    &'a mut Vec<i32>,
    &'a mut Vec<bool>,
);

/// One request: read its arguments, make the call, write the reply.
fn handle(
    code: u8,
    r: &mut impl Read,
    s: &mut dyn Slave,
    (vrs, reals, ints, bools): Scratch<'_>,
    out: &mut Vec<u8>,
) -> io::Result<()> {
    let done = |out: &mut Vec<u8>, result: SlaveResult<()>| match result {
        Ok(()) => out.push(OK),
        Err(e) => put_error(out, &e),
    };
    match code {
        op::SETUP => {
            let start = get_f64(r)?;
            let stop = (get_bytes::<1>(r)?[0] != 0, get_f64(r)?);
            let tol = (get_bytes::<1>(r)?[0] != 0, get_f64(r)?);
            let stop = stop.0.then_some(stop.1);
            let tol = tol.0.then_some(tol.1);
            done(out, s.setup_experiment(start, stop, tol));
        }
        op::ENTER_INIT => done(out, s.enter_initialization_mode()),
        op::EXIT_INIT => done(out, s.exit_initialization_mode()),
        op::TERMINATE => done(out, s.terminate()),
        op::DO_STEP => {
            let (t, h) = (get_f64(r)?, get_f64(r)?);
            done(out, s.do_step(t, h));
        }
        op::STOP_REQUESTED => {
            let asked = s.stop_requested();
            out.push(OK);
            out.push(u8::from(asked.is_some()));
            put_f64(out, asked.unwrap_or(0.0));
        }
        op::GET_REAL => {
            let n = get_vrs(r, vrs)?;
            reals.resize(n, 0.0);
            match s.get_real(vrs, reals) {
                Ok(()) => {
                    out.push(OK);
                    reals.iter().for_each(|&v| put_f64(out, v));
                }
                Err(e) => put_error(out, &e),
            }
        }
        op::SET_REAL => {
            let n = get_vrs(r, vrs)?;
            reals.clear();
            for _ in 0..n {
                reals.push(get_f64(r)?);
            }
            done(out, s.set_real(vrs, reals));
        }
        op::GET_INTEGER => {
            let n = get_vrs(r, vrs)?;
            ints.resize(n, 0);
            match s.get_integer(vrs, ints) {
                Ok(()) => {
                    out.push(OK);
                    ints.iter().for_each(|&v| put_u32(out, v as u32));
                }
                Err(e) => put_error(out, &e),
            }
        }
        op::SET_INTEGER => {
            let n = get_vrs(r, vrs)?;
            ints.clear();
            for _ in 0..n {
                ints.push(get_u32(r)? as i32);
            }
            done(out, s.set_integer(vrs, ints));
        }
        op::GET_BOOLEAN => {
            let n = get_vrs(r, vrs)?;
            bools.resize(n, false);
            match s.get_boolean(vrs, bools) {
                Ok(()) => {
                    out.push(OK);
                    out.extend(bools.iter().map(|&b| u8::from(b)));
                }
                Err(e) => put_error(out, &e),
            }
        }
        op::SET_BOOLEAN => {
            let n = get_vrs(r, vrs)?;
            bools.clear();
            for _ in 0..n {
                bools.push(get_bytes::<1>(r)?[0] != 0);
            }
            done(out, s.set_boolean(vrs, bools));
        }
        _ => return Err(io::Error::other("unknown request")),
    }
    Ok(())
}

// ---- the master's side ----------------------------------------------------

/// An FMU instance in a child process (`master __host`), as a [`Slave`].
pub struct HostedSlave {
    name: String,
    md: Arc<ModelDescription>,
    child: Child,
    to: Option<ChildStdin>,
    from: BufReader<ChildStdout>,
    /// Requests not written yet.
    out: Vec<u8>,
    /// Calls written whose replies are not read yet, oldest first.
    pending: VecDeque<&'static str>,
    callee: Callee,
    time: f64,
    /// Once the child is gone every call fails with this.
    gone: Option<SlaveError>,
}

impl HostedSlave {
    /// Start `program __host FMU NAME` and wait until the FMU is
    /// instantiated. `md` is the FMU's interface (read by the master);
    /// `limit` the call time limit, also for the instantiation.
    pub fn spawn(
        program: &Path,
        fmu: &Path,
        name: &str,
        md: Arc<ModelDescription>,
        logging: bool,
        limit: Option<Duration>,
    ) -> Result<HostedSlave, FmuError> {
        let mut cmd = Command::new(program);
        cmd.arg("__host").arg(fmu).arg(name);
        if logging {
            cmd.arg("--log");
        }
        // its own process group: Ctrl-C on the terminal reaches the
        // master only, which stops the run and then ends the hosts
        cmd.stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .process_group(0);
        let fail = |log: String| FmuError::Instantiate {
            path: fmu.to_path_buf(),
            instance: name.to_string(),
            log,
        };
        // the watchdog kills a host whose call outlasts the limit
        guard::start_watchdog();
        let mut child = cmd
            .spawn()
            .map_err(|e| fail(format!("cannot start its host {}: {e}", program.display())))?;
        let to = child.stdin.take();
        let from = BufReader::with_capacity(1 << 16, child.stdout.take().expect("piped"));
        let mut slave = HostedSlave {
            name: name.to_string(),
            md,
            child,
            to,
            from,
            out: Vec::with_capacity(1 << 12),
            pending: VecDeque::new(),
            callee: Callee::new(guard::label(name), limit, 0),
            time: 0.0,
            gone: None,
        };
        slave.callee.child = slave.child.id();
        let ready = {
            let in_call = guard::enter(&slave.callee, "fmi2Instantiate", 0.0);
            let r = get_bytes::<1>(&mut slave.from);
            (r, in_call.timed_out())
        };
        match ready {
            (Ok([OK]), _) => Ok(slave),
            (Ok(_), _) => Err(fail(
                get_str(&mut slave.from).unwrap_or_else(|e| e.to_string()),
            )),
            (Err(_), timed_out) => {
                let how = slave.ended(timed_out);
                Err(fail(format!("its host process ended: {how}")))
            }
        }
    }

    /// How the child ended (waiting for it), for messages.
    fn ended(&mut self, timed_out: bool) -> String {
        if timed_out {
            let limit = self.callee.limit().map_or(0.0, |d| d.as_secs_f64());
            return format!(
                "did not return within {limit} s (the call time limit, --call-timeout): its host \
                 process was killed"
            );
        }
        match self.child.wait() {
            Ok(s) => match (s.signal(), s.code()) {
                (Some(sig), _) => format!(
                    "the FMU crashed: its host process was killed by {}",
                    signal_text(sig)
                ),
                (None, Some(code)) => format!(
                    "the FMU ended its host process (exit status {code}, as by exit() or _exit())"
                ),
                _ => "its host process ended".into(),
            },
            Err(e) => format!("its host process is lost: {e}"),
        }
    }

    /// The child is gone during `call`: every call fails from now on.
    fn fail_gone(&mut self, call: &'static str, timed_out: bool) -> SlaveError {
        let how = self.ended(timed_out);
        let e = SlaveError {
            instance: self.name.clone(),
            call: call.to_string(),
            cause: CallError::Refused(how),
        };
        self.gone = Some(e.clone());
        e
    }

    fn check_gone(&self) -> SlaveResult<()> {
        match &self.gone {
            Some(e) => Err(e.clone()),
            None => Ok(()),
        }
    }

    /// Write the requests so far to the child.
    fn send(&mut self) -> io::Result<()> {
        let r = match self.to.as_mut() {
            Some(w) => w.write_all(&self.out),
            None => Err(io::Error::from(io::ErrorKind::BrokenPipe)),
        };
        self.out.clear();
        r
    }

    /// Queue a request whose reply is read later (setters, doStep).
    fn pipelined(&mut self, call: &'static str, send_now: bool) -> SlaveResult<()> {
        self.pending.push_back(call);
        if send_now && self.send().is_err() {
            return Err(self.fail_gone(call, false));
        }
        Ok(())
    }

    /// Send everything, read the replies of the pipelined calls, then this
    /// call's status; `values` reads the values of a successful reply.
    fn sync<T>(
        &mut self,
        call: &'static str,
        values: impl FnOnce(&mut BufReader<ChildStdout>) -> io::Result<T>,
    ) -> SlaveResult<T> {
        // a child that is gone fails the reads below, which say how
        let _ = self.send();
        let in_call = guard::enter(&self.callee, call, self.time);
        let mut first_error = None;
        while let Some(pending) = self.pending.pop_front() {
            match self.read_status() {
                Ok(None) => {}
                Ok(Some(e)) => {
                    first_error.get_or_insert(e);
                }
                Err(_) => {
                    let timed_out = in_call.timed_out();
                    drop(in_call);
                    self.pending.clear();
                    return Err(self.fail_gone(pending, timed_out));
                }
            }
        }
        let own = self.read_status().and_then(|s| match s {
            None => values(&mut self.from).map(Ok),
            Some(e) => Ok(Err(e)),
        });
        let timed_out = in_call.timed_out();
        drop(in_call);
        match own {
            Err(_) => Err(self.fail_gone(call, timed_out)),
            Ok(result) => match first_error {
                Some(e) => Err(e),
                None => result,
            },
        }
    }

    /// A reply's status: `None` for OK, the error otherwise.
    fn read_status(&mut self) -> io::Result<Option<SlaveError>> {
        match get_bytes::<1>(&mut self.from)? {
            [OK] => Ok(None),
            _ => get_error(&mut self.from, &self.name).map(Some),
        }
    }

    fn request(&mut self, code: u8, vrs: &[u32]) {
        self.out.push(code);
        put_u32(&mut self.out, vrs.len() as u32);
        vrs.iter().for_each(|&v| put_u32(&mut self.out, v));
    }

    fn check_len(&self, call: &str, vrs: usize, values: usize) -> SlaveResult<()> {
        if vrs == values {
            Ok(())
        } else {
            Err(SlaveError::refused(
                &self.name,
                call,
                format!("{vrs} value references but {values} values"),
            ))
        }
    }
}

fn signal_text(sig: i32) -> String {
    let name = match sig {
        libc::SIGSEGV => "SIGSEGV (segmentation fault)",
        libc::SIGBUS => "SIGBUS (bus error)",
        libc::SIGFPE => "SIGFPE (arithmetic fault)",
        libc::SIGILL => "SIGILL (illegal instruction)",
        libc::SIGABRT => "SIGABRT (abort(), e.g. a failed assertion)",
        libc::SIGKILL => "SIGKILL",
        _ => return format!("signal {sig}"),
    };
    name.to_string()
}

impl Drop for HostedSlave {
    fn drop(&mut self) {
        // closing its stdin ends the child (fmi2FreeInstance first); one
        // that does not end soon is killed
        let _ = self.send();
        self.to = None;
        let deadline = Instant::now() + Duration::from_secs(2);
        loop {
            match self.child.try_wait() {
                Ok(Some(_)) | Err(_) => return,
                Ok(None) if Instant::now() >= deadline => break,
                Ok(None) => std::thread::sleep(Duration::from_micros(200)),
            }
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Slave for HostedSlave {
    fn instance_name(&self) -> &str {
        &self.name
    }

    fn model_description(&self) -> &ModelDescription {
        &self.md
    }

    fn setup_experiment(
        &mut self,
        start: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> SlaveResult<()> {
        self.check_gone()?;
        self.time = start;
        self.out.push(op::SETUP);
        put_f64(&mut self.out, start);
        self.out.push(u8::from(stop.is_some()));
        put_f64(&mut self.out, stop.unwrap_or(0.0));
        self.out.push(u8::from(tolerance.is_some()));
        put_f64(&mut self.out, tolerance.unwrap_or(0.0));
        self.sync("fmi2SetupExperiment", |_| Ok(()))
    }

    fn enter_initialization_mode(&mut self) -> SlaveResult<()> {
        self.check_gone()?;
        self.out.push(op::ENTER_INIT);
        self.sync("fmi2EnterInitializationMode", |_| Ok(()))
    }

    fn exit_initialization_mode(&mut self) -> SlaveResult<()> {
        self.check_gone()?;
        self.out.push(op::EXIT_INIT);
        self.sync("fmi2ExitInitializationMode", |_| Ok(()))
    }

    fn do_step(&mut self, t: f64, h: f64) -> SlaveResult<()> {
        self.check_gone()?;
        self.time = t;
        self.out.push(op::DO_STEP);
        put_f64(&mut self.out, t);
        put_f64(&mut self.out, h);
        // sent now: the child steps while the master goes on
        self.pipelined("fmi2DoStep", true)
    }

    fn stop_requested(&mut self) -> Option<f64> {
        // asked after the getter that reported the step's fmi2Discard, so
        // no pipelined reply is pending; a child that is gone does not ask
        self.check_gone().ok()?;
        self.out.push(op::STOP_REQUESTED);
        self.sync("fmi2GetBooleanStatus", |r| {
            let asked = get_bytes::<1>(r)?[0] != 0;
            let time = get_f64(r)?;
            Ok(asked.then_some(time))
        })
        .ok()
        .flatten()
    }

    fn terminate(&mut self) -> SlaveResult<()> {
        self.check_gone()?;
        self.out.push(op::TERMINATE);
        self.sync("fmi2Terminate", |_| Ok(()))
    }

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> SlaveResult<()> {
        self.check_gone()?;
        self.check_len("fmi2GetReal", vrs.len(), values.len())?;
        self.request(op::GET_REAL, vrs);
        self.sync("fmi2GetReal", |r| {
            for v in values.iter_mut() {
                *v = get_f64(r)?;
            }
            Ok(())
        })
    }

    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> SlaveResult<()> {
        self.check_gone()?;
        self.check_len("fmi2SetReal", vrs.len(), values.len())?;
        self.request(op::SET_REAL, vrs);
        values.iter().for_each(|&v| put_f64(&mut self.out, v));
        self.pipelined("fmi2SetReal", false)
    }

    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> SlaveResult<()> {
        self.check_gone()?;
        self.check_len("fmi2GetInteger", vrs.len(), values.len())?;
        self.request(op::GET_INTEGER, vrs);
        self.sync("fmi2GetInteger", |r| {
            for v in values.iter_mut() {
                *v = get_u32(r)? as i32;
            }
            Ok(())
        })
    }

    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> SlaveResult<()> {
        self.check_gone()?;
        self.check_len("fmi2SetInteger", vrs.len(), values.len())?;
        self.request(op::SET_INTEGER, vrs);
        values
            .iter()
            .for_each(|&v| put_u32(&mut self.out, v as u32));
        self.pipelined("fmi2SetInteger", false)
    }

    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> SlaveResult<()> {
        self.check_gone()?;
        self.check_len("fmi2GetBoolean", vrs.len(), values.len())?;
        self.request(op::GET_BOOLEAN, vrs);
        self.sync("fmi2GetBoolean", |r| {
            for v in values.iter_mut() {
                *v = get_bytes::<1>(r)?[0] != 0;
            }
            Ok(())
        })
    }

    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> SlaveResult<()> {
        self.check_gone()?;
        self.check_len("fmi2SetBoolean", vrs.len(), values.len())?;
        self.request(op::SET_BOOLEAN, vrs);
        self.out.extend(values.iter().map(|&b| u8::from(b)));
        self.pipelined("fmi2SetBoolean", false)
    }
}

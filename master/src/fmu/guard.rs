//! Faults inside FMU calls: what the master says when an FMU crashes
//! (SIGSEGV, SIGBUS, SIGFPE, SIGILL, abort), calls `exit()` or hangs in a
//! call, instead of dying silently or waiting forever.
//!
//! Every call into an FMU ([`enter`], from `FmuSlave::call` and the
//! isolated host's waits) records in its thread's [`Slot`] which element,
//! which fmi2 call and which simulated time it is, with a handful of
//! relaxed atomic stores (no clock reading, no lock):
//!
//! - the **crash handlers** ([`install`]) run on the faulting thread: inside
//!   an in-process FMU call they write "element 'E': fmi2DoStep crashed at
//!   t = T s: SIGSEGV (...)" and where the results are, then `_exit(1)`;
//!   outside one (a fault of the master itself) they write the held rows
//!   (below) and hand the signal on to the previous handler (Rust's
//!   stack-overflow report, or the default);
//! - an **`atexit` hook** does the same for an FMU that calls `exit()`
//!   (`_exit()` and `quick_exit()` skip it: only isolation catches those);
//! - the **watchdog** thread samples every slot every 50 ms: a call that
//!   has not returned within its limit ends the process with "... did not
//!   return within L s", or, for an FMU hosted in a child process, kills
//!   the child (the isolated slave then reports the hang and the run goes
//!   on to its end).
//!
//! Each of these ends first writes the rows of the results CSV that wait
//! in memory for their block to be written ([`HeldRows`], observe/csv.rs),
//! after asking the writer thread, if there is one, to write those in its
//! queue ([`spawn_writer`], observe/writer.rs), so ending the process here
//! loses none; the message says up to which
//! time they go ([`note_results`], [`note_written`]). So does a second
//! stop signal ([`shutdown_on`]). Everything a handler touches is
//! preallocated: formatting goes into a stack buffer, text comes from
//! leaked `'static` strings.

use std::cell::Cell;
use std::ffi::c_int;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicI32, AtomicPtr, AtomicU64, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

const SLOTS: usize = 256;
const WATCH_PERIOD: Duration = Duration::from_millis(50);

/// A `'static` text readable from a signal handler (pointer and length).
struct Text {
    ptr: AtomicPtr<u8>,
    len: AtomicUsize,
}

impl Text {
    const fn new() -> Text {
        Text {
            ptr: AtomicPtr::new(std::ptr::null_mut()),
            len: AtomicUsize::new(0),
        }
    }

    fn set(&self, s: &'static str) {
        self.len.store(0, Ordering::Relaxed);
        self.ptr.store(s.as_ptr() as *mut u8, Ordering::Relaxed);
        self.len.store(s.len(), Ordering::Release);
    }

    fn get(&self) -> &'static [u8] {
        let len = self.len.load(Ordering::Acquire);
        let ptr = self.ptr.load(Ordering::Relaxed);
        if ptr.is_null() || len == 0 {
            return b"";
        }
        // SAFETY: ptr/len come from one `&'static str` (set() publishes the
        // length last; a torn read gives a length of 0 or a prefix).
        unsafe { std::slice::from_raw_parts(ptr, len) }
    }
}

/// What one thread is calling.
#[repr(align(128))]
struct Slot {
    claimed: AtomicBool,
    active: AtomicBool,
    element: Text,
    call: Text,
    time: AtomicU64,
    seq: AtomicU64,
    limit_ms: AtomicU64,
    /// Process id of the child hosting the FMU (0: in this process).
    child: AtomicI32,
    timed_out: AtomicBool,
}

impl Slot {
    const fn new() -> Slot {
        Slot {
            claimed: AtomicBool::new(false),
            active: AtomicBool::new(false),
            element: Text::new(),
            call: Text::new(),
            time: AtomicU64::new(0),
            seq: AtomicU64::new(0),
            limit_ms: AtomicU64::new(u64::MAX),
            child: AtomicI32::new(0),
            timed_out: AtomicBool::new(false),
        }
    }
}

static TABLE: [Slot; SLOTS] = [const { Slot::new() }; SLOTS];

thread_local! {
    /// This thread's slot (usize::MAX: none yet; no destructor, so a
    /// signal handler may read it).
    static MINE: Cell<usize> = const { Cell::new(usize::MAX) };
    /// Frees the slot when the thread ends.
    static RELEASE: SlotRelease = const { SlotRelease };
}

struct SlotRelease;

impl Drop for SlotRelease {
    fn drop(&mut self) {
        // `active` stays as it is: exit() runs the thread-local destructors
        // of the exiting thread before the atexit hook, which still has to
        // see the call in progress.
        let i = MINE.with(Cell::get);
        if i < SLOTS {
            TABLE[i].claimed.store(false, Ordering::Release);
        }
    }
}

fn my_slot() -> Option<&'static Slot> {
    let i = MINE.with(Cell::get);
    if i < SLOTS {
        return Some(&TABLE[i]);
    }
    let i = (0..SLOTS).find(|&i| {
        TABLE[i]
            .claimed
            .compare_exchange(false, true, Ordering::AcqRel, Ordering::Relaxed)
            .is_ok()
    })?;
    MINE.with(|m| m.set(i));
    RELEASE.with(|_| {});
    Some(&TABLE[i])
}

/// The label of an element in crash reports, `element 'NAME'`; interned,
/// so many runs of one layout leak each name once.
pub fn label(element: &str) -> &'static str {
    static LABELS: Mutex<Vec<&'static str>> = Mutex::new(Vec::new());
    let text = format!("element '{element}'");
    let mut labels = LABELS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(l) = labels.iter().find(|l| **l == text) {
        return l;
    }
    let l: &'static str = Box::leak(text.into_boxed_str());
    labels.push(l);
    l
}

/// One call in progress (until dropped).
pub struct InCall {
    slot: Option<&'static Slot>,
}

/// Where a call goes: the element's label, the call's limit and, for a
/// hosted FMU, the child's process id.
#[derive(Debug, Clone, Copy)]
pub struct Callee {
    pub label: &'static str,
    limit: Option<Duration>,
    /// `limit` in milliseconds (u64::MAX: none), as the watchdog reads it:
    /// worked out once, not at every call.
    limit_ms: u64,
    pub child: u32,
}

impl Callee {
    pub fn new(label: &'static str, limit: Option<Duration>, child: u32) -> Callee {
        let mut callee = Callee {
            label,
            limit: None,
            limit_ms: u64::MAX,
            child,
        };
        callee.set_limit(limit);
        callee
    }

    /// The longest one call may take (`None`: no limit).
    pub fn limit(&self) -> Option<Duration> {
        self.limit
    }

    /// Set the longest one call may take (`None`: no limit), and the
    /// milliseconds the watchdog compares.
    pub fn set_limit(&mut self, limit: Option<Duration>) {
        self.limit = limit;
        self.limit_ms = limit.map_or(u64::MAX, |d| d.as_millis().min(u64::MAX as u128) as u64);
    }
}

/// Record that this thread enters `call` of `callee` at simulated time
/// `time`; the record ends when the returned value drops.
#[inline]
pub fn enter(callee: &Callee, call: &'static str, time: f64) -> InCall {
    let slot = my_slot();
    if let Some(s) = slot {
        s.element.set(callee.label);
        s.call.set(call);
        s.time.store(time.to_bits(), Ordering::Relaxed);
        s.limit_ms.store(callee.limit_ms, Ordering::Relaxed);
        s.child.store(callee.child as i32, Ordering::Relaxed);
        s.timed_out.store(false, Ordering::Relaxed);
        // only this thread writes its slot: a load and a store, not a
        // locked read-modify-write per call
        s.seq.store(
            s.seq.load(Ordering::Relaxed).wrapping_add(1),
            Ordering::Relaxed,
        );
        s.active.store(true, Ordering::Release);
    }
    InCall { slot }
}

impl InCall {
    /// The watchdog killed the child this call waited for.
    pub fn timed_out(&self) -> bool {
        self.slot
            .is_some_and(|s| s.timed_out.load(Ordering::Acquire))
    }
}

impl Drop for InCall {
    #[inline]
    fn drop(&mut self) {
        if let Some(s) = self.slot {
            s.active.store(false, Ordering::Release);
        }
    }
}

// ---- where the results are, for the messages --------------------------

static NOTE_PATH: Text = Text::new();
static NOTE_ROWS: AtomicU64 = AtomicU64::new(0);
static NOTE_TIME: AtomicU64 = AtomicU64::new(0);

/// The results CSV of this process's run, for fault messages.
pub fn note_results(path: &std::path::Path) {
    let text: &'static str = Box::leak(path.display().to_string().into_boxed_str());
    NOTE_PATH.set(text);
}

/// `rows` rows, the last at time `t`, are in the file.
#[inline]
pub fn note_written(rows: u64, t: f64) {
    NOTE_TIME.store(t.to_bits(), Ordering::Relaxed);
    NOTE_ROWS.store(rows, Ordering::Relaxed);
}

// ---- rows not yet in the file ------------------------------------------

/// The rows of the results CSV that wait in memory to be written as one
/// block (observe/csv.rs). There is one such place per process; every end
/// of the process that passes through this module (a crash or `exit()`
/// inside an FMU call, a hung call, a second stop signal) writes them to
/// the file first ([`write_held`]).
struct Held {
    claimed: AtomicBool,
    fd: AtomicI32,
    blocks: [AtomicPtr<u8>; 2],
    /// Which block holds the rows (bit 0), the length of its whole rows
    /// (bits 1-24) and where in the file they go (bits 25-63): one word,
    /// so that a handler reads one consistent state.
    state: AtomicU64,
    rows: AtomicU64,
    time: AtomicU64,
}

static HELD: Held = Held {
    claimed: AtomicBool::new(false),
    fd: AtomicI32::new(-1),
    blocks: [const { AtomicPtr::new(std::ptr::null_mut()) }; 2],
    state: AtomicU64::new(0),
    rows: AtomicU64::new(0),
    time: AtomicU64::new(0),
};

const LEN_BITS: u32 = 24;

fn pack(block: usize, len: usize, at: u64) -> u64 {
    (at << (LEN_BITS + 1)) | ((len as u64) << 1) | (block as u64 & 1)
}

fn unpack(s: u64) -> (usize, usize, u64) {
    (
        (s & 1) as usize,
        ((s >> 1) & ((1 << LEN_BITS) - 1)) as usize,
        s >> (LEN_BITS + 1),
    )
}

/// Two blocks of memory for rows of a results file, registered with the
/// fault handlers of this process (see [`Held`]); unregistered and freed
/// when dropped.
pub struct HeldRows {
    blocks: [*mut [u8]; 2],
}

// SAFETY: the blocks are owned by this value alone (the handlers only
// read them while it is registered).
unsafe impl Send for HeldRows {}

impl HeldRows {
    /// The longest block.
    pub const MAX_CAPACITY: usize = (1 << LEN_BITS) - 1;
    /// The file offset past which rows cannot be held.
    pub const MAX_OFFSET: u64 = (1 << (64 - LEN_BITS - 1)) - 1;

    /// Two blocks of `capacity` bytes for the rows of the file open as
    /// `fd`; `None` unless the fault handlers are installed ([`install`])
    /// and no other file holds rows in this process.
    pub fn new(fd: std::os::fd::BorrowedFd<'_>, capacity: usize) -> Option<HeldRows> {
        use std::os::fd::AsRawFd;
        if !IN_PROCESS.load(Ordering::Acquire) || capacity > Self::MAX_CAPACITY {
            return None;
        }
        HELD.claimed
            .compare_exchange(false, true, Ordering::AcqRel, Ordering::Relaxed)
            .ok()?;
        let blocks = [0, 1].map(|_| Box::into_raw(vec![0u8; capacity].into_boxed_slice()));
        for (slot, &b) in HELD.blocks.iter().zip(&blocks) {
            slot.store(b.cast(), Ordering::Relaxed);
        }
        HELD.state.store(0, Ordering::Relaxed);
        HELD.rows.store(0, Ordering::Relaxed);
        HELD.fd.store(fd.as_raw_fd(), Ordering::Release);
        Some(HeldRows { blocks })
    }

    pub fn capacity(&self) -> usize {
        self.blocks[0].len()
    }

    /// Block `k` from byte `from` on, to write rows into (the bytes before
    /// `from` are rows a handler may be writing out at any time).
    pub fn tail(&mut self, k: usize, from: usize) -> &mut [u8] {
        // SAFETY: the block is live while self is; `&mut self` makes this
        // the only reference the program holds into it (handlers read only
        // what `hold` published, before `from`).
        let block = unsafe { &mut *self.blocks[k] };
        &mut block[from..]
    }

    /// The first `len` bytes of block `k`.
    pub fn head(&self, k: usize, len: usize) -> &[u8] {
        // SAFETY: as in `tail`; shared reads only.
        let block = unsafe { &*self.blocks[k] };
        &block[..len]
    }

    /// The first `len` bytes of block `k` are whole rows, `rows` of them,
    /// the last at time `t`; they go to the file at offset `at`.
    #[inline]
    pub fn hold(&self, k: usize, len: usize, at: u64, rows: u64, t: f64) {
        debug_assert!(len <= self.capacity() && at <= Self::MAX_OFFSET);
        HELD.time.store(t.to_bits(), Ordering::Relaxed);
        HELD.rows.store(rows, Ordering::Relaxed);
        HELD.state.store(pack(k, len, at), Ordering::Release);
    }
}

impl Drop for HeldRows {
    /// Unregistered before freed. A run drops its CSV after its last FMU
    /// call, so no handler is writing from the blocks then.
    fn drop(&mut self) {
        HELD.fd.store(-1, Ordering::Release);
        HELD.state.store(0, Ordering::Release);
        for (slot, &b) in HELD.blocks.iter().zip(&self.blocks) {
            slot.store(std::ptr::null_mut(), Ordering::Relaxed);
            // SAFETY: made by Box::into_raw in `new`, freed once, here.
            drop(unsafe { Box::from_raw(b) });
        }
        HELD.claimed.store(false, Ordering::Release);
    }
}

/// Write the rows held in memory to their file (async-signal-safe: atomics
/// and `pwrite`, at the offsets they belong at, so writing them twice
/// writes the same bytes). Returns the number of rows and the last one's
/// time if there were any and they are written now; `Err` if the write
/// failed.
fn write_held() -> Result<Option<(u64, f64)>, ()> {
    drain_writer();
    let fd = HELD.fd.load(Ordering::Acquire);
    if fd < 0 {
        return Ok(None);
    }
    let (k, len, at) = unpack(HELD.state.load(Ordering::Acquire));
    let ptr = HELD.blocks[k].load(Ordering::Relaxed);
    if len == 0 || ptr.is_null() {
        return Ok(None);
    }
    let mut done = 0;
    while done < len {
        // SAFETY: pwrite(2) from the registered block (live while fd >= 0),
        // within the length `hold` published for it.
        let n = unsafe {
            libc::pwrite(
                fd,
                ptr.add(done).cast(),
                len - done,
                (at + done as u64) as libc::off_t,
            )
        };
        if n > 0 {
            done += n as usize;
        } else if n < 0 && std::io::Error::last_os_error().kind() == std::io::ErrorKind::Interrupted
        {
            continue;
        } else {
            return Err(());
        }
    }
    // written: a second call writes nothing
    HELD.state
        .store(pack(k, 0, at + len as u64), Ordering::Release);
    Ok(Some((
        HELD.rows.load(Ordering::Relaxed),
        f64::from_bits(HELD.time.load(Ordering::Relaxed)),
    )))
}

// ---- a writer thread's queue ------------------------------------------

/// A thread that formats and writes the rows of the results CSV
/// (observe/writer.rs). Rows wait in its queue before they reach a block,
/// so every end of the process that writes the held rows first asks it to
/// write out its queue and waits for that, up to [`DRAIN_LIMIT_MS`]: the
/// writer is a thread of the master's own, running while the thread that
/// faulted, hung or took the signal is stopped in the handler.
struct RowWriter {
    running: AtomicBool,
    halt: AtomicBool,
    drained: AtomicBool,
}

static WRITER: RowWriter = RowWriter {
    running: AtomicBool::new(false),
    halt: AtomicBool::new(false),
    drained: AtomicBool::new(false),
};

/// How long an ending process waits for the writer thread (it does not
/// come when that thread is stuck, e.g. on a lock the faulting thread
/// held; the rows in blocks are written all the same).
const DRAIN_LIMIT_MS: u32 = 2000;

thread_local! {
    /// This thread is the writer (no destructor: read by handlers).
    static IS_WRITER: Cell<bool> = const { Cell::new(false) };
}

/// The writer thread's mark: it is the writer while this lives.
pub struct WriterThread(());

/// Start `work` on a thread of its own as the process's writer thread
/// (named `name`). It is registered before it starts, so an end of the
/// process that comes first waits for it too, and it starts with the stop
/// signals blocked (a handler may not interrupt the writer and then wait
/// for it). `None` if there is a writer already or the fault handlers are
/// not installed (nothing would ask for its queue).
pub fn spawn_writer<T: Send + 'static>(
    name: &str,
    work: impl FnOnce(&WriterThread) -> T + Send + 'static,
) -> Option<std::io::Result<std::thread::JoinHandle<T>>> {
    if !IN_PROCESS.load(Ordering::Acquire) {
        return None;
    }
    WRITER
        .running
        .compare_exchange(false, true, Ordering::AcqRel, Ordering::Relaxed)
        .ok()?;
    WRITER.halt.store(false, Ordering::Relaxed);
    WRITER.drained.store(false, Ordering::Release);
    // SAFETY: zeroed sigset_t values (valid to fill in) filled by
    // sigemptyset/sigaddset and pthread_sigmask on this thread only; the
    // old mask comes back below.
    let old = unsafe {
        let (mut set, mut old): (libc::sigset_t, libc::sigset_t) =
            (std::mem::zeroed(), std::mem::zeroed());
        libc::sigemptyset(&mut set);
        for sig in crate::supervise::signals::STOP_SIGNALS {
            libc::sigaddset(&mut set, sig);
        }
        libc::pthread_sigmask(libc::SIG_BLOCK, &set, &mut old);
        old
    };
    let spawned = std::thread::Builder::new()
        .name(name.into())
        .spawn(move || {
            IS_WRITER.with(|w| w.set(true));
            let mark = WriterThread(());
            work(&mark)
        });
    // SAFETY: the mask saved above, back on this thread.
    unsafe { libc::pthread_sigmask(libc::SIG_SETMASK, &old, std::ptr::null_mut()) };
    if spawned.is_err() {
        WRITER.running.store(false, Ordering::Release);
    }
    Some(spawned)
}

impl WriterThread {
    /// An ending process asks for the queue: write it out, then
    /// [`WriterThread::drained`].
    #[inline]
    pub fn halt_asked(&self) -> bool {
        WRITER.halt.load(Ordering::Acquire)
    }

    /// Everything the queue held is written (or failed to be).
    pub fn drained(&self) {
        WRITER.drained.store(true, Ordering::Release);
    }
}

impl Drop for WriterThread {
    fn drop(&mut self) {
        IS_WRITER.with(|w| w.set(false));
        WRITER.running.store(false, Ordering::Release);
    }
}

/// Ask the writer thread, if there is one and it is not this thread, to
/// write its queue, and wait until it has (async-signal-safe: atomics and
/// nanosleep).
fn drain_writer() {
    if !WRITER.running.load(Ordering::Acquire) || IS_WRITER.with(Cell::get) {
        return;
    }
    WRITER.halt.store(true, Ordering::Release);
    let ms = libc::timespec {
        tv_sec: 0,
        tv_nsec: 1_000_000,
    };
    for _ in 0..DRAIN_LIMIT_MS {
        if WRITER.drained.load(Ordering::Acquire) || !WRITER.running.load(Ordering::Acquire) {
            return;
        }
        // SAFETY: nanosleep(2) with a valid timespec is async-signal-safe.
        unsafe { libc::nanosleep(&ms, std::ptr::null_mut()) };
    }
}

/// On `signal`, once `armed` is set (by the first stop signal): write the
/// rows held in memory and end the process with `status`, at once. What
/// `signal_hook::flag::register_conditional_shutdown` does, with the rows
/// written first.
pub fn shutdown_on(
    signal: c_int,
    status: c_int,
    armed: std::sync::Arc<AtomicBool>,
) -> std::io::Result<()> {
    let action = move || {
        if armed.load(Ordering::SeqCst) {
            let _ = write_held();
            // SAFETY: _exit is async-signal-safe.
            unsafe { libc::_exit(status) }
        }
    };
    // SAFETY: the action only loads atomics and calls pwrite and _exit,
    // all async-signal-safe, and allocates nothing.
    unsafe { signal_hook::low_level::register(signal, action) }?;
    Ok(())
}

// ---- messages without allocation ---------------------------------------

struct Msg {
    buf: [u8; 2048],
    len: usize,
}

impl Msg {
    fn new() -> Msg {
        Msg {
            buf: [0; 2048],
            len: 0,
        }
    }

    fn push(&mut self, s: &[u8]) -> &mut Self {
        let n = s.len().min(self.buf.len() - self.len);
        self.buf[self.len..self.len + n].copy_from_slice(&s[..n]);
        self.len += n;
        self
    }

    fn time(&mut self, t: f64) -> &mut Self {
        // the communication time, rounded as execution::tidy_time does
        let r = (t * 1e9).round() / 1e9;
        let t = if (r - t).abs() <= 1e-12 * t.abs().max(1.0) {
            r
        } else {
            t
        };
        let mut b = ryu::Buffer::new();
        let s = b.format(t);
        let s = s.strip_suffix(".0").unwrap_or(s);
        self.push(s.as_bytes())
    }

    fn call_of(&mut self, s: &Slot) -> &mut Self {
        self.push(b"error: ")
            .push(s.element.get())
            .push(b": ")
            .push(s.call.get())
    }

    /// Where the results are, after writing the rows held in memory.
    fn results(&mut self) -> &mut Self {
        let path = NOTE_PATH.get();
        if path.is_empty() {
            return self;
        }
        // first: a writer thread's queue goes to the file in it
        let held = write_held();
        let mut rows = NOTE_ROWS.load(Ordering::Relaxed);
        let mut t = f64::from_bits(NOTE_TIME.load(Ordering::Relaxed));
        match held {
            Ok(Some((held, last))) => {
                rows += held;
                t = last;
            }
            Ok(None) => {}
            Err(()) => {
                self.push(b"\nthe rows held in memory could not be written to ")
                    .push(path);
            }
        }
        if rows == 0 {
            self.push(b"\n")
                .push(path)
                .push(b" holds the header only (no row was computed)")
        } else {
            self.push(b"\nthe results up to t = ")
                .time(t)
                .push(b" s are in ")
                .push(path)
        }
    }

    /// Write to stderr and end the process with status 1.
    fn die(&mut self) -> ! {
        self.push(b"\n");
        let mut off = 0;
        while off < self.len {
            // SAFETY: write(2) on fd 2 with a pointer/length inside buf.
            let n = unsafe { libc::write(2, self.buf[off..].as_ptr().cast(), self.len - off) };
            if n <= 0 {
                break;
            }
            off += n as usize;
        }
        // SAFETY: _exit is async-signal-safe and ends the process at once
        // (no atexit handlers, no destructors of a broken FMU).
        unsafe { libc::_exit(1) }
    }
}

fn signal_text(sig: c_int) -> &'static [u8] {
    match sig {
        libc::SIGSEGV => b"SIGSEGV (segmentation fault: an invalid memory access)",
        libc::SIGBUS => b"SIGBUS (bus error: an invalid memory access)",
        libc::SIGFPE => b"SIGFPE (arithmetic fault, e.g. an integer division by zero)",
        libc::SIGILL => b"SIGILL (illegal instruction)",
        libc::SIGABRT => b"SIGABRT (the FMU called abort(), e.g. a failed assertion)",
        _ => b"a fatal signal",
    }
}

/// The slot of this thread if it is inside an in-process FMU call.
fn in_process_call() -> Option<&'static Slot> {
    let i = MINE.with(Cell::get);
    let s = TABLE.get(i)?;
    (s.active.load(Ordering::Acquire) && s.child.load(Ordering::Relaxed) == 0).then_some(s)
}

// ---- the handlers -------------------------------------------------------

const FAULTS: [c_int; 5] = [
    libc::SIGSEGV,
    libc::SIGBUS,
    libc::SIGFPE,
    libc::SIGILL,
    libc::SIGABRT,
];

/// The handlers that were there before ours, per signal of [`FAULTS`].
static PREVIOUS: [AtomicUsize; 5] = [const { AtomicUsize::new(0) }; 5];
static PREVIOUS_FLAGS: [AtomicI32; 5] = [const { AtomicI32::new(0) }; 5];

extern "C" fn on_fault(sig: c_int, info: *mut libc::siginfo_t, ctx: *mut libc::c_void) {
    if let Some(s) = in_process_call() {
        let mut m = Msg::new();
        m.call_of(s)
            .push(b" crashed at t = ")
            .time(f64::from_bits(s.time.load(Ordering::Relaxed)))
            .push(b" s: ")
            .push(signal_text(sig))
            .results()
            .die();
    }
    // Not inside an FMU call: a fault of the master itself. The rows held
    // in memory go out first (whole rows only: what was published), then
    // the signal to the handler that was there before (Rust's
    // stack-overflow report), or the default action, letting the fault
    // happen again.
    let _ = write_held();
    let Some(k) = FAULTS.iter().position(|&f| f == sig) else {
        return;
    };
    let prev = PREVIOUS[k].load(Ordering::Relaxed);
    let flags = PREVIOUS_FLAGS[k].load(Ordering::Relaxed);
    if prev != libc::SIG_DFL && prev != libc::SIG_IGN {
        if flags & libc::SA_SIGINFO != 0 {
            // SAFETY: the previous handler was installed with SA_SIGINFO and
            // takes these three arguments.
            let f: extern "C" fn(c_int, *mut libc::siginfo_t, *mut libc::c_void) =
                unsafe { std::mem::transmute(prev) };
            f(sig, info, ctx);
        } else {
            // SAFETY: a plain handler takes the signal number.
            let f: extern "C" fn(c_int) = unsafe { std::mem::transmute(prev) };
            f(sig);
        }
        return;
    }
    // SAFETY: signal() and raise() are async-signal-safe.
    unsafe {
        libc::signal(sig, libc::SIG_DFL);
        if sig == libc::SIGABRT {
            libc::raise(sig);
        }
    }
}

extern "C" fn on_exit() {
    if let Some(s) = in_process_call() {
        let mut m = Msg::new();
        m.call_of(s)
            .push(b" ended the process (the FMU called exit()) at t = ")
            .time(f64::from_bits(s.time.load(Ordering::Relaxed)))
            .push(b" s")
            .results()
            .die();
    }
}

/// Whether [`install`] ran: only then does the watchdog end this process
/// for a hung in-process call (it always kills a hung host).
static IN_PROCESS: AtomicBool = AtomicBool::new(false);

/// Whether [`install`] ran in this process.
pub fn installed() -> bool {
    IN_PROCESS.load(Ordering::Acquire)
}

/// Start the watchdog (once per process): hung calls into FMUs hosted in
/// child processes are ended by killing the host; hung in-process calls
/// end this process only after [`install`].
pub fn start_watchdog() {
    static DONE: std::sync::Once = std::sync::Once::new();
    DONE.call_once(|| {
        let _ = std::thread::Builder::new()
            .name("fmu-watchdog".into())
            .spawn(watch);
    });
}

/// Install the crash handlers, the `exit()` hook and the watchdog, once
/// per process. The master binary calls it; a library user decides.
pub fn install() {
    static DONE: std::sync::Once = std::sync::Once::new();
    DONE.call_once(|| {
        IN_PROCESS.store(true, Ordering::Release);
        for (k, &sig) in FAULTS.iter().enumerate() {
            // SAFETY: a zeroed sigaction is a valid value to fill in; the
            // handler only touches preallocated statics, async-signal-safe
            // calls and stack memory; SA_ONSTACK lets it run on the
            // alternate stack Rust sets up for each thread (a stack
            // overflow inside an FMU is reported too).
            unsafe {
                let mut act: libc::sigaction = std::mem::zeroed();
                act.sa_sigaction = on_fault as *const () as usize;
                act.sa_flags = libc::SA_SIGINFO | libc::SA_ONSTACK;
                libc::sigemptyset(&mut act.sa_mask);
                let mut old: libc::sigaction = std::mem::zeroed();
                if libc::sigaction(sig, &act, &mut old) == 0 {
                    PREVIOUS[k].store(old.sa_sigaction, Ordering::Relaxed);
                    PREVIOUS_FLAGS[k].store(old.sa_flags, Ordering::Relaxed);
                }
            }
        }
        // SAFETY: registers a plain extern "C" fn; runs at exit().
        unsafe { libc::atexit(on_exit) };
    });
    start_watchdog();
}

/// The watchdog: a call whose sequence number has not moved for longer
/// than its limit is hung.
fn watch() {
    let mut seen = vec![(0u64, Instant::now()); SLOTS];
    loop {
        std::thread::sleep(WATCH_PERIOD);
        let now = Instant::now();
        for (s, (seq, since)) in TABLE.iter().zip(seen.iter_mut()) {
            if !s.claimed.load(Ordering::Relaxed) || !s.active.load(Ordering::Acquire) {
                continue;
            }
            let q = s.seq.load(Ordering::Relaxed);
            if q != *seq {
                *seq = q;
                *since = now;
                continue;
            }
            let limit = s.limit_ms.load(Ordering::Relaxed);
            if limit == u64::MAX || now.duration_since(*since) < Duration::from_millis(limit) {
                continue;
            }
            let child = s.child.load(Ordering::Relaxed);
            if child > 0 {
                s.timed_out.store(true, Ordering::Release);
                // SAFETY: kill(2) on the hosting child's pid; at worst the
                // pid is gone and the call fails.
                unsafe { libc::kill(child, libc::SIGKILL) };
                *since = now + Duration::from_secs(3600);
                continue;
            }
            if !IN_PROCESS.load(Ordering::Acquire) {
                continue;
            }
            let mut m = Msg::new();
            m.call_of(s)
                .push(b" did not return within ")
                .time(limit as f64 / 1000.0)
                .push(b" s (the call time limit, --call-timeout) at t = ")
                .time(f64::from_bits(s.time.load(Ordering::Relaxed)))
                .push(b" s")
                .results()
                .die();
        }
    }
}

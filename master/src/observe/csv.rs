//! Results as CSV: `time`, then `element.variable` columns, written as the
//! run goes.
//!
//! The guarantee: **the file never ends in a partial row, and whatever
//! ends the process in a way the master sees, every recorded row is in the
//! file first.** Rows are formatted into a block of memory and the block
//! goes to the file with one `write` of whole rows when it is full
//! ([`BLOCK`]), when its first row is [`BLOCK_AGE`] old, or at once when
//! rows come slower than one per [`SLOW_ROWS`] (then a write per row costs
//! nothing that matters). One write of a 2.3 kB row costs 4-5 us on the
//! 2-core virtual machine whatever the file system, a 128 KiB block about
//! 1 us per row's bytes (docs/master.md, Recording).
//!
//! The rows waiting in a block are registered with the fault handlers of
//! the process (`fmu::guard::HeldRows`, after
//! [`CsvObserver::note_in_fault_reports`] in a process that installed
//! them): a crash or `exit()` inside an FMU call, a hung call, a second
//! stop signal and a crash of the master's own code write them out before
//! the process ends, and the end of the
//! run and a stop at a macro step write them as usual. Only what the
//! process cannot see, SIGKILL (the OOM killer) or an FMU calling
//! `_exit()`, loses the rows of the block in memory: at most one block,
//! rows that came within [`BLOCK_AGE`] of each other; isolating that FMU
//! (`--isolate`) keeps even those, as the master then lives on. An
//! observer not registered so writes every row at once. Where a CPU is
//! spare the observer runs on a writer thread ([`super::writer`]), whose
//! queue the handlers have written out first.
//!
//! If a write fails (a full disk, a file size limit), the file is cut back
//! to the last whole row and the error says which time that row has. The
//! header is written when the file is created, before initialization, so
//! a run that fails there leaves a CSV with its header.
//!
//! The file is locked (an exclusive `flock`) while it is written: a second
//! run to the same file is refused at once instead of interleaving.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{self, Write};
use std::os::fd::{AsFd, BorrowedFd};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::Observer;
use crate::fmu::guard::HeldRows;

/// Bytes of rows a block holds before it is written (one write of 128 KiB
/// costs about a fifth of 56 writes of a row each here).
pub const BLOCK: usize = 128 * 1024;
/// The longest a row waits in memory while rows come fast.
pub const BLOCK_AGE: Duration = Duration::from_millis(50);
/// Rows that come at least this far apart are written one by one.
pub const SLOW_ROWS: Duration = Duration::from_millis(1);

/// Where the text goes: a writer that can be cut back to a length.
pub trait Sink: Write + Send {
    /// Drop everything after the first `len` bytes.
    fn cut(&mut self, len: u64) -> io::Result<()>;
    /// The file descriptor, for the fault handlers to write held rows to.
    fn fd(&self) -> Option<BorrowedFd<'_>> {
        None
    }
}

impl Sink for File {
    fn cut(&mut self, len: u64) -> io::Result<()> {
        if self.metadata()?.is_file() {
            self.set_len(len)?;
        }
        Ok(())
    }

    fn fd(&self) -> Option<BorrowedFd<'_>> {
        // a pipe or terminal has no offsets to write held rows at
        self.metadata()
            .is_ok_and(|m| m.is_file())
            .then(|| self.as_fd())
    }
}

impl<S: Sink> Sink for &mut S {
    fn cut(&mut self, len: u64) -> io::Result<()> {
        (**self).cut(len)
    }
}

impl Sink for Vec<u8> {
    fn cut(&mut self, len: u64) -> io::Result<()> {
        self.truncate(len as usize);
        Ok(())
    }
}

/// The two blocks rows are formatted into (one is written while the
/// handlers may still read the other).
enum Blocks {
    /// Not made yet: the first row says how long a row can be.
    None,
    Own([Vec<u8>; 2]),
    /// Registered with the fault handlers.
    Held(HeldRows),
}

impl Blocks {
    fn capacity(&self) -> usize {
        match self {
            Blocks::None => 0,
            Blocks::Own(b) => b[0].len(),
            Blocks::Held(h) => h.capacity(),
        }
    }

    fn tail(&mut self, k: usize, from: usize) -> &mut [u8] {
        match self {
            Blocks::None => &mut [],
            Blocks::Own(b) => &mut b[k][from..],
            Blocks::Held(h) => h.tail(k, from),
        }
    }

    fn head(&self, k: usize, len: usize) -> &[u8] {
        match self {
            Blocks::None => &[],
            Blocks::Own(b) => &b[k][..len],
            Blocks::Held(h) => h.head(k, len),
        }
    }
}

/// Writes the first `n_columns` columns of each row (the layout's recorded
/// ones; later columns may be there for plots only).
pub struct CsvObserver<W: Sink = File> {
    /// Declared before `out`: the handlers let go of the held rows before
    /// the file closes.
    blocks: Blocks,
    out: Option<W>,
    path: Option<PathBuf>,
    n_columns: Option<usize>,
    /// The block rows go to, the bytes of whole rows in it, how many and
    /// the last one's time.
    block: usize,
    pending: usize,
    pending_rows: u64,
    pending_time: f64,
    /// When the block's first row and the last row came.
    block_since: Instant,
    last_row_at: Option<Instant>,
    /// Rows may wait in a block (else each is written at once).
    in_blocks: bool,
    /// [`BLOCK_AGE`] and [`SLOW_ROWS`] (the tests set their own).
    block_age: Duration,
    slow_rows: Duration,
    /// Rows wait in blocks of the observer's own (the tests of the
    /// blocks, where no handler is registered).
    #[cfg(test)]
    own_blocks: bool,
    /// Bytes of whole rows (and the header) in the file.
    committed: u64,
    rows: u64,
    last_time: Option<f64>,
    header_written: bool,
    /// Tell the crash reports of this process where the rows are, and let
    /// its handlers write the held ones.
    crash_notes: bool,
}

/// Why the results file cannot be written.
fn named(path: Option<&Path>, e: io::Error) -> io::Error {
    match path {
        Some(p) => io::Error::new(e.kind(), format!("{}: {e}", p.display())),
        None => e,
    }
}

impl CsvObserver<File> {
    /// Create (or empty) `path` and take the lock on it. A file another
    /// run is writing is refused.
    pub fn create(path: &Path, n_columns: Option<usize>) -> io::Result<Self> {
        let file = OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .map_err(|e| named(Some(path), e))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                return Err(io::Error::new(
                    io::ErrorKind::ResourceBusy,
                    format!(
                        "{}: another run is writing this file (it holds the lock); \
                         choose another --out",
                        path.display()
                    ),
                ));
            }
            Err(TryLockError::Error(e)) if e.kind() == io::ErrorKind::Unsupported => {}
            Err(TryLockError::Error(e)) => return Err(named(Some(path), e)),
        }
        let mut obs = CsvObserver::new(file, n_columns);
        obs.path = Some(path.to_path_buf());
        obs.out
            .as_mut()
            .map_or(Ok(()), |f| f.cut(0))
            .map_err(|e| named(Some(path), e))?;
        Ok(obs)
    }
}

impl<W: Sink> CsvObserver<W> {
    pub fn new(writer: W, n_columns: Option<usize>) -> Self {
        CsvObserver {
            blocks: Blocks::None,
            out: Some(writer),
            path: None,
            n_columns,
            block: 0,
            pending: 0,
            pending_rows: 0,
            pending_time: 0.0,
            block_since: Instant::now(),
            last_row_at: None,
            in_blocks: false,
            block_age: BLOCK_AGE,
            slow_rows: SLOW_ROWS,
            #[cfg(test)]
            own_blocks: false,
            committed: 0,
            rows: 0,
            last_time: None,
            header_written: false,
            crash_notes: false,
        }
    }

    /// Rows complete in the file (rows held in memory are not counted
    /// before [`Observer::finish`] writes them).
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// The time of the last row complete in the file (`None`: the header
    /// only).
    pub fn written_until(&self) -> Option<f64> {
        self.last_time
    }

    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// Let the fault reports of this process (`fmu::guard`) say where the
    /// rows are and up to which time they go; where the process installed
    /// its fault handlers, rows then wait in blocks, which the handlers
    /// write out.
    pub fn note_in_fault_reports(&mut self) {
        self.crash_notes = true;
        if let Some(p) = &self.path {
            crate::fmu::guard::note_results(p);
        }
    }

    /// The inner writer, everything written.
    pub fn into_inner(mut self) -> io::Result<W> {
        self.finish()?;
        self.out
            .take()
            .ok_or_else(|| io::Error::other("CSV writer lost"))
    }

    /// Write the header now (before the run initializes), so a failed
    /// initialization still leaves it.
    pub fn write_header(&mut self, names: &[String]) -> io::Result<()> {
        if self.header_written {
            return Ok(());
        }
        let n = self.n_columns.unwrap_or(names.len()).min(names.len());
        self.n_columns = Some(n);
        let mut text = b"time".to_vec();
        for name in &names[..n] {
            text.push(b',');
            push_field(&mut text, name);
        }
        text.push(b'\n');
        let Some(out) = self.out.as_mut() else {
            return Err(io::Error::other("the CSV file is closed"));
        };
        if let Err(e) = out.write_all(&text) {
            let _ = out.cut(0);
            self.out = None;
            return Err(named(self.path.as_deref(), e));
        }
        self.committed = text.len() as u64;
        self.header_written = true;
        Ok(())
    }

    /// The blocks for rows of up to `longest` bytes, registered with the
    /// fault handlers where that is asked for and possible.
    fn make_blocks(&mut self, longest: usize) {
        // the old blocks let go of the handlers first
        self.blocks = Blocks::None;
        let capacity = BLOCK + longest;
        let held = match &self.out {
            Some(out)
                if self.holds_rows()
                    && self.committed + capacity as u64 <= HeldRows::MAX_OFFSET =>
            {
                out.fd().and_then(|fd| HeldRows::new(fd, capacity))
            }
            _ => None,
        };
        self.in_blocks = held.is_some();
        #[cfg(test)]
        {
            self.in_blocks |= self.own_blocks;
        }
        self.blocks = match held {
            Some(h) => Blocks::Held(h),
            None => Blocks::Own([vec![0; capacity], vec![0; capacity]]),
        };
    }

    /// Publish the block's whole rows to the fault handlers.
    fn hold(&self) {
        if let Blocks::Held(h) = &self.blocks {
            h.hold(
                self.block,
                self.pending,
                self.committed,
                self.pending_rows,
                self.pending_time,
            );
        }
    }

    /// Write the block's rows with one write (a loop only if the kernel
    /// takes part of it); on failure cut the file back to the last whole
    /// row written and close it.
    fn write_block(&mut self) -> io::Result<()> {
        if self.pending == 0 {
            return Ok(());
        }
        let Some(out) = self.out.as_mut() else {
            return Err(io::Error::other("the CSV file is closed"));
        };
        let text = self.blocks.head(self.block, self.pending);
        let mut done = 0;
        let failure = loop {
            if done == text.len() {
                break None;
            }
            match out.write(&text[done..]) {
                Ok(0) => break Some(io::Error::from(io::ErrorKind::WriteZero)),
                Ok(n) => done += n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => break Some(e),
            }
        };
        let Some(e) = failure else {
            self.committed += self.pending as u64;
            self.rows += self.pending_rows;
            self.last_time = Some(self.pending_time);
            self.block ^= 1;
            self.pending = 0;
            self.pending_rows = 0;
            self.hold();
            if self.crash_notes {
                crate::fmu::guard::note_written(self.rows, self.pending_time);
            }
            if self.in_blocks
                && self.committed + self.blocks.capacity() as u64 > HeldRows::MAX_OFFSET
            {
                // past what the handlers can address: a write per row
                self.make_blocks(self.blocks.capacity() - BLOCK);
            }
            return Ok(());
        };
        // keep the whole rows of what went out
        let whole = text[..done]
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |p| p + 1);
        let kept = &text[..whole];
        self.rows += kept.iter().filter(|&&b| b == b'\n').count() as u64;
        if let Some(row) = kept[..whole.saturating_sub(1)]
            .rsplit(|&b| b == b'\n')
            .next()
            .filter(|r| !r.is_empty())
        {
            let time = row.split(|&b| b == b',').next().unwrap_or(row);
            self.last_time = std::str::from_utf8(time).ok().and_then(|t| t.parse().ok());
        }
        self.committed += whole as u64;
        let _ = out.cut(self.committed);
        let ends = match self.last_time {
            Some(t) => format!("the file ends with the row at t = {t} s"),
            None => "the file holds the header only".into(),
        };
        let e = io::Error::new(e.kind(), format!("{e}; {ends}"));
        // nothing more goes to a file that failed; the handlers let go of
        // it before it closes
        self.pending = 0;
        self.blocks = Blocks::None;
        self.out = None;
        Err(named(self.path.as_deref(), e))
    }
}

/// A header field, quoted when it needs to be (RFC 4180).
fn push_field(text: &mut Vec<u8>, s: &str) {
    if s.contains([',', '"', '\n', '\r']) {
        text.push(b'"');
        for b in s.bytes() {
            if b == b'"' {
                text.push(b'"');
            }
            text.push(b);
        }
        text.push(b'"');
    } else {
        text.extend_from_slice(s.as_bytes());
    }
}

impl<W: Sink> Observer for CsvObserver<W> {
    fn start(&mut self, names: &[String]) -> io::Result<()> {
        self.write_header(names)
    }

    fn sample(&mut self, t: f64, row: &[f64]) -> io::Result<()> {
        self.sample_at(t, row, Instant::now())
    }

    fn finish(&mut self) -> io::Result<()> {
        self.write_block()?;
        match self.out.as_mut() {
            Some(out) => out.flush().map_err(|e| named(self.path.as_deref(), e)),
            None => Ok(()),
        }
    }
}

impl<W: Sink> CsvObserver<W> {
    /// [`Observer::sample`] of a row that came at `now` (a writer thread
    /// passes on when the run recorded it).
    pub fn sample_at(&mut self, t: f64, row: &[f64], now: Instant) -> io::Result<()> {
        if self.out.is_none() {
            return Err(io::Error::other("the CSV file is closed"));
        }
        let n = self.n_columns.unwrap_or(row.len()).min(row.len());
        // the row is written in place into the block, which always has
        // room for the longest row possible: no capacity check per value
        let longest = (n + 1) * (MAX_F64_TEXT + 1);
        if self.blocks.capacity() < longest {
            self.write_block()?;
            self.make_blocks(longest);
        }
        let mut buf = zmij::Buffer::new();
        let text = self.blocks.tail(self.block, self.pending);
        let mut end = put_f64(text, 0, &mut buf, t);
        for &v in &row[..n] {
            text[end] = b',';
            end = put_f64(text, end + 1, &mut buf, v);
        }
        text[end] = b'\n';
        if self.pending == 0 {
            self.block_since = now;
        }
        self.pending += end + 1;
        self.pending_rows += 1;
        self.pending_time = t;
        self.hold();
        let slow = self
            .last_row_at
            .is_none_or(|last| now.duration_since(last) >= self.slow_rows);
        self.last_row_at = Some(now);
        if !self.in_blocks
            || slow
            || self.pending + longest > self.blocks.capacity()
            || now.duration_since(self.block_since) >= self.block_age
        {
            self.write_block()?;
        }
        Ok(())
    }

    /// Write the block if its first row came [`BLOCK_AGE`] before `now`
    /// (a writer thread between rows: the file stays current while the
    /// run is inside a long step).
    pub fn write_if_old(&mut self, now: Instant) -> io::Result<()> {
        if self.pending > 0 && now.duration_since(self.block_since) >= self.block_age {
            self.write_block()?;
        }
        Ok(())
    }

    /// The columns after `time` a row has in the file (known once the
    /// header is written).
    pub fn columns(&self) -> Option<usize> {
        self.n_columns
    }

    /// Rows may wait in blocks that the fault handlers of the process
    /// write out (`note_in_fault_reports`, the handlers installed, a
    /// regular file): what the blocks and a writer thread need.
    pub fn holds_rows(&self) -> bool {
        self.crash_notes
            && crate::fmu::guard::installed()
            && self.out.as_ref().is_some_and(|o| o.fd().is_some())
    }
}

impl<W: Sink> Drop for CsvObserver<W> {
    /// The rows still held (a run that did not finish, a panic) go out.
    fn drop(&mut self) {
        let _ = self.write_block();
    }
}

/// The longest text [`put_f64`] writes: `-2.2250738585072014e-308`.
const MAX_F64_TEXT: usize = 24;

/// Write the shortest text of `v` that reads back as `v` bit for bit
/// (`NaN`, `inf`, `-inf` for non-finite) at `text[at..]`, as `ryu` writes
/// it: `1.5`, `0.001`, `-2.5e-7`, `1e16`, and integers without `.0`.
/// Returns where the text ends. `text[at..]` holds at least
/// [`MAX_F64_TEXT`] bytes.
///
/// zmij (Schubfach, about half of ryu's instructions per value) writes the
/// same digits; it writes a positive exponent (|v| >= 1e16) as `e+16`, so
/// the `+` is dropped: the files stay byte for byte what they were.
#[inline]
fn put_f64(text: &mut [u8], at: usize, buf: &mut zmij::Buffer, v: f64) -> usize {
    if !v.is_finite() || v.abs() >= 1e16 {
        return put_rare_f64(text, at, buf, v);
    }
    let s = buf.format_finite(v).as_bytes();
    // "1.0" -> "1": shorter files, same value
    let n = match s {
        [.., b'.', b'0'] => s.len() - 2,
        _ => s.len(),
    };
    let window: &mut [u8; MAX_F64_TEXT] = (&mut text[at..at + MAX_F64_TEXT])
        .try_into()
        .expect("MAX_F64_TEXT bytes");
    copy_short(window, &s[..n]);
    at + n
}

/// `src` (at most [`MAX_F64_TEXT`] bytes) to the start of `dst` as two
/// fixed-size copies that overlap, not a call of `memcpy` for a few bytes
/// (that call was a third of the formatting's own instructions a value).
#[inline(always)]
fn copy_short(dst: &mut [u8; MAX_F64_TEXT], src: &[u8]) {
    let n = src.len();
    if n >= 16 {
        dst[..16].copy_from_slice(&src[..16]);
        dst[n - 8..n].copy_from_slice(&src[n - 8..]);
    } else if n >= 8 {
        dst[..8].copy_from_slice(&src[..8]);
        dst[n - 8..n].copy_from_slice(&src[n - 8..]);
    } else if n >= 4 {
        dst[..4].copy_from_slice(&src[..4]);
        dst[n - 4..n].copy_from_slice(&src[n - 4..]);
    } else if n >= 2 {
        dst[..2].copy_from_slice(&src[..2]);
        dst[n - 2..n].copy_from_slice(&src[n - 2..]);
    } else if n == 1 {
        dst[0] = src[0];
    }
}

/// [`put_f64`] of the values that are not finite or have a positive
/// exponent (|v| >= 1e16), out of line.
#[cold]
#[inline(never)]
fn put_rare_f64(text: &mut [u8], at: usize, buf: &mut zmij::Buffer, v: f64) -> usize {
    let s: &[u8] = if v.is_finite() {
        let s = buf.format_finite(v).as_bytes();
        if let Some(p) = s.iter().position(|&b| b == b'+') {
            text[at..at + p].copy_from_slice(&s[..p]);
            text[at + p..at + s.len() - 1].copy_from_slice(&s[p + 1..]);
            return at + s.len() - 1;
        }
        s.strip_suffix(b".0").unwrap_or(s)
    } else if v.is_nan() {
        b"NaN"
    } else if v > 0.0 {
        b"inf"
    } else {
        b"-inf"
    };
    text[at..at + s.len()].copy_from_slice(s);
    at + s.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_rows() {
        let mut obs = CsvObserver::new(Vec::new(), Some(2));
        obs.start(&["a.x".into(), "b.y".into(), "plot.only".into()])
            .unwrap();
        obs.sample(0.0, &[1.0, 0.5, 9.0]).unwrap();
        obs.sample(0.001, &[f64::NAN, -2.5e-7, 9.0]).unwrap();
        let text = String::from_utf8(obs.into_inner().unwrap()).unwrap();
        assert_eq!(text, "time,a.x,b.y\n0,1,0.5\n0.001,NaN,-2.5e-7\n");
    }

    /// The text of every kind of value is ryu's (the files do not change
    /// with the formatter) and reads back as the same bits.
    #[test]
    fn values_read_back_exactly_as_ryu_writes_them() {
        let mut values = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            0.001,
            2.8,
            60.0,
            1e15,
            1e16,
            1e17,
            -1e22,
            1.5e300,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            1e-7,
            -2.5e-7,
            123456.789,
            1e-300,
        ];
        // and a spread of bit patterns (xorshift), every exponent
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            values.push(f64::from_bits(x));
        }
        let mut r = ryu::Buffer::new();
        let mut z = zmij::Buffer::new();
        for v in values.into_iter().filter(|v| v.is_finite()) {
            let mut text = [0u8; MAX_F64_TEXT];
            let end = put_f64(&mut text, 0, &mut z, v);
            let text = std::str::from_utf8(&text[..end]).unwrap();
            let ryu = r.format_finite(v);
            assert_eq!(text, ryu.strip_suffix(".0").unwrap_or(ryu), "{v:e}");
            assert_eq!(
                text.parse::<f64>().unwrap().to_bits(),
                v.to_bits(),
                "{text}"
            );
        }
    }

    /// A disk that fills up after `room` bytes: the write that does not fit
    /// writes part of its block, then fails, as write(2) does.
    struct FullDisk {
        data: Vec<u8>,
        room: usize,
    }

    impl Write for FullDisk {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            let free = self.room - self.data.len();
            if free == 0 {
                return Err(io::Error::from_raw_os_error(28));
            }
            let n = buf.len().min(free);
            self.data.extend_from_slice(&buf[..n]);
            Ok(n)
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    impl Sink for FullDisk {
        fn cut(&mut self, len: u64) -> io::Result<()> {
            self.data.truncate(len as usize);
            Ok(())
        }
    }

    /// A sink the test can read while the observer writes to it.
    #[derive(Clone, Default)]
    struct Shared(std::sync::Arc<std::sync::Mutex<Vec<u8>>>);

    impl Shared {
        fn text(&self) -> String {
            String::from_utf8(self.0.lock().unwrap().clone()).unwrap()
        }
    }

    impl Write for Shared {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    impl Sink for Shared {
        fn cut(&mut self, len: u64) -> io::Result<()> {
            self.0.lock().unwrap().truncate(len as usize);
            Ok(())
        }
    }

    /// An observer whose rows wait in its own blocks; rows closer than
    /// `slow` count as fast (wide margins: a busy machine may pause a test
    /// thread for milliseconds), blocks never get too old.
    fn in_blocks<W: Sink>(sink: W, slow: Duration) -> CsvObserver<W> {
        let mut obs = CsvObserver::new(sink, None);
        obs.own_blocks = true;
        obs.slow_rows = slow;
        obs.block_age = Duration::from_secs(3600);
        obs
    }

    /// Rows that come fast wait in the block, whole, until it is full, old
    /// or the run ends; the first row and a row after a pause go at once.
    #[test]
    fn fast_rows_wait_in_blocks_slow_ones_go_at_once() {
        let slow = Duration::from_millis(300);
        let sink = Shared::default();
        let mut obs = in_blocks(sink.clone(), slow);
        obs.start(&["a.x".into()]).unwrap();
        obs.sample(0.0, &[1.0]).unwrap();
        assert_eq!(sink.text(), "time,a.x\n0,1\n", "the first row at once");
        obs.sample(0.001, &[2.0]).unwrap();
        obs.sample(0.002, &[3.0]).unwrap();
        assert_eq!(sink.text(), "time,a.x\n0,1\n", "fast rows wait");
        assert_eq!(obs.rows(), 1);
        std::thread::sleep(slow);
        obs.sample(0.003, &[4.0]).unwrap();
        assert_eq!(
            sink.text(),
            "time,a.x\n0,1\n0.001,2\n0.002,3\n0.003,4\n",
            "a row after a pause goes at once, with the ones before"
        );
        obs.sample(0.004, &[5.0]).unwrap();
        obs.finish().unwrap();
        assert!(sink.text().ends_with("0.003,4\n0.004,5\n"));
        assert_eq!((obs.rows(), obs.written_until()), (5, Some(0.004)));
        // a full block goes out by itself: rows of ~25 bytes, BLOCK / 20
        // of them
        let sink = Shared::default();
        let mut obs = in_blocks(sink.clone(), Duration::from_secs(3600));
        obs.start(&["a.x".into()]).unwrap();
        let n = BLOCK / 20;
        for k in 0..n {
            obs.sample(k as f64 * 1e-3, &[std::f64::consts::PI])
                .unwrap();
        }
        assert!(obs.rows() > 1 && obs.rows() < n as u64, "{}", obs.rows());
        let text = sink.text();
        assert!(text.ends_with('\n') && text.lines().count() as u64 == obs.rows() + 1);
        drop(obs);
        assert_eq!(sink.text().lines().count(), n + 1, "dropped: all written");
    }

    /// A block that does not fit writes part of itself: the file keeps the
    /// whole rows of that part, and the error names the last one's time.
    #[test]
    fn a_full_disk_in_the_middle_of_a_block_keeps_its_whole_rows() {
        // header 9 bytes, rows "0.00N,1.5\n" 10: the first row goes at
        // once, the next three wait; room for two and a half of them
        let mut disk = FullDisk {
            data: Vec::new(),
            room: 9 + 10 + 2 * 10 + 5,
        };
        {
            let mut obs = in_blocks(&mut disk, Duration::from_secs(3600));
            obs.start(&["a.x".into()]).unwrap();
            for k in 1..=4 {
                obs.sample(k as f64 * 1e-3, &[1.5]).unwrap();
            }
            assert_eq!(obs.rows(), 1);
            let err = obs.finish().unwrap_err();
            assert!(
                err.to_string().contains("ends with the row at t = 0.003 s"),
                "{err}"
            );
            assert_eq!((obs.rows(), obs.written_until()), (3, Some(0.003)));
            assert!(obs.sample(0.005, &[1.5]).is_err(), "closed after a failure");
        }
        assert_eq!(
            String::from_utf8(disk.data).unwrap(),
            "time,a.x\n0.001,1.5\n0.002,1.5\n0.003,1.5\n"
        );
    }

    #[test]
    fn a_full_disk_leaves_whole_rows_and_says_which() {
        // the header "time,a.x\n" is 9 bytes, each row "0.00N,1.5\n" 10:
        // room for the header, two rows and half of the third
        let mut disk = FullDisk {
            data: Vec::new(),
            room: 9 + 2 * 10 + 5,
        };
        {
            let mut obs = CsvObserver::new(&mut disk, None);
            obs.start(&["a.x".into()]).unwrap();
            obs.sample(0.001, &[1.5]).unwrap();
            obs.sample(0.002, &[1.5]).unwrap();
            let err = obs.sample(0.003, &[1.5]).unwrap_err();
            assert!(
                err.to_string().contains("ends with the row at t = 0.002 s"),
                "{err}"
            );
            assert_eq!(obs.written_until(), Some(0.002));
            assert_eq!(obs.rows(), 2);
            assert!(obs.sample(0.004, &[1.5]).is_err(), "closed after a failure");
        }
        assert_eq!(
            String::from_utf8(disk.data).unwrap(),
            "time,a.x\n0.001,1.5\n0.002,1.5\n"
        );
    }
}

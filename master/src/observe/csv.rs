//! Results as CSV: `time`, then `element.variable` columns, written as the
//! run goes.
//!
//! The guarantee: **every recorded row is complete in the file before the
//! next macro step's FMU calls**, and the file never ends in a partial
//! row. One mechanism gives it: the rows recorded at a communication point
//! are formatted into one block of text, and the block goes to the file
//! with one `write` before [`Observer::sample`] returns; the file then
//! holds it (the kernel does, whatever becomes of the process: a crash
//! inside an FMU, a signal, a watchdog ending a hang). If the write fails
//! (a full disk, a file size limit), the file is cut back to the last whole
//! row and the error says which time that row has. The header is written
//! when the file is created, before initialization, so a run that fails
//! there leaves a CSV with its header.
//!
//! The file is locked (an exclusive `flock`) while it is written: a second
//! run to the same file is refused at once instead of interleaving.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use super::Observer;

/// Where the text goes: a writer that can be cut back to a length.
pub trait Sink: Write + Send {
    /// Drop everything after the first `len` bytes.
    fn cut(&mut self, len: u64) -> io::Result<()>;
}

impl Sink for File {
    fn cut(&mut self, len: u64) -> io::Result<()> {
        if self.metadata()?.is_file() {
            self.set_len(len)?;
        }
        Ok(())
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

/// Writes the first `n_columns` columns of each row (the layout's recorded
/// ones; later columns may be there for plots only).
pub struct CsvObserver<W: Sink = File> {
    out: Option<W>,
    text: Vec<u8>,
    path: Option<PathBuf>,
    n_columns: Option<usize>,
    /// Bytes of whole rows (and the header) in the file.
    committed: u64,
    rows: u64,
    last_time: Option<f64>,
    header_written: bool,
    /// Tell the crash reports of this process where the rows are.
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
            out: Some(writer),
            text: Vec::with_capacity(1 << 12),
            path: None,
            n_columns,
            committed: 0,
            rows: 0,
            last_time: None,
            header_written: false,
            crash_notes: false,
        }
    }

    /// Rows complete in the file.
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
    /// rows are and up to which time they go.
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
        self.text.clear();
        self.text.extend_from_slice(b"time");
        for name in &names[..n] {
            self.text.push(b',');
            push_field(&mut self.text, name);
        }
        self.text.push(b'\n');
        self.commit(self.text.len())?;
        self.header_written = true;
        Ok(())
    }

    /// Write the block in `text[..len]` with one write; on failure cut
    /// the file back to the whole rows before it.
    fn commit(&mut self, len: usize) -> io::Result<()> {
        let Some(out) = self.out.as_mut() else {
            return Err(io::Error::other("the CSV file is closed"));
        };
        match out.write_all(&self.text[..len]) {
            Ok(()) => {
                self.committed += len as u64;
                Ok(())
            }
            Err(e) => {
                let _ = out.cut(self.committed);
                let ends = match self.last_time {
                    Some(t) => format!("the file ends with the row at t = {t} s"),
                    None => "the file holds the header only".into(),
                };
                let e = io::Error::new(e.kind(), format!("{e}; {ends}"));
                // nothing more goes to a file that failed
                self.out = None;
                Err(named(self.path.as_deref(), e))
            }
        }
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
        let n = self.n_columns.unwrap_or(row.len()).min(row.len());
        let mut buf = zmij::Buffer::new();
        // the row is written into `text` in place (it only grows, to the
        // longest row possible, once): no capacity check per value
        let longest = (n + 1) * (MAX_F64_TEXT + 1);
        if self.text.len() < longest {
            self.text.resize(longest, 0);
        }
        let text = &mut self.text[..];
        let mut end = put_f64(text, 0, &mut buf, t);
        for &v in &row[..n] {
            text[end] = b',';
            end = put_f64(text, end + 1, &mut buf, v);
        }
        text[end] = b'\n';
        self.commit(end + 1)?;
        self.rows += 1;
        self.last_time = Some(t);
        if self.crash_notes {
            crate::fmu::guard::note_row(t);
        }
        Ok(())
    }

    fn finish(&mut self) -> io::Result<()> {
        match self.out.as_mut() {
            Some(out) => out.flush().map_err(|e| named(self.path.as_deref(), e)),
            None => Ok(()),
        }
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
fn put_f64(text: &mut [u8], at: usize, buf: &mut zmij::Buffer, v: f64) -> usize {
    let s: &[u8] = if v.is_finite() {
        let s = buf.format_finite(v).as_bytes();
        if v.abs() >= 1e16
            && let Some(p) = s.iter().position(|&b| b == b'+')
        {
            text[at..at + p].copy_from_slice(&s[..p]);
            text[at + p..at + s.len() - 1].copy_from_slice(&s[p + 1..]);
            return at + s.len() - 1;
        }
        // "1.0" -> "1": shorter files, same value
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

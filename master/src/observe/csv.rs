//! Results as CSV: `time`, then `element.variable` columns, written as the
//! run goes. Rows are whole records and the file is flushed every
//! `flush_interval` of wall time and at the end, so a failed or interrupted
//! run leaves a valid CSV of what was computed.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::Observer;

/// Rows per block handed to the writer thread.
const BLOCK_ROWS: usize = 256;

/// Writes the first `n_columns` columns of each row (the layout's recorded
/// ones; later columns may be there for plots only).
///
/// The text is formatted and written on a thread of its own: the run only
/// copies each row into a block, and hands full blocks (or, every
/// `flush_interval`, partial ones) over; the writer flushes the file after
/// each block that comes at least `flush_interval` after the last flush,
/// and at the end.
pub struct CsvObserver<W: Write + Send + 'static = BufWriter<File>> {
    writer: Option<csv::Writer<W>>,
    thread: Option<JoinHandle<io::Result<csv::Writer<W>>>>,
    tx: Option<SyncSender<Vec<f64>>>,
    recycled: Option<Receiver<Vec<f64>>>,
    block: Vec<f64>,
    block_rows: usize,
    last_send: Instant,
    path: Option<PathBuf>,
    n_columns: Option<usize>,
    pub flush_interval: Duration,
    rows: u64,
}

impl CsvObserver<BufWriter<File>> {
    /// Create (truncate) `path`.
    pub fn create(path: &Path, n_columns: Option<usize>) -> io::Result<Self> {
        let file = File::create(path)
            .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", path.display())))?;
        let mut obs = CsvObserver::new(BufWriter::with_capacity(1 << 16, file), n_columns);
        obs.path = Some(path.to_path_buf());
        Ok(obs)
    }
}

impl<W: Write + Send + 'static> CsvObserver<W> {
    pub fn new(writer: W, n_columns: Option<usize>) -> Self {
        CsvObserver {
            writer: Some(
                csv::WriterBuilder::new()
                    .buffer_capacity(1 << 16)
                    .from_writer(writer),
            ),
            thread: None,
            tx: None,
            recycled: None,
            block: Vec::new(),
            block_rows: 0,
            last_send: Instant::now(),
            path: None,
            n_columns,
            flush_interval: Duration::from_millis(500),
            rows: 0,
        }
    }

    pub fn rows(&self) -> u64 {
        self.rows
    }

    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// The inner writer, everything written and flushed.
    pub fn into_inner(mut self) -> io::Result<W> {
        self.finish()?;
        let w = self
            .writer
            .take()
            .ok_or_else(|| io::Error::other("CSV writer lost"))?;
        w.into_inner().map_err(|e| io::Error::other(e.to_string()))
    }

    fn send_block(&mut self) -> io::Result<()> {
        if self.block_rows == 0 {
            return Ok(());
        }
        let next = self
            .recycled
            .as_ref()
            .and_then(|r| r.try_recv().ok())
            .unwrap_or_else(|| Vec::with_capacity(self.block.capacity()));
        let full = std::mem::replace(&mut self.block, next);
        self.block.clear();
        self.block_rows = 0;
        self.last_send = Instant::now();
        let sent = self
            .tx
            .as_ref()
            .map(|tx| tx.send(full).is_ok())
            .unwrap_or(false);
        if sent {
            Ok(())
        } else {
            // the writer thread stopped: its error says why
            self.join()
                .and(Err(io::Error::other("the CSV writer stopped")))
        }
    }

    fn join(&mut self) -> io::Result<()> {
        self.tx = None;
        if let Some(handle) = self.thread.take() {
            let w = handle
                .join()
                .map_err(|_| io::Error::other("the CSV writer thread panicked"))??;
            self.writer = Some(w);
        }
        Ok(())
    }
}

fn to_io(e: csv::Error) -> io::Error {
    io::Error::other(e.to_string())
}

/// The writer thread: format and write each block of rows (`width` values
/// per row, time first), flush when due, hand the block back.
fn write_blocks<W: Write>(
    mut writer: csv::Writer<W>,
    blocks: Receiver<Vec<f64>>,
    back: SyncSender<Vec<f64>>,
    width: usize,
    flush_interval: Duration,
) -> io::Result<csv::Writer<W>> {
    let mut buf = ryu::Buffer::new();
    let mut last_flush = Instant::now();
    for block in blocks {
        for row in block.chunks_exact(width) {
            for &v in row {
                writer.write_field(format_f64(&mut buf, v)).map_err(to_io)?;
            }
            writer.write_record(None::<&[u8]>).map_err(to_io)?;
        }
        if last_flush.elapsed() >= flush_interval {
            writer.flush()?;
            last_flush = Instant::now();
        }
        let _ = back.try_send(block);
    }
    writer.flush()?;
    Ok(writer)
}

impl<W: Write + Send + 'static> Observer for CsvObserver<W> {
    fn start(&mut self, names: &[String]) -> io::Result<()> {
        let n = self.n_columns.unwrap_or(names.len()).min(names.len());
        self.n_columns = Some(n);
        let mut writer = self
            .writer
            .take()
            .ok_or_else(|| io::Error::other("CSV observer started twice"))?;
        writer.write_field("time").map_err(to_io)?;
        for name in &names[..n] {
            writer.write_field(name).map_err(to_io)?;
        }
        writer.write_record(None::<&[u8]>).map_err(to_io)?;
        writer.flush()?;
        let (tx, rx) = sync_channel::<Vec<f64>>(4);
        let (back_tx, back_rx) = sync_channel::<Vec<f64>>(4);
        let interval = self.flush_interval;
        let width = n + 1;
        self.thread = Some(
            std::thread::Builder::new()
                .name("csv-writer".into())
                .spawn(move || write_blocks(writer, rx, back_tx, width, interval))?,
        );
        self.tx = Some(tx);
        self.recycled = Some(back_rx);
        self.block = Vec::with_capacity(BLOCK_ROWS * width);
        self.last_send = Instant::now();
        Ok(())
    }

    fn sample(&mut self, t: f64, row: &[f64]) -> io::Result<()> {
        let n = self.n_columns.unwrap_or(row.len());
        self.block.push(t);
        self.block.extend_from_slice(&row[..n]);
        self.block_rows += 1;
        self.rows += 1;
        if self.block_rows >= BLOCK_ROWS
            || (self.block_rows.is_multiple_of(16)
                && self.last_send.elapsed() >= self.flush_interval)
        {
            self.send_block()?;
        }
        Ok(())
    }

    fn finish(&mut self) -> io::Result<()> {
        if self.tx.is_some() {
            self.send_block()?;
        }
        self.join()?;
        if let Some(w) = self.writer.as_mut() {
            w.flush()?;
        }
        Ok(())
    }
}

/// Shortest round-trip text of `v` (`NaN`, `inf`, `-inf` for non-finite).
fn format_f64(buf: &mut ryu::Buffer, v: f64) -> &str {
    if v.is_finite() {
        let s = buf.format_finite(v);
        // "1.0" -> "1": shorter files, same value
        s.strip_suffix(".0").unwrap_or(s)
    } else if v.is_nan() {
        "NaN"
    } else if v > 0.0 {
        "inf"
    } else {
        "-inf"
    }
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
}

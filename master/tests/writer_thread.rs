//! The CSV written by a thread of its own (`observe::writer`) is the file
//! the run's thread writes, byte for byte, also when the queue between them
//! is full most of the time. (That no row is lost when the process ends in
//! a fault, with either writer, is tests/faults.rs.)

use std::path::Path;

use master::observe::{CsvObserver, CsvWriter, Observer};

/// Rows wide enough that the queue (1 MiB) holds only 32 of them, so the
/// run's side waits for the writer again and again; values of every kind
/// the formatter has (integers, tiny and huge exponents, NaN, infinities).
fn rows() -> (Vec<String>, Vec<(f64, Vec<f64>)>) {
    let columns = 4000;
    let names = (0..columns).map(|i| format!("e.v{i}")).collect();
    let special = [f64::NAN, f64::INFINITY, -f64::INFINITY, 0.0, -0.0, 1e300];
    let rows = (0..300u32)
        .map(|r| {
            let t = f64::from(r) * 1e-3;
            let row = (0..columns)
                .map(|c| match (r as usize + c) % 50 {
                    k if k < special.len() => special[k],
                    k if k < 20 => (c as f64) * 1e-7 - f64::from(r),
                    k => ((r as f64 + 1.0) * (c as f64 + 0.5)).sin() * 10f64.powi(k as i32 - 35),
                })
                .collect();
            (t, row)
        })
        .collect();
    (names, rows)
}

fn write(path: &Path, on_thread: bool) -> bool {
    let (names, rows) = rows();
    let mut csv = CsvObserver::create(path, None).unwrap();
    csv.note_in_fault_reports();
    let mut w = CsvWriter::new(csv, on_thread);
    w.start(&names).unwrap();
    for (t, row) in &rows {
        w.sample(*t, row).unwrap();
    }
    w.finish().unwrap();
    assert_eq!(w.rows(), rows.len() as u64);
    assert_eq!(w.written_until(), Some(0.299));
    // the thread's time on the rows is known once it ended
    assert_eq!(w.thread_busy().is_some(), w.on_thread());
    w.on_thread()
}

#[test]
fn a_writer_thread_writes_the_same_bytes() {
    // as the master binary does: the handlers that would ask the writer for
    // its queue are what lets rows wait anywhere but in the file
    master::fmu::guard::install();
    let dir = tempfile::tempdir().unwrap();
    let (here, there) = (dir.path().join("here.csv"), dir.path().join("thread.csv"));
    assert!(!write(&here, false));
    assert!(write(&there, true), "no writer thread was made");
    let (a, b) = (
        std::fs::read(&here).unwrap(),
        std::fs::read(&there).unwrap(),
    );
    assert_eq!(a.len(), b.len());
    assert!(a == b, "the writer thread's file differs");
    assert_eq!(a.iter().filter(|&&c| c == b'\n').count(), 301);
}

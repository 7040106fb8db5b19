//! Observing a run: results as CSV written as the run goes ([`csv`], on a
//! thread of its own where a CPU is spare: [`writer`]), the
//! end-of-run summary ([`summary`]), plots ([`plot`], drawn with the
//! helpers of [`chart`]) and a progress bar ([`progress`]); [`decimate`]
//! passes an observer every n-th row; [`reference`] draws charts with
//! reference values marked.

pub mod chart;
pub mod csv;
pub mod decimate;
pub mod plot;
pub mod progress;
pub mod reference;
pub mod summary;
pub mod writer;

pub use self::csv::CsvObserver;
pub use chart::{PlotError, PlotFormat};
pub use plot::PlotObserver;
pub use progress::Progress;
pub use summary::{HingeSummary, StoppedBy, Summary};
pub use writer::CsvWriter;

/// An I/O failure on a named file or folder of results.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", .path.display())]
pub struct FileError {
    pub path: std::path::PathBuf,
    #[source]
    pub source: std::io::Error,
}

impl FileError {
    /// `result`'s error, naming `path`.
    pub fn at<T>(path: &std::path::Path, result: std::io::Result<T>) -> Result<T, FileError> {
        result.map_err(|source| FileError {
            path: path.to_path_buf(),
            source,
        })
    }
}

/// Something that sees the recorded rows of a run. `names` are the columns
/// after `time`; every row has one value per name.
pub trait Observer {
    fn start(&mut self, names: &[String]) -> std::io::Result<()>;
    /// About this many rows will come (lets an observer reserve memory up
    /// front instead of growing during the run).
    fn expect_rows(&mut self, _rows: u64) {}
    fn sample(&mut self, t: f64, row: &[f64]) -> std::io::Result<()>;
    /// The run ended (normally or not): write out what was seen.
    fn finish(&mut self) -> std::io::Result<()>;
}

//! Observing a run: results as CSV written as the run goes ([`csv`]), the
//! end-of-run summary ([`summary`]), plots ([`plot`]) and a progress bar
//! ([`progress`]); [`decimate`] passes an observer every n-th row;
//! [`reference`] draws charts with reference values marked.

pub mod csv;
pub mod decimate;
pub mod plot;
pub mod progress;
pub mod reference;
pub mod summary;

pub use self::csv::CsvObserver;
pub use plot::PlotObserver;
pub use progress::Progress;
pub use summary::{HingeSummary, Summary};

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

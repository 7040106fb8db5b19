//! Analyses made of many runs of one layout.
//!
//! - [`cases`]: `--set` axes and the cases they make (product or zip);
//! - [`runs`]: resolving every case, then running them in parallel, each
//!   an independent execution with its own FMU instances on rayon's pool,
//!   in this process or each in a child process (`child.rs`: a case that
//!   crashes or hangs is a row of the table, the others finish);
//! - [`sweep`]: parameter sweeps (`master sweep`): one summary table and
//!   per-run CSVs;
//! - [`freqresp`]: frequency response (`master freqresp`): drive an input
//!   harmonically, run to steady oscillation, fit sine + cosine + offset +
//!   drift to input and output over whole periods ([`fit`]), report the
//!   amplitude ratio (AFR) and phase (PFR), draw them ([`bode`]).

pub mod bode;
pub mod cases;
mod child;
pub mod fit;
pub mod freqresp;
pub mod runs;
pub mod sweep;

use std::path::{Path, PathBuf};

pub use cases::{Case, Combine, SetAxis, SetError, ValuesError, apply_sets, cases};
pub use child::serve as serve_case;
pub use fit::{HarmonicFit, fit_harmonic};
pub use freqresp::{
    FreqCurve, FreqError, FreqOptions, FreqPoint, FreqReport, frequency_response, parse_frequencies,
};
pub use runs::{CaseHost, RunOutcome, RunPlan, run_plans};
pub use sweep::{SweepOptions, SweepTable, sweep};

use crate::layout::LayoutError;
use crate::observe::{FileError, PlotError};

/// What went wrong before or around the runs (a run that fails is a row of
/// the table, not an error).
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// A `--set` axis or combination that cannot be used.
    #[error(transparent)]
    Set(#[from] SetError),
    /// A case's layout does not pass the checks; `sets` names the overrides.
    #[error("{}{error}", if .sets.is_empty() { String::new() } else { format!("with {}:\n", .sets) })]
    Layout {
        sets: String,
        #[source]
        error: LayoutError,
    },
    #[error("--final {0}: matches none of the recorded columns")]
    NoFinals(String),
    #[error("no frequencies")]
    NoFrequencies,
    #[error("--amplitude must be positive and --periods at least 1")]
    Excitation,
    #[error("thread pool: {0}")]
    ThreadPool(#[from] rayon::ThreadPoolBuildError),
    /// Writing results.
    #[error(transparent)]
    Io(#[from] FileError),
    #[error("{}: {source}", .path.display())]
    Csv {
        path: PathBuf,
        #[source]
        source: csv::Error,
    },
    #[error(transparent)]
    Plot(#[from] PlotError),
}

impl AnalysisError {
    /// The command line or the layout asks for something impossible (as
    /// opposed to failing to write results).
    pub fn is_usage(&self) -> bool {
        !matches!(
            self,
            AnalysisError::Io(_) | AnalysisError::Csv { .. } | AnalysisError::Plot(_)
        )
    }
}

/// Create `dir` (and parents).
pub(crate) fn create_dir(dir: &Path) -> Result<(), AnalysisError> {
    Ok(FileError::at(dir, std::fs::create_dir_all(dir))?)
}

/// Write `records` (the header first) as the CSV file `path`.
pub(crate) fn write_csv(
    path: &Path,
    records: impl IntoIterator<Item = Vec<String>>,
) -> Result<(), AnalysisError> {
    let csv_error = |source| AnalysisError::Csv {
        path: path.to_path_buf(),
        source,
    };
    let mut w = csv::Writer::from_path(path).map_err(csv_error)?;
    for r in records {
        w.write_record(&r).map_err(csv_error)?;
    }
    Ok(FileError::at(path, w.flush())?)
}

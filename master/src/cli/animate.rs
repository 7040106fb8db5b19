//! `master animate`: the 3D playback page of a run, from its CSV and its
//! layout (`master run --animate` writes it during the run).

use std::path::PathBuf;

use clap::Args;

use master::animate::{self, AnimateError, PageStats};

use crate::{Failure, load};

#[derive(Args)]
pub struct AnimateArgs {
    /// The run's results CSV.
    csv: PathBuf,
    /// The layout the run was made from.
    layout: PathBuf,
    /// The page [default: the CSV's path with .html].
    #[arg(long, short)]
    out: Option<PathBuf>,
}

impl From<AnimateError> for Failure {
    fn from(e: AnimateError) -> Self {
        // what the layout cannot give is a usage problem; a CSV or page
        // that cannot be read or written is not
        let code = match e {
            AnimateError::MissingOutputs(_) | AnimateError::MissingColumns { .. } => 2,
            _ => 1,
        };
        Failure {
            message: e.to_string(),
            code,
        }
    }
}

pub fn print_page(stats: &PageStats) {
    eprintln!(
        "page        {} ({} frames over {} s = {:.1} per simulated second, {:.0} kB)",
        stats.path.display(),
        stats.frames,
        master::execution::tidy_time(stats.duration),
        stats.frame_rate(),
        stats.bytes as f64 / 1e3
    );
}

pub fn cmd_animate(a: AnimateArgs) -> Result<(), Failure> {
    let (resolved, _fmus) = load(&a.layout, |_| {})?;
    let out = a.out.unwrap_or_else(|| a.csv.with_extension("html"));
    let stats = animate::page_from_csv(&a.csv, &resolved, &out)?;
    print_page(&stats);
    Ok(())
}

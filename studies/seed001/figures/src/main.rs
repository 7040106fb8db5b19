//! `seed001-figures`: seed 001's controllability studies end to end.
//!
//! Runs every study of [`studies::all`] from every source (the analytic
//! paper model in-process; the paper-model FMU and the two co-simulated
//! units through `master freqresp`), then draws the paper's Fig. 3-7 with
//! its quoted values beside ours (`docs/seed001/fig*.svg`), copies the
//! result tables into `docs/seed001/data/`, and writes the comparison
//! tables into `docs/seed001.md` between its `generated` markers.
//! `cargo xtask seed001` builds what it needs and runs it.

#![forbid(unsafe_code)]

mod chart;
mod figures;
mod paper;
mod runs;
mod studies;
mod tables;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;

#[derive(Parser)]
#[command(about = "Run seed 001's studies and draw its figures with ours beside them")]
struct Args {
    /// The master binary.
    #[arg(long, default_value = "target/release/master")]
    master: PathBuf,
    /// Workspace root (layouts and paper values are read from it).
    #[arg(long, default_value = ".")]
    root: PathBuf,
    /// Folder of the runs' results.
    #[arg(long, default_value = "results/seed001")]
    results: PathBuf,
    /// Draw from the results already there, without running.
    #[arg(long)]
    no_run: bool,
}

fn run(args: &Args) -> Result<(), String> {
    let root = &args.root;
    let results = root.join(&args.results);
    let master = root.join(&args.master);
    let all = studies::all();
    if !args.no_run {
        for study in &all {
            for source in studies::Source::ALL {
                runs::run(root, &master, &results, study, source)?;
            }
        }
    }
    let quotes = paper::read(&root.join("studies/seed001/paper-values.csv"))?;
    let data = figures::Data::read(&results, &all)?;
    let docs = root.join("docs");
    let figs = figures::draw_all(&data, &quotes, &docs.join("seed001"))?;
    for f in &figs {
        eprintln!("wrote {}", f.display());
    }
    let copied = data.copy_tables(&results, &docs.join("seed001/data"))?;
    eprintln!("copied {copied} result tables to docs/seed001/data");
    let doc = docs.join("seed001.md");
    tables::write_into(&doc, &tables::all(&data, &quotes))?;
    eprintln!("wrote the tables into {}", doc.display());
    Ok(())
}

fn main() -> ExitCode {
    match run(&Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("seed001-figures: {e}");
            ExitCode::FAILURE
        }
    }
}

//! Analyses made of many runs of one layout.
//!
//! - [`sweep`]: parameter sweeps (`master sweep`): the Cartesian product
//!   (or the zip) of parameter values, each run an independent execution
//!   with its own FMU instances, run in parallel on rayon's pool; one
//!   summary table and per-run CSVs;
//! - [`freqresp`]: frequency response (`master freqresp`): drive an input
//!   harmonically, run to steady oscillation, fit sine + cosine + offset +
//!   drift to input and output over whole periods, report the amplitude
//!   ratio (AFR) and phase (PFR); built on the sweep machinery.

pub mod freqresp;
pub mod sweep;

pub use freqresp::{
    FreqCurve, FreqOptions, FreqPoint, FreqReport, HarmonicFit, fit_harmonic, frequency_response,
    parse_frequencies,
};
pub use sweep::{
    Case, Combine, FmuSet, RunOutcome, RunPlan, SetAxis, SweepOptions, SweepTable, apply_sets,
    cases, run_plans, sweep,
};

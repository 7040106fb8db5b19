//! Generic FMI 2.0 co-simulation master for combined sowing units.
//!
//! - [`slave`]: the seam (`Slave` trait) between the core and a component;
//! - [`fmu`]: loading FMUs (archive, modelDescription, binary) as slaves;
//! - [`import`]: the one importer: FMUs opened once per file, layouts
//!   checked against them, instances made for each run;
//! - [`layout`]: the connection file, read with file and line of every
//!   problem ([`layout::Diagnostics`]);
//! - [`resolved`]: the checked system the rest consumes: elements,
//!   variables, ports, hinges, connections, signals, columns;
//! - [`check`]: the validators that check a layout against its FMUs and
//!   make the resolved system;
//! - [`coupling`]: hinges, placement, and the Jacobi / Gauss-Seidel algorithms;
//! - [`observe`]: results (CSV, summary, plots);
//! - [`analysis`]: many runs of a layout: parameter sweeps, frequency
//!   response;
//! - [`animate`]: the 3D playback page of a run;
//! - [`supervise`]: keeping results when things go wrong: stop signals,
//!   results that never overwrite an input, FMUs in child processes.

#![deny(unsafe_code)]

pub mod analysis;
pub mod animate;
pub mod check;
pub mod coupling;
pub mod execution;
pub mod fmu;
pub mod import;
pub mod layout;
pub mod observe;
pub mod resolved;
pub mod slave;
pub mod supervise;

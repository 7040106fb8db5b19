//! Generic FMI 2.0 co-simulation master for combined sowing units.
//!
//! - [`slave`]: the seam (`Slave` trait) between the core and a component;
//! - [`fmu`]: loading FMUs (archive, modelDescription, binary) as slaves;
//! - [`layout`]: the connection file, parsed and checked;
//! - [`coupling`]: hinges, placement, and the Jacobi / Gauss-Seidel algorithms;
//! - [`observe`]: results (CSV, summary, plots);
//! - [`analysis`]: many runs of a layout: parameter sweeps, frequency
//!   response;
//! - [`animate`]: the 3D playback page of a run.

pub mod analysis;
pub mod animate;
pub mod coupling;
pub mod execution;
pub mod fmu;
pub mod layout;
pub mod observe;
pub mod slave;

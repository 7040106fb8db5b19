//! Keeping results when things go wrong around a run: stop signals
//! ([`signals`]), results files that never overwrite an input and folders
//! checked before the run ([`output`]), FMUs hosted in child processes
//! ([`host`]).
//!
//! The fault handlers for FMU calls (crashes, `exit()`, hangs) are
//! `fmu::guard`, the only place besides the FMU binding with unsafe code.

pub mod host;
pub mod output;
pub mod signals;

pub use host::HostedSlave;
pub use signals::Stop;

//! The FMI 2.0 co-simulation export layer, written once for every FMU.
//!
//! A model implements [`CoSimModel`] (pure Rust, no FMI types) and calls
//! [`export_fmu!`] once; this crate supplies the variable table, the
//! modelDescription, the GUID, the state machine and the C ABI.

#[allow(unsafe_code)]
pub mod abi;
pub mod error;
pub mod instance;
pub mod model;
mod state;
pub mod table;

pub use error::{CallError, CallResult, ModelError, RangeError};
pub use instance::{Instance, State, Status};
pub use model::{CoSimModel, Definition, Experiment, Log, ModelInfo};
pub use table::{MAX_GROUP, Values, VarType, Variable, VariableTable, Vr, group_bit};

//! Why a call fails. The ABI layer reports every [`CallError`] to the host
//! as fmi2Error, with its message (category `logStatusError`), and puts the
//! instance in the error state.

use crate::state::State;
use crate::table::VarType;
use fmi2_schema::{Causality, Variability};

/// What a model reports when it rejects its parameters or fails a step: its
/// own error type, boxed (the layer only shows the message; a caller in
/// Rust may downcast it).
pub type ModelError = Box<dyn std::error::Error + Send + Sync>;

/// A value outside what its variable accepts.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RangeError {
    #[error("{name} = {value}: the value must be finite")]
    NotFinite { name: String, value: f64 },
    #[error("{name} = {value} is below its minimum {min}")]
    Below { name: String, value: f64, min: f64 },
    #[error("{name} = {value} is above its maximum {max}")]
    Above { name: String, value: f64, max: f64 },
}

/// Why a call into an instance fails.
#[derive(Debug, thiserror::Error)]
pub enum CallError {
    #[error("{call} is not allowed in state {state:?}")]
    NotAllowed { call: String, state: State },
    #[error("unknown log category '{name}' (known: {known})")]
    UnknownCategory { name: String, known: String },
    #[error("startTime = {0} must be finite")]
    StartTime(f64),
    #[error("tolerance = {0} must be a positive number")]
    Tolerance(f64),
    #[error("stopTime = {stop} must be finite and >= startTime = {start}")]
    StopTime { start: f64, stop: f64 },
    #[error("bad parameters: {0}")]
    Parameters(#[source] ModelError),
    #[error("unknown value reference {0}")]
    UnknownVr(u32),
    #[error("{name} (value reference {vr}) is {actual}, not {asked}")]
    WrongType {
        name: String,
        vr: u32,
        actual: VarType,
        asked: VarType,
    },
    #[error("{name} ({causality} {variability}, {ty}) cannot be set in state {state:?}")]
    NotSettable {
        name: String,
        causality: Causality,
        variability: Variability,
        ty: VarType,
        state: State,
    },
    #[error(transparent)]
    Range(#[from] RangeError),
    #[error("communicationStepSize = {0} must be > 0")]
    StepSize(f64),
    #[error("currentCommunicationPoint = {t} does not match the FMU's time {time}")]
    CommunicationPoint { t: f64, time: f64 },
    #[error("the step to {end} goes past stopTime = {stop}")]
    PastStop { end: f64, stop: f64 },
    #[error("no model: initialization did not run")]
    NoModel,
    #[error("step from t = {t} failed: {source}")]
    Step {
        t: f64,
        #[source]
        source: ModelError,
    },
    #[error("step from t = {t} diverged: output {name} is not finite")]
    NotFinite { t: f64, name: String },
    #[error("output {name} is not finite at t = {t} (the model diverged)")]
    OutputNotFinite { t: f64, name: String },
    #[error("the FMU state belongs to another model")]
    ForeignState,
    #[error(
        "the serialized state belongs to another model, or to a build of this one whose state has another layout"
    )]
    ForeignSerializedState,
    #[error("cannot serialize the FMU state: {0}")]
    Serialize(#[source] postcard::Error),
    #[error("not a serialized state of this FMU: {0}")]
    Deserialize(#[source] postcard::Error),
    /// An argument the host passed as NULL where the standard wants data.
    #[error("{0} is a null pointer")]
    NullPointer(&'static str),
    #[error("the buffer holds {size} bytes, the state needs {needed}")]
    BufferTooSmall { size: usize, needed: usize },
    /// A function of the standard this FMU does not provide (its
    /// capability flag says so).
    #[error("{0}")]
    Unsupported(&'static str),
}

/// The result of a call: the status to report, or why it failed.
pub type CallResult = Result<crate::Status, CallError>;

//! The seam between the co-simulation core and whatever runs a component.
//!
//! The coupling algorithms, layouts and observers know a component only
//! through [`Slave`]; `fmu::FmuSlave` is the FMI 2.0 implementation, and the
//! tests use mock slaves to check the algorithms without any FMU.

use fmi2_schema::ModelDescription;
pub use fmi2_sys::Status;

/// A failed call into a component: which instance, which call, and why.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{instance}: {call} failed: {cause}")]
pub struct SlaveError {
    pub instance: String,
    pub call: String,
    #[source]
    pub cause: CallError,
}

/// Why a call failed.
#[derive(Debug, Clone, thiserror::Error)]
pub enum CallError {
    /// The component returned a status that stops the simulation
    /// (fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending); `log` is what it
    /// logged during the call, as text for the message.
    #[error("returned {status}{log}")]
    Status { status: Status, log: String },
    /// The component returned a value that is no fmi2Status.
    #[error("returned {raw}, which is not an fmi2Status{log}")]
    NotAStatus { raw: i32, log: String },
    /// The call was refused before it reached the component (arguments that
    /// do not fit, a capability it does not declare, an earlier fmi2Fatal),
    /// or a component that is no FMU failed for this reason.
    #[error("{0}")]
    Refused(String),
}

impl SlaveError {
    /// A call refused (or failed) for `reason`.
    pub fn refused(instance: &str, call: &str, reason: impl Into<String>) -> SlaveError {
        SlaveError {
            instance: instance.to_string(),
            call: call.to_string(),
            cause: CallError::Refused(reason.into()),
        }
    }

    /// The status the component returned, if the call reached it.
    pub fn status(&self) -> Option<Status> {
        match self.cause {
            CallError::Status { status, .. } => Some(status),
            _ => None,
        }
    }
}

pub type SlaveResult<T> = Result<T, SlaveError>;

/// One co-simulation component instance, following the FMI 2.0 CS life cycle:
/// `setup_experiment` -> set parameters/inputs -> `enter_initialization_mode`
/// -> (set/get) -> `exit_initialization_mode` -> { set inputs, `do_step`,
/// get outputs } -> `terminate`.
pub trait Slave: Send {
    /// The instance name (the layout's element name).
    fn instance_name(&self) -> &str;
    /// The component's interface.
    fn model_description(&self) -> &ModelDescription;

    fn setup_experiment(
        &mut self,
        start: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> SlaveResult<()>;
    fn enter_initialization_mode(&mut self) -> SlaveResult<()>;
    fn exit_initialization_mode(&mut self) -> SlaveResult<()>;
    /// Advance from communication point `t` by `h`.
    fn do_step(&mut self, t: f64, h: f64) -> SlaveResult<()>;
    fn terminate(&mut self) -> SlaveResult<()>;

    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> SlaveResult<()>;
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> SlaveResult<()>;
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> SlaveResult<()>;
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> SlaveResult<()>;
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> SlaveResult<()>;
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> SlaveResult<()>;

    /// After a `do_step` that returned fmi2Discard: `Some(t)` when the
    /// component asks to end the simulation (FMI 2.0
    /// fmi2GetBooleanStatus(fmi2Terminated) is true), `t` the time it
    /// reached (fmi2GetRealStatus(fmi2LastSuccessfulTime), else the
    /// step's start); `None` when the discard is a failure. Components
    /// that cannot say never ask.
    fn stop_requested(&mut self) -> Option<f64> {
        None
    }
}

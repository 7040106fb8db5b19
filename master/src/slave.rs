//! The seam between the co-simulation core and whatever runs a component.
//!
//! The coupling algorithms, layouts and observers know a component only
//! through [`Slave`]; `fmu::FmuSlave` is the FMI 2.0 implementation, and the
//! tests use mock slaves to check the algorithms without any FMU.

use fmi2_schema::ModelDescription;

/// A failed call into a component: which call, and what it (or its log) said.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{instance}: {call} failed: {message}")]
pub struct SlaveError {
    pub instance: String,
    pub call: String,
    pub message: String,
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
}

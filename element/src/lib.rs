//! The part of an FMU that is the same for tractor, hopper and seeder.
//!
//! An element crate implements [`Physics`] (its own parameters, variables and
//! forces) and exports `Element<ItsPhysics>`; this crate declares the common
//! variables of docs/conventions.md (pose, body outputs, both hinge ports, four wheels,
//! ground, tires), builds the chassis from them, and runs the step.

#![forbid(unsafe_code)]

mod common;
#[cfg(feature = "testing")]
pub mod testing;

pub use common::{AxleDefaults, ChassisVars, Defaults, OutputGroup};

use fmi2::{
    CoSimModel, Experiment, Log, ModelError, ModelInfo, Values, Variable, VariableTable, Vr,
};
use mechanics::{Chassis, ChassisParams, Inputs, Kinematics, Wrench};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// Identity of an element FMU, with the default experiment every element
/// shares: 0 to 30 s in communication steps of 1 ms.
pub fn model_info(
    identifier: &'static str,
    name: &'static str,
    description: &'static str,
) -> ModelInfo {
    ModelInfo {
        identifier,
        name,
        description,
        default_start: 0.0,
        default_stop: 30.0,
        default_step: 1e-3,
    }
}

/// An element's own parameter: name, start value, unit ("" for none),
/// description, minimum (-inf for none).
pub type Param = (&'static str, f64, &'static str, &'static str, f64);

/// Declare parameters from a table of [`Param`].
pub fn declare_params<const N: usize>(t: &mut VariableTable, params: [Param; N]) -> [Vr; N] {
    params.map(|(name, start, unit, desc, min)| {
        let v = Variable::param(name, start, unit, desc);
        t.add(if min.is_finite() { v.min(min) } else { v })
    })
}

/// Declare outputs from a table of (name, unit, description).
pub fn declare_outputs<const N: usize>(
    t: &mut VariableTable,
    outputs: [(&str, &'static str, &str); N],
) -> [Vr; N] {
    outputs.map(|(name, unit, desc)| t.add(Variable::output(name, unit, desc)))
}

/// Common parameters an element cannot run with (the chassis checks the
/// rest, see [`mechanics::ChassisError`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ElementError {
    #[error(
        "Jxz = {jxz} is too large for Jxx = {jxx}, Jzz = {jzz} (inertia must be positive definite)"
    )]
    Inertia { jxx: f64, jzz: f64, jxz: f64 },
    #[error("axle_f.present and axle_r.present are both false: the body needs an axle")]
    NoAxle,
}

/// What makes an element itself.
pub trait Physics: Clone + Send + Serialize + DeserializeOwned + 'static {
    /// Value references of the element's own variables.
    type Vars: Send + Sync + 'static;

    fn info() -> ModelInfo;

    /// Default geometry, mass and tires of the element.
    fn defaults() -> Defaults;

    /// Register the element's own variables (the common ones come first).
    fn declare(table: &mut VariableTable) -> Self::Vars;

    /// A description replacing the common one of variable `name`, where the
    /// element gives that variable a more precise meaning.
    fn describe(_name: &str) -> Option<&'static str> {
        None
    }

    /// Adjust the chassis to the element (drivetrain, contact, mass) and
    /// build its own state; reject bad parameters with an error (of the
    /// element's own type) naming them.
    fn configure(
        vars: &Self::Vars,
        values: &Values,
        chassis: &mut ChassisParams,
    ) -> Result<Self, ModelError>;

    /// Before each step: read own inputs, set steer and drive torques.
    fn prepare(
        &mut self,
        vars: &Self::Vars,
        values: &Values,
        chassis: &mut Chassis,
        inputs: &mut Inputs,
        step: f64,
        log: &mut Log,
    ) -> Result<(), ModelError>;

    /// Further forces on the body (soil forces), evaluated at every stage.
    fn body_wrench(&self, _kin: &Kinematics) -> Wrench {
        Wrench::default()
    }

    /// Write the element's own outputs of `groups` (bits of
    /// `fmi2::group_bit`: [`OutputGroup::Own`], and the groups it gave
    /// some of them, from [`OutputGroup::FIRST_OWN`] on); writing more is
    /// allowed.
    fn outputs(&self, vars: &Self::Vars, chassis: &Chassis, values: &mut Values, groups: u32);
}

/// An element FMU: chassis plus the element's own physics.
#[derive(Clone, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Element<P: Physics> {
    chassis: Chassis,
    physics: P,
    inputs: Inputs,
}

/// Reference tolerance: with no tolerance from fmi2SetupExperiment the
/// internal step is `max_step`; a tighter tolerance shrinks it as RK4's
/// h^4 error requires.
const REFERENCE_TOLERANCE: f64 = 1e-4;

impl<P: Physics> Element<P> {
    pub fn chassis(&self) -> &Chassis {
        &self.chassis
    }

    pub fn physics(&self) -> &P {
        &self.physics
    }
}

/// The layout of an element's serialised state (`fmi2SerializeFMUstate`):
/// change it with the fields of the chassis (`mechanics`) or of any
/// element's physics. 2026-12-21: the tire constants, the exponentials'
/// expansion points and the hub arms as arrays over the four wheels.
/// 2026-12-22: the chassis's `free_wheels` (a spin map without drivetrain).
pub const STATE_FORMAT: u32 = 20_261_222;

impl<P: Physics> CoSimModel for Element<P> {
    type Vars = (ChassisVars, P::Vars);
    const STATE_FORMAT: u32 = STATE_FORMAT;

    fn info() -> ModelInfo {
        P::info()
    }

    fn declare(table: &mut VariableTable) -> Self::Vars {
        let common = ChassisVars::declare(table, &P::defaults(), P::describe);
        let own_from = table.len();
        let own = P::declare(table);
        table.group_outputs_from(own_from, OutputGroup::Own as u8);
        (common, own)
    }

    fn initialize(
        vars: &Self::Vars,
        values: &Values,
        experiment: &Experiment,
    ) -> Result<Self, ModelError> {
        let (common, own) = vars;
        let mut params = common.chassis_params(values)?;
        if let Some(tol) = experiment.tolerance {
            params.max_step *= (tol / REFERENCE_TOLERANCE).powf(0.25).clamp(0.05, 1.0);
        }
        let physics = P::configure(own, values, &mut params)?;
        let mut chassis = Chassis::new(params)?;
        common.place(&mut chassis, values);
        Ok(Element {
            chassis,
            physics,
            inputs: Inputs::default(),
        })
    }

    fn outputs(&self, vars: &Self::Vars, values: &mut Values) {
        vars.0.write_ports(&self.chassis, values);
        self.write_outputs(vars, values, OutputGroup::ALL);
    }

    // The grouped outputs follow from the chassis's state, the wheel
    // outputs it keeps from the step's last ground contact, the steer
    // angles held for the step and the physics' own state.
    fn write_outputs(&self, vars: &Self::Vars, values: &mut Values, groups: u32) {
        vars.0
            .write_outputs(&self.chassis, &self.inputs.steer, values, groups);
        if groups & !OutputGroup::COMMON != 0 {
            self.physics.outputs(&vars.1, &self.chassis, values, groups);
        }
    }

    fn do_step(
        &mut self,
        vars: &Self::Vars,
        values: &mut Values,
        _time: f64,
        step: f64,
        log: &mut Log,
    ) -> Result<(), ModelError> {
        let (common, own) = vars;
        self.inputs.ports = common.port_wrenches(values);
        self.physics
            .prepare(own, values, &mut self.chassis, &mut self.inputs, step, log)?;
        let physics = &self.physics;
        self.chassis
            .step(step, &self.inputs, |kin| physics.body_wrench(kin))?;
        // the hinge ports' outputs, which a coupling reads after every
        // step; the rest when read
        common.write_ports(&self.chassis, values);
        Ok(())
    }
}

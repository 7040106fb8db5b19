//! Seed 001's own model as an FMU: the linearised plane-parallel model of
//! Bulgakov, Adamchuk, Arak, Petrychenko and Olt (2017, *Agronomy
//! Research*) of a wheeled tractor (1), a trailed fertiliser distributor
//! (2), a trailing arm (3) and a grain drill (4).
//!
//! A reference to compare the co-simulated unit with, not an element: no
//! hinge ports, no tires. The paper's generalised coordinates are the
//! state (`y1`, `beta1` ... `beta4`), its coefficients A_ij and B_i are
//! computed from named physical parameters ([`params`], [`linear`]), and
//! its transfer function (18)-(21) is [`response::transfer`].
//!
//! The unit starts aligned with the x axis at rest, as the paper assumes.
//! Input `steer` is the paper's alpha (the angle of the tractor's front
//! wheels), output `yaw` its beta1 (the tractor's heading); the lateral soil
//! reactions, constants in the paper, are inputs (0 by default). The model
//! has no speed: the paper's equations contain none.

#![forbid(unsafe_code)]

pub mod linear;
pub mod params;
pub mod response;

use fmi2::{
    CoSimModel, Experiment, Log, ModelError, ModelInfo, Values, Variable, VariableTable, Vr,
};
use linear::{BETA3, LinearModel, N, Y1};
use mechanics::integrator::{rk4_step, substeps};
use nalgebra::{Matrix5, SVector, Vector4, Vector5};
use params::{PARAMETERS, PaperParams};
use serde::{Deserialize, Serialize};

/// Value references of the paper model's variables.
pub struct PaperVars {
    /// The Real parameters, in [`PARAMETERS`] order.
    params: Vec<Vr>,
    steer_at_axle: Vr,
    max_step: Vr,
    steer: Vr,
    /// F'_delta1, F_delta1, F_delta2, F_delta4
    reactions: [Vr; 4],
    /// y1, beta1 (yaw), beta2, beta3, beta4
    coordinates: [Vr; N],
    /// their rates
    rates: [Vr; N],
    thrust: Vr,
    steer_force: Vr,
}

/// State of the paper model: coordinates and their rates.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PaperModel {
    model: LinearModel,
    mass_inv: Matrix5<f64>,
    /// (q, q')
    state: SVector<f64, { 2 * N }>,
    max_step: f64,
    thrust: f64,
    steer_force: f64,
}

impl PaperModel {
    pub fn linear(&self) -> &LinearModel {
        &self.model
    }
}

const OUTPUTS: [(&str, &str, &str); N] = [
    (
        "y1",
        "m",
        "y1: lateral position of the tractor's centre of mass",
    ),
    ("yaw", "rad", "beta1: heading of the tractor"),
    (
        "beta2",
        "rad",
        "beta2: angle of the fertiliser distributor to the x axis",
    ),
    (
        "beta3",
        "rad",
        "beta3: angle of the trailing arm to the x axis (0 while the arm has no length, mass or inertia)",
    ),
    (
        "beta4",
        "rad",
        "beta4: angle of the grain drill to the x axis",
    ),
];

const RATES: [(&str, &str, &str); N] = [
    ("y1_rate", "m/s", "dy1/dt"),
    ("yaw_rate", "rad/s", "dbeta1/dt: yaw rate of the tractor"),
    ("beta2_rate", "rad/s", "dbeta2/dt"),
    ("beta3_rate", "rad/s", "dbeta3/dt"),
    ("beta4_rate", "rad/s", "dbeta4/dt"),
];

const REACTIONS: [(&str, &str); 4] = [
    (
        "F_delta1f",
        "lateral soil reaction on the tractor's front axle, +y (the paper's F'_delta1)",
    ),
    (
        "F_delta1",
        "lateral soil reaction on the tractor's rear axle, +y",
    ),
    (
        "F_delta2",
        "lateral soil reaction on the distributor, h3 behind O2, +y",
    ),
    (
        "F_delta4",
        "lateral soil reaction on the drill, l4 behind O4, +y",
    ),
];

impl CoSimModel for PaperModel {
    type Vars = PaperVars;

    fn info() -> ModelInfo {
        ModelInfo {
            identifier: "seed001",
            name: "Seed 001 linear plane-parallel model (Bulgakov et al. 2017)",
            description: "Seed 001's linearised plane-parallel model of tractor + fertiliser distributor + trailing arm + grain drill: generalised coordinates y1, beta1...beta4, coefficients A_ij of its eq. (15) from named parameters, input steer (alpha), output yaw (beta1)",
            default_start: 0.0,
            default_stop: 100.0,
            default_step: 1e-2,
        }
    }

    fn declare(t: &mut VariableTable) -> PaperVars {
        let params = PARAMETERS
            .iter()
            .map(|p| {
                t.add(
                    Variable::param(p.name, p.default, p.unit, p.description)
                        .min(p.min)
                        .max(p.max),
                )
            })
            .collect();
        let steer_at_axle = t.add(Variable::bool_param(
            "steer_at_axle",
            false,
            "apply the steering force at the front axle (a1 ahead of the centre of mass) with the sign of the steered wheels' rolling resistance, -F'rf1 alpha, and its yaw moment; false: as the paper, F'rf1 alpha in the y1 equation only",
        ));
        let max_step = t.add(
            Variable::param(
                "max_step",
                1e-2,
                "s",
                "largest internal RK4 step (the fastest natural frequency is ~2 rad/s)",
            )
            .min(1e-6)
            .max(1.0),
        );
        let steer = t.add(
            Variable::input(
                "steer",
                0.0,
                "rad",
                "alpha: angle of the tractor's front wheels (linear model: keep it small)",
            )
            .min(-0.7)
            .max(0.7),
        );
        let reactions = REACTIONS
            .map(|(name, desc)| t.add(Variable::input(name, 0.0, "N", desc).min(-1e6).max(1e6)));
        let coordinates = OUTPUTS.map(|(n, u, d)| t.add(Variable::output(n, u, d)));
        let rates = RATES.map(|(n, u, d)| t.add(Variable::output(n, u, d)));
        let thrust = t.add(Variable::output(
            "Fk1",
            "N",
            "Fk1: the tractor's thrust in steady motion (B1 = 0: every rolling and working resistance)",
        ));
        let steer_force = t.add(Variable::output(
            "steer_force",
            "N",
            "the steering force on the tractor, F'rf1 alpha (or -F'rf1 alpha at the front axle)",
        ));
        PaperVars {
            params,
            steer_at_axle,
            max_step,
            steer,
            reactions,
            coordinates,
            rates,
            thrust,
            steer_force,
        }
    }

    fn initialize(
        vars: &PaperVars,
        values: &Values,
        _experiment: &Experiment,
    ) -> Result<Self, ModelError> {
        let mut p = PaperParams::default();
        for (spec, vr) in PARAMETERS.iter().zip(&vars.params) {
            p.set(spec.name, values[*vr]);
        }
        p.steer_at_axle = values.bool(vars.steer_at_axle);
        p.validate()?;
        let model = LinearModel::new(&p);
        let mass_inv = model.mass_inverse().ok_or(PaperError::SingularInertia)?;
        Ok(PaperModel {
            model,
            mass_inv,
            state: SVector::zeros(),
            max_step: values[vars.max_step],
            thrust: p.steady_thrust(),
            steer_force: 0.0,
        })
    }

    fn outputs(&self, vars: &PaperVars, values: &mut Values) {
        for i in 0..N {
            values[vars.coordinates[i]] = self.state[i];
            values[vars.rates[i]] = self.state[N + i];
        }
        values[vars.thrust] = self.thrust;
        values[vars.steer_force] = self.steer_force;
    }

    fn do_step(
        &mut self,
        vars: &PaperVars,
        values: &mut Values,
        time: f64,
        step: f64,
        _log: &mut Log,
    ) -> Result<(), ModelError> {
        let alpha = values[vars.steer];
        let reactions = Vector4::from_iterator(vars.reactions.iter().map(|vr| values[*vr]));
        let n = substeps(step, self.max_step);
        let h = step / n as f64;
        let (model, mass_inv) = (&self.model, &self.mass_inv);
        let rhs = |y: &SVector<f64, { 2 * N }>| {
            let q: Vector5<f64> = y.fixed_rows::<N>(0).into_owned();
            let acc = model.accelerations(mass_inv, &q, alpha, &reactions);
            let mut dy = SVector::<f64, { 2 * N }>::zeros();
            dy.fixed_rows_mut::<N>(0).copy_from(&y.fixed_rows::<N>(N));
            dy.fixed_rows_mut::<N>(N).copy_from(&acc);
            dy
        };
        for _ in 0..n {
            self.state = rk4_step(&self.state, h, rhs);
        }
        if !self.model.arm_present {
            // the placeholder coordinate stays exactly at rest
            self.state[BETA3] = 0.0;
            self.state[N + BETA3] = 0.0;
        }
        if self.state.iter().any(|v| !v.is_finite()) {
            return Err(PaperError::Diverged { time }.into());
        }
        self.steer_force = self.model.steer[Y1] * alpha;
        self.outputs(vars, values);
        Ok(())
    }
}

/// What the paper model cannot do (its parameters' own errors are
/// [`params::ParamError`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PaperError {
    #[error(
        "the inertia matrix A_i1...A_i5 is singular: a member has neither mass nor yaw inertia about its joint (check m3, J3, a3 against l3)"
    )]
    SingularInertia,
    #[error("the state is no longer finite after the step from t = {time} s")]
    Diverged { time: f64 },
}

fmi2::export_fmu!(PaperModel);

//! The hopper: seed 000's John Deere 1910 air cart, 430 bu class, tow-behind.
//!
//! What makes it a hopper: the product (seed and fertiliser) it carries.
//!
//! - Mass: the common `mass`, `Jxx ... Jxz` and `h_cg` describe the **empty**
//!   cart; its centre of mass is the body frame's reference point (axles,
//!   hinge points and the tank are placed from it). The product adds
//!   `product_mass` at the tank, so the total mass is `mass + product_mass`,
//!   and the centre of mass and inertia are those of cart + product. The body
//!   outputs `x y z` (and `vx vy vz`), like `x0 y0`, are the centre of mass of
//!   cart + product; it moves within the body as the product leaves.
//! - Product: a uniform box `tank.length x tank.width x tank.height` centred
//!   at `tank.x .y .z` holds `product_capacity`; `product_mass` fills its
//!   lower part, so the product's centre of mass sinks as the level falls
//!   (the heap's slope is neglected). Input `seed_outflow` (kg/s) removes
//!   product each step, never below zero; the FMU logs an event (category
//!   logEvents) once when the product runs out.
//! - `carried`: the cart rides rigidly on the tractor: no ground contact, the
//!   wheels hang free and only a hinge (a rigid mount at D_hf or D_hr) holds
//!   it; the centre of mass of cart + product then starts at height `h_cg`.
//! - Front wheels are casters (cornering coefficient 0), rear wheels fixed.
//! - Single-axle (the paper's two-wheel cart): `axle_f.present = false`
//!   leaves only the rear axle, at `axle_r.x`; the tongue (D_hf) then
//!   carries the front, so the axle must sit behind the centre of mass of
//!   cart + product (layouts/tractor-hopper-seeder-single-axle.xml puts it
//!   at -0.9 m). The default stands on both axles: the tow-behind 430 bu
//!   cart whose masses are sourced.
//!
//! Default figures: empty and full mass of the 430 bu tow-behind cart are
//! sourced (docs/machines.md: 4876 kg empty, 18738 kg full with grain +
//! fertiliser, so 13862 kg of product); geometry, inertia and tires are
//! estimates [E] to be checked against the 1910 operator's manual.

#![forbid(unsafe_code)]

use element::{AxleDefaults, Defaults, Element, Param, Physics, declare_outputs, declare_params};
use fmi2::{Log, ModelError, ModelInfo, Values, Variable, VariableTable, Vr};
use mechanics::math::{Mat3, Vec3};
use mechanics::{Chassis, ChassisParams, Ground, Inputs, Tire};
use serde::{Deserialize, Serialize};

const NAME: &str = "Hopper (John Deere 1910 air cart, 430 bu)";
const DESCRIPTION: &str = "Seed and fertiliser hopper (air cart) of a combined sowing unit: 6-DOF body on four tires (front casters; axle_f.present=false for a single-axle cart), product mass that leaves as seed_outflow, hinge ports D_hf / D_hr, carried option";

/// Empty mass of the 1910 430 bu tow-behind cart, kg [S].
pub const EMPTY_MASS: f64 = 4876.0;
/// Full mass (grain + fertiliser) of the same cart, kg [S].
pub const FULL_MASS: f64 = 18_738.0;

/// Value references of the hopper's own variables.
pub struct HopperVars {
    product_mass0: Vr,
    capacity: Vr,
    tank: [Vr; 6],
    carried: Vr,
    seed_outflow: Vr,
    /// product_mass, total_mass
    outputs: [Vr; 2],
}

/// Tank variables.
const TANK: [Param; 6] = [
    (
        "tank.x",
        -0.5,
        "m",
        "centre of the product tank along body x, from the empty cart's centre of mass",
        f64::NEG_INFINITY,
    ),
    (
        "tank.y",
        0.0,
        "m",
        "centre of the product tank along body y, from the empty cart's centre of mass",
        f64::NEG_INFINITY,
    ),
    (
        "tank.z",
        0.9,
        "m",
        "centre of the product tank along body z, from the empty cart's centre of mass",
        f64::NEG_INFINITY,
    ),
    ("tank.length", 3.2, "m", "product box length (body x)", 0.01),
    ("tank.width", 2.9, "m", "product box width (body y)", 0.01),
    (
        "tank.height",
        1.65,
        "m",
        "product box height when full (body z)",
        0.01,
    ),
];

/// The product tank: a box of product filled from the bottom.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Tank {
    /// Centre of the full box from the empty cart's centre of mass (body frame), m.
    pub centre: Vec3,
    /// Length, width, height of the box, m.
    pub size: Vec3,
    /// Product mass that fills the box, kg.
    pub capacity: f64,
}

impl Tank {
    /// Centre of mass and inertia (about it, body axes) of `mass` of product.
    pub fn product(&self, mass: f64) -> (Vec3, Mat3) {
        let fill = (mass / self.capacity).clamp(0.0, 1.0);
        let (l, w, h) = (self.size.x, self.size.y, self.size.z * fill);
        let centre = self.centre - Vec3::z() * (0.5 * self.size.z - 0.5 * h);
        let inertia = Mat3::from_diagonal(&Vec3::new(w * w + h * h, l * l + h * h, l * l + w * w))
            * (mass / 12.0);
        (centre, inertia)
    }
}

/// Inertia of a point mass `m` at `d` from the reference, about the reference.
fn steiner(m: f64, d: &Vec3) -> Mat3 {
    (Mat3::identity() * d.norm_squared() - d * d.transpose()) * m
}

/// Largest lag of the body's mass behind the product, kg (5e-6 of a full cart).
const MASS_RESOLUTION: f64 = 0.1;

/// The hopper's own state: the product.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Hopper {
    empty_mass: f64,
    /// Empty cart's inertia about its centre of mass, body axes.
    empty_inertia: Mat3,
    tank: Tank,
    /// Product left, kg.
    product: f64,
    /// Product the body's mass properties include (lags `product` by less
    /// than MASS_RESOLUTION while seed flows), kg.
    body_product: f64,
    /// Whether the running-out event was logged.
    told_empty: bool,
}

impl Hopper {
    /// Mass, inertia about the centre of mass, and centre of mass from the
    /// empty cart's (the reference point) of cart + product.
    pub fn mass_properties(&self) -> (f64, Mat3, Vec3) {
        let (p, j_product) = self.tank.product(self.product);
        let mass = self.empty_mass + self.product;
        let com = p * (self.product / mass);
        let inertia = self.empty_inertia
            + steiner(self.empty_mass, &com)
            + j_product
            + steiner(self.product, &(p - com));
        (mass, inertia, com)
    }

    /// Product left, kg.
    pub fn product_mass(&self) -> f64 {
        self.product
    }
}

impl Physics for Hopper {
    type Vars = HopperVars;

    fn info() -> ModelInfo {
        element::model_info("hopper", NAME, DESCRIPTION)
    }

    fn describe(name: &str) -> Option<&'static str> {
        Some(match name {
            "mass" => "empty cart mass, without product (total mass = mass + product_mass)",
            "Jxx" | "Jyy" | "Jzz" | "Jxz" => {
                "inertia tensor of the empty cart about its own centre of mass, body axes (the product's is added)"
            }
            "h_cg" => {
                "height of the empty cart's centre of mass (the body reference point) over the ground with unloaded tires; carried: initial height of the centre of mass of cart + product"
            }
            "x0" => "initial X of the centre of mass of cart + product (world)",
            "y0" => "initial Y of the centre of mass of cart + product (world)",
            "x" => "centre of mass of cart + product X (world)",
            "y" => "centre of mass of cart + product Y (world)",
            "z" => "centre of mass of cart + product Z (world)",
            "axle_f.x" | "axle_r.x" => {
                "axle position along body x from the empty cart's centre of mass"
            }
            "D_hf.px" | "D_hf.py" | "D_hf.pz" | "D_hr.px" | "D_hr.py" | "D_hr.pz" => {
                "hinge point in the body frame, from the empty cart's centre of mass"
            }
            _ => return None,
        })
    }

    fn defaults() -> Defaults {
        // Rear 800/65R32 (R0 = 0.4064 + 0.52 = 0.926 m), ~57 kN each when
        // full: k = W/delta with delta ~ 0.07 m. Front casters 21.5L-16.1
        // class, ~35 kN each, delta ~ 0.05 m. [E]
        let rear = Tire::sized(0.926, 0.80, 0.52)
            .radial(800e3, 4.0e3)
            .spin(60.0);
        let front = Tire::sized(0.62, 0.55, 0.40)
            .radial(700e3, 3.0e3)
            .spin(15.0)
            .caster();
        Defaults {
            mass: EMPTY_MASS,
            // empty frame and tanks as a 6 m x 3.2 m x 2.5 m box [E]
            inertia: [6_700.0, 17_000.0, 19_000.0, 0.0],
            h_cg: 1.3,
            // wheelbase 3.8 m, track 3.0 m [E]
            axles: [
                AxleDefaults {
                    x: 2.0,
                    track: 3.0,
                    tire: front,
                },
                AxleDefaults {
                    x: -1.8,
                    track: 3.0,
                    tire: rear,
                },
            ],
            // tongue 2.6 m ahead of the casters, rear hitch behind the axle [E];
            // both 0.43 m above the ground at static ride height, as the
            // tractor's drawbar
            ports: [Vec3::new(4.6, 0.0, -0.835), Vec3::new(-3.0, 0.0, -0.79)],
            ground: Ground::default(),
            // frame and tanks, narrowed to sit between the wheels [E]
            size: [6.0, 2.2, 2.5],
        }
    }

    fn declare(t: &mut VariableTable) -> HopperVars {
        let product = FULL_MASS - EMPTY_MASS;
        HopperVars {
            product_mass0: t.add(
                Variable::param(
                    "product_mass0",
                    product,
                    "kg",
                    "initial product mass (default: 430 bu cart full of grain + fertiliser, 18738 - 4876 kg)",
                )
                .min(0.0),
            ),
            capacity: t.add(
                Variable::param(
                    "product_capacity",
                    product,
                    "kg",
                    "product mass that fills the tank box",
                )
                .min(1.0),
            ),
            tank: declare_params(t, TANK),
            carried: t.add(Variable::bool_param(
                "carried",
                false,
                "rides rigidly on another element: no ground contact, held only through a hinge port",
            )),
            seed_outflow: t.add(
                Variable::input(
                    "seed_outflow",
                    0.0,
                    "kg/s",
                    "product leaving the hopper (wire the seeder's seed_demand here)",
                )
                .min(0.0),
            ),
            outputs: declare_outputs(
                t,
                [
                    ("product_mass", "kg", "product left in the hopper"),
                    ("total_mass", "kg", "mass of cart + product"),
                ],
            ),
        }
    }

    fn configure(
        v: &HopperVars,
        values: &Values,
        chassis: &mut ChassisParams,
    ) -> Result<Self, ModelError> {
        let [x, y, z, l, w, h] = v.tank.map(|vr| values[vr]);
        let hopper = Hopper {
            empty_mass: chassis.mass,
            empty_inertia: chassis.inertia,
            tank: Tank {
                centre: Vec3::new(x, y, z),
                size: Vec3::new(l, w, h),
                capacity: values[v.capacity],
            },
            product: values[v.product_mass0],
            body_product: values[v.product_mass0],
            told_empty: false,
        };
        if hopper.product > hopper.tank.capacity {
            return Err(HopperError::Overfull {
                product: hopper.product,
                capacity: hopper.tank.capacity,
            }
            .into());
        }
        (chassis.mass, chassis.inertia, chassis.com) = hopper.mass_properties();
        chassis.ground_contact = !values.bool(v.carried);
        Ok(hopper)
    }

    fn prepare(
        &mut self,
        v: &HopperVars,
        values: &Values,
        chassis: &mut Chassis,
        _inputs: &mut Inputs,
        step: f64,
        log: &mut Log,
    ) -> Result<(), ModelError> {
        let outflow = values[v.seed_outflow].max(0.0);
        if self.product > 0.0 {
            self.product = (self.product - outflow * step).max(0.0);
        }
        // The body follows the product in steps of MASS_RESOLUTION, and
        // exactly once the flow stops or the tank is empty: each change of
        // mass costs the body a fresh ground-contact evaluation.
        let lag = (self.product - self.body_product).abs();
        if lag >= MASS_RESOLUTION || (lag > 0.0 && (outflow == 0.0 || self.product == 0.0)) {
            let (mass, inertia, com) = self.mass_properties();
            chassis.set_mass_properties(mass, inertia, com)?;
            self.body_product = self.product;
        }
        if self.product == 0.0 && !self.told_empty {
            self.told_empty = true;
            log.event(format!(
                "the hopper is empty: seed_outflow = {outflow} kg/s can no longer be delivered"
            ));
        }
        Ok(())
    }

    fn outputs(&self, v: &HopperVars, _chassis: &Chassis, values: &mut Values, _groups: u32) {
        let [product, total] = v.outputs;
        values[product] = self.product;
        values[total] = self.empty_mass + self.product;
    }
}

/// Hopper parameters it cannot run with.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HopperError {
    #[error(
        "product_mass0 = {product} kg is more than the tank holds (product_capacity = {capacity} kg)"
    )]
    Overfull { product: f64, capacity: f64 },
}

pub type HopperModel = Element<Hopper>;

fmi2::export_fmu!(HopperModel);

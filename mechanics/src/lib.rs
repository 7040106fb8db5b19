//! Mechanics of one element of a sowing unit, in pure Rust (no FFI).
//!
//! - [`ground`]: field surface (height micro-profile), soil strength and rolling resistance;
//! - [`tire`]: radial spring-damper, Brixius traction with a relaxation length, lateral force;
//! - [`chassis`]: a 6-DOF rigid body on its wheels, with wheel-spin coordinates;
//! - [`integrator`]: the fixed-step RK4 used inside doStep.

#![forbid(unsafe_code)]

pub mod chassis;
pub mod ground;
pub mod integrator;
pub mod math;
pub mod tire;

pub use chassis::{
    Chassis, ChassisError, ChassisParams, Inputs, Kinematics, SpinMap, WheelSpec, Wrench,
};
pub use ground::Ground;
pub use tire::{Tire, TireForces};

/// Standard gravity, m/s^2 (acts along -Z of the world frame).
pub const GRAVITY: f64 = 9.81;

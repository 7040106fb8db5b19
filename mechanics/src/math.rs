//! The one place that names the linear-algebra types.
pub use nalgebra::{Matrix3, Matrix4, SVector, UnitQuaternion, Vector3, Vector4};

pub type Vec3 = Vector3<f64>;
pub type Mat3 = Matrix3<f64>;
pub type Quat = UnitQuaternion<f64>;

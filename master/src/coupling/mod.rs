//! Coupling the elements: the hinge law ([`hinge`]), the stability limit of
//! explicit coupling ([`stability`]), placing followers so every hinge
//! closes ([`placement`]), and the Jacobi / Gauss-Seidel fixed-step
//! algorithms ([`algorithm`]) on each element's resolved buffers
//! ([`ElementRt`]).

pub mod algorithm;
mod element;
pub mod hinge;
pub mod placement;
pub mod stability;
mod worker;

pub use algorithm::{StepError, StopRequest, System};
pub use element::ElementRt;
pub use hinge::{HingeLaw, HingeWrench, PortState};

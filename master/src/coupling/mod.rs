//! Coupling the elements: the hinge law ([`hinge`]), the stability limit of
//! explicit coupling ([`stability`]), placing followers so every hinge
//! closes ([`placement`]), and the Jacobi / Gauss-Seidel fixed-step
//! algorithms ([`algorithm`]) on each element's resolved buffers
//! ([`ElementRt`]), Jacobi's steps on several threads ([`worker`]), each
//! coupling and stepping its own lane of the elements (`lane`), when the
//! [`governor`] finds them faster. The timed intervals have the clock's
//! own cost taken off ([`clock`]).

pub mod algorithm;
pub mod clock;
mod element;
pub mod governor;
pub mod hinge;
mod lane;
pub mod placement;
pub mod stability;
pub mod worker;

pub use algorithm::{Planned, SAMPLE_EVERY, StepError, StopRequest, System};
pub use element::ElementRt;
pub use governor::ParallelPolicy;
pub use hinge::{HingeLaw, HingeWrench, PortState};

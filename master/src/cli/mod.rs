//! The commands of the `master` binary beyond `run`, `check` and `info`.

pub mod analysis;
pub mod animate;
pub mod bench;

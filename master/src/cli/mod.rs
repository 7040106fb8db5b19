//! The commands of the `master` binary beyond `run`, `check` and `info`,
//! and [`outln!`]: the commands' standard output.

/// `println!` for the commands' output: a closed pipe (`master check X |
/// head -1`) ends the command quietly instead of with a panic.
macro_rules! outln {
    () => {
        $crate::cli::write_out(format_args!(""))
    };
    ($($arg:tt)*) => {
        $crate::cli::write_out(format_args!($($arg)*))
    };
}

pub mod analysis;
pub mod animate;
pub mod bench;
pub mod bench_chains;

use std::io::Write;

use crate::Failure;

/// One line to stdout (see [`outln!`]).
pub fn write_out(args: std::fmt::Arguments<'_>) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{args}").and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(Failure::broken_pipe()),
        Err(e) => Err(Failure::new(format!("standard output: {e}"))),
    }
}

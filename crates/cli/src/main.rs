//! `kirchhoff`: stability maps and trajectories of a rigid body in an ideal fluid.
use std::process::ExitCode;

fn main() -> ExitCode {
    kirchhoff_cli::cli::main()
}

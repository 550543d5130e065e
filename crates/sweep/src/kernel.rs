//! The batched Floquet kernel of this process: chosen by measurement
//! ([`kirchhoff_floquet::chosen_kernel`]) unless the user names one, with `--kernel` on the
//! command line or the environment variable [`KERNEL_ENV`] (the option wins).
//!
//! The choice changes the speed only: every candidate rounds as one-by-one evaluation does,
//! so the tables are bitwise the same whichever kernel computed them. The tables'
//! provenance records it ([`provenance_entries`]).

use crate::error::{SweepError, argument};
use kirchhoff_floquet::{KernelChoice, KernelError, chosen_kernel, parse_kernel, set_kernel};

/// The environment variable that names the kernel (`avx2-fma`, `avx512`, `avx2`,
/// `portable`, `portable-fused`; those this CPU can serve: [`kirchhoff_floquet::candidates`]).
pub const KERNEL_ENV: &str = "KIRCHHOFF_KERNEL";

/// Fixes the kernel from `option` (the `--kernel` argument), else from [`KERNEL_ENV`] if set
/// and not empty; with neither, the kernel is chosen by measurement at the first batched call.
/// A name that is not a kernel this CPU can serve is a usage error naming `--kernel` or
/// `KIRCHHOFF_KERNEL` and the allowed names.
pub fn configure(option: Option<&str>) -> Result<(), SweepError> {
    let (name, value) = match option {
        Some(v) => ("kernel", v.to_string()),
        None => match std::env::var(KERNEL_ENV) {
            Ok(v) if !v.is_empty() => (KERNEL_ENV, v),
            Ok(_) | Err(std::env::VarError::NotPresent) => return Ok(()),
            Err(std::env::VarError::NotUnicode(_)) => {
                return Err(argument(KERNEL_ENV, "not valid UTF-8"));
            }
        },
    };
    let msg = |e: KernelError| argument(name, e.to_string());
    let kernel = parse_kernel(value.trim()).map_err(msg)?;
    set_kernel(kernel).map_err(msg)?;
    Ok(())
}

/// The chosen kernel as provenance entries: `batch_kernel` (its name) and
/// `batch_kernel_choice` (`measured`, `override` or `only`). Asking chooses it if no batched
/// call has yet (a few milliseconds of timing).
pub fn provenance_entries() -> Vec<(String, String)> {
    let KernelChoice { kernel, source, .. } = chosen_kernel();
    vec![
        ("batch_kernel".into(), kernel.name().into()),
        ("batch_kernel_choice".into(), source.name().into()),
    ]
}

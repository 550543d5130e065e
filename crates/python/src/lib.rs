//! `kirchhoff._kirchhoff`: the engine library as a Python extension module (PyO3, the
//! stable ABI of Python ≥ 3.11). The package `kirchhoff` re-exports it; the docstrings
//! here are what `help()` shows, and `python/kirchhoff/_kirchhoff.pyi` types them.
//!
//! - [`body`]: `Body`, an ellipsoid or explicit tensors.
//! - [`floquet`]: `floquet` (one point, the fields of `kirchhoff floquet --json`) and
//!   `floquet_many` (points in SIMD lanes on the rayon pool, the `stability.parquet`
//!   schema).
//! - [`engine`]: `Spec`, `zones`, `sweep`; every long call runs off the interpreter's
//!   lock and stops between batches on Ctrl-C.
//! - [`spec_args`]: specs from keyword arguments or dicts, written as a spec file's TOML
//!   and read by the command line's parser.
//! - [`atlas`]: `Atlas` and `atlas`, the stability atlas of `kirchhoff atlas` in memory
//!   (its five tables), off the interpreter's lock and interruptible between blocks.
//! - [`trajectory`]: `trajectory` (the table of `kirchhoff trajectory`) and `lyapunov`
//!   (`kirchhoff lyapunov --json`, with the running estimate as a table).
//! - [`ic`]: `solve_ic`, initial conditions on the constraint manifold (`kirchhoff ic`).
//! - [`ensemble`]: `EnsembleSpec` and `ensemble`, families of trajectories on the rayon
//!   pool (`kirchhoff ensemble`).
//! - [`pure`]: `pure`, the pure modes' eigenvalues (`kirchhoff pure`, one `L/P` or a
//!   grid as a table).
//! - [`poincare`]: `poincare`, a Poincaré section (`kirchhoff poincare`).
//! - [`kernel`]: `kernel` and `set_kernel`, the batched Floquet kernel of the process.
//! - [`table`]: `Table`, record batches handed over through the Arrow PyCapsule
//!   interface (`__arrow_c_stream__`) without a copy.
//! - [`errors`]: the library's one-line messages as `ValueError`, `RuntimeError` and
//!   `KeyboardInterrupt`.
//!
//! Conventions as everywhere in kirchhoff: `r = P·P/E`, modes `T_a … F_ac`, Jacobi
//! parameter `m = k²`, `μ = ln|ℓ|` per period and `λ = μ/τ`.

use pyo3::prelude::*;

pub mod atlas;
pub mod body;
pub mod engine;
pub mod ensemble;
pub mod errors;
pub mod floquet;
pub mod ic;
pub mod kernel;
pub mod poincare;
pub mod pure;
pub mod spec_args;
pub mod table;
pub mod trajectory;

/// The engine of kirchhoff: Floquet stability of the planar modes of a rigid body in an
/// ideal fluid, zone maps and sweeps as Arrow tables.
#[pymodule]
fn _kirchhoff(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", kirchhoff_sweep::provenance::VERSION)?;
    m.add("GIT_COMMIT", kirchhoff_sweep::provenance::GIT_COMMIT)?;
    m.add_class::<body::PyBody>()?;
    m.add_class::<floquet::PyFloquetResult>()?;
    m.add_class::<table::PyTable>()?;
    m.add_class::<engine::PySpec>()?;
    m.add_class::<engine::PyZoneMap>()?;
    m.add_function(wrap_pyfunction!(floquet::floquet, m)?)?;
    m.add_function(wrap_pyfunction!(floquet::floquet_many, m)?)?;
    m.add_function(wrap_pyfunction!(floquet::_time_floquet, m)?)?;
    m.add_function(wrap_pyfunction!(engine::zones, m)?)?;
    m.add_function(wrap_pyfunction!(engine::sweep, m)?)?;
    m.add_class::<atlas::PyAtlas>()?;
    m.add_function(wrap_pyfunction!(atlas::atlas, m)?)?;
    m.add_class::<trajectory::PyLyapunovResult>()?;
    m.add_class::<ensemble::PyEnsembleSpec>()?;
    m.add_function(wrap_pyfunction!(trajectory::trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory::lyapunov, m)?)?;
    m.add_function(wrap_pyfunction!(ic::solve_ic, m)?)?;
    m.add_function(wrap_pyfunction!(ensemble::ensemble, m)?)?;
    m.add_function(wrap_pyfunction!(pure::pure, m)?)?;
    m.add_function(wrap_pyfunction!(poincare::poincare, m)?)?;
    m.add_function(wrap_pyfunction!(kernel::kernel, m)?)?;
    m.add_function(wrap_pyfunction!(kernel::set_kernel, m)?)?;
    // `KIRCHHOFF_KERNEL` as for the command line: a bad name fails the import, naming it
    kirchhoff_sweep::kernel::configure(None).map_err(errors::sweep_error)?;
    Ok(())
}

//! `kernel` and `set_kernel`: the batched Floquet kernel of this process (chosen by
//! timing on this CPU at the first batched call, or named by `KIRCHHOFF_KERNEL` or
//! `set_kernel`; the numbers never depend on it).

use crate::errors::sweep_error;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The batched Floquet kernel in use: a dict with ``name`` (``"avx2-fma"``, ``"avx512"``,
/// …), ``choice`` (``"measured"``, ``"override"`` or ``"only"``), ``candidates`` (the
/// kernels this CPU can serve) and ``timings`` (``{name: ns per point}`` of the
/// calibration, empty unless measured). Asking chooses it if no batched call has yet.
#[pyfunction]
pub fn kernel(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let choice = py.detach(kirchhoff_floquet::chosen_kernel);
    let d = PyDict::new(py);
    d.set_item("name", choice.kernel.name())?;
    d.set_item("choice", choice.source.name())?;
    let cands: Vec<&str> = kirchhoff_floquet::candidates()
        .iter()
        .map(|k| k.name())
        .collect();
    d.set_item("candidates", cands)?;
    let t = PyDict::new(py);
    for x in &choice.timings {
        t.set_item(x.kernel.name(), x.ns_per_point)?;
    }
    d.set_item("timings", t)?;
    Ok(d)
}

/// Fixes the batched Floquet kernel by name, before the first batched call of the process
/// (the same name again is allowed). ``ValueError`` names the kernels this CPU can serve.
#[pyfunction]
pub fn set_kernel(name: &str) -> PyResult<()> {
    kirchhoff_sweep::kernel::configure(Some(name)).map_err(sweep_error)
}

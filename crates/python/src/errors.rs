//! The library's errors as Python exceptions, with its one-line messages: bad input is a
//! `ValueError` naming the argument or spec key, an interruption a `KeyboardInterrupt`,
//! anything else a `RuntimeError`.

use kirchhoff_sweep::SweepError;
use kirchhoff_sweep::error::Num;
use pyo3::PyErr;
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};

/// `error: source: source …` (what the command line prints with `{:#}`).
pub fn message(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut source = e.source();
    while let Some(cause) = source {
        let c = cause.to_string();
        if !s.ends_with(&c) {
            s = format!("{s}: {c}");
        }
        source = cause.source();
    }
    s
}

/// A `ValueError` with `msg` (which names the argument).
pub fn value_error(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}

/// The Python exception of an engine error.
pub fn sweep_error(e: SweepError) -> PyErr {
    let msg = message(&e);
    if matches!(e, SweepError::Interrupted) {
        PyKeyboardInterrupt::new_err(msg)
    } else if e.is_usage() {
        PyValueError::new_err(msg)
    } else {
        PyRuntimeError::new_err(msg)
    }
}

/// A failure of a computation (not of its input): `RuntimeError`.
pub fn runtime_error(e: &dyn std::error::Error) -> PyErr {
    PyRuntimeError::new_err(message(e))
}

/// Checks a number argument: finite and `> 0`.
pub fn positive(arg: &str, v: f64) -> pyo3::PyResult<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(value_error(format!(
            "{arg}: must be a finite number > 0, got {}",
            Num(v)
        )))
    }
}

/// Checks an integration tolerance: `1e-14 ≤ rtol ≤ 1e-3`, as on the command line.
pub fn rtol(arg: &str, v: f64) -> pyo3::PyResult<f64> {
    if v.is_finite() && (1e-14..=1e-3).contains(&v) {
        Ok(v)
    } else {
        Err(value_error(format!(
            "{arg}: must be between 1e-14 and 1e-3, got {}",
            Num(v)
        )))
    }
}

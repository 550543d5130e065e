//! `pure`: linear stability of the pure modes (steady translation and rotation along one
//! axis, paper §3.1), one `L/P` as the object `kirchhoff pure --json` prints or a grid of
//! them as the table `kirchhoff pure --range … --out` writes.

use crate::body::PyBody;
use crate::errors::{positive, sweep_error, value_error};
use crate::ic::json_to_python;
use crate::table::PyTable;
use kirchhoff_floquet::pure::analyse;
use kirchhoff_sweep::error::Num;
use kirchhoff_sweep::limits::{PURE_ROW_BYTES, check_rows};
use kirchhoff_sweep::provenance::{base_metadata, body_json};
use kirchhoff_sweep::schema::pure_table;
use pyo3::prelude::*;

/// The axes of `axis` (`a`, `b`, `c`, or `all` for a grid).
fn axes(axis: &str, grid: bool) -> PyResult<Vec<usize>> {
    Ok(match axis {
        "a" => vec![0],
        "b" => vec![1],
        "c" => vec![2],
        "all" if grid => vec![0, 1, 2],
        other => {
            return Err(value_error(if grid {
                format!("axis: must be a, b, c or all, got '{other}'")
            } else {
                format!("axis: must be a, b or c (or all with range=), got '{other}'")
            }));
        }
    })
}

/// The linear stability of the pure mode about ``axis`` (``"a"``, ``"b"``, ``"c"``):
/// steady translation with momentum ``P = p`` and rotation ``L = ratio·P`` along it.
///
/// With ``ratio`` (``L/P``, finite, any sign): the object ``kirchhoff pure --json``
/// prints, as a dict — ``l_over_p``, ``eigenvalues`` (closed form, paper §3.1,
/// ``[re, im]`` pairs), ``numeric_eigenvalues`` (faer's, of the numerical 4×4
/// linearisation),
/// ``max_re_lambda``, ``stable``, ``closed_vs_numeric`` and, for the ``a`` axis, the
/// paper's ``critical_l_over_p``. With ``range=(start, stop, n)`` instead: ``n`` equally
/// spaced ``L/P`` from ``start`` to ``stop`` (both included, as ``--range
/// START,STOP,N``; ``axis="all"`` sweeps the three axes), the ``Table`` of ``kirchhoff
/// pure --range … --out`` (``axis, l_over_p, re_0 … im_3, max_re_lambda,
/// closed_vs_numeric, stable``), bitwise. Eigenvalues scale with ``p`` (> 0).
#[pyfunction]
#[pyo3(signature = (body, axis, ratio = None, *, range = None, p = 1.0))]
pub fn pure<'py>(
    py: Python<'py>,
    body: &Bound<'py, PyBody>,
    axis: &str,
    ratio: Option<f64>,
    range: Option<(f64, f64, usize)>,
    p: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let body = &body.get().body;
    let p = positive("p", p)?;
    match (ratio, range) {
        (Some(_), Some(_)) => Err(value_error("range: give ratio or range, not both")),
        (None, None) => Err(value_error(
            "ratio: missing (L/P of one point, or range=(start, stop, n) for a table)",
        )),
        (Some(ratio), None) => {
            let axis_n = axes(axis, false)?[0];
            if !ratio.is_finite() {
                return Err(value_error(format!(
                    "ratio: must be a finite number, got {}",
                    Num(ratio)
                )));
            }
            let r = analyse(body, axis_n, ratio, p)
                .map_err(|e| value_error(format!("ratio, p: {e}")))?;
            let crit = if axis_n == 0 {
                kirchhoff_dynamics::pure::paper_critical_ratio_sq(body).map(f64::sqrt)
            } else {
                None
            };
            // the object of `kirchhoff pure --json` (crates/cli/src/commands/pure.rs)
            let o = serde_json::json!({
                "axis": axis, "l_over_p": ratio, "p": p,
                "eigenvalues": r.eigenvalues, "numeric_eigenvalues": r.numeric_eigenvalues,
                "max_re_lambda": r.max_re_lambda, "stable": r.stable,
                "closed_vs_numeric": r.closed_vs_numeric, "critical_l_over_p": crit,
            });
            json_to_python(py, &o)
        }
        (None, Some((a, b, n))) => {
            let axes = axes(axis, true)?;
            if !(a.is_finite() && b.is_finite() && a < b && (2..=10_000_000).contains(&n)) {
                return Err(value_error(format!(
                    "range: expected (start, stop, n) with start < stop and n >= 2, got ({}, {}, {n})",
                    Num(a),
                    Num(b)
                )));
            }
            check_rows((axes.len() * n) as u64, PURE_ROW_BYTES, "rows")
                .map_err(|e| value_error(format!("range: {e}")))?;
            let rows = py.detach(|| {
                let mut rows = Vec::with_capacity(axes.len() * n);
                for &axis in &axes {
                    for k in 0..n {
                        // the grid of `--range START,STOP,N`, bitwise
                        let ratio = a + (b - a) * k as f64 / (n - 1) as f64;
                        rows.push(
                            analyse(body, axis, ratio, p)
                                .map_err(|e| value_error(format!("range, p: {e}")))?,
                        );
                    }
                }
                Ok::<_, PyErr>(rows)
            })?;
            let mut meta = base_metadata();
            meta.push(("body".into(), body_json(body).to_string()));
            meta.push(("p".into(), p.to_string()));
            let t = PyTable::from_table(pure_table(&rows), &meta).map_err(sweep_error)?;
            Ok(Bound::new(py, t)?.into_any())
        }
    }
}

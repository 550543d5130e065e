//! `poincare`: the crossings of a plane `coordinate = value` in `(P, L)` space by one
//! trajectory of the full system (event location on the dense output), the table of
//! `kirchhoff poincare --out`.

use crate::body::PyBody;
use crate::errors::{positive, rtol as check_rtol, runtime_error, sweep_error, value_error};
use crate::table::PyTable;
use crate::trajectory::initial_state;
use kirchhoff_dynamics::ode::{Direction, OdeOptions};
use kirchhoff_dynamics::trajectory::{Plane, TrajectoryError, poincare_section};
use kirchhoff_sweep::error::Num;
use kirchhoff_sweep::provenance::{base_metadata, body_json};
use kirchhoff_sweep::schema::{STATE_COLUMNS, section_table};
use kirchhoff_sweep::trajectory::ic_metadata;
use pyo3::prelude::*;

/// `COORDINATE=VALUE` (`l_a=0`; names case-insensitive) as the command line reads
/// `--plane`.
fn parse_plane(s: &str) -> PyResult<(usize, f64)> {
    let (c, v) = s.split_once('=').ok_or_else(|| {
        value_error(format!(
            "plane: expected COORDINATE=VALUE like l_a=0, got '{s}'"
        ))
    })?;
    let n = c.trim().to_ascii_lowercase();
    let k = STATE_COLUMNS.iter().position(|x| *x == n).ok_or_else(|| {
        value_error(format!(
            "plane: unknown coordinate '{c}' (one of {})",
            STATE_COLUMNS.join(", ")
        ))
    })?;
    let v: f64 = v
        .trim()
        .parse()
        .map_err(|_| value_error(format!("plane: '{}' is not a number", v.trim())))?;
    if !v.is_finite() {
        return Err(value_error(format!("plane: {} is not finite", Num(v))));
    }
    Ok((k, v))
}

/// The crossings of the plane ``plane = "COORDINATE=VALUE"`` (``"l_a=0"``, coordinates
/// ``p_a`` … ``l_c``) by the trajectory from ``P(0) = p``, ``L(0) = l`` (or
/// ``figure="NAME[:LABEL]"``, a caption preset of the paper) up to ``t_end``: the
/// ``Table`` ``kirchhoff poincare --out`` writes, bitwise (``crossing``, ``t``, ``p_a``
/// … ``l_c``, the invariants, ``rising``), with its metadata (the plane, the direction,
/// the tolerances, the steps). ``direction``: ``"rising"`` (the coordinate increases),
/// ``"falling"`` or ``"both"``; ``rtol = atol`` (``1e-14 ≤ rtol ≤ 1e-3``). One
/// integration, without the interpreter's lock.
#[pyfunction]
#[pyo3(signature = (body, p = None, l = None, t_end = None, *, figure = None, plane = "l_a=0", direction = "rising", rtol = 1e-12))]
#[allow(clippy::too_many_arguments)] // (the Python signature)
pub fn poincare(
    py: Python<'_>,
    body: &Bound<'_, PyBody>,
    p: Option<&Bound<'_, PyAny>>,
    l: Option<&Bound<'_, PyAny>>,
    t_end: Option<f64>,
    figure: Option<&str>,
    plane: &str,
    direction: &str,
    rtol: f64,
) -> PyResult<PyTable> {
    let body_ = body.get();
    let (x0, preset) = initial_state(body_, p, l, figure)?;
    let t_end = positive(
        "t_end",
        t_end.ok_or_else(|| value_error("t_end: missing (the end time, > 0)"))?,
    )?;
    let (k, value) = parse_plane(plane)?;
    let dir = match direction {
        "rising" => Direction::Rising,
        "falling" => Direction::Falling,
        "both" => Direction::Both,
        _ => {
            return Err(value_error(format!(
                "direction: expected rising, falling or both, got '{direction}'"
            )));
        }
    };
    let rtol = check_rtol("rtol", rtol)?;
    let opts = OdeOptions {
        rtol,
        atol: rtol,
        ..OdeOptions::default()
    };
    let section = Plane::coordinate(k, value).map_err(|e| value_error(format!("plane: {e}")))?;
    let b = &body_.body;
    let (cr, stats) = py
        .detach(|| poincare_section(b, x0, t_end, &section, dir, opts))
        .map_err(|e| match e {
            TrajectoryError::InvalidInput { .. } => value_error(e.to_string()),
            e => runtime_error(&e),
        })?;
    // the metadata of `kirchhoff poincare` (crates/cli/src/commands/poincare.rs), less
    // the output folder's run_id
    let mut meta = base_metadata();
    meta.extend(ic_metadata(&x0, preset));
    meta.push(("body".into(), body_json(b).to_string()));
    meta.push(("plane".into(), format!("{} = {value}", STATE_COLUMNS[k])));
    meta.push(("direction".into(), direction.to_string()));
    meta.push(("rtol".into(), format!("{rtol:e}")));
    meta.push(("atol".into(), format!("{rtol:e}")));
    meta.push(("t_end".into(), t_end.to_string()));
    meta.push(("steps".into(), stats.accepted.to_string()));
    PyTable::from_table(section_table(b, &cr), &meta).map_err(sweep_error)
}

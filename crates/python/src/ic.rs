//! `solve_ic`: initial conditions on the constraint manifold (fixed `P·P`, `E`, `L·P`),
//! the report of `kirchhoff ic`.

use crate::body::PyBody;
use crate::errors::{sweep_error, value_error};
use kirchhoff_dynamics::trajectory::{IcError, Sign, Target, Targets, solve_ic as solve};
use kirchhoff_sweep::error::Num;
use kirchhoff_sweep::ic::{Slot, build_problem, parse_slots, report};
use pyo3::prelude::*;
use pyo3::types::PyString;

/// A JSON value as Python objects (through `json.loads`, so numbers round-trip exactly).
pub fn json_to_python<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?
        .call_method1("loads", (PyString::new(py, &v.to_string()),))
}

/// Three slots of `P` or `L`: the command line's text (`"0,-?,1.5"`) or a sequence of
/// three entries, each a number or one of `"?"`, `"+?"`, `"-?"`.
fn slots(arg: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<[Slot; 3]> {
    let Some(v) = v else {
        return Ok([Slot::Fixed(0.0); 3]);
    };
    if let Ok(s) = v.cast::<PyString>() {
        return parse_slots(arg, s.to_str()?).map_err(sweep_error);
    }
    let bad = || {
        value_error(format!(
            "{arg}: expected 3 entries, each a number or \"?\", \"+?\", \"-?\" (? marks an unknown), or text like \"0,-?,1.5\""
        ))
    };
    let items: Vec<Bound<'_, PyAny>> = v
        .try_iter()
        .map_err(|_| bad())?
        .collect::<PyResult<_>>()
        .map_err(|_| bad())?;
    if items.len() != 3 {
        return Err(bad());
    }
    let mut out = [Slot::Fixed(0.0); 3];
    for (n, (o, x)) in out.iter_mut().zip(&items).enumerate() {
        *o = if let Ok(s) = x.cast::<PyString>() {
            match s.to_str()? {
                "?" => Slot::Unknown(Sign::Any),
                "+?" => Slot::Unknown(Sign::Positive),
                "-?" => Slot::Unknown(Sign::Negative),
                other => {
                    return Err(value_error(format!(
                        "{arg}[{n}]: '{other}' is neither a number nor ?, +?, -?"
                    )));
                }
            }
        } else {
            let v: f64 = x.extract().map_err(|_| bad())?;
            if !v.is_finite() {
                return Err(value_error(format!("{arg}[{n}]: {} is not finite", Num(v))));
            }
            Slot::Fixed(v)
        };
    }
    Ok(out)
}

/// A direction with unknown magnitude: three finite numbers, not all zero.
fn direction(arg: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<[f64; 3]>> {
    let Some(v) = v else { return Ok(None) };
    let bad = || value_error(format!("{arg}: expected 3 numbers (a direction)"));
    if v.is_instance_of::<PyString>() {
        return Err(bad());
    }
    let d: [f64; 3] = v.extract().map_err(|_| bad())?;
    if let Some(c) = d.iter().find(|c| !c.is_finite()) {
        return Err(value_error(format!("{arg}: {} is not finite", Num(*c))));
    }
    if d.iter().all(|c| *c == 0.0) {
        return Err(value_error(format!("{arg}: the direction is zero")));
    }
    Ok(Some(d))
}

fn target(arg: &str, v: Option<f64>) -> PyResult<Option<f64>> {
    match v {
        Some(x) if !x.is_finite() => Err(value_error(format!("{arg}: {} is not finite", Num(x)))),
        _ => Ok(v),
    }
}

/// The argument that sets a target.
fn target_arg(t: Target) -> &'static str {
    match t {
        Target::PDotP => "p_dot_p",
        Target::Energy => "energy",
        Target::LDotP => "l_dot_p",
    }
}

/// Initial conditions on the constraint manifold, as ``kirchhoff ic`` finds them: fix
/// some components of ``P`` and ``L``, mark the unknown ones, give target values of
/// ``P·P``, ``E = ½(U·P + Ω·L)`` and ``L·P``, and get every real solution. This is how the
/// paper's §5 captions were made; for Figure zone7fol, dark grey:
///
///     >>> kirchhoff.solve_ic(kirchhoff.Body(), p=[0, "-?", 0], l=["+?", 0, 0.02],
///     ...                    p_dot_p=446.3902, energy=85.6795, l_dot_p=0.0)["solutions"][0]["p"]
///     [0.0, -21.12795..., 0.0]
///
/// ``p``, ``l``: three entries, each a number or ``"?"`` (an unknown of either sign),
/// ``"+?"`` / ``"-?"`` (keep the root of that sign), or the command line's text
/// ``"0,-?,0"``; default all zero. ``p_dir`` / ``l_dir`` instead give a direction whose
/// magnitude (≥ 0) is unknown. Returns the JSON object ``kirchhoff ic`` prints, as a dict:
/// ``targets``, ``unknowns``, ``solutions`` (each with ``p``, ``l``, ``values``,
/// ``invariants`` — with ``ratio = P·P/E`` and ``ratio_over_ms`` — ``residuals`` and the
/// command line's ``args``) and ``body``. A target that cannot be reached is a
/// ``ValueError`` naming it.
#[pyfunction]
#[pyo3(signature = (body, *, p = None, l = None, p_dir = None, l_dir = None, p_dot_p = None, energy = None, l_dot_p = None))]
#[allow(clippy::too_many_arguments)] // (the Python signature)
pub fn solve_ic<'py>(
    py: Python<'py>,
    body: &Bound<'py, PyBody>,
    p: Option<&Bound<'py, PyAny>>,
    l: Option<&Bound<'py, PyAny>>,
    p_dir: Option<&Bound<'py, PyAny>>,
    l_dir: Option<&Bound<'py, PyAny>>,
    p_dot_p: Option<f64>,
    energy: Option<f64>,
    l_dot_p: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let body = &body.get().body;
    let targets = Targets {
        p_dot_p: target("p_dot_p", p_dot_p)?,
        energy: target("energy", energy)?,
        l_dot_p: target("l_dot_p", l_dot_p)?,
    };
    if p.is_some() && p_dir.is_some() {
        return Err(value_error("p_dir: give p or p_dir, not both"));
    }
    if l.is_some() && l_dir.is_some() {
        return Err(value_error("l_dir: give l or l_dir, not both"));
    }
    let p = slots("p", p)?;
    let l = slots("l", l)?;
    let p_dir = direction("p_dir", p_dir)?;
    let l_dir = direction("l_dir", l_dir)?;
    let problem = build_problem(p, l, p_dir, l_dir, targets);
    if problem.unknowns.is_empty() {
        return Err(value_error(
            "p, l: no unknown: mark the components to solve for with ?, +? or -? (or use p_dir/l_dir)",
        ));
    }
    if targets.list().is_empty() {
        return Err(value_error(
            "p_dot_p, energy, l_dot_p: give at least one target",
        ));
    }
    let sols = solve(body, &problem).map_err(|e| {
        let arg = match &e {
            IcError::NoSolution { target, .. } | IcError::Inconsistent { target, .. } => {
                target_arg(*target)
            }
            IcError::SignExcluded { .. } => "p/l",
            _ => "solve_ic",
        };
        value_error(format!("{arg}: {e}"))
    })?;
    json_to_python(py, &report(body, &problem, &sols))
}

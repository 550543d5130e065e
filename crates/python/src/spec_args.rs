//! Specs from keyword arguments or dicts: `zones(body=Body(c=0.5), ratio={...})`,
//! `atlas(b_over_a={...}, families={...})`, `sweep({"ratio": {...}})`. The values are
//! written out as the TOML of a spec file (tables `[body]`, `[ratio]`, … in the order
//! of `sweeps/zones.toml`) and parsed by the command line's own parser into the same
//! spec structs ([`SpecFile`]), so a keyword call and the spec file it spells compute
//! the same tables, bitwise. The text is kept as the tables' `spec` metadata (with
//! `spec_path = "<keywords>"`): `kirchhoff zones` runs it as it is.

use crate::body::PyBody;
use crate::errors::{sweep_error, value_error};
use kirchhoff_sweep::spec::SpecFile;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString};
use std::path::Path;

/// The name a spec from keywords is reported under (in errors and `spec_path`).
pub const KEYWORDS: &str = "<keywords>";

/// The top-level keys of a spec that hold one value, in the order they are written.
const VALUE_KEYS: [&str; 3] = ["name", "energy", "modes"];

/// A number as TOML: the shortest text that reads back as the same `f64`.
fn toml_float(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.into()
    } else {
        // Rust's shortest round-trip form (`1.0`, `0.7`, `1e-10`) is TOML as it is
        format!("{v:?}")
    }
}

/// A key as TOML: bare when it can be, else a quoted string.
fn toml_key(k: &str) -> String {
    if !k.is_empty()
        && k.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        k.to_string()
    } else {
        serde_json::Value::String(k.to_string()).to_string()
    }
}

/// The `[body]` entries of a `Body`: its ellipsoid, or its diagonal tensors `m`, `i`
/// (a spec holds no off-diagonal tensors and no coupling `S`).
fn body_entries(arg: &str, b: &PyBody) -> PyResult<Vec<(String, String)>> {
    if let Some(e) = b.body.ellipsoid_params() {
        return Ok([
            ("a", e.a),
            ("b", e.b),
            ("c", e.c),
            ("rho_s", e.rho_s),
            ("rho_f", e.rho_f),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), toml_float(v)))
        .collect());
    }
    let diagonal = |m: &[[f64; 3]; 3]| {
        (0..3)
            .all(|r| (0..3).all(|c| r == c || m[r][c] == 0.0))
            .then(|| {
                format!(
                    "[{}]",
                    (0..3)
                        .map(|j| toml_float(m[j][j]))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
    };
    let s_zero = b.body.s().iter().flatten().all(|v| *v == 0.0);
    match (diagonal(b.body.m()), diagonal(b.body.i())) {
        (Some(m), Some(i)) if s_zero => Ok(vec![("m".into(), m), ("i".into(), i)]),
        _ => Err(value_error(format!(
            "{arg}: a spec's body is an ellipsoid or diagonal tensors M and I with S = 0; \
             this body has off-diagonal entries (use floquet/floquet_many for it)"
        ))),
    }
}

/// One value as TOML (an inline table for a dict or a `Body`), naming `arg` in errors.
fn toml_value(arg: &str, v: &Bound<'_, PyAny>) -> PyResult<String> {
    if v.is_none() {
        return Err(value_error(format!(
            "{arg}: None is not a value (leave the key out for its default)"
        )));
    }
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(b.is_true().to_string());
    }
    if let Ok(b) = v.cast::<PyBody>() {
        let entries = body_entries(arg, b.get())?;
        return Ok(inline(&entries));
    }
    if v.is_instance_of::<PyInt>() {
        let n: i64 = v
            .extract()
            .map_err(|_| value_error(format!("{arg}: {v} is too large an integer")))?;
        return Ok(n.to_string());
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(serde_json::Value::String(s.to_str()?.to_string()).to_string());
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let entries = dict_entries(arg, d)?;
        return Ok(inline(&entries));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml_float(v.extract()?));
    }
    // numpy scalars: integers through __index__, floats through __float__
    if v.hasattr("__index__")?
        && let Ok(n) = v.call_method0("__index__").and_then(|n| n.extract::<i64>())
    {
        return Ok(n.to_string());
    }
    if let Ok(it) = v.try_iter() {
        let items = it
            .enumerate()
            .map(|(n, x)| toml_value(&format!("{arg}[{n}]"), &x?))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(format!("[{}]", items.join(", ")));
    }
    if let Ok(x) = v.extract::<f64>() {
        return Ok(toml_float(x));
    }
    Err(value_error(format!(
        "{arg}: expected a number, a string, a bool, a list, a dict or a kirchhoff.Body, got {}",
        v.get_type().name()?
    )))
}

/// `k = v` entries of a dict (string keys), each value as TOML.
fn dict_entries(arg: &str, d: &Bound<'_, PyDict>) -> PyResult<Vec<(String, String)>> {
    d.iter()
        .map(|(k, v)| {
            let k: String = k
                .extract()
                .map_err(|_| value_error(format!("{arg}: the keys of a table are strings")))?;
            let v = toml_value(&format!("{arg}.{k}"), &v)?;
            Ok((k, v))
        })
        .collect()
}

fn inline(entries: &[(String, String)]) -> String {
    let inner: Vec<String> = entries
        .iter()
        .map(|(k, v)| format!("{} = {v}", toml_key(k)))
        .collect();
    format!("{{ {} }}", inner.join(", "))
}

/// Writes the table `[path]` of `value` (a dict, or a `Body` for `body`) into `out`: its
/// entries one a line, and a dict whose values are all dicts (`families`) as sub-tables
/// `[path.key.name]` after them.
fn write_table(out: &mut String, path: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
    let mut lines = vec![];
    let mut subtables = vec![];
    if let Ok(b) = value.cast::<PyBody>() {
        lines = body_entries(path, b.get())?;
    } else {
        let d = value.cast::<PyDict>().map_err(|_| {
            value_error(format!(
                "{path}: expected a dict (the spec's [{path}] table){}",
                if path == "body" {
                    " or a kirchhoff.Body"
                } else {
                    ""
                }
            ))
        })?;
        for (k, v) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| value_error(format!("{path}: the keys of a table are strings")))?;
            let nested = v.cast::<PyDict>().ok().filter(|s| {
                !s.is_empty() && s.values().iter().all(|x| x.is_instance_of::<PyDict>())
            });
            match nested {
                Some(s) => subtables.push((k, s.clone())),
                None => lines.push((k.clone(), toml_value(&format!("{path}.{k}"), &v)?)),
            }
        }
    }
    out.push_str(&format!("\n[{path}]\n"));
    for (k, v) in &lines {
        out.push_str(&format!("{} = {v}\n", toml_key(k)));
    }
    for (k, s) in subtables {
        for (name, t) in s.iter() {
            let name: String = name
                .extract()
                .map_err(|_| value_error(format!("{path}.{k}: the keys of a table are strings")))?;
            write_table(
                out,
                &format!("{path}.{}.{}", toml_key(&k), toml_key(&name)),
                &t,
            )?;
        }
    }
    Ok(())
}

/// One entry of a spec being written: a Python value, or TOML text (a default).
pub enum Entry<'py> {
    /// A value (a table's dict, a `Body`, a number, …).
    Py(Bound<'py, PyAny>),
    /// TOML text: a value for a one-value key, the lines of a table for a table.
    Toml(&'static str),
}

/// The order of `sweeps/zones.toml`, in which the keys are written.
const ORDER: [&str; 9] = [
    "name",
    "energy",
    "modes",
    "body",
    "ratio",
    "tolerances",
    "output",
    "zones",
    "atlas",
];

/// The TOML text of a spec given as `(key, entry)` pairs: the one-value keys (`name`,
/// `energy`, `modes`) first, then every other key as a table, in the order of
/// `sweeps/zones.toml` (unknown keys last, for the parser to name).
pub fn spec_text(mut entries: Vec<(&str, Entry<'_>)>) -> PyResult<String> {
    entries.sort_by_key(|(k, _)| ORDER.iter().position(|o| o == k).unwrap_or(ORDER.len()));
    let mut out = String::from("# a spec from keyword arguments (kirchhoff's Python module)\n");
    let (values, tables): (Vec<_>, Vec<_>) =
        entries.iter().partition(|(k, _)| VALUE_KEYS.contains(k));
    for (k, v) in values {
        let v = match v {
            Entry::Py(v) => toml_value(k, v)?,
            Entry::Toml(t) => t.to_string(),
        };
        out.push_str(&format!("{} = {v}\n", toml_key(k)));
    }
    for (k, v) in tables {
        match v {
            Entry::Py(v) => write_table(&mut out, k, v)?,
            Entry::Toml(t) => out.push_str(&format!("\n[{}]\n{t}\n", toml_key(k))),
        }
    }
    Ok(out)
}

/// A spec from a dict of the spec file's structure (`{"body": {...}, "ratio": {...}}`):
/// keys left out take the engine's defaults, as in a spec file.
pub fn spec_from_dict(d: &Bound<'_, PyDict>) -> PyResult<SpecFile> {
    let mut keys = vec![];
    for (k, v) in d.iter() {
        let k: String = k
            .extract()
            .map_err(|_| value_error("spec: the keys of a spec dict are strings"))?;
        keys.push((k, v));
    }
    let entries = keys
        .iter()
        .map(|(k, v)| (k.as_str(), Entry::Py(v.clone())))
        .collect();
    parse(spec_text(entries)?)
}

/// Parses the text written from keywords, as a spec file named [`KEYWORDS`].
pub fn parse(text: String) -> PyResult<SpecFile> {
    SpecFile::parse(Path::new(KEYWORDS), text).map_err(sweep_error)
}

/// What a key left out of `zones(...)`/`atlas(...)` keywords stands for: the values of
/// the paper's zone spec (`sweeps/zones.toml`), the body excepted (absent: the paper's).
pub const PAPER_DEFAULTS: [(&str, &str); 6] = [
    ("name", "\"zones\""),
    ("energy", "1.0"),
    ("modes", "\"all\""),
    (
        "ratio",
        "existence = 400\nend_points = 400\nend_min = 1e-10",
    ),
    ("tolerances", "rtol = 1e-10\nboundary_rtol = 1e-13"),
    ("zones", "min_width_rel = 0.01"),
];

/// The spec of `zones(...)`/`atlas(...)` from keywords: those `given` (`None`: not
/// passed) over [`PAPER_DEFAULTS`].
pub fn keyword_spec<'py>(
    given: Vec<(&'static str, Option<Bound<'py, PyAny>>)>,
) -> PyResult<SpecFile> {
    let mut entries: Vec<(&str, Entry<'py>)> = PAPER_DEFAULTS
        .iter()
        .filter(|(k, _)| !given.iter().any(|(g, v)| g == k && v.is_some()))
        .map(|(k, t)| (*k, Entry::Toml(t)))
        .collect();
    entries.extend(
        given
            .into_iter()
            .filter_map(|(k, v)| v.map(|v| (k, Entry::Py(v)))),
    );
    parse(spec_text(entries)?)
}

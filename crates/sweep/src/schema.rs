//! Every output table's schema in one place: the columns, their order, types and units
//! (recorded in the file's `units` metadata), built from the engine's typed results.
//! Strings appear here, where a schema writes them, and nowhere else in the engine.
//!
//! | table | built by |
//! |---|---|
//! | `stability.parquet` (sweep, zones) | [`rows_table`] |
//! | `zone-boundaries.parquet` | [`boundaries_table`] |
//! | `zones.parquet` | [`zones_table`] |
//! | trajectories (`integrate`, `trajectory`) | [`trajectory_table`], [`push_body_frame_columns`] |
//! | Poincaré sections | [`section_table`] |
//! | ensembles | [`ensemble_table`] |
//! | pure-mode sweeps | [`pure_table`] |
//!
//! **Finite or flagged.** Every float a table holds is a finite number or a null: a
//! result that is not finite is never written as one. The producers mark it — a row
//! whose `status` is `failed` with the reason in `error` (a Floquet point, an ensemble
//! member), a null with a documented meaning (`trace` beyond the `f64` range, carried by
//! `log10_abs_trace`), or an error for the whole computation (a trajectory whose state
//! runs away) — and [`check_finite`], run on every table the sink writes, refuses
//! anything that slipped through.

use crate::ensemble::MemberResult;
use crate::error::{Result, SweepError};
use crate::evaluate::Row;
use crate::table::{Column, Table};
use crate::trajectory::Sampled;
use crate::zones::ZoneMap;
use kirchhoff_dynamics::planar::AXIS_NAMES;
use kirchhoff_dynamics::trajectory::{BodyFrameSamples, Crossing};
use kirchhoff_dynamics::{Body, State};
use kirchhoff_floquet::pure::PureResult;
use rayon::prelude::*;

/// The version of the tables' schemas (their columns' names, types and meanings), in
/// every table's metadata under [`SCHEMA_VERSION_KEY`] (the Parquet files' key-value
/// metadata, the Python module's Arrow schemas). Bumped by every change a reader of the
/// tables would notice; each version's changes are listed in the repository's
/// `CHANGELOG.md`. Version 1 is every table written before the key existed.
pub const SCHEMA_VERSION: u32 = 2;

/// The metadata key of [`SCHEMA_VERSION`].
pub const SCHEMA_VERSION_KEY: &str = "schema_version";

/// The unit (meaning) of the mode-list columns of the zone tables.
const MODE_LIST: &str = "list of mode names (empty: none)";

/// The names of the state components, in state order.
pub const STATE_COLUMNS: [&str; 6] = ["p_a", "p_b", "p_c", "l_a", "l_b", "l_c"];

/// The tables' rule (module docs): every float is finite or null. The first value that
/// is not is an error naming its column and row (and the row's `status`, if the table
/// has one): a producer that let it through has a bug.
pub fn check_finite(t: &Table) -> Result<()> {
    for f in &t.fields {
        let bad = match &f.data {
            Column::F64(v) => v.iter().position(|x| !x.is_finite()).map(|i| (i, v[i])),
            Column::OptF64(v) => v
                .iter()
                .position(|x| x.is_some_and(|x| !x.is_finite()))
                .map(|i| (i, v[i].unwrap_or(f64::NAN))),
            _ => None,
        };
        let Some((row, value)) = bad else {
            continue;
        };
        let status = t
            .fields
            .iter()
            .find(|s| s.name == "status")
            .and_then(|s| match &s.data {
                Column::Str(v) => v.get(row).cloned(),
                Column::Cat { names, codes, .. } => {
                    codes.get(row).and_then(|&c| names.get(c as usize)).cloned()
                }
                _ => None,
            })
            .map(|s| format!(" (status {s})"))
            .unwrap_or_default();
        return Err(SweepError::Internal(format!(
            "column `{}` of row {row}{status} is {value}, not a finite number: a table holds \
             finite numbers or nulls only (a result that is not finite is a failed row with \
             its reason)",
            f.name
        )));
    }
    Ok(())
}

/// The rows as a table (the `stability.parquet` schema).
pub fn rows_table(rows: &[Row]) -> Table {
    type Build = fn(&[Row]) -> Column;
    fn opt(rows: &[Row], g: impl Fn(&Row) -> Option<f64>) -> Column {
        Column::OptF64(rows.iter().map(g).collect())
    }
    // (name, unit, column builder): the columns are built in parallel
    let columns: [(&str, &str, Build); 21] = [
        ("index", "", |rows| {
            Column::I64(rows.iter().map(|r| r.index as i64).collect())
        }),
        ("body_index", "", |rows| {
            Column::I64(rows.iter().map(|r| r.body_index as i64).collect())
        }),
        ("mode", "", |rows| {
            Column::categories(rows.iter().map(|r| Some(r.mode_name)), false)
        }),
        ("family", "", |rows| {
            Column::categories(rows.iter().map(|r| Some(r.family.as_str())), false)
        }),
        ("r", "P.P/E (mass)", |rows| {
            Column::F64(rows.iter().map(|r| r.ratio).collect())
        }),
        ("r_over_ms", "P.P/(E M_s)", |rows| {
            opt(rows, |r| r.ratio_over_ms)
        }),
        ("energy", "energy", |rows| {
            Column::F64(rows.iter().map(|r| r.energy).collect())
        }),
        ("k", "elliptic modulus", |rows| opt(rows, |r| r.k)),
        ("period", "time", |rows| opt(rows, |r| r.period)),
        (
            "trace",
            "Tr C (null beyond the f64 range: see log10_abs_trace)",
            |rows| opt(rows, |r| r.trace),
        ),
        ("log10_abs_trace", "log10|Tr C|", |rows| {
            opt(rows, |r| r.log10_abs_trace)
        }),
        ("mu", "ln|multiplier| per period", |rows| {
            opt(rows, |r| r.mu)
        }),
        ("lambda", "1/time", |rows| opt(rows, |r| r.lambda)),
        ("stability", "", |rows| {
            Column::categories(rows.iter().map(|r| r.stability.map(|s| s.as_str())), true)
        }),
        (
            "trace_tol",
            "uncertainty of Tr C (null beyond the f64 range)",
            |rows| opt(rows, |r| r.trace_tol),
        ),
        ("det_residual", "|det C - 1|", |rows| {
            opt(rows, |r| r.det_residual)
        }),
        ("first_integral_drift", "relative", |rows| {
            opt(rows, |r| r.first_integral_drift)
        }),
        ("closure_error", "relative", |rows| {
            opt(rows, |r| r.closure_error)
        }),
        ("steps", "accepted steps", |rows| {
            Column::OptI64(rows.iter().map(|r| r.steps).collect())
        }),
        ("status", "ok | absent | failed", |rows| {
            Column::categories(rows.iter().map(|r| Some(r.status.as_str())), false)
        }),
        ("error", "", |rows| {
            Column::OptStr(rows.iter().map(|r| r.error.clone()).collect())
        }),
    ];
    let built: Vec<(&str, &str, Column)> = columns
        .par_iter()
        .map(|&(name, unit, build)| (name, unit, build(rows)))
        .collect();
    let mut t = Table::default();
    for (name, unit, data) in built {
        t.push(name, unit, data);
        if name == "body_index" {
            push_body_columns(&mut t, rows);
        }
    }
    t
}

/// The columns of each row's body, after `body_index`: the ellipsoid's `a, b, c, rho_s,
/// rho_f` (null for a body given by its tensors) and the tensors' diagonals `m_a … i_c`,
/// named as in `atlas-bodies.parquet`.
fn push_body_columns(t: &mut Table, rows: &[Row]) {
    for (k, name) in ["a", "b", "c", "rho_s", "rho_f"].into_iter().enumerate() {
        let unit = if k < 3 { "length" } else { "density" };
        let v = rows.iter().map(|r| {
            r.body
                .ellipsoid
                .map(|e| [e.a, e.b, e.c, e.rho_s, e.rho_f][k])
        });
        t.push(name, unit, Column::OptF64(v.collect()));
    }
    for (k, name) in ["m_a", "m_b", "m_c"].into_iter().enumerate() {
        let v = rows.iter().map(|r| r.body.m[k]);
        t.push(name, "mass coefficient", Column::F64(v.collect()));
    }
    for (k, name) in ["i_a", "i_b", "i_c"].into_iter().enumerate() {
        let v = rows.iter().map(|r| r.body.i[k]);
        t.push(
            name,
            "moment of inertia coefficient",
            Column::F64(v.collect()),
        );
    }
}

/// The boundaries as a table (`zone-boundaries.parquet`).
pub fn boundaries_table(map: &ZoneMap, ms: Option<f64>) -> Table {
    let b = &map.boundaries;
    let mut t = Table::default();
    t.push(
        "mode",
        "",
        Column::Str(b.iter().map(|x| x.mode_name.to_string()).collect()),
    );
    t.push("r", "P.P/E", Column::F64(b.iter().map(|x| x.r).collect()));
    t.push(
        "r_over_ms",
        "P.P/(E M_s)",
        Column::OptF64(b.iter().map(|x| ms.map(|m| x.r / m)).collect()),
    );
    t.push(
        "kind",
        "existence | transition | stability",
        Column::Str(b.iter().map(|x| x.kind.as_str().to_string()).collect()),
    );
    t.push(
        "level",
        "Tr C at the boundary",
        Column::OptF64(b.iter().map(|x| x.level).collect()),
    );
    t.push(
        "bracket",
        "final bracket width in r",
        Column::OptF64(b.iter().map(|x| x.bracket).collect()),
    );
    t.push(
        "check_offset",
        "h in r",
        Column::OptF64(b.iter().map(|x| x.check_offset).collect()),
    );
    t.push(
        "check_below",
        "Tr C - level at r - h",
        Column::OptF64(b.iter().map(|x| x.check_below).collect()),
    );
    t.push(
        "check_above",
        "Tr C - level at r + h",
        Column::OptF64(b.iter().map(|x| x.check_above).collect()),
    );
    t
}

/// The zones and fine windows as a table (`zones.parquet`).
pub fn zones_table(map: &ZoneMap, ms: Option<f64>) -> Table {
    let z = &map.zones;
    let mut t = Table::default();
    t.push(
        "zone",
        "",
        Column::Str(z.iter().map(|x| x.zone.clone()).collect()),
    );
    t.push(
        "number",
        "",
        Column::I64(z.iter().map(|x| i64::from(x.number)).collect()),
    );
    t.push(
        "fine_window",
        "fine window (sub-zone)",
        Column::Bool(z.iter().map(|x| x.window).collect()),
    );
    t.push(
        "r_lo",
        "P.P/E",
        Column::F64(z.iter().map(|x| x.r_lo).collect()),
    );
    t.push(
        "r_hi",
        "P.P/E",
        Column::F64(z.iter().map(|x| x.r_hi).collect()),
    );
    t.push(
        "r_lo_over_ms",
        "",
        Column::OptF64(z.iter().map(|x| ms.map(|m| x.r_lo / m)).collect()),
    );
    t.push(
        "r_hi_over_ms",
        "",
        Column::OptF64(z.iter().map(|x| ms.map(|m| x.r_hi / m)).collect()),
    );
    let list = |f: fn(&crate::zones::Zone) -> &[&'static str]| {
        Column::StrList(
            z.iter()
                .map(|x| f(x).iter().map(|m| m.to_string()).collect())
                .collect(),
        )
    };
    t.push("modes_present", MODE_LIST, list(|x| &x.present));
    t.push("modes_unstable", MODE_LIST, list(|x| &x.unstable));
    t.push(
        "modes_unknown",
        "list of mode names: present, stability unknown (points failed); empty: none",
        list(|x| &x.unknown),
    );
    t
}

/// The standard time-series table: t, momenta, invariants.
pub fn trajectory_table(body: &Body, s: &Sampled) -> Table {
    let mut t = Table::default();
    t.push("t", "time", Column::F64(s.t.clone()));
    push_state_columns(&mut t, body, &s.x);
    t
}

/// Appends the orientation quaternion `q_w, q_x, q_y, q_z` and the centre of mass
/// `x, y, z` of body-frame samples.
pub fn push_body_frame_columns(table: &mut Table, f: &BodyFrameSamples) {
    for (k, name) in ["q_w", "q_x", "q_y", "q_z"].iter().enumerate() {
        table.push(
            name,
            "unit quaternion (body to lab)",
            Column::F64(f.q.iter().map(|q| q[k]).collect()),
        );
    }
    for (k, name) in ["x", "y", "z"].iter().enumerate() {
        table.push(
            name,
            "length (centre of mass, lab frame)",
            Column::F64(f.r.iter().map(|r| r[k]).collect()),
        );
    }
}

/// Appends the columns `p_a … l_c` and the invariants `energy, p_dot_p, l_dot_p` of the
/// states `xs`.
pub fn push_state_columns(t: &mut Table, body: &Body, xs: &[State]) {
    for (n, name) in STATE_COLUMNS.iter().enumerate() {
        let unit = if n < 3 {
            "momentum"
        } else {
            "angular momentum"
        };
        t.push(name, unit, Column::F64(xs.iter().map(|x| x[n]).collect()));
    }
    let inv: Vec<_> = xs.iter().map(|x| body.invariants(x)).collect();
    t.push(
        "energy",
        "energy",
        Column::F64(inv.iter().map(|i| i.energy).collect()),
    );
    t.push(
        "p_dot_p",
        "momentum^2",
        Column::F64(inv.iter().map(|i| i.p_dot_p).collect()),
    );
    t.push(
        "l_dot_p",
        "momentum * angular momentum",
        Column::F64(inv.iter().map(|i| i.l_dot_p).collect()),
    );
}

/// The crossings of a Poincaré section: index, time, state, invariants, direction.
pub fn section_table(body: &Body, cr: &[Crossing<6>]) -> Table {
    let mut t = Table::default();
    t.push(
        "crossing",
        "index",
        Column::I64((0..cr.len() as i64).collect()),
    );
    t.push("t", "time", Column::F64(cr.iter().map(|c| c.t).collect()));
    let states: Vec<_> = cr.iter().map(|c| c.y).collect();
    push_state_columns(&mut t, body, &states);
    t.push(
        "rising",
        "crossing along +coordinate",
        Column::Bool(cr.iter().map(|c| c.rising).collect()),
    );
    t
}

/// A pure-mode sweep over `L/P`: axis, `l_over_p`, the four eigenvalues, `max Re λ`, the
/// closed form against faer, stability.
pub fn pure_table(rows: &[PureResult]) -> Table {
    let mut t = Table::default();
    t.push(
        "axis",
        "",
        Column::Str(
            rows.iter()
                .map(|r| AXIS_NAMES[r.axis].to_string())
                .collect(),
        ),
    );
    t.push(
        "l_over_p",
        "L/P (1/length)",
        Column::F64(rows.iter().map(|r| r.ratio).collect()),
    );
    for q in 0..4 {
        t.push(
            &format!("re_{q}"),
            "1/time",
            Column::F64(rows.iter().map(|r| r.eigenvalues[q][0]).collect()),
        );
        t.push(
            &format!("im_{q}"),
            "1/time",
            Column::F64(rows.iter().map(|r| r.eigenvalues[q][1]).collect()),
        );
    }
    t.push(
        "max_re_lambda",
        "1/time",
        Column::F64(rows.iter().map(|r| r.max_re_lambda).collect()),
    );
    t.push(
        "closed_vs_numeric",
        "1/time",
        Column::F64(rows.iter().map(|r| r.closed_vs_numeric).collect()),
    );
    t.push(
        "stable",
        "",
        Column::Bool(rows.iter().map(|r| r.stable).collect()),
    );
    t
}
/// The long table: one row per sample of every member (one row for a failed member).
pub fn ensemble_table(body: &Body, results: &[MemberResult]) -> Table {
    ensemble_table_from(body, results, 0)
}

/// [`ensemble_table`] of the members `first ..` of an ensemble (a shard's: their
/// `trajectory` column is their index in the whole ensemble).
pub fn ensemble_table_from(body: &Body, results: &[MemberResult], first: usize) -> Table {
    let mut traj = Vec::new();
    let mut label = Vec::new();
    let mut status = Vec::new();
    let mut error = Vec::new();
    let mut cols: Vec<Vec<Option<f64>>> = vec![Vec::new(); 7 + 3 + 2 + 3];
    for (n, r) in results.iter().enumerate() {
        let rows: Vec<(Option<f64>, Option<State>)> = match &r.samples {
            Some((t, x)) => t.iter().zip(x).map(|(t, x)| (Some(*t), Some(*x))).collect(),
            None => vec![(None, None)],
        };
        for (t, x) in rows {
            traj.push((first + n) as i64);
            label.push(r.label.clone());
            status.push(if r.error.is_none() { "ok" } else { "failed" }.to_string());
            error.push(r.error.clone());
            cols[0].push(t);
            for k in 0..6 {
                cols[1 + k].push(x.map(|x| x[k]));
            }
            let inv = x.map(|x| body.invariants(&x));
            cols[7].push(inv.map(|i| i.energy));
            cols[8].push(inv.map(|i| i.p_dot_p));
            cols[9].push(inv.map(|i| i.l_dot_p));
            cols[10].push(r.lyapunov.map(|l| l.0));
            cols[11].push(r.lyapunov.map(|l| l.1));
            for k in 0..3 {
                cols[12 + k].push(r.drift.map(|d| d[k]));
            }
        }
    }
    let mut t = Table::default();
    t.push("trajectory", "member index", Column::I64(traj));
    t.push("label", "", Column::Str(label));
    t.push("status", "ok | failed", Column::Str(status));
    t.push("error", "", Column::OptStr(error));
    let names = [
        ("t", "time"),
        ("p_a", "momentum"),
        ("p_b", "momentum"),
        ("p_c", "momentum"),
        ("l_a", "angular momentum"),
        ("l_b", "angular momentum"),
        ("l_c", "angular momentum"),
        ("energy", "energy"),
        ("p_dot_p", "momentum^2"),
        ("l_dot_p", "momentum * angular momentum"),
        (
            "lambda_max",
            "1/time (largest Lyapunov exponent of the member)",
        ),
        (
            "lambda_spread",
            "1/time (max - min of the running estimate, last half)",
        ),
        ("drift_energy", "relative (max over the member)"),
        ("drift_p_dot_p", "relative (max over the member)"),
        ("drift_l_dot_p", "relative to |P||L| (max over the member)"),
    ];
    for ((name, unit), c) in names.iter().zip(cols) {
        t.push(name, unit, Column::OptF64(c));
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regress_check_finite_refuses_what_is_not_finite_or_null() {
        let mut t = Table::default();
        t.push("x", "", Column::F64(vec![1.0, 2.0]))
            .push("y", "", Column::OptF64(vec![None, Some(3.0)]))
            .push(
                "status",
                "",
                Column::categories([Some("ok"), Some("failed")].into_iter(), false),
            );
        assert!(check_finite(&t).is_ok());
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut u = t.clone();
            u.fields[1].data = Column::OptF64(vec![None, Some(bad)]);
            let msg = check_finite(&u).unwrap_err().to_string();
            assert!(
                msg.contains("column `y` of row 1 (status failed)") && msg.contains("finite"),
                "{msg}"
            );
            let mut u = t.clone();
            u.fields[0].data = Column::F64(vec![bad, 1.0]);
            let msg = check_finite(&u).unwrap_err().to_string();
            assert!(msg.contains("column `x` of row 0 (status ok)"), "{msg}");
        }
    }

    #[cfg(feature = "parquet")]
    #[test]
    fn regress_the_sink_writes_no_table_with_a_value_that_is_not_finite() {
        let dir = std::env::temp_dir().join(format!("kirchhoff-finite-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.parquet");
        let mut t = Table::default();
        t.push("energy", "", Column::F64(vec![1.0, f64::INFINITY]));
        assert!(crate::table::write_parquet(&path, &t, &[]).is_err());
        assert!(!path.exists() && !crate::table::temp_path(&path).exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

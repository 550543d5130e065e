//! The atlas's per-body tables: `atlas-bodies` (one row per body), `atlas-zones` and
//! `atlas-boundaries` (the rows `kirchhoff zones` writes for that body alone, with the
//! body's columns in front).

use super::bodies::AtlasBody;
use super::classes::{canonical_sequence, class_id, sequence};
use crate::schema::{boundaries_table, zones_table};
use crate::table::{Column, Field, Table};
use crate::zones::ZoneMap;

/// One body's zone map (its sweep rows dropped), or why it failed.
#[derive(Clone, Debug)]
pub struct BodyOutcome {
    /// The body.
    pub body: AtlasBody,
    /// Its zone map, or the error that stopped it.
    pub map: Result<ZoneMap, String>,
}

impl BodyOutcome {
    /// The canonical sequence and class id (`None` for a failed body and for a partial
    /// one, whose zones are not all known: [`ZoneMap::is_partial`]).
    pub fn class(&self) -> Option<(String, String)> {
        self.map.as_ref().ok().filter(|m| !m.is_partial()).map(|m| {
            let c = canonical_sequence(m, &self.body.point.body);
            let id = class_id(&c);
            (c, id)
        })
    }

    /// `ok`, `partial` (the map is [partial](ZoneMap::is_partial): some mode's stability
    /// unknown somewhere, each place with a warning) or `failed` (no map).
    pub fn status(&self) -> &'static str {
        match &self.map {
            Ok(m) if m.is_partial() => "partial",
            Ok(_) => "ok",
            Err(_) => "failed",
        }
    }
}

/// Appends `other`'s rows to `into` (same columns in the same order and types).
fn append(into: &mut Table, other: Table) {
    if into.fields.is_empty() {
        *into = other;
        return;
    }
    for (a, b) in into.fields.iter_mut().zip(other.fields) {
        debug_assert_eq!(a.name, b.name);
        match (&mut a.data, b.data) {
            (Column::F64(x), Column::F64(y)) => x.extend(y),
            (Column::OptF64(x), Column::OptF64(y)) => x.extend(y),
            (Column::I64(x), Column::I64(y)) => x.extend(y),
            (Column::OptI64(x), Column::OptI64(y)) => x.extend(y),
            (Column::Str(x), Column::Str(y)) => x.extend(y),
            (Column::OptStr(x), Column::OptStr(y)) => x.extend(y),
            (Column::Bool(x), Column::Bool(y)) => x.extend(y),
            (Column::StrList(x), Column::StrList(y)) => x.extend(y),
            (x, y) => unreachable!(
                "atlas tables: column {} changed type: {x:?} / {y:?}",
                a.name
            ),
        }
    }
}

/// The body's columns repeated `n` times, in front of its zone or boundary rows.
fn body_columns(b: &AtlasBody, n: usize) -> Vec<Field> {
    let f = |name: &str, unit: &str, data: Column| Field {
        name: name.into(),
        unit: unit.into(),
        data,
    };
    vec![
        f(
            "body",
            "index in atlas-bodies",
            Column::I64(vec![b.index as i64; n]),
        ),
        f(
            "set",
            "grid or family name",
            Column::Str(vec![b.set.clone(); n]),
        ),
        f("p", "family parameter", Column::OptF64(vec![b.p; n])),
        f("b_over_a", "", Column::OptF64(vec![b.b_over_a; n])),
        f("c_over_b", "", Column::OptF64(vec![b.c_over_b; n])),
        f(
            "density_ratio",
            "rho_s/rho_f",
            Column::OptF64(vec![b.density_ratio; n]),
        ),
    ]
}

fn with_body(b: &AtlasBody, mut t: Table) -> Table {
    let n = t.rows();
    let mut fields = body_columns(b, n);
    fields.append(&mut t.fields);
    Table { fields }
}

/// The zones of every body that has a map (an empty map for the columns of none).
pub fn atlas_zones_table(out: &[BodyOutcome]) -> Table {
    let mut t = Table::default();
    for o in out {
        if let Ok(m) = &o.map {
            append(
                &mut t,
                with_body(&o.body, zones_table(m, o.body.point.body.solid_mass())),
            );
        }
    }
    if t.fields.is_empty() {
        t = empty(zones_table);
    }
    t
}

/// The boundaries of every body that has a map.
pub fn atlas_boundaries_table(out: &[BodyOutcome]) -> Table {
    let mut t = Table::default();
    for o in out {
        if let Ok(m) = &o.map {
            let ms = o.body.point.body.solid_mass();
            append(&mut t, with_body(&o.body, boundaries_table(m, ms)));
        }
    }
    if t.fields.is_empty() {
        t = empty(boundaries_table);
    }
    t
}

/// A table's columns with no rows.
fn empty(f: impl Fn(&ZoneMap, Option<f64>) -> Table) -> Table {
    let map = ZoneMap {
        samples: vec![],
        boundaries: vec![],
        zones: vec![],
        warnings: vec![],
    };
    let b = AtlasBody {
        index: 0,
        set: String::new(),
        p: None,
        b_over_a: None,
        c_over_b: None,
        density_ratio: None,
        point: crate::plan::BodyPoint {
            index: 0,
            ellipsoid: None,
            body: kirchhoff_dynamics::Body::paper(),
            modes: vec![],
        },
    };
    with_body(&b, f(&map, None))
}

/// One row per body: parameters, tensors, counts, the zone sequence and its class.
pub fn atlas_bodies_table(out: &[BodyOutcome]) -> Table {
    let mut t = Table::default();
    let col = |g: &dyn Fn(&BodyOutcome) -> Option<f64>| Column::OptF64(out.iter().map(g).collect());
    let bodies: Vec<&AtlasBody> = out.iter().map(|o| &o.body).collect();
    let e = |k: usize| {
        Column::OptF64(
            bodies
                .iter()
                .map(|b| {
                    b.point
                        .ellipsoid
                        .map(|e| [e.a, e.b, e.c, e.rho_s, e.rho_f][k])
                })
                .collect(),
        )
    };
    let md = |k: usize| Column::F64(bodies.iter().map(|b| b.point.body.m_diag()[k]).collect());
    let id = |k: usize| Column::F64(bodies.iter().map(|b| b.point.body.i_diag()[k]).collect());
    t.push(
        "body",
        "index",
        Column::I64(bodies.iter().map(|b| b.index as i64).collect()),
    );
    t.push(
        "set",
        "grid or family name",
        Column::Str(bodies.iter().map(|b| b.set.clone()).collect()),
    );
    t.push("p", "family parameter", col(&|o| o.body.p));
    t.push("b_over_a", "", col(&|o| o.body.b_over_a));
    t.push("c_over_b", "", col(&|o| o.body.c_over_b));
    t.push(
        "density_ratio",
        "rho_s/rho_f",
        col(&|o| o.body.density_ratio),
    );
    for (k, n) in ["a", "b", "c", "rho_s", "rho_f"].iter().enumerate() {
        t.push(n, "", e(k));
    }
    for (k, n) in ["m_a", "m_b", "m_c"].iter().enumerate() {
        t.push(n, "mass coefficient", md(k));
    }
    for (k, n) in ["i_a", "i_b", "i_c"].iter().enumerate() {
        t.push(n, "moment of inertia coefficient", id(k));
    }
    t.push(
        "m_s",
        "solid mass",
        col(&|o| o.body.point.body.solid_mass()),
    );
    t.push(
        "status",
        "ok | partial (some mode's stability unknown: see n_warnings) | failed",
        Column::Str(out.iter().map(|o| o.status().to_string()).collect()),
    );
    t.push(
        "error",
        "why the zone map failed",
        Column::OptStr(out.iter().map(|o| o.map.as_ref().err().cloned()).collect()),
    );
    let count = |f: &dyn Fn(&ZoneMap) -> usize| {
        Column::OptI64(
            out.iter()
                .map(|o| o.map.as_ref().ok().map(|m| f(m) as i64))
                .collect(),
        )
    };
    t.push(
        "n_zones",
        "",
        count(&|m| m.zones.iter().filter(|z| !z.window).count()),
    );
    t.push(
        "n_windows",
        "",
        count(&|m| m.zones.iter().filter(|z| z.window).count()),
    );
    t.push("n_boundaries", "", count(&|m| m.boundaries.len()));
    t.push("n_warnings", "", count(&|m| m.warnings.len()));
    t.push(
        "sequence",
        "unstable modes per zone, ' | ' between zones, '-' for none, 'T_c?' unknown",
        Column::OptStr(
            out.iter()
                .map(|o| o.map.as_ref().ok().map(sequence))
                .collect(),
        ),
    );
    let classes: Vec<Option<(String, String)>> = out.iter().map(BodyOutcome::class).collect();
    t.push(
        "canonical_sequence",
        "the sequence with axes renamed by increasing M",
        Column::OptStr(
            classes
                .iter()
                .map(|c| c.as_ref().map(|c| c.0.clone()))
                .collect(),
        ),
    );
    t.push(
        "class",
        "structure class: hash of canonical_sequence",
        Column::OptStr(classes.into_iter().map(|c| c.map(|c| c.1)).collect()),
    );
    t
}

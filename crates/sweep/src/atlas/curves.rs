//! The atlas's boundary curves: for each family with `curves = true`, every stability
//! boundary traced through its stations by [`crate::continuation`], and the tables
//! `atlas-curves` (one row per traced point) and `atlas-events` (codimension-2 points).

use super::bodies::AtlasPlan;
use super::spec::{FamilyDef, FamilyParam};
use crate::continuation::{self, CurveOptions, EllipsoidFamily, FamilyCurves, trace_family};
use crate::plan::RatioGrid;
use crate::progress::Progress;
use crate::table::{Column, Table};
use kirchhoff_dynamics::planar::Mode;

/// The family as the continuation sees it: the base body with one parameter varied over
/// the stations' range.
pub fn ellipsoid_family(plan: &AtlasPlan, f: &FamilyDef) -> EllipsoidFamily {
    EllipsoidFamily {
        base: plan.base,
        param: match f.param {
            FamilyParam::B => continuation::FamilyParam::B,
            FamilyParam::C => continuation::FamilyParam::C,
            FamilyParam::DensityRatio => continuation::FamilyParam::DensityRatio,
        },
        lo: f.stations[0],
        hi: f.stations[f.stations.len() - 1],
        log: f.log,
    }
}

/// The continuation's options from the atlas's per-body settings: the same sampling in
/// `r` (`existence`, `end_points`, `end_min`) and tolerances as each body's zone map.
pub fn curve_options(plan: &AtlasPlan, f: &FamilyDef) -> CurveOptions {
    CurveOptions {
        discovery_p: f.discovery_p,
        ..template_curve_options(plan)
    }
}

/// [`curve_options`] without a family: the default columns in `p`.
pub fn template_curve_options(plan: &AtlasPlan) -> CurveOptions {
    let t = &plan.template;
    let mut o = CurveOptions {
        rtol: t.rtol,
        boundary_rtol: t.boundary_rtol,
        boundary_r_tol: t.boundary_r_tol,
        ..CurveOptions::default()
    };
    if let RatioGrid::Existence {
        n,
        end_points,
        end_min,
    } = t.ratio
    {
        o.discovery_r = n.max(2);
        o.end_points = end_points.max(2);
        o.end_min = end_min;
    }
    o
}

/// Traces the boundary curves of family `f` through its stations.
pub fn family_curves(
    plan: &AtlasPlan,
    f: &FamilyDef,
    progress: &dyn Progress,
) -> crate::Result<FamilyCurves> {
    let fam = ellipsoid_family(plan, f);
    trace_family(
        &fam,
        &Mode::ALL,
        &f.stations,
        &curve_options(plan, f),
        progress,
    )
}

/// One row per traced point of every family's curves (`atlas-curves.parquet`).
pub fn curves_table(all: &[(String, FamilyCurves)]) -> Table {
    let rows: Vec<(&str, &continuation::Curve, &continuation::CurvePoint)> = all
        .iter()
        .flat_map(|(name, fc)| {
            fc.curves
                .iter()
                .flat_map(move |c| c.points.iter().map(move |p| (name.as_str(), c, p)))
        })
        .collect();
    let mut t = Table::default();
    t.push(
        "family",
        "",
        Column::Str(rows.iter().map(|r| r.0.to_string()).collect()),
    );
    t.push(
        "curve",
        "id within the family",
        Column::I64(rows.iter().map(|r| r.1.id as i64).collect()),
    );
    t.push(
        "mode",
        "",
        Column::Str(rows.iter().map(|r| r.1.mode_name.to_string()).collect()),
    );
    t.push(
        "level",
        "Tr C on the curve (3 or -1)",
        Column::F64(rows.iter().map(|r| r.1.level).collect()),
    );
    t.push(
        "start",
        "how the curve's first point ends it",
        Column::Str(
            rows.iter()
                .map(|r| r.1.start.as_str().to_string())
                .collect(),
        ),
    );
    t.push(
        "end",
        "how its last point ends it",
        Column::Str(rows.iter().map(|r| r.1.end.as_str().to_string()).collect()),
    );
    t.push(
        "closed",
        "an island",
        Column::Bool(rows.iter().map(|r| r.1.closed).collect()),
    );
    t.push(
        "s",
        "arc length in the unit square of the (p, r) map",
        Column::F64(rows.iter().map(|r| r.2.s).collect()),
    );
    t.push(
        "p",
        "family parameter",
        Column::F64(rows.iter().map(|r| r.2.p).collect()),
    );
    t.push(
        "r",
        "P.P/E",
        Column::F64(rows.iter().map(|r| r.2.r).collect()),
    );
    t.push(
        "r_over_ms",
        "P.P/(E M_s)",
        Column::OptF64(rows.iter().map(|r| r.2.r_over_ms).collect()),
    );
    t.push(
        "residual_r",
        "|g| / |dg/dr|: distance in r to the root at this p (null at a turning point in \
         p, where dg/dr = 0)",
        Column::OptF64(
            rows.iter()
                .map(|r| Some(r.2.residual_r).filter(|v| v.is_finite()))
                .collect(),
        ),
    );
    t.push(
        "station",
        "the crossing of a station, root-found at fixed p",
        Column::Bool(rows.iter().map(|r| r.2.station).collect()),
    );
    t
}

/// A traced curve as the figures draw it: mode, level, points `(p, r)`.
pub type TracedCurve = (String, f64, Vec<(f64, f64)>);

/// What the figures and the report need of a family's traced curves (kept in a shard's
/// summary, so that the merge draws them as an unsharded run does).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TracedFamily {
    /// The family's name.
    pub name: String,
    /// Per curve: mode, level, points `(p, r)`.
    pub curves: Vec<TracedCurve>,
    /// The events, as the rows of `atlas-events`.
    pub events: Vec<TracedEvent>,
    /// The continuation's notes.
    pub notes: Vec<String>,
    /// The continuation's warnings.
    pub warnings: Vec<String>,
}

/// One codimension-2 event (a row of `atlas-events`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TracedEvent {
    /// The kind (`existence`, `transition`, …).
    pub kind: String,
    /// The family parameter.
    pub p: f64,
    /// `r`, when the event has one.
    pub r: Option<f64>,
    /// Curve ids, comma separated.
    pub curves: String,
    /// The modes' names.
    pub modes: Vec<String>,
    /// Detail.
    pub detail: String,
}

impl TracedFamily {
    /// The figure's and report's view of family `name`'s traced curves.
    pub fn new(name: &str, fc: &FamilyCurves) -> Self {
        let join = |v: Vec<String>| v.join(",");
        TracedFamily {
            name: name.to_string(),
            curves: fc
                .curves
                .iter()
                .map(|c| {
                    let pts = c.points.iter().map(|q| (q.p, q.r)).collect();
                    (c.mode_name.to_string(), c.level, pts)
                })
                .collect(),
            events: fc
                .events
                .iter()
                .map(|e| TracedEvent {
                    kind: e.kind.as_str().to_string(),
                    p: e.p,
                    r: e.r,
                    curves: join(e.curves.iter().map(|c| c.to_string()).collect()),
                    modes: e.modes.iter().map(|m| m.to_string()).collect(),
                    detail: e.detail.clone(),
                })
                .collect(),
            notes: fc.notes.clone(),
            warnings: fc.warnings.clone(),
        }
    }
}

/// The codimension-2 events of every family (`atlas-events.parquet`).
pub fn events_table(all: &[(String, FamilyCurves)]) -> Table {
    let traced: Vec<TracedFamily> = all.iter().map(|(n, fc)| TracedFamily::new(n, fc)).collect();
    traced_events_table(&traced)
}

/// [`events_table`] from the families' [`TracedFamily`] views.
pub fn traced_events_table(all: &[TracedFamily]) -> Table {
    let rows: Vec<(&str, &TracedEvent)> = all
        .iter()
        .flat_map(|f| f.events.iter().map(move |e| (f.name.as_str(), e)))
        .collect();
    let mut t = Table::default();
    t.push(
        "family",
        "",
        Column::Str(rows.iter().map(|r| r.0.to_string()).collect()),
    );
    t.push(
        "kind",
        "existence | transition | window_closing | pinch | mode_crossing | spheroid_limit",
        Column::Str(rows.iter().map(|r| r.1.kind.clone()).collect()),
    );
    t.push(
        "p",
        "family parameter",
        Column::F64(rows.iter().map(|r| r.1.p).collect()),
    );
    t.push(
        "r",
        "P.P/E",
        Column::OptF64(rows.iter().map(|r| r.1.r).collect()),
    );
    t.push(
        "curves",
        "ids in atlas-curves, comma separated",
        Column::Str(rows.iter().map(|r| r.1.curves.clone()).collect()),
    );
    t.push(
        "modes",
        "list of mode names",
        Column::StrList(rows.iter().map(|r| r.1.modes.clone()).collect()),
    );
    t.push(
        "detail",
        "",
        Column::Str(rows.iter().map(|r| r.1.detail.clone()).collect()),
    );
    t
}

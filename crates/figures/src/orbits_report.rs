//! The `orbits-report.html` of `kirchhoff orbits`: the branch diagram with the zone
//! numbers, the `L`-space views of the elliptic regions ([`crate::orbit_views`]), the
//! families and the events tables (the data of `orbits.parquet` and
//! `orbit-events.parquet`), warnings, the spec and the tables' provenance, built with
//! [`crate::html`] like the zones report.

use crate::html::{Report, Svg, Table};
use crate::orbit_views::{OrbitView, PERIODS, PERTURBATIONS};
use kirchhoff_dynamics::Body;
use kirchhoff_floquet::orbit::DiagramFamily;
use kirchhoff_sweep::spec::SpecFile;
use kirchhoff_sweep::table::Column;

/// The report's file name (next to the zones report's `report.html`, which links to it).
pub const REPORT_FILE: &str = "orbits-report.html";

/// Size of the branch diagram.
pub const BRANCH_SIZE: (u32, u32) = (1100, 750);
/// Size of an `L`-space view.
pub const VIEW_SIZE: (u32, u32) = (900, 800);

/// The families table: one row per family.
fn families_table(families: &[DiagramFamily]) -> Table {
    let mut name = Vec::new();
    let mut parent = Vec::new();
    let mut status = Vec::new();
    let mut points = Vec::new();
    let (mut r0, mut r1, mut t0, mut t1) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut stab = Vec::new();
    let mut stop = Vec::new();
    for f in families {
        name.push(f.name.clone());
        parent.push(f.parent.clone());
        match &f.result {
            Err(e) => {
                status.push("failed".to_string());
                points.push(0);
                for c in [&mut r0, &mut r1, &mut t0, &mut t1] {
                    c.push(None);
                }
                stab.push(None);
                stop.push(Some(e.to_string()));
            }
            Ok(fam) => {
                status.push(f.status().as_str().to_string());
                points.push(fam.points.len() as i64);
                let mm = |v: &mut dyn Iterator<Item = f64>| {
                    v.fold((f64::INFINITY, f64::NEG_INFINITY), |a, x| {
                        (a.0.min(x), a.1.max(x))
                    })
                };
                let (a, b) = mm(&mut fam.points.iter().map(|p| p.r));
                let (c, d) = mm(&mut fam.points.iter().map(|p| p.period));
                r0.push(a.is_finite().then_some(a));
                r1.push(b.is_finite().then_some(b));
                t0.push(c.is_finite().then_some(c));
                t1.push(d.is_finite().then_some(d));
                let mut classes: Vec<&str> = fam
                    .points
                    .iter()
                    .map(|p| p.multipliers.stability.as_str())
                    .collect();
                classes.sort_unstable();
                classes.dedup();
                stab.push(Some(classes.join(" ")));
                stop.push(f.end());
            }
        }
    }
    Table::new(
        "families",
        "Families: the planar modes and the families that branch off them (orbits.parquet)",
    )
    .column("family", "", Column::Str(name))
    .column("parent", "", Column::OptStr(parent))
    .column("status", "", Column::Str(status))
    .column("points", "", Column::I64(points))
    .column("r_lo", "P·P/E", Column::OptF64(r0))
    .column("r_hi", "P·P/E", Column::OptF64(r1))
    .column("period_lo", "at E = 1", Column::OptF64(t0))
    .column("period_hi", "at E = 1", Column::OptF64(t1))
    .column("stability", "classes met", Column::OptStr(stab))
    .column("stop", "or error", Column::OptStr(stop))
    .digits("r_lo", 10)
    .digits("r_hi", 10)
}

/// The views table: the orbit of each view and its checks.
fn views_table(views: &[OrbitView]) -> Table {
    let o = |f: &dyn Fn(&crate::orbit_views::ViewOrbit) -> f64| -> Column {
        Column::OptF64(views.iter().map(|v| v.orbit.as_ref().map(f)).collect())
    };
    Table::new(
        "views",
        "The orbits of the L-space views: the family point nearest the caption's r, and the \
         closure max|x(T) − x₀|/max|x₀| of its re-integration over one period (DOP853, \
         rtol 1e-11), independent of the shooting",
    )
    .column(
        "file",
        "",
        Column::Str(views.iter().map(|v| v.spec.file.to_string()).collect()),
    )
    .column(
        "zone",
        "",
        Column::OptStr(views.iter().map(|v| v.zone.clone()).collect()),
    )
    .column(
        "r_caption",
        "P·P/E",
        Column::F64(views.iter().map(|v| v.spec.r).collect()),
    )
    .column("r", "P·P/E", o(&|x| x.point.r))
    .column(
        "family",
        "",
        Column::OptStr(
            views
                .iter()
                .map(|v| v.orbit.as_ref().map(|x| x.family.clone()))
                .collect(),
        ),
    )
    .column("period", "at E = 1", o(&|x| x.point.period))
    .column(
        "stability",
        "",
        Column::OptStr(
            views
                .iter()
                .map(|v| {
                    v.orbit
                        .as_ref()
                        .map(|x| x.point.multipliers.stability.as_str().to_string())
                })
                .collect(),
        ),
    )
    .column("pair_sum", "ℓ + 1/ℓ", o(&|x| x.point.multipliers.pair_sum))
    .column("closure", "", o(&|x| x.closure))
    .digits("r", 10)
    .digits("closure", 3)
}

/// The report. `branch` and `views` are the rendered figures (`None` with `--no-plot`);
/// `events` is the events table (`orbit-events.parquet`); `meta` the tables' provenance;
/// `zones_report`: the folder has the zones report (`report.html`), which is linked.
#[allow(clippy::too_many_arguments)]
pub fn orbits_report(
    families: &[DiagramFamily],
    body: &Body,
    spec: &SpecFile,
    meta: &[(String, String)],
    events: &kirchhoff_sweep::table::Table,
    views: &[OrbitView],
    branch: Option<Svg>,
    view_svgs: Vec<Svg>,
    zones_report: bool,
) -> Report {
    let name = meta
        .iter()
        .find(|(k, _)| k == "name")
        .map_or("orbits", |(_, v)| v.as_str());
    let mut report = Report::new(&format!("kirchhoff orbits: {name}"));
    let m = body.m_diag();
    let i = body.i_diag();
    let n_ok = families.iter().filter(|f| f.result.is_ok()).count();
    let s = report.section("Branch diagram");
    s.paragraph(&format!(
        "{} families ({n_ok} continued, {} failed to start) of periodic orbits: the six \
         planar modes and the families that branch off them at their stability boundaries. \
         r = P·P/E, periods at E = 1. Body: M = ({:.4}, {:.4}, {:.4}), I = ({:.4}, {:.4}, \
         {:.4}).",
        families.len(),
        families.len() - n_ok,
        m[0],
        m[1],
        m[2],
        i[0],
        i[1],
        i[2],
    ));
    if zones_report {
        s.link(
            "The zone diagram of this body (kirchhoff zones, same folder):",
            "report.html",
            "report.html",
        );
    }
    match branch {
        Some(svg) => {
            s.figure(
                svg,
                "Period (E = 1) against r of every family, each point coloured by its \
                 stability (elliptic green, hyperbolic red, flip-hyperbolic orange, parabolic \
                 black); the planar modes as lines in their mode colour; their stability \
                 boundaries grey; the zone boundaries light, with the zone numbers along the \
                 top. The same figure as orbit-branches.svg.",
            );
        }
        None => {
            s.paragraph("Figures skipped (--no-plot).");
        }
    }
    let s = report.section("L-space views");
    s.paragraph(&format!(
        "The periodic orbit of the paper's elliptic regions at the captions' r (the family \
         point nearest it), L(t) over one period (black), and nearby trajectories from its \
         L perturbed in the projection plane by {} of |L|, rescaled to E = 1, over {PERIODS} \
         periods.",
        PERTURBATIONS
            .iter()
            .map(|e| format!("{}%", 100.0 * e))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    for (v, svg) in views.iter().zip(view_svgs) {
        s.figure(
            svg,
            &format!(
                "{} (r = {} from the paper's {}). The same figure as {}.",
                v.title(),
                v.spec.r,
                v.spec.source,
                v.spec.file
            ),
        );
    }
    s.table(views_table(views));
    report.section("Families").table(families_table(families));
    report.section("Events").table(
        Table::from_table(
            "events",
            "Located events (fold, branch point, period doubling) and each family's stop row \
             (orbit-events.parquet)",
            events,
        )
        .select(&[
            "family",
            "kind",
            "planar_mode",
            "r",
            "period",
            "pair_sum",
            "planar_amplitude",
            "after_point",
            "detail",
        ])
        .digits("r", 12),
    );
    let warnings: Vec<String> = families
        .iter()
        .filter_map(|f| match &f.result {
            Err(e) => Some(format!("{}: failed: {e}", f.name)),
            Ok(_) => f.limit(),
        })
        .collect();
    report.run_sections(
        &warnings,
        &spec.path.display().to_string(),
        &spec.text,
        meta,
    );
    report
}

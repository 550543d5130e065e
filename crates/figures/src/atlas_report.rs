//! The `report.html` of `kirchhoff atlas`: the figures inline, the structure classes, the
//! bodies (one row each, the columns of `atlas-bodies.parquet` a reader sorts by), the
//! codimension-2 events when curves were traced, warnings, spec and provenance.

use crate::html::{Report, Svg, Table};
use kirchhoff_sweep::atlas::{AtlasPlan, AtlasSummary};
use kirchhoff_sweep::spec::SpecFile;
use kirchhoff_sweep::table::{Column, Table as Data};

/// At most this many warnings are listed (the rest are counted).
const MAX_WARNINGS: usize = 200;

/// The report of an atlas run. `figures` are `(caption, svg)` in the order of the files.
pub fn atlas_report(
    plan: &AtlasPlan,
    summary: &AtlasSummary,
    spec: &SpecFile,
    meta: &[(String, String)],
    figures: Vec<(String, Svg)>,
    extra: Vec<(String, Data)>,
) -> Report {
    let name = meta
        .iter()
        .find(|(k, _)| k == "name")
        .map_or("atlas", |(_, v)| v.as_str());
    let mut report = Report::new(&format!("kirchhoff atlas: {name}"));
    let n = summary.bodies.len();
    let grid = summary.bodies.iter().filter(|b| b.set == "grid").count();
    let text = format!(
        "The zone diagram of the six planar modes for each of {n} bodies ({grid} on the grid, \
         {} on {} families), each computed as kirchhoff zones does on that body alone; {} failed, \
         {} partial (some mode's stability unknown: status = partial, no class; see the \
         warnings). {} structure classes (bodies with the same canonical zone sequence); {} \
         zone rows and \
         {} boundary rows in atlas-zones.parquet and atlas-boundaries.parquet. Base body: a, b, c \
         = {}, {}, {}; ρs = {}, ρf = {}.",
        n - grid,
        plan.families.len(),
        summary.failed,
        summary.partial,
        summary.classes.len(),
        summary.zone_rows,
        summary.boundary_rows,
        plan.base.a,
        plan.base.b,
        plan.base.c,
        plan.base.rho_s,
        plan.base.rho_f
    );
    let s = report.section("Atlas");
    s.paragraph(&text);
    if figures.is_empty() {
        s.paragraph("Figures skipped (--no-plot).");
    }
    for (caption, svg) in figures {
        s.figure(svg, &caption);
    }
    // the classes, most frequent first
    let mut counts: std::collections::BTreeMap<&str, usize> = Default::default();
    for b in &summary.bodies {
        if let Some(c) = &b.class {
            *counts.entry(c).or_default() += 1;
        }
    }
    let mut ranked: Vec<(&str, usize)> = counts.into_iter().collect();
    ranked.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(b.0)));
    let mut classes = Data::default();
    classes.push(
        "class",
        "hash of the canonical sequence",
        Column::Str(ranked.iter().map(|r| r.0.to_string()).collect()),
    );
    classes.push(
        "bodies",
        "",
        Column::I64(ranked.iter().map(|r| r.1 as i64).collect()),
    );
    classes.push(
        "canonical_sequence",
        "unstable modes per zone, axes renamed by increasing M",
        Column::Str(
            ranked
                .iter()
                .map(|r| summary.classes.get(r.0).cloned().unwrap_or_default())
                .collect(),
        ),
    );
    report.section("Structure classes").table(Table::from_table(
        "classes",
        "Structure classes: bodies whose zones have the same sequence of unstable-mode sets",
        &classes,
    ));
    let b = &summary.bodies;
    let mut bodies = Data::default();
    let opt = |f: &dyn Fn(&kirchhoff_sweep::atlas::BodySummary) -> Option<f64>| {
        Column::OptF64(b.iter().map(f).collect())
    };
    bodies.push(
        "body",
        "",
        Column::I64(b.iter().map(|x| x.index as i64).collect()),
    );
    bodies.push(
        "set",
        "",
        Column::Str(b.iter().map(|x| x.set.clone()).collect()),
    );
    bodies.push("p", "family parameter", opt(&|x| x.p));
    bodies.push("b_over_a", "", opt(&|x| x.b_over_a));
    bodies.push("c_over_b", "", opt(&|x| x.c_over_b));
    bodies.push("density_ratio", "", opt(&|x| x.density_ratio));
    bodies.push(
        "n_zones",
        "",
        Column::OptI64(b.iter().map(|x| x.n_zones.map(|n| n as i64)).collect()),
    );
    bodies.push(
        "n_windows",
        "",
        Column::OptI64(b.iter().map(|x| x.n_windows.map(|n| n as i64)).collect()),
    );
    bodies.push(
        "status",
        "ok | partial (stability unknown somewhere) | failed",
        Column::Str(
            b.iter()
                .map(|x| match (x.n_zones, x.partial) {
                    (None, _) => "failed",
                    (Some(_), true) => "partial",
                    (Some(_), false) => "ok",
                })
                .map(String::from)
                .collect(),
        ),
    );
    bodies.push(
        "class",
        "",
        Column::OptStr(b.iter().map(|x| x.class.clone()).collect()),
    );
    report.section("Bodies").table(Table::from_table(
        "bodies",
        "Every body (atlas-bodies.parquet has the tensors and sequences): click a header to sort",
        &bodies,
    ));
    for (caption, t) in extra {
        let id: String = caption
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
            .collect();
        report
            .section(&caption)
            .table(Table::from_table(&id, &caption, &t));
    }
    let mut warnings: Vec<String> = summary
        .warnings
        .iter()
        .take(MAX_WARNINGS)
        .cloned()
        .collect();
    if summary.warnings.len() > MAX_WARNINGS {
        warnings.push(format!(
            "… and {} more (every warning is printed on stderr)",
            summary.warnings.len() - MAX_WARNINGS
        ));
    }
    report.run_sections(
        &warnings,
        &spec.path.display().to_string(),
        &spec.text,
        meta,
    );
    report
}

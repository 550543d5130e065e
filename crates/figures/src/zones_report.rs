//! The `report.html` of `kirchhoff zones`: the zone diagram, the zones and boundaries
//! tables (the same data as `zones.parquet` and `zone-boundaries.parquet`), warnings, the
//! spec and the tables' provenance, built with [`crate::html`].

use crate::html::{Report, Svg, Table};
use kirchhoff_dynamics::Body;
use kirchhoff_sweep::schema::{boundaries_table, zones_table};
use kirchhoff_sweep::spec::SpecFile;
use kirchhoff_sweep::zones::ZoneMap;

/// Size of the zone diagram in the report (the `viewBox`; the page scales it).
pub const FIGURE_SIZE: (u32, u32) = (1400, 800);

/// The report of a zone map of `body`. `figure` is the rendered zone diagram, `None` with
/// `--no-plot` (the report then says the figure was skipped). `meta` is the tables'
/// provenance; its `spec` entry is shown as the spec text rather than among the keys.
/// `orbits_report`: the folder has the report of `kirchhoff orbits`, which is linked.
pub fn zones_report(
    map: &ZoneMap,
    body: &Body,
    spec: &SpecFile,
    meta: &[(String, String)],
    figure: Option<Svg>,
    orbits_report: bool,
) -> Report {
    let ms = body.solid_mass();
    let name = meta
        .iter()
        .find(|(k, _)| k == "name")
        .map_or("zones", |(_, v)| v.as_str());
    let mut report = Report::new(&format!("kirchhoff zones: {name}"));
    let n_zones = map.zones.iter().filter(|z| !z.window).count();
    let m = body.m_diag();
    let i = body.i_diag();
    let mut summary = format!(
        "{n_zones} zones and {} fine windows of the six planar modes, from {} boundaries \
         located by root finding on a sweep of {} points; r = P·P/E. Body: M = ({:.4}, {:.4}, \
         {:.4}), I = ({:.4}, {:.4}, {:.4})",
        map.zones.len() - n_zones,
        map.boundaries.len(),
        map.samples.len(),
        m[0],
        m[1],
        m[2],
        i[0],
        i[1],
        i[2],
    );
    if let Some(ms) = ms {
        summary.push_str(&format!(", M_s = {ms:.4}"));
    }
    if let Some(e) = body.ellipsoid_params() {
        summary.push_str(&format!(
            " (ellipsoid a, b, c = {}, {}, {}; ρs = {}, ρf = {})",
            e.a, e.b, e.c, e.rho_s, e.rho_f
        ));
    }
    summary.push('.');
    if map.is_partial() {
        let mut modes: Vec<&str> = map.zones.iter().flat_map(|z| z.unknown.clone()).collect();
        modes.sort();
        modes.dedup();
        summary.push_str(&format!(
            " Partial map: the stability of {} is unknown in places (points failed; the \
             zones list them in modes_unknown, and the warnings below say where).",
            modes.join(", ")
        ));
    }
    let s = report.section("Zone diagram");
    s.paragraph(&summary);
    if orbits_report {
        s.link(
            "The periodic orbits of this body (kirchhoff orbits, same folder):",
            crate::orbits_report::REPORT_FILE,
            crate::orbits_report::REPORT_FILE,
        );
    }
    match figure {
        Some(svg) => {
            s.figure(
                svg,
                "Largest Floquet exponent λ (E = 1) of the six planar modes against \
                 r = P·P/E (top axis r/M_s): tumbling modes in blues, flutter modes in reds; \
                 zone boundaries grey with the zone numbers, tumble/flutter transitions \
                 dashed red; hatched grey bands: a mode's stability unknown there (points \
                 failed, see the warnings). The same figure as zones.svg.",
            );
        }
        None => {
            s.paragraph("Figure skipped (--no-plot).");
        }
    }
    report.section("Zones").table(
        Table::from_table(
            "zones",
            "Zones and fine windows (zones.parquet): click a header to sort",
            &zones_table(map, ms),
        )
        .digits("r_lo", 10)
        .digits("r_hi", 10),
    );
    report.section("Boundaries").table(
        Table::from_table(
            "boundaries",
            "Existence limits, tumble/flutter transitions and stability boundaries \
             (zone-boundaries.parquet), with the root finder's final bracket and the \
             independent check of the sign of Tr C − level at r ± h",
            &boundaries_table(map, ms),
        )
        .digits("r", 12)
        .digits("level", 3)
        .digits("bracket", 3)
        .digits("check_offset", 3)
        .digits("check_below", 3)
        .digits("check_above", 3),
    );
    let warnings: Vec<String> = map.warnings.iter().map(|w| w.to_string()).collect();
    report.run_sections(
        &warnings,
        &spec.path.display().to_string(),
        &spec.text,
        meta,
    );
    report
}

//! The branch diagram of `kirchhoff orbits`: the period (at `E = 1`) of every family
//! against `r = P·P/E`, each point coloured by its stability (elliptic green, hyperbolic
//! red, flip-hyperbolic orange, parabolic black), the planar modes' branches as lines in
//! their mode colour, and their stability boundaries (the zone boundaries, where the
//! bridge families branch off) as vertical grey lines; with the body's zone map, its zone
//! boundaries as light vertical lines and the zone numbers along the top, as in the zone
//! diagram ([`crate::zones_plot`]).

use crate::plot::{FONT, Figure};
use crate::style::{DASH, LegendSample, Mark, Marker, mode_style, okabe_ito};
use crate::{FigureError, Result};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_floquet::orbit::{DiagramFamily, EventKind, OrbitStability};
use kirchhoff_sweep::zones::ZoneMap;
use plotters::coord::Shift;
use plotters::prelude::*;

/// The branch diagram of a set of families.
pub struct BranchFigure<'a> {
    families: &'a [DiagramFamily],
    body: &'a Body,
    zones: Option<&'a ZoneMap>,
}

impl<'a> BranchFigure<'a> {
    /// A figure of `families` of `body`.
    pub fn new(families: &'a [DiagramFamily], body: &'a Body) -> Self {
        Self {
            families,
            body,
            zones: None,
        }
    }

    /// With the zone boundaries and numbers of `map` (the zone map of the same body).
    pub fn with_zones(mut self, map: &'a ZoneMap) -> Self {
        self.zones = Some(map);
        self
    }
}

/// The mark of an orbit of stability `s` (shape and grey level, so that it reads over the
/// modes' colours and in greyscale) and its name in the key.
fn stability_mark(s: OrbitStability) -> (Marker, RGBColor, &'static str) {
    match s {
        OrbitStability::Elliptic => (Marker::Circle, BLACK, "elliptic orbit"),
        OrbitStability::Hyperbolic => (Marker::Diamond, BLACK, "hyperbolic orbit"),
        OrbitStability::FlipHyperbolic => {
            (Marker::TriangleUp, okabe_ito::GREY, "flip-hyperbolic orbit")
        }
        OrbitStability::Parabolic | OrbitStability::FlipParabolic => {
            (Marker::Cross, BLACK, "parabolic orbit")
        }
    }
}

/// Least distance in pixels between two stability marks of one family (closer orbits of
/// the same stability are drawn as the line alone).
const MARK_GAP: i32 = 12;

impl Figure for BranchFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| FigureError::Plot(x.to_string());
        root.fill(&WHITE).map_err(e)?;
        let ok: Vec<_> = self
            .families
            .iter()
            .filter_map(|f| f.result.as_ref().ok().map(|r| (f, r)))
            .collect();
        let (mut r_max, mut t_max) = (0.0f64, 0.0f64);
        for (_, fam) in &ok {
            for p in &fam.points {
                r_max = r_max.max(p.r);
                t_max = t_max.max(p.period);
            }
        }
        let (r_max, t_max) = (r_max.max(1.0) * 1.02, t_max.max(1.0) * 1.05);
        let mut chart = ChartBuilder::on(root)
            .caption(
                "Periodic orbits: planar modes and the families that branch off them",
                (FONT, 22),
            )
            .margin(20)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(0f64..r_max, 0f64..t_max)
            .map_err(e)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("r = P·P / E")
            .y_desc("period at E = 1")
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .draw()
            .map_err(e)?;
        if let Some(map) = self.zones {
            let light = RGBColor(215, 215, 230);
            for z in map.zones.iter().filter(|z| !z.window && z.r_lo < r_max) {
                if z.r_lo > 0.0 {
                    chart
                        .draw_series(LineSeries::new(
                            [(z.r_lo, 0.0), (z.r_lo, t_max)],
                            light.stroke_width(1),
                        ))
                        .map_err(e)?;
                }
                let x = 0.5 * (z.r_lo + z.r_hi.min(r_max));
                chart
                    .draw_series(std::iter::once(Text::new(
                        z.zone.clone(),
                        (x, t_max * 0.985),
                        (FONT, 15).into_font().color(&RGBColor(60, 60, 120)),
                    )))
                    .map_err(e)?;
            }
        }
        let grey = RGBColor(170, 170, 170);
        for (f, fam) in &ok {
            if f.parent.is_some() {
                continue;
            }
            for ev in fam.events.iter().filter(|e| e.kind != EventKind::Fold) {
                chart
                    .draw_series(LineSeries::new(
                        [(ev.point.r, 0.0), (ev.point.r, t_max)],
                        grey.stroke_width(1),
                    ))
                    .map_err(e)?;
            }
        }
        // every family as a line (planar modes in their styles, the switched families
        // dark grey), then its orbits' stabilities as marks, at least MARK_GAP pixels
        // apart along the line and wherever the stability changes, so the lines show
        let branch = RGBColor(80, 80, 80);
        let mut branch_labelled = false;
        for (f, fam) in &ok {
            let pts = fam.points.iter().map(|p| (p.r, p.period));
            match Mode::parse(&f.name, self.body) {
                Ok(mode) if f.parent.is_none() => {
                    let st = mode_style(mode.label(self.body));
                    let line = st.color.stroke_width(2);
                    if st.dashed {
                        chart.draw_series(DashedLineSeries::new(pts, DASH.0, DASH.1, line))
                    } else {
                        chart.draw_series(LineSeries::new(pts, line))
                    }
                    .map_err(e)?
                    .label(f.name.clone())
                    .legend(move |at| LegendSample::new(at, st, 2).without_marker());
                }
                _ => {
                    let s = chart
                        .draw_series(LineSeries::new(pts, branch.stroke_width(1)))
                        .map_err(e)?;
                    if !std::mem::replace(&mut branch_labelled, true) {
                        s.label("switched family").legend(move |(x, y)| {
                            PathElement::new([(x, y), (x + 24, y)], branch.stroke_width(1))
                        });
                    }
                }
            }
            let mut last: Option<((i32, i32), &'static str)> = None;
            let mut marks = Vec::new();
            for p in &fam.points {
                let (m, c, name) = stability_mark(p.multipliers.stability);
                let at = chart.backend_coord(&(p.r, p.period));
                let keep = match last {
                    None => true,
                    Some((q, n)) => {
                        n != name || (at.0 - q.0).pow(2) + (at.1 - q.1).pow(2) >= MARK_GAP.pow(2)
                    }
                };
                if keep {
                    last = Some((at, name));
                    marks.push(Mark::new((p.r, p.period), m, 3, c));
                }
            }
            chart.draw_series(marks).map_err(e)?;
        }
        // the key of the orbits' marks: the stabilities that occur, in a fixed order
        let mut seen: Vec<&'static str> = Vec::new();
        for s in [
            OrbitStability::Elliptic,
            OrbitStability::Hyperbolic,
            OrbitStability::FlipHyperbolic,
            OrbitStability::Parabolic,
            OrbitStability::FlipParabolic,
        ] {
            let (m, c, name) = stability_mark(s);
            let occurs = ok.iter().any(|(_, fam)| {
                fam.points
                    .iter()
                    .any(|p| stability_mark(p.multipliers.stability).2 == name)
            });
            if occurs && !seen.contains(&name) {
                seen.push(name);
                chart
                    .draw_series(std::iter::empty::<Mark<(f64, f64)>>())
                    .map_err(e)?
                    .label(name)
                    .legend(move |(x, y)| Mark::new((x + 12, y), m, 3, c));
            }
        }
        chart
            .configure_series_labels()
            // below the zone numbers (which run along the top)
            .position(SeriesLabelPosition::Coordinate(10, 30))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 16))
            .draw()
            .map_err(e)?;
        Ok(())
    }
}

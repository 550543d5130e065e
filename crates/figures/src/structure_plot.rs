//! The structure diagram's figure: the event curves of a plane of bodies
//! (`kirchhoff_sweep::structure`) over the plane, one colour per set of equations (the
//! modes and the limit involved), solid for mode crossings, dashed for limit crossings,
//! long dashes for a boundary leaving its range, dotted for folds; the base body marked;
//! a legend column of the curves' equations.

use crate::plot::{FONT, Figure};
use crate::style::{LegendSample, Marker, SeriesStyle, okabe_ito};
use crate::{FigureError, Result};
use kirchhoff_sweep::structure::{CurveKind, Plane, StructureCurve};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Width of the legend column, in pixels.
const LEGEND_WIDTH: u32 = 330;

/// The figure of a plane's event curves.
pub struct StructureFigure<'a> {
    /// The plane.
    pub plane: &'a Plane,
    /// The curves.
    pub curves: &'a [StructureCurve],
    /// A body to mark (the atlas's base body), in the plane's coordinates.
    pub mark: Option<[f64; 2]>,
}

/// The legend's text of a curve's equations, e.g. `crossing T_a × F_bc`, `T_a at 2M_a`.
pub fn equations(c: &StructureCurve) -> String {
    match c.spec.kind {
        CurveKind::Crossing => format!("crossing {}", c.modes.join(" × ")),
        CurveKind::Limit => format!(
            "{} at {}",
            c.modes.join(" × "),
            c.limit_name.unwrap_or("2M")
        ),
        CurveKind::Fold => format!("fold of {} (window)", c.modes.join(" × ")),
        CurveKind::End => format!(
            "{} leaves its range at {}",
            c.modes.join(" × "),
            c.limit_name.unwrap_or("its end")
        ),
    }
}

/// The axis label of `axis`.
fn label(name: &str) -> &'static str {
    match name {
        "b_over_a" => "b / a",
        "c_over_b" => "c / b",
        _ => "ρs / ρf",
    }
}

impl StructureFigure<'_> {
    /// The distinct equations in order of first appearance, each with its style and line
    /// width: the palette's seven colours in turn (black first), 2 px wide, then again 4
    /// px wide; dashed for limits, dotted for folds.
    pub fn groups(&self) -> Vec<(String, SeriesStyle, u32)> {
        let mut out: Vec<(String, SeriesStyle, u32)> = vec![];
        for c in self.curves {
            let name = equations(c);
            if out.iter().any(|g| g.0 == name) {
                continue;
            }
            let k = out.len();
            let n = okabe_ito::SERIES.len();
            out.push((
                name,
                SeriesStyle {
                    color: okabe_ito::SERIES[k % n],
                    dashed: c.spec.kind != CurveKind::Crossing,
                    marker: Marker::Circle,
                },
                2 + 2 * ((k / n) % 2) as u32,
            ));
        }
        out
    }
}

impl Figure for StructureFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| FigureError::Plot(x.to_string());
        root.fill(&WHITE).map_err(e)?;
        let (w, _) = root.dim_in_pixel();
        let (plot, legend) = root.split_horizontally(w.saturating_sub(LEGEND_WIDTH));
        let log: Vec<bool> = self
            .plane
            .axes
            .iter()
            .map(|a| a.as_str() == "density_ratio")
            .collect();
        let t = |k: usize, v: f64| if log[k] { v.log10() } else { v };
        let [(xl, xh), (yl, yh)] = self.plane.ranges;
        let mut chart = ChartBuilder::on(&plot)
            .caption("Where the zone structure changes: event curves", (FONT, 20))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(65)
            .build_cartesian_2d(t(0, xl)..t(0, xh), t(1, yl)..t(1, yh))
            .map_err(e)?;
        let names = [self.plane.axes[0].as_str(), self.plane.axes[1].as_str()];
        let x_desc = if log[0] {
            format!("log10 {}", label(names[0]))
        } else {
            label(names[0]).to_string()
        };
        let y_desc = if log[1] {
            format!("log10 {}", label(names[1]))
        } else {
            label(names[1]).to_string()
        };
        chart
            .configure_mesh()
            .light_line_style(RGBColor(235, 235, 235))
            .x_desc(x_desc)
            .y_desc(y_desc)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(e)?;
        let groups = self.groups();
        for c in self.curves {
            let name = equations(c);
            let Some((_, style, width)) = groups.iter().find(|g| g.0 == name) else {
                continue;
            };
            let pts: Vec<(f64, f64)> = c
                .points
                .iter()
                .map(|p| (t(0, p.q[0]), t(1, p.q[1])))
                .collect();
            let line = style.color.stroke_width(*width);
            if style.dashed {
                let (on, off) = match c.spec.kind {
                    CurveKind::Fold => (2, 4),
                    CurveKind::End => (14, 4),
                    _ => crate::style::DASH,
                };
                chart
                    .draw_series(DashedLineSeries::new(pts, on, off, line))
                    .map_err(e)?;
            } else {
                chart.draw_series(LineSeries::new(pts, line)).map_err(e)?;
            }
        }
        if let Some(m) = self.mark {
            let at = (t(0, m[0]), t(1, m[1]));
            chart
                .draw_series(std::iter::once(Cross::new(at, 7, BLACK.stroke_width(2))))
                .map_err(e)?;
            chart
                // the label 9 px right of and above the cross, clear of its arms
                .draw_series(std::iter::once(
                    EmptyElement::at(at)
                        + Text::new("base body", (9, -22), (FONT, 14).into_font().color(&BLACK)),
                ))
                .map_err(e)?;
        }
        // the legend column: one line per set of equations
        legend
            .draw(&Text::new(
                "Curves",
                (10, 40),
                (FONT, 16).into_font().color(&BLACK),
            ))
            .map_err(e)?;
        let (_, h) = legend.dim_in_pixel();
        let rows = ((h as i32 - 100) / 24).max(1) as usize;
        for (k, (name, style, width)) in groups.iter().enumerate() {
            let y = 70 + 24 * k as i32;
            if k + 1 == rows && groups.len() > rows {
                let more = format!("… {} more (atlas-structure.parquet)", groups.len() - k);
                legend
                    .draw(&Text::new(
                        more,
                        (10, y - 8),
                        (FONT, 14).into_font().color(&BLACK),
                    ))
                    .map_err(e)?;
                break;
            }
            legend
                .draw(&LegendSample::new((10, y), *style, *width).without_marker())
                .map_err(e)?;
            let text = crate::style::fit_text(&legend, name, LEGEND_WIDTH - 50, 14)?;
            legend
                .draw(&Text::new(
                    text.0,
                    (42, y - 8),
                    (FONT, text.1).into_font().color(&BLACK),
                ))
                .map_err(e)?;
        }
        Ok(())
    }
}

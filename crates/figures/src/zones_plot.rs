//! The zone diagram figure, drawn like the paper's Fig. "bifurcation": the largest
//! Floquet exponent `λ` against `r = P·P/E` for the six modes (tumbling in blues,
//! fluttering in reds), zone boundaries as vertical lines with the zone numbers,
//! tumble/flutter transitions dashed, and a second axis in `r/M_s`. Where a mode's
//! stability is unknown (points failed) the zone is a hatched grey band naming the modes
//! (`T_c?`), and the mode's curve is broken there.

use crate::plot::{FONT, Figure};
use crate::style::{DASH, LegendSample, Mark, mode_style, okabe_ito};
use crate::{FigureError, Result};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_sweep::zones::{BoundaryKind, ZoneMap};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The zone diagram.
pub struct ZoneFigure<'a> {
    map: &'a ZoneMap,
    body: &'a Body,
}

impl<'a> ZoneFigure<'a> {
    /// A figure of `map` for `body`.
    pub fn new(map: &'a ZoneMap, body: &'a Body) -> Self {
        Self { map, body }
    }
}

/// Height in pixels of one mode's row in the existence strip under the diagram.
const ROW: i32 = 14;

impl Figure for ZoneFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| FigureError::Plot(x.to_string());
        root.fill(&WHITE).map_err(e)?;
        let map = self.map;
        let r_max = map.zones.iter().map(|z| z.r_hi).fold(0.0f64, f64::max);
        let lam_max = map
            .samples
            .iter()
            .filter_map(|r| r.lambda)
            .filter(|l| l.is_finite())
            .fold(0.0f64, f64::max)
            .max(1e-3)
            * 1.08;
        let ms = self.body.solid_mass().unwrap_or(1.0);
        let mut modes: Vec<Mode> = map.samples.iter().map(|r| r.mode).collect();
        modes.sort();
        modes.dedup();
        // the diagram above, the existence strip (a row per mode: where it exists, thick
        // where it is unstable) below it, sharing the r axis
        let (_, h) = root.dim_in_pixel();
        let strip = ROW * modes.len() as i32 + 20 + 45;
        let (top, bottom) = root.split_vertically(h as i32 - strip);
        let mut chart = ChartBuilder::on(&top)
            .caption(
                "Largest Floquet exponent of the planar modes (E = 1)",
                (FONT, 24),
            )
            .margin_top(20)
            .margin_left(20)
            .margin_right(20)
            .y_label_area_size(70)
            .top_x_label_area_size(45)
            .build_cartesian_2d(0f64..r_max, 0f64..lam_max)
            .map_err(e)?
            .set_secondary_coord(0f64..r_max / ms, 0f64..lam_max);
        chart
            .configure_mesh()
            .disable_mesh()
            .y_desc("max Re λ")
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .draw()
            .map_err(e)?;
        chart
            .configure_secondary_axes()
            .x_desc("r / M_s")
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .draw()
            .map_err(e)?;
        // zone boundaries and numbers
        let guide = okabe_ito::GREY;
        let mut first = true;
        for z in map.zones.iter().filter(|z| !z.window) {
            if z.r_lo > 0.0 {
                let s = chart
                    .draw_series(LineSeries::new(
                        [(z.r_lo, 0.0), (z.r_lo, lam_max)],
                        guide.stroke_width(1),
                    ))
                    .map_err(e)?;
                if std::mem::take(&mut first) {
                    s.label("zone boundary").legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 24, y)], guide.stroke_width(1))
                    });
                }
            }
            let x = 0.5 * (z.r_lo + z.r_hi);
            chart
                .draw_series(std::iter::once(Text::new(
                    z.zone.clone(),
                    (x, lam_max * 0.96),
                    (FONT, 16).into_font().color(&BLACK),
                )))
                .map_err(e)?;
        }
        // tumble/flutter transitions, dashed black
        let mut first = true;
        for b in map
            .boundaries
            .iter()
            .filter(|b| b.kind == BoundaryKind::Transition)
        {
            let s = chart
                .draw_series(DashedLineSeries::new(
                    [(b.r, 0.0), (b.r, lam_max)],
                    4,
                    4,
                    BLACK.stroke_width(1),
                ))
                .map_err(e)?;
            if std::mem::take(&mut first) {
                s.label("tumble/flutter transition").legend(move |(x, y)| {
                    DashedPathElement::new([(x, y), (x + 24, y)], 4, 4, BLACK.stroke_width(1))
                });
            }
        }
        // stretches where a mode's stability is unknown (points failed): grey bands,
        // hatched, with the modes named at the foot
        let unknown: Vec<_> = map.zones.iter().filter(|z| !z.unknown.is_empty()).collect();
        let band = RGBColor(120, 120, 120);
        for (k, z) in unknown.iter().enumerate() {
            let series = chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(z.r_lo, 0.0), (z.r_hi, lam_max)],
                    band.mix(0.18).filled(),
                )))
                .map_err(e)?;
            if k == 0 {
                series
                    .label("stability unknown (points failed)")
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 6), (x + 20, y + 6)], band.mix(0.35).filled())
                    });
            }
            // hatching: parallel diagonals every r_max/100, clipped to the band
            let (run, step) = (r_max / 20.0, r_max / 100.0);
            let mut x0 = z.r_lo - run;
            while x0 < z.r_hi {
                let t0 = ((z.r_lo - x0) / run).max(0.0);
                let t1 = ((z.r_hi - x0) / run).min(1.0);
                if t1 > t0 {
                    chart
                        .draw_series(LineSeries::new(
                            [(x0 + run * t0, lam_max * t0), (x0 + run * t1, lam_max * t1)],
                            band.stroke_width(1),
                        ))
                        .map_err(e)?;
                }
                x0 += step;
            }
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("{}?", z.unknown.join("? ")),
                    (z.r_lo, lam_max * 0.03),
                    (FONT, 14).into_font().color(&BLACK),
                )))
                .map_err(e)?;
        }
        // λ of each mode in its style (colour, solid tumbling, dashed fluttering, a
        // marker every r_max/16, staggered by mode so that markers on λ = 0 do not
        // coincide), broken where points failed (no line across a failure)
        for (i, &m) in modes.iter().enumerate() {
            let mut rows: Vec<_> = map.samples.iter().filter(|r| r.mode == m).collect();
            rows.sort_by(|a, b| a.ratio.total_cmp(&b.ratio));
            let st = mode_style(m.label(self.body));
            let mut labelled = false;
            let every = r_max / 16.0;
            let offset = every * (i as f64 + 0.5) / modes.len() as f64;
            for run in rows.split(|r| !r.ok) {
                let pts: Vec<(f64, f64)> = run
                    .iter()
                    .filter_map(|r| {
                        r.lambda
                            .filter(|l| l.is_finite())
                            .map(|l| (r.ratio, l.min(lam_max)))
                    })
                    .collect();
                if pts.is_empty() {
                    continue;
                }
                let series = if st.dashed {
                    chart.draw_series(DashedLineSeries::new(
                        pts.iter().copied(),
                        DASH.0,
                        DASH.1,
                        st.color.stroke_width(2),
                    ))
                } else {
                    chart.draw_series(LineSeries::new(
                        pts.iter().copied(),
                        st.color.stroke_width(2),
                    ))
                }
                .map_err(e)?;
                if !labelled {
                    labelled = true;
                    series
                        .label(m.name(self.body))
                        .legend(move |at| LegendSample::new(at, st, 2));
                }
                chart
                    .draw_series(
                        markers_along(&pts, offset, every)
                            .map(|p| Mark::new(p, st.marker, 4, st.color)),
                    )
                    .map_err(e)?;
            }
            if !labelled {
                // (every point failed: the mode is still in the legend)
                chart
                    .draw_series(LineSeries::new(
                        Vec::<(f64, f64)>::new(),
                        st.color.stroke_width(2),
                    ))
                    .map_err(e)?
                    .label(m.name(self.body))
                    .legend(move |at| LegendSample::new(at, st, 2));
            }
        }
        chart
            .configure_series_labels()
            // below the zone numbers (which run along the top)
            .position(SeriesLabelPosition::Coordinate(10, 34))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font((FONT, 16))
            .draw()
            .map_err(e)?;
        // the existence strip
        let n = modes.len() as f64;
        let mut strip = ChartBuilder::on(&bottom)
            .margin_left(20)
            .margin_right(20)
            .margin_top(4)
            .margin_bottom(16)
            .y_label_area_size(70)
            .x_label_area_size(45)
            .build_cartesian_2d(0f64..r_max, 0f64..n)
            .map_err(e)?;
        strip
            .configure_mesh()
            .disable_mesh()
            .y_labels(0)
            .x_desc("r = P·P / E")
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .draw()
            .map_err(e)?;
        let font = (FONT, 12).into_font();
        for (i, &m) in modes.iter().enumerate() {
            let name = m.label(self.body);
            let st = mode_style(name);
            let y = n - i as f64 - 0.5;
            for z in map
                .zones
                .iter()
                .filter(|z| !z.window)
                .chain(map.zones.iter().filter(|z| z.window))
            {
                if !z.present.contains(&name) {
                    continue;
                }
                // a window drawn over its zone: clear the row first
                if z.window {
                    strip
                        .draw_series(std::iter::once(Rectangle::new(
                            [(z.r_lo, y - 0.45), (z.r_hi, y + 0.45)],
                            WHITE.filled(),
                        )))
                        .map_err(e)?;
                }
                let unstable = z.unstable.contains(&name);
                let h = if unstable { 0.32 } else { 0.06 };
                strip
                    .draw_series(std::iter::once(Rectangle::new(
                        [(z.r_lo, y - h), (z.r_hi, y + h)],
                        st.color.filled(),
                    )))
                    .map_err(e)?;
            }
            // the mode's name right-aligned in the label area, left of the row
            let (px, py) = strip.backend_coord(&(0.0, y));
            let label = Text::new(
                name.to_string(),
                (px - 8, py),
                font.clone()
                    .color(&BLACK)
                    .pos(Pos::new(HPos::Right, VPos::Center)),
            );
            root.draw(&label).map_err(e)?;
        }
        Ok(())
    }
}

/// The points of `pts` (sorted by `x`) nearest to `x = offset + k·every`, `k = 0, 1, …`,
/// within the run's `x` range: where the markers of a curve go.
fn markers_along(
    pts: &[(f64, f64)],
    offset: f64,
    every: f64,
) -> impl Iterator<Item = (f64, f64)> + '_ {
    let (lo, hi) = match (pts.first(), pts.last()) {
        (Some(a), Some(b)) => (a.0, b.0),
        _ => (0.0, -1.0),
    };
    let first = ((lo - offset) / every).ceil().max(0.0) as u64;
    (first..)
        .map(move |k| offset + k as f64 * every)
        .take_while(move |&x| x <= hi)
        .filter_map(move |x| {
            let i = pts.partition_point(|p| p.0 < x);
            let near = match (i.checked_sub(1).map(|j| pts[j]), pts.get(i)) {
                (Some(a), Some(b)) => {
                    if x - a.0 <= b.0 - x {
                        a
                    } else {
                        *b
                    }
                }
                (Some(a), None) => a,
                (None, Some(b)) => *b,
                (None, None) => return None,
            };
            Some(near)
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invariant_markers_along_a_run_are_its_points_nearest_the_marks() {
        let pts: Vec<(f64, f64)> = (0..=100).map(|i| (i as f64 * 0.1, i as f64)).collect();
        let m: Vec<(f64, f64)> = markers_along(&pts, 0.25, 2.0).collect();
        // x = 0.25, 2.25, 4.25, 6.25, 8.25: nearest grid points 0.2 (tie → lower), 2.2 …
        let xs: Vec<f64> = m.iter().map(|p| (p.0 * 10.0).round() / 10.0).collect();
        assert_eq!(xs, [0.2, 2.2, 4.2, 6.2, 8.2]);
        // a run starting after the first marks: only marks inside it
        // (x from 5 to 10: the marks at 6.25 and 8.25)
        let m: Vec<_> = markers_along(&pts[50..], 0.25, 2.0).collect();
        assert_eq!(m.len(), 2);
        assert!(markers_along(&[], 0.0, 1.0).next().is_none());
    }
}

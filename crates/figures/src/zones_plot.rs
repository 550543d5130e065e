//! The zone diagram figure, drawn like the paper's Fig. "bifurcation": the largest
//! Floquet exponent `λ` against `r = P·P/E` for the six modes (tumbling in blues,
//! fluttering in reds), zone boundaries as vertical lines with the zone numbers,
//! tumble/flutter transitions dashed, and a second axis in `r/M_s`. Where a mode's
//! stability is unknown (points failed) the zone is a hatched grey band naming the modes
//! (`T_c?`), and the mode's curve is broken there.

use crate::plot::{FONT, Figure};
use crate::{FigureError, Result};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_sweep::zones::{BoundaryKind, ZoneMap};
use plotters::coord::Shift;
use plotters::prelude::*;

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
        let mut chart = ChartBuilder::on(root)
            .caption(
                "Largest Floquet exponent of the planar modes (E = 1)",
                (FONT, 24),
            )
            .margin(20)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .top_x_label_area_size(45)
            .build_cartesian_2d(0f64..r_max, 0f64..lam_max)
            .map_err(e)?
            .set_secondary_coord(0f64..r_max / ms, 0f64..lam_max);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("r = P·P / E")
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
        let grey = RGBColor(150, 150, 150);
        for z in map.zones.iter().filter(|z| !z.window) {
            if z.r_lo > 0.0 {
                chart
                    .draw_series(LineSeries::new(
                        [(z.r_lo, 0.0), (z.r_lo, lam_max)],
                        grey.stroke_width(1),
                    ))
                    .map_err(e)?;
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
        // tumble/flutter transitions, dashed red
        for b in map
            .boundaries
            .iter()
            .filter(|b| b.kind == BoundaryKind::Transition)
        {
            chart
                .draw_series(DashedLineSeries::new(
                    [(b.r, 0.0), (b.r, lam_max)],
                    6,
                    4,
                    RED.stroke_width(1),
                ))
                .map_err(e)?;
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
        // λ of each mode, broken where points failed (no line across a failure)
        let mut modes: Vec<Mode> = map.samples.iter().map(|r| r.mode).collect();
        modes.sort();
        modes.dedup();
        for m in modes {
            let mut rows: Vec<_> = map.samples.iter().filter(|r| r.mode == m).collect();
            rows.sort_by(|a, b| a.ratio.total_cmp(&b.ratio));
            let c = crate::atlas_plot::mode_color(m.label(self.body));
            let mut labelled = false;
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
                let series = chart
                    .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                    .map_err(e)?;
                if !labelled {
                    labelled = true;
                    series.label(m.name(self.body)).legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2))
                    });
                }
            }
            if !labelled {
                // (every point failed: the mode is still in the legend)
                chart
                    .draw_series(LineSeries::new(Vec::<(f64, f64)>::new(), c.stroke_width(2)))
                    .map_err(e)?
                    .label(m.name(self.body))
                    .legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2))
                    });
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 16))
            .draw()
            .map_err(e)?;
        Ok(())
    }
}

//! The atlas's figures: for each 1-parameter family, `r` against the parameter with the
//! stability boundaries by mode, the existence limits and transitions `2M_i(p)` dashed,
//! regions shaded by the number of unstable modes, the zone numbers at the paper's body;
//! for the shape grid, maps over `(b/a, c/b)` of the number of zones and of the
//! structure class, the paper's body marked.

use crate::plot::{FONT, Figure};
use crate::{FigureError, Result};
use kirchhoff_sweep::atlas::{AtlasSummary, BodySummary, FamilyDef};
use kirchhoff_sweep::zones::BoundaryKind;
use plotters::coord::Shift;
use plotters::prelude::*;

/// A boundary curve for the family figure: mode name, level, points `(p, r)`.
pub type CurvePoints = (String, f64, Vec<(f64, f64)>);

/// A marked point: `(p, r, label)`.
pub type Mark = (f64, f64, String);

/// The figure of one family.
pub struct FamilyFigure<'a> {
    /// The family.
    pub family: &'a FamilyDef,
    /// Its stations' summaries, in order of `p`.
    pub stations: Vec<&'a BodySummary>,
    /// `(p, [2M_a, 2M_b, 2M_c])` sampled finely over the family's range.
    pub limits: Vec<(f64, [f64; 3])>,
    /// Continued boundary curves (drawn as lines; the stations' boundaries as dots).
    pub curves: Vec<CurvePoints>,
    /// Codimension-2 points.
    pub events: Vec<Mark>,
    /// The base (paper's) body's parameter value.
    pub p0: f64,
}

/// Shades of grey-green by the number of unstable modes (0 = white).
fn shade(n: usize) -> RGBColor {
    match n {
        0 => RGBColor(255, 255, 255),
        1 => RGBColor(229, 245, 224),
        2 => RGBColor(161, 217, 155),
        3 => RGBColor(65, 171, 93),
        _ => RGBColor(0, 109, 44),
    }
}

impl Figure for FamilyFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| FigureError::Plot(x.to_string());
        root.fill(&WHITE).map_err(e)?;
        let log = self.family.log;
        // log axes are drawn as log10 of the values on linear axes
        let tx = |p: f64| if log { p.log10() } else { p };
        let ty = |r: f64| if log { r.max(1e-300).log10() } else { r };
        let (p_lo, p_hi) = (
            self.family.stations.first().copied().unwrap_or(0.0),
            self.family.stations.last().copied().unwrap_or(1.0),
        );
        let r_max = self
            .limits
            .iter()
            .map(|l| l.1[0].max(l.1[1]).max(l.1[2]))
            .fold(0.0f64, f64::max)
            * 1.02;
        let r_min = if log {
            self.limits
                .iter()
                .map(|l| l.1[0].min(l.1[1]).min(l.1[2]))
                .fold(f64::INFINITY, f64::min)
                * 0.02
        } else {
            0.0
        };
        let (x0, x1) = (tx(p_lo), tx(p_hi));
        let pad = 0.01 * (x1 - x0).max(1e-9);
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!(
                    "Stability boundaries along the family '{}' ({} varies)",
                    self.family.name,
                    self.family.param.as_str()
                ),
                (FONT, 24),
            )
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d((x0 - pad)..(x1 + pad), ty(r_min.max(1e-300))..ty(r_max))
            .map_err(e)?;
        let fmt = move |v: &f64| {
            if log {
                format!("{:.3}", 10f64.powf(*v))
            } else {
                format!("{v:.3}")
            }
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(self.family.param.as_str())
            .y_desc("r = P·P / E")
            .x_label_formatter(&fmt)
            .y_label_formatter(&fmt)
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .draw()
            .map_err(e)?;
        // regions shaded by the number of unstable modes, a strip around each station
        let xs: Vec<f64> = self.stations.iter().filter_map(|s| s.p).map(tx).collect();
        for (k, s) in self.stations.iter().enumerate() {
            let lo = if k == 0 {
                xs[0] - pad
            } else {
                0.5 * (xs[k - 1] + xs[k])
            };
            let hi = if k + 1 == xs.len() {
                xs[k] + pad
            } else {
                0.5 * (xs[k] + xs[k + 1])
            };
            for z in s.zones.iter().filter(|z| !z.1) {
                let (a, b) = (ty(z.2.max(r_min)), ty(z.3));
                if b > a {
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(lo, a), (hi, b)],
                            shade(z.4.len()).filled(),
                        )))
                        .map_err(e)?;
                }
            }
        }
        // existence limits and transitions 2M_a, 2M_b, 2M_c, dashed; the labels at the
        // right end, spread apart where the limits run close
        let mut ends: Vec<(String, (i32, i32))> = Vec::new();
        for (k, axis) in ['a', 'b', 'c'].iter().enumerate() {
            let pts: Vec<(f64, f64)> = self.limits.iter().map(|l| (tx(l.0), ty(l.1[k]))).collect();
            chart
                .draw_series(DashedLineSeries::new(pts, 6, 4, BLACK.stroke_width(1)))
                .map_err(e)?;
            if let Some(l) = self.limits.last() {
                let at = chart.backend_coord(&(tx(l.0) - 6.0 * pad, ty(l.1[k])));
                ends.push((format!("2M_{axis}"), at));
            }
        }
        let (top, bottom) = {
            let (_, ys) = chart.plotting_area().get_pixel_range();
            (ys.start as f64, ys.end as f64)
        };
        let font = (FONT, 14).into_font();
        // a label's box is its text height below the anchor (the text's top left)
        let wanted: Vec<f64> = ends.iter().map(|(_, at)| at.1 as f64 - 7.0).collect();
        let placed = crate::style::spread(&wanted, 16.0, top, bottom - 16.0);
        for ((label, at), y) in ends.iter().zip(placed) {
            // on a white ground, so that the dashed limits do not strike through it
            let at = (at.0, y.round() as i32);
            let style = font.clone().color(&BLACK);
            let (w, h) = root.estimate_text_size(label, &style).map_err(e)?;
            root.draw(&Rectangle::new(
                [
                    (at.0 - 2, at.1 - 1),
                    (at.0 + w as i32 + 2, at.1 + h as i32 + 1),
                ],
                WHITE.mix(0.85).filled(),
            ))
            .map_err(e)?;
            root.draw(&Text::new(label.clone(), at, style)).map_err(e)?;
        }
        // continued curves by mode, solid
        let mut labelled: Vec<String> = vec![];
        for (mode, level, pts) in &self.curves {
            let c = crate::style::mode_color(mode);
            let style = if *level < 0.0 {
                c.stroke_width(1)
            } else {
                c.stroke_width(2)
            };
            let s = chart
                .draw_series(LineSeries::new(
                    pts.iter().map(|&(p, r)| (tx(p), ty(r))),
                    style,
                ))
                .map_err(e)?;
            if !labelled.contains(mode) {
                labelled.push(mode.clone());
                s.label(mode.clone()).legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], c.stroke_width(2))
                });
            }
        }
        // the stations' root-found boundaries, dots by mode
        for s in &self.stations {
            let Some(p) = s.p else { continue };
            for b in s
                .boundaries
                .iter()
                .filter(|b| b.1 == BoundaryKind::Stability)
            {
                let c = crate::style::mode_color(&b.0);
                chart
                    .draw_series(std::iter::once(Circle::new(
                        (tx(p), ty(b.3)),
                        2,
                        c.filled(),
                    )))
                    .map_err(e)?;
            }
        }
        for (p, r, label) in &self.events {
            chart
                .draw_series(std::iter::once(Cross::new(
                    (tx(*p), ty(*r)),
                    5,
                    BLACK.stroke_width(2),
                )))
                .map_err(e)?;
            let _ = label;
        }
        // the paper's body and its zone numbers
        let x = tx(self.p0);
        chart
            .draw_series(DashedLineSeries::new(
                [(x, ty(r_min.max(1e-300))), (x, ty(r_max))],
                2,
                3,
                RGBColor(120, 120, 120).stroke_width(1),
            ))
            .map_err(e)?;
        if let Some(s) = self.stations.iter().min_by(|a, b| {
            (tx(a.p.unwrap_or(0.0)) - x)
                .abs()
                .total_cmp(&(tx(b.p.unwrap_or(0.0)) - x).abs())
        }) {
            for z in s.zones.iter().filter(|z| !z.1 && z.3 - z.2 > 0.03 * r_max) {
                chart
                    .draw_series(std::iter::once(Text::new(
                        z.0.clone(),
                        (x + pad, ty(0.5 * (z.2 + z.3))),
                        (FONT, 14).into_font().color(&BLACK),
                    )))
                    .map_err(e)?;
            }
        }
        if !labelled.is_empty() {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font((FONT, 16))
                .draw()
                .map_err(e)?;
        }
        Ok(())
    }
}

/// The maps over `(b/a, c/b)` at one density ratio.
pub struct GridMaps<'a> {
    /// The grid's bodies at that density ratio.
    pub bodies: Vec<&'a BodySummary>,
    /// The summary (class texts).
    pub summary: &'a AtlasSummary,
    /// The grid values.
    pub b_over_a: &'a [f64],
    /// The grid values.
    pub c_over_b: &'a [f64],
    /// The density ratio shown.
    pub density_ratio: f64,
    /// The paper's body `(b/a, c/b)`.
    pub paper: (f64, f64),
}

/// The viridis colour map at `t` in [0, 1] (linear between five of its anchors).
pub fn viridis(t: f64) -> RGBColor {
    const A: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let x = t.clamp(0.0, 1.0) * 4.0;
    let k = (x.floor() as usize).min(3);
    let f = x - k as f64;
    let mix = |a: f64, b: f64| (a + f * (b - a)).round() as u8;
    let (p, q) = (A[k], A[k + 1]);
    RGBColor(mix(p.0, q.0), mix(p.1, q.1), mix(p.2, q.2))
}

/// Categorical colours for the most frequent classes.
const PALETTE: [RGBColor; 12] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(174, 199, 232),
    RGBColor(255, 187, 120),
    RGBColor(152, 223, 138),
];

impl GridMaps<'_> {
    /// The classes shown in the legend, most frequent first, with their counts.
    pub fn ranked_classes(&self) -> Vec<(String, usize)> {
        let mut counts: std::collections::BTreeMap<&str, usize> = Default::default();
        for b in &self.bodies {
            if let Some(c) = &b.class {
                *counts.entry(c).or_default() += 1;
            }
        }
        let mut v: Vec<(String, usize)> = counts
            .into_iter()
            .map(|(k, n)| (k.to_string(), n))
            .collect();
        v.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        v
    }

    fn cell(&self, values: &[f64], v: f64) -> (f64, f64) {
        let k = values.iter().position(|x| *x == v).unwrap_or(0);
        let lo = if k == 0 {
            v - 0.5 * (values.get(1).map_or(0.02, |x| x - v))
        } else {
            0.5 * (values[k - 1] + v)
        };
        let hi = if k + 1 == values.len() {
            v + 0.5 * (if k > 0 { v - values[k - 1] } else { 0.02 })
        } else {
            0.5 * (v + values[k + 1])
        };
        (lo, hi)
    }
}

impl Figure for GridMaps<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| FigureError::Plot(x.to_string());
        root.fill(&WHITE).map_err(e)?;
        let (top, legend) = root.split_vertically(root.dim_in_pixel().1 * 62 / 100);
        let panels = top.split_evenly((1, 2));
        let ranked = self.ranked_classes();
        let color_of = |class: &Option<String>| -> RGBColor {
            match class {
                None => RGBColor(0, 0, 0),
                Some(c) => ranked
                    .iter()
                    .position(|r| &r.0 == c)
                    .and_then(|k| PALETTE.get(k).copied())
                    .unwrap_or(RGBColor(200, 200, 200)),
            }
        };
        let max_zones = self
            .bodies
            .iter()
            .filter_map(|b| b.n_zones)
            .max()
            .unwrap_or(1)
            .max(1);
        let (xl, xh) = (
            self.cell(self.b_over_a, self.b_over_a[0]).0,
            self.cell(self.b_over_a, *self.b_over_a.last().unwrap_or(&1.0))
                .1,
        );
        let (yl, yh) = (
            self.cell(self.c_over_b, self.c_over_b[0]).0,
            self.cell(self.c_over_b, *self.c_over_b.last().unwrap_or(&1.0))
                .1,
        );
        for (k, panel) in panels.iter().enumerate() {
            let title = if k == 0 {
                format!("Number of zones (ρs/ρf = {})", self.density_ratio)
            } else {
                "Structure class (zone sequence)".to_string()
            };
            let mut chart = ChartBuilder::on(panel)
                .caption(title, (FONT, 20))
                .margin(15)
                .x_label_area_size(45)
                .y_label_area_size(55)
                .build_cartesian_2d(xl..xh, yl..yh)
                .map_err(e)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("b / a")
                .y_desc("c / b")
                .label_style((FONT, 14))
                .axis_desc_style((FONT, 16))
                .draw()
                .map_err(e)?;
            for b in &self.bodies {
                let (Some(x), Some(y)) = (b.b_over_a, b.c_over_b) else {
                    continue;
                };
                let (x0, x1) = self.cell(self.b_over_a, x);
                let (y0, y1) = self.cell(self.c_over_b, y);
                let c = if k == 0 {
                    match b.n_zones {
                        None => RGBColor(0, 0, 0),
                        Some(n) => {
                            let t = n as f64 / max_zones as f64;
                            viridis(t)
                        }
                    }
                } else {
                    color_of(&b.class)
                };
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x0, y0), (x1, y1)],
                        c.filled(),
                    )))
                    .map_err(e)?;
                if k == 0
                    && self.b_over_a.len() <= 24
                    && let Some(n) = b.n_zones
                {
                    chart
                        .draw_series(std::iter::once(Text::new(
                            n.to_string(),
                            (0.5 * (x0 + x1), 0.5 * (y0 + y1)),
                            (FONT, 11).into_font().color(&WHITE),
                        )))
                        .map_err(e)?;
                }
            }
            chart
                .draw_series(std::iter::once(TriangleMarker::new(
                    self.paper,
                    9,
                    RED.filled(),
                )))
                .map_err(e)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    "paper's body",
                    (self.paper.0 + 0.01, self.paper.1 + 0.02),
                    (FONT, 14).into_font().color(&RED),
                )))
                .map_err(e)?;
        }
        // legend: zone counts and the classes' sequences
        let lines: Vec<String> = std::iter::once(format!(
            "Left: number of zones, from dark (1) to yellow ({max_zones}); black: failed. Right: the {} most frequent of {} classes (grey: others). ▲ the paper's body.",
            ranked.len().min(PALETTE.len()),
            ranked.len()
        ))
        .chain(ranked.iter().take(PALETTE.len()).map(|(c, n)| {
            let text = self.summary.classes.get(c).cloned().unwrap_or_default();
            let short: String = if text.chars().count() > 150 {
                text.chars().take(147).collect::<String>() + "…"
            } else {
                text
            };
            format!("{n:>5} bodies  {short}")
        }))
        .collect();
        for (k, line) in lines.iter().enumerate() {
            let y = 10 + 24 * k as i32;
            if k > 0 {
                legend
                    .draw(&Rectangle::new(
                        [(20, y + 2), (36, y + 16)],
                        PALETTE[k - 1].filled(),
                    ))
                    .map_err(e)?;
            }
            legend
                .draw(&Text::new(
                    line.clone(),
                    (44, y),
                    (FONT, 15).into_font().color(&BLACK),
                ))
                .map_err(e)?;
        }
        Ok(())
    }
}

//! One visual language for every figure: the Okabe–Ito colour-blind-safe qualitative
//! palette (Okabe & Ito, "Color Universal Design", 2008; the eight colours as in Wong,
//! Nature Methods 8, 441, 2011), and for each planar mode a colour, a line style and a
//! marker, so that a figure also reads in greyscale: tumbling modes are solid lines,
//! fluttering modes dashed, and each of the six has a marker of its own.
//!
//! Also the pieces of layout the figures share: [`spread`] places labels along one axis
//! without collisions.

use plotters::element::{Drawable, PointCollection};
use plotters::prelude::*;
use plotters_backend::{BackendCoord, DrawingErrorKind};

/// The Okabe–Ito palette (sRGB).
pub mod okabe_ito {
    use plotters::style::RGBColor;
    /// Black `#000000`.
    pub const BLACK: RGBColor = RGBColor(0, 0, 0);
    /// Orange `#E69F00`.
    pub const ORANGE: RGBColor = RGBColor(230, 159, 0);
    /// Sky blue `#56B4E9`.
    pub const SKY_BLUE: RGBColor = RGBColor(86, 180, 233);
    /// Bluish green `#009E73`.
    pub const BLUISH_GREEN: RGBColor = RGBColor(0, 158, 115);
    /// Yellow `#F0E442` (too light for lines on white: used for fills only).
    pub const YELLOW: RGBColor = RGBColor(240, 228, 66);
    /// Blue `#0072B2`.
    pub const BLUE: RGBColor = RGBColor(0, 114, 178);
    /// Vermillion `#D55E00`.
    pub const VERMILLION: RGBColor = RGBColor(213, 94, 0);
    /// Reddish purple `#CC79A7`.
    pub const REDDISH_PURPLE: RGBColor = RGBColor(204, 121, 167);
    /// Grey `#999999` (the palette's neutral, for guides: zone boundaries, grids).
    pub const GREY: RGBColor = RGBColor(153, 153, 153);
    /// The seven colours for lines and marks on white, in the order series use them.
    pub const SERIES: [RGBColor; 7] = [
        BLUE,
        ORANGE,
        BLUISH_GREEN,
        VERMILLION,
        REDDISH_PURPLE,
        SKY_BLUE,
        BLACK,
    ];
}

/// A marker shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Marker {
    /// A filled circle.
    Circle,
    /// A filled square.
    Square,
    /// A filled triangle, apex up.
    TriangleUp,
    /// An open diamond.
    Diamond,
    /// A diagonal cross.
    Cross,
    /// A filled triangle, apex down.
    TriangleDown,
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeriesStyle {
    /// The line and marker colour.
    pub color: RGBColor,
    /// Dashed (fluttering modes) or solid (tumbling modes).
    pub dashed: bool,
    /// The marker drawn along the line and in the legend.
    pub marker: Marker,
}

/// Dash length and gap of dashed series, in pixels.
pub const DASH: (u32, u32) = (9, 5);

/// The style of the planar mode labelled `label` (`T_a`, `T_b`, `T_c`, `F_jk`): tumbling
/// about `a`, `b`, `c` blue, orange, bluish green, solid; fluttering about `a`, `b`, `c`
/// (the rotation axis `j`) vermillion, reddish purple, sky blue, dashed; six markers.
/// Anything else is black, solid, circles.
pub fn mode_style(label: &str) -> SeriesStyle {
    use okabe_ito::*;
    let (color, dashed, marker) = match label.as_bytes() {
        [b'T', b'_', b'a'] => (BLUE, false, Marker::Circle),
        [b'T', b'_', b'b'] => (ORANGE, false, Marker::Square),
        [b'T', b'_', b'c'] => (BLUISH_GREEN, false, Marker::TriangleUp),
        [b'F', b'_', b'a', _] => (VERMILLION, true, Marker::Diamond),
        [b'F', b'_', b'b', _] => (REDDISH_PURPLE, true, Marker::Cross),
        [b'F', b'_', b'c', _] => (SKY_BLUE, true, Marker::TriangleDown),
        _ => (BLACK, false, Marker::Circle),
    };
    SeriesStyle {
        color,
        dashed,
        marker,
    }
}

/// The colour of the mode labelled `label` ([`mode_style`]).
pub fn mode_color(label: &str) -> RGBColor {
    mode_style(label).color
}

/// A marker of `size` pixels (half-width) centred on a point `at` of the chart's
/// coordinates (a plotters element: `chart.draw_series(points.map(|p| Mark::new(..)))`).
pub struct Mark<C> {
    at: C,
    marker: Marker,
    size: i32,
    color: RGBColor,
}

impl<C> Mark<C> {
    /// `marker` in `color` at `at`, `size` pixels from its centre to its edge.
    pub fn new(at: C, marker: Marker, size: i32, color: RGBColor) -> Self {
        Self {
            at,
            marker,
            size,
            color,
        }
    }
}

impl<'b, C: 'b> PointCollection<'b, C> for &'b Mark<C> {
    type Point = &'b C;
    type IntoIter = std::iter::Once<&'b C>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.at)
    }
}

impl<C, DB: DrawingBackend> Drawable<DB> for Mark<C> {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut pos: I,
        backend: &mut DB,
        _: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        match pos.next() {
            Some(c) => draw_marker(backend, c, self.marker, self.size, self.color),
            None => Ok(()),
        }
    }
}

/// Draws `marker` centred on the pixel `(x, y)`.
fn draw_marker<DB: DrawingBackend>(
    backend: &mut DB,
    (x, y): BackendCoord,
    marker: Marker,
    s: i32,
    color: RGBColor,
) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
    let fill = color.filled();
    let line = color.stroke_width(2);
    match marker {
        Marker::Circle => backend.draw_circle((x, y), s as u32, &fill, true),
        Marker::Square => backend.draw_rect((x - s, y - s), (x + s, y + s), &fill, true),
        Marker::TriangleUp => backend.fill_polygon(
            vec![(x, y - s - 1), (x - s - 1, y + s), (x + s + 1, y + s)],
            &fill,
        ),
        Marker::TriangleDown => backend.fill_polygon(
            vec![(x, y + s + 1), (x - s - 1, y - s), (x + s + 1, y - s)],
            &fill,
        ),
        Marker::Diamond => {
            let d = s + 1;
            backend.draw_path(
                vec![(x, y - d), (x + d, y), (x, y + d), (x - d, y), (x, y - d)],
                &line,
            )
        }
        Marker::Cross => {
            backend.draw_line((x - s, y - s), (x + s, y + s), &line)?;
            backend.draw_line((x - s, y + s), (x + s, y - s), &line)
        }
    }
}

/// The legend sample of a series: a 24-pixel line, dashed or solid, with the marker on it
/// (a plotters element at the legend's anchor: `.legend(move |at| LegendSample::new(at, s, 2))`).
pub struct LegendSample {
    at: BackendCoord,
    style: SeriesStyle,
    width: u32,
    marker: bool,
}

impl LegendSample {
    /// The sample of `style`, its line `width` pixels wide, at `at`.
    pub fn new(at: BackendCoord, style: SeriesStyle, width: u32) -> Self {
        Self {
            at,
            style,
            width,
            marker: true,
        }
    }

    /// The line alone (for a figure that draws the series without markers).
    pub fn without_marker(mut self) -> Self {
        self.marker = false;
        self
    }
}

impl<'b> PointCollection<'b, BackendCoord> for &'b LegendSample {
    type Point = &'b BackendCoord;
    type IntoIter = std::iter::Once<&'b BackendCoord>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.at)
    }
}

impl<DB: DrawingBackend> Drawable<DB> for LegendSample {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut pos: I,
        backend: &mut DB,
        _: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        let Some((x, y)) = pos.next() else {
            return Ok(());
        };
        let line = self.style.color.stroke_width(self.width);
        if self.style.dashed {
            // 7 on, 4 off: three dashes over the 24 pixels
            for x0 in [0, 11, 22] {
                backend.draw_line((x + x0, y), (x + (x0 + 7).min(24), y), &line)?;
            }
        } else {
            backend.draw_line((x, y), (x + 24, y), &line)?;
        }
        if self.marker {
            draw_marker(backend, (x + 12, y), self.style.marker, 4, self.style.color)?;
        }
        Ok(())
    }
}

/// `text` in a font of `size` pixels, or the largest size down to 10 pixels at which it
/// fits in `width` pixels, or at 10 pixels shortened in the middle with "…" until it fits.
pub fn fit_text<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    text: &str,
    width: u32,
    size: u32,
) -> crate::Result<(String, u32)> {
    let wide = |t: &str, px: u32| -> crate::Result<u32> {
        area.estimate_text_size(t, &(crate::plot::FONT, px).into_font().color(&BLACK))
            .map(|(w, _)| w)
            .map_err(|x| crate::FigureError::Plot(x.to_string()))
    };
    let min = 10.min(size);
    for px in (min..=size).rev() {
        if wide(text, px)? <= width {
            return Ok((text.to_string(), px));
        }
    }
    let chars: Vec<char> = text.chars().collect();
    let mut keep = chars.len();
    while keep > 2 {
        keep -= 1;
        let head: String = chars[..keep / 2].iter().collect();
        let tail: String = chars[chars.len() - (keep - keep / 2)..].iter().collect();
        let t = format!("{head}…{tail}");
        if wide(&t, min)? <= width {
            return Ok((t, min));
        }
    }
    Ok(("…".to_string(), min))
}

/// Positions for labels wanted at `wanted` (pixels along one axis) that keep every two at
/// least `gap` apart and inside `lo..=hi` (when `n` labels fit), moving them as little as
/// possible in the least-squares sense: the order is kept, runs of labels that would
/// collide are centred on their wanted mean (pool adjacent violators, the isotonic
/// regression of the positions minus `k·gap`).
pub fn spread(wanted: &[f64], gap: f64, lo: f64, hi: f64) -> Vec<f64> {
    let n = wanted.len();
    if n == 0 {
        return Vec::new();
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| wanted[a].total_cmp(&wanted[b]));
    // shift so that equal spacing becomes equality: y_k = x_k − k·gap must be
    // non-decreasing; pool adjacent violators gives the least-squares such y
    let shifted: Vec<f64> = order
        .iter()
        .enumerate()
        .map(|(k, &i)| wanted[i] - k as f64 * gap)
        .collect();
    let mut blocks: Vec<(f64, usize)> = Vec::new(); // (mean, count)
    for &v in &shifted {
        blocks.push((v, 1));
        while blocks.len() >= 2 {
            let (m2, c2) = blocks[blocks.len() - 1];
            let (m1, c1) = blocks[blocks.len() - 2];
            if m1 <= m2 {
                break;
            }
            blocks.pop();
            let c = c1 + c2;
            *blocks.last_mut().expect("two blocks") =
                ((m1 * c1 as f64 + m2 * c2 as f64) / c as f64, c);
        }
    }
    // inside lo..=hi: in the shifted coordinates a box [lo, hi − (n−1)·gap], and clamping
    // the isotonic solution to a box is the box-constrained solution
    let top = (hi - (n - 1) as f64 * gap).max(lo);
    let mut ys: Vec<f64> = Vec::with_capacity(n);
    for (m, c) in blocks {
        for _ in 0..c {
            ys.push(m.clamp(lo, top) + ys.len() as f64 * gap);
        }
    }
    let mut placed = vec![0.0; n];
    for (k, &i) in order.iter().enumerate() {
        placed[i] = ys[k];
    }
    placed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invariant_no_two_modes_share_colour_or_style() {
        let labels = ["T_a", "T_b", "T_c", "F_ab", "F_bc", "F_ca"];
        let styles: Vec<SeriesStyle> = labels.iter().map(|l| mode_style(l)).collect();
        for i in 0..styles.len() {
            for j in i + 1..styles.len() {
                assert_ne!(
                    styles[i].color, styles[j].color,
                    "{} {}",
                    labels[i], labels[j]
                );
                assert_ne!(
                    styles[i].marker, styles[j].marker,
                    "{} {}",
                    labels[i], labels[j]
                );
            }
            // tumbling solid, fluttering dashed
            assert_eq!(
                styles[i].dashed,
                labels[i].starts_with("F_"),
                "{}",
                labels[i]
            );
        }
        // the flutter mode's colour follows its rotation axis, whatever the second axis
        assert_eq!(mode_style("F_ac"), mode_style("F_ab"));
        assert_eq!(mode_style("F_cb"), mode_style("F_ca"));
    }

    #[test]
    fn analytic_okabe_ito_hex_values() {
        // the palette as published (Wong 2011, Fig. 2): #E69F00 #56B4E9 #009E73 #F0E442
        // #0072B2 #D55E00 #CC79A7
        let hex = |c: RGBColor| format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2);
        use okabe_ito::*;
        let got: Vec<String> = [ORANGE, SKY_BLUE, BLUISH_GREEN, YELLOW, BLUE, VERMILLION]
            .into_iter()
            .chain([REDDISH_PURPLE])
            .map(hex)
            .collect();
        assert_eq!(
            got,
            [
                "#E69F00", "#56B4E9", "#009E73", "#F0E442", "#0072B2", "#D55E00", "#CC79A7"
            ]
        );
    }

    #[test]
    fn invariant_spread_keeps_order_gap_and_bounds() {
        // far apart: unchanged
        assert_eq!(
            spread(&[10.0, 50.0, 90.0], 12.0, 0.0, 100.0),
            [10.0, 50.0, 90.0]
        );
        // two colliding: centred on their mean, `gap` apart
        let p = spread(&[40.0, 42.0], 12.0, 0.0, 100.0);
        assert_eq!(p, [35.0, 47.0]);
        // the wanted order is kept whatever the input order
        let p = spread(&[42.0, 40.0], 12.0, 0.0, 100.0);
        assert_eq!(p, [47.0, 35.0]);
        // pushed inside the bounds, still `gap` apart
        let p = spread(&[99.0, 99.5, 100.0], 10.0, 0.0, 100.0);
        assert_eq!(p, [80.0, 90.0, 100.0]);
        let p = spread(&[0.0, 0.0, 0.0], 10.0, 5.0, 100.0);
        assert_eq!(p, [5.0, 15.0, 25.0]);
        // many random sets: order kept, gaps respected
        let mut x = 0.3_f64;
        for _ in 0..200 {
            let v: Vec<f64> = (0..7)
                .map(|_| {
                    x = (x * 3.7 + 0.13).fract();
                    x * 100.0
                })
                .collect();
            let p = spread(&v, 9.0, 0.0, 100.0);
            let mut idx: Vec<usize> = (0..7).collect();
            idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
            for w in idx.windows(2) {
                assert!(p[w[1]] - p[w[0]] >= 9.0 - 1e-9, "{v:?} → {p:?}");
            }
            assert!(
                p.iter().all(|&y| (-1e-9..=100.0 + 1e-9).contains(&y)),
                "{v:?} → {p:?}"
            );
        }
    }
}

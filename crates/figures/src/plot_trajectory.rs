//! Figures of trajectories, drawn like the paper's §4–5 figures: the orbit in `L` and in
//! `P` space (an oblique 3D view and the three principal-plane projections), the time
//! series of the six components, and, for the motion in space, the centre-of-mass path
//! and the tips of the body axes on the unit sphere (axes `a, b, c` in green, brown,
//! blue as in the paper). Also the overlay of an ensemble in `L` space (the paper's Zone
//! figures) and the scatter plot of a Poincaré section.

use crate::plot::{FONT, Figure};
use crate::{FigureError, Result};
use kirchhoff_dynamics::State;
use kirchhoff_dynamics::trajectory::{Quat, body_axes};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The paper's colours of the body axes `a, b, c` (green, brown, blue).
pub const AXIS_COLORS: [RGBColor; 3] = [
    RGBColor(0, 140, 60),
    RGBColor(150, 85, 30),
    RGBColor(20, 70, 200),
];

/// How an ensemble member's curve is drawn: the Okabe–Ito series colours, solid for the
/// first seven members, dashed for the next seven (no two of 14 members alike; beyond,
/// the pairs repeat).
pub fn member_ink(n: usize) -> Ink {
    let colors = crate::style::okabe_ito::SERIES;
    Ink {
        color: colors[n % colors.len()],
        dashed: (n / colors.len()) % 2 == 1,
    }
}

/// A curve's colour and line style.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ink {
    /// The colour.
    pub color: RGBColor,
    /// Dashed (else solid).
    pub dashed: bool,
}

impl From<RGBColor> for Ink {
    fn from(color: RGBColor) -> Self {
        Ink {
            color,
            dashed: false,
        }
    }
}

/// Most points drawn per curve (longer curves are thinned evenly).
const MAX_POINTS: usize = 6000;

type Pt3 = [f64; 3];

fn thin<T: Copy>(v: &[T]) -> Vec<T> {
    let stride = v.len().div_ceil(MAX_POINTS).max(1);
    let mut out: Vec<T> = v.iter().step_by(stride).copied().collect();
    if stride > 1 && !(v.len() - 1).is_multiple_of(stride) {
        out.push(v[v.len() - 1]);
    }
    out
}

/// A padded range containing all values (never empty).
fn range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return -1.0..1.0;
    }
    let span = hi - lo;
    let pad = if span > 0.0 {
        0.05 * span
    } else {
        0.05 * lo.abs().max(1e-3)
    };
    (lo - pad)..(hi + pad)
}

/// A shared symmetric-span range for all three coordinates (aspect ratio one).
fn cube(curves: &[(&[Pt3], Ink)]) -> [std::ops::Range<f64>; 3] {
    let mut r: Vec<std::ops::Range<f64>> = (0..3)
        .map(|k| range(curves.iter().flat_map(|(c, _)| c.iter().map(move |p| p[k]))))
        .collect();
    let span = r.iter().map(|x| x.end - x.start).fold(0.0f64, f64::max);
    for x in r.iter_mut() {
        let mid = 0.5 * (x.start + x.end);
        *x = (mid - 0.5 * span)..(mid + 0.5 * span);
    }
    [r[0].clone(), r[1].clone(), r[2].clone()]
}

/// An oblique 3D view of curves in coordinates named `names` (the third one drawn up).
fn panel_3d<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    names: [&str; 3],
    curves: &[(&[Pt3], Ink)],
    equal_aspect: bool,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| FigureError::Plot(x.to_string());
    let [rx, ry, rz] = if equal_aspect {
        cube(curves)
    } else {
        [0, 1, 2].map(|k| range(curves.iter().flat_map(|(c, _)| c.iter().map(move |p| p[k]))))
    };
    // plotters draws its y axis up: (x, y, z) = (first, third, second)
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 15))
        .margin(8)
        .build_cartesian_3d(rx.clone(), rz.clone(), ry.clone())
        .map_err(e)?;
    chart.with_projection(|mut pb| {
        pb.yaw = 0.7;
        pb.pitch = 0.35;
        pb.scale = 0.85;
        pb.into_matrix()
    });
    // no tick labels: the labels of two axes meet at the corners of an oblique view, and
    // the projections beside it carry the scales
    chart
        .configure_axes()
        .light_grid_style(BLACK.mix(0.08))
        .max_light_lines(3)
        .x_labels(0)
        .y_labels(0)
        .z_labels(0)
        .label_style((FONT, 10))
        .draw()
        .map_err(e)?;
    for (c, ink) in curves {
        let pts = thin(c);
        let pts = pts.iter().map(|p| (p[0], p[2], p[1]));
        let line = ink.color.stroke_width(1);
        if ink.dashed {
            chart.draw_series(DashedLineSeries::new(pts, 6, 4, line))
        } else {
            chart.draw_series(LineSeries::new(pts, line))
        }
        .map_err(e)?;
    }
    let style = (FONT, 13).into_font().color(&BLACK);
    for (k, at) in [
        (0, (rx.end, rz.start, ry.start)),
        (1, (rx.start, rz.start, ry.end)),
        (2, (rx.start, rz.end, ry.start)),
    ] {
        chart
            .draw_series(std::iter::once(Text::new(
                names[k].to_string(),
                at,
                style.clone(),
            )))
            .map_err(e)?;
    }
    Ok(())
}

/// A 2D panel of curves `(x, y)`.
fn panel_2d<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    xname: &str,
    yname: &str,
    curves: &[(Vec<(f64, f64)>, Ink)],
    points: bool,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| FigureError::Plot(x.to_string());
    let rx = range(curves.iter().flat_map(|(c, _)| c.iter().map(|p| p.0)));
    let ry = range(curves.iter().flat_map(|(c, _)| c.iter().map(|p| p.1)));
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 15))
        .margin(8)
        .x_label_area_size(34)
        .y_label_area_size(52)
        .build_cartesian_2d(rx, ry)
        .map_err(e)?;
    chart
        .configure_mesh()
        .light_line_style(BLACK.mix(0.05))
        .x_desc(xname)
        .y_desc(yname)
        .x_labels(5)
        .y_labels(5)
        .label_style((FONT, 11))
        .axis_desc_style((FONT, 13))
        .draw()
        .map_err(e)?;
    for (c, ink) in curves {
        let pts = thin(c);
        let line = ink.color.stroke_width(1);
        if points {
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 2, ink.color.filled())))
                .map_err(e)?;
        } else if ink.dashed {
            chart
                .draw_series(DashedLineSeries::new(pts.iter().copied(), 6, 4, line))
                .map_err(e)?;
        } else {
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), line))
                .map_err(e)?;
        }
    }
    Ok(())
}

/// Time series of three components with a legend.
fn panel_series<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    t: &[f64],
    comps: [Vec<f64>; 3],
    names: [&str; 3],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| FigureError::Plot(x.to_string());
    let rx = range(t.iter().copied());
    let ry = range(comps.iter().flatten().copied());
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 15))
        .margin(8)
        .x_label_area_size(34)
        .y_label_area_size(52)
        .build_cartesian_2d(rx, ry)
        .map_err(e)?;
    chart
        .configure_mesh()
        .light_line_style(BLACK.mix(0.05))
        .x_desc("t")
        .label_style((FONT, 11))
        .axis_desc_style((FONT, 13))
        .draw()
        .map_err(e)?;
    for k in 0..3 {
        let pts: Vec<(f64, f64)> = t.iter().copied().zip(comps[k].iter().copied()).collect();
        let color = AXIS_COLORS[k];
        chart
            .draw_series(LineSeries::new(thin(&pts), color.stroke_width(1)))
            .map_err(e)?
            .label(names[k])
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK.mix(0.3))
        .label_font((FONT, 12))
        .draw()
        .map_err(e)?;
    Ok(())
}

/// One row of the trajectory figure: the oblique view and the three projections.
fn space_row<DB: DrawingBackend>(
    cells: &[DrawingArea<DB, Shift>],
    what: &str,
    names: [&str; 3],
    curves: &[(&[Pt3], Ink)],
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    panel_3d(
        &cells[0],
        &format!("{what} space (oblique)"),
        names,
        curves,
        true,
    )?;
    for (cell, (i, j)) in cells[1..].iter().zip([(0, 1), (0, 2), (1, 2)]) {
        let proj: Vec<(Vec<(f64, f64)>, Ink)> = curves
            .iter()
            .map(|(c, ink)| (c.iter().map(|p| (p[i], p[j])).collect(), *ink))
            .collect();
        panel_2d(
            cell,
            &format!("{}–{}", names[i], names[j]),
            names[i],
            names[j],
            &proj,
            false,
        )?;
    }
    Ok(())
}

/// The trajectory figure of `kirchhoff trajectory`.
pub struct TrajectoryFigure<'a> {
    /// Title line.
    pub title: String,
    /// Sample times.
    pub t: &'a [f64],
    /// States `(P, L)`.
    pub x: &'a [State],
    /// Orientation and centre of mass, with `--body-frame`.
    pub body_frame: Option<(&'a [Quat], &'a [[f64; 3]])>,
}

impl TrajectoryFigure<'_> {
    /// Pixel size for this figure.
    pub fn size(&self) -> (u32, u32) {
        if self.body_frame.is_some() {
            (1600, 1600)
        } else {
            (1600, 1200)
        }
    }
}

impl Figure for TrajectoryFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| FigureError::Plot(x.to_string());
        root.fill(&WHITE).map_err(e)?;
        let root = root.titled(&self.title, (FONT, 20)).map_err(e)?;
        let nrows = if self.body_frame.is_some() { 4 } else { 3 };
        let rows = root.split_evenly((nrows, 1));
        let black: Ink = RGBColor(30, 30, 30).into();
        let l: Vec<Pt3> = self.x.iter().map(|x| [x[3], x[4], x[5]]).collect();
        let p: Vec<Pt3> = self.x.iter().map(|x| [x[0], x[1], x[2]]).collect();
        space_row(
            &rows[0].split_evenly((1, 4)),
            "L",
            ["L_a", "L_b", "L_c"],
            &[(&l, black)],
        )?;
        space_row(
            &rows[1].split_evenly((1, 4)),
            "P",
            ["P_a", "P_b", "P_c"],
            &[(&p, black)],
        )?;
        let series = rows[2].split_evenly((1, 2));
        let comp = |k: usize| self.x.iter().map(|x| x[k]).collect::<Vec<f64>>();
        panel_series(
            &series[0],
            "linear momentum",
            self.t,
            [comp(0), comp(1), comp(2)],
            ["P_a", "P_b", "P_c"],
        )?;
        panel_series(
            &series[1],
            "angular momentum",
            self.t,
            [comp(3), comp(4), comp(5)],
            ["L_a", "L_b", "L_c"],
        )?;
        if let Some((q, r)) = self.body_frame {
            let cells = rows[3].split_evenly((1, 4));
            panel_3d(
                &cells[0],
                "centre of mass (lab frame)",
                ["x", "y", "z"],
                &[(r, black)],
                true,
            )?;
            panel_3d(
                &cells[1],
                "centre of mass (own scale)",
                ["x", "y", "z"],
                &[(r, black)],
                false,
            )?;
            let tips: Vec<Vec<Pt3>> = (0..3)
                .map(|k| q.iter().map(|q| body_axes(q)[k]).collect())
                .collect();
            let curves: Vec<(&[Pt3], Ink)> = tips
                .iter()
                .zip(AXIS_COLORS)
                .map(|(c, col)| (c.as_slice(), col.into()))
                .collect();
            panel_3d(
                &cells[2],
                "body axes a, b, c on the unit sphere",
                ["x", "y", "z"],
                &curves,
                true,
            )?;
            let xy: Vec<(Vec<(f64, f64)>, Ink)> = tips
                .iter()
                .zip(AXIS_COLORS)
                .map(|(c, col)| (c.iter().map(|p| (p[0], p[1])).collect(), col.into()))
                .collect();
            panel_2d(&cells[3], "body axes seen from +z", "x", "y", &xy, false)?;
        }
        Ok(())
    }
}

/// The overlay of ensemble members in `L` space (like the paper's Zone figures).
pub struct EnsembleFigure {
    /// Title line.
    pub title: String,
    /// Members: label and the `L` curve.
    pub members: Vec<(String, Vec<Pt3>)>,
}

impl Figure for EnsembleFigure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| FigureError::Plot(x.to_string());
        root.fill(&WHITE).map_err(e)?;
        let root = root.titled(&self.title, (FONT, 20)).map_err(e)?;
        // the four panels, and the legend in a column of its own at the right
        let (w, _) = root.dim_in_pixel();
        let (panels, key) = root.split_horizontally(w as i32 - LEGEND_WIDTH);
        let cells = panels.split_evenly((2, 2));
        let curves: Vec<(&[Pt3], Ink)> = self
            .members
            .iter()
            .enumerate()
            .map(|(n, (_, c))| (c.as_slice(), member_ink(n)))
            .collect();
        space_row(&cells, "L", ["L_a", "L_b", "L_c"], &curves)?;
        // legend: a line sample in each member's colour and style, the label in black,
        // each label shrunk or shortened to the column
        let (kw, kh) = key.dim_in_pixel();
        let rows = ((kh as i32 - 40) / 18).max(1) as usize;
        for (n, (label, _)) in self.members.iter().enumerate().take(rows) {
            let y = 40 + 18 * n as i32;
            let ink = member_ink(n);
            let line = ink.color.stroke_width(2);
            if ink.dashed {
                key.draw(&DashedPathElement::new([(4, y), (28, y)], 6, 3, line))
            } else {
                key.draw(&PathElement::new([(4, y), (28, y)], line))
            }
            .map_err(e)?;
            let (text, px) = crate::style::fit_text(&key, label, kw.saturating_sub(40), 13)?;
            let font = (FONT, px)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Left, VPos::Center));
            key.draw(&Text::new(text, (34, y), font)).map_err(e)?;
        }
        if self.members.len() > rows {
            let font = (FONT, 12).into_font().color(&BLACK);
            let more = format!("… and {} more", self.members.len() - rows);
            key.draw(&Text::new(more, (4, 40 + 18 * rows as i32), font))
                .map_err(e)?;
        }
        Ok(())
    }
}

/// Width in pixels of the ensemble figure's legend column.
const LEGEND_WIDTH: i32 = 260;

/// The scatter plot of a Poincaré section.
pub struct SectionFigure {
    /// Title line.
    pub title: String,
    /// Horizontal axis name.
    pub x_name: String,
    /// Vertical axis name.
    pub y_name: String,
    /// Crossings along the plane's normal.
    pub rising: Vec<(f64, f64)>,
    /// Crossings against it.
    pub falling: Vec<(f64, f64)>,
}

impl Figure for SectionFigure {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| FigureError::Plot(x.to_string());
        root.fill(&WHITE).map_err(e)?;
        use crate::style::okabe_ito::{BLUE, VERMILLION};
        let mut curves: Vec<(Vec<(f64, f64)>, Ink)> = Vec::new();
        let mut key = Vec::new();
        if !self.rising.is_empty() {
            curves.push((self.rising.clone(), BLUE.into()));
            key.push(("rising crossings", BLUE));
        }
        if !self.falling.is_empty() {
            curves.push((self.falling.clone(), VERMILLION.into()));
            key.push(("falling crossings", VERMILLION));
        }
        panel_2d(root, &self.title, &self.x_name, &self.y_name, &curves, true)?;
        // the key, at the top right under the title
        let (w, _) = root.dim_in_pixel();
        for (k, (label, color)) in key.iter().enumerate() {
            let y = 34 + 18 * k as i32;
            let x = w as i32 - 170;
            root.draw(&Circle::new((x, y), 4, color.filled()))
                .map_err(e)?;
            let font = (FONT, 13)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Left, VPos::Center));
            root.draw(&Text::new(label.to_string(), (x + 10, y), font))
                .map_err(e)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_thinning() {
        let r = range([1.0, 1.0].into_iter());
        assert!(r.start < 1.0 && r.end > 1.0);
        let r = range(std::iter::empty());
        assert_eq!(r, -1.0..1.0);
        let v: Vec<usize> = (0..20_001).collect();
        let t = thin(&v);
        assert!(t.len() <= MAX_POINTS + 1);
        assert_eq!(*t.last().unwrap(), 20_000);
        let c = cube(&[(&[[0.0, 0.0, 0.0], [1.0, 10.0, 2.0]], BLACK.into())]);
        for x in &c {
            assert!((x.end - x.start - c[1].end + c[1].start).abs() < 1e-12);
        }
    }
}

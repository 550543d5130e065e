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
use plotters::prelude::*;

/// The paper's colours of the body axes `a, b, c` (green, brown, blue).
pub const AXIS_COLORS: [RGBColor; 3] = [
    RGBColor(0, 140, 60),
    RGBColor(150, 85, 30),
    RGBColor(20, 70, 200),
];

/// Colours for ensemble members (cycled).
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(0, 0, 0),
    RGBColor(120, 120, 120),
    RGBColor(150, 50, 30),
    RGBColor(90, 130, 180),
    RGBColor(190, 190, 190),
    RGBColor(200, 120, 40),
    RGBColor(110, 60, 150),
    RGBColor(30, 140, 90),
    RGBColor(210, 60, 120),
    RGBColor(60, 60, 160),
];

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
fn cube(curves: &[(&[Pt3], RGBColor)]) -> [std::ops::Range<f64>; 3] {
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
    curves: &[(&[Pt3], RGBColor)],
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
    chart
        .configure_axes()
        .light_grid_style(BLACK.mix(0.08))
        .max_light_lines(3)
        .label_style((FONT, 10))
        .draw()
        .map_err(e)?;
    for (c, color) in curves {
        let pts = thin(c);
        chart
            .draw_series(LineSeries::new(
                pts.iter().map(|p| (p[0], p[2], p[1])),
                color.stroke_width(1),
            ))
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
    curves: &[(Vec<(f64, f64)>, RGBColor)],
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
    for (c, color) in curves {
        let pts = thin(c);
        if points {
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 2, color.filled())))
                .map_err(e)?;
        } else {
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(1)))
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
    curves: &[(&[Pt3], RGBColor)],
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
        let proj: Vec<(Vec<(f64, f64)>, RGBColor)> = curves
            .iter()
            .map(|(c, color)| (c.iter().map(|p| (p[i], p[j])).collect(), *color))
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
        let black = RGBColor(30, 30, 30);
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
            let curves: Vec<(&[Pt3], RGBColor)> = tips
                .iter()
                .zip(AXIS_COLORS)
                .map(|(c, col)| (c.as_slice(), col))
                .collect();
            panel_3d(
                &cells[2],
                "body axes a, b, c on the unit sphere",
                ["x", "y", "z"],
                &curves,
                true,
            )?;
            let xy: Vec<(Vec<(f64, f64)>, RGBColor)> = tips
                .iter()
                .zip(AXIS_COLORS)
                .map(|(c, col)| (c.iter().map(|p| (p[0], p[1])).collect(), col))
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
        let cells = root.split_evenly((2, 2));
        let curves: Vec<(&[Pt3], RGBColor)> = self
            .members
            .iter()
            .enumerate()
            .map(|(n, (_, c))| (c.as_slice(), PALETTE[n % PALETTE.len()]))
            .collect();
        let names = ["L_a", "L_b", "L_c"];
        panel_3d(&cells[0], "L space (oblique)", names, &curves, true)?;
        for (cell, (i, j)) in cells[1..].iter().zip([(0, 1), (0, 2), (1, 2)]) {
            let proj: Vec<(Vec<(f64, f64)>, RGBColor)> = curves
                .iter()
                .map(|(c, color)| (c.iter().map(|p| (p[i], p[j])).collect(), *color))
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
        // legend: member labels in their colours
        let style = |n: usize| (FONT, 13).into_font().color(&PALETTE[n % PALETTE.len()]);
        for (n, (label, _)) in self.members.iter().enumerate().take(30) {
            cells[0]
                .draw(&Text::new(
                    label.clone(),
                    (10, 24 + 16 * n as i32),
                    style(n),
                ))
                .map_err(e)?;
        }
        Ok(())
    }
}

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
        let mut curves = Vec::new();
        if !self.rising.is_empty() {
            curves.push((self.rising.clone(), RGBColor(20, 70, 200)));
        }
        if !self.falling.is_empty() {
            curves.push((self.falling.clone(), RGBColor(200, 60, 30)));
        }
        panel_2d(root, &self.title, &self.x_name, &self.y_name, &curves, true)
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
        let c = cube(&[(&[[0.0, 0.0, 0.0], [1.0, 10.0, 2.0]], BLACK)]);
        for x in &c {
            assert!((x.end - x.start - c[1].end + c[1].start).abs() < 1e-12);
        }
    }
}

//! The `L`-space views of `kirchhoff orbits`: for each of the paper's elliptic regions
//! ([`VIEWS`]: Zone 2 at the caption's `r = 2.3` in the `L_b–L_c` plane, Zone 7 at
//! `r = 5.21` in the `L_a–L_b` plane), the orbit of a bridge family nearest that `r`,
//! re-integrated over one period (its closure `|x(T) − x₀|/|x₀|` is an independent check
//! of the shooting), with a few nearby trajectories (the orbit's `L` perturbed by a
//! fraction of `|L|`, rescaled to `E = 1`) over [`PERIODS`] periods: tori around an
//! elliptic orbit.

use crate::plot::{FONT, Figure};
use crate::{FigureError, Result};
use kirchhoff_dynamics::ode::{Dop853, OdeOptions, integrate_sampled};
use kirchhoff_dynamics::{Body, State};
use kirchhoff_floquet::orbit::{DiagramFamily, FamilyPoint};
use kirchhoff_sweep::zones::ZoneMap;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// One view: the file, the `r` to take the orbit at, the projection plane.
#[derive(Clone, Copy, Debug)]
pub struct ViewSpec {
    /// Output file name.
    pub file: &'static str,
    /// The `r = P·P/E` of the paper's caption.
    pub r: f64,
    /// The two `L` components drawn (0 = `L_a`, 1 = `L_b`, 2 = `L_c`).
    pub plane: (usize, usize),
    /// Where the `r` is from.
    pub source: &'static str,
}

/// The paper's two elliptic regions (captions of Figs. `zone2fol` and `zone7fol`).
pub const VIEWS: [ViewSpec; 2] = [
    ViewSpec {
        file: "orbit-zone2.svg",
        r: 2.3,
        plane: (1, 2),
        source: "Fig. zone2fol",
    },
    ViewSpec {
        file: "orbit-zone7.svg",
        r: 5.21,
        plane: (0, 1),
        source: "Fig. zone7fol (P·P/(E M_s) = 5.21 in the caption, which is P·P/E)",
    },
];

/// Nearby trajectories are integrated over this many periods.
pub const PERIODS: f64 = 30.0;
/// Relative sizes of the perturbations of `L` of the nearby trajectories.
pub const PERTURBATIONS: [f64; 3] = [0.0025, 0.005, 0.01];
/// Samples per period.
const SAMPLES: usize = 200;

const NAMES: [&str; 3] = ["L_a", "L_b", "L_c"];

/// A computed view (`orbit: None` when no bridge family passes through the `r`).
#[derive(Clone, Debug)]
pub struct OrbitView {
    /// What was asked for.
    pub spec: ViewSpec,
    /// The zone (from the zone map) containing `spec.r`.
    pub zone: Option<String>,
    /// The family, its point, its `L(t)` over one period and the closure.
    pub orbit: Option<ViewOrbit>,
    /// Nearby trajectories: the relative perturbation, their `r` and `L(t)`.
    pub nearby: Vec<(f64, f64, Vec<[f64; 3]>)>,
}

/// The orbit of a view.
#[derive(Clone, Debug)]
pub struct ViewOrbit {
    /// The family's name.
    pub family: String,
    /// The point.
    pub point: FamilyPoint,
    /// `L(t)` over one period.
    pub l: Vec<[f64; 3]>,
    /// `max|x(T) − x₀| / max|x₀|` of the re-integration.
    pub closure: f64,
}

fn ode() -> Result<Dop853> {
    Ok(Dop853::new(OdeOptions {
        rtol: 1e-11,
        atol: 1e-11,
        ..OdeOptions::default()
    })?)
}

fn sample(body: &Body, x0: State, t_end: f64, n: usize) -> Result<Vec<State>> {
    let times: Vec<f64> = (0..=n).map(|k| t_end * k as f64 / n as f64).collect();
    let sys = |_t: f64, y: &State, dy: &mut State| *dy = body.rhs(y);
    Ok(integrate_sampled(&ode()?, &sys, 0.0, x0, &times)?.0)
}

fn l_of(x: &State) -> [f64; 3] {
    [x[3], x[4], x[5]]
}

/// The bridge family's point nearest `r` among the families whose points span `r`.
fn nearest(families: &[DiagramFamily], r: f64) -> Option<(&str, &FamilyPoint)> {
    families
        .iter()
        .filter(|f| f.parent.is_some())
        .filter_map(|f| f.result.as_ref().ok().map(|fam| (f.name.as_str(), fam)))
        .filter(|(_, fam)| {
            let lo = fam.points.iter().map(|p| p.r).fold(f64::INFINITY, f64::min);
            let hi = fam.points.iter().map(|p| p.r).fold(0.0, f64::max);
            lo <= r && r <= hi
        })
        .flat_map(|(n, fam)| fam.points.iter().map(move |p| (n, p)))
        .min_by(|a, b| (a.1.r - r).abs().total_cmp(&(b.1.r - r).abs()))
}

/// Computes a view from the diagram's families.
pub fn compute(
    body: &Body,
    families: &[DiagramFamily],
    map: &ZoneMap,
    spec: ViewSpec,
) -> Result<OrbitView> {
    let zone = map
        .zones
        .iter()
        .find(|z| !z.window && z.r_lo <= spec.r && spec.r < z.r_hi)
        .map(|z| z.zone.clone());
    let Some((family, point)) = nearest(families, spec.r) else {
        return Ok(OrbitView {
            spec,
            zone,
            orbit: None,
            nearby: Vec::new(),
        });
    };
    let x0 = point.x0;
    let xs = sample(body, x0, point.period, SAMPLES)?;
    let end = xs.last().copied().unwrap_or(x0);
    let scale = x0.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let closure = end
        .iter()
        .zip(&x0)
        .fold(0.0f64, |a, (u, v)| a.max((u - v).abs()))
        / scale;
    let l = xs.iter().map(l_of).collect();
    let l_norm = (x0[3] * x0[3] + x0[4] * x0[4] + x0[5] * x0[5]).sqrt();
    // perturb the in-plane component perpendicular to the orbit's L at t = 0
    let (i, j) = spec.plane;
    let mut nearby = Vec::new();
    for eps in PERTURBATIONS {
        let mut x = x0;
        let (li, lj) = (x0[3 + i], x0[3 + j]);
        let n = (li * li + lj * lj).sqrt().max(f64::MIN_POSITIVE);
        x[3 + i] += eps * l_norm * (-lj / n);
        x[3 + j] += eps * l_norm * (li / n);
        let e = body.invariants(&x).energy;
        let s = 1.0 / e.sqrt();
        let x: State = x.map(|v| v * s);
        let inv = body.invariants(&x);
        let r = inv.p_dot_p / inv.energy;
        let n_samples = (SAMPLES as f64 * PERIODS) as usize;
        let traj = sample(body, x, PERIODS * point.period, n_samples)?;
        nearby.push((eps, r, traj.iter().map(l_of).collect()));
    }
    Ok(OrbitView {
        spec,
        zone,
        orbit: Some(ViewOrbit {
            family: family.to_string(),
            point: point.clone(),
            l,
            closure,
        }),
        nearby,
    })
}

impl OrbitView {
    /// The figure's title.
    pub fn title(&self) -> String {
        let zone = self
            .zone
            .as_deref()
            .map_or("no zone".to_string(), |z| format!("Zone {z}"));
        match &self.orbit {
            Some(o) => format!(
                "{zone}: periodic orbit at r = {:.4} ({}, period {:.4}, {}) and nearby trajectories",
                o.point.r,
                o.family,
                o.point.period,
                o.point.multipliers.stability.as_str()
            ),
            None => format!("{zone}: no bridge family through r = {}", self.spec.r),
        }
    }
}

impl OrbitView {
    /// The figure's heading: its first line (zone, `r`, period, stability) and, when there
    /// is an orbit, a second naming its family (the full [`OrbitView::title`] is the
    /// report's caption).
    fn heading(&self) -> (String, Option<String>) {
        let zone = self
            .zone
            .as_deref()
            .map_or("no zone".to_string(), |z| format!("Zone {z}"));
        match &self.orbit {
            Some(o) => (
                format!(
                    "{zone}: periodic orbit at r = {:.4}, period {:.4}, {}, and nearby trajectories",
                    o.point.r,
                    o.point.period,
                    o.point.multipliers.stability.as_str()
                ),
                Some(format!("family {}", o.family)),
            ),
            None => (self.title(), None),
        }
    }
}

impl Figure for OrbitView {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| FigureError::Plot(x.to_string());
        root.fill(&WHITE).map_err(e)?;
        let (i, j) = self.spec.plane;
        let pts = |c: &[[f64; 3]]| -> Vec<(f64, f64)> { c.iter().map(|p| (p[i], p[j])).collect() };
        let mut all: Vec<(f64, f64)> = self.nearby.iter().flat_map(|n| pts(&n.2)).collect();
        if let Some(o) = &self.orbit {
            all.extend(pts(&o.l));
        }
        let span = |v: &mut dyn Iterator<Item = f64>| {
            let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |a, x| {
                (a.0.min(x), a.1.max(x))
            });
            if lo.is_finite() && hi > lo {
                let pad = 0.06 * (hi - lo);
                (lo - pad)..(hi + pad)
            } else {
                -1.0..1.0
            }
        };
        let rx = span(&mut all.iter().map(|p| p.0));
        let ry = span(&mut all.iter().map(|p| p.1));
        // the heading, each line shrunk (down to 10 px) or shortened to fit the width
        let (w, _) = root.dim_in_pixel();
        let (first, second) = self.heading();
        let mut y = 14;
        for (line, size) in std::iter::once((first, 18)).chain(second.map(|s| (s, 14))) {
            let (text, px) = crate::style::fit_text(root, &line, w.saturating_sub(40), size)?;
            let font = (FONT, px)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Center, VPos::Top));
            root.draw(&Text::new(text, (w as i32 / 2, y), font))
                .map_err(e)?;
            y += px as i32 + 6;
        }
        let (_, h) = root.dim_in_pixel();
        let (_, body) = root.split_vertically(y.min(h as i32));
        let mut chart = ChartBuilder::on(&body)
            .margin(20)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(rx, ry)
            .map_err(e)?;
        chart
            .configure_mesh()
            .light_line_style(BLACK.mix(0.05))
            .x_desc(NAMES[i])
            .y_desc(NAMES[j])
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(e)?;
        for (k, (eps, r, c)) in self.nearby.iter().enumerate() {
            let color = crate::style::okabe_ito::SERIES[[1, 2, 3][k % 3]];
            chart
                .draw_series(LineSeries::new(pts(c), color.stroke_width(1)))
                .map_err(e)?
                .label(format!(
                    "ΔL = {}% of |L|, r = {r:.4}, {PERIODS} periods",
                    (100.0 * eps * 1e6).round() / 1e6
                ))
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color));
        }
        if let Some(o) = &self.orbit {
            chart
                .draw_series(LineSeries::new(pts(&o.l), BLACK.stroke_width(3)))
                .map_err(e)?
                .label("periodic orbit (one period)")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.stroke_width(3)));
        }
        if !self.nearby.is_empty() || self.orbit.is_some() {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font((FONT, 14))
                .draw()
                .map_err(e)?;
        }
        Ok(())
    }
}

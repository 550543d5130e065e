//! The curves of one mode at one level: seeds from the discovery grid, traced in a fixed
//! order, each seed skipped once a traced curve passes through it, and the stations
//! added.

use super::discovery::{Column, ModeField, Seed, brackets};
use super::trace::{
    JOINED, Mark, Node, Side, Stop, Traced, Z, correct, cross_line, marks, trace_until,
};
use super::{BodyFamily, Curve, CurveEnd, CurveOptions, CurvePoint, is_transition_end};
use crate::plan::RTol;
use crate::progress::Progress;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_floquet::boundary::{find_crossing, trace_minus};

/// The curves of one unit and what went wrong.
pub struct UnitCurves {
    /// The curves (ids not yet assigned).
    pub curves: Vec<Curve>,
    /// Per curve: its folds and pinches, `index` into the curve's points.
    pub marks: Vec<Vec<Mark>>,
    /// Seeds that could not be traced or confirmed.
    pub warnings: Vec<String>,
}

/// Same root of one grid line (in the unit square's coordinates): roots are converged to
/// about 1e-12, distinct boundaries lie far further apart.
const SAME: f64 = 1e-7;

/// Golden-section search for the extreme of `h` on `[a, b]` (the maximum if `max`).
pub(super) fn golden(
    h: impl Fn(f64) -> Option<f64>,
    a: f64,
    b: f64,
    max: bool,
) -> Option<(f64, f64)> {
    let sgn = if max { -1.0 } else { 1.0 };
    let f = |x: f64| h(x).map(|v| sgn * v);
    let q = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (a, b);
    let (mut c, mut d) = (b - q * (b - a), a + q * (b - a));
    let (mut fc, mut fd) = (f(c)?, f(d)?);
    for _ in 0..80 {
        if (b - a).abs() <= 1e-13 {
            break;
        }
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - q * (b - a);
            fc = f(c)?;
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + q * (b - a);
            fd = f(d)?;
        }
    }
    let (x, v) = if fc < fd { (c, fc) } else { (d, fd) };
    Some((x, sgn * v))
}

/// `boundary_r_tol` in the `r` of the family's `body` at `p`: a relative one from the body
/// (the unit body's `2M_max`), an absolute one (in physical `r`) over the family's
/// [`BodyFamily::r_scale`].
fn bracket_tol(
    family: &dyn BodyFamily,
    body: &kirchhoff_dynamics::Body,
    p: f64,
    opts: &CurveOptions,
) -> f64 {
    match opts.boundary_r_tol {
        RTol::Absolute(v) => v / family.r_scale(p),
        rel @ RTol::Relative(_) => rel.at(body),
    }
}

/// The root of `g` at fixed `P = u` between `X = xa` and `xb`, by Brent in `r` at the
/// boundary tolerance (as the zone finder locates its boundaries).
fn column_root(
    field: &ModeField<'_>,
    u: f64,
    xa: f64,
    xb: f64,
    opts: &CurveOptions,
) -> Result<f64, String> {
    let body = field.body(u).ok_or("no body")?;
    let range = field.mode.existence(&body);
    let (ra, rb) = (field.range.r(range, xa).0, field.range.r(range, xb).0);
    let c = find_crossing(
        &body,
        field.mode,
        field.level,
        ra.min(rb),
        ra.max(rb),
        bracket_tol(field.family, &body, field.param.p(u), opts),
        &field.opts,
    )
    .map_err(|e| e.to_string())?;
    Ok(field.range.x(range, c.ratio))
}

/// The seeds on the columns: sign changes and windows between samples.
fn column_seeds(
    field: &ModeField<'_>,
    cols: &[f64],
    samples: &[Column],
    opts: &CurveOptions,
    warnings: &mut Vec<String>,
) -> Vec<Seed> {
    let step = field.range.step();
    let mut seeds = vec![];
    for (j, col) in samples.iter().enumerate() {
        let u = cols[j];
        for (a, b, extreme) in brackets(col, field.level) {
            let (xa, xb) = (a as f64 * step, b as f64 * step);
            let mut roots = vec![];
            if extreme {
                let g_mid = col[a + 1].0 - field.level;
                let Some((xe, ge)) = golden(|x| field.g([u, x]), xa, xb, g_mid < 0.0) else {
                    continue;
                };
                let noise = col[a + 1].1.max(1e3 * opts.boundary_rtol);
                if ge.signum() == g_mid.signum() || ge.abs() <= noise {
                    continue;
                }
                roots.push(column_root(field, u, xa, xe, opts));
                roots.push(column_root(field, u, xe, xb, opts));
            } else {
                roots.push(column_root(field, u, xa, xb, opts));
            }
            for r in roots {
                match r {
                    Ok(x) => seeds.push(Seed {
                        z: [u, x],
                        line: (0, j),
                    }),
                    Err(e) => warnings.push(format!(
                        "level {}: seed at p = {} between X = {xa} and {xb} not confirmed at \
                         the boundary tolerance: {e}",
                        field.level,
                        field.param.p(u)
                    )),
                }
            }
        }
    }
    seeds.sort_by(|a, b| a.z[0].total_cmp(&b.z[0]).then(a.z[1].total_cmp(&b.z[1])));
    seeds
}

/// Whether the segments `a → b` and `c → d` intersect.
pub fn segments_cross(a: Z, b: Z, c: Z, d: Z) -> Option<f64> {
    let r = [b[0] - a[0], b[1] - a[1]];
    let s = [d[0] - c[0], d[1] - c[1]];
    let den = r[0] * s[1] - r[1] * s[0];
    if den == 0.0 {
        return None;
    }
    let q = [c[0] - a[0], c[1] - a[1]];
    let t = (q[0] * s[1] - q[1] * s[0]) / den;
    let v = (q[0] * r[1] - q[1] * r[0]) / den;
    ((0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&v)).then_some(t)
}

/// The row edges with a sign change that no traced chord crosses: seeds of curves that
/// cross no column edge with a sign change (an island between two columns).
fn row_seeds(
    field: &ModeField<'_>,
    cols: &[f64],
    samples: &[Column],
    traced: &[Traced],
) -> Vec<Seed> {
    let step = field.range.step();
    let mut seeds = vec![];
    let signed = |s: (f64, f64)| {
        let g = s.0 - field.level;
        (g.is_finite() && g.abs() > s.1).then_some(g)
    };
    for j in 0..cols.len().saturating_sub(1) {
        for k in 0..field.range.nodes() {
            let (Some(ga), Some(gb)) = (signed(samples[j][k]), signed(samples[j + 1][k])) else {
                continue;
            };
            if ga.signum() == gb.signum() {
                continue;
            }
            let x = k as f64 * step;
            let (a, b) = ([cols[j], x], [cols[j + 1], x]);
            let crossed = traced.iter().any(|t| {
                t.nodes
                    .windows(2)
                    .any(|w| segments_cross(a, b, w[0].z, w[1].z).is_some())
            });
            if crossed {
                continue;
            }
            let f = |u: f64| field.g([u, x]).ok_or(());
            if let Ok(root) =
                kirchhoff_dynamics::roots::brent(f, cols[j], ga, cols[j + 1], gb, 1e-13)
            {
                seeds.push(Seed {
                    z: [root.x, x],
                    line: (1, k),
                });
            }
        }
    }
    seeds
}

/// The crossing of column `P = c` by the chord `a → b`: Newton from the chord, else
/// Brent in `r` over the chord's span in `X`.
fn chord_crossing(
    field: &ModeField<'_>,
    a: &Node,
    b: &Node,
    c: f64,
    opts: &CurveOptions,
) -> Option<(Z, f64)> {
    let f = |z: Z| field.g(z);
    cross_line(&f, a, b, 0, c, &opts.step).or_else(|| {
        let s = (c - a.z[0]) / (b.z[0] - a.z[0]);
        let x0 = a.z[1] + s * (b.z[1] - a.z[1]);
        let w = (b.z[1] - a.z[1]).abs() + 1e-6;
        let x = column_root(field, c, x0 - w, x0 + w, opts).ok()?;
        Some(([c, x], field.g([c, x])?))
    })
}

/// Whether the chord `a → b` crosses a column where an already traced curve crosses it
/// (to [`SAME`]): then the trace is that curve again, and [`column_crossings`] would make
/// it a duplicate; stopping here saves tracing the rest.
fn joins(
    field: &ModeField<'_>,
    a: &Node,
    b: &Node,
    cols: &[f64],
    traced: &[TracedCurve],
    opts: &CurveOptions,
) -> bool {
    let (lo, hi) = (a.z[0].min(b.z[0]), a.z[0].max(b.z[0]));
    let hit = |j: usize, x: f64| {
        traced
            .iter()
            .any(|(_, cr)| cr.iter().any(|o| o.0 == j && (o.2[1] - x).abs() <= SAME))
    };
    // the crossing lies within the chord's span in X widened by this (both ways of
    // `chord_crossing` search no further): without a traced crossing there, it cannot hit
    let dx = (b.z[1] - a.z[1]).abs();
    let w = dx + (b.z[0] - a.z[0]).hypot(dx) + 1e-6 + SAME;
    let (xl, xh) = (a.z[1].min(b.z[1]) - w, a.z[1].max(b.z[1]) + w);
    let near = |j: usize| {
        traced
            .iter()
            .any(|(_, cr)| cr.iter().any(|o| o.0 == j && o.2[1] >= xl && o.2[1] <= xh))
    };
    cols.iter().enumerate().any(|(j, &c)| {
        (c == b.z[0] && hit(j, b.z[1]))
            || (c > lo
                && c < hi
                && near(j)
                && chord_crossing(field, a, b, c, opts).is_some_and(|(z, _)| hit(j, z[1])))
    })
}

/// Exact crossings of the columns by a traced curve: `(column, node pair index, z, g)`,
/// the pair index `i` meaning between nodes `i − 1` and `i` (`0`: at node 0).
fn column_crossings(
    field: &ModeField<'_>,
    t: &Traced,
    cols: &[f64],
    opts: &CurveOptions,
) -> Vec<(usize, usize, Z, f64)> {
    let n = if t.closed {
        t.nodes.len() - 1
    } else {
        t.nodes.len()
    };
    let mut out = vec![];
    for (i, nd) in t.nodes[..n].iter().enumerate() {
        if let Some(j) = cols.iter().position(|&c| c == nd.z[0]) {
            out.push((j, i, nd.z, nd.g));
        }
        if i + 1 < t.nodes.len() {
            let nb = &t.nodes[i + 1];
            let (lo, hi) = (nd.z[0].min(nb.z[0]), nd.z[0].max(nb.z[0]));
            for (j, &c) in cols.iter().enumerate() {
                if c > lo
                    && c < hi
                    && let Some((z, g)) = chord_crossing(field, nd, nb, c, opts)
                {
                    out.push((j, i + 1, z, g));
                }
            }
        }
    }
    out
}

fn curve_end(mode: Mode, stop: &Stop) -> CurveEnd {
    match stop {
        Stop::Edge(Side::PLo | Side::PHi) => CurveEnd::DomainEdge,
        Stop::Edge(Side::XLo) if is_transition_end(mode, true) => CurveEnd::Transition,
        Stop::Edge(Side::XHi) if is_transition_end(mode, false) => CurveEnd::Transition,
        Stop::Edge(_) => CurveEnd::ExistenceLimit,
        Stop::Closed => CurveEnd::Closed,
        Stop::Lost(why) => CurveEnd::Lost(why.clone()),
        Stop::MaxSteps => CurveEnd::MaxSteps,
        Stop::Joined => CurveEnd::Lost(JOINED.into()),
    }
}

/// Canonical orientation: an open curve runs from its end with the smaller `(P, X)`.
fn orient(t: &mut Traced) {
    if t.closed {
        return;
    }
    let (a, b) = (t.nodes[0].z, t.nodes[t.nodes.len() - 1].z);
    if b[0] < a[0] || (b[0] == a[0] && b[1] < a[1]) {
        t.nodes.reverse();
        for n in &mut t.nodes {
            n.t = [-n.t[0], -n.t[1]];
        }
        std::mem::swap(&mut t.start, &mut t.end);
        t.marks = marks(&t.nodes);
    }
}

/// A point from a node: at fixed `P`, corrected in `X` when its residual in `r` is above
/// half the tolerance.
fn point(field: &ModeField<'_>, n: &Node, opts: &CurveOptions) -> Option<(Z, CurvePoint)> {
    let f = |z: Z| field.g(z);
    let (_, _, dr) = field.physical(n.z)?;
    let mut z = n.z;
    let mut g = n.g;
    let gr = n.grad[1] / dr;
    if (g / gr).abs() > 0.5 * opts.r_tol
        && let Some((zc, gc, _)) = correct(&f, z, n.grad, [1.0, 0.0], z[0], &opts.step)
        && (gc / gr).abs() < (g / gr).abs()
    {
        z = zc;
        g = gc;
    }
    let (p, r, _) = field.physical(z)?;
    let ms = field.family.solid_mass(p);
    Some((
        z,
        CurvePoint {
            s: 0.0,
            p,
            r,
            r_over_ms: ms.map(|m| r / m),
            residual_r: (g / gr).abs(),
            station: false,
        },
    ))
}

/// A station point: the crossing of the column of station `p` (exactly that body, not
/// the one at the column's `P`, which may differ from `p` in the last bit), root-found in
/// `r` by Brent at fixed `p` from the traced crossing.
fn station_point(field: &ModeField<'_>, z: Z, p: f64, opts: &CurveOptions) -> Option<CurvePoint> {
    let body = field.family.body(p).ok()?;
    let range = field.mode.existence(&body);
    let r0 = field.range.r(range, z[1]).0;
    let g = |r: f64| trace_minus(&body, field.mode, r, field.level, &field.opts).ok();
    // a bracket a few hundred times the Newton residual wide, inside the range; widened
    // tenfold up to four times where the traced point sits on the corrector's noise floor
    // (next to an end, where the updates stall) and the root is outside it
    let room = 0.25 * (r0 - range.0).min(range.1 - r0);
    let h0 = (1e-9 * r0.max(range.1 - range.0)).min(room);
    let c = [1.0, 10.0, 100.0, 1e3, 1e4]
        .into_iter()
        .map(|k| (k * h0).min(room))
        .find_map(|h| {
            find_crossing(
                &body,
                field.mode,
                field.level,
                r0 - h,
                r0 + h,
                bracket_tol(field.family, &body, p, opts),
                &field.opts,
            )
            .ok()
        });
    let r = c.map_or(r0, |c| c.ratio);
    // ∂g/∂r by central differences at a step ε^(1/3) relative to the room to the ends
    let hr = 6e-6 * r.min(room.max(1e-300));
    let gr = (g(r + hr)? - g(r - hr)?) / (2.0 * hr);
    Some(CurvePoint {
        s: 0.0,
        p,
        r,
        r_over_ms: field.family.solid_mass(p).map(|m| r / m),
        residual_r: (g(r)? / gr).abs(),
        station: true,
    })
}

/// The curve from a traced set of nodes and its column crossings.
fn build(
    field: &ModeField<'_>,
    t: &Traced,
    crossings: &[(usize, usize, Z, f64)],
    station_cols: &[Option<usize>],
    stations: &[f64],
    opts: &CurveOptions,
    family: &dyn BodyFamily,
) -> Option<(Curve, Vec<Mark>)> {
    let is_station = |j: usize| station_cols.contains(&Some(j));
    let station_p = |j: usize| {
        station_cols
            .iter()
            .position(|c| *c == Some(j))
            .map(|k| stations[k])
    };
    let mut zs: Vec<Z> = vec![];
    let mut points: Vec<CurvePoint> = vec![];
    let mut node_point = vec![0usize; t.nodes.len()];
    for (i, n) in t.nodes.iter().enumerate() {
        // crossings strictly between nodes i − 1 and i, in order along the chord
        let mut between: Vec<&(usize, usize, Z, f64)> = crossings
            .iter()
            .filter(|c| c.1 == i && c.2 != n.z && is_station(c.0))
            .collect();
        if i > 0 {
            let a = t.nodes[i - 1].z;
            let d = |z: Z| (z[0] - a[0]).abs() + (z[1] - a[1]).abs();
            between.sort_by(|x, y| d(x.2).total_cmp(&d(y.2)));
        }
        for c in between {
            if let Some(q) = station_p(c.0).and_then(|p| station_point(field, c.2, p, opts)) {
                zs.push(c.2);
                points.push(q);
            }
        }
        let at_station = crossings
            .iter()
            .find(|c| c.2 == n.z && is_station(c.0) && c.1 == i)
            .and_then(|c| station_p(c.0));
        let q = if let Some(p) = at_station {
            station_point(field, n.z, p, opts).map(|q| (n.z, q))
        } else {
            point(field, n, opts)
        };
        let (z, q) = q?;
        node_point[i] = points.len();
        zs.push(z);
        points.push(q);
    }
    let s = super::trace::arc_lengths(&zs);
    for (q, s) in points.iter_mut().zip(s) {
        q.s = s;
    }
    let marks = t
        .marks
        .iter()
        .map(|m| Mark {
            index: node_point[m.index],
            kind: m.kind,
        })
        .collect();
    let body = family.body(points[0].p).ok()?;
    Some((
        Curve {
            id: 0,
            mode: field.mode,
            mode_name: field.mode.label(&body),
            level: field.level,
            start: curve_end(field.mode, &t.start),
            end: curve_end(field.mode, &t.end),
            closed: t.closed,
            points,
        },
        marks,
    ))
}

/// A traced curve and its exact column crossings.
type TracedCurve = (Traced, Vec<(usize, usize, Z, f64)>);

/// Seeds, traces and builds the curves of `mode` at `level`.
#[allow(clippy::too_many_arguments)]
pub fn trace_unit(
    family: &dyn BodyFamily,
    mode: Mode,
    level: f64,
    cols: &[f64],
    samples: &[Column],
    station_cols: &[Option<usize>],
    stations: &[f64],
    opts: &CurveOptions,
    progress: &dyn Progress,
) -> UnitCurves {
    let field = ModeField::new(family, mode, level, opts, opts.boundary_rtol);
    let f = |z: Z| field.g(z);
    let mut warnings = vec![];
    let seeds = column_seeds(&field, cols, samples, opts, &mut warnings);
    let mut traced: Vec<TracedCurve> = vec![];
    let consumed = |traced: &[TracedCurve], s: &Seed| {
        traced.iter().any(|(t, cr)| match s.line {
            (0, j) => cr
                .iter()
                .any(|c| c.0 == j && (c.2[1] - s.z[1]).abs() <= SAME),
            _ => t
                .nodes
                .iter()
                .any(|n| (n.z[0] - s.z[0]).abs() + (n.z[1] - s.z[1]).abs() <= SAME),
        })
    };
    let run = |seed: &Seed, traced: &mut Vec<TracedCurve>, warnings: &mut Vec<String>| {
        let stop = |a: &Node, b: &Node| joins(&field, a, b, cols, traced, opts);
        let res = trace_until(&f, seed.z, &opts.step, &stop);
        match res {
            Ok(mut t) => {
                orient(&mut t);
                let cr = column_crossings(&field, &t, cols, opts);
                // a curve through the crossings of one already traced is that curve
                let dup = traced.iter().any(|(_, other)| {
                    cr.iter().any(|c| {
                        other
                            .iter()
                            .any(|o| o.0 == c.0 && (o.2[1] - c.2[1]).abs() <= SAME)
                    })
                });
                if !dup {
                    traced.push((t, cr));
                }
            }
            // the seed lies on a curve already traced (found on the way)
            Err(e) if e == JOINED => {}
            Err(e) => warnings.push(format!(
                "level {level}: seed at p = {}, X = {} not traced: {e}",
                field.param.p(seed.z[0]),
                seed.z[1]
            )),
        }
    };
    for s in &seeds {
        if progress.cancelled() {
            break;
        }
        if !consumed(&traced, s) {
            run(s, &mut traced, &mut warnings);
        }
    }
    let ts: Vec<Traced> = traced.iter().map(|(t, _)| t.clone()).collect();
    for s in row_seeds(&field, cols, samples, &ts) {
        if progress.cancelled() {
            break;
        }
        if !consumed(&traced, &s) {
            run(&s, &mut traced, &mut warnings);
        }
    }
    let mut curves = vec![];
    let mut all_marks = vec![];
    for (t, cr) in &traced {
        match build(&field, t, cr, station_cols, stations, opts, family) {
            Some((c, m)) => {
                curves.push(c);
                all_marks.push(m);
            }
            None => warnings.push(format!(
                "level {level}: a traced curve could not be written (evaluation failed)"
            )),
        }
    }
    UnitCurves {
        curves,
        marks: all_marks,
        warnings,
    }
}

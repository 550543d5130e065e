//! Pseudo-arclength continuation of a level set `g(z) = 0` in the unit square
//! `z = (P, X) ∈ [0, 1]²`, generic over `g` so that it is tested on closed forms.
//!
//! Predictor along the unit tangent `t ⟂ ∇g`, corrector by Newton on
//! `[g(z) = 0, t·(z − z_pred) = 0]` (the Jacobian row of `g` kept from the last accepted
//! point, refreshed when the iteration is slow), step halved when the corrector fails,
//! moves too far or the tangent turns too much, and grown when it converges fast.
//! Turning points in either coordinate need nothing special: the curve is parametrized
//! by arc length. The tangent is oriented by continuity (`t·t_prev > 0`), so passing
//! straight through a simple bifurcation point (two branches crossing, `∇g = 0`) flips the
//! sign of `det[∇g; t]`: that is the pinch test. `g` may be evaluated slightly outside the
//! square (the stencils and predictors overshoot); a branch ends on the square's edge,
//! located exactly, or when it comes back to its start.
//!
//! A step is also refused when the corrector lands on a neighbouring level curve (level
//! curves closer than the predictor's error, as where windows accumulate next to a
//! transition): its gradient points against the last node's while the step is above
//! [`TraceOptions::pinch_h`], or it moved much further than the tangent's turn explains.
//! [`trace_until`] stops a trace where the caller's check says the curve is already known.

/// A point `(P, X)` of the unit square.
pub type Z = [f64; 2];

/// Step control and tolerances, all in the unit square's coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceOptions {
    /// First step.
    pub h0: f64,
    /// Smallest step before the branch is given up.
    pub h_min: f64,
    /// Largest step.
    pub h_max: f64,
    /// Largest number of accepted steps per branch.
    pub max_steps: usize,
    /// Central-difference step of the gradient.
    pub fd_h: f64,
    /// Corrector tolerance: the last Newton update, and `|g|/|∇g|`.
    pub tol: f64,
    /// Largest turn of the tangent in one step (radians).
    pub max_turn: f64,
    /// Newton iterations per corrector.
    pub max_iter: usize,
    /// Updates that stop shrinking (by 10 % or more) below this are the noise floor of
    /// `g` (e.g. the resolution of `r` in floating point, next to an end): converged.
    /// The points written out are corrected again at fixed `P`.
    pub noise: f64,
    /// A step whose gradient points against the last node's (`∇g·∇g_prev < 0`) is taken
    /// only at this step or below: a larger one has landed on a neighbouring level curve
    /// (the other side of a thin window), which would read as a pinch; a true pinch is
    /// passed at this step.
    pub pinch_h: f64,
}

impl Default for TraceOptions {
    fn default() -> Self {
        Self {
            h0: 1e-3,
            h_min: 1e-9,
            h_max: 0.02,
            max_steps: 20_000,
            fd_h: 2e-6,
            tol: 1e-12,
            max_turn: 0.2,
            max_iter: 8,
            noise: 1e-6,
            pinch_h: 1e-5,
        }
    }
}

/// A point on the curve with its gradient and oriented unit tangent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node {
    /// Position.
    pub z: Z,
    /// `g(z)`.
    pub g: f64,
    /// `∇g(z)` by central differences.
    pub grad: Z,
    /// Unit tangent, oriented along the curve's direction of travel.
    pub t: Z,
}

/// One of the square's four edges.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Side {
    /// `P = 0`.
    PLo,
    /// `P = 1`.
    PHi,
    /// `X = 0`.
    XLo,
    /// `X = 1`.
    XHi,
}

/// Why a branch stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum Stop {
    /// It reached an edge of the square (the last node lies on it).
    Edge(Side),
    /// It came back to its start.
    Closed,
    /// The step fell below `h_min` (the reason of the last rejection).
    Lost(String),
    /// `max_steps` accepted steps.
    MaxSteps,
    /// It ran into a curve the caller already has ([`trace_until`]'s check).
    Joined,
}

/// Something met between two consecutive nodes `index − 1` and `index`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MarkKind {
    /// The tangent's `P` component changed sign: a turning point in `P`.
    FoldP,
    /// The tangent's `X` component changed sign: a turning point in `X`.
    FoldX,
    /// `det[∇g; t]` changed sign: the curve passed through a crossing of two branches.
    Pinch,
}

/// A mark between nodes `index − 1` and `index`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mark {
    /// The later node.
    pub index: usize,
    /// What.
    pub kind: MarkKind,
}

/// A traced curve: both branches from the seed joined, in one direction of travel.
#[derive(Clone, Debug, PartialEq)]
pub struct Traced {
    /// The nodes in order (for a closed curve the last repeats the first).
    pub nodes: Vec<Node>,
    /// Whether it came back to its start.
    pub closed: bool,
    /// Why the first node ends the curve (`Closed` for a closed curve).
    pub start: Stop,
    /// Why the last node ends the curve.
    pub end: Stop,
    /// Folds and pinches, in order.
    pub marks: Vec<Mark>,
}

fn dot(a: Z, b: Z) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn norm(a: Z) -> f64 {
    a[0].hypot(a[1])
}

/// `∇g(z)` by central differences with step `h`.
pub fn gradient<F: Fn(Z) -> Option<f64>>(f: &F, z: Z, h: f64) -> Option<Z> {
    let dp = (f([z[0] + h, z[1]])? - f([z[0] - h, z[1]])?) / (2.0 * h);
    let dx = (f([z[0], z[1] + h])? - f([z[0], z[1] - h])?) / (2.0 * h);
    (dp.is_finite() && dx.is_finite()).then_some([dp, dx])
}

/// The node at `z` (tangent oriented so that `t·along ≥ 0`).
pub fn node<F: Fn(Z) -> Option<f64>>(f: &F, z: Z, g: f64, along: Z, h: f64) -> Option<Node> {
    let grad = gradient(f, z, h)?;
    let n = norm(grad);
    if n == 0.0 || !n.is_finite() {
        return None;
    }
    let mut t = [-grad[1] / n, grad[0] / n];
    if dot(t, along) < 0.0 {
        t = [-t[0], -t[1]];
    }
    Some(Node { z, g, grad, t })
}

/// Newton on `[g(z) = 0, v·z = c]` from `z`, with the Jacobian row `row` of `g`
/// (refreshed after three slow iterations). Returns the point, `g` there and the
/// iterations used.
pub fn correct<F: Fn(Z) -> Option<f64>>(
    f: &F,
    z: Z,
    row: Z,
    v: Z,
    c: f64,
    opts: &TraceOptions,
) -> Option<(Z, f64, usize)> {
    let (mut z, mut row) = (z, row);
    let mut last = f64::INFINITY;
    for it in 1..=opts.max_iter {
        let g = f(z)?;
        if !g.is_finite() {
            return None;
        }
        if it == 4 {
            row = gradient(f, z, opts.fd_h)?;
        }
        // [row; v] Δ = [−g; c − v·z]
        let det = row[0] * v[1] - row[1] * v[0];
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let (r1, r2) = (-g, c - dot(v, z));
        let d = [
            (r1 * v[1] - row[1] * r2) / det,
            (row[0] * r2 - v[0] * r1) / det,
        ];
        z = [z[0] + d[0], z[1] + d[1]];
        let step = norm(d);
        // converged, or stalled at the noise floor of g (the updates stop shrinking)
        if step <= opts.tol || (step <= opts.noise && step >= 0.9 * last) {
            let g = f(z)?;
            return Some((z, g, it));
        }
        last = step;
    }
    None
}

/// Where the chord `a → b` first leaves the square: the edge and the chord parameter.
fn leaves(a: Z, b: Z) -> Option<(Side, f64)> {
    let mut best: Option<(Side, f64)> = None;
    for (axis, lo, hi) in [(0usize, Side::PLo, Side::PHi), (1, Side::XLo, Side::XHi)] {
        for (side, edge) in [(lo, 0.0), (hi, 1.0)] {
            let outside = if edge == 0.0 {
                b[axis] < 0.0
            } else {
                b[axis] > 1.0
            };
            if outside {
                let s = ((edge - a[axis]) / (b[axis] - a[axis])).clamp(0.0, 1.0);
                if best.is_none_or(|(_, t)| s < t) {
                    best = Some((side, s));
                }
            }
        }
    }
    best
}

/// The exact point of the curve on the line `z[axis] = value`, and `g` there, from the
/// chord `a → b` that crosses it (`None` if Newton fails or lands away from the chord).
pub fn cross_line<F: Fn(Z) -> Option<f64>>(
    f: &F,
    a: &Node,
    b: &Node,
    axis: usize,
    value: f64,
    opts: &TraceOptions,
) -> Option<(Z, f64)> {
    let s = ((value - a.z[axis]) / (b.z[axis] - a.z[axis])).clamp(0.0, 1.0);
    let mut z0 = [
        a.z[0] + s * (b.z[0] - a.z[0]),
        a.z[1] + s * (b.z[1] - a.z[1]),
    ];
    z0[axis] = value;
    let row = [
        a.grad[0] + s * (b.grad[0] - a.grad[0]),
        a.grad[1] + s * (b.grad[1] - a.grad[1]),
    ];
    let v = if axis == 0 { [1.0, 0.0] } else { [0.0, 1.0] };
    let (z, g, _) = correct(f, z0, row, v, value, opts)?;
    // the crossing must lie near the chord, not on another branch
    let chord = norm([b.z[0] - a.z[0], b.z[1] - a.z[1]]);
    if norm([z[0] - z0[0], z[1] - z0[1]]) > 0.5 * chord + 10.0 * opts.tol {
        return None;
    }
    Some((z, g))
}

/// Distance from `p` to the segment `a → b`, and the segment parameter of the foot.
fn to_segment(p: Z, a: Z, b: Z) -> (f64, f64) {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let l2 = dot(ab, ab);
    let s = if l2 > 0.0 {
        (dot([p[0] - a[0], p[1] - a[1]], ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let q = [a[0] + s * ab[0], a[1] + s * ab[1]];
    (norm([p[0] - q[0], p[1] - q[1]]), s)
}

/// One branch from `start` in the direction of its tangent.
fn branch<F: Fn(Z) -> Option<f64>>(
    f: &F,
    start: Node,
    opts: &TraceOptions,
    closable: bool,
    stop: &dyn Fn(&Node, &Node) -> bool,
) -> (Vec<Node>, Stop) {
    let mut nodes = vec![start];
    let mut h = opts.h0;
    let mut arc = 0.0;
    let mut why = String::new();
    loop {
        if nodes.len() > opts.max_steps {
            return (nodes, Stop::MaxSteps);
        }
        if h < opts.h_min {
            return (nodes, Stop::Lost(why));
        }
        let cur = *nodes.last().expect("not empty");
        let pred = [cur.z[0] + h * cur.t[0], cur.z[1] + h * cur.t[1]];
        // the corrector's hyperplane: ⟂ t (pseudo-arclength), or P = const where the curve
        // is far from a turning point in P (the same curve point to first order, and
        // every iteration at one P: one body)
        let v = if cur.t[0].abs() >= 0.5 {
            [1.0, 0.0]
        } else {
            cur.t
        };
        let Some((z, g, iters)) = correct(f, pred, cur.grad, v, dot(v, pred), opts) else {
            why = format!("corrector failed at step {h:.3e}");
            h *= 0.5;
            continue;
        };
        if norm([z[0] - pred[0], z[1] - pred[1]]) > 0.25 * h {
            why = format!("corrector moved too far at step {h:.3e}");
            h *= 0.5;
            continue;
        }
        let Some(n) = node(f, z, g, cur.t, opts.fd_h) else {
            why = "gradient failed".into();
            h *= 0.5;
            continue;
        };
        if dot(n.grad, cur.grad) < 0.0 && h > opts.pinch_h {
            why = format!("gradient reversed at step {h:.3e} (a neighbouring curve)");
            h *= 0.5;
            continue;
        }
        let turn = dot(n.t, cur.t).clamp(-1.0, 1.0).acos();
        if turn > opts.max_turn {
            why = format!("tangent turned too fast at step {h:.3e}");
            h *= 0.5;
            continue;
        }
        // on the same curve the corrector moves the predictor by about h·turn/2 (the
        // chord's sagitta); much further, with the tangent hardly turned, it has landed on
        // a neighbouring level curve (windows accumulating near a transition, closer than
        // the predictor's error): with alternating gradients that reads as a pinch
        let moved = norm([z[0] - pred[0], z[1] - pred[1]]);
        if moved > (0.05 + turn) * h + opts.noise {
            why = format!("corrector landed on a neighbouring curve at step {h:.3e}");
            h *= 0.5;
            continue;
        }
        // back at the start?
        let seg = norm([n.z[0] - cur.z[0], n.z[1] - cur.z[1]]);
        if closable && arc > 2.0 * seg.max(opts.h0) {
            let (d, _) = to_segment(start.z, cur.z, n.z);
            let dir = [n.z[0] - cur.z[0], n.z[1] - cur.z[1]];
            if d <= 0.05 * seg + 100.0 * opts.tol && dot(dir, start.t) > 0.0 {
                nodes.push(start);
                return (nodes, Stop::Closed);
            }
        }
        // off the square: end on its edge
        if let Some((side, _)) = leaves(cur.z, n.z) {
            let (axis, value) = match side {
                Side::PLo => (0, 0.0),
                Side::PHi => (0, 1.0),
                Side::XLo => (1, 0.0),
                Side::XHi => (1, 1.0),
            };
            let along = [n.z[0] - cur.z[0], n.z[1] - cur.z[1]];
            match cross_line(f, &cur, &n, axis, value, opts)
                .and_then(|(z, g)| node(f, z, g, along, opts.fd_h))
            {
                Some(e) => {
                    if stop(&cur, &e) {
                        return (nodes, Stop::Joined);
                    }
                    nodes.push(e);
                    return (nodes, Stop::Edge(side));
                }
                None => {
                    why = "edge not located".into();
                    h *= 0.5;
                    continue;
                }
            }
        }
        if stop(&cur, &n) {
            return (nodes, Stop::Joined);
        }
        arc += seg;
        nodes.push(n);
        if iters <= 4 {
            h = (2.0 * h).min(opts.h_max);
        }
    }
}

/// Traces the curve through `seed` (a root of `g`) in both directions.
pub fn trace<F: Fn(Z) -> Option<f64>>(
    f: &F,
    seed: Z,
    opts: &TraceOptions,
) -> Result<Traced, String> {
    trace_until(f, seed, opts, &|_, _| false)
}

/// What [`trace_until`] returns when its check stopped it.
pub const JOINED: &str = "ran into a curve already traced";

/// [`trace`], checking every accepted chord (`from`, `to`) with `stop`: when it says the
/// chord lies on a curve the caller already has, the trace ends with the error
/// [`JOINED`] (the rest would be that curve again).
pub fn trace_until<F: Fn(Z) -> Option<f64>>(
    f: &F,
    seed: Z,
    opts: &TraceOptions,
    stop: &dyn Fn(&Node, &Node) -> bool,
) -> Result<Traced, String> {
    let g0 = f(seed).ok_or("g failed at the seed")?;
    let n0 = node(f, seed, g0, [1.0, 0.0], opts.fd_h).ok_or("no gradient at the seed")?;
    let (fwd, end) = branch(f, n0, opts, true, stop);
    if end == Stop::Joined {
        return Err(JOINED.into());
    }
    let (nodes, start, closed) = if end == Stop::Closed {
        (fwd, Stop::Closed, true)
    } else {
        let back = Node {
            t: [-n0.t[0], -n0.t[1]],
            ..n0
        };
        let (bwd, start) = branch(f, back, opts, false, stop);
        if start == Stop::Joined {
            return Err(JOINED.into());
        }
        let mut nodes: Vec<Node> = bwd
            .into_iter()
            .skip(1)
            .rev()
            .map(|n| Node {
                t: [-n.t[0], -n.t[1]],
                ..n
            })
            .collect();
        nodes.extend(fwd);
        (nodes, start, false)
    };
    let marks = marks(&nodes);
    Ok(Traced {
        nodes,
        closed,
        start,
        end: if closed { Stop::Closed } else { end },
        marks,
    })
}

/// Folds and pinches between consecutive nodes.
pub fn marks(nodes: &[Node]) -> Vec<Mark> {
    let sigma = |n: &Node| (n.grad[0] * n.t[1] - n.grad[1] * n.t[0]).signum();
    let mut out = vec![];
    for (k, w) in nodes.windows(2).enumerate() {
        let (a, b) = (&w[0], &w[1]);
        if a.z == b.z {
            continue;
        }
        let index = k + 1;
        if a.t[0].signum() != b.t[0].signum() {
            out.push(Mark {
                index,
                kind: MarkKind::FoldP,
            });
        }
        if a.t[1].signum() != b.t[1].signum() {
            out.push(Mark {
                index,
                kind: MarkKind::FoldX,
            });
        }
        if sigma(a) != sigma(b) {
            out.push(Mark {
                index,
                kind: MarkKind::Pinch,
            });
        }
    }
    out
}

/// Arc length of each node along the curve (chords).
pub fn arc_lengths(zs: &[Z]) -> Vec<f64> {
    let mut s = 0.0;
    let mut out = Vec::with_capacity(zs.len());
    for (k, z) in zs.iter().enumerate() {
        if k > 0 {
            s += norm([z[0] - zs[k - 1][0], z[1] - zs[k - 1][1]]);
        }
        out.push(s);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::continuation::locate::{locate_fold, locate_pinch};

    fn circle(c: Z, r: f64) -> impl Fn(Z) -> Option<f64> {
        move |z: Z| Some((z[0] - c[0]).powi(2) + (z[1] - c[1]).powi(2) - r * r)
    }

    #[test]
    fn a_circle_inside_the_square_closes_with_folds_in_both_coordinates() {
        let f = circle([0.5, 0.4], 0.3);
        let seed = [0.5 + 0.3 * 0.5f64.cos(), 0.4 + 0.3 * 0.5f64.sin()];
        let t = trace(&f, seed, &TraceOptions::default()).unwrap();
        assert!(t.closed && t.end == Stop::Closed);
        assert_eq!(t.nodes.first().unwrap().z, t.nodes.last().unwrap().z);
        for n in &t.nodes {
            let d = ((n.z[0] - 0.5).hypot(n.z[1] - 0.4) - 0.3).abs();
            assert!(d <= 1e-12, "off the circle by {d}");
        }
        let folds_p = t.marks.iter().filter(|m| m.kind == MarkKind::FoldP).count();
        let folds_x = t.marks.iter().filter(|m| m.kind == MarkKind::FoldX).count();
        assert_eq!((folds_p, folds_x), (2, 2));
        assert!(!t.marks.iter().any(|m| m.kind == MarkKind::Pinch));
        // arc length: the circumference
        let zs: Vec<Z> = t.nodes.iter().map(|n| n.z).collect();
        let s = *arc_lengths(&zs).last().unwrap();
        let exact = 2.0 * std::f64::consts::PI * 0.3;
        assert!((s - exact).abs() <= 1e-3 * exact, "{s} vs {exact}");
        // the fold in P at the leftmost point, located as the extremum of P(X)
        let m = t
            .marks
            .iter()
            .find(|m| m.kind == MarkKind::FoldP && t.nodes[m.index].z[0] < 0.5)
            .unwrap();
        let z = locate_fold(&f, t.nodes[m.index].z, 1e-3, 1e-13).unwrap();
        assert!(
            (z[0] - 0.2).abs() <= 1e-12 && (z[1] - 0.4).abs() <= 1e-12,
            "{z:?}"
        );
    }

    #[test]
    fn a_trace_stops_where_the_check_says_the_curve_is_known() {
        let f = circle([0.5, 0.4], 0.3);
        let seed = [0.8, 0.4];
        // the upper half (X > 0.6) counts as traced already: the forward branch runs into it
        let stop = |a: &Node, b: &Node| a.z[1].max(b.z[1]) > 0.6;
        assert_eq!(
            trace_until(&f, seed, &TraceOptions::default(), &stop).unwrap_err(),
            JOINED
        );
        // a check that never fires traces the whole circle, as `trace`
        let never = |_: &Node, _: &Node| false;
        let t = trace_until(&f, seed, &TraceOptions::default(), &never).unwrap();
        assert_eq!(t, trace(&f, seed, &TraceOptions::default()).unwrap());
        assert!(t.closed);
    }

    #[test]
    fn a_circle_cut_by_the_square_ends_on_its_edges_both_ways() {
        let f = circle([0.0, 0.5], 0.3);
        let t = trace(&f, [0.3, 0.5], &TraceOptions::default()).unwrap();
        assert!(!t.closed);
        assert_eq!(t.start, Stop::Edge(Side::PLo));
        assert_eq!(t.end, Stop::Edge(Side::PLo));
        let (a, b) = (t.nodes.first().unwrap().z, t.nodes.last().unwrap().z);
        assert_eq!(a[0], 0.0);
        assert_eq!(b[0], 0.0);
        // the edge points are the exact intersections (0, 0.5 ± 0.3)
        let mut ys = [a[1], b[1]];
        ys.sort_by(f64::total_cmp);
        assert!(
            (ys[0] - 0.2).abs() <= 1e-12 && (ys[1] - 0.8).abs() <= 1e-12,
            "{ys:?}"
        );
    }

    #[test]
    fn a_figure_eight_closes_through_its_crossing_and_the_pinch_is_detected() {
        // the lemniscate of Bernoulli centred in the square: (u² + v²)² = 2a²(u² − v²),
        // with its double point at the centre, where ∇g = 0
        let a = 0.3;
        let f = move |z: Z| {
            let (u, v) = (z[0] - 0.5, z[1] - 0.5);
            Some((u * u + v * v).powi(2) - 2.0 * a * a * (u * u - v * v))
        };
        let seed = [0.5 + a * 2f64.sqrt(), 0.5];
        let t = trace(&f, seed, &TraceOptions::default()).unwrap();
        assert!(t.closed, "{:?}", t.end);
        let pinches: Vec<&Mark> = t
            .marks
            .iter()
            .filter(|m| m.kind == MarkKind::Pinch)
            .collect();
        // passed twice, once per lobe
        assert_eq!(pinches.len(), 2, "{:?}", t.marks);
        for m in pinches {
            let z = locate_pinch(&f, t.nodes[m.index].z, 1e-4, 1e-13).unwrap();
            assert!(
                (z[0] - 0.5).abs() <= 1e-10 && (z[1] - 0.5).abs() <= 1e-10,
                "{z:?}"
            );
        }
        // both lobes were traced
        assert!(t.nodes.iter().any(|n| n.z[0] < 0.2) && t.nodes.iter().any(|n| n.z[0] > 0.8));
    }

    #[test]
    fn closely_spaced_boundaries_are_not_confused_for_a_pinch() {
        // zeros of sin(K(X − s(P))) every π/K ≈ 1.8e-3 in X (windows accumulating), with
        // gradients alternating in sign: a predictor error above half the spacing lands on
        // a neighbour (read as a pinch when its gradient points the other way)
        let s = |p: f64| 0.5 + 0.3 * (2.0 * std::f64::consts::PI * p).sin();
        let k = 1700.0;
        let f = move |z: Z| Some((k * (z[1] - s(z[0]))).sin());
        let t = trace(&f, [0.0, 0.5], &TraceOptions::default()).unwrap();
        assert_eq!(
            (t.start.clone(), t.end.clone()),
            (Stop::Edge(Side::PLo), Stop::Edge(Side::PHi))
        );
        assert!(
            !t.marks.iter().any(|m| m.kind == MarkKind::Pinch),
            "{:?}",
            t.marks
        );
        for n in &t.nodes {
            let d = (n.z[1] - s(n.z[0])).abs();
            assert!(d <= 1e-9, "on a neighbour at {:?} ({d:e})", n.z);
        }
    }

    #[test]
    fn a_graph_with_a_turning_point_in_x_is_stepped_round() {
        // X = 0.5 + 0.3 sin(2πP) crosses the square from P = 0 to 1 with two folds in X
        let f = |z: Z| Some(z[1] - 0.5 - 0.3 * (2.0 * std::f64::consts::PI * z[0]).sin());
        let t = trace(&f, [0.5, 0.5], &TraceOptions::default()).unwrap();
        assert_eq!(
            (t.start.clone(), t.end.clone()),
            (Stop::Edge(Side::PLo), Stop::Edge(Side::PHi))
        );
        let folds_x = t.marks.iter().filter(|m| m.kind == MarkKind::FoldX).count();
        assert_eq!(folds_x, 2);
        assert!(t.nodes.windows(2).all(|w| w[1].z[0] > w[0].z[0]));
    }
}

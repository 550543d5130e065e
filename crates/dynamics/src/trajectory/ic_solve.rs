//! The exact solution of an [`IcProblem`] (module docs of [`super`]): each target is a
//! quadratic polynomial in the unknowns, solved by single-unknown quadratics, linear
//! elimination and linear systems in the squares of two unknowns.

use super::ic_problem::{IcError, IcProblem, IcSolution, Sign, Target, Targets, Unknown};
use crate::body::{Body, State};

/// Coefficients of one target along the current unknown directions:
/// `f(x₀ + Σ uₖ eₖ) = c + 2 Σ bₖ uₖ + Σ Qₖₗ uₖ uₗ`.
struct Quadratic {
    c: f64,
    b: Vec<f64>,
    q: Vec<Vec<f64>>,
    /// Which unknowns it depends on.
    dep: Vec<usize>,
}

/// The largest entry of `|K⁻¹|` (scale of the energy form).
fn energy_scale(body: &Body) -> f64 {
    let mut s = 0.0f64;
    for n in 0..6 {
        let mut e = [0.0; 6];
        e[n] = 1.0;
        for v in body.velocities(&e) {
            s = s.max(v.abs());
        }
    }
    s
}

fn form_scale(body: &Body, t: Target) -> f64 {
    match t {
        Target::PDotP => 1.0,
        Target::Energy => 0.5 * energy_scale(body),
        Target::LDotP => 0.5,
    }
}

fn quadratic(body: &Body, t: Target, x0: &State, dirs: &[State]) -> Quadratic {
    let n = dirs.len();
    let c = t.value(body, x0);
    let b: Vec<f64> = dirs.iter().map(|e| t.bilinear(body, e, x0)).collect();
    let q: Vec<Vec<f64>> = dirs
        .iter()
        .map(|e| dirs.iter().map(|f| t.bilinear(body, e, f)).collect())
        .collect();
    let s = form_scale(body, t);
    let tol_q = 1e-13 * s;
    let tol_b = 1e-13 * s * norm(x0);
    let dep = (0..n)
        .filter(|&k| b[k].abs() > tol_b || q[k].iter().any(|v| v.abs() > tol_q))
        .collect();
    Quadratic { c, b, q, dep }
}

/// A number for messages: 12 significant digits, in its shortest form, in scientific
/// notation below `1e-4` and from `1e16` (as the command line's numbers), and `0` for
/// either zero. Rounding to a fixed number of decimals printed `1e-50` as `-0`.
fn fmt_num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{}", v + 0.0);
    }
    let r: f64 = format!("{v:.11e}").parse().unwrap_or(v);
    if (1e-4..1e16).contains(&r.abs()) {
        format!("{r}")
    } else {
        format!("{r:e}")
    }
}

/// Real roots of `a u² + b u + c = 0`; `Ok(None)` if every `u` solves it.
fn quadratic_roots(a: f64, b: f64, c: f64, scale: f64) -> Option<Vec<f64>> {
    let tiny = 1e-300;
    if a.abs() <= 1e-14 * (b.abs() + tiny) || a == 0.0 {
        if b == 0.0 {
            return if c.abs() <= 1e-14 * scale {
                None
            } else {
                Some(vec![])
            };
        }
        return Some(vec![-c / b]);
    }
    let mut disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        if disc >= -1e-13 * (b * b + (4.0 * a * c).abs()) {
            disc = 0.0;
        } else {
            return Some(vec![]);
        }
    }
    let sq = disc.sqrt();
    let qq = -0.5 * (b + if b >= 0.0 { sq } else { -sq });
    if qq == 0.0 {
        return Some(vec![0.0]);
    }
    let (r1, r2) = (qq / a, c / qq);
    if r1 == r2 || sq == 0.0 {
        Some(vec![r1])
    } else {
        Some(vec![r1.min(r2), r1.max(r2)])
    }
}

/// Consistency tolerance of a target value `target` against `value` at scale `scale`.
fn consistent(target: f64, value: f64, scale: f64) -> bool {
    (value - target).abs() <= 1e-10 * (target.abs() + value.abs() + scale)
}

/// `L·P` scale `|P||L|` at `x`.
pub(super) fn lp_scale(x: &State) -> f64 {
    let p = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
    let l = (x[3] * x[3] + x[4] * x[4] + x[5] * x[5]).sqrt();
    p * l
}

fn target_scale(t: Target, x: &State) -> f64 {
    match t {
        Target::LDotP => lp_scale(x),
        _ => 0.0,
    }
}

/// Solves the problem in units where it is of order one (see [`problem_unit`]): `eqs`
/// are the scaled targets and `q_unit` the factor (the unit squared) that turns a scaled
/// quadratic quantity back into the caller's, for the messages.
fn solve_rec(
    body: &Body,
    x0: State,
    dirs: Vec<State>,
    names: Vec<String>,
    eqs: Vec<(Target, f64)>,
    q_unit: f64,
    out: &mut Vec<State>,
) -> Result<(), IcError> {
    let quads: Vec<Quadratic> = eqs
        .iter()
        .map(|(t, _)| quadratic(body, *t, &x0, &dirs))
        .collect();
    let mut live = Vec::new();
    for ((t, v), qd) in eqs.iter().zip(quads) {
        if qd.dep.is_empty() {
            if !consistent(*v, qd.c, target_scale(*t, &x0)) {
                return Err(IcError::Inconsistent {
                    target: *t,
                    value: *v * q_unit,
                    fixed: qd.c * q_unit,
                });
            }
        } else {
            live.push(((*t, *v), qd));
        }
    }
    let n = dirs.len();
    if n == 0 {
        out.push(x0);
        return Ok(());
    }
    if live.len() < n {
        return Err(IcError::Underdetermined {
            unknowns: n,
            targets: live.len(),
            names: names.join(", "),
        });
    }
    if live.len() > n {
        return Err(IcError::Overdetermined {
            unknowns: n,
            targets: live.len(),
            names: live
                .iter()
                .map(|((t, _), _)| t.symbol())
                .collect::<Vec<_>>()
                .join(", "),
        });
    }
    let rest_eqs = |skip: usize| -> Vec<(Target, f64)> {
        live.iter()
            .enumerate()
            .filter(|(i, _)| *i != skip)
            .map(|(_, (e, _))| *e)
            .collect()
    };
    // (1) a target depending on a single unknown: a quadratic in it
    if let Some(i) = live.iter().position(|(_, q)| q.dep.len() == 1) {
        let ((t, v), q) = &live[i];
        let k = q.dep[0];
        let (a, b, c) = (q.q[k][k], 2.0 * q.b[k], q.c - v);
        let roots = quadratic_roots(a, b, c, v.abs() + q.c.abs()).ok_or_else(|| {
            IcError::Underdetermined {
                unknowns: n,
                targets: n - 1,
                names: names.join(", "),
            }
        })?;
        if roots.is_empty() {
            let extreme = q.c - q.b[k] * q.b[k] / a;
            let (word, rel) = if a > 0.0 {
                ("minimum", "<")
            } else {
                ("maximum", ">")
            };
            let extreme = extreme * q_unit;
            return Err(IcError::NoSolution {
                target: *t,
                value: *v * q_unit,
                reason: format!(
                    "varying {}, the given components reach a {word} {t} = {} ({t} {rel} {} is \
                     impossible)",
                    names[k],
                    fmt_num(extreme),
                    fmt_num(extreme),
                ),
            });
        }
        let others = rest_eqs(i);
        let mut dirs2 = dirs.clone();
        let e = dirs2.remove(k);
        let mut names2 = names.clone();
        names2.remove(k);
        for u in roots {
            let mut x = x0;
            for j in 0..6 {
                x[j] += u * e[j];
            }
            solve_rec(
                body,
                x,
                dirs2.clone(),
                names2.clone(),
                others.clone(),
                q_unit,
                out,
            )?;
        }
        return Ok(());
    }
    // (2) a target linear in its unknowns eliminates one of them
    if let Some(i) = live
        .iter()
        .position(|(_, q)| q.q.iter().flatten().all(|v| *v == 0.0))
    {
        let ((_, v), q) = &live[i];
        let ks = *q
            .dep
            .iter()
            .max_by(|&&a, &&b| q.b[a].abs().total_cmp(&q.b[b].abs()))
            .expect("a live target has dependencies");
        let bs = q.b[ks];
        let shift = (v - q.c) / (2.0 * bs);
        let mut x = x0;
        for j in 0..6 {
            x[j] += shift * dirs[ks][j];
        }
        let mut dirs2 = Vec::new();
        let mut names2 = Vec::new();
        for k in 0..n {
            if k != ks {
                let mut e = dirs[k];
                for j in 0..6 {
                    e[j] -= q.b[k] / bs * dirs[ks][j];
                }
                dirs2.push(e);
                names2.push(names[k].clone());
            }
        }
        return solve_rec(body, x, dirs2, names2, rest_eqs(i), q_unit, out);
    }
    // (3) two targets quadratic in the squares of two unknowns only
    if n == 2 {
        let pure =
            |q: &Quadratic| q.b.iter().all(|v| *v == 0.0) && q.q[0][1] == 0.0 && q.q[1][0] == 0.0;
        let ((t1, v1), q1) = &live[0];
        let ((t2, v2), q2) = &live[1];
        if pure(q1) && pure(q2) {
            let det = q1.q[0][0] * q2.q[1][1] - q1.q[1][1] * q2.q[0][0];
            let scale = (q1.q[0][0] * q2.q[1][1]).abs() + (q1.q[1][1] * q2.q[0][0]).abs();
            if det.abs() <= 1e-12 * scale {
                return Err(IcError::Unsupported(format!(
                    "{t1} and {t2} are proportional in {} and {}: they cannot fix both",
                    names[0], names[1]
                )));
            }
            let (r1, r2) = (v1 - q1.c, v2 - q2.c);
            let s1 = (r1 * q2.q[1][1] - r2 * q1.q[1][1]) / det;
            let s2 = (q1.q[0][0] * r2 - q2.q[0][0] * r1) / det;
            let tol = 1e-13 * (v1.abs() + v2.abs() + q1.c.abs() + q2.c.abs());
            let mut roots = Vec::new();
            for (s, name) in [(s1, &names[0]), (s2, &names[1])] {
                if s < -tol {
                    return Err(IcError::NoSolution {
                        target: *t1,
                        value: *v1 * q_unit,
                        reason: format!(
                            "together with {t2} = {} it would need {name}² = {} < 0",
                            fmt_num(*v2 * q_unit),
                            fmt_num(s * q_unit)
                        ),
                    });
                }
                let r = s.max(0.0).sqrt();
                roots.push(if r == 0.0 { vec![0.0] } else { vec![-r, r] });
            }
            for &u1 in &roots[0] {
                for &u2 in &roots[1] {
                    let mut x = x0;
                    for j in 0..6 {
                        x[j] += u1 * dirs[0][j] + u2 * dirs[1][j];
                    }
                    out.push(x);
                }
            }
            return Ok(());
        }
    }
    Err(IcError::Unsupported(format!(
        "the targets couple the unknowns {} in a way that needs a quartic solve; fix one more \
         component",
        names.join(", ")
    )))
}

/// The largest `|v|`.
fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// The Euclidean norm, scaled by the largest component first (no square over- or
/// underflows); NaN if a component is (`max_abs` skips NaN, the quotients keep it).
fn norm(v: &State) -> f64 {
    let m = max_abs(v);
    if m == 0.0 || m.is_infinite() {
        return m;
    }
    m * v.iter().map(|x| (x / m) * (x / m)).sum::<f64>().sqrt()
}

/// The unit of length of the state in which a problem is of order one: the power of two
/// nearest the largest of the fixed components, `√(P·P)`, `√|L·P|` and `√(E/k)` (`k`
/// the largest entry of `K⁻¹`, so that `E = ½ xᵀK⁻¹x` is of order `k|x|²`), 1 if all are
/// zero. Every target is a quadratic form in the state, so dividing the state by the
/// unit and the targets by its square is the same problem; a power of two makes it
/// exact. The solver's tolerances are relative to quantities of order one in these
/// units, and no square over- or underflows for targets anywhere in `[1e-150, 1e150]`
/// (an absolute `1e-300` and the squares of unscaled components broke down below
/// `P·P ≈ 1e-100`).
fn problem_unit(body: &Body, base: &State, targets: &Targets) -> f64 {
    let mut s = max_abs(base);
    let root = |v: Option<f64>| v.map_or(0.0, |v| v.abs().sqrt());
    s = s.max(root(targets.p_dot_p)).max(root(targets.l_dot_p));
    if let Some(e) = targets.energy {
        s = s.max((e.abs() / energy_scale(body)).sqrt());
    }
    if !(s.is_finite() && s > 0.0) {
        return 1.0;
    }
    let k = s.log2().round().clamp(-1000.0, 1000.0) as i32;
    2f64.powi(k)
}

/// Solves an initial-condition problem exactly (see the module docs): every real
/// solution that respects the unknowns' signs, in increasing order of the first
/// unknown's value.
///
/// The caption of the paper's figure zone7fol (dark grey): `P·P = 446.3902`,
/// `E = 85.6795`, `L·P = 0` with `P = (0, P_b < 0, 0)` and `L = (L_a > 0, 0, 0.02)`;
/// the caption prints `P_b = −21.1279`, `L_a = 2.9133`:
///
/// ```
/// use kirchhoff_dynamics::Body;
/// use kirchhoff_dynamics::trajectory::{IcProblem, Sign, Targets, Unknown, solve_ic};
///
/// let body = Body::paper();
/// let problem = IcProblem {
///     base: [0.0, 0.0, 0.0, 0.0, 0.0, 0.02],
///     unknowns: vec![
///         Unknown::component(1, Sign::Negative)?, // P_b
///         Unknown::component(3, Sign::Positive)?, // L_a
///     ],
///     targets: Targets { p_dot_p: Some(446.3902), energy: Some(85.6795), l_dot_p: Some(0.0) },
/// };
/// let sols = solve_ic(&body, &problem)?;
/// assert_eq!(sols.len(), 1);
/// let (p_b, l_a) = (sols[0].values[0], sols[0].values[1]);
/// assert!((p_b - -21.1279).abs() <= 0.5e-4 && (l_a - 2.9133).abs() <= 0.5e-4);
/// let inv = body.invariants(&sols[0].state);
/// assert!((inv.energy - 85.6795).abs() <= 1e-12 * 85.6795);
/// # Ok::<(), kirchhoff_dynamics::trajectory::IcError>(())
/// ```
pub fn solve_ic(body: &Body, problem: &IcProblem) -> Result<Vec<IcSolution>, IcError> {
    let bad = |m: String| Err(IcError::Invalid(m));
    if !problem.base.iter().all(|v| v.is_finite()) {
        return bad(format!(
            "fixed components {:?} are not finite",
            problem.base
        ));
    }
    if problem.unknowns.is_empty() {
        return bad("no unknown: mark at least one component to solve for".into());
    }
    for (t, v) in problem.targets.list() {
        if !v.is_finite() {
            return bad(format!("target {t} = {v} is not finite"));
        }
        match t {
            Target::PDotP if v < 0.0 => {
                return Err(IcError::NoSolution {
                    target: t,
                    value: v,
                    reason: "P·P is never negative".into(),
                });
            }
            Target::Energy if v <= 0.0 => {
                return Err(IcError::NoSolution {
                    target: t,
                    value: v,
                    reason: "the energy is positive for every state but rest".into(),
                });
            }
            _ => {}
        }
    }
    let block = |u: &Unknown| -> Result<usize, IcError> {
        let p = u.direction[..3].iter().any(|v| *v != 0.0);
        let l = u.direction[3..].iter().any(|v| *v != 0.0);
        match (p, l) {
            (true, false) => Ok(0),
            (false, true) => Ok(1),
            _ => Err(IcError::Invalid(format!(
                "unknown {}: its direction must lie in P or in L",
                u.name
            ))),
        }
    };
    let mut base = problem.base;
    for (k, u) in problem.unknowns.iter().enumerate() {
        let n = norm(&u.direction);
        if !(n.is_finite() && n > 0.0) {
            return bad(format!(
                "unknown {}: direction {:?} is zero or not finite",
                u.name, u.direction
            ));
        }
        let bk = block(u)?;
        for other in &problem.unknowns[..k] {
            let same_block = block(other)? == bk;
            if same_block && (u.whole_vector || other.whole_vector) {
                return bad(format!(
                    "unknowns {} and {} overlap (a magnitude unknown of P or L excludes \
                     other unknowns of the same vector)",
                    other.name, u.name
                ));
            }
            let dot: f64 = (0..6).map(|j| u.direction[j] * other.direction[j]).sum();
            if dot.abs() > 1e-12 * n * norm(&other.direction) {
                return bad(format!(
                    "unknowns {} and {} are not along orthogonal directions",
                    other.name, u.name
                ));
            }
        }
        if u.whole_vector {
            // the unknown magnitude replaces the whole vector
            let r = if bk == 0 { 0..3 } else { 3..6 };
            base[r].fill(0.0);
        } else {
            // the fixed part along an unknown is ignored
            let along: f64 = (0..6).map(|j| base[j] * u.direction[j]).sum::<f64>() / (n * n);
            for j in 0..6 {
                base[j] -= along * u.direction[j];
            }
        }
    }
    let dirs: Vec<State> = problem.unknowns.iter().map(|u| u.direction).collect();
    let names: Vec<String> = problem.unknowns.iter().map(|u| u.name.clone()).collect();
    // in units where the problem is of order one (exact: a power of two)
    let unit = problem_unit(body, &base, &problem.targets);
    let q_unit = unit * unit;
    let scaled_base = base.map(|v| v / unit);
    let scaled_eqs: Vec<(Target, f64)> = problem
        .targets
        .list()
        .into_iter()
        .map(|(t, v)| (t, v / q_unit))
        .collect();
    let mut states = Vec::new();
    solve_rec(
        body,
        scaled_base,
        dirs.clone(),
        names,
        scaled_eqs,
        q_unit,
        &mut states,
    )?;
    for x in &mut states {
        *x = x.map(|v| v * unit);
    }
    let value_of = |x: &State, k: usize| -> f64 {
        let e = &dirs[k];
        (0..6).map(|j| (x[j] - base[j]) * e[j]).sum::<f64>() / e.iter().map(|v| v * v).sum::<f64>()
    };
    // deduplicate (double roots), then filter by sign: two states are the same when
    // their P agree to 1e-14 of |P| and their L to 1e-14 of |L| (relative to each
    // vector: an absolute floor merged the roots P_a = ±1e-50 of P·P = 1e-100)
    let mut unique: Vec<State> = Vec::new();
    for x in states {
        let same = |y: &State| {
            [0..3, 3..6].into_iter().all(|r| {
                let s = max_abs(&x[r.clone()]).max(max_abs(&y[r.clone()]));
                r.into_iter().all(|j| (x[j] - y[j]).abs() <= 1e-14 * s)
            })
        };
        if !unique.iter().any(same) {
            unique.push(x);
        }
    }
    let mut kept = unique.clone();
    for (k, u) in problem.unknowns.iter().enumerate() {
        let before = kept.clone();
        kept.retain(|x| {
            let v = value_of(x, k);
            match u.sign {
                Sign::Any => true,
                Sign::Positive => v >= 0.0,
                Sign::Negative => v <= 0.0,
            }
        });
        if kept.is_empty() {
            let roots: Vec<String> = before.iter().map(|x| fmt_num(value_of(x, k))).collect();
            return Err(IcError::SignExcluded {
                unknown: u.name.clone(),
                sign: if u.sign == Sign::Positive {
                    ">= 0"
                } else {
                    "<= 0"
                },
                roots: roots.join(", "),
            });
        }
    }
    let mut sols: Vec<IcSolution> = kept
        .into_iter()
        .map(|x| {
            let inv = body.invariants(&x);
            IcSolution {
                state: x,
                // (+ 0.0: a zero root is printed as 0, not -0)
                values: (0..dirs.len()).map(|k| value_of(&x, k) + 0.0).collect(),
                invariants: inv,
                residuals: problem
                    .targets
                    .list()
                    .into_iter()
                    .map(|(t, v)| (t, t.of(&inv) - v))
                    .collect(),
            }
        })
        .collect();
    sols.sort_by(|a, b| {
        a.values
            .partial_cmp(&b.values)
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    Ok(sols)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::assert_close;
    use crate::trajectory::Targets;

    fn comp(i: usize, s: Sign) -> Unknown {
        Unknown::component(i, s).unwrap()
    }

    #[test]
    fn analytic_ic_zone7_dark_grey() {
        // Figure zone7fol, dark grey: P·P = 446.3902, E = 85.6795, L·P = 0 with
        // P = [0, P_b < 0, 0], L = [L_a > 0, 0, 0.02] gives the printed
        // P = [0, −21.1279, 0], L = [2.9133, 0, 0.02].
        let body = Body::paper();
        let problem = IcProblem {
            base: [0.0, 0.0, 0.0, 0.0, 0.0, 0.02],
            unknowns: vec![comp(1, Sign::Negative), comp(3, Sign::Positive)],
            targets: Targets {
                p_dot_p: Some(446.3902),
                energy: Some(85.6795),
                l_dot_p: Some(0.0),
            },
        };
        let sols = solve_ic(&body, &problem).unwrap();
        assert_eq!(sols.len(), 1);
        let s = &sols[0];
        assert!((s.values[0] - -21.1279).abs() <= 0.5e-4, "{:?}", s.values);
        assert!((s.values[1] - 2.9133).abs() <= 0.5e-4, "{:?}", s.values);
        for (_, r) in &s.residuals {
            assert!(r.abs() <= 1e-12 * 446.0);
        }
        // all four sign combinations without sign constraints
        let mut any = problem.clone();
        any.unknowns = vec![comp(1, Sign::Any), comp(3, Sign::Any)];
        assert_eq!(solve_ic(&body, &any).unwrap().len(), 4);
    }

    #[test]
    fn analytic_ic_elimination_and_squares() {
        let body = Body::paper();
        let t = Targets {
            p_dot_p: Some(4.0),
            energy: Some(1.49),
            l_dot_p: Some(0.0003),
        };
        // L·P linear in (L_a, L_b) eliminates one; E fixes the other.
        let p = IcProblem {
            base: [2.0, 0.0, 0.0001, 0.0, 0.0, 1.0],
            unknowns: vec![comp(3, Sign::Any), comp(4, Sign::Positive)],
            targets: Targets {
                p_dot_p: None,
                energy: Some(1.5),
                ..t
            },
        };
        let sols = solve_ic(&body, &p).unwrap();
        assert_eq!(sols.len(), 1);
        let inv = sols[0].invariants;
        assert_close(inv.energy, 1.5, 1e-14, 0.0);
        assert_close(inv.l_dot_p, 0.0003, 1e-12, 0.0);
        // P·P and E in the squares of (P_a, P_c): four roots
        let p = IcProblem {
            base: [0.0, 0.0, 0.0, 0.0001, 0.0001, 1.0],
            unknowns: vec![comp(0, Sign::Any), comp(2, Sign::Any)],
            targets: Targets { l_dot_p: None, ..t },
        };
        let sols = solve_ic(&body, &p).unwrap();
        assert_eq!(sols.len(), 4);
        for s in &sols {
            assert_close(s.invariants.p_dot_p, 4.0, 1e-14, 0.0);
            assert_close(s.invariants.energy, 1.49, 1e-14, 0.0);
        }
        // magnitude of L along a direction
        let p = IcProblem {
            base: [0.0, 2.0, 0.0, 0.0, 0.0, 0.0],
            unknowns: vec![Unknown::l_magnitude([1.0, 0.0, 1.0])],
            targets: Targets {
                energy: Some(1.0),
                l_dot_p: Some(0.0),
                ..Targets::default()
            },
        };
        let sols = solve_ic(&body, &p).unwrap();
        assert_eq!(sols.len(), 1);
        let x = sols[0].state;
        assert!(x[3] > 0.0 && (x[3] - x[5]).abs() <= 1e-15 * x[3]);
        assert_close(sols[0].invariants.energy, 1.0, 1e-14, 0.0);
        // a magnitude along an axis replaces the whole vector (the fixed L_a = 5 of
        // the base is ignored), and it excludes component unknowns of the same vector
        let mut q = p.clone();
        q.base[3] = 5.0;
        q.unknowns = vec![Unknown::l_magnitude([0.0, 0.0, 2.0])];
        let x = solve_ic(&body, &q).unwrap()[0].state;
        assert!(x[3] == 0.0 && x[4] == 0.0 && x[5] > 0.0);
        q.unknowns.push(Unknown::component(4, Sign::Any).unwrap());
        assert!(matches!(solve_ic(&body, &q), Err(IcError::Invalid(_))));
    }

    #[test]
    fn regress_ic_errors() {
        let body = Body::paper();
        let base = IcProblem {
            base: [0.0, -21.1279, 0.0, 0.0, 0.0, 0.02],
            unknowns: vec![comp(3, Sign::Positive)],
            targets: Targets {
                energy: Some(10.0),
                ..Targets::default()
            },
        };
        // E = 10 is below the energy of the fixed P alone
        let err = solve_ic(&body, &base).unwrap_err();
        assert!(
            matches!(
                err,
                IcError::NoSolution {
                    target: Target::Energy,
                    ..
                }
            ),
            "{err}"
        );
        assert!(err.to_string().contains("minimum E"), "{err}");
        // P·P fixed by the given P and not matching
        let mut p = base.clone();
        p.targets = Targets {
            p_dot_p: Some(446.3902),
            energy: Some(85.6795),
            ..Targets::default()
        };
        let err = solve_ic(&body, &p).unwrap_err();
        assert!(
            matches!(
                err,
                IcError::Inconsistent {
                    target: Target::PDotP,
                    ..
                }
            ),
            "{err}"
        );
        // more unknowns than targets
        let mut p = base.clone();
        p.unknowns.push(comp(4, Sign::Any));
        assert!(matches!(
            solve_ic(&body, &p).unwrap_err(),
            IcError::Underdetermined { .. }
        ));
        // sign excluded: L_a < 0 asked, but with E high enough both signs exist → fine;
        // P_b^2 = -1 impossible
        let p = IcProblem {
            base: [0.0; 6],
            unknowns: vec![comp(1, Sign::Any)],
            targets: Targets {
                p_dot_p: Some(-1.0),
                ..Targets::default()
            },
        };
        assert!(matches!(
            solve_ic(&body, &p).unwrap_err(),
            IcError::NoSolution { .. }
        ));
        // a linear target with the wrong sign
        let p = IcProblem {
            base: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            unknowns: vec![comp(3, Sign::Positive)],
            targets: Targets {
                l_dot_p: Some(-1.0),
                ..Targets::default()
            },
        };
        assert!(matches!(
            solve_ic(&body, &p).unwrap_err(),
            IcError::SignExcluded { .. }
        ));
        let p = IcProblem {
            base: [f64::NAN; 6],
            ..base.clone()
        };
        assert!(matches!(
            solve_ic(&body, &p).unwrap_err(),
            IcError::Invalid(_)
        ));
    }

    #[test]
    fn regress_messages_print_tiny_numbers_issue27() {
        // rounding to 12 decimals printed 1e-50 as "0" and -1e-50 as "-0"
        for (v, shown) in [
            (-1e-50, "-1e-50"),
            (1e-50, "1e-50"),
            (0.0, "0"),
            (-0.0, "0"),
            (2.9133412345678912, "2.91334123457"),
            (-21.12795, "-21.12795"),
            (1.5e200, "1.5e200"),
            (123456789.123456789, "123456789.123"),
        ] {
            assert_eq!(fmt_num(v), shown, "{v:e}");
        }
    }

    #[test]
    fn metamorphic_ic_scaled_by_powers_of_two_is_bitwise_the_same() {
        // the solver works in units where the problem is of order one (a power of two,
        // exact): the problem scaled by 2^k (state 2^k, targets 4^k) gives exactly 2^k
        // times the solution, for P·P from 1e-240 to 1e240
        let body = Body::paper();
        let problem = |s: f64| IcProblem {
            base: [0.0, 0.0, 0.0, 0.0, 0.0, 0.02 * s],
            unknowns: vec![comp(1, Sign::Negative), comp(3, Sign::Positive)],
            targets: Targets {
                p_dot_p: Some(446.3902 * s * s),
                energy: Some(85.6795 * s * s),
                l_dot_p: Some(0.0),
            },
        };
        let one = solve_ic(&body, &problem(1.0)).unwrap();
        for k in (-400..=400).step_by(25) {
            let s = 2f64.powi(k);
            let sols = solve_ic(&body, &problem(s)).unwrap();
            assert_eq!(sols.len(), 1, "2^{k}");
            for j in 0..6 {
                assert_eq!(sols[0].state[j], s * one[0].state[j], "2^{k} [{j}]");
            }
        }
    }

    #[test]
    fn regress_component_index_out_of_range() {
        // Was an assert! (a panic) in Unknown::component.
        for index in [6, 7, usize::MAX] {
            match Unknown::component(index, Sign::Any) {
                Err(IcError::Invalid(msg)) => {
                    assert!(msg.contains(&format!("component index {index}")), "{msg}")
                }
                other => panic!("{index}: {other:?}"),
            }
        }
        let u = Unknown::component(5, Sign::Positive).unwrap();
        assert_eq!((u.name.as_str(), u.direction[5]), ("L_c", 1.0));
    }
}

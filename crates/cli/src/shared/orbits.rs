//! What `orbit` (`find`, `continue`) and `orbits` share: the guess of an orbit
//! (`--preset` or `--p`/`--l`), the orbit crate's errors as messages naming the argument,
//! and the families' tables, JSON and provenance.

use crate::shared::ic::initial_condition;
use crate::usage;
use anyhow::Result;
use kirchhoff_dynamics::{Body, State};
use kirchhoff_floquet::orbit::{DiagramFamily, EventKind, NotSwitched, OrbitError, StopReason};
use kirchhoff_sweep::paper::find_preset;
use kirchhoff_sweep::provenance::{base_metadata, body_json};
use kirchhoff_sweep::schema::push_state_columns;
use kirchhoff_sweep::table::{Column, Table};
use serde_json::json;

/// The guess from `--preset` or `--p`/`--l`, with the preset's id.
pub fn guess_state(
    preset: &Option<String>,
    p: &Option<String>,
    l: &Option<String>,
) -> Result<(State, Option<String>)> {
    match (preset, p, l) {
        (Some(f), _, _) => {
            let p = find_preset(f).map_err(|e| {
                let msg = e.to_string();
                let msg = msg.trim_start_matches("--").trim_start_matches("figure: ");
                usage(format!("--preset: {msg}"))
            })?;
            Ok((p.state(), Some(p.id())))
        }
        (None, Some(p), Some(l)) => Ok((initial_condition(p, l)?, None)),
        (None, Some(_), None) => Err(usage("--l: missing (give --p and --l, or --preset)")),
        (None, None, Some(_)) => Err(usage("--p: missing (give --p and --l, or --preset)")),
        (None, None, None) => Err(usage(
            "--p, --l: give a guess (--p Pa,Pb,Pc --l La,Lb,Lc) or --preset NAME[:LABEL]",
        )),
    }
}

/// Checks an optional number (finite; `> 0` if `positive`), naming `arg`.
pub fn finite(arg: &str, v: Option<f64>, positive: bool) -> Result<Option<f64>> {
    match v {
        Some(x) if !x.is_finite() || (positive && !(x > 0.0)) => Err(usage(format!(
            "{arg}: {x} is not {}",
            if positive {
                "a finite number > 0"
            } else {
                "finite"
            }
        ))),
        v => Ok(v),
    }
}

/// The orbit error as one line naming the argument it is about. Bad input is a usage
/// error (exit code 2): options out of range, a section the guess does not cross or
/// crosses tangentially, a degenerate guess (a rest point). A numerical failure is not
/// bad input (exit code 1): Newton that does not converge, a monodromy that overflows,
/// an integration that fails; the line says where the search started.
pub fn explain(e: OrbitError, guess_arg: &str) -> anyhow::Error {
    match e {
        OrbitError::InvalidInput { name, reason } => {
            usage(format!("--{}: {reason}", name.replace('_', "-")))
        }
        e @ (OrbitError::NoReturn { .. } | OrbitError::NotTransversal(_)) => {
            usage(format!("--section: {e}"))
        }
        e @ OrbitError::Degenerate(_) => usage(format!("{guess_arg}: {e}")),
        e => anyhow::anyhow!("no periodic orbit found (starting from {guess_arg}): {e}"),
    }
}

/// An options error as a usage error naming the flag.
pub fn opts_error(e: OrbitError) -> anyhow::Error {
    match e {
        OrbitError::InvalidInput { name, reason } => {
            usage(format!("--{}: {reason}", name.replace('_', "-")))
        }
        e => anyhow::Error::new(e),
    }
}

/// Checks `--segments` (shooting segments per period).
pub fn check_segments(segments: usize) -> Result<()> {
    if (1..=200).contains(&segments) {
        Ok(())
    } else {
        Err(usage(format!(
            "--segments: {segments} (allowed 1 ≤ segments ≤ 200)"
        )))
    }
}

/// Prints a warning for each family that stopped at a limit.
pub fn warn_limits(families: &[DiagramFamily]) {
    for f in families {
        if let Some(w) = f.limit() {
            eprintln!("warning: {w}");
        }
    }
    // events the tree could not switch at: not located, or for want of depth or budget
    let unlocated = not_switched_events(families, |w| match w {
        NotSwitched::Unlocated(t) => Some(format!(" (test {t:.2e})")),
        _ => None,
    });
    if !unlocated.is_empty() {
        eprintln!(
            "warning: {} event(s) could not be located (the corrector fails next to them) and were not switched at: {}",
            unlocated.len(),
            unlocated.join("; ")
        );
    }
    for (why, what) in [
        (NotSwitched::Depth, "--depth"),
        (NotSwitched::Budget, "--max-families"),
    ] {
        let left = not_switched_events(families, |w| (*w == why).then(String::new));
        if !left.is_empty() {
            eprintln!(
                "warning: the tree stopped at {what}: {} event(s) not switched at (the first: {}); raise {what} to follow them",
                left.len(),
                left[0]
            );
        }
    }
}

/// The events not switched at for which `pick` gives a suffix, as `KIND@R of FAMILY`
/// followed by it.
fn not_switched_events(
    families: &[DiagramFamily],
    pick: impl Fn(&NotSwitched) -> Option<String>,
) -> Vec<String> {
    families
        .iter()
        .flat_map(|f| {
            let events = f
                .result
                .as_ref()
                .map(|x| x.events.as_slice())
                .unwrap_or(&[]);
            f.not_switched
                .iter()
                .filter_map(|(i, w)| {
                    let suffix = pick(w)?;
                    let e = events.get(*i)?;
                    Some(format!(
                        "{}@{:.10} of {}{suffix}",
                        e.kind.as_str(),
                        e.point.r,
                        f.name
                    ))
                })
                .collect::<Vec<_>>()
        })
        .collect()
}

/// The provenance of the orbit tables: the base entries, the output set's, the body and
/// the run's JSON report (`orbits`).
pub fn metadata(
    body: &Body,
    set: &kirchhoff_sweep::output::OutputSet,
    report: &serde_json::Value,
) -> Vec<(String, String)> {
    let mut meta = base_metadata();
    meta.push(set.metadata());
    meta.push(("body".into(), body_json(body).to_string()));
    meta.push(("orbits".into(), report.to_string()));
    meta
}

/// One family as JSON: its name, parent, depth, the events not switched at and its
/// status, and when it was continued its size, ranges of `r` and period, stability
/// classes, end and events.
pub fn family_json(f: &DiagramFamily) -> serde_json::Value {
    match &f.result {
        Err(e) => {
            json!({"family": f.name, "parent": f.parent, "status": "failed", "error": e.to_string()})
        }
        Ok(fam) => {
            let rs = fam.points.iter().map(|p| p.r);
            let ts = fam.points.iter().map(|p| p.period);
            let mm = |it: &mut dyn Iterator<Item = f64>| {
                it.fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| {
                    (a.0.min(v), a.1.max(v))
                })
            };
            let (r0, r1) = mm(&mut rs.into_iter());
            let (t0, t1) = mm(&mut ts.into_iter());
            let mut classes: Vec<&str> = fam
                .points
                .iter()
                .map(|p| p.multipliers.stability.as_str())
                .collect();
            classes.sort_unstable();
            classes.dedup();
            json!({
                "family": f.name,
                "parent": f.parent,
                "depth": f.depth,
                "not_switched": f.not_switched.iter().map(|(i, w)| json!({
                    "event": i,
                    "why": not_switched_str(w),
                })).collect::<Vec<_>>(),
                "status": f.status().as_str(),
                "limit": f.limit(),
                "points": fam.points.len(),
                "l_dot_p_over_p_sqrt_e": fam.c,
                "r_range": [r0, r1],
                "period_range_at_e1": [t0, t1],
                "stability": classes,
                "stop": f.end(),
                "events": fam.events.iter().map(|e| json!({
                    "kind": e.kind.as_str(),
                    "r": e.point.r,
                    "period": e.point.period,
                    "pair_sum": e.point.multipliers.pair_sum,
                    "planar_mode": e.met,
                    "planar_amplitude": e.point.planar.amplitude,
                })).collect::<Vec<_>>(),
            })
        }
    }
}

/// `orbits.parquet`: one row per point of every family, a failure row (status `failed`,
/// the error with its residual in `detail`) for a family that could not start.
pub fn orbits_table(body: &Body, families: &[DiagramFamily]) -> Table {
    let mut fam_col = Vec::new();
    let mut point = Vec::new();
    let mut status = Vec::new();
    let mut detail: Vec<Option<String>> = Vec::new();
    let mut xs = Vec::new();
    let mut f64s: [Vec<f64>; 10] = Default::default();
    let mut stab = Vec::new();
    let (mut parent, mut depth) = (Vec::new(), Vec::new());
    for f in families {
        let rows = f.result.as_ref().map_or(1, |fam| fam.points.len());
        parent.extend(std::iter::repeat_n(f.parent.clone(), rows));
        depth.extend(std::iter::repeat_n(f.depth as i64, rows));
        match &f.result {
            Err(e) => {
                fam_col.push(f.name.clone());
                point.push(-1);
                status.push("failed".to_string());
                detail.push(Some(e.to_string()));
                xs.push([0.0; 6]);
                for c in f64s.iter_mut() {
                    c.push(f64::NAN);
                }
                stab.push(None);
            }
            Ok(fam) => {
                for (k, p) in fam.points.iter().enumerate() {
                    fam_col.push(f.name.clone());
                    point.push(k as i64);
                    status.push("ok".to_string());
                    detail.push(None);
                    xs.push(p.x0);
                    let m = &p.multipliers;
                    for (c, v) in f64s.iter_mut().zip([
                        p.r,
                        p.period,
                        m.pair_sum,
                        m.pair[0][0],
                        m.pair[0][1],
                        m.mu,
                        m.trivial_distance,
                        p.residual,
                        p.closure,
                        p.planar.amplitude,
                    ]) {
                        c.push(v);
                    }
                    stab.push(Some(m.stability.as_str()));
                }
            }
        }
    }
    let opt =
        |v: &Vec<f64>| Column::OptF64(v.iter().map(|x| x.is_finite().then_some(*x)).collect());
    let mut t = Table::default();
    t.push(
        "family",
        "",
        Column::categories(fam_col.iter().map(|s| Some(s.as_str())), false),
    );
    t.push("point", "index (−1: failed)", Column::I64(point));
    t.push(
        "status",
        "",
        Column::categories(status.iter().map(|s| Some(s.as_str())), false),
    );
    t.push("detail", "", Column::OptStr(detail));
    t.push("r", "P·P/E", opt(&f64s[0]));
    t.push("period", "time at E = 1", opt(&f64s[1]));
    push_state_columns(&mut t, body, &xs);
    for (k, (name, unit)) in [
        ("pair_sum", "ℓ + 1/ℓ"),
        ("multiplier_re", ""),
        ("multiplier_im", ""),
        ("mu", "ln|ℓ| per period"),
        ("trivial_distance", "max |λ − 1| of the four trivial"),
        ("residual", "scaled Newton residual"),
        ("closure", "max segment mismatch / max|x0|"),
        ("planar_amplitude", "|(p_j, l_i, l_k)| / max|x0|"),
    ]
    .into_iter()
    .enumerate()
    {
        t.push(name, unit, opt(&f64s[k + 2]));
    }
    t.push("stability", "", Column::categories(stab.into_iter(), true));
    t.push(
        "parent",
        "the family it was switched from",
        Column::categories(parent.iter().map(|p| p.as_deref()), true),
    );
    t.push("depth", "generation (0: planar)", Column::I64(depth));
    t
}

/// `orbit-events.parquet`: one row per located event, and one `stop` row per family with
/// why it stopped (`failed` with the error for a family that could not start).
pub fn events_table(body: &Body, families: &[DiagramFamily]) -> Table {
    let (mut fam_col, mut kind, mut met, mut detail) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut r, mut period, mut pair, mut amp, mut after) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut xs = Vec::new();
    let (mut parent, mut depth, mut child, mut kids, mut skipped) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for f in families {
        // the events, then the stop row (one row for a family that failed)
        let rows = f.result.as_ref().map_or(1, |fam| fam.events.len() + 1);
        parent.extend(std::iter::repeat_n(f.parent.clone(), rows));
        depth.extend(std::iter::repeat_n(f.depth as i64, rows));
        if let Ok(fam) = &f.result {
            for (ei, e) in fam.events.iter().enumerate() {
                let (c, n) = children(families, f, ei);
                child.push(c.map(str::to_string));
                kids.push((e.kind != EventKind::Fold).then_some(n));
                skipped.push(
                    f.not_switched
                        .iter()
                        .find(|(i, _)| *i == ei)
                        .map(|(_, w)| not_switched_str(w)),
                );
            }
        }
        child.push(None);
        kids.push(None);
        skipped.push(None);
        match &f.result {
            Err(e) => {
                fam_col.push(f.name.clone());
                kind.push("failed");
                met.push(None);
                detail.push(Some(e.to_string()));
                for c in [&mut r, &mut period, &mut pair, &mut amp] {
                    c.push(None);
                }
                after.push(None);
                xs.push([0.0; 6]);
            }
            Ok(fam) => {
                for e in &fam.events {
                    fam_col.push(f.name.clone());
                    kind.push(e.kind.as_str());
                    met.push(e.met.clone());
                    detail.push(None);
                    r.push(Some(e.point.r));
                    period.push(Some(e.point.period));
                    pair.push(Some(e.point.multipliers.pair_sum));
                    amp.push(Some(e.point.planar.amplitude));
                    after.push(Some(e.after as i64));
                    xs.push(e.point.x0);
                }
                let last = fam.points.last();
                fam_col.push(f.name.clone());
                kind.push("stop");
                met.push(match &fam.stop {
                    StopReason::MetPlanarMode(m) => Some(m.clone()),
                    _ => None,
                });
                detail.push(f.end());
                r.push(last.map(|p| p.r));
                period.push(last.map(|p| p.period));
                pair.push(last.map(|p| p.multipliers.pair_sum));
                amp.push(last.map(|p| p.planar.amplitude));
                after.push(Some(fam.points.len() as i64 - 1));
                xs.push(last.map_or([0.0; 6], |p| p.x0));
            }
        }
    }
    let mut t = Table::default();
    t.push(
        "family",
        "",
        Column::categories(fam_col.iter().map(|s| Some(s.as_str())), false),
    );
    t.push(
        "kind",
        "",
        Column::categories(kind.into_iter().map(Some), false),
    );
    t.push("planar_mode", "mode met", Column::OptStr(met));
    t.push("r", "P·P/E", Column::OptF64(r));
    t.push("period", "time at E = 1", Column::OptF64(period));
    t.push("pair_sum", "ℓ + 1/ℓ", Column::OptF64(pair));
    t.push("planar_amplitude", "", Column::OptF64(amp));
    t.push("after_point", "index", Column::OptI64(after));
    push_state_columns(&mut t, body, &xs);
    t.push("detail", "", Column::OptStr(detail));
    t.push(
        "parent",
        "the family's parent",
        Column::categories(parent.iter().map(|p| p.as_deref()), true),
    );
    t.push(
        "depth",
        "the family's generation (0: planar)",
        Column::I64(depth),
    );
    t.push(
        "child",
        "the family switched to here",
        Column::OptStr(child),
    );
    t.push(
        "children",
        "families switched to here",
        Column::OptI64(kids),
    );
    t.push(
        "not_switched",
        "reached:F, depth or budget",
        Column::OptStr(skipped),
    );
    t
}

/// `reached:F`, `depth`, `budget`: why an event was not switched at, as in the tables.
fn not_switched_str(w: &NotSwitched) -> String {
    match w {
        NotSwitched::Reached(f) => format!("reached:{f}"),
        NotSwitched::Unlocated(_) => "unlocated".into(),
        NotSwitched::Depth => "depth".into(),
        NotSwitched::Budget => "budget".into(),
        _ => "other".into(),
    }
}

/// The families switched at event `ei` of `f`: the first one's name and how many (two
/// directions at a branch point of a switched family: `NAME` and `NAME:2`).
fn children<'a>(
    families: &'a [DiagramFamily],
    f: &DiagramFamily,
    ei: usize,
) -> (Option<&'a str>, i64) {
    let mut kids = families
        .iter()
        .filter(|g| g.parent.as_deref() == Some(f.name.as_str()) && g.switched_at == Some(ei));
    let first = kids.next().map(|g| g.name.as_str());
    (first, first.map_or(0, |_| 1 + kids.count() as i64))
}

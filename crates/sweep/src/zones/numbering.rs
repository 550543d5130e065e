//! Zones from boundaries: the cuts split `(0, r_max)` into intervals of constant
//! character; narrow ones are fine windows attached to the zone they lie in.

use super::{Boundary, Warning, WindowRule, Zone};
use crate::plan::Plan;
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_floquet::{FloquetOptions, Stability, evaluate};
use rayon::prelude::*;

/// Character of the interval `(lo, hi)`, evaluated at its midpoint `r`: the modes
/// present, the unstable ones, those whose stability is unknown (inside one of the
/// `unknowns` stretches of the mode, or the evaluation at `r` failed: then with a
/// warning), and the width of the narrowest existence range among the modes present
/// (infinite if none).
fn character(
    plan: &Plan,
    body: &Body,
    modes: &[Mode],
    unknowns: &[(Mode, f64, f64)],
    (lo, hi): (f64, f64),
) -> (Character, Vec<Warning>) {
    let r = 0.5 * (lo + hi);
    let mut present = vec![];
    let mut unstable = vec![];
    let mut unknown = vec![];
    let mut warnings = vec![];
    let mut narrowest = f64::INFINITY;
    for &m in modes {
        let (m_lo, m_hi) = m.existence(body);
        if r > m_lo && r < m_hi {
            let name = m.label(body);
            present.push(name);
            narrowest = narrowest.min(m_hi - m_lo);
            // (the stretches' ends are cuts: an interval lies inside a stretch or outside)
            if unknowns.iter().any(|&(u, a, b)| u == m && a < r && r < b) {
                unknown.push(name);
                continue;
            }
            let opts = FloquetOptions::with_rtol(plan.boundary_rtol);
            match evaluate(body, m, r, 1.0, &opts) {
                Ok(res) if res.stability != Stability::Stable => unstable.push(name),
                Ok(_) => {}
                Err(e) => {
                    unknown.push(name);
                    warnings.push(Warning::UnknownStability {
                        mode: name,
                        lo,
                        hi,
                        cause: format!("the evaluation at r = {r} failed: {e}"),
                        hidden: vec![],
                    });
                }
            }
        }
    }
    (
        Character {
            present,
            unstable,
            unknown,
            narrowest,
        },
        warnings,
    )
}

/// What an interval is: the modes present, unstable and of unknown stability, and the
/// narrowest existence range among those present.
#[derive(Clone)]
struct Character {
    present: Vec<&'static str>,
    unstable: Vec<&'static str>,
    unknown: Vec<&'static str>,
    narrowest: f64,
}

/// The zones and windows from the `boundaries` and the `unknowns` stretches `(mode, lo,
/// hi)` (module documentation of [`super`]), with the warnings for intervals whose
/// character could not be evaluated, in order of `r`.
pub(super) fn number_zones(
    plan: &Plan,
    body: &Body,
    modes: &[Mode],
    boundaries: &[Boundary],
    unknowns: &[(Mode, f64, f64)],
    rule: WindowRule,
) -> (Vec<Zone>, Vec<Warning>) {
    let r_max = modes
        .iter()
        .map(|m| m.existence(body).1)
        .fold(0.0f64, f64::max);
    let mut cuts: Vec<f64> = boundaries
        .iter()
        .map(|b| b.r)
        .chain(unknowns.iter().flat_map(|&(_, lo, hi)| [lo, hi]))
        .filter(|r| *r > 0.0 && *r < r_max)
        .collect();
    cuts.push(0.0);
    cuts.push(r_max);
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let intervals: Vec<(f64, f64)> = cuts.windows(2).map(|w| (w[0], w[1])).collect();
    let (chars, warnings): (Vec<Character>, Vec<Vec<Warning>>) = intervals
        .par_iter()
        .map(|&iv| character(plan, body, modes, unknowns, iv))
        .unzip();
    // major intervals merged by character; windows attached to the zone they lie in
    let mut zones: Vec<Zone> = vec![];
    let mut pending_windows: Vec<Zone> = vec![];
    let mut number = 0u32;
    for (k, &(lo, hi)) in intervals.iter().enumerate() {
        let Character {
            present,
            unstable,
            unknown,
            narrowest,
        } = chars[k].clone();
        let z = Zone {
            zone: String::new(),
            number: 0,
            window: hi - lo < rule.threshold(narrowest),
            r_lo: lo,
            r_hi: hi,
            present,
            unstable,
            unknown,
        };
        if z.window {
            pending_windows.push(z);
            continue;
        }
        let same = zones
            .iter()
            .rev()
            .find(|q| !q.window)
            .is_some_and(|q| same_character(q, &z));
        if same {
            let last = zones.iter_mut().rev().find(|q| !q.window).expect("checked");
            last.r_hi = hi;
            let n = last.number;
            for mut w in pending_windows.drain(..) {
                w.number = n;
                zones.push(w);
            }
        } else {
            // windows between two different zones belong to the zone on their left,
            // unless only the zone on the right has the same modes present (then they
            // lie beyond an existence limit, on the right zone's side)
            let left = zones
                .iter()
                .rev()
                .find(|q| !q.window)
                .map(|q| (q.number, q.present.clone()));
            number += 1;
            for mut w in pending_windows.drain(..) {
                w.number = match &left {
                    Some((n, p)) if *p == w.present || w.present != z.present => *n,
                    _ => number,
                };
                zones.push(w);
            }
            zones.push(Zone { number, ..z });
        }
    }
    let last = zones
        .iter()
        .rev()
        .find(|q| !q.window)
        .map_or(1, |q| q.number);
    for mut w in pending_windows.drain(..) {
        w.number = last;
        zones.push(w);
    }
    // a zone covers its fine windows: the numbered zones tile (0, r_max), the windows are
    // sub-intervals inside them
    let extents: Vec<(u32, f64, f64)> = zones.iter().map(|z| (z.number, z.r_lo, z.r_hi)).collect();
    for z in zones.iter_mut().filter(|z| !z.window) {
        for &(n, lo, hi) in &extents {
            if n == z.number {
                z.r_lo = z.r_lo.min(lo);
                z.r_hi = z.r_hi.max(hi);
            }
        }
    }
    // narrow pieces with the character of their own zone are just parts of it
    let majors: Vec<Zone> = zones.iter().filter(|z| !z.window).cloned().collect();
    zones.retain(|w| {
        !w.window
            || majors
                .iter()
                .find(|z| z.number == w.number)
                .is_none_or(|z| !same_character(z, w))
    });
    zones.sort_by(|a, b| a.r_lo.total_cmp(&b.r_lo).then(a.window.cmp(&b.window)));
    // names: "n" for zones, "na", "nb", … for windows in order
    let mut counts = std::collections::HashMap::new();
    for z in &mut zones {
        if z.window {
            let c = counts.entry(z.number).or_insert(0u32);
            z.zone = format!("{}{}", z.number, window_suffix(*c));
            *c += 1;
        } else {
            z.zone = z.number.to_string();
        }
    }
    (zones, warnings.into_iter().flatten().collect())
}

/// Whether two intervals have the same modes present, unstable and unknown.
fn same_character(a: &Zone, b: &Zone) -> bool {
    a.present == b.present && a.unstable == b.unstable && a.unknown == b.unknown
}

/// `a`, `b`, …, `z`, `aa`, `ab`, …
fn window_suffix(mut k: u32) -> String {
    let mut s = String::new();
    loop {
        s.insert(0, (b'a' + (k % 26) as u8) as char);
        if k < 26 {
            break;
        }
        k = k / 26 - 1;
    }
    s
}

//! The zone finder's root finding, batched: every bracket's Brent search advances one
//! step at a time together with the others, and the points they ask for are evaluated in
//! one call of the SIMD lanes ([`evaluate_many`], split across the pool). Batched and
//! one-by-one evaluations are bitwise equal on one machine (the Floquet crate's kernel
//! contract), and [`Brent`] runs the same iterates as [`kirchhoff_dynamics::roots::brent`],
//! so each crossing is bitwise that of [`find_crossing`] on its bracket (tested), at
//! about half the cost of the scalar searches.
//!
//! [`find_crossing`]: kirchhoff_floquet::boundary::find_crossing
//! [`evaluate_many`]: kirchhoff_floquet::evaluate_many

use super::brackets::{Extreme, ExtremeStep};
use crate::progress::{AsCancel, Progress};
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_dynamics::roots::{Brent, BrentStep};
use kirchhoff_floquet::boundary::{Crossing, excess};
use kirchhoff_floquet::{BatchPoint, FloquetError, FloquetOptions, evaluate_many_cancellable};
use rayon::prelude::*;

/// Points per call of the lanes when a batch is split across the pool.
const CHUNK: usize = 8;

/// `Tr C − level` at each `(mode, r, level)` (at `E = 1`), evaluated together: bitwise
/// [`trace_minus`](kirchhoff_floquet::boundary::trace_minus) point by point; the
/// integrations poll `progress` for an interruption ([`AsCancel`]).
pub(super) fn trace_minus_many(
    body: &Body,
    points: &[(Mode, f64, f64)],
    opts: &FloquetOptions,
    progress: &dyn Progress,
) -> Vec<Result<f64, FloquetError>> {
    points
        .par_chunks(CHUNK)
        .flat_map_iter(|c| {
            let batch: Vec<BatchPoint<'_>> = c
                .iter()
                .map(|&(mode, ratio, _)| BatchPoint { body, mode, ratio })
                .collect();
            evaluate_many_cancellable(&batch, 1.0, opts, &AsCancel(progress))
                .into_iter()
                .zip(c)
                .map(|(res, &(_, _, level))| res.map(|r| excess(&r, level)))
        })
        .collect()
}

/// A bracket's search: where it is, and its result once ended.
enum Search {
    Running(Brent),
    Ended(Result<Crossing, FloquetError>),
}

/// The crossings of `Tr C = level` in each bracket `(mode, lo, hi, level)` to `r_tol`
/// (finite, `>= 0`, checked by the caller), in the brackets' order: each is bitwise
/// [`find_crossing`](kirchhoff_floquet::boundary::find_crossing) on its bracket.
/// `progress` advances by one per bracket ended; when it is cancelled the searches
/// still running end as `None`.
pub(super) fn find_crossings(
    body: &Body,
    jobs: &[(Mode, f64, f64, f64)],
    r_tol: f64,
    opts: &FloquetOptions,
    progress: &dyn Progress,
) -> Vec<Option<Result<Crossing, FloquetError>>> {
    // both ends of every bracket, at the tighter tolerance, as find_crossing does
    let ends: Vec<(Mode, f64, f64)> = jobs
        .iter()
        .flat_map(|&(m, lo, hi, level)| [(m, lo, level), (m, hi, level)])
        .collect();
    let f_ends = trace_minus_many(body, &ends, opts, progress);
    let mut searches: Vec<Search> = jobs
        .iter()
        .zip(f_ends.chunks(2))
        .map(|(&(_, lo, hi, level), f)| {
            let (fa, fb) = match (&f[0], &f[1]) {
                (Ok(a), Ok(b)) => (*a, *b),
                (Err(e), _) | (_, Err(e)) => return Search::Ended(Err(e.clone())),
            };
            if fa != 0.0 && fb != 0.0 && fa.signum() == fb.signum() {
                return Search::Ended(Err(FloquetError::NoBracket {
                    level,
                    lo,
                    hi,
                    f_lo: fa,
                    f_hi: fb,
                }));
            }
            Search::Running(Brent::new(lo, fa, hi, fb, r_tol))
        })
        .collect();
    let end = |s: &mut Search, r: Result<Crossing, FloquetError>| {
        *s = Search::Ended(r);
        progress.advance(1);
    };
    for (s, &(_, _, _, level)) in searches.iter_mut().zip(jobs) {
        if let Search::Ended(_) = s {
            progress.advance(1);
        } else if let Search::Running(b) = s
            && let BrentStep::Done(root) = b.step()
        {
            end(s, Ok(Crossing::from_root(root, level)));
        }
    }
    loop {
        if progress.cancelled() {
            break;
        }
        // the point each running search asks for
        let asked: Vec<(usize, (Mode, f64, f64))> = searches
            .iter_mut()
            .zip(jobs)
            .enumerate()
            .filter_map(|(i, (s, &(m, _, _, level)))| match s {
                Search::Running(b) => match b.step() {
                    BrentStep::Evaluate(x) => Some((i, (m, x, level))),
                    BrentStep::Done(_) => unreachable!("ended searches are marked ended"),
                },
                Search::Ended(_) => None,
            })
            .collect();
        if asked.is_empty() {
            break;
        }
        let points: Vec<(Mode, f64, f64)> = asked.iter().map(|a| a.1).collect();
        let values = trace_minus_many(body, &points, opts, progress);
        for ((i, _), v) in asked.into_iter().zip(values) {
            let level = jobs[i].3;
            let s = &mut searches[i];
            let Search::Running(b) = s else {
                unreachable!("asked by a running search")
            };
            match v {
                Err(e) => end(s, Err(e)),
                Ok(fx) => {
                    b.tell(fx);
                    if let BrentStep::Done(root) = b.step() {
                        end(s, Ok(Crossing::from_root(root, level)));
                    }
                }
            }
        }
    }
    searches
        .into_iter()
        .map(|s| match s {
            Search::Ended(r) => Some(r),
            Search::Running(_) => None,
        })
        .collect()
}

/// The extremes of `Tr C` that the `searches` look for (each for its mode), advanced
/// together with their points evaluated in batches (bitwise the searches run one by one
/// with scalar evaluations); `None` where an evaluation failed. Stops early, leaving
/// `None`s, when `progress` is cancelled.
pub(super) fn find_extremes(
    body: &Body,
    mut searches: Vec<(Mode, Extreme)>,
    opts: &FloquetOptions,
    progress: &dyn Progress,
) -> Vec<Option<(f64, f64)>> {
    let mut results: Vec<Option<Option<(f64, f64)>>> = vec![None; searches.len()];
    while !progress.cancelled() {
        let mut asked = vec![];
        for (i, (m, s)) in searches.iter_mut().enumerate() {
            if results[i].is_some() {
                continue;
            }
            match s.step() {
                ExtremeStep::Evaluate(x) => asked.push((i, (*m, x, 0.0))),
                ExtremeStep::Done(r) => results[i] = Some(r),
            }
        }
        if asked.is_empty() {
            break;
        }
        let points: Vec<(Mode, f64, f64)> = asked.iter().map(|a| a.1).collect();
        for ((i, _), v) in asked
            .into_iter()
            .zip(trace_minus_many(body, &points, opts, progress))
        {
            searches[i].1.tell(v.ok());
        }
    }
    results.into_iter().map(Option::flatten).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::Silent;
    use kirchhoff_floquet::boundary::{find_crossing, trace_minus};

    /// Brackets around the paper body's boundaries (from `kirchhoff zones`, README), plus
    /// ones without a sign change and outside a mode's range: the batched searches give
    /// bitwise the crossings, evaluation counts and errors of `find_crossing` one by one.
    #[test]
    fn batched_crossings_are_bitwise_those_of_find_crossing() {
        let body = Body::paper();
        let opts = FloquetOptions::with_rtol(1e-13);
        let mut jobs = vec![];
        for &mode in &Mode::ALL {
            let (lo, hi) = mode.existence(&body);
            if hi <= lo {
                continue;
            }
            // a scan at 1e-10 for sign changes of Tr C − 3 and Tr C + 1
            let n = 150;
            let rs: Vec<f64> = (1..n)
                .map(|k| lo + (hi - lo) * k as f64 / n as f64)
                .collect();
            for level in [3.0, -1.0] {
                let f: Vec<f64> = rs
                    .iter()
                    .map(|&r| {
                        trace_minus(&body, mode, r, level, &FloquetOptions::default())
                            .unwrap_or(f64::NAN)
                    })
                    .collect();
                for k in 1..rs.len() {
                    if f[k - 1].signum() != f[k].signum() || k % 41 == 0 {
                        // (every 17th pair without regard to sign: NoBracket errors too)
                        jobs.push((mode, rs[k - 1], rs[k], level));
                    }
                }
            }
            // beyond the existence range: an evaluation error
            jobs.push((mode, hi + 0.1 * (hi - lo), hi + 0.2 * (hi - lo), 3.0));
        }
        assert!(jobs.len() > 20, "{} jobs", jobs.len());
        let batched = find_crossings(&body, &jobs, 1e-11, &opts, &Silent);
        let mut found = 0;
        for (&(m, lo, hi, level), got) in jobs.iter().zip(&batched) {
            let want = find_crossing(&body, m, level, lo, hi, 1e-11, &opts);
            let got = got.clone().expect("not interrupted");
            match (&want, &got) {
                (Ok(w), Ok(g)) => {
                    found += 1;
                    assert_eq!(w.ratio.to_bits(), g.ratio.to_bits(), "{m:?} [{lo}, {hi}]");
                    assert_eq!(w.bracket.to_bits(), g.bracket.to_bits());
                    assert_eq!(w.evaluations, g.evaluations);
                }
                _ => assert_eq!(want, got, "{m:?} [{lo}, {hi}]"),
            }
        }
        // (a uniform scan finds the 8 interior crossings; the others lie near the ends)
        assert!(found >= 8, "{found} crossings");
        // the side checks
        let sides: Vec<(Mode, f64, f64)> = jobs.iter().map(|&(m, lo, _, l)| (m, lo, l)).collect();
        for (&(m, r, l), got) in sides.iter().zip(trace_minus_many(
            &body,
            &sides,
            &opts,
            &crate::progress::Silent,
        )) {
            let want = trace_minus(&body, m, r, l, &opts);
            match (want, got) {
                (Ok(w), Ok(g)) => assert_eq!(w.to_bits(), g.to_bits()),
                (w, g) => assert_eq!(w, g),
            }
        }
    }

    /// The extremum searches advanced together with batched evaluations end where each
    /// ends run alone on scalar evaluations (bitwise), for maxima and minima, with early
    /// stops at a target and failures (beyond the existence range).
    #[test]
    fn batched_extremes_are_bitwise_those_of_one_search_at_a_time() {
        let body = Body::paper();
        let opts = FloquetOptions::with_rtol(1e-13);
        let mut searches = vec![];
        for &mode in &Mode::ALL {
            let (lo, hi) = mode.existence(&body);
            if hi <= lo {
                continue;
            }
            for k in 0..6 {
                let a = lo + (hi - lo) * (0.05 + 0.15 * k as f64);
                let b = a + 0.1 * (hi - lo);
                for (maximize, target) in [(true, 1e9), (false, -1e9), (true, 0.0), (false, 3.0)] {
                    searches.push((mode, Extreme::new((a, b), maximize, target)));
                }
            }
            searches.push((mode, Extreme::new((hi + 0.1, hi + 0.2), true, 3.0)));
        }
        let one_by_one: Vec<Option<(f64, f64)>> = searches
            .iter()
            .map(|(m, s)| {
                let mut s = s.clone();
                loop {
                    match s.step() {
                        ExtremeStep::Evaluate(x) => {
                            s.tell(trace_minus(&body, *m, x, 0.0, &opts).ok());
                        }
                        ExtremeStep::Done(r) => break r,
                    }
                }
            })
            .collect();
        let batched = find_extremes(&body, searches, &opts, &Silent);
        assert_eq!(batched.len(), one_by_one.len());
        let bits = |r: &Option<(f64, f64)>| r.map(|(x, f)| (x.to_bits(), f.to_bits()));
        for (b, o) in batched.iter().zip(&one_by_one) {
            assert_eq!(bits(b), bits(o));
        }
        assert!(one_by_one.iter().filter(|r| r.is_some()).count() >= 60);
        assert!(one_by_one.iter().any(|r| r.is_none()));
    }
}

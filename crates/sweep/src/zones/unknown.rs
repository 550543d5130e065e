//! Where a mode's stability is unknown: a point that failed (its row's `status = failed`,
//! e.g. the work budget spent) says nothing about the mode there, so it must not count as
//! stable, and it must not hide a boundary either.
//!
//! A run of consecutive failed samples of a mode (in order of `r`) makes the stretch
//! between the nearest evaluated samples on either side (or the end of the mode's
//! existence range where there is none) **unknown** for that mode: nothing is known
//! between those two samples. If `Tr C − 3` or `Tr C + 1` has opposite signs at them, a
//! stability boundary lies inside the stretch and its location is unknown: the stretch is
//! the interval it lies in. The bracket searches run only inside the runs of evaluated
//! samples, so no boundary is claimed inside an unknown stretch. The stretch's ends cut the
//! zones: the zones inside it list the mode in `unknown` (neither stable nor unstable).

use super::Sample;

/// A stretch `(lo, hi)` of `r` where one mode's stability is unknown, with what made it so.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Stretch {
    /// Lower end: the last evaluated sample below the failed ones, or the range's end.
    pub(super) lo: f64,
    /// Upper end: the first evaluated sample above the failed ones, or the range's end.
    pub(super) hi: f64,
    /// How many samples failed in it.
    pub(super) failed: usize,
    /// The levels (3, −1) of `Tr C` whose sign differs at the two ends: a boundary lies
    /// inside, its location unknown.
    pub(super) hidden: Vec<f64>,
}

/// The sign of `Tr C − level` at a sample: `±1`, or `0` when the sample is within its
/// trace uncertainty of the level (marginal) or has no finite trace.
fn side(s: &Sample, level: f64) -> f64 {
    match s.trace {
        Some(t) if (t - level).abs() > s.trace_tol.unwrap_or(0.0) => (t - level).signum(),
        _ => 0.0,
    }
}

/// The runs of consecutive evaluated samples of one mode, `rows` sorted by `r` (failed
/// samples separate the runs and belong to none).
pub(super) fn known_runs<'a>(rows: &'a [&'a Sample]) -> Vec<&'a [&'a Sample]> {
    rows.split(|s| !s.ok).filter(|r| !r.is_empty()).collect()
}

/// The unknown stretches of one mode whose samples `rows` (evaluated and failed; sorted
/// by `r`) lie in its existence range `(lo, hi)`: one per run of consecutive failed
/// samples (module documentation).
pub(super) fn failed_stretches(rows: &[&Sample], (lo, hi): (f64, f64)) -> Vec<Stretch> {
    let mut out = vec![];
    let mut k = 0;
    while k < rows.len() {
        if rows[k].ok {
            k += 1;
            continue;
        }
        let start = k;
        while k < rows.len() && !rows[k].ok {
            k += 1;
        }
        let below = start.checked_sub(1).map(|i| rows[i]);
        let above = rows.get(k).copied();
        let hidden = match (below, above) {
            (Some(a), Some(b)) => [3.0, -1.0]
                .into_iter()
                .filter(|&l| side(a, l) * side(b, l) < 0.0)
                .collect(),
            _ => vec![],
        };
        out.push(Stretch {
            lo: below.map_or(lo, |s| s.ratio),
            hi: above.map_or(hi, |s| s.ratio),
            failed: k - start,
            hidden,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use kirchhoff_dynamics::planar::Mode;

    fn sample(ratio: f64, trace: Option<f64>) -> Sample {
        Sample {
            mode: Mode::ALL[2],
            ratio,
            ok: trace.is_some(),
            trace,
            trace_tol: trace.map(|_| 1e-9),
            lambda: None,
        }
    }

    #[test]
    fn invariant_a_failed_run_is_unknown_between_its_evaluated_neighbours() {
        // stable (Tr C = 1), failed, failed, unstable (Tr C = 5), stable, failed (at the
        // top of the range), and a failed first sample
        let s = [
            sample(0.1, None),
            sample(0.2, Some(1.0)),
            sample(0.3, None),
            sample(0.4, None),
            sample(0.5, Some(5.0)),
            sample(0.6, Some(1.0)),
            sample(0.7, None),
        ];
        let rows: Vec<&Sample> = s.iter().collect();
        let st = failed_stretches(&rows, (0.0, 0.8));
        let ends: Vec<(f64, f64, usize)> = st.iter().map(|s| (s.lo, s.hi, s.failed)).collect();
        assert_eq!(ends, [(0.0, 0.2, 1), (0.2, 0.5, 2), (0.6, 0.8, 1)]);
        // the middle stretch hides the crossing of Tr C = 3 (1 below, 5 above); the
        // stretches at the ends have no evaluated sample beyond them
        assert_eq!(st[1].hidden, [3.0]);
        assert!(st[0].hidden.is_empty() && st[2].hidden.is_empty());
        let runs: Vec<Vec<f64>> = known_runs(&rows)
            .iter()
            .map(|r| r.iter().map(|s| s.ratio).collect())
            .collect();
        assert_eq!(runs, [vec![0.2], vec![0.5, 0.6]]);
    }

    #[test]
    fn invariant_marginal_or_equal_sides_hide_no_boundary() {
        // Tr C = 3 within its uncertainty on one side: marginal, no sign; Tr C < −1 on
        // both sides: no change of −1
        let mut m = sample(0.1, Some(3.0 + 1e-12));
        m.trace_tol = Some(1e-9);
        let s = [m, sample(0.2, None), sample(0.3, Some(5.0))];
        let rows: Vec<&Sample> = s.iter().collect();
        assert!(failed_stretches(&rows, (0.0, 1.0))[0].hidden.is_empty());
        let s = [
            sample(0.1, Some(-2.0)),
            sample(0.2, None),
            sample(0.3, Some(-3.0)),
        ];
        let rows: Vec<&Sample> = s.iter().collect();
        let st = failed_stretches(&rows, (0.0, 1.0));
        assert_eq!((st[0].lo, st[0].hi), (0.1, 0.3));
        assert!(st[0].hidden.is_empty());
        // and nothing failed, nothing unknown
        let s = [sample(0.1, Some(1.0)), sample(0.3, Some(5.0))];
        let rows: Vec<&Sample> = s.iter().collect();
        assert!(failed_stretches(&rows, (0.0, 1.0)).is_empty());
        assert_eq!(known_runs(&rows).len(), 1);
    }
}

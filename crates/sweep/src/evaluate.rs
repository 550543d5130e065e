//! Evaluation of plan points in parallel (rayon, input order kept): the rows of the
//! stability table.

use crate::error::SweepError;
use crate::plan::{BodyPoint, Plan, Point};
use crate::progress::{AsCancel, Progress};
use kirchhoff_dynamics::Ellipsoid;
use kirchhoff_dynamics::ode::{Cancel, Never};
use kirchhoff_dynamics::planar::{Family, Mode};
use kirchhoff_floquet::{
    BatchPoint, FloquetError, FloquetOptions, FloquetResult, Stability, evaluate,
    evaluate_many_cancellable,
};
use rayon::prelude::*;

/// What became of a point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RowStatus {
    /// Evaluated.
    Ok,
    /// The mode does not exist at this ratio.
    Absent,
    /// The evaluation failed (the row's `error` says why).
    Failed,
}

impl RowStatus {
    /// `ok`, `absent` or `failed`, as the tables write it.
    pub fn as_str(&self) -> &'static str {
        match self {
            RowStatus::Ok => "ok",
            RowStatus::Absent => "absent",
            RowStatus::Failed => "failed",
        }
    }
}

/// The body of a row, as the tables write it (`a, b, c, rho_s, rho_f` and
/// `m_a … i_c`): a row carries its body, so a sweep over a body grid needs no join.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RowBody {
    /// The ellipsoid, as the spec gives it (`None` for a body given by its tensors).
    pub ellipsoid: Option<Ellipsoid>,
    /// Diagonal of `M`.
    pub m: [f64; 3],
    /// Diagonal of `I`.
    pub i: [f64; 3],
}

impl RowBody {
    /// The columns of the plan's body `b`.
    pub fn of(b: &BodyPoint) -> Self {
        RowBody {
            ellipsoid: b.ellipsoid,
            m: b.body.m_diag(),
            i: b.body.i_diag(),
        }
    }
}

/// One evaluated point: a row of `stability.parquet`.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Input order.
    pub index: usize,
    /// Body grid index.
    pub body_index: usize,
    /// The body's parameters.
    pub body: RowBody,
    /// The mode.
    pub mode: Mode,
    /// Its name for this body (`T_a` … `F_ac`).
    pub mode_name: &'static str,
    /// Tumble or flutter.
    pub family: Family,
    /// `r = P·P/E`.
    pub ratio: f64,
    /// `r / M_s` (ellipsoids only).
    pub ratio_over_ms: Option<f64>,
    /// `E`.
    pub energy: f64,
    /// Modulus `k`.
    pub k: Option<f64>,
    /// Period `τ`.
    pub period: Option<f64>,
    /// `Tr C` (`None` beyond the f64 range; see `log10_abs_trace`).
    pub trace: Option<f64>,
    /// `log10 |Tr C|`, finite even when `Tr C` overflows.
    pub log10_abs_trace: Option<f64>,
    /// `μ = ln|ℓ|`.
    pub mu: Option<f64>,
    /// `λ = μ/τ`.
    pub lambda: Option<f64>,
    /// The classification.
    pub stability: Option<Stability>,
    /// Uncertainty of `Tr C` (within it of 3 or −1 counts as marginal: stable; `None`
    /// beyond the f64 range).
    pub trace_tol: Option<f64>,
    /// `|det C − 1|`.
    pub det_residual: Option<f64>,
    /// Drift of the linear first integral.
    pub first_integral_drift: Option<f64>,
    /// Base-orbit error against the closed form.
    pub closure_error: Option<f64>,
    /// Accepted steps.
    pub steps: Option<i64>,
    /// Evaluated, absent (the mode does not exist at this ratio) or failed.
    pub status: RowStatus,
    /// The error of a failed point.
    pub error: Option<String>,
}

/// Evaluates one point; never fails (a failure is a row with `status = failed`).
pub fn evaluate_point(plan: &Plan, p: &Point, rtol: f64) -> Row {
    let mut row = skeleton(plan, p);
    if row.status == RowStatus::Ok {
        let b = &plan.bodies[p.body];
        fill(
            &mut row,
            evaluate(
                &b.body,
                p.mode,
                p.ratio,
                plan.energy,
                &FloquetOptions::with_rtol(rtol),
            ),
        );
    }
    row
}

/// Evaluates points together in SIMD lanes ([`kirchhoff_floquet::evaluate_many`]: the
/// same numbers as [`evaluate_point`], bitwise).
pub fn evaluate_points(plan: &Plan, points: &[Point], rtol: f64) -> Vec<Row> {
    let mut rows: Vec<Row> = points.iter().map(|p| skeleton(plan, p)).collect();
    fill_rows(plan, points, rtol, &mut rows, &Never);
    rows
}

/// Evaluates `points` into their skeleton rows, all in one
/// [`evaluate_many_cancellable`] (the lanes take points of any body and mode), whose
/// integrations poll `cancel`.
fn fill_rows(plan: &Plan, points: &[Point], rtol: f64, rows: &mut [Row], cancel: &dyn Cancel) {
    let opts = FloquetOptions::with_rtol(rtol);
    let (idx, batch): (Vec<usize>, Vec<BatchPoint<'_>>) = points
        .iter()
        .enumerate()
        .filter(|(i, _)| rows[*i].status == RowStatus::Ok)
        .map(|(i, p)| {
            let point = BatchPoint {
                body: &plan.bodies[p.body].body,
                mode: p.mode,
                ratio: p.ratio,
            };
            (i, point)
        })
        .unzip();
    let results = evaluate_many_cancellable(&batch, plan.energy, &opts, cancel);
    for (i, res) in idx.into_iter().zip(results) {
        fill(&mut rows[i], res);
    }
}

/// The row of a point before evaluation: `absent` where the mode does not exist.
fn skeleton(plan: &Plan, p: &Point) -> Row {
    let b = &plan.bodies[p.body];
    let body = &b.body;
    let ms = body.solid_mass();
    let (lo, hi) = p.mode.existence(body);
    Row {
        index: p.index,
        body_index: b.index,
        body: RowBody::of(b),
        mode: p.mode,
        mode_name: p.mode.label(body),
        family: p.mode.family,
        ratio: p.ratio,
        ratio_over_ms: ms.map(|m| p.ratio / m),
        energy: plan.energy,
        k: None,
        period: None,
        trace: None,
        log10_abs_trace: None,
        mu: None,
        lambda: None,
        stability: None,
        trace_tol: None,
        det_residual: None,
        first_integral_drift: None,
        closure_error: None,
        steps: None,
        status: if p.ratio > lo && p.ratio < hi {
            RowStatus::Ok
        } else {
            RowStatus::Absent
        },
        error: None,
    }
}

/// Fills a row from its evaluation: every number finite (`Tr C` and its tolerance
/// beyond the f64 range as `None`, `log10_abs_trace` carrying the size), or the row
/// failed with the reason (schema.rs: finite or flagged).
fn fill(row: &mut Row, res: Result<FloquetResult, FloquetError>) {
    match res {
        Ok(res) => {
            let tr_n: f64 = (0..3).map(|n| res.monodromy[n][n]).sum();
            let log10_abs_trace = tr_n.abs().log10() + res.log_scale / std::f64::consts::LN_10;
            let required = [
                ("k", res.orbit.k()),
                ("period", res.orbit.period),
                ("log10_abs_trace", log10_abs_trace),
                ("mu", res.mu),
                ("lambda", res.lambda),
                ("det_residual", res.det_residual),
                ("first_integral_drift", res.first_integral_drift),
                ("closure_error", res.closure_error),
            ];
            if let Some((name, v)) = required.iter().find(|(_, v)| !v.is_finite()) {
                row.status = RowStatus::Failed;
                row.error = Some(format!(
                    "the evaluation gave {name} = {v}, not a finite number (Tr C = {:e})",
                    res.trace
                ));
                return;
            }
            let finite = |v: f64| Some(v).filter(|v| v.is_finite());
            row.k = Some(res.orbit.k());
            row.period = Some(res.orbit.period);
            row.trace = finite(res.trace);
            row.log10_abs_trace = Some(log10_abs_trace);
            row.mu = Some(res.mu);
            row.lambda = Some(res.lambda);
            row.stability = Some(res.stability);
            row.trace_tol = finite(res.trace_tolerance);
            row.det_residual = Some(res.det_residual);
            row.first_integral_drift = Some(res.first_integral_drift);
            row.closure_error = Some(res.closure_error);
            row.steps = Some(res.stats.accepted as i64);
        }
        Err(e) => {
            row.status = RowStatus::Failed;
            row.error = Some(format!("{e:#}"));
        }
    }
}

/// Evaluates points in parallel, results in input order, reporting each finished chunk
/// to `progress` (as one phase `what`).
pub fn evaluate_all(
    plan: &Plan,
    points: &[Point],
    rtol: f64,
    what: &str,
    progress: &dyn Progress,
) -> Vec<Row> {
    progress.begin(points.len() as u64, what);
    let rows = evaluate_in_phase(plan, points, rtol, progress);
    progress.end();
    rows
}

/// Evaluates points in parallel, results in input order, advancing `progress` by each
/// finished chunk (inside a phase the caller began).
pub fn evaluate_in_phase(
    plan: &Plan,
    points: &[Point],
    rtol: f64,
    progress: &dyn Progress,
) -> Vec<Row> {
    // Chunks of consecutive points (each chunk fills the SIMD lanes), many more chunks
    // than threads so that rayon can balance cheap and costly stretches.
    let chunk = (points.len() / (64 * rayon::current_num_threads().max(1))).clamp(8, 256);
    // (rows made in place and filled in place: no copies of the table)
    let mut rows: Vec<Row> = points.par_iter().map(|p| skeleton(plan, p)).collect();
    rows.par_chunks_mut(chunk)
        .zip(points.par_chunks(chunk))
        .for_each(|(r, c)| {
            if progress.cancelled() {
                return;
            }
            // (the integrations poll the interruption too: a point stops within a few
            // hundred steps, its row and the chunk's discarded by the caller)
            fill_rows(plan, c, rtol, r, &AsCancel(progress));
            progress.advance(c.len() as u64);
        });
    rows
}

/// Points per batch: memory stays flat as the grid grows, and batch n is written while
/// batch n + 1 is computed.
pub const BATCH: usize = 8_192;

/// Evaluates the points of `chunks` batch by batch on the current pool (inside a phase
/// the caller began) and hands each batch's rows, in order, to `consume`, which runs as
/// work items of the same pool while the next batch is evaluated (`rayon::join`): no
/// thread beside the workers competes with them for the cores, whichever part finishes
/// first helps with the other, and at most two batches are alive (the one consumed, the
/// one computed), so memory stays flat. A batch cut short by an interruption is not
/// consumed ([`SweepError::Interrupted`]); the first error of `consume` stops the run.
pub fn evaluate_batches(
    plan: &Plan,
    chunks: impl Iterator<Item = Vec<Point>>,
    progress: &dyn Progress,
    mut consume: impl FnMut(Vec<Row>) -> Result<(), SweepError> + Send,
) -> Result<(), SweepError> {
    let mut pending: Option<Vec<Row>> = None;
    for chunk in chunks {
        if chunk.is_empty() {
            continue;
        }
        let previous = pending.take();
        let (consumed, rows) = rayon::join(
            || previous.map_or(Ok(()), &mut consume),
            || evaluate_in_phase(plan, &chunk, plan.rtol, progress),
        );
        consumed?;
        if progress.cancelled() {
            return Err(SweepError::Interrupted);
        }
        pending = Some(rows);
    }
    pending.map_or(Ok(()), consume)
}

/// Runs `f` on a rayon pool of `threads` threads (0 = all cores).
pub fn with_threads<T: Send>(
    threads: usize,
    f: impl FnOnce() -> T + Send,
) -> Result<T, SweepError> {
    check_threads(threads)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    Ok(pool.install(f))
}

/// The thread count must be 0 (all cores) or at most 4096; the error is the argument
/// `threads`.
pub fn check_threads(threads: usize) -> Result<(), SweepError> {
    if threads > 4096 {
        return Err(crate::error::argument(
            "threads",
            format!("{threads}: allowed 0 (all cores) ..= 4096"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::SpecFile;
    use std::path::Path;

    #[test]
    fn regress_a_spent_work_budget_is_a_failed_row_with_its_reason() {
        // The extreme tensor body of issue 11 (the row said only "integration failed",
        // after minutes): a failed row whose error says that the budget is spent, how
        // many steps, and how far the point got. (A small budget keeps the test fast.)
        let text = r#"
            modes = ["T_c"]
            [body]
            m = [1, 1.0000001, 1e6]
            i = [1e-6, 1, 1e6]
            [ratio]
            values = [1.0]
        "#;
        let spec = SpecFile::parse(Path::new("extreme.toml"), text.to_string()).unwrap();
        let plan = Plan::from_spec(&spec, None).unwrap();
        let p = &plan.points()[0];
        let mut row = skeleton(&plan, p);
        assert_eq!(row.status, RowStatus::Ok);
        let opts = FloquetOptions {
            max_steps: 3000,
            ..FloquetOptions::with_rtol(1e-10)
        };
        let b = &plan.bodies[p.body].body;
        fill(&mut row, evaluate(b, p.mode, p.ratio, plan.energy, &opts));
        assert_eq!(row.status, RowStatus::Failed);
        let error = row.error.unwrap();
        assert!(
            error.starts_with("work budget spent at r = 1, E = 1: 3000 steps"),
            "{error}"
        );
        assert!(error.contains("t = ") && error.contains("h = "), "{error}");
        assert_eq!((row.trace, row.steps, row.stability), (None, None, None));
    }

    #[test]
    fn batched_rows_equal_single_rows() {
        // two bodies (a grid over c), all modes, ratios over the whole axis (absent
        // points in between), log-spaced to the ends of every range
        let text = r#"
            name = "batch-check"
            energy = 2.5
            modes = "all"
            [body]
            a = 3.0
            b = 2.0
            c = { values = [1.0, 1.2] }
            [ratio]
            existence = 23
            end_points = 6
        "#;
        let spec = SpecFile::parse(Path::new("batch.toml"), text.to_string()).unwrap();
        let plan = Plan::from_spec(&spec, None).unwrap();
        let points = plan.points();
        assert!(points.len() > 300);
        let batched = evaluate_points(&plan, &points, 1e-10);
        let parallel = evaluate_in_phase(&plan, &points, 1e-10, &crate::progress::Silent);
        for (p, (b, q)) in points.iter().zip(batched.iter().zip(&parallel)) {
            let single = evaluate_point(&plan, p, 1e-10);
            assert_eq!(format!("{b:?}"), format!("{single:?}"));
            assert_eq!(format!("{q:?}"), format!("{single:?}"));
        }
    }
}

//! The zone finder streams its sweep: rows go to a sink batch by batch
//! (`zone_map_streaming`), the zone finder keeping one small sample per point. On a grid
//! of several batches the rows handed over are exactly those of evaluating every point
//! at once (same order, bitwise), and the zone map is that of the samples.

use kirchhoff_sweep::evaluate::{Row, evaluate_all};
use kirchhoff_sweep::pipeline::BATCH;
use kirchhoff_sweep::plan::Plan;
use kirchhoff_sweep::progress::Silent;
use kirchhoff_sweep::spec::SpecFile;
use kirchhoff_sweep::zones::{Sample, window_rule, zone_map_streaming};
use std::path::Path;

/// The paper's zone spec at a finer interior sampling: 6 modes × (2 200 + 2 × 400) points,
/// two batches and a part.
fn spec() -> SpecFile {
    let text = "name = \"t\"\nmodes = \"all\"\n[body]\na = 1.0\nb = 0.8\nc = 0.6\n\
                rho_s = 1.0\nrho_f = 1.0\n[ratio]\nexistence = 2200\nend_points = 400\n\
                end_min = 1e-10\n[tolerances]\nrtol = 1e-10\nboundary_rtol = 1e-13\n\
                boundary_r_tol = 1e-11\n";
    SpecFile::parse(Path::new("t.toml"), text.into()).unwrap()
}

/// A row's numbers as bits (NaN-safe equality).
fn bits(r: &Row) -> Vec<Option<u64>> {
    [
        r.ratio.into(),
        r.trace,
        r.trace_tol,
        r.lambda,
        r.mu,
        r.period,
        r.k,
    ]
    .iter()
    .map(|x: &Option<f64>| x.map(f64::to_bits))
    .collect()
}

#[test]
fn streamed_rows_are_the_rows_of_one_call_and_the_map_is_unchanged() {
    let s = spec();
    let plan = Plan::from_spec(&s, None).unwrap();
    let n = plan.point_count();
    assert!(n > 2 * BATCH, "{n} points: the test needs several batches");
    let mut batches: Vec<usize> = vec![];
    let mut streamed: Vec<Row> = vec![];
    let map = zone_map_streaming(&plan, window_rule(&s).unwrap(), &Silent, |rows| {
        batches.push(rows.len());
        streamed.extend(rows);
        Ok(())
    })
    .unwrap();
    assert_eq!(batches.len(), n.div_ceil(BATCH));
    assert!(batches[..batches.len() - 1].iter().all(|&b| b == BATCH));
    let all = evaluate_all(&plan, &plan.points(), plan.rtol, "sweep", &Silent);
    assert_eq!(streamed.len(), all.len());
    for (a, b) in streamed.iter().zip(&all) {
        assert_eq!((a.index, a.mode, a.status), (b.index, b.mode, b.status));
        assert_eq!(bits(a), bits(b), "row {}", a.index);
    }
    let samples: Vec<Sample> = all.iter().map(Sample::from).collect();
    assert_eq!(map.samples, samples);
    // the paper's eleven zones (and its eight windows at this sampling too)
    assert_eq!(map.zones.iter().filter(|z| !z.window).count(), 11);
}

#[test]
fn an_error_of_the_sink_stops_the_map() {
    let s = spec();
    let plan = Plan::from_spec(&s, None).unwrap();
    let mut calls = 0;
    let e = zone_map_streaming(&plan, window_rule(&s).unwrap(), &Silent, |_| {
        calls += 1;
        Err(kirchhoff_sweep::SweepError::Internal("disk full".into()))
    })
    .unwrap_err();
    assert_eq!(calls, 1);
    assert!(e.to_string().contains("disk full"), "{e}");
}

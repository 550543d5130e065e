//! Test helpers shared by the workspace's tests (not part of the API).

/// Asserts `|actual − expected| ≤ atol + rtol·|expected|`.
#[track_caller]
pub fn assert_close(actual: f64, expected: f64, rtol: f64, atol: f64) {
    let tol = atol + rtol * expected.abs();
    assert!(
        (actual - expected).abs() <= tol,
        "actual {actual:e} vs expected {expected:e}: |diff| = {:e} > tol {tol:e}",
        (actual - expected).abs()
    );
}

//! Shared helpers of the cross-crate tests.
#![allow(dead_code)]

/// Asserts `|actual − expected| ≤ atol + rtol·|expected|` (the one helper of the
/// workspace, in the dynamics crate).
pub use kirchhoff_dynamics::testutil::assert_close;

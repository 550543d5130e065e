//! The sizes a run can honour: every result the tool holds in memory before writing it
//! (a sampled trajectory, the samples of a zone map, an ensemble, a pure-mode range) is
//! checked against [`MEMORY_BUDGET`] up front, so an input that is too large is refused
//! with the memory it would need instead of aborting in an allocation.
//!
//! The bytes per row are the peak resident memory of a run divided by its rows,
//! measured on runs of 10⁶–10⁷ rows (Linux, glibc, release build) and rounded up: they
//! cover the computed values, the table built from them, its Arrow copy and the Parquet
//! encoder's buffers. With the budget of 3 GiB, the largest allowed run peaks below
//! 3 GiB of resident memory and fits a 4 GiB address-space limit (`ulimit -v`) with
//! the binary, thread stacks and allocator arenas. Streamed outputs (`kirchhoff sweep`
//! writes its table batch by batch) need no such limit.

use crate::error::Num;

/// The memory one run may plan to hold: 3 GiB.
pub const MEMORY_BUDGET: u64 = 3 << 30;

/// Bytes per sample of a trajectory (`integrate`, `trajectory`): time,
/// state, invariants and the table (measured ≈ 290).
pub const SAMPLE_BYTES: u64 = 320;

/// Bytes per sample of a trajectory with the body frame (quaternion and position
/// columns too; measured ≈ 575).
pub const BODY_FRAME_SAMPLE_BYTES: u64 = 640;

/// Bytes per sample of an ensemble member (its samples are kept for the table and the
/// overlay figure; measured ≈ 700).
pub const ENSEMBLE_SAMPLE_BYTES: u64 = 768;

/// Bytes per point of a zone map (the rows are streamed to the table; one 64-byte
/// `zones::Sample` per point is kept for the boundary search and the figure; measured
/// ≈ 90 between 0.72 and 3.0 million points, 108 and 314 MB peak).
pub const ZONE_POINT_BYTES: u64 = 128;

/// Bytes per row of a pure-mode range (eigenvalues of both forms; measured ≈ 470).
pub const PURE_ROW_BYTES: u64 = 512;

/// The most rows of `bytes_per_row` bytes the budget allows.
pub const fn max_rows(bytes_per_row: u64) -> u64 {
    MEMORY_BUDGET / bytes_per_row
}

/// Refuses `rows` rows of `bytes_per_row` bytes beyond the budget: the message says
/// what they would need and how many are allowed, e.g. `30000000 samples need ~9.6 GB
/// of memory; at most 10066329 are allowed`. `what` names the rows (`samples`).
pub fn check_rows(rows: u64, bytes_per_row: u64, what: &str) -> Result<(), String> {
    let max = max_rows(bytes_per_row);
    if rows <= max {
        return Ok(());
    }
    let gb = rows as f64 * bytes_per_row as f64 / 1e9;
    Err(format!(
        "{rows} {what} need ~{} GB of memory; at most {max} are allowed",
        Num((gb * 10.0).ceil() / 10.0)
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refusals_say_what_is_needed() {
        assert_eq!(
            check_rows(max_rows(SAMPLE_BYTES), SAMPLE_BYTES, "samples"),
            Ok(())
        );
        assert_eq!(
            check_rows(30_000_000, SAMPLE_BYTES, "samples").unwrap_err(),
            "30000000 samples need ~9.6 GB of memory; at most 10066329 are allowed"
        );
        assert!(check_rows(u64::MAX, ZONE_POINT_BYTES, "points").is_err());
    }
}

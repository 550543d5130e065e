//! The atlas in memory (what the Python module returns): the same bodies, computed in
//! the same fixed blocks and order as [`super::run::run_atlas_range`] (which shares the
//! block loop, [`for_each_block`]), each block's tables handed to the caller instead of a
//! Parquet file; and the boundary curves of the families that ask for them, traced as
//! `kirchhoff atlas` traces them. The tables are those of the command line's files,
//! block for block, so their numbers are the same bitwise.

use super::bodies::AtlasPlan;
use super::curves::family_curves;
use super::run::{AtlasSummary, BLOCK, compute_body};
use super::tables::{BodyOutcome, atlas_bodies_table, atlas_boundaries_table, atlas_zones_table};
use crate::continuation::FamilyCurves;
use crate::error::{Result, SweepError};
use crate::progress::Progress;
use crate::table::Table;
use rayon::prelude::*;
use std::ops::Range;

/// Computes the bodies with indices in `range` in blocks of [`BLOCK`] (each block in
/// parallel on the current thread pool) and hands every block, its bodies in index
/// order, to `emit`, which returns `false` to stop the run early (with `Ok`: the caller
/// knows why it stopped). Progress is one phase `bodies`; an interruption between or
/// inside blocks ends the run with [`SweepError::Interrupted`] and no further block.
pub fn for_each_block(
    plan: &AtlasPlan,
    range: Range<usize>,
    progress: &dyn Progress,
    mut emit: impl FnMut(Vec<BodyOutcome>) -> bool,
) -> Result<()> {
    progress.begin(range.len() as u64, "bodies");
    let mut result = Ok(());
    let indices: Vec<usize> = range.collect();
    for block in indices.chunks(BLOCK) {
        let out: Result<Vec<BodyOutcome>> = block
            .par_iter()
            .map(|&i| {
                let o = compute_body(plan, i, progress);
                progress.advance(1);
                o
            })
            .collect();
        match out {
            Ok(out) if !progress.cancelled() => {
                if !emit(out) {
                    break;
                }
            }
            Ok(_) => {
                result = Err(SweepError::Interrupted);
                break;
            }
            Err(e) => {
                result = Err(e);
                break;
            }
        }
    }
    progress.end();
    result
}

/// The three per-body tables of a block of bodies, in the order of the atlas's files:
/// `atlas-bodies`, `atlas-zones`, `atlas-boundaries` (for no bodies: the columns, no
/// rows).
pub fn block_tables(out: &[BodyOutcome]) -> [Table; 3] {
    [
        atlas_bodies_table(out),
        atlas_zones_table(out),
        atlas_boundaries_table(out),
    ]
}

/// Computes the bodies with indices in `range` on the current thread pool, as
/// [`super::run::run_atlas_range`] does, and gives each block's [`block_tables`] to
/// `each` (in block order; its error stops the run and is returned) instead of writing
/// them. Returns what the run found beside the tables.
pub fn atlas_blocks(
    plan: &AtlasPlan,
    range: Range<usize>,
    progress: &dyn Progress,
    mut each: impl FnMut([Table; 3]) -> Result<()>,
) -> Result<AtlasSummary> {
    let mut summary = AtlasSummary::default();
    let mut failed = Ok(());
    for_each_block(plan, range, progress, |out| {
        summary.add(&out);
        match each(block_tables(&out)) {
            Ok(()) => true,
            Err(e) => {
                failed = Err(e);
                false
            }
        }
    })?;
    failed.map(|()| summary)
}

/// The boundary curves of every family with `curves = true`, in the spec's order, one
/// family at a time on the current pool (the continuation fans its own work across it):
/// what `kirchhoff atlas` traces after the bodies, for
/// [`super::curves::curves_table`] and [`super::curves::events_table`].
pub fn atlas_curves(
    plan: &AtlasPlan,
    progress: &dyn Progress,
) -> Result<Vec<(String, FamilyCurves)>> {
    plan.families
        .iter()
        .filter(|f| f.curves)
        .map(|f| Ok((f.name.clone(), family_curves(plan, f, progress)?)))
        .collect()
}

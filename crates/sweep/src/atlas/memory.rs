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

/// Blocks computed in one parallel pass: the pool works through the bodies of this many
/// blocks together, so that a slow body (a needle, near-separatrix windows) delays one
/// pass of 256 bodies, not every block of 32 (the blocks stay the unit of order, output
/// and sharding).
const BLOCKS_PER_PASS: usize = 8;

/// Computes the bodies with indices in `range` in blocks of [`BLOCK`] (several blocks in
/// one parallel pass on the current thread pool) and hands every block, its bodies in
/// index order, to `emit`, which returns `false` to stop the run early (with `Ok`: the
/// caller knows why it stopped). Progress is one phase `bodies`; an interruption between
/// or inside blocks ends the run with [`SweepError::Interrupted`] and no further block.
/// A body's numbers depend on nothing but its index (no warm starts), so neither the
/// pass nor the thread count changes them.
pub fn for_each_block(
    plan: &AtlasPlan,
    range: Range<usize>,
    progress: &dyn Progress,
    mut emit: impl FnMut(Vec<BodyOutcome>) -> bool,
) -> Result<()> {
    progress.begin(range.len() as u64, "bodies");
    let mut result = Ok(());
    let indices: Vec<usize> = range.collect();
    'passes: for pass in indices.chunks(BLOCK * BLOCKS_PER_PASS) {
        let out: Result<Vec<BodyOutcome>> = pass
            .par_iter()
            .map(|&i| {
                let o = compute_body(plan, i, progress);
                progress.advance(1);
                o
            })
            .collect();
        match out {
            Ok(mut out) if !progress.cancelled() => {
                // the pass's blocks, in order (the pass starts on a block boundary)
                while !out.is_empty() {
                    let rest = out.split_off(BLOCK.min(out.len()));
                    if !emit(out) {
                        break 'passes;
                    }
                    out = rest;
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

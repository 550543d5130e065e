//! A sharded atlas (`kirchhoff atlas --shards K --shard I`, see [`crate::shard`]).
//!
//! **Work items.** Items `0 .. n` are the bodies, in index order; item `n + j` is the
//! `j`-th family (in the plan's order) whose boundary curves are traced. Shards cut the
//! items between work units: a block of [`BLOCK`] bodies (never split, so that a warm
//! start inside a block would stay valid in any sharding; today every body is cold) or
//! one traced family. A shard writes its bodies' rows of `atlas-bodies`, `atlas-zones`
//! and `atlas-boundaries` and its families' rows of `atlas-curves` and `atlas-events`;
//! since the families come after the bodies in item order, the merge is a concatenation
//! of the shards' parts in shard order for every table. A side file `_summary.json`
//! holds what the figures and the report need (the bodies' [`AtlasSummary`], the traced
//! families' curves and events), so that `kirchhoff merge` draws them as an unsharded
//! run does.

use super::bodies::AtlasPlan;
use super::curves::TracedFamily;
use super::run::{AtlasSummary, BLOCK};
use crate::shard::{RunInfo, canonical_debug, cut_units, hash_text};
use std::ops::Range;

/// The tables of a sharded atlas (folders of the run; `.parquet` added when merged).
pub const TABLES: [&str; 5] = [
    "atlas-bodies",
    "atlas-zones",
    "atlas-boundaries",
    "atlas-curves",
    "atlas-events",
];
/// The side file of each shard.
pub const SUMMARY_FILE: &str = "_summary.json";

/// The estimated cost of tracing a family's boundary curves, in bodies, per slice of the
/// family at fixed `p` (its `discovery_p` discovery slices and its stations): tracing the
/// 3-station density family of `crates/cli/tests/shards_kinds.rs` (`discovery_p = 5`)
/// took as long as 60 of its bodies, 7.5 per slice (BENCHMARKS.md).
pub const FAMILY_COST_PER_SLICE: f64 = 8.0;

/// The estimated cost of tracing family `f`'s curves, in bodies.
pub fn family_cost(f: &super::spec::FamilyDef) -> f64 {
    FAMILY_COST_PER_SLICE * (f.discovery_p + f.stations.len()) as f64
}

/// What a shard's `_summary.json` holds.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShardSummary {
    /// The shard's bodies.
    pub summary: AtlasSummary,
    /// The shard's traced families.
    pub families: Vec<TracedFamily>,
}

impl ShardSummary {
    /// Appends the next shard's summary.
    pub fn extend(&mut self, other: ShardSummary) {
        self.summary.extend(other.summary);
        self.families.extend(other.families);
    }
}

/// The indices (into `plan.families`) of the families whose curves are traced.
pub fn traced_families(plan: &AtlasPlan) -> Vec<usize> {
    (0..plan.families.len())
        .filter(|&k| plan.families[k].curves)
        .collect()
}

/// The plan in canonical form: every field that determines a number (the output folder
/// cleared), with the tool version and git commit.
pub fn canonical(plan: &AtlasPlan) -> String {
    let mut p = plan.clone();
    p.template.out_dir = Default::default();
    canonical_debug("atlas", &p)
}

/// The shard cuts of the atlas over its work items (see the module docs).
pub fn cuts(plan: &AtlasPlan, shards: usize) -> Vec<usize> {
    let n = plan.len();
    let costs: Vec<f64> = traced_families(plan)
        .iter()
        .map(|&k| family_cost(&plan.families[k]))
        .collect();
    let units = || {
        (0..n.div_ceil(BLOCK))
            .map(move |b| {
                (
                    b * BLOCK,
                    ((b + 1) * BLOCK).min(n) as f64 - (b * BLOCK) as f64,
                )
            })
            .chain(costs.iter().enumerate().map(move |(j, &c)| (n + j, c)))
    };
    cut_units(units, n + costs.len(), shards)
}

/// The run description of a sharded atlas of `shards` shards.
pub fn run_info(plan: &AtlasPlan, spec_text: &str, shards: usize) -> RunInfo {
    let canonical = canonical(plan);
    RunInfo {
        version: 2,
        command: "atlas".into(),
        shards,
        points: plan.len() + traced_families(plan).len(),
        spec_hash: hash_text(&canonical),
        canonical,
        spec: spec_text.to_string(),
        cuts: cuts(plan, shards),
        tables: TABLES.iter().map(|t| t.to_string()).collect(),
        side_files: vec![SUMMARY_FILE.into()],
    }
}

/// The bodies and the traced families (indices into `plan.families`) of an item range.
pub fn split_items(plan: &AtlasPlan, items: Range<usize>) -> (Range<usize>, Vec<usize>) {
    let n = plan.len();
    let bodies = items.start.min(n)..items.end.min(n);
    let traced = traced_families(plan);
    let fams = (items.start.max(n)..items.end.max(n))
        .filter_map(|j| traced.get(j - n).copied())
        .collect();
    (bodies, fams)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(text: &str) -> AtlasPlan {
        let spec =
            crate::spec::SpecFile::parse(std::path::Path::new("a.toml"), text.into()).unwrap();
        AtlasPlan::from_spec(&spec, None).unwrap()
    }

    #[test]
    fn cuts_fall_between_blocks_and_cover_every_item() {
        let p = plan(
            "[ratio]\nexistence = 20\n[atlas]\nb_over_a = { linspace = [0.5, 0.9, 10] }\n\
             c_over_b = { linspace = [0.5, 0.9, 10] }\n",
        );
        let n = p.len();
        assert_eq!(n, 100);
        for k in [1, 2, 3, 4, 8] {
            let c = cuts(&p, k);
            assert_eq!(c.len(), k + 1);
            assert_eq!((c[0], c[k]), (0, n));
            for w in c.windows(2) {
                assert!(w[0] <= w[1]);
            }
            for &x in &c {
                assert!(x % BLOCK == 0 || x == n, "{k}: cut {x} splits a block");
            }
        }
        // 4 blocks (32, 32, 32, 4) in 2 shards: cost 100, cut where 50 is reached
        assert_eq!(cuts(&p, 2), [0, 64, 100]);
        // the split of an item range
        assert_eq!(split_items(&p, 32..64), (32..64, vec![]));
    }
}

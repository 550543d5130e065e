//! The atlas run: every body's zone map, bodies fanned across the thread pool in fixed
//! blocks, the tables written block by block while the next block computes, so memory
//! stays flat as the number of bodies grows.
//!
//! A body's map is exactly `kirchhoff zones` on that body alone (cold: no warm start
//! from its neighbours), so its numbers depend neither on the thread count nor on how a
//! run is split into shards.

use super::bodies::AtlasPlan;
use super::tables::BodyOutcome;
#[cfg(feature = "parquet")]
use super::tables::{atlas_bodies_table, atlas_boundaries_table, atlas_zones_table};
use crate::error::{Result, SweepError};
use crate::progress::Progress;
use crate::zones::{BoundaryKind, zone_map_with};
use std::collections::BTreeMap;
#[cfg(feature = "parquet")]
use std::ops::Range;

/// Bodies per block: a block is computed in parallel and written while the next one
/// computes.
pub const BLOCK: usize = 32;

/// Forwards only the interruption check to the caller's observer (a body's own sweep
/// and root-finding phases are not shown: the atlas reports bodies).
struct Quiet<'a>(&'a dyn Progress);

impl Progress for Quiet<'_> {
    fn cancelled(&self) -> bool {
        self.0.cancelled()
    }
}

/// What the figures and the report need of one body (kept for every body: small).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BodySummary {
    /// Index in the atlas.
    pub index: usize,
    /// `grid` or the family's name.
    pub set: String,
    /// The family parameter.
    pub p: Option<f64>,
    /// `b/a`.
    pub b_over_a: Option<f64>,
    /// `c/b`.
    pub c_over_b: Option<f64>,
    /// `ρs/ρf`.
    pub density_ratio: Option<f64>,
    /// Numbered zones (`None`: failed).
    pub n_zones: Option<usize>,
    /// Fine windows.
    pub n_windows: Option<usize>,
    /// Structure class id (`None`: failed or partial).
    pub class: Option<String>,
    /// Whether the body's map is partial (some mode's stability unknown somewhere).
    #[serde(default)]
    pub partial: bool,
    /// Family bodies: their boundaries `(mode, kind, level, r)`; empty for grid bodies.
    pub boundaries: Vec<(String, BoundaryKind, Option<f64>, f64)>,
    /// Family bodies: their zones `(name, window, r_lo, r_hi, unstable)`.
    pub zones: Vec<(String, bool, f64, f64, Vec<String>)>,
}

/// What a run computed, beside its tables.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AtlasSummary {
    /// Every body, in index order.
    pub bodies: Vec<BodySummary>,
    /// Class id → canonical sequence.
    pub classes: BTreeMap<String, String>,
    /// Bodies whose zone map failed.
    pub failed: usize,
    /// Bodies whose zone map is partial (`status = partial`: no class).
    #[serde(default)]
    pub partial: usize,
    /// Warnings, `body N: …`.
    pub warnings: Vec<String>,
    /// Rows written to atlas-zones and atlas-boundaries.
    pub zone_rows: usize,
    /// Rows written to atlas-boundaries.
    pub boundary_rows: usize,
}

impl AtlasSummary {
    /// Appends the summary of the next bodies (a later shard): the same as if they had
    /// been computed by this run.
    pub fn extend(&mut self, other: AtlasSummary) {
        self.bodies.extend(other.bodies);
        for (id, c) in other.classes {
            self.classes.entry(id).or_insert(c);
        }
        self.failed += other.failed;
        self.partial += other.partial;
        self.warnings.extend(other.warnings);
        self.zone_rows += other.zone_rows;
        self.boundary_rows += other.boundary_rows;
    }

    pub(crate) fn add(&mut self, out: &[BodyOutcome]) {
        for o in out {
            let class = o.class();
            if let Some((c, id)) = &class {
                self.classes.entry(id.clone()).or_insert_with(|| c.clone());
            }
            let family = o.body.set != "grid";
            let (n_zones, n_windows) = match &o.map {
                Ok(m) => {
                    self.zone_rows += m.zones.len();
                    self.boundary_rows += m.boundaries.len();
                    for w in &m.warnings {
                        self.warnings.push(format!("body {}: {w}", o.body.index));
                    }
                    self.partial += usize::from(m.is_partial());
                    let nz = m.zones.iter().filter(|z| !z.window).count();
                    (Some(nz), Some(m.zones.len() - nz))
                }
                Err(e) => {
                    self.failed += 1;
                    self.warnings
                        .push(format!("body {}: failed: {e}", o.body.index));
                    (None, None)
                }
            };
            let (boundaries, zones) = match (&o.map, family) {
                (Ok(m), true) => (
                    m.boundaries
                        .iter()
                        .map(|b| (b.mode_name.to_string(), b.kind, b.level, b.r))
                        .collect(),
                    m.zones
                        .iter()
                        .map(|z| {
                            let u = z.unstable.iter().map(|s| s.to_string()).collect();
                            (z.zone.clone(), z.window, z.r_lo, z.r_hi, u)
                        })
                        .collect(),
                ),
                _ => (vec![], vec![]),
            };
            let b = &o.body;
            self.bodies.push(BodySummary {
                index: b.index,
                set: b.set.clone(),
                p: b.p,
                b_over_a: b.b_over_a,
                c_over_b: b.c_over_b,
                density_ratio: b.density_ratio,
                n_zones,
                n_windows,
                class: class.map(|c| c.1),
                partial: o.map.as_ref().is_ok_and(|m| m.is_partial()),
                boundaries,
                zones,
            });
        }
    }
}

/// Body `index`'s zone map (rows dropped); `Err` only for an interruption or a body that
/// cannot be made.
pub fn compute_body(
    plan: &AtlasPlan,
    index: usize,
    progress: &dyn Progress,
) -> Result<BodyOutcome> {
    let body = plan.body(index).map_err(SweepError::Usage)?;
    let map = match zone_map_with(&plan.body_plan(&body), plan.rule, &Quiet(progress)) {
        Ok(mut m) => {
            m.samples = Vec::new();
            Ok(m)
        }
        Err(SweepError::Interrupted) => return Err(SweepError::Interrupted),
        Err(e) => Err(e.to_string()),
    };
    Ok(BodyOutcome { body, map })
}

/// Where the three per-body tables go.
#[derive(Clone, Copy, Debug)]
pub struct AtlasPaths<'a> {
    /// `atlas-bodies.parquet`.
    pub bodies: &'a std::path::Path,
    /// `atlas-zones.parquet`.
    pub zones: &'a std::path::Path,
    /// `atlas-boundaries.parquet`.
    pub boundaries: &'a std::path::Path,
}

/// Computes the bodies with indices in `range` on the current thread pool and writes
/// their tables to `paths` (with the key-value metadata `meta`); progress is one phase
/// `bodies`.
#[cfg(feature = "parquet")]
pub fn run_atlas_range(
    plan: &AtlasPlan,
    range: Range<usize>,
    paths: AtlasPaths<'_>,
    meta: &[(String, String)],
    progress: &dyn Progress,
) -> Result<AtlasSummary> {
    use crate::table::ParquetSink;
    let (tx, rx) = std::sync::mpsc::sync_channel::<Vec<BodyOutcome>>(1);
    std::thread::scope(|scope| {
        let writer = scope.spawn(move || -> Result<AtlasSummary> {
            let mut summary = AtlasSummary::default();
            let mut sinks: Option<[ParquetSink; 3]> = None;
            let tables = |out: &[BodyOutcome]| {
                [
                    atlas_bodies_table(out),
                    atlas_zones_table(out),
                    atlas_boundaries_table(out),
                ]
            };
            let open = |t: &[crate::table::Table; 3]| -> Result<[ParquetSink; 3]> {
                Ok([
                    ParquetSink::create_with(paths.bodies, &t[0], meta, false)?,
                    ParquetSink::create_with(paths.zones, &t[1], meta, false)?,
                    ParquetSink::create_with(paths.boundaries, &t[2], meta, false)?,
                ])
            };
            for out in rx {
                let t = tables(&out);
                let s = match &mut sinks {
                    Some(s) => s,
                    None => sinks.insert(open(&t)?),
                };
                for (sink, table) in s.iter_mut().zip(&t) {
                    sink.write(table)?;
                }
                summary.add(&out);
            }
            let s = match sinks {
                Some(s) => s,
                None => open(&tables(&[]))?,
            };
            for sink in s {
                sink.finish()?;
            }
            Ok(summary)
        });
        // (the block loop is shared with the atlas in memory, super::memory)
        let result = super::memory::for_each_block(plan, range, progress, |out| {
            tx.send(out).is_ok() // false: the writer failed, its error is reported below
        });
        drop(tx);
        let summary = writer
            .join()
            .map_err(|_| SweepError::Internal("the atlas writer thread panicked".into()))?;
        result?;
        summary
    })
}

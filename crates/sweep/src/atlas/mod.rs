//! The stability atlas: the zone diagram of every body of a grid over shape and
//! density (or over diagonal tensors), and of 1-parameter families through a base body.
//!
//! - [`spec`]: the `[atlas]` table (grids, tensors, families);
//! - [`bodies`]: the checked plan and its bodies in a fixed order, made on demand;
//! - [`run`]: the zone maps, bodies fanned across the cores in fixed blocks, the tables
//!   streamed to Parquet;
//! - [`memory`]: the same blocks handed to the caller instead of written (the Python
//!   module's `atlas()`), and the families' curves as `kirchhoff atlas` traces them;
//! - [`tables`]: `atlas-bodies`, `atlas-zones`, `atlas-boundaries`;
//! - [`curves`]: boundary curves through a family's stations by continuation
//!   ([`crate::continuation`]), `atlas-curves` and `atlas-events`;
//! - [`shard`]: the work items of a sharded atlas (blocks of bodies, traced families);
//! - [`classes`]: zone sequences, their canonical form under relabelling of the axes,
//!   and structure classes.
//!
//! **Mode names and axis ordering.** A body's modes are the rotations about each of its
//! axes `a, b, c` (the first, second and third diagonal entries of `M` and `I`), tumbling
//! or fluttering; the flutter axis of rotation about `j` is the in-plane axis of larger
//! `M`, and the existence ranges are `(0, 2M_i)` and `(2M_i, 2M_k)` with `M_i < M_k` the
//! body's own in-plane masses. An ellipsoid with `a > b > c` has `M_a < M_b < M_c` and the
//! paper's names; a tensor body may order its masses differently, and its modes follow its
//! own ordering (so `F_ab` can occur). Relabelling a body's axes relabels its modes and
//! leaves its zones unchanged; the canonical sequence of [`classes`] names them as for
//! `M_a < M_b < M_c`, so relabelled bodies share a class (tested).

pub mod bodies;
pub mod classes;
pub mod curves;
pub mod memory;
pub mod run;
pub mod shard;
pub mod spec;
pub mod tables;

pub use bodies::{AtlasBody, AtlasGrid, AtlasPlan, StructureDef};
pub use memory::{atlas_blocks, atlas_curves, block_tables, for_each_block};
#[cfg(feature = "parquet")]
pub use run::run_atlas_range;
pub use run::{AtlasPaths, AtlasSummary, BodySummary, compute_body};
pub use spec::{AtlasSpec, FamilyDef, FamilyParam};

//! The `kirchhoff` engine as a library: specs → plans → parallel evaluation → tables.
//!
//! - [`spec`]: sweep and zone specs (TOML, unknown keys refused, errors located by file,
//!   line, column and key); the same body and grid types serve every spec.
//! - [`plan`]: a validated plan of indexed points, from a spec file or from plain Rust
//!   values ([`plan::Plan::new`]).
//! - [`evaluate`]: Floquet evaluation of plan points on the rayon pool, SIMD lanes inside,
//!   rows in input order whatever the thread count.
//! - [`pipeline`]: the batched sweep that writes its table while it computes.
//! - [`zones`]: the stability diagram — boundaries by root finding, zones and windows.
//! - [`atlas`]: the zone diagrams of grids and families of bodies over shape and density;
//!   [`continuation`] the boundary curves of 1-parameter families and their codimension-2 points.
//!   [`structure`] the event curves in a plane of bodies where the zone structure changes.
//! - [`ensemble`]: families of trajectories on the constraint manifold, with Lyapunov
//!   exponents; [`ic`] and [`trajectory`] the pieces they share with the command line.
//! - [`schema`]: every output table's columns; [`table`] the Parquet sink (feature
//!   `parquet`, on by default) and the tables as Arrow record batches (feature `arrow`,
//!   part of `parquet`); [`provenance`] the metadata every table carries.
//! - [`paper`]: the paper's caption initial conditions and the default zone spec.
//! - [`kernel`]: the batched Floquet kernel, chosen by measurement or named by the user.
//! - [`progress`]: progress reported to the caller; warnings come back as data
//!   ([`zones::Warning`]). The library prints nothing.
//!
//! ```
//! use kirchhoff_sweep::{paper, plan::Plan, zones::zone_map};
//! // the paper's eleven zones, from the built-in spec
//! let plan = Plan::from_spec(&paper::zones_spec(), None).unwrap();
//! let map = zone_map(&plan, 0.01).unwrap();
//! assert_eq!(map.zones.iter().filter(|z| !z.window).count(), 11);
//! ```

pub mod atlas;
pub mod continuation;
pub mod ensemble;
pub mod error;
pub mod evaluate;
pub mod ic;
pub mod kernel;
pub mod limits;
pub mod output;
pub mod paper;
#[cfg(feature = "parquet")]
pub mod pipeline;
pub mod plan;
pub mod progress;
pub mod provenance;
pub mod schema;
pub mod shard;
pub mod spec;
pub mod structure;
pub mod table;
pub mod trajectory;
pub mod zones;

pub use error::{Result, SpecLocation, SweepError};
pub use progress::{Progress, Silent};

//! The figures and HTML reports of kirchhoff, as a library: what the `kirchhoff` command
//! draws and the Python module can draw too. No command line, no terminal, no process
//! exit: every figure is a [`plot::Figure`] rendered in memory (SVG or PNG bytes,
//! [`plot::render_bytes`], or inline SVG for a report, [`html::Svg::render`]); writing
//! the bytes is the caller's job. Errors are [`FigureError`].
//!
//! - [`plot`]: the embedded fonts, the [`plot::Figure`] trait, formats and rendering.
//! - [`zones_plot`], [`zones_report`]: the zone diagram and `report.html` of `zones`.
//! - [`atlas_plot`], [`atlas_figures`], [`atlas_report`]: the atlas's family figures and
//!   shape-grid maps, which of them an atlas has and how each is built, and its report.
//! - [`orbits_plot`], [`orbit_views`], [`orbits_report`]: the branch diagram, the
//!   `L`-space views and `orbits-report.html` of `orbits`.
//! - [`plot_trajectory`]: trajectories, ensembles and Poincaré sections.
//! - [`pure_plot`]: the pure modes' growth against `L/P`.
//! - [`style`]: the palette (Okabe–Ito), each mode's colour, line style and marker,
//!   label placement without collisions.
//! - [`html`]: the self-contained HTML report writer (inline SVG with glyph outlines,
//!   sortable tables).

pub mod atlas_figures;
pub mod atlas_plot;
pub mod atlas_report;
mod error;
pub mod html;
pub mod orbit_views;
pub mod orbits_plot;
pub mod orbits_report;
pub mod plot;
pub mod plot_trajectory;
pub mod pure_plot;
pub mod structure_plot;
pub mod style;
pub mod zones_plot;
pub mod zones_report;

pub use error::{FigureError, Result};

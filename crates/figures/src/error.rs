//! The one error type of the figures crate.

use std::path::PathBuf;

/// What can go wrong while drawing a figure or building a report.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FigureError {
    /// plotters failed to draw on its backend (the backend's message).
    #[error("plot: {0}")]
    Plot(String),
    /// plotters failed to finish a drawing (`present`; the backend's message).
    #[error("{0}")]
    Present(String),
    /// A figure's path does not end in a format the crate draws (bad input).
    #[error("{arg}: '{}' must end in .svg, .png or .pdf", path.display())]
    Format {
        /// The argument or key that named the path.
        arg: String,
        /// The path.
        path: PathBuf,
    },
    /// The PNG encoder failed.
    #[error("cannot encode the PNG image")]
    Encode(#[source] image::ImageError),
    /// The SVG of a figure could not be converted to PDF (usvg's or svg2pdf's message).
    #[error("cannot write the PDF: {0}")]
    Pdf(String),
    /// The `index`-th text of a figure left no placeholder in plotters' SVG.
    #[error("svg: text placeholder {index} not found")]
    PlaceholderMissing {
        /// The text's index in drawing order.
        index: usize,
    },
    /// The `index`-th text's placeholder is not inside a `<text>` element.
    #[error("svg: no <text> around placeholder {index}")]
    PlaceholderOutsideText {
        /// The text's index in drawing order.
        index: usize,
    },
    /// The `index`-th text's `<text>` element is not closed.
    #[error("svg: unclosed <text> {index}")]
    UnclosedText {
        /// The text's index in drawing order.
        index: usize,
    },
    /// A figure that the plan does not have (e.g. a map of an atlas without a shape grid).
    #[error("no figure {figure} in this atlas")]
    NoSuchFigure {
        /// The figure asked for.
        figure: String,
    },
    /// Integrating the orbits of a figure failed (the integrator's error, as it is).
    #[error(transparent)]
    Ode(#[from] kirchhoff_dynamics::ode::OdeError),
}

impl FigureError {
    /// Whether the error is bad input (a path or option the caller gave) rather than a
    /// failure of the drawing.
    pub fn is_usage(&self) -> bool {
        matches!(self, FigureError::Format { .. })
    }
}

/// `Result` with [`FigureError`].
pub type Result<T, E = FigureError> = std::result::Result<T, E>;

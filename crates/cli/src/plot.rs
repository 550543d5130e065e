//! Shared plotting set-up: fonts embedded in the binary (DejaVu, via the `dejavu` crate),
//! registered once with plotters' `ab_glyph` backend, so plots need no system fontconfig.
//! Figures are written like tables: to a temporary file, then renamed.

use anyhow::{Context, Result};
use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::{BitMapBackend, DrawingArea, DrawingBackend, IntoDrawingArea, SVGBackend};

/// The font family name to use in styles.
pub const FONT: &str = "sans-serif";

static FONTS: Once = Once::new();

/// Registers the embedded fonts (idempotent).
pub fn init_fonts() {
    FONTS.call_once(|| {
        use plotters::style::FontStyle;
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
        let _ = plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold());
        let _ = plotters::style::register_font(FONT, FontStyle::Italic, dejavu::sans::oblique());
    });
}

/// The image format implied by a path's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// `.svg`
    Svg,
    /// `.png`
    Png,
}

/// `svg` or `png` from the extension; the error names the argument.
pub fn format_of(path: &Path, arg: &str) -> Result<Format> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("svg") => Ok(Format::Svg),
        Some("png") => Ok(Format::Png),
        _ => Err(crate::usage(format!(
            "{arg}: '{}' must end in .svg or .png",
            path.display()
        ))),
    }
}

/// Something that can draw itself on any plotters backend.
pub trait Figure {
    /// Draws on `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static;
}

/// Renders `fig` at `size` pixels to `path` (`.svg` or `.png`), through a temporary
/// sibling file renamed into place.
pub fn render(path: &Path, size: (u32, u32), fig: &impl Figure) -> Result<()> {
    init_fonts();
    let format = format_of(path, "plot path")?;
    // `.NAME.tmp-PID.svg`: the backend picks the format from the extension
    let tmp_ext = kirchhoff_sweep::table::temp_path(path).with_extension(format!(
        "tmp-{}.{}",
        std::process::id(),
        match format {
            Format::Svg => "svg",
            Format::Png => "png",
        }
    ));
    let result = (|| -> Result<()> {
        match format {
            Format::Svg => {
                let root = SVGBackend::new(&tmp_ext, size).into_drawing_area();
                fig.draw(&root)?;
                root.present().map_err(|e| anyhow::anyhow!("{e}"))?;
            }
            Format::Png => {
                let root = BitMapBackend::new(&tmp_ext, size).into_drawing_area();
                fig.draw(&root)?;
                root.present().map_err(|e| anyhow::anyhow!("{e}"))?;
            }
        }
        Ok(())
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp_ext);
        return Err(e);
    }
    std::fs::rename(&tmp_ext, path).with_context(|| format!("cannot write '{}'", path.display()))
}

//! Shared plotting set-up: fonts embedded in the binary (DejaVu, via the `dejavu` crate),
//! registered once with plotters' `ab_glyph` backend, so plots need no system fontconfig.
//! Figures are rendered in memory ([`render_bytes`]); writing the bytes is the caller's
//! job (the CLI writes them as files of an output set, like tables).

use crate::{FigureError, Result};
use image::ImageEncoder;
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
        _ => Err(FigureError::Format {
            arg: arg.to_string(),
            path: path.to_path_buf(),
        }),
    }
}

/// Something that can draw itself on any plotters backend.
pub trait Figure {
    /// Draws on `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static;
}

/// Renders `fig` at `size` pixels as the bytes of an `.svg` or `.png` file (the format
/// from `path`'s extension), in memory: writing them is the caller's job (the CLI's output
/// set, so that a full disk is reported like any other write, naming the file).
pub fn render_bytes(path: &Path, size: (u32, u32), fig: &impl Figure) -> Result<Vec<u8>> {
    init_fonts();
    match format_of(path, "plot path")? {
        Format::Svg => {
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
                fig.draw(&root)?;
                root.present()
                    .map_err(|e| FigureError::Present(e.to_string()))?;
            }
            Ok(text.into_bytes())
        }
        Format::Png => {
            let (w, h) = size;
            let mut rgb = vec![0u8; w as usize * h as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
                fig.draw(&root)?;
                root.present()
                    .map_err(|e| FigureError::Present(e.to_string()))?;
            }
            let mut png = Vec::new();
            image::codecs::png::PngEncoder::new(&mut png)
                .write_image(&rgb, w, h, image::ColorType::Rgb8)
                .map_err(FigureError::Encode)?;
            Ok(png)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A white square.
    struct Blank;
    impl Figure for Blank {
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
        where
            DB::ErrorType: 'static,
        {
            root.fill(&plotters::style::WHITE)
                .map_err(|x| FigureError::Plot(x.to_string()))
        }
    }

    #[test]
    fn regress_format_of_extension() {
        assert_eq!(format_of(Path::new("a/b.svg"), "x").unwrap(), Format::Svg);
        assert_eq!(format_of(Path::new("b.png"), "x").unwrap(), Format::Png);
        for bad in ["b.jpg", "b", "b.SVG", "b.pdf"] {
            let e = format_of(Path::new(bad), "--plot").unwrap_err();
            assert!(e.is_usage(), "{bad}");
            assert_eq!(
                e.to_string(),
                format!("--plot: '{bad}' must end in .svg or .png")
            );
        }
    }

    #[test]
    fn invariant_render_bytes_in_the_path_format() {
        let svg = render_bytes(Path::new("f.svg"), (8, 6), &Blank).unwrap();
        let text = String::from_utf8(svg).unwrap();
        assert!(
            text.contains("<svg") && text.contains("width=\"8\""),
            "{text}"
        );
        // the PNG signature (PNG spec, section 5.2) and the IHDR's width and height
        let png = render_bytes(Path::new("f.png"), (8, 6), &Blank).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(&png[16..24], &[0, 0, 0, 8, 0, 0, 0, 6]);
        let e = render_bytes(Path::new("f.gif"), (8, 6), &Blank).unwrap_err();
        assert!(matches!(e, FigureError::Format { .. }), "{e}");
    }
}

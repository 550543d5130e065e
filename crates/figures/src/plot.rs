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

/// An image format a figure is drawn in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// `.svg`
    Svg,
    /// `.png`
    Png,
    /// `.pdf`: vector, the SVG converted ([`pdf_from_svg`]), fonts embedded.
    Pdf,
}

impl Format {
    /// Every format, in the order a command writes them.
    pub const ALL: [Format; 3] = [Format::Svg, Format::Png, Format::Pdf];

    /// The format named `svg`, `png` or `pdf` (also the file extension).
    pub fn from_name(name: &str) -> Option<Format> {
        Format::ALL.into_iter().find(|f| f.extension() == name)
    }

    /// The file extension (and name) of the format.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Svg => "svg",
            Format::Png => "png",
            Format::Pdf => "pdf",
        }
    }
}

/// `svg`, `png` or `pdf` from the extension (the formats of a path given as `--plot`); the
/// error names the argument.
pub fn format_of(path: &Path, arg: &str) -> Result<Format> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("svg") => Ok(Format::Svg),
        Some("png") => Ok(Format::Png),
        Some("pdf") => Ok(Format::Pdf),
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

/// Renders `fig` at `size` pixels as the bytes of an `.svg`, `.png` or `.pdf` file (the
/// format from `path`'s extension), in memory: writing them is the caller's job (the CLI's output
/// set, so that a full disk is reported like any other write, naming the file).
pub fn render_bytes(path: &Path, size: (u32, u32), fig: &impl Figure) -> Result<Vec<u8>> {
    render_format(format_of(path, "plot path")?, size, fig)
}

/// Renders `fig` at `size` pixels (PDF: points) as the bytes of a file in `format`.
pub fn render_format(format: Format, size: (u32, u32), fig: &impl Figure) -> Result<Vec<u8>> {
    init_fonts();
    match format {
        Format::Svg => Ok(svg_text(size, fig)?.into_bytes()),
        Format::Pdf => pdf_from_svg(&svg_text(size, fig)?),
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

/// The SVG text of `fig` as plotters' SVG backend writes it.
fn svg_text(size: (u32, u32), fig: &impl Figure) -> Result<String> {
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        fig.draw(&root)?;
        root.present()
            .map_err(|e| FigureError::Present(e.to_string()))?;
    }
    Ok(text)
}

/// A one-page vector PDF of an SVG document (`svg2pdf`): paths stay paths, text stays text
/// in the embedded DejaVu fonts (subset, the generic `sans-serif` mapped to DejaVu Sans),
/// one SVG pixel one PDF point.
pub fn pdf_from_svg(svg: &str) -> Result<Vec<u8>> {
    use svg2pdf::usvg;
    let mut options = usvg::Options {
        font_family: "DejaVu Sans".to_string(),
        ..usvg::Options::default()
    };
    {
        let db = options.fontdb_mut();
        db.load_font_data(dejavu::sans::regular().to_vec());
        db.load_font_data(dejavu::sans::bold().to_vec());
        db.load_font_data(dejavu::sans::oblique().to_vec());
        db.set_sans_serif_family("DejaVu Sans");
    }
    let tree = usvg::Tree::from_str(svg, &options).map_err(|e| FigureError::Pdf(e.to_string()))?;
    svg2pdf::to_pdf(
        &tree,
        svg2pdf::ConversionOptions::default(),
        svg2pdf::PageOptions::default(),
    )
    .map_err(|e| FigureError::Pdf(e.to_string()))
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
        assert_eq!(format_of(Path::new("b.pdf"), "x").unwrap(), Format::Pdf);
        for bad in ["b.jpg", "b", "b.SVG", "b.PDF"] {
            let e = format_of(Path::new(bad), "--plot").unwrap_err();
            assert!(e.is_usage(), "{bad}");
            assert_eq!(
                e.to_string(),
                format!("--plot: '{bad}' must end in .svg, .png or .pdf")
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

    /// A label on white.
    struct Label;
    impl Figure for Label {
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
        where
            DB::ErrorType: 'static,
        {
            use plotters::prelude::*;
            let e = |x: DrawingAreaErrorKind<DB::ErrorType>| FigureError::Plot(x.to_string());
            root.fill(&WHITE).map_err(e)?;
            root.draw(&Text::new("r = P·P/E", (10, 20), (FONT, 18).into_font()))
                .map_err(e)
        }
    }

    #[test]
    fn invariant_pdf_is_one_vector_page_with_embedded_fonts() {
        for name in ["svg", "png", "pdf"] {
            assert_eq!(Format::from_name(name).unwrap().extension(), name);
        }
        assert_eq!(Format::from_name("jpg"), None);
        let pdf = render_format(Format::Pdf, (200, 40), &Label).unwrap();
        // PDF 32000-1:2008 §7.5.2 (header), §9.9 (embedded font programs), §7.7.3.3 (the
        // page's MediaBox, here the SVG's size in points)
        assert!(pdf.starts_with(b"%PDF-"));
        let text = String::from_utf8_lossy(&pdf);
        assert!(text.contains("/FontFile"), "no embedded font program");
        assert!(text.contains("DejaVu"), "not the embedded DejaVu font");
        let media = text.split("/MediaBox [").nth(1).expect("a MediaBox");
        let media: Vec<f64> = media[..media.find(']').unwrap()]
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        assert_eq!(media, [0.0, 0.0, 200.0, 40.0], "page size");
        let pages = text.matches("/Type /Page").count() - text.matches("/Type /Pages").count();
        assert_eq!(pages, 1);
        // the same figure twice is the same file (no timestamps)
        assert_eq!(pdf, render_format(Format::Pdf, (200, 40), &Label).unwrap());
        let e = pdf_from_svg("<svg").unwrap_err();
        assert!(matches!(e, FigureError::Pdf(_)), "{e}");
    }
}

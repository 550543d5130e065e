//! Figures as inline SVG whose text is drawn as glyph outlines of the embedded DejaVu
//! fonts, so a report renders the same on a machine with no fonts at all.
//!
//! plotters' SVG backend writes text as `<text font-family="sans-serif">`, which a browser
//! draws with whatever font it finds (or none). [`Svg::render`] draws a [`Figure`] on that
//! backend through `Outlined`, a wrapper that records each text (its string, size, colour,
//! anchor, rotation) and hands the SVG backend a placeholder instead; the placeholders are
//! then replaced, in place (so the stacking order is kept), by a group of `<use>` references
//! to glyph outlines in font units. The outlines themselves are written once per report
//! (`glyph_defs`), each glyph a `<path id="kg{style}-{glyph id}">`. Layout (legend boxes,
//! label areas) is measured by plotters with the same fonts at the same scale
//! (`ab_glyph`'s `PxScale(size)`), so text fits where plotters put it.

use crate::plot::{Figure, init_fonts};
use crate::{FigureError, Result};
use ab_glyph::{Font, FontRef, GlyphId, OutlineCurve};
use plotters::prelude::{IntoDrawingArea, SVGBackend};
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
    FontStyle, FontTransform,
};
use std::cell::RefCell;
use std::collections::BTreeSet;
use std::fmt::Write;
use std::sync::OnceLock;

/// A glyph: (font style index 0 regular, 1 bold, 2 oblique; glyph id).
type GlyphKey = (u8, u16);

/// A rendered figure: SVG markup (an `<svg>` element, no XML prolog) whose text refers to
/// glyph outlines by id, and the set of glyphs it uses.
#[derive(Clone, Debug, PartialEq)]
pub struct Svg {
    markup: String,
    glyphs: BTreeSet<GlyphKey>,
}

impl Svg {
    /// Renders `fig` at `size` pixels (the `viewBox`; the report scales it to the page).
    pub fn render(size: (u32, u32), fig: &impl Figure) -> Result<Svg> {
        init_fonts();
        let texts = RefCell::new(Vec::new());
        let mut raw = String::new();
        {
            let backend = Outlined {
                inner: SVGBackend::with_string(&mut raw, size),
                texts: &texts,
            };
            let root = backend.into_drawing_area();
            fig.draw(&root)?;
            root.present()
                .map_err(|e| FigureError::Present(e.to_string()))?;
        }
        let texts = texts.into_inner();
        let mut glyphs = BTreeSet::new();
        let mut markup = String::with_capacity(raw.len());
        let mut rest = raw.as_str();
        for (i, t) in texts.iter().enumerate() {
            let marker = marker(i);
            let at = rest
                .find(&marker)
                .ok_or(FigureError::PlaceholderMissing { index: i })?;
            let open = rest[..at]
                .rfind("<text")
                .ok_or(FigureError::PlaceholderOutsideText { index: i })?;
            let close = at
                + rest[at..]
                    .find("</text>")
                    .ok_or(FigureError::UnclosedText { index: i })?
                + "</text>".len();
            markup.push_str(&rest[..open]);
            t.write_outlined(&mut markup, &mut glyphs);
            rest = &rest[close..];
        }
        markup.push_str(rest);
        let markup = markup
            .trim_start_matches("<?xml version=\"1.0\"?>\n")
            .to_string();
        Ok(Svg { markup, glyphs })
    }

    /// The `<svg>` element; its text refers to glyphs defined once per report (or by [`Svg::standalone`]).
    pub fn markup(&self) -> &str {
        &self.markup
    }

    /// The glyphs the markup refers to.
    pub fn glyph_count(&self) -> usize {
        self.glyphs.len()
    }

    /// A standalone SVG document: the markup with its own glyph definitions inserted.
    pub fn standalone(&self) -> String {
        let defs = glyph_defs(self.glyphs.iter().copied());
        match self.markup.find('>') {
            Some(i) => format!("{}{}{}", &self.markup[..=i], defs, &self.markup[i + 1..]),
            None => self.markup.clone(),
        }
    }

    pub(crate) fn glyph_keys(&self) -> impl Iterator<Item = GlyphKey> + '_ {
        self.glyphs.iter().copied()
    }
}

/// `<defs>` with one `<path>` per glyph (font units, y up), ids `kg{style}-{glyph id}`.
pub(crate) fn glyph_defs(keys: impl Iterator<Item = GlyphKey>) -> String {
    let mut s = String::from("<defs>");
    for (style, gid) in keys {
        let font = font(style);
        let mut d = String::new();
        if let Some(outline) = font.outline(GlyphId(gid)) {
            outline_path(&outline.curves, &mut d);
        }
        let _ = write!(s, "<path id=\"kg{style}-{gid}\" d=\"{d}\"/>");
    }
    s.push_str("</defs>");
    s
}

/// An SVG path from TrueType/OpenType outline curves (font units; a new subpath wherever a
/// curve does not start where the last one ended).
fn outline_path(curves: &[OutlineCurve], d: &mut String) {
    let mut last: Option<ab_glyph::Point> = None;
    let p = |d: &mut String, q: ab_glyph::Point| {
        let _ = write!(d, "{} {} ", q.x, q.y);
    };
    for c in curves {
        let (start, end) = match c {
            OutlineCurve::Line(a, b) => (*a, *b),
            OutlineCurve::Quad(a, _, b) => (*a, *b),
            OutlineCurve::Cubic(a, _, _, b) => (*a, *b),
        };
        if last != Some(start) {
            if last.is_some() {
                d.push_str("Z ");
            }
            d.push('M');
            p(d, start);
        }
        match c {
            OutlineCurve::Line(_, b) => {
                d.push('L');
                p(d, *b);
            }
            OutlineCurve::Quad(_, c1, b) => {
                d.push('Q');
                p(d, *c1);
                p(d, *b);
            }
            OutlineCurve::Cubic(_, c1, c2, b) => {
                d.push('C');
                p(d, *c1);
                p(d, *c2);
                p(d, *b);
            }
        }
        last = Some(end);
    }
    if last.is_some() {
        d.push('Z');
    }
}

/// The embedded font of a style index.
fn font(style: u8) -> &'static FontRef<'static> {
    static FONTS: OnceLock<[FontRef<'static>; 3]> = OnceLock::new();
    let fonts = FONTS.get_or_init(|| {
        let f = |b: &'static [u8]| FontRef::try_from_slice(b).expect("the embedded DejaVu font");
        [
            f(dejavu::sans::regular()),
            f(dejavu::sans::bold()),
            f(dejavu::sans::oblique()),
        ]
    });
    &fonts[usize::from(style.min(2))]
}

fn marker(i: usize) -> String {
    format!("\u{E000}{i}\u{E001}")
}

/// One text drawn by the figure, as plotters described it.
struct TextRun {
    text: String,
    pos: BackendCoord,
    size: f64,
    color: BackendColor,
    style: u8,
    h: HPos,
    v: VPos,
    rotate: i32,
}

impl TextRun {
    /// Writes the text as `<g …><use href="#kg…" x="…"/>…</g>`: glyphs at their advances
    /// (with kerning) in font units, scaled like `ab_glyph`'s `PxScale(size)` and anchored
    /// as plotters' SVG backend anchors `<text>` (`text-anchor`, `dy` = 0.76 em for the top,
    /// ±0.5 ex for the centre and bottom).
    fn write_outlined(&self, out: &mut String, used: &mut BTreeSet<GlyphKey>) {
        let font = font(self.style);
        let k = self.size as f32 / font.height_unscaled();
        let mut pen = 0f32;
        let mut prev: Option<GlyphId> = None;
        let mut uses = String::new();
        for c in self.text.chars() {
            let g = font.glyph_id(c);
            if let Some(p) = prev {
                pen += font.kern_unscaled(p, g);
            }
            if font.outline(g).is_some() {
                used.insert((self.style, g.0));
                let _ = write!(
                    uses,
                    "<use href=\"#kg{}-{}\" x=\"{}\"/>",
                    self.style, g.0, pen
                );
            }
            pen += font.h_advance_unscaled(g);
            prev = Some(g);
        }
        let em = k * font.units_per_em().unwrap_or(2048.0);
        let ex = font
            .outline(font.glyph_id('x'))
            .map_or(0.5 * em, |o| k * o.bounds.max.y);
        let width = k * pen;
        let (x0, y0) = (self.pos.0 as f32, self.pos.1 as f32);
        let x = match self.h {
            HPos::Left => x0,
            HPos::Center => x0 - 0.5 * width,
            HPos::Right => x0 - width,
        };
        let y = match self.v {
            VPos::Top => y0 + 0.76 * em,
            VPos::Center => y0 + 0.5 * ex,
            VPos::Bottom => y0 - 0.5 * ex,
        };
        let (r, g, b) = self.color.rgb;
        let _ = write!(out, "<g fill=\"#{r:02x}{g:02x}{b:02x}\"");
        if self.color.alpha < 1.0 {
            let _ = write!(out, " fill-opacity=\"{}\"", self.color.alpha);
        }
        out.push_str(" aria-label=\"");
        crate::html::escape::push_attr(out, &self.text);
        out.push_str("\" transform=\"");
        if self.rotate != 0 {
            let _ = write!(out, "rotate({} {} {}) ", self.rotate, x0, y0);
        }
        let _ = write!(out, "translate({x} {y}) scale({k} {})\">", -k);
        out.push_str(&uses);
        out.push_str("</g>\n");
    }
}

/// A drawing backend that forwards everything to `inner` except text, which it records
/// and replaces by a placeholder (see the module docs).
struct Outlined<'t, DB> {
    inner: DB,
    texts: &'t RefCell<Vec<TextRun>>,
}

impl<DB: DrawingBackend> DrawingBackend for Outlined<'_, DB> {
    type ErrorType = DB::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }
    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.ensure_prepared()
    }
    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.present()
    }
    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_pixel(point, color)
    }
    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_line(from, to, style)
    }
    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }
    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_path(path, style)
    }
    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_circle(center, radius, style, fill)
    }
    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.fill_polygon(vert, style)
    }
    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 || text.is_empty() {
            return Ok(());
        }
        let anchor = style.anchor();
        let mut texts = self.texts.borrow_mut();
        let i = texts.len();
        texts.push(TextRun {
            text: text.to_string(),
            pos,
            size: style.size(),
            color,
            style: match style.style() {
                FontStyle::Bold => 1,
                FontStyle::Italic | FontStyle::Oblique => 2,
                FontStyle::Normal => 0,
            },
            h: anchor.h_pos,
            v: anchor.v_pos,
            rotate: match style.transform() {
                FontTransform::Rotate90 => 90,
                FontTransform::Rotate180 => 180,
                FontTransform::Rotate270 => 270,
                FontTransform::None => 0,
            },
        });
        drop(texts);
        // the placeholder keeps the text's place in the stacking order
        self.inner.draw_text(&marker(i), style, pos)
    }
    fn estimate_text_size<TStyle: BackendTextStyle>(
        &self,
        text: &str,
        style: &TStyle,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        self.inner.estimate_text_size(text, style)
    }
    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        (iw, ih): (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.blit_bitmap(pos, (iw, ih), src)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::coord::Shift;
    use plotters::prelude::*;

    struct Labels;
    impl Figure for Labels {
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
        where
            DB::ErrorType: 'static,
        {
            let e = |x: DrawingAreaErrorKind<DB::ErrorType>| FigureError::Plot(x.to_string());
            root.fill(&WHITE).map_err(e)?;
            root.draw(&Rectangle::new([(10, 10), (50, 50)], BLUE.filled()))
                .map_err(e)?;
            root.draw(&Text::new(
                "a<b & \"c\"",
                (20, 20),
                (crate::plot::FONT, 20).into_font(),
            ))
            .map_err(e)?;
            root.draw(&Circle::new((30, 30), 5, RED.filled()))
                .map_err(e)?;
            Ok(())
        }
    }

    #[test]
    fn text_becomes_glyph_references_in_place() {
        let svg = Svg::render((100, 80), &Labels).unwrap();
        let m = svg.markup();
        assert!(m.starts_with("<svg "), "{m}");
        assert!(!m.contains("<text"), "{m}");
        assert!(!m.contains('\u{E000}'), "{m}");
        // the label's glyphs (a < b & " c ": 6 distinct visible glyphs) are referenced
        assert_eq!(svg.glyph_count(), 6, "{m}");
        assert_eq!(m.matches("<use href=\"#kg0-").count(), 7, "{m}");
        // kept between the rectangle and the circle, its text escaped in the label
        let (rect, text, circle) = (
            m.find("<rect").unwrap(),
            m.find("aria-label=\"a&lt;b &amp; &quot;c&quot;\"").unwrap(),
            m.find("<circle").unwrap(),
        );
        assert!(rect < text && text < circle, "{m}");
        // every referenced glyph is defined, with a non-empty outline
        let doc = svg.standalone();
        for (s, g) in svg.glyph_keys() {
            let def = format!("<path id=\"kg{s}-{g}\" d=\"M");
            assert!(doc.contains(&def), "{def} missing");
        }
    }

    #[test]
    fn outline_path_closes_subpaths() {
        let p = |x, y| ab_glyph::point(x, y);
        let mut d = String::new();
        outline_path(
            &[
                OutlineCurve::Line(p(0.0, 0.0), p(1.0, 0.0)),
                OutlineCurve::Line(p(1.0, 0.0), p(0.0, 1.0)),
                OutlineCurve::Quad(p(5.0, 5.0), p(6.0, 6.0), p(7.0, 5.0)),
            ],
            &mut d,
        );
        assert_eq!(d, "M0 0 L1 0 L0 1 Z M5 5 Q6 6 7 5 Z");
    }
}

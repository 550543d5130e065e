//! One self-contained HTML report (`report.html`): figures as inline SVG, sortable tables
//! with their data embedded as JSON, preformatted text (the spec), key/value blocks (the
//! provenance) and warnings, in a single file that works offline from `file://`.
//!
//! Nothing is fetched: no external file, font, script or style; a Content-Security-Policy
//! (`default-src 'none'`, inline styles and scripts only) makes the browser refuse any
//! request the page might try. Figure text is glyph outlines of the embedded DejaVu fonts
//! ([`svg`]), defined once per report. A few lines of plain JavaScript sort a table when a
//! header is clicked (or Enter is pressed on it): numerically by each cell's full value for
//! number columns, in natural order for text, missing values last either way.
//!
//! Every table's data is also in a `<script type="application/json" class="table-data"
//! data-table="t-…">` element ([`Table::to_json`] describes its shape), and every key/value
//! block's in `class="kv-data"`, for tools that read the report.
//!
//! ```
//! use kirchhoff_figures::html::{Report, Table};
//! use kirchhoff_sweep::table::Column;
//! let mut report = Report::new("Zones of <the> body");
//! report
//!     .section("Zones")
//!     .paragraph("Eleven zones.")
//!     .table(Table::new("zones", "Zones").column("r_lo", "P.P/E", Column::F64(vec![0.0, 1.5])));
//! report.section("Spec").pre("spec.toml", "a = 1 # <b> & \"c\"");
//! let html = report.to_html();
//! assert!(html.contains("Zones of &lt;the&gt; body"));
//! assert!(html.contains("# &lt;b&gt; &amp; \"c\""));
//! ```

pub mod escape;
pub mod svg;
pub mod table;

pub use svg::Svg;
pub use table::{Kind, Table};

use escape::{push_attr, push_text, script_json};
use std::collections::BTreeSet;
use std::fmt::Write;

/// One block of a section.
#[derive(Clone, Debug)]
pub enum Block {
    /// A paragraph of plain text.
    Paragraph(String),
    /// A figure and its caption.
    Figure {
        /// The figure.
        svg: Svg,
        /// Its caption (plain text).
        caption: String,
    },
    /// A sortable table.
    Table(Table),
    /// Preformatted text (a spec file) with a label (its path).
    Pre {
        /// Shown above the text.
        label: String,
        /// The text, verbatim.
        text: String,
    },
    /// Key/value pairs (provenance), in order.
    KeyValues(Vec<(String, String)>),
    /// Warnings; an empty list is shown as "none".
    Warnings(Vec<String>),
    /// A paragraph of text followed by a link to another file (a relative path, e.g. the
    /// report of another command in the same folder).
    Link {
        /// The text before the link.
        text: String,
        /// The target (a relative path).
        href: String,
        /// The link's text.
        label: String,
    },
}

/// A section: a heading and its blocks, in order.
#[derive(Clone, Debug)]
pub struct Section {
    heading: String,
    blocks: Vec<Block>,
}

impl Section {
    /// Adds a paragraph.
    pub fn paragraph(&mut self, text: &str) -> &mut Self {
        self.blocks.push(Block::Paragraph(text.into()));
        self
    }

    /// Adds a figure with its caption.
    pub fn figure(&mut self, svg: Svg, caption: &str) -> &mut Self {
        self.blocks.push(Block::Figure {
            svg,
            caption: caption.into(),
        });
        self
    }

    /// Adds a sortable table.
    pub fn table(&mut self, table: Table) -> &mut Self {
        self.blocks.push(Block::Table(table));
        self
    }

    /// Adds preformatted text under a label.
    pub fn pre(&mut self, label: &str, text: &str) -> &mut Self {
        self.blocks.push(Block::Pre {
            label: label.into(),
            text: text.into(),
        });
        self
    }

    /// Adds key/value pairs (e.g. the tables' provenance metadata).
    pub fn key_values(&mut self, pairs: &[(String, String)]) -> &mut Self {
        self.blocks.push(Block::KeyValues(pairs.to_vec()));
        self
    }

    /// Adds a list of warnings (shown as "none" when empty).
    pub fn warnings(&mut self, items: &[String]) -> &mut Self {
        self.blocks.push(Block::Warnings(items.to_vec()));
        self
    }

    /// Adds a paragraph `text` followed by a link `label` to `href` (a relative path).
    pub fn link(&mut self, text: &str, href: &str, label: &str) -> &mut Self {
        self.blocks.push(Block::Link {
            text: text.into(),
            href: href.into(),
            label: label.into(),
        });
        self
    }

    /// The blocks so far.
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }
}

/// The report: a title and sections (see the module docs).
#[derive(Clone, Debug)]
pub struct Report {
    title: String,
    sections: Vec<Section>,
}

/// The page's style: system sans-serif for the prose (figures carry their own glyphs).
const CSS: &str = include_str!("report.css");
/// Sorting (plain JavaScript, no library).
const JS: &str = include_str!("report.js");
/// Nothing but inline styles, inline scripts and `data:` images may load.
const CSP: &str = "default-src 'none'; style-src 'unsafe-inline'; script-src 'unsafe-inline'; \
                   img-src data:";

impl Report {
    /// An empty report.
    pub fn new(title: &str) -> Self {
        Report {
            title: title.into(),
            sections: Vec::new(),
        }
    }

    /// Starts a new section and returns it to add blocks to.
    pub fn section(&mut self, heading: &str) -> &mut Section {
        self.sections.push(Section {
            heading: heading.into(),
            blocks: Vec::new(),
        });
        self.sections.last_mut().expect("just pushed")
    }

    /// The closing sections every run's report has: its warnings, its spec (`path`,
    /// `text`) and the tables' provenance `meta` (its `spec` entry is the spec section).
    pub fn run_sections(
        &mut self,
        warnings: &[String],
        path: &str,
        text: &str,
        meta: &[(String, String)],
    ) -> &mut Self {
        self.section("Warnings").warnings(warnings);
        self.section("Spec").pre(path, text);
        let keys: Vec<(String, String)> =
            meta.iter().filter(|(k, _)| k != "spec").cloned().collect();
        self.section("Provenance")
            .paragraph("The key/value metadata of every table of this run.")
            .key_values(&keys);
        self
    }

    /// The sections so far.
    pub fn sections(&self) -> &[Section] {
        &self.sections
    }

    /// The whole document.
    pub fn to_html(&self) -> String {
        let mut out = String::new();
        out.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
        let _ = writeln!(
            out,
            "<meta http-equiv=\"Content-Security-Policy\" content=\"{CSP}\">"
        );
        out.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
        out.push_str("<meta name=\"generator\" content=\"kirchhoff ");
        push_attr(&mut out, kirchhoff_sweep::provenance::VERSION);
        out.push_str("\">\n<title>");
        push_text(&mut out, &self.title);
        let _ = write!(out, "</title>\n<style>\n{CSS}</style>\n</head>\n<body>\n");
        // the glyph outlines of every figure, once
        let glyphs: BTreeSet<_> = self
            .sections
            .iter()
            .flat_map(|s| &s.blocks)
            .filter_map(|b| match b {
                Block::Figure { svg, .. } => Some(svg.glyph_keys()),
                _ => None,
            })
            .flatten()
            .collect();
        if !glyphs.is_empty() {
            out.push_str(
                "<svg class=\"glyphs\" width=\"0\" height=\"0\" aria-hidden=\"true\" \
                 xmlns=\"http://www.w3.org/2000/svg\">",
            );
            out.push_str(&svg::glyph_defs(glyphs.into_iter()));
            out.push_str("</svg>\n");
        }
        out.push_str("<header><h1>");
        push_text(&mut out, &self.title);
        out.push_str("</h1>\n<nav><ul>");
        for (i, s) in self.sections.iter().enumerate() {
            let _ = write!(out, "<li><a href=\"#s{i}\">");
            push_text(&mut out, &s.heading);
            out.push_str("</a></li>");
        }
        out.push_str("</ul></nav></header>\n<main>\n");
        let mut figures = 0;
        for (i, s) in self.sections.iter().enumerate() {
            let _ = write!(out, "<section id=\"s{i}\">\n<h2>");
            push_text(&mut out, &s.heading);
            out.push_str("</h2>\n");
            for b in &s.blocks {
                write_block(&mut out, b, &mut figures);
            }
            out.push_str("</section>\n");
        }
        let _ = write!(out, "</main>\n<script>\n{JS}</script>\n</body>\n</html>\n");
        out
    }
}

fn write_block(out: &mut String, b: &Block, figures: &mut usize) {
    match b {
        Block::Paragraph(t) => {
            out.push_str("<p>");
            push_text(out, t);
            out.push_str("</p>\n");
        }
        Block::Link { text, href, label } => {
            out.push_str("<p>");
            push_text(out, text);
            out.push_str(" <a href=\"");
            push_attr(out, href);
            out.push_str("\">");
            push_text(out, label);
            out.push_str("</a></p>\n");
        }
        Block::Figure { svg, caption } => {
            *figures += 1;
            let _ = writeln!(out, "<figure id=\"fig{figures}\">");
            out.push_str(svg.markup());
            let _ = write!(out, "<figcaption>Figure {figures}. ");
            push_text(out, caption);
            out.push_str("</figcaption>\n</figure>\n");
        }
        Block::Table(t) => t.write_html(out),
        Block::Pre { label, text } => {
            out.push_str("<div class=\"pre\"><div class=\"label\">");
            push_text(out, label);
            out.push_str("</div><pre>");
            push_text(out, text);
            out.push_str("</pre></div>\n");
        }
        Block::KeyValues(pairs) => {
            out.push_str("<table class=\"kv\"><tbody>\n");
            for (k, v) in pairs {
                out.push_str("<tr><th scope=\"row\">");
                push_text(out, k);
                out.push_str("</th><td>");
                push_text(out, v);
                out.push_str("</td></tr>\n");
            }
            out.push_str("</tbody></table>\n<script type=\"application/json\" class=\"kv-data\">");
            let map: serde_json::Map<String, serde_json::Value> = pairs
                .iter()
                .map(|(k, v)| (k.clone(), serde_json::Value::String(v.clone())))
                .collect();
            out.push_str(&script_json(&serde_json::Value::Object(map)));
            out.push_str("</script>\n");
        }
        Block::Warnings(items) => {
            if items.is_empty() {
                out.push_str("<p class=\"no-warnings\">No warnings.</p>\n");
            } else {
                out.push_str("<ul class=\"warnings\">\n");
                for w in items {
                    out.push_str("<li>");
                    push_text(out, w);
                    out.push_str("</li>\n");
                }
                out.push_str("</ul>\n");
            }
        }
    }
}

#[cfg(test)]
mod tests;

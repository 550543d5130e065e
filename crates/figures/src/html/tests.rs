//! The report writer: escaping of every kind of text, the structure a browser and a
//! reader rely on, and that nothing in it refers outside the file.

use super::*;
use kirchhoff_sweep::table::Column;
use plotters::coord::Shift;
use plotters::prelude::*;

struct Square(&'static str);
impl crate::plot::Figure for Square {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> crate::Result<()>
    where
        DB::ErrorType: 'static,
    {
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| crate::FigureError::Plot(x.to_string());
        root.fill(&WHITE).map_err(e)?;
        root.draw(&Text::new(
            self.0,
            (5, 5),
            (crate::plot::FONT, 18).into_font(),
        ))
        .map_err(e)?;
        Ok(())
    }
}

/// Hostile text: markup, entities, quotes, a script end tag, a comment opener.
const NASTY: &str = "a<b>&amp;\"q\" 'p' </script><script>alert(1)</script> <!-- x";

fn report() -> Report {
    let mut r = Report::new(NASTY);
    r.section(NASTY)
        .paragraph(NASTY)
        .figure(Svg::render((120, 40), &Square("T_a")).unwrap(), NASTY)
        .figure(Svg::render((120, 40), &Square("Ta")).unwrap(), "second")
        .table(Table::new("t", NASTY).column(
            "c",
            NASTY,
            Column::Str(vec![NASTY.into(), "b".into()]),
        ));
    r.section("Spec").pre(NASTY, NASTY);
    r.section("Provenance")
        .key_values(&[(NASTY.to_string(), NASTY.to_string())])
        .warnings(&[NASTY.to_string()]);
    r
}

#[test]
fn every_text_is_escaped() {
    let html = report().to_html();
    let escaped = escape::text(NASTY);
    // title, nav, heading, paragraph, caption, table caption, cell, pre label and text,
    // key, value, warning
    assert!(html.matches(&escaped).count() >= 12, "{html}");
    // the hostile text never appears raw; the only script elements are the JSON blocks
    // and the sorting script
    assert!(!html.contains(NASTY));
    assert!(!html.contains("<script>alert"));
    assert!(!html.contains("<!-- x"));
    assert_eq!(html.matches("<script").count(), 3, "{html}");
    assert_eq!(html.matches("</script>").count(), 3, "{html}");
    // the attribute uses (the unit in a title, the figure text's aria-label) too
    assert!(html.contains(&format!("title=\"{}\"", escape::attr(NASTY))));
}

#[test]
fn structure_and_nothing_outside_the_file() {
    let html = report().to_html();
    assert!(html.starts_with("<!DOCTYPE html>\n<html lang=\"en\">"));
    assert!(
        html.contains("<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none';")
    );
    // no link, external script, style sheet, image or font: the only URLs are the SVG
    // namespace (an identifier, never fetched) and in-page fragments
    for bad in [
        "<link", "src=", "url(", "@import", "<img", "<iframe", "https:",
    ] {
        assert!(!html.contains(bad), "{bad}");
    }
    let hrefs: Vec<&str> = html.split("href=\"").skip(1).collect();
    assert!(!hrefs.is_empty());
    assert!(hrefs.iter().all(|h| h.starts_with('#')), "{hrefs:?}");
    assert!(
        html.matches("http://").count()
            == html.matches("xmlns=\"http://www.w3.org/2000/svg\"").count()
    );
    // figures numbered, glyphs defined once for both (T, _, a shared)
    assert!(html.contains("<figure id=\"fig1\">") && html.contains("<figure id=\"fig2\">"));
    assert!(html.contains("<figcaption>Figure 2. second</figcaption>"));
    assert_eq!(html.matches("<svg").count(), 3);
    let defs = html.matches("<path id=\"kg").count();
    assert_eq!(defs, 3, "T, _ and a, each once");
    // sections linked from the navigation
    assert!(html.contains("<a href=\"#s1\">Spec</a>") && html.contains("<section id=\"s1\">"));
}

#[test]
fn no_warnings_is_said() {
    let mut r = Report::new("x");
    r.section("Warnings").warnings(&[]);
    assert!(
        r.to_html()
            .contains("<p class=\"no-warnings\">No warnings.</p>")
    );
}

#[test]
fn key_values_embedded_as_json() {
    let html = report().to_html();
    let open = "<script type=\"application/json\" class=\"kv-data\">";
    let start = html.find(open).unwrap() + open.len();
    let end = start + html[start..].find("</script>").unwrap();
    let v: serde_json::Value = serde_json::from_str(&html[start..end]).unwrap();
    assert_eq!(v[NASTY], NASTY);
}

#[test]
fn a_link_is_escaped_and_relative() {
    let mut r = Report::new("t");
    r.section("s")
        .link(NASTY, "other report.html?a=1&b=\"2\"", NASTY);
    let html = r.to_html();
    assert!(html.contains("<a href=\"other report.html?a=1&amp;b=&quot;2&quot;\">"));
    assert!(!html.contains("<script>alert(1)"));
    assert_eq!(
        html.matches("<a href=").count(),
        2,
        "the nav entry and the link"
    );
}

//! A sortable table of the report: the columns of a [`kirchhoff_sweep::table::Table`]
//! (the same data and units as the Parquet tables), shown with a few significant digits,
//! each number's full value kept in its cell's `data-v` attribute (Rust's shortest
//! round-trip form; `Infinity`, `-Infinity`, `NaN` for the non-finite) for sorting and
//! in its `title` for reading, and the whole table embedded as JSON.

use super::escape::{push_attr, push_text, script_json};
use kirchhoff_sweep::table::{Column, Table as Data};
use std::fmt::Write;

/// How a column sorts and shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Floats: shown to [`Table::digits`] significant digits, sorted numerically.
    Number,
    /// Integers: shown in full, sorted numerically.
    Integer,
    /// Text: sorted in natural order (`9` < `9a` < `10`).
    Text,
    /// Booleans: shown `yes`/`no`, sorted `no` first.
    Bool,
}

impl Kind {
    fn of(c: &Column) -> Kind {
        match c {
            Column::F64(_) | Column::OptF64(_) => Kind::Number,
            Column::I64(_) | Column::OptI64(_) => Kind::Integer,
            Column::Str(_) | Column::OptStr(_) | Column::Cat { .. } | Column::StrList(_) => {
                Kind::Text
            }
            Column::Bool(_) => Kind::Bool,
        }
    }

    /// The name used in the markup (`data-type`) and the JSON (`type`).
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Number => "number",
            Kind::Integer => "integer",
            Kind::Text => "text",
            Kind::Bool => "bool",
        }
    }
}

/// Default significant digits of float columns.
pub const DEFAULT_DIGITS: usize = 6;

#[derive(Clone, Debug)]
struct Col {
    name: String,
    unit: String,
    digits: usize,
    data: Column,
}

/// A table of the report (see the module docs).
#[derive(Clone, Debug)]
pub struct Table {
    id: String,
    caption: String,
    cols: Vec<Col>,
}

enum Cell<'a> {
    Null,
    F(f64),
    I(i64),
    S(&'a str),
    B(bool),
    /// A list of strings: shown comma separated, the empty list as `none`.
    L(&'a [String]),
}

/// The text of a list cell: `T_a, F_bc`, or `none` for the empty list (a blank cell
/// would read as a missing value).
fn list_text(v: &[String]) -> String {
    if v.is_empty() {
        "none".into()
    } else {
        v.join(", ")
    }
}

fn cell(c: &Column, i: usize) -> Cell<'_> {
    match c {
        Column::F64(v) => Cell::F(v[i]),
        Column::OptF64(v) => v[i].map_or(Cell::Null, Cell::F),
        Column::I64(v) => Cell::I(v[i]),
        Column::OptI64(v) => v[i].map_or(Cell::Null, Cell::I),
        Column::Str(v) => Cell::S(&v[i]),
        Column::OptStr(v) => v[i].as_deref().map_or(Cell::Null, Cell::S),
        Column::Bool(v) => Cell::B(v[i]),
        Column::StrList(v) => Cell::L(&v[i]),
        Column::Cat { names, codes, .. } => names
            .get(codes[i] as usize)
            .map_or(Cell::Null, |s| Cell::S(s)),
    }
}

/// `v` to `digits` significant digits, trailing zeros dropped: fixed notation for
/// `1e-4 ≤ |v| < 1e9`, scientific otherwise (`1.5e-12`); `inf`, `-inf`, `NaN` as such.
pub fn format_number(v: f64, digits: usize) -> String {
    let digits = digits.max(1);
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let e = v.abs().log10().floor();
    let trim = |s: String| -> String {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    if (-4.0..9.0).contains(&e) {
        let decimals = (digits as i32 - 1 - e as i32).max(0) as usize;
        trim(format!("{v:.decimals$}"))
    } else {
        let s = format!("{:.*e}", digits - 1, v);
        match s.split_once('e') {
            Some((m, x)) => format!("{}e{x}", trim(m.to_string())),
            None => s,
        }
    }
}

/// The full value of a float for `data-v` and the JSON's readers: shortest round trip.
fn full(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v.is_infinite() {
        if v > 0.0 { "Infinity" } else { "-Infinity" }.into()
    } else {
        format!("{v:?}")
    }
}

impl Table {
    /// An empty table; `id` becomes the element id `t-{id}` (letters, digits, `-`, `_`).
    pub fn new(id: &str, caption: &str) -> Self {
        Table {
            id: super::escape::id("t-", id),
            caption: caption.into(),
            cols: Vec::new(),
        }
    }

    /// All columns of `data`, with their units.
    pub fn from_table(id: &str, caption: &str, data: &Data) -> Self {
        let mut t = Table::new(id, caption);
        for f in &data.fields {
            t = t.column(&f.name, &f.unit, f.data.clone());
        }
        t
    }

    /// Appends a column. Panics if its length differs from the columns before it (a bug of
    /// the caller, not of the input).
    pub fn column(mut self, name: &str, unit: &str, data: Column) -> Self {
        if let Some(first) = self.cols.first() {
            assert_eq!(
                first.data.len(),
                data.len(),
                "report table {}: column {name} has {} rows, {} has {}",
                self.id,
                data.len(),
                first.name,
                first.data.len()
            );
        }
        self.cols.push(Col {
            name: name.into(),
            unit: unit.into(),
            digits: DEFAULT_DIGITS,
            data,
        });
        self
    }

    /// Shows the float column `name` to `significant` digits (the full value stays in the
    /// data); a name that is not a column is ignored.
    pub fn digits(mut self, name: &str, significant: usize) -> Self {
        for c in self.cols.iter_mut().filter(|c| c.name == name) {
            c.digits = significant;
        }
        self
    }

    /// Keeps only the columns named, in that order (names that are not columns are
    /// ignored).
    pub fn select(mut self, names: &[&str]) -> Self {
        let mut cols = Vec::new();
        for n in names {
            if let Some(i) = self.cols.iter().position(|c| c.name == *n) {
                cols.push(self.cols.swap_remove(i));
            }
        }
        self.cols = cols;
        self
    }

    /// The element id (`t-…`).
    pub fn id(&self) -> &str {
        &self.id
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.cols.first().map_or(0, |c| c.data.len())
    }

    /// The table as JSON: `{"id", "caption", "columns": [{"name", "unit", "type"}],
    /// "rows": [[…], …]}` (row-major; numbers as JSON numbers, lists as arrays, null for
    /// missing), and
    /// `"non_finite": [[row, column name, "inf" | "-inf" | "NaN"], …]` when a float is not
    /// finite (JSON has none; those cells are null).
    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::Value;
        let columns: Vec<Value> = self
            .cols
            .iter()
            .map(|c| {
                serde_json::json!({
                    "name": c.name, "unit": c.unit, "type": Kind::of(&c.data).as_str()
                })
            })
            .collect();
        let mut non_finite = Vec::new();
        let rows: Vec<Value> = (0..self.rows())
            .map(|i| {
                Value::Array(
                    self.cols
                        .iter()
                        .map(|c| match cell(&c.data, i) {
                            Cell::Null => Value::Null,
                            Cell::F(v) if !v.is_finite() => {
                                non_finite.push(serde_json::json!([i, c.name, format!("{v}")]));
                                Value::Null
                            }
                            Cell::F(v) => v.into(),
                            Cell::I(v) => v.into(),
                            Cell::S(s) => s.into(),
                            Cell::B(b) => b.into(),
                            Cell::L(v) => v.into(),
                        })
                        .collect(),
                )
            })
            .collect();
        let mut o = serde_json::json!({
            "id": self.id, "caption": self.caption, "columns": columns, "rows": rows
        });
        if !non_finite.is_empty() {
            o["non_finite"] = Value::Array(non_finite);
        }
        o
    }

    /// Writes the `<table>` and its JSON.
    pub(crate) fn write_html(&self, out: &mut String) {
        out.push_str("<div class=\"table\"><table class=\"sortable\" id=\"");
        push_attr(out, &self.id);
        out.push_str("\"><caption>");
        push_text(out, &self.caption);
        let _ = write!(out, " <span class=\"n\">({} rows)</span>", self.rows());
        out.push_str("</caption>\n<thead><tr>");
        for c in &self.cols {
            let kind = Kind::of(&c.data);
            let _ = write!(
                out,
                "<th scope=\"col\" tabindex=\"0\" data-type=\"{}\"",
                kind.as_str()
            );
            if !c.unit.is_empty() {
                out.push_str(" title=\"");
                push_attr(out, &c.unit);
                out.push('"');
            }
            out.push('>');
            push_text(out, &c.name);
            if !c.unit.is_empty() && kind != Kind::Text {
                out.push_str("<span class=\"unit\">");
                push_text(out, &c.unit);
                out.push_str("</span>");
            }
            out.push_str("</th>");
        }
        out.push_str("</tr></thead>\n<tbody>\n");
        for i in 0..self.rows() {
            out.push_str("<tr>");
            for c in &self.cols {
                match cell(&c.data, i) {
                    Cell::Null => out.push_str("<td data-null=\"\"></td>"),
                    Cell::F(v) => {
                        let f = full(v);
                        let _ = write!(
                            out,
                            "<td data-v=\"{f}\" title=\"{f}\">{}</td>",
                            format_number(v, c.digits)
                        );
                    }
                    Cell::I(v) => {
                        let _ = write!(out, "<td data-v=\"{v}\">{v}</td>");
                    }
                    Cell::B(b) => {
                        let _ = write!(
                            out,
                            "<td data-v=\"{}\">{}</td>",
                            u8::from(b),
                            if b { "yes" } else { "no" }
                        );
                    }
                    Cell::S(s) => {
                        out.push_str("<td>");
                        push_text(out, s);
                        out.push_str("</td>");
                    }
                    Cell::L(v) => {
                        out.push_str("<td>");
                        push_text(out, &list_text(v));
                        out.push_str("</td>");
                    }
                }
            }
            out.push_str("</tr>\n");
        }
        out.push_str("</tbody></table></div>\n<script type=\"application/json\" class=\"table-data\" data-table=\"");
        push_attr(out, &self.id);
        out.push_str("\">");
        out.push_str(&script_json(&self.to_json()));
        out.push_str("</script>\n");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Table {
        Table::new("zones list", "Zones <&> \"all\"")
            .column(
                "zone",
                "",
                Column::Str(vec!["9a".into(), "</script>".into(), "10".into()]),
            )
            .column(
                "r",
                "P.P/E",
                Column::OptF64(vec![Some(1.0 / 3.0), None, Some(f64::INFINITY)]),
            )
            .column("n", "", Column::I64(vec![3, -1, 7]))
            .column("w", "", Column::Bool(vec![true, false, true]))
            .digits("r", 4)
    }

    #[test]
    fn numbers_to_significant_digits() {
        assert_eq!(format_number(2.645_512_3, 6), "2.64551");
        assert_eq!(format_number(2.5, 6), "2.5");
        assert_eq!(format_number(0.0, 6), "0");
        assert_eq!(format_number(-1.234_567e-12, 3), "-1.23e-12");
        assert_eq!(format_number(1e-12, 3), "1e-12");
        assert_eq!(format_number(12_345.678, 3), "12346");
        assert_eq!(format_number(9.999_999_9, 3), "10");
        assert_eq!(format_number(3.0e9, 6), "3e9");
        assert_eq!(format_number(f64::NEG_INFINITY, 6), "-inf");
        assert_eq!(full(1.0 / 3.0).parse::<f64>().unwrap(), 1.0 / 3.0);
        assert_eq!(full(-2e-300), "-2e-300");
    }

    #[test]
    fn json_round_trip() {
        let t = sample();
        let mut html = String::new();
        t.write_html(&mut html);
        // the embedded JSON, taken back out of the markup, is the table
        let open =
            "<script type=\"application/json\" class=\"table-data\" data-table=\"t-zones-list\">";
        let start = html.find(open).unwrap() + open.len();
        let end = start + html[start..].find("</script>").unwrap();
        let v: serde_json::Value = serde_json::from_str(&html[start..end]).unwrap();
        assert_eq!(v, t.to_json());
        assert_eq!(v["columns"][1]["unit"], "P.P/E");
        assert_eq!(v["columns"][1]["type"], "number");
        assert_eq!(v["columns"][3]["type"], "bool");
        assert_eq!(v["rows"][1][0], "</script>");
        assert_eq!(v["rows"][0][1].as_f64().unwrap(), 1.0 / 3.0);
        assert_eq!(v["rows"][1][1], serde_json::Value::Null);
        assert_eq!(v["rows"][2][1], serde_json::Value::Null);
        assert_eq!(v["non_finite"], serde_json::json!([[2, "r", "inf"]]));
        assert_eq!(v["rows"][1][2], -1);
        assert_eq!(v["rows"][0][3], true);
    }

    #[test]
    fn sortable_markup() {
        let mut html = String::new();
        sample().write_html(&mut html);
        assert!(html.contains("<table class=\"sortable\" id=\"t-zones-list\">"));
        assert!(html.contains(
            "<caption>Zones &lt;&amp;&gt; \"all\" <span class=\"n\">(3 rows)</span></caption>"
        ));
        assert!(html.contains(
            "<th scope=\"col\" tabindex=\"0\" data-type=\"number\" title=\"P.P/E\">r<span class=\"unit\">P.P/E</span></th>"
        ));
        assert!(html.contains("<th scope=\"col\" tabindex=\"0\" data-type=\"text\">zone</th>"));
        // shown rounded, the full value kept for sorting; missing and non-finite marked
        assert!(html.contains(
            "<td data-v=\"0.3333333333333333\" title=\"0.3333333333333333\">0.3333</td>"
        ));
        assert!(html.contains("<td data-null=\"\"></td>"));
        assert!(html.contains("<td data-v=\"Infinity\" title=\"Infinity\">inf</td>"));
        assert!(html.contains("<td data-v=\"-1\">-1</td>"));
        assert!(html.contains("<td data-v=\"1\">yes</td>"));
        // text escaped in the cells; no raw end tag before the JSON's own
        assert!(html.contains("<td>&lt;/script&gt;</td>"));
        assert_eq!(html.matches("</script>").count(), 1);
        assert_eq!(html.matches("<tr>").count(), 4);
    }

    #[test]
    fn select_and_from_table() {
        let mut d = Data::default();
        d.push("a", "u", Column::F64(vec![1.0, 2.0]));
        d.push("b", "", Column::Str(vec!["x".into(), "y".into()]));
        let t = Table::from_table("d", "D", &d).select(&["b", "a", "zzz"]);
        let v = t.to_json();
        assert_eq!(v["columns"][0]["name"], "b");
        assert_eq!(v["columns"][1]["name"], "a");
        assert_eq!(v["rows"], serde_json::json!([["x", 1.0], ["y", 2.0]]));
        assert_eq!(t.rows(), 2);
    }

    #[test]
    fn regress_a_mode_list_shows_its_modes_and_the_empty_list_none() {
        // zones.parquet's modes_unstable is a list; a zone with no unstable mode has the
        // empty list, which a report must show as "none", not as a blank cell
        let t = Table::new("z", "Z").column(
            "modes_unstable",
            "",
            Column::StrList(vec![vec![], vec!["T_a".into(), "F_bc".into()]]),
        );
        let mut html = String::new();
        t.write_html(&mut html);
        assert!(html.contains("<tr><td>none</td></tr>"), "{html}");
        assert!(html.contains("<tr><td>T_a, F_bc</td></tr>"), "{html}");
        assert!(
            html.contains("data-type=\"text\">modes_unstable</th>"),
            "{html}"
        );
        let v = t.to_json();
        assert_eq!(v["rows"], serde_json::json!([[[]], [["T_a", "F_bc"]]]));
    }
}

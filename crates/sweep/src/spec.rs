//! Sweep specs (TOML): parsed with serde (unknown keys rejected), then validated into a
//! [`Plan`](crate::plan::Plan). Every error names the file, line, column and key on one
//! line.
//!
//! ```toml
//! name = "zones"
//! energy = 1.0
//! modes = "all"                      # or ["T_a", "F_bc", …]
//!
//! [body]                             # an ellipsoid; any key may be a grid (see below)
//! a = 1.0
//! b = 0.8
//! c = 0.6
//! rho_s = 1.0
//! rho_f = 1.0
//! # or explicit diagonal tensors: m = [2.6, 2.9, 3.6], i = [0.43, 0.64, 0.68]
//!
//! [ratio]                            # the grid of r = P·P/E
//! linspace = [0.05, 7.2, 400]        # or logspace = [start, stop, n], values = [...],
//!                                    # or existence = 400 (per mode, over its range)
//! end_points = 200                   # extra log-spaced points near every end of a range
//! end_min = 1e-10                    # … down to this relative distance from the end
//!
//! [tolerances]
//! rtol = 1e-10                       # Floquet integration
//! boundary_rtol = 1e-13              # integration while root finding
//! boundary_r_tol = 1e-11             # boundary location in r, absolute; by default
//!                                    # 1.4e-12 × 2·M_max of each body (relative)
//!
//! [output]
//! dir = "results"
//!
//! [zones]
//! min_width_rel = 0.01               # intervals narrower than 1 % of the narrowest
//!                                    # existence range present are fine windows; or
//!                                    # min_width = 0.01, an absolute width in r
//! ```
//!
//! A grid dimension is a number or a table with exactly one of `linspace = [a, b, n]`,
//! `logspace = [a, b, n]` (geometric from `a` to `b`, both > 0) or `values = [..]`.
//! Body keys given as grids make further dimensions of the sweep (a stability atlas
//! across shapes); [`crate::plan`] expands them in row-major order.

use crate::error::SweepError;
use serde::Deserialize;
use std::fmt;
use std::path::{Path, PathBuf};

/// A value that is either one number or a grid.
#[derive(Clone, Debug, PartialEq)]
pub enum Dim {
    /// One value.
    Value(f64),
    /// A grid.
    Grid(GridSpec),
}

/// A one-dimensional grid.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// `[start, stop, n]`, equally spaced, both ends included.
    pub linspace: Option<(f64, f64, u64)>,
    /// `[start, stop, n]`, geometric, both ends included (`start, stop > 0`).
    pub logspace: Option<(f64, f64, u64)>,
    /// Explicit values.
    pub values: Option<Vec<f64>>,
}

impl<'de> Deserialize<'de> for Dim {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = Dim;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or a table with linspace, logspace or values")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Dim, E> {
                Ok(Dim::Value(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Dim, E> {
                Ok(Dim::Value(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Dim, E> {
                Ok(Dim::Value(v as f64))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<Dim, A::Error> {
                GridSpec::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(Dim::Grid)
            }
        }
        d.deserialize_any(V)
    }
}

/// `modes = "all"` or a list of names.
#[derive(Clone, Debug, PartialEq)]
pub enum Modes {
    /// `"all"`.
    All(String),
    /// Names such as `T_a`, `F_bc`.
    List(Vec<String>),
}

/// What `modes` allows, as its errors say it.
const MODES_ALLOWED: &str = "\"all\" or a list of mode names such as [\"T_a\", \"F_bc\"]";

impl<'de> Deserialize<'de> for Modes {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = Modes;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(MODES_ALLOWED)
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Modes, E> {
                Ok(Modes::All(v.to_string()))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<Modes, A::Error> {
                let mut names = vec![];
                while let Some(n) = seq.next_element::<ModeName>()? {
                    names.push(n.0);
                }
                Ok(Modes::List(names))
            }
        }
        d.deserialize_any(V)
    }
}

/// One name of a `modes` list (its error says what a list holds).
struct ModeName(String);

impl<'de> Deserialize<'de> for ModeName {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = ModeName;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a mode name such as \"T_a\" or \"F_bc\"")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<ModeName, E> {
                Ok(ModeName(v.to_string()))
            }
        }
        d.deserialize_str(V)
    }
}

impl Default for Modes {
    fn default() -> Self {
        Modes::All("all".into())
    }
}

/// The `[body]` table (all keys absent: the paper's body).
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// Semiaxis a.
    pub a: Option<Dim>,
    /// Semiaxis b.
    pub b: Option<Dim>,
    /// Semiaxis c.
    pub c: Option<Dim>,
    /// Solid density.
    pub rho_s: Option<Dim>,
    /// Fluid density.
    pub rho_f: Option<Dim>,
    /// Diagonal of `M` (explicit tensors instead of an ellipsoid).
    pub m: Option<[f64; 3]>,
    /// Diagonal of `I`.
    pub i: Option<[f64; 3]>,
}

/// The `[ratio]` table.
#[derive(Clone, Debug, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct RatioSpec {
    /// Equally spaced `[start, stop, n]`.
    pub linspace: Option<(f64, f64, u64)>,
    /// Geometric `[start, stop, n]`.
    pub logspace: Option<(f64, f64, u64)>,
    /// Explicit values.
    pub values: Option<Vec<f64>>,
    /// Per mode: `n` equally spaced points inside its existence range.
    pub existence: Option<u64>,
    /// Per mode and end of its range: log-spaced points near the end.
    pub end_points: Option<u64>,
    /// Smallest relative distance of those points from the end.
    pub end_min: Option<f64>,
}

/// The `[tolerances]` table.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TolSpec {
    /// Floquet integration tolerance.
    pub rtol: Option<f64>,
    /// Integration tolerance while locating boundaries.
    pub boundary_rtol: Option<f64>,
    /// Boundary location tolerance in `r` (absolute; by default relative to each body's
    /// `2·M_max`, [`RTol::BOUNDARY_DEFAULT`](crate::plan::RTol::BOUNDARY_DEFAULT)).
    pub boundary_r_tol: Option<f64>,
}

/// The `[output]` table.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Output folder (relative to the working directory).
    pub dir: Option<PathBuf>,
}

/// A whole spec file (all keys absent: the paper's body, every mode, no ratio grid yet).
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// A name for the run (recorded in the metadata).
    pub name: Option<String>,
    /// Energy `E` (> 0), default 1.
    pub energy: Option<f64>,
    /// The modes, default all six.
    #[serde(default)]
    pub modes: Modes,
    /// The body, default the paper's.
    pub body: Option<BodySpec>,
    /// The ratio grid.
    #[serde(default)]
    pub ratio: RatioSpec,
    /// Tolerances.
    pub tolerances: Option<TolSpec>,
    /// Output.
    pub output: Option<OutputSpec>,
    /// Zone numbering (`kirchhoff zones`, `kirchhoff atlas`).
    pub zones: Option<ZonesSpec>,
    /// The bodies of a stability atlas (`kirchhoff atlas`; ignored by other commands).
    pub atlas: Option<crate::atlas::AtlasSpec>,
}

/// The `[zones]` table.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZonesSpec {
    /// Intervals narrower than this in `r` are fine windows (sub-zones): an absolute
    /// width, for one body.
    pub min_width: Option<f64>,
    /// Intervals narrower than this fraction of the narrowest existence range among the
    /// modes present in them are fine windows: scale-free, for atlases over shape and
    /// density. The default (0.01) when neither key is given.
    pub min_width_rel: Option<f64>,
}

/// A spec with its source text and path, for error locations and provenance.
#[derive(Clone, Debug)]
pub struct SpecFile {
    /// Where it was read from.
    pub path: PathBuf,
    /// The text.
    pub text: String,
    /// The parsed spec.
    pub spec: Spec,
}

/// An error in a spec's values, found while planning from plain Rust values: the table
/// (`None` for the top level), the key, and what is wrong. A [`SpecFile`] turns it into a
/// located [`SweepError::Spec`]; without a file it is a [`SweepError::Usage`] naming the
/// key.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyError {
    /// The table, e.g. `body`; `None` for a top-level key.
    pub table: Option<String>,
    /// The key.
    pub key: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl KeyError {
    /// An error at `table.key`.
    pub fn new(table: Option<&str>, key: &str, message: impl fmt::Display) -> Self {
        Self {
            table: table.map(str::to_string),
            key: key.to_string(),
            message: message.to_string(),
        }
    }

    /// `table.key` (or `key` at the top level).
    pub fn shown_key(&self) -> String {
        match &self.table {
            Some(t) => format!("{t}.{}", self.key),
            None => self.key.clone(),
        }
    }
}

impl fmt::Display for KeyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let key = self.shown_key();
        write!(
            f,
            "key `{}`: {}",
            crate::error::escape(&key),
            crate::error::escape(&self.message)
        )
    }
}

impl std::error::Error for KeyError {}

impl From<KeyError> for SweepError {
    fn from(e: KeyError) -> Self {
        SweepError::Usage(e.to_string())
    }
}

/// The text of the spec file at `path`; a file that cannot be read (missing, a folder)
/// is a bad value of the argument `spec`; a file that is not UTF-8 is a spec error at the
/// line and column of its first invalid byte. The file is recorded as an input of this
/// process: an output that would replace it is refused ([`crate::output::note_input`]).
pub fn read_spec(path: &Path) -> Result<String, SweepError> {
    crate::output::note_input(path, "the spec file");
    let bytes = std::fs::read(path).map_err(|e| {
        crate::error::argument("spec", format!("cannot read '{}': {e}", path.display()))
    })?;
    spec_text(path, bytes)
}

/// Spec bytes as text; an error at the first byte that is not UTF-8.
pub fn spec_text(path: &Path, bytes: Vec<u8>) -> Result<String, SweepError> {
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        // the valid prefix is text: its lines and columns locate the bad byte
        let prefix = std::str::from_utf8(&bytes[..at]).unwrap_or_default();
        SweepError::spec(
            path,
            line_col(prefix, at),
            key_at(prefix, at),
            format!(
                "byte 0x{:02x} is not UTF-8: a spec is UTF-8 text (TOML)",
                bytes[at]
            ),
        )
    })
}

/// 1-based line and column of a byte offset.
pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before
        .rfind('\n')
        .map_or(before.len(), |p| before.len() - p - 1)
        + 1;
    (line, col)
}

/// The part of a spec line before its comment (a `#` outside a string), trimmed.
fn code_of(line: &str) -> &str {
    let mut quote: Option<char> = None;
    for (n, c) in line.char_indices() {
        match (quote, c) {
            (None, '#') => return line[..n].trim(),
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            _ => {}
        }
    }
    line.trim()
}

/// The key assigned on a line of code (`key = …`, `a.b = …`), if it is one: a comment,
/// a table header or a value's continuation line is not a key.
fn assigned_key(code: &str) -> Option<&str> {
    let (k, _) = code.split_once('=')?;
    let k = k.trim();
    let bare = |c: char| c.is_ascii_alphanumeric() || "_-. \t\"'".contains(c);
    (!k.is_empty() && !k.starts_with('[') && k.chars().all(bare)).then_some(k)
}

/// The key on the line containing `offset` (text before `=`, outside a comment), if any.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let start = text[..offset.min(text.len())]
        .rfind('\n')
        .map_or(0, |p| p + 1);
    let line = text[start..].lines().next().unwrap_or("");
    assigned_key(code_of(line)).map(str::to_string)
}

/// The byte offset of the line assigning `key` in `table` (`None`: the top level, before
/// the first header), of the dotted `table.key = …` at the top level, or of the header
/// `[table.key]`. Comments and
/// headers inside comments are skipped; the search ends at the table's end.
fn find_key(text: &str, table: Option<&str>, key: &str) -> Option<usize> {
    let dotted = table.map(|t| format!("{t}.{key}"));
    let mut current: Option<&str> = None;
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let code = code_of(line);
        if code.starts_with('[') {
            let name = code.trim_matches(|c| c == '[' || c == ']').trim();
            let own_table = table.is_none()
                && (name == key || name.strip_prefix(key).is_some_and(|r| r.starts_with('.')));
            if dotted.as_deref() == Some(name) || own_table {
                // the key given as a table of its own, `[body.a]` (or a top-level key
                // that is a table, `[atlas]`, `[atlas.families.b]`)
                return Some(offset + line.len() - line.trim_start().len());
            }
            current = Some(name);
        } else if let Some(k) = assigned_key(code) {
            let here = (current == table && k == key)
                || (current.is_none() && dotted.as_deref() == Some(k));
            if here {
                return Some(offset + line.len() - line.trim_start().len());
            }
        }
        offset += line.len();
    }
    None
}

impl SpecFile {
    /// Reads and parses a spec; errors are usage errors with file:line:column and key
    /// (a file that cannot be read is the argument `spec`, see [`read_spec`]).
    pub fn read(path: &Path) -> Result<Self, SweepError> {
        Self::parse(path, read_spec(path)?)
    }

    /// Parses spec text (see [`SpecFile::read`]).
    pub fn parse(path: &Path, text: String) -> Result<Self, SweepError> {
        let spec = parse_toml(path, &text)?;
        Ok(Self {
            path: path.to_path_buf(),
            text,
            spec,
        })
    }

    /// Locates a [`KeyError`] from planning in this file.
    pub fn locate(&self, e: KeyError) -> SweepError {
        locate(
            &self.path,
            &self.text,
            e.table.as_deref(),
            &e.key,
            e.message,
        )
    }

    /// A usage error located at `key` in this file (see [`locate`]).
    pub fn error_at(&self, table: Option<&str>, key: &str, msg: impl fmt::Display) -> SweepError {
        locate(&self.path, &self.text, table, key, msg)
    }
}

/// A usage error located at `key` in the spec `text` read from `path`: the line that
/// assigns `key` in the table `[table]`, or, for `table = None`, at the top level before
/// the first table header (comments skipped); `1:1` if there is none.
pub fn locate(
    path: &Path,
    text: &str,
    table: Option<&str>,
    key: &str,
    msg: impl fmt::Display,
) -> SweepError {
    let pos = find_key(text, table, key);
    let shown = match table {
        Some(t) => format!("{t}.{key}"),
        None => key.to_string(),
    };
    SweepError::spec(
        path,
        pos.map_or((1, 1), |p| line_col(text, p)),
        Some(shown),
        msg.to_string(),
    )
}

/// Deserializes TOML text; a failure is one usage error line
/// `file:line:column: key `k`: message`.
pub fn parse_toml<T: serde::de::DeserializeOwned>(
    path: &Path,
    text: &str,
) -> Result<T, SweepError> {
    toml::from_str::<T>(text).map_err(|e| {
        let msg = plain_message(&e.message().replace('\n', " "));
        let ((line, column), key) = match e.span() {
            Some(s) => (
                line_col(text, s.start),
                named_key(&msg).or_else(|| key_at(text, s.start)),
            ),
            None => ((1, 1), None),
        };
        SweepError::spec(path, (line, column), key, msg.trim())
    })
}

/// The tables of the specs, as their errors name them instead of serde's `struct X`.
const TABLES: &[(&str, &str)] = &[
    ("Spec", "a spec (TOML tables and keys)"),
    (
        "BodySpec",
        "a table [body] (a, b, c, rho_s, rho_f, or m and i)",
    ),
    (
        "RatioSpec",
        "a table [ratio] (linspace, logspace, values or existence; end_points, end_min)",
    ),
    (
        "TolSpec",
        "a table [tolerances] (rtol, boundary_rtol, boundary_r_tol)",
    ),
    ("OutputSpec", "a table [output] (dir)"),
    ("ZonesSpec", "a table [zones] (min_width or min_width_rel)"),
    ("GridSpec", "a table with linspace, logspace or values"),
    (
        "AtlasSpec",
        "a table [atlas] (b_over_a, c_over_b, density_ratio, tensors, families)",
    ),
    (
        "TensorSpec",
        "a table [atlas.tensors] (m_a, m_b, m_c, i_a, i_b, i_c)",
    ),
    (
        "FamilySpec",
        "a table [atlas.families.NAME] (param, linspace, logspace or values, curves, \
         discovery_p)",
    ),
    ("EnsembleSpec", "an ensemble spec (TOML tables and keys)"),
    (
        "MemberSpec",
        "a table [[member]] (label, p, l, p_dir, l_dir, targets, vary, grid)",
    ),
    (
        "TargetSpec",
        "a table of targets (p_dot_p, energy, l_dot_p)",
    ),
];

/// A serde message without serde's internals: `struct FamilySpec` becomes what the
/// table is and holds (the list `TABLES`), an unknown struct name `a table`.
pub fn plain_message(msg: &str) -> String {
    let mut out = String::with_capacity(msg.len());
    let mut rest = msg;
    while let Some(k) = rest.find("struct ") {
        out.push_str(&rest[..k]);
        let after = &rest[k + "struct ".len()..];
        let end = after
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .unwrap_or(after.len());
        let name = &after[..end];
        match TABLES.iter().find(|(n, _)| *n == name) {
            Some((_, shown)) => out.push_str(shown),
            None if !name.is_empty() => out.push_str("a table"),
            None => out.push_str("struct "),
        }
        rest = &after[end..];
    }
    out.push_str(rest);
    out
}

/// The first `[body]` key given as a grid (for error messages), `a` if none.
pub fn first_grid_key(spec: &Spec) -> &'static str {
    spec.body.as_ref().map_or("a", BodySpec::first_grid_key)
}

impl BodySpec {
    /// The first key given as a grid (for error messages), `a` if none.
    pub fn first_grid_key(&self) -> &'static str {
        let b = self;
        [
            ("a", &b.a),
            ("b", &b.b),
            ("c", &b.c),
            ("rho_s", &b.rho_s),
            ("rho_f", &b.rho_f),
        ]
        .into_iter()
        .find(|(_, d)| matches!(d, Some(Dim::Grid(_))))
        .map_or("a", |(k, _)| k)
    }
}

/// The key named in an "unknown field `x`" or "missing field `x`" message.
fn named_key(msg: &str) -> Option<String> {
    let rest = msg
        .strip_prefix("unknown field `")
        .or_else(|| msg.strip_prefix("missing field `"))?;
    Some(rest.split('`').next()?.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        SpecFile::parse(Path::new("s.toml"), text.into())
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn parses_dims_and_rejects_unknown_keys() {
        let s = SpecFile::parse(
            Path::new("s.toml"),
            "energy = 2\n[body]\na = { linspace = [1.0, 2.0, 3] }\nb = 0.8\n[ratio]\nvalues = [1.0, 2.0]\n".into(),
        )
        .unwrap();
        let body = s.spec.body.unwrap();
        assert_eq!(body.b, Some(Dim::Value(0.8)));
        assert!(matches!(body.a, Some(Dim::Grid(_))));
        let e = err("energy = 1\n[body]\nfoo = 1\n");
        assert!(
            e.starts_with("s.toml:3:1: key `foo`: unknown field `foo`"),
            "{e}"
        );
        let e = err("energy = \"high\"\n");
        assert!(e.starts_with("s.toml:1:10: key `energy`:"), "{e}");
        assert_eq!(e.lines().count(), 1);
    }

    #[test]
    fn regress_comments_are_not_keys() {
        // issue 11, class 10: a missing field was blamed on the first line, a comment
        let e = parse_toml::<crate::ensemble::EnsembleSpec>(
            Path::new("s.toml"),
            "# An ensemble (P·P = 4): a comment\nrtol = 1e-10\n",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("s.toml:1:1: key `t_end`: missing field `t_end`"),
            "{e}"
        );
        let text = "# see [body] below; a = 1\n[ratio]\n# a = 2\nvalues = [1.0] # a = 3\n\
                    [body]\n  # a = 4\n  a = -1 # a = 5\n[zones]\nmin_width = 1\n";
        let at = |table, key| {
            locate(Path::new("s.toml"), text, table, key, "bad")
                .to_string()
                .split(" key")
                .next()
                .unwrap()
                .to_string()
        };
        assert_eq!(at(Some("body"), "a"), "s.toml:7:3:");
        assert_eq!(at(Some("ratio"), "values"), "s.toml:4:1:");
        // a key of another table is not found in this one
        assert_eq!(at(Some("ratio"), "min_width"), "s.toml:1:1:");
        assert_eq!(at(None, "a"), "s.toml:1:1:");
        // a top-level key that is a table: its header
        assert_eq!(at(None, "zones"), "s.toml:8:1:");
        assert_eq!(at(None, "zone"), "s.toml:1:1:");
        // dotted keys at the top level and sub-tables of the key
        let text = "body.b = 2\n[body.a]\nlinspace = [1.0, 2.0, 3]\n";
        let shown = locate(Path::new("s.toml"), text, Some("body"), "b", "x").to_string();
        assert!(shown.starts_with("s.toml:1:1: key `body.b`"), "{shown}");
        let shown = locate(Path::new("s.toml"), text, Some("body"), "a", "x").to_string();
        assert!(shown.starts_with("s.toml:2:1: key `body.a`"), "{shown}");
        // a '#' inside a string is not a comment
        assert_eq!(
            key_at("name = \"a#b\" # c = 1\n", 3).as_deref(),
            Some("name")
        );
        assert_eq!(key_at("  # c = 1\n", 3), None);
    }
}

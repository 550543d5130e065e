//! The paper (Oguns & Hanna, "Some explorations of Kirchhoff dynamics") as data: the
//! initial conditions printed in its figure captions (the presets of `--figure`) and the
//! default zone spec. The command line and the tests read them from here.

use crate::error::{Result, argument};
use crate::spec::SpecFile;
use kirchhoff_dynamics::State;
use serde::Deserialize;
use std::path::Path;
use std::sync::OnceLock;

/// The paper's caption data: every initial condition printed in a figure caption, with
/// the printed strings and the consistency of the printed invariants, made by
/// `tests/data/make_reference.py` (provenance inside; see `tests/data/README.md`).
pub const CAPTIONS_JSON: &str = include_str!("captions.json");

/// The default spec of `kirchhoff zones`: the paper's eleven-zone diagram (Fig.
/// "bifurcation", §3.3) for the paper's body. `sweeps/zones.toml` is the same text, for
/// users to copy (a test keeps the two equal).
pub const ZONES_SPEC: &str = include_str!("zones.toml");

/// The name under which [`ZONES_SPEC`] appears in error messages and provenance.
pub const ZONES_SPEC_NAME: &str = "sweeps/zones.toml (built in)";

/// The default zone spec, parsed.
pub fn zones_spec() -> SpecFile {
    SpecFile::parse(Path::new(ZONES_SPEC_NAME), ZONES_SPEC.to_string())
        .expect("the built-in zone spec parses (tested)")
}

/// One initial condition printed in a figure caption of the paper.
#[derive(Clone, Debug, Deserialize)]
pub struct Preset {
    /// The figure's LaTeX label, e.g. `tcflipreg`.
    pub figure: String,
    /// The curve's label (a colour, panel-prefixed for `zone2fol`), `main` if alone.
    pub label: String,
    /// The zone as printed (`null` for the pure-mode figures).
    pub zone: Option<i64>,
    /// Printed `P`.
    pub p: [f64; 3],
    /// Printed `L`.
    pub l: [f64; 3],
    /// Printed `P·P`.
    pub p_dot_p: f64,
    /// Printed `L·P`.
    pub l_dot_p: f64,
    /// Printed `E`.
    pub energy: f64,
    /// Printed ratio (the paper's `P·P/(E M_s)` axis, numerically `P·P/E`).
    pub ratio: Option<f64>,
    /// The printed strings (they carry the number of decimals).
    pub printed_text: PrintedText,
    /// Per printed quantity: does the computed value round to the printed one.
    pub consistent: std::collections::BTreeMap<String, bool>,
    /// Explanation of mismatches, if any.
    pub note: Option<String>,
}

/// Printed strings of a caption IC.
#[derive(Clone, Debug, Deserialize)]
pub struct PrintedText {
    /// Components of `P` as printed.
    pub p: [String; 3],
    /// Components of `L` as printed.
    pub l: [String; 3],
}

impl Preset {
    /// The state `(P, L)`.
    pub fn state(&self) -> State {
        [
            self.p[0], self.p[1], self.p[2], self.l[0], self.l[1], self.l[2],
        ]
    }

    /// `figure:label` with the label normalised (lower case, letters and digits).
    pub fn id(&self) -> String {
        format!("{}:{}", self.figure, normalize(&self.label))
    }

    /// Whether the printed `P·P`, `L·P` and `E` are all consistent with the printed IC.
    pub fn invariants_consistent(&self) -> bool {
        ["p_dot_p", "l_dot_p", "energy"]
            .iter()
            .all(|k| self.consistent.get(*k).copied().unwrap_or(true))
    }
}

#[derive(Deserialize)]
struct CaptionsFile {
    entries: Vec<serde_json::Value>,
}

/// Lower case letters and digits only: `(a) reddish-brown` → `areddishbrown`.
pub fn normalize(s: &str) -> String {
    s.chars()
        .filter(|c| c.is_ascii_alphanumeric())
        .map(|c| c.to_ascii_lowercase())
        .collect()
}

/// Every caption initial condition, in caption order.
pub fn presets() -> &'static [Preset] {
    static P: OnceLock<Vec<Preset>> = OnceLock::new();
    P.get_or_init(|| {
        let f: CaptionsFile =
            serde_json::from_str(CAPTIONS_JSON).expect("captions.json is valid JSON");
        f.entries
            .into_iter()
            .filter(|e| e["kind"] == "initial_condition")
            .map(|e| serde_json::from_value(e).expect("caption entry matches Preset"))
            .collect()
    })
}

/// The preset named `NAME[:LABEL]` (figure label, then the curve label normalised as
/// in [`normalize`]; a unique substring of the label is enough; the label may be
/// omitted when the figure has one initial condition). Errors are the argument `figure`.
pub fn find_preset(spec: &str) -> Result<&'static Preset> {
    let (fig, label) = match spec.split_once(':') {
        Some((f, l)) => (f.trim(), Some(normalize(l))),
        None => (spec.trim(), None),
    };
    let all = presets();
    let of_fig: Vec<&Preset> = all
        .iter()
        .filter(|p| p.figure.eq_ignore_ascii_case(fig))
        .collect();
    if of_fig.is_empty() {
        let mut figs: Vec<&str> = all.iter().map(|p| p.figure.as_str()).collect();
        figs.dedup();
        return Err(argument(
            "figure",
            format!(
                "unknown figure '{fig}'; the captions have: {}",
                figs.join(", ")
            ),
        ));
    }
    let labels = || {
        of_fig
            .iter()
            .map(|p| normalize(&p.label))
            .collect::<Vec<_>>()
            .join(", ")
    };
    match label {
        None if of_fig.len() == 1 => Ok(of_fig[0]),
        None => Err(argument(
            "figure",
            format!(
                "{fig} has {} initial conditions: use {fig}:LABEL with LABEL one of {}",
                of_fig.len(),
                labels()
            ),
        )),
        Some(l) => {
            if let Some(p) = of_fig.iter().find(|p| normalize(&p.label) == l) {
                return Ok(p);
            }
            let hits: Vec<&&Preset> = of_fig
                .iter()
                .filter(|p| normalize(&p.label).contains(&l))
                .collect();
            match hits.as_slice() {
                [one] => Ok(one),
                _ => Err(argument(
                    "figure",
                    format!("{fig} has no unique label '{l}'; labels: {}", labels()),
                )),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regress_built_in_zone_spec_is_the_committed_file() {
        let committed = include_str!("../../../../sweeps/zones.toml");
        assert_eq!(
            ZONES_SPEC, committed,
            "sweeps/zones.toml and the built-in spec differ"
        );
        assert!(crate::plan::Plan::from_spec(&zones_spec(), None).is_ok());
    }

    #[test]
    fn presets_parse() {
        assert!(presets().len() > 40);
        assert_eq!(find_preset("tcflipreg").unwrap().figure, "tcflipreg");
    }
}

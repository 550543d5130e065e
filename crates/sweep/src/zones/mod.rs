//! The stability diagram (paper Fig. "bifurcation", §3.3): every mode swept over its
//! existence range (uniform in `r` and log-spaced near every end), every change of
//! stability located by root finding, the closed-form limits merged in, and the zones
//! numbered in order of `r`.
//!
//! Zones: the cuts (existence limits, tumble/flutter transitions, stability boundaries)
//! split `(0, r_max)` into intervals with a constant character (which modes exist, which
//! are unstable). Intervals narrower than the [`WindowRule`] allows are fine windows (sub-zones
//! such as `9a`), attached to the zone they lie in; what remains, with neighbours of equal
//! character merged, are the numbered zones. A zone's range covers its windows, so the
//! zones tile `(0, r_max)` and the windows are listed inside them. For the paper's body this gives its eleven
//! zones with the characters of §3.3 and §5 (tested).
//!
//! A point that failed (`status = failed`, e.g. its work budget spent) never counts as
//! stable: the stretch between the evaluated samples around it is unknown for its mode
//! (no boundary is claimed inside; if the samples on either side differ in stability, a
//! boundary lies in the stretch, its location unknown), and so is an interval whose
//! character cannot be evaluated. The zones there list the mode in [`Zone::unknown`], each
//! such stretch has a [`Warning::UnknownStability`], and the map [`ZoneMap::is_partial`].

use crate::error::Num;
use crate::evaluate::{Row, RowStatus};

mod brackets;
mod crossings;
mod numbering;
mod unknown;
use crate::plan::{Plan, RatioGrid};
use crate::progress::{Progress, Silent};
use crate::spec::SpecFile;
use brackets::{brackets, finish_brackets};
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_floquet::{FloquetError, FloquetOptions};
use numbering::number_zones;
use rayon::prelude::*;

/// What a boundary is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum BoundaryKind {
    /// An end of a mode's existence range (`2M_i`, `2M_k`) that is not a transition.
    Existence,
    /// The tumble/flutter transition (separatrix) `2M_i`.
    Transition,
    /// A change of stability, `Tr C = 3` or `−1`.
    Stability,
}

impl BoundaryKind {
    /// `existence`, `transition` or `stability`, as the tables write it.
    pub fn as_str(&self) -> &'static str {
        match self {
            BoundaryKind::Existence => "existence",
            BoundaryKind::Transition => "transition",
            BoundaryKind::Stability => "stability",
        }
    }
}

/// A boundary in `r`.
#[derive(Clone, Debug, PartialEq)]
pub struct Boundary {
    /// The mode.
    pub mode: Mode,
    /// Its name for this body.
    pub mode_name: &'static str,
    /// `r` of the boundary.
    pub r: f64,
    /// Existence limit, transition or stability boundary.
    pub kind: BoundaryKind,
    /// Trace level of a stability boundary (3 or −1).
    pub level: Option<f64>,
    /// Bracket width left by the root finder.
    pub bracket: Option<f64>,
    /// Offset `h` of the independent check.
    pub check_offset: Option<f64>,
    /// `Tr C − level` at `r − h`.
    pub check_below: Option<f64>,
    /// `Tr C − level` at `r + h`.
    pub check_above: Option<f64>,
}

/// A zone or fine window.
#[derive(Clone, Debug, PartialEq)]
pub struct Zone {
    /// `1`, `2`, … or `9a` for a fine window inside zone 9.
    pub zone: String,
    /// The zone number (also for windows).
    pub number: u32,
    /// Whether this is a fine window (sub-zone).
    pub window: bool,
    /// Lower end in `r`.
    pub r_lo: f64,
    /// Upper end in `r`.
    pub r_hi: f64,
    /// Names of the modes that exist.
    pub present: Vec<&'static str>,
    /// Names of the modes that are unstable.
    pub unstable: Vec<&'static str>,
    /// Names of the modes present whose stability is unknown here (points failed or
    /// could not be evaluated: [`Warning::UnknownStability`]); they are in neither
    /// `unstable` nor counted as stable.
    pub unknown: Vec<&'static str>,
}

/// Something the zone finder noticed and did not act on.
#[derive(Clone, Debug, PartialEq)]
pub enum Warning {
    /// A bracket of a stability change found in the sweep (at the sweep's tolerance) that
    /// root finding at the boundary tolerance did not confirm; no boundary was recorded.
    UnconfirmedBracket {
        /// The mode's name.
        mode: &'static str,
        /// The level, 3 or −1.
        level: f64,
        /// The bracket.
        lo: f64,
        /// The bracket.
        hi: f64,
        /// Why root finding failed.
        reason: String,
    },
    /// A mode's stability is unknown in `[lo, hi]`: points there failed (`status =
    /// failed`, e.g. the work budget spent), or a root or window search there could not
    /// evaluate its points. The zones inside list the mode in [`Zone::unknown`].
    UnknownStability {
        /// The mode's name.
        mode: &'static str,
        /// The stretch in `r`.
        lo: f64,
        /// The stretch in `r`.
        hi: f64,
        /// What failed there.
        cause: String,
        /// The levels of `Tr C` (3, −1) that the evaluated points at `lo` and `hi` lie on
        /// opposite sides of: a stability boundary lies in `[lo, hi]`, its location
        /// unknown.
        hidden: Vec<f64>,
    },
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Warning::UnconfirmedBracket {
                mode,
                level,
                lo,
                hi,
                reason,
            } => write!(
                f,
                "{mode}: no boundary Tr C = {level} confirmed in [{lo}, {hi}]: {reason}"
            ),
            Warning::UnknownStability {
                mode,
                lo,
                hi,
                cause,
                hidden,
            } => {
                write!(
                    f,
                    "{mode}: stability unknown for r in [{lo}, {hi}]: {cause}"
                )?;
                for level in hidden {
                    write!(
                        f,
                        "; Tr C = {level} is crossed in it (a stability boundary, location \
                         unknown)"
                    )?;
                }
                Ok(())
            }
        }
    }
}

/// Which intervals are fine windows (sub-zones such as `9a`) rather than zones.
///
/// `r = P·P/E` has units of mass, so an absolute width in `r` means different things for
/// a light flat body (whose `F_cb` range may be 0.04 wide) and a heavy one (ranges of 10
/// and more). The relative rule is scale-free: an interval is a window when it is
/// narrower than a fraction of the narrowest existence range among the modes present in
/// it, so it is unchanged when the body is scaled or made denser uniformly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WindowRule {
    /// Narrower than this width in `r` (`[zones] min_width`).
    Absolute(f64),
    /// Narrower than this fraction of the narrowest existence range of the modes present
    /// (`[zones] min_width_rel`).
    Relative(f64),
}

impl WindowRule {
    /// The default: 1 % of the narrowest existence range present (for the paper's body
    /// the same eleven zones and eight windows as its absolute 0.01, tested).
    pub const DEFAULT: WindowRule = WindowRule::Relative(0.01);

    /// The width below which an interval whose narrowest present existence range is
    /// `narrowest` wide is a window.
    pub fn threshold(&self, narrowest: f64) -> f64 {
        match *self {
            WindowRule::Absolute(w) => w,
            WindowRule::Relative(f) if narrowest.is_finite() => f * narrowest,
            WindowRule::Relative(_) => 0.0,
        }
    }

    /// The spec key and value, as the tables' metadata records them.
    pub fn metadata(&self) -> (String, String) {
        match *self {
            WindowRule::Absolute(w) => ("min_width".into(), w.to_string()),
            WindowRule::Relative(f) => ("min_width_rel".into(), f.to_string()),
        }
    }
}

impl From<f64> for WindowRule {
    /// An absolute width in `r`.
    fn from(w: f64) -> Self {
        WindowRule::Absolute(w)
    }
}

/// What the zone finder keeps of one sweep row: all the bracket search and the figure
/// need (the rows themselves, ≈ 0.9 kB each, go to a sink as they are computed:
/// [`zone_map_streaming`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// The mode.
    pub mode: Mode,
    /// `r = P·P/E`.
    pub ratio: f64,
    /// Whether the point was evaluated ([`RowStatus::Ok`]). A zone map's points all lie
    /// inside their mode's existence range, so a sample that is not `ok` failed: the
    /// mode's stability is unknown around it ([`Warning::UnknownStability`]).
    pub ok: bool,
    /// `Tr C`.
    pub trace: Option<f64>,
    /// The uncertainty of `Tr C`.
    pub trace_tol: Option<f64>,
    /// `λ = μ/τ`.
    pub lambda: Option<f64>,
}

impl From<&Row> for Sample {
    fn from(r: &Row) -> Self {
        Sample {
            mode: r.mode,
            ratio: r.ratio,
            ok: r.status == RowStatus::Ok,
            trace: r.trace,
            trace_tol: r.trace_tol,
            lambda: r.lambda,
        }
    }
}

/// Everything `kirchhoff zones` computes.
#[derive(Clone, Debug)]
pub struct ZoneMap {
    /// The sweep's samples, in the rows' order.
    pub samples: Vec<Sample>,
    /// All boundaries, sorted by `r` then mode.
    pub boundaries: Vec<Boundary>,
    /// Zones and windows in order of `r`.
    pub zones: Vec<Zone>,
    /// What was noticed and not acted on, in a fixed order.
    pub warnings: Vec<Warning>,
}

impl ZoneMap {
    /// Whether the map is partial: some zone or window has a mode whose stability is
    /// unknown ([`Zone::unknown`], each with a [`Warning::UnknownStability`]).
    pub fn is_partial(&self) -> bool {
        self.zones.iter().any(|z| !z.unknown.is_empty())
    }
}

/// Checks that the zone map of `plan` fits the memory budget (every point's [`Sample`] is
/// kept, budgeted at [`crate::limits::ZONE_POINT_BYTES`] each), counting its points without expanding the
/// grid; the error is located at the ratio grid's key.
pub fn check_size(plan: &Plan) -> Result<(), crate::spec::KeyError> {
    let per_mode = match &plan.ratio {
        crate::plan::RatioGrid::Existence { n, end_points, .. } => {
            (*n as u64).saturating_add((*end_points as u64).saturating_mul(2))
        }
        crate::plan::RatioGrid::Global(v) => v.len() as u64,
    };
    let points = plan.bodies.iter().fold(0u64, |t, b| {
        t.saturating_add((b.modes.len() as u64).saturating_mul(per_mode))
    });
    crate::limits::check_rows(points, crate::limits::ZONE_POINT_BYTES, "points").map_err(|e| {
        let key = match &plan.ratio {
            crate::plan::RatioGrid::Existence { .. } => "existence",
            crate::plan::RatioGrid::Global(_) => "values",
        };
        crate::spec::KeyError::new(Some("ratio"), key, e)
    })
}

/// Checks that a plan can be made into a zone map, as `kirchhoff zones` requires, with
/// errors located in `spec`: one body, the ratios sampled over every mode's existence
/// range (`existence = n`), at least one mode with a non-empty range, a valid
/// `[zones] min_width` or `min_width_rel`, and a size within the memory budget
/// ([`check_size`]). Returns the window rule (default [`WindowRule::DEFAULT`]).
pub fn check_zone_plan(spec: &SpecFile, plan: &Plan) -> crate::Result<WindowRule> {
    if plan.bodies.len() != 1 {
        return Err(spec.error_at(
            Some("body"),
            crate::spec::first_grid_key(&spec.spec),
            format!("zones needs one body, the spec has {}", plan.bodies.len()),
        ));
    }
    if !matches!(plan.ratio, RatioGrid::Existence { .. }) {
        return Err(spec.error_at(
            Some("ratio"),
            "existence",
            "zones samples every mode over its existence range: use existence = n",
        ));
    }
    let rule = window_rule(spec)?;
    let bp = &plan.bodies[0];
    if bp.modes.iter().all(|m| {
        let (lo, hi) = m.existence(&bp.body);
        hi <= lo
    }) {
        return Err(spec.error_at(
            None,
            "modes",
            "none of the modes exists for this body (empty existence ranges)",
        ));
    }
    check_size(plan).map_err(|e| spec.locate(e))?;
    Ok(rule)
}

/// The spec's `[zones]` window rule, checked: at most one of `min_width` (a finite
/// number >= 0) and `min_width_rel` (a finite number in [0, 1)).
pub fn window_rule(spec: &SpecFile) -> crate::Result<WindowRule> {
    let z = spec.spec.zones.as_ref();
    let abs = z.and_then(|z| z.min_width);
    let rel = z.and_then(|z| z.min_width_rel);
    match (abs, rel) {
        (Some(_), Some(_)) => Err(spec.error_at(
            Some("zones"),
            "min_width_rel",
            "give either min_width (absolute, in r) or min_width_rel (relative), not both",
        )),
        (Some(w), None) if !(w.is_finite() && w >= 0.0) => Err(spec.error_at(
            Some("zones"),
            "min_width",
            format!("{}: must be a finite number >= 0", Num(w)),
        )),
        (Some(w), None) => Ok(WindowRule::Absolute(w)),
        (None, Some(f)) if !(f.is_finite() && (0.0..1.0).contains(&f)) => Err(spec.error_at(
            Some("zones"),
            "min_width_rel",
            format!("{}: must be a finite number in [0, 1)", Num(f)),
        )),
        (None, Some(f)) => Ok(WindowRule::Relative(f)),
        (None, None) => Ok(WindowRule::DEFAULT),
    }
}

/// Computes the zone map of the plan's single body, silently.
pub fn zone_map(plan: &Plan, rule: impl Into<WindowRule>) -> crate::Result<ZoneMap> {
    zone_map_with(plan, rule, &Silent)
}

/// Computes the zone map of the plan's single body, reporting the sweep and the root
/// finding as two phases (`sweep`, `boundaries`) to `progress`; the sweep rows are
/// dropped as they are computed.
pub fn zone_map_with(
    plan: &Plan,
    rule: impl Into<WindowRule>,
    progress: &dyn Progress,
) -> crate::Result<ZoneMap> {
    zone_map_streaming(plan, rule, progress, |_| Ok(()))
}

/// As [`zone_map_with`], handing the sweep rows to `on_rows` batch by batch in input
/// order ([`crate::evaluate::evaluate_batches`]: batches of
/// [`crate::evaluate::BATCH`] points, consumed while the next is computed), so that
/// memory holds two batches of rows and one [`Sample`] per point however large the grid.
/// The zone map does not depend on the batching (every point's numbers are
/// independent of the batch it is evaluated in).
pub fn zone_map_streaming(
    plan: &Plan,
    rule: impl Into<WindowRule>,
    progress: &dyn Progress,
    mut on_rows: impl FnMut(Vec<Row>) -> crate::Result<()> + Send,
) -> crate::Result<ZoneMap> {
    check_size(plan)?;
    let mut samples: Vec<Sample> = Vec::with_capacity(plan.point_count());
    // the first error of each mode's failed points, for the warnings
    let mut errors: Vec<(Mode, String)> = vec![];
    progress.begin(plan.point_count() as u64, "sweep");
    let swept = crate::evaluate::evaluate_batches(
        plan,
        plan.point_chunks(crate::evaluate::BATCH),
        progress,
        |rows| {
            for r in rows.iter().filter(|r| r.status == RowStatus::Failed) {
                if !errors.iter().any(|(m, _)| *m == r.mode) {
                    errors.push((r.mode, r.error.clone().unwrap_or_default()));
                }
            }
            samples.extend(rows.iter().map(Sample::from));
            on_rows(rows)
        },
    );
    progress.end();
    swept?;
    crate::progress::check(progress)?;
    analyse(plan, rule.into(), samples, &errors, progress)
}

/// The zone map of the plan's single body from its sweep's `samples` (one per point of
/// the plan's grid, as [`zone_map_streaming`] collects them, in any order), e.g. read
/// back from a `stability.parquet`: the boundaries located by root finding, the zones
/// numbered. A sample that is not `ok` failed: its mode's stability is unknown around
/// it ([`Warning::UnknownStability`]).
pub fn zone_map_from_samples(
    plan: &Plan,
    rule: impl Into<WindowRule>,
    samples: Vec<Sample>,
    progress: &dyn Progress,
) -> crate::Result<ZoneMap> {
    check_size(plan)?;
    analyse(plan, rule.into(), samples, &[], progress)
}

/// The zone finder proper, on the sweep's samples; `errors` holds the first error of
/// each mode's failed samples (quoted in the warnings).
fn analyse(
    plan: &Plan,
    rule: WindowRule,
    samples: Vec<Sample>,
    errors: &[(Mode, String)],
    progress: &dyn Progress,
) -> crate::Result<ZoneMap> {
    let bp = &plan.bodies[0];
    let body = &bp.body;
    let bopts = FloquetOptions::with_rtol(plan.boundary_rtol);
    // stability crossings per mode: sign changes between samples, and windows between
    // samples found by extremum searches, all searches advancing together (batched);
    // only inside runs of evaluated samples: failed samples make unknown stretches
    type Brackets = Vec<(f64, f64, f64)>;
    type PerMode = (
        Mode,
        Brackets,
        Vec<brackets::Candidate>,
        Vec<unknown::Stretch>,
    );
    let per_mode: Vec<PerMode> = bp
        .modes
        .par_iter()
        .map(|&m| {
            let mut mr: Vec<&Sample> = samples.iter().filter(|r| r.mode == m).collect();
            mr.sort_by(|a, b| a.ratio.total_cmp(&b.ratio));
            let stretches = unknown::failed_stretches(&mr, m.existence(body));
            let (mut signs, mut candidates) = (vec![], vec![]);
            for run in unknown::known_runs(&mr) {
                let (s, c) = brackets(run, &bopts);
                signs.extend(s);
                candidates.extend(c);
            }
            (m, signs, candidates, stretches)
        })
        .collect();
    let mut unknowns: Vec<(Mode, f64, f64)> = vec![];
    let mut warnings = vec![];
    for (m, _, _, stretches) in &per_mode {
        let total = samples.iter().filter(|s| s.mode == *m).count();
        let first = errors
            .iter()
            .find(|(e, _)| e == m)
            .map_or(String::new(), |(_, e)| format!(" (the first: {e})"));
        for s in stretches {
            unknowns.push((*m, s.lo, s.hi));
            warnings.push(Warning::UnknownStability {
                mode: m.label(body),
                lo: s.lo,
                hi: s.hi,
                cause: format!(
                    "{} of the mode's {total} sweep points in it failed{first}",
                    s.failed
                ),
                hidden: s.hidden.clone(),
            });
        }
    }
    let searches: Vec<(Mode, brackets::Extreme)> = per_mode
        .iter()
        .flat_map(|(m, _, cs, _)| cs.iter().map(move |c| (*m, c.search())))
        .collect();
    let mut extremes = crossings::find_extremes(body, searches, &bopts, progress).into_iter();
    crate::progress::check(progress)?;
    let mut jobs: Vec<(Mode, f64, f64, f64)> = vec![];
    for (m, signs, cs, _) in per_mode {
        let x: Vec<Option<(f64, f64)>> = extremes.by_ref().take(cs.len()).collect();
        // a window search that could not evaluate its points cannot say whether a
        // window opens between its samples: unknown there, not stable
        for (c, _) in cs.iter().zip(&x).filter(|(_, x)| x.is_none()) {
            unknowns.push((m, c.lo, c.hi));
            warnings.push(Warning::UnknownStability {
                mode: m.label(body),
                lo: c.lo,
                hi: c.hi,
                cause: format!(
                    "the search for a window of Tr C = {} between samples failed to evaluate \
                     a point (at boundary_rtol = {})",
                    c.level, plan.boundary_rtol
                ),
                hidden: vec![],
            });
        }
        jobs.extend(
            finish_brackets(signs, &cs, &x)
                .into_iter()
                .map(move |(lo, hi, level)| (m, lo, hi, level)),
        );
    }
    progress.begin(jobs.len() as u64, "boundaries");
    let r_tol = plan.boundary_r_tol.at(body);
    let crossings = if r_tol >= 0.0 && r_tol.is_finite() {
        crossings::find_crossings(body, &jobs, r_tol, &bopts, progress)
    } else {
        let e = FloquetError::InvalidOption {
            name: "r_tol",
            value: r_tol,
            allowed: "a finite number >= 0",
        };
        vec![Some(Err(e)); jobs.len()]
    };
    progress.end();
    crate::progress::check(progress)?;
    let mut boundaries = vec![];
    for (&(m, lo, hi, level), c) in jobs.iter().zip(crossings) {
        match c {
            Some(Ok(c)) => boundaries.push(Boundary {
                mode: m,
                mode_name: m.label(body),
                r: c.ratio,
                kind: BoundaryKind::Stability,
                level: Some(level),
                bracket: Some(c.bracket),
                check_offset: None,
                check_below: None,
                check_above: None,
            }),
            // a bracket from the sweep (at rtol) that the tighter boundary tolerance
            // does not confirm is reported, not dropped silently
            Some(Err(e @ FloquetError::NoBracket { .. })) => {
                warnings.push(Warning::UnconfirmedBracket {
                    mode: m.label(body),
                    level,
                    lo,
                    hi,
                    reason: e.to_string(),
                })
            }
            // a search that failed to evaluate a point: the boundary lies in the
            // bracket, where exactly is unknown
            Some(Err(e)) => {
                unknowns.push((m, lo, hi));
                warnings.push(Warning::UnknownStability {
                    mode: m.label(body),
                    lo,
                    hi,
                    cause: format!("root finding failed: {e}"),
                    hidden: vec![level],
                });
            }
            None => warnings.push(Warning::UnconfirmedBracket {
                mode: m.label(body),
                level,
                lo,
                hi,
                reason: "interrupted".into(),
            }),
        }
    }
    // independent check on both sides: h = 1.4e-9·2M_max (1.01e-8 on the paper's body:
    // relative, so that it scales with r), or a quarter of the distance to the nearest
    // other boundary of the same mode where windows are narrower, or half the distance
    // to the nearer end of the mode's existence range (boundaries within h of a
    // separatrix keep a check inside the range)
    let h_max = 1.4e-9 * crate::plan::two_m_max(body);
    let offsets: Vec<f64> = boundaries
        .iter()
        .map(|b| {
            let nearest = boundaries
                .iter()
                .filter(|o| o.mode == b.mode && o.r != b.r)
                .map(|o| (o.r - b.r).abs())
                .fold(f64::INFINITY, f64::min);
            let (lo, hi) = b.mode.existence(body);
            let to_end = (b.r - lo).min(hi - b.r);
            h_max.min(0.25 * nearest).min(0.5 * to_end)
        })
        .collect();
    let sides: Vec<(Mode, f64, f64)> = boundaries
        .iter()
        .zip(&offsets)
        .flat_map(|(b, &h)| {
            let level = b.level.unwrap_or(3.0);
            [(b.mode, b.r - h, level), (b.mode, b.r + h, level)]
        })
        .collect();
    let checks = crossings::trace_minus_many(body, &sides, &bopts, progress);
    // (a check cut short by an interruption is not a missing check)
    crate::progress::check(progress)?;
    for ((b, &h), c) in boundaries.iter_mut().zip(&offsets).zip(checks.chunks(2)) {
        b.check_offset = Some(h);
        b.check_below = c[0].as_ref().ok().copied();
        b.check_above = c[1].as_ref().ok().copied();
    }
    // closed-form limits
    for &m in &bp.modes {
        let (lo, hi) = m.existence(body);
        let name = m.label(body);
        let t = m.transition(body);
        for r in [lo, hi] {
            if r > 0.0 {
                let kind = if r == t {
                    BoundaryKind::Transition
                } else {
                    BoundaryKind::Existence
                };
                boundaries.push(Boundary {
                    mode: m,
                    mode_name: name,
                    r,
                    kind,
                    level: None,
                    bracket: None,
                    check_offset: None,
                    check_below: None,
                    check_above: None,
                });
            }
        }
    }
    boundaries.sort_by(|a, b| a.r.total_cmp(&b.r).then(a.mode_name.cmp(b.mode_name)));
    let (zones, more) = number_zones(plan, body, &bp.modes, &boundaries, &unknowns, rule);
    warnings.extend(more);
    Ok(ZoneMap {
        samples,
        boundaries,
        zones,
        warnings,
    })
}

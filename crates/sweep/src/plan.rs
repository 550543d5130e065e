//! From a parsed spec to a validated plan of indexed points, before any work is done.

use crate::error::{Num, SweepError};
use crate::spec::{BodySpec, Dim, GridSpec, KeyError, Modes, Spec, SpecFile};
use kirchhoff_dynamics::planar::Mode;
use kirchhoff_dynamics::{Body, Ellipsoid};
use std::path::PathBuf;

/// One body of the plan (a point of the body grid).
#[derive(Clone, Debug)]
pub struct BodyPoint {
    /// Index in the body grid (row major over a, b, c, rho_s, rho_f).
    pub index: usize,
    /// The ellipsoid, if the body is one.
    pub ellipsoid: Option<Ellipsoid>,
    /// The body.
    pub body: Body,
    /// The modes to evaluate, in the spec's order.
    pub modes: Vec<Mode>,
}

/// A tolerance in `r = P·P/E` (which has the units of a mass): absolute, as a spec's
/// `boundary_r_tol` is, or relative to each body's `2·M_max` (the largest ratio of any
/// motion, `E ≥ P·P/(2M_max)`), as the defaults are, so that scaling a body's densities
/// or size scales the tolerance with its `r`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RTol {
    /// In `r`.
    Absolute(f64),
    /// Times `2·M_max` of each body.
    Relative(f64),
}

impl RTol {
    /// The default of `boundary_r_tol`: `1.4e-12 · 2M_max` (`1.01e-11` on the paper's
    /// body, where `2M_max = 7.2118`: the former absolute default `1e-11`).
    pub const BOUNDARY_DEFAULT: RTol = RTol::Relative(1.4e-12);

    /// The tolerance in `r` for `body`.
    pub fn at(&self, body: &Body) -> f64 {
        match *self {
            RTol::Absolute(v) => v,
            RTol::Relative(f) => f * two_m_max(body),
        }
    }

    /// The number given (absolute or relative).
    pub fn value(&self) -> f64 {
        match *self {
            RTol::Absolute(v) | RTol::Relative(v) => v,
        }
    }
}

impl std::fmt::Display for RTol {
    /// `1e-11` (absolute) or `1.4e-12*2M_max` (relative).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RTol::Absolute(v) => write!(f, "{v}"),
            RTol::Relative(v) => write!(f, "{v}*2M_max"),
        }
    }
}

/// `2·M_max`: twice the largest diagonal entry of `M`, the largest ratio `r` of any motion
/// of `body` (the scale of `r`).
pub fn two_m_max(body: &Body) -> f64 {
    2.0 * body.m_diag().into_iter().fold(0.0f64, f64::max)
}

/// How ratios are chosen.
#[derive(Clone, Debug, PartialEq)]
pub enum RatioGrid {
    /// The same ratios for every mode (points outside a mode's range become `absent` rows).
    Global(Vec<f64>),
    /// Per mode over its existence range: `n` equally spaced interior points, plus
    /// `end_points` log-spaced points near each end down to `end_min` (relative).
    Existence {
        /// Interior points.
        n: usize,
        /// Points near each end.
        end_points: usize,
        /// Closest relative distance to an end.
        end_min: f64,
    },
}

/// A validated plan.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Run name.
    pub name: String,
    /// The bodies.
    pub bodies: Vec<BodyPoint>,
    /// Energy `E`.
    pub energy: f64,
    /// The ratio grid.
    pub ratio: RatioGrid,
    /// Floquet tolerance.
    pub rtol: f64,
    /// Tolerance while root finding.
    pub boundary_rtol: f64,
    /// Boundary location tolerance in `r`: a spec's `boundary_r_tol` (absolute), by
    /// default [`RTol::BOUNDARY_DEFAULT`] (relative to each body's `2·M_max`).
    pub boundary_r_tol: RTol,
    /// Output folder.
    pub out_dir: PathBuf,
}

/// One point to evaluate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    /// Row index (input order).
    pub index: usize,
    /// Index into [`Plan::bodies`].
    pub body: usize,
    /// The mode.
    pub mode: Mode,
    /// `r = P·P/E`.
    pub ratio: f64,
}

/// The number of values a grid gives, without expanding it (0 for a grid that
/// [`expand`] refuses for giving none or several kinds).
pub fn grid_len(g: &GridSpec) -> u64 {
    match (g.linspace, g.logspace, &g.values) {
        (Some((_, _, n)), None, None) | (None, Some((_, _, n)), None) => n,
        (None, None, Some(v)) => v.len() as u64,
        _ => 0,
    }
}

/// The values of a grid (`linspace`, `logspace` or `values`), checked; errors name
/// `table.key`.
pub fn expand(table: &str, key: &str, g: &GridSpec) -> Result<Vec<f64>, KeyError> {
    let given = [
        g.linspace.is_some(),
        g.logspace.is_some(),
        g.values.is_some(),
    ];
    if given.iter().filter(|b| **b).count() != 1 {
        return Err(KeyError::new(
            Some(table),
            key,
            "give exactly one of linspace = [start, stop, n], logspace = [start, stop, n], values = [...]",
        ));
    }
    let v = if let Some((a, b, n)) = g.linspace {
        check_range(table, key, a, b, n, false)?;
        let n = n as usize;
        (0..n)
            .map(|k| {
                if n == 1 {
                    a
                } else {
                    a + (b - a) * k as f64 / (n - 1) as f64
                }
            })
            .collect()
    } else if let Some((a, b, n)) = g.logspace {
        check_range(table, key, a, b, n, true)?;
        let n = n as usize;
        (0..n)
            .map(|k| {
                if n == 1 {
                    a
                } else {
                    (a.ln() + (b.ln() - a.ln()) * k as f64 / (n - 1) as f64).exp()
                }
            })
            .collect()
    } else {
        let v = g.values.clone().unwrap_or_default();
        if v.is_empty() {
            return Err(KeyError::new(Some(table), key, "values is empty"));
        }
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(KeyError::new(
                Some(table),
                key,
                format!("value {} is not finite", Num(*x)),
            ));
        }
        v
    };
    Ok(v)
}

fn check_range(table: &str, key: &str, a: f64, b: f64, n: u64, log: bool) -> Result<(), KeyError> {
    if !(a.is_finite() && b.is_finite()) {
        return Err(KeyError::new(
            Some(table),
            key,
            "start and stop must be finite",
        ));
    }
    if n == 0 || n > 100_000_000 {
        return Err(KeyError::new(
            Some(table),
            key,
            format!("n = {n}: allowed 1 ..= 100000000"),
        ));
    }
    if b < a || (n > 1 && a == b) {
        return Err(KeyError::new(
            Some(table),
            key,
            format!(
                "start {} must be below stop {} (grids run upwards)",
                Num(a),
                Num(b)
            ),
        ));
    }
    if log && a <= 0.0 {
        return Err(KeyError::new(Some(table), key, "logspace needs start > 0"));
    }
    Ok(())
}

fn positive(table: Option<&str>, key: &str, v: f64) -> Result<f64, KeyError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(KeyError::new(
            table,
            key,
            format!("{}: must be a finite number > 0", Num(v)),
        ))
    }
}

/// The values of a `[body]` key (one number or a grid), each a finite number > 0.
pub fn dim_values(key: &str, d: &Option<Dim>, default: f64) -> Result<Vec<f64>, KeyError> {
    let v = match d {
        None => vec![default],
        Some(Dim::Value(x)) => vec![*x],
        Some(Dim::Grid(g)) => expand("body", key, g)?,
    };
    for x in &v {
        positive(Some("body"), key, *x)?;
    }
    Ok(v)
}

fn modes_for(spec: &Spec, body: &Body) -> Result<Vec<Mode>, KeyError> {
    match &spec.modes {
        Modes::All(s) if s == "all" => Ok(Mode::ALL.to_vec()),
        Modes::All(s) => Err(KeyError::new(
            None,
            "modes",
            format!("'{s}': use \"all\" or a list of mode names"),
        )),
        Modes::List(names) => {
            if names.is_empty() {
                return Err(KeyError::new(None, "modes", "the list of modes is empty"));
            }
            let mut out = vec![];
            for n in names {
                let m = Mode::parse(n, body).map_err(|e| KeyError::new(None, "modes", e))?;
                if out.contains(&m) {
                    return Err(KeyError::new(
                        None,
                        "modes",
                        format!("mode {n} is listed twice"),
                    ));
                }
                out.push(m);
            }
            Ok(out)
        }
    }
}

fn tolerance(key: &str, v: Option<f64>, default: f64, lo: f64, hi: f64) -> Result<f64, KeyError> {
    let v = v.unwrap_or(default);
    if v.is_finite() && v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(KeyError::new(
            Some("tolerances"),
            key,
            format!("{}: allowed {lo:e} ..= {hi:e}", Num(v)),
        ))
    }
}

/// The bodies of a `[body]` table in row-major order over `a, b, c, rho_s, rho_f` (one
/// body for explicit tensors `m`, `i`), each with its ellipsoid if it is one.
pub fn body_grid(bs: &BodySpec) -> Result<Vec<(Option<Ellipsoid>, Body)>, KeyError> {
    if bs.m.is_some() || bs.i.is_some() {
        let (Some(m), Some(i)) = (bs.m, bs.i) else {
            return Err(KeyError::new(
                Some("body"),
                if bs.m.is_some() { "m" } else { "i" },
                "give both m and i (diagonals of M and I)",
            ));
        };
        if bs.a.is_some()
            || bs.b.is_some()
            || bs.c.is_some()
            || bs.rho_s.is_some()
            || bs.rho_f.is_some()
        {
            return Err(KeyError::new(
                Some("body"),
                "m",
                "give either semiaxes and densities or m and i, not both",
            ));
        }
        let body = Body::diagonal(m, i).map_err(|e| KeyError::new(Some("body"), "m", e))?;
        return Ok(vec![(None, body)]);
    }
    {
        let e0 = Ellipsoid::default();
        // the size of the grid, in checked arithmetic, before anything is expanded
        let keyed = [
            ("a", &bs.a),
            ("b", &bs.b),
            ("c", &bs.c),
            ("rho_s", &bs.rho_s),
            ("rho_f", &bs.rho_f),
        ];
        let mut total = Some(1u64);
        for (_, d) in keyed {
            let n = match d {
                Some(Dim::Grid(g)) => grid_len(g),
                _ => 1,
            };
            total = total.and_then(|t| t.checked_mul(n));
        }
        match total {
            Some(t) if t <= 1_000_000 => {}
            t => {
                let shown = t.map_or("more than 18446744073709551615".into(), |t| t.to_string());
                return Err(KeyError::new(
                    Some("body"),
                    bs.first_grid_key(),
                    format!("{shown} bodies: at most 1000000"),
                ));
            }
        }
        let dims = [
            dim_values("a", &bs.a, e0.a)?,
            dim_values("b", &bs.b, e0.b)?,
            dim_values("c", &bs.c, e0.c)?,
            dim_values("rho_s", &bs.rho_s, e0.rho_s)?,
            dim_values("rho_f", &bs.rho_f, e0.rho_f)?,
        ];
        let total: usize = dims.iter().map(Vec::len).product();
        let mut bodies = Vec::with_capacity(total);
        for idx in 0..total {
            let mut rem = idx;
            let mut v = [0.0; 5];
            for d in (0..5).rev() {
                v[d] = dims[d][rem % dims[d].len()];
                rem /= dims[d].len();
            }
            let e = Ellipsoid {
                a: v[0],
                b: v[1],
                c: v[2],
                rho_s: v[3],
                rho_f: v[4],
            };
            let body = Body::ellipsoid(e).map_err(|err| {
                let key = match &err {
                    kirchhoff_dynamics::DynamicsError::InvalidParameter { name, .. } => name,
                    _ => bs.first_grid_key(),
                };
                KeyError::new(Some("body"), key, err)
            })?;
            bodies.push((Some(e), body));
        }
        Ok(bodies)
    }
}

impl Plan {
    /// Validates a spec file into a plan; errors are located in the file. `out`
    /// overrides `[output] dir`.
    pub fn from_spec(spec: &SpecFile, out: Option<PathBuf>) -> Result<Self, SweepError> {
        Self::new(&spec.spec, out).map_err(|e| spec.locate(e))
    }

    /// Validates a spec given as plain Rust values into a plan. `out` overrides
    /// `[output] dir`.
    pub fn new(spec: &Spec, out: Option<PathBuf>) -> Result<Self, KeyError> {
        let s = spec;
        let energy = positive(None, "energy", s.energy.unwrap_or(1.0))?;
        let bs = s.body.clone().unwrap_or_default();
        let mut bodies = vec![];
        for (index, (ellipsoid, body)) in body_grid(&bs)?.into_iter().enumerate() {
            let modes = modes_for(spec, &body)?;
            bodies.push(BodyPoint {
                index,
                ellipsoid,
                body,
                modes,
            });
        }
        let r = &s.ratio;
        let kinds = [
            r.linspace.is_some(),
            r.logspace.is_some(),
            r.values.is_some(),
            r.existence.is_some(),
        ];
        if kinds.iter().filter(|b| **b).count() != 1 {
            return Err(KeyError::new(
                Some("ratio"),
                "linspace",
                "[ratio] needs exactly one of linspace, logspace, values, existence",
            ));
        }
        let ratio = if let Some(n) = r.existence {
            if n == 0 || n > 10_000_000 {
                return Err(KeyError::new(
                    Some("ratio"),
                    "existence",
                    format!("{n}: allowed 1 ..= 10000000"),
                ));
            }
            let end_points = r.end_points.unwrap_or(0);
            if end_points > 1_000_000 {
                return Err(KeyError::new(
                    Some("ratio"),
                    "end_points",
                    format!("{end_points}: allowed 0 ..= 1000000"),
                ));
            }
            let end_min = r.end_min.unwrap_or(1e-10);
            if !(1e-15..1e-2).contains(&end_min) {
                return Err(KeyError::new(
                    Some("ratio"),
                    "end_min",
                    format!("{}: allowed 1e-15 ..< 1e-2", Num(end_min)),
                ));
            }
            RatioGrid::Existence {
                n: n as usize,
                end_points: end_points as usize,
                end_min,
            }
        } else {
            if r.end_points.is_some() || r.end_min.is_some() {
                let key = if r.end_points.is_some() {
                    "end_points"
                } else {
                    "end_min"
                };
                return Err(KeyError::new(
                    Some("ratio"),
                    key,
                    "end_points and end_min go with existence = n",
                ));
            }
            let key = if r.linspace.is_some() {
                "linspace"
            } else if r.logspace.is_some() {
                "logspace"
            } else {
                "values"
            };
            let g = GridSpec {
                linspace: r.linspace,
                logspace: r.logspace,
                values: r.values.clone(),
            };
            let v = expand("ratio", key, &g)?;
            if let Some(x) = v.iter().find(|x| **x <= 0.0) {
                return Err(KeyError::new(
                    Some("ratio"),
                    key,
                    format!("ratio {}: r = P·P/E must be > 0", Num(*x)),
                ));
            }
            // every ratio must be inside some mode's range for some body
            let inside = |x: f64| {
                bodies.iter().any(|b| {
                    b.modes.iter().any(|m| {
                        let (lo, hi) = m.existence(&b.body);
                        x > lo && x < hi
                    })
                })
            };
            if let Some(x) = v.iter().find(|x| !inside(**x)) {
                let hi = bodies
                    .iter()
                    .flat_map(|b| b.modes.iter().map(|m| m.existence(&b.body).1))
                    .fold(0.0f64, f64::max);
                return Err(KeyError::new(
                    Some("ratio"),
                    key,
                    format!(
                        "ratio {} is outside every mode's range (0 < r < {})",
                        Num(*x),
                        Num(hi)
                    ),
                ));
            }
            RatioGrid::Global(v)
        };
        let t = s.tolerances.clone().unwrap_or(crate::spec::TolSpec {
            rtol: None,
            boundary_rtol: None,
            boundary_r_tol: None,
        });
        let rtol = tolerance("rtol", t.rtol, 1e-10, 1e-14, 1e-3)?;
        let boundary_rtol = tolerance("boundary_rtol", t.boundary_rtol, 1e-13, 1e-14, 1e-3)?;
        let boundary_r_tol = match t.boundary_r_tol {
            Some(v) => RTol::Absolute(tolerance("boundary_r_tol", Some(v), v, 1e-15, 1e-1)?),
            None => RTol::BOUNDARY_DEFAULT,
        };
        let out_dir = out
            .or_else(|| s.output.as_ref().and_then(|o| o.dir.clone()))
            .unwrap_or_else(|| PathBuf::from("results"));
        let n_points: usize = bodies.iter().map(|b| b.modes.len()).sum::<usize>()
            * match &ratio {
                RatioGrid::Global(v) => v.len(),
                RatioGrid::Existence { n, end_points, .. } => n + 2 * end_points,
            };
        if n_points > 200_000_000 {
            let key = [
                ("linspace", r.linspace.is_some()),
                ("logspace", r.logspace.is_some()),
                ("values", r.values.is_some()),
                ("existence", r.existence.is_some()),
            ]
            .into_iter()
            .find(|k| k.1)
            .map_or("existence", |k| k.0);
            return Err(KeyError::new(
                Some("ratio"),
                key,
                format!("{n_points} points: at most 200000000"),
            ));
        }
        Ok(Self {
            name: s.name.clone().unwrap_or_else(|| "sweep".into()),
            bodies,
            energy,
            ratio,
            rtol,
            boundary_rtol,
            boundary_r_tol,
            out_dir,
        })
    }

    /// The number of points (every body, mode and ratio).
    pub fn point_count(&self) -> usize {
        self.bodies
            .iter()
            .flat_map(|b| b.modes.iter().map(move |&m| self.ratios(b, m).len()))
            .sum()
    }

    /// The ratios of `mode` for body `b`, increasing.
    pub fn ratios(&self, b: &BodyPoint, mode: Mode) -> Vec<f64> {
        match &self.ratio {
            RatioGrid::Global(v) => v.clone(),
            RatioGrid::Existence {
                n,
                end_points,
                end_min,
            } => existence_grid(mode.existence(&b.body), *n, *end_points, *end_min),
        }
    }

    /// All points in input order: bodies, then modes, then ratios.
    pub fn points(&self) -> Vec<Point> {
        self.point_chunks(usize::MAX).flatten().collect()
    }

    /// The points in input order, in chunks of at most `size`, generated lazily so that
    /// memory stays flat however large the grid.
    pub fn point_chunks(&self, size: usize) -> impl Iterator<Item = Vec<Point>> + '_ {
        let size = size.max(1);
        let mut groups = self
            .bodies
            .iter()
            .enumerate()
            .flat_map(|(bi, b)| b.modes.iter().map(move |&m| (bi, b, m)));
        let mut current: Option<(usize, Mode, Vec<f64>, usize)> = None;
        let mut index = 0usize;
        std::iter::from_fn(move || {
            let mut chunk = Vec::new();
            while chunk.len() < size {
                if current.as_ref().is_none_or(|c| c.3 >= c.2.len()) {
                    match groups.next() {
                        Some((bi, b, m)) => current = Some((bi, m, self.ratios(b, m), 0)),
                        None => break,
                    }
                    continue;
                }
                let c = current.as_mut().expect("set above");
                let take = (size - chunk.len()).min(c.2.len() - c.3);
                for &ratio in &c.2[c.3..c.3 + take] {
                    chunk.push(Point {
                        index,
                        body: c.0,
                        mode: c.1,
                        ratio,
                    });
                    index += 1;
                }
                c.3 += take;
            }
            (!chunk.is_empty()).then_some(chunk)
        })
    }
}

/// `n` equally spaced interior points of `(lo, hi)` and `end_points` log-spaced points
/// near each end, from 5 % of the width down to `end_min` relative to the end (relative
/// to the width for an end at 0), sorted and without duplicates.
pub fn existence_grid((lo, hi): (f64, f64), n: usize, end_points: usize, end_min: f64) -> Vec<f64> {
    let w = hi - lo;
    if w <= 0.0 {
        return vec![];
    }
    let mut v: Vec<f64> = (1..=n)
        .map(|k| lo + w * k as f64 / (n + 1) as f64)
        .collect();
    for (end, dir) in [(lo, 1.0), (hi, -1.0)] {
        let d_max = 0.05 * w;
        let d_min = (end_min * if end > 0.0 { end } else { w }).min(d_max);
        for k in 0..end_points {
            let f = if end_points == 1 {
                0.0
            } else {
                k as f64 / (end_points - 1) as f64
            };
            let d = (d_max.ln() + (d_min.ln() - d_max.ln()) * f).exp();
            let r = end + dir * d;
            if r > lo && r < hi {
                v.push(r);
            }
        }
    }
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::BodySpec;

    fn lin(n: u64) -> Option<Dim> {
        Some(Dim::Grid(GridSpec {
            linspace: Some((0.5, 1.5, n)),
            logspace: None,
            values: None,
        }))
    }

    #[test]
    fn regress_body_grid_size_is_checked_before_expansion() {
        // three linspaces whose product overflows 64 bits (issue 11, class 1: the count
        // wrapped, passed the limit and gave 4 rows); nothing is expanded to refuse it
        let bs = BodySpec {
            a: lin(7_695_460),
            b: lin(49_477),
            c: lin(48_448_661),
            ..BodySpec::default()
        };
        let e = body_grid(&bs).unwrap_err();
        assert_eq!(e.key, "a");
        assert!(e.message.ends_with("bodies: at most 1000000"), "{e}");
        // five 10^8-point grids (a product of 10^40) are refused as quickly
        let bs = BodySpec {
            a: lin(100_000_000),
            b: lin(100_000_000),
            c: lin(100_000_000),
            rho_s: lin(100_000_000),
            rho_f: lin(100_000_000),
            ..BodySpec::default()
        };
        assert!(body_grid(&bs).unwrap_err().message.contains("more than"));
        // at the limit: 1000 × 1000 is refused only for exceeding it by one grid point
        let bs = BodySpec {
            b: lin(1000),
            c: lin(1001),
            ..BodySpec::default()
        };
        assert!(
            body_grid(&bs)
                .unwrap_err()
                .message
                .starts_with("1001000 bodies")
        );
    }
}

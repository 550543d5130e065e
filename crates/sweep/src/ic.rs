//! Initial conditions on the constraint manifold, written as the command line and the
//! ensemble specs write them: three slots for `P` and for `L`, each a number or an
//! unknown (`?`, `+?`, `-?`), or a direction with unknown magnitude.

use crate::error::{Result, SweepError, usage};

/// Parses `x,y,z` into three finite numbers; errors name `arg`.
pub fn parse_vec3(arg: &str, s: &str) -> Result<[f64; 3]> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let bad = |m: String| SweepError::Usage(format!("{arg}: {m}"));
    if parts.len() != 3 {
        return Err(bad(format!(
            "expected three comma-separated numbers like 1,0.5,-2, got '{s}'"
        )));
    }
    let mut v = [0.0; 3];
    for (o, p) in v.iter_mut().zip(&parts) {
        *o = p
            .parse::<f64>()
            .map_err(|_| bad(format!("'{p}' is not a number (in '{s}')")))?;
        if !o.is_finite() {
            return Err(bad(format!("'{p}' is not finite (in '{s}')")));
        }
    }
    Ok(v)
}
use crate::provenance::{body_json, jnum};
use kirchhoff_dynamics::trajectory::{IcProblem, IcSolution, Sign, Target, Targets, Unknown};
use kirchhoff_dynamics::{Body, State};

/// One slot of `--p` / `--l`: a fixed number or an unknown.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Slot {
    /// A fixed value.
    Fixed(f64),
    /// An unknown with the sign of the root to keep.
    Unknown(Sign),
}

/// Parses `a,b,c` where each entry is a finite number or `?`, `+?`, `-?`.
pub fn parse_slots(arg: &str, s: &str) -> Result<[Slot; 3]> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(usage(format!(
            "{arg}: expected three comma-separated entries like 0,-?,1.5 (? marks an unknown), got '{s}'"
        )));
    }
    let mut out = [Slot::Fixed(0.0); 3];
    for (o, p) in out.iter_mut().zip(&parts) {
        *o = match *p {
            "?" => Slot::Unknown(Sign::Any),
            "+?" => Slot::Unknown(Sign::Positive),
            "-?" => Slot::Unknown(Sign::Negative),
            _ => {
                let v = p.parse::<f64>().map_err(|_| {
                    usage(format!(
                        "{arg}: '{p}' is neither a number nor ?, +?, -? (in '{s}')"
                    ))
                })?;
                if !v.is_finite() {
                    return Err(usage(format!("{arg}: '{p}' is not finite (in '{s}')")));
                }
                Slot::Fixed(v)
            }
        };
    }
    Ok(out)
}

/// Builds a problem from slots (`P` and `L`), optional directions and targets.
pub fn build_problem(
    p: [Slot; 3],
    l: [Slot; 3],
    p_dir: Option<[f64; 3]>,
    l_dir: Option<[f64; 3]>,
    targets: Targets,
) -> IcProblem {
    let mut base = [0.0; 6];
    let mut unknowns = Vec::new();
    for (k, s) in p.iter().chain(l.iter()).enumerate() {
        match s {
            Slot::Fixed(v) => base[k] = *v,
            // (k < 6: the six slots of P and L)
            Slot::Unknown(sign) => {
                unknowns.push(Unknown::component(k, *sign).expect("a component index below 6"))
            }
        }
    }
    if let Some(d) = p_dir {
        base[..3].fill(0.0);
        unknowns.retain(|u| u.direction[..3].iter().all(|v| *v == 0.0));
        unknowns.push(Unknown::p_magnitude(d));
    }
    if let Some(d) = l_dir {
        base[3..].fill(0.0);
        unknowns.retain(|u| u.direction[3..].iter().all(|v| *v == 0.0));
        unknowns.push(Unknown::l_magnitude(d));
    }
    IcProblem {
        base,
        unknowns,
        targets,
    }
}

/// A state as `--p … --l …` arguments (round-trip precision).
pub fn as_args(x: &State) -> String {
    format!(
        "--p {:?},{:?},{:?} --l {:?},{:?},{:?}",
        x[0], x[1], x[2], x[3], x[4], x[5]
    )
}

/// The JSON report of a solved problem (what `kirchhoff ic` prints and the Python
/// module's `solve_ic()` returns): the targets, the unknowns, every solution with its
/// invariants, residuals and command-line arguments, and the body.
pub fn report(body: &Body, problem: &IcProblem, sols: &[IcSolution]) -> serde_json::Value {
    let ms = body.solid_mass();
    let t = &problem.targets;
    serde_json::json!({
        "targets": {"p_dot_p": t.p_dot_p, "energy": t.energy, "l_dot_p": t.l_dot_p},
        "unknowns": problem.unknowns.iter().map(|u| serde_json::json!({
            "name": u.name,
            "sign": match u.sign { Sign::Any => "any", Sign::Positive => "+", Sign::Negative => "-" },
        })).collect::<Vec<_>>(),
        "solutions": sols.iter().map(|s| {
            let i = s.invariants;
            let ratio = i.p_dot_p / i.energy;
            serde_json::json!({
                "p": &s.state[..3],
                "l": &s.state[3..],
                "values": problem.unknowns.iter().zip(&s.values)
                    .map(|(u, v)| (u.name.clone(), jnum(*v)))
                    .collect::<serde_json::Map<_, _>>(),
                "invariants": {
                    "energy": i.energy, "p_dot_p": i.p_dot_p, "l_dot_p": i.l_dot_p,
                    "r": jnum(ratio), "r_over_ms": ms.map(|m| jnum(ratio / m)),
                    "ratio": jnum(ratio), "ratio_over_ms": ms.map(|m| jnum(ratio / m)),
                },
                "residuals": s.residuals.iter()
                    .map(|(t, r)| (match t {
                        Target::PDotP => "p_dot_p", Target::Energy => "energy", Target::LDotP => "l_dot_p",
                    }.to_string(), jnum(*r)))
                    .collect::<serde_json::Map<_, _>>(),
                "args": as_args(&s.state),
            })
        }).collect::<Vec<_>>(),
        "body": if body.is_diagonal() {
            serde_json::json!({"M_diag": body.m_diag(), "I_diag": body.i_diag(), "M_s": ms})
        } else {
            body_json(body)
        },
    })
}

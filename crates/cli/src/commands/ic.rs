//! `kirchhoff ic`: initial conditions on the constraint manifold. Fix all but some
//! components of `P` and `L`, mark the unknown ones with `?` (`+?` / `-?` pick the sign
//! of the root), give target values of `P·P`, `E`, `L·P`, and get every real solution
//! as JSON. This is how the paper's §5 captions were made, e.g. Figure zone7fol, dark
//! grey:
//!
//! ```text
//! kirchhoff ic --pp 446.3902 --energy 85.6795 --lp 0 --p '0,-?,0' --l '+?,0,0.02'
//! ```
//!
//! gives `P_b = −21.12795`, `L_a = 2.91334`. `--p-dir` / `--l-dir` instead give a
//! direction whose (non-negative) magnitude is unknown.

use crate::args::BodyArgs;
use crate::usage;
use anyhow::Result;
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::trajectory::{IcError, IcProblem, IcSolution, Target, Targets, solve_ic};
use kirchhoff_sweep::error::Num;
use kirchhoff_sweep::ic::{Slot, build_problem, parse_slots};
pub use kirchhoff_sweep::ic::{as_args, report};

/// The flag that sets a target.
pub fn target_flag(t: Target) -> &'static str {
    match t {
        Target::PDotP => "--pp",
        Target::Energy => "--energy",
        Target::LDotP => "--lp",
    }
}

/// Solves and maps errors to one-line usage errors naming the flag.
pub fn solve(body: &Body, problem: &IcProblem) -> Result<Vec<IcSolution>> {
    solve_ic(body, problem).map_err(|e| {
        let flag = match &e {
            IcError::NoSolution { target, .. } | IcError::Inconsistent { target, .. } => {
                target_flag(*target)
            }
            IcError::SignExcluded { .. } | IcError::Unsupported(_) => "--p, --l",
            _ => "--p, --l, --pp, --energy, --lp",
        };
        usage(format!("{flag}: {e}"))
    })
}

/// Arguments of `kirchhoff ic`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Target P·P (≥ 0).
    #[arg(long = "pp", allow_hyphen_values = true)]
    pub pp: Option<f64>,
    /// Target energy E (> 0).
    #[arg(long, allow_hyphen_values = true)]
    pub energy: Option<f64>,
    /// Target L·P.
    #[arg(long = "lp", allow_hyphen_values = true)]
    pub lp: Option<f64>,
    /// P as Pa,Pb,Pc with ? (any sign), +? or -? marking unknowns, quoted for the shell
    /// (--p '0,-?,0'); default 0,0,0.
    #[arg(long, allow_hyphen_values = true)]
    pub p: Option<String>,
    /// L as La,Lb,Lc with ? / +? / -? marking unknowns, quoted (--l '+?,0,0.02'); default
    /// 0,0,0.
    #[arg(long, allow_hyphen_values = true)]
    pub l: Option<String>,
    /// P = s·d/|d| with the magnitude s ≥ 0 unknown (instead of --p).
    #[arg(long = "p-dir", allow_hyphen_values = true, conflicts_with = "p")]
    pub p_dir: Option<String>,
    /// L = s·d/|d| with the magnitude s ≥ 0 unknown (instead of --l).
    #[arg(long = "l-dir", allow_hyphen_values = true, conflicts_with = "l")]
    pub l_dir: Option<String>,
    /// The ellipsoid (defaults: the paper's body).
    #[command(flatten)]
    pub body: BodyArgs,
}

fn parse_dir(arg: &str, s: &Option<String>) -> Result<Option<[f64; 3]>> {
    let Some(s) = s else { return Ok(None) };
    let d = crate::args::parse_vec3(arg, s)?;
    if d.iter().all(|v| *v == 0.0) {
        return Err(usage(format!("{arg}: the direction is zero")));
    }
    Ok(Some(d))
}

fn check_target(flag: &str, v: Option<f64>) -> Result<Option<f64>> {
    match v {
        Some(x) if !x.is_finite() => Err(usage(format!("{flag}: {} is not finite", Num(x)))),
        _ => Ok(v),
    }
}

/// Runs `kirchhoff ic`.
pub fn run(args: Args) -> Result<()> {
    let body = args.body.body()?;
    let targets = Targets {
        p_dot_p: check_target("--pp", args.pp)?,
        energy: check_target("--energy", args.energy)?,
        l_dot_p: check_target("--lp", args.lp)?,
    };
    let zero = [Slot::Fixed(0.0); 3];
    let p = match &args.p {
        Some(s) => parse_slots("--p", s)?,
        None => zero,
    };
    let l = match &args.l {
        Some(s) => parse_slots("--l", s)?,
        None => zero,
    };
    let p_dir = parse_dir("--p-dir", &args.p_dir)?;
    let l_dir = parse_dir("--l-dir", &args.l_dir)?;
    let problem = build_problem(p, l, p_dir, l_dir, targets);
    if problem.unknowns.is_empty() {
        return Err(usage(
            "--p, --l: no unknown: mark the components to solve for with ?, +? or -? (or use --p-dir/--l-dir)",
        ));
    }
    if targets.list().is_empty() {
        return Err(usage("--pp, --energy, --lp: give at least one target"));
    }
    let sols = solve(&body, &problem)?;
    println!(
        "{}",
        serde_json::to_string_pretty(&report(&body, &problem, &sols))?
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use kirchhoff_dynamics::trajectory::COMPONENT_NAMES;
    use kirchhoff_dynamics::trajectory::{Sign, Unknown};
    use kirchhoff_sweep::paper::presets;

    #[test]
    fn slots() {
        let s = parse_slots("--p", "0, -?, +?").unwrap();
        assert_eq!(
            s,
            [
                Slot::Fixed(0.0),
                Slot::Unknown(Sign::Negative),
                Slot::Unknown(Sign::Positive)
            ]
        );
        assert!(parse_slots("--p", "0,?").is_err());
        assert!(parse_slots("--p", "0,x,1").is_err());
        assert!(parse_slots("--p", "0,inf,1").is_err());
    }

    /// Decimals of a printed number.
    fn decimals(s: &str) -> i32 {
        s.split_once('.').map_or(0, |(_, d)| d.len() as i32)
    }

    /// How the paper's §5 captions were made: `P` along one axis with `|P| = √(P·P)`,
    /// one component of `L` solved from `E` with the others (round perturbations such
    /// as 0.01) fixed, `L·P = 0` automatically. For every caption IC whose printed
    /// invariants are consistent (captions.json), with `P` along an axis and `L·P = 0`,
    /// solve `P` from `P·P` and the most precisely printed `L` component from `E`
    /// (jointly, as the caption would have been made) and compare with the printed
    /// values in units of their last printed digit: each must equal the solution
    /// rounded or truncated to the printed decimals.
    #[test]
    fn regress_captions_reproduced_by_the_solver() {
        let body = Body::paper();
        let mut reproduced = Vec::new();
        let mut missed = Vec::new();
        for pr in presets() {
            // zone7fol's P·P and E mismatch only within the rounding of its printed
            // components (captions.json): include it too
            if !(pr.invariants_consistent() || pr.figure == "zone7fol") || pr.l_dot_p != 0.0 {
                continue;
            }
            let axis: Vec<usize> = (0..3).filter(|&k| pr.p[k] != 0.0).collect();
            if axis.len() != 1 {
                continue;
            }
            let ka = axis[0];
            let kl = (0..3)
                .filter(|&k| pr.l[k] != 0.0)
                .max_by_key(|&k| decimals(&pr.printed_text.l[k]))
                .expect("a nonzero L component");
            let sign = |v: f64| {
                if v > 0.0 {
                    Sign::Positive
                } else {
                    Sign::Negative
                }
            };
            let mut base = pr.state();
            base[ka] = 0.0;
            base[3 + kl] = 0.0;
            let problem = IcProblem {
                base,
                unknowns: vec![
                    Unknown::component(ka, sign(pr.p[ka])).unwrap(),
                    Unknown::component(3 + kl, sign(pr.l[kl])).unwrap(),
                ],
                targets: Targets {
                    p_dot_p: Some(pr.p_dot_p),
                    energy: Some(pr.energy),
                    l_dot_p: Some(0.0),
                },
            };
            let sols = solve_ic(&body, &problem).unwrap();
            assert_eq!(sols.len(), 1, "{}", pr.id());
            let s = &sols[0];
            // printed as rounded, or as truncated toward zero (the captions do both)
            let judge = |v: f64, txt: &str, printed: f64| -> (f64, &'static str) {
                let scale = 10f64.powi(decimals(txt));
                let e = (v - printed).abs() * scale;
                if e <= 0.5 + 1e-9 {
                    (e, "rounded")
                } else if v.signum() == printed.signum()
                    && (v.abs() * scale).floor() == (printed.abs() * scale).round()
                {
                    (e, "truncated")
                } else {
                    (e, "MISMATCH")
                }
            };
            let (ep, jp) = judge(s.values[0], &pr.printed_text.p[ka], pr.p[ka]);
            let (el, jl) = judge(s.values[1], &pr.printed_text.l[kl], pr.l[kl]);
            println!(
                "{} {}: {} vs printed {} ({ep:.2} ulp, {jp}), {}: {} vs printed {} ({el:.2} ulp, {jl})",
                pr.id(),
                COMPONENT_NAMES[ka],
                s.values[0],
                pr.printed_text.p[ka],
                COMPONENT_NAMES[3 + kl],
                s.values[1],
                pr.printed_text.l[kl]
            );
            let entry = format!("{} {}", pr.id(), COMPONENT_NAMES[3 + kl]);
            if jp == "MISMATCH" || jl == "MISMATCH" {
                missed.push(entry);
            } else {
                reproduced.push(entry);
            }
        }
        println!("reproduced {reproduced:?}\nmissed {missed:?}");
        // Pinned after inspection. The three misses:
        // - zone5fol blue prints L_b = -2.1796 where the manifold gives -2.17691
        //   (transposed digits of -2.1769; E = 40 is printed without decimals, so the
        //   consistency check of captions.json cannot see it);
        // - zone2fol (a) dark grey prints L_b = -1.9872 where it gives -1.98755 (3.5
        //   units of the last digit, not explained by rounding or truncation);
        // - zone7fol silver-blue prints L_b = 1.2713260 (7 decimals) where it gives
        //   1.27132553: the 7 decimals come from an E more precise than the printed
        //   85.6795, whose rounding alone moves L_b by ±2.5e-5.
        assert_eq!(
            missed,
            [
                "zone2fol:adarkgrey L_b",
                "zone5fol:blue L_b",
                "zone7fol:silverblue L_b"
            ],
            "reproduced: {reproduced:?}"
        );
        assert_eq!(reproduced.len(), 23);
    }

    #[test]
    fn zone7_dark_grey() {
        let body = Body::paper();
        let p = parse_slots("--p", "0,-?,0").unwrap();
        let l = parse_slots("--l", "+?,0,0.02").unwrap();
        let problem = build_problem(
            p,
            l,
            None,
            None,
            Targets {
                p_dot_p: Some(446.3902),
                energy: Some(85.6795),
                l_dot_p: Some(0.0),
            },
        );
        let sols = solve(&body, &problem).unwrap();
        assert_eq!(sols.len(), 1);
        let v = &sols[0].values;
        assert!(
            (v[0] + 21.1279).abs() < 0.5e-4 && (v[1] - 2.9133).abs() < 0.5e-4,
            "{v:?}"
        );
        let r = report(&body, &problem, &sols);
        assert!(
            r["solutions"][0]["args"]
                .as_str()
                .unwrap()
                .starts_with("--p 0.0,-21.12")
        );
    }
}

//! `kirchhoff lyapunov`: the largest Lyapunov exponent of one trajectory (Benettin's
//! method on the variational equations, renormalised every `--interval`), with the
//! spread of its running estimate over the last half of the run.

use crate::args::{BodyArgs, positive};
use crate::shared::ic::{IcArgs, check_rtol, check_state, describe};
use crate::usage;
use anyhow::Result;
use kirchhoff_dynamics::ode::OdeOptions;
use kirchhoff_dynamics::trajectory::{LyapunovOptions, largest_lyapunov};
use kirchhoff_sweep::error::Num;
use kirchhoff_sweep::trajectory::lyapunov_report;

/// Arguments of `kirchhoff lyapunov`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The initial condition.
    #[command(flatten)]
    pub ic: IcArgs,
    /// Length of the run (> 0).
    #[arg(long = "t-end", allow_hyphen_values = true)]
    pub t_end: f64,
    /// Renormalisation interval Δt (> 0).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub interval: f64,
    /// Relative (and absolute) tolerance, 1e-14 ≤ rtol ≤ 1e-3.
    #[arg(long, default_value_t = 1e-10, allow_hyphen_values = true)]
    pub rtol: f64,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
    /// The ellipsoid (defaults: the paper's body).
    #[command(flatten)]
    pub body: BodyArgs,
}

/// Checks the renormalisation interval against the run length.
pub fn check_interval(interval: f64, t_end: f64) -> Result<f64> {
    let dt = positive("--interval", interval)?;
    if t_end / dt > 1e8 {
        return Err(usage(format!(
            "--interval: {} gives more than 1e8 renormalisations over t_end = {}",
            Num(dt),
            Num(t_end)
        )));
    }
    Ok(dt)
}

/// Runs `kirchhoff lyapunov`.
pub fn run(args: Args) -> Result<()> {
    let body = args.body.body()?;
    let (x0, preset) = args.ic.resolve()?;
    check_state(&body, &x0)?;
    let t_end = positive("--t-end", args.t_end)?;
    let interval = check_interval(args.interval, t_end)?;
    let rtol = check_rtol("--rtol", args.rtol)?;
    let opts = LyapunovOptions {
        t_end,
        interval,
        ode: OdeOptions {
            rtol,
            atol: rtol,
            ..OdeOptions::default()
        },
    };
    let start = std::time::Instant::now();
    let res = largest_lyapunov(&body, x0, &opts)?;
    let secs = start.elapsed().as_secs_f64();
    let spread = res.spread_last_half();
    let half = res.estimate_at(0.5 * t_end);
    if args.json {
        println!("{}", lyapunov_report(&res, &opts, secs, &x0, preset));
    } else {
        println!("{}", describe(&body, &x0, preset));
        println!("lambda_max = {:.6e}", res.lambda_max);
        println!(
            "spread of the running estimate over the last half: {spread:.3e} (at t_end/2: {})",
            half.map_or("-".into(), |h| format!("{h:.6e}"))
        );
        println!(
            "t_end = {t_end}, interval = {interval}, rtol = {rtol}, {} steps, {secs:.2} s",
            res.stats.accepted
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    //! The paper's regular and chaotic examples (§4.2): Figures tcflipreg/tcflipchao
    //! (T_c flipping, Zone 3) and flutterregular/flutterchaotic (spinning near F_bc,
    //! Zone 10), initial conditions from the caption presets.
    use super::*;
    use kirchhoff_dynamics::Body;
    use kirchhoff_dynamics::ode::{Direction, OdeOptions};
    use kirchhoff_dynamics::trajectory::{Lyapunov, Plane, poincare_section};
    use kirchhoff_sweep::paper::find_preset;

    fn lyap(fig: &str, t: f64) -> Lyapunov {
        let x0 = find_preset(fig).unwrap().state();
        largest_lyapunov(&Body::paper(), x0, &LyapunovOptions::new(t)).unwrap()
    }

    /// `ln |δ|` gained between `t` and `4t` (e-folds): bounded for a regular orbit
    /// (polynomial growth), linear in `t` for a chaotic one.
    fn growth(l: &Lyapunov, t: f64) -> f64 {
        l.estimate_at(4.0 * t).unwrap() * 4.0 * t - l.estimate_at(t).unwrap() * t
    }

    /// Estimates at `t` and `4t`, and the growth between them.
    fn pair(fig: &str, t: f64) -> (f64, f64, f64) {
        let l = lyap(fig, 4.0 * t);
        let (a, b) = (l.estimate_at(t).unwrap(), l.lambda_max);
        let g = growth(&l, t);
        println!(
            "{fig}: λ({t}) = {a:.5}, λ({}) = {b:.5}, growth {g:.2} e-folds",
            4.0 * t
        );
        (a, b, g)
    }

    #[test]
    fn paper_tc_flipping_regular_vs_chaotic() {
        // T = 250, 4T = 1000 (a few flips: tcflipreg flips every ≈ 122 time units).
        let (reg_t, reg_4t, reg_g) = pair("tcflipreg", 250.0);
        let (cha_t, cha_4t, cha_g) = pair("tcflipchao", 250.0);
        // regular: decays roughly like 1/T (here ×0.34 for ×4 in T), bounded growth
        assert!(reg_4t < 0.5 * reg_t && reg_g < 5.0);
        // chaotic: clearly positive, ≥ 10 e-folds more over [T, 4T]
        assert!(cha_4t > 0.02 && cha_4t > 3.0 * reg_4t && cha_g > 10.0);
        // The chaotic estimate also falls with T (0.064 → 0.027 here, ≈ 0.008 by
        // T = 64000): tcflipchao is weakly chaotic, with long regular-looking stretches.
        // What separates the two robustly is the growth over [T, 4T]: > 10 e-folds
        // against < 5. (A ratio cha_4t / cha_t > 0.5 held for one step-size sequence
        // and failed for another: it is not a property of the orbit.)
        assert!(cha_4t > 0.3 * cha_t);
    }

    #[test]
    fn paper_flutter_spinning_regular_vs_chaotic() {
        // T = 125, 4T = 500 (spins every ≈ 84 resp. ≈ 44 time units).
        let (reg_t, reg_4t, reg_g) = pair("flutterregular", 125.0);
        let (_, cha_4t, cha_g) = pair("flutterchaotic", 125.0);
        assert!(reg_4t < 0.5 * reg_t && reg_g < 5.0);
        assert!(cha_4t > 0.04 && cha_4t > 3.0 * reg_4t && cha_g > 10.0);
        // Not in the paper: "regular" spinning is regular over the windows the paper
        // shows only. Its finite-time exponent stops decaying after t ≈ 500 and stays
        // ≈ 0.015 (1/time) up to t = 4000 (and L_c changes sign irregularly after
        // t ≈ 3800): with L·P = 0.0007 ≠ 0 the orbit lies in a thin chaotic layer.
        // (The finite-time values depend on the initial tangent vector: 0.020 at 4000
        // with the former fixed Euclidean one, 0.0135 with the body-scaled start of
        // issue 27. A regular orbit's estimate decays like 1/t, ×0.25 from 1000 to
        // 4000: this one keeps more than half of it, and stays above 0.01.)
        let long = lyap("flutterregular", 4000.0);
        let at_1000 = long.estimate_at(1000.0).unwrap();
        println!(
            "flutterregular: λ(1000) = {:.4}, λ(4000) = {:.4}",
            at_1000, long.lambda_max
        );
        assert!(long.lambda_max > 0.01 && long.lambda_max > 0.5 * at_1000);
    }

    /// Branch label at each flip (crossing of L_c = 0): the signs of L_a and L_b.
    fn flips(fig: &str, x0: Option<[f64; 6]>, t_end: f64) -> Vec<(bool, bool, f64)> {
        let x0 = x0.unwrap_or_else(|| find_preset(fig).unwrap().state());
        let opts = OdeOptions {
            rtol: 1e-12,
            atol: 1e-12,
            ..OdeOptions::default()
        };
        let (cr, _) = poincare_section(
            &Body::paper(),
            x0,
            t_end,
            &Plane::coordinate(5, 0.0).unwrap(),
            Direction::Both,
            opts,
        )
        .unwrap();
        cr.iter()
            .map(|c| (c.y[3] > 0.0, c.y[4] > 0.0, c.t))
            .collect()
    }

    #[test]
    fn paper_tc_flip_patterns() {
        // tcflipreg: "regularly alternating between two branches whose L_a components
        // have the same sign and L_b components have opposite signs".
        let reg = flips("tcflipreg", None, 2000.0);
        assert_eq!(reg.len(), 16, "{reg:?}"); // one flip every ≈ 121.9
        assert!(reg.iter().all(|f| f.0 == reg[0].0), "L_a keeps its sign");
        for w in reg.windows(2) {
            assert_ne!(w[0].1, w[1].1, "L_b alternates: {reg:?}");
            let dt = w[1].2 - w[0].2;
            assert!((dt - 121.9).abs() < 0.5, "regular flips: {dt}");
        }
        // tcflipchao: "irregular switching between four branches corresponding to two
        // possible signs each of L_a and L_b".
        let cha = flips("tcflipchao", None, 2000.0);
        let mut branches: Vec<(bool, bool)> = cha.iter().map(|f| (f.0, f.1)).collect();
        let seq = branches.clone();
        branches.sort();
        branches.dedup();
        assert_eq!(branches.len(), 4, "{seq:?}");
        let dts: Vec<f64> = cha.windows(2).map(|w| w[1].2 - w[0].2).collect();
        let (lo, hi) = dts
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), d| (a.min(*d), b.max(*d)));
        assert!(hi - lo > 10.0, "irregular flip intervals {dts:?}");
        // "Initial conditions differing at the fourth decimal place are seen to follow
        // different flipping sequences": P_c = 0.0001 → 0.0002 changes the chaotic
        // sequence but not the regular one.
        let mut x = find_preset("tcflipchao").unwrap().state();
        x[2] = 0.0002;
        let other: Vec<(bool, bool)> = flips("", Some(x), 2000.0)
            .iter()
            .map(|f| (f.0, f.1))
            .collect();
        assert_ne!(other, seq);
        let mut x = find_preset("tcflipreg").unwrap().state();
        x[2] = 0.0002;
        let other: Vec<(bool, bool)> = flips("", Some(x), 2000.0)
            .iter()
            .map(|f| (f.0, f.1))
            .collect();
        let regseq: Vec<(bool, bool)> = reg.iter().map(|f| (f.0, f.1)).collect();
        let n = other.len().min(regseq.len());
        assert!(n >= 15);
        assert_eq!(other[..n], regseq[..n]);
    }

    /// Realisations of a chaotic orbit: beyond its predictability horizon (≈ 37/λ,
    /// a few hundred time units here) a single trajectory is decided by rounding, so
    /// claims about the sequence of branches are checked over 12 initial conditions
    /// that differ by `k·1e-9` in `L_a` (`k = 0…11`).
    fn realisations(fig: &str) -> Vec<[f64; 6]> {
        let x0 = find_preset(fig).unwrap().state();
        (0..12)
            .map(|k| {
                let mut x = x0;
                x[3] += k as f64 * 1e-9;
                x
            })
            .collect()
    }

    #[test]
    fn paper_tc_four_vs_two_branches_statistics() {
        // Branches visited by t = 3000 over the realisations: tcflipchao visits three or
        // four in every one (the first L_a sign change comes at t ≈ 270–1010),
        // tcflipreg always exactly two.
        let branches = |fig: &str| -> Vec<usize> {
            realisations(fig)
                .into_iter()
                .map(|x| {
                    let mut b: Vec<(bool, bool)> = flips("", Some(x), 3000.0)
                        .iter()
                        .map(|f| (f.0, f.1))
                        .collect();
                    b.sort();
                    b.dedup();
                    b.len()
                })
                .collect()
        };
        let (reg, cha) = (branches("tcflipreg"), branches("tcflipchao"));
        println!("branches visited by t = 3000: regular {reg:?}, chaotic {cha:?}");
        // The regular orbit never leaves its two branches; every chaotic realisation
        // leaves them, and at least half visit all four by t = 3000 (10 of 12 with one
        // step-size sequence, 7 of 12 with another: which ones get there by t = 3000
        // is decided by rounding).
        assert!(reg.iter().all(|n| *n == 2));
        assert!(cha.iter().all(|n| *n >= 3));
        assert!(cha.iter().filter(|n| **n == 4).count() >= 6);
    }

    #[test]
    fn paper_flutter_spin_direction() {
        // flutterregular: "The body periodically turns in the same direction": L_c
        // keeps its sign up to t = 1500 in every realisation.
        // flutterchaotic: "irregularly switches between branches in which the L_c
        // components have opposite signs": most realisations switch by t = 1500
        // (8 of 12 at rtol 1e-12, first switches at t ≈ 235–1225). Not in the paper:
        // the "regular" orbit switches too on longer runs (3 of 12 by t = 3000, after
        // t ≈ 1560), consistent with its late positive λ above.
        let count = |fig: &str| {
            realisations(fig)
                .into_iter()
                .filter(|x| !flips("", Some(*x), 1500.0).is_empty())
                .count()
        };
        let (reg, cha) = (count("flutterregular"), count("flutterchaotic"));
        println!(
            "realisations with an L_c sign change by t = 1500: regular {reg}/12, chaotic {cha}/12"
        );
        assert_eq!(reg, 0);
        assert!(cha >= 6, "{cha}");
    }
}

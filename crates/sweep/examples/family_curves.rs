//! Traces the boundary curves of the atlas's default families at default options and
//! prints timings, counts and events: `cargo run --release -p kirchhoff-sweep --example
//! family_curves [threads] [b|c|rho] [coarse]`.

use kirchhoff_dynamics::planar::Mode;
use kirchhoff_sweep::continuation::{CurveOptions, EllipsoidFamily, trace_family};
use kirchhoff_sweep::evaluate::with_threads;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let threads: usize = args.get(1).map_or(Ok(2), |s| s.parse())?;
    let which = args.get(2).map_or("all", |s| s.as_str());
    let mut opts = CurveOptions::default();
    if args.get(3).is_some_and(|s| s == "coarse") {
        opts.discovery_p = 16;
        opts.discovery_r = 100;
        opts.end_points = 100;
    }
    let families = [
        ("b", EllipsoidFamily::default_b(), vec![0.8]),
        ("c", EllipsoidFamily::default_c(), vec![0.6]),
        ("rho", EllipsoidFamily::default_density(), vec![1.0]),
    ];
    for (name, fam, stations) in families {
        if which != "all" && which != name {
            continue;
        }
        let t0 = Instant::now();
        let res = with_threads(threads, || {
            trace_family(&fam, &Mode::ALL, &stations, &opts, &kirchhoff_sweep::Silent)
        })??;
        let dt = t0.elapsed().as_secs_f64();
        let points: usize = res.curves.iter().map(|c| c.points.len()).sum();
        println!(
            "family {name}: {dt:.2} s on {threads} threads, {} curves ({} closed), {points} points, {} events",
            res.curves.len(),
            res.curves.iter().filter(|c| c.closed).count(),
            res.events.len()
        );
        for c in &res.curves {
            let (a, b) = (c.points[0], c.points[c.points.len() - 1]);
            let worst = c.points.iter().map(|q| q.residual_r).fold(0.0, f64::max);
            println!(
                "  curve {:3} {:5} {:2} {:>11} -> {:<11} p {:.4}..{:.4} r {:.6}..{:.6} n {:4} worst residual {:.1e}",
                c.id,
                c.mode_name,
                c.level,
                c.start.as_str(),
                c.end.as_str(),
                a.p,
                b.p,
                a.r,
                b.r,
                c.points.len(),
                worst
            );
        }
        for e in &res.events {
            println!(
                "  event {:15} p = {:.10} r = {:?} curves {:?} {:?}: {}",
                e.kind.as_str(),
                e.p,
                e.r,
                e.curves,
                e.modes,
                e.detail
            );
        }
        for n in &res.notes {
            println!("  note: {n}");
        }
        for w in &res.warnings {
            println!("  warning: {w}");
        }
    }
    Ok(())
}

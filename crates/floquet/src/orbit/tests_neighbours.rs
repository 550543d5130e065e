//! Issue 15's acceptance on the dynamics near an orbit: the returns to the section of a
//! trajectory started near an elliptic orbit stay on a closed curve around it (a
//! torus; bounded distance over 1000 periods), and near a hyperbolic orbit they leave
//! at the rate `ln|ℓ|` per period (`ln|ℓ|/T` per time unit).

use super::*;
use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::State;
use kirchhoff_dynamics::ode::{Control, Direction, Dop853, EventLocator, OdeOptions, Step};
use kirchhoff_dynamics::planar::{Mode, PlanarOrbit};
use kirchhoff_dynamics::trajectory::Plane;

/// The distances `|x_n − x₀|∞` of the first `n` returns to `section` of the trajectory
/// of `x`, stopping early once the distance exceeds `stop`.
fn return_distances(
    body: &Body,
    x: State,
    x0: &State,
    section: &Section,
    n: usize,
    stop: f64,
) -> Vec<f64> {
    let plane = section.plane;
    let mut loc = EventLocator::new(|_t: f64, y: &State| plane.signed(y), section.direction);
    let mut out = Vec::new();
    let mut obs = |s: &Step<'_, 6>| {
        for e in loc.check(s) {
            let d = (0..6).map(|k| (e.y[k] - x0[k]).abs()).fold(0.0, f64::max);
            out.push(d);
        }
        if out.len() >= n || out.last().is_some_and(|d| *d > stop) {
            Control::Stop
        } else {
            Control::Continue
        }
    };
    let sys = |_t: f64, y: &State, dy: &mut State| *dy = body.rhs(y);
    let o = OdeOptions {
        rtol: 1e-12,
        atol: 1e-12,
        max_steps: 10_000_000,
        ..OdeOptions::default()
    };
    Dop853::new(o)
        .unwrap()
        .integrate_with(&sys, 0.0, x, 1e7, &mut obs)
        .unwrap();
    out
}

#[test]
fn near_an_elliptic_orbit_the_returns_stay_on_a_closed_curve() {
    // the Zone 2 caption orbit (elliptic, ℓ + 1/ℓ = 1.968)
    let body = Body::paper();
    let section = Section {
        plane: Plane::coordinate(1, 0.0).unwrap(),
        direction: Direction::Rising,
    };
    let guess = OrbitGuess::state([-5.8736, 0.0, 0.0, 0.0, -1.9872, 2.7]);
    let o = find_orbit(&body, &guess, &section, &OrbitOptions::default()).unwrap();
    assert_eq!(o.multipliers.stability, OrbitStability::Elliptic);
    let eps = 1e-4;
    let mut x = o.x0;
    x[4] += eps;
    x[0] += eps; // (off the section plane p_b = 0 only along it)
    let d = return_distances(&body, x, &o.x0, &section, 1000, 1.0);
    assert_eq!(d.len(), 1000, "1000 returns");
    let first = d[..100].iter().fold(0.0f64, |m, v| m.max(*v));
    let last = d[900..].iter().fold(0.0f64, |m, v| m.max(*v));
    // a closed invariant curve: the 100 returns at the end explore the same extent as
    // the first 100 (rotation number ≈ acos(0.984)/2π ≈ 0.028, so 100 returns go about
    // three times around it), and it stays within a small multiple of the offset
    assert!(first <= 100.0 * eps && first >= eps * 0.1, "{first:e}");
    assert!(
        last <= 1.05 * first,
        "first 100: {first:e}, last 100: {last:e}"
    );
}

#[test]
fn near_a_hyperbolic_orbit_the_returns_leave_at_the_rate_ln_l_over_t() {
    let body = Body::paper();
    let mode = Mode::parse("T_c", &body).unwrap();
    let planar = PlanarOrbit::new(&body, mode, 3.0, 1.0).unwrap();
    let section = Section {
        plane: Plane::coordinate(planar.axes.i, 0.0).unwrap(),
        direction: if planar.axes.s > 0.0 {
            Direction::Falling
        } else {
            Direction::Rising
        },
    };
    let guess = OrbitGuess {
        state: planar.state_at(0.98 * planar.period),
        period: Some(planar.period),
        invariants: None,
    };
    let o = find_orbit(&body, &guess, &section, &OrbitOptions::default()).unwrap();
    let m = o.multipliers;
    assert_eq!(m.stability, OrbitStability::Hyperbolic);
    let mut x = o.x0;
    for (k, v) in x.iter_mut().enumerate() {
        *v += 1e-11 * (1.0 + 0.3 * k as f64);
    }
    let d = return_distances(&body, x, &o.x0, &section, 1000, 1e-3);
    // least squares slope of ln d_n against the time nT in the linear range
    let pts: Vec<(f64, f64)> = d
        .iter()
        .enumerate()
        .filter(|(_, v)| **v > 1e-8 && **v < 1e-4)
        .map(|(n, v)| ((n + 1) as f64 * o.period, v.ln()))
        .collect();
    assert!(pts.len() >= 5, "{} returns in the linear range", pts.len());
    let k = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mx, my) = (sx / k, sy / k);
    let num: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let den: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let rate = num / den;
    let want = m.mu / o.period;
    assert!(
        (rate - want).abs() <= 0.01 * want,
        "measured {rate} vs ln|ℓ|/T = {want}"
    );
    eprintln!(
        "hyperbolic T_c at r = 3: measured rate {rate}, ln|ℓ|/T = {want}, ℓ = {:?}",
        m.pair[0]
    );
}

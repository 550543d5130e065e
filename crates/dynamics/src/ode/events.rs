//! Event location: roots of a scalar function `g(t, y)` found on the dense output of
//! each accepted step ([`EventLocator`]).

use super::Step;

/// Which sign changes of an event function count, in the order of integration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// `g` goes from negative to non-negative.
    Rising,
    /// `g` goes from positive to non-positive.
    Falling,
    /// Either.
    Both,
}

/// A located root of a scalar event function `g(t, y)`.
#[derive(Clone, Copy, Debug)]
pub struct Event<const N: usize> {
    /// Time of the root.
    pub t: f64,
    /// Dense-output state at `t`.
    pub y: [f64; N],
}

/// Event locator for a scalar function `g(t, y)`, driven from an observer.
///
/// It keeps `g` at the previous step's end. In each step `[t_old, t]` it reports
///
/// * one crossing if `g(t_old)` and `g(t)` have opposite signs (a crossing is
///   `g_old < 0 ≤ g_new` (rising) or `g_old > 0 ≥ g_new` (falling), in the order of
///   integration, so a root exactly at a step end is reported once);
/// * two crossings if `g` has the same strict sign at both ends but the opposite
///   sign at the step midpoint. The midpoint is first probed on the cubic Hermite
///   interpolant of `y_old, y, f_old, f` (no RHS evaluations), and only if that
///   suggests a sign change is it confirmed on the order-7 dense output. Pairs that
///   this midpoint probe misses, and odd numbers > 1 of roots in one step, are
///   reported as at most one crossing: it is a heuristic, cheap because steps are
///   short compared with the scale of `g` in most uses.
///
/// Roots are refined on the dense output by Brent's method until the bracket is
/// below `4 ε |t| + t_tol` (the default `t_tol` is 0). Each step in which a root is
/// refined costs the 3 dense-output RHS evaluations; steps without sign change cost
/// one or two evaluations of `g` only.
pub struct EventLocator<G, const N: usize> {
    g: G,
    direction: Direction,
    t_tol: f64,
    /// `(t, g(t, y))` at the end of the previous step checked.
    last: Option<(f64, f64)>,
}

impl<G: Fn(f64, &[f64; N]) -> f64, const N: usize> EventLocator<G, N> {
    /// A locator for the roots of `g` crossing in `direction`.
    pub fn new(g: G, direction: Direction) -> Self {
        Self {
            g,
            direction,
            t_tol: 0.0,
            last: None,
        }
    }

    /// Sets the absolute time tolerance added to `4 ε |t|` (negative or NaN means 0).
    pub fn with_tolerance(mut self, t_tol: f64) -> Self {
        self.t_tol = if t_tol > 0.0 { t_tol } else { 0.0 };
        self
    }

    #[inline]
    fn wanted(&self, rising: bool) -> bool {
        match self.direction {
            Direction::Both => true,
            Direction::Rising => rising,
            Direction::Falling => !rising,
        }
    }

    /// Call from an observer with each step; returns the events found in that step,
    /// in time order (allocates only when an event is found).
    pub fn check(&mut self, step: &Step<'_, N>) -> Vec<Event<N>> {
        let (t0, t1) = (step.t_old(), step.t());
        let g0 = match self.last {
            Some((t, g)) if t == t0 => g,
            _ => (self.g)(t0, step.y_old()),
        };
        let g1 = (self.g)(t1, step.y());
        self.last = Some((t1, g1));

        let mut events = Vec::new();
        let rising = g0 < 0.0 && g1 >= 0.0;
        let falling = g0 > 0.0 && g1 <= 0.0;
        if rising || falling {
            if self.wanted(rising) {
                events.push(self.locate(step, t0, g0, t1, g1));
            }
        } else if g0 * g1 > 0.0 {
            // Possible pair of crossings: probe the midpoint, cheaply first.
            let tm = 0.5 * (t0 + t1);
            let h = t1 - t0;
            let (ya, yb, fa, fb) = (step.y_old(), step.y(), step.dydt_old(), step.dydt());
            let mut yh = [0.0; N];
            for i in 0..N {
                yh[i] = 0.5 * (ya[i] + yb[i]) + 0.125 * h * (fa[i] - fb[i]);
            }
            if (self.g)(tm, &yh) * g0 < 0.0 {
                let gm = (self.g)(tm, &step.interpolate(tm));
                if gm * g0 < 0.0 {
                    let first_rising = g0 < 0.0;
                    if self.wanted(first_rising) {
                        events.push(self.locate(step, t0, g0, tm, gm));
                    }
                    if self.wanted(!first_rising) {
                        events.push(self.locate(step, tm, gm, t1, g1));
                    }
                }
            }
        }
        events
    }

    /// Brent's root finder (zeroin) on `g(s, interpolate(s))` over the bracket
    /// `[a, b]` with `g(a) = fa`, `g(b) = fb` of opposite signs (or `fb = 0`).
    fn locate(&self, step: &Step<'_, N>, a: f64, fa: f64, b: f64, fb: f64) -> Event<N> {
        let g = |s: f64| (self.g)(s, &step.interpolate(s));
        let t = crate::roots::brent(
            |s| Ok::<f64, std::convert::Infallible>(g(s)),
            a,
            fa,
            b,
            fb,
            self.t_tol,
        )
        .map_or_else(|e| match e {}, |r| r.x);
        Event {
            t,
            y: step.interpolate(t),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::test_problems::*;
    use crate::ode::{Control, Dop853, OdeOptions};
    use std::f64::consts::PI;

    // ---- events -----------------------------------------------------------------

    fn events_on_harmonic(direction: Direction, t_end: f64) -> Vec<f64> {
        let mut loc = EventLocator::new(|_t: f64, y: &[f64; 2]| y[0], direction);
        let mut found = Vec::new();
        let mut obs = |s: &Step<'_, 2>| {
            found.extend(loc.check(s).iter().map(|e| e.t));
            Control::Continue
        };
        solver(1e-12, 1e-12)
            .integrate_with(&harmonic, 0.0, [1.0, 0.0], t_end, &mut obs)
            .unwrap();
        found
    }

    #[test]
    fn analytic_events_harmonic() {
        // y0 = cos t vanishes at π/2 + kπ: falling at k even, rising at k odd.
        let root = |k: usize| PI / 2.0 + k as f64 * PI;
        let check = |found: Vec<f64>, ks: &[usize]| {
            assert_eq!(found.len(), ks.len(), "found {found:?}");
            for (t, &k) in found.iter().zip(ks) {
                assert!(
                    (t - root(k)).abs() <= 1e-10,
                    "t = {t}, expected {}",
                    root(k)
                );
            }
        };
        check(events_on_harmonic(Direction::Both, 10.0), &[0, 1, 2]);
        check(events_on_harmonic(Direction::Falling, 10.0), &[0, 2]);
        check(events_on_harmonic(Direction::Rising, 10.0), &[1]);
        // Backward from 0 to −10: roots −π/2 (g goes 1 → 0 → −1: falling), −3π/2, −5π/2.
        let back = events_on_harmonic(Direction::Both, -10.0);
        assert_eq!(back.len(), 3);
        for (i, t) in back.iter().enumerate() {
            assert!((t + root(i)).abs() <= 1e-10);
        }
        let back_falling = events_on_harmonic(Direction::Falling, -10.0);
        assert_eq!(back_falling.len(), 2);
        assert!((back_falling[1] + root(2)).abs() <= 1e-10);
    }

    #[test]
    fn analytic_event_stop() {
        // Stop at the first rising root of cos t (3π/2): the outcome ends at the end
        // of the step containing it; the event state is (0, 1).
        let mut loc = EventLocator::new(|_t: f64, y: &[f64; 2]| y[0], Direction::Rising);
        let mut event = None;
        let mut obs = |s: &Step<'_, 2>| match loc.check(s).first() {
            Some(e) => {
                event = Some(*e);
                Control::Stop
            }
            None => Control::Continue,
        };
        let out = solver(1e-12, 1e-12)
            .integrate_with(&harmonic, 0.0, [1.0, 0.0], 100.0, &mut obs)
            .unwrap();
        let e = event.unwrap();
        assert!(out.stopped);
        assert!((e.t - 1.5 * PI).abs() <= 1e-10);
        assert!(out.t >= e.t && out.t < 100.0);
        assert!(e.y[0].abs() <= 1e-10 && (e.y[1] - 1.0).abs() <= 1e-10);
        assert!(max_abs_diff(&out.y, &harmonic_exact(out.t)) <= 1e-10);
    }

    #[test]
    fn analytic_event_double_crossing_in_one_step() {
        // y' = 1 in a single step 0 → 10 (h_init = 10; the method is exact), and
        // g = (y − 5)² − 0.01 > 0 at both ends with roots 4.9 (falling), 5.1 (rising)
        // inside the step: found through the midpoint probe.
        let f = |_t: f64, _y: &[f64; 1], d: &mut [f64; 1]| d[0] = 1.0;
        let opts = OdeOptions {
            h_init: 10.0,
            ..OdeOptions::default()
        };
        for (direction, expected) in [
            (Direction::Both, vec![4.9, 5.1]),
            (Direction::Falling, vec![4.9]),
            (Direction::Rising, vec![5.1]),
        ] {
            let mut loc = EventLocator::new(
                |_t: f64, y: &[f64; 1]| (y[0] - 5.0).powi(2) - 0.01,
                direction,
            )
            .with_tolerance(1e-13);
            let mut found = Vec::new();
            let mut obs = |s: &Step<'_, 1>| {
                found.extend(loc.check(s).iter().map(|e| e.t));
                Control::Continue
            };
            let out = Dop853::new(opts)
                .unwrap()
                .integrate_with(&f, 0.0, [0.0], 10.0, &mut obs)
                .unwrap();
            assert_eq!(out.stats.accepted, 1);
            assert_eq!(found.len(), expected.len(), "{direction:?}: {found:?}");
            for (t, e) in found.iter().zip(&expected) {
                assert!((t - e).abs() <= 1e-12, "{direction:?}: {t} vs {e}");
            }
        }
    }

    #[test]
    fn analytic_event_brent_tolerance() {
        // Root 1/3 of a cubic with a small slope there, bracketed by [0, 1]: located
        // to 4 ε |t| with t_tol = 0.
        let third = 1.0 / 3.0;
        let f = |s: f64| (s - third).powi(3) + 1e-3 * (s - third);
        let brent = |f: &dyn Fn(f64) -> f64, a: f64, fa, b: f64, fb, tol| {
            crate::roots::brent(|s| Ok::<f64, ()>(f(s)), a, fa, b, fb, tol)
                .unwrap()
                .x
        };
        let t = brent(&f, 0.0, f(0.0), 1.0, f(1.0), 0.0);
        assert!((t - third).abs() <= 4.0 * f64::EPSILON * third, "t = {t}");
        // With a tolerance the bracket stops earlier but stays within it.
        let t = brent(&f, 0.0, f(0.0), 1.0, f(1.0), 1e-6);
        assert!(
            (t - third).abs() <= 1e-6 + 4.0 * f64::EPSILON * third,
            "t = {t}"
        );
    }
}

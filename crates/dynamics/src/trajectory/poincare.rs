//! Poincaré sections: crossings of a hyperplane `n·y = c` of the state space, located on
//! the dense output by [`EventLocator`].

use super::body_frame::{BodyFrameSystem, default_kappa};
use super::quaternion::{Quat, quat_normalize};
use super::{TrajectoryError, check_state, invalid};
use crate::body::{Body, State};
use crate::ode::{Control, Direction, Dop853, EventLocator, OdeOptions, OdeStats, OdeSystem, Step};

/// A hyperplane `normal · y = offset` in `(P, L)` space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// Normal vector `n`.
    pub normal: State,
    /// Offset `c`.
    pub offset: f64,
}

impl Plane {
    /// The plane `x[index] = value` (index 0..6 = `P_a … L_c`); an error for any other
    /// index.
    pub fn coordinate(index: usize, value: f64) -> Result<Self, TrajectoryError> {
        if index >= 6 {
            return Err(invalid(
                "plane",
                format!("component index {index} out of range: 0..6 are P_a … L_c"),
            ));
        }
        let mut normal = [0.0; 6];
        normal[index] = 1.0;
        Ok(Self {
            normal,
            offset: value,
        })
    }

    /// `n·x − c` (positive on the side `n` points to).
    #[inline]
    pub fn signed(&self, x: &[f64]) -> f64 {
        (0..6).map(|j| self.normal[j] * x[j]).sum::<f64>() - self.offset
    }

    fn validate(&self) -> Result<(), TrajectoryError> {
        if !(self.normal.iter().all(|v| v.is_finite()) && self.offset.is_finite())
            || self.normal.iter().all(|v| *v == 0.0)
        {
            return Err(invalid("plane", format!("{self:?} is not a finite plane")));
        }
        Ok(())
    }
}

/// One crossing of a section plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing<const N: usize> {
    /// Time of the crossing.
    pub t: f64,
    /// State there.
    pub y: [f64; N],
    /// `true` if the orbit crosses along the normal (`n·ẏ > 0`).
    pub rising: bool,
}

fn crossings<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    y0: [f64; N],
    t_end: f64,
    plane: &Plane,
    direction: Direction,
    opts: OdeOptions,
) -> Result<(Vec<Crossing<N>>, OdeStats), TrajectoryError> {
    plane.validate()?;
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(invalid("t_end", format!("{t_end} must be finite and > 0")));
    }
    let solver = Dop853::new(opts)?;
    let mut loc = EventLocator::new(|_t: f64, y: &[f64; N]| plane.signed(y), direction);
    let mut found = Vec::new();
    let mut obs = |s: &Step<'_, N>| {
        for e in loc.check(s) {
            let mut f = [0.0; N];
            sys.rhs(e.t, &e.y, &mut f);
            found.push(Crossing {
                t: e.t,
                y: e.y,
                rising: plane.signed(&f) + plane.offset > 0.0,
            });
        }
        Control::Continue
    };
    let out = solver.integrate_with(sys, 0.0, y0, t_end, &mut obs)?;
    Ok((found, out.stats))
}

/// Crossings of `plane` by the orbit of `x0` over `[0, t_end]` in the given direction.
pub fn poincare_section(
    body: &Body,
    x0: State,
    t_end: f64,
    plane: &Plane,
    direction: Direction,
    opts: OdeOptions,
) -> Result<(Vec<Crossing<6>>, OdeStats), TrajectoryError> {
    check_state("initial state", &x0)?;
    let sys = |_t: f64, y: &State, dy: &mut State| *dy = body.rhs(y);
    crossings(&sys, x0, t_end, plane, direction, opts)
}

/// Crossings of `plane` (in the `(P, L)` components) by the 13-dimensional motion from
/// `x0` with orientation `q0` and centre of mass at the origin; the crossings carry
/// the orientation and position too (quaternion not normalised).
pub fn poincare_section_body_frame(
    body: &Body,
    x0: State,
    q0: Quat,
    t_end: f64,
    plane: &Plane,
    direction: Direction,
    opts: OdeOptions,
) -> Result<(Vec<Crossing<13>>, OdeStats), TrajectoryError> {
    check_state("initial state", &x0)?;
    let q0 = quat_normalize(&q0);
    if !q0.iter().all(|v| v.is_finite()) {
        return Err(invalid("initial orientation", format!("{q0:?}")));
    }
    let sys = BodyFrameSystem {
        body,
        kappa: default_kappa(body, &x0),
    };
    let y0 = [
        x0[0], x0[1], x0[2], x0[3], x0[4], x0[5], q0[0], q0[1], q0[2], q0[3], 0.0, 0.0, 0.0,
    ];
    crossings(&sys, y0, t_end, plane, direction, opts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::cross;
    use crate::testutil::assert_close;
    use crate::trajectory::tests::{opts, rel_drift};
    use crate::trajectory::{IDENTITY, rotate};

    #[test]
    fn analytic_free_rigid_body_section() {
        // P = 0: P stays 0, L·L and E are conserved, so the orbit in L is periodic and
        // each rising crossing of L_b = 0 is the same point; the lab angular momentum
        // h = R L is fixed, so the tips of a body axis at the crossings lie on a closed
        // curve: the circle {v : |v| = 1, v·ĥ = const}; the precession angle per period
        // is irrational in general, so they spread around it.
        let body = Body::paper();
        let x0 = [0.0, 0.0, 0.0, 1.0, 0.2, 0.3];
        let ll = |x: &[f64]| x[3] * x[3] + x[4] * x[4] + x[5] * x[5];
        let e0 = body.invariants(&x0).energy;
        let (cr, _) = poincare_section_body_frame(
            &body,
            x0,
            IDENTITY,
            700.0,
            &Plane::coordinate(4, 0.0).unwrap(),
            Direction::Rising,
            opts(1e-12),
        )
        .unwrap();
        assert!(cr.len() > 20, "{} crossings", cr.len());
        let h = rotate(&IDENTITY, &[x0[3], x0[4], x0[5]]);
        let hn = ll(&x0).sqrt();
        let hh = [h[0] / hn, h[1] / hn, h[2] / hn];
        let first = cr[0].y;
        let mut angles = Vec::new();
        let c0 = x0[5] / hn; // e_c · L̂ at the crossing point
        let _ = c0;
        let mut cos_ref = None;
        for c in &cr {
            let y = c.y;
            assert!(c.rising);
            assert_eq!(&y[..3], &[0.0; 3]);
            assert!(rel_drift(ll(&x0), ll(&y), 0.0) <= 1e-9);
            let x: State = [y[0], y[1], y[2], y[3], y[4], y[5]];
            assert!(rel_drift(e0, body.invariants(&x).energy, 0.0) <= 1e-9);
            assert!(y[4].abs() <= 1e-12);
            // the same point in L space
            for k in 3..6 {
                assert_close(y[k], first[k], 0.0, 1e-8);
            }
            let q = [y[6], y[7], y[8], y[9]];
            let lab = rotate(&q, &[y[3], y[4], y[5]]);
            for k in 0..3 {
                assert_close(lab[k], h[k], 0.0, 1e-9);
            }
            // tip of the c axis on the circle around ĥ
            let v = rotate(&q, &[0.0, 0.0, 1.0]);
            let cosv = v[0] * hh[0] + v[1] * hh[1] + v[2] * hh[2];
            let cref = *cos_ref.get_or_insert(cosv);
            assert_close(cosv, cref, 0.0, 1e-9);
            // azimuth around ĥ
            let perp = [
                v[0] - cosv * hh[0],
                v[1] - cosv * hh[1],
                v[2] - cosv * hh[2],
            ];
            let e1 = {
                let a = cross(&hh, &[0.0, 0.0, 1.0]);
                let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
                [a[0] / n, a[1] / n, a[2] / n]
            };
            let e2 = cross(&hh, &e1);
            let ang = (perp[0] * e2[0] + perp[1] * e2[1] + perp[2] * e2[2])
                .atan2(perp[0] * e1[0] + perp[1] * e1[1] + perp[2] * e1[2]);
            angles.push(ang);
        }
        // spread over the circle: the largest gap between azimuths is small
        angles.sort_by(f64::total_cmp);
        let mut gap = angles[0] + 2.0 * std::f64::consts::PI - angles[angles.len() - 1];
        for w in angles.windows(2) {
            gap = gap.max(w[1] - w[0]);
        }
        assert!(
            gap < 1.0,
            "largest azimuth gap {gap}, {} crossings: {angles:?}",
            angles.len()
        );
    }

    #[test]
    fn regress_plane_index_out_of_range() {
        // Was an assert! (a panic) in Plane::coordinate.
        for index in [6, 12] {
            let err = Plane::coordinate(index, 0.0).unwrap_err();
            assert!(
                matches!(err, TrajectoryError::InvalidInput { name: "plane", .. }),
                "{err:?}"
            );
            assert!(err.to_string().contains(&format!("index {index}")), "{err}");
        }
        let p = Plane::coordinate(5, 0.25).unwrap();
        assert_eq!(p.signed(&[0.0, 0.0, 0.0, 0.0, 0.0, 1.0]), 0.75);
    }
}

//! The body's motion in space: the body-frame state `(P, L)` completed by the orientation
//! quaternion and the centre of mass, integrated with the quaternion stabilisation of the
//! module docs of [`super`].

use super::quaternion::{Quat, quat_mul, quat_norm, quat_normalize, rotate};
use super::{TrajectoryError, check_state, invalid};
use crate::body::{Body, State, Vec3, cross};
use crate::ode::{Cancel, Control, Dop853, Never, OdeOptions, OdeStats, OdeSystem, Step};

/// The 13-dimensional state: `P` (0..3), `L` (3..6), `q` (6..10), centre of mass (10..13).
pub type FullState = [f64; 13];

/// The lab-frame linear and angular momentum `(R P, R L + x × R P)` about the lab
/// origin; both are conserved by the full motion (the impulse of the body–fluid system).
pub fn lab_momenta(y: &FullState) -> (Vec3, Vec3) {
    let q = [y[6], y[7], y[8], y[9]];
    let p = rotate(&q, &[y[0], y[1], y[2]]);
    let l = rotate(&q, &[y[3], y[4], y[5]]);
    let xp = cross(&[y[10], y[11], y[12]], &p);
    (p, [l[0] + xp[0], l[1] + xp[1], l[2] + xp[2]])
}

/// The 13-dimensional system `(P, L, q, x)` with the quaternion stabilisation
/// `κ (1 − |q|²) q` (see the module docs).
#[derive(Clone, Copy, Debug)]
pub struct BodyFrameSystem<'a> {
    /// The body.
    pub body: &'a Body,
    /// The stabilisation rate `κ ≥ 0` (0 switches it off).
    pub kappa: f64,
}

impl BodyFrameSystem<'_> {
    /// The right-hand side at `y`.
    #[inline]
    pub fn eval(&self, y: &FullState) -> FullState {
        let x: State = [y[0], y[1], y[2], y[3], y[4], y[5]];
        let f = self.body.rhs(&x);
        let v = self.body.velocities(&x);
        let q = [y[6], y[7], y[8], y[9]];
        let w = [0.0, 0.5 * v[3], 0.5 * v[4], 0.5 * v[5]];
        let qd = quat_mul(&q, &w);
        let n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
        let k = self.kappa * (1.0 - n2);
        let xd = rotate(&q, &[v[0], v[1], v[2]]);
        [
            f[0],
            f[1],
            f[2],
            f[3],
            f[4],
            f[5],
            qd[0] + k * q[0],
            qd[1] + k * q[1],
            qd[2] + k * q[2],
            qd[3] + k * q[3],
            xd[0],
            xd[1],
            xd[2],
        ]
    }
}

impl OdeSystem<13> for BodyFrameSystem<'_> {
    #[inline]
    fn rhs(&self, _t: f64, y: &FullState, dydt: &mut FullState) {
        *dydt = self.eval(y);
    }
}

/// The default stabilisation rate: `1 + |Ω(x₀)|`, the body's rotation rate scale.
pub fn default_kappa(body: &Body, x0: &State) -> f64 {
    let v = body.velocities(x0);
    1.0 + (v[3] * v[3] + v[4] * v[4] + v[5] * v[5]).sqrt()
}

/// A sampled trajectory with the body's motion in space.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyFrameSamples {
    /// Sample times.
    pub t: Vec<f64>,
    /// Body-frame states `(P, L)`.
    pub x: Vec<State>,
    /// Orientations (normalised unit quaternions).
    pub q: Vec<Quat>,
    /// Centre-of-mass positions in the lab frame.
    pub r: Vec<Vec3>,
    /// Largest `| |q| − 1 |` of the integrated quaternion at the step ends.
    pub max_quat_defect: f64,
    /// Largest `| |q| − 1 |` of the dense-output quaternion at the samples before
    /// normalisation (the order-7 interpolant is less accurate than the steps).
    pub max_sample_defect: f64,
    /// Work counters.
    pub stats: OdeStats,
}

/// Integrates `(P, L, q, x)` from `x0` with `q = q0`, centre of mass `r0`, and samples
/// the given `times` (finite, non-decreasing, starting at or after 0) by dense output.
pub fn sample_body_frame(
    body: &Body,
    x0: State,
    q0: Quat,
    r0: Vec3,
    times: &[f64],
    opts: OdeOptions,
) -> Result<BodyFrameSamples, TrajectoryError> {
    sample_body_frame_cancellable(body, x0, q0, r0, times, opts, &Never)
}

/// [`sample_body_frame`] polling `cancel` between steps
/// ([`Dop853::integrate_cancellable`]): it ends with
/// [`OdeError::Cancelled`](crate::ode::OdeError::Cancelled) once `cancel` asks to stop;
/// never cancelled, the same steps and samples.
pub fn sample_body_frame_cancellable<C: Cancel + ?Sized>(
    body: &Body,
    x0: State,
    q0: Quat,
    r0: Vec3,
    times: &[f64],
    opts: OdeOptions,
    cancel: &C,
) -> Result<BodyFrameSamples, TrajectoryError> {
    check_state("initial state", &x0)?;
    let qn = quat_norm(&q0);
    if !(qn.is_finite() && qn > 0.0 && r0.iter().all(|v| v.is_finite())) {
        return Err(invalid(
            "initial orientation",
            format!("q = {q0:?}, r = {r0:?}"),
        ));
    }
    let q0 = quat_normalize(&q0);
    let Some(&t_end) = times.last() else {
        return Ok(BodyFrameSamples {
            t: vec![],
            x: vec![],
            q: vec![],
            r: vec![],
            max_quat_defect: 0.0,
            max_sample_defect: 0.0,
            stats: OdeStats::default(),
        });
    };
    let mut prev = 0.0;
    for &t in times {
        if !(t.is_finite() && t >= prev) {
            return Err(invalid("sample times", format!("{t} is not >= {prev}")));
        }
        prev = t;
    }
    let sys = BodyFrameSystem {
        body,
        kappa: default_kappa(body, &x0),
    };
    let y0: FullState = [
        x0[0], x0[1], x0[2], x0[3], x0[4], x0[5], q0[0], q0[1], q0[2], q0[3], r0[0], r0[1], r0[2],
    ];
    let mut out = BodyFrameSamples {
        t: times.to_vec(),
        x: Vec::with_capacity(times.len()),
        q: Vec::with_capacity(times.len()),
        r: Vec::with_capacity(times.len()),
        max_quat_defect: 0.0,
        max_sample_defect: 0.0,
        stats: OdeStats::default(),
    };
    let push = |out: &mut BodyFrameSamples, y: &FullState| {
        let q = [y[6], y[7], y[8], y[9]];
        out.max_sample_defect = out.max_sample_defect.max((quat_norm(&q) - 1.0).abs());
        out.x.push([y[0], y[1], y[2], y[3], y[4], y[5]]);
        out.q.push(quat_normalize(&q));
        out.r.push([y[10], y[11], y[12]]);
    };
    let mut idx = 0;
    while idx < times.len() && times[idx] == 0.0 {
        push(&mut out, &y0);
        idx += 1;
    }
    if idx == times.len() {
        return Ok(out);
    }
    let solver = Dop853::new(opts)?;
    let mut defect = 0.0f64;
    let mut obs = |s: &Step<'_, 13>| {
        let y = s.y();
        defect = defect.max((quat_norm(&[y[6], y[7], y[8], y[9]]) - 1.0).abs());
        while idx < times.len() && times[idx] <= s.t() {
            let y = s.interpolate(times[idx]);
            push(&mut out, &y);
            idx += 1;
        }
        Control::Continue
    };
    let outcome = solver.integrate_cancellable(&sys, 0.0, y0, t_end, &mut obs, cancel)?;
    out.max_quat_defect = defect;
    out.stats = outcome.stats;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::assert_close;
    use crate::trajectory::IDENTITY;
    use crate::trajectory::ic_solve::lp_scale;
    use crate::trajectory::tests::{opts, rel_drift};

    #[test]
    fn invariant_cancellable_body_frame_is_the_plain_one_until_cancelled() {
        // never cancelled: bitwise the samples and steps of `sample_body_frame`;
        // cancelled: OdeError::Cancelled at the first poll
        use std::sync::atomic::AtomicBool;
        let body = Body::paper();
        let x0 = [0.0, -21.1279, 0.0, 2.9133, 0.0, 0.02];
        let times: Vec<f64> = (0..=100).map(|n| n as f64).collect();
        let run = |stop: bool| {
            let flag = AtomicBool::new(stop);
            sample_body_frame_cancellable(&body, x0, IDENTITY, [0.0; 3], &times, opts(1e-12), &flag)
        };
        let plain = sample_body_frame(&body, x0, IDENTITY, [0.0; 3], &times, opts(1e-12)).unwrap();
        let never = run(false).unwrap();
        assert_eq!(
            (&never.x, &never.q, &never.r),
            (&plain.x, &plain.q, &plain.r)
        );
        assert_eq!(never.stats, plain.stats);
        assert!(matches!(
            run(true),
            Err(TrajectoryError::Ode(crate::ode::OdeError::Cancelled {
                steps: 0,
                ..
            }))
        ));
    }

    #[test]
    fn invariant_body_frame_long_run() {
        // zone7fol dark grey (the most energetic preset): invariants, unit quaternion
        // and the lab-frame impulse over a long run at rtol 1e-12.
        let body = Body::paper();
        let x0 = [0.0, -21.1279, 0.0, 2.9133, 0.0, 0.02];
        let times: Vec<f64> = (0..=500).map(|n| n as f64).collect();
        let s = sample_body_frame(&body, x0, IDENTITY, [0.0; 3], &times, opts(1e-12)).unwrap();
        assert!(s.max_quat_defect <= 1e-12, "defect {:e}", s.max_quat_defect);
        assert!(
            s.max_sample_defect <= 1e-10,
            "defect {:e}",
            s.max_sample_defect
        );
        assert!(
            s.q.iter()
                .all(|q| (quat_norm(q) - 1.0).abs() <= 4.0 * f64::EPSILON)
        );
        let i0 = body.invariants(&x0);
        let y0: FullState = [
            x0[0], x0[1], x0[2], x0[3], x0[4], x0[5], 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ];
        let (p0, l0) = lab_momenta(&y0);
        let mut worst = [0.0f64; 3];
        for n in 0..s.t.len() {
            let i = body.invariants(&s.x[n]);
            worst[0] = worst[0].max(rel_drift(i0.energy, i.energy, 0.0));
            worst[1] = worst[1].max(rel_drift(i0.p_dot_p, i.p_dot_p, 0.0));
            worst[2] = worst[2].max((i.l_dot_p - i0.l_dot_p).abs() / lp_scale(&x0));
            assert!(
                worst.iter().all(|w| *w <= 1e-9),
                "t = {}: {worst:?}",
                s.t[n]
            );
            let q = s.q[n];
            let r = s.r[n];
            let y = [
                s.x[n][0], s.x[n][1], s.x[n][2], s.x[n][3], s.x[n][4], s.x[n][5], q[0], q[1], q[2],
                q[3], r[0], r[1], r[2],
            ];
            let (p, l) = lab_momenta(&y);
            for k in 0..3 {
                // lab impulse conserved (R P) and lab angular impulse (R L + x × R P)
                assert_close(p[k], p0[k], 0.0, 1e-9 * 21.2);
                assert_close(l[k], l0[k], 0.0, 1e-9 * (21.2 * 500.0));
            }
        }
        println!(
            "drifts {worst:?}, quaternion defect {:e} (samples {:e}), {} steps",
            s.max_quat_defect, s.max_sample_defect, s.stats.accepted
        );
        // and the quaternion stabilisation does not change the solution: compare with
        // the unstabilised system at t = 20 (this orbit is chaotic: at t = 50 the two
        // differ by ~1e-8 through the amplification of rtol-level differences alone)
        let t50 = 20.0;
        let y0s = y0;
        let plain = Dop853::new(opts(1e-12))
            .unwrap()
            .integrate(
                &BodyFrameSystem {
                    body: &body,
                    kappa: 0.0,
                },
                0.0,
                y0s,
                t50,
            )
            .unwrap();
        let stab = &s;
        let q50 = quat_normalize(&[plain.y[6], plain.y[7], plain.y[8], plain.y[9]]);
        for k in 0..4 {
            assert_close(stab.q[20][k], q50[k], 0.0, 1e-8);
        }
        for k in 0..3 {
            assert_close(stab.r[20][k], plain.y[10 + k], 0.0, 1e-7);
        }
    }
}

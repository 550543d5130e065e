//! The `--breakdown` study: where the time of one Floquet point goes. Copies of the
//! library's 12-dimensional system (sparse, dense and written-out `A`) integrated through
//! the public integrator, the alternatives that the reversing symmetries allow (full, half
//! and quarter period), and a batching proposal (points of one mode as one system). One
//! study, so one file.

use kirchhoff_dynamics::Body;
use kirchhoff_dynamics::ode::{Control, Dop853, OdeOptions, OdeStats, OdeSystem, Step};
use kirchhoff_dynamics::planar::{Family, Mode, PlanarOrbit};
use kirchhoff_floquet::{FloquetOptions, OutOfPlane, evaluate};
use serde_json::{Value, json};
use std::hint::black_box;

use crate::{Point, median, rel_diff, time_ns};

type M3 = [[f64; 3]; 3];

/// Same equations as `kirchhoff_floquet`'s private `Variational` (sparse `A`).
struct Sparse {
    entries: [(usize, usize, usize, f64); 9],
    nnz: usize,
    inv_mi: f64,
    inv_mk: f64,
    inv_ij: f64,
    s: f64,
}

/// The dense variant: `A = P_i A_Pi + P_k A_Pk + L_j A_Lj` formed at every call.
struct Dense {
    oop: OutOfPlane,
    inv_mi: f64,
    inv_mk: f64,
    inv_ij: f64,
    s: f64,
}

impl Sparse {
    fn new(body: &Body, oop: &OutOfPlane) -> Self {
        let mut entries = [(0, 0, 0, 0.0); 9];
        let mut nnz = 0;
        for r in 0..3 {
            for c in 0..3 {
                for n in 0..3 {
                    let v = oop.coeff[n][r][c];
                    if v != 0.0 {
                        entries[nnz.min(8)] = (r, c, n, v);
                        nnz += 1;
                    }
                }
            }
        }
        assert!(nnz <= 9);
        let ax = oop.axes;
        Self {
            entries,
            nnz,
            inv_mi: 1.0 / body.m_diag()[ax.i],
            inv_mk: 1.0 / body.m_diag()[ax.k],
            inv_ij: 1.0 / body.i_diag()[ax.j],
            s: ax.s,
        }
    }
}

impl OdeSystem<12> for Sparse {
    #[inline]
    fn rhs(&self, _t: f64, y: &[f64; 12], dy: &mut [f64; 12]) {
        let base = [y[0], y[1], y[2]];
        let w = base[2] * self.inv_ij;
        dy[0] = -self.s * w * base[1];
        dy[1] = self.s * w * base[0];
        dy[2] = self.s * (self.inv_mi - self.inv_mk) * base[0] * base[1];
        dy[3..].fill(0.0);
        for &(r, c, n, v) in &self.entries[..self.nnz] {
            let a = v * base[n];
            for q in 0..3 {
                dy[3 + 3 * r + q] += a * y[3 + 3 * c + q];
            }
        }
    }
}

impl OdeSystem<12> for Dense {
    #[inline]
    fn rhs(&self, _t: f64, y: &[f64; 12], dy: &mut [f64; 12]) {
        let (pi, pk, lj) = (y[0], y[1], y[2]);
        let w = lj * self.inv_ij;
        dy[0] = -self.s * w * pk;
        dy[1] = self.s * w * pi;
        dy[2] = self.s * (self.inv_mi - self.inv_mk) * pi * pk;
        let a = self.oop.matrix(&[pi, pk, lj]);
        for r in 0..3 {
            for c in 0..3 {
                dy[3 + 3 * r + c] = a[r][0] * y[3 + c] + a[r][1] * y[6 + c] + a[r][2] * y[9 + c];
            }
        }
    }
}

/// The proposal: the pattern of `A` is the same for all six modes,
/// `A = [[0, a₀₁P_k, a₀₂P_i], [a₁₀P_k, 0, a₁₂L_j], [a₂₀P_i, a₂₁L_j, 0]]`, so the six
/// coefficients can be fixed fields and the product written out (no index lists).
struct Fixed {
    a: [f64; 6],
    inv_ij: f64,
    c_lj: f64,
    s: f64,
}

impl Fixed {
    /// `None` if the block does not have the common pattern.
    fn new(sp: &Sparse) -> Option<Self> {
        // (row, col, base component) of a01, a02, a10, a12, a20, a21
        let slots = [
            (0, 1, 1),
            (0, 2, 0),
            (1, 0, 1),
            (1, 2, 2),
            (2, 0, 0),
            (2, 1, 2),
        ];
        let mut a = [0.0; 6];
        for &(r, c, n, v) in &sp.entries[..sp.nnz] {
            let at = slots.iter().position(|&q| q == (r, c, n))?;
            a[at] = v;
        }
        Some(Self {
            a,
            inv_ij: sp.inv_ij,
            c_lj: sp.s * (sp.inv_mi - sp.inv_mk),
            s: sp.s,
        })
    }
}

impl OdeSystem<12> for Fixed {
    #[inline]
    fn rhs(&self, _t: f64, y: &[f64; 12], dy: &mut [f64; 12]) {
        let (pi, pk, lj) = (y[0], y[1], y[2]);
        let w = self.s * lj * self.inv_ij;
        dy[0] = -w * pk;
        dy[1] = w * pi;
        dy[2] = self.c_lj * pi * pk;
        let a = &self.a;
        let (a01, a02, a10) = (a[0] * pk, a[1] * pi, a[2] * pk);
        let (a12, a20, a21) = (a[3] * lj, a[4] * pi, a[5] * lj);
        for q in 0..3 {
            let (r0, r1, r2) = (y[3 + q], y[6 + q], y[9 + q]);
            dy[3 + q] = a01 * r1 + a02 * r2;
            dy[6 + q] = a10 * r0 + a12 * r2;
            dy[9 + q] = a20 * r0 + a21 * r1;
        }
    }
}

fn mul3(a: &M3, b: &M3) -> M3 {
    let mut o = [[0.0; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            o[r][c] = a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c];
        }
    }
    o
}

/// `R Φ⁻¹ R Φ` with `R = diag(sgn)` (`det Φ = 1`: the inverse is the adjugate).
fn reflect_compose(phi: &M3, sgn: [f64; 3]) -> M3 {
    let a = phi;
    let adj = [
        [
            a[1][1] * a[2][2] - a[1][2] * a[2][1],
            a[0][2] * a[2][1] - a[0][1] * a[2][2],
            a[0][1] * a[1][2] - a[0][2] * a[1][1],
        ],
        [
            a[1][2] * a[2][0] - a[1][0] * a[2][2],
            a[0][0] * a[2][2] - a[0][2] * a[2][0],
            a[0][2] * a[1][0] - a[0][0] * a[1][2],
        ],
        [
            a[1][0] * a[2][1] - a[1][1] * a[2][0],
            a[0][1] * a[2][0] - a[0][0] * a[2][1],
            a[0][0] * a[1][1] - a[0][1] * a[1][0],
        ],
    ];
    let det = a[0][0] * adj[0][0] + a[0][1] * adj[1][0] + a[0][2] * adj[2][0];
    let mut m = adj;
    for r in 0..3 {
        for c in 0..3 {
            m[r][c] *= sgn[r] * sgn[c] / det;
        }
    }
    mul3(&m, phi)
}

/// Φ(t_end) from the identity at 0 (one segment, from the closed-form state at 0).
fn phi_over<S: OdeSystem<12>>(
    sys: &S,
    orbit: &PlanarOrbit,
    t_end: f64,
    rtol: f64,
) -> (M3, OdeStats) {
    let mut y = [0.0; 12];
    y[..3].copy_from_slice(&orbit.in_plane_at(0.0));
    for n in 0..3 {
        y[3 + 4 * n] = 1.0;
    }
    let opts = OdeOptions {
        rtol,
        atol: rtol,
        ..OdeOptions::default()
    };
    let out = Dop853::new(opts)
        .unwrap()
        .integrate(sys, 0.0, y, t_end)
        .unwrap();
    let mut phi = [[0.0; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            phi[r][c] = out.y[3 + 3 * r + c];
        }
    }
    (phi, out.stats)
}

/// Which way `Tr C` is built in the symmetry study.
#[derive(Clone, Copy)]
enum Span {
    Full,
    Half,
    Quarter,
}

const S_HALF: [f64; 3] = [1.0, -1.0, 1.0];

/// The reversor about `t = τ/4`: for tumbling `P_k(τ/4) = 0` (`P_k → −P_k`), for
/// flutter `L_j(τ/4) = 0` (`L → −L` alone).
fn s_quarter(mode: Mode) -> [f64; 3] {
    match mode.family {
        Family::Tumble => [1.0, 1.0, -1.0],
        Family::Flutter => [1.0, -1.0, -1.0],
    }
}

fn trace_by<S: OdeSystem<12>>(
    sys: &S,
    orbit: &PlanarOrbit,
    span: Span,
    rtol: f64,
) -> (f64, OdeStats) {
    let tau = orbit.period;
    let (c, st) = match span {
        Span::Full => phi_over(sys, orbit, tau, rtol),
        Span::Half => {
            let (ph, st) = phi_over(sys, orbit, 0.5 * tau, rtol);
            (reflect_compose(&ph, S_HALF), st)
        }
        Span::Quarter => {
            let (pq, st) = phi_over(sys, orbit, 0.25 * tau, rtol);
            let ph = reflect_compose(&pq, s_quarter(orbit.mode));
            (reflect_compose(&ph, S_HALF), st)
        }
    };
    (c[0][0] + c[1][1] + c[2][2], st)
}

/// The inverse of a 3×3 matrix by its adjugate.
fn inv3(a: &M3) -> M3 {
    let mut m = reflect_compose_inv(a);
    let det = a[0][0] * m[0][0] + a[0][1] * m[1][0] + a[0][2] * m[2][0];
    for v in m.iter_mut().flatten() {
        *v /= det;
    }
    m
}

fn reflect_compose_inv(a: &M3) -> M3 {
    [
        [
            a[1][1] * a[2][2] - a[1][2] * a[2][1],
            a[0][2] * a[2][1] - a[0][1] * a[2][2],
            a[0][1] * a[1][2] - a[0][2] * a[1][1],
        ],
        [
            a[1][2] * a[2][0] - a[1][0] * a[2][2],
            a[0][0] * a[2][2] - a[0][2] * a[2][0],
            a[0][2] * a[1][0] - a[0][0] * a[1][2],
        ],
        [
            a[1][0] * a[2][1] - a[1][1] * a[2][0],
            a[0][1] * a[2][0] - a[0][0] * a[2][1],
            a[0][0] * a[1][1] - a[0][1] * a[1][0],
        ],
    ]
}

fn conj(a: &M3, sgn: [f64; 3]) -> M3 {
    let mut m = *a;
    for r in 0..3 {
        for c in 0..3 {
            m[r][c] *= sgn[r] * sgn[c];
        }
    }
    m
}

/// Φ(t_end) and Φ(t_end)⁻¹ as products of segments, each from the identity on the
/// closed-form orbit, ending at `t_end` or once an entry exceeds `growth` (the library's
/// policy without the resynchronization checkpoints); the step size is carried over.
fn phi_segmented<S: OdeSystem<12>>(
    sys: &S,
    orbit: &PlanarOrbit,
    t_end: f64,
    rtol: f64,
    growth: f64,
) -> (M3, M3, OdeStats) {
    let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let (mut phi, mut inv) = (id, id);
    let mut stats = OdeStats::default();
    let mut opts = OdeOptions {
        rtol,
        atol: rtol,
        ..OdeOptions::default()
    };
    let mut t = 0.0;
    while t < t_end {
        let mut y = [0.0; 12];
        y[..3].copy_from_slice(&orbit.in_plane_at(t));
        for n in 0..3 {
            y[3 + 4 * n] = 1.0;
        }
        let mut obs = |st: &Step<'_, 12>| {
            if st.y()[3..].iter().any(|v| v.abs() > growth) {
                Control::Stop
            } else {
                Control::Continue
            }
        };
        let out = Dop853::new(opts)
            .unwrap()
            .integrate_with(sys, t, y, t_end, &mut obs)
            .unwrap();
        opts.h_init = out.h_next;
        stats += out.stats;
        let mut seg = [[0.0; 3]; 3];
        for r in 0..3 {
            for c in 0..3 {
                seg[r][c] = out.y[3 + 3 * r + c];
            }
        }
        phi = mul3(&seg, &phi);
        inv = mul3(&inv, &inv3(&seg));
        t = if out.stopped { out.t } else { t_end };
    }
    (phi, inv, stats)
}

/// Tr C from the half period (`C = S Φh⁻¹ S Φh`) or the quarter period
/// (`Φh = R Φq⁻¹ R Φq`), both segmented.
fn trace_segmented<S: OdeSystem<12>>(
    sys: &S,
    orbit: &PlanarOrbit,
    quarter: bool,
    rtol: f64,
) -> (f64, OdeStats) {
    let tau = orbit.period;
    let (phi_h, inv_h, st) = if quarter {
        let (pq, iq, st) = phi_segmented(sys, orbit, 0.25 * tau, rtol, 1e3);
        let r = s_quarter(orbit.mode);
        // Φh = R Φq⁻¹ R Φq and Φh⁻¹ = Φq⁻¹ R Φq R
        (mul3(&conj(&iq, r), &pq), mul3(&iq, &conj(&pq, r)), st)
    } else {
        phi_segmented(sys, orbit, 0.5 * tau, rtol, 1e3)
    };
    let c = mul3(&conj(&inv_h, S_HALF), &phi_h);
    (c[0][0] + c[1][1] + c[2][2], st)
}

/// The batching proposal: `B` points of one mode as one system of `12·B` equations with a
/// shared step size, in the normalized time `s = t/τ` (each point's RHS scaled by its own
/// τ, so that all reach the quarter period at `s = 1/4` together).
struct Batch<const B: usize> {
    sys: [Fixed; B],
    tau: [f64; B],
}

impl<const B: usize, const N: usize> OdeSystem<N> for Batch<B> {
    #[inline]
    fn rhs(&self, _t: f64, y: &[f64; N], dy: &mut [f64; N]) {
        for b in 0..B {
            let yb: &[f64; 12] = y[12 * b..12 * b + 12].try_into().unwrap();
            let mut d = [0.0; 12];
            self.sys[b].rhs(0.0, yb, &mut d);
            for (o, v) in dy[12 * b..12 * b + 12].iter_mut().zip(d) {
                *o = self.tau[b] * v;
            }
        }
    }
}

/// Tr C of `B` points from one batched quarter-period integration (one segment).
fn batch_quarter<const B: usize, const N: usize>(
    batch: &Batch<B>,
    orbits: &[PlanarOrbit; B],
    rtol: f64,
) -> ([f64; B], OdeStats) {
    let mut y = [0.0; N];
    for b in 0..B {
        y[12 * b..12 * b + 3].copy_from_slice(&orbits[b].in_plane_at(0.0));
        for n in 0..3 {
            y[12 * b + 3 + 4 * n] = 1.0;
        }
    }
    let opts = OdeOptions {
        rtol,
        atol: rtol,
        ..OdeOptions::default()
    };
    let out = Dop853::new(opts)
        .unwrap()
        .integrate(batch, 0.0, y, 0.25)
        .unwrap();
    let mut tr = [0.0; B];
    for b in 0..B {
        let mut pq = [[0.0; 3]; 3];
        for r in 0..3 {
            for c in 0..3 {
                pq[r][c] = out.y[12 * b + 3 + 3 * r + c];
            }
        }
        let ph = reflect_compose(&pq, s_quarter(orbits[b].mode));
        let cm = reflect_compose(&ph, S_HALF);
        tr[b] = cm[0][0] + cm[1][1] + cm[2][2];
    }
    (tr, out.stats)
}

/// Median per-point time of batched quarter periods over groups of `B` consecutive points
/// of one mode, against the same points one by one (one segment each).
fn batch_timing<const B: usize, const N: usize>(
    body: &Body,
    points: &[Point],
    rtol: f64,
    samples: usize,
) -> Value {
    let (mut per_point, mut single, mut steps_b, mut steps_1) = (vec![], vec![], vec![], vec![]);
    let mut max_diff = 0.0f64;
    let mut groups = 0usize;
    let mut start = 0;
    while start + B <= points.len() {
        let g = &points[start..start + B];
        if g.iter().any(|p| p.name != g[0].name) {
            start += 1;
            continue;
        }
        let orbits: [PlanarOrbit; B] =
            std::array::from_fn(|b| PlanarOrbit::new(body, g[b].mode, g[b].r, 1.0).unwrap());
        let fixed: [Fixed; B] = std::array::from_fn(|b| {
            Fixed::new(&Sparse::new(body, &OutOfPlane::new(body, orbits[b].axes))).unwrap()
        });
        let batch = Batch {
            sys: fixed,
            tau: std::array::from_fn(|b| orbits[b].period),
        };
        let (tr, st) = batch_quarter::<B, N>(&batch, &orbits, rtol);
        for b in 0..B {
            max_diff = max_diff.max(rel_diff(tr[b], g[b].trace_ref));
        }
        steps_b.push((st.accepted + st.rejected) as f64);
        let t = time_ns(samples, || {
            black_box(batch_quarter::<B, N>(black_box(&batch), &orbits, rtol));
        });
        per_point.push(t / B as f64);
        let mut t1 = 0.0;
        for b in 0..B {
            let (_, st1) = trace_by(&batch.sys[b], &orbits[b], Span::Quarter, rtol);
            steps_1.push((st1.accepted + st1.rejected) as f64);
            t1 += time_ns(samples, || {
                black_box(trace_by(
                    &batch.sys[b],
                    black_box(&orbits[b]),
                    Span::Quarter,
                    rtol,
                ));
            });
        }
        single.push(t1 / B as f64);
        groups += 1;
        start += B;
    }
    json!({
        "batch": B,
        "groups": groups,
        "per_point_ns_median": median(&per_point),
        "single_per_point_ns_median": median(&single),
        "steps_batch_median": median(&steps_b),
        "steps_single_median": median(&steps_1),
        "max_rel_diff": max_diff,
    })
}

pub(crate) fn breakdown(body: &Body, points: &[Point], samples: usize) -> Value {
    let rtol = 1e-10;
    // one RHS evaluation (throughput: inputs and outputs through black_box)
    let orbit0 = PlanarOrbit::new(body, points[0].mode, points[0].r, 1.0).unwrap();
    let oop0 = OutOfPlane::new(body, orbit0.axes);
    let sp = Sparse::new(body, &oop0);
    let de = Dense {
        oop: oop0,
        inv_mi: sp.inv_mi,
        inv_mk: sp.inv_mk,
        inv_ij: sp.inv_ij,
        s: sp.s,
    };
    let mut y = [0.0; 12];
    y[..3].copy_from_slice(&orbit0.in_plane_at(0.3));
    for (n, v) in y[3..].iter_mut().enumerate() {
        *v = 0.1 * n as f64 - 0.4;
    }
    let mut dy = [0.0; 12];
    let rhs_sparse = time_ns(samples, || {
        for _ in 0..1000 {
            sp.rhs(0.0, black_box(&y), &mut dy);
            black_box(&mut dy);
        }
    }) / 1000.0;
    let rhs_dense = time_ns(samples, || {
        for _ in 0..1000 {
            de.rhs(0.0, black_box(&y), &mut dy);
            black_box(&mut dy);
        }
    }) / 1000.0;
    let fx = Fixed::new(&sp).expect("common pattern");
    let rhs_fixed = time_ns(samples, || {
        for _ in 0..1000 {
            fx.rhs(0.0, black_box(&y), &mut dy);
            black_box(&mut dy);
        }
    }) / 1000.0;
    // closed-form orbit: construction (K(m) …) and one evaluation of the Jacobi functions
    let p = &points[points.len() / 2];
    let orbit_new = time_ns(samples, || {
        black_box(PlanarOrbit::new(body, p.mode, black_box(p.r), 1.0).unwrap());
    });
    let orbit_at = time_ns(samples, || {
        black_box(orbit0.in_plane_at(black_box(0.37)));
    });
    // per point: the integrator alone on the copy over the half period (as the library),
    // and the three spans
    let mut rows = Vec::new();
    let (mut t_lib, mut t_half, mut t_full, mut t_quarter) = (vec![], vec![], vec![], vec![]);
    let (mut t_half_fixed, mut t_quarter_fixed) = (vec![], vec![]);
    let (mut t_half_seg, mut t_quarter_seg, mut t_quarter_seg_fixed) = (vec![], vec![], vec![]);
    let (mut ev_half_seg, mut ev_quarter_seg) = (vec![], vec![]);
    let (mut d_half_seg, mut d_quarter_seg) = (0.0f64, 0.0f64);
    // segment policies of the library (FloquetOptions), at rtol 1e-10
    let d = FloquetOptions::default();
    let policies = [
        ("default", d),
        ("resync 1", FloquetOptions { resync: 1, ..d }),
        ("resync 8", FloquetOptions { resync: 8, ..d }),
        (
            "growth 1e6, resync 1",
            FloquetOptions {
                resync: 1,
                max_segment_growth: 1e6,
                ..d
            },
        ),
        (
            "no symmetry",
            FloquetOptions {
                symmetry: false,
                ..d
            },
        ),
        ("single shot (full period, 1 segment)", d.single_shot()),
    ];
    let (names, policies): (Vec<&str>, Vec<FloquetOptions>) = policies.into_iter().unzip();
    let mut pol_ns: Vec<Vec<f64>> = vec![vec![]; policies.len()];
    let mut pol_evals: Vec<Vec<f64>> = vec![vec![]; policies.len()];
    let mut pol_diff = vec![0.0f64; policies.len()];
    let (mut ev_half, mut ev_full, mut ev_quarter, mut st_half) = (vec![], vec![], vec![], vec![]);
    let (mut d_full, mut d_half, mut d_quarter) = (0.0f64, 0.0f64, 0.0f64);
    let opts = FloquetOptions::with_rtol(rtol);
    for p in points {
        let orbit = PlanarOrbit::new(body, p.mode, p.r, 1.0).unwrap();
        let oop = OutOfPlane::new(body, orbit.axes);
        let sys = Sparse::new(body, &oop);
        let lib = time_ns(samples, || {
            black_box(evaluate(body, p.mode, black_box(p.r), 1.0, &opts).unwrap());
        });
        let one = |span: Span| {
            let (tr, st) = trace_by(&sys, &orbit, span, rtol);
            let t = time_ns(samples, || {
                black_box(trace_by(&sys, black_box(&orbit), span, rtol));
            });
            (tr, st, t)
        };
        let (tr_f, st_f, tf) = one(Span::Full);
        let (tr_h, st_h, th) = one(Span::Half);
        let (tr_q, st_q, tq) = one(Span::Quarter);
        let fx = Fixed::new(&sys).expect("common pattern");
        let (tr_hf, _) = trace_by(&fx, &orbit, Span::Half, rtol);
        let thf = time_ns(samples, || {
            black_box(trace_by(&fx, black_box(&orbit), Span::Half, rtol));
        });
        let tqf = time_ns(samples, || {
            black_box(trace_by(&fx, black_box(&orbit), Span::Quarter, rtol));
        });
        assert!(rel_diff(tr_hf, tr_h) < 1e-9 * tr_h.abs().max(1.0) + 1e-9 || tr_h.abs() > 1e5);
        let (tr_hs, st_hs) = trace_segmented(&sys, &orbit, false, rtol);
        let (tr_qs, st_qs) = trace_segmented(&sys, &orbit, true, rtol);
        let ths = time_ns(samples, || {
            black_box(trace_segmented(&sys, black_box(&orbit), false, rtol));
        });
        let tqs = time_ns(samples, || {
            black_box(trace_segmented(&sys, black_box(&orbit), true, rtol));
        });
        let tqsf = time_ns(samples, || {
            black_box(trace_segmented(&fx, black_box(&orbit), true, rtol));
        });
        let (dhs, dqs) = (rel_diff(tr_hs, p.trace_ref), rel_diff(tr_qs, p.trace_ref));
        d_half_seg = d_half_seg.max(dhs);
        d_quarter_seg = d_quarter_seg.max(dqs);
        t_half_seg.push(ths);
        t_quarter_seg.push(tqs);
        t_quarter_seg_fixed.push(tqsf);
        ev_half_seg.push(st_hs.rhs_evals as f64);
        ev_quarter_seg.push(st_qs.rhs_evals as f64);
        for (n, pol) in policies.iter().enumerate() {
            let o = FloquetOptions { rtol, ..*pol };
            let res = evaluate(body, p.mode, p.r, 1.0, &o).unwrap();
            pol_diff[n] = pol_diff[n].max(rel_diff(res.trace, p.trace_ref));
            pol_evals[n].push(res.stats.rhs_evals as f64);
            pol_ns[n].push(time_ns(samples, || {
                black_box(evaluate(body, p.mode, black_box(p.r), 1.0, &o).unwrap());
            }));
        }
        t_half_fixed.push(thf);
        t_quarter_fixed.push(tqf);
        let (df, dh, dq) = (
            rel_diff(tr_f, p.trace_ref),
            rel_diff(tr_h, p.trace_ref),
            rel_diff(tr_q, p.trace_ref),
        );
        d_full = d_full.max(df);
        d_half = d_half.max(dh);
        d_quarter = d_quarter.max(dq);
        t_lib.push(lib);
        t_full.push(tf);
        t_half.push(th);
        t_quarter.push(tq);
        ev_full.push(st_f.rhs_evals as f64);
        ev_half.push(st_h.rhs_evals as f64);
        ev_quarter.push(st_q.rhs_evals as f64);
        st_half.push((st_h.accepted + st_h.rejected) as f64);
        rows.push(json!({
            "mode": p.name, "r": p.r, "lib_ns": lib,
            "full_ns": tf, "half_ns": th, "quarter_ns": tq,
            "half_fixed_ns": thf, "quarter_fixed_ns": tqf,
            "full_evals": st_f.rhs_evals, "half_evals": st_h.rhs_evals,
            "quarter_evals": st_q.rhs_evals,
            "diff_full": df, "diff_half": dh, "diff_quarter": dq,
        }));
    }
    let evals_half = median(&ev_half);
    let steps_half = median(&st_half);
    let half_ns = median(&t_half);
    json!({
        "rtol": rtol,
        "rhs_ns_sparse": rhs_sparse,
        "rhs_ns_dense": rhs_dense,
        "rhs_ns_fixed": rhs_fixed,
        "nnz_a": sp.nnz,
        "orbit_new_ns": orbit_new,
        "orbit_in_plane_at_ns": orbit_at,
        "lib_ns_median": median(&t_lib),
        "full_ns_median": median(&t_full),
        "half_ns_median": half_ns,
        "quarter_ns_median": median(&t_quarter),
        "half_fixed_ns_median": median(&t_half_fixed),
        "quarter_fixed_ns_median": median(&t_quarter_fixed),
    "half_seg_ns_median": median(&t_half_seg),
        "quarter_seg_ns_median": median(&t_quarter_seg),
        "quarter_seg_fixed_ns_median": median(&t_quarter_seg_fixed),
        "half_seg_evals_median": median(&ev_half_seg),
        "quarter_seg_evals_median": median(&ev_quarter_seg),
        "max_rel_diff_half_seg": d_half_seg,
        "max_rel_diff_quarter_seg": d_quarter_seg,
        "batched_quarter": [
            batch_timing::<2, 24>(body, points, rtol, samples),
            batch_timing::<4, 48>(body, points, rtol, samples),
            batch_timing::<8, 96>(body, points, rtol, samples),
        ],
        "policies": names.iter().enumerate().map(|(n, name)| json!({
            "policy": name,
            "per_point_ns_median": median(&pol_ns[n]),
            "rhs_evals_median": median(&pol_evals[n]),
            "max_rel_diff": pol_diff[n],
        })).collect::<Vec<_>>(),
        "per_step_overhead_fixed_ns": (median(&t_half_fixed) - evals_half * rhs_fixed) / steps_half,
        "full_evals_median": median(&ev_full),
        "half_evals_median": evals_half,
        "half_steps_median": steps_half,
        "quarter_evals_median": median(&ev_quarter),
        "per_step_overhead_ns": (half_ns - evals_half * rhs_sparse) / steps_half,
        "max_rel_diff_full": d_full,
        "max_rel_diff_half": d_half,
        "max_rel_diff_quarter": d_quarter,
        "rows": rows,
    })
}

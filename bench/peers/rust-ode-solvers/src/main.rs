//! `ode_solvers` peer of `make compare`: Tr C of the planar modes on the shared point set
//! (bench/peers/points.json), written as an `ode_solvers` user would.
//!
//! The 12 equations (in-plane base orbit `(P_i, P_k, L_j)` and the 3×3 fundamental matrix,
//! stored column-major as nalgebra does) are a `System<f64, SVector<f64, 12>>`; the
//! out-of-plane block `A = P_i A_Pi + P_k A_Pk + L_j A_Lj` is built from the Kirchhoff
//! Jacobian (`kirchhoff_dynamics::Body::jacobian`, used for the body only) at unit in-plane
//! states. One `Dop853::new(system, 0, τ, τ, y0, rtol, atol)` per point with
//! `OutputType::Sparse` (only the final state is needed; the default `Dense` output spends
//! 3 extra RHS evaluations per step, also timed). The period from the closed form with
//! K(m) by the arithmetic-geometric mean. Its `c₁₂ = 0` node does not matter here: the
//! system is autonomous.
//!
//! Each point is first checked against the reference of points.json, then timed (median of
//! samples). Prints one JSON object.
//!
//! Usage: `peer-ode-solvers [--points FILE] [--rtol 1e-10,1e-12] [--samples 11]`

use kirchhoff_dynamics::Body;
use ode_solvers::dop853::Dop853;
use ode_solvers::{OutputType, SVector, System};
use serde_json::{Value, json};
use std::hint::black_box;
use std::time::Instant;

type State = SVector<f64, 12>;
type Mat3 = nalgebra::Matrix3<f64>;

/// The 12-dimensional system of one planar mode.
#[derive(Clone, Copy)]
struct Variational {
    a_pi: Mat3,
    a_pk: Mat3,
    a_lj: Mat3,
    /// `s/I_j` and `s(1/M_i − 1/M_k)`.
    c0: f64,
    c1: f64,
}

impl System<f64, State> for Variational {
    fn system(&self, _t: f64, y: &State, dy: &mut State) {
        let (pi, pk, lj) = (y[0], y[1], y[2]);
        dy[0] = -self.c0 * lj * pk;
        dy[1] = self.c0 * lj * pi;
        dy[2] = self.c1 * pi * pk;
        let a = self.a_pi * pi + self.a_pk * pk + self.a_lj * lj;
        let phi = Mat3::from_column_slice(&y.as_slice()[3..]);
        let dphi = a * phi;
        dy.as_mut_slice()[3..].copy_from_slice(dphi.as_slice());
    }
}

struct Point {
    period: f64,
    trace_ref: f64,
    sys: Variational,
    y0: State,
}

/// K(m), parameter m < 1, by the AGM.
fn ellipk(m: f64) -> f64 {
    let (mut a, mut b) = (1.0f64, (1.0 - m).sqrt());
    for _ in 0..40 {
        if a - b <= 4e-16 * a {
            break;
        }
        (a, b) = (0.5 * (a + b), (a * b).sqrt());
    }
    std::f64::consts::PI / (a + b)
}

fn setup(body: &Body, p: &Value) -> Point {
    let idx = |key: &str| p[key].as_u64().expect("axis index") as usize;
    let (j, i, k) = (idx("j"), idx("i"), idx("k"));
    let r = p["r"].as_f64().expect("r");
    let (m_, i_) = (body.m_diag(), body.i_diag());
    let rows = [j, 3 + i, 3 + k];
    let block = |b: usize| {
        let mut x = [0.0; 6];
        x[b] = 1.0;
        let jac = body.jacobian(&x);
        Mat3::from_fn(|row, col| jac[rows[row]][rows[col]])
    };
    // s = (e_j × e_k)·e_i: +1 iff k = j + 1 (mod 3)
    let s = if k == (j + 1) % 3 { 1.0 } else { -1.0 };
    let sys = Variational {
        a_pi: block(i),
        a_pk: block(k),
        a_lj: block(3 + j),
        c0: s / i_[j],
        c1: s * (1.0 / m_[i] - 1.0 / m_[k]),
    };
    let gamma = r / 2.0 / m_[k];
    let eta = (2.0 * (1.0 - gamma) / i_[j]).sqrt();
    let m = gamma / (1.0 - gamma) * (m_[k] - m_[i]) / m_[i];
    let period = if m < 1.0 {
        4.0 * ellipk(m) / eta
    } else {
        4.0 * ellipk(1.0 / m) / (m.sqrt() * eta)
    };
    let expect = p["period"].as_f64().expect("period");
    assert!(
        (period - expect).abs() <= 1e-12 * expect,
        "period {period} vs {expect}"
    );
    let mut y0 = State::zeros();
    y0[1] = r.sqrt();
    y0[2] = (i_[j] * (2.0 - r / m_[k])).sqrt();
    for n in 0..3 {
        y0[3 + 4 * n] = 1.0;
    }
    Point {
        period,
        trace_ref: p["trace_ref"].as_f64().expect("trace_ref"),
        sys,
        y0,
    }
}

/// Tr C and (RHS evaluations, accepted, rejected).
fn trace(p: &Point, rtol: f64, out: OutputType) -> (f64, [u32; 3]) {
    let mut solver = Dop853::new(p.sys, 0.0, p.period, p.period, p.y0, rtol, rtol);
    solver.set_output(out);
    let stats = solver.integrate().expect("integration");
    let y = solver.y_out().last().expect("final state");
    (
        y[3] + y[7] + y[11],
        [stats.num_eval, stats.accepted_steps, stats.rejected_steps],
    )
}

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn time_ns(samples: usize, mut f: impl FnMut()) -> f64 {
    f();
    let t0 = Instant::now();
    f();
    let one = t0.elapsed().as_secs_f64().max(1e-9);
    let inner = ((1e-3 / one).ceil() as usize).clamp(1, 1_000_000);
    let v: Vec<f64> = (0..samples)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..inner {
                f();
            }
            t.elapsed().as_secs_f64() * 1e9 / inner as f64
        })
        .collect();
    median(&v)
}

fn main() {
    let mut points_path = concat!(env!("CARGO_MANIFEST_DIR"), "/../points.json").to_string();
    let mut rtols = vec![1e-10, 1e-12];
    let mut samples = 11usize;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--points" => points_path = args.next().expect("FILE"),
            "--rtol" => {
                rtols = args
                    .next()
                    .expect("LIST")
                    .split(',')
                    .map(|s| s.parse().expect("number"))
                    .collect()
            }
            "--samples" => samples = args.next().expect("N").parse().expect("N"),
            other => panic!("unknown argument {other}"),
        }
    }
    let doc: Value =
        serde_json::from_str(&std::fs::read_to_string(&points_path).expect("points.json"))
            .expect("JSON");
    let body = Body::paper();
    let m = doc["M"].as_array().expect("M");
    for (n, v) in m.iter().enumerate() {
        assert!(
            (v.as_f64().unwrap() - body.m_diag()[n]).abs() < 1e-14,
            "body mismatch"
        );
    }
    let points: Vec<Point> = doc["points"]
        .as_array()
        .expect("points")
        .iter()
        .map(|p| setup(&body, p))
        .collect();
    let mut runs = Vec::new();
    for &rtol in &rtols {
        let (mut ns, mut ns_dense, mut traces, mut evals) = (vec![], vec![], vec![], vec![]);
        let (mut max_diff, mut n_agree) = (0.0f64, 0usize);
        let mut steps = vec![];
        for p in &points {
            let (tr, st) = trace(p, rtol, OutputType::Sparse);
            let d = (tr - p.trace_ref).abs() / p.trace_ref.abs().max(1.0);
            max_diff = max_diff.max(d);
            n_agree += usize::from(d <= 1e-8);
            traces.push(tr);
            evals.push(f64::from(st[0]));
            steps.push(f64::from(st[1] + st[2]));
            ns.push(time_ns(samples, || {
                black_box(trace(black_box(p), rtol, OutputType::Sparse));
            }));
            ns_dense.push(time_ns(samples.min(5), || {
                black_box(trace(black_box(p), rtol, OutputType::Dense));
            }));
        }
        eprintln!(
            "ode_solvers rtol {rtol:e}: median {:.0} ns/point (Dense output {:.0}), max diff {max_diff:.1e}",
            median(&ns),
            median(&ns_dense)
        );
        runs.push(json!({
            "rtol": rtol,
            "n_points": points.len(),
            "per_point_ns_median": median(&ns),
            "per_point_ns_mean": ns.iter().sum::<f64>() / ns.len() as f64,
            "per_point_ns_median_dense_output": median(&ns_dense),
            "rhs_evals_median": median(&evals),
            "steps_median": median(&steps),
            "max_rel_diff": max_diff,
            "n_agree_1e-8": n_agree,
            "per_point_ns": ns,
            "traces": traces,
        }));
    }
    println!(
        "{}",
        json!({
            "tool": "ode_solvers Dop853 (Rust)",
            "version": "ode_solvers 0.6.2, nalgebra 0.34",
            "runs": runs,
        })
    );
}

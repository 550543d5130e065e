//! The Butcher tableau of DOP853: nodes, weights, the embedded order-5 and order-3
//! weights, the Runge–Kutta matrix of all 16 stages and the dense-output coefficients,
//! transcribed from Hairer's `dop853.f` (stage numbers are 1-based as in the Fortran
//! code), tested against the order conditions over every rooted tree up to order 8.

/// Builds a dense row of length `M` from `(1-based index, value)` pairs.
const fn sparse<const M: usize>(entries: &[(usize, f64)]) -> [f64; M] {
    let mut row = [0.0; M];
    let mut n = 0;
    while n < entries.len() {
        row[entries[n].0 - 1] = entries[n].1;
        n += 1;
    }
    row
}

/// Pads the weights `b` (12 stages) to a row of the 16-stage matrix.
const fn pad16(b: [f64; 12]) -> [f64; 16] {
    let mut row = [0.0; 16];
    let mut n = 0;
    while n < 12 {
        row[n] = b[n];
        n += 1;
    }
    row
}

/// Nodes `c₁ … c₁₆`. Stages 1–12 form the step; stage 13 is the FSAL evaluation
/// `f(t+h, y₁)` (its row of `A` is `b`); stages 14–16 are the dense-output stages.
pub(super) const C: [f64; 16] = [
    0.0,
    0.526001519587677318785587544488e-01,
    0.789002279381515978178381316732e-01,
    0.118350341907227396726757197510e+00,
    0.281649658092772603273242802490e+00,
    0.333333333333333333333333333333e+00,
    0.25e+00,
    0.307692307692307692307692307692e+00,
    0.651282051282051282051282051282e+00,
    0.6e+00,
    0.857142857142857142857142857142e+00,
    1.0, // c12 = 1 (ode_solvers 0.6.2 has 0 here)
    1.0, // c13: the FSAL stage at t + h
    0.1e+00,
    0.2e+00,
    0.777777777777777777777777777778e+00,
];

/// Weights `b` of the order-8 solution (`b₂ = … = b₅ = 0`).
pub(super) const B: [f64; 12] = sparse(&[
    (1, 5.42937341165687622380535766363e-2),
    (6, 4.45031289275240888144113950566e0),
    (7, 1.89151789931450038304281599044e0),
    (8, -5.8012039600105847814672114227e0),
    (9, 3.1116436695781989440891606237e-1),
    (10, -1.52160949662516078556178806805e-1),
    (11, 2.01365400804030348374776537501e-1),
    (12, 4.47106157277725905176885569043e-2),
]);

/// `er = b − b̂₅`: the 5th-order error weights (`b̂₅` the embedded order-5 weights).
pub(super) const ER: [f64; 12] = sparse(&[
    (1, 0.1312004499419488073250102996e-01),
    (6, -0.1225156446376204440720569753e+01),
    (7, -0.4957589496572501915214079952e+00),
    (8, 0.1664377182454986536961530415e+01),
    (9, -0.3503288487499736816886487290e+00),
    (10, 0.3341791187130174790297318841e+00),
    (11, 0.8192320648511571246570742613e-01),
    (12, -0.2235530786388629525884427845e-01),
]);

/// `b̂₃` ("bhh"): weights of the embedded order-3 solution, on stages 1, 9 and 12.
pub(super) const BHH: [f64; 12] = sparse(&[
    (1, 0.244094488188976377952755905512e+00),
    (9, 0.733846688281611857341361741547e+00),
    (12, 0.220588235294117647058823529412e-01),
]);

/// The Runge–Kutta matrix `a_ij` of all 16 stages (row `i−1` is stage `i`; row 13 is `b`).
pub(super) const A: [[f64; 16]; 16] = [
    [0.0; 16],
    sparse(&[(1, 5.26001519587677318785587544488e-2)]),
    sparse(&[
        (1, 1.97250569845378994544595329183e-2),
        (2, 5.91751709536136983633785987549e-2),
    ]),
    sparse(&[
        (1, 2.95875854768068491816892993775e-2),
        (3, 8.87627564304205475450678981324e-2),
    ]),
    sparse(&[
        (1, 2.41365134159266685502369798665e-1),
        (3, -8.84549479328286085344864962717e-1),
        (4, 9.24834003261792003115737966543e-1),
    ]),
    sparse(&[
        (1, 3.7037037037037037037037037037e-2),
        (4, 1.70828608729473871279604482173e-1),
        (5, 1.25467687566822425016691814123e-1),
    ]),
    sparse(&[
        (1, 3.7109375e-2),
        (4, 1.70252211019544039314978060272e-1),
        (5, 6.02165389804559606850219397283e-2),
        (6, -1.7578125e-2),
    ]),
    sparse(&[
        (1, 3.70920001185047927108779319836e-2),
        (4, 1.70383925712239993810214054705e-1),
        (5, 1.07262030446373284651809199168e-1),
        (6, -1.53194377486244017527936158236e-2),
        (7, 8.27378916381402288758473766002e-3),
    ]),
    sparse(&[
        (1, 6.24110958716075717114429577812e-1),
        (4, -3.36089262944694129406857109825e0),
        (5, -8.68219346841726006818189891453e-1),
        (6, 2.75920996994467083049415600797e1),
        (7, 2.01540675504778934086186788979e1),
        (8, -4.34898841810699588477366255144e1),
    ]),
    sparse(&[
        (1, 4.77662536438264365890433908527e-1),
        (4, -2.48811461997166764192642586468e0),
        (5, -5.90290826836842996371446475743e-1),
        (6, 2.12300514481811942347288949897e1),
        (7, 1.52792336328824235832596922938e1),
        (8, -3.32882109689848629194453265587e1),
        (9, -2.03312017085086261358222928593e-2),
    ]),
    sparse(&[
        (1, -9.3714243008598732571704021658e-1),
        (4, 5.18637242884406370830023853209e0),
        (5, 1.09143734899672957818500254654e0),
        (6, -8.14978701074692612513997267357e0),
        (7, -1.85200656599969598641566180701e1),
        (8, 2.27394870993505042818970056734e1),
        (9, 2.49360555267965238987089396762e0),
        (10, -3.0467644718982195003823669022e0),
    ]),
    sparse(&[
        (1, 2.27331014751653820792359768449e0),
        (4, -1.05344954667372501984066689879e1),
        (5, -2.00087205822486249909675718444e0),
        (6, -1.79589318631187989172765950534e1),
        (7, 2.79488845294199600508499808837e1),
        (8, -2.85899827713502369474065508674e0),
        (9, -8.87285693353062954433549289258e0),
        (10, 1.23605671757943030647266201528e1),
        (11, 6.43392746015763530355970484046e-1),
    ]),
    pad16(B),
    sparse(&[
        (1, 5.61675022830479523392909219681e-2),
        (7, 2.53500210216624811088794765333e-1),
        (8, -2.46239037470802489917441475441e-1),
        (9, -1.24191423263816360469010140626e-1),
        (10, 1.5329179827876569731206322685e-1),
        (11, 8.20105229563468988491666602057e-3),
        (12, 7.56789766054569976138603589584e-3),
        (13, -8.298e-3),
    ]),
    sparse(&[
        (1, 3.18346481635021405060768473261e-2),
        (6, 2.83009096723667755288322961402e-2),
        (7, 5.35419883074385676223797384372e-2),
        (8, -5.49237485713909884646569340306e-2),
        (11, -1.08347328697249322858509316994e-4),
        (12, 3.82571090835658412954920192323e-4),
        (13, -3.40465008687404560802977114492e-4),
        (14, 1.41312443674632500278074618366e-1),
    ]),
    sparse(&[
        (1, -4.28896301583791923408573538692e-1),
        (6, -4.69762141536116384314449447206e0),
        (7, 7.68342119606259904184240953878e0),
        (8, 4.06898981839711007970213554331e0),
        (9, 3.56727187455281109270669543021e-1),
        (13, -1.39902416515901462129418009734e-3),
        (14, 2.9475147891527723389556272149e0),
        (15, -9.15095847217987001081870187138e0),
    ]),
];

/// Dense-output coefficients `d_ij`, `i = 4 … 7` (rows 0 … 3) over the 16 stages:
/// `cont_i = h Σ_j d_ij k_j`.
pub(super) const D: [[f64; 16]; 4] = [
    sparse(&[
        (1, -0.84289382761090128651353491142e+01),
        (6, 0.56671495351937776962531783590e+00),
        (7, -0.30689499459498916912797304727e+01),
        (8, 0.23846676565120698287728149680e+01),
        (9, 0.21170345824450282767155149946e+01),
        (10, -0.87139158377797299206789907490e+00),
        (11, 0.22404374302607882758541771650e+01),
        (12, 0.63157877876946881815570249290e+00),
        (13, -0.88990336451333310820698117400e-01),
        (14, 0.18148505520854727256656404962e+02),
        (15, -0.91946323924783554000451984436e+01),
        (16, -0.44360363875948939664310572000e+01),
    ]),
    sparse(&[
        (1, 0.10427508642579134603413151009e+02),
        (6, 0.24228349177525818288430175319e+03),
        (7, 0.16520045171727028198505394887e+03),
        (8, -0.37454675472269020279518312152e+03),
        (9, -0.22113666853125306036270938578e+02),
        (10, 0.77334326684722638389603898808e+01),
        (11, -0.30674084731089398182061213626e+02),
        (12, -0.93321305264302278729567221706e+01),
        (13, 0.15697238121770843886131091075e+02),
        (14, -0.31139403219565177677282850411e+02),
        (15, -0.93529243588444783865713862664e+01),
        (16, 0.35816841486394083752465898540e+02),
    ]),
    sparse(&[
        (1, 0.19985053242002433820987653617e+02),
        (6, -0.38703730874935176555105901742e+03),
        (7, -0.18917813819516756882830838328e+03),
        (8, 0.52780815920542364900561016686e+03),
        (9, -0.11573902539959630126141871134e+02),
        (10, 0.68812326946963000169666922661e+01),
        (11, -0.10006050966910838403183860980e+01),
        (12, 0.77771377980534432092869265740e+00),
        (13, -0.27782057523535084065932004339e+01),
        (14, -0.60196695231264120758267380846e+02),
        (15, 0.84320405506677161018159903784e+02),
        (16, 0.11992291136182789328035130030e+02),
    ]),
    sparse(&[
        (1, -0.25693933462703749003312586129e+02),
        (6, -0.15418974869023643374053993627e+03),
        (7, -0.23152937917604549567536039109e+03),
        (8, 0.35763911791061412378285349910e+03),
        (9, 0.93405324183624310003907691704e+02),
        (10, -0.37458323136451633156875139351e+02),
        (11, 0.10409964950896230045147246184e+03),
        (12, 0.29840293426660503123344363579e+02),
        (13, -0.43533456590011143754432175058e+02),
        (14, 0.96324553959188282948394950600e+02),
        (15, -0.39177261675615439165231486172e+02),
        (16, -0.14972683625798562581422125276e+03),
    ]),
];

#[cfg(test)]
mod tests {
    use super::*;

    // ---- order conditions -------------------------------------------------------

    /// Rooted trees up to order `max` (Butcher), as lists of children indices into
    /// the returned vector (sorted by order), with their order and density γ.
    struct Tree {
        order: usize,
        gamma: f64,
        children: Vec<usize>,
    }

    fn trees(max: usize) -> Vec<Tree> {
        let mut all = vec![Tree {
            order: 1,
            gamma: 1.0,
            children: vec![],
        }];
        for n in 2..=max {
            let existing = all.len();
            let mut found = Vec::new();
            // Multisets of subtrees with total order n − 1, children indices
            // non-increasing so that each tree appears once.
            fn gen_multisets(
                all: &[Tree],
                remaining: usize,
                max_idx: usize,
                cur: &mut Vec<usize>,
                out: &mut Vec<Vec<usize>>,
            ) {
                if remaining == 0 {
                    out.push(cur.clone());
                    return;
                }
                for idx in (0..=max_idx).rev() {
                    if all[idx].order <= remaining {
                        cur.push(idx);
                        gen_multisets(all, remaining - all[idx].order, idx, cur, out);
                        cur.pop();
                    }
                }
            }
            gen_multisets(&all, n - 1, existing - 1, &mut Vec::new(), &mut found);
            for children in found {
                let gamma = n as f64 * children.iter().map(|&c| all[c].gamma).product::<f64>();
                all.push(Tree {
                    order: n,
                    gamma,
                    children,
                });
            }
        }
        all
    }

    /// Accurate dot product (Neumaier summation) so that the residuals measure the
    /// coefficients, not the test's own rounding.
    fn dot(a: &[f64], b: &[f64]) -> f64 {
        let (mut s, mut comp) = (0.0_f64, 0.0_f64);
        for (x, y) in a.iter().zip(b) {
            let v = x * y;
            let err = x.mul_add(*y, -v);
            let t = s + v;
            comp += if s.abs() >= v.abs() {
                (s - t) + v
            } else {
                (v - t) + s
            } + err;
            s = t;
        }
        s + comp
    }

    /// Elementary weights Φ_i(t) of all trees for the first `s` stages (Hairer I,
    /// §II.2, Def. 2.9): Φ(leaf) = 1, Φ_i([t₁…t_m]) = Π_k Σ_j a_ij Φ_j(t_k).
    fn elementary_weights(all: &[Tree], s: usize) -> Vec<Vec<f64>> {
        let mut phi: Vec<Vec<f64>> = Vec::with_capacity(all.len());
        for tree in all {
            let mut v = vec![1.0; s];
            for &c in &tree.children {
                for i in 0..s {
                    v[i] *= dot(&A[i][..s], &phi[c]);
                }
            }
            phi.push(v);
        }
        phi
    }

    /// Largest residual `|Σ b_i Φ_i(t) − 1/γ(t)|` over the trees up to `order`
    /// (order conditions, Hairer I, Theorem II.2.13; Table II.2.2 lists the trees).
    fn max_order_residual(b: &[f64], order: usize) -> f64 {
        let all = trees(order);
        let phi = elementary_weights(&all, b.len());
        all.iter()
            .zip(&phi)
            .map(|(t, p)| (dot(b, p) - 1.0 / t.gamma).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn order_conditions_tree_count() {
        // Number of rooted trees of orders 1..8: 1, 1, 2, 4, 9, 20, 48, 115 (A000081).
        let all = trees(8);
        let counts: Vec<usize> = (1..=8)
            .map(|n| all.iter().filter(|t| t.order == n).count())
            .collect();
        assert_eq!(counts, [1, 1, 2, 4, 9, 20, 48, 115]);
    }

    #[test]
    fn order_conditions_row_sums() {
        // c_i = Σ_j a_ij (Hairer I, Eq. (II.1.9)) for all 16 stages, including the
        // FSAL stage (row b, c = 1) and the three dense-output stages.
        for i in 0..16 {
            let sum = dot(&A[i], &[1.0; 16]);
            let scale: f64 = A[i].iter().map(|a| a.abs()).sum();
            let res = (sum - C[i]).abs();
            assert!(
                res <= 1e-15_f64.max(2.0 * f64::EPSILON * scale),
                "row {}: Σa = {sum:e}, c = {:e}, residual {res:e}",
                i + 1,
                C[i]
            );
        }
    }

    #[test]
    fn order_conditions_quadrature_order8() {
        // Σ b_i c_i^(q−1) = 1/q, q = 1..8 (bushy trees; Hairer I, Eq. (II.2.21)).
        for q in 1..=8_i32 {
            let cq: Vec<f64> = C[..12].iter().map(|c| c.powi(q - 1)).collect();
            let res = (dot(&B, &cq) - 1.0 / f64::from(q)).abs();
            assert!(res <= 1e-15, "q = {q}: residual {res:e}");
        }
    }

    #[test]
    fn order_conditions_all_trees_order8() {
        // All 200 order conditions Σ b_i Φ_i(t) = 1/γ(t), |t| ≤ 8, including
        // Σ b_i a_ij c_j = 1/6, Σ b_i c_i a_ij c_j = 1/8, Σ b_i a_ij a_jk c_k = 1/24.
        let res = max_order_residual(&B, 8);
        assert!(res <= 1e-14, "max residual {res:e}");
        // And the method is not of order 9 (some order-9 condition fails clearly).
        assert!(max_order_residual(&B, 9) > 1e-6);
    }

    #[test]
    fn order_conditions_embedded_order5_and_order3() {
        // b̂₅ = b − er satisfies all 17 conditions of order ≤ 5 ...
        let b5: Vec<f64> = B.iter().zip(&ER).map(|(b, e)| b - e).collect();
        let res5 = max_order_residual(&b5, 5);
        assert!(res5 <= 1e-14, "order-5 residual {res5:e}");
        assert!(max_order_residual(&b5, 6) > 1e-6);
        // ... and b̂₃ ("bhh") the 4 conditions of order ≤ 3.
        let res3 = max_order_residual(&BHH, 3);
        assert!(res3 <= 1e-14, "order-3 residual {res3:e}");
        assert!(max_order_residual(&BHH, 4) > 1e-6);
    }
}

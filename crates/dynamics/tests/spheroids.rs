//! `Body::ellipsoid` against independent sources for bodies of revolution: the closed-form
//! added-mass coefficients of prolate and oblate spheroids (elementary functions of the
//! eccentricity `e`), Lamb's printed table for prolate spheroids, the circular disk and
//! the sphere.
//!
//! **How the crate's tensors relate to the coefficients.** With `V = 4π/3·abc` the volume,
//! `ρ_s V` the body's mass and `ρ_f V` the displaced fluid's mass, [`Body::ellipsoid`]
//! builds (Lamb, *Hydrodynamics*, 6th ed., Arts. 114, 115, 373)
//!
//! - `M_n = ρ_s V + k_n · ρ_f V` with `k_n = α_n / (2 − α_n)` (the added-mass
//!   coefficient: the added mass over the displaced fluid's mass);
//! - `I_n = ρ_s V (y² + z²)/5 + k'_n · ρ_f V (y² + z²)/5`, where `y, z` are the other two
//!   semiaxes: the solid's moment of inertia plus `k'_n` times the moment of inertia of
//!   the displaced fluid (as if it were rigid) about the same axis.
//!
//! So `k_n = (M_n − ρ_s V)/(ρ_f V)` and `k'_n = (I_n − ρ_s V(y²+z²)/5) / (ρ_f V(y²+z²)/5)`
//! are read off the tensors below and compared with the sources.
//!
//! **Prolate spheroid** (symmetry semiaxis `a` the longest, `b = c = a√(1−e²)`; Lamb
//! Art. 373; Newman, *Marine Hydrodynamics*, 1977, §4.13; Korotkin, *Added Masses of Ship
//! Structures*, 2009, §2.3):
//! `α₀ = 2(1−e²)/e³ · (½ ln((1+e)/(1−e)) − e)`,
//! `β₀ = γ₀ = 1/e² − (1−e²)/(2e³) · ln((1+e)/(1−e))`;
//! axial `k₁ = α₀/(2−α₀)`, transverse `k₂ = β₀/(2−β₀)`, rotation about a transverse axis
//! `k' = e⁴(β₀−α₀) / ((2−e²)(2e² − (2−e²)(β₀−α₀)))` (Lamb Art. 373).
//!
//! **Oblate spheroid** (symmetry semiaxis `c` the shortest, `a = b`, `c = a√(1−e²)`),
//! derived here from Lamb's integrals `α₀ = abc ∫₀^∞ dλ/((a²+λ)Δ)` (Art. 114) in closed
//! form (substituting `u² = (c²+λ)/(a²+λ)`): equatorial
//! `α₀ = β₀ = √(1−e²)·arcsin(e)/e³ − (1−e²)/e²`, axial
//! `γ₀ = 2/e² · (1 − √(1−e²)·arcsin(e)/e)` (these sum to 2, a check of the derivation);
//! rotation about an equatorial axis, from Lamb's general fluid inertia
//! `(b²−c²)²(γ₀−β₀) / (2(b²−c²) + (b²+c²)(β₀−γ₀))` (Art. 115) with `b² − c² = a²e²`,
//! `b² + c² = a²(2−e²)`: `k' = e⁴(γ₀−α₀) / ((2−e²)(2e² − (2−e²)(γ₀−α₀)))`, the prolate
//! formula with the roles of the symmetry axis and the equator exchanged. Its limit
//! `e → 1` is the circular disk of radius `a`, whose added mass broadside is `8/3 ρ_f a³`
//! and whose added moment of inertia about a diameter is `16/45 ρ_f a⁵` (Lamb Art. 108;
//! Newman §4.13 table), a check independent of the spheroid formulas.
//!
//! Tolerances. The closed forms and the crate's Carlson `R_D` (the `ellip` crate) are
//! both accurate to a few ulps; the crate's rotational coefficient goes through a
//! Carlson duplication for `J_yz` (`cross_carlson`), accurate to rounding error. The closed forms
//! lose `~ε/e²` to cancellation for small `e`, so the comparisons use `e ≥ 0.3` at a
//! relative `1e-12`, and the sphere limit is checked separately.

use kirchhoff_dynamics::testutil::assert_close;
use kirchhoff_dynamics::{Body, Ellipsoid};
use std::f64::consts::PI;

/// The added-mass coefficients `k = (M − ρ_s V)/(ρ_f V)` and rotational coefficients
/// `k' = (I − I_solid)/(I of the displaced fluid)` of an ellipsoid, read off the crate's
/// tensors.
fn coefficients(e: Ellipsoid) -> ([f64; 3], [f64; 3]) {
    let body = Body::ellipsoid(e).unwrap();
    let v = 4.0 * PI / 3.0 * e.a * e.b * e.c;
    let sq = [e.a * e.a, e.b * e.b, e.c * e.c];
    let (m, i) = (body.m_diag(), body.i_diag());
    let mut k = [0.0; 3];
    let mut kr = [0.0; 3];
    for n in 0..3 {
        let yz = sq[(n + 1) % 3] + sq[(n + 2) % 3];
        k[n] = (m[n] - e.rho_s * v) / (e.rho_f * v);
        kr[n] = (i[n] - e.rho_s * v * yz / 5.0) / (e.rho_f * v * yz / 5.0);
    }
    (k, kr)
}

/// Prolate spheroid of eccentricity `e` (Lamb Art. 373): `(α₀, β₀, k₁, k₂, k')`.
fn prolate_closed_form(e: f64) -> (f64, f64, f64, f64, f64) {
    let e2 = e * e;
    let l = ((1.0 + e) / (1.0 - e)).ln();
    let alpha0 = 2.0 * (1.0 - e2) / (e2 * e) * (0.5 * l - e);
    let beta0 = 1.0 / e2 - (1.0 - e2) / (2.0 * e2 * e) * l;
    let d = beta0 - alpha0;
    let kr = e2 * e2 * d / ((2.0 - e2) * (2.0 * e2 - (2.0 - e2) * d));
    (
        alpha0,
        beta0,
        alpha0 / (2.0 - alpha0),
        beta0 / (2.0 - beta0),
        kr,
    )
}

/// Oblate spheroid of eccentricity `e` (derived in the module docs): `(α₀ = β₀, γ₀,
/// k_equatorial, k_axial, k'_equatorial)`.
fn oblate_closed_form(e: f64) -> (f64, f64, f64, f64, f64) {
    let e2 = e * e;
    let s = (1.0 - e2).sqrt();
    let alpha0 = s * e.asin() / (e2 * e) - (1.0 - e2) / e2;
    let gamma0 = 2.0 / e2 * (1.0 - s * e.asin() / e);
    let d = gamma0 - alpha0;
    let kr = e2 * e2 * d / ((2.0 - e2) * (2.0 * e2 - (2.0 - e2) * d));
    (
        alpha0,
        gamma0,
        alpha0 / (2.0 - alpha0),
        gamma0 / (2.0 - gamma0),
        kr,
    )
}

fn ellipsoid(a: f64, b: f64, c: f64) -> Ellipsoid {
    Ellipsoid {
        a,
        b,
        c,
        rho_s: 1.3,
        rho_f: 0.7,
    }
}

const ECCENTRICITIES: [f64; 7] = [0.3, 0.5, 0.7, 0.866, 0.95, 0.99, 0.9999];

#[test]
fn analytic_prolate_spheroid_closed_form() {
    for e in ECCENTRICITIES {
        let (alpha0, beta0, k1, k2, kr) = prolate_closed_form(e);
        assert_close(alpha0 + 2.0 * beta0, 2.0, 1e-14, 0.0);
        let b = 0.8 * (1.0 - e * e).sqrt();
        // symmetry axis along a, then along c (the crate's formulas are cyclic)
        let (k, r) = coefficients(ellipsoid(0.8, b, b));
        let abg = Body::ellipsoid(ellipsoid(0.8, b, b))
            .unwrap()
            .lamb_abg()
            .unwrap();
        assert_close(abg[0], alpha0, 1e-12, 0.0);
        assert_close(abg[1], beta0, 1e-12, 0.0);
        assert_close(abg[2], beta0, 1e-12, 0.0);
        assert_close(k[0], k1, 1e-12, 0.0);
        assert_close(k[1], k2, 1e-12, 0.0);
        assert_close(k[2], k2, 1e-12, 0.0);
        assert_close(r[0], 0.0, 0.0, 1e-14); // rotation about the symmetry axis
        assert_close(r[1], kr, 1e-12, 0.0);
        assert_close(r[2], kr, 1e-12, 0.0);
        let (k, r) = coefficients(ellipsoid(b, b, 0.8));
        assert_close(k[2], k1, 1e-12, 0.0);
        assert_close(k[0], k2, 1e-12, 0.0);
        assert_close(r[0], kr, 1e-12, 0.0);
        assert_close(r[2], 0.0, 0.0, 1e-14);
    }
}

#[test]
fn analytic_oblate_spheroid_closed_form() {
    for e in ECCENTRICITIES {
        let (alpha0, gamma0, keq, kax, kr) = oblate_closed_form(e);
        assert_close(2.0 * alpha0 + gamma0, 2.0, 1e-14, 0.0);
        let c = 1.7 * (1.0 - e * e).sqrt();
        let (k, r) = coefficients(ellipsoid(1.7, 1.7, c));
        let abg = Body::ellipsoid(ellipsoid(1.7, 1.7, c))
            .unwrap()
            .lamb_abg()
            .unwrap();
        assert_close(abg[0], alpha0, 1e-12, 0.0);
        assert_close(abg[1], alpha0, 1e-12, 0.0);
        assert_close(abg[2], gamma0, 1e-12, 0.0);
        assert_close(k[0], keq, 1e-12, 0.0);
        assert_close(k[1], keq, 1e-12, 0.0);
        assert_close(k[2], kax, 1e-12, 0.0);
        assert_close(r[0], kr, 1e-12, 0.0);
        assert_close(r[1], kr, 1e-12, 0.0);
        assert_close(r[2], 0.0, 0.0, 1e-14);
        // symmetry axis along a
        let (k, r) = coefficients(ellipsoid(c, 1.7, 1.7));
        assert_close(k[0], kax, 1e-12, 0.0);
        assert_close(k[2], keq, 1e-12, 0.0);
        assert_close(r[1], kr, 1e-12, 0.0);
        assert_close(r[0], 0.0, 0.0, 1e-14);
    }
}

/// Lamb, *Hydrodynamics* (6th ed., 1932), Art. 373, the table for prolate spheroids:
/// length ratio `a/b`, then `k₁` (axial), `k₂` (transverse), `k'` (rotation about a
/// transverse axis), printed to three decimals. The table was computed by hand: its
/// entries differ from the closed form above by up to 0.0022 (`k₂` at `a/b = 2.00`: 0.702
/// against 0.70420; the others within 0.0012), more than the printed rounding of 0.0005,
/// so the tolerance is 0.0025 (the closed form itself is checked to 1e-12 above).
#[test]
fn paper_lamb_table_prolate_spheroids() {
    let table = [
        (2.0, 0.209, 0.702, 0.240),
        (3.99, 0.082, 0.860, 0.608),
        (9.97, 0.021, 0.960, 0.883),
    ];
    for (ratio, k1, k2, kr) in table {
        let (k, r) = coefficients(ellipsoid(ratio, 1.0, 1.0));
        assert_close(k[0], k1, 0.0, 0.0025);
        assert_close(k[1], k2, 0.0, 0.0025);
        assert_close(k[2], k2, 0.0, 0.0025);
        assert_close(r[1], kr, 0.0, 0.0025);
        assert_close(r[2], kr, 0.0, 0.0025);
    }
}

/// The circular disk of radius `a` (the oblate spheroid as `c → 0`): added mass broadside
/// `8/3 ρ_f a³`, added moment of inertia about a diameter `16/45 ρ_f a⁵` (Lamb Art. 108;
/// Newman, *Marine Hydrodynamics*, §4.13); edgewise no added mass. The spheroid's
/// values approach these with a relative error `O(c/a)`.
#[test]
fn analytic_disk_limit() {
    let (a, rho_f) = (1.3, 0.9);
    for c in [1e-4, 1e-6] {
        let e = Ellipsoid {
            a,
            b: a,
            c,
            rho_s: 1.0,
            rho_f,
        };
        let body = Body::ellipsoid(e).unwrap();
        let v = 4.0 * PI / 3.0 * a * a * c;
        let added_mass = body.m_diag()[2] - v;
        let added_inertia = body.i_diag()[0] - v * (a * a + c * c) / 5.0;
        let rel = 4.0 * c / a;
        assert_close(added_mass, 8.0 / 3.0 * rho_f * a.powi(3), rel, 0.0);
        assert_close(added_inertia, 16.0 / 45.0 * rho_f * a.powi(5), rel, 0.0);
        assert_close(body.i_diag()[1], body.i_diag()[0], 1e-12, 0.0);
        assert_close(body.m_diag()[0] - v, 0.0, 0.0, rel * rho_f * a.powi(3));
    }
}

/// The sphere: `α = β = γ = 2/3`, added mass half the displaced mass, no added moment
/// of inertia (Lamb Art. 92).
#[test]
fn analytic_sphere_limit() {
    let (k, r) = coefficients(ellipsoid(0.6, 0.6, 0.6));
    let abg = Body::ellipsoid(ellipsoid(0.6, 0.6, 0.6))
        .unwrap()
        .lamb_abg()
        .unwrap();
    for n in 0..3 {
        assert_close(abg[n], 2.0 / 3.0, 1e-14, 0.0);
        assert_close(k[n], 0.5, 1e-14, 0.0);
        assert_close(r[n], 0.0, 0.0, 1e-14);
    }
    // and the spheroids' closed forms approach it
    let (_, _, k1, k2, kr) = prolate_closed_form(1e-3);
    assert_close(k1, 0.5, 1e-5, 0.0);
    assert_close(k2, 0.5, 1e-5, 0.0);
    assert_close(kr, 0.0, 0.0, 1e-5);
}

/// Near-spheroids and near-spheres: `b = c·(1 + δ)` agrees with the exact spheroid to
/// `O(δ)`, with no 0/0 on either side.
#[test]
fn invariant_near_spheroid_is_continuous() {
    for (a, c) in [(2.0, 1.0), (0.5, 1.0), (1.0, 1.0)] {
        let exact = Body::ellipsoid(ellipsoid(a, c, c)).unwrap();
        for delta in [1e-6, 1e-9, 1e-12] {
            let near = Body::ellipsoid(ellipsoid(a, c * (1.0 + delta), c)).unwrap();
            let near_sphere = Body::ellipsoid(ellipsoid(a * (1.0 + delta), c, c)).unwrap();
            for n in 0..3 {
                for (x, y) in [
                    (near.m_diag()[n], exact.m_diag()[n]),
                    (near.i_diag()[n], exact.i_diag()[n]),
                ] {
                    assert!(x.is_finite() && y.is_finite());
                    assert_close(x, y, 10.0 * delta + 1e-14, 0.0);
                }
                if a == c {
                    assert_close(
                        near_sphere.i_diag()[n],
                        exact.i_diag()[n],
                        10.0 * delta,
                        0.0,
                    );
                    assert_close(
                        near_sphere.m_diag()[n],
                        exact.m_diag()[n],
                        10.0 * delta,
                        0.0,
                    );
                }
            }
        }
    }
}

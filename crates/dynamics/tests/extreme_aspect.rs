//! `Body::ellipsoid` at extreme aspect ratios (issue 27, item 5): thin disks, needles and
//! flat or ribbon-like triaxial bodies down to aspect ratios 1e-30 (and 1e-60 at the ends
//! of the accepted range `[1e-30, 1e30]`), against an mpmath reference and against the
//! closed-form limits of the disk, the needle and the sphere.
//!
//! The reference `tests/data/body_extreme.json` is written by
//! `tests/data/gen_body_extreme.py` (mpmath at 160 digits, Lamb's formulas as printed;
//! its provenance block records the versions and its own checks): Lamb's `α, β, γ`, and
//! the diagonals of `M` and `I`, for three density pairs per shape.

use kirchhoff_dynamics::testutil::assert_close;
use kirchhoff_dynamics::{Body, Ellipsoid};
use std::f64::consts::PI;

const REFERENCE: &str = include_str!("data/body_extreme.json");

/// A number written as a string (its shortest round-trip form): `str::parse` rounds
/// correctly, serde_json's default number parser does not (1e-30 became
/// 9.999999999999999e-31, outside the accepted range).
fn num(v: &serde_json::Value) -> f64 {
    v.as_str()
        .expect("a number as a string")
        .parse()
        .expect("a number")
}

fn vec3(v: &serde_json::Value) -> [f64; 3] {
    let a = v.as_array().expect("an array of three numbers");
    [0, 1, 2].map(|k| num(&a[k]))
}

fn body(a: f64, b: f64, c: f64, rho_s: f64, rho_f: f64) -> Body {
    Body::ellipsoid(Ellipsoid {
        a,
        b,
        c,
        rho_s,
        rho_f,
    })
    .unwrap()
}

#[test]
fn paper_extreme_aspect_tensors_match_mpmath() {
    // Every entry to 1e-12 relative: the Carlson integrals and the cancellation-free forms
    // are good to a few ulps (the worst is printed; measured ≈ 1e-15); the old
    // `2 − α` kept no digit of the thin disk's broadside mass at b = 1e-16.
    let doc: serde_json::Value = serde_json::from_str(REFERENCE).unwrap();
    let bodies = doc["bodies"].as_array().unwrap();
    assert!(bodies.len() > 300, "{} bodies", bodies.len());
    let mut worst = (0.0f64, String::new());
    let mut failures = Vec::new();
    for row in bodies {
        let [a, b, c] = vec3(&row["abc"]);
        let (rho_s, rho_f) = (num(&row["rho_s"]), num(&row["rho_f"]));
        let label = row["label"].as_str().unwrap();
        let bd = body(a, b, c, rho_s, rho_f);
        let got = [bd.lamb_abg().unwrap(), bd.m_diag(), bd.i_diag()];
        for (what, g) in ["abg", "M", "I"].iter().zip(got) {
            let want = vec3(&row[*what]);
            for n in 0..3 {
                let rel = (g[n] - want[n]).abs() / want[n].abs();
                let id = format!("{label} ({a:e}, {b:e}, {c:e}) ρ {rho_s:e}/{rho_f:e} {what}[{n}]");
                if rel > worst.0 {
                    worst = (rel, id.clone());
                }
                if !(rel <= 1e-12) {
                    failures.push(format!("{id}: {:e} vs {:e} (rel {rel:e})", g[n], want[n]));
                }
            }
        }
        // the off-diagonal entries are zero: the axes are principal axes
        for (t, name) in [(bd.m(), "M"), (bd.i(), "I"), (bd.s(), "S")] {
            for r in 0..3 {
                for k in 0..3 {
                    if r != k || name == "S" {
                        assert_eq!(t[r][k], 0.0, "{label} {name}[{r}][{k}]");
                    }
                }
            }
        }
    }
    eprintln!("worst relative difference: {:e} at {}", worst.0, worst.1);
    assert!(
        failures.is_empty(),
        "{} entries off:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn regress_thin_disk_broadside_mass_issue27() {
    // `kirchhoff body --a 1 --b 1e-16 --c 1` printed M_b = 3.77, at b = 1e-20 3.8e-4:
    // the limit is ρ_f (8/3) a³ (next test); the solid adds ρ_s (4π/3) b.
    for b in [1e-14, 1e-16, 1e-20, 1e-30] {
        let m = body(1.0, b, 1.0, 1.0, 1.0).m_diag()[1];
        let solid = 4.0 * PI / 3.0 * b;
        // the fluid part differs from 8/3 by O(b) (oblate spheroid of eccentricity
        // √(1 − b²)): far below the tolerance
        assert_close(m, 8.0 / 3.0 + solid, 1e-13, 0.0);
    }
}

#[test]
fn analytic_disk_limits() {
    // The circular disk of radius R (Lamb Art. 108; Newman, Marine Hydrodynamics §4.13):
    // added mass broadside (8/3) ρ_f R³, none edgewise; added moment of inertia about a
    // diameter (16/45) ρ_f R⁵, none about its axis. The oblate spheroid of thickness
    // 2t differs by O(t/R) (the leading correction of α, γ ≈ (π/2)·t/R), so with
    // t/R = 1e-20 the limits hold to rounding; each labelling of the axes.
    for (radius, rho_f) in [(1.0, 1.0), (1e-9, 3.0), (1e10, 0.5)] {
        let t = 1e-20 * radius;
        for normal in 0..3 {
            let mut ax = [radius; 3];
            ax[normal] = t;
            let bd = body(ax[0], ax[1], ax[2], 1e-30, rho_f);
            let (m, i) = (bd.m_diag(), bd.i_diag());
            for n in 0..3 {
                if n == normal {
                    assert_close(m[n], 8.0 / 3.0 * rho_f * radius.powi(3), 1e-13, 0.0);
                    // spinning about its axis: the solid's inertia alone, ∝ ρ_s = 1e-30
                    assert!(
                        i[n] <= 1e-25 * rho_f * radius.powi(5),
                        "I[{n}] = {:e}",
                        i[n]
                    );
                } else {
                    // edgewise: the added mass is ∝ t (α ≈ (π/2) t/R), below 1e-19
                    assert!(
                        m[n] <= 1e-19 * rho_f * radius.powi(3),
                        "M[{n}] = {:e}",
                        m[n]
                    );
                    assert_close(i[n], 16.0 / 45.0 * rho_f * radius.powi(5), 1e-13, 0.0);
                }
            }
        }
    }
}

#[test]
fn analytic_needle_limits() {
    // A slender prolate spheroid, semiaxes (ℓ, t, t) with t ≪ ℓ: by strip theory the
    // added mass per unit length is ρ_f π r(x)², r(x)² = t²(1 − x²/ℓ²), so the added
    // mass sideways equals the displaced mass ρ_f V (coefficient k → 1) and the added
    // moment of inertia about a transverse axis ρ_f π t² ∫ x²(1 − x²/ℓ²) dx
    // = (4π/15) ρ_f ℓ³ t² equals the displaced fluid's (k' → 1); lengthwise
    // k = α/(2 − α) with α ≈ 2 (t/ℓ)² (ln(2ℓ/t) − 1) → 0, and about its axis nothing.
    // Corrections are O((t/ℓ)² ln): at t/ℓ = 1e-12 below 1e-22.
    for (l, t) in [(1.0, 1e-12), (1e10, 1e-5), (1e-5, 1e-20)] {
        let rho_f = 1.0;
        let bd = body(l, t, t, 1e-30, rho_f);
        let v = 4.0 * PI / 3.0 * l * t * t;
        let (m, i) = (bd.m_diag(), bd.i_diag());
        for n in [1, 2] {
            assert_close(m[n], rho_f * v, 1e-13, 0.0);
            assert_close(i[n], rho_f * v * (l * l + t * t) / 5.0, 1e-13, 0.0);
        }
        let eps = t / l;
        let alpha = 2.0 * eps * eps * ((2.0 / eps).ln() - 1.0);
        assert_close(bd.lamb_abg().unwrap()[0], alpha, 1e-13, 0.0);
        // (the solid's 1e-30 V is of the order of this added mass: kept)
        assert_close(
            m[0],
            1e-30 * v + rho_f * v * alpha / (2.0 - alpha),
            1e-13,
            0.0,
        );
        assert!(i[0] <= 1e-25 * rho_f * v * t * t, "I_a = {:e}", i[0]);
    }
}

#[test]
fn analytic_sphere_at_the_ends_of_the_range() {
    // α = β = γ = 2/3: added mass ½ ρ_f V, no added inertia (Lamb Art. 92), also at the
    // smallest and largest accepted semiaxes
    for r in [1e-30, 1.0, 1e30] {
        let bd = body(r, r, r, 2.0, 1.0);
        let v = 4.0 * PI / 3.0 * r * r * r;
        for n in 0..3 {
            assert_close(bd.lamb_abg().unwrap()[n], 2.0 / 3.0, 1e-15, 0.0);
            assert_close(bd.m_diag()[n], 2.5 * v, 1e-14, 0.0);
            assert_close(bd.i_diag()[n], 2.0 * v * 2.0 * r * r / 5.0, 1e-14, 0.0);
        }
    }
}

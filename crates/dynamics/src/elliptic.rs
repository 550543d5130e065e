//! Jacobi elliptic functions `sn`, `cn`, `dn`, `am` and the complete elliptic
//! integral of the first kind `K`, for real arguments.
//!
//! # Convention
//!
//! Everything here uses the **parameter** `m = k²` (`k` is the modulus), as in
//! DLMF §22.1 written `sn(u | m)`, and the **complementary parameter**
//! `m1 = 1 − m = k′²`. Every function taking `m` has a twin taking `m1`
//! (`jacobi_m1`, `ellipk_m1`, …): near the separatrix `m → 1` the relevant
//! information is in `m1`, which cannot be represented through `m = 1 − m1`
//! once `m1 ≲ 1e-16`. The `_m1` twins accept any real `m1` (`m1 < 0` is
//! `m > 1`, where `1 − 1/m = −m1/m` is then formed without cancellation;
//! `m1 > 1` is `m < 0`).
//!
//! # Method
//!
//! For `0 < m < 1` a descending Landen (Gauss) chain is precomputed,
//! DLMF 22.7.1–22.7.3 with `k₁ = (1 − k′)/(1 + k′)`, in cancellation-free
//! forms: `k′₁ = 2√k′/(1 + k′)` (which damps relative errors), `1 − k₁ =
//! 2k′/(1 + k′)`, and `k₁ = (1 − k′)/(1 + k′)` while `k′ ≤ 1/2`, else
//! `k₁ = k²/(1 + k′)²`; this is the AGM of DLMF 19.8.5 and §22.20(ii). The chain
//! stops once the bottom parameter is below `1e-10` (at most 11 levels for any
//! double `m1 ≥ 5e-324`; the fixed arrays hold 16), where the first-order series
//! DLMF 22.10.1–22.10.3 is exact to `O(m²) < 1e-20`. The quarter period
//! `K = (π/2)(1 + m_N/4 + 9m_N²/64) ∏(1 + k_n)` comes from the same chain.
//!
//! Evaluation at `u`:
//! 1. `u` is reduced exactly (IEEE `fmod`) modulo `4K` and then to `r ∈ [−K, K]`
//!    with a half-period count `n` (`sn(u + 2K) = −sn u`, `cn(u + 2K) = −cn u`,
//!    `dn(u + 2K) = dn u`, `am(u + 2K) = am u + π`); the only error of the
//!    reduction is the rounding of `K` itself, i.e. about `|u|·ε` absolute, the
//!    same size as the conditioning of the functions for such `u`;
//! 2. for `|r| > K/2`, the quarter-period reflection `sn(K − v) = cd v`,
//!    `cn(K − v) = k′ sd v`, `dn(K − v) = k′ nd v` (DLMF Table 22.4.3) with
//!    `v = K − |r| ∈ [0, K/2)`, exact by Sterbenz;
//! 3. the ascending Landen recursion from the bottom angle `w ∈ [0, ≈π/4]`
//!    (DLMF 22.7.1–22.7.3 rewritten for `t = sc = sn/cn`):
//!    `sc_n = (1 + k) sc/dn`, `dn_n = (1 + (1 − k) sc²)/(1 + (1 + k) sc²)` with
//!    `k = k_{n+1}`. Only sums of non-negative terms occur, so `t` keeps a small
//!    *relative* error at every level (carrying `cn ≈ 1` instead would lose the
//!    small angle `1 − cn` at the bottom, and with it ~`2^N` ulps at the top);
//!    finally `cn = 1/√(1 + t²)`, `sn = t·cn`, and `dn = √(1 − m sn²)` when
//!    `m sn² ≤ 1/2`, else `dn = cn √(1 + m1 t²)` (no cancellation near `m = 1`).
//!    Hence `sn² + cn² = 1` and `dn² + m sn² = 1` to rounding, and `sn`, `cn`,
//!    `dn` each have a small relative error, which matters near `m → 1`, where
//!    `cn` and `dn` are tiny around `u ≈ K`.
//!
//! `m = 0` is `(sin, cos, 1, u)` and `m = 1` is `(tanh, sech, sech, gd)` exactly
//! (DLMF §22.5(ii), §22.16(i)). `m > 1` uses the reciprocal-parameter transformation
//! DLMF 22.17.2–22.17.4, `sn(u|m) = sn(√m u | 1/m)/√m`, `cn(u|m) = dn(√m u | 1/m)`,
//! `dn(u|m) = cn(√m u | 1/m)`. `m < 0` uses the imaginary-modulus transformation
//! DLMF 22.17.5–22.17.8 with `μ = −m/(1 − m)`: `sn(u|m) = sd(√(1−m) u | μ)/√(1−m)`,
//! `cn(u|m) = cd(√(1−m) u | μ)`, `dn(u|m) = nd(√(1−m) u | μ)`.
//!
//! # Amplitude `am`
//!
//! `am(u|m)` is the continuous angle with `sn = sin am`, `cn = cos am`,
//! `am(0) = 0`. For `m ≤ 1` (including `m < 0`) it is increasing
//! (`d am/du = dn > 0`), `am(u + 2K) = am(u) + π`; it is the rotation angle of a
//! pendulum in rotation, `am(u|0) = u`, `am(u|1) = gd u = 2 atan(tanh(u/2))`.
//! For `m > 1`, `cn(u|m) = dn(√m u|1/m) > 0`, so `am = asin(sn) ∈ (−π/2, π/2)`
//! is bounded and `4K`-periodic (`K` = [`real_quarter_period`]): it is the angle
//! of a pendulum in libration, with amplitude `asin(1/√m)`.
//!
//! # Domain and accuracy
//!
//! All real `u` and all real `m` (equivalently `m1`) are accepted; the result is
//! never NaN for finite `u` and finite `m` (unless `√|1 − m|·|u|` or `√m·|u|`
//! overflows to infinity). Non-finite `u` or `m` give NaN.
//!
//! Observed accuracy (tests; references from mpmath at 340 digits, `m` from 0
//! to `1e3`, `m1` down to `1e-300` and `m1 < 0`, `u` up to `1e4`): the relative
//! error of each of `sn`, `cn`, `dn` is at most about `2ε(1 + κ)`, where
//! `κ = |u f′(u)/f(u)|` is the function's own condition number, i.e. the result
//! is exact for an argument within ~2 ulp of `u`. In absolute terms: a few
//! `1e-16` for `|u| ≲ 10` and `0 ≤ m ≤ 1` (at most `1.9e-15` for `|u| ≤ 10`), and
//! about `|u|·g·ε` for large `u`, `g = max(1, √m, √(1 − m))` (the rounding of `K`
//! enters the reduction; ≈ `1e-12` at `u = 1e4`). The tiny `cn`, `dn` near the
//! separatrix (down to `1e-139`) keep full relative accuracy.
//!
//! No allocation anywhere; for repeated evaluation at a fixed parameter build a
//! [`JacobiParam`] once and call [`JacobiParam::eval`].

use core::f64::consts::{FRAC_PI_2, PI};

/// Maximum number of descending Landen levels (the chain needs at most 11 for
/// any double parameter).
const MAX_LEVELS: usize = 16;

/// The chain stops once the bottom parameter `m_N = k_N²` is below this; the
/// first-order series DLMF 22.10.1–22.10.3 then has error `O(m_N²) < 1e-20`.
const M_BOTTOM: f64 = 1e-10;

/// Values of the Jacobi elliptic functions at `(u, m)` (parameter `m = k²`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jacobi {
    /// `sn(u | m)`.
    pub sn: f64,
    /// `cn(u | m)`.
    pub cn: f64,
    /// `dn(u | m)`.
    pub dn: f64,
    /// The amplitude `am(u | m)`: the continuous angle with `sn = sin am`,
    /// `cn = cos am`, `am(0) = 0`. Unbounded and increasing for `m ≤ 1`
    /// (`am(u + 2K) = am(u) + π`, the angle of a rotating pendulum); bounded in
    /// `(−π/2, π/2)` and periodic for `m > 1` (the angle of a librating pendulum,
    /// `am = asin(sn)`, amplitude `asin(1/√m)`).
    pub am: f64,
}

/// Descending Landen chain of a parameter `0 < m ≤ 1` with `m1 > 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Chain {
    /// Number of levels `N` used.
    levels: usize,
    /// `k_n`, `n = 1..=N` (index `n − 1`).
    k: [f64; MAX_LEVELS],
    /// `1 − k_n`, computed without cancellation.
    omk: [f64; MAX_LEVELS],
    /// `m` of the top level.
    m: f64,
    /// `m1 = 1 − m` of the top level.
    m1: f64,
    /// `k′ = √m1` of the top level.
    kp: f64,
    /// `m_N = k_N²` of the bottom level (below [`M_BOTTOM`]).
    m_bottom: f64,
    /// `1 / ∏(1 + k_n)`: top-level argument to bottom-level angle.
    inv_scale: f64,
    /// The quarter period `K(m)`.
    quarter: f64,
}

/// A reduced evaluation: values at `r ∈ [−K, K]` and the half-period count.
#[derive(Clone, Copy, Debug)]
struct Reduced {
    /// `sn(r)` (sign of `r`).
    s: f64,
    /// `cn(r) ≥ 0`.
    c: f64,
    /// `dn(r) > 0`.
    d: f64,
    /// Whether the half-period count `n` is odd (`sn`, `cn` change sign).
    odd: bool,
    /// The half-period count `n`, `u = 2nK + r` (integer-valued).
    n: f64,
}

impl Chain {
    /// Builds the chain; requires `m ≥ 0`, `m1 > 0` (both finite, `m + m1 ≈ 1`).
    fn new(m: f64, m1: f64) -> Self {
        // k′_n is propagated by k′_{n+1} = 2√k′_n/(1 + k′_n), which damps relative
        // errors; k_{n+1} = (1 − k′_n)/(1 + k′_n) while k′_n ≤ 1/2 (no
        // cancellation), else k_n²/(1 + k′_n)² (then k_{n+1} < 1/3 and the
        // relative error doubling of the squaring no longer matters).
        let mut kp = m1.sqrt();
        let top_kp = kp;
        let mut mm = m;
        let mut ks = [0.0; MAX_LEVELS];
        let mut omks = [0.0; MAX_LEVELS];
        let mut scale = 1.0;
        let mut levels = 0;
        while mm >= M_BOTTOM && levels < MAX_LEVELS {
            let one_p = 1.0 + kp;
            let k1 = if kp <= 0.5 {
                (1.0 - kp) / one_p
            } else {
                mm / (one_p * one_p)
            };
            ks[levels] = k1;
            omks[levels] = 2.0 * kp / one_p;
            kp = 2.0 * kp.sqrt() / one_p;
            mm = k1 * k1;
            scale *= 1.0 + k1;
            levels += 1;
        }
        let quarter = FRAC_PI_2 * (1.0 + mm * (0.25 + mm * (9.0 / 64.0))) * scale;
        Chain {
            levels,
            k: ks,
            omk: omks,
            m,
            m1,
            kp: top_kp,
            m_bottom: mm,
            inv_scale: 1.0 / scale,
            quarter,
        }
    }

    /// `sc = sn/cn ≥ 0` for `x ∈ [0, K/2]`.
    ///
    /// The ascending recursion carries `t = sc` and `dn`, which keep small
    /// relative errors at every level (carrying `cn ≈ 1` at the bottom instead
    /// would lose `1 − cn`, i.e. the small angle, to rounding):
    /// `sc_n = (1 + k) sc/dn`, `dn_n = (1 + (1 − k) sc²)/(1 + (1 + k) sc²)`, with
    /// `k = k_{n+1}` and `sc`, `dn` of level `n + 1` (DLMF 22.7.1–22.7.3, divided
    /// out). The top-level `dn` is not formed here: the caller derives `sn`, `cn`
    /// and `dn` from `sc` alone, so that `sn² + cn² = 1` and `dn² + m sn² = 1`
    /// hold to rounding.
    #[inline]
    fn landen(&self, x: f64) -> f64 {
        let w = x * self.inv_scale;
        let (sw, cw) = w.sin_cos();
        let mb = self.m_bottom;
        // DLMF 22.10.1-22.10.3 at the bottom parameter.
        let e = 0.25 * mb * (w - sw * cw);
        let mut t = (sw - e * cw) / (cw + e * sw);
        let mut d = 1.0 - 0.5 * mb * sw * sw;
        for i in (0..self.levels).rev() {
            let kp1 = 1.0 + self.k[i];
            let t_new = kp1 * t / d;
            if i > 0 {
                let t2 = t * t;
                d = (1.0 + self.omk[i] * t2) / (1.0 + kp1 * t2);
            }
            t = t_new;
        }
        t
    }

    /// Reduces `x` to `r ∈ [−K, K]` and evaluates there.
    #[inline]
    fn reduced(&self, x: f64) -> Reduced {
        let kq = self.quarter;
        let two_k = 2.0 * kq;
        let mut r = x;
        let mut odd = false;
        let mut n = 0.0;
        if r.abs() > kq {
            let four_k = 2.0 * two_k;
            // Exact remainder, |r| < 4K; the shifts below are exact (Sterbenz).
            r %= four_k;
            if r > kq {
                if r <= 3.0 * kq {
                    r -= two_k;
                    odd = true;
                } else {
                    r -= four_k;
                }
            } else if r < -kq {
                if r >= -3.0 * kq {
                    r += two_k;
                    odd = true;
                } else {
                    r += four_k;
                }
            }
            n = ((x - r) / two_k).round();
        }
        let a = r.abs();
        // dn from sn alone where that is free of cancellation (m sn² ≤ 1/2, which
        // keeps the small 1 − dn accurate for small m), else from the
        // complementary form (accurate near m = 1).
        let (s, c, d) = if a <= 0.5 * kq {
            let t = self.landen(a);
            let c = 1.0 / (1.0 + t * t).sqrt();
            let s = t * c;
            let ms2 = self.m * s * s;
            let d = if ms2 <= 0.5 {
                (1.0 - ms2).sqrt()
            } else {
                c * (1.0 + self.m1 * t * t).sqrt()
            };
            (s, c, d)
        } else {
            // Quarter-period reflection, DLMF Table 22.4.3:
            // sn(K − v) = cd v, cn(K − v) = k′ sd v, dn(K − v) = k′ nd v, which in
            // terms of t = sc(v) are q, k′ t q, k′ √(1 + t²) q, q = 1/√(1 + m1 t²).
            let mut v = kq - a;
            if v < 0.0 {
                v = 0.0;
            }
            let t = self.landen(v);
            let q = 1.0 / (1.0 + self.m1 * t * t).sqrt();
            let ms2 = self.m * q * q;
            let d = if ms2 <= 0.5 {
                (1.0 - ms2).sqrt()
            } else {
                self.kp * (1.0 + t * t).sqrt() * q
            };
            (q, self.kp * t * q, d)
        };
        Reduced {
            s: s.copysign(r),
            c,
            d,
            odd,
            n,
        }
    }
}

/// How a parameter is evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    /// `m = 0`: circular functions.
    Zero,
    /// `m = 1`: hyperbolic functions.
    Unit,
    /// `0 < m < 1`: the chain of `m`.
    Direct,
    /// `m > 1`: the chain of `1/m`, argument scaled by `√m`.
    Reciprocal,
    /// `m < 0`: the chain of `−m/(1 − m)`, argument scaled by `√(1 − m)`.
    Imaginary,
    /// Non-finite parameter.
    Invalid,
}

/// A parameter `m` prepared for repeated evaluation of the Jacobi elliptic
/// functions (the Landen chain and the quarter period are computed once).
///
/// Any real `m` is accepted; see the [module documentation](self).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JacobiParam {
    m: f64,
    m1: f64,
    kind: Kind,
    /// Argument scale of the transformation: `√m` (m > 1), `√(1 − m)` (m < 0), 1.
    factor: f64,
    chain: Chain,
}

impl JacobiParam {
    /// Prepares the parameter `m` (`m1 = 1 − m` is formed here; for `m` close
    /// to 1 prefer [`JacobiParam::from_m1`]).
    pub fn new(m: f64) -> Self {
        Self::from_parts(m, 1.0 - m)
    }

    /// Prepares the parameter given by its complement `m1 = 1 − m` (any real
    /// `m1`; `m1 < 0` means `m > 1`). Keeps full precision near `m = 1`.
    pub fn from_m1(m1: f64) -> Self {
        Self::from_parts(1.0 - m1, m1)
    }

    fn from_parts(m: f64, m1: f64) -> Self {
        let mut p = JacobiParam {
            m,
            m1,
            kind: Kind::Invalid,
            factor: 1.0,
            chain: Chain::new(0.0, 1.0),
        };
        if !(m.is_finite() && m1.is_finite()) {
            p.factor = f64::NAN;
        } else if m1 == 0.0 {
            p.kind = Kind::Unit;
        } else if m == 0.0 {
            p.kind = Kind::Zero;
        } else if m > 0.0 && m1 > 0.0 {
            p.kind = Kind::Direct;
            p.chain = Chain::new(m, m1);
        } else if m1 < 0.0 {
            // DLMF 22.17.2-22.17.4: parameter 1/m, complement (m − 1)/m = −m1/m.
            p.kind = Kind::Reciprocal;
            p.factor = m.sqrt();
            p.chain = Chain::new(1.0 / m, -m1 / m);
        } else {
            // m < 0, m1 > 1. DLMF 22.17.5-22.17.8: parameter −m/m1, complement 1/m1.
            p.kind = Kind::Imaginary;
            p.factor = m1.sqrt();
            p.chain = Chain::new(-m / m1, 1.0 / m1);
        }
        p
    }

    /// The parameter `m`.
    pub fn m(&self) -> f64 {
        self.m
    }

    /// The complementary parameter `m1 = 1 − m` (as given or formed).
    pub fn m1(&self) -> f64 {
        self.m1
    }

    /// The real quarter period: `sn(·|m)` has period `4·quarter_period()`.
    /// `K(m)` for `m < 1` (also `m < 0`), `+∞` for `m = 1`, `K(1/m)/√m` for
    /// `m > 1`; NaN for a non-finite parameter.
    pub fn quarter_period(&self) -> f64 {
        match self.kind {
            Kind::Zero => FRAC_PI_2,
            Kind::Unit => f64::INFINITY,
            Kind::Direct => self.chain.quarter,
            Kind::Reciprocal | Kind::Imaginary => self.chain.quarter / self.factor,
            Kind::Invalid => f64::NAN,
        }
    }

    /// `sn`, `cn`, `dn`, `am` at `u` (see [`Jacobi`] for `am`).
    #[inline]
    pub fn eval(&self, u: f64) -> Jacobi {
        self.eval_with::<true>(u)
    }

    /// `[sn, cn, dn]` at `u`: as [`JacobiParam::eval`] without the amplitude (which costs
    /// an `atan2`).
    #[inline]
    pub fn sn_cn_dn(&self, u: f64) -> [f64; 3] {
        let j = self.eval_with::<false>(u);
        [j.sn, j.cn, j.dn]
    }

    /// [`JacobiParam::eval`]; `am` only if `AM` (else 0).
    #[inline(always)]
    fn eval_with<const AM: bool>(&self, u: f64) -> Jacobi {
        match self.kind {
            Kind::Zero => {
                let (sn, cn) = u.sin_cos();
                Jacobi {
                    sn,
                    cn,
                    dn: 1.0,
                    am: u,
                }
            }
            Kind::Unit => {
                let sech = 1.0 / u.cosh();
                Jacobi {
                    sn: u.tanh(),
                    cn: sech,
                    dn: sech,
                    am: if AM {
                        2.0 * (0.5 * u).tanh().atan()
                    } else {
                        0.0
                    },
                }
            }
            Kind::Direct => {
                let r = self.chain.reduced(u);
                let sign = if r.odd { -1.0 } else { 1.0 };
                Jacobi {
                    sn: sign * r.s,
                    cn: sign * r.c,
                    dn: r.d,
                    am: if AM { r.n * PI + r.s.atan2(r.c) } else { 0.0 },
                }
            }
            Kind::Reciprocal => {
                let r = self.chain.reduced(self.factor * u);
                let sign = if r.odd { -1.0 } else { 1.0 };
                let sn = sign * r.s / self.factor;
                Jacobi {
                    sn,
                    cn: r.d,
                    dn: sign * r.c,
                    am: if AM { sn.atan2(r.d) } else { 0.0 },
                }
            }
            Kind::Imaginary => {
                let r = self.chain.reduced(self.factor * u);
                let sign = if r.odd { -1.0 } else { 1.0 };
                let inv_d = 1.0 / r.d;
                let s = r.s / self.factor;
                Jacobi {
                    sn: sign * s * inv_d,
                    cn: sign * r.c * inv_d,
                    dn: inv_d,
                    am: if AM { r.n * PI + s.atan2(r.c) } else { 0.0 },
                }
            }
            Kind::Invalid => Jacobi {
                sn: f64::NAN,
                cn: f64::NAN,
                dn: f64::NAN,
                am: f64::NAN,
            },
        }
    }
}

/// `sn`, `cn`, `dn`, `am` at `(u, m)` for any real `u` and any real parameter
/// `m = k²`.
///
/// `0 ≤ m ≤ 1` directly (descending Landen chain); `m > 1` by the
/// reciprocal-parameter transformation (DLMF 22.17.2–22.17.4:
/// `sn(u|m) = sn(√m u | 1/m)/√m`, `cn(u|m) = dn(√m u|1/m)`,
/// `dn(u|m) = cn(√m u|1/m)`); `m < 0` by DLMF 22.17.5–22.17.8. For `m` within
/// `~1e-8` of 1 pass the complement instead: [`jacobi_m1`]. Never NaN for
/// finite `u`, `m` (see the [module documentation](self)).
#[inline]
pub fn jacobi(u: f64, m: f64) -> Jacobi {
    JacobiParam::new(m).eval(u)
}

/// Like [`jacobi`] with the parameter given by its complement `m1 = 1 − m`
/// (any real `m1`; `m1 < 0` means `m = 1 − m1 > 1`). Use this near the
/// separatrix `m → 1`, where `m` itself cannot carry `m1`.
#[inline]
pub fn jacobi_m1(u: f64, m1: f64) -> Jacobi {
    JacobiParam::from_m1(m1).eval(u)
}

/// Complete elliptic integral of the first kind `K(m)` (parameter `m = k²`).
///
/// `m < 1` (also `m < 0`), by the AGM / descending Landen chain
/// (`K = π/(2 AGM(1, √(1 − m)))`, DLMF 19.8.5); `+∞` at `m = 1`; NaN for
/// `m > 1` or non-finite `m`. Near `m = 1` use [`ellipk_m1`].
pub fn ellipk(m: f64) -> f64 {
    if m > 1.0 {
        return f64::NAN;
    }
    JacobiParam::new(m).quarter_period()
}

/// `K` as a function of the complementary parameter `m1 = 1 − m`: `m1 > 0`
/// finite; `+∞` at `m1 = 0`; NaN for `m1 < 0` or non-finite `m1`. Relative
/// accuracy is kept for tiny `m1` (e.g. `K ≈ ln(4/√m1)` for `m1 = 1e-300`).
pub fn ellipk_m1(m1: f64) -> f64 {
    if m1 < 0.0 {
        return f64::NAN;
    }
    JacobiParam::from_m1(m1).quarter_period()
}

/// The real quarter period of `sn(·|m)` for any real `m`: `K(m)` for `m < 1`,
/// `+∞` at `m = 1`, `K(1/m)/√m` for `m > 1`. `sn(·|m)` and `cn(·|m)` have period
/// `4·real_quarter_period(m)` (for `m > 1`, `cn(·|m)` has period `2·` that).
/// (The planar orbits' period is `4·real_quarter_period(m)/η`.)
pub fn real_quarter_period(m: f64) -> f64 {
    JacobiParam::new(m).quarter_period()
}

/// [`real_quarter_period`] as a function of `m1 = 1 − m` (any real `m1`).
pub fn real_quarter_period_m1(m1: f64) -> f64 {
    JacobiParam::from_m1(m1).quarter_period()
}

#[cfg(test)]
mod tests {
    use super::*;

    const EPS: f64 = f64::EPSILON;

    /// Error scale of a value at `(u, m)`: `ε·g·(1 + |u|·g)` with
    /// `g = max(1, √|m|, √|1 − m|)`, which bounds the size of `sn`, `cn`, `dn`
    /// and of their derivatives; `|u|·g·ε` is the unavoidable effect of
    /// rounding `u` (and `K`) for large `u`.
    fn scale(u: f64, m: f64) -> f64 {
        let g = 1.0_f64.max(m.abs().sqrt()).max((1.0 - m).abs().sqrt());
        EPS * g * (1.0 + u.abs() * g)
    }

    /// Checks `got` against `want = (sn, cn, dn, am)`: `sn`, `cn`, `dn` within
    /// `c·scale(u, m)` absolute, `am` within `c·(scale(u, m) + ε|am|)`.
    /// Returns the largest observed error in units of `scale(u, m)`.
    fn check(what: &str, got: Jacobi, want: (f64, f64, f64, f64), u: f64, m: f64, c: f64) -> f64 {
        let s = scale(u, m);
        let errs = [
            (got.sn - want.0).abs() / s,
            (got.cn - want.1).abs() / s,
            (got.dn - want.2).abs() / s,
            (got.am - want.3).abs() / (s + EPS * want.3.abs()),
        ];
        for (name, e) in ["sn", "cn", "dn", "am"].iter().zip(errs) {
            assert!(
                e <= c,
                "{what}: {name}(u = {u:e} | m = {m:e}) off by {e:.2} units of {s:.2e}: got {got:?}, want {want:?}"
            );
        }
        errs.into_iter().fold(0.0, f64::max)
    }

    // ------------------------------------------------------------------
    // Reference tables generated with mpmath 1.3.0 at 340 significant digits.
    // The exact script (inputs are the f64 values, converted exactly by mpf):
    //
    //   from mpmath import mp, mpf, ellipfun, ellipk, atan2, pi, nint
    //   mp.dps = 340
    //   def am_of(u, m, sn, cn):
    //       a = atan2(sn, cn)
    //       if m >= 1: return a
    //       return a + 2*pi*nint((pi*u/(2*ellipk(m)) - a)/(2*pi))
    //   def row(u_src, m_src, u, m):
    //       sn, cn, dn = (ellipfun(f, u, m).real for f in ('sn', 'cn', 'dn'))
    //       f = lambda x: mp.nstr(x, 22, min_fixed=-4, max_fixed=4)
    //       return f"({u_src}, {m_src}, {f(sn)}, {f(cn)}, {f(dn)}, {f(am_of(u, m, sn, cn))}),"
    //   M = [("0.0",0.0),("1e-10",1e-10),("0.1",0.1),("0.5",0.5),("0.81",0.81),
    //        ("0.9",0.9),("0.99",0.99),("1.0 - 1e-8",1.0-1e-8),("1.0 - 1e-12",1.0-1e-12),
    //        ("1.0",1.0),("1.0 + 1e-12",1.0+1e-12),("1.5",1.5),("4.0",4.0),("1e3",1e3),
    //        ("-0.5",-0.5),("-10.0",-10.0)]
    //   U = [("0.2",0.2),("1.0",1.0),("3.7",3.7),("-7.25",-7.25),("10.0",10.0),
    //        ("100.0",100.0),("1e4",1e4)]
    //   for ms, mv in M:
    //       for us, uv in U: print(row(us, ms, mpf(uv), mpf(mv)))
    //   M1 = [("1e-12",1e-12),("1e-16",1e-16),("1e-20",1e-20),("1e-100",1e-100),
    //         ("1e-300",1e-300),("-1e-12",-1e-12),("-1e-20",-1e-20)]
    //   U1 = [("0.5",0.5),("5.0",5.0),("20.0",20.0),("60.0",60.0),("300.0",300.0),("1e4",1e4)]
    //   for ms, mv in M1:
    //       for us, uv in U1: print(row(us, ms, mpf(uv), 1 - mpf(mv)))   # m1 tables
    //
    // `am` for m ≤ 1 is made continuous by the nearest multiple of 2π to
    // π u/(2K) − atan2(sn, cn); for m > 1 it is atan2(sn, cn) (cn > 0).
    // ------------------------------------------------------------------

    /// `(u, m, sn, cn, dn, am)`.
    #[rustfmt::skip]
    const MPMATH_M: &[(f64, f64, f64, f64, f64, f64)] = &[
        (0.2, 0.0, 0.1986693307950612263403, 0.9800665778412416289185, 1.0, 0.2000000000000000111022),
        (1.0, 0.0, 0.8414709848078965066525, 0.5403023058681397174009, 1.0, 1.0),
        (3.7, 0.0, -0.5298361409084933638636, -0.8481000317104080647179, 1.0, 3.700000000000000177636),
        (-7.25, 0.0, -0.8230808790115054584217, 0.5679241732886948644238, 1.0, -7.25),
        (10.0, 0.0, -0.5440211108893698134047, -0.8390715290764524522589, 1.0, 10.0),
        (100.0, 0.0, -0.5063656411097587936566, 0.8623188722876839341019, 1.0, 100.0),
        (1e4, 0.0, -0.3056143888882521413609, -0.9521553682590148512404, 1.0, 1.0e+4),
        (0.2, 1e-10, 0.1986693307949315922273, 0.9800665778412679070542, 0.9999999999980265248501, 0.1999999999998677403811),
        (1.0, 1e-10, 0.8414709848005301427112, 0.5403023058796121495056, 0.9999999999645963290863, 0.9999999999863662178353),
        (3.7, 1e-10, -0.5298361408395715404828, -0.8481000317534658073848, 0.9999999999859636831929, 3.69999999991873402883),
        (-7.25, 1e-10, -0.8230808789152060707683, 0.5679241734282595956883, 0.9999999999661268933376, -7.249999999830436188191),
        (10.0, 1e-10, -0.5440211106891772607056, -0.8390715292062494613441, 0.9999999999852020515561, 9.999999999761411815624),
        (100.0, 1e-10, -0.50636564327496923213, 0.8623188710162422317316, 0.9999999999871796917655, 99.99999999748908378368),
        (1e4, 1e-10, -0.3056141508563272633804, -0.9521554446603590376526, 0.9999999999953299995398, 9999.999999750007274797),
        (0.2, 0.1, 0.1985397199956936588778, 0.9800928423287416088552, 0.9980271529163939313815, 0.199867754838871807417),
        (1.0, 0.1, 0.8340365461896270446602, 0.5517091984189479808848, 0.9645922993482831072977, 0.9863841658585735133075),
        (3.7, 0.1, -0.4559241966786954599354, -0.8900186104137857968882, 0.9895520767944901952734, 3.615002993391517438724),
        (-7.25, 0.1, -0.7122758798583675791864, 0.7018996160221120354071, 0.9743029852654659851758, -7.075920662931069074198),
        (10.0, 0.1, -0.3191099739995599877302, -0.9477176924031755927404, 0.9948954128195586440315, 9.749568173738280201689),
        (100.0, 0.1, -0.02863207450906620951508, -0.9995900181120794290309, 0.9999590093753497094361, 97.41800824931177367266),
        (1e4, 0.1, 0.3527232052742152975496, -0.935727706366058062177, 0.9937598472700073713114, 9741.71833901479115062),
        (0.2, 0.5, 0.1980217429819704535723, 0.9801976276784097764183, 0.9901483195224800348502, 0.1993392851966495944203),
        (1.0, 0.5, 0.8030018248956438876394, 0.5959765676721406740211, 0.8231610016315962694466, 0.9323150798838538659517),
        (3.7, 0.5, 0.008149219301520080409603, -0.9999667945610872795932, 0.9999833974183710747706, 3.133443344087607194839),
        (-7.25, 0.5, 0.1651576239280294284099, 0.9862671845187021131432, 0.9931573287396231063464, -6.117267479319340464411),
        (10.0, 0.5, 0.858812505952778731596, -0.5122900346669925178184, 0.7944938890951611327273, 8.391830823034139568293),
        (100.0, 0.5, 0.1196019281577434162353, -0.9928219270246553043507, 0.9964174272815961699339, 84.70311272411382440255),
        (1e4, 0.5, 0.7384500010693717996919, -0.6743082350977517076311, 0.8528457058344858629788, 8472.044617926326731615),
        (0.2, 0.81, 0.197620823671876496352, 0.9802785369736752010623, 0.9840560289645665127453, 0.1989302832289299778955),
        (1.0, 0.81, 0.7776421283163471550564, 0.6287071816574245767825, 0.7142624891570140962417, 0.8909067197237175287886),
        (3.7, 0.81, 0.7088257855273644855823, -0.7053835876822728314405, 0.7700834141019574426722, 2.353760486350570480356),
        (-7.25, 0.81, 0.9834828214068538221665, 0.1810014916999704434109, 0.4653351989674407475895, -4.894393647733541785653),
        (10.0, 0.81, 0.7178018620814383766444, 0.6962474321621730183845, 0.7633190645476241117434, 7.083825344282624453479),
        (100.0, 0.81, -0.3323658408546890157587, 0.9431505435681811310922, 0.954212600914855859047, 68.77622746435323526783),
        (1e4, 0.81, 0.9958457767262796798995, 0.09105596617703158844138, 0.4435266204760549103374, 6887.850710730612318888),
        (0.2, 0.9, 0.1975045116042085991175, 0.9803019779108797813757, 0.9822895556333604460779, 0.1988116325878077051361),
        (1.0, 0.9, 0.7700857249078807426116, 0.6379404175102121754704, 0.6828405221307486446372, 0.8789755183806783753117),
        (3.7, 0.9, 0.9116818264951379117087, -0.4108968815146803384388, 0.5019488245973291539416, 1.994233937067397899563),
        (-7.25, 0.9, 0.9874557684358270771002, -0.1578958687958942564295, 0.3499114099947716859797, -4.553829553413431162612),
        (10.0, 0.9, -0.3030609695105904713079, 0.9529711689024495103777, 0.9577779721226474602074, 5.97528225908462460919),
        (100.0, 0.9, -0.9837917445685970703986, -0.1793148162274279460085, 0.3590799673983618505826, 61.08076681039805331136),
        (1e4, 0.9, -0.9907515072647866643674, -0.1356888015001730989159, 0.341423938480151121757, 6092.982842976634567107),
        (0.2, 0.99, 0.1973882372668601964257, 0.9803253968905843375396, 0.9805240970780855250299, 0.198693023270497869182),
        (1.0, 0.99, 0.76244772274465905364, 0.6470498204013996302908, 0.6515264656026404943078, 0.8670876269614119619178),
        (3.7, 0.99, 0.9999999048363954013909, -4.362650572084665495533e-4, 0.1000009421152028376095, 1.571232591865943938109),
        (-7.25, 0.99, -0.1403469151319356471429, -0.9901023903682635049174, 0.9902018561782338734007, -3.000780864486582606175),
        (10.0, 0.99, -0.9914207448606820499316, -0.1307092447376633979072, 0.1640550444006263756838, 4.581304652169490079788),
        (100.0, 0.99, -0.9997591093587041062624, 0.02194819478432619360562, 0.1023567585543222698749, 42.4334507807879402681),
        (1e4, 0.99, 0.3754994515577716597437, -0.9268226161892105525718, 0.9275829667803385063194, 4250.189924705470993493),
        (0.2, 1.0 - 1e-8, 0.1973753202378208205522, 0.9803279976421247140067, 0.9803279978408185048833, 0.1986798470211156905807),
        (1.0, 1.0 - 1e-8, 0.7615941568098144277832, 0.6480542726602053597912, 0.6480542771353371895507, 0.8657694845575259311381),
        (3.7, 1.0 - 1e-8, 0.9987782437554868234852, 0.04941679674670694485374, 0.04941689767969250218872, 1.521359395114517319948),
        (-7.25, 1.0 - 1e-8, -0.999998993803595509286, 0.00141858795869351142748, 0.001422108215459200984547, -1.569377738360410215144),
        (10.0, 1.0 - 1e-8, 0.9999999979986572785105, 6.326677990046312382453e-5, 1.183329432119153490236e-4, 1.570733060014953949938),
        (100.0, 1.0 - 1e-8, 0.9999868586217694388375, -0.005126654246709107496511, 0.005127629423283720008041, 14.14229361785799756592),
        (1e4, 1.0 - 1e-8, -0.9968326346847506319459, 0.07952797261000994095152, 0.07952803508330604438929, 1481.340548211434909983),
        (0.2, 1.0 - 1e-12, 0.1973753202249053030602, 0.9803279976447250726694, 0.9803279976447449416088, 0.1986798470079410005555),
        (1.0, 1.0 - 1e-12, 0.7615941559558502911837, 0.6480542736637850337919, 0.6480542736642325370727, 0.8657694832397904081042),
        (3.7, 1.0 - 1e-12, 0.9987782412813786282208, 0.04941684675165156895105, 0.04941684676174464421818, 1.521359345048404047387),
        (-7.25, 1.0 - 1e-12, -0.9999989913054335876422, 0.001420347885329501677511, 0.001420348237347393684233, -1.569375978432001193417),
        (10.0, 1.0 - 1e-12, 0.9999999958779427542773, 9.079710609074483140082e-5, 9.080261258534364497856e-5, 1.570705529688681117443),
        (100.0, 1.0 - 1e-12, -0.9999999535582252448628, -3.047680221962861227955e-4, 3.04769662747494192264e-4, 10.99526951953736205913),
        (1e4, 1.0 - 1e-12, 0.9925564790432743791569, -0.121785203983152354797, 0.1217852039871969617699, 1032.135274981033382776),
        (0.2, 1.0, 0.1973753202249040114079, 0.9803279976447253327255, 0.9803279976447253327255, 0.1986798470079396829838),
        (1.0, 1.0, 0.7615941559557648881195, 0.648054273663885399575, 0.648054273663885399575, 0.8657694832396586242896),
        (3.7, 1.0, 0.9987782412811311980071, 0.04941684675665245285863, 0.04941684675665245285863, 1.521359345043397046132),
        (-7.25, 1.0, -0.9999989913051835970967, 0.00142034806133587335959, 0.00142034806133587335959, -1.569375978255994644199),
        (10.0, 1.0, 0.9999999958776927636196, 9.079985933781724408013e-5, 9.079985933781724408013e-5, 1.570705526935434033681),
        (100.0, 1.0, 1.0, 7.440151952041671925919e-44, 7.440151952041671925919e-44, FRAC_PI_2),
        (1e4, 1.0, 1.0, 2.270967730629472197082e-4343, 2.270967730629472197082e-4343, FRAC_PI_2),
        (0.2, 1.0 + 1e-12, 0.1973753202249027196121, 0.9803279976447255928105, 0.9803279976447057216651, 0.198679847007938365266),
        (1.0, 1.0 + 1e-12, 0.7615941559556794755733, 0.6480542736639857765011, 0.6480542736635382235364, 0.8657694832395268258437),
        (3.7, 1.0 + 1e-12, 0.9987782412808837403225, 0.04941684676165389198814, 0.04941684675155969613976, 1.521359345038389488976),
        (-7.25, 1.0 + 1e-12, -0.9999989913049335787651, 0.00142034823736178610698, 0.001420347885304811397878, -1.569375978079968553895),
        (10.0, 1.0 + 1e-12, 0.9999999958774427376251, 9.080261289056825810508e-5, 9.079710578461218936689e-5, 1.570705524181881271316),
        (100.0, 1.0 + 1e-12, -0.9999999535886505010756, 3.046681749770321581272e-4, -3.046665336971353876735e-4, -1.570491658615206233269),
        (1e4, 1.0 + 1e-12, 0.9919946327990237718968, 0.1262800399822948671744, -0.1262800399783982068844, 1.444178231364540712671),
        (0.2, 1.5, 0.1967300618477726523994, 0.9804576904514399019279, 0.9705389864132493057776, 0.1980216839483498322498),
        (1.0, 1.5, 0.7177779358622320055742, 0.6962720982413079270731, 0.4766468841648189522223, 0.8006056731768141425838),
        (3.7, 1.5, -0.364251102319820734585, 0.9313007755063857380615, -0.8949758106721059468354, -0.3728285349075305577591),
        (-7.25, 1.5, -0.5384048070835374532723, 0.8426863376781059562382, 0.7517848066860677301317, -0.5685429767587985112116),
        (10.0, 1.5, -0.06008036608517544741006, 0.9981935431623825625454, -0.9972890876855150618706, -0.06011656977606199161212),
        (100.0, 1.5, 0.5244262012733063911394, 0.8514559057391342881993, 0.7664631361827353410457, 0.5520410700857465636728),
        (1e4, 1.5, 0.4768069276701169079938, 0.8790080510016867321551, 0.8117775129853473927976, 0.4970185324057881113855),
        (0.2, 4.0, 0.1935212116169793927728, 0.9810960914478745797571, 0.9220619082345746270709, 0.194749943557612187883),
        (1.0, 4.0, 0.4814490887991387212876, 0.8764740583123262286932, -0.2698649654510865792581, 0.5023072793362827108029),
        (3.7, 4.0, 0.301078391971600736327, 0.9535993927681556285485, 0.7983778601333960971213, 0.3058233172271442601348),
        (-7.25, 4.0, -0.4149080167231355213264, 0.9098633620818426462616, 0.558037051310660893008, -0.4278417049392259020425),
        (10.0, 4.0, -0.1132629559365164447699, 0.9935650470968283484876, 0.9740051392318681893074, -0.1135065302701052928227),
        (100.0, 4.0, -0.4311766691873337353358, 0.9022675212754344550446, -0.5063069422732284320898, -0.4457964956901054300117),
        (1e4, 4.0, 0.1271320221622369800858, 0.9918858043852328897643, 0.96713483846036791465, 0.1274770001421484244721),
        (0.2, 1e3, 0.001258201243276051382709, 0.9999992084645024450773, 0.9992081513035302488606, 0.00125820157524647219617),
        (1.0, 1e3, 0.00625118148481635740133, 0.9999804611741390865691, 0.9802666627218785313945, 0.006251222198716710566969),
        (3.7, 1e3, -0.02123418529219438994397, 0.9997745292689631005684, -0.7410191461607152364533, -0.02123578133189968095264),
        (-7.25, 1e3, -0.004052332207203661296835, 0.9999917892681331710569, -0.9917553144210823449688, -0.004052343298111149980523),
        (10.0, 1e3, 0.02889333416834741279389, 0.9995825004673882384403, -0.4064175693005998970349, 0.02889735582447487333869),
        (100.0, 1e3, 0.02734723041303947581631, 0.999625994554331369475, 0.5021244753406556868455, 0.02735064026086506689735),
        (1e4, 1e3, -0.0224849842563180576831, 0.9997471807827182510631, -0.7031539539767440449246, -0.02248687932667028161641),
        (0.2, -0.5, 0.1993180843347562228644, 0.9799348454142872278511, 1.009883086981576544614, 0.2006619929029696837747),
        (1.0, -0.5, 0.8765097856693883728634, 0.4813840417232408183104, 1.176492542342321255185, 1.068563260436778386284),
        (3.7, -0.5, -0.7930574256270946782537, -0.6091468785586323539858, 1.146503397365719716367, 4.057404571745948567015),
        (-7.25, -0.5, -0.9781750175500027408112, -0.2077826629944178716476, 1.215900153170265080954, -8.063289235680978374548),
        (10.0, -0.5, -0.9939608498946430823448, 0.1097352672422079757734, 1.222284371806185125037, 11.10553099240045510548),
        (100.0, -0.5, -0.8135113727022206038056, -0.5815490060898984305045, 1.153646556254525313657, 110.90590770588256886),
        (1e4, -0.5, -0.7183276573944083957581, 0.695704949401872110321, 1.121604793003698466009, 1.109530385696320282621e+4),
        (0.2, -10.0, 0.211866739959333462346, 0.9772985646663992586578, 1.203692300801977492162, 0.2134846676242847454462),
        (1.0, -10.0, 0.7970992406638644654381, -0.6038483257682268989003, 2.711765475602396782915, 2.219116570457735794333),
        (3.7, -10.0, 0.7207128899005793647687, 0.6932336765702856177686, 2.488829181902294863325, 7.088015431563134379653),
        (-7.25, -10.0, -0.9105782091608971767119, -0.413336817863269220005, 3.048200575747381173362, -14.56328247317508919356),
        (10.0, -10.0, 0.6739273844749052691503, 0.7387975909914793518878, 2.354098807495528186794, 19.58906782107541348029),
        (100.0, -10.0, -0.4112597716390672833646, -0.9115181842571119158854, 1.640532230005304621868, 198.3441728668566962425),
        (1e4, -10.0, 0.230696284987512438216, 0.9730258085441312913914, 1.237823799686528715823, 1.986138154920428217338e+4),
    ];

    /// `(u, m1, sn, cn, dn, am)` with `m = 1 − m1` (exact in the reference).
    #[rustfmt::skip]
    const MPMATH_M1: &[(f64, f64, f64, f64, f64, f64)] = &[
        (0.5, 1e-12, 0.462117157260026981825, 0.8868188839700649336663, 0.8868188839701853372069, 0.4803810791337488700708),
        (5.0, 1e-12, 0.9999092042628448815328, 0.01347528220277228156829, 0.01347528223987051818955, 1.557320636744584980724),
        (20.0, 1e-12, 0.999999998161302596046, -6.064152706295527113426e-5, 6.06497716774223244701e-5, 1.570856968321996741642),
        (60.0, 1e-12, -0.668053640449914464404, 0.7441131187404347923227, 0.7441131187407346766113, 5.55159527814892047011),
        (300.0, 1e-12, -0.9993760008997976175145, 0.03532150655801238028538, 0.03532150657215040111604, 29.8804590643580829852),
        (1e4, 1e-12, 0.9924477489812158447612, -0.1226681113497618995887, 0.1226681113537766044847, 1032.136164558290620495),
        (0.5, 1e-16, 0.4621171572600097602247, 0.8868188839700739077614, 0.8868188839700739198018, 0.480381079133729450547),
        (5.0, 1e-16, 0.999909204262595156186, 0.01347528222130270407795, 0.01347528222130641390161, 1.557320636726052875578),
        (20.0, 1e-16, 0.9999999999999999981138, -1.94225769774525789988e-9, 1.01868721874994930716e-8, 1.570796328737154316977),
        (60.0, 1e-16, -0.9999999999999999812737, 6.119849288872129915227e-9, 1.172401617699791082947e-8, 4.712388986504539146566),
        (300.0, 1e-16, -0.999999999999995934245, 9.017488567600014048721e-8, 9.072766946571312926425e-8, 23.56194499209833496447),
        (1e4, 1e-16, 0.9999999999999980846449, 6.189273121801979326554e-8, 6.269537604661161530252e-8, 793.2521449695300614938),
        (0.5, 1e-20, 0.4621171572600097585025, 0.8868188839700739086588, 0.88681888397007390866, 0.4803810791337294486051),
        (5.0, 1e-20, 0.9999092042625951312135, 0.0134752822213045571202, 0.01347528222130455749118, 1.557320636726051022368),
        (20.0, 1e-20, 0.9999999999999999915058, 4.121700788382853400819e-9, 4.122913701371377876431e-9, 1.570796322673195830848),
        (60.0, 1e-20, -0.999999999607416418705, -2.802083443503938752898e-5, 2.802083443521782618353e-5, 4.712360959550251151467),
        (300.0, 1e-20, 0.9999985079604970299885, 0.001727448054141757588325, 0.001727448054141760482759, 20.4186247994203735343),
        (1e4, 1e-20, 0.9999999682696279140363, -2.519141583260275941433e-4, 2.519141583260474421729e-4, 642.4559495732737077366),
        (0.5, 1e-100, 0.4621171572600097585023, 0.8868188839700739086589, 0.8868188839700739086589, 0.4803810791337294486049),
        (5.0, 1e-100, 0.999909204262595131211, 0.01347528222130455730552, 0.01347528222130455730552, 1.557320636726051022182),
        (20.0, 1e-100, 0.9999999999999999915033, 4.122307244877115638419e-9, 4.122307244877115638419e-9, 1.570796322672589374354),
        (60.0, 1e-100, 1.0, 1.751302152539304067698e-26, 1.751302152539304067698e-26, FRAC_PI_2),
        (300.0, 1e-100, -1.0, -1.647424071171844377034e-29, 1.647424071171844377034e-29, 4.712388980384689857694),
        (1e4, 1e-100, 0.9999999999999999956714, -2.942319120218580456837e-9, 2.942319120218580456837e-9, 133.5176877805085317549),
        (0.5, 1e-300, 0.4621171572600097585023, 0.8868188839700739086589, 0.8868188839700739086589, 0.4803810791337294486049),
        (5.0, 1e-300, 0.999909204262595131211, 0.01347528222130455730552, 0.01347528222130455730552, 1.557320636726051022182),
        (20.0, 1e-300, 0.9999999999999999915033, 4.122307244877115638419e-9, 4.122307244877115638419e-9, 1.570796322672589374354),
        (60.0, 1e-300, 1.0, 1.751302152539304067698e-26, 1.751302152539304067698e-26, FRAC_PI_2),
        (300.0, 1e-300, 1.0, 1.029640044482402756231e-130, 1.029640044482402756231e-130, FRAC_PI_2),
        (1e4, 1e-300, 1.0, 1.636404708069329333475e-126, 1.636404708069329333475e-126, 45.55309347705200195771),
        (0.5, -1e-12, 0.4621171572599925351796, 0.8868188839700828836515, 0.8868188839699624801109, 0.480381079133710027139),
        (5.0, -1e-12, 0.9999092042623453808888, 0.01347528223983683304277, 0.01347528220273859642146, 1.557320636707517063641),
        (20.0, -1e-12, 0.9999999981608025960138, 6.064977167796809409036e-5, -6.064152706350112320066e-5, 1.570735677023181468836),
        (60.0, -1e-12, -0.668053640434076716246, 0.744113118754653685992, 0.7441131187543538017034, -0.731590029009381946961),
        (300.0, -1e-12, -0.9993760008991232642784, 0.03532150657709232635213, 0.03532150656295430552347, -1.535467471520757540056),
        (1e4, -1e-12, 0.9924477489104329090113, 0.1226681119224320443538, -0.1226681119184173394769, 1.447818472174326953805),
        (0.5, -1e-20, 0.4621171572600097585021, 0.886818883970073908659, 0.8868188839700739086578, 0.4803810791337294486047),
        (5.0, -1e-20, 0.9999092042625951312085, 0.01347528222130455749084, 0.01347528222130455711986, 1.557320636726051021997),
        (20.0, -1e-20, 0.9999999999999999915008, 4.122913701371377876019e-9, 4.121700788382853400406e-9, 1.57079632267198291786),
        (60.0, -1e-20, -0.9999999996074164187, 2.802083443521782617541e-5, -2.802083443503938752085e-5, -1.570768305960457734565),
        (300.0, -1e-20, 0.9999985079604970299835, 0.001727448054141760480272, 0.001727448054141757585837, 1.569068877881614100633),
        (1e4, -1e-20, 0.9999999682696279140313, 2.519141583260474542522e-4, -2.519141583260276062225e-4, 1.570544412633906128417),
    ];

    #[test]
    fn table_mpmath_parameter_small_u() {
        // |u| ≤ 10: a few ε absolute (in units of scale(u, m) ≈ ε·(1 + |u|·g)).
        let mut worst = 0.0_f64;
        let mut worst_abs = 0.0_f64;
        for &(u, m, sn, cn, dn, am) in MPMATH_M.iter().filter(|r| r.0.abs() <= 10.0) {
            let got = jacobi(u, m);
            worst = worst.max(check("table", got, (sn, cn, dn, am), u, m, 4.0));
            let g = 1.0_f64.max(m.abs().sqrt()).max((1.0 - m).abs().sqrt());
            worst_abs = worst_abs
                .max((got.sn - sn).abs())
                .max((got.cn - cn).abs())
                .max((got.dn - dn).abs() / g);
        }
        println!("worst {worst:.3} scale units; worst abs (dn / g) {worst_abs:e}");
    }

    #[test]
    fn table_mpmath_parameter_large_u() {
        // u = 100, 1e4: error ≤ 4·ε·g·(1 + |u| g), i.e. ≲ 1e-11 at u = 1e4, m ≤ 1.
        let mut worst = 0.0_f64;
        for &(u, m, sn, cn, dn, am) in MPMATH_M.iter().filter(|r| r.0.abs() > 10.0) {
            worst = worst.max(check("table", jacobi(u, m), (sn, cn, dn, am), u, m, 4.0));
        }
        println!("worst {worst:.3} scale units");
    }

    #[test]
    fn table_mpmath_complement_near_separatrix() {
        // m1 from 1e-12 down to 1e-300, and m1 < 0 (m slightly above 1).
        let mut worst = 0.0_f64;
        for &(u, m1, sn, cn, dn, am) in MPMATH_M1 {
            let got = jacobi_m1(u, m1);
            worst = worst.max(check("table m1", got, (sn, cn, dn, am), u, 1.0 - m1, 4.0));
        }
        println!("worst {worst:.3} scale units");
    }

    #[test]
    fn table_mpmath_relative_accuracy_near_separatrix() {
        // cn and dn are tiny near u ≈ K for m → 1 (down to 1e-139 in the table):
        // check their *relative* error against the condition number of the
        // function w.r.t. a relative perturbation of u,
        // κ_cn = |u sn dn / cn|, κ_dn = |m u sn cn / dn|, as c·ε·(1 + κ).
        let mut worst = 0.0_f64;
        for &(u, m1, sn, cn, dn, _am) in MPMATH_M1 {
            let got = jacobi_m1(u, m1);
            let m = 1.0 - m1;
            let k_cn = (u * sn * dn / cn).abs();
            let k_dn = (m * u * sn * cn / dn).abs();
            for (name, g, w, kappa) in [("cn", got.cn, cn, k_cn), ("dn", got.dn, dn, k_dn)] {
                let rel = (g - w).abs() / w.abs();
                let ratio = rel / (EPS * (1.0 + kappa));
                assert!(
                    ratio <= 8.0,
                    "{name}(u = {u} | m1 = {m1:e}): {g:e} vs {w:e}, rel {rel:e} = {ratio:.2} ε(1 + κ)"
                );
                worst = worst.max(ratio);
            }
        }
        println!("worst relative error {worst:.3} ε(1 + κ)");
    }

    #[test]
    fn table_mpmath_relative_to_condition_number() {
        // All of the m-table, relative error of sn, cn, dn against their
        // condition numbers κ_f = |u f′(u) / f(u)| (f′ from DLMF 22.13.1-22.13.3,
        // valid for every real m): c·ε·(1 + κ). Entries that underflow f64 are
        // skipped (cn(1e4 | 1) = 2e-4343).
        let mut worst = 0.0_f64;
        for &(u, m, sn, cn, dn, _am) in MPMATH_M {
            let got = jacobi(u, m);
            let cases = [
                ("sn", got.sn, sn, (u * cn * dn / sn).abs()),
                ("cn", got.cn, cn, (u * sn * dn / cn).abs()),
                ("dn", got.dn, dn, (m * u * sn * cn / dn).abs()),
            ];
            for (name, g, w, kappa) in cases {
                if w.abs() < 1e-300 {
                    continue;
                }
                let ratio = (g - w).abs() / w.abs() / (EPS * (1.0 + kappa));
                assert!(
                    ratio <= 8.0,
                    "{name}(u = {u} | m = {m}): {g:e} vs {w:e}: {ratio:.2} ε(1 + κ)"
                );
                worst = worst.max(ratio);
            }
        }
        println!("worst relative error {worst:.3} ε(1 + κ)");
    }

    #[test]
    fn table_burkardt_mathematica() {
        // John Burkardt's test values, "In Mathematica, the function can be
        // evaluated by JacobiSN[u, m]" (resp. JacobiCN, JacobiDN), 16 digits:
        // repository tnakaicode/jburkardt-cpp, file
        // elliptic_integral/elliptic_integral.cpp (commit e0cb229f74864814c4a0a6eb7ef67a51b048aef7),
        // functions jacobi_sn_values, jacobi_cn_values, jacobi_dn_values.
        // (u, m, sn, cn, dn)
        #[rustfmt::skip]
        const T: [(f64, f64, f64, f64, f64); 20] = [
            (0.1, 0.0, 0.9983341664682815E-01, 0.9950041652780258E+00, 1.0),
            (0.2, 0.0, 0.1986693307950612E+00, 0.9800665778412416E+00, 1.0),
            (0.5, 0.0, 0.4794255386042030E+00, 0.8775825618903727E+00, 1.0),
            (1.0, 0.0, 0.8414709848078965E+00, 0.5403023058681397E+00, 1.0),
            (2.0, 0.0, 0.9092974268256817E+00, -0.4161468365471424E+00, 1.0),
            (0.1, 0.5, 0.9975068547462484E-01, 0.9950124626090582E+00, 0.9975093485144243E+00),
            (0.2, 0.5, 0.1980217429819704E+00, 0.9801976276784098E+00, 0.9901483195224800E+00),
            (0.5, 0.5, 0.4707504736556573E+00, 0.8822663948904403E+00, 0.9429724257773857E+00),
            (1.0, 0.5, 0.8030018248956439E+00, 0.5959765676721407E+00, 0.8231610016315963E+00),
            (2.0, 0.5, 0.9946623253580177E+00, -0.1031836155277618E+00, 0.7108610477840873E+00),
            (0.1, 1.0, 0.9966799462495582E-01, 0.9950207489532265E+00, 0.9950207489532265E+00),
            (0.2, 1.0, 0.1973753202249040E+00, 0.9803279976447253E+00, 0.9803279976447253E+00),
            (0.5, 1.0, 0.4621171572600098E+00, 0.8868188839700739E+00, 0.8868188839700739E+00),
            (1.0, 1.0, 0.7615941559557649E+00, 0.6480542736638854E+00, 0.6480542736638854E+00),
            (2.0, 1.0, 0.9640275800758169E+00, 0.2658022288340797E+00, 0.2658022288340797E+00),
            (4.0, 1.0, 0.9993292997390670E+00, 0.3661899347368653E-01, 0.3661899347368653E-01),
            (-0.2, 1.0, -0.1973753202249040E+00, 0.9803279976447253E+00, 0.9803279976447253E+00),
            (-0.5, 1.0, -0.4621171572600098E+00, 0.8868188839700739E+00, 0.8868188839700739E+00),
            (-1.0, 1.0, -0.7615941559557649E+00, 0.6480542736638854E+00, 0.6480542736638854E+00),
            (-2.0, 1.0, -0.9640275800758169E+00, 0.2658022288340797E+00, 0.2658022288340797E+00),
        ];
        for (u, m, sn, cn, dn) in T {
            let j = jacobi(u, m);
            // 16 printed digits: the references themselves carry up to 5e-17.
            let tol = 3.0 * EPS;
            assert!((j.sn - sn).abs() <= tol, "sn({u}|{m}) = {} vs {sn}", j.sn);
            assert!((j.cn - cn).abs() <= tol, "cn({u}|{m}) = {} vs {cn}", j.cn);
            assert!((j.dn - dn).abs() <= tol, "dn({u}|{m}) = {} vs {dn}", j.dn);
        }
    }

    #[test]
    fn table_ellipk() {
        // K(0) = π/2 (DLMF 19.6.1); K(1/2) = Γ(1/4)²/(4√π) = 1.85407 46773 01372
        // (A&S Table 17.1, α = 45°); the rest from mpmath 1.3.0 at 340 digits:
        //   from mpmath import mp, mpf, ellipk, sqrt; mp.dps = 340
        //   print(mp.nstr(ellipk(mpf(m)), 22))            # (m, K(m))
        //   print(mp.nstr(ellipk(1 - mpf(m1)), 22))       # (m1, K)
        //   print(mp.nstr(ellipk(1/mpf(m))/sqrt(mpf(m)), 22))  # m > 1
        assert_eq!(ellipk(0.0), FRAC_PI_2);
        assert!((ellipk(0.5) - 1.854074677301372).abs() <= 2.0 * EPS);
        #[rustfmt::skip]
        let by_m: [(f64, f64); 8] = [
            (0.1, 1.612441348720219400684),
            (0.5, 1.854074677301371918434),
            (0.9, 2.578092113348173292683),
            (0.99, 3.695637362989874238638),
            (1.0 - 1e-8, 10.59663475457528080317),
            (-0.5, 1.415737208425956198892),
            (-10.0, 0.7908718902387384751989),
            (-1e4, 0.05991339767278711680746),
        ];
        for (m, k) in by_m {
            let rel = (ellipk(m) - k).abs() / k;
            assert!(
                rel <= 2.0 * EPS,
                "K({m}) = {} vs {k}: rel {rel:e}",
                ellipk(m)
            );
            assert_eq!(real_quarter_period(m), ellipk(m));
        }
        #[rustfmt::skip]
        let by_m1: [(f64, f64); 5] = [
            (1e-12, 15.20180491908771518423),
            (1e-16, 19.8069751050722565716),
            (1e-100, 116.5155490108221748097),
            (1e-300, 346.774058310226743209),
            (5e-324, 373.6063303218105217759),
        ];
        for (m1, k) in by_m1 {
            let rel = (ellipk_m1(m1) - k).abs() / k;
            assert!(
                rel <= 2.0 * EPS,
                "K(1 - {m1:e}) = {} vs {k}: rel {rel:e}",
                ellipk_m1(m1)
            );
        }
        #[rustfmt::skip]
        let above: [(f64, f64); 3] = [
            (1.5, 1.656638170236594166448),
            (4.0, 0.8428751774062980214356),
            (1e3, 0.04968536655442471582386),
        ];
        for (m, k) in above {
            let rel = (real_quarter_period(m) - k).abs() / k;
            assert!(
                rel <= 2.0 * EPS,
                "K({m}) = {} vs {k}",
                real_quarter_period(m)
            );
            assert!(ellipk(m).is_nan());
        }
        let k = 15.20180491908061428177; // m1 = -1e-12, same script
        assert!((real_quarter_period_m1(-1e-12) - k).abs() <= 2.0 * EPS * k);
        assert_eq!(ellipk(1.0), f64::INFINITY);
        assert_eq!(ellipk_m1(0.0), f64::INFINITY);
        assert!(ellipk_m1(-1e-3).is_nan() && ellipk(f64::NAN).is_nan());
    }

    #[test]
    fn identity_ellipk_matches_ellip_crate() {
        // ellip::ellipk (Boost-derived) over a grid of m in [-5, 1).
        let mut worst = 0.0_f64;
        for i in 0..=2000 {
            let m = -5.0 + 6.0 * f64::from(i) / 2000.0;
            if m >= 1.0 {
                break;
            }
            let reference = ellip::ellipk(m).expect("m < 1");
            let rel = (ellipk(m) - reference).abs() / reference;
            worst = worst.max(rel);
            assert!(rel <= 2e-15, "K({m}) = {} vs ellip {reference}", ellipk(m));
        }
        for e in 1..=16 {
            let m = 1.0 - 10f64.powi(-e);
            let reference = ellip::ellipk(m).expect("m < 1");
            let rel = (ellipk(m) - reference).abs() / reference;
            worst = worst.max(rel);
            assert!(rel <= 2e-15, "K({m}) = {} vs ellip {reference}", ellipk(m));
        }
        println!("worst relative difference {worst:e}");
    }

    #[test]
    fn analytic_ellipk_near_one_asymptotic() {
        // DLMF 19.12.1: K = Σ ((1/2)_n/n!)² m1ⁿ (ln(1/k′) + d(n)),
        // d(n) = ψ(1+n) − ψ(1/2+n): d(0) = ln 4, d(1) = ln 4 − 1, d(2) = ln 4 − 7/6.
        // Three terms leave O(m1³ ln) < 1e-17 for m1 ≤ 1e-6.
        for m1 in [
            1e-6_f64, 1e-8, 1e-10, 1e-12, 1e-16, 1e-20, 1e-50, 1e-100, 1e-200, 1e-300, 1e-320,
        ] {
            let l = (4.0 / m1.sqrt()).ln();
            let asym = l + 0.25 * m1 * (l - 1.0) + (9.0 / 64.0) * m1 * m1 * (l - 7.0 / 6.0);
            let k = ellipk_m1(m1);
            assert!(
                (k - asym).abs() <= 2.0 * EPS * k,
                "m1 = {m1:e}: {k} vs {asym}"
            );
        }
    }

    /// A grid of parameters covering all regimes.
    const GRID_M: [f64; 17] = [
        0.0,
        1e-300,
        1e-10,
        0.1,
        0.5,
        0.9,
        0.99,
        0.999_999,
        1.0 - 1e-12,
        1.0,
        1.0 + 1e-12,
        1.5,
        4.0,
        1e3,
        -0.5,
        -10.0,
        -1e3,
    ];

    /// A grid of arguments.
    fn grid_u() -> impl Iterator<Item = f64> {
        (-200..=200).map(|i| 0.0537 * f64::from(i) + 0.001 * f64::from(i % 7))
    }

    #[test]
    fn identity_pythagorean() {
        // sn² + cn² = 1, dn² + m sn² = 1 (DLMF 22.6.1).
        let mut worst = 0.0_f64;
        for m in GRID_M {
            for u in grid_u() {
                let j = jacobi(u, m);
                let e1 = (j.sn * j.sn + j.cn * j.cn - 1.0).abs();
                let e2 = (j.dn * j.dn + m * j.sn * j.sn - 1.0).abs() / m.abs().max(1.0);
                worst = worst.max(e1).max(e2);
                assert!(
                    e1 <= 4.0 * EPS && e2 <= 6.0 * EPS,
                    "u = {u}, m = {m}: {j:?} {e1:e} {e2:e}"
                );
                // and am is the angle of (cn, sn)
                let ea = (j.am.sin() - j.sn).abs().max((j.am.cos() - j.cn).abs());
                assert!(
                    ea <= 4.0 * EPS * (1.0 + j.am.abs()),
                    "am: u = {u}, m = {m}: {j:?} {ea:e}"
                );
            }
        }
        println!("worst {worst:e}");
    }

    #[test]
    fn identity_addition_theorem() {
        // DLMF 22.8.1-22.8.3.
        for m in GRID_M {
            for (u, v) in [
                (0.3, 0.45),
                (1.1, -2.7),
                (5.2, 3.3),
                (-7.9, 12.4),
                (0.05, 30.0),
            ] {
                let (a, b, s) = (jacobi(u, m), jacobi(v, m), jacobi(u + v, m));
                let den = 1.0 - m * a.sn * a.sn * b.sn * b.sn;
                let sn = (a.sn * b.cn * b.dn + b.sn * a.cn * a.dn) / den;
                let cn = (a.cn * b.cn - a.sn * a.dn * b.sn * b.dn) / den;
                let dn = (a.dn * b.dn - m * a.sn * a.cn * b.sn * b.cn) / den;
                let t = 64.0 * scale(u.abs() + v.abs(), m) / den.abs().min(1.0);
                assert!((s.sn - sn).abs() <= t, "sn, m = {m}, u = {u}, v = {v}");
                assert!((s.cn - cn).abs() <= t, "cn, m = {m}, u = {u}, v = {v}");
                assert!((s.dn - dn).abs() <= t, "dn, m = {m}, u = {u}, v = {v}");
            }
        }
    }

    #[test]
    fn identity_derivatives_by_central_differences() {
        // d sn/du = cn dn, d cn/du = −sn dn, d dn/du = −m sn cn (DLMF
        // 22.13.1-22.13.3), d am/du = dn (from u = ∫₀^am dθ/√(1 − m sin²θ); for
        // m > 1, am = asin sn gives cn dn/cn = dn as well). Fourth-order central
        // differences with the step scaled to the frequency s = √max(1, |m|):
        // h = 1e-3/s, truncation ~ (h s)⁴ s/30, rounding ~ ε s²/(h s).
        for m in GRID_M {
            let p = JacobiParam::new(m);
            let s = m.abs().max(1.0).sqrt();
            let h = 1e-3 / s;
            let t = 1e-10 * s * s;
            for u in grid_u().step_by(7) {
                let f = |x: f64| p.eval(x);
                let (a, b, c, d) = (f(u - 2.0 * h), f(u - h), f(u + h), f(u + 2.0 * h));
                let diff = |g: fn(&Jacobi) -> f64| {
                    (g(&a) - 8.0 * g(&b) + 8.0 * g(&c) - g(&d)) / (12.0 * h)
                };
                let j = p.eval(u);
                let pairs = [
                    ("sn", diff(|j| j.sn), j.cn * j.dn),
                    ("cn", diff(|j| j.cn), -j.sn * j.dn),
                    ("dn", diff(|j| j.dn), -m * j.sn * j.cn),
                    ("am", diff(|j| j.am), j.dn),
                ];
                for (name, num, exact) in pairs {
                    assert!(
                        (num - exact).abs() <= t,
                        "d{name}/du, m = {m}, u = {u}: {num} vs {exact}"
                    );
                }
            }
        }
    }

    #[test]
    fn identity_periodicity() {
        // sn, cn: period 4K, dn: 2K, am(u + 2K) = am(u) + π for m < 1
        // (DLMF §22.4, Table 22.4.3); for m > 1 sn, dn have period 4K̃ and cn 2K̃
        // with K̃ = real_quarter_period(m) (through DLMF 22.17.2-22.17.4).
        for m in GRID_M {
            let p = JacobiParam::new(m);
            let k = p.quarter_period();
            if !k.is_finite() {
                continue;
            }
            for u in grid_u().step_by(5) {
                let a = p.eval(u);
                let b = p.eval(u + 4.0 * k);
                let c = p.eval(u + 2.0 * k);
                let t = 8.0 * scale(u.abs() + 4.0 * k, m);
                assert!(
                    (a.sn - b.sn).abs() <= t && (a.cn - b.cn).abs() <= t,
                    "m = {m}, u = {u}"
                );
                assert!((a.dn - b.dn).abs() <= t, "m = {m}, u = {u}");
                assert!(
                    (a.sn + c.sn).abs() <= t,
                    "sn(u + 2K) = -sn(u), m = {m}, u = {u}"
                );
                if m <= 1.0 {
                    assert!((a.cn + c.cn).abs() <= t && (a.dn - c.dn).abs() <= t);
                    let ta = t + 4.0 * EPS * c.am.abs();
                    assert!((c.am - a.am - PI).abs() <= ta, "am, m = {m}, u = {u}");
                } else {
                    assert!((a.cn - c.cn).abs() <= t && (a.dn + c.dn).abs() <= t);
                    assert!((c.am + a.am).abs() <= t, "am(u + 2K) = -am(u), m = {m}");
                }
            }
        }
    }

    #[test]
    fn analytic_quarter_and_half_period() {
        // sn(K) = 1, cn(K) = 0, dn(K) = √(1 − m) (DLMF Table 22.5.1) and
        // sn(K/2) = 1/√(1 + k′), cn(K/2) = √(k′/(1 + k′)), dn(K/2) = √k′
        // (DLMF Table 22.5.2): checked with *relative* error, which probes the
        // accuracy of the tiny cn, dn near the separatrix.
        let mut worst = 0.0_f64;
        for m1 in [
            1.0 - 1e-10,
            0.9,
            0.5,
            0.1,
            1e-3,
            1e-8,
            1e-12,
            1e-16,
            1e-40,
            1e-100,
            1e-300,
        ] {
            let p = JacobiParam::from_m1(m1);
            let k = p.quarter_period();
            let kp = m1.sqrt();
            let q = p.eval(k);
            assert_eq!(q.sn, 1.0);
            assert!(
                q.cn.abs() <= kp * 2.0 * EPS * k,
                "cn(K), m1 = {m1:e}: {}",
                q.cn
            );
            assert!((q.dn - kp).abs() <= 2.0 * EPS * kp, "dn(K), m1 = {m1:e}");
            assert!((q.am - FRAC_PI_2).abs() <= 2.0 * EPS);
            let h = p.eval(0.5 * k);
            let rel = |a: f64, b: f64| (a - b).abs() / b;
            assert!(
                rel(h.sn, 1.0 / (1.0 + kp).sqrt()) <= 3.0 * EPS,
                "m1 = {m1:e}"
            );
            // relative condition of cn, dn at u = K/2 w.r.t. u is ≈ u for m → 1
            let tol = 2.0 * EPS * (1.0 + 0.5 * k);
            let (ec, ed) = (rel(h.cn, (kp / (1.0 + kp)).sqrt()), rel(h.dn, kp.sqrt()));
            assert!(ec <= tol && ed <= tol, "m1 = {m1:e}: {h:?}");
            worst = worst.max(ec.max(ed) / (EPS * (1.0 + 0.5 * k)));
            // and by symmetry at 3K and −K
            let t = p.eval(3.0 * k);
            assert!((t.sn + 1.0).abs() <= 2.0 * EPS && t.cn.abs() <= 8.0 * EPS * k * kp);
            assert!((t.am - 3.0 * FRAC_PI_2).abs() <= 8.0 * EPS);
            let n = p.eval(-k);
            assert!((n.sn + 1.0).abs() <= 2.0 * EPS && (n.dn - kp).abs() <= 2.0 * EPS * kp);
        }
        println!("worst relative error of cn, dn at K/2: {worst:.2} ε(1 + K/2)");
    }

    #[test]
    fn analytic_reciprocal_parameter_quarter_period() {
        // For m > 1: dn(u|m) = cn(√m u|1/m) vanishes at K̃ = K(1/m)/√m, where
        // sn = 1/√m (the libration amplitude) and cn = √(1 − 1/m).
        for m in [1.0 + 1e-12, 1.0 + 1e-6, 1.5, 2.0, 4.0, 1e3, 1e8] {
            let p = JacobiParam::new(m);
            let k = p.quarter_period();
            let j = p.eval(k);
            assert!((j.sn - 1.0 / m.sqrt()).abs() <= 4.0 * EPS, "m = {m}: {j:?}");
            assert!(
                (j.cn - ((m - 1.0) / m).sqrt()).abs() <= 4.0 * EPS,
                "m = {m}: {j:?}"
            );
            assert!(
                j.dn.abs() <= 4.0 * EPS * m.sqrt() * (1.0 + k * m.sqrt()),
                "m = {m}: {j:?}"
            );
            assert!(
                (j.am - (1.0 / (m - 1.0).sqrt()).atan()).abs() <= 4.0 * EPS,
                "m = {m}: {j:?}"
            );
            // sign change of dn at K̃
            let eps_u = 1e-6 * k;
            assert!(p.eval(k - eps_u).dn > 0.0 && p.eval(k + eps_u).dn < 0.0);
        }
        // m1 < 0 matches m > 1 given directly, where 1 − m1 is exact
        for m in [1.25, 1.5, 2.0] {
            for u in grid_u().step_by(13) {
                assert_eq!(jacobi(u, m), jacobi_m1(u, 1.0 - m));
            }
        }
    }

    #[test]
    fn analytic_limit_m_zero() {
        // m = 0: sin, cos, 1, u (DLMF §22.5(ii)), exactly; m = 1e-300 within rounding.
        for u in grid_u().chain([100.0, 1e4, -123.456]) {
            let j = jacobi(u, 0.0);
            assert_eq!(
                j,
                Jacobi {
                    sn: u.sin(),
                    cn: u.cos(),
                    dn: 1.0,
                    am: u
                }
            );
            let t = jacobi(u, 1e-300);
            let s = scale(u, 0.0) * 2.0;
            assert!(
                (t.sn - u.sin()).abs() <= s && (t.cn - u.cos()).abs() <= s,
                "u = {u}"
            );
            assert!(t.dn == 1.0 && (t.am - u).abs() <= s + EPS * u.abs());
        }
        // small m: first-order series DLMF 22.10.1-22.10.3 (error O(m²))
        let m = 1e-6;
        for u in [0.3_f64, 1.0, 1.4] {
            let (s, c) = u.sin_cos();
            let t = 0.25 * m * (u - s * c);
            let j = jacobi(u, m);
            assert!((j.sn - (s - t * c)).abs() <= 1e-12 && (j.cn - (c + t * s)).abs() <= 1e-12);
            assert!((j.dn - (1.0 - 0.5 * m * s * s)).abs() <= 1e-12);
        }
    }

    #[test]
    fn analytic_limit_m_one() {
        // m = 1: tanh, sech, sech, gd = 2 atan(tanh(u/2)) (DLMF §22.5(ii), §22.16(i), §4.23(viii)).
        let mut worst = 0.0_f64;
        for u in grid_u().chain([30.0, -50.0, 100.0, 800.0, 1e4]) {
            let j = jacobi(u, 1.0);
            let sech = 1.0 / u.cosh();
            assert_eq!(
                j,
                Jacobi {
                    sn: u.tanh(),
                    cn: sech,
                    dn: sech,
                    am: 2.0 * (u / 2.0).tanh().atan()
                }
            );
            // m1 → 0: approaches the limit, with cn, dn relatively accurate while
            // u < K/2 (there cn ≈ sech u (1 + O(m1 e^{2u})), DLMF 22.10.4-22.10.6).
            let m1 = 1e-300;
            let t = jacobi_m1(u, m1);
            if u.abs() <= 100.0 {
                assert!((t.sn - u.tanh()).abs() <= 2.0 * EPS, "u = {u}");
                // relative error ≲ ε·(1 + |u|): the relative condition of sech u
                let tol = 4.0 * EPS * (1.0 + u.abs()) * sech;
                assert!((t.cn - sech).abs() <= tol, "u = {u}: {} vs {sech}", t.cn);
                assert!((t.dn - sech).abs() <= tol, "u = {u}");
                let e = (t.cn - sech).abs().max((t.dn - sech).abs());
                worst = worst.max(e / (EPS * (1.0 + u.abs()) * sech));
                assert!((t.am - j.am).abs() <= 4.0 * EPS, "u = {u}");
            }
        }
        // next order, DLMF 22.10.4-22.10.6, for small m1 and moderate u
        let m1 = 1e-9;
        for u in [0.5, 2.0, 4.0] {
            let (th, sech) = (f64::tanh(u), 1.0 / f64::cosh(u));
            let sc = u.sinh() * u.cosh();
            let j = jacobi_m1(u, m1);
            let sn = th - 0.25 * m1 * (u - sc) * sech * sech;
            let cn = sech + 0.25 * m1 * (u - sc) * th * sech;
            let dn = sech + 0.25 * m1 * (u + sc) * th * sech;
            assert!(
                (j.sn - sn).abs() <= 1e-15 && (j.cn - cn).abs() <= 1e-15,
                "u = {u}"
            );
            assert!((j.dn - dn).abs() <= 1e-15, "u = {u}");
        }
        println!("worst relative error of cn, dn at m1 = 1e-300: {worst:.2} ε(1 + |u|)");
    }

    #[test]
    fn identity_m1_interface_matches_m_interface() {
        // For m in [1/2, 1], 1 − m and 1 − (1 − m) are exact: identical results.
        for m in [0.5, 0.75, 0.9, 0.99, 1.0 - 1e-12, 1.0] {
            for u in grid_u().step_by(3) {
                assert_eq!(jacobi(u, m), jacobi_m1(u, 1.0 - m));
            }
            assert_eq!(ellipk(m), ellipk_m1(1.0 - m));
        }
    }

    #[test]
    fn identity_negative_parameter() {
        // DLMF 22.17.5-22.17.8 backwards: for μ ∈ (0, 1),
        // sd(w|μ) = √(1 + ν) sn(w/√(1+ν)| −ν) with ν = μ/(1 − μ).
        for mu in [0.1, 0.5, 0.9] {
            let nu: f64 = mu / (1.0 - mu);
            let s = (1.0 + nu).sqrt();
            for w in grid_u().step_by(11) {
                let a = jacobi(w, mu);
                let b = jacobi(w / s, -nu);
                assert!(
                    (a.sn / a.dn - s * b.sn).abs() <= 16.0 * scale(w, mu) * s,
                    "μ = {mu}, w = {w}"
                );
                assert!(
                    (a.cn / a.dn - b.cn).abs() <= 16.0 * scale(w, mu) * s,
                    "μ = {mu}, w = {w}"
                );
                assert!(
                    (1.0 / a.dn - b.dn).abs() <= 16.0 * scale(w, mu) * s,
                    "μ = {mu}, w = {w}"
                );
            }
        }
    }

    #[test]
    fn analytic_never_nan() {
        let ms = [
            0.0,
            -0.0,
            5e-324,
            1e-300,
            1e-10,
            0.5,
            1.0 - EPS,
            1.0,
            1.0 + EPS,
            2.0,
            1e10,
            1e300,
            -1e-300,
            -0.5,
            -1e10,
            -1e300,
        ];
        let us = [
            0.0,
            -0.0,
            1e-300,
            0.5,
            1e4,
            -1e4,
            1e10,
            1e15,
            1e100,
            1e300,
            -f64::MAX,
        ];
        for m in ms {
            for u in us {
                let j = jacobi(u, m);
                // √m |u| may overflow for the most extreme (m, u) pairs only
                let big = u.abs() * m.abs().max(1.0).sqrt() > 1e300;
                if !big {
                    assert!(
                        j.sn.is_finite() && j.cn.is_finite() && j.dn.is_finite(),
                        "{u:e} {m:e} {j:?}"
                    );
                    assert!(j.am.is_finite(), "{u:e} {m:e} {j:?}");
                    assert!(j.sn.abs() <= 1.0 && j.cn.abs() <= 1.0, "{u:e} {m:e} {j:?}");
                }
            }
        }
        for m1 in [5e-324, 1e-300, 1e-17, -5e-324, -1e-300] {
            for u in us {
                let j = jacobi_m1(u, m1);
                assert!(!j.sn.is_nan() && !j.cn.is_nan() && !j.dn.is_nan() && !j.am.is_nan());
            }
        }
        assert!(jacobi(f64::INFINITY, 0.5).sn.is_nan());
        assert!(jacobi(1.0, f64::NAN).sn.is_nan());
        assert!(jacobi(1.0, f64::INFINITY).dn.is_nan());
    }

    #[test]
    fn identity_levels_fit_fixed_array() {
        for m1 in [5e-324, 1e-300, 1e-100, 1e-16, 0.5, 1.0 - 1e-10] {
            let c = JacobiParam::from_m1(m1).chain;
            assert!(
                c.levels <= 11 && c.m_bottom < M_BOTTOM,
                "m1 = {m1:e}: {}",
                c.levels
            );
        }
    }
}

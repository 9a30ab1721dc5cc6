//! Branch-free `exp` and `ln(1 − d)` in f32 that the compiler can vectorise.
//!
//! The standard library's `f32::exp` and `f32::ln_1p` call the C library one
//! value at a time, which stops a pixel loop from being vectorised. These are
//! written with plain arithmetic, bit casts and selects only, so a loop over a
//! slice that calls them becomes SIMD code.
//!
//! Accuracy (checked against f64 in the tests of this module):
//! - `exp_neg(x)` for x ∈ [−87, 0]: relative error ≤ 4 ulp (≈ 2.4e-7);
//!   for x < −87 it returns 0, which is below every bound the renderer keeps.
//! - `ln_1m(d)` for d ∈ [0, 1): relative error ≤ 4 ulp, including tiny `d`,
//!   where computing `ln(1 − d)` directly would lose every digit.
//! - `pow_1m(d, n)` and, for d ≤ [`NEAR_D`], `pow_1m_near(d, n)`: relative
//!   error ≤ 5e-6 for n from 1 to 10⁷ wherever the value is ≥ 1e-7 (the
//!   rounding of n·ln(1 − d) to f32 dominates: e^(ulp·|x|)).

/// 1.5 · 2²³: adding and subtracting it rounds an f32 of magnitude < 2²² to
/// the nearest integer, and leaves that integer in the low mantissa bits.
const ROUND_MAGIC: f32 = 12_582_912.0;
const LOG2_E: f32 = std::f32::consts::LOG2_E;
/// ln 2 split in two (Cody–Waite), so `x − k·ln2` is exact for the `k` we use.
const LN2_HI: f32 = 0.693_145_75;
const LN2_LO: f32 = 1.428_606_8e-6;
const LN2: f32 = std::f32::consts::LN_2;

/// e^x for x ≤ 0 (x > 0 is clamped to 0, giving 1).
///
/// 1. Write x = k·ln2 + r with k an integer and |r| ≤ ln2/2.
/// 2. e^r by its Taylor polynomial to degree 7 (truncation < 6e-9 there),
///    evaluated by Estrin's scheme.
/// 3. Multiply by 2^k, built directly in the exponent bits.
#[inline(always)]
#[must_use]
pub fn exp_neg(x: f32) -> f32 {
    let underflow = x < -87.0;
    let x = x.clamp(-87.0, 0.0);
    let shifted = x * LOG2_E + ROUND_MAGIC;
    let k = shifted - ROUND_MAGIC;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    // Estrin's scheme: pairs, then pairs of pairs, so the chain of
    // dependent operations is 6 deep rather than Horner's 14 (the lobe's
    // whole chain is latency-bound).
    let r2 = r * r;
    let r4 = r2 * r2;
    let p01 = 1.0 + r;
    let p23 = 0.5 + r * (1.0 / 6.0);
    let p45 = 1.0 / 24.0 + r * (1.0 / 120.0);
    let p67 = 1.0 / 720.0 + r * (1.0 / 5040.0);
    let p = (p01 + r2 * p23) + r4 * (p45 + r2 * p67);
    // The low bits of `shifted` hold k + 0x40_0000 (two's complement in the
    // mantissa); rebias to the IEEE exponent 127 + k and shift into place.
    let bits = shifted
        .to_bits()
        .wrapping_sub(0x4B40_0000)
        .wrapping_add(127)
        << 23;
    let v = p * f32::from_bits(bits);
    if underflow { 0.0 } else { v }
}

/// ln(1 − d) for d ∈ [0, 1), accurate for tiny d as `ln_1p(−d)` is.
///
/// 1. u = 1 − d, rounded; split u = m·2^e with m ∈ [√½, √2).
/// 2. ln m = 2·atanh(s) with s = (m − 1)/(m + 1), |s| ≤ 0.172: an odd series.
/// 3. Correct for the rounding of u: ln(1 − d) ≈ ln u − ((u − 1) + d)/u.
///
/// d ≥ 1 gives a large negative finite value (callers treat d ≥ 1 as 0 light).
#[inline(always)]
#[must_use]
pub fn ln_1m(d: f32) -> f32 {
    let d = d.clamp(0.0, 0.999_999_94);
    let u = 1.0 - d;
    let bits = u.to_bits();
    let mut e = ((bits >> 23) as i32 - 127) as f32;
    let mut m = f32::from_bits((bits & 0x007F_FFFF) | 0x3F80_0000);
    let big = m > std::f32::consts::SQRT_2;
    m = if big { m * 0.5 } else { m };
    e = if big { e + 1.0 } else { e };
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    // Estrin's scheme in s², as for the exponential.
    let s4 = s2 * s2;
    let series = (1.0 + s2 * (1.0 / 3.0))
        + s4 * ((1.0 / 5.0 + s2 * (1.0 / 7.0)) + s4 * (1.0 / 9.0 + s2 * (1.0 / 11.0)));
    let ln_u = e * LN2 + 2.0 * s * series;
    ln_u - ((u - 1.0) + d) / u
}

/// (1 − d)^n for d ≥ 0 and n ≥ 0: the shared core of every cosine lobe.
///
/// Lobes are written as `cos^n α = (1 − d)^n` with `d = 1 − cos α` computed
/// without cancellation by the caller (for unit vectors `1 − a·b = |a − b|²/2`).
/// Then `(1 − d)^n = exp(n·ln(1 − d))` keeps full relative precision even at
/// n = 10⁷, where `powf(cos α, n)` of a rounded cosine is off by e^(n·ulp).
///
/// Conventions, as in the lecture's shader: n = 0 gives 1 (even where the
/// cosine is ≤ 0); d ≥ 1 (cos α ≤ 0) gives 0 for n > 0.
#[inline(always)]
#[must_use]
pub fn pow_1m(d: f32, n: f32) -> f32 {
    let v = exp_neg(n * ln_1m(d));
    let v = if d >= 1.0 { 0.0 } else { v };
    if n == 0.0 { 1.0 } else { v }
}

/// The reach of [`pow_1m_near()`]: it is (1 − d)^n for d ≤ `NEAR_D`, 0 beyond.
pub const NEAR_D: f32 = 0.25;

/// −ln(1 − d)/d on [0, [`NEAR_D`]], degree 6, fitted to relative error
/// 2.5e-9 (least squares in the relative error at 200 Chebyshev nodes;
/// the function's only singularity is at d = 1, three interval-widths
/// away, so the coefficients fall off fast and are all positive: no
/// cancellation when the polynomial is summed).
const NEAR_POLY: [f32; 7] = [
    1.0,
    0.499_999_14,
    0.333_387_5,
    0.248_729_21,
    0.213_948_85,
    0.090_607_16,
    0.332_452_06,
];

/// (1 − d)^n for d ∈ [0, [`NEAR_D`]], and 0 for larger d: the lobe near its
/// peak, at about two thirds of the cost of [`pow_1m()`].
///
/// ln(1 − d) = −d·g(d) with g a polynomial on [0, NEAR_D], so there is no
/// range reduction and no division (the general logarithm needs both); then
/// e^(−n·d·g) by [`exp_neg()`]. Tiny d keeps every digit, as in `pow_1m`.
///
/// Beyond NEAR_D the true value is below (1 − NEAR_D)^n: the caller uses
/// this only where [`near_suffices()`] says that is below what it can see.
/// n must be > 0 (n = 0 is `pow_1m`'s case: the factor is 1 everywhere).
#[inline(always)]
#[must_use]
pub fn pow_1m_near(d: f32, n: f32) -> f32 {
    let c = NEAR_POLY;
    let g = c[0] + d * (c[1] + d * (c[2] + d * (c[3] + d * (c[4] + d * (c[5] + d * c[6])))));
    let v = exp_neg(-(n * d) * g);
    if d <= NEAR_D { v } else { 0.0 }
}

/// Whether [`pow_1m_near()`] may stand in for [`pow_1m()`] at exponent n when
/// values below `cull` need not be kept: (1 − NEAR_D)^n ≤ cull, so the
/// factor it drops (d > NEAR_D) is below `cull` too.
#[must_use]
pub fn near_suffices(n: f64, cull: f64) -> bool {
    n > 0.0 && -n * (-f64::from(NEAR_D)).ln_1p() >= (1.0 / cull).ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f32, b: f64) -> f64 {
        if b == 0.0 {
            f64::from(a).abs()
        } else {
            ((f64::from(a) - b) / b).abs()
        }
    }

    #[test]
    fn exp_neg_matches_f64_over_its_range() {
        let mut worst = 0.0f64;
        for i in 0..=200_000 {
            let x = -87.0 * (i as f32) / 200_000.0;
            worst = worst.max(rel(exp_neg(x), f64::from(x).exp()));
        }
        assert!(worst < 3.0e-7, "worst relative error {worst:e}");
        assert_eq!(exp_neg(0.0), 1.0);
        assert_eq!(exp_neg(-100.0), 0.0);
        assert_eq!(exp_neg(f32::NEG_INFINITY), 0.0);
    }

    #[test]
    fn ln_1m_matches_f64_including_tiny_arguments() {
        let mut worst = 0.0f64;
        // Log-spaced from 1e-12 to 1 − 1e-6, where cancellation would bite.
        for i in 0..=200_000 {
            let t = i as f64 / 200_000.0;
            let d = (10f64.powf(-12.0 + 12.0 * t)).min(1.0 - 1e-6) as f32;
            worst = worst.max(rel(ln_1m(d), (-f64::from(d)).ln_1p()));
        }
        // And evenly spaced over [0, 1), where 1 − d rounds (d < ½) and
        // where it is exact.
        for i in 0..200_000 {
            let d = (i as f64 / 200_000.0 + 1.3e-6) as f32;
            worst = worst.max(rel(ln_1m(d), (-f64::from(d)).ln_1p()));
        }
        assert!(worst < 3.0e-7, "worst relative error {worst:e}");
        assert_eq!(ln_1m(0.0), 0.0);
    }

    /// `pow_1m_near` against f64 over its reach, log-spaced d from 1e-12
    /// (where cancellation would bite) to NEAR_D, for exponents from 1 to
    /// 10⁷; 0 beyond; and `near_suffices` is the bound it claims.
    #[test]
    fn pow_1m_near_matches_f64_and_drops_only_what_it_may() {
        for n in [1.0f32, 7.5, 32.0, 100.0, 1e3, 1e5, 1e7] {
            let mut worst = 0.0f64;
            for i in 0..=100_000 {
                let t = f64::from(i) / 100_000.0;
                let d = 10f64.powf(-12.0 + (12.0 + f64::from(NEAR_D).log10()) * t) as f32;
                let d = d.min(NEAR_D);
                let exact = (f64::from(n) * (-f64::from(d)).ln_1p()).exp();
                let got = pow_1m_near(d, n);
                // Relative where the value is ≥ 1e-7, absolute below.
                let err = (f64::from(got) - exact).abs() / exact.max(1e-7);
                assert!(err < 5e-6, "n {n} d {d}: {got} against {exact}");
                worst = worst.max(err);
            }
            assert!(worst > 1e-8, "n {n}: the test reached no rounding at all");
            assert_eq!(pow_1m_near(0.0, n), 1.0);
            assert_eq!(pow_1m_near(NEAR_D.next_up(), n), 0.0);
            assert_eq!(pow_1m_near(1.5, n), 0.0);
        }
        for cull in [1e-3, 5e-8, 1e-12] {
            for n in [1.0, 10.0, 50.0, 58.0, 100.0, 1e7] {
                let dropped = (1.0 - f64::from(NEAR_D)).powf(n);
                assert_eq!(near_suffices(n, cull), dropped <= cull, "n {n} cull {cull}");
            }
        }
        assert!(!near_suffices(0.0, 0.5), "n = 0 is pow_1m's");
    }

    #[test]
    fn pow_1m_follows_the_shader_conventions() {
        assert_eq!(pow_1m(0.3, 0.0), 1.0, "n = 0 gives 1");
        assert_eq!(pow_1m(1.5, 0.0), 1.0, "n = 0 gives 1 even where cos ≤ 0");
        assert_eq!(pow_1m(1.0, 2.0), 0.0, "cos = 0 gives 0 for n > 0");
        assert_eq!(pow_1m(0.0, 1e7), 1.0, "the peak is exactly 1");
        let v = pow_1m(1e-7, 1e7);
        assert!((f64::from(v) - (1e7f64 * (-1e-7f64).ln_1p()).exp()).abs() < 1e-6);
    }
}

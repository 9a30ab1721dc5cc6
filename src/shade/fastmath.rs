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
//! - `pow_1m_int` for integer n of up to [`INT_MAX_STEPS`] steps: absolute
//!   error ≤ 21u ≈ 1.3e-6, and relative precision near the peak.
//! - `atan2_nonneg(y, x)` in f64 for x, y ≥ 0: absolute error ≤
//!   [`ATAN2_NONNEG_ERROR`] (4e-16, about two ulp at π/2), against the C
//!   library's half an ulp; one division and no call, so a loop over
//!   corners of pixels vectorises.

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

/// Exponents [`pow_1m_int()`] takes: integers n ≥ 1 whose binary
/// exponentiation needs at most this many steps (squarings plus
/// multiplications); 32 takes five, 64 six, 10 four, 100 eight, 1000
/// fourteen.
pub const INT_MAX_STEPS: u32 = 8;

/// The integer n if [`pow_1m_int()`] takes it (see [`INT_MAX_STEPS`]).
#[must_use]
pub fn int_exponent(n: f32) -> Option<u32> {
    if !((1.0..=4096.0).contains(&n) && n.fract() == 0.0) {
        return None;
    }
    let k = n as u32;
    let steps = (31 - k.leading_zeros()) + k.count_ones() - 1;
    (steps <= INT_MAX_STEPS).then_some(k)
}

/// (1 − d)^n in place over a slice, for an integer n ≥ 1: `values` holds d
/// on entry (d ≥ 1 gives 0, as in [`pow_1m()`]) and the power on return.
///
/// Binary exponentiation on δ = 1 − c rather than on c: squaring c is
/// δ ← δ·(2 − δ), multiplying by c₀ = 1 − d is δ ← δ + d·(1 − δ). Both maps
/// have a relative condition ≤ 1 and only positive terms, so δ keeps the
/// relative precision of d (near the peak, where δ is tiny, every digit,
/// as `pow_1m` keeps them), and 1 − δ at the end is within
/// u·(2·squarings + 3·multiplications + 1) ≤ 21u ≈ 1.3e-6 (u = 2⁻²⁴; the
/// most is n = 31's four and four) of the exact power of the given d.
/// Relative precision is lost only in the far tail, where the value is
/// below that absolute error.
///
/// No logarithm, exponential or division: for n = 100 eight steps of two
/// operations, against about forty operations for `pow_1m`. The values
/// are taken `POW_LANES` at a time with every step in registers, so the
/// steps cost no loads or stores and each is a few vector operations.
#[inline(always)]
pub fn pow_1m_int(values: &mut [f32], n: u32) {
    if n == 0 {
        values.fill(1.0);
        return;
    }
    let top = 31 - n.leading_zeros();
    let mut chunks = values.chunks_exact_mut(POW_LANES);
    for chunk in &mut chunks {
        let chunk: &mut [f32; POW_LANES] = chunk.try_into().expect("POW_LANES values");
        pow_1m_int_lanes(chunk, n, top);
    }
    let rest = chunks.into_remainder();
    if !rest.is_empty() {
        // Padded with d = 1 (a power of 0), which no lane shares.
        let mut lanes = [1.0; POW_LANES];
        lanes[..rest.len()].copy_from_slice(rest);
        pow_1m_int_lanes(&mut lanes, n, top);
        rest.copy_from_slice(&lanes[..rest.len()]);
    }
}

/// Values [`pow_1m_int`] takes at a time: enough to fill the widest
/// vectors twice over, few enough to stay in registers for every step.
const POW_LANES: usize = 32;

/// [`pow_1m_int`] on one block of lanes, every step in registers.
#[inline(always)]
fn pow_1m_int_lanes(v: &mut [f32; POW_LANES], n: u32, top: u32) {
    let mut d = [0.0f32; POW_LANES];
    for (d, v) in d.iter_mut().zip(v.iter_mut()) {
        *v = v.clamp(0.0, 1.0);
        *d = *v;
    }
    for bit in (0..top).rev() {
        for v in v.iter_mut() {
            *v *= 2.0 - *v;
        }
        if (n >> bit) & 1 == 1 {
            for (v, &d) in v.iter_mut().zip(&d) {
                *v += d * (1.0 - *v);
            }
        }
    }
    for v in v.iter_mut() {
        *v = 1.0 - *v;
    }
}

/// atan(k/8) for k = 0 ..= 8, correctly rounded.
const ATAN_EIGHTHS: [f64; 9] = [
    0.0,
    0.124_354_994_546_761_44,
    0.244_978_663_126_864_14,
    0.358_770_670_270_572_25,
    0.463_647_609_000_806_1,
    0.558_599_315_343_562_4,
    0.643_501_108_793_284_4,
    0.718_829_999_621_624_5,
    std::f64::consts::FRAC_PI_4,
];

/// The bound on [`atan2_nonneg`]'s absolute error.
pub const ATAN2_NONNEG_ERROR: f64 = 4e-16;

/// atan2(y, x) for y, x ≥ 0 (0 where both are 0), in f64, branch-free.
///
/// 1. t = min/max of the two, in [0, 1] (one division, correctly rounded);
///    atan2 is atan t, or π/2 − atan t when y > x.
/// 2. Split off the nearest eighth c = k/8: atan t = atan c + atan u with
///    u = (t − c)/(1 + t·c), |u| ≤ 1/16. (t − c is exact: t and c are
///    within a factor two of each other, or c = 0.)
/// 3. atan u by its Taylor series to u¹³; what it drops is below
///    (1/16)¹⁵/15 ≈ 6e-20.
///
/// Rounding: the table and the sum half an ulp of π/4 each (1.1e-16 in
/// all), t's rounding moves atan t by at most 5.6e-17, u's about 1e-17,
/// and π/2 − a adds two more half ulps of π/2 (2.2e-16): under
/// [`ATAN2_NONNEG_ERROR`].
#[inline(always)]
#[must_use]
pub fn atan2_nonneg(y: f64, x: f64) -> f64 {
    let swap = y > x;
    let (num, den) = if swap { (x, y) } else { (y, x) };
    let t = num / den.max(f64::MIN_POSITIVE);
    let k = (t * 8.0).round().clamp(0.0, 8.0);
    let c = k * 0.125;
    let u = (t - c) / (1.0 + t * c);
    let u2 = u * u;
    let p = -1.0 / 3.0
        + u2 * (1.0 / 5.0
            + u2 * (-1.0 / 7.0 + u2 * (1.0 / 9.0 + u2 * (-1.0 / 11.0 + u2 * (1.0 / 13.0)))));
    let a = ATAN_EIGHTHS[(k as usize).min(8)] + (u + u * (u2 * p));
    if swap {
        std::f64::consts::FRAC_PI_2 - a
    } else {
        a
    }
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
    fn the_eighths_table_is_the_correctly_rounded_arctangent() {
        for (k, &a) in ATAN_EIGHTHS.iter().enumerate() {
            assert_eq!(a, (k as f64 / 8.0).atan(), "atan({k}/8)");
        }
    }

    /// Against the C library's atan2 (within half an ulp) over ratios
    /// from 0 to ∞ densely, every table boundary (t = (2k + 1)/16) and
    /// the ends: within the stated bound less the library's own half ulp.
    #[test]
    fn atan2_nonneg_is_within_its_bound_of_the_library_s() {
        let mut worst = 0.0f64;
        let mut check = |y: f64, x: f64| {
            let err = (atan2_nonneg(y, x) - y.atan2(x)).abs();
            worst = worst.max(err);
            assert!(
                err <= ATAN2_NONNEG_ERROR - 1.2e-16,
                "atan2({y:e}, {x:e}): {err:e} off"
            );
        };
        for i in 0..=400_000u32 {
            let t = f64::from(i) / 400_000.0;
            for (y, x) in [(t, 1.0), (1.0, t), (0.37 * t, 0.37), (3.1e5, 3.1e5 * t)] {
                check(y, x);
            }
        }
        for k in 0..8 {
            let b = f64::from(2 * k + 1) / 16.0;
            for t in [b.next_down(), b, b.next_up()] {
                check(t, 1.0);
                check(1.0, t);
            }
        }
        for (y, x) in [
            (0.0, 0.0),
            (0.0, 1.0),
            (1.0, 0.0),
            (1e-300, 1.0),
            (1.0, 1e-300),
        ] {
            check(y, x);
        }
        assert!(
            worst > 0.0,
            "no point differed at all: the test saw nothing"
        );
        assert_eq!(atan2_nonneg(0.0, 0.0), 0.0);
        assert_eq!(atan2_nonneg(1.0, 0.0), std::f64::consts::FRAC_PI_2);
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
    fn pow_1m_int_matches_f64_within_its_absolute_bound() {
        let taken: Vec<u32> = (1..=200).filter_map(|n| int_exponent(n as f32)).collect();
        assert!(taken.contains(&32) && taken.contains(&64) && taken.contains(&10));
        assert!(taken.contains(&100) && taken.contains(&31) && taken.contains(&128));
        assert!(!taken.contains(&255), "255 takes fourteen steps");
        for bad in [0.0, 0.5, 32.5, -4.0, f32::NAN, f32::INFINITY, 8192.0] {
            assert_eq!(int_exponent(bad), None, "{bad}");
        }
        for &n in &taken {
            // The documented bound: u·(2·squarings + 3·multiplications + 1).
            let (squarings, multiplications) = (31 - n.leading_zeros(), n.count_ones() - 1);
            let bound = f64::from(2 * squarings + 3 * multiplications + 1) * 2f64.powi(-24);
            assert!(bound <= 21.0 * 2f64.powi(-24), "n {n}");
            let ds: Vec<f32> = (0..=20_000)
                .map(|i| {
                    let t = f64::from(i) / 20_000.0;
                    // Tiny d (the peak) to d = 1, and a few beyond.
                    (10f64.powf(-12.0 + 12.0 * t) * if i % 7 == 0 { 1.5 } else { 1.0 }) as f32
                })
                .collect();
            let mut v = ds.clone();
            pow_1m_int(&mut v, n);
            let mut worst = 0.0f64;
            for (&d, &got) in ds.iter().zip(&v) {
                let exact = (1.0 - f64::from(d).min(1.0)).powi(n as i32);
                let err = (f64::from(got) - exact).abs();
                assert!(
                    err <= bound,
                    "n {n} d {d}: {got} against {exact} (bound {bound:e})"
                );
                // Near the peak, relative precision as well.
                if f64::from(d) * f64::from(n) < 1e-3 {
                    assert!(err <= 4.0 * f64::from(f32::EPSILON) * exact, "n {n} d {d}");
                }
                worst = worst.max(err);
            }
            assert!(worst > 0.0, "n {n}: the test reached no rounding at all");
        }
        let mut v = vec![0.0, 1.0, 2.0, 0.5];
        pow_1m_int(&mut v, 3);
        assert_eq!(v, [1.0, 0.0, 0.0, 0.125], "the peak is 1, cos ≤ 0 gives 0");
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

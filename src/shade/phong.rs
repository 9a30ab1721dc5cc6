//! The Phong lobe (slides "Specular", "Phong model—plots").

use super::{HalfVector, pow_1m};
use glam::Vec3;

/// The specular factor max(0, R·V)^n with R = 2(N·L)N − L, the mirror
/// direction of L about N (GLSL's `reflect(-L, N)`).
///
/// 1. R = V exactly when N = H, so write N = H + e.
/// 2. With d = |e|²/2 = 1 − N·H, c² = |L + V|²/4 and w = L − V
///    (see [`HalfVector`]), for unit vectors
///    1 − R·V = 2c²·d·(2 − d) + (e·w)²/2.
///    Every term is small and known to full relative precision near the peak.
/// 3. (R·V)^n = (1 − (1 − R·V))^n = exp(n·ln(R·V)).
///
/// The gate N·L > 0 is the caller's: it belongs to the whole specular term.
///
/// Not a BRDF. The shader outputs ks·E·(R·V)^n, with no factor N·L, so read
/// as a BRDF (Lo = f·E·(N·L)) the lecture's term is
/// f = ks·(R·V)^n / (N·L). The lobe (R·V)^n is symmetric in L and V, but
/// 1/(N·L) is not: swapping light and viewer changes f by (N·V)/(N·L), so
/// Helmholtz reciprocity fails; and there is no π or (n + 2) factor, so the
/// reflected energy depends on n. The physically based version is
/// [`crate::shade::brdf::phong_normalized()`] (test
/// `the_lectures_phong_and_blinn_phong_are_not_reciprocal` in `brdf`).
#[inline(always)]
#[must_use]
pub fn phong(n: Vec3, hv: &HalfVector, shininess: f32) -> f32 {
    phong_by(n, hv, shininess, pow_1m)
}

/// [`phong()`] with the power (1 − d)^n taken by `pow` (`pow_1m`, or
/// [`crate::shade::pow_1m_near()`] where the renderer has shown it suffices).
#[inline(always)]
#[must_use]
pub fn phong_by(n: Vec3, hv: &HalfVector, shininess: f32, pow: impl Fn(f32, f32) -> f32) -> f32 {
    let e = n - hv.h;
    let d = 0.5 * e.length_squared();
    let ew = e.dot(hv.w);
    let one_minus_rv = 2.0 * hv.c2 * d * (2.0 - d) + 0.5 * ew * ew;
    let v = pow(one_minus_rv, shininess);
    if hv.defined { v } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_reflection_vector_definition() {
        let l = Vec3::new(0.5, 0.5, -std::f32::consts::FRAC_1_SQRT_2).normalize();
        let v = Vec3::Z;
        let hv = HalfVector::new(l, v);
        for n in [
            Vec3::new(0.3, 0.4, 0.866),
            Vec3::new(-0.1, 0.7, 0.5),
            Vec3::new(0.6, 0.1, 0.2),
        ] {
            let n = n.normalize();
            let (nd, ld, vd) = (n.as_dvec3(), l.as_dvec3(), v.as_dvec3());
            let r = 2.0 * nd.dot(ld) * nd - ld;
            let expect = r.dot(vd).max(0.0).powf(7.0);
            let got = f64::from(phong(n, &hv, 7.0));
            assert!((got - expect).abs() < 2e-6, "{n}: {got} vs {expect}");
        }
    }
}

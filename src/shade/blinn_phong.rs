//! The Blinn-Phong lobe (slide "Phong variant: Blinn-Phong").

use super::{HalfVector, pow_1m};
use glam::Vec3;

/// The specular factor max(0, N·H)^n with H = (L + V)/|L + V|.
///
/// 1. The lobe peaks where the normal is the bisector: N = H.
/// 2. For unit vectors 1 − N·H = |N − H|²/2. Computing the difference first
///    keeps every digit when N is within a hair of H (n = 10⁷ lobes are
///    about 5·10⁻⁴ wide), where the rounded dot product would keep none.
/// 3. (N·H)^n = (1 − d)^n = exp(n·ln(1 − d)).
///
/// The gate N·L > 0 is the caller's: it belongs to the whole specular term.
///
/// Not a BRDF. The shader outputs ks·E·(N·H)^n, with no factor N·L, so read
/// as a BRDF (Lo = f·E·(N·L)) the lecture's term is
/// f = ks·(N·H)^n / (N·L): symmetric lobe, asymmetric 1/(N·L), so swapping
/// light and viewer changes f by (N·V)/(N·L) and reciprocity fails; nor is
/// it normalised. The physically based version is
/// [`crate::shade::brdf::blinn_phong_normalized()`].
#[inline(always)]
#[must_use]
pub fn blinn_phong(n: Vec3, hv: &HalfVector, shininess: f32) -> f32 {
    blinn_phong_by(n, hv, shininess, pow_1m)
}

/// [`blinn_phong()`] with the power (1 − d)^n taken by `pow` (`pow_1m`, or
/// [`crate::shade::pow_1m_near()`] where the renderer has shown it suffices).
#[inline(always)]
#[must_use]
pub fn blinn_phong_by(
    n: Vec3,
    hv: &HalfVector,
    shininess: f32,
    pow: impl Fn(f32, f32) -> f32,
) -> f32 {
    let e = n - hv.h;
    let d = 0.5 * e.length_squared();
    let v = pow(d, shininess);
    if hv.defined { v } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_is_one_and_lobe_matches_cos_power() {
        let l = Vec3::new(1.0, 1.0, 1.0).normalize();
        let hv = HalfVector::new(l, Vec3::Z);
        assert_eq!(blinn_phong(hv.h, &hv, 1e7), 1.0);
        let n = Vec3::new(0.3, -0.2, 0.5).normalize();
        let expect = f64::from(n.dot(hv.h)).powf(10.0);
        assert!((f64::from(blinn_phong(n, &hv, 10.0)) - expect).abs() < 1e-6);
    }
}

//! Cook-Torrance microfacet specular (slide "BRDFs", figure 4 left).

use super::BrdfInput;
use std::f32::consts::FRAC_1_PI;

/// The microfacet specular BRDF with the GGX distribution:
///
/// ```text
/// f = D(H) · F(H·V) · G(L, V) / (4 (N·L)(N·V))
/// D = α² / (π ((N·H)²(α² − 1) + 1)²)              GGX / Trowbridge-Reitz
/// G = G1(L) · G1(V),  G1(v) = 2 / (1 + √(1 + α² tan²θv))   separable Smith
/// F = f0 + (1 − f0)(1 − H·V)⁵                      Schlick
/// ```
///
/// D is the density of microfacets whose normal is H (only those mirror L
/// into V), G the fraction of them neither shadowed nor masked, F the Fresnel
/// reflectance. α is the GGX parameter itself (not a "perceptual roughness").
/// Specular only: pair it with a diffuse model for plastics.
///
/// Computed so that nothing cancels, divides by zero or overflows:
/// 1. With s = L + V (any length): cos²θh = (s·N)²/|s|² and
///    sin²θh = |s × N|²/|s|², so the GGX denominator is
///    (N·H)²(α² − 1) + 1 = sin²θh + α² cos²θh, a sum of two non-negative
///    terms, and D = α²|s|⁴ / (π (|s × N|² + α²(s·N)²)²). s is first scaled
///    to a largest component of 1, so that |s|⁴ cannot underflow.
/// 2. G1(v)/(2 cos θv) = 1/(cos θv + √(cos²θv + α² sin²θv)): the 1/(N·L) and
///    1/(N·V) cancel analytically, so f stays finite as N·V → 0 (there
///    G1(V)/(N·V) → 2/α).
/// 3. H·V = |s|/2, so 1 − H·V = (|L − V|²/4)/(1 + |s|/2) without
///    cancellation; and H·V = H·L exactly, which keeps F reciprocal.
///
/// Precondition: N·L > 0 and N·V > 0 ([`super::Brdf::eval`] checks it);
/// α in [1e-4, 10], f0 in [0, 1].
///
/// References: R. L. Cook & K. E. Torrance, "A reflectance model for computer
/// graphics", ACM TOG 1(1), 1982; B. Walter et al., "Microfacet models for
/// refraction through rough surfaces", EGSR 2007 (GGX and its Smith G1);
/// C. Schlick, "An inexpensive BRDF model for physically-based rendering",
/// Computer Graphics Forum 13(3), 1994.
#[inline]
#[must_use]
pub fn cook_torrance(alpha: f32, f0: f32, input: &BrdfInput) -> f32 {
    let BrdfInput { n, wi, wo, .. } = *input;
    let a2 = alpha * alpha;

    // 1. D, from the unnormalised half vector s = L + V.
    let s_raw = wi + wo;
    let scale = s_raw.abs().max_element();
    // s = 0 only for L = −V, which the gate N·L > 0, N·V > 0 excludes.
    if scale <= 0.0 {
        return 0.0;
    }
    let s = s_raw / scale;
    let s_len2 = s.length_squared();
    let cos_h = s.dot(n);
    let sin2_h = s.cross(n).length_squared();
    let denom = sin2_h + a2 * cos_h * cos_h;
    let d = a2 * FRAC_1_PI * (s_len2 / denom) * (s_len2 / denom);

    // 2. G/(4 (N·L)(N·V)), the "visibility" term.
    let half_vis = |v: glam::Vec3| {
        let c = n.dot(v);
        let s2 = n.cross(v).length_squared();
        1.0 / (c + (c * c + a2 * s2).sqrt())
    };
    let vis = half_vis(wi) * half_vis(wo);

    // 3. Schlick's Fresnel.
    let h_dot_v = 0.5 * s_raw.length();
    let one_minus = ((0.25 * (wi - wo).length_squared()) / (1.0 + h_dot_v)).clamp(0.0, 1.0);
    let m2 = one_minus * one_minus;
    let fresnel = f0 + (1.0 - f0) * (m2 * m2 * one_minus);

    d * fresnel * vis
}

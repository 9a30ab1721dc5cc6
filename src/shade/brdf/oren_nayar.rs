//! Oren-Nayar: rough diffuse surfaces (slide "BRDFs", figure 3 right).

use super::BrdfInput;
use std::f32::consts::FRAC_1_PI;

/// The largest directional albedo of the qualitative model with ρ = 1, over
/// every roughness σ and view: A + B/2 in the limit θo → 90°, largest at
/// σ ≈ 0.199 rad.
///
/// Measured by quadrature in this module's tests (error < 1e-7), σ = 0.2:
/// 0.9459 at θo = 0°, 0.9970 at 70°, 1.0066 at 80°, 1.0144 at 89°,
/// 1.01510 at 89.9° and 1.01517 at 89.99°, approaching this bound.
pub const OREN_NAYAR_MAX_ALBEDO: f32 = 1.015_18;

/// The qualitative Oren-Nayar model:
///
/// ```text
/// f = ρ/π · (A + B · max(0, cos(φi − φo)) · sin α · tan β)
/// α = max(θi, θo),  β = min(θi, θo)
/// A = 1 − 0.5 σ²/(σ² + 0.33),  B = 0.45 σ²/(σ² + 0.09)
/// ```
///
/// σ (radians) is the spread of facet slopes; σ = 0 is Lambert, A = 1, B = 0.
/// Rough surfaces (the Moon, clay) look flatter than Lambert: brighter toward
/// the rim when lit from behind the viewer.
///
/// Computed without any trigonometric function:
/// 1. Let a = N × ωi and b = N × ωo. Their lengths are sin θi and sin θo, and
///    they are the tangent-plane projections turned by 90°, so
///    a·b = sin θi · sin θo · cos(φi − φo). When either direction is along N
///    its projection is zero and so is a·b: the azimuth term is then 0.
/// 2. sin α · sin β = sin θi · sin θo (α and β are θi and θo in some order),
///    and cos β = max(cos θi, cos θo). Hence
///    max(0, cos(φi − φo)) · sin α · tan β = max(0, a·b) / max(N·ωi, N·ωo).
/// 3. Reciprocal: a·b and the max are symmetric in ωi and ωo.
///
/// The term grows like 1/cos β when both directions graze (the model's own
/// behaviour; f·cos θi stays bounded). The divisor is floored at 1e-30 so that
/// f stays finite in f32 even there.
///
/// Energy: not exactly conserving. The albedo with ρ = 1 exceeds 1 near
/// grazing view, by at most [`OREN_NAYAR_MAX_ALBEDO`] − 1 ≈ 1.5 %.
///
/// Precondition: N·ωi > 0 and N·ωo > 0 ([`super::Brdf::eval`] checks it).
///
/// Reference: M. Oren & S. K. Nayar, "Generalization of Lambert's reflectance
/// model", SIGGRAPH 1994, eq. 30 (the "qualitative model").
#[inline]
#[must_use]
pub fn oren_nayar(albedo: f32, sigma: f32, input: &BrdfInput) -> f32 {
    let BrdfInput { n, wi, wo, .. } = *input;
    let (a_coef, b_coef) = oren_nayar_ab(sigma);
    let a = n.cross(wi);
    let b = n.cross(wo);
    let cos_beta = n.dot(wi).max(n.dot(wo)).max(1e-30);
    let azimuth_term = a.dot(b).max(0.0) / cos_beta;
    albedo * FRAC_1_PI * (a_coef + b_coef * azimuth_term)
}

/// (A, B) = (1 − 0.5 σ²/(σ² + 0.33), 0.45 σ²/(σ² + 0.09)) for σ ≥ 0.
#[inline]
#[must_use]
pub fn oren_nayar_ab(sigma: f32) -> (f32, f32) {
    let s2 = sigma * sigma;
    // σ² can overflow to ∞ for huge σ; the limits are A = 0.5, B = 0.45.
    if s2.is_infinite() {
        return (0.5, 0.45);
    }
    (1.0 - 0.5 * s2 / (s2 + 0.33), 0.45 * s2 / (s2 + 0.09))
}

//! The Lambertian BRDF (slide "Diffuse / Lambertian material").

use std::f32::consts::FRAC_1_PI;

/// f = ρ/π, the same for every pair of directions.
///
/// Why the π: the albedo is ∫ f cos θi dωi over the hemisphere, and
/// ∫ cos θ dω = π. So f = ρ/π reflects exactly the fraction ρ of the light.
/// The lecture's kd·max(0, N·L) is this BRDF times π·E·cos θi, with kd = ρ.
///
/// Reference: J. H. Lambert, *Photometria* (1760); Pharr, Jakob & Humphreys,
/// *Physically Based Rendering*, 4th ed., §9.2.
#[inline]
#[must_use]
pub fn lambert_brdf(albedo: f32) -> f32 {
    albedo * FRAC_1_PI
}

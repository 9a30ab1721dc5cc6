//! The whole Phong model at one point: ambient + Σ lights (diffuse + specular).

use super::{HalfVector, Light, Material, Model, blinn_phong, lambert, phong};
use glam::Vec3;

/// Where and how a point is seen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShadingPoint {
    /// Position on the surface.
    pub p: Vec3,
    /// Unit surface normal N.
    pub n: Vec3,
    /// Unit vector toward the viewer V.
    pub v: Vec3,
}

/// The diffuse and specular factors of one light at one point, before colour.
///
/// As in the lecture's shader the specular term exists only where the surface
/// faces the light (`if (lambertian > 0.0)`), so there is no highlight on the
/// dark side even when R·V > 0 there.
#[inline(always)]
#[must_use]
pub fn light_factors(
    model: Model,
    shininess: f32,
    n: Vec3,
    l: Vec3,
    hv: &HalfVector,
) -> (f32, f32) {
    let n_dot_l = n.dot(l);
    let diffuse = lambert(n, l);
    let spec = match model {
        Model::Lambert => 0.0,
        Model::Phong => phong(n, hv, shininess),
        Model::BlinnPhong => blinn_phong(n, hv, shininess),
    };
    (diffuse, if n_dot_l > 0.0 { spec } else { 0.0 })
}

/// The lecture's "Putting it together" with colours, per channel, as the
/// shader computes it:
///
/// Lo = ka·Ia·ambient_colour
///    + Σ_lights I·(kd·diffuse_colour·max(0, N·L) + ks·specular_colour·spec)
#[must_use]
pub fn radiance(
    material: &Material,
    model: Model,
    lights: &[Light],
    ambient_light: Vec3,
    point: &ShadingPoint,
) -> Vec3 {
    let mut lo = material.ka * ambient_light * material.ambient_color;
    for light in lights {
        let Some(sample) = light.sample(point.p) else {
            continue;
        };
        // H is a per-frame constant for a directional light: correctly rounded.
        let hv = match light {
            Light::Directional { .. } => HalfVector::new(sample.wi, point.v),
            Light::Point { .. } | Light::Spot { .. } => HalfVector::new_f32(sample.wi, point.v),
        };
        let (d, s) = light_factors(model, material.shininess, point.n, sample.wi, &hv);
        lo += sample.radiance
            * (material.kd * d * material.diffuse_color
                + material.ks * s * material.specular_color);
    }
    lo
}

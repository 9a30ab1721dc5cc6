//! The scene: what is lit, by what, and how it is seen.

use crate::shade::{Light, Material, Model};
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// The lab sphere and its lighting.
///
/// The geometry is fixed for now (see the README's "Scene convention"): a
/// unit sphere at the origin seen by an orthographic camera looking down −z,
/// the image covering x, y ∈ [−1.1, 1.1], V = (0, 0, 1) everywhere.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Scene {
    /// The surface's reflection coefficients and colours.
    pub material: Material,
    /// Which reflection model shades it.
    pub model: Model,
    /// The lights, summed.
    pub lights: Vec<Light>,
    /// The ambient light Ia, linear RGB.
    pub ambient_light: Vec3,
    /// Radiance outside the sphere, linear RGB.
    pub background: Vec3,
}

impl Default for Scene {
    /// A pleasant first picture: a white Blinn-Phong sphere, n = 32, lit by a
    /// white light from the upper left, in front.
    fn default() -> Self {
        Self {
            material: Material::default(),
            model: Model::BlinnPhong,
            lights: vec![Light::from_az_el(135.0, 45.0, Vec3::ONE)],
            ambient_light: Vec3::ONE,
            background: Vec3::ZERO,
        }
    }
}

impl Scene {
    /// Checks every invariant the renderer relies on; the message names the
    /// offending part.
    pub fn validate(&self) -> Result<(), String> {
        self.material.validate()?;
        for (k, light) in self.lights.iter().enumerate() {
            light
                .validate()
                .map_err(|e| format!("light {}: {e}", k + 1))?;
        }
        for (name, c) in [
            ("ambient light", self.ambient_light),
            ("background", self.background),
        ] {
            if !(c.is_finite() && c.min_element() >= 0.0) {
                return Err(format!("{name} channels must be finite and ≥ 0, got {c}"));
            }
        }
        Ok(())
    }
}

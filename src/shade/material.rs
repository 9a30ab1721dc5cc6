//! The material of the lecture's shader: `Ka`, `Kd`, `Ks`, `shininessVal`
//! and the three material colours.

use glam::Vec3;
use serde::{Deserialize, Serialize};

/// Reflection coefficients and colours, as uniforms in the lecture's shader.
///
/// Invariants (checked by [`Material::validate`]): every number finite,
/// coefficients and colour channels ≥ 0, shininess in [0, 10⁷].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Material {
    /// Ambient reflection coefficient ka.
    pub ka: f32,
    /// Diffuse reflection coefficient kd.
    pub kd: f32,
    /// Specular reflection coefficient ks.
    pub ks: f32,
    /// Specular exponent n: larger is a narrower, shinier highlight.
    pub shininess: f32,
    /// `ambientColor`, linear RGB.
    pub ambient_color: Vec3,
    /// `diffuseColor`, linear RGB.
    pub diffuse_color: Vec3,
    /// `specularColor`, linear RGB.
    pub specular_color: Vec3,
}

/// The largest shininess the lab accepts; lobes stay exact up to it.
pub const MAX_SHININESS: f32 = 1e7;

impl Default for Material {
    fn default() -> Self {
        Self {
            ka: 0.1,
            kd: 0.7,
            ks: 0.5,
            shininess: 32.0,
            ambient_color: Vec3::ONE,
            diffuse_color: Vec3::ONE,
            specular_color: Vec3::ONE,
        }
    }
}

impl Material {
    /// Checks the invariants; the error names the offending field.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [("ka", self.ka), ("kd", self.kd), ("ks", self.ks)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} must be a finite number ≥ 0, got {v}"));
            }
        }
        if !(self.shininess.is_finite() && (0.0..=MAX_SHININESS).contains(&self.shininess)) {
            return Err(format!(
                "shininess must be in [0, 1e7], got {}",
                self.shininess
            ));
        }
        for (name, c) in [
            ("ambient_color", self.ambient_color),
            ("diffuse_color", self.diffuse_color),
            ("specular_color", self.specular_color),
        ] {
            if !(c.is_finite() && c.min_element() >= 0.0) {
                return Err(format!("{name} channels must be finite and ≥ 0, got {c}"));
            }
        }
        Ok(())
    }
}

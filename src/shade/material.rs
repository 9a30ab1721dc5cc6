//! The material of the lecture's shader: `Ka`, `Kd`, `Ks`, `shininessVal`
//! and the three material colours.

use super::limits::{self, COEFFICIENT_RANGE, COLOR_RANGE, is_coefficient, is_color, is_exponent};
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// Reflection coefficients and colours, as uniforms in the lecture's shader.
///
/// Invariants (checked by [`Material::validate`], and while a lesson file is
/// read): coefficients in [0, 10⁷] ([`super::MAX_COEFFICIENT`]), colour
/// channels in [0, 10⁶] ([`super::MAX_COLOR`]), shininess in [0, 10⁷].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Material {
    /// Ambient reflection coefficient ka.
    #[serde(deserialize_with = "limits::de::ka")]
    pub ka: f32,
    /// Diffuse reflection coefficient kd.
    #[serde(deserialize_with = "limits::de::kd")]
    pub kd: f32,
    /// Specular reflection coefficient ks.
    #[serde(deserialize_with = "limits::de::ks")]
    pub ks: f32,
    /// Specular exponent n: larger is a narrower, shinier highlight.
    #[serde(deserialize_with = "limits::de::shininess")]
    pub shininess: f32,
    /// `ambientColor`, linear RGB.
    #[serde(deserialize_with = "limits::de::ambient_color")]
    pub ambient_color: Vec3,
    /// `diffuseColor`, linear RGB.
    #[serde(deserialize_with = "limits::de::diffuse_color")]
    pub diffuse_color: Vec3,
    /// `specularColor`, linear RGB.
    #[serde(deserialize_with = "limits::de::specular_color")]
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
            if !is_coefficient(v) {
                return Err(format!("{name} must be {COEFFICIENT_RANGE}, got {v}"));
            }
        }
        if !is_exponent(self.shininess) {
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
            if !is_color(c) {
                return Err(format!("{name} must be {COLOR_RANGE}, got {c}"));
            }
        }
        Ok(())
    }
}

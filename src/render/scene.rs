//! The scene: what is lit, by what, and how it is seen.

use super::camera::Camera;
use super::geometry::Object;
use crate::shade::brdf::Brdf;
use crate::shade::limits::{self, COLOR_RANGE, is_color};
use crate::shade::{Light, Material, Model};
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// The lab sphere, its lighting and how it is seen.
///
/// The default is the README's "Scene convention": a unit sphere at the
/// origin seen by an orthographic camera looking down −z, the image covering
/// x, y ∈ [−1.1, 1.1], V = (0, 0, 1) everywhere. That scene, with the
/// lecture's models and directional or point lights, is rendered exactly by
/// the lab-sphere renderer; everything else (another view, a spot light,
/// the ground plane, an ellipsoid, a mesh, a bump map) by the toolbox
/// renderer.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[serde(default)]
pub struct Scene {
    /// The surface's reflection coefficients and colours.
    pub material: Material,
    /// Which of the lecture's reflection models shades it.
    pub model: Model,
    /// A physically based BRDF in place of `model`: Lo = ka·Ia·ambient +
    /// Σ E·max(0, N·L)·(f_diffuse·diffuse_colour + f_specular·specular_colour),
    /// the light's colour read as the irradiance E.
    pub brdf: Option<Brdf>,
    /// The lights, summed.
    pub lights: Vec<Light>,
    /// The ambient light Ia, linear RGB, each channel 0 ..= 10⁶.
    #[serde(deserialize_with = "limits::de::ambient_light")]
    pub ambient_light: Vec3,
    /// Radiance where nothing is hit, linear RGB, each channel 0 ..= 10⁶.
    #[serde(deserialize_with = "limits::de::background")]
    pub background: Vec3,
    /// How the scene is seen.
    pub camera: Camera,
    /// The object: the sphere under a model matrix, mesh and maps.
    pub object: Object,
    /// The ground plane y = −1 that the sphere stands on.
    pub plane: bool,
    /// Point and spot lights fall off as 1/d², with d taken as at least
    /// [`crate::shade::MIN_LIGHT_DISTANCE`] (so the factor is ≤ 10¹²).
    pub attenuation: bool,
}

impl Clone for Scene {
    fn clone(&self) -> Self {
        Self {
            lights: self.lights.clone(),
            object: self.object.clone(),
            ..*self
        }
    }

    /// Reuses the allocations (the renderer keeps a copy of the scene it
    /// last prepared, updated on every frame that changes it). The other
    /// fields are `Copy`: a field that is not fails to compile here.
    fn clone_from(&mut self, source: &Self) {
        let mut lights = std::mem::take(&mut self.lights);
        lights.clone_from(&source.lights);
        let mut object = std::mem::take(&mut self.object);
        object.clone_from(&source.object);
        *self = Self {
            lights,
            object,
            ..*source
        };
    }
}

impl Default for Scene {
    /// A pleasant first picture: a white Blinn-Phong sphere, n = 32, lit by a
    /// white light from the upper left, in front.
    fn default() -> Self {
        Self {
            material: Material::default(),
            model: Model::BlinnPhong,
            brdf: None,
            lights: vec![Light::from_az_el(135.0, 45.0, Vec3::ONE)],
            ambient_light: Vec3::ONE,
            background: Vec3::ZERO,
            camera: Camera::default(),
            object: Object::default(),
            plane: false,
            attenuation: false,
        }
    }
}

impl Scene {
    /// Checks every invariant the renderer relies on; the message names the
    /// offending part.
    pub fn validate(&self) -> Result<(), String> {
        self.material.validate()?;
        self.camera.validate()?;
        self.object.validate()?;
        if let Some(b) = &self.brdf {
            b.validate()?;
        }
        for (k, light) in self.lights.iter().enumerate() {
            light
                .validate()
                .map_err(|e| format!("light {}: {e}", k + 1))?;
        }
        for (name, c) in [
            ("ambient light", self.ambient_light),
            ("background", self.background),
        ] {
            if !is_color(c) {
                return Err(format!("{name} must be {COLOR_RANGE}, got {c}"));
            }
        }
        Ok(())
    }

    /// Whether the exact lab-sphere renderer draws this scene: the lab view
    /// of the plain unit sphere, no plane, the lecture's models, directional
    /// or unattenuated point lights.
    #[must_use]
    pub fn is_lab_sphere(&self) -> bool {
        self.camera.is_lab_view()
            && self.object.is_plain_sphere()
            && !self.plane
            && !self.attenuation
            && self.brdf.is_none()
            && self
                .lights
                .iter()
                .all(|l| matches!(l, Light::Directional { .. } | Light::Point { .. }))
    }
}

//! Light sources. A closed enum, so a lesson file can name each kind; later
//! kinds (spot lights) slot in beside these.

use glam::Vec3;
use serde::{Deserialize, Serialize};

/// A light with an RGB colour (its intensity I in the lecture's formula).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Light {
    /// A light at infinity. `direction` is the unit vector from the surface
    /// toward the light, the same at every point.
    Directional { direction: Vec3, color: Vec3 },
    /// A light at a point: L = normalize(position − p) changes across the
    /// surface. No distance attenuation.
    Point { position: Vec3, color: Vec3 },
}

/// What a light delivers at one surface point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightSample {
    /// The light's colour arriving at the point.
    pub radiance: Vec3,
    /// The unit vector from the point toward the light (the lecture's L).
    pub wi: Vec3,
    /// Distance to the light; infinite for a directional light.
    pub distance: f32,
}

impl Light {
    /// A directional light toward `direction`, normalised here.
    /// `None` for a zero or non-finite direction: nothing is normalised silently.
    #[must_use]
    pub fn directional(direction: Vec3, color: Vec3) -> Option<Self> {
        Some(Self::Directional {
            direction: direction.try_normalize()?,
            color,
        })
    }

    /// A directional light from azimuth and elevation in degrees, relative to
    /// the view direction V = +z: azimuth about V from +x toward +y,
    /// elevation from the image plane (90° = head-on, along V).
    #[must_use]
    pub fn from_az_el(az_deg: f32, el_deg: f32, color: Vec3) -> Self {
        Self::Directional {
            direction: az_el_to_dir(az_deg, el_deg),
            color,
        }
    }

    /// The light's colour.
    #[must_use]
    pub fn color(&self) -> Vec3 {
        match *self {
            Light::Directional { color, .. } | Light::Point { color, .. } => color,
        }
    }

    /// Replaces the light's colour.
    pub fn set_color(&mut self, c: Vec3) {
        match self {
            Light::Directional { color, .. } | Light::Point { color, .. } => *color = c,
        }
    }

    /// What the light delivers at surface point `p`; `None` when `p` is at the
    /// light's own position (no direction exists).
    #[must_use]
    pub fn sample(&self, p: Vec3) -> Option<LightSample> {
        match *self {
            Light::Directional { direction, color } => Some(LightSample {
                radiance: color,
                wi: direction,
                distance: f32::INFINITY,
            }),
            Light::Point { position, color } => {
                let to = position - p;
                let distance = to.length();
                Some(LightSample {
                    radiance: color,
                    wi: to.try_normalize()?,
                    distance,
                })
            }
        }
    }

    /// Checks that every number is finite, the colour ≥ 0 and a direction unit.
    pub fn validate(&self) -> Result<(), String> {
        let c = self.color();
        if !(c.is_finite() && c.min_element() >= 0.0) {
            return Err(format!("light colour must be finite and ≥ 0, got {c}"));
        }
        match *self {
            Light::Directional { direction, .. } => {
                if !direction.is_finite() || (direction.length() - 1.0).abs() > 1e-5 {
                    return Err(format!(
                        "light direction must be a unit vector, got {direction}"
                    ));
                }
            }
            Light::Point { position, .. } => {
                if !position.is_finite() {
                    return Err(format!("light position must be finite, got {position}"));
                }
            }
        }
        Ok(())
    }
}

/// Unit vector for azimuth/elevation in degrees (see [`Light::from_az_el`]).
#[must_use]
pub fn az_el_to_dir(az_deg: f32, el_deg: f32) -> Vec3 {
    let (az, el) = (
        f64::from(az_deg).to_radians(),
        f64::from(el_deg).to_radians(),
    );
    glam::DVec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin()).as_vec3()
}

/// Azimuth and elevation in degrees of a unit direction (inverse of
/// [`az_el_to_dir`]); the azimuth is 0 when the direction is along ±z.
#[must_use]
pub fn dir_to_az_el(d: Vec3) -> (f32, f32) {
    let d = d.as_dvec3();
    let el = d.z.clamp(-1.0, 1.0).asin().to_degrees();
    let az = if d.x == 0.0 && d.y == 0.0 {
        0.0
    } else {
        d.y.atan2(d.x).to_degrees()
    };
    (az as f32, el as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn az_el_convention() {
        assert!(
            (az_el_to_dir(0.0, 90.0) - Vec3::Z).length() < 1e-7,
            "90° is head-on"
        );
        assert!((az_el_to_dir(0.0, 0.0) - Vec3::X).length() < 1e-7);
        assert!(
            (az_el_to_dir(90.0, 0.0) - Vec3::Y).length() < 1e-7,
            "azimuth toward +y"
        );
        let (az, el) = dir_to_az_el(az_el_to_dir(37.0, 21.0));
        assert!((az - 37.0).abs() < 1e-4 && (el - 21.0).abs() < 1e-4);
    }

    #[test]
    fn zero_direction_is_refused() {
        assert!(Light::directional(Vec3::ZERO, Vec3::ONE).is_none());
        assert!(Light::directional(Vec3::splat(f32::NAN), Vec3::ONE).is_none());
    }
}

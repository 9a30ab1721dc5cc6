//! Light sources. A closed enum, so a lesson file can name each kind.

use super::limits::{
    self, COLOR_RANGE, POSITION_RANGE, is_color, is_cone_angle, is_exponent, is_position,
};
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// A light with an RGB colour (its intensity I in the lecture's formula).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Light {
    /// A light at infinity. `direction` is the unit vector from the surface
    /// toward the light, the same at every point.
    Directional {
        #[serde(deserialize_with = "limits::de::direction")]
        direction: Vec3,
        #[serde(deserialize_with = "limits::de::color")]
        color: Vec3,
    },
    /// A light at a point: L = normalize(position − p) changes across the
    /// surface. No distance attenuation.
    Point {
        #[serde(deserialize_with = "limits::de::position")]
        position: Vec3,
        #[serde(deserialize_with = "limits::de::color")]
        color: Vec3,
    },
    /// A spot light, as the lecture defines it. With w = normalize(p − p_L)
    /// the unit vector from the light to the surface point, d the unit cone
    /// axis pointing away from the light and θ the half-angle between d and
    /// the cone's edge:
    ///
    /// 1. hard cone: L(w) = L0 where w·d > cos θ (inside), 0 outside;
    /// 2. falloff: L(w) = L0·(w·d)^e inside (`exponent` e; 0 is the hard cone);
    /// 3. optionally a smooth edge: a smoothstep from 0 at θ to 1 at the
    ///    inner half-angle.
    ///
    /// The slide writes the hard cone's condition inverted ("L(w) = 0 if
    /// w·d > cos θ"): that would light everything *outside* the cone. The
    /// condition here is the correct one.
    Spot {
        #[serde(deserialize_with = "limits::de::position")]
        position: Vec3,
        /// The cone axis d, unit, pointing away from the light.
        #[serde(deserialize_with = "limits::de::direction")]
        direction: Vec3,
        /// θ in degrees, 0 ..= 180.
        #[serde(deserialize_with = "limits::de::half_angle_deg")]
        half_angle_deg: f32,
        /// The falloff exponent e, 0 ..= 10⁷.
        #[serde(default, deserialize_with = "limits::de::exponent")]
        exponent: f32,
        /// Where the smooth edge starts, degrees, 0 ..= θ; `None` is a hard edge.
        #[serde(default, deserialize_with = "limits::de::inner_deg")]
        inner_deg: Option<f32>,
        #[serde(deserialize_with = "limits::de::color")]
        color: Vec3,
    },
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

    /// A spot light at `position` aiming along `direction` (normalised here;
    /// `None` for a zero or non-finite axis), with half-angle θ in degrees, a
    /// falloff exponent and an optional inner half-angle for a smooth edge.
    #[must_use]
    pub fn spot(
        position: Vec3,
        direction: Vec3,
        half_angle_deg: f32,
        exponent: f32,
        inner_deg: Option<f32>,
        color: Vec3,
    ) -> Option<Self> {
        Some(Self::Spot {
            position,
            direction: direction.try_normalize()?,
            half_angle_deg,
            exponent,
            inner_deg,
            color,
        })
    }

    /// The light's colour.
    #[must_use]
    pub fn color(&self) -> Vec3 {
        match *self {
            Light::Directional { color, .. }
            | Light::Point { color, .. }
            | Light::Spot { color, .. } => color,
        }
    }

    /// Replaces the light's colour.
    pub fn set_color(&mut self, c: Vec3) {
        match self {
            Light::Directional { color, .. }
            | Light::Point { color, .. }
            | Light::Spot { color, .. } => *color = c,
        }
    }

    /// The light's position, if it has one.
    #[must_use]
    pub fn position(&self) -> Option<Vec3> {
        match *self {
            Light::Directional { .. } => None,
            Light::Point { position, .. } | Light::Spot { position, .. } => Some(position),
        }
    }

    /// The spot cone's factor for the unit vector `w` from the light toward
    /// the surface point: 1 for lights without a cone.
    #[must_use]
    pub fn cone_factor(&self, w: Vec3) -> f32 {
        let Light::Spot {
            direction,
            half_angle_deg,
            exponent,
            inner_deg,
            ..
        } = *self
        else {
            return 1.0;
        };
        let cos_w = w.dot(direction);
        let cos_edge = f64::from(half_angle_deg).to_radians().cos() as f32;
        // 1. Inside is w·d > cos θ: the slide's inequality, turned the right way.
        if cos_w.is_nan() || cos_w <= cos_edge {
            return 0.0;
        }
        // 2. The falloff (w·d)^e; beyond 90° w·d < 0, where no power is meant.
        let mut f = if exponent == 0.0 {
            1.0
        } else {
            cos_w.max(0.0).powf(exponent)
        };
        // 3. The smooth edge, from 0 at θ to 1 at the inner half-angle.
        if let Some(inner) = inner_deg {
            let cos_inner = f64::from(inner).to_radians().cos() as f32;
            if cos_inner > cos_edge {
                let t = ((cos_w - cos_edge) / (cos_inner - cos_edge)).clamp(0.0, 1.0);
                f *= t * t * (3.0 - 2.0 * t);
            }
        }
        f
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
            Light::Spot {
                position, color, ..
            } => {
                let to = position - p;
                let distance = to.length();
                let wi = to.try_normalize()?;
                Some(LightSample {
                    radiance: color * self.cone_factor(-wi),
                    wi,
                    distance,
                })
            }
        }
    }

    /// Checks the ranges of [`super::limits`]: the colour, the position,
    /// a unit direction, a spot's angles and exponent.
    pub fn validate(&self) -> Result<(), String> {
        let c = self.color();
        if !is_color(c) {
            return Err(format!("light colour must be {COLOR_RANGE}, got {c}"));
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
                if !is_position(position) {
                    return Err(format!(
                        "light position must be {POSITION_RANGE}, got {position}"
                    ));
                }
            }
            Light::Spot {
                position,
                direction,
                half_angle_deg,
                exponent,
                inner_deg,
                ..
            } => {
                if !is_position(position) {
                    return Err(format!(
                        "spot position must be {POSITION_RANGE}, got {position}"
                    ));
                }
                if !direction.is_finite() || (direction.length() - 1.0).abs() > 1e-5 {
                    return Err(format!("spot axis must be a unit vector, got {direction}"));
                }
                if !is_cone_angle(half_angle_deg) {
                    return Err(format!(
                        "spot half-angle must be in 0 ..= 180 degrees, got {half_angle_deg}"
                    ));
                }
                if !is_exponent(exponent) {
                    return Err(format!(
                        "spot exponent must be in 0 ..= 1e7, got {exponent}"
                    ));
                }
                if let Some(inner) = inner_deg
                    && !(is_cone_angle(inner) && inner <= half_angle_deg)
                {
                    return Err(format!(
                        "spot inner half-angle must be in 0 ..= {half_angle_deg} degrees, got {inner}"
                    ));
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

    /// The cone test is w·d > cos θ, the slide's inequality turned round: a
    /// point on the axis is lit, a point 90° off a 30° cone is not.
    #[test]
    fn spot_cone_is_lit_inside() {
        let spot = Light::spot(
            Vec3::new(0.0, 3.0, 0.0),
            -Vec3::Y,
            30.0,
            0.0,
            None,
            Vec3::ONE,
        )
        .expect("unit axis");
        let below = spot.sample(Vec3::ZERO).expect("not at the light");
        assert_eq!(below.radiance, Vec3::ONE);
        assert!((below.wi - Vec3::Y).length() < 1e-7);
        let aside = spot
            .sample(Vec3::new(3.0, 3.0, 0.0))
            .expect("not at the light");
        assert_eq!(aside.radiance, Vec3::ZERO);
        // 29° in, 31° out.
        for (deg, lit) in [(29.0_f32, true), (31.0, false)] {
            let p = Vec3::new(deg.to_radians().tan() * 3.0, 0.0, 0.0);
            assert_eq!(
                spot.sample(p).expect("sample").radiance.x > 0.0,
                lit,
                "{deg}°"
            );
        }
    }

    #[test]
    fn spot_falloff_and_smooth_edge() {
        let axis = -Vec3::Y;
        let at = |deg: f32| Vec3::new(deg.to_radians().tan(), 0.0, 0.0);
        let fall = Light::spot(Vec3::Y, axis, 60.0, 4.0, None, Vec3::ONE).expect("axis");
        let c = 40f32.to_radians().cos();
        assert!((fall.sample(at(40.0)).expect("s").radiance.x - c.powi(4)).abs() < 1e-6);
        let soft = Light::spot(Vec3::Y, axis, 40.0, 0.0, Some(20.0), Vec3::ONE).expect("axis");
        assert_eq!(soft.sample(at(10.0)).expect("s").radiance.x, 1.0);
        let mid = soft.sample(at(30.0)).expect("s").radiance.x;
        assert!(mid > 0.0 && mid < 1.0, "{mid}");
        assert_eq!(soft.sample(at(41.0)).expect("s").radiance.x, 0.0);
        // Degenerate cones stay finite: 0° lights nothing, 180° all but the back.
        let none = Light::spot(Vec3::Y, axis, 0.0, 0.0, None, Vec3::ONE).expect("axis");
        assert_eq!(none.sample(Vec3::ZERO).expect("s").radiance, Vec3::ZERO);
        let all = Light::spot(Vec3::Y, axis, 180.0, 3.5, None, Vec3::ONE).expect("axis");
        let back = all.sample(Vec3::new(0.0, 2.0, 0.0)).expect("s").radiance;
        assert!(back.is_finite() && back == Vec3::ZERO);
        assert_eq!(all.sample(Vec3::ZERO).expect("s").radiance, Vec3::ONE);
    }

    #[test]
    fn zero_direction_is_refused() {
        assert!(Light::directional(Vec3::ZERO, Vec3::ONE).is_none());
        assert!(Light::directional(Vec3::splat(f32::NAN), Vec3::ONE).is_none());
    }
}

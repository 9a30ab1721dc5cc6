//! The ranges the lab's numbers must lie in, in one place: the command line,
//! the lesson loader and every `validate()` check against these, so that no
//! value outside them reaches the renderer.
//!
//! Why these limits. Per channel the lecture's sum is at most
//!
//! Lo ≤ ka·Ia·ambient_colour + Σ_lights I·A·(kd·diffuse_colour + ks·specular_colour)
//!
//! because max(0, N·L), the lobes and a spot's cone factor are all ≤ 1, and
//! the 1/d² attenuation A is at most 1/[`MIN_LIGHT_DISTANCE`]² = 10¹² (the
//! renderer treats a light closer than that as that close). With every
//! coefficient ≤ [`MAX_COEFFICIENT`] and every colour channel ≤ [`MAX_COLOR`]
//! one light's term is ≤ 10⁶·10¹²·2·10⁷·10⁶ = 2·10³¹ and the ambient term
//! ≤ 10¹⁹, so an f32 sum (largest finite value 3.4·10³⁸) cannot overflow
//! below 10⁷ lights. Positions are bounded by [`MAX_POSITION`] so that
//! |p − q|² stays far from f32 overflow (10²⁴ ≪ 3.4·10³⁸): beyond about
//! 1.8·10¹⁹ the length of L would be infinite and the light silently dark.

use glam::Vec3;
use serde::{Deserialize, Deserializer};
use std::fmt::Display;

use super::MAX_SHININESS;

/// Largest reflection coefficient ka, kd or ks (and the lab's largest
/// exponent and bump strength, [`MAX_SHININESS`], equal to it).
pub const MAX_COEFFICIENT: f32 = 1e7;

/// Largest colour channel: material colours, light intensities, the
/// ambient light and the background, linear RGB (1 is white).
pub const MAX_COLOR: f32 = 1e6;

/// Largest |coordinate| of a point or spot light's position.
pub const MAX_POSITION: f32 = 1e12;

/// The 1/d² attenuation of point and spot lights uses d ≥ this distance, so
/// it never exceeds 10¹²: a light on the surface stays finite.
pub const MIN_LIGHT_DISTANCE: f32 = 1e-6;

/// ka, kd, ks: finite, 0 to [`MAX_COEFFICIENT`].
#[must_use]
pub fn is_coefficient(v: f32) -> bool {
    v.is_finite() && (0.0..=MAX_COEFFICIENT).contains(&v)
}

/// An exponent (shininess, a spot's falloff): finite, 0 to [`MAX_SHININESS`].
#[must_use]
pub fn is_exponent(v: f32) -> bool {
    v.is_finite() && (0.0..=MAX_SHININESS).contains(&v)
}

/// A colour: every channel finite, 0 to [`MAX_COLOR`].
#[must_use]
pub fn is_color(c: Vec3) -> bool {
    c.is_finite() && c.min_element() >= 0.0 && c.max_element() <= MAX_COLOR
}

/// A light's position: every coordinate finite, |·| ≤ [`MAX_POSITION`].
#[must_use]
pub fn is_position(p: Vec3) -> bool {
    p.is_finite() && p.abs().max_element() <= MAX_POSITION
}

/// A spot's half-angle (or inner half-angle) in degrees: 0 to 180.
#[must_use]
pub fn is_cone_angle(deg: f32) -> bool {
    deg.is_finite() && (0.0..=180.0).contains(&deg)
}

/// What the colour range is called in messages.
pub const COLOR_RANGE: &str = "a colour (r, g, b), each channel finite and from 0 to 1e6";
/// What the coefficient range is called in messages.
pub const COEFFICIENT_RANGE: &str = "a finite number from 0 to 1e7";
/// What the position range is called in messages.
pub const POSITION_RANGE: &str =
    "a position (x, y, z), each coordinate finite and from -1e12 to 1e12";

/// Serde field readers that refuse a value outside its range while the file
/// is read, so the lesson loader reports it at the value's file:line:column
/// (the RON parser's span is the value's own). Each message starts with the
/// field's name. Used as `#[serde(deserialize_with = "…")]`.
pub(crate) mod de {
    use super::*;

    pub(crate) fn read<'de, D, T>(
        d: D,
        field: &str,
        ok: impl Fn(&T) -> bool,
        expected: &str,
    ) -> Result<T, D::Error>
    where
        D: Deserializer<'de>,
        T: Deserialize<'de> + Shown,
    {
        let v = T::deserialize(d)?;
        if ok(&v) {
            Ok(v)
        } else {
            Err(serde::de::Error::custom(format!(
                "{field}: expected {expected}, got {}",
                v.shown()
            )))
        }
    }

    /// A value as a lesson writes it: `(1, -2, 0.5)`, `NaN`, `inf`.
    pub(crate) trait Shown {
        fn shown(&self) -> String;
    }

    impl Shown for f32 {
        fn shown(&self) -> String {
            self.to_string()
        }
    }

    impl Shown for Vec3 {
        fn shown(&self) -> String {
            format!("({}, {}, {})", self.x, self.y, self.z)
        }
    }

    impl<T: Display> Shown for Option<T> {
        fn shown(&self) -> String {
            match self {
                Some(v) => v.to_string(),
                None => "None".into(),
            }
        }
    }

    /// One reader per field, named after it (the name starts the message).
    macro_rules! readers {
        ($($name:ident: $t:ty, $ok:expr, $expected:expr;)*) => {$(
            pub(crate) fn $name<'de, D: serde::Deserializer<'de>>(d: D) -> Result<$t, D::Error> {
                $crate::shade::limits::de::read(d, stringify!($name), $ok, $expected)
            }
        )*};
    }
    pub(crate) use readers;

    readers! {
        ka: f32, |v: &f32| is_coefficient(*v), COEFFICIENT_RANGE;
        kd: f32, |v: &f32| is_coefficient(*v), COEFFICIENT_RANGE;
        ks: f32, |v: &f32| is_coefficient(*v), COEFFICIENT_RANGE;
        shininess: f32, |v: &f32| is_exponent(*v), "a finite number from 0 to 1e7";
        exponent: f32, |v: &f32| is_exponent(*v), "a finite number from 0 to 1e7";
        strength: f32, |v: &f32| is_exponent(*v), "a finite number from 0 to 1e7";
        ambient_color: Vec3, |c: &Vec3| is_color(*c), COLOR_RANGE;
        diffuse_color: Vec3, |c: &Vec3| is_color(*c), COLOR_RANGE;
        specular_color: Vec3, |c: &Vec3| is_color(*c), COLOR_RANGE;
        color: Vec3, |c: &Vec3| is_color(*c), COLOR_RANGE;
        ambient_light: Vec3, |c: &Vec3| is_color(*c), COLOR_RANGE;
        background: Vec3, |c: &Vec3| is_color(*c), COLOR_RANGE;
        position: Vec3, |p: &Vec3| is_position(*p), POSITION_RANGE;
        direction: Vec3, |d: &Vec3| d.is_finite(), "three finite numbers";
        half_angle_deg: f32, |v: &f32| is_cone_angle(*v), "degrees from 0 to 180";
        inner_deg: Option<f32>, |v: &Option<f32>| v.is_none_or(is_cone_angle),
            "degrees from 0 to 180 (and at most half_angle_deg)";
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_keep_the_worst_sum_finite() {
        // One light at the attenuation floor, every factor at its limit.
        let a = 1.0 / (MIN_LIGHT_DISTANCE * MIN_LIGHT_DISTANCE);
        let light = MAX_COLOR * a * (2.0 * MAX_COEFFICIENT * MAX_COLOR);
        let ambient = MAX_COEFFICIENT * MAX_COLOR * MAX_COLOR;
        assert!(light.is_finite() && light < 1e32, "{light:e}");
        assert!((ambient + 1e6 * light).is_finite());
        assert!(is_position(Vec3::splat(MAX_POSITION)));
        let far = Vec3::splat(MAX_POSITION) * 2.0;
        assert!(far.length().is_finite(), "lengths stay finite");
    }

    #[test]
    fn predicates_refuse_nan_and_infinity() {
        for v in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -1e-30] {
            assert!(!is_coefficient(v) && !is_exponent(v) && !is_cone_angle(v));
            assert!(!is_color(Vec3::new(1.0, v, 1.0)));
        }
        assert!(!is_coefficient(1.000_001e7));
        assert!(!is_color(Vec3::splat(1.000_001e6)));
        assert!(!is_position(Vec3::new(0.0, -1.000_001e12, 0.0)));
        assert!(is_cone_angle(0.0) && is_cone_angle(180.0) && !is_cone_angle(180.000_02));
    }
}

//! The scene numbers a lesson lets a student change, read and written by
//! [`ParamKind`]: one mapping shared by the checker, the app and the log.

use super::schema::ParamKind;
use crate::render::Scene;
use crate::shade::brdf::Brdf;
use crate::shade::{Light, az_el_to_dir, dir_to_az_el};
use glam::Vec3;

/// The first light's direction from the origin (toward the light).
fn light_dir(scene: &Scene) -> Option<Vec3> {
    match *scene.lights.first()? {
        Light::Directional { direction, .. } => Some(direction),
        Light::Point { position, .. } | Light::Spot { position, .. } => position.try_normalize(),
    }
}

/// The current value of `kind` in `scene`; `None` when the scene has no
/// such number (no light, no spot, no bump map, another BRDF…).
#[must_use]
pub fn get(scene: &Scene, kind: ParamKind) -> Option<f32> {
    let m = &scene.material;
    let spot = || {
        scene.lights.iter().find_map(|l| match *l {
            Light::Spot {
                half_angle_deg,
                exponent,
                ..
            } => Some((half_angle_deg, exponent)),
            _ => None,
        })
    };
    Some(match kind {
        ParamKind::Ka => m.ka,
        ParamKind::Kd => m.kd,
        ParamKind::Ks => m.ks,
        ParamKind::Shininess => m.shininess,
        ParamKind::LightAz => dir_to_az_el(light_dir(scene)?).0,
        ParamKind::LightEl => dir_to_az_el(light_dir(scene)?).1,
        ParamKind::ViewAz => scene.camera.view_az,
        ParamKind::ViewEl => scene.camera.view_el,
        ParamKind::SpotAngle => spot()?.0,
        ParamKind::SpotExponent => spot()?.1,
        ParamKind::BumpStrength => scene.object.bump.as_ref()?.strength,
        ParamKind::ScaleY => scene.object.scale.y,
        ParamKind::Day => scene.object.earth_day? as f32,
        ParamKind::Sigma => match scene.brdf? {
            Brdf::OrenNayar { sigma, .. } => sigma,
            _ => return None,
        },
        ParamKind::Alpha => match scene.brdf? {
            Brdf::CookTorrance { alpha, .. } => alpha,
            _ => return None,
        },
        ParamKind::AlphaX => match scene.brdf? {
            Brdf::Ward { alpha_x, .. } => alpha_x,
            _ => return None,
        },
        ParamKind::AlphaY => match scene.brdf? {
            Brdf::Ward { alpha_y, .. } => alpha_y,
            _ => return None,
        },
    })
}

/// Sets `kind` in `scene` to `value`; returns whether the scene has it.
/// Light angles keep a positioned light's distance from the origin.
pub fn set(scene: &mut Scene, kind: ParamKind, value: f32) -> bool {
    let m = &mut scene.material;
    match kind {
        ParamKind::Ka => m.ka = value,
        ParamKind::Kd => m.kd = value,
        ParamKind::Ks => m.ks = value,
        ParamKind::Shininess => m.shininess = value,
        ParamKind::LightAz | ParamKind::LightEl => {
            let Some(dir) = light_dir(scene) else {
                return false;
            };
            let (mut az, mut el) = dir_to_az_el(dir);
            if kind == ParamKind::LightAz {
                az = value;
            } else {
                el = value;
            }
            let d = az_el_to_dir(az, el);
            match scene.lights.first_mut() {
                Some(Light::Directional { direction, .. }) => *direction = d,
                Some(Light::Point { position, .. } | Light::Spot { position, .. }) => {
                    *position = d * position.length();
                }
                None => return false,
            }
        }
        ParamKind::ViewAz => scene.camera.view_az = value,
        ParamKind::ViewEl => scene.camera.view_el = value,
        ParamKind::SpotAngle | ParamKind::SpotExponent => {
            let Some(Light::Spot {
                half_angle_deg,
                exponent,
                inner_deg,
                ..
            }) = scene
                .lights
                .iter_mut()
                .find(|l| matches!(l, Light::Spot { .. }))
            else {
                return false;
            };
            if kind == ParamKind::SpotAngle {
                *half_angle_deg = value;
                // The smooth edge stays inside the cone.
                if let Some(inner) = inner_deg {
                    *inner = inner.min(value);
                }
            } else {
                *exponent = value;
            }
        }
        ParamKind::BumpStrength => match &mut scene.object.bump {
            Some(b) => b.strength = value,
            None => return false,
        },
        ParamKind::ScaleY => scene.object.scale.y = value,
        ParamKind::Day => match &mut scene.object.earth_day {
            Some(d) => *d = value.round().clamp(1.0, 366.0) as u32,
            None => return false,
        },
        ParamKind::Sigma | ParamKind::Alpha | ParamKind::AlphaX | ParamKind::AlphaY => {
            match (&mut scene.brdf, kind) {
                (Some(Brdf::OrenNayar { sigma, .. }), ParamKind::Sigma) => *sigma = value,
                (Some(Brdf::CookTorrance { alpha, .. }), ParamKind::Alpha) => *alpha = value,
                (Some(Brdf::Ward { alpha_x, .. }), ParamKind::AlphaX) => *alpha_x = value,
                (Some(Brdf::Ward { alpha_y, .. }), ParamKind::AlphaY) => *alpha_y = value,
                _ => return false,
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_then_get_round_trips() {
        let mut s = Scene::default();
        for (kind, v) in [
            (ParamKind::Ka, 0.3),
            (ParamKind::Shininess, 64.0),
            (ParamKind::LightAz, 30.0),
            (ParamKind::LightEl, 20.0),
            (ParamKind::ViewEl, 45.0),
            (ParamKind::ScaleY, 0.5),
        ] {
            assert!(set(&mut s, kind, v));
            let got = get(&s, kind).expect("present");
            assert!((got - v).abs() < 1e-3, "{kind:?}: {got}");
        }
        assert_eq!(get(&s, ParamKind::SpotAngle), None);
        assert!(!set(&mut s, ParamKind::Sigma, 0.3));
    }
}

//! What the toolbox renderer draws: the lab sphere scaled into an ellipsoid
//! (optionally as a triangle mesh, bump- or normal-mapped), and the ground
//! plane it stands on.

use crate::shade::limits::{self, is_exponent};
use glam::{DVec3, Vec3};
use serde::{Deserialize, Serialize};

use super::camera::Ray;
use super::mesh::Shading;

/// The normal-map name that means "baked from the exact sphere".
pub const HIGH_POLY: &str = "high-poly";

/// The height of the ground plane: the unit sphere stands on it.
pub const PLANE_Y: f64 = -1.0;

/// Largest accepted scale factor (and the reciprocal of the smallest).
pub const MAX_SCALE: f32 = 1e6;

/// A scale factor: finite, 1/[`MAX_SCALE`] to [`MAX_SCALE`].
#[must_use]
pub fn is_scale(v: f32) -> bool {
    v.is_finite() && (1.0 / MAX_SCALE..=MAX_SCALE).contains(&v)
}

mod de {
    use super::is_scale;
    use glam::Vec3;
    crate::shade::limits::de::readers! {
        scale: Vec3, |s: &Vec3| s.to_array().into_iter().all(is_scale),
            "three factors (sx, sy, sz), each from 1e-6 to 1e6";
    }
}

/// How normals follow the model matrix M = diag(sx, sy, sz).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum NormalTransform {
    /// The normal matrix (M⁻¹)ᵀ: normals stay perpendicular to the surface.
    #[default]
    InverseTranspose,
    /// M itself, the mistake the lecture's WebGL listing warns about: under
    /// non-uniform scale the "normals" lean away from the true ones.
    ModelMatrix,
}

impl NormalTransform {
    /// The command-line spelling.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            NormalTransform::InverseTranspose => "inverse-transpose",
            NormalTransform::ModelMatrix => "model-matrix",
        }
    }
}

impl std::str::FromStr for NormalTransform {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        [
            NormalTransform::InverseTranspose,
            NormalTransform::ModelMatrix,
        ]
        .into_iter()
        .find(|t| t.name() == s)
        .ok_or_else(|| format!("expected inverse-transpose or model-matrix, got '{s}'"))
    }
}

/// A tessellated sphere in place of the exact one (see [`super::mesh`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshSpec {
    /// `uv:N` or `ico:N`.
    pub mesh: String,
    #[serde(default)]
    pub shading: Shading,
    /// Renormalise the interpolated normal (Phong shading); `false` shows
    /// the darkening between vertices that skipping it causes.
    #[serde(default = "yes")]
    pub renormalize: bool,
}

fn yes() -> bool {
    true
}

/// A height map that perturbs the normal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BumpSpec {
    /// `bumps`, `ridges`, `noise`, or a PNG file under `assets/`.
    pub source: String,
    /// How far the height moves the surface, in object units, 0 ..= 10⁷.
    #[serde(deserialize_with = "limits::de::strength")]
    pub strength: f32,
}

/// A tangent-space normal map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NormalMapSpec {
    /// A PNG file (a path that exists, or one under `assets/`), or
    /// [`HIGH_POLY`]: the exact sphere's normals, as a normal map baked from
    /// the high-polygon model gives a low-polygon mesh.
    pub file: String,
    /// Green means −Y (DirectX) rather than +Y (OpenGL).
    #[serde(default)]
    pub y_down: bool,
}

/// The object: the unit sphere under a model matrix, and how it is drawn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[serde(default)]
pub struct Object {
    /// The model matrix diag(sx, sy, sz); (1, 1, 1) is the lab sphere.
    /// Each factor in 10⁻⁶ ..= 10⁶ ([`MAX_SCALE`]).
    #[serde(deserialize_with = "de::scale")]
    pub scale: Vec3,
    /// How the normals are transformed.
    pub normals: NormalTransform,
    /// Draw a triangle mesh instead of the exact sphere.
    pub mesh: Option<MeshSpec>,
    /// Perturb the normal by a height map.
    pub bump: Option<BumpSpec>,
    /// Perturb the normal by a tangent-space normal map.
    pub normal_map: Option<NormalMapSpec>,
    /// An albedo texture (a PNG, sRGB-encoded, decoded to linear on load)
    /// on the sphere's (u, v), multiplying the ambient and diffuse colours.
    pub texture: Option<String>,
    /// Draw the sphere as the Earth on this day of the year (1 ..= 366):
    /// the axis tilted 23.44° and a latitude graticule.
    pub earth_day: Option<u32>,
}

impl Default for Object {
    fn default() -> Self {
        Self {
            scale: Vec3::ONE,
            normals: NormalTransform::default(),
            mesh: None,
            bump: None,
            normal_map: None,
            texture: None,
            earth_day: None,
        }
    }
}

impl Object {
    /// The exact, undecorated unit sphere.
    #[must_use]
    pub fn is_plain_sphere(&self) -> bool {
        *self == Object::default()
    }

    /// Checks the numbers; the message names the offending field.
    pub fn validate(&self) -> Result<(), String> {
        let s = self.scale;
        if !s.to_array().into_iter().all(is_scale) {
            return Err(format!(
                "scale factors must be in 1e-6 ..= 1e6, got {},{},{}",
                s.x, s.y, s.z
            ));
        }
        if let Some(b) = &self.bump
            && !is_exponent(b.strength)
        {
            return Err(format!(
                "bump strength must be in 0 ..= 1e7, got {}",
                b.strength
            ));
        }
        if let Some(day) = self.earth_day
            && !(1..=366).contains(&day)
        {
            return Err(format!("day of the year must be in 1 ..= 366, got {day}"));
        }
        Ok(())
    }

    /// The scale as f64.
    #[must_use]
    pub fn scale64(&self) -> DVec3 {
        self.scale.as_dvec3()
    }
}

/// The first hit of `ray` with the ellipsoid |p/s| = 1 at t > 0: the ray
/// parameter and the point u = p/s on the unit sphere.
///
/// Solved from the ray's closest approach to the centre (in the sphere's
/// frame) so a far camera does not cancel digits away.
#[must_use]
pub fn hit_ellipsoid(ray: &Ray, scale: DVec3) -> Option<(f64, DVec3)> {
    let o = ray.origin / scale;
    let d = ray.dir / scale;
    let a = d.length_squared();
    let t0 = -o.dot(d) / a;
    let closest = o + d * t0;
    let disc = (1.0 - closest.length_squared()) / a;
    if disc.is_nan() || disc < 0.0 {
        return None;
    }
    let half = disc.sqrt();
    let t = if t0 - half > 0.0 {
        t0 - half
    } else {
        t0 + half
    };
    if t.is_nan() || t <= 0.0 {
        return None;
    }
    let u = (o + d * t).normalize();
    Some((t, u))
}

/// The hit of `ray` with the ground plane y = −1 at t > 0.
#[must_use]
pub fn hit_plane(ray: &Ray) -> Option<f64> {
    let t = (PLANE_Y - ray.origin.y) / ray.dir.y;
    (t > 0.0 && t.is_finite()).then_some(t)
}

/// The normal of the ellipsoid at unit-sphere point `u`, as `transform`
/// makes it: for the sphere's normal u, (M⁻¹)ᵀu = u/s (right), or Mu = s·u
/// (wrong).
#[must_use]
pub fn ellipsoid_normal(u: DVec3, scale: DVec3, transform: NormalTransform) -> DVec3 {
    let n = match transform {
        NormalTransform::InverseTranspose => u / scale,
        NormalTransform::ModelMatrix => u * scale,
    };
    n.try_normalize().unwrap_or(u)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The analytic ellipsoid normal is the gradient of x²/a² + y²/b² + z²/c²:
    /// (x/a², y/b², z/c²), normalised. The normal matrix reproduces it; the
    /// model matrix does not.
    #[test]
    fn normal_matrix_gives_the_gradient() {
        let s = DVec3::new(2.0, 0.5, 1.0);
        let mut worst_wrong: f64 = 0.0;
        for k in 0..200 {
            let (a, b) = (k as f64 * 0.37, k as f64 * 0.11);
            let u = DVec3::new(a.cos() * b.cos(), b.sin(), a.sin() * b.cos());
            let p = u * s;
            let grad = (p / (s * s)).normalize();
            let right = ellipsoid_normal(u, s, NormalTransform::InverseTranspose);
            assert!((right - grad).length() < 1e-12);
            let wrong = ellipsoid_normal(u, s, NormalTransform::ModelMatrix);
            worst_wrong = worst_wrong.max((wrong - grad).length());
        }
        assert!(
            worst_wrong > 0.5,
            "the model matrix is visibly wrong: {worst_wrong}"
        );
    }

    #[test]
    fn far_rays_hit_tiny_and_huge_ellipsoids() {
        for s in [1e-6, 1.0, 1e6] {
            let scale = DVec3::new(s, 1.0, 1.0);
            let ray = Ray {
                origin: DVec3::new(0.0, 0.0, 4e6 + 10.0),
                dir: -DVec3::Z,
            };
            let (t, u) = hit_ellipsoid(&ray, scale).expect("on axis");
            assert!((t - (4e6 + 9.0)).abs() < 1e-6, "{t}");
            assert!((u - DVec3::Z).length() < 1e-9);
        }
        let miss = Ray {
            origin: DVec3::new(1.01, 0.0, 5.0),
            dir: -DVec3::Z,
        };
        assert!(hit_ellipsoid(&miss, DVec3::ONE).is_none());
        let inside = Ray {
            origin: DVec3::ZERO,
            dir: DVec3::X,
        };
        assert_eq!(hit_ellipsoid(&inside, DVec3::ONE).map(|h| h.0), Some(1.0));
    }

    #[test]
    fn plane_is_hit_from_above() {
        let down = Ray {
            origin: DVec3::new(0.0, 3.0, 0.0),
            dir: -DVec3::Y,
        };
        assert_eq!(hit_plane(&down), Some(4.0));
        let level = Ray {
            origin: DVec3::ZERO,
            dir: DVec3::X,
        };
        assert_eq!(hit_plane(&level), None);
    }
}

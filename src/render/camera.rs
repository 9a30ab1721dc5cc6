//! The camera: an orbiting orthographic or perspective view of the origin.
//!
//! The default is the lab sphere's view (see `view.rs`): orthographic, looking
//! down −z, the image covering x, y ∈ [−extent, extent] with extent 1.1.
//! `view_az`, `view_el` place the camera with the light's convention
//! (azimuth about +z from +x toward +y, elevation from the xy-plane, 90° =
//! on +z), so `--view 0,90` is the default. The image's up is world +y
//! projected onto the image plane (−z when looking straight down the y axis
//! from above, +z from below), so the ground plane y = −1 stays at the
//! bottom of every view that can see it.
//!
//! Under perspective the camera sits at the distance where the plane through
//! the origin facing it spans the same [−extent, extent] square, so switching
//! projection keeps the sphere's framing.

use crate::shade::az_el_to_dir;
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// How the scene is seen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[serde(default)]
pub struct Camera {
    /// Azimuth of the camera's direction from the origin, degrees.
    #[serde(deserialize_with = "de::view_az")]
    pub view_az: f32,
    /// Elevation of the camera's direction from the xy-plane, degrees.
    #[serde(deserialize_with = "de::view_el")]
    pub view_el: f32,
    /// Full vertical field of view in degrees, in (0, 180); `None` is
    /// orthographic.
    #[serde(deserialize_with = "de::fov_deg")]
    pub fov_deg: Option<f32>,
    /// Half the side of the square the image covers at the origin; > 0.
    #[serde(deserialize_with = "de::extent")]
    pub extent: f32,
}

/// The fields' ranges, refused while a lesson is read (see
/// [`crate::shade::limits`]); [`Camera::validate`] checks the same.
mod de {
    crate::shade::limits::de::readers! {
        view_az: f32, |v: &f32| v.is_finite(), "a finite angle in degrees";
        view_el: f32, |v: &f32| v.is_finite(), "a finite angle in degrees";
        fov_deg: Option<f32>, |v: &Option<f32>| v.is_none_or(|f| f > 0.0 && f < 180.0),
            "degrees greater than 0 and less than 180";
        extent: f32, |v: &f32| v.is_finite() && *v > 0.0, "a finite number > 0";
    }
}

impl Default for Camera {
    fn default() -> Self {
        Self {
            view_az: 0.0,
            view_el: 90.0,
            fov_deg: None,
            extent: super::view::EXTENT as f32,
        }
    }
}

/// A ray: origin and unit direction, in f64 so a far camera loses nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    pub origin: DVec3,
    pub dir: DVec3,
}

impl Ray {
    /// The point at parameter `t`.
    #[must_use]
    pub fn at(&self, t: f64) -> DVec3 {
        self.origin + self.dir * t
    }
}

/// A point projected onto the image plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projected {
    /// Image-plane coordinates, in [−extent, extent] across the image.
    pub x: f64,
    pub y: f64,
    /// Distance in front of the camera along its forward axis: what a depth
    /// buffer compares and what perspective-correct interpolation divides by.
    pub depth: f64,
}

/// The camera's frame, derived once per render.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraFrame {
    /// Unit vector from the origin toward the camera.
    pub back: DVec3,
    pub right: DVec3,
    pub up: DVec3,
    /// Distance of the eye (perspective) or of the ray origins (orthographic)
    /// from the origin.
    pub distance: f64,
    pub perspective: bool,
    pub extent: f64,
}

impl Camera {
    /// Whether this is the lab sphere's fixed view, which the exact renderer
    /// handles.
    #[must_use]
    pub fn is_lab_view(&self) -> bool {
        self.fov_deg.is_none()
            && self.extent == super::view::EXTENT as f32
            && (az_el_to_dir(self.view_az, self.view_el).as_dvec3() - DVec3::Z).length() < 1e-7
    }

    /// Checks the numbers; the message names the offending field.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.view_az.is_finite() && self.view_el.is_finite()) {
            return Err(format!(
                "view angles must be finite, got {},{}",
                self.view_az, self.view_el
            ));
        }
        if let Some(f) = self.fov_deg
            && !(f > 0.0 && f < 180.0)
        {
            return Err(format!(
                "field of view must be in (0, 180) degrees, got {f}"
            ));
        }
        if !(self.extent.is_finite() && self.extent > 0.0) {
            return Err(format!("view extent must be > 0, got {}", self.extent));
        }
        Ok(())
    }

    /// The camera's frame. `reach` is a radius that holds all bounded
    /// geometry, so orthographic rays start outside it.
    #[must_use]
    pub fn frame(&self, reach: f64) -> CameraFrame {
        let back = {
            let (az, el) = (
                f64::from(self.view_az).to_radians(),
                f64::from(self.view_el).to_radians(),
            );
            DVec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin())
        };
        // Gram–Schmidt of world +y against `back`, written out so that
        // 1 − back.y² does not cancel: (−b_y·b_x, b_x² + b_z², −b_y·b_z).
        // Straight down (or up) the y axis, ∓z takes +y's place.
        let b = back;
        let up = DVec3::new(-b.y * b.x, b.x * b.x + b.z * b.z, -b.y * b.z);
        let up = if up.length() > 1e-12 {
            up.normalize()
        } else {
            let hint = if b.y > 0.0 { -DVec3::Z } else { DVec3::Z };
            (hint - hint.dot(b) * b).normalize()
        };
        let right = up.cross(back);
        let extent = f64::from(self.extent);
        let (distance, perspective) = match self.fov_deg {
            Some(fov) => (extent / (f64::from(fov).to_radians() / 2.0).tan(), true),
            None => (4.0 * reach.max(1.0) + 10.0, false),
        };
        CameraFrame {
            back,
            right,
            up,
            distance,
            perspective,
            extent,
        }
    }
}

impl CameraFrame {
    /// The eye (perspective) or the ray origin behind the image centre.
    #[must_use]
    pub fn eye(&self) -> DVec3 {
        self.back * self.distance
    }

    /// The ray through image-plane point (x, y).
    #[must_use]
    pub fn ray(&self, x: f64, y: f64) -> Ray {
        let q = self.right * x + self.up * y;
        if self.perspective {
            let eye = self.eye();
            Ray {
                origin: eye,
                dir: (q - eye).normalize(),
            }
        } else {
            Ray {
                origin: q + self.eye(),
                dir: -self.back,
            }
        }
    }

    /// The unit vector from `p` toward the viewer (the lecture's V).
    #[must_use]
    pub fn view_dir(&self, p: DVec3) -> DVec3 {
        if self.perspective {
            (self.eye() - p).try_normalize().unwrap_or(self.back)
        } else {
            self.back
        }
    }

    /// Projects a world point; `None` when it is not in front of the camera.
    #[must_use]
    pub fn project(&self, p: DVec3) -> Option<Projected> {
        let rel = p - self.eye();
        let depth = -rel.dot(self.back);
        if depth.is_nan() || depth <= 0.0 {
            return None;
        }
        let (x, y) = if self.perspective {
            let s = self.distance / depth;
            (rel.dot(self.right) * s, rel.dot(self.up) * s)
        } else {
            (p.dot(self.right), p.dot(self.up))
        };
        Some(Projected { x, y, depth })
    }

    /// Image-plane x of column edge `i` of a `width`-column grid.
    #[must_use]
    pub fn x_edge(&self, i: f64, width: usize) -> f64 {
        -self.extent + 2.0 * self.extent * i / width as f64
    }

    /// Image-plane y of row edge `j` of a `height`-row grid.
    #[must_use]
    pub fn y_edge(&self, j: f64, height: usize) -> f64 {
        self.extent - 2.0 * self.extent * j / height as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_the_lab_view() {
        let cam = Camera::default();
        assert!(cam.is_lab_view());
        let f = cam.frame(1.0);
        assert!((f.back - DVec3::Z).length() < 1e-15);
        assert!((f.right - DVec3::X).length() < 1e-15);
        assert!((f.up - DVec3::Y).length() < 1e-15);
        let r = f.ray(0.3, -0.2);
        assert!((r.dir + DVec3::Z).length() < 1e-15);
        let p = r.at(r.origin.z);
        assert!((p - DVec3::new(0.3, -0.2, 0.0)).length() < 1e-12);
    }

    #[test]
    fn projection_inverts_the_ray() {
        for fov in [None, Some(40.0)] {
            let cam = Camera {
                view_az: 70.0,
                view_el: 25.0,
                fov_deg: fov,
                ..Camera::default()
            };
            let f = cam.frame(1.0);
            let r = f.ray(0.4, 0.7);
            let p = r.at(f.distance * 0.9);
            let q = f.project(p).expect("in front");
            assert!(
                (q.x - 0.4).abs() < 1e-9 && (q.y - 0.7).abs() < 1e-9,
                "{q:?}"
            );
            assert!(q.depth > 0.0);
        }
    }

    #[test]
    fn frame_is_orthonormal_even_along_the_y_axis() {
        for (az, el) in [(90.0, 0.0), (-90.0, 0.0), (90.0, 1e-6), (33.0, 12.0)] {
            let f = Camera {
                view_az: az,
                view_el: el,
                ..Camera::default()
            }
            .frame(1.0);
            for (a, b) in [(f.back, f.right), (f.back, f.up), (f.right, f.up)] {
                assert!(a.dot(b).abs() < 1e-9);
            }
            assert!(
                (f.right.cross(f.up) - f.back).length() < 1e-9,
                "right-handed"
            );
        }
    }
}

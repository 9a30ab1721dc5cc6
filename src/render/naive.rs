//! The naive reference loop: the baseline every speed figure is a ratio to.
//!
//! Single-threaded, scalar f32, `powf` for the lobes, no hoisting: one sample
//! per pixel in centre mode, a fixed 4×4 grid per pixel in aa mode. It is how
//! a first renderer is usually written, and it is what the benches beat.

use super::view::{pixel_centre, x_edge, y_edge};
use super::{Film, PixelMode, RenderSettings, Scene};
use crate::shade::{Light, Model};
use glam::Vec3;

/// Lo at image point (x, y) the textbook way: dot products and `powf`.
fn naive_radiance(scene: &Scene, x: f32, y: f32) -> Vec3 {
    let r2 = x * x + y * y;
    if r2 > 1.0 {
        return scene.background;
    }
    let m = &scene.material;
    let n = Vec3::new(x, y, (1.0 - r2).sqrt());
    let v = Vec3::Z;
    let mut lo = m.ka * scene.ambient_light * m.ambient_color;
    for light in &scene.lights {
        let (l, color) = match *light {
            Light::Directional { direction, color } => (direction, color),
            Light::Point { position, color } => ((position - n).normalize_or_zero(), color),
            Light::Spot { .. } => match light.sample(n) {
                Some(s) => (s.wi, s.radiance),
                None => continue,
            },
        };
        let lambertian = n.dot(l).max(0.0);
        let mut specular = 0.0;
        if lambertian > 0.0 {
            let cos = match scene.model {
                Model::Lambert => 0.0,
                Model::Phong => (2.0 * n.dot(l) * n - l).dot(v).max(0.0),
                Model::BlinnPhong => n.dot((l + v).normalize_or_zero()).max(0.0),
            };
            if scene.model != Model::Lambert {
                specular = cos.powf(m.shininess);
            }
        }
        lo += color * (m.kd * lambertian * m.diffuse_color + m.ks * specular * m.specular_color);
    }
    lo
}

/// Renders with the naive loop into a new film.
#[must_use]
pub fn render_naive(scene: &Scene, settings: &RenderSettings) -> Film {
    let (w, h) = (settings.width, settings.height);
    let mut film = Film::new(w, h);
    for j in 0..h {
        for i in 0..w {
            let lo = match settings.pixel {
                PixelMode::Centre => {
                    let (x, y) = pixel_centre(i, j, w, h);
                    naive_radiance(scene, x as f32, y as f32)
                }
                PixelMode::Aa => {
                    let mut sum = Vec3::ZERO;
                    for sy in 0..4 {
                        for sx in 0..4 {
                            let x = x_edge(i as f64 + (sx as f64 + 0.5) / 4.0, w);
                            let y = y_edge(j as f64 + (sy as f64 + 0.5) / 4.0, h);
                            sum += naive_radiance(scene, x as f32, y as f32);
                        }
                    }
                    sum / 16.0
                }
            };
            film.set(i, j, lo.to_array());
        }
    }
    film
}

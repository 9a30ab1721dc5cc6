//! From a scene to a linear film: the lab-sphere renderer.

mod adaptive;
pub mod camera;
mod clip;
pub mod diagram;
pub mod export;
mod film;
mod frame;
mod geometry;
mod green;
pub mod inspect;
mod kernel;
pub mod mesh;
mod naive;
pub mod overlay;
pub mod ptm;
mod renderer;
mod scene;
mod settings;
pub mod slides;
mod terminator;
mod terms;
pub mod texture;
mod toolbox;
pub mod view;

pub use film::{Film, FilmError, FilmFormat, srgb_decode, srgb_encode, srgb8, srgb8_exact};
pub use geometry::{
    BumpSpec, HIGH_POLY, MAX_SCALE, MeshSpec, NormalMapSpec, NormalTransform, Object, PLANE_Y,
    is_scale,
};
pub use inspect::{Inspection, Inspector, inspect};
pub use naive::render_naive;
pub use renderer::{RenderStats, Renderer};
pub use scene::Scene;
pub use settings::{DEFAULT_TOLERANCE, MAX_SIZE, PixelMode, RenderSettings};
pub use terms::TermPasses;
pub use toolbox::{
    EdgeQuality, MAX_GRID, PLANE_MATERIAL, REFINE_BEND, REFINE_EDGE_JUMP, REFINE_SPREAD, Refine,
    Surface, assets_dir, check_assets, supersample, supersample_edges,
};

/// Renders `scene` into a new film: the pure convenience over [`Renderer`]
/// for tests and the command line.
#[must_use]
pub fn render(scene: &Scene, settings: &RenderSettings) -> Film {
    let mut film = Film::new(settings.width, settings.height);
    let _ = Renderer::new().render_into(scene, settings, &mut film);
    film
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shade::{Light, ShadingPoint, radiance};
    use glam::Vec3;

    /// The renderer's SIMD kernel and the scalar `shade::radiance` are the
    /// same function: centre mode agrees with it at every pixel centre.
    #[test]
    fn centre_mode_is_the_scalar_shading_function() {
        let mut scene = Scene {
            lights: vec![
                Light::from_az_el(135.0, 45.0, Vec3::new(1.0, 0.9, 0.8)),
                Light::Point {
                    position: Vec3::new(-2.0, 1.0, 3.0),
                    color: Vec3::new(0.2, 0.3, 0.9),
                },
            ],
            ..Scene::default()
        };
        for model in crate::Model::ALL {
            scene.model = model;
            let settings = RenderSettings::new(40, 30).with_pixel(PixelMode::Centre);
            let film = render(&scene, &settings);
            for j in 0..30 {
                for i in 0..40 {
                    let (x, y) = view::pixel_centre(i, j, 40, 30);
                    let (x, y) = (x as f32, y as f32);
                    let r2 = x * x + y * y;
                    let expect = if r2 > 1.0 {
                        scene.background
                    } else {
                        let n = Vec3::new(x, y, (1.0 - r2).sqrt());
                        let p = ShadingPoint {
                            p: n,
                            n,
                            v: Vec3::Z,
                        };
                        radiance(
                            &scene.material,
                            model,
                            &scene.lights,
                            scene.ambient_light,
                            &p,
                        )
                    };
                    let got = Vec3::from(film.get(i, j));
                    assert!(
                        (got - expect).abs().max_element() < 2e-6,
                        "{model} ({i},{j}): {got} vs {expect}"
                    );
                }
            }
        }
    }

    /// The output does not depend on the number of threads, on the term
    /// path (directional lights) and the general one (a point light).
    #[test]
    fn identical_for_any_thread_count() {
        let settings = RenderSettings::new(200, 150);
        let with = |scene: &Scene, threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            pool.install(|| render(scene, &settings))
        };
        let directional = Scene {
            model: crate::Model::Phong,
            ..Scene::default()
        };
        let point = Scene {
            lights: vec![Light::Point {
                position: Vec3::new(-2.0, 1.0, 3.0),
                color: Vec3::ONE,
            }],
            ..Scene::default()
        };
        for scene in [&directional, &point] {
            let one = with(scene, 1);
            assert_eq!(one, with(scene, 2));
            assert_eq!(one, with(scene, 5));
        }
    }
}

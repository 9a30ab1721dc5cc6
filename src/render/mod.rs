//! From a scene to a linear film: the lab-sphere renderer.

mod adaptive;
mod film;
mod frame;
mod kernel;
mod naive;
mod renderer;
mod scene;
mod settings;
pub mod view;

pub use film::{Film, FilmError, FilmFormat, srgb_decode, srgb_encode, srgb8};
pub use naive::render_naive;
pub use renderer::{RenderStats, Renderer};
pub use scene::Scene;
pub use settings::{DEFAULT_TOLERANCE, MAX_SIZE, PixelMode, RenderSettings};

/// Renders `scene` into a new film: the pure convenience over [`Renderer`]
/// for tests and the command line.
#[must_use]
pub fn render(scene: &Scene, settings: &RenderSettings) -> Film {
    let mut film = Film::new(settings.width, settings.height);
    let _ = Renderer::new().render_into(scene, settings, &mut film);
    film
}

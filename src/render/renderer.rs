//! TEMPORARY: replaced by the adaptive renderer in this same change.
use super::{Film, RenderSettings, Scene, render_naive};

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RenderStats {
    pub samples: u64,
    pub hard_pixels: u64,
}

#[derive(Debug, Default)]
pub struct Renderer {}

impl Renderer {
    pub fn new() -> Self {
        Self {}
    }
    pub fn invalidate(&mut self) {}
    pub fn render_into(&mut self, scene: &Scene, settings: &RenderSettings, film: &mut Film) -> RenderStats {
        *film = render_naive(scene, settings);
        RenderStats::default()
    }
}

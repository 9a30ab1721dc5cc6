//! How a scene becomes pixels.

use serde::{Deserialize, Serialize};

/// The largest image side the lab renders.
pub const MAX_SIZE: usize = 16_384;

/// What one pixel's value means. Both are linear radiance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum PixelMode {
    /// Lo evaluated exactly at the pixel centre: one sample, as a fragment
    /// shader does. Aliased at edges, exact where it samples.
    Centre,
    /// The box-filtered average (1/area)·∫ Lo over the pixel's square, to
    /// within [`RenderSettings::tolerance`].
    #[default]
    Aa,
}

impl std::str::FromStr for PixelMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "centre" | "center" => Ok(Self::Centre),
            "aa" => Ok(Self::Aa),
            _ => Err(format!("expected centre (or center) or aa, got '{s}'")),
        }
    }
}

impl std::fmt::Display for PixelMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Centre => "centre",
            Self::Aa => "aa",
        })
    }
}

/// Resolution, pixel definition and the error bound.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RenderSettings {
    /// Image width in pixels, 1 to [`MAX_SIZE`].
    pub width: usize,
    /// Image height in pixels, 1 to [`MAX_SIZE`].
    pub height: usize,
    /// What a pixel's value means.
    pub pixel: PixelMode,
    /// In `Aa` mode, the absolute error per pixel and channel (in radiance,
    /// where 1 is white) that the adaptive sampler aims to stay under.
    pub tolerance: f32,
}

/// The default aa error bound: well under one 8-bit step anywhere, so the
/// PNG equals the correctly rounded sRGB of the exact image almost everywhere.
pub const DEFAULT_TOLERANCE: f32 = 1e-5;

impl RenderSettings {
    /// A `width`×`height` aa render at the default tolerance.
    #[must_use]
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            pixel: PixelMode::Aa,
            tolerance: DEFAULT_TOLERANCE,
        }
    }

    /// The same with another pixel mode.
    #[must_use]
    pub fn with_pixel(self, pixel: PixelMode) -> Self {
        Self { pixel, ..self }
    }

    /// Checks the sizes and the tolerance.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [("width", self.width), ("height", self.height)] {
            if v == 0 || v > MAX_SIZE {
                return Err(format!("{name} must be 1 to {MAX_SIZE} pixels, got {v}"));
            }
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(format!("tolerance must be > 0, got {}", self.tolerance));
        }
        Ok(())
    }
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self::new(512, 512)
    }
}

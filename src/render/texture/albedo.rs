//! Albedo (colour) textures: stored sRGB-encoded, used linear.

use super::{TextureError, bilinear_taps, check_size, open_image};
use crate::render::srgb_decode;
use glam::{Vec2, Vec3};
use std::path::Path;

/// A W×H colour texture of linear albedo in [0, 1]³.
///
/// Colour images are sRGB-encoded, so a PNG's value k decodes to
/// srgb_decode(k/255) (IEC 61966-2-1) on load: k = 188 is albedo ≈ 0.5, not
/// 0.737. Filtering happens after the decode, in linear space, as a GPU's
/// sRGB texture formats do.
#[derive(Debug, Clone, PartialEq)]
pub struct AlbedoTexture {
    width: usize,
    height: usize,
    texels: Vec<Vec3>,
}

impl AlbedoTexture {
    /// A texture of linear texels, row-major from the top row, each finite.
    pub fn new(width: usize, height: usize, texels: Vec<Vec3>) -> Result<Self, TextureError> {
        check_size("albedo texture size", width, height)?;
        if texels.len() != width * height {
            return Err(TextureError::Parameter {
                name: "albedo texels",
                expected: "width × height colours",
                got: format!("{} for {width}×{height}", texels.len()),
            });
        }
        if let Some(k) = texels.iter().position(|t| !t.is_finite()) {
            return Err(TextureError::Parameter {
                name: "albedo texels",
                expected: "finite colours",
                got: format!("{} at index {k}", texels[k]),
            });
        }
        Ok(Self {
            width,
            height,
            texels,
        })
    }

    /// Reads a PNG (8- or 16-bit; grey is replicated, alpha ignored) and
    /// decodes it from sRGB to linear. Errors name the file.
    pub fn from_png(path: &Path) -> Result<Self, TextureError> {
        let img = open_image(path)?.to_rgb16();
        let (w, h) = (img.width() as usize, img.height() as usize);
        let decode = |k: u16| srgb_decode(f64::from(k) / 65535.0) as f32;
        let texels = img
            .into_raw()
            .chunks_exact(3)
            .map(|c| Vec3::new(decode(c[0]), decode(c[1]), decode(c[2])))
            .collect();
        Self::new(w, h, texels)
    }

    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// The linear texels, row-major from the top row.
    #[must_use]
    pub fn texels(&self) -> &[Vec3] {
        &self.texels
    }

    /// The bilinearly filtered linear albedo at `uv`.
    #[must_use]
    pub fn sample(&self, uv: Vec2) -> Vec3 {
        bilinear_taps(self.width, self.height, uv)
            .iter()
            .map(|&(k, w)| w * self.texels[k])
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_albedo_is_decoded_from_srgb() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.png");
        image::RgbImage::from_raw(2, 1, vec![188, 0, 255, 128, 128, 128])
            .unwrap()
            .save(&path)
            .unwrap();
        let tex = AlbedoTexture::from_png(&path).unwrap();
        let t = tex.texels();
        // 188 → 0.5029 (sRGB), not 188/255 = 0.737.
        assert!((t[0].x - 0.502_886).abs() < 1e-5, "{}", t[0]);
        assert_eq!((t[0].y, t[0].z), (0.0, 1.0));
        assert!((t[1].x - 0.215_861).abs() < 1e-5, "{}", t[1]);
        // Halfway between the texel centres (u = ½): the mean of the linear values.
        let mid = tex.sample(Vec2::new(0.5, 0.5));
        assert!((mid - (t[0] + t[1]) / 2.0).length() < 1e-6);
        let err = AlbedoTexture::from_png(&dir.path().join("none.png")).unwrap_err();
        assert!(err.to_string().contains("none.png"));
    }
}

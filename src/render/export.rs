//! The current image as a PNG for slides: 8- or 16-bit sRGB, at an
//! exposure, optionally with a transparent background.
//!
//! The transparent background is exact for any pixel filter that is linear
//! in the background (the box filter of `aa` and one `centre` sample): a
//! pixel covering fraction α of the surface has radiance α·S + (1 − α)·B,
//! so two renders, over black and over white, give α = 1 − (W − K) and
//! the surface's own colour S = K/α. The exported pixel is S with alpha α,
//! unpremultiplied, as PNG stores it.

use super::{Film, RenderSettings, Renderer, Scene, srgb_encode};
use glam::Vec3;
use std::path::Path;

/// How an image is exported.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PngOptions {
    /// 8 or 16 bits per channel.
    pub bits: u8,
    /// Where nothing is hit, alpha 0 instead of the scene's background.
    pub transparent: bool,
    /// The radiance is multiplied by this before it is clamped to [0, 1].
    pub exposure: f32,
}

impl Default for PngOptions {
    fn default() -> Self {
        Self {
            bits: 8,
            transparent: false,
            exposure: 1.0,
        }
    }
}

/// Linear RGB and coverage per pixel, row-major from the top row.
#[derive(Debug, Clone, PartialEq)]
pub struct Rgba {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<[f32; 4]>,
}

/// Renders `scene` for export: over its own background (alpha 1), or, when
/// `transparent`, over black and over white to find each pixel's coverage.
pub fn render_rgba(
    scene: &Scene,
    settings: &RenderSettings,
    renderer: &mut Renderer,
    transparent: bool,
) -> Rgba {
    let render = |renderer: &mut Renderer, background: Vec3| {
        let mut s = scene.clone();
        s.background = background;
        let mut film = Film::new(settings.width, settings.height);
        let _ = renderer.render_into(&s, settings, &mut film);
        film
    };
    let (width, height) = (settings.width, settings.height);
    if !transparent {
        let film = render(renderer, scene.background);
        let pixels = film
            .pixels()
            .iter()
            .map(|p| [p[0], p[1], p[2], 1.0])
            .collect();
        return Rgba {
            width,
            height,
            pixels,
        };
    }
    let black = render(renderer, Vec3::ZERO);
    let white = render(renderer, Vec3::ONE);
    Rgba {
        width,
        height,
        pixels: unblend(&black, &white),
    }
}

/// The surface colour and coverage from renders over black and over white.
#[must_use]
pub fn unblend(black: &Film, white: &Film) -> Vec<[f32; 4]> {
    black
        .pixels()
        .iter()
        .zip(white.pixels())
        .map(|(k, w)| {
            // The background's share, averaged over the channels (they
            // agree up to rounding).
            let share = ((w[0] - k[0]) + (w[1] - k[1]) + (w[2] - k[2])) / 3.0;
            let alpha = (1.0 - share).clamp(0.0, 1.0);
            if alpha <= 1e-6 {
                [0.0, 0.0, 0.0, 0.0]
            } else {
                [k[0] / alpha, k[1] / alpha, k[2] / alpha, alpha]
            }
        })
        .collect()
}

/// An sRGB-encoded channel at `max` (255 or 65535), rounded to nearest.
fn encode(v: f32, max: f64) -> f64 {
    if v.is_nan() {
        return 0.0;
    }
    (srgb_encode(f64::from(v)) * max).round()
}

/// Encodes `image` as PNG bytes.
pub fn encode_png(image: &Rgba, options: &PngOptions) -> Result<Vec<u8>, String> {
    let (w, h) = (
        u32::try_from(image.width).map_err(|e| e.to_string())?,
        u32::try_from(image.height).map_err(|e| e.to_string())?,
    );
    if !(options.exposure.is_finite() && options.exposure > 0.0) {
        return Err(format!(
            "exposure: expected a finite number > 0, got {}",
            options.exposure
        ));
    }
    let k = options.exposure;
    let mut out = std::io::Cursor::new(Vec::new());
    let result = match options.bits {
        8 => {
            let data: Vec<u8> = image
                .pixels
                .iter()
                .flat_map(|p| {
                    [
                        encode(p[0] * k, 255.0) as u8,
                        encode(p[1] * k, 255.0) as u8,
                        encode(p[2] * k, 255.0) as u8,
                        (f64::from(p[3].clamp(0.0, 1.0)) * 255.0).round() as u8,
                    ]
                })
                .collect();
            image::RgbaImage::from_raw(w, h, data)
                .ok_or("the image's size does not match its pixels")?
                .write_to(&mut out, image::ImageFormat::Png)
        }
        16 => {
            let data: Vec<u16> = image
                .pixels
                .iter()
                .flat_map(|p| {
                    [
                        encode(p[0] * k, 65535.0) as u16,
                        encode(p[1] * k, 65535.0) as u16,
                        encode(p[2] * k, 65535.0) as u16,
                        (f64::from(p[3].clamp(0.0, 1.0)) * 65535.0).round() as u16,
                    ]
                })
                .collect();
            image::ImageBuffer::<image::Rgba<u16>, _>::from_raw(w, h, data)
                .ok_or("the image's size does not match its pixels")?
                .write_to(&mut out, image::ImageFormat::Png)
        }
        b => return Err(format!("bits: expected 8 or 16, got {b}")),
    };
    result.map_err(|e| e.to_string())?;
    Ok(out.into_inner())
}

/// Renders and writes `scene` as a PNG at `path`.
pub fn export_png(
    scene: &Scene,
    settings: &RenderSettings,
    renderer: &mut Renderer,
    options: &PngOptions,
    path: &Path,
) -> Result<(), String> {
    let image = render_rgba(scene, settings, renderer, options.transparent);
    let bytes = encode_png(&image, options)?;
    std::fs::write(path, bytes).map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::PixelMode;

    fn settings(side: usize) -> RenderSettings {
        let mut s = RenderSettings::new(side, side);
        s.pixel = PixelMode::Aa;
        s
    }

    #[test]
    fn transparent_export_recovers_coverage_and_colour() {
        let scene = Scene::default();
        let mut r = Renderer::new();
        let img = render_rgba(&scene, &settings(64), &mut r, true);
        let mut plain = Film::new(64, 64);
        let _ = r.render_into(&scene, &settings(64), &mut plain);
        // Outside the disk: transparent. At the centre: opaque, the colour
        // the opaque render has. Over a black background, α·S is exactly
        // the opaque render.
        assert_eq!(img.pixels[0][3], 0.0);
        let c = 32 * 64 + 32;
        assert!((img.pixels[c][3] - 1.0).abs() < 1e-5);
        for (p, q) in img.pixels.iter().zip(plain.pixels()) {
            for ch in 0..3 {
                assert!(
                    (p[ch] * p[3] - q[ch]).abs() <= 2e-5 * q[ch].max(1.0),
                    "{p:?} vs {q:?}"
                );
            }
        }
        // The silhouette is partly covered.
        assert!(img.pixels.iter().any(|p| p[3] > 0.05 && p[3] < 0.95));
    }

    #[test]
    fn png_round_trips_at_8_and_16_bits() {
        let scene = Scene::default();
        let mut r = Renderer::new();
        for bits in [8u8, 16] {
            let img = render_rgba(&scene, &settings(32), &mut r, true);
            let bytes = encode_png(
                &img,
                &PngOptions {
                    bits,
                    transparent: true,
                    exposure: 1.0,
                },
            )
            .expect("encodes");
            let back = image::load_from_memory(&bytes).expect("decodes");
            assert_eq!((back.width(), back.height()), (32, 32));
            let rgba16 = back.to_rgba16();
            let centre = rgba16.get_pixel(16, 16);
            let expect = encode(img.pixels[16 * 32 + 16][1], 65535.0);
            let tol = if bits == 8 { 257.0 } else { 0.5 };
            assert!((f64::from(centre[1]) - expect).abs() <= tol, "{bits}-bit");
            assert_eq!(rgba16.get_pixel(0, 0)[3], 0, "corner transparent");
            match bits {
                8 => assert!(matches!(back, image::DynamicImage::ImageRgba8(_))),
                _ => assert!(matches!(back, image::DynamicImage::ImageRgba16(_))),
            }
        }
    }

    #[test]
    fn bad_options_are_refused() {
        let img = Rgba {
            width: 1,
            height: 1,
            pixels: vec![[0.5; 4]],
        };
        let bad = |o: PngOptions| encode_png(&img, &o).expect_err("refused");
        assert!(
            bad(PngOptions {
                bits: 12,
                ..PngOptions::default()
            })
            .contains("bits")
        );
        assert!(
            bad(PngOptions {
                exposure: f32::NAN,
                ..PngOptions::default()
            })
            .contains("exposure")
        );
    }
}

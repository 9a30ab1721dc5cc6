//! Tangent-space normal maps: the perturbed normal stored per texel.
//!
//! A texel holds n_ts = (x, y, z), the shading normal in the tangent frame
//! (T, B, N) of the surface there; shading uses N' = normalize(x·T + y·B +
//! z·N). Stored as 8-bit RGB, rgb = round(255·(n_ts + 1)/2) and read back as
//! n_ts = 2·rgb/255 − 1, renormalised — linear data, never sRGB-decoded. An
//! unperturbed texel is (128, 128, 255), the familiar lavender.
//!
//! Which way is green? OpenGL-style maps (Blender, glTF) put +Y along B,
//! i.e. toward increasing v ("up" in an image with v = 0 at the bottom);
//! DirectX-style maps (3ds Max, Unreal) put +Y toward −B. [`GreenAxis`]
//! names the convention; the stored texels are kept as the file has them.

use super::{
    HeightSource, TextureError, bilinear_taps, bump_normal, check_size, open_image, shading_frame,
    sphere_point, sphere_tangent_frame, sphere_uv,
};
use glam::{Vec2, Vec3};
use std::path::Path;

/// Which way a normal map's green (+Y) channel points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GreenAxis {
    /// +Y along the bitangent B (toward increasing v): OpenGL, glTF.
    #[default]
    Up,
    /// +Y along −B: DirectX.
    Down,
}

/// A W×H tangent-space normal map.
#[derive(Debug, Clone, PartialEq)]
pub struct NormalMap {
    width: usize,
    height: usize,
    /// Unit tangent-space normals, row-major from the top row, in the
    /// convention named by `green`.
    texels: Vec<Vec3>,
    /// The green-channel convention of `texels`.
    pub green: GreenAxis,
}

impl NormalMap {
    /// A normal map from row-major texels (row 0 at the top), each
    /// normalised; zero or non-finite texels are refused.
    pub fn new(
        width: usize,
        height: usize,
        texels: Vec<Vec3>,
        green: GreenAxis,
    ) -> Result<Self, TextureError> {
        check_size("normal map size", width, height)?;
        if texels.len() != width * height {
            return Err(TextureError::Parameter {
                name: "normal map texels",
                expected: "width × height vectors",
                got: format!("{} for {width}×{height}", texels.len()),
            });
        }
        let texels = texels
            .into_iter()
            .enumerate()
            .map(|(k, t)| {
                t.try_normalize().ok_or_else(|| TextureError::Parameter {
                    name: "normal map texels",
                    expected: "finite non-zero vectors",
                    got: format!("{t} at index {k}"),
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(Self {
            width,
            height,
            texels,
            green,
        })
    }

    /// The map that leaves every normal as it is: all texels +Z.
    pub fn flat(width: usize, height: usize) -> Result<Self, TextureError> {
        Self::new(width, height, vec![Vec3::Z; width * height], GreenAxis::Up)
    }

    /// Reads an RGB PNG (8- or 16-bit) as linear data, n = 2·rgb/max − 1,
    /// renormalised (a texel of (128, 128, 128)-ish zero length reads +Z).
    /// Errors name the file.
    pub fn from_png(path: &Path, green: GreenAxis) -> Result<Self, TextureError> {
        let img = open_image(path)?.to_rgb16();
        let (w, h) = (img.width() as usize, img.height() as usize);
        let texels = img
            .into_raw()
            .chunks_exact(3)
            .map(|c| {
                let f = |k: u16| (2.0 * f64::from(k) / 65535.0 - 1.0) as f32;
                Vec3::new(f(c[0]), f(c[1]), f(c[2]))
                    .try_normalize()
                    .unwrap_or(Vec3::Z)
            })
            .collect();
        Self::new(w, h, texels, green)
    }

    /// The 8-bit RGB encoding, rgb = round(255·(n + 1)/2), row-major.
    #[must_use]
    pub fn to_rgb8(&self) -> Vec<u8> {
        self.texels
            .iter()
            .flat_map(|n| n.to_array())
            .map(|c| (255.0 * (c + 1.0) / 2.0).round().clamp(0.0, 255.0) as u8)
            .collect()
    }

    /// Writes the map as an 8-bit RGB PNG.
    pub fn save_png(&self, path: &Path) -> Result<(), TextureError> {
        let shown = path.display().to_string();
        let img = image::RgbImage::from_raw(self.width as u32, self.height as u32, self.to_rgb8())
            .ok_or_else(|| TextureError::Parameter {
                name: "normal map",
                expected: "a buffer matching its size",
                got: shown.clone(),
            })?;
        img.save_with_format(path, image::ImageFormat::Png)
            .map_err(|source| TextureError::Write {
                path: shown,
                source,
            })
    }

    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// The stored texels, row-major from the top row.
    #[must_use]
    pub fn texels(&self) -> &[Vec3] {
        &self.texels
    }

    /// The bilinearly filtered, renormalised tangent-space normal at `uv`,
    /// with +Y along B whatever the stored convention.
    #[must_use]
    pub fn sample(&self, uv: Vec2) -> Vec3 {
        let sum: Vec3 = bilinear_taps(self.width, self.height, uv)
            .iter()
            .map(|&(k, w)| w * self.texels[k])
            .sum();
        let n = sum.try_normalize().unwrap_or(Vec3::Z);
        match self.green {
            GreenAxis::Up => n,
            GreenAxis::Down => Vec3::new(n.x, -n.y, n.z),
        }
    }

    /// N' = normalize(x·T + y·B + z·N) for the map's n_ts = (x, y, z) at
    /// the sphere's (u, v) of `p`, in the frame of [`shading_frame`] (the
    /// sphere's T made orthogonal to the shading normal `n`). Unit and finite.
    #[must_use]
    pub fn perturb(&self, p_on_unit_sphere: Vec3, n: Vec3) -> Vec3 {
        let (t, b, n) = shading_frame(p_on_unit_sphere, n);
        let m = self.sample(sphere_uv(p_on_unit_sphere));
        (m.x * t + m.y * b + m.z * n).try_normalize().unwrap_or(n)
    }
}

/// Bakes the size×size normal map of a bump map on the lab sphere: texel
/// (i, j) holds Blinn's bumped normal N' at the sphere point of its centre's
/// (u, v), in that point's frame (T, B, N), +Y up (OpenGL).
///
/// It is baked for the sphere's parametrisation: the metric (u spans 2π·cos λ
/// world units, v spans π) is in the texels, so the map is right for this
/// sphere and no other surface.
pub fn bake_normal_map(
    height: &HeightSource,
    size: usize,
    strength: f32,
) -> Result<NormalMap, TextureError> {
    check_size("normal map size", size, size)?;
    if !(strength.is_finite() && strength >= 0.0) {
        return Err(TextureError::Parameter {
            name: "bump strength",
            expected: "a finite number ≥ 0",
            got: strength.to_string(),
        });
    }
    let mut texels = Vec::with_capacity(size * size);
    for j in 0..size {
        for i in 0..size {
            let uv = Vec2::new(
                (i as f32 + 0.5) / size as f32,
                1.0 - (j as f32 + 0.5) / size as f32,
            );
            let p = sphere_point(uv);
            let (t, b, n) = sphere_tangent_frame(p);
            let bumped = bump_normal(height, strength, p, n);
            texels.push(Vec3::new(bumped.dot(t), bumped.dot(b), bumped.dot(n)));
        }
    }
    NormalMap::new(size, size, texels, GreenAxis::Up)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::texture::Bump;

    /// Points away from the poles (|y| ≤ 0.95), where a normal map in the
    /// spinning UV frame is well sampled.
    fn band_points() -> Vec<Vec3> {
        let mut pts = Vec::new();
        for j in 0..40 {
            for i in 0..80 {
                let uv = Vec2::new(
                    (i as f32 + 0.37) / 80.0,
                    0.1 + 0.8 * (j as f32 + 0.5) / 40.0,
                );
                pts.push(sphere_point(uv));
            }
        }
        pts
    }

    #[test]
    fn flat_lavender_map_leaves_n_unchanged_within_1_over_127() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("flat.png");
        image::RgbImage::from_pixel(4, 4, image::Rgb([128, 128, 255]))
            .save(&path)
            .unwrap();
        let map = NormalMap::from_png(&path, GreenAxis::Up).unwrap();
        for p in band_points().into_iter().chain([Vec3::Y, -Vec3::Y]) {
            let got = map.perturb(p, p);
            assert!((got - p).length() < 1.0 / 127.0, "{p}: {got}");
            assert!((got.length() - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn green_down_flips_the_bitangent_component() {
        let texels = (0..16)
            .map(|k| Vec3::new(0.1 * (k % 4) as f32 - 0.15, 0.3 - 0.05 * k as f32, 1.0))
            .collect::<Vec<_>>();
        let up = NormalMap::new(4, 4, texels, GreenAxis::Up).unwrap();
        let down = NormalMap {
            green: GreenAxis::Down,
            ..up.clone()
        };
        for p in band_points() {
            let (t, b, n) = sphere_tangent_frame(p);
            let (a, c) = (up.perturb(p, p), down.perturb(p, p));
            assert!((a.dot(t) - c.dot(t)).abs() < 1e-6, "T component");
            assert!((a.dot(n) - c.dot(n)).abs() < 1e-6, "N component");
            assert!((a.dot(b) + c.dot(b)).abs() < 1e-6, "B component flips");
        }
        assert!(band_points().iter().any(|&p| {
            let (_, b, _) = sphere_tangent_frame(p);
            up.perturb(p, p).dot(b).abs() > 0.1
        }));
    }

    /// Bake, then shade with the map ≈ shade with the height map, for
    /// |y| ≤ 0.95: within 0.01 in memory (bilinear interpolation of a 512²
    /// map) and within 0.015 through an 8-bit PNG (quantisation adds up to
    /// ~√3/255 ≈ 0.007). Measured worst cases are printed. (At 256² the
    /// noise's finest octave, 0.044 world units, spans under two texels and
    /// the in-memory error measured 0.026.)
    #[test]
    fn baked_normal_map_round_trip_matches_bump_mapping() {
        let dir = tempfile::tempdir().unwrap();
        for src in [
            HeightSource::Bumps,
            HeightSource::Ridges,
            HeightSource::Noise,
        ] {
            let bump = Bump::new(src.clone(), 0.02).unwrap();
            let map = bake_normal_map(&src, 512, bump.strength).unwrap();
            let path = dir.path().join("n.png");
            map.save_png(&path).unwrap();
            let from_png = NormalMap::from_png(&path, GreenAxis::Up).unwrap();
            let (mut worst, mut worst_png, mut tilt) = (0.0f32, 0.0f32, 0.0f32);
            for p in band_points() {
                let truth = bump.perturb(p, p);
                worst = worst.max((map.perturb(p, p) - truth).length());
                worst_png = worst_png.max((from_png.perturb(p, p) - truth).length());
                tilt = tilt.max((truth - p).length());
            }
            println!("{src:?}: in memory {worst:.2e}, through PNG {worst_png:.2e}, tilt {tilt:.3}");
            assert!(tilt > 0.05, "{src:?} must tilt the normal visibly: {tilt}");
            assert!(worst < 0.01, "{src:?} in memory: {worst}");
            assert!(worst_png < 0.015, "{src:?} through PNG: {worst_png}");
        }
    }

    #[test]
    fn map_perturb_is_unit_and_finite_at_the_poles() {
        let map = bake_normal_map(&HeightSource::Noise, 32, 1e6).unwrap();
        for p in [Vec3::Y, -Vec3::Y, Vec3::ZERO, Vec3::new(0.0, 1.0, 1e-9)] {
            let n = map.perturb(p, p);
            assert!(n.is_finite() && (n.length() - 1.0).abs() < 1e-6, "{p}: {n}");
        }
    }

    #[test]
    fn unreadable_files_are_refused_by_name() {
        let dir = tempfile::tempdir().unwrap();
        let missing = dir.path().join("nowhere.png");
        let err = NormalMap::from_png(&missing, GreenAxis::Up).unwrap_err();
        assert!(err.to_string().contains("nowhere.png"), "{err}");
        let junk = dir.path().join("junk.png");
        std::fs::write(&junk, b"\x89PNG broken").unwrap();
        let err = NormalMap::from_png(&junk, GreenAxis::Up).unwrap_err();
        assert!(err.to_string().contains("junk.png"), "{err}");
        assert!(bake_normal_map(&HeightSource::Bumps, 0, 1.0).is_err());
        assert!(bake_normal_map(&HeightSource::Bumps, 8, -1.0).is_err());
    }
}

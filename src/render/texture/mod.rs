//! Textures on the lab sphere: height maps and bump mapping, tangent-space
//! normal maps, sRGB albedo textures, and a low-polygon sphere whose baked
//! normal map makes it shade like the true sphere.
//!
//! Lecture, "Bump/Normal Maps": a bump map stores a height h and perturbs
//! the normal through h's derivatives (Blinn 1978, "Simulation of wrinkled
//! surfaces"); a normal map stores the perturbed normal itself, in the
//! surface's tangent frame (T, B, N); a 500-triangle mesh with a normal map
//! baked from the 4M-triangle original shades like the original.
//!
//! Data conventions, all in one place:
//! * heights and normal maps are *data*, read linearly: an 8-bit value k
//!   means k/255, a 16-bit value k means k/65535, no sRGB decode;
//! * albedo textures are *colours*, stored sRGB-encoded, decoded to linear
//!   on load (IEC 61966-2-1, [`crate::render::srgb_decode`]);
//! * texture coordinates are the sphere's (u, v) of [`sphere_uv`]; a W×H
//!   image's texel (i, j) (row 0 at the top) is centred at
//!   u = (i + ½)/W, v = 1 − (j + ½)/H; sampling is bilinear, wrapping in u
//!   and clamping in v.

mod albedo;
#[cfg(test)]
mod figures;
mod height;
mod lowpoly;
mod normal_map;
mod tangent;

pub use albedo::AlbedoTexture;
pub use height::{
    BUMP_RADIUS, BUMP_SPACING, Bump, DEFAULT_STRENGTH, HeightImage, HeightSample, HeightSource,
    NOISE_OCTAVES, NOISE_SCALE, RIDGE_DIRECTION, RIDGE_PERIOD, bump_normal,
};
pub use lowpoly::{FaceHit, LowPolySphere};
pub use normal_map::{GreenAxis, NormalMap, bake_normal_map};
pub use tangent::{shading_frame, sphere_point, sphere_tangent_frame, sphere_uv};

use glam::Vec2;
use std::path::Path;

/// The directory texture paths are relative to when none is given.
pub const DEFAULT_ASSETS_DIR: &str = "assets";

/// The largest side of a texture the lab bakes or reads.
pub const MAX_TEXTURE_SIZE: usize = 8192;

/// Why a texture could not be made, read or written.
#[derive(Debug, thiserror::Error)]
pub enum TextureError {
    /// The height-source name is none of the known ones.
    #[error(
        "unknown height source '{0}': expected 'bumps', 'ridges', 'noise' or the path of a .png \
         file inside the assets directory"
    )]
    UnknownSource(String),
    /// A texture path is absolute or leaves the assets directory.
    #[error(
        "texture path '{path}' is outside the assets directory '{assets}': expected a relative \
         path that stays inside it"
    )]
    OutsideAssets { path: String, assets: String },
    /// The file could not be found or opened.
    #[error("cannot open '{path}': {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// The file is not a readable image.
    #[error("cannot read '{path}': {source}")]
    Read {
        path: String,
        #[source]
        source: image::ImageError,
    },
    /// The image could not be written.
    #[error("cannot write '{path}': {source}")]
    Write {
        path: String,
        #[source]
        source: image::ImageError,
    },
    /// An invalid parameter.
    #[error("{name} must be {expected}, got {got}")]
    Parameter {
        name: &'static str,
        expected: &'static str,
        got: String,
    },
}

/// Checks a texture's sides: 1..=[`MAX_TEXTURE_SIZE`] each.
pub(crate) fn check_size(name: &'static str, w: usize, h: usize) -> Result<(), TextureError> {
    if (1..=MAX_TEXTURE_SIZE).contains(&w) && (1..=MAX_TEXTURE_SIZE).contains(&h) {
        Ok(())
    } else {
        Err(TextureError::Parameter {
            name,
            expected: "a size with both sides in 1..=8192",
            got: format!("{w}×{h}"),
        })
    }
}

/// Opens an image file, naming the file in every error.
pub(crate) fn open_image(path: &Path) -> Result<image::DynamicImage, TextureError> {
    let shown = path.display().to_string();
    // The course's own textures are in the binary, so the lab works from
    // any directory.
    if !path.is_file()
        && let Some(bytes) = crate::lesson::embedded_asset(path)
    {
        let img = image::load_from_memory(bytes).map_err(|source| TextureError::Read {
            path: shown.clone(),
            source,
        })?;
        check_size("image size", img.width() as usize, img.height() as usize)?;
        return Ok(img);
    }
    let reader = image::ImageReader::open(path).map_err(|source| TextureError::Io {
        path: shown.clone(),
        source,
    })?;
    let reader = reader
        .with_guessed_format()
        .map_err(|source| TextureError::Io {
            path: shown.clone(),
            source,
        })?;
    let img = reader.decode().map_err(|source| TextureError::Read {
        path: shown.clone(),
        source,
    })?;
    check_size("image size", img.width() as usize, img.height() as usize)?;
    Ok(img)
}

/// The four bilinear taps (texel index, weight) at `uv` in a W×H texture:
/// texel centres at ((i + ½)/W, 1 − (j + ½)/H), wrapping in u, clamping in
/// v. The weights are ≥ 0 and sum to 1. Non-finite coordinates read texel 0.
pub(crate) fn bilinear_taps(w: usize, h: usize, uv: Vec2) -> [(usize, f32); 4] {
    let (x, y) = if uv.is_finite() {
        (uv.x * w as f32 - 0.5, (1.0 - uv.y) * h as f32 - 0.5)
    } else {
        (0.0, 0.0)
    };
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let wrap = |i: f32| (i as i64).rem_euclid(w as i64) as usize;
    let clamp = |j: f32| (j.max(0.0) as usize).min(h - 1);
    let (i0, i1) = (wrap(x0), wrap(x0 + 1.0));
    let (j0, j1) = (clamp(y0), clamp(y0 + 1.0));
    [
        (j0 * w + i0, (1.0 - fx) * (1.0 - fy)),
        (j0 * w + i1, fx * (1.0 - fy)),
        (j1 * w + i0, (1.0 - fx) * fy),
        (j1 * w + i1, fx * fy),
    ]
}

/// Resolves a texture path relative to `assets`, refusing absolute paths,
/// `..` components and (after resolving symbolic links) anything that does
/// not lie inside `assets`.
pub fn resolve_asset(relative: &str, assets: &Path) -> Result<std::path::PathBuf, TextureError> {
    use std::path::Component;
    let outside = || TextureError::OutsideAssets {
        path: relative.to_string(),
        assets: assets.display().to_string(),
    };
    let rel = Path::new(relative);
    if rel
        .components()
        .any(|c| !matches!(c, Component::Normal(_) | Component::CurDir))
    {
        return Err(outside());
    }
    let joined = assets.join(rel);
    let io = |path: &Path| {
        let shown = path.display().to_string();
        move |source| TextureError::Io {
            path: shown,
            source,
        }
    };
    let root = assets.canonicalize().map_err(io(assets))?;
    let full = joined.canonicalize().map_err(io(&joined))?;
    if full.starts_with(&root) {
        Ok(full)
    } else {
        Err(outside())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_taps_hit_texel_centres_and_wrap_in_u() {
        // The centre of texel (2, 1) of a 4×3 texture reads that texel alone.
        let taps = bilinear_taps(4, 3, Vec2::new(2.5 / 4.0, 1.0 - 1.5 / 3.0));
        assert_eq!(taps[0], (4 + 2, 1.0));
        // u = 0 lies halfway between the last and the first column.
        let taps = bilinear_taps(4, 3, Vec2::new(0.0, 0.5));
        assert_eq!((taps[0].0 % 4, taps[1].0 % 4), (3, 0));
        assert!((taps[0].1 - 0.5).abs() < 1e-6 && (taps[1].1 - 0.5).abs() < 1e-6);
        // Beyond the top and bottom rows v clamps.
        for v in [-0.5, 0.0, 1.0, 1.5] {
            let taps = bilinear_taps(4, 3, Vec2::new(0.3, v));
            assert!(taps.iter().all(|&(k, _)| k < 12));
            let sum: f32 = taps.iter().map(|t| t.1).sum();
            assert!((sum - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn asset_paths_must_stay_inside_the_assets_directory() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("h.png"), b"x").unwrap();
        assert!(resolve_asset("h.png", dir.path()).is_ok());
        for bad in ["../h.png", "/etc/passwd", "a/../../h.png"] {
            let err = resolve_asset(bad, dir.path()).unwrap_err();
            assert!(
                matches!(err, TextureError::OutsideAssets { .. }) && err.to_string().contains(bad),
                "{bad}: {err}"
            );
        }
        let err = resolve_asset("missing.png", dir.path()).unwrap_err();
        assert!(err.to_string().contains("missing.png"), "{err}");
    }
}

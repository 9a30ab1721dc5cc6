//! The committed texture assets, and figures to look at.
//!
//! `cargo test --lib render::texture::figures -- --ignored --test-threads 1`
//! (one thread: the figures read the assets the first test rewrites) rewrites
//! `assets/textures/` and draws `/tmp/bump-*.png`.

use super::*;
use crate::render::{Film, view};
use glam::Vec3;
use std::path::{Path, PathBuf};

fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(DEFAULT_ASSETS_DIR)
}

/// The baked normal map asset: the bump lattice at the default strength.
fn bumps_normal_map() -> NormalMap {
    bake_normal_map(&HeightSource::Bumps, 256, DEFAULT_STRENGTH).unwrap()
}

/// The height-image asset: the noise, equirectangular, 256×128.
fn noise_height() -> HeightImage {
    HeightImage::bake_sphere(&HeightSource::Noise, 256, 128).unwrap()
}

#[test]
#[ignore = "rewrites assets/textures/"]
fn regenerate_texture_assets() {
    let dir = assets().join("textures");
    std::fs::create_dir_all(&dir).unwrap();
    bumps_normal_map()
        .save_png(&dir.join("bumps_normal.png"))
        .unwrap();
    noise_height()
        .save_png16(&dir.join("noise_height.png"))
        .unwrap();
}

/// The committed assets are what the code bakes today: the normal map to
/// 8-bit quantisation (each component within 1/255 + 1e-3 after
/// renormalising), the 16-bit height to 2/65535.
#[test]
fn committed_assets_match_the_bakes() {
    let map =
        NormalMap::from_png(&assets().join("textures/bumps_normal.png"), GreenAxis::Up).unwrap();
    for (a, b) in map.texels().iter().zip(bumps_normal_map().texels()) {
        assert!(
            (*a - *b).abs().max_element() < 1.0 / 255.0 + 1e-3,
            "{a} vs {b}"
        );
    }
    let HeightSource::Image(h) =
        HeightSource::parse_in("textures/noise_height.png", &assets()).unwrap()
    else {
        panic!("an image source");
    };
    assert_eq!((h.width(), h.height()), (256, 128));
    for (a, b) in h.texels().iter().zip(noise_height().texels()) {
        assert!((a - b).abs() < 2.0 / 65535.0);
    }
}

/// Lambert with light (1, 1, 1)/√3 at each pixel of the lab view, normal
/// from `shade(p)` where the view ray meets the unit sphere at p.
fn lab_sphere(size: usize, shade: impl Fn(Vec3) -> Vec3) -> Film {
    let light = Vec3::ONE.normalize();
    let mut film = Film::new(size, size);
    for j in 0..size {
        for i in 0..size {
            let (x, y) = view::pixel_centre(i, j, size, size);
            let (x, y) = (x as f32, y as f32);
            let r2 = x * x + y * y;
            if r2 <= 1.0 {
                let p = Vec3::new(x, y, (1.0 - r2).sqrt());
                let l = shade(p).dot(light).max(0.0);
                film.set(i, j, [l; 3]);
            }
        }
    }
    film
}

/// Films side by side.
fn strip(films: &[Film]) -> Film {
    let (w, h) = (films[0].width(), films[0].height());
    let mut out = Film::new(w * films.len(), h);
    for (k, f) in films.iter().enumerate() {
        for j in 0..h {
            for i in 0..w {
                out.set(k * w + i, j, f.get(i, j));
            }
        }
    }
    out
}

#[test]
#[ignore = "writes /tmp/bump-*.png to look at"]
fn draw_bump_figures() {
    let size = 256;
    // 1. Plain | bumps | ridges | noise, bump-mapped at the default strength.
    let mut films = vec![lab_sphere(size, |p| p)];
    for src in [
        HeightSource::Bumps,
        HeightSource::Ridges,
        HeightSource::Noise,
    ] {
        let bump = Bump::new(src, DEFAULT_STRENGTH).unwrap();
        films.push(lab_sphere(size, |p| bump.perturb(p, p)));
    }
    strip(&films)
        .write(Path::new("/tmp/bump-procedural.png"))
        .unwrap();

    // 2. Bump-mapped with the procedural bumps | with the committed baked
    //    normal map | noise from the committed height image.
    let bump = Bump::new(HeightSource::Bumps, DEFAULT_STRENGTH).unwrap();
    let map =
        NormalMap::from_png(&assets().join("textures/bumps_normal.png"), GreenAxis::Up).unwrap();
    let image = Bump::new(
        HeightSource::parse_in("textures/noise_height.png", &assets()).unwrap(),
        DEFAULT_STRENGTH,
    )
    .unwrap();
    strip(&[
        lab_sphere(size, |p| bump.perturb(p, p)),
        lab_sphere(size, |p| map.perturb(p, p)),
        lab_sphere(size, |p| image.perturb(p, p)),
    ])
    .write(Path::new("/tmp/bump-normalmap.png"))
    .unwrap();

    // 3. Low-poly flat | low-poly with its normal map | the true sphere.
    let mesh = LowPolySphere::new(8, 6).unwrap();
    let mesh_map = mesh.bake_normal_map(256).unwrap();
    let light = Vec3::ONE.normalize();
    let mut flat = Film::new(size, size);
    let mut mapped = Film::new(size, size);
    for j in 0..size {
        for i in 0..size {
            let (x, y) = view::pixel_centre(i, j, size, size);
            if let Some(hit) = mesh.intersect_ortho(x, y) {
                flat.set(i, j, [hit.normal.dot(light).max(0.0); 3]);
                let n = LowPolySphere::mapped_normal(&hit, &mesh_map);
                mapped.set(i, j, [n.dot(light).max(0.0); 3]);
            }
        }
    }
    strip(&[flat, mapped, lab_sphere(size, |p| p)])
        .write(Path::new("/tmp/bump-lowpoly.png"))
        .unwrap();

    // 4. PTM of the bumpy patch, grazing light from azimuth 7° (lz = 0.3):
    //    true | relit | 4 × |error|.
    let patch = Bump::new(HeightSource::Bumps, 0.05).unwrap();
    let n = 128;
    let lights = crate::render::ptm::hemisphere_lights(12);
    let images: Vec<Vec<f32>> = lights
        .iter()
        .map(|l| {
            crate::render::ptm::render_patch(
                &patch,
                n,
                crate::render::ptm::light_from_xy(l.x, l.y).unwrap(),
            )
            .unwrap()
        })
        .collect();
    let pairs: Vec<(glam::Vec2, &[f32])> = lights
        .iter()
        .zip(&images)
        .map(|(&l, d)| (l, d.as_slice()))
        .collect();
    let ptm = crate::render::ptm::Ptm::fit(&pairs, n, n).unwrap();
    let l = crate::render::ptm::light_xy(0.3f64.asin().to_degrees(), 7.0);
    let truth = crate::render::ptm::render_patch(
        &patch,
        n,
        crate::render::ptm::light_from_xy(l.x, l.y).unwrap(),
    )
    .unwrap();
    let relit = ptm.relit(l.x, l.y);
    let to_film = |v: &[f32]| {
        let mut f = Film::new(n, n);
        for (k, x) in v.iter().enumerate() {
            f.set(k % n, k / n, [*x; 3]);
        }
        f
    };
    let err: Vec<f32> = truth
        .iter()
        .zip(&relit)
        .map(|(a, b)| 4.0 * (a - b).abs())
        .collect();
    strip(&[to_film(&truth), to_film(&relit), to_film(&err)])
        .write(Path::new("/tmp/bump-ptm.png"))
        .unwrap();
}

//! What the renderer's term buffers save (issue: skip what a scene does not
//! need). The target scene at 512² and 1024², aa: a render from scratch
//! (every cache invalidated, as `shadelab render --repeat` does) against a
//! render after one change, where only what the change invalidates is
//! recomputed:
//!
//! - `coefficient`: ks changes, so the cached terms are only recombined,
//!   and into the film the last frame left untouched only the columns
//!   where the specular term is non-zero are rewritten;
//! - `kd`: kd changes: the terms recombined into every pixel;
//! - `shininess`: n changes, so only the specular buffer is recomputed
//!   (and rewritten where the old or the new lobe reaches);
//! - `light`: the light moves, so the geometry (coverage, mean normals) is
//!   kept and the diffuse and specular buffers recomputed;
//! - `unchanged`: the same scene into the film it left: nothing is
//!   rendered;
//! - `from_scratch`: everything.
//!
//! `cargo bench --bench cache`. The machine is shared: compare the rows of
//! one run with each other.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use glam::Vec3;
use shadelab::render::{Film, PixelMode, RenderSettings, Renderer, Scene};
use shadelab::shade::{Light, Model};
use std::hint::black_box;
use std::time::Duration;

/// The scene of the performance targets: Blinn-Phong, L = (1,1,1)/√3,
/// ka 0.1, kd 0.6, ks 0.3, n = 100, Ia = 1, white.
fn target_scene() -> Scene {
    let mut s = Scene {
        model: Model::BlinnPhong,
        lights: vec![Light::directional(Vec3::ONE, Vec3::ONE).expect("a valid direction")],
        ambient_light: Vec3::ONE,
        ..Scene::default()
    };
    s.material.ka = 0.1;
    s.material.kd = 0.6;
    s.material.ks = 0.3;
    s.material.shininess = 100.0;
    s.material.ambient_color = Vec3::ONE;
    s.material.diffuse_color = Vec3::ONE;
    s.material.specular_color = Vec3::ONE;
    s
}

fn cache(c: &mut Criterion) {
    let base = target_scene();
    for size in [512usize, 1024] {
        let settings = RenderSettings::new(size, size).with_pixel(PixelMode::Aa);
        let mut group = c.benchmark_group(format!("cache/{size}"));
        group.warm_up_time(Duration::from_millis(500));
        group.measurement_time(Duration::from_secs(3));
        let mut renderer = Renderer::new();
        let mut film = Film::new(size, size);
        // Two scenes that differ in one input, rendered alternately, so each
        // frame sees exactly one change.
        type Change = fn(&mut Scene);
        let pairs: [(&str, Change); 4] = [
            ("coefficient", |s| s.material.ks = 0.35),
            ("kd", |s| s.material.kd = 0.65),
            ("shininess", |s| s.material.shininess = 110.0),
            ("light", |s| {
                s.lights[0] =
                    Light::directional(Vec3::new(1.0, 1.1, 1.0), Vec3::ONE).expect("valid");
            }),
        ];
        for (name, change) in pairs {
            let mut other = base.clone();
            change(&mut other);
            let scenes = [base.clone(), other];
            renderer.render_into(&scenes[0], &settings, &mut film);
            let mut k = 0usize;
            group.bench_function(BenchmarkId::from_parameter(name), |b| {
                b.iter(|| {
                    k += 1;
                    black_box(renderer.render_into(&scenes[k % 2], &settings, &mut film))
                })
            });
        }
        // The same scene again into the film it left: nothing to render.
        renderer.render_into(&base, &settings, &mut film);
        group.bench_function(BenchmarkId::from_parameter("unchanged"), |b| {
            b.iter(|| black_box(renderer.render_into(black_box(&base), &settings, &mut film)))
        });
        group.bench_function(BenchmarkId::from_parameter("from_scratch"), |b| {
            b.iter(|| {
                renderer.invalidate();
                black_box(renderer.render_into(black_box(&base), &settings, &mut film))
            })
        });
        group.finish();
    }
}

criterion_group!(benches, cache);
criterion_main!(benches);

//! What the renderer skips when a scene does not need it (issue: skip what
//! a scene does not need), each against the same scene that needs the work,
//! every frame from scratch (every cache invalidated, as `shadelab render
//! --repeat` does). Per group, the first row is the baseline:
//!
//! - `skip/specular` (the target scene, 512², aa): `ks 0.3` against `ks 0`
//!   and a black specular colour, where no specular pass runs at all;
//! - `skip/spot_cone` (a spot light on the plane, 256², the bench's
//!   `spot-plane` scene without its fill light): a 180° cone, which reaches
//!   everything in front of the light, against the scene's 25° cone, outside
//!   which nothing is shaded (no shadow ray, no reflection); in centre
//!   mode, where that is the whole difference, and in aa, where the 25°
//!   cone's edge costs its integral across it;
//! - `skip/gouraud` (the mesh `ico:4`, 256², aa): Phong shading, which
//!   lights every sample, against Gouraud shading, which lights the
//!   vertices only and interpolates their colours;
//! - `skip/silhouette` (the bump-mapped sphere, 256², aa): the sphere
//!   filling the view against the same sphere at half the size (a quarter
//!   of the pixels), where the pixels around it are background alone.
//!
//! `cargo bench --bench skip`. The machine is shared: compare the rows of
//! one group in one run.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use glam::Vec3;
use shadelab::bench;
use shadelab::render::mesh::Shading;
use shadelab::render::{Film, PixelMode, RenderSettings, Renderer, Scene};
use shadelab::shade::Model;
use std::hint::black_box;
use std::time::Duration;

/// The scene of the performance targets: Blinn-Phong, L = (1,1,1)/√3,
/// ka 0.1, kd 0.6, ks 0.3, n = 100, Ia = 1, white.
fn target_scene() -> Scene {
    bench::target_scene(Model::BlinnPhong, 100.0)
}

/// The bump-mapped sphere, the view's half-extent `scale` times the
/// default (2: the sphere half as wide).
fn bump_scene(scale: f32) -> Scene {
    let mut scene = bench::bump_scene(0.05);
    scene.camera.extent *= scale;
    scene
}

fn skip(c: &mut Criterion) {
    use PixelMode::{Aa, Centre};
    let mut ks0 = target_scene();
    ks0.material.ks = 0.0;
    let mut black = target_scene();
    black.material.specular_color = Vec3::ZERO;
    type Row = (&'static str, Scene, PixelMode);
    let groups: [(&str, usize, Vec<Row>); 4] = [
        (
            "specular",
            512,
            vec![
                ("ks 0.3", target_scene(), Aa),
                ("ks 0", ks0, Aa),
                ("black specular", black, Aa),
            ],
        ),
        (
            "spot_cone",
            256,
            vec![
                ("centre 180°", bench::spot_scene(180.0), Centre),
                ("centre 25°", bench::spot_scene(25.0), Centre),
                ("aa 180°", bench::spot_scene(180.0), Aa),
                ("aa 25°", bench::spot_scene(25.0), Aa),
            ],
        ),
        (
            "gouraud",
            256,
            vec![
                ("phong", bench::mesh_scene("ico:4", Shading::Phong), Aa),
                ("gouraud", bench::mesh_scene("ico:4", Shading::Gouraud), Aa),
            ],
        ),
        (
            "silhouette",
            256,
            vec![
                ("filling", bump_scene(1.0), Aa),
                ("half size", bump_scene(2.0), Aa),
            ],
        ),
    ];
    for (name, size, rows) in groups {
        let mut group = c.benchmark_group(format!("skip/{name}"));
        group.warm_up_time(Duration::from_millis(500));
        group.measurement_time(Duration::from_secs(2));
        let mut renderer = Renderer::new();
        let mut film = Film::new(size, size);
        for (case, scene, pixel) in &rows {
            let settings = RenderSettings::new(size, size).with_pixel(*pixel);
            group.bench_function(BenchmarkId::from_parameter(case), |b| {
                b.iter(|| {
                    renderer.invalidate();
                    black_box(renderer.render_into(black_box(scene), &settings, &mut film))
                })
            });
        }
        group.finish();
    }
}

criterion_group!(benches, skip);
criterion_main!(benches);

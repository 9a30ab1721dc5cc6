//! The lab sphere at 256², 512² and 1024² in both pixel modes, with the naive
//! reference loop (single-threaded scalar f32 with `powf`; one sample per
//! pixel in centre mode, a fixed 4×4 grid in aa mode) timed beside it.
//!
//! `cargo bench --bench sphere`; compare `lab` against `naive` in the same
//! group: the machine is shared, so only ratios from one run mean much.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use shadelab::render::{Film, PixelMode, RenderSettings, Renderer, Scene, render_naive};
use std::hint::black_box;
use std::time::Duration;

fn sphere(c: &mut Criterion) {
    let scene = Scene::default();
    for size in [256usize, 512, 1024] {
        for pixel in [PixelMode::Centre, PixelMode::Aa] {
            let settings = RenderSettings::new(size, size).with_pixel(pixel);
            let mut group = c.benchmark_group(format!("sphere/{size}/{pixel}"));
            group.warm_up_time(Duration::from_millis(500));
            group.measurement_time(Duration::from_secs(3));
            let mut renderer = Renderer::new();
            let mut film = Film::new(size, size);
            group.bench_function(BenchmarkId::from_parameter("lab"), |b| {
                b.iter(|| {
                    renderer.invalidate();
                    black_box(renderer.render_into(black_box(&scene), &settings, &mut film))
                })
            });
            group.sample_size(10);
            group.bench_function(BenchmarkId::from_parameter("naive"), |b| {
                b.iter(|| black_box(render_naive(black_box(&scene), &settings)))
            });
            group.finish();
        }
    }
}

criterion_group!(benches, sphere);
criterion_main!(benches);

//! No frame allocates once warm: the renderer keeps its buffers and
//! scratch between frames, so a from-scratch frame (`--repeat`'s, after
//! `invalidate`), a cached one after a coefficient or shininess change and
//! an unchanged one all render without a heap allocation of their own.
//!
//! Counted by dhat's allocator over every thread. The one source of
//! allocations left is rayon's: its queue of jobs injected from outside the
//! pool grows by a block every 63 jobs (two a frame here), and a worker's
//! scratch may grow once more when it first takes the largest band; the
//! bound, a quarter of a block a frame, allows those and catches any
//! allocation made every frame.
//!
//! On a busy machine one worker may sit out the whole warm-up (another
//! process holds its core), and its scratch then grows from empty the first
//! time it takes bands: a few dozen allocations, once. Each case is
//! therefore counted over three runs of its frames and judged by the
//! fewest: growth happens in one run, an allocation made every frame in
//! all three.
//!
//! One test in this file: dhat allows one profiler a process.

use glam::Vec3;
use shadelab::render::{Film, PixelMode, RenderSettings, Renderer, Scene};
use shadelab::shade::{Light, Material, Model};

#[global_allocator]
static ALLOC: dhat::Alloc = dhat::Alloc;

/// The targets' scene: Blinn-Phong, L = (1,1,1)/√3, ka 0.1, kd 0.6, ks 0.3,
/// n 100, white, Ia = 1.
fn target_scene() -> Scene {
    Scene {
        material: Material {
            ka: 0.1,
            kd: 0.6,
            ks: 0.3,
            shininess: 100.0,
            ambient_color: Vec3::ONE,
            diffuse_color: Vec3::ONE,
            specular_color: Vec3::ONE,
        },
        model: Model::BlinnPhong,
        lights: vec![Light::directional(Vec3::ONE, Vec3::ONE).expect("a valid direction")],
        ambient_light: Vec3::ONE,
        background: Vec3::ZERO,
        ..Scene::default()
    }
}

/// How a case's frames follow each other.
#[derive(Clone, Copy)]
enum Frames {
    /// `invalidate` before each: what `--repeat` times.
    FromScratch,
    /// The case's scene and the base scene in turn: every frame a change
    /// that the cached terms take.
    Alternating,
    /// The same scene and settings: nothing to render.
    Unchanged,
}

#[test]
fn a_warm_frame_does_not_allocate() {
    const FRAMES: u64 = 40;
    let scene = target_scene();
    let base = scene.clone();
    let mut brighter = scene.clone();
    brighter.material.ks = 0.35;
    let mut sharper = scene.clone();
    sharper.material.shininess = 120.0;
    let aa = RenderSettings::new(256, 256);
    let centre = RenderSettings {
        pixel: PixelMode::Centre,
        ..aa
    };
    let cases: [(&str, &Scene, &RenderSettings, Frames); 5] = [
        ("aa from scratch", &scene, &aa, Frames::FromScratch),
        ("centre from scratch", &scene, &centre, Frames::FromScratch),
        ("aa, ks changed", &brighter, &aa, Frames::Alternating),
        ("aa, n changed", &sharper, &aa, Frames::Alternating),
        ("aa unchanged", &sharper, &aa, Frames::Unchanged),
    ];
    let mut renderer = Renderer::new();
    let mut film = Film::new(256, 256);
    let mut frames = |scene: &Scene, settings: &RenderSettings, kind: Frames| {
        for frame in 0..FRAMES {
            match kind {
                Frames::FromScratch => renderer.invalidate(),
                Frames::Alternating if frame % 2 == 1 => {
                    renderer.render_into(&base, settings, &mut film);
                }
                _ => {}
            }
            renderer.render_into(scene, settings, &mut film);
        }
    };
    // Warm: every case once, so that every buffer has its size.
    for &(_, scene, settings, kind) in &cases {
        frames(scene, settings, kind);
    }
    let _profiler = dhat::Profiler::builder().testing().build();
    for (name, scene, settings, kind) in cases {
        let runs: [u64; 3] = std::array::from_fn(|_| {
            let before = dhat::HeapStats::get().total_blocks;
            frames(scene, settings, kind);
            dhat::HeapStats::get().total_blocks - before
        });
        let blocks = runs.into_iter().min().expect("three runs");
        eprintln!("{name}: {runs:?} heap blocks in three runs of {FRAMES} frames");
        // One a frame would be FRAMES; rayon's queue takes about one per
        // 30 frames, and a worker's scratch may still grow once or twice
        // if a band it had not yet taken needs more room.
        dhat::assert!(
            blocks < FRAMES / 4,
            "{name}: {blocks} allocations over {FRAMES} frames"
        );
    }
}

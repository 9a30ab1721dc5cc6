//! `shadelab bench`: run time against error, for every scene family.
//!
//! Each case is one scene at one size. Every competitor renders it to a
//! linear film; its time is the median of several frames rendered from
//! scratch (every cache invalidated, as `--repeat` does), and its error is
//! taken against a reference in f64: the exact box-filtered pixel integral
//! of [`crate::reference`] for the lab sphere, and a uniform K×K grid of
//! the toolbox's own shading (K = 64 a side, 32 for meshes and quick runs)
//! where no exact integral exists. Every competitor estimates the same
//! thing, the box-filtered (aa) pixel, so centre mode's error is what one
//! sample per pixel costs against it.
//!
//! A competitor is on the Pareto front of a case when no other competitor
//! is both at least as fast and at least as accurate (by the largest pixel
//! error), and better in one of the two. A family's front is taken the same
//! way over the competitors' summed times and largest errors across its
//! cases.

use crate::reference::{Quality, Reference};
use crate::render::camera::Camera;
use crate::render::mesh::Shading;
use crate::render::{
    BumpSpec, Film, MeshSpec, PixelMode, RenderSettings, Renderer, Scene, render_naive,
    supersample, supersample_edges,
};
use crate::shade::brdf::Brdf;
use crate::shade::{Light, Material, Model};
use glam::Vec3;
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// The scene families the bench covers, in the order it runs them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Family {
    /// The lab sphere under one directional light: Lambert, Phong and
    /// Blinn-Phong across exponents, with the exact reference.
    LabSphere,
    /// A hard-edged spot light on the ground plane, the sphere casting its
    /// shadow, seen from the front and above.
    SpotPlane,
    /// The sphere with a procedural bump map.
    BumpSphere,
    /// Tessellated spheres lit at the vertices.
    MeshGouraud,
    /// Tessellated spheres with the normal interpolated and lit per sample.
    MeshPhong,
    /// The sphere under the Cook-Torrance microfacet BRDF.
    CookTorrance,
}

impl Family {
    /// Every family, in run order.
    pub const ALL: [Family; 6] = [
        Family::LabSphere,
        Family::SpotPlane,
        Family::BumpSphere,
        Family::MeshGouraud,
        Family::MeshPhong,
        Family::CookTorrance,
    ];

    /// The name `--family` takes and the reports print.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Family::LabSphere => "lab-sphere",
            Family::SpotPlane => "spot-plane",
            Family::BumpSphere => "bump-sphere",
            Family::MeshGouraud => "mesh-gouraud",
            Family::MeshPhong => "mesh-phong",
            Family::CookTorrance => "cook-torrance",
        }
    }
}

impl std::str::FromStr for Family {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Family::ALL
            .into_iter()
            .find(|f| f.name() == s)
            .ok_or_else(|| {
                let names: Vec<_> = Family::ALL.iter().map(|f| f.name()).collect();
                format!("expected one of {}, got '{s}'", names.join(", "))
            })
    }
}

impl std::fmt::Display for Family {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The ways of computing a pixel that the bench compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum Competitor {
    /// The lab's centre mode: one sample at the pixel centre.
    #[serde(rename = "centre")]
    Centre,
    /// Uniform 4×4 supersampling, as it is usually done: centre mode at 4×
    /// the resolution, box-filtered down.
    #[serde(rename = "grid-4x4")]
    Grid4,
    /// Uniform 16×16 supersampling, the same way.
    #[serde(rename = "grid-16x16")]
    Grid16,
    /// The Foundation's naive loop: one thread, scalar, one sample a pixel.
    /// The loop draws the lab sphere only; other scenes run the lab's
    /// centre mode on one thread instead.
    #[serde(rename = "naive-centre")]
    NaiveCentre,
    /// The Foundation's naive loop: one thread, scalar, a fixed 4×4 grid
    /// (other scenes: [`Competitor::Grid4`] on one thread).
    #[serde(rename = "naive-4x4")]
    Naive4,
    /// The lab's default: aa, adaptive, to its error bound.
    #[serde(rename = "adaptive")]
    Adaptive,
}

impl Competitor {
    /// Every competitor, in run order.
    pub const ALL: [Competitor; 6] = [
        Competitor::Centre,
        Competitor::Grid4,
        Competitor::Grid16,
        Competitor::NaiveCentre,
        Competitor::Naive4,
        Competitor::Adaptive,
    ];

    /// The name the reports print.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Competitor::Centre => "centre",
            Competitor::Grid4 => "grid-4x4",
            Competitor::Grid16 => "grid-16x16",
            Competitor::NaiveCentre => "naive-centre",
            Competitor::Naive4 => "naive-4x4",
            Competitor::Adaptive => "adaptive",
        }
    }
}

/// Where a case's reference comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReferenceKind {
    /// [`crate::reference`]'s exact pixel integral (error ≤ 1e-6).
    Exact,
    /// A uniform n×n grid of the toolbox's shading, summed in f64. Its own
    /// error is that of the grid: up to about 1/(2n) of a jump at an edge
    /// crossing a pixel, O(1/n²) of the curvature elsewhere.
    Grid(usize),
    /// The n×n grid where a pixel has no edge, and the integral across the
    /// edges ([`crate::render::supersample_edges`]) where it has: for the
    /// toolbox's exact surfaces, whose edges (silhouette, cone, shadow,
    /// terminator) a grid gets only to about 1/(2n) of the jump.
    Edges(usize),
}

/// One scene at one size.
#[derive(Debug, Clone, Serialize)]
pub struct Case {
    /// Which family.
    pub family: Family,
    /// What varies within the family, as the reports print it.
    pub label: String,
    /// Width and height in pixels.
    pub width: usize,
    pub height: usize,
    /// The reference the errors are taken against.
    pub reference: ReferenceKind,
    /// The scene itself, as `Scene`'s RON or JSON spells it.
    pub scene: Scene,
}

/// How much the bench runs.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Plan {
    /// A reduced set (smaller images, fewer cases and frames) that runs in
    /// seconds.
    pub quick: bool,
    /// Only these families; empty is all.
    pub families: Vec<Family>,
}

/// The target scene of the fast-and-accurate issue: Blinn-Phong,
/// L = (1,1,1)/√3, ka = 0.1, kd = 0.6, ks = 0.3, n = 100, Ia = 1, white.
#[must_use]
pub fn target_scene(model: Model, shininess: f32) -> Scene {
    Scene {
        material: Material {
            ka: 0.1,
            kd: 0.6,
            ks: if model == Model::Lambert { 0.0 } else { 0.3 },
            shininess,
            ..Material::default()
        },
        model,
        lights: vec![Light::Directional {
            direction: Vec3::ONE.normalize(),
            color: Vec3::ONE,
        }],
        ambient_light: Vec3::ONE,
        ..Scene::default()
    }
}

/// The `spot-plane` family's scene: [`spot_scene`] at 25°, with a dim
/// fill light.
fn spot_plane_scene() -> Scene {
    let mut scene = spot_scene(25.0);
    scene.lights.extend(Light::directional(
        Vec3::new(-1.0, 1.0, 1.0),
        Vec3::new(0.15, 0.15, 0.2),
    ));
    scene
}

/// A hard-edged spot light of the given half-angle (degrees) over the
/// plane and the sphere, seen from above.
#[must_use]
pub fn spot_scene(half_angle: f32) -> Scene {
    let spot = Light::spot(
        Vec3::new(0.0, 3.0, 1.5),
        Vec3::new(0.0, -1.0, -0.5),
        half_angle,
        0.0,
        None,
        Vec3::new(1.0, 0.9, 0.7),
    );
    Scene {
        lights: spot.into_iter().collect(),
        camera: Camera {
            view_az: 90.0,
            view_el: 70.0,
            extent: 2.5,
            ..Camera::default()
        },
        plane: true,
        ..target_scene(Model::BlinnPhong, 32.0)
    }
}

/// The `bump-sphere` family's scene: the `bumps` map at this strength.
#[must_use]
pub fn bump_scene(strength: f32) -> Scene {
    let mut scene = target_scene(Model::BlinnPhong, 32.0);
    scene.object.bump = Some(BumpSpec {
        source: "bumps".to_string(),
        strength,
    });
    scene
}

/// The mesh families' scene: this mesh, shaded so.
#[must_use]
pub fn mesh_scene(mesh: &str, shading: Shading) -> Scene {
    let mut scene = target_scene(Model::BlinnPhong, 32.0);
    scene.object.mesh = Some(MeshSpec {
        mesh: mesh.to_string(),
        shading,
        renormalize: true,
    });
    scene
}

fn cook_torrance_scene(alpha: f32) -> Scene {
    Scene {
        brdf: Some(Brdf::CookTorrance { alpha, f0: 0.04 }),
        material: Material {
            kd: 0.6,
            ..target_scene(Model::BlinnPhong, 100.0).material
        },
        ..target_scene(Model::BlinnPhong, 100.0)
    }
}

/// The cases of `plan`, in run order.
#[must_use]
pub fn cases(plan: &Plan) -> Vec<Case> {
    let quick = plan.quick;
    let mut out = Vec::new();
    let mut add = |family: Family, label: String, size: usize, reference, scene| {
        if plan.families.is_empty() || plan.families.contains(&family) {
            out.push(Case {
                family,
                label,
                width: size,
                height: size,
                reference,
                scene,
            });
        }
    };
    // 1. The lab sphere, exact.
    let sphere = if quick { 128 } else { 256 };
    let exponents: &[f32] = if quick {
        &[100.0]
    } else {
        &[10.0, 100.0, 1000.0, 1e5]
    };
    add(
        Family::LabSphere,
        "lambert".to_string(),
        sphere,
        ReferenceKind::Exact,
        target_scene(Model::Lambert, 1.0),
    );
    for model in [Model::Phong, Model::BlinnPhong] {
        for &n in exponents {
            add(
                Family::LabSphere,
                format!("{model} n={n}"),
                sphere,
                ReferenceKind::Exact,
                target_scene(model, n),
            );
        }
    }
    if !quick {
        add(
            Family::LabSphere,
            "blinn-phong n=100 (the target scene)".to_string(),
            512,
            ReferenceKind::Exact,
            target_scene(Model::BlinnPhong, 100.0),
        );
    }
    // 2. Toolbox scenes against a 64×64 grid (32×32 when quick), integrated
    // across the edges of exact surfaces.
    let (size, grid) = if quick { (64, 32) } else { (128, 64) };
    add(
        Family::SpotPlane,
        "hard-edged spot, 25°".to_string(),
        size,
        ReferenceKind::Edges(grid),
        spot_plane_scene(),
    );
    let strengths: &[f32] = if quick { &[0.05] } else { &[0.02, 0.05] };
    for &s in strengths {
        add(
            Family::BumpSphere,
            format!("bumps, strength {s}"),
            size,
            ReferenceKind::Edges(grid),
            bump_scene(s),
        );
    }
    // 3. Meshes, against the same grid (rasterised strip by strip).
    let meshes: &[&str] = if quick {
        &["ico:2"]
    } else {
        &["uv:8", "ico:2", "ico:4"]
    };
    for (family, shading) in [
        (Family::MeshGouraud, Shading::Gouraud),
        (Family::MeshPhong, Shading::Phong),
    ] {
        for &m in meshes {
            add(
                family,
                m.to_string(),
                size,
                ReferenceKind::Grid(grid),
                mesh_scene(m, shading),
            );
        }
    }
    let alphas: &[f32] = if quick { &[0.2] } else { &[0.2, 0.05] };
    for &a in alphas {
        add(
            Family::CookTorrance,
            format!("α = {a}"),
            size,
            ReferenceKind::Edges(grid),
            cook_torrance_scene(a),
        );
    }
    out
}

/// Frame times of one competitor, in milliseconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Timing {
    pub median_ms: f64,
    pub min_ms: f64,
    pub max_ms: f64,
    /// Frames timed (after one warm-up frame, which is dropped).
    pub frames: usize,
}

/// One competitor on one case.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    pub competitor: Competitor,
    /// What it was run with, as a reader would reproduce it.
    pub settings: String,
    pub timing: Timing,
    /// The largest |pixel − reference| over pixels and channels, linear.
    pub max_error: f64,
    /// The root mean square of pixel − reference over pixels and channels.
    pub rms_error: f64,
    /// On the case's Pareto front of (median time, max error).
    pub pareto: bool,
}

/// One case's results.
#[derive(Debug, Clone, Serialize)]
pub struct CaseResult {
    #[serde(flatten)]
    pub case: Case,
    /// Seconds the reference took (not part of any competitor's time).
    pub reference_seconds: f64,
    pub outcomes: Vec<Outcome>,
}

/// A competitor across a family's cases.
#[derive(Debug, Clone, Serialize)]
pub struct FamilyOutcome {
    pub competitor: Competitor,
    /// The sum of its median frame times over the family's cases.
    pub total_median_ms: f64,
    /// Its largest pixel error over the family's cases.
    pub max_error: f64,
    /// Its RMS error over all the family's pixels.
    pub rms_error: f64,
    /// On the family's Pareto front of (total time, max error).
    pub pareto: bool,
}

/// One family's summary.
#[derive(Debug, Clone, Serialize)]
pub struct FamilyResult {
    pub family: Family,
    pub cases: usize,
    pub outcomes: Vec<FamilyOutcome>,
}

/// Under what the numbers were measured.
#[derive(Debug, Clone, Serialize)]
pub struct Conditions {
    /// The crate's version.
    pub version: String,
    /// Worker threads of the parallel competitors.
    pub threads: usize,
    pub quick: bool,
    /// The aa competitors' error bound (`--tolerance`'s default).
    pub tolerance: f32,
    /// The processor, where the front end could read it.
    pub cpu: Option<String>,
}

impl Conditions {
    /// This build's and this machine's, for `plan`.
    fn of(plan: &Plan, cpu: Option<String>) -> Self {
        Conditions {
            version: env!("CARGO_PKG_VERSION").to_string(),
            threads: rayon::current_num_threads(),
            quick: plan.quick,
            tolerance: crate::render::DEFAULT_TOLERANCE,
            cpu,
        }
    }

    /// A table's first words: `shadelab VERSION COMMAND[ --quick]: N
    /// threads[, CPU]`.
    fn heading(&self, command: &str) -> String {
        format!(
            "shadelab {} {command}{}: {} threads{}",
            self.version,
            if self.quick { " --quick" } else { "" },
            self.threads,
            self.cpu
                .as_deref()
                .map(|p| format!(", {p}"))
                .unwrap_or_default(),
        )
    }
}

/// Everything one run measured.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub conditions: Conditions,
    pub cases: Vec<CaseResult>,
    pub families: Vec<FamilyResult>,
}

/// What the bench reports while it runs.
#[derive(Debug, Clone, Copy)]
pub enum Progress<'a> {
    /// Case `index` (from 0) of `total` begins.
    Case {
        index: usize,
        total: usize,
        case: &'a Case,
    },
    /// Its reference is done.
    Reference { seconds: f64 },
    /// One competitor is done.
    Competitor { outcome: &'a Outcome },
    /// One threshold setting of `--sweep` is done.
    Sweep { point: &'a sweep::SweepPoint },
}

/// Why a run failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BenchError {
    #[error("{family} {label}: {what}")]
    Case {
        family: Family,
        label: String,
        what: String,
    },
    #[error("cannot start a one-thread pool for the naive loop: {0}")]
    Pool(String),
    /// A plan with nothing to do.
    #[error("{0}")]
    Usage(String),
}

/// How long a case's competitors are timed.
#[derive(Debug, Clone, Copy)]
struct Budget {
    /// Keep timing until every competitor has spent about this long…
    seconds: f64,
    /// …and has at least this many frames…
    min_frames: usize,
    /// …but no more than this many.
    max_frames: usize,
    /// A batch of quick frames starts with untimed ones for at least this
    /// long (see [`time_interleaved`]).
    warm_seconds: f64,
}

impl Budget {
    fn of(plan: &Plan) -> Self {
        if plan.quick {
            Budget {
                seconds: 0.05,
                min_frames: 2,
                max_frames: 20,
                warm_seconds: 0.002,
            }
        } else {
            Budget {
                seconds: 0.5,
                min_frames: 5,
                max_frames: 200,
                warm_seconds: 0.01,
            }
        }
    }
}

/// The median, min and max of `ms` (not empty).
fn timing(mut ms: Vec<f64>) -> Timing {
    ms.sort_by(f64::total_cmp);
    let n = ms.len();
    let median = if n % 2 == 1 {
        ms[n / 2]
    } else {
        0.5 * (ms[n / 2 - 1] + ms[n / 2])
    };
    Timing {
        median_ms: median,
        min_ms: ms[0],
        max_ms: ms[n - 1],
        frames: n,
    }
}

/// The largest and the RMS difference of `film` from `reference`, over
/// pixels and channels.
#[must_use]
pub fn errors(film: &[[f32; 3]], reference: &[[f64; 3]]) -> (f64, f64) {
    let mut max = 0.0f64;
    let mut sum2 = 0.0f64;
    for (p, r) in film.iter().zip(reference) {
        for c in 0..3 {
            let d = (f64::from(p[c]) - r[c]).abs();
            // A NaN pixel is the worst error there is, not a skipped one.
            let d = if d.is_nan() { f64::INFINITY } else { d };
            max = max.max(d);
            sum2 += d * d;
        }
    }
    let n = (3 * reference.len().min(film.len())).max(1);
    (max, (sum2 / n as f64).sqrt())
}

/// Which of `points` (time, error) are on the Pareto front: no other point
/// is at most as slow and at most as wrong, and strictly better in one.
#[must_use]
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<bool> {
    points
        .iter()
        .map(|&(t, e)| {
            !points
                .iter()
                .any(|&(t2, e2)| t2 <= t && e2 <= e && (t2 < t || e2 < e))
        })
        .collect()
}

/// The reference image of `case`.
fn reference(case: &Case) -> Result<Vec<[f64; 3]>, String> {
    let (w, h) = (case.width, case.height);
    match case.reference {
        ReferenceKind::Exact => {
            if !case.scene.is_lab_sphere() {
                return Err("the exact reference covers the lab sphere only".to_string());
            }
            let img = Reference::new(&case.scene).aa_image(w, h, Quality::STANDARD);
            Ok(img.px.iter().map(|p| p.value).collect())
        }
        ReferenceKind::Grid(n) => {
            let mut out = vec![[0.0; 3]; w * h];
            supersample(&case.scene, w, h, n, &mut out, |v| v)?;
            Ok(out)
        }
        ReferenceKind::Edges(n) => {
            let mut out = vec![[0.0; 3]; w * h];
            supersample_edges(&case.scene, w, h, n, &mut out, |v| v)?;
            Ok(out)
        }
    }
}

/// What a competitor is run with, for the reports.
fn settings_of(c: Competitor, case: &Case) -> String {
    let lab = case.scene.is_lab_sphere();
    match c {
        Competitor::Centre => "--pixel centre".to_string(),
        Competitor::Grid4 => "--pixel centre at 4W×4H, box-filtered down".to_string(),
        Competitor::Grid16 => "--pixel centre at 16W×16H, box-filtered down".to_string(),
        Competitor::NaiveCentre if lab => "naive loop, centre".to_string(),
        Competitor::Naive4 if lab => "naive loop, fixed 4×4".to_string(),
        Competitor::NaiveCentre => "--pixel centre, one thread".to_string(),
        Competitor::Naive4 => "grid-4x4, one thread".to_string(),
        Competitor::Adaptive if lab => {
            format!(
                "--pixel aa --tolerance {:e}",
                crate::render::DEFAULT_TOLERANCE
            )
        }
        Competitor::Adaptive => "--pixel aa (2×2, refined where needed)".to_string(),
    }
}

/// Runs `plan`, reporting progress as it goes.
///
/// # Errors
/// A case whose scene cannot be rendered (a map that does not load), or no
/// thread pool for the naive loop.
pub fn run(
    plan: &Plan,
    cpu: Option<String>,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<Report, BenchError> {
    let cases = cases(plan);
    let budget = Budget::of(plan);
    let one_thread = one_thread_pool()?;
    let total = cases.len();
    let mut results = Vec::with_capacity(total);
    for (index, case) in cases.into_iter().enumerate() {
        let (want, reference_seconds) = begin_case(&case, (index, total), progress)?;
        let mut contenders: Vec<Contender> = Competitor::ALL
            .into_iter()
            .map(|c| Contender::new(c, &case))
            .collect();
        let timings = time_interleaved(&mut contenders, &case, budget, &one_thread);
        let mut outcomes = Vec::new();
        for (k, timing) in contenders.iter().zip(timings) {
            let (max_error, rms_error) = errors(k.film.pixels(), &want);
            outcomes.push(Outcome {
                competitor: k.competitor,
                settings: settings_of(k.competitor, &case),
                timing,
                max_error,
                rms_error,
                pareto: false,
            });
            if let Some(o) = outcomes.last() {
                progress(Progress::Competitor { outcome: o });
            }
        }
        drop(contenders);
        let points: Vec<_> = outcomes
            .iter()
            .map(|o| (o.timing.median_ms, o.max_error))
            .collect();
        for (o, front) in outcomes.iter_mut().zip(pareto_front(&points)) {
            o.pareto = front;
        }
        results.push(CaseResult {
            case,
            reference_seconds,
            outcomes,
        });
    }
    let families = summarise(&results);
    Ok(Report {
        conditions: Conditions::of(plan, cpu),
        cases: results,
        families,
    })
}

/// The pool the one-thread competitors run in.
fn one_thread_pool() -> Result<rayon::ThreadPool, BenchError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| BenchError::Pool(e.to_string()))
}

/// Announces case `index` of `total`, computes its reference and reports
/// how long that took: the reference and the seconds.
fn begin_case(
    case: &Case,
    (index, total): (usize, usize),
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<(Vec<[f64; 3]>, f64), BenchError> {
    progress(Progress::Case { index, total, case });
    let t = Instant::now();
    let want = reference(case).map_err(|what| BenchError::Case {
        family: case.family,
        label: case.label.clone(),
        what,
    })?;
    let seconds = t.elapsed().as_secs_f64();
    progress(Progress::Reference { seconds });
    Ok((want, seconds))
}

/// One competitor's state on one case: its film (the picture compared) and
/// what it renders with.
struct Contender {
    competitor: Competitor,
    film: Film,
    renderer: Renderer,
    /// The n×-resolution centre image the uniform grids filter down.
    fine: Film,
    /// The hard (refined) pixels of its last render by the lab's renderer.
    hard_pixels: u64,
}

impl Contender {
    fn new(competitor: Competitor, case: &Case) -> Self {
        Self {
            competitor,
            film: Film::new(case.width, case.height),
            renderer: Renderer::new(),
            fine: Film::new(1, 1),
            hard_pixels: 0,
        }
    }

    /// The same rendering the toolbox's aa with other thresholds.
    fn with_refine(mut self, refine: crate::render::Refine) -> Self {
        self.renderer.set_refine(refine);
        self
    }

    /// Renders one frame from scratch into `self.film`.
    fn frame(&mut self, case: &Case, one_thread: &rayon::ThreadPool) {
        let (w, h) = (case.width, case.height);
        let scene = &case.scene;
        match self.competitor {
            Competitor::Centre => self.render(scene, w, h, PixelMode::Centre),
            Competitor::Adaptive => self.render(scene, w, h, PixelMode::Aa),
            Competitor::Grid4 => self.grid(scene, w, h, 4),
            Competitor::Grid16 => self.grid(scene, w, h, 16),
            Competitor::NaiveCentre if scene.is_lab_sphere() => {
                self.film = render_naive(
                    scene,
                    &RenderSettings::new(w, h).with_pixel(PixelMode::Centre),
                );
            }
            Competitor::Naive4 if scene.is_lab_sphere() => {
                self.film = render_naive(scene, &RenderSettings::new(w, h));
            }
            Competitor::NaiveCentre => {
                one_thread.install(|| self.render(scene, w, h, PixelMode::Centre));
            }
            Competitor::Naive4 => one_thread.install(|| self.grid(scene, w, h, 4)),
        }
    }

    /// The lab's renderer, every cache invalidated first (as `--repeat`).
    fn render(&mut self, scene: &Scene, w: usize, h: usize, pixel: PixelMode) {
        self.renderer.invalidate();
        let settings = RenderSettings::new(w, h).with_pixel(pixel);
        self.hard_pixels = self
            .renderer
            .render_into(scene, &settings, &mut self.film)
            .hard_pixels;
    }

    /// Uniform n×n supersampling as it is usually done: the centre-mode
    /// image at n·W × n·H, whose pixel centres are exactly the n×n grid's
    /// points, box-filtered down (rows in parallel).
    fn grid(&mut self, scene: &Scene, w: usize, h: usize, n: usize) {
        self.renderer.invalidate();
        let settings = RenderSettings::new(w * n, h * n).with_pixel(PixelMode::Centre);
        let _ = self.renderer.render_into(scene, &settings, &mut self.fine);
        self.film.resize(w, h);
        let fine = self.fine.pixels();
        let inv = 1.0 / (n * n) as f32;
        self.film
            .pixels_mut()
            .par_chunks_mut(w.max(1))
            .enumerate()
            .for_each(|(j, row)| {
                for (i, px) in row.iter_mut().enumerate() {
                    let mut sum = [0.0f32; 3];
                    for b in 0..n {
                        let start = (j * n + b) * w * n + i * n;
                        for p in &fine[start..start + n] {
                            for c in 0..3 {
                                sum[c] += p[c];
                            }
                        }
                    }
                    *px = sum.map(|v| v * inv);
                }
            });
    }
}

/// Times every contender on `case`, interleaved: after one warm-up frame
/// each, rounds in which every contender renders about equally long (a
/// quick one several frames, a slow one one), until each has its frames;
/// so a slow phase of the host, or the aftermath of the reference's large
/// buffers, falls on all of them alike. Each contender's last film is what
/// its errors are taken of.
fn time_interleaved(
    contenders: &mut [Contender],
    case: &Case,
    budget: Budget,
    one_thread: &rayon::ThreadPool,
) -> Vec<Timing> {
    let mut first = Vec::with_capacity(contenders.len());
    for k in contenders.iter_mut() {
        let t = Instant::now();
        k.frame(case, one_thread);
        first.push(t.elapsed().as_secs_f64().max(1e-7));
    }
    // Frames per round: about the slowest contender's warm-up time in each,
    // spread over at least `min_frames` rounds.
    let slowest = first.iter().copied().fold(0.0, f64::max);
    let most = (budget.max_frames / budget.min_frames).max(1);
    let per_round: Vec<usize> = first
        .iter()
        .map(|&t| ((slowest / t).round() as usize).clamp(1, most))
        .collect();
    let mut ms: Vec<Vec<f64>> = vec![Vec::new(); contenders.len()];
    let start = Instant::now();
    loop {
        for ((k, times), &n) in contenders.iter_mut().zip(&mut ms).zip(&per_round) {
            let n = n.min(budget.max_frames - times.len().min(budget.max_frames));
            // A batch of quick frames starts with untimed ones, for at
            // least `warm_seconds`: the worker threads slept through the
            // one-thread contenders, and waking them (tens of µs to a
            // millisecond here) is not the renderer's time; nor is the
            // slower phase this host falls into for a while after one
            // thread has worked alone, which a few milliseconds of frames
            // on both threads end (one frame did not). A slow frame's
            // wake-up is lost in it.
            if n > 1 {
                let warm = Instant::now();
                k.frame(case, one_thread);
                while warm.elapsed().as_secs_f64() < budget.warm_seconds {
                    k.frame(case, one_thread);
                }
            }
            for _ in 0..n {
                let t = Instant::now();
                k.frame(case, one_thread);
                times.push(t.elapsed().as_secs_f64() * 1e3);
            }
        }
        let enough = ms.iter().all(|t| t.len() >= budget.min_frames);
        let spent = start.elapsed().as_secs_f64();
        if enough && spent >= budget.seconds * contenders.len() as f64 {
            break;
        }
        if ms.iter().all(|t| t.len() >= budget.max_frames) {
            break;
        }
    }
    ms.into_iter().map(timing).collect()
}

/// Each family's competitors over its cases, with the family's front.
fn summarise(results: &[CaseResult]) -> Vec<FamilyResult> {
    let mut out = Vec::new();
    for family in Family::ALL {
        let cases: Vec<_> = results.iter().filter(|r| r.case.family == family).collect();
        if cases.is_empty() {
            continue;
        }
        let mut outcomes: Vec<FamilyOutcome> = Competitor::ALL
            .into_iter()
            .map(|c| {
                let mut total = 0.0;
                let mut max = 0.0f64;
                let mut sum2 = 0.0;
                let mut n = 0.0;
                for r in &cases {
                    if let Some(o) = r.outcomes.iter().find(|o| o.competitor == c) {
                        let px = (r.case.width * r.case.height) as f64;
                        total += o.timing.median_ms;
                        max = max.max(o.max_error);
                        sum2 += o.rms_error * o.rms_error * px;
                        n += px;
                    }
                }
                FamilyOutcome {
                    competitor: c,
                    total_median_ms: total,
                    max_error: max,
                    rms_error: if n > 0.0 { (sum2 / n).sqrt() } else { 0.0 },
                    pareto: false,
                }
            })
            .collect();
        let points: Vec<_> = outcomes
            .iter()
            .map(|o| (o.total_median_ms, o.max_error))
            .collect();
        for (o, front) in outcomes.iter_mut().zip(pareto_front(&points)) {
            o.pareto = front;
        }
        out.push(FamilyResult {
            family,
            cases: cases.len(),
            outcomes,
        });
    }
    out
}

impl Report {
    /// The per-case table and the family summary, as `shadelab bench` prints
    /// them.
    #[must_use]
    pub fn table(&self) -> String {
        use std::fmt::Write as _;
        let c = &self.conditions;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{}; errors in linear radiance (1 = white) against the f64 reference; \
             times are medians of frames rendered from scratch; * = on the Pareto front of (time, max error)",
            c.heading("bench"),
        );
        let _ = writeln!(
            s,
            "\n{:<14} {:<38} {:>9} {:<10} {:<13} {:>10} {:>10} {:>10} {:>9} {:>9}  front  settings",
            "family",
            "case",
            "size",
            "reference",
            "competitor",
            "median ms",
            "min ms",
            "max ms",
            "max err",
            "rms err"
        );
        for r in &self.cases {
            let reference = match r.case.reference {
                ReferenceKind::Exact => "exact".to_string(),
                ReferenceKind::Grid(n) => format!("grid {n}²"),
                ReferenceKind::Edges(n) => format!("edges {n}²"),
            };
            for o in &r.outcomes {
                let _ = writeln!(
                    s,
                    "{:<14} {:<38} {:>9} {:<10} {:<13} {:>10} {:>10} {:>10} {:>9} {:>9}  {:<5}  {}",
                    r.case.family.name(),
                    r.case.label,
                    format!("{}×{}", r.case.width, r.case.height),
                    reference,
                    o.competitor.name(),
                    ms(o.timing.median_ms),
                    ms(o.timing.min_ms),
                    ms(o.timing.max_ms),
                    sci(o.max_error),
                    sci(o.rms_error),
                    if o.pareto { "*" } else { "" },
                    o.settings
                );
            }
        }
        let _ = writeln!(
            s,
            "\n{:<14} {:>5} {:<13} {:>14} {:>9} {:>9}  front",
            "family", "cases", "competitor", "Σ median ms", "max err", "rms err"
        );
        for f in &self.families {
            for o in &f.outcomes {
                let _ = writeln!(
                    s,
                    "{:<14} {:>5} {:<13} {:>14} {:>9} {:>9}  {}",
                    f.family.name(),
                    f.cases,
                    o.competitor.name(),
                    ms(o.total_median_ms),
                    sci(o.max_error),
                    sci(o.rms_error),
                    if o.pareto { "*" } else { "" }
                );
            }
        }
        s
    }
}

/// Milliseconds with three significant digits or more.
fn ms(v: f64) -> String {
    if v >= 100.0 {
        format!("{v:.0}")
    } else if v >= 10.0 {
        format!("{v:.1}")
    } else if v >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

fn sci(v: f64) -> String {
    if v == 0.0 {
        "0".to_string()
    } else {
        format!("{v:.1e}")
    }
}

/// Run time against max error, one panel a family (log-log), the Pareto
/// front ringed and joined: what `shadelab bench --plot` draws.
///
/// # Errors
/// A size the diagram refuses, or a report with no cases.
pub fn plot(
    report: &Report,
    width: u32,
    height: u32,
) -> Result<tiny_skia::Pixmap, crate::render::diagram::DiagramError> {
    use crate::render::diagram::{ParetoPanel, ParetoParams, ParetoPoint, pareto};
    let points: Vec<(String, Vec<ParetoPoint>)> = report
        .families
        .iter()
        .map(|f| {
            let pts = f
                .outcomes
                .iter()
                .map(|o| ParetoPoint {
                    // A frame too quick for the clock still has a place.
                    time_ms: o.total_median_ms.max(1e-6),
                    error: o.max_error,
                    series: Competitor::ALL
                        .iter()
                        .position(|&c| c == o.competitor)
                        .unwrap_or(0),
                    front: o.pareto,
                })
                .collect();
            (
                format!(
                    "{} ({} case{})",
                    f.family,
                    f.cases,
                    if f.cases == 1 { "" } else { "s" }
                ),
                pts,
            )
        })
        .collect();
    let panels: Vec<ParetoPanel<'_>> = points
        .iter()
        .map(|(title, pts)| ParetoPanel { title, points: pts })
        .collect();
    let names: Vec<&str> = Competitor::ALL.iter().map(|c| c.name()).collect();
    let c = &report.conditions;
    let subtitle = format!(
        "shadelab {} bench{} · {} threads{} · median ms per frame from scratch, summed over a family's cases",
        c.version,
        if c.quick { " --quick" } else { "" },
        c.threads,
        c.cpu
            .as_deref()
            .map(|p| format!(" · {p}"))
            .unwrap_or_default()
    );
    pareto(
        &ParetoParams {
            title: "Run time (ms per frame) against the largest pixel error, per scene family",
            subtitle: &subtitle,
            series: &names,
            panels: &panels,
        },
        width,
        height,
    )
}

#[cfg(test)]
mod tests;

pub mod sweep;

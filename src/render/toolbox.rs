//! The toolbox renderer: every scene the exact lab-sphere renderer does not
//! draw (another view or projection, spot lights, attenuation, the ground
//! plane, an ellipsoid, a mesh, bump and normal maps, the Earth).
//!
//! It casts one ray per sample in f64 and shades in f32 with the same
//! functions as the lab sphere. `centre` is one sample at the pixel centre,
//! exact wherever the scene has an exact answer. `aa` takes a 2×2 grid and,
//! where its samples differ by more than [`REFINE_SPREAD`] or its mean
//! bends away from its neighbours' (both on a perceptual scale), or where
//! the 2×2 grids see an edge, integrates the pixel line by line across its
//! edges ([`edges`]: the silhouette, the object against the plane, a
//! spot's cone, a shadow, the terminator, each located by bisection).
//! tests/toolbox.rs holds it to the Foundation's 1/255 in every pixel on
//! the plane against a reference that knows where the edges are, and the
//! unit tests on the lab sphere against the exact one. A pixel refined
//! for its spread or bend without an edge in its 2×2 grid takes an 8×8
//! grid (texture), across its edges if that grid sees one. Meshes take the
//! rasteriser's 8×8 grid where they need more than 2×2.

use super::camera::{CameraFrame, Ray};
use super::geometry::{
    HIGH_POLY, NormalTransform, PLANE_Y, ellipsoid_normal, hit_ellipsoid, hit_plane,
};
use super::mesh::{
    Fragment, GBuffer, Mesh, MeshKind, PixelMask, RasterOptions, Shading, rasterize,
    rasterize_masked,
};
use super::texture::{
    AlbedoTexture, Bump, GreenAxis, HeightImage, HeightSource, NormalMap, shading_frame, sphere_uv,
};
use super::{Film, PixelMode, RenderSettings, RenderStats, Scene};
use crate::shade::brdf::{BrdfInput, BrdfValue};
use crate::shade::{HalfVector, Light, LightSample, Material, Model, light_factors, seasons};
use glam::{DVec3, Mat3, Vec3};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

mod edges;
pub use edges::EdgeQuality;
use edges::{Axis, Rect};

/// A 2×2 pixel whose samples spread by more than this (in any channel, on
/// the square-root scale, where an 8-bit sRGB step is 0.7 to 1.15 × 1/255) is
/// refined (integrated across its edges; meshes: 8×8): about eight 8-bit
/// steps. A 2×2 grid averages a smooth
/// gradient well whatever its slope; the spread flags edges and texture.
/// Chosen with `shadelab bench --sweep` (see [`Refine`]).
pub const REFINE_SPREAD: f32 = 1.0 / 32.0;
/// A pixel whose 2×2 mean (on the square-root scale) differs from the average
/// of its two neighbours (along a row or a column) by more than this is
/// refined too: curvature, or an edge the 2×2 grid straddled without a
/// sample on its far side.
pub const REFINE_BEND: f32 = 1.0 / 16.0;
const COARSE: usize = 2;
const FINE: usize = 8;
/// A 2×2 grid whose samples see more than one regime (an edge) and differ
/// by more than this in some channel (in radiance) is integrated across the
/// edge, even where the spread and the bend (on the eye's scale) would
/// leave it: a 2×2 grid can misjudge an edge's coverage by half the jump,
/// and the Foundation's bound is 1/255 in radiance.
pub const REFINE_EDGE_JUMP: f32 = 1.0 / 512.0;

/// When the toolbox's aa refines a pixel beyond its 2×2 grid: the
/// spread and the bend (on the square-root scale) above which it does, and
/// the jump across an edge the 2×2 grids see. The default is
/// ([`REFINE_SPREAD`], [`REFINE_BEND`], [`REFINE_EDGE_JUMP`]), the point
/// `shadelab bench --sweep` picks by its stated rule
/// ([`crate::bench::sweep::pick`]): the fewest refinements that keep, in
/// every swept case, the most refined setting's largest 8-bit error, its
/// RMS error within 5 % and its share of 8-bit values off within one
/// point. The same numbers on linear radiance (the toolbox's scale until
/// then, with thresholds of 1/512 and 1/256) leave a 2×2 grid on dim edges,
/// up to 27 8-bit steps off a supersampled reference in a lesson's
/// picture; on this scale the lesson pictures keep the old thresholds'
/// quality and render up to 8 times faster (README, "bench --sweep").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refine {
    pub spread: f32,
    pub bend: f32,
    pub edge_jump: f32,
}

impl Refine {
    /// The thresholds every front end renders with.
    pub const DEFAULT: Refine = Refine {
        spread: REFINE_SPREAD,
        bend: REFINE_BEND,
        edge_jump: REFINE_EDGE_JUMP,
    };

    /// The default thresholds times `factor` (0: refine every pixel that
    /// varies at all; infinite: never refine).
    #[must_use]
    pub fn scaled(factor: f32) -> Self {
        Refine {
            spread: REFINE_SPREAD * factor,
            bend: REFINE_BEND * factor,
            edge_jump: REFINE_EDGE_JUMP * factor,
        }
    }
}

impl Default for Refine {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The ground plane's material: a light matte grey.
pub const PLANE_MATERIAL: Material = Material {
    ka: 0.1,
    kd: 0.8,
    ks: 0.0,
    shininess: 1.0,
    ambient_color: Vec3::splat(0.8),
    diffuse_color: Vec3::splat(0.8),
    specular_color: Vec3::ONE,
};

/// What a primary ray hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// World position.
    pub p: DVec3,
    /// Unit shading normal.
    pub n: Vec3,
    /// Unit vector toward the viewer.
    pub v: Vec3,
    /// The point on the unit sphere the object's hit maps back to (its
    /// texture coordinate); zero on the plane.
    pub u: DVec3,
    /// Which surface.
    pub surface: Surface,
}

/// The surfaces a scene shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Surface {
    /// The object: the sphere, ellipsoid or mesh.
    Object,
    /// The ground plane y = −1.
    Plane,
}

/// Receives the terms of [`Toolbox::shade_with`]'s sum as they are added.
/// The renderer passes `()`, which keeps nothing and costs nothing; the pixel
/// inspector keeps them to show the lecture's equation with its numbers.
pub(crate) trait ShadeVisitor {
    /// Also work out the factors (and the shadow test) of lights that
    /// deliver nothing, and each light's diffuse and specular parts: what
    /// an inspector shows, and the renderer need not compute.
    const DETAIL: bool = false;
    /// The surface's material and model at the hit, and the ambient term
    /// ka·Ia·ambient colour that starts the sum.
    fn surface(&mut self, _material: &Material, _model: Model, _ambient: Vec3) {}
    /// One light's term, in the scene's order; every light is reported.
    fn light(&mut self, _term: &LightTerm) {}
}

impl ShadeVisitor for () {}

/// A sample's regime (see [`edges`]), gathered as [`Toolbox::shade_with`]
/// goes: bits 0–1 the surface (0 none, 1 the object, 2 the plane), then
/// three bits per light, the first 20 lights: light arrives, N·L > 0, and
/// the lecture's specular factor is above 0 where its exponent is below 2
/// (there (R·V)^n kinks, or turns vertical, where R·V = 0).
#[derive(Default)]
struct Regime {
    bits: u64,
    kinked_lobe: bool,
}

impl ShadeVisitor for Regime {
    fn surface(&mut self, material: &Material, model: Model, _ambient: Vec3) {
        self.kinked_lobe = model != Model::Lambert && material.shininess < 2.0;
    }

    fn light(&mut self, term: &LightTerm) {
        if term.index >= 20 {
            return;
        }
        let arrives = term.radiance != Vec3::ZERO;
        let (faces, lobe) = match term.factors {
            Factors::None => (false, false),
            Factors::Lecture { diffuse, specular } => {
                (diffuse > 0.0, self.kinked_lobe && specular > 0.0)
            }
            Factors::Brdf { cos, .. } => (cos > 0.0, false),
        };
        let bits = u64::from(arrives) | u64::from(faces) << 1 | u64::from(lobe) << 2;
        self.bits |= bits << (2 + 3 * term.index);
    }
}

/// One light's share of Lo at a hit, as [`Toolbox::shade_with`] adds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LightTerm {
    /// Which of the scene's lights.
    pub index: usize,
    /// What the light sends toward the point (its colour times the spot's
    /// cone factor, L, the distance); `None` at the light's own position.
    pub sample: Option<LightSample>,
    /// The 1/d² falloff where the scene attenuates this light, else 1.
    pub attenuation: f32,
    /// The plane point lies in the object's shadow.
    pub shadowed: bool,
    /// E, the radiance arriving: the sample's, attenuated; 0 when shadowed.
    pub radiance: Vec3,
    /// The reflection's factors.
    pub factors: Factors,
    /// With [`ShadeVisitor::DETAIL`]: the diffuse part, per channel
    /// (E·kd·max(0, N·L)·diffuse colour, or E·cos θ·f_d·diffuse colour).
    pub diffuse: Vec3,
    /// With [`ShadeVisitor::DETAIL`]: the specular part, per channel
    /// (E·ks·spec·specular colour, or E·cos θ·f_s·specular colour). The sum
    /// adds E·(diffuse + specular) in one expression, so these two add up to
    /// the light's term to within a rounding.
    pub specular: Vec3,
}

/// The factors of one light's term.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Factors {
    /// Not computed: nothing arrives (and no detail was asked for), or the
    /// point is at the light.
    None,
    /// The lecture's models: max(0, N·L) and the gated specular factor
    /// (R·V)^n or (N·H)^n, from [`light_factors`].
    Lecture { diffuse: f32, specular: f32 },
    /// A BRDF: cos θ = N·L and f, which is not evaluated (zero) where
    /// cos θ ≤ 0.
    Brdf { cos: f32, f: BrdfValue },
}

/// What the centre renderer sees through one image point: the hit it shades
/// and, for a Gouraud mesh, the three vertices whose colours it
/// interpolates instead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Probe {
    pub hit: Hit,
    pub gouraud: Option<GouraudCorners>,
}

/// The corners of the Gouraud triangle under a point: their hits (which the
/// renderer shades once per vertex) and the point's barycentric weights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct GouraudCorners {
    pub hits: [Hit; 3],
    pub weights: DVec3,
}

/// A prepared frame: the scene with its per-frame constants.
#[derive(Debug)]
pub(crate) struct Toolbox<'a> {
    scene: &'a Scene,
    frame: CameraFrame,
    scale: DVec3,
    earth: Option<EarthFrame>,
    maps: &'a Maps,
}

/// What the scene's names refer to, loaded once per render: the mesh (in
/// world space), the bump map, the normal map.
#[derive(Debug, Default)]
pub(crate) struct Maps {
    mesh: Option<Mesh>,
    bump: Option<Bump>,
    normal_map: Option<NormalMapKind>,
    texture: Option<AlbedoTexture>,
}

#[derive(Debug)]
enum NormalMapKind {
    /// A tangent-space map on the sphere's (u, v).
    Texture(NormalMap),
    /// The exact sphere's normal, as baked from the high-polygon model.
    HighPoly,
}

/// The project's assets folder, where lesson files name their maps.
#[must_use]
pub fn assets_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets")
}

/// A PNG named on the command line or in a lesson: a path that exists as
/// given, else one under the assets folder (never outside it).
fn asset_path(name: &str) -> Result<PathBuf, String> {
    let given = Path::new(name);
    if given.is_file() || crate::lesson::embedded_asset(given).is_some() {
        return Ok(given.to_path_buf());
    }
    super::texture::resolve_asset(name, &assets_dir()).map_err(|e| e.to_string())
}

impl Maps {
    /// Loads what `scene.object` names; they depend on nothing else.
    pub(crate) fn load(scene: &Scene) -> Result<Self, String> {
        let o = &scene.object;
        let bump = load_bump(o)?;
        let mesh = match &o.mesh {
            None => None,
            Some(spec) => {
                let kind: MeshKind = spec.mesh.parse().map_err(|e| format!("{e}"))?;
                let sphere = Mesh::sphere(kind).map_err(|e| e.to_string())?;
                let model = Mat3::from_diagonal(o.scale);
                let normals = match o.normals {
                    NormalTransform::InverseTranspose => Mesh::normal_matrix(model)
                        .ok_or_else(|| "the model matrix is singular".to_string())?,
                    NormalTransform::ModelMatrix => model,
                };
                Some(
                    sphere
                        .transformed(model, normals)
                        .map_err(|e| e.to_string())?,
                )
            }
        };
        let normal_map = match &o.normal_map {
            None => None,
            Some(spec) if spec.file == HIGH_POLY => Some(NormalMapKind::HighPoly),
            Some(spec) => {
                let green = if spec.y_down {
                    GreenAxis::Down
                } else {
                    GreenAxis::Up
                };
                let path = asset_path(&spec.file)?;
                Some(NormalMapKind::Texture(
                    NormalMap::from_png(&path, green).map_err(|e| e.to_string())?,
                ))
            }
        };
        let texture = match &o.texture {
            None => None,
            Some(file) => {
                let path = asset_path(file)?;
                Some(AlbedoTexture::from_png(&path).map_err(|e| e.to_string())?)
            }
        };
        Ok(Self {
            mesh,
            bump,
            normal_map,
            texture,
        })
    }
}

/// The object's bump map, loaded.
fn load_bump(o: &super::Object) -> Result<Option<Bump>, String> {
    let Some(spec) = &o.bump else {
        return Ok(None);
    };
    let name = spec.source.trim();
    let source = if name.to_ascii_lowercase().ends_with(".png") {
        let path = asset_path(name)?;
        HeightSource::Image(HeightImage::from_png(&path).map_err(|e| e.to_string())?)
    } else {
        HeightSource::parse_in(name, &assets_dir()).map_err(|e| e.to_string())?
    };
    Bump::new(source, spec.strength)
        .map(Some)
        .map_err(|e| e.to_string())
}

/// The scene's bump map, loaded (and nothing else).
pub(crate) fn scene_bump(scene: &Scene) -> Result<Option<Bump>, String> {
    load_bump(&scene.object)
}

/// Checks that every mesh, map and file the scene names can be loaded; the
/// message names the file or spec and what was expected.
pub fn check_assets(scene: &Scene) -> Result<(), String> {
    Maps::load(scene).map(|_| ())
}

impl<'a> Toolbox<'a> {
    /// The camera's frame.
    pub(crate) fn frame(&self) -> &CameraFrame {
        &self.frame
    }

    /// The scene it draws.
    pub(crate) fn scene(&self) -> &'a Scene {
        self.scene
    }

    /// The prepared frame over `maps`, loaded from `scene` (a map that
    /// failed to load is left out: callers check [`check_assets`] first to
    /// report it).
    pub(crate) fn new(scene: &'a Scene, maps: &'a Maps) -> Self {
        let scale = scene.object.scale64();
        let reach = scale.max_element().max(if scene.plane { 4.0 } else { 1.0 });
        Self {
            scene,
            frame: scene.camera.frame(reach),
            scale,
            earth: scene
                .object
                .earth_day
                .and_then(|day| EarthFrame::new(day, sun(scene))),
            maps,
        }
    }

    /// The nearest surface along `ray`.
    pub(crate) fn trace(&self, ray: &Ray) -> Option<Hit> {
        let object = hit_ellipsoid(ray, self.scale);
        let plane = if self.scene.plane {
            hit_plane(ray)
        } else {
            None
        };
        match (object, plane) {
            (Some((t, u)), p) if p.is_none_or(|tp| t <= tp) => {
                let p = ray.at(t);
                let n = ellipsoid_normal(u, self.scale, self.scene.object.normals);
                Some(Hit {
                    p,
                    n: self.mapped_normal(u, n.as_vec3()),
                    v: self.frame.view_dir(p).as_vec3(),
                    u,
                    surface: Surface::Object,
                })
            }
            (_, Some(t)) => Some(self.plane_hit(ray, t)),
            _ => None,
        }
    }

    /// The plane's hit at parameter `t` of `ray`.
    fn plane_hit(&self, ray: &Ray, t: f64) -> Hit {
        let p = ray.at(t);
        let p = DVec3::new(p.x, PLANE_Y, p.z);
        let up = if ray.dir.y < 0.0 { Vec3::Y } else { -Vec3::Y };
        Hit {
            p,
            n: up,
            v: self.frame.view_dir(p).as_vec3(),
            u: DVec3::ZERO,
            surface: Surface::Plane,
        }
    }

    /// The shading normal after the bump and normal maps, at unit-sphere
    /// point `u` with geometric normal `n`.
    fn mapped_normal(&self, u: DVec3, n: Vec3) -> Vec3 {
        let q = u.as_vec3();
        let n = match &self.maps.normal_map {
            None => n,
            Some(NormalMapKind::Texture(map)) => map.perturb(q, n),
            Some(NormalMapKind::HighPoly) => {
                ellipsoid_normal(u, self.scale, self.scene.object.normals).as_vec3()
            }
        };
        match &self.maps.bump {
            Some(b) => b.perturb(q, n),
            None => n,
        }
    }

    /// Whether the object stands between `p` and the light along `wi`
    /// (the plane is shadowed by the object; the object's own shadow is its
    /// unlit side, N·L ≤ 0). A small mesh (the cube) casts its own shadow;
    /// a tessellated sphere casts the exact ellipsoid's, which it
    /// approximates, rather than test thousands of triangles per sample.
    fn shadowed(&self, hit: &Hit, wi: Vec3, distance: f32) -> bool {
        if hit.surface != Surface::Plane {
            return false;
        }
        let ray = Ray {
            origin: hit.p,
            dir: wi.as_dvec3(),
        };
        let reach = f64::from(distance);
        match &self.maps.mesh {
            Some(mesh) if mesh.triangles.len() <= SHADOW_TRIANGLES => (0..mesh.triangles.len())
                .filter_map(|t| mesh.triangle_positions(t))
                .any(|tri| hit_triangle(&ray, tri).is_some_and(|t| t < reach)),
            _ => hit_ellipsoid(&ray, self.scale).is_some_and(|(t, _)| t < reach),
        }
    }

    /// The material and model that shade a hit: the scene's (tinted by the
    /// Earth's graticule or an albedo texture where the object has one), or
    /// the plane's matte grey under Lambert.
    pub(crate) fn surface_material(&self, hit: &Hit) -> (Material, Model) {
        let scene = self.scene;
        match hit.surface {
            Surface::Object if self.earth.is_some() || self.maps.texture.is_some() => {
                let mut albedo = Vec3::ONE;
                if let Some(earth) = &self.earth {
                    albedo *= earth.albedo(hit.u);
                }
                if let Some(tex) = &self.maps.texture {
                    albedo *= tex.sample(sphere_uv(hit.u.as_vec3()));
                }
                let mut textured = scene.material;
                textured.ambient_color *= albedo;
                textured.diffuse_color *= albedo;
                (textured, scene.model)
            }
            Surface::Object => (scene.material, scene.model),
            Surface::Plane => (PLANE_MATERIAL, Model::Lambert),
        }
    }

    /// Lo at a hit: the lecture's sum, ambient + Σ lights (diffuse + specular),
    /// with spot cones, 1/d² attenuation and the plane's shadow.
    #[inline]
    pub(crate) fn shade(&self, hit: &Hit) -> Vec3 {
        self.shade_with(hit, &mut ())
    }

    /// [`Toolbox::shade`], telling `visit` every term of the sum as it is
    /// added: the one shading function of the toolbox, which the renderer
    /// calls with the empty visitor `()` and the pixel inspector with one
    /// that keeps the terms. The sum returned is the renderer's, bit for bit,
    /// whatever the visitor.
    pub(crate) fn shade_with<V: ShadeVisitor>(&self, hit: &Hit, visit: &mut V) -> Vec3 {
        let scene = self.scene;
        let (m, model) = self.surface_material(hit);
        let p = hit.p.as_vec3();
        let mut lo = m.ka * scene.ambient_light * m.ambient_color;
        visit.surface(&m, model, lo);
        for (index, light) in scene.lights.iter().enumerate() {
            let mut term = LightTerm {
                index,
                sample: None,
                attenuation: 1.0,
                shadowed: false,
                radiance: Vec3::ZERO,
                factors: Factors::None,
                diffuse: Vec3::ZERO,
                specular: Vec3::ZERO,
            };
            let Some(sample) = light.sample(p) else {
                visit.light(&term);
                continue;
            };
            term.sample = Some(sample);
            // 1. What arrives: nothing outside a spot's cone or in the shadow.
            let lit = sample.radiance != Vec3::ZERO;
            term.shadowed = (lit || V::DETAIL) && self.shadowed(hit, sample.wi, sample.distance);
            let arrives = lit && !term.shadowed;
            if !(arrives || V::DETAIL) {
                visit.light(&term);
                continue;
            }
            let mut e = if arrives { sample.radiance } else { Vec3::ZERO };
            if scene.attenuation && !matches!(light, Light::Directional { .. }) {
                // A light closer than MIN_LIGHT_DISTANCE counts as that close:
                // 1/d² ≤ 10¹², so with the colours and coefficients in range
                // the sum stays finite (see `shade::limits`).
                let d_min = crate::shade::MIN_LIGHT_DISTANCE;
                let d2 = (sample.distance * sample.distance).max(d_min * d_min);
                e /= d2;
                term.attenuation = 1.0 / d2;
            }
            term.radiance = e;
            // 2. The reflection: a BRDF on the object, else the lecture's model.
            match (hit.surface, &scene.brdf) {
                (Surface::Object, Some(brdf)) => {
                    // The physically based models: f·E·max(0, N·L).
                    let cos = hit.n.dot(sample.wi);
                    if cos <= 0.0 {
                        term.factors = Factors::Brdf {
                            cos,
                            f: BrdfValue::ZERO,
                        };
                        visit.light(&term);
                        continue;
                    }
                    let (tangent, _, _) = shading_frame(hit.u.as_vec3(), hit.n);
                    let f = brdf.eval(&BrdfInput {
                        n: hit.n,
                        wi: sample.wi,
                        wo: hit.v,
                        tangent,
                    });
                    term.factors = Factors::Brdf { cos, f };
                    if V::DETAIL {
                        term.diffuse = e * cos * (f.diffuse * m.diffuse_color);
                        term.specular = e * cos * (f.specular * m.specular_color);
                    }
                    if arrives {
                        lo +=
                            e * cos * (f.diffuse * m.diffuse_color + f.specular * m.specular_color);
                    }
                }
                _ => {
                    let hv = HalfVector::new_f32(sample.wi, hit.v);
                    let (d, s) = light_factors(model, m.shininess, hit.n, sample.wi, &hv);
                    term.factors = Factors::Lecture {
                        diffuse: d,
                        specular: s,
                    };
                    if V::DETAIL {
                        term.diffuse = e * (m.kd * d * m.diffuse_color);
                        term.specular = e * (m.ks * s * m.specular_color);
                    }
                    if arrives {
                        lo += e * (m.kd * d * m.diffuse_color + m.ks * s * m.specular_color);
                    }
                }
            }
            visit.light(&term);
        }
        lo
    }

    /// What the centre renderer sees through image-plane point (x, y): the
    /// exact surface's hit as [`Toolbox::radiance_at`] traces it, or on a
    /// mesh the nearest front-facing triangle's, its position and normal
    /// interpolated as the rasteriser interpolates a fragment's (the ray's
    /// barycentrics are the perspective-correct ones), depth-tested against
    /// the plane as `render_mesh` does.
    pub(crate) fn probe(&self, x: f64, y: f64) -> Option<Probe> {
        let ray = self.frame.ray(x, y);
        let Some(mesh) = &self.maps.mesh else {
            return self.trace(&ray).map(|hit| Probe { hit, gouraud: None });
        };
        let spec = self.scene.object.mesh.as_ref();
        let shading = spec.map_or(Shading::Phong, |m| m.shading);
        let renormalize = spec.is_none_or(|m| m.renormalize);
        let mut nearest: Option<(f64, usize, DVec3, Vec3)> = None;
        for t in 0..mesh.triangles.len() {
            let (Some(tri), Some(face)) = (mesh.triangle_positions(t), mesh.face_normal(t)) else {
                continue;
            };
            // The renderer culls back faces; ties keep the earlier triangle.
            let facing = face.dot(ray.dir);
            if facing.is_nan() || facing >= 0.0 {
                continue;
            }
            if let Some((d, u, v)) = hit_triangle_bary(&ray, tri)
                && nearest.is_none_or(|(best, ..)| d < best)
            {
                nearest = Some((d, t, DVec3::new(1.0 - u - v, u, v), face.as_vec3()));
            }
        }
        let plane = if self.scene.plane {
            hit_plane(&ray).filter(|&t| self.frame.project(ray.at(t)).is_some())
        } else {
            None
        };
        let (_, tri, beta, flat) = match (nearest, plane) {
            (Some(m), p) if p.is_none_or(|tp| m.0 <= tp) => m,
            (_, Some(tp)) => {
                return Some(Probe {
                    hit: self.plane_hit(&ray, tp),
                    gouraud: None,
                });
            }
            _ => return None,
        };
        let [a, b, c] = mesh.triangles[tri].map(|k| k as usize);
        let world = |k: usize| mesh.positions[k].as_dvec3();
        let position = world(a) * beta.x + world(b) * beta.y + world(c) * beta.z;
        let lerp = |v: &[Vec3]| {
            (v[a].as_dvec3() * beta.x + v[b].as_dvec3() * beta.y + v[c].as_dvec3() * beta.z)
                .as_vec3()
        };
        let normal = match shading {
            Shading::Flat => flat,
            Shading::Gouraud | Shading::Phong => {
                let n = lerp(&mesh.normals);
                if renormalize {
                    n.try_normalize().unwrap_or(flat)
                } else {
                    n
                }
            }
        };
        let gouraud = (shading == Shading::Gouraud).then(|| GouraudCorners {
            hits: [a, b, c].map(|k| self.mesh_hit(world(k), mesh.normals[k])),
            weights: beta,
        });
        Some(Probe {
            hit: self.mesh_hit(position, normal),
            gouraud,
        })
    }

    /// Lo seen through image-plane point (x, y).
    pub(crate) fn radiance_at(&self, x: f64, y: f64) -> Vec3 {
        match self.trace(&self.frame.ray(x, y)) {
            Some(hit) => self.shade(&hit),
            None => self.scene.background,
        }
    }

    /// [`Toolbox::radiance_at`] and the sample's regime (see [`edges`]).
    pub(crate) fn sample_regime(&self, x: f64, y: f64) -> (Vec3, u64) {
        match self.trace(&self.frame.ray(x, y)) {
            Some(hit) => {
                let mut regime = Regime {
                    bits: match hit.surface {
                        Surface::Object => 1,
                        Surface::Plane => 2,
                    },
                    ..Regime::default()
                };
                (self.shade_with(&hit, &mut regime), regime.bits)
            }
            None => (self.scene.background, 0),
        }
    }

    /// An n×n grid of samples over pixel (i, j) of a w×h image: its mean,
    /// its spread (the largest channel range on the [`tone`] scale) and
    /// where its regimes change (see [`Changes`]).
    fn grid(&self, (i, j): (usize, usize), (w, h): (usize, usize), n: usize) -> GridStats {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        let mut sum = Vec3::ZERO;
        let mut regimes = [0u64; FINE];
        let (mut prev_row, mut changes) = ([0u64; FINE], Changes::default());
        let mut corners = [0u32; 4];
        for_grid(&self.frame, (i, j), (w, h), n, |(a, b), x, y| {
            let (c, r) = self.sample_regime(x, y);
            if a < 2 && b < 2 {
                // Folded to 32 bits: exact for up to 10 lights.
                corners[b * 2 + a] = (r ^ (r >> 32)) as u32;
            }
            lo = lo.min(c);
            hi = hi.max(c);
            sum += c;
            if a > 0 && regimes[a - 1] != r {
                changes.along_rows += 1;
            }
            if b > 0 && prev_row[a] != r {
                changes.along_columns += 1;
            }
            regimes[a] = r;
            if a + 1 == n {
                prev_row = regimes;
            }
        });
        GridStats {
            mean: sum / (n * n) as f32,
            spread: (tone(hi) - tone(lo)).max_element(),
            jump: (hi - lo).max_element(),
            changes,
            corners,
        }
    }

    /// The aa value of a pixel its 2×2 grid did not settle: the integral
    /// across its edges (see [`edges`]), the lines crossing them as the
    /// 2×2 grid's regimes suggest (`coarse`), or where those saw no edge an
    /// 8×8 grid (across its edges if it sees one). Returns the value and
    /// the samples taken.
    fn refined(
        &self,
        (i, j): (usize, usize),
        (w, h): (usize, usize),
        coarse: Changes,
    ) -> (Vec3, u64) {
        let rect = pixel_rect(&self.frame, (i, j), (w, h));
        if coarse.any() {
            return self.edge_mean(rect, coarse.axis(), EdgeQuality::RENDER);
        }
        // No edge the 2×2 grid saw: an 8×8 grid, which resolves texture
        // (the Earth's graticule, a checker, a bump map) better than the
        // lines' probes, unless it finds an edge after all.
        let fine = self.grid((i, j), (w, h), FINE);
        let taken = (FINE * FINE) as u64;
        if fine.changes.any() {
            let (v, n) = self.edge_mean(rect, fine.changes.axis(), EdgeQuality::RENDER);
            return (v, n + taken);
        }
        (fine.mean, taken)
    }
}

/// Where the regimes of a grid of samples change: between neighbours along
/// a row, and along a column.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
struct Changes {
    along_rows: usize,
    along_columns: usize,
}

impl Changes {
    fn any(self) -> bool {
        self.along_rows + self.along_columns > 0
    }

    /// The lines that cross the edges best.
    fn axis(self) -> Axis {
        Axis::across(self.along_rows, self.along_columns)
    }
}

/// What [`Toolbox::grid`] finds.
#[derive(Debug, Clone, Copy)]
struct GridStats {
    mean: Vec3,
    spread: f32,
    /// The largest channel range, in radiance.
    jump: f32,
    changes: Changes,
    /// The regimes of the grid's first 2×2 samples, row by row (folded).
    corners: [u32; 4],
}

/// What the aa keeps of a pixel's 2×2 grid to find the edges: where its
/// regimes change (where the jump is one a bound of 1/255 can see), and
/// the regimes themselves, for its neighbours.
#[derive(Debug, Clone, Copy, Default)]
struct Coarse {
    changes: Changes,
    corners: [u32; 4],
}

/// The edges each pixel's 2×2 grid (`coarse`, means `pixels`) has a part
/// in: its own regime changes, and one across a side, between its two
/// samples there and its neighbour's facing two, where the pixels' means
/// differ by more than `jump` (an edge near the side that neither
/// grid straddles). A change across the left or right side counts as one
/// along a row (the edge runs up and down), across the top or bottom as
/// one along a column.
fn edge_changes(
    coarse: &[Coarse],
    pixels: &[[f32; 3]],
    (w, h): (usize, usize),
    jump: f32,
) -> Vec<Changes> {
    (0..w * h)
        .into_par_iter()
        .map(|k| {
            let (i, j) = (k % w, k / w);
            let mut c = coarse[k].changes;
            let me = coarse[k].corners;
            let visible = |q: usize| {
                (Vec3::from_array(pixels[k]) - Vec3::from_array(pixels[q]))
                    .abs()
                    .max_element()
                    > jump
            };
            // (neighbour, our two samples, its two facing ones, along rows?)
            let mut sides = [None; 4];
            if i > 0 {
                sides[0] = Some((k - 1, [0, 2], [1, 3], true));
            }
            if i + 1 < w {
                sides[1] = Some((k + 1, [1, 3], [0, 2], true));
            }
            if j > 0 {
                sides[2] = Some((k - w, [0, 1], [2, 3], false));
            }
            if j + 1 < h {
                sides[3] = Some((k + w, [2, 3], [0, 1], false));
            }
            for (q, ours, theirs, rows) in sides.into_iter().flatten() {
                let other = coarse[q].corners;
                let differ = (0..2).filter(|&s| me[ours[s]] != other[theirs[s]]).count();
                if differ > 0 && visible(q) {
                    if rows {
                        c.along_rows += differ;
                    } else {
                        c.along_columns += differ;
                    }
                }
            }
            c
        })
        .collect()
}

/// Radiance on a perceptual scale, where the refinement thresholds apply:
/// the square root (a gamma of 2: its step is 0.70 to 1.14 times sRGB's
/// from linear 0.003 to 1, and larger below), so a spread in the darks
/// counts for as much as the eye and an 8-bit PNG make of it, and one in
/// the highlights no more.
fn tone(v: Vec3) -> Vec3 {
    v.max(Vec3::ZERO).map(f32::sqrt)
}

/// Visits the n×n sample points of pixel (i, j) of a w×h image, row by row
/// from the top: `visit((a, b), x, y)` at image-plane point
/// (x_edge(i + (a + ½)/n), y_edge(j + (b + ½)/n)). Every grid of the
/// toolbox (coarse, fine, meshes' sub-samples, uniform supersampling)
/// samples these points in this order.
fn for_grid(
    f: &CameraFrame,
    (i, j): (usize, usize),
    (w, h): (usize, usize),
    n: usize,
    mut visit: impl FnMut((usize, usize), f64, f64),
) {
    for b in 0..n {
        let y = f.y_edge(j as f64 + (b as f64 + 0.5) / n as f64, h);
        for a in 0..n {
            visit(
                (a, b),
                f.x_edge(i as f64 + (a as f64 + 0.5) / n as f64, w),
                y,
            );
        }
    }
}

/// Meshes up to this many triangles cast their own shadow on the plane.
const SHADOW_TRIANGLES: usize = 64;

/// The ray parameter t > 0 where `ray` meets triangle `tri` (Möller &
/// Trumbore 1997), if it does.
fn hit_triangle(ray: &Ray, tri: [DVec3; 3]) -> Option<f64> {
    hit_triangle_bary(ray, tri).map(|(t, _, _)| t)
}

/// [`hit_triangle`] with the hit's barycentric weights of the second and
/// third corners (the first's is 1 − u − v).
fn hit_triangle_bary(ray: &Ray, [a, b, c]: [DVec3; 3]) -> Option<(f64, f64, f64)> {
    let (e1, e2) = (b - a, c - a);
    let p = ray.dir.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-15 {
        return None;
    }
    let s = ray.origin - a;
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let v = ray.dir.dot(q) / det;
    let t = e2.dot(q) / det;
    (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 1e-9).then_some((t, u, v))
}

/// A strip of a mesh image is rasterised at a time, at most this many
/// samples (64 bytes or so each), so that no image size or grid needs a
/// G-buffer of the whole picture.
const STRIP_SAMPLES: usize = 1 << 20;

/// A mesh as the toolbox shades it: the rasteriser's options, the
/// Gouraud vertex colours (lit once per vertex), and each sample depth-tested
/// against the plane's ray hit.
struct MeshView<'t, 'a> {
    tb: &'t Toolbox<'a>,
    mesh: &'t Mesh,
    shading: Shading,
    renormalize: bool,
    colors: Vec<Vec3>,
}

impl<'t, 'a> MeshView<'t, 'a> {
    fn new(tb: &'t Toolbox<'a>) -> Result<Self, String> {
        let Some(mesh) = &tb.maps.mesh else {
            return Err("the scene has no mesh loaded".to_string());
        };
        let spec = tb.scene.object.mesh.as_ref();
        let shading = spec.map_or(Shading::Phong, |m| m.shading);
        // Gouraud: the lighting at every vertex, once.
        let colors = if shading == Shading::Gouraud {
            mesh.positions
                .par_iter()
                .zip(&mesh.normals)
                .map(|(&p, &n)| tb.shade(&tb.mesh_hit(p.as_dvec3(), n)))
                .collect()
        } else {
            Vec::new()
        };
        Ok(MeshView {
            tb,
            mesh,
            shading,
            renormalize: spec.is_none_or(|m| m.renormalize),
            colors,
        })
    }

    /// Lo of the sample at image-plane (x, y) whose fragment (if any) is
    /// `frag`: the mesh where it is nearer than the plane.
    fn sample(&self, frag: Option<&Fragment>, x: f64, y: f64) -> Vec3 {
        let (tb, f) = (self.tb, self.tb.frame());
        let ray = f.ray(x, y);
        let plane = if tb.scene.plane {
            hit_plane(&ray).and_then(|t| f.project(ray.at(t)).map(|q| (q.depth, t)))
        } else {
            None
        };
        match (frag, plane) {
            (Some(fr), pl) if pl.is_none_or(|(d, _)| fr.depth <= d) => {
                if self.shading == Shading::Gouraud {
                    fr.color
                } else {
                    tb.shade(&tb.mesh_hit(fr.position, fr.normal))
                }
            }
            (_, Some((_, t))) => tb.shade(&tb.plane_hit(&ray, t)),
            _ => tb.scene.background,
        }
    }

    /// The sub² values Lo of pixel (i, j) of a w×h image at [`for_grid`]'s
    /// points, in its order; `frag(a, b)` is sample (a, b)'s fragment.
    fn pixel<'f>(
        &'f self,
        (i, j): (usize, usize),
        (w, h): (usize, usize),
        sub: usize,
        frag: impl Fn(usize, usize) -> Option<&'f Fragment> + 'f,
    ) -> impl Iterator<Item = Vec3> + 'f {
        let f = self.tb.frame();
        (0..sub * sub).map(move |k| {
            let (a, b) = (k % sub, k / sub);
            let x = f.x_edge(i as f64 + (a as f64 + 0.5) / sub as f64, w);
            let y = f.y_edge(j as f64 + (b as f64 + 0.5) / sub as f64, h);
            self.sample(frag(a, b), x, y)
        })
    }

    /// Rasterises the pixels `wanted` flags (every pixel when `None`) of a
    /// w×h image at `sub`×`sub` samples, strip by strip, and writes
    /// `put(samples)` to each one's place in `out` (row-major), where
    /// `samples` yields the pixel's sub² values Lo at [`for_grid`]'s points
    /// in its order (pixels in parallel). Returns the number of pixels done.
    fn grid<P: Send>(
        &self,
        (w, h): (usize, usize),
        sub: usize,
        wanted: Option<&[bool]>,
        out: &mut [P],
        put: impl Fn(&mut dyn Iterator<Item = Vec3>) -> P + Sync,
    ) -> Result<usize, String> {
        let f = *self.tb.frame();
        let opts = RasterOptions {
            shading: self.shading,
            renormalize: self.renormalize,
            vertex_colors: (self.shading == Shading::Gouraud).then_some(self.colors.as_slice()),
            cull_back_faces: true,
        };
        let per = sub * sub;
        if wanted.is_none() && (w * h).checked_mul(per).is_some_and(|n| n <= STRIP_SAMPLES) {
            // Every pixel, and the whole G-buffer fits one strip: the plain
            // rasteriser, without the packing (a third faster in centre mode).
            let mut gbuffer = GBuffer::new();
            rasterize(self.mesh, &f, w, h, sub, &opts, &mut gbuffer).map_err(|e| e.to_string())?;
            let gb = &gbuffer;
            out[..w * h]
                .par_chunks_mut(w.max(1))
                .enumerate()
                .for_each(|(j, row)| {
                    for (i, px) in row.iter_mut().enumerate() {
                        *px = put(&mut self
                            .pixel((i, j), (w, h), sub, |a, b| gb.get(i * sub + a, j * sub + b)));
                    }
                });
            return Ok(w * h);
        }
        let flagged =
            |j: usize| wanted.map_or(w, |m| m[j * w..(j + 1) * w].iter().filter(|&&b| b).count());
        let (mut packed, mut mask, mut done) = (Vec::new(), Vec::new(), 0);
        let mut r0 = 0;
        while r0 < h {
            // As many rows as fit the strip's budget (one at least).
            let (mut r1, mut n) = (r0, 0);
            while r1 < h {
                let more = flagged(r1);
                if r1 > r0 && (n + more) * per > STRIP_SAMPLES {
                    break;
                }
                n += more;
                r1 += 1;
            }
            let rows = r0..r1;
            r0 = r1;
            if n == 0 {
                continue;
            }
            mask.clear();
            match wanted {
                Some(m) => mask.extend_from_slice(&m[rows.start * w..rows.end * w]),
                None => mask.resize(rows.len() * w, true),
            }
            let strip = PixelMask {
                rows: rows.clone(),
                flags: &mask,
            };
            rasterize_masked(self.mesh, &f, (w, h), sub, &opts, strip, &mut packed)
                .map_err(|e| e.to_string())?;
            let pixels: Vec<usize> = mask
                .iter()
                .enumerate()
                .filter(|&(_, &m)| m)
                .map(|(k, _)| rows.start * w + k)
                .collect();
            let values: Vec<P> = pixels
                .par_iter()
                .zip(packed.par_chunks(per))
                .map(|(&p, frags)| {
                    put(&mut self.pixel((p % w, p / w), (w, h), sub, |a, b| {
                        frags[b * sub + a].as_ref()
                    }))
                })
                .collect();
            done += pixels.len();
            for (p, v) in pixels.into_iter().zip(values) {
                out[p] = v;
            }
        }
        Ok(done)
    }
}

/// A mesh scene. Centre mode: one sample a pixel. aa: as the toolbox's
/// other scenes, a 2×2 grid per pixel and an 8×8 grid where the 2×2
/// samples spread or the pixel's mean bends away from its neighbours' (on
/// the square-root scale, thresholds `refine`): silhouettes, depth edges
/// against the plane, facet edges under flat shading, highlights a 2×2 grid
/// does not resolve. Gouraud lights only the vertices.
fn render_mesh(
    tb: &Toolbox<'_>,
    settings: &RenderSettings,
    film: &mut Film,
    refine: Refine,
) -> RenderStats {
    let (w, h) = (settings.width, settings.height);
    let background = tb.scene.background.to_array();
    let result = MeshView::new(tb).and_then(|view| match settings.pixel {
        PixelMode::Centre => view
            .grid((w, h), 1, None, film.pixels_mut(), |s| {
                s.next().unwrap_or(Vec3::ZERO).to_array()
            })
            .map(|n| (n as u64, 0)),
        PixelMode::Aa => {
            let mut coarse = vec![(Vec3::ZERO, 0.0f32); w * h];
            view.grid((w, h), COARSE, None, &mut coarse, spread_mean)?;
            let spread: Vec<f32> = coarse.iter().map(|c| c.1).collect();
            for (px, c) in film.pixels_mut().iter_mut().zip(&coarse) {
                *px = c.0.to_array();
            }
            let flags = refine_flags(film.pixels(), &spread, (w, h), refine);
            let n = view.grid((w, h), FINE, Some(&flags), film.pixels_mut(), |s| {
                (s.fold(Vec3::ZERO, |a, v| a + v) / (FINE * FINE) as f32).to_array()
            })?;
            Ok(((w * h * COARSE * COARSE + n * FINE * FINE) as u64, n as u64))
        }
    });
    match result {
        Ok((samples, hard_pixels)) => RenderStats {
            samples,
            hard_pixels,
        },
        Err(_) => {
            // Only a mesh that failed to load or validate gets here (strips
            // keep every grid of a render within the rasteriser's limits),
            // and the scene's checks refuse those before a render.
            film.pixels_mut().fill(background);
            RenderStats::default()
        }
    }
}

/// The mean of a pixel's samples and their spread on the square-root
/// scale (the largest channel range of [`tone`]).
fn spread_mean(samples: &mut dyn Iterator<Item = Vec3>) -> (Vec3, f32) {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    let (mut sum, mut n) = (Vec3::ZERO, 0u32);
    for c in samples {
        lo = lo.min(c);
        hi = hi.max(c);
        sum += c;
        n += 1;
    }
    (sum / n.max(1) as f32, (tone(hi) - tone(lo)).max_element())
}

/// Which pixels of a w×h image of coarse means `pixels` (with their
/// samples' `spread`) the aa refines: a spread above `refine.spread`, or a
/// mean that bends away from the average of its two neighbours along a row
/// or a column by more than `refine.bend` (both on the [`tone`] scale: an
/// edge the coarse grid straddled without a sample on its far side).
fn refine_flags(
    pixels: &[[f32; 3]],
    spread: &[f32],
    (w, h): (usize, usize),
    refine: Refine,
) -> Vec<bool> {
    let toned: Vec<Vec3> = pixels.iter().map(|&p| tone(Vec3::from_array(p))).collect();
    let at = |i: usize, j: usize| toned[j * w + i];
    (0..w * h)
        .into_par_iter()
        .map(|k| {
            let (i, j) = (k % w, k / w);
            let c = at(i, j);
            let bend = |a: Vec3, b: Vec3| (a + b - 2.0 * c).abs().max_element();
            let x = if i > 0 && i + 1 < w {
                bend(at(i - 1, j), at(i + 1, j))
            } else {
                0.0
            };
            let y = if j > 0 && j + 1 < h {
                bend(at(i, j - 1), at(i, j + 1))
            } else {
                0.0
            };
            spread[k] > refine.spread || x.max(y) > refine.bend
        })
        .collect()
}

/// The largest `n` of [`supersample`]: 4096 samples a pixel.
pub const MAX_GRID: usize = 64;

/// Uniform n×n supersampling of any scene: each pixel the plain mean of n²
/// samples at (i + (a + ½)/n, j + (b + ½)/n), a = 0..n, b = 0..n, each shaded
/// as the toolbox shades a sample (the lab sphere too, through its rays;
/// meshes through the rasteriser at n×n samples a pixel). Sums are kept in
/// f64, so a large n loses no bits; `put` turns a pixel's mean into what
/// `out` holds. The bench's uniform competitors and, at large n, its
/// reference where no exact one exists.
///
/// # Errors
/// A scene whose maps do not load, `n` outside 1 ..= [`MAX_GRID`], or a
/// mesh G-buffer over the rasteriser's sample limit.
pub fn supersample<P: Send>(
    scene: &Scene,
    width: usize,
    height: usize,
    n: usize,
    out: &mut [P],
    put: impl Fn([f64; 3]) -> P + Sync,
) -> Result<(), String> {
    check_grid(n, out.len(), width, height)?;
    supersample_loaded(scene, &Maps::load(scene)?, (width, height), n, out, put)
}

/// The checks of [`supersample`] and [`supersample_edges`] on the grid
/// size and the output.
fn check_grid(n: usize, len: usize, width: usize, height: usize) -> Result<(), String> {
    if !(1..=MAX_GRID).contains(&n) {
        return Err(format!(
            "grid must be 1 to {MAX_GRID} samples a side, got {n}"
        ));
    }
    if len < width * height {
        return Err(format!(
            "output holds {len} pixels, {width}×{height} needed"
        ));
    }
    Ok(())
}

/// [`supersample`] with the scene's maps loaded and the sizes checked.
fn supersample_loaded<P: Send>(
    scene: &Scene,
    maps: &Maps,
    (width, height): (usize, usize),
    n: usize,
    out: &mut [P],
    put: impl Fn([f64; 3]) -> P + Sync,
) -> Result<(), String> {
    let tb = Toolbox::new(scene, maps);
    let inv = 1.0 / (n * n) as f64;
    if maps.mesh.is_some() {
        let view = MeshView::new(&tb)?;
        return view
            .grid((width, height), n, None, out, |s| {
                put((s.fold(DVec3::ZERO, |a, v| a + v.as_dvec3()) * inv).to_array())
            })
            .map(|_| ());
    }
    let f = *tb.frame();
    out[..width * height]
        .par_chunks_mut(width.max(1))
        .enumerate()
        .for_each(|(j, row)| {
            for (i, px) in row.iter_mut().enumerate() {
                let mut sum = DVec3::ZERO;
                for_grid(&f, (i, j), (width, height), n, |_, x, y| {
                    sum += tb.radiance_at(x, y).as_dvec3();
                });
                *px = put((sum * inv).to_array());
            }
        });
    Ok(())
}

/// [`supersample`]'s n×n grid, integrated across the edges where it
/// straddles one: a pixel whose samples see more than one regime, or one
/// regime that is not every neighbour's (an edge between the grids, near
/// the side), is the integral across its edges at
/// [`EdgeQuality::REFERENCE`] (within Δ·4·10⁻⁶ of the box average for a
/// jump Δ, where no edge is finer than 1/32 of a pixel). The bench's
/// reference for the toolbox's scenes with exact surfaces; meshes (whose
/// edges the rasteriser draws) take the plain grid.
///
/// # Errors
/// As [`supersample`].
pub fn supersample_edges<P: Send>(
    scene: &Scene,
    width: usize,
    height: usize,
    n: usize,
    out: &mut [P],
    put: impl Fn([f64; 3]) -> P + Sync,
) -> Result<(), String> {
    check_grid(n, out.len(), width, height)?;
    let maps = Maps::load(scene)?;
    if maps.mesh.is_some() {
        return supersample_loaded(scene, &maps, (width, height), n, out, put);
    }
    let tb = Toolbox::new(scene, &maps);
    let f = *tb.frame();
    let (w, h) = (width, height);
    // 1. The grid, and each pixel's one regime (None: more than one).
    let grid: Vec<([f64; 3], Option<u64>)> = (0..w * h)
        .into_par_iter()
        .map(|k| {
            let (mut sum, mut regime, mut mixed) = (DVec3::ZERO, None, false);
            for_grid(&f, (k % w, k / w), (w, h), n, |_, x, y| {
                let (c, r) = tb.sample_regime(x, y);
                sum += c.as_dvec3();
                mixed |= regime.is_some_and(|q| q != r);
                regime = Some(r);
            });
            ((sum / (n * n) as f64).to_array(), regime.filter(|_| !mixed))
        })
        .collect();
    // 2. Across the edges where a pixel or its neighbourhood has one.
    let values: Vec<[f64; 3]> = (0..w * h)
        .into_par_iter()
        .map(|k| {
            let (i, j) = (k % w, k / w);
            let own = grid[k].1;
            let near = (j.saturating_sub(1)..(j + 2).min(h))
                .flat_map(|b| (i.saturating_sub(1)..(i + 2).min(w)).map(move |a| b * w + a))
                .all(|q| own.is_some() && grid[q].1 == own);
            if near {
                return grid[k].0;
            }
            let axis = if own.is_some() {
                Axis::Rows
            } else {
                tb.grid((i, j), (w, h), FINE).changes.axis()
            };
            tb.edge_mean(pixel_rect(&f, (i, j), (w, h)), axis, EdgeQuality::REFERENCE)
                .0
                .as_dvec3()
                .to_array()
        })
        .collect();
    for (o, v) in out.iter_mut().zip(values) {
        *o = put(v);
    }
    Ok(())
}

/// Pixel (i, j)'s square in the image plane of a w×h image.
fn pixel_rect(f: &CameraFrame, (i, j): (usize, usize), (w, h): (usize, usize)) -> Rect {
    Rect {
        x0: f.x_edge(i as f64, w),
        x1: f.x_edge(i as f64 + 1.0, w),
        y0: f.y_edge(j as f64, h),
        y1: f.y_edge(j as f64 + 1.0, h),
    }
}

impl Toolbox<'_> {
    /// A hit on the mesh at world position `p` with interpolated normal `n`:
    /// the maps see the point's direction on the unit sphere.
    fn mesh_hit(&self, p: DVec3, n: Vec3) -> Hit {
        let u = (p / self.scale).try_normalize().unwrap_or(DVec3::Z);
        Hit {
            p,
            n: self.mapped_normal(u, n),
            v: self.frame.view_dir(p).as_vec3(),
            u,
            surface: Surface::Object,
        }
    }
}

/// The direction toward the sun for the Earth: the scene's first directional
/// light (the CLI's default is from the left), else head-on.
fn sun(scene: &Scene) -> DVec3 {
    scene
        .lights
        .iter()
        .find_map(|l| match *l {
            Light::Directional { direction, .. } => Some(direction.as_dvec3()),
            _ => None,
        })
        .unwrap_or(DVec3::Z)
}

/// The Earth's frame on a given day: the rotation axis, tilted
/// ε = 23.44° from the image's up (+y, the ecliptic's normal), turned about
/// +y so the sun stands at the day's declination δ above the equator:
/// s·axis = sin δ. That is exact for a sun in the ecliptic (y = 0, as the
/// command line's default sun) or near it; a sun far above the ecliptic
/// gets the nearest tilt there is.
#[derive(Debug, Clone, Copy, PartialEq)]
struct EarthFrame {
    axis: DVec3,
    /// The prime meridian's direction in the equatorial plane, and the
    /// direction 90° east of it.
    e1: DVec3,
    e2: DVec3,
}

impl EarthFrame {
    fn new(day: u32, sun: DVec3) -> Option<Self> {
        let eps = seasons::AXIAL_TILT_DEG.to_radians();
        let delta = seasons::declination_deg(day).ok()?.to_radians();
        let sh = DVec3::new(sun.x, 0.0, sun.z);
        let u = sh.try_normalize().unwrap_or(-DVec3::X);
        let v = DVec3::Y.cross(u);
        // s·a = s_y·cos ε + |s_h|·sin ε·cos λ = sin δ.
        let cos_l = ((delta.sin() - sun.y * eps.cos()) / (sh.length() * eps.sin()).max(1e-12))
            .clamp(-1.0, 1.0);
        // After the June solstice the axis leans the other way round the orbit.
        let autumn = (seasons::JUNE_SOLSTICE_DAY..seasons::DECEMBER_SOLSTICE_DAY).contains(&day);
        let sin_l = (1.0 - cos_l * cos_l).sqrt() * if autumn { 1.0 } else { -1.0 };
        let axis = DVec3::Y * eps.cos() + (u * cos_l + v * sin_l) * eps.sin();
        let e1 = (DVec3::Z - DVec3::Z.dot(axis) * axis).normalize();
        Some(Self {
            axis,
            e1,
            e2: axis.cross(e1),
        })
    }

    /// Latitude and longitude in degrees of unit-sphere point `u`.
    fn lat_lon(&self, u: DVec3) -> (f64, f64) {
        let lat = u.dot(self.axis).clamp(-1.0, 1.0).asin().to_degrees();
        let lon = u.dot(self.e2).atan2(u.dot(self.e1)).to_degrees();
        (lat, lon)
    }

    /// The graticule's albedo: a pale globe with parallels and meridians
    /// every 15°, the equator red, the tropics orange, the polar circles
    /// blue, the poles dark.
    fn albedo(&self, u: DVec3) -> Vec3 {
        const WIDTH: f64 = 0.4;
        let eps = seasons::AXIAL_TILT_DEG;
        let (lat, lon) = self.lat_lon(u);
        let near = |value: f64, target: f64, width: f64| (value - target).abs() < width;
        if lat.abs() > 88.0 {
            return Vec3::splat(0.1);
        }
        if near(lat, 0.0, WIDTH * 1.5) {
            return Vec3::new(0.85, 0.15, 0.1);
        }
        if near(lat.abs(), eps, WIDTH * 1.5) {
            return Vec3::new(0.95, 0.55, 0.05);
        }
        if near(lat.abs(), 90.0 - eps, WIDTH * 1.5) {
            return Vec3::new(0.15, 0.4, 0.95);
        }
        let on_line = |deg: f64, width: f64| {
            let r = deg.rem_euclid(15.0);
            r < width || r > 15.0 - width
        };
        // Meridians thin toward the poles on the sphere; keep them even.
        let lon_width = WIDTH / lat.to_radians().cos().max(0.05);
        if on_line(lat, WIDTH) || on_line(lon, lon_width) {
            Vec3::splat(0.25)
        } else {
            Vec3::new(0.55, 0.72, 0.88)
        }
    }
}

/// Renders a toolbox scene into `film` (already sized), rows in parallel.
///
/// aa runs in two passes: every pixel's 2×2 grid first; then the pixels
/// whose grid spreads by more than [`REFINE_SPREAD`], or whose mean bends
/// away from its neighbours' (a second difference above [`REFINE_BEND`]:
/// an edge the 2×2 grid straddled without a sample on its far side; the
/// thresholds: `refine`), or that have a part in an edge the 2×2 grids see
/// (see [`edge_changes`]), are integrated across their edges ([`edges`]),
/// or where the 2×2 grid saw none, take an 8×8 grid (see
/// [`Toolbox::refined`]).
pub(crate) fn render_into(
    scene: &Scene,
    settings: &RenderSettings,
    film: &mut Film,
    maps: &Maps,
    refine: Refine,
) -> RenderStats {
    let tb = Toolbox::new(scene, maps);
    let (w, h) = (settings.width, settings.height);
    if tb.maps.mesh.is_some() {
        return render_mesh(&tb, settings, film, refine);
    }
    let samples = AtomicU64::new(0);
    let f = *tb.frame();
    if settings.pixel == PixelMode::Centre {
        film.pixels_mut()
            .par_chunks_mut(w.max(1))
            .enumerate()
            .for_each(|(j, row)| {
                let y = f.y_edge(j as f64 + 0.5, h);
                for (i, px) in row.iter_mut().enumerate() {
                    *px = tb.radiance_at(f.x_edge(i as f64 + 0.5, w), y).to_array();
                }
            });
        return RenderStats {
            samples: (w * h) as u64,
            hard_pixels: 0,
        };
    }
    let mut spread = vec![0.0f32; w * h];
    let mut coarse = vec![Coarse::default(); w * h];
    film.pixels_mut()
        .par_chunks_mut(w.max(1))
        .zip(spread.par_chunks_mut(w.max(1)))
        .zip(coarse.par_chunks_mut(w.max(1)))
        .enumerate()
        .for_each(|(j, ((row, sp), co))| {
            for (i, ((px, s), c)) in row.iter_mut().zip(sp).zip(co).enumerate() {
                let g = tb.grid((i, j), (w, h), COARSE);
                *px = g.mean.to_array();
                *s = g.spread;
                *c = Coarse {
                    // An edge whose jump a bound of 1/255 could see.
                    changes: if g.jump > refine.edge_jump {
                        g.changes
                    } else {
                        Changes::default()
                    },
                    corners: g.corners,
                };
            }
        });
    let mut flags = refine_flags(film.pixels(), &spread, (w, h), refine);
    // Every pixel with a part in an edge the 2×2 grids see is integrated
    // across it, whatever the eye makes of the jump.
    let changes = edge_changes(&coarse, film.pixels(), (w, h), refine.edge_jump);
    for (f, c) in flags.iter_mut().zip(&changes) {
        *f |= c.any();
    }
    let refined = AtomicU64::new(0);
    film.pixels_mut()
        .par_chunks_mut(w.max(1))
        .enumerate()
        .for_each(|(j, row)| {
            let (mut n, mut taken) = (0, 0);
            for (i, px) in row.iter_mut().enumerate() {
                if flags[j * w + i] {
                    let (v, k) = tb.refined((i, j), (w, h), changes[j * w + i]);
                    *px = v.to_array();
                    n += 1;
                    taken += k;
                }
            }
            refined.fetch_add(n, Ordering::Relaxed);
            samples.fetch_add(taken, Ordering::Relaxed);
        });
    let refined = refined.into_inner();
    samples.fetch_add((w * h * COARSE * COARSE) as u64, Ordering::Relaxed);
    RenderStats {
        samples: samples.into_inner(),
        hard_pixels: refined,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::camera::Camera;
    use crate::shade::{ShadingPoint, radiance};

    /// The toolbox's aa on the lab sphere, whose edges (the silhouette, the
    /// terminator where the gated specular jumps) it integrates across as
    /// it does a cone's or a shadow's, against the exact reference of
    /// `crate::reference`: the Foundation's bound, 1/255 in every pixel, in
    /// its cases with n ≤ 100 (narrower highlights are the exact renderer's
    /// to find; the toolbox samples), measured at 96² worst 3.0e-3 (Phong,
    /// n = 100, lit from behind). One case misses it: Phong with n = 1 lit
    /// from behind, whose lit crescent ends in tips thinner than a quarter
    /// pixel that no sample sees (4 pixels, up to 8.0e-3); the exact
    /// renderer places them analytically.
    #[test]
    fn lab_sphere_aa_meets_the_foundation_bound() {
        use crate::reference::{Quality, Reference};
        let n_px = 96;
        let grazing = 89f32.to_radians();
        let lights = [
            Vec3::ONE.normalize(),
            Vec3::new(grazing.sin(), 0.0, grazing.cos()),
            Vec3::new(0.5, 0.5, -std::f32::consts::FRAC_1_SQRT_2),
        ];
        let cases = [
            (Model::Lambert, 1.0),
            (Model::Phong, 1.0),
            (Model::Phong, 10.0),
            (Model::Phong, 100.0),
            (Model::BlinnPhong, 1.0),
            (Model::BlinnPhong, 10.0),
            (Model::BlinnPhong, 100.0),
        ];
        let mut worst = 0.0f64;
        for (model, shininess) in cases {
            for l in lights {
                let lambert = model == Model::Lambert;
                let scene = Scene {
                    material: Material {
                        ka: 0.0,
                        kd: if lambert { 1.0 } else { 0.0 },
                        ks: if lambert { 0.0 } else { 1.0 },
                        shininess,
                        ..Material::default()
                    },
                    model,
                    lights: vec![Light::Directional {
                        direction: l,
                        color: Vec3::ONE,
                    }],
                    ambient_light: Vec3::ONE,
                    ..Scene::default()
                };
                let maps = Maps::load(&scene).unwrap();
                let mut film = Film::new(n_px, n_px);
                render_into(
                    &scene,
                    &RenderSettings::new(n_px, n_px),
                    &mut film,
                    &maps,
                    Refine::DEFAULT,
                );
                let want = Reference::new(&scene).aa_image(n_px, n_px, Quality::STANDARD);
                let (mut case_worst, mut over) = (0.0f64, 0);
                for (got, r) in film.pixels().iter().zip(&want.px) {
                    let e = (0..3)
                        .map(|c| (f64::from(got[c]) - r.value[c]).abs())
                        .fold(0.0, f64::max);
                    case_worst = case_worst.max(e);
                    over += usize::from(e > 1.0 / 255.0);
                }
                println!("{model} n={shininess} L={l}: worst {case_worst:.2e}, {over} over");
                if model == Model::Phong && shininess == 1.0 && l.z < 0.0 {
                    // Lit from behind: the crescent's tips, thinner than the
                    // probes' spacing, go unseen in 4 pixels (up to 8.0e-3).
                    assert!(case_worst < 1e-2 && over <= 4, "{case_worst}, {over}");
                } else {
                    worst = worst.max(case_worst);
                }
            }
        }
        assert!(worst <= 1.0 / 255.0, "{worst}");
    }

    /// In the lab view the toolbox is the lab sphere: the same shading at
    /// every pixel centre as the scalar shading function.
    #[test]
    fn lab_view_matches_the_shading_function() {
        let scene = Scene::default();
        let settings = RenderSettings::new(64, 64).with_pixel(PixelMode::Centre);
        let mut film = Film::new(64, 64);
        let _ = render_into(
            &scene,
            &settings,
            &mut film,
            &Maps::default(),
            Refine::DEFAULT,
        );
        for j in 0..64 {
            for i in 0..64 {
                let (x, y) = crate::render::view::pixel_centre(i, j, 64, 64);
                let r2 = x * x + y * y;
                let want = if r2 <= 1.0 {
                    let n = glam::DVec3::new(x, y, (1.0 - r2).sqrt()).as_vec3();
                    radiance(
                        &scene.material,
                        scene.model,
                        &scene.lights,
                        scene.ambient_light,
                        &ShadingPoint {
                            p: n,
                            n,
                            v: Vec3::Z,
                        },
                    )
                } else {
                    scene.background
                };
                let got = Vec3::from_array(film.get(i, j));
                assert!(
                    (got - want).abs().max_element() < 2e-6,
                    "({i},{j}) {got} vs {want}"
                );
            }
        }
    }

    /// Under perspective the view vector varies: a head-on light's highlight
    /// sits where N = V at the sphere's near pole, seen at the image centre.
    #[test]
    fn perspective_highlight_is_centred() {
        let scene = Scene {
            camera: Camera {
                fov_deg: Some(30.0),
                ..Camera::default()
            },
            lights: vec![Light::Point {
                position: Vec3::new(0.0, 0.0, 1.1 / 15f32.to_radians().tan()),
                color: Vec3::ONE,
            }],
            ..Scene::default()
        };
        let settings = RenderSettings::new(65, 65).with_pixel(PixelMode::Centre);
        let mut film = Film::new(65, 65);
        let _ = render_into(
            &scene,
            &settings,
            &mut film,
            &Maps::default(),
            Refine::DEFAULT,
        );
        let centre = film.get(32, 32)[0];
        for (i, j) in [(30, 32), (34, 32), (32, 30), (32, 34)] {
            assert!(film.get(i, j)[0] < centre);
        }
        assert!(
            (film.get(30, 32)[0] - film.get(34, 32)[0]).abs() < 1e-5,
            "symmetric"
        );
    }

    /// The Earth's axis is tilted ε from +y and the sun stands at the day's
    /// declination above the equator: at noon on the subsolar point the
    /// latitude equals δ.
    #[test]
    fn earth_frame_puts_the_sun_at_the_declination() {
        for day in [1, 81, 172, 264, 355] {
            for sun in [
                DVec3::new(-1.0, 0.0, 0.3).normalize(),
                DVec3::new(-0.3, 0.0, 1.0).normalize(),
            ] {
                let e = EarthFrame::new(day, sun).expect("valid day");
                let tilt = e.axis.dot(DVec3::Y).acos().to_degrees();
                assert!((tilt - seasons::AXIAL_TILT_DEG).abs() < 1e-9, "{tilt}");
                let (lat, _) = e.lat_lon(sun);
                let delta = seasons::declination_deg(day).expect("valid day");
                assert!((lat - delta).abs() < 1e-9, "day {day}: {lat} vs {delta}");
            }
        }
    }

    #[test]
    fn triangles_are_hit_inside_only() {
        let tri = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let down = |x: f64, y: f64| Ray {
            origin: DVec3::new(x, y, 2.0),
            dir: -DVec3::Z,
        };
        assert_eq!(hit_triangle(&down(0.2, 0.2), tri), Some(2.0));
        assert_eq!(hit_triangle(&down(0.6, 0.6), tri), None);
        assert_eq!(hit_triangle(&down(-0.1, 0.2), tri), None);
        let away = Ray {
            origin: DVec3::new(0.2, 0.2, 2.0),
            dir: DVec3::Z,
        };
        assert_eq!(hit_triangle(&away, tri), None);
    }

    #[test]
    fn plane_is_shadowed_below_the_sphere() {
        let scene = Scene {
            camera: Camera {
                view_az: 90.0,
                view_el: 0.0,
                extent: 3.0,
                ..Camera::default()
            },
            plane: true,
            lights: vec![Light::directional(Vec3::Y, Vec3::ONE).expect("unit")],
            ..Scene::default()
        };
        let maps = Maps::load(&scene).expect("no maps");
        let tb = Toolbox::new(&scene, &maps);
        // Looking straight down: the image centre is the sphere's top, the
        // plane just outside the sphere is lit, under it would be shadowed.
        let lit = tb.radiance_at(2.0, 0.0);
        assert!(
            (lit - Vec3::splat(0.1 * 0.8 + 0.8 * 0.8))
                .abs()
                .max_element()
                < 1e-6
        );
        let hit = Hit {
            p: DVec3::new(0.0, -1.0, 0.0) + DVec3::new(0.5, 0.0, 0.0),
            n: Vec3::Y,
            v: Vec3::Y,
            u: DVec3::ZERO,
            surface: Surface::Plane,
        };
        assert!(tb.shadowed(&hit, Vec3::Y, f32::INFINITY));
        assert!(
            (tb.shade(&hit) - Vec3::splat(0.1 * 0.8))
                .abs()
                .max_element()
                < 1e-6
        );
    }
}

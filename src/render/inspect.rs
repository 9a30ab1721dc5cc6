//! The pixel inspector: every quantity of the lecture's equation at the
//! surface point seen through one image point, and the equation with that
//! point's numbers plugged in.
//!
//! There is one probe and no second copy of the shading code:
//!
//! - On the lab sphere (what [`Scene::is_lab_sphere`] accepts) the point,
//!   its f32 normal, L and H are formed as the SIMD kernel forms them, and
//!   each light's factors come from [`light_factors`], the function the
//!   kernel inlines; the terms are summed in the kernel's order (ambient,
//!   then per light its diffuse and its specular term).
//! - Everywhere else the toolbox's one shading function (`shade_with`)
//!   reports its terms to the inspector as it sums them, so the total is
//!   the toolbox renderer's, bit for bit. Meshes are probed by the same ray
//!   the renderer's centre sample would be, against their triangles.
//!
//! `tests/inspect.rs` checks the totals against the `PixelMode::Centre`
//! renderer at every pixel centre of many scenes.

use super::camera::CameraFrame;
use super::toolbox::{Factors, LightTerm, Maps, ShadeVisitor, Surface, Toolbox};
use super::{Object, Scene, view};
use crate::shade::brdf::{Brdf, BrdfValue};
use crate::shade::{HalfVector, Light, Material, Model, light_factors};
use glam::{DVec3, Vec3};
use std::fmt::Write as _;

/// Arrows are this many view extents long (as the slides' overlays draw).
pub const ARROW_LENGTH: f64 = 0.45;

/// How the surface point reflects light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reflection {
    /// One of the lecture's models (the ground plane is always Lambert).
    Lecture(Model),
    /// A physically based BRDF: Lo = ka·Ia·Ca + Σ E·cos θ·(f_d·Cd + f_s·Cs).
    Brdf(Brdf),
}

/// One light at the inspected point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightInspection {
    /// Which of the scene's lights (0-based; the text counts from 1).
    pub index: usize,
    /// Unit L toward the light; zero at the light's own position.
    pub l: Vec3,
    /// R = 2(N·L)N − L, normalised.
    pub r: Vec3,
    /// H = (L + V)/|L + V|.
    pub h: Vec3,
    /// N·L, unclamped.
    pub n_dot_l: f32,
    /// The specular cosine: R·V for Phong, N·H for Blinn-Phong, unclamped;
    /// `None` for Lambert and BRDFs.
    pub spec_base: Option<f32>,
    /// The exponent n, where there is a `spec_base`.
    pub exponent: Option<f32>,
    /// max(0, N·L) as the shading used it (0 where not computed).
    pub diffuse_factor: f32,
    /// The specular factor max(0, base)^n as the shading used it, already
    /// gated (0 where N·L ≤ 0); 0 for Lambert and BRDFs.
    pub spec_factor: f32,
    /// N·L ≤ 0: the specular term is gated to 0, as in the shader's
    /// `if (lambertian > 0.0)` (for a BRDF: f is 0 below the surface).
    pub gated: bool,
    /// The BRDF's value f = (f_d, f_s) in 1/sr, where it was evaluated.
    pub brdf: Option<BrdfValue>,
    /// The light's colour.
    pub color: Vec3,
    /// The spot cone's factor (1 for other lights).
    pub cone: f32,
    /// The 1/d² falloff (1 without attenuation or for a directional light).
    pub attenuation: f32,
    /// The object shadows the point (the plane only).
    pub shadowed: bool,
    /// The light's radiance I (or irradiance E) at the point: colour × cone
    /// × attenuation, 0 when shadowed.
    pub radiance: Vec3,
    /// The diffuse contribution per channel.
    pub diffuse: Vec3,
    /// The specular contribution per channel.
    pub specular: Vec3,
}

/// One arrow of the overlay: a unit vector at the point and where its tip
/// lands in the view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arrow {
    /// 'N', 'V', or 'L', 'R', 'H' of a light.
    pub label: char,
    /// The light the vector belongs to (`None` for N and V).
    pub light: Option<usize>,
    /// The unit vector.
    pub dir: Vec3,
    /// The view coordinates of point + [`ARROW_LENGTH`]·extent·dir, as
    /// [`CameraFrame::project`] puts it; `None` behind the camera.
    pub tip: Option<(f64, f64)>,
}

/// A Gouraud mesh's pixel: the lighting of its triangle's corners,
/// interpolated. That, not the equation at the point, is what it shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GouraudPixel {
    /// The point's barycentric weights μᵢ.
    pub weights: [f64; 3],
    /// Lo at each corner.
    pub colors: [Vec3; 3],
    /// Σ μᵢ·Cᵢ: the centre renderer's pixel.
    pub pixel: Vec3,
}

/// Everything the lecture's equation uses at one surface point.
///
/// Vectors are world space; "view coordinates" are the image-plane
/// coordinates of [`inspect`]'s (x, y), each in [−extent, extent].
#[derive(Debug, Clone, PartialEq)]
pub struct Inspection {
    /// The image point asked about.
    pub image_point: (f64, f64),
    /// The surface point (world space).
    pub point: DVec3,
    /// The object or the ground plane.
    pub surface: Surface,
    /// The unit shading normal N, as the shading used it.
    pub n: Vec3,
    /// The unit vector toward the viewer V.
    pub v: Vec3,
    /// The material at the point (the plane's, or tinted by a texture).
    pub material: Material,
    /// How it reflects.
    pub reflection: Reflection,
    /// The ambient light Ia.
    pub ambient_light: Vec3,
    /// The ambient term ka·Ia·Ca per channel.
    pub ambient: Vec3,
    /// Every light, in the scene's order.
    pub lights: Vec<LightInspection>,
    /// Lo, the equation's total per channel.
    pub lo: Vec3,
    /// On a Gouraud mesh, what the pixel shows instead of `lo`.
    pub gouraud: Option<GouraudPixel>,
    /// The view's extent (half the image side in view coordinates).
    pub extent: f64,
    /// The point's view coordinates.
    pub at: (f64, f64),
    /// N and V, then L, R and H of every light: for every light, so a front
    /// end may draw the first light's only or all of them.
    pub arrows: Vec<Arrow>,
}

/// Inspects image point (x, y) of `scene` (view coordinates, each in
/// [−extent, extent], as [`super::overlay::vectors_at`]); `None` where no
/// surface is seen. Loads the scene's meshes and maps each call: a front end
/// that inspects on every mouse move keeps an [`Inspector`].
#[must_use]
pub fn inspect(scene: &Scene, x: f64, y: f64) -> Option<Inspection> {
    Inspector::new().inspect(scene, x, y)
}

/// The image point the `PixelMode::Centre` renderer samples for pixel
/// (i, j) of a `width`×`height` image of `scene` (the lab sphere's fixed
/// grid, or the camera's own extent).
#[must_use]
pub fn pixel_point(scene: &Scene, i: usize, j: usize, width: usize, height: usize) -> (f64, f64) {
    if scene.is_lab_sphere() {
        view::pixel_centre(i, j, width, height)
    } else {
        let f = scene.camera.frame(1.0);
        (
            f.x_edge(i as f64 + 0.5, width),
            f.y_edge(j as f64 + 0.5, height),
        )
    }
}

/// An inspector that keeps the scene's meshes and maps between calls
/// (reloaded when the object changes), as the renderer does.
#[derive(Debug, Default)]
pub struct Inspector {
    maps: Option<(Object, Maps)>,
}

impl Inspector {
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// [`inspect`], reusing the maps loaded for the same object.
    #[must_use]
    pub fn inspect(&mut self, scene: &Scene, x: f64, y: f64) -> Option<Inspection> {
        if scene.is_lab_sphere() {
            let maps = Maps::default();
            let frame = *Toolbox::new(scene, &maps).frame();
            return lab_sphere(scene, &frame, x, y);
        }
        let maps = match &mut self.maps {
            Some((object, maps)) if *object == scene.object => maps,
            slot => {
                let maps = Maps::load(scene).unwrap_or_default();
                &slot.insert((scene.object.clone(), maps)).1
            }
        };
        toolbox(&Toolbox::new(scene, maps), x, y)
    }
}

/// The lab sphere, exactly as the kernel shades it: N = (x, y, √(1 − x² − y²))
/// in f32 from the f32 image point, V = +z, a directional light's H
/// correctly rounded, a point light's L = (p − N)/|p − N| and H in f32.
fn lab_sphere(scene: &Scene, frame: &CameraFrame, x: f64, y: f64) -> Option<Inspection> {
    let (xf, yf) = (x as f32, y as f32);
    let r2 = xf * xf + yf * yf;
    // Also refuses a NaN r2.
    if r2.is_nan() || r2 > 1.0 {
        return None;
    }
    let n = Vec3::new(xf, yf, (1.0 - r2).max(0.0).sqrt());
    let v = Vec3::Z;
    let m = &scene.material;
    let ambient = m.ka * scene.ambient_light * m.ambient_color;
    let mut lo = ambient;
    let mut lights = Vec::with_capacity(scene.lights.len());
    for (index, light) in scene.lights.iter().enumerate() {
        let (l, hv) = match *light {
            Light::Directional { direction, .. } => (direction, HalfVector::new(direction, v)),
            Light::Point { position, .. } | Light::Spot { position, .. } => {
                let d = position - n;
                let l = d * (1.0 / d.length_squared().max(1e-30).sqrt());
                (l, HalfVector::new_f32(l, v))
            }
        };
        let (d, s) = light_factors(scene.model, m.shininess, n, l, &hv);
        let color = light.color();
        // The kernel's per-frame constants, and its order of summation.
        let diffuse = color * m.kd * m.diffuse_color * d;
        let specular = color * m.ks * m.specular_color * s;
        lo += diffuse;
        lo += specular;
        let mut li = describe(n, v, l, Reflection::Lecture(scene.model), m.shininess);
        li.index = index;
        li.diffuse_factor = d;
        li.spec_factor = s;
        li.color = color;
        li.radiance = color;
        li.diffuse = diffuse;
        li.specular = specular;
        lights.push(li);
    }
    // The point in f64 (the kernel shades at the f32 N, which is within a
    // rounding of it).
    let point = DVec3::new(x, y, (1.0 - (x * x + y * y)).max(0.0).sqrt());
    Some(finish(
        scene,
        frame,
        (x, y),
        Base {
            point,
            surface: Surface::Object,
            n,
            v,
            material: *m,
            reflection: Reflection::Lecture(scene.model),
            ambient,
            lights,
            lo,
            gouraud: None,
        },
    ))
}

/// Keeps the terms the toolbox's shading reports.
struct Collect {
    material: Material,
    model: Model,
    ambient: Vec3,
    terms: Vec<LightTerm>,
}

impl ShadeVisitor for Collect {
    const DETAIL: bool = true;
    fn surface(&mut self, material: &Material, model: Model, ambient: Vec3) {
        self.material = *material;
        self.model = model;
        self.ambient = ambient;
    }
    fn light(&mut self, term: &LightTerm) {
        self.terms.push(*term);
    }
}

/// Every other scene, through the toolbox's own probe and shading.
fn toolbox(tb: &Toolbox<'_>, x: f64, y: f64) -> Option<Inspection> {
    let scene = tb.scene();
    let probe = tb.probe(x, y)?;
    let hit = probe.hit;
    let mut c = Collect {
        material: scene.material,
        model: scene.model,
        ambient: Vec3::ZERO,
        terms: Vec::with_capacity(scene.lights.len()),
    };
    let lo = tb.shade_with(&hit, &mut c);
    let reflection = match (hit.surface, &scene.brdf) {
        (Surface::Object, Some(b)) => Reflection::Brdf(*b),
        _ => Reflection::Lecture(c.model),
    };
    let (n, v) = (hit.n, hit.v);
    let lights = c
        .terms
        .iter()
        .map(|t| {
            let light = &scene.lights[t.index];
            let l = t.sample.map_or(Vec3::ZERO, |s| s.wi);
            let mut li = describe(n, v, l, reflection, c.material.shininess);
            li.index = t.index;
            li.color = light.color();
            li.cone = t.sample.map_or(0.0, |s| light.cone_factor(-s.wi));
            li.attenuation = t.attenuation;
            li.shadowed = t.shadowed;
            li.radiance = t.radiance;
            li.diffuse = t.diffuse;
            li.specular = t.specular;
            match t.factors {
                Factors::None => {}
                Factors::Lecture { diffuse, specular } => {
                    li.diffuse_factor = diffuse;
                    li.spec_factor = specular;
                }
                Factors::Brdf { cos, f } => {
                    li.diffuse_factor = cos.max(0.0);
                    li.brdf = (cos > 0.0).then_some(f);
                }
            }
            li
        })
        .collect();
    let gouraud = probe.gouraud.map(|g| {
        let colors = g.hits.map(|h| tb.shade(&h));
        let w = g.weights;
        // The rasteriser's interpolation of vertex colours, in f64.
        let pixel =
            (colors[0].as_dvec3() * w.x + colors[1].as_dvec3() * w.y + colors[2].as_dvec3() * w.z)
                .as_vec3();
        GouraudPixel {
            weights: w.to_array(),
            colors,
            pixel,
        }
    });
    Some(finish(
        scene,
        tb.frame(),
        (x, y),
        Base {
            point: hit.p,
            surface: hit.surface,
            n,
            v,
            material: c.material,
            reflection,
            ambient: c.ambient,
            lights,
            lo,
            gouraud,
        },
    ))
}

/// The vectors of one light and the factors that follow from them alone.
fn describe(n: Vec3, v: Vec3, l: Vec3, reflection: Reflection, shininess: f32) -> LightInspection {
    let n_dot_l = n.dot(l);
    let r = (2.0 * n_dot_l * n - l).normalize_or_zero();
    let h = (l + v).normalize_or_zero();
    let spec_base = match reflection {
        Reflection::Lecture(Model::Phong) => Some(r.dot(v)),
        Reflection::Lecture(Model::BlinnPhong) => Some(n.dot(h)),
        Reflection::Lecture(Model::Lambert) | Reflection::Brdf(_) => None,
    };
    LightInspection {
        index: 0,
        l,
        r,
        h,
        n_dot_l,
        spec_base,
        exponent: spec_base.map(|_| shininess),
        diffuse_factor: 0.0,
        spec_factor: 0.0,
        gated: n_dot_l.is_nan() || n_dot_l <= 0.0,
        brdf: None,
        color: Vec3::ZERO,
        cone: 1.0,
        attenuation: 1.0,
        shadowed: false,
        radiance: Vec3::ZERO,
        diffuse: Vec3::ZERO,
        specular: Vec3::ZERO,
    }
}

/// What both probes find, before the view's arrows are added.
struct Base {
    point: DVec3,
    surface: Surface,
    n: Vec3,
    v: Vec3,
    material: Material,
    reflection: Reflection,
    ambient: Vec3,
    lights: Vec<LightInspection>,
    lo: Vec3,
    gouraud: Option<GouraudPixel>,
}

/// Adds the point's view coordinates and the arrows' tips.
fn finish(scene: &Scene, frame: &CameraFrame, image_point: (f64, f64), b: Base) -> Inspection {
    let extent = f64::from(scene.camera.extent);
    let len = ARROW_LENGTH * extent;
    let to_view = |q: DVec3| frame.project(q).map(|p| (p.x, p.y));
    let arrow = |label: char, light: Option<usize>, dir: Vec3| Arrow {
        label,
        light,
        dir,
        tip: to_view(b.point + dir.as_dvec3() * len),
    };
    let mut arrows = vec![arrow('N', None, b.n), arrow('V', None, b.v)];
    for li in &b.lights {
        for (label, d) in [('L', li.l), ('R', li.r), ('H', li.h)] {
            arrows.push(arrow(label, Some(li.index), d));
        }
    }
    Inspection {
        image_point,
        point: b.point,
        surface: b.surface,
        n: b.n,
        v: b.v,
        material: b.material,
        reflection: b.reflection,
        ambient_light: scene.ambient_light,
        ambient: b.ambient,
        lights: b.lights,
        lo: b.lo,
        gouraud: b.gouraud,
        extent,
        at: to_view(b.point).unwrap_or(image_point),
        arrows,
    }
}

/// A number as the equations show it: 2 decimals, but 3 significant
/// digits below 0.01 (scientific below 0.001), so a small non-zero term
/// never reads 0.00.
#[must_use]
pub fn format_number(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() || a >= 0.01 {
        // −0.00 would be noise.
        let s = format!("{x:.2}");
        return if s == "-0.00" { "0.00".into() } else { s };
    }
    if a >= 1e-3 {
        let decimals = (2.0 - a.log10().floor()) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.2e}")
    }
}

/// max(0, base) with enough decimals that the shown base raised to n is the
/// factor the shading used, to about the equation's precision.
fn format_base(base: f64, n: f64, factor: f64) -> String {
    let base = base.max(0.0);
    for decimals in 2..=8usize {
        let shown: f64 = format!("{base:.decimals$}").parse().unwrap_or(base);
        if (shown.powf(n) - factor).abs() <= 0.005_f64.max(0.01 * factor) {
            return format!("{base:.decimals$}");
        }
    }
    format!("{base:.8}")
}

/// Whether every channel of `c` is the same.
fn grey(c: Vec3) -> bool {
    c.x == c.y && c.y == c.z
}

const CHANNELS: [&str; 3] = ["R", "G", "B"];

impl Inspection {
    /// What the centre renderer shows at this point: `lo`, or on a Gouraud
    /// mesh the interpolated vertex colours.
    #[must_use]
    pub fn pixel(&self) -> Vec3 {
        self.gouraud.map_or(self.lo, |g| g.pixel)
    }

    /// The arrow `label` ('N', 'V', or 'L', 'R', 'H' of `light`).
    #[must_use]
    pub fn arrow(&self, label: char, light: usize) -> Option<&Arrow> {
        self.arrows
            .iter()
            .find(|a| a.label == label && a.light.is_none_or(|k| k == light))
    }

    /// The lecture's equation with this point's numbers: first the symbolic
    /// form, then the numbers (one line if every colour is grey, else one
    /// per channel, prefixed `R:`, `G:`, `B:`), each ending `= Lo`; then
    /// notes on gated, shadowed, coned and attenuated lights and Gouraud.
    #[must_use]
    pub fn equations(&self) -> Vec<String> {
        let m = &self.material;
        let brdf = matches!(self.reflection, Reflection::Brdf(_));
        let model = match self.reflection {
            Reflection::Lecture(model) => Some(model),
            Reflection::Brdf(_) => None,
        };
        let has_spec = model.is_some_and(Model::has_specular);
        let show_ca = m.ambient_color != Vec3::ONE;
        let show_cd = m.diffuse_color != Vec3::ONE;
        let show_cs = m.specular_color != Vec3::ONE && (has_spec || brdf);
        let one_line = grey(self.ambient_light)
            && grey(m.ambient_color)
            && grey(m.diffuse_color)
            && grey(m.specular_color)
            && self.lights.iter().all(|l| grey(l.radiance));
        let cos_name = match model {
            Some(Model::Phong) => "R·V",
            _ => "N·H",
        };
        let mut lines = Vec::new();

        // 1. The symbolic form.
        let mut sym = String::from("Lo = ka·Ia");
        if show_ca {
            sym.push_str("·Ca");
        }
        let many = self.lights.len() > 1;
        if !self.lights.is_empty() {
            sym.push_str(if many { " + Σ " } else { " + " });
            if brdf {
                sym.push_str("E·cosθ·(f_d");
                if show_cd {
                    sym.push_str("·Cd");
                }
                sym.push_str(" + f_s");
                if show_cs {
                    sym.push_str("·Cs");
                }
                sym.push(')');
            } else {
                sym.push_str("I·(kd");
                if show_cd {
                    sym.push_str("·Cd");
                }
                sym.push_str("·max(0, N·L)");
                if has_spec {
                    sym.push_str(" + ks");
                    if show_cs {
                        sym.push_str("·Cs");
                    }
                    let _ = write!(sym, "·max(0, {cos_name})^n");
                }
                sym.push(')');
            }
            if many {
                sym.push_str(", one bracket per light");
            }
        }
        lines.push(sym);

        // 2. The numbers, per channel (or once).
        let channels: &[usize] = if one_line { &[0] } else { &[0, 1, 2] };
        for &c in channels {
            let f = |v: f32| format_number(f64::from(v));
            let mut s = String::new();
            if !one_line {
                let _ = write!(s, "{}: ", CHANNELS[c]);
            }
            let _ = write!(s, "Lo = {}·{}", f(m.ka), f(self.ambient_light[c]));
            if show_ca {
                let _ = write!(s, "·{}", f(m.ambient_color[c]));
            }
            for li in &self.lights {
                let _ = write!(s, " + {}·", f(li.radiance[c]));
                if brdf {
                    let (fd, fs) = li.brdf.map_or((0.0, 0.0), |b| (b.diffuse, b.specular));
                    let _ = write!(s, "{}·({}", f(li.diffuse_factor), f(fd));
                    if show_cd {
                        let _ = write!(s, "·{}", f(m.diffuse_color[c]));
                    }
                    let _ = write!(s, " + {}", f(fs));
                    if show_cs {
                        let _ = write!(s, "·{}", f(m.specular_color[c]));
                    }
                    s.push(')');
                } else {
                    let _ = write!(s, "({}", f(m.kd));
                    if show_cd {
                        let _ = write!(s, "·{}", f(m.diffuse_color[c]));
                    }
                    let _ = write!(s, "·{}", f(li.diffuse_factor));
                    if has_spec {
                        let _ = write!(s, " + {}", f(m.ks));
                        if show_cs {
                            let _ = write!(s, "·{}", f(m.specular_color[c]));
                        }
                        match (li.gated, li.spec_base, li.exponent) {
                            (false, Some(base), Some(n)) => {
                                let _ = write!(
                                    s,
                                    "·{}^{n}",
                                    format_base(
                                        f64::from(base),
                                        f64::from(n),
                                        f64::from(li.spec_factor)
                                    )
                                );
                            }
                            // Gated: the shader never computes the power.
                            _ => s.push_str("·0"),
                        }
                    }
                    s.push(')');
                }
            }
            let _ = write!(s, " = {}", f(self.lo[c]));
            lines.push(s);
        }

        // 3. Notes.
        for li in &self.lights {
            let k = li.index + 1;
            if li.l == Vec3::ZERO {
                lines.push(format!(
                    "Light {k}: the point is at the light's position; L is undefined and the light adds nothing."
                ));
                continue;
            }
            if li.gated && (has_spec || brdf) {
                lines.push(if brdf {
                    format!(
                        "Light {k}: N·L = {} ≤ 0, below the surface: f = 0.",
                        format_number(f64::from(li.n_dot_l))
                    )
                } else {
                    format!(
                        "Light {k}: N·L = {} ≤ 0, so its specular term is gated to 0 (the shader's if (lambertian > 0.0)).",
                        format_number(f64::from(li.n_dot_l))
                    )
                });
            }
            if li.shadowed {
                lines.push(format!(
                    "Light {k}: the object shadows this point, so I = 0."
                ));
            } else if li.cone != 1.0 || li.attenuation != 1.0 {
                let mut s = format!("Light {k}: I = colour {}", colour(li.color));
                if li.cone != 1.0 {
                    let _ = write!(s, " × spot cone {}", format_number(f64::from(li.cone)));
                }
                if li.attenuation != 1.0 {
                    let _ = write!(s, " × 1/d² {}", format_number(f64::from(li.attenuation)));
                }
                let _ = write!(s, " = {}", colour(li.radiance));
                if li.cone == 0.0 {
                    s.push_str(" (outside the spot's cone)");
                }
                lines.push(s);
            }
        }
        if self.surface == Surface::Plane {
            lines.push("The ground plane: a matte grey, Lambert.".to_string());
        }
        if let Some(g) = &self.gouraud {
            let [a, b, c] = g.weights;
            lines.push(format!(
                "Gouraud: the pixel shows the corners' lighting interpolated, {}·{} + {}·{} + {}·{} = {}, not the equation at the point.",
                format_number(a),
                colour(g.colors[0]),
                format_number(b),
                colour(g.colors[1]),
                format_number(c),
                colour(g.colors[2]),
                colour(g.pixel)
            ));
        }
        lines
    }

    /// What a "Copy" button copies: the point and the vectors with 3
    /// decimals, then [`Inspection::equations`].
    #[must_use]
    pub fn text(&self) -> String {
        let v3 = |v: Vec3| format!("({:.3}, {:.3}, {:.3})", v.x, v.y, v.z);
        let (x, y) = self.image_point;
        let on = match self.surface {
            Surface::Object => "the object",
            Surface::Plane => "the ground plane",
        };
        let mut s = format!("Image point ({x:.3}, {y:.3}), on {on}\n");
        let p = self.point;
        let _ = writeln!(s, "P = ({:.3}, {:.3}, {:.3})", p.x, p.y, p.z);
        let _ = writeln!(s, "N = {}", v3(self.n));
        let _ = writeln!(s, "V = {}", v3(self.v));
        for li in &self.lights {
            let _ = write!(
                s,
                "Light {}: L = {}, R = {}, H = {}, N·L = {:.3}",
                li.index + 1,
                v3(li.l),
                v3(li.r),
                v3(li.h),
                li.n_dot_l
            );
            if let (Some(base), Some(n)) = (li.spec_base, li.exponent) {
                let name = match self.reflection {
                    Reflection::Lecture(Model::Phong) => "R·V",
                    _ => "N·H",
                };
                let _ = write!(s, ", {name} = {base:.3}, n = {n}");
            }
            let _ = writeln!(s, ", I = {}", v3(li.radiance));
        }
        let _ = writeln!(s, "Lo = {}", v3(self.lo));
        for line in self.equations() {
            s.push_str(&line);
            s.push('\n');
        }
        s
    }
}

/// A colour: one number if grey, else (r, g, b).
fn colour(c: Vec3) -> String {
    if grey(c) {
        format_number(f64::from(c.x))
    } else {
        format!(
            "({}, {}, {})",
            format_number(f64::from(c.x)),
            format_number(f64::from(c.y)),
            format_number(f64::from(c.z))
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_small_terms_visible() {
        assert_eq!(format_number(0.771), "0.77");
        assert_eq!(format_number(0.0), "0.00");
        assert_eq!(format_number(-1e-9), "-1.00e-9");
        assert_eq!(format_number(0.00123), "0.00123");
        assert_eq!(format_number(3.2e-5), "3.20e-5");
        assert_eq!(format_number(12.345), "12.35");
    }

    /// The slide's example: white colours, one light, Phong.
    #[test]
    fn white_phong_is_one_line() {
        let scene = Scene {
            model: Model::Phong,
            ..Scene::default()
        };
        let ins = inspect(&scene, 0.1, 0.2).expect("on the sphere");
        let eq = ins.equations();
        assert_eq!(eq[0], "Lo = ka·Ia + I·(kd·max(0, N·L) + ks·max(0, R·V)^n)");
        assert!(
            eq[1].starts_with("Lo = 0.10·1.00 + 1.00·(0.70·"),
            "{}",
            eq[1]
        );
        assert!(eq[1].contains("^32)"), "{}", eq[1]);
        assert_eq!(eq.len(), 2, "{eq:?}");
    }

    #[test]
    fn misses_are_none() {
        let scene = Scene::default();
        assert!(inspect(&scene, 1.05, 0.0).is_none());
        assert!(inspect(&scene, 0.8, 0.8).is_none());
        assert!(inspect(&scene, 0.0, 0.999).is_some());
    }
}

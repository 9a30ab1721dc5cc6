//! Numerical stability: the renderer at the ends of every range it accepts,
//! and the refusal of every value beyond them at the edge.
//!
//! 1. `grid_*`: an explicit grid of extremes, each case named in its
//!    assertion: shininess 0 to 10⁷, lights within 1e-6 of the terminator,
//!    light directions within 1e-7 of ±V, point lights 1e-6 from the surface
//!    and 10¹² away, spot half-angles 0° and 180°, ellipsoid scales 10⁻⁶ to
//!    10⁶, bump strengths up to 10⁷, colours near zero and at their limit.
//! 2. `prop_*`: property tests over the same ranges (fixed seeds; proptest
//!    prints the failing input). They extend, not repeat, the properties of
//!    tests/accuracy.rs (finite, ≥ 0 on the lab sphere for colours in [0, 1];
//!    f32 lobes against f64 at their peak) and tests/toolbox.rs (finite, ≥ 0
//!    over the toolbox): here the colours and coefficients span 10⁻³⁰ to
//!    their limits, every pixel is bounded above, and whole images are held
//!    to the f64 reference.
//! 3. `edge_*`: every value outside its range is refused by
//!    `shadelab render` (one line naming the flag, exit code 2, no file) and
//!    by `shadelab check` on a lesson (file:line:column of the value), and a
//!    lesson slider cannot reach such a value either.
//!
//! # Bounds
//!
//! Let M be the physical maximum of a channel,
//! M = ka·Ia·ambient + Σ_lights I·A·(kd·diffuse + ks·specular) (the object;
//! likewise for the ground plane's fixed material), or the background if it
//! is brighter: N·L, the lobes and a spot's cone factor are all ≤ 1, and A,
//! the 1/d² attenuation, is at most 1/max(d, 10⁻⁶)² for the smallest
//! distance d from the light to a surface (1 without attenuation).
//!
//! - Every scene (both renderers, both pixel modes): every pixel and channel
//!   finite, ≥ 0 and ≤ M·(1 + 1e-5) (the slack: f32 rounding of the sum and
//!   of the light's distance).
//! - The lab sphere in centre mode against the f64 closed form of
//!   src/reference.rs, per pixel and channel (see [`centre_bound`]):
//!   |f32 − f64| ≤ 4e-7·M + Σ_lights (D·δ_L + S·Δlobe) + 1e-7 + τ, where D
//!   and S are the light's diffuse and specular colour (I·kd·diffuse,
//!   I·ks·specular), δ_L bounds the f32 error of N·L, Δlobe the change of the
//!   lobe under that error (first order, or Hölder for n < 1), 1e-7 is the
//!   specular the renderer drops as below 1 % of its tolerance, and
//!   τ = f32::MIN_POSITIVE covers subnormal products. Pixel centres closer
//!   to a terminator or to the silhouette than f32 can resolve there (the
//!   gate may flip) are left out and counted.
//! - The lab sphere in aa mode against the f64 pixel integral (24²):
//!   |f32 − f64| ≤ 1e-4·M + 2e-5. The renderer aims at the absolute 1e-5
//!   and meets it almost everywhere; the worst seen here is 6.5e-5·M, a
//!   Phong n = 10⁻³ lobe under a grazing light at the rim (its kink R·V = 0
//!   is then nearly a step of the whole specular term). Before the fix in
//!   `render::adaptive::tangent_y_breaks`, Phong n = 10⁻³ was off by up to
//!   3.6e-3 wherever that kink's curve had a horizontal tangent in a pixel.
//! - Ellipsoids (any scale in [10⁻⁶, 10⁶], either normal transform) with
//!   directional lights in centre mode against the f64 normal of the exact
//!   ellipsoid: as the lab sphere's centre bound, with the f32 normal's error
//!   1e-7 (the toolbox traces and normalises in f64) and f32 half vectors.
//! - Exact identities: a 0° spot adds nothing, a 180° spot (no falloff, no
//!   smooth edge) is the point light at its place, bump strength 0 is the
//!   plain sphere, and scaling every light and the background by 2ᵏ scales
//!   a toolbox image by 2ᵏ to within 2 ulp.

use glam::{DVec3, Vec3};
use proptest::prelude::*;
use proptest::test_runner::{Config as PropConfig, RngSeed, TestRunner};
use shadelab::reference::{self, Quality, Reference, Rgb};
use shadelab::render::camera::Camera;
use shadelab::render::{
    BumpSpec, Film, NormalTransform, Object, PLANE_MATERIAL, PLANE_Y, PixelMode, RenderSettings,
    Scene, render,
};
use shadelab::shade::brdf::Brdf;
use shadelab::shade::{Light, Material, Model};
use std::path::Path;
use std::process::Command;

/// Image sides: small, so the whole file runs in seconds.
const CENTRE_SIZE: usize = 40;
const AA_SIZE: usize = 24;
/// f32's smallest normal number: below it products are subnormal and lose
/// relative precision, never absolute (≤ 1.4e-45 per rounding, and in the
/// renderer at most a factor 10⁶, a colour, multiplies a rounded product).
const TAU: f64 = f32::MIN_POSITIVE as f64;
/// The specular the lab renderer may drop as provably below 1 % of its
/// tolerance (1e-5), in absolute radiance.
const CULL: f64 = 1e-7;
const V: DVec3 = DVec3::Z;

// ---------------------------------------------------------------------------
// Scenes
// ---------------------------------------------------------------------------

/// A white material with the given terms.
fn material(ka: f32, kd: f32, ks: f32, shininess: f32) -> Material {
    Material {
        ka,
        kd,
        ks,
        shininess,
        ambient_color: Vec3::ONE,
        diffuse_color: Vec3::ONE,
        specular_color: Vec3::ONE,
    }
}

/// The lab sphere (exact renderer) with the given model, material, lights.
fn lab(model: Model, material: Material, lights: Vec<Light>) -> Scene {
    Scene {
        material,
        model,
        lights,
        ambient_light: Vec3::ONE,
        background: Vec3::ZERO,
        ..Scene::default()
    }
}

fn dir(d: Vec3) -> Light {
    Light::directional(d, Vec3::ONE).expect("a non-zero direction")
}

fn point(p: Vec3) -> Light {
    Light::Point {
        position: p,
        color: Vec3::ONE,
    }
}

/// Every colour of the scene (material, lights, ambient, background) times `k`.
fn scale_colours(scene: &mut Scene, k: f32) {
    let m = &mut scene.material;
    m.ambient_color *= k;
    m.diffuse_color *= k;
    m.specular_color *= k;
    for l in &mut scene.lights {
        let c = l.color();
        l.set_color(c * k);
    }
    scene.ambient_light *= k;
    scene.background *= k;
}

// ---------------------------------------------------------------------------
// The physical maximum and the bounded check
// ---------------------------------------------------------------------------

fn v64(c: Vec3) -> DVec3 {
    c.as_dvec3()
}

/// The largest 1/d² a light can deliver to a surface of the scene: d is at
/// least the distance from the light to the ellipsoid's bounding sphere, or
/// to the plane; the renderer floors d at 10⁻⁶.
fn attenuation_max(scene: &Scene, light: &Light) -> f64 {
    let Some(p) = light.position() else {
        return 1.0;
    };
    if !scene.attenuation {
        return 1.0;
    }
    let p = p.as_dvec3();
    let reach = scene.object.scale64().max_element();
    let mut d = (p.length() - reach).max(0.0);
    if scene.plane {
        d = d.min((p.y - PLANE_Y).abs());
    }
    let d = d.max(f64::from(shadelab::shade::MIN_LIGHT_DISTANCE));
    1.0 / (d * d)
}

/// M per channel: the largest value any pixel can take (lecture models).
fn max_radiance(scene: &Scene) -> DVec3 {
    let m = &scene.material;
    let ambient =
        |mat: &Material| v64(scene.ambient_light) * v64(mat.ambient_color) * f64::from(mat.ka);
    let mut object = ambient(m);
    let mut plane = ambient(&PLANE_MATERIAL);
    for light in &scene.lights {
        let e = v64(light.color()) * attenuation_max(scene, light);
        object +=
            e * (v64(m.diffuse_color) * f64::from(m.kd) + v64(m.specular_color) * f64::from(m.ks));
        plane += e * v64(PLANE_MATERIAL.diffuse_color) * f64::from(PLANE_MATERIAL.kd);
    }
    let mut most = object.max(v64(scene.background));
    if scene.plane {
        most = most.max(plane);
    }
    most
}

/// Every pixel finite and ≥ 0 and, for the lecture's models, ≤ M(1 + 1e-5).
/// The error names the case and the first offending pixels.
fn check_bounded(name: &str, scene: &Scene, film: &Film) -> Result<(), String> {
    let most = (scene.brdf.is_none()).then(|| max_radiance(scene) * (1.0 + 1e-5) + TAU);
    let mut bad = Vec::new();
    for j in 0..film.height() {
        for i in 0..film.width() {
            let p = film.get(i, j);
            for c in 0..3 {
                let v = p[c];
                let over = most.is_some_and(|m| f64::from(v) > m[c]);
                if !v.is_finite() || v < 0.0 || over {
                    bad.push(format!("({i}, {j}) channel {c} = {v:e}"));
                }
            }
        }
    }
    if bad.is_empty() {
        Ok(())
    } else {
        let limit = most.map_or("none (a BRDF)".into(), |m| {
            format!("({:e}, {:e}, {:e})", m.x, m.y, m.z)
        });
        Err(format!(
            "{name}: {} values not finite, negative or above M = {limit}: {}",
            bad.len(),
            bad.iter().take(4).cloned().collect::<Vec<_>>().join(", ")
        ))
    }
}

fn render_mode(scene: &Scene, size: usize, mode: PixelMode) -> Film {
    render(scene, &RenderSettings::new(size, size).with_pixel(mode))
}

/// Renders in both modes and checks both; collects the failures.
fn bounded_both(name: &str, scene: &Scene, failures: &mut Vec<String>) {
    if let Err(e) = scene.validate() {
        failures.push(format!("{name}: the case is not a valid scene: {e}"));
        return;
    }
    for (mode, size) in [(PixelMode::Centre, 33), (PixelMode::Aa, 24)] {
        let film = render_mode(scene, size, mode);
        if let Err(e) = check_bounded(&format!("{name} [{mode}]"), scene, &film) {
            failures.push(e);
        }
    }
}

// ---------------------------------------------------------------------------
// f32 against f64 on the lab sphere
// ---------------------------------------------------------------------------

/// The f32 error of the renderer's normal at a pixel centre whose exact
/// normal has z-component `z`: the centre's coordinates are rounded to f32
/// (≤ 6e-8 each), x² + y² and 1 − x² − y² are rounded (≤ 1.2e-7 each), and
/// z = √(1 − r²) turns an error ε of 1 − r² into ε/(2z).
fn normal_error(z: f64) -> f64 {
    1.5e-7 + 3e-7 / z.max(1e-12)
}

/// The largest change of the lobe max(0, cos)ⁿ when the f64 cosine `cos`
/// (N·H or R·V) moves by at most `dc`:
/// 1. the mean value theorem, with the steepest slope n·cᵑ⁻¹ on
///    [cos − dc, cos + dc] ∩ [0, 1];
/// 2. for n ≥ 1 also the shape bound 1.5·√n·dc: with cos = 1 − |e|²/2
///    (e = N − H, or R − V) the lobe is (1 − |e|²/2)ⁿ, whose slope in |e| is
///    n·(1 − d)ⁿ⁻¹·√(2d) ≤ 1.5·√n (d = |e|²/2; at most 0.61·√n for large
///    n), and `dc` also bounds the change of |e|;
/// 3. for 0 < n < 1 where the interval reaches cos = 0, the Hölder bound
///    (2·dc)ⁿ: cᵑ has no bounded slope there.
fn lobe_change(n: f64, cos: f64, dc: f64) -> f64 {
    if n == 0.0 {
        return 0.0;
    }
    // The lobe is max(0, cos)ⁿ: nothing changes where the whole interval
    // lies at cos ≤ 0.
    let lo = (cos - dc).clamp(0.0, 1.0);
    let hi = (cos + dc).clamp(0.0, 1.0);
    if hi == 0.0 {
        return 0.0;
    }
    let mvt = if n >= 1.0 {
        n * hi.powf(n - 1.0) * dc
    } else if lo > 0.0 {
        n * lo.powf(n - 1.0) * dc
    } else {
        (2.0 * dc).powf(n)
    };
    let shape = if n >= 1.0 {
        1.5 * n.sqrt() * dc
    } else {
        f64::INFINITY
    };
    mvt.min(shape).min(1.0)
}

/// What one light contributes to the centre bound at unit normal `nrm`
/// (z = nrm.z), and whether the pixel is too close to its terminator for f32
/// to decide the gate.
struct LightError {
    per_channel: DVec3,
    gate_unsure: bool,
}

/// `dn` bounds the f32 normal's error; `f32_half` says H is formed in f32
/// from L + V at each point (the toolbox, and point lights everywhere)
/// rather than once per frame in f64 (the lab sphere's directional lights).
fn light_error(scene: &Scene, light: &Light, nrm: DVec3, dn: f64, f32_half: bool) -> LightError {
    let m = &scene.material;
    let color = v64(light.color());
    let diffuse = color * v64(m.diffuse_color) * f64::from(m.kd);
    let specular = color * v64(m.specular_color) * f64::from(m.ks);
    // L and its f32 error: a directional light's L is used as given (unit to
    // 1.2e-7); a point light's is (p − N)/|p − N| in f32, which loses
    // ~1.2e-7·|p| + δN absolute to the subtraction, relative to |p − N|.
    let (l, dl, dh) = match *light {
        Light::Directional { direction, .. } => {
            let l = direction.as_dvec3().normalize();
            let dh = if f32_half {
                2.0 * 1.5e-7 / (l + V).length().max(1e-12) + 2e-7
            } else {
                1e-7
            };
            (l, 1.5e-7, dh)
        }
        Light::Point { position, .. } | Light::Spot { position, .. } => {
            let p = position.as_dvec3();
            let to = p - nrm;
            let dl = 2.0 * (dn + 1.2e-7 * p.length().max(1.0)) / to.length() + 2e-7;
            let l = to / to.length();
            // H = (L + V)/|L + V| in f32 per point: its error grows as
            // 1/|L + V|.
            let dh = 2.0 * dl / (l + V).length().max(1e-12) + 2e-7;
            (l, dl, dh)
        }
    };
    let ndl = nrm.dot(l);
    // N·L in f32 is off by at most |ΔN| + |ΔL|.
    let gate = dn + dl;
    let gate_unsure = ndl.abs() <= 2.0 * gate + 1e-9;
    if ndl <= 0.0 {
        return LightError {
            per_channel: DVec3::ZERO,
            gate_unsure,
        };
    }
    let n = f64::from(m.shininess);
    let spec = match scene.model {
        Model::Lambert => 0.0,
        Model::BlinnPhong | Model::Phong => {
            let (cos, dc) = if scene.model == Model::BlinnPhong {
                match (l + V).try_normalize() {
                    Some(h) => (nrm.dot(h), dn + dh),
                    None => (0.0, 1.0),
                }
            } else {
                // R = 2(N·L)N − L: R·V moves by ≤ 2|ΔN| + |ΔL| (and the
                // renderer builds it from H and L − V, each rounded).
                let r = 2.0 * ndl * nrm - l;
                (r.dot(V), 2.0 * dn + dl + dh)
            };
            lobe_change(n, cos.clamp(-1.0, 1.0), 2.0 * dc)
        }
    };
    LightError {
        per_channel: diffuse * gate + specular * spec,
        gate_unsure,
    }
}

/// The centre-mode bound at pixel (i, j) of a `size`² image, per channel;
/// `None` where f32 cannot tell the side of a terminator or the silhouette.
fn centre_bound(scene: &Scene, i: usize, j: usize, size: usize) -> Option<DVec3> {
    let (x, y) = reference::pixel_centre(i, j, size, size);
    let q = 1.0 - x * x - y * y;
    let most = max_radiance(scene);
    // f32 rounding of the sum and its few products: ≤ 2^-24 each.
    let base = most * 4e-7 + DVec3::splat(CULL + TAU);
    if q.abs() <= 4e-7 {
        return None;
    }
    if q < 0.0 {
        return Some(DVec3::splat(TAU));
    }
    let nrm = DVec3::new(x, y, q.sqrt());
    let mut bound = base;
    for light in &scene.lights {
        let e = light_error(scene, light, nrm, normal_error(nrm.z), false);
        if e.gate_unsure {
            return None;
        }
        bound += e.per_channel;
    }
    Some(bound)
}

/// What a comparison saw: the largest error relative to its bound, the
/// largest absolute error, the pixels left out.
#[derive(Debug, Default)]
struct Seen {
    worst_ratio: f64,
    worst: String,
    skipped: usize,
    compared: usize,
}

/// Compares the lab renderer in centre mode with the f64 closed form; `Err`
/// names the case and the first pixels over their bound.
fn centre_against_reference(name: &str, scene: &Scene, size: usize) -> Result<Seen, String> {
    scene
        .validate()
        .map_err(|e| format!("{name}: not a valid scene: {e}"))?;
    let film = render_mode(scene, size, PixelMode::Centre);
    check_bounded(name, scene, &film)?;
    let want = Reference::new(scene).centre_image(size, size);
    let mut seen = Seen::default();
    let mut bad = Vec::new();
    for j in 0..size {
        for i in 0..size {
            let Some(bound) = centre_bound(scene, i, j, size) else {
                seen.skipped += 1;
                continue;
            };
            seen.compared += 1;
            let got = film.get(i, j);
            let w = want[j * size + i];
            for c in 0..3 {
                let err = (f64::from(got[c]) - w[c]).abs();
                let err = if err.is_nan() { f64::INFINITY } else { err };
                let ratio = err / bound[c];
                if ratio > seen.worst_ratio {
                    seen.worst_ratio = ratio;
                    seen.worst = format!(
                        "({i}, {j}) ch {c}: f32 {:e}, f64 {:e}, |Δ| {err:.2e}, bound {:.2e}",
                        got[c], w[c], bound[c]
                    );
                }
                if ratio > 1.0 {
                    let (x, y) = reference::pixel_centre(i, j, size, size);
                    bad.push(format!(
                        "({i}, {j}) ch {c} at ({x}, {y}): f32 {:e} vs f64 {:e}, |Δ| {err:.3e} > bound {:.3e} (M {:e})",
                        got[c], w[c], bound[c], max_radiance(scene)[c]
                    ));
                }
            }
        }
    }
    if bad.is_empty() {
        Ok(seen)
    } else {
        Err(format!(
            "{name} [centre {size}²]: {} values over the f32/f64 bound: {}",
            bad.len(),
            bad.iter().take(4).cloned().collect::<Vec<_>>().join("; ")
        ))
    }
}

/// The aa bound (see the file's notes): relative to M, plus an absolute part
/// for the renderer's absolute error target.
const AA_REL: f64 = 1e-4;
const AA_ABS: f64 = 2e-5;

fn aa_against_reference(name: &str, scene: &Scene, size: usize) -> Result<Seen, String> {
    let film = render_mode(scene, size, PixelMode::Aa);
    check_bounded(name, scene, &film)?;
    // The reference's tolerance is absolute (for radiance ≈ 1): scaled to
    // the brightest channel, so that a scene of 10¹⁹ costs what one of 1 does.
    let scale = max_radiance(scene).max_element().max(1.0);
    let quality = Quality {
        tol: Quality::STANDARD.tol * scale,
        ..Quality::STANDARD
    };
    let img = Reference::new(scene).aa_image(size, size, quality);
    if img.max_err() > reference::ESTIMATE_LIMIT * scale {
        return Err(format!(
            "{name}: the REFERENCE (not the renderer) did not converge: estimate {:e}",
            img.max_err()
        ));
    }
    let most = max_radiance(scene);
    let mut seen = Seen::default();
    let mut bad = Vec::new();
    for j in 0..size {
        for i in 0..size {
            seen.compared += 1;
            let got = film.get(i, j);
            let w: Rgb = img.get(i, j);
            for c in 0..3 {
                let bound = AA_REL * most[c] + AA_ABS;
                let err = (f64::from(got[c]) - w[c]).abs();
                let err = if err.is_nan() { f64::INFINITY } else { err };
                let ratio = err / bound;
                if ratio > seen.worst_ratio {
                    seen.worst_ratio = ratio;
                    seen.worst = format!(
                        "({i}, {j}) ch {c}: f32 {:e}, f64 {:e}, |Δ| {err:.2e}, bound {bound:.2e}",
                        got[c], w[c]
                    );
                }
                if ratio > 1.0 {
                    bad.push(format!(
                        "({i}, {j}) ch {c}: f32 {:e} vs f64 {:e}, |Δ| {err:.3e} > {bound:.3e}",
                        got[c], w[c]
                    ));
                }
            }
        }
    }
    if bad.is_empty() {
        Ok(seen)
    } else {
        Err(format!(
            "{name} [aa {size}²]: {} values over the f32/f64 bound: {}",
            bad.len(),
            bad.iter().take(4).cloned().collect::<Vec<_>>().join("; ")
        ))
    }
}

/// Runs a family of lab-sphere cases in both modes against the reference,
/// prints each case's worst error relative to its bound, and fails naming
/// every case over it.
fn run_against_reference(family: &str, cases: &[(String, Scene)], aa: bool) {
    use rayon::prelude::*;
    let results: Vec<Result<String, String>> = cases
        .par_iter()
        .map(|(name, scene)| {
            let t = std::time::Instant::now();
            let c = centre_against_reference(name, scene, CENTRE_SIZE)?;
            let mut line = format!(
                "{family} {name}: centre worst {:.2} of its bound at {} ({} compared, {} skipped)",
                c.worst_ratio, c.worst, c.compared, c.skipped
            );
            if aa {
                let a = aa_against_reference(name, scene, AA_SIZE)?;
                line.push_str(&format!("; aa worst {:.2} at {}", a.worst_ratio, a.worst));
            }
            line.push_str(&format!(" [{:.0} ms]", t.elapsed().as_secs_f64() * 1e3));
            Ok(line)
        })
        .collect();
    let mut failures = Vec::new();
    for r in results {
        match r {
            Ok(line) => eprintln!("{line}"),
            Err(e) => failures.push(e),
        }
    }
    assert!(
        failures.is_empty(),
        "{family}: {} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

// ---------------------------------------------------------------------------
// The grid: the lab sphere against f64
// ---------------------------------------------------------------------------

/// Shininess from 0 (the lobe is 1 wherever lit) through the kink
/// threshold (8) to 10⁷ (a highlight 5·10⁻⁴ wide), for both lobes and a
/// general and a grazing light.
#[test]
fn grid_shininess_from_zero_to_ten_million() {
    let grazing = Vec3::new(
        89.9f64.to_radians().sin() as f32,
        0.0,
        89.9f64.to_radians().cos() as f32,
    );
    let mut cases = Vec::new();
    for model in [Model::Phong, Model::BlinnPhong] {
        for n in [0.0f32, 1e-3, 0.5, 1.0, 7.99, 8.0, 100.0, 1e4, 1e6, 1e7] {
            for (ln, l) in [("L=(1,1,1)/√3", Vec3::ONE), ("L 89.9° from V", grazing)] {
                cases.push((
                    format!("{model} n={n} {ln}"),
                    lab(model, material(0.1, 0.6, 0.3, n), vec![dir(l)]),
                ));
            }
        }
    }
    // aa where the exponent changes the renderer's rules (0, below 1, the
    // kink threshold 8) and at a broad lobe; centre everywhere.
    let (wide, narrow): (Vec<_>, Vec<_>) = cases
        .into_iter()
        .partition(|(_, s)| [0.0, 1e-3, 7.99, 8.0, 100.0].contains(&s.material.shininess));
    run_against_reference("shininess", &wide, true);
    run_against_reference("shininess", &narrow, false);
}

/// The unit vector at angle `theta` (radians) from `axis` toward `toward`.
fn rotate_toward(axis: DVec3, toward: DVec3, theta: f64) -> DVec3 {
    let t = (toward - toward.dot(axis) * axis).normalize();
    axis * theta.cos() + t * theta.sin()
}

/// A directional light whose terminator passes 1e-6 (in N·L) on either
/// side of a pixel centre: the gate N·L > 0 must come out as in f64, and the
/// lit pixel carries the full highlight of a broad lobe. 1e-6 is above the
/// f32 resolution of N·L there (≈ 5e-7); see [`normal_error`].
#[test]
fn grid_light_within_a_millionth_of_the_terminator() {
    let mut cases = Vec::new();
    for (i, j) in [(30usize, 20usize), (10, 26)] {
        let (x, y) = reference::pixel_centre(i, j, CENTRE_SIZE, CENTRE_SIZE);
        let nrm = DVec3::new(x, y, (1.0 - x * x - y * y).sqrt());
        for eps in [1e-6, -1e-6] {
            // L ⟂ N rotated by ε toward N: N·L = sin ε, up to the f32
            // rounding of L, which is then read exactly by the reference.
            let t = nrm.cross(DVec3::new(0.3, -0.8, 0.5)).normalize();
            let l = rotate_toward(t, nrm, eps).as_vec3();
            let ndl = nrm.dot(l.as_dvec3().normalize());
            assert!(
                (ndl - eps).abs() < 2e-7,
                "case construction: N·L = {ndl:e} for ε = {eps:e}"
            );
            for model in [Model::BlinnPhong, Model::Phong] {
                cases.push((
                    format!("{model} pixel ({i}, {j}) N·L={ndl:.3e}"),
                    lab(model, material(0.1, 0.6, 0.9, 1.0), vec![dir(l)]),
                ));
            }
            let f = render_mode(
                &lab(
                    Model::BlinnPhong,
                    material(0.0, 0.0, 1.0, 0.0),
                    vec![dir(l)],
                ),
                CENTRE_SIZE,
                PixelMode::Centre,
            );
            // n = 0 makes the gated specular a step of height 1 exactly at
            // the terminator: the pixel is 1 on the lit side, 0 on the other.
            let v = f.get(i, j)[0];
            let want = if eps > 0.0 { 1.0 } else { 0.0 };
            assert_eq!(v, want, "gate at pixel ({i}, {j}), N·L = {ndl:e}");
        }
    }
    run_against_reference("terminator", &cases, true);
}

/// Light directions within 1e-7 of V (head-on: H ≈ V) and of −V (from
/// behind: |L + V| ≈ 1e-7, H nearly undefined; only a sliver at the rim is
/// lit), for broad and narrow lobes.
#[test]
fn grid_light_within_1e7_of_plus_and_minus_v() {
    let mut cases = Vec::new();
    for (ln, l) in [
        ("L=V+1e-7·(x−y)", Vec3::new(1e-7, -1e-7, 1.0)),
        ("L=V", Vec3::Z),
        ("L=−V+1e-7·x", Vec3::new(1e-7, 0.0, -1.0)),
        ("L=−V", -Vec3::Z),
    ] {
        for model in [Model::Phong, Model::BlinnPhong] {
            for n in [1.0f32, 100.0, 1e7] {
                cases.push((
                    format!("{model} n={n} {ln}"),
                    lab(model, material(0.1, 0.6, 0.3, n), vec![dir(l)]),
                ));
            }
        }
    }
    let (wide, narrow): (Vec<_>, Vec<_>) = cases
        .into_iter()
        .partition(|(_, s)| s.material.shininess == 100.0);
    run_against_reference("±V", &wide, true);
    run_against_reference("±V", &narrow, false);
}

/// Point lights 1e-6 above the surface (above the pole and above a pixel
/// centre's normal: L changes by 90° within a few microns there) and 10¹²
/// away (in front, grazing, behind), where they must agree with the
/// directional light of the same direction.
#[test]
fn grid_point_lights_at_a_millionth_and_at_1e12() {
    let (x, y) = reference::pixel_centre(31, 17, CENTRE_SIZE, CENTRE_SIZE);
    let n0 = DVec3::new(x, y, (1.0 - x * x - y * y).sqrt());
    let mut cases = Vec::new();
    let near = [
        ("1e-6 above the pole", Vec3::new(0.0, 0.0, 1.000_001)),
        ("1e-6 above pixel (31, 17)", (n0 * (1.0 + 1e-6)).as_vec3()),
    ];
    let far_dirs = [
        ("in front", DVec3::new(1.0, 1.0, 1.0).normalize()),
        ("grazing", DVec3::new(1.0, 0.0, 1e-3).normalize()),
        ("behind", DVec3::new(0.3, 0.2, -1.0).normalize()),
    ];
    for (model, n) in [
        (Model::Lambert, 1.0f32),
        (Model::Phong, 10.0),
        (Model::Phong, 1e4),
        (Model::BlinnPhong, 10.0),
        (Model::BlinnPhong, 1e4),
    ] {
        for (ln, p) in near {
            cases.push((
                format!("{model} n={n} P {ln}"),
                lab(model, material(0.1, 0.6, 0.3, n), vec![point(p)]),
            ));
        }
        for (ln, d) in far_dirs {
            cases.push((
                format!("{model} n={n} P 1e12 {ln}"),
                lab(
                    model,
                    material(0.1, 0.6, 0.3, n),
                    vec![point((d * 1e12).as_vec3())],
                ),
            ));
        }
    }
    let (broad, narrow): (Vec<_>, Vec<_>) = cases
        .into_iter()
        .partition(|(_, s)| s.material.shininess <= 10.0);
    run_against_reference("point lights", &broad, true);
    run_against_reference("point lights", &narrow, false);
    // 10¹² away is a directional light to f32: |N|/|P| = 1e-12 is below its
    // resolution, so L = P/|P| at every point.
    for model in [Model::Phong, Model::BlinnPhong] {
        for (ln, d) in far_dirs {
            let m = material(0.1, 0.6, 0.3, 1e4);
            let far = render_mode(
                &lab(model, m, vec![point((d * 1e12).as_vec3())]),
                CENTRE_SIZE,
                PixelMode::Centre,
            );
            let l = (d * 1e12).as_vec3().normalize();
            let inf = render_mode(&lab(model, m, vec![dir(l)]), CENTRE_SIZE, PixelMode::Centre);
            let diff = far.max_abs_diff(&inf);
            assert!(
                diff <= 2e-3,
                "{model} P 1e12 {ln}: {diff:e} from the directional light"
            );
        }
    }
}

/// Colours near zero (products in f32's subnormal range, or below it) and at
/// their limits (10⁶ colours, 10⁷ coefficients: values near 10²⁰), alone and
/// mixed in one scene.
#[test]
fn grid_colours_near_zero_and_huge() {
    let base = |model| {
        lab(
            model,
            material(0.1, 0.6, 0.3, 50.0),
            vec![dir(Vec3::ONE), point(Vec3::new(-2.0, 1.0, 3.0))],
        )
    };
    let mut cases = Vec::new();
    for model in [Model::Phong, Model::BlinnPhong] {
        for k in [1e-30f32, 1e-20, 1e-12, 1e6] {
            let mut s = base(model);
            scale_colours(&mut s, k);
            cases.push((format!("{model} colours ×{k:e}"), s));
        }
        let mut huge = base(model);
        huge.material = Material {
            ka: 1e7,
            kd: 1e7,
            ks: 1e7,
            ..huge.material
        };
        scale_colours(&mut huge, 1e6);
        cases.push((format!("{model} colours 1e6, coefficients 1e7"), huge));
        let mut mixed = base(model);
        mixed.lights[0].set_color(Vec3::new(1e6, 1e-30, 1.0));
        mixed.lights[1].set_color(Vec3::new(1e-20, 1e6, 0.0));
        cases.push((format!("{model} lights 1e6 and 1e-30 in one"), mixed));
    }
    run_against_reference("colours", &cases, true);
}

// ---------------------------------------------------------------------------
// The grid: the toolbox (spots, ellipsoids, bumps, attenuation)
// ---------------------------------------------------------------------------

/// A spot light with a 0° half-angle lights nothing, whatever its falloff or
/// smooth edge: the image is the scene without it, bit for bit. At 180°
/// with no falloff and a hard edge it lights every direction but straight
/// back along its axis: the point light at its place, bit for bit. At 180°
/// with an n = 10⁷ falloff or a smooth edge it stays bounded.
#[test]
fn grid_spot_half_angles_zero_and_180() {
    let pos = Vec3::new(0.4, 0.9, 2.5);
    let axis = Vec3::new(-0.2, -0.4, -1.0).normalize();
    let spot_at = |position: Vec3, half: f32, exponent: f32, inner: Option<f32>| Light::Spot {
        position,
        direction: axis,
        half_angle_deg: half,
        exponent,
        inner_deg: inner,
        color: Vec3::new(1.0, 0.8, 0.6),
    };
    let spot = |half, exponent, inner| spot_at(pos, half, exponent, inner);
    let mut failures = Vec::new();
    for (plane, attenuation) in [(false, true), (true, false), (true, true)] {
        let base = Scene {
            material: material(0.1, 0.6, 0.3, 40.0),
            lights: vec![dir(Vec3::new(-1.0, 1.0, 1.0))],
            plane,
            attenuation,
            camera: Camera {
                extent: if plane { 2.5 } else { 1.1 },
                ..Camera::default()
            },
            ..Scene::default()
        };
        let with = |l: Light| {
            let mut s = base.clone();
            s.lights.push(l);
            s
        };
        let tag = format!("plane={plane} attenuation={attenuation}");
        for mode in [PixelMode::Centre, PixelMode::Aa] {
            let without = render_mode(&base, 24, mode);
            for (what, l) in [
                ("0°", spot(0.0, 0.0, None)),
                ("0° e=1e7", spot(0.0, 1e7, None)),
                ("0° inner 0°", spot(0.0, 0.0, Some(0.0))),
            ] {
                let film = render_mode(&with(l), 24, mode);
                if film != without {
                    failures.push(format!(
                        "spot {what} {tag} [{mode}]: differs from no spot by {:e}",
                        film.max_abs_diff(&without)
                    ));
                }
            }
            let as_point = render_mode(
                &with(point_coloured(pos, Vec3::new(1.0, 0.8, 0.6))),
                24,
                mode,
            );
            let wide = render_mode(&with(spot(180.0, 0.0, None)), 24, mode);
            if wide != as_point {
                failures.push(format!(
                    "spot 180° {tag} [{mode}]: differs from the point light by {:e}",
                    wide.max_abs_diff(&as_point)
                ));
            }
        }
        for (what, l) in [
            ("180° e=1e7", spot(180.0, 1e7, None)),
            ("180° inner 0°", spot(180.0, 0.0, Some(0.0))),
            ("180° inner 180°", spot(180.0, 3.0, Some(180.0))),
            ("180° inner 179.9999°", spot(180.0, 0.0, Some(179.9999))),
            ("1e-6° inner 0°", spot(1e-6, 0.0, Some(0.0))),
            ("on the surface, 180°", spot_at(Vec3::Z, 180.0, 2.0, None)),
        ] {
            bounded_both(&format!("spot {what} {tag}"), &with(l), &mut failures);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

fn point_coloured(p: Vec3, c: Vec3) -> Light {
    Light::Point {
        position: p,
        color: c,
    }
}

/// The exact ellipsoid seen by the orthographic lab camera with directional
/// lights, in f64: the ray through (x, y) meets x²/a² + y²/b² + z²/c² = 1 at
/// z = c·√(1 − x²/a² − y²/b²); the normal is (x/a², y/b², z/c²)
/// normalised (the normal matrix), or the position itself (the model
/// matrix applied to the sphere's normal u: s·u = p).
fn ellipsoid_normal_f64(x: f64, y: f64, s: DVec3, t: NormalTransform) -> Option<(DVec3, f64)> {
    let q = 1.0 - (x / s.x).powi(2) - (y / s.y).powi(2);
    if q < 0.0 {
        return None;
    }
    let p = DVec3::new(x, y, s.z * q.sqrt());
    let n = match t {
        NormalTransform::InverseTranspose => p / (s * s),
        NormalTransform::ModelMatrix => p,
    };
    Some((n.normalize(), q))
}

/// The toolbox's ellipsoid in centre mode against [`ellipsoid_normal_f64`]
/// shaded by the reference (directional lights only, V = +z): the bound of
/// [`light_error`] with the f32 normal's error 2e-7 (it is computed in f64
/// and rounded) in place of the lab sphere's, plus the normal's own
/// conditioning: the toolbox's f64 ray is off by up to
/// δp = 1e-15·(D + extent) (D, the camera's distance, 4·max(reach, 1) + 10:
/// f64 rounding along the ray, and cos 90° = 6e-17 in the camera's basis),
/// and the f64 normal changes by up to |n(p ± δp) − n(p)| for that (near a
/// 10⁻⁶ axis seen edge-on, or the tip of a 10⁶ axis seen end-on, by up to
/// 10⁻²: no f64 reference can pin such a normal down, so its bound is
/// loose there). Pixels within 1e-9 of the silhouette are left out.
fn ellipsoid_against_f64(name: &str, scene: &Scene, size: usize) -> Result<Seen, String> {
    scene
        .validate()
        .map_err(|e| format!("{name}: not a valid scene: {e}"))?;
    let film = render_mode(scene, size, PixelMode::Centre);
    check_bounded(name, scene, &film)?;
    let r = Reference::new(scene);
    let s = scene.object.scale64();
    let e = f64::from(scene.camera.extent);
    let reach = s.max_element();
    let dp = 1e-15 * (4.0 * reach.max(1.0) + 10.0 + e);
    let most = max_radiance(scene);
    let mut seen = Seen::default();
    let mut bad = Vec::new();
    for j in 0..size {
        for i in 0..size {
            let x = -e + 2.0 * e * (i as f64 + 0.5) / size as f64;
            let y = e - 2.0 * e * (j as f64 + 0.5) / size as f64;
            let q = 1.0 - (x / s.x).powi(2) - (y / s.y).powi(2);
            if q.abs() < 1e-9 {
                seen.skipped += 1;
                continue;
            }
            let t = scene.object.normals;
            let (want, bound) = match ellipsoid_normal_f64(x, y, s, t) {
                None => (scene.background.as_dvec3().to_array(), DVec3::splat(TAU)),
                Some((nrm, _)) => {
                    let moved = [(dp, 0.0), (-dp, 0.0), (0.0, dp), (0.0, -dp)]
                        .map(|(ex, ey)| ellipsoid_normal_f64(x + ex, y + ey, s, t));
                    let Some(conditioning) = moved
                        .iter()
                        .map(|m| m.map(|(n, _)| (n - nrm).length()))
                        .try_fold(0.0f64, |a, d| d.map(|d| a.max(d)))
                    else {
                        seen.skipped += 1;
                        continue;
                    };
                    let mut bound = most * 4e-7 + DVec3::splat(TAU);
                    let mut unsure = false;
                    for light in &scene.lights {
                        // The toolbox's normal is computed in f64 and
                        // rounded to f32 (≤ 1e-7); H is formed in f32.
                        let le = light_error(scene, light, nrm, 2e-7 + conditioning, true);
                        unsure |= le.gate_unsure;
                        bound += le.per_channel;
                    }
                    if unsure {
                        seen.skipped += 1;
                        continue;
                    }
                    (r.shade(nrm), bound)
                }
            };
            seen.compared += 1;
            let got = film.get(i, j);
            for c in 0..3 {
                let err = (f64::from(got[c]) - want[c]).abs();
                let err = if err.is_nan() { f64::INFINITY } else { err };
                let ratio = err / bound[c];
                if ratio > seen.worst_ratio {
                    seen.worst_ratio = ratio;
                    seen.worst = format!(
                        "({i}, {j}) ch {c}: f32 {:e}, f64 {:e}, |Δ| {err:.2e}, bound {:.2e}",
                        got[c], want[c], bound[c]
                    );
                }
                if ratio > 1.0 {
                    bad.push(format!(
                        "({i}, {j}) ch {c}: f32 {:e} vs f64 {:e}, |Δ| {err:.3e} > {:.3e}",
                        got[c], want[c], bound[c]
                    ));
                }
            }
        }
    }
    if bad.is_empty() {
        Ok(seen)
    } else {
        Err(format!(
            "{name}: {} values over the f32/f64 bound: {}",
            bad.len(),
            bad.iter().take(4).cloned().collect::<Vec<_>>().join("; ")
        ))
    }
}

/// Ellipsoids from 10⁻⁶ to 10⁶ on each axis, uniform and wildly
/// non-uniform, with either normal transform, framed so that they fill the
/// image (the camera's extent follows the largest x or y axis), against the
/// exact ellipsoid in f64.
#[test]
fn grid_ellipsoid_scales_from_1e6_down_to_1e_minus_6() {
    let scales = [
        Vec3::splat(1e-6),
        Vec3::splat(1e6),
        Vec3::new(1e-6, 1.0, 1.0),
        Vec3::new(1.0, 1e-6, 1.0),
        Vec3::new(1.0, 1.0, 1e-6),
        Vec3::new(1e6, 1.0, 1.0),
        Vec3::new(1.0, 1.0, 1e6),
        Vec3::new(1e6, 1e-6, 1.0),
        Vec3::new(1e-6, 1e6, 1e-6),
        Vec3::new(1e6, 1e6, 1e-6),
    ];
    let lights = vec![
        dir(Vec3::new(-1.0, 1.0, 1.0)),
        Light::directional(Vec3::new(1.0, -0.2, 0.3), Vec3::new(0.5, 0.8, 1.0)).expect("unit"),
    ];
    let mut failures = Vec::new();
    let mut lines = Vec::new();
    for s in scales {
        for normals in [
            NormalTransform::InverseTranspose,
            NormalTransform::ModelMatrix,
        ] {
            for model in [Model::Lambert, Model::BlinnPhong, Model::Phong] {
                let scene = Scene {
                    material: material(0.1, 0.6, 0.3, 30.0),
                    model,
                    lights: lights.clone(),
                    camera: Camera {
                        extent: 1.1 * s.x.max(s.y),
                        ..Camera::default()
                    },
                    object: Object {
                        scale: s,
                        normals,
                        ..Object::default()
                    },
                    ..Scene::default()
                };
                let name = format!("{model} scale {s} {}", normals.name());
                match ellipsoid_against_f64(&name, &scene, 33) {
                    Ok(seen) => lines.push(format!(
                        "{name}: worst {:.2} of its bound at {} ({} compared, {} skipped)",
                        seen.worst_ratio, seen.worst, seen.compared, seen.skipped
                    )),
                    Err(e) => failures.push(e),
                }
                let film = render_mode(&scene, 24, PixelMode::Aa);
                if let Err(e) = check_bounded(&format!("{name} [aa]"), &scene, &film) {
                    failures.push(e);
                }
            }
        }
    }
    for l in &lines {
        eprintln!("{l}");
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Bump strengths 0 (the plain sphere, bit for bit), 10⁻⁶, 1, 10⁶ and the
/// limit 10⁷ on every procedural height and on a mesh: the bumped normal
/// stays a unit vector, so every pixel stays within M.
#[test]
fn grid_bump_strength_up_to_its_limit() {
    use shadelab::render::MeshSpec;
    use shadelab::render::mesh::Shading;
    let mut failures = Vec::new();
    let base = Scene {
        material: material(0.1, 0.6, 0.9, 200.0),
        lights: vec![
            dir(Vec3::new(-1.0, 1.0, 1.0)),
            point_coloured(Vec3::new(1.5, 0.5, 1.5), Vec3::splat(2.0)),
        ],
        ..Scene::default()
    };
    for source in ["bumps", "ridges", "noise"] {
        for strength in [0.0f32, 1e-6, 1.0, 1e6, 1e7] {
            for mesh in [false, true] {
                let mut s = base.clone();
                s.object.bump = Some(BumpSpec {
                    source: source.into(),
                    strength,
                });
                if mesh {
                    s.object.mesh = Some(MeshSpec {
                        mesh: "uv:16".into(),
                        shading: Shading::Phong,
                        renormalize: true,
                    });
                }
                let name = format!(
                    "bump {source} × {strength:e}{}",
                    if mesh { " on uv:16" } else { "" }
                );
                bounded_both(&name, &s, &mut failures);
                if strength == 0.0 && !mesh {
                    // Strength 0 leaves N alone; the toolbox then is the lab
                    // view's plain sphere, shaded the same way.
                    let plain = base.clone();
                    let a = render_mode(&s, 24, PixelMode::Centre);
                    let b = render_mode(&plain, 24, PixelMode::Centre);
                    let d = a.max_abs_diff(&b);
                    if d > 2e-6 {
                        failures.push(format!("{name}: {d:e} from the plain sphere"));
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Attenuated point and spot lights 10⁻⁶ from the surface, exactly on it
/// (closer than the 10⁻⁶ floor: 1/d² would be ≈ 10²⁶ on the tiny ellipsoid,
/// infinite times the colours at their limits), and 10¹² away (1/d² ≈ 10⁻²⁴),
/// with colours and coefficients at their limits and near zero.
#[test]
fn grid_attenuated_lights_near_and_far() {
    let mut failures = Vec::new();
    let positions = [
        (
            "1e-6 above the pole",
            Vec3::new(0.0, 0.0, 1.000_001),
            Vec3::ONE,
        ),
        ("on the pole", Vec3::Z, Vec3::ONE),
        (
            "on a 1e-6 ellipsoid's pole",
            Vec3::new(0.0, 0.0, 1e-6),
            Vec3::splat(1e-6),
        ),
        (
            "1e-12 above a 1e-6 ellipsoid",
            Vec3::new(0.0, 0.0, 1.000_001e-6),
            Vec3::splat(1e-6),
        ),
        ("at the centre", Vec3::ZERO, Vec3::ONE),
        ("1e12 away", Vec3::new(5e11, 5e11, 7e11), Vec3::ONE),
        (
            "1e12 away on the axis",
            Vec3::new(0.0, 0.0, 1e12),
            Vec3::ONE,
        ),
    ];
    for (pn, p, scale) in positions {
        for spot in [false, true] {
            for (cn, colour, coefficient) in [
                ("unit", 1.0f32, 1.0f32),
                ("at their limits", 1e6, 1e7),
                ("near zero", 1e-30, 1e-30),
            ] {
                let light = if spot {
                    Light::Spot {
                        position: p,
                        direction: -p.try_normalize().unwrap_or(Vec3::Z),
                        half_angle_deg: 180.0,
                        exponent: 0.0,
                        inner_deg: None,
                        color: Vec3::splat(colour),
                    }
                } else {
                    point_coloured(p, Vec3::splat(colour))
                };
                let mut s = Scene {
                    material: material(coefficient, coefficient, coefficient, 20.0),
                    lights: vec![light],
                    attenuation: true,
                    camera: Camera {
                        extent: 1.1 * scale.x,
                        ..Camera::default()
                    },
                    object: Object {
                        scale,
                        ..Object::default()
                    },
                    ..Scene::default()
                };
                s.material.ambient_color = Vec3::splat(colour);
                s.material.diffuse_color = Vec3::splat(colour);
                s.material.specular_color = Vec3::splat(colour);
                s.ambient_light = Vec3::splat(colour);
                let name = format!(
                    "{} {pn}, colours and coefficients {cn}",
                    if spot { "spot" } else { "point" }
                );
                bounded_both(&name, &s, &mut failures);
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Every toolbox feature at once with colours at their limits and near
/// zero: the plane and its shadow, spots at both ends of their range,
/// attenuation, an ellipsoid, a bump map, the other normal transform,
/// perspective views of 10⁻³° and 179.9°, views straight down and up the y
/// axis, and BRDFs (whose values are finite and ≥ 0, with no M here).
#[test]
fn grid_toolbox_at_the_extremes() {
    let mut failures = Vec::new();
    let lights = |k: f32| {
        vec![
            Light::directional(Vec3::new(1e-7, 0.0, 1.0), Vec3::splat(k)).expect("unit"),
            Light::Spot {
                position: Vec3::new(0.0, 3.0, 0.0),
                direction: -Vec3::Y,
                half_angle_deg: 180.0,
                exponent: 1e7,
                inner_deg: Some(90.0),
                color: Vec3::splat(k),
            },
            Light::Spot {
                position: Vec3::new(2.0, 0.5, 2.0),
                direction: Vec3::new(-1.0, 0.0, -1.0).normalize(),
                half_angle_deg: 1e-6,
                exponent: 0.0,
                inner_deg: Some(0.0),
                color: Vec3::splat(k),
            },
            point_coloured(Vec3::new(-1.0, -0.999_999, 0.0), Vec3::splat(k)),
        ]
    };
    let cameras = [
        ("lab view", Camera::default()),
        (
            "fov 1e-3°",
            Camera {
                fov_deg: Some(1e-3),
                ..Camera::default()
            },
        ),
        (
            "fov 179.9°",
            Camera {
                fov_deg: Some(179.9),
                ..Camera::default()
            },
        ),
        (
            "down the y axis",
            Camera {
                view_az: 90.0,
                view_el: 0.0,
                extent: 3.0,
                ..Camera::default()
            },
        ),
        (
            "up the y axis",
            Camera {
                view_az: -90.0,
                view_el: 0.0,
                extent: 3.0,
                ..Camera::default()
            },
        ),
        (
            "extent 1e-6",
            Camera {
                extent: 1e-6,
                ..Camera::default()
            },
        ),
        (
            "extent 1e6",
            Camera {
                extent: 1e6,
                ..Camera::default()
            },
        ),
    ];
    for (cn, camera) in cameras {
        for (kn, k) in [("1e6", 1e6f32), ("1e-30", 1e-30)] {
            for brdf in [
                None,
                Some(Brdf::CookTorrance {
                    alpha: 1e-4,
                    f0: 1.0,
                }),
                Some(Brdf::BlinnPhongNormalized {
                    kd: 1.0,
                    ks: 1.0,
                    shininess: 1e7,
                }),
            ] {
                let mut s = Scene {
                    material: material(1e7, 1e7, 1e7, 1e7),
                    lights: lights(k),
                    camera,
                    plane: true,
                    attenuation: true,
                    brdf,
                    object: Object {
                        scale: Vec3::new(1.0, 0.5, 1e-6),
                        normals: NormalTransform::ModelMatrix,
                        bump: Some(BumpSpec {
                            source: "noise".into(),
                            strength: 1e7,
                        }),
                        ..Object::default()
                    },
                    ..Scene::default()
                };
                s.material.ambient_color = Vec3::splat(k);
                s.material.diffuse_color = Vec3::splat(k);
                s.material.specular_color = Vec3::splat(k);
                s.ambient_light = Vec3::splat(k);
                s.background = Vec3::splat(k);
                let b = brdf.map_or("lecture", |b| b.name());
                bounded_both(&format!("{cn}, colours {kn}, {b}"), &s, &mut failures);
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

// ---------------------------------------------------------------------------
// Properties
// ---------------------------------------------------------------------------

/// Fixed seeds: a failure prints the shrunk input, which reproduces it.
fn prop_config(cases: u32, seed: u64) -> PropConfig {
    PropConfig {
        cases,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(seed),
        ..PropConfig::default()
    }
}

fn run_prop<S: Strategy>(
    cases: u32,
    seed: u64,
    strategy: S,
    test: impl Fn(S::Value) -> Result<(), TestCaseError>,
) {
    let mut runner = TestRunner::new(prop_config(cases, seed));
    if let Err(e) = runner.run(&strategy, test) {
        panic!("{e} (seed {seed:#x})");
    }
}

fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f32> {
    (lo.log10()..=hi.log10()).prop_map(|e| 10f64.powf(e) as f32)
}

fn unit_sphere() -> impl Strategy<Value = DVec3> {
    (-1.0f64..=1.0, 0.0..std::f64::consts::TAU).prop_map(|(z, phi)| {
        let r = (1.0 - z * z).max(0.0).sqrt();
        DVec3::new(r * phi.cos(), r * phi.sin(), z)
    })
}

/// Light directions: anywhere, within 1e-7 of ±V, and within 1e-6 of the
/// image plane (every terminator through the middle of the disk).
fn extreme_direction() -> impl Strategy<Value = Vec3> {
    prop_oneof![
        2 => unit_sphere().prop_map(|d| d.as_vec3()),
        1 => (prop::bool::ANY, -1e-7f32..=1e-7, -1e-7f32..=1e-7)
            .prop_map(|(up, x, y)| Vec3::new(x, y, if up { 1.0 } else { -1.0 })),
        1 => (-1e-6f64..=1e-6, 0.0..std::f64::consts::TAU)
            .prop_map(|(z, phi)| DVec3::new(phi.cos(), phi.sin(), z).as_vec3()),
    ]
}

/// Colours in [0, 1] times a common factor from 10⁻³⁰ to 10⁶.
fn unit_colour() -> impl Strategy<Value = Vec3> {
    (0.0f32..=1.0, 0.0f32..=1.0, 0.0f32..=1.0).prop_map(|(r, g, b)| Vec3::new(r, g, b))
}

fn coefficient() -> impl Strategy<Value = f32> {
    prop_oneof![1 => Just(0.0f32), 1 => Just(1e7f32), 4 => log_uniform(1e-6, 1e7)]
}

fn shininess() -> impl Strategy<Value = f32> {
    prop_oneof![1 => Just(0.0f32), 1 => Just(1e7f32), 4 => log_uniform(1e-3, 1e7)]
}

/// Directional lights and point lights from 1e-6 above the surface to 10¹²
/// away (the lab renderer: no spots).
fn lab_light() -> impl Strategy<Value = Light> {
    prop_oneof![
        2 => (extreme_direction(), unit_colour()).prop_map(|(d, c)| {
            Light::directional(d, c).expect("non-zero")
        }),
        1 => (unit_sphere(), log_uniform(1e-6, 1e12), unit_colour()).prop_map(|(d, h, c)| {
            point_coloured((d * (1.0 + f64::from(h))).as_vec3(), c)
        }),
    ]
}

fn model() -> impl Strategy<Value = Model> {
    prop_oneof![
        Just(Model::Lambert),
        Just(Model::Phong),
        Just(Model::BlinnPhong)
    ]
}

fn lab_scene() -> impl Strategy<Value = Scene> {
    (
        (coefficient(), coefficient(), coefficient(), shininess()),
        (
            unit_colour(),
            unit_colour(),
            unit_colour(),
            unit_colour(),
            unit_colour(),
        ),
        model(),
        prop::collection::vec(lab_light(), 1..=3),
        log_uniform(1e-30, 1e6),
    )
        .prop_map(
            |((ka, kd, ks, n), (ac, dc, sc, ia, bg), model, lights, k)| {
                let mut s = lab(
                    model,
                    Material {
                        ka,
                        kd,
                        ks,
                        shininess: n,
                        ambient_color: ac,
                        diffuse_color: dc,
                        specular_color: sc,
                    },
                    lights,
                );
                s.ambient_light = ia;
                s.background = bg;
                scale_colours(&mut s, k);
                s
            },
        )
}

/// The lab sphere over the whole accepted range (colours 10⁻³⁰ to 10⁶,
/// coefficients to 10⁷, shininess 0 to 10⁷, lights near ±V, grazing, close
/// and far), centre mode, against f64 within [`centre_bound`]; every pixel
/// within M.
#[test]
fn prop_lab_sphere_f32_matches_f64_over_the_accepted_range() {
    run_prop(64, 0x57_2e55, lab_scene(), |scene| {
        prop_assert!(scene.validate().is_ok(), "{:?}", scene.validate());
        let r = centre_against_reference("property", &scene, 16);
        prop_assert!(r.is_ok(), "{} in {scene:?}", r.err().unwrap_or_default());
        Ok(())
    });
}

/// Toolbox lights: directional, point and spot, spots with half-angles and
/// inner angles over their whole range (their ends included) and falloffs
/// to 10⁷, positioned from on the surface to 10¹² away.
fn light_position() -> impl Strategy<Value = Vec3> {
    (
        unit_sphere(),
        prop_oneof![Just(0.0f32), log_uniform(1e-6, 1e12)],
    )
        .prop_map(|(d, h)| (d * (1.0 + f64::from(h))).as_vec3())
}

fn toolbox_light() -> impl Strategy<Value = Light> {
    let angle = prop_oneof![Just(0.0f32), Just(180.0f32), 0.0f32..=180.0];
    prop_oneof![
        (extreme_direction(), unit_colour())
            .prop_map(|(d, c)| Light::directional(d, c).expect("non-zero")),
        (light_position(), unit_colour()).prop_map(|(p, c)| point_coloured(p, c)),
        (
            light_position(),
            unit_sphere(),
            angle,
            prop_oneof![Just(0.0f32), Just(1e7f32), log_uniform(1e-3, 1e7)],
            proptest::option::of(0.0f32..=1.0),
            unit_colour(),
        )
            .prop_map(|(p, d, half, exponent, inner, c)| Light::Spot {
                position: p,
                direction: d.as_vec3().normalize(),
                half_angle_deg: half,
                exponent,
                inner_deg: inner.map(|t| t * half),
                color: c,
            }),
    ]
}

fn scale_factor() -> impl Strategy<Value = f32> {
    prop_oneof![
        Just(1e-6f32),
        Just(1e6f32),
        Just(1.0f32),
        log_uniform(1e-6, 1e6)
    ]
}

/// A toolbox scene over the accepted ranges, colours in [0, 1] before `k`.
fn toolbox_scene() -> impl Strategy<Value = (Scene, f32)> {
    (
        (
            coefficient(),
            coefficient(),
            coefficient(),
            shininess(),
            model(),
        ),
        (
            unit_colour(),
            unit_colour(),
            unit_colour(),
            unit_colour(),
            unit_colour(),
        ),
        prop::collection::vec(toolbox_light(), 1..=3),
        (
            scale_factor(),
            scale_factor(),
            scale_factor(),
            prop::bool::ANY,
        ),
        proptest::option::of((
            prop_oneof![Just("bumps"), Just("ridges"), Just("noise")],
            prop_oneof![Just(0.0f32), Just(1e7f32), log_uniform(1e-6, 1e7)],
        )),
        (
            prop::bool::ANY,
            prop::bool::ANY,
            -180.0f32..=180.0,
            -90.0f32..=90.0,
        ),
        log_uniform(1e-30, 1e6),
    )
        .prop_map(
            |(
                (ka, kd, ks, n, model),
                (ac, dc, sc, ia, bg),
                lights,
                (sx, sy, sz, wrong),
                bump,
                (plane, attenuation, az, el),
                k,
            )| {
                let scale = Vec3::new(sx, sy, sz);
                let scene = Scene {
                    material: Material {
                        ka,
                        kd,
                        ks,
                        shininess: n,
                        ambient_color: ac,
                        diffuse_color: dc,
                        specular_color: sc,
                    },
                    model,
                    lights,
                    ambient_light: ia,
                    background: bg,
                    camera: Camera {
                        view_az: az,
                        view_el: el,
                        extent: 1.1 * scale.max_element().max(if plane { 2.3 } else { 0.0 }),
                        ..Camera::default()
                    },
                    object: Object {
                        scale,
                        normals: if wrong {
                            NormalTransform::ModelMatrix
                        } else {
                            NormalTransform::InverseTranspose
                        },
                        bump: bump.map(|(source, strength)| BumpSpec {
                            source: source.into(),
                            strength,
                        }),
                        ..Object::default()
                    },
                    plane,
                    attenuation,
                    ..Scene::default()
                };
                (scene, k)
            },
        )
}

/// Every toolbox pixel finite, ≥ 0 and ≤ M, in both modes, over the whole
/// accepted range.
#[test]
fn prop_toolbox_pixels_stay_within_the_physical_maximum() {
    run_prop(64, 0xb0_0d5, toolbox_scene(), |(mut scene, k)| {
        scale_colours(&mut scene, k);
        prop_assert!(scene.validate().is_ok(), "{:?}", scene.validate());
        for (mode, w, h) in [(PixelMode::Centre, 12, 10), (PixelMode::Aa, 8, 6)] {
            let film = render(&scene, &RenderSettings::new(w, h).with_pixel(mode));
            let r = check_bounded(&format!("[{mode}]"), &scene, &film);
            prop_assert!(r.is_ok(), "{} in {scene:?}", r.err().unwrap_or_default());
        }
        Ok(())
    });
}

/// Radiance is linear in the light: every light, the ambient light and the
/// background times 2ᵏ (exact in f32) gives the toolbox's centre image times
/// 2ᵏ, to 2 ulp and f32's subnormal resolution, for k from −40 to 19 (the
/// colours then span 10⁻¹² to 5·10⁵). Attenuation, cones, shadows and bumps
/// are all multiplicative, so any failure is a rounding that depends on the
/// scale: an overflow, an underflow or a threshold in absolute units.
#[test]
fn prop_toolbox_is_linear_in_the_light() {
    run_prop(
        48,
        0x11_4ea2,
        (toolbox_scene(), -40i32..=19),
        |((mut scene, _), k)| {
            // Attenuation on keeps every scene on the toolbox renderer (the lab
            // renderer drops specular below an absolute level, not a relative one).
            scene.attenuation = true;
            let f = 2f32.powi(k);
            let mut scaled = scene.clone();
            for l in &mut scaled.lights {
                let c = l.color();
                l.set_color(c * f);
            }
            scaled.ambient_light *= f;
            scaled.background *= f;
            prop_assert!(scaled.validate().is_ok(), "{:?}", scaled.validate());
            let settings = RenderSettings::new(12, 10).with_pixel(PixelMode::Centre);
            let a = render(&scaled, &settings);
            let b = render(&scene, &settings);
            for (pa, pb) in a.pixels().iter().zip(b.pixels()) {
                for c in 0..3 {
                    let want = f64::from(pb[c]) * f64::from(f);
                    let err = (f64::from(pa[c]) - want).abs();
                    prop_assert!(
                        err <= 2.5e-7 * want.abs() + 1e-43,
                        "×2^{k}: {} vs {want:e} (unscaled {}) in {scene:?}",
                        pa[c],
                        pb[c]
                    );
                }
            }
            Ok(())
        },
    );
}

/// Ellipsoids with every axis from 10⁻⁶ to 10⁶, either normal transform,
/// directional lights anywhere (near ±V and grazing included), against the
/// exact ellipsoid in f64.
#[test]
fn prop_ellipsoids_in_f32_match_f64() {
    let strategy = (
        (
            scale_factor(),
            scale_factor(),
            scale_factor(),
            prop::bool::ANY,
        ),
        prop::collection::vec((extreme_direction(), unit_colour()), 1..=3),
        (
            coefficient(),
            coefficient(),
            coefficient(),
            shininess(),
            model(),
        ),
        log_uniform(1e-30, 1e6),
    );
    run_prop(
        48,
        0xe1_1105,
        strategy,
        |((sx, sy, sz, wrong), lights, (ka, kd, ks, n, model), k)| {
            let scale = Vec3::new(sx, sy, sz);
            let mut scene = Scene {
                material: Material {
                    ka,
                    kd,
                    ks,
                    shininess: n,
                    ..Material::default()
                },
                model,
                lights: lights
                    .into_iter()
                    .map(|(d, c)| Light::directional(d, c).expect("non-zero"))
                    .collect(),
                camera: Camera {
                    extent: 1.1 * sx.max(sy),
                    ..Camera::default()
                },
                object: Object {
                    scale,
                    normals: if wrong {
                        NormalTransform::ModelMatrix
                    } else {
                        NormalTransform::InverseTranspose
                    },
                    ..Object::default()
                },
                ..Scene::default()
            };
            scale_colours(&mut scene, k);
            let r = ellipsoid_against_f64("property", &scene, 17);
            prop_assert!(r.is_ok(), "{} in {scene:?}", r.err().unwrap_or_default());
            Ok(())
        },
    );
}

// ---------------------------------------------------------------------------
// The edge: the command line and lesson files
// ---------------------------------------------------------------------------

struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

fn run_in(dir: &Path, args: &[&str]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_shadelab"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs");
    Run {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("a temp dir")
}

/// Values just past the ends of every extreme parameter's range, and
/// NaN/inf where a number is read: `shadelab render` must refuse each with
/// exit code 2 and one line `error: --flag: …` naming the flag, print
/// nothing on stdout, write no file and never panic. (tests/cli.rs covers
/// the everyday mistakes: NaN coefficients, 181°, a zero scale, …)
#[test]
fn edge_the_command_line_refuses_values_beyond_every_limit() {
    let spot = |s: &str| format!("spot:0,0,3:0,0,-1:{s}");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec!["--light".into(), spot("-0.001")], "--light"),
        (vec!["--light".into(), spot("nan")], "--light"),
        (vec!["--light".into(), spot("inf")], "--light"),
        (vec!["--light".into(), spot("180.0001")], "--light"),
        (vec!["--light".into(), spot("20:2e7")], "--light"),
        (vec!["--light".into(), spot("20:nan")], "--light"),
        (vec!["--light".into(), spot("20:0:nan")], "--light"),
        (vec!["--light".into(), spot("180:0:180.01")], "--light"),
        (
            vec!["--light".into(), "spot:1e13,0,0:0,0,-1:20".into()],
            "--light",
        ),
        (vec!["--light".into(), "point:0,-2e12,0".into()], "--light"),
        (vec!["--light".into(), "point:0,0,inf".into()], "--light"),
        (
            vec!["--light".into(), "dir:0,0,1@2e6,0,0".into()],
            "--light",
        ),
        (vec!["--scale".into(), "1e-7,1,1".into()], "--scale"),
        (vec!["--scale".into(), "1,1,1.1e6".into()], "--scale"),
        (vec!["--scale".into(), "nan,1,1".into()], "--scale"),
        (vec!["--scale".into(), "1,inf,1".into()], "--scale"),
        (vec!["--scale".into(), "-1,1,1".into()], "--scale"),
        (vec!["--scale".into(), "0,0,0".into()], "--scale"),
        (
            vec![
                "--bump".into(),
                "bumps".into(),
                "--bump-strength".into(),
                "nan".into(),
            ],
            "--bump-strength",
        ),
        (
            vec![
                "--bump".into(),
                "bumps".into(),
                "--bump-strength".into(),
                "inf".into(),
            ],
            "--bump-strength",
        ),
        (
            vec![
                "--bump".into(),
                "bumps".into(),
                "--bump-strength".into(),
                "1.1e7".into(),
            ],
            "--bump-strength",
        ),
        (
            vec!["--shininess".into(), "1.0000001e7".into()],
            "--shininess",
        ),
        (vec!["--shininess".into(), "inf".into()], "--shininess"),
        (vec!["--ka".into(), "1.1e7".into()], "--ka"),
        (vec!["--kd".into(), "1e30".into()], "--kd"),
        (
            vec!["--light-color".into(), "1,1,2e6".into()],
            "--light-color",
        ),
        (
            vec!["--diffuse-color".into(), "1e7,0,0".into()],
            "--diffuse-color",
        ),
        (vec!["--ambient".into(), "0,3e38,0".into()], "--ambient"),
        (
            vec!["--background".into(), "1e6,1e6,1.5e6".into()],
            "--background",
        ),
        (vec!["--perspective".into(), "nan".into()], "--perspective"),
        (vec!["--perspective".into(), "-30".into()], "--perspective"),
        (vec!["--extent".into(), "0".into()], "--extent"),
        (vec!["--extent".into(), "inf".into()], "--extent"),
        (vec!["--view".into(), "0,inf".into()], "--view"),
    ];
    let mut failures = Vec::new();
    for (args, flag) in &cases {
        let dir = tempdir();
        let mut argv: Vec<&str> = vec!["render"];
        argv.extend(args.iter().map(String::as_str));
        argv.extend(["--size", "8", "--out", "x.pfm"]);
        let r = run_in(dir.path(), &argv);
        let line = r.stderr.strip_suffix('\n').unwrap_or(&r.stderr);
        let left = std::fs::read_dir(dir.path()).map_or(0, |d| d.count());
        let ok = r.code == Some(2)
            && !line.contains('\n')
            && line.starts_with(&format!("error: {flag}: "))
            && !r.stderr.contains("panicked")
            && r.stdout.is_empty()
            && left == 0;
        if ok {
            eprintln!("{args:?}: {line}");
        } else {
            failures.push(format!(
                "{args:?}: expected exit 2 and one line 'error: {flag}: …', no output and no file; \
                 got exit {:?}, {left} files, stdout {:?}, stderr {:?}",
                r.code, r.stdout, r.stderr
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The ends of every range are accepted, and what they render is finite
/// and ≥ 0 (read back from the PFM the command line wrote).
#[test]
fn edge_the_command_line_accepts_the_ends_of_every_range() {
    let cases: [&[&str]; 9] = [
        &["--shininess", "1e7", "--model", "phong"],
        &[
            "--shininess",
            "0",
            "--ks",
            "1e7",
            "--kd",
            "1e7",
            "--ka",
            "1e7",
        ],
        &["--scale", "1e-6,1e6,1", "--normals", "model-matrix"],
        &[
            "--light",
            "spot:0,0,3:0,0,-1:0",
            "--light",
            "spot:0,0,3:0,0,-1:180:1e7:180",
        ],
        &["--bump", "noise", "--bump-strength", "1e7"],
        &["--light", "point:1e12,-1e12,1e12", "--attenuation"],
        &[
            "--light",
            "point:0,0,1",
            "--attenuation",
            "--light-color",
            "1e6,1e6,1e6",
            "--kd",
            "1e7",
        ],
        &[
            "--ambient",
            "1e6,0,1e-30",
            "--background",
            "0,1e6,0",
            "--ambient-color",
            "1e6,1e6,1e6",
        ],
        &["--perspective", "179.99", "--view", "90,0", "--plane"],
    ];
    let mut failures = Vec::new();
    for args in cases {
        let dir = tempdir();
        let mut argv = vec!["render"];
        argv.extend_from_slice(args);
        argv.extend(["--size", "12", "--out", "x.pfm"]);
        let r = run_in(dir.path(), &argv);
        if r.code != Some(0) {
            failures.push(format!("{args:?}: refused: {}", r.stderr.trim()));
            continue;
        }
        let bytes = std::fs::read(dir.path().join("x.pfm")).expect("the PFM was written");
        let film = Film::from_pfm(&bytes).expect("a valid PFM");
        let bad = film
            .pixels()
            .iter()
            .flatten()
            .filter(|v| !(v.is_finite() && **v >= 0.0))
            .count();
        if bad > 0 {
            failures.push(format!("{args:?}: {bad} values not finite or negative"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A lesson whose one scene is `scene: (<scene>)`, on line 7.
fn lesson_with_scene(scene: &str) -> String {
    format!(
        "// A scene with one value out of range.\n(\n  format_version: 1,\n  id: \"extreme\",\n  \
         title: \"T\",\n  summary: \"S\",\n  steps: [Scene(scene: ({scene}))],\n)\n"
    )
}

/// Where `shadelab check` must report a value: line 7, at the value's
/// first character (a triple's opening parenthesis).
const SCENE_LINE: usize = 7;
const SCENE_COLUMN_BEFORE: usize = "  steps: [Scene(scene: (".len();

/// Each value beyond its range in a lesson file fails `shadelab check` with
/// `file:line:column: field: expected …, got …`, the column the value's own;
/// the lesson is never rendered.
#[test]
fn edge_lesson_values_beyond_their_range_fail_check_at_their_place() {
    let spot = |field: &str| {
        format!(
            "lights: [Spot(position: (0.0, 0.0, 3.0), direction: (0.0, 0.0, -1.0), color: (1.0, 1.0, 1.0), {field}: "
        )
    };
    // (text before the value, the value, text after it, the message's start)
    let cases: Vec<(String, &str, &str, &str)> = vec![
        (
            spot("half_angle_deg"),
            "200.0",
            ")]",
            "half_angle_deg: expected degrees from 0 to 180",
        ),
        (
            spot("half_angle_deg"),
            "NaN",
            ")]",
            "half_angle_deg: expected degrees from 0 to 180, got NaN",
        ),
        (
            spot("half_angle_deg"),
            "-0.5",
            ")]",
            "half_angle_deg: expected",
        ),
        (
            format!("{}20.0, exponent: ", spot("half_angle_deg")),
            "2e7",
            ")]",
            "exponent: expected a finite number from 0 to 1e7",
        ),
        (
            format!("{}20.0, inner_deg: ", spot("half_angle_deg")),
            "inf",
            ")]",
            "inner_deg: expected degrees from 0 to 180",
        ),
        (
            "lights: [Point(color: (1.0, 1.0, 1.0), position: ".into(),
            "(1e13, 0.0, 0.0)",
            ")]",
            "position: expected a position (x, y, z)",
        ),
        (
            "lights: [Point(position: (0.0, 0.0, 2.0), color: ".into(),
            "(2e6, 1.0, 1.0)",
            ")]",
            "color: expected a colour (r, g, b)",
        ),
        (
            "lights: [Directional(direction: ".into(),
            "(NaN, 0.0, 1.0)",
            ", color: (1.0, 1.0, 1.0))]",
            "direction: expected three finite numbers",
        ),
        (
            "object: (scale: ".into(),
            "(0.0, 1.0, 1.0)",
            ")",
            "scale: expected three factors",
        ),
        (
            "object: (scale: ".into(),
            "(1.0, 1e7, 1.0)",
            ")",
            "scale: expected three factors",
        ),
        (
            "object: (bump: (source: \"bumps\", strength: ".into(),
            "inf",
            "))",
            "strength: expected a finite number from 0 to 1e7, got inf",
        ),
        (
            "object: (bump: (source: \"bumps\", strength: ".into(),
            "NaN",
            "))",
            "strength: expected",
        ),
        (
            "object: (bump: (source: \"bumps\", strength: ".into(),
            "1.5e7",
            "))",
            "strength: expected",
        ),
        (
            "material: (kd: 0.5, shininess: ".into(),
            "1e8",
            ")",
            "shininess: expected a finite number from 0 to 1e7",
        ),
        (
            "material: (ka: ".into(),
            "-0.1",
            ")",
            "ka: expected a finite number from 0 to 1e7, got -0.1",
        ),
        ("material: (ks: ".into(), "NaN", ")", "ks: expected"),
        (
            "material: (diffuse_color: ".into(),
            "(1.0, -1.0, 0.0)",
            ")",
            "diffuse_color: expected a colour",
        ),
        (
            "ambient_light: ".into(),
            "(inf, 1.0, 1.0)",
            "",
            "ambient_light: expected a colour",
        ),
        (
            "background: ".into(),
            "(0.0, 0.0, 1e7)",
            "",
            "background: expected a colour",
        ),
        (
            "camera: (fov_deg: ".into(),
            "180.0",
            ")",
            "fov_deg: expected degrees greater than 0 and less than 180",
        ),
        (
            "camera: (extent: ".into(),
            "0.0",
            ")",
            "extent: expected a finite number > 0",
        ),
        (
            "camera: (view_el: ".into(),
            "inf",
            ")",
            "view_el: expected a finite angle",
        ),
    ];
    let dir = tempdir();
    let mut failures = Vec::new();
    for (k, (before, value, after, says)) in cases.iter().enumerate() {
        let file = format!("bad_{k}.ron");
        let text = lesson_with_scene(&format!("{before}{value}{after}"));
        std::fs::write(dir.path().join(&file), &text).expect("written");
        let column = SCENE_COLUMN_BEFORE + before.chars().count() + 1;
        let place = format!("{file}:{SCENE_LINE}:{column}: {says}");
        let r = run_in(dir.path(), &["check", &file]);
        if r.code == Some(1) && r.stdout.contains(&place) && !r.stdout.contains("panicked") {
            eprintln!("{value}: {}", r.stdout.lines().nth(1).unwrap_or("").trim());
        } else {
            failures.push(format!(
                "{value} ({says}): expected exit 1 and '{place}'; got exit {:?}:\n{}{}",
                r.code, r.stdout, r.stderr
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A value that is in range alone but not with its neighbours (an inner
/// half-angle beyond the cone's), and a slider whose range leaves the
/// value's (a shininess slider to 10⁸, a scale slider from 0, a spot angle
/// slider to 360°, a ka slider from −1): `shadelab check` names the lesson,
/// the step and what is wrong, and the scene never reaches a slider's end.
#[test]
fn edge_lesson_sliders_and_combinations_cannot_leave_the_range() {
    let spot = "lights: [Spot(position: (0.0, 0.0, 3.0), direction: (0.0, 0.0, -1.0), half_angle_deg: 20.0, inner_deg: 30.0, color: (1.0, 1.0, 1.0))]";
    let slider = |scene: &str, param: &str, min: &str, max: &str| {
        format!(
            "(\n  format_version: 1,\n  id: \"extreme\",\n  title: \"T\",\n  summary: \"S\",\n  steps: [Scene(\n    scene: ({scene}),\n    params: [(param: {param}, min: {min}, max: {max}, step: 0.5)],\n  )],\n)\n"
        )
    };
    let cases = [
        (
            lesson_with_scene(spot),
            "spot inner half-angle must be in 0 ..= 20 degrees, got 30",
        ),
        (
            slider("material: (shininess: 10.0)", "Shininess", "1.0", "1e8"),
            "param shininess: the slider reaches 100000000, outside the value's range: shininess must be in [0, 1e7]",
        ),
        (
            slider("object: (scale: (1.0, 1.0, 1.0))", "ScaleY", "0.0", "2.0"),
            "param scale_y: the slider reaches 0, outside the value's range: scale factors must be",
        ),
        (
            slider(
                "lights: [Spot(position: (0.0, 0.0, 3.0), direction: (0.0, 0.0, -1.0), half_angle_deg: 20.0, color: (1.0, 1.0, 1.0))]",
                "SpotAngle",
                "0.0",
                "360.0",
            ),
            "param spot_angle: the slider reaches 360, outside the value's range: light 1: spot half-angle must be in 0 ..= 180 degrees",
        ),
        (
            slider("material: (ka: 0.1)", "Ka", "-1.0", "1.0"),
            "param ka: the slider reaches -1, outside the value's range: ka must be",
        ),
        (
            slider(
                "object: (bump: (source: \"bumps\", strength: 0.1))",
                "BumpStrength",
                "0.0",
                "1e9",
            ),
            "param bump_strength: the slider reaches 1000000000, outside the value's range: bump strength must be",
        ),
    ];
    let dir = tempdir();
    let mut failures = Vec::new();
    for (k, (text, says)) in cases.iter().enumerate() {
        let file = format!("combo_{k}.ron");
        std::fs::write(dir.path().join(&file), text).expect("written");
        let r = run_in(dir.path(), &["check", &file]);
        let place = format!("{file}: lesson 'extreme', step 0: ");
        let line = r.stdout.lines().find(|l| l.contains(&place)).unwrap_or("");
        if r.code == Some(1) && line.contains(says) {
            eprintln!("{}", line.trim());
        } else {
            failures.push(format!(
                "case {k}: expected exit 1 and '{place}…{says}'; got exit {:?}:\n{}{}",
                r.code, r.stdout, r.stderr
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The ends of every range, in a lesson: `shadelab check` reads it, checks
/// it and renders every scene (so every value reaches the renderer), and
/// passes it. Directions of 10⁻⁴⁰ and 3·10³⁸ are normalised without under-
/// or overflow.
#[test]
fn edge_a_lesson_at_the_ends_of_every_range_passes_check() {
    let scenes = [
        "material: (ka: 1e7, kd: 1e7, ks: 1e7, shininess: 1e7, ambient_color: (1e6, 1e6, 1e6), diffuse_color: (1e6, 0.0, 1e-30), specular_color: (0.0, 1e6, 1e6)), ambient_light: (1e6, 1e6, 1e6), background: (1e6, 0.0, 0.0), lights: [Point(position: (1e12, -1e12, 1e12), color: (1e6, 1e6, 1e6))]",
        "lights: [Directional(direction: (1e-40, 0.0, 1e-40), color: (1.0, 1.0, 1.0)), Directional(direction: (3e38, 3e38, 0.0), color: (1.0, 1.0, 1.0))]",
        "lights: [Spot(position: (0.0, 0.0, 3.0), direction: (0.0, 0.0, -1.0), half_angle_deg: 0.0, inner_deg: 0.0, color: (1.0, 1.0, 1.0)), Spot(position: (0.0, 0.0, 1.0), direction: (0.0, 0.0, -1.0), half_angle_deg: 180.0, exponent: 1e7, inner_deg: 180.0, color: (1e6, 1e6, 1e6))], attenuation: true, material: (kd: 1e7)",
        "object: (scale: (1e-6, 1e6, 1.0), normals: ModelMatrix, bump: (source: \"noise\", strength: 1e7)), camera: (fov_deg: 179.99, extent: 1e-6)",
        "object: (scale: (1e6, 1e6, 1e6)), camera: (extent: 1e6, view_az: 90.0, view_el: 0.0), plane: true",
    ];
    let steps: Vec<String> = scenes
        .iter()
        .map(|s| format!("Scene(scene: ({s}))"))
        .collect();
    let text = format!(
        "(\n  format_version: 1,\n  id: \"ends\",\n  title: \"T\",\n  summary: \"S\",\n  steps: [\n    {},\n  ],\n)\n",
        steps.join(",\n    ")
    );
    let dir = tempdir();
    std::fs::write(dir.path().join("ends.ron"), &text).expect("written");
    let r = run_in(dir.path(), &["check", "ends.ron"]);
    assert_eq!(r.code, Some(0), "{}{}\n{text}", r.stdout, r.stderr);
    assert!(r.stdout.starts_with("ok   ends"), "{}", r.stdout);
}

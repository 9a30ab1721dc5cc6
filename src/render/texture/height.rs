//! Height maps and Blinn's bump mapping.
//!
//! A height map h ≥ 0 displaces the surface along its normal,
//! p'(p) = p + s·h(p)·N, with bump strength s in world units per unit of h.
//! Blinn's approximation keeps p where it is and only tilts the normal by
//! the height's surface gradient:
//!
//! N' = normalize(N − s·(∂h/∂t₁·t₁ + ∂h/∂t₂·t₂)) = normalize(N − s·∇ₛh),
//!
//! t₁, t₂ any orthonormal tangent pair at p, ∂h/∂tᵢ derivatives per unit of
//! arc length (world units). It drops the terms of order s·h·curvature
//! (exactly: N' ∝ N − s/(1 + s·h)·∇ₛh on the unit sphere), negligible for
//! the small displacements bump maps stand for. Blinn, "Simulation of
//! wrinkled surfaces", SIGGRAPH 1978.
//!
//! **Pole-safe derivatives.** Differentiating h in (u, v) fails at the
//! poles: ∂h/∂t₁ = (∂h/∂u)/(2π·cos λ) divides by zero there, and the UV frame
//! spins around the pole. So no height is ever differentiated in (u, v):
//! * procedural heights (bumps, ridges, noise) are *solid* textures, smooth
//!   functions h(q) of the 3-D point q with an analytic gradient ∇h; the
//!   surface gradient is ∇ₛh = ∇h − (∇h·N)N, smooth everywhere on the
//!   sphere, poles included — no tangent frame is needed at all;
//! * image heights live in (u, v) and are differentiated by central
//!   differences *along the surface*: h is read at the two points one arc
//!   step δ either side of p along t₁ and along t₂ of
//!   [`sphere_tangent_frame`] (δ = max(π/H, 2π/W), about one texel at the
//!   equator). That needs only h's values, never 1/cos λ, and is finite at
//!   the poles, where it uses the u = 0 meridian's frame.
//!
//! The flat patch of the PTM lesson is the square x, y ∈ [−1, 1] of the plane
//! z = 0 with N = +z: procedural heights are read at (x, y, 0), images with
//! u = (x + 1)/2, v = (y + 1)/2.

use super::{
    DEFAULT_ASSETS_DIR, TextureError, bilinear_taps, check_size, open_image, resolve_asset,
    shading_frame, sphere_tangent_frame, sphere_uv,
};
use glam::{DVec3, Vec2, Vec3};
use std::path::Path;
use std::str::FromStr;

/// Lattice spacing of the bumps (world units): bump centres at every point
/// of the cubic lattice BUMP_SPACING·ℤ³.
pub const BUMP_SPACING: f64 = 0.4;
/// Radius of each bump (< BUMP_SPACING/2, so bumps never overlap).
pub const BUMP_RADIUS: f64 = 0.18;
/// Period of the ridges (world units).
pub const RIDGE_PERIOD: f64 = 0.25;
/// Unit direction across the ridges (the ridges run perpendicular to it).
pub const RIDGE_DIRECTION: [f64; 3] = [0.8, 0.6, 0.0];
/// Feature size of the noise's first octave (world units).
pub const NOISE_SCALE: f64 = 0.35;
/// Octaves of the noise, each of twice the frequency and half the amplitude.
pub const NOISE_OCTAVES: u32 = 4;
/// The noise's fixed seed: every run, every machine, the same surface.
const NOISE_SEED: u64 = 0x005E_ED0F_B199;
/// A bump strength that gives visible but moderate tilts (up to 10–20°) with
/// every procedural source.
pub const DEFAULT_STRENGTH: f32 = 0.03;

/// A height value and its surface gradient ∇ₛh (world units, tangent to the
/// surface; for a solid texture's raw output, the full 3-D gradient).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeightSample {
    /// The height h, in [0, 1].
    pub h: f64,
    /// The gradient ∇h, per world unit.
    pub grad: DVec3,
}

/// A grey image read as linear height data in [0, 1].
#[derive(Debug, Clone, PartialEq)]
pub struct HeightImage {
    width: usize,
    height: usize,
    texels: Vec<f32>,
}

impl HeightImage {
    /// A W×H height image from row-major texels (row 0 at the top), each
    /// finite; values are used as given (nominally [0, 1]).
    pub fn new(width: usize, height: usize, texels: Vec<f32>) -> Result<Self, TextureError> {
        check_size("height image size", width, height)?;
        if texels.len() != width * height {
            return Err(TextureError::Parameter {
                name: "height texels",
                expected: "width × height values",
                got: format!("{} for {width}×{height}", texels.len()),
            });
        }
        if let Some(k) = texels.iter().position(|t| !t.is_finite()) {
            return Err(TextureError::Parameter {
                name: "height texels",
                expected: "finite values",
                got: format!("{} at index {k}", texels[k]),
            });
        }
        Ok(Self {
            width,
            height,
            texels,
        })
    }

    /// Reads a PNG (8- or 16-bit, grey or colour) as *linear* data: the
    /// stored value k becomes k/255 (8-bit) or k/65535 (16-bit), no sRGB
    /// decode; colour images give their Rec. 709 luma of the stored values.
    /// Errors name the file.
    pub fn from_png(path: &Path) -> Result<Self, TextureError> {
        let img = open_image(path)?;
        // 8-bit k widens to 257·k, so k/255 = 257k/65535 exactly.
        let luma = img.to_luma16();
        let (w, h) = (luma.width() as usize, luma.height() as usize);
        let texels = luma
            .into_raw()
            .into_iter()
            .map(|k| (f64::from(k) / 65535.0) as f32)
            .collect();
        Self::new(w, h, texels)
    }

    /// Writes the image as a 16-bit grey PNG (values clamped to [0, 1]).
    pub fn save_png16(&self, path: &Path) -> Result<(), TextureError> {
        let data: Vec<u16> = self
            .texels
            .iter()
            .map(|t| (t.clamp(0.0, 1.0) * 65535.0).round() as u16)
            .collect();
        let shown = path.display().to_string();
        let img: image::ImageBuffer<image::Luma<u16>, Vec<u16>> =
            image::ImageBuffer::from_raw(self.width as u32, self.height as u32, data).ok_or_else(
                || TextureError::Parameter {
                    name: "height image",
                    expected: "a buffer matching its size",
                    got: shown.clone(),
                },
            )?;
        img.save_with_format(path, image::ImageFormat::Png)
            .map_err(|source| TextureError::Write {
                path: shown,
                source,
            })
    }

    /// Samples a source over the sphere's (u, v) at texel centres: the
    /// equirectangular W×H image of `source`.
    pub fn bake_sphere(
        source: &HeightSource,
        width: usize,
        height: usize,
    ) -> Result<Self, TextureError> {
        check_size("height image size", width, height)?;
        let mut texels = Vec::with_capacity(width * height);
        for j in 0..height {
            for i in 0..width {
                let uv = Vec2::new(
                    (i as f32 + 0.5) / width as f32,
                    1.0 - (j as f32 + 0.5) / height as f32,
                );
                let p = super::sphere_point(uv);
                texels.push(source.on_sphere(p).h as f32);
            }
        }
        Self::new(width, height, texels)
    }

    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// The texels, row-major from the top row.
    #[must_use]
    pub fn texels(&self) -> &[f32] {
        &self.texels
    }

    /// The bilinearly filtered height at `uv` (wrapping in u, clamped in v).
    #[must_use]
    pub fn sample(&self, uv: Vec2) -> f32 {
        bilinear_taps(self.width, self.height, uv)
            .iter()
            .map(|&(k, w)| w * self.texels[k])
            .sum()
    }
}

/// Where heights come from.
#[derive(Debug, Clone, PartialEq)]
pub enum HeightSource {
    /// Smooth round bumps on a regular lattice: h = (1 − r²/R²)³ within
    /// R = [`BUMP_RADIUS`] of the nearest lattice point, 0 beyond (C²).
    Bumps,
    /// Parallel sinusoidal ridges: h = ½(1 + sin(2π·d·q/Λ)), d =
    /// [`RIDGE_DIRECTION`], Λ = [`RIDGE_PERIOD`].
    Ridges,
    /// Fractal value noise: [`NOISE_OCTAVES`] octaves of quintic-smoothed
    /// lattice value noise, fixed seed, normalised to [0, 1].
    Noise,
    /// A height image (linear data), mapped by the sphere's (u, v).
    Image(HeightImage),
}

impl HeightSource {
    /// Parses "bumps", "ridges", "noise" (case-insensitive) or the path of a
    /// PNG relative to `assets` (refused if it leads outside it).
    pub fn parse_in(s: &str, assets: &Path) -> Result<Self, TextureError> {
        let name = s.trim();
        match name.to_ascii_lowercase().as_str() {
            "bumps" => Ok(Self::Bumps),
            "ridges" => Ok(Self::Ridges),
            "noise" => Ok(Self::Noise),
            lower if lower.ends_with(".png") => {
                let path = resolve_asset(name, assets)?;
                Ok(Self::Image(HeightImage::from_png(&path)?))
            }
            _ => Err(TextureError::UnknownSource(s.to_string())),
        }
    }

    /// The procedural (solid) height at a 3-D point and its full gradient
    /// ∇h; `None` for an image source, which has no solid extension.
    #[must_use]
    pub fn solid(&self, q: DVec3) -> Option<HeightSample> {
        match self {
            Self::Bumps => Some(bumps(q)),
            Self::Ridges => Some(ridges(q)),
            Self::Noise => Some(fbm(q)),
            Self::Image(_) => None,
        }
    }

    /// Height and surface gradient ∇ₛh (tangent to the unit sphere) at the
    /// point of the unit sphere in direction `p`. Finite everywhere,
    /// including the poles; the zero vector reads the north pole.
    #[must_use]
    pub fn on_sphere(&self, p: Vec3) -> HeightSample {
        let n = p.try_normalize().unwrap_or(Vec3::Y).as_dvec3();
        match self {
            Self::Image(img) => {
                let (t1, t2, _) = sphere_tangent_frame(n.as_vec3());
                let (t1, t2) = (t1.as_dvec3(), t2.as_dvec3());
                let delta = (std::f64::consts::PI / img.height as f64)
                    .max(std::f64::consts::TAU / img.width as f64);
                let (c, s) = (delta.cos(), delta.sin());
                let read = |q: DVec3| f64::from(img.sample(sphere_uv(q.as_vec3())));
                // Points one arc length δ away along each tangent direction.
                let d1 = read(c * n + s * t1) - read(c * n - s * t1);
                let d2 = read(c * n + s * t2) - read(c * n - s * t2);
                HeightSample {
                    h: read(n),
                    grad: (d1 * t1 + d2 * t2) / (2.0 * delta),
                }
            }
            _ => {
                let HeightSample { h, grad } = self.solid(n).unwrap_or(FLAT);
                HeightSample {
                    h,
                    grad: grad - grad.dot(n) * n,
                }
            }
        }
    }

    /// Height and gradient (∂h/∂x, ∂h/∂y, 0) on the flat patch at (x, y),
    /// x, y ∈ [−1, 1] (images wrap in x and clamp in y beyond).
    #[must_use]
    pub fn on_patch(&self, x: f64, y: f64) -> HeightSample {
        match self {
            Self::Image(img) => {
                let read = |x: f64, y: f64| {
                    f64::from(img.sample(Vec2::new(
                        ((x + 1.0) / 2.0) as f32,
                        ((y + 1.0) / 2.0) as f32,
                    )))
                };
                // One texel either side: the patch is 2 world units wide.
                let (dx, dy) = (2.0 / img.width as f64, 2.0 / img.height as f64);
                HeightSample {
                    h: read(x, y),
                    grad: DVec3::new(
                        (read(x + dx, y) - read(x - dx, y)) / (2.0 * dx),
                        (read(x, y + dy) - read(x, y - dy)) / (2.0 * dy),
                        0.0,
                    ),
                }
            }
            _ => {
                let HeightSample { h, grad } = self.solid(DVec3::new(x, y, 0.0)).unwrap_or(FLAT);
                HeightSample {
                    h,
                    grad: DVec3::new(grad.x, grad.y, 0.0),
                }
            }
        }
    }
}

impl FromStr for HeightSource {
    type Err = TextureError;

    /// As [`HeightSource::parse_in`] with files relative to
    /// [`DEFAULT_ASSETS_DIR`] (relative to the working directory).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::parse_in(s, Path::new(DEFAULT_ASSETS_DIR))
    }
}

const FLAT: HeightSample = HeightSample {
    h: 0.0,
    grad: DVec3::ZERO,
};

/// A bump map: a height source and its strength s (world units per unit h).
#[derive(Debug, Clone, PartialEq)]
pub struct Bump {
    pub source: HeightSource,
    /// s in N' = normalize(N − s·∇ₛh); 0 leaves N unchanged.
    pub strength: f32,
}

impl Bump {
    /// A bump map; `strength` must be finite and ≥ 0.
    pub fn new(source: HeightSource, strength: f32) -> Result<Self, TextureError> {
        if strength.is_finite() && strength >= 0.0 {
            Ok(Self { source, strength })
        } else {
            Err(TextureError::Parameter {
                name: "bump strength",
                expected: "a finite number ≥ 0",
                got: strength.to_string(),
            })
        }
    }

    /// The bumped normal N' at the point of the unit sphere in direction `p`
    /// with unperturbed shading normal `n`. See [`bump_normal`].
    #[must_use]
    pub fn perturb(&self, p_on_unit_sphere: Vec3, n: Vec3) -> Vec3 {
        bump_normal(&self.source, self.strength, p_on_unit_sphere, n)
    }

    /// The bumped normal of the flat patch (N = +z) at (x, y).
    #[must_use]
    pub fn perturb_patch(&self, x: f64, y: f64) -> Vec3 {
        let s = f64::from(self.strength);
        if s == 0.0 || !s.is_finite() {
            return Vec3::Z;
        }
        blinn(DVec3::Z, s, self.source.on_patch(x, y).grad).as_vec3()
    }
}

/// Blinn's bumped normal N' = normalize(N − s·∇ₛh), ∇ₛh the height's
/// gradient at the sphere point `p` made tangent to the shading normal `n`
/// (n need not equal p, e.g. an interpolated mesh normal).
///
/// Returns `n` itself, bit for bit, when s = 0 (or s is not finite, which
/// [`Bump::new`] refuses) or the gradient vanishes. Otherwise the result is
/// unit and finite for any finite s: |N − s·∇ₛh|² = 1 + s²|∇ₛh|² ≥ 1, summed
/// in f64. A zero `n` is replaced by p/|p|.
#[must_use]
pub fn bump_normal(source: &HeightSource, strength: f32, p: Vec3, n: Vec3) -> Vec3 {
    let s = f64::from(strength);
    if s == 0.0 || !s.is_finite() {
        return n;
    }
    let (_, _, n_unit) = shading_frame(p, n);
    let n_unit = n_unit.as_dvec3();
    let g = source.on_sphere(p).grad;
    let g = g - g.dot(n_unit) * n_unit;
    if g == DVec3::ZERO {
        return n;
    }
    blinn(n_unit, s, g).as_vec3()
}

/// normalize(n − s·g) for unit n and tangent g, in f64.
fn blinn(n: DVec3, s: f64, g: DVec3) -> DVec3 {
    (n - s * g).try_normalize().unwrap_or(n)
}

/// (1 − r²/R²)³ around the nearest lattice point.
fn bumps(q: DVec3) -> HeightSample {
    let centre = (q / BUMP_SPACING).round() * BUMP_SPACING;
    let d = q - centre;
    let r2 = BUMP_RADIUS * BUMP_RADIUS;
    let s = d.length_squared() / r2;
    if s >= 1.0 {
        return FLAT;
    }
    let w = 1.0 - s;
    HeightSample {
        h: w * w * w,
        // d/dq (1 − |d|²/R²)³ = −6(1 − s)²·d/R².
        grad: -6.0 * w * w * d / r2,
    }
}

fn ridges(q: DVec3) -> HeightSample {
    let d = DVec3::from_array(RIDGE_DIRECTION);
    let k = std::f64::consts::TAU / RIDGE_PERIOD;
    let phase = k * d.dot(q);
    HeightSample {
        h: 0.5 * (1.0 + phase.sin()),
        grad: 0.5 * k * phase.cos() * d,
    }
}

/// A lattice value in [0, 1): the splitmix64 finaliser of the corner's
/// coordinates mixed with the seed.
fn lattice_value(i: i64, j: i64, k: i64) -> f64 {
    let mut h = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (k as u64).wrapping_mul(0x1656_67B1_9E37_79F9)
        ^ NOISE_SEED;
    h ^= h >> 30;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 27;
    h = h.wrapping_mul(0x94D0_49BB_1331_11EB);
    h ^= h >> 31;
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// Value noise in [0, 1] at q (lattice spacing 1): trilinear interpolation
/// of lattice values with the quintic fade f(t) = 6t⁵ − 15t⁴ + 10t³, whose
/// f' = 30t²(t − 1)² vanishes at the lattice so the gradient is continuous.
fn value_noise(q: DVec3) -> HeightSample {
    let cell = q.floor();
    let t = q - cell;
    let fade = |t: f64| t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
    let dfade = |t: f64| 30.0 * t * t * (t - 1.0) * (t - 1.0);
    let (w, dw) = (
        [fade(t.x), fade(t.y), fade(t.z)],
        [dfade(t.x), dfade(t.y), dfade(t.z)],
    );
    let (ci, cj, ck) = (cell.x as i64, cell.y as i64, cell.z as i64);
    let mut h = 0.0;
    let mut grad = DVec3::ZERO;
    for corner in 0..8u32 {
        let bit = |a: u32| (corner >> a) & 1 == 1;
        // Per axis: weight w or 1 − w, derivative ±w'.
        let axis = |a: usize| {
            if bit(a as u32) {
                (w[a], dw[a])
            } else {
                (1.0 - w[a], -dw[a])
            }
        };
        let ((wx, dx), (wy, dy), (wz, dz)) = (axis(0), axis(1), axis(2));
        let value = lattice_value(
            ci + i64::from(bit(0)),
            cj + i64::from(bit(1)),
            ck + i64::from(bit(2)),
        );
        h += value * wx * wy * wz;
        grad += value * DVec3::new(dx * wy * wz, wx * dy * wz, wx * wy * dz);
    }
    HeightSample { h, grad }
}

/// Σₒ ½ᵒ·noise(2ᵒ·q/scale) / Σₒ ½ᵒ: in [0, 1], gradient by the chain rule.
fn fbm(q: DVec3) -> HeightSample {
    let mut h = 0.0;
    let mut grad = DVec3::ZERO;
    let mut total = 0.0;
    for octave in 0..NOISE_OCTAVES {
        let freq = f64::from(1u32 << octave) / NOISE_SCALE;
        let amp = 0.5f64.powi(octave as i32);
        // Offset octaves so their lattices do not line up at the origin.
        let shift = DVec3::splat(17.31 * f64::from(octave));
        let o = value_noise(q * freq + shift);
        h += amp * o.h;
        grad += amp * freq * o.grad;
        total += amp;
    }
    HeightSample {
        h: h / total,
        grad: grad / total,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PROCEDURAL: [HeightSource; 3] = [
        HeightSource::Bumps,
        HeightSource::Ridges,
        HeightSource::Noise,
    ];

    /// Points on the sphere: a latitude–longitude grid that includes both
    /// poles exactly, plus points a hair away from them.
    fn sphere_points() -> Vec<Vec3> {
        let mut pts = vec![
            Vec3::Y,
            -Vec3::Y,
            Vec3::new(1e-7, 1.0, 0.0).normalize(),
            Vec3::new(0.0, -1.0, 1e-7).normalize(),
        ];
        for j in 0..=24 {
            for i in 0..48 {
                pts.push(super::super::sphere_point(Vec2::new(
                    i as f32 / 48.0 + 0.003,
                    j as f32 / 24.0,
                )));
            }
        }
        pts
    }

    /// The analytic solid gradients equal central differences of h
    /// (step 1e-6, tolerance 1e-5·(1 + |∇h|)).
    #[test]
    fn solid_gradients_match_finite_differences() {
        let e = 1e-6;
        for src in &PROCEDURAL {
            for k in 0..400 {
                let f = f64::from(k);
                let q = DVec3::new((f * 0.37).sin(), (f * 0.71).cos(), (f * 0.13).sin() * 0.9);
                let g = src.solid(q).unwrap().grad;
                let fd = DVec3::new(
                    src.solid(q + DVec3::X * e).unwrap().h - src.solid(q - DVec3::X * e).unwrap().h,
                    src.solid(q + DVec3::Y * e).unwrap().h - src.solid(q - DVec3::Y * e).unwrap().h,
                    src.solid(q + DVec3::Z * e).unwrap().h - src.solid(q - DVec3::Z * e).unwrap().h,
                ) / (2.0 * e);
                assert!(
                    (g - fd).length() < 1e-5 * (1.0 + g.length()),
                    "{src:?} at {q}: {g} vs {fd}"
                );
                let h = src.solid(q).unwrap().h;
                assert!((0.0..=1.0).contains(&h), "{src:?} h = {h}");
            }
        }
    }

    #[test]
    fn strength_zero_returns_n_exactly() {
        for src in &PROCEDURAL {
            let bump = Bump::new(src.clone(), 0.0).unwrap();
            for p in sphere_points() {
                assert_eq!(bump.perturb(p, p), p);
                let odd = Vec3::new(0.3, 0.1, 0.2); // not even unit: still returned as is
                assert_eq!(bump.perturb(p, odd), odd);
            }
        }
    }

    /// Unit (to 1e-6) and finite everywhere, exact poles included, for
    /// strengths from 0 to 10⁶, for every procedural source and an image.
    #[test]
    fn perturbed_normal_is_unit_and_finite_everywhere() {
        let img = HeightImage::bake_sphere(&HeightSource::Noise, 64, 32).unwrap();
        let mut sources = PROCEDURAL.to_vec();
        sources.push(HeightSource::Image(img));
        for src in sources {
            for s in [0.0, 1e-3, 0.03, 1.0, 1e3, 1e6] {
                let bump = Bump::new(src.clone(), s).unwrap();
                for p in sphere_points() {
                    let n = bump.perturb(p, p);
                    assert!(n.is_finite(), "{src:?} s={s} p={p}: {n}");
                    assert!(
                        (n.length() - 1.0).abs() < 1e-6,
                        "{src:?} s={s} p={p}: |{n}|"
                    );
                }
            }
        }
    }

    #[test]
    fn invalid_strength_is_refused_by_name() {
        for s in [-1.0, f32::NAN, f32::INFINITY] {
            let err = Bump::new(HeightSource::Bumps, s).unwrap_err();
            assert!(err.to_string().contains("bump strength"), "{err}");
        }
    }

    /// Against the true displaced surface p + s·h(p)·p: its normal, from
    /// central differences (arc step 1e-4) of the surface along T and B, is
    /// Blinn's N' to within 5·s²·|∇h|·(h + 1) + 2e-6. (Blinn drops a factor
    /// 1/(1 + s·h) on the gradient, an O(s²) difference; the f32 result adds
    /// ~1e-7.) The perturbation itself is ~s·|∇h| ≈ 1e-2, so this checks the
    /// direction and size of the tilt, not just that it is small.
    #[test]
    fn blinn_normal_matches_finite_differences_of_the_displaced_surface() {
        let s = 1e-3;
        let e: f64 = 1e-4;
        let mut largest_tilt = 0.0f64;
        for src in &PROCEDURAL {
            let bump = Bump::new(src.clone(), s as f32).unwrap();
            let surface = |q: DVec3| {
                let q = q.normalize();
                q * (1.0 + s * src.solid(q).unwrap().h)
            };
            for p in sphere_points() {
                let pd = p.as_dvec3().normalize();
                let (t, b, _) = sphere_tangent_frame(p);
                let (t, b) = (t.as_dvec3(), b.as_dvec3());
                let along = |d: DVec3| {
                    (surface(e.cos() * pd + e.sin() * d) - surface(e.cos() * pd - e.sin() * d))
                        / (2.0 * e)
                };
                let fd = along(t).cross(along(b)).normalize();
                let got = bump.perturb(p, p).as_dvec3();
                let HeightSample { h, grad } = src.on_sphere(p);
                let tol = 5.0 * s * s * grad.length() * (h + 1.0) + 2e-6;
                assert!(
                    (got - fd).length() < tol,
                    "{src:?} at {p}: {got} vs {fd} (tol {tol})"
                );
                largest_tilt = largest_tilt.max((got - pd).length());
            }
        }
        assert!(
            largest_tilt > 5e-3,
            "the test must see real tilts: {largest_tilt}"
        );
    }

    /// An image baked from a procedural source reads back (bilinearly) as
    /// that source to within the interpolation error of a 256×128 map
    /// (0.03 for |y| ≤ 0.99; at the poles the image is read at u = 0 half a
    /// texel from the pole, 0.2), and its surface-difference gradient points
    /// the same way as the analytic one (0.15) where both are defined well.
    #[test]
    fn image_source_approximates_the_procedural_it_was_baked_from() {
        let src = HeightSource::Ridges;
        let img = HeightSource::Image(HeightImage::bake_sphere(&src, 256, 128).unwrap());
        let (mut worst_h, mut worst_pole, mut worst_dir) = (0.0f64, 0.0f64, 0.0f64);
        for p in sphere_points() {
            let (a, b) = (src.on_sphere(p), img.on_sphere(p));
            if p.y.abs() <= 0.99 {
                worst_h = worst_h.max((a.h - b.h).abs());
            } else {
                worst_pole = worst_pole.max((a.h - b.h).abs());
            }
            if p.y.abs() < 0.7 && a.grad.length() > 2.0 {
                worst_dir = worst_dir.max((a.grad.normalize() - b.grad.normalize()).length());
            }
        }
        println!("height {worst_h:.3}, at the poles {worst_pole:.3}, direction {worst_dir:.3}");
        assert!(worst_h < 0.03, "height {worst_h}");
        assert!(worst_pole < 0.2, "height at the poles {worst_pole}");
        assert!(worst_dir < 0.15, "gradient direction {worst_dir}");
    }

    #[test]
    fn flat_patch_bumps_lie_on_the_lattice() {
        // A bump centre (0.4, −0.8) is a local maximum h = 1 with N' = +z.
        let bump = Bump::new(HeightSource::Bumps, 0.05).unwrap();
        let c = HeightSource::Bumps.on_patch(0.4, -0.8);
        assert!((c.h - 1.0).abs() < 1e-12 && c.grad.length() < 1e-12);
        assert_eq!(bump.perturb_patch(0.4, -0.8), Vec3::Z);
        // East of the centre the normal leans east (toward +x): downhill.
        assert!(bump.perturb_patch(0.4 + 0.08, -0.8).x > 0.05);
        // Between bumps the patch is flat.
        assert_eq!(bump.perturb_patch(0.2, -0.6), Vec3::Z);
    }

    #[test]
    fn sources_parse_by_name_and_files_stay_in_assets() {
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(
            HeightSource::parse_in("Bumps", dir.path()).unwrap(),
            HeightSource::Bumps
        );
        assert_eq!(
            "ridges".parse::<HeightSource>().unwrap(),
            HeightSource::Ridges
        );
        assert_eq!(
            " noise ".parse::<HeightSource>().unwrap(),
            HeightSource::Noise
        );
        let err = "wrinkles".parse::<HeightSource>().unwrap_err();
        assert!(err.to_string().contains("'wrinkles'"), "{err}");
        let err = HeightSource::parse_in("../x.png", dir.path()).unwrap_err();
        assert!(matches!(err, TextureError::OutsideAssets { .. }), "{err}");

        // A 16-bit grey PNG is read linearly: 65535·0.25 → 0.25 (to 1/65535).
        let img = HeightImage::new(2, 1, vec![0.25, 1.0]).unwrap();
        img.save_png16(&dir.path().join("h.png")).unwrap();
        let HeightSource::Image(back) = HeightSource::parse_in("h.png", dir.path()).unwrap() else {
            panic!("an image source");
        };
        assert!((back.texels()[0] - 0.25).abs() < 1.0 / 65535.0);
        assert_eq!(back.texels()[1], 1.0);

        // An 8-bit grey value k is k/255 exactly (no sRGB decode: 128 → 0.50196).
        image::GrayImage::from_raw(2, 1, vec![128, 255])
            .unwrap()
            .save(dir.path().join("g8.png"))
            .unwrap();
        let back = HeightImage::from_png(&dir.path().join("g8.png")).unwrap();
        assert_eq!(back.texels(), &[(128.0f64 / 255.0) as f32, 1.0]);

        // Unreadable files are refused with an error naming them.
        std::fs::write(dir.path().join("junk.png"), b"not a png").unwrap();
        let err = HeightSource::parse_in("junk.png", dir.path()).unwrap_err();
        assert!(err.to_string().contains("junk.png"), "{err}");
    }
}

//! The shading kernel: Lo for a batch of points on the lab sphere.
//!
//! Structure-of-arrays and branch-free inner loops, so the compiler turns
//! them into SIMD code; the shading math itself is the scalar code of
//! `crate::shade`, inlined, so every path of the renderer shades alike.

use super::frame::{Frame, FrameLight, FrameLightKind, VIEW};
use crate::shade::{HalfVector, Model, blinn_phong, lambert, phong};
use glam::Vec3;

/// A batch of surface points and the radiance computed for them.
#[derive(Debug, Default)]
pub(crate) struct Batch {
    pub nx: Vec<f32>,
    pub ny: Vec<f32>,
    pub nz: Vec<f32>,
    /// 1 inside the disk, 0 outside.
    pub inside: Vec<f32>,
    pub r: Vec<f32>,
    pub g: Vec<f32>,
    pub b: Vec<f32>,
    /// Per light of the frame, the index range where its specular term is
    /// evaluated (the rest is provably below the cull level); empty = all.
    pub spec_ranges: Vec<(usize, usize)>,
}

impl Batch {
    /// Every per-point column, for operations on all of them alike.
    fn columns(&mut self) -> [&mut Vec<f32>; 7] {
        [
            &mut self.nx,
            &mut self.ny,
            &mut self.nz,
            &mut self.inside,
            &mut self.r,
            &mut self.g,
            &mut self.b,
        ]
    }

    pub fn len(&self) -> usize {
        self.nx.len()
    }

    pub fn clear(&mut self) {
        for v in self.columns() {
            v.clear();
        }
        self.spec_ranges.clear();
    }

    /// Fills the batch with the `count` image points x = x0 + k·dx at height
    /// y, and computes the normal (and inside mask) of each.
    pub fn set_row(&mut self, x0: f64, dx: f64, count: usize, y: f64) {
        self.clear();
        for v in [&mut self.nx, &mut self.ny, &mut self.nz, &mut self.inside] {
            v.resize(count, 0.0);
        }
        let yf = y as f32;
        for (k, x) in self.nx.iter_mut().enumerate() {
            *x = (x0 + dx * k as f64) as f32;
        }
        self.ny.fill(yf);
        for ((x, z), m) in self.nx.iter().zip(&mut self.nz).zip(&mut self.inside) {
            let r2 = x * x + yf * yf;
            *z = (1.0 - r2).max(0.0).sqrt();
            *m = if r2 <= 1.0 { 1.0 } else { 0.0 };
        }
    }

    /// Makes room for `n` more points without reallocating.
    pub fn reserve(&mut self, n: usize) {
        for v in self.columns() {
            v.reserve(n);
        }
    }

    /// Appends a point known to lie on the sphere, with its normal computed
    /// in f64 by the caller (accurate near the rim).
    #[inline]
    pub fn push_normal(&mut self, x: f64, y: f64, z: f64) {
        self.nx.push(x as f32);
        self.ny.push(y as f32);
        self.nz.push(z as f32);
        self.inside.push(1.0);
    }
}

/// Computes Lo for every point of the batch.
///
/// Compiled for AVX-512, AVX2 + FMA and the x86-64 baseline, chosen at run
/// time, so one binary runs on any x86-64 and uses the widest vectors the
/// processor has. No path fuses a multiply and an add (Rust never contracts
/// floating-point expressions), so every path gives the same bits.
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
pub(crate) fn shade(frame: &Frame, batch: &mut Batch) {
    let n = batch.len();
    let Batch {
        nx,
        ny,
        nz,
        inside,
        r,
        g,
        b,
        spec_ranges,
    } = batch;
    let (nx, ny, nz, inside) = (&nx[..n], &ny[..n], &nz[..n], &inside[..n]);
    for c in [&mut *r, &mut *g, &mut *b] {
        c.resize(n, 0.0);
    }
    let (r, g, b) = (&mut r[..n], &mut g[..n], &mut b[..n]);
    // Ambient inside the disk, the background outside.
    for ((c, &a), &bgc) in [&mut *r, &mut *g, &mut *b]
        .into_iter()
        .zip(&frame.ambient)
        .zip(&frame.background)
    {
        for (v, &m) in c.iter_mut().zip(inside) {
            *v = bgc + m * (a - bgc);
        }
    }
    let (points, mut out) = (Points { nx, ny, nz, inside }, Rgb { r, g, b });
    for (li, light) in frame.lights.iter().enumerate() {
        if light.diffuse {
            diffuse(light, points, &mut out);
        }
        if light.specular {
            let (k0, k1) = spec_ranges.get(li).copied().unwrap_or((0, n));
            let s = k0.min(n)..k1.min(n);
            if s.is_empty() {
                continue;
            }
            let (points, mut out) = (points.range(s.clone()), out.range(s));
            match frame.model {
                Model::Lambert => {}
                Model::Phong => specular(light, frame.shininess, phong, points, &mut out),
                Model::BlinnPhong => {
                    specular(light, frame.shininess, blinn_phong, points, &mut out)
                }
            }
        }
    }
}

/// Normals and the inside mask of a batch (or part of one), equal lengths.
#[derive(Clone, Copy)]
struct Points<'a> {
    nx: &'a [f32],
    ny: &'a [f32],
    nz: &'a [f32],
    inside: &'a [f32],
}

/// The radiance being summed for the same points, per channel.
struct Rgb<'a> {
    r: &'a mut [f32],
    g: &'a mut [f32],
    b: &'a mut [f32],
}

impl<'a> Points<'a> {
    fn range(self, s: std::ops::Range<usize>) -> Self {
        Self {
            nx: &self.nx[s.clone()],
            ny: &self.ny[s.clone()],
            nz: &self.nz[s.clone()],
            inside: &self.inside[s],
        }
    }

    /// The normal of point k.
    #[inline(always)]
    fn n(&self, k: usize) -> Vec3 {
        Vec3::new(self.nx[k], self.ny[k], self.nz[k])
    }
}

impl Rgb<'_> {
    fn range(&mut self, s: std::ops::Range<usize>) -> Rgb<'_> {
        Rgb {
            r: &mut self.r[s.clone()],
            g: &mut self.g[s.clone()],
            b: &mut self.b[s],
        }
    }

    /// Adds colour `c` times `v` to point k.
    #[inline(always)]
    fn add(&mut self, k: usize, [cr, cg, cb]: [f32; 3], v: f32) {
        self.r[k] += cr * v;
        self.g[k] += cg * v;
        self.b[k] += cb * v;
    }
}

/// Cuts both to the same length `n`, so the loops below carry no bounds
/// checks and vectorise.
#[inline(always)]
fn same_len<'a, 'b>(p: Points<'a>, out: &'b mut Rgb<'_>) -> (usize, Points<'a>, Rgb<'b>) {
    let n = p.nx.len();
    (n, p.range(0..n), out.range(0..n))
}

/// L at a point for a light of this kind.
#[inline(always)]
fn light_dir(kind: &FrameLightKind, n: Vec3) -> Vec3 {
    match *kind {
        FrameLightKind::Directional { l, .. } => l,
        FrameLightKind::Point { p } => {
            let d = p - n;
            d * (1.0 / d.length_squared().max(1e-30).sqrt())
        }
    }
}

/// The diffuse term kd·diffuse_colour·max(0, N·L) of one light.
#[inline(always)]
fn diffuse(light: &FrameLight, points: Points<'_>, out: &mut Rgb<'_>) {
    let (n, p, mut out) = same_len(points, out);
    // One loop per kind, so the loop body has no branch on the light.
    match light.kind {
        FrameLightKind::Directional { l, .. } => {
            for k in 0..n {
                out.add(k, light.kd, lambert(p.n(k), l) * p.inside[k]);
            }
        }
        kind @ FrameLightKind::Point { .. } => {
            for k in 0..n {
                let nn = p.n(k);
                out.add(k, light.kd, lambert(nn, light_dir(&kind, nn)) * p.inside[k]);
            }
        }
    }
}

/// The gated specular term (zero where N·L ≤ 0, as in the shader).
#[inline(always)]
fn specular(
    light: &FrameLight,
    shininess: f32,
    lobe: impl Fn(Vec3, &HalfVector, f32) -> f32,
    points: Points<'_>,
    out: &mut Rgb<'_>,
) {
    let (n, p, mut out) = same_len(points, out);
    match light.kind {
        FrameLightKind::Directional { l, hv } => {
            for k in 0..n {
                let nn = p.n(k);
                let s = lobe(nn, &hv, shininess);
                out.add(
                    k,
                    light.ks,
                    if nn.dot(l) > 0.0 {
                        s * p.inside[k]
                    } else {
                        0.0
                    },
                );
            }
        }
        FrameLightKind::Point { .. } => {
            for k in 0..n {
                let nn = p.n(k);
                let l = light_dir(&light.kind, nn);
                let hv = HalfVector::new_f32(l, VIEW);
                let s = lobe(nn, &hv, shininess);
                out.add(
                    k,
                    light.ks,
                    if nn.dot(l) > 0.0 {
                        s * p.inside[k]
                    } else {
                        0.0
                    },
                );
            }
        }
    }
}

//! The shading kernel: Lo for a batch of points on the lab sphere.
//!
//! Structure-of-arrays and branch-free inner loops, so the compiler turns
//! them into SIMD code; the shading math itself is the scalar code of
//! `crate::shade`, inlined, so every path of the renderer shades alike.

use super::frame::{Frame, FrameLight, FrameLightKind, VIEW};
use crate::shade::{HalfVector, Model, blinn_phong_by, lambert, phong_by, pow_1m_near};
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

    /// Fills the batch with the image points (xs\[k\], y) and computes the
    /// normal (and inside mask) of each. Lengths are set, not cleared, so a
    /// batch of the same length as before is not zeroed first.
    pub fn set_row(&mut self, xs: &[f32], y: f64) {
        let n = xs.len();
        self.spec_ranges.clear();
        self.nx.clear();
        self.nx.extend_from_slice(xs);
        for v in [&mut self.ny, &mut self.nz, &mut self.inside] {
            v.resize(n, 0.0);
        }
        let yf = y as f32;
        self.ny.fill(yf);
        row_normals(&self.nx, yf, &mut self.nz[..n], &mut self.inside[..n]);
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

/// The image-plane x of every pixel centre of a row of `width`, as f32: the
/// same for every row, so computed once per band.
pub(crate) fn centre_xs(width: usize, xs: &mut Vec<f32>) {
    let x0 = super::view::x_edge(0.5, width);
    let dx = super::view::x_edge(1.5, width) - x0;
    centre_row_x(x0, dx, width, xs);
}

/// The x of the pixel centres x0 + k·dx, k < n, rounded to f32 once (for
/// every row of a band) rather than per row.
pub(crate) fn centre_row_x(x0: f64, dx: f64, n: usize, out: &mut Vec<f32>) {
    out.clear();
    out.extend((0..n).map(|k| (x0 + dx * k as f64) as f32));
}

/// The lab sphere's normal z (0 off the disk) and inside mask at (x, y).
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
fn row_normals(xs: &[f32], y: f32, nz: &mut [f32], inside: &mut [f32]) {
    let n = nz.len().min(inside.len()).min(xs.len());
    let (xs, nz, inside) = (&xs[..n], &mut nz[..n], &mut inside[..n]);
    for k in 0..n {
        let x = xs[k];
        let r2 = x * x + y * y;
        nz[k] = (1.0 - r2).max(0.0).sqrt();
        inside[k] = if r2 <= 1.0 { 1.0 } else { 0.0 };
    }
}

/// The columns of the disk's chord in a row of centres `xs` at height y:
/// the points with x² + y² ≤ 1 in f32, exactly as [`Batch::set_row`] masks
/// them. `xs` increases, so they are one contiguous run (empty if none).
/// Its ends are estimated in f64 and then settled by that same test.
pub(crate) fn chord(xs: &[f32], y: f64) -> std::ops::Range<usize> {
    let n = xs.len();
    if n == 0 {
        return 0..0;
    }
    let yf = y as f32;
    let inside = |k: usize| xs[k] * xs[k] + yf * yf <= 1.0;
    let (x0, x1) = (f64::from(xs[0]), f64::from(xs[n - 1]));
    let dx = if n > 1 {
        (x1 - x0) / (n - 1) as f64
    } else {
        1.0
    };
    let half = (1.0 - y * y).max(0.0).sqrt();
    let at = |x: f64| ((x - x0) / dx).round().clamp(0.0, n as f64) as usize;
    // The first inside point: x² falls along the row's left half, so the
    // points before it (with x < 0) are outside and it is inside.
    let mut i0 = at(-half);
    while i0 < n && xs[i0] < 0.0 && !inside(i0) {
        i0 += 1;
    }
    while i0 > 0 && inside(i0 - 1) {
        i0 -= 1;
    }
    // One past the last inside point, the same way on the right half.
    let mut i1 = (at(half) + 1).clamp(i0, n);
    while i1 > 0 && xs[i1 - 1] >= 0.0 && !inside(i1 - 1) {
        i1 -= 1;
    }
    while i1 < n && inside(i1) {
        i1 += 1;
    }
    i0..i1.max(i0)
}

/// Whether every channel of `c` has the same bits: then a sum of such
/// colours is one channel's sum written three times, with the same bits
/// and a third of the arithmetic (the grey paths of centre mode and the
/// recombination).
#[inline(always)]
pub(crate) fn is_grey(c: [f32; 3]) -> bool {
    c[0].to_bits() == c[1].to_bits() && c[1].to_bits() == c[2].to_bits()
}

/// Fills pixels with one colour, eight pixels per copy.
pub(crate) fn fill_rgb(out: &mut [[f32; 3]], c: [f32; 3]) {
    let pattern: [[f32; 3]; 8] = [c; 8];
    let mut chunks = out.chunks_exact_mut(8);
    for chunk in &mut chunks {
        chunk.copy_from_slice(&pattern);
    }
    chunks.into_remainder().fill(c);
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
            if frame.model != Model::Lambert {
                by_lobe!(frame.model, light.near, |lobe| {
                    specular(light, frame.shininess, lobe, points, &mut out);
                });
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

/// `v` if `keep`, else 0, by a bit mask: the compiler reads `v` either
/// way (for `if keep { v } else { 0.0 }` over a slice it emits masked
/// loads, which AMD processors run slowly).
#[inline(always)]
pub(crate) fn keep_if(v: f32, keep: bool) -> f32 {
    f32::from_bits(v.to_bits() & 0u32.wrapping_sub(u32::from(keep)))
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

/// Runs `$body` with `$lobe` bound to the model's lobe function (Phong, or
/// Blinn-Phong for any other model), taken by [`pow_1m_near`] if `$near`:
/// one monomorphised copy of the body per lobe, so the choice is made once
/// per loop, not per pixel.
macro_rules! by_lobe {
    ($model:expr, $near:expr, |$lobe:ident| $body:expr) => {
        match ($model, $near) {
            (Model::Phong, false) => {
                let $lobe = $crate::shade::phong;
                $body
            }
            (Model::Phong, true) => {
                let $lobe = $crate::render::kernel::phong_near;
                $body
            }
            (_, false) => {
                let $lobe = $crate::shade::blinn_phong;
                $body
            }
            (_, true) => {
                let $lobe = $crate::render::kernel::blinn_phong_near;
                $body
            }
        }
    };
}
pub(crate) use by_lobe;

/// The lobes with [`pow_1m_near`], for lights whose `near` holds.
#[inline(always)]
pub(crate) fn phong_near(n: Vec3, hv: &HalfVector, shininess: f32) -> f32 {
    phong_by(n, hv, shininess, pow_1m_near)
}

#[inline(always)]
pub(crate) fn blinn_phong_near(n: Vec3, hv: &HalfVector, shininess: f32) -> f32 {
    blinn_phong_by(n, hv, shininess, pow_1m_near)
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
                out.add(k, light.ks, keep_if(s * p.inside[k], nn.dot(l) > 0.0));
            }
        }
        FrameLightKind::Point { .. } => {
            for k in 0..n {
                let nn = p.n(k);
                let l = light_dir(&light.kind, nn);
                let hv = HalfVector::new_f32(l, VIEW);
                let s = lobe(nn, &hv, shininess);
                out.add(k, light.ks, keep_if(s * p.inside[k], nn.dot(l) > 0.0));
            }
        }
    }
}

/// Centre mode's kernel: Lo at the pixel centres `xs` of one chord of the
/// disk at height y (every point inside it, see [`chord`]), written
/// straight into the row's pixels; `spec[l]` is light l's range of
/// indices into `xs` where its specular term is evaluated, as in
/// [`Batch::spec_ranges`].
///
/// The same arithmetic in the same order as [`shade`] for points inside the
/// disk (the mask is 1 there, and x·1 = x), so the pixels have the bits
/// that [`shade`] gives; but in one pass per term over interleaved pixels,
/// where the batch path makes eight over channel-major columns and then
/// interleaves. `nz` and `sv` are scratch.
///
/// The loops here index every slice by k: as plain counted loops over
/// slices cut to one length LLVM vectorises them (a zip of the slices
/// with a closure per point was not, and ran six times slower).
#[allow(clippy::needless_range_loop)]
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
pub(crate) fn shade_chord(
    frame: &Frame,
    (xs, y): (&[f32], f32),
    spec: &[(usize, usize)],
    (nz, sv): (&mut Vec<f32>, &mut Vec<f32>),
    out: &mut [[f32; 3]],
) {
    let n = xs.len().min(out.len());
    let (xs, out) = (&xs[..n], &mut out[..n]);
    nz.resize(n, 0.0);
    let nz = &mut nz[..n];
    for k in 0..n {
        let x = xs[k];
        nz[k] = (1.0 - (x * x + y * y)).max(0.0).sqrt();
    }
    let points = Chord { xs, nz, y };
    let (bg, a) = (frame.background, frame.ambient);
    // `shade` writes bg + m·(a − bg) with the mask m = 1.
    let base: [f32; 3] = std::array::from_fn(|c| bg[c] + (a[c] - bg[c]));
    // The first light's diffuse term is added as the pixel is first
    // written; every later term adds to it in place.
    let mut from = 0;
    match frame.lights.first() {
        Some(
            light @ FrameLight {
                diffuse: true,
                kind: FrameLightKind::Directional { l, hv },
                ..
            },
        ) => {
            let (hv, kd, ks, l) = (*hv, light.kd, light.ks, *l);
            // Its specular factor first, into `sv` over the light's range,
            // so that those pixels are written once, each sum in the order
            // `shade` forms it: (base + kd·D) + ks·S.
            let (k0, k1) = match (light.specular, frame.model) {
                (false, _) | (_, Model::Lambert) => (0, 0),
                _ => spec.first().copied().unwrap_or((0, n)),
            };
            let k1 = k1.min(n);
            let k0 = k0.min(k1);
            sv.resize(k1 - k0, 0.0);
            let sv = &mut sv[..k1 - k0];
            if k0 < k1 {
                let p = points.points(k0..k1);
                by_lobe!(frame.model, light.near, |lobe| {
                    chord_factor(lobe, frame.shininess, (l, hv), p, sv);
                });
            }
            if is_grey(base) && is_grey(kd) && is_grey(ks) {
                // Every channel the same sum of the same values: one
                // channel, written three times (the same bits, a third of
                // the arithmetic, and no shuffles of three into one).
                let (b, kd, ks) = (base[0], kd[0], ks[0]);
                let lit = |k: usize| b + kd * lambert(points.n(k), l);
                for k in 0..k0 {
                    out[k] = [lit(k); 3];
                }
                for k in k0..k1 {
                    out[k] = [lit(k) + ks * sv[k - k0]; 3];
                }
                for k in k1..n {
                    out[k] = [lit(k); 3];
                }
            } else {
                let lit = |k: usize| -> [f32; 3] {
                    let v = lambert(points.n(k), l);
                    std::array::from_fn(|c| base[c] + kd[c] * v)
                };
                for k in 0..k0 {
                    out[k] = lit(k);
                }
                for k in k0..k1 {
                    let (d, v) = (lit(k), sv[k - k0]);
                    out[k] = std::array::from_fn(|c| d[c] + ks[c] * v);
                }
                for k in k1..n {
                    out[k] = lit(k);
                }
            }
            from = 1;
        }
        _ => fill_rgb(out, base),
    }
    for (li, light) in frame.lights.iter().enumerate().skip(from) {
        chord_light(frame, light, true, spec.get(li), points, out);
    }
}

/// The points of a chord: x per point, y for all, and the normal's z.
#[derive(Clone, Copy)]
struct Chord<'a> {
    xs: &'a [f32],
    nz: &'a [f32],
    y: f32,
}

impl Chord<'_> {
    /// The points `s` of the chord and their pixels in `out` (a row of
    /// the chord's pixels), clamped to the chord.
    #[inline(always)]
    fn cut(self, s: std::ops::Range<usize>, out: &mut [[f32; 3]]) -> (Self, &mut [[f32; 3]]) {
        let len = self.xs.len().min(self.nz.len()).min(out.len());
        let end = s.end.min(len);
        let start = s.start.min(end);
        (self.points(start..end), &mut out[start..end])
    }

    /// The normal at point k.
    #[inline(always)]
    fn n(&self, k: usize) -> Vec3 {
        Vec3::new(self.xs[k], self.y, self.nz[k])
    }

    /// The points `s` of the chord, clamped to it.
    #[inline(always)]
    fn points(self, s: std::ops::Range<usize>) -> Self {
        let len = self.xs.len().min(self.nz.len());
        let end = s.end.min(len);
        let start = s.start.min(end);
        Self {
            xs: &self.xs[start..end],
            nz: &self.nz[start..end],
            y: self.y,
        }
    }
}

/// Adds colour `c` times `v` to a pixel.
#[inline(always)]
fn add_rgb(px: &mut [f32; 3], c: [f32; 3], v: f32) {
    px[0] += c[0] * v;
    px[1] += c[1] * v;
    px[2] += c[2] * v;
}

/// One light's terms for [`shade_chord`], added to `out`: its diffuse term
/// if `with_diffuse`, its specular term over `range` (all if `None`).
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn chord_light(
    frame: &Frame,
    light: &FrameLight,
    with_diffuse: bool,
    range: Option<&(usize, usize)>,
    points: Chord<'_>,
    out: &mut [[f32; 3]],
) {
    let n = out.len();
    if with_diffuse && light.diffuse {
        let (p, out) = points.cut(0..n, out);
        let n = out.len();
        let kd = light.kd;
        match light.kind {
            FrameLightKind::Directional { l, .. } => {
                for k in 0..n {
                    add_rgb(&mut out[k], kd, lambert(p.n(k), l));
                }
            }
            kind @ FrameLightKind::Point { .. } => {
                for k in 0..n {
                    let nn = p.n(k);
                    add_rgb(&mut out[k], kd, lambert(nn, light_dir(&kind, nn)));
                }
            }
        }
    }
    if light.specular {
        let (k0, k1) = range.copied().unwrap_or((0, n));
        let (p, out) = points.cut(k0..k1, out);
        if frame.model != Model::Lambert {
            by_lobe!(frame.model, light.near, |lobe| {
                chord_specular(light, frame.shininess, lobe, p, out);
            });
        }
    }
}

/// The gated specular factor of a directional light at the points `p`,
/// into `out` (one value per point).
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn chord_factor(
    lobe: impl Fn(Vec3, &HalfVector, f32) -> f32,
    shininess: f32,
    (l, hv): (Vec3, HalfVector),
    p: Chord<'_>,
    out: &mut [f32],
) {
    let n = out.len().min(p.xs.len()).min(p.nz.len());
    let out = &mut out[..n];
    for k in 0..n {
        let nn = p.n(k);
        out[k] = keep_if(lobe(nn, &hv, shininess), nn.dot(l) > 0.0);
    }
}

/// The gated specular term of one light for [`shade_chord`]; `p` and
/// `out` have one length (see [`Chord::cut`]).
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn chord_specular(
    light: &FrameLight,
    shininess: f32,
    lobe: impl Fn(Vec3, &HalfVector, f32) -> f32,
    p: Chord<'_>,
    out: &mut [[f32; 3]],
) {
    let ks = light.ks;
    let n = out.len().min(p.xs.len()).min(p.nz.len());
    let out = &mut out[..n];
    match light.kind {
        FrameLightKind::Directional { l, hv } => {
            for k in 0..n {
                let nn = p.n(k);
                let v = keep_if(lobe(nn, &hv, shininess), nn.dot(l) > 0.0);
                add_rgb(&mut out[k], ks, v);
            }
        }
        kind @ FrameLightKind::Point { .. } => {
            for k in 0..n {
                let nn = p.n(k);
                let l = light_dir(&kind, nn);
                let hv = HalfVector::new_f32(l, VIEW);
                let v = keep_if(lobe(nn, &hv, shininess), nn.dot(l) > 0.0);
                add_rgb(&mut out[k], ks, v);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The chord is exactly the run of points `set_row` marks inside, for
    /// every width up to 300 and rows through the disk, at its top and
    /// bottom, just outside it and through the centre.
    #[test]
    fn chord_is_the_inside_run() {
        let mut xs = Vec::new();
        let mut batch = Batch::default();
        for w in 1..=300 {
            centre_xs(w, &mut xs);
            let mut ys: Vec<f64> = (0..=40).map(|k| -1.1 + 2.2 * f64::from(k) / 40.0).collect();
            for e in [0.0, 1e-7, 1e-4, 0.01] {
                ys.extend([1.0 - e, -1.0 + e, 1.0 + e, -1.0 - e, e, -e]);
            }
            for y in ys {
                batch.set_row(&xs, y);
                let inside: Vec<usize> = (0..w).filter(|&k| batch.inside[k] > 0.0).collect();
                let got = chord(&xs, y);
                match (inside.first(), inside.last()) {
                    (Some(&a), Some(&b)) => assert_eq!(got, a..b + 1, "w {w} y {y}"),
                    _ => assert!(got.is_empty(), "w {w} y {y}: {got:?}"),
                }
                assert_eq!(inside.len(), got.len(), "w {w} y {y}: one run");
            }
        }
    }

    /// The fused centre kernel gives the batch kernel's bits on every chord,
    /// for one and two lights, directional and point, each model, a first
    /// light with and without a diffuse term, over a grey background.
    #[test]
    fn shade_chord_has_the_bits_of_shade() {
        use crate::render::{RenderSettings, Scene};
        use crate::shade::{Light, Material};
        let dir = |d: Vec3, c: Vec3| Light::directional(d, c).expect("a valid direction");
        let point = Light::Point {
            position: Vec3::new(-2.0, 1.0, 3.0),
            color: Vec3::new(0.3, 0.6, 1.0),
        };
        let light_sets = [
            vec![dir(Vec3::ONE, Vec3::ONE)],
            vec![point],
            vec![
                dir(Vec3::new(-1.0, 0.5, 0.2), Vec3::new(1.0, 0.9, 0.8)),
                point,
            ],
        ];
        let (w, h) = (97, 61);
        let mut frame = Frame::empty();
        let (mut xs, mut nz, mut sv, mut batch) =
            (Vec::new(), Vec::new(), Vec::new(), Batch::default());
        let mut checked = 0;
        for lights in &light_sets {
            for model in [Model::Lambert, Model::Phong, Model::BlinnPhong] {
                // A coloured material, and a white one: under the white
                // light every channel is the same sum (the grey path).
                for (kd, shininess, diffuse_color) in [
                    (0.6, 30.0, Vec3::new(0.8, 0.5, 0.3)),
                    (0.0, 1000.0, Vec3::new(0.8, 0.5, 0.3)),
                    (0.6, 30.0, Vec3::ONE),
                ] {
                    let scene = Scene {
                        material: Material {
                            ka: 0.1,
                            kd,
                            ks: 0.3,
                            shininess,
                            ambient_color: Vec3::ONE,
                            diffuse_color,
                            specular_color: Vec3::ONE,
                        },
                        model,
                        lights: lights.clone(),
                        background: Vec3::splat(0.2),
                        ..Scene::default()
                    };
                    let mut settings = RenderSettings::new(w, h);
                    settings.pixel = crate::render::PixelMode::Centre;
                    frame.prepare(&scene, &settings);
                    centre_xs(w, &mut xs);
                    for j in 0..h {
                        let y = super::super::view::y_edge(j as f64 + 0.5, h);
                        let cols = chord(&xs, y);
                        // Specular ranges cutting the chord, as the renderer's
                        // cull gives them, and whole ones.
                        let n = cols.len();
                        let ranges: Vec<_> = (0..frame.lights.len())
                            .map(|l| {
                                if (j + l) % 3 == 0 {
                                    (0, n)
                                } else {
                                    (n / 4, n / 2 + j % 5)
                                }
                            })
                            .collect();
                        batch.set_row(&xs[cols.clone()], y);
                        batch.spec_ranges.clone_from(&ranges);
                        shade(&frame, &mut batch);
                        let mut got = vec![[f32::NAN; 3]; n];
                        shade_chord(
                            &frame,
                            (&xs[cols.clone()], y as f32),
                            &ranges,
                            (&mut nz, &mut sv),
                            &mut got,
                        );
                        for (k, px) in got.iter().enumerate() {
                            let want = [batch.r[k], batch.g[k], batch.b[k]];
                            assert_eq!(
                                px.map(f32::to_bits),
                                want.map(f32::to_bits),
                                "{model:?} kd {kd} lights {} row {j} point {k}",
                                lights.len()
                            );
                            checked += 1;
                        }
                    }
                }
            }
        }
        assert!(checked > 20_000, "{checked} points");
    }

    #[test]
    fn fill_rgb_fills_every_pixel() {
        for n in [0, 1, 7, 8, 9, 23] {
            let mut px = vec![[9.0; 3]; n];
            fill_rgb(&mut px, [0.1, 0.2, 0.3]);
            assert!(px.iter().all(|&p| p == [0.1, 0.2, 0.3]), "{n}");
        }
    }
}

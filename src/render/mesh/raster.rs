//! A triangle rasteriser with a depth buffer, writing a G-buffer of
//! fragments (depth, world position, normal, Gouraud colour) per sample.
//!
//! 1. Every vertex is projected once, to sample space: u = column, v = row
//!    (down), sample (c, r) centred at (c + ½, r + ½).
//! 2. Triangles with a corner closer than the near plane (depth < distance/1000)
//!    are clipped against it; the new corners carry their barycentric
//!    coordinates in the original triangle.
//! 3. Coverage by edge functions (Pineda 1988, "A parallel algorithm for
//!    polygon rasterization"): E_ab(p) = (b − a) × (p − a), positive inside
//!    for every edge of a triangle wound with positive area. A sample exactly
//!    on an edge belongs to the triangle for which that edge is a top or a
//!    left edge (the Direct3D fill rule), so two triangles sharing an edge
//!    never both take it and never both miss it.
//! 4. Screen-space barycentrics λᵢ = E_opposite(p) / ΣE. Under perspective
//!    the 3-D barycentrics are μᵢ = (λᵢ/zᵢ) / Σⱼ λⱼ/zⱼ and the depth is
//!    z = 1 / Σⱼ λⱼ/zⱼ (Heckbert & Moreton 1991, "Interpolation for polygon
//!    texture mapping and shading"); orthographically μ = λ.
//! 5. Nearest depth wins; ties keep the earlier triangle.

use super::geometry::{Mesh, MeshError};
use crate::render::Film;
use crate::render::camera::CameraFrame;
use glam::{DVec2, DVec3, Vec3};
use rayon::prelude::*;
use std::fmt;
use std::str::FromStr;

/// Which normal the lighting sees (the lecture's "Which normal?").
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize,
)]
pub enum Shading {
    /// One normal per triangle, the face normal: one colour per facet.
    Flat,
    /// Lighting at the vertices (Gouraud 1971, "Continuous shading of curved
    /// surfaces"), the colour interpolated: highlights between vertices are
    /// lost.
    Gouraud,
    /// The vertex normal interpolated and renormalised, lighting per pixel
    /// (Phong 1975, "Illumination for computer generated pictures").
    #[default]
    Phong,
}

impl Shading {
    /// All modes, from the coarsest to the finest.
    pub const ALL: [Shading; 3] = [Shading::Flat, Shading::Gouraud, Shading::Phong];

    /// The spelling used by the command line and the lessons.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Shading::Flat => "flat",
            Shading::Gouraud => "gouraud",
            Shading::Phong => "phong",
        }
    }
}

impl fmt::Display for Shading {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Shading {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Shading::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("shading: expected flat, gouraud or phong, got '{s}'"))
    }
}

/// How to rasterise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RasterOptions<'a> {
    pub shading: Shading,
    /// Renormalise the interpolated normal (Phong, Gouraud). `false` shows
    /// what the shader's `normalize(normalInterp)` is for: inside a triangle
    /// |Σ μᵢNᵢ| < 1, so N·L and the highlight come out too dark.
    pub renormalize: bool,
    /// One colour per vertex, required for Gouraud: the lighting the caller
    /// computed at each vertex.
    pub vertex_colors: Option<&'a [Vec3]>,
    /// Skip triangles facing away from the camera. The depth test is correct
    /// without it; culling only saves work on closed meshes.
    pub cull_back_faces: bool,
}

impl RasterOptions<'_> {
    /// `shading` with renormalisation, no vertex colours, no culling.
    #[must_use]
    pub fn new(shading: Shading) -> Self {
        Self {
            shading,
            renormalize: true,
            vertex_colors: None,
            cull_back_faces: false,
        }
    }
}

/// What one sample sees of the nearest triangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fragment {
    /// Distance in front of the camera along its axis, as in
    /// [`crate::render::camera::Projected::depth`].
    pub depth: f64,
    /// World position on the triangle, perspective-correctly interpolated.
    pub position: DVec3,
    /// Flat: the face normal. Phong and Gouraud: Σ μᵢNᵢ, renormalised unless
    /// [`RasterOptions::renormalize`] is off (Gouraud keeps it for inspection).
    pub normal: Vec3,
    /// Gouraud: Σ μᵢCᵢ of the vertex colours. Zero otherwise.
    pub color: Vec3,
    /// Index of the triangle in the mesh.
    pub triangle: u32,
}

/// The largest G-buffer side, in samples.
pub const MAX_SAMPLES_PER_SIDE: usize = 1 << 15;
/// The largest G-buffer, in samples (one fragment is 64 bytes or so).
pub const MAX_SAMPLES: usize = 1 << 24;

/// Why a rasterisation was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RasterError {
    #[error(
        "raster size {width}×{height} pixels with sub = {sub}: expected width, height and sub ≥ 1, at most {MAX_SAMPLES_PER_SIDE} samples a side and {MAX_SAMPLES} in all"
    )]
    Size {
        width: usize,
        height: usize,
        sub: usize,
    },
    #[error(transparent)]
    Mesh(#[from] MeshError),
    #[error("vertex_colors: Gouraud shading needs one colour per vertex ({expected}), got {got}")]
    VertexColors { expected: usize, got: String },
}

/// Fragments at sample resolution, row-major from the top row; `None` where
/// no triangle covers the sample. Reused across frames: [`GBuffer::resize`]
/// keeps the allocation.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GBuffer {
    width: usize,
    height: usize,
    sub: usize,
    samples: Vec<Option<Fragment>>,
}

impl GBuffer {
    /// An empty buffer; [`rasterize`] sizes it.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Clears to `None` and sizes for `width_px`×`height_px` pixels of
    /// `sub`×`sub` samples, reallocating only when it must grow. The sizes
    /// are checked as [`rasterize`] checks them.
    pub fn resize(
        &mut self,
        width_px: usize,
        height_px: usize,
        sub: usize,
    ) -> Result<(), RasterError> {
        let (w, h) = sample_size(width_px, height_px, sub)?;
        self.width = w;
        self.height = h;
        self.sub = sub;
        self.samples.clear();
        self.samples.resize(w * h, None);
        Ok(())
    }

    /// Width in samples.
    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in samples.
    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// Samples per pixel side.
    #[must_use]
    pub fn sub(&self) -> usize {
        self.sub
    }

    /// All samples, row-major from the top row.
    #[must_use]
    pub fn samples(&self) -> &[Option<Fragment>] {
        &self.samples
    }

    /// The fragment at sample column `col`, row `row`.
    #[must_use]
    pub fn get(&self, col: usize, row: usize) -> Option<&Fragment> {
        if col >= self.width || row >= self.height {
            return None;
        }
        self.samples[row * self.width + col].as_ref()
    }

    /// Shades every sample (`background` where there is no fragment) and
    /// writes the box-filtered mean of each pixel's sub² samples to `film`,
    /// which is resized to the pixel grid. Summed in a fixed order, so the
    /// result is the same for any thread count. Does nothing to an empty
    /// buffer.
    pub fn resolve(
        &self,
        background: Vec3,
        shade: impl Fn(&Fragment) -> Vec3 + Sync,
        film: &mut Film,
    ) {
        if self.samples.is_empty() {
            return;
        }
        let (s, w) = (self.sub, self.width / self.sub);
        film.resize(w, self.height / s);
        let norm = 1.0 / (s * s) as f32;
        film.pixels_mut()
            .par_chunks_mut(w)
            .enumerate()
            .for_each(|(j, row)| {
                for (i, px) in row.iter_mut().enumerate() {
                    let mut sum = Vec3::ZERO;
                    for b in 0..s {
                        let base = (j * s + b) * self.width + i * s;
                        for frag in &self.samples[base..base + s] {
                            sum += frag.as_ref().map_or(background, &shade);
                        }
                    }
                    *px = (sum * norm).to_array();
                }
            });
    }
}

/// The G-buffer's size in samples, (width·sub, height·sub), if every factor
/// is ≥ 1 and the result within [`MAX_SAMPLES_PER_SIDE`] and [`MAX_SAMPLES`].
fn sample_size(width: usize, height: usize, sub: usize) -> Result<(usize, usize), RasterError> {
    match (width.checked_mul(sub), height.checked_mul(sub)) {
        (Some(w), Some(h))
            if w > 0
                && h > 0
                && w <= MAX_SAMPLES_PER_SIDE
                && h <= MAX_SAMPLES_PER_SIDE
                && w * h <= MAX_SAMPLES =>
        {
            Ok((w, h))
        }
        _ => Err(RasterError::Size { width, height, sub }),
    }
}

/// Rows of samples each parallel task fills.
const BAND: usize = 16;
/// Triangles per parallel set-up task.
const SETUP_CHUNK: usize = 4096;

/// A triangle after projection (and clipping), wound with positive area in
/// sample space.
#[derive(Debug, Clone, Copy)]
struct ScreenTri {
    /// Corners in sample space (column, row).
    v: [DVec2; 3],
    depth: [f64; 3],
    /// Barycentric coordinates of each corner in the mesh triangle.
    bary: [DVec3; 3],
    /// Whether the edge opposite corner i is a top or left edge.
    top_left: [bool; 3],
    triangle: u32,
    /// Sample index ranges covered by the bounding box, inclusive.
    cols: (usize, usize),
    rows: (usize, usize),
}

/// E_ab(p) = (b − a) × (p − a), evaluated with the edge's endpoints in one
/// canonical order (and negated if they came the other way): the two
/// triangles sharing an edge then compute bit-for-bit opposite values, so the
/// fill rule decides every tie and no sample is lost or taken twice to
/// rounding. At p = a or p = b the value is exactly 0.
fn edge(a: DVec2, b: DVec2, p: DVec2) -> f64 {
    let raw = |a: DVec2, b: DVec2| (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
    if (a.x, a.y) <= (b.x, b.y) {
        raw(a, b)
    } else {
        -raw(b, a)
    }
}

/// Top-left rule for an edge a → b of a positive-area triangle in sample
/// space (rows down): a top edge is horizontal going right, a left edge goes
/// up. d and −d never both qualify, and one of them always does.
fn is_top_left(a: DVec2, b: DVec2) -> bool {
    let d = b - a;
    d.y < 0.0 || (d.y == 0.0 && d.x > 0.0)
}

/// Rasterises `mesh` as seen through `frame` into `out`, sized
/// (`width_px`·`sub`)×(`height_px`·`sub`) samples; sample (a, b) of pixel
/// (i, j) sits at image-plane (x_edge(i + (a+½)/sub), y_edge(j + (b+½)/sub)).
///
/// Gouraud requires `opts.vertex_colors` with one colour per vertex.
/// Deterministic: the same G-buffer for any thread count.
pub fn rasterize(
    mesh: &Mesh,
    frame: &CameraFrame,
    width_px: usize,
    height_px: usize,
    sub: usize,
    opts: &RasterOptions<'_>,
    out: &mut GBuffer,
) -> Result<(), RasterError> {
    let (ws, hs) = sample_size(width_px, height_px, sub)?;
    raster(
        mesh,
        frame,
        (ws, hs),
        sub,
        opts,
        Target::Full(out, width_px, height_px),
    )
}

/// [`rasterize`] for only some pixels of a `width_px`×`height_px` image:
/// those `mask.flags` marks among pixel rows `mask.rows`. The `sub`²
/// fragments of the k-th flagged pixel (counting row by row) are
/// `out[k·sub² ..][.. sub²]`, its sample rows from the top, exactly the
/// fragments [`rasterize`] gives those samples. `out`
/// is cleared and sized; returns the number of flagged pixels. For
/// adaptive sampling (a fine grid only where a coarse one saw an edge) and
/// for images whose whole G-buffer would be too large (strip by strip).
///
/// # Errors
/// A zero size or sub-grid, `rows` outside the image, a mask of the wrong
/// length, more than [`MAX_SAMPLES`] samples flagged, or what
/// [`rasterize`] refuses of the mesh and the options.
pub fn rasterize_masked(
    mesh: &Mesh,
    frame: &CameraFrame,
    (width_px, height_px): (usize, usize),
    sub: usize,
    opts: &RasterOptions<'_>,
    mask: PixelMask<'_>,
    out: &mut Vec<Option<Fragment>>,
) -> Result<usize, RasterError> {
    let PixelMask { rows, flags: mask } = mask;
    let flagged = mask.iter().filter(|&&m| m).count();
    let size_err = RasterError::Size {
        width: width_px,
        height: height_px,
        sub,
    };
    let (ws, hs) = match (width_px.checked_mul(sub), height_px.checked_mul(sub)) {
        (Some(w), Some(h))
            if w > 0
                && h > 0
                && rows.start <= rows.end
                && rows.end <= height_px
                && Some(mask.len()) == rows.len().checked_mul(width_px) =>
        {
            (w, h)
        }
        _ => return Err(size_err),
    };
    if flagged
        .checked_mul(sub * sub)
        .is_none_or(|n| n > MAX_SAMPLES)
    {
        return Err(size_err);
    }
    out.clear();
    out.resize(flagged * sub * sub, None);
    raster(
        mesh,
        frame,
        (ws, hs),
        sub,
        opts,
        Target::Masked { rows, mask, out },
    )?;
    Ok(flagged)
}

/// Which pixels [`rasterize_masked`] rasterises: those `flags` marks
/// among pixel rows `rows` (`rows.len()` rows of the image's width,
/// row-major).
#[derive(Debug, Clone)]
pub struct PixelMask<'a> {
    pub rows: std::ops::Range<usize>,
    pub flags: &'a [bool],
}

/// Where [`raster`] writes.
enum Target<'a> {
    /// A whole G-buffer of width×height pixels.
    Full(&'a mut GBuffer, usize, usize),
    /// Flagged pixels of some pixel rows only, packed (see
    /// [`rasterize_masked`]).
    Masked {
        rows: std::ops::Range<usize>,
        mask: &'a [bool],
        out: &'a mut Vec<Option<Fragment>>,
    },
}

/// The rasteriser behind [`rasterize`] and [`rasterize_masked`], for a
/// sample grid of `ws`×`hs`.
fn raster(
    mesh: &Mesh,
    frame: &CameraFrame,
    (ws, hs): (usize, usize),
    sub: usize,
    opts: &RasterOptions<'_>,
    mut target: Target<'_>,
) -> Result<(), RasterError> {
    mesh.validate()?;
    let colors = match (opts.shading, opts.vertex_colors) {
        (Shading::Gouraud, Some(c)) if c.len() == mesh.positions.len() => c,
        (Shading::Gouraud, got) => {
            return Err(RasterError::VertexColors {
                expected: mesh.positions.len(),
                got: got.map_or("none".to_string(), |c| c.len().to_string()),
            });
        }
        _ => &[],
    };
    if let Target::Full(out, w, h) = &mut target {
        out.resize(*w, *h, sub)?;
    }

    // 1. Project every vertex once, so shared corners are bit-identical.
    let eye = frame.eye();
    let depth_of = |p: DVec3| -(p - eye).dot(frame.back);
    let near = frame.distance * 1e-3;
    let (sx, sy) = (
        ws as f64 / (2.0 * frame.extent),
        hs as f64 / (2.0 * frame.extent),
    );
    let to_sample = |p: DVec3| {
        frame.project(p).map(|q| {
            (
                DVec2::new((q.x + frame.extent) * sx, (frame.extent - q.y) * sy),
                q.depth,
            )
        })
    };
    let world: Vec<DVec3> = mesh.positions.iter().map(|p| p.as_dvec3()).collect();
    let projected: Vec<Option<(DVec2, f64)>> = world
        .par_iter()
        .map(|&p| {
            if depth_of(p) >= near {
                to_sample(p)
            } else {
                None
            }
        })
        .collect();
    let depths: Vec<f64> = world.iter().map(|&p| depth_of(p)).collect();

    // 2. Set up (clip, orient, bound) every triangle, in mesh order.
    let setup = |t: usize| -> [Option<ScreenTri>; 2] {
        let tri = mesh.triangles[t];
        let mut corners: [(DVec2, f64, DVec3); 4] = [(DVec2::ZERO, 0.0, DVec3::ZERO); 4];
        let mut n = 0;
        let e = [DVec3::X, DVec3::Y, DVec3::Z];
        for k in 0..3 {
            let (i, j) = (tri[k] as usize, tri[(k + 1) % 3] as usize);
            let (pi, pj) = (projected[i], projected[j]);
            if let Some((s, d)) = pi {
                corners[n] = (s, d, e[k]);
                n += 1;
            }
            if pi.is_some() != pj.is_some() {
                // The edge crosses the near plane: cut it there, computed
                // from the endpoint with the lower index so the neighbour
                // sharing the edge finds the same point.
                let (lo, hi, klo, khi) = if i < j {
                    (i, j, k, (k + 1) % 3)
                } else {
                    (j, i, (k + 1) % 3, k)
                };
                let s = (near - depths[lo]) / (depths[hi] - depths[lo]);
                let p = world[lo] + (world[hi] - world[lo]) * s;
                let Some((q, d)) = to_sample(p) else {
                    return [None, None];
                };
                corners[n] = (q, d, e[klo] * (1.0 - s) + e[khi] * s);
                n += 1;
            }
        }
        let mut out = [None, None];
        for (slot, fan) in out.iter_mut().zip([[0, 1, 2], [0, 2, 3]]) {
            if fan[2] < n {
                *slot = screen_tri(
                    [corners[fan[0]], corners[fan[1]], corners[fan[2]]],
                    t as u32,
                    opts.cull_back_faces,
                    ws,
                    hs,
                );
            }
        }
        out
    };
    // In chunks, collected in order: an indexed collect. Rayon's unindexed
    // flat_map collect took 2.4 s against 0.5 s here for ico:8 (1.3 M
    // triangles) at 1024² samples.
    let chunks: Vec<Vec<ScreenTri>> = (0..mesh.triangles.len().div_ceil(SETUP_CHUNK))
        .into_par_iter()
        .map(|k| {
            let end = ((k + 1) * SETUP_CHUNK).min(mesh.triangles.len());
            (k * SETUP_CHUNK..end).flat_map(setup).flatten().collect()
        })
        .collect();
    let tris: Vec<ScreenTri> = chunks.concat();
    drop(chunks);

    // Face normals for flat shading; zero-area triangles cover nothing.
    let face: Vec<Option<Vec3>> = (0..mesh.triangles.len())
        .into_par_iter()
        .map(|t| mesh.face_normal(t).map(DVec3::as_vec3))
        .collect();

    // 3. Bin by bands of rows, keeping mesh order within each band, over
    //    the sample rows the target wants (`first` to `end`). A masked
    //    target's bands hold whole pixel rows, so that each band's packed
    //    fragments are one slice.
    let (band_rows, first, end) = match &target {
        Target::Full(..) => (BAND, 0, hs),
        Target::Masked { rows, .. } => (sub * BAND.div_ceil(sub), rows.start * sub, rows.end * sub),
    };
    let bands = (end - first).div_ceil(band_rows);
    let mut bins: Vec<Vec<u32>> = vec![Vec::new(); bands];
    for (k, t) in tris.iter().enumerate() {
        if face[t.triangle as usize].is_none() || t.rows.1 < first || t.rows.0 >= end {
            continue;
        }
        let (lo, hi) = (t.rows.0.max(first) - first, t.rows.1.min(end - 1) - first);
        for bin in &mut bins[lo / band_rows..=hi / band_rows] {
            bin.push(k as u32);
        }
    }

    let perspective = frame.perspective;
    let fragment = |st: &ScreenTri, mu: DVec3, depth: f64| -> Fragment {
        let beta = st.bary[0] * mu.x + st.bary[1] * mu.y + st.bary[2] * mu.z;
        let [a, b, c] = mesh.triangles[st.triangle as usize].map(|k| k as usize);
        let position = world[a] * beta.x + world[b] * beta.y + world[c] * beta.z;
        let flat = face[st.triangle as usize].unwrap_or(Vec3::ZERO);
        let lerp = |v: &[Vec3]| {
            (v[a].as_dvec3() * beta.x + v[b].as_dvec3() * beta.y + v[c].as_dvec3() * beta.z)
                .as_vec3()
        };
        let normal = match opts.shading {
            Shading::Flat => flat,
            Shading::Gouraud | Shading::Phong => {
                let n = lerp(&mesh.normals);
                if opts.renormalize {
                    // Opposite vertex normals can cancel; the facet's own
                    // normal is the honest fallback.
                    n.try_normalize().unwrap_or(flat)
                } else {
                    n
                }
            }
        };
        let color = match opts.shading {
            Shading::Gouraud => lerp(colors),
            _ => Vec3::ZERO,
        };
        Fragment {
            depth,
            position,
            normal,
            color,
            triangle: st.triangle,
        }
    };

    // 4. Fill each band: coverage, interpolation, depth test.
    match target {
        Target::Full(out, ..) => out
            .samples
            .par_chunks_mut(BAND * ws)
            .zip(bins.par_iter())
            .enumerate()
            .for_each(|(band, (rows, bin))| {
                let r_lo = band * BAND;
                let r_hi = r_lo + rows.len() / ws - 1;
                fill_band(
                    &tris,
                    perspective,
                    &fragment,
                    (r_lo, r_hi),
                    bin,
                    rows,
                    &|r, c| Some((r - r_lo) * ws + c),
                );
            }),
        Target::Masked { mask, out, .. } => {
            let (w, per, band_px) = (ws / sub, sub * sub, band_rows / sub);
            // The packed index of each flagged pixel, and where each band's
            // slice begins.
            let mut index = vec![u32::MAX; mask.len()];
            let mut starts = Vec::with_capacity(bands + 1);
            let mut n = 0usize;
            for (k, (ix, &m)) in index.iter_mut().zip(mask).enumerate() {
                if k % (w * band_px) == 0 {
                    starts.push(n);
                }
                if m {
                    *ix = n as u32;
                    n += 1;
                }
            }
            starts.resize(bands, n);
            starts.push(n);
            let mut slices = Vec::with_capacity(bands);
            let mut rest = out.as_mut_slice();
            for pair in starts.windows(2) {
                let (band, tail) = rest.split_at_mut((pair[1] - pair[0]) * per);
                slices.push((pair[0], band));
                rest = tail;
            }
            // Each sample column's and row's pixel and place in it, looked
            // up rather than divided for every sample.
            let cols: Vec<(usize, usize)> = (0..ws).map(|c| (c / sub, c % sub)).collect();
            let rows: Vec<(usize, usize)> = (first..end)
                .map(|r| ((r - first) / sub * w, r % sub * sub))
                .collect();
            let (index, cols, rows) = (&index, &cols, &rows);
            slices
                .into_par_iter()
                .zip(bins.par_iter())
                .enumerate()
                .for_each(|(band, ((start, slice), bin))| {
                    if slice.is_empty() {
                        return;
                    }
                    let r_lo = first + band * band_rows;
                    let r_hi = (r_lo + band_rows).min(end) - 1;
                    fill_band(
                        &tris,
                        perspective,
                        &fragment,
                        (r_lo, r_hi),
                        bin,
                        slice,
                        &|r, c| {
                            let ((row, down), (col, across)) = (rows[r - first], cols[c]);
                            let k = index[row + col];
                            (k != u32::MAX).then(|| (k as usize - start) * per + down + across)
                        },
                    );
                });
        }
    }
    Ok(())
}

/// Rasterises the triangles `bin` lists over sample rows `r_lo ..= r_hi`
/// into `out`, where `slot(r, c)` says where sample (c, r) goes (`None`:
/// not wanted): coverage, interpolation, the depth test.
fn fill_band<S: Fn(usize, usize) -> Option<usize>>(
    tris: &[ScreenTri],
    perspective: bool,
    fragment: &impl Fn(&ScreenTri, DVec3, f64) -> Fragment,
    (r_lo, r_hi): (usize, usize),
    bin: &[u32],
    out: &mut [Option<Fragment>],
    slot: &S,
) {
    for &k in bin {
        let st = &tris[k as usize];
        for r in st.rows.0.max(r_lo)..=st.rows.1.min(r_hi) {
            for c in st.cols.0..=st.cols.1 {
                let Some(at) = slot(r, c) else {
                    continue;
                };
                let p = DVec2::new(c as f64 + 0.5, r as f64 + 0.5);
                let Some(lambda) = coverage(st, p) else {
                    continue;
                };
                let (mu, depth) = if perspective {
                    let w = DVec3::from(st.depth.map(|d| 1.0 / d)) * lambda;
                    let sum = w.x + w.y + w.z;
                    (w / sum, 1.0 / sum)
                } else {
                    (lambda, lambda.dot(DVec3::from(st.depth)))
                };
                let slot = &mut out[at];
                if slot.is_none_or(|f| depth < f.depth) {
                    *slot = Some(fragment(st, mu, depth));
                }
            }
        }
    }
}

/// Orients and bounds a (clipped) triangle; `None` when it has no area, faces
/// away with culling on, or misses the image.
fn screen_tri(
    corners: [(DVec2, f64, DVec3); 3],
    triangle: u32,
    cull: bool,
    ws: usize,
    hs: usize,
) -> Option<ScreenTri> {
    let [a, mut b, mut c] = corners;
    let area = (b.0 - a.0).perp_dot(c.0 - a.0);
    // Counter-clockwise from outside is counter-clockwise on the image with
    // y up, hence negative area with rows counted down: front-facing.
    if !(area.is_finite() && area != 0.0) || (cull && area > 0.0) {
        return None;
    }
    if area < 0.0 {
        std::mem::swap(&mut b, &mut c);
    }
    let v = [a.0, b.0, c.0];
    let (lo, hi) = (v[0].min(v[1]).min(v[2]), v[0].max(v[1]).max(v[2]));
    // Sample centres c + ½ within [lo, hi].
    let c0 = (lo.x - 0.5).ceil().max(0.0);
    let c1 = (hi.x - 0.5).floor().min(ws as f64 - 1.0);
    let r0 = (lo.y - 0.5).ceil().max(0.0);
    let r1 = (hi.y - 0.5).floor().min(hs as f64 - 1.0);
    if !(c0 <= c1 && r0 <= r1) {
        return None;
    }
    Some(ScreenTri {
        v,
        depth: [a.1, b.1, c.1],
        bary: [a.2, b.2, c.2],
        top_left: [
            is_top_left(v[1], v[2]),
            is_top_left(v[2], v[0]),
            is_top_left(v[0], v[1]),
        ],
        triangle,
        cols: (c0 as usize, c1 as usize),
        rows: (r0 as usize, r1 as usize),
    })
}

/// The screen-space barycentrics λ of sample p, or `None` when p is outside
/// (or on an edge the fill rule gives to the neighbour).
fn coverage(st: &ScreenTri, p: DVec2) -> Option<DVec3> {
    let [a, b, c] = st.v;
    let e = [edge(b, c, p), edge(c, a, p), edge(a, b, p)];
    if e.iter()
        .zip(st.top_left)
        .any(|(&e, top_left)| e < 0.0 || (e == 0.0 && !top_left))
    {
        return None;
    }
    let sum = e[0] + e[1] + e[2];
    Some(DVec3::from(e) / sum)
}

/// Exposes sample coverage counts for the watertightness tests.
#[cfg(test)]
pub(super) fn coverage_counts(
    mesh: &Mesh,
    frame: &CameraFrame,
    ws: usize,
    hs: usize,
    facing: Facing,
) -> Vec<u32> {
    let (sx, sy) = (
        ws as f64 / (2.0 * frame.extent),
        hs as f64 / (2.0 * frame.extent),
    );
    let proj: Vec<Option<DVec2>> = mesh
        .positions
        .iter()
        .map(|p| {
            frame
                .project(p.as_dvec3())
                .map(|q| DVec2::new((q.x + frame.extent) * sx, (frame.extent - q.y) * sy))
        })
        .collect();
    let mut counts = vec![0; ws * hs];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let Some(v) = tri
            .iter()
            .map(|&k| proj[k as usize].map(|s| (s, 1.0, DVec3::ZERO)))
            .collect::<Option<Vec<_>>>()
        else {
            continue;
        };
        let area = (v[1].0 - v[0].0).perp_dot(v[2].0 - v[0].0);
        let front = area < 0.0;
        if match facing {
            Facing::Front => !front,
            Facing::Back => front,
        } {
            continue;
        }
        let Some(st) = screen_tri([v[0], v[1], v[2]], t as u32, false, ws, hs) else {
            continue;
        };
        for r in st.rows.0..=st.rows.1 {
            for c in st.cols.0..=st.cols.1 {
                if coverage(&st, DVec2::new(c as f64 + 0.5, r as f64 + 0.5)).is_some() {
                    counts[r * ws + c] += 1;
                }
            }
        }
    }
    counts
}

/// Which triangles [`coverage_counts`] counts.
#[cfg(test)]
#[derive(Debug, Clone, Copy)]
pub(super) enum Facing {
    Front,
    Back,
}

//! The renderer: owns its scratch buffers, renders into a film it is given.

use super::adaptive::{
    CROSSED, NodeQueue, OUTSIDE, STENCIL_HALO, UNCROSSED, classify_row, smooth_rule_row,
};
use super::frame::Frame;
use super::kernel::{Batch, centre_xs, chord, fill_rgb, shade, shade_chord};
use super::terms::{self, TermPasses, Terms};
use super::toolbox::{Maps, Refine};
use super::view::{x_edge, y_edge};
use super::{Film, Object, PixelMode, RenderSettings, Scene};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard, PoisonError};

/// Rows per band. Bands are the unit of parallel work; their layout depends
/// only on the image size, so the output is the same for any thread count.
pub(crate) const BAND: usize = 32;
/// Pixel centres beyond the band that the smooth-pixel rule reads.
const HALO: usize = STENCIL_HALO;

/// What one render did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RenderStats {
    /// Points at which Lo was evaluated.
    pub samples: u64,
    /// Pixels integrated by the hard-pixel rule (aa mode).
    pub hard_pixels: u64,
}

/// Renders scenes into films, reusing its buffers from frame to frame.
///
/// The output depends only on the scene and settings: the same inputs give
/// the same pixels for any number of threads.
#[derive(Debug)]
pub struct Renderer {
    frame: Frame,
    /// The scene and settings `frame` was prepared for, if it still is:
    /// kept as a value updated in place, so a new scene costs no allocation.
    prepared: (Scene, RenderSettings),
    prepared_valid: bool,
    /// The toolbox's meshes and maps, with the object they were loaded for.
    maps: Option<(Object, Maps)>,
    /// One scratch per worker thread, so no frame allocates once warm.
    scratch: Vec<Mutex<Scratch>>,
    /// The aa terms of scenes that `terms::covers` (directional lights).
    terms: Terms,
    /// When the toolbox's aa refines a pixel.
    refine: Refine,
}

#[derive(Debug, Default)]
struct Scratch {
    batch: Batch,
    /// The x of every pixel centre of a row (see `kernel::centre_xs`).
    xs: Vec<f32>,
    /// Centre samples of the band and its halo, per channel, row-major.
    grid: [Vec<f32>; 3],
    /// The normal's z at each centre of `grid`.
    grid_nz: Vec<f32>,
    /// The x of every column edge, 0 ..= W.
    x_edges: Vec<f64>,
    /// One band row's pixel classes (see `adaptive::classify_row`).
    class: Vec<u8>,
    /// One band row of smooth-rule values and error estimates.
    smooth_v: [Vec<f32>; 3],
    smooth_err: Vec<f32>,
    /// Per centre of `grid`: its region code (see `region_codes`).
    code: Vec<u32>,
    row_ok: Vec<bool>,
    /// Hard pixels of the band: (column, row within the band, whether a
    /// curve may cross it).
    hard: Vec<(usize, usize, bool)>,
    /// Per hard pixel: Σ w·Lo (r, g, b) and Σ w (covered fraction).
    acc: Vec<[f64; 4]>,
    nodes: NodeQueue,
}

impl Default for Renderer {
    fn default() -> Self {
        Self::new()
    }
}

impl Renderer {
    #[must_use]
    pub fn new() -> Self {
        Self {
            frame: Frame::empty(),
            prepared: (Scene::default(), RenderSettings::default()),
            prepared_valid: false,
            maps: None,
            scratch: Vec::new(),
            terms: Terms::default(),
            refine: Refine::DEFAULT,
        }
    }

    /// Renders the toolbox's aa with other refinement thresholds than
    /// [`Refine::DEFAULT`] (for `shadelab bench --sweep`).
    pub fn set_refine(&mut self, refine: Refine) {
        self.refine = refine;
    }

    /// Which term buffers the last aa render of a directional-light scene
    /// recomputed (the rest it recombined from cache).
    #[must_use]
    pub fn last_passes(&self) -> TermPasses {
        self.terms.last
    }

    /// How many of the film's pixels the last render wrote: all of them,
    /// except where an aa frame of the lab sphere found the film as its
    /// last frame left it (see [`Film::stamp`]) and only the specular term
    /// changed (a ks or shininess slider), or nothing did (then 0).
    #[must_use]
    pub fn last_rewritten(&self) -> usize {
        self.terms.rewritten
    }

    /// Forgets everything derived from earlier frames, so the next render
    /// starts from scratch (buffers are kept; they hold no results).
    pub fn invalidate(&mut self) {
        self.prepared_valid = false;
        self.maps = None;
        self.terms.invalidate();
    }

    /// Renders `scene` into `film`, resizing it to the settings' size.
    ///
    /// The scene and settings should be valid (`validate()`); for invalid
    /// numbers the pixels are unspecified, but nothing panics.
    pub fn render_into(
        &mut self,
        scene: &Scene,
        settings: &RenderSettings,
        film: &mut Film,
    ) -> RenderStats {
        let (w, h) = (settings.width, settings.height);
        film.resize(w, h);
        // Every path but the cached terms' writes the whole film.
        self.terms.rewritten = w * h;
        if !scene.is_lab_sphere() {
            // Meshes and maps depend only on the object: load them once, not
            // on every frame of a slider drag.
            let maps = match &mut self.maps {
                Some((object, maps)) if *object == scene.object => maps,
                slot => {
                    let maps = Maps::load(scene).unwrap_or_default();
                    &slot.insert((scene.object.clone(), maps)).1
                }
            };
            return super::toolbox::render_into(scene, settings, film, maps, self.refine);
        }
        let current =
            self.prepared_valid && self.prepared.0 == *scene && self.prepared.1 == *settings;
        if !current {
            self.frame.prepare(scene, settings);
            self.prepared.0.clone_from(scene);
            self.prepared.1 = *settings;
            self.prepared_valid = true;
        }
        self.terms.last = TermPasses::default();
        if settings.pixel == PixelMode::Aa && terms::covers(&self.frame) {
            let (samples, hard_pixels) = self.terms.render(&self.frame, !current, film);
            return RenderStats {
                samples,
                hard_pixels,
            };
        }
        let threads = rayon::current_num_threads().max(1);
        while self.scratch.len() < threads {
            self.scratch.push(Mutex::new(Scratch::default()));
        }
        let samples = AtomicU64::new(0);
        let hard = AtomicU64::new(0);
        let frame = &self.frame;
        for_bands(film.pixels_mut(), w, h, &self.scratch, |out, j0, j1, s| {
            let (n, k) = match settings.pixel {
                PixelMode::Centre => (centre_band(frame, s, j0, j1, out), 0),
                PixelMode::Aa => aa_band(frame, s, j0, j1, out),
            };
            samples.fetch_add(n, Ordering::Relaxed);
            hard.fetch_add(k, Ordering::Relaxed);
        });
        RenderStats {
            samples: samples.into_inner(),
            hard_pixels: hard.into_inner(),
        }
    }
}

/// Runs `f(band's rows, first row, end row, scratch)` over the bands of
/// [`BAND`] rows of a w×h buffer in parallel, each with a scratch of its
/// thread's. The bands depend only on the size, so the output does not
/// depend on the thread count.
pub(crate) fn for_bands<T: Send, S: Send>(
    buf: &mut [T],
    w: usize,
    h: usize,
    scratch: &[Mutex<S>],
    f: impl Fn(&mut [T], usize, usize, &mut S) + Sync,
) {
    buf[..w * h]
        .par_chunks_mut(BAND * w)
        .enumerate()
        .for_each(|(band, out)| {
            let j0 = band * BAND;
            f(out, j0, (j0 + BAND).min(h), &mut thread_scratch(scratch));
        });
}

/// The scratch of the calling worker thread (one slot per thread of the
/// pool; slot 0 off the pool), locked: uncontended, since each thread
/// takes its own.
pub(crate) fn thread_scratch<S>(scratch: &[Mutex<S>]) -> MutexGuard<'_, S> {
    let slot = rayon::current_thread_index().unwrap_or(0) % scratch.len();
    scratch[slot].lock().unwrap_or_else(PoisonError::into_inner)
}

/// Each light's index range, within the columns `cols` of a row of `w`
/// centres at height y, where its specular term can exceed the cull level
/// (relative to `cols.start`), into `ranges`: see [`Lobe::row_centres`];
/// the whole row for a light whose lobe is not bounded.
///
/// [`Lobe::row_centres`]: super::frame::Lobe::row_centres
fn spec_ranges(
    frame: &Frame,
    y: f64,
    cols: &std::ops::Range<usize>,
    ranges: &mut Vec<(usize, usize)>,
) {
    let w = frame.width;
    let x0 = x_edge(0.5, w);
    let dx = x_edge(1.5, w) - x0;
    ranges.clear();
    for l in &frame.lights {
        let (k0, k1) = l
            .lobe
            .and_then(|lobe| lobe.row_centres(y, (x0, dx, w)))
            .unwrap_or((0, w));
        let clip = |k: usize| k.clamp(cols.start, cols.end) - cols.start;
        ranges.push((clip(k0), clip(k1)));
    }
}

/// Shades the pixel centres `xs` (see `centre_xs`) of row `j`, or the run
/// `cols` of them, into the scratch batch.
fn shade_centre_row(
    frame: &Frame,
    batch: &mut Batch,
    xs: &[f32],
    cols: std::ops::Range<usize>,
    j: usize,
) {
    let y = y_edge(j as f64 + 0.5, frame.height);
    batch.set_row(&xs[cols.clone()], y);
    spec_ranges(frame, y, &cols, &mut batch.spec_ranges);
    shade(frame, batch);
}

/// Centre mode: only the disk's chord of each row is shaded, straight into
/// the film; the rest of the row is the background.
fn centre_band(frame: &Frame, s: &mut Scratch, j0: usize, j1: usize, out: &mut [[f32; 3]]) -> u64 {
    let (w, h) = (frame.width, frame.height);
    centre_xs(w, &mut s.xs);
    let mut samples = 0;
    for j in j0..j1 {
        let row = &mut out[(j - j0) * w..(j - j0 + 1) * w];
        let y = y_edge(j as f64 + 0.5, h);
        let cols = chord(&s.xs, y);
        fill_rgb(&mut row[..cols.start], frame.background);
        fill_rgb(&mut row[cols.end..], frame.background);
        if !cols.is_empty() {
            let ranges = &mut s.batch.spec_ranges;
            spec_ranges(frame, y, &cols, ranges);
            let xs = &s.xs[cols.clone()];
            shade_chord(
                frame,
                (xs, y as f32),
                ranges,
                (&mut s.batch.nz, &mut s.batch.r),
                &mut row[cols.clone()],
            );
        }
        samples += cols.len() as u64;
    }
    samples
}

fn aa_band(
    frame: &Frame,
    s: &mut Scratch,
    j0: usize,
    j1: usize,
    out: &mut [[f32; 3]],
) -> (u64, u64) {
    let (w, h) = (frame.width, frame.height);
    let rows = j1 - j0 + 2 * HALO;
    let Scratch {
        batch,
        grid,
        grid_nz,
        x_edges,
        class,
        smooth_v,
        smooth_err,
        code,
        row_ok,
        hard,
        acc,
        nodes,
        xs,
    } = s;
    for g in grid.iter_mut() {
        g.resize(rows * w, 0.0);
    }
    grid_nz.resize(rows * w, 0.0);
    code.resize(rows * w, 0);
    x_edges.clear();
    x_edges.extend((0..=w).map(|i| x_edge(i as f64, w)));
    centre_xs(w, xs);
    class.resize(w, OUTSIDE);
    for v in smooth_v.iter_mut() {
        v.resize(w, 0.0);
    }
    smooth_err.resize(w, f32::INFINITY);
    row_ok.clear();
    let mut samples = 0u64;

    // 1. Centre samples of the band and its halo, with region codes.
    for rr in 0..rows {
        let jj = (j0 + rr) as isize - HALO as isize;
        let ok = jj >= 0 && (jj as usize) < h;
        row_ok.push(ok);
        if !ok {
            continue;
        }
        shade_centre_row(frame, batch, xs, 0..w, jj as usize);
        samples += w as u64;
        let span = rr * w..(rr + 1) * w;
        grid[0][span.clone()].copy_from_slice(&batch.r);
        grid[1][span.clone()].copy_from_slice(&batch.g);
        grid[2][span.clone()].copy_from_slice(&batch.b);
        grid_nz[span.clone()].copy_from_slice(&batch.nz);
        region_codes(frame, batch, &mut code[span]);
    }

    // 2. Classify every pixel; finish the smooth ones.
    hard.clear();
    let tol = frame.tolerance;
    let bg = frame.background;
    let (pw, ph) = (
        x_edge(1.0, w) - x_edge(0.0, w),
        y_edge(0.0, h) - y_edge(1.0, h),
    );
    let half_diag = 0.5 * (pw * pw + ph * ph).sqrt();
    for jr in 0..j1 - j0 {
        let j = j0 + jr;
        let rr = jr + HALO;
        let (yb, yt) = (y_edge(j as f64 + 1.0, h), y_edge(j as f64, h));
        let rows_ok = row_ok[rr - HALO] && row_ok[rr + HALO];
        if rows_ok {
            smooth_row(grid, w, rr, smooth_v, smooth_err);
        }
        classify_row(
            frame,
            x_edges,
            (yb, yt),
            &grid_nz[rr * w..(rr + 1) * w],
            half_diag,
            class,
        );
        for (i, &c) in class.iter().enumerate() {
            // An uncrossed pixel is finished by the rule from centre samples
            // when its stencil is clean and its error estimate small; else a
            // tensor rule does it. A crossed pixel gets the hard-pixel rule.
            let smooth = c == UNCROSSED
                && rows_ok
                && i >= HALO
                && i + HALO < w
                && smooth_err[i] <= tol
                && uniform_stencil(code, w, rr, i);
            let px = &mut out[jr * w + i];
            if c == OUTSIDE {
                *px = bg;
            } else if smooth {
                *px = [smooth_v[0][i], smooth_v[1][i], smooth_v[2][i]];
            } else {
                hard.push((i, jr, c == CROSSED));
            }
        }
    }

    // 3. Integrate the hard pixels, shading their nodes in batches.
    acc.clear();
    acc.resize(hard.len(), [0.0; 4]);
    let squares = hard.iter().map(|&(i, jr, crossed)| {
        let j = j0 + jr;
        let square = (
            x_edge(i as f64, w),
            x_edge(i as f64 + 1.0, w),
            y_edge(j as f64 + 1.0, h),
            y_edge(j as f64, h),
        );
        (square, crossed)
    });
    samples += nodes.integrate(frame, squares, |batch, owner, weight| {
        shade(frame, batch);
        for k in 0..batch.len() {
            let a = &mut acc[owner[k]];
            let wk = weight[k];
            a[0] += wk * f64::from(batch.r[k]);
            a[1] += wk * f64::from(batch.g[k]);
            a[2] += wk * f64::from(batch.b[k]);
            a[3] += wk;
        }
    });
    for (&(i, jr, _), a) in hard.iter().zip(acc.iter()) {
        let outside = (1.0 - a[3]).max(0.0);
        out[jr * w + i] = std::array::from_fn(|c| (a[c] + outside * f64::from(bg[c])) as f32);
    }
    (samples, hard.len() as u64)
}

/// The region code of every point of the batch: bit 0 inside the disk,
/// bit 1 + k the side of light k's terminator, bit 16 + k the sign of its
/// lobe's cosine (small n only). Lights past the 15th share no bits; for
/// them the analytic guard and the error estimate still send crossed pixels
/// to the hard-pixel rule. Light-major loops, so they vectorise.
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
fn region_codes(frame: &Frame, batch: &Batch, code: &mut [u32]) {
    let n = code.len();
    let (nx, ny, nz, inside) = (
        &batch.nx[..n],
        &batch.ny[..n],
        &batch.nz[..n],
        &batch.inside[..n],
    );
    for (c, &m) in code.iter_mut().zip(inside) {
        *c = u32::from(m > 0.0);
    }
    for (li, l) in frame.lights.iter().enumerate().take(15) {
        let a = l.plane_a.as_vec3();
        let b = l.plane_b as f32;
        for k in 0..n {
            let g = nx[k] * a.x + ny[k] * a.y + nz[k] * a.z - b;
            code[k] |= u32::from(g > 0.0) << (li + 1);
        }
        if let Some(kink) = l.kink {
            for k in 0..n {
                let nn = glam::DVec3::new(f64::from(nx[k]), f64::from(ny[k]), f64::from(nz[k]));
                code[k] |= u32::from(kink.value(l, nn) > 0.0) << (li + 16);
            }
        }
    }
}

/// Whether every centre the smooth rule reads lies in the same region
/// (inside the disk, and on the same side of every terminator).
#[inline]
fn uniform_stencil(code: &[u32], w: usize, rr: usize, i: usize) -> bool {
    let c = code[rr * w + i];
    let at =
        |dr: isize, di: isize| code[(rr as isize + dr) as usize * w + (i as isize + di) as usize];
    [
        (0, -2),
        (0, -1),
        (0, 1),
        (0, 2),
        (-2, 0),
        (-1, 0),
        (1, 0),
        (2, 0),
        (-1, -1),
        (-1, 1),
        (1, -1),
        (1, 1),
    ]
    .iter()
    .all(|&(dr, di)| at(dr, di) == c)
}

/// The smooth-pixel rule (see `adaptive`) for every pixel of band row `rr`
/// with a full stencil, per channel, the error estimate the largest over
/// the channels.
fn smooth_row(
    grid: &[Vec<f32>; 3],
    w: usize,
    rr: usize,
    value: &mut [Vec<f32>; 3],
    err: &mut [f32],
) {
    err.fill(0.0);
    if w < 2 * HALO + 1 {
        err.fill(f32::INFINITY);
        return;
    }
    for (g, value) in grid.iter().zip(value.iter_mut()) {
        smooth_rule_row(g, w, rr, value, err);
    }
}

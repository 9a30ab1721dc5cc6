//! The aa pixel of the lab sphere under directional lights, as a sum of
//! cached terms that a change recomputes only as far as it must.
//!
//! Box averaging is linear, so the aa pixel is
//!
//!   Lo̅ = bg·(1 − c) + ka·Ia·ambient·c + Σ_l kd_l ⊙ D̄_l + ks_l ⊙ S̄_l
//!
//! with c the covered fraction of the pixel, D̄_l the average of
//! max(0, N·L_l) over the covered part (times c) and S̄_l the same for the
//! gated specular factor: per-pixel buffers that depend on fewer inputs
//! than the picture does.
//!
//! - Geometry (the image size and the error bound only): c and the mean
//!   normal m = (1/area)·∫ N over the covered part. Inside, x and y are
//!   linear, so m = (x_c, y_c, z̄) with z̄ from the box average's expansion
//!   in z's exact derivatives at the centre ([`MeanZ`]); near and on the
//!   rim, where its h⁴ term is too large, c and ∫x, ∫y, ∫z in closed form
//!   from the pixel's four corners ([`corner_moments`]).
//! - D̄_l (geometry and L_l): where the terminator does not cross the pixel,
//!   N·L_l keeps its sign there and D̄_l = max(0, m·L_l) exactly, so the
//!   diffuse term costs a dot product per pixel; crossed pixels get nodes.
//!   The crossing test itself runs only in the blocks of pixels that the
//!   terminator comes near (`terminator`), a few per row.
//! - S̄_l (geometry, L_l, the model and the exponent): evaluated only where
//!   the lobe can exceed a quarter of its error bound (the analytic cull
//!   radius about the peak normal H, tested per pixel in 3-D: near the rim
//!   z alone keeps N far from H), by the smooth-pixel rule from centre
//!   samples where its stencil is clean and its error estimate within the
//!   rest of the bound ([`SPEC_CULL`], [`SPEC_RULE`]), by nodes elsewhere.
//!
//! With one light (the common case) the passes a change needs and the
//! recombination run band by band in one parallel loop: a band's D̄ and S̄
//! are recombined while they are still in the cache.
//!
//! Changing ka, kd, ks or a colour therefore only recombines the buffers;
//! changing n recomputes S̄ alone; moving a light keeps the geometry. The
//! error bounds are set for coefficients up to the power of two at or above
//! max(1, the current one), so a coefficient change within that keeps every
//! buffer valid.
//!
//! Scenes this does not cover (point lights, exponents below
//! `frame::KINK_BELOW`, highlights narrower than a few pixels) take the
//! general path in `renderer`.

use super::adaptive::{
    Breaks, NodeQueue, STENCIL_HALO, hard_pixel_nodes, smooth_rule_row_first, uncrossed_pixel_nodes,
};
use super::clip::{ClipBatch, clipped_diffuse_split};
use super::film::Film;
use super::frame::{Frame, FrameLight, FrameLightKind, Lobe, ceil_clamped, lobe_bounds};
use super::green;
use super::kernel::{by_lobe, centre_row_x, fill_rgb, is_grey, keep_if};
use super::renderer::{BAND, for_bands, thread_scratch};
use super::terminator::TerminatorMask;
use super::view::{EXTENT, x_edge, y_edge};
use crate::shade::{
    HalfVector, Model, atan2_nonneg, blinn_phong_by, int_exponent, near_suffices, phong_by,
    pow_1m_int,
};
use glam::Vec3;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, PoisonError};

/// Pixel centres beyond a pixel that the smooth-pixel rule reads.
const HALO: usize = STENCIL_HALO;

/// The share of S̄'s error bound that culling the lobe takes: the factor
/// is evaluated only where it can exceed this share of the bound. A pixel
/// set to 0 beyond the cull loses at most that much, and one whose
/// stencil reads a culled centre (0 in place of a value below the cull
/// level) at most the stencil's Σ|weight| (1.024) times it. (A hundredth
/// until 2026-12-24: a quarter evaluates 16 % fewer of the target
/// scene's centres, and its frame takes 0.95× the time.)
const SPEC_CULL: f32 = 0.25;

/// The share of S̄'s bound the smooth-pixel rule's error estimate may take:
/// what the cull leaves, 1 − 1.024·[`SPEC_CULL`] = 0.744, rounded down
/// (the test `the_cull_and_the_rule_share_the_specular_bound`).
const SPEC_RULE: f32 = 0.7;

/// How far beyond a pixel the terminator mask looks: none, since the
/// diffuse and specular passes both test a pixel's own square (the
/// specular grid is ungated, so a stencil may reach over the terminator).
const MASK_REACH: u32 = 0;

/// The largest image the term path takes: its buffers hold about
/// 8.5 + 8·lights bytes per pixel (0.4 GB at 4096² with two lights), where
/// the general path streams bands; larger renders (slides, up to 16384²)
/// take that one.
const MAX_PIXELS: usize = 4096 * 4096;

/// The largest geometry kept as [`Terms::spare`]: a window's panel.
const MAX_SPARE_PIXELS: usize = 2048 * 2048;

/// Whether a prepared frame can be rendered from cached terms: the lab
/// sphere (the caller checks) with directional lights only, no lobe kink
/// and no highlight narrow enough to need locating.
pub(crate) fn covers(frame: &Frame) -> bool {
    frame.width * frame.height <= MAX_PIXELS
        && frame.lights.len() <= 64
        && frame.lights.iter().all(|l| {
            matches!(l.kind, FrameLightKind::Directional { .. }) && l.kink.is_none() && !l.narrow
        })
}

/// What a term buffer was computed for; equal keys mean equal buffers.
#[derive(Debug, Clone, Copy, PartialEq)]
struct GeometryKey {
    width: usize,
    height: usize,
    tol: f32,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct DiffuseKey {
    geometry: GeometryKey,
    l: Vec3,
    /// Whether D̄ is stored at every covered pixel (the recombination of
    /// several lights reads it there), or only where `d_rows` says (see
    /// [`LightTerms::d`]).
    full: bool,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct SpecularKey {
    geometry: GeometryKey,
    l: Vec3,
    model: Model,
    shininess: f32,
    /// The error bound on S̄ itself: half the frame's, shared out over the
    /// `nl` lights, for ks up to the power of two above the light's.
    tol: f32,
}

impl SpecularKey {
    fn new(frame: &Frame, light: &FrameLight, geometry: GeometryKey, nl: f32) -> Self {
        let FrameLightKind::Directional { l, .. } = light.kind else {
            unreachable!("`covers` admits directional lights only")
        };
        SpecularKey {
            geometry,
            l,
            model: frame.model,
            shininess: frame.shininess,
            tol: 0.5 * frame.tolerance / (nl * pow2_ceil(max3(light.ks))),
        }
    }
}

/// The covered fraction and mean normal of every pixel.
#[derive(Debug, Default)]
struct Geometry {
    key: Option<GeometryKey>,
    cov: Vec<f32>,
    /// m_x and m_y on the rim only (outside `inner`): inside, they are the
    /// pixel centre's x and y exactly, which the passes take from the
    /// columns instead, and the buffers hold whatever was left there.
    mx: Vec<f32>,
    my: Vec<f32>,
    mz: Vec<f32>,
    /// 1 where the pixel and every centre its smooth-pixel stencil reads lie
    /// inside the disk, 0 elsewhere.
    deep: Vec<u8>,
    /// Per row, the columns whose squares reach into the disk: c, m and
    /// every term are 0 outside them, where the buffers are neither written
    /// nor read (their values there are whatever was left).
    rows: Vec<(usize, usize)>,
    /// Per row, the columns whose squares lie inside the disk
    /// ([`Columns::interior`]): c = 1 exactly there, and m = (x_c, y_c, z̄).
    inner: Vec<(usize, usize)>,
}

impl Geometry {
    /// Where row j of a w-wide image is stored, and the sign its m_y takes:
    /// the rows below the middle (j ≥ ⌈H/2⌉) are not stored but read from
    /// their mirror image H − 1 − j, which has the same c, z̄ and flag and
    /// the opposite m_y.
    #[inline]
    fn stored_row(&self, j: usize, w: usize) -> (usize, f32) {
        let h = self.rows.len();
        if j < h.div_ceil(2) {
            (j * w, 1.0)
        } else {
            ((h - 1 - j) * w, -1.0)
        }
    }

    /// The centre y of row j's stored row (see [`Geometry::stored_row`]):
    /// what the interior's m_y is, as the geometry pass computed it.
    fn stored_centre_y(&self, j: usize) -> f32 {
        let h = self.rows.len();
        let js = if j < h.div_ceil(2) { j } else { h - 1 - j };
        y_edge(js as f64 + 0.5, h) as f32
    }
}

#[derive(Debug, Default)]
struct LightTerms {
    d_key: Option<DiffuseKey>,
    /// D̄ over each row's covered columns, but for one light (a key not
    /// `full`) only on the rim and over `d_rows`: elsewhere in the
    /// interior D̄ = max(0, m·L) with m = (x_c, y_c, z̄) is one sum of
    /// three products, taken again where it is recombined rather than
    /// stored and read back (the same sum in the same order, so the same
    /// bits).
    d: Vec<f32>,
    /// Per row, the interior columns (within [`Geometry::inner`]) where
    /// `d` holds D̄: those of the blocks the terminator comes near, from
    /// the first to the last (see [`TerminatorMask::hull`]).
    d_rows: Vec<(usize, usize)>,
    s_key: Option<SpecularKey>,
    s: Vec<f32>,
    /// Per band of [`BAND`] rows, the columns where `s` may be non-zero;
    /// `s` is stored over them within each row's covered columns only.
    s_cols: Vec<(usize, usize)>,
    /// Where the terminator comes near (for the image size and L).
    mask: TerminatorMask,
}

impl LightTerms {
    /// Whether the light's diffuse and specular buffers must be computed
    /// anew for these keys.
    fn needs(&self, light: &FrameLight, d_key: DiffuseKey, s_key: SpecularKey) -> (bool, bool) {
        (
            light.diffuse && self.d_key != Some(d_key),
            light.specular && self.s_key != Some(s_key),
        )
    }
}

/// A light's direction and the keys of its diffuse and specular buffers.
fn light_keys(
    frame: &Frame,
    light: &FrameLight,
    geometry: GeometryKey,
    nl: f32,
) -> (Vec3, DiffuseKey, SpecularKey) {
    // One light is recombined band by band (`recombine_band_one`), which
    // takes D̄ in the interior from z̄; several by `recombine_span`, which
    // reads it everywhere.
    let full = frame.lights.len() != 1;
    let FrameLightKind::Directional { l, .. } = light.kind else {
        unreachable!("`covers` admits directional lights only")
    };
    (
        l,
        DiffuseKey { geometry, l, full },
        SpecularKey::new(frame, light, geometry, nl),
    )
}

/// Which passes the last render ran: for tests and benchmarks.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TermPasses {
    pub geometry: bool,
    /// Lights whose diffuse buffer was recomputed.
    pub diffuse: u32,
    /// Lights whose specular buffer was recomputed.
    pub specular: u32,
}

/// The term buffers and per-thread scratch; owned by the renderer.
#[derive(Debug, Default)]
pub(crate) struct Terms {
    geometry: Geometry,
    /// The geometry before the last one: the window alternates previews at
    /// half size during a drag with full-size frames, and each keeps its own.
    spare: Geometry,
    lights: Vec<LightTerms>,
    scratch: Vec<Mutex<Scratch>>,
    /// One-light frames for the node rules: terminator breaks only (D) and
    /// terminator and lobe breaks (S); and a frame with no light (geometry).
    sub: Vec<(Frame, Frame)>,
    bare: Option<Frame>,
    pub last: TermPasses,
    /// The film the last one-light frame was recombined into (its
    /// [`Film::stamp`]), what its pixels depend on, and its specular
    /// columns: a later frame into the same untouched film that changes
    /// only the specular term rewrites only the columns where it was or
    /// is non-zero.
    film: Option<(u64, FilmKey, SpecState)>,
    last_s_cols: Vec<(usize, usize)>,
    /// Pixels the last frame's recombination wrote.
    pub rewritten: usize,
}

/// What a one-light frame's pixels depend on outside its specular columns.
#[derive(Debug, Clone, Copy, PartialEq)]
struct FilmKey {
    geometry: GeometryKey,
    diffuse: Option<DiffuseKey>,
    kd: [f32; 3],
    ambient: [f32; 3],
    background: [f32; 3],
}

/// And what they depend on inside them besides: ks ⊙ S̄.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SpecState {
    ks: [f32; 3],
    s: Option<SpecularKey>,
}

#[derive(Debug, Default)]
struct Scratch {
    nodes: NodeQueue,
    breaks: Breaks,
    /// Centre values of a band and its halo (z, or the specular factor).
    grid: Vec<f32>,
    hard: Vec<(usize, usize, bool)>,
    acc: Vec<f64>,
    cols: Columns,
    val: Vec<f32>,
    err: Vec<f32>,
    flag: Vec<u8>,
    /// The x of a band's pixel centres (see [`centre_row_x`]).
    xs: Vec<f32>,
    /// The closed-form corners of a band's node pixels.
    corners: BandCorners,
    /// The geometry pass's pixels (i, j) above the quarter's diagonal that
    /// need nodes: left for [`transpose_fix`] to copy.
    skipped: Vec<(usize, usize)>,
    /// The geometry pass's node pixels of a band that it integrates, row
    /// by row, and per row its part of them.
    todo: Vec<usize>,
    todo_rows: Vec<(usize, usize)>,
    /// The specular pass's cap run in each row of its grid (grid columns).
    spans: Vec<(usize, usize)>,
    /// The diffuse pass's pixels (i, j) of a band that the terminator may
    /// cross, whether it may clip each (see [`clip_squares`]), and the
    /// clipped rule on each.
    clip_px: Vec<(u32, u32)>,
    clip_keep: Vec<u8>,
    clip: ClipBatch,
}

/// [`corner_moments`] at the corners of a band's node pixels, per row
/// edge over the columns from the first node pixel's left edge to the last
/// one's right edge (the node pixels of two neighbouring rows lie close
/// together, near the rim), all in one vectorised pass
/// ([`corner_moments_rows`]), so the pass runs over whole vectors, not the
/// few new corners of one row edge. A pixel shares its corners with the
/// pixel to its right and the one below.
#[derive(Debug, Default)]
struct BandCorners {
    /// Per row edge from the band's first: where its values start, and
    /// its first column edge.
    at: Vec<(usize, usize)>,
    xs: Vec<f64>,
    ys: Vec<f64>,
    values: Vec<[f64; 4]>,
}

impl BandCorners {
    /// The corners of the pixels `todo[rows[r].0..rows[r].1]` of each row
    /// j0 + r (sorted within a row) of a w×h image.
    fn compute(
        &mut self,
        todo: &[usize],
        rows: &[(usize, usize)],
        j0: usize,
        (w, h): (usize, usize),
    ) {
        let Self { at, xs, ys, values } = self;
        at.clear();
        xs.clear();
        ys.clear();
        // Edge j0 + e is the top of row j0 + e and the bottom of the row
        // above it.
        for e in 0..=rows.len() {
            let (mut lo, mut hi) = (usize::MAX, 0);
            for r in [e.checked_sub(1), (e < rows.len()).then_some(e)]
                .into_iter()
                .flatten()
            {
                let row = &todo[rows[r].0..rows[r].1];
                if let (Some(&first), Some(&last)) = (row.first(), row.last()) {
                    (lo, hi) = (lo.min(first), hi.max(last + 2));
                }
            }
            at.push((xs.len(), lo));
            if lo < hi {
                let y = y_edge((j0 + e) as f64, h);
                xs.extend((lo..hi).map(|k| x_edge(k as f64, w)));
                ys.resize(xs.len(), y);
            }
        }
        values.resize(xs.len(), [0.0; 4]);
        corner_moments_rows(xs, ys, values);
    }

    /// The corner at column edge k on the band's row edge e (counted from
    /// its first), which [`BandCorners::compute`] took.
    #[inline]
    fn get(&self, e: usize, k: usize) -> [f64; 4] {
        let (start, first) = self.at[e];
        self.values[start + (k - first)]
    }
}

impl Terms {
    /// Forgets every buffer's validity (buffers are kept).
    pub fn invalidate(&mut self) {
        self.film = None;
        self.geometry.key = None;
        self.spare.key = None;
        for l in &mut self.lights {
            l.d_key = None;
            l.s_key = None;
            l.mask.forget();
        }
    }

    /// Renders a frame that [`covers`] accepts into `film` (already sized).
    ///
    /// `changed`: the frame was prepared anew since the last call.
    pub fn render(&mut self, frame: &Frame, changed: bool, film: &mut Film) -> (u64, u64) {
        let (w, h) = (frame.width, frame.height);
        let n = w * h;
        let threads = rayon::current_num_threads().max(1);
        while self.scratch.len() < threads {
            self.scratch.push(Mutex::new(Scratch::default()));
        }
        if changed || self.sub.len() != frame.lights.len() || self.bare.is_none() {
            self.prepare_sub_frames(frame);
        }
        let nl = frame.lights.len().max(1) as f32;
        let kd_sum: f32 = frame
            .lights
            .iter()
            .filter(|l| l.diffuse)
            .map(|l| max3(l.kd))
            .sum();
        // The error bound is shared out: the geometry's smooth-rule
        // estimate (the h⁴ correction it applied; what remains is O(h⁶))
        // stays under half of it per unit of Σ kd, since D̄ = m·L moves by
        // at most |Δm|; each light's S̄ under half of it over the lights.
        let gkey = GeometryKey {
            width: w,
            height: h,
            tol: 0.5 * frame.tolerance / pow2_ceil(kd_sum),
        };
        let counters = Counters::default();
        let mut passes = TermPasses::default();
        let keep = self.geometry.key.is_some() || self.spare.key == Some(gkey);
        if self.geometry.key != Some(gkey) && keep {
            // The other of the last two sizes comes back as it was;
            // otherwise the older of the two is overwritten. (Buffers that
            // hold nothing valid, after `invalidate`, are overwritten in
            // place: swapping them would only spread each frame over
            // twice the memory.)
            std::mem::swap(&mut self.geometry, &mut self.spare);
            if self.spare.cov.len() > MAX_SPARE_PIXELS {
                // Not worth 8.5 bytes a pixel kept idle.
                self.spare = Geometry::default();
            }
        }
        self.lights
            .resize_with(frame.lights.len(), LightTerms::default);
        if self.geometry.key != Some(gkey) {
            // One light's terminator mask, if its passes are to run, is
            // built on one thread while the geometry pass starts on the
            // other: it needs no geometry, and alone it would keep the
            // other thread idle.
            let mask = match (&frame.lights[..], &mut self.lights[..]) {
                ([light], [terms]) => {
                    let (l, d_key, s_key) = light_keys(frame, light, gkey, nl);
                    let (need_d, need_s) = terms.needs(light, d_key, s_key);
                    (need_d || need_s).then_some((&mut terms.mask, l))
                }
                _ => None,
            };
            let bare = self.bare.as_ref().expect("prepared above");
            let (geometry, scratch) = (&mut self.geometry, &self.scratch);
            rayon::join(
                || geometry_pass(bare, gkey.tol, geometry, scratch, &counters),
                || {
                    if let Some((mask, l)) = mask {
                        mask.build(l, (w, h), MASK_REACH);
                    }
                },
            );
            self.geometry.key = Some(gkey);
            passes.geometry = true;
        }
        if let ([light], [terms]) = (&frame.lights[..], &mut self.lights[..]) {
            // One light, the common case: its passes and the recombination
            // a band at a time in one parallel loop, so that a band's
            // buffers are still in the cache when they are recombined and
            // the threads meet once, not three times.
            let (d_frame, s_frame) = &self.sub[0];
            let (l, d_key, s_key) = light_keys(frame, light, gkey, nl);
            let (need_d, need_s) = terms.needs(light, d_key, s_key);
            let tol = s_key.tol;
            let spec = SpecPass {
                frame: s_frame,
                model: frame.model,
                shininess: frame.shininess,
                tol,
            };
            if need_d || need_s {
                // (Already built if the geometry pass ran.)
                terms.mask.build(l, (w, h), MASK_REACH);
            }
            if need_s {
                spec.cull_columns(&mut terms.s_cols);
            }
            let film_key = FilmKey {
                geometry: gkey,
                diffuse: light.diffuse.then_some(d_key),
                kd: light.kd,
                ambient: frame.ambient,
                background: frame.background,
            };
            let spec_state = SpecState {
                ks: light.ks,
                s: light.specular.then_some(s_key),
            };
            // The film holds the last frame, untouched, and only the
            // specular term may differ: rewrite the columns where the old
            // or the new one is non-zero (per band), or nothing at all.
            let only_spec = match self.film {
                Some((stamp, key, state)) if stamp == film.stamp() && key == film_key => {
                    Some(state != spec_state)
                }
                _ => None,
            };
            if only_spec == Some(false) {
                self.last = passes;
                self.rewritten = 0;
                return (0, 0);
            }
            // Both sized, used or not, so that the bands zip.
            terms.d.resize(n, 0.0);
            terms.d_rows.resize(h, (0, 0));
            terms.s.resize(n, 0.0);
            let (d, d_rows, s) = (&mut terms.d, &mut terms.d_rows, &mut terms.s);
            let (s_cols, mask) = (&terms.s_cols, &terms.mask);
            let last_s_cols = &self.last_s_cols;
            // The columns each band rewrites (None: all).
            let rewrite = |band: usize| {
                only_spec.map(|_| {
                    let (a, b) = s_cols.get(band).copied().unwrap_or((0, w));
                    let (c, d) = last_s_cols.get(band).copied().unwrap_or((0, w));
                    match (a < b, c < d) {
                        (true, true) => (a.min(c), b.max(d)),
                        (true, false) => (a, b),
                        (false, true) => (c, d),
                        (false, false) => (0, 0),
                    }
                })
            };
            let rewritten = AtomicU64::new(0);
            // D̄ is stored off the terminator only when the light's terms
            // are recomputed (a frame from scratch, or the light moving);
            // when the whole film is recombined from the cached D̄ (kd, ka,
            // the colours), likely again next frame as a slider moves, the
            // rest of it is stored too, once.
            let store_d = light.diffuse && !need_d && only_spec.is_none();
            let geo = &self.geometry;
            let d_band = need_d.then(|| diffuse_bands(d_frame, (geo, mask), false, &counters));
            let s_band = need_s.then(|| spec.bands((geo, mask), s_cols, &counters));
            let scratch = &self.scratch;
            film.pixels_mut()[..n]
                .par_chunks_mut(BAND * w)
                .zip(d[..n].par_chunks_mut(BAND * w))
                .zip(d_rows[..h].par_chunks_mut(BAND))
                .zip(s[..n].par_chunks_mut(BAND * w))
                .enumerate()
                .for_each(|(band, (((out, d), d_rows), s))| {
                    let (j0, j1) = (band * BAND, ((band + 1) * BAND).min(h));
                    let mut sc = thread_scratch(scratch);
                    if let Some(Some(f)) = &d_band {
                        f(DiffuseBand { d, rows: d_rows }, j0, j1, &mut sc);
                    }
                    if let Some(Some(f)) = &s_band {
                        f(s, j0, j1, &mut sc);
                    }
                    if sc.cols.xc.len() != w {
                        sc.cols.fill(w);
                    }
                    let cols = rewrite(band);
                    let n = recombine_band_one(
                        frame,
                        (geo, &sc.cols.xc),
                        (d, d_rows, s),
                        (s_cols, j0),
                        (band, cols, store_d),
                        out,
                    );
                    rewritten.fetch_add(n as u64, Ordering::Relaxed);
                });
            drop((d_band, s_band));
            self.rewritten = rewritten.into_inner() as usize;
            self.film = Some((film.new_stamp(), film_key, spec_state));
            self.last_s_cols.clone_from(&terms.s_cols);
            if need_d {
                terms.d_key = Some(d_key);
                passes.diffuse += 1;
            }
            if need_s {
                terms.s_key = Some(s_key);
                passes.specular += 1;
            }
            self.last = passes;
            return (counters.samples.into_inner(), counters.hard.into_inner());
        }
        for (li, light) in frame.lights.iter().enumerate() {
            let terms = &mut self.lights[li];
            let (d_frame, s_frame) = &self.sub[li];
            let (l, d_key, s_key) = light_keys(frame, light, gkey, nl);
            let (need_d, need_s) = terms.needs(light, d_key, s_key);
            if need_d {
                terms.d.resize(n, 0.0);
                terms.d_rows.resize(h, (0, 0));
                terms.mask.build(l, (w, h), MASK_REACH);
                diffuse_pass(
                    d_frame,
                    (&self.geometry, &terms.mask),
                    (&mut terms.d, &mut terms.d_rows),
                    &self.scratch,
                    &counters,
                );
                terms.d_key = Some(d_key);
                passes.diffuse += 1;
            }
            if need_s {
                terms.s.resize(n, 0.0);
                let spec = SpecPass {
                    frame: s_frame,
                    model: frame.model,
                    shininess: frame.shininess,
                    tol: s_key.tol,
                };
                terms.mask.build(l, (w, h), MASK_REACH);
                spec.run(
                    (&self.geometry, &terms.mask),
                    (&mut terms.s, &mut terms.s_cols),
                    &self.scratch,
                    &counters,
                );
                terms.s_key = Some(s_key);
                passes.specular += 1;
            }
        }
        self.last = passes;
        self.film = None;
        self.rewritten = n;
        recombine(frame, &self.geometry, &self.lights, film);
        (counters.samples.into_inner(), counters.hard.into_inner())
    }

    /// The one-light frames the node rules are given, and the empty one.
    fn prepare_sub_frames(&mut self, frame: &Frame) {
        let bare = self.bare.get_or_insert_with(Frame::empty);
        bare.clone_from(frame);
        bare.lights.clear();
        self.sub
            .resize_with(frame.lights.len(), || (Frame::empty(), Frame::empty()));
        for (light, (d, s)) in frame.lights.iter().zip(&mut self.sub) {
            d.clone_from(bare);
            d.lights.push(FrameLight {
                specular: false,
                lobe: None,
                ..light.clone()
            });
            s.clone_from(bare);
            s.lights.push(FrameLight {
                diffuse: false,
                ..light.clone()
            });
        }
    }
}

/// The least power of two ≥ max(1, x): error bounds are set for
/// coefficients up to it, so that a coefficient change within it keeps the
/// buffers (and a fresh render gives the same bits).
fn pow2_ceil(x: f32) -> f32 {
    if x.is_finite() && x > 1.0 {
        2f32.powi(x.log2().ceil() as i32)
    } else if x > 1.0 {
        f32::MAX
    } else {
        1.0
    }
}

fn max3(c: [f32; 3]) -> f32 {
    c[0].max(c[1]).max(c[2])
}

#[derive(Default)]
struct Counters {
    samples: AtomicU64,
    hard: AtomicU64,
}

impl Counters {
    fn add(&self, samples: u64, hard: u64) {
        self.samples.fetch_add(samples, Ordering::Relaxed);
        self.hard.fetch_add(hard, Ordering::Relaxed);
    }
}

/// The pixel square (x0, x1, y0, y1) of pixel (i, j).
#[inline]
fn square(i: usize, j: usize, w: usize, h: usize) -> (f64, f64, f64, f64) {
    square_at((i as f64, j as f64), (w, h))
}

/// [`square`] of the pixel in column i and row j given as floats (as a
/// vectorised loop converts them).
#[inline(always)]
fn square_at((i, j): (f64, f64), (w, h): (usize, usize)) -> (f64, f64, f64, f64) {
    (
        x_edge(i, w),
        x_edge(i + 1.0, w),
        y_edge(j + 1.0, h),
        y_edge(j, h),
    )
}

/// The largest r² over the box centred at (cx, cy) with half sides hx, hy.
#[inline]
fn far2(cx: f64, cy: f64, hx: f64, hy: f64) -> f64 {
    let (fx, fy) = (cx.abs() + hx, cy.abs() + hy);
    fx * fx + fy * fy
}

/// The smallest r² over that box.
#[inline]
fn near2(cx: f64, cy: f64, hx: f64, hy: f64) -> f64 {
    let (nx, ny) = ((cx.abs() - hx).max(0.0), (cy.abs() - hy).max(0.0));
    nx * nx + ny * ny
}

/// The smooth-pixel rule (see `adaptive`) on one field over the grid row
/// `rr` (the grid has rows rr − 2 ..= rr + 2, `gw` columns), for the
/// columns `cols` only (the others are left as they are, and their grid
/// values need not be set): the box average into `value`, the size of its
/// h⁴ term into `err` (infinite where the stencil does not fit).
fn stencil_row(
    g: &[f32],
    gw: usize,
    rr: usize,
    cols: (usize, usize),
    value: &mut [f32],
    err: &mut [f32],
) {
    let (a, b) = (cols.0.min(gw), cols.1.min(gw));
    // The columns with a full stencil.
    let (m0, m1) = (a.max(HALO), b.min(gw.saturating_sub(HALO)));
    for k in (a..b).filter(|&k| k < m0 || k >= m1) {
        (value[k], err[k]) = (0.0, f32::INFINITY);
    }
    if m0 < m1 {
        smooth_rule_row_first(g, (gw, rr), (m0, m1), value, err);
    }
}

/// The box average of z = √(1 − x² − y²) over a pw×ph pixel from the
/// derivatives at its centre (s = 1 − x² − y², z = √s):
///
///   z̄ = z + (pw²·z_xx + ph²·z_yy)/24
///        + (pw⁴·z_xxxx + ph⁴·z_yyyy)/1920 + pw²·ph²·z_xxyy/576 + O(h⁶)
///
/// with z_xx = −(1 − y²)/z³, z_yy = −(1 − x²)/z³,
/// z_xxxx = −3(1 − y²)(s + 5x²)/z⁷, z_yyyy = −3(1 − x²)(s + 5y²)/z⁷ and
/// z_xxyy = (2x⁴ + 2y⁴ − 11x²y² − x² − y² − 1)/z⁷. The same expansion as
/// the smooth-pixel rule's, with the derivatives exact instead of
/// differenced from centre values: no grid of z, and the h⁴ term, the
/// error estimate, is the expansion's own.
struct MeanZ {
    /// pw²/24 and ph²/24.
    c2: (f32, f32),
    /// −3·pw⁴/1920, −3·ph⁴/1920 and pw²·ph²/576.
    c4: (f32, f32, f32),
}

impl MeanZ {
    fn new((pw, ph): (f64, f64)) -> Self {
        let (pw2, ph2) = (pw * pw, ph * ph);
        Self {
            c2: ((pw2 / 24.0) as f32, (ph2 / 24.0) as f32),
            c4: (
                (-3.0 * pw2 * pw2 / 1920.0) as f32,
                (-3.0 * ph2 * ph2 / 1920.0) as f32,
                (pw2 * ph2 / 576.0) as f32,
            ),
        }
    }
}

/// [`MeanZ`] along one row at height `y` for the columns `cols` (centres
/// `xs`): z̄ into `value` (floored at 0), |h⁴ term| into `err`; the other
/// columns are left as they are. The columns' pixels must lie inside the
/// disk (s > 0 at every centre).
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
fn mean_z_row(
    rule: &MeanZ,
    (xs, y): (&[f32], f32),
    (c0, c1): (usize, usize),
    value: &mut [f32],
    err: &mut [f32],
) {
    let c1 = c1.min(xs.len()).min(value.len()).min(err.len());
    if c0 >= c1 {
        return;
    }
    let (xs, value, err) = (&xs[c0..c1], &mut value[c0..c1], &mut err[c0..c1]);
    let yy = y * y;
    let one_y = 1.0 - yy;
    let (c2x, c2y) = rule.c2;
    let (c4x, c4y, c4xy) = rule.c4;
    for k in 0..xs.len() {
        let xx = xs[k] * xs[k];
        // (Sums symmetric in x² and y², so that a square image's z̄ is
        // symmetric about the diagonal to the bit.)
        let s = (1.0 - (xx + yy)).max(0.0);
        let z = s.sqrt();
        let iz = 1.0 / z;
        let iz3 = iz * iz * iz;
        let iz7 = iz3 * iz3 * iz;
        let one_x = 1.0 - xx;
        let second = -(c2x * one_y + c2y * one_x) * iz3;
        let fourth = c4x * one_y * (s + 5.0 * xx)
            + c4y * one_x * (s + 5.0 * yy)
            + c4xy * (2.0 * (xx * xx + yy * yy) - 11.0 * (xx * yy) - (xx + yy) - 1.0);
        let h4 = fourth * iz7;
        value[k] = (z + second + h4).max(0.0);
        err[k] = h4.abs();
    }
}

/// Per column of a w-wide image: the centre x (f32), the least and
/// largest x² over the pixel's square, and the x² of the stencil's
/// centres (f64).
#[derive(Debug, Default)]
struct Columns {
    xc: Vec<f32>,
    near2: Vec<f64>,
    far2: Vec<f64>,
    /// x² of the stencil's farthest centres: two pixels out, the centre
    /// itself, one pixel out (paired with y² of the centre, two pixels out
    /// and one pixel out, see [`stencil_inside`]).
    stencil_x2: [Vec<f64>; 3],
    /// `far2` in f32.
    far2_f32: Vec<f32>,
    /// The first column whose centre has x ≥ 0.
    mid: usize,
    /// The pixel's width.
    pw: f64,
}

impl Columns {
    fn fill(&mut self, w: usize) {
        let pw = pixel_size(w, 1).0;
        self.pw = pw;
        self.xc.clear();
        self.near2.clear();
        self.far2.clear();
        self.far2_f32.clear();
        for v in &mut self.stencil_x2 {
            v.clear();
        }
        for i in 0..w {
            let cx = x_edge(i as f64 + 0.5, w);
            let (near, far) = ((cx.abs() - 0.5 * pw).max(0.0), cx.abs() + 0.5 * pw);
            self.xc.push(cx as f32);
            self.near2.push(near * near);
            self.far2.push(far * far);
            self.far2_f32.push((far * far) as f32);
            // The stencil's centres reach two pixels along the axes and
            // one along the diagonals.
            self.stencil_x2[0].push((cx.abs() + 2.0 * pw).powi(2));
            self.stencil_x2[1].push(cx * cx);
            self.stencil_x2[2].push((cx.abs() + pw).powi(2));
        }
        self.mid = self.xc.partition_point(|&x| x < 0.0);
    }

    /// The first column whose centre lies within `d` of the image's centre
    /// line (pixel i's centre is at |x| = EXTENT − pw·(i + ½) in the left
    /// half), clamped to 0..=mid: the starting guess of the searches
    /// below, which do not rely on its being right.
    fn column_at(&self, d: f64) -> usize {
        ceil_clamped((EXTENT - d) / self.pw - 0.5, self.mid)
    }
}

/// The first k in 0..n where `pred(k)` fails, for a `pred` that holds on
/// a prefix of 0..n and nowhere after it (as `partition_point` finds it),
/// searched outward from `guess`: two tests of `pred` when the guess is the
/// answer, O(log |answer − guess|) otherwise.
#[inline]
fn partition_point_from(n: usize, guess: usize, pred: impl Fn(usize) -> bool) -> usize {
    // The answer lies in lo..=hi.
    let (mut lo, mut hi) = (0, n);
    let g = guess.min(n);
    if g < n && pred(g) {
        lo = g + 1;
        let mut step = 1;
        while lo + step - 1 < n {
            let probe = lo + step - 1;
            if !pred(probe) {
                hi = probe;
                break;
            }
            lo = probe + 1;
            step *= 2;
        }
    } else {
        hi = g;
        let mut step = 1;
        while hi > 0 {
            let probe = hi.saturating_sub(step);
            if pred(probe) {
                lo = probe + 1;
                break;
            }
            hi = probe;
            step *= 2;
        }
    }
    while lo < hi {
        let m = lo + (hi - lo) / 2;
        if pred(m) {
            lo = m + 1;
        } else {
            hi = m;
        }
    }
    lo
}

impl Columns {
    /// The columns of a row whose squares reach into the disk, for the
    /// row's least y² `ny2`: those with near2 + ny2 < 1, the pixels the
    /// geometry pass does not set to 0. near2 falls to the centre column
    /// and rises after it, so they are one run, found from where the disk's
    /// chord ends.
    fn covered(&self, ny2: f64) -> (usize, usize) {
        let outside = |&v: &f64| v + ny2 >= 1.0;
        let mid = self.mid;
        // near = EXTENT − pw·(i + 1) on the left < the half chord.
        let half = (1.0 - ny2).max(0.0).sqrt();
        let g0 = self.column_at(half + 0.5 * self.pw);
        let near2 = &self.near2;
        let i0 = partition_point_from(mid, g0, |i| outside(&near2[i]));
        let g1 = (near2.len() - i0).saturating_sub(mid);
        let i1 = mid + partition_point_from(near2.len() - mid, g1, |k| !outside(&near2[mid + k]));
        (i0, i1.max(i0))
    }
}

impl Columns {
    /// The columns of the run `left` (in the image's left half) whose
    /// stencils lie inside the disk, for the row's stencil y² `sy2`: one
    /// run ending where `left` does, since the stencil's x² falls toward
    /// the centre column. The same test as [`stencil_inside`], searched
    /// from where the stencil's binding centre leaves the disk.
    fn deep(&self, sy2: [f64; 3], (a, b): (usize, usize)) -> (usize, usize) {
        if a >= b {
            return (a, b);
        }
        let at = |i: usize| stencil_inside(self.stencil_x2.each_ref().map(|v| v[i]), sy2);
        // Centre k of the stencil lies |x| + reach_k from the centre line.
        let pw = self.pw;
        let reach = [2.0 * pw, 0.0, pw];
        let guess = (0..3)
            .map(|k| self.column_at((1.0 - sy2[k]).max(0.0).sqrt() - reach[k]))
            .max()
            .unwrap_or(a)
            .clamp(a, b);
        (
            a + partition_point_from(b - a, guess - a, |k| !at(a + k)),
            b,
        )
    }
}

impl Columns {
    /// The columns of the covered run `(i0, i1)` whose squares lie wholly
    /// inside the disk, for the row's largest y² `fy2`: the geometry pass's
    /// test for a rim pixel, negated, searched from where the disk's chord
    /// ends (far2 falls to the centre column and rises after it). There
    /// c = 1 and m = (x_c, y_c, z̄) exactly, the pixel centre's x and y.
    fn interior(&self, fy2: f64, (i0, i1): (usize, usize)) -> (usize, usize) {
        if i0 >= i1 {
            return (i0, i0);
        }
        let mid = self.mid.clamp(i0, i1);
        let rim = |&v: &f64| v + fy2 >= 1.0;
        // far = EXTENT − pw·i on the left < the half chord.
        let half = (1.0 - fy2).max(0.0).sqrt();
        let g0 = self.column_at(half - 0.5 * self.pw).max(i0) - i0;
        let far2 = &self.far2;
        let e0 = i0 + partition_point_from(mid - i0, g0, |k| rim(&far2[i0 + k]));
        let g1 = (far2.len() - e0).saturating_sub(mid);
        let e1 = mid + partition_point_from(i1 - mid, g1, |k| !rim(&far2[mid + k]));
        (e0, e1.max(e0))
    }
}

/// The same for a row: (least y², largest y²).
fn row_extent(j: usize, h: usize) -> (f64, f64) {
    let ph = y_edge(0.0, h) - y_edge(1.0, h);
    let cy = y_edge(j as f64 + 0.5, h);
    let (near, far) = ((cy.abs() - 0.5 * ph).max(0.0), cy.abs() + 0.5 * ph);
    (near * near, far * far)
}

/// y² paired with [`Columns::stencil_x2`] for row j.
fn stencil_y2(j: usize, h: usize) -> [f64; 3] {
    let ph = y_edge(0.0, h) - y_edge(1.0, h);
    let cy = y_edge(j as f64 + 0.5, h).abs();
    [cy * cy, (cy + 2.0 * ph).powi(2), (cy + ph).powi(2)]
}

/// Whether every centre the smooth-pixel stencil of the pixel reads lies
/// inside the disk (then so does the pixel).
#[inline(always)]
fn stencil_inside(x2: [f64; 3], y2: [f64; 3]) -> bool {
    x2[0] + y2[0] < 1.0 && x2[1] + y2[1] < 1.0 && x2[2] + y2[2] < 1.0
}

/// What the vectorised part of the geometry pass leaves for nodes.
const NEEDS_NODES: u8 = 2;

/// One row of the geometry pass over the covered columns i0..i1, all but
/// the node pixels: c and the stencil flag from [`MeanZ`]'s error
/// estimate `err` (m_z is the rule's value, written by it; m_x and m_y are
/// not stored there, see [`Geometry`]); `flag` gets [`NEEDS_NODES`] where
/// the pixel needs nodes instead (1 where the stencil is inside, else 0).
/// The stencil is inside over the columns `deep` (a run within i0..i1, see
/// [`Columns::deep`]). Columns outside i0..i1 are not written. Returns
/// whether any pixel of the deep run needs nodes (outside it, all do).
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
fn geometry_row(
    tol: f32,
    err: &[f32],
    cov: &mut [f32],
    flag: &mut [u8],
    (i0, i1): (usize, usize),
    (d0, d1): (usize, usize),
) -> bool {
    let mut rough = 0u8;
    for (range, deep) in [(i0..d0, false), (d0..d1, true), (d1..i1, false)] {
        if range.is_empty() {
            continue;
        }
        let w = range.len();
        let (cov, flag) = (&mut cov[range.clone()], &mut flag[range.clone()]);
        let err = &err[range];
        cov.fill(1.0);
        if !deep {
            flag.fill(NEEDS_NODES);
            continue;
        }
        // Flags as 0/1 bytes, so the loop has no branch.
        for i in 0..w {
            let smooth = u8::from(err[i] <= tol);
            flag[i] = (1 - smooth) * NEEDS_NODES + smooth;
            rough |= 1 - smooth;
        }
    }
    rough != 0
}

/// The geometry pass: c, m and the stencil flag of every covered pixel.
///
/// The disk and the pixel grid are both symmetric about the image's
/// centre lines (pixel i's centre is at −x of pixel W − 1 − i's, row j's
/// at −y of row H − 1 − j's), and so are c, z̄ and the flag, while m's x
/// and y change sign. Only the top-left quarter (columns < ⌈W/2⌉, rows
/// < ⌈H/2⌉) is computed; the rest is its mirror image: the top right is
/// stored, the bottom half is read from the top (see
/// [`Geometry::stored_row`]). The mirror of a pixel is within the same
/// bound of the exact value as the pixel it is copied from, and the
/// geometry is symmetric to the last bit.
///
/// A square image is also symmetric about the quarter's diagonal: pixel
/// (i, j)'s centre (x, y) is the mirror image (−y, −x) of pixel (j, i)'s
/// (x_edge(k) = −y_edge(k) exactly), so the covered part of one is the
/// other's reflected, with the same c and z̄ and with m_x and m_y swapped
/// and negated. There the node pixels above the diagonal (i > j), about
/// half the rim's ring, are not integrated but copied from their
/// transposes once every band is done ([`transpose_fix`]).
fn geometry_pass(
    bare: &Frame,
    tol: f32,
    g: &mut Geometry,
    scratch: &[Mutex<Scratch>],
    counters: &Counters,
) {
    let (w, h) = (bare.width, bare.height);
    let (wq, hq) = (w.div_ceil(2), h.div_ceil(2));
    let n = hq * w;
    for v in [&mut g.cov, &mut g.mx, &mut g.my, &mut g.mz] {
        v.resize(n, 0.0);
    }
    g.deep.resize(n, 0);
    g.rows.resize(h, (0, 0));
    g.inner.resize(h, (0, 0));
    // The columns the rule's rows cover: the quarter's.
    let gw = wq;
    // Zipped in place, not collected: no allocation per frame.
    g.cov
        .par_chunks_mut(BAND * w)
        .zip(g.mx.par_chunks_mut(BAND * w))
        .zip(g.my.par_chunks_mut(BAND * w))
        .zip(g.mz.par_chunks_mut(BAND * w))
        .zip(g.deep.par_chunks_mut(BAND * w))
        .zip(g.rows[..hq].par_chunks_mut(BAND))
        .zip(g.inner[..hq].par_chunks_mut(BAND))
        .enumerate()
        .for_each(
            |(band, ((((((cov, mx), my), mz), deep), covered), inner))| {
                let mut s = thread_scratch(scratch);
                let Scratch {
                    breaks,
                    cols,
                    err,
                    corners,
                    skipped,
                    todo,
                    todo_rows,
                    ..
                } = &mut *s;
                if cols.xc.len() != w {
                    cols.fill(w);
                }
                todo.clear();
                todo_rows.clear();
                let j0 = band * BAND;
                let j1 = (j0 + BAND).min(hq);
                err.resize(gw, 0.0);
                let rule = MeanZ::new(pixel_size(w, h));
                let mut samples = 0u64;
                let mut hard = 0u64;
                for j in j0..j1 {
                    let (ny2, fy2) = row_extent(j, h);
                    let sy2 = stencil_y2(j, h);
                    // The row's run (about the centre line: its left half's
                    // mirrored); computed: the left half.
                    let (i0, i1) = cols.covered(ny2);
                    let run = if i1 > i0 { (i0, w - i0) } else { (i0, i0) };
                    let left = left_half(run, wq);
                    covered[j - j0] = run;
                    inner[j - j0] = cols.interior(fy2, run);
                    let span = (j - j0) * w..(j - j0 + 1) * w;
                    let rows_ok = j >= HALO && j + HALO < h;
                    let deep_run = if rows_ok {
                        cols.deep(sy2, left)
                    } else {
                        (left.0, left.0)
                    };
                    // z̄ straight into the row's m_z, where the stencil lies
                    // inside the disk: only there is the rule's value kept
                    // (`geometry_row`; elsewhere in the covered run nodes set
                    // it, and outside it m_z is not read).
                    let y = y_edge(j as f64 + 0.5, h) as f32;
                    mean_z_row(
                        &rule,
                        (&cols.xc[..gw], y),
                        deep_run,
                        &mut mz[span.start..span.start + gw],
                        err,
                    );
                    samples += (deep_run.1 - deep_run.0) as u64;
                    let rough = geometry_row(
                        tol,
                        err,
                        &mut cov[span.clone()],
                        &mut deep[span.clone()],
                        left,
                        deep_run,
                    );
                    // The node pixels (they lie in the ring near the rim, a
                    // few in a row): integrated below, once every row's are
                    // known. Every pixel of the half outside the deep run is
                    // one; within it, only those whose rule is too rough,
                    // found eight flags at a time, and only if there are any.
                    let first = todo.len();
                    let mut node = |deep: &mut [u8], i: usize| {
                        let deep_stencil = rows_ok
                            && stencil_inside(cols.stencil_x2.each_ref().map(|v| v[i]), sy2);
                        deep[span.start + i] = u8::from(deep_stencil);
                        if w == h && i > j {
                            skipped.push((i, j));
                        } else {
                            todo.push(i);
                        }
                    };
                    if rough {
                        let mut next = left.0;
                        while next < left.1 {
                            let flags = &deep[span.start + left.0..span.start + left.1];
                            let i = left.0 + next_marked(flags, next - left.0, NEEDS_NODES);
                            if i >= left.1 {
                                break;
                            }
                            next = i + 1;
                            node(deep, i);
                        }
                    } else {
                        for i in (left.0..deep_run.0).chain(deep_run.1..left.1) {
                            node(deep, i);
                        }
                    }
                    todo_rows.push((first, todo.len()));
                }
                // A row's pixel area, and whether the closed form's rounding is
                // within the bound there.
                let area = |j: usize| {
                    pixel_size(w, h).0 * (y_edge(j as f64, h) - y_edge(j as f64 + 1.0, h))
                };
                let closed = |j: usize| CAP_ROUNDING / area(j) <= f64::from(tol);
                if (j0..j1).any(closed) {
                    corners.compute(todo, todo_rows, j0, (w, h));
                }
                for j in j0..j1 {
                    let fy2 = row_extent(j, h).1;
                    let span = (j - j0) * w..(j - j0 + 1) * w;
                    let run = covered[j - j0];
                    let left = left_half(run, wq);
                    let (a, b) = todo_rows[j - j0];
                    let (area, closed) = (area(j), closed(j));
                    for &i in &todo[a..b] {
                        let p = span.start + i;
                        let rim = cols.far2[i] + fy2 >= 1.0;
                        hard += 1;
                        if closed {
                            // In closed form from the four corners: the covered
                            // area and ∫x, ∫y, ∫z over it (edge j − j0 is the
                            // row's top, the next its bottom).
                            let (top, bottom) = (j - j0, j - j0 + 1);
                            let (v00, v01) = (corners.get(bottom, i), corners.get(top, i));
                            let (v10, v11) = (corners.get(bottom, i + 1), corners.get(top, i + 1));
                            samples += 4;
                            let m: [f64; 4] = std::array::from_fn(|k| {
                                ((v11[k] - v01[k]) - (v10[k] - v00[k])) / area
                            });
                            if rim {
                                (cov[p], mx[p], my[p]) =
                                    (m[0].clamp(0.0, 1.0) as f32, m[1] as f32, m[2] as f32);
                            } else {
                                // x and y average to the centre's exactly.
                                cov[p] = 1.0;
                            }
                            mz[p] = m[3] as f32;
                            continue;
                        }
                        // Nodes: of the covered part for a rim pixel, of the whole
                        // square (with the √ map toward the rim) otherwise.
                        let mut a = [0.0f64; 4];
                        let mut emit = |x: f64, y: f64, z: f64, wt: f64| {
                            a[0] += wt;
                            a[1] += wt * x;
                            a[2] += wt * y;
                            a[3] += wt * z;
                            samples += 1;
                        };
                        let sq = square(i, j, w, h);
                        if rim {
                            hard_pixel_nodes(bare, sq, breaks, &mut emit);
                        } else {
                            uncrossed_pixel_nodes(bare, sq, &mut emit);
                        }
                        // Off the rim c = 1, and x and y average to the centre's
                        // exactly (not stored, see `Geometry`).
                        if rim {
                            (cov[p], mx[p], my[p]) =
                                (a[0].min(1.0) as f32, a[1] as f32, a[2] as f32);
                        } else {
                            cov[p] = 1.0;
                        }
                        mz[p] = a[3] as f32;
                    }
                    // The right half: the left's mirror image (m_x and m_y on
                    // the rim only).
                    let right = (left.1, run.1);
                    let rim_right = (left.1.max(inner[j - j0].1), run.1);
                    mirror_right(&mut cov[span.clone()], right, 0);
                    mirror_right(&mut mx[span.clone()], rim_right, 1 << 31);
                    mirror_right(&mut my[span.clone()], rim_right, 0);
                    mirror_right(&mut mz[span.clone()], right, 0);
                    mirror_right_bytes(&mut deep[span.clone()], right);
                }
                counters.add(samples, hard);
            },
        );
    if w == h {
        let mut total = 0;
        for slot in scratch {
            let mut s = slot.lock().unwrap_or_else(PoisonError::into_inner);
            let Scratch { skipped, cols, .. } = &mut *s;
            transpose_fix(g, w, cols, skipped);
            total += skipped.len();
            skipped.clear();
        }
        // Room in every worker's list for the whole frame's, whichever
        // bands it takes next time: no allocation in a warm frame.
        for slot in scratch {
            let mut s = slot.lock().unwrap_or_else(PoisonError::into_inner);
            s.skipped.reserve(total);
        }
    }
    // The bottom half is the top's mirror image, read from there.
    for j in hq..h {
        g.rows[j] = g.rows[h - 1 - j];
        g.inner[j] = g.inner[h - 1 - j];
    }
}

/// The part of a row's covered run (symmetric about the centre line) in
/// the first `wq` columns: the columns the geometry pass computes.
fn left_half(run: (usize, usize), wq: usize) -> (usize, usize) {
    (run.0, run.1.min(wq).max(run.0))
}

/// The node pixels (i, j) of a square image's top-left quarter that the
/// geometry pass left to their transposes (j, i) (see [`geometry_pass`]),
/// and their mirror images in the top right. `cols` is filled for the
/// image's width. Off the rim only z̄ is copied: there c = 1, and m's x
/// and y are the centre's and not stored (the rim test is symmetric to the
/// last bit, so a rim pixel's transpose is a rim pixel that took the
/// closed form or nodes).
fn transpose_fix(g: &mut Geometry, w: usize, cols: &Columns, skipped: &[(usize, usize)]) {
    for &(i, j) in skipped {
        let (p, t) = (j * w + i, i * w + j);
        let rim = cols.far2[i] + row_extent(j, w).1 >= 1.0;
        let (c, z) = if rim {
            (g.cov[t], g.mz[t])
        } else {
            (1.0, g.mz[t])
        };
        // The right half's copy too, unless the pixel is the middle column.
        let q = j * w + (w - 1 - i);
        for k in [p, q] {
            (g.cov[k], g.mz[k]) = (c, z);
        }
        if rim {
            let (x, y) = (-g.my[t], -g.mx[t]);
            (g.mx[p], g.my[p]) = (x, y);
            if q != p {
                (g.mx[q], g.my[q]) = (-x, y);
            }
        }
    }
}

/// `row[i] = row[W − 1 − i]` for i in from..to, W = `row.len()`, with the
/// sign bits flipped by `sign` (0 or `0x8000_0000`): the right half of a
/// row from its left half (from ≥ W/2, so the columns read lie left of
/// those written).
fn mirror_right(row: &mut [f32], (from, to): (usize, usize), sign: u32) {
    let w = row.len();
    if from < to {
        let (src, dst) = row.split_at_mut(from);
        reverse_f32(&mut dst[..to - from], &src[w - to..w - from], sign);
    }
}

/// [`mirror_right`] for bytes.
fn mirror_right_bytes(row: &mut [u8], (from, to): (usize, usize)) {
    let w = row.len();
    if from < to {
        let (src, dst) = row.split_at_mut(from);
        reverse_u8(&mut dst[..to - from], &src[w - to..w - from]);
    }
}

/// `dst[k] = src[n − 1 − k]` with the sign bits flipped by `sign`; compiled
/// per instruction set, where whole vectors are reversed by shuffles.
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
fn reverse_f32(dst: &mut [f32], src: &[f32], sign: u32) {
    for (d, &s) in dst.iter_mut().zip(src.iter().rev()) {
        *d = f32::from_bits(s.to_bits() ^ sign);
    }
}

/// `dst[k] = src[n − 1 − k]`.
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
fn reverse_u8(dst: &mut [u8], src: &[u8]) {
    for (d, &s) in dst.iter_mut().zip(src.iter().rev()) {
        *d = s;
    }
}

/// ∫₀ˣ∫₀ʸ √(1 − u² − v²) dv du for (x, y) inside the disk (signed: odd in
/// x and in y), in closed form: see [`cap_volume_nonneg`].
pub(super) fn cap_volume(x: f64, y: f64) -> f64 {
    x.signum() * y.signum() * cap_volume_nonneg(x.abs(), y.abs())
}

/// [`cap_volume`] for x, y ≥ 0 (x² + y² ≤ 1 up to rounding): with
/// s = √(1 − x² − y²),
///
///   F = [2xys + x(3 − x²)·atan(y/s) + y(3 − y²)·atan(x/s) − 2·atan(xy/s)] / 6
///
/// (differentiate twice: ∂²F/∂x∂y = s). The volume under the sphere over a
/// pixel wholly inside the disk is F's four-corner difference.
#[inline(always)]
fn cap_volume_nonneg(x: f64, y: f64) -> f64 {
    let s = (1.0 - x * x - y * y).max(0.0).sqrt();
    (2.0 * x * y * s
        + x * (3.0 - x * x) * atan2_nonneg(y, s)
        + y * (3.0 - y * y) * atan2_nonneg(x, s)
        - 2.0 * atan2_nonneg(x * y, s))
        / 6.0
}

/// Over the part of [0, x]×[0, y] inside the disk (signed, as integrals
/// from 0 are): its area and the integrals of u, v and √(1 − u² − v²), in
/// closed form. The region is the rectangle up to x₀ = min(x, √(1 − y²))
/// and, beyond it where the corner lies outside the disk, the strip under
/// the circle:
///
///   A  = x₀y + [½(u√(1−u²) + asin u)]_{x₀}^{x}
///   ∫u = x₀²y/2 + [−(1−u²)^{3/2}/3]_{x₀}^{x}
///   ∫v = x₀y²/2 + [(u − u³/3)/2]_{x₀}^{x}
///   ∫z = F(x₀, y) + [π/4·(u − u³/3)]_{x₀}^{x}
///
/// (F is [`cap_volume_nonneg`]; over the strip each column is a quarter
/// disk of radius √(1 − u²) and volume π/4·(1 − u²)). Inside the disk
/// x₀ = x and every bracket is exactly 0, so one branch-free formula
/// serves both cases, and a loop over corners vectorises
/// ([`corner_moments_rows`]). asin u is atan2(u, √(1 − u²)).
#[inline(always)]
fn corner_moments(x: f64, y: f64) -> [f64; 4] {
    let (sx, sy) = (x.signum(), y.signum());
    let (x, y) = (x.abs().min(1.0), y.abs().min(1.0));
    let x0 = (1.0 - y * y).max(0.0).sqrt().min(x);
    // √(1 − u²) with 1 − u² as (1 − u)(1 + u): no cancellation near u = 1,
    // where asin u is steep.
    let root = |u: f64| ((1.0 - u) * (1.0 + u)).max(0.0).sqrt();
    let seg = |u: f64, r: f64| 0.5 * (u * r + atan2_nonneg(u, r));
    let cube = |r: f64| r * r * r / 3.0;
    let poly = |u: f64| u - u * u * u / 3.0;
    let (r, r0) = (root(x), root(x0));
    let m = [
        x0 * y + (seg(x, r) - seg(x0, r0)),
        0.5 * x0 * x0 * y + (cube(r0) - cube(r)),
        0.5 * x0 * y * y + 0.5 * (poly(x) - poly(x0)),
        cap_volume_nonneg(x0, y) + std::f64::consts::FRAC_PI_4 * (poly(x) - poly(x0)),
    ];
    // The integrands 1 and z are even in u and v, u is odd in u, v in v.
    [sx * sy * m[0], sy * m[1], sx * m[2], sx * sy * m[3]]
}

/// [`corner_moments`] at (xs\[k\], ys\[k\]) into `out[k]`, for every k: one
/// pass, compiled per instruction set, so the corners are taken a vector
/// at a time.
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
fn corner_moments_rows(xs: &[f64], ys: &[f64], out: &mut [[f64; 4]]) {
    for ((o, &x), &y) in out.iter_mut().zip(xs).zip(ys) {
        *o = corner_moments(x, y);
    }
}

/// A bound on the rounding in a four-corner difference of [`cap_volume`]
/// (each value is below ⅓; its three arctangents are each within
/// [`ATAN2_NONNEG_ERROR`](crate::shade::ATAN2_NONNEG_ERROR), weighted by at most ⅓, and the rest is a few
/// ulp): divided by the pixel's area, the error of z̄ it allows.
pub(super) const CAP_ROUNDING: f64 = 4e-15;

/// Whether the plane a·N = 0 may cross the box of half sides (hx, hy) about
/// the centre (cx, cy, cz) on the sphere (Taylor about the centre, as in
/// `adaptive::classify_row`, with f32 rounding allowed for).
#[inline(always)]
fn may_cross(a: Vec3, (cx, cy, cz): (f32, f32, f32), (hx, hy): (f32, f32), far2: f32) -> bool {
    let cz = cz.max(1e-12);
    let g = a.x * cx + a.y * cy + a.z * cz;
    let t = a.z / cz;
    let (gx, gy) = (a.x - t * cx, a.y - t * cy);
    let z_min2 = (1.0 - far2).max(1e-30);
    let curvature = 0.5 * a.z.abs() * (hx * hx + hy * hy) / (z_min2 * z_min2.sqrt());
    let reach = (gx.abs() * hx + gy.abs() * hy + curvature) * 1.001 + 4e-6;
    // (A NaN anywhere counts as "may cross".)
    g.abs().partial_cmp(&reach) != Some(std::cmp::Ordering::Greater)
}

/// Bounds on a·N over the covered part of the pixel with x ∈ [x0, x1],
/// y ∈ [y0, y1]: by interval arithmetic over the box that holds every
/// normal there (z from its least to its largest value).
#[inline]
fn dot_range_box(a: Vec3, (x0, x1, y0, y1): (f64, f64, f64, f64)) -> (f64, f64) {
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (hx, hy) = (0.5 * (x1 - x0), 0.5 * (y1 - y0));
    let z_lo = (1.0 - far2(cx, cy, hx, hy)).max(0.0).sqrt();
    let z_hi = (1.0 - near2(cx, cy, hx, hy)).max(0.0).sqrt();
    let a = a.as_dvec3();
    let span = |k: f64, lo: f64, hi: f64| ((k * lo).min(k * hi), (k * lo).max(k * hi));
    let (gx, gy, gz) = (span(a.x, x0, x1), span(a.y, y0, y1), span(a.z, z_lo, z_hi));
    (gx.0 + gy.0 + gz.0, gx.1 + gy.1 + gz.1)
}

/// Whether a·N = 0 may hold somewhere on the covered part of the pixel
/// ([`dot_range_box`], widened by 1e-6). Weaker than [`may_cross`] inside
/// the disk, but it also decides pixels on the rim.
#[inline]
fn may_cross_box(a: Vec3, sq: (f64, f64, f64, f64)) -> bool {
    let (lo, hi) = dot_range_box(a, sq);
    let slack = 1e-6;
    lo <= slack && hi >= -slack
}

/// How far below (above) 0 a·N may reach over a pixel that the diffuse
/// pass still treats as lit (dark): the error that allows in D̄.
const CLIP_SLACK: f64 = 1e-9;

/// Whether max(0, a·N) over the covered part of the pixel may take both
/// signs of a·N by more than [`CLIP_SLACK`] ([`dot_range_box`]). If not,
/// D̄ = max(0, m·a) to within CLIP_SLACK: where a·N ≥ −ε everywhere,
/// max(0, a·N) − a·N lies in [0, ε] pointwise, so its mean lies within ε
/// of m·a and of max(0, m·a) (both at most the mean of max(0, a·N)); where
/// a·N ≤ ε, both are within [0, ε]. A terminator that only touches the
/// covered part, as the rim does when L = V, needs no nodes.
#[inline]
fn may_clip_box(a: Vec3, sq: (f64, f64, f64, f64)) -> bool {
    let (lo, hi) = dot_range_box(a, sq);
    // (A NaN counts as "may clip".)
    !(lo >= -CLIP_SLACK || hi <= CLIP_SLACK)
}

/// One row of the diffuse pass: max(0, m·L). `lm` is L as the stored m
/// sees it (L with y negated for a row read from its mirror image).
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
fn diffuse_row(lm: Vec3, (mx, my, mz): (&[f32], &[f32], &[f32]), out: &mut [f32]) {
    let w = out.len();
    let (mx, my, mz) = (&mx[..w], &my[..w], &mz[..w]);
    for i in 0..w {
        out[i] = (mx[i] * lm.x + my[i] * lm.y + mz[i] * lm.z).max(0.0);
    }
}

/// [`diffuse_row`] where m = (x_c, y_c, z̄) is known to hold the pixel
/// centre's x and y (see [`Columns::interior`]): only z̄ is read. The same
/// sum in the same order, so the same bits.
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
fn diffuse_row_interior(lm: Vec3, (xc, yc): (&[f32], f32), mz: &[f32], out: &mut [f32]) {
    let w = out.len();
    let (xc, mz) = (&xc[..w], &mz[..w]);
    for i in 0..w {
        out[i] = (xc[i] * lm.x + yc * lm.y + mz[i] * lm.z).max(0.0);
    }
}

/// `flag` set where the plane a·N = 0 may cross the covered pixel of the
/// row's run at centres `xc` (see [`may_cross`]).
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
fn crossing_row(
    a: Vec3,
    (xc, far2): (&[f32], &[f32]),
    (yc, fy2, half): (f32, f32, (f32, f32)),
    cov: &[f32],
    flag: &mut [u8],
) {
    let w = flag.len();
    let (xc, far2, cov) = (&xc[..w], &far2[..w], &cov[..w]);
    for i in 0..w {
        let x = xc[i];
        let cz = (1.0 - x * x - yc * yc).max(0.0).sqrt();
        flag[i] = u8::from((cov[i] > 0.0) & may_cross(a, (x, yc, cz), half, far2[i] + fy2));
    }
}

/// The squares of pixels `px` (i, j), as [`square`] gives them, into the
/// extents (x0, x1, y0, y1), and in `keep` whether a·N may clip each
/// ([`may_clip_box`]): one loop that vectorises.
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
fn clip_squares(
    a: Vec3,
    (w, h): (usize, usize),
    px: &[(u32, u32)],
    (x0, x1, y0, y1): (&mut [f64], &mut [f64], &mut [f64], &mut [f64]),
    keep: &mut [u8],
) {
    let n = px.len();
    let (x0, x1, y0, y1, keep) = (
        &mut x0[..n],
        &mut x1[..n],
        &mut y0[..n],
        &mut y1[..n],
        &mut keep[..n],
    );
    for k in 0..n {
        let sq = square_at((f64::from(px[k].0), f64::from(px[k].1)), (w, h));
        (x0[k], x1[k], y0[k], y1[k]) = sq;
        keep[k] = u8::from(may_clip_box(a, sq));
    }
}

/// The diffuse pass of one light: D̄ = max(0, m·L) where the terminator
/// does not cross the pixel, nodes where it does; `mask` says where it
/// may.
fn diffuse_pass(
    frame: &Frame,
    (geo, mask): (&Geometry, &TerminatorMask),
    (d, d_rows): (&mut [f32], &mut [(usize, usize)]),
    scratch: &[Mutex<Scratch>],
    counters: &Counters,
) {
    let (w, h) = (frame.width, frame.height);
    let Some(band) = diffuse_bands(frame, (geo, mask), true, counters) else {
        return;
    };
    d[..w * h]
        .par_chunks_mut(BAND * w)
        .zip(d_rows[..h].par_chunks_mut(BAND))
        .enumerate()
        .for_each(|(b, (out, rows))| {
            let mut s = thread_scratch(scratch);
            let j0 = b * BAND;
            band(DiffuseBand { d: out, rows }, j0, (j0 + BAND).min(h), &mut s);
        });
}

/// A band's part of a light's D̄ and of its stored columns (see
/// [`LightTerms::d`]).
struct DiffuseBand<'b> {
    d: &'b mut [f32],
    rows: &'b mut [Cols],
}

/// [`diffuse_pass`] a band at a time: the function that computes D̄ for
/// the rows j0..j1 into the band's part of the buffer, and each row's
/// interior columns that it stored into the band's part of `d_rows`
/// (`None`: the light is not directional). `full`: store D̄ at every
/// covered pixel; otherwise only on the rim and where the terminator
/// comes near (see [`LightTerms::d`]).
fn diffuse_bands<'a>(
    frame: &'a Frame,
    (geo, mask): (&'a Geometry, &'a TerminatorMask),
    full: bool,
    counters: &'a Counters,
) -> Option<impl Fn(DiffuseBand<'_>, usize, usize, &mut Scratch) + Sync + 'a> {
    let (w, h) = (frame.width, frame.height);
    let FrameLightKind::Directional { l, .. } = frame.lights[0].kind else {
        return None;
    };
    let (pw, ph) = pixel_size(w, h);
    let half = ((0.5 * pw) as f32, (0.5 * ph) as f32);
    // A crossed pixel's D̄ does not use the mean normal, so the geometry's
    // share of the error bound is free there: the rule gets half of it.
    let budget = 0.5 * f64::from(geo.key.map_or(0.0, |k| k.tol));
    let l64 = l.as_dvec3().normalize();
    Some(
        move |band: DiffuseBand<'_>, j0: usize, j1: usize, s: &mut Scratch| {
            let DiffuseBand {
                d: out,
                rows: d_rows,
            } = band;
            let mut clipped = 0u64;
            let (mut green_pixels, mut green_evaluations) = (0u64, 0u64);
            if s.cols.xc.len() != w {
                s.cols.fill(w);
            }
            s.flag.resize(w, 0);
            let mut hard = std::mem::take(&mut s.hard);
            hard.clear();
            s.clip_px.clear();
            let base = j0 * w;
            for j in j0..j1 {
                // Only the covered columns: D̄ is 0 elsewhere and not stored.
                let (i0, i1) = geo.rows[j];
                let (at, sy) = geo.stored_row(j, w);
                let yc = y_edge(j as f64 + 0.5, h) as f32;
                let fy2 = row_extent(j, h).1 as f32;
                let row = &mut out[(j - j0) * w + i0..(j - j0) * w + i1];
                let lm = Vec3::new(l.x, sy * l.y, l.z);
                // The rim pixels at both ends from the stored m, the rest
                // from z̄ and the centres: x_c, and m_y the stored row's y_c
                // (the geometry pass's values and rim test, exactly, as
                // `Geometry::inner` holds them).
                let (e0, e1) = geo.inner[j];
                // The interior is stored only where the crossing test may
                // overwrite it, unless `full`.
                let (n0, n1) = if full {
                    (e0, e1)
                } else {
                    mask.hull(j, (e0, e1))
                };
                d_rows[j - j0] = (n0, n1);
                for (a, b) in [(i0, e0), (e1, i1)] {
                    diffuse_row(
                        lm,
                        (
                            &geo.mx[at + a..at + b],
                            &geo.my[at + a..at + b],
                            &geo.mz[at + a..at + b],
                        ),
                        &mut row[a - i0..b - i0],
                    );
                }
                diffuse_row_interior(
                    lm,
                    (&s.cols.xc[n0..n1], geo.stored_centre_y(j)),
                    &geo.mz[at + n0..at + n1],
                    &mut row[n0 - i0..n1 - i0],
                );
                // The crossing test only where the terminator comes near;
                // the band's pixels it flags are then tried together.
                let Scratch {
                    flag,
                    cols,
                    clip_px,
                    ..
                } = &mut *s;
                mask.runs(j, (i0, i1), |a, b, near| {
                    if !near {
                        return;
                    }
                    let flag = &mut flag[..b - a];
                    crossing_row(
                        l,
                        (&cols.xc[a..b], &cols.far2_f32[a..b]),
                        (yc, fy2, half),
                        &geo.cov[at + a..at + b],
                        flag,
                    );
                    for_each_set(flag, |k| clip_px.push(((a + k) as u32, j as u32)));
                });
            }
            let Scratch {
                clip_px,
                clip_keep,
                clip,
                ..
            } = &mut *s;
            let n = clip_px.len();
            if clip_keep.len() < n {
                clip_keep.resize(n, 0);
            }
            clip_squares(l, (w, h), clip_px, clip.squares(n), &mut clip_keep[..n]);
            clip.rule(l64);
            for (k, &(i, j)) in clip_px.iter().enumerate() {
                if clip_keep[k] == 0 {
                    continue;
                }
                let (i, j) = (i as usize, j as usize);
                let v = &mut out[(j - j0) * w + i];
                let sq = clip.square(k);
                // The clipped second-order rule where its bound is within
                // budget, on the square or split; elsewhere (mostly where
                // the terminator meets the rim) Green's theorem, and nodes
                // only where that is refused.
                // (The square's own value, the common case, is taken here
                // rather than by a call that would return it.)
                let rule = match clip.get(k) {
                    Some((value, bound)) if bound <= budget => Some((value, 1)),
                    Some(first) => clipped_diffuse_split(l64, sq, budget, first),
                    None => None,
                };
                match rule {
                    Some((value, evaluations)) => {
                        *v = value as f32;
                        clipped += evaluations as u64;
                    }
                    None => match green::lit_average(l64, sq) {
                        Some((value, evaluations)) => {
                            *v = value as f32;
                            green_pixels += 1;
                            green_evaluations += evaluations;
                        }
                        None => {
                            hard.push((i, j, true));
                            *v = 0.0;
                        }
                    },
                }
            }
            let samples = integrate_hard_inline(frame, s, &hard, |x, y, z| {
                (x * l.x + y * l.y + z * l.z).max(0.0)
            });
            for (&(i, j, _), a) in hard.iter().zip(&s.acc) {
                out[j * w + i - base] = *a as f32;
            }
            // A clipped pixel is one closed-form evaluation, not a hard
            // pixel; one by Green's theorem is a hard pixel of a few.
            counters.add(
                samples + clipped + green_evaluations,
                hard.len() as u64 + green_pixels,
            );
            s.hard = hard;
        },
    )
}

/// Calls `f(k)` for every k with `flag[k] != 0`, in order, passing over
/// eight zero bytes at a time (most of a row's flags are 0).
#[inline]
fn for_each_set(flag: &[u8], mut f: impl FnMut(usize)) {
    let mut words = flag.chunks_exact(8);
    for (at, word) in (0..).step_by(8).zip(&mut words) {
        // One load and one test for eight bytes; the set ones in order.
        let mut bits = u64::from_le_bytes(word.try_into().expect("eight bytes"));
        while bits != 0 {
            let byte = (bits.trailing_zeros() / 8) as usize;
            f(at + byte);
            bits &= !(0xff << (8 * byte));
        }
    }
    let rest = words.remainder();
    for (k, &b) in (flag.len() - rest.len()..).zip(rest) {
        if b != 0 {
            f(k);
        }
    }
}

/// The first index k ≥ `from` with `flag[k] & mask != 0`, or `flag.len()`
/// if there is none, passing over eight bytes at a time.
#[inline]
fn next_marked(flag: &[u8], from: usize, mask: u8) -> usize {
    let spread = u64::from_le_bytes([mask; 8]);
    let mut k = from;
    while let Some(word) = flag.get(k..k + 8) {
        let hit = u64::from_le_bytes(word.try_into().expect("eight bytes")) & spread;
        if hit != 0 {
            return k + (hit.trailing_zeros() / 8) as usize;
        }
        k += 8;
    }
    k + flag
        .get(k..)
        .unwrap_or_default()
        .iter()
        .position(|&b| b & mask != 0)
        .unwrap_or(flag.len().saturating_sub(k))
}

/// A pixel's width and height in the image plane.
fn pixel_size(w: usize, h: usize) -> (f64, f64) {
    (
        x_edge(1.0, w) - x_edge(0.0, w),
        y_edge(0.0, h) - y_edge(1.0, h),
    )
}

/// z of the sphere's point over (x, y), 0 outside.
#[inline]
fn sphere_z(x: f64, y: f64) -> f32 {
    (1.0 - x * x - y * y).max(0.0).sqrt() as f32
}

/// Integrates a factor over the hard pixels `(i, j, crossed)` by nodes
/// (the hard-pixel rule where `crossed`, the uncrossed one elsewhere):
/// `s.acc[k]` gets the k-th pixel's (1/area)·∫ factor over its covered
/// part. `factor(nx, ny, nz, out)` evaluates a batch of normals. Returns
/// the number of nodes.
fn integrate_hard(
    frame: &Frame,
    s: &mut Scratch,
    hard: &[(usize, usize, bool)],
    factor: impl Fn(&[f32], &[f32], &[f32], &mut [f32]),
) -> u64 {
    let (w, h) = (frame.width, frame.height);
    let Scratch { nodes, acc, .. } = s;
    acc.clear();
    acc.resize(hard.len(), 0.0);
    let squares = hard
        .iter()
        .map(|&(i, j, crossed)| (square(i, j, w, h), crossed));
    nodes.integrate(frame, squares, |batch, owner, weight| {
        let n = batch.len();
        batch.r.resize(n, 0.0);
        factor(
            &batch.nx[..n],
            &batch.ny[..n],
            &batch.nz[..n],
            &mut batch.r[..n],
        );
        for k in 0..n {
            acc[owner[k]] += weight[k] * f64::from(batch.r[k]);
        }
    })
}

/// [`integrate_hard`] for a factor cheap enough to evaluate node by node
/// as the rule emits it (the diffuse one): no batch, the same sums in the
/// same order, so the same bits.
fn integrate_hard_inline(
    frame: &Frame,
    s: &mut Scratch,
    hard: &[(usize, usize, bool)],
    factor: impl Fn(f32, f32, f32) -> f32,
) -> u64 {
    let (w, h) = (frame.width, frame.height);
    let Scratch { breaks, acc, .. } = s;
    acc.clear();
    let mut nodes = 0u64;
    for &(i, j, crossed) in hard {
        let mut a = 0.0f64;
        let emit = |x: f64, y: f64, z: f64, wt: f64| {
            a += wt * f64::from(factor(x as f32, y as f32, z as f32));
            nodes += 1;
        };
        let sq = square(i, j, w, h);
        if crossed {
            hard_pixel_nodes(frame, sq, breaks, emit);
        } else {
            uncrossed_pixel_nodes(frame, sq, emit);
        }
        acc.push(a);
    }
    nodes
}

/// The specular pass of one light.
struct SpecPass<'a> {
    /// The one-light frame (lobe breaks for the node rule).
    frame: &'a Frame,
    model: Model,
    shininess: f32,
    /// The error bound on S̄ itself.
    tol: f32,
}

/// The gated specular factor at normal n: (N·L > 0)·lobe(N).
#[inline(always)]
fn spec_factor(
    lobe: impl Fn(Vec3, &HalfVector, f32) -> f32,
    l: Vec3,
    hv: &HalfVector,
    shininess: f32,
    n: Vec3,
) -> f32 {
    let s = lobe(n, hv, shininess);
    if n.dot(l) > 0.0 { s } else { 0.0 }
}

/// The lobe at the pixel centres `xs` of a row at height y, 0 outside the
/// disk, not gated by N·L: smooth across the terminator (n ≥ `KINK_BELOW`
/// on this path), so the smooth-pixel rule holds for a pixel on either side
/// whose stencil reaches over it; [`spec_pixels`] gates each pixel. `near`:
/// take the lobe by `pow_1m_near` (see `SpecPass::near`); `int`: an
/// integer exponent that [`pow_1m_int`] takes, which then takes the power.
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
fn spec_row(
    (model, near, int): (Model, bool, Option<u32>),
    hv: &HalfVector,
    shininess: f32,
    (xs, y): (&[f32], f32),
    out: &mut [f32],
) {
    if let Some(k) = int {
        // d = 1 − cos α (1 off the disk: a factor of 0), then the power.
        if !hv.defined {
            // No H (L = −V): the lobes are 0.
            out.fill(0.0);
            return;
        }
        let identity = |d: f32, _: f32| d;
        match model {
            Model::Phong => centre_row(|n| phong_by(n, hv, shininess, identity), (xs, y), 1.0, out),
            _ => centre_row(
                |n| blinn_phong_by(n, hv, shininess, identity),
                (xs, y),
                1.0,
                out,
            ),
        }
        pow_1m_int(out, k);
        return;
    }
    by_lobe!(model, near, |lobe| {
        centre_row(|n| lobe(n, hv, shininess), (xs, y), 0.0, out);
    });
}

/// `f(N)` at the centres `xs` of a row at height y, `off` off the disk
/// (for the lobe 0; for [`pow_1m_int`]'s input d = 1 − cos α, 1, a factor
/// of 0).
#[inline(always)]
fn centre_row(f: impl Fn(Vec3) -> f32, (xs, y): (&[f32], f32), off: f32, out: &mut [f32]) {
    for (v, &x) in out.iter_mut().zip(xs) {
        let r2 = x * x + y * y;
        let n = Vec3::new(x, y, (1.0 - r2).max(0.0).sqrt());
        let s = f(n);
        *v = if r2 <= 1.0 { s } else { off };
    }
}

/// One row of the specular pass over pixel columns of the cull range: the
/// smooth rule's value (of the ungated lobe, see [`spec_row`]) where the
/// pixel's stencil is clean and its estimate small and the pixel is lit,
/// 0 where it is dark; a pixel the terminator may cross, or a lit or rim
/// one whose rule is not clean, gets 0 with `flag` set if it is covered.
/// `near`: whether the terminator may come near the run (its pixels are
/// tested for a crossing only then; elsewhere the centre's side holds for
/// the whole pixel).
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
fn spec_pixels(
    l: Vec3,
    (xc, far2): (&[f32], &[f32]),
    (yc, fy2, half, tol): (f32, f32, (f32, f32), f32),
    (deep, cov): (&[u8], &[f32]),
    (val, err): (&[f32], &[f32]),
    (out, flag): (&mut [f32], &mut [u8]),
    near: bool,
) {
    let n = out.len();
    let (xc, far2, deep, cov, val, err, flag) = (
        &xc[..n],
        &far2[..n],
        &deep[..n],
        &cov[..n],
        &val[..n],
        &err[..n],
        &mut flag[..n],
    );
    // `&`, not `&&`, and selects by bits: every operand is read, so no
    // masked loads (slow on AMD processors). Dark for certain only on a
    // pixel wholly inside the disk: a rim pixel's centre may lie off the
    // sphere.
    let lit = |x: f32, cz: f32| x * l.x + yc * l.y + cz * l.z > 0.0;
    if !near {
        for k in 0..n {
            let x = xc[k];
            let lit = lit(x, (1.0 - x * x - yc * yc).max(0.0).sqrt());
            let clean = (deep[k] == 1) & (err[k] <= tol);
            out[k] = keep_if(val[k], clean & lit);
            flag[k] = u8::from(!clean & (lit | (cov[k] < 1.0)) & (cov[k] > 0.0));
        }
        return;
    }
    for k in 0..n {
        let x = xc[k];
        let cz = (1.0 - x * x - yc * yc).max(0.0).sqrt();
        let lit = lit(x, cz);
        let crossed = may_cross(l, (x, yc, cz), half, far2[k] + fy2);
        let clean = (deep[k] == 1) & (err[k] <= tol) & !crossed;
        out[k] = keep_if(val[k], clean & lit);
        flag[k] = u8::from(!clean & (lit | crossed | (cov[k] < 1.0)) & (cov[k] > 0.0));
    }
}

impl SpecPass<'_> {
    fn run(
        &self,
        (geo, mask): (&Geometry, &TerminatorMask),
        (out, s_cols): (&mut [f32], &mut Vec<(usize, usize)>),
        scratch: &[Mutex<Scratch>],
        counters: &Counters,
    ) {
        self.cull_columns(s_cols);
        if let Some(band) = self.bands((geo, mask), s_cols, counters) {
            let (w, h) = (self.frame.width, self.frame.height);
            for_bands(out, w, h, scratch, band);
        }
    }

    /// Whether the lobe may be taken by `pow_1m_near`: the factor it drops
    /// is below the pass's cull level, [`SPEC_CULL`] of its bound (the
    /// frame's own `near` is for the frame's level, which is another).
    fn near(&self) -> bool {
        self.frame.lights[0].specular && near_suffices(f64::from(self.shininess), self.cull())
    }

    /// The cull level: [`SPEC_CULL`] of the pass's bound.
    fn cull(&self) -> f64 {
        f64::from(self.tol * SPEC_CULL)
    }

    /// Where the factor can exceed [`SPEC_CULL`] of the bound, for a
    /// directional light: the lobe located at that cull level (its peak
    /// and cull radius, `f64::INFINITY` if unbounded; None: no lobe).
    fn reach(&self) -> Option<Option<Lobe>> {
        let light = &self.frame.lights[0];
        let FrameLightKind::Directional { hv, .. } = light.kind else {
            return None;
        };
        let cull = self.cull();
        Some(hv.defined.then(|| {
            let mut lobe = lobe_bounds(
                self.model,
                f64::from(self.shininess),
                f64::from(hv.c2),
                cull,
                hv.h.as_dvec3(),
                &light.kind,
            );
            lobe.cull_radius = lobe.cull_radius.or(Some(f64::INFINITY));
            lobe
        }))
    }

    /// Per band, the columns whose pixels reach into the cull disk (for
    /// the band's rows); S̄ is 0 outside them. Left as it is for a light
    /// that is not directional.
    fn cull_columns(&self, s_cols: &mut Vec<(usize, usize)>) {
        let Some(reach) = self.reach() else { return };
        let (w, h) = (self.frame.width, self.frame.height);
        let pw = pixel_size(w, h).0;
        let band_cols = |j0: usize, j1: usize| {
            let Some(Lobe {
                peak: (px, py),
                cull_radius: Some(r),
                ..
            }) = reach
            else {
                return (0, 0);
            };
            let (yb, yt) = (y_edge(j1 as f64, h), y_edge(j0 as f64, h));
            let dy = if py > yt {
                py - yt
            } else if py < yb {
                yb - py
            } else {
                0.0
            };
            if dy > r {
                return (0, 0);
            }
            let half_x = (r * r - dy * dy).sqrt();
            let col = |x: f64| ((x + 1.1) / pw).floor();
            (
                col(px - half_x).max(0.0).min(w as f64) as usize,
                (col(px + half_x) + 1.0).clamp(0.0, w as f64) as usize,
            )
        };
        s_cols.clear();
        s_cols.extend((0..h.div_ceil(BAND)).map(|b| band_cols(b * BAND, ((b + 1) * BAND).min(h))));
    }

    /// The pass a band at a time, over the columns [`Self::cull_columns`]
    /// gave (`None`: the light is not directional).
    fn bands<'a>(
        &'a self,
        (geo, mask): (&'a Geometry, &'a TerminatorMask),
        s_cols: &'a [(usize, usize)],
        counters: &'a Counters,
    ) -> Option<impl Fn(&mut [f32], usize, usize, &mut Scratch) + Sync + 'a> {
        let frame = self.frame;
        let (w, h) = (frame.width, frame.height);
        let FrameLightKind::Directional { l, hv } = frame.lights[0].kind else {
            return None;
        };
        let (model, n) = (self.model, self.shininess);
        let near = self.near();
        let int = int_exponent(n);
        let (pw, ph) = pixel_size(w, h);
        let (hx, hy) = (0.5 * pw, 0.5 * ph);
        let reach = self.reach()?;
        let half = (hx as f32, hy as f32);
        Some(
            move |out: &mut [f32], j0: usize, j1: usize, s: &mut Scratch| {
                let Some(lobe) = reach else { return };
                let ((px, py), r) = (lobe.peak, lobe.cull_radius.unwrap_or(f64::INFINITY));
                let pz = f64::from(hv.h.z);
                let (c0, c1) = s_cols[j0 / BAND];
                if c0 >= c1 {
                    return;
                }
                // The centres the stencils of those columns read.
                let (g0, g1) = (c0.saturating_sub(HALO), (c1 + HALO).min(w));
                let gw = g1 - g0;
                let rows = j1 - j0 + 2 * HALO;
                let mut hard = std::mem::take(&mut s.hard);
                hard.clear();
                let Scratch {
                    grid,
                    val,
                    err,
                    flag,
                    cols,
                    xs,
                    spans,
                    ..
                } = &mut *s;
                grid.resize(rows * gw, 0.0);
                spans.clear();
                let x0 = x_edge(g0 as f64 + 0.5, w);
                centre_row_x(x0, pw, gw, xs);
                let mut samples = 0;
                for rr in 0..rows {
                    let jj = (j0 + rr) as isize - HALO as isize;
                    let row = &mut grid[rr * gw..(rr + 1) * gw];
                    // Only the row's part of the cap is evaluated: outside
                    // it the factor is below the cull level, and 0 stands
                    // in for it in the stencils.
                    let (a, b) = if jj >= 0 && (jj as usize) < h {
                        let y = y_edge(jj as f64 + 0.5, h);
                        let (a, b) = lobe.row_centres(y, (x0, pw, gw)).unwrap_or((0, gw));
                        let (xs, y) = (&xs[a..b], y as f32);
                        let lobe_by = (model, near, int);
                        spec_row(lobe_by, &hv, n, (xs, y), &mut row[a..b]);
                        (a, b)
                    } else {
                        (0, 0)
                    };
                    row[..a].fill(0.0);
                    row[b..].fill(0.0);
                    samples += (b - a) as u64;
                    spans.push((a, b));
                }
                let base = j0 * w;
                if cols.xc.len() != w {
                    cols.fill(w);
                }
                val.resize(gw, 0.0);
                err.resize(gw, 0.0);
                flag.resize(w, 0);
                for j in j0..j1 {
                    let cy = y_edge(j as f64 + 0.5, h);
                    let rr = j - j0 + HALO;
                    let (ny2, fy2) = row_extent(j, h);
                    // The band's columns that the row covers: nothing outside
                    // them is read, so nothing is written there.
                    let (i0, i1) = geo.rows[j];
                    let (r0, r1) = (c0.max(i0), c1.min(i1));
                    if r0 >= r1 {
                        continue;
                    }
                    // Within them, S̄ can be non-zero only where the
                    // stencil reads a centre of the cap: the grid rows'
                    // cap runs, joined over the stencil's rows and widened
                    // by its reach (the cap's image is convex, so every
                    // pixel square that meets it is in there). S̄ is 0
                    // elsewhere, as the rule of zeros would give it.
                    let (lo, hi) = spans[rr - HALO..=rr + HALO]
                        .iter()
                        .filter(|(a, b)| a < b)
                        .fold((usize::MAX, 0), |(lo, hi), &(a, b)| (lo.min(a), hi.max(b)));
                    let (q0, q1) = if lo < hi {
                        let q0 = (g0 + lo.saturating_sub(HALO)).clamp(r0, r1);
                        (q0, (g0 + hi + HALO).clamp(q0, r1))
                    } else {
                        (r0, r0)
                    };
                    let row = j * w - base;
                    out[row + r0..row + q0].fill(0.0);
                    out[row + q1..row + r1].fill(0.0);
                    let (r0, r1) = (q0, q1);
                    if r0 >= r1 {
                        continue;
                    }
                    stencil_row(grid, gw, rr, (r0 - g0, r1 - g0), val, err);
                    let at = geo.stored_row(j, w).0;
                    mask.runs(j, (r0, r1), |a, b, near| {
                        spec_pixels(
                            l,
                            (&cols.xc[a..b], &cols.far2_f32[a..b]),
                            (cy as f32, fy2 as f32, half, self.tol * SPEC_RULE),
                            (&geo.deep[at + a..at + b], &geo.cov[at + a..at + b]),
                            (&val[a - g0..b - g0], &err[a - g0..b - g0]),
                            (
                                &mut out[j * w + a - base..j * w + b - base],
                                &mut flag[a - r0..b - r0],
                            ),
                            near,
                        );
                    });
                    for_each_set(&flag[..r1 - r0], |k| {
                        let i = r0 + k;
                        let p = at + i;
                        let cx = x_edge(i as f64 + 0.5, w);
                        // Every normal over the pixel lies farther than the cull
                        // radius from the peak normal H, in 3-D: the lobe bounds
                        // hold for |N − H| (the image distance is its shadow),
                        // and near the rim z alone keeps N far from H.
                        let (ex, ey) = (
                            ((cx - px).abs() - hx).max(0.0),
                            ((cy - py).abs() - hy).max(0.0),
                        );
                        let z_lo = (1.0 - (cols.far2[i] + fy2)).max(0.0).sqrt();
                        let z_hi = (1.0 - (cols.near2[i] + ny2)).max(0.0).sqrt();
                        let ez = (z_lo - pz).max(pz - z_hi).max(0.0);
                        if ex * ex + ey * ey + ez * ez > r * r {
                            return;
                        }
                        let centre = (cx as f32, cy as f32, sphere_z(cx, cy));
                        let fp = (cols.far2[i] + fy2) as f32;
                        // A rim pixel needs the rule that clips to the disk.
                        let crossed = geo.cov[p] < 1.0
                            || (may_cross(l, centre, half, fp)
                                && may_cross_box(l, square(i, j, w, h)));
                        hard.push((i, j, crossed));
                    });
                }
                samples += integrate_hard(frame, s, &hard, |x, y, z, f| {
                    by_lobe!(model, near, |lobe| {
                        for k in 0..f.len() {
                            f[k] = spec_factor(lobe, l, &hv, n, Vec3::new(x[k], y[k], z[k]));
                        }
                    });
                });
                for (&(i, j, _), a) in hard.iter().zip(&s.acc) {
                    out[j * w + i - base] = *a as f32;
                }
                counters.add(samples, hard.len() as u64);
                s.hard = hard;
            },
        )
    }
}

/// Lo̅ = bg·(1 − c) + A·c + Σ kd_l ⊙ D̄_l + ks_l ⊙ S̄_l, per pixel: the
/// background alone outside each row's covered columns, each S̄ only over
/// its band's columns (every term is 0 elsewhere, so the sum is the same).
fn recombine(frame: &Frame, geo: &Geometry, lights: &[LightTerms], film: &mut Film) {
    let (w, h) = (frame.width, frame.height);
    film.pixels_mut()[..w * h]
        .par_chunks_mut(BAND * w)
        .enumerate()
        .for_each(|(band, out)| {
            let mut acc = [[0.0f32; RECOMBINE_CHUNK]; 3];
            for (r, row) in out.chunks_mut(w).enumerate() {
                let j = band * BAND + r;
                let (i0, i1) = geo.rows[j];
                fill_rgb(&mut row[..i0], frame.background);
                fill_rgb(&mut row[i1..], frame.background);
                let spec = |t: &LightTerms| {
                    let (c0, c1) = t.s_cols.get(band).copied().unwrap_or((0, w));
                    (c0.clamp(i0, i1), c1.clamp(i0, i1))
                };
                let at = (j * w, geo.stored_row(j, w).0, i0);
                recombine_span(frame, geo, lights, &spec, at, &mut acc, &mut row[i0..i1]);
            }
        });
}

/// One band of the recombination for one light: the film's rows j0.. (as
/// many as `out` holds) from c, D̄ and S̄. The buffers `d` and `s` hold the
/// rows from `origin` on (0 for whole buffers, j0 for a band's own), and
/// `d_rows` the band's rows' stored interior columns; elsewhere in the
/// interior D̄ is taken from z̄ and the centres `xc` (see
/// [`LightTerms::d`]). `only`: rewrite just these columns, the film
/// holding the rest already. `store`: D̄ is being reused (the film is
/// rewritten from cached terms): store it over the whole interior. Returns
/// the pixels written. Dispatched on the processor's features once a
/// band; what it calls is inlined into it.
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
fn recombine_band_one(
    frame: &Frame,
    (geo, xc): (&Geometry, &[f32]),
    (d, d_rows, s): (&mut [f32], &mut [Cols], &[f32]),
    (s_cols, origin): (&[Cols], usize),
    (band, only, store): (usize, Option<Cols>, bool),
    out: &mut [[f32; 3]],
) -> usize {
    let w = frame.width;
    let j0 = band * BAND;
    let fl = &frame.lights[0];
    let FrameLightKind::Directional { l, .. } = fl.kind else {
        unreachable!("`covers` admits directional lights only")
    };
    let mut written = 0;
    for (r, row) in out.chunks_mut(w).enumerate() {
        let j = j0 + r;
        let (i0, i1) = geo.rows[j];
        let (c0, c1) = s_cols.get(band).copied().unwrap_or((0, w));
        let spec = (c0.clamp(i0, i1), c1.clamp(i0, i1));
        let inner = geo.inner[j];
        let (a, b) = match only {
            // Only columns that cover the disk can change.
            Some((a, b)) => (a.clamp(i0, i1), b.clamp(i0, i1)),
            None => {
                fill_rgb(&mut row[..i0], frame.background);
                fill_rgb(&mut row[i1..], frame.background);
                written += w - (i1 - i0);
                (i0, i1)
            }
        };
        if a < b {
            let (geo_start, sy) = geo.stored_row(j, w);
            // D̄ off the stored columns, as `diffuse_bands` would store it.
            let lit = Lit {
                xc,
                mz: &geo.mz[geo_start..geo_start + w],
                lm: Vec3::new(l.x, sy * l.y, l.z),
                yc: geo.stored_centre_y(j),
            };
            let row_start = (j - origin) * w;
            if store {
                // The rest of the interior's D̄ too, from now on: it is
                // reused, and the next recombination reads it.
                let ((e0, e1), (n0, n1)) = (inner, d_rows[r]);
                for (p, q) in [(e0, n0), (n1, e1)] {
                    if p < q {
                        let dst = &mut d[row_start + p..row_start + q];
                        diffuse_row_interior(lit.lm, (&xc[p..q], lit.yc), &lit.mz[p..q], dst);
                    }
                }
                d_rows[r] = inner;
            }
            let at = (row_start, geo_start, a);
            let runs = [spec, inner, d_rows[r]];
            recombine_one(frame, fl, geo, (d, s), (runs, lit), at, &mut row[a..b]);
            written += b - a;
        }
    }
    written
}

/// A run of columns, a..b.
type Cols = (usize, usize);

/// What D̄ is where it is not stored: max(0, m·L) with m = (x_c, y_c, z̄)
/// of a row whose centres are `xc` and `mz` its stored z̄, in
/// [`diffuse_row_interior`]'s order.
#[derive(Clone, Copy)]
struct Lit<'a> {
    xc: &'a [f32],
    mz: &'a [f32],
    /// L, with L_y's sign the row's (see [`Geometry::stored_row`]).
    lm: Vec3,
    /// The stored row's centre y.
    yc: f32,
}

/// Where a run of pixels takes D̄ from.
#[derive(Clone, Copy)]
enum Diffuse<'a> {
    /// No diffuse term.
    Off,
    /// The buffer (as long as the run).
    Stored(&'a [f32]),
    /// From z̄: x_c and z̄ of the run (as long as it), L_x, y_c·L_y and
    /// L_z, by reference to the row's: packed anew for each run, they
    /// cost a store-forwarding stall on every run (two 4-byte stores
    /// read back by one 8-byte load).
    Lit(&'a [f32], &'a [f32], &'a (f32, f32, f32)),
}

/// [`recombine_span`] for one light, the common case: each pixel's three
/// channels straight from c, D̄ and S̄ into the film, with no channel-major
/// staging. The sums are formed in the same order, so the bits are the
/// same. D̄ is read over the rim and the stored columns (n0, n1) of the
/// interior (e0, e1), and taken from `lit` over the rest of it.
#[inline(always)]
fn recombine_one(
    frame: &Frame,
    fl: &FrameLight,
    geo: &Geometry,
    (d_buf, s_buf): (&[f32], &[f32]),
    (runs, lit): ([Cols; 3], Lit<'_>),
    (row_start, geo_start, i0): (usize, usize, usize),
    out: &mut [[f32; 3]],
) {
    let [(s0, s1), (e0, e1), (n0, n1)] = runs;
    let n = out.len();
    let cov = &geo.cov[geo_start + i0..geo_start + i0 + n];
    let d = if fl.diffuse {
        &d_buf[row_start + i0..row_start + i0 + n]
    } else {
        &[]
    };
    // The columns where S̄ is added, and the interior ones (c = 1, not
    // read), relative to i0 (empty if none).
    let rel = |(a, b): (usize, usize)| {
        let (a, b) = (a.clamp(i0, i0 + n) - i0, b.clamp(i0, i0 + n) - i0);
        (a, b.max(a))
    };
    let (k0, k1) = if fl.specular { rel((s0, s1)) } else { (0, 0) };
    let (c0, c1) = rel((e0, e1));
    let (m0, m1) = rel((n0, n1));
    let base = (frame.background, frame.ambient);
    let (kd, ks) = (fl.kd, fl.ks);
    let lit_l = (lit.lm.x, lit.yc * lit.lm.y, lit.lm.z);
    let mut cuts = [0, k0, k1, c0, c1, m0, m1, n];
    cuts.sort_unstable();
    for seg in cuts.windows(2) {
        let (a, b) = (seg[0], seg[1]);
        if a >= b {
            continue;
        }
        let interior = c0 <= a && b <= c1;
        let c: &[f32] = if interior { &[] } else { &cov[a..b] };
        let dd = if d.is_empty() {
            Diffuse::Off
        } else if interior && !(m0 <= a && b <= m1) {
            let (p, q) = (i0 + a, i0 + b);
            Diffuse::Lit(&lit.xc[p..q], &lit.mz[p..q], &lit_l)
        } else {
            Diffuse::Stored(&d[a..b])
        };
        let ss = if k0 <= a && b <= k1 {
            &s_buf[row_start + i0 + a..row_start + i0 + b]
        } else {
            &[]
        };
        recombine_run(base, (kd, ks), (c, dd, ss), &mut out[a..b]);
    }
}

/// One light's pixels: bg + c·(A − bg), plus kd ⊙ D̄ unless `d` is off,
/// plus ks ⊙ S̄ if `s` is not empty (each as long as `out` otherwise);
/// `cov` empty: c = 1 (the interior: bg + (A − bg), the same bits as
/// reading a 1, without reading it).
#[inline(always)]
fn recombine_run(
    (bg, a): ([f32; 3], [f32; 3]),
    (kd, ks): ([f32; 3], [f32; 3]),
    (cov, d, s): (&[f32], Diffuse<'_>, &[f32]),
    out: &mut [[f32; 3]],
) {
    let ab = [a[0] - bg[0], a[1] - bg[1], a[2] - bg[2]];
    if is_grey(bg) && is_grey(ab) && is_grey(kd) && is_grey(ks) {
        // Every channel the same sum of the same values: one channel,
        // written three times (the same bits, a third of the arithmetic
        // and no shuffles of three channels into one).
        let base = |c: f32| bg[0] + c * ab[0];
        if cov.is_empty() {
            let one = base(1.0);
            recombine_grey(|_| one, (kd[0], ks[0]), (d, s), out);
        } else {
            let n = out.len().min(cov.len());
            let (out, cov) = (&mut out[..n], &cov[..n]);
            recombine_grey(|k| base(cov[k]), (kd[0], ks[0]), (d, s), out);
        }
        return;
    }
    let base = |c: f32| [bg[0] + c * ab[0], bg[1] + c * ab[1], bg[2] + c * ab[2]];
    if cov.is_empty() {
        let one = base(1.0);
        recombine_loops(|_| one, (kd, ks), (d, s), out);
    } else {
        let n = out.len().min(cov.len());
        let (out, cov) = (&mut out[..n], &cov[..n]);
        recombine_loops(|k| base(cov[k]), (kd, ks), (d, s), out);
    }
}

/// [`recombine_run`]'s loops, with the pixel's base colour from `base`.
#[inline(always)]
fn recombine_loops(
    base: impl Fn(usize) -> [f32; 3],
    (kd, ks): ([f32; 3], [f32; 3]),
    ds: (Diffuse<'_>, &[f32]),
    out: &mut [[f32; 3]],
) {
    for_each_pixel(ds, out, |k, d, s| {
        let b = base(k);
        std::array::from_fn(|q| add_terms(b[q], (kd[q], ks[q]), (d, s)))
    });
}

/// [`recombine_loops`] where every channel of the base colour and of kd
/// and ks is the same: one channel's sum, written to all three.
#[inline(always)]
fn recombine_grey(
    base: impl Fn(usize) -> f32,
    kds: (f32, f32),
    ds: (Diffuse<'_>, &[f32]),
    out: &mut [[f32; 3]],
) {
    for_each_pixel(ds, out, |k, d, s| [add_terms(base(k), kds, (d, s)); 3]);
}

/// (b + kd·D̄) + ks·S̄ in that order, each term only if it is there.
#[inline(always)]
fn add_terms(b: f32, (kd, ks): (f32, f32), (d, s): (Option<f32>, Option<f32>)) -> f32 {
    let v = d.map_or(b, |d| b + kd * d);
    s.map_or(v, |s| v + ks * s)
}

/// `out[k] = px(k, D̄, S̄)` for every pixel, D̄ where `d` is not off, S̄
/// where its buffer covers `out` (`None` where it is empty): one loop for
/// each of the six cases, so that none branches and each vectorises.
#[inline(always)]
fn for_each_pixel(
    (d, s): (Diffuse<'_>, &[f32]),
    out: &mut [[f32; 3]],
    px: impl Fn(usize, Option<f32>, Option<f32>) -> [f32; 3],
) {
    let n = out.len();
    match d {
        Diffuse::Stored(d) => {
            let d = &d[..n];
            with_spec(s, out, |k| Some(d[k]), px);
        }
        Diffuse::Lit(xc, mz, &(lx, yl, lz)) => {
            let (xc, mz) = (&xc[..n], &mz[..n]);
            // `diffuse_row_interior`'s sum, in its order.
            let d = |k: usize| Some((xc[k] * lx + yl + mz[k] * lz).max(0.0));
            with_spec(s, out, d, px);
        }
        Diffuse::Off => with_spec(s, out, |_| None, px),
    }
}

/// [`for_each_pixel`]'s loops for one source of D̄: with S̄ if `s` covers
/// `out`, without it otherwise.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn with_spec(
    s: &[f32],
    out: &mut [[f32; 3]],
    d: impl Fn(usize) -> Option<f32>,
    px: impl Fn(usize, Option<f32>, Option<f32>) -> [f32; 3],
) {
    let n = out.len();
    if s.len() >= n {
        let s = &s[..n];
        for k in 0..n {
            out[k] = px(k, d(k), Some(s[k]));
        }
    } else {
        for k in 0..n {
            out[k] = px(k, d(k), None);
        }
    }
}

/// Pixels per channel-major chunk of the recombination.
const RECOMBINE_CHUNK: usize = 256;

/// Recombines the pixels `out` of one row from column `i0` on, the row
/// starting at index `row_start` in the term buffers and `geo_start` in
/// the geometry's; `spec(t)` is the column range where light t's S̄ is
/// added.
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
fn recombine_span(
    frame: &Frame,
    geo: &Geometry,
    lights: &[LightTerms],
    spec: &dyn Fn(&LightTerms) -> (usize, usize),
    (row_start, geo_start, i0): (usize, usize, usize),
    acc: &mut [[f32; RECOMBINE_CHUNK]; 3],
    out: &mut [[f32; 3]],
) {
    let (a, bg) = (frame.ambient, frame.background);
    // In chunks, channel-major, so each light's sum vectorises; then
    // interleaved into the film.
    const CHUNK: usize = RECOMBINE_CHUNK;
    for (c0, out) in (0..out.len()).step_by(CHUNK).zip(out.chunks_mut(CHUNK)) {
        let n = out.len();
        // This chunk's columns, and where they sit in the buffers.
        let (col0, col1) = (i0 + c0, i0 + c0 + n);
        let at = geo_start + col0;
        let cov = &geo.cov[at..at + n];
        for (k, acc) in acc.iter_mut().enumerate() {
            let (bgk, ak) = (bg[k], a[k]);
            for (v, &c) in acc[..n].iter_mut().zip(cov) {
                *v = bgk + c * (ak - bgk);
            }
        }
        for (fl, t) in frame.lights.iter().zip(lights) {
            let (s0, s1) = spec(t);
            let (s0, s1) = (s0.clamp(col0, col1), s1.clamp(col0, col1));
            for (on, coef, buf, (k0, k1)) in [
                (fl.diffuse, fl.kd, &t.d, (col0, col1)),
                (fl.specular, fl.ks, &t.s, (s0, s1)),
            ] {
                if !on || k0 >= k1 {
                    continue;
                }
                let src = &buf[row_start + k0..row_start + k1];
                for (acc, &ck) in acc.iter_mut().zip(&coef) {
                    let acc = &mut acc[k0 - col0..k1 - col0];
                    for (v, &x) in acc.iter_mut().zip(src) {
                        *v += ck * x;
                    }
                }
            }
        }
        for (i, px) in out.iter_mut().enumerate() {
            *px = [acc[0][i], acc[1][i], acc[2][i]];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{PixelMode, RenderSettings, Renderer, Scene};
    use super::*;
    use crate::shade::Light;

    /// The terms after one render of [`scene`] at these settings.
    fn rendered(settings: &RenderSettings) -> Terms {
        let mut frame = Frame::empty();
        frame.prepare(&scene(), settings);
        let mut terms = Terms::default();
        let mut film = Film::new(settings.width, settings.height);
        terms.render(&frame, true, &mut film);
        terms
    }

    fn scene() -> Scene {
        let mut s = Scene {
            model: Model::BlinnPhong,
            lights: vec![
                Light::directional(Vec3::ONE, Vec3::ONE).expect("valid"),
                Light::directional(Vec3::new(-1.0, 0.2, 0.5), Vec3::new(0.3, 0.5, 0.9))
                    .expect("valid"),
            ],
            ..Scene::default()
        };
        s.material.shininess = 60.0;
        s.material.kd = 0.5;
        s
    }

    /// The cull's share of S̄'s bound, times what a culled centre can cost
    /// a pixel (the stencil's Σ|weight|), leaves the smooth rule its share.
    #[test]
    fn the_cull_and_the_rule_share_the_specular_bound() {
        // The stencil's Σ|weight|, by impulses of either sign at each centre
        // of a 5×5 grid (the rule floors its value at 0, so one of the two
        // gives the weight's size).
        let (gw, rows) = (2 * HALO + 1, 2 * HALO + 1);
        let mut sum = 0.0f64;
        for at in 0..gw * rows {
            let mut size = 0.0f32;
            for sign in [1.0f32, -1.0] {
                let mut g = vec![0.0f32; gw * rows];
                g[at] = sign;
                let (mut value, mut err) = (vec![0.0f32; gw], vec![0.0f32; gw]);
                smooth_rule_row_first(&g, (gw, HALO), (HALO, HALO + 1), &mut value, &mut err);
                size = size.max(value[HALO]);
            }
            sum += f64::from(size);
        }
        // The centre's own weight, and twelve neighbours' small ones.
        assert!((1.0..1.03).contains(&sum), "Σ|weight| = {sum}");
        // What a culled centre can cost a pixel, and the rule's share.
        let rule = f64::from(SPEC_RULE);
        assert!(rule + sum * f64::from(SPEC_CULL) <= 1.0, "{sum}");
        assert!(rule > 0.5 && SPEC_CULL > 0.0);
    }

    /// An integer exponent that `pow_1m_int` takes gives S̄ within its
    /// absolute bound (21u ≈ 1.3e-6; 1.8e-7 seen) of the general power's:
    /// n and the next float above it (not an integer, so the general
    /// power; the lobe itself moves by less than 1e-7 between them) agree
    /// that closely in every pixel, and differ somewhere, so the integer
    /// path was taken.
    #[test]
    fn integer_exponents_agree_with_the_general_power() {
        let (w, h) = (160, 144);
        let settings = RenderSettings::new(w, h);
        for model in [Model::BlinnPhong, Model::Phong] {
            for n in [8.0f32, 10.0, 32.0, 48.0, 64.0, 100.0] {
                assert!(int_exponent(n).is_some(), "{n}");
                assert!(int_exponent(n.next_up()).is_none(), "{n}");
                let render = |n: f32| {
                    let mut sc = scene();
                    sc.lights.truncate(1);
                    sc.model = model;
                    (sc.material.kd, sc.material.ks, sc.material.shininess) = (0.0, 1.0, n);
                    let mut frame = Frame::empty();
                    frame.prepare(&sc, &settings);
                    assert!(covers(&frame), "{model} n {n}");
                    let mut terms = Terms::default();
                    let mut film = Film::new(w, h);
                    terms.render(&frame, true, &mut film);
                    film
                };
                let (int, general) = (render(n), render(n.next_up()));
                let mut worst = 0.0f32;
                for j in 0..h {
                    for i in 0..w {
                        let (a, b) = (int.get(i, j), general.get(i, j));
                        for c in 0..3 {
                            worst = worst.max((a[c] - b[c]).abs());
                        }
                    }
                }
                assert!(worst <= 1.3e-6, "{model} n {n}: {worst:e}");
                assert!(
                    worst > 0.0,
                    "{model} n {n}: the same bits, so the same path"
                );
            }
        }
    }

    /// The one-light recombination gives the general one's bits, with the
    /// diffuse and specular terms each on and off.
    #[test]
    fn one_light_recombination_equals_the_general_one() {
        let (w, h) = (150, 130);
        let settings = RenderSettings::new(w, h);
        let cases = [(0.5, 0.4), (0.0, 0.4), (0.5, 0.0)];
        // A coloured background, and a grey one under the white light
        // (the recombination's one-channel path).
        for ((kd, ks), bg) in cases
            .into_iter()
            .flat_map(|c| [(c, Vec3::new(0.1, 0.2, 0.3)), (c, Vec3::splat(0.2))])
        {
            let mut sc = scene();
            sc.lights.truncate(1);
            sc.background = bg;
            sc.material.kd = kd;
            sc.material.ks = ks;
            let mut frame = Frame::empty();
            frame.prepare(&sc, &settings);
            assert!(covers(&frame));
            let grey = |c: [f32; 3]| c[0] == c[1] && c[1] == c[2];
            let fl = &frame.lights[0];
            assert_eq!(
                grey(frame.background) && grey(frame.ambient) && grey(fl.kd) && grey(fl.ks),
                bg.x == bg.y,
                "kd {kd} ks {ks} bg {bg}: the path meant"
            );
            let mut terms = Terms::default();
            let mut film = Film::new(w, h);
            terms.render(&frame, true, &mut film);
            // One light's D̄ is stored off the interior and near the
            // terminator only (the rest is taken from z̄ where it is
            // recombined); the general recombination reads it everywhere,
            // so it is given the whole buffer, as for several lights.
            let Terms {
                geometry: geo,
                lights,
                sub,
                scratch,
                ..
            } = &mut terms;
            if kd > 0.0 {
                let skipped = (0..h)
                    .filter(|&j| {
                        let ((e0, e1), (n0, n1)) = (geo.inner[j], lights[0].d_rows[j]);
                        assert!(e0 <= n0 && n0 <= n1 && n1 <= e1.max(e0), "row {j}");
                        n1 - n0 < e1.saturating_sub(e0)
                    })
                    .count();
                assert!(skipped > h / 2, "kd {kd}: {skipped} rows stored whole");
            }
            let t = &mut lights[0];
            let rows = (&mut t.d[..], &mut t.d_rows[..]);
            diffuse_pass(
                &sub[0].0,
                (geo, &t.mask),
                rows,
                scratch,
                &Counters::default(),
            );
            assert_eq!(t.d_rows, geo.inner);
            let (geo, lights) = (&*geo, &*lights);
            let mut acc = [[0.0f32; RECOMBINE_CHUNK]; 3];
            let mut general = vec![[0.0f32; 3]; w];
            let mut nonzero = 0;
            for j in 0..h {
                let (i0, i1) = geo.rows[j];
                let spec = |t: &LightTerms| {
                    let (c0, c1) = t.s_cols.get(j / BAND).copied().unwrap_or((0, w));
                    (c0.clamp(i0, i1), c1.clamp(i0, i1))
                };
                let at = (j * w, geo.stored_row(j, w).0, i0);
                recombine_span(
                    &frame,
                    geo,
                    lights,
                    &spec,
                    at,
                    &mut acc,
                    &mut general[i0..i1],
                );
                for (i, &g) in (i0..i1).zip(&general[i0..i1]) {
                    assert_eq!(film.get(i, j), g, "kd {kd} ks {ks} bg {bg} ({i},{j})");
                    nonzero += usize::from(g != frame.background);
                }
            }
            assert!(nonzero > w * h / 2, "the sphere is there");
        }
    }

    /// After `invalidate` (every frame of `--repeat` and of the benches'
    /// from-scratch rows) the geometry is recomputed in the buffers that
    /// hold it, not swapped into the spare set, which would spread those
    /// frames over twice the memory; a valid geometry of another size is
    /// still kept as the spare and comes back.
    #[test]
    fn invalidated_geometry_is_recomputed_in_place() {
        let prepared = |w: usize, h: usize| {
            let mut frame = Frame::empty();
            frame.prepare(&scene(), &RenderSettings::new(w, h));
            (frame, Film::new(w, h))
        };
        let (frame, mut film) = prepared(150, 130);
        let mut terms = Terms::default();
        terms.render(&frame, true, &mut film);
        let at = terms.geometry.cov.as_ptr();
        for _ in 0..3 {
            terms.invalidate();
            terms.render(&frame, true, &mut film);
            assert!(terms.last.geometry);
            assert_eq!(terms.geometry.cov.as_ptr(), at, "recomputed in place");
        }
        let (other, mut other_film) = prepared(100, 90);
        terms.render(&other, true, &mut other_film);
        assert!(terms.last.geometry);
        assert_eq!(terms.spare.cov.as_ptr(), at, "kept as the spare");
        terms.render(&frame, true, &mut film);
        assert!(!terms.last.geometry, "back from the spare");
        assert_eq!(terms.geometry.cov.as_ptr(), at);
    }

    /// One light's D̄ is stored near the terminator only when it is
    /// computed; a recombination from the cached D̄ (here kd changing)
    /// stores the rest of the interior, once, and each film is a fresh
    /// render's to the bit.
    #[test]
    fn reused_diffuse_terms_are_stored_whole_once() {
        let (w, h) = (150, 130);
        let settings = RenderSettings::new(w, h);
        let mut sc = scene();
        sc.lights.truncate(1);
        let mut frame = Frame::empty();
        frame.prepare(&sc, &settings);
        let mut terms = Terms::default();
        let mut film = Film::new(w, h);
        terms.render(&frame, true, &mut film);
        assert_eq!(terms.last.diffuse, 1);
        assert_ne!(
            terms.lights[0].d_rows, terms.geometry.inner,
            "stored in part"
        );
        for kd in [0.3, 0.45, 0.3] {
            sc.material.kd = kd;
            frame.prepare(&sc, &settings);
            terms.render(&frame, true, &mut film);
            assert_eq!(
                terms.last,
                TermPasses::default(),
                "kd {kd}: nothing recomputed"
            );
            assert_eq!(terms.lights[0].d_rows, terms.geometry.inner, "kd {kd}");
            let mut fresh = Film::new(w, h);
            Terms::default().render(&frame, true, &mut fresh);
            assert_eq!(film.pixels(), fresh.pixels(), "kd {kd}");
        }
    }

    #[test]
    fn mirror_right_reflects_the_left_half_and_nothing_else() {
        // Lengths around the block of eight, runs starting at and past the
        // middle, ending at and before the end.
        for w in 0..42usize {
            for from in w.div_ceil(2)..=w {
                for to in from..=w {
                    let mut row: Vec<f32> = (0..w).map(|k| 100.0 + k as f32).collect();
                    let mut bytes: Vec<u8> = (0..w as u8).collect();
                    let (mut want, mut want_bytes) = (row.clone(), bytes.clone());
                    for i in from..to {
                        want[i] = -want[w - 1 - i];
                        want_bytes[i] = want_bytes[w - 1 - i];
                    }
                    mirror_right(&mut row, (from, to), 1 << 31);
                    mirror_right_bytes(&mut bytes, (from, to));
                    assert_eq!(row, want, "w {w} from {from} to {to}");
                    assert_eq!(bytes, want_bytes, "w {w} from {from} to {to}");
                }
            }
        }
    }

    #[test]
    fn next_marked_finds_every_marked_byte_in_order() {
        for len in [0, 1, 7, 8, 9, 16, 23, 64, 65] {
            for seed in 0..20u32 {
                let flag: Vec<u8> = (0..len)
                    .map(|k| {
                        (((k as u32).wrapping_mul(2_654_435_761) ^ seed.wrapping_mul(40_503)) >> 7)
                            as u8
                            % 5
                            % 3
                    })
                    .collect();
                let want: Vec<usize> = (0..len).filter(|&k| flag[k] == 2).collect();
                let mut got = Vec::new();
                let mut from = 0;
                loop {
                    let k = next_marked(&flag, from, 2);
                    assert!(k <= len);
                    if k == len {
                        break;
                    }
                    got.push(k);
                    from = k + 1;
                }
                assert_eq!(got, want, "len {len} seed {seed}: {flag:?}");
                assert_eq!(next_marked(&flag, len, 2), len);
            }
        }
    }

    #[test]
    fn a_search_from_a_guess_finds_the_bisection_s_answer() {
        for n in 0..40 {
            for answer in 0..=n {
                for guess in 0..=n + 3 {
                    let calls = std::cell::Cell::new(0);
                    let got = partition_point_from(n, guess, |k| {
                        assert!(k < n, "n {n}: tested {k}");
                        calls.set(calls.get() + 1);
                        k < answer
                    });
                    assert_eq!(got, answer, "n {n} guess {guess}");
                    if guess == answer {
                        assert!(calls.get() <= 2, "n {n} at {answer}: {} tests", calls.get());
                    }
                }
            }
        }
    }

    /// The row runs of [`Columns`], found from their guesses, against
    /// plain bisections of the same tests over every row of a range of
    /// sizes (and rows off the disk).
    #[test]
    fn column_runs_are_the_plain_search_s() {
        for w in [1, 2, 3, 4, 5, 17, 64, 333, 512, 1024, 4001] {
            let mut cols = Columns::default();
            cols.fill(w);
            let mid = cols.xc.partition_point(|&x| x < 0.0);
            assert_eq!(cols.mid, mid, "{w}");
            for h in [w, w / 2 + 1, 3 * w + 1] {
                for j in 0..h {
                    let (ny2, fy2) = row_extent(j, h);
                    let outside = |&v: &f64| v + ny2 >= 1.0;
                    let i0 = cols.near2[..mid].partition_point(outside);
                    let i1 = mid + cols.near2[mid..].partition_point(|v| !outside(v));
                    let covered = (i0, i1.max(i0));
                    assert_eq!(cols.covered(ny2), covered, "{w}×{h} row {j}");
                    let (e0, e1) = if i0 < i1 {
                        let m = mid.clamp(i0, i1);
                        let rim = |&v: &f64| v + fy2 >= 1.0;
                        let e0 = i0 + cols.far2[i0..m].partition_point(rim);
                        let e1 = m + cols.far2[m..i1].partition_point(|v| !rim(v));
                        (e0, e1.max(e0))
                    } else {
                        (i0, i0)
                    };
                    assert_eq!(cols.interior(fy2, covered), (e0, e1), "{w}×{h} row {j}");
                    let sy2 = stencil_y2(j, h);
                    let left = (i0, (w - i0).min(w.div_ceil(2)).max(i0));
                    let inside =
                        |i: usize| stencil_inside(cols.stencil_x2.each_ref().map(|v| v[i]), sy2);
                    let deep = left.0 + (left.0..left.1).take_while(|&i| !inside(i)).count();
                    assert_eq!(cols.deep(sy2, left), (deep, left.1), "{w}×{h} row {j}");
                }
            }
        }
    }

    #[test]
    fn for_each_set_visits_the_set_bytes_in_order() {
        for len in 0..40 {
            for seed in 0..20u32 {
                // Sparse and dense patterns, words all zero and not.
                let flag: Vec<u8> = (0..len)
                    .map(|k| {
                        u8::from((k as u32 * 7 + seed * 13).is_multiple_of(seed % 5 + 2))
                            * (k as u8 % 3 + 1)
                    })
                    .collect();
                let mut got = Vec::new();
                for_each_set(&flag, |k| got.push(k));
                let want: Vec<usize> = (0..len).filter(|&k| flag[k] != 0).collect();
                assert_eq!(got, want, "{flag:?}");
            }
        }
    }

    /// The passes store a pixel only where some pass reads it: each row's
    /// run of covered columns holds every pixel whose square reaches into
    /// the disk and no other, and a render whose buffers are all NaN
    /// beforehand (a from-scratch render reuses them) gives the very same
    /// pixels, so nothing reads a value it did not write, inside the runs
    /// or outside. At sizes odd and even.
    #[test]
    fn passes_read_only_what_they_write() {
        for (w, h) in [
            (160, 140),
            (97, 61),
            (64, 200),
            (121, 77),
            (128, 128),
            (255, 255),
        ] {
            let settings = RenderSettings::new(w, h);
            let mut frame = Frame::empty();
            frame.prepare(&scene(), &settings);
            assert!(covers(&frame));
            let mut terms = Terms::default();
            let mut film = Film::new(w, h);
            terms.render(&frame, true, &mut film);
            let g = &terms.geometry;
            let (pw, ph) = pixel_size(w, h);
            let mut covered = 0;
            for j in 0..h {
                let (i0, i1) = g.rows[j];
                covered += i1 - i0;
                for i in 0..w {
                    let (cx, cy) = (x_edge(i as f64 + 0.5, w), y_edge(j as f64 + 0.5, h));
                    let near = |c: f64, half: f64| (c.abs() - 0.5 * half).max(0.0).powi(2);
                    let d2 = near(cx, pw) + near(cy, ph);
                    // (Squares that only touch the circle may go either way.)
                    if (d2 - 1.0).abs() > 1e-12 {
                        assert_eq!((i0..i1).contains(&i), d2 < 1.0, "{w}×{h} ({i},{j})");
                    }
                    if !(i0..i1).contains(&i) {
                        assert_eq!(film.get(i, j), frame.background, "{w}×{h} ({i},{j})");
                    }
                }
            }
            // The skip is real: about π/4.84 of the image is covered.
            let frac = covered as f64 / (w * h) as f64;
            assert!((0.6..0.75).contains(&frac), "{w}×{h}: {frac}");
            let g = &mut terms.geometry;
            for v in [&mut g.cov, &mut g.mx, &mut g.my, &mut g.mz] {
                v.fill(f32::NAN);
            }
            g.deep.fill(NEEDS_NODES + 1);
            for t in &mut terms.lights {
                t.d.fill(f32::NAN);
                t.s.fill(f32::NAN);
            }
            terms.invalidate();
            let mut again = Film::new(w, h);
            terms.render(&frame, false, &mut again);
            assert!(terms.last.geometry);
            assert_eq!(again.pixels(), film.pixels(), "{w}×{h}");
        }
    }

    /// What the passes assume off the rim (`diffuse_row_interior`, the
    /// recombination): c = 1, to the bit, in both halves of the row (the
    /// right one is mirrored), also where nodes gave z̄ (at a tolerance of
    /// 1e-13 the closed form's rounding is too large for it); m's x and y,
    /// not stored there, are the centre's (checked against the closed form
    /// in `every_pixel_holds_its_own_moments_in_every_quarter`).
    #[test]
    fn off_the_rim_the_mean_normal_holds_the_centre() {
        for (w, h, tol) in [
            (97, 61, 1e-5),
            (256, 256, 1e-5),
            (333, 517, 1e-5),
            (512, 512, 1e-5),
            (61, 97, 1e-13),
        ] {
            let mut settings = RenderSettings::new(w, h);
            settings.tolerance = tol;
            let terms = rendered(&settings);
            let g = &terms.geometry;
            let mut cols = Columns::default();
            cols.fill(w);
            let mut interior = 0;
            for js in 0..h.div_ceil(2) {
                let (e0, e1) = cols.interior(row_extent(js, h).1, g.rows[js]);
                // The recombination reads the interior from the geometry,
                // for the mirrored rows too.
                assert_eq!(g.inner[js], (e0, e1), "{w}×{h} row {js}");
                assert_eq!(g.inner[h - 1 - js], (e0, e1), "{w}×{h} row {}", h - 1 - js);
                for i in e0..e1 {
                    let p = js * w + i;
                    let at = format!("{w}×{h} ({i},{js})");
                    assert_eq!(g.cov[p], 1.0, "{at}");
                }
                interior += e1 - e0;
            }
            assert!(interior > w * h / 4, "{w}×{h}: {interior}");
        }
    }

    /// A one-light frame into the film its renderer last wrote, untouched,
    /// rewrites only what the change can alter: the specular columns for
    /// ks, n, the model or the specular colour, nothing for no change; the
    /// pixels are those of a fresh render, bit for bit. A film touched
    /// since (`set`, `pixels_mut`), a copy, or another film in between is
    /// rewritten whole, and so is every frame after `invalidate`.
    #[test]
    fn an_untouched_film_is_rewritten_only_where_the_change_reaches() {
        #[derive(Debug, Clone, Copy, PartialEq)]
        enum Rewrite {
            Nothing,
            Part,
            All,
        }
        let settings = RenderSettings::new(160, 140);
        let total = 160 * 140;
        let mut s = Scene {
            model: Model::BlinnPhong,
            lights: vec![Light::directional(Vec3::ONE, Vec3::ONE).expect("valid")],
            ambient_light: Vec3::ONE,
            ..Scene::default()
        };
        (s.material.ka, s.material.kd, s.material.ks) = (0.1, 0.6, 0.3);
        s.material.shininess = 100.0;
        let fresh = |s: &Scene| {
            let mut f = Film::new(1, 1);
            Renderer::new().render_into(s, &settings, &mut f);
            f
        };
        let bits =
            |f: &Film| -> Vec<u32> { f.pixels().iter().flatten().map(|v| v.to_bits()).collect() };
        let kind = |n: usize| match n {
            0 => Rewrite::Nothing,
            n if n == total => Rewrite::All,
            _ => Rewrite::Part,
        };
        let mut kept = Renderer::new();
        let mut film = Film::new(1, 1);
        kept.render_into(&s, &settings, &mut film);
        assert_eq!(kind(kept.last_rewritten()), Rewrite::All);
        type Change = fn(&mut Scene, &mut Film);
        let steps: [(&str, Change, Rewrite); 16] = [
            ("nothing", |_, _| {}, Rewrite::Nothing),
            ("ks", |s, _| s.material.ks = 0.5, Rewrite::Part),
            // Wider, then narrower: the columns it leaves are rewritten too
            // (at n = 250 the lowest band it reached at n = 30 has none).
            (
                "shininess",
                |s, _| s.material.shininess = 30.0,
                Rewrite::Part,
            ),
            (
                "narrower",
                |s, _| s.material.shininess = 250.0,
                Rewrite::Part,
            ),
            ("wider", |s, _| s.material.shininess = 60.0, Rewrite::Part),
            ("model", |s, _| s.model = Model::Phong, Rewrite::Part),
            (
                "specular colour",
                |s, _| s.material.specular_color = Vec3::new(0.2, 0.9, 0.4),
                Rewrite::Part,
            ),
            ("no specular", |s, _| s.material.ks = 0.0, Rewrite::Part),
            ("specular back", |s, _| s.material.ks = 0.3, Rewrite::Part),
            ("kd", |s, _| s.material.kd = 0.2, Rewrite::All),
            ("ka", |s, _| s.material.ka = 0.4, Rewrite::All),
            (
                "background",
                |s, _| s.background = Vec3::splat(0.1),
                Rewrite::All,
            ),
            (
                "light",
                |s, _| {
                    s.lights[0] =
                        Light::directional(Vec3::new(-1.0, 0.5, 1.0), Vec3::ONE).expect("valid");
                },
                Rewrite::All,
            ),
            (
                "a pixel set",
                |s, f| {
                    f.set(80, 70, [9.0; 3]);
                    s.material.ks = 0.6;
                },
                Rewrite::All,
            ),
            (
                "pixels written",
                |s, f| {
                    f.pixels_mut()[0] = [7.0; 3];
                    s.material.shininess = 200.0;
                },
                Rewrite::All,
            ),
            ("ks again", |s, _| s.material.ks = 0.35, Rewrite::Part),
        ];
        for (name, change, expect) in steps {
            change(&mut s, &mut film);
            kept.render_into(&s, &settings, &mut film);
            assert_eq!(kind(kept.last_rewritten()), expect, "{name}");
            assert!(
                bits(&film) == bits(&fresh(&s)),
                "{name}: not a fresh render's pixels"
            );
        }
        // A copy of the film, or another film in between, is not the one
        // the renderer wrote last.
        let mut copy = film.clone();
        s.material.ks = 0.45;
        kept.render_into(&s, &settings, &mut copy);
        assert_eq!(kind(kept.last_rewritten()), Rewrite::All, "a copy");
        let mut other = Film::new(160, 140);
        s.material.ks = 0.5;
        kept.render_into(&s, &settings, &mut other);
        assert_eq!(kind(kept.last_rewritten()), Rewrite::All, "another film");
        s.material.ks = 0.55;
        kept.render_into(&s, &settings, &mut film);
        assert_eq!(
            kind(kept.last_rewritten()),
            Rewrite::All,
            "back to the first"
        );
        assert!(bits(&film) == bits(&fresh(&s)));
        kept.invalidate();
        kept.render_into(&s, &settings, &mut film);
        assert_eq!(
            kind(kept.last_rewritten()),
            Rewrite::All,
            "after invalidate"
        );
    }

    /// No specular pass runs, from scratch, where the scene has no
    /// specular term: ks = 0, a black specular colour or Lambert.
    #[test]
    fn a_fresh_render_runs_no_specular_pass_without_a_specular_term() {
        let settings = RenderSettings::new(96, 80);
        type Change = fn(&mut Scene);
        let changes: [(&str, Change, u32); 4] = [
            ("as it is", |_| {}, 2),
            ("ks = 0", |s| s.material.ks = 0.0, 0),
            (
                "black specular colour",
                |s| s.material.specular_color = Vec3::ZERO,
                0,
            ),
            ("Lambert", |s| s.model = Model::Lambert, 0),
        ];
        for (what, change, specular) in changes {
            let mut s = scene();
            change(&mut s);
            let mut renderer = Renderer::new();
            let mut film = Film::new(1, 1);
            renderer.render_into(&s, &settings, &mut film);
            let expect = TermPasses {
                geometry: true,
                diffuse: 2,
                specular,
            };
            assert_eq!(renderer.last_passes(), expect, "{what}");
        }
    }

    /// A renderer that keeps its terms gives, after every kind of change,
    /// the very pixels a fresh renderer gives, and recomputes only the
    /// buffers the change invalidates.
    #[test]
    fn cached_terms_equal_a_fresh_render_and_recompute_only_what_changed() {
        let settings = RenderSettings::new(160, 140);
        let mut kept = Renderer::new();
        let mut film = Film::new(1, 1);
        let mut s = scene();
        kept.render_into(&s, &settings, &mut film);
        let all = TermPasses {
            geometry: true,
            diffuse: 2,
            specular: 2,
        };
        assert_eq!(kept.last_passes(), all);
        let none = TermPasses::default();
        type Change = fn(&mut Scene);
        let changes: [(&str, Change, TermPasses); 11] = [
            ("ks", |s| s.material.ks = 0.8, none),
            ("kd", |s| s.material.kd = 0.2, none),
            ("ka", |s| s.material.ka = 0.9, none),
            (
                "colours",
                |s| {
                    s.material.diffuse_color = Vec3::new(0.9, 0.1, 0.2);
                    s.material.specular_color = Vec3::new(0.1, 1.0, 0.5);
                },
                none,
            ),
            (
                "ambient and background",
                |s| {
                    s.ambient_light = Vec3::new(0.2, 0.4, 0.1);
                    s.background = Vec3::new(0.05, 0.1, 0.3);
                },
                none,
            ),
            (
                "light colour",
                |s| s.lights[1].set_color(Vec3::new(1.0, 0.2, 0.0)),
                none,
            ),
            (
                "shininess",
                |s| s.material.shininess = 150.0,
                TermPasses {
                    specular: 2,
                    ..none
                },
            ),
            (
                "model",
                |s| s.model = Model::Phong,
                TermPasses {
                    specular: 2,
                    ..none
                },
            ),
            (
                "one light moved",
                |s| {
                    s.lights[0] =
                        Light::directional(Vec3::new(0.3, 1.0, 1.0), Vec3::ONE).expect("valid");
                },
                TermPasses {
                    diffuse: 1,
                    specular: 1,
                    ..none
                },
            ),
            // Only the first light's ks·colour (1.5) passes 1; the second's
            // stays at 1.5 · 0.2.
            (
                "ks above 1",
                |s| s.material.ks = 1.5,
                TermPasses {
                    specular: 1,
                    ..none
                },
            ),
            ("kd = 0: no diffuse work", |s| s.material.kd = 0.0, none),
        ];
        for (what, change, expect) in changes {
            change(&mut s);
            kept.render_into(&s, &settings, &mut film);
            assert_eq!(kept.last_passes(), expect, "{what}");
            let fresh = super::super::render(&s, &settings);
            assert_eq!(
                film, fresh,
                "{what}: the cached render differs from a fresh one"
            );
        }
        // From two lights to one and back, with the geometry kept (Σ kd
        // stays within the same power of two): the first light's D̄ is
        // stored whole for two (their recombination reads it everywhere)
        // and in part for one, so each change recomputes it.
        s.material.kd = 0.6;
        s.lights[1].set_color(Vec3::splat(0.5));
        kept.render_into(&s, &settings, &mut film);
        let both = s.lights.clone();
        for count in [1, 2] {
            s.lights = both[..count].to_vec();
            kept.render_into(&s, &settings, &mut film);
            let passes = kept.last_passes();
            assert!(!passes.geometry, "{count} lights: the geometry kept");
            assert_eq!(passes.diffuse, count as u32, "{count} lights");
            assert_eq!(film, super::super::render(&s, &settings), "{count} lights");
        }
        // A new size recomputes everything; so does `invalidate`. Going
        // back to the size before keeps its geometry (a drag's previews and
        // full-size frames), and a third size evicts the older one.
        let other = RenderSettings::new(200, 180);
        kept.render_into(&s, &other, &mut film);
        assert!(kept.last_passes().geometry);
        for (size, recomputed) in [(settings, false), (other, false)] {
            kept.render_into(&s, &size, &mut film);
            assert_eq!(kept.last_passes().geometry, recomputed, "{}", size.width);
            assert_eq!(film, super::super::render(&s, &size), "{}", size.width);
        }
        kept.render_into(&s, &RenderSettings::new(180, 170), &mut film);
        assert!(kept.last_passes().geometry);
        kept.render_into(&s, &settings, &mut film);
        assert!(kept.last_passes().geometry, "evicted by the third size");
        kept.invalidate();
        kept.render_into(&s, &RenderSettings::new(200, 180), &mut film);
        assert_eq!(kept.last_passes().specular, 2);
    }

    /// [`MeanZ`] against the closed-form volume under the sphere, at every
    /// pixel of the top-left quarter wholly inside the disk, square and
    /// oblong images from 16 to 4096 pixels: off by no more than its h⁴
    /// term (what the geometry pass takes as the error; what remains is
    /// O(h⁶)) plus the rounding in f32: of s = 1 − x² − y² (a few 2⁻²⁴,
    /// so z's by 2⁻²⁴/z, doubled) and of the sum (four units of 2⁻²⁴).
    #[test]
    fn mean_z_is_the_box_average_of_z() {
        for (w, h) in [
            (16, 16),
            (64, 64),
            (255, 255),
            (300, 200),
            (512, 512),
            (1024, 1024),
            (4096, 4096),
        ] {
            let rule = MeanZ::new(pixel_size(w, h));
            let xs: Vec<f32> = (0..w.div_ceil(2))
                .map(|i| x_edge(i as f64 + 0.5, w) as f32)
                .collect();
            let (mut value, mut err) = (vec![0.0f32; xs.len()], vec![0.0f32; xs.len()]);
            let (mut checked, mut worst) = (0, 0.0f64);
            let mut quarter = Vec::new();
            for j in 0..h.div_ceil(2) {
                let y = y_edge(j as f64 + 0.5, h) as f32;
                mean_z_row(&rule, (&xs, y), (0, xs.len()), &mut value, &mut err);
                quarter.extend_from_slice(&value);
                for i in 0..xs.len() {
                    let (x0, x1, y0, y1) = square(i, j, w, h);
                    if far2(
                        0.5 * (x0 + x1),
                        0.5 * (y0 + y1),
                        0.5 * (x1 - x0),
                        0.5 * (y1 - y0),
                    ) >= 1.0
                    {
                        continue;
                    }
                    let area = (x1 - x0) * (y1 - y0);
                    let exact = ((cap_volume(x1, y1) - cap_volume(x0, y1))
                        - (cap_volume(x1, y0) - cap_volume(x0, y0)))
                        / area;
                    let z = f64::from(xs[i]).mul_add(-f64::from(xs[i]), 1.0)
                        - f64::from(y) * f64::from(y);
                    let rounding = 2f64.powi(-24) * (2.0 / z.sqrt() + 4.0) + CAP_ROUNDING / area;
                    let off = (f64::from(value[i]) - exact).abs();
                    let bound = f64::from(err[i]) + rounding;
                    assert!(
                        off <= bound,
                        "{w}×{h} pixel ({i}, {j}): z̄ {} exact {exact} off {off:e} > {bound:e}",
                        value[i]
                    );
                    worst = worst.max(off / bound);
                    checked += 1;
                }
            }
            eprintln!("{w}×{h}: {checked} pixels, worst {worst:.3} of the bound");
            assert!(checked > 0);
            if w == h {
                // Symmetric about the diagonal to the bit.
                let q = w.div_ceil(2);
                for (i, j) in (0..q).flat_map(|i| (0..q).map(move |j| (i, j))) {
                    assert_eq!(
                        quarter[j * q + i].to_bits(),
                        quarter[i * q + j].to_bits(),
                        "{w}² ({i}, {j})"
                    );
                }
            }
        }
    }

    /// The closed-form volume under the sphere against a fine Gauss–Legendre
    /// integral of the exact inner integral, over boxes wholly inside the
    /// disk, near the rim among them.
    #[test]
    fn cap_volume_is_the_volume_under_the_sphere() {
        let inner = |u: f64, y0: f64, y1: f64| {
            let a2 = 1.0 - u * u;
            let a = a2.sqrt();
            let g = |v: f64| 0.5 * (v * (a2 - v * v).max(0.0).sqrt() + a2 * (v / a).asin());
            g(y1) - g(y0)
        };
        // Composite 5-point Gauss–Legendre in u.
        let t = [
            -0.906_179_845_938_664,
            -0.538_469_310_105_683,
            0.0,
            0.538_469_310_105_683,
            0.906_179_845_938_664,
        ];
        let wt = [
            0.236_926_885_056_189,
            0.478_628_670_499_366,
            0.568_888_888_888_889,
            0.478_628_670_499_366,
            0.236_926_885_056_189,
        ];
        for (x0, x1, y0, y1) in [
            (0.1, 0.3, 0.2, 0.25),
            (-0.5, -0.45, 0.3, 0.36),
            (0.69, 0.70, 0.70, 0.71),
            (-0.2, 0.1, -0.9, -0.85),
            (0.99, 0.995, -0.05, 0.0),
        ] {
            let closed =
                cap_volume(x1, y1) - cap_volume(x0, y1) - cap_volume(x1, y0) + cap_volume(x0, y0);
            let pieces = 200;
            let mut num = 0.0;
            for k in 0..pieces {
                let (a, b) = (
                    x0 + (x1 - x0) * k as f64 / pieces as f64,
                    x0 + (x1 - x0) * (k + 1) as f64 / pieces as f64,
                );
                for (&ti, &wi) in t.iter().zip(&wt) {
                    num += 0.5 * (b - a) * wi * inner(0.5 * (a + b) + 0.5 * (b - a) * ti, y0, y1);
                }
            }
            let area = (x1 - x0) * (y1 - y0);
            assert!(
                ((closed - num) / area).abs() < 1e-11,
                "[{x0}, {x1}]×[{y0}, {y1}]: {closed} vs {num}"
            );
        }
    }

    /// Every covered pixel's c and m, in all four quarters, against the
    /// closed form ([`corner_moments`]) evaluated here pixel by pixel: on
    /// square images (where the node pixels above the quarter's diagonal
    /// are copied from their transposes, with m's x and y swapped and
    /// negated) and on a non-square one. Within the geometry's bound plus
    /// f32 rounding; the transposed pixels are counted, so the copy is
    /// exercised.
    #[test]
    fn every_pixel_holds_its_own_moments_in_every_quarter() {
        // (At a tight bound, some pixels whose stencil lies inside the disk
        // are too rough for the rule and take nodes too.)
        for (w, h, tolerance) in [
            (256, 256, 1e-5),
            (333, 333, 1e-5),
            (512, 512, 1e-5),
            (160, 140, 1e-5),
            (48, 48, 1e-8),
            (61, 40, 1e-8),
        ] {
            let settings = RenderSettings {
                tolerance,
                ..RenderSettings::new(w, h)
            };
            let terms = rendered(&settings);
            let g = &terms.geometry;
            let tol = f64::from(g.key.expect("rendered").tol);
            let (mut worst, mut transposed) = (0.0f64, 0);
            for j in 0..h {
                let (i0, i1) = g.rows[j];
                let (at, sy) = g.stored_row(j, w);
                for i in i0..i1 {
                    let (x0, x1, y0, y1) = square(i, j, w, h);
                    let area = (x1 - x0) * (y1 - y0);
                    let c = [(x1, y1, 1.0), (x0, y1, -1.0), (x1, y0, -1.0), (x0, y0, 1.0)];
                    let exact: [f64; 4] = std::array::from_fn(|k| {
                        c.iter()
                            .map(|&(x, y, s)| s * corner_moments(x, y)[k])
                            .sum::<f64>()
                            / area
                    });
                    let p = at + i;
                    // Inside, m's x and y are the centre's (not stored).
                    let (e0, e1) = g.inner[j];
                    let (mx, my) = if (e0..e1).contains(&i) {
                        let (cx, cy) = (x_edge(i as f64 + 0.5, w), y_edge(j as f64 + 0.5, h));
                        (cx as f32, cy as f32)
                    } else {
                        (g.mx[p], sy * g.my[p])
                    };
                    let stored = [g.cov[p], mx, my, g.mz[p]];
                    for k in 0..4 {
                        let err = (f64::from(stored[k]) - exact[k]).abs();
                        worst = worst.max(err);
                        assert!(
                            err <= tol + 1e-7,
                            "{w}×{h} ({i},{j}) moment {k}: {} against {}",
                            stored[k],
                            exact[k]
                        );
                    }
                    let (iq, jq) = (i.min(w - 1 - i), j.min(h - 1 - j));
                    transposed += usize::from(w == h && iq > jq && exact[0] < 1.0);
                }
            }
            assert_eq!(
                transposed > 0,
                w == h,
                "{w}×{h}: {transposed} transposed rim pixels"
            );
            assert!(worst > 0.0, "{w}×{h}");
        }
    }

    /// The vectorised corners against the same closed form with the C
    /// library's arctangent and arcsine (inside and outside the disk
    /// apart, as the formulas were first written): bit for bit between the batch
    /// and the scalar function, and the four-corner differences of small
    /// pixels near and across the rim, where the closed form is used,
    /// within [`CAP_ROUNDING`] of the library's.
    #[test]
    fn corners_in_batches_agree_with_the_library_s_closed_form() {
        let libm = |x: f64, y: f64| -> [f64; 4] {
            let (sx, sy) = (x.signum(), y.signum());
            let (x, y) = (x.abs().min(1.0), y.abs().min(1.0));
            let f = |x: f64, y: f64| {
                let s = (1.0 - x * x - y * y).max(0.0).sqrt();
                (2.0 * x * y * s + x * (3.0 - x * x) * y.atan2(s) + y * (3.0 - y * y) * x.atan2(s)
                    - 2.0 * (x * y).atan2(s))
                    / 6.0
            };
            let m = if x * x + y * y <= 1.0 {
                [x * y, 0.5 * x * x * y, 0.5 * x * y * y, f(x, y)]
            } else {
                let x0 = (1.0 - y * y).max(0.0).sqrt().min(x);
                // (1 − u)(1 + u): 1 − u² without cancellation near u = 1.
                let seg = |u: f64| 0.5 * (u * ((1.0 - u) * (1.0 + u)).max(0.0).sqrt() + u.asin());
                let cube = |u: f64| ((1.0 - u) * (1.0 + u)).max(0.0).powf(1.5) / 3.0;
                let poly = |u: f64| u - u * u * u / 3.0;
                [
                    x0 * y + (seg(x) - seg(x0)),
                    0.5 * x0 * x0 * y + (cube(x0) - cube(x)),
                    0.5 * x0 * y * y + 0.5 * (poly(x) - poly(x0)),
                    f(x0, y) + std::f64::consts::FRAC_PI_4 * (poly(x) - poly(x0)),
                ]
            };
            [sx * sy * m[0], sy * m[1], sx * m[2], sx * sy * m[3]]
        };
        let (mut worst, mut pixels) = (0.0f64, 0);
        for w in [97usize, 512, 4096, 16384] {
            let xs: Vec<f64> = (0..=w).map(|k| x_edge(k as f64, w)).collect();
            let mut rows = [vec![[0.0; 4]; w + 1], vec![[0.0; 4]; w + 1]];
            // About 300 row edges, and each one's neighbour below.
            for j in (0..w).step_by((w / 300).max(7)) {
                let (y1, y0) = (y_edge(j as f64, w), y_edge(j as f64 + 1.0, w));
                corner_moments_rows(&xs, &vec![y1; w + 1], &mut rows[0]);
                corner_moments_rows(&xs, &vec![y0; w + 1], &mut rows[1]);
                for k in 0..=w {
                    assert_eq!(rows[0][k], corner_moments(xs[k], y1), "{w}: ({k}, {j})");
                }
                for i in 0..w {
                    let (cx, cy) = (0.5 * (xs[i] + xs[i + 1]), 0.5 * (y0 + y1));
                    let r = cx.hypot(cy);
                    // The ring near the rim and the rim itself.
                    if !(0.97..1.0 + 2.0 * (xs[1] - xs[0])).contains(&r) {
                        continue;
                    }
                    let ours = |m: usize| {
                        (rows[0][i + 1][m] - rows[0][i][m]) - (rows[1][i + 1][m] - rows[1][i][m])
                    };
                    let c =
                        [(i + 1, y1), (i, y1), (i + 1, y0), (i, y0)].map(|(k, y)| libm(xs[k], y));
                    let theirs = |m: usize| (c[0][m] - c[1][m]) - (c[2][m] - c[3][m]);
                    for m in 0..4 {
                        let err = (ours(m) - theirs(m)).abs();
                        worst = worst.max(err);
                        assert!(
                            err <= CAP_ROUNDING,
                            "{w}: pixel ({i}, {j}) moment {m}: {err:e} apart"
                        );
                    }
                    pixels += 1;
                }
            }
        }
        assert!(pixels > 10_000, "{pixels} pixels");
        assert!(worst > 0.0, "the two never differed: the test saw nothing");
    }

    /// The closed-form coverage and moments of pixels on the rim against
    /// the node rule the general renderer integrates them with.
    #[test]
    fn corner_moments_match_the_node_rule_on_the_rim() {
        let bare = Frame::empty();
        let mut breaks = Breaks::default();
        let (w, h) = (97, 61);
        let mut checked = 0;
        for j in 0..h {
            for i in 0..w {
                let (x0, x1, y0, y1) = square(i, j, w, h);
                let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
                let (hx, hy) = (0.5 * (x1 - x0), 0.5 * (y1 - y0));
                if near2(cx, cy, hx, hy) >= 1.0 || far2(cx, cy, hx, hy) < 1.0 {
                    continue;
                }
                let area = (x1 - x0) * (y1 - y0);
                let (a, b, c, d) = (
                    corner_moments(x1, y1),
                    corner_moments(x0, y1),
                    corner_moments(x1, y0),
                    corner_moments(x0, y0),
                );
                let closed: [f64; 4] = std::array::from_fn(|k| (a[k] - b[k] - c[k] + d[k]) / area);
                let mut n = [0.0f64; 4];
                hard_pixel_nodes(&bare, (x0, x1, y0, y1), &mut breaks, |x, y, z, wt| {
                    n[0] += wt;
                    n[1] += wt * x;
                    n[2] += wt * y;
                    n[3] += wt * z;
                });
                for k in 0..4 {
                    // The node rule's own error reaches 1.2e-6 at this
                    // coarse size (checked below against exact values).
                    assert!(
                        (closed[k] - n[k]).abs() < 2e-6,
                        "pixel ({i}, {j}) moment {k}: closed {} nodes {}",
                        closed[k],
                        n[k]
                    );
                }
                checked += 1;
            }
        }
        assert!(checked > 100, "{checked} rim pixels");
        // Three pixels against values computed apart: the coverage of
        // (43, 2) by a 2·10⁶-point midpoint sum of the chord, ∫z of (48, 2)
        // and (11, 15) by mpmath's quadrature (25–30 digits) of the exact
        // inner integral (the node rule: 0.047803015886, 0.019300151131,
        // 0.062900187781).
        let pixel = |i: usize, j: usize| {
            let (x0, x1, y0, y1) = square(i, j, w, h);
            let c = [(x1, y1, 1.0), (x0, y1, -1.0), (x1, y0, -1.0), (x0, y0, 1.0)];
            let sum = |k: usize| {
                c.iter()
                    .map(|&(x, y, s)| s * corner_moments(x, y)[k])
                    .sum::<f64>()
            };
            [0, 1, 2, 3].map(|k| sum(k) / ((x1 - x0) * (y1 - y0)))
        };
        assert!((pixel(43, 2)[0] - 0.047_803_119_167_659_6).abs() < 1e-12);
        assert!((pixel(48, 2)[3] - 0.019_299_603_971_474_92).abs() < 1e-12);
        assert!((pixel(11, 15)[3] - 0.062_899_004_286_408_42).abs() < 1e-12);
    }

    /// Which scenes the term path takes.
    #[test]
    fn the_term_path_covers_directional_lights_without_kinks_or_narrow_lobes() {
        let takes = |s: &Scene| {
            let mut f = Frame::empty();
            f.prepare(s, &RenderSettings::new(128, 128).with_pixel(PixelMode::Aa));
            covers(&f)
        };
        let mut s = scene();
        assert!(takes(&s));
        s.material.shininess = 2.0;
        assert!(!takes(&s), "a kink below n = 8");
        s.material.shininess = 1e6;
        assert!(!takes(&s), "a lobe narrower than a few pixels");
        s.material.shininess = 50.0;
        let mut big = Frame::empty();
        big.prepare(&s, &RenderSettings::new(4096, 4096));
        assert!(covers(&big), "4096²");
        big.prepare(&s, &RenderSettings::new(4097, 4096));
        assert!(!covers(&big), "an image over 4096² streams bands instead");
        s.lights.push(Light::Point {
            position: Vec3::new(2.0, 2.0, 3.0),
            color: Vec3::ONE,
        });
        assert!(!takes(&s), "a point light");
    }
}

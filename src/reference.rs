//! An independent f64 reference for the lab sphere, written from the scene
//! definition alone. It shares no code with the renderer: the crate's public
//! types are read only as the description of the scene.
//!
//! # What is computed
//!
//! Unit sphere at the origin, orthographic camera down −z, a W×H image over
//! x, y ∈ [−1.1, 1.1] (x right, y up, row 0 at the top). Inside the disk
//! x² + y² ≤ 1 the normal is N = (x, y, √(1 − x² − y²)), the surface point
//! is P = N, and V = (0, 0, 1);
//!
//! Lo = ka·Ia·ambient + Σ_lights I·(kd·diffuse·max(0, N·L) + ks·specular·spec),
//!
//! spec = 0 where N·L ≤ 0, else (Phong) max(0, R·V)^n, R = 2(N·L)N − L, or
//! (Blinn-Phong) max(0, N·H)^n, H = (L + V)/|L + V|; Lambert has no spec, and
//! n = 0 gives spec = 1 wherever N·L > 0. Outside the disk Lo = background.
//!
//! Lights:
//!
//! - directional: L is the scene's f32 direction read exactly and normalised
//!   in f64, the same everywhere;
//! - point, at a (the f32 position read exactly), no attenuation:
//!   L = (a − N)/|a − N| per point, so H varies over the sphere too. N·L is
//!   written (N·a − 1)/|a − N|, so the lit region is exactly N·a > 1: a cap
//!   whose edge, the terminator, is the circle where the plane N·a = 1 cuts
//!   the sphere. A light at or inside the sphere (|a| ≤ 1) lights nothing.
//!
//! Every terminator is therefore a plane section N·a = b of the sphere
//! (a = L, b = 0 for a directional light; a = position, b = 1 for a point
//! light), and all the geometry of the breakpoints below is written for
//! that. Lobes are evaluated without cancellation: with d = 1 − cos written
//! as |N − H|²/2 (Blinn-Phong) or |R − V|²/2 (Phong), both exact identities
//! for unit vectors, the lobe is exp(n·ln1p(−d)).
//!
//! The highlight peaks where R = V, i.e. N = H: for a directional light at
//! N* = H; for a point light at the fixed point N* = H(N*), the mirror point
//! that reflects the view ray into the light, found by Newton's method in
//! the tangent plane (see `point_peak`; plain fixed-point iteration does not
//! converge for close lights, whose |dH/dN| reaches 1). It may not exist (a
//! light behind the sphere); where it does, N*·L = |L + V|/2 ≥ 0, so it is
//! lit. Near it the lobe falls off up to 1 + |dH/dN| ≤ 1 + 1/(|a − N*|·|L + V|)
//! times faster than for a light at infinity.
//!
//! # Centre mode
//!
//! The closed form above at the pixel centre, in f64.
//!
//! # Aa mode: the exact box-filtered pixel integral
//!
//! Every pixel is classified conservatively, from interval bounds over the
//! pixel square (never by sampling):
//!
//! - *outside*: the square does not meet the open disk, so the value is the
//!   background exactly;
//! - *smooth*: the square lies inside the disk at least [`EDGE_MARGIN`] pixel
//!   sizes away from the silhouette, no light's terminator N·a = b can cross
//!   it (an interval bound of the linear N·a over the box of the square's
//!   normals), every point light is at least 1/[`LIGHT_NEAR`] times the
//!   square's extent h_N in normal space away from it (L is analytic only
//!   away from N = a), every lobe either is negligible (bounded by 1e-15) on
//!   it or is wide compared with it (n·κ·h_N² ≤ [`LOBE_WIDE`], κ = 1 for
//!   Blinn-Phong and 4 for Phong with a directional light; for a point light
//!   κ = g² with g = 1 + G_L/λ and 2 + G_L, G_L bounding |dL/dN| and λ
//!   bounding |L + V| from below on the square, see
//!   `Reference::point_lobe_is_smooth`, which also gives the Lipschitz bound
//!   that proves a point light's lobe negligible), and for Phong with
//!   0 < n < 8 the kink R·V = 0 cannot cross it. The integrand is then
//!   analytic on a neighbourhood of the square, and a tensor Gauss–Legendre
//!   rule of order [`Quality::order`] is used;
//! - *hard*: everything else, integrated adaptively as follows.
//!
//! Hard pixels: the pixel average is (1/area)∫ I(y) dy with the row integral
//! I(y) = ∫ Lo(x, y) dx.
//!
//! - Rows. The part of the row outside the disk is background times its
//!   length, exactly. Inside, x = s·sin θ with s = √(1 − y²) turns the chord
//!   into θ ∈ [asin(xa/s), asin(xb/s)] and the integrand into
//!   Lo(N(θ))·s·cos θ with N(θ) = (s sin θ, y, s cos θ): analytic in θ up to
//!   the disk edge, so the √ at the silhouette is gone. The row is split at
//!   every terminator crossing (A sin θ + B cos θ + C = 0, C = y·a_y − b,
//!   solved in closed form and polished by Newton), at every highlight peak
//!   along the row (directional Blinn-Phong: θ* = atan2(H.x, H.z);
//!   directional Phong: the maximum of R·V found by Newton; point lights:
//!   the minimum of d(θ), found by Newton on central differences from the
//!   azimuth of N*) and at ±1, 3, 8 lobe widths around it, for a point light
//!   closer than its own distance ε = |a| − 1 to the sphere at the row's point
//!   nearest it (θ = atan2(a_x, a_z)) and ±1, 4, 16 times ε/s around it, and,
//!   for Phong with 0 < n < 8, at the zeros of R·V (bracketed and bisected).
//!   Each piece is integrated by global adaptive Gauss–Legendre.
//! - Columns. I(y) is split at every y where it is not smooth: where the disk
//!   edge crosses the pixel's vertical sides (±√(1 − x²)) or has a horizontal
//!   tangent (y = ±1), where each terminator N·a = b crosses the vertical
//!   sides (a quadratic in y), has a horizontal tangent
//!   (βâ_y ± √(1 − β²)·√(1 − â_y²), β = b/|a|) or meets the silhouette,
//!   where two terminators meet (the line of the two planes cut with the
//!   sphere), around each highlight peak (N*.y + k·w_y,
//!   w_y = N*.z/(2√n·stretch), a lower bound on the lobe's width in image y,
//!   stretch = 1 for a directional light and the factor above for a point
//!   light, k = 0, ±1, ±2, …, ±32), around the nearest point of a close point
//!   light (â_y ± kε), and, for Phong with 0 < n < 8, at the horizontal
//!   tangents of the kink curve R·V = 0 and its crossings of the vertical
//!   sides (the curve is parametrised exactly, see `Kink` for a directional
//!   light and `KinkLoop` for a point light). On each piece the substitution
//!   y = a + (b − a)(3t² − 2t³) makes the √-type endpoint behaviour of I(y)
//!   analytic, and the pieces are integrated by global adaptive
//!   Gauss–Legendre.
//!
//! The adaptive rule compares one Gauss–Legendre panel with its two halves
//! and bisects the panel with the largest difference until the sum of the
//! differences is below the tolerance; that sum (which for smooth integrands
//! overestimates the error of the halved value by many orders of magnitude)
//! plus the rows' own estimates is returned as the pixel's error estimate.
//!
//! # Error bound
//!
//! The reference claims ≤ [`AA_ERROR_BOUND`] = 1e-6 absolute per pixel and
//! channel in aa mode (and f64 rounding, ~1e-15, in centre mode), for
//! directional and point lights alike. This is checked by the test suite
//! (tests/accuracy.rs, `reference_*`), not assumed:
//!
//! - every pixel's a-posteriori estimate must be ≤ [`ESTIMATE_LIMIT`] = 1e-8
//!   (in practice ≤ 1e-9);
//! - the hardest pixels (silhouette, terminator, highlight, kink, and the
//!   smooth pixels next to them, where the classification thresholds are
//!   closest) of 24 scenes (11 with directional lights; 11 with one point
//!   light: narrow highlights with close, grazing and general lights, the
//!   kink as a band and as a circle, lobes at the LOBE_WIDE threshold, a
//!   light 0.002 above the surface; 2 with a directional and a point light
//!   together), recomputed with [`Quality::TIGHT`] (order doubled, tolerance
//!   1000× smaller, smooth shortcut disabled), agree to ≤ 1e-7 (in practice
//!   ≤ 2e-10);
//! - exact identities hold: each pixel's coverage of the disk against the
//!   closed-form circle–rectangle area (≤ 1e-10), the total area π, and
//!   ∫_disk of max(0, N·L), z^n and max(0, 2z² − 1)^n against their closed
//!   forms at 256², 19² and 1×1 (one pixel over the whole image); for a
//!   point light on the axis, the closed form of ∫ max(0, N·L) and the
//!   projected cap π(1 − 1/h²) (n = 0), and the Blinn-Phong and Phong lobes
//!   (n = 1 … 1e5) against an independent 1-D Simpson integral over the polar
//!   angle;
//! - the point-light peaks are mirror points (N = H(N), the reflected view
//!   ray passes through the light), and the point-light kink loops lie on
//!   R·V = 0 with all their horizontal tangents and side crossings found;
//! - a 2048² midpoint grid over a few hard pixels agrees (a check that
//!   shares no code with the quadrature).

#![allow(dead_code)]

use crate::render::Scene;
use crate::shade::{Light, Model};
use glam::DVec3;
use rayon::prelude::*;

/// Linear RGB in f64.
pub type Rgb = [f64; 3];

/// Half the side of the square the image covers.
pub const EXTENT: f64 = 1.1;

/// The claimed error of the aa reference, per pixel and channel.
pub const AA_ERROR_BOUND: f64 = 1e-6;

/// The largest a-posteriori estimate a reference pixel may report.
pub const ESTIMATE_LIMIT: f64 = 1e-8;

/// Smooth pixels keep at least this many pixel sizes from the silhouette.
pub const EDGE_MARGIN: f64 = 1.0;

/// A lobe counts as wide on a pixel when n·κ·h_N² is at most this.
pub const LOBE_WIDE: f64 = 1.0;

/// Smooth pixels keep a point light at least 1/[`LIGHT_NEAR`] times their
/// extent in normal space away: L = (a − N)/|a − N| is singular at complex
/// normals about |a − N|/2 away or further, and that must stay well outside
/// the tensor rule's region of convergence.
pub const LIGHT_NEAR: f64 = 0.25;

/// Lobes narrower than this exponent get explicit peak breakpoints.
const PEAK_MIN_N: f64 = 20.0;

/// A lobe bounded by this on a pixel is negligible there.
const NEGLIGIBLE: f64 = 1e-15;

const V: DVec3 = DVec3::Z;

/// How hard the aa reference works.
#[derive(Debug, Clone, Copy)]
pub struct Quality {
    /// Target absolute error of a hard pixel's average (estimate).
    pub tol: f64,
    /// Gauss–Legendre order of the panels and of the smooth tensor rule.
    pub order: usize,
    /// Integrate every pixel that meets the disk with the adaptive method.
    pub force_adaptive: bool,
    /// Bisections allowed per 1-D integral.
    pub max_splits: usize,
}

impl Quality {
    /// What the accuracy tests use.
    pub const STANDARD: Quality = Quality {
        tol: 1e-9,
        order: 8,
        force_adaptive: false,
        max_splits: 4000,
    };
    /// The check of [`Quality::STANDARD`]: doubled order, 1000× tighter, and
    /// no smooth shortcut.
    pub const TIGHT: Quality = Quality {
        tol: 1e-12,
        order: 16,
        force_adaptive: true,
        max_splits: 40000,
    };
}

/// How a pixel was integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Class {
    Outside,
    Smooth,
    Hard,
}

/// One aa reference pixel.
#[derive(Debug, Clone, Copy)]
pub struct PixelValue {
    pub value: Rgb,
    pub err: f64,
    pub class: Class,
}

/// A reference image.
#[derive(Debug, Clone)]
pub struct RefImage {
    pub width: usize,
    pub height: usize,
    pub px: Vec<PixelValue>,
}

impl RefImage {
    /// Pixel (column i, row j), row 0 at the top.
    pub fn get(&self, i: usize, j: usize) -> Rgb {
        self.px[j * self.width + i].value
    }

    pub fn pixel(&self, i: usize, j: usize) -> PixelValue {
        self.px[j * self.width + i]
    }

    /// The largest a-posteriori error estimate of any pixel.
    pub fn max_err(&self) -> f64 {
        self.px.iter().map(|p| p.err).fold(0.0, f64::max)
    }

    pub fn count(&self, class: Class) -> usize {
        self.px.iter().filter(|p| p.class == class).count()
    }
}

/// Gauss–Legendre nodes and weights on [−1, 1], computed by Newton's method
/// on the Legendre polynomial.
#[derive(Debug, Clone)]
pub struct Rule {
    pub x: Vec<f64>,
    pub w: Vec<f64>,
}

/// P_q(t) and P_q'(t) by the three-term recurrence.
fn legendre(q: usize, t: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, t);
    for k in 1..q {
        let k = k as f64;
        let p2 = ((2.0 * k + 1.0) * t * p1 - k * p0) / (k + 1.0);
        p0 = p1;
        p1 = p2;
    }
    let q = q as f64;
    (p1, q * (t * p1 - p0) / (t * t - 1.0))
}

impl Rule {
    pub fn gauss_legendre(q: usize) -> Rule {
        assert!(q >= 2);
        let mut x = Vec::with_capacity(q);
        let mut w = Vec::with_capacity(q);
        for k in 0..q {
            let mut t = (std::f64::consts::PI * (k as f64 + 0.75) / (q as f64 + 0.5)).cos();
            for _ in 0..100 {
                let (p, d) = legendre(q, t);
                let dt = p / d;
                t -= dt;
                if dt.abs() < 1e-17 {
                    break;
                }
            }
            let (_, d) = legendre(q, t);
            x.push(t);
            w.push(2.0 / ((1.0 - t * t) * d * d));
        }
        Rule { x, w }
    }
}

fn add(a: Rgb, b: Rgb) -> Rgb {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn scale(a: Rgb, k: f64) -> Rgb {
    [a[0] * k, a[1] * k, a[2] * k]
}

fn max_abs_diff(a: Rgb, b: Rgb) -> f64 {
    (a[0] - b[0])
        .abs()
        .max((a[1] - b[1]).abs())
        .max((a[2] - b[2]).abs())
}

/// One Gauss–Legendre panel over [a, b].
fn panel<F: FnMut(f64) -> Rgb>(f: &mut F, a: f64, b: f64, rule: &Rule) -> Rgb {
    let c = 0.5 * (a + b);
    let r = 0.5 * (b - a);
    let mut s = [0.0; 3];
    for (x, w) in rule.x.iter().zip(&rule.w) {
        let v = f(c + r * x);
        s[0] += w * v[0];
        s[1] += w * v[1];
        s[2] += w * v[2];
    }
    scale(s, r)
}

struct Piece {
    a: f64,
    b: f64,
    left: Rgb,
    right: Rgb,
    err: f64,
}

fn make_piece<F: FnMut(f64) -> Rgb>(f: &mut F, a: f64, b: f64, whole: Rgb, rule: &Rule) -> Piece {
    let m = 0.5 * (a + b);
    let left = panel(f, a, m, rule);
    let right = panel(f, m, b, rule);
    let err = max_abs_diff(add(left, right), whole);
    Piece {
        a,
        b,
        left,
        right,
        err,
    }
}

/// Global adaptive Gauss–Legendre over consecutive breakpoints. Returns the
/// integral and the sum of the panels' |halves − whole| estimates.
fn adaptive<F: FnMut(f64) -> Rgb>(
    f: &mut F,
    breaks: &[f64],
    tol: f64,
    rule: &Rule,
    max_splits: usize,
) -> (Rgb, f64) {
    let mut pieces: Vec<Piece> = Vec::new();
    for w in breaks.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b > a {
            let whole = panel(f, a, b, rule);
            pieces.push(make_piece(f, a, b, whole, rule));
        }
    }
    let mut splits = 0;
    loop {
        let total: f64 = pieces.iter().map(|p| p.err).sum();
        if total <= tol || splits >= max_splits || pieces.is_empty() {
            break;
        }
        let (k, _) = pieces.iter().enumerate().fold((0, -1.0), |best, (k, p)| {
            if p.err > best.1 { (k, p.err) } else { best }
        });
        let p = pieces.swap_remove(k);
        let m = 0.5 * (p.a + p.b);
        if !(m > p.a && m < p.b) {
            // The panel cannot be split further in f64: keep it as it is.
            pieces.push(Piece { err: 0.0, ..p });
            continue;
        }
        let l = make_piece(f, p.a, m, p.left, rule);
        let r = make_piece(f, m, p.b, p.right, rule);
        pieces.push(l);
        pieces.push(r);
        splits += 1;
    }
    let mut v = [0.0; 3];
    let mut e = 0.0;
    for p in &pieces {
        v = add(v, add(p.left, p.right));
        e += p.err;
    }
    (v, e)
}

/// Sorts, keeps those strictly inside (lo, hi), drops near-duplicates and
/// returns lo, the kept points, hi.
fn clean_breaks(mut pts: Vec<f64>, lo: f64, hi: f64) -> Vec<f64> {
    let eps = 1e-14 * (hi - lo).abs().max(1e-300);
    pts.retain(|&t| t.is_finite() && t > lo + eps && t < hi - eps);
    pts.sort_by(f64::total_cmp);
    let mut out = vec![lo];
    for t in pts {
        if t - out.last().unwrap() > eps {
            out.push(t);
        }
    }
    out.push(hi);
    out
}

/// The interval of Σ c_k·X_k for intervals X_k.
fn lin_interval(c: [f64; 3], r: [(f64, f64); 3]) -> (f64, f64) {
    let mut lo = 0.0;
    let mut hi = 0.0;
    for k in 0..3 {
        let (a, b) = (c[k] * r[k].0, c[k] * r[k].1);
        lo += a.min(b);
        hi += a.max(b);
    }
    (lo, hi)
}

/// min and max of (t − c)² over t ∈ [lo, hi].
fn dist2_range(c: f64, (lo, hi): (f64, f64)) -> (f64, f64) {
    let dmin = if c < lo {
        lo - c
    } else if c > hi {
        c - hi
    } else {
        0.0
    };
    let dmax = (c - lo).abs().max((c - hi).abs());
    (dmin * dmin, dmax * dmax)
}

/// The smallest and largest distance from `p` to the box `ranges`.
fn box_distance(p: DVec3, ranges: [(f64, f64); 3]) -> (f64, f64) {
    let (mut lo, mut hi) = (0.0, 0.0);
    for k in 0..3 {
        let (a, b) = dist2_range(p[k], ranges[k]);
        lo += a;
        hi += b;
    }
    (lo.sqrt(), hi.sqrt())
}

/// (1 − d)^n for d ∈ [0, 2] as exp(n·ln1p(−d)), with the conventions of the
/// definition: n = 0 gives 1, d ≥ 1 (cos ≤ 0) gives 0 for n > 0.
fn pow1m(d: f64, n: f64) -> f64 {
    if n == 0.0 {
        1.0
    } else if d >= 1.0 {
        0.0
    } else {
        (n * (-d).ln_1p()).exp()
    }
}

/// The image-plane x of column edge i.
pub fn x_edge(i: f64, w: usize) -> f64 {
    -EXTENT + 2.0 * EXTENT * i / w as f64
}

/// The image-plane y of row edge j (edge 0 is the top).
pub fn y_edge(j: f64, h: usize) -> f64 {
    EXTENT - 2.0 * EXTENT * j / h as f64
}

/// The centre of pixel (i, j).
pub fn pixel_centre(i: usize, j: usize, w: usize, h: usize) -> (f64, f64) {
    (x_edge(i as f64 + 0.5, w), y_edge(j as f64 + 0.5, h))
}

/// Pixel (i, j) as (x0, x1, y_bottom, y_top).
pub fn pixel_rect(i: usize, j: usize, w: usize, h: usize) -> (f64, f64, f64, f64) {
    (
        x_edge(i as f64, w),
        x_edge(i as f64 + 1.0, w),
        y_edge(j as f64 + 1.0, h),
        y_edge(j as f64, h),
    )
}

/// The exact area of the unit disk inside [x0, x1] × [y0, y1], from the
/// antiderivative of √(1 − y²). Independent of the quadrature.
pub fn disk_rect_area(x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
    // ∫ √(1 − y²) dy = (y√(1 − y²) + asin y)/2.
    let big_s = |y: f64| {
        let y = y.clamp(-1.0, 1.0);
        0.5 * (y * ((1.0 - y) * (1.0 + y)).max(0.0).sqrt() + y.asin())
    };
    let mut pts = vec![-1.0, 1.0];
    for x in [x0, x1] {
        if x.abs() < 1.0 {
            let s = (1.0 - x * x).sqrt();
            pts.extend([s, -s]);
        }
    }
    let ys = clean_breaks(pts, y0, y1);
    let mut area = 0.0;
    for w in ys.windows(2) {
        let (a, b) = (w[0], w[1]);
        let m = 0.5 * (a + b);
        if m.abs() >= 1.0 {
            continue;
        }
        let sm = (1.0 - m * m).sqrt();
        // On (a, b) the clipping case is constant: pick it at the midpoint.
        let hi_is_s = sm < x1;
        let lo_is_s = -sm > x0;
        let hi = if hi_is_s { sm } else { x1 };
        let lo = if lo_is_s { -sm } else { x0 };
        if hi <= lo {
            continue;
        }
        let int_s = big_s(b) - big_s(a);
        let int_hi = if hi_is_s { int_s } else { x1 * (b - a) };
        let int_lo = if lo_is_s { -int_s } else { x0 * (b - a) };
        area += int_hi - int_lo;
    }
    area
}

/// The exact IEC 61966-2-1 encoding of a linear value, clamped to [0, 1].
pub fn srgb_encode_exact(v: f64) -> f64 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// The correctly rounded 8-bit sRGB code of a linear value.
pub fn srgb8_exact(v: f64) -> u8 {
    (255.0 * srgb_encode_exact(v)).round() as u8
}

#[derive(Debug, Clone)]
struct RefLight {
    /// Directional: the unit L. Point: the light's position.
    a: DVec3,
    /// The terminator is the plane N·a = b on the unit sphere: b = 0 for a
    /// directional light, b = 1 for a point light (N·(a − N) = N·a − 1).
    b: f64,
    point: bool,
    /// A point light at or inside the sphere (|a| ≤ 1) lights nothing.
    dark: bool,
    diffuse: Rgb,
    specular: Rgb,
    /// The specular term can contribute.
    spec_on: bool,
    /// Directional: the constant H (None for L = −V).
    h: Option<DVec3>,
    /// The highlight peak, the normal N* with N* = H(N*) (directional: H);
    /// None when there is none on the visible hemisphere.
    peak: Option<DVec3>,
    /// How many times faster than for a directional light the lobe falls off
    /// around the peak: 1 + |dH/dN| ≤ 1 + 1/(|a − N*|·|L* + V|); 1 for a
    /// directional light.
    stretch: f64,
    /// Directional: |L + V|²/4.
    c2: f64,
    /// The Phong kink R·V = 0, when it matters (Phong, 0 < n < 8).
    kink: Option<KinkCurve>,
    /// The horizontal tangents of the kink's image.
    kink_ys: Vec<f64>,
}

impl RefLight {
    /// L and N·L at the unit normal `nrm`. For a point light N·L is written
    /// (N·a − 1)/|a − N|, so that its sign is exactly that of the terminator
    /// plane's N·a − b.
    fn at(&self, nrm: DVec3) -> (DVec3, f64) {
        if self.point {
            let d = self.a - nrm;
            let len = d.length();
            (d / len, (nrm.dot(self.a) - 1.0) / len)
        } else {
            (self.a, nrm.dot(self.a))
        }
    }

    /// For a point light closer to the sphere than its radius, ε = |a| − 1,
    /// the smallest |a − N|.
    fn near_scale(&self) -> Option<f64> {
        let e = self.a.length() - 1.0;
        (self.point && !self.dark && e < 1.0).then_some(e)
    }

    /// R·V times a positive factor (|a − N| for a point light): its zero set
    /// is the Phong kink. For unit N, R·V = 2(N·L)N_z − L_z.
    fn kink_value(&self, nrm: DVec3) -> f64 {
        2.0 * (nrm.dot(self.a) - self.b) * nrm.z - (self.a.z - self.b * nrm.z)
    }
}

/// The fixed point N = H(N) of a point light at `a`, H(N) = normalize(L + V),
/// L = normalize(a − N): the normal at the highlight's peak (where R = V),
/// where the view ray is mirrored into the light. Newton's method in the
/// tangent plane of the current iterate, with a central-difference Jacobian,
/// from the peak of a light at infinity in the direction of `a`. None when it
/// does not converge to a point of the visible hemisphere, e.g. a light
/// behind the sphere. At the fixed point N·L = H·L = |L + V|/2 ≥ 0, so it is
/// lit whenever it exists.
fn point_peak(a: DVec3) -> Option<DVec3> {
    let hf = |n: DVec3| -> Option<DVec3> { ((a - n).try_normalize()? + V).try_normalize() };
    let starts = [(a.normalize() + V).try_normalize(), Some(V)];
    for start in starts.into_iter().flatten() {
        let mut n = start;
        for _ in 0..60 {
            let t1 = n.any_orthonormal_vector();
            let t2 = n.cross(t1);
            let res = |u: f64, v: f64| -> Option<(f64, f64)> {
                let m = (n + u * t1 + v * t2).normalize();
                let e = m - hf(m)?;
                Some((e.dot(t1), e.dot(t2)))
            };
            let Some((f, g)) = res(0.0, 0.0) else { break };
            let e = 1e-6;
            let (Some(pu), Some(mu), Some(pv), Some(mv)) =
                (res(e, 0.0), res(-e, 0.0), res(0.0, e), res(0.0, -e))
            else {
                break;
            };
            let (j11, j21) = ((pu.0 - mu.0) / (2.0 * e), (pu.1 - mu.1) / (2.0 * e));
            let (j12, j22) = ((pv.0 - mv.0) / (2.0 * e), (pv.1 - mv.1) / (2.0 * e));
            let det = j11 * j22 - j12 * j21;
            if det.is_nan() || det.abs() <= 1e-300 {
                break;
            }
            let mut du = -(j22 * f - j12 * g) / det;
            let mut dv = -(-j21 * f + j11 * g) / det;
            let len = du.hypot(dv);
            if len > 0.25 {
                du *= 0.25 / len;
                dv *= 0.25 / len;
            }
            n = (n + du * t1 + dv * t2).normalize();
            if len < 1e-15 {
                break;
            }
        }
        if let Some(h) = hf(n)
            && (n - h).length() < 1e-13
            && n.z > 0.0
        {
            return Some(n);
        }
    }
    None
}

/// The curve R·V = 0 on the unit sphere for a directional light, explicitly
/// parametrised.
///
/// For unit N, R·V = 2(N·L)(N·V) − L·V = Nᵀ Q N with
/// Q = L Vᵀ + V Lᵀ − (L·V) I, whose eigenvectors are H (eigenvalue 1),
/// ŵ = (L − V)/|L − V| (−1) and û = H × ŵ (−k, k = L·V). With
/// N = aH + bŵ + cû the curve is a² = b² + k c², a² + b² + c² = 1:
///
/// - k ≥ 0: b = cos t/√2, c = sin t/√(1 + k), a = ±√(1 − b² − c²);
/// - k < 0: a = cos t/√2, c = sin t/√(1 − k), b = ±√(1 − a² − c²);
///
/// two smooth closed branches in t ∈ [0, 2π).
#[derive(Debug, Clone, Copy)]
struct Kink {
    h: DVec3,
    w: DVec3,
    u: DVec3,
    k: f64,
}

/// A closed piece of the Phong kink of a point light, parametrised smoothly
/// over t ∈ [0, 2π).
///
/// With |a − N| > 0, R·V = 0 is 2(N·a − 1)N_z − (a_z − N_z) = 0: for each
/// height z ≠ 0 the plane a_x x + a_y y = c(z) = q(z)/(2z),
/// q(z) = a_z + z − 2a_z z², cut with the circle x² + y² = 1 − z². That line
/// meets the circle where D(z) = r²(1 − z²) − c² ≥ 0 (r² = a_x² + a_y²), and
/// 4z²D(z) = P(z) = −4|a|²z⁴ + 4a_z z³ + (4|a|² − 1)z² − 2a_z z − a_z², a
/// quartic whose real roots are found exactly (isolated between the roots of
/// its derivatives). On an interval [z₁, z₂] where P ≥ 0 the curve is one
/// closed loop: z = z_m + z_r cos t and the two intersection points
/// (c·(a_x, a_y) ± √D·(−a_y, a_x))/r² taken with the sign of sin t, which
/// is smooth in t because √D vanishes like √((z − z₁)(z₂ − z)) = z_r|sin t|.
/// A light on the z axis (r < 1e-6·|a|, where the roots of P pair up too
/// closely to separate) gives circles z = const at the roots of q instead
/// (exact for r = 0).
#[derive(Debug, Clone, Copy)]
enum KinkLoop {
    Band { a: DVec3, zm: f64, zr: f64 },
    Circle { z: f64 },
}

impl KinkLoop {
    fn point(&self, t: f64) -> DVec3 {
        let (sn, cs) = t.sin_cos();
        match *self {
            KinkLoop::Band { a, zm, zr } => {
                let z = zm + zr * cs;
                let r2 = a.x * a.x + a.y * a.y;
                let c = (a.z + z - 2.0 * a.z * z * z) / (2.0 * z);
                let d = r2 * (1.0 - z * z) - c * c;
                let sq = d.max(0.0).sqrt().copysign(sn);
                DVec3::new((c * a.x - sq * a.y) / r2, (c * a.y + sq * a.x) / r2, z)
            }
            KinkLoop::Circle { z } => {
                let rho = (1.0 - z * z).max(0.0).sqrt();
                DVec3::new(rho * cs, rho * sn, z)
            }
        }
    }

    /// The loops of the kink of a point light at `a` (|a| > 1) that reach
    /// the visible hemisphere.
    fn of_point_light(a: DVec3) -> Vec<KinkLoop> {
        let r = a.x.hypot(a.y);
        let mut out = Vec::new();
        if r < 1e-6 * a.length() {
            // q(z) = −2a_z z² + z + a_z = 0.
            for z in poly_roots(&[a.z, 1.0, -2.0 * a.z], 0.0, 1.0) {
                if z > 0.0 {
                    out.push(KinkLoop::Circle { z });
                }
            }
            return out;
        }
        let a2 = a.length_squared();
        let p = [-a.z * a.z, -2.0 * a.z, 4.0 * a2 - 1.0, 4.0 * a.z, -4.0 * a2];
        let mut zs = vec![-1.0];
        zs.extend(poly_roots(&p, -1.0, 1.0));
        zs.push(1.0);
        for w in zs.windows(2) {
            let (z1, z2) = (w[0], w[1]);
            if z2 > z1 && z2 > 0.0 && poly_eval(&p, 0.5 * (z1 + z2)) > 0.0 {
                out.push(KinkLoop::Band {
                    a,
                    zm: 0.5 * (z1 + z2),
                    zr: 0.5 * (z2 - z1),
                });
            }
        }
        out
    }
}

/// Σ c_k z^k.
fn poly_eval(c: &[f64], z: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ck| acc * z + ck)
}

/// The real roots in [lo, hi] of Σ c_k z^k: between consecutive roots of the
/// derivative (found the same way) the polynomial is monotone, so each sign
/// change there brackets exactly one root, which is bisected to full
/// precision. Roots of even multiplicity are not reported.
fn poly_roots(c: &[f64], lo: f64, hi: f64) -> Vec<f64> {
    let mut deg = c.len().saturating_sub(1);
    while deg > 0 && c[deg] == 0.0 {
        deg -= 1;
    }
    if deg == 0 {
        return Vec::new();
    }
    let c = &c[..=deg];
    let dc: Vec<f64> = (1..=deg).map(|k| k as f64 * c[k]).collect();
    let mut pts = vec![lo];
    pts.extend(poly_roots(&dc, lo, hi));
    pts.push(hi);
    let mut out: Vec<f64> = Vec::new();
    for w in pts.windows(2) {
        let (mut a, mut b) = (w[0], w[1]);
        let (fa, fb) = (poly_eval(c, a), poly_eval(c, b));
        if fa == 0.0 {
            out.push(a);
        } else if fb != 0.0 && (fa < 0.0) != (fb < 0.0) {
            let a_neg = fa < 0.0;
            for _ in 0..200 {
                let m = 0.5 * (a + b);
                if !(m > a && m < b) {
                    break;
                }
                if (poly_eval(c, m) < 0.0) == a_neg {
                    a = m;
                } else {
                    b = m;
                }
            }
            out.push(0.5 * (a + b));
        }
    }
    if poly_eval(c, hi) == 0.0 {
        out.push(hi);
    }
    out.dedup();
    out
}

/// The Phong kink of one light.
#[derive(Debug, Clone)]
enum KinkCurve {
    Directional(Kink),
    Point(Vec<KinkLoop>),
}

impl KinkCurve {
    /// Each smooth closed branch of the curve as a parametrisation over
    /// t ∈ [0, 2π).
    fn branches(&self) -> Vec<Box<dyn Fn(f64) -> DVec3 + '_>> {
        match self {
            KinkCurve::Directional(k) => [1.0, -1.0]
                .into_iter()
                .map(|branch| Box::new(move |t| k.point(branch, t)) as Box<dyn Fn(f64) -> DVec3>)
                .collect(),
            KinkCurve::Point(loops) => loops
                .iter()
                .map(|l| Box::new(move |t| l.point(t)) as Box<dyn Fn(f64) -> DVec3>)
                .collect(),
        }
    }

    /// The image y of every local extreme of y along the curve (horizontal
    /// tangents of its image), by sampling and golden-section refinement.
    fn y_extremes(&self) -> Vec<f64> {
        let mut out = Vec::new();
        for p in self.branches() {
            let y = |t: f64| p(t).y;
            for m in 0..KINK_SAMPLES {
                let (t0, t1, t2) = (kink_t(m), kink_t(m + 1), kink_t(m + 2));
                let (y0, y1, y2) = (y(t0), y(t1), y(t2));
                for sign in [1.0, -1.0] {
                    // A local maximum of sign·y in [t0, t2].
                    if sign * y1 >= sign * y0 && sign * y1 > sign * y2 {
                        let (mut a, mut b) = (t0, t2);
                        let g = 0.5 * (5f64.sqrt() - 1.0);
                        for _ in 0..80 {
                            let c = b - g * (b - a);
                            let d = a + g * (b - a);
                            if sign * y(c) > sign * y(d) {
                                b = d;
                            } else {
                                a = c;
                            }
                        }
                        out.push(y(0.5 * (a + b)));
                    }
                }
            }
        }
        out
    }

    /// The image y where the curve crosses the vertical line x = xe.
    fn crossings(&self, xe: f64, out: &mut Vec<f64>) {
        for p in self.branches() {
            let x = |t: f64| p(t).x - xe;
            let mut prev = x(0.0);
            for m in 1..=KINK_SAMPLES {
                let cur = x(kink_t(m));
                if (prev < 0.0) != (cur < 0.0) {
                    out.push(p(bisect(&x, kink_t(m - 1), kink_t(m), prev < 0.0)).y);
                }
                prev = cur;
            }
        }
    }
}

/// A root of `f` in [a, b], where f(a) < 0 exactly when `a_neg`: bisected
/// until the midpoint no longer lies strictly between the ends (f64 limit).
fn bisect(f: &impl Fn(f64) -> f64, mut a: f64, mut b: f64, a_neg: bool) -> f64 {
    for _ in 0..80 {
        let mid = 0.5 * (a + b);
        if mid <= a.min(b) || mid >= a.max(b) {
            break;
        }
        if (f(mid) < 0.0) == a_neg {
            a = mid;
        } else {
            b = mid;
        }
    }
    0.5 * (a + b)
}

const KINK_SAMPLES: usize = 720;

fn kink_t(m: usize) -> f64 {
    std::f64::consts::TAU * m as f64 / KINK_SAMPLES as f64
}

impl Kink {
    fn new(l: DVec3, h: DVec3) -> Self {
        let d = l - V;
        let w = if d.length() > 1e-12 {
            d.normalize()
        } else {
            h.any_orthonormal_vector()
        };
        Kink {
            h,
            w,
            u: h.cross(w),
            k: l.z,
        }
    }

    fn point(&self, branch: f64, t: f64) -> DVec3 {
        let (sn, cs) = t.sin_cos();
        let (a, b, c) = if self.k >= 0.0 {
            let b = cs * std::f64::consts::FRAC_1_SQRT_2;
            let c = sn / (1.0 + self.k).sqrt();
            (branch * (1.0 - b * b - c * c).max(0.0).sqrt(), b, c)
        } else {
            let a = cs * std::f64::consts::FRAC_1_SQRT_2;
            let c = sn / (1.0 - self.k).sqrt();
            (a, branch * (1.0 - a * a - c * c).max(0.0).sqrt(), c)
        };
        a * self.h + b * self.w + c * self.u
    }
}

/// The scene, in f64.
#[derive(Debug, Clone)]
pub struct Reference {
    ambient: Rgb,
    background: Rgb,
    lights: Vec<RefLight>,
    model: Model,
    n: f64,
}

fn rgb(v: glam::Vec3) -> Rgb {
    [f64::from(v.x), f64::from(v.y), f64::from(v.z)]
}

fn mul3(a: Rgb, b: Rgb, k: f64) -> Rgb {
    [a[0] * b[0] * k, a[1] * b[1] * k, a[2] * b[2] * k]
}

impl Reference {
    pub fn new(scene: &Scene) -> Self {
        let m = &scene.material;
        let n = f64::from(m.shininess);
        let lights = scene
            .lights
            .iter()
            .map(|light| {
                let color = rgb(light.color());
                let diffuse = mul3(color, rgb(m.diffuse_color), f64::from(m.kd));
                let specular = mul3(color, rgb(m.specular_color), f64::from(m.ks));
                let spec_on = scene.model != Model::Lambert && specular.iter().any(|&c| c != 0.0);
                let small_n_phong = spec_on && scene.model == Model::Phong && n > 0.0 && n < 8.0;
                match *light {
                    Light::Spot { .. } => {
                        unreachable!("the lab-sphere reference has no spot lights")
                    }
                    Light::Directional { direction, .. } => {
                        let l = direction.as_dvec3().normalize();
                        let s = l + V;
                        let len = s.length();
                        let h = (len > 0.0).then(|| s / len);
                        let kink = match h {
                            Some(h) if small_n_phong => {
                                Some(KinkCurve::Directional(Kink::new(l, h)))
                            }
                            _ => None,
                        };
                        let kink_ys = kink.as_ref().map(|k| k.y_extremes()).unwrap_or_default();
                        RefLight {
                            a: l,
                            b: 0.0,
                            point: false,
                            dark: false,
                            diffuse,
                            specular,
                            spec_on,
                            h,
                            peak: h,
                            stretch: 1.0,
                            c2: 0.25 * len * len,
                            kink,
                            kink_ys,
                        }
                    }
                    Light::Point { position, .. } => {
                        let a = position.as_dvec3();
                        let dark = a.length_squared() <= 1.0;
                        let peak = if dark { None } else { point_peak(a) };
                        let stretch = peak.map_or(1.0, |p| {
                            let l = (a - p).normalize();
                            1.0 + 1.0 / ((a - p).length() * (l + V).length())
                        });
                        let kink = (small_n_phong && !dark)
                            .then(|| KinkCurve::Point(KinkLoop::of_point_light(a)));
                        let kink_ys = kink.as_ref().map(|k| k.y_extremes()).unwrap_or_default();
                        RefLight {
                            a,
                            b: 1.0,
                            point: true,
                            dark,
                            diffuse,
                            specular,
                            spec_on: spec_on && !dark,
                            h: None,
                            peak,
                            stretch,
                            c2: 0.0,
                            kink,
                            kink_ys,
                        }
                    }
                }
            })
            .collect();
        Self {
            ambient: mul3(
                rgb(scene.ambient_light),
                rgb(m.ambient_color),
                f64::from(m.ka),
            ),
            background: rgb(scene.background),
            lights,
            model: scene.model,
            n,
        }
    }

    /// For each light, the normal at its highlight's peak (N = H(N); for a
    /// directional light H), as the reference found it.
    pub fn peaks(&self) -> Vec<Option<DVec3>> {
        self.lights.iter().map(|lt| lt.peak).collect()
    }

    /// d = 1 − cos of the lobe (1 − N·H or 1 − R·V) of one light at unit
    /// normal `nrm`, where L = `l` and N·L = `ndl`, written without
    /// cancellation; None where H is undefined (L = −V).
    fn lobe_d(&self, lt: &RefLight, nrm: DVec3, l: DVec3, ndl: f64) -> Option<f64> {
        match self.model {
            Model::Lambert => None,
            Model::BlinnPhong => {
                let h = if lt.point {
                    (l + V).try_normalize()
                } else {
                    lt.h
                };
                h.map(|h| 0.5 * (nrm - h).length_squared())
            }
            Model::Phong => {
                let r = 2.0 * ndl * nrm - l;
                Some(0.5 * (r - V).length_squared())
            }
        }
    }

    /// The ungated lobe of one light at unit normal `nrm`, where L = `l` and
    /// N·L = `ndl`.
    fn lobe(&self, lt: &RefLight, nrm: DVec3, l: DVec3, ndl: f64) -> f64 {
        if self.model == Model::Lambert {
            return 0.0;
        }
        match self.lobe_d(lt, nrm, l, ndl) {
            Some(d) => pow1m(d, self.n),
            None => {
                if self.n == 0.0 {
                    1.0
                } else {
                    0.0
                }
            }
        }
    }

    /// Lo at a unit normal on the visible hemisphere.
    pub fn shade(&self, nrm: DVec3) -> Rgb {
        let mut lo = self.ambient;
        for lt in &self.lights {
            if lt.dark {
                continue;
            }
            let (l, ndl) = lt.at(nrm);
            if ndl > 0.0 {
                let spec = if lt.spec_on {
                    self.lobe(lt, nrm, l, ndl)
                } else {
                    0.0
                };
                for ((o, d), s) in lo.iter_mut().zip(lt.diffuse).zip(lt.specular) {
                    *o += d * ndl + s * spec;
                }
            }
        }
        lo
    }

    /// Lo at image point (x, y): the closed form.
    pub fn radiance(&self, x: f64, y: f64) -> Rgb {
        let r2 = x * x + y * y;
        if r2 > 1.0 {
            return self.background;
        }
        self.shade(DVec3::new(x, y, (1.0 - r2).sqrt()))
    }

    /// The centre-mode reference image.
    pub fn centre_image(&self, w: usize, h: usize) -> Vec<Rgb> {
        let mut out = Vec::with_capacity(w * h);
        for j in 0..h {
            for i in 0..w {
                let (x, y) = pixel_centre(i, j, w, h);
                out.push(self.radiance(x, y));
            }
        }
        out
    }

    /// The pixel centres within `band` of a discontinuity of Lo, where an
    /// evaluation with rounded coordinates could fall on the other side:
    /// (i, j, distance, jump), with the distance measured in N·L for a
    /// terminator (where the gated specular jumps) and in 1 − x² − y² for the
    /// silhouette, and the jump the largest change of any channel across it.
    pub fn centre_near_discontinuities(
        &self,
        w: usize,
        h: usize,
        band: f64,
    ) -> Vec<(usize, usize, f64, f64)> {
        let mut out = Vec::new();
        for j in 0..h {
            for i in 0..w {
                let (x, y) = pixel_centre(i, j, w, h);
                let q = 1.0 - x * x - y * y;
                if q.abs() < band {
                    let inside = self.shade(DVec3::new(x, y, q.max(0.0).sqrt()));
                    out.push((i, j, q.abs(), max_abs_diff(inside, self.background)));
                }
                if q >= 0.0 {
                    let nrm = DVec3::new(x, y, q.sqrt());
                    for lt in self.lights.iter().filter(|lt| !lt.dark) {
                        let (l, ndl) = lt.at(nrm);
                        if ndl.abs() < band {
                            let spec = if lt.spec_on {
                                self.lobe(lt, nrm, l, ndl.abs())
                            } else {
                                0.0
                            };
                            let jump = lt.specular.iter().fold(0.0f64, |m, c| m.max(c * spec));
                            out.push((i, j, ndl.abs(), jump));
                        }
                    }
                }
            }
        }
        out
    }

    fn spec_matters(&self, lt: &RefLight) -> bool {
        lt.spec_on && self.n > 0.0
    }

    /// Conservative classification of the square [x0, x1] × [y0, y1].
    pub fn classify(&self, x0: f64, x1: f64, y0: f64, y1: f64) -> Class {
        let nx = 0.0f64.clamp(x0, x1);
        let ny = 0.0f64.clamp(y0, y1);
        let r2min = nx * nx + ny * ny;
        if r2min >= 1.0 {
            return Class::Outside;
        }
        let r2max = (x0 * x0).max(x1 * x1) + (y0 * y0).max(y1 * y1);
        let hpix = (x1 - x0).max(y1 - y0);
        let rlim = 1.0 - EDGE_MARGIN * hpix;
        if rlim <= 0.0 || r2max > rlim * rlim {
            return Class::Hard;
        }
        let zr = ((1.0 - r2max).sqrt(), (1.0 - r2min).sqrt());
        let ranges = [(x0, x1), (y0, y1), zr];
        let h_n2 = (x1 - x0).powi(2) + (y1 - y0).powi(2) + (zr.1 - zr.0).powi(2);
        for lt in self.lights.iter().filter(|lt| !lt.dark) {
            // N·L has the sign of N·a − b.
            let (lo, hi) = lin_interval(lt.a.to_array(), ranges);
            if hi <= lt.b {
                continue; // unlit everywhere on the square
            }
            if lo <= lt.b {
                return Class::Hard; // the terminator may cross
            }
            if lt.point && h_n2.sqrt() > LIGHT_NEAR * box_distance(lt.a, ranges).0 {
                return Class::Hard; // the light is too close for the tensor rule
            }
            if !self.spec_matters(lt) {
                continue;
            }
            if lt.point {
                if !self.point_lobe_is_smooth(lt, x0, x1, y0, y1, ranges, r2max, h_n2) {
                    return Class::Hard;
                }
                continue;
            }
            let Some(h) = lt.h else { continue };
            let (mut dmin, mut dmax) = (0.0, 0.0);
            for k in 0..3 {
                let (a, b) = dist2_range(h[k], ranges[k]);
                dmin += 0.5 * a;
                dmax += 0.5 * b;
            }
            let dmax = dmax.min(2.0);
            let g = |d: f64| d * (2.0 - d);
            let (d_lo, kappa) = match self.model {
                Model::BlinnPhong => (dmin, 1.0),
                // 1 − R·V = 2c²·d(2 − d) + (e·w)²/2 with d = 1 − N·H, e = N − H,
                // w = L − V: at least 2c²·min g over [dmin, dmax].
                Model::Phong => (2.0 * lt.c2 * g(dmin).min(g(dmax)), 4.0),
                Model::Lambert => continue,
            };
            let bound = pow1m(d_lo, self.n);
            if bound > NEGLIGIBLE && self.n * kappa * h_n2 > LOBE_WIDE {
                return Class::Hard;
            }
            if self.model == Model::Phong && self.n < 8.0 && bound > 0.0 {
                // R·V ≥ 1 − 2c²·max g − d·|w|², |w|² = 4(1 − c²).
                let gmax = if dmin <= 1.0 && dmax >= 1.0 {
                    1.0
                } else {
                    g(dmin).max(g(dmax))
                };
                let rv_lo = 1.0 - 2.0 * lt.c2 * gmax - dmax * 4.0 * (1.0 - lt.c2);
                if rv_lo <= 0.0 {
                    return Class::Hard;
                }
            }
        }
        Class::Smooth
    }

    /// The point-light part of [`Reference::classify`] for a square lit
    /// everywhere: whether the lobe is negligible (≤ [`NEGLIGIBLE`]) or wide
    /// on it, and for Phong with n < 8 R·V > 0 wherever it is not zero.
    ///
    /// The bounds are Lipschitz bounds along the segment from the centre's
    /// normal N_c to any normal N of the square, which lies in the box
    /// `ranges` ⊇ the square's normals (convex, so the segment stays in it).
    /// On the box |a − N| ≥ δ (the box's distance from a) and
    /// L = (a − N)/|a − N| has |dL/dN| = 1/|a − N| ≤ 1/δ = G_L. Then
    ///
    /// - Blinn-Phong: H = (L + V)/|L + V| has |dH/dN| ≤ G_L/λ with λ a
    ///   lower bound of |L + V| = √(2 + 2L_z) on the box, so
    ///   |N − H(N)| ≥ |N_c − H_c| − (1 + G_L/λ)·ρ, ρ the box's largest
    ///   distance from N_c, and d = 1 − N·H = |N − H|²/2 at unit N;
    /// - Phong: R = 2(N·L)N − L has
    ///   |dR| ≤ 4|N||dN| + |(2NNᵀ − I)dL| ≤ (4ν + max(1, 2ν² − 1)·G_L)|dN|
    ///   with ν ≥ |N| on the box, and d = 1 − R·V = |R − V|²/2.
    ///
    /// A lobe counts as wide when n·g²·h_N² ≤ [`LOBE_WIDE`], with g the rate
    /// at which its argument (N − H or R − V) turns with N on the sphere:
    /// 1 + G_L/λ and 2 + G_L (1 and 2 for a directional light, the κ = g²
    /// of the directional case).
    #[allow(clippy::too_many_arguments)]
    fn point_lobe_is_smooth(
        &self,
        lt: &RefLight,
        x0: f64,
        x1: f64,
        y0: f64,
        y1: f64,
        ranges: [(f64, f64); 3],
        r2max: f64,
        h_n2: f64,
    ) -> bool {
        let (dist_lo, dist_hi) = box_distance(lt.a, ranges);
        if dist_lo <= 0.0 {
            return false;
        }
        let gl = 1.0 / dist_lo;
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let nc = DVec3::new(cx, cy, (1.0 - cx * cx - cy * cy).max(0.0).sqrt());
        let rho = (0..3)
            .map(|k| dist2_range(nc[k], ranges[k]).1)
            .sum::<f64>()
            .sqrt();
        let (l, ndl) = lt.at(nc);
        let (e0, g, g_wide) = match self.model {
            Model::BlinnPhong => {
                let num = lt.a.z - ranges[2].1;
                let lz_lo = if num >= 0.0 {
                    num / dist_hi
                } else {
                    num / dist_lo
                };
                let lv2 = 2.0 + 2.0 * lz_lo;
                let Some(h) = (l + V).try_normalize() else {
                    return false;
                };
                if lv2.is_nan() || lv2 <= 0.0 {
                    return false;
                }
                let g = 1.0 + gl / lv2.sqrt();
                ((nc - h).length(), g, g)
            }
            Model::Phong => {
                let nu = (r2max + ranges[2].1 * ranges[2].1).sqrt();
                let r = 2.0 * ndl * nc - l;
                (
                    (r - V).length(),
                    4.0 * nu + (2.0 * nu * nu - 1.0).max(1.0) * gl,
                    2.0 + gl,
                )
            }
            Model::Lambert => return true,
        };
        let e = e0 - g * rho;
        let d_lo = if e > 0.0 { 0.5 * e * e } else { 0.0 };
        let bound = pow1m(d_lo, self.n);
        if bound > NEGLIGIBLE && self.n * g_wide * g_wide * h_n2 > LOBE_WIDE {
            return false;
        }
        // R·V > 0 ⟺ |R − V| < √2.
        if self.model == Model::Phong
            && self.n < 8.0
            && bound > 0.0
            && e0 + g * rho >= std::f64::consts::SQRT_2
        {
            return false;
        }
        true
    }

    /// The aa value of pixel (i, j) of a w×h image.
    pub fn aa_pixel(
        &self,
        i: usize,
        j: usize,
        w: usize,
        h: usize,
        q: &Quality,
        rule: &Rule,
    ) -> PixelValue {
        let (x0, x1, y0, y1) = pixel_rect(i, j, w, h);
        self.aa_rect(x0, x1, y0, y1, q, rule)
    }

    /// The average of Lo over [x0, x1] × [y0, y1].
    pub fn aa_rect(
        &self,
        x0: f64,
        x1: f64,
        y0: f64,
        y1: f64,
        q: &Quality,
        rule: &Rule,
    ) -> PixelValue {
        let mut class = self.classify(x0, x1, y0, y1);
        if q.force_adaptive && class == Class::Smooth {
            class = Class::Hard;
        }
        match class {
            Class::Outside => PixelValue {
                value: self.background,
                err: 0.0,
                class,
            },
            Class::Smooth => {
                let (cx, rx) = (0.5 * (x0 + x1), 0.5 * (x1 - x0));
                let (cy, ry) = (0.5 * (y0 + y1), 0.5 * (y1 - y0));
                let mut s = [0.0; 3];
                for (yk, wy) in rule.x.iter().zip(&rule.w) {
                    let y = cy + ry * yk;
                    for (xk, wx) in rule.x.iter().zip(&rule.w) {
                        let v = self.radiance(cx + rx * xk, y);
                        let ww = wx * wy;
                        s[0] += ww * v[0];
                        s[1] += ww * v[1];
                        s[2] += ww * v[2];
                    }
                }
                PixelValue {
                    value: scale(s, 0.25),
                    err: 0.0,
                    class,
                }
            }
            Class::Hard => {
                let (value, err) = self.hard_rect(x0, x1, y0, y1, q, rule);
                PixelValue { value, err, class }
            }
        }
    }

    /// The aa reference image.
    pub fn aa_image(&self, w: usize, h: usize, q: Quality) -> RefImage {
        let rule = Rule::gauss_legendre(q.order);
        let rows: Vec<Vec<PixelValue>> = (0..h)
            .into_par_iter()
            .map(|j| {
                (0..w)
                    .map(|i| self.aa_pixel(i, j, w, h, &q, &rule))
                    .collect()
            })
            .collect();
        RefImage {
            width: w,
            height: h,
            px: rows.into_iter().flatten().collect(),
        }
    }

    /// The adaptive integral over a rectangle: (average, error estimate).
    fn hard_rect(
        &self,
        x0: f64,
        x1: f64,
        y0: f64,
        y1: f64,
        q: &Quality,
        rule: &Rule,
    ) -> (Rgb, f64) {
        let (hx, hy) = (x1 - x0, y1 - y0);
        let ys = self.y_breaks(x0, x1, y0, y1);
        let nseg = ys.len() - 1;
        let row_tol = 0.01 * q.tol * hx;
        let mut row_err = 0.0f64;
        let mut f = |u: f64| -> Rgb {
            let k = (u.floor().max(0.0) as usize).min(nseg - 1);
            let t = u - k as f64;
            let (a, b) = (ys[k], ys[k + 1]);
            let y = a + (b - a) * t * t * (3.0 - 2.0 * t);
            let dy = (b - a) * 6.0 * t * (1.0 - t);
            let (v, e) = self.row(y, x0, x1, row_tol, q, rule);
            row_err = row_err.max(e);
            scale(v, dy)
        };
        let ubreaks: Vec<f64> = (0..=nseg).map(|k| k as f64).collect();
        let (v, e) = adaptive(&mut f, &ubreaks, 0.98 * q.tol * hx * hy, rule, q.max_splits);
        let area = hx * hy;
        (scale(v, 1.0 / area), (e + row_err * hy) / area)
    }

    /// Where the row integral I(y) over [x0, x1] may fail to be smooth.
    fn y_breaks(&self, x0: f64, x1: f64, y0: f64, y1: f64) -> Vec<f64> {
        let mut pts = Vec::new();
        // The disk edge crossing the vertical sides, and its top and bottom.
        for xe in [x0, x1] {
            if xe.abs() < 1.0 {
                let s = ((1.0 - xe) * (1.0 + xe)).sqrt();
                pts.extend([s, -s]);
            }
        }
        if x0 < 0.0 && x1 > 0.0 {
            pts.extend([1.0, -1.0]);
        }
        for (k, lt) in self.lights.iter().enumerate() {
            if lt.dark {
                continue;
            }
            let (l, pb) = (lt.a, lt.b);
            // The terminator N·a = b on the vertical side x = xe:
            // a_z√(1 − xe² − y²) = b − a_x xe − a_y y, squared:
            // (a_y² + a_z²)y² − 2a_y(b − a_x xe)y + (b − a_x xe)² − a_z²(1 − xe²) = 0.
            let qa = l.y * l.y + l.z * l.z;
            if qa > 1e-300 {
                for xe in [x0, x1] {
                    let m = pb - l.x * xe;
                    let qb = -2.0 * l.y * m;
                    let qc = m * m - l.z * l.z * (1.0 - xe * xe);
                    let disc = qb * qb - 4.0 * qa * qc;
                    if disc >= 0.0 {
                        let sq = disc.sqrt();
                        pts.extend([(-qb + sq) / (2.0 * qa), (-qb - sq) / (2.0 * qa)]);
                    }
                }
            }
            // Horizontal tangents of the terminator's image. The circle
            // N·â = β = b/|a| has centre βâ and radius √(1 − β²), so the
            // extremes of its y are βâ_y ± √(1 − β²)·√(1 − â_y²).
            let la = l.length();
            if la > pb.abs() {
                let (beta, ay) = (pb / la, l.y / la);
                let t = (1.0 - beta * beta).sqrt() * (1.0 - ay * ay).max(0.0).sqrt();
                pts.extend([beta * ay + t, beta * ay - t]);
            }
            // The terminator meets the silhouette where a_x x + a_y y = b on
            // x² + y² = 1: y = (b/r²)a_y ± √(1 − b²/r²)·a_x/r, r = |(a_x, a_y)|.
            let rxy = l.x.hypot(l.y);
            if rxy > pb.abs() {
                let c = pb / rxy;
                let t = (1.0 - c * c).sqrt() * l.x / rxy;
                pts.extend([c * l.y / rxy + t, c * l.y / rxy - t]);
            }
            // Two terminators meet where the line of the planes N·a_k = b_k
            // meets the sphere: P₀ + t·u, u = a_k × a_m, P₀ in span(a_k, a_m).
            for other in self.lights[k + 1..].iter().filter(|o| !o.dark) {
                let u = l.cross(other.a);
                let det = u.length_squared();
                if det > 0.0 {
                    let (g11, g12, g22) = (l.dot(l), l.dot(other.a), other.a.dot(other.a));
                    let al = (pb * g22 - other.b * g12) / det;
                    let be = (other.b * g11 - pb * g12) / det;
                    let p0 = al * l + be * other.a;
                    let rem = 1.0 - p0.length_squared();
                    if rem >= 0.0 {
                        let t = (rem / det).sqrt();
                        pts.extend([p0.y + t * u.y, p0.y - t * u.y]);
                    }
                }
            }
            // A point light close to the sphere: N·L and the lobe vary on the
            // scale ε = |a| − 1 around the nearest normal â.
            if let Some(e) = lt.near_scale() {
                let ay = l.y / la;
                pts.push(ay);
                for k in [1.0, 4.0, 16.0] {
                    pts.extend([ay + k * e, ay - k * e]);
                }
            }
            // The Phong kink R·V = 0: horizontal tangents, vertical sides.
            if let Some(kink) = &lt.kink {
                pts.extend(lt.kink_ys.iter().copied());
                for xe in [x0, x1] {
                    kink.crossings(xe, &mut pts);
                }
            }
            // Around the highlight peak: w_y = N*_z/(2√n) bounds the lobe's
            // width in image y from below for a directional light; a point
            // light's lobe is narrower by up to the factor `stretch`.
            if self.spec_matters(lt)
                && self.n >= PEAK_MIN_N
                && let Some(h) = lt.peak
            {
                let wy = h.z / (2.0 * self.n.sqrt() * lt.stretch);
                pts.push(h.y);
                for k in [1.0, 2.0, 4.0, 8.0, 16.0, 32.0] {
                    pts.extend([h.y + k * wy, h.y - k * wy]);
                }
            }
        }
        clean_breaks(pts, y0, y1)
    }

    /// R·V along the row y (chord half-length s) at angle θ, with its first
    /// two derivatives.
    fn phong_rv(lt: &RefLight, y: f64, s: f64, th: f64) -> (f64, f64, f64) {
        let (a, b, c) = (s * lt.a.x, s * lt.a.z, y * lt.a.y);
        let (sn, cs) = th.sin_cos();
        let ndl = a * sn + b * cs + c;
        let dndl = a * cs - b * sn;
        let f = 2.0 * ndl * s * cs - lt.a.z;
        let f1 = 2.0 * s * (dndl * cs - ndl * sn);
        let f2 = 2.0 * s * (-(a * sn + b * cs) * cs - 2.0 * dndl * sn - ndl * cs);
        (f, f1, f2)
    }

    /// Where the integrand along row y, θ ∈ [ta, tb], may fail to be smooth
    /// or has a narrow peak.
    fn theta_breaks(&self, y: f64, s: f64, ta: f64, tb: f64) -> Vec<f64> {
        let mut pts = Vec::new();
        let wrap = |t: f64| {
            let tau = std::f64::consts::TAU;
            let mut t = t % tau;
            if t > std::f64::consts::PI {
                t -= tau;
            } else if t < -std::f64::consts::PI {
                t += tau;
            }
            t
        };
        for lt in self.lights.iter().filter(|lt| !lt.dark) {
            // The terminator N·a = b: A sin θ + B cos θ + C = 0, i.e.
            // R cos(θ − φ) = −C with R = √(A² + B²), φ = atan2(A, B).
            let (a, b, c) = (s * lt.a.x, s * lt.a.z, y * lt.a.y - lt.b);
            let r = a.hypot(b);
            if r > 0.0 && c.abs() <= r {
                let phi = a.atan2(b);
                let al = (-c / r).clamp(-1.0, 1.0).acos();
                for t0 in [phi + al, phi - al] {
                    let mut t = wrap(t0);
                    for _ in 0..3 {
                        let (sn, cs) = t.sin_cos();
                        let g = a * sn + b * cs + c;
                        let g1 = a * cs - b * sn;
                        if g1.abs() > 1e-3 * r {
                            t -= g / g1;
                        }
                    }
                    pts.push(t);
                }
            }
            // Along the row N·a is largest at θ = atan2(a_x, a_z): the point
            // nearest a close light.
            if let Some(e) = lt.near_scale() {
                let t = lt.a.x.atan2(lt.a.z);
                pts.push(t);
                for k in [1.0, 4.0, 16.0] {
                    pts.extend([t + k * e / s, t - k * e / s]);
                }
            }
            if !self.spec_matters(lt) {
                continue;
            }
            let n = self.n;
            if lt.point {
                if n >= PEAK_MIN_N
                    && let Some((t, w)) = self.point_row_peak(lt, y, s, ta, tb)
                {
                    pts.push(t);
                    for k in [1.0, 3.0, 8.0] {
                        pts.extend([t + k * w, t - k * w]);
                    }
                }
                if self.model == Model::Phong && n > 0.0 && n < 8.0 {
                    self.kink_breaks(lt, y, s, ta, tb, &mut pts);
                }
                continue;
            }
            let Some(h) = lt.h else { continue };
            if n >= PEAK_MIN_N {
                // Blinn-Phong: N·H = sρ cos(θ − θ*) + y H_y along the row.
                let rho = h.x.hypot(h.z);
                let ts = h.x.atan2(h.z);
                let mut peaks = Vec::new();
                let nstar = DVec3::new(s * ts.sin(), y, s * ts.cos());
                let d = 0.5 * (nstar - h).length_squared();
                if s * rho > 0.0 && n * d < 60.0 {
                    peaks.push((ts, 1.0 / (n * s * rho).sqrt()));
                }
                if self.model == Model::Phong {
                    // The maximum of R·V along the row, by Newton from θ*.
                    let mut t = ts;
                    let mut ok = false;
                    for _ in 0..40 {
                        let (_, f1, f2) = Self::phong_rv(lt, y, s, t);
                        // Also stops on NaN: Newton needs a strictly concave f.
                        if f2.is_nan() || f2 >= 0.0 {
                            ok = false;
                            break;
                        }
                        let step = f1 / f2;
                        t = (t - step).clamp(ts - 1.0, ts + 1.0);
                        ok = true;
                        if step.abs() < 1e-15 {
                            break;
                        }
                    }
                    if ok {
                        let (f, _, f2) = Self::phong_rv(lt, y, s, t);
                        if f2 < 0.0 && n * (1.0 - f) < 60.0 {
                            peaks.push((t, 1.0 / (n * -f2).sqrt()));
                        }
                    }
                    if peaks.is_empty() && s * rho > 0.0 {
                        peaks.push((ts, 1.0 / (n * s * rho).sqrt()));
                    }
                }
                for (t, w) in peaks {
                    pts.push(t);
                    for k in [1.0, 3.0, 8.0] {
                        pts.extend([t + k * w, t - k * w]);
                    }
                }
            }
            if self.model == Model::Phong && n > 0.0 && n < 8.0 {
                self.kink_breaks(lt, y, s, ta, tb, &mut pts);
            }
        }
        clean_breaks(pts, ta, tb)
    }

    /// The zeros of R·V along row y, θ ∈ [ta, tb] (the Phong kink):
    /// bracketed on a grid and bisected.
    fn kink_breaks(&self, lt: &RefLight, y: f64, s: f64, ta: f64, tb: f64, pts: &mut Vec<f64>) {
        let f = |t: f64| {
            let (sn, cs) = t.sin_cos();
            lt.kink_value(DVec3::new(s * sn, y, s * cs))
        };
        let m = 48;
        let at = |k: usize| ta + (tb - ta) * k as f64 / m as f64;
        let mut prev = f(ta);
        for k in 1..=m {
            let cur = f(at(k));
            if (prev < 0.0) != (cur < 0.0) {
                pts.push(bisect(&f, at(k - 1), at(k), prev < 0.0));
            }
            prev = cur;
        }
    }

    /// The narrow peak of a point light's lobe along row y, if it matters
    /// there: the minimum θ of d(θ) = 1 − cos (N·H or R·V) at
    /// N(θ) = (s sin θ, y, s cos θ), by Newton's method on central
    /// differences (d is smooth; only exp(n·ln(1 − d)) is sharp), from the
    /// azimuth of the 2-D peak N* (or the pixel's middle), with the lobe's
    /// width 1/√(n·d''). None when Newton fails or the lobe is below e^−60
    /// at the minimum.
    fn point_row_peak(
        &self,
        lt: &RefLight,
        y: f64,
        s: f64,
        ta: f64,
        tb: f64,
    ) -> Option<(f64, f64)> {
        let d = |t: f64| {
            let (sn, cs) = t.sin_cos();
            let nrm = DVec3::new(s * sn, y, s * cs);
            let (l, ndl) = lt.at(nrm);
            self.lobe_d(lt, nrm, l, ndl).unwrap_or(f64::NAN)
        };
        let t0 = match lt.peak {
            Some(p) => p.x.atan2(p.z),
            None => 0.5 * (ta + tb),
        };
        let hstep = 1e-5;
        let mut t = t0;
        let mut converged = false;
        let (mut dmin, mut d2) = (f64::NAN, f64::NAN);
        for _ in 0..50 {
            let (dm, d0, dp) = (d(t - hstep), d(t), d(t + hstep));
            let d1 = (dp - dm) / (2.0 * hstep);
            d2 = (dp - 2.0 * d0 + dm) / (hstep * hstep);
            dmin = d0;
            // Also stops on NaN: Newton needs a strictly convex d.
            if d2.is_nan() || d2 <= 0.0 {
                return None;
            }
            let step = (d1 / d2).clamp(-0.25, 0.25);
            t -= step;
            if step.abs() < 1e-10 {
                converged = true;
                break;
            }
        }
        let nd = self.n * dmin;
        if !converged || (t - t0).abs() > 2.0 || nd.is_nan() || nd >= 60.0 {
            return None;
        }
        Some((t, 1.0 / (self.n * d2).sqrt()))
    }

    /// I(y) = ∫_{x0}^{x1} Lo(x, y) dx and its error estimate.
    fn row(&self, y: f64, x0: f64, x1: f64, tol: f64, q: &Quality, rule: &Rule) -> (Rgb, f64) {
        let len = x1 - x0;
        if y.abs() >= 1.0 {
            return (scale(self.background, len), 0.0);
        }
        let s = ((1.0 - y) * (1.0 + y)).sqrt();
        let xa = x0.max(-s);
        let xb = x1.min(s);
        let inside = (xb - xa).max(0.0);
        let mut out = scale(self.background, len - inside);
        if inside <= 0.0 {
            return (out, 0.0);
        }
        let ta = (xa / s).clamp(-1.0, 1.0).asin();
        let tb = (xb / s).clamp(-1.0, 1.0).asin();
        let breaks = self.theta_breaks(y, s, ta, tb);
        let mut f = |th: f64| {
            let (sn, cs) = th.sin_cos();
            let v = self.shade(DVec3::new(s * sn, y, s * cs));
            scale(v, s * cs)
        };
        let (v, e) = adaptive(&mut f, &breaks, tol, rule, q.max_splits);
        out = add(out, v);
        (out, e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference's own geometry for point lights: every point of the kink
    /// loops is a unit normal where R·V = 0; the horizontal tangents found are
    /// the extremes of y of a dense sampling of each loop; every sign change of
    /// R·V along a vertical line through the lit region is a reported crossing;
    /// and the quartic's roots are roots.
    #[test]
    fn reference_point_light_kink_curves_are_exact() {
        let positions = [
            DVec3::new(2.0, 2.0, 3.0),
            DVec3::new(0.0, 0.0, 1.5),
            DVec3::new(3.0, 0.0, 0.2),
            DVec3::new(-0.4, 1.1, 0.6),
            DVec3::new(0.3, 0.2, 0.9).normalize() * 1.002,
        ];
        for a in positions {
            let lt = RefLight {
                a,
                b: 1.0,
                point: true,
                dark: false,
                diffuse: [0.0; 3],
                specular: [1.0; 3],
                spec_on: true,
                h: None,
                peak: None,
                stretch: 1.0,
                c2: 0.0,
                kink: None,
                kink_ys: Vec::new(),
            };
            let loops = KinkLoop::of_point_light(a);
            assert!(!loops.is_empty(), "{a}: no kink found");
            let curve = KinkCurve::Point(loops.clone());
            for (k, lp) in loops.iter().enumerate() {
                let mut ys = (f64::INFINITY, f64::NEG_INFINITY);
                for m in 0..20_000 {
                    let p = lp.point(std::f64::consts::TAU * m as f64 / 20_000.0);
                    // R·V itself, from L = normalize(a − N).
                    let l = (a - p).normalize();
                    let rv = (2.0 * p.dot(l) * p - l).z;
                    assert!(
                        (p.length() - 1.0).abs() < 1e-12 && rv.abs() < 1e-9,
                        "{a} loop {k}: {p} has |N| = {}, R·V = {rv:e}",
                        p.length()
                    );
                    ys = (ys.0.min(p.y), ys.1.max(p.y));
                }
                // The sampled extremes are within (Δt)²|y''|/8 ~ 1e-8 of the true
                // ones, which lie beyond them.
                let found = curve.y_extremes();
                for (y, sign) in [(ys.0, -1.0), (ys.1, 1.0)] {
                    assert!(
                        found
                            .iter()
                            .any(|f| sign * (f - y) > -1e-13 && (f - y).abs() < 1e-7),
                        "{a} loop {k}: extreme y {y} not among {found:?}"
                    );
                }
            }
            // Sign changes of R·V along x = xe, on the lit visible part.
            for xe in [-0.55, -0.1, 0.2, 0.45, 0.8] {
                let mut got = Vec::new();
                curve.crossings(xe, &mut got);
                let s = (1.0f64 - xe * xe).sqrt();
                let m = 20_000;
                let nrm = |y: f64| DVec3::new(xe, y, (1.0 - xe * xe - y * y).max(0.0).sqrt());
                let mut prev: Option<(f64, f64)> = None;
                for k in 0..=m {
                    let y = -s + 2.0 * s * k as f64 / m as f64;
                    let n = nrm(y);
                    let cur = (n.dot(a) > 1.0).then(|| lt.kink_value(n));
                    if let (Some((py, pv)), Some(cv)) = (prev, cur)
                        && (pv < 0.0) != (cv < 0.0)
                    {
                        assert!(
                            got.iter().any(|&g| g >= py - 1e-9 && g <= y + 1e-9),
                            "{a}: x = {xe}: R·V changes sign in [{py}, {y}], crossings {got:?}"
                        );
                    }
                    prev = cur.map(|c| (y, c));
                }
            }
        }
        // The isolating root finder on polynomials with known roots.
        // 4(z − 0.1)(z − 0.3)(z + 0.7)(z − 0.9) and (z − 1)(z − 2)(z − 3).
        let quartic = [-0.0756, 0.984, -2.08, -2.4, 4.0];
        let r4 = poly_roots(&quartic, -1.0, 1.0);
        assert_eq!(r4.len(), 4, "{r4:?}");
        for (r, w) in r4.iter().zip([-0.7, 0.1, 0.3, 0.9]) {
            assert!((r - w).abs() < 1e-14, "{r4:?}");
        }
        let q = poly_roots(&[-6.0, 11.0, -6.0, 1.0], 0.0, 4.0);
        assert_eq!(q.len(), 3, "{q:?}");
        for (r, w) in q.iter().zip([1.0, 2.0, 3.0]) {
            assert!((r - w).abs() < 1e-14, "{q:?}");
        }
    }
}

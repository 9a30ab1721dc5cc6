//! An independent f64 reference for the lab sphere, written from the scene
//! definition alone. It shares no code with the renderer: the crate's public
//! types are read only as the description of the scene.
//!
//! # What is computed
//!
//! Unit sphere at the origin, orthographic camera down −z, a W×H image over
//! x, y ∈ [−1.1, 1.1] (x right, y up, row 0 at the top). Inside the disk
//! x² + y² ≤ 1 the normal is N = (x, y, √(1 − x² − y²)) and V = (0, 0, 1);
//!
//! Lo = ka·Ia·ambient + Σ_lights I·(kd·diffuse·max(0, N·L) + ks·specular·spec),
//!
//! spec = 0 where N·L ≤ 0, else (Phong) max(0, R·V)^n, R = 2(N·L)N − L, or
//! (Blinn-Phong) max(0, N·H)^n, H = (L + V)/|L + V|; Lambert has no spec, and
//! n = 0 gives spec = 1 wherever N·L > 0. Outside the disk Lo = background.
//!
//! Light directions are the scene's f32 vectors read exactly and normalised in
//! f64. Lobes are evaluated without cancellation: with d = 1 − cos written as
//! |N − H|²/2 (Blinn-Phong) or |R − V|²/2 (Phong), both exact identities for
//! unit vectors, the lobe is exp(n·ln1p(−d)).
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
//!   sizes away from the silhouette, no light's terminator N·L = 0 can cross
//!   it, every lobe either is negligible (bounded by 1e-15) on it or is wide
//!   compared with it (n·κ·h_N² ≤ [`LOBE_WIDE`], with h_N the extent of the
//!   square in normal space and κ = 1 for Blinn-Phong, 4 for Phong), and for
//!   Phong with 0 < n < 8 the kink R·V = 0 cannot cross it. The integrand is
//!   then analytic on a neighbourhood of the square, and a tensor
//!   Gauss–Legendre rule of order [`Quality::order`] is used;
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
//!   every terminator crossing (A sin θ + B cos θ + C = 0, solved in closed
//!   form and polished by Newton), at every highlight peak along the row
//!   (Blinn-Phong: θ* = atan2(H.x, H.z); Phong: the maximum of R·V found by
//!   Newton) and at ±1, 3, 8 lobe widths around it, and, for Phong with
//!   0 < n < 8, at the zeros of R·V (bracketed and bisected). Each piece is
//!   integrated by global adaptive Gauss–Legendre.
//! - Columns. I(y) is split at every y where it is not smooth: where the disk
//!   edge crosses the pixel's vertical sides (±√(1 − x²)) or has a horizontal
//!   tangent (y = ±1), where each terminator crosses the vertical sides (a
//!   quadratic in y), has a horizontal tangent (±√(1 − L_y²)) or meets the
//!   silhouette, where two terminators meet, and around each highlight peak
//!   (H.y + k·w_y, w_y = H.z/(2√n), a lower bound on the lobe's width in image
//!   y, k = 0, ±1, ±2, …, ±32), and, for Phong with 0 < n < 8, at the
//!   horizontal tangents of the kink curve R·V = 0 and its crossings of the
//!   vertical sides (the curve is parametrised exactly, see `Kink`). On each
//!   piece the substitution y = a + (b − a)(3t² − 2t³) makes the √-type
//!   endpoint behaviour of I(y) analytic, and the pieces are integrated by
//!   global adaptive Gauss–Legendre.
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
//! channel in aa mode (and f64 rounding, ~1e-15, in centre mode). This is
//! checked by the test suite (tests/accuracy.rs, `reference_*`), not
//! assumed:
//!
//! - every pixel's a-posteriori estimate must be ≤ [`ESTIMATE_LIMIT`] = 1e-8
//!   (in practice ≤ 1e-9);
//! - the hardest pixels (silhouette, terminator, highlight, kink, and the
//!   smooth pixels next to them, where the classification thresholds are
//!   closest) of eleven scenes, recomputed with [`Quality::TIGHT`] (order
//!   doubled, tolerance 1000× smaller, smooth shortcut disabled), agree to
//!   ≤ 1e-7 (in practice ≤ 2e-10);
//! - exact identities hold: each pixel's coverage of the disk against the
//!   closed-form circle–rectangle area (≤ 1e-10), the total area π, and
//!   ∫_disk of max(0, N·L), z^n and max(0, 2z² − 1)^n against their closed
//!   forms at 256², 19² and 1×1 (one pixel over the whole image);
//! - a 2048² midpoint grid over a few hard pixels agrees (a check that
//!   shares no code with the quadrature).

#![allow(dead_code)]

use glam::DVec3;
use rayon::prelude::*;
use shadelab::render::Scene;
use shadelab::shade::{Light, Model};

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
    l: DVec3,
    diffuse: Rgb,
    specular: Rgb,
    /// The specular term can contribute.
    spec_on: bool,
    h: Option<DVec3>,
    /// |L + V|²/4.
    c2: f64,
    /// The Phong kink R·V = 0, when it matters (Phong, 0 < n < 8).
    kink: Option<Kink>,
    /// The horizontal tangents of the kink's image.
    kink_ys: Vec<f64>,
}

/// The curve R·V = 0 on the unit sphere, explicitly parametrised.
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

const KINK_SAMPLES: usize = 720;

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

    fn t(m: usize) -> f64 {
        std::f64::consts::TAU * m as f64 / KINK_SAMPLES as f64
    }

    /// The image y of every local extreme of y along the curve (horizontal
    /// tangents of its image), by sampling and golden-section refinement.
    fn y_extremes(&self) -> Vec<f64> {
        let mut out = Vec::new();
        for branch in [1.0, -1.0] {
            let y = |t: f64| self.point(branch, t).y;
            for m in 0..KINK_SAMPLES {
                let (t0, t1, t2) = (Self::t(m), Self::t(m + 1), Self::t(m + 2));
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
        for branch in [1.0, -1.0] {
            let x = |t: f64| self.point(branch, t).x - xe;
            let mut prev = x(0.0);
            for m in 1..=KINK_SAMPLES {
                let cur = x(Self::t(m));
                if (prev < 0.0) != (cur < 0.0) {
                    let (mut a, mut b) = (Self::t(m - 1), Self::t(m));
                    let a_neg = prev < 0.0;
                    for _ in 0..80 {
                        let c = 0.5 * (a + b);
                        if (x(c) < 0.0) == a_neg {
                            a = c;
                        } else {
                            b = c;
                        }
                    }
                    out.push(self.point(branch, 0.5 * (a + b)).y);
                }
                prev = cur;
            }
        }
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
        let lights = scene
            .lights
            .iter()
            .map(|light| match *light {
                Light::Directional { direction, color } => {
                    let l = direction.as_dvec3().normalize();
                    let s = l + V;
                    let len = s.length();
                    let h = (len > 0.0).then(|| s / len);
                    let specular = mul3(rgb(color), rgb(m.specular_color), f64::from(m.ks));
                    let spec_on =
                        scene.model != Model::Lambert && specular.iter().any(|&c| c != 0.0);
                    let n = f64::from(m.shininess);
                    let kink = match h {
                        Some(h) if spec_on && scene.model == Model::Phong && n > 0.0 && n < 8.0 => {
                            Some(Kink::new(l, h))
                        }
                        _ => None,
                    };
                    let kink_ys = kink.map(|k| k.y_extremes()).unwrap_or_default();
                    RefLight {
                        l,
                        diffuse: mul3(rgb(color), rgb(m.diffuse_color), f64::from(m.kd)),
                        specular,
                        spec_on,
                        h,
                        c2: 0.25 * len * len,
                        kink,
                        kink_ys,
                    }
                }
                Light::Point { .. } => panic!("the reference covers directional lights only"),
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
            n: f64::from(m.shininess),
        }
    }

    /// The ungated lobe of one light at unit normal `nrm` with N·L = `ndl`.
    fn lobe(&self, lt: &RefLight, nrm: DVec3, ndl: f64) -> f64 {
        let d = match self.model {
            Model::Lambert => return 0.0,
            Model::BlinnPhong => match lt.h {
                Some(h) => 0.5 * (nrm - h).length_squared(),
                None => return if self.n == 0.0 { 1.0 } else { 0.0 },
            },
            Model::Phong => {
                let r = 2.0 * ndl * nrm - lt.l;
                0.5 * (r - V).length_squared()
            }
        };
        pow1m(d, self.n)
    }

    /// Lo at a unit normal on the visible hemisphere.
    pub fn shade(&self, nrm: DVec3) -> Rgb {
        let mut lo = self.ambient;
        for lt in &self.lights {
            let ndl = nrm.dot(lt.l);
            if ndl > 0.0 {
                let spec = if lt.spec_on {
                    self.lobe(lt, nrm, ndl)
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
                    for lt in &self.lights {
                        let ndl = nrm.dot(lt.l);
                        if ndl.abs() < band {
                            let spec = if lt.spec_on {
                                self.lobe(lt, nrm, ndl.abs())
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
        for lt in &self.lights {
            let (lo, hi) = lin_interval(lt.l.to_array(), ranges);
            if hi <= 0.0 {
                continue; // unlit everywhere on the square
            }
            if lo <= 0.0 {
                return Class::Hard; // the terminator may cross
            }
            if !self.spec_matters(lt) {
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
            let l = lt.l;
            // N·L = 0 on the vertical side x = xe:
            // L_z√(1 − xe² − y²) = −(L_x xe + L_y y), squared: a y² + b y + c = 0.
            let a = l.y * l.y + l.z * l.z;
            if a > 1e-300 {
                for xe in [x0, x1] {
                    let b = 2.0 * l.x * l.y * xe;
                    let c = l.x * l.x * xe * xe - l.z * l.z * (1.0 - xe * xe);
                    let disc = b * b - 4.0 * a * c;
                    if disc >= 0.0 {
                        let sq = disc.sqrt();
                        pts.extend([(-b + sq) / (2.0 * a), (-b - sq) / (2.0 * a)]);
                    }
                }
            }
            // Horizontal tangents of the terminator's image: y = ±√(1 − L_y²).
            let t = (1.0 - l.y * l.y).max(0.0).sqrt();
            pts.extend([t, -t]);
            // The terminator meets the silhouette at ±(−L_y, L_x)/√(L_x² + L_y²).
            let rxy = l.x.hypot(l.y);
            if rxy > 0.0 {
                pts.extend([l.x / rxy, -l.x / rxy]);
            }
            // Two terminators meet at ±(L_k × L_m)/|L_k × L_m|.
            for other in &self.lights[k + 1..] {
                let c = l.cross(other.l);
                let len = c.length();
                if len > 0.0 {
                    pts.extend([c.y / len, -c.y / len]);
                }
            }
            // The Phong kink R·V = 0: horizontal tangents, vertical sides.
            if let Some(kink) = &lt.kink {
                pts.extend(lt.kink_ys.iter().copied());
                for xe in [x0, x1] {
                    kink.crossings(xe, &mut pts);
                }
            }
            // Around the highlight peak.
            if self.spec_matters(lt)
                && self.n >= PEAK_MIN_N
                && let Some(h) = lt.h
            {
                let wy = h.z / (2.0 * self.n.sqrt());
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
        let (a, b, c) = (s * lt.l.x, s * lt.l.z, y * lt.l.y);
        let (sn, cs) = th.sin_cos();
        let ndl = a * sn + b * cs + c;
        let dndl = a * cs - b * sn;
        let f = 2.0 * ndl * s * cs - lt.l.z;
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
        for lt in &self.lights {
            // The terminator: A sin θ + B cos θ + C = 0, i.e.
            // R cos(θ − φ) = −C with R = √(A² + B²), φ = atan2(A, B).
            let (a, b, c) = (s * lt.l.x, s * lt.l.z, y * lt.l.y);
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
            if !self.spec_matters(lt) {
                continue;
            }
            let Some(h) = lt.h else { continue };
            let n = self.n;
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
                // The kink R·V = 0: bracket on a grid and bisect.
                let m = 48;
                let at = |k: usize| ta + (tb - ta) * k as f64 / m as f64;
                let mut prev = Self::phong_rv(lt, y, s, ta).0;
                for k in 1..=m {
                    let cur = Self::phong_rv(lt, y, s, at(k)).0;
                    if (prev < 0.0) != (cur < 0.0) {
                        let (mut lo, mut hi) = (at(k - 1), at(k));
                        let lo_neg = prev < 0.0;
                        for _ in 0..80 {
                            let mid = 0.5 * (lo + hi);
                            if !(mid > lo && mid < hi) {
                                break;
                            }
                            if (Self::phong_rv(lt, y, s, mid).0 < 0.0) == lo_neg {
                                lo = mid;
                            } else {
                                hi = mid;
                            }
                        }
                        pts.push(0.5 * (lo + hi));
                    }
                    prev = cur;
                }
            }
        }
        clean_breaks(pts, ta, tb)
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

//! Where the aa pixel mode spends its samples, and how it integrates the
//! pixels that need more than a smooth-pixel rule.
//!
//! Smooth pixels. Where Lo is smooth over a pixel and its neighbours, the box
//! average follows from the centre samples alone (Euler–Maclaurin in 2-D):
//!
//!   avg = f + (Δ²ₓf + Δ²ᵧf)/24 − 17/5760·(Δ⁴ₓf + Δ⁴ᵧf) + Δ²ₓΔ²ᵧf/576 + O(h⁶)
//!
//! with Δ the centred differences over neighbouring pixel centres. The last
//! two terms are the h⁴ correction; its size is the pixel's error estimate.
//! A pixel is integrated by the hard-pixel rule instead when the estimate
//! exceeds the tolerance, when a discontinuity crosses its stencil (the
//! silhouette, or a terminator where the gated specular jumps and the
//! diffuse has a kink), or when a highlight narrower than a few pixels is
//! near (sampling cannot be trusted to find it; it is located analytically).
//!
//! Hard pixels. The pixel is cut into pieces on which Lo is smooth: along y
//! at every height where the structure of a row changes, along each row at
//! the disk edge, the terminator crossings (both roots of a quadratic) and
//! around the highlight's peak. Each piece gets a Gauss–Legendre rule after
//! the substitution s = 3t² − 2t³, whose vanishing derivative at both ends
//! absorbs the √ behaviour of N near the rim and of chords near tangencies.

use super::frame::{Frame, FrameLight, Kink};
use super::kernel::Batch;
use glam::DVec3;

/// Gauss–Legendre nodes and weights on [0, 1], order 5: exact for degree 9.
/// Used where a highlight's breakpoints cut the pixel: measured, order 4
/// there left errors up to 2e-4 next to n = 1000 lobes.
pub(super) const GL_T: [f64; 5] = [
    0.046_910_077_030_668,
    0.230_765_344_947_158_5,
    0.5,
    0.769_234_655_052_841_5,
    0.953_089_922_969_332,
];
pub(super) const GL_W: [f64; 5] = [
    0.118_463_442_528_094_5,
    0.239_314_335_249_683_2,
    0.284_444_444_444_444_4,
    0.239_314_335_249_683_2,
    0.118_463_442_528_094_5,
];

/// Order 4 (exact for degree 7), for pixels away from highlights narrower
/// than [`GL5_LOBE_PIXELS`] and more than two pixels from the rim: measured
/// on the accuracy suite, the largest errors stayed what they were with
/// order 5 everywhere, for 6 % fewer samples in all (512², default scene).
/// Next to a lobe order 4 left errors of 6e-5, at the rim 2e-5: not there.
const GL4_T: [f64; 4] = [
    0.069_431_844_202_973_7,
    0.330_009_478_207_571_9,
    0.669_990_521_792_428_1,
    0.930_568_155_797_026_3,
];
const GL4_W: [f64; 4] = [
    0.173_927_422_568_726_9,
    0.326_072_577_431_273_1,
    0.326_072_577_431_273_1,
    0.173_927_422_568_726_9,
];

/// Lobe breakpoints, in multiples of the lobe's width scale.
const LOBE_STEPS: [f64; 13] = [
    -8.0, -4.0, -2.0, -1.0, -0.5, -0.25, 0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0,
];

/// A lobe narrower than this many pixels is located analytically.
pub(crate) const NARROW_LOBE_PIXELS: f64 = 3.0;
/// Near a lobe narrower than this many pixels, hard pixels use order 5.
const GL5_LOBE_PIXELS: f64 = 16.0;
/// A lobe narrower than this many pixels gets breakpoints in hard pixels.
const SPLIT_LOBE_PIXELS: f64 = 8.0;

/// The substitution s(t) = 3t² − 2t³ and its derivative.
#[inline]
fn smoothstep(t: f64) -> (f64, f64) {
    (t * t * (3.0 - 2.0 * t), 6.0 * t * (1.0 - t))
}

/// Real roots of A·x² + 2B·x + C = 0, computed stably, appended to `out`.
fn quadratic_roots(a: f64, b: f64, c: f64, out: &mut Vec<f64>) {
    if a.abs() < 1e-14 {
        if b.abs() > 1e-300 {
            out.push(-c / (2.0 * b));
        }
        return;
    }
    let disc = b * b - a * c;
    if disc < 0.0 {
        return;
    }
    let q = -(b + b.signum() * disc.sqrt());
    if q == 0.0 {
        out.push(0.0);
    } else {
        out.push(q / a);
        out.push(c / q);
    }
}

/// Whether a light's highlight is narrow enough to need analytic handling
/// near this image point, and its width scale if so.
fn lobe_near(
    light: &FrameLight,
    x: f64,
    y: f64,
    reach: f64,
    max_pixels: f64,
    pixel: f64,
) -> Option<(f64, f64, f64, f64)> {
    let lobe = light.lobe?;
    // (A NaN or infinite width is never narrow.)
    if lobe.sigma_min.partial_cmp(&(max_pixels * pixel)) != Some(std::cmp::Ordering::Less) {
        return None;
    }
    let radius = lobe.cull_radius.unwrap_or(10.0 * lobe.sigma);
    let (px, py) = lobe.peak;
    let dist = ((x - px).powi(2) + (y - py).powi(2)).sqrt();
    (dist <= radius + reach).then_some((px, py, lobe.sigma, lobe.sigma_min))
}

/// Pixel centres on each side that the smooth-pixel rule reads.
pub(crate) const STENCIL_HALO: usize = 2;

/// The smooth-pixel rule on one field `g` (row-major, `gw` columns) for
/// every column of grid row `rr` with a full stencil (the grid holds rows
/// rr − 2 ..= rr + 2): the box average from centre values to O(h⁶) into
/// `value`, and `err[k] = max(err[k], |h⁴ term|)`, the error estimate.
/// The two columns at each end are left as they are. One pass over
/// slices, so it vectorises.
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
pub(crate) fn smooth_rule_row(g: &[f32], gw: usize, rr: usize, value: &mut [f32], err: &mut [f32]) {
    let cols = (STENCIL_HALO, gw.saturating_sub(STENCIL_HALO));
    smooth_rule::<false>(g, (gw, rr), cols, value, err);
}

/// [`smooth_rule_row`] for a first field, and only over the columns
/// `cols` (each with a full stencil: from [`STENCIL_HALO`] to
/// gw − [`STENCIL_HALO`]): `err[k] = |h⁴ term|` (the old `err` is not
/// read, so it need not be zeroed first); other columns are left as they
/// are.
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
pub(crate) fn smooth_rule_row_first(
    g: &[f32],
    (gw, rr): (usize, usize),
    cols: (usize, usize),
    value: &mut [f32],
    err: &mut [f32],
) {
    smooth_rule::<true>(g, (gw, rr), cols, value, err);
}

/// The body of [`smooth_rule_row`] (`FIRST`: of [`smooth_rule_row_first`]).
#[inline(always)]
fn smooth_rule<const FIRST: bool>(
    g: &[f32],
    (gw, rr): (usize, usize),
    (c0, c1): (usize, usize),
    value: &mut [f32],
    err: &mut [f32],
) {
    const H: usize = STENCIL_HALO;
    let (c0, c1) = (c0.max(H), c1.min(gw.saturating_sub(H)));
    if c0 >= c1 {
        return;
    }
    let n = c1 - c0;
    // Row rr + dr − H of the grid from column c0 − H + di.
    let row = |dr: usize, di: usize| {
        let at = (rr + dr - H) * gw + c0 - H + di;
        &g[at..at + n]
    };
    let (u2, u1, d1, d2) = (row(0, 2), row(1, 2), row(3, 2), row(4, 2));
    let (ul, ur, dl, dr) = (row(1, 1), row(1, 3), row(3, 1), row(3, 3));
    let (l2, l1, m, r1, r2) = (row(2, 0), row(2, 1), row(2, 2), row(2, 3), row(2, 4));
    let (value, err) = (&mut value[c0..c1], &mut err[c0..c1]);
    for k in 0..n {
        let f = m[k];
        let d2x = l1[k] - 2.0 * f + r1[k];
        let d2y = u1[k] - 2.0 * f + d1[k];
        let d4x = l2[k] - 4.0 * l1[k] + 6.0 * f - 4.0 * r1[k] + r2[k];
        let d4y = u2[k] - 4.0 * u1[k] + 6.0 * f - 4.0 * d1[k] + d2[k];
        let up = ul[k] - 2.0 * u1[k] + ur[k];
        let down = dl[k] - 2.0 * d1[k] + dr[k];
        let mixed = up - 2.0 * d2x + down;
        // (Multiplications by constant reciprocals, not divisions.)
        let h4 = -(17.0 / 5760.0) * (d4x + d4y) + mixed * (1.0 / 576.0);
        // The average of a non-negative function is non-negative; the
        // difference terms can undershoot by rounding next to a dark region.
        value[k] = (f + (d2x + d2y) * (1.0 / 24.0) + h4).max(0.0);
        err[k] = if FIRST {
            h4.abs()
        } else {
            err[k].max(h4.abs())
        };
    }
}

/// A pixel entirely outside the disk: it shows the background.
pub(crate) const OUTSIDE: u8 = 0;
/// A pixel inside the disk that no curve crosses: Lo is smooth over it.
pub(crate) const UNCROSSED: u8 = 1;
/// A pixel the silhouette, a terminator or a lobe's kink may cross, or that
/// is near a narrow highlight: it needs the hard-pixel rule.
pub(crate) const CROSSED: u8 = 2;

/// The analytic guard for one row of pixels with column edges `x_edges`
/// and bottom and top `yb`, `yt`; `nz` is the normal's z at each centre.
///
/// A terminator {g = N·a − b = 0} can cross a pixel only if, by Taylor's
/// theorem about the centre c with d the offset to any point of the pixel,
///
///   |g(c)| ≤ |g_x(c)|·w/2 + |g_y(c)|·h/2 + ½·|a_z|·|d|²/z_min³
///
/// where g's Hessian is a_z times that of z = √(1 − x² − y²), whose
/// spectral norm is exactly 1/z³, largest at the pixel's farthest corner.
/// For a lobe's kink the cruder |∇(R·V)| ≤ 4(1 + r/z) serves (rare: small
/// n only). One light at a time over the whole row, so it vectorises.
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
pub(crate) fn classify_row(
    frame: &Frame,
    x_edges: &[f64],
    (yb, yt): (f64, f64),
    nz: &[f32],
    half_diag: f64,
    class: &mut [u8],
) {
    let w = class.len();
    let (x_edges, nz) = (&x_edges[..w + 1], &nz[..w]);
    let ny = if yb > 0.0 {
        yb
    } else if yt < 0.0 {
        yt
    } else {
        0.0
    };
    let fy = yb.abs().max(yt.abs());
    let cy = 0.5 * (yb + yt);
    // The farthest corner's r²/z² over the pixel, and its class by coverage.
    let far = |i: usize| {
        let fx = x_edges[i].abs().max(x_edges[i + 1].abs());
        let far2 = fx * fx + fy * fy;
        far2 / (1.0 - far2).max(1e-300)
    };
    for (i, c) in class.iter_mut().enumerate() {
        let (xl, xr) = (x_edges[i], x_edges[i + 1]);
        let nx = if xl > 0.0 {
            xl
        } else if xr < 0.0 {
            xr
        } else {
            0.0
        };
        let fx = xl.abs().max(xr.abs());
        let (near2, far2) = (nx * nx + ny * ny, fx * fx + fy * fy);
        *c = if near2 >= 1.0 {
            OUTSIDE
        } else if far2 >= 1.0 {
            CROSSED
        } else {
            UNCROSSED
        };
    }
    let hd = half_diag * 1.0001;
    // |g| ≤ flat + steep·r/z, with rounding in the f32 z allowed for.
    let may_cross = |g: f64, flat: f64, steep: f64, r_over_z_sq: f64| {
        let slack = g.abs() - flat * hd - 1e-6;
        slack <= 0.0 || slack * slack <= (steep * hd) * (steep * hd) * r_over_z_sq
    };
    let (half_w, half_h) = (0.5 * (x_edges[1] - x_edges[0]), 0.5 * (yt - yb));
    let d2 = half_w * half_w + half_h * half_h;
    for l in frame.lights.iter().filter(|l| l.diffuse || l.specular) {
        let a = l.plane_a;
        for i in 0..w {
            let cx = 0.5 * (x_edges[i] + x_edges[i + 1]);
            let cz = f64::from(nz[i]).max(1e-12);
            let g = cx * a.x + cy * a.y + cz * a.z - l.plane_b;
            let (gx, gy) = (a.x - a.z * cx / cz, a.y - a.z * cy / cz);
            let fx = x_edges[i].abs().max(x_edges[i + 1].abs());
            let z_min2 = (1.0 - fx * fx - fy * fy).max(1e-300);
            let curvature = 0.5 * a.z.abs() * d2 / (z_min2 * z_min2.sqrt());
            // Rounding in the f32 z and in this test allowed for.
            let reach = (gx.abs() * half_w + gy.abs() * half_h + curvature) * 1.0001 + 1e-6;
            let crossed = g.abs() <= reach;
            class[i] = if class[i] == UNCROSSED && crossed {
                CROSSED
            } else {
                class[i]
            };
        }
        if l.narrow || l.kink.is_some() {
            for i in 0..w {
                if class[i] != UNCROSSED {
                    continue;
                }
                let cx = 0.5 * (x_edges[i] + x_edges[i + 1]);
                let n = DVec3::new(cx, cy, f64::from(nz[i]));
                let near_lobe = l.narrow
                    && lobe_near(l, cx, cy, half_diag, NARROW_LOBE_PIXELS, 2.0 * half_diag)
                        .is_some();
                let kinked = l
                    .kink
                    .is_some_and(|k| may_cross(k.value(l, n), 4.0, 4.0, far(i)));
                if near_lobe || kinked {
                    class[i] = CROSSED;
                }
            }
        }
    }
}

/// Heights where the curve {N·a = b} on the sphere changes the structure of
/// the rows of the pixel with sides x0, x1.
fn plane_y_breaks(a: DVec3, b: f64, x0: f64, x1: f64, ys: &mut Vec<f64>) {
    // The curve meets the pixel's vertical sides...
    for x in [x0, x1] {
        let k = a.x * x - b;
        quadratic_roots(
            a.y * a.y + a.z * a.z,
            a.y * k,
            k * k - a.z * a.z * (1.0 - x * x),
            ys,
        );
    }
    // ...has a horizontal tangent (a row touches it)...
    quadratic_roots(
        a.length_squared(),
        -a.y * b,
        b * b - (a.x * a.x + a.z * a.z),
        ys,
    );
    // ...and meets the silhouette.
    quadratic_roots(a.x * a.x + a.y * a.y, -a.y * b, b * b - a.x * a.x, ys);
}

/// Where the row at height y crosses the curve {N·a = b}: squaring
/// a_x·x + (a_y·y − b) = −a_z·z gives a quadratic in x (its spurious root
/// is a harmless extra breakpoint).
fn plane_x_breaks(a: DVec3, b: f64, y: f64, xs: &mut Vec<f64>) {
    let k = a.y * y - b;
    quadratic_roots(
        a.x * a.x + a.z * a.z,
        a.x * k,
        k * k - a.z * a.z * (1.0 - y * y),
        xs,
    );
}

/// Sign changes of `f` on [lo, hi], bracketed on a grid and bisected.
fn segment_roots(f: impl Fn(f64) -> f64, lo: f64, hi: f64, out: &mut Vec<f64>) {
    const GRID: usize = 12;
    if lo >= hi || lo.is_nan() || hi.is_nan() {
        return;
    }
    let at = |k: usize| lo + (hi - lo) * k as f64 / GRID as f64;
    let mut prev = (lo, f(lo));
    for k in 1..=GRID {
        let x = at(k);
        let fx = f(x);
        if (prev.1 > 0.0) != (fx > 0.0) {
            let (mut a, mut b, fa) = (prev.0, x, prev.1);
            for _ in 0..48 {
                let m = 0.5 * (a + b);
                if (f(m) > 0.0) == (fa > 0.0) {
                    a = m
                } else {
                    b = m
                }
            }
            out.push(0.5 * (a + b));
        }
        prev = (x, fx);
    }
}

/// The heights in [y0, y1] where the curve {f = 0} has a horizontal tangent
/// inside the pixel's columns [x0, x1] (and the disk): there a row starts or
/// stops crossing it, and the row integral has a √-type singularity that a
/// y piece must not straddle. For a lobe below n = 1 the kink is almost a
/// step of the whole specular term, and a straddled tangent cost up to
/// 3.6e-3 of it (Phong, n = 10⁻³, 24², tests/stress.rs); with these breaks
/// 2e-5. About 2·10³ evaluations of f per kinked pixel, so only below n = 1.
///
/// A row meets the curve where the largest or the smallest value of f along
/// it changes sign, so the zeros in y of those two (over a grid of `GRID`
/// points per row, sampled on `ROWS` rows and bisected) are the tangents,
/// besides the curve's crossings of the pixel's sides (already breaks). The
/// grid's maximum lies below the true one by at most ½·|f_xx|·(w/2·`GRID`)²,
/// which moves the break off the tangent by about that over |f_y| (10⁻⁴ of a
/// pixel or less), where the piece's Gauss–Legendre rule no longer feels the
/// √. A second tangent in the same pixel, hidden behind the first's extreme,
/// is not found (a kink curve that winds within one pixel).
fn tangent_y_breaks(
    f: impl Fn(f64, f64) -> f64,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    ys: &mut Vec<f64>,
) {
    const ROWS: usize = 6;
    const GRID: usize = 12;
    // The largest and the smallest f along the row at height y.
    let extremes = |y: f64| -> Option<[f64; 2]> {
        let a2 = 1.0 - y * y;
        if a2.is_nan() || a2 <= 0.0 {
            return None;
        }
        let chord = a2.sqrt();
        let (lo, hi) = (x0.max(-chord), x1.min(chord));
        if lo >= hi {
            return None;
        }
        let mut e = [f64::NEG_INFINITY, f64::INFINITY];
        for k in 0..=GRID {
            let v = f(lo + (hi - lo) * k as f64 / GRID as f64, y);
            e = [e[0].max(v), e[1].min(v)];
        }
        e.iter().all(|v| v.is_finite()).then_some(e)
    };
    let at = |k: usize| y0 + (y1 - y0) * k as f64 / ROWS as f64;
    for which in 0..2 {
        let value = |y: f64| extremes(y).map(|e| e[which]);
        let mut prev = (y0, value(y0));
        for k in 1..=ROWS {
            let y = at(k);
            let v = value(y);
            if let (Some(va), Some(vb)) = (prev.1, v)
                && (va > 0.0) != (vb > 0.0)
            {
                let (mut a, mut b) = (prev.0, y);
                for _ in 0..30 {
                    let m = 0.5 * (a + b);
                    match value(m) {
                        Some(vm) if (vm > 0.0) == (va > 0.0) => a = m,
                        Some(_) => b = m,
                        None => break,
                    }
                }
                ys.push(0.5 * (a + b));
            }
            prev = (y, v);
        }
    }
}

/// Hard-pixel nodes shaded in one batch.
const FLUSH: usize = 4096;

/// Queues the quadrature nodes of hard pixels and hands them over in
/// batches, so the shading of nodes runs over whole slices.
#[derive(Debug, Default)]
pub(crate) struct NodeQueue {
    batch: Batch,
    owner: Vec<usize>,
    weight: Vec<f64>,
    breaks: Breaks,
}

impl NodeQueue {
    /// Queues the nodes of every pixel of `pixels` (its square and whether
    /// a curve may cross it: the hard-pixel rule then, the uncrossed rule
    /// otherwise) and calls `flush(batch, owner, weight)` whenever a batch
    /// is full and at the end: node k belongs to the `owner[k]`-th pixel
    /// with weight `weight[k]` (a pixel's weights sum to its covered
    /// fraction). Returns the number of nodes.
    pub fn integrate(
        &mut self,
        frame: &Frame,
        pixels: impl Iterator<Item = ((f64, f64, f64, f64), bool)>,
        mut flush: impl FnMut(&mut Batch, &[usize], &[f64]),
    ) -> u64 {
        let Self {
            batch,
            owner,
            weight,
            breaks,
        } = self;
        batch.clear();
        owner.clear();
        weight.clear();
        // Room for a full batch and one more pixel's nodes: kept across
        // frames, so warm frames never grow these buffers.
        batch.reserve(2 * FLUSH);
        owner.reserve(2 * FLUSH);
        weight.reserve(2 * FLUSH);
        let mut nodes = 0u64;
        let mut hand_over = |batch: &mut Batch, owner: &mut Vec<usize>, weight: &mut Vec<f64>| {
            nodes += batch.len() as u64;
            flush(batch, owner, weight);
            batch.clear();
            owner.clear();
            weight.clear();
        };
        for (k, (square, crossed)) in pixels.enumerate() {
            let emit = |x, y, z, wt| {
                batch.push_normal(x, y, z);
                owner.push(k);
                weight.push(wt);
            };
            if crossed {
                hard_pixel_nodes(frame, square, breaks, emit);
            } else {
                uncrossed_pixel_nodes(frame, square, emit);
            }
            if batch.len() >= FLUSH {
                hand_over(batch, owner, weight);
            }
        }
        hand_over(batch, owner, weight);
        nodes
    }
}

/// Scratch space for breakpoints.
#[derive(Debug, Default)]
pub(crate) struct Breaks {
    ys: Vec<f64>,
    xs: Vec<f64>,
}

/// The √-type singularities of the row integrals of a pixel with sides x0,
/// x1: the disk's top and bottom, and where the rim crosses those sides
/// (NaN where it does not).
fn y_singularities(x0: f64, x1: f64) -> [f64; 6] {
    let mut y_sings = [-1.0, 1.0, f64::NAN, f64::NAN, f64::NAN, f64::NAN];
    for (k, x) in [x0, x1].into_iter().enumerate() {
        if x.abs() < 1.0 {
            let yc = (1.0 - x * x).sqrt();
            (y_sings[2 + 2 * k], y_sings[3 + 2 * k]) = (-yc, yc);
        }
    }
    y_sings
}

/// The nodes of a pixel inside the disk that no terminator, kink or narrow
/// highlight crosses: Lo is smooth over it, so one tensor Gauss–Legendre
/// rule does, with the √ substitution toward the rim when it is near.
pub(crate) fn uncrossed_pixel_nodes(
    frame: &Frame,
    (x0, x1, y0, y1): (f64, f64, f64, f64),
    mut emit: impl FnMut(f64, f64, f64, f64),
) {
    let area = (x1 - x0) * (y1 - y0);
    let (rule_t, rule_w) = rule_for(frame, (x0, x1, y0, y1));
    let ymap = PieceMap::choose(y0, y1, &y_singularities(x0, x1));
    for (&t, &wt) in rule_t.iter().zip(rule_w) {
        let (y, dy) = ymap.node(y0, y1, t);
        let a2 = 1.0 - y * y;
        let chord = a2.max(0.0).sqrt();
        let xmap = PieceMap::choose(x0, x1, &[-chord, chord]);
        for (&u, &wu) in rule_t.iter().zip(rule_w) {
            let (x, dx) = xmap.node(x0, x1, u);
            let z = (a2 - x * x).max(0.0).sqrt();
            emit(x, y, z, wt * dy * wu * dx / area);
        }
    }
}

/// The Gauss–Legendre rule for a hard pixel: order 5 near a highlight or
/// the rim, order 4 elsewhere.
fn rule_for(
    frame: &Frame,
    (x0, x1, y0, y1): (f64, f64, f64, f64),
) -> (&'static [f64], &'static [f64]) {
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let half_diag = 0.5 * ((x1 - x0).powi(2) + (y1 - y0).powi(2)).sqrt();
    let pixel = (x1 - x0).max(y1 - y0);
    let (fx, fy) = (x0.abs().max(x1.abs()), y0.abs().max(y1.abs()));
    let near_rim = (fx * fx + fy * fy).sqrt() > 1.0 - 2.0 * pixel;
    let near = near_rim
        || frame
            .lights
            .iter()
            .filter(|l| l.specular)
            .any(|l| lobe_near(l, cx, cy, half_diag, GL5_LOBE_PIXELS, pixel).is_some());
    if near {
        (&GL_T, &GL_W)
    } else {
        (&GL4_T, &GL4_W)
    }
}

/// How the Gauss–Legendre nodes of one smooth piece [a, b] are placed.
#[derive(Debug, Clone, Copy)]
enum PieceMap {
    /// x = a + (b − a)·s(t) with s(t) = 3t² − 2t³: absorbs √ behaviour
    /// at either end.
    Smoothstep,
    /// x = s ∓ u², u linear from u0 to u1 (the distances' square roots,
    /// taken once a piece): removes a √ singularity at s, which lies at one
    /// end or just beyond it (nearer than the piece is long, where the
    /// polynomial rule alone would converge slowly). `right`: s ≥ b.
    SqrtAt {
        s: f64,
        u0: f64,
        u1: f64,
        right: bool,
    },
}

impl PieceMap {
    /// The map for [a, b] given the singular points `sings` (NaN = none).
    fn choose(a: f64, b: f64, sings: &[f64]) -> Self {
        let len = b - a;
        let right = sings
            .iter()
            .filter(|&&s| s >= b)
            .fold(f64::INFINITY, |m, &s| m.min(s - b));
        let left = sings
            .iter()
            .filter(|&&s| s <= a)
            .fold(f64::INFINITY, |m, &s| m.min(a - s));
        let sqrt_at = |s: f64| {
            let right = s >= b;
            let (u0, u1) = if right {
                ((s - b).sqrt(), (s - a).sqrt())
            } else {
                ((a - s).sqrt(), (b - s).sqrt())
            };
            Self::SqrtAt { s, u0, u1, right }
        };
        match (right < len, left < len) {
            (true, false) => sqrt_at(b + right),
            (false, true) => sqrt_at(a - left),
            _ => Self::Smoothstep,
        }
    }

    /// The node for t ∈ [0, 1] and the Jacobian dx/dt, on the piece [a, b]
    /// the map was chosen for.
    #[inline]
    fn node(self, a: f64, b: f64, t: f64) -> (f64, f64) {
        match self {
            Self::Smoothstep => {
                let (s, ds) = smoothstep(t);
                (a + (b - a) * s, (b - a) * ds)
            }
            Self::SqrtAt { s, u0, u1, right } => {
                let u = u0 + (u1 - u0) * t;
                if right {
                    (s - u * u, 2.0 * u * (u1 - u0))
                } else {
                    (s + u * u, 2.0 * u * (u1 - u0))
                }
            }
        }
    }
}

/// Sorts, clips to [lo, hi] (always including both ends) and dedups.
fn finish(v: &mut Vec<f64>, lo: f64, hi: f64) {
    v.retain(|t| t.is_finite() && *t > lo && *t < hi);
    v.push(lo);
    v.push(hi);
    v.sort_by(f64::total_cmp);
    let eps = (hi - lo) * 1e-9;
    v.dedup_by(|a, b| (*a - *b).abs() <= eps);
}

/// Emits the quadrature nodes of the hard pixel \[x0, x1\]×\[y0, y1\] that lie
/// inside the disk: `emit(x, y, z, w)` with weights normalised so that a
/// constant 1 integrates to the pixel's covered fraction.
pub(crate) fn hard_pixel_nodes(
    frame: &Frame,
    (x0, x1, y0, y1): (f64, f64, f64, f64),
    breaks: &mut Breaks,
    mut emit: impl FnMut(f64, f64, f64, f64),
) {
    let area = (x1 - x0) * (y1 - y0);
    let pixel = (x1 - x0).max(y1 - y0);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let half_diag = 0.5 * ((x1 - x0).powi(2) + (y1 - y0).powi(2)).sqrt();
    let active = || frame.lights.iter().filter(|l| l.diffuse || l.specular);
    let lobes = || {
        active()
            .filter(|l| l.specular)
            .filter_map(|l| lobe_near(l, cx, cy, half_diag, SPLIT_LOBE_PIXELS, pixel))
    };

    // 1. Heights where the structure of a row changes.
    let ys = &mut breaks.ys;
    ys.clear();
    ys.extend([-1.0, 1.0]);
    for x in [x0, x1] {
        if x.abs() < 1.0 {
            let yc = (1.0 - x * x).sqrt();
            ys.extend([-yc, yc]);
        }
    }
    for l in active() {
        plane_y_breaks(l.plane_a, l.plane_b, x0, x1, ys);
    }
    for l in active() {
        match l.kink {
            Some(Kink::Plane(h)) => plane_y_breaks(h, 0.0, x0, x1, ys),
            Some(k @ Kink::Numeric(_)) => {
                for x in [x0, x1] {
                    if x.abs() < 1.0 {
                        let yc = (1.0 - x * x).sqrt();
                        let f = |y: f64| {
                            k.value(l, DVec3::new(x, y, (1.0 - x * x - y * y).max(0.0).sqrt()))
                        };
                        segment_roots(f, y0.max(-yc), y1.min(yc), ys);
                    }
                }
                // Below n = 1 the kink is close to a step (see
                // `tangent_y_breaks`); above, the lobe is continuous there
                // and the tangent's √ is too weak to be worth the search.
                if frame.shininess < 1.0 {
                    let f = |x: f64, y: f64| {
                        k.value(l, DVec3::new(x, y, (1.0 - x * x - y * y).max(0.0).sqrt()))
                    };
                    tangent_y_breaks(f, (x0, x1), (y0, y1), ys);
                }
            }
            None => {}
        }
    }
    for (_, py, s, s_min) in lobes() {
        ys.extend(LOBE_STEPS.iter().flat_map(|k| [py + k * s, py + k * s_min]));
    }
    finish(ys, y0, y1);
    let y_sings = y_singularities(x0, x1);
    let (rule_t, rule_w) = rule_for(frame, (x0, x1, y0, y1));

    // 2. Rows: Gauss–Legendre in each y piece.
    for yi in 0..ys.len() - 1 {
        let (ya, yb) = (ys[yi], ys[yi + 1]);
        let ymap = PieceMap::choose(ya, yb, &y_sings);
        for (&t, &wt) in rule_t.iter().zip(rule_w) {
            let (y, dy) = ymap.node(ya, yb, t);
            let wy = wt * dy;
            let a2 = 1.0 - y * y;
            if a2 <= 0.0 {
                continue;
            }
            let chord = a2.sqrt();
            let (lo, hi) = (x0.max(-chord), x1.min(chord));
            if lo >= hi {
                continue;
            }
            // 3. Along the row: the terminator crossings and the lobe.
            let xs = &mut breaks.xs;
            xs.clear();
            for l in active() {
                plane_x_breaks(l.plane_a, l.plane_b, y, xs);
                match l.kink {
                    Some(Kink::Plane(h)) => plane_x_breaks(h, 0.0, y, xs),
                    Some(k @ Kink::Numeric(_)) => {
                        let f = |x: f64| k.value(l, DVec3::new(x, y, (a2 - x * x).max(0.0).sqrt()));
                        segment_roots(f, lo, hi, xs);
                    }
                    None => {}
                }
            }
            for (px, py, s, s_min) in lobes() {
                // The row's closest approach to the peak normal H = (px, py, pz):
                // N·H is largest along the row where x/z = px/pz.
                let pz = (1.0 - px * px - py * py).max(0.0).sqrt();
                let xm = if px.hypot(pz) > 1e-12 {
                    px * chord / px.hypot(pz)
                } else {
                    px
                };
                xs.extend(LOBE_STEPS.iter().flat_map(|k| [xm + k * s, xm + k * s_min]));
            }
            finish(xs, lo, hi);
            for xi in 0..xs.len() - 1 {
                let (xa, xb) = (xs[xi], xs[xi + 1]);
                let xmap = PieceMap::choose(xa, xb, &[-chord, chord]);
                for (&u, &wu) in rule_t.iter().zip(rule_w) {
                    let (x, dx) = xmap.node(xa, xb, u);
                    let wx = wu * dx;
                    let z = (a2 - x * x).max(0.0).sqrt();
                    emit(x, y, z, wy * wx / area);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_rules_are_exact_to_their_degree() {
        for p in 0..=9 {
            let sum: f64 = GL_T.iter().zip(&GL_W).map(|(t, w)| w * t.powi(p)).sum();
            assert!(
                (sum - 1.0 / f64::from(p + 1)).abs() < 1e-15,
                "order 5, degree {p}"
            );
        }
        for p in 0..=7 {
            let sum: f64 = GL4_T.iter().zip(&GL4_W).map(|(t, w)| w * t.powi(p)).sum();
            assert!(
                (sum - 1.0 / f64::from(p + 1)).abs() < 1e-15,
                "order 4, degree {p}"
            );
        }
    }

    #[test]
    fn quadratic_roots_are_stable() {
        let mut r = Vec::new();
        quadratic_roots(1.0, -1e8 / 2.0, 1.0, &mut r);
        r.sort_by(f64::total_cmp);
        assert!((r[0] - 1e-8).abs() < 1e-20 && (r[1] - 1e8).abs() < 1e-4);
    }
}

//! The diffuse average over a pixel that a terminator crosses, in closed
//! form: the clipped second-order rule.
//!
//! On the lab sphere g = N·L = a·x + b·y + c·z(x, y) with z = √(1 − x² − y²).
//! About the pixel's centre, g = ℓ + Q + R with ℓ the linear part, Q the
//! quadratic one (c times z's Hessian) and R the rest. The rule is
//!
//!   D̄ ≈ (1/A)·∫_P (ℓ + Q),  P = the pixel ∩ {ℓ ≥ 0},
//!
//! a polygon (the square clipped by one line), over which the integral of a
//! quadratic is exact from the polygon's moments. It differs from
//! (1/A)·∫ max(0, g) by at most
//!
//! - |R| ≤ |c|·(1/6)·(3r/z⁵)·ρ³ (the third derivatives of z along any line
//!   are bounded by 3r/z⁵; ρ the half diagonal, r and z the farthest radius
//!   and lowest height over the pixel), since max(0, ·) is 1-Lipschitz; and
//! - where ℓ and ℓ + Q differ in sign: there |ℓ| ≤ |Q| ≤ δ = |c|·ρ²/(2z³),
//!   a strip of width 2δ/|∇ℓ| and length at most 2ρ, on which the
//!   integrand is off by at most δ: 4ρδ²/(|∇ℓ|·A) on the average.
//!
//! The renderer takes the rule where that bound is within its error budget
//! and the pixel lies wholly inside the disk, and nodes elsewhere (near the
//! rim, at coarse resolutions, where the terminator runs tangent to the
//! view). A few dozen flops instead of about a hundred shaded nodes.

use glam::DVec3;

/// The rule's value (1/A)·∫ max(0, N·L) over the pixel square
/// (x0, x1, y0, y1) and its error bound, if the square lies inside the disk:
/// one square at a time, what [`ClipBatch`] gives a band's squares at
/// once (the renderer's way; this one the tests check it against).
#[cfg(test)]
#[must_use]
pub(crate) fn clipped_diffuse(
    l: DVec3,
    (x0, x1, y0, y1): (f64, f64, f64, f64),
) -> Option<(f64, f64)> {
    let (c, h) = centre_and_half((x0, x1, y0, y1));
    if !(h.0 > 0.0 && h.1 > 0.0) {
        return None;
    }
    let local = Local::at(l, c, h);
    local
        .bound
        .is_finite()
        .then(|| (local.value(l.z, h), local.bound))
}

/// The centre and the half sides of the square (x0, x1, y0, y1).
#[inline(always)]
fn centre_and_half((x0, x1, y0, y1): (f64, f64, f64, f64)) -> ((f64, f64), (f64, f64)) {
    (
        (0.5 * (x0 + x1), 0.5 * (y0 + y1)),
        (0.5 * (x1 - x0), 0.5 * (y1 - y0)),
    )
}

/// A polygon's area and first and second moments, by Green's theorem: the
/// sums over its boundary's segments, each carrying the factor a × b of its
/// ends (so a segment through the origin adds nothing).
#[derive(Debug, Clone, Copy, Default)]
struct Moments {
    m0: f64,
    mx: f64,
    my: f64,
    mxx: f64,
    mxy: f64,
    myy: f64,
}

impl Moments {
    /// The boundary segment from a to b (counter-clockwise).
    #[inline(always)]
    fn add(&mut self, (xa, ya): (f64, f64), (xb, yb): (f64, f64)) {
        let cr = xa * yb - xb * ya;
        self.m0 += cr;
        self.mx += (xa + xb) * cr;
        self.my += (ya + yb) * cr;
        self.mxx += (xa * xa + xa * xb + xb * xb) * cr;
        self.myy += (ya * ya + ya * yb + yb * yb) * cr;
        self.mxy += (xa * yb + 2.0 * xa * ya + 2.0 * xb * yb + xb * ya) * cr;
    }

    /// ∫1, ∫x, ∫y, ∫x², ∫xy and ∫y² over the polygon.
    #[inline(always)]
    fn finish(self) -> [f64; 6] {
        [
            self.m0 * 0.5,
            self.mx * (1.0 / 6.0),
            self.my * (1.0 / 6.0),
            self.mxx * (1.0 / 12.0),
            self.mxy * (1.0 / 24.0),
            self.myy * (1.0 / 12.0),
        ]
    }
}

/// The rule at one square, up to the clipping: ℓ's value and gradient at
/// the centre, z's Hessian there, and the error bound (not finite where
/// the square does not lie inside the disk).
#[derive(Debug, Clone, Copy, Default)]
struct Local {
    g0: f64,
    gx: f64,
    gy: f64,
    zxx: f64,
    zxy: f64,
    zyy: f64,
    bound: f64,
}

impl Local {
    /// About the centre `(cx, cy)` of a square with half sides `(hx, hy)`
    /// (both > 0). Branch-free, so that a loop over squares vectorises.
    #[inline(always)]
    fn at(l: DVec3, (cx, cy): (f64, f64), (hx, hy): (f64, f64)) -> Self {
        let (fx, fy) = (cx.abs() + hx, cy.abs() + hy);
        let far2 = fx * fx + fy * fy;
        // NaN or infinite (so the bound too) unless far2 < 1.
        let z_min = (1.0 - far2).sqrt();
        let z0 = (1.0 - cx * cx - cy * cy).sqrt();
        // z's derivatives at the centre (one reciprocal for five divisions).
        let iz0 = 1.0 / z0;
        let iz3 = iz0 * iz0 * iz0;
        let (zx, zy) = (-cx * iz0, -cy * iz0);
        let (a, b, c) = (l.x, l.y, l.z);
        let (gx, gy) = (a + c * zx, b + c * zy);
        let rho2 = hx * hx + hy * hy;
        let rho = rho2.sqrt();
        let area = 4.0 * hx * hy;
        let grad = (gx * gx + gy * gy).sqrt();
        let z_min5 = z_min.powi(5);
        let rest = c.abs() * 0.5 * far2.sqrt() * rho2 * rho / z_min5;
        // Q's largest value over the square: z's Hessian at the centre has
        // eigenvalues −1/z0 and −1/z0³.
        let delta = 0.5 * c.abs() * rho2 * iz3;
        let strip = 4.0 * rho * delta * delta / (grad * area);
        Self {
            g0: a * cx + b * cy + c * z0,
            gx,
            gy,
            zxx: -(1.0 - cy * cy) * iz3,
            zxy: -cx * cy * iz3,
            zyy: -(1.0 - cx * cx) * iz3,
            bound: rest + strip,
        }
    }

    /// (1/A)·∫ (ℓ + Q) over the square of half sides `(hx, hy)` clipped to
    /// ℓ ≥ 0, floored at 0; `c` is L's z.
    ///
    /// Branch-free, so that a loop over squares vectorises: the square
    /// kept whole, dropped, and clipped are all worked out and the one
    /// that holds is selected. The clipped polygon's moments come from
    /// Green's theorem over its boundary, taken about a point o on the
    /// line ℓ = 0: the chord along that line then adds nothing (each
    /// segment's terms carry the factor a × b of its ends, 0 for a segment
    /// through o), so only the four sides, each clipped to ℓ ≥ 0 (a side
    /// wholly outside shrinks to a point, which adds 0 too), are summed,
    /// with no polygon of varying length to build.
    #[inline(always)]
    fn value(&self, c: f64, (hx, hy): (f64, f64)) -> f64 {
        let Self { g0, gx, gy, .. } = *self;
        let area = 4.0 * hx * hy;
        // ℓ at the corners is g0 ± |gx|·hx ± |gy|·hy: of one sign at all
        // four (most sub-squares of a split), the square is kept whole or
        // dropped, and its moments are known.
        let reach = gx.abs() * hx + gy.abs() * hy;
        // ∫u² = A·hx²/3, ∫v² = A·hy²/3; ∫u, ∫v and ∫uv vanish.
        let q = self.zxx * hx * hx + self.zyy * hy * hy;
        let whole = (g0 + 0.5 * c * q * (1.0 / 3.0)).max(0.0);
        // o, the foot of the perpendicular from the centre to ℓ = 0: within
        // the half diagonal of the centre wherever the line crosses the
        // square (elsewhere this value is not the one selected).
        let t = -g0 / (gx * gx + gy * gy);
        let (ox, oy) = (t * gx, t * gy);
        let corners = [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)];
        let lin = |(u, v): (f64, f64)| g0 + gx * u + gy * v;
        let mut m = Moments::default();
        for k in 0..4 {
            let (p, r) = (corners[k], corners[(k + 1) % 4]);
            let (lp, lr) = (lin(p), lin(r));
            // The side's part where ℓ ≥ 0, as parameters ta..tb along it
            // (both 0 where there is none).
            let cut = lp / (lp - lr);
            let (p_in, r_in) = (lp >= 0.0, lr >= 0.0);
            let ta = if p_in {
                0.0
            } else if r_in {
                cut
            } else {
                0.0
            };
            let tb = if r_in {
                1.0
            } else if p_in {
                cut
            } else {
                0.0
            };
            let (dx, dy) = (r.0 - p.0, r.1 - p.1);
            let (xa, ya) = (p.0 + ta * dx - ox, p.1 + ta * dy - oy);
            let (xb, yb) = (p.0 + tb * dx - ox, p.1 + tb * dy - oy);
            m.add((xa, ya), (xb, yb));
        }
        let [m0, mx, my, mxx, mxy, myy] = m.finish();
        // The moments about the centre (u = w + o).
        let uu = mxx + 2.0 * ox * mx + ox * ox * m0;
        let uv = mxy + ox * my + oy * mx + ox * oy * m0;
        let vv = myy + 2.0 * oy * my + oy * oy * m0;
        let integral = (g0 + gx * ox + gy * oy) * m0
            + gx * mx
            + gy * my
            + 0.5 * c * (self.zxx * uu + 2.0 * self.zxy * uv + self.zyy * vv);
        let clipped = (integral / area).max(0.0);
        if g0 - reach >= 0.0 {
            whole
        } else if g0 + reach < 0.0 {
            0.0
        } else {
            clipped
        }
    }

    /// [`Local::value`] by clipping the square (Sutherland–Hodgman) and
    /// integrating over the polygon about the centre, whatever the signs at
    /// the corners: the rule as it was first written, kept to check the
    /// branch-free form against.
    #[cfg(test)]
    fn clipped_value(&self, c: f64, (hx, hy): (f64, f64)) -> f64 {
        let Self { g0, gx, gy, .. } = *self;
        // The square, counter-clockwise, in coordinates about the centre,
        // clipped to ℓ ≥ 0 (Sutherland–Hodgman against one line).
        let square = [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)];
        let lin = |(u, v): (f64, f64)| g0 + gx * u + gy * v;
        let mut poly = [(0.0, 0.0); 5];
        let mut n = 0;
        for k in 0..4 {
            let (p, q) = (square[k], square[(k + 1) % 4]);
            let (lp, lq) = (lin(p), lin(q));
            if lp >= 0.0 {
                poly[n] = p;
                n += 1;
            }
            if (lp >= 0.0) != (lq >= 0.0) {
                let t = lp / (lp - lq);
                poly[n] = (p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1));
                n += 1;
            }
        }
        // The polygon's moments up to the second order (Green's theorem).
        let mut m = Moments::default();
        for k in 0..n {
            m.add(poly[k], poly[if k + 1 == n { 0 } else { k + 1 }]);
        }
        let [m0, mx, my, mxx, mxy, myy] = m.finish();
        let integral = g0 * m0
            + gx * mx
            + gy * my
            + 0.5 * c * (self.zxx * mxx + 2.0 * self.zxy * mxy + self.zyy * myy);
        let area = 4.0 * hx * hy;
        (integral / area).max(0.0)
    }
}

/// The squares the rule is tried on, side by side (a band's worth, so
/// that the loop over them runs over whole vectors): their extents, and
/// the rule's value and bound on each, computed for all of them in one
/// loop that vectorises ([`ClipBatch::rule`]), where one square at a time
/// waits on each square root and division in turn. [`ClipBatch::get`]
/// then gives the answer for one, to the bit what the one-square
/// `clipped_diffuse` (kept for the tests) gives.
#[derive(Debug, Default)]
pub(crate) struct ClipBatch {
    /// How many squares there are (the buffers only grow).
    n: usize,
    x0: Vec<f64>,
    x1: Vec<f64>,
    y0: Vec<f64>,
    y1: Vec<f64>,
    bound: Vec<f64>,
    /// [`Local::value`] on each square (meaningful where its bound is
    /// finite).
    value: Vec<f64>,
}

/// Four columns of a square's extents to write: x0, x1, y0 and y1.
pub(crate) type Extents<'a> = (&'a mut [f64], &'a mut [f64], &'a mut [f64], &'a mut [f64]);

impl ClipBatch {
    /// Room for `n` squares, their extents to be written into the slices
    /// returned.
    pub(crate) fn squares(&mut self, n: usize) -> Extents<'_> {
        if self.x0.len() < n {
            for v in [
                &mut self.x0,
                &mut self.x1,
                &mut self.y0,
                &mut self.y1,
                &mut self.bound,
                &mut self.value,
            ] {
                v.resize(n, 0.0);
            }
        }
        self.n = n;
        (
            &mut self.x0[..n],
            &mut self.x1[..n],
            &mut self.y0[..n],
            &mut self.y1[..n],
        )
    }

    /// Square k, (x0, x1, y0, y1).
    pub(crate) fn square(&self, k: usize) -> (f64, f64, f64, f64) {
        (self.x0[k], self.x1[k], self.y0[k], self.y1[k])
    }

    /// The rule on every square.
    pub(crate) fn rule(&mut self, l: DVec3) {
        batch_rule(l, self);
    }

    /// The rule's value and bound on square k, as [`ClipBatch::rule`] left
    /// them; `None` where the square does not lie inside the disk or is
    /// degenerate (there the bound is not finite).
    pub(crate) fn get(&self, k: usize) -> Option<(f64, f64)> {
        (self.bound[k].is_finite()).then(|| (self.value[k], self.bound[k]))
    }
}

/// [`ClipBatch::rule`]'s loop.
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
fn batch_rule(l: DVec3, batch: &mut ClipBatch) {
    let n = batch.n;
    let (x0, x1) = (&batch.x0[..n], &batch.x1[..n]);
    let (y0, y1) = (&batch.y0[..n], &batch.y1[..n]);
    let (bound, value) = (&mut batch.bound[..n], &mut batch.value[..n]);
    for k in 0..n {
        let (c, h) = centre_and_half((x0[k], x1[k], y0[k], y1[k]));
        let local = Local::at(l, c, h);
        value[k] = local.value(l.z, h);
        // A degenerate square is refused as one off the disk is.
        let proper = h.0 > 0.0 && h.1 > 0.0;
        bound[k] = if proper { local.bound } else { f64::INFINITY };
    }
}

/// The most sub-squares a side [`clipped_diffuse_split`] splits into.
const MAX_SPLIT: usize = 4;

/// The sub-squares of one split, side by side: their centres and half
/// sides, and the rule's value and bound on each. A structure of arrays,
/// so that the loop over them vectorises ([`split_locals`]).
#[derive(Debug, Default)]
struct Split {
    cx: [f64; MAX_SPLIT * MAX_SPLIT],
    cy: [f64; MAX_SPLIT * MAX_SPLIT],
    hx: [f64; MAX_SPLIT * MAX_SPLIT],
    hy: [f64; MAX_SPLIT * MAX_SPLIT],
    bound: [f64; MAX_SPLIT * MAX_SPLIT],
    value: [f64; MAX_SPLIT * MAX_SPLIT],
}

/// The rule ([`Local::at`] and [`Local::value`]) on the first `n`
/// sub-squares of `split`, in one loop that vectorises (the square roots
/// and divisions of several sub-squares at once, where one square alone
/// waits on each in turn).
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1",
))]
fn split_locals(l: DVec3, split: &mut Split, n: usize) {
    for t in 0..n.min(MAX_SPLIT * MAX_SPLIT) {
        let h = (split.hx[t], split.hy[t]);
        let local = Local::at(l, (split.cx[t], split.cy[t]), h);
        split.value[t] = local.value(l.z, h);
        split.bound[t] = local.bound;
    }
}

/// [`clipped_diffuse_split`] from the square itself, one square at a time
/// (for the tests).
#[must_use]
#[cfg(test)]
pub(crate) fn clipped_diffuse_within(
    l: DVec3,
    sq: (f64, f64, f64, f64),
    budget: f64,
) -> Option<(f64, usize)> {
    clipped_diffuse_split(l, sq, budget, clipped_diffuse(l, sq)?)
}

/// The clipped rule within `budget`, if it can be had cheaply, given its
/// value and bound on the square itself (from [`ClipBatch::get`]): that
/// value, or where the bound is too large (near the rim, where z's
/// curvature grows as 1/z³), the mean of the rule over k×k equal
/// sub-squares, k ≤ [`MAX_SPLIT`]. Both bound terms scale as the cube of
/// the half diagonal, so k is chosen as ∛(bound/budget) rounded up (and
/// once more if the sub-squares nearer the rim spoil that). Returns the
/// value and the number of evaluations of the rule; `None`: use nodes.
#[must_use]
pub(crate) fn clipped_diffuse_split(
    l: DVec3,
    sq: (f64, f64, f64, f64),
    budget: f64,
    (value, bound): (f64, f64),
) -> Option<(f64, usize)> {
    if bound <= budget {
        return Some((value, 1));
    }
    let guess = (bound / budget).cbrt().ceil();
    if guess.is_nan() || guess > MAX_SPLIT as f64 {
        return None;
    }
    let (x0, x1, y0, y1) = sq;
    let mut evaluations = 1;
    let mut split = Split::default();
    for k in (guess as usize).max(2)..=(guess as usize + 1).min(MAX_SPLIT) {
        let at = |a: f64, b: f64, t: usize| a + (b - a) * t as f64 / k as f64;
        let n = k * k;
        for v in 0..k {
            for u in 0..k {
                let sub = (
                    at(x0, x1, u),
                    at(x0, x1, u + 1),
                    at(y0, y1, v),
                    at(y0, y1, v + 1),
                );
                let t = v * k + u;
                ((split.cx[t], split.cy[t]), (split.hx[t], split.hy[t])) = centre_and_half(sub);
                if !(split.hx[t] > 0.0 && split.hy[t] > 0.0) {
                    return None;
                }
            }
        }
        split_locals(l, &mut split, n);
        let mut bounds = 0.0;
        for &bound in &split.bound[..n] {
            if !bound.is_finite() {
                return None;
            }
            bounds += bound;
        }
        evaluations += n;
        // The mean of the sub-squares' values is off by at most the mean
        // of their bounds.
        if bounds / n as f64 <= budget {
            let sum: f64 = split.value[..n].iter().sum();
            return Some((sum / n as f64, evaluations));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::view::{x_edge, y_edge};

    /// (1/A)·∫ max(0, N·L) over the square by Gauss–Legendre rules on
    /// pieces where it is smooth: rows split where N·L changes sign, the
    /// height split where the terminator crosses the square's sides (there
    /// the row integral's second derivative jumps). Independent of the rule
    /// under test; converged to about 1e-14 here.
    pub(super) fn reference(l: DVec3, (x0, x1, y0, y1): (f64, f64, f64, f64)) -> f64 {
        const T: [f64; 5] = [
            -0.906_179_845_938_664,
            -0.538_469_310_105_683,
            0.0,
            0.538_469_310_105_683,
            0.906_179_845_938_664,
        ];
        const W: [f64; 5] = [
            0.236_926_885_056_189,
            0.478_628_670_499_366,
            0.568_888_888_888_889,
            0.478_628_670_499_366,
            0.236_926_885_056_189,
        ];
        let g = |x: f64, y: f64| l.x * x + l.y * y + l.z * (1.0 - x * x - y * y).sqrt();
        // The sign change of f on [lo, hi], if any, by bisection.
        let root = |f: &dyn Fn(f64) -> f64, mut lo: f64, mut hi: f64| {
            let up = f(lo) > 0.0;
            if (f(hi) > 0.0) == up {
                return None;
            }
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if (f(mid) > 0.0) == up {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            Some(0.5 * (lo + hi))
        };
        let mut ys = vec![y0, y1];
        ys.extend(root(&|y| g(x0, y), y0, y1));
        ys.extend(root(&|y| g(x1, y), y0, y1));
        ys.sort_by(f64::total_cmp);
        let gl = |a: f64, b: f64, f: &dyn Fn(f64) -> f64| {
            let sub = 4;
            (0..sub)
                .map(|k| {
                    let (p, q) = (
                        a + (b - a) * f64::from(k) / f64::from(sub),
                        a + (b - a) * f64::from(k + 1) / f64::from(sub),
                    );
                    T.iter()
                        .zip(W)
                        .map(|(t, w)| 0.5 * (q - p) * w * f(0.5 * (p + q) + 0.5 * (q - p) * t))
                        .sum::<f64>()
                })
                .sum::<f64>()
        };
        let row = |y: f64| {
            let mut cuts = vec![x0];
            cuts.extend(root(&|x| g(x, y), x0, x1));
            cuts.push(x1);
            cuts.windows(2)
                .map(|c| gl(c[0], c[1], &|x| g(x, y).max(0.0)))
                .sum::<f64>()
        };
        let sum: f64 = ys.windows(2).map(|p| gl(p[0], p[1], &row)).sum();
        sum / ((x1 - x0) * (y1 - y0))
    }

    /// Pixel (i, j)'s square (x0, x1, y0, y1) in a size² image.
    fn pixel_square(i: usize, j: usize, size: usize) -> (f64, f64, f64, f64) {
        (
            x_edge(i as f64, size),
            x_edge(i as f64 + 1.0, size),
            y_edge(j as f64 + 1.0, size),
            y_edge(j as f64, size),
        )
    }

    /// Lights the tests take (not normalised): the target scene's, a
    /// grazing one, one from behind and one from below.
    const LIGHTS: [DVec3; 4] = [
        DVec3::new(1.0, 1.0, 1.0),
        DVec3::new(0.8, 0.0, 0.05),
        DVec3::new(-0.3, 0.9, -0.2),
        DVec3::new(0.0, -1.0, 0.4),
    ];

    /// Over terminator-crossed pixels at several sizes and lights, the rule
    /// is within its own bound of the reference, and the bound is small
    /// where the renderer would take it.
    #[test]
    fn within_its_bound_of_the_exact_average() {
        let mut checked = 0;
        let mut tight = 0;
        for size in [64usize, 256, 512, 1024] {
            for l in LIGHTS.map(DVec3::normalize) {
                for j in 0..size {
                    for i in 0..size {
                        let sq = pixel_square(i, j, size);
                        // Pixels the terminator crosses (corner signs differ).
                        let g = |x: f64, y: f64| {
                            let r2 = x * x + y * y;
                            if r2 >= 1.0 {
                                f64::NAN
                            } else {
                                l.x * x + l.y * y + l.z * (1.0 - r2).sqrt()
                            }
                        };
                        let s = [g(sq.0, sq.2), g(sq.1, sq.2), g(sq.0, sq.3), g(sq.1, sq.3)];
                        if s.iter().any(|v| v.is_nan())
                            || s.iter().all(|&v| v > 0.0)
                            || s.iter().all(|&v| v <= 0.0)
                        {
                            continue;
                        }
                        // Every crossed pixel at 1024², a sample at the rest.
                        if size != 1024 && (i + j) % 7 != 0 {
                            continue;
                        }
                        let Some((v, bound)) = clipped_diffuse(l, sq) else {
                            continue;
                        };
                        let exact = reference(l, sq);
                        assert!(
                            (v - exact).abs() <= bound + 1e-12,
                            "{size}² ({i},{j}) L {l}: {v} vs {exact}, bound {bound}"
                        );
                        checked += 1;
                        tight += usize::from(bound <= 1e-6);
                    }
                }
            }
        }
        assert!(checked > 2000, "{checked}");
        // At these sizes most crossed pixels meet a 1e-6 budget.
        assert!(tight * 2 > checked, "{tight} of {checked}");
    }

    #[test]
    fn the_split_rule_meets_its_budget_where_the_whole_square_does_not() {
        // Crossed pixels near the rim, where the rule on the whole square
        // misses a 1e-6 budget by up to 64 times.
        let budget = 1e-6;
        let mut split = 0;
        for (size, l) in [
            (512usize, DVec3::new(1.0, 1.0, 1.0)),
            (512, DVec3::new(0.8, 0.0, 0.05)),
            (256, DVec3::new(-0.3, 0.9, -0.2)),
            (1024, DVec3::new(0.0, -1.0, 0.4)),
        ] {
            let l = l.normalize();
            for j in 0..size {
                for i in 0..size {
                    let sq = pixel_square(i, j, size);
                    let Some((_, bound)) = clipped_diffuse(l, sq) else {
                        continue;
                    };
                    if bound <= budget {
                        continue;
                    }
                    let Some((v, evaluations)) = clipped_diffuse_within(l, sq, budget) else {
                        continue;
                    };
                    assert!(evaluations > 1);
                    let exact = reference(l, sq);
                    assert!(
                        (v - exact).abs() <= budget,
                        "{size}² ({i},{j}) L {l}: {v} vs {exact}, budget {budget}"
                    );
                    split += 1;
                }
            }
        }
        assert!(split > 50, "{split}");
    }

    #[test]
    fn squares_of_one_sign_take_the_short_way_to_the_polygon_s_value() {
        // Squares of many sizes and places under several lights: where ℓ
        // has one sign at all four corners, the closed form for the whole
        // square (or 0) agrees with clipping and integrating the polygon;
        // elsewhere `value` is the polygon's to rounding.
        let (mut whole, mut dark, mut crossed) = (0, 0, 0);
        for l in LIGHTS.map(DVec3::normalize) {
            for size in [16usize, 64, 512, 4096] {
                let h = 1.1 / size as f64;
                for j in 0..40 {
                    for i in 0..40 {
                        let (cx, cy) = (-0.95 + 0.0475 * i as f64, -0.95 + 0.0475 * j as f64);
                        let local = Local::at(l, (cx, cy), (h, 0.75 * h));
                        if !local.bound.is_finite() {
                            continue;
                        }
                        let (fast, slow) = (
                            local.value(l.z, (h, 0.75 * h)),
                            local.clipped_value(l.z, (h, 0.75 * h)),
                        );
                        let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                            .map(|(u, v)| local.g0 + local.gx * u * h + local.gy * v * 0.75 * h);
                        if corners.iter().all(|&g| g >= 0.0) {
                            whole += 1;
                            assert!(
                                (fast - slow).abs() <= 1e-15 * (1.0 + slow.abs()),
                                "L {l} at ({cx}, {cy}), h {h}: {fast} vs {slow}"
                            );
                        } else if corners.iter().all(|&g| g < 0.0) {
                            dark += 1;
                            assert_eq!((fast, slow), (0.0, 0.0), "L {l} at ({cx}, {cy})");
                        } else {
                            // The polygon's moments about a point on the
                            // line rather than the centre: the same sum,
                            // rounded differently.
                            crossed += 1;
                            assert!(
                                (fast - slow).abs() <= 1e-13 * (1.0 + slow.abs()),
                                "L {l} at ({cx}, {cy}), h {h}: {fast} vs {slow}"
                            );
                        }
                    }
                }
            }
        }
        assert!(
            whole > 1000 && dark > 1000 && crossed > 10,
            "{whole} {dark} {crossed}"
        );
    }

    #[test]
    fn squares_off_the_disk_and_degenerate_ones_are_left_to_nodes() {
        let l = DVec3::Z;
        assert!(clipped_diffuse(l, (0.9, 0.95, 0.4, 0.45)).is_none());
        assert!(clipped_diffuse(l, (0.1, 0.1, 0.2, 0.3)).is_none());
        // A light straight along the view: no terminator inside, and the
        // rule still integrates exactly what is lit (everything).
        let (v, bound) = clipped_diffuse(l, (0.1, 0.11, 0.2, 0.21)).expect("inside");
        let exact = reference(l, (0.1, 0.11, 0.2, 0.21));
        assert!((v - exact).abs() <= bound + 1e-12);
    }

    /// The branch-free clip against Sutherland–Hodgman's polygon, for
    /// lines through the square in every direction, at every distance from
    /// the centre, and the awkward ones: through a corner, along a side
    /// (ℓ = 0 on a whole side), parallel to the sides, grazing a corner
    /// from outside.
    #[test]
    fn the_branch_free_clip_is_the_polygon_s_value() {
        let (hx, hy) = (3e-3, 2e-3);
        let mut worst: f64 = 0.0;
        let mut cases = 0;
        let mut check = |gx: f64, gy: f64, g0: f64| {
            for (zxx, zxy, zyy) in [(0.0, 0.0, 0.0), (-1.3, 0.4, -2.1), (-40.0, -15.0, -9.0)] {
                let local = Local {
                    g0,
                    gx,
                    gy,
                    zxx,
                    zxy,
                    zyy,
                    bound: 0.0,
                };
                let (fast, slow) = (
                    local.value(0.7, (hx, hy)),
                    local.clipped_value(0.7, (hx, hy)),
                );
                assert!(fast.is_finite(), "({gx}, {gy}, {g0}): {fast}");
                let reach = gx.abs() * hx + gy.abs() * hy;
                if g0 - reach < 0.0 && g0 + reach >= 0.0 {
                    // (Where the square is kept whole or dropped, the
                    // polygon is the whole square or empty.)
                    let scale = reach.max(1e-300);
                    worst = worst.max((fast - slow).abs() / scale);
                    cases += 1;
                }
            }
        };
        for a in 0..72 {
            let t = f64::from(a) * std::f64::consts::PI / 36.0;
            let (gx, gy) = (t.cos(), t.sin());
            let reach = gx.abs() * hx + gy.abs() * hy;
            for k in -20..=20 {
                check(gx, gy, reach * f64::from(k) / 20.0);
            }
            // Through each corner, exactly: ℓ = 0 there.
            for (u, v) in [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)] {
                check(gx, gy, -(gx * u + gy * v));
            }
        }
        // Parallel to the sides, along them, and through the centre.
        for (gx, gy) in [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)] {
            for g0 in [-hx, -0.5 * hx, 0.0, 0.5 * hy, hx, hy, -hy] {
                check(gx, gy, g0);
            }
        }
        assert!(cases > 3000, "{cases}");
        assert!(worst <= 1e-13, "worst {worst:e} of the reach");
    }

    /// A band's squares at once give what one square at a time does, to the
    /// bit, for batches of every length (the vector loop's tail included),
    /// squares off the disk and degenerate ones among them.
    #[test]
    fn a_batch_of_squares_gives_each_square_s_rule() {
        let mut batch = ClipBatch::default();
        let mut some = 0;
        for l in LIGHTS.map(DVec3::normalize) {
            for n in [1usize, 2, 3, 5, 8, 13, 31, 64] {
                let squares: Vec<_> = (0..n)
                    .map(|k| {
                        let t = k as f64 / n as f64;
                        let (x, y) = (-1.05 + 2.1 * t, 0.9 * (7.0 * t).sin());
                        let side = if k % 7 == 3 { 0.0 } else { 2.2 / 512.0 };
                        (x, x + side, y, y + 0.75 * 2.2 / 512.0)
                    })
                    .collect();
                let (x0, x1, y0, y1) = batch.squares(n);
                for (k, sq) in squares.iter().enumerate() {
                    (x0[k], x1[k], y0[k], y1[k]) = *sq;
                }
                batch.rule(l);
                for (k, &sq) in squares.iter().enumerate() {
                    assert_eq!(batch.square(k), sq);
                    let (one, many) = (clipped_diffuse(l, sq), batch.get(k));
                    assert_eq!(
                        one.map(|(v, b)| (v.to_bits(), b.to_bits())),
                        many.map(|(v, b)| (v.to_bits(), b.to_bits())),
                        "L {l}, square {sq:?}"
                    );
                    some += usize::from(one.is_some());
                }
            }
        }
        assert!(some > 250, "{some}");
    }
}

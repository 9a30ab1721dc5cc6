//! The diffuse average over a pixel that the terminator and the rim both
//! cross, by Green's theorem: closed forms along the pixel's sides and the
//! rim, and a short 1-D rule along the terminator only.
//!
//! On the lab sphere g = N·L = a·x + b·y + c·z(x, y), z = √(1 − x² − y²).
//! Over the region R = square ∩ disk ∩ {g ≥ 0},
//!
//!   ∫∫_R g dA = ∮_∂R P dy,  P(x, y) = a·x²/2 + b·x·y + c·F(x, y),
//!   F(x, y) = ∫₀ˣ √(1 − y² − u²) du = ½·(x·z + (1 − y²)·asin(x/√(1 − y²))),
//!
//! with ∂R run counter-clockwise. Its pieces:
//!
//! - the square's top and bottom: dy = 0, nothing;
//! - its left and right sides x = xₑ, where inside the disk and lit:
//!   a·xₑ²/2·Δy + b·xₑ·Δ(y²)/2 + c·ΔV(xₑ, y), with V(x, y) = ∫₀ʸ F(x, t) dt
//!   the volume under the sphere over [0, x]×[0, y] (`cap_volume`);
//! - the rim, where inside the square and lit: there F = ±π/4·(1 − y²)
//!   (the sign of x), so with x = cos φ, y = sin φ the integrand is a
//!   polynomial in cos φ and sin φ, in closed form;
//! - the terminator, where visible and inside the square: a great circle,
//!   run with the lit side on its left, and there the one rule. On it
//!   F = ½·(x·z + (x² + z²)·atan2(x, z)), analytic along the circle (the
//!   rim is only a point of it), so five Gauss–Legendre nodes per arc of
//!   at most [`MAX_ARC`] leave an error far below f32's rounding.
//!
//! Each curve is cut where it meets the others, at points computed once
//! and shared: a side's crossing with the terminator is the terminator's
//! point there, so the pieces join up (to rounding) and the loop closes.
//! A sub-arc or sub-interval belongs to ∂R if its midpoint lies in the
//! other two sets.
//!
//! Where the node rule takes about eighty shaded nodes and the breakpoints
//! of every row, this takes a few closed forms and five or ten nodes.

use super::adaptive::{GL_T, GL_W};
use super::terms::cap_volume;
use crate::shade::atan2_nonneg;
use glam::{DVec2, DVec3};
use std::f64::consts::FRAC_PI_4;

/// The longest terminator arc (in radians, by its chord) one five-node
/// rule takes; longer arcs (pixels of very small images) are halved.
const MAX_ARC: f64 = 0.1;

/// The most breakpoints any curve has (each kind of crossing at most twice).
const MAX_POINTS: usize = 12;

/// A small list of breakpoints with their sort keys, without allocation.
#[derive(Clone, Copy)]
struct Points<T: Copy + Default> {
    key: [f64; MAX_POINTS],
    v: [T; MAX_POINTS],
    n: usize,
}

impl<T: Copy + Default> Points<T> {
    fn new() -> Self {
        Self {
            key: [0.0; MAX_POINTS],
            v: [T::default(); MAX_POINTS],
            n: 0,
        }
    }

    fn push(&mut self, key: f64, p: T) {
        if self.n < MAX_POINTS {
            self.key[self.n] = key;
            self.v[self.n] = p;
            self.n += 1;
        }
    }

    /// Sorted by key (insertion sort: a few items, a dozen at most).
    fn sorted(mut self) -> Self {
        for i in 1..self.n {
            let mut k = i;
            while k > 0 && self.key[k - 1] > self.key[k] {
                self.key.swap(k - 1, k);
                self.v.swap(k - 1, k);
                k -= 1;
            }
        }
        self
    }

    fn as_slice(&self) -> &[T] {
        &self.v[..self.n]
    }
}

/// How far outside the square a breakpoint may lie and still be kept: a
/// crossing of its sides, off by rounding.
const SLACK: f64 = 1e-12;

/// A monotone stand-in for a unit vector's angle in [0, 2π): in [0, 4).
#[inline]
fn pseudo_angle(p: DVec2) -> f64 {
    if p.y >= 0.0 { 1.0 - p.x } else { 3.0 + p.x }
}

/// The points of the unit circle on the line A·u + B·v = k (none, or two,
/// possibly equal).
#[inline]
fn circle_line(ab: DVec2, k: f64) -> Option<[DVec2; 2]> {
    let r2 = ab.length_squared();
    if r2.is_nan() || r2 <= 0.0 {
        return None;
    }
    let t = k / r2;
    let h2 = 1.0 - k * t;
    if h2.is_nan() || h2 < 0.0 {
        return None;
    }
    let foot = ab * t;
    let along = DVec2::new(-ab.y, ab.x) * (h2 / r2).sqrt();
    Some([foot + along, foot - along])
}

/// Half the unit circle's chord at coordinate t, √(1 − t²) (as
/// (1 − t)(1 + t), exact to rounding near |t| = 1), where |t| < 1.
#[inline]
fn half_chord(t: f64) -> Option<f64> {
    (t.abs() < 1.0).then(|| ((1.0 - t) * (1.0 + t)).sqrt())
}

/// (1/A)·∫ max(0, N·l) over the part of the pixel square (x0, x1, y0, y1)
/// inside the disk, l a unit vector: exact up to the terminator's five-node
/// rule and rounding, and the number of evaluations it took (nodes and
/// closed forms of V). `None` where the terminator is the rim itself
/// (l = ±V), or the result is not finite.
///
/// F is not smooth at the disk's top and bottom, (0, ±1), where the rows'
/// chords vanish: a terminator passing near them would need many nodes.
/// So a pixel nearer those than (±1, 0) is taken mirrored in the diagonal,
/// x ↔ y (which keeps the disk and the integral, and swaps l's x and y):
/// the nodes then run at least about 0.7 from the points where F is not
/// smooth.
#[must_use]
pub(crate) fn lit_average(l: DVec3, sq: (f64, f64, f64, f64)) -> Option<(f64, u64)> {
    let (x0, x1, y0, y1) = sq;
    if (y0 + y1).abs() > (x0 + x1).abs() {
        lit_average_by_rows(DVec3::new(l.y, l.x, l.z), (y0, y1, x0, x1))
    } else {
        lit_average_by_rows(l, sq)
    }
}

/// [`lit_average`] with P from the rows' integrals ∫₀ˣ g du, as above.
fn lit_average_by_rows(l: DVec3, (x0, x1, y0, y1): (f64, f64, f64, f64)) -> Option<(f64, u64)> {
    let area = (x1 - x0) * (y1 - y0);
    let (a, b, c) = (l.x, l.y, l.z);
    let r = a.hypot(b);
    if !(r > 0.0 && area > 0.0) {
        return None;
    }
    // The terminator N(u, v) = u·e1 + v·e2 over the unit circle of (u, v),
    // e1 × e2 = l (so that running it counter-clockwise keeps the lit side
    // on the left); e1 is horizontal, so N_z = r·v: visible where v ≥ 0.
    let e1 = DVec3::new(-b / r, a / r, 0.0);
    let e2 = l.cross(e1);
    let point = |w: DVec2| e1 * w.x + e2 * w.y;
    let in_square = |x: f64, y: f64| x >= x0 && x <= x1 && y >= y0 && y <= y1;
    let lit = |x: f64, y: f64| a * x + b * y + c * (1.0 - x * x - y * y).max(0.0).sqrt() >= 0.0;

    // Whether a point is in the square, up to the slack.
    let near_square =
        |x: f64, y: f64| x >= x0 - SLACK && x <= x1 + SLACK && y >= y0 - SLACK && y <= y1 + SLACK;
    // The terminator's breakpoints, the visible ones in the square (only
    // they can bound an arc in it: every crossing of a side is one), in
    // order from θ = 0 to π: by decreasing u. The sides' crossings too.
    let mut term = Points::<DVec2>::new();
    let keep = |w: DVec2, term: &mut Points<DVec2>| {
        let n = point(w);
        let kept = w.y >= 0.0 && near_square(n.x, n.y);
        if kept {
            term.push(-w.x, w);
        }
        kept.then_some(n.y)
    };
    for w in [DVec2::X, DVec2::NEG_X] {
        keep(w, &mut term);
    }
    let mut on_side = [Points::<f64>::new(), Points::<f64>::new()];
    let x_row = DVec2::new(e1.x, e2.x);
    let y_row = DVec2::new(e1.y, e2.y);
    for (side, xe) in [x0, x1].into_iter().enumerate() {
        for w in circle_line(x_row, xe).into_iter().flatten() {
            if let Some(y) = keep(w, &mut term) {
                on_side[side].push(y, y);
            }
        }
    }
    for ye in [y0, y1] {
        for w in circle_line(y_row, ye).into_iter().flatten() {
            keep(w, &mut term);
        }
    }
    let term = term.sorted();
    let mut total = 0.0;
    let mut evaluations = 0;
    for pair in term.as_slice().windows(2) {
        let (wa, wb) = (pair[0], pair[1]);
        let mid = (wa + wb).try_normalize().unwrap_or(DVec2::Y);
        let m = point(mid);
        if in_square(m.x, m.y) {
            total += terminator_arc(l, (e1, e2), wa, wb, 0, &mut evaluations);
        }
    }

    // The sides x = x0 (run downward) and x = x1 (upward), where they
    // meet the disk: up to their half chords, which also cut the rim.
    let chords = [half_chord(x0), half_chord(x1)];
    for (side, (xe, sign)) in [(x0, -1.0), (x1, 1.0)].into_iter().enumerate() {
        let Some(chord) = chords[side] else {
            continue;
        };
        let (lo, hi) = (y0.max(-chord), y1.min(chord));
        if lo.is_nan() || hi.is_nan() || lo >= hi {
            continue;
        }
        let mut ys = Points::<f64>::new();
        ys.push(lo, lo);
        ys.push(hi, hi);
        for &y in on_side[side].as_slice() {
            if y > lo && y < hi {
                ys.push(y, y);
            }
        }
        let ys = ys.sorted();
        for pair in ys.as_slice().windows(2) {
            let (ya, yb) = (pair[0], pair[1]);
            if ya < yb && lit(xe, 0.5 * (ya + yb)) {
                let p = 0.5 * a * xe * xe * (yb - ya)
                    + 0.5 * b * xe * (yb - ya) * (yb + ya)
                    + c * (cap_volume(xe, yb) - cap_volume(xe, ya));
                total += sign * p;
                evaluations += 2;
            }
        }
    }

    // The rim, cut where the square's sides and the terminator meet it and
    // at x = 0 (where F's sign turns): the cuts in the square, by angle.
    let mut rim = Points::<DVec2>::new();
    let mut cut = |p: DVec2| {
        if near_square(p.x, p.y) {
            rim.push(pseudo_angle(p), p);
        }
    };
    for (xe, chord) in [x0, x1].into_iter().zip(chords) {
        if let Some(y) = chord {
            cut(DVec2::new(xe, y));
            cut(DVec2::new(xe, -y));
        }
    }
    for ye in [y0, y1] {
        if let Some(x) = half_chord(ye) {
            cut(DVec2::new(x, ye));
            cut(DVec2::new(-x, ye));
        }
    }
    for p in [e1.truncate(), -e1.truncate(), DVec2::Y, DVec2::NEG_Y] {
        cut(p);
    }
    let rim = rim.sorted();
    let pts = rim.as_slice();
    // G(x, y): the antiderivative of P dy along the rim, with F's sign s.
    let g_rim = |p: DVec2, s: f64| {
        (0.5 * a + s * c * FRAC_PI_4) * (p.y - p.y * p.y * p.y / 3.0) - b * p.x * p.x * p.x / 3.0
    };
    for k in 0..pts.len() {
        let (pa, pb) = (pts[k], pts[(k + 1) % pts.len()]);
        // The counter-clockwise arc from pa to pb, and its midpoint.
        let sum = pa + pb;
        let mid = if pa.perp_dot(pb) >= 0.0 {
            sum.try_normalize()
        } else {
            (-sum).try_normalize()
        }
        .unwrap_or(pa.perp());
        if in_square(mid.x, mid.y) && a * mid.x + b * mid.y >= 0.0 {
            let s = if mid.x >= 0.0 { 1.0 } else { -1.0 };
            total += g_rim(pb, s) - g_rim(pa, s);
        }
    }

    let value = total / area;
    value.is_finite().then_some((value.max(0.0), evaluations))
}

/// ∫ P dy along the terminator from N(wa) to N(wb) (counter-clockwise on
/// the (u, v) circle, less than π apart), by five nodes in the chord's
/// parameter (halved while longer than [`MAX_ARC`]).
fn terminator_arc(
    l: DVec3,
    (e1, e2): (DVec3, DVec3),
    wa: DVec2,
    wb: DVec2,
    depth: u32,
    evaluations: &mut u64,
) -> f64 {
    let d = wb - wa;
    if d.length_squared() > MAX_ARC * MAX_ARC && depth < 16 {
        let mid = (wa + wb).try_normalize().unwrap_or(wa.perp());
        return terminator_arc(l, (e1, e2), wa, mid, depth + 1, evaluations)
            + terminator_arc(l, (e1, e2), mid, wb, depth + 1, evaluations);
    }
    *evaluations += GL_T.len() as u64;
    let (a, b, c) = (l.x, l.y, l.z);
    let mut sum = 0.0;
    for (&t, &wt) in GL_T.iter().zip(&GL_W) {
        // w = M/|M| with M = wa + t·d; dw/dt = (d − w·(w·d))/|M|.
        let m = wa + d * t;
        let len = m.length();
        let w = m / len;
        let dw = (d - w * w.dot(d)) / len;
        let n = e1 * w.x + e2 * w.y;
        let dy = e1.y * dw.x + e2.y * dw.y;
        let (x, y, z) = (n.x, n.y, n.z.max(0.0));
        let atan = x.signum() * atan2_nonneg(x.abs(), z);
        let f = 0.5 * (x * z + (x * x + z * z) * atan);
        sum += wt * (0.5 * a * x * x + b * x * y + c * f) * dy;
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::terms::CAP_ROUNDING;
    use crate::render::view::{x_edge, y_edge};

    /// Gauss–Legendre, order 10 on [−1, 1].
    const T10: [f64; 5] = [
        0.148_874_338_981_631_2,
        0.433_395_394_129_247_2,
        0.679_409_568_299_024_4,
        0.865_063_366_688_984_5,
        0.973_906_528_517_171_7,
    ];
    const W10: [f64; 5] = [
        0.295_524_224_714_752_9,
        0.269_266_719_309_996_4,
        0.219_086_362_515_982,
        0.149_451_349_150_580_6,
        0.066_671_344_308_688_1,
    ];

    fn gl10(a: f64, b: f64, f: &dyn Fn(f64) -> f64) -> f64 {
        let (m, h) = (0.5 * (a + b), 0.5 * (b - a));
        T10.iter()
            .zip(W10)
            .map(|(&t, w)| w * (f(m - h * t) + f(m + h * t)))
            .sum::<f64>()
            * h
    }

    /// ∫ f over [a, b] where f may behave like a power of the distance to
    /// either end: pieces shrinking geometrically toward both ends.
    fn graded(a: f64, b: f64, f: &dyn Fn(f64) -> f64) -> f64 {
        if b <= a {
            return 0.0;
        }
        let m = 0.5 * (a + b);
        let mut sum = 0.0;
        for (from, to) in [(a, m), (b, m)] {
            // Pieces [from + (to − from)·2^−(k+1), from + (to − from)·2^−k].
            let mut far = 1.0;
            for _ in 0..40 {
                let near = 0.5 * far;
                let (p, q) = (from + (to - from) * near, from + (to - from) * far);
                sum += gl10(p.min(q), p.max(q), f);
                far = near;
            }
        }
        sum
    }

    /// An independent reference for (1/A)·∫ max(0, N·l) over the covered
    /// part of the square: each row in closed form (its lit intervals from
    /// the terminator's roots on the row and the chord, and
    /// ∫ √(A² − x²) dx = ½(x√(A² − x²) + A²·asin(x/A))), the rows by
    /// graded Gauss–Legendre between every height where a row's structure
    /// changes. Converged to about 1e-13 here.
    fn reference(l: DVec3, (x0, x1, y0, y1): (f64, f64, f64, f64)) -> f64 {
        let (a, b, c) = (l.x, l.y, l.z);
        let g = |x: f64, y: f64| a * x + b * y + c * (1.0 - x * x - y * y).max(0.0).sqrt();
        let row = |y: f64| {
            let a2 = 1.0 - y * y;
            if a2 <= 0.0 {
                return 0.0;
            }
            let chord = a2.sqrt();
            let (lo, hi) = (x0.max(-chord), x1.min(chord));
            if lo >= hi {
                return 0.0;
            }
            // Roots in x of a·x + b·y + c·√(a2 − x²) = 0, by squaring.
            let mut cuts = vec![lo, hi];
            let k = b * y;
            let (qa, qb, qc) = (a * a + c * c, a * k, k * k - c * c * a2);
            let disc = qb * qb - qa * qc;
            if qa > 0.0 && disc >= 0.0 {
                for s in [-1.0, 1.0] {
                    let x = (-qb + s * disc.sqrt()) / qa;
                    if x > lo && x < hi {
                        cuts.push(x);
                    }
                }
            }
            cuts.sort_by(f64::total_cmp);
            // With asin(x/A) as atan2(x, s): the sum is then stationary in
            // s where s → 0, so that s's rounding at the chord's end
            // (1e-8 from a residue of 1e-16) does not show.
            let seg = |x: f64| {
                let s = (a2 - x * x).max(0.0).sqrt();
                0.5 * (x * s + a2 * x.atan2(s))
            };
            cuts.windows(2)
                .filter(|p| g(0.5 * (p[0] + p[1]), y) > 0.0)
                .map(|p| {
                    let (p, q) = (p[0], p[1]);
                    0.5 * a * (q * q - p * p) + b * y * (q - p) + c * (seg(q) - seg(p))
                })
                .sum::<f64>()
        };
        // Heights where a row's structure changes.
        let mut ys = vec![y0, y1, -1.0, 1.0];
        for x in [x0, x1] {
            if x.abs() < 1.0 {
                let ch = (1.0 - x * x).sqrt();
                ys.extend([ch, -ch]);
                // The terminator's crossings of the side (by bisection on
                // a fine grid).
                let f = |y: f64| g(x, y);
                let n = 2000;
                for k in 0..n {
                    let (mut p, mut q) = (
                        -ch + 2.0 * ch * k as f64 / n as f64,
                        -ch + 2.0 * ch * (k + 1) as f64 / n as f64,
                    );
                    if (f(p) > 0.0) != (f(q) > 0.0) {
                        for _ in 0..80 {
                            let m = 0.5 * (p + q);
                            if (f(m) > 0.0) == (f(p) > 0.0) {
                                p = m;
                            } else {
                                q = m;
                            }
                        }
                        ys.push(0.5 * (p + q));
                    }
                }
            }
        }
        // The terminator's ends on the rim and its horizontal tangents.
        let r = a.hypot(b);
        if r > 0.0 {
            let e1 = DVec3::new(-b / r, a / r, 0.0);
            let e2 = l.cross(e1);
            ys.extend([e1.y, -e1.y]);
            let w = DVec2::new(e1.y, e2.y).normalize();
            for w in [w, -w] {
                if w.y >= 0.0 {
                    ys.push((e1 * w.x + e2 * w.y).y);
                }
            }
        }
        ys.retain(|&y| y >= y0 && y <= y1);
        ys.sort_by(f64::total_cmp);
        ys.dedup();
        let sum: f64 = ys.windows(2).map(|p| graded(p[0], p[1], &row)).sum();
        sum / ((x1 - x0) * (y1 - y0))
    }

    /// What rounding allows: the closed forms' four-corner differences
    /// (see `CAP_ROUNDING`), a few of them, over the area; and 1e-11 for
    /// the five-node rule on the long arcs of squares near the disk's size
    /// and the reference's own convergence (both below 3e-12 measured).
    fn rounding((x0, x1, y0, y1): (f64, f64, f64, f64)) -> f64 {
        4.0 * CAP_ROUNDING / ((x1 - x0) * (y1 - y0)) + 1e-11
    }

    fn pixel_square(i: usize, j: usize, size: usize) -> (f64, f64, f64, f64) {
        (
            x_edge(i as f64, size),
            x_edge(i as f64 + 1.0, size),
            y_edge(j as f64 + 1.0, size),
            y_edge(j as f64, size),
        )
    }

    /// Whether the terminator and the rim both cross the square (its
    /// corners' values of g, NaN outside the disk, differ in sign or
    /// definedness).
    fn both_cross(l: DVec3, sq: (f64, f64, f64, f64)) -> bool {
        let g = |x: f64, y: f64| {
            let r2 = x * x + y * y;
            (r2 < 1.0).then(|| l.x * x + l.y * y + l.z * (1.0 - r2).sqrt())
        };
        let c = [g(sq.0, sq.2), g(sq.1, sq.2), g(sq.0, sq.3), g(sq.1, sq.3)];
        let inside = c.iter().filter(|v| v.is_some()).count();
        let lit = c.iter().flatten().filter(|&&v| v > 0.0).count();
        inside > 0 && inside < 4 && lit > 0
    }

    #[test]
    fn equals_the_independent_reference_where_terminator_and_rim_meet() {
        let lights = [
            DVec3::new(1.0, 1.0, 1.0),
            DVec3::new(0.8, 0.0, 0.05),
            DVec3::new(-0.3, 0.9, -0.2),
            DVec3::new(0.0, -1.0, 0.4),
            DVec3::new(0.3, -0.2, -0.9),
            DVec3::new(1e-3, 0.0, 1.0),
            // The terminator ending on the rim next to its top and bottom,
            // where F is not smooth.
            DVec3::new(0.8, 2e-3, 0.05),
            DVec3::new(0.6, 1e-5, 0.8),
            DVec3::new(-0.6, 4e-3, -0.8),
        ];
        let mut checked = 0;
        let mut worst: f64 = 0.0;
        for size in [7usize, 32, 97, 256, 512] {
            for l in lights.map(DVec3::normalize) {
                for j in 0..size {
                    for i in 0..size {
                        let sq = pixel_square(i, j, size);
                        if !both_cross(l, sq) || (size >= 256 && (i + 3 * j) % 5 != 0) {
                            continue;
                        }
                        let got = lit_average(l, sq).expect("finite").0;
                        let exact = reference(l, sq);
                        worst = worst.max((got - exact).abs());
                        assert!(
                            (got - exact).abs() < rounding(sq),
                            "size {size} l {l} ({i},{j}): {got} vs {exact}"
                        );
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked > 300, "{checked} pixels");
        eprintln!("{checked} pixels, worst {worst:e}");
    }

    #[test]
    fn equals_the_reference_on_any_rectangle_and_light() {
        // Rectangles anywhere (inside, outside, on the rim, crossed or
        // not, larger than the disk), lights from every side.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for k in 0..2000 {
            let l = DVec3::new(2.0 * next() - 1.0, 2.0 * next() - 1.0, 2.0 * next() - 1.0);
            let Some(l) = l.try_normalize() else { continue };
            // Pixels of images from 8² to 8000² (those from 1² up, every
            // tenth case).
            let side = if k % 10 == 0 {
                10f64.powf(-3.0 * next()) * 2.5
            } else {
                10f64.powf(-3.0 * next()) * 0.3
            };
            let (w, h) = (side, side * (0.5 + 1.5 * next()));
            // Every other one astride the rim, the others anywhere.
            let (cx, cy) = if next() < 0.5 {
                let (phi, r) = (std::f64::consts::TAU * next(), 1.0 + (next() - 0.5) * side);
                (r * phi.cos(), r * phi.sin())
            } else {
                (2.4 * next() - 1.2, 2.4 * next() - 1.2)
            };
            let sq = (cx - 0.5 * w, cx + 0.5 * w, cy - 0.5 * h, cy + 0.5 * h);
            let got = lit_average(l, sq).expect("finite").0;
            let exact = reference(l, sq);
            // Beyond 0.3 (images below 8²) the arcs are long and may pass
            // near both kinds of F's rough points.
            let bound = if side > 0.3 { 1e-8 } else { rounding(sq) };
            assert!(
                (got - exact).abs() < bound,
                "l {l} square {sq:?}: {got} vs {exact}"
            );
        }
    }

    #[test]
    fn a_light_at_the_viewer_lights_the_covered_part_by_its_height() {
        // l = V is refused (the terminator is the rim); next to it the
        // average is z̄ over the covered part, the corners' closed form.
        assert_eq!(lit_average(DVec3::Z, (0.9, 0.95, 0.3, 0.35)), None);
        let l = DVec3::new(1e-9, 0.0, 1.0).normalize();
        for sq in [
            (0.9, 0.95, 0.3, 0.35),
            (-0.2, 0.1, -1.05, -0.9),
            (-1.1, 1.1, -1.1, 1.1),
        ] {
            let got = lit_average(l, sq).expect("finite").0;
            let exact = reference(DVec3::Z, sq);
            assert!((got - exact).abs() < 1e-9, "{sq:?}: {got} vs {exact}");
        }
    }
}

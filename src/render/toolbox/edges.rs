//! The box filter across edges, line by line: what the toolbox's aa does
//! in a pixel whose samples see more than one *regime*.
//!
//! A sample's regime is which surface it hits and, for each light, whether
//! light arrives (inside a spot's cone, out of the object's shadow) and
//! whether the surface faces it (N·L > 0, where the lecture's gated
//! specular switches on). Radiance is smooth within a regime and may jump
//! between two: the silhouette, the object against the plane, a spot's
//! cone edge, a shadow's border, the terminator. So a pixel that straddles
//! an edge is integrated along lines across it: on each line the regime is
//! probed at evenly spaced points, every change is located by bisection,
//! and each stretch between changes is integrated by the trapezoid rule
//! over its samples (nothing is averaged across an edge). The line integral
//! is then a smooth function of where the line lies, except where an edge
//! meets one of the two sides the lines end on (there it kinks): so those
//! points are found first, by the same search along the two sides, and the
//! lines are placed by Simpson's rule between them (a line at each end and
//! one in the middle), exact for a straight edge and a radiance that is a
//! cubic across the lines. Where the lines of one such piece do not cross
//! the same regimes (an edge that turns inside the pixel, two that meet, a
//! shadow's edge ending at the silhouette), the piece is halved, up to
//! [`EdgeQuality::depth`] times. The lines run along the rows or the
//! columns, whichever cross the edges the 2×2 grid saw more squarely.
//!
//! An edge that leaves and re-enters a line between two probes (a sliver
//! narrower than a probe interval) is not seen.

use super::Toolbox;
use glam::{DVec3, Vec3};

/// How finely a pixel is integrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeQuality {
    /// Probe intervals along each line (the trapezoid rule's spacing where
    /// the line has no edge).
    pub probes: usize,
    /// Bisection steps locating a crossing within a probe interval.
    pub bisect: u32,
    /// Each piece between the sides' crossings is first cut into this many
    /// equal parts, each taking three lines.
    pub split: usize,
    /// How many times a part whose lines disagree is halved.
    pub depth: u32,
}

impl EdgeQuality {
    /// What the renderer's aa takes: 4 probe intervals a line, crossings
    /// located to 2⁻¹⁰ of a quarter pixel (a jump Δ's stretch is then within
    /// Δ·2.4·10⁻⁴), three lines a piece, halved up to twice.
    pub const RENDER: EdgeQuality = EdgeQuality {
        probes: 4,
        bisect: 10,
        split: 1,
        depth: 2,
    };
    /// The bench's reference: 32 probe intervals, crossings to 2⁻³⁰,
    /// 16 parts of three lines a piece, halved up to six times.
    pub const REFERENCE: EdgeQuality = EdgeQuality {
        probes: 32,
        bisect: 30,
        split: 16,
        depth: 6,
    };
}

/// Pieces beyond this many (a side that crosses a flickering regime, as a
/// bump map's terminator) are not told apart: the pixel is cut into this
/// many equal pieces instead.
const MAX_PIECES: usize = 16;

/// Simpson's rule (3-point Gauss–Lobatto) on [−1, 1], nodes and weights:
/// exact to degree three, and with a line at each end of a part, so that an
/// edge that meets another (or turns) anywhere in the part makes its lines
/// disagree.
const SIMPSON: [(f64, f64); 3] = [(-1.0, 1.0 / 3.0), (0.0, 4.0 / 3.0), (1.0, 1.0 / 3.0)];

/// The end lines of a part run this far inside it (a fraction of the
/// pixel), off the point where an edge meets the side.
const INSET: f64 = 1e-6;

/// The most regime changes located between two neighbouring probes; more
/// (a surface whose regime flickers, as a bump map's terminator) are
/// integrated as if the regime were the far probe's.
const MAX_CHANGES: usize = 8;

/// Which way the lines run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Axis {
    Rows,
    Columns,
}

impl Axis {
    /// The lines the samples of a pixel's grid suggest: along the rows where
    /// more neighbours along a row differ in regime than along a column (a
    /// steep edge, which rows cross), else along the columns.
    pub(super) fn across(row_changes: usize, column_changes: usize) -> Self {
        if row_changes >= column_changes {
            Axis::Rows
        } else {
            Axis::Columns
        }
    }
}

/// A pixel's square in the image plane: x from `x0` to `x1`, y from `y0`
/// to `y1` (y0 is the top edge, above y1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Rect {
    pub x0: f64,
    pub x1: f64,
    pub y0: f64,
    pub y1: f64,
}

impl Rect {
    /// The point at fraction `along` of a line and fraction `across` of the
    /// lines.
    fn at(&self, axis: Axis, along: f64, across: f64) -> (f64, f64) {
        let (u, v) = match axis {
            Axis::Rows => (along, across),
            Axis::Columns => (across, along),
        };
        (
            self.x0 + (self.x1 - self.x0) * u,
            self.y0 + (self.y1 - self.y0) * v,
        )
    }
}

/// One stretch of a line: where it starts and ends (fractions of the
/// line) and its regime.
type Stretch = (f64, f64, u64);

/// A sample on a line: where (a fraction of it), Lo, the regime.
type Point = (f64, DVec3, u64);

/// The buffers a pass reuses from line to line.
#[derive(Default)]
struct Scratch {
    stretches: Vec<Stretch>,
    first: Vec<Stretch>,
    points: Vec<Point>,
}

impl Toolbox<'_> {
    /// The box average of Lo over `rect`, integrated across its edges by
    /// lines along `axis`. Returns the mean and the samples it took.
    pub(super) fn edge_mean(&self, rect: Rect, axis: Axis, q: EdgeQuality) -> (Vec3, u64) {
        let mut scratch = Scratch::default();
        let mut samples = 0;
        // 1. Where edges meet the sides the lines end on: the kinks.
        let mut cuts = vec![0.0, 1.0];
        for side in [0.0, 1.0] {
            scratch.stretches.clear();
            let (_, n) = self.line(
                |t| rect.at(axis, side, t),
                q,
                &mut scratch.stretches,
                &mut scratch.points,
            );
            samples += n;
            cuts.extend(scratch.stretches.iter().skip(1).map(|s| s.0));
        }
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        if cuts.len() > MAX_PIECES + 1 {
            cuts = (0..=MAX_PIECES)
                .map(|k| k as f64 / MAX_PIECES as f64)
                .collect();
        }
        // 2. Three lines a part between them, halving parts that disagree.
        let mut sum = DVec3::ZERO;
        for pair in cuts.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            for k in 0..q.split {
                let part = (
                    a + (b - a) * k as f64 / q.split as f64,
                    a + (b - a) * (k + 1) as f64 / q.split as f64,
                );
                sum += self.part(rect, axis, part, q.depth, q, &mut scratch, &mut samples);
            }
        }
        (sum.as_vec3(), samples)
    }

    /// ∫ (line mean) d(across) over `(a, b)` by three lines, halved up to
    /// `depth` times where they do not cross the same regimes in the same
    /// order.
    #[allow(clippy::too_many_arguments)]
    fn part(
        &self,
        rect: Rect,
        axis: Axis,
        (a, b): (f64, f64),
        depth: u32,
        q: EdgeQuality,
        scratch: &mut Scratch,
        samples: &mut u64,
    ) -> DVec3 {
        if b <= a {
            return DVec3::ZERO;
        }
        let (mut sum, mut agree) = (DVec3::ZERO, true);
        for (k, &(x, w)) in SIMPSON.iter().enumerate() {
            let inset = INSET.min(0.25 * (b - a));
            let across = (a + 0.5 * (b - a) * (1.0 + x)).clamp(a + inset, b - inset);
            scratch.stretches.clear();
            let (v, n) = self.line(
                |t| rect.at(axis, t, across),
                q,
                &mut scratch.stretches,
                &mut scratch.points,
            );
            *samples += n;
            sum += v * (0.5 * (b - a) * w);
            if k == 0 {
                std::mem::swap(&mut scratch.first, &mut scratch.stretches);
            } else {
                agree &= same_regimes(&scratch.first, &scratch.stretches);
            }
        }
        if agree || depth == 0 {
            return sum;
        }
        let m = 0.5 * (a + b);
        self.part(rect, axis, (a, m), depth - 1, q, scratch, samples)
            + self.part(rect, axis, (m, b), depth - 1, q, scratch, samples)
    }

    /// The mean of Lo along one line (`at` maps a fraction of it to the
    /// image plane), its stretches pushed to `stretches` in order, and the
    /// samples taken. `points` is scratch.
    fn line(
        &self,
        at: impl Fn(f64) -> (f64, f64),
        q: EdgeQuality,
        stretches: &mut Vec<Stretch>,
        points: &mut Vec<Point>,
    ) -> (DVec3, u64) {
        points.clear();
        let eval = |t: f64, points: &mut Vec<Point>| {
            let (x, y) = at(t);
            let (c, r) = self.sample_regime(x, y);
            points.push((t, c.as_dvec3(), r));
            r
        };
        // 1. The probes, and bisection wherever neighbours differ: every
        // sample is kept, so the stretch on each side of a crossing is
        // integrated over the bisection's samples too, which crowd toward
        // the crossing (where a silhouette's √ rim bends most).
        let mut left = (0.0, eval(0.0, points));
        for k in 1..=q.probes {
            let tb = k as f64 / q.probes as f64;
            let rb = eval(tb, points);
            let mut changes = 0;
            while left.1 != rb && changes < MAX_CHANGES {
                // `left`'s regime ends somewhere in (left, tb]: bisect for
                // where, keeping `l` in it and `r` out of it.
                let (mut l, mut r, mut rr) = (left.0, tb, rb);
                for _ in 0..q.bisect {
                    let m = 0.5 * (l + r);
                    let rm = eval(m, points);
                    if rm == left.1 {
                        l = m;
                    } else {
                        (r, rr) = (m, rm);
                    }
                }
                left = (r, rr);
                changes += 1;
            }
            left = (tb, rb);
        }
        // 2. The stretches: a change between two neighbouring samples is
        // put at their midpoint.
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut start = 0.0;
        for pair in points.windows(2) {
            if pair[0].2 != pair[1].2 {
                let c = 0.5 * (pair[0].0 + pair[1].0);
                stretches.push((start, c, pair[0].2));
                start = c;
            }
        }
        stretches.push((start, 1.0, points.last().map_or(0, |p| p.2)));
        // 3. The integral: across a change each side's value held to it;
        // within a stretch the trapezoid rule, except on the object near
        // its silhouette, where Lo goes as a + b·√(distance to the rim) (the
        // normal turns so) and is integrated so, exactly: each interval
        // against the nearer rim of its run of object stretches.
        let object = |r: u64| r & 3 == 1;
        // The rims of stretch q's run of object stretches: where the run
        // starts and ends, where another surface (or none) lies beyond.
        let rims = |q: usize| {
            let first = (0..=q).rev().take_while(|&p| object(stretches[p].2)).last();
            let last = (q..stretches.len())
                .take_while(|&p| object(stretches[p].2))
                .last();
            let start = first.filter(|&f| f > 0).map(|f| stretches[f].0);
            let end = last
                .filter(|&l| l + 1 < stretches.len())
                .map(|l| stretches[l].1);
            (start, end)
        };
        let (mut sum, mut k) = (DVec3::ZERO, 0);
        let mut run = (usize::MAX, (None, None));
        for pair in points.windows(2) {
            let ((ta, ca, ra), (tb, cb, rb)) = (pair[0], pair[1]);
            if ra != rb {
                let c = stretches[k].1;
                sum += ca * (c - ta) + cb * (tb - c);
                k += 1;
                continue;
            }
            if !object(ra) {
                sum += (ca + cb) * (0.5 * (tb - ta));
                continue;
            }
            if run.0 != k {
                run = (k, rims(k));
            }
            // Against the nearer rim.
            let centre = 0.5 * (ta + tb);
            sum += match run.1 {
                (Some(a), Some(e)) if e - centre < centre - a => {
                    rim_interval(((e - ta).sqrt(), ca), ((e - tb).sqrt(), cb))
                }
                (_, Some(e)) if run.1.0.is_none() => {
                    rim_interval(((e - ta).sqrt(), ca), ((e - tb).sqrt(), cb))
                }
                (Some(a), _) => rim_interval(((ta - a).sqrt(), ca), ((tb - a).sqrt(), cb)),
                _ => (ca + cb) * (0.5 * (tb - ta)),
            };
        }
        (sum, points.len() as u64)
    }
}

/// ∫ f du over an interval whose ends lie at s = √(distance to a rim) `sa`
/// and `sb` with values `ca` and `cb`, for f linear in s: with
/// f = α + β·s and du = 2s ds, α·(s₁² − s₀²) + ⅔·β·(s₁³ − s₀³).
fn rim_interval((sa, ca): (f64, DVec3), (sb, cb): (f64, DVec3)) -> DVec3 {
    let (lo, hi) = if sa < sb { (sa, sb) } else { (sb, sa) };
    if hi - lo <= 0.0 {
        return DVec3::ZERO;
    }
    let beta = (ca - cb) / (sa - sb);
    let alpha = ca - beta * sa;
    alpha * (hi * hi - lo * lo) + beta * (2.0 / 3.0 * (hi * hi * hi - lo * lo * lo))
}

/// Whether two lines cross the same regimes in the same order.
fn same_regimes(a: &[Stretch], b: &[Stretch]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.2 == y.2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simpson_is_exact_to_degree_three() {
        for d in 0..=3 {
            let sum: f64 = SIMPSON.iter().map(|&(x, w)| w * x.powi(d)).sum();
            let want = if d % 2 == 0 {
                2.0 / f64::from(d + 1)
            } else {
                0.0
            };
            assert!((sum - want).abs() < 1e-15, "degree {d}: {sum}");
        }
    }

    #[test]
    fn lines_agree_on_the_regimes_not_the_places() {
        let (a, b) = (1u64, 2u64);
        assert!(same_regimes(
            &[(0.0, 0.5, a), (0.5, 1.0, b)],
            &[(0.0, 0.7, a), (0.7, 1.0, b)]
        ));
        assert!(!same_regimes(
            &[(0.0, 1.0, a)],
            &[(0.0, 0.4, a), (0.4, 1.0, b)]
        ));
        assert!(!same_regimes(
            &[(0.0, 0.5, a), (0.5, 1.0, b)],
            &[(0.0, 0.5, b), (0.5, 1.0, a)]
        ));
    }

    #[test]
    fn a_rim_is_integrated_as_a_square_root() {
        // f(u) = 2 + 3·√(1 − u) on [0.36, 0.84], with the rim at u = 1.
        let f = |u: f64| DVec3::splat(2.0 + 3.0 * (1.0 - u).sqrt());
        let exact = 2.0 * 0.48 + 3.0 * (2.0 / 3.0) * (0.64f64.powf(1.5) - 0.16f64.powf(1.5));
        let got = rim_interval((0.8, f(0.36)), (0.4, f(0.84)));
        assert!((got.x - exact).abs() < 1e-12, "{got} {exact}");
        // The same from the other end, and a plain constant.
        let g = rim_interval((0.4, f(0.84)), (0.8, f(0.36)));
        assert!((g.x - exact).abs() < 1e-12);
        let c = rim_interval((0.3, DVec3::ONE), (0.5, DVec3::ONE));
        assert!((c.x - (0.25 - 0.09)).abs() < 1e-15);
    }

    #[test]
    fn the_axis_crosses_the_edge() {
        assert_eq!(Axis::across(2, 0), Axis::Rows);
        assert_eq!(Axis::across(0, 2), Axis::Columns);
        assert_eq!(Axis::across(1, 1), Axis::Rows);
    }
}

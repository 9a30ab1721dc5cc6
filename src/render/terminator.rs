//! Where a directional light's terminator can be in the image: per row,
//! the blocks of [`BLOCK`] pixels it comes near.
//!
//! The terminator N·L = 0 on the unit sphere is a great circle; its
//! visible half (N_z ≥ 0) projects to half an ellipse in the image. The
//! term passes test every pixel for a terminator crossing (a root and two
//! divisions a pixel) although only a few pixels a row can be crossed: the
//! mask tells them which blocks are worth the test. Everywhere else the
//! sign of N·L is the same over the pixel and over the stencil around it.
//!
//! The mask is built by walking the circle in steps that move the image
//! point at most half a pixel in x and in y, marking around each step the
//! blocks a point within `reach` pixels of a pixel's square could lie in,
//! and widening the marks by rows afterwards; the margins (below) make it
//! conservative: every pixel whose square, widened by `reach` pixels on
//! each side, meets the visible terminator is in a marked block.

use super::view::{x_edge, y_edge};
use glam::{DVec3, Vec3};

/// Pixels per block of the mask.
pub(crate) const BLOCK: usize = 8;

/// The blocks near one light's terminator, for one image size.
#[derive(Debug, Default)]
pub(crate) struct TerminatorMask {
    key: Option<(usize, usize, Vec3, u32)>,
    /// Words of 64 blocks per row.
    words: usize,
    bits: Vec<u64>,
    /// The marks before they are widened by rows.
    spare: Vec<u64>,
}

impl TerminatorMask {
    /// Marks, for a `w`×`h` image and light direction `l`, every block
    /// holding a pixel whose square widened by `reach` pixels on each side
    /// meets the visible terminator. Kept if built for the same inputs.
    pub fn build(&mut self, l: Vec3, (w, h): (usize, usize), reach: u32) {
        let key = Some((w, h, l, reach));
        if self.key == key {
            return;
        }
        self.key = key;
        self.words = w.div_ceil(BLOCK).div_ceil(64);
        let words = self.words;
        self.spare.clear();
        self.spare.resize(words * h, 0);
        let (pw, ph) = (
            x_edge(1.0, w) - x_edge(0.0, w),
            y_edge(0.0, h) - y_edge(1.0, h),
        );
        let l = l.as_dvec3();
        if w == 0 || h == 0 || !l.is_finite() || l.length_squared() == 0.0 {
            self.bits.clear();
            self.bits.resize(words * h, u64::MAX);
            return;
        }
        let l = l.normalize();
        // u, v: an orthonormal basis of the terminator's plane.
        let axis = if l.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
        let u = l.cross(axis).normalize();
        let v = l.cross(u);
        // P(θ) = cos θ·u + sin θ·v has P_z = A·cos(θ − θ₀): visible for
        // |θ − θ₀| ≤ π/2. With A small the whole circle lies at the rim.
        let a = u.z.hypot(v.z);
        // |P'| = 1, so a step of dθ moves the image point at most dθ.
        let max_step = 0.5 * pw.min(ph);
        let (from, span) = if a < 1e-2 {
            (0.0, std::f64::consts::TAU)
        } else {
            let t0 = v.z.atan2(u.z);
            let half = std::f64::consts::FRAC_PI_2 + 4.0 * max_step;
            (t0 - half, 2.0 * half)
        };
        let steps = (span / max_step).ceil().max(1.0) as usize;
        let dt = span / steps as f64;
        let (sd, cd) = dt.sin_cos();
        // A step moves a point at most ¼ pixel from the nearest sample in x
        // and in y; a point within `reach` of pixel i's square has
        // u ∈ [i − reach, i + 1 + reach]: the sample is within
        // [i − reach − ¼, i + 1 + reach + ¼], so marking the columns
        // ⌊u − reach − 1.5⌋ ..= ⌊u + reach + 1.5⌋ and, after widening,
        // the rows within reach + 2 of the sample's own covers it (with
        // room for rounding).
        let cols = f64::from(reach) + 1.5;
        // Image point to pixel units by multiplications, not divisions:
        // the margins above dwarf the extra rounding.
        let (x0, y0, ipw, iph) = (x_edge(0.0, w), y_edge(0.0, h), 1.0 / pw, 1.0 / ph);
        let (mut s, mut c) = (0.0f64, 0.0f64);
        for k in 0..=steps {
            if k % 32 == 0 {
                // Fresh every 32 steps, so the rotation's rounding stays
                // far below a pixel.
                (s, c) = (from + k as f64 * dt).sin_cos();
            }
            let p = c * u + s * v;
            (s, c) = (s * cd + c * sd, c * cd - s * sd);
            let x = (p.x - x0) * ipw;
            let y = (y0 - p.y) * iph;
            // ⌊t⌋ clamped to 0..=n − 1, as t's truncation clamped: the two
            // differ only for t in (−1, 0), where both clamp to 0 (and the
            // truncation is one instruction, where ⌊·⌋ may be a call).
            let index = |t: f64, n: usize| (t as isize).clamp(0, n as isize - 1) as usize;
            let j = index(y, h);
            let c0 = index(x - cols, w) / BLOCK;
            let c1 = index(x + cols, w) / BLOCK;
            let row = &mut self.spare[j * words..(j + 1) * words];
            for b in c0..=c1 {
                row[b / 64] |= 1 << (b % 64);
            }
        }
        let rows = reach as usize + 2;
        self.bits.clear();
        self.bits.resize(words * h, 0);
        for j in 0..h {
            let src = &self.spare[j * words..(j + 1) * words];
            for jj in j.saturating_sub(rows)..(j + rows + 1).min(h) {
                for (d, &b) in self.bits[jj * words..(jj + 1) * words].iter_mut().zip(src) {
                    *d |= b;
                }
            }
        }
    }

    /// Forgets what the mask was built for (it is built anew next time).
    pub fn forget(&mut self) {
        self.key = None;
    }

    /// Whether the block holding column `i` of row `j` is marked.
    #[cfg(test)]
    fn marked(&self, i: usize, j: usize) -> bool {
        let b = i / BLOCK;
        self.bits[j * self.words + b / 64] >> (b % 64) & 1 == 1
    }

    /// The columns of a..b in row `j` from the first marked block's to the
    /// last's (clipped to a..b): every marked run of [`Self::runs`] lies
    /// within it. Empty, at a, if none is marked.
    pub fn hull(&self, j: usize, (a, b): (usize, usize)) -> (usize, usize) {
        if a >= b {
            return (a, a);
        }
        let row = &self.bits[j * self.words..(j + 1) * self.words];
        let (first, last) = (a / BLOCK, (b - 1) / BLOCK);
        // The lowest marked block ≥ first, then the highest ≤ last.
        let words = &row[first / 64..=last / 64];
        let at = |k: usize| (first / 64 + k) * 64;
        let lo = words.iter().enumerate().find_map(|(k, &word)| {
            let word = word & (u64::MAX << (first.max(at(k)) - at(k)));
            (word != 0).then(|| at(k) + word.trailing_zeros() as usize)
        });
        let Some(lo) = lo.filter(|&lo| lo <= last) else {
            return (a, a);
        };
        let hi = words
            .iter()
            .enumerate()
            .rev()
            .find_map(|(k, &word)| {
                let word = word & (u64::MAX >> (63 - (last.min(at(k) + 63) - at(k))));
                (word != 0).then(|| at(k) + 63 - word.leading_zeros() as usize)
            })
            .unwrap_or(lo);
        ((lo * BLOCK).max(a), ((hi + 1) * BLOCK).min(b))
    }

    /// Splits the columns a..b of row `j` into runs of marked and unmarked
    /// blocks, in order: `f(from, to, marked)`.
    pub fn runs(&self, j: usize, (a, b): (usize, usize), mut f: impl FnMut(usize, usize, bool)) {
        if a >= b {
            return;
        }
        let row = &self.bits[j * self.words..(j + 1) * self.words];
        let end = (b - 1) / BLOCK + 1;
        let mut block = a / BLOCK;
        while block < end {
            let marked = row[block / 64] >> (block % 64) & 1 == 1;
            // The next block whose bit differs.
            let mut wi = block / 64;
            let flip = |w: u64| if marked { !w } else { w };
            let mut word = flip(row[wi]) & (u64::MAX << (block % 64));
            let next = loop {
                if word != 0 {
                    break wi * 64 + word.trailing_zeros() as usize;
                }
                wi += 1;
                if wi == row.len() {
                    break row.len() * 64;
                }
                word = flip(row[wi]);
            };
            let next = next.min(end);
            f((block * BLOCK).max(a), (next * BLOCK).min(b), marked);
            block = next;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lights() -> Vec<Vec3> {
        let mut ls = vec![
            Vec3::new(1.0, 1.0, 1.0),
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            Vec3::Y,
            Vec3::new(0.0, 1e-7, 1.0),
            Vec3::new(1e-4, 0.0, -1.0),
            Vec3::new(0.5, 0.5, -std::f32::consts::FRAC_1_SQRT_2),
            Vec3::new(89f32.to_radians().sin(), 0.0, 89f32.to_radians().cos()),
            Vec3::new(-1.0, 2.0, 0.3),
        ];
        // And a spread of directions over the sphere.
        for k in 0..24 {
            let (t, p) = (k as f32 * 0.41, k as f32 * 1.3);
            ls.push(Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos()));
        }
        ls
    }

    #[test]
    fn every_pixel_near_the_visible_terminator_is_marked() {
        // 0: what the aa terms use; 2: a margin.
        for reach in [0u32, 2] {
            every_pixel_within_reach_is_marked(reach);
        }
    }

    fn every_pixel_within_reach_is_marked(reach: u32) {
        let r = f64::from(reach);
        let mut mask = TerminatorMask::default();
        for (w, h) in [(1, 1), (7, 5), (97, 61), (256, 256), (333, 517), (512, 512)] {
            let (pw, ph) = (2.2 / w as f64, 2.2 / h as f64);
            for l in lights() {
                mask.build(l, (w, h), reach);
                let l = l.as_dvec3().normalize();
                // An independent walk: exact sin_cos, a fiftieth of a pixel
                // apart, around the whole circle.
                let axis = if l.y.abs() < 0.5 { DVec3::Y } else { DVec3::Z };
                let (u, v) = {
                    let u = l.cross(axis).normalize();
                    (u, l.cross(u))
                };
                let steps = (std::f64::consts::TAU / (0.02 * pw.min(ph))) as usize;
                for k in 0..steps {
                    let (s, c) = (k as f64 / steps as f64 * std::f64::consts::TAU).sin_cos();
                    let p = c * u + s * v;
                    if p.z < 0.0 {
                        continue;
                    }
                    let (x, y) = ((p.x + 1.1) / pw, (1.1 - p.y) / ph);
                    // Pixels whose square widened by `reach` holds the point.
                    let i0 = (x - 1.0 - r).ceil().max(0.0) as usize;
                    let i1 = ((x + r).floor() as usize).min(w - 1);
                    let j0 = (y - 1.0 - r).ceil().max(0.0) as usize;
                    let j1 = ((y + r).floor() as usize).min(h - 1);
                    for j in j0..=j1 {
                        for i in i0..=i1 {
                            assert!(mask.marked(i, j), "{w}×{h} L {l} pixel ({i}, {j})");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn the_mask_marks_a_thin_band_only() {
        let mut mask = TerminatorMask::default();
        mask.build(Vec3::new(1.0, 1.0, 1.0), (512, 512), 2);
        let marked = (0..512)
            .flat_map(|j| (0..512).map(move |i| (i, j)))
            .filter(|&(i, j)| mask.marked(i, j))
            .count();
        // The half ellipse is about 600 pixels long; its band, about 16
        // pixels wide by blocks, not much more.
        assert!(marked < 512 * 512 / 15, "{marked}");
        assert!(marked > 600 * 8, "{marked}");
    }

    #[test]
    fn runs_split_a_row_by_its_marks() {
        let mut mask = TerminatorMask::default();
        for (w, l) in [
            (1000, Vec3::new(1.0, 1.0, 1.0)),
            (61, Vec3::X),
            (600, Vec3::Z),
        ] {
            mask.build(l, (w, 97), 2);
            for j in 0..97 {
                for (a, b) in [
                    (0, w),
                    (3, w - 5),
                    (w / 2, w / 2 + 1),
                    (9, 9),
                    (w - 1, w),
                    (w / 3, 2 * w / 3 + 1),
                ] {
                    let mut at = a;
                    let mut last = None;
                    mask.runs(j, (a, b), |from, to, marked| {
                        assert_eq!(from, at, "runs are contiguous");
                        assert!(to > from && to <= b);
                        assert_ne!(last, Some(marked), "runs alternate");
                        for i in from..to {
                            assert_eq!(mask.marked(i, j), marked, "({i}, {j})");
                        }
                        (at, last) = (to, Some(marked));
                    });
                    assert_eq!(at, b.max(a), "runs cover {a}..{b}");
                    // The hull: from the first marked run's start to the
                    // last one's end.
                    let mut hull: Option<(usize, usize)> = None;
                    mask.runs(j, (a, b), |from, to, marked| {
                        if marked {
                            hull = Some((hull.map_or(from, |h| h.0), to));
                        }
                    });
                    assert_eq!(
                        mask.hull(j, (a, b)),
                        hull.unwrap_or((a, a)),
                        "{w} row {j} {a}..{b}"
                    );
                }
            }
        }
    }
}

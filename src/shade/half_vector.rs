//! The half vector H and the quantities the Phong lobe needs, computed once
//! per light and view so that the per-pixel work is free of cancellation.

use glam::{DVec3, Vec3};

/// H = (L + V)/|L + V| with two helpers for the Phong lobe.
///
/// Write L = c·H + w/2 and V = c·H − w/2, where c = |L + V|/2 = cos β (β is
/// half the angle between L and V) and w = L − V ⟂ H. Then for a unit normal
/// N = H + e (the lecture's R = 2(N·L)N − L):
///
/// - Blinn-Phong: 1 − N·H = |e|²/2
/// - Phong:       1 − R·V = 2c²·d·(2 − d) + (e·w)²/2, with d = |e|²/2
///
/// Both are sums of small, accurately known terms: no `1 − cos` is ever
/// formed from a rounded cosine, so lobes stay exact up to n = 10⁷ in f32.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfVector {
    /// The unit bisector of L and V.
    pub h: Vec3,
    /// c² = |L + V|²/4, in [0, 1].
    pub c2: f32,
    /// w = L − V.
    pub w: Vec3,
    /// False when L = −V (the light exactly behind the surface from the
    /// viewer's side): H is undefined, and no point with N·L > 0 is visible.
    pub defined: bool,
}

impl HalfVector {
    /// Computes H in f64 from f32 unit vectors and rounds once, so that the
    /// per-frame constant is the correctly rounded bisector.
    #[must_use]
    pub fn new(l: Vec3, v: Vec3) -> Self {
        // Normalised in f64: an f32 "unit" vector is only unit to ~6e-8,
        // which would shift an n = 10⁷ lobe by a visible fraction of its width.
        let (l, v) = (
            l.as_dvec3().normalize_or_zero(),
            v.as_dvec3().normalize_or_zero(),
        );
        let s = l + v;
        let len = s.length();
        match (s / len).is_finite() && len > 1e-12 {
            true => Self {
                h: (s / len).as_vec3(),
                c2: (0.25 * len * len) as f32,
                w: (l - v).as_vec3(),
                defined: true,
            },
            false => Self::undefined(l - v),
        }
    }

    /// The same in f32 only, for lights whose L changes from point to point.
    #[inline(always)]
    #[must_use]
    pub fn new_f32(l: Vec3, v: Vec3) -> Self {
        let s = l + v;
        let len2 = s.length_squared();
        let defined = len2 > 1e-12;
        let h = s * (1.0 / len2.max(1e-30).sqrt());
        Self {
            h,
            c2: 0.25 * len2,
            w: l - v,
            defined,
        }
    }

    fn undefined(w: DVec3) -> Self {
        Self {
            h: Vec3::Z,
            c2: 0.0,
            w: w.as_vec3(),
            defined: false,
        }
    }
}

/// Exactly representable unit vectors in f64, used by the tests.
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn head_on_light_bisects_to_v() {
        let hv = HalfVector::new(Vec3::Z, Vec3::Z);
        assert_eq!(hv.h, Vec3::Z);
        assert_eq!(hv.c2, 1.0);
        assert_eq!(hv.w, Vec3::ZERO);
    }

    #[test]
    fn opposite_light_has_no_half_vector() {
        assert!(!HalfVector::new(-Vec3::Z, Vec3::Z).defined);
    }
}

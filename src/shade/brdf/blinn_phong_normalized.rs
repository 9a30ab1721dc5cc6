//! Blinn-Phong made physically plausible (compare slide "Phong variant:
//! Blinn-Phong").

use super::{BrdfInput, BrdfValue};
use crate::shade::{HalfVector, blinn_phong};
use std::f32::consts::{FRAC_1_PI, PI};

/// f = kd/π + ks·c(n)·max(0, N·H)^n, with H = (L + V)/|L + V| and
///
/// ```text
/// c(n) = (n + 2)(n + 4) / (8π·(2^(−n/2) + n))
/// ```
///
/// 1. N·H is symmetric in L and V, so this is reciprocal (the lecture's
///    ks·(N·H)^n, read as a BRDF, carries a 1/(N·L) and is not).
/// 2. c(n) is the exact factor that makes the specular albedo at normal view
///    ∫ c(n)·(N·H)^n cos θi dωi equal to 1 (Giesen's derivation). At other
///    views the albedo is lower, so kd + ks ≤ 1 conserves energy.
/// 3. The popular shortcut (n + 8)/(8π) is *not* conservative: it is larger
///    than c(n) for every n > 0, and the albedo at normal view reaches
///    1.0752 at n = 9 (measured in this module's tests). The excess fades
///    for large n: (n + 8)/(8π) − c(n) → 2/(8π) while c(n) grows like n.
/// 4. 1 − N·H = |N − H|²/2 and (N·H)^n = exp(n·ln(N·H)) by [`blinn_phong()`],
///    exact up to n = 10⁷.
///
/// Precondition: N·L > 0 and N·V > 0 ([`super::Brdf::eval`] checks it).
///
/// References: F. Giesen, "The Blinn-Phong normalization zoo" (2009);
/// T. Akenine-Möller et al., *Real-Time Rendering*, 3rd ed., §7.6 (the
/// (n + 8)/(8π) approximation).
#[inline]
#[must_use]
pub fn blinn_phong_normalized(kd: f32, ks: f32, shininess: f32, input: &BrdfInput) -> BrdfValue {
    let hv = HalfVector::new_f32(input.wi, input.wo);
    let lobe = blinn_phong(input.n, &hv, shininess);
    BrdfValue {
        diffuse: kd * FRAC_1_PI,
        specular: ks * blinn_phong_normalization(shininess) * lobe,
    }
}

/// c(n) = (n + 2)(n + 4) / (8π·(2^(−n/2) + n)), for n in [0, 10⁷].
///
/// c(0) = 1/π (the lobe is then 1 everywhere: Lambert); c(n) ≈ (n + 6)/(8π)
/// for large n. A per-material constant: compute it once per frame.
#[inline]
#[must_use]
pub fn blinn_phong_normalization(shininess: f32) -> f32 {
    let n = shininess;
    (n + 2.0) * (n + 4.0) / (8.0 * PI * ((-0.5 * n).exp2() + n))
}

/// f = kd/π + ks·(n + 8)/(8π)·max(0, N·H)^n: the normalisation most texts
/// give (Akenine-Möller et al., *Real-Time Rendering*, §7.6) and the one the
/// lab's `blinn-phong-normalized` uses, as the course spells it.
///
/// It is an approximation of the exact factor c(n) of
/// [`blinn_phong_normalized()`] and always larger: at normal view the
/// specular albedo is (n + 8)/(8π·c(n)), 1.0752 at n = 9, 1.018 at n = 100,
/// 1.002 at n = 1000 (measured in this module's tests). Use
/// `blinn-phong-conserving` where energy must not grow.
#[inline]
#[must_use]
pub fn blinn_phong_rtr(kd: f32, ks: f32, shininess: f32, input: &BrdfInput) -> BrdfValue {
    let hv = HalfVector::new_f32(input.wi, input.wo);
    let lobe = blinn_phong(input.n, &hv, shininess);
    BrdfValue {
        diffuse: kd * FRAC_1_PI,
        specular: ks * (shininess + 8.0) / (8.0 * PI) * lobe,
    }
}

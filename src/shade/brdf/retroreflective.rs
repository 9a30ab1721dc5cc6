//! Retroreflection: the highway marker of slide "BRDF Q".

use super::{BrdfInput, BrdfValue};
use crate::shade::pow_1m;
use std::f32::consts::{FRAC_1_PI, PI};

/// A diffuse base plus a lobe around the direction *back toward the light*:
///
/// ```text
/// f = ρ/π · (1 − w)  +  w · (m + 2)/(2π) · max(0, ωi·ωo)^m
/// ```
///
/// A mirror sends light to the mirror direction R; a retroreflector (glass
/// beads, corner cubes in road markers and cat's eyes) sends it back the way
/// it came, so the marker shines for a driver whose headlights sit next to
/// their eyes. Its goniometric diagram is a lobe pointing at the light,
/// whatever the angle of incidence.
///
/// 1. ωi·ωo is symmetric: reciprocal.
/// 2. The lobe is the normalised Phong lobe with its axis at ωi instead of R;
///    (m + 2)/(2π) makes its albedo exactly 1 at normal incidence and less
///    elsewhere (the horizon cuts it), so the albedo is at most
///    (1 − w)ρ + w ≤ 1.
/// 3. 1 − ωi·ωo = |ωi − ωo|²/2 is formed without cancellation and raised to
///    m as exp(m·ln(ωi·ωo)) by [`pow_1m()`], exact up to m = 10⁷. As in the
///    lecture's shader, m = 0 gives a lobe of 1 everywhere.
///
/// Precondition: N·ωi > 0 and N·ωo > 0 ([`super::Brdf::eval`] checks it).
///
/// Reference: the lobe is Lafortune & Willems' normalised Phong lobe (1994);
/// retroreflective BRDFs of this shape are discussed by L. Neumann,
/// A. Neumann & L. Szirmay-Kalos, "Reflectance models with fast importance
/// sampling", Computer Graphics Forum 18(4), 1999.
#[inline]
#[must_use]
pub fn retroreflective(albedo: f32, weight: f32, exponent: f32, input: &BrdfInput) -> BrdfValue {
    let d = 0.5 * (input.wi - input.wo).length_squared();
    let lobe = pow_1m(d, exponent);
    BrdfValue {
        diffuse: albedo * FRAC_1_PI * (1.0 - weight),
        specular: weight * (exponent + 2.0) / (2.0 * PI) * lobe,
    }
}

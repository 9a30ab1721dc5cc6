//! Phong made physically plausible: the lobe normalised so that it conserves
//! energy (compare slide "Phong model—plots").

use super::{BrdfInput, BrdfValue};
use crate::shade::{HalfVector, phong};
use std::f32::consts::{FRAC_1_PI, PI};

/// f = kd/π + ks·(n + 2)/(2π)·max(0, R·V)^n, with R = 2(N·L)N − L.
///
/// 1. R·V = 2(N·L)(N·V) − L·V is symmetric in L and V, so, unlike the
///    lecture's ks·(R·V)^n (which, read as a BRDF, carries a 1/(N·L)), this
///    is reciprocal.
/// 2. ∫ cos^n θ · cos θ dω over the hemisphere is 2π/(n + 2). So at normal
///    view, where R·V = cos θi, the factor (n + 2)/(2π) makes the specular
///    albedo exactly ks; at other views the horizon cuts the lobe, so it is
///    less. kd + ks ≤ 1 therefore conserves energy.
/// 3. 1 − R·V is formed without cancellation and raised to n as
///    exp(n·ln(R·V)) by [`phong()`], exact up to n = 10⁷.
///
/// Precondition: N·L > 0 and N·V > 0 ([`super::Brdf::eval`] checks it).
///
/// Reference: E. Lafortune & Y. Willems, "Using the modified Phong reflectance
/// model for physically based rendering", KU Leuven CW 197 (1994).
#[inline]
#[must_use]
pub fn phong_normalized(kd: f32, ks: f32, shininess: f32, input: &BrdfInput) -> BrdfValue {
    let hv = HalfVector::new_f32(input.wi, input.wo);
    let lobe = phong(input.n, &hv, shininess);
    BrdfValue {
        diffuse: kd * FRAC_1_PI,
        specular: ks * (shininess + 2.0) / (2.0 * PI) * lobe,
    }
}

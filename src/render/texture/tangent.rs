//! The lab sphere's texture parametrisation and its tangent frame.
//!
//! The pole axis is y (the lab view has y up), so the poles are (0, ±1, 0).
//! With longitude φ = atan2(x, z) (0 facing the viewer, growing toward +x)
//! and latitude λ = asin(y):
//!
//! * u = φ / 2π, wrapped into [0, 1) (u = 0 is the meridian through +z);
//! * v = ½ + λ / π ∈ [0, 1]: v = 0 at the south pole, v = 1 at the north
//!   pole, so image row 0 (the top) is the north — the equirectangular
//!   ("latitude–longitude") map, with v growing upward as OpenGL's t does.
//!
//! The tangent frame is T = ∂p/∂u / |∂p/∂u| (east), B = N × T (north, the
//! direction of ∂p/∂v), N = p: right-handed and orthonormal. |∂p/∂u| =
//! 2π·cos λ vanishes at the poles, so there T is *chosen*: the limit along
//! the meridian u = 0, T = (1, 0, 0). The frame is then finite and
//! orthonormal everywhere, but it spins once around each pole — which is why
//! heights are never differentiated in (u, v) near a pole (see `height.rs`).

use glam::{Vec2, Vec3};
use std::f32::consts::{PI, TAU};

/// Below this horizontal radius √(x² + z²) a point counts as a pole, where
/// longitude is undefined and T is taken as (1, 0, 0).
const POLE_RADIUS: f32 = 1e-12;

/// The texture coordinates (u, v) of a point on (or a direction toward) the
/// unit sphere: u = atan2(x, z)/2π wrapped into [0, 1), v = ½ + asin(y)/π.
/// At the poles u = 0. The zero vector maps to (0, ½).
#[must_use]
pub fn sphere_uv(p: Vec3) -> Vec2 {
    let Some(p) = p.try_normalize() else {
        return Vec2::new(0.0, 0.5);
    };
    let r = p.x.hypot(p.z);
    let u = if r < POLE_RADIUS {
        0.0
    } else {
        let u = p.x.atan2(p.z) / TAU;
        let u = u.rem_euclid(1.0);
        // rem_euclid of a tiny negative rounds to 1.0 itself.
        if u >= 1.0 { 0.0 } else { u }
    };
    let v = 0.5 + p.y.clamp(-1.0, 1.0).asin() / PI;
    Vec2::new(u, v.clamp(0.0, 1.0))
}

/// The point of the unit sphere with texture coordinates (u, v): the inverse
/// of [`sphere_uv`], p = (sin φ cos λ, sin λ, cos φ cos λ) with φ = 2πu,
/// λ = π(v − ½).
#[must_use]
pub fn sphere_point(uv: Vec2) -> Vec3 {
    let phi = f64::from(uv.x) * std::f64::consts::TAU;
    let lat = std::f64::consts::PI * (f64::from(uv.y.clamp(0.0, 1.0)) - 0.5);
    Vec3::new(
        (phi.sin() * lat.cos()) as f32,
        lat.sin() as f32,
        (phi.cos() * lat.cos()) as f32,
    )
}

/// The tangent frame (T, B, N) at a point of the unit sphere: T east
/// (∂p/∂u normalised), B = N × T north (along ∂p/∂v), N = p/|p|.
///
/// T = (z, 0, −x)/√(x² + z²), computed without trigonometry; at the poles
/// (and for the zero vector, where N is taken as +y) T = (1, 0, 0), the limit
/// along the meridian u = 0. Always finite and orthonormal.
#[must_use]
pub fn sphere_tangent_frame(p: Vec3) -> (Vec3, Vec3, Vec3) {
    let n = p.try_normalize().unwrap_or(Vec3::Y);
    let r = n.x.hypot(n.z);
    let t = if r < POLE_RADIUS {
        Vec3::X
    } else {
        Vec3::new(n.z / r, 0.0, -n.x / r)
    };
    (t, n.cross(t), n)
}

/// The frame (T', B', N) for a shading normal N that need not equal the
/// sphere's p/|p| (an interpolated or face normal): the sphere's T made
/// orthogonal to N by Gram–Schmidt, B' = N × T'. Falls back to the sphere's
/// B when T is (nearly) parallel to N. N is normalised; a zero N gives the
/// sphere's own frame.
#[must_use]
pub fn shading_frame(p: Vec3, n: Vec3) -> (Vec3, Vec3, Vec3) {
    let (t, b, n_sphere) = sphere_tangent_frame(p);
    let n = n.try_normalize().unwrap_or(n_sphere);
    let t = (t - t.dot(n) * n)
        .try_normalize()
        .or_else(|| (n.cross(b)).try_normalize())
        .unwrap_or_else(|| n.any_orthonormal_vector());
    (t, n.cross(t), n)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_orthonormal(t: Vec3, b: Vec3, n: Vec3) {
        for (name, v) in [("t", t), ("b", b), ("n", n)] {
            assert!(v.is_finite(), "{name} = {v}");
            assert!((v.length() - 1.0).abs() < 1e-6, "|{name}| = {}", v.length());
        }
        assert!(t.dot(b).abs() < 1e-6 && t.dot(n).abs() < 1e-6 && b.dot(n).abs() < 1e-6);
        assert!((t.cross(b) - n).length() < 1e-6, "right-handed");
    }

    #[test]
    fn uv_of_landmarks() {
        let close = |a: Vec2, b: Vec2| (a - b).abs().max_element() < 1e-6;
        assert!(close(sphere_uv(Vec3::Z), Vec2::new(0.0, 0.5)));
        assert!(close(sphere_uv(Vec3::X), Vec2::new(0.25, 0.5)));
        assert!(close(sphere_uv(-Vec3::Z), Vec2::new(0.5, 0.5)));
        assert!(close(sphere_uv(-Vec3::X), Vec2::new(0.75, 0.5)));
        assert_eq!(sphere_uv(Vec3::Y), Vec2::new(0.0, 1.0));
        assert_eq!(sphere_uv(-Vec3::Y), Vec2::new(0.0, 0.0));
        // Just west of the u = 0 meridian u is just below 1, never 1.
        let u = sphere_uv(Vec3::new(-1e-9, 0.0, 1.0)).x;
        assert!((0.0..1.0).contains(&u), "u = {u}");
    }

    #[test]
    fn sphere_point_inverts_sphere_uv() {
        for j in 1..20 {
            for i in 0..40 {
                let uv = Vec2::new(i as f32 / 40.0, j as f32 / 20.0);
                let back = sphere_uv(sphere_point(uv));
                assert!((back - uv).abs().max_element() < 1e-5, "{uv} → {back}");
            }
        }
    }

    /// T is ∂p/∂u normalised and B is ∂p/∂v normalised (central differences,
    /// h = 1e-3, tolerance 1e-4 on the unit vectors), away from the poles.
    #[test]
    fn frame_follows_the_parametrisation() {
        let h = 1e-3;
        for j in 1..10 {
            for i in 0..12 {
                let uv = Vec2::new(i as f32 / 12.0 + 0.01, j as f32 / 10.0);
                let p = sphere_point(uv);
                let (t, b, n) = sphere_tangent_frame(p);
                let du =
                    (sphere_point(uv + Vec2::X * h) - sphere_point(uv - Vec2::X * h)).normalize();
                let dv =
                    (sphere_point(uv + Vec2::Y * h) - sphere_point(uv - Vec2::Y * h)).normalize();
                assert!((t - du).length() < 1e-4, "T at {uv}: {t} vs {du}");
                assert!((b - dv).length() < 1e-4, "B at {uv}: {b} vs {dv}");
                assert_orthonormal(t, b, n);
            }
        }
    }

    #[test]
    fn frame_is_finite_and_orthonormal_at_the_poles() {
        for p in [Vec3::Y, -Vec3::Y, Vec3::new(1e-20, 1.0, -1e-20), Vec3::ZERO] {
            let (t, b, n) = sphere_tangent_frame(p);
            assert_orthonormal(t, b, n);
        }
        let (t, b, _) = sphere_tangent_frame(Vec3::Y);
        assert_eq!((t, b), (Vec3::X, -Vec3::Z), "the u = 0 meridian's limit");
    }

    #[test]
    fn shading_frame_is_orthonormal_for_any_normal() {
        let p = Vec3::new(0.3, 0.5, 0.8).normalize();
        for n in [p, Vec3::X, Vec3::Y, Vec3::new(0.2, -0.9, 0.1), Vec3::ZERO] {
            let (t, b, nn) = shading_frame(p, n);
            assert_orthonormal(t, b, nn);
        }
    }
}

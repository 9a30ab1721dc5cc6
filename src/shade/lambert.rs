//! Lambert's cosine law (slides "Diffuse reflection", "Lambertian shading").

use glam::Vec3;

/// The diffuse factor max(0, N·L).
///
/// Light per unit area is proportional to cos θ = N·L: a face turned 60° away
/// from the light intercepts half of it. The result does not depend on V:
/// a Lambertian surface looks the same from every viewpoint.
#[inline(always)]
#[must_use]
pub fn lambert(n: Vec3, l: Vec3) -> f32 {
    n.dot(l).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosine_law() {
        assert_eq!(lambert(Vec3::Z, Vec3::Z), 1.0, "normal incidence");
        let sixty = Vec3::new(60f32.to_radians().sin(), 0.0, 60f32.to_radians().cos());
        assert!(
            (lambert(Vec3::Z, sixty) - 0.5).abs() < 1e-7,
            "60° gives half"
        );
        assert_eq!(lambert(Vec3::Z, -Vec3::Z), 0.0, "no light from behind");
    }
}

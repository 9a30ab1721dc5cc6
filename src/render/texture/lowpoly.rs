//! A low-polygon sphere and the normal map that makes it look smooth.
//!
//! The lecture's 500-triangle mesh with a normal map shades like the 4M
//! original because each texel carries the original's normal, written in the
//! tangent frame of the *flat* face it lies on. Here the "original" is the
//! true unit sphere, whose normal at a point is the point's direction, and
//! the low-poly mesh is the UV sphere: `slices` meridians × `stacks`
//! latitude bands of planar quads (triangles at the poles), vertices on the
//! unit sphere, pole axis y as in [`super::sphere_uv`].
//!
//! Texture coordinates on the mesh are those of the central projection,
//! uv(q) = sphere_uv(q/|q|), so the baked texel of direction d belongs to the
//! face the ray from the centre along d meets, and stores d in that face's
//! frame (T_f, B_f, N_f). Bilinear filtering mixes texels of neighbouring
//! faces within one texel of an edge, whose frames differ by the dihedral
//! angle; that thin seam is the price of tangent-space storage.

use super::{GreenAxis, NormalMap, TextureError, check_size, sphere_point, sphere_uv};
use glam::{DVec3, Vec2, Vec3};

/// One planar face: outward unit normal, plane offset (n·q = d on the face,
/// n·q ≤ d inside), and its tangent frame.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Face {
    normal: DVec3,
    offset: f64,
    tangent: DVec3,
    bitangent: DVec3,
}

/// A UV sphere of flat faces inscribed in the unit sphere.
#[derive(Debug, Clone, PartialEq)]
pub struct LowPolySphere {
    slices: usize,
    stacks: usize,
    faces: Vec<Face>,
}

/// Where an orthographic view ray meets the low-poly sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaceHit {
    /// The point on the face.
    pub point: Vec3,
    /// Index of the face, `stack * slices + slice`.
    pub face: usize,
    /// The face's flat outward normal N_f (flat shading uses it).
    pub normal: Vec3,
    /// The face's tangent T_f (east, along its latitude edges).
    pub tangent: Vec3,
    /// B_f = N_f × T_f.
    pub bitangent: Vec3,
}

impl LowPolySphere {
    /// `slices` ∈ 3..=256 meridians and `stacks` ∈ 2..=256 latitude bands.
    pub fn new(slices: usize, stacks: usize) -> Result<Self, TextureError> {
        if !(3..=256).contains(&slices) {
            return Err(TextureError::Parameter {
                name: "low-poly slices",
                expected: "an integer in 3..=256",
                got: slices.to_string(),
            });
        }
        if !(2..=256).contains(&stacks) {
            return Err(TextureError::Parameter {
                name: "low-poly stacks",
                expected: "an integer in 2..=256",
                got: stacks.to_string(),
            });
        }
        let vertex = |i: usize, j: usize| {
            let phi = std::f64::consts::TAU * i as f64 / slices as f64;
            let lat = std::f64::consts::PI * (j as f64 / stacks as f64 - 0.5);
            DVec3::new(phi.sin() * lat.cos(), lat.sin(), phi.cos() * lat.cos())
        };
        let mut faces = Vec::with_capacity(slices * stacks);
        for j in 0..stacks {
            for i in 0..slices {
                let (a, b) = (vertex(i, j), vertex(i + 1, j));
                let (c, d) = (vertex(i + 1, j + 1), vertex(i, j + 1));
                // The quad is planar by symmetry about its mid-meridian; at a
                // pole two corners coincide and the diagonals span the triangle.
                let mut normal = (c - a).cross(d - b).normalize();
                if normal.dot(a + b + c + d) < 0.0 {
                    normal = -normal;
                }
                let mid = std::f64::consts::TAU * (i as f64 + 0.5) / slices as f64;
                let tangent = DVec3::new(mid.cos(), 0.0, -mid.sin());
                faces.push(Face {
                    normal,
                    offset: normal.dot(if j == 0 { c } else { a }),
                    tangent,
                    bitangent: normal.cross(tangent),
                });
            }
        }
        Ok(Self {
            slices,
            stacks,
            faces,
        })
    }

    #[must_use]
    pub fn face_count(&self) -> usize {
        self.faces.len()
    }

    fn hit(&self, face: usize, point: DVec3) -> FaceHit {
        let f = &self.faces[face];
        FaceHit {
            point: point.as_vec3(),
            face,
            normal: f.normal.as_vec3(),
            tangent: f.tangent.as_vec3(),
            bitangent: f.bitangent.as_vec3(),
        }
    }

    /// The face met by the ray from the centre along `dir`: for a convex
    /// polyhedron around the origin, the face plane reached first, i.e. the
    /// largest (N_f·d)/d_f. `None` for a zero or non-finite `dir`.
    #[must_use]
    pub fn face_toward(&self, dir: Vec3) -> Option<FaceHit> {
        let d = dir.as_dvec3().try_normalize()?;
        let (k, best) = self
            .faces
            .iter()
            .map(|f| f.normal.dot(d) / f.offset)
            .enumerate()
            .fold(
                (0, f64::NEG_INFINITY),
                |acc, (k, r)| if r > acc.1 { (k, r) } else { acc },
            );
        (best > 0.0).then(|| self.hit(k, d / best))
    }

    /// The front hit of the orthographic view ray through image point
    /// (x, y), travelling along −z: convex clipping, the ray enters at the
    /// latest front-facing plane and leaves at the earliest back-facing one.
    #[must_use]
    pub fn intersect_ortho(&self, x: f64, y: f64) -> Option<FaceHit> {
        let origin = DVec3::new(x, y, 2.0);
        let (mut t_in, mut face_in, mut t_out) = (f64::NEG_INFINITY, None, f64::INFINITY);
        for (k, f) in self.faces.iter().enumerate() {
            let along = -f.normal.z; // N_f · (0, 0, −1)
            let gap = f.offset - f.normal.dot(origin);
            if along < 0.0 {
                let t = gap / along;
                if t > t_in {
                    (t_in, face_in) = (t, Some(k));
                }
            } else if along > 0.0 {
                t_out = t_out.min(gap / along);
            } else if gap < 0.0 {
                return None;
            }
        }
        let face = face_in?;
        (t_in <= t_out).then(|| self.hit(face, origin - DVec3::Z * t_in))
    }

    /// Bakes the size×size tangent-space normal map (OpenGL +Y) that makes
    /// this mesh shade like the true sphere: texel (u, v) stores the sphere
    /// normal d = sphere_point(u, v) in the frame of the face toward d.
    pub fn bake_normal_map(&self, size: usize) -> Result<NormalMap, TextureError> {
        check_size("normal map size", size, size)?;
        let mut texels = Vec::with_capacity(size * size);
        for j in 0..size {
            for i in 0..size {
                let uv = Vec2::new(
                    (i as f32 + 0.5) / size as f32,
                    1.0 - (j as f32 + 0.5) / size as f32,
                );
                let d = sphere_point(uv);
                let n = match self.face_toward(d) {
                    Some(h) => Vec3::new(d.dot(h.tangent), d.dot(h.bitangent), d.dot(h.normal)),
                    None => Vec3::Z,
                };
                texels.push(n);
            }
        }
        NormalMap::new(size, size, texels, GreenAxis::Up)
    }

    /// The shading normal at a hit with a normal map made for this mesh:
    /// normalize(x·T_f + y·B_f + z·N_f), (x, y, z) the map at uv(point).
    #[must_use]
    pub fn mapped_normal(hit: &FaceHit, map: &NormalMap) -> Vec3 {
        // `sample` returns +Y along B whatever the map's convention.
        let m = map.sample(sphere_uv(hit.point));
        (m.x * hit.tangent + m.y * hit.bitangent + m.z * hit.normal)
            .try_normalize()
            .unwrap_or(hit.normal)
    }

    #[must_use]
    pub fn slices(&self) -> usize {
        self.slices
    }

    #[must_use]
    pub fn stacks(&self) -> usize {
        self.stacks
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faces_are_planar_and_the_mesh_is_inscribed() {
        let mesh = LowPolySphere::new(8, 6).unwrap();
        assert_eq!(mesh.face_count(), 48);
        for f in &mesh.faces {
            assert!((f.normal.length() - 1.0).abs() < 1e-12);
            assert!(
                f.normal.dot(f.tangent).abs() < 1e-12,
                "T_f lies in the face"
            );
            assert!(
                f.offset > 0.0 && f.offset < 1.0,
                "the face is inside the unit sphere"
            );
        }
        // Every vertex is on or inside every face plane (convexity).
        for j in 0..=6 {
            for i in 0..8 {
                let q = sphere_point(Vec2::new(i as f32 / 8.0, j as f32 / 6.0)).as_dvec3();
                for f in &mesh.faces {
                    assert!(f.normal.dot(q) <= f.offset + 1e-6);
                }
            }
        }
    }

    /// The orthographic hit lies on its face's plane, inside the unit sphere,
    /// and agrees with the face met from the centre toward the hit.
    #[test]
    fn orthographic_hits_are_consistent() {
        let mesh = LowPolySphere::new(8, 6).unwrap();
        let mut hits = 0;
        for j in 0..41 {
            for i in 0..41 {
                let (x, y) = (-1.0 + 0.05 * f64::from(i), -1.0 + 0.05 * f64::from(j));
                let Some(hit) = mesh.intersect_ortho(x, y) else {
                    continue;
                };
                hits += 1;
                assert!(hit.point.length() <= 1.0 + 1e-6);
                assert!((hit.point.x as f64 - x).abs() < 1e-6);
                let f = mesh.faces[hit.face];
                assert!((f.normal.dot(hit.point.as_dvec3()) - f.offset).abs() < 1e-6);
                let radial = mesh.face_toward(hit.point).unwrap();
                let on_edge = mesh
                    .faces
                    .iter()
                    .filter(|g| (g.normal.dot(hit.point.as_dvec3()) - g.offset).abs() < 1e-5)
                    .count()
                    > 1;
                assert!(radial.face == hit.face || on_edge);
            }
        }
        assert!(
            hits > 900,
            "the polygon covers most of the unit disc: {hits}"
        );
        // The silhouette is the 12-gon of the φ = ±90° meridians' vertices
        // (every 30°); between two of them it is cos 15° ≈ 0.966 from the centre.
        let a = 15f64.to_radians();
        assert!(
            mesh.intersect_ortho(0.99 * a.cos(), 0.99 * a.sin())
                .is_none()
        );
        assert!(
            mesh.intersect_ortho(0.95 * a.cos(), 0.95 * a.sin())
                .is_some()
        );
    }

    /// With its baked 256² map the 48-face sphere shades with the true
    /// sphere's normal: within 0.01 where the 2×2 texel footprint is inside
    /// one face (measured 3.8e-5); flat shading is off by up to half the
    /// facet angle (measured 0.454). On the seams, where bilinear filtering
    /// mixes texels of two faces' frames, the error reaches the flat one's
    /// size, on 6.7 % of the sample points (asserted < 10 %).
    #[test]
    fn normal_map_makes_the_low_poly_sphere_shade_like_the_true_one() {
        let mesh = LowPolySphere::new(8, 6).unwrap();
        let map = mesh.bake_normal_map(256).unwrap();
        let (mut worst_inside, mut worst_any, mut worst_flat) = (0.0f32, 0.0f32, 0.0f32);
        let (mut seam, mut total) = (0usize, 0usize);
        for j in 0..81 {
            for i in 0..81 {
                let (x, y) = (-0.9 + 0.0225 * f64::from(i), -0.9 + 0.0225 * f64::from(j));
                let Some(hit) = mesh.intersect_ortho(x, y) else {
                    continue;
                };
                let truth = hit.point.normalize();
                let err = (LowPolySphere::mapped_normal(&hit, &map) - truth).length();
                worst_any = worst_any.max(err);
                total += 1;
                seam += usize::from(err > 0.01);
                worst_flat = worst_flat.max((hit.normal - truth).length());
                // Texel footprint: the four neighbours' directions, one texel away.
                let uv = sphere_uv(truth);
                let step = 1.0 / 256.0;
                let same_face = [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)]
                    .iter()
                    .all(|&(du, dv)| {
                        let d = sphere_point(uv + Vec2::new(du * step, dv * step));
                        mesh.face_toward(d).is_some_and(|h| h.face == hit.face)
                    });
                if same_face {
                    worst_inside = worst_inside.max(err);
                }
            }
        }
        let frac = seam as f64 / total as f64;
        println!(
            "inside faces {worst_inside:.2e}, anywhere {worst_any:.3} ({:.1} % > 0.01), flat {worst_flat:.3}",
            100.0 * frac
        );
        assert!(frac < 0.1, "{frac}");
        assert!(worst_inside < 0.01, "{worst_inside}");
        assert!(worst_flat > 0.2, "{worst_flat}");
    }
}

//! Tessellated unit spheres: the latitude–longitude ("uv") sphere and the
//! subdivided icosahedron, each a closed triangle mesh wound counter-clockwise
//! as seen from outside, with vertex normals N = P (the exact sphere's normal
//! at every vertex).

use glam::{DVec3, Mat3, Vec3};
use std::collections::HashMap;
use std::fmt;
use std::str::FromStr;

/// The largest `uv:N`: N(N − 2) = 1 046 528 triangles.
pub const MAX_UV_SEGMENTS: u32 = 1024;
/// The largest `ico:N`: 20·4⁸ = 1 310 720 triangles.
pub const MAX_ICO_LEVEL: u32 = 8;

/// Which tessellation of the unit sphere.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MeshKind {
    /// `uv:N`: N longitude segments and N/2 latitude bands, N even in
    /// 4..=[`MAX_UV_SEGMENTS`]. The poles (on ±y) are single vertices, so
    /// V = 2 + N(N/2 − 1), F = N(N − 2), E = 3F/2; `uv:4` is the octahedron.
    Uv(u32),
    /// `ico:N`: the icosahedron subdivided N times (each triangle into four,
    /// new vertices pushed out to the sphere), N in 0..=[`MAX_ICO_LEVEL`]:
    /// F = 20·4^N, V = 10·4^N + 2, E = 30·4^N.
    Ico(u32),
    /// `cube`: the lecture's cube (its WebGL listing is "PointLightedCube"),
    /// half-side [`CUBE_HALF`] so it fits the view from any side; each face
    /// has its own four vertices with the face normal, so every shading
    /// mode shows flat faces, as a cube has.
    Cube,
}

/// Half the side of the `cube` mesh.
pub const CUBE_HALF: f32 = 0.6;

/// Why a mesh could not be built or used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// The text names no mesh.
    #[error(
        "mesh '{0}': expected uv:N (N even, 4 to {MAX_UV_SEGMENTS}), ico:N (N from 0 to {MAX_ICO_LEVEL}) or cube"
    )]
    Spec(String),
    /// `uv:N` with N odd or out of range.
    #[error("mesh uv:{0}: expected uv:N with N even, 4 to {MAX_UV_SEGMENTS} longitude segments")]
    UvSegments(u32),
    /// `ico:N` with N too large.
    #[error(
        "mesh ico:{0}: expected ico:N with N from 0 to {MAX_ICO_LEVEL} subdivisions (20·4^N triangles)"
    )]
    IcoLevel(u32),
    /// The normal matrix sends a vertex normal to zero or to a non-finite vector.
    #[error(
        "normal_matrix maps the normal of vertex {index} to {got}: expected an invertible, finite matrix"
    )]
    DegenerateNormal { index: usize, got: Vec3 },
    /// The mesh breaks an invariant (lengths, indices, finiteness).
    #[error("mesh: {0}")]
    Invalid(String),
}

impl fmt::Display for MeshKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshKind::Uv(n) => write!(f, "uv:{n}"),
            MeshKind::Ico(n) => write!(f, "ico:{n}"),
            MeshKind::Cube => f.write_str("cube"),
        }
    }
}

impl MeshKind {
    /// Checks the parameter; the error names the form expected.
    pub fn validate(self) -> Result<(), MeshError> {
        match self {
            MeshKind::Uv(n) if !(4..=MAX_UV_SEGMENTS).contains(&n) || n % 2 != 0 => {
                Err(MeshError::UvSegments(n))
            }
            MeshKind::Ico(n) if n > MAX_ICO_LEVEL => Err(MeshError::IcoLevel(n)),
            _ => Ok(()),
        }
    }
}

impl FromStr for MeshKind {
    type Err = MeshError;
    /// `uv:N` or `ico:N`, e.g. `uv:16`, `ico:3`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let spec = || MeshError::Spec(s.to_string());
        if s.trim() == "cube" {
            return Ok(MeshKind::Cube);
        }
        let (name, n) = s.split_once(':').ok_or_else(spec)?;
        // Parse as u64 so "ico:99999999999" is reported as out of range,
        // not as unreadable.
        let n: u64 = n.trim().parse().map_err(|_| spec())?;
        let n = u32::try_from(n).unwrap_or(u32::MAX);
        let kind = match name.trim() {
            "uv" => MeshKind::Uv(n),
            "ico" => MeshKind::Ico(n),
            _ => return Err(spec()),
        };
        kind.validate()?;
        Ok(kind)
    }
}

/// The cube: six faces of four vertices each, wound counter-clockwise
/// from outside, normals along the face's axis.
fn cube() -> Mesh {
    let mut mesh = Mesh {
        positions: Vec::with_capacity(24),
        normals: Vec::with_capacity(24),
        triangles: Vec::with_capacity(12),
    };
    for axis in 0..3 {
        for sign in [1.0f32, -1.0] {
            let mut n = Vec3::ZERO;
            n[axis] = sign;
            // Two directions in the face with a × b = n, so the corners
            // c ± a ± b go round counter-clockwise seen from outside.
            let mut a = Vec3::ZERO;
            a[(axis + 1) % 3] = 1.0;
            let b = n.cross(a);
            let base = mesh.positions.len() as u32;
            for (s, t) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                mesh.positions.push((n + a * s + b * t) * CUBE_HALF);
                mesh.normals.push(n);
            }
            mesh.triangles.push([base, base + 1, base + 2]);
            mesh.triangles.push([base, base + 2, base + 3]);
        }
    }
    mesh
}

/// An indexed triangle mesh.
///
/// Invariants ([`Mesh::validate`]): `normals.len() == positions.len()`, every
/// index < `positions.len()`, all numbers finite. Triangles are wound
/// counter-clockwise as seen from outside, so (P₁ − P₀) × (P₂ − P₀) points out.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    /// Unit vertex normals, the ones Gouraud lights and Phong interpolates.
    pub normals: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
}

impl Mesh {
    /// The unit sphere tessellated as `kind` says, vertex normals = positions
    /// (or the cube, with face normals).
    pub fn sphere(kind: MeshKind) -> Result<Mesh, MeshError> {
        kind.validate()?;
        if kind == MeshKind::Cube {
            return Ok(cube());
        }
        let (positions, triangles) = match kind {
            MeshKind::Uv(n) => uv_sphere(n),
            MeshKind::Ico(n) => ico_sphere(n),
            MeshKind::Cube => unreachable!("handled above"),
        };
        let positions: Vec<Vec3> = positions.into_iter().map(DVec3::as_vec3).collect();
        Ok(Mesh {
            normals: positions.clone(),
            positions,
            triangles,
        })
    }

    /// The mesh with positions mapped by `model` and normals by
    /// `normal_matrix` (for a non-uniform scale this is (M⁻¹)ᵀ, see
    /// [`Mesh::normal_matrix`]) and renormalised. A mirroring `model`
    /// (det < 0) would turn the winding inside out, so the triangles are
    /// rewound to stay counter-clockwise from outside.
    pub fn transformed(&self, model: Mat3, normal_matrix: Mat3) -> Result<Mesh, MeshError> {
        let normals = self
            .normals
            .iter()
            .enumerate()
            .map(|(index, &n)| {
                let got = normal_matrix * n;
                got.try_normalize()
                    .ok_or(MeshError::DegenerateNormal { index, got })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let flip = model.determinant() < 0.0;
        Ok(Mesh {
            positions: self.positions.iter().map(|&p| model * p).collect(),
            normals,
            triangles: self
                .triangles
                .iter()
                .map(|&[a, b, c]| if flip { [a, c, b] } else { [a, b, c] })
                .collect(),
        })
    }

    /// The matrix that maps normals when positions are mapped by `model`:
    /// (M⁻¹)ᵀ, the lecture's `normalMat`. `None` when `model` is singular.
    #[must_use]
    pub fn normal_matrix(model: Mat3) -> Option<Mat3> {
        let det = model.determinant();
        (det.is_finite() && det != 0.0).then(|| model.inverse().transpose())
    }

    /// The unit normal of the triangle's plane, (P₁ − P₀) × (P₂ − P₀)
    /// normalised (outward for the winding above), in f64; `None` for a
    /// zero-area triangle or an index out of range.
    #[must_use]
    pub fn face_normal(&self, triangle: usize) -> Option<DVec3> {
        let [a, b, c] = self.triangle_positions(triangle)?;
        (b - a).cross(c - a).try_normalize()
    }

    /// The three corners of a triangle, in f64.
    #[must_use]
    pub fn triangle_positions(&self, triangle: usize) -> Option<[DVec3; 3]> {
        let t = self.triangles.get(triangle)?;
        let p = |k: usize| Some(self.positions.get(t[k] as usize)?.as_dvec3());
        Some([p(0)?, p(1)?, p(2)?])
    }

    /// Checks the invariants; the message says what is wrong and where.
    pub fn validate(&self) -> Result<(), MeshError> {
        let n = self.positions.len();
        if self.normals.len() != n {
            return Err(MeshError::Invalid(format!(
                "{} normals for {n} positions: expected one normal per position",
                self.normals.len()
            )));
        }
        if u32::try_from(n).is_err() {
            return Err(MeshError::Invalid(format!(
                "{n} vertices: expected at most {}",
                u32::MAX
            )));
        }
        if u32::try_from(self.triangles.len()).is_err() {
            return Err(MeshError::Invalid(format!(
                "{} triangles: expected at most {}",
                self.triangles.len(),
                u32::MAX
            )));
        }
        if let Some(i) = self.positions.iter().position(|p| !p.is_finite()) {
            return Err(MeshError::Invalid(format!(
                "position {i} is {}: expected finite",
                self.positions[i]
            )));
        }
        if let Some(i) = self.normals.iter().position(|p| !p.is_finite()) {
            return Err(MeshError::Invalid(format!(
                "normal {i} is {}: expected finite",
                self.normals[i]
            )));
        }
        if let Some(t) = self
            .triangles
            .iter()
            .position(|t| t.iter().any(|&k| k as usize >= n))
        {
            return Err(MeshError::Invalid(format!(
                "triangle {t} is {:?}: expected indices below {n}",
                self.triangles[t]
            )));
        }
        Ok(())
    }
}

/// The latitude–longitude sphere, poles on ±y: latitude circle r = 1..N/2−1
/// at polar angle θ = π·r/(N/2) from +y, vertex k at azimuth φ = 2πk/N with
/// P = (sin θ sin φ, cos θ, sin θ cos φ), so the φ = 0 meridian faces +z (the
/// lab's viewer). Each pole is one vertex joined to the nearest circle by a
/// fan of N triangles; between circles each quad is split in two. The seam is
/// shared (index k wraps at N), so the mesh is closed.
fn uv_sphere(n: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let n = n as usize;
    let bands = n / 2;
    let circles = bands - 1;
    let mut positions = Vec::with_capacity(2 + n * circles);
    positions.push(DVec3::Y);
    for r in 1..bands {
        let theta = std::f64::consts::PI * r as f64 / bands as f64;
        for k in 0..n {
            let phi = std::f64::consts::TAU * k as f64 / n as f64;
            positions.push(DVec3::new(
                theta.sin() * phi.sin(),
                theta.cos(),
                theta.sin() * phi.cos(),
            ));
        }
    }
    let south = positions.len() as u32;
    positions.push(-DVec3::Y);
    let at = |r: usize, k: usize| (1 + (r - 1) * n + k % n) as u32;
    let mut triangles = Vec::with_capacity(n * (n - 2));
    for k in 0..n {
        triangles.push([0, at(1, k), at(1, k + 1)]);
    }
    for r in 1..circles {
        for k in 0..n {
            // Quad upper (a, b), lower (c, d); the cycle a → c → d → b is
            // counter-clockwise from outside, as the polar fan above.
            let (a, b, c, d) = (at(r, k), at(r, k + 1), at(r + 1, k), at(r + 1, k + 1));
            triangles.push([a, c, d]);
            triangles.push([a, d, b]);
        }
    }
    for k in 0..n {
        triangles.push([at(circles, k), south, at(circles, k + 1)]);
    }
    (positions, triangles)
}

/// The icosahedron (vertices the cyclic permutations of (0, ±1, ±φ), φ the
/// golden ratio, scaled to the unit sphere) subdivided `level` times: each
/// triangle becomes four through its edge midpoints, each midpoint pushed out
/// to the sphere. Midpoints are keyed by their edge, so the two triangles
/// sharing an edge share its midpoint and the mesh stays closed.
fn ico_sphere(level: u32) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut positions: Vec<DVec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .into_iter()
    .map(|(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut triangles: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut midpoints: HashMap<(u32, u32), u32> =
            HashMap::with_capacity(triangles.len() * 3 / 2);
        let mut mid = |a: u32, b: u32, positions: &mut Vec<DVec3>| {
            *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                positions.push((positions[a as usize] + positions[b as usize]).normalize());
                (positions.len() - 1) as u32
            })
        };
        let mut next = Vec::with_capacity(triangles.len() * 4);
        for &[a, b, c] in &triangles {
            let ab = mid(a, b, &mut positions);
            let bc = mid(b, c, &mut positions);
            let ca = mid(c, a, &mut positions);
            next.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        triangles = next;
    }
    (positions, triangles)
}

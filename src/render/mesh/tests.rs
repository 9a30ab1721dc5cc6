//! Specifications of the mesh path: counts and closure of the tessellations,
//! a watertight fill rule, perspective-correct interpolation, and what each
//! shading mode does to the picture, against the exact sphere.

use super::raster::{Facing, coverage_counts};
use super::*;
use crate::render::camera::{Camera, CameraFrame};
use crate::render::{Film, Scene};
use crate::shade::{Light, Material, Model, ShadingPoint, radiance};
use glam::{DVec3, Mat3, Vec3};
use std::collections::HashMap;

fn lab() -> CameraFrame {
    Camera::default().frame(1.0)
}

fn sphere(spec: &str) -> Mesh {
    Mesh::sphere(spec.parse().expect("valid spec")).expect("mesh")
}

/// The fragment lit as the lecture's fragment shader does (Flat, Phong) or
/// its interpolated vertex colour (Gouraud).
fn shade(scene: &Scene, frame: &CameraFrame, shading: Shading, f: &Fragment) -> Vec3 {
    match shading {
        Shading::Gouraud => f.color,
        Shading::Flat | Shading::Phong => radiance(
            &scene.material,
            scene.model,
            &scene.lights,
            scene.ambient_light,
            &ShadingPoint {
                p: f.position.as_vec3(),
                n: f.normal,
                v: frame.view_dir(f.position).as_vec3(),
            },
        ),
    }
}

/// The lecture's vertex shader: the lighting at every vertex.
fn vertex_colors(scene: &Scene, frame: &CameraFrame, mesh: &Mesh) -> Vec<Vec3> {
    mesh.positions
        .iter()
        .zip(&mesh.normals)
        .map(|(&p, &n)| {
            let v = frame.view_dir(p.as_dvec3()).as_vec3();
            radiance(
                &scene.material,
                scene.model,
                &scene.lights,
                scene.ambient_light,
                &ShadingPoint { p, n, v },
            )
        })
        .collect()
}

/// The exact sphere's radiance at image-plane (x, y) of the lab view, or
/// `None` off the sphere.
fn exact(scene: &Scene, x: f64, y: f64) -> Option<Vec3> {
    let r2 = x * x + y * y;
    (r2 <= 1.0).then(|| {
        let n = DVec3::new(x, y, (1.0 - r2).sqrt()).as_vec3();
        radiance(
            &scene.material,
            scene.model,
            &scene.lights,
            scene.ambient_light,
            &ShadingPoint {
                p: n,
                n,
                v: Vec3::Z,
            },
        )
    })
}

fn raster(
    mesh: &Mesh,
    frame: &CameraFrame,
    size: usize,
    sub: usize,
    opts: &RasterOptions<'_>,
) -> GBuffer {
    let mut g = GBuffer::new();
    rasterize(mesh, frame, size, size, sub, opts, &mut g).expect("rasterize");
    g
}

// ---------------------------------------------------------------- (5) meshes

/// Every tessellation has the documented counts, is closed and consistently
/// wound (each undirected edge in exactly two triangles, each directed edge
/// in one, V − E + F = 2), wound counter-clockwise from outside, free of
/// zero-area triangles, with unit vertices and N = P.
#[test]
fn tessellations_have_the_documented_counts_and_close() {
    let mut kinds: Vec<(MeshKind, usize, usize)> = [4u32, 6, 8, 10, 32]
        .into_iter()
        .map(|n| {
            let n = n as usize;
            (MeshKind::Uv(n as u32), 2 + n * (n / 2 - 1), n * (n - 2))
        })
        .collect();
    kinds.extend((0..=5u32).map(|n| {
        let f = 4usize.pow(n);
        (MeshKind::Ico(n), 10 * f + 2, 20 * f)
    }));
    for (kind, v, f) in kinds {
        let m = Mesh::sphere(kind).expect("valid");
        assert_eq!(m.positions.len(), v, "{kind}: V");
        assert_eq!(m.triangles.len(), f, "{kind}: F");
        let mut undirected: HashMap<(u32, u32), u32> = HashMap::new();
        let mut directed = std::collections::HashSet::new();
        for t in &m.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                assert!(
                    directed.insert((a, b)),
                    "{kind}: directed edge {a}→{b} twice"
                );
                *undirected.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        assert!(undirected.values().all(|&c| c == 2), "{kind}: open edge");
        let e = undirected.len();
        assert_eq!(v as i64 - e as i64 + f as i64, 2, "{kind}: Euler");
        for t in 0..f {
            let [a, b, c] = m.triangle_positions(t).expect("in range");
            let cross = (b - a).cross(c - a);
            // No zero-area triangle: the smallest (ico:5, uv:32 at the pole)
            // is far above this.
            assert!(cross.length() > 1e-6, "{kind}: triangle {t} has no area");
            assert!(
                cross.dot(a + b + c) > 0.0,
                "{kind}: triangle {t} winds inward"
            );
        }
        for (p, n) in m.positions.iter().zip(&m.normals) {
            assert!(
                (p.length() - 1.0).abs() < 1e-6,
                "{kind}: |P| = {}",
                p.length()
            );
            assert_eq!(p, n, "{kind}: N = P");
        }
    }
}

#[test]
fn mesh_specs_parse_display_and_refuse_with_the_expected_form() {
    for s in ["uv:4", "uv:8", "uv:1024", "ico:0", "ico:5", "ico:8"] {
        let k: MeshKind = s.parse().expect(s);
        assert_eq!(k.to_string(), s);
    }
    assert_eq!("uv:16".parse::<MeshKind>(), Ok(MeshKind::Uv(16)));
    for (bad, expect) in [
        ("uv:3", "uv:N with N even, 4 to 1024"),
        ("uv:2", "uv:N with N even"),
        ("uv:2048", "uv:N with N even"),
        ("ico:99", "ico:N with N from 0 to 8"),
        ("ico:9", "ico:N with N from 0 to 8"),
        ("ico:99999999999", "ico:N with N from 0 to 8"),
        (
            "cube:2",
            "expected uv:N (N even, 4 to 1024), ico:N (N from 0 to 8) or cube",
        ),
        ("uv:", "expected uv:N"),
        ("uv", "expected uv:N"),
        ("ico:-1", "ico:N (N from 0 to 8)"),
        ("", "expected uv:N"),
    ] {
        let err = bad.parse::<MeshKind>().expect_err(bad).to_string();
        assert!(err.contains(expect), "'{bad}' gave '{err}'");
        assert!(err.contains(bad.split(':').next().unwrap_or("")), "{err}");
    }
    assert!(Mesh::sphere(MeshKind::Uv(7)).is_err());
    assert!(Mesh::sphere(MeshKind::Ico(9)).is_err());
    assert_eq!("gouraud".parse::<Shading>(), Ok(Shading::Gouraud));
    let err = "smooth".parse::<Shading>().expect_err("bad");
    assert!(err.contains("flat, gouraud or phong"), "{err}");
}

/// A non-uniform scale maps normals by (M⁻¹)ᵀ: on the ellipsoid the normal
/// stays perpendicular to the surface; a mirror keeps the winding outward.
#[test]
fn transformed_maps_normals_by_the_inverse_transpose_and_keeps_winding() {
    let m = sphere("ico:2");
    let scale = Mat3::from_diagonal(Vec3::new(2.0, 1.0, 0.5));
    let t = m
        .transformed(scale, Mesh::normal_matrix(scale).expect("invertible"))
        .expect("ok");
    for (p, n) in t.positions.iter().zip(&t.normals) {
        // The ellipsoid x²/4 + y² + 4z² = 1 has gradient (x/2, 2y, 8z).
        let grad = Vec3::new(p.x / 2.0, 2.0 * p.y, 8.0 * p.z).normalize();
        assert!((*n - grad).length() < 1e-5, "{n} vs {grad}");
    }
    let mirror = Mat3::from_diagonal(Vec3::new(-1.0, 1.0, 1.0));
    let t = m
        .transformed(mirror, Mesh::normal_matrix(mirror).expect("invertible"))
        .expect("ok");
    for k in 0..t.triangles.len() {
        let [a, b, c] = t.triangle_positions(k).expect("in range");
        assert!((b - a).cross(c - a).dot(a + b + c) > 0.0);
    }
    assert!(Mesh::normal_matrix(Mat3::ZERO).is_none());
    let err = m
        .transformed(Mat3::IDENTITY, Mat3::ZERO)
        .expect_err("degenerate");
    assert!(err.to_string().contains("normal_matrix"), "{err}");
}

// ------------------------------------------------------------ (4) coverage

/// The samples of x² + y² ≤ r² (sample-centre image-plane coordinates).
fn sample_xy(frame: &CameraFrame, ws: usize, col: usize, row: usize) -> (f64, f64) {
    (
        frame.x_edge(col as f64 + 0.5, ws),
        frame.y_edge(row as f64 + 0.5, ws),
    )
}

/// Front faces cover every sample inside the silhouette exactly once, and
/// the back faces cover the same samples once more: no crack, no double hit
/// along shared edges or at shared vertices, under orthographic and
/// perspective views, for odd and even sizes.
#[test]
fn watertight_every_sample_inside_the_silhouette_exactly_once() {
    let views = [
        Camera::default(),
        Camera {
            view_az: 30.0,
            view_el: 20.0,
            fov_deg: Some(40.0),
            ..Camera::default()
        },
        Camera {
            view_az: 200.0,
            view_el: -50.0,
            ..Camera::default()
        },
    ];
    for spec in ["uv:8", "uv:16", "ico:1", "ico:3"] {
        let mesh = sphere(spec);
        for cam in &views {
            let frame = cam.frame(1.0);
            for size in [255, 256] {
                let front = coverage_counts(&mesh, &frame, size, size, Facing::Front);
                let back = coverage_counts(&mesh, &frame, size, size, Facing::Back);
                let covered = front.iter().filter(|&&c| c == 1).count();
                assert!(covered > size * size / 3, "{spec}: only {covered} covered");
                for (k, (&f, &b)) in front.iter().zip(&back).enumerate() {
                    assert!(
                        f <= 1 && f == b,
                        "{spec} {cam:?} {size}: sample {k} front {f}× back {b}×"
                    );
                }
            }
        }
    }
}

/// The fill rule where it matters: a grid of triangles (alternating
/// diagonals) whose corners sit on sample centres, so grid lines, diagonals
/// and corners pass exactly through samples. Every sample strictly inside the
/// grid is taken exactly once; on the outline, the top and left edges are
/// taken and the bottom and right ones left to a neighbour (the top-left
/// corner sample is in, the other three corner samples are out).
#[test]
fn fill_rule_takes_samples_on_shared_edges_and_corners_once() {
    // Extent 1 and 32 samples: u = 16(x + 1), v = 16(1 − y), exact in binary.
    let frame = Camera {
        extent: 1.0,
        ..Camera::default()
    }
    .frame(1.0);
    let (ws, cells) = (32, 10);
    let at = |k: usize| (0.5 + 3.0 * k as f64) / 16.0 - 1.0;
    let mut positions = Vec::new();
    for j in 0..=cells {
        for i in 0..=cells {
            positions.push(Vec3::new(at(i) as f32, -at(j) as f32, 0.0));
        }
    }
    let id = |i: usize, j: usize| (j * (cells + 1) + i) as u32;
    let mut triangles = Vec::new();
    for j in 0..cells {
        for i in 0..cells {
            // Rows go down the image (j), columns right (i); counter-clockwise
            // seen from +z.
            let (tl, tr, bl, br) = (id(i, j), id(i + 1, j), id(i, j + 1), id(i + 1, j + 1));
            if (i + j) % 2 == 0 {
                triangles.extend([[tl, bl, br], [tl, br, tr]]);
            } else {
                triangles.extend([[tl, bl, tr], [tr, bl, br]]);
            }
        }
    }
    let mesh = Mesh {
        normals: vec![Vec3::Z; positions.len()],
        positions,
        triangles,
    };
    let counts = coverage_counts(&mesh, &frame, ws, ws, Facing::Front);
    assert_eq!(
        coverage_counts(&mesh, &frame, ws, ws, Facing::Back),
        vec![0; ws * ws]
    );
    let last = 3 * cells; // the sample index of the right and bottom outline
    for r in 0..ws {
        for c in 0..ws {
            let inside = (0..last).contains(&c) && (0..last).contains(&r);
            assert_eq!(counts[r * ws + c], u32::from(inside), "sample ({c}, {r})");
        }
    }
    // The G-buffer agrees: the same samples, each from one triangle.
    let g = raster(&mesh, &frame, ws, 1, &RasterOptions::new(Shading::Flat));
    for r in 0..ws {
        for c in 0..ws {
            assert_eq!(g.get(c, r).is_some(), counts[r * ws + c] == 1);
        }
    }
}

/// An icosphere's outline is inscribed in the unit circle and contains the
/// circle of its in-radius (the nearest face plane): covered ⇒ r ≤ 1,
/// r ≤ in-radius ⇒ covered. The gap 1 − in-radius shrinks about 4× a level.
#[test]
fn icosphere_silhouette_converges_to_the_disk() {
    let frame = lab();
    let size = 256;
    let mut last_missing = usize::MAX;
    let mut report = Vec::new();
    for level in 0..=5 {
        let mesh = Mesh::sphere(MeshKind::Ico(level)).expect("valid");
        let inradius = (0..mesh.triangles.len())
            .map(|t| {
                let n = mesh.face_normal(t).expect("area");
                n.dot(mesh.triangle_positions(t).expect("in range")[0])
            })
            .fold(f64::INFINITY, f64::min);
        let g = raster(&mesh, &frame, size, 1, &RasterOptions::new(Shading::Flat));
        let mut missing = 0;
        for row in 0..size {
            for col in 0..size {
                let (x, y) = sample_xy(&frame, size, col, row);
                let r = x.hypot(y);
                let hit = g.get(col, row).is_some();
                assert!(!hit || r <= 1.0 + 1e-12, "ico:{level}: hit at r = {r}");
                assert!(hit || r > inradius, "ico:{level}: hole at r = {r}");
                missing += usize::from(r <= 1.0 && !hit);
            }
        }
        report.push(format!(
            "ico:{level} in-radius {inradius:.6}, {missing} disk samples uncovered"
        ));
        assert!(missing < last_missing || missing == 0, "{report:?}");
        last_missing = missing;
    }
    println!("{}", report.join("\n"));
    assert!(last_missing < 100, "{report:?}");
}

/// The nearest fragment of a closed convex mesh is always front-facing, so
/// the depth test without culling yields exactly the culled G-buffer.
#[test]
fn depth_test_without_culling_equals_back_face_culling() {
    let mesh = sphere("ico:3");
    for cam in [
        Camera::default(),
        Camera {
            view_az: 30.0,
            view_el: 20.0,
            fov_deg: Some(40.0),
            ..Camera::default()
        },
    ] {
        let frame = cam.frame(1.0);
        let mut opts = RasterOptions::new(Shading::Phong);
        let all = raster(&mesh, &frame, 97, 2, &opts);
        opts.cull_back_faces = true;
        assert_eq!(all, raster(&mesh, &frame, 97, 2, &opts));
    }
}

/// Perspective-correct interpolation: every sample's interpolated position
/// lies on the triangle's plane and on the sample's camera ray, and its depth
/// is that point's depth, within 1e-9 relative, including a triangle
/// clipped by the near plane (one corner behind the eye).
#[test]
fn perspective_interpolation_lands_on_the_plane_and_the_ray() {
    let cam = Camera {
        view_az: 30.0,
        view_el: 20.0,
        fov_deg: Some(60.0),
        ..Camera::default()
    };
    let frame = cam.frame(1.0);
    let eye = frame.eye();
    let behind = eye + (eye - DVec3::ZERO) * 0.5; // behind the camera
    for corners in [
        [
            Vec3::new(-3.0, -1.0, -2.0),
            Vec3::new(2.0, -1.5, 1.0),
            Vec3::new(-0.5, 2.0, 0.5),
        ],
        [
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -0.5, 0.2),
            behind.as_vec3(),
        ],
    ] {
        let mesh = Mesh {
            positions: corners.to_vec(),
            normals: vec![Vec3::Z; 3],
            triangles: vec![[0, 1, 2]],
        };
        let (w, s) = (96, 2);
        let g = raster(&mesh, &frame, w, s, &RasterOptions::new(Shading::Phong));
        let [a, b, c] = mesh.triangle_positions(0).expect("in range");
        let n = (b - a).cross(c - a).normalize();
        let scale = (b - a).length().max((c - a).length());
        let mut hits = 0;
        for row in 0..g.height() {
            for col in 0..g.width() {
                let Some(f) = g.get(col, row) else { continue };
                hits += 1;
                let ray = frame.ray(
                    frame.x_edge((col as f64 + 0.5) / s as f64, w),
                    frame.y_edge((row as f64 + 0.5) / s as f64, w),
                );
                let to = f.position - ray.origin;
                assert!(f.position.is_finite() && f.depth > 0.0);
                assert!(
                    n.dot(f.position - a).abs() <= 1e-9 * scale,
                    "off the plane by {}",
                    n.dot(f.position - a)
                );
                assert!(
                    to.cross(ray.dir).length() <= 1e-9 * to.length(),
                    "off the ray by {}",
                    to.cross(ray.dir).length() / to.length()
                );
                let depth = -(f.position - eye).dot(frame.back);
                assert!((f.depth - depth).abs() <= 1e-9 * depth);
            }
        }
        assert!(hits > 1000, "{hits} samples");
    }
}

/// A masked rasterisation packs, for each flagged pixel, exactly the
/// fragments the whole G-buffer holds at its samples (bit for bit), for
/// any sub-grid (also one that does not divide the band height), under
/// perspective, over all rows and over a strip of them, with nothing
/// flagged and with everything; bad sizes are errors.
#[test]
fn masked_rasterisation_is_the_whole_buffer_at_the_flagged_pixels() {
    let mesh = sphere("ico:3");
    let frame = Camera {
        view_az: 70.0,
        view_el: 25.0,
        fov_deg: Some(45.0),
        ..Camera::default()
    }
    .frame(1.0);
    let opts = RasterOptions::new(Shading::Phong);
    let (w, h) = (37, 23);
    for sub in [1, 3, 8] {
        let full = {
            let mut g = GBuffer::new();
            rasterize(&mesh, &frame, w, h, sub, &opts, &mut g).expect("full");
            g
        };
        for rows in [0..h, 5..17] {
            let strip = rows.len() * w;
            let masks: [Vec<bool>; 3] = [
                (0..strip).map(|k| (k * 7919) % 5 < 2).collect(),
                vec![false; strip],
                vec![true; strip],
            ];
            for mask in masks {
                let mut packed = vec![None; 3];
                let n = rasterize_masked(
                    &mesh,
                    &frame,
                    (w, h),
                    sub,
                    &opts,
                    PixelMask {
                        rows: rows.clone(),
                        flags: &mask,
                    },
                    &mut packed,
                )
                .expect("masked");
                assert_eq!(n, mask.iter().filter(|&&m| m).count());
                assert_eq!(packed.len(), n * sub * sub);
                let (mut k, mut covered) = (0, 0);
                for j in rows.clone() {
                    for i in 0..w {
                        if !mask[(j - rows.start) * w + i] {
                            continue;
                        }
                        for b in 0..sub {
                            for a in 0..sub {
                                let want = full.get(i * sub + a, j * sub + b);
                                let got = packed[k * sub * sub + b * sub + a].as_ref();
                                assert_eq!(
                                    got, want,
                                    "pixel ({i}, {j}) sample ({a}, {b}), sub {sub}"
                                );
                                covered += usize::from(got.is_some());
                            }
                        }
                        k += 1;
                    }
                }
                assert!(n == 0 || covered > 0, "the sphere is in view");
            }
        }
    }
    let mut packed = Vec::new();
    let short = vec![true; 5];
    for (rows, mask) in [(0..h, &short), (20..24, &vec![true; 4 * w])] {
        let strip = PixelMask { rows, flags: mask };
        let err = rasterize_masked(&mesh, &frame, (w, h), 2, &opts, strip, &mut packed)
            .expect_err("mask size, rows outside");
        assert!(err.to_string().contains("sub"), "{err}");
    }
}

/// The G-buffer does not depend on the thread count, and a same-size resize
/// keeps its allocation.
#[test]
fn identical_for_any_thread_count_and_reused_allocation() {
    let mesh = sphere("ico:4");
    let frame = Camera {
        view_az: 50.0,
        view_el: 10.0,
        fov_deg: Some(50.0),
        ..Camera::default()
    }
    .frame(1.0);
    let opts = RasterOptions::new(Shading::Phong);
    let with = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool")
            .install(|| raster(&mesh, &frame, 120, 2, &opts))
    };
    let one = with(1);
    assert_eq!(one, with(3));
    let mut g = one;
    let ptr = g.samples().as_ptr();
    rasterize(&mesh, &frame, 120, 120, 2, &opts, &mut g).expect("ok");
    assert_eq!(g.samples().as_ptr(), ptr, "reallocated");
}

#[test]
fn bad_parameters_are_errors_naming_them() {
    let mesh = sphere("uv:8");
    let mut g = GBuffer::new();
    let frame = lab();
    let err = rasterize(
        &mesh,
        &frame,
        0,
        10,
        1,
        &RasterOptions::new(Shading::Flat),
        &mut g,
    )
    .expect_err("zero width");
    assert!(err.to_string().contains("sub"), "{err}");
    let err = rasterize(
        &mesh,
        &frame,
        10,
        10,
        1,
        &RasterOptions::new(Shading::Gouraud),
        &mut g,
    )
    .expect_err("no colours");
    assert!(err.to_string().contains("vertex_colors"), "{err}");
    let mut broken = mesh.clone();
    broken.triangles.push([0, 1, 999]);
    let err = rasterize(
        &broken,
        &frame,
        10,
        10,
        1,
        &RasterOptions::new(Shading::Flat),
        &mut g,
    )
    .expect_err("index");
    assert!(err.to_string().contains("triangle"), "{err}");
}

// --------------------------------------------------- (1)–(3) which normal

/// Phong shading of ico:5 at 256², centre sampling, is within 1/255 of the
/// exact sphere's shading at every pixel with x² + y² ≤ 0.8², for Phong and
/// Blinn-Phong, n = 1 … 100.
#[test]
fn phong_shading_of_a_fine_icosphere_matches_the_exact_sphere() {
    let frame = lab();
    let size = 256;
    let mesh = sphere("ico:5");
    let g = raster(&mesh, &frame, size, 1, &RasterOptions::new(Shading::Phong));
    let mut worst = (0.0f32, String::new());
    for model in [Model::Phong, Model::BlinnPhong] {
        for shininess in [1.0, 10.0, 32.0, 100.0] {
            let scene = Scene {
                model,
                material: Material {
                    shininess,
                    ..Material::default()
                },
                lights: vec![
                    Light::from_az_el(135.0, 45.0, Vec3::ONE),
                    Light::from_az_el(-20.0, 70.0, Vec3::new(0.3, 0.3, 0.4)),
                ],
                ..Scene::default()
            };
            for row in 0..size {
                for col in 0..size {
                    let (x, y) = sample_xy(&frame, size, col, row);
                    if x * x + y * y > 0.64 {
                        continue;
                    }
                    let f = g.get(col, row).expect("covered");
                    let got = shade(&scene, &frame, Shading::Phong, f);
                    let want = exact(&scene, x, y).expect("on the sphere");
                    let err = (got - want).abs().max_element();
                    if err > worst.0 {
                        worst = (err, format!("{model} n = {shininess} at ({x:.3}, {y:.3})"));
                    }
                }
            }
        }
    }
    println!(
        "ico:5 Phong shading, worst error {:.2e} ({})",
        worst.0, worst.1
    );
    assert!(worst.0 < 1.0 / 255.0, "{worst:?}");
}

/// With the half vector H pointing at the middle of a uv:8 quad, every
/// vertex sees N·H ≈ 0.87, so Gouraud's highlight (a mix of vertex colours)
/// peaks far below the exact sphere's; Phong shading on the same mesh finds it.
#[test]
fn gouraud_misses_a_highlight_between_vertices() {
    let frame = lab();
    let size = 256;
    // H at polar angle 67.5° from +y, azimuth 22.5° from +z: the middle of
    // the quad between circles θ = 45°, 90° and meridians φ = 0°, 45°.
    let (theta, phi) = (67.5f64.to_radians(), 22.5f64.to_radians());
    let h = DVec3::new(
        theta.sin() * phi.sin(),
        theta.cos(),
        theta.sin() * phi.cos(),
    );
    // The light direction whose half vector with V = +z is H: L = 2(H·V)H − V.
    let l = 2.0 * h.z * h - DVec3::Z;
    let scene = Scene {
        model: Model::BlinnPhong,
        material: Material {
            ka: 0.0,
            kd: 0.0,
            ks: 1.0,
            shininess: 32.0,
            ..Material::default()
        },
        lights: vec![Light::directional(l.as_vec3(), Vec3::ONE).expect("unit")],
        ..Scene::default()
    };
    let mesh = sphere("uv:8");
    let colors = vertex_colors(&scene, &frame, &mesh);
    let peak = |shading: Shading| {
        let opts = RasterOptions {
            vertex_colors: Some(&colors),
            ..RasterOptions::new(shading)
        };
        let g = raster(&mesh, &frame, size, 1, &opts);
        g.samples()
            .iter()
            .flatten()
            .map(|f| shade(&scene, &frame, shading, f).x)
            .fold(0.0, f32::max)
    };
    let mut exact_peak = 0.0f32;
    for row in 0..size {
        for col in 0..size {
            let (x, y) = sample_xy(&frame, size, col, row);
            if let Some(c) = exact(&scene, x, y) {
                exact_peak = exact_peak.max(c.x);
            }
        }
    }
    let (gouraud, phong) = (peak(Shading::Gouraud), peak(Shading::Phong));
    println!("uv:8 highlight peak: exact {exact_peak:.4}, Gouraud {gouraud:.4}, Phong {phong:.4}");
    assert!(exact_peak > 0.99, "the exact highlight is in view");
    assert!(
        gouraud < 0.5 * exact_peak,
        "Gouraud {gouraud} vs {exact_peak}"
    );
    assert!(phong > 0.95 * exact_peak, "Phong {phong} vs {exact_peak}");
}

/// Flat shading under a directional light and an orthographic view gives
/// every sample of a triangle the same colour, bit for bit.
#[test]
fn flat_shading_gives_each_triangle_one_colour() {
    let frame = lab();
    let scene = Scene::default();
    let mesh = sphere("ico:2");
    let g = raster(&mesh, &frame, 128, 2, &RasterOptions::new(Shading::Flat));
    let mut seen: HashMap<u32, Vec3> = HashMap::new();
    for f in g.samples().iter().flatten() {
        let face = mesh
            .face_normal(f.triangle as usize)
            .expect("area")
            .as_vec3();
        assert_eq!(f.normal, face);
        let c = shade(&scene, &frame, Shading::Flat, f);
        assert_eq!(
            *seen.entry(f.triangle).or_insert(c),
            c,
            "triangle {}",
            f.triangle
        );
    }
    // About half of the 320 facets face the camera.
    assert!(seen.len() > 140, "{} facets seen", seen.len());
}

/// Without renormalisation the interpolated normal is shorter than 1 inside
/// each triangle, and with Lambert lighting (ka = 0) the radiance scales by
/// exactly that length: measured at the pixel of every front facet's centroid.
#[test]
fn skipping_renormalisation_darkens_facet_centres() {
    let frame = lab();
    let size = 256;
    let scene = Scene {
        model: Model::Lambert,
        material: Material {
            ka: 0.0,
            ..Material::default()
        },
        lights: vec![Light::from_az_el(0.0, 90.0, Vec3::ONE)],
        ..Scene::default()
    };
    let mesh = sphere("ico:1");
    let mut opts = RasterOptions::new(Shading::Phong);
    let good = raster(&mesh, &frame, size, 1, &opts);
    opts.renormalize = false;
    let bad = raster(&mesh, &frame, size, 1, &opts);
    let mut darkening = Vec::new();
    for t in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.triangle_positions(t).expect("in range");
        let centroid = (a + b + c) / 3.0;
        let Some(q) = frame.project(centroid) else {
            continue;
        };
        let col = ((q.x + frame.extent) / (2.0 * frame.extent) * size as f64) as usize;
        let row = ((frame.extent - q.y) / (2.0 * frame.extent) * size as f64) as usize;
        let (Some(fg), Some(fb)) = (good.get(col, row), bad.get(col, row)) else {
            continue;
        };
        if fg.triangle as usize != t || fg.normal.z < 0.2 {
            continue; // a back facet, or one seen too edge-on to measure
        }
        let len = fb.normal.length();
        assert!(len < 1.0 - 1e-3, "facet {t}: |N| = {len}");
        let (lg, lb) = (
            shade(&scene, &frame, Shading::Phong, fg).x,
            shade(&scene, &frame, Shading::Phong, fb).x,
        );
        assert!(
            (lb - len * lg).abs() < 1e-5,
            "facet {t}: {lb} vs {len}·{lg}"
        );
        darkening.push(1.0 - lb / lg);
    }
    let mean = darkening.iter().sum::<f32>() / darkening.len() as f32;
    let max = darkening.iter().copied().fold(0.0, f32::max);
    println!(
        "ico:1 without renormalisation: facet centres {:.1} % darker on average, {:.1} % at most ({} facets)",
        100.0 * mean,
        100.0 * max,
        darkening.len()
    );
    assert!(darkening.len() >= 30, "{} facets measured", darkening.len());
    assert!(mean > 0.02, "mean darkening {mean}");
}

/// Renders the three shadings to /tmp/mesh-*.png for a look.
#[test]
#[ignore = "writes PNGs to /tmp for inspection"]
fn render_pngs_for_inspection() {
    let frame = lab();
    let scene = Scene::default();
    let (size, sub) = (384, 3);
    for (spec, shading, renormalize, name) in [
        ("ico:2", Shading::Flat, true, "ico2-flat"),
        ("uv:8", Shading::Gouraud, true, "uv8-gouraud"),
        ("uv:8", Shading::Phong, true, "uv8-phong"),
        ("uv:8", Shading::Phong, false, "uv8-phong-unnormalised"),
    ] {
        let mesh = sphere(spec);
        let colors = vertex_colors(&scene, &frame, &mesh);
        let opts = RasterOptions {
            renormalize,
            vertex_colors: Some(&colors),
            ..RasterOptions::new(shading)
        };
        let g = raster(&mesh, &frame, size, sub, &opts);
        let mut film = Film::new(1, 1);
        g.resolve(
            scene.background,
            |f| shade(&scene, &frame, shading, f),
            &mut film,
        );
        film.write(std::path::Path::new(&format!("/tmp/mesh-{name}.png")))
            .expect("write");
    }
}

/// The cube: 12 triangles, 24 corners on the cube's surface, every
/// triangle's face normal its vertices' normal, pointing out; seen head-on
/// orthographically it covers exactly the square of its front face.
#[test]
fn cube_has_flat_outward_faces() {
    let cube = Mesh::sphere("cube".parse().expect("cube parses")).expect("cube builds");
    assert_eq!((cube.positions.len(), cube.triangles.len()), (24, 12));
    for (t, tri) in cube.triangles.iter().enumerate() {
        let n = cube.face_normal(t).expect("non-degenerate").as_vec3();
        for &k in tri {
            let (p, vn) = (cube.positions[k as usize], cube.normals[k as usize]);
            assert!((vn - n).length() < 1e-6, "face normal = vertex normal");
            assert!((p.abs().max_element() - CUBE_HALF).abs() < 1e-6);
            assert!(p.dot(n) > 0.0, "outward");
        }
    }
    assert_eq!(MeshKind::Cube.to_string(), "cube");
    let frame = Camera::default().frame(1.0);
    let mut gb = GBuffer::new();
    rasterize(
        &cube,
        &frame,
        110,
        110,
        1,
        &RasterOptions::new(Shading::Flat),
        &mut gb,
    )
    .expect("rasterises");
    let covered = gb.samples().iter().filter(|f| f.is_some()).count();
    // The front face spans 1.2 of the 2.2-wide view: 60 of 110 columns.
    assert_eq!(covered, 60 * 60);
}

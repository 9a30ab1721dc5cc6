//! The lecture's shading toolbox against exact or independently computed
//! references, one module per topic. Each test states its bound and prints
//! the worst error it saw.

use glam::{DVec3, Vec3};
use shadelab::render::camera::Camera;
use shadelab::render::{
    Film, NormalTransform, Object, PLANE_MATERIAL, PixelMode, RenderSettings, Scene, render,
};
use shadelab::shade::{Light, Material, Model};

const SIZE: usize = 256;

/// Pixel centre (x, y) of the lab view.
fn centre(i: usize, j: usize, n: usize) -> (f64, f64) {
    (
        -1.1 + 2.2 * (i as f64 + 0.5) / n as f64,
        1.1 - 2.2 * (j as f64 + 0.5) / n as f64,
    )
}

fn centre_render(scene: &Scene, n: usize) -> Film {
    render(
        scene,
        &RenderSettings::new(n, n).with_pixel(PixelMode::Centre),
    )
}

/// A white material with only the given terms.
fn material(ka: f32, kd: f32, ks: f32, shininess: f32) -> Material {
    Material {
        ka,
        kd,
        ks,
        shininess,
        ..Material::default()
    }
}

mod spot {
    use super::*;

    /// A hard-cone spot light on the lab sphere, at pixel centres, against
    /// the closed form in f64: L0 where w·d > cos θ, 0 outside; pixels within
    /// 1e-3 of the edge (in w·d) are left out, since there a rounding decides.
    /// Bound 1e-4.
    #[test]
    fn hard_cone_is_exact_away_from_the_edge() {
        let pos = DVec3::new(0.6, 0.8, 2.5);
        let axis = DVec3::new(-0.2, -0.3, -1.0).normalize();
        let half: f64 = 20.0;
        for model in [Model::Lambert, Model::BlinnPhong] {
            let scene = Scene {
                material: material(0.0, 0.7, 0.5, 20.0),
                model,
                lights: vec![Light::Spot {
                    position: pos.as_vec3(),
                    direction: axis.as_vec3(),
                    half_angle_deg: half as f32,
                    exponent: 0.0,
                    inner_deg: None,
                    color: Vec3::ONE,
                }],
                ..Scene::default()
            };
            let film = centre_render(&scene, SIZE);
            let (mut worst, mut lit, mut dark) = (0.0f64, 0, 0);
            for j in 0..SIZE {
                for i in 0..SIZE {
                    let (x, y) = centre(i, j, SIZE);
                    let r2 = x * x + y * y;
                    if r2 > 1.0 {
                        continue;
                    }
                    let n = DVec3::new(x, y, (1.0 - r2).sqrt());
                    let w = (n - pos).normalize();
                    let c = w.dot(axis) - half.to_radians().cos();
                    if c.abs() < 1e-3 {
                        continue;
                    }
                    let l = -w;
                    let nl = n.dot(l);
                    let want = if c > 0.0 && nl > 0.0 {
                        lit += 1;
                        let h = (l + DVec3::Z).normalize();
                        let spec = if model == Model::BlinnPhong {
                            0.5 * n.dot(h).max(0.0).powf(20.0)
                        } else {
                            0.0
                        };
                        0.7 * nl + spec
                    } else {
                        dark += 1;
                        0.0
                    };
                    worst = worst.max((f64::from(film.get(i, j)[0]) - want).abs());
                }
            }
            println!("spot {model}: worst {worst:.2e}, {lit} lit, {dark} dark pixels");
            assert!(
                lit > 2000 && dark > 2000,
                "the cone edge crosses the sphere"
            );
            assert!(worst < 1e-4, "{worst}");
        }
    }

    /// Seen from the front and above, a spot aimed at the plane makes a pool
    /// that is bright inside the cone and unlit outside, with the sphere's
    /// shadow in it.
    #[test]
    fn pool_on_the_plane() {
        let scene = Scene {
            plane: true,
            camera: Camera {
                view_az: 90.0,
                view_el: 0.0,
                extent: 3.0,
                ..Camera::default()
            },
            material: material(0.0, 1.0, 0.0, 1.0),
            ambient_light: Vec3::ZERO,
            lights: vec![Light::Spot {
                position: Vec3::new(2.0, 2.0, 0.0),
                direction: -Vec3::Y,
                half_angle_deg: 30.0,
                exponent: 0.0,
                inner_deg: None,
                color: Vec3::ONE,
            }],
            ..Scene::default()
        };
        let n = 120;
        let film = centre_render(&scene, n);
        // Looking straight down the y axis (image right = +x, up = −z):
        // the pool is centred on x = 2; its radius on the plane is 3·tan 30°.
        let radius = 3.0 * 30f64.to_radians().tan();
        let at = |x: f64, z: f64| {
            let i = ((x + 3.0) / 6.0 * n as f64) as usize;
            let j = ((z + 3.0) / 6.0 * n as f64) as usize;
            film.get(i, j)[0]
        };
        let kd = PLANE_MATERIAL.kd * PLANE_MATERIAL.diffuse_color.x;
        // Lambert on the plane: kd·cos of the incidence, 3/√(9 + r²) at
        // distance r from the pool's centre (the pixel grid is 0.05 wide).
        let lambert = |r: f64| kd * (3.0 / (9.0 + r * r).sqrt()) as f32;
        assert!((at(2.0, 0.0) - lambert(0.0)).abs() < 1e-3, "lit plane");
        let inside = radius - 0.2;
        assert!(
            (at(2.0, inside) - lambert(inside)).abs() < 1e-2,
            "inside the cone"
        );
        assert_eq!(at(2.0, radius + 0.2), 0.0, "outside the cone");
        assert_eq!(at(2.0, -radius - 0.2), 0.0, "outside the cone");
        assert_eq!(at(2.0 + radius + 0.2, 0.0), 0.0, "outside the cone");
    }
}

mod ellipsoid {
    use super::*;

    /// The rendered normal, recovered from six Lambert renders with lights
    /// along ±x, ±y, ±z: n_k = R(+e_k) − R(−e_k).
    fn rendered_normals(scale: Vec3, normals: NormalTransform) -> Vec<Option<DVec3>> {
        let n = 128;
        let axes = [Vec3::X, Vec3::Y, Vec3::Z];
        let films: Vec<[Film; 2]> = axes
            .iter()
            .map(|&a| {
                [a, -a].map(|d| {
                    let scene = Scene {
                        material: material(0.0, 1.0, 0.0, 1.0),
                        model: Model::Lambert,
                        lights: vec![Light::Directional {
                            direction: d,
                            color: Vec3::ONE,
                        }],
                        object: Object {
                            scale,
                            normals,
                            ..Object::default()
                        },
                        background: Vec3::splat(-1.0),
                        ..Scene::default()
                    };
                    centre_render(&scene, n)
                })
            })
            .collect();
        let mut out = Vec::new();
        for j in 0..n {
            for i in 0..n {
                if films[0][0].get(i, j)[0] < 0.0 {
                    out.push(None);
                    continue;
                }
                let c: Vec<f64> = films
                    .iter()
                    .map(|[p, m]| f64::from(p.get(i, j)[0]) - f64::from(m.get(i, j)[0]))
                    .collect();
                out.push(Some(DVec3::new(c[0], c[1], c[2])));
            }
        }
        out
    }

    /// The ellipsoid x²/a² + y²/b² + z²/c² = 1 seen down −z: at image point
    /// (x, y) the surface has z = c·√(1 − x²/a² − y²/b²) and the normal is
    /// the gradient (x/a², y/b², z/c²), normalised. Bound 1e-4 where the
    /// surface is at least 0.05 from its silhouette (in the square root).
    #[test]
    fn normal_matrix_gives_the_analytic_normal() {
        let s = DVec3::new(1.0, 0.6, 0.8);
        let n = 128;
        let right = rendered_normals(s.as_vec3(), NormalTransform::InverseTranspose);
        let wrong = rendered_normals(s.as_vec3(), NormalTransform::ModelMatrix);
        let (mut worst, mut worst_wrong, mut count) = (0.0f64, 0.0f64, 0);
        for j in 0..n {
            for i in 0..n {
                let (x, y) = centre(i, j, n);
                let q = 1.0 - (x / s.x).powi(2) - (y / s.y).powi(2);
                if q < 0.05 {
                    continue;
                }
                let z = s.z * q.sqrt();
                let exact =
                    DVec3::new(x / (s.x * s.x), y / (s.y * s.y), z / (s.z * s.z)).normalize();
                let got = right[j * n + i].expect("inside the silhouette");
                worst = worst.max((got - exact).length());
                let bad = wrong[j * n + i].expect("inside the silhouette");
                worst_wrong = worst_wrong.max((bad - exact).length());
                count += 1;
            }
        }
        println!(
            "ellipsoid normals: worst {worst:.2e} over {count} pixels; model matrix {worst_wrong:.3}"
        );
        assert!(count > 5000);
        assert!(worst < 1e-4, "{worst}");
        assert!(
            worst_wrong > 0.3,
            "the model-matrix switch is visibly wrong: {worst_wrong}"
        );
    }
}

mod camera {
    use super::*;

    /// An orbit is a rotation: a sphere lit by a light that orbits with the
    /// camera looks the same from every view (the lecture's "two viewpoints,
    /// same illumination" made exact).
    #[test]
    fn orbiting_camera_and_light_together_changes_nothing() {
        let base = Scene::default();
        let reference = centre_render(&base, 96);
        for (az, el) in [(30.0_f32, 60.0_f32), (-120.0, 10.0), (200.0, -45.0)] {
            let cam = Camera {
                view_az: az,
                view_el: el,
                ..Camera::default()
            };
            let f = cam.frame(1.0);
            let Light::Directional { direction, color } = base.lights[0] else {
                unreachable!("the default light is directional")
            };
            let d = direction.as_dvec3();
            let moved = (f.right * d.x + f.up * d.y + f.back * d.z).as_vec3();
            let scene = Scene {
                camera: cam,
                lights: vec![Light::Directional {
                    direction: moved,
                    color,
                }],
                ..base.clone()
            };
            let film = centre_render(&scene, 96);
            let diff = film.max_abs_diff(&reference);
            println!("view {az},{el}: max diff {diff:.2e}");
            assert!(diff < 2e-4, "{diff}");
        }
    }

    /// Under perspective V varies per pixel: the toolbox's highlight for a
    /// light at the eye sits where N = V, which is not where it sits under
    /// orthographic projection with the same light.
    #[test]
    fn perspective_moves_the_view_vector() {
        let light = Light::Point {
            position: Vec3::new(1.5, 0.0, 3.0),
            color: Vec3::ONE,
        };
        let mk = |fov: Option<f32>| Scene {
            material: material(0.0, 0.0, 1.0, 200.0),
            lights: vec![light],
            camera: Camera {
                fov_deg: fov,
                ..Camera::default()
            },
            ..Scene::default()
        };
        let argmax = |f: &Film| {
            (0..f.width() * f.height())
                .max_by(|&a, &b| f.pixels()[a][0].total_cmp(&f.pixels()[b][0]))
                .expect("pixels")
        };
        let ortho = argmax(&centre_render(&mk(None), 128));
        let persp = argmax(&centre_render(&mk(Some(60.0)), 128));
        assert_ne!(ortho, persp);
    }
}

mod sweep {
    use super::*;
    use proptest::prelude::*;

    fn unit() -> impl Strategy<Value = Vec3> {
        (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0)
            .prop_filter_map("non-zero", |(x, y, z)| Vec3::new(x, y, z).try_normalize())
    }

    fn light() -> impl Strategy<Value = Light> {
        prop_oneof![
            unit().prop_map(|d| Light::Directional {
                direction: d,
                color: Vec3::ONE
            }),
            (unit(), 0.0f32..6.0).prop_map(|(d, r)| Light::Point {
                position: d * r,
                color: Vec3::ONE
            }),
            (
                unit(),
                0.5f32..6.0,
                unit(),
                prop_oneof![Just(0.0f32), Just(180.0), 0.0f32..180.0],
                prop_oneof![Just(0.0f32), 0.0f32..200.0],
                proptest::option::of(0.0f32..1.0),
            )
                .prop_map(|(p, r, d, half, e, inner)| Light::Spot {
                    position: p * r,
                    direction: d,
                    half_angle_deg: half,
                    exponent: e,
                    inner_deg: inner.map(|t| t * half),
                    color: Vec3::ONE,
                }),
        ]
    }

    fn brdf() -> impl Strategy<Value = Option<shadelab::shade::brdf::Brdf>> {
        use shadelab::shade::brdf::Brdf;
        let a = prop_oneof![Just(1e-4f32), Just(10.0f32), 1e-4f32..2.0];
        let u = prop_oneof![Just(0.0f32), Just(1.0f32), 0.0f32..1.0];
        proptest::option::of(prop_oneof![
            (u.clone(), 0.0f32..3.0).prop_map(|(albedo, sigma)| Brdf::OrenNayar { albedo, sigma }),
            (a.clone(), u.clone()).prop_map(|(alpha, f0)| Brdf::CookTorrance { alpha, f0 }),
            (u.clone(), u.clone(), a.clone(), a).prop_map(|(rho_d, rho_s, alpha_x, alpha_y)| {
                Brdf::Ward {
                    rho_d,
                    rho_s,
                    alpha_x,
                    alpha_y,
                }
            }),
            (
                u.clone(),
                u.clone(),
                prop_oneof![Just(0.0f32), Just(1e7f32), 0.0f32..100.0]
            )
                .prop_map(|(kd, ks, shininess)| Brdf::BlinnPhongNormalized {
                    kd,
                    ks,
                    shininess
                }),
            (u.clone(), u, 0.0f32..1e3).prop_map(|(albedo, weight, exponent)| {
                Brdf::Retroreflective {
                    albedo,
                    weight,
                    exponent,
                }
            }),
        ])
    }

    fn bump() -> impl Strategy<Value = Option<shadelab::render::BumpSpec>> {
        proptest::option::of(
            (
                prop_oneof![Just("bumps"), Just("ridges"), Just("noise")],
                prop_oneof![Just(0.0f32), Just(1e6f32), 0.0f32..2.0],
            )
                .prop_map(|(source, strength)| shadelab::render::BumpSpec {
                    source: source.to_string(),
                    strength,
                }),
        )
    }

    fn mesh() -> impl Strategy<Value = Option<shadelab::render::MeshSpec>> {
        use shadelab::render::mesh::Shading;
        proptest::option::of(
            (
                prop_oneof![Just("uv:4"), Just("uv:8"), Just("ico:0"), Just("ico:2")],
                prop_oneof![
                    Just(Shading::Flat),
                    Just(Shading::Gouraud),
                    Just(Shading::Phong)
                ],
                any::<bool>(),
            )
                .prop_map(|(m, shading, renormalize)| shadelab::render::MeshSpec {
                    mesh: m.to_string(),
                    shading,
                    renormalize,
                }),
        )
    }

    fn scale() -> impl Strategy<Value = f32> {
        prop_oneof![
            Just(1e-6f32),
            Just(1e6f32),
            Just(1.0f32),
            (-6.0f32..6.0f32).prop_map(|e| 10f32.powf(e).clamp(1e-6, 1e6)),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

        /// Every pixel finite and ≥ 0 for valid parameters: any view and
        /// projection, spot half-angles 0° to 180°, scales 1e-6 to 1e6, the
        /// plane, attenuation from lights at the surface, every BRDF at the
        /// ends of its ranges, bump strengths 0 to 1e6, meshes in every
        /// shading mode with and without renormalisation.
        #[test]
        fn every_toolbox_pixel_is_finite_and_non_negative(
            lights in proptest::collection::vec(light(), 1..3),
            (sx, sy, sz) in (scale(), scale(), scale()),
            az in -360.0f32..360.0,
            el in prop_oneof![Just(90.0f32), Just(0.0), Just(-90.0), -90.0f32..90.0],
            fov in proptest::option::of(prop_oneof![Just(1e-3f32), Just(179.9), 1.0f32..170.0]),
            plane in any::<bool>(),
            attenuation in any::<bool>(),
            wrong_normals in any::<bool>(),
            model in prop_oneof![Just(Model::Lambert), Just(Model::Phong), Just(Model::BlinnPhong)],
            shininess in prop_oneof![Just(0.0f32), Just(1e7), 0.0f32..1000.0],
            aa in any::<bool>(),
            (brdf, bump, mesh) in (brdf(), bump(), mesh()),
        ) {
            let scene = Scene {
                material: Material { shininess, ..Material::default() },
                model,
                lights,
                camera: Camera { view_az: az, view_el: el, fov_deg: fov, ..Camera::default() },
                object: Object {
                    scale: Vec3::new(sx, sy, sz),
                    normals: if wrong_normals {
                        NormalTransform::ModelMatrix
                    } else {
                        NormalTransform::InverseTranspose
                    },
                    bump,
                    mesh,
                    ..Object::default()
                },
                brdf,
                plane,
                attenuation,
                ..Scene::default()
            };
            prop_assert!(scene.validate().is_ok(), "{:?}", scene.validate());
            prop_assert!(shadelab::render::check_assets(&scene).is_ok());
            let pixel = if aa { PixelMode::Aa } else { PixelMode::Centre };
            let film = render(&scene, &RenderSettings::new(12, 10).with_pixel(pixel));
            for p in film.pixels() {
                for c in p {
                    prop_assert!(c.is_finite() && *c >= 0.0, "{p:?} in {scene:?}");
                }
            }
        }
    }
}

mod supersampling {
    use super::*;

    /// The box average over each pixel of an n×n image from centre samples
    /// of a k× finer render, in f64.
    fn dense_mean(scene: &Scene, n: usize, k: usize) -> Vec<[f64; 3]> {
        let fine = render(
            scene,
            &RenderSettings::new(n * k, n * k).with_pixel(PixelMode::Centre),
        );
        let mut out = vec![[0.0f64; 3]; n * n];
        for j in 0..n {
            for i in 0..n {
                let sum = &mut out[j * n + i];
                for b in 0..k {
                    for a in 0..k {
                        let p = fine.get(i * k + a, j * k + b);
                        for c in 0..3 {
                            sum[c] += f64::from(p[c]) / (k * k) as f64;
                        }
                    }
                }
            }
        }
        out
    }

    /// The largest and the RMS difference of `got` from `want`, over every
    /// channel of every pixel.
    fn worst_and_rms(got: &[[f64; 3]], want: &[[f64; 3]]) -> (f64, f64) {
        let (mut worst, mut sq) = (0.0f64, 0.0f64);
        for (g, w) in got.iter().zip(want) {
            for c in 0..3 {
                let e = (g[c] - w[c]).abs();
                worst = worst.max(e);
                sq += e * e;
            }
        }
        (worst, (sq / (3 * got.len()) as f64).sqrt())
    }

    fn widened(film: &Film) -> Vec<[f64; 3]> {
        film.pixels().iter().map(|p| p.map(f64::from)).collect()
    }

    /// A soft-edged spot from above and in front, and a dim fill light.
    fn spot_and_fill(half_angle_deg: f32, inner_deg: f32) -> Vec<Light> {
        vec![
            Light::Spot {
                position: Vec3::new(1.0, 3.0, 1.0),
                direction: Vec3::new(-0.3, -1.0, -0.3).normalize(),
                half_angle_deg,
                exponent: 2.0,
                inner_deg: Some(inner_deg),
                color: Vec3::ONE,
            },
            Light::from_az_el(150.0, 40.0, Vec3::splat(0.3)),
        ]
    }

    /// The toolbox's aa (2×2, refined to 8×8 where the 2×2 spread or the
    /// second difference across neighbours says so) against a 32×32 box
    /// average from centre samples of a 32× finer render. Measured at 64² on
    /// a spot-lit ellipsoid standing on the plane, from above and in front:
    /// RMS 9.5e-4, worst pixel 2.1e-2 at the silhouette, where an 8×8 grid
    /// misjudges coverage by up to 1/16. Bounds: RMS 2e-3, worst 4e-2.
    #[test]
    fn aa_error_against_a_dense_reference() {
        let scene = Scene {
            plane: true,
            camera: Camera {
                view_az: 90.0,
                view_el: 60.0,
                extent: 2.0,
                ..Camera::default()
            },
            object: Object {
                scale: Vec3::new(1.0, 0.7, 0.8),
                ..Object::default()
            },
            lights: spot_and_fill(25.0, 18.0),
            ..Scene::default()
        };
        let n = 64;
        let aa = render(&scene, &RenderSettings::new(n, n));
        let want = dense_mean(&scene, n, 32);
        let (worst, rms) = worst_and_rms(&widened(&aa), &want);
        println!("toolbox aa vs 32×32: worst {worst:.2e}, RMS {rms:.2e}");
        assert!(rms < 2e-3, "{rms}");
        assert!(worst < 4e-2, "{worst}");
    }

    /// Meshes take the same adaptive aa (2×2, 8×8 where the 2×2 grid sees an
    /// edge: the silhouette, the mesh against the plane, facets), through
    /// the rasteriser strip by strip. A flat-shaded ico:2 on the plane, lit
    /// by a spot, from above and in front, at 64² against the 32×32 average:
    /// measured worst 1.8e-2, RMS 1.4e-3 (facet edges whose jump is below the
    /// thresholds keep their 2×2 grid); the uniform 4×4 grid the mesh path
    /// took before, 3.4e-2 and 2.7e-3. Bounds: worst 2.5e-2, RMS 2e-3, and
    /// both under ¾ of the 4×4 grid's.
    #[test]
    fn meshes_refine_their_edges() {
        use shadelab::render::MeshSpec;
        use shadelab::render::mesh::Shading;
        let scene = Scene {
            plane: true,
            camera: Camera {
                view_az: 90.0,
                view_el: 50.0,
                extent: 1.8,
                ..Camera::default()
            },
            object: Object {
                mesh: Some(MeshSpec {
                    mesh: "ico:2".to_string(),
                    shading: Shading::Flat,
                    renormalize: true,
                }),
                ..Object::default()
            },
            lights: spot_and_fill(30.0, 20.0),
            ..Scene::default()
        };
        let n = 64;
        let aa = render(&scene, &RenderSettings::new(n, n));
        let want = dense_mean(&scene, n, 32);
        let (worst, rms) = worst_and_rms(&widened(&aa), &want);
        println!("mesh aa vs 32×32: worst {worst:.2e}, RMS {rms:.2e}");
        let (worst4, rms4) = worst_and_rms(&dense_mean(&scene, n, 4), &want);
        println!("uniform 4×4 vs 32×32: worst {worst4:.2e}, RMS {rms4:.2e}");
        assert!(
            worst < 0.75 * worst4 && rms < 0.75 * rms4,
            "no better than 4×4"
        );
        assert!(rms < 2e-3, "{rms}");
        assert!(worst < 2.5e-2, "{worst}");
    }

    /// A mesh image of more than a million pixels renders in both pixel
    /// modes (its grids go strip by strip; a whole 4×4 G-buffer of it was
    /// over the rasteriser's limit, and such images came out black): the
    /// same pixels are lit in both, and aa differs from centre only near
    /// edges.
    #[test]
    fn large_mesh_images_render() {
        use shadelab::render::MeshSpec;
        use shadelab::render::mesh::Shading;
        let scene = Scene {
            object: Object {
                mesh: Some(MeshSpec {
                    mesh: "ico:2".to_string(),
                    shading: Shading::Gouraud,
                    renormalize: true,
                }),
                ..Object::default()
            },
            ..Scene::default()
        };
        let (w, h) = (1100, 1000);
        let aa = render(&scene, &RenderSettings::new(w, h));
        let centre = render(
            &scene,
            &RenderSettings::new(w, h).with_pixel(PixelMode::Centre),
        );
        let lit = |f: &Film| f.pixels().iter().filter(|p| p[0] > 0.02).count();
        let (a, c) = (lit(&aa), lit(&centre));
        println!("lit pixels: aa {a}, centre {c}");
        assert!(c > w * h / 2, "{c}: the mesh fills the middle");
        assert!(a.abs_diff(c) < c / 100, "aa {a}, centre {c}");
        let far = aa
            .pixels()
            .iter()
            .zip(centre.pixels())
            .filter(|(p, q)| (p[0] - q[0]).abs() > 0.05)
            .count();
        assert!(far < w * h / 100, "{far} pixels differ by more than 0.05");
    }

    /// The refinement thresholds apply on a perceptual scale: a dim spot
    /// (its pool 0.02 in linear radiance, below both thresholds measured
    /// linearly) still has its cone edge refined, since in an 8-bit PNG
    /// that edge spans 40 steps. Measured at 64² against the 32×32 average:
    /// largest 8-bit error 1 step, 0.34 % of values off; with the same
    /// thresholds on linear radiance 5 steps, 1.07 % (tried). Bounds: 3
    /// steps, 0.7 %.
    #[test]
    fn dark_edges_are_refined_as_an_8_bit_image_sees_them() {
        let scene = Scene {
            plane: true,
            camera: Camera {
                view_az: 90.0,
                view_el: 90.0,
                extent: 2.0,
                ..Camera::default()
            },
            ambient_light: Vec3::ZERO,
            lights: vec![Light::Spot {
                position: Vec3::new(0.0, 3.0, 0.0),
                direction: -Vec3::Y,
                half_angle_deg: 30.0,
                exponent: 0.0,
                inner_deg: None,
                color: Vec3::splat(0.025),
            }],
            ..Scene::default()
        };
        let n = 64;
        let aa = render(&scene, &RenderSettings::new(n, n));
        let want = dense_mean(&scene, n, 32);
        let (mut steps, mut off, mut brightest) = (0u8, 0usize, 0.0f64);
        for (got, want) in aa.pixels().iter().zip(&want) {
            for c in 0..3 {
                let d = shadelab::render::srgb8_exact(got[c])
                    .abs_diff(shadelab::reference::srgb8_exact(want[c]));
                steps = steps.max(d);
                off += usize::from(d > 0);
                brightest = brightest.max(want[c]);
            }
        }
        let share = off as f64 / (3 * n * n) as f64;
        println!(
            "dim spot: brightest {brightest:.3}, 8-bit max {steps}, {:.2}% off",
            100.0 * share
        );
        assert!(brightest < 1.0 / 32.0, "{brightest}: the pool is dim");
        assert!(steps <= 3, "{steps}");
        assert!(share < 0.007, "{share}");
    }
}

mod brdfs {
    use super::*;
    use shadelab::shade::brdf::Brdf;
    use std::f64::consts::PI;

    /// Renders `brdf` on the lab sphere (ka = 0, white, E = 1) with light
    /// `l` at pixel centres and compares with `exact(N, L, V)` (the radiance
    /// f·E·cos θi in f64) wherever N·V ≥ `min_nv`. Returns the worst error.
    fn against(
        brdf: Brdf,
        l: DVec3,
        min_nv: f64,
        exact: impl Fn(DVec3, DVec3, DVec3) -> f64,
    ) -> f64 {
        let scene = Scene {
            material: material(0.0, 1.0, 1.0, 1.0),
            brdf: Some(brdf),
            lights: vec![Light::Directional {
                direction: l.as_vec3(),
                color: Vec3::ONE,
            }],
            ..Scene::default()
        };
        let film = centre_render(&scene, SIZE);
        let v = DVec3::Z;
        let mut worst = 0.0f64;
        for j in 0..SIZE {
            for i in 0..SIZE {
                let (x, y) = centre(i, j, SIZE);
                let r2 = x * x + y * y;
                if r2 > 1.0 || (1.0 - r2).sqrt() < min_nv {
                    continue;
                }
                let n = DVec3::new(x, y, (1.0 - r2).sqrt());
                let want = if n.dot(l) > 0.0 { exact(n, l, v) } else { 0.0 };
                worst = worst.max((f64::from(film.get(i, j)[0]) - want).abs());
            }
        }
        worst
    }

    /// Cook-Torrance with f0 = 1 (F = 1) and α = 0.3, against the closed
    /// form D·G/(4(N·L)(N·V))·(N·L) in f64: GGX D = α²/(π((N·H)²(α²−1)+1)²),
    /// Smith G1(v) = 2/(1 + √(1 + α² tan²θv)). Bound 1e-4 at pixel centres.
    #[test]
    fn cook_torrance_matches_the_closed_form() {
        let a: f64 = 0.3;
        let g1 = |c: f64| {
            let tan2 = (1.0 - c * c) / (c * c);
            2.0 / (1.0 + (1.0 + a * a * tan2).sqrt())
        };
        for l in [
            DVec3::Z,
            DVec3::ONE.normalize(),
            DVec3::new(0.8, -0.2, 0.4).normalize(),
        ] {
            let worst = against(
                Brdf::CookTorrance {
                    alpha: 0.3,
                    f0: 1.0,
                },
                l,
                0.02,
                |n, l, v| {
                    let h = (l + v).normalize();
                    let (nl, nv, nh) = (n.dot(l), n.dot(v), n.dot(h));
                    let d = a * a / (PI * (nh * nh * (a * a - 1.0) + 1.0).powi(2));
                    d * g1(nl) * g1(nv) / (4.0 * nl * nv) * nl
                },
            );
            println!("cook-torrance L = {l}: worst {worst:.2e}");
            assert!(worst < 1e-4, "{worst}");
        }
    }

    /// Oren-Nayar (ρ = 0.8, σ = 0.5) against its formula with angles, away
    /// from the limb (N·V ≥ 0.1, where tan β stays moderate).
    #[test]
    fn oren_nayar_matches_the_formula_away_from_the_limb() {
        let (rho, s2) = (0.8, 0.25);
        let (ca, cb) = (1.0 - 0.5 * s2 / (s2 + 0.33), 0.45 * s2 / (s2 + 0.09));
        for l in [
            DVec3::ONE.normalize(),
            DVec3::new(-0.9, 0.1, 0.3).normalize(),
        ] {
            let worst = against(
                Brdf::OrenNayar {
                    albedo: 0.8,
                    sigma: 0.5,
                },
                l,
                0.1,
                |n, l, v| {
                    let (ti, to) = (n.dot(l).acos(), n.dot(v).acos());
                    let (alpha, beta) = (ti.max(to), ti.min(to));
                    let proj = |d: DVec3| d - n * n.dot(d);
                    let (pi_, po) = (proj(l), proj(v));
                    let cos_phi = if pi_.length() < 1e-12 || po.length() < 1e-12 {
                        0.0
                    } else {
                        pi_.normalize().dot(po.normalize())
                    };
                    rho / PI * (ca + cb * cos_phi.max(0.0) * alpha.sin() * beta.tan()) * ti.cos()
                },
            );
            println!("oren-nayar L = {l}: worst {worst:.2e}");
            assert!(worst < 1e-4, "{worst}");
        }
    }

    /// Lambert as a BRDF is the lecture's Lambert divided by π.
    #[test]
    fn lambert_brdf_is_lambert_over_pi() {
        let l = DVec3::new(0.3, 0.5, 0.8).normalize();
        let worst = against(Brdf::LambertBrdf { albedo: 1.0 }, l, 0.0, |n, l, _| {
            n.dot(l) / PI
        });
        assert!(worst < 1e-6, "{worst}");
    }
}

mod meshes {
    use super::*;
    use shadelab::render::MeshSpec;
    use shadelab::render::mesh::Shading;

    fn mesh_scene(mesh: &str, shading: Shading, base: &Scene) -> Scene {
        Scene {
            object: Object {
                mesh: Some(MeshSpec {
                    mesh: mesh.to_string(),
                    shading,
                    renormalize: true,
                }),
                ..Object::default()
            },
            ..base.clone()
        }
    }

    /// Phong shading on ico:5 at 256², through the whole renderer, within
    /// 1/255 of the exact sphere in pixels well inside the silhouette
    /// (x² + y² ≤ 0.8²), for n ≤ 100.
    #[test]
    fn phong_shading_on_ico5_is_the_sphere() {
        for (model, n) in [
            (Model::Phong, 100.0),
            (Model::BlinnPhong, 100.0),
            (Model::BlinnPhong, 10.0),
        ] {
            let base = Scene {
                model,
                material: material(0.1, 0.6, 0.3, n),
                lights: vec![Light::Directional {
                    direction: Vec3::ONE.normalize(),
                    color: Vec3::ONE,
                }],
                ..Scene::default()
            };
            let exact = centre_render(&base, SIZE);
            let mesh = centre_render(&mesh_scene("ico:5", Shading::Phong, &base), SIZE);
            let mut worst = 0.0f32;
            for j in 0..SIZE {
                for i in 0..SIZE {
                    let (x, y) = centre(i, j, SIZE);
                    if x * x + y * y > 0.64 {
                        continue;
                    }
                    for c in 0..3 {
                        worst = worst.max((mesh.get(i, j)[c] - exact.get(i, j)[c]).abs());
                    }
                }
            }
            println!("ico:5 {model} n = {n}: worst {worst:.2e}");
            assert!(worst < 1.0 / 255.0, "{worst}");
        }
    }

    /// Gouraud on uv:8 with the highlight between vertices: H points at the
    /// middle of a quad, and the interpolated colour reaches less than half
    /// the exact peak (measured: 0.0000 against 0.9989 at n = 200); Phong
    /// shading on the same mesh finds it.
    #[test]
    fn gouraud_misses_a_highlight_between_vertices() {
        // uv:8: meridians every 45° (φ = 0 faces +z), rings every 45° of
        // latitude. The middle of the quad between φ ∈ [0°, 45°] and
        // latitude ∈ [0°, 45°] is at φ = 22.5°, latitude 22.5°.
        let (phi, lat) = (22.5f64.to_radians(), 22.5f64.to_radians());
        let h = DVec3::new(lat.cos() * phi.sin(), lat.sin(), lat.cos() * phi.cos());
        // L = 2(H·V)H − V makes H the half vector for V = +z.
        let l = (2.0 * h.z * h - DVec3::Z).normalize();
        let base = Scene {
            material: material(0.0, 0.0, 1.0, 200.0),
            lights: vec![Light::Directional {
                direction: l.as_vec3(),
                color: Vec3::ONE,
            }],
            ..Scene::default()
        };
        let peak = |f: &Film| f.pixels().iter().map(|p| p[0]).fold(0.0f32, f32::max);
        let exact = peak(&centre_render(&base, SIZE));
        let gouraud = peak(&centre_render(
            &mesh_scene("uv:8", Shading::Gouraud, &base),
            SIZE,
        ));
        let phong = peak(&centre_render(
            &mesh_scene("uv:8", Shading::Phong, &base),
            SIZE,
        ));
        println!("uv:8 peaks: exact {exact:.4}, Gouraud {gouraud:.4}, Phong {phong:.4}");
        assert!(exact > 0.99);
        assert!(gouraud < 0.5 * exact, "{gouraud}");
        assert!(phong > 0.9 * exact, "{phong}");
    }
}

mod maps {
    use super::*;
    use shadelab::render::mesh::Shading;
    use shadelab::render::{BumpSpec, HIGH_POLY, MeshSpec, NormalMapSpec};
    use shadelab::shade::brdf::Brdf;

    /// Looking straight down the y axis at a 33² image, the centre pixel's
    /// ray meets the sphere exactly at its north pole, where the (u, v)
    /// frame degenerates: bump maps, normal maps and Ward's tangent stay
    /// finite there, and bump strength 0 is the plain sphere.
    #[test]
    fn maps_are_finite_at_the_exact_pole() {
        let top = Camera {
            view_az: 90.0,
            view_el: 0.0,
            ..Camera::default()
        };
        let plain = Scene {
            camera: top,
            lights: vec![Light::directional(Vec3::new(0.2, 1.0, 0.3), Vec3::ONE).expect("unit")],
            ..Scene::default()
        };
        let n = 33;
        let reference = centre_render(&plain, n);
        let mut cases = Vec::new();
        for source in ["bumps", "ridges", "noise", "textures/noise_height.png"] {
            for strength in [0.0, 0.03, 1.0, 1e6] {
                let mut s = plain.clone();
                s.object.bump = Some(BumpSpec {
                    source: source.to_string(),
                    strength,
                });
                cases.push((format!("bump {source} × {strength}"), s));
            }
        }
        for file in ["textures/bumps_normal.png", HIGH_POLY] {
            let mut s = plain.clone();
            s.object.normal_map = Some(NormalMapSpec {
                file: file.to_string(),
                y_down: false,
            });
            cases.push((format!("normal map {file}"), s));
        }
        let mut ward = plain.clone();
        ward.brdf = Some(Brdf::Ward {
            rho_d: 0.3,
            rho_s: 0.5,
            alpha_x: 0.05,
            alpha_y: 0.3,
        });
        cases.push(("ward".to_string(), ward));
        let mut mesh = plain.clone();
        mesh.object.mesh = Some(MeshSpec {
            mesh: "uv:16".to_string(),
            shading: Shading::Phong,
            renormalize: true,
        });
        mesh.object.bump = Some(BumpSpec {
            source: "noise".to_string(),
            strength: 0.1,
        });
        cases.push(("mesh + bump".to_string(), mesh));
        for (name, scene) in &cases {
            shadelab::render::check_assets(scene).unwrap_or_else(|e| panic!("{name}: {e}"));
            for pixel in [PixelMode::Centre, PixelMode::Aa] {
                let film = render(scene, &RenderSettings::new(n, n).with_pixel(pixel));
                for p in film.pixels() {
                    assert!(
                        p.iter().all(|c| c.is_finite() && *c >= 0.0),
                        "{name}: {p:?}"
                    );
                }
                if name.ends_with("× 0") && pixel == PixelMode::Centre {
                    assert_eq!(film.max_abs_diff(&reference), 0.0, "{name}");
                }
            }
        }
        let pole = reference.get(16, 16);
        assert!(pole[0] > 0.5, "the pole is lit: {pole:?}");
    }

    /// The lecture's point: a low-polygon mesh with a normal map baked from
    /// the high-polygon model looks like the high-polygon mesh. uv:12 flat
    /// with the high-poly normals against ico:5 Phong, and uv:12 flat alone:
    /// inside the silhouette (r ≤ 0.9) the mapped mesh is far closer
    /// (measured RMS 0.017 against 0.115). What is left is where the flat
    /// face sits inside the sphere: a pixel sees the face at a point whose
    /// direction from the centre, and so its mapped normal, is not quite the
    /// sphere's normal under that pixel.
    #[test]
    fn low_poly_with_a_normal_map_looks_high_poly() {
        let base = Scene::default();
        let with = |mesh: &str, shading: Shading, map: Option<&str>| {
            let mut s = base.clone();
            s.object.mesh = Some(MeshSpec {
                mesh: mesh.to_string(),
                shading,
                renormalize: true,
            });
            s.object.normal_map = map.map(|f| NormalMapSpec {
                file: f.to_string(),
                y_down: false,
            });
            centre_render(&s, SIZE)
        };
        let high = with("ico:5", Shading::Phong, None);
        let low = with("uv:12", Shading::Flat, None);
        let mapped = with("uv:12", Shading::Flat, Some(HIGH_POLY));
        let rms_inside = |a: &Film, b: &Film| {
            let (mut sq, mut count) = (0.0f64, 0);
            for j in 0..SIZE {
                for i in 0..SIZE {
                    let (x, y) = centre(i, j, SIZE);
                    if x * x + y * y > 0.9 * 0.9 {
                        continue;
                    }
                    for c in 0..3 {
                        sq += f64::from(a.get(i, j)[c] - b.get(i, j)[c]).powi(2);
                    }
                    count += 3;
                }
            }
            (sq / f64::from(count)).sqrt()
        };
        let (e_low, e_mapped) = (rms_inside(&low, &high), rms_inside(&mapped, &high));
        println!(
            "vs ico:5 Phong, r ≤ 0.9: uv:12 flat RMS {e_low:.4}, uv:12 + normal map RMS {e_mapped:.4}"
        );
        assert!(e_mapped < 0.2 * e_low, "{e_mapped} vs {e_low}");
        assert!(e_mapped < 0.025, "{e_mapped}");
    }
}

mod textures {
    use super::*;

    /// An albedo texture is sRGB-encoded: a uniform texture of (188, 64, 255)
    /// shades as the decoded linear albedo (0.503, 0.0513, 1) times N·L, not
    /// as k/255 (0.737, 0.251, 1). Bound 1e-5 at every pixel centre.
    #[test]
    fn albedo_texture_is_decoded_from_srgb() {
        let dir = tempfile::tempdir().expect("a temp dir");
        let path = dir.path().join("flat.png");
        let rgb: Vec<u8> = [188u8, 64, 255].repeat(8 * 4);
        image::RgbImage::from_raw(8, 4, rgb)
            .expect("8×4")
            .save(&path)
            .expect("saved");
        let l = DVec3::new(0.2, 0.3, 1.0).normalize();
        let mut scene = Scene {
            material: material(0.0, 1.0, 0.0, 1.0),
            model: Model::Lambert,
            lights: vec![Light::Directional {
                direction: l.as_vec3(),
                color: Vec3::ONE,
            }],
            ..Scene::default()
        };
        scene.object.texture = Some(path.display().to_string());
        shadelab::render::check_assets(&scene).expect("the texture loads");
        let n = 64;
        let film = centre_render(&scene, n);
        let albedo = [188.0, 64.0, 255.0].map(|k: f64| shadelab::render::srgb_decode(k / 255.0));
        let mut worst = 0.0f64;
        for j in 0..n {
            for i in 0..n {
                let (x, y) = centre(i, j, n);
                let r2 = x * x + y * y;
                if r2 > 1.0 {
                    continue;
                }
                let nl = DVec3::new(x, y, (1.0 - r2).sqrt()).dot(l).max(0.0);
                for (got, a) in film.get(i, j).iter().zip(albedo) {
                    worst = worst.max((f64::from(*got) - a * nl).abs());
                }
            }
        }
        assert!(worst < 1e-5, "{worst}");
    }
}

/// The toolbox's aa across hard edges on the plane, against a reference
/// that knows where the edges are: the Foundation's bound, 1/255 in every
/// pixel, met where an 8×8 grid is not.
mod edges {
    use super::*;
    use shadelab::reference::Rule;
    use shadelab::render::supersample;

    const SPOT: DVec3 = DVec3::new(2.2, 3.0, 0.0);
    const HALF_DEG: f64 = 15.0;
    const SPOT_RGB: [f64; 3] = [1.0, 0.9, 0.7];
    const SUN_RGB: [f64; 3] = [0.5, 0.5, 0.6];
    const EXTENT: f64 = 3.5;
    const N: usize = 40;

    fn sun() -> Vec3 {
        Vec3::new(-1.0, 1.5, 0.7).normalize()
    }

    /// Looking straight down on the plane (orthographic: image x is world x,
    /// image y is world −z): the sphere's disk, its shadow in a slanting
    /// sun, and a spot's pool, a circle, beside it (the spot reaches neither
    /// the sphere nor its shadow: the sphere is 20.7° to 51.9° off the
    /// spot's axis, the cone 15°).
    fn scene() -> Scene {
        Scene {
            plane: true,
            camera: Camera {
                view_az: 90.0,
                view_el: 0.0,
                extent: EXTENT as f32,
                fov_deg: None,
            },
            material: material(0.1, 0.7, 0.4, 10.0),
            model: Model::BlinnPhong,
            lights: vec![
                Light::Spot {
                    position: SPOT.as_vec3(),
                    direction: Vec3::NEG_Y,
                    half_angle_deg: HALF_DEG as f32,
                    exponent: 0.0,
                    inner_deg: None,
                    color: Vec3::new(1.0, 0.9, 0.7),
                },
                Light::Directional {
                    direction: sun(),
                    color: Vec3::new(0.5, 0.5, 0.6),
                },
            ],
            ..Scene::default()
        }
    }

    /// Lo in f64 at world point `p` with normal `n` seen from above, the
    /// sphere under the scene's Blinn-Phong, the plane under Lambert, each
    /// light's term E·(kd·max(0, N·L)·diffuse + ks·spec·specular).
    fn shade(p: DVec3, on_sphere: bool) -> [f64; 3] {
        let l_sun = sun().as_dvec3().normalize();
        let v = DVec3::Y;
        let (n, m) = if on_sphere {
            (p, material(0.1, 0.7, 0.4, 10.0))
        } else {
            (DVec3::Y, PLANE_MATERIAL)
        };
        let mut out = [0.0; 3];
        let mut add = |wi: DVec3, e: [f64; 3]| {
            let nl = n.dot(wi);
            if nl <= 0.0 {
                return;
            }
            let spec = if on_sphere {
                n.dot((wi + v).normalize())
                    .max(0.0)
                    .powf(f64::from(m.shininess))
            } else {
                0.0
            };
            for c in 0..3 {
                out[c] += e[c]
                    * (f64::from(m.kd) * nl * f64::from(m.diffuse_color[c])
                        + f64::from(m.ks) * spec * f64::from(m.specular_color[c]));
            }
        };
        // The spot: inside the cone w·d > cos θ, w from the light to p.
        let to = SPOT - p;
        let inside = (-to.normalize()).dot(DVec3::NEG_Y) > HALF_DEG.to_radians().cos();
        assert!(!(inside && on_sphere), "the spot must miss the sphere");
        if inside {
            assert!(!blocked(p, to.normalize(), to.length()), "or its shadow");
            add(to.normalize(), SPOT_RGB);
        }
        if on_sphere || !blocked(p, l_sun, f64::INFINITY) {
            add(l_sun, SUN_RGB);
        }
        for (c, o) in out.iter_mut().enumerate() {
            *o += f64::from(m.ka) * f64::from(m.ambient_color[c]);
        }
        out
    }

    /// Whether the unit sphere meets the ray p + t·w for 0 < t < reach.
    fn blocked(p: DVec3, w: DVec3, reach: f64) -> bool {
        let b = p.dot(w);
        let disc = b * b - (p.length_squared() - 1.0);
        disc > 0.0 && {
            let t = -b - disc.sqrt();
            t > 0.0 && t < reach
        }
    }

    /// The real roots of a x² + b x + c.
    fn roots(a: f64, b: f64, c: f64) -> Vec<f64> {
        let disc = b * b - 4.0 * a * c;
        if disc < 0.0 || a == 0.0 {
            return Vec::new();
        }
        let q = -0.5 * (b + b.signum() * disc.sqrt());
        vec![q / a, c / q]
    }

    /// ∫ Lo dx over [x0, x1] along world row z: split at every edge the
    /// row crosses, each found in closed form (the disk, the pool's circle,
    /// the shadow's conic) or, the sun's terminator on the sphere, by
    /// bisection on N·L; the sphere's stretches integrated in φ, x =
    /// s·sin φ (s = √(1 − z²)), where its normal is smooth up to the rim.
    fn row_integral(z: f64, x0: f64, x1: f64, rule: &Rule) -> [f64; 3] {
        let l = sun().as_dvec3().normalize();
        let mut cuts = vec![x0, x1];
        let s2 = 1.0 - z * z;
        if s2 > 0.0 {
            cuts.extend([-s2.sqrt(), s2.sqrt()]);
        }
        let r = 4.0 * HALF_DEG.to_radians().tan();
        let pool = r * r - z * z;
        if pool > 0.0 {
            cuts.extend([SPOT.x - pool.sqrt(), SPOT.x + pool.sqrt()]);
        }
        // Shadow: |p|² − (p·L)² = 1 with p = (x, −1, z).
        let k = -l.y + z * l.z;
        cuts.extend(roots(1.0 - l.x * l.x, -2.0 * l.x * k, z * z - k * k));
        cuts.retain(|&c| c >= x0 && c <= x1);
        cuts.sort_by(f64::total_cmp);
        let mut sum = [0.0; 3];
        for pair in cuts.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            if b - a <= 0.0 {
                continue;
            }
            let mid = 0.5 * (a + b);
            if s2 > 0.0 && mid * mid < s2 {
                let s = s2.sqrt();
                let (pa, pb) = (
                    (a / s).clamp(-1.0, 1.0).asin(),
                    (b / s).clamp(-1.0, 1.0).asin(),
                );
                let normal = |phi: f64| DVec3::new(s * phi.sin(), s * phi.cos(), z);
                // The terminator N·L = 0 between pa and pb.
                let mut phis = vec![pa, pb];
                let steps = 64;
                for i in 0..steps {
                    let (u, v) = (
                        pa + (pb - pa) * i as f64 / steps as f64,
                        pa + (pb - pa) * (i + 1) as f64 / steps as f64,
                    );
                    let g = |phi: f64| normal(phi).dot(l);
                    if g(u).signum() != g(v).signum() {
                        let (mut lo, mut hi) = (u, v);
                        for _ in 0..80 {
                            let m = 0.5 * (lo + hi);
                            if g(m).signum() == g(lo).signum() {
                                lo = m;
                            } else {
                                hi = m;
                            }
                        }
                        phis.push(0.5 * (lo + hi));
                    }
                }
                phis.sort_by(f64::total_cmp);
                for w in phis.windows(2) {
                    let (c, d) = (w[0], w[1]);
                    for (t, wt) in rule.x.iter().zip(&rule.w) {
                        let phi = 0.5 * (c + d) + 0.5 * (d - c) * t;
                        let v = shade(normal(phi), true);
                        let jac = 0.5 * (d - c) * wt * s * phi.cos();
                        for ch in 0..3 {
                            sum[ch] += v[ch] * jac;
                        }
                    }
                }
            } else {
                for (t, wt) in rule.x.iter().zip(&rule.w) {
                    let x = mid + 0.5 * (b - a) * t;
                    let v = shade(DVec3::new(x, -1.0, z), false);
                    for ch in 0..3 {
                        sum[ch] += v[ch] * 0.5 * (b - a) * wt;
                    }
                }
            }
        }
        sum
    }

    /// The box average of every pixel: 512 rows a pixel (midpoint rule:
    /// the row integral is continuous with kinks and √ ends where an edge
    /// is tangent to a row, which costs at most about 3e-5 here), each row
    /// exact to rounding.
    fn reference() -> Vec<[f64; 3]> {
        let rule = Rule::gauss_legendre(12);
        let rows = 512;
        let px = 2.0 * EXTENT / N as f64;
        let mut out = vec![[0.0; 3]; N * N];
        for j in 0..N {
            for i in 0..N {
                let (x0, y0) = (-EXTENT + px * i as f64, EXTENT - px * j as f64);
                let acc = &mut out[j * N + i];
                for r in 0..rows {
                    let y = y0 - px * (r as f64 + 0.5) / rows as f64;
                    let v = row_integral(-y, x0, x0 + px, &rule);
                    for c in 0..3 {
                        acc[c] += v[c] / (px * rows as f64);
                    }
                }
            }
        }
        out
    }

    /// Measured at 40²: the toolbox's aa worst 1.79e-3 (bound 1/255 =
    /// 3.9e-3); a uniform 8×8 grid, what its refined pixels took before,
    /// worst 1.60e-2, so the bound is one the old aa fails.
    #[test]
    fn hard_edges_on_the_plane_meet_the_foundation_bound() {
        let scene = scene();
        let want = reference();
        let got = render(&scene, &RenderSettings::new(N, N));
        let mut grid = vec![[0.0f64; 3]; N * N];
        supersample(&scene, N, N, 8, &mut grid, |v| v).unwrap();
        let worst = |img: &dyn Fn(usize) -> [f64; 3]| {
            let (mut worst, mut at) = (0.0f64, 0);
            for (k, w) in want.iter().enumerate() {
                let g = img(k);
                for c in 0..3 {
                    let e = (g[c] - w[c]).abs();
                    if e > worst {
                        (worst, at) = (e, k);
                    }
                }
            }
            (worst, (at % N, at / N))
        };
        let (aa, aa_at) = worst(&|k| got.pixels()[k].map(f64::from));
        let (g8, g8_at) = worst(&|k| grid[k]);
        println!("aa worst {aa:.2e} at {aa_at:?}; 8×8 grid worst {g8:.2e} at {g8_at:?}");
        let lit = want.iter().filter(|v| v[0] > 0.5).count();
        assert!(lit > 20, "the pool is in view ({lit} bright pixels)");
        assert!(aa <= 1.0 / 255.0, "{aa}");
        assert!(g8 > 2.0 / 255.0, "{g8}");
    }
}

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
        /// plane, attenuation from lights at the surface.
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
                    ..Object::default()
                },
                plane,
                attenuation,
                ..Scene::default()
            };
            prop_assert!(scene.validate().is_ok(), "{:?}", scene.validate());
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

    /// The toolbox's aa (2×2, refined to 8×8 where the 2×2 spread or the
    /// second difference across neighbours says so) against a 32×32 box
    /// average from centre samples of a 32× finer render. Measured at 64² on
    /// a spot-lit ellipsoid standing on the plane, from above and in front:
    /// RMS 9.1e-4, worst pixel 2.1e-2 at the silhouette, where an 8×8 grid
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
            lights: vec![
                Light::Spot {
                    position: Vec3::new(1.0, 3.0, 1.0),
                    direction: Vec3::new(-0.3, -1.0, -0.3).normalize(),
                    half_angle_deg: 25.0,
                    exponent: 2.0,
                    inner_deg: Some(18.0),
                    color: Vec3::ONE,
                },
                Light::from_az_el(150.0, 40.0, Vec3::splat(0.3)),
            ],
            ..Scene::default()
        };
        let (n, k) = (64, 32);
        let aa = render(&scene, &RenderSettings::new(n, n));
        let fine = render(
            &scene,
            &RenderSettings::new(n * k, n * k).with_pixel(PixelMode::Centre),
        );
        let (mut worst, mut sq) = (0.0f64, 0.0f64);
        for j in 0..n {
            for i in 0..n {
                let mut sum = [0.0f64; 3];
                for b in 0..k {
                    for a in 0..k {
                        let p = fine.get(i * k + a, j * k + b);
                        for c in 0..3 {
                            sum[c] += f64::from(p[c]);
                        }
                    }
                }
                let got = aa.get(i, j);
                for c in 0..3 {
                    let e = (f64::from(got[c]) - sum[c] / (k * k) as f64).abs();
                    worst = worst.max(e);
                    sq += e * e;
                }
            }
        }
        let rms = (sq / (3 * n * n) as f64).sqrt();
        println!("toolbox aa vs 32×32: worst {worst:.2e}, RMS {rms:.2e}");
        assert!(rms < 2e-3, "{rms}");
        assert!(worst < 4e-2, "{worst}");
    }
}

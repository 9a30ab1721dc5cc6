//! Accuracy of the renderer against an independent f64 reference
//! (src/reference.rs), at 256², in both pixel modes, with directional lights,
//! point lights (general, close, grazing, behind) and both together; the
//! reference's own
//! error bound, proved by self-tests; and property tests of the output and
//! of the f32 lobes near their peak.
//!
//! Bounds: centre mode within 1e-4 absolute of the closed form in every pixel
//! and channel; aa within 1/255 of the exact pixel integral; the 8-bit PNG of
//! a combined scene equal to the correctly rounded sRGB of the reference in
//! ≥ 99.9 % of pixels and never off by more than one code.
//!
//! Every accuracy test prints, for each case, the largest absolute error, the
//! pixel where it occurs and how many pixels are off by more than 1e-5.

use std::f64::consts::{PI, TAU};
use std::time::Instant;

use glam::{DVec3, Vec3};
use proptest::prelude::*;
use proptest::test_runner::{Config as PropConfig, RngSeed, TestRunner};
use shadelab::reference::{self, Class, Quality, Reference, Rgb, Rule};
use shadelab::render::{Film, PixelMode, RenderSettings, Scene, render};
use shadelab::shade::{HalfVector, Light, Material, Model, blinn_phong, phong};

const SIZE: usize = 256;
const CENTRE_BOUND: f64 = 1e-4;
const AA_BOUND: f64 = 1.0 / 255.0;
const REPORT_LEVEL: f64 = 1e-5;
const SHININESS: [f32; 5] = [1.0, 10.0, 100.0, 1000.0, 100_000.0];

// ---------------------------------------------------------------------------
// Cases
// ---------------------------------------------------------------------------

/// The four light directions of the accuracy cases.
fn light_dirs() -> Vec<(&'static str, Vec3)> {
    let g = 89f64.to_radians();
    vec![
        ("L=V", Vec3::Z),
        ("L=(1,1,1)/√3", Vec3::ONE),
        (
            "L=(sin89°,0,cos89°)",
            Vec3::new(g.sin() as f32, 0.0, g.cos() as f32),
        ),
        (
            "L=(½,½,−√½)",
            Vec3::new(0.5, 0.5, -std::f32::consts::FRAC_1_SQRT_2),
        ),
    ]
}

/// The four point-light positions of the accuracy cases: general, close
/// (the lit cap N_z > 2/3 is small and the lobe twice as narrow as for a
/// light at infinity), grazing (the lit region is a lune at the right limb)
/// and behind (the lit cap N·a > 1 lies wholly on the far side: the image is
/// black).
fn light_positions() -> Vec<(&'static str, Vec3)> {
    vec![
        ("P=(2,2,3)", Vec3::new(2.0, 2.0, 3.0)),
        ("P=(0,0,1.5) close", Vec3::new(0.0, 0.0, 1.5)),
        ("P=(3,0,0.2) grazing", Vec3::new(3.0, 0.0, 0.2)),
        ("P=(½,½,−2) behind", Vec3::new(0.5, 0.5, -2.0)),
    ]
}

const POINT_SHININESS: [f32; 3] = [10.0, 1000.0, 100_000.0];

/// A white sphere, Ia = 1, one white light, black background.
fn white_scene(model: Model, ka: f32, kd: f32, ks: f32, n: f32, dir: Vec3) -> Scene {
    white_scene_lit(
        model,
        ka,
        kd,
        ks,
        n,
        Light::directional(dir, Vec3::ONE).expect("a valid direction"),
    )
}

/// [`white_scene`] with a white point light at `position`.
fn point_scene(model: Model, ka: f32, kd: f32, ks: f32, n: f32, position: Vec3) -> Scene {
    white_scene_lit(
        model,
        ka,
        kd,
        ks,
        n,
        Light::Point {
            position,
            color: Vec3::ONE,
        },
    )
}

fn white_scene_lit(model: Model, ka: f32, kd: f32, ks: f32, n: f32, light: Light) -> Scene {
    Scene {
        material: Material {
            ka,
            kd,
            ks,
            shininess: n,
            ambient_color: Vec3::ONE,
            diffuse_color: Vec3::ONE,
            specular_color: Vec3::ONE,
        },
        model,
        lights: vec![light],
        ambient_light: Vec3::ONE,
        background: Vec3::ZERO,
        ..Scene::default()
    }
}

struct Case {
    name: String,
    scene: Scene,
}

fn lambert_cases() -> Vec<Case> {
    light_dirs()
        .into_iter()
        .map(|(ln, d)| Case {
            name: format!("lambert {ln}"),
            scene: white_scene(Model::Lambert, 0.0, 1.0, 0.0, 32.0, d),
        })
        .collect()
}

fn specular_cases(model: Model) -> Vec<Case> {
    let mut out = Vec::new();
    for n in SHININESS {
        for (ln, d) in light_dirs() {
            out.push(Case {
                name: format!("{model} n={n} {ln}"),
                scene: white_scene(model, 0.0, 0.0, 1.0, n, d),
            });
        }
    }
    out
}

fn combined_cases() -> Vec<Case> {
    [Model::BlinnPhong, Model::Phong]
        .into_iter()
        .map(|model| Case {
            name: format!("combined {model} ka=0.1 kd=0.6 ks=0.3 n=100 L=(1,1,1)/√3"),
            scene: white_scene(model, 0.1, 0.6, 0.3, 100.0, Vec3::ONE),
        })
        .collect()
}

fn point_lambert_cases() -> Vec<Case> {
    light_positions()
        .into_iter()
        .map(|(ln, p)| Case {
            name: format!("lambert {ln}"),
            scene: point_scene(Model::Lambert, 0.0, 1.0, 0.0, 32.0, p),
        })
        .collect()
}

fn point_specular_cases(model: Model) -> Vec<Case> {
    let mut out = Vec::new();
    for n in POINT_SHININESS {
        for (ln, p) in light_positions() {
            out.push(Case {
                name: format!("{model} n={n} {ln}"),
                scene: point_scene(model, 0.0, 0.0, 1.0, n, p),
            });
        }
    }
    out
}

/// A directional and a point light together, coloured, on a coloured
/// sphere in front of a grey background: every term, and the terminator of
/// each light crossing the other's.
fn mixed_scene() -> Scene {
    Scene {
        material: Material {
            ka: 0.1,
            kd: 0.6,
            ks: 0.3,
            shininess: 1000.0,
            ambient_color: Vec3::ONE,
            diffuse_color: Vec3::new(0.8, 0.5, 0.3),
            specular_color: Vec3::ONE,
        },
        model: Model::BlinnPhong,
        lights: vec![
            Light::directional(Vec3::ONE, Vec3::new(1.0, 0.9, 0.8)).expect("a valid direction"),
            Light::Point {
                position: Vec3::new(-2.0, 1.0, 3.0),
                color: Vec3::new(0.3, 0.6, 1.0),
            },
        ],
        ambient_light: Vec3::ONE,
        background: Vec3::splat(0.2),
        ..Scene::default()
    }
}

fn mixed_cases() -> Vec<Case> {
    vec![Case {
        name: "blinn-phong n=1000 L=(1,1,1)/√3 + P=(−2,1,3), coloured".into(),
        scene: mixed_scene(),
    }]
}

// ---------------------------------------------------------------------------
// Comparison
// ---------------------------------------------------------------------------

struct Stats {
    max_err: f64,
    at: (usize, usize, usize),
    reference: f64,
    rendered: f32,
    over_report: usize,
    over_bound: usize,
}

fn compare(film: &Film, reference: impl Fn(usize, usize) -> Rgb, bound: f64) -> Stats {
    assert_eq!((film.width(), film.height()), (SIZE, SIZE), "film size");
    let mut st = Stats {
        max_err: -1.0,
        at: (0, 0, 0),
        reference: 0.0,
        rendered: 0.0,
        over_report: 0,
        over_bound: 0,
    };
    for j in 0..SIZE {
        for i in 0..SIZE {
            let got = film.get(i, j);
            let want = reference(i, j);
            let (mut over_report, mut over_bound) = (false, false);
            for c in 0..3 {
                // NaN counts as an infinite error.
                let err = (f64::from(got[c]) - want[c]).abs();
                let err = if err.is_nan() { f64::INFINITY } else { err };
                over_report |= err > REPORT_LEVEL;
                over_bound |= err > bound;
                if err > st.max_err {
                    st.max_err = err;
                    st.at = (i, j, c);
                    st.reference = want[c];
                    st.rendered = got[c];
                }
            }
            st.over_report += usize::from(over_report);
            st.over_bound += usize::from(over_bound);
        }
    }
    st
}

fn describe(name: &str, st: &Stats, bound: f64) -> String {
    let (i, j, c) = st.at;
    format!(
        "{name:<52} max |err| {:.3e} at pixel ({i}, {j}) channel {c}: reference {:.9}, rendered {:.9}; \
         {} pixels off by > 1e-5, {} by > the bound {bound:.3e}",
        st.max_err, st.reference, st.rendered, st.over_report, st.over_bound
    )
}

/// Renders every case of a family in one pixel mode, compares each pixel and
/// channel with the reference, prints every case and fails naming each case
/// that broke the bound.
fn run_family(family: &str, cases: Vec<Case>, mode: PixelMode) {
    let bound = match mode {
        PixelMode::Centre => CENTRE_BOUND,
        PixelMode::Aa => AA_BOUND,
    };
    let settings = RenderSettings::new(SIZE, SIZE).with_pixel(mode);
    let mut failures = Vec::new();
    let mut lines = Vec::new();
    for case in &cases {
        case.scene.validate().expect("test scenes are valid");
        let r = Reference::new(&case.scene);
        let t = Instant::now();
        let film = render(&case.scene, &settings);
        let t_render = t.elapsed();
        let t = Instant::now();
        let st = match mode {
            PixelMode::Centre => {
                let img = r.centre_image(SIZE, SIZE);
                compare(&film, |i, j| img[j * SIZE + i], bound)
            }
            PixelMode::Aa => {
                let img = r.aa_image(SIZE, SIZE, Quality::STANDARD);
                assert!(
                    img.max_err() <= reference::ESTIMATE_LIMIT,
                    "REFERENCE (not the renderer) failed to converge on {}: estimate {:e}",
                    case.name,
                    img.max_err()
                );
                compare(&film, |i, j| img.get(i, j), bound)
            }
        };
        let t_ref = t.elapsed();
        let line = format!(
            "{}  [render {:.0} ms, reference {:.0} ms]",
            describe(&format!("{mode} {}", case.name), &st, bound),
            t_render.as_secs_f64() * 1e3,
            t_ref.as_secs_f64() * 1e3
        );
        eprintln!("{line}");
        if st.over_bound > 0 {
            failures.push(describe(&case.name, &st, bound));
        }
        lines.push(line);
    }
    eprintln!(
        "--- {family} {mode}: {} cases, {} failing",
        cases.len(),
        failures.len()
    );
    assert!(
        failures.is_empty(),
        "{family} in {mode} mode: {} of {} cases exceed the bound {bound:.3e}:\n{}\n\nall cases:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n"),
        lines.join("\n")
    );
}

#[test]
fn lambert_centre() {
    run_family("lambert", lambert_cases(), PixelMode::Centre);
}

#[test]
fn lambert_aa() {
    run_family("lambert", lambert_cases(), PixelMode::Aa);
}

#[test]
fn phong_centre() {
    run_family("phong", specular_cases(Model::Phong), PixelMode::Centre);
}

#[test]
fn phong_aa() {
    run_family("phong", specular_cases(Model::Phong), PixelMode::Aa);
}

#[test]
fn blinn_phong_centre() {
    run_family(
        "blinn-phong",
        specular_cases(Model::BlinnPhong),
        PixelMode::Centre,
    );
}

#[test]
fn blinn_phong_aa() {
    run_family(
        "blinn-phong",
        specular_cases(Model::BlinnPhong),
        PixelMode::Aa,
    );
}

/// Asserts that aa keeps its own error bound, the default 1e-5 (not just
/// 1/255), in every pixel of each named scene, against the reference.
fn assert_aa_within_its_own_bound(cases: Vec<(String, Scene)>) {
    assert_aa_within(cases, &[RenderSettings::default().tolerance]);
}

/// [`assert_aa_within_its_own_bound`] at each tolerance of `tols` (one
/// reference per scene for all of them).
fn assert_aa_within(cases: Vec<(String, Scene)>, tols: &[f32]) {
    let mut failures = Vec::new();
    for (name, scene) in cases {
        let img = Reference::new(&scene).aa_image(SIZE, SIZE, Quality::STANDARD);
        assert!(img.max_err() <= reference::ESTIMATE_LIMIT, "{name}");
        for &tol in tols {
            let mut settings = RenderSettings::new(SIZE, SIZE).with_pixel(PixelMode::Aa);
            settings.tolerance = tol;
            let bound = f64::from(tol) + reference::ESTIMATE_LIMIT;
            let st = compare(&render(&scene, &settings), |i, j| img.get(i, j), bound);
            let line = describe(&format!("{name}, tolerance {tol:e}"), &st, bound);
            eprintln!("{line}");
            if st.over_bound > 0 {
                failures.push(line);
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Where the terminator cuts a wide lobe (the gated specular term jumps
/// there by up to (N·H)^n ≈ 0.56^n, above 1/255 for n ≤ 9 only, so the
/// families above would not see a wrong gate at n = 10), aa keeps its own
/// error bound in every pixel.
#[test]
fn aa_keeps_its_tolerance_where_the_terminator_cuts_a_wide_lobe() {
    let mut cases = Vec::new();
    for model in [Model::Phong, Model::BlinnPhong] {
        for n in [10.0, 20.0] {
            let scene = white_scene(model, 0.0, 0.0, 1.0, n, Vec3::ONE.normalize());
            cases.push((format!("{model} n={n}"), scene));
        }
    }
    assert_aa_within_its_own_bound(cases);
}

/// Where the terminator runs along the rim or close to it (L = V, where
/// N·L = z only touches 0 on the silhouette and rim pixels need no nodes;
/// L one degree and a hundredth of a degree off V, where a thin dark sliver
/// does cut them; and the grazing light), Lambert's aa keeps its own bound
/// in every pixel.
#[test]
fn aa_keeps_its_tolerance_where_the_terminator_hugs_the_rim() {
    let cases = [0.0f32, 0.01, 1.0, 89.0]
        .into_iter()
        .map(|deg| {
            let (s, c) = deg.to_radians().sin_cos();
            let dir = Vec3::new(s * 0.6, s * 0.8, c);
            let scene = white_scene(Model::Lambert, 0.0, 1.0, 0.0, 1.0, dir);
            (format!("lambert, L {deg}° off V"), scene)
        })
        .collect();
    assert_aa_within_its_own_bound(cases);
}

/// At looser tolerances, up to the Foundation's own 1/255, aa keeps each
/// in every pixel: Lambert under three lights (the clipped rule at the
/// terminator with a wider budget, so fewer splits) and the combined scene
/// (the specular cap culled at a higher level too). The speed targets are
/// also quoted at 1/255, the Foundation's bound (see the README's Speed
/// section).
#[test]
fn aa_keeps_looser_tolerances() {
    let mut cases: Vec<(String, Scene)> = [
        Vec3::ONE,
        Vec3::new(0.9, -0.3, 0.1),
        Vec3::new(0.5, 0.5, -0.2),
    ]
    .into_iter()
    .map(|dir| {
        let scene = white_scene(Model::Lambert, 0.0, 1.0, 0.0, 1.0, dir.normalize());
        (format!("lambert, L = {dir}"), scene)
    })
    .collect();
    cases.extend(combined_cases().into_iter().map(|c| (c.name, c.scene)));
    assert_aa_within(cases, &[1e-3, 1.0 / 255.0]);
}

#[test]
fn combined_centre() {
    run_family("combined", combined_cases(), PixelMode::Centre);
}

#[test]
fn combined_aa() {
    run_family("combined", combined_cases(), PixelMode::Aa);
}

#[test]
fn point_lambert_centre() {
    run_family("point lambert", point_lambert_cases(), PixelMode::Centre);
}

#[test]
fn point_lambert_aa() {
    run_family("point lambert", point_lambert_cases(), PixelMode::Aa);
}

#[test]
fn point_phong_centre() {
    run_family(
        "point phong",
        point_specular_cases(Model::Phong),
        PixelMode::Centre,
    );
}

#[test]
fn point_phong_aa() {
    run_family(
        "point phong",
        point_specular_cases(Model::Phong),
        PixelMode::Aa,
    );
}

#[test]
fn point_blinn_phong_centre() {
    run_family(
        "point blinn-phong",
        point_specular_cases(Model::BlinnPhong),
        PixelMode::Centre,
    );
}

#[test]
fn point_blinn_phong_aa() {
    run_family(
        "point blinn-phong",
        point_specular_cases(Model::BlinnPhong),
        PixelMode::Aa,
    );
}

#[test]
fn mixed_lights_centre() {
    run_family("mixed lights", mixed_cases(), PixelMode::Centre);
}

#[test]
fn mixed_lights_aa() {
    run_family("mixed lights", mixed_cases(), PixelMode::Aa);
}

/// The 8-bit PNG, written and decoded, against round(255·srgb(reference)),
/// at the default tolerance and at the Foundation's own aa bound, 1/255
/// (the speed targets' condition, see the README's Speed section).
#[test]
fn combined_png_is_the_correctly_rounded_srgb_of_the_reference() {
    let dir = tempfile::tempdir().expect("a temp dir");
    let mut failures = Vec::new();
    let tolerances = [RenderSettings::default().tolerance, AA_BOUND as f32];
    for case in combined_cases() {
        let img = Reference::new(&case.scene).aa_image(SIZE, SIZE, Quality::STANDARD);
        assert!(
            img.max_err() <= reference::ESTIMATE_LIMIT,
            "reference did not converge"
        );
        for tol in tolerances {
            let mut settings = RenderSettings::new(SIZE, SIZE);
            settings.tolerance = tol;
            let film = render(&case.scene, &settings);
            let path = dir.path().join("combined.png");
            film.write(&path).expect("the PNG is written");
            let png = image::open(&path).expect("the PNG decodes").to_rgb8();
            assert_eq!(png.dimensions(), (SIZE as u32, SIZE as u32));
            let (mut equal, mut worst, mut worst_at) = (0usize, 0i32, (0, 0, 0, 0.0, 0u8, 0u8));
            for j in 0..SIZE {
                for i in 0..SIZE {
                    let got = png.get_pixel(i as u32, j as u32).0;
                    let want = img.get(i, j);
                    let mut same = true;
                    for c in 0..3 {
                        let w = reference::srgb8_exact(want[c]);
                        let d = (i32::from(got[c]) - i32::from(w)).abs();
                        same &= d == 0;
                        if d > worst {
                            worst = d;
                            worst_at = (i, j, c, want[c], w, got[c]);
                        }
                    }
                    equal += usize::from(same);
                }
            }
            let frac = equal as f64 / (SIZE * SIZE) as f64;
            let (i, j, c, lin, w, g) = worst_at;
            let line = format!(
                "png {}, tolerance {tol:e}: {:.4} % of pixels equal the correctly rounded sRGB; \
             worst off by {worst} at ({i}, {j}) channel {c}: reference {lin:.9} → {w}, PNG {g}",
                case.name,
                100.0 * frac
            );
            eprintln!("{line}");
            if frac < 0.999 || worst > 1 {
                failures.push(line);
            }
        }
    }
    assert!(
        failures.is_empty(),
        "PNG accuracy:\n{}",
        failures.join("\n")
    );
}

// ---------------------------------------------------------------------------
// The reference's own correctness
// ---------------------------------------------------------------------------

#[test]
fn reference_gauss_legendre_rules_are_exact_for_polynomials() {
    for q in [8, 16] {
        let rule = Rule::gauss_legendre(q);
        for k in 0..2 * q {
            let got: f64 = rule
                .x
                .iter()
                .zip(&rule.w)
                .map(|(x, w)| w * x.powi(k as i32))
                .sum();
            let want = if k % 2 == 1 {
                0.0
            } else {
                2.0 / (k as f64 + 1.0)
            };
            assert!(
                (got - want).abs() < 1e-14,
                "order {q}, x^{k}: {got} vs {want}"
            );
        }
    }
}

/// Hand-computed values of the closed form.
#[test]
fn reference_closed_form_spot_values() {
    let close = |a: Rgb, b: f64, what: &str| {
        for c in a {
            assert!((c - b).abs() < 1e-14, "{what}: {a:?} vs {b}");
        }
    };
    // Lambert, L = V: Lo = z.
    let r = Reference::new(&white_scene(Model::Lambert, 0.0, 1.0, 0.0, 5.0, Vec3::Z));
    close(r.radiance(0.6, 0.0), 0.8, "lambert z");
    close(r.radiance(0.8, 0.61), 0.0, "outside");
    // Phong, L = V: R·V = 2z² − 1; at z = 0.8 that is 0.28; at z = 0.6 it is < 0.
    let r = Reference::new(&white_scene(Model::Phong, 0.0, 0.0, 1.0, 3.0, Vec3::Z));
    close(r.radiance(0.6, 0.0), 0.28f64.powi(3), "phong (2z²−1)^3");
    close(r.radiance(0.8, 0.0), 0.0, "phong max(0, ·)");
    // n = 0: 1 wherever N·L > 0, even where R·V < 0; 0 on the unlit side.
    let r = Reference::new(&white_scene(Model::Phong, 0.0, 0.0, 1.0, 0.0, Vec3::X));
    close(r.radiance(0.8, 0.0), 1.0, "n = 0 lit");
    close(r.radiance(-0.8, 0.0), 0.0, "n = 0 gated");
    // Blinn-Phong peak is 1 at N = H; Lambert term kd·N·L and ambient add.
    let l = DVec3::ONE.normalize();
    let h = (l + DVec3::Z).normalize();
    let r = Reference::new(&white_scene(
        Model::BlinnPhong,
        0.25,
        0.5,
        2.0,
        1e5,
        Vec3::ONE,
    ));
    close(
        r.radiance(h.x, h.y),
        0.25 + 0.5 * h.dot(l) + 2.0,
        "blinn peak",
    );
    // Blinn-Phong away from the peak: (N·H)^n by powf.
    let r = Reference::new(&white_scene(
        Model::BlinnPhong,
        0.0,
        0.0,
        1.0,
        7.0,
        Vec3::ONE,
    ));
    let nn = DVec3::new(0.3, -0.2, (1.0 - 0.13f64).sqrt());
    close(r.radiance(0.3, -0.2), nn.dot(h).powf(7.0), "blinn (N·H)^7");
    // The gate: no highlight where N·L ≤ 0 even though N·H > 0 there.
    let g = DVec3::new(1.0, 0.0, -1.0).normalize();
    let r = Reference::new(&white_scene(
        Model::BlinnPhong,
        0.0,
        0.0,
        1.0,
        1.0,
        g.as_vec3(),
    ));
    close(r.radiance(-0.1, 0.0), 0.0, "gate");
    // Point light at (0, 0, 2), Lambert: at N = (0.6, 0, 0.8), a − N =
    // (−0.6, 0, 1.2) and N·L = 0.6/√1.8 = 1/√5; N·a > 1 is the lit cap, so
    // N = (0.8, 0, 0.6) is lit (N·L = 0.2/√2.6) and (0.9, 0, √0.19) is not.
    let p2 = Vec3::new(0.0, 0.0, 2.0);
    let r = Reference::new(&point_scene(Model::Lambert, 0.0, 1.0, 0.0, 1.0, p2));
    close(
        r.radiance(0.6, 0.0),
        1.0 / 5f64.sqrt(),
        "point lambert 1/√5",
    );
    close(
        r.radiance(0.8, 0.0),
        0.2 / 2.6f64.sqrt(),
        "point lambert lit",
    );
    close(r.radiance(0.9, 0.0), 0.0, "point lambert unlit");
    // The peak on the axis: N = V, L = V, H = V: spec = 1 exactly.
    let r = Reference::new(&point_scene(Model::BlinnPhong, 0.0, 0.5, 1.0, 1e5, p2));
    close(r.radiance(0.0, 0.0), 1.5, "point blinn peak on the axis");
    let r = Reference::new(&point_scene(Model::Phong, 0.0, 0.5, 1.0, 1e5, p2));
    close(r.radiance(0.0, 0.0), 1.5, "point phong peak on the axis");
    // Away from the peak, L and H per point: (N·H)^7 and (R·V)^7 by powf,
    // plus kd·N·L; the gate: nothing where N·a ≤ 1.
    let pa = DVec3::new(2.0, 2.0, 3.0);
    let nn = DVec3::new(0.3, -0.2, (1.0 - 0.13f64).sqrt());
    let l = (pa - nn).normalize();
    let h = (l + DVec3::Z).normalize();
    let rv = (2.0 * nn.dot(l) * nn - l).z;
    for (model, spec) in [
        (Model::BlinnPhong, nn.dot(h).powf(7.0)),
        (Model::Phong, rv.powf(7.0)),
    ] {
        let r = Reference::new(&point_scene(model, 0.0, 0.5, 1.0, 7.0, pa.as_vec3()));
        close(
            r.radiance(0.3, -0.2),
            0.5 * nn.dot(l) + spec,
            &format!("point {model} (·)^7"),
        );
        // N = (−0.8, −0.6, 0): N·a = −2.8.
        close(r.radiance(-0.79, -0.6), 0.0, &format!("point {model} gate"));
    }
    // A light inside the sphere lights nothing that is seen: ambient only.
    let r = Reference::new(&point_scene(
        Model::BlinnPhong,
        0.25,
        1.0,
        1.0,
        1.0,
        Vec3::new(0.0, 0.0, 0.5),
    ));
    close(r.radiance(0.0, 0.0), 0.25, "light inside");
    close(r.radiance(0.3, -0.4), 0.25, "light inside");
}

/// The highlight peaks the reference finds for point lights are the mirror
/// points: N = H(N) to rounding, lit, on the visible side, the view ray
/// reflected there passes through the light, and the lobe there is 1. A
/// light placed on the reflected ray of a chosen normal puts the peak at that
/// normal (up to the f32 rounding of the position). The light behind has
/// no peak.
#[test]
fn reference_point_light_peaks_are_mirror_points() {
    let mut cases: Vec<(String, Vec3, Option<DVec3>)> = light_positions()
        .into_iter()
        .map(|(name, p)| (name.to_string(), p, None))
        .collect();
    for (x, y, t) in [
        (0.3, -0.2, 2.0),
        (-0.7, 0.6, 0.5),
        (0.05, 0.9, 4.0),
        (0.0, 0.0, 0.2),
    ] {
        let n = DVec3::new(x, y, (1.0f64 - x * x - y * y).sqrt());
        let refl = 2.0 * n.z * n - DVec3::Z;
        let p = (n + t * refl).as_vec3();
        cases.push((format!("mirror of N=({x}, {y}) at t={t}"), p, Some(n)));
    }
    for (name, p, want) in cases {
        let scene = point_scene(Model::BlinnPhong, 0.0, 0.0, 1.0, 1e5, p);
        let r = Reference::new(&scene);
        let peak = r.peaks()[0];
        let a = p.as_dvec3();
        eprintln!("peak {name}: {peak:?}");
        if name.contains("behind") {
            assert!(peak.is_none(), "{name}: a peak behind the sphere: {peak:?}");
            continue;
        }
        let n = peak.unwrap_or_else(|| panic!("{name}: no peak found"));
        let l = (a - n).normalize();
        let h = (l + DVec3::Z).normalize();
        let refl = 2.0 * n.z * n - DVec3::Z;
        assert!((n.length() - 1.0).abs() < 1e-14 && n.z > 0.0, "{name}: {n}");
        assert!(
            (n - h).length() < 1e-13,
            "{name}: |N − H(N)| = {:e}",
            (n - h).length()
        );
        assert!(n.dot(a) > 1.0, "{name}: the peak is unlit");
        let miss = (a - n).cross(refl).length() / (a - n).length();
        assert!(
            miss < 1e-12 && (a - n).dot(refl) > 0.0,
            "{name}: the mirrored ray misses by {miss:e}"
        );
        let v = r.radiance(n.x, n.y)[0];
        assert!((v - 1.0).abs() < 1e-12, "{name}: lobe {v} at the peak");
        if let Some(w) = want {
            assert!((n - w).length() < 1e-6, "{name}: peak {n} vs {w}");
        }
    }
}

/// The ambient-only scene's aa value is the exact covered fraction of each
/// pixel, and the covered area sums to π.
#[test]
fn reference_pixel_coverage_is_exact() {
    let mut scene = white_scene(Model::Lambert, 1.0, 0.0, 0.0, 1.0, Vec3::Z);
    scene.background = Vec3::ZERO;
    let r = Reference::new(&scene);
    // The closed-form area itself: the whole disk.
    assert!((reference::disk_rect_area(-1.1, 1.1, -1.1, 1.1) - PI).abs() < 1e-15);
    assert!((reference::disk_rect_area(0.0, 1.0, 0.0, 1.0) - PI / 4.0).abs() < 1e-15);
    for (w, h) in [(SIZE, SIZE), (37, 23), (5, 3), (1, 1)] {
        let img = r.aa_image(w, h, Quality::STANDARD);
        let (mut total, mut total_exact, mut worst) = (Sum::default(), Sum::default(), 0.0f64);
        for j in 0..h {
            for i in 0..w {
                let (x0, x1, y0, y1) = reference::pixel_rect(i, j, w, h);
                let px_area = (x1 - x0) * (y1 - y0);
                let covered = reference::disk_rect_area(x0, x1, y0, y1);
                for c in img.get(i, j) {
                    worst = worst.max((c - covered / px_area).abs());
                }
                total.add(img.get(i, j)[0] * px_area);
                total_exact.add(covered);
            }
        }
        let (total, total_exact) = (total.get(), total_exact.get());
        eprintln!(
            "coverage {w}×{h}: worst pixel error {worst:.2e}, Σ area − π = {:.2e} \
             (closed-form Σ area − π = {:.2e})",
            total - PI,
            total_exact - PI
        );
        assert!(worst < 1e-10, "{w}×{h}: coverage off by {worst:e}");
        assert!((total - PI).abs() < 1e-10, "{w}×{h}: area {total} vs π");
        assert!(
            (total_exact - PI).abs() < 1e-12,
            "{w}×{h}: closed-form area {total_exact} vs π"
        );
    }
}

/// Integrals over the whole disk with closed forms: the terminator, the
/// silhouette, the R·V = 0 kink and narrow highlights all count.
#[test]
fn reference_integrals_match_closed_forms() {
    // ∫_disk max(0, N·L) dA = ∫_{S²} max(0, N·L) max(0, N·V) dΩ
    //                       = (2/3)((π − γ) cos γ + sin γ), γ = ∠(L, V).
    let lambert_total = |l: DVec3| {
        let g = l.normalize().z.clamp(-1.0, 1.0).acos();
        2.0 / 3.0 * ((PI - g) * g.cos() + g.sin())
    };
    let mut cases: Vec<(String, Scene, f64)> = Vec::new();
    for (ln, d) in light_dirs().into_iter().chain([("L=X", Vec3::X)]) {
        cases.push((
            format!("lambert {ln}"),
            white_scene(Model::Lambert, 0.0, 1.0, 0.0, 1.0, d),
            lambert_total(d.as_dvec3()),
        ));
    }
    for n in [0.0f32, 1.0, 10.0, 1000.0, 1e5, 1e7] {
        let nf = f64::from(n);
        // Blinn-Phong, L = V: spec = z^n, ∫ (1 − r²)^{n/2} dA = 2π/(n + 2).
        cases.push((
            format!("blinn-phong L=V n={n}"),
            white_scene(Model::BlinnPhong, 0.0, 0.0, 1.0, n, Vec3::Z),
            2.0 * PI / (nf + 2.0),
        ));
        // Phong, L = V: spec = max(0, 2z² − 1)^n, ∫ = π/(2(n + 1)) (n = 0: π).
        cases.push((
            format!("phong L=V n={n}"),
            white_scene(Model::Phong, 0.0, 0.0, 1.0, n, Vec3::Z),
            if n == 0.0 {
                PI
            } else {
                PI / (2.0 * (nf + 1.0))
            },
        ));
    }
    // A white point light on the axis at height h lights the cap z > 1/h.
    // Lambert: with u = h² + 1 − 2hz,
    // ∫_disk max(0, N·L) dA = 2π ∫_{1/h}^1 z(hz − 1)/√u dz
    //   = π/(4h²)·[F(h² − 1) − F((h − 1)²)],
    // F(u) = 2AB√u − (2/3)(A + B)u^{3/2} + (2/5)u^{5/2}, A = h² + 1, B = h² − 1.
    let point_lambert_total = |h: f64| {
        let (a, b) = (h * h + 1.0, h * h - 1.0);
        let f =
            |u: f64| 2.0 * a * b * u.sqrt() - 2.0 / 3.0 * (a + b) * u.powf(1.5) + 0.4 * u.powf(2.5);
        PI / (4.0 * h * h) * (f(h * h - 1.0) - f((h - 1.0) * (h - 1.0)))
    };
    for h in [1.01f32, 1.5, 3.0] {
        cases.push((
            format!("lambert P=(0,0,{h})"),
            point_scene(Model::Lambert, 0.0, 1.0, 0.0, 1.0, Vec3::new(0.0, 0.0, h)),
            point_lambert_total(f64::from(h)),
        ));
    }
    // The lobes of the light at (0, 0, 1.5) as 1-D integrals over the polar
    // angle θ of N, 2π ∫_0^{θc} spec(θ) cos θ sin θ dθ with cos θc = 1/h, by
    // composite Simpson split at the Phong kink (no code shared with the
    // reference). n = 0: the projected cap, π(1 − 1/h²).
    let h = 1.5f64;
    for n in [0.0f32, 1.0, 3.0, 10.0, 1000.0, 1e5] {
        for model in [Model::BlinnPhong, Model::Phong] {
            let want = if n == 0.0 {
                PI * (1.0 - 1.0 / (h * h))
            } else {
                axial_point_lobe_integral(model, h, f64::from(n))
            };
            cases.push((
                format!("{model} P=(0,0,{h}) n={n}"),
                point_scene(model, 0.0, 0.0, 1.0, n, Vec3::new(0.0, 0.0, h as f32)),
                want,
            ));
        }
    }
    let mut failures = Vec::new();
    for (w, h) in [(SIZE, SIZE), (19, 19), (1, 1)] {
        for (name, scene, want) in &cases {
            let img = Reference::new(scene).aa_image(w, h, Quality::STANDARD);
            let area = (2.2 / w as f64) * (2.2 / h as f64);
            let mut sum = Sum::default();
            img.px.iter().for_each(|p| sum.add(p.value[0]));
            let total = sum.get() * area;
            let err = (total - want).abs();
            eprintln!(
                "integral {name} at {w}×{h}: {total:.15} vs {want:.15} (err {err:.1e}), \
                 max estimate {:.1e}, {} hard pixels",
                img.max_err(),
                img.count(Class::Hard)
            );
            // Per-pixel errors of 1e-9 would give at most 4.84e-9 here.
            if err > 1e-9 * want.max(1e-3) || img.max_err() > reference::ESTIMATE_LIMIT {
                failures.push(format!(
                    "{name} {w}×{h}: {total} vs {want}, est {:e}",
                    img.max_err()
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// 2π ∫_0^{θc} spec(θ) cos θ sin θ dθ for a white point light at (0, 0, h):
/// the integral over the image of the specular term, by composite Simpson in
/// θ on [0, θk] and [θk, θc], θk the zero of R·V (Phong) found by bisection.
fn axial_point_lobe_integral(model: Model, h: f64, n: f64) -> f64 {
    let nrm = |t: f64| DVec3::new(t.sin(), 0.0, t.cos());
    let cosine = |t: f64| {
        let nn = nrm(t);
        let l = (DVec3::new(0.0, 0.0, h) - nn).normalize();
        match model {
            Model::Phong => (2.0 * nn.dot(l) * nn - l).z,
            _ => nn.dot((l + DVec3::Z).normalize()),
        }
    };
    let f = |t: f64| {
        let c = cosine(t).max(0.0);
        TAU * c.powf(n) * t.cos() * t.sin()
    };
    let tc = (1.0 / h).acos();
    let mut cuts = vec![0.0, tc];
    if cosine(tc) < 0.0 {
        let (mut lo, mut hi) = (0.0, tc);
        for _ in 0..200 {
            let m = 0.5 * (lo + hi);
            if cosine(m) > 0.0 {
                lo = m;
            } else {
                hi = m;
            }
        }
        cuts.insert(1, 0.5 * (lo + hi));
    }
    let simpson = |a: f64, b: f64| {
        let m = 200_000;
        let hh = (b - a) / m as f64;
        let mut acc = Sum::default();
        acc.add(f(a) + f(b));
        for k in 1..m {
            acc.add(if k % 2 == 1 { 4.0 } else { 2.0 } * f(a + k as f64 * hh));
        }
        acc.get() * hh / 3.0
    };
    cuts.windows(2).map(|w| simpson(w[0], w[1])).sum()
}

/// The proof of the error bound: the hardest pixels recomputed with doubled
/// order, a 1000× tighter tolerance and no smooth shortcut agree with the
/// standard reference to ≤ 1e-7.
#[test]
fn reference_converges_under_tightening() {
    let grazing = Vec3::new(89f32.to_radians().sin(), 0.0, 89f32.to_radians().cos());
    let behind = Vec3::new(0.5, 0.5, -std::f32::consts::FRAC_1_SQRT_2);
    let mut scenes: Vec<(String, Scene)> = vec![
        (
            "blinn n=1e5 (1,1,1)".into(),
            white_scene(Model::BlinnPhong, 0.0, 0.0, 1.0, 1e5, Vec3::ONE),
        ),
        (
            "phong n=1e5 behind".into(),
            white_scene(Model::Phong, 0.0, 0.0, 1.0, 1e5, behind),
        ),
        (
            "phong n=1e5 grazing".into(),
            white_scene(Model::Phong, 0.0, 0.0, 1.0, 1e5, grazing),
        ),
        (
            "blinn n=1e5 L=V".into(),
            white_scene(Model::BlinnPhong, 0.0, 0.0, 1.0, 1e5, Vec3::Z),
        ),
        (
            "phong n=1 (1,1,1)".into(),
            white_scene(Model::Phong, 0.0, 0.0, 1.0, 1.0, Vec3::ONE),
        ),
        (
            "phong n=1 L=V".into(),
            white_scene(Model::Phong, 0.0, 0.0, 1.0, 1.0, Vec3::Z),
        ),
        (
            "lambert grazing".into(),
            white_scene(Model::Lambert, 0.0, 1.0, 0.0, 1.0, grazing),
        ),
        // Near the LOBE_WIDE threshold: n·κ·h_N² ≈ 1 over much of the image.
        (
            "blinn n=6000 (1,1,1)".into(),
            white_scene(Model::BlinnPhong, 0.0, 0.0, 1.0, 6000.0, Vec3::ONE),
        ),
        (
            "phong n=1500 (1,1,1)".into(),
            white_scene(Model::Phong, 0.0, 0.0, 1.0, 1500.0, Vec3::ONE),
        ),
    ];
    // Two coloured lights, ambient, background: every term and a crossing of
    // two terminators.
    let mut two = white_scene(Model::BlinnPhong, 0.1, 0.6, 0.3, 1000.0, Vec3::ONE);
    two.lights
        .push(Light::directional(Vec3::new(-1.0, 0.2, -0.3), Vec3::new(0.9, 0.5, 0.2)).unwrap());
    two.material.diffuse_color = Vec3::new(0.8, 0.3, 0.6);
    two.background = Vec3::new(0.2, 0.3, 0.4);
    scenes.push(("two lights, background".into(), two.clone()));
    two.model = Model::Phong;
    two.material.shininess = 3.0;
    scenes.push(("two lights, phong n=3".into(), two));
    // Point lights: a narrow highlight whose H varies over the pixel, close
    // and grazing lights, the kink as a band and as a circle, a lobe near
    // the LOBE_WIDE threshold (n·g²·h_N² ≈ 1 with g = 1 + G_L/λ ≈ 1.15 and
    // 2 + G_L ≈ 2.3), a light 0.002 above the surface (N·L varies on a
    // quarter of a pixel), and a directional and a point light together.
    let p223 = Vec3::new(2.0, 2.0, 3.0);
    let close = Vec3::new(0.0, 0.0, 1.5);
    let graze = Vec3::new(3.0, 0.0, 0.2);
    let hug = (1.002 * DVec3::new(0.3, 0.2, 0.9).normalize()).as_vec3();
    scenes.extend([
        (
            "point blinn n=1e5 (2,2,3)".into(),
            point_scene(Model::BlinnPhong, 0.0, 0.0, 1.0, 1e5, p223),
        ),
        (
            "point phong n=1e5 close".into(),
            point_scene(Model::Phong, 0.0, 0.0, 1.0, 1e5, close),
        ),
        (
            "point phong n=1e5 grazing".into(),
            point_scene(Model::Phong, 0.0, 0.0, 1.0, 1e5, graze),
        ),
        (
            "point blinn n=10 kd=1 grazing".into(),
            point_scene(Model::BlinnPhong, 0.0, 1.0, 1.0, 10.0, graze),
        ),
        (
            "point phong n=1 (2,2,3)".into(),
            point_scene(Model::Phong, 0.0, 0.0, 1.0, 1.0, p223),
        ),
        (
            "point phong n=3 close".into(),
            point_scene(Model::Phong, 0.0, 0.0, 1.0, 3.0, close),
        ),
        (
            "point lambert close".into(),
            point_scene(Model::Lambert, 0.0, 1.0, 0.0, 1.0, close),
        ),
        (
            "point blinn n=4500 (2,2,3)".into(),
            point_scene(Model::BlinnPhong, 0.0, 0.0, 1.0, 4500.0, p223),
        ),
        (
            "point phong n=1100 (2,2,3)".into(),
            point_scene(Model::Phong, 0.0, 0.0, 1.0, 1100.0, p223),
        ),
        (
            "point blinn n=1000 kd=1 hugging".into(),
            point_scene(Model::BlinnPhong, 0.0, 1.0, 1.0, 1000.0, hug),
        ),
        ("mixed lights".into(), mixed_scene()),
    ]);
    let mut mixed_phong = mixed_scene();
    mixed_phong.model = Model::Phong;
    mixed_phong.material.shininess = 2.0;
    scenes.push(("mixed lights, phong n=2".into(), mixed_phong));

    let tight_rule = Rule::gauss_legendre(Quality::TIGHT.order);
    let mut worst_all = 0.0f64;
    let mut failures = Vec::new();
    for (name, scene) in &scenes {
        let r = Reference::new(scene);
        let img = r.aa_image(SIZE, SIZE, Quality::STANDARD);
        // Hard pixels, and the smooth pixels next to one (the closest to a
        // classification threshold).
        let class = |i: usize, j: usize| img.pixel(i, j).class;
        let mut hard = Vec::new();
        let mut border = Vec::new();
        for j in 0..SIZE {
            for i in 0..SIZE {
                match class(i, j) {
                    Class::Hard => hard.push((i, j)),
                    Class::Smooth => {
                        let near = (j.saturating_sub(1)..=(j + 1).min(SIZE - 1)).any(|jj| {
                            (i.saturating_sub(1)..=(i + 1).min(SIZE - 1))
                                .any(|ii| class(ii, jj) == Class::Hard)
                        });
                        if near {
                            border.push((i, j));
                        }
                    }
                    Class::Outside => {}
                }
            }
        }
        // The hard pixels nearest each highlight peak all, the rest sampled.
        let peaks: Vec<(f64, f64)> = scene.lights.iter().map(highlight_peak).collect();
        let near_peak = |(i, j): (usize, usize)| {
            let (x, y) = reference::pixel_centre(i, j, SIZE, SIZE);
            peaks
                .iter()
                .any(|&(px, py)| (x - px).hypot(y - py) < 6.0 * 2.2 / SIZE as f64)
        };
        let mut sample: Vec<(usize, usize)> =
            hard.iter().copied().filter(|&p| near_peak(p)).collect();
        sample.extend(hard.iter().copied().filter(|&p| !near_peak(p)).step_by(7));
        sample.extend(border.iter().copied().step_by(11));
        let t = Instant::now();
        let results: Vec<(usize, usize, f64)> = {
            use rayon::prelude::*;
            sample
                .par_iter()
                .map(|&(i, j)| {
                    let tight = r.aa_pixel(i, j, SIZE, SIZE, &Quality::TIGHT, &tight_rule);
                    let std = img.pixel(i, j);
                    (
                        i,
                        j,
                        reference_diff(std.value, tight.value).max(if tight.err > 1e-11 {
                            1.0
                        } else {
                            0.0
                        }),
                    )
                })
                .collect()
        };
        let (wi, wj, worst) =
            results.iter().fold(
                (0, 0, 0.0f64),
                |b, &(i, j, d)| if d > b.2 { (i, j, d) } else { b },
            );
        worst_all = worst_all.max(worst);
        eprintln!(
            "tightening {name}: {} hard, {} smooth-border, {} checked in {:.1} s; worst |standard − tight| \
             {worst:.2e} at ({wi}, {wj}); standard max estimate {:.1e}",
            hard.len(),
            border.len(),
            sample.len(),
            t.elapsed().as_secs_f64(),
            img.max_err()
        );
        if worst > 1e-7 {
            failures.push(format!("{name}: {worst:e} at ({wi}, {wj})"));
        }
    }
    eprintln!(
        "tightening: worst over all scenes {worst_all:.2e} (claimed bound {:.0e})",
        reference::AA_ERROR_BOUND
    );
    assert!(
        failures.is_empty(),
        "the reference is not converged:\n{}",
        failures.join("\n")
    );
}

/// Where a light's highlight peaks in the image, found without the
/// reference: H for a directional light; for a point light the pixel centre
/// of a 512² grid where |N − H(N)| is smallest (within a pixel of the mirror
/// point; somewhere harmless when there is none).
fn highlight_peak(light: &Light) -> (f64, f64) {
    match *light {
        Light::Directional { direction, .. } => {
            let h = (direction.as_dvec3().normalize() + DVec3::Z).normalize();
            (h.x, h.y)
        }
        Light::Spot { .. } => unreachable!("the lab-sphere cases have no spot lights"),
        Light::Point { position, .. } => {
            let a = position.as_dvec3();
            let m = 512;
            let mut best = (f64::INFINITY, (0.0, 0.0));
            for j in 0..m {
                for i in 0..m {
                    let (x, y) = reference::pixel_centre(i, j, m, m);
                    let q = 1.0 - x * x - y * y;
                    if q <= 0.0 {
                        continue;
                    }
                    let nn = DVec3::new(x, y, q.sqrt());
                    let h = ((a - nn).normalize() + DVec3::Z).normalize();
                    let e = (nn - h).length();
                    if e < best.0 {
                        best = (e, (x, y));
                    }
                }
            }
            best.1
        }
    }
}

/// A check that shares nothing with the quadrature: a 2048² midpoint grid
/// over a few hard pixels (silhouette, terminator, kink, narrow highlight).
/// Its own error is O(jump/2048) at worst, so the bound here is loose; the
/// tightening test above is the proof, this guards against a shared mistake.
#[test]
fn reference_agrees_with_brute_force_sampling() {
    let g = 89f32.to_radians();
    let grazing = Vec3::new(g.sin(), 0.0, g.cos());
    let behind = Vec3::new(0.5, 0.5, -std::f32::consts::FRAC_1_SQRT_2);
    let rule = Rule::gauss_legendre(Quality::STANDARD.order);
    let checks = [
        (
            white_scene(Model::Phong, 0.0, 0.0, 1.0, 1.0, Vec3::ONE),
            (202, 46),
        ),
        (
            white_scene(Model::Phong, 0.0, 0.0, 1.0, 1.0, Vec3::Z),
            (52, 96),
        ),
        (
            white_scene(Model::Phong, 0.0, 0.0, 1.0, 1.0, grazing),
            (127, 65),
        ),
        (
            white_scene(Model::BlinnPhong, 0.0, 0.0, 1.0, 1000.0, behind),
            (207, 50),
        ),
        (
            white_scene(Model::BlinnPhong, 0.0, 0.0, 1.0, 1e5, Vec3::ONE),
            (165, 91),
        ),
        (
            white_scene(Model::Lambert, 0.3, 1.0, 0.0, 1.0, behind),
            (243, 119),
        ),
    ];
    // Point lights, at pixels found from the geometry: the terminator of the
    // close light (the cap's edge, radius √5/3 in the image), with and
    // without a specular jump; the highlight peaks (no code shared with the
    // reference's peak finder); the kink as a band and as a circle (radius
    // √(1 − z²), z = (1 + √19)/6 the root of 3z² − z − 1.5 = 0 in (0, 1));
    // the point nearest a light 0.002 above the surface; and a pixel crossed
    // by both terminators of the mixed scene.
    let close = Vec3::new(0.0, 0.0, 1.5);
    let p223 = Vec3::new(2.0, 2.0, 3.0);
    let graze = Vec3::new(3.0, 0.0, 0.2);
    let hug_dir = DVec3::new(0.3, 0.2, 0.9).normalize();
    let hug = (1.002 * hug_dir).as_vec3();
    let at = |x: f64, y: f64| {
        (
            ((x + 1.1) / 2.2 * SIZE as f64) as usize,
            ((1.1 - y) / 2.2 * SIZE as f64) as usize,
        )
    };
    let polar = |rho: f64, t: f64| at(rho * t.cos(), rho * t.sin());
    let cap = 5f64.sqrt() / 3.0;
    let kink_rho = {
        let z = (1.0 + 19f64.sqrt()) / 6.0;
        (1.0 - z * z).sqrt()
    };
    let peak_px = |p: Vec3| {
        let (x, y) = highlight_peak(&Light::Point {
            position: p,
            color: Vec3::ONE,
        });
        at(x, y)
    };
    let phong_kink_223 = first_pixel(|c| {
        let a = p223.as_dvec3();
        let rv = |n: DVec3| {
            let l = (a - n).normalize();
            (2.0 * n.dot(l) * n - l).z
        };
        c.iter().all(|n| n.dot(a) > 1.0)
            && c.iter().any(|&n| rv(n) > 0.0)
            && c.iter().any(|&n| rv(n) < 0.0)
    });
    let mixed = mixed_scene();
    let mixed_cross = first_pixel(|c| {
        let planes = [
            (DVec3::ONE.normalize(), 0.0),
            (DVec3::new(-2.0, 1.0, 3.0), 1.0),
        ];
        planes
            .iter()
            .all(|&(a, b)| c.iter().any(|n| n.dot(a) > b) && c.iter().any(|n| n.dot(a) < b))
    });
    let checks: Vec<(Scene, (usize, usize))> = checks
        .into_iter()
        .chain([
            (
                point_scene(Model::Lambert, 0.3, 1.0, 0.0, 1.0, close),
                polar(cap, 0.7),
            ),
            (
                point_scene(Model::BlinnPhong, 0.0, 0.0, 1.0, 10.0, close),
                polar(cap, 2.5),
            ),
            (
                point_scene(Model::BlinnPhong, 0.0, 0.0, 1.0, 1e5, p223),
                peak_px(p223),
            ),
            (
                point_scene(Model::Phong, 0.0, 0.0, 1.0, 1e5, graze),
                peak_px(graze),
            ),
            (
                point_scene(Model::Phong, 0.0, 0.0, 1.0, 1.0, p223),
                phong_kink_223,
            ),
            (
                point_scene(Model::Phong, 0.0, 0.0, 1.0, 3.0, close),
                polar(kink_rho, 4.0),
            ),
            (
                point_scene(Model::BlinnPhong, 0.0, 1.0, 1.0, 1000.0, hug),
                at(hug_dir.x, hug_dir.y),
            ),
            (mixed, mixed_cross),
        ])
        .collect();
    use rayon::prelude::*;
    let results: Vec<String> = checks
        .par_iter()
        .filter_map(|(scene, (i, j))| {
            let (i, j) = (*i, *j);
            let r = Reference::new(scene);
            let q = r.aa_pixel(i, j, SIZE, SIZE, &Quality::STANDARD, &rule);
            let (x0, x1, y0, y1) = reference::pixel_rect(i, j, SIZE, SIZE);
            let m = 2048;
            let mut acc = Sum::default();
            for a in 0..m {
                let x = x0 + (x1 - x0) * (a as f64 + 0.5) / m as f64;
                for b in 0..m {
                    let y = y0 + (y1 - y0) * (b as f64 + 0.5) / m as f64;
                    acc.add(r.radiance(x, y)[0]);
                }
            }
            let brute = acc.get() / (m * m) as f64;
            let d = (brute - q.value[0]).abs();
            eprintln!(
                "brute force ({i}, {j}) {:?} {} {:?}: quadrature {:.12}, 2048² grid {brute:.12}, diff {d:.1e}",
                scene.model,
                describe_lights(scene),
                q.class,
                q.value[0]
            );
            (d > 5e-6).then(|| format!("({i}, {j}): {} vs {brute}", q.value[0]))
        })
        .collect();
    assert!(results.is_empty(), "{}", results.join("\n"));
}

/// The first pixel, in reading order, that lies inside the disk and whose
/// four corner normals satisfy `pred`.
fn first_pixel(pred: impl Fn(&[DVec3; 4]) -> bool) -> (usize, usize) {
    for j in 0..SIZE {
        for i in 0..SIZE {
            let (x0, x1, y0, y1) = reference::pixel_rect(i, j, SIZE, SIZE);
            let corner = |x: f64, y: f64| {
                let q = 1.0 - x * x - y * y;
                (q > 0.0).then(|| DVec3::new(x, y, q.sqrt()))
            };
            if let (Some(a), Some(b), Some(c), Some(d)) = (
                corner(x0, y0),
                corner(x1, y0),
                corner(x0, y1),
                corner(x1, y1),
            ) && pred(&[a, b, c, d])
            {
                return (i, j);
            }
        }
    }
    panic!("no pixel satisfies the predicate");
}

fn describe_lights(scene: &Scene) -> String {
    scene
        .lights
        .iter()
        .map(|l| match *l {
            Light::Directional { direction, .. } => format!("L={direction}"),
            Light::Point { position, .. } => format!("P={position}"),
            Light::Spot { position, .. } => format!("S={position}"),
        })
        .collect::<Vec<_>>()
        .join("+")
}

/// Neumaier's compensated sum: totals over 65536 pixels without the ~1e-12
/// drift of naive summation.
#[derive(Default)]
struct Sum {
    s: f64,
    c: f64,
}

impl Sum {
    fn add(&mut self, v: f64) {
        let t = self.s + v;
        if self.s.abs() >= v.abs() {
            self.c += (self.s - t) + v;
        } else {
            self.c += (v - t) + self.s;
        }
        self.s = t;
    }

    fn get(&self) -> f64 {
        self.s + self.c
    }
}

fn reference_diff(a: Rgb, b: Rgb) -> f64 {
    (0..3).map(|c| (a[c] - b[c]).abs()).fold(0.0, f64::max)
}

/// The centre-mode reference is well posed: no pixel centre of the test
/// cases lies within 1e-12 of a discontinuity (in N·L or 1 − r²), where f64
/// itself could not tell the side. Centres within 1e-6 — where a renderer
/// that rounds the centre's coordinates to f32 before the gate could land on
/// the wrong side — are printed with the size of the jump, as a warning.
#[test]
fn reference_centre_samples_are_well_posed() {
    for case in lambert_cases()
        .into_iter()
        .chain(specular_cases(Model::Phong))
        .chain(specular_cases(Model::BlinnPhong))
        .chain(combined_cases())
        .chain(point_lambert_cases())
        .chain(point_specular_cases(Model::Phong))
        .chain(point_specular_cases(Model::BlinnPhong))
        .chain(mixed_cases())
    {
        let r = Reference::new(&case.scene);
        let near = r.centre_near_discontinuities(SIZE, SIZE, 1e-6);
        for &(i, j, dist, _) in &near {
            assert!(
                dist > 1e-12,
                "{}: centre ({i}, {j}) is {dist:e} from a discontinuity",
                case.name
            );
        }
        let risky: Vec<_> = near.iter().filter(|p| p.3 > 1e-5).collect();
        if let Some(&&(i, j, dist, jump)) = risky.iter().min_by(|a, b| a.2.total_cmp(&b.2)) {
            eprintln!(
                "note: {}: {} centres within 1e-6 of a jump > 1e-5; closest ({i}, {j}) at {dist:.2e}, jump {jump:.3e}",
                case.name,
                risky.len()
            );
        }
    }
}

// ---------------------------------------------------------------------------
// Properties
// ---------------------------------------------------------------------------

fn prop_config() -> PropConfig {
    PropConfig {
        cases: 256,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(0x5ade_1ab0),
        ..PropConfig::default()
    }
}

fn sphere_dir(z: f64, phi: f64) -> Vec3 {
    let r = (1.0 - z * z).max(0.0).sqrt();
    DVec3::new(r * phi.cos(), r * phi.sin(), z).as_vec3()
}

/// Light directions: uniform, from behind, grazing, and exact special ones.
fn light_dir() -> impl Strategy<Value = Vec3> {
    prop_oneof![
        4 => (-1.0f64..=1.0, 0.0..TAU).prop_map(|(z, p)| sphere_dir(z, p)),
        1 => (-1.0f64..=-0.95, 0.0..TAU).prop_map(|(z, p)| sphere_dir(z, p)),
        2 => (-1e-3f64..=1e-3, 0.0..TAU).prop_map(|(z, p)| sphere_dir(z, p)),
        1 => prop::sample::select(vec![
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            -Vec3::Y,
            Vec3::new(1.0, 0.0, -1e-7),
            Vec3::new(1e-4, 0.0, -1.0),
            Vec3::new(0.5, 0.5, -std::f32::consts::FRAC_1_SQRT_2),
        ]),
    ]
}

/// Point-light distances from the centre: general, just above the surface,
/// and the edge cases at the centre, inside, on the surface and far away.
fn light_distance() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => (0.0f64..=1.0).prop_map(|t| 10f64.powf(t) as f32),
        2 => (-4.0f64..=-1.0).prop_map(|e| (1.0 + 10f64.powf(e)) as f32),
        1 => prop::sample::select(vec![0.0f32, 0.5, 1.0, 1e3]),
    ]
}

/// Directional lights, and point lights in every direction (behind, grazing,
/// close) at the distances above.
fn light() -> impl Strategy<Value = Light> {
    prop_oneof![
        3 => (light_dir(), colour())
            .prop_map(|(d, c)| Light::directional(d, c).expect("non-zero direction")),
        2 => (light_dir(), light_distance(), colour()).prop_map(|(d, r, c)| Light::Point {
            position: d * r,
            color: c,
        }),
    ]
}

fn colour() -> impl Strategy<Value = Vec3> {
    (0.0f32..=1.0, 0.0f32..=1.0, 0.0f32..=1.0).prop_map(|(r, g, b)| Vec3::new(r, g, b))
}

fn coefficient() -> impl Strategy<Value = f32> {
    prop_oneof![1 => Just(0.0f32), 4 => 0.0f32..=2.0]
}

fn shininess() -> impl Strategy<Value = f32> {
    prop_oneof![
        1 => Just(0.0f32),
        1 => Just(1e7f32),
        6 => (-3.0f64..=7.0).prop_map(|e| (10f64.powf(e) as f32).min(1e7)),
    ]
}

fn any_scene() -> impl Strategy<Value = Scene> {
    (
        (coefficient(), coefficient(), coefficient(), shininess()),
        (colour(), colour(), colour()),
        prop_oneof![
            Just(Model::Lambert),
            Just(Model::Phong),
            Just(Model::BlinnPhong)
        ],
        prop::collection::vec(light(), 1..=3),
        colour(),
        colour(),
    )
        .prop_map(
            |((ka, kd, ks, n), (ac, dc, sc), model, lights, ia, bg)| Scene {
                material: Material {
                    ka,
                    kd,
                    ks,
                    shininess: n,
                    ambient_color: ac,
                    diffuse_color: dc,
                    specular_color: sc,
                },
                model,
                lights,
                ambient_light: ia,
                background: bg,
                ..Scene::default()
            },
        )
}

/// Every pixel is finite and ≥ 0, in both modes, over valid parameters.
#[test]
fn prop_every_pixel_is_finite_and_non_negative() {
    let mut runner = TestRunner::new(prop_config());
    let result = runner.run(&any_scene(), |scene| {
        prop_assert!(
            scene.validate().is_ok(),
            "generated an invalid scene: {:?}",
            scene.validate()
        );
        for mode in [PixelMode::Centre, PixelMode::Aa] {
            let film = render(&scene, &RenderSettings::new(24, 24).with_pixel(mode));
            for j in 0..24 {
                for i in 0..24 {
                    let p = film.get(i, j);
                    prop_assert!(
                        p.iter().all(|c| c.is_finite() && *c >= 0.0),
                        "{mode} pixel ({i}, {j}) = {p:?} for {scene:?}"
                    );
                }
            }
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
}

/// An f32 unit vector within 1e-4 rad of the f64 direction `d` whose f64
/// length is as close to 1 as a search over 4096 nearby directions finds
/// (typically |‖L‖ − 1| ~ 1e-11), so that "the exact L" is a unit vector and
/// normalising it changes nothing that matters. Returns it with |‖L‖ − 1|.
fn near_unit_f32(d: DVec3) -> (Vec3, f64) {
    let t1 = d.any_orthonormal_vector();
    let t2 = d.cross(t1);
    let golden = 0.5 * (5f64.sqrt() - 1.0);
    let mut best = (f64::INFINITY, d.as_vec3());
    for k in 0..4096 {
        let r = 1e-4 * ((k as f64 + 0.5) / 4096.0).sqrt();
        let a = TAU * (k as f64 * golden).fract();
        let v = (d + r * (a.cos() * t1 + a.sin() * t2))
            .normalize()
            .as_vec3();
        // Products of f32 are exact in f64.
        let e = (v.as_dvec3().length_squared() - 1.0).abs();
        if e < best.0 {
            best = (e, v);
        }
    }
    (best.1, (best.1.as_dvec3().length() - 1.0).abs())
}

fn pow1m_f64(d: f64, n: f64) -> f64 {
    if d >= 1.0 {
        0.0
    } else {
        (n * (-d).ln_1p()).exp()
    }
}

/// blinn_phong and phong in f32 against f64 at n = 1e5, 1e6, 1e7, at normals
/// within 3/√n of H: relative agreement within 1e-3 wherever the f64 value
/// exceeds 1e-6. The f64 side uses the f64-normalised f32 normal and the f32
/// L read exactly (normalised in f64; its f32 form is chosen with
/// |‖L‖ − 1| < 1e-9, so that normalising changes nothing that matters: the
/// renderer's HalfVector takes L as given, and for a non-unit L the lobe moves
/// by |‖L‖ − 1|·tan β/2, β half the angle between L and V).
#[test]
fn prop_lobes_in_f32_match_f64_near_the_peak() {
    use std::sync::Mutex;
    let worst = Mutex::new((0.0f64, String::new()));
    let checked = Mutex::new(0usize);
    let max_l_err = Mutex::new(0.0f64);
    let strategy = (
        prop::sample::select(vec![1e5f32, 1e6, 1e7]),
        -0.9975f64..=1.0,
        0.0f64..TAU,
        0.0f64..=1.0,
        0.0f64..TAU,
    );
    let mut runner = TestRunner::new(prop_config());
    let result = runner.run(&strategy, |(n, cos_a, phi, u, psi)| {
        let nf = f64::from(n);
        let (l32, l_err) = near_unit_f32(sphere_dir(cos_a, phi).as_dvec3().normalize());
        {
            let mut m = max_l_err.lock().unwrap();
            *m = m.max(l_err);
        }
        prop_assert!(l_err < 1e-9, "no near-unit f32 form of L found: {l32:?}, |‖L‖ − 1| = {l_err:e}");
        let l = l32.as_dvec3().normalize();
        let h = (l + DVec3::Z).normalize();
        let t1 = h.any_orthonormal_vector();
        let t2 = h.cross(t1);
        let off = 3.0 / nf.sqrt() * u.sqrt();
        let n32 = (h + off * (psi.cos() * t1 + psi.sin() * t2)).normalize().as_vec3();
        let nn = n32.as_dvec3().normalize();
        let hv = HalfVector::new(l32, Vec3::Z);
        let blinn_want = pow1m_f64(0.5 * (nn - h).length_squared(), nf);
        let r = 2.0 * nn.dot(l) * nn - l;
        let phong_want = pow1m_f64(0.5 * (r - DVec3::Z).length_squared(), nf);
        for (name, got, want) in [
            ("blinn_phong", blinn_phong(n32, &hv, n), blinn_want),
            ("phong", phong(n32, &hv, n), phong_want),
        ] {
            if want > 1e-6 {
                let rel = (f64::from(got) - want).abs() / want;
                let rel = if rel.is_nan() { f64::INFINITY } else { rel };
                let what = format!(
                    "{name}(n={n}) L={l32:?} N={n32:?} |N−H|·√n={:.3}: f32 {got:e}, f64 {want:e}, rel {rel:.2e}",
                    (nn - h).length() * nf.sqrt()
                );
                *checked.lock().unwrap() += 1;
                {
                    let mut w = worst.lock().unwrap();
                    if rel > w.0 {
                        *w = (rel, what.clone());
                    }
                }
                prop_assert!(rel <= 1e-3, "{what}");
            }
        }
        Ok(())
    });
    let (rel, what) = worst.into_inner().unwrap();
    eprintln!(
        "lobes f32 vs f64: {} values checked, worst relative error {rel:.2e}: {what}; \
         largest |‖L‖ − 1| of the f32 L {:.1e}",
        checked.into_inner().unwrap(),
        max_l_err.into_inner().unwrap()
    );
    if let Err(e) = result {
        panic!("{e}");
    }
}

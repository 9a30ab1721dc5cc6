//! The physical properties every model claims, checked numerically.

use super::quadrature::Quadrature;
use super::*;
use crate::shade::{HalfVector, blinn_phong, phong};
use glam::{DVec3, Vec3};
use proptest::prelude::*;
use rayon::prelude::*;
use std::f64::consts::PI;

/// ωo at θo degrees from N = Z, in the xz-plane.
fn view(theta_deg: f64) -> DVec3 {
    let t = theta_deg.to_radians();
    DVec3::new(t.sin(), 0.0, t.cos())
}

/// The unit direction at polar angle θ and azimuth φ (degrees) about N = Z.
fn dir(theta_deg: f64, phi_deg: f64) -> DVec3 {
    let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
    DVec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
}

/// A tangent in the surface plane, `deg` degrees from x.
fn tangent(deg: f32) -> Vec3 {
    let t = deg.to_radians();
    Vec3::new(t.cos(), t.sin(), 0.0)
}

fn input(wi: Vec3, wo: Vec3, tangent: Vec3) -> BrdfInput {
    BrdfInput {
        n: Vec3::Z,
        wi,
        wo,
        tangent,
    }
}

/// Where a model's lobe points, for the quadrature's axis.
#[derive(Clone, Copy, Debug)]
enum Lobe {
    /// Diffuse: no lobe; integrate about N.
    Normal,
    /// About the mirror direction of ωo.
    Mirror,
    /// About ωo itself (retroreflection).
    Back,
}

/// ρ(ωo) = ∫ f(ωi, ωo) cos θi dωi over the upper hemisphere.
fn albedo(q: &Quadrature, brdf: &Brdf, lobe: Lobe, wo: DVec3, tangent: Vec3) -> f64 {
    let axis = match lobe {
        Lobe::Normal => DVec3::Z,
        Lobe::Mirror => DVec3::new(-wo.x, 0.0, wo.z),
        Lobe::Back => wo,
    };
    // About N, θi = θo is where Oren-Nayar's max(θi, θo) switches: a kink.
    let breaks = match lobe {
        Lobe::Normal => vec![wo.z.acos()],
        _ => vec![],
    };
    let wo32 = wo.as_vec3();
    q.integrate_with_breaks(axis, true, &breaks, |wi| {
        let f = brdf.eval(&input(wi.as_vec3(), wo32, tangent)).total();
        f64::from(f) * wi.z
    })
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

// ---------------------------------------------------------------------------
// The quadrature itself.

/// The anisotropic Beckmann density of unit half vectors, normalised so that
/// ∫ D(ĥ) (ĥ·N) dωh = 1 over the hemisphere.
fn beckmann(h: DVec3, ax: f64, ay: f64) -> f64 {
    if h.z <= 0.0 {
        return 0.0;
    }
    let e = ((h.x / ax).powi(2) + (h.y / ay).powi(2)) / (h.z * h.z);
    (-e).exp() / (PI * ax * ay * h.z.powi(4))
}

#[test]
fn quadrature_integrates_known_functions() {
    // The rule the albedo tests use. Measured errors: ≤ 1e-12 for 1 and 2,
    // ≤ 2.5e-8 for 3 (the 89° lobes), far below the 1e-3 the tests need.
    let q = Quadrature::standard();
    // 1. ∫ cos θ dω = π over the hemisphere, whatever the axis: checks that
    //    the γ range ends exactly at the horizon, down to an axis 1° above it.
    for axis_deg in [0.0, 30.0, 60.0, 80.0, 89.0] {
        let got = q.integrate(view(axis_deg), true, |w| w.z);
        assert!(rel(got, PI) < 1e-11, "∫cos about {axis_deg}°: {got}");
    }
    // 2. (n + 2)/(2π) ∫ cos^n γ cos θ dω = 1 about N, up to n = 10⁷ (width
    //    4.5e-4 rad): checks the innermost γ panels.
    for n in [1.0, 100.0, 1e4, 1e7] {
        let got = q.integrate(DVec3::Z, true, |w| {
            (n + 2.0) / (2.0 * PI) * w.z.max(0.0).powf(n) * w.z
        });
        assert!(rel(got, 1.0) < 1e-9, "Phong lobe n = {n}: {got}");
    }
    // 3. A sharp, anisotropic lobe at grazing view: the Beckmann density,
    //    changed to ωi by dωh = dωi/(4 ĥ·ωo), integrates to 1 over the whole
    //    sphere of ωi (its tail beyond ĥ·ωo = 0 is below e⁻³⁰⁰ here). At 89°
    //    the lobe is 57 times narrower out of the plane than in it.
    for (theta_o, ax, ay) in [
        (0.0, 1e-4, 1e-4),
        (60.0, 1e-3, 1e-2),
        (89.0, 1e-3, 1e-3),
        (89.0, 1e-4, 1e-4),
        (89.0, 1e-3, 1e-1),
    ] {
        let wo = view(theta_o);
        let mirror = DVec3::new(-wo.x, 0.0, wo.z);
        let got = q.integrate(mirror, false, |wi| {
            let h = (wi + wo).normalize();
            beckmann(h, ax, ay) * h.z / (4.0 * h.dot(wo))
        });
        assert!(
            rel(got, 1.0) < 1e-7,
            "Beckmann θo = {theta_o}°, α = ({ax}, {ay}): {got}"
        );
    }
}

// ---------------------------------------------------------------------------
// Energy.

#[test]
fn lambert_white_furnace_is_one() {
    let q = Quadrature::standard();
    let white = Brdf::LambertBrdf { albedo: 1.0 };
    for theta_o in [0.0, 45.0, 89.0] {
        let a = albedo(&q, &white, Lobe::Normal, view(theta_o), Vec3::X);
        assert!((a - 1.0).abs() < 1e-6, "θo = {theta_o}°: {a}");
    }
}

/// Incidence angles for the albedo sweeps: every 5° up to 80°, then every
/// degree, where lobes are cut by the horizon.
fn sweep_angles() -> Vec<f64> {
    (0..=16)
        .map(|i| 5.0 * f64::from(i))
        .chain((81..=89).map(f64::from))
        .collect()
}

/// For each model: the largest albedo over the sweep, and the albedo at
/// normal view, which for the normalised lobes is known exactly.
fn albedo_sweep(cases: &[(Brdf, Lobe, f32)]) -> Vec<(f64, f64)> {
    let q = Quadrature::standard();
    let angles = sweep_angles();
    cases
        .par_iter()
        .map(|&(brdf, lobe, t)| {
            let values: Vec<f64> = angles
                .par_iter()
                .map(|&a| albedo(&q, &brdf, lobe, view(a), tangent(t)))
                .collect();
            let max = values.iter().copied().fold(f64::MIN, f64::max);
            (max, values[0])
        })
        .collect()
}

#[test]
fn albedo_is_at_most_one_for_the_energy_conserving_models() {
    let mut cases = vec![(Brdf::LambertBrdf { albedo: 1.0 }, Lobe::Normal, 0.0)];
    for shininess in [1.0, 10.0, 1e3, 1e7] {
        let (kd, ks) = (0.0, 1.0);
        cases.push((
            Brdf::PhongNormalized { kd, ks, shininess },
            Lobe::Mirror,
            0.0,
        ));
    }
    for shininess in [1.0, 9.0, 100.0, 1e4, 1e7] {
        let (kd, ks) = (0.0, 1.0);
        cases.push((
            Brdf::BlinnPhongConserving { kd, ks, shininess },
            Lobe::Mirror,
            0.0,
        ));
    }
    cases.push((
        Brdf::BlinnPhongConserving {
            kd: 0.5,
            ks: 0.5,
            shininess: 32.0,
        },
        Lobe::Mirror,
        0.0,
    ));
    for alpha in [1e-4, 1e-2, 0.1, 0.3, 1.0] {
        cases.push((Brdf::CookTorrance { alpha, f0: 1.0 }, Lobe::Mirror, 0.0));
    }
    for (rho_d, rho_s, alpha_x, alpha_y) in [
        (0.0, 1.0, 1e-4, 1e-4),
        (0.0, 1.0, 0.1, 0.1),
        (0.0, 1.0, 0.3, 0.05),
        (0.0, 1.0, 0.6, 0.6),
        (0.5, 0.5, 0.2, 0.4),
    ] {
        let ward = Brdf::Ward {
            rho_d,
            rho_s,
            alpha_x,
            alpha_y,
        };
        cases.push((ward, Lobe::Mirror, 30.0));
    }
    for exponent in [0.0, 1.0, 10.0, 1e3, 1e7] {
        let retro = Brdf::Retroreflective {
            albedo: 1.0,
            weight: 1.0,
            exponent,
        };
        cases.push((retro, Lobe::Back, 0.0));
    }
    cases.push((
        Brdf::Retroreflective {
            albedo: 1.0,
            weight: 0.5,
            exponent: 100.0,
        },
        Lobe::Back,
        0.0,
    ));

    // Cook-Torrance and Ward at α = 1e-4 come out up to 1.4e-4 above 1 near
    // 89°: there the lobe is 3.5e-6 rad wide out of the plane, and f32
    // rounding of the directions (6e-8) jitters each sample by ~2 %. The same
    // integral with an f64 integrand gives 0.99998 (≤ 1).
    let results = albedo_sweep(&cases);
    for ((brdf, _, _), (max, normal)) in cases.iter().zip(&results) {
        println!("{brdf:?}: max albedo {max:.6}, at normal view {normal:.6}");
        assert!(*max <= 1.0 + 1e-3, "{brdf:?}: albedo {max}");
        // The normalised lobes are exactly 1 at normal view: a model that
        // lost energy would pass the bound above, so pin the value too.
        let exact = match brdf {
            Brdf::LambertBrdf { .. }
            | Brdf::PhongNormalized { .. }
            | Brdf::BlinnPhongConserving { .. }
            | Brdf::Retroreflective { .. } => Some(1.0),
            _ => None,
        };
        if let Some(exact) = exact {
            assert!((normal - exact).abs() < 1e-5, "{brdf:?}: {normal}");
        }
    }
}

#[test]
fn sharp_microfacet_lobes_keep_nearly_all_energy_at_normal_view() {
    // With α → 0 GGX/Smith and Ward tend to a mirror of reflectance f0 or ρs.
    let q = Quadrature::standard();
    let ct = Brdf::CookTorrance {
        alpha: 1e-3,
        f0: 1.0,
    };
    let a = albedo(&q, &ct, Lobe::Mirror, view(0.0), Vec3::X);
    assert!((a - 1.0).abs() < 1e-3, "Cook-Torrance α = 1e-3: {a}");
    let ward = Brdf::Ward {
        rho_d: 0.0,
        rho_s: 1.0,
        alpha_x: 1e-3,
        alpha_y: 2e-3,
    };
    let a = albedo(&q, &ward, Lobe::Mirror, view(0.0), tangent(30.0));
    assert!((a - 1.0).abs() < 1e-3, "Ward α = (1e-3, 2e-3): {a}");
}

#[test]
fn blinn_phong_textbook_factor_gains_energy() {
    // (n + 8)/(8π) (`blinn-phong-normalized`, as the course spells it)
    // instead of the exact c(n) (`blinn-phong-conserving`): at normal view
    // the albedo is (n + 8)/(8π c(n)): 1.0752 at n = 9, 1.018 at n = 100,
    // 1.002 at n = 1000; the exact factor gives 1.
    let q = Quadrature::standard();
    for (n, want) in [(9.0f32, 1.0752), (100.0, 1.018), (1000.0, 1.002)] {
        let exact = Brdf::BlinnPhongConserving {
            kd: 0.0,
            ks: 1.0,
            shininess: n,
        };
        let textbook = Brdf::BlinnPhongNormalized {
            kd: 0.0,
            ks: 1.0,
            shininess: n,
        };
        let a = albedo(&q, &exact, Lobe::Mirror, view(0.0), Vec3::X);
        let b = albedo(&q, &textbook, Lobe::Mirror, view(0.0), Vec3::X);
        let predicted = f64::from((n + 8.0) / (8.0 * std::f32::consts::PI))
            / f64::from(blinn_phong_normalization(n));
        assert!((a - 1.0).abs() < 1e-5, "exact factor at n = {n}: {a}");
        assert!((b - predicted).abs() < 1e-5, "n = {n}: {b} vs {predicted}");
        assert!((b - want).abs() < 1e-3, "n = {n}: textbook {b}");
    }
}

#[test]
fn oren_nayar_albedo_exceeds_one_only_slightly_near_grazing() {
    let q = Quadrature::standard();
    let sigmas = [0.1f32, 0.15, 0.2, 0.25, 0.3, 0.5, 1.0];
    let angles = [0.0, 30.0, 60.0, 70.0, 80.0, 85.0, 89.0, 89.9, 89.99];
    let jobs: Vec<(f32, f64)> = sigmas
        .iter()
        .flat_map(|&s| angles.iter().map(move |&a| (s, a)))
        .collect();
    let values: Vec<f64> = jobs
        .par_iter()
        .map(|&(sigma, a)| {
            let on = Brdf::OrenNayar { albedo: 1.0, sigma };
            albedo(&q, &on, Lobe::Normal, view(a), Vec3::X)
        })
        .collect();
    let (mut worst, mut at) = (0.0, (0.0, 0.0));
    for (&(s, a), &v) in jobs.iter().zip(&values) {
        println!("σ = {s}, θo = {a}°: albedo {v:.6}");
        if v > worst {
            (worst, at) = (v, (s, a));
        }
    }
    println!("largest: {worst:.6} at σ = {}, θo = {}°", at.0, at.1);
    // 0. Head-on view is exactly A: there β = 0, so the B term vanishes.
    let (a0, _) = oren_nayar_ab(0.2);
    let head_on = values[jobs.iter().position(|&j| j == (0.2, 0.0)).unwrap()];
    assert!(rel(head_on, f64::from(a0)) < 1e-6, "{head_on} vs A = {a0}");
    // The figures quoted on OREN_NAYAR_MAX_ALBEDO, σ = 0.2.
    for (theta, quoted, tol) in [
        (70.0, 0.9970, 1e-4),
        (80.0, 1.0066, 1e-4),
        (89.0, 1.0144, 1e-4),
        (89.9, 1.01510, 1e-5),
        (89.99, 1.01517, 1e-5),
    ] {
        let v = values[jobs.iter().position(|&j| j == (0.2, theta)).unwrap()];
        assert!((v - quoted).abs() < tol, "θo = {theta}°: {v}");
    }
    // 1. The measured largest value, as documented on OREN_NAYAR_MAX_ALBEDO
    //    (the quadrature's own error is below 1e-7 here: a rule with three
    //    times the points agrees to 1e-7).
    assert!((worst - 1.015_169).abs() < 1e-5, "largest albedo {worst}");
    assert_eq!(at, (0.2, 89.99));
    // 2. It approaches the analytic grazing limit A + B/2 from below, and the
    //    limit's maximum over σ is the documented constant.
    let limit = |s: f32| {
        let (a, b) = oren_nayar_ab(s);
        f64::from(a) + 0.5 * f64::from(b)
    };
    assert!(worst < limit(0.2) && limit(0.2) - worst < 2e-5);
    let best = (1..=4000)
        .map(|i| limit(i as f32 * 1e-4))
        .fold(f64::MIN, f64::max);
    assert!(
        (best - f64::from(OREN_NAYAR_MAX_ALBEDO)).abs() < 1e-5,
        "{best}"
    );
}

// ---------------------------------------------------------------------------
// Reciprocity.

/// A unit vector from two uniform numbers in [0, 1).
fn sphere(u: f32, v: f32) -> Vec3 {
    let z = 2.0 * u - 1.0;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let p = 2.0 * std::f32::consts::PI * v;
    Vec3::new(r * p.cos(), r * p.sin(), z)
}

fn unit_param() -> impl Strategy<Value = f32> {
    prop_oneof![Just(0.0f32), Just(1.0f32), 0.0f32..=1.0]
}

fn alpha_param() -> impl Strategy<Value = f32> {
    prop_oneof![
        Just(MIN_ALPHA),
        Just(MAX_ALPHA),
        (-4.0f32..=1.0).prop_map(|e| 10f32.powf(e).clamp(MIN_ALPHA, MAX_ALPHA)),
    ]
}

fn exponent_param() -> impl Strategy<Value = f32> {
    prop_oneof![
        Just(0.0f32),
        Just(MAX_SHININESS),
        (0.0f32..=7.0).prop_map(|e| 10f32.powf(e).min(MAX_SHININESS)),
    ]
}

fn sigma_param() -> impl Strategy<Value = f32> {
    prop_oneof![Just(0.0f32), 0.0f32..=3.0, Just(1e30f32), Just(f32::MAX)]
}

/// Every model with parameters over (and at the ends of) its valid range.
fn any_brdf() -> impl Strategy<Value = Brdf> {
    prop_oneof![
        unit_param().prop_map(|albedo| Brdf::LambertBrdf { albedo }),
        (unit_param(), unit_param(), exponent_param())
            .prop_map(|(kd, ks, shininess)| Brdf::PhongNormalized { kd, ks, shininess }),
        (unit_param(), unit_param(), exponent_param())
            .prop_map(|(kd, ks, shininess)| Brdf::BlinnPhongConserving { kd, ks, shininess }),
        (unit_param(), unit_param(), exponent_param())
            .prop_map(|(kd, ks, shininess)| Brdf::BlinnPhongNormalized { kd, ks, shininess }),
        (unit_param(), sigma_param()).prop_map(|(albedo, sigma)| Brdf::OrenNayar { albedo, sigma }),
        (alpha_param(), unit_param()).prop_map(|(alpha, f0)| Brdf::CookTorrance { alpha, f0 }),
        (unit_param(), unit_param(), alpha_param(), alpha_param()).prop_map(
            |(rho_d, rho_s, alpha_x, alpha_y)| Brdf::Ward {
                rho_d,
                rho_s,
                alpha_x,
                alpha_y
            }
        ),
        (unit_param(), unit_param(), exponent_param()).prop_map(|(albedo, weight, exponent)| {
            Brdf::Retroreflective {
                albedo,
                weight,
                exponent,
            }
        }),
    ]
}

/// A random frame: normal, tangent ⟂ normal, and two directions.
fn any_frame() -> impl Strategy<Value = BrdfInput> {
    (
        (0.0f32..1.0, 0.0f32..1.0),
        0.0f32..360.0,
        (0.0f32..1.0, 0.0f32..1.0),
        (0.0f32..1.0, 0.0f32..1.0),
    )
        .prop_map(|(n, t, wi, wo)| {
            let n = sphere(n.0, n.1).normalize();
            let (b1, b2) = n.any_orthonormal_pair();
            let t = t.to_radians();
            BrdfInput {
                n,
                tangent: b1 * t.cos() + b2 * t.sin(),
                wi: sphere(wi.0, wi.1).normalize(),
                wo: sphere(wo.0, wo.1).normalize(),
            }
        })
}

fn swapped(i: &BrdfInput) -> BrdfInput {
    BrdfInput {
        wi: i.wo,
        wo: i.wi,
        ..*i
    }
}

fn close(a: f32, b: f32, tol: f32) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(4096))]

    /// f(ωi, ωo) = f(ωo, ωi) for every model, relative 1e-5, per colour part.
    #[test]
    fn every_model_is_reciprocal(brdf in any_brdf(), frame in any_frame()) {
        let f = brdf.eval(&frame);
        let g = brdf.eval(&swapped(&frame));
        for v in [f.diffuse, f.specular] {
            prop_assert!(v.is_finite() && v >= 0.0, "{:?} at {:?}: {:?}", brdf, frame, f);
        }
        prop_assert!(close(f.diffuse, g.diffuse, 1e-5), "{:?} vs {:?}", f, g);
        prop_assert!(close(f.specular, g.specular, 1e-5), "{:?} vs {:?}", f, g);
    }

    /// Finite and ≥ 0 everywhere, including directions exactly on the
    /// horizon, within 1e-38 of it, and below it; f·cos θi stays finite too.
    #[test]
    fn every_output_is_finite_and_non_negative(
        brdf in any_brdf(),
        ci in prop_oneof![Just(0.0f32), Just(1e-38), Just(1e-20), Just(1e-7), Just(1.0), -1.0f32..=1.0],
        co in prop_oneof![Just(0.0f32), Just(1e-38), Just(1e-20), Just(1e-7), Just(1.0), -1.0f32..=1.0],
        phi_i in prop_oneof![Just(0.0f32), Just(180.0), 0.0f32..360.0],
        phi_o in prop_oneof![Just(0.0f32), Just(180.0), 0.0f32..360.0],
        t in 0.0f32..360.0,
    ) {
        let at = |c: f32, phi: f32| {
            let s = (1.0 - c * c).max(0.0).sqrt();
            let p = phi.to_radians();
            Vec3::new(s * p.cos(), s * p.sin(), c)
        };
        let frame = input(at(ci, phi_i), at(co, phi_o), tangent(t));
        let f = brdf.eval(&frame);
        for v in [f.diffuse, f.specular, f.total(), f.total() * frame.wi.z] {
            prop_assert!(v.is_finite() && v >= 0.0, "{:?} at {:?}: {:?}", brdf, frame, f);
        }
        if ci <= 0.0 || co <= 0.0 {
            prop_assert_eq!(f, BrdfValue::ZERO, "below the surface");
        }
    }
}

#[test]
fn the_lectures_phong_and_blinn_phong_are_not_reciprocal() {
    // Read as BRDFs, the lecture's specular terms are f = ks·lobe/(N·L),
    // because the shader outputs ks·lobe·E without the factor N·L.
    // Swapping L and V leaves the lobe alone but changes 1/(N·L) into
    // 1/(N·V): the ratio is (N·V)/(N·L), not 1.
    let n = Vec3::Z;
    let l = dir(60.0, 0.0).as_vec3();
    let v = dir(20.0, 180.0).as_vec3();
    let lecture = |f: fn(Vec3, &HalfVector, f32) -> f32, l: Vec3, v: Vec3| {
        f(n, &HalfVector::new(l, v), 8.0) / n.dot(l)
    };
    let expected_ratio = f64::from(n.dot(v) / n.dot(l));
    assert!((expected_ratio - 1.879).abs() < 1e-3);
    for lobe in [phong as fn(Vec3, &HalfVector, f32) -> f32, blinn_phong] {
        let ratio = f64::from(lecture(lobe, l, v) / lecture(lobe, v, l));
        assert!(rel(ratio, expected_ratio) < 1e-5, "ratio {ratio}");
    }
    // The normalised versions of the same lobes are reciprocal at this pair.
    for brdf in [
        Brdf::PhongNormalized {
            kd: 0.0,
            ks: 1.0,
            shininess: 8.0,
        },
        Brdf::BlinnPhongConserving {
            kd: 0.0,
            ks: 1.0,
            shininess: 8.0,
        },
    ] {
        let f = brdf.eval(&input(l, v, Vec3::X)).total();
        let g = brdf.eval(&input(v, l, Vec3::X)).total();
        assert!(close(f, g, 1e-6) && f > 0.1, "{brdf:?}: {f} vs {g}");
    }
}

// ---------------------------------------------------------------------------
// Against independent references.

/// A grid of direction pairs above the surface, θ up to 88°.
fn direction_grid() -> Vec<(DVec3, DVec3)> {
    let thetas = [0.0, 10.0, 30.0, 50.0, 70.0, 80.0, 88.0];
    let phis = [0.0, 45.0, 90.0, 135.0, 180.0, 250.0];
    let mut pairs = Vec::new();
    for &ti in &thetas {
        for &to in &thetas {
            for &p in &phis {
                pairs.push((dir(ti, 0.0), dir(to, p)));
            }
        }
    }
    pairs
}

#[test]
fn cook_torrance_matches_an_f64_closed_form() {
    // The textbook formulas in f64, with angles: f0 = 1, so F = 1.
    let alpha = 0.3f64;
    let a2 = alpha * alpha;
    let reference = |l: DVec3, v: DVec3| {
        let h = (l + v).normalize();
        let nh = h.z;
        let d = a2 / (PI * (nh * nh * (a2 - 1.0) + 1.0).powi(2));
        let g1 = |w: DVec3| {
            let tan2 = w.z.acos().tan().powi(2);
            2.0 / (1.0 + (1.0 + a2 * tan2).sqrt())
        };
        d * g1(l) * g1(v) / (4.0 * l.z * v.z)
    };
    let ct = Brdf::CookTorrance {
        alpha: 0.3,
        f0: 1.0,
    };
    for (l, v) in direction_grid() {
        let (l32, v32) = (l.as_vec3(), v.as_vec3());
        let got = f64::from(ct.eval(&input(l32, v32, Vec3::X)).specular);
        let want = reference(l32.as_dvec3(), v32.as_dvec3());
        assert!(rel(got, want) < 1e-5, "L = {l}, V = {v}: {got} vs {want}");
    }
}

#[test]
fn cook_torrance_fresnel_is_f0_at_normal_incidence() {
    // L = V = N gives H·V = 1, so F = f0 exactly, and f scales with it.
    let at = |f0| {
        Brdf::CookTorrance { alpha: 0.2, f0 }
            .eval(&input(Vec3::Z, Vec3::Z, Vec3::X))
            .specular
    };
    let (one, f0) = (at(1.0), at(0.04));
    assert!(close(f0, 0.04 * one, 1e-6), "{f0} vs {one}");
    // And the peak is D·G/4 with G = 1: 1/(4π α²).
    let peak = 1.0 / (4.0 * std::f32::consts::PI * 0.04);
    assert!(close(one, peak, 1e-6), "{one} vs {peak}");
}

#[test]
fn ward_matches_an_f64_closed_form() {
    // The formula as printed, in f64, with the unit half vector form.
    let (ax, ay) = (0.2f64, 0.05f64);
    let t = tangent(30.0);
    let (x, y) = (t.as_dvec3(), DVec3::Z.cross(t.as_dvec3()));
    let reference = |l: DVec3, v: DVec3| {
        let h = l + v;
        let e = ((h.dot(x) / ax).powi(2) + (h.dot(y) / ay).powi(2)) / (h.z * h.z);
        (
            1.0 / (PI * ax * ay) * h.dot(h) / h.z.powi(4) * (-e).exp(),
            e,
        )
    };
    let ward = Brdf::Ward {
        rho_d: 0.0,
        rho_s: 1.0,
        alpha_x: 0.2,
        alpha_y: 0.05,
    };
    let mut compared = 0;
    for (l, v) in direction_grid() {
        let (l32, v32) = (l.as_vec3(), v.as_vec3());
        let got = f64::from(ward.eval(&input(l32, v32, t)).specular);
        let (want, e) = reference(l32.as_dvec3(), v32.as_dvec3());
        // exp(−e) turns a relative error ε of e into e·ε: allow for it.
        if e < 100.0 {
            compared += 1;
            assert!(
                rel(got, want) < 1e-5 * (1.0 + e),
                "L = {l}, V = {v}: {got} vs {want}"
            );
        } else {
            assert_eq!(got, 0.0);
        }
    }
    assert!(compared > 100, "only {compared} pairs in the lobe");
}

#[test]
fn oren_nayar_with_sigma_zero_is_lambert() {
    let on = Brdf::OrenNayar {
        albedo: 0.7,
        sigma: 0.0,
    };
    let lambert = Brdf::LambertBrdf { albedo: 0.7 };
    for (l, v) in direction_grid() {
        let i = input(l.as_vec3(), v.as_vec3(), Vec3::X);
        assert_eq!(on.eval(&i), lambert.eval(&i), "L = {l}, V = {v}");
    }
}

#[test]
fn oren_nayar_matches_the_formula_with_angles() {
    // The paper's form with θ, φ and trigonometry, in f64.
    let (albedo, sigma) = (0.8f64, 0.4f64);
    let s2 = sigma * sigma;
    let (a, b) = (1.0 - 0.5 * s2 / (s2 + 0.33), 0.45 * s2 / (s2 + 0.09));
    let on = Brdf::OrenNayar {
        albedo: 0.8,
        sigma: 0.4,
    };
    for (l, v) in direction_grid() {
        let (ti, to) = (l.z.acos(), v.z.acos());
        let dphi = l.y.atan2(l.x) - v.y.atan2(v.x);
        // The azimuth is undefined along N; the model then has no B term.
        let c = if ti < 1e-9 || to < 1e-9 {
            0.0
        } else {
            dphi.cos().max(0.0)
        };
        let want = albedo / PI * (a + b * c * ti.max(to).sin() * ti.min(to).tan());
        let got = f64::from(on.eval(&input(l.as_vec3(), v.as_vec3(), Vec3::X)).diffuse);
        assert!(rel(got, want) < 1e-5, "L = {l}, V = {v}: {got} vs {want}");
    }
}

#[test]
fn retroreflection_sends_light_back_toward_the_light() {
    // The goniometric diagram's point: for light at 60°, the brightest view
    // is the light's own direction, not the mirror direction.
    let retro = Brdf::Retroreflective {
        albedo: 0.0,
        weight: 1.0,
        exponent: 100.0,
    };
    let l = dir(60.0, 0.0).as_vec3();
    let back = retro.eval(&input(l, l, Vec3::X)).total();
    let mirror = retro
        .eval(&input(l, dir(60.0, 180.0).as_vec3(), Vec3::X))
        .total();
    assert!(
        close(back, 102.0 / (2.0 * std::f32::consts::PI), 1e-6),
        "{back}"
    );
    assert_eq!(mirror, 0.0, "the mirror direction is 120° away: cos < 0");
}

// ---------------------------------------------------------------------------
// Parameters and names.

fn samples() -> Vec<Brdf> {
    vec![
        Brdf::LambertBrdf { albedo: 0.8 },
        Brdf::PhongNormalized {
            kd: 0.6,
            ks: 0.4,
            shininess: 32.0,
        },
        Brdf::BlinnPhongConserving {
            kd: 0.6,
            ks: 0.4,
            shininess: 64.0,
        },
        Brdf::OrenNayar {
            albedo: 0.8,
            sigma: 0.3,
        },
        Brdf::CookTorrance {
            alpha: 0.2,
            f0: 0.04,
        },
        Brdf::Ward {
            rho_d: 0.3,
            rho_s: 0.6,
            alpha_x: 0.3,
            alpha_y: 0.05,
        },
        Brdf::Retroreflective {
            albedo: 0.5,
            weight: 0.5,
            exponent: 50.0,
        },
    ]
}

#[test]
fn names_are_the_command_line_spellings() {
    let names: Vec<&str> = samples().iter().map(Brdf::name).collect();
    assert_eq!(
        names,
        [
            "lambert-brdf",
            "phong-normalized",
            "blinn-phong-conserving",
            "oren-nayar",
            "cook-torrance",
            "ward",
            "retroreflective"
        ]
    );
}

#[test]
fn ron_names_models_by_variant() {
    let parsed: Brdf = ron::from_str("OrenNayar(albedo: 0.8, sigma: 0.3)").unwrap();
    assert_eq!(parsed, samples()[3]);
    for b in samples() {
        let text = ron::to_string(&b).unwrap();
        assert_eq!(ron::from_str::<Brdf>(&text).unwrap(), b, "{text}");
    }
    assert!(ron::from_str::<Brdf>("OrenNayar(albedo: 0.8, sigma: 0.3, rho: 1.0)").is_err());
    assert!(
        ron::from_str::<Brdf>("Ward(rho_d: 0.1)").is_err(),
        "missing fields"
    );
}

#[test]
fn validate_accepts_the_valid_ranges_and_names_what_is_wrong() {
    for b in samples() {
        assert_eq!(b.validate(), Ok(()), "{b:?}");
    }
    let bad = [
        (
            Brdf::LambertBrdf { albedo: 1.5 },
            "lambert-brdf: albedo must be in [0, 1], got 1.5",
        ),
        (
            Brdf::PhongNormalized {
                kd: f32::NAN,
                ks: 0.1,
                shininess: 1.0,
            },
            "phong-normalized: kd must be in [0, 1], got NaN",
        ),
        (
            Brdf::BlinnPhongConserving {
                kd: 0.1,
                ks: 0.1,
                shininess: 2e7,
            },
            "blinn-phong-conserving: shininess must be in [0, 10000000], got 20000000",
        ),
        (
            Brdf::OrenNayar {
                albedo: 0.5,
                sigma: -0.1,
            },
            "oren-nayar: sigma must be a finite number ≥ 0, got -0.1",
        ),
        (
            Brdf::OrenNayar {
                albedo: 0.5,
                sigma: f32::INFINITY,
            },
            "oren-nayar: sigma must be a finite number ≥ 0, got inf",
        ),
        (
            Brdf::CookTorrance {
                alpha: 0.0,
                f0: 0.5,
            },
            "cook-torrance: alpha must be in [0.0001, 10], got 0",
        ),
        (
            Brdf::CookTorrance {
                alpha: 0.5,
                f0: 1.01,
            },
            "cook-torrance: f0 must be in [0, 1], got 1.01",
        ),
        (
            Brdf::Ward {
                rho_d: 0.1,
                rho_s: 0.1,
                alpha_x: 0.1,
                alpha_y: 11.0,
            },
            "ward: alpha_y must be in [0.0001, 10], got 11",
        ),
        (
            Brdf::Retroreflective {
                albedo: 0.5,
                weight: -1.0,
                exponent: 1.0,
            },
            "retroreflective: weight must be in [0, 1], got -1",
        ),
    ];
    for (b, message) in bad {
        assert_eq!(b.validate(), Err(message.to_string()));
    }
}

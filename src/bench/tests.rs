use super::*;
use crate::render::{MAX_GRID, render};

#[test]
fn pareto_front_keeps_the_undominated() {
    // (time, error): a is fastest, d most accurate, b is dominated by a
    // (slower and worse), c and e tie and both stay.
    let pts = [(1.0, 0.5), (2.0, 0.6), (3.0, 0.1), (10.0, 1e-6), (3.0, 0.1)];
    assert_eq!(pareto_front(&pts), vec![true, false, true, true, true]);
    assert_eq!(pareto_front(&[]), Vec::<bool>::new());
}

#[test]
fn errors_are_max_and_rms_over_channels() {
    let film = [[1.0f32, 0.0, 0.0], [0.0, 0.0, 0.0]];
    let want = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.5]];
    let (max, rms) = errors(&film, &want);
    assert_eq!(max, 1.0);
    assert!((rms - (1.25f64 / 6.0).sqrt()).abs() < 1e-15);
    let (max, _) = errors(&[[f32::NAN, 0.0, 0.0]], &[[0.0; 3]]);
    assert_eq!(
        max,
        f64::INFINITY,
        "a NaN pixel must count as the worst error"
    );
}

/// Uniform supersampling converges to the exact pixel integral: on the lab
/// sphere the 4×4, 16×16 and 64×64 grids' worst pixels (at the silhouette,
/// a jump of at most 1 here) fall with the grid, each within 1/n of the
/// exact reference.
#[test]
fn supersampling_converges_to_the_exact_reference() {
    let scene = target_scene(Model::BlinnPhong, 100.0);
    let (w, h) = (40, 40);
    let exact: Vec<[f64; 3]> = Reference::new(&scene)
        .aa_image(w, h, Quality::STANDARD)
        .px
        .iter()
        .map(|p| p.value)
        .collect();
    let mut last = f64::INFINITY;
    for n in [4, 16, MAX_GRID] {
        let mut out = vec![[0.0; 3]; w * h];
        supersample(&scene, w, h, n, &mut out, |v| v).expect("renders");
        let mut max = 0.0f64;
        for (a, b) in out.iter().zip(&exact) {
            for c in 0..3 {
                max = max.max((a[c] - b[c]).abs());
            }
        }
        assert!(max < 1.0 / n as f64, "{n}×{n}: {max}");
        assert!(max < last, "{n}×{n}: {max} not below {last}");
        last = max;
    }
    let mut out = vec![[0.0; 3]; 4];
    assert!(supersample(&scene, 2, 2, 0, &mut out, |v| v).is_err());
    assert!(supersample(&scene, 2, 2, MAX_GRID + 1, &mut out, |v| v).is_err());
    assert!(supersample(&scene, 3, 2, 1, &mut out, |v| v).is_err());
}

/// The mesh grids are the mesh renderer's samples: one a pixel is its
/// centre mode exactly, and every aa pixel is the mean of its 2×2 grid or,
/// where the aa refined it, of its 8×8 grid (to the rounding of the mean),
/// some pixels the one and some the other.
#[test]
fn mesh_grid_is_the_mesh_renderer() {
    let scene = mesh_scene("ico:2", Shading::Phong);
    let (w, h) = (48, 40);
    let grid = |n: usize| {
        let mut out = vec![[0.0f32; 3]; w * h];
        supersample(&scene, w, h, n, &mut out, |v| v.map(|c| c as f32)).expect("renders");
        out
    };
    let centre = render(
        &scene,
        &RenderSettings::new(w, h).with_pixel(crate::render::PixelMode::Centre),
    );
    assert_eq!(centre.pixels(), grid(1).as_slice());
    let film = render(&scene, &RenderSettings::new(w, h));
    let (coarse, fine) = (grid(2), grid(8));
    let near = |a: &[f32; 3], b: &[f32; 3]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-6);
    let (mut two, mut eight) = (0, 0);
    for ((p, c), f) in film.pixels().iter().zip(&coarse).zip(&fine) {
        match (near(p, c), near(p, f)) {
            (true, false) => two += 1,
            (false, true) => eight += 1,
            (true, true) => {}
            (false, false) => panic!("{p:?} is neither grid's mean: {c:?}, {f:?}"),
        }
    }
    assert!(two > 100 && eight > 50, "2×2: {two}, 8×8: {eight}");
}

#[test]
fn cases_cover_every_family_and_filter() {
    for quick in [true, false] {
        let all = cases(&Plan {
            quick,
            families: Vec::new(),
        });
        for f in Family::ALL {
            assert!(all.iter().any(|c| c.family == f), "{f} missing");
        }
        for c in &all {
            c.scene.validate().unwrap_or_else(|e| panic!("{c:?}: {e}"));
            crate::render::check_assets(&c.scene).unwrap_or_else(|e| panic!("{}: {e}", c.label));
            assert_eq!(
                c.reference == ReferenceKind::Exact,
                c.scene.is_lab_sphere(),
                "{}: the exact reference exactly for the lab sphere",
                c.label
            );
        }
    }
    let only = cases(&Plan {
        quick: true,
        families: vec![Family::SpotPlane, Family::CookTorrance],
    });
    assert!(!only.is_empty());
    assert!(
        only.iter()
            .all(|c| matches!(c.family, Family::SpotPlane | Family::CookTorrance))
    );
    assert_eq!("mesh-phong".parse::<Family>(), Ok(Family::MeshPhong));
    let err = "sphere".parse::<Family>().unwrap_err();
    assert!(
        err.contains("lab-sphere") && err.contains("'sphere'"),
        "{err}"
    );
}

/// A quick run of two families: every competitor measured, the adaptive
/// default within the Foundation's bound of the exact lab sphere and
/// better than centre mode, the fronts consistent with the numbers, and the
/// JSON spelled as documented.
#[test]
fn quick_run_measures_every_competitor() {
    let plan = Plan {
        quick: true,
        families: vec![Family::LabSphere, Family::SpotPlane],
    };
    let mut cases_seen = 0;
    let mut outcomes_seen = 0;
    let report = run(&plan, Some("test cpu".to_string()), &mut |p| match p {
        Progress::Case { .. } => cases_seen += 1,
        Progress::Competitor { .. } => outcomes_seen += 1,
        Progress::Reference { .. } | Progress::Sweep { .. } => {}
    })
    .expect("runs");
    assert_eq!(cases_seen, report.cases.len());
    assert_eq!(outcomes_seen, report.cases.len() * Competitor::ALL.len());
    assert_eq!(report.families.len(), 2);
    for r in &report.cases {
        let get = |c| {
            r.outcomes
                .iter()
                .find(|o| o.competitor == c)
                .expect("every competitor")
        };
        for o in &r.outcomes {
            assert!(o.timing.frames >= 2 && o.timing.min_ms <= o.timing.median_ms);
            assert!(o.timing.median_ms <= o.timing.max_ms);
            assert!(o.max_error.is_finite() && o.rms_error <= o.max_error);
        }
        let adaptive = get(Competitor::Adaptive);
        assert!(
            adaptive.max_error < get(Competitor::Centre).max_error,
            "{}",
            r.case.label
        );
        if r.case.reference == ReferenceKind::Exact {
            assert!(
                adaptive.max_error <= 1.0 / 255.0,
                "{}: {}",
                r.case.label,
                adaptive.max_error
            );
            assert!(adaptive.max_error < get(Competitor::Grid16).max_error);
        }
        // The grids estimate the same integral better as they grow.
        assert!(get(Competitor::Grid16).rms_error < get(Competitor::Grid4).rms_error);
        let points: Vec<_> = r
            .outcomes
            .iter()
            .map(|o| (o.timing.median_ms, o.max_error))
            .collect();
        let front = pareto_front(&points);
        assert_eq!(
            front,
            r.outcomes.iter().map(|o| o.pareto).collect::<Vec<_>>()
        );
        assert!(front.iter().any(|&f| f));
    }
    let json = serde_json::to_value(&report).expect("serialises");
    assert_eq!(json["conditions"]["cpu"], "test cpu");
    assert_eq!(json["cases"][0]["family"], "lab-sphere");
    assert_eq!(json["cases"][0]["reference"], "exact");
    assert_eq!(json["cases"][0]["outcomes"][1]["competitor"], "grid-4x4");
    assert!(json["cases"][0]["outcomes"][0]["timing"]["median_ms"].is_f64());
    assert!(json["families"][1]["outcomes"][5]["pareto"].is_boolean());
    let table = report.table();
    assert!(
        table.contains("lab-sphere") && table.contains("naive-4x4"),
        "{table}"
    );
    let p = plot(&report, 900, 600).expect("plots");
    assert_eq!((p.width(), p.height()), (900, 600));
}

/// The threshold sweep on the bump-mapped sphere (quick): every setting
/// measured; lower thresholds refine more pixels and err less; "never"
/// refines nothing; the default's pixels are the bench's adaptive
/// competitor's; the fronts follow the numbers; and families the
/// thresholds do not decide are refused.
#[test]
fn the_refinement_sweep_orders_its_settings() {
    use super::sweep::{FACTORS, sweep};
    let plan = Plan {
        quick: true,
        families: vec![Family::BumpSphere],
    };
    let mut points_seen = 0;
    let report = sweep(&plan, None, &mut |p| {
        if let Progress::Sweep { .. } = p {
            points_seen += 1;
        }
    })
    .expect("runs");
    assert_eq!(report.cases.len(), 1);
    assert_eq!(points_seen, FACTORS.len());
    let points = &report.cases[0].points;
    for pair in points.windows(2) {
        assert!(pair[0].refined >= pair[1].refined, "{pair:?}");
    }
    let (finest, never) = (&points[0], &points[FACTORS.len() - 1]);
    assert_eq!(never.refined, 0.0);
    assert!(finest.refined > 0.5, "{finest:?}");
    assert!(finest.max_error < never.max_error);
    assert!(finest.rms_error < never.rms_error);
    assert!(finest.srgb_off < never.srgb_off && finest.srgb_max_steps < never.srgb_max_steps);
    // The 8-bit comparison itself: equal codes, and one value a step off.
    let exact = [[0.5f64, 0.001, 0.0], [1.0, 0.2, 0.7]];
    let mut values: Vec<[f32; 3]> = exact.iter().map(|p| p.map(|v| v as f32)).collect();
    assert_eq!(super::sweep::srgb_errors(&values, &exact), (0, 0.0));
    values[1][1] = 0.21;
    let (steps, off) = super::sweep::srgb_errors(&values, &exact);
    assert!(
        steps >= 1 && (off - 1.0 / 6.0).abs() < 1e-12,
        "{steps} {off}"
    );
    let default = points
        .iter()
        .find(|p| p.factor == 1.0)
        .expect("the default");
    assert!(default.refined > 0.0 && default.refined < finest.refined);
    // The default is what `--pixel aa` renders.
    let case = &report.cases[0].case;
    let mut film = Film::new(case.width, case.height);
    let _ = Renderer::new().render_into(
        &case.scene,
        &RenderSettings::new(case.width, case.height),
        &mut film,
    );
    let want = reference(case).expect("a reference");
    assert_eq!(
        (default.max_error, default.rms_error),
        errors(film.pixels(), &want)
    );
    let front = pareto_front(
        &points
            .iter()
            .map(|p| (p.timing.median_ms, p.max_error))
            .collect::<Vec<_>>(),
    );
    assert_eq!(front, points.iter().map(|p| p.pareto).collect::<Vec<_>>());
    assert_eq!(report.families.len(), 1);
    assert!(report.table().contains("×1 (the default)"));
    assert!(report.table().contains("the pick ("));
    // The pick's rule, on the measured points and on altered ones.
    use super::sweep::{FOUNDATION_BOUND, PICK_OFF, PICK_RMS, PICK_RMS_FLOOR, pick};
    assert_eq!(pick(&report.cases), report.pick);
    let chosen = report.pick.expect("the finest setting always qualifies");
    let k = FACTORS.iter().position(|&f| f == chosen).expect("a factor");
    let best = &points[0];
    assert!(
        points[k].srgb_max_steps <= best.srgb_max_steps
            && points[k].rms_error <= (best.rms_error * PICK_RMS).max(PICK_RMS_FLOOR)
            && points[k].srgb_off <= best.srgb_off + PICK_OFF
            && (best.max_error > FOUNDATION_BOUND || points[k].max_error <= FOUNDATION_BOUND)
    );
    let mut cases = report.cases.clone();
    let finest = cases[0].points[0].clone();
    for p in &mut cases[0].points {
        (p.srgb_max_steps, p.rms_error, p.srgb_off, p.max_error) = (
            finest.srgb_max_steps,
            finest.rms_error,
            finest.srgb_off,
            FOUNDATION_BOUND / 2.0,
        );
    }
    let last = FACTORS.len() - 2;
    assert_eq!(
        pick(&cases),
        Some(FACTORS[last]),
        "never refining is no pick"
    );
    cases[0].points[last].srgb_off += 1.1 * PICK_OFF;
    assert_eq!(pick(&cases), Some(FACTORS[last - 1]));
    cases[0].points[last - 1].rms_error = 1.01 * (finest.rms_error * PICK_RMS).max(PICK_RMS_FLOOR);
    assert_eq!(pick(&cases), Some(FACTORS[last - 2]));
    cases[0].points[last - 2].max_error = 1.5 * FOUNDATION_BOUND;
    assert_eq!(pick(&cases), Some(FACTORS[last - 3]));
    for p in &mut cases[0].points[1..] {
        p.srgb_max_steps += 1;
    }
    assert_eq!(pick(&cases), Some(0.0));
    assert_eq!(pick(&[]), None);
    let refused = sweep(
        &Plan {
            quick: true,
            families: vec![Family::LabSphere],
        },
        None,
        &mut |_| {},
    );
    assert!(matches!(refused, Err(BenchError::Usage(ref m)) if m.contains("bump-sphere")));
}

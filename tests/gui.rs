//! The first window, driven the way a screen reader or a student drives it:
//! widgets found by role and name, values set through AccessKit, the pointer
//! dragged across the sphere. Every check compares the pixels the view last
//! uploaded with a render of the expected scene made here, independently,
//! at the size the lab rendered at: the picture's size on screen in physical
//! pixels.

use egui::accesskit::Role;
use egui::{Pos2, Rect, Vec2, pos2, vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use glam::Vec3;
use shadelab::app::SphereLab;
use shadelab::gui::{SPHERE_IMAGE_LABEL, SphereView};
use shadelab::{Light, Model, RenderSettings, Scene, render};

/// The window's size in points, as the app opens it.
const WINDOW: Vec2 = vec2(1000.0, 700.0);

fn harness() -> Harness<'static, SphereView> {
    harness_at(WINDOW, 1.0)
}

/// A window of `size` points at `ppp` physical pixels per point.
fn harness_at(size: Vec2, ppp: f32) -> Harness<'static, SphereView> {
    Harness::builder()
        .with_size(size)
        .with_pixels_per_point(ppp)
        .build_ui_state(
            |ui, view: &mut SphereView| view.show(ui),
            SphereView::new(SphereLab::new()),
        )
}

/// Asserts that the view shows, and has uploaded, exactly the sRGB pixels of
/// `scene` rendered aa at the size the lab last rendered at.
#[track_caller]
fn assert_shows(harness: &Harness<'_, SphereView>, scene: &Scene) {
    let view = harness.state();
    assert_eq!(
        view.shown_revision(),
        Some(view.lab().revision()),
        "the texture holds the lab's latest render"
    );
    let (w, h, shown) = view.shown_rgba().expect("an image was uploaded");
    assert_eq!((w, h), view.lab().image_size());
    let expected = render(scene, &RenderSettings::new(w, h)).to_srgb8_rgba();
    let differing = shown
        .chunks_exact(4)
        .zip(expected.chunks_exact(4))
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(differing, 0, "pixels differing from the expected render");
}

/// The screen position of image-plane point (x, y) inside the picture's rect.
fn screen_point(rect: Rect, x: f64, y: f64) -> Pos2 {
    let u = ((x + 1.1) / 2.2) as f32;
    let v = ((1.1 - y) / 2.2) as f32;
    pos2(
        rect.left() + u * rect.width(),
        rect.top() + v * rect.height(),
    )
}

fn picture_rect(harness: &Harness<'_, SphereView>) -> Rect {
    harness
        .get_by_role_and_label(Role::Image, SPHERE_IMAGE_LABEL)
        .rect()
}

#[test]
fn the_window_opens_on_the_default_scene() {
    let harness = harness();
    assert_shows(&harness, &Scene::default());
}

#[test]
fn each_slider_sets_its_parameter_and_the_picture_follows() {
    type Expect = fn(&mut Scene);
    let cases: [(&str, f64, Expect); 4] = [
        ("ka", 0.4, |s| s.material.ka = 0.4),
        ("kd", 0.3, |s| s.material.kd = 0.3),
        ("ks", 0.25, |s| s.material.ks = 0.25),
        ("shininess", 1000.0, |s| s.material.shininess = 1000.0),
    ];
    for (label, value, expect) in cases {
        let mut harness = harness();
        harness
            .get_by_role_and_label(Role::Slider, label)
            .set_value_accesskit(value);
        harness.run();

        let mut expected = Scene::default();
        expect(&mut expected);
        assert_eq!(
            harness.state().lab().scene(),
            &expected,
            "after setting {label} to {value}"
        );
        assert_shows(&harness, &expected);
    }
}

#[test]
fn the_light_sliders_set_azimuth_and_elevation() {
    let mut harness = harness();
    harness
        .get_by_role_and_label(Role::Slider, "azimuth")
        .set_value_accesskit(-30.0);
    harness.run();
    harness
        .get_by_role_and_label(Role::Slider, "elevation")
        .set_value_accesskit(20.0);
    harness.run();

    assert_eq!(harness.state().lab().light_az_el(), (-30.0, 20.0));
    let expected = Scene {
        lights: vec![Light::from_az_el(-30.0, 20.0, Vec3::ONE)],
        ..Scene::default()
    };
    assert_eq!(harness.state().lab().scene(), &expected);
    assert_shows(&harness, &expected);
}

#[test]
fn the_model_switch_changes_the_model() {
    let mut harness = harness();
    for model in [Model::Lambert, Model::Phong, Model::BlinnPhong] {
        let label = match model {
            Model::Lambert => "Lambert",
            Model::Phong => "Phong",
            Model::BlinnPhong => "Blinn-Phong",
        };
        harness
            .get_by_role_and_label(Role::RadioButton, label)
            .click_accesskit();
        harness.run();
        let expected = Scene {
            model,
            ..Scene::default()
        };
        assert_eq!(harness.state().lab().scene(), &expected, "{label}");
        assert_shows(&harness, &expected);
        // Lambert has no specular term: its controls are greyed out.
        for specular_control in ["ks", "shininess"] {
            let slider = harness.get_by_role_and_label(Role::Slider, specular_control);
            assert_eq!(
                slider.accesskit_node().is_disabled(),
                !model.has_specular(),
                "{specular_control} under {label}"
            );
        }
    }
}

#[test]
fn dragging_on_the_sphere_moves_the_light_to_the_normal_there() {
    let mut harness = harness();
    let rect = picture_rect(&harness);
    let (x, y) = (0.5, 0.3);
    harness.hover_at(screen_point(rect, -0.2, -0.4));
    harness.drag_at(screen_point(rect, -0.2, -0.4));
    harness.hover_at(screen_point(rect, x, y));
    harness.drop_at(screen_point(rect, x, y));
    harness.run();

    // The light points along the sphere's normal where the pointer let go.
    let n = Vec3::new(x as f32, y as f32, (1.0 - x * x - y * y).sqrt() as f32);
    let l = harness.state().lab().light_direction();
    assert!((l - n).length() < 1e-3, "L = {l}, N = {n}");
    let (az, el) = harness.state().lab().light_az_el();
    let (az_n, el_n) = (y.atan2(x).to_degrees(), n.z.asin().to_degrees());
    assert!(
        (f64::from(az) - az_n).abs() < 0.1,
        "azimuth {az}, expected {az_n}"
    );
    assert!((el - el_n).abs() < 0.1, "elevation {el}, expected {el_n}");

    // The picture is that light's.
    let expected = Scene {
        lights: vec![Light::directional(l, Vec3::ONE).expect("unit direction")],
        ..Scene::default()
    };
    assert_eq!(harness.state().lab().scene(), &expected);
    assert_shows(&harness, &expected);
}

#[test]
fn dragging_off_the_sphere_puts_the_light_on_the_rim() {
    let mut harness = harness();
    let rect = picture_rect(&harness);
    // Press on the sphere, then drag beyond the picture's left edge.
    let start = screen_point(rect, 0.0, 0.0);
    let outside = pos2(rect.left() - 50.0, start.y);
    harness.hover_at(start);
    harness.drag_at(start);
    harness.hover_at(outside);
    harness.drop_at(outside);
    harness.run();

    let l = harness.state().lab().light_direction();
    assert!((l - Vec3::NEG_X).length() < 1e-3, "L = {l}");
    assert!(harness.state().lab().light_az_el().1.abs() < 0.1);
    let expected = Scene {
        lights: vec![Light::directional(l, Vec3::ONE).expect("unit direction")],
        ..Scene::default()
    };
    assert_shows(&harness, &expected);
}

#[test]
fn reset_brings_back_the_default_scene() {
    let mut harness = harness();
    harness
        .get_by_role_and_label(Role::Slider, "kd")
        .set_value_accesskit(0.1);
    harness.run();
    harness
        .get_by_role_and_label(Role::Button, "Reset to defaults")
        .click_accesskit();
    harness.run();
    assert_eq!(harness.state().lab().scene(), &Scene::default());
    assert_shows(&harness, &Scene::default());
}

#[test]
fn an_idle_window_neither_renders_nor_uploads() {
    let mut harness = harness();
    let revision = harness.state().lab().revision();
    // `run` returns once no repaint is asked for: an idle window settles.
    harness.run();
    for _ in 0..3 {
        harness.step();
        assert!(
            harness.output().textures_delta.set.is_empty(),
            "nothing is uploaded while nothing changes"
        );
    }
    assert_eq!(harness.state().lab().revision(), revision, "no re-render");
}

/// Asserts that the picture is drawn at exactly the size of the image the lab
/// rendered, in physical pixels, and answers that side.
#[track_caller]
fn assert_one_texel_per_pixel(harness: &Harness<'_, SphereView>) -> usize {
    let (w, h) = harness.state().lab().image_size();
    assert_eq!(w, h, "the picture is square");
    let (shown_w, shown_h, _) = harness.state().shown_rgba().expect("an image was uploaded");
    assert_eq!(
        (shown_w, shown_h),
        (w, h),
        "the texture is the latest render"
    );
    let rect = picture_rect(harness);
    let ppp = harness.ctx.pixels_per_point();
    // The widget's rect is rounded to 1/32 point for layout.
    for (what, points) in [("width", rect.width()), ("height", rect.height())] {
        let pixels = points * ppp;
        assert!(
            (pixels - w as f32).abs() < 0.1,
            "shown {what} {pixels} px, rendered {w} px (ppp {ppp})"
        );
    }
    w
}

#[test]
fn the_picture_is_rendered_at_its_size_on_screen() {
    for ppp in [1.0, 1.5, 2.0] {
        let mut harness = harness_at(WINDOW, ppp);
        let side = assert_one_texel_per_pixel(&harness);
        // The window is wider than tall: the picture fills the height but
        // for the panel's margins, and is centred in it.
        let rect = picture_rect(&harness);
        assert!(
            rect.top() > 0.0 && rect.top() < 32.0,
            "top {} at ppp {ppp}",
            rect.top()
        );
        assert!(
            (rect.top() - (WINDOW.y - rect.bottom())).abs() <= 1.0,
            "centred: {rect:?} at ppp {ppp}"
        );
        assert_shows(&harness, &Scene::default());

        // 100 points less height: the picture loses exactly 100 points of
        // side, in physical pixels, and is rendered again at that size.
        let revision = harness.state().lab().revision();
        harness.set_size(WINDOW - Vec2::splat(100.0));
        harness.run();
        let smaller = assert_one_texel_per_pixel(&harness);
        assert_eq!(
            smaller,
            side - (100.0 * ppp) as usize,
            "resized at ppp {ppp}"
        );
        assert!(harness.state().lab().revision() > revision, "re-rendered");
        assert_shows(&harness, &Scene::default());
    }
}

#[test]
fn the_painted_window_shows_the_picture_pixel_for_pixel() {
    for ppp in [1.0, 1.5] {
        let mut harness = harness_at(WINDOW, ppp);
        let side = assert_one_texel_per_pixel(&harness);
        let rect = picture_rect(&harness);
        let painted = harness.render().expect("wgpu renders the window");
        let film = render(&Scene::default(), &RenderSettings::new(side, side));
        let film_rgba = film.to_srgb8_rgba();
        // Every texel is one screen pixel: the painted picture is the film,
        // rim included, not a rescaled copy of it.
        let (x0, y0) = (
            (rect.left() * ppp).round() as u32,
            (rect.top() * ppp).round() as u32,
        );
        let mut worst = 0u8;
        let mut off = 0usize;
        for row in 0..side {
            for col in 0..side {
                let painted_px = painted.get_pixel(x0 + col as u32, y0 + row as u32).0;
                let k = 4 * (row * side + col);
                let diff = (0..3)
                    .map(|c| painted_px[c].abs_diff(film_rgba[k + c]))
                    .max()
                    .unwrap_or(0);
                worst = worst.max(diff);
                off += usize::from(diff > 0);
            }
        }
        assert!(
            worst <= 1,
            "painted pixels differ from the film by up to {worst} steps \
             ({off} of {} pixels differ) at ppp {ppp}",
            side * side
        );
    }
}

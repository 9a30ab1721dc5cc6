//! The front-end-agnostic state of the lab.
//!
//! [`SphereLab`] holds what the student has set (material, model, light) and
//! the picture that follows from it. It changes in one way only:
//! [`SphereLab::apply`] takes an [`Action`] and answers with an [`Outcome`].
//! Front ends (the eframe window, later the terminal) turn input into actions
//! and show [`SphereLab::image`]; nothing here knows about windows or widgets.

mod course;
pub mod identity;
mod launch;

pub use course::{
    Clock, CourseLab, EXPOSURE_RANGE, Feedback, LabAction, LabOutcome, LessonProgress,
    QuestionState, Recorder, SystemClock, Term, Terms, WithHistory, progress,
};
pub use launch::{Lab, LaunchOptions, Pending, RecorderFactory, StartError, Started, start};

use crate::render::{Film, RenderSettings, Renderer, Scene};
use crate::shade::{Light, Material, Model, az_el_to_dir, dir_to_az_el};
use glam::{DVec3, Vec3};
use std::ops::RangeInclusive;

/// The range the lab allows for ka, kd and ks. Values outside are clamped.
pub const COEFFICIENT_RANGE: RangeInclusive<f32> = 0.0..=1.0;

/// The range the lab allows for the shininess n (the renderer's limit).
pub const SHININESS_RANGE: RangeInclusive<f32> = 0.0..=crate::shade::MAX_SHININESS;

/// Light azimuth in degrees, about V from +x toward +y. Values outside are
/// wrapped into it.
pub const AZIMUTH_RANGE: RangeInclusive<f32> = -180.0..=180.0;

/// Light elevation in degrees from the image plane (90° = head-on, negative
/// = from behind the sphere). Values outside are clamped.
pub const ELEVATION_RANGE: RangeInclusive<f32> = -90.0..=90.0;

/// The side, in pixels, of the square image the lab renders by default
/// (until a front end says how large it shows the picture).
pub const DEFAULT_IMAGE_SIZE: usize = 384;

/// The smallest side, in pixels, [`Action::SetImageSide`] renders at: below
/// this the sphere is too coarse to learn from.
pub const MIN_IMAGE_SIDE: usize = 64;

/// The largest side, in pixels, [`Action::SetImageSide`] renders at: 2048²
/// is about 4 M pixels, still an interactive render, and larger than the
/// picture on any common screen at 1:1.
pub const MAX_IMAGE_SIDE: usize = 2048;

/// The sides [`Action::SetImageSide`] allows; others are clamped into it.
pub const IMAGE_SIDE_RANGE: RangeInclusive<usize> = MIN_IMAGE_SIDE..=MAX_IMAGE_SIDE;

/// One change a student can ask for. Every value is validated in
/// [`SphereLab::apply`]: non-finite numbers are refused, the rest clamped to
/// the ranges above.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// Ambient coefficient ka, in [`COEFFICIENT_RANGE`].
    SetKa(f32),
    /// Diffuse coefficient kd, in [`COEFFICIENT_RANGE`].
    SetKd(f32),
    /// Specular coefficient ks, in [`COEFFICIENT_RANGE`].
    SetKs(f32),
    /// Specular exponent n, in [`SHININESS_RANGE`].
    SetShininess(f32),
    /// The reflection model.
    SetModel(Model),
    /// The light direction as azimuth and elevation in degrees (see
    /// [`AZIMUTH_RANGE`], [`ELEVATION_RANGE`]).
    SetLightAzEl { az: f32, el: f32 },
    /// Point the light through an image-plane point (x, y), in the image's
    /// coordinates (x, y ∈ [−1.1, 1.1], y up; the sphere is the unit disk):
    /// the light direction becomes the sphere's normal there, L = N. A point
    /// outside the disk is first moved radially onto the rim (L in the image
    /// plane).
    DragLightTo { x: f64, y: f64 },
    /// Render a `side`×`side` image (the sphere is round, so the picture is
    /// square), clamped to [`IMAGE_SIDE_RANGE`]. A front end sends the size
    /// it shows the picture at, in physical pixels, so that one image pixel
    /// is one screen pixel. [`Outcome::Unchanged`], and so no render, when
    /// the image already has that size: it can be sent every frame.
    SetImageSide(usize),
    /// Back to the default material, model and light. The image size stays.
    ResetToDefaults,
}

/// What [`SphereLab::apply`] did.
#[must_use = "an Outcome says whether the action changed anything or was refused"]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// The state changed; the next [`SphereLab::image`] re-renders.
    Changed,
    /// The state already was what the action asked for (after clamping).
    Unchanged,
    /// The action was refused and nothing changed.
    Rejected(Rejection),
}

/// Why an action was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum Rejection {
    /// A number was NaN or infinite; `what` names the parameter.
    #[error("{what} must be a finite number")]
    NotFinite { what: &'static str },
}

/// Why a lab could not be built.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LabError {
    /// The render settings are invalid; the message says which part.
    #[error("invalid render settings: {0}")]
    Settings(String),
}

/// The pixels of the lab's current picture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SrgbImage<'a> {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// 8-bit sRGB RGBA, alpha 255, row-major from the top row:
    /// `width * height * 4` bytes, exactly [`Film::to_srgb8_rgba`] of the
    /// render of [`SphereLab::scene`].
    pub rgba: &'a [u8],
    /// Increases by one with every render, so a front end can tell whether
    /// the pixels it shows are still current.
    pub revision: u64,
}

/// The single light the lab's sphere is lit by, kept both as the direction
/// the renderer uses and as the azimuth and elevation the student sets.
#[derive(Debug, Clone, Copy, PartialEq)]
struct KeyLight {
    /// Unit vector toward the light: the scene's direction.
    direction: Vec3,
    color: Vec3,
    /// Degrees, as last set; kept rather than recomputed so that the azimuth
    /// survives passing through head-on, where the direction forgets it.
    az: f32,
    el: f32,
}

impl KeyLight {
    /// The first directional light of `scene`, or a white head-on light.
    fn of_scene(scene: &Scene) -> Self {
        let (direction, color) = scene
            .lights
            .iter()
            .find_map(|light| match *light {
                Light::Directional { direction, color } => Some((direction, color)),
                Light::Point { .. } | Light::Spot { .. } => None,
            })
            .unwrap_or((Vec3::Z, Vec3::ONE));
        let (az, el) = dir_to_az_el(direction);
        Self {
            direction,
            color,
            az,
            el,
        }
    }

    fn light(&self) -> Light {
        Light::Directional {
            direction: self.direction,
            color: self.color,
        }
    }
}

/// The lab sphere: its scene, how it is rendered, and the last picture.
///
/// Invariants: the scene has exactly one light, the directional key light;
/// the material is within the ranges above; `rgba` is the sRGB encoding of
/// `film`, which is the render of `scene` unless `dirty`.
#[derive(Debug)]
pub struct SphereLab {
    scene: Scene,
    light: KeyLight,
    settings: RenderSettings,
    renderer: Renderer,
    film: Film,
    rgba: Vec<u8>,
    revision: u64,
    dirty: bool,
}

impl Default for SphereLab {
    fn default() -> Self {
        Self::new()
    }
}

impl SphereLab {
    /// The default scene ([`Scene::default`]) at [`DEFAULT_IMAGE_SIZE`]², aa.
    #[must_use]
    pub fn new() -> Self {
        let settings = RenderSettings::new(DEFAULT_IMAGE_SIZE, DEFAULT_IMAGE_SIZE);
        Self::build(settings)
    }

    /// The default scene rendered with `settings`.
    pub fn with_settings(settings: RenderSettings) -> Result<Self, LabError> {
        settings.validate().map_err(LabError::Settings)?;
        Ok(Self::build(settings))
    }

    fn build(settings: RenderSettings) -> Self {
        let (scene, light) = Self::default_scene();
        Self {
            scene,
            light,
            settings,
            renderer: Renderer::new(),
            film: Film::new(settings.width, settings.height),
            rgba: Vec::new(),
            revision: 0,
            dirty: true,
        }
    }

    /// [`Scene::default`] reduced to its key light.
    fn default_scene() -> (Scene, KeyLight) {
        let mut scene = Scene::default();
        let light = KeyLight::of_scene(&scene);
        scene.lights = vec![light.light()];
        (scene, light)
    }

    /// The scene as it stands.
    #[must_use]
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// How the scene is rendered.
    #[must_use]
    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    /// The (width, height) in pixels of the next [`Self::image`].
    #[must_use]
    pub fn image_size(&self) -> (usize, usize) {
        (self.settings.width, self.settings.height)
    }

    /// The unit vector toward the key light.
    #[must_use]
    pub fn light_direction(&self) -> Vec3 {
        self.light.direction
    }

    /// The key light's azimuth and elevation in degrees, as last set.
    #[must_use]
    pub fn light_az_el(&self) -> (f32, f32) {
        (self.light.az, self.light.el)
    }

    /// Whether the next [`Self::image`] will render.
    #[must_use]
    pub fn is_dirty(&self) -> bool {
        self.dirty
    }

    /// The revision of the last render (0 before the first).
    #[must_use]
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// The current picture, rendering it first if anything changed since the
    /// last call (and only then).
    pub fn image(&mut self) -> SrgbImage<'_> {
        if self.dirty {
            let _stats = self
                .renderer
                .render_into(&self.scene, &self.settings, &mut self.film);
            self.rgba = self.film.to_srgb8_rgba();
            self.revision += 1;
            self.dirty = false;
        }
        SrgbImage {
            width: self.film.width(),
            height: self.film.height(),
            rgba: &self.rgba,
            revision: self.revision,
        }
    }

    /// The one way the state changes. Values are validated here: a
    /// non-finite number is refused, the rest are clamped to the lab's ranges.
    pub fn apply(&mut self, action: Action) -> Outcome {
        let outcome = match action {
            Action::SetKa(v) => self.set_coefficient("ka", v, |m| &mut m.ka),
            Action::SetKd(v) => self.set_coefficient("kd", v, |m| &mut m.kd),
            Action::SetKs(v) => self.set_coefficient("ks", v, |m| &mut m.ks),
            Action::SetShininess(n) => match clamp_finite("shininess", n, &SHININESS_RANGE) {
                Ok(n) => replace(&mut self.scene.material.shininess, n),
                Err(why) => Outcome::Rejected(why),
            },
            Action::SetModel(model) => replace(&mut self.scene.model, model),
            Action::SetLightAzEl { az, el } => self.set_light_az_el(az, el),
            Action::DragLightTo { x, y } => self.drag_light_to(x, y),
            Action::SetImageSide(side) => {
                let side = side.clamp(MIN_IMAGE_SIDE, MAX_IMAGE_SIDE);
                if self.image_size() == (side, side) {
                    Outcome::Unchanged
                } else {
                    self.settings.width = side;
                    self.settings.height = side;
                    Outcome::Changed
                }
            }
            Action::ResetToDefaults => {
                let (scene, light) = Self::default_scene();
                let before = (self.scene.clone(), self.light);
                self.scene = scene;
                self.light = light;
                if before == (self.scene.clone(), self.light) {
                    Outcome::Unchanged
                } else {
                    Outcome::Changed
                }
            }
        };
        if outcome == Outcome::Changed {
            self.dirty = true;
        }
        outcome
    }

    fn set_coefficient(
        &mut self,
        what: &'static str,
        v: f32,
        field: fn(&mut Material) -> &mut f32,
    ) -> Outcome {
        match clamp_finite(what, v, &COEFFICIENT_RANGE) {
            Ok(v) => replace(field(&mut self.scene.material), v),
            Err(why) => Outcome::Rejected(why),
        }
    }

    fn set_light_az_el(&mut self, az: f32, el: f32) -> Outcome {
        if !az.is_finite() {
            return Outcome::Rejected(Rejection::NotFinite { what: "azimuth" });
        }
        let el = match clamp_finite("elevation", el, &ELEVATION_RANGE) {
            Ok(el) => el,
            Err(why) => return Outcome::Rejected(why),
        };
        let az = if AZIMUTH_RANGE.contains(&az) {
            az
        } else {
            (az + 180.0).rem_euclid(360.0) - 180.0
        };
        self.set_light(KeyLight {
            direction: az_el_to_dir(az, el),
            az,
            el,
            ..self.light
        })
    }

    fn drag_light_to(&mut self, x: f64, y: f64) -> Outcome {
        if !(x.is_finite() && y.is_finite()) {
            return Outcome::Rejected(Rejection::NotFinite { what: "drag point" });
        }
        let Some(direction) = normal_under(x, y) else {
            return Outcome::Rejected(Rejection::NotFinite { what: "drag point" });
        };
        let (mut az, el) = dir_to_az_el(direction);
        if direction.x == 0.0 && direction.y == 0.0 {
            // Head-on: every azimuth is the same light; keep the student's.
            az = self.light.az;
        }
        self.set_light(KeyLight {
            direction,
            az,
            el,
            ..self.light
        })
    }

    fn set_light(&mut self, light: KeyLight) -> Outcome {
        if light == self.light {
            return Outcome::Unchanged;
        }
        self.light = light;
        self.scene.lights.clear();
        self.scene.lights.push(light.light());
        Outcome::Changed
    }
}

/// The unit normal of the lab sphere seen at image point (x, y): N = (x, y,
/// √(1 − x² − y²)) on the disk; off the disk the point is moved radially onto
/// the rim first, N = (x, y, 0)/r. `None` only for non-finite input.
#[must_use]
pub fn normal_under(x: f64, y: f64) -> Option<Vec3> {
    let r2 = x * x + y * y;
    let n = if r2 <= 1.0 {
        DVec3::new(x, y, (1.0 - r2).sqrt())
    } else {
        let r = r2.sqrt();
        DVec3::new(x / r, y / r, 0.0)
    };
    // Normalised in f64 so the f32 direction is unit to the last bit it can be.
    Some(n.try_normalize()?.as_vec3())
}

/// Where dragging at image-plane point (x, y) of `scene`'s view puts the
/// light, as (azimuth, elevation) in degrees: along the normal of the unit
/// sphere at the origin where the point's ray meets it, so the highlight
/// of a head-on view follows the pointer; off the sphere, along the rim
/// point nearest the ray (a grazing light). `None` for non-finite input.
#[must_use]
pub fn light_toward(scene: &Scene, x: f64, y: f64) -> Option<(f32, f32)> {
    if !(x.is_finite() && y.is_finite()) {
        return None;
    }
    let frame = scene.camera.frame(1.0);
    let ray = frame.ray(x, y);
    // |o + t·d|² = 1 with |d| = 1: t² + 2b·t + c = 0.
    let b = ray.origin.dot(ray.dir);
    let c = ray.origin.length_squared() - 1.0;
    let disc = b * b - c;
    let n = if disc >= 0.0 {
        ray.at(-b - disc.sqrt())
    } else {
        // The point of the ray nearest the centre, pushed out to the rim.
        ray.at(-b)
    };
    let n = n.try_normalize()?;
    Some(dir_to_az_el(n.as_vec3()))
}

/// How far one press of a light key (Shift+arrow in the window, Shift+arrow
/// or i j k m in the terminal) turns the light, degrees.
pub const LIGHT_KEY_STEP_DEG: f64 = 5.0;

/// The light of `scene` turned `right_deg` and `up_deg` degrees as seen in
/// the picture, as (azimuth, elevation) in degrees: about the camera's up
/// axis (left and right), then about its right axis (up and down), so that
/// "up" moves the highlight up the picture in any view and at any azimuth.
/// What the light keys of both front ends do. `None` without a light.
#[must_use]
pub fn turn_light(scene: &Scene, right_deg: f64, up_deg: f64) -> Option<(f32, f32)> {
    use crate::lesson::{ParamKind, params};
    /// `v` turned by `angle` radians about the unit axis `k` (Rodrigues).
    fn rotate(v: DVec3, k: DVec3, angle: f64) -> DVec3 {
        let (s, c) = angle.sin_cos();
        v * c + k.cross(v) * s + k * k.dot(v) * (1.0 - c)
    }
    let az = params::get(scene, ParamKind::LightAz)?;
    let el = params::get(scene, ParamKind::LightEl)?;
    let frame = scene.camera.frame(1.0);
    let mut d = az_el_to_dir(az, el).as_dvec3();
    d = rotate(d, frame.up, right_deg.to_radians());
    d = rotate(d, frame.right, -up_deg.to_radians());
    Some(dir_to_az_el(d.try_normalize()?.as_vec3()))
}

fn clamp_finite(what: &'static str, v: f32, range: &RangeInclusive<f32>) -> Result<f32, Rejection> {
    if v.is_finite() {
        Ok(v.clamp(*range.start(), *range.end()))
    } else {
        Err(Rejection::NotFinite { what })
    }
}

fn replace<T: PartialEq>(slot: &mut T, value: T) -> Outcome {
    if *slot == value {
        Outcome::Unchanged
    } else {
        *slot = value;
        Outcome::Changed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::render;

    /// A small lab, so the tests that render stay quick.
    fn small_lab() -> SphereLab {
        SphereLab::with_settings(RenderSettings::new(24, 24)).expect("valid settings")
    }

    /// The light keys turn the light as seen in the picture: from head-on,
    /// "right" by 90° puts it at the picture's right, "up" by 90° at its
    /// top, in the default view and in one from the side.
    #[test]
    fn turning_the_light_follows_the_picture() {
        for (view_az, view_el) in [(0.0, 90.0), (60.0, 20.0)] {
            let mut scene = Scene::default();
            scene.camera.view_az = view_az;
            scene.camera.view_el = view_el;
            let frame = scene.camera.frame(1.0);
            let (az, el) = dir_to_az_el(frame.back.as_vec3());
            crate::lesson::params::set(&mut scene, crate::lesson::ParamKind::LightEl, el);
            crate::lesson::params::set(&mut scene, crate::lesson::ParamKind::LightAz, az);
            for (right, up, want) in [(90.0, 0.0, frame.right), (0.0, 90.0, frame.up)] {
                let (az, el) = turn_light(&scene, right, up).expect("a light");
                let got = az_el_to_dir(az, el).as_dvec3();
                assert!(
                    (got - want).length() < 1e-4,
                    "view ({view_az}, {view_el}), turn ({right}, {up}): {got} against {want}"
                );
            }
            // Five degrees a press, whichever way.
            let (az, el) = turn_light(&scene, LIGHT_KEY_STEP_DEG, 0.0).expect("a light");
            let turned = az_el_to_dir(az, el)
                .as_dvec3()
                .dot(frame.back)
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees();
            assert!((turned - LIGHT_KEY_STEP_DEG).abs() < 1e-3, "{turned}");
        }
    }

    #[test]
    fn starts_as_the_default_scene() {
        let lab = SphereLab::new();
        assert_eq!(lab.scene(), &Scene::default());
        assert_eq!(lab.settings(), &RenderSettings::new(384, 384));
        assert!(lab.is_dirty());
        let (az, el) = lab.light_az_el();
        assert!(
            (az - 135.0).abs() < 1e-3 && (el - 45.0).abs() < 1e-3,
            "{az} {el}"
        );
    }

    #[test]
    fn setting_a_coefficient_changes_only_it() {
        let mut lab = small_lab();
        assert_eq!(lab.apply(Action::SetKs(0.25)), Outcome::Changed);
        let mut expected = Scene::default();
        expected.material.ks = 0.25;
        assert_eq!(lab.scene(), &expected);
        assert_eq!(lab.apply(Action::SetKs(0.25)), Outcome::Unchanged);
    }

    #[test]
    fn values_are_clamped_and_non_finite_ones_refused() {
        let mut lab = small_lab();
        assert_eq!(lab.apply(Action::SetKa(3.0)), Outcome::Changed);
        assert_eq!(lab.scene().material.ka, 1.0);
        assert_eq!(lab.apply(Action::SetKd(-1.0)), Outcome::Changed);
        assert_eq!(lab.scene().material.kd, 0.0);
        assert_eq!(lab.apply(Action::SetShininess(1e9)), Outcome::Changed);
        assert_eq!(lab.scene().material.shininess, 1e7);
        let before = lab.scene().clone();
        assert_eq!(
            lab.apply(Action::SetKs(f32::NAN)),
            Outcome::Rejected(Rejection::NotFinite { what: "ks" })
        );
        assert_eq!(
            lab.apply(Action::SetLightAzEl {
                az: f32::INFINITY,
                el: 0.0
            }),
            Outcome::Rejected(Rejection::NotFinite { what: "azimuth" })
        );
        assert_eq!(
            lab.apply(Action::DragLightTo {
                x: f64::NAN,
                y: 0.0
            }),
            Outcome::Rejected(Rejection::NotFinite { what: "drag point" })
        );
        assert_eq!(lab.scene(), &before);
        lab.scene()
            .validate()
            .expect("the lab keeps the scene valid");
    }

    #[test]
    fn azimuth_wraps_and_elevation_clamps() {
        let mut lab = small_lab();
        let _ = lab.apply(Action::SetLightAzEl {
            az: 270.0,
            el: 120.0,
        });
        assert_eq!(lab.light_az_el(), (-90.0, 90.0));
        let _ = lab.apply(Action::SetLightAzEl {
            az: 180.0,
            el: -30.0,
        });
        assert_eq!(lab.light_az_el(), (180.0, -30.0), "the range's end is kept");
        assert_eq!(lab.light_direction(), az_el_to_dir(180.0, -30.0));
        assert_eq!(
            lab.scene().lights,
            vec![Light::from_az_el(180.0, -30.0, Vec3::ONE)]
        );
    }

    #[test]
    fn dragging_points_the_light_along_the_normal() {
        let mut lab = small_lab();
        assert_eq!(
            lab.apply(Action::DragLightTo { x: 0.6, y: 0.0 }),
            Outcome::Changed
        );
        assert!((lab.light_direction() - Vec3::new(0.6, 0.0, 0.8)).length() < 1e-6);
        let (az, el) = lab.light_az_el();
        assert!(az.abs() < 1e-4 && (el - 53.130_1).abs() < 1e-3, "{az} {el}");

        // Off the disk: onto the rim, L in the image plane.
        let _ = lab.apply(Action::DragLightTo { x: 0.0, y: -1.05 });
        assert_eq!(lab.light_direction(), Vec3::new(0.0, -1.0, 0.0));
        assert_eq!(lab.light_az_el(), (-90.0, 0.0));

        // Head-on keeps the azimuth the student had.
        let _ = lab.apply(Action::SetLightAzEl { az: 40.0, el: 10.0 });
        let _ = lab.apply(Action::DragLightTo { x: 0.0, y: 0.0 });
        assert_eq!(lab.light_direction(), Vec3::Z);
        assert_eq!(lab.light_az_el(), (40.0, 90.0));
    }

    #[test]
    fn renders_only_when_something_changed() {
        let mut lab = small_lab();
        let first = lab.image().revision;
        assert_eq!(first, 1);
        assert_eq!(lab.image().revision, first, "nothing changed, no render");
        assert_eq!(
            lab.apply(Action::SetModel(Model::BlinnPhong)),
            Outcome::Unchanged
        );
        assert!(!lab.is_dirty());
        assert_eq!(lab.apply(Action::SetModel(Model::Phong)), Outcome::Changed);
        assert!(lab.is_dirty());
        assert_eq!(lab.image().revision, first + 1);
    }

    #[test]
    fn the_image_is_the_render_of_the_scene() {
        let mut lab = small_lab();
        let _ = lab.apply(Action::SetShininess(5.0));
        let _ = lab.apply(Action::DragLightTo { x: -0.3, y: 0.4 });
        let expected = render(&lab.scene().clone(), lab.settings()).to_srgb8_rgba();
        let image = lab.image();
        assert_eq!((image.width, image.height), (24, 24));
        assert_eq!(image.rgba, expected.as_slice());
    }

    #[test]
    fn reset_restores_the_defaults_but_keeps_the_size() {
        let mut lab = small_lab();
        let _ = lab.apply(Action::SetKa(0.9));
        let _ = lab.apply(Action::SetModel(Model::Lambert));
        let _ = lab.apply(Action::DragLightTo { x: 0.1, y: 0.2 });
        assert_eq!(lab.apply(Action::ResetToDefaults), Outcome::Changed);
        assert_eq!(lab.scene(), &Scene::default());
        assert_eq!(lab.settings().width, 24);
        assert_eq!(lab.apply(Action::ResetToDefaults), Outcome::Unchanged);
    }

    #[test]
    fn the_image_side_is_clamped() {
        let mut lab = small_lab();
        for (asked, got) in [
            (0, MIN_IMAGE_SIDE),
            (MIN_IMAGE_SIDE - 1, MIN_IMAGE_SIDE),
            (MIN_IMAGE_SIDE, MIN_IMAGE_SIDE),
            (683, 683),
            (MAX_IMAGE_SIDE, MAX_IMAGE_SIDE),
            (MAX_IMAGE_SIDE + 1, MAX_IMAGE_SIDE),
            (usize::MAX, MAX_IMAGE_SIDE),
        ] {
            let _ = lab.apply(Action::SetImageSide(asked));
            assert_eq!(lab.image_size(), (got, got), "asked for {asked}");
        }
    }

    #[test]
    fn the_same_image_side_does_not_render_again() {
        let mut lab = small_lab();
        assert_eq!(
            lab.apply(Action::SetImageSide(MIN_IMAGE_SIDE)),
            Outcome::Changed
        );
        let revision = lab.image().revision;
        assert_eq!(
            lab.apply(Action::SetImageSide(MIN_IMAGE_SIDE)),
            Outcome::Unchanged
        );
        // Clamped onto the size it already has: also unchanged.
        assert_eq!(lab.apply(Action::SetImageSide(1)), Outcome::Unchanged);
        assert!(!lab.is_dirty());
        assert_eq!(lab.image().revision, revision, "no re-render");
    }

    #[test]
    fn the_next_image_has_the_new_side() {
        let settings = RenderSettings::new(24, 24).with_pixel(crate::render::PixelMode::Centre);
        let mut lab = SphereLab::with_settings(settings).expect("valid settings");
        let _ = lab.apply(Action::SetKs(0.6));
        let first = lab.image().revision;
        assert_eq!(lab.apply(Action::SetImageSide(100)), Outcome::Changed);
        assert!(lab.is_dirty());
        // Only the size changed: the pixel mode and tolerance stay.
        assert_eq!(
            lab.settings(),
            &RenderSettings {
                width: 100,
                height: 100,
                ..settings
            }
        );
        let expected = render(&lab.scene().clone(), lab.settings()).to_srgb8_rgba();
        let image = lab.image();
        assert_eq!(image.revision, first + 1);
        assert_eq!((image.width, image.height), (100, 100));
        assert_eq!(image.rgba, expected.as_slice());
    }

    #[test]
    fn bad_settings_are_refused() {
        let err = SphereLab::with_settings(RenderSettings::new(0, 10)).expect_err("zero width");
        assert!(err.to_string().contains("width"), "{err}");
    }
}

//! The lab sphere with its controls: sliders and a model switch on the left,
//! the picture on the right. Input becomes [`Action`]s; the picture is the
//! lab's own pixels, rendered at the size they are shown in physical pixels
//! and uploaded to a texture only when they changed.

use crate::app::{
    AZIMUTH_RANGE, Action, COEFFICIENT_RANGE, ELEVATION_RANGE, Outcome, Rejection, SHININESS_RANGE,
    SphereLab,
};
use crate::render::view::image_point;
use crate::shade::Model;
use egui::emath::GuiRounding as _;
use egui::{
    Color32, ColorImage, CursorIcon, Rect, Role, Sense, Slider, TextureHandle, TextureOptions,
    Vec2, WidgetInfo, pos2,
};
use std::ops::RangeInclusive;
use std::sync::Arc;

/// The accessible name of the picture (also its alt text).
pub const SPHERE_IMAGE_LABEL: &str = "Lab sphere (drag to move the light)";

/// The width of the slider names' column, in points: the same in every
/// grid, so that all sliders line up.
const LABEL_WIDTH: f32 = 64.0;

/// The width of the controls panel, in points.
const CONTROLS_WIDTH: f32 = 300.0;

/// The picture is drawn at one texel per screen pixel, so no filtering is
/// wanted; nearest also keeps it exact should the corner land a hair off a
/// pixel boundary.
const TEXTURE_OPTIONS: TextureOptions = TextureOptions::NEAREST;

/// The picture as last uploaded: the texture and the pixels in it.
struct Shown {
    texture: TextureHandle,
    image: Arc<ColorImage>,
    /// The lab revision these pixels are.
    revision: u64,
}

/// The eframe view of a [`SphereLab`]: owns the state and the texture
/// handle, and nothing else.
pub struct SphereView {
    lab: SphereLab,
    shown: Option<Shown>,
    /// The last action the lab refused, shown until the next accepted one.
    refused: Option<Rejection>,
}

impl SphereView {
    /// A view over `lab`.
    #[must_use]
    pub fn new(lab: SphereLab) -> Self {
        Self {
            lab,
            shown: None,
            refused: None,
        }
    }

    /// The state being shown.
    #[must_use]
    pub fn lab(&self) -> &SphereLab {
        &self.lab
    }

    /// The RGBA pixels last uploaded to the texture, as (width, height,
    /// bytes); `None` before the first frame.
    #[must_use]
    pub fn shown_rgba(&self) -> Option<(usize, usize, &[u8])> {
        let shown = self.shown.as_ref()?;
        let [w, h] = shown.image.size;
        Some((w, h, shown.image.as_raw()))
    }

    /// The lab revision of the pixels on screen; `None` before the first frame.
    #[must_use]
    pub fn shown_revision(&self) -> Option<u64> {
        self.shown.as_ref().map(|s| s.revision)
    }

    /// Draws one frame of the view into `ui` (a whole window's worth).
    pub fn show(&mut self, ui: &mut egui::Ui) {
        let mut actions = Vec::new();
        egui::Panel::left("lab controls")
            .resizable(false)
            .exact_size(CONTROLS_WIDTH)
            .show(ui, |ui| {
                controls_ui(ui, &self.lab, self.refused, &mut actions)
            });
        self.apply_all(&mut actions);

        egui::CentralPanel::default().show(ui, |ui| self.sphere_ui(ui, &mut actions));
        self.apply_all(&mut actions);
        // A drag changed the light: upload now, and this frame still shows
        // it, because texture updates are applied before the frame is painted.
        self.sync_texture(ui.ctx());
    }

    /// The picture, as large as fits, centred, at one texel per screen
    /// pixel; a press or drag on it points the light through the image point
    /// under the pointer.
    fn sphere_ui(&mut self, ui: &mut egui::Ui, actions: &mut Vec<Action>) {
        let ppp = ui.ctx().pixels_per_point();
        let area = ui.available_rect_before_wrap();
        // The largest square that fits, in whole physical pixels. The lab
        // clamps it and re-renders only if it differs from the last one, so
        // this is free in an idle window. (`as` saturates: a negative or NaN
        // size becomes 0, which is clamped up.)
        let fits = (area.width().min(area.height()) * ppp).floor() as usize;
        // Never refused, so the student's "not applied" note stays.
        let _ = self.lab.apply(Action::SetImageSide(fits));
        // Rendered and uploaded now, so this frame shows the new size.
        self.sync_texture(ui.ctx());
        let Some(shown) = &self.shown else {
            return;
        };

        // Exactly the image's pixels, with the corner on a pixel boundary.
        let [w, h] = shown.image.size;
        let size = Vec2::new(w as f32, h as f32) / ppp;
        let min = (area.center() - size / 2.0).round_to_pixels(ppp);
        let rect = Rect::from_min_size(min, size);
        let response = ui
            .allocate_rect(rect, Sense::click_and_drag())
            .on_hover_cursor(CursorIcon::Crosshair);
        response.widget_info(|| WidgetInfo::labeled(Role::Image, true, SPHERE_IMAGE_LABEL));
        let whole = Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0));
        ui.painter()
            .image(shown.texture.id(), rect, whole, Color32::WHITE);

        if let Some(pos) = response.interact_pointer_pos() {
            // Pointer → pixel space of the image (columns and rows as floats,
            // (0, 0) the top-left corner) → the image plane; through the
            // rect drawn into, not the (layout-rounded) response rect.
            let col = f64::from((pos.x - rect.left()) / rect.width()) * w as f64;
            let row = f64::from((pos.y - rect.top()) / rect.height()) * h as f64;
            let (x, y) = image_point(col, row, w, h);
            actions.push(Action::DragLightTo { x, y });
        }
    }

    fn apply_all(&mut self, actions: &mut Vec<Action>) {
        for action in actions.drain(..) {
            match self.lab.apply(action) {
                Outcome::Changed | Outcome::Unchanged => self.refused = None,
                Outcome::Rejected(why) => self.refused = Some(why),
            }
        }
    }

    /// Renders if the lab changed (the lab decides) and uploads the pixels
    /// when they are not the ones already in the texture.
    fn sync_texture(&mut self, ctx: &egui::Context) {
        let image = self.lab.image();
        if self
            .shown
            .as_ref()
            .is_some_and(|s| s.revision == image.revision)
        {
            return;
        }
        let pixels = Arc::new(ColorImage::from_rgba_unmultiplied(
            [image.width, image.height],
            image.rgba,
        ));
        let revision = image.revision;
        match &mut self.shown {
            Some(shown) => {
                shown.texture.set(Arc::clone(&pixels), TEXTURE_OPTIONS);
                shown.image = pixels;
                shown.revision = revision;
            }
            None => {
                let texture = ctx.load_texture("lab sphere", Arc::clone(&pixels), TEXTURE_OPTIONS);
                self.shown = Some(Shown {
                    texture,
                    image: pixels,
                    revision,
                });
            }
        }
    }
}

/// How the lecture writes each model's name.
fn model_label(model: Model) -> &'static str {
    match model {
        Model::Lambert => "Lambert",
        Model::Phong => "Phong",
        Model::BlinnPhong => "Blinn-Phong",
    }
}

fn controls_ui(
    ui: &mut egui::Ui,
    lab: &SphereLab,
    refused: Option<Rejection>,
    actions: &mut Vec<Action>,
) {
    let scene = lab.scene();
    let material = &scene.material;
    let specular = scene.model.has_specular();
    ui.spacing_mut().slider_width = 125.0;
    ui.add_space(6.0);

    ui.heading("Reflection model");
    ui.horizontal(|ui| {
        for model in Model::ALL {
            if ui.radio(scene.model == model, model_label(model)).clicked() {
                actions.push(Action::SetModel(model));
            }
        }
    });
    ui.add_space(12.0);

    ui.heading("Material");
    egui::Grid::new("material")
        .num_columns(2)
        .spacing([12.0, 6.0])
        .min_col_width(LABEL_WIDTH)
        .show(ui, |ui| {
            let coefficients = [
                (
                    "ka",
                    material.ka,
                    "Ambient reflection coefficient",
                    true,
                    Action::SetKa as fn(f32) -> Action,
                ),
                (
                    "kd",
                    material.kd,
                    "Diffuse reflection coefficient",
                    true,
                    Action::SetKd,
                ),
                (
                    "ks",
                    material.ks,
                    "Specular reflection coefficient",
                    specular,
                    Action::SetKs,
                ),
            ];
            for (label, value, hint, enabled, action) in coefficients {
                let row = SliderRow {
                    label,
                    hint,
                    enabled,
                };
                if let Some(v) = row.show(ui, value, COEFFICIENT_RANGE, |s| s.max_decimals(3)) {
                    actions.push(action(v));
                }
            }
            let row = SliderRow {
                label: "shininess",
                hint: "Specular exponent n: larger is a smaller, sharper highlight",
                enabled: specular,
            };
            let shininess = row.show(ui, material.shininess, SHININESS_RANGE, |s| {
                s.logarithmic(true).smallest_positive(0.1).max_decimals(2)
            });
            if let Some(n) = shininess {
                actions.push(Action::SetShininess(n));
            }
        });
    ui.add_space(12.0);

    ui.heading("Light");
    let (az, el) = lab.light_az_el();
    let (new_az, new_el) = egui::Grid::new("light")
        .num_columns(2)
        .spacing([12.0, 6.0])
        .min_col_width(LABEL_WIDTH)
        .show(ui, |ui| {
            let azimuth = SliderRow {
                label: "azimuth",
                hint: "Angle about the view direction, from +x toward +y",
                enabled: true,
            };
            let new_az = azimuth.show(ui, az, AZIMUTH_RANGE, degrees);
            let elevation = SliderRow {
                label: "elevation",
                hint: "Angle from the image plane: 90° is head-on, below 0° from behind",
                enabled: true,
            };
            let new_el = elevation.show(ui, el, ELEVATION_RANGE, degrees);
            (new_az, new_el)
        })
        .inner;
    if new_az.is_some() || new_el.is_some() {
        actions.push(Action::SetLightAzEl {
            az: new_az.unwrap_or(az),
            el: new_el.unwrap_or(el),
        });
    }
    ui.add_space(4.0);
    ui.label("Or drag on the sphere: the light turns to the normal under the pointer, L = N.");
    ui.add_space(12.0);

    if ui.button("Reset to defaults").clicked() {
        actions.push(Action::ResetToDefaults);
    }
    if let Some(why) = refused {
        ui.add_space(6.0);
        ui.colored_label(ui.visuals().warn_fg_color, format!("Not applied: {why}"));
    }
}

/// An angle slider's number box: degrees, to a tenth.
fn degrees(slider: Slider<'_>) -> Slider<'_> {
    slider.suffix("°").max_decimals(1)
}

/// One grid row: a name, then a slider over a copy of the value, named by
/// that label for screen readers (and the tests).
struct SliderRow {
    label: &'static str,
    hint: &'static str,
    enabled: bool,
}

impl SliderRow {
    /// Draws the row and ends it; the new value if the student moved it.
    fn show(
        self,
        ui: &mut egui::Ui,
        mut value: f32,
        range: RangeInclusive<f32>,
        configure: impl FnOnce(Slider<'_>) -> Slider<'_>,
    ) -> Option<f32> {
        let Self {
            label,
            hint,
            enabled,
        } = self;
        let name = ui.label(label).on_hover_text(hint);
        let response = ui
            .add_enabled(enabled, configure(Slider::new(&mut value, range)))
            .labelled_by(name.id)
            .on_hover_text(hint)
            .on_disabled_hover_text("Lambert has no specular term");
        ui.end_row();
        response.changed().then_some(value)
    }
}

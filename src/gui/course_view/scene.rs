//! A scene step: the live picture, the light dragged on it, the pixel
//! inspector's arrows and equation, the step's sliders and switches, the
//! exposure, the diagram beside the picture and the image's export.
//!
//! Everything it draws comes from the lab's state ([`Lab::shown_scene`],
//! [`Lab::exposure`], [`Lab::terms`]) or from the core's functions over it
//! ([`inspect`](crate::render::inspect::inspect), [`light_toward`],
//! [`lesson::beside_figure`], [`export`]); input becomes [`LabAction`]s.

use super::{CONTROLS_WIDTH, Lab, MIN_PICTURE, Pictures, Source, paragraph, params_ui};
use crate::app::{EXPOSURE_RANGE, LabAction, Term, light_toward};
use crate::lesson::{self, Control, Overlay, Param, ParamKind};
use crate::render::export::{self, PngOptions};
use crate::render::inspect::Inspector;
use crate::render::mesh::Shading;
use crate::render::slides::DiagramKind;
use crate::render::{RenderSettings, Scene};
use crate::shade::Model;
use egui::{Color32, Pos2, Rect, RichText, Sense, Slider, Stroke, Vec2, pos2};
use std::path::PathBuf;

/// The slot of the diagram drawn beside a scene (not a panel's letter).
pub(super) const BESIDE_SLOT: char = '+';

/// The accessible name of the live scene's picture.
pub const SCENE_IMAGE_LABEL: &str = "Scene";

/// The accessible name of the exposure slider.
pub const EXPOSURE_LABEL: &str = "exposure";

/// The accessible name of the inspector's copy button.
pub const COPY_EQUATION_LABEL: &str = "Copy the equation";

/// How far Shift+arrows turn the light per press, degrees (as seen in the
/// picture; the terminal's keys turn it as far).
pub const KEY_LIGHT_STEP: f64 = crate::app::LIGHT_KEY_STEP_DEG;

/// The arrows' colours: N, L, V, R, H as on the slides' overlays.
fn arrow_colour(label: char) -> Color32 {
    match label {
        'N' => Color32::from_rgb(242, 242, 242),
        'L' => Color32::from_rgb(255, 191, 26),
        'V' => Color32::from_rgb(89, 179, 255),
        'R' => Color32::from_rgb(255, 89, 89),
        _ => Color32::from_rgb(102, 230, 115),
    }
}

/// What a scene step shows, borrowed from the lesson and the lab.
pub(super) struct SceneStep<'a> {
    pub caption: &'a str,
    pub params: &'a [Param],
    pub hidden: &'a [ParamKind],
    pub overlays: &'a [Overlay],
    pub controls: &'a [Control],
    pub beside: Option<DiagramKind>,
    /// The student's scene: what the sliders show.
    pub scene: &'a Scene,
    /// What is rendered: `scene` less the terms switched off.
    pub shown: Scene,
}

/// What the window keeps for the scene step beside the lab's state.
#[derive(Default)]
pub(super) struct SceneUi {
    /// The step these belong to.
    position: Option<(usize, usize)>,
    /// The inspected point (view coordinates), pinned by a click or by the
    /// lesson's overlay; else the pointer's while it hovers.
    pinned: Option<(f64, f64)>,
    /// The light is being dragged.
    dragging: bool,
    inspector: Inspector,
    export: ExportForm,
}

/// The export form's fields.
struct ExportForm {
    path: String,
    sixteen: bool,
    transparent: bool,
    side: usize,
    message: Option<Result<String, String>>,
}

impl Default for ExportForm {
    fn default() -> Self {
        Self {
            path: String::new(),
            sixteen: false,
            transparent: true,
            side: 1024,
            message: None,
        }
    }
}

impl SceneUi {
    /// Whether the light is being dragged (the picture is a preview).
    pub(super) fn dragging(&self) -> bool {
        self.dragging
    }

    /// The picture and the controls, beside each other when that leaves
    /// the picture larger, else one under the other.
    pub(super) fn show(
        &mut self,
        ui: &mut egui::Ui,
        lab: &Lab,
        step: &SceneStep<'_>,
        pictures: &mut Pictures,
        area: Vec2,
        actions: &mut Vec<LabAction>,
    ) {
        let position = lab.position();
        if self.position != Some(position) {
            self.position = Some(position);
            self.pinned = step
                .overlays
                .first()
                .map(|Overlay::Vectors { x, y }| (f64::from(*x), f64::from(*y)));
            self.dragging = false;
            let l = lab.current_lesson();
            self.export.path = format!("{}-step{}.png", l.id, position.1);
            self.export.message = None;
        }
        let rows = step.params.len() + step.controls.len() + 1;
        let below = area.x.min(area.y - 110.0 - 30.0 * rows as f32);
        let beside = (area.x - CONTROLS_WIDTH).min(area.y - 50.0);
        if beside > below {
            ui.horizontal_top(|ui| {
                self.picture(ui, lab, step, pictures, beside.max(MIN_PICTURE), actions);
                ui.vertical(|ui| {
                    ui.set_width(CONTROLS_WIDTH - 16.0);
                    self.controls(ui, lab, step, pictures, actions);
                });
            });
        } else {
            self.picture(ui, lab, step, pictures, below.max(MIN_PICTURE), actions);
            self.controls(ui, lab, step, pictures, actions);
        }
    }

    /// The live picture: dragging moves the light, hovering or clicking
    /// inspects a point.
    fn picture(
        &mut self,
        ui: &mut egui::Ui,
        lab: &Lab,
        step: &SceneStep<'_>,
        pictures: &mut Pictures,
        side: f32,
        actions: &mut Vec<LabAction>,
    ) {
        pictures.preview = self.dragging;
        let source = Source::Scene(&step.shown, lab.exposure());
        let Some(response) = pictures.show(
            ui,
            None,
            source,
            side,
            SCENE_IMAGE_LABEL,
            Sense::click_and_drag(),
        ) else {
            return;
        };
        let rect = response.rect;
        let extent = f64::from(step.shown.camera.extent);
        let to_view = |p: Pos2| view_point(rect, p, extent);
        if lab.light_movable() && response.dragged() {
            if let Some((x, y)) = response.interact_pointer_pos().map(to_view)
                && let Some((az, el)) = light_toward(step.scene, x, y)
            {
                actions.push(LabAction::SetLight { az, el });
            }
            self.dragging = true;
        } else if self.dragging {
            // The drag ended: the full-size picture in the next frame.
            self.dragging = false;
            ui.ctx().request_repaint();
        }
        if response.clicked()
            && let Some(p) = response.interact_pointer_pos()
        {
            self.pinned = Some(to_view(p));
        }
        let hover = response.hover_pos().map(to_view);
        if let Some((x, y)) = self.pinned.or(hover) {
            self.arrows(ui, rect, &step.shown, x, y);
        }
    }

    /// N, V and the first light's L, R and H at image point (x, y).
    fn arrows(&mut self, ui: &egui::Ui, rect: Rect, scene: &Scene, x: f64, y: f64) {
        let Some(found) = self.inspector.inspect(scene, x, y) else {
            return;
        };
        let extent = found.extent;
        let to_screen = |(vx, vy): (f64, f64)| {
            pos2(
                rect.min.x + ((vx + extent) / (2.0 * extent)) as f32 * rect.width(),
                rect.min.y + ((extent - vy) / (2.0 * extent)) as f32 * rect.height(),
            )
        };
        let painter = ui.painter_at(rect);
        let origin = to_screen(found.at);
        let width = (rect.width() / 256.0).clamp(1.5, 3.0);
        for a in found
            .arrows
            .iter()
            .filter(|a| a.light.is_none_or(|l| l == 0))
        {
            let Some(tip) = a.tip.map(to_screen) else {
                continue;
            };
            let colour = arrow_colour(a.label);
            let shadow = Stroke::new(width + 2.0, Color32::from_black_alpha(150));
            painter.arrow(origin, tip - origin, shadow);
            painter.arrow(origin, tip - origin, Stroke::new(width, colour));
            let away = (tip - origin).normalized() * 9.0;
            painter.text(
                tip + away,
                egui::Align2::CENTER_CENTER,
                a.label,
                egui::FontId::proportional(15.0),
                colour,
            );
        }
        painter.circle_filled(origin, width + 1.5, Color32::WHITE);
    }

    fn controls(
        &mut self,
        ui: &mut egui::Ui,
        lab: &Lab,
        step: &SceneStep<'_>,
        pictures: &mut Pictures,
        actions: &mut Vec<LabAction>,
    ) {
        if !step.caption.is_empty() {
            paragraph(ui, step.caption);
        }
        if let Some(kind) = step.beside {
            ui.add_space(6.0);
            let figure = lesson::beside_figure(kind, &step.shown);
            let side = ui.available_width().min(300.0);
            pictures.show(
                ui,
                Some(BESIDE_SLOT),
                Source::Figure(&figure),
                side,
                "Diagram beside the scene",
                Sense::hover(),
            );
        }
        ui.add_space(8.0);
        // The exposure is the grid's last row, so its slider lines up
        // with the step's.
        let exposure_row = |ui: &mut egui::Ui, actions: &mut Vec<LabAction>| {
            let mut e = lab.exposure();
            let name = ui.label(EXPOSURE_LABEL);
            let slider = Slider::new(&mut e, EXPOSURE_RANGE)
                .logarithmic(true)
                .suffix("×")
                .max_decimals(3);
            if ui
                .add(slider)
                .labelled_by(name.id)
                .on_hover_text("The radiance is multiplied by this, then clamped to [0, 1]: at 1 the image is not tone-mapped.")
                .changed()
            {
                actions.push(LabAction::SetExposure(e));
            }
            ui.end_row();
        };
        params_ui(
            ui,
            step.params,
            step.hidden,
            step.scene,
            actions,
            exposure_row,
        );
        for &c in step.controls {
            ui.add_space(4.0);
            switches_ui(ui, lab, c, step.scene, actions);
        }
        ui.add_space(4.0);
        if lab.light_movable() {
            ui.label(
                RichText::new("Drag on the picture to move the light (or Shift+arrow keys).")
                    .weak(),
            );
        }
        ui.label(RichText::new("Hover to inspect a point; click to pin it.").weak());
        ui.add_space(6.0);
        if ui.button("Reset to the lesson's values").clicked() {
            actions.push(LabAction::ResetScene);
        }
        ui.add_space(6.0);
        self.inspector_ui(ui, &step.shown);
        ui.add_space(6.0);
        self.export_ui(ui, &step.shown, lab.exposure(), pictures);
    }

    /// The equation at the inspected point, with its numbers.
    fn inspector_ui(&mut self, ui: &mut egui::Ui, scene: &Scene) {
        let Some((x, y)) = self.pinned else {
            return;
        };
        let Some(found) = self.inspector.inspect(scene, x, y) else {
            ui.label(RichText::new("The pinned point sees no surface.").weak());
            return;
        };
        egui::Frame::group(ui.style()).show(ui, |ui| {
            ui.set_width(ui.available_width());
            ui.horizontal(|ui| {
                ui.label(RichText::new("At the pinned point").strong());
                if ui
                    .button("Copy")
                    .on_hover_text(COPY_EQUATION_LABEL)
                    .clicked()
                {
                    ui.ctx().copy_text(found.text());
                }
                if ui.button("Unpin").clicked() {
                    self.pinned = None;
                }
            });
            let n = found.n;
            ui.label(
                RichText::new(format!("N = ({:.2}, {:.2}, {:.2})", n.x, n.y, n.z)).monospace(),
            );
            for line in found.equations() {
                ui.add(egui::Label::new(RichText::new(line).monospace()).wrap());
            }
        });
    }

    /// Saves the scene as a PNG for slides.
    fn export_ui(
        &mut self,
        ui: &mut egui::Ui,
        scene: &Scene,
        exposure: f32,
        pictures: &mut Pictures,
    ) {
        let form = &mut self.export;
        egui::CollapsingHeader::new("Export image").show(ui, |ui| {
            ui.horizontal(|ui| {
                let name = ui.label("File");
                ui.add(egui::TextEdit::singleline(&mut form.path).desired_width(200.0))
                    .labelled_by(name.id);
            });
            ui.horizontal(|ui| {
                let name = ui.label("Size (pixels)");
                ui.add(egui::DragValue::new(&mut form.side).range(16..=crate::render::MAX_SIZE))
                    .labelled_by(name.id);
            });
            ui.checkbox(&mut form.sixteen, "16 bits per channel");
            ui.checkbox(&mut form.transparent, "Transparent background");
            if ui.button("Save PNG").clicked() {
                let options = PngOptions {
                    bits: if form.sixteen { 16 } else { 8 },
                    transparent: form.transparent,
                    exposure,
                };
                let path = PathBuf::from(form.path.trim());
                form.message = Some(if form.path.trim().is_empty() {
                    Err("File: expected a file name ending in .png".into())
                } else if !path
                    .extension()
                    .is_some_and(|e| e.eq_ignore_ascii_case("png"))
                {
                    Err(format!(
                        "File: expected a name ending in .png, got '{}'",
                        path.display()
                    ))
                } else {
                    let settings = RenderSettings::new(form.side, form.side);
                    export::export_png(scene, &settings, &mut pictures.renderer, &options, &path)
                        .map(|()| format!("Saved {}", path.display()))
                });
            }
            match &form.message {
                Some(Ok(m)) => {
                    ui.label(m.as_str());
                }
                Some(Err(m)) => {
                    ui.colored_label(ui.visuals().error_fg_color, m.as_str());
                }
                None => {}
            }
        });
    }
}

/// The step's switches for one control.
fn switches_ui(
    ui: &mut egui::Ui,
    lab: &Lab,
    control: Control,
    scene: &Scene,
    actions: &mut Vec<LabAction>,
) {
    match control {
        Control::Terms => {
            let terms = lab.terms();
            ui.horizontal(|ui| {
                ui.label("terms");
                for t in Term::ALL {
                    let mut on = terms.get(t);
                    if ui.checkbox(&mut on, t.name()).changed() {
                        actions.push(LabAction::SetTerm(t, on));
                    }
                }
            });
        }
        Control::Model => {
            ui.horizontal(|ui| {
                ui.label("model");
                for (m, name) in [
                    (Model::Lambert, "Lambert"),
                    (Model::Phong, "Phong"),
                    (Model::BlinnPhong, "Blinn-Phong"),
                ] {
                    if ui.radio(scene.model == m, name).clicked() {
                        actions.push(LabAction::SetModel(m));
                    }
                }
            });
        }
        Control::Shading => {
            let Some(mesh) = &scene.object.mesh else {
                return;
            };
            ui.horizontal(|ui| {
                ui.label("shading");
                for (s, name) in [
                    (Shading::Flat, "flat"),
                    (Shading::Gouraud, "Gouraud"),
                    (Shading::Phong, "Phong shading"),
                ] {
                    if ui.radio(mesh.shading == s, name).clicked() {
                        actions.push(LabAction::SetShading(s));
                    }
                }
            });
        }
    }
}

/// The view coordinates (each in [−extent, extent], y up) of screen point
/// `p` over the picture drawn in `rect`.
fn view_point(rect: Rect, p: Pos2, extent: f64) -> (f64, f64) {
    let u = f64::from((p.x - rect.min.x) / rect.width());
    let v = f64::from((p.y - rect.min.y) / rect.height());
    (extent * (2.0 * u - 1.0), extent * (1.0 - 2.0 * v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn screen_points_map_to_the_view() {
        let rect = Rect::from_min_size(pos2(10.0, 20.0), Vec2::splat(200.0));
        assert_eq!(view_point(rect, pos2(110.0, 120.0), 1.1), (0.0, 0.0));
        let (x, y) = view_point(rect, pos2(10.0, 20.0), 1.1);
        assert!((x + 1.1).abs() < 1e-9 && (y - 1.1).abs() < 1e-9, "top left");
        let (x, y) = view_point(rect, pos2(210.0, 220.0), 1.1);
        assert!(
            (x - 1.1).abs() < 1e-9 && (y + 1.1).abs() < 1e-9,
            "bottom right"
        );
    }
}

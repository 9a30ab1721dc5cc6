//! The course window: who is working, the lesson list, the current step and
//! the way through it. Input becomes [`LabAction`]s applied to a
//! [`CourseLab`](crate::app::CourseLab); the lab grades and logs,
//! [`lesson::render_figure`] makes every picture, and this view only lays
//! them out.
//!
//! Keys: ←/→ step (when no widget has keyboard focus, since a focused
//! widget uses the arrows itself), 1–6 or A–F pick a choice (when no text
//! field has focus), Enter submits (when no widget has focus, so it never
//! also presses a focused button).

mod scene;

pub use scene::{COPY_EQUATION_LABEL, EXPOSURE_LABEL, KEY_LIGHT_STEP, SCENE_IMAGE_LABEL};

use crate::app::{
    Feedback, LabAction, LabOutcome, LaunchOptions, Pending, StartError, Started, turn_light,
};
use crate::lesson::{
    self, Answer, Course, Figure, LABELS, Param, ParamKind, Question, Step, params,
};
use crate::quiz;
use crate::render::slides::DiagramRequest;
use crate::render::{RenderSettings, Renderer, Scene};
use egui::emath::GuiRounding as _;
use egui::text::LayoutJob;
use egui::{
    Align, Color32, ColorImage, FontSelection, Key, Rect, RichText, Role, Sense, Slider,
    TextureHandle, TextureOptions, Vec2, WidgetInfo, pos2,
};
use scene::SceneStep;
use std::collections::HashMap;
use std::sync::Arc;

pub use crate::app::{Lab, RecorderFactory};

/// The accessible name of the student id field.
pub const STUDENT_FIELD_LABEL: &str = "Student id";

/// The accessible name of a numeric answer's field.
pub const NUMBER_FIELD_LABEL: &str = "Your answer";

/// The width of the lesson list, in points.
const LIST_WIDTH: f32 = 230.0;

/// A choice's picture, in points.
const THUMBNAIL: f32 = 180.0;

/// The width of a scene's controls beside its picture, in points.
const CONTROLS_WIDTH: f32 = 330.0;

/// A question's own picture, in points.
const QUESTION_FIGURE: f32 = 240.0;

/// No picture is drawn smaller than this, in points, however small the
/// window: below it a rendering teaches nothing.
const MIN_PICTURE: f32 = 120.0;

/// The largest side rendered, in pixels.
const MAX_PICTURE_PX: usize = crate::app::MAX_IMAGE_SIDE;

/// Drawn at one texel per screen pixel: no filtering wanted.
const TEXTURE_OPTIONS: TextureOptions = TextureOptions::NEAREST;

/// The course window. Starts on the identity screen unless the launch gave
/// a (valid) student id and the recorder opened.
pub struct CourseView {
    phase: Phase,
    fonts_added: bool,
    /// The errors of a course reload that failed (`--watch`), shown over
    /// the lab until a reload succeeds.
    banner: Option<String>,
}

// One per window; boxing the identity screen too would buy nothing.
#[allow(clippy::large_enum_variant)]
enum Phase {
    Identity(IdentityScreen),
    Lab(Box<Session>),
}

struct IdentityScreen {
    typed: String,
    error: Option<String>,
    /// `None` once the recorder factory was used up by a failed start.
    pending: Option<Pending>,
    focus_requested: bool,
}

/// One of the current step's pictures, as last uploaded.
struct Picture {
    /// What was rendered (a choice's figure before [`lesson::untitled`]).
    origin: Figure,
    untitled: bool,
    /// The side rendered, in pixels (half the side shown for a preview).
    side: usize,
    /// The exposure its pixels were encoded at.
    exposure: f32,
    texture: TextureHandle,
    image: Arc<ColorImage>,
}

/// A picture's place on the current step: `None` for the step's (or the
/// question's) own figure, else a panel's or choice's label.
type Slot = Option<char>;

/// The current step's pictures and the renderer that makes them.
struct Pictures {
    renderer: Renderer,
    /// The step these pictures belong to.
    position: (usize, usize),
    shown: HashMap<Slot, Picture>,
    errors: HashMap<Slot, String>,
    renders: u64,
    /// The side of the last picture rendered, in pixels (0: none yet).
    last_side: usize,
    /// A drag is under way: slow pictures are rendered at half their side
    /// until it stops.
    preview: bool,
    /// How long each slot's last full-size render took, in milliseconds.
    full_ms: HashMap<Slot, f64>,
}

/// A picture whose full-size render takes longer than this is previewed at
/// half its side while the light is dragged (a 60 Hz frame is 16.7 ms; the
/// rest is the window's own drawing).
const PREVIEW_ABOVE_MS: f64 = 8.0;

/// The figure a slot should show, borrowed from the lesson or the lab.
#[derive(Clone, Copy)]
enum Source<'a> {
    /// A live scene at an exposure.
    Scene(&'a Scene, f32),
    Diagram(&'a DiagramRequest, &'a Option<Scene>),
    Figure(&'a Figure),
    /// A choice's figure: drawn with any default title left out.
    Untitled(&'a Figure),
}

impl Source<'_> {
    fn untitled(self) -> bool {
        matches!(self, Source::Untitled(_))
    }

    /// Whether `picture` already shows this figure.
    fn is_shown_by(self, picture: &Picture) -> bool {
        picture.untitled == self.untitled()
            && match (self, &picture.origin) {
                (Source::Scene(s, e), Figure::Scene(o)) => s == o && e == picture.exposure,
                (Source::Diagram(d, s), Figure::Diagram { diagram, scene }) => {
                    d == diagram && s == scene
                }
                (Source::Figure(f) | Source::Untitled(f), o) => f == o,
                _ => false,
            }
    }

    fn exposure(self) -> f32 {
        match self {
            Source::Scene(_, e) => e,
            _ => 1.0,
        }
    }

    fn to_figure(self) -> Figure {
        match self {
            Source::Scene(s, _) => Figure::Scene(s.clone()),
            Source::Diagram(d, s) => Figure::Diagram {
                diagram: d.clone(),
                scene: s.clone(),
            },
            Source::Figure(f) | Source::Untitled(f) => f.clone(),
        }
    }
}

/// The log's state as the header shows it.
enum LogState {
    Saved,
    Unsaved(String),
}

/// A running session: the lab and what the view keeps beside it.
struct Session {
    lab: Lab,
    log: LogState,
    /// The last feedback per (lesson, step).
    feedback: HashMap<(usize, usize), Feedback>,
    /// A numeric answer's text as typed, per (lesson, step).
    typed: HashMap<(usize, usize), String>,
    pictures: Pictures,
    /// A note for the student (a lesson the launch named that is missing,
    /// an answer held because the log failed), shown until the next step.
    note: Option<String>,
    /// `Quit` was applied; a second close request closes even with unsaved events.
    quitting: bool,
    /// Feedback just arrived: scroll it into view once.
    fresh_feedback: bool,
    /// A reset waiting for the student's confirmation: `Some(Some(id))` one
    /// lesson, `Some(None)` all of them.
    confirm_reset: Option<Option<String>>,
    /// The scene step's view state: the inspected point, the drag, export.
    scene_ui: scene::SceneUi,
}

/// The pixels of one picture on screen.
pub struct ShownImage<'a> {
    /// The figure they are a rendering of (for a choice, before its
    /// default title is left out).
    pub figure: &'a Figure,
    pub width: usize,
    pub height: usize,
    /// sRGB, unmultiplied RGBA.
    pub rgba: &'a [u8],
}

impl CourseView {
    /// A course window for `opts`. `last_student` prefills the identity
    /// screen (the caller reads it, so tests need no config folder).
    #[must_use]
    pub fn new(opts: LaunchOptions, last_student: Option<String>) -> Self {
        let (student, pending) = opts.split();
        let given = student.clone();
        let mut view = Self {
            fonts_added: false,
            banner: None,
            phase: Phase::Identity(IdentityScreen {
                typed: student.or(last_student).unwrap_or_default(),
                error: None,
                pending: Some(pending),
                focus_requested: false,
            }),
        };
        if let Some(id) = given {
            view.start(&id);
        }
        view
    }

    /// The lab, once the student started.
    #[must_use]
    pub fn lab(&self) -> Option<&Lab> {
        match &self.phase {
            Phase::Lab(s) => Some(&s.lab),
            Phase::Identity(_) => None,
        }
    }

    /// The identity screen's message (an invalid id, a log that could not
    /// be opened); `None` once the lab started.
    #[must_use]
    pub fn identity_error(&self) -> Option<&str> {
        match &self.phase {
            Phase::Identity(s) => s.error.as_deref(),
            Phase::Lab(_) => None,
        }
    }

    /// The pixels on screen for `slot` of the current step (`None`: the
    /// step's own figure; `Some('A')`: panel or choice A).
    #[must_use]
    pub fn shown_image(&self, slot: Option<char>) -> Option<ShownImage<'_>> {
        let Phase::Lab(s) = &self.phase else {
            return None;
        };
        if s.pictures.position != s.lab.position() {
            return None;
        }
        let p = s.pictures.shown.get(&slot)?;
        let [width, height] = p.image.size;
        Some(ShownImage {
            figure: &p.origin,
            width,
            height,
            rgba: p.image.as_raw(),
        })
    }

    /// Takes a reloaded course (an instructor's `--watch` saw a lesson file
    /// change): a valid one replaces the course, the student keeping their
    /// place; errors keep the course as it was and are shown in a banner,
    /// one per line with its file:line:column.
    pub fn reload(&mut self, loaded: Result<Course, Vec<lesson::LessonError>>) {
        match loaded {
            Ok(course) => {
                self.banner = None;
                match &mut self.phase {
                    Phase::Lab(s) => {
                        s.lab.reload(course);
                        s.feedback.clear();
                        s.pictures.position = (usize::MAX, usize::MAX);
                    }
                    Phase::Identity(screen) => {
                        if let Some(p) = &mut screen.pending {
                            p.course = course;
                        }
                    }
                }
            }
            Err(errors) => {
                let lines: Vec<String> = errors.iter().map(ToString::to_string).collect();
                self.banner = Some(lines.join("\n"));
            }
        }
    }

    /// The reload errors shown in the banner, if the last reload failed.
    #[must_use]
    pub fn banner(&self) -> Option<&str> {
        self.banner.as_deref()
    }

    /// Whether the light is being dragged on the scene (the picture is a
    /// low-resolution preview while the drag lasts, if it must be).
    #[must_use]
    pub fn dragging(&self) -> bool {
        match &self.phase {
            Phase::Lab(s) => s.scene_ui.dragging(),
            Phase::Identity(_) => false,
        }
    }

    /// How many pictures this view has rendered so far.
    #[must_use]
    pub fn renders(&self) -> u64 {
        match &self.phase {
            Phase::Lab(s) => s.pictures.renders,
            Phase::Identity(_) => 0,
        }
    }

    /// The side in pixels of the last picture rendered (0: none yet).
    #[must_use]
    pub fn last_side(&self) -> usize {
        match &self.phase {
            Phase::Lab(s) => s.pictures.last_side,
            Phase::Identity(_) => 0,
        }
    }

    /// Draws one frame (a whole window's worth).
    pub fn show(&mut self, ui: &mut egui::Ui) {
        if !self.fonts_added {
            add_symbol_fonts(ui.ctx());
            self.fonts_added = true;
        }
        if let Some(b) = &self.banner {
            egui::Panel::top("reload errors").show(ui, |ui| {
                ui.add_space(4.0);
                ui.colored_label(
                    ui.visuals().error_fg_color,
                    RichText::new(
                        "The lessons were not reloaded: the course as it was is still shown.",
                    )
                    .strong(),
                );
                for line in b.lines() {
                    ui.colored_label(ui.visuals().error_fg_color, RichText::new(line).monospace());
                }
                ui.add_space(4.0);
            });
        }
        match &mut self.phase {
            Phase::Identity(screen) => {
                if let Some(id) = screen.show(ui) {
                    self.start(&id);
                    ui.ctx().request_repaint();
                }
            }
            Phase::Lab(session) => session.show(ui),
        }
    }

    /// Starts the session as `typed`, or says on the identity screen why not.
    fn start(&mut self, typed: &str) {
        let Phase::Identity(screen) = &mut self.phase else {
            return;
        };
        match crate::app::start(&mut screen.pending, typed) {
            Ok(Some(started)) => self.phase = Phase::Lab(Box::new(Session::new(started))),
            Ok(None) => {}
            Err(e @ StartError::InvalidId(_)) => screen.error = Some(e.to_string()),
            Err(e @ StartError::Log(_)) => {
                screen.error = Some(format!(
                    "{e} Close the lab and start it again, or ask your instructor."
                ));
            }
        }
    }
}

/// The UI scale and the theme, at the header's right (both persist with
/// the window's settings; Ctrl + and Ctrl − scale too).
fn comfort_ui(ui: &mut egui::Ui) {
    let ctx = ui.ctx().clone();
    let zoom = ctx.zoom_factor();
    if ui
        .add_enabled(zoom < 2.5, egui::Button::new("A+"))
        .on_hover_text("Larger (Ctrl +)")
        .clicked()
    {
        ctx.set_zoom_factor((zoom + 0.1).min(2.5));
    }
    ui.label(format!("{:.0}%", zoom * 100.0));
    if ui
        .add_enabled(zoom > 0.6, egui::Button::new("A−"))
        .on_hover_text("Smaller (Ctrl −)")
        .clicked()
    {
        ctx.set_zoom_factor((zoom - 0.1).max(0.6));
    }
    ui.separator();
    // Words, not egui's emoji buttons: the bundled fonts have no emoji.
    let theme = ctx.options(|o| o.theme_preference);
    for (choice, name) in [
        (egui::ThemePreference::System, "System"),
        (egui::ThemePreference::Light, "Light"),
        (egui::ThemePreference::Dark, "Dark"),
    ] {
        if ui
            .selectable_label(theme == choice, name)
            .on_hover_text(format!("{name} theme"))
            .clicked()
        {
            ctx.set_theme(choice);
        }
    }
}

/// egui's default font (Ubuntu Light) has no arrows (→ ←), no geometric
/// shapes (● ○) and few maths symbols (∇ ∝ ‖ ⁻): Hack, bundled with egui,
/// is added as a fallback so that they draw on every machine, not only
/// where the system has a font that eframe's system fallback finds.
fn add_symbol_fonts(ctx: &egui::Context) {
    use egui::{FontData, FontFamily, FontInsert, FontPriority, InsertFontFamily};
    let families = [FontFamily::Proportional, FontFamily::Monospace]
        .into_iter()
        .map(|family| InsertFontFamily {
            family,
            priority: FontPriority::Lowest,
        })
        .collect();
    ctx.add_font(FontInsert::new(
        "Hack (symbol fallback)",
        FontData::from_static(epaint_default_fonts::HACK_REGULAR),
        families,
    ));
}

impl IdentityScreen {
    /// The screen; the typed id when the student asked to start.
    fn show(&mut self, ui: &mut egui::Ui) -> Option<String> {
        let Self {
            typed,
            error,
            pending,
            focus_requested,
        } = self;
        let mut start = false;
        egui::CentralPanel::default().show(ui, |ui| {
            ui.vertical_centered(|ui| {
                ui.add_space((ui.available_height() * 0.25).max(24.0));
                ui.heading(RichText::new("Who is working?").size(26.0));
                ui.add_space(8.0);
                ui.label("Your student id labels everything you do in this session.");
                ui.label("On a shared computer, check it is yours before you start.");
                ui.add_space(14.0);
                let name = ui.label(STUDENT_FIELD_LABEL);
                let field = ui
                    .add(
                        egui::TextEdit::singleline(typed)
                            .desired_width(260.0)
                            .hint_text("e.g. jsmith"),
                    )
                    .labelled_by(name.id);
                if !*focus_requested {
                    field.request_focus();
                    *focus_requested = true;
                }
                let entered = ui.input(|i| i.key_pressed(Key::Enter));
                if entered && (field.lost_focus() || !field.has_focus()) {
                    start = true;
                }
                ui.add_space(10.0);
                let can_start = pending.is_some();
                if ui
                    .add_enabled(
                        can_start,
                        egui::Button::new("Start").min_size([96.0, 28.0].into()),
                    )
                    .clicked()
                {
                    start = true;
                }
                if let Some(e) = error {
                    ui.add_space(10.0);
                    ui.colored_label(ui.visuals().error_fg_color, e.as_str());
                }
            });
        });
        (start && pending.is_some()).then(|| typed.clone())
    }
}

impl Session {
    fn new(started: Started) -> Self {
        let Started {
            lab,
            outcomes,
            note,
        } = started;
        let mut session = Self {
            lab,
            log: LogState::Saved,
            feedback: HashMap::new(),
            typed: HashMap::new(),
            pictures: Pictures {
                renderer: Renderer::new(),
                position: (0, 0),
                shown: HashMap::new(),
                errors: HashMap::new(),
                renders: 0,
                last_side: 0,
                preview: false,
                full_ms: HashMap::new(),
            },
            note: None,
            quitting: false,
            confirm_reset: None,
            scene_ui: scene::SceneUi::default(),
            fresh_feedback: false,
        };
        for out in outcomes {
            session.noted(out);
        }
        session.note = note;
        session
    }

    /// Applies `action` to the lab; whether anything changed.
    fn apply(&mut self, action: LabAction) -> bool {
        let position = self.lab.position();
        let attempts = self.lab.current_question().map(|q| q.attempts);
        let submitting = action == LabAction::Submit;
        let out = self.lab.apply(action);
        let changed = out != LabOutcome::Unchanged;
        if submitting {
            self.after_submit(position, attempts, &out);
        }
        self.noted(out);
        if self.lab.position() != position {
            self.note = None;
        }
        changed
    }

    fn after_submit(&mut self, position: (usize, usize), attempts: Option<u32>, out: &LabOutcome) {
        let answered = self
            .lab
            .current_question()
            .is_some_and(|q| Some(q.attempts) > attempts);
        if !answered {
            return;
        }
        if let LabOutcome::Graded(f) = out {
            self.feedback.insert(position, f.clone());
            self.fresh_feedback = true;
            if let Some(m) = &f.log_error {
                self.log = LogState::Unsaved(m.clone());
                self.note = Some(
                    "Your answer was taken, but it is not saved yet (see the log state \
                     above); the lab keeps retrying."
                        .into(),
                );
            }
        }
    }

    fn noted(&mut self, out: LabOutcome) {
        match out {
            LabOutcome::LogError(m) => self.log = LogState::Unsaved(m),
            _ if !self.lab.has_unsaved() => self.log = LogState::Saved,
            _ => {}
        }
    }

    fn show(&mut self, ui: &mut egui::Ui) {
        let mut actions = Vec::new();
        self.keys(ui, &mut actions);
        self.closing(ui);

        egui::Panel::top("course header").show(ui, |ui| self.header_ui(ui));
        egui::Panel::bottom("course steps").show(ui, |ui| self.footer_ui(ui, &mut actions));
        egui::Panel::left("lessons")
            .resizable(false)
            .exact_size(LIST_WIDTH)
            .show(ui, |ui| self.lessons_ui(ui, &mut actions));
        // Actions taken so far change what the centre shows: apply first.
        for a in actions.drain(..) {
            let _ = self.apply(a);
        }
        egui::CentralPanel::default().show(ui, |ui| self.step_ui(ui, &mut actions));
        // Not `any`: every action is applied.
        let mut repaint = false;
        for a in actions {
            repaint |= self.apply(a);
        }
        if repaint {
            // The picture follows the new scene in the next frame.
            ui.ctx().request_repaint();
        }
    }

    /// The keyboard: stepping, picking and submitting.
    fn keys(&self, ui: &egui::Ui, actions: &mut Vec<LabAction>) {
        let ctx = ui.ctx();
        let focused = ctx.memory(|m| m.focused().is_some());
        let typing = ctx.text_edit_focused();
        ui.input(|i| {
            // Shift+arrows move the light (what dragging on the picture does).
            if i.modifiers.shift_only() && !focused && self.lab.light_movable() {
                let step = scene::KEY_LIGHT_STEP;
                for (key, dx, dy) in [
                    (Key::ArrowLeft, -step, 0.0),
                    (Key::ArrowRight, step, 0.0),
                    (Key::ArrowUp, 0.0, step),
                    (Key::ArrowDown, 0.0, -step),
                ] {
                    if i.key_pressed(key)
                        && let Some(scene) = self.lab.current_scene()
                        && let Some((az, el)) = turn_light(scene, dx, dy)
                    {
                        actions.push(LabAction::SetLight { az, el });
                    }
                }
            }
            if i.modifiers.any() {
                return;
            }
            if !focused {
                if i.key_pressed(Key::ArrowRight) {
                    actions.push(LabAction::NextStep);
                }
                if i.key_pressed(Key::ArrowLeft) {
                    actions.push(LabAction::PrevStep);
                }
            }
            if self.lab.current_question().is_some() {
                if !typing {
                    const PICKS: [(Key, Key); 6] = [
                        (Key::Num1, Key::A),
                        (Key::Num2, Key::B),
                        (Key::Num3, Key::C),
                        (Key::Num4, Key::D),
                        (Key::Num5, Key::E),
                        (Key::Num6, Key::F),
                    ];
                    for (n, (digit, letter)) in PICKS.into_iter().enumerate() {
                        if i.key_pressed(digit) || i.key_pressed(letter) {
                            actions.push(LabAction::Choose(n));
                        }
                    }
                }
                if !focused && i.key_pressed(Key::Enter) {
                    actions.push(LabAction::Submit);
                }
            }
        });
    }

    /// Closing the window ends the session (`session_end`); with events
    /// still unsaved the first close is held back and the student warned.
    fn closing(&mut self, ui: &egui::Ui) {
        if !ui.input(|i| i.viewport().close_requested()) {
            return;
        }
        if !self.quitting {
            self.quitting = true;
            let _ = self.apply(LabAction::Quit);
            if self.lab.has_unsaved() {
                ui.ctx()
                    .send_viewport_cmd(egui::ViewportCommand::CancelClose);
                self.note = Some(
                    "Some of your work is not saved in the log yet. Close the window \
                     again to quit anyway."
                        .into(),
                );
            }
        }
    }

    fn header_ui(&self, ui: &mut egui::Ui) {
        ui.add_space(4.0);
        ui.horizontal(|ui| {
            ui.label(RichText::new(format!("Student: {}", self.lab.student())).strong());
            ui.separator();
            let (answered, total) = self.lab.questions_answered();
            let fraction = if total == 0 {
                0.0
            } else {
                answered as f32 / total as f32
            };
            ui.add(
                egui::ProgressBar::new(fraction)
                    .desired_width(260.0)
                    .text(format!("{answered} of {total} questions answered")),
            );
            ui.separator();
            match &self.log {
                LogState::Saved => {
                    ui.label("Log: saved");
                }
                LogState::Unsaved(m) => {
                    ui.colored_label(ui.visuals().error_fg_color, format!("Log: not saved: {m}"));
                }
            }
            ui.with_layout(egui::Layout::right_to_left(Align::Center), |ui| {
                comfort_ui(ui);
            });
        });
        ui.add_space(2.0);
    }

    fn footer_ui(&self, ui: &mut egui::Ui, actions: &mut Vec<LabAction>) {
        let (lesson, step) = self.lab.position();
        let steps = self.lab.current_lesson().steps.len();
        let lessons = self.lab.course().lessons.len();
        ui.add_space(4.0);
        ui.horizontal(|ui| {
            if ui
                .add_enabled(step > 0, egui::Button::new("← Previous"))
                .clicked()
            {
                actions.push(LabAction::PrevStep);
            }
            ui.label(format!("Step {} of {steps}", step + 1));
            if step + 1 < steps {
                if ui.button("Next →").clicked() {
                    actions.push(LabAction::NextStep);
                }
            } else if lesson + 1 < lessons {
                if ui.button("Next lesson →").clicked() {
                    actions.push(LabAction::OpenLesson(lesson + 1));
                }
            } else {
                ui.add_enabled(false, egui::Button::new("Next →"));
            }
        });
        ui.add_space(2.0);
    }

    fn lessons_ui(&mut self, ui: &mut egui::Ui, actions: &mut Vec<LabAction>) {
        ui.add_space(6.0);
        ui.heading("Lessons");
        ui.add_space(4.0);
        let current = self.lab.position().0;
        egui::ScrollArea::vertical()
            .auto_shrink([false, false])
            .show(ui, |ui| {
                for (i, l) in self.lab.course().lessons.iter().enumerate() {
                    let mark = if self.lab.lesson_done(i) {
                        "●"
                    } else {
                        "○"
                    };
                    let text = format!("{mark} {}. {}", i + 1, l.title);
                    let row = ui
                        .selectable_label(i == current, text)
                        .on_hover_text(&l.summary);
                    if row.clicked() && i != current {
                        actions.push(LabAction::OpenLesson(i));
                    }
                }
                ui.add_space(10.0);
                ui.separator();
                self.reset_ui(ui, actions);
            });
    }

    /// "Start this lesson (or all) afresh", confirmed first. History stays
    /// in the log; the reset is recorded there as an event.
    fn reset_ui(&mut self, ui: &mut egui::Ui, actions: &mut Vec<LabAction>) {
        let current = self.lab.current_lesson().id.clone();
        match self.confirm_reset.clone() {
            None => {
                if ui.button("Reset this lesson…").clicked() {
                    self.confirm_reset = Some(Some(current));
                }
                if ui.button("Reset all lessons…").clicked() {
                    self.confirm_reset = Some(None);
                }
            }
            Some(which) => {
                let what = match &which {
                    Some(id) => format!("Start lesson '{id}' afresh?"),
                    None => "Start every lesson afresh?".to_string(),
                };
                ui.label(RichText::new(what).strong());
                ui.label(
                    RichText::new(
                        "Your earlier answers stay in the log; grading still counts them.",
                    )
                    .weak(),
                );
                ui.horizontal(|ui| {
                    if ui.button("Yes, reset").clicked() {
                        actions.push(LabAction::Reset {
                            lesson: which.clone(),
                            confirmed: true,
                        });
                        self.feedback.clear();
                        self.confirm_reset = None;
                    }
                    if ui.button("Cancel").clicked() {
                        self.confirm_reset = None;
                    }
                });
            }
        }
    }

    fn step_ui(&mut self, ui: &mut egui::Ui, actions: &mut Vec<LabAction>) {
        let Self {
            lab,
            feedback,
            typed,
            pictures,
            note,
            fresh_feedback,
            scene_ui,
            ..
        } = self;
        let scroll_to_feedback = std::mem::take(fresh_feedback);
        let position = lab.position();
        pictures.at(position);
        let area = ui.available_size();
        let l = lab.current_lesson();
        ui.label(RichText::new(&l.title).weak());
        if let Some(n) = note {
            ui.colored_label(ui.visuals().warn_fg_color, n.as_str());
        }
        egui::ScrollArea::vertical()
            .auto_shrink([false, false])
            .show(ui, |ui| match lab.current_step() {
                Step::Text { title, paragraphs } => {
                    heading(ui, title.as_deref());
                    for p in paragraphs {
                        paragraph(ui, p);
                        ui.add_space(6.0);
                    }
                }
                Step::Scene {
                    title,
                    caption,
                    params: ps,
                    hidden,
                    scene,
                    overlays,
                    controls,
                    beside,
                } => {
                    heading(ui, title.as_deref());
                    let step = SceneStep {
                        caption,
                        params: ps,
                        hidden,
                        overlays,
                        controls,
                        beside: *beside,
                        scene: lab.current_scene().unwrap_or(scene),
                        shown: lab.shown_scene().unwrap_or_else(|| scene.clone()),
                    };
                    scene_ui.show(ui, lab, &step, pictures, area, actions);
                }
                Step::Diagram {
                    title,
                    caption,
                    diagram,
                    scene,
                } => {
                    heading(ui, title.as_deref());
                    let side = area.x.min(area.y - 110.0).max(MIN_PICTURE);
                    pictures.show(
                        ui,
                        None,
                        Source::Diagram(diagram, scene),
                        side,
                        "Diagram",
                        Sense::hover(),
                    );
                    if !caption.is_empty() {
                        paragraph(ui, caption);
                    }
                }
                Step::Compare {
                    title,
                    caption,
                    panels,
                } => {
                    heading(ui, title.as_deref());
                    // The number of columns that makes the panels largest,
                    // each row with room for its labels and captions.
                    let n = panels.len().max(1);
                    let gap = ui.spacing().item_spacing.x;
                    let fit = |columns: usize| {
                        let rows = n.div_ceil(columns) as f32;
                        let w = (area.x - gap * (columns as f32 + 1.0)) / columns as f32;
                        let h = (area.y - 130.0) / rows - 60.0;
                        w.min(h)
                    };
                    // Ties go to fewer columns: 2×2 rather than 3 + 1.
                    let mut columns = 1;
                    for c in 2..=n {
                        if fit(c) > fit(columns) + 0.5 {
                            columns = c;
                        }
                    }
                    let side = fit(columns).max(MIN_PICTURE * 0.75);
                    for row in panels
                        .iter()
                        .zip(LABELS)
                        .collect::<Vec<_>>()
                        .chunks(columns)
                    {
                        ui.horizontal_top(|ui| {
                            for (p, label) in row {
                                ui.vertical(|ui| {
                                    ui.set_width(side);
                                    ui.label(RichText::new(label.to_string()).strong());
                                    let name = format!("Panel {label}");
                                    pictures.show(
                                        ui,
                                        Some(*label),
                                        Source::Figure(&p.figure),
                                        side,
                                        &name,
                                        Sense::hover(),
                                    );
                                    if !p.caption.is_empty() {
                                        paragraph(ui, &p.caption);
                                    }
                                });
                            }
                        });
                        ui.add_space(6.0);
                    }
                    if !caption.is_empty() {
                        paragraph(ui, caption);
                    }
                }
                Step::Code {
                    title,
                    source,
                    marked,
                    caption,
                    ..
                } => {
                    heading(ui, title.as_deref());
                    code_ui(ui, source, marked);
                    if !caption.is_empty() {
                        ui.add_space(6.0);
                        paragraph(ui, caption);
                    }
                }
                Step::Question(q) => {
                    question_ui(
                        ui,
                        lab,
                        q,
                        feedback.get(&position).map(|f| (f, scroll_to_feedback)),
                        typed.entry(position).or_default(),
                        pictures,
                        actions,
                    );
                }
            });
    }
}

impl Pictures {
    /// Forgets the pictures of other steps.
    fn at(&mut self, position: (usize, usize)) {
        if self.position != position {
            self.position = position;
            self.shown.clear();
            self.full_ms.clear();
            self.errors.clear();
        }
    }

    /// Draws `source` as a square of `side` points, rendering it first if
    /// the figure or its size in physical pixels changed (and only then).
    fn show(
        &mut self,
        ui: &mut egui::Ui,
        slot: Slot,
        source: Source<'_>,
        side: f32,
        name: &str,
        sense: Sense,
    ) -> Option<egui::Response> {
        let ppp = ui.ctx().pixels_per_point();
        // `as` saturates: a NaN or negative size becomes 0, clamped up.
        let px = ((side * ppp).floor() as usize).clamp(16, MAX_PICTURE_PX);
        let slow = self
            .full_ms
            .get(&slot)
            .is_some_and(|&ms| ms > PREVIEW_ABOVE_MS);
        let wanted = if self.preview && slow && matches!(source, Source::Scene(..)) {
            (px / 2).max(16)
        } else {
            px
        };
        let current = self
            .shown
            .get(&slot)
            .is_some_and(|p| p.side == wanted && source.is_shown_by(p));
        if !current {
            let start = std::time::Instant::now();
            self.render(ui.ctx(), slot, source, wanted);
            if wanted == px {
                self.full_ms
                    .insert(slot, start.elapsed().as_secs_f64() * 1e3);
            }
        }
        if let Some(e) = self.errors.get(&slot) {
            ui.colored_label(
                ui.visuals().error_fg_color,
                format!("{name} could not be drawn: {e}"),
            );
            return None;
        }
        let p = self.shown.get(&slot)?;
        let [w, h] = p.image.size;
        // A preview is drawn at the full picture's size.
        let scale = if p.side < px {
            px as f32 / p.side as f32
        } else {
            1.0
        };
        let size = Vec2::new(w as f32, h as f32) * scale / ppp;
        let (rect, response) = ui.allocate_exact_size(size, sense);
        let name = name.to_string();
        response.widget_info(|| WidgetInfo::labeled(Role::Image, true, &name));
        // Exactly the image's pixels, the corner on a pixel boundary.
        let rect = Rect::from_min_size(rect.min.round_to_pixels(ppp), size);
        let whole = Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0));
        ui.painter()
            .image(p.texture.id(), rect, whole, Color32::WHITE);
        Some(response)
    }

    fn render(&mut self, ctx: &egui::Context, slot: Slot, source: Source<'_>, px: usize) {
        let origin = source.to_figure();
        let figure = if source.untitled() {
            lesson::untitled(&origin)
        } else {
            origin.clone()
        };
        self.renders += 1;
        self.last_side = px;
        let film = match lesson::render_figure(
            &figure,
            &RenderSettings::new(px, px),
            &mut self.renderer,
        ) {
            Ok(f) => f,
            Err(e) => {
                self.errors.insert(slot, e);
                self.shown.remove(&slot);
                return;
            }
        };
        self.errors.remove(&slot);
        let image = Arc::new(ColorImage::from_rgba_unmultiplied(
            [film.width(), film.height()],
            &film.to_srgb8_rgba_exposed(source.exposure()),
        ));
        match self.shown.get_mut(&slot) {
            Some(p) => {
                p.texture.set(Arc::clone(&image), TEXTURE_OPTIONS);
                p.image = image;
                p.origin = origin;
                p.untitled = source.untitled();
                p.side = px;
                p.exposure = source.exposure();
            }
            None => {
                let name = format!("course figure {slot:?}");
                let texture = ctx.load_texture(name, Arc::clone(&image), TEXTURE_OPTIONS);
                self.shown.insert(
                    slot,
                    Picture {
                        origin,
                        untitled: source.untitled(),
                        side: px,
                        exposure: source.exposure(),
                        texture,
                        image,
                    },
                );
            }
        }
    }
}

fn heading(ui: &mut egui::Ui, title: Option<&str>) {
    if let Some(t) = title {
        ui.heading(t);
        ui.add_space(6.0);
    }
}

/// A paragraph's pieces: `*emphasis*` marks italic runs; an unmatched `*`
/// is kept as written.
fn emphasis(text: &str) -> Vec<(&str, bool)> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(open) = rest.find('*') {
        let Some(len) = rest[open + 1..].find('*') else {
            break;
        };
        out.push((&rest[..open], false));
        out.push((&rest[open + 1..open + 1 + len], true));
        rest = &rest[open + 2 + len..];
    }
    out.push((rest, false));
    out.retain(|(s, _)| !s.is_empty());
    out
}

/// A wrapped paragraph with its emphasis in italics.
fn paragraph(ui: &mut egui::Ui, text: &str) {
    let mut job = LayoutJob::default();
    for (piece, italic) in emphasis(text) {
        let mut t = RichText::new(piece).size(15.0);
        if italic {
            t = t.italics();
        }
        t.append_to(&mut job, ui.style(), FontSelection::Default, Align::Min);
    }
    ui.add(egui::Label::new(job).wrap());
}

/// The step's sliders, each over a copy of the scene's value, with the
/// lesson's range and step; the number box takes typed values. Hidden
/// parameters show no number. `more_rows` adds the caller's rows to the
/// same grid, so their sliders line up.
fn params_ui(
    ui: &mut egui::Ui,
    ps: &[Param],
    hidden: &[ParamKind],
    scene: &Scene,
    actions: &mut Vec<LabAction>,
    more_rows: impl FnOnce(&mut egui::Ui, &mut Vec<LabAction>),
) {
    // Room for the names' column (about 100 points) and the number box.
    ui.spacing_mut().slider_width = (ui.available_width() - 190.0).clamp(100.0, 260.0);
    egui::Grid::new("scene params")
        .num_columns(2)
        .spacing([12.0, 8.0])
        .show(ui, |ui| {
            for p in ps {
                let Some(mut v) = params::get(scene, p.param) else {
                    continue;
                };
                let (label, unit) = p.param.label();
                let name = ui.label(label);
                // Edits only: `Always` would round a dragged or keyed light
                // to the slider's step every frame, undoing the drag.
                let slider = Slider::new(&mut v, p.min..=p.max)
                    .clamping(egui::SliderClamping::Edits)
                    .step_by(f64::from(p.step))
                    .suffix(unit)
                    .show_value(!hidden.contains(&p.param));
                if ui.add(slider).labelled_by(name.id).changed() {
                    actions.push(LabAction::SetParam(p.param, v));
                }
                ui.end_row();
            }
            // The caller's rows (the exposure), in the same columns.
            more_rows(ui, actions);
        });
}

/// A listing with line numbers, the marked lines highlighted.
fn code_ui(ui: &mut egui::Ui, source: &str, marked: &[usize]) {
    use crate::lesson::glsl::{TokenKind, highlight};
    use egui::text::TextFormat;
    let visuals = ui.visuals().clone();
    let mark = visuals.selection.bg_fill.gamma_multiply(0.45);
    let font = egui::TextStyle::Monospace.resolve(ui.style());
    // Colours legible on the code background in both themes.
    let colour = |kind: TokenKind| -> Color32 {
        let dark = visuals.dark_mode;
        let pick = |d: (u8, u8, u8), l: (u8, u8, u8)| {
            let (r, g, b) = if dark { d } else { l };
            Color32::from_rgb(r, g, b)
        };
        match kind {
            TokenKind::Keyword => pick((0xd6, 0x8c, 0xf0), (0x8a, 0x2b, 0xb0)),
            TokenKind::Type => pick((0x5c, 0xc8, 0xe6), (0x00, 0x6e, 0x9e)),
            TokenKind::Qualifier => pick((0xf0, 0x9a, 0x5c), (0xa8, 0x4a, 0x00)),
            TokenKind::Builtin => pick((0x8c, 0xd0, 0x6e), (0x2e, 0x7d, 0x1a)),
            TokenKind::Number => pick((0xe6, 0xc8, 0x6e), (0x8a, 0x60, 0x00)),
            TokenKind::Comment => pick((0x8a, 0x93, 0x9e), (0x6a, 0x72, 0x7c)),
            TokenKind::Preprocessor => pick((0xe0, 0x7a, 0x9a), (0xb0, 0x20, 0x50)),
            TokenKind::Ident | TokenKind::Punct | TokenKind::Space => visuals.text_color(),
        }
    };
    let lines = highlight(source);
    let digits = lines.len().to_string().len();
    egui::Frame::group(ui.style())
        .fill(visuals.code_bg_color)
        .show(ui, |ui| {
            egui::ScrollArea::horizontal().show(ui, |ui| {
                ui.spacing_mut().item_spacing.y = 0.0;
                for (i, tokens) in lines.iter().enumerate() {
                    let n = i + 1;
                    let background = if marked.contains(&n) {
                        mark
                    } else {
                        Color32::TRANSPARENT
                    };
                    let format = |color: Color32| TextFormat {
                        font_id: font.clone(),
                        color,
                        background,
                        ..TextFormat::default()
                    };
                    let mut job = LayoutJob::default();
                    job.append(
                        &format!("{n:>digits$}  "),
                        0.0,
                        format(visuals.weak_text_color()),
                    );
                    for (kind, text) in tokens {
                        job.append(text, 0.0, format(colour(*kind)));
                    }
                    job.append("  ", 0.0, format(visuals.text_color()));
                    ui.add(egui::Label::new(job).extend());
                }
            });
        });
}

/// The question: prompt, figure, choices or a number, Submit, feedback.
fn question_ui(
    ui: &mut egui::Ui,
    lab: &Lab,
    q: &Question,
    // The feedback to show, and whether it just arrived (scroll to it).
    feedback: Option<(&Feedback, bool)>,
    typed: &mut String,
    pictures: &mut Pictures,
    actions: &mut Vec<LabAction>,
) {
    let Some(state) = lab.current_question() else {
        ui.colored_label(
            ui.visuals().error_fg_color,
            "This question could not be drawn for you; tell your instructor.",
        );
        return;
    };
    let inst = &state.instance;
    ui.heading(if q.graded { "Question" } else { "Poll" });
    ui.add_space(4.0);
    paragraph(ui, &q.prompt);
    ui.add_space(6.0);
    if let Some(f) = &inst.figure {
        pictures.show(
            ui,
            None,
            Source::Figure(f),
            QUESTION_FIGURE,
            "Question figure",
            Sense::hover(),
        );
        ui.add_space(6.0);
    }
    if let Some(h) = &q.hint {
        ui.collapsing("Hint", |ui| paragraph(ui, h));
    }
    let revealed = feedback.is_some_and(|(f, _)| f.revealed || f.correct == Some(true));

    let mut ready = !state.selection.is_empty();
    if inst.numeric.is_some() {
        let unit = match &q.answer {
            Answer::Numeric { unit, .. } => unit.as_str(),
            _ => "",
        };
        ui.horizontal(|ui| {
            let name = ui.label(NUMBER_FIELD_LABEL);
            let field = ui
                .add(egui::TextEdit::singleline(typed).desired_width(140.0))
                .labelled_by(name.id);
            if !unit.is_empty() {
                ui.label(unit);
            }
            let parsed = parse_number(typed);
            if field.changed()
                && let Some(x) = parsed
            {
                actions.push(LabAction::EnterNumber(x));
            }
            if !typed.trim().is_empty() && parsed.is_none() {
                ui.colored_label(ui.visuals().warn_fg_color, "not a number");
            }
            // Enter in the field submits what it holds.
            if field.lost_focus()
                && ui.input(|i| i.key_pressed(Key::Enter))
                && let Some(x) = parsed
            {
                actions.push(LabAction::EnterNumber(x));
                actions.push(LabAction::Submit);
            }
        });
        ready = state.number.is_some();
    } else {
        let keys = quiz::choice_keys(inst.choices.len(), true);
        ui.label(
            RichText::new(if inst.multiple {
                format!("Pick every right answer (keys {keys} toggle), then Submit (Enter).")
            } else {
                format!("Pick one (keys {keys}), then Submit (Enter).")
            })
            .weak(),
        );
        ui.add_space(4.0);
        let pick = |ui: &mut egui::Ui, i: usize, text: String| {
            let picked = state.selection.contains(&i);
            if inst.multiple {
                let mut on = picked;
                ui.checkbox(&mut on, text).clicked()
            } else {
                ui.radio(picked, text).clicked()
            }
        };
        let right = |i: usize| revealed && inst.key.contains(&i);
        let right_mark = |ui: &mut egui::Ui| {
            ui.colored_label(Color32::from_rgb(60, 170, 90), "● right answer");
        };
        if inst.choices.iter().any(|c| c.figure.is_some()) {
            // Figure choices as cards side by side: the picture, then its
            // control; a click on the picture picks it too.
            ui.horizontal_wrapped(|ui| {
                for (i, (c, label)) in inst.choices.iter().zip(LABELS).enumerate() {
                    ui.vertical(|ui| {
                        ui.set_width(THUMBNAIL);
                        if let Some(f) = &c.figure {
                            let name = format!("Choice {label} figure");
                            let source = Source::Untitled(f);
                            let shown = pictures.show(
                                ui,
                                Some(label),
                                source,
                                THUMBNAIL,
                                &name,
                                Sense::click(),
                            );
                            if shown.is_some_and(|r| r.clicked()) {
                                actions.push(LabAction::Choose(i));
                            }
                        }
                        let text = if c.text.is_empty() {
                            format!("{label}")
                        } else {
                            format!("{label}.  {}", c.text)
                        };
                        if pick(ui, i, text) {
                            actions.push(LabAction::Choose(i));
                        }
                        if right(i) {
                            right_mark(ui);
                        }
                    });
                    ui.add_space(8.0);
                }
            });
        } else {
            for (i, (c, label)) in inst.choices.iter().zip(LABELS).enumerate() {
                // Wrapped, so a long choice breaks into lines within the
                // panel instead of widening it past the window.
                ui.horizontal_wrapped(|ui| {
                    if pick(ui, i, format!("{label}.  {}", c.text)) {
                        actions.push(LabAction::Choose(i));
                    }
                    if right(i) {
                        right_mark(ui);
                    }
                });
            }
        }
    }
    ui.add_space(8.0);
    if ui
        .add_enabled(
            ready,
            egui::Button::new("Submit").min_size([96.0, 26.0].into()),
        )
        .clicked()
    {
        actions.push(LabAction::Submit);
    }
    if let Some((f, scroll_to_feedback)) = feedback {
        ui.add_space(8.0);
        let shown = feedback_ui(ui, q, inst, f);
        if scroll_to_feedback {
            shown.scroll_to_me(Some(Align::Max));
        }
    }
}

/// A typed number: '.' or ',' as the decimal mark, spaces ignored.
fn parse_number(s: &str) -> Option<f64> {
    let t: String = s.chars().filter(|c| !c.is_whitespace()).collect();
    let t = t.replace(',', ".");
    t.parse::<f64>().ok().filter(|x| x.is_finite())
}

fn feedback_ui(
    ui: &mut egui::Ui,
    q: &Question,
    inst: &crate::quiz::Instance,
    f: &Feedback,
) -> egui::Response {
    egui::Frame::group(ui.style())
        .show(ui, |ui| {
            ui.set_width(ui.available_width());
            let (text, colour) = match f.correct {
                Some(true) => ("Right.".to_string(), Color32::from_rgb(60, 170, 90)),
                Some(false) => match f.credit {
                    Some(c) if c > 0.0 => (
                        format!("Partly right: {:.0}% credit.", c * 100.0),
                        ui.visuals().warn_fg_color,
                    ),
                    _ => ("Not right.".to_string(), ui.visuals().error_fg_color),
                },
                None => (
                    "Thank you: your answer is recorded.".to_string(),
                    ui.visuals().text_color(),
                ),
            };
            ui.label(RichText::new(text).strong().size(17.0).color(colour));
            if f.attempt > 1 {
                ui.label(format!("Attempt {}.", f.attempt));
            }
            ui.add_space(4.0);
            for (label, explanation) in &f.explanations {
                paragraph(ui, &format!("{label}: {explanation}"));
                ui.add_space(2.0);
            }
            if let Answer::Numeric {
                explanation, unit, ..
            } = &q.answer
            {
                if (f.revealed || f.correct == Some(true))
                    && let Some((value, _)) = inst.numeric
                {
                    ui.label(
                        format!("The answer is {value} {unit}")
                            .trim_end()
                            .to_string(),
                    );
                }
                paragraph(ui, explanation);
            }
            ui.add_space(4.0);
            let next = if f.may_retry {
                "You may try again: change your answer and submit."
            } else if f.revealed {
                "The right answer is shown. Answers from now on are recorded but earn nothing."
            } else {
                "Go on with Next (→)."
            };
            ui.label(RichText::new(next).italics());
        })
        .response
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn emphasis_marks_italic_runs() {
        assert_eq!(
            emphasis("the *normal* N and *view* V"),
            vec![
                ("the ", false),
                ("normal", true),
                (" N and ", false),
                ("view", true),
                (" V", false)
            ]
        );
        assert_eq!(emphasis("*all*"), vec![("all", true)]);
        assert_eq!(emphasis("a * b"), vec![("a * b", false)], "unmatched");
        assert_eq!(
            emphasis("x *y* z*"),
            vec![("x ", false), ("y", true), (" z*", false)]
        );
    }

    #[test]
    fn numbers_take_either_decimal_mark() {
        assert_eq!(parse_number(" 0,5 "), Some(0.5));
        assert_eq!(parse_number("1 000.25"), Some(1000.25));
        assert_eq!(parse_number("1e3"), Some(1000.0));
        assert_eq!(parse_number("NaN"), None);
        assert_eq!(parse_number("abc"), None);
    }
}

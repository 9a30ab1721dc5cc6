//! The course window, driven by keyboard, pointer and AccessKit the way a
//! student drives it. The log is a `Vec<Event>` shared with the test, so
//! every check can read exactly what the lab recorded; pictures are checked
//! against renders made here, independently, with `lesson::render_figure`.

use egui::Key;
use egui::accesskit::Role;
use egui::{Vec2, vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use shadelab::app::Recorder;
use shadelab::gui::{
    COPY_EQUATION_LABEL, CourseView, EXPOSURE_LABEL, LaunchOptions, NUMBER_FIELD_LABEL,
    SCENE_IMAGE_LABEL, STUDENT_FIELD_LABEL,
};
use shadelab::lesson::{self, Assets, Course, Figure, Step};
use shadelab::log::{AnswerValue, Event, EventKind, Grade};
use shadelab::{RenderSettings, Renderer, Scene};
use std::sync::{Arc, Mutex};

/// The window's size in points, as the app opens it.
const WINDOW: Vec2 = vec2(1000.0, 700.0);

/// A small lesson with one step of each kind the tests drive.
const LESSON: &str = r#"(
    format_version: 1, id: "tiny", title: "Tiny lesson", summary: "For the window's tests.",
    steps: [
        Text(title: "Start", paragraphs: ["The *normal* N points away from the surface."]),
        Scene(
            title: "Ambient",
            caption: "Move ka.",
            scene: (material: (ka: 0.1, kd: 0.7, ks: 0.2)),
            params: [
                (param: Ka, min: 0.0, max: 1.0, step: 0.05),
                (param: Kd, min: 0.0, max: 1.0, step: 0.05),
                (param: LightAz, min: -180.0, max: 180.0, step: 1.0),
                (param: LightEl, min: -90.0, max: 90.0, step: 1.0),
            ],
            controls: [Terms, Model],
            beside: Lobes,
        ),
        Question(id: "pick", prompt: "Which is right?", answer: Choices(
            choices: [
                (text: "one", explanation: "Wrong: one is not it."),
                (text: "two", explanation: "Right: two it is."),
                (text: "three", explanation: "Wrong: three is too many."),
            ],
            key: ['B'])),
        Question(id: "several", prompt: "Which are even?", answer: Choices(
            choices: [
                (text: "2", explanation: "Right: 2 = 2·1."),
                (text: "3", explanation: "Wrong: 3 is odd."),
                (text: "4", explanation: "Right: 4 = 2·2."),
            ],
            key: ['A', 'C'], multiple: true)),
        Question(id: "half", prompt: "What is cos 60°?", answer: Numeric(
            value: 0.5, tolerance: Absolute(0.01), explanation: "cos 60° = 1/2.")),
    ],
)"#;

const SCENE_STEP: usize = 1;
const PICK_STEP: usize = 2;
const SEVERAL_STEP: usize = 3;
const NUMBER_STEP: usize = 4;

/// The log as the test sees it: the lab's `Vec<Event>` recorder behind a
/// lock the test keeps a handle to.
#[derive(Clone, Default)]
struct SharedLog(Arc<Mutex<Vec<Event>>>);

impl Recorder for SharedLog {
    fn record(&mut self, event: Event) -> Result<(), String> {
        self.0.lock().expect("log lock").record(event)
    }
}

impl SharedLog {
    fn events(&self) -> Vec<Event> {
        self.0.lock().expect("log lock").clone()
    }

    fn answers(&self) -> Vec<Event> {
        self.events()
            .into_iter()
            .filter(|e| e.event == EventKind::Answer)
            .collect()
    }
}

fn tiny_course() -> Course {
    lesson::load_course(vec![("tiny.ron".into(), LESSON.into())], Assets::Embedded)
        .expect("the test lesson is valid")
}

/// Launch options whose recorder is `log`, for `student` (None: ask).
fn options(
    course: Course,
    student: Option<&str>,
    step: Option<usize>,
    log: &SharedLog,
) -> LaunchOptions {
    let log = log.clone();
    LaunchOptions {
        student: student.map(str::to_string),
        course,
        lesson: None,
        step,
        recorder: Box::new(move |_id: &str| Ok(Box::new(log) as Box<dyn Recorder + Send>)),
    }
}

fn harness(view: CourseView) -> Harness<'static, CourseView> {
    Harness::builder()
        .with_size(WINDOW)
        .build_ui_state(|ui, view: &mut CourseView| view.show(ui), view)
}

/// The tiny course opened for "ada" at `step`, and its log.
fn started_at(step: usize) -> (Harness<'static, CourseView>, SharedLog) {
    let log = SharedLog::default();
    let view = CourseView::new(options(tiny_course(), Some("ada"), Some(step), &log), None);
    let mut h = harness(view);
    h.run();
    assert_eq!(h.state().lab().expect("started").position(), (0, step));
    (h, log)
}

fn position(h: &Harness<'_, CourseView>) -> (usize, usize) {
    h.state().lab().expect("started").position()
}

fn selection(h: &Harness<'_, CourseView>) -> Vec<usize> {
    let lab = h.state().lab().expect("started");
    lab.current_question()
        .expect("a question step")
        .selection
        .clone()
}

/// Scrolls the button into view, as a student would, and clicks it.
fn click_button(h: &mut Harness<'_, CourseView>, label: &str) {
    h.get_by_role_and_label(Role::Button, label).scroll_to_me();
    h.run();
    h.get_by_role_and_label(Role::Button, label).click();
    h.run();
}

fn press(h: &mut Harness<'_, CourseView>, key: Key) {
    h.key_press(key);
    h.run();
}

/// Asserts that the view shows, and has uploaded, exactly the sRGB pixels of
/// `figure` rendered at the size on screen.
#[track_caller]
fn assert_shows(h: &Harness<'_, CourseView>, slot: Option<char>, figure: &Figure) {
    assert_shows_exposed(h, slot, figure, 1.0);
}

/// [`assert_shows`] at a display exposure.
#[track_caller]
fn assert_shows_exposed(
    h: &Harness<'_, CourseView>,
    slot: Option<char>,
    figure: &Figure,
    exposure: f32,
) {
    let shown = h.state().shown_image(slot).expect("a picture is shown");
    assert_eq!(
        shown.figure, figure,
        "the picture is of the expected figure"
    );
    let film = lesson::render_figure(
        figure,
        &RenderSettings::new(shown.width, shown.height),
        &mut Renderer::new(),
    )
    .expect("renders");
    let expected = film.to_srgb8_rgba_exposed(exposure);
    let differing = shown
        .rgba
        .chunks_exact(4)
        .zip(expected.chunks_exact(4))
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(differing, 0, "pixels differing from the expected render");
}

#[test]
fn the_identity_screen_is_prefilled_and_start_opens_the_course() {
    let log = SharedLog::default();
    let asked = Arc::new(Mutex::new(Vec::<String>::new()));
    let mut opts = options(tiny_course(), None, None, &log);
    let seen = Arc::clone(&asked);
    let inner = log.clone();
    opts.recorder = Box::new(move |id: &str| {
        seen.lock().expect("lock").push(id.to_string());
        Ok(Box::new(inner) as Box<dyn Recorder + Send>)
    });
    let mut h = harness(CourseView::new(opts, Some("last.one".into())));
    h.run();

    h.get_by_label("Who is working?");
    let field = h.get_by_role_and_label(Role::TextInput, STUDENT_FIELD_LABEL);
    assert_eq!(field.value().as_deref(), Some("last.one"), "prefilled");
    assert!(h.state().lab().is_none(), "nothing starts before Start");
    assert!(log.events().is_empty(), "and nothing is logged");

    h.get_by_role_and_label(Role::Button, "Start").click();
    h.run();
    let lab = h.state().lab().expect("Start opens the course");
    assert_eq!(lab.student(), "last.one");
    assert_eq!(lab.position(), (0, 0));
    assert_eq!(
        *asked.lock().expect("lock"),
        ["last.one"],
        "the recorder is made once, for the student"
    );
    let kinds: Vec<EventKind> = log.events().iter().map(|e| e.event).collect();
    assert_eq!(
        kinds,
        [
            EventKind::SessionStart,
            EventKind::LessonOpen,
            EventKind::StepView
        ]
    );
    assert!(log.events().iter().all(|e| e.student == "last.one"));
    h.get_by_label_contains("Student: last.one");
    h.get_by_label("Log: saved");
}

#[test]
fn the_next_student_types_their_own_id_and_enter_starts() {
    let log = SharedLog::default();
    let mut h = harness(CourseView::new(
        options(tiny_course(), None, None, &log),
        Some("previous".into()),
    ));
    h.run();
    let field = h.get_by_role_and_label(Role::TextInput, STUDENT_FIELD_LABEL);
    assert!(
        field.is_focused(),
        "the field has focus, so typing replaces nothing by accident"
    );
    field.set_text_value_accesskit("  grace@uni.example ");
    h.run();
    press(&mut h, Key::Enter);
    let lab = h.state().lab().expect("Enter starts");
    assert_eq!(lab.student(), "grace@uni.example", "trimmed");
    assert!(
        log.events()
            .iter()
            .all(|e| e.student == "grace@uni.example")
    );
}

#[test]
fn an_invalid_id_or_a_failing_log_is_shown_on_the_identity_screen() {
    let log = SharedLog::default();
    let mut h = harness(CourseView::new(
        options(tiny_course(), None, None, &log),
        None,
    ));
    h.run();
    h.get_by_role_and_label(Role::TextInput, STUDENT_FIELD_LABEL)
        .set_text_value_accesskit("ann lee");
    h.run();
    h.get_by_role_and_label(Role::Button, "Start").click();
    h.run();
    assert!(h.state().lab().is_none());
    assert!(
        h.state()
            .identity_error()
            .expect("a message")
            .contains("not a space")
    );
    h.get_by_label_contains("not a space");

    let mut opts = options(tiny_course(), Some("ann"), None, &log);
    opts.recorder = Box::new(|_id: &str| Err("disk full".to_string()));
    let mut h = harness(CourseView::new(opts, None));
    h.run();
    assert!(h.state().lab().is_none(), "no session without a log");
    let shown = h.state().identity_error().expect("a message");
    assert!(shown.contains("disk full"), "{shown}");
    h.get_by_label_contains("disk full");
    assert!(log.events().is_empty());
}

#[test]
fn arrow_keys_and_buttons_step_through_the_lesson() {
    let (mut h, log) = started_at(0);
    press(&mut h, Key::ArrowLeft);
    assert_eq!(position(&h), (0, 0), "no step before the first");
    press(&mut h, Key::ArrowRight);
    assert_eq!(position(&h), (0, 1));
    press(&mut h, Key::ArrowRight);
    assert_eq!(position(&h), (0, 2));
    press(&mut h, Key::ArrowLeft);
    assert_eq!(position(&h), (0, 1));
    h.get_by_role_and_label(Role::Button, "Next →").click();
    h.run();
    assert_eq!(position(&h), (0, 2));
    h.get_by_role_and_label(Role::Button, "← Previous").click();
    h.run();
    assert_eq!(position(&h), (0, 1));
    let steps: Vec<usize> = log
        .events()
        .iter()
        .filter(|e| e.event == EventKind::StepView)
        .filter_map(|e| e.step)
        .collect();
    assert_eq!(steps, [0, 1, 2, 1, 2, 1], "every step shown is logged");
}

#[test]
fn keys_pick_a_choice_and_enter_submits_it() {
    let (mut h, log) = started_at(PICK_STEP);
    press(&mut h, Key::C);
    assert_eq!(selection(&h), [2], "C picks the third choice");
    press(&mut h, Key::Num1);
    assert_eq!(selection(&h), [0], "1 picks the first");
    press(&mut h, Key::Num6);
    assert_eq!(selection(&h), [0], "there is no sixth choice");
    press(&mut h, Key::Num2);
    assert_eq!(selection(&h), [1]);
    assert!(log.answers().is_empty(), "picking submits nothing");

    press(&mut h, Key::Enter);
    let answers = log.answers();
    assert_eq!(answers.len(), 1, "Enter submits once");
    let a = &answers[0];
    assert_eq!(a.question.as_deref(), Some("pick"));
    assert_eq!(a.answer, Some(AnswerValue::Labels(vec!["B".into()])));
    assert_eq!(a.correct, Grade::Value(true));
    assert_eq!(a.student, "ada");
    h.get_by_label("Right.");
}

#[test]
fn the_feedback_explains_every_choice_and_allows_a_retry() {
    let (mut h, log) = started_at(PICK_STEP);
    press(&mut h, Key::A);
    h.get_by_role_and_label(Role::Button, "Submit").click();
    h.run();
    assert_eq!(log.answers()[0].correct, Grade::Value(false));
    h.get_by_label("Not right.");
    for explanation in [
        "Wrong: one is not it.",
        "Right: two it is.",
        "Wrong: three is too many.",
    ] {
        h.get_by_label_contains(explanation);
    }
    h.get_by_label_contains("You may try again");

    // The retry is taken and logged as attempt 2.
    press(&mut h, Key::B);
    press(&mut h, Key::Enter);
    let answers = log.answers();
    assert_eq!(answers.len(), 2);
    assert_eq!(answers[1].attempt, Some(2));
    assert_eq!(answers[1].correct, Grade::Value(true));
    h.get_by_label("Right.");
    h.get_by_label_contains("Attempt 2");
}

#[test]
fn a_multiple_choice_question_toggles_with_keys_and_checkboxes() {
    let (mut h, log) = started_at(SEVERAL_STEP);
    // The hint names the keys of this question's three choices.
    h.get_by_label("Pick every right answer (keys 1–3 or A–C toggle), then Submit (Enter).");
    press(&mut h, Key::A);
    press(&mut h, Key::B);
    press(&mut h, Key::B);
    assert_eq!(selection(&h), [0], "B toggled on and off");
    h.get_by_role_and_label(Role::CheckBox, "C.  4").click();
    h.run();
    assert_eq!(selection(&h), [0, 2]);
    press(&mut h, Key::Enter);
    let a = &log.answers()[0];
    assert_eq!(
        a.answer,
        Some(AnswerValue::Labels(vec!["A".into(), "C".into()]))
    );
    assert_eq!(a.correct, Grade::Value(true));
}

#[test]
fn a_number_is_typed_and_enter_in_the_field_submits_it() {
    let (mut h, log) = started_at(NUMBER_STEP);
    let field = h.get_by_role_and_label(Role::TextInput, NUMBER_FIELD_LABEL);
    field.focus();
    h.run();
    // While the field has focus, letters and digits are text, not picks.
    h.get_by_role_and_label(Role::TextInput, NUMBER_FIELD_LABEL)
        .type_text("0,5");
    h.run();
    assert!(log.answers().is_empty(), "typing submits nothing");
    press(&mut h, Key::Enter);
    let a = &log.answers()[0];
    assert_eq!(a.answer, Some(AnswerValue::Number(0.5)));
    assert_eq!(a.correct, Grade::Value(true));
    h.get_by_label_contains("cos 60° = 1/2.");
}

#[test]
fn a_slider_changes_the_scene_and_the_picture_is_rendered_again() {
    let (mut h, _log) = started_at(SCENE_STEP);
    let lesson_scene = match &h.state().lab().expect("started").current_step() {
        Step::Scene { scene, .. } => scene.clone(),
        other => panic!("expected the scene step, got {}", other.kind()),
    };
    assert_shows(&h, None, &Figure::Scene(lesson_scene.clone()));
    let renders = h.state().renders();
    h.run();
    assert_eq!(
        h.state().renders(),
        renders,
        "nothing changed, nothing rendered"
    );

    h.get_by_role_and_label(Role::Slider, "ka")
        .set_value_accesskit(0.4);
    h.run();
    let scene: Scene = h
        .state()
        .lab()
        .expect("started")
        .current_scene()
        .expect("a scene step")
        .clone();
    assert_eq!(scene.material.ka, 0.4, "the slider set ka");
    let expected = Scene {
        material: shadelab::Material {
            ka: 0.4,
            ..lesson_scene.material
        },
        ..lesson_scene.clone()
    };
    assert_eq!(scene, expected, "and only ka");
    assert!(
        h.state().renders() > renders,
        "the picture was rendered again"
    );
    assert_shows(&h, None, &Figure::Scene(scene));

    click_button(&mut h, "Reset to the lesson's values");
    let lab = h.state().lab().expect("started");
    assert_eq!(lab.current_scene(), Some(&lesson_scene));
    assert_shows(&h, None, &Figure::Scene(lesson_scene));
}

#[test]
fn answered_lessons_are_marked_and_the_progress_bar_counts_them() {
    let (mut h, _log) = started_at(PICK_STEP);
    h.get_by_label_contains("0 of 3 questions answered");
    for (step, keys) in [
        (PICK_STEP, vec![Key::B]),
        (SEVERAL_STEP, vec![Key::A, Key::C]),
    ] {
        assert_eq!(position(&h), (0, step));
        for k in keys {
            press(&mut h, k);
        }
        press(&mut h, Key::Enter);
        press(&mut h, Key::ArrowRight);
    }
    h.get_by_label_contains("2 of 3 questions answered");
    assert!(
        h.query_by_label_contains("● 1. Tiny lesson").is_none(),
        "not yet complete"
    );
    h.get_by_role_and_label(Role::TextInput, NUMBER_FIELD_LABEL)
        .focus();
    h.run();
    h.get_by_role_and_label(Role::TextInput, NUMBER_FIELD_LABEL)
        .type_text("0.7");
    h.run();
    press(&mut h, Key::Enter);
    h.get_by_label_contains("3 of 3 questions answered");
    h.get_by_label_contains("● 1. Tiny lesson");
}

/// Every step of every lesson of the built-in course is drawn: no figure
/// fails to render, and every step with a figure shows it. Missing glyphs
/// are allowed here (only here): the lessons write ᵀ, ᵢ and ⁿ, which none
/// of egui's bundled fonts has; the real window draws them through eframe's
/// system-font fallback. The window's own text is checked strictly by the
/// tests above.
#[test]
fn every_step_of_the_built_in_course_is_drawn() {
    let course = lesson::load_embedded().expect("the built-in course is valid");
    let lessons: Vec<(String, usize)> = course
        .lessons
        .iter()
        .map(|l| (l.id.clone(), l.steps.len()))
        .collect();
    for (id, steps) in lessons {
        let log = SharedLog::default();
        let mut opts = options(course.clone(), Some("check"), None, &log);
        opts.lesson = Some(id.clone());
        let mut h = Harness::builder()
            .with_size(vec2(900.0, 650.0))
            .allow_missing_glyphs()
            .build_ui_state(
                |ui, view: &mut CourseView| view.show(ui),
                CourseView::new(opts, None),
            );
        h.run();
        for step in 0..steps {
            let lab = h.state().lab().expect("started");
            assert_eq!(lab.position().1, step, "{id}");
            assert_eq!(lab.current_lesson().id, id);
            let wants_picture = match lab.current_step() {
                Step::Scene { .. } | Step::Diagram { .. } => true,
                Step::Question(_) => lab
                    .current_question()
                    .is_some_and(|q| q.instance.figure.is_some()),
                _ => false,
            };
            assert!(
                h.query_by_label_contains("could not be drawn").is_none(),
                "{id} step {step}: a figure failed"
            );
            if wants_picture {
                assert!(
                    h.state().shown_image(None).is_some(),
                    "{id} step {step}: no picture"
                );
            }
            press(&mut h, Key::ArrowRight);
        }
    }
}

/// Resetting asks first; confirmed, it is recorded as a `reset` event and
/// the lesson's marks start afresh (the history stays in the log).
#[test]
fn reset_asks_for_confirmation_and_is_logged() {
    let (mut h, log) = started_at(0);
    h.get_by_role_and_label(Role::Button, "Reset this lesson…")
        .click();
    h.run();
    h.get_by_label_contains("afresh?");
    assert!(
        !log.events()
            .iter()
            .any(|e| e.event == shadelab::log::EventKind::Reset),
        "nothing is reset before the confirmation"
    );
    h.get_by_role_and_label(Role::Button, "Cancel").click();
    h.run();
    assert!(
        !log.events()
            .iter()
            .any(|e| e.event == shadelab::log::EventKind::Reset)
    );
    h.get_by_role_and_label(Role::Button, "Reset this lesson…")
        .click();
    h.run();
    h.get_by_role_and_label(Role::Button, "Yes, reset").click();
    h.run();
    let resets: Vec<_> = log
        .events()
        .into_iter()
        .filter(|e| e.event == shadelab::log::EventKind::Reset)
        .collect();
    assert_eq!(resets.len(), 1);
    assert_eq!(resets[0].lesson.as_deref(), Some("tiny"));
}

/// The lesson's scene of the tiny course's scene step, and the harness there.
fn at_scene() -> (Harness<'static, CourseView>, SharedLog, Scene) {
    let (h, log) = started_at(SCENE_STEP);
    let scene = match h.state().lab().expect("started").current_step() {
        Step::Scene { scene, .. } => scene.clone(),
        other => panic!("expected the scene step, got {}", other.kind()),
    };
    (h, log, scene)
}

fn lab_scene(h: &Harness<'_, CourseView>) -> Scene {
    h.state()
        .lab()
        .expect("started")
        .current_scene()
        .expect("a scene step")
        .clone()
}

fn light_az_el(scene: &Scene) -> (f32, f32) {
    (
        lesson::params::get(scene, lesson::ParamKind::LightAz).expect("a light"),
        lesson::params::get(scene, lesson::ParamKind::LightEl).expect("a light"),
    )
}

/// Dragging on the picture moves the light to where the pointer is on the
/// sphere; while the drag lasts the lab says so, and once it stops the
/// picture is the full-size render of the new scene.
#[test]
fn dragging_on_the_sphere_moves_the_light() {
    let (mut h, _log, lesson_scene) = at_scene();
    let rect = h.get_by_label(SCENE_IMAGE_LABEL).rect();
    let at = |u: f32, v: f32| rect.min + vec2(u * rect.width(), v * rect.height());
    let start = at(0.5, 0.5);
    h.hover_at(start);
    h.drag_at(start);
    h.run();
    // Up and to the right: the light follows, to the upper right, in front.
    let end = at(0.75, 0.3);
    for k in 1..=6 {
        let t = k as f32 / 6.0;
        h.hover_at(start + (end - start) * t);
        h.run();
    }
    assert!(h.state().dragging(), "a drag is under way");
    h.drop_at(end);
    h.run();
    assert!(!h.state().dragging(), "the drag ended");
    let scene = lab_scene(&h);
    let extent = f64::from(scene.camera.extent);
    let x = extent * (2.0 * 0.75 - 1.0);
    let y = extent * (1.0 - 2.0 * 0.3);
    let (az, el) = shadelab::app::light_toward(&lesson_scene, x, y).expect("finite");
    let (got_az, got_el) = light_az_el(&scene);
    // The pointer's last position to within a pixel of the picture.
    let pixel_deg = 2.0 * (extent as f32) / rect.width() * 57.3;
    assert!(
        (got_az - az).abs() < pixel_deg * 2.0 && (got_el - el).abs() < pixel_deg * 2.0,
        "light at ({got_az}, {got_el}), pointer says ({az}, {el})"
    );
    assert!(
        got_az > 0.0 && got_az < 90.0,
        "upper right: azimuth {got_az}"
    );
    assert!(got_el > 0.0, "in front: elevation {got_el}");
    assert_shows(&h, None, &Figure::Scene(scene));
}

/// Shift+arrow keys move the light as a drag would, by a fixed step.
#[test]
fn shift_arrows_move_the_light() {
    let (mut h, _log, lesson_scene) = at_scene();
    h.key_press_modifiers(egui::Modifiers::SHIFT, Key::ArrowRight);
    h.run();
    let scene = lab_scene(&h);
    let (az, el) = shadelab::app::turn_light(&lesson_scene, shadelab::gui::KEY_LIGHT_STEP, 0.0)
        .expect("a light");
    let (got_az, got_el) = light_az_el(&scene);
    assert!(
        (got_az - az).abs() < 0.01 && (got_el - el).abs() < 0.01,
        "light at ({got_az}, {got_el}), expected ({az}, {el})"
    );
    assert_ne!(light_az_el(&lesson_scene), (got_az, got_el), "it moved");
    assert_eq!(position(&h), (0, SCENE_STEP), "Shift+→ does not step");
}

/// The term switches and the model change what is rendered (the sliders
/// keep the student's values), and the picture follows.
#[test]
fn terms_and_model_switches_change_the_picture() {
    let (mut h, _log, lesson_scene) = at_scene();
    h.get_by_role_and_label(Role::CheckBox, "specular").click();
    h.run();
    let lab = h.state().lab().expect("started");
    assert!(!lab.terms().specular && lab.terms().diffuse && lab.terms().ambient);
    assert_eq!(
        lab.current_scene(),
        Some(&lesson_scene),
        "the scene itself is kept"
    );
    let shown = lab.shown_scene().expect("a scene step");
    assert_eq!(shown.material.specular_color, glam::Vec3::ZERO);
    assert_shows(&h, None, &Figure::Scene(shown));

    h.get_by_role_and_label(Role::RadioButton, "Phong").click();
    h.run();
    let lab = h.state().lab().expect("started");
    assert_eq!(
        lab.current_scene().expect("scene").model,
        shadelab::Model::Phong
    );
    assert_shows(&h, None, &Figure::Scene(lab.shown_scene().expect("scene")));

    click_button(&mut h, "Reset to the lesson's values");
    let lab = h.state().lab().expect("started");
    assert!(lab.terms().specular, "reset switches the terms back on");
    assert_eq!(lab.current_scene(), Some(&lesson_scene));
}

/// The exposure scales the radiance before it is clamped and encoded: the
/// texture is the renderer's film at that exposure. Its slider lines up
/// with the step's own.
#[test]
fn the_exposure_scales_what_is_shown() {
    let (mut h, _log, lesson_scene) = at_scene();
    let left = |label: &str| h.get_by_role_and_label(Role::Slider, label).rect().left();
    assert_eq!(left(EXPOSURE_LABEL), left("kd"), "the sliders' columns");
    h.get_by_role_and_label(Role::Slider, EXPOSURE_LABEL)
        .set_value_accesskit(2.0);
    h.run();
    let lab = h.state().lab().expect("started");
    assert_eq!(lab.exposure(), 2.0);
    assert_eq!(
        lab.current_scene(),
        Some(&lesson_scene),
        "the scene is not changed"
    );
    assert_shows_exposed(&h, None, &Figure::Scene(lesson_scene), 2.0);
}

/// The diagram beside the scene is drawn from the scene as it is now.
#[test]
fn the_diagram_beside_follows_the_scene() {
    let (mut h, _log, _) = at_scene();
    let lab = h.state().lab().expect("started");
    let beside = |lab: &shadelab::gui::Lab| {
        lesson::beside_figure(
            shadelab::render::slides::DiagramKind::Lobes,
            &lab.shown_scene().expect("scene"),
        )
    };
    assert_shows(&h, Some('+'), &beside(lab));
    h.get_by_role_and_label(Role::Slider, "kd")
        .set_value_accesskit(0.3);
    h.run();
    let lab = h.state().lab().expect("started");
    assert_shows(&h, Some('+'), &beside(lab));
}

/// A click on the sphere pins the inspector: the lecture's equation with
/// the point's numbers, and a button that copies it as text.
#[test]
fn a_click_pins_the_inspector_and_copy_copies_its_equation() {
    let (mut h, _log, lesson_scene) = at_scene();
    let rect = h.get_by_label(SCENE_IMAGE_LABEL).rect();
    let p = rect.min + vec2(0.4 * rect.width(), 0.4 * rect.height());
    h.hover_at(p);
    h.run();
    h.drag_at(p);
    h.run();
    h.drop_at(p);
    h.run();
    h.get_by_label_contains("At the pinned point");
    let extent = f64::from(lesson_scene.camera.extent);
    let (x, y) = (extent * (2.0 * 0.4 - 1.0), extent * (1.0 - 2.0 * 0.4));
    let found = shadelab::render::inspect::inspect(&lesson_scene, x, y).expect("on the sphere");
    let expected = found.equations();
    let shown: Vec<String> = h
        .get_all_by_label_contains("Lo =")
        .map(|n| n.value().unwrap_or_default())
        .collect();
    assert_eq!(
        shown.len(),
        expected.len(),
        "{shown:?} against {expected:?}"
    );
    // The symbolic form is the point's; the numbers are of the pixel the
    // click fell in, not exactly (x, y): compare their form.
    assert_eq!(shown[0], expected[0]);
    assert_eq!(
        shown[1].split('=').count(),
        expected[1].split('=').count(),
        "{} against {}",
        shown[1],
        expected[1]
    );
    h.get_by_role_and_label(Role::Button, "Copy").scroll_to_me();
    h.run();
    h.get_by_role_and_label(Role::Button, "Copy").click();
    // One frame: the copy is in the output of the frame that saw the click
    // (`run` would go on to frames with nothing to copy).
    h.step();
    let copied = h
        .output()
        .platform_output
        .commands
        .iter()
        .find_map(|c| match c {
            egui::OutputCommand::CopyText(t) => Some(t.clone()),
            _ => None,
        });
    let copied = copied.expect("the equation was copied");
    assert!(copied.contains("Lo ="), "{copied}");
    let _ = COPY_EQUATION_LABEL;
}

/// A reload with errors keeps the course and shows them, file:line:column;
/// a good one replaces it, the student staying where they were.
#[test]
fn a_failed_reload_shows_a_banner_and_a_good_one_keeps_the_place() {
    let (mut h, _log) = started_at(PICK_STEP);
    let bad = lesson::load_course(
        vec![("tiny.ron".into(), LESSON.replace("steps:", "stepz:"))],
        Assets::Embedded,
    )
    .expect_err("misspelt");
    h.state_mut().reload(Err(bad));
    h.run();
    h.get_by_label_contains("The lessons were not reloaded");
    h.get_by_label_contains("tiny.ron:");
    assert_eq!(position(&h), (0, PICK_STEP));
    let changed = LESSON.replace("Which is right?", "Which one is right?");
    let good =
        lesson::load_course(vec![("tiny.ron".into(), changed)], Assets::Embedded).expect("valid");
    h.state_mut().reload(Ok(good));
    h.run();
    assert!(h.state().banner().is_none());
    assert!(
        h.query_by_label_contains("The lessons were not reloaded")
            .is_none()
    );
    assert_eq!(
        position(&h),
        (0, PICK_STEP),
        "the student keeps their place"
    );
    h.get_by_label_contains("Which one is right?");
}

/// One step of every lesson of the built-in course, as the window draws it
/// (wgpu on the CPU adapter): its first scene step, else its first step
/// with a picture. `UPDATE_SNAPSHOTS=1 cargo test` accepts changes.
#[test]
fn snapshots_of_one_step_of_every_lesson() {
    let course = lesson::load_embedded().expect("the built-in course is valid");
    // One set of results for all the harnesses, so that every missing or
    // changed snapshot is reported (and updated) in one run.
    let mut results = egui_kittest::SnapshotResults::new();
    for l in &course.lessons {
        let step = l
            .steps
            .iter()
            .position(|s| matches!(s, Step::Scene { .. }))
            .or_else(|| {
                l.steps
                    .iter()
                    .position(|s| matches!(s, Step::Diagram { .. } | Step::Compare { .. }))
            })
            .unwrap_or(0);
        let log = SharedLog::default();
        let mut opts = options(course.clone(), Some("snapshot"), Some(step), &log);
        opts.lesson = Some(l.id.clone());
        let mut h = Harness::builder()
            .with_size(WINDOW)
            .allow_missing_glyphs()
            .build_ui_state(
                |ui, view: &mut CourseView| view.show(ui),
                CourseView::new(opts, None),
            );
        h.run();
        assert_eq!(h.state().lab().expect("started").position().1, step);
        h.snapshot(format!("lesson_{}", l.id));
        results.extend_harness(&mut h);
    }
    results.unwrap();
}

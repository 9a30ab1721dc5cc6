//! The terminal lab drawn into ratatui's `TestBackend` and driven by key
//! events, the way a student drives it in a terminal. Every session writes
//! a real participation log (a temporary file, opened with
//! `shadelab::log::open_log`), and the checks read back the lines it wrote.
//! Pictures are checked cell by cell against renders made here,
//! independently, with `lesson::render_figure`.

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::Terminal;
use ratatui::backend::TestBackend;
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier};
use shadelab::app::{Recorder, Term};
use shadelab::lesson::{self, Assets, Course, Figure, ParamKind, Step, params};
use shadelab::log::{AnswerValue, Event, EventKind, Grade, ParamValue};
use shadelab::render::slides::DiagramKind;
use shadelab::shade::az_el_to_dir;
use shadelab::tui::keys::{HELP, LIGHT_STEP_DEG};
use shadelab::tui::picture::{self, BESIDE, HALF_BLOCK, xterm256};
use shadelab::tui::{ColourMode, Item, LaunchOptions, TuiApp};
use shadelab::{Model, RenderSettings, Renderer};
use std::path::{Path, PathBuf};

/// A small course: a lesson with a step of each kind the keys drive, and a
/// second lesson for the list and for stepping past a lesson's end.
const TINY: &str = r#"(
    format_version: 1, id: "tiny", title: "Tiny lesson", summary: "For the terminal's tests.",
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
            overlays: [Vectors(x: 0.3, y: -0.2)],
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

const OTHER: &str = r#"(
    format_version: 1, id: "other", title: "Second lesson", summary: "After the first.",
    steps: [
        Diagram(title: "The rotated cube", caption: "Half the light.",
            diagram: (kind: Cube, angle_deg: 60.0)),
        Text(title: "A long read", paragraphs: [PARAGRAPHS]),
    ],
)"#;

const TEXT_STEP: usize = 0;
const SCENE_STEP: usize = 1;
const PICK_STEP: usize = 2;
const SEVERAL_STEP: usize = 3;
const NUMBER_STEP: usize = 4;

/// The long read's paragraphs: more than a screen holds.
const LONG_READ: usize = 30;

fn course() -> Course {
    let paragraphs: Vec<String> = (1..=LONG_READ)
        .map(|i| format!("\"Paragraph {i} of the long read.\""))
        .collect();
    let other = OTHER.replace("PARAGRAPHS", &paragraphs.join(", "));
    lesson::load_course(
        vec![
            ("tiny.ron".into(), TINY.into()),
            ("other.ron".into(), other),
        ],
        Assets::Embedded,
    )
    .expect("the test lessons are valid")
}

fn key(code: KeyCode) -> KeyEvent {
    KeyEvent::new(code, KeyModifiers::NONE)
}

fn shift(code: KeyCode) -> KeyEvent {
    KeyEvent::new(code, KeyModifiers::SHIFT)
}

fn ch(c: char) -> KeyEvent {
    if c.is_ascii_uppercase() {
        shift(KeyCode::Char(c))
    } else {
        key(KeyCode::Char(c))
    }
}

/// A terminal lab in a test terminal, with its log in a temporary folder.
struct Tui {
    app: TuiApp,
    term: Terminal<TestBackend>,
    log: PathBuf,
    _dir: tempfile::TempDir,
}

/// Launch options for the test course whose recorder is the log at `path`.
fn options(
    student: Option<&str>,
    lesson: Option<&str>,
    step: Option<usize>,
    path: &Path,
) -> LaunchOptions {
    let path = path.to_path_buf();
    LaunchOptions {
        student: student.map(str::to_string),
        course: course(),
        lesson: lesson.map(str::to_string),
        step,
        recorder: Box::new(move |id: &str| {
            let (writer, _recovery) =
                shadelab::log::open_log(&path, id).map_err(|e| e.to_string())?;
            Ok(Box::new(writer) as Box<dyn Recorder + Send>)
        }),
    }
}

impl Tui {
    /// The lab opened for "ada" at `step` of the first lesson, drawn at
    /// `w`×`h` cells.
    fn at(step: usize, (w, h): (u16, u16), colour: ColourMode) -> Self {
        let dir = tempfile::tempdir().expect("a temporary folder");
        let log = dir.path().join("ada.jsonl");
        let app = TuiApp::new(options(Some("ada"), None, Some(step), &log), None, colour);
        let mut t = Self {
            app,
            term: Terminal::new(TestBackend::new(w, h)).expect("a test terminal"),
            log,
            _dir: dir,
        };
        t.draw();
        assert_eq!(t.position(), (0, step));
        t
    }

    fn step(step: usize) -> Self {
        Self::at(step, (120, 40), ColourMode::TrueColor)
    }

    fn draw(&mut self) {
        let app = &mut self.app;
        self.term
            .draw(|f| shadelab::tui::draw(app, f))
            .expect("draws");
    }

    /// Presses the keys, drawing after each as the real loop does.
    fn press(&mut self, keys: &[KeyEvent]) {
        for k in keys {
            self.app.key(*k);
            self.draw();
        }
    }

    /// Types `s` key by key.
    fn type_keys(&mut self, s: &str) {
        let keys: Vec<KeyEvent> = s.chars().map(ch).collect();
        self.press(&keys);
    }

    fn buffer(&self) -> &Buffer {
        self.term.backend().buffer()
    }

    fn rows(&self) -> Vec<String> {
        rows(self.buffer())
    }

    fn screen(&self) -> String {
        self.rows().join("\n")
    }

    /// The last row: the status line.
    fn status(&self) -> String {
        self.rows().last().cloned().unwrap_or_default()
    }

    fn position(&self) -> (usize, usize) {
        self.app.lab().expect("the lab started").position()
    }

    fn value(&self, kind: ParamKind) -> f32 {
        let lab = self.app.lab().expect("started");
        params::get(lab.current_scene().expect("a scene step"), kind).expect("a parameter")
    }

    /// The events in the log file.
    fn events(&self) -> Vec<Event> {
        let (events, bad) = shadelab::log::read_log(&self.log).expect("the log reads");
        assert!(bad.is_empty(), "every line of the log is an event: {bad:?}");
        events.into_iter().map(|(_, e)| e).collect()
    }

    fn answers(&self) -> Vec<Event> {
        self.events()
            .into_iter()
            .filter(|e| e.event == EventKind::Answer)
            .collect()
    }

    fn step_views(&self) -> Vec<(String, usize)> {
        self.events()
            .into_iter()
            .filter(|e| e.event == EventKind::StepView)
            .map(|e| (e.lesson.unwrap_or_default(), e.step.unwrap_or(usize::MAX)))
            .collect()
    }

    #[track_caller]
    fn assert_shows(&self, text: &str) {
        let screen = self.screen();
        assert!(
            screen.contains(text),
            "'{text}' is not on the screen:\n{screen}"
        );
    }
}

fn rows(buf: &Buffer) -> Vec<String> {
    let a = buf.area;
    (a.y..a.bottom())
        .map(|y| (a.x..a.right()).map(|x| buf[(x, y)].symbol()).collect())
        .collect()
}

/// The cell (x, y) of the first occurrence of `text` on the screen.
fn find(buf: &Buffer, text: &str) -> Option<(u16, u16)> {
    for (y, row) in rows(buf).iter().enumerate() {
        if let Some(i) = row.find(text) {
            let x = row[..i].chars().count();
            return Some((u16::try_from(x).ok()?, u16::try_from(y).ok()?));
        }
    }
    None
}

/// `figure` rendered here at `side`² and encoded at `exposure`.
fn rendered(figure: &Figure, side: usize, exposure: f32) -> Vec<u8> {
    lesson::render_figure(
        figure,
        &RenderSettings::new(side, side),
        &mut Renderer::new(),
    )
    .expect("renders")
    .to_srgb8_rgba_exposed(exposure)
}

/// Asserts that `area` of the screen holds `rgba` (`side`² pixels) as half
/// blocks: each cell's foreground the upper pixel, its background the lower.
#[track_caller]
fn assert_half_blocks(buf: &Buffer, area: Rect, rgba: &[u8], colour: ColourMode) {
    let side = usize::from(area.width);
    assert_eq!(
        area.height,
        area.width / 2,
        "a square picture is W×W/2 cells"
    );
    assert_eq!(rgba.len(), side * side * 4);
    let px = |x: usize, y: usize| {
        let i = (y * side + x) * 4;
        colour.color([rgba[i], rgba[i + 1], rgba[i + 2]])
    };
    let mut differing = 0;
    for cy in 0..area.height {
        for cx in 0..area.width {
            let cell = &buf[(area.x + cx, area.y + cy)];
            let (x, y) = (usize::from(cx), 2 * usize::from(cy));
            assert_eq!(
                cell.symbol(),
                HALF_BLOCK,
                "cell ({cx}, {cy}) of the picture"
            );
            if (cell.fg, cell.bg) != (px(x, y), px(x, y + 1)) {
                differing += 1;
            }
        }
    }
    assert_eq!(differing, 0, "cells differing from the expected render");
}

/// The picture of the current scene step as the lab shows it (the
/// student's scene, the step's arrows drawn over it), compared with a
/// render made here at the size it was drawn.
#[track_caller]
fn assert_scene_drawn(t: &Tui, colour: ColourMode) -> Rect {
    let area = t.app.picture_area(None).expect("the scene is drawn");
    let lab = t.app.lab().expect("started");
    let scene = lab.shown_scene().expect("a scene step");
    let Step::Scene { overlays, .. } = lab.current_step() else {
        panic!("a scene step");
    };
    let side = usize::from(area.width);
    let film = lesson::render_figure(
        &Figure::Scene(scene.clone()),
        &RenderSettings::new(side, side),
        &mut Renderer::new(),
    )
    .expect("renders");
    let plain = film.to_srgb8_rgba_exposed(lab.exposure());
    let strokes = picture::arrow_strokes(&scene, overlays, side);
    let pixels = picture::encode(&film, lab.exposure(), &strokes);
    // Only the arrows differ from the render, each pixel in its arrow's
    // colour; the light's and others are there where the lesson puts
    // arrows.
    let arrows: Vec<[u8; 3]> = "NLVRH".chars().map(picture::arrow_colour).collect();
    let mut seen = Vec::new();
    for (p, q) in pixels.chunks_exact(4).zip(plain.chunks_exact(4)) {
        if p != q {
            let rgb = [p[0], p[1], p[2]];
            assert!(
                arrows.contains(&rgb),
                "a pixel of an arrow's colour: {rgb:?}"
            );
            seen.push(rgb);
        }
    }
    if !overlays.is_empty() {
        // (In a small picture later arrows may cover parts of earlier ones.)
        seen.sort_unstable();
        seen.dedup();
        assert!(
            seen.contains(&picture::arrow_colour('L')) && seen.len() >= 3,
            "the arrows are drawn: {seen:?}"
        );
    }
    assert_half_blocks(t.buffer(), area, &pixels, colour);
    area
}

#[test]
fn the_lesson_list_the_step_text_and_the_status_line_are_shown() {
    let t = Tui::step(TEXT_STEP);
    t.assert_shows(" Lessons ");
    t.assert_shows("1. Tiny lesson");
    t.assert_shows("2. Second lesson");
    t.assert_shows("Student: ada");
    t.assert_shows("0 of 3 questions answered");
    // The step: its heading and its paragraph, emphasis as italics.
    t.assert_shows("Start");
    t.assert_shows("The normal N points away from the surface.");
    let (x, y) = find(t.buffer(), "normal N").expect("the paragraph");
    assert!(
        t.buffer()[(x, y)].modifier.contains(Modifier::ITALIC),
        "*normal* is emphasised"
    );
    assert!(
        !t.buffer()[(x + 7, y)].modifier.contains(Modifier::ITALIC),
        "N is not"
    );
    // The current lesson is highlighted in the list, the other is not.
    let (x, y) = find(t.buffer(), "1. Tiny lesson").expect("listed");
    assert!(t.buffer()[(x, y)].modifier.contains(Modifier::REVERSED));
    let (x, y) = find(t.buffer(), "2. Second lesson").expect("listed");
    assert!(!t.buffer()[(x, y)].modifier.contains(Modifier::REVERSED));
    let status = t.status();
    assert!(status.contains("Step 1/5"), "{status}");
    assert!(status.contains("Log: saved"), "{status}");
    assert!(status.contains("? keys"), "{status}");
    // Opening the lab wrote its first lines.
    let kinds: Vec<EventKind> = t.events().iter().map(|e| e.event).collect();
    assert_eq!(
        kinds,
        [
            EventKind::SessionStart,
            EventKind::LessonOpen,
            EventKind::StepView
        ]
    );
    assert!(t.events().iter().all(|e| e.student == "ada"));
}

#[test]
fn the_scene_is_drawn_as_half_blocks_of_the_rendered_pixels() {
    let t = Tui::step(SCENE_STEP);
    let area = assert_scene_drawn(&t, ColourMode::TrueColor);
    assert!(
        area.width >= 36,
        "the picture takes a good part of the pane: {area:?}"
    );
    // The diagram beside it: the lobe of the scene's current shininess.
    let beside = t
        .app
        .picture_area(BESIDE)
        .expect("the diagram beside is drawn");
    assert!(beside.x > area.right(), "beside the picture, not over it");
    let scene = t
        .app
        .lab()
        .expect("started")
        .shown_scene()
        .expect("a scene");
    let lobes = lesson::beside_figure(DiagramKind::Lobes, &scene);
    assert_half_blocks(
        t.buffer(),
        beside,
        &rendered(&lobes, usize::from(beside.width), 1.0),
        ColourMode::TrueColor,
    );
    // Every control is listed beside the pictures with its value.
    for text in [
        "ka",
        "0.10",
        "kd",
        "0.70",
        "light azimuth",
        "ambient",
        "model",
        "exposure",
    ] {
        t.assert_shows(text);
    }
    t.assert_shows("Move ka.");
    // The arrows' colours are named beside the picture.
    let (x, y) = find(t.buffer(), "━ L light").expect("the arrows are named");
    let [r, g, b] = picture::arrow_colour('L');
    assert_eq!(t.buffer()[(x, y)].fg, Color::Rgb(r, g, b));
}

#[test]
fn without_truecolor_the_picture_uses_the_nearest_of_256_colours() {
    let t = Tui::at(SCENE_STEP, (120, 40), ColourMode::Indexed256);
    assert_scene_drawn(&t, ColourMode::Indexed256);
    let area = t.app.picture_area(None).expect("drawn");
    let centre = &t.buffer()[(area.x + area.width / 2, area.y + area.height / 2)];
    let Color::Indexed(i) = centre.fg else {
        panic!("a 256-colour cell, not {:?}", centre.fg);
    };
    // The lit centre of the sphere is not black.
    assert_ne!(i, xterm256(0, 0, 0));
}

#[test]
fn a_diagram_step_is_drawn_the_same_way() {
    let mut t = Tui::step(NUMBER_STEP);
    t.press(&[key(KeyCode::Right)]);
    assert_eq!(
        t.position(),
        (1, 0),
        "→ on the last step opens the next lesson"
    );
    let area = t.app.picture_area(None).expect("the diagram is drawn");
    let Some(Step::Diagram { diagram, scene, .. }) = t.app.lab().map(|l| l.current_step().clone())
    else {
        panic!("a diagram step");
    };
    let figure = Figure::Diagram { diagram, scene };
    assert_half_blocks(
        t.buffer(),
        area,
        &rendered(&figure, usize::from(area.width), 1.0),
        ColourMode::TrueColor,
    );
    t.assert_shows("Half the light.");
}

#[test]
fn a_resize_redraws_the_picture_to_fit_the_new_size() {
    let mut t = Tui::step(SCENE_STEP);
    let before = t.app.picture_area(None).expect("drawn");
    let renders = t.app.renders();
    // Drawing the same frame again renders nothing new.
    t.draw();
    assert_eq!(
        t.app.renders(),
        renders,
        "an unchanged picture is not rendered again"
    );

    t.term.backend_mut().resize(200, 60);
    t.draw();
    let bigger = assert_scene_drawn(&t, ColourMode::TrueColor);
    assert!(bigger.width > before.width, "{before:?} → {bigger:?}");
    assert!(t.app.renders() > renders, "the new size is rendered afresh");
    assert!(bigger.right() <= 200 && bigger.bottom() <= 60);
    assert_eq!(t.rows().len(), 60);
    assert!(
        t.status().contains("Log: saved"),
        "the status line is on the new last row"
    );

    // A narrow pane leaves the lesson list out and keeps the picture in it.
    t.term.backend_mut().resize(70, 30);
    t.draw();
    let small = assert_scene_drawn(&t, ColourMode::TrueColor);
    assert!(small.right() <= 70 && small.bottom() <= 30, "{small:?}");
    assert!(!t.screen().contains(" Lessons "), "no room for the list");
    // The status line shortens the names, keeps the selected control in
    // view and leaves a space before the log's state.
    let status = t.status();
    assert!(status.contains("Step 2/5"), "{status}");
    assert!(status.contains("▸ka 0.10"), "{status}");
    assert!(status.contains(" Log: saved"), "{status}");
    t.press(&[key(KeyCode::Tab); 7]);
    assert_eq!(t.app.selected_item(), Some(Item::Model));
    let status = t.status();
    assert!(
        status.contains("▸model"),
        "the selected control is shown: {status}"
    );
    assert!(status.contains('…'), "what is left out is marked: {status}");
    assert!(status.contains(" Log: saved"), "{status}");
}

#[test]
fn text_longer_than_the_pane_scrolls_and_says_so() {
    let mut t = Tui::step(NUMBER_STEP);
    t.press(&[key(KeyCode::Right), key(KeyCode::Right)]);
    assert_eq!(t.position(), (1, 1));
    t.assert_shows("Paragraph 1 of the long read.");
    t.assert_shows("↓ more below");
    let last = format!("Paragraph {LONG_READ} of the long read.");
    assert!(!t.screen().contains(&last));
    t.press(&[key(KeyCode::Down), key(KeyCode::Down)]);
    assert!(!t.screen().contains("A long read"), "↓ scrolls the text");
    t.press(&[key(KeyCode::End)]);
    t.assert_shows(&last);
    t.assert_shows("↑ more above");
    assert!(!t.screen().contains("↓ more below"));
    t.press(&[key(KeyCode::Up)]);
    t.assert_shows("↓ more below");
    t.assert_shows("↑ more above");
    t.press(&[key(KeyCode::Home)]);
    t.assert_shows("A long read");
    assert!(!t.screen().contains("↑ more above"));
    // A step whose text fits says nothing.
    t.press(&[key(KeyCode::Left)]);
    assert!(!t.screen().contains("more below") && !t.screen().contains("more above"));
}

#[test]
fn tab_selects_a_control_and_the_keys_change_it_by_small_and_big_steps() {
    let mut t = Tui::step(SCENE_STEP);
    assert_eq!(t.app.selected_item(), Some(Item::Param(ParamKind::Ka)));
    let ka = |t: &Tui| (t.value(ParamKind::Ka) * 100.0).round() / 100.0;
    assert_eq!(ka(&t), 0.1);
    for (k, want) in [
        (ch('+'), 0.15),
        (ch('-'), 0.10),
        (ch('l'), 0.15),
        (ch('h'), 0.10),
        (key(KeyCode::PageUp), 0.60),
        (key(KeyCode::PageDown), 0.10),
        (ch('L'), 0.60),
        (ch('='), 0.65),
        (ch('H'), 0.15),
        (ch('h'), 0.10),
        (ch('h'), 0.05),
        (ch('h'), 0.0),
        (ch('h'), 0.0),
    ] {
        t.press(&[k]);
        assert_eq!(ka(&t), want, "after {k:?}");
    }
    t.press(&[key(KeyCode::PageUp), ch('+')]);
    assert!(
        t.status().contains("ka 0.55"),
        "the status line shows it: {}",
        t.status()
    );

    // Tab goes on to kd, Shift-Tab back; + changes only the selected one.
    t.press(&[key(KeyCode::Tab)]);
    assert_eq!(t.app.selected_item(), Some(Item::Param(ParamKind::Kd)));
    t.press(&[ch('+')]);
    assert_eq!((t.value(ParamKind::Kd) * 100.0).round(), 75.0);
    assert_eq!(ka(&t), 0.55);
    t.press(&[key(KeyCode::BackTab)]);
    assert_eq!(t.app.selected_item(), Some(Item::Param(ParamKind::Ka)));

    // The switches: a term on and off, the model in the lecture's order.
    t.press(&[key(KeyCode::Tab); 4]);
    assert_eq!(t.app.selected_item(), Some(Item::Term(Term::Ambient)));
    t.press(&[ch('+')]);
    assert!(!t.app.lab().expect("started").terms().get(Term::Ambient));
    // (At 120 columns the status line uses the short names.)
    assert!(t.status().contains("amb off"), "{}", t.status());
    t.press(&[ch('-')]);
    assert!(t.app.lab().expect("started").terms().get(Term::Ambient));
    t.press(&[key(KeyCode::Tab); 3]);
    assert_eq!(t.app.selected_item(), Some(Item::Model));
    let model = |t: &Tui| t.app.lab().and_then(|l| l.current_scene()).map(|s| s.model);
    let first = model(&t).expect("a model");
    t.press(&[ch('+')]);
    let second = model(&t).expect("a model");
    assert_ne!(first, second);
    t.press(&[ch('-')]);
    assert_eq!(model(&t), Some(first));
    assert!(Model::ALL.contains(&second));

    // Exposure, by thirds of a stop.
    t.press(&[key(KeyCode::Tab)]);
    assert_eq!(t.app.selected_item(), Some(Item::Exposure));
    t.press(&[ch('+'), ch('+'), ch('+')]);
    let e = t.app.lab().expect("started").exposure();
    assert!(
        (e - 2.0).abs() < 1e-4,
        "three thirds of a stop double it: {e}"
    );
    // The picture follows the exposure.
    assert_scene_drawn(&t, ColourMode::TrueColor);
    // Tab wraps around to the first control.
    t.press(&[key(KeyCode::Tab)]);
    assert_eq!(t.app.selected_item(), Some(Item::Param(ParamKind::Ka)));

    // r puts the scene back to the lesson's values.
    t.press(&[ch('r')]);
    assert_eq!(ka(&t), 0.1);

    // What was set is in the log with the next answer.
    t.press(&[ch('+'), key(KeyCode::Right), ch('b'), key(KeyCode::Enter)]);
    let answers = t.answers();
    assert_eq!(answers.len(), 1);
    let p = answers[0].params.as_ref().expect("the scene's parameters");
    let logged = |name: &str| match p.get(name) {
        Some(ParamValue::Number(v)) => *v,
        other => panic!("{name} is logged as a number: {other:?}"),
    };
    assert!((logged("ka") - 0.15).abs() < 1e-6, "ka {}", logged("ka"));
    assert!((logged("kd") - 0.7).abs() < 1e-6, "kd {}", logged("kd"));
}

#[test]
fn shift_arrows_and_the_plain_keys_move_the_light_as_seen_in_the_picture() {
    let light = |t: &Tui| {
        let az = t.value(ParamKind::LightAz);
        let el = t.value(ParamKind::LightEl);
        az_el_to_dir(az, el).as_dvec3()
    };
    let frame = |t: &Tui| {
        let lab = t.app.lab().expect("started");
        lab.current_scene().expect("a scene").camera.frame(1.0)
    };
    let mut shifted = Tui::step(SCENE_STEP);
    let mut plain = Tui::step(SCENE_STEP);
    let f = frame(&shifted);
    for (s, p, right, up) in [
        (KeyCode::Right, 'k', 1.0, 0.0),
        (KeyCode::Left, 'j', -1.0, 0.0),
        (KeyCode::Up, 'i', 0.0, 1.0),
        (KeyCode::Down, 'm', 0.0, -1.0),
    ] {
        let before = light(&shifted);
        shifted.press(&[shift(s)]);
        plain.press(&[ch(p)]);
        let after = light(&shifted);
        let turned = before.angle_between(after).to_degrees();
        assert!(
            (turned - f64::from(LIGHT_STEP_DEG)).abs() < 1.5,
            "Shift+{s:?} turns the light by about {LIGHT_STEP_DEG}°: {turned}°"
        );
        let moved = after - before;
        assert!(
            moved.dot(f.right) * right >= 0.0 && moved.dot(f.up) * up >= 0.0,
            "Shift+{s:?} moves the light the way the arrow points: {moved}"
        );
        assert!(
            moved.dot(f.right).abs() * right.abs() + moved.dot(f.up).abs() * up.abs()
                > 0.5 * moved.length(),
            "mostly along the arrow: {moved}"
        );
        assert_eq!(
            (
                plain.value(ParamKind::LightAz),
                plain.value(ParamKind::LightEl)
            ),
            (
                shifted.value(ParamKind::LightAz),
                shifted.value(ParamKind::LightEl)
            ),
            "'{p}' does what Shift+{s:?} does"
        );
    }
    assert_eq!(
        shifted.position(),
        (0, SCENE_STEP),
        "Shift+arrows do not step"
    );
    assert_scene_drawn(&shifted, ColourMode::TrueColor);
    // The status line shows the light's new values.
    let az = format!("light az {:.0}°", shifted.value(ParamKind::LightAz));
    assert!(
        shifted.status().contains(&az),
        "{az} in {}",
        shifted.status()
    );

    // Off a scene step the light keys change nothing and say why.
    let mut t = Tui::step(TEXT_STEP);
    t.press(&[shift(KeyCode::Right), ch('k')]);
    assert_eq!(t.position(), (0, TEXT_STEP));
    assert!(
        t.app.note().is_some_and(|n| n.contains("light")),
        "{:?}",
        t.app.note()
    );
}

#[test]
fn arrows_and_n_p_step_through_the_lessons() {
    let mut t = Tui::step(TEXT_STEP);
    t.press(&[key(KeyCode::Right)]);
    assert_eq!(t.position(), (0, 1));
    t.press(&[ch('n')]);
    assert_eq!(t.position(), (0, 2));
    t.assert_shows("Which is right?");
    t.press(&[key(KeyCode::Left)]);
    assert_eq!(t.position(), (0, 1));
    t.press(&[ch('p')]);
    assert_eq!(t.position(), (0, 0));
    t.press(&[ch('p')]);
    assert_eq!(t.position(), (0, 0), "nothing before the first step");
    t.press(&[ch(']')]);
    assert_eq!(t.position(), (1, 0));
    t.assert_shows("Second lesson · step 1 of 2");
    t.press(&[ch('['), ch('n'), ch('n'), ch('n'), ch('n'), ch('n')]);
    assert_eq!(
        t.position(),
        (1, 0),
        "n on the last step goes on to the next lesson"
    );
    t.press(&[ch('n'), ch('n')]);
    assert_eq!(t.position(), (1, 1), "nothing after the course's last step");
    assert_eq!(
        t.step_views(),
        [
            ("tiny".into(), 0),
            ("tiny".into(), 1),
            ("tiny".into(), 2),
            ("tiny".into(), 1),
            ("tiny".into(), 0),
            ("other".into(), 0),
            ("tiny".into(), 0),
            ("tiny".into(), 1),
            ("tiny".into(), 2),
            ("tiny".into(), 3),
            ("tiny".into(), 4),
            ("other".into(), 0),
            ("other".into(), 1),
        ]
    );
    let opened: Vec<String> = t
        .events()
        .into_iter()
        .filter(|e| e.event == EventKind::LessonOpen)
        .filter_map(|e| e.lesson)
        .collect();
    assert_eq!(opened, ["tiny", "other", "tiny", "other"]);
}

#[test]
fn digits_or_letters_choose_and_enter_submits() {
    let mut t = Tui::step(PICK_STEP);
    // The hints name the keys of this question's three choices.
    t.assert_shows("Pick one (keys 1–3 or a–c), then submit (Enter).");
    t.assert_shows("1–3 or a–c pick · Enter submits");
    let selection = |t: &Tui| {
        let lab = t.app.lab().expect("started");
        lab.current_question()
            .expect("a question")
            .selection
            .clone()
    };
    t.press(&[ch('1')]);
    assert_eq!(selection(&t), [0]);
    t.assert_shows("(●) A. one");
    t.press(&[ch('c')]);
    assert_eq!(
        selection(&t),
        [2],
        "one answer: a new pick replaces the old"
    );
    t.press(&[key(KeyCode::Enter)]);
    t.assert_shows("Not right.");
    t.assert_shows("You may try again");
    t.press(&[ch('2'), key(KeyCode::Enter)]);
    t.assert_shows("Right.");
    t.assert_shows("B: Right: two it is.");
    assert!(
        t.screen().contains("1 of 3 questions answered"),
        "the header counts it"
    );

    // Several right answers: keys toggle.
    t.press(&[key(KeyCode::Right), ch('a'), ch('3'), ch('2'), ch('b')]);
    assert_eq!(t.position(), (0, SEVERAL_STEP));
    assert_eq!(selection(&t), [0, 2]);
    t.assert_shows("[x] A. 2");
    t.assert_shows("[ ] B. 3");
    t.press(&[key(KeyCode::Enter)]);
    t.assert_shows("Right.");

    // A number: typed with either decimal mark; Backspace corrects.
    t.press(&[key(KeyCode::Right)]);
    assert_eq!(t.position(), (0, NUMBER_STEP));
    t.type_keys("0,7");
    t.press(&[key(KeyCode::Backspace)]);
    t.type_keys("5");
    t.assert_shows("Your answer: 0,5");
    t.press(&[key(KeyCode::Enter)]);
    t.assert_shows("Right.");
    t.assert_shows("The answer is 0.5");

    let answers: Vec<(String, AnswerValue, Grade<bool>, u32)> = t
        .answers()
        .into_iter()
        .map(|e| {
            (
                e.question.expect("a question"),
                e.answer.expect("an answer"),
                e.correct,
                e.attempt.expect("an attempt"),
            )
        })
        .collect();
    let labels = |l: &[&str]| AnswerValue::Labels(l.iter().map(|s| s.to_string()).collect());
    assert_eq!(
        answers,
        [
            ("pick".into(), labels(&["C"]), Grade::Value(false), 1),
            ("pick".into(), labels(&["B"]), Grade::Value(true), 2),
            ("several".into(), labels(&["A", "C"]), Grade::Value(true), 1),
            (
                "half".into(),
                AnswerValue::Number(0.5),
                Grade::Value(true),
                1
            ),
        ]
    );
    assert!(
        t.screen().contains("3 of 3 questions answered"),
        "{}",
        t.rows()[0]
    );
}

#[test]
fn enter_without_a_choice_submits_nothing() {
    let mut t = Tui::step(PICK_STEP);
    t.press(&[key(KeyCode::Enter)]);
    assert!(t.answers().is_empty(), "{:?}", t.answers());
    t.press(&[ch('7'), ch('g')]);
    let lab = t.app.lab().expect("started");
    assert!(
        lab.current_question()
            .expect("a question")
            .selection
            .is_empty()
    );
}

#[test]
fn question_mark_lists_every_key_and_any_key_closes_the_list() {
    let mut t = Tui::step(SCENE_STEP);
    t.press(&[ch('?')]);
    assert!(t.app.help_shown());
    let list = help_box(&t).expect("the list of keys is shown");
    for (keys, what) in HELP {
        assert!(list.contains(keys), "'{keys}' is listed:\n{list}");
        for word in what.split_whitespace() {
            assert!(
                list.contains(word),
                "'{word}' of \"{what}\" is listed:\n{list}"
            );
        }
    }
    assert!(list.contains("Any key closes this list."), "{list}");
    // The key that closes the list does nothing else.
    t.press(&[ch('n')]);
    assert!(!t.app.help_shown());
    assert_eq!(t.position(), (0, SCENE_STEP));
    assert!(help_box(&t).is_none());
    // In a classic 80×24 terminal the whole list still fits.
    t.term.backend_mut().resize(80, 24);
    t.press(&[ch('?')]);
    let list = help_box(&t).expect("the list of keys is shown");
    for (keys, _) in HELP {
        assert!(list.contains(keys), "'{keys}' is listed at 80×24:\n{list}");
    }
    assert!(list.contains("Any key closes this list."), "{list}");
}

/// The text inside the bordered " Keys " box, row by row, if it is shown.
fn help_box(t: &Tui) -> Option<String> {
    let rows = t.rows();
    let top = rows.iter().position(|r| r.contains("┌ Keys "))?;
    let left = rows[top].chars().position(|c| c == '┌')?;
    let right = rows[top].chars().position(|c| c == '┐')?;
    let inside: Vec<String> = rows[top + 1..]
        .iter()
        .take_while(|r| r.chars().nth(left) != Some('└'))
        .map(|r| r.chars().skip(left + 1).take(right - left - 1).collect())
        .collect();
    Some(inside.join("\n"))
}

#[test]
fn the_status_line_shows_when_the_log_cannot_be_written() {
    /// A recorder whose disk is full: every event is held.
    struct Full(usize);
    impl Recorder for Full {
        fn record(&mut self, _event: Event) -> Result<(), String> {
            self.0 += 1;
            Err("the disk is full".into())
        }
        fn has_unsaved(&self) -> bool {
            self.0 > 0
        }
    }
    let mut opts = options(Some("ada"), None, Some(PICK_STEP), Path::new("unused"));
    opts.recorder = Box::new(|_| Ok(Box::new(Full(0)) as Box<dyn Recorder + Send>));
    let app = TuiApp::new(opts, None, ColourMode::TrueColor);
    let dir = tempfile::tempdir().expect("a temporary folder");
    let mut t = Tui {
        app,
        term: Terminal::new(TestBackend::new(120, 40)).expect("a test terminal"),
        log: dir.path().join("none"),
        _dir: dir,
    };
    t.draw();
    assert!(t.status().contains("Log: not saved"), "{}", t.status());
    t.press(&[ch('b'), key(KeyCode::Enter)]);
    t.assert_shows("Right.");
    t.assert_shows("not saved yet");
    // q warns first; a second q quits anyway.
    t.press(&[ch('q')]);
    assert!(!t.app.exit_requested());
    assert!(
        t.app.note().is_some_and(|n| n.contains("q again")),
        "{:?}",
        t.app.note()
    );
    t.press(&[ch('q')]);
    assert!(t.app.exit_requested());
}

#[test]
fn q_ends_the_session_in_the_log() {
    let mut t = Tui::step(TEXT_STEP);
    t.press(&[ch('q')]);
    assert!(t.app.exit_requested());
    let last = t.events().last().map(|e| e.event);
    assert_eq!(last, Some(EventKind::SessionEnd));
    let ctrl_c = KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL);
    let mut t = Tui::step(PICK_STEP);
    t.press(&[ctrl_c]);
    assert!(
        t.app.exit_requested(),
        "Ctrl-C quits (raw mode delivers it as a key)"
    );
    assert_eq!(
        t.events().last().map(|e| e.event),
        Some(EventKind::SessionEnd)
    );
}

#[test]
fn without_a_student_the_identity_screen_asks_and_enter_starts() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let log = dir.path().join("log.jsonl");
    let app = TuiApp::new(
        options(None, Some("other"), None, &log),
        Some("last".into()),
        ColourMode::TrueColor,
    );
    let mut t = Tui {
        app,
        term: Terminal::new(TestBackend::new(100, 30)).expect("a test terminal"),
        log,
        _dir: dir,
    };
    t.draw();
    t.assert_shows("Who is working?");
    t.assert_shows("Student id: last");
    assert!(t.app.lab().is_none());
    assert!(
        !t.log.exists(),
        "nothing is logged before the student starts"
    );
    t.press(&[key(KeyCode::Backspace); 4]);
    t.type_keys("grace");
    t.press(&[key(KeyCode::Enter)]);
    let lab = t.app.lab().expect("Enter starts");
    assert_eq!(lab.student(), "grace");
    assert_eq!(lab.position(), (1, 0), "--lesson other");
    assert!(t.events().iter().all(|e| e.student == "grace"));
    t.assert_shows("Student: grace");
}

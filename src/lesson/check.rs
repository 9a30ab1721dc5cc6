//! Loading a course and the checks a lesson must pass after parsing, each
//! reported with the lesson id and step.

use super::load::{LessonError, parse};
use super::params;
use super::schema::{
    Answer, Control, FORMAT_VERSION, Figure, Generator, LABELS, Lesson, Overlay, Question, Step,
    Tolerance,
};
use crate::render::mesh::MeshKind;
use crate::render::slides::{self, DiagramKind, DiagramRequest};
use crate::render::{HIGH_POLY, Scene};
use crate::shade::Light;
use std::collections::HashSet;
use std::path::{Component, Path, PathBuf};

/// Largest sane texture, a side in pixels.
pub const MAX_ASSET_SIDE: u32 = 4096;

/// Where a course's assets live.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Assets {
    /// The embedded course: the textures built into the binary.
    Embedded,
    /// An instructor's course: its `assets/` folder.
    Dir(PathBuf),
}

/// A loaded course: its lessons, each with the file it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Course {
    pub lessons: Vec<Lesson>,
    pub files: Vec<String>,
    pub assets: Assets,
    /// Each lesson's [`super::lesson_hash`], taken as written (before asset
    /// names are resolved to this machine's paths), so it is the same
    /// wherever the course lies.
    pub hashes: Vec<String>,
    /// An exam bundle (its folder holds [`EXAM_MARKER`]): the lessons carry
    /// no answers, and the lab records answers ungraded, for the answer key.
    pub exam: bool,
}

/// The note `shadelab exam` leaves in a student's copy of a course.
pub const EXAM_MARKER: &str = "EXAM.txt";

impl Course {
    /// The lesson with this id.
    #[must_use]
    pub fn lesson(&self, id: &str) -> Option<&Lesson> {
        self.lessons.iter().find(|l| l.id == id)
    }
}

/// The course built into the binary.
pub fn load_embedded() -> Result<Course, Vec<LessonError>> {
    let sources = super::LESSON_FILES
        .iter()
        .map(|&(name, text)| (format!("lessons/{name}"), text.to_string()))
        .collect();
    load_course(sources, Assets::Embedded)
}

/// The lesson files of a course folder: its `*.ron`, in file-name order;
/// the message says what is wrong (unreadable, or no lessons).
pub fn lesson_files(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let rd = std::fs::read_dir(dir).map_err(|e| format!("cannot read the folder: {e}"))?;
    let mut paths: Vec<PathBuf> = rd
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    paths.sort();
    if paths.is_empty() {
        return Err("expected lesson files (*.ron) in the folder; found none".into());
    }
    Ok(paths)
}

/// An instructor's course: every `*.ron` in `dir`, in file-name order;
/// assets in `dir/assets`, or `dir/../assets` (this repository's layout).
/// A folder holding [`EXAM_MARKER`] is read as an exam copy.
pub fn load_dir(dir: &Path) -> Result<Course, Vec<LessonError>> {
    let err = |m: String| {
        vec![LessonError {
            file: dir.display().to_string(),
            line: None,
            column: None,
            lesson: None,
            step: None,
            message: m,
        }]
    };
    let paths = lesson_files(dir).map_err(err)?;
    if dir.join(EXAM_MARKER).is_file() {
        let mut sources = Vec::new();
        for p in &paths {
            let text = std::fs::read_to_string(p)
                .map_err(|e| err(format!("cannot read {}: {e}", p.display())))?;
            sources.push((p.display().to_string(), text));
        }
        return load_course_as(sources, assets_for(dir), true);
    }
    load_files(&paths)
}

/// The course's assets folder for lesson files in `dir`: `dir/assets`, or
/// `dir/../assets` (this repository's layout).
#[must_use]
pub fn assets_for(dir: &Path) -> Assets {
    let own = dir.join("assets");
    if own.is_dir() {
        return Assets::Dir(own);
    }
    match dir.parent().map(|p| p.join("assets")) {
        Some(up) if up.is_dir() => Assets::Dir(up),
        _ => Assets::Dir(own),
    }
}

/// Lesson files given one by one (`shadelab check FILE…`); a folder stands
/// for its `*.ron` files.
pub fn load_files(paths: &[PathBuf]) -> Result<Course, Vec<LessonError>> {
    let mut sources = Vec::new();
    let mut errors = Vec::new();
    let mut assets = None;
    for p in paths {
        if p.is_dir() {
            match load_dir(p) {
                Ok(c) => {
                    for (l, f) in c.lessons.into_iter().zip(c.files) {
                        sources.push((f, ron_of(&l)));
                    }
                    assets.get_or_insert(c.assets);
                }
                Err(e) => errors.extend(e),
            }
            continue;
        }
        match std::fs::read_to_string(p) {
            Ok(text) => {
                let dir = p.parent().unwrap_or(Path::new("."));
                assets.get_or_insert_with(|| assets_for(dir));
                sources.push((p.display().to_string(), text));
            }
            Err(e) => errors.push(LessonError {
                file: p.display().to_string(),
                line: None,
                column: None,
                lesson: None,
                step: None,
                message: format!("cannot read the file: {e}"),
            }),
        }
    }
    let course = load_course(sources, assets.unwrap_or(Assets::Embedded));
    match (course, errors.is_empty()) {
        (Ok(c), true) => Ok(c),
        (Ok(_), false) => Err(errors),
        (Err(e), _) => {
            errors.extend(e);
            Err(errors)
        }
    }
}

/// A lesson written back as RON (used to pass an already-loaded folder on).
fn ron_of(lesson: &Lesson) -> String {
    ron::ser::to_string(lesson).unwrap_or_default()
}

/// Parses and checks every source; all problems of all lessons, or the course.
pub fn load_course(
    sources: Vec<(String, String)>,
    assets: Assets,
) -> Result<Course, Vec<LessonError>> {
    load_course_as(sources, assets, false)
}

/// [`load_course`], for an exam bundle when `exam`: questions without keys
/// or explanations are expected there.
pub fn load_course_as(
    sources: Vec<(String, String)>,
    assets: Assets,
    exam: bool,
) -> Result<Course, Vec<LessonError>> {
    let mut lessons = Vec::new();
    let mut files = Vec::new();
    let mut hashes = Vec::new();
    let mut errors = Vec::new();
    for (file, text) in sources {
        match parse(&text, &file) {
            Ok(mut lesson) => {
                let found = check_lesson(&lesson, &file, &assets);
                errors.extend(
                    found
                        .into_iter()
                        .filter(|e| !(exam && is_answer_problem(&e.message))),
                );
                hashes.push(super::lesson_hash(&lesson));
                if let Assets::Dir(dir) = &assets {
                    locate_assets(&mut lesson, dir);
                }
                lessons.push(lesson);
                files.push(file);
            }
            Err(e) => errors.push(e),
        }
    }
    let mut seen = HashSet::new();
    for (l, f) in lessons.iter().zip(&files) {
        if !seen.insert(l.id.clone()) {
            errors.push(LessonError {
                file: f.clone(),
                line: None,
                column: None,
                lesson: Some(l.id.clone()),
                step: None,
                message: "duplicate lesson id: another file of the course has the same id".into(),
            });
        }
    }
    if errors.is_empty() {
        Ok(Course {
            lessons,
            files,
            assets,
            hashes,
            exam,
        })
    } else {
        Err(errors)
    }
}

/// [`check_lesson`] for a lesson of an exam copy when `exam`: its missing
/// keys, explanations and numeric answers are expected.
#[must_use]
pub fn check_lesson_as(
    lesson: &Lesson,
    file: &str,
    assets: &Assets,
    exam: bool,
) -> Vec<LessonError> {
    check_lesson(lesson, file, assets)
        .into_iter()
        .filter(|e| !(exam && is_answer_problem(&e.message)))
        .collect()
}

/// The checks an exam copy fails by design: it has no keys, no
/// explanations, no numeric answers.
fn is_answer_problem(message: &str) -> bool {
    message.contains("key: expected the label")
        || message.contains("expected an explanation")
        || message.contains("explanation: expected one")
        || message.contains("of the value 0 accepts only exactly 0")
}

/// Every scene of a lesson, mutably.
fn scenes_mut(lesson: &mut Lesson) -> Vec<&mut Scene> {
    let mut out = Vec::new();
    fn fig(f: &mut Figure) -> Option<&mut Scene> {
        match f {
            Figure::Scene(s) => Some(s),
            Figure::Diagram { scene, .. } => scene.as_mut(),
        }
    }
    for step in &mut lesson.steps {
        match step {
            Step::Scene { scene, .. } => out.push(scene),
            Step::Diagram { scene, .. } => out.extend(scene.as_mut()),
            Step::Compare { panels, .. } => {
                out.extend(panels.iter_mut().filter_map(|p| fig(&mut p.figure)))
            }
            Step::Question(q) => {
                out.extend(q.figure.as_mut().and_then(fig));
                match &mut q.answer {
                    Answer::Choices { choices, .. } => {
                        out.extend(
                            choices
                                .iter_mut()
                                .filter_map(|c| c.figure.as_mut().and_then(fig)),
                        );
                    }
                    Answer::Generated(Generator::CoefficientsV1 { scene, .. }) => out.push(scene),
                    Answer::Numeric { .. } => {}
                }
            }
            Step::Text { .. } | Step::Code { .. } => {}
        }
    }
    out
}

/// The asset names a scene uses.
fn asset_names(scene: &Scene) -> Vec<&str> {
    let o = &scene.object;
    let mut v = Vec::new();
    if let Some(b) = &o.bump
        && b.source.to_ascii_lowercase().ends_with(".png")
    {
        v.push(b.source.as_str());
    }
    if let Some(n) = &o.normal_map
        && n.file != HIGH_POLY
    {
        v.push(n.file.as_str());
    }
    v.extend(o.texture.as_deref());
    v
}

/// Points an instructor's asset names at their files.
pub fn locate_assets(lesson: &mut Lesson, dir: &Path) {
    for scene in scenes_mut(lesson) {
        let o = &mut scene.object;
        let at = |name: &mut String| {
            let p = dir.join(&*name);
            if p.is_file() {
                *name = p.display().to_string();
            }
        };
        if let Some(b) = &mut o.bump
            && b.source.to_ascii_lowercase().ends_with(".png")
        {
            at(&mut b.source);
        }
        if let Some(n) = &mut o.normal_map
            && n.file != HIGH_POLY
        {
            at(&mut n.file);
        }
        if let Some(t) = &mut o.texture {
            at(t);
        }
    }
}

/// Checks an asset name: relative, inside the assets folder, present, of a
/// sane size.
fn check_asset(name: &str, assets: &Assets) -> Result<(), String> {
    let p = Path::new(name);
    if p.is_absolute() || p.components().any(|c| !matches!(c, Component::Normal(_))) {
        return Err(format!(
            "asset '{name}': expected a path relative to the course's assets/ folder, without '..' or a leading '/'"
        ));
    }
    let dims = match assets {
        Assets::Embedded => {
            let bytes = super::embedded_asset(p)
                .ok_or_else(|| format!("asset '{name}' does not exist in the course's assets/"))?;
            image::ImageReader::new(std::io::Cursor::new(bytes))
                .with_guessed_format()
                .map_err(|e| e.to_string())?
                .into_dimensions()
                .map_err(|e| format!("asset '{name}': {e}"))?
        }
        Assets::Dir(dir) => {
            let full = dir.join(p);
            if !full.is_file() {
                return Err(format!(
                    "asset '{name}' does not exist in {}",
                    dir.display()
                ));
            }
            image::image_dimensions(&full).map_err(|e| format!("asset '{name}': {e}"))?
        }
    };
    if dims.0 > MAX_ASSET_SIDE || dims.1 > MAX_ASSET_SIDE {
        return Err(format!(
            "asset '{name}' is {}×{}: expected at most {MAX_ASSET_SIDE} pixels a side",
            dims.0, dims.1
        ));
    }
    Ok(())
}

fn valid_id(id: &str) -> bool {
    !id.is_empty()
        && id
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '_')
}

/// The checks after parsing. Every message names what is wrong and what was
/// expected; each error carries the lesson id and the step index.
#[must_use]
pub fn check_lesson(lesson: &Lesson, file: &str, assets: &Assets) -> Vec<LessonError> {
    let mut errors = Vec::new();
    let mut at = |step: Option<usize>, message: String| {
        errors.push(LessonError {
            file: file.to_string(),
            line: None,
            column: None,
            lesson: Some(lesson.id.clone()),
            step,
            message,
        });
    };
    if lesson.format_version != FORMAT_VERSION {
        at(
            None,
            format!(
                "format_version: this lab reads version {FORMAT_VERSION}, got {}",
                lesson.format_version
            ),
        );
    }
    if !valid_id(&lesson.id) {
        at(
            None,
            format!(
                "id '{}': expected lowercase letters, digits, '-' or '_'",
                lesson.id
            ),
        );
    }
    if lesson.title.trim().is_empty() {
        at(None, "title: expected a non-empty title".into());
    }
    if lesson.steps.is_empty() {
        at(None, "steps: expected at least one step".into());
    }
    let mut ids = HashSet::new();
    for (i, step) in lesson.steps.iter().enumerate() {
        let s = Some(i);
        let scene_problems =
            |scene: &Scene, what: &str, at: &mut dyn FnMut(Option<usize>, String)| {
                // The loader normalises directions; only a zero one is left.
                let zero = scene.lights.iter().enumerate().find_map(|(k, l)| match *l {
                    Light::Directional { direction, .. } | Light::Spot { direction, .. }
                        if direction == glam::Vec3::ZERO =>
                    {
                        Some(k + 1)
                    }
                    _ => None,
                });
                if let Some(k) = zero {
                    at(
                        s,
                        format!(
                            "{what}: light {k}: direction (0, 0, 0) is zero; expected a non-zero vector (toward the light, or a spot's axis)"
                        ),
                    );
                } else if let Err(e) = scene.validate() {
                    at(s, format!("{what}: {e}"));
                }
                for name in asset_names(scene) {
                    if let Err(e) = check_asset(name, assets) {
                        at(s, format!("{what}: {e}"));
                    }
                }
                if let Some(m) = &scene.object.mesh
                    && let Err(e) = m.mesh.parse::<MeshKind>()
                {
                    at(s, format!("{what}: {e}"));
                }
                if let Some(b) = &scene.object.bump
                    && !b.source.to_ascii_lowercase().ends_with(".png")
                    && !["bumps", "ridges", "noise"]
                        .contains(&b.source.trim().to_ascii_lowercase().as_str())
                {
                    at(
                        s,
                        format!(
                            "{what}: bump source '{}': expected bumps, ridges, noise or a .png under assets/",
                            b.source
                        ),
                    );
                }
            };
        let diagram_problems =
            |d: &DiagramRequest,
             scene: Option<&Scene>,
             at: &mut dyn FnMut(Option<usize>, String)| {
                let base = Scene::default();
                if let Err(e) = slides::draw(d, scene.unwrap_or(&base), 64, 48) {
                    at(s, format!("diagram {}: {e}", d.kind.name()));
                }
            };
        let figure_problems =
            |f: &Figure, what: &str, at: &mut dyn FnMut(Option<usize>, String)| match f {
                Figure::Scene(sc) => scene_problems(sc, what, at),
                Figure::Diagram { diagram, scene } => {
                    if let Some(sc) = scene {
                        scene_problems(sc, what, at);
                    }
                    diagram_problems(diagram, scene.as_ref(), at);
                }
            };
        match step {
            Step::Text { paragraphs, .. } => {
                if paragraphs.iter().all(|p| p.trim().is_empty()) {
                    at(s, "text: expected at least one non-empty paragraph".into());
                }
            }
            Step::Scene {
                scene,
                params,
                overlays,
                hidden,
                controls,
                beside,
                ..
            } => {
                let mut seen_controls = HashSet::new();
                for &c in controls {
                    let name = c.name();
                    if !seen_controls.insert(c) {
                        at(s, format!("controls {name}: listed twice"));
                    }
                    match c {
                        Control::Model if scene.brdf.is_some() => at(
                            s,
                            format!(
                                "controls {name}: the scene uses a BRDF, not the lecture's models"
                            ),
                        ),
                        Control::Shading if scene.object.mesh.is_none() => at(
                            s,
                            format!("controls {name}: expected a scene with a mesh (object.mesh)"),
                        ),
                        _ => {}
                    }
                }
                match beside {
                    None | Some(DiagramKind::Gonio | DiagramKind::Lobes) => {}
                    Some(DiagramKind::Insolation) if scene.object.earth_day.is_none() => at(
                        s,
                        "beside Insolation: expected a scene with object.earth_day (the day it plots)"
                            .into(),
                    ),
                    Some(DiagramKind::Insolation) => {}
                    Some(k) => at(
                        s,
                        format!(
                            "beside {k:?}: expected Gonio, Lobes or Insolation (the diagrams drawn from a live scene)"
                        ),
                    ),
                }
                let mut seen_hidden = HashSet::new();
                for &k in hidden {
                    if !seen_hidden.insert(k) {
                        at(s, format!("hidden {}: listed twice", k.name()));
                    }
                    if params::get(scene, k).is_none() {
                        at(
                            s,
                            format!("hidden {}: the scene has no such value", k.name()),
                        );
                    }
                }
                scene_problems(scene, "scene", &mut at);
                let mut seen = HashSet::new();
                for p in params {
                    let name = p.param.name();
                    if !seen.insert(p.param) {
                        at(s, format!("param {name}: listed twice"));
                    }
                    if !(p.min.is_finite() && p.max.is_finite() && p.min < p.max) {
                        at(
                            s,
                            format!(
                                "param {name}: expected finite min < max, got {} to {}",
                                p.min, p.max
                            ),
                        );
                    } else if !(p.step.is_finite() && p.step > 0.0 && p.step <= p.max - p.min) {
                        at(
                            s,
                            format!(
                                "param {name}: expected a step > 0 and ≤ max − min, got {}",
                                p.step
                            ),
                        );
                    }
                    match params::get(scene, p.param) {
                        None => at(
                            s,
                            format!(
                                "param {name}: the scene has no such value (no light, spot, bump map or BRDF it belongs to)"
                            ),
                        ),
                        Some(v) if p.min < p.max && !(p.min..=p.max).contains(&v) => {
                            at(
                                s,
                                format!(
                                    "param {name}: the scene's value {v} lies outside {} to {}",
                                    p.min, p.max
                                ),
                            );
                        }
                        Some(_) => {
                            if let Some(problem) = slider_leaves_range(scene, p) {
                                at(s, format!("param {name}: {problem}"));
                            }
                        }
                    }
                }
                for Overlay::Vectors { x, y } in overlays {
                    if !(x.is_finite() && y.is_finite() && x.abs() <= 1.1 && y.abs() <= 1.1) {
                        at(
                            s,
                            format!(
                                "overlay Vectors: expected x and y in [-1.1, 1.1], got {x}, {y}"
                            ),
                        );
                    }
                }
            }
            Step::Diagram { diagram, scene, .. } => {
                if let Some(sc) = scene {
                    scene_problems(sc, "diagram scene", &mut at);
                }
                diagram_problems(diagram, scene.as_ref(), &mut at);
            }
            Step::Compare { panels, .. } => {
                if !(2..=LABELS.len()).contains(&panels.len()) {
                    at(
                        s,
                        format!("compare: expected 2 to 6 panels, got {}", panels.len()),
                    );
                }
                for (k, p) in panels.iter().enumerate() {
                    let label = LABELS.get(k).copied().unwrap_or('?');
                    figure_problems(&p.figure, &format!("panel {label}"), &mut at);
                }
            }
            Step::Code { source, marked, .. } => {
                let lines = source.lines().count();
                if lines == 0 {
                    at(s, "code: expected a non-empty source".into());
                }
                for &m in marked {
                    if m == 0 || m > lines {
                        at(
                            s,
                            format!("code: marked line {m} is outside the listing's 1 to {lines}"),
                        );
                    }
                }
            }
            Step::Question(q) => {
                if !valid_id(&q.id) {
                    at(
                        s,
                        format!(
                            "question id '{}': expected lowercase letters, digits, '-' or '_'",
                            q.id
                        ),
                    );
                }
                if !ids.insert(q.id.clone()) {
                    at(
                        s,
                        format!("question id '{}': used twice in this lesson", q.id),
                    );
                }
                if q.prompt.trim().is_empty() {
                    at(s, format!("question '{}': expected a prompt", q.id));
                }
                if let Some(f) = &q.figure {
                    figure_problems(f, &format!("question '{}' figure", q.id), &mut at);
                }
                for problem in question_problems(q) {
                    at(s, format!("question '{}': {problem}", q.id));
                }
                if let Answer::Choices { choices, .. } = &q.answer {
                    for (k, c) in choices.iter().enumerate() {
                        if let Some(f) = &c.figure {
                            let label = LABELS.get(k).copied().unwrap_or('?');
                            figure_problems(
                                f,
                                &format!("question '{}' choice {label}", q.id),
                                &mut at,
                            );
                        }
                    }
                }
                if let Answer::Generated(Generator::CoefficientsV1 { scene, .. }) = &q.answer {
                    scene_problems(scene, &format!("question '{}' scene", q.id), &mut at);
                }
            }
        }
    }
    errors
}

/// Whether a slider can drive its value out of the range the renderer
/// accepts (a shininess slider up to 1e8, a scale slider down to 0, a spot
/// angle past 180°): each end of a finite range, set into a copy of a valid
/// scene, must leave it valid. Every parameter's valid set is an interval,
/// so the two ends stand for the whole slider.
fn slider_leaves_range(scene: &Scene, p: &super::schema::Param) -> Option<String> {
    if !(p.min.is_finite() && p.max.is_finite() && p.min < p.max) || scene.validate().is_err() {
        return None;
    }
    [p.min, p.max].into_iter().find_map(|end| {
        let mut s = scene.clone();
        params::set(&mut s, p.param, end);
        s.validate()
            .err()
            .map(|e| format!("the slider reaches {end}, outside the value's range: {e}"))
    })
}

/// A question's own problems (not its figures').
fn question_problems(q: &Question) -> Vec<String> {
    let mut out = Vec::new();
    match &q.answer {
        Answer::Choices {
            choices,
            key,
            multiple,
            partial_credit,
        } => {
            let n = choices.len();
            if !(2..=LABELS.len()).contains(&n) {
                out.push(format!("expected 2 to 6 choices, got {n}"));
            }
            for (k, c) in choices.iter().enumerate() {
                let label = LABELS.get(k).copied().unwrap_or('?');
                if c.text.trim().is_empty() && c.figure.is_none() {
                    out.push(format!("choice {label}: expected text or a figure"));
                }
                if c.explanation.trim().is_empty() {
                    out.push(format!(
                        "choice {label}: expected an explanation (shown after answering)"
                    ));
                }
            }
            let valid = &LABELS[..n.min(LABELS.len())];
            for k in key {
                if !valid.contains(k) {
                    out.push(format!(
                        "key '{k}' is out of range: the choices are labelled A to {}",
                        valid.last().copied().unwrap_or('A')
                    ));
                }
            }
            let mut uniq = key.clone();
            uniq.sort_unstable();
            uniq.dedup();
            if uniq.len() != key.len() {
                out.push("key: a label is listed twice".into());
            }
            if !q.graded && !key.is_empty() {
                out.push(
                    "key: a poll (graded: false) has no right answer; leave the key empty: key: []"
                        .into(),
                );
            }
            if q.graded {
                if key.is_empty() {
                    out.push("key: expected the label of the right choice; a graded question needs one (or graded: false for a poll)".into());
                } else if !multiple && key.len() > 1 {
                    out.push(format!(
                        "key: a single-answer question has exactly one right choice, got {} (set multiple: true if several are right)",
                        key.len()
                    ));
                }
            }
            if *partial_credit && !multiple {
                out.push("partial_credit: only for multiple: true".into());
            }
        }
        Answer::Numeric {
            value,
            tolerance,
            explanation,
            ..
        } => {
            if !value.is_finite() {
                out.push(format!("value: expected a finite number, got {value}"));
            }
            let t = match tolerance {
                Tolerance::Absolute(t) | Tolerance::Relative(t) => *t,
            };
            if !(t.is_finite() && t > 0.0) {
                out.push(format!("tolerance: expected a finite number > 0, got {t}"));
            } else if matches!(tolerance, Tolerance::Relative(_)) && *value == 0.0 {
                out.push(format!(
                    "tolerance: Relative({t}) of the value 0 accepts only exactly 0; use Absolute(…)"
                ));
            }
            if explanation.trim().is_empty() {
                out.push("explanation: expected one (shown after answering)".into());
            }
        }
        Answer::Generated(g) => out.extend(generator_problems(g)),
    }
    out
}

/// Whether every instance a generator can draw has a unique right answer.
fn generator_problems(g: &Generator) -> Vec<String> {
    let Generator::CoefficientsV1 {
        ka,
        kd,
        ks,
        choices,
        min_difference,
        ..
    } = g;
    let mut out = Vec::new();
    for (name, set) in [("ka", ka), ("kd", kd), ("ks", ks)] {
        if set.is_empty() {
            out.push(format!("{name}: expected at least one value"));
        }
        if !set.iter().all(|&v| crate::shade::limits::is_coefficient(v)) {
            out.push(format!(
                "{name}: expected finite values from 0 to 1e7, got {set:?}"
            ));
        }
    }
    if !(2..=LABELS.len()).contains(choices) {
        out.push(format!("choices: expected 2 to 6, got {choices}"));
    }
    if !(min_difference.is_finite() && *min_difference > 0.0) {
        out.push(format!(
            "min_difference: expected a number > 0, got {min_difference}"
        ));
    }
    let combos = ka.len() * kd.len() * ks.len();
    if combos > 216 {
        out.push(format!(
            "the sets make {combos} triples; expected at most 216"
        ));
    }
    if !out.is_empty() {
        return out;
    }
    if let Err(e) = crate::quiz::check_generator(g) {
        out.push(e);
    }
    out
}

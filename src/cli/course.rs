//! The course commands: `shadelab check`, `shadelab lessons`, and
//! `shadelab render --lesson ID --step N`.

use super::CliError;
use clap::Args;
use shadelab::lesson::{self, Assets, Course, LABELS, LessonError};
use shadelab::render::{Film, RenderSettings, Renderer};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Lesson files or folders of them; none: the course built into the lab.
    #[arg(value_name = "PATH")]
    pub paths: Vec<PathBuf>,
}

#[derive(Debug, Args)]
pub struct LessonsArgs {
    /// Print a JSON array for scripts: each lesson's id, title and steps
    /// (index, kind, and the question id on question steps).
    #[arg(long)]
    pub json: bool,

    /// Read the course from this folder instead of the built-in one.
    #[arg(long, value_name = "DIR")]
    pub lessons: Option<PathBuf>,
}

/// The problems, one per line.
fn listed(errors: &[LessonError]) -> String {
    errors
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("\n")
}

/// The course from `--lessons DIR`, or the built-in one.
pub fn course(dir: Option<&PathBuf>) -> Result<Course, CliError> {
    let loaded = match dir {
        Some(d) => lesson::load_dir(d),
        None => lesson::load_embedded(),
    };
    loaded.map_err(|e| {
        let what = dir.map_or("the built-in course".to_string(), |d| {
            d.display().to_string()
        });
        CliError::Usage(format!("--lessons: {what} has problems:\n{}", listed(&e)))
    })
}

/// The lesson files `check` reads: the built-in course, or the files and
/// folders given (a folder stands for its `*.ron` files), each with its
/// course's assets.
fn check_sources(paths: &[PathBuf]) -> Result<Vec<(String, String, Assets, bool)>, String> {
    if paths.is_empty() {
        return Ok(lesson::LESSON_FILES
            .iter()
            .map(|&(n, t)| {
                (
                    format!("lessons/{n}"),
                    t.to_string(),
                    Assets::Embedded,
                    false,
                )
            })
            .collect());
    }
    let mut out = Vec::new();
    for p in paths {
        let files: Vec<PathBuf> = if p.is_dir() {
            lesson::lesson_files(p).map_err(|e| format!("{}: {e}", p.display()))?
        } else {
            vec![p.clone()]
        };
        for f in files {
            let text = std::fs::read_to_string(&f)
                .map_err(|e| format!("{}: cannot read the file: {e}", f.display()))?;
            let dir = f.parent().unwrap_or(std::path::Path::new("."));
            let exam = dir.join(lesson::EXAM_MARKER).is_file();
            out.push((f.display().to_string(), text, lesson::assets_for(dir), exam));
        }
    }
    Ok(out)
}

/// `shadelab check`: the report (one line per lesson, each problem on its
/// own line after it) and whether everything passed.
pub fn check(args: &CheckArgs) -> (String, bool) {
    let sources = match check_sources(&args.paths) {
        Ok(s) => s,
        Err(e) => return (format!("error: {e}"), false),
    };
    let mut out = Vec::new();
    let (mut passed, mut failed) = (0, 0);
    let mut ids: Vec<(String, String)> = Vec::new();
    for (file, text, assets, exam) in sources {
        let mut lesson = match lesson::parse(&text, &file) {
            Ok(l) => l,
            Err(e) => {
                failed += 1;
                out.push(format!("FAIL {file}"));
                out.push(format!("  error: {e}"));
                continue;
            }
        };
        let mut errors = lesson::check_lesson_as(&lesson, &file, &assets, exam);
        if let Some((_, other)) = ids.iter().find(|(id, _)| *id == lesson.id) {
            errors.push(LessonError {
                file: file.clone(),
                line: None,
                column: None,
                lesson: Some(lesson.id.clone()),
                step: None,
                message: format!("duplicate lesson id: {other} has it too"),
            });
        }
        ids.push((lesson.id.clone(), file.clone()));
        if errors.is_empty() {
            if let Assets::Dir(dir) = &assets {
                lesson::locate_assets(&mut lesson, dir);
            }
            if let Err(e) = lesson::render_all(&lesson, "check", 64) {
                errors.push(LessonError {
                    file: file.clone(),
                    line: None,
                    column: None,
                    lesson: Some(lesson.id.clone()),
                    step: None,
                    message: e,
                });
            }
        }
        let questions = lesson
            .steps
            .iter()
            .filter(|s| s.question().is_some())
            .count();
        if errors.is_empty() {
            passed += 1;
            out.push(format!(
                "ok   {:<26} {:>2} steps, {:>2} questions  {file}",
                lesson.id,
                lesson.steps.len(),
                questions
            ));
        } else {
            failed += 1;
            out.push(format!(
                "FAIL {:<26} {} problem(s)  {file}",
                lesson.id,
                errors.len()
            ));
            out.extend(errors.iter().map(|e| format!("  error: {e}")));
        }
    }
    out.push(if failed == 0 {
        format!("{passed} lessons passed")
    } else {
        format!("{failed} of {} lessons failed", passed + failed)
    });
    (out.join("\n"), failed == 0)
}

#[derive(serde::Serialize)]
struct StepEntry<'a> {
    index: usize,
    kind: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    question: Option<&'a str>,
}

#[derive(serde::Serialize)]
struct LessonEntry<'a> {
    id: &'a str,
    title: &'a str,
    steps: Vec<StepEntry<'a>>,
}

/// `shadelab lessons`.
pub fn lessons(args: &LessonsArgs) -> Result<String, CliError> {
    let c = course(args.lessons.as_ref())?;
    if args.json {
        let entries: Vec<LessonEntry<'_>> = c
            .lessons
            .iter()
            .map(|l| LessonEntry {
                id: &l.id,
                title: &l.title,
                steps: l
                    .steps
                    .iter()
                    .enumerate()
                    .map(|(index, s)| StepEntry {
                        index,
                        kind: s.kind(),
                        question: s.question().map(|q| q.id.as_str()),
                    })
                    .collect(),
            })
            .collect();
        return serde_json::to_string_pretty(&entries).map_err(|e| CliError::Io(e.to_string()));
    }
    let mut out = Vec::new();
    for l in &c.lessons {
        out.push(format!(
            "{:<28} {} ({} steps)",
            l.id,
            l.title,
            l.steps.len()
        ));
        for (i, s) in l.steps.iter().enumerate() {
            let q = s
                .question()
                .map(|q| format!("  {}", q.id))
                .unwrap_or_default();
            out.push(format!("    {i:>2}  {}{q}", s.kind()));
        }
    }
    Ok(out.join("\n"))
}

/// `shadelab render --lesson ID --step N [--choice X]`: that step's image
/// (a compare step's panels side by side; a question's figure, or with
/// `--choice` that choice's), for `student`'s instance.
pub fn render_step(
    course: &Course,
    id: &str,
    step: usize,
    choice: Option<char>,
    student: &str,
    settings: &RenderSettings,
) -> Result<Film, CliError> {
    let usage = |m: String| CliError::Usage(m);
    let l = course.lesson(id).ok_or_else(|| {
        let ids: Vec<&str> = course.lessons.iter().map(|l| l.id.as_str()).collect();
        usage(format!(
            "--lesson: no lesson '{id}'; expected one of {}",
            ids.join(", ")
        ))
    })?;
    let figures =
        lesson::step_figures(l, step, student).map_err(|e| usage(format!("--step: {e}")))?;
    let kind = l.steps[step].kind();
    let chosen: Vec<_> = match choice {
        Some(c) => {
            let c = c.to_ascii_uppercase();
            let f: Vec<_> = figures
                .into_iter()
                .filter(|(label, _)| *label == Some(c))
                .collect();
            if f.is_empty() {
                return Err(usage(format!(
                    "--choice: step {step} of '{id}' has no figure labelled {c}"
                )));
            }
            f
        }
        None => {
            let own: Vec<_> = figures
                .iter()
                .filter(|(l, _)| l.is_none())
                .cloned()
                .collect();
            if own.is_empty() { figures } else { own }
        }
    };
    if chosen.is_empty() {
        return Err(usage(format!(
            "--step: step {step} of '{id}' is a {kind} step without an image"
        )));
    }
    let mut renderer = Renderer::new();
    let films: Vec<Film> = chosen
        .iter()
        .map(|(label, f)| {
            let film = lesson::render_figure(f, settings, &mut renderer)?;
            Ok(match label {
                Some(l) if chosen.len() > 1 => labelled(&film, *l)?,
                _ => film,
            })
        })
        .collect::<Result<_, String>>()
        .map_err(|e| usage(format!("--step: {e}")))?;
    let mut out = side_by_side(&films);
    // A scene step's overlays (the N, L, V, R, H arrows) are drawn over it.
    if let shadelab::lesson::Step::Scene {
        scene, overlays, ..
    } = &l.steps[step]
    {
        for shadelab::lesson::Overlay::Vectors { x, y } in overlays {
            shadelab::render::overlay::draw_vectors(&mut out, scene, f64::from(*x), f64::from(*y))
                .map_err(|e| usage(format!("--step: {e}")))?;
        }
    }
    Ok(out)
}

/// `film` with its panel label drawn in the top-left corner.
fn labelled(film: &Film, label: char) -> Result<Film, String> {
    let mut pixmap = film.to_pixmap().ok_or("an empty image")?;
    let size = (film.height().min(film.width()) as f32 / 9.0).max(10.0);
    shadelab::render::diagram::draw_label(&mut pixmap, &label.to_string(), size)
        .map_err(|e| e.to_string())?;
    Ok(Film::from_pixmap(&pixmap))
}

/// Films of one height laid out left to right with a 4-pixel gap.
fn side_by_side(films: &[Film]) -> Film {
    if films.len() == 1 {
        return films[0].clone();
    }
    let gap = 4;
    let h = films.iter().map(Film::height).max().unwrap_or(1);
    let w = films.iter().map(Film::width).sum::<usize>() + gap * (films.len() - 1);
    let mut out = Film::new(w, h);
    let mut x0 = 0;
    for f in films {
        for j in 0..f.height() {
            for i in 0..f.width() {
                out.set(x0 + i, j, f.get(i, j));
            }
        }
        x0 += f.width() + gap;
    }
    out
}

/// Parses `--choice`: a label A–F (case-insensitive).
pub fn parse_choice(s: &str) -> Result<char, String> {
    let mut chars = s.trim().chars();
    match (chars.next(), chars.next()) {
        (Some(c), None) if LABELS.contains(&c.to_ascii_uppercase()) => Ok(c.to_ascii_uppercase()),
        _ => Err(format!(
            "expected a choice label A to F, got '{}'",
            s.escape_debug()
        )),
    }
}

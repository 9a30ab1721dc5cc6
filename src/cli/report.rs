//! The instructor commands: `shadelab report` (merge, verify and summarise
//! students' logs) and `shadelab exam` (a course without its answers, and
//! the answer key apart).

use super::CliError;
use clap::Args;
use shadelab::lesson::{self, Lesson};
use shadelab::log::exam::{self, ExamKey};
use shadelab::log::report;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Log files, or folders searched (recursively) for `*.jsonl` files.
    #[arg(value_name = "LOG|DIR", required = true)]
    pub paths: Vec<PathBuf>,

    /// Re-grade against the lessons in this folder instead of the built-in
    /// course (answers are matched by lesson id and lesson_hash).
    #[arg(long, value_name = "DIR")]
    pub lessons: Option<PathBuf>,

    /// Grade exam-mode answers with this answer key (from `shadelab exam`).
    #[arg(long, value_name = "KEY.ron")]
    pub key: Option<PathBuf>,

    /// Write a PNG bar chart per question into this folder.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,

    /// The class list: a CSV whose first column is the student id (a header
    /// row `student` or `id` is skipped). Absent students get rows; ids not
    /// on it are flagged.
    #[arg(long, value_name = "FILE.csv")]
    pub roster: Option<PathBuf>,

    /// Write the gradebook CSV here (one row per student: student, one score
    /// per lesson, seen, participation, first_attempt, score).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct ExamArgs {
    /// The instructor's course folder (its `*.ron` lessons, and `assets/`).
    #[arg(value_name = "COURSE_DIR")]
    pub course: PathBuf,

    /// The student bundle to write: the lessons without answers, the assets.
    #[arg(long, value_name = "STUDENT_DIR")]
    pub out: PathBuf,

    /// Where to write the answer key (RON); never inside --out.
    #[arg(long, value_name = "KEY.ron")]
    pub key: PathBuf,

    /// Include parameterised questions although anyone who runs the lab can
    /// recover their answers from the image they render.
    #[arg(long)]
    pub allow_generated: bool,
}

fn io(path: &Path, e: impl std::fmt::Display) -> CliError {
    CliError::Io(format!("{}: {e}", path.display()))
}

/// The `*.jsonl` files under `dir`, sorted.
fn logs_in(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), CliError> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| io(dir, format!("cannot read the folder: {e}")))?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            logs_in(&p, out)?;
        } else if p.extension().is_some_and(|x| x == "jsonl") {
            out.push(p);
        }
    }
    Ok(())
}

/// The lessons to re-grade with: the course as loaded and, for a folder,
/// each lesson as written too (a loaded lesson's asset names are paths on
/// this machine, which change its lesson_hash).
fn known_lessons(dir: Option<&PathBuf>) -> Result<Vec<Lesson>, CliError> {
    let course = super::course::course(dir)?;
    let mut out = course.lessons.clone();
    if dir.is_some() {
        for f in &course.files {
            let p = Path::new(f);
            let text = std::fs::read_to_string(p).map_err(|e| io(p, e))?;
            if let Ok(l) = lesson::parse(&text, f) {
                out.push(l);
            }
        }
    }
    Ok(out)
}

/// `shadelab report`: the text report (files written on the side).
pub fn report(args: &ReportArgs) -> Result<String, CliError> {
    let mut files = Vec::new();
    for p in &args.paths {
        if p.is_dir() {
            logs_in(p, &mut files)?;
        } else if p.is_file() {
            files.push(p.clone());
        } else {
            return Err(CliError::Usage(format!(
                "{}: no such log file or folder",
                p.display()
            )));
        }
    }
    if files.is_empty() {
        return Err(CliError::Usage(
            "expected log files (*.jsonl) in the folders given; found none".into(),
        ));
    }
    let mut logs = Vec::with_capacity(files.len());
    for f in &files {
        let bytes = std::fs::read(f).map_err(|e| io(f, e))?;
        // Broken bytes become bad lines, never a failure.
        logs.push((
            f.display().to_string(),
            String::from_utf8_lossy(&bytes).into_owned(),
        ));
    }
    let lessons = known_lessons(args.lessons.as_ref())?;
    let key = match &args.key {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| io(p, e))?;
            Some(
                ExamKey::parse(&text, &p.display().to_string())
                    .map_err(|e| CliError::Usage(format!("--key: {e}")))?,
            )
        }
        None => None,
    };
    let roster = match &args.roster {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| io(p, e))?;
            Some(report::parse_roster(&text))
        }
        None => None,
    };
    let r = report::build(&logs, &lessons, key.as_ref(), roster.as_deref());
    let mut text = r.text();
    if let Some(p) = &args.csv {
        if let Some(parent) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(|e| io(parent, e))?;
        }
        std::fs::write(p, r.csv()).map_err(|e| io(p, e))?;
        text.push_str(&format!("\nwrote the gradebook to {}\n", p.display()));
    }
    if let Some(dir) = &args.plot {
        std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
        let charts = r.charts(640, 400).map_err(CliError::Io)?;
        for (name, png) in &charts {
            let p = dir.join(name);
            std::fs::write(&p, png).map_err(|e| io(&p, e))?;
        }
        text.push_str(&format!(
            "wrote {} charts to {}\n",
            charts.len(),
            dir.display()
        ));
    }
    Ok(text)
}

/// `shadelab exam`: one line saying what was written.
pub fn exam(args: &ExamArgs) -> Result<String, CliError> {
    let s = exam::write_bundle(&args.course, &args.out, &args.key, args.allow_generated).map_err(
        |e| match e {
            exam::ExamError::Io { .. } => CliError::Io(e.to_string()),
            _ => CliError::Usage(e.to_string()),
        },
    )?;
    let mut line = format!(
        "wrote {} lessons ({} questions, answers removed) and {} asset files to {}, the key to {}",
        s.lessons,
        s.questions,
        s.assets_copied,
        args.out.display(),
        args.key.display()
    );
    if !s.generated.is_empty() {
        line.push_str(&format!(
            "; warning: the parameterised questions {} are included, and anyone who runs the lab can recover their answers",
            s.generated.join(", ")
        ));
    }
    Ok(line)
}

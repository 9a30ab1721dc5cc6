//! Exam bundles: a student's copy of a course with the answers removed, and
//! the answer key kept apart for `shadelab report --key`.
//!
//! `shadelab exam COURSE_DIR --out STUDENT_DIR --key KEY.ron` writes every
//! lesson of the course through [`without_answers`] (keys, numeric values
//! and explanations emptied) as RON into `STUDENT_DIR`, copies the course's
//! `assets/` folder next to them, and leaves a note, [`EXAM_MARKER`], that
//! says what the folder is. A lab running on such a course records answers
//! with mode `"exam"` and `correct`/`credit` `null`; the report grades them
//! afterwards with the key.
//!
//! # The key file
//!
//! RON, read with unknown fields refused:
//!
//! ```ron
//! (
//!     format_version: 1,
//!     lessons: {
//!         // lesson id → the lesson version it grades, and its questions
//!         "diffuse": (
//!             // lesson_hash of the students' copy as the lab reads it
//!             // (what its answers log); answers whose logged lesson_hash
//!             // differs are not graded with this key
//!             lesson_hash: "90810b4a…",
//!             questions: {
//!                 // question id → its answer
//!                 "cube_fraction": (answer: Numeric(value: 0.5, tolerance: Absolute(0.01))),
//!                 // the right labels, in the lesson's choice order, and how
//!                 // many choices there are (A, B, … up to F)
//!                 "seasons_cause": (answer: Choices(key: ['B'], choices: 4)),
//!                 "inside_cone": (answer: Choices(key: ['A', 'C'], choices: 4,
//!                                                 multiple: true, partial_credit: true)),
//!                 // a poll: participation only
//!                 "participation_survey": (graded: false, answer: Choices(key: [], choices: 3)),
//!                 // with --allow-generated: the generator, so the report can
//!                 // re-draw each student's instance from the logged seed
//!                 "coefficients_generated": (answer: Generated(CoefficientsV1(…))),
//!             },
//!         ),
//!     },
//! )
//! ```
//!
//! # Parameterised questions leak their answers
//!
//! A `Generated` question renders its image from its true parameters, and
//! the generator (its scene and value sets) is part of the lesson the
//! student runs; the seed is derived from the student id. Anyone who runs
//! the lab can therefore recover the answer (render the candidates and
//! compare). [`make_bundle`] refuses such questions unless the instructor
//! passes `allow_generated` (`--allow-generated`), knowing this.

use crate::lesson::{
    self, Answer, Choice, Generator, LABELS, Lesson, LessonError, Question, Step, Tolerance,
    lesson_hash, without_answers,
};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The key format version this build reads and writes.
pub const KEY_FORMAT_VERSION: u32 = 1;

/// The note an exam bundle carries in its folder (not a `*.ron`, so the
/// lesson loader does not read it).
pub use crate::lesson::EXAM_MARKER;

/// An answer key: lesson id → the lesson version and its questions' answers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExamKey {
    /// Must be [`KEY_FORMAT_VERSION`].
    pub format_version: u32,
    /// By lesson id.
    pub lessons: BTreeMap<String, KeyLesson>,
}

/// One lesson of a key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeyLesson {
    /// [`lesson_hash`] of the lesson the key grades.
    pub lesson_hash: String,
    /// By question id.
    pub questions: BTreeMap<String, KeyQuestion>,
}

/// One question of a key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeyQuestion {
    /// `false` for a poll: participation only.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub graded: bool,
    pub answer: KeyAnswer,
}

fn yes() -> bool {
    true
}

fn is_true(b: &bool) -> bool {
    *b
}

fn is_false(b: &bool) -> bool {
    !*b
}

/// What answers a question, as the lesson said.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum KeyAnswer {
    /// The right labels and the number of choices (labelled A–F in order).
    Choices {
        key: Vec<char>,
        choices: usize,
        #[serde(default, skip_serializing_if = "is_false")]
        multiple: bool,
        #[serde(default, skip_serializing_if = "is_false")]
        partial_credit: bool,
    },
    Numeric {
        value: f64,
        tolerance: Tolerance,
    },
    /// The generator: each student's instance is re-drawn from the seed.
    Generated(Generator),
}

/// Why a bundle could not be made, or a key read.
#[derive(Debug, thiserror::Error)]
pub enum ExamError {
    #[error("{}", listed(.0))]
    Course(Vec<LessonError>),
    #[error(
        "parameterised questions render their image from their true parameters, so anyone who runs the lab can recover the answer: {}; remove them from the exam, or pass --allow-generated to include them anyway",
        .0.join(", ")
    )]
    Generated(Vec<String>),
    #[error("{file}: {message}")]
    Key { file: String, message: String },
    #[error("{path}: {message}")]
    Io { path: String, message: String },
}

fn listed(errors: &[LessonError]) -> String {
    errors
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("\n")
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> ExamError + '_ {
    move |e| ExamError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// RON as the lesson loader reads it: `Some` implicit, one-value variants
/// unwrapped.
fn ron_config() -> ron::ser::PrettyConfig {
    ron::ser::PrettyConfig::default().extensions(
        ron::extensions::Extensions::IMPLICIT_SOME
            | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES,
    )
}

impl ExamKey {
    /// The key of `lessons`, each under its own [`lesson_hash`] (for an
    /// exam bundle, [`make_bundle`] puts the hash of the students' copy).
    #[must_use]
    pub fn of(lessons: &[Lesson]) -> Self {
        let mut out = BTreeMap::new();
        for l in lessons {
            let mut questions = BTreeMap::new();
            for q in l.steps.iter().filter_map(Step::question) {
                let answer = match &q.answer {
                    Answer::Choices {
                        choices,
                        key,
                        multiple,
                        partial_credit,
                    } => KeyAnswer::Choices {
                        key: key.clone(),
                        choices: choices.len(),
                        multiple: *multiple,
                        partial_credit: *partial_credit,
                    },
                    Answer::Numeric {
                        value, tolerance, ..
                    } => KeyAnswer::Numeric {
                        value: *value,
                        tolerance: *tolerance,
                    },
                    Answer::Generated(g) => KeyAnswer::Generated(g.clone()),
                };
                questions.insert(
                    q.id.clone(),
                    KeyQuestion {
                        graded: q.graded,
                        answer,
                    },
                );
            }
            out.insert(
                l.id.clone(),
                KeyLesson {
                    lesson_hash: lesson_hash(l),
                    questions,
                },
            );
        }
        Self {
            format_version: KEY_FORMAT_VERSION,
            lessons: out,
        }
    }

    /// Reads a key; `file` names it in the message.
    pub fn parse(text: &str, file: &str) -> Result<Self, ExamError> {
        let key: ExamKey = ron::Options::default()
            .with_default_extension(
                ron::extensions::Extensions::IMPLICIT_SOME
                    | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES,
            )
            .from_str(text)
            .map_err(|e| ExamError::Key {
                file: file.to_string(),
                message: format!("{}:{}: {}", e.span.start.line, e.span.start.col, e.code),
            })?;
        if key.format_version != KEY_FORMAT_VERSION {
            return Err(ExamError::Key {
                file: file.to_string(),
                message: format!(
                    "format_version: expected {KEY_FORMAT_VERSION}, got {}",
                    key.format_version
                ),
            });
        }
        for (lid, l) in &key.lessons {
            for (qid, q) in &l.questions {
                if let KeyAnswer::Choices {
                    key: k, choices, ..
                } = &q.answer
                {
                    let bad = k
                        .iter()
                        .find(|c| !LABELS[..(*choices).min(LABELS.len())].contains(c));
                    if let Some(c) = bad {
                        return Err(ExamError::Key {
                            file: file.to_string(),
                            message: format!(
                                "{lid}/{qid}: key '{c}' is not one of the {choices} choices' labels"
                            ),
                        });
                    }
                }
            }
        }
        Ok(key)
    }

    /// The key as RON.
    #[must_use]
    pub fn to_ron(&self) -> String {
        // One line per question.
        let config = ron_config().depth_limit(4).compact_arrays(true);
        ron::ser::to_string_pretty(self, config).unwrap_or_default()
    }

    /// The question `question` of lesson `lesson` at version `hash`, as a
    /// [`Question`] the quiz module grades (prompt and choice texts empty).
    #[must_use]
    pub fn question(&self, lesson: &str, hash: &str, question: &str) -> Option<Question> {
        let l = self.lessons.get(lesson).filter(|l| l.lesson_hash == hash)?;
        let q = l.questions.get(question)?;
        let blank = || Choice {
            text: String::new(),
            figure: None,
            explanation: String::new(),
        };
        let answer = match &q.answer {
            KeyAnswer::Choices {
                key,
                choices,
                multiple,
                partial_credit,
            } => Answer::Choices {
                choices: (0..*choices).map(|_| blank()).collect(),
                key: key.clone(),
                multiple: *multiple,
                partial_credit: *partial_credit,
            },
            KeyAnswer::Numeric { value, tolerance } => Answer::Numeric {
                value: *value,
                tolerance: *tolerance,
                unit: String::new(),
                explanation: String::new(),
            },
            KeyAnswer::Generated(g) => Answer::Generated(g.clone()),
        };
        Some(Question {
            id: question.to_string(),
            prompt: String::new(),
            figure: None,
            answer,
            hint: None,
            graded: q.graded,
        })
    }
}

/// A bundle in memory: the student's lesson files and the key.
#[derive(Debug, Clone, PartialEq)]
pub struct Bundle {
    /// (file name, RON text without answers), in course order.
    pub files: Vec<(String, String)>,
    pub key: ExamKey,
    /// `lesson/question` of the parameterised questions included.
    pub generated: Vec<String>,
}

/// The bundle of `lessons`, each given with its file name and as written
/// (asset names not yet located). Refuses parameterised questions unless
/// `allow_generated`.
pub fn make_bundle(
    lessons: &[(String, Lesson)],
    allow_generated: bool,
) -> Result<Bundle, ExamError> {
    let mut generated = Vec::new();
    for (_, l) in lessons {
        for q in l.steps.iter().filter_map(Step::question) {
            if matches!(q.answer, Answer::Generated(_)) {
                generated.push(format!("{}/{}", l.id, q.id));
            }
        }
    }
    if !generated.is_empty() && !allow_generated {
        return Err(ExamError::Generated(generated));
    }
    let mut files = Vec::new();
    let mut copies = Vec::new();
    for (name, l) in lessons {
        let text = ron::ser::to_string_pretty(&without_answers(l), ron_config()).map_err(|e| {
            ExamError::Io {
                path: name.clone(),
                message: format!("cannot write the lesson as RON: {e}"),
            }
        })?;
        // The key names the version the lab will log: the copy as read back
        // (reading renormalises light directions, which may move their last
        // digit, so the instructor's lesson can hash differently).
        let back = lesson::parse(&text, name).map_err(|e| ExamError::Course(vec![e]))?;
        if without_answers(&back) != back || back.id != l.id {
            return Err(ExamError::Io {
                path: name.clone(),
                message: "the answer-free copy does not read back without answers".into(),
            });
        }
        copies.push((back, l.clone()));
        files.push((name.clone(), text));
    }
    let mut key = ExamKey {
        format_version: KEY_FORMAT_VERSION,
        lessons: BTreeMap::new(),
    };
    for (copy, full) in &copies {
        let mut one = ExamKey::of(std::slice::from_ref(full));
        if let Some(mut kl) = one.lessons.remove(&full.id) {
            kl.lesson_hash = lesson_hash(copy);
            key.lessons.insert(full.id.clone(), kl);
        }
    }
    Ok(Bundle {
        files,
        key,
        generated,
    })
}

/// What [`write_bundle`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct BundleSummary {
    pub lessons: usize,
    pub questions: usize,
    pub generated: Vec<String>,
    pub assets_copied: usize,
}

/// The note written as [`EXAM_MARKER`].
const MARKER_TEXT: &str = "This is a Shading Lab exam bundle, written by `shadelab exam`.\n\
The lessons here have their answers removed; the lab records answers with\n\
mode \"exam\" and the instructor grades them with `shadelab report --key`.\n";

/// `shadelab exam`: reads the course in `course_dir` (checked), writes the
/// bundle into `out` and the key to `key_path`. The key may not be written
/// inside `out`, where students would find it.
pub fn write_bundle(
    course_dir: &Path,
    out: &Path,
    key_path: &Path,
    allow_generated: bool,
) -> Result<BundleSummary, ExamError> {
    let course = lesson::load_dir(course_dir).map_err(ExamError::Course)?;
    // The lessons as written: the loaded course has its asset names turned
    // into paths on this machine, which must not reach the students' copy.
    let mut raw = Vec::new();
    for file in &course.files {
        let p = PathBuf::from(file);
        let text = std::fs::read_to_string(&p).map_err(io(&p))?;
        let l = lesson::parse(&text, file).map_err(|e| ExamError::Course(vec![e]))?;
        let name = p
            .file_name()
            .map_or_else(|| file.clone(), |n| n.to_string_lossy().into_owned());
        raw.push((name, l));
    }
    let bundle = make_bundle(&raw, allow_generated)?;
    if inside(key_path, out) {
        return Err(ExamError::Io {
            path: key_path.display().to_string(),
            message: format!(
                "the key would be inside the student bundle {}; write it elsewhere",
                out.display()
            ),
        });
    }
    if out.exists() {
        let empty = std::fs::read_dir(out).map_err(io(out))?.next().is_none();
        if !empty && !out.join(EXAM_MARKER).is_file() {
            return Err(ExamError::Io {
                path: out.display().to_string(),
                message: "the folder exists and is not an exam bundle; give an empty or new folder"
                    .into(),
            });
        }
    }
    std::fs::create_dir_all(out).map_err(io(out))?;
    for (name, text) in &bundle.files {
        let p = out.join(name);
        std::fs::write(&p, text).map_err(io(&p))?;
    }
    let marker = out.join(EXAM_MARKER);
    std::fs::write(&marker, MARKER_TEXT).map_err(io(&marker))?;
    let mut assets_copied = 0;
    if let lesson::Assets::Dir(dir) = &course.assets
        && dir.is_dir()
    {
        assets_copied = copy_dir(dir, &out.join("assets"))?;
    }
    if let Some(parent) = key_path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(io(parent))?;
    }
    std::fs::write(key_path, bundle.key.to_ron()).map_err(io(key_path))?;
    let questions = raw
        .iter()
        .map(|(_, l)| l.steps.iter().filter(|s| s.question().is_some()).count())
        .sum();
    Ok(BundleSummary {
        lessons: raw.len(),
        questions,
        generated: bundle.generated,
        assets_copied,
    })
}

/// Whether `path` would land inside `dir` (compared after making both
/// absolute; neither need exist).
fn inside(path: &Path, dir: &Path) -> bool {
    let abs = |p: &Path| {
        let p = if p.is_absolute() {
            p.to_path_buf()
        } else {
            std::env::current_dir().unwrap_or_default().join(p)
        };
        // Resolve what exists (symlinks, `..`), keep the rest as given.
        let mut existing = p.clone();
        let mut rest = Vec::new();
        while !existing.exists() {
            match (
                existing.file_name().map(ToOwned::to_owned),
                existing.parent(),
            ) {
                (Some(n), Some(parent)) => {
                    rest.push(n);
                    existing = parent.to_path_buf();
                }
                _ => break,
            }
        }
        let mut out = existing.canonicalize().unwrap_or(existing);
        out.extend(rest.iter().rev());
        out
    };
    abs(path).starts_with(abs(dir))
}

/// Copies `from` into `to` recursively; the number of files copied.
fn copy_dir(from: &Path, to: &Path) -> Result<usize, ExamError> {
    std::fs::create_dir_all(to).map_err(io(to))?;
    let mut n = 0;
    let mut entries: Vec<_> = std::fs::read_dir(from)
        .map_err(io(from))?
        .filter_map(Result::ok)
        .collect();
    entries.sort_by_key(std::fs::DirEntry::file_name);
    for e in entries {
        let src = e.path();
        let dst = to.join(e.file_name());
        if src.is_dir() {
            n += copy_dir(&src, &dst)?;
        } else {
            std::fs::copy(&src, &dst).map_err(io(&src))?;
            n += 1;
        }
    }
    Ok(n)
}

//! Lesson files as a specification.
//!
//! 1. Every fixture in `tests/fixtures/bad_lessons/` is a lesson with one
//!    mistake; it must fail with exactly one error, whose message says what
//!    is wrong and whose location is the text's line:column (parse errors)
//!    or the lesson id and step (semantic errors).
//! 2. The worked example of `docs/LESSONS.md`, `tests/fixtures/good/example.ron`,
//!    loads, passes, renders, and behaves as the document says.
//! 3. No input, however mangled, makes the loader or the checker panic, and
//!    every parse error is located inside the text.
//!
//! Fixtures the code does not yet handle as it should are tested by
//! `#[ignore]`d tests below, each saying what is missing.

use shadelab::lesson::{self, Answer, Assets, LessonError, Step};
use shadelab::quiz::{self, Response};
use std::path::{Path, PathBuf};

/// Where an error must be reported.
#[derive(Debug, Clone, Copy)]
enum At {
    /// A parse error: 1-based line and column in the text.
    Text(usize, usize),
    /// A semantic error: the lesson id and the step (`None`: the lesson).
    Step(&'static str, Option<usize>),
}

/// A bad lesson: its file, a fragment of the one message it must produce,
/// and where.
#[derive(Debug, Clone, Copy)]
struct Bad {
    file: &'static str,
    says: &'static str,
    at: At,
}

const fn bad(file: &'static str, says: &'static str, at: At) -> Bad {
    Bad { file, says, at }
}

/// One row per mistake the loader and checker catch today.
const BAD: &[Bad] = &[
    bad("syntax_error.ron", "Expected comma", At::Text(6, 3)),
    bad(
        "unknown_field_misspelt.ron",
        "Unexpected field named `paragrafs` in `Text`, expected either `title` or `paragraphs` instead; did you mean `paragraphs`?",
        At::Text(10, 7),
    ),
    bad(
        "wrong_type.ron",
        "format_version: expected an integer, found the string \"1\"",
        At::Text(3, 19),
    ),
    bad(
        "unknown_variant_misspelt.ron",
        "Unexpected variant named `BlinPhong` in enum `Model`, expected one of `Lambert`, `Phong`, or `BlinnPhong` instead; did you mean `BlinnPhong`?",
        At::Text(10, 16),
    ),
    bad(
        "wrong_format_version.ron",
        "format_version: this lab reads version 1, got 2",
        At::Step("wrong-version", None),
    ),
    bad(
        "duplicate_question_id.ron",
        "question id 'q1': used twice in this lesson",
        At::Step("duplicate-question", Some(1)),
    ),
    bad(
        "key_out_of_range.ron",
        "question 'q': key 'E' is out of range: the choices are labelled A to C",
        At::Step("key-out-of-range", Some(1)),
    ),
    bad(
        "graded_without_key.ron",
        "question 'q': key: expected the label of the right choice; a graded question needs one (or graded: false for a poll)",
        At::Step("no-key", Some(0)),
    ),
    bad(
        "single_answer_several_keys.ron",
        "question 'q': key: a single-answer question has exactly one right choice, got 2 (set multiple: true if several are right)",
        At::Step("several-keys", Some(0)),
    ),
    bad(
        "empty_param_range.ron",
        "param kd: expected finite min < max, got 1 to 0",
        At::Step("empty-range", Some(0)),
    ),
    bad(
        "nan_in_range.ron",
        "param kd: expected finite min < max, got NaN to 1",
        At::Step("nan-range", Some(0)),
    ),
    bad(
        "step_not_positive.ron",
        "param kd: expected a step > 0 and ≤ max − min, got 0",
        At::Step("zero-step", Some(0)),
    ),
    bad(
        "tolerance_not_positive.ron",
        "question 'q': tolerance: expected a finite number > 0, got 0",
        At::Step("zero-tolerance", Some(0)),
    ),
    bad(
        "asset_missing.ron",
        "scene: asset 'textures/no_such_texture.png' does not exist in",
        At::Step("missing-asset", Some(0)),
    ),
    bad(
        "asset_parent_dir.ron",
        "scene: asset '../../assets/textures/checker.png': expected a path relative to the course's assets/ folder, without '..' or a leading '/'",
        At::Step("parent-dir-asset", Some(0)),
    ),
    bad(
        "asset_absolute.ron",
        "scene: asset '/tmp/bumps_normal.png': expected a path relative to the course's assets/ folder, without '..' or a leading '/'",
        At::Step("absolute-asset", Some(0)),
    ),
    bad(
        "generator_not_unique.ron",
        "question 'coefficients': coefficients-v1 cannot produce a unique right answer: for (ka = 0.1, kd = 0.5, ks = 0.3) only 0 other triples",
        At::Step("generator-not-unique", Some(0)),
    ),
    bad(
        "param_not_in_scene.ron",
        "param spot_angle: the scene has no such value",
        At::Step("param-not-in-scene", Some(0)),
    ),
    bad(
        "code_marked_out_of_range.ron",
        "code: marked line 3 is outside the listing's 1 to 2",
        At::Step("marked-out-of-range", Some(0)),
    ),
    bad(
        "compare_one_panel.ron",
        "compare: expected 2 to 6 panels, got 1",
        At::Step("one-panel", Some(1)),
    ),
    bad(
        "diagram_bad_parameter.ron",
        "diagram gonio: theta_i_deg: expected 0 to 90 degrees (not including the end), got 95",
        At::Step("bad-diagram", Some(0)),
    ),
    bad(
        "doubled_parentheses.ron",
        "a variant holding one value takes its fields directly: write `Scene(field: …)`, not `Scene((field: …))`",
        At::Text(9, 36),
    ),
    bad(
        "zero_light_direction.ron",
        "scene: light 1: direction (0, 0, 0) is zero",
        At::Step("zero-light", Some(0)),
    ),
];

/// Fixtures with a test of their own below (each was a gap the first
/// version of the loader had).
const GAPS: &[&str] = &[
    "doubled_parentheses_multiline.ron",
    "hidden_param_not_in_scene.ron",
    "relative_tolerance_of_zero.ron",
    "integer_written_as_decimal.ron",
];

fn manifest() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn bad_path(file: &str) -> PathBuf {
    manifest().join("tests/fixtures/bad_lessons").join(file)
}

fn example_path() -> PathBuf {
    manifest().join("tests/fixtures/good/example.ron")
}

/// Loads one lesson file with the course loader (`shadelab check FILE`
/// runs the same parse and checks).
fn load(path: &Path) -> Result<lesson::Course, Vec<LessonError>> {
    lesson::load_files(&[path.to_path_buf()])
}

/// What is wrong with `errors` as the result of `case`, if anything.
fn mismatch(case: &Bad, errors: &[LessonError]) -> Option<String> {
    let listed = || {
        errors
            .iter()
            .map(|e| format!("    {e}"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let [e] = errors else {
        return Some(format!(
            "expected exactly one error, got {}:\n{}",
            errors.len(),
            listed()
        ));
    };
    if !e.message.contains(case.says) {
        return Some(format!(
            "expected a message containing\n    {}\ngot\n    {e}",
            case.says
        ));
    }
    let shown = e.to_string();
    match case.at {
        At::Text(line, column) => {
            let place = format!(":{line}:{column}: ");
            if (e.line, e.column) != (Some(line), Some(column)) || !shown.contains(&place) {
                return Some(format!("expected it at {line}:{column}, got\n    {e}"));
            }
            if e.lesson.is_some() || e.step.is_some() {
                return Some(format!(
                    "a parse error names no lesson or step, got\n    {e}"
                ));
            }
        }
        At::Step(id, step) => {
            if e.lesson.as_deref() != Some(id) || e.step != step {
                return Some(format!(
                    "expected it in lesson '{id}', step {step:?}, got\n    {e}"
                ));
            }
            let place = match step {
                Some(s) => format!("lesson '{id}', step {s}: "),
                None => format!("lesson '{id}': "),
            };
            if !shown.contains(&place) || e.line.is_some() {
                return Some(format!("expected `{place}` and no line, got\n    {e}"));
            }
        }
    }
    None
}

/// Loads a bad fixture and checks it failed as `case` says.
fn expect_failure(case: &Bad) -> Result<(), String> {
    let path = bad_path(case.file);
    let problem = match load(&path) {
        Ok(_) => Some("expected it to fail, but it loaded and passed every check".into()),
        Err(errors) => mismatch(case, &errors),
    };
    match problem {
        Some(p) => Err(format!("{}: {p}", case.file)),
        None => Ok(()),
    }
}

#[test]
fn bad_lessons_fail_with_their_message_at_their_place() {
    let failures: Vec<String> = BAD.iter().filter_map(|c| expect_failure(c).err()).collect();
    assert!(failures.is_empty(), "\n{}\n", failures.join("\n\n"));
}

/// A fixture nobody tests proves nothing: every file is in `BAD` or `GAPS`.
#[test]
fn every_bad_fixture_is_in_the_table() {
    let dir = manifest().join("tests/fixtures/bad_lessons");
    let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
        .expect("the fixtures folder")
        .filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".ron"))
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = BAD
        .iter()
        .map(|c| c.file)
        .chain(GAPS.iter().copied())
        .map(String::from)
        .collect();
    listed.sort();
    listed.dedup();
    assert_eq!(on_disk, listed);
}

/// The size limit is tested on a generated image, not a committed one: a
/// course folder with a 4096×1 texture (the largest allowed) and a 5000×1
/// one (too wide).
#[test]
fn too_large_asset_is_refused_and_the_largest_allowed_is_not() {
    let course = tempfile::tempdir().expect("a temporary folder");
    let assets = course.path().join("assets");
    std::fs::create_dir(&assets).expect("assets/");
    for (name, width) in [
        ("widest.png", lesson::MAX_ASSET_SIDE),
        ("too_wide.png", 5000),
    ] {
        image::RgbImage::from_pixel(width, 1, image::Rgb([128, 128, 128]))
            .save(assets.join(name))
            .expect("writes the PNG");
    }
    let file = course.path().join("big_asset.ron");
    std::fs::write(
        &file,
        r#"(
  format_version: 1,
  id: "big-asset",
  title: "Textures at and past the size limit",
  summary: "S",
  steps: [
    Scene(scene: (object: (texture: "widest.png"))),
    Scene(scene: (object: (texture: "too_wide.png"))),
  ],
)"#,
    )
    .expect("writes the lesson");
    let errors = load(&file).expect_err("a 5000 px wide texture");
    let case = bad(
        "big_asset.ron",
        "scene: asset 'too_wide.png' is 5000×1: expected at most 4096 pixels a side",
        At::Step("big-asset", Some(1)),
    );
    if let Some(p) = mismatch(&case, &errors) {
        panic!("{p}");
    }
}

// Former gaps: what the first loader and checker missed, each now caught.

/// `format_version: "1"` gives `3:18: Expected integer`: the column is the
/// blank before the value, and the message names neither the field nor
/// what was found. Wanted, e.g.:
/// `3:19: format_version: expected an integer, found the string "1"`.
#[test]
fn wrong_type_names_the_field_and_points_at_the_value() {
    expect_failure(&bad("wrong_type.ron", "format_version", At::Text(3, 19))).unwrap();
}

/// `format_version: 1.0` is reported as `4:20: Expected comma`: RON reads
/// the integer 1, then stops at the `.`. Wanted, e.g.: `4:19:
/// format_version: expected an integer, found the decimal 1.0`.
#[test]
fn integer_written_as_decimal_says_integer() {
    expect_failure(&bad(
        "integer_written_as_decimal.ron",
        "integer",
        At::Text(4, 19),
    ))
    .unwrap();
}

/// A zero direction is reported as "must be a unit vector, got [0, 0, 0]",
/// although instructors may write any non-unit direction (the loader
/// normalises it): the message should say the direction is zero.
#[test]
fn zero_light_direction_says_it_is_zero() {
    expect_failure(&bad(
        "zero_light_direction.ron",
        "zero",
        At::Step("zero-light", Some(0)),
    ))
    .unwrap();
}

/// `Scene(\n (…))`: the doubled-parenthesis hint looks only at the error's
/// own line, so a `((` broken over two lines gets a bare
/// "Expected identifier".
#[test]
fn doubled_parentheses_across_lines_get_the_hint() {
    expect_failure(&bad(
        "doubled_parentheses_multiline.ron",
        "a variant holding one value takes its fields directly",
        At::Text(11, 9),
    ))
    .unwrap();
}

/// `hidden: [Sigma]` on a scene without an Oren-Nayar BRDF hides nothing;
/// the checker accepts it silently.
#[test]
fn hidden_param_not_in_scene_is_refused() {
    expect_failure(&bad(
        "hidden_param_not_in_scene.ron",
        "hidden sigma",
        At::Step("hidden-not-in-scene", Some(0)),
    ))
    .unwrap();
}

/// `Numeric(value: 0.0, tolerance: Relative(0.05))` accepts only exactly
/// 0 (the limit is 0.05·|0|), so no student can answer it; it passes.
#[test]
fn relative_tolerance_of_zero_is_refused() {
    expect_failure(&bad(
        "relative_tolerance_of_zero.ron",
        "value 0",
        At::Step("relative-zero", Some(0)),
    ))
    .unwrap();
}

// The worked example.

/// `docs/LESSONS.md` shows the example file verbatim, after the line
/// `<!-- example.ron -->`, so the document cannot drift from the file the
/// tests check.
#[test]
fn the_document_shows_the_example_file() {
    let doc = std::fs::read_to_string(manifest().join("docs/LESSONS.md")).expect("docs/LESSONS.md");
    let file = std::fs::read_to_string(example_path()).expect("example.ron");
    let shown = doc
        .split_once("<!-- example.ron -->\n```ron\n")
        .and_then(|(_, rest)| rest.split_once("```\n"))
        .map(|(block, _)| block)
        .expect("a ```ron block after <!-- example.ron -->");
    assert!(
        shown == file,
        "docs/LESSONS.md's example differs from tests/fixtures/good/example.ron"
    );
}

fn example() -> lesson::Lesson {
    let course = load(&example_path()).unwrap_or_else(|errors| {
        let listed: Vec<String> = errors.iter().map(ToString::to_string).collect();
        panic!("the example must pass:\n{}", listed.join("\n"))
    });
    assert_eq!(course.lessons.len(), 1);
    course.lessons[0].clone()
}

/// The example passes, has every step kind and every kind of question,
/// and every figure of it renders.
#[test]
fn example_lesson_passes_and_renders() {
    let l = example();
    let mut kinds: Vec<&str> = l.steps.iter().map(Step::kind).collect();
    kinds.sort_unstable();
    kinds.dedup();
    assert_eq!(
        kinds,
        ["code", "compare", "diagram", "question", "scene", "text"]
    );
    let questions: Vec<&lesson::Question> = l.steps.iter().filter_map(Step::question).collect();
    let has = |what: &str, f: &dyn Fn(&lesson::Question) -> bool| {
        assert!(questions.iter().any(|q| f(q)), "the example lacks {what}");
    };
    has("a single-choice question", &|q| {
        q.graded
            && matches!(&q.answer, Answer::Choices { multiple: false, key, .. } if key.len() == 1)
    });
    has("a multiple-choice question with partial credit", &|q| {
        matches!(
            q.answer,
            Answer::Choices {
                multiple: true,
                partial_credit: true,
                ..
            }
        )
    });
    has("a numeric question", &|q| {
        matches!(q.answer, Answer::Numeric { .. })
    });
    has("a generated question", &|q| {
        matches!(q.answer, Answer::Generated(_))
    });
    has("a poll", &|q| !q.graded);
    let images = lesson::render_all(&l, "check", 32).expect("every figure renders");
    // Scene 1, diagram 1, compare 3, choice figures 3, the generated figure 1.
    assert_eq!(images, 9);
}

/// What `docs/LESSONS.md` promises about the example's questions: the same
/// student gets the same instance, partial credit is net-correct, a numeric
/// answer is right within its tolerance, a poll is not graded.
#[test]
fn example_questions_grade_as_documented() {
    let l = example();
    let q = |id: &str| {
        l.steps
            .iter()
            .filter_map(Step::question)
            .find(|q| q.id == id)
            .unwrap_or_else(|| panic!("question {id}"))
    };
    let credit = |id: &str, r: Response| {
        let question = q(id);
        let inst = quiz::instance(question, "ada", &l.id).expect("an instance");
        quiz::grade(question, &inst, &r).expect("grades").credit
    };
    assert_eq!(credit("light_side", Response::Choices(vec![1])), Some(1.0));
    assert_eq!(credit("light_side", Response::Choices(vec![0])), Some(0.0));
    assert_eq!(
        credit("view_dependent", Response::Choices(vec![2, 3])),
        Some(1.0)
    );
    assert_eq!(
        credit("view_dependent", Response::Choices(vec![2])),
        Some(0.5)
    );
    assert_eq!(
        credit("view_dependent", Response::Choices(vec![1, 2])),
        Some(0.0)
    );
    assert_eq!(credit("cosine", Response::Number(0.405)), Some(1.0));
    assert_eq!(credit("cosine", Response::Number(0.42)), Some(0.0));
    assert_eq!(credit("confidence", Response::Choices(vec![1])), None);

    assert_eq!(quiz::GENERATOR, "sha256+splitmix64-v1");
    let generated = q("coefficients");
    for student in ["ada", "bob", "cy"] {
        let a = quiz::instance(generated, student, &l.id).expect("draws");
        let b = quiz::instance(generated, student, &l.id).expect("draws");
        assert_eq!(a, b, "the same instance for {student}");
        assert_eq!(a.seed, quiz::seed(student, "example", "coefficients"));
        assert_eq!((a.choices.len(), a.key.len()), (3, 1));
    }
}

/// The commands `docs/LESSONS.md` shows, run on the example.
#[test]
fn example_through_the_command_line() {
    let bin = env!("CARGO_BIN_EXE_shadelab");
    let run = |args: &[&str]| {
        let out = std::process::Command::new(bin)
            .args(args)
            .current_dir(manifest())
            .output()
            .expect("runs shadelab");
        let text = String::from_utf8_lossy(&out.stdout).into_owned()
            + &String::from_utf8_lossy(&out.stderr);
        (out.status.success(), text)
    };
    let (ok, text) = run(&["check", "tests/fixtures/good/example.ron"]);
    assert!(ok && text.contains("1 lessons passed"), "{text}");
    let (ok, text) = run(&["check", "tests/fixtures/bad_lessons/syntax_error.ron"]);
    assert!(
        !ok && text.contains("syntax_error.ron:6:3: Expected comma"),
        "{text}"
    );
    let (ok, text) = run(&["lessons", "--json", "--lessons", "tests/fixtures/good"]);
    assert!(ok, "{text}");
    let json: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    assert_eq!(json[0]["id"], "example");
    assert_eq!(json[0]["steps"][7]["kind"], "question");
    assert_eq!(json[0]["steps"][7]["question"], "cosine");
    let dir = tempfile::tempdir().expect("a temporary folder");
    let png = dir.path().join("b.png");
    let png = png.to_str().expect("a UTF-8 path");
    let (ok, text) = run(&[
        "render",
        "--lessons",
        "tests/fixtures/good",
        "--lesson",
        "example",
        "--step",
        "5",
        "--choice",
        "B",
        "--size",
        "48",
        "--out",
        png,
    ]);
    assert!(ok && text.contains("lesson example, step 5"), "{text}");
}

// Never a panic, always a place.

mod fuzz {
    use super::*;
    use proptest::prelude::*;
    use proptest::sample::Index;
    use std::sync::LazyLock;

    /// The valid lessons that are mutated: the example and the course, each
    /// with the assets its folder would have.
    static SOURCES: LazyLock<Vec<(String, String, Assets)>> = LazyLock::new(|| {
        let mut paths = vec![example_path()];
        let mut course: Vec<PathBuf> = std::fs::read_dir(manifest().join("lessons"))
            .map(|rd| {
                rd.filter_map(Result::ok)
                    .map(|e| e.path())
                    .filter(|p| p.extension().is_some_and(|x| x == "ron"))
                    .collect()
            })
            .unwrap_or_default();
        course.sort();
        paths.extend(course);
        paths
            .into_iter()
            .filter_map(|p| {
                let text = std::fs::read_to_string(&p).ok()?;
                let assets = lesson::assets_for(p.parent()?);
                Some((p.display().to_string(), text, assets))
            })
            .collect()
    });

    /// Tokens RON might trip over, spliced into valid lessons.
    const TOKENS: &[&str] = &[
        "(",
        ")",
        "((",
        "))",
        "[",
        "]",
        "{",
        "}",
        ",",
        ":",
        "\"",
        "'",
        "'B'",
        "'é'",
        "\"\"",
        "NaN",
        "inf",
        "-inf",
        "-1.0",
        "0",
        "0.0",
        "1e39",
        "-0",
        "18446744073709551616",
        "0x1F",
        "true",
        "None",
        "Some(",
        "()",
        "//",
        "/*",
        "*/",
        "\n",
        "\r\n",
        "é",
        "θ·²",
        "\u{0}",
        "\u{feff}",
        "\\",
        "r#\"",
        "b\"x\"",
        "Scene",
        "Question",
        "Text",
        "Compare",
        "Generated(",
        "CoefficientsV1",
        "Gonio",
        "Lobes",
        "key",
        "graded",
        "min",
        "step",
        "marked",
        "tolerance",
        "Absolute(0.0)",
        "texture: \"../x.png\"",
        "#![enable(implicit_some)]",
    ];

    /// Byte ranges of RON tokens: strings, chars, comments, words and
    /// numbers, single punctuation. Rough, but every range is on char
    /// boundaries.
    fn tokens(s: &str) -> Vec<(usize, usize)> {
        let b: Vec<(usize, char)> = s.char_indices().collect();
        let end_of = |k: usize| b.get(k).map_or(s.len(), |&(i, _)| i);
        let mut out = Vec::new();
        let mut k = 0;
        while k < b.len() {
            let c = b[k].1;
            let start = k;
            if c.is_whitespace() {
                k += 1;
                continue;
            }
            if c == '"' || c == '\'' {
                k += 1;
                while k < b.len() && b[k].1 != c {
                    k += if b[k].1 == '\\' { 2 } else { 1 };
                }
                k += 1;
            } else if c == '/' && b.get(k + 1).map(|x| x.1) == Some('/') {
                while k < b.len() && b[k].1 != '\n' {
                    k += 1;
                }
            } else if c.is_alphanumeric() || "_.+-".contains(c) {
                while k < b.len() && (b[k].1.is_alphanumeric() || "_.+-".contains(b[k].1)) {
                    k += 1;
                }
            } else {
                k += 1;
            }
            out.push((b[start].0, end_of(k.min(b.len()))));
        }
        out
    }

    fn floor(s: &str, i: usize) -> usize {
        let mut i = i.min(s.len());
        while !s.is_char_boundary(i) {
            i -= 1;
        }
        i
    }

    #[derive(Debug, Clone)]
    enum Edit {
        Delete(Index, usize),
        Duplicate(Index, usize),
        Replace(Index, usize, &'static str),
        DeleteToken(Index),
        DuplicateToken(Index),
        /// Replaces a token with another of the same text.
        SwapToken(Index, Index),
        ReplaceToken(Index, &'static str),
        /// Replaces a number with another, often an extreme one: the edit
        /// most likely to keep the lesson readable and reach the checker.
        ReplaceNumber(Index, &'static str),
    }

    /// Numbers at and past the edges of every range the checker tests.
    const NUMBERS: &[&str] = &[
        "NaN",
        "inf",
        "-inf",
        "-1.0",
        "-1",
        "0",
        "0.0",
        "-0.0",
        "1e-45",
        "1e39",
        "1e7",
        "1e300",
        "0.5",
        "1",
        "2",
        "6",
        "7",
        "90.0",
        "180.0",
        "366",
        "367",
        "1024",
        "4294967296",
        "18446744073709551615",
    ];

    fn number_edit() -> impl Strategy<Value = Edit> {
        (any::<Index>(), proptest::sample::select(NUMBERS))
            .prop_map(|(i, n)| Edit::ReplaceNumber(i, n))
    }

    fn edit() -> impl Strategy<Value = Edit> {
        let token = proptest::sample::select(TOKENS);
        prop_oneof![
            (any::<Index>(), 1..64usize).prop_map(|(i, n)| Edit::Delete(i, n)),
            (any::<Index>(), 1..64usize).prop_map(|(i, n)| Edit::Duplicate(i, n)),
            (any::<Index>(), 0..8usize, token.clone()).prop_map(|(i, n, t)| Edit::Replace(i, n, t)),
            any::<Index>().prop_map(Edit::DeleteToken),
            any::<Index>().prop_map(Edit::DuplicateToken),
            (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Edit::SwapToken(a, b)),
            (any::<Index>(), token).prop_map(|(i, t)| Edit::ReplaceToken(i, t)),
        ]
    }

    fn apply(s: &mut String, e: &Edit) {
        let range = |s: &str, i: &Index, n: usize| {
            let a = floor(s, i.index(s.len() + 1));
            (a, floor(s, a + n))
        };
        let toks = tokens(s);
        let tok = |i: &Index| (!toks.is_empty()).then(|| toks[i.index(toks.len())]);
        match e {
            Edit::Delete(i, n) => {
                let (a, b) = range(s, i, *n);
                s.replace_range(a..b, "");
            }
            Edit::Duplicate(i, n) => {
                let (a, b) = range(s, i, *n);
                let copy = s[a..b].to_string();
                s.insert_str(b, &copy);
            }
            Edit::Replace(i, n, t) => {
                let (a, b) = range(s, i, *n);
                s.replace_range(a..b, t);
            }
            Edit::DeleteToken(i) => {
                if let Some((a, b)) = tok(i) {
                    s.replace_range(a..b, "");
                }
            }
            Edit::DuplicateToken(i) => {
                if let Some((a, b)) = tok(i) {
                    let copy = s[a..b].to_string();
                    s.insert_str(b, &copy);
                }
            }
            Edit::SwapToken(i, j) => {
                if let (Some((a, b)), Some((c, d))) = (tok(i), tok(j)) {
                    let other = s[c..d].to_string();
                    s.replace_range(a..b, &other);
                }
            }
            Edit::ReplaceToken(i, t) => {
                if let Some((a, b)) = tok(i) {
                    s.replace_range(a..b, t);
                }
            }
            Edit::ReplaceNumber(i, n) => {
                let numbers: Vec<(usize, usize)> = toks
                    .iter()
                    .copied()
                    .filter(|&(a, _)| s[a..].starts_with(|c: char| c.is_ascii_digit() || c == '-'))
                    .collect();
                if !numbers.is_empty() {
                    let (a, b) = numbers[i.index(numbers.len())];
                    s.replace_range(a..b, n);
                }
            }
        }
    }

    /// A parse error has a line and a column inside the text: lines count
    /// from 1 to the number of '\n' + 1, columns (in chars) from 1 to one
    /// past the line's end.
    fn located(src: &str, e: &LessonError) -> Result<(), TestCaseError> {
        let (Some(line), Some(column)) = (e.line, e.column) else {
            return Err(TestCaseError::fail(format!("no line and column: {e}")));
        };
        let lines: Vec<&str> = src.split('\n').collect();
        prop_assert!(
            (1..=lines.len()).contains(&line),
            "line {line} of {}: {e}",
            lines.len()
        );
        let width = lines[line - 1].chars().count();
        prop_assert!(
            (1..=width + 1).contains(&column),
            "column {column} of a {width}-char line: {e}"
        );
        prop_assert!(e.lesson.is_none() && e.step.is_none(), "{e}");
        Ok(())
    }

    /// Parses `src` and, when that succeeds, checks it: never a panic;
    /// every parse failure located; every check error names the lesson.
    fn exercise(src: &str, assets: &Assets) -> Result<(), TestCaseError> {
        match lesson::parse(src, "fuzz.ron") {
            Err(e) => located(src, &e),
            Ok(l) => {
                for e in lesson::check_lesson(&l, "fuzz.ron", assets) {
                    prop_assert_eq!(e.lesson.as_deref(), Some(l.id.as_str()), "{}", e);
                }
                Ok(())
            }
        }
    }

    /// `cases` by default, or `PROPTEST_CASES` for a longer run
    /// (`PROPTEST_CASES=100000 cargo test --test lesson_fixtures fuzz`).
    /// Failures are not persisted to a regressions file: proptest prints the
    /// shrunk input, which belongs in a fixture.
    fn config(cases: u32) -> ProptestConfig {
        let cases = std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(cases);
        ProptestConfig {
            cases,
            failure_persistence: None,
            ..ProptestConfig::default()
        }
    }

    proptest! {
        #![proptest_config(config(1000))]

        #[test]
        fn arbitrary_text_never_panics(src in any::<String>()) {
            exercise(&src, &Assets::Embedded)?;
        }

        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..256)) {
            exercise(&String::from_utf8_lossy(&bytes), &Assets::Embedded)?;
        }

        /// Text made of RON's own characters gets past the first token.
        #[test]
        fn ron_like_text_never_panics(src in "[(){}\\[\\],:'\"a-z_A-Z0-9.+\\- \n/*#!]{0,160}") {
            exercise(&src, &Assets::Embedded)?;
        }
    }

    proptest! {
        #![proptest_config(config(1000))]

        /// Valid lessons with one to four random edits.
        #[test]
        fn mutated_lessons_never_panic(
            which in any::<Index>(),
            edits in proptest::collection::vec(edit(), 1..5),
        ) {
            let (_, text, assets) = &SOURCES[which.index(SOURCES.len())];
            let mut src = text.clone();
            for e in &edits {
                apply(&mut src, e);
            }
            exercise(&src, assets)?;
        }
    }

    // Fewer cases: nearly all of these reach the checker, which draws every
    // diagram (0.3 s for lesson 09's PTM error maps).
    proptest! {
        #![proptest_config(config(200))]

        /// Valid lessons with one to three numbers replaced.
        #[test]
        fn lessons_with_extreme_numbers_never_panic(
            which in any::<Index>(),
            edits in proptest::collection::vec(number_edit(), 1..4),
        ) {
            let (_, text, assets) = &SOURCES[which.index(SOURCES.len())];
            let mut src = text.clone();
            for e in &edits {
                apply(&mut src, e);
            }
            exercise(&src, assets)?;
        }
    }

    /// The mutated sources are valid before mutation (else the mutation
    /// test would mostly exercise one early error).
    #[test]
    fn sources_parse_unmutated() {
        assert!(SOURCES.len() >= 2, "the example and at least one lesson");
        for (file, text, _) in SOURCES.iter() {
            if let Err(e) = lesson::parse(text, file) {
                panic!("{e}");
            }
        }
    }

    #[test]
    fn tokens_cover_the_text_on_char_boundaries() {
        let s = "Scene(title: \"θ·²\", key: ['B'], x: -1.5e3) // c\n)";
        let t: Vec<&str> = tokens(s).into_iter().map(|(a, b)| &s[a..b]).collect();
        assert_eq!(
            t,
            [
                "Scene",
                "(",
                "title",
                ":",
                "\"θ·²\"",
                ",",
                "key",
                ":",
                "[",
                "'B'",
                "]",
                ",",
                "x",
                ":",
                "-1.5e3",
                ")",
                "// c",
                ")"
            ]
        );
    }
}

//! Instructor reports and exam bundles: a hand-written fixture with its
//! expected report and gradebook, tampering, parameterised questions, exam
//! keys, and a class of 300 synthetic students timed.

use shadelab::lesson::{self, Answer, LABELS, Lesson, Step, without_answers};
use shadelab::log::exam::{self, ExamError, ExamKey, KeyAnswer};
use shadelab::log::report::{self, Kind, ProblemKind};
use shadelab::log::{AnswerValue, Event, EventKind, Grade, Mode, rfc3339};
use shadelab::quiz::{self, Response, SplitMix64};
use std::path::{Path, PathBuf};
use std::time::Instant;

const FIXTURE: &str = "tests/fixtures/report";
const LOGS: [&str; 4] = ["ada.jsonl", "bob.jsonl", "cy.jsonl", "dee.jsonl"];
/// The hashes the fixture's logs carry, copied from `print_embedded_hashes`.
const DIFFUSE: &str = "90810b4a88c20bfcfedc3093323ed1c6230abc36beb3c56c0445b405021ef24d";
const SPECULAR: &str = "030cfa3a21caca3cf81146b07b6c11de24ccefe50e5275072ed0d6547f340235";

fn fixture(name: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(FIXTURE)
        .join(name);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn fixture_logs() -> Vec<(String, String)> {
    LOGS.iter().map(|n| (n.to_string(), fixture(n))).collect()
}

/// The fixture's lessons: copies of the embedded `diffuse` and `specular`
/// as they were when the logs were written, so that editing the course
/// does not change their hashes.
fn fixture_lessons() -> Vec<Lesson> {
    ["lessons/02_diffuse.ron", "lessons/03_specular.ron"]
        .iter()
        .map(|f| lesson::parse(&fixture(f), f).expect("a fixture lesson parses"))
        .collect()
}

fn embedded() -> Vec<Lesson> {
    lesson::load_embedded()
        .expect("the embedded course loads")
        .lessons
}

fn hash_of(lessons: &[Lesson], id: &str) -> String {
    lesson::lesson_hash(lessons.iter().find(|l| l.id == id).expect("lesson"))
}

/// The fixture's report and gradebook equal the hand-written expectations
/// (`expected_report.txt`, `expected.csv`), which were worked out from the
/// rules, not printed by this code.
#[test]
fn hand_written_fixture_gives_the_expected_report_and_csv() {
    let lessons = fixture_lessons();
    assert_eq!(
        (
            hash_of(&lessons, "diffuse").as_str(),
            hash_of(&lessons, "specular").as_str()
        ),
        (DIFFUSE, SPECULAR),
        "the lesson format changed the hashes: update the lesson_hash in tests/fixtures/report/*.jsonl (see print_embedded_hashes)"
    );
    let roster = report::parse_roster(&fixture("roster.csv"));
    assert_eq!(roster, ["ada", "bob", "cy", "eve"]);
    let r = report::build(&fixture_logs(), &lessons, None, Some(&roster));
    assert_eq!(r.text(), fixture("expected_report.txt"), "\n{}", r.text());
    assert_eq!(r.csv(), fixture("expected.csv"));
}

/// Editing `correct` in a log is caught: the report flags the line and
/// counts its own grade.
#[test]
fn a_tampered_correct_is_flagged_and_overruled() {
    let honest = fixture("ada.jsonl");
    // Line 6: ada's first, wrong answer to seasons_cause.
    let tampered: String = honest
        .lines()
        .enumerate()
        .map(|(i, l)| {
            let l = if i == 5 {
                l.replace(
                    "\"correct\":false,\"credit\":0.0",
                    "\"correct\":true,\"credit\":1.0",
                )
            } else {
                l.to_string()
            };
            l + "\n"
        })
        .collect();
    assert_ne!(tampered, honest);
    let lessons = fixture_lessons();
    let clean = report::build(&[("ada.jsonl".into(), honest)], &lessons, None, None);
    assert!(clean.problems.is_empty(), "{:?}", clean.problems);
    let r = report::build(&[("ada.jsonl".into(), tampered)], &lessons, None, None);
    let flagged: Vec<_> = r
        .problems
        .iter()
        .filter(|p| p.kind == ProblemKind::Disagreement)
        .collect();
    assert_eq!(flagged.len(), 1, "{:?}", r.problems);
    assert_eq!(
        (flagged[0].file.as_str(), flagged[0].line),
        ("ada.jsonl", 6)
    );
    assert!(
        flagged[0].message.contains("logged right, re-graded wrong"),
        "{}",
        flagged[0].message
    );
    // Still one right first attempt (cube_fraction), not two.
    assert_eq!(r.students[0].first_attempt, 1);
    assert_eq!(r.counts.regraded - r.counts.agreed, 1);
}

#[allow(clippy::too_many_arguments)]
fn answer_event(
    student: &str,
    secs: i64,
    lesson: &Lesson,
    question: &str,
    seed: u64,
    mode: Mode,
    answer: AnswerValue,
    grade: (Option<bool>, Option<f64>),
    attempt: u32,
) -> Event {
    let mut e = Event::new(
        EventKind::Answer,
        rfc3339(1_796_119_200 + secs, 0),
        student,
        &format!("s-{student}"),
    );
    e.lesson = Some(lesson.id.clone());
    e.lesson_hash = Some(lesson::lesson_hash(lesson));
    e.question = Some(question.into());
    e.seed = Some(seed.to_string());
    e.mode = Some(mode);
    e.answer = Some(answer);
    e.correct = grade.0.map_or(Grade::Null, Grade::Value);
    e.credit = grade.1.map_or(Grade::Null, Grade::Value);
    e.attempt = Some(attempt);
    e.after_reveal = Some(false);
    e.ms = Some(1000);
    e
}

fn lines(events: &[Event]) -> String {
    events.iter().map(|e| e.to_line() + "\n").collect()
}

/// A parameterised answer is re-graded by re-drawing the student's instance
/// from the logged seed; a wrong claim and a borrowed seed are flagged.
#[test]
fn generated_answers_are_regraded_from_the_seed() {
    let lessons = embedded();
    let phong = lessons
        .iter()
        .find(|l| l.id == "phong-model")
        .expect("phong-model");
    let q = phong
        .steps
        .iter()
        .filter_map(Step::question)
        .find(|q| q.id == "coefficients_generated")
        .expect("the generated question");
    let inst = quiz::instance(q, "zoe", &phong.id).expect("draws");
    let right = inst.key[0];
    let wrong = (right + 1) % inst.choices.len();
    let label = |i: usize| AnswerValue::Labels(vec![LABELS[i].to_string()]);
    let qid = "coefficients_generated";
    let events = vec![
        // Honest and right.
        answer_event(
            "zoe",
            0,
            phong,
            qid,
            inst.seed,
            Mode::Graded,
            label(right),
            (Some(true), Some(1.0)),
            1,
        ),
        // A wrong choice logged as right.
        answer_event(
            "zoe",
            5,
            phong,
            qid,
            inst.seed,
            Mode::Graded,
            label(wrong),
            (Some(true), Some(1.0)),
            2,
        ),
        // Ann answers with zoe's seed (and zoe's right label).
        answer_event(
            "ann",
            9,
            phong,
            qid,
            inst.seed,
            Mode::Graded,
            label(right),
            (Some(true), Some(1.0)),
            1,
        ),
    ];
    let r = report::build(&[("g.jsonl".into(), lines(&events))], &lessons, None, None);
    let kinds: Vec<(usize, ProblemKind)> = r.problems.iter().map(|p| (p.line, p.kind)).collect();
    assert_eq!(
        kinds,
        [(2, ProblemKind::Disagreement), (3, ProblemKind::Seed)],
        "{:?}",
        r.problems
    );
    assert_eq!((r.counts.regraded, r.counts.agreed), (3, 2));
    let stats = &r.questions[0];
    assert_eq!(stats.kind, Kind::Generated);
    let bars: Vec<&str> = stats.bars.iter().map(|b| b.label.as_str()).collect();
    assert_eq!(bars, ["right", "wrong"], "right/wrong only");
}

/// Bad, torn and duplicate lines of any shape are reported, never a panic,
/// and the good lines around them still count.
#[test]
fn garbage_never_crashes_and_is_located() {
    let good = fixture("ada.jsonl");
    let mut text = String::new();
    for (i, l) in good.lines().enumerate() {
        text.push_str(l);
        text.push('\n');
        match i {
            1 => text.push_str("\u{0}\u{1}binary\u{fffd}\n"),
            3 => text.push_str("{\"v\":2,\"t\":\"x\"}\n"),
            4 => text.push_str(&l[..l.len() / 2]), // torn, then the next record runs on
            _ => {}
        }
    }
    text.push_str("[1,2,3]\n\n   \n{\"v\":1}");
    let r = report::build(&[("x.jsonl".into(), text)], &fixture_lessons(), None, None);
    let found: Vec<(usize, ProblemKind)> = r.problems.iter().map(|p| (p.line, p.kind)).collect();
    assert_eq!(
        found,
        [
            (3, ProblemKind::Bad),
            (6, ProblemKind::Bad),
            (8, ProblemKind::Bad),
            (13, ProblemKind::Bad),
            (16, ProblemKind::Torn),
        ],
        "{:#?}",
        r.problems
    );
    // Line 8 is half a record with the next one run into it: both lost.
    assert_eq!(r.counts.events, 9);
}

/// An exam bundle holds no answers, reads back as the same lesson versions,
/// carries the assets, and keeps parameterised questions out unless asked;
/// the key grades exam-mode answers in the report.
#[test]
fn exam_bundle_and_key_grade_exam_answers() {
    let course_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("lessons");
    let tmp = tempfile::tempdir().expect("temp dir");
    let out = tmp.path().join("student");
    let key_path = tmp.path().join("key.ron");
    match exam::write_bundle(&course_dir, &out, &key_path, false) {
        Err(ExamError::Generated(v)) => {
            assert!(
                v.contains(&"phong-model/coefficients_generated".to_string()),
                "{v:?}"
            );
        }
        other => panic!("expected the generated question refused, got {other:?}"),
    }
    assert!(
        !key_path.exists() && !out.exists(),
        "nothing written on refusal"
    );
    assert!(matches!(
        exam::write_bundle(&course_dir, &out, &out.join("key.ron"), true),
        Err(ExamError::Io { .. })
    ));
    let s = exam::write_bundle(&course_dir, &out, &key_path, true).expect("writes");
    assert_eq!(s.generated, ["phong-model/coefficients_generated"]);
    assert!(s.assets_copied > 0 && out.join("assets").is_dir());
    assert!(out.join(exam::EXAM_MARKER).is_file());

    let key = ExamKey::parse(&std::fs::read_to_string(&key_path).expect("key"), "key.ron")
        .expect("the key reads back");
    let mut student_files: Vec<PathBuf> = std::fs::read_dir(&out)
        .expect("bundle")
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    student_files.sort();
    assert_eq!(student_files.len(), key.lessons.len());
    for f in &student_files {
        let text = std::fs::read_to_string(f).expect("lesson file");
        let l = lesson::parse(&text, &f.display().to_string()).expect("parses");
        assert_eq!(without_answers(&l), l, "{}: no answers left", l.id);
        assert!(!text.contains("explanation: \"Right"), "{}", f.display());
        // The key names the version students will log: the copy as read.
        assert_eq!(key.lessons[&l.id].lesson_hash, lesson::lesson_hash(&l));
    }
    let diffuse = &lesson::parse(
        &std::fs::read_to_string(out.join("02_diffuse.ron")).expect("copy"),
        "02_diffuse.ron",
    )
    .expect("parses");
    match &key.lessons["diffuse"].questions["seasons_cause"].answer {
        KeyAnswer::Choices { key, choices, .. } => {
            assert_eq!((key.as_slice(), *choices), (&['B'][..], 4))
        }
        other => panic!("{other:?}"),
    }

    // Exam answers: ungraded in the log, graded by the key afterwards.
    let exam_answer = |who: &str, secs, q: &str, a: AnswerValue| {
        answer_event(who, secs, diffuse, q, 0, Mode::Exam, a, (None, None), 1)
    };
    let events = vec![
        exam_answer(
            "ada",
            0,
            "seasons_cause",
            AnswerValue::Labels(vec!["B".into()]),
        ),
        exam_answer("ada", 1, "cube_fraction", AnswerValue::Number(0.3)),
        exam_answer(
            "bob",
            2,
            "seasons_cause",
            AnswerValue::Labels(vec!["D".into()]),
        ),
        exam_answer("bob", 3, "cube_fraction", AnswerValue::Number(0.505)),
    ];
    let logs = [("exam.jsonl".to_string(), lines(&events))];
    // Without the key or lessons, nothing can be graded.
    let r = report::build(&logs, &[], None, None);
    assert_eq!((r.counts.exam_graded, r.counts.unverified), (0, 4));
    assert_eq!(
        r.csv(),
        "student,diffuse,seen,participation,first_attempt,score\nada,0,0,2,0,0\nbob,0,0,2,0,0\n"
    );
    let r = report::build(&logs, &[], Some(&key), None);
    assert_eq!((r.counts.exam_graded, r.counts.unverified), (4, 0));
    assert!(r.problems.is_empty(), "{:?}", r.problems);
    assert_eq!(
        r.csv(),
        "student,diffuse,seen,participation,first_attempt,score\nada,1,0,2,1,1\nbob,1,0,2,1,1\n"
    );
}

/// The key format refuses what it does not know and labels out of range.
#[test]
fn keys_are_checked() {
    let bad_label = "(format_version: 1, lessons: {\"l\": (lesson_hash: \"h\", questions: {\"q\": (answer: Choices(key: ['E'], choices: 4))})})";
    let e = ExamKey::parse(bad_label, "k.ron").expect_err("E is not among 4 choices");
    assert!(e.to_string().contains("l/q: key 'E'"), "{e}");
    let unknown = "(format_version: 1, lessons: {}, extra: 1)";
    assert!(ExamKey::parse(unknown, "k.ron").is_err());
    let v2 = "(format_version: 2, lessons: {})";
    assert!(
        ExamKey::parse(v2, "k.ron")
            .unwrap_err()
            .to_string()
            .contains("format_version")
    );
    let ok = "(format_version: 1, lessons: {\"l\": (lesson_hash: \"h\", questions: {\"q\": (answer: Numeric(value: 0.5, tolerance: Absolute(0.01)))})})";
    let k = ExamKey::parse(ok, "k.ron").expect("reads");
    assert!(k.question("l", "h", "q").is_some());
    assert!(k.question("l", "other-version", "q").is_none());
}

#[test]
fn roster_csv_first_column_with_optional_header() {
    assert_eq!(
        report::parse_roster("\u{feff}ID,Name\n\"o'neil, p\",P\nann\n\nann\n"),
        ["o'neil, p", "ann"]
    );
    assert_eq!(report::parse_roster("ann,x\nbob"), ["ann", "bob"]);
}

#[test]
fn charts_are_pngs_one_per_question() {
    let r = report::build(&fixture_logs(), &fixture_lessons(), None, None);
    let charts = r.charts(640, 400).expect("draws");
    let names: Vec<&str> = charts.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "diffuse.cube_fraction.png",
            "diffuse.seasons_cause.png",
            "diffuse.participation_survey.png",
            "specular.blinn_wider.png"
        ]
    );
    for (_, png) in &charts {
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    }
}

/// Synthetic logs of a class: `n` students, each working through every
/// question of the course (a few wrong first tries, a reset, a poll), with
/// garbage lines mixed in. Returns the number of garbage lines.
fn synthetic_class(dir: &Path, n: usize, lessons: &[Lesson]) -> usize {
    let mut garbage = 0;
    for s in 0..n {
        let student = format!("student{s:03}");
        let session = format!("s-{s}");
        let mut rng = SplitMix64::new(s as u64 + 1);
        let mut t = 1_796_119_200 + (s as i64) * 7;
        let mut out = String::new();
        let push = |out: &mut String, e: Event| {
            out.push_str(&e.to_line());
            out.push('\n');
        };
        let mut tick = || {
            t += 3;
            rfc3339(t, 0)
        };
        push(
            &mut out,
            Event::new(EventKind::SessionStart, tick(), &student, &session),
        );
        for l in lessons {
            let h = lesson::lesson_hash(l);
            let mut e = Event::new(EventKind::LessonOpen, tick(), &student, &session);
            e.lesson = Some(l.id.clone());
            push(&mut out, e);
            for (i, step) in l.steps.iter().enumerate() {
                let mut v = Event::new(EventKind::StepView, tick(), &student, &session);
                v.lesson = Some(l.id.clone());
                v.step = Some(i);
                let Step::Question(q) = step else {
                    push(&mut out, v);
                    continue;
                };
                v.question = Some(q.id.clone());
                push(&mut out, v);
                let Ok(inst) = quiz::instance(q, &student, &l.id) else {
                    continue;
                };
                for attempt in 1..=2u32 {
                    let pick_right = attempt == 2 || rng.below(3) > 0;
                    let (resp, value) = match (&q.answer, inst.numeric) {
                        (_, Some((x, _))) => {
                            let x = if pick_right { x } else { x + 10.0 };
                            (Response::Number(x), AnswerValue::Number(x))
                        }
                        (Answer::Choices { .. } | Answer::Generated(_), None) => {
                            let n = inst.choices.len();
                            let picked = if pick_right && !inst.key.is_empty() {
                                inst.key.clone()
                            } else {
                                vec![rng.below(n)]
                            };
                            let labels = picked.iter().map(|&i| LABELS[i].to_string()).collect();
                            (Response::Choices(picked), AnswerValue::Labels(labels))
                        }
                        _ => continue,
                    };
                    let g = quiz::grade(q, &inst, &resp).expect("grades");
                    let mut a = Event::new(EventKind::Answer, tick(), &student, &session);
                    a.lesson = Some(l.id.clone());
                    a.lesson_hash = Some(h.clone());
                    a.question = Some(q.id.clone());
                    a.seed = Some(inst.seed.to_string());
                    a.mode = Some(if q.graded { Mode::Graded } else { Mode::Poll });
                    a.answer = Some(value);
                    a.correct = g.correct.map_or(Grade::Null, Grade::Value);
                    a.credit = g.credit.map_or(Grade::Null, Grade::Value);
                    a.attempt = Some(attempt);
                    a.after_reveal = Some(false);
                    a.ms = Some(1000);
                    push(&mut out, a);
                    if g.correct != Some(false) {
                        break;
                    }
                }
                if rng.below(40) == 0 {
                    out.push_str("#### not a record\n");
                    garbage += 1;
                }
            }
        }
        if s % 10 == 0 {
            // A crash mid-write: the file ends in half a record.
            out.push_str("{\"v\":1,\"t\":\"2026-12-01");
            garbage += 1;
        } else {
            push(
                &mut out,
                Event::new(EventKind::SessionEnd, tick(), &student, &session),
            );
        }
        std::fs::write(dir.join(format!("{student}.jsonl")), out).expect("write log");
    }
    garbage
}

/// A class's logs take seconds: 300 students over the whole course,
/// garbage included, read from disk, merged, re-graded (parameterised
/// questions re-drawn per student), and written out as text and CSV.
#[test]
fn three_hundred_students_in_seconds() {
    let lessons = embedded();
    let tmp = tempfile::tempdir().expect("temp dir");
    // SHADELAB_CLASS_DIR=DIR keeps the class's logs there, to time
    // `shadelab report DIR` too.
    let dir = std::env::var_os("SHADELAB_CLASS_DIR")
        .map_or_else(|| tmp.path().to_path_buf(), PathBuf::from);
    std::fs::create_dir_all(&dir).expect("class dir");
    let garbage = synthetic_class(&dir, 300, &lessons);
    let start = Instant::now();
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("dir")
        .filter_map(Result::ok)
        .map(|e| e.path())
        .collect();
    paths.sort();
    let logs: Vec<(String, String)> = paths
        .iter()
        .map(|p| {
            let b = std::fs::read(p).expect("read");
            (
                p.display().to_string(),
                String::from_utf8_lossy(&b).into_owned(),
            )
        })
        .collect();
    let read = start.elapsed();
    let r = report::build(&logs, &lessons, None, None);
    let built = start.elapsed();
    let text = r.text();
    let csv = r.csv();
    let total = start.elapsed();
    println!(
        "300 students: {} lines, {} answers; read {:.0} ms, report {:.0} ms, total {:.0} ms ({} text bytes, {} csv bytes)",
        r.counts.lines,
        r.counts.answers,
        read.as_secs_f64() * 1e3,
        (built - read).as_secs_f64() * 1e3,
        total.as_secs_f64() * 1e3,
        text.len(),
        csv.len()
    );
    assert_eq!(r.counts.bad + r.counts.torn, garbage);
    assert_eq!(
        r.counts.regraded,
        r.counts.agreed,
        "{:?}",
        &r.problems[..r.problems.len().min(5)]
    );
    assert_eq!(r.students.len(), 300);
    assert_eq!(csv.lines().count(), 301);
    assert!(total.as_secs_f64() < 30.0, "took {total:?}");
}

/// Prints what a hand-written fixture needs: each embedded lesson's hash and
/// its questions with their step indices. Run with `--ignored --nocapture`.
#[test]
#[ignore]
fn print_embedded_hashes() {
    for l in &embedded() {
        println!("{} {}", l.id, lesson::lesson_hash(l));
        for (i, s) in l.steps.iter().enumerate() {
            if let Step::Question(q) = s {
                let kind = match &q.answer {
                    Answer::Choices { choices, key, .. } => {
                        format!("choices {} key {:?}", choices.len(), key)
                    }
                    Answer::Numeric {
                        value, tolerance, ..
                    } => format!("numeric {value} {tolerance:?}"),
                    Answer::Generated(_) => "generated".into(),
                };
                println!("  step {i} {} {kind} graded={}", q.id, q.graded);
            }
        }
    }
}

//! The whole course, the way egui's demo test loops over every demo: every
//! lesson in `lessons/` is loaded, checked, rendered, and every question
//! answered with its key (right answers grade right, wrong ones wrong).

use shadelab::lesson::{self, Answer, Step, Tolerance};
use shadelab::quiz::{self, Response};

#[test]
fn the_embedded_course_is_the_lessons_folder() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/lessons");
    let mut on_disk: Vec<String> = std::fs::read_dir(dir)
        .expect("lessons/")
        .filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".ron"))
        .collect();
    on_disk.sort();
    let embedded: Vec<String> = lesson::LESSON_FILES
        .iter()
        .map(|(n, _)| n.to_string())
        .collect();
    assert_eq!(embedded, on_disk);
    for (name, text) in lesson::LESSON_FILES {
        let disk = std::fs::read_to_string(format!("{dir}/{name}")).expect("readable");
        assert_eq!(*text, disk, "{name} is embedded as it is on disk");
    }
}

#[test]
fn every_lesson_loads_checks_renders_and_grades_its_key() {
    let course = match lesson::load_embedded() {
        Ok(c) => c,
        Err(errors) => panic!(
            "the course has problems:\n{}",
            errors
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join("\n")
        ),
    };
    assert!(
        course.lessons.len() >= 10,
        "the whole lecture: {} lessons",
        course.lessons.len()
    );
    let mut questions = 0;
    for l in &course.lessons {
        let images =
            lesson::render_all(l, "student-1", 48).unwrap_or_else(|e| panic!("{}: {e}", l.id));
        assert!(images > 0, "{} shows something", l.id);
        let n_questions = l.steps.iter().filter(|s| s.question().is_some()).count();
        assert!(
            n_questions >= 3,
            "{}: at least three questions, has {n_questions}",
            l.id
        );
        for step in &l.steps {
            let Step::Question(q) = step else { continue };
            questions += 1;
            for student in ["student-1", "student-2"] {
                let inst = quiz::instance(q, student, &l.id)
                    .unwrap_or_else(|e| panic!("{}/{}: {e}", l.id, q.id));
                let grade = |r: Response| {
                    quiz::grade(q, &inst, &r).unwrap_or_else(|e| panic!("{}/{}: {e}", l.id, q.id))
                };
                match (&q.answer, inst.numeric) {
                    (Answer::Numeric { .. }, Some((value, tol))) => {
                        let t = match tol {
                            Tolerance::Absolute(t) => t,
                            Tolerance::Relative(t) => t * value.abs(),
                        };
                        assert_eq!(
                            grade(Response::Number(value)).correct,
                            Some(true),
                            "{}/{}",
                            l.id,
                            q.id
                        );
                        let off = grade(Response::Number(value + 10.0 * t + 1e-9));
                        assert_eq!(off.correct, Some(false), "{}/{}", l.id, q.id);
                    }
                    _ => {
                        // A poll has no key: any choice is an answer.
                        let key = if inst.key.is_empty() {
                            vec![0]
                        } else {
                            inst.key.clone()
                        };
                        let right = grade(Response::Choices(key));
                        if q.graded {
                            assert_eq!(right.correct, Some(true), "{}/{}", l.id, q.id);
                            assert_eq!(right.credit, Some(1.0));
                        } else {
                            assert_eq!(right.correct, None, "{}/{} is a poll", l.id, q.id);
                        }
                        for i in 0..inst.choices.len() {
                            if inst.key.contains(&i) {
                                continue;
                            }
                            let wrong = if inst.multiple {
                                let mut v = inst.key.clone();
                                v.push(i);
                                v
                            } else {
                                vec![i]
                            };
                            let g = grade(Response::Choices(wrong));
                            if q.graded {
                                assert_eq!(g.correct, Some(false), "{}/{}: choice {i}", l.id, q.id);
                            } else {
                                assert_eq!(g.credit, None);
                            }
                        }
                        for c in &inst.choices {
                            assert!(
                                !c.explanation.trim().is_empty(),
                                "{}/{}: every choice is explained",
                                l.id,
                                q.id
                            );
                        }
                    }
                }
            }
        }
    }
    println!("{} lessons, {questions} questions", course.lessons.len());
}

/// A lesson an instructor wrote from `docs/LESSONS.md` alone (no source,
/// no other lesson) passes the checker and renders.
#[test]
fn a_lesson_written_from_the_docs_alone_passes() {
    let path = std::path::PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/instructor/two_lights.ron"
    ));
    let course = lesson::load_files(&[path]).unwrap_or_else(|errors| {
        panic!(
            "{}",
            errors
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join("\n")
        )
    });
    let l = &course.lessons[0];
    assert!(lesson::render_all(l, "instructor", 48).expect("renders") > 0);
}

//! A scripted sequence of actions produces exactly the expected log lines.

use shadelab::app::{Clock, CourseLab, LabAction, LabOutcome};
use shadelab::lesson::{self, Assets};
use shadelab::log::Event;
use std::cell::Cell;

/// A clock that ticks one second per event and 1.5 s per `millis` read.
struct FakeClock {
    secs: Cell<i64>,
    millis: Cell<u64>,
}

impl Clock for FakeClock {
    fn now(&self) -> String {
        let s = self.secs.get();
        self.secs.set(s + 1);
        shadelab::log::rfc3339(1_796_119_200 + s, 123)
    }
    fn millis(&self) -> u64 {
        let m = self.millis.get();
        self.millis.set(m + 1500);
        m
    }
}

const LESSON: &str = r#"(
    format_version: 1, id: "tiny", title: "Tiny", summary: "A test lesson.",
    steps: [
        Scene(scene: (), params: [(param: Ka, min: 0.0, max: 1.0, step: 0.05)]),
        Question(id: "pick", prompt: "Which?", answer: Choices(
            choices: [(text: "one", explanation: "No."), (text: "two", explanation: "Yes.")],
            key: ['B'])),
        Question(id: "poll", prompt: "How sure?", graded: false, answer: Choices(
            choices: [(text: "very", explanation: "Noted."), (text: "not", explanation: "Noted.")],
            key: [])),
    ],
)"#;

#[test]
fn scripted_actions_write_exactly_these_lines() {
    let course = lesson::load_course(vec![("tiny.ron".into(), LESSON.into())], Assets::Embedded)
        .expect("the lesson is valid");
    let hash = lesson::lesson_hash(&course.lessons[0]);
    let clock = FakeClock {
        secs: Cell::new(0),
        millis: Cell::new(0),
    };
    let (mut lab, out) = CourseLab::new(course, "ada", "s-1", Vec::<Event>::new(), clock);
    assert_eq!(out, LabOutcome::Changed);
    let script = [
        LabAction::OpenLesson(0),
        LabAction::SetParam(lesson::ParamKind::Ka, 0.4),
        LabAction::NextStep,
        LabAction::Choose(0),
        LabAction::Submit,
        LabAction::Choose(1),
        LabAction::Submit,
        LabAction::NextStep,
        LabAction::Choose(1),
        LabAction::Submit,
        LabAction::Reset {
            lesson: Some("tiny".into()),
            confirmed: false,
        },
        LabAction::Reset {
            lesson: Some("tiny".into()),
            confirmed: true,
        },
        LabAction::Quit,
    ];
    let mut outcomes = Vec::new();
    for a in script {
        outcomes.push(lab.apply(a));
    }
    assert!(
        matches!(&outcomes[4], LabOutcome::Graded(f) if f.correct == Some(false) && f.may_retry)
    );
    assert!(
        matches!(&outcomes[6], LabOutcome::Graded(f) if f.correct == Some(true) && f.attempt == 2)
    );
    assert!(matches!(&outcomes[9], LabOutcome::Graded(f) if f.correct.is_none()));
    assert_eq!(outcomes[10], LabOutcome::NeedsConfirmation);
    let app = env!("CARGO_PKG_VERSION");
    let head = |t: u32, event: &str| {
        format!(
            r#"{{"v":1,"t":"2026-12-01T10:00:{t:02}.123Z","event":"{event}","student":"ada","session":"s-1","app":"{app}""#
        )
    };
    let expected = [
        format!("{}}}", head(0, "session_start")),
        format!(r#"{},"lesson":"tiny"}}"#, head(1, "lesson_open")),
        format!(r#"{},"lesson":"tiny","step":0}}"#, head(2, "step_view")),
        format!(
            r#"{},"lesson":"tiny","step":1,"question":"pick"}}"#,
            head(3, "step_view")
        ),
        format!(
            r#"{},"lesson":"tiny","lesson_hash":"{hash}","question":"pick","seed":"0","mode":"graded","answer":["A"],"correct":false,"credit":0.0,"attempt":1,"after_reveal":false,"ms":1500,"params":{{"ka":0.4}}}}"#,
            head(4, "answer")
        ),
        format!(
            r#"{},"lesson":"tiny","lesson_hash":"{hash}","question":"pick","seed":"0","mode":"graded","answer":["B"],"correct":true,"credit":1.0,"attempt":2,"after_reveal":false,"ms":3000,"params":{{"ka":0.4}}}}"#,
            head(5, "answer")
        ),
        format!(
            r#"{},"lesson":"tiny","step":2,"question":"poll"}}"#,
            head(6, "step_view")
        ),
        format!(
            r#"{},"lesson":"tiny","lesson_hash":"{hash}","question":"poll","seed":"0","mode":"poll","answer":["B"],"correct":null,"credit":null,"attempt":1,"after_reveal":false,"ms":1500,"params":{{"ka":0.4}}}}"#,
            head(7, "answer")
        ),
        format!(r#"{},"lesson":"tiny"}}"#, head(8, "reset")),
        format!("{}}}", head(9, "session_end")),
    ];
    let got: Vec<String> = lab.recorder().iter().map(Event::to_line).collect();
    for (i, (g, e)) in got.iter().zip(&expected).enumerate() {
        assert_eq!(g, e, "line {i}");
    }
    assert_eq!(got.len(), expected.len(), "{got:#?}");
    let progress = shadelab::app::progress(lab.recorder());
    let p = &progress["tiny"];
    assert_eq!(p.answered.len(), 2);
    assert_eq!(p.score, 1.0);
    assert_eq!(p.last_step, Some(2));
}

/// The lab reopens a lesson where the log says this student left it (and
/// ignores another student's events in the same file).
#[test]
fn a_lesson_resumes_at_the_last_step_viewed() {
    use shadelab::app::WithHistory;
    use shadelab::log::EventKind;
    let course = lesson::load_course(vec![("tiny.ron".into(), LESSON.into())], Assets::Embedded)
        .expect("the lesson is valid");
    let view = |student: &str, step: usize| {
        let mut e = Event::new(
            EventKind::StepView,
            shadelab::log::rfc3339(0, 0),
            student,
            "old",
        );
        e.lesson = Some("tiny".into());
        e.step = Some(step);
        e
    };
    let history = vec![view("ada", 1), view("ada", 2), view("bob", 0)];
    let clock = FakeClock {
        secs: Cell::new(0),
        millis: Cell::new(0),
    };
    let recorder = WithHistory {
        inner: Vec::<Event>::new(),
        history: history.clone(),
    };
    let (mut lab, _) = CourseLab::new(course.clone(), "ada", "s-2", recorder, clock);
    let _ = lab.apply(LabAction::OpenLesson(0));
    assert_eq!(lab.position(), (0, 2));
    let clock = FakeClock {
        secs: Cell::new(0),
        millis: Cell::new(0),
    };
    let recorder = WithHistory {
        inner: Vec::<Event>::new(),
        history,
    };
    let (mut bob, _) = CourseLab::new(course, "bob", "s-3", recorder, clock);
    let _ = bob.apply(LabAction::OpenLesson(0));
    assert_eq!(bob.position(), (0, 0));
}

/// Exam mode end to end: the instructor's course becomes a student copy
/// without answers plus a key; the lab on the copy records answers with mode
/// "exam" and no grade; the report grades them with the key.
#[test]
fn an_exam_copy_is_answered_ungraded_and_graded_by_the_key() {
    use shadelab::log::{Grade, Mode, exam, report};
    let dir = tempfile::tempdir().expect("a temp dir");
    let course_dir = dir.path().join("course");
    std::fs::create_dir_all(&course_dir).expect("mkdir");
    std::fs::write(course_dir.join("01_tiny.ron"), LESSON).expect("written");
    let (copy, key_path) = (dir.path().join("copy"), dir.path().join("key.ron"));
    exam::write_bundle(&course_dir, &copy, &key_path, false).expect("bundled");
    let copied = std::fs::read_to_string(copy.join("01_tiny.ron")).expect("the copy");
    assert!(
        !copied.contains("Yes.") && !copied.contains("'B'"),
        "no answers in the copy:\n{copied}"
    );
    let course = lesson::load_dir(&copy).expect("the lab reads the copy");
    assert!(course.exam);
    let clock = FakeClock {
        secs: Cell::new(0),
        millis: Cell::new(0),
    };
    let (mut lab, _) = CourseLab::new(course, "ada", "s-9", Vec::<Event>::new(), clock);
    for a in [
        LabAction::OpenLesson(0),
        LabAction::NextStep,
        LabAction::Choose(1),
        LabAction::Submit,
    ] {
        let _ = lab.apply(a);
    }
    let answer = lab
        .recorder()
        .iter()
        .find(|e| e.mode.is_some())
        .expect("an answer")
        .clone();
    assert_eq!(answer.mode, Some(Mode::Exam));
    assert_eq!((answer.correct, answer.credit), (Grade::Null, Grade::Null));
    let log: String = lab.recorder().iter().map(|e| e.to_line() + "\n").collect();
    let key = exam::ExamKey::parse(&std::fs::read_to_string(&key_path).expect("key"), "key.ron")
        .expect("the key reads");
    let r = report::build(&[("ada.jsonl".into(), log)], &[], Some(&key), None);
    let text = r.text();
    assert!(text.contains("1 exam answers graded"), "{text}");
    assert!(
        r.csv()
            .lines()
            .nth(1)
            .is_some_and(|l| l.starts_with("ada,1")),
        "{}",
        r.csv()
    );
}

/// A log on a full disk: every event is held, none saved.
struct Full(Vec<Event>);

impl shadelab::app::Recorder for Full {
    fn record(&mut self, event: Event) -> Result<(), String> {
        self.0.push(event);
        Err("the disk is full".into())
    }
    fn has_unsaved(&self) -> bool {
        !self.0.is_empty()
    }
}

#[test]
fn a_lesson_opens_at_its_question_though_the_log_cannot_be_written() {
    let course = lesson::load_course(vec![("tiny.ron".into(), LESSON.into())], Assets::Embedded)
        .expect("the lesson is valid");
    let clock = FakeClock {
        secs: Cell::new(0),
        millis: Cell::new(0),
    };
    let (mut lab, _) = CourseLab::new(course, "ada", "s-1", Full(Vec::new()), clock);
    // Straight at the question (a launch with --step), and then again
    // from the lesson list, which reopens it where the student was.
    for action in [LabAction::OpenLessonAt(0, 1), LabAction::OpenLesson(0)] {
        let out = lab.apply(action);
        assert_eq!(out, LabOutcome::LogError("the disk is full".into()));
        assert_eq!(lab.position(), (0, 1));
        assert!(lab.current_question().is_some(), "the question is drawn");
    }
    // The opening and the view are held, to be retried, not lost.
    let held: Vec<_> = lab.recorder().0.iter().map(|e| e.to_line()).collect();
    let views = held.iter().filter(|l| l.contains("\"step_view\"")).count();
    let opens = held
        .iter()
        .filter(|l| l.contains("\"lesson_open\""))
        .count();
    assert_eq!((opens, views), (2, 2), "{held:#?}");
    // And the question answers as usual.
    let _ = lab.apply(LabAction::Choose(1));
    assert!(matches!(lab.apply(LabAction::Submit), LabOutcome::Graded(f) if f.log_error.is_some()));
}

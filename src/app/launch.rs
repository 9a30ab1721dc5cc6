//! Starting the course lab, the same for every front end: who is working,
//! the participation log opened for them, and the lesson and step the lab
//! opens at.

use super::course::{CourseLab, LabAction, LabOutcome, Recorder, SystemClock};
use super::identity::{new_session_id, valid_student_id};
use crate::lesson::Course;
use std::fmt;

/// The lab a front end drives: a course, a log, the system clock.
pub type Lab = CourseLab<Box<dyn Recorder + Send>, SystemClock>;

/// Opens the participation log for a student id; called once, when the
/// student is known. Its error is shown where the student typed the id.
pub type RecorderFactory = Box<dyn FnOnce(&str) -> Result<Box<dyn Recorder + Send>, String> + Send>;

/// What a front end starts the course lab with.
pub struct LaunchOptions {
    /// The student, if the command line named one: no identity screen then
    /// (unless the id is invalid or the log cannot be opened).
    pub student: Option<String>,
    pub course: Course,
    /// The lesson (by id) to open first; without it, the lesson the student
    /// last viewed, else the first.
    pub lesson: Option<String>,
    /// The step of that lesson to open (from 0).
    pub step: Option<usize>,
    pub recorder: RecorderFactory,
}

/// Why the lab did not start.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StartError {
    /// The typed id is not a valid student id (the message says why); the
    /// launch is kept, so the student can type another.
    InvalidId(String),
    /// The participation log could not be opened; the launch is used up.
    Log(String),
}

impl fmt::Display for StartError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StartError::InvalidId(m) => f.write_str(m),
            StartError::Log(e) => write!(
                f,
                "The participation log could not be opened, so the lab cannot record \
                 your work: {e}."
            ),
        }
    }
}

/// A started lab, with what the front end must show of its start.
pub struct Started {
    pub lab: Lab,
    /// The outcomes of starting (the session's start, opening the lesson
    /// and step), in order: a log error among them is the front end's to
    /// show.
    pub outcomes: Vec<LabOutcome>,
    /// Where the lab could not open what was asked (no such lesson, no
    /// such step), what it opened instead.
    pub note: Option<String>,
}

/// Everything but the student, kept until the student is known.
pub struct Pending {
    pub course: Course,
    pub lesson: Option<String>,
    pub step: Option<usize>,
    pub recorder: RecorderFactory,
}

impl LaunchOptions {
    /// These options with a log opener that also remembers the id on this
    /// computer once the student's log opened (to offer it next time).
    #[must_use]
    pub fn remembering(mut self) -> Self {
        let open = self.recorder;
        self.recorder = Box::new(move |id: &str| {
            let r = open(id)?;
            // Only a convenience for the next start: a failure costs nothing.
            let _ = super::identity::remember_student(id);
            Ok(r)
        });
        self
    }

    /// The student named on the command line and the rest.
    #[must_use]
    pub fn split(self) -> (Option<String>, Pending) {
        let LaunchOptions {
            student,
            course,
            lesson,
            step,
            recorder,
        } = self;
        (
            student,
            Pending {
                course,
                lesson,
                step,
                recorder,
            },
        )
    }
}

/// Starts the lab for the id `typed`: checks the id (an invalid one leaves
/// `pending` as it was), opens the student's log (`pending` is used up
/// then, whatever the result), starts the session and opens the lesson and
/// step asked for, or the lesson the student last viewed in an earlier
/// session. `None` in `pending` (already started or failed) is
/// `Ok(None)`.
pub fn start(pending: &mut Option<Pending>, typed: &str) -> Result<Option<Started>, StartError> {
    let id = valid_student_id(typed).map_err(StartError::InvalidId)?;
    let Some(Pending {
        course,
        lesson,
        step,
        recorder,
    }) = pending.take()
    else {
        return Ok(None);
    };
    let recorder = recorder(&id).map_err(StartError::Log)?;
    let index = lesson
        .as_ref()
        .map(|id| course.lessons.iter().position(|l| &l.id == id));
    let (mut lab, first) = CourseLab::new(
        course,
        &id,
        &new_session_id(),
        recorder,
        SystemClock::default(),
    );
    let mut outcomes = vec![first];
    let mut note = None;
    let open = match (index, &lesson) {
        (Some(Some(i)), _) => i,
        (Some(None), Some(id)) => {
            note = Some(format!("There is no lesson '{id}'; opened the first."));
            0
        }
        // Where the student left off in an earlier session.
        _ => lab.last_lesson().unwrap_or(0),
    };
    let steps = lab.course().lessons.get(open).map_or(0, |l| l.steps.len());
    let action = match step {
        Some(s) if s < steps => LabAction::OpenLessonAt(open, s),
        Some(_) => {
            note = Some(format!(
                "This lesson has steps 0 to {}; opened step 0.",
                steps.saturating_sub(1)
            ));
            LabAction::OpenLessonAt(open, 0)
        }
        None => LabAction::OpenLesson(open),
    };
    outcomes.push(lab.apply(action));
    Ok(Some(Started {
        lab,
        outcomes,
        note,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::WithHistory;
    use crate::log::Event;
    use std::sync::{Arc, Mutex};

    /// A launch whose log is `history` and records into `sink`.
    fn pending(lesson: Option<&str>, step: Option<usize>, history: Vec<Event>) -> Option<Pending> {
        let course = crate::lesson::load_embedded().expect("the built-in course");
        Some(Pending {
            course,
            lesson: lesson.map(str::to_string),
            step,
            recorder: Box::new(move |_id: &str| {
                Ok(Box::new(WithHistory {
                    inner: Vec::<Event>::new(),
                    history,
                }) as Box<dyn Recorder + Send>)
            }),
        })
    }

    #[test]
    fn an_invalid_id_keeps_the_launch_and_a_good_one_opens_the_lesson_and_step() {
        let mut p = pending(Some("specular"), Some(3), vec![]);
        assert!(matches!(
            start(&mut p, "no spaces"),
            Err(StartError::InvalidId(_))
        ));
        assert!(p.is_some(), "the student can type another id");
        let started = start(&mut p, "ada").expect("starts").expect("once");
        assert!(p.is_none());
        assert_eq!(started.lab.current_lesson().id, "specular");
        assert_eq!(started.lab.position().1, 3);
        assert_eq!(started.note, None);
        assert!(matches!(start(&mut p, "ada"), Ok(None)), "used up");
    }

    #[test]
    fn a_missing_lesson_or_step_opens_the_first_and_says_so() {
        let mut p = pending(Some("nope"), None, vec![]);
        let s = start(&mut p, "ada").unwrap().unwrap();
        assert_eq!(s.lab.position(), (0, 0));
        assert_eq!(
            s.note.as_deref(),
            Some("There is no lesson 'nope'; opened the first.")
        );
        let mut p = pending(Some("diffuse"), Some(999), vec![]);
        let s = start(&mut p, "ada").unwrap().unwrap();
        assert_eq!(s.lab.position().1, 0);
        assert!(s.note.unwrap().starts_with("This lesson has steps 0 to "));
    }

    /// A recorder whose events the test reads back.
    struct Shared(Arc<Mutex<Vec<Event>>>);

    impl Recorder for Shared {
        fn record(&mut self, e: Event) -> Result<(), String> {
            self.0.lock().unwrap().push(e);
            Ok(())
        }
        fn has_unsaved(&self) -> bool {
            false
        }
    }

    /// Launches at `lesson` and `step` over a log holding `history`; the
    /// lab and the events the launch recorded.
    fn launch(lesson: &str, step: usize, history: Vec<Event>) -> (Started, Vec<Event>) {
        let log = Arc::new(Mutex::new(Vec::new()));
        let shared = Arc::clone(&log);
        let mut p = pending(Some(lesson), Some(step), Vec::new());
        if let Some(p) = &mut p {
            p.recorder = Box::new(move |_| {
                Ok(Box::new(WithHistory {
                    inner: Shared(shared),
                    history,
                }) as Box<dyn Recorder + Send>)
            });
        }
        let started = start(&mut p, "ada").unwrap().unwrap();
        let events = log.lock().unwrap().clone();
        (started, events)
    }

    #[test]
    fn without_a_lesson_the_lab_reopens_the_one_last_viewed() {
        // A first session that viewed a step of the third lesson.
        let course = crate::lesson::load_embedded().expect("the built-in course");
        let third = course.lessons[2].id.clone();
        let (_, history) = launch(&third, 1, vec![]);
        let mut again = pending(None, None, history);
        let s = start(&mut again, "ada").unwrap().unwrap();
        assert_eq!(s.lab.current_lesson().id, third);
    }

    /// The steps of the step views among `events`, in order.
    fn views(events: &[Event]) -> Vec<Option<usize>> {
        events
            .iter()
            .filter(|e| matches!(e.event, crate::log::EventKind::StepView))
            .map(|e| e.step)
            .collect()
    }

    #[test]
    fn a_launch_at_a_step_logs_the_view_of_that_step_alone() {
        // An earlier session left the lesson at step 1, where opening it
        // would go; a launch at step 3 shows step 3 and logs no view of
        // step 1 (nor of step 0), which the student never saw.
        let (first, earlier) = launch("specular", 1, vec![]);
        assert_eq!(first.lab.position().1, 1);
        assert_eq!(views(&earlier), [Some(1)]);
        let (s, events) = launch("specular", 3, earlier.clone());
        assert_eq!(s.lab.position().1, 3);
        assert_eq!(views(&events), [Some(3)]);
        let opened: Vec<_> = events
            .iter()
            .filter(|e| matches!(e.event, crate::log::EventKind::LessonOpen))
            .map(|e| e.lesson.as_deref())
            .collect();
        assert_eq!(opened, [Some("specular")]);
        // A step the lesson lacks: step 0, as the note says, and not the
        // earlier session's step.
        let (s, events) = launch("specular", 999, earlier);
        assert_eq!(s.lab.position().1, 0);
        assert!(s.note.unwrap().starts_with("This lesson has steps 0 to "));
        assert_eq!(views(&events), [Some(0)]);
    }

    #[test]
    fn a_log_that_cannot_be_opened_is_an_error_naming_it() {
        let mut p = pending(None, None, vec![]);
        if let Some(p) = &mut p {
            p.recorder = Box::new(|_| Err("/nowhere/ada.jsonl: permission denied".into()));
        }
        let e = start(&mut p, "ada").err().expect("fails");
        assert_eq!(
            e.to_string(),
            "The participation log could not be opened, so the lab cannot record your work: \
             /nowhere/ada.jsonl: permission denied."
        );
    }
}

//! The course as a student works through it: where they are, what they set,
//! their attempts, and the events that go into the participation log.
//!
//! [`CourseLab::apply`] is the one way the state changes. Every change that
//! matters for grading or progress produces an [`Event`], handed to a
//! [`Recorder`] (the durable log writer in the lab, a `Vec` in tests). The
//! clock is injected, so a scripted sequence of actions gives exactly the
//! same log lines every time.

use crate::lesson::{self, Control, Course, LABELS, Lesson, OnWrong, ParamKind, Step, params};
use crate::log::{AnswerValue, Event, EventKind, Grade as LogGrade, Mode, ParamValue};
use crate::quiz::{self, Grade, Instance, Response};
use crate::render::Scene;
use crate::render::mesh::Shading;
use crate::shade::Model;
use std::collections::{BTreeMap, HashMap, HashSet};

/// Where log events go. The lab's recorder syncs each event to disk before
/// returning `Ok`; an `Err` means the recorder holds the event (in order,
/// with any held before it) and retries on the next record or [`retry`],
/// and the front end shows the message.
///
/// [`retry`]: Recorder::retry
pub trait Recorder {
    fn record(&mut self, event: Event) -> Result<(), String>;
    /// Whether events are held unsaved (quitting should warn).
    fn has_unsaved(&self) -> bool {
        false
    }
    /// Tries the held events again.
    fn retry(&mut self) -> Result<(), String> {
        Ok(())
    }
    /// The events already in the log before this session (the lab resumes
    /// each lesson where they left it).
    fn history(&self) -> Vec<Event> {
        Vec::new()
    }
}

/// A recorder with the log's earlier events, read when it was opened.
#[derive(Debug)]
pub struct WithHistory<R> {
    pub inner: R,
    pub history: Vec<Event>,
}

impl<R: Recorder> Recorder for WithHistory<R> {
    fn record(&mut self, event: Event) -> Result<(), String> {
        self.inner.record(event)
    }
    fn has_unsaved(&self) -> bool {
        self.inner.has_unsaved()
    }
    fn retry(&mut self) -> Result<(), String> {
        self.inner.retry()
    }
    fn history(&self) -> Vec<Event> {
        self.history.clone()
    }
}

impl<S: crate::log::Sink> Recorder for crate::log::LogWriter<S> {
    fn record(&mut self, event: Event) -> Result<(), String> {
        crate::log::LogWriter::record(self, &event)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }
    fn has_unsaved(&self) -> bool {
        crate::log::LogWriter::has_unsaved(self)
    }
    fn retry(&mut self) -> Result<(), String> {
        crate::log::LogWriter::retry(self)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }
}

impl Recorder for Vec<Event> {
    fn record(&mut self, event: Event) -> Result<(), String> {
        self.push(event);
        Ok(())
    }
}

impl Recorder for Box<dyn Recorder + Send> {
    fn record(&mut self, event: Event) -> Result<(), String> {
        (**self).record(event)
    }
    fn has_unsaved(&self) -> bool {
        (**self).has_unsaved()
    }
    fn retry(&mut self) -> Result<(), String> {
        (**self).retry()
    }
    fn history(&self) -> Vec<Event> {
        (**self).history()
    }
}

/// The time, for events (`t`) and answer durations (`ms`).
pub trait Clock {
    /// RFC 3339 UTC with milliseconds.
    fn now(&self) -> String;
    /// Milliseconds on a monotonic scale.
    fn millis(&self) -> u64;
}

/// The real clock.
#[derive(Debug)]
pub struct SystemClock(std::time::Instant);

impl Default for SystemClock {
    fn default() -> Self {
        Self(std::time::Instant::now())
    }
}

impl Clock for SystemClock {
    fn now(&self) -> String {
        crate::log::now_rfc3339()
    }
    fn millis(&self) -> u64 {
        u64::try_from(self.0.elapsed().as_millis()).unwrap_or(u64::MAX)
    }
}

/// One change a student asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum LabAction {
    /// Open a lesson (by index in the course) where the student left it,
    /// in this session or else in an earlier one, or at its first step.
    OpenLesson(usize),
    /// Open a lesson (by index) straight at a step (by index), as a launch
    /// with `--step` does: the one step shown is the one logged. A step
    /// beyond the lesson's opens it as [`LabAction::OpenLesson`] would.
    OpenLessonAt(usize, usize),
    NextStep,
    PrevStep,
    GoToStep(usize),
    /// Change a parameter of the current scene step.
    SetParam(lesson::ParamKind, f32),
    /// Move the first light to azimuth `az` and elevation `el` (degrees),
    /// each clamped to the step's range: on a scene step whose lesson lets
    /// the student change both (dragging on the sphere, Shift+arrows).
    SetLight {
        az: f32,
        el: f32,
    },
    /// Switch a term of the Phong model on or off (where the step offers
    /// [`Control::Terms`]).
    SetTerm(Term, bool),
    /// Shade with another of the lecture's models (where the step offers
    /// [`Control::Model`]).
    SetModel(Model),
    /// Shade the mesh flat, Gouraud or Phong (where the step offers
    /// [`Control::Shading`]).
    SetShading(Shading),
    /// Scale the radiance before display (clamped to [`EXPOSURE_RANGE`]);
    /// at 1 the image is the radiance, clamped to [0, 1], not tone-mapped.
    SetExposure(f32),
    /// Put the current scene step back to the lesson's values.
    ResetScene,
    /// Pick choice `i` (single answer) or toggle it (multiple).
    Choose(usize),
    /// Type a numeric answer.
    EnterNumber(f64),
    /// Submit the current question's answer.
    Submit,
    /// Reset one lesson's progress (by id) or all; `confirmed` must be true
    /// (the front end asks first). History is never deleted.
    Reset {
        lesson: Option<String>,
        confirmed: bool,
    },
    /// End the session.
    Quit,
}

/// The exposures [`LabAction::SetExposure`] allows: 1/16 to 16 (four stops
/// either way).
pub const EXPOSURE_RANGE: std::ops::RangeInclusive<f32> = 0.0625..=16.0;

/// A term of the Phong model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Term {
    Ambient,
    Diffuse,
    Specular,
}

impl Term {
    pub const ALL: [Term; 3] = [Term::Ambient, Term::Diffuse, Term::Specular];

    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Term::Ambient => "ambient",
            Term::Diffuse => "diffuse",
            Term::Specular => "specular",
        }
    }
}

/// Which terms a scene step shows: all of them unless the student switched
/// some off.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Terms {
    pub ambient: bool,
    pub diffuse: bool,
    pub specular: bool,
}

impl Default for Terms {
    fn default() -> Self {
        Self {
            ambient: true,
            diffuse: true,
            specular: true,
        }
    }
}

impl Terms {
    #[must_use]
    pub fn get(self, t: Term) -> bool {
        match t {
            Term::Ambient => self.ambient,
            Term::Diffuse => self.diffuse,
            Term::Specular => self.specular,
        }
    }

    fn set(&mut self, t: Term, on: bool) {
        match t {
            Term::Ambient => self.ambient = on,
            Term::Diffuse => self.diffuse = on,
            Term::Specular => self.specular = on,
        }
    }

    /// `scene` with the switched-off terms' colours set to black (which
    /// removes the term for the lecture's models and for BRDFs alike).
    #[must_use]
    pub fn apply(self, scene: &Scene) -> Scene {
        let mut s = scene.clone();
        let m = &mut s.material;
        if !self.ambient {
            m.ambient_color = glam::Vec3::ZERO;
        }
        if !self.diffuse {
            m.diffuse_color = glam::Vec3::ZERO;
        }
        if !self.specular {
            m.specular_color = glam::Vec3::ZERO;
        }
        s
    }
}

/// What an action did, for the front end to show.
#[must_use]
#[derive(Debug, Clone, PartialEq)]
pub enum LabOutcome {
    /// Nothing to show beyond the new state.
    Changed,
    /// Nothing changed (already there, out of range, no such thing).
    Unchanged,
    /// An answer was graded: the feedback to show.
    Graded(Feedback),
    /// A reset needs the student's confirmation first.
    NeedsConfirmation,
    /// The log could not be written; the event is held and retried.
    LogError(String),
}

/// What the student sees after answering.
#[derive(Debug, Clone, PartialEq)]
pub struct Feedback {
    /// `None` for a poll.
    pub correct: Option<bool>,
    pub credit: Option<f64>,
    pub attempt: u32,
    /// The right answer is shown (a reveal lesson after a wrong answer, or
    /// an answer given after one).
    pub revealed: bool,
    /// Every choice's explanation, in the lesson's order (labels A–F).
    pub explanations: Vec<(char, String)>,
    /// Whether the student may answer again.
    pub may_retry: bool,
    /// The log's error if the answer could not be saved yet (the recorder
    /// holds it and retries): the feedback stands, the save is pending.
    pub log_error: Option<String>,
}

/// A question's state for this student.
#[derive(Debug, Clone, PartialEq)]
pub struct QuestionState {
    pub instance: Instance,
    pub selection: Vec<usize>,
    pub number: Option<f64>,
    pub attempts: u32,
    pub revealed: bool,
    pub first: Option<Grade>,
    pub last: Option<Grade>,
    /// When the question was first shown (the clock's milliseconds).
    pub shown_at: u64,
}

/// Keeps the entries of the lessons in `moved` (old index → new), under
/// their new index.
fn remap<V>(map: &mut HashMap<(usize, usize), V>, moved: &HashMap<usize, usize>) {
    *map = std::mem::take(map)
        .into_iter()
        .filter_map(|((l, s), v)| Some(((*moved.get(&l)?, s), v)))
        .collect();
}

/// The lab's course state.
pub struct CourseLab<R: Recorder, C: Clock> {
    course: Course,
    student: String,
    session: String,
    lesson: usize,
    step: usize,
    /// The student's copy of each scene step's scene, by (lesson, step).
    scenes: HashMap<(usize, usize), Scene>,
    /// The terms switched off, by (lesson, step); absent: all on.
    terms: HashMap<(usize, usize), Terms>,
    /// The display's exposure (see [`LabAction::SetExposure`]).
    exposure: f32,
    questions: HashMap<(usize, usize), QuestionState>,
    hashes: Vec<String>,
    recorder: R,
    clock: C,
    /// This student's progress in the log's earlier sessions, by lesson id:
    /// where each lesson reopens (its last step viewed), and what the front
    /// end marks as done. A reset lesson starts afresh.
    earlier: HashMap<String, LessonProgress>,
    /// The step each lesson (by id) was left at in this session: where it
    /// reopens, before the earlier sessions' step.
    left_at: HashMap<String, usize>,
    /// The lesson this student last viewed in an earlier session (by id).
    last_lesson: Option<String>,
}

impl<R: Recorder, C: Clock> CourseLab<R, C> {
    /// Starts a session: records `session_start`.
    pub fn new(
        course: Course,
        student: &str,
        session: &str,
        recorder: R,
        clock: C,
    ) -> (Self, LabOutcome) {
        let hashes = course.hashes.clone();
        // Only this student's history: a shared log file is not theirs.
        let history: Vec<Event> = recorder
            .history()
            .into_iter()
            .filter(|e| e.student == student)
            .collect();
        let earlier = progress(&history);
        let last_lesson = history
            .iter()
            .rev()
            .find(|e| matches!(e.event, EventKind::StepView | EventKind::LessonOpen))
            .and_then(|e| e.lesson.clone());
        let mut lab = Self {
            course,
            student: student.to_string(),
            session: session.to_string(),
            lesson: 0,
            step: 0,
            scenes: HashMap::new(),
            terms: HashMap::new(),
            exposure: 1.0,
            questions: HashMap::new(),
            hashes,
            recorder,
            clock,
            earlier,
            left_at: HashMap::new(),
            last_lesson,
        };
        let e = lab.event(EventKind::SessionStart);
        let out = lab.emit(e);
        (lab, out)
    }

    #[must_use]
    pub fn course(&self) -> &Course {
        &self.course
    }

    #[must_use]
    pub fn student(&self) -> &str {
        &self.student
    }

    #[must_use]
    pub fn recorder(&self) -> &R {
        &self.recorder
    }

    /// The current lesson and step index.
    #[must_use]
    pub fn position(&self) -> (usize, usize) {
        (self.lesson, self.step)
    }

    #[must_use]
    pub fn current_lesson(&self) -> &Lesson {
        &self.course.lessons[self.lesson]
    }

    #[must_use]
    pub fn current_step(&self) -> &Step {
        &self.current_lesson().steps[self.step]
    }

    /// The scene the current step shows, with the student's changes.
    #[must_use]
    pub fn current_scene(&self) -> Option<&Scene> {
        match self.current_step() {
            Step::Scene { scene, .. } => {
                Some(self.scenes.get(&(self.lesson, self.step)).unwrap_or(scene))
            }
            _ => None,
        }
    }

    /// The scene to render for the current step: the student's copy with
    /// the terms they switched off removed. `None` off a scene step.
    #[must_use]
    pub fn shown_scene(&self) -> Option<Scene> {
        let scene = self.current_scene()?;
        Some(self.terms().apply(scene))
    }

    /// The current scene step's terms (all on elsewhere).
    #[must_use]
    pub fn terms(&self) -> Terms {
        self.terms
            .get(&(self.lesson, self.step))
            .copied()
            .unwrap_or_default()
    }

    /// The display's exposure: radiance is multiplied by it before it is
    /// clamped and encoded.
    #[must_use]
    pub fn exposure(&self) -> f32 {
        self.exposure
    }

    /// Whether the current step lets the student move the light (it
    /// exposes both its azimuth and elevation).
    #[must_use]
    pub fn light_movable(&self) -> bool {
        match self.current_step() {
            Step::Scene { params: ps, .. } => [ParamKind::LightAz, ParamKind::LightEl]
                .iter()
                .all(|k| ps.iter().any(|p| p.param == *k)),
            _ => false,
        }
    }

    /// Whether the current step offers `control`.
    #[must_use]
    pub fn offers(&self, control: Control) -> bool {
        matches!(self.current_step(), Step::Scene { controls, .. } if controls.contains(&control))
    }

    /// Replaces the course with a new version of it (an instructor's
    /// `--watch` saw a lesson file change). The student stays on the same
    /// lesson (by id) and step, as far as they still exist; what they set
    /// and answered is kept for every lesson whose content did not change,
    /// and forgotten for those that did (it may no longer fit). The log is
    /// not touched: events already written stand.
    pub fn reload(&mut self, course: Course) {
        let id = self.current_lesson().id.clone();
        let old_hashes: HashMap<String, String> = self
            .course
            .lessons
            .iter()
            .zip(&self.hashes)
            .map(|(l, h)| (l.id.clone(), h.clone()))
            .collect();
        // Where each kept lesson moved to, by old index.
        let moved: HashMap<usize, usize> = self
            .course
            .lessons
            .iter()
            .enumerate()
            .filter_map(|(old, l)| {
                let new = course.lessons.iter().position(|n| n.id == l.id)?;
                (old_hashes.get(&l.id) == course.hashes.get(new)).then_some((old, new))
            })
            .collect();
        remap(&mut self.scenes, &moved);
        remap(&mut self.terms, &moved);
        remap(&mut self.questions, &moved);
        self.hashes = course.hashes.clone();
        self.course = course;
        self.lesson = self
            .course
            .lessons
            .iter()
            .position(|l| l.id == id)
            .unwrap_or(0);
        let steps = self.current_lesson().steps.len();
        self.step = self.step.min(steps.saturating_sub(1));
        // A question step needs its instance (a changed lesson dropped it).
        if matches!(self.current_step(), Step::Question(_))
            && !self.questions.contains_key(&(self.lesson, self.step))
        {
            let _ = self.view_step();
        }
    }

    /// The student's copy of the current scene step's scene (made on the
    /// first change), with the step's params; `None` off a scene step.
    fn scene_mut(&mut self) -> Option<(&mut Scene, &[lesson::Param])> {
        let key = (self.lesson, self.step);
        let Step::Scene {
            scene, params: ps, ..
        } = &self.course.lessons[self.lesson].steps[self.step]
        else {
            return None;
        };
        let s = self.scenes.entry(key).or_insert_with(|| scene.clone());
        Some((s, ps))
    }

    /// The current question's state, on a question step.
    #[must_use]
    pub fn current_question(&self) -> Option<&QuestionState> {
        self.questions.get(&(self.lesson, self.step))
    }

    /// This student's progress in the log's earlier sessions, by lesson id
    /// (less the lessons reset since).
    #[must_use]
    pub fn earlier_progress(&self) -> &HashMap<String, LessonProgress> {
        &self.earlier
    }

    /// Whether the question at `step` of lesson `lesson` (indices) has been
    /// answered: in this session, or in an earlier one since the lesson was
    /// last reset. False for a step that is not a question.
    #[must_use]
    pub fn answered(&self, lesson: usize, step: usize) -> bool {
        let Some(l) = self.course.lessons.get(lesson) else {
            return false;
        };
        let Some(q) = l.steps.get(step).and_then(Step::question) else {
            return false;
        };
        self.questions
            .get(&(lesson, step))
            .is_some_and(|s| s.attempts > 0)
            || self
                .earlier
                .get(&l.id)
                .is_some_and(|p| p.answered.contains(&q.id))
    }

    /// Whether every question of lesson `lesson` (index) has been answered
    /// (see [`Self::answered`]); never for a lesson without questions: the
    /// lesson list's ● mark.
    #[must_use]
    pub fn lesson_done(&self, lesson: usize) -> bool {
        let Some(l) = self.course.lessons.get(lesson) else {
            return false;
        };
        let mut steps = (0..l.steps.len())
            .filter(|&s| l.steps[s].question().is_some())
            .peekable();
        steps.peek().is_some() && steps.all(|s| self.answered(lesson, s))
    }

    /// (answered, total) questions of the course: the progress bar.
    #[must_use]
    pub fn questions_answered(&self) -> (usize, usize) {
        let mut answered = 0;
        let mut total = 0;
        for (i, l) in self.course.lessons.iter().enumerate() {
            for (s, step) in l.steps.iter().enumerate() {
                if step.question().is_some() {
                    total += 1;
                    answered += usize::from(self.answered(i, s));
                }
            }
        }
        (answered, total)
    }

    /// The lesson (index) this student last viewed in an earlier session,
    /// if it is still in the course: where the lab reopens.
    #[must_use]
    pub fn last_lesson(&self) -> Option<usize> {
        let id = self.last_lesson.as_ref()?;
        self.course.lessons.iter().position(|l| &l.id == id)
    }

    /// Whether some events could not be saved yet (quitting should warn).
    #[must_use]
    pub fn has_unsaved(&self) -> bool {
        self.recorder.has_unsaved()
    }

    /// Tries the log's held events again.
    pub fn retry_log(&mut self) -> LabOutcome {
        match self.recorder.retry() {
            Ok(()) => LabOutcome::Changed,
            Err(m) => LabOutcome::LogError(m),
        }
    }

    fn event(&self, kind: EventKind) -> Event {
        Event::new(kind, self.clock.now(), &self.student, &self.session)
    }

    /// Hands an event to the recorder (which holds it if it cannot save it).
    fn emit(&mut self, e: Event) -> LabOutcome {
        match self.recorder.record(e) {
            Ok(()) => LabOutcome::Changed,
            Err(m) => LabOutcome::LogError(m),
        }
    }

    fn view_step(&mut self) -> LabOutcome {
        let l = &self.course.lessons[self.lesson];
        self.left_at.insert(l.id.clone(), self.step);
        let mut e = self.event(EventKind::StepView);
        e.lesson = Some(l.id.clone());
        e.step = Some(self.step);
        if let Step::Question(q) = &l.steps[self.step] {
            e.question = Some(q.id.clone());
            let key = (self.lesson, self.step);
            if !self.questions.contains_key(&key)
                && let Ok(instance) = quiz::instance(q, &self.student, &l.id)
            {
                self.questions.insert(
                    key,
                    QuestionState {
                        instance,
                        selection: Vec::new(),
                        number: None,
                        attempts: 0,
                        revealed: false,
                        first: None,
                        last: None,
                        shown_at: self.clock.millis(),
                    },
                );
            }
        }
        self.emit(e)
    }

    /// The parameters the student had set on the step before `step` of the
    /// current lesson that has a scene (what they looked at when answering).
    fn answer_params(&self) -> BTreeMap<String, ParamValue> {
        let mut out = BTreeMap::new();
        let l = self.current_lesson();
        for s in (0..self.step).rev() {
            if let Step::Scene {
                scene, params: ps, ..
            } = &l.steps[s]
            {
                let scene = self.scenes.get(&(self.lesson, s)).unwrap_or(scene);
                for p in ps {
                    if let Some(v) = params::get(scene, p.param) {
                        // The f32's shortest decimal, so 0.4 is logged as 0.4.
                        let n = v.to_string().parse::<f64>().unwrap_or(f64::from(v));
                        out.insert(p.param.name().to_string(), ParamValue::Number(n));
                    }
                }
                break;
            }
        }
        out
    }

    /// Applies one action.
    pub fn apply(&mut self, action: LabAction) -> LabOutcome {
        match action {
            LabAction::OpenLesson(i) => self.open_lesson(i, None),
            LabAction::OpenLessonAt(i, step) => self.open_lesson(i, Some(step)),
            LabAction::NextStep => self.go(self.step + 1),
            LabAction::PrevStep => match self.step.checked_sub(1) {
                Some(s) => self.go(s),
                None => LabOutcome::Unchanged,
            },
            LabAction::GoToStep(s) => self.go(s),
            LabAction::SetParam(kind, value) => {
                let key = (self.lesson, self.step);
                let Step::Scene {
                    scene, params: ps, ..
                } = &self.course.lessons[self.lesson].steps[self.step]
                else {
                    return LabOutcome::Unchanged;
                };
                let Some(p) = ps.iter().find(|p| p.param == kind) else {
                    return LabOutcome::Unchanged;
                };
                if !value.is_finite() {
                    return LabOutcome::Unchanged;
                }
                let v = value.clamp(p.min, p.max);
                let s = self.scenes.entry(key).or_insert_with(|| scene.clone());
                if params::get(s, kind) == Some(v) || !params::set(s, kind, v) {
                    return LabOutcome::Unchanged;
                }
                LabOutcome::Changed
            }
            LabAction::SetLight { az, el } => {
                if !(az.is_finite() && el.is_finite() && self.light_movable()) {
                    return LabOutcome::Unchanged;
                }
                let Some((s, ps)) = self.scene_mut() else {
                    return LabOutcome::Unchanged;
                };
                let range = |k: ParamKind| ps.iter().find(|p| p.param == k).map(|p| (p.min, p.max));
                let (Some((az0, az1)), Some((el0, el1))) =
                    (range(ParamKind::LightAz), range(ParamKind::LightEl))
                else {
                    return LabOutcome::Unchanged;
                };
                let (az, el) = (az.clamp(az0, az1), el.clamp(el0, el1));
                // Az/el → direction → az/el drifts by an ulp or so: a light
                // already there (to far below what a pixel shows) is unchanged.
                let close = |k: ParamKind, v: f32| {
                    params::get(s, k).is_some_and(|now| (now - v).abs() <= 1e-4)
                };
                if close(ParamKind::LightEl, el) && close(ParamKind::LightAz, az) {
                    return LabOutcome::Unchanged;
                }
                // Elevation first: at ±90° the azimuth is undefined, and
                // setting it last keeps the asked-for value.
                params::set(s, ParamKind::LightEl, el);
                params::set(s, ParamKind::LightAz, az);
                LabOutcome::Changed
            }
            LabAction::SetTerm(term, on) => {
                if !self.offers(Control::Terms) {
                    return LabOutcome::Unchanged;
                }
                let t = self.terms.entry((self.lesson, self.step)).or_default();
                if t.get(term) == on {
                    return LabOutcome::Unchanged;
                }
                t.set(term, on);
                LabOutcome::Changed
            }
            LabAction::SetModel(model) => {
                if !self.offers(Control::Model) {
                    return LabOutcome::Unchanged;
                }
                match self.scene_mut() {
                    Some((s, _)) if s.model != model && s.brdf.is_none() => {
                        s.model = model;
                        LabOutcome::Changed
                    }
                    _ => LabOutcome::Unchanged,
                }
            }
            LabAction::SetShading(shading) => {
                if !self.offers(Control::Shading) {
                    return LabOutcome::Unchanged;
                }
                match self.scene_mut() {
                    Some((s, _)) => match &mut s.object.mesh {
                        Some(m) if m.shading != shading => {
                            m.shading = shading;
                            LabOutcome::Changed
                        }
                        _ => LabOutcome::Unchanged,
                    },
                    None => LabOutcome::Unchanged,
                }
            }
            LabAction::SetExposure(e) => {
                if !e.is_finite() {
                    return LabOutcome::Unchanged;
                }
                let e = e.clamp(*EXPOSURE_RANGE.start(), *EXPOSURE_RANGE.end());
                if e == self.exposure {
                    return LabOutcome::Unchanged;
                }
                self.exposure = e;
                LabOutcome::Changed
            }
            LabAction::ResetScene => {
                let terms = self.terms.remove(&(self.lesson, self.step));
                if self.scenes.remove(&(self.lesson, self.step)).is_some() || terms.is_some() {
                    LabOutcome::Changed
                } else {
                    LabOutcome::Unchanged
                }
            }
            LabAction::Choose(i) => {
                let Some(q) = self.questions.get_mut(&(self.lesson, self.step)) else {
                    return LabOutcome::Unchanged;
                };
                if i >= q.instance.choices.len() {
                    return LabOutcome::Unchanged;
                }
                if q.instance.multiple {
                    if let Some(k) = q.selection.iter().position(|&c| c == i) {
                        q.selection.remove(k);
                    } else {
                        q.selection.push(i);
                        q.selection.sort_unstable();
                    }
                } else {
                    q.selection = vec![i];
                }
                LabOutcome::Changed
            }
            LabAction::EnterNumber(x) => match self.questions.get_mut(&(self.lesson, self.step)) {
                Some(q) if q.instance.numeric.is_some() && x.is_finite() => {
                    q.number = Some(x);
                    LabOutcome::Changed
                }
                _ => LabOutcome::Unchanged,
            },
            LabAction::Submit => self.submit(),
            LabAction::Reset { lesson, confirmed } => {
                if !confirmed {
                    return LabOutcome::NeedsConfirmation;
                }
                let mut e = self.event(EventKind::Reset);
                match &lesson {
                    Some(id) => e.lesson = Some(id.clone()),
                    None => e.all = Some(true),
                }
                // The lab forgets the in-memory attempts; the log keeps them.
                let idx: Option<usize> = lesson
                    .as_ref()
                    .and_then(|id| self.course.lessons.iter().position(|l| &l.id == id));
                self.questions
                    .retain(|&(l, _), _| idx.is_some_and(|i| i != l));
                self.scenes.retain(|&(l, _), _| idx.is_some_and(|i| i != l));
                self.terms.retain(|&(l, _), _| idx.is_some_and(|i| i != l));
                match &lesson {
                    Some(id) => {
                        self.earlier.remove(id);
                        self.left_at.remove(id);
                    }
                    None => {
                        self.earlier.clear();
                        self.left_at.clear();
                    }
                }
                self.emit(e)
            }
            LabAction::Quit => {
                let e = self.event(EventKind::SessionEnd);
                self.emit(e)
            }
        }
    }

    /// Opens lesson `i` at `step` if the lesson has it, else where the
    /// student left it (this session's step, then the earlier sessions'),
    /// else at its first step: the lesson's opening, then the view of that
    /// one step.
    fn open_lesson(&mut self, i: usize, step: Option<usize>) -> LabOutcome {
        if i >= self.course.lessons.len() {
            return LabOutcome::Unchanged;
        }
        self.lesson = i;
        let l = &self.course.lessons[i];
        let steps = l.steps.len();
        self.step = step
            .filter(|&s| s < steps)
            .or_else(|| self.left_at.get(&l.id).copied().filter(|&s| s < steps))
            .or_else(|| {
                self.earlier
                    .get(&l.id)
                    .and_then(|p| p.last_step)
                    .filter(|&s| s < steps)
            })
            .unwrap_or(0);
        let mut e = self.event(EventKind::LessonOpen);
        e.lesson = Some(l.id.clone());
        // A log that cannot be written holds the event: the lesson opens
        // all the same, and its step is viewed (and its question drawn).
        let opened = self.emit(e);
        let viewed = self.view_step();
        match opened {
            LabOutcome::LogError(_) => opened,
            _ => viewed,
        }
    }

    fn go(&mut self, step: usize) -> LabOutcome {
        if step >= self.current_lesson().steps.len() || step == self.step {
            return LabOutcome::Unchanged;
        }
        self.step = step;
        self.view_step()
    }

    fn submit(&mut self) -> LabOutcome {
        let key = (self.lesson, self.step);
        let Step::Question(question) = self.course.lessons[self.lesson].steps[self.step].clone()
        else {
            return LabOutcome::Unchanged;
        };
        let lesson_id = self.current_lesson().id.clone();
        let on_wrong = self.current_lesson().on_wrong;
        let params = self.answer_params();
        let now = self.clock.millis();
        let Some(q) = self.questions.get_mut(&key) else {
            return LabOutcome::Unchanged;
        };
        let response = match q.instance.numeric {
            Some(_) => match q.number {
                Some(x) => Response::Number(x),
                None => return LabOutcome::Unchanged,
            },
            None if q.selection.is_empty() => return LabOutcome::Unchanged,
            None => Response::Choices(q.selection.clone()),
        };
        let exam = self.course.exam && question.graded;
        let Ok(grade) = quiz::grade(&question, &q.instance, &response) else {
            return LabOutcome::Unchanged;
        };
        // An exam copy has no key: the answer is recorded ungraded, for the
        // instructor's key (`shadelab report --key`).
        let grade = if exam {
            Grade {
                correct: None,
                credit: None,
            }
        } else {
            grade
        };
        let after_reveal = q.revealed;
        // After a reveal an answer is logged but earns nothing.
        let earned = if after_reveal && grade.credit.is_some() {
            Grade {
                correct: grade.correct,
                credit: Some(0.0),
            }
        } else {
            grade
        };
        q.attempts += 1;
        if q.first.is_none() {
            q.first = Some(earned);
        }
        q.last = Some(earned);
        let wrong = earned.correct == Some(false);
        if wrong && on_wrong == OnWrong::Reveal {
            q.revealed = true;
        }
        let attempt = q.attempts;
        let ms = now.saturating_sub(q.shown_at);
        let labels = |v: &[usize]| {
            v.iter()
                .filter_map(|&i| LABELS.get(i).map(|c| c.to_string()))
                .collect()
        };
        let answer = match &response {
            Response::Number(x) => AnswerValue::Number(*x),
            Response::Choices(v) => AnswerValue::Labels(labels(v)),
        };
        let feedback = Feedback {
            correct: earned.correct,
            credit: earned.credit,
            attempt,
            revealed: q.revealed,
            explanations: q
                .instance
                .choices
                .iter()
                .zip(LABELS)
                .map(|(c, l)| (l, c.explanation.clone()))
                .collect(),
            may_retry: question.graded && wrong && !q.revealed,
            log_error: None,
        };
        let seed = q.instance.seed;
        let mut e = self.event(EventKind::Answer);
        e.lesson = Some(lesson_id);
        e.lesson_hash = Some(self.hashes[self.lesson].clone());
        e.question = Some(question.id.clone());
        e.seed = Some(seed.to_string());
        e.mode = Some(if exam {
            Mode::Exam
        } else if question.graded {
            Mode::Graded
        } else {
            Mode::Poll
        });
        e.answer = Some(answer);
        e.correct = earned.correct.map_or(LogGrade::Null, LogGrade::Value);
        e.credit = earned.credit.map_or(LogGrade::Null, LogGrade::Value);
        e.attempt = Some(attempt);
        e.after_reveal = Some(after_reveal);
        e.ms = Some(ms);
        e.params = Some(params);
        let mut feedback = feedback;
        if let LabOutcome::LogError(m) = self.emit(e) {
            feedback.log_error = Some(m);
        }
        LabOutcome::Graded(feedback)
    }
}

/// A student's progress in one lesson, computed from the log.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LessonProgress {
    /// Distinct steps viewed.
    pub steps_seen: HashSet<usize>,
    /// Distinct questions answered.
    pub answered: HashSet<String>,
    /// Sum of the last credit per graded question (ignoring resets: the last
    /// answer ever counts).
    pub score: f64,
    /// The last step viewed: where to resume.
    pub last_step: Option<usize>,
}

/// Progress per lesson id from a student's events (in log order).
#[must_use]
pub fn progress(events: &[Event]) -> HashMap<String, LessonProgress> {
    let mut out: HashMap<String, LessonProgress> = HashMap::new();
    let mut last_credit: HashMap<(String, String), f64> = HashMap::new();
    for e in events {
        let Some(l) = &e.lesson else { continue };
        let p = out.entry(l.clone()).or_default();
        match e.event {
            EventKind::StepView => {
                if let Some(s) = e.step {
                    p.steps_seen.insert(s);
                    p.last_step = Some(s);
                }
            }
            EventKind::Answer => {
                if let Some(q) = &e.question {
                    p.answered.insert(q.clone());
                    if let Some(c) = e.credit.value() {
                        last_credit.insert((l.clone(), q.clone()), c);
                    }
                }
            }
            _ => {}
        }
    }
    for ((l, _), c) in last_credit {
        if let Some(p) = out.get_mut(&l) {
            p.score += c;
        }
    }
    out
}

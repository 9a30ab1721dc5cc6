//! The terminal lab's state: who is working, the
//! [`CourseLab`](crate::app::CourseLab) they drive and what the view keeps
//! beside it (the selected control, the text typed, feedback, the help).
//! Commands become [`LabAction`]s here; the lab grades and logs.

use super::keys::{self, Command, KeyMode};
use super::picture::{ColourMode, Pictures, Slot};
use crate::app::{Feedback, LabAction, LabOutcome, Pending, StartError, Started, Term};
pub use crate::app::{Lab, LaunchOptions, RecorderFactory};
use crate::lesson::{Control, Step, params};
use crate::render::mesh::Shading;
use crate::shade::Model;
use crossterm::event::KeyEvent;
use ratatui::layout::Rect;
use std::collections::{HashMap, HashSet};

/// One control of a scene step that Tab selects and +/− change.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Item {
    /// A lesson parameter (a slider in the window).
    Param(crate::lesson::ParamKind),
    /// A term of the Phong model, on or off.
    Term(Term),
    /// The lecture's model: Lambert, Phong, Blinn-Phong.
    Model,
    /// A mesh's shading: flat, Gouraud, Phong.
    Shading,
    /// The display's exposure.
    Exposure,
}

/// The shadings, in the lecture's order.
const SHADINGS: [Shading; 3] = [Shading::Flat, Shading::Gouraud, Shading::Phong];

/// The log's state as the status line shows it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LogState {
    Saved,
    Unsaved(String),
}

/// The terminal lab: the identity screen, then the session.
pub struct TuiApp {
    pub(super) phase: Phase,
    pub(super) colour: ColourMode,
    pub(super) help: bool,
    exit: bool,
}

// One per program; boxing the identity screen too would buy nothing.
#[allow(clippy::large_enum_variant)]
pub(super) enum Phase {
    Identity(IdentityScreen),
    Lab(Box<Session>),
}

pub(super) struct IdentityScreen {
    pub(super) typed: String,
    pub(super) error: Option<String>,
    /// `None` once the recorder factory was used up by a failed start.
    pending: Option<Pending>,
}

/// A running session: the lab and what the view keeps beside it.
pub(super) struct Session {
    pub(super) lab: Lab,
    pub(super) log: LogState,
    /// The last feedback per (lesson, step).
    pub(super) feedback: HashMap<(usize, usize), Feedback>,
    /// A numeric answer's text as typed, per (lesson, step).
    pub(super) typed: HashMap<(usize, usize), String>,
    pub(super) pictures: Pictures,
    /// A note for the student, shown until the next step.
    pub(super) note: Option<String>,
    /// `Quit` was applied; a second q quits even with unsaved events.
    quitting: bool,
    /// A lesson reset waiting for y/n: the lesson's id.
    pub(super) confirm_reset: Option<String>,
    /// The selected control of the current scene step (an index into
    /// [`Session::items`]).
    pub(super) selected: usize,
    /// The step text's first line shown.
    pub(super) scroll: u16,
    /// Scroll to the end (fresh feedback) in the next frame.
    pub(super) scroll_to_end: bool,
    /// Question steps whose hint is shown.
    pub(super) hints: HashSet<(usize, usize)>,
}

impl TuiApp {
    /// The terminal lab for `opts`. `last_student` prefills the identity
    /// screen (the caller reads it, so tests need no config folder).
    #[must_use]
    pub fn new(opts: LaunchOptions, last_student: Option<String>, colour: ColourMode) -> Self {
        let (student, pending) = opts.split();
        let given = student.clone();
        let mut app = Self {
            phase: Phase::Identity(IdentityScreen {
                typed: student.or(last_student).unwrap_or_default(),
                error: None,
                pending: Some(pending),
            }),
            colour,
            help: false,
            exit: false,
        };
        if let Some(id) = given {
            app.start(&id);
        }
        app
    }

    /// The lab, once the student started.
    #[must_use]
    pub fn lab(&self) -> Option<&Lab> {
        match &self.phase {
            Phase::Lab(s) => Some(&s.lab),
            Phase::Identity(_) => None,
        }
    }

    /// The identity screen's message; `None` once the lab started.
    #[must_use]
    pub fn identity_error(&self) -> Option<&str> {
        match &self.phase {
            Phase::Identity(s) => s.error.as_deref(),
            Phase::Lab(_) => None,
        }
    }

    /// Whether the program should end now.
    #[must_use]
    pub fn exit_requested(&self) -> bool {
        self.exit
    }

    /// Whether the list of keys is shown.
    #[must_use]
    pub fn help_shown(&self) -> bool {
        self.help
    }

    /// The note shown above the status line, if any.
    #[must_use]
    pub fn note(&self) -> Option<&str> {
        match &self.phase {
            Phase::Lab(s) => s.note.as_deref(),
            Phase::Identity(_) => None,
        }
    }

    /// The control Tab has selected on a scene step.
    #[must_use]
    pub fn selected_item(&self) -> Option<Item> {
        match &self.phase {
            Phase::Lab(s) => s.items().get(s.selected).copied(),
            Phase::Identity(_) => None,
        }
    }

    /// Where `slot` of the current step was drawn in the last frame
    /// (`None`: the step's or question's own figure; `Some('A')`: panel or
    /// choice A).
    #[must_use]
    pub fn picture_area(&self, slot: Slot) -> Option<Rect> {
        match &self.phase {
            Phase::Lab(s) => s.pictures.area(slot),
            Phase::Identity(_) => None,
        }
    }

    /// How many pictures were rendered so far.
    #[must_use]
    pub fn renders(&self) -> u64 {
        match &self.phase {
            Phase::Lab(s) => s.pictures.renders(),
            Phase::Identity(_) => 0,
        }
    }

    /// What keys mean now.
    #[must_use]
    pub fn key_mode(&self) -> KeyMode {
        match &self.phase {
            Phase::Identity(_) => KeyMode::Identity,
            Phase::Lab(_) if self.help => KeyMode::Help,
            Phase::Lab(s) if s.confirm_reset.is_some() => KeyMode::Confirm,
            Phase::Lab(s) => KeyMode::Lab {
                number: s
                    .lab
                    .current_question()
                    .is_some_and(|q| q.instance.numeric.is_some()),
            },
        }
    }

    /// The lab actions `key` would apply now, without applying them (for
    /// tests of the key map).
    #[must_use]
    pub fn actions_for(&self, key: KeyEvent) -> Vec<LabAction> {
        let Some(cmd) = keys::command(key, self.key_mode()) else {
            return Vec::new();
        };
        match &self.phase {
            Phase::Lab(s) if !self.help => s.plan(cmd),
            _ => Vec::new(),
        }
    }

    /// Handles one key press.
    pub fn key(&mut self, key: KeyEvent) {
        if let Some(cmd) = keys::command(key, self.key_mode()) {
            self.command(cmd);
        }
    }

    /// Carries out one command.
    pub fn command(&mut self, cmd: Command) {
        if self.help {
            // Any key closes the list; Ctrl-C still quits.
            self.help = false;
            if cmd != Command::Quit {
                return;
            }
        }
        match &mut self.phase {
            Phase::Identity(screen) => match cmd {
                Command::Quit => self.exit = true,
                Command::Type(c) => {
                    screen.typed.push(c);
                    screen.error = None;
                }
                Command::Erase => {
                    screen.typed.pop();
                }
                Command::Submit => {
                    let typed = screen.typed.clone();
                    self.start(&typed);
                }
                _ => {}
            },
            Phase::Lab(session) => match cmd {
                Command::Help => self.help = true,
                Command::Quit => {
                    if session.quit() {
                        self.exit = true;
                    }
                }
                cmd => session.command(cmd),
            },
        }
    }

    /// Ends the session at once (SIGTERM, a closed terminal): `session_end`
    /// is recorded; unsaved events stay held by the recorder.
    pub fn terminate(&mut self) {
        if let Phase::Lab(s) = &mut self.phase
            && !s.quitting
        {
            s.quitting = true;
            s.apply(LabAction::Quit);
        }
        self.exit = true;
    }

    /// Starts the session as `typed`, or says on the identity screen why not.
    fn start(&mut self, typed: &str) {
        let Phase::Identity(screen) = &mut self.phase else {
            return;
        };
        match crate::app::start(&mut screen.pending, typed) {
            Ok(Some(started)) => self.phase = Phase::Lab(Box::new(Session::new(started))),
            Ok(None) => {}
            Err(e @ StartError::InvalidId(_)) => screen.error = Some(e.to_string()),
            Err(e @ StartError::Log(_)) => {
                screen.error = Some(format!(
                    "{e} Quit (Esc) and start it again, or ask your instructor."
                ));
            }
        }
    }
}

impl Session {
    fn new(started: Started) -> Self {
        let Started {
            lab,
            outcomes,
            note,
        } = started;
        let mut session = Self {
            lab,
            log: LogState::Saved,
            feedback: HashMap::new(),
            typed: HashMap::new(),
            pictures: Pictures::default(),
            note: None,
            quitting: false,
            confirm_reset: None,
            selected: 0,
            scroll: 0,
            scroll_to_end: false,
            hints: HashSet::new(),
        };
        for out in outcomes {
            session.noted(out);
        }
        session.note = note;
        session
    }

    /// The current scene step's controls, in Tab order: its parameters as
    /// the lesson lists them, the switches it offers, the exposure.
    pub(super) fn items(&self) -> Vec<Item> {
        let Step::Scene { params: ps, .. } = self.lab.current_step() else {
            return Vec::new();
        };
        let mut v: Vec<Item> = ps.iter().map(|p| Item::Param(p.param)).collect();
        if self.lab.offers(Control::Terms) {
            v.extend(Term::ALL.map(Item::Term));
        }
        if self.lab.offers(Control::Model) {
            v.push(Item::Model);
        }
        if self.lab.offers(Control::Shading) {
            v.push(Item::Shading);
        }
        v.push(Item::Exposure);
        v
    }

    /// The lab actions a command asks for, read from the current state.
    pub(super) fn plan(&self, cmd: Command) -> Vec<LabAction> {
        let lab = &self.lab;
        let (lesson, step) = lab.position();
        let steps = lab.current_lesson().steps.len();
        let lessons = lab.course().lessons.len();
        match cmd {
            Command::NextStep if step + 1 < steps => vec![LabAction::NextStep],
            // On the last step → goes on to the next lesson, as the
            // window's "Next lesson →" does.
            Command::NextStep | Command::NextLesson if lesson + 1 < lessons => {
                vec![LabAction::OpenLesson(lesson + 1)]
            }
            Command::PrevStep if step > 0 => vec![LabAction::PrevStep],
            Command::PrevLesson if lesson > 0 => vec![LabAction::OpenLesson(lesson - 1)],
            Command::Adjust(n) => self.adjust(n).into_iter().collect(),
            Command::MoveLight { right, up } => self.move_light(right, up).into_iter().collect(),
            Command::ResetScene if lab.current_scene().is_some() => vec![LabAction::ResetScene],
            Command::Choose(i) if lab.current_question().is_some() => vec![LabAction::Choose(i)],
            Command::Submit if lab.current_question().is_some() => {
                let mut v = Vec::new();
                if let Some(x) = self.typed_number() {
                    v.push(LabAction::EnterNumber(x));
                }
                v.push(LabAction::Submit);
                v
            }
            Command::Type(_) | Command::Erase => {
                let mut text = self.typed.get(&(lesson, step)).cloned().unwrap_or_default();
                edit(&mut text, cmd);
                parse_number(&text)
                    .map(LabAction::EnterNumber)
                    .into_iter()
                    .collect()
            }
            Command::Yes => self
                .confirm_reset
                .iter()
                .map(|id| LabAction::Reset {
                    lesson: Some(id.clone()),
                    confirmed: true,
                })
                .collect(),
            _ => Vec::new(),
        }
    }

    /// The typed numeric answer of the current step, if it is a number.
    fn typed_number(&self) -> Option<f64> {
        self.typed
            .get(&self.lab.position())
            .and_then(|t| parse_number(t))
    }

    /// The action that changes the selected control by `n` of its steps.
    fn adjust(&self, n: i32) -> Option<LabAction> {
        let lab = &self.lab;
        let item = *self.items().get(self.selected)?;
        let Step::Scene { params: ps, .. } = lab.current_step() else {
            return None;
        };
        Some(match item {
            Item::Param(kind) => {
                let p = ps.iter().find(|p| p.param == kind)?;
                let v = params::get(lab.current_scene()?, kind)?;
                // On the slider's grid (min + k·step), as the window's
                // slider snaps; the lab clamps to the range.
                let k = ((v - p.min) / p.step).round() + n as f32;
                LabAction::SetParam(kind, p.min + k * p.step)
            }
            Item::Term(t) => LabAction::SetTerm(t, !lab.terms().get(t)),
            Item::Model => {
                let m = lab.current_scene()?.model;
                LabAction::SetModel(cycle(&Model::ALL, m, n))
            }
            Item::Shading => {
                let s = lab.current_scene()?.object.mesh.as_ref()?.shading;
                LabAction::SetShading(cycle(&SHADINGS, s, n))
            }
            Item::Exposure => {
                // Thirds of a stop, on the grid 2^(k/3).
                let k = (3.0 * lab.exposure().log2()).round() + n as f32;
                LabAction::SetExposure((k / 3.0).exp2())
            }
        })
    }

    /// The action that turns the light `right` and `up` steps as seen in
    /// the picture: about the camera's up axis (left/right) and its right
    /// axis (up/down), so "up" moves the light up the picture whatever its
    /// azimuth.
    fn move_light(&self, right: i32, up: i32) -> Option<LabAction> {
        let lab = &self.lab;
        if !lab.light_movable() {
            return None;
        }
        let step = f64::from(keys::LIGHT_STEP_DEG);
        let (az, el) = crate::app::turn_light(
            lab.current_scene()?,
            step * f64::from(right),
            step * f64::from(up),
        )?;
        Some(LabAction::SetLight { az, el })
    }

    /// Applies `action` and keeps what the student must see of the outcome.
    pub(super) fn apply(&mut self, action: LabAction) {
        let position = self.lab.position();
        let attempts = self.lab.current_question().map(|q| q.attempts);
        let submitting = action == LabAction::Submit;
        let out = self.lab.apply(action);
        if submitting {
            self.after_submit(position, attempts, &out);
        }
        self.noted(out);
        if self.lab.position() != position {
            self.note = None;
            self.selected = 0;
            self.scroll = 0;
        }
    }

    fn after_submit(&mut self, position: (usize, usize), attempts: Option<u32>, out: &LabOutcome) {
        let answered = self
            .lab
            .current_question()
            .is_some_and(|q| Some(q.attempts) > attempts);
        if !answered {
            return;
        }
        if let LabOutcome::Graded(f) = out {
            self.feedback.insert(position, f.clone());
            self.scroll_to_end = true;
            if let Some(m) = &f.log_error {
                self.log = LogState::Unsaved(m.clone());
                self.note = Some(
                    "Your answer was taken, but it is not saved yet (see the log state \
                     below); the lab keeps retrying."
                        .into(),
                );
            }
        }
    }

    fn noted(&mut self, out: LabOutcome) {
        match out {
            LabOutcome::LogError(m) => self.log = LogState::Unsaved(m),
            _ if !self.lab.has_unsaved() => self.log = LogState::Saved,
            _ => {}
        }
    }

    /// q: ends the session (`session_end`); with events still unsaved the
    /// first q is held back and the student warned. Whether to exit.
    fn quit(&mut self) -> bool {
        if self.quitting {
            return true;
        }
        self.quitting = true;
        self.apply(LabAction::Quit);
        if self.lab.has_unsaved() {
            self.note = Some(
                "Some of your work is not saved in the log yet. Press q again to quit anyway."
                    .into(),
            );
            return false;
        }
        true
    }

    fn command(&mut self, cmd: Command) {
        let position = self.lab.position();
        match cmd {
            Command::NextItem | Command::PrevItem => {
                let n = self.items().len();
                if n > 0 {
                    self.selected = if cmd == Command::NextItem {
                        (self.selected + 1) % n
                    } else {
                        (self.selected + n - 1) % n
                    };
                }
                return;
            }
            Command::Scroll(d) => {
                self.scroll = match d {
                    i32::MIN => 0,
                    i32::MAX => u16::MAX,
                    d => {
                        let s = i32::from(self.scroll).saturating_add(d);
                        u16::try_from(s.max(0)).unwrap_or(u16::MAX)
                    }
                };
                return;
            }
            Command::ToggleHint => {
                let has_hint = self
                    .lab
                    .current_step()
                    .question()
                    .is_some_and(|q| q.hint.is_some());
                if has_hint && !self.hints.remove(&position) {
                    self.hints.insert(position);
                }
                return;
            }
            Command::ResetLesson => {
                self.confirm_reset = Some(self.lab.current_lesson().id.clone());
                return;
            }
            Command::No => {
                self.confirm_reset = None;
                return;
            }
            Command::MoveLight { .. } if !self.lab.light_movable() => {
                self.note = Some("This step does not let you move the light.".into());
                return;
            }
            _ => {}
        }
        let actions = self.plan(cmd);
        match cmd {
            Command::Type(_) | Command::Erase => {
                let text = self.typed.entry(position).or_default();
                edit(text, cmd);
            }
            Command::Yes if self.confirm_reset.take().is_some() => self.feedback.clear(),
            _ => {}
        }
        for a in actions {
            self.apply(a);
        }
    }
}

/// `text` after a typing command.
fn edit(text: &mut String, cmd: Command) {
    match cmd {
        Command::Type(c) if text.chars().count() < 32 => text.push(c),
        Command::Erase => {
            text.pop();
        }
        _ => {}
    }
}

/// The element `n` places after `current` in `all` (before, if negative),
/// wrapping around.
fn cycle<T: Copy + PartialEq>(all: &[T], current: T, n: i32) -> T {
    let len = all.len() as i64;
    let i = all.iter().position(|&x| x == current).unwrap_or(0) as i64;
    let j = (i + i64::from(n.signum())).rem_euclid(len.max(1));
    all.get(j as usize).copied().unwrap_or(current)
}

/// A typed number: '.' or ',' as the decimal mark, spaces ignored.
#[must_use]
pub fn parse_number(s: &str) -> Option<f64> {
    let t: String = s.chars().filter(|c| !c.is_whitespace()).collect();
    let t = t.replace(',', ".");
    t.parse::<f64>().ok().filter(|x| x.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_take_either_decimal_mark() {
        assert_eq!(parse_number(" 0,5 "), Some(0.5));
        assert_eq!(parse_number("1 000.25"), Some(1000.25));
        assert_eq!(parse_number("-1e3"), Some(-1000.0));
        assert_eq!(parse_number("NaN"), None);
        assert_eq!(parse_number(""), None);
    }

    #[test]
    fn cycling_wraps_both_ways() {
        let all = [1, 2, 3];
        assert_eq!(cycle(&all, 1, 1), 2);
        assert_eq!(cycle(&all, 3, 1), 1);
        assert_eq!(cycle(&all, 1, -10), 3);
    }
}

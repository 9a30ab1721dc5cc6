//! Instructor reports: many students' logs merged, every answer re-graded
//! where the report has its lesson, and the class's results per question and
//! per student. Pure: logs come in as (file name, text) pairs, and the text
//! report, the CSV gradebook and the PNG charts go out as values.
//!
//! The rules, in the order they apply:
//!
//! 1. Lines. Blank lines are skipped. A line that is not a valid event is
//!    reported with its file and 1-based line number, as *torn* when the
//!    record was cut off (a write interrupted; often the file's last line)
//!    and as *bad* otherwise. A *duplicate* is a line whose session, t,
//!    event, lesson, question and attempt ([`Event::identity`]) equal an
//!    earlier line's; it is reported and ignored. Nothing here panics.
//! 2. Order. Each student's events are taken in time order (`t`), ties in
//!    the order the files and lines were given.
//! 3. Grading. An answer in mode `graded` whose `lesson_hash` matches a
//!    lesson the report has is re-graded; every disagreement with the logged
//!    `correct` is a problem (tampering or a grading bug), and the report's
//!    own result counts. Without a matching lesson the logged result is kept
//!    and the answer is listed as *unverified*. An answer in mode `exam` is
//!    graded with the exam key (or a lesson with its hash); without either
//!    it stays ungraded and unverified. Polls count for participation only.
//!    A parameterised question is re-drawn from the logged seed; a seed that
//!    is not the one the lab draws for that student is a problem too.
//! 4. Credit. Resets are ignored: the first answer ever is the first
//!    attempt, the last answer ever the final one. An answer given after a
//!    reveal earns nothing (it is neither a right first attempt nor right
//!    final credit).
//!
//! Per question the report gives the number of students who answered, how
//! many were right on the first attempt and finally, and the distribution
//! of their first and final answers (for a parameterised or numeric
//! question right/wrong only, since the choices differ per student or are
//! numbers).

use super::event::{AnswerValue, Event, EventKind, Grade as LogGrade, Mode};
use super::exam::ExamKey;
use crate::lesson::{Answer, LABELS, Lesson, Question, lesson_hash};
use crate::quiz::{self, Instance, Response};
use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use std::collections::{BTreeMap, BTreeSet, HashMap};
use tiny_skia::{Color, Paint, PathBuilder, Pixmap, Rect, Stroke, Transform};

/// What kind of problem a line has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ProblemKind {
    /// Not an event.
    Bad,
    /// A record cut off mid-write.
    Torn,
    /// The same record as an earlier line.
    Duplicate,
    /// The logged `correct` differs from the re-graded one.
    Disagreement,
    /// The answer does not fit its question (not a choice, wrong type).
    Unfit,
    /// A parameterised answer's seed is not the student's.
    Seed,
}

impl ProblemKind {
    fn name(self) -> &'static str {
        match self {
            ProblemKind::Bad => "bad line",
            ProblemKind::Torn => "torn line",
            ProblemKind::Duplicate => "duplicate",
            ProblemKind::Disagreement => "disagreement",
            ProblemKind::Unfit => "answer does not fit",
            ProblemKind::Seed => "wrong seed",
        }
    }
}

/// One problem, where it is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    pub file: String,
    /// 1-based.
    pub line: usize,
    pub kind: ProblemKind,
    pub message: String,
}

/// An answer the report could not grade itself.
#[derive(Debug, Clone, PartialEq)]
pub struct Unverified {
    pub file: String,
    pub line: usize,
    pub student: String,
    pub lesson: String,
    pub question: String,
    /// What the report did with it.
    pub note: String,
}

/// How a question's answers are shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// One right choice.
    Choice,
    /// Several choices may be picked.
    MultipleChoice,
    Numeric,
    /// Parameterised: the choices differ per student.
    Generated,
    /// Ungraded choices.
    Poll,
    /// A lesson version the report does not have.
    Unknown,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Choice => "choice",
            Kind::MultipleChoice => "multiple choice",
            Kind::Numeric => "numeric",
            Kind::Generated => "parameterised",
            Kind::Poll => "poll",
            Kind::Unknown => "unknown version",
        }
    }
}

/// One bar of a question's distribution: how many students' first and
/// final answers were this choice (or right, or wrong).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Bar {
    pub label: String,
    pub first: usize,
    pub last: usize,
    /// A right choice (or the "right" bar).
    pub right: bool,
}

/// One question's results.
#[derive(Debug, Clone, PartialEq)]
pub struct QuestionStats {
    pub lesson: String,
    pub question: String,
    pub kind: Kind,
    /// Students who answered it.
    pub students: usize,
    /// Right on the first attempt; `None` when nothing was graded.
    pub first_right: Option<usize>,
    pub final_right: Option<usize>,
    pub bars: Vec<Bar>,
}

/// One student's gradebook row. Scores are sums of credit (counts).
#[derive(Debug, Clone, PartialEq)]
pub struct StudentRow {
    pub student: String,
    /// Per lesson column ([`Report::lessons`]): the sum of final credit.
    pub lessons: Vec<f64>,
    /// Distinct question steps viewed.
    pub seen: usize,
    /// Distinct questions answered, polls included.
    pub participation: usize,
    /// Questions right on the first attempt.
    pub first_attempt: usize,
    /// The sum of final credit.
    pub score: f64,
    /// On the roster but without a single event.
    pub absent: bool,
}

/// The numbers the report's head gives.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Counts {
    pub files: usize,
    /// Non-blank lines.
    pub lines: usize,
    /// Events taken (not bad, torn or duplicate).
    pub events: usize,
    pub bad: usize,
    pub torn: usize,
    pub duplicates: usize,
    pub answers: usize,
    /// Graded-mode answers the report re-graded, and of those how many
    /// agreed with the log.
    pub regraded: usize,
    pub agreed: usize,
    /// Exam-mode answers graded from the key or a lesson.
    pub exam_graded: usize,
    /// Answers kept with their logged result (or ungraded).
    pub unverified: usize,
    pub polls: usize,
}

/// A whole report.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    pub counts: Counts,
    /// In file, then line order.
    pub problems: Vec<Problem>,
    pub unverified: Vec<Unverified>,
    /// The gradebook's lesson columns: the lessons any student's events
    /// name, in course order, then the key's, then the rest by id.
    pub lessons: Vec<String>,
    /// By student id.
    pub students: Vec<StudentRow>,
    /// In course order.
    pub questions: Vec<QuestionStats>,
    /// With a roster: its ids without events, and ids with events not on it.
    pub roster: Option<RosterCheck>,
}

/// The roster's view of the class.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RosterCheck {
    pub listed: usize,
    pub absent: Vec<String>,
    pub not_on_roster: Vec<String>,
}

/// The student ids of a roster CSV: the first column of each row; a first
/// row whose first cell is `student`, `id`, `student_id`, `username` or
/// `login` (any case) is a header. Blank rows are skipped, repeats dropped.
#[must_use]
pub fn parse_roster(text: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let cell = csv_first_cell(line);
        if cell.is_empty() {
            continue;
        }
        let lower = cell.to_ascii_lowercase();
        if i == 0 && ["student", "id", "student_id", "username", "login"].contains(&lower.as_str())
        {
            continue;
        }
        if !out.contains(&cell) {
            out.push(cell);
        }
    }
    out
}

/// The first cell of a CSV row, unquoted and trimmed.
fn csv_first_cell(line: &str) -> String {
    let line = line.trim_start_matches('\u{feff}').trim();
    if let Some(rest) = line.strip_prefix('"') {
        let mut out = String::new();
        let mut chars = rest.chars().peekable();
        while let Some(c) = chars.next() {
            if c == '"' {
                if chars.peek() == Some(&'"') {
                    chars.next();
                    out.push('"');
                } else {
                    break;
                }
            } else {
                out.push(c);
            }
        }
        return out.trim().to_string();
    }
    line.split(',').next().unwrap_or("").trim().to_string()
}

/// A line taken as an event, with where it came from.
struct Rec {
    ev: Event,
    file: usize,
    line: usize,
}

/// Reads every line of every log; the events in input order, and the
/// problems and counts of lines.
fn read_logs(
    logs: &[(String, String)],
    counts: &mut Counts,
    problems: &mut Vec<Problem>,
) -> Vec<Rec> {
    type Identity = (
        String,
        String,
        EventKind,
        Option<String>,
        Option<String>,
        Option<u32>,
    );
    let mut seen: HashMap<Identity, (usize, usize, usize)> = HashMap::new();
    let mut recs: Vec<Rec> = Vec::new();
    counts.files = logs.len();
    for (fi, (name, text)) in logs.iter().enumerate() {
        let ends_cleanly = text.is_empty() || text.ends_with('\n');
        let pieces: Vec<&str> = text.split('\n').collect();
        let last = pieces.len();
        for (i, raw) in pieces.iter().enumerate() {
            let line = raw.strip_suffix('\r').unwrap_or(raw);
            if line.trim().is_empty() {
                continue;
            }
            counts.lines += 1;
            let n = i + 1;
            let problem = |kind, message: String| Problem {
                file: name.clone(),
                line: n,
                kind,
                message,
            };
            match Event::from_line(line) {
                Ok(ev) => {
                    let id = ev.identity();
                    if let Some(&(f0, l0, r0)) = seen.get(&id) {
                        counts.duplicates += 1;
                        let same = recs[r0].ev == ev;
                        problems.push(problem(
                            ProblemKind::Duplicate,
                            format!(
                                "the same record as {}:{l0}{}; ignored",
                                logs[f0].0,
                                if same {
                                    ""
                                } else {
                                    " but with different fields"
                                }
                            ),
                        ));
                        continue;
                    }
                    seen.insert(id, (fi, n, recs.len()));
                    recs.push(Rec {
                        ev,
                        file: fi,
                        line: n,
                    });
                }
                Err(message) => {
                    let cut_at_end = i + 1 == last && !ends_cleanly;
                    let eof = serde_json::from_str::<serde_json::Value>(line)
                        .err()
                        .is_some_and(|e| e.is_eof());
                    if cut_at_end || eof {
                        counts.torn += 1;
                        let why = if cut_at_end {
                            "the file ends mid-record"
                        } else {
                            "the record is cut off"
                        };
                        problems.push(problem(ProblemKind::Torn, format!("{why}; ignored")));
                    } else {
                        counts.bad += 1;
                        problems.push(problem(ProblemKind::Bad, format!("{message}; ignored")));
                    }
                }
            }
        }
    }
    counts.events = recs.len();
    recs
}

/// One answer as it counts.
#[derive(Debug, Clone)]
struct Scored {
    /// Right or wrong as graded; `None` for ungraded.
    correct: Option<bool>,
    credit: Option<f64>,
    after_reveal: bool,
    labels: Option<Vec<String>>,
}

impl Scored {
    /// Right and earning: not after a reveal.
    fn right(&self) -> bool {
        self.correct == Some(true) && !self.after_reveal
    }

    fn earned(&self) -> f64 {
        if self.after_reveal {
            0.0
        } else {
            self.credit.unwrap_or(0.0)
        }
    }
}

type QKey = (String, String);

/// What the report knows to grade with.
struct Grader<'a> {
    /// (lesson id, lesson_hash, question id) → question, from the lessons.
    lessons: HashMap<(String, String, String), &'a Question>,
    key: Option<&'a ExamKey>,
    instances: HashMap<(String, String, String, u64), Result<Instance, String>>,
}

impl Grader<'_> {
    fn in_lessons(&self, l: &str, h: &str, q: &str) -> Option<Question> {
        self.lessons
            .get(&(l.to_string(), h.to_string(), q.to_string()))
            .map(|q| (*q).clone())
    }

    fn in_key(&self, l: &str, h: &str, q: &str) -> Option<Question> {
        self.key.and_then(|k| k.question(l, h, q))
    }

    /// Grades `ev`'s answer to `q` (of the lesson version `hash`); the
    /// problems it shows (a foreign seed) go to `problems`.
    fn grade(
        &mut self,
        q: &Question,
        hash: &str,
        ev: &Event,
        seed_problem: &mut Option<String>,
    ) -> Result<quiz::Grade, String> {
        let lesson = ev.lesson.as_deref().unwrap_or_default();
        let seed = match &q.answer {
            Answer::Generated(_) => {
                let own = quiz::seed(&ev.student, lesson, &q.id);
                match &ev.seed {
                    None => own,
                    Some(s) => {
                        let logged: u64 = s
                            .parse()
                            .map_err(|_| format!("seed \"{s}\" is not a decimal number"))?;
                        if logged != own {
                            *seed_problem = Some(format!(
                                "{} {lesson}/{}: seed {logged} is not the one the lab draws for this student ({own}); graded with the logged seed",
                                ev.student, q.id
                            ));
                        }
                        logged
                    }
                }
            }
            _ => 0,
        };
        let k = (lesson.to_string(), hash.to_string(), q.id.clone(), seed);
        let inst = self
            .instances
            .entry(k)
            .or_insert_with(|| match &q.answer {
                Answer::Generated(g) => quiz::generate(g, seed).map_err(|e| e.to_string()),
                _ => quiz::instance(q, &ev.student, lesson).map_err(|e| e.to_string()),
            })
            .clone()?;
        let response = match &ev.answer {
            None => return Err("the answer is missing".into()),
            Some(AnswerValue::Number(x)) => Response::Number(*x),
            Some(AnswerValue::Labels(ls)) => {
                let mut v = Vec::new();
                for l in ls {
                    let mut cs = l.chars();
                    let i = match (cs.next(), cs.next()) {
                        (Some(c), None) => LABELS.iter().position(|&x| x == c),
                        _ => None,
                    };
                    match i {
                        Some(i) => v.push(i),
                        None => return Err(format!("\"{l}\" is not a choice label")),
                    }
                }
                Response::Choices(v)
            }
        };
        quiz::grade(q, &inst, &response).map_err(|e| e.to_string())
    }
}

fn answer_text(a: Option<&AnswerValue>) -> String {
    match a {
        None => "nothing".into(),
        Some(AnswerValue::Number(x)) => format!("{x}"),
        Some(AnswerValue::Labels(v)) if v.is_empty() => "no choice".into(),
        Some(AnswerValue::Labels(v)) => v.join("+"),
    }
}

fn yes_no(c: Option<bool>) -> &'static str {
    match c {
        Some(true) => "right",
        Some(false) => "wrong",
        None => "null",
    }
}

/// Shape of a question for its chart, from what the report knows.
fn kind_of(q: &Question) -> (Kind, usize, Vec<usize>) {
    match &q.answer {
        Answer::Choices {
            choices,
            key,
            multiple,
            ..
        } => {
            let key = key
                .iter()
                .filter_map(|c| LABELS.iter().position(|l| l == c))
                .collect();
            let kind = if !q.graded {
                Kind::Poll
            } else if *multiple {
                Kind::MultipleChoice
            } else {
                Kind::Choice
            };
            (kind, choices.len(), key)
        }
        Answer::Numeric { .. } => (Kind::Numeric, 0, Vec::new()),
        Answer::Generated(_) => (Kind::Generated, 0, Vec::new()),
    }
}

/// Builds the report of `logs` ((file name, text) pairs): answers are
/// re-graded against `lessons` (matched by id and `lesson_hash`) and exam
/// answers graded with `key`; `roster` lists the class's student ids.
#[must_use]
pub fn build(
    logs: &[(String, String)],
    lessons: &[Lesson],
    key: Option<&ExamKey>,
    roster: Option<&[String]>,
) -> Report {
    let mut counts = Counts::default();
    let mut problems = Vec::new();
    let mut unverified = Vec::new();
    let recs = read_logs(logs, &mut counts, &mut problems);

    // Lesson order and the questions the report can grade with.
    let mut order: Vec<String> = Vec::new();
    let mut q_order: Vec<QKey> = Vec::new();
    let mut shape: HashMap<QKey, (Kind, usize, Vec<usize>)> = HashMap::new();
    let mut grader = Grader {
        lessons: HashMap::new(),
        key,
        instances: HashMap::new(),
    };
    for l in lessons {
        let h = lesson_hash(l);
        if !order.contains(&l.id) {
            order.push(l.id.clone());
        }
        for q in l.steps.iter().filter_map(|s| s.question()) {
            grader
                .lessons
                .insert((l.id.clone(), h.clone(), q.id.clone()), q);
            let k = (l.id.clone(), q.id.clone());
            if !shape.contains_key(&k) {
                shape.insert(k.clone(), kind_of(q));
                q_order.push(k);
            }
        }
    }
    if let Some(key) = key {
        for (lid, kl) in &key.lessons {
            if !order.contains(lid) {
                order.push(lid.clone());
            }
            for qid in kl.questions.keys() {
                let k = (lid.clone(), qid.clone());
                if !shape.contains_key(&k)
                    && let Some(q) = key.question(lid, &kl.lesson_hash, qid)
                {
                    shape.insert(k.clone(), kind_of(&q));
                    q_order.push(k);
                }
            }
        }
    }

    // Each student's events in time order.
    let mut by_student: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for (i, r) in recs.iter().enumerate() {
        by_student.entry(&r.ev.student).or_default().push(i);
    }
    for v in by_student.values_mut() {
        v.sort_by(|&a, &b| {
            let (ra, rb) = (&recs[a], &recs[b]);
            (&ra.ev.t, ra.file, ra.line).cmp(&(&rb.ev.t, rb.file, rb.line))
        });
    }

    let mut used_lessons: BTreeSet<String> = BTreeSet::new();
    // (lesson, question) → student → answers in time order.
    let mut answers: BTreeMap<QKey, BTreeMap<String, Vec<Scored>>> = BTreeMap::new();
    let mut seen_steps: BTreeMap<String, BTreeSet<QKey>> = BTreeMap::new();
    for (student, idx) in &by_student {
        seen_steps.entry((*student).to_string()).or_default();
        for &i in idx {
            let r = &recs[i];
            let ev = &r.ev;
            let Some(lesson) = &ev.lesson else { continue };
            used_lessons.insert(lesson.clone());
            match ev.event {
                EventKind::StepView => {
                    if let Some(q) = &ev.question {
                        seen_steps
                            .entry((*student).to_string())
                            .or_default()
                            .insert((lesson.clone(), q.clone()));
                    }
                }
                EventKind::Answer => {
                    let qid = ev.question.clone().unwrap_or_default();
                    let scored = score_answer(
                        ev,
                        &logs[r.file].0,
                        r.line,
                        &mut grader,
                        &mut counts,
                        &mut problems,
                        &mut unverified,
                    );
                    answers
                        .entry((lesson.clone(), qid))
                        .or_default()
                        .entry((*student).to_string())
                        .or_default()
                        .push(scored);
                }
                _ => {}
            }
        }
    }
    let file_index: HashMap<&str, usize> = logs
        .iter()
        .enumerate()
        .map(|(i, (n, _))| (n.as_str(), i))
        .collect();
    problems.sort_by_key(|p| (file_index.get(p.file.as_str()).copied(), p.line, p.kind));

    // Columns: lessons named by events, in course order, then the rest.
    let mut columns: Vec<String> = order
        .iter()
        .filter(|l| used_lessons.contains(*l))
        .cloned()
        .collect();
    for l in &used_lessons {
        if !columns.contains(l) {
            columns.push(l.clone());
        }
    }

    // Per student.
    let mut rows: BTreeMap<String, StudentRow> = BTreeMap::new();
    for (student, seen) in &seen_steps {
        rows.insert(
            student.clone(),
            StudentRow {
                student: student.clone(),
                lessons: vec![0.0; columns.len()],
                seen: seen.len(),
                participation: 0,
                first_attempt: 0,
                score: 0.0,
                absent: false,
            },
        );
    }
    for ((lesson, _), per) in &answers {
        let col = columns.iter().position(|c| c == lesson);
        for (student, v) in per {
            let Some(row) = rows.get_mut(student) else {
                continue;
            };
            row.participation += 1;
            if v.first().is_some_and(Scored::right) {
                row.first_attempt += 1;
            }
            let earned = v.last().map_or(0.0, Scored::earned);
            row.score += earned;
            if let Some(c) = col {
                row.lessons[c] += earned;
            }
        }
    }
    let roster_check = roster.map(|ids| {
        let absent: Vec<String> = ids
            .iter()
            .filter(|id| !rows.contains_key(*id))
            .cloned()
            .collect();
        let not_on_roster: Vec<String> =
            rows.keys().filter(|s| !ids.contains(s)).cloned().collect();
        for id in &absent {
            rows.insert(
                id.clone(),
                StudentRow {
                    student: id.clone(),
                    lessons: vec![0.0; columns.len()],
                    seen: 0,
                    participation: 0,
                    first_attempt: 0,
                    score: 0.0,
                    absent: true,
                },
            );
        }
        let mut absent = absent;
        absent.sort();
        RosterCheck {
            listed: ids.len(),
            absent,
            not_on_roster,
        }
    });

    // Per question, in course order, then the rest by id.
    for k in answers.keys() {
        if !q_order.contains(k) {
            q_order.push(k.clone());
        }
    }
    let questions = q_order
        .iter()
        .filter_map(|k| {
            let per = answers.get(k)?;
            Some(question_stats(k, per, shape.get(k)))
        })
        .collect();

    Report {
        counts,
        problems,
        unverified,
        lessons: columns,
        students: rows.into_values().collect(),
        questions,
        roster: roster_check,
    }
}

/// Grades one answer event by the rules of the module doc.
#[allow(clippy::too_many_arguments)]
fn score_answer(
    ev: &Event,
    file: &str,
    line: usize,
    grader: &mut Grader<'_>,
    counts: &mut Counts,
    problems: &mut Vec<Problem>,
    unverified: &mut Vec<Unverified>,
) -> Scored {
    counts.answers += 1;
    let lesson = ev.lesson.as_deref().unwrap_or_default();
    let qid = ev.question.as_deref().unwrap_or_default();
    let hash = ev.lesson_hash.as_deref().unwrap_or_default();
    let after_reveal = ev.after_reveal == Some(true);
    let labels = match &ev.answer {
        Some(AnswerValue::Labels(v)) => Some(v.clone()),
        _ => None,
    };
    let mode = ev.mode.unwrap_or(Mode::Graded);
    let mut scored = Scored {
        correct: None,
        credit: None,
        after_reveal,
        labels,
    };
    if mode == Mode::Poll {
        counts.polls += 1;
        return scored;
    }
    let question = match mode {
        Mode::Exam => grader
            .in_key(lesson, hash, qid)
            .or_else(|| grader.in_lessons(lesson, hash, qid)),
        _ => grader
            .in_lessons(lesson, hash, qid)
            .or_else(|| grader.in_key(lesson, hash, qid)),
    };
    let who = format!("{} {lesson}/{qid}", ev.student);
    let attempt = ev
        .attempt
        .map_or(String::new(), |a| format!(" attempt {a}"));
    let Some(q) = question else {
        counts.unverified += 1;
        let short: String = hash.chars().take(12).collect();
        let version = if hash.is_empty() {
            "no lesson_hash".to_string()
        } else {
            format!("lesson_hash {short}…")
        };
        let note = if mode == Mode::Exam {
            format!("exam answer, {version}: no key or lesson for this version; ungraded")
        } else {
            scored.correct = ev.correct.value();
            scored.credit = ev.credit.value();
            format!("{version}: logged {} kept", yes_no(ev.correct.value()))
        };
        unverified.push(Unverified {
            file: file.to_string(),
            line,
            student: ev.student.clone(),
            lesson: lesson.to_string(),
            question: qid.to_string(),
            note,
        });
        return scored;
    };
    let mut seed_problem = None;
    let graded = grader.grade(&q, hash, ev, &mut seed_problem);
    if let Some(m) = seed_problem {
        problems.push(Problem {
            file: file.to_string(),
            line,
            kind: ProblemKind::Seed,
            message: m,
        });
    }
    let (correct, credit) = match graded {
        Ok(g) => (g.correct, g.credit),
        Err(m) => {
            problems.push(Problem {
                file: file.to_string(),
                line,
                kind: ProblemKind::Unfit,
                message: format!("{who}{attempt}: {m}; it earns nothing"),
            });
            if q.graded {
                (Some(false), Some(0.0))
            } else {
                (None, None)
            }
        }
    };
    if mode == Mode::Exam {
        counts.exam_graded += 1;
    } else {
        counts.regraded += 1;
        let logged = ev.correct.value();
        let logged_null = matches!(ev.correct, LogGrade::Null | LogGrade::Absent);
        if logged == correct || (logged_null && correct.is_none()) {
            counts.agreed += 1;
        } else {
            problems.push(Problem {
                file: file.to_string(),
                line,
                kind: ProblemKind::Disagreement,
                message: format!(
                    "{who}{attempt} answered {}: logged {}, re-graded {}; the re-graded result counts",
                    answer_text(ev.answer.as_ref()),
                    yes_no(logged),
                    yes_no(correct)
                ),
            });
        }
    }
    scored.correct = correct;
    scored.credit = credit;
    scored
}

fn question_stats(
    (lesson, question): &QKey,
    per: &BTreeMap<String, Vec<Scored>>,
    shape: Option<&(Kind, usize, Vec<usize>)>,
) -> QuestionStats {
    let (mut kind, n, key) = shape.cloned().unwrap_or((Kind::Unknown, 0, Vec::new()));
    let firsts: Vec<&Scored> = per.values().filter_map(|v| v.first()).collect();
    let lasts: Vec<&Scored> = per.values().filter_map(|v| v.last()).collect();
    let any_graded = per.values().flatten().any(|s| s.correct.is_some());
    let labelled = per.values().flatten().any(|s| s.labels.is_some());
    if kind == Kind::Unknown && !labelled {
        // Numbers from a lesson version the report lacks: right/wrong.
        kind = Kind::Numeric;
    }
    let bars = match kind {
        Kind::Choice | Kind::MultipleChoice | Kind::Poll | Kind::Unknown => {
            let mut labels: Vec<String> = LABELS[..n.min(LABELS.len())]
                .iter()
                .map(char::to_string)
                .collect();
            for s in per.values().flatten() {
                for l in s.labels.iter().flatten() {
                    if !labels.contains(l) {
                        labels.push(l.clone());
                    }
                }
            }
            if kind == Kind::Unknown {
                labels.sort();
            }
            let count = |v: &[&Scored], l: &str| {
                v.iter()
                    .filter(|s| s.labels.iter().flatten().any(|x| x == l))
                    .count()
            };
            labels
                .iter()
                .map(|l| Bar {
                    label: l.clone(),
                    first: count(&firsts, l),
                    last: count(&lasts, l),
                    right: LABELS
                        .iter()
                        .position(|c| c.to_string() == *l)
                        .is_some_and(|i| key.contains(&i)),
                })
                .collect()
        }
        Kind::Numeric | Kind::Generated => {
            let right = |v: &[&Scored]| v.iter().filter(|s| s.right()).count();
            let wrong = |v: &[&Scored]| {
                v.iter()
                    .filter(|s| s.correct.is_some() && !s.right())
                    .count()
            };
            let none = |v: &[&Scored]| v.iter().filter(|s| s.correct.is_none()).count();
            let mut bars = vec![
                Bar {
                    label: "right".into(),
                    first: right(&firsts),
                    last: right(&lasts),
                    right: true,
                },
                Bar {
                    label: "wrong".into(),
                    first: wrong(&firsts),
                    last: wrong(&lasts),
                    right: false,
                },
            ];
            if none(&firsts) + none(&lasts) > 0 {
                bars.push(Bar {
                    label: "ungraded".into(),
                    first: none(&firsts),
                    last: none(&lasts),
                    right: false,
                });
            }
            bars
        }
    };
    let graded = any_graded && kind != Kind::Poll;
    QuestionStats {
        lesson: lesson.clone(),
        question: question.clone(),
        kind,
        students: per.len(),
        first_right: graded.then(|| firsts.iter().filter(|s| s.right()).count()),
        final_right: graded.then(|| lasts.iter().filter(|s| s.right()).count()),
        bars,
    }
}

/// A credit sum as a count: `3`, or `2.5`, `1.33` (two decimals at most).
#[must_use]
pub fn count_text(x: f64) -> String {
    if (x - x.round()).abs() < 1e-9 {
        return format!("{}", x.round() as i64);
    }
    let s = format!("{x:.2}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// A CSV field, quoted when it must be (RFC 4180).
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Width in characters of a full histogram bar.
const BAR: usize = 20;

fn bar_text(count: usize, of: usize) -> String {
    let n = if of == 0 {
        0
    } else {
        ((count as f64 / of as f64) * BAR as f64).round() as usize
    };
    "█".repeat(n.min(BAR))
}

/// Left-aligned columns separated by two spaces; no trailing spaces.
fn table(rows: &[Vec<String>]) -> Vec<String> {
    let cols = rows.iter().map(Vec::len).max().unwrap_or(0);
    let widths: Vec<usize> = (0..cols)
        .map(|c| {
            rows.iter()
                .filter_map(|r| r.get(c))
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    rows.iter()
        .map(|r| {
            let mut line = String::new();
            for (c, cell) in r.iter().enumerate() {
                line.push_str(cell);
                if c + 1 < r.len() {
                    let pad = widths[c] - cell.chars().count() + 2;
                    line.push_str(&" ".repeat(pad));
                }
            }
            line.trim_end().to_string()
        })
        .collect()
}

impl Report {
    /// The gradebook as CSV: `student`, one column per lesson (its score),
    /// `seen`, `participation`, `first_attempt`, `score`; one row per
    /// student, by id. Lines end in `\n`.
    #[must_use]
    pub fn csv(&self) -> String {
        let mut out = String::from("student");
        for l in &self.lessons {
            out.push(',');
            out.push_str(&csv_field(l));
        }
        out.push_str(",seen,participation,first_attempt,score\n");
        for r in &self.students {
            out.push_str(&csv_field(&r.student));
            for s in &r.lessons {
                out.push(',');
                out.push_str(&count_text(*s));
            }
            out.push_str(&format!(
                ",{},{},{},{}\n",
                r.seen,
                r.participation,
                r.first_attempt,
                count_text(r.score)
            ));
        }
        out
    }

    /// The report for the terminal.
    #[must_use]
    pub fn text(&self) -> String {
        let c = &self.counts;
        let mut out: Vec<String> = Vec::new();
        let active = self.students.iter().filter(|s| !s.absent).count();
        out.push("Shading Lab report".into());
        out.push(format!(
            "{} log files, {} lines: {} events, {} bad, {} torn, {} duplicates",
            c.files, c.lines, c.events, c.bad, c.torn, c.duplicates
        ));
        out.push(format!("{active} students"));
        let disagreed = c.regraded - c.agreed;
        out.push(format!(
            "{} answers: {} re-graded ({} agree, {} disagree), {} exam answers graded, {} unverified, {} polls",
            c.answers, c.regraded, c.agreed, disagreed, c.exam_graded, c.unverified, c.polls
        ));
        out.push(String::new());
        out.push(format!("Problems ({})", self.problems.len()));
        for p in &self.problems {
            out.push(format!(
                "  {}:{}: {}: {}",
                p.file,
                p.line,
                p.kind.name(),
                p.message
            ));
        }
        out.push(String::new());
        out.push(format!(
            "Unverified answers ({}): lesson versions this report does not have",
            self.unverified.len()
        ));
        for u in &self.unverified {
            out.push(format!(
                "  {}:{}: {} {}/{}: {}",
                u.file, u.line, u.student, u.lesson, u.question, u.note
            ));
        }
        if let Some(r) = &self.roster {
            out.push(String::new());
            out.push(format!(
                "Roster: {} listed, {} absent, {} not on the roster",
                r.listed,
                r.absent.len(),
                r.not_on_roster.len()
            ));
            if !r.absent.is_empty() {
                out.push(format!("  absent: {}", r.absent.join(", ")));
            }
            if !r.not_on_roster.is_empty() {
                out.push(format!(
                    "  not on the roster: {}",
                    r.not_on_roster.join(", ")
                ));
            }
        }
        out.push(String::new());
        out.push("Gradebook".into());
        let mut rows = vec![{
            let mut h = vec!["student".to_string()];
            h.extend(self.lessons.iter().cloned());
            h.extend(
                ["seen", "participation", "first_attempt", "score"]
                    .iter()
                    .map(ToString::to_string),
            );
            h
        }];
        for s in &self.students {
            let mut r = vec![s.student.clone()];
            r.extend(s.lessons.iter().map(|x| count_text(*x)));
            r.push(s.seen.to_string());
            r.push(s.participation.to_string());
            r.push(s.first_attempt.to_string());
            r.push(count_text(s.score));
            rows.push(r);
        }
        out.extend(table(&rows).into_iter().map(|l| format!("  {l}")));
        out.push(String::new());
        out.push(format!("Questions ({})", self.questions.len()));
        for q in &self.questions {
            let mut head = format!(
                "{}/{}: {}, {} students",
                q.lesson,
                q.question,
                q.kind.name(),
                q.students
            );
            if let (Some(f), Some(l)) = (q.first_right, q.final_right) {
                head.push_str(&format!(", first attempt right {f}, final right {l}"));
            }
            out.push(head);
            let mut rows = vec![vec![
                String::new(),
                "first".to_string(),
                String::new(),
                "final".to_string(),
            ]];
            for b in &q.bars {
                let label = if b.right {
                    format!("{} ✓", b.label)
                } else {
                    b.label.clone()
                };
                rows.push(vec![
                    label,
                    format!("{:<w$} {}", bar_text(b.first, q.students), b.first, w = BAR),
                    String::new(),
                    format!("{:<w$} {}", bar_text(b.last, q.students), b.last, w = BAR),
                ]);
            }
            // The empty third column keeps the two bars apart.
            out.extend(table(&rows).into_iter().map(|l| format!("  {l}")));
        }
        let mut text = out.join("\n");
        text.push('\n');
        text
    }

    /// One PNG bar chart per question, `width`×`height` pixels, named
    /// `LESSON.QUESTION.png`.
    pub fn charts(&self, width: u32, height: u32) -> Result<Vec<(String, Vec<u8>)>, String> {
        let font = FontRef::try_from_slice(epaint_default_fonts::UBUNTU_LIGHT)
            .map_err(|_| "the chart font cannot be read".to_string())?;
        let mut out = Vec::new();
        for q in &self.questions {
            let pixmap = chart(q, &font, width, height)
                .ok_or_else(|| format!("cannot draw a {width}×{height} chart"))?;
            let png = pixmap.encode_png().map_err(|e| e.to_string())?;
            let name = format!("{}.{}.png", file_safe(&q.lesson), file_safe(&q.question));
            out.push((name, png));
        }
        Ok(out)
    }
}

fn file_safe(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Align {
    Left,
    Center,
}

/// Draws `text` with its baseline at `y`, blending coverage into the
/// (opaque) pixmap.
fn draw_text(
    pixmap: &mut Pixmap,
    font: &FontRef<'_>,
    text: &str,
    size: f32,
    color: Color,
    (x, y): (f32, f32),
    align: Align,
) {
    let scaled = font.as_scaled(PxScale::from(size));
    let mut pen = 0.0;
    let mut glyphs = Vec::new();
    let mut prev = None;
    for c in text.chars() {
        let id = font.glyph_id(c);
        if let Some(p) = prev {
            pen += scaled.kern(p, id);
        }
        glyphs.push((id, pen));
        pen += scaled.h_advance(id);
        prev = Some(id);
    }
    let x0 = match align {
        Align::Left => x,
        Align::Center => x - pen / 2.0,
    };
    let (w, h) = (pixmap.width() as i64, pixmap.height() as i64);
    let (r, g, b) = (color.red(), color.green(), color.blue());
    let pixels = pixmap.pixels_mut();
    for (id, dx) in glyphs {
        let glyph = id.with_scale_and_position(PxScale::from(size), point(x0 + dx, y));
        let Some(outlined) = font.outline_glyph(glyph) else {
            continue;
        };
        let bounds = outlined.px_bounds();
        outlined.draw(|gx, gy, cov| {
            let px = bounds.min.x as i64 + i64::from(gx);
            let py = bounds.min.y as i64 + i64::from(gy);
            if px < 0 || py < 0 || px >= w || py >= h {
                return;
            }
            let p = &mut pixels[(py * w + px) as usize];
            let a = cov.clamp(0.0, 1.0);
            let mix = |dst: u8, src: f32| {
                (f32::from(dst) * (1.0 - a) + src * 255.0 * a)
                    .round()
                    .clamp(0.0, 255.0) as u8
            };
            if let Some(c) = tiny_skia::PremultipliedColorU8::from_rgba(
                mix(p.red(), r),
                mix(p.green(), g),
                mix(p.blue(), b),
                255,
            ) {
                *p = c;
            }
        });
    }
}

fn rgb(r: u8, g: u8, b: u8) -> Color {
    Color::from_rgba8(r, g, b, 255)
}

fn fill_rect(pixmap: &mut Pixmap, x: f32, y: f32, w: f32, h: f32, color: Color) {
    if let Some(rect) = Rect::from_xywh(x, y, w.max(0.0), h.max(0.0)) {
        let mut paint = Paint::default();
        paint.set_color(color);
        paint.anti_alias = true;
        pixmap.fill_rect(rect, &paint, Transform::identity(), None);
    }
}

fn line(pixmap: &mut Pixmap, (x0, y0): (f32, f32), (x1, y1): (f32, f32), width: f32, color: Color) {
    let mut pb = PathBuilder::new();
    pb.move_to(x0, y0);
    pb.line_to(x1, y1);
    if let Some(path) = pb.finish() {
        let mut paint = Paint::default();
        paint.set_color(color);
        paint.anti_alias = true;
        let stroke = Stroke {
            width,
            ..Stroke::default()
        };
        pixmap.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
    }
}

/// A clicker-style chart: per choice a pair of bars, the first answers
/// (dark) and the final ones (light); right choices in green, the others in
/// blue (Okabe–Ito).
fn chart(q: &QuestionStats, font: &FontRef<'_>, width: u32, height: u32) -> Option<Pixmap> {
    let mut pm = Pixmap::new(width, height)?;
    pm.fill(Color::WHITE);
    let (w, h) = (width as f32, height as f32);
    let u = w.min(h) / 400.0;
    let ink = rgb(0x22, 0x22, 0x22);
    let grey = rgb(0x88, 0x88, 0x88);
    let (blue, light_blue) = (rgb(0x00, 0x72, 0xB2), rgb(0x9c, 0xc8, 0xe6));
    let (green, light_green) = (rgb(0x00, 0x9E, 0x73), rgb(0x93, 0xd6, 0xc0));
    draw_text(
        &mut pm,
        font,
        &format!("{} / {}", q.lesson, q.question),
        20.0 * u,
        ink,
        (16.0 * u, 28.0 * u),
        Align::Left,
    );
    let mut sub = format!("{} · {} students", q.kind.name(), q.students);
    if let (Some(f), Some(l)) = (q.first_right, q.final_right) {
        sub.push_str(&format!(" · first attempt right {f} · final right {l}"));
    }
    draw_text(
        &mut pm,
        font,
        &sub,
        13.0 * u,
        grey,
        (16.0 * u, 48.0 * u),
        Align::Left,
    );
    // Legend, top right.
    let lx = w - 220.0 * u;
    fill_rect(&mut pm, lx, 62.0 * u, 12.0 * u, 12.0 * u, blue);
    draw_text(
        &mut pm,
        font,
        "first answer",
        12.0 * u,
        ink,
        (lx + 16.0 * u, 72.0 * u),
        Align::Left,
    );
    fill_rect(
        &mut pm,
        lx + 100.0 * u,
        62.0 * u,
        12.0 * u,
        12.0 * u,
        light_blue,
    );
    draw_text(
        &mut pm,
        font,
        "final answer",
        12.0 * u,
        ink,
        (lx + 116.0 * u, 72.0 * u),
        Align::Left,
    );
    draw_text(
        &mut pm,
        font,
        "green: the right answer",
        12.0 * u,
        green,
        (16.0 * u, 72.0 * u),
        Align::Left,
    );
    // Plot area.
    let (left, right, top, bottom) = (48.0 * u, w - 16.0 * u, 92.0 * u, h - 40.0 * u);
    let max = q
        .bars
        .iter()
        .map(|b| b.first.max(b.last))
        .max()
        .unwrap_or(0)
        .max(q.students)
        .max(1);
    let y_of = |n: usize| bottom - (bottom - top) * n as f32 / max as f32;
    // Gridlines at about five integer ticks.
    let step = (max as f32 / 5.0).ceil().max(1.0) as usize;
    let mut t = 0;
    while t <= max {
        let y = y_of(t);
        line(
            &mut pm,
            (left, y),
            (right, y),
            1.0 * u,
            rgb(0xe4, 0xe4, 0xe4),
        );
        draw_text(
            &mut pm,
            font,
            &t.to_string(),
            12.0 * u,
            grey,
            (left - 14.0 * u, y + 4.0 * u),
            Align::Center,
        );
        t += step;
    }
    line(&mut pm, (left, bottom), (right, bottom), 1.5 * u, ink);
    let n = q.bars.len().max(1) as f32;
    let slot = (right - left) / n;
    let bw = (slot * 0.32).min(60.0 * u);
    for (i, b) in q.bars.iter().enumerate() {
        let cx = left + slot * (i as f32 + 0.5);
        let (dark, light) = if b.right {
            (green, light_green)
        } else {
            (blue, light_blue)
        };
        for (k, (v, colour)) in [(b.first, dark), (b.last, light)].into_iter().enumerate() {
            let x = cx - bw - 2.0 * u + k as f32 * (bw + 4.0 * u);
            let y = y_of(v);
            fill_rect(&mut pm, x, y, bw, bottom - y, colour);
            draw_text(
                &mut pm,
                font,
                &v.to_string(),
                12.0 * u,
                ink,
                (x + bw / 2.0, y - 4.0 * u),
                Align::Center,
            );
        }
        draw_text(
            &mut pm,
            font,
            &b.label,
            15.0 * u,
            if b.right { green } else { ink },
            (cx, bottom + 22.0 * u),
            Align::Center,
        );
    }
    Some(pm)
}

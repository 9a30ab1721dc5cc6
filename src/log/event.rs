//! One participation-log event: the JSON object on one line of the log.
//! The format is stable and documented in `docs/LOG.md`; field names and
//! meanings never change under `"v": 1`.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The log format version every event carries.
pub const LOG_VERSION: u32 = 1;

/// What happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    SessionStart,
    SessionEnd,
    LessonOpen,
    StepView,
    Answer,
    Reset,
}

/// How an answer was taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Graded at once.
    Graded,
    /// Recorded ungraded; graded afterwards from an answer key.
    Exam,
    /// Participation only.
    Poll,
}

/// A student's answer: canonical choice labels in the lesson's order, or a
/// number.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum AnswerValue {
    Labels(Vec<String>),
    Number(f64),
}

/// A scene parameter's value as logged: a number or an [r, g, b] colour.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ParamValue {
    Number(f64),
    Rgb([f64; 3]),
}

/// One event. Fields that an event kind does not use are left out of its
/// line (`None` is not written), except that an answer always writes
/// `correct` and `credit`, as `null` when ungraded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Always [`LOG_VERSION`].
    pub v: u32,
    /// RFC 3339 UTC with milliseconds, e.g. `2026-12-01T10:00:00.123Z`.
    pub t: String,
    pub event: EventKind,
    pub student: String,
    pub session: String,
    /// The lab's version.
    pub app: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lesson: Option<String>,
    /// `reset`: whether every lesson was reset (then `lesson` is absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub all: Option<bool>,
    /// `step_view`: the step index.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lesson_hash: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub question: Option<String>,
    /// The instance seed as a decimal string.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode: Option<Mode>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub answer: Option<AnswerValue>,
    /// `answer`: right or wrong, `null` in exam and poll modes.
    #[serde(default, skip_serializing_if = "skip_grade", with = "nullable")]
    pub correct: Grade<bool>,
    /// `answer`: 0 to 1, `null` when ungraded.
    #[serde(default, skip_serializing_if = "skip_grade", with = "nullable")]
    pub credit: Grade<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attempt: Option<u32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub after_reveal: Option<bool>,
    /// Milliseconds from the question's first display to the submission.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ms: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub params: Option<BTreeMap<String, ParamValue>>,
}

/// A grade field: absent (not an answer), `null` (ungraded) or a value.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Grade<T> {
    #[default]
    Absent,
    Null,
    Value(T),
}

impl<T: Copy> Grade<T> {
    /// The value, if graded.
    #[must_use]
    pub fn value(&self) -> Option<T> {
        match self {
            Grade::Value(v) => Some(*v),
            _ => None,
        }
    }
}

fn skip_grade<T>(g: &Grade<T>) -> bool {
    matches!(g, Grade::Absent)
}

mod nullable {
    use super::Grade;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<T: Serialize, S: Serializer>(g: &Grade<T>, s: S) -> Result<S::Ok, S::Error> {
        match g {
            Grade::Value(v) => v.serialize(s),
            Grade::Null | Grade::Absent => s.serialize_none(),
        }
    }

    pub fn deserialize<'de, T: Deserialize<'de>, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Grade<T>, D::Error> {
        Ok(match Option::<T>::deserialize(d)? {
            Some(v) => Grade::Value(v),
            None => Grade::Null,
        })
    }
}

impl Event {
    /// An event of `kind` with the fields every event has; the rest empty.
    #[must_use]
    pub fn new(kind: EventKind, t: String, student: &str, session: &str) -> Self {
        Self {
            v: LOG_VERSION,
            t,
            event: kind,
            student: student.to_string(),
            session: session.to_string(),
            app: env!("CARGO_PKG_VERSION").to_string(),
            lesson: None,
            all: None,
            step: None,
            lesson_hash: None,
            question: None,
            seed: None,
            mode: None,
            answer: None,
            correct: Grade::Absent,
            credit: Grade::Absent,
            attempt: None,
            after_reveal: None,
            ms: None,
            params: None,
        }
    }

    /// The event as its log line, without the newline.
    #[must_use]
    pub fn to_line(&self) -> String {
        // Serialising plain data to a String cannot fail.
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Parses one log line; the message says what is wrong.
    pub fn from_line(line: &str) -> Result<Self, String> {
        let e: Event = serde_json::from_str(line).map_err(|e| e.to_string())?;
        if e.v != LOG_VERSION {
            return Err(format!("\"v\": expected {LOG_VERSION}, got {}", e.v));
        }
        if e.event == EventKind::Answer && (e.lesson.is_none() || e.question.is_none()) {
            return Err("an answer event needs \"lesson\" and \"question\"".into());
        }
        Ok(e)
    }

    /// The fields that make two lines the same record (a duplicate): session,
    /// t, event, lesson, question and attempt.
    #[must_use]
    pub fn identity(
        &self,
    ) -> (
        String,
        String,
        EventKind,
        Option<String>,
        Option<String>,
        Option<u32>,
    ) {
        (
            self.session.clone(),
            self.t.clone(),
            self.event,
            self.lesson.clone(),
            self.question.clone(),
            self.attempt,
        )
    }
}

/// The current time as RFC 3339 UTC with milliseconds.
#[must_use]
pub fn now_rfc3339() -> String {
    let d = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    rfc3339(d.as_secs() as i64, d.subsec_millis())
}

/// `secs` after the Unix epoch (UTC), with `millis`, as RFC 3339
/// (`YYYY-MM-DDTHH:MM:SS.mmmZ`). Civil-from-days after Howard Hinnant.
#[must_use]
pub fn rfc3339(secs: i64, millis: u32) -> String {
    let days = secs.div_euclid(86_400);
    let rem = secs.rem_euclid(86_400);
    let (h, m, s) = (rem / 3600, rem % 3600 / 60, rem % 60);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = if month <= 2 { y + 1 } else { y };
    format!("{year:04}-{month:02}-{d:02}T{h:02}:{m:02}:{s:02}.{millis:03}Z")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rfc3339_is_utc_with_milliseconds() {
        assert_eq!(rfc3339(0, 0), "1970-01-01T00:00:00.000Z");
        // 2026-12-01T10:00:00Z is 1 796 119 200 s after the epoch.
        assert_eq!(rfc3339(1_796_119_200, 123), "2026-12-01T10:00:00.123Z");
        assert_eq!(rfc3339(951_782_400, 5), "2000-02-29T00:00:00.005Z");
    }

    #[test]
    fn answer_lines_write_null_grades_and_omit_unused_fields() {
        let mut e = Event::new(EventKind::Answer, rfc3339(0, 0), "ada", "s1");
        e.lesson = Some("diffuse".into());
        e.question = Some("q".into());
        e.mode = Some(Mode::Poll);
        e.answer = Some(AnswerValue::Labels(vec!["B".into()]));
        e.correct = Grade::Null;
        e.credit = Grade::Null;
        let line = e.to_line();
        assert!(
            line.contains("\"correct\":null") && line.contains("\"credit\":null"),
            "{line}"
        );
        assert!(!line.contains("\"step\""), "{line}");
        assert_eq!(Event::from_line(&line), Ok(e));
        let start = Event::new(EventKind::SessionStart, rfc3339(0, 0), "ada", "s1").to_line();
        assert!(!start.contains("correct"), "{start}");
        assert!(Event::from_line("{\"v\":2}").is_err());
    }
}

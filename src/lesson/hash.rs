//! The lesson's content hash, with its answers left out, so a student's
//! exam copy and the instructor's full copy hash alike.

use super::schema::{Answer, Lesson, Step};
use sha2::{Digest, Sha256};

/// The lesson without its answers: every key emptied, every explanation
/// (which gives answers away) emptied, numeric values and their
/// explanations cleared. What an exam copy contains.
#[must_use]
pub fn without_answers(lesson: &Lesson) -> Lesson {
    let mut l = lesson.clone();
    for step in &mut l.steps {
        if let Step::Question(q) = step {
            match &mut q.answer {
                Answer::Choices { choices, key, .. } => {
                    key.clear();
                    for c in choices {
                        c.explanation.clear();
                    }
                }
                Answer::Numeric {
                    value, explanation, ..
                } => {
                    *value = 0.0;
                    explanation.clear();
                }
                Answer::Generated(_) => {}
            }
        }
    }
    l
}

/// SHA-256 (lowercase hex) of the compact RON of [`without_answers`].
#[must_use]
pub fn lesson_hash(lesson: &Lesson) -> String {
    let text = ron::ser::to_string(&without_answers(lesson)).unwrap_or_default();
    let digest = Sha256::digest(text.as_bytes());
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

//! Reading a lesson file: RON syntax and types, with every error located at
//! `file:line:column` and, for a misspelt name, a "did you mean".

use super::schema::{Figure, Lesson, Step};
use crate::render::Scene;
use crate::shade::Light;
use std::fmt;

/// A problem in a lesson file or course, located as precisely as it can be.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LessonError {
    /// The file (as given), or the lesson id for a course-level problem.
    pub file: String,
    /// 1-based line and column, when the problem has a place in the text.
    pub line: Option<usize>,
    pub column: Option<usize>,
    /// The lesson id and step index, for a problem found after parsing.
    pub lesson: Option<String>,
    pub step: Option<usize>,
    /// What is wrong and what was expected.
    pub message: String,
}

impl fmt::Display for LessonError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let (Some(l), Some(c)) = (self.line, self.column) {
            write!(f, ":{l}:{c}")?;
        }
        write!(f, ": ")?;
        match (&self.lesson, self.step) {
            (Some(id), Some(s)) => write!(f, "lesson '{id}', step {s}: ")?,
            (Some(id), None) => write!(f, "lesson '{id}': ")?,
            _ => {}
        }
        f.write_str(&self.message)
    }
}

impl std::error::Error for LessonError {}

/// The RON options lessons are read with: `Some` may be left out, and a
/// newtype variant's parentheses may be written once (`Question(id: …)`).
fn options() -> ron::Options {
    ron::Options::default().with_default_extension(
        ron::extensions::Extensions::IMPLICIT_SOME
            | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES,
    )
}

/// Parses one lesson from `source`; `file` names it in errors. Never
/// panics. Light directions are normalised (a zero one is an error later,
/// from [`super::check`]).
pub fn parse(source: &str, file: &str) -> Result<Lesson, LessonError> {
    let mut lesson: Lesson = options().from_str(source).map_err(|e| {
        let mut message = describe(&e.code);
        if doubled_parenthesis(source, e.span.start.line, e.span.start.col) {
            message.push_str(
                "; a variant holding one value takes its fields directly: write `Scene(model: …)`, not `Scene((model: …))`",
            );
        }
        LessonError {
            file: file.to_string(),
            line: Some(e.span.start.line),
            column: Some(e.span.start.col),
            lesson: None,
            step: None,
            message,
        }
    })?;
    normalise(&mut lesson);
    Ok(lesson)
}

/// Whether the error at 1-based (line, col) sits on a doubled `((`, a
/// newtype variant written with the parentheses the extension makes
/// unnecessary.
fn doubled_parenthesis(source: &str, line: usize, col: usize) -> bool {
    let Some(text) = source.lines().nth(line.saturating_sub(1)) else {
        return false;
    };
    let chars: Vec<char> = text.chars().collect();
    let here = col.saturating_sub(1);
    (here.saturating_sub(2)..=here)
        .any(|k| chars.get(k) == Some(&'(') && k > 0 && chars.get(k - 1) == Some(&'('))
}

/// The parser's message, with a suggestion for a near-miss name.
fn describe(code: &ron::Error) -> String {
    match code {
        ron::Error::NoSuchStructField {
            expected, found, ..
        } => suggest(&code.to_string(), found, expected),
        ron::Error::NoSuchEnumVariant {
            expected, found, ..
        } => suggest(&code.to_string(), found, expected),
        other => other.to_string(),
    }
}

fn suggest(message: &str, found: &str, expected: &[&str]) -> String {
    match closest(found, expected) {
        Some(best) => format!("{message}; did you mean `{best}`?"),
        None => message.to_string(),
    }
}

/// The expected name nearest to `found`, if it is near enough to be a slip:
/// at most a third of its letters edited (and at least one allowed).
fn closest<'a>(found: &str, expected: &[&'a str]) -> Option<&'a str> {
    let limit = (found.chars().count() / 3).max(1);
    expected
        .iter()
        .map(|&e| (edit_distance(&found.to_lowercase(), &e.to_lowercase()), e))
        .filter(|&(d, _)| d <= limit)
        .min_by_key(|&(d, _)| d)
        .map(|(_, e)| e)
}

/// Edit distance over characters with adjacent transpositions counted as
/// one edit (optimal string alignment), so `titel` is one slip from `title`.
fn edit_distance(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    let (n, m) = (a.len(), b.len());
    let mut d = vec![vec![0usize; m + 1]; n + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, cell) in d[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=n {
        for j in 1..=m {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut best = (d[i - 1][j] + 1)
                .min(d[i][j - 1] + 1)
                .min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                best = best.min(d[i - 2][j - 2] + 1);
            }
            d[i][j] = best;
        }
    }
    d[n][m]
}

/// Normalises every light direction in the lesson's scenes (instructors
/// write (1, 1, 1), the renderer wants unit vectors). Zero directions stay
/// zero, for the checker to report.
fn normalise(lesson: &mut Lesson) {
    fn scene(s: &mut Scene) {
        for l in &mut s.lights {
            match l {
                Light::Directional { direction, .. } | Light::Spot { direction, .. } => {
                    *direction = direction.try_normalize().unwrap_or(*direction);
                }
                Light::Point { .. } => {}
            }
        }
    }
    fn figure(f: &mut Figure) {
        match f {
            Figure::Scene(s) => scene(s),
            Figure::Diagram { scene: Some(s), .. } => scene(s),
            Figure::Diagram { scene: None, .. } => {}
        }
    }
    for step in &mut lesson.steps {
        match step {
            Step::Scene { scene: s, .. } => scene(s),
            Step::Diagram { scene: Some(s), .. } => scene(s),
            Step::Compare { panels, .. } => panels.iter_mut().for_each(|p| figure(&mut p.figure)),
            Step::Question(q) => {
                if let Some(f) = &mut q.figure {
                    figure(f);
                }
                match &mut q.answer {
                    super::Answer::Choices { choices, .. } => choices
                        .iter_mut()
                        .filter_map(|c| c.figure.as_mut())
                        .for_each(figure),
                    super::Answer::Generated(super::Generator::CoefficientsV1 {
                        scene: s, ..
                    }) => scene(s),
                    super::Answer::Numeric { .. } => {}
                }
            }
            Step::Text { .. } | Step::Code { .. } | Step::Diagram { scene: None, .. } => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distances() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("same", "same"), 0);
        assert_eq!(
            edit_distance("titel", "title"),
            1,
            "a transposition is one slip"
        );
        assert_eq!(closest("titel", &["title", "summary"]), Some("title"));
        assert_eq!(closest("zzz", &["title", "summary"]), None);
    }

    #[test]
    fn unknown_field_is_located_with_a_suggestion() {
        let src = "(\n  format_version: 1,\n  id: \"x\",\n  titel: \"T\",\n)";
        let e = parse(src, "x.ron").expect_err("misspelt field");
        assert_eq!((e.line, e.column), (Some(4), Some(3)), "{e}");
        assert!(e.to_string().starts_with("x.ron:4:3: "), "{e}");
        assert!(e.message.contains("did you mean `title`?"), "{e}");
    }

    #[test]
    fn implicit_some_and_unwrapped_newtypes_read() {
        let src = r#"(
            format_version: 1, id: "x", title: "T", summary: "S",
            steps: [
                Text(title: "Hello", paragraphs: ["a"]),
                Question(id: "q", prompt: "p", answer: Choices(
                    choices: [(text: "a", explanation: "e"), (text: "b", explanation: "e")],
                    key: ['A'])),
                Scene(scene: (lights: [Directional(direction: (0.0, 0.0, 2.0), color: (1.0, 1.0, 1.0))])),
            ],
        )"#;
        let l = parse(src, "x.ron").expect("reads");
        assert_eq!(l.steps.len(), 3);
        let Step::Scene { scene, .. } = &l.steps[2] else {
            panic!("a scene step")
        };
        assert_eq!(
            scene.lights[0],
            Light::Directional {
                direction: glam::Vec3::Z,
                color: glam::Vec3::ONE
            },
            "normalised"
        );
    }
}

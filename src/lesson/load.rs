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
/// from `super::check`).
pub fn parse(source: &str, file: &str) -> Result<Lesson, LessonError> {
    let mut lesson: Lesson = options().from_str(source).map_err(|e| {
        let (line, col) = (e.span.start.line, e.span.start.col);
        let (line, col, message) = locate_value_error(source, line, col, &e.code)
            .unwrap_or_else(|| {
                let (line, col) = match e.code {
                    ron::Error::Message(_) => start_of_value(source, line, col),
                    _ => (line, col),
                };
                (line, col, describe(&e.code))
            });
        let mut message = message;
        if let Some(name) = doubled_parenthesis(source, line, col) {
            message.push_str(&format!(
                "; a variant holding one value takes its fields directly: write `{name}(field: …)`, not `{name}((field: …))`"
            ));
        }
        LessonError {
            file: file.to_string(),
            line: Some(line),
            column: Some(col),
            lesson: None,
            step: None,
            message,
        }
    })?;
    normalise(&mut lesson);
    Ok(lesson)
}

/// The character offset of 1-based (line, col) in `source`.
fn offset(source: &str, line: usize, col: usize) -> Option<usize> {
    let mut chars = 0;
    for (k, text) in source.split('\n').enumerate() {
        if k + 1 == line {
            return Some(chars + col.saturating_sub(1).min(text.chars().count()));
        }
        chars += text.chars().count() + 1;
    }
    None
}

/// 1-based (line, col) of character offset `at`.
fn position(source: &str, at: usize) -> (usize, usize) {
    let (mut line, mut col) = (1, 1);
    for c in source.chars().take(at) {
        if c == '\n' {
            line += 1;
            col = 1;
        } else {
            col += 1;
        }
    }
    (line, col)
}

/// A value refused by its range check (a `Message` error): the RON parser's
/// span ends the value, which for a triple `(r, g, b)` is its closing
/// parenthesis; point at the opening one instead, so the column is where the
/// value starts. Scalars are already located at their first character.
fn start_of_value(source: &str, line: usize, col: usize) -> (usize, usize) {
    let chars: Vec<char> = source.chars().collect();
    let Some(end) = offset(source, line, col) else {
        return (line, col);
    };
    if chars.get(end) != Some(&')') {
        return (line, col);
    }
    let mut depth = 0usize;
    for k in (0..=end).rev() {
        match chars[k] {
            ')' => depth += 1,
            '(' => {
                depth -= 1;
                if depth == 0 {
                    return position(source, k);
                }
            }
            _ => {}
        }
    }
    (line, col)
}

/// For an error about a value (a wrong type, a decimal where an integer
/// belongs): the value's own position and a message naming the field and
/// what was found, e.g. `format_version: expected an integer, found the
/// string "1"`.
fn locate_value_error(
    source: &str,
    line: usize,
    col: usize,
    code: &ron::Error,
) -> Option<(usize, usize, String)> {
    let chars: Vec<char> = source.chars().collect();
    let mut at = offset(source, line, col)?;
    // The value starts at the first non-blank character from the error.
    while chars.get(at).is_some_and(|c| c.is_whitespace()) {
        at += 1;
    }
    let decimal_after_integer = matches!(code, ron::Error::ExpectedComma)
        && chars.get(at) == Some(&'.')
        && chars.get(at + 1).is_some_and(char::is_ascii_digit);
    let expected = match code {
        ron::Error::ExpectedInteger => "an integer",
        ron::Error::ExpectedFloat => "a number",
        ron::Error::ExpectedString | ron::Error::ExpectedStringEnd => "a string in double quotes",
        ron::Error::ExpectedBoolean => "true or false",
        ron::Error::ExpectedChar => "a character in single quotes, such as 'B'",
        ron::Error::ExpectedArray => "a list in [ ]",
        ron::Error::ExpectedOption => "a value or None",
        ron::Error::ExpectedStructLike => "fields in ( )",
        _ if decimal_after_integer => "an integer",
        _ => return None,
    };
    if decimal_after_integer {
        while at > 0 && chars[at - 1].is_ascii_digit() {
            at -= 1;
        }
    }
    // The field: the identifier before the `:` before the value.
    let mut k = at;
    while k > 0 && chars[k - 1].is_whitespace() {
        k -= 1;
    }
    let field = if k > 0 && chars[k - 1] == ':' {
        let end = k - 1;
        let mut b = end;
        while b > 0 && chars[b - 1].is_whitespace() {
            b -= 1;
        }
        let stop = b;
        while b > 0 && (chars[b - 1].is_alphanumeric() || chars[b - 1] == '_') {
            b -= 1;
        }
        Some(chars[b..stop].iter().collect::<String>())
    } else {
        None
    };
    let found: String = chars[at..]
        .iter()
        .take_while(|c| !matches!(c, ',' | ')' | ']' | '\n'))
        .take(40)
        .collect::<String>()
        .trim()
        .to_string();
    let what = if found.starts_with('"') {
        format!("the string {found}")
    } else if decimal_after_integer || found.contains('.') {
        format!("the decimal {found}")
    } else if found.is_empty() {
        "nothing".to_string()
    } else {
        format!("`{found}`")
    };
    let (l, c) = position(source, at);
    let message = match field {
        Some(f) if !f.is_empty() => format!("{f}: expected {expected}, found {what}"),
        _ => format!("expected {expected}, found {what}"),
    };
    Some((l, c, message))
}

/// The variant name when the error at 1-based (line, col) sits on a doubled
/// `((` (possibly across lines and blanks): a newtype variant written with
/// the parentheses the extension makes unnecessary.
fn doubled_parenthesis(source: &str, line: usize, col: usize) -> Option<String> {
    let chars: Vec<char> = source.chars().collect();
    let at = offset(source, line, col)?;
    // Back from the error to the inner `(`, then to the outer one.
    let mut k = at.min(chars.len());
    let back_to_paren = |mut k: usize| {
        while k > 0 && chars[k - 1].is_whitespace() {
            k -= 1;
        }
        (k > 0 && chars[k - 1] == '(').then(|| k - 1)
    };
    if chars.get(k) == Some(&'(') {
        k += 1;
    }
    let inner = back_to_paren(k)?;
    let outer = back_to_paren(inner)?;
    let mut b = outer;
    while b > 0 && (chars[b - 1].is_alphanumeric() || chars[b - 1] == '_') {
        b -= 1;
    }
    let name: String = chars[b..outer].iter().collect();
    (!name.is_empty()).then_some(name)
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
                // Already unit (as in a file the lab wrote back) stays
                // bit for bit, so reading a copy does not change its hash.
                Light::Directional { direction, .. } | Light::Spot { direction, .. }
                    if (direction.length() - 1.0).abs() > 1e-6 =>
                {
                    // Where the plain normalisation under- or overflows
                    // ((1e-40, 0, 0), (3e38, 3e38, 0)), divided by the
                    // largest component first. Only there: the plain one
                    // keeps every other lesson's numbers, and so its hash.
                    let big = direction.abs().max_element();
                    *direction = direction
                        .try_normalize()
                        .or_else(|| (*direction / big).try_normalize())
                        .unwrap_or(*direction);
                }
                Light::Directional { .. } | Light::Spot { .. } => {}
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

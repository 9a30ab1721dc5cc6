//! GLSL ES tokens for the `Code` steps' syntax colouring: a small
//! hand-written tokenizer for the lecture's shaders, not a parser.
//!
//! Invariant: the tokens of a line, concatenated, are that line exactly, and
//! the lines joined with `'\n'` are the source; no input panics. A block
//! comment that spans lines is a `Comment` token on each of its lines. A `#`
//! that starts a line begins a preprocessor directive running to the end of
//! the line (or to a comment); elsewhere `#word` is one directive token, so
//! the JavaScript-wrapped listings (`'#ifdef GL_ES\n' +`) colour too.

/// What a token is, for colouring.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TokenKind {
    /// Control flow and literals: `if`, `else`, `for`, `return`, `discard`,
    /// `struct`, `true`, `false`, …
    Keyword,
    /// `void`, `float`, `vec3`, `mat4`, `sampler2D`, …
    Type,
    /// Storage and precision: `attribute`, `uniform`, `varying`, `in`,
    /// `out`, `const`, `precision`, `mediump`, …
    Qualifier,
    /// Built-in functions (`normalize`, `dot`, `reflect`, `max`, `pow`,
    /// `texture2D`, …) and every `gl_*` variable.
    Builtin,
    /// `1`, `0.5`, `1.0e-3`, `.5`, `2u`, `0xFF`.
    Number,
    /// `// …` to the end of the line, or (a line's part of) `/* … */`.
    Comment,
    /// `#version`, `#ifdef GL_ES`, `#define …`.
    Preprocessor,
    /// Any other name.
    Ident,
    /// Operators, brackets and anything else.
    Punct,
    /// Spaces and tabs (and a `\r` before the newline).
    Space,
}

/// The source's tokens, one list per line (split at `'\n'`, which belongs
/// to no token).
#[must_use]
pub fn highlight(source: &str) -> Vec<Vec<(TokenKind, &str)>> {
    let mut in_block = false;
    source
        .split('\n')
        .map(|line| tokenize_line(line, &mut in_block))
        .collect()
}

const KEYWORDS: &[&str] = &[
    "if", "else", "for", "while", "do", "break", "continue", "return", "discard", "switch", "case",
    "default", "struct", "true", "false",
];

const TYPES: &[&str] = &[
    "void",
    "bool",
    "int",
    "uint",
    "float",
    "double",
    "vec2",
    "vec3",
    "vec4",
    "bvec2",
    "bvec3",
    "bvec4",
    "ivec2",
    "ivec3",
    "ivec4",
    "uvec2",
    "uvec3",
    "uvec4",
    "mat2",
    "mat3",
    "mat4",
    "mat2x2",
    "mat2x3",
    "mat2x4",
    "mat3x2",
    "mat3x3",
    "mat3x4",
    "mat4x2",
    "mat4x3",
    "mat4x4",
    "sampler2D",
    "sampler3D",
    "samplerCube",
    "sampler2DShadow",
    "samplerCubeShadow",
    "sampler2DArray",
    "isampler2D",
    "usampler2D",
];

const QUALIFIERS: &[&str] = &[
    "attribute",
    "uniform",
    "varying",
    "const",
    "in",
    "out",
    "inout",
    "precision",
    "highp",
    "mediump",
    "lowp",
    "invariant",
    "flat",
    "smooth",
    "centroid",
    "layout",
];

const BUILTINS: &[&str] = &[
    // Angles and trigonometry.
    "radians",
    "degrees",
    "sin",
    "cos",
    "tan",
    "asin",
    "acos",
    "atan",
    // Exponentials.
    "pow",
    "exp",
    "log",
    "exp2",
    "log2",
    "sqrt",
    "inversesqrt",
    // Common.
    "abs",
    "sign",
    "floor",
    "ceil",
    "fract",
    "mod",
    "min",
    "max",
    "clamp",
    "mix",
    "step",
    "smoothstep",
    // Geometry: the lecture's vectors.
    "length",
    "distance",
    "dot",
    "cross",
    "normalize",
    "faceforward",
    "reflect",
    "refract",
    // Matrices and vectors.
    "matrixCompMult",
    "transpose",
    "inverse",
    "lessThan",
    "lessThanEqual",
    "greaterThan",
    "greaterThanEqual",
    "equal",
    "notEqual",
    "any",
    "all",
    "not",
    // Textures.
    "texture",
    "texture2D",
    "texture2DProj",
    "texture2DLod",
    "textureCube",
    "textureCubeLod",
    "textureLod",
    // Derivatives.
    "dFdx",
    "dFdy",
    "fwidth",
];

/// Multi-character operators, longest first.
const OPERATORS: &[&str] = &[
    "<<=", ">>=", "++", "--", "<<", ">>", "<=", ">=", "==", "!=", "&&", "||", "^^", "+=", "-=",
    "*=", "/=", "%=", "&=", "|=", "^=",
];

fn classify(word: &str) -> TokenKind {
    if word.starts_with("gl_") || BUILTINS.contains(&word) {
        TokenKind::Builtin
    } else if KEYWORDS.contains(&word) {
        TokenKind::Keyword
    } else if TYPES.contains(&word) {
        TokenKind::Type
    } else if QUALIFIERS.contains(&word) {
        TokenKind::Qualifier
    } else {
        TokenKind::Ident
    }
}

fn is_ident_start(c: u8) -> bool {
    c.is_ascii_alphabetic() || c == b'_'
}

fn is_ident(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

/// Bytes of `s` from `i` while `f` holds (ASCII only: a multi-byte
/// character never matches, so every cut is on a character boundary).
fn run(s: &[u8], mut i: usize, f: impl Fn(u8) -> bool) -> usize {
    while i < s.len() && f(s[i]) {
        i += 1;
    }
    i
}

/// The end of a number starting at `i` (a digit, or `.` before a digit).
fn number_end(s: &[u8], i: usize) -> usize {
    let digit = |c: u8| c.is_ascii_digit();
    if s[i] == b'0' && matches!(s.get(i + 1), Some(b'x' | b'X')) {
        let j = run(s, i + 2, |c| c.is_ascii_hexdigit());
        if j > i + 2 {
            return run(s, j, |c| matches!(c, b'u' | b'U'));
        }
    }
    let mut j = run(s, i, digit);
    if s.get(j) == Some(&b'.') {
        j = run(s, j + 1, digit);
    }
    if matches!(s.get(j), Some(b'e' | b'E')) {
        let k = j + 1 + usize::from(matches!(s.get(j + 1), Some(b'+' | b'-')));
        if s.get(k).is_some_and(|&c| digit(c)) {
            j = run(s, k, digit);
        }
    }
    if matches!(s.get(j), Some(b'f' | b'F' | b'u' | b'U')) {
        j += 1;
    }
    j
}

/// One line's tokens; `in_block` carries an open `/* … */` across lines.
fn tokenize_line<'a>(line: &'a str, in_block: &mut bool) -> Vec<(TokenKind, &'a str)> {
    let s = line.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    // A directive is the whole line after a leading '#'.
    let mut directive_line = false;
    while i < s.len() {
        let start = i;
        let kind = if *in_block {
            match line[i..].find("*/") {
                Some(k) => {
                    i += k + 2;
                    *in_block = false;
                }
                None => i = s.len(),
            }
            TokenKind::Comment
        } else if line[i..].starts_with("//") {
            i = s.len();
            TokenKind::Comment
        } else if line[i..].starts_with("/*") {
            *in_block = true;
            match line[i + 2..].find("*/") {
                Some(k) => {
                    i += 2 + k + 2;
                    *in_block = false;
                }
                None => i = s.len(),
            }
            TokenKind::Comment
        } else if directive_line {
            // To the end of the line or the next comment.
            let rest = &line[i..];
            let end = [rest.find("//"), rest.find("/*")]
                .into_iter()
                .flatten()
                .min()
                .unwrap_or(rest.len());
            i += end;
            TokenKind::Preprocessor
        } else {
            let c = s[i];
            if c == b'#' {
                if out.iter().all(|&(k, _)| k == TokenKind::Space) {
                    directive_line = true;
                    continue;
                }
                i = run(s, i + 1, is_ident);
                TokenKind::Preprocessor
            } else if c == b' ' || c == b'\t' || c == b'\r' {
                i = run(s, i, |c| c == b' ' || c == b'\t' || c == b'\r');
                TokenKind::Space
            } else if is_ident_start(c) {
                i = run(s, i, is_ident);
                classify(&line[start..i])
            } else if c.is_ascii_digit()
                || (c == b'.' && s.get(i + 1).is_some_and(u8::is_ascii_digit))
            {
                i = number_end(s, i);
                TokenKind::Number
            } else if let Some(op) = OPERATORS.iter().find(|op| line[i..].starts_with(**op)) {
                i += op.len();
                TokenKind::Punct
            } else {
                // One character, however many bytes.
                i += line[i..].chars().next().map_or(1, char::len_utf8);
                TokenKind::Punct
            }
        };
        out.push((kind, &line[start..i]));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::TokenKind::*;
    use super::*;
    use proptest::prelude::*;

    /// The line's tokens without the spaces.
    fn solid(line: &str) -> Vec<(TokenKind, &str)> {
        let mut b = false;
        tokenize_line(line, &mut b)
            .into_iter()
            .filter(|t| t.0 != Space)
            .collect()
    }

    #[test]
    fn a_uniform_with_its_comment() {
        assert_eq!(
            highlight("uniform float Ka;   // Ambient reflection coefficient")[0],
            vec![
                (Qualifier, "uniform"),
                (Space, " "),
                (Type, "float"),
                (Space, " "),
                (Ident, "Ka"),
                (Punct, ";"),
                (Space, "   "),
                (Comment, "// Ambient reflection coefficient"),
            ]
        );
    }

    #[test]
    fn the_lectures_fragment_shader_lines() {
        assert_eq!(
            solid("precision mediump float;"),
            vec![
                (Qualifier, "precision"),
                (Qualifier, "mediump"),
                (Type, "float"),
                (Punct, ";")
            ]
        );
        assert_eq!(
            solid("  vec3 N = normalize(normalInterp);"),
            vec![
                (Type, "vec3"),
                (Ident, "N"),
                (Punct, "="),
                (Builtin, "normalize"),
                (Punct, "("),
                (Ident, "normalInterp"),
                (Punct, ")"),
                (Punct, ";"),
            ]
        );
        assert_eq!(
            solid("  float lambertian = max(dot(N, L), 0.0);"),
            vec![
                (Type, "float"),
                (Ident, "lambertian"),
                (Punct, "="),
                (Builtin, "max"),
                (Punct, "("),
                (Builtin, "dot"),
                (Punct, "("),
                (Ident, "N"),
                (Punct, ","),
                (Ident, "L"),
                (Punct, ")"),
                (Punct, ","),
                (Number, "0.0"),
                (Punct, ")"),
                (Punct, ";"),
            ]
        );
        let reflect = solid("    vec3 R = reflect(-L, N);      // Reflected light vector");
        assert_eq!(reflect[3], (Builtin, "reflect"));
        assert_eq!(reflect[5], (Punct, "-"));
        assert_eq!(
            reflect.last(),
            Some(&(Comment, "// Reflected light vector"))
        );
        assert_eq!(
            solid("  if(lambertian > 0.0) {")[..2],
            [(Keyword, "if"), (Punct, "(")]
        );
        assert_eq!(
            solid("    specular = pow(specAngle, shininessVal);")[2],
            (Builtin, "pow")
        );
        assert_eq!(
            solid("  gl_FragColor = vec4(Ka * ambientColor +")[..3],
            [(Builtin, "gl_FragColor"), (Punct, "="), (Type, "vec4")]
        );
        assert_eq!(
            solid("  if(mode == 2) gl_FragColor = vec4(Ka * ambientColor, 1.0);")[3],
            (Punct, "==")
        );
        assert_eq!(
            solid("attribute vec3 position;")[0],
            (Qualifier, "attribute")
        );
        assert_eq!(solid("varying vec3 vertPos;")[0], (Qualifier, "varying"));
        assert_eq!(
            solid("uniform mat4 projection, modelview, normalMat;")[1],
            (Type, "mat4")
        );
        assert_eq!(
            solid("  vec4 c = texture2D(u_Sampler, v_TexCoord);")[3],
            (Builtin, "texture2D")
        );
    }

    #[test]
    fn numbers() {
        for n in [
            "0", "1.0", ".5", "1.", "1e-3", "2.5E+2", "3f", "7u", "0xFFu", "0x1A",
        ] {
            assert_eq!(solid(n), vec![(Number, n)], "{n}");
        }
        // A sign is an operator; a swizzle's dot is punctuation.
        assert_eq!(solid("-1.0"), vec![(Punct, "-"), (Number, "1.0")]);
        assert_eq!(
            solid("v.rgb"),
            vec![(Ident, "v"), (Punct, "."), (Ident, "rgb")]
        );
        assert_eq!(
            solid("1e"),
            vec![(Number, "1"), (Ident, "e")],
            "no exponent without digits"
        );
    }

    #[test]
    fn preprocessor_lines_and_inline_directives() {
        assert_eq!(
            highlight("#ifdef GL_ES")[0],
            vec![(Preprocessor, "#ifdef GL_ES")]
        );
        assert_eq!(
            highlight("  #define PI 3.14 // pi")[0],
            vec![
                (Space, "  "),
                (Preprocessor, "#define PI 3.14 "),
                (Comment, "// pi")
            ]
        );
        // The JavaScript-wrapped listing of lesson 10.
        assert_eq!(
            solid("  '#ifdef GL_ES\\n' +"),
            vec![
                (Punct, "'"),
                (Preprocessor, "#ifdef"),
                (Ident, "GL_ES"),
                (Punct, "\\"),
                (Ident, "n"),
                (Punct, "'"),
                (Punct, "+"),
            ]
        );
    }

    #[test]
    fn block_comments_span_lines() {
        let lines = highlight("float a; /* one\ntwo\nthree */ float b;\n/**/x");
        assert_eq!(lines.len(), 4);
        assert_eq!(lines[0].last(), Some(&(Comment, "/* one")));
        assert_eq!(lines[1], vec![(Comment, "two")]);
        assert_eq!(lines[2][0], (Comment, "three */"));
        assert_eq!(lines[2][2], (Type, "float"));
        assert_eq!(lines[3], vec![(Comment, "/**/"), (Ident, "x")]);
        // An unclosed comment runs to the end.
        let open = highlight("/* a\nb");
        assert_eq!(open[1], vec![(Comment, "b")]);
    }

    #[test]
    fn every_lesson_listing_round_trips() {
        let course = crate::lesson::load_embedded().expect("the embedded course loads");
        let mut listings = 0;
        for lesson in &course.lessons {
            for step in &lesson.steps {
                if let crate::lesson::Step::Code { source, .. } = step {
                    listings += 1;
                    let back: Vec<String> = highlight(source)
                        .iter()
                        .map(|l| l.iter().map(|t| t.1).collect())
                        .collect();
                    assert_eq!(back.join("\n"), *source);
                }
            }
        }
        assert!(listings >= 4, "{listings} Code steps");
    }

    proptest! {
        /// Concatenating a line's tokens gives the line back, for any input.
        #[test]
        fn tokens_are_the_source(s in any::<String>()) {
            let lines = highlight(&s);
            let want: Vec<&str> = s.split('\n').collect();
            prop_assert_eq!(lines.len(), want.len());
            for (tokens, line) in lines.iter().zip(want) {
                let back: String = tokens.iter().map(|t| t.1).collect();
                prop_assert_eq!(back, line);
                prop_assert!(tokens.iter().all(|t| !t.1.is_empty()));
            }
        }

        /// The same over shader-like text, where the interesting cases are.
        #[test]
        fn tokens_are_the_source_for_shader_text(
            s in "[a-z_0-9 .#/*\\n+\\-=<>()'xeEfu;]{0,80}"
        ) {
            let lines = highlight(&s);
            let back: Vec<String> = lines
                .iter()
                .map(|l| l.iter().map(|t| t.1).collect())
                .collect();
            prop_assert_eq!(back.join("\n"), s);
        }
    }
}

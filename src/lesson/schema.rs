//! The lesson format, version 1: what an instructor writes in a RON file.
//!
//! Every type here is read with unknown fields refused, so a misspelt field
//! is an error with its line and column, never silently ignored. The field
//! by field reference with a worked example is `docs/LESSONS.md`.

use crate::render::Scene;
use crate::render::slides::{DiagramKind, DiagramRequest};
use serde::{Deserialize, Serialize};

/// The format version this build reads.
pub const FORMAT_VERSION: u32 = 1;

/// Choice labels, in order: a question has at most six choices.
pub const LABELS: [char; 6] = ['A', 'B', 'C', 'D', 'E', 'F'];

/// One lesson: a titled sequence of steps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lesson {
    /// The format version the file was written for; must be 1.
    pub format_version: u32,
    /// A stable id: lowercase letters, digits and '-', unique in the course.
    /// Logs and `--lesson` refer to it; never change it once students used it.
    pub id: String,
    /// Shown in the lesson list.
    pub title: String,
    /// One or two sentences: what the student will learn.
    pub summary: String,
    /// The steps, shown in order; `--step N` counts from 0.
    pub steps: Vec<Step>,
    /// After a wrong answer: let the student try again (`Retry`, the
    /// default) or show the right answer (`Reveal`). Answers after a reveal
    /// are logged but earn nothing.
    #[serde(default)]
    pub on_wrong: OnWrong,
}

/// What a lesson does after a wrong answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum OnWrong {
    /// The student may answer again; every attempt is logged and the last
    /// one counts (the first is kept apart).
    #[default]
    Retry,
    /// The right answer is shown at once; later answers earn nothing.
    Reveal,
}

/// One step of a lesson. (Scene-carrying variants are large; a lesson is
/// loaded once, so boxing them would buy nothing.)
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Step {
    /// Prose: paragraphs with `*emphasis*` and Unicode math (θ, ·, ², …).
    Text {
        /// An optional heading.
        #[serde(default)]
        title: Option<String>,
        paragraphs: Vec<String>,
    },
    /// A live scene the student can change.
    Scene {
        #[serde(default)]
        title: Option<String>,
        /// Shown under the image.
        #[serde(default)]
        caption: String,
        /// Any scene the toolbox renders (see [`Scene`]).
        scene: Scene,
        /// The parameters the student may change, with their ranges.
        #[serde(default)]
        params: Vec<Param>,
        /// Parameters whose values the front end must not display (a
        /// question may depend on them).
        #[serde(default)]
        hidden: Vec<ParamKind>,
        /// Drawn over the image.
        #[serde(default)]
        overlays: Vec<Overlay>,
        /// Switches offered beside the sliders (terms, model, shading).
        /// (Not written when empty, so lessons without it keep their hash.)
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        controls: Vec<Control>,
        /// A diagram drawn beside the picture from the live scene: `Gonio`
        /// (the lobe of the current material and light), `Lobes` (cos^n
        /// for the current shininess) or `Insolation` (the current day).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        beside: Option<DiagramKind>,
    },
    /// One of the lecture's diagrams.
    Diagram {
        #[serde(default)]
        title: Option<String>,
        #[serde(default)]
        caption: String,
        diagram: DiagramRequest,
        /// The scene whose model a `Gonio` diagram draws (default: the lab
        /// sphere's Blinn-Phong).
        #[serde(default)]
        scene: Option<Scene>,
    },
    /// Two to six scenes side by side, labelled A–F.
    Compare {
        #[serde(default)]
        title: Option<String>,
        #[serde(default)]
        caption: String,
        panels: Vec<Panel>,
    },
    /// A listing from the lecture with the lines that matter marked.
    Code {
        #[serde(default)]
        title: Option<String>,
        /// `glsl`, `javascript`, …: how a front end colours it.
        language: String,
        source: String,
        /// 1-based line numbers to highlight.
        #[serde(default)]
        marked: Vec<usize>,
        /// Shown under the listing.
        #[serde(default)]
        caption: String,
    },
    /// A question, graded at once (or a poll).
    Question(Question),
}

/// A panel of a `Compare` step or a rendered choice.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Panel {
    #[serde(default)]
    pub caption: String,
    pub figure: Figure,
}

/// An image: a scene or a diagram.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Figure {
    Scene(Scene),
    Diagram {
        diagram: DiagramRequest,
        #[serde(default)]
        scene: Option<Scene>,
    },
}

/// A parameter a student may change, with its range and step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Param {
    pub param: ParamKind,
    pub min: f32,
    pub max: f32,
    /// The slider's step (and the keyboard's small step), > 0.
    pub step: f32,
}

/// The scene parameters a lesson can expose. Each maps onto one number of
/// the [`Scene`]; lights are the scene's first light.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ParamKind {
    Ka,
    Kd,
    Ks,
    Shininess,
    /// The first light's azimuth and elevation in degrees (directional
    /// lights; for point and spot lights their position's, about the origin).
    LightAz,
    LightEl,
    ViewAz,
    ViewEl,
    /// The first spot light's half-angle θ and falloff exponent.
    SpotAngle,
    SpotExponent,
    BumpStrength,
    /// The ellipsoid's scale along y.
    ScaleY,
    /// The Earth's day of the year.
    Day,
    /// BRDF parameters: Oren-Nayar σ, GGX α, Ward αx and αy. (`Kd`, `Ks`
    /// and `Shininess` set the material's, which the lecture's models use;
    /// a BRDF with its own kd, ks or n does not read them.)
    Sigma,
    Alpha,
    AlphaX,
    AlphaY,
}

impl ParamKind {
    /// How the front ends name the parameter beside its control, and the
    /// unit after its value: `("light azimuth", "°")`.
    #[must_use]
    pub fn label(self) -> (&'static str, &'static str) {
        match self {
            ParamKind::Ka => ("ka", ""),
            ParamKind::Kd => ("kd", ""),
            ParamKind::Ks => ("ks", ""),
            ParamKind::Shininess => ("shininess n", ""),
            ParamKind::LightAz => ("light azimuth", "°"),
            ParamKind::LightEl => ("light elevation", "°"),
            ParamKind::ViewAz => ("view azimuth", "°"),
            ParamKind::ViewEl => ("view elevation", "°"),
            ParamKind::SpotAngle => ("spot angle θ", "°"),
            ParamKind::SpotExponent => ("spot exponent", ""),
            ParamKind::BumpStrength => ("bump strength", ""),
            ParamKind::ScaleY => ("scale y", ""),
            ParamKind::Day => ("day of the year", ""),
            ParamKind::Sigma => ("σ", ""),
            ParamKind::Alpha => ("α", ""),
            ParamKind::AlphaX => ("αx", ""),
            ParamKind::AlphaY => ("αy", ""),
        }
    }

    /// The name used in logs and by the front ends.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            ParamKind::Ka => "ka",
            ParamKind::Kd => "kd",
            ParamKind::Ks => "ks",
            ParamKind::Shininess => "shininess",
            ParamKind::LightAz => "light_az",
            ParamKind::LightEl => "light_el",
            ParamKind::ViewAz => "view_az",
            ParamKind::ViewEl => "view_el",
            ParamKind::SpotAngle => "spot_angle",
            ParamKind::SpotExponent => "spot_exponent",
            ParamKind::BumpStrength => "bump_strength",
            ParamKind::ScaleY => "scale_y",
            ParamKind::Day => "day",
            ParamKind::Sigma => "sigma",
            ParamKind::Alpha => "alpha",
            ParamKind::AlphaX => "alpha_x",
            ParamKind::AlphaY => "alpha_y",
        }
    }
}

/// A switch a scene step offers beside its sliders.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Control {
    /// The ambient, diffuse and specular terms, each on or off.
    Terms,
    /// The lecture's model: Lambert, Phong or Blinn-Phong (not with a BRDF).
    Model,
    /// A mesh's shading: flat, Gouraud or Phong (only on a mesh).
    Shading,
}

impl Control {
    /// The RON spelling.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Control::Terms => "Terms",
            Control::Model => "Model",
            Control::Shading => "Shading",
        }
    }
}

/// Something drawn over a scene's image.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Overlay {
    /// N, L, V, R and H as arrows at the surface point seen at image point
    /// (x, y) (the lab view's coordinates, each in [−1.1, 1.1]).
    Vectors { x: f32, y: f32 },
}

/// A question.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Question {
    /// A stable id, unique within the lesson (logs refer to it).
    pub id: String,
    /// The question as the student reads it.
    pub prompt: String,
    /// An image shown with the prompt.
    #[serde(default)]
    pub figure: Option<Figure>,
    pub answer: Answer,
    /// Offered before answering, on request.
    #[serde(default)]
    pub hint: Option<String>,
    /// `false` for a poll (the Participation Survey, a confidence check):
    /// it counts for participation only; every choice is accepted.
    #[serde(default = "yes")]
    pub graded: bool,
}

fn yes() -> bool {
    true
}

/// What answers a question.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Answer {
    /// Multiple choice: two to six choices, labelled A–F in the order
    /// written, and the key, the labels of the right ones.
    Choices {
        choices: Vec<Choice>,
        /// The right choices' labels, e.g. `['B']`. Exactly one unless
        /// `multiple`; empty only in a poll.
        key: Vec<char>,
        /// More than one choice may be right (and may be picked).
        #[serde(default)]
        multiple: bool,
        /// For `multiple`: net-correct partial credit in [0, 1] instead of
        /// all-or-nothing.
        #[serde(default)]
        partial_credit: bool,
    },
    /// A number, right within a tolerance.
    Numeric {
        value: f64,
        tolerance: Tolerance,
        /// Shown after the number, e.g. "W/m²".
        #[serde(default)]
        unit: String,
        /// Shown after answering.
        explanation: String,
    },
    /// A parameterised question: the instance is drawn from a seed.
    Generated(Generator),
}

/// How close a numeric answer must be.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Tolerance {
    /// |answer − value| ≤ this.
    Absolute(f64),
    /// |answer − value| ≤ this·|value|.
    Relative(f64),
}

/// A choice of a multiple-choice question: text, a figure, or both.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Choice {
    /// The choice's text (for a figure choice, its caption; may be empty).
    #[serde(default)]
    pub text: String,
    /// A rendered scene or diagram as the choice.
    #[serde(default)]
    pub figure: Option<Figure>,
    /// Why this choice is right or wrong, shown after answering.
    pub explanation: String,
}

/// A named, versioned generator of question instances.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Generator {
    /// `coefficients-v1`, the lecture's "What are the coefficients for this
    /// rendering?": the image is `scene` with (ka, kd, ks) drawn from the
    /// sets; the other choices are triples from the same sets whose
    /// renderings each differ from the right one by at least
    /// `min_difference` of the peak (RMS; default 0.05).
    CoefficientsV1 {
        scene: Scene,
        ka: Vec<f32>,
        kd: Vec<f32>,
        ks: Vec<f32>,
        /// How many choices, 2 to 6.
        choices: usize,
        #[serde(default = "five_percent")]
        min_difference: f64,
    },
}

fn five_percent() -> f64 {
    0.05
}

impl Step {
    /// The kind's name, as `shadelab lessons --json` prints it.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Step::Text { .. } => "text",
            Step::Scene { .. } => "scene",
            Step::Diagram { .. } => "diagram",
            Step::Compare { .. } => "compare",
            Step::Code { .. } => "code",
            Step::Question(_) => "question",
        }
    }

    /// The question, on a question step.
    #[must_use]
    pub fn question(&self) -> Option<&Question> {
        match self {
            Step::Question(q) => Some(q),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A lesson written out as RON reads back the same.
    #[test]
    fn ron_round_trip() {
        let scene = Scene {
            brdf: Some(crate::shade::brdf::Brdf::OrenNayar {
                albedo: 0.8,
                sigma: 0.3,
            }),
            ..Scene::default()
        };
        let q = Step::Question(Question {
            id: "q".into(),
            prompt: "p".into(),
            figure: Some(Figure::Scene(Scene::default())),
            answer: Answer::Choices {
                choices: vec![Choice {
                    text: "a".into(),
                    figure: None,
                    explanation: "e".into(),
                }],
                key: vec!['A'],
                multiple: false,
                partial_credit: false,
            },
            hint: None,
            graded: true,
        });
        let l = Lesson {
            format_version: 1,
            id: "x".into(),
            title: "t".into(),
            summary: "s".into(),
            on_wrong: OnWrong::Retry,
            steps: vec![
                Step::Scene {
                    title: None,
                    caption: String::new(),
                    scene,
                    params: vec![Param {
                        param: ParamKind::Ka,
                        min: 0.0,
                        max: 1.0,
                        step: 0.01,
                    }],
                    hidden: vec![],
                    overlays: vec![],
                    controls: vec![Control::Terms],
                    beside: Some(DiagramKind::Lobes),
                },
                q,
            ],
        };
        let s =
            ron::ser::to_string_pretty(&l, ron::ser::PrettyConfig::default()).expect("serialises");
        let back: Lesson = ron::from_str(&s).expect("reads back");
        assert_eq!(back, l);
    }
}

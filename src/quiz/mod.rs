//! Questions as a student meets them: the instance a seed draws, and the
//! grading of an answer. Pure: no front end, no log.
//!
//! A parameterised question's instance depends only on its seed, and the
//! seed only on (student, lesson id, question id) through SHA-256, so the
//! same student gets the same instance on every machine and every version.
//! The instance generator is a named, versioned algorithm ([`GENERATOR`]);
//! changing it means a new name, never new behaviour under the old one.

use crate::lesson::{Answer, Choice, Figure, Generator, LABELS, Question, Tolerance};
use crate::render::{Film, PixelMode, RenderSettings, Scene, render};
use sha2::{Digest, Sha256};

/// The seed hash and pseudo-random generator, by name and version.
pub const GENERATOR: &str = "sha256+splitmix64-v1";

/// The instance seed: the first eight bytes (big-endian) of
/// SHA-256("shadelab-seed-v1\0" student "\0" lesson "\0" question).
#[must_use]
pub fn seed(student: &str, lesson: &str, question: &str) -> u64 {
    let mut h = Sha256::new();
    for part in ["shadelab-seed-v1", student, lesson, question] {
        h.update(part.as_bytes());
        h.update([0u8]);
    }
    let d = h.finalize();
    u64::from_be_bytes([d[0], d[1], d[2], d[3], d[4], d[5], d[6], d[7]])
}

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny generator with a fixed,
/// published sequence, unlike `StdRng`, whose algorithm may change.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    #[must_use]
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform index in 0..n (n ≥ 1), by rejection so there is no bias.
    pub fn below(&mut self, n: usize) -> usize {
        let n = n.max(1) as u64;
        let zone = u64::MAX - u64::MAX % n;
        loop {
            let x = self.next_u64();
            if x < zone {
                return (x % n) as usize;
            }
        }
    }

    /// Fisher–Yates.
    pub fn shuffle<T>(&mut self, items: &mut [T]) {
        for i in (1..items.len()).rev() {
            items.swap(i, self.below(i + 1));
        }
    }
}

/// A question as one student sees it: its figure, its choices in the
/// lesson's order (labelled A–F), and the key.
#[derive(Debug, Clone, PartialEq)]
pub struct Instance {
    /// The seed this instance was drawn from (0 for a fixed question).
    pub seed: u64,
    pub figure: Option<Figure>,
    pub choices: Vec<Choice>,
    /// Indices of the right choices.
    pub key: Vec<usize>,
    /// A numeric question's answer and tolerance.
    pub numeric: Option<(f64, Tolerance)>,
    pub multiple: bool,
    pub partial_credit: bool,
    /// For a generated question: the parameters it was drawn with, by name.
    pub params: Vec<(&'static str, f64)>,
}

/// What a student answered.
#[derive(Debug, Clone, PartialEq)]
pub enum Response {
    /// The indices of the chosen choices.
    Choices(Vec<usize>),
    Number(f64),
}

/// The result of grading: `None` for ungraded (poll) questions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grade {
    pub correct: Option<bool>,
    /// In [0, 1].
    pub credit: Option<f64>,
}

/// Why an instance could not be drawn.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum QuizError {
    #[error("{0}")]
    Generator(String),
    #[error("answer does not fit the question: {0}")]
    Response(String),
}

/// The instance of `question` for `student` in lesson `lesson_id`.
pub fn instance(
    question: &Question,
    student: &str,
    lesson_id: &str,
) -> Result<Instance, QuizError> {
    let fixed = |figure, choices: &[Choice], key: Vec<usize>, multiple, partial| Instance {
        seed: 0,
        figure,
        choices: choices.to_vec(),
        key,
        numeric: None,
        multiple,
        partial_credit: partial,
        params: Vec::new(),
    };
    match &question.answer {
        Answer::Choices {
            choices,
            key,
            multiple,
            partial_credit,
        } => {
            let key = key
                .iter()
                .filter_map(|c| LABELS.iter().position(|l| l == c))
                .collect();
            Ok(fixed(
                question.figure.clone(),
                choices,
                key,
                *multiple,
                *partial_credit,
            ))
        }
        Answer::Numeric {
            value, tolerance, ..
        } => Ok(Instance {
            numeric: Some((*value, *tolerance)),
            ..fixed(question.figure.clone(), &[], Vec::new(), false, false)
        }),
        Answer::Generated(g) => {
            let s = seed(student, lesson_id, &question.id);
            generate(g, s)
        }
    }
}

/// The side of the low-resolution renders the generator compares.
const PROBE: usize = 48;

fn probe(scene: &Scene) -> Film {
    render(
        scene,
        &RenderSettings::new(PROBE, PROBE).with_pixel(PixelMode::Centre),
    )
}

/// The brightest channel of any pixel.
fn peak(film: &Film) -> f64 {
    f64::from(
        film.pixels()
            .iter()
            .flatten()
            .fold(0.0f32, |m, &c| m.max(c)),
    )
}

/// Every distinct (ka, kd, ks) of the sets, in the sets' order.
fn triples(ka: &[f32], kd: &[f32], ks: &[f32]) -> Vec<(f32, f32, f32)> {
    let mut out = Vec::new();
    for &a in ka {
        for &d in kd {
            for &s in ks {
                if !out.contains(&(a, d, s)) {
                    out.push((a, d, s));
                }
            }
        }
    }
    out
}

/// RMS difference of two films relative to `peak`.
fn relative_rms(a: &Film, b: &Film, peak: f64) -> f64 {
    a.rms_diff(b) / peak.max(1e-12)
}

fn with_coefficients(base: &Scene, (ka, kd, ks): (f32, f32, f32)) -> Scene {
    let mut s = base.clone();
    s.material.ka = ka;
    s.material.kd = kd;
    s.material.ks = ks;
    s
}

fn triple_text((ka, kd, ks): (f32, f32, f32)) -> String {
    format!("ka = {ka}, kd = {kd}, ks = {ks}")
}

/// Draws an instance of a generator from `seed`.
pub fn generate(g: &Generator, seed: u64) -> Result<Instance, QuizError> {
    let Generator::CoefficientsV1 {
        scene,
        ka,
        kd,
        ks,
        choices,
        min_difference,
    } = g;
    let mut rng = SplitMix64::new(seed);
    let pick = |rng: &mut SplitMix64, v: &[f32]| v.get(rng.below(v.len())).copied();
    let err = |m: &str| QuizError::Generator(format!("coefficients-v1: {m}"));
    let right = match (pick(&mut rng, ka), pick(&mut rng, kd), pick(&mut rng, ks)) {
        (Some(a), Some(d), Some(s)) => (a, d, s),
        _ => return Err(err("each of ka, kd and ks needs at least one value")),
    };
    let right_film = probe(&with_coefficients(scene, right));
    let peak = peak(&right_film);
    if peak <= 0.0 {
        return Err(err(
            "the right rendering is black; no difference can be measured",
        ));
    }
    // Every other triple of the sets, in an order the seed decides; keep the
    // first that differ enough.
    let mut others: Vec<(f32, f32, f32)> = triples(ka, kd, ks)
        .into_iter()
        .filter(|&t| t != right)
        .collect();
    rng.shuffle(&mut others);
    let wanted = choices.saturating_sub(1);
    let mut wrong = Vec::new();
    for t in others {
        if wrong.len() == wanted {
            break;
        }
        let film = probe(&with_coefficients(scene, t));
        if relative_rms(&film, &right_film, peak) >= *min_difference {
            wrong.push(t);
        }
    }
    if wrong.len() < wanted {
        return Err(err(&format!(
            "only {} triples of the sets differ from ({}) by {} of the peak; {} are needed",
            wrong.len(),
            triple_text(right),
            min_difference,
            wanted
        )));
    }
    let at = rng.below(wanted + 1);
    let mut all = wrong;
    all.insert(at, right);
    let explain = |t: (f32, f32, f32)| {
        if t == right {
            return "Right: these are the coefficients the image was rendered with.".to_string();
        }
        let mut parts = Vec::new();
        for (name, mine, truth, effect) in [
            ("ka", t.0, right.0, "the unlit side's ambient floor"),
            ("kd", t.1, right.1, "the matte shading that follows N·L"),
            ("ks", t.2, right.2, "the highlight"),
        ] {
            if mine != truth {
                let way = if mine > truth { "brighter" } else { "dimmer" };
                parts.push(format!(
                    "{name} = {mine} would make {effect} {way} (it is {truth})"
                ));
            }
        }
        format!("Wrong: {}.", parts.join("; "))
    };
    let choices = all
        .iter()
        .map(|&t| Choice {
            text: triple_text(t),
            figure: None,
            explanation: explain(t),
        })
        .collect();
    Ok(Instance {
        seed,
        figure: Some(Figure::Scene(with_coefficients(scene, right))),
        choices,
        key: vec![at],
        numeric: None,
        multiple: false,
        partial_credit: false,
        params: vec![
            ("ka", f64::from(right.0)),
            ("kd", f64::from(right.1)),
            ("ks", f64::from(right.2)),
        ],
    })
}

/// Whether every instance `g` can draw has a unique right answer: for each
/// triple of the sets, enough others render at least `min_difference` of
/// its peak away. The message names a triple that fails.
pub fn check_generator(g: &Generator) -> Result<(), String> {
    let Generator::CoefficientsV1 {
        scene,
        ka,
        kd,
        ks,
        choices,
        min_difference,
    } = g;
    let triples = triples(ka, kd, ks);
    let films: Vec<Film> = triples
        .iter()
        .map(|&t| probe(&with_coefficients(scene, t)))
        .collect();
    for (i, f) in films.iter().enumerate() {
        let peak = peak(f);
        if peak <= 0.0 {
            return Err(format!(
                "coefficients-v1: ({}) renders black; no instance can be told apart",
                triple_text(triples[i])
            ));
        }
        let distinct = films
            .iter()
            .enumerate()
            .filter(|&(j, g)| j != i && relative_rms(g, f, peak) >= *min_difference)
            .count();
        if distinct + 1 < *choices {
            return Err(format!(
                "coefficients-v1 cannot produce a unique right answer: for ({}) only {distinct} other triples of the sets differ by {min_difference} of the peak (RMS), {} are needed",
                triple_text(triples[i]),
                choices - 1
            ));
        }
    }
    Ok(())
}

/// The keys that pick among `n` choices, as a hint names them: "1–3 or
/// a–c" (capitals if `upper`), "1 or a" for one choice. A question has two
/// to six.
#[must_use]
pub fn choice_keys(n: usize, upper: bool) -> String {
    let n = n.clamp(1, LABELS.len());
    let letter = |k: usize| {
        let c = LABELS[k];
        if upper { c } else { c.to_ascii_lowercase() }
    };
    if n == 1 {
        format!("1 or {}", letter(0))
    } else {
        format!("1–{n} or {}–{}", letter(0), letter(n - 1))
    }
}

/// Grades `response` to `instance` of `question`.
///
/// Single choice: right when exactly the key's choice is picked. Multiple:
/// all-or-nothing, or with partial credit (right picks − wrong picks) / key
/// size, floored at 0. Numeric: within the tolerance. Polls: ungraded.
pub fn grade(
    question: &Question,
    instance: &Instance,
    response: &Response,
) -> Result<Grade, QuizError> {
    let bad = |m: String| Err(QuizError::Response(m));
    let g = match (response, instance.numeric) {
        (Response::Number(x), Some((value, tol))) => {
            if !x.is_finite() {
                return bad(format!("{x} is not a finite number"));
            }
            let limit = match tol {
                Tolerance::Absolute(t) => t,
                Tolerance::Relative(t) => t * value.abs(),
            };
            // A hair of slack for decimal answers at the boundary: in f64
            // |0.49 − 0.5| is 0.010000000000000009.
            let ok = (x - value).abs() <= limit + 1e-9 * limit.max(value.abs());
            Grade {
                correct: Some(ok),
                credit: Some(if ok { 1.0 } else { 0.0 }),
            }
        }
        (Response::Choices(picked), None) => {
            let n = instance.choices.len();
            if let Some(&i) = picked.iter().find(|&&i| i >= n) {
                return bad(format!("choice {i} of {n}"));
            }
            let mut picked = picked.clone();
            picked.sort_unstable();
            picked.dedup();
            if !instance.multiple && picked.len() != 1 {
                return bad(format!("one choice expected, got {}", picked.len()));
            }
            let mut key = instance.key.clone();
            key.sort_unstable();
            let right = picked == key;
            let credit = if instance.multiple && instance.partial_credit && !key.is_empty() {
                let hits = picked.iter().filter(|i| key.contains(i)).count() as f64;
                let misses = picked.len() as f64 - hits;
                ((hits - misses) / key.len() as f64).max(0.0)
            } else if right {
                1.0
            } else {
                0.0
            };
            Grade {
                correct: Some(right),
                credit: Some(credit),
            }
        }
        (Response::Number(_), None) => return bad("a number for a choice question".to_string()),
        (Response::Choices(_), Some(_)) => {
            return bad("choices for a numeric question".to_string());
        }
    };
    if question.graded {
        Ok(g)
    } else {
        Ok(Grade {
            correct: None,
            credit: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The seed is SHA-256 of the documented string: pinned, so no version
    /// can change a student's instance unnoticed.
    #[test]
    fn seed_is_pinned() {
        let mut h = Sha256::new();
        h.update(b"shadelab-seed-v1\0ada\0phong-model\0coefficients\0");
        let d = h.finalize();
        let want = u64::from_be_bytes([d[0], d[1], d[2], d[3], d[4], d[5], d[6], d[7]]);
        assert_eq!(seed("ada", "phong-model", "coefficients"), want);
        assert_ne!(
            seed("ada", "phong-model", "coefficients"),
            seed("bob", "phong-model", "coefficients")
        );
    }

    /// SplitMix64's published first outputs for seed 0.
    #[test]
    fn splitmix64_matches_its_reference_sequence() {
        let mut r = SplitMix64::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(r.next_u64(), 0x06C4_5D18_8009_454F);
    }

    fn coefficient_question() -> Question {
        Question {
            id: "coefficients".into(),
            prompt: "What are the coefficients for this rendering?".into(),
            figure: None,
            answer: Answer::Generated(Generator::CoefficientsV1 {
                scene: Scene::default(),
                ka: vec![0.0, 0.1, 0.3],
                kd: vec![0.2, 0.5, 0.8],
                ks: vec![0.0, 0.3, 0.6],
                choices: 5,
                min_difference: 0.05,
            }),
            hint: None,
            graded: true,
        }
    }

    /// Exactly one choice is right, every wrong one renders at least 5 % of
    /// the peak (RMS) away from it, and the same student always gets the
    /// same instance.
    #[test]
    fn coefficient_instances_have_one_right_and_distinct_wrong_choices() {
        let q = coefficient_question();
        for student in ["ada", "bob", "cy", "dee"] {
            let a = instance(&q, student, "phong-model").expect("draws");
            let b = instance(&q, student, "phong-model").expect("draws");
            assert_eq!(a, b, "stable for {student}");
            assert_eq!((a.choices.len(), a.key.len()), (5, 1));
            let Some(Figure::Scene(shown)) = &a.figure else {
                panic!("a scene figure")
            };
            let right = probe(shown);
            let peak = f64::from(
                right
                    .pixels()
                    .iter()
                    .flatten()
                    .fold(0.0f32, |m, &c| m.max(c)),
            );
            for (i, c) in a.choices.iter().enumerate() {
                let nums: Vec<f32> = c
                    .text
                    .split(", ")
                    .filter_map(|p| p.split(" = ").nth(1)?.parse().ok())
                    .collect();
                let film = probe(&with_coefficients(
                    &Scene::default(),
                    (nums[0], nums[1], nums[2]),
                ));
                let d = relative_rms(&film, &right, peak);
                if i == a.key[0] {
                    assert!(d < 1e-9);
                } else {
                    assert!(d >= 0.05, "{student}: choice {i} differs by {d}");
                }
            }
            let ok = grade(&q, &a, &Response::Choices(vec![a.key[0]])).expect("grades");
            assert_eq!(ok.correct, Some(true));
            let wrong = (a.key[0] + 1) % 5;
            assert_eq!(
                grade(&q, &a, &Response::Choices(vec![wrong]))
                    .expect("grades")
                    .correct,
                Some(false)
            );
        }
    }

    #[test]
    fn impossible_sets_are_refused() {
        let mut q = coefficient_question();
        if let Answer::Generated(Generator::CoefficientsV1 { ka, kd, ks, .. }) = &mut q.answer {
            *ka = vec![0.1];
            *kd = vec![0.5, 0.51];
            *ks = vec![0.3];
        }
        assert!(instance(&q, "ada", "x").is_err());
    }

    #[test]
    fn partial_credit_is_net_correct_floored_at_zero() {
        let q = Question {
            id: "m".into(),
            prompt: "p".into(),
            figure: None,
            answer: Answer::Choices {
                choices: (0..4)
                    .map(|i| Choice {
                        text: i.to_string(),
                        figure: None,
                        explanation: String::new(),
                    })
                    .collect(),
                key: vec!['A', 'C'],
                multiple: true,
                partial_credit: true,
            },
            hint: None,
            graded: true,
        };
        let inst = instance(&q, "s", "l").expect("fixed");
        let credit = |p: Vec<usize>| {
            grade(&q, &inst, &Response::Choices(p))
                .expect("grades")
                .credit
        };
        assert_eq!(credit(vec![0, 2]), Some(1.0));
        assert_eq!(credit(vec![0]), Some(0.5));
        assert_eq!(credit(vec![0, 1]), Some(0.0));
        assert_eq!(credit(vec![1, 3]), Some(0.0));
        assert!(grade(&q, &inst, &Response::Choices(vec![7])).is_err());
    }

    #[test]
    fn choice_keys_name_only_the_question_s_choices() {
        assert_eq!(choice_keys(3, false), "1–3 or a–c");
        assert_eq!(choice_keys(6, true), "1–6 or A–F");
        assert_eq!(choice_keys(2, true), "1–2 or A–B");
        assert_eq!(choice_keys(1, false), "1 or a");
        // Out of range: clamped to what the labels can name.
        assert_eq!(choice_keys(9, false), "1–6 or a–f");
    }
}

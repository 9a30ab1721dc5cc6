//! Rendering a lesson's figures: every image of a step, for `check`, for
//! slides (`shadelab render --lesson`) and for the front ends.

use super::schema::{Answer, Figure, LABELS, Lesson, Step};
use crate::quiz;
use crate::render::{Film, RenderSettings, Renderer, Scene, slides};

/// Renders `figure` at `settings`' size: a scene through the renderer, a
/// diagram through tiny-skia (its sRGB pixels decoded to linear).
pub fn render_figure(
    figure: &Figure,
    settings: &RenderSettings,
    renderer: &mut Renderer,
) -> Result<Film, String> {
    match figure {
        Figure::Scene(scene) => {
            let mut film = Film::new(settings.width, settings.height);
            let _ = renderer.render_into(scene, settings, &mut film);
            Ok(film)
        }
        Figure::Diagram { diagram, scene } => {
            let base = Scene::default();
            let (w, h) = (
                u32::try_from(settings.width).map_err(|e| e.to_string())?,
                u32::try_from(settings.height).map_err(|e| e.to_string())?,
            );
            let pixmap = slides::draw(diagram, scene.as_ref().unwrap_or(&base), w, h)?;
            Ok(Film::from_pixmap(&pixmap))
        }
    }
}

/// The diagram a scene step draws beside its picture, from the scene as
/// the student has set it: `Gonio`, the lobe of its material with the first
/// light at the angle it makes with the surface point facing the viewer
/// (clamped below 90°); `Lobes`, cos^n for its shininess; `Insolation`, its
/// day. Other kinds are drawn with their defaults.
#[must_use]
pub fn beside_figure(kind: slides::DiagramKind, scene: &Scene) -> Figure {
    use slides::DiagramKind;
    let mut diagram = slides::DiagramRequest {
        kind,
        ..slides::DiagramRequest::default()
    };
    match kind {
        DiagramKind::Gonio => {
            let facing = scene.camera.frame(1.0).back;
            if let Some(l) = scene
                .lights
                .first()
                .and_then(|l| l.sample(facing.as_vec3()))
            {
                let cos = facing.dot(l.wi.as_dvec3()).clamp(-1.0, 1.0);
                diagram.theta_i_deg = cos.acos().to_degrees().min(89.5);
            }
        }
        DiagramKind::Lobes => diagram.exponents = vec![f64::from(scene.material.shininess)],
        DiagramKind::Insolation => {
            if let Some(d) = scene.object.earth_day {
                diagram.days = vec![d];
            }
        }
        _ => {}
    }
    Figure::Diagram {
        diagram,
        scene: Some(scene.clone()),
    }
}

/// A choice's figure with any diagram title left out unless the lesson
/// gives one: a gonio diagram's default title names its model, which would
/// give the answer away.
#[must_use]
pub fn untitled(f: &Figure) -> Figure {
    let mut f = f.clone();
    if let Figure::Diagram { diagram, .. } = &mut f
        && diagram.title.is_none()
    {
        diagram.title = Some(String::new());
    }
    f
}

/// The figures of step `index`: its image(s) in order (a compare step's
/// panels; a question's own figure first, then its choices' figures), each
/// with its label (`None` for the step's or question's own figure).
pub fn step_figures(
    lesson: &Lesson,
    index: usize,
    student: &str,
) -> Result<Vec<(Option<char>, Figure)>, String> {
    let step = lesson.steps.get(index).ok_or_else(|| {
        format!(
            "lesson '{}' has steps 0 to {}, not {index}",
            lesson.id,
            lesson.steps.len().saturating_sub(1)
        )
    })?;
    Ok(match step {
        Step::Text { .. } | Step::Code { .. } => Vec::new(),
        Step::Scene { scene, .. } => vec![(None, Figure::Scene(scene.clone()))],
        Step::Diagram { diagram, scene, .. } => vec![(
            None,
            Figure::Diagram {
                diagram: diagram.clone(),
                scene: scene.clone(),
            },
        )],
        Step::Compare { panels, .. } => panels
            .iter()
            .zip(LABELS)
            .map(|(p, l)| (Some(l), p.figure.clone()))
            .collect(),
        Step::Question(q) => {
            let inst = quiz::instance(q, student, &lesson.id).map_err(|e| e.to_string())?;
            let mut v: Vec<(Option<char>, Figure)> =
                inst.figure.iter().map(|f| (None, f.clone())).collect();
            if matches!(q.answer, Answer::Choices { .. }) {
                for (c, l) in inst.choices.iter().zip(LABELS) {
                    if let Some(f) = &c.figure {
                        v.push((Some(l), untitled(f)));
                    }
                }
            }
            v
        }
    })
}

/// Renders every figure of every step (and draws every question's instance
/// for `student`) once: what `shadelab check` runs. Returns the number of
/// images; the error names the step.
pub fn render_all(lesson: &Lesson, student: &str, side: usize) -> Result<usize, String> {
    let mut renderer = Renderer::new();
    let settings = RenderSettings::new(side, side);
    let mut count = 0;
    for i in 0..lesson.steps.len() {
        let figures = step_figures(lesson, i, student).map_err(|e| format!("step {i}: {e}"))?;
        for (label, f) in figures {
            let film = render_figure(&f, &settings, &mut renderer)
                .map_err(|e| format!("step {i}: {e}"))?;
            if film.pixels().iter().flatten().any(|c| !c.is_finite()) {
                let l = label.map(|c| format!(" {c}")).unwrap_or_default();
                return Err(format!("step {i}{l}: the image has non-finite pixels"));
            }
            count += 1;
        }
    }
    Ok(count)
}

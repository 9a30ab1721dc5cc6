//! Overlays drawn over a scene's image: the lecture's vectors N, L, V, R and
//! H at a surface point, for slides (`shadelab render --lesson`).

use super::inspect::{Inspection, inspect};
use super::{Film, Scene, diagram};
use glam::{DVec3, Vec3};
use tiny_skia::{Color, LineCap, Paint, PathBuilder, Stroke, Transform};

/// The vectors at the surface point seen at image point (x, y) of `scene`
/// (the view's coordinates, each in [−extent, extent]): the point and the
/// unit N, L (the first light's), V, R = 2(N·L)N − L and H = (L+V)/|L+V|,
/// as the pixel inspector ([`inspect`]) finds them. `None` where no surface
/// is seen or the scene has no light.
#[must_use]
pub fn vectors_at(scene: &Scene, x: f64, y: f64) -> Option<(DVec3, [(char, Vec3); 5])> {
    let ins = inspect(scene, x, y)?;
    let vectors = first_light_arrows(&ins)?.map(|a| (a.label, a.dir));
    Some((ins.point, vectors))
}

/// N, L, V, R and H of the first light, in that order.
fn first_light_arrows(ins: &Inspection) -> Option<[super::inspect::Arrow; 5]> {
    let get = |c: char| ins.arrow(c, 0).copied();
    ins.lights.first()?;
    Some([get('N')?, get('L')?, get('V')?, get('R')?, get('H')?])
}

/// Draws the vectors at image point (x, y) as labelled arrows over `film`
/// (rendered from `scene` at its size). Nothing is drawn where no surface
/// is seen.
pub fn draw_vectors(film: &mut Film, scene: &Scene, x: f64, y: f64) -> Result<(), String> {
    let Some(ins) = inspect(scene, x, y) else {
        return Ok(());
    };
    let Some(arrows) = first_light_arrows(&ins) else {
        return Ok(());
    };
    let (w, h) = (film.width(), film.height());
    let extent = ins.extent;
    let to_px = |(vx, vy): (f64, f64)| {
        let px = (vx + extent) / (2.0 * extent) * w as f64;
        let py = (extent - vy) / (2.0 * extent) * h as f64;
        (px as f32, py as f32)
    };
    let mut pixmap = film.to_pixmap().ok_or("an empty image")?;
    let origin = to_px(ins.at);
    let unit = (w.min(h) as f32 / 256.0).max(1.0);
    for (label, tip, rgb) in arrows
        .iter()
        .zip([
            [0.95, 0.95, 0.95],
            [1.0, 0.75, 0.1],
            [0.35, 0.7, 1.0],
            [1.0, 0.35, 0.35],
            [0.4, 0.9, 0.45],
        ])
        .map(|(a, rgb)| (a.label, a.tip, rgb))
    {
        let Some(tip) = tip.map(to_px) else {
            continue;
        };
        let color = Color::from_rgba(rgb[0], rgb[1], rgb[2], 1.0).unwrap_or(Color::WHITE);
        let mut paint = Paint::default();
        paint.set_color(color);
        paint.anti_alias = true;
        let stroke = Stroke {
            width: 1.6 * unit,
            line_cap: LineCap::Round,
            ..Stroke::default()
        };
        let (dx, dy) = (tip.0 - origin.0, tip.1 - origin.1);
        let l = (dx * dx + dy * dy).sqrt();
        let mut pb = PathBuilder::new();
        pb.move_to(origin.0, origin.1);
        pb.line_to(tip.0, tip.1);
        if l > 1.0 {
            // The arrowhead: two strokes back from the tip.
            let (ux, uy) = (dx / l, dy / l);
            let head = 6.0 * unit;
            for s in [-0.5f32, 0.5] {
                let (c, sn) = (s.cos(), s.sin());
                let (bx, by) = (ux * c - uy * sn, ux * sn + uy * c);
                pb.move_to(tip.0, tip.1);
                pb.line_to(tip.0 - head * bx, tip.1 - head * by);
            }
        }
        if let Some(path) = pb.finish() {
            pixmap.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
        }
        let (ux, uy) = if l > 0.0 {
            (dx / l, dy / l)
        } else {
            (0.0, -1.0)
        };
        diagram::draw_text(
            &mut pixmap,
            &label.to_string(),
            tip.0 + 7.0 * unit * ux,
            tip.1 + 7.0 * unit * uy,
            11.0 * unit,
            color,
        )
        .map_err(|e| e.to_string())?;
    }
    *film = Film::from_pixmap(&pixmap);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At the image centre of the lab sphere N = V = +z, and R and H follow
    /// the lecture's formulas for the default light.
    #[test]
    fn vectors_follow_the_formulas() {
        let scene = Scene::default();
        let (p, v) = vectors_at(&scene, 0.0, 0.0).expect("the sphere is seen");
        assert!((p - DVec3::Z).length() < 1e-9);
        let get = |c: char| {
            v.iter()
                .find(|(k, _)| *k == c)
                .map(|(_, d)| *d)
                .expect("vector")
        };
        let (n, l, vv, r, h) = (get('N'), get('L'), get('V'), get('R'), get('H'));
        assert!((n - Vec3::Z).length() < 1e-6 && (vv - Vec3::Z).length() < 1e-6);
        assert!((r - (2.0 * n.dot(l) * n - l)).length() < 1e-6);
        assert!((h - (l + vv).normalize()).length() < 1e-6);
        assert!(vectors_at(&scene, 1.05, 1.05).is_none(), "off the sphere");
        let mut film = super::super::render(&scene, &super::super::RenderSettings::new(64, 64));
        let before = film.clone();
        draw_vectors(&mut film, &scene, 0.3, 0.2).expect("draws");
        assert!(film.max_abs_diff(&before) > 0.1, "arrows are drawn");
    }
}

//! The lecture's cube: the top face of a cube facing the light intercepts a
//! full beam of parallel rays; the same cube rotated by θ (60° in the
//! lecture) intercepts only cos θ of it (½). Light per unit area is
//! proportional to cos θ = L·N: Lambert's cosine law.

use super::text::{HAlign, VAlign};
use super::{
    ACCENTS, Canvas, DiagramError, GRID, INK, LABEL, LIGHT, MUTED, Pt, SMALL, SOLID, TITLE,
    check_range, format_deg, polar,
};
use tiny_skia::Pixmap;

/// How far the second cube is turned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CubeParams {
    /// The rotation of the second cube, degrees in [0, 90): the angle θ
    /// between its top face's normal and the direction of the light.
    pub angle_deg: f64,
}

impl Default for CubeParams {
    fn default() -> Self {
        Self { angle_deg: 60.0 }
    }
}

/// Rays in the beam, spread evenly over the width of one face.
const RAYS: usize = 8;

/// A vertical ray at `x` (relative to the cube's centre) against the square
/// of side `s` rotated by `angle` (radians, clockwise on screen, y down):
/// the first edge it meets from above and where, or `None` for a miss.
/// Edge 0 is the top face.
fn first_hit(x: f64, s: f64, angle: f64) -> Option<(usize, f64)> {
    let corners = square(s, angle);
    let mut best: Option<(usize, f64)> = None;
    for e in 0..4 {
        let (p, q) = (corners[e], corners[(e + 1) % 4]);
        let (lo, hi) = if p.0 < q.0 { (p.0, q.0) } else { (q.0, p.0) };
        if hi - lo < 1e-12 || x < lo || x > hi {
            continue; // a vertical edge is seen edge-on
        }
        let y = p.1 + (x - p.0) / (q.0 - p.0) * (q.1 - p.1);
        if best.is_none_or(|(_, b)| y < b) {
            best = Some((e, y));
        }
    }
    best
}

/// The square's corners relative to its centre, top-left first, clockwise
/// on screen (y down), rotated by `angle` clockwise.
fn square(s: f64, angle: f64) -> [(f64, f64); 4] {
    let h = s / 2.0;
    let (sin, cos) = angle.sin_cos();
    [(-h, -h), (h, -h), (h, h), (-h, h)].map(|(x, y)| (x * cos - y * sin, x * sin + y * cos))
}

/// The x offsets of the beam's rays relative to the top face's centre.
fn ray_offsets(s: f64) -> impl Iterator<Item = f64> {
    (0..RAYS).map(move |k| s * ((k as f64 + 0.5) / RAYS as f64 - 0.5))
}

/// How many of the beam's rays land on the top face of a cube rotated by
/// `angle` radians (the same rule [`cube`] draws and counts by).
#[cfg(test)]
fn intercepted(angle: f64) -> usize {
    let s = 1.0;
    let c = square(s, angle);
    let face_x = (c[0].0 + c[1].0) / 2.0;
    ray_offsets(s)
        .filter(|dx| matches!(first_hit(face_x + dx, s, angle), Some((0, _))))
        .count()
}

/// "cos 60° = ½", exact where the value is a simple fraction.
fn cos_label(angle_deg: f64) -> String {
    let value = angle_deg.to_radians().cos();
    let deg = format_deg(angle_deg);
    if angle_deg.abs() < 1e-9 {
        format!("cos {deg} = 1")
    } else if (angle_deg - 60.0).abs() < 1e-9 {
        format!("cos {deg} = ½")
    } else {
        format!("cos {deg} ≈ {value:.2}")
    }
}

/// Draws the two cubes with their beams.
///
/// # Errors
/// [`DiagramError::Size`] for a bad size; [`DiagramError::Param`] naming
/// `angle_deg` outside [0, 90).
pub fn cube(params: &CubeParams, width: u32, height: u32) -> Result<Pixmap, DiagramError> {
    let mut c = Canvas::new(width, height)?;
    let CubeParams { angle_deg } = *params;
    check_range(
        "angle_deg",
        angle_deg,
        0.0,
        90.0,
        false,
        "a rotation in [0, 90) degrees",
    )?;

    let u = c.u;
    let y_top = 62.0 * u;
    let y_floor = c.h - 66.0 * u;
    let s = f64::from(
        (0.2 * c.w)
            .min((y_floor - y_top - 40.0 * u) / 1.45)
            .max(1.0),
    );
    let cy = f64::from(y_top + 40.0 * u + y_floor) / 2.0;

    c.text(
        "Lambert's cosine law: light per unit area is proportional to cos θ = L·N",
        TITLE,
        INK.c(),
        (c.w / 2.0, 12.0 * u),
        (HAlign::Center, VAlign::Top),
    );

    for (panel, deg) in [(0usize, 0.0), (1, angle_deg)] {
        let angle = deg.to_radians();
        let cx = f64::from(c.w) * (0.25 + 0.5 * panel as f64);
        let at = |(x, y): (f64, f64)| -> Pt { ((cx + x) as f32, (cy + y) as f32) };
        let corners = square(s, angle);
        let face_x = (corners[0].0 + corners[1].0) / 2.0;
        let face_mid = at((face_x, (corners[0].1 + corners[1].1) / 2.0));

        // 1. The cube, its top face picked out.
        let outline: Vec<Pt> = corners.iter().map(|&p| at(p)).collect();
        c.fill(&outline, SOLID.c());
        let mut closed = outline.clone();
        closed.push(outline[0]);
        c.line(&closed, 1.8, INK.c());
        c.line(&[outline[0], outline[1]], 4.5, ACCENTS[1].c());

        // 2. The beam: as wide as a face, centred on the top face.
        let mut hits = 0;
        for dx in ray_offsets(s) {
            let x = face_x + dx;
            let from: Pt = ((cx + x) as f32, y_top);
            match first_hit(x, s, angle) {
                Some((0, y)) => {
                    hits += 1;
                    c.arrow(from, at((x, y)), 1.8, LIGHT.c());
                }
                Some((_, y)) => c.arrow(from, at((x, y)), 1.2, LIGHT.a(0.35)),
                None => c.dashed(&[from, ((cx + x) as f32, y_floor)], 1.0, GRID.c()),
            }
        }

        // 3. The top face's normal, and θ between it and the light.
        let len = 0.42 * s;
        let n_tip = polar(face_mid, len, angle);
        c.arrow(face_mid, n_tip, 2.0, INK.c());
        let n_label = polar(face_mid, len + f64::from(10.0 * u), angle);
        c.text_halo(
            "N",
            LABEL,
            INK.c(),
            n_label,
            (HAlign::Center, VAlign::Middle),
        );
        if angle > 1e-9 {
            let up = polar(face_mid, len, 0.0);
            c.dashed(&[face_mid, up], 1.2, MUTED.c());
            c.line(
                &Canvas::arc_points(face_mid, 0.55 * len, 0.0, angle),
                1.4,
                INK.c(),
            );
            let label_at = polar(face_mid, 0.55 * len + f64::from(9.0 * u), angle / 2.0);
            c.text_halo(
                &format_deg(deg),
                SMALL,
                INK.c(),
                label_at,
                (HAlign::Left, VAlign::Bottom),
            );
        }

        // 4. Captions.
        let (first, second) = if panel == 0 {
            (
                "top face: the full beam".to_string(),
                format!("{hits} of {RAYS} rays"),
            )
        } else {
            (
                format!("rotated {}: {}", format_deg(deg), cos_label(deg)),
                format!("{hits} of {RAYS} rays"),
            )
        };
        let x = cx as f32;
        c.text(
            &first,
            LABEL,
            INK.c(),
            (x, c.h - 32.0 * u),
            (HAlign::Center, VAlign::Bottom),
        );
        c.text(
            &second,
            SMALL,
            MUTED.c(),
            (x, c.h - 12.0 * u),
            (HAlign::Center, VAlign::Bottom),
        );
    }
    c.text(
        "parallel light",
        SMALL,
        MUTED.c(),
        (c.w / 2.0, y_top),
        (HAlign::Center, VAlign::Top),
    );
    Ok(c.finish())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lecture's numbers: facing the light the top face takes all 8
    /// rays; turned 60° it takes 4, cos 60° = ½ of them. In general it takes
    /// the rays within ±cos θ/2 of its centre (for the 8-ray beam, the count
    /// is within one ray of 8·cos θ).
    #[test]
    fn rotated_face_intercepts_cos_theta_of_the_beam() {
        assert_eq!(intercepted(0.0), RAYS);
        assert_eq!(intercepted(60f64.to_radians()), RAYS / 2);
        for deg in [10.0, 30.0, 45.0, 75.0, 89.0] {
            let expect = RAYS as f64 * f64::to_radians(deg).cos();
            let got = intercepted(f64::to_radians(deg)) as f64;
            assert!((got - expect).abs() <= 1.0, "{deg}°: {got} vs {expect}");
        }
    }

    #[test]
    fn labels_name_the_fraction() {
        assert_eq!(cos_label(60.0), "cos 60° = ½");
        assert_eq!(cos_label(0.0), "cos 0° = 1");
        assert_eq!(cos_label(45.0), "cos 45° ≈ 0.71");
    }

    #[test]
    fn bad_angle_is_named() {
        for bad in [90.0, -5.0, f64::INFINITY] {
            let err = cube(&CubeParams { angle_deg: bad }, 100, 100).unwrap_err();
            assert!(err.to_string().starts_with("angle_deg:"), "{err}");
        }
    }
}

//! The vectors of the Phong and Blinn-Phong models at one surface point,
//! in the plane of incidence: N the normal, L toward the light, V toward the
//! viewer, the mirror direction R = 2(N·L)N − L and the halfway vector
//! H = (L + V)/|L + V|, with α, the angle between R and V, marked.

use super::text::{HAlign, VAlign};
use super::{
    ACCENTS, Canvas, DiagramError, INK, LABEL, LIGHT, MUTED, Pt, SMALL, SOLID, format_deg, polar,
};
use glam::DVec2;
use tiny_skia::Pixmap;

/// Where the light and the viewer are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VectorsParams {
    /// The angle of L from N, degrees in (−90, 90), negative to the left.
    pub light_deg: f64,
    /// The angle of V from N, degrees in (−90, 90), negative to the left.
    pub view_deg: f64,
}

impl Default for VectorsParams {
    fn default() -> Self {
        Self {
            light_deg: -45.0,
            view_deg: 22.0,
        }
    }
}

/// The angle of a 2-D unit vector from N = +y toward +x, radians.
fn angle_from_n(v: DVec2) -> f64 {
    v.x.atan2(v.y)
}

/// The angle in [a0, a1] (either order) farthest from every angle in
/// `avoid`: where an arc's label sits clear of the arrows.
fn clear_angle(a0: f64, a1: f64, avoid: &[f64]) -> f64 {
    let mut best = ((a0 + a1) / 2.0, f64::MIN);
    for k in 1..32 {
        let a = a0 + (a1 - a0) * f64::from(k) / 32.0;
        let clearance = avoid
            .iter()
            .map(|&b| (a - b).abs())
            .fold(f64::MAX, f64::min);
        if clearance > best.1 + 1e-9 {
            best = (a, clearance);
        }
    }
    best.0
}

/// Draws N, L, V, R and H over a curved surface patch.
///
/// # Errors
/// [`DiagramError::Size`] for a bad size; [`DiagramError::Param`] naming
/// `light_deg` or `view_deg` outside (−90, 90).
pub fn vectors(params: &VectorsParams, width: u32, height: u32) -> Result<Pixmap, DiagramError> {
    let mut c = Canvas::new(width, height)?;
    let VectorsParams {
        light_deg,
        view_deg,
    } = *params;
    for (name, v) in [("light_deg", light_deg), ("view_deg", view_deg)] {
        if !(v.is_finite() && v > -90.0 && v < 90.0) {
            return Err(DiagramError::param(
                name,
                "an angle in (-90, 90) degrees",
                v,
            ));
        }
    }

    // 1. The vectors, in math coordinates (N = +y).
    let dir = |deg: f64| {
        let a = deg.to_radians();
        DVec2::new(a.sin(), a.cos())
    };
    let n = DVec2::Y;
    let l = dir(light_deg);
    let v = dir(view_deg);
    let r = 2.0 * n.dot(l) * n - l;
    // |L + V| > 0: both have a positive y component.
    let h = (l + v).normalize_or(n);
    let alpha = r.angle_to(v).abs(); // the angle between R and V

    // 2. Layout: the point P low in the middle, vectors of one length above.
    let u = c.u;
    let p: Pt = (c.w / 2.0, c.h * 0.72);
    let len = f64::from((p.1 - 40.0 * u).min(0.42 * c.w)).max(1.0);

    // 3. A convex patch of surface whose top is P: an arc of a circle
    //    tangent to the horizontal there, filled below.
    let rs = 2.6 * len;
    let centre: Pt = (p.0, p.1 + rs as f32);
    let span = (f64::from(0.47 * c.w) / rs).min(1.2).asin();
    let mut patch = Canvas::arc_points(centre, rs, -span, span);
    let edge = patch.clone();
    patch.push((edge[edge.len() - 1].0, c.h));
    patch.push((edge[0].0, c.h));
    c.fill(&patch, SOLID.c());
    c.line(&edge, 2.0, INK.c());
    // The tangent plane at P, for reading angles off.
    let t = (0.55 * len) as f32;
    c.dashed(&[(p.0 - t, p.1), (p.0 + t, p.1)], 1.0, MUTED.c());

    // 4. Angle marks: θ between N and L and between N and R (equal, the law
    //    of reflection), α between R and V.
    let (la, ra, va) = (angle_from_n(l), angle_from_n(r), angle_from_n(v));
    let avoid = [0.0, la, ra, va, angle_from_n(h)];
    let theta_r = 0.2 * len;
    for (a0, a1) in [(la, 0.0), (0.0, ra)] {
        if (a1 - a0).abs() > 1e-6 {
            c.line(&Canvas::arc_points(p, theta_r, a0, a1), 1.2, MUTED.c());
            let at = polar(p, theta_r + f64::from(9.0 * u), clear_angle(a0, a1, &avoid));
            c.text_halo("θ", SMALL, MUTED.c(), at, (HAlign::Center, VAlign::Middle));
        }
    }
    let purple = ACCENTS[3];
    let alpha_r = 0.42 * len;
    if alpha > 1e-6 {
        c.line(&Canvas::arc_points(p, alpha_r, ra, va), 2.0, purple.c());
        let at = polar(
            p,
            alpha_r + f64::from(10.0 * u),
            clear_angle(ra, va, &avoid),
        );
        c.text_halo("α", LABEL, purple.c(), at, (HAlign::Center, VAlign::Middle));
    }

    // 5. The arrows, each labelled beyond its tip in its colour.
    let arrows = [
        ("N", n, INK),
        ("L", l, LIGHT),
        ("V", v, ACCENTS[0]),
        ("R", r, ACCENTS[1]),
        ("H", h, ACCENTS[2]),
    ];
    for (name, vec, colour) in arrows {
        let a = angle_from_n(vec);
        // H is drawn shorter so it does not hide N when they nearly agree.
        let k = if name == "H" { 0.72 } else { 1.0 };
        let tip = polar(p, k * len, a);
        c.arrow(p, tip, 2.4, colour.c());
        let at = polar(p, k * len + f64::from(12.0 * u), a);
        c.text(
            name,
            LABEL,
            colour.c(),
            at,
            (HAlign::Center, VAlign::Middle),
        );
    }
    c.dot(p, 3.2 * u, INK.c());

    // 6. The formulas, and α's value.
    c.text(
        "R = 2(N·L)N − L     H = (L + V) / |L + V|",
        SMALL,
        INK.c(),
        (c.w / 2.0, c.h - 28.0 * u),
        (HAlign::Center, VAlign::Bottom),
    );
    c.text(
        &format!(
            "α = angle between R and V = {}",
            format_deg(alpha.to_degrees().round())
        ),
        SMALL,
        purple.c(),
        (c.w / 2.0, c.h - 10.0 * u),
        (HAlign::Center, VAlign::Bottom),
    );
    Ok(c.finish())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// R mirrors L about N, and H bisects L and V: for L at −45°, V at 22°,
    /// R is at +45° and H at −11.5° (to 1e-12 rad).
    #[test]
    fn r_and_h_follow_the_lecture_formulas() {
        let dir = |deg: f64| DVec2::new(deg.to_radians().sin(), deg.to_radians().cos());
        let (l, v) = (dir(-45.0), dir(22.0));
        let r = 2.0 * DVec2::Y.dot(l) * DVec2::Y - l;
        let h = (l + v).normalize();
        assert!((angle_from_n(r) - 45f64.to_radians()).abs() < 1e-12);
        assert!((angle_from_n(h) - (-11.5f64).to_radians()).abs() < 1e-12);
    }

    #[test]
    fn bad_angles_are_named() {
        for (l, v, name) in [
            (90.0, 0.0, "light_deg"),
            (0.0, -90.0, "view_deg"),
            (f64::NAN, 0.0, "light_deg"),
        ] {
            let err = vectors(
                &VectorsParams {
                    light_deg: l,
                    view_deg: v,
                },
                100,
                100,
            )
            .unwrap_err();
            assert!(err.to_string().starts_with(name), "{err}");
        }
    }
}

//! The goniometric diagram: reflected radiance as a polar plot in the plane
//! of incidence.
//!
//! The surface is the horizontal line, N points up, and the distance of the
//! curve from the lit point in direction ω_o (angle θ_o from N) is the
//! radiance reflected that way, L_o = f(ω_i, ω_o)·E·cos θ_i. A Lambertian
//! surface gives a semicircle (the same radiance everywhere); a glossy one
//! adds a lobe around the mirror direction.

use super::text::{HAlign, Markup, VAlign};
use super::{
    ACCENTS, Canvas, DiagramError, GRID, INK, LABEL, LIGHT, MUTED, Pt, SMALL, TITLE, check_range,
    format_deg, polar,
};
use std::f64::consts::FRAC_PI_2;
use tiny_skia::Pixmap;

/// What a goniometric diagram shows.
pub struct GonioParams<'a> {
    /// The incidence angle θ_i between N and the direction toward the light,
    /// degrees in [0, 90). The light comes from the left.
    pub theta_i_deg: f64,
    /// The reflection model's name, printed as the title (taken literally).
    pub model_name: &'a str,
    /// Reflected radiance toward θ_o (radians in [−π/2, π/2], signed:
    /// negative on the incident side), i.e. f(ω_i, ω_o)·E·cos θ_i. Must be
    /// finite and ≥ 0; the plot is scaled so its largest value fills 85 % of
    /// the half-disk.
    pub radiance: &'a dyn Fn(f64) -> f64,
}

/// How many directions the lobe is sampled at (0.125° apart, fine enough
/// for a cos^200 lobe, whose half-width at half maximum is ~4.8°).
const SAMPLES: usize = 1441;

/// The fraction of the available half-disk the largest radius fills.
const FILL: f64 = 0.85;

/// Where the plot sits: the lit point O, the radius of the half-disk the
/// plot may use, and the radius of the largest value.
#[derive(Debug, Clone, Copy)]
struct Layout {
    origin: Pt,
    r_avail: f64,
    r_max: f64,
}

fn layout(c: &Canvas) -> Layout {
    let (top, bottom, side) = (46.0 * c.u, 34.0 * c.u, 18.0 * c.u);
    let origin = (c.w / 2.0, c.h - bottom);
    let r_avail = f64::from((c.w / 2.0 - side).min(origin.1 - top)).max(1.0);
    Layout {
        origin,
        r_avail,
        r_max: FILL * r_avail,
    }
}

/// Draws the goniometric diagram of `params.radiance` at θ_i.
///
/// # Errors
/// [`DiagramError::Size`] for a bad size; [`DiagramError::Param`] naming
/// `theta_i_deg` outside [0, 90) or `radiance` when a value is negative or
/// not finite.
pub fn gonio(params: &GonioParams<'_>, width: u32, height: u32) -> Result<Pixmap, DiagramError> {
    let mut c = Canvas::new(width, height)?;
    let GonioParams {
        theta_i_deg,
        model_name,
        radiance,
    } = *params;
    check_range(
        "theta_i_deg",
        theta_i_deg,
        0.0,
        90.0,
        false,
        "an incidence angle in [0, 90) degrees",
    )?;
    let theta_i = theta_i_deg.to_radians();

    // 1. Sample the radiance over the upper half-plane, refusing bad values.
    let mut lobe = Vec::with_capacity(SAMPLES);
    for k in 0..SAMPLES {
        let theta = -FRAC_PI_2 + std::f64::consts::PI * k as f64 / (SAMPLES - 1) as f64;
        let value = radiance(theta);
        if !(value.is_finite() && value >= 0.0) {
            return Err(DiagramError::param(
                format!("radiance (at θ_o = {:.2}°)", theta.to_degrees()),
                "a finite value ≥ 0",
                value,
            ));
        }
        lobe.push((theta, value));
    }
    let peak = lobe.iter().map(|&(_, v)| v).fold(0.0, f64::max);

    let Layout {
        origin,
        r_avail,
        r_max,
    } = layout(&c);

    // 2. Grid: quarter-steps of the peak and spokes every 30°.
    for q in 1..=4 {
        let r = r_max * f64::from(q) / 4.0;
        let arc = Canvas::arc_points(origin, r, -FRAC_PI_2, FRAC_PI_2);
        c.line(&arc, 0.8, GRID.c());
    }
    for deg in [-60.0_f64, -30.0, 30.0, 60.0] {
        c.line(
            &[origin, polar(origin, r_max, deg.to_radians())],
            0.8,
            GRID.c(),
        );
    }

    // 3. The lobe, filled lightly and outlined in the accent.
    let accent = ACCENTS[0];
    if peak > 0.0 {
        let mut outline: Vec<Pt> = lobe
            .iter()
            .map(|&(theta, v)| polar(origin, r_max * v / peak, theta))
            .collect();
        let mut closed = outline.clone();
        closed.push(origin);
        c.fill(&closed, accent.a(0.16));
        outline.dedup();
        c.line(&outline, 2.6, accent.c());
    }

    // 4. The surface, hatched underneath.
    let side = 18.0 * c.u;
    c.line(&[(side, origin.1), (c.w - side, origin.1)], 2.2, INK.c());
    let step = 11.0 * c.u;
    let mut x = side + step;
    while x < c.w - side {
        c.line(
            &[
                (x, origin.1 + 1.5 * c.u),
                (x - 8.0 * c.u, origin.1 + 9.5 * c.u),
            ],
            1.0,
            MUTED.c(),
        );
        x += step;
    }

    // 5. N, the mirror direction and the incident arrow.
    let n_tip = polar(origin, r_avail, 0.0);
    c.arrow(origin, n_tip, 1.8, INK.c());
    c.text(
        "N",
        LABEL,
        INK.c(),
        (n_tip.0 + 7.0 * c.u, n_tip.1),
        (HAlign::Left, VAlign::Top),
    );

    let mirror_tip = polar(origin, r_avail, theta_i);
    c.dashed(&[origin, mirror_tip], 1.4, MUTED.c());
    c.text(
        "mirror",
        SMALL,
        MUTED.c(),
        (mirror_tip.0 + 6.0 * c.u, mirror_tip.1),
        (HAlign::Left, VAlign::Middle),
    );

    let tail = polar(origin, r_avail, -theta_i);
    let head = polar(origin, 4.0 * f64::from(c.u), -theta_i);
    c.arrow(tail, head, 2.4, LIGHT.c());
    c.text(
        "ω_i",
        LABEL,
        LIGHT.c(),
        (tail.0 - 7.0 * c.u, tail.1),
        (HAlign::Right, VAlign::Middle),
    );

    // 6. θ_i as an arc between N and the incident direction.
    if theta_i > 0.0 {
        let r = 0.2 * r_avail;
        let arc = Canvas::arc_points(origin, r, -theta_i, 0.0);
        c.line(&arc, 1.4, INK.c());
        // Left of where the arc meets the incident arrow, clear of both.
        let at = polar(origin, r, -theta_i);
        c.text_halo(
            &format!("θ_i = {}", format_deg(theta_i_deg)),
            SMALL,
            INK.c(),
            (at.0 - 7.0 * c.u, at.1),
            (HAlign::Right, VAlign::Middle),
        );
    } else {
        c.text(
            "θ_i = 0°",
            SMALL,
            INK.c(),
            (origin.0 - 8.0 * c.u, origin.1 - 0.2 * r_avail as f32),
            (HAlign::Right, VAlign::Middle),
        );
    }
    c.dot(origin, 3.0 * c.u, INK.c());

    // 7. Title and what the radius means.
    let title = c.plain(
        model_name,
        TITLE,
        INK.c(),
        (side, 10.0 * c.u),
        (HAlign::Left, VAlign::Top),
    );
    // Right of the title where both fit (with a gap of 8 units), else
    // under it: a narrow diagram beside the lab's picture has no room.
    let legend = "radius: reflected radiance L_o(θ_o)";
    let legend_w = c.measure(legend, SMALL, Markup::Rich).width();
    let at = if title.x1 + 8.0 * c.u + legend_w <= c.w - side {
        (c.w - side, 13.0 * c.u)
    } else {
        (c.w - side, title.y1 + 2.0 * c.u)
    };
    c.text(legend, SMALL, MUTED.c(), at, (HAlign::Right, VAlign::Top));
    Ok(c.finish())
}

#[cfg(test)]
mod tests {
    use super::super::tests::is_ink;
    use super::*;

    fn lambert(_: f64) -> f64 {
        0.7
    }

    /// A Lambertian surface (constant radiance) draws a semicircle of radius
    /// 85 % of the available half-disk: pixels on that circle are ink, pixels
    /// 10–20 % outside it are pure white background, and pixels inside are
    /// tinted by the fill. Probed away from the N, incident and mirror lines.
    #[test]
    fn lambert_is_a_semicircle() {
        for (w, h) in [(640, 480), (1600, 1200), (900, 300)] {
            let p = gonio(
                &GonioParams {
                    theta_i_deg: 30.0,
                    model_name: "Lambert",
                    radiance: &lambert,
                },
                w,
                h,
            )
            .unwrap();
            let l = layout(&Canvas::new(w, h).unwrap());
            // Independent check of the layout rule: the half-disk is as
            // large as the margins allow.
            let u = f64::from(w.min(h)) / 400.0;
            let expect_avail = (f64::from(w) / 2.0 - 18.0 * u).min(f64::from(h) - 80.0 * u);
            assert!((l.r_avail - expect_avail).abs() < 1e-3, "{w}×{h}");
            let at = |r: f64, deg: f64| {
                let (x, y) = polar(l.origin, r, deg.to_radians());
                p.pixel(x as u32, y as u32).unwrap()
            };
            for deg in [-80.0, -60.0, -45.0, -15.0, 15.0, 45.0, 60.0, 80.0] {
                assert!(is_ink(at(l.r_max, deg)), "{w}×{h}: circle at {deg}°");
                for k in [1.1, 1.15, 1.2] {
                    let q = at(k * l.r_max, deg);
                    assert_eq!(
                        (q.red(), q.green(), q.blue()),
                        (255, 255, 255),
                        "{w}×{h}: outside at {deg}°, {k}·r"
                    );
                }
                let inside = at(0.62 * l.r_max, deg);
                assert!(is_ink(inside), "{w}×{h}: fill at {deg}°");
            }
        }
    }

    /// A negative or NaN radiance, and a grazing incidence, are refused.
    #[test]
    fn bad_parameters_are_named() {
        let negative = |t: f64| t;
        let err = gonio(
            &GonioParams {
                theta_i_deg: 30.0,
                model_name: "x",
                radiance: &negative,
            },
            100,
            100,
        )
        .unwrap_err();
        assert!(
            err.to_string().starts_with("radiance (at θ_o = -90.00°)"),
            "{err}"
        );
        for bad in [90.0, -1.0, f64::NAN] {
            let err = gonio(
                &GonioParams {
                    theta_i_deg: bad,
                    model_name: "x",
                    radiance: &lambert,
                },
                100,
                100,
            )
            .unwrap_err();
            assert!(err.to_string().starts_with("theta_i_deg:"), "{err}");
        }
    }

    /// All-zero radiance (a black surface) is valid: no lobe, no NaN.
    #[test]
    fn zero_radiance_draws_axes_only() {
        let zero = |_: f64| 0.0;
        let p = gonio(
            &GonioParams {
                theta_i_deg: 0.0,
                model_name: "black",
                radiance: &zero,
            },
            200,
            150,
        );
        assert!(p.is_ok());
    }
}

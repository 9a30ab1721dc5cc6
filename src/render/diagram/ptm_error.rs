//! Where a polynomial texture map relights badly: the relighting error per
//! light direction, as dots on the unit disk of projected light directions
//! (l_u, l_v), coloured by a perceptual ramp with a labelled colour bar.

use super::text::{HAlign, Markup, VAlign};
use super::{Canvas, DiagramError, INK, LABEL, MUTED, Pt, Rgb, SMALL, TITLE, format_value};
use tiny_skia::{
    Color, GradientStop, LinearGradient, Paint, Pixmap, Point, Rect, SpreadMode, Transform,
};

/// The samples to show.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PtmErrorParams<'a> {
    /// Printed above the plot (taken literally).
    pub title: &'a str,
    /// `(l_u, l_v, error)` per light direction: l_u² + l_v² ≤ 1 (the
    /// projection of the unit light vector onto the surface's tangent plane),
    /// error finite. At least one sample.
    pub samples: &'a [(f64, f64, f64)],
}

/// Control points of the ramp, after matplotlib's viridis (van der Walt &
/// Smith 2015): dark blue through teal to yellow, lightness rising
/// monotonically so the order of values reads without the hue.
const RAMP: [(u8, u8, u8); 5] = [
    (68, 1, 84),
    (59, 82, 139),
    (33, 145, 140),
    (94, 201, 98),
    (253, 231, 37),
];

/// The ramp's colour at `t` in [0, 1] (clamped; NaN gives the low end),
/// interpolated linearly between the control points, as sRGB bytes.
#[must_use]
pub fn error_ramp(t: f64) -> [u8; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let x = t * (RAMP.len() - 1) as f64;
    let i = (x.floor() as usize).min(RAMP.len() - 2);
    let f = x - i as f64;
    let (a, b) = (RAMP[i], RAMP[i + 1]);
    let mix = |p: u8, q: u8| (f64::from(p) + (f64::from(q) - f64::from(p)) * f).round() as u8;
    [mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2)]
}

fn ramp_color(t: f64) -> Color {
    let [r, g, b] = error_ramp(t);
    Rgb(r, g, b).c()
}

/// Where the disk and the colour bar go.
struct Layout {
    centre: Pt,
    radius: f32,
    bar_x: f32,
    bar_w: f32,
}

/// The colour bar and its labels (min, mid, max) take the right side; the
/// disk fills what is left, below the title.
fn layout(c: &Canvas, lo: f64, hi: f64) -> Layout {
    let u = c.u;
    let bar_w = 16.0 * u;
    let labels_w = [lo, hi, lo + 0.5 * (hi - lo)]
        .iter()
        .map(|&v| c.measure(&format_value(v), SMALL, Markup::Plain).width())
        .fold(0.0, f32::max);
    let right_w = bar_w + labels_w + 30.0 * u;
    let (top, bottom) = (50.0 * u, 24.0 * u);
    let avail_w = c.w - right_w - 36.0 * u;
    let radius = ((c.h - top - bottom) / 2.0).min(avail_w / 2.0).max(1.0);
    Layout {
        centre: (18.0 * u + avail_w / 2.0, top + (c.h - top - bottom) / 2.0),
        radius,
        bar_x: c.w - right_w + 8.0 * u,
        bar_w,
    }
}

/// Draws the disk of light directions with one dot per sample and a colour
/// bar from the smallest to the largest error.
///
/// # Errors
/// [`DiagramError::Size`] for a bad size; [`DiagramError::Param`] naming
/// `samples` when empty, or `samples[i]` outside the unit disk (1e-9 slack)
/// or not finite.
pub fn ptm_error(
    params: &PtmErrorParams<'_>,
    width: u32,
    height: u32,
) -> Result<Pixmap, DiagramError> {
    let mut c = Canvas::new(width, height)?;
    let PtmErrorParams { title, samples } = *params;
    if samples.is_empty() {
        return Err(DiagramError::param("samples", "at least one sample", 0));
    }
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for (i, &(lu, lv, e)) in samples.iter().enumerate() {
        let ok =
            lu.is_finite() && lv.is_finite() && e.is_finite() && lu * lu + lv * lv <= 1.0 + 1e-9;
        if !ok {
            return Err(DiagramError::param(
                format!("samples[{i}]"),
                "finite (lu, lv, error) with lu² + lv² ≤ 1",
                format!("({lu}, {lv}, {e})"),
            ));
        }
        lo = lo.min(e);
        hi = hi.max(e);
    }

    // 1. Layout: the disk on the left, the colour bar on the right.
    let u = c.u;
    let Layout {
        centre,
        radius,
        bar_x: bx,
        bar_w,
    } = layout(&c, lo, hi);

    // 2. The disk: rim, axes, and a label per axis.
    let rim = super::Canvas::arc_points(centre, f64::from(radius), 0.0, std::f64::consts::TAU);
    c.fill(&rim, Rgb(246, 246, 248).c());
    c.line(&rim, 1.4, INK.c());
    c.dashed(
        &[(centre.0 - radius, centre.1), (centre.0 + radius, centre.1)],
        0.8,
        MUTED.c(),
    );
    c.dashed(
        &[(centre.0, centre.1 - radius), (centre.0, centre.1 + radius)],
        0.8,
        MUTED.c(),
    );

    // 3. The samples. Dots are sized to the sampling density: n samples
    //    over the disk's area π r² sit about r·√(π/n) apart.
    let spacing = radius * (std::f32::consts::PI / samples.len() as f32).sqrt();
    let dot_r = (0.45 * spacing).clamp(1.2 * u, 0.08 * radius);
    // Axis names beyond the rim dots.
    c.text(
        "l_u",
        LABEL,
        MUTED.c(),
        (centre.0 + radius + dot_r + 5.0 * u, centre.1),
        (HAlign::Left, VAlign::Middle),
    );
    c.text(
        "l_v",
        LABEL,
        MUTED.c(),
        (centre.0 + dot_r + 5.0 * u, centre.1 - radius - 2.0 * u),
        (HAlign::Left, VAlign::Bottom),
    );
    let span = hi - lo;
    let norm = |e: f64| if span > 0.0 { (e - lo) / span } else { 0.5 };
    for &(lu, lv, e) in samples {
        // l_v up on screen.
        let at = (centre.0 + lu as f32 * radius, centre.1 - lv as f32 * radius);
        c.dot(at, dot_r, ramp_color(norm(e)));
    }

    // 4. The colour bar, max at the top.
    let (by0, by1) = (centre.1 - 0.8 * radius, centre.1 + 0.8 * radius);
    // One gradient through the ramp's control points (tiny-skia blends the
    // stops linearly in the stored sRGB values, as `error_ramp` does), max
    // at the top. Drawn as one shape, so no seams between bands.
    let stops = RAMP
        .iter()
        .enumerate()
        .map(|(i, &(r, g, b))| {
            let t = i as f32 / (RAMP.len() - 1) as f32;
            GradientStop::new(t, Rgb(r, g, b).c())
        })
        .collect();
    let shader = LinearGradient::new(
        Point::from_xy(bx, by1),
        Point::from_xy(bx, by0),
        stops,
        SpreadMode::Pad,
        Transform::identity(),
    );
    if let (Some(shader), Some(rect)) = (shader, Rect::from_ltrb(bx, by0, bx + bar_w, by1)) {
        let paint = Paint {
            shader,
            ..Paint::default()
        };
        c.pixmap
            .fill_rect(rect, &paint, Transform::identity(), None);
    }
    c.line(
        &[
            (bx, by0),
            (bx + bar_w, by0),
            (bx + bar_w, by1),
            (bx, by1),
            (bx, by0),
        ],
        1.0,
        INK.c(),
    );
    let tx = bx + bar_w + 5.0 * u;
    c.plain(
        &format_value(hi),
        SMALL,
        INK.c(),
        (tx, by0),
        (HAlign::Left, VAlign::Middle),
    );
    c.plain(
        &format_value(lo),
        SMALL,
        INK.c(),
        (tx, by1),
        (HAlign::Left, VAlign::Middle),
    );
    let mid = format_value(lo + 0.5 * span);
    c.plain(
        &mid,
        SMALL,
        MUTED.c(),
        (tx, (by0 + by1) / 2.0),
        (HAlign::Left, VAlign::Middle),
    );
    c.text(
        "error",
        SMALL,
        MUTED.c(),
        (bx, by0 - 8.0 * u),
        (HAlign::Left, VAlign::Bottom),
    );

    c.plain(
        title,
        TITLE,
        INK.c(),
        (18.0 * u, 12.0 * u),
        (HAlign::Left, VAlign::Top),
    );
    Ok(c.finish())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ramp hits its control points exactly and gets lighter (sum of
    /// channels, a rough luminance) monotonically.
    #[test]
    fn ramp_is_viridis_like_and_monotone_in_lightness() {
        assert_eq!(error_ramp(0.0), [68, 1, 84]);
        assert_eq!(error_ramp(0.5), [33, 145, 140]);
        assert_eq!(error_ramp(1.0), [253, 231, 37]);
        assert_eq!(error_ramp(2.0), error_ramp(1.0));
        let luma = |c: [u8; 3]| {
            0.2126 * f64::from(c[0]) + 0.7152 * f64::from(c[1]) + 0.0722 * f64::from(c[2])
        };
        let mut prev = -1.0;
        for k in 0..=100 {
            let l = luma(error_ramp(f64::from(k) / 100.0));
            assert!(l > prev, "luma drops at {k}%");
            prev = l;
        }
    }

    /// The dot of a sample lands where (l_u, l_v) says, in the ramp colour
    /// of its value: a single sample at the disk's centre is the ramp's
    /// midpoint (all errors equal → t = ½), within 2 levels per channel.
    #[test]
    fn single_sample_is_drawn_at_its_direction() {
        let p = ptm_error(
            &PtmErrorParams {
                title: "one",
                samples: &[(0.3, 0.2, 0.01)],
            },
            400,
            300,
        )
        .unwrap();
        let l = layout(&Canvas::new(400, 300).unwrap(), 0.01, 0.01);
        let (x, y) = (l.centre.0 + 0.3 * l.radius, l.centre.1 - 0.2 * l.radius);
        assert!(
            l.radius > 100.0,
            "the disk is the figure: radius {}",
            l.radius
        );
        let q = p.pixel(x as u32, y as u32).unwrap();
        let expect = error_ramp(0.5);
        for (got, want) in [q.red(), q.green(), q.blue()].into_iter().zip(expect) {
            assert!(
                got.abs_diff(want) <= 2,
                "{:?} vs {expect:?}",
                (q.red(), q.green(), q.blue())
            );
        }
    }

    #[test]
    fn bad_samples_are_named() {
        let err = ptm_error(
            &PtmErrorParams {
                title: "t",
                samples: &[],
            },
            100,
            100,
        )
        .unwrap_err();
        assert!(err.to_string().starts_with("samples:"), "{err}");
        let err = ptm_error(
            &PtmErrorParams {
                title: "t",
                samples: &[(0.0, 0.0, 1.0), (0.9, 0.9, 1.0)],
            },
            100,
            100,
        )
        .unwrap_err();
        assert!(err.to_string().starts_with("samples[1]:"), "{err}");
    }
}

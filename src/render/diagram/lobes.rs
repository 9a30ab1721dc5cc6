//! The cos^n α family (Foley et al., Fig. 16.9): the Phong specular term
//! r = cos^n α as polar lobes about the mirror direction R, one per n.
//! Every lobe reaches 1 along R; a larger n falls off faster with α, the
//! angle between R and the view direction V: "increasing n narrows the lobe".

use super::text::{HAlign, Markup, VAlign};
use super::{Canvas, DiagramError, GRID, INK, LABEL, MUTED, Pt, SMALL, TITLE, accent, polar};
use std::f64::consts::FRAC_PI_2;
use tiny_skia::Pixmap;

/// The exponents the lecture's figure shows.
pub const DEFAULT_EXPONENTS: [f64; 6] = [1.0, 2.0, 5.0, 10.0, 50.0, 200.0];

/// The most lobes one figure holds (the legend has room for so many).
const MAX_LOBES: usize = 12;

/// Which lobes to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct LobesParams {
    /// The exponents n, each finite and ≥ 0 (n = 0 is the semicircle of a
    /// constant); 1..=12 of them, drawn in order, each in its accent.
    pub exponents: Vec<f64>,
}

impl Default for LobesParams {
    fn default() -> Self {
        Self {
            exponents: DEFAULT_EXPONENTS.to_vec(),
        }
    }
}

/// "5" for 5.0, "2.5" for 2.5: exponents are usually integers.
fn format_exponent(n: f64) -> String {
    if n.fract() == 0.0 && n < 1e15 {
        format!("{n:.0}")
    } else {
        format!("{n}")
    }
}

/// Draws the cos^n α lobes with a legend and the caption.
///
/// # Errors
/// [`DiagramError::Size`] for a bad size; [`DiagramError::Param`] naming
/// `exponents` when empty or longer than 12, or `exponents[i]` when one is
/// negative or not finite.
pub fn lobes(params: &LobesParams, width: u32, height: u32) -> Result<Pixmap, DiagramError> {
    let mut c = Canvas::new(width, height)?;
    let LobesParams { exponents } = params;
    if exponents.is_empty() || exponents.len() > MAX_LOBES {
        return Err(DiagramError::param(
            "exponents",
            "between 1 and 12 exponents",
            format!("{} of them", exponents.len()),
        ));
    }
    for (i, &n) in exponents.iter().enumerate() {
        if !(n.is_finite() && n >= 0.0) {
            return Err(DiagramError::param(
                format!("exponents[{i}]"),
                "a finite exponent ≥ 0",
                n,
            ));
        }
    }

    // 1. Layout: the lobes on the left, the legend on the right. The widest
    //    lobe (n = 1, a circle of diameter 1 through O) spans ±0.5 sideways.
    let u = c.u;
    let legend_labels: Vec<String> = exponents
        .iter()
        .map(|&n| format!("n = {}", format_exponent(n)))
        .collect();
    let legend_w = legend_labels
        .iter()
        .map(|s| c.measure(s, LABEL, Markup::Plain).width())
        .fold(0.0, f32::max)
        + 40.0 * u;
    let (top, bottom, side) = (52.0 * u, 44.0 * u, 18.0 * u);
    let plot_w = (c.w - legend_w - 2.0 * side).max(1.0);
    let r_max = f64::from((c.h - top - bottom).min(1.6 * plot_w).max(1.0));
    let origin: Pt = (side + plot_w / 2.0, c.h - bottom);

    // 2. Grid: the horizon through O, R, and a sample direction with α.
    let half = (0.8 * r_max) as f32;
    c.line(
        &[(origin.0 - half, origin.1), (origin.0 + half, origin.1)],
        1.0,
        GRID.c(),
    );
    let r_tip = polar(origin, 1.06 * r_max, 0.0);
    c.dashed(&[origin, r_tip], 1.2, MUTED.c());
    c.text(
        "R",
        LABEL,
        INK.c(),
        (r_tip.0 + 6.0 * u, r_tip.1),
        (HAlign::Left, VAlign::Top),
    );
    let alpha = 35f64.to_radians();
    let v_tip = polar(origin, 1.0 * r_max, alpha);
    c.dashed(&[origin, v_tip], 1.0, MUTED.c());
    c.text("V", LABEL, MUTED.c(), v_tip, (HAlign::Left, VAlign::Bottom));
    let arc = Canvas::arc_points(origin, 0.3 * r_max, 0.0, alpha);
    c.line(&arc, 1.2, INK.c());
    let at = polar(origin, 0.3 * r_max + f64::from(7.0 * u), alpha / 2.0);
    c.text("α", LABEL, INK.c(), at, (HAlign::Left, VAlign::Bottom));

    // 3. The lobes r(α) = cos^n α, α ∈ [−90°, 90°]. Sampled densely: the
    //    n = 200 lobe is only ~10° wide.
    let steps = 1440;
    for (i, &n) in exponents.iter().enumerate() {
        let pts: Vec<Pt> = (0..=steps)
            .map(|k| {
                let a = -FRAC_PI_2 + std::f64::consts::PI * f64::from(k) / f64::from(steps);
                polar(origin, r_max * a.cos().max(0.0).powf(n), a)
            })
            .collect();
        c.line(&pts, 2.2, accent(i).c());
    }
    c.dot(origin, 3.0 * u, INK.c());

    // 4. Legend, title and caption.
    let lx = c.w - side - legend_w + 8.0 * u;
    let mut ly = top + 6.0 * u;
    for (i, label) in legend_labels.iter().enumerate() {
        c.line(&[(lx, ly), (lx + 22.0 * u, ly)], 3.0, accent(i).c());
        c.plain(
            label,
            LABEL,
            INK.c(),
            (lx + 30.0 * u, ly),
            (HAlign::Left, VAlign::Middle),
        );
        ly += 22.0 * u;
    }
    c.text(
        "Phong: cos^n α",
        TITLE,
        INK.c(),
        (side, 12.0 * u),
        (HAlign::Left, VAlign::Top),
    );
    c.text(
        "increasing n narrows the lobe",
        SMALL + 1.0,
        MUTED.c(),
        (c.w / 2.0, c.h - 12.0 * u),
        (HAlign::Center, VAlign::Bottom),
    );
    Ok(c.finish())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_exponents_are_named() {
        let err = lobes(&LobesParams { exponents: vec![] }, 100, 100).unwrap_err();
        assert!(err.to_string().starts_with("exponents:"), "{err}");
        let err = lobes(
            &LobesParams {
                exponents: vec![1.0, -2.0],
            },
            100,
            100,
        )
        .unwrap_err();
        assert!(err.to_string().starts_with("exponents[1]:"), "{err}");
        let err = lobes(
            &LobesParams {
                exponents: vec![1.0; 13],
            },
            100,
            100,
        )
        .unwrap_err();
        assert!(err.to_string().starts_with("exponents:"), "{err}");
    }
}

//! Run time against error: one log-log panel per scene family, each
//! competitor a coloured dot, the Pareto front ringed and joined.

use super::text::{HAlign, Markup, VAlign};
use super::{Canvas, DiagramError, GRID, INK, MUTED, Pt, SMALL, TITLE, accent};

/// One measured point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParetoPoint {
    /// Median time per frame in milliseconds, finite and > 0.
    pub time_ms: f64,
    /// The error, finite and ≥ 0; values below [`ERROR_FLOOR`] are drawn at
    /// the floor.
    pub error: f64,
    /// Which of [`ParetoParams::series`] it belongs to.
    pub series: usize,
    /// On the panel's Pareto front.
    pub front: bool,
}

/// One panel: a family's competitors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParetoPanel<'a> {
    /// Printed above the panel (taken literally).
    pub title: &'a str,
    /// At least one point.
    pub points: &'a [ParetoPoint],
}

/// What to draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParetoParams<'a> {
    /// Printed above the plot (taken literally).
    pub title: &'a str,
    /// A smaller line under the title (taken literally): the conditions.
    pub subtitle: &'a str,
    /// The competitors' names, in colour order (at most 8).
    pub series: &'a [&'a str],
    /// 1 to 12 panels, laid out in rows of up to three.
    pub panels: &'a [ParetoPanel<'a>],
}

/// Errors below this are drawn on it (an exact result has error 0, which a
/// log axis cannot show).
pub const ERROR_FLOOR: f64 = 1e-9;

/// Draws the panels with a shared legend.
///
/// # Errors
/// [`DiagramError::Size`] for a bad size; [`DiagramError::Param`] naming
/// `series` (none or more than 8), `panels` (none or more than 12),
/// `panels[i]` (no points) or `panels[i] point k` (a time that is not
/// finite and positive, an error that is negative or not finite, or a
/// series index out of range).
pub fn pareto(
    params: &ParetoParams<'_>,
    width: u32,
    height: u32,
) -> Result<tiny_skia::Pixmap, DiagramError> {
    let ParetoParams {
        title,
        subtitle,
        series,
        panels,
    } = *params;
    if series.is_empty() || series.len() > 8 {
        return Err(DiagramError::param(
            "series",
            "between 1 and 8 names",
            format!("{} of them", series.len()),
        ));
    }
    if panels.is_empty() || panels.len() > 12 {
        return Err(DiagramError::param(
            "panels",
            "between 1 and 12 panels",
            format!("{} of them", panels.len()),
        ));
    }
    for (i, p) in panels.iter().enumerate() {
        if p.points.is_empty() {
            return Err(DiagramError::param(
                format!("panels[{i}]"),
                "at least one point",
                0,
            ));
        }
        for (k, q) in p.points.iter().enumerate() {
            let ok = q.time_ms.is_finite()
                && q.time_ms > 0.0
                && q.error.is_finite()
                && q.error >= 0.0
                && q.series < series.len();
            if !ok {
                return Err(DiagramError::param(
                    format!("panels[{i}] point {k}"),
                    "a finite time > 0, a finite error ≥ 0 and a known series",
                    format!("({}, {}, series {})", q.time_ms, q.error, q.series),
                ));
            }
        }
    }
    let mut c = Canvas::new(width, height)?;
    let u = c.u;

    // 1. Title, conditions and the shared legend under them.
    c.plain(
        title,
        TITLE,
        INK.c(),
        (14.0 * u, 8.0 * u),
        (HAlign::Left, VAlign::Top),
    );
    c.plain(
        subtitle,
        SMALL,
        MUTED.c(),
        (14.0 * u, 31.0 * u),
        (HAlign::Left, VAlign::Top),
    );
    let mut lx = 14.0 * u;
    let ly = 55.0 * u;
    for (s, name) in series.iter().enumerate() {
        c.dot((lx + 4.0 * u, ly), 4.0 * u, accent(s).c());
        c.plain(
            name,
            SMALL,
            INK.c(),
            (lx + 11.0 * u, ly),
            (HAlign::Left, VAlign::Middle),
        );
        lx += 11.0 * u + c.measure(name, SMALL, Markup::Plain).width() + 14.0 * u;
    }
    c.dot((lx + 4.0 * u, ly), 5.5 * u, INK.c());
    c.dot((lx + 4.0 * u, ly), 3.5 * u, GRID.c());
    c.plain(
        "on the Pareto front (joined)",
        SMALL,
        INK.c(),
        (lx + 12.0 * u, ly),
        (HAlign::Left, VAlign::Middle),
    );

    // 2. Panels in rows of up to three.
    let cols = panels.len().min(3);
    let rows = panels.len().div_ceil(cols);
    let top0 = 68.0 * u;
    let cell_w = c.w / cols as f32;
    let cell_h = (c.h - top0) / rows as f32;
    for (i, panel) in panels.iter().enumerate() {
        let (col, row) = (i % cols, i / cols);
        let x0 = col as f32 * cell_w;
        let y0 = top0 + row as f32 * cell_h;
        draw_panel(&mut c, panel, (x0, y0, cell_w, cell_h));
    }
    Ok(c.finish())
}

/// The decades [lo, hi] (as exponents) that hold `values`, at least one wide.
fn decades(values: impl Iterator<Item = f64>) -> (i32, i32) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        lo = lo.min(v.log10());
        hi = hi.max(v.log10());
    }
    let (lo, hi) = (lo.floor() as i32, hi.ceil() as i32);
    if hi > lo { (lo, hi) } else { (lo, lo + 1) }
}

fn draw_panel(c: &mut Canvas, panel: &ParetoPanel<'_>, cell: (f32, f32, f32, f32)) {
    let u = c.u;
    let (x0, y0, w, h) = cell;
    let (tx0, tx1) = decades(panel.points.iter().map(|p| p.time_ms));
    let (ey0, ey1) = decades(panel.points.iter().map(|p| p.error.max(ERROR_FLOOR)));
    let left = x0 + 42.0 * u;
    let right = x0 + w - 12.0 * u;
    let top = y0 + 22.0 * u;
    let bottom = y0 + h - 34.0 * u;
    let (pw, ph) = ((right - left).max(1.0), (bottom - top).max(1.0));
    let to_px = |t: f64, e: f64| -> Pt {
        let fx = (t.log10() - f64::from(tx0)) / f64::from(tx1 - tx0);
        let fy = (e.max(ERROR_FLOOR).log10() - f64::from(ey0)) / f64::from(ey1 - ey0);
        (left + fx as f32 * pw, bottom - fy as f32 * ph)
    };
    c.plain(
        panel.title,
        SMALL + 1.5,
        INK.c(),
        (left, y0 + 4.0 * u),
        (HAlign::Left, VAlign::Top),
    );
    // Decade grid lines, labelled 10^k (at most about six labels an axis).
    let step = |span: i32| (span + 5) / 6;
    let sx = step(tx1 - tx0).max(1);
    for k in tx0..=tx1 {
        let (x, _) = to_px(10f64.powi(k), 10f64.powi(ey0));
        c.line(&[(x, top), (x, bottom)], 0.7, GRID.c());
        if (k - tx0) % sx == 0 {
            c.text(
                &format!("10^{{{k}}}"),
                SMALL,
                INK.c(),
                (x, bottom + 4.0 * u),
                (HAlign::Center, VAlign::Top),
            );
        }
    }
    let sy = step(ey1 - ey0).max(1);
    for k in ey0..=ey1 {
        let (_, y) = to_px(10f64.powi(tx0), 10f64.powi(k));
        c.line(&[(left, y), (right, y)], 0.7, GRID.c());
        if (k - ey0) % sy == 0 {
            c.text(
                &format!("10^{{{k}}}"),
                SMALL,
                INK.c(),
                (left - 4.0 * u, y),
                (HAlign::Right, VAlign::Middle),
            );
        }
    }
    c.line(
        &[(left, top), (left, bottom), (right, bottom)],
        1.4,
        INK.c(),
    );
    c.plain(
        "ms per frame",
        SMALL,
        MUTED.c(),
        (right, bottom + 18.0 * u),
        (HAlign::Right, VAlign::Top),
    );
    // The front, joined in order of time, under the dots.
    let mut front: Vec<&ParetoPoint> = panel.points.iter().filter(|p| p.front).collect();
    front.sort_by(|a, b| a.time_ms.total_cmp(&b.time_ms));
    let line: Vec<Pt> = front.iter().map(|p| to_px(p.time_ms, p.error)).collect();
    if line.len() > 1 {
        c.dashed(&line, 1.2, INK.c());
    }
    for p in panel.points {
        let at = to_px(p.time_ms, p.error);
        if p.front {
            c.dot(at, 6.0 * u, INK.c());
        }
        c.dot(at, 4.0 * u, accent(p.series).c());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(time_ms: f64, error: f64, series: usize, front: bool) -> ParetoPoint {
        ParetoPoint {
            time_ms,
            error,
            series,
            front,
        }
    }

    #[test]
    fn decades_cover_the_values() {
        assert_eq!(decades([0.2, 30.0].into_iter()), (-1, 2));
        assert_eq!(decades([1.0].into_iter()), (0, 1));
        assert_eq!(decades([5e-6, 1e-3].into_iter()), (-6, -3));
    }

    #[test]
    fn draws_and_names_bad_input() {
        let pts = [
            pt(0.5, 0.1, 0, true),
            pt(20.0, 0.0, 1, true),
            pt(40.0, 0.01, 1, false),
        ];
        let panels = [ParetoPanel {
            title: "lab-sphere",
            points: &pts,
        }];
        let params = ParetoParams {
            title: "t",
            subtitle: "s",
            series: &["centre", "adaptive"],
            panels: &panels,
        };
        let p = pareto(&params, 600, 400).expect("draws");
        assert!(crate::render::diagram::tests::ink_count(&p) > 1000);
        let bad = [pt(0.0, 0.1, 0, false)];
        let panels = [ParetoPanel {
            title: "x",
            points: &bad,
        }];
        let err = pareto(
            &ParetoParams {
                panels: &panels,
                ..params
            },
            600,
            400,
        )
        .unwrap_err();
        assert!(err.to_string().starts_with("panels[0] point 0:"), "{err}");
        let err = pareto(
            &ParetoParams {
                series: &[],
                ..params
            },
            600,
            400,
        )
        .unwrap_err();
        assert!(err.to_string().starts_with("series:"), "{err}");
    }
}

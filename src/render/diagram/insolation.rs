//! A line plot of daily-mean insolation Q (W/m²) against latitude, one
//! curve per day. The data come from the caller (for instance
//! `shade::seasons::insolation_profile`), so the figure knows no astronomy.

use super::text::{HAlign, Markup, VAlign};
use super::{Canvas, DiagramError, GRID, INK, MUTED, Pt, SMALL, TITLE, accent, format_value};
use tiny_skia::Pixmap;

/// The curves to plot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InsolationParams<'a> {
    /// Printed above the plot (taken literally).
    pub title: &'a str,
    /// One `(label, points)` per curve; points are `(latitude in degrees,
    /// Q in W/m²)`, latitudes in [−90, 90] and in any order (they are
    /// plotted in the order given), |Q| ≤ 10¹². 1..=12 curves of ≥ 2 points.
    pub series: &'a [(&'a str, Vec<(f64, f64)>)],
}

/// The largest |Q| plotted: keeps the axis arithmetic finite.
const MAX_Q: f64 = 1e12;

/// A "nice" tick step (1, 2 or 5 × 10^k) giving about `target` intervals
/// over `span`.
fn nice_step(span: f64, target: f64) -> f64 {
    let raw = span / target;
    let mag = 10f64.powf(raw.log10().floor());
    let m = raw / mag;
    let nice = if m <= 1.0 {
        1.0
    } else if m <= 2.0 {
        2.0
    } else if m <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

/// Plots the series with axes, ticks, grid and a legend.
///
/// # Errors
/// [`DiagramError::Size`] for a bad size; [`DiagramError::Param`] naming
/// `series` when it has no or more than 12 curves, or `series[i]` when a
/// curve has fewer than 2 points or a point outside the latitude range or
/// not finite.
pub fn insolation(
    params: &InsolationParams<'_>,
    width: u32,
    height: u32,
) -> Result<Pixmap, DiagramError> {
    let mut c = Canvas::new(width, height)?;
    let InsolationParams { title, series } = *params;
    if series.is_empty() || series.len() > 12 {
        return Err(DiagramError::param(
            "series",
            "between 1 and 12 curves",
            format!("{} of them", series.len()),
        ));
    }
    let (mut q_min, mut q_max) = (0.0_f64, f64::MIN);
    for (i, (_, points)) in series.iter().enumerate() {
        if points.len() < 2 {
            return Err(DiagramError::param(
                format!("series[{i}]"),
                "at least 2 points",
                points.len(),
            ));
        }
        for (k, &(lat, q)) in points.iter().enumerate() {
            if !(lat.is_finite()
                && (-90.0..=90.0).contains(&lat)
                && q.is_finite()
                && q.abs() <= MAX_Q)
            {
                return Err(DiagramError::param(
                    format!("series[{i}] point {k}"),
                    "a latitude in [-90, 90] and a Q with |Q| ≤ 1e12",
                    format!("({lat}, {q})"),
                ));
            }
            q_min = q_min.min(q);
            q_max = q_max.max(q);
        }
    }

    // 1. Axis ranges: latitude −90..90; Q from min(0, data) to a tick above
    //    the data.
    let step = nice_step((q_max - q_min).max(1.0), 6.0);
    let y_lo = (q_min / step).floor() * step;
    let y_hi = ((q_max / step).floor() + 1.0) * step;

    // 2. Layout: the plot box, the legend at the right outside it.
    let u = c.u;
    let legend_w = series
        .iter()
        .map(|(label, _)| c.measure(label, SMALL, Markup::Plain).width())
        .fold(0.0, f32::max)
        + 36.0 * u;
    let tick_w = [y_lo, y_hi]
        .iter()
        .map(|&v| c.measure(&format_value(v), SMALL, Markup::Plain).width())
        .fold(0.0, f32::max);
    let left = 16.0 * u + tick_w;
    let right = c.w - legend_w - 12.0 * u;
    let top = 58.0 * u;
    let bottom = c.h - 50.0 * u;
    let (pw, ph) = ((right - left).max(1.0), (bottom - top).max(1.0));
    let to_px = |lat: f64, q: f64| -> Pt {
        (
            left + ((lat + 90.0) / 180.0) as f32 * pw,
            bottom - ((q - y_lo) / (y_hi - y_lo)) as f32 * ph,
        )
    };

    // 3. Grid, ticks and numbers.
    let tick = 5.0 * u;
    let mut lat = -90.0;
    while lat <= 90.0 {
        let (x, _) = to_px(lat, y_lo);
        c.line(&[(x, top), (x, bottom)], 0.8, GRID.c());
        c.line(&[(x, bottom), (x, bottom + tick)], 1.2, INK.c());
        let label = super::format_deg(lat);
        c.text(
            &label,
            SMALL,
            INK.c(),
            (x, bottom + tick + 2.0 * u),
            (HAlign::Center, VAlign::Top),
        );
        lat += 30.0;
    }
    let n_ticks = ((y_hi - y_lo) / step).round() as i64;
    for k in 0..=n_ticks {
        let q = y_lo + step * k as f64;
        let (_, y) = to_px(-90.0, q);
        c.line(&[(left, y), (right, y)], 0.8, GRID.c());
        c.line(&[(left - tick, y), (left, y)], 1.2, INK.c());
        c.text(
            &format_value(q),
            SMALL,
            INK.c(),
            (left - tick - 3.0 * u, y),
            (HAlign::Right, VAlign::Middle),
        );
    }
    c.line(
        &[(left, top), (left, bottom), (right, bottom)],
        1.6,
        INK.c(),
    );
    c.text(
        "latitude φ",
        SMALL,
        MUTED.c(),
        ((left + right) / 2.0, c.h - 8.0 * u),
        (HAlign::Center, VAlign::Bottom),
    );
    c.text(
        "Q (W/m²)",
        SMALL,
        MUTED.c(),
        (left, top - 8.0 * u),
        (HAlign::Left, VAlign::Bottom),
    );

    // 4. The curves, then the legend.
    for (i, (_, points)) in series.iter().enumerate() {
        let pts: Vec<Pt> = points.iter().map(|&(lat, q)| to_px(lat, q)).collect();
        c.line(&pts, 2.4, accent(i).c());
    }
    let lx = right + 14.0 * u;
    let mut ly = top + 8.0 * u;
    for (i, (label, _)) in series.iter().enumerate() {
        c.line(&[(lx, ly), (lx + 16.0 * u, ly)], 3.0, accent(i).c());
        c.plain(
            label,
            SMALL,
            INK.c(),
            (lx + 22.0 * u, ly),
            (HAlign::Left, VAlign::Middle),
        );
        ly += 20.0 * u;
    }
    c.plain(
        title,
        TITLE,
        INK.c(),
        (16.0 * u, 12.0 * u),
        (HAlign::Left, VAlign::Top),
    );
    Ok(c.finish())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_steps() {
        assert_eq!(nice_step(600.0, 6.0), 100.0);
        assert_eq!(nice_step(550.0, 6.0), 100.0);
        assert!((nice_step(0.9, 6.0) - 0.2).abs() < 1e-15);
        assert_eq!(nice_step(2500.0, 6.0), 500.0);
    }

    #[test]
    fn bad_series_are_named() {
        let one = [("a", vec![(0.0, 1.0)])];
        let err = insolation(
            &InsolationParams {
                title: "t",
                series: &one,
            },
            100,
            100,
        )
        .unwrap_err();
        assert!(err.to_string().starts_with("series[0]:"), "{err}");
        let bad = [("a", vec![(0.0, 1.0), (95.0, 1.0)])];
        let err = insolation(
            &InsolationParams {
                title: "t",
                series: &bad,
            },
            100,
            100,
        )
        .unwrap_err();
        assert!(err.to_string().starts_with("series[0] point 1:"), "{err}");
        let err = insolation(
            &InsolationParams {
                title: "t",
                series: &[],
            },
            100,
            100,
        )
        .unwrap_err();
        assert!(err.to_string().starts_with("series:"), "{err}");
    }
}

//! The lecture's figures, drawn with tiny-skia: anti-aliased, labelled, at
//! any size.
//!
//! Each diagram is a pure function `fn(params, width, height) ->
//! Result<Pixmap, DiagramError>`. Everything scales with the image: line
//! widths, fonts and margins are multiples of one design unit,
//! `min(width, height) / 400` pixels, so a figure looks the same at 400×300
//! and at 1600×1200. White background, dark ink, one accent colour per curve
//! (the Okabe–Ito palette, readable by colour-blind students).
//!
//! The pixmap is premultiplied RGBA8 and opaque.

mod cube;
mod gonio;
mod insolation;
mod lobes;
mod pareto;
mod ptm_error;
mod text;
mod vectors;

pub use cube::{CubeParams, cube};
pub use gonio::{GonioParams, gonio};
pub use insolation::{InsolationParams, insolation};
pub use lobes::{DEFAULT_EXPONENTS, LobesParams, lobes};
pub use pareto::{ERROR_FLOOR, ParetoPanel, ParetoParams, ParetoPoint, pareto};
pub use ptm_error::{PtmErrorParams, error_ramp, ptm_error};
pub use vectors::{VectorsParams, vectors};

use ab_glyph::FontRef;
use text::{HAlign, Markup, TextBox, VAlign};
use tiny_skia::{
    Color, FillRule, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Stroke, StrokeDash, Transform,
};

/// The largest width or height a diagram is drawn at, pixels.
pub const MAX_DIAGRAM_SIZE: u32 = 16384;

/// Draws `label` centred at (x, y), `size` pixels per em, in `color`: the
/// labels of overlays drawn over scenes.
pub fn draw_text(
    pixmap: &mut Pixmap,
    label: &str,
    x: f32,
    y: f32,
    size: f32,
    color: Color,
) -> Result<(), DiagramError> {
    let font = text::font()?;
    text::draw(
        pixmap,
        &font,
        label,
        size,
        Markup::Plain,
        color,
        (x, y),
        (HAlign::Center, VAlign::Middle),
    );
    Ok(())
}

/// Draws a panel label (such as "A") in a white box at the top-left corner
/// of `pixmap`, `size` pixels per em: how a compare step's panels are
/// marked on a slide.
pub fn draw_label(pixmap: &mut Pixmap, label: &str, size: f32) -> Result<(), DiagramError> {
    let font = text::font()?;
    let pad = 0.3 * size;
    let bx = text::measure(
        &font,
        label,
        size,
        Markup::Plain,
        (pad, pad),
        (HAlign::Left, VAlign::Top),
    );
    if let Some(rect) = tiny_skia::Rect::from_ltrb(0.0, 0.0, bx.x1 + pad, bx.y1 + pad) {
        let mut paint = Paint::default();
        paint.set_color(Color::WHITE);
        pixmap.fill_rect(rect, &paint, Transform::identity(), None);
    }
    text::draw(
        pixmap,
        &font,
        label,
        size,
        Markup::Plain,
        Color::BLACK,
        (pad, pad),
        (HAlign::Left, VAlign::Top),
    );
    Ok(())
}

/// Why a diagram could not be drawn. Each message names the parameter and
/// what was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DiagramError {
    /// Width or height is 0 or above [`MAX_DIAGRAM_SIZE`].
    #[error(
        "size: expected width and height in 1..={MAX_DIAGRAM_SIZE} pixels, got {width}×{height}"
    )]
    Size { width: u32, height: u32 },
    /// A parameter is out of range.
    #[error("{name}: expected {expected}, got {got}")]
    Param {
        name: String,
        expected: &'static str,
        got: String,
    },
    /// The pixmap could not be allocated.
    #[error("cannot allocate a {width}×{height} pixmap")]
    Alloc { width: u32, height: u32 },
    /// The embedded label font did not parse.
    #[error("the label font (Ubuntu Light) could not be parsed")]
    Font,
}

impl DiagramError {
    fn param(name: impl Into<String>, expected: &'static str, got: impl std::fmt::Display) -> Self {
        Self::Param {
            name: name.into(),
            expected,
            got: got.to_string(),
        }
    }
}

/// An sRGB colour as three bytes: a `const`-friendly stand-in for
/// `tiny_skia::Color`, whose constructors are not `const`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Rgb(u8, u8, u8);

impl Rgb {
    /// Opaque.
    fn c(self) -> Color {
        Color::from_rgba8(self.0, self.1, self.2, 255)
    }

    /// With alpha `a` in [0, 1].
    fn a(self, a: f32) -> Color {
        let mut color = self.c();
        color.apply_opacity(a);
        color
    }
}

/// Dark ink for outlines, axes and text.
const INK: Rgb = Rgb(34, 34, 38);
/// Secondary text and faint strokes.
const MUTED: Rgb = Rgb(110, 110, 118);
/// Grid lines.
const GRID: Rgb = Rgb(214, 214, 220);
/// Filled solids (a surface, a cube).
const SOLID: Rgb = Rgb(232, 232, 236);

/// Okabe–Ito accents, in the order curves take them.
const ACCENTS: [Rgb; 6] = [
    Rgb(0, 114, 178),   // blue
    Rgb(213, 94, 0),    // vermillion
    Rgb(0, 158, 115),   // bluish green
    Rgb(204, 121, 167), // reddish purple
    Rgb(230, 159, 0),   // orange
    Rgb(86, 180, 233),  // sky blue
];
/// The light's colour: incident rays, L.
const LIGHT: Rgb = Rgb(230, 159, 0);

/// The accent for curve `i`, cycling.
fn accent(i: usize) -> Rgb {
    ACCENTS[i % ACCENTS.len()]
}

/// A point in pixels, y down.
type Pt = (f32, f32);

/// The unit vector at angle `theta` (radians) from "up" toward +x, in pixel
/// coordinates (y down): the polar diagrams' direction convention.
fn up_dir(theta: f64) -> (f64, f64) {
    (theta.sin(), -theta.cos())
}

/// `origin + r · up_dir(theta)`.
fn polar(origin: Pt, r: f64, theta: f64) -> Pt {
    let (dx, dy) = up_dir(theta);
    (origin.0 + (r * dx) as f32, origin.1 + (r * dy) as f32)
}

/// Formats a number for an axis or a colour bar: three significant digits,
/// scientific outside [0.01, 10⁴).
fn format_value(v: f64) -> String {
    let a = v.abs();
    let s = if v == 0.0 {
        "0".to_string()
    } else if !(0.01..1e4).contains(&a) {
        format!("{v:.2e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    };
    // A real minus sign, as typeset.
    s.replace('-', "−")
}

/// Formats an angle in degrees: integral values without decimals.
fn format_deg(v: f64) -> String {
    let s = if (v - v.round()).abs() < 1e-9 {
        format!("{}°", v.round() as i64)
    } else {
        format!("{v:.1}°")
    };
    s.replace('-', "−")
}

/// Checks `value` is finite and in `range`, else names the parameter.
fn check_range(
    name: &str,
    value: f64,
    lo: f64,
    hi: f64,
    hi_inclusive: bool,
    expected: &'static str,
) -> Result<(), DiagramError> {
    let ok = value.is_finite() && value >= lo && (value < hi || (hi_inclusive && value == hi));
    if ok {
        Ok(())
    } else {
        Err(DiagramError::param(name, expected, value))
    }
}

/// A pixmap being drawn on, with its design unit and the label font.
struct Canvas {
    pixmap: Pixmap,
    w: f32,
    h: f32,
    /// One design unit in pixels: min(width, height) / 400.
    u: f32,
    font: FontRef<'static>,
}

impl Canvas {
    /// A white canvas, or the size error.
    fn new(width: u32, height: u32) -> Result<Self, DiagramError> {
        if width == 0 || height == 0 || width > MAX_DIAGRAM_SIZE || height > MAX_DIAGRAM_SIZE {
            return Err(DiagramError::Size { width, height });
        }
        let mut pixmap = Pixmap::new(width, height).ok_or(DiagramError::Alloc { width, height })?;
        pixmap.fill(Color::WHITE);
        Ok(Self {
            pixmap,
            w: width as f32,
            h: height as f32,
            u: width.min(height) as f32 / 400.0,
            font: text::font()?,
        })
    }

    fn paint(color: Color) -> Paint<'static> {
        let mut paint = Paint::default();
        paint.set_color(color);
        paint.anti_alias = true;
        paint
    }

    fn path(points: &[Pt], close: bool) -> Option<tiny_skia::Path> {
        let (first, rest) = points.split_first()?;
        let mut pb = PathBuilder::new();
        pb.move_to(first.0, first.1);
        for p in rest {
            pb.line_to(p.0, p.1);
        }
        if close {
            pb.close();
        }
        pb.finish()
    }

    /// Strokes a polyline `width_u` design units wide, round caps and joins.
    fn line(&mut self, points: &[Pt], width_u: f32, color: Color) {
        self.stroke(points, width_u, color, None);
    }

    /// Strokes a dashed polyline (dash and gap 3 and 2 line widths).
    fn dashed(&mut self, points: &[Pt], width_u: f32, color: Color) {
        let w = width_u * self.u;
        let dash = StrokeDash::new(vec![3.0 * w.max(0.5), 2.2 * w.max(0.5)], 0.0);
        self.stroke(points, width_u, color, dash);
    }

    fn stroke(&mut self, points: &[Pt], width_u: f32, color: Color, dash: Option<StrokeDash>) {
        let Some(path) = Self::path(points, false) else {
            return;
        };
        let stroke = Stroke {
            width: width_u * self.u,
            line_cap: if dash.is_some() {
                LineCap::Butt
            } else {
                LineCap::Round
            },
            line_join: LineJoin::Round,
            dash,
            ..Stroke::default()
        };
        self.pixmap.stroke_path(
            &path,
            &Self::paint(color),
            &stroke,
            Transform::identity(),
            None,
        );
    }

    /// Fills a closed polygon.
    fn fill(&mut self, points: &[Pt], color: Color) {
        if let Some(path) = Self::path(points, true) {
            self.pixmap.fill_path(
                &path,
                &Self::paint(color),
                FillRule::Winding,
                Transform::identity(),
                None,
            );
        }
    }

    /// Fills a disk of radius `r` pixels.
    fn dot(&mut self, c: Pt, r: f32, color: Color) {
        if let Some(path) = PathBuilder::from_circle(c.0, c.1, r.max(0.1)) {
            self.pixmap.fill_path(
                &path,
                &Self::paint(color),
                FillRule::Winding,
                Transform::identity(),
                None,
            );
        }
    }

    /// An arrow from `from` to `to` with a filled head at `to`, its size
    /// proportional to the line width.
    fn arrow(&mut self, from: Pt, to: Pt, width_u: f32, color: Color) {
        let (dx, dy) = (to.0 - from.0, to.1 - from.1);
        let len = (dx * dx + dy * dy).sqrt();
        if len <= f32::EPSILON {
            return;
        }
        let (ux, uy) = (dx / len, dy / len);
        let w = width_u * self.u;
        let head = (5.0 * w).min(0.4 * len);
        let half = 0.45 * head;
        let base = (to.0 - ux * head, to.1 - uy * head);
        // The shaft stops inside the head so its round cap does not poke out.
        let shaft_end = (to.0 - ux * head * 0.6, to.1 - uy * head * 0.6);
        self.line(&[from, shaft_end], width_u, color);
        self.fill(
            &[
                to,
                (base.0 - uy * half, base.1 + ux * half),
                (base.0 + uy * half, base.1 - ux * half),
            ],
            color,
        );
    }

    /// Arc points about `c`, radius `r`, from angle `a0` to `a1` (radians
    /// from up toward +x).
    fn arc_points(c: Pt, r: f64, a0: f64, a1: f64) -> Vec<Pt> {
        let steps = ((a1 - a0).abs() * 48.0).ceil().max(2.0) as usize;
        (0..=steps)
            .map(|k| polar(c, r, a0 + (a1 - a0) * k as f64 / steps as f64))
            .collect()
    }

    /// Rich text (`_` subscripts, `^` superscripts), `size_u` design units.
    fn text(
        &mut self,
        s: &str,
        size_u: f32,
        color: Color,
        at: Pt,
        align: (HAlign, VAlign),
    ) -> TextBox {
        text::draw(
            &mut self.pixmap,
            &self.font,
            s,
            size_u * self.u,
            Markup::Rich,
            color,
            at,
            align,
        )
    }

    /// Rich text on a white halo, for labels that sit over lines: the box
    /// behind it (padded by 2 units) keeps it legible where rays cross.
    fn text_halo(
        &mut self,
        s: &str,
        size_u: f32,
        color: Color,
        at: Pt,
        align: (HAlign, VAlign),
    ) -> TextBox {
        let b = text::measure(&self.font, s, size_u * self.u, Markup::Rich, at, align);
        let pad = 2.0 * self.u;
        let (x0, y0, x1, y1) = (
            b.x0 - pad,
            b.y0 + 0.1 * (b.y1 - b.y0),
            b.x1 + pad,
            b.y1 - 0.1 * (b.y1 - b.y0),
        );
        self.fill(
            &[(x0, y0), (x1, y0), (x1, y1), (x0, y1)],
            Rgb(255, 255, 255).a(0.88),
        );
        self.text(s, size_u, color, at, align)
    }

    /// Literal text, for names that come from callers.
    fn plain(
        &mut self,
        s: &str,
        size_u: f32,
        color: Color,
        at: Pt,
        align: (HAlign, VAlign),
    ) -> TextBox {
        text::draw(
            &mut self.pixmap,
            &self.font,
            s,
            size_u * self.u,
            Markup::Plain,
            color,
            at,
            align,
        )
    }

    /// The box rich text would take, without drawing it.
    fn measure(&self, s: &str, size_u: f32, markup: Markup) -> TextBox {
        text::measure(
            &self.font,
            s,
            size_u * self.u,
            markup,
            (0.0, 0.0),
            (HAlign::Left, VAlign::Top),
        )
    }

    fn finish(self) -> Pixmap {
        self.pixmap
    }
}

/// Font sizes, design units.
const TITLE: f32 = 17.0;
const LABEL: f32 = 14.0;
const SMALL: f32 = 11.5;

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use tiny_skia::PremultipliedColorU8;

    /// A pixel is ink when it is visibly not the white background.
    pub(crate) fn is_ink(p: PremultipliedColorU8) -> bool {
        p.red() < 245 || p.green() < 245 || p.blue() < 245
    }

    pub(crate) fn ink_count(p: &Pixmap) -> usize {
        p.pixels().iter().filter(|&&q| is_ink(q)).count()
    }

    /// A gonio closure for the tests: Blinn-Phong-ish lobe plus diffuse.
    fn glossy(theta_o: f64) -> f64 {
        let theta_i = 30f64.to_radians();
        0.3 + 2.0 * (theta_o - theta_i).cos().max(0.0).powi(40)
    }

    fn insolation_data() -> Vec<(&'static str, Vec<(f64, f64)>)> {
        use crate::shade::seasons::{
            DECEMBER_SOLSTICE_DAY, JUNE_SOLSTICE_DAY, MARCH_EQUINOX_DAY, insolation_profile,
        };
        [
            ("March equinox", MARCH_EQUINOX_DAY),
            ("June solstice", JUNE_SOLSTICE_DAY),
            ("December solstice", DECEMBER_SOLSTICE_DAY),
        ]
        .into_iter()
        .map(|(name, day)| (name, insolation_profile(day, 181).unwrap()))
        .collect()
    }

    fn ptm_samples() -> Vec<(f64, f64, f64)> {
        let mut out = Vec::new();
        for j in -12..=12 {
            for i in -12..=12 {
                let (u, v) = (f64::from(i) / 12.0, f64::from(j) / 12.0);
                if u * u + v * v <= 1.0 {
                    // Error grows toward grazing light, as a PTM's does.
                    out.push((
                        u,
                        v,
                        0.002 + 0.05 * (u * u + v * v).powi(2) + 0.005 * (u + 1.0),
                    ));
                }
            }
        }
        out
    }

    /// Every diagram, drawn at `w`×`h` with typical parameters.
    fn all(w: u32, h: u32) -> Vec<(&'static str, Result<Pixmap, DiagramError>)> {
        let data = insolation_data();
        let samples = ptm_samples();
        vec![
            (
                "gonio",
                gonio(
                    &GonioParams {
                        theta_i_deg: 30.0,
                        model_name: "Blinn-Phong (n = 40) + diffuse",
                        radiance: &glossy,
                    },
                    w,
                    h,
                ),
            ),
            ("lobes", lobes(&LobesParams::default(), w, h)),
            ("vectors", vectors(&VectorsParams::default(), w, h)),
            ("cube", cube(&CubeParams::default(), w, h)),
            (
                "insolation",
                insolation(
                    &InsolationParams {
                        title: "Daily-mean insolation at the top of the atmosphere",
                        series: &data,
                    },
                    w,
                    h,
                ),
            ),
            (
                "ptm_error",
                ptm_error(
                    &PtmErrorParams {
                        title: "PTM relighting error per light direction",
                        samples: &samples,
                    },
                    w,
                    h,
                ),
            ),
        ]
    }

    /// Every diagram renders at a thumbnail and at a large size, at exactly
    /// the requested size, with ink on at least 0.5 % of the pixels (1 % of
    /// the thumbnail) and white background on at least half of them.
    #[test]
    fn every_diagram_renders_small_and_large_and_is_not_blank() {
        for (w, h) in [(64, 48), (1600, 1200)] {
            for (name, result) in all(w, h) {
                let p = result.unwrap_or_else(|e| panic!("{name} at {w}×{h}: {e}"));
                assert_eq!((p.width(), p.height()), (w, h), "{name}");
                let ink = ink_count(&p);
                let total = (w * h) as usize;
                let min = if w < 100 { total / 100 } else { total / 200 };
                assert!(ink >= min, "{name} at {w}×{h}: only {ink} ink pixels");
                assert!(ink <= total / 2, "{name} at {w}×{h}: {ink} ink pixels");
            }
        }
    }

    /// Size 0 and sizes above the limit are refused, naming the size.
    #[test]
    fn bad_sizes_are_errors_naming_the_size() {
        for (w, h) in [(0, 100), (100, 0), (MAX_DIAGRAM_SIZE + 1, 10)] {
            for (name, result) in all(w, h) {
                let err = result
                    .err()
                    .unwrap_or_else(|| panic!("{name} drew at {w}×{h}"));
                assert_eq!(
                    err,
                    DiagramError::Size {
                        width: w,
                        height: h
                    },
                    "{name}"
                );
                assert!(err.to_string().starts_with("size:"), "{err}");
            }
        }
    }

    /// Total darkness: Σ over pixels of (765 − r − g − b). Anti-aliasing
    /// conserves covered area, so this measures drawn area even for lines
    /// thinner than a pixel, where counting inked pixels would not.
    fn darkness(p: &Pixmap) -> f64 {
        p.pixels()
            .iter()
            .map(|q| 765.0 - f64::from(q.red()) - f64::from(q.green()) - f64::from(q.blue()))
            .sum()
    }

    /// Line widths, text and margins scale with the image: the same diagram
    /// at twice the size has four times the drawn area (within 10 %).
    #[test]
    fn drawn_area_scales_with_the_image() {
        for ((name, small), (_, large)) in all(400, 300).into_iter().zip(all(800, 600)) {
            let (a, b) = (darkness(&small.unwrap()), darkness(&large.unwrap()));
            let ratio = b / a;
            assert!((3.6..4.4).contains(&ratio), "{name}: area ×{ratio:.3}");
        }
    }

    #[test]
    fn numbers_are_typeset() {
        assert_eq!(format_value(0.0), "0");
        assert_eq!(format_value(-12.345), "−12.3");
        assert_eq!(format_value(541.2), "541");
        assert_eq!(format_value(0.0012), "1.20e−3");
        assert_eq!(format_deg(60.0), "60°");
        assert_eq!(format_deg(-22.5), "−22.5°");
    }

    /// Writes every diagram to /tmp/diagram-<name>.png for a human to look
    /// at: `cargo test --lib diagram::tests::save_pngs -- --ignored`.
    #[test]
    #[ignore = "writes files for visual inspection"]
    fn save_pngs() {
        for (w, h) in [(800, 600), (64, 48), (1600, 1200), (900, 300)] {
            for (name, result) in all(w, h) {
                let path = format!("/tmp/diagram-{name}-{w}x{h}.png");
                result.unwrap().save_png(&path).unwrap();
            }
        }
    }
}

//! Labels: text rasterised with ab_glyph from egui's Ubuntu Light and
//! composited onto a pixmap.
//!
//! A tiny markup covers the lecture's symbols: `_x` or `_{xy}` sets a
//! subscript, `^x` or `^{xy}` a superscript (`θ_i`, `cos^n α`). Text drawn
//! with [`Markup::Plain`] is taken literally, for names that come from callers.

use super::DiagramError;
use ab_glyph::{Font, FontRef, GlyphId, PxScale, ScaleFont, point};
use tiny_skia::{Color, Pixmap, PixmapPaint, PremultipliedColorU8, Transform};

/// Loads the label font (parsing only; the bytes are static).
pub(crate) fn font() -> Result<FontRef<'static>, DiagramError> {
    FontRef::try_from_slice(epaint_default_fonts::UBUNTU_LIGHT).map_err(|_| DiagramError::Font)
}

/// Whether `_` and `^` are markup.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Markup {
    /// `_` and `^` start sub- and superscripts.
    Rich,
    /// Every character is drawn as is.
    Plain,
}

/// Where the anchor point sits on the text's box.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum HAlign {
    Left,
    Center,
    Right,
}

/// Vertical placement of the anchor point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum VAlign {
    /// The anchor is the top of the line (the font's ascent).
    Top,
    /// The anchor is the middle of the capitals.
    Middle,
    /// The anchor is the bottom of the line (the font's descent).
    Bottom,
}

/// An axis-aligned box in pixels: x0 ≤ x1, y0 ≤ y1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TextBox {
    pub x0: f32,
    pub y0: f32,
    pub x1: f32,
    pub y1: f32,
}

impl TextBox {
    #[must_use]
    pub fn width(&self) -> f32 {
        self.x1 - self.x0
    }
}

/// One glyph placed relative to the start of the baseline.
struct Placed {
    id: GlyphId,
    size: f32,
    x: f32,
    y: f32,
}

/// Splits `text` into glyphs with their size and offset: subscripts are 70 %
/// high and dropped by 20 % of the size, superscripts raised by 38 %.
fn layout(font: &FontRef<'_>, text: &str, size: f32, markup: Markup) -> (Vec<Placed>, f32) {
    let mut out = Vec::new();
    let mut pen = 0.0_f32;
    let mut prev: Option<(GlyphId, f32)> = None;
    let mut chars = text.chars().peekable();
    // (size, baseline shift) of the characters still to come in a group.
    let mut group: Option<(f32, f32)> = None;
    let mut single = false;
    while let Some(c) = chars.next() {
        if markup == Markup::Rich && group.is_none() && (c == '_' || c == '^') {
            let shift = if c == '_' { 0.2 * size } else { -0.38 * size };
            group = Some((0.7 * size, shift));
            if chars.peek() == Some(&'{') {
                chars.next();
                single = false;
            } else {
                single = true;
            }
            continue;
        }
        if group.is_some() && !single && c == '}' {
            group = None;
            continue;
        }
        let (s, dy) = group.unwrap_or((size, 0.0));
        let scaled = font.as_scaled(PxScale::from(s));
        let id = font.glyph_id(c);
        // Kerning only between glyphs of the same size.
        if let Some((p, ps)) = prev
            && ps == s
        {
            pen += scaled.kern(p, id);
        }
        out.push(Placed {
            id,
            size: s,
            x: pen,
            y: dy,
        });
        pen += scaled.h_advance(id);
        prev = Some((id, s));
        if single {
            group = None;
            single = false;
        }
    }
    (out, pen)
}

/// The box [`draw`] would fill, without drawing.
pub(crate) fn measure(
    font: &FontRef<'_>,
    text: &str,
    size: f32,
    markup: Markup,
    (x, y): (f32, f32),
    (h, v): (HAlign, VAlign),
) -> TextBox {
    let (_, width) = layout(font, text, size, markup);
    let scaled = font.as_scaled(PxScale::from(size));
    let (ascent, descent) = (scaled.ascent(), scaled.descent()); // descent < 0
    let left = match h {
        HAlign::Left => x,
        HAlign::Center => x - width / 2.0,
        HAlign::Right => x - width,
    };
    let baseline = match v {
        VAlign::Top => y + ascent,
        // Capitals are about 0.7 em high: centre them on the anchor.
        VAlign::Middle => y + 0.35 * size,
        VAlign::Bottom => y + descent,
    };
    TextBox {
        x0: left,
        y0: baseline - ascent,
        x1: left + width,
        y1: baseline - descent,
    }
}

/// Draws `text` in `color` at size `size` (pixels per em), anchored at
/// `(x, y)`; returns the line box it occupies (ascent to descent, pen start
/// to pen end). Glyph coverage is rendered into a sprite the size of the
/// box and composited source-over, so overlapping ink blends correctly and
/// nothing outside the pixmap is touched.
#[allow(clippy::too_many_arguments)]
pub(crate) fn draw(
    pixmap: &mut Pixmap,
    font: &FontRef<'_>,
    text: &str,
    size: f32,
    markup: Markup,
    color: Color,
    anchor: (f32, f32),
    align: (HAlign, VAlign),
) -> TextBox {
    let bx = measure(font, text, size, markup, anchor, align);
    let scaled = font.as_scaled(PxScale::from(size));
    let baseline = bx.y0 + scaled.ascent();
    let (glyphs, _) = layout(font, text, size, markup);
    // The sprite covers the box plus a margin for overhangs (italic-ish
    // tails, superscripts above the ascent).
    let pad = (0.4 * size).ceil().max(1.0);
    let ox = (bx.x0 - pad).floor();
    let oy = (bx.y0 - pad).floor();
    let sw = (bx.width() + 2.0 * pad).ceil().max(1.0) as u32 + 1;
    let sh = (bx.y1 - bx.y0 + 2.0 * pad).ceil().max(1.0) as u32 + 1;
    let mut coverage = vec![0.0_f32; (sw as usize) * (sh as usize)];
    for g in glyphs {
        let glyph = g.id.with_scale_and_position(
            PxScale::from(g.size),
            point(bx.x0 + g.x - ox, baseline + g.y - oy),
        );
        let Some(outlined) = font.outline_glyph(glyph) else {
            continue; // spaces have no outline
        };
        let b = outlined.px_bounds();
        outlined.draw(|gx, gy, c| {
            let px = b.min.x as i64 + i64::from(gx);
            let py = b.min.y as i64 + i64::from(gy);
            if px >= 0 && py >= 0 && (px as u32) < sw && (py as u32) < sh {
                let i = py as usize * sw as usize + px as usize;
                coverage[i] = (coverage[i] + c).min(1.0);
            }
        });
    }
    let Some(mut sprite) = Pixmap::new(sw, sh) else {
        return bx;
    };
    let (r, g, b, a) = (color.red(), color.green(), color.blue(), color.alpha());
    for (dst, &c) in sprite.pixels_mut().iter_mut().zip(&coverage) {
        let alpha = (c * a * 255.0).round().clamp(0.0, 255.0);
        // Premultiplied: each channel ≤ alpha by construction.
        let ch = |v: f32| (v * alpha).round().clamp(0.0, alpha) as u8;
        if let Some(p) = PremultipliedColorU8::from_rgba(ch(r), ch(g), ch(b), alpha as u8) {
            *dst = p;
        }
    }
    pixmap.draw_pixmap(
        ox as i32,
        oy as i32,
        sprite.as_ref(),
        &PixmapPaint::default(),
        Transform::identity(),
        None,
    );
    bx
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ink(p: PremultipliedColorU8) -> bool {
        p.red() < 200 || p.green() < 200 || p.blue() < 200
    }

    /// Text puts its ink inside the box it reports (with 1 px of
    /// anti-aliasing slack, plus the descender/ascender room the line box
    /// already includes), and a fair share of the box is inked.
    #[test]
    fn ink_lies_inside_the_reported_box() {
        let font = font().unwrap();
        let mut pixmap = Pixmap::new(400, 120).unwrap();
        pixmap.fill(Color::WHITE);
        let bx = draw(
            &mut pixmap,
            &font,
            "Lambert θ_i = 30°",
            32.0,
            Markup::Rich,
            Color::BLACK,
            (200.0, 60.0),
            (HAlign::Center, VAlign::Middle),
        );
        let (mut inside, mut outside) = (0, 0);
        for y in 0..120 {
            for x in 0..400 {
                if ink(pixmap.pixel(x, y).unwrap()) {
                    let (fx, fy) = (x as f32 + 0.5, y as f32 + 0.5);
                    if fx >= bx.x0 - 1.0
                        && fx <= bx.x1 + 1.0
                        && fy >= bx.y0 - 1.0
                        && fy <= bx.y1 + 1.0
                    {
                        inside += 1;
                    } else {
                        outside += 1;
                    }
                }
            }
        }
        assert_eq!(outside, 0, "ink outside {bx:?}");
        let area = (bx.x1 - bx.x0) * (bx.y1 - bx.y0);
        assert!(
            inside as f32 > 0.05 * area,
            "only {inside} ink pixels in {area}"
        );
        // Centred: the box straddles the anchor.
        assert!((bx.x0 + bx.x1 - 400.0).abs() < 1e-3);
    }

    /// Every symbol the diagrams label with exists in the font (glyph 0 is
    /// the "missing" box).
    #[test]
    fn the_font_has_the_lecture_symbols() {
        let font = font().unwrap();
        for c in "θωαφ°½²·≈−NLVRH".chars() {
            assert_ne!(font.glyph_id(c).0, 0, "missing glyph for {c:?}");
        }
    }

    /// Subscript markup is consumed, plain text keeps its underscores.
    #[test]
    fn markup_is_optional() {
        let font = font().unwrap();
        let (rich, _) = layout(&font, "θ_{io}", 20.0, Markup::Rich);
        let (plain, _) = layout(&font, "θ_{io}", 20.0, Markup::Plain);
        assert_eq!(rich.len(), 3);
        assert_eq!(plain.len(), 6);
        assert!(rich[1].size < 20.0 && rich[1].y > 0.0);
    }
}

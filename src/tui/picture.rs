//! Pictures in a terminal: two pixels per cell, the upper half block '▀'
//! with the upper pixel as its foreground and the lower as its background.
//!
//! A cell is about twice as tall as it is wide, so a square image of W×W
//! pixels fills W columns by W/2 rows and looks square. Colours are 24-bit
//! where the terminal announces it (`COLORTERM=truecolor` or `24bit`), else
//! the nearest of xterm's 256 (its 6×6×6 cube and grey ramp).

use crate::lesson::{self, Figure, Overlay};
use crate::render::{Film, RenderSettings, Renderer};
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Color;
use ratatui::widgets::Widget;
use std::collections::HashMap;

/// The symbol of a picture cell.
pub const HALF_BLOCK: &str = "▀";

/// The largest side rendered, in pixels (a very wide terminal).
const MAX_SIDE: usize = 512;

/// How colours reach the terminal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColourMode {
    /// 24-bit RGB.
    TrueColor,
    /// xterm's 256-colour palette.
    Indexed256,
}

impl ColourMode {
    /// From the value of `COLORTERM`: 24-bit only when it says so.
    #[must_use]
    pub fn from_colorterm(value: Option<&str>) -> Self {
        match value.map(str::trim) {
            Some(v) if v.eq_ignore_ascii_case("truecolor") || v.eq_ignore_ascii_case("24bit") => {
                Self::TrueColor
            }
            _ => Self::Indexed256,
        }
    }

    /// The terminal colour for an sRGB pixel.
    #[must_use]
    pub fn color(self, [r, g, b]: [u8; 3]) -> Color {
        match self {
            Self::TrueColor => Color::Rgb(r, g, b),
            Self::Indexed256 => Color::Indexed(xterm256(r, g, b)),
        }
    }
}

/// The levels of xterm's 6×6×6 colour cube (indices 16–231).
const CUBE: [u8; 6] = [0, 95, 135, 175, 215, 255];

/// The index of the cube level nearest to `v`.
fn nearest_level(v: u8) -> usize {
    let mut best = 0;
    for (i, &l) in CUBE.iter().enumerate() {
        if v.abs_diff(l) < v.abs_diff(CUBE[best]) {
            best = i;
        }
    }
    best
}

/// The xterm-256 index nearest to an sRGB colour (squared distance in
/// sRGB): the cube's nearest (per channel, which is exact for a product of
/// levels) or the grey ramp's (232–255: 8, 18, …, 238), whichever is nearer.
#[must_use]
pub fn xterm256(r: u8, g: u8, b: u8) -> u8 {
    let d2 = |c: [u8; 3]| -> u32 {
        [r, g, b]
            .iter()
            .zip(c)
            .map(|(&a, b)| u32::from(a.abs_diff(b)).pow(2))
            .sum()
    };
    let (ri, gi, bi) = (nearest_level(r), nearest_level(g), nearest_level(b));
    let cube = [CUBE[ri], CUBE[gi], CUBE[bi]];
    // The grey nearest to the mean minimises Σ(c − g)² over the ramp.
    let mean = (u32::from(r) + u32::from(g) + u32::from(b)) as f32 / 3.0;
    let k = ((mean - 8.0) / 10.0).round().clamp(0.0, 23.0) as u8;
    let grey = 8 + 10 * k;
    if d2([grey; 3]) < d2(cube) {
        232 + k
    } else {
        (16 + 36 * ri + 6 * gi + bi) as u8
    }
}

/// An image drawn as half blocks from its top-left corner; what does not
/// fit in the area is cut off.
pub struct HalfBlocks<'a> {
    /// sRGB, RGBA (alpha ignored), row-major from the top row.
    pub rgba: &'a [u8],
    pub width: usize,
    pub height: usize,
    pub colour: ColourMode,
}

impl Widget for HalfBlocks<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let Self {
            rgba,
            width,
            height,
            colour,
        } = self;
        let pixel = |x: usize, y: usize| -> Option<[u8; 3]> {
            let i = (y * width + x) * 4;
            rgba.get(i..i + 3).map(|p| [p[0], p[1], p[2]])
        };
        let rows = height.div_ceil(2).min(usize::from(area.height));
        let cols = width.min(usize::from(area.width));
        for cy in 0..rows {
            for cx in 0..cols {
                let (Ok(dx), Ok(dy)) = (u16::try_from(cx), u16::try_from(cy)) else {
                    continue;
                };
                let Some(cell) = buf.cell_mut((area.x + dx, area.y + dy)) else {
                    continue;
                };
                let top = pixel(cx, 2 * cy).map_or(Color::Reset, |p| colour.color(p));
                let bottom = if 2 * cy + 1 < height {
                    pixel(cx, 2 * cy + 1).map_or(Color::Reset, |p| colour.color(p))
                } else {
                    Color::Reset
                };
                cell.set_symbol(HALF_BLOCK).set_fg(top).set_bg(bottom);
            }
        }
    }
}

/// The side in pixels of the largest square picture that fits in `area`
/// (W columns by W/2 rows), even, at most `MAX_SIDE`; 0 if none fits.
#[must_use]
pub fn side_for(area: Rect) -> usize {
    let side = usize::from(area.width)
        .min(2 * usize::from(area.height))
        .min(MAX_SIDE);
    side - side % 2
}

/// A picture's place on the current step: `None` for the step's (or the
/// question's) own figure, else a panel's or choice's label; `Some('>')`
/// for the diagram beside a scene.
pub type Slot = Option<char>;

/// The slot of the diagram a scene step draws beside its picture.
pub const BESIDE: Slot = Some('>');

/// One picture as last rendered.
pub struct Shown {
    /// What was rendered (a choice's figure before [`lesson::untitled`]).
    pub origin: Figure,
    pub untitled: bool,
    /// The arrows drawn over a scene: as the lesson gives them, and as
    /// strokes of this picture.
    pub overlays: Vec<Overlay>,
    pub strokes: Vec<Stroke>,
    /// The side, in pixels.
    pub side: usize,
    /// The exposure `rgba` was encoded at.
    pub exposure: f32,
    film: Film,
    /// sRGB, RGBA, `side`×`side`.
    pub rgba: Vec<u8>,
}

/// The current step's pictures and the renderer that makes them: a figure
/// is rendered again only when it or its size changed.
pub struct Pictures {
    renderer: Renderer,
    /// The step these pictures belong to.
    position: (usize, usize),
    shown: HashMap<Slot, Shown>,
    /// A figure that could not be drawn, with its size and why.
    errors: HashMap<Slot, (Figure, usize, String)>,
    /// Where each picture was drawn in the last frame.
    areas: HashMap<Slot, Rect>,
    renders: u64,
}

impl Default for Pictures {
    fn default() -> Self {
        Self {
            renderer: Renderer::new(),
            position: (usize::MAX, usize::MAX),
            shown: HashMap::new(),
            errors: HashMap::new(),
            areas: HashMap::new(),
            renders: 0,
        }
    }
}

impl Pictures {
    /// Forgets the pictures of other steps.
    pub fn at(&mut self, position: (usize, usize)) {
        if self.position != position {
            self.position = position;
            self.shown.clear();
            self.errors.clear();
        }
        self.areas.clear();
    }

    /// How many pictures were rendered so far.
    #[must_use]
    pub fn renders(&self) -> u64 {
        self.renders
    }

    /// Where `slot` was drawn in the last frame.
    #[must_use]
    pub fn area(&self, slot: Slot) -> Option<Rect> {
        self.areas.get(&slot).copied()
    }

    /// The picture last drawn in `slot`.
    #[must_use]
    pub fn shown(&self, slot: Slot) -> Option<&Shown> {
        self.shown.get(&slot)
    }

    /// Notes that `slot` was drawn at `area`.
    pub fn drawn(&mut self, slot: Slot, area: Rect) {
        self.areas.insert(slot, area);
    }

    /// `figure` at `side`×`side` pixels (without its default title if
    /// `untitled`; a scene with its `overlays`' arrows drawn over it),
    /// encoded at `exposure`: rendered only if the figure or the size
    /// changed, re-encoded only if the exposure did.
    pub fn get(
        &mut self,
        slot: Slot,
        figure: &Figure,
        untitled: bool,
        overlays: &[Overlay],
        side: usize,
        exposure: f32,
    ) -> Result<&Shown, String> {
        if let Some((f, s, e)) = self.errors.get(&slot)
            && f == figure
            && *s == side
        {
            return Err(e.clone());
        }
        let current = self.shown.get(&slot).is_some_and(|p| {
            p.side == side
                && p.untitled == untitled
                && p.overlays == overlays
                && &p.origin == figure
        });
        if !current {
            let drawn = if untitled {
                lesson::untitled(figure)
            } else {
                figure.clone()
            };
            self.renders += 1;
            let film = match lesson::render_figure(
                &drawn,
                &RenderSettings::new(side, side),
                &mut self.renderer,
            ) {
                Ok(f) => f,
                Err(e) => {
                    self.shown.remove(&slot);
                    self.errors.insert(slot, (figure.clone(), side, e.clone()));
                    return Err(e);
                }
            };
            self.errors.remove(&slot);
            let strokes = match &drawn {
                Figure::Scene(scene) => arrow_strokes(scene, overlays, side),
                Figure::Diagram { .. } => Vec::new(),
            };
            let rgba = encode(&film, exposure, &strokes);
            self.shown.insert(
                slot,
                Shown {
                    origin: figure.clone(),
                    untitled,
                    overlays: overlays.to_vec(),
                    strokes,
                    side,
                    exposure,
                    film,
                    rgba,
                },
            );
        }
        let Some(p) = self.shown.get_mut(&slot) else {
            return Err("the picture was not kept".into());
        };
        if p.exposure != exposure {
            p.rgba = encode(&p.film, exposure, &p.strokes);
            p.exposure = exposure;
        }
        Ok(p)
    }
}

/// The colour of the arrow for `label` (N, L, V, R, H), as on the slides
/// and in the window.
#[must_use]
pub fn arrow_colour(label: char) -> [u8; 3] {
    match label {
        'N' => [242, 242, 242],
        'L' => [255, 191, 26],
        'V' => [89, 179, 255],
        'R' => [255, 89, 89],
        _ => [102, 230, 115],
    }
}

/// One straight stroke of an arrow, in pixels of the picture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stroke {
    pub rgb: [u8; 3],
    pub from: (f32, f32),
    pub to: (f32, f32),
}

/// The lecture's vectors N, L, V, R and H (of the first light) at each
/// overlay's point of `scene`, as strokes of a `side`² picture: each a
/// shaft and a small head, no label (at a terminal's few pixels a letter
/// would hide the arrows; the step's text names the colours instead).
#[must_use]
pub fn arrow_strokes(
    scene: &crate::render::Scene,
    overlays: &[Overlay],
    side: usize,
) -> Vec<Stroke> {
    let mut out = Vec::new();
    let w = side as f32;
    // The head: a sixth of a small picture, at most 6 pixels.
    let head = (w / 16.0).clamp(2.0, 6.0);
    for Overlay::Vectors { x, y } in overlays {
        let Some(ins) = crate::render::inspect(scene, f64::from(*x), f64::from(*y)) else {
            continue;
        };
        let extent = ins.extent;
        let to_px = |(vx, vy): (f64, f64)| {
            (
                ((vx + extent) / (2.0 * extent)) as f32 * w,
                ((extent - vy) / (2.0 * extent)) as f32 * w,
            )
        };
        let origin = to_px(ins.at);
        for label in ['N', 'L', 'V', 'R', 'H'] {
            let Some(tip) = ins.arrow(label, 0).and_then(|a| a.tip) else {
                continue;
            };
            let tip = to_px(tip);
            let rgb = arrow_colour(label);
            out.push(Stroke {
                rgb,
                from: origin,
                to: tip,
            });
            let (dx, dy) = (tip.0 - origin.0, tip.1 - origin.1);
            let l = dx.hypot(dy);
            if l > 2.0 * head {
                let (ux, uy) = (dx / l, dy / l);
                for a in [-0.5f32, 0.5] {
                    let (c, sn) = (a.cos(), a.sin());
                    let (bx, by) = (ux * c - uy * sn, ux * sn + uy * c);
                    out.push(Stroke {
                        rgb,
                        from: tip,
                        to: (tip.0 - head * bx, tip.1 - head * by),
                    });
                }
            }
        }
    }
    out
}

/// `film` encoded as sRGB at `exposure`, the strokes drawn over it one
/// pixel wide (after the exposure: arrows are not light).
#[must_use]
pub fn encode(film: &Film, exposure: f32, strokes: &[Stroke]) -> Vec<u8> {
    let mut rgba = film.to_srgb8_rgba_exposed(exposure);
    let (w, h) = (film.width(), film.height());
    for s in strokes {
        let (dx, dy) = (s.to.0 - s.from.0, s.to.1 - s.from.1);
        let n = dx.abs().max(dy.abs()).ceil().max(1.0) as usize;
        for k in 0..=n {
            let t = k as f32 / n as f32;
            let (x, y) = (s.from.0 + t * dx, s.from.1 + t * dy);
            if x < 0.0 || y < 0.0 {
                continue;
            }
            let (x, y) = (x as usize, y as usize);
            if x < w && y < h {
                let i = (y * w + x) * 4;
                rgba[i..i + 3].copy_from_slice(&s.rgb);
            }
        }
    }
    rgba
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colorterm_decides_the_colour_mode() {
        assert_eq!(
            ColourMode::from_colorterm(Some("truecolor")),
            ColourMode::TrueColor
        );
        assert_eq!(
            ColourMode::from_colorterm(Some("24bit")),
            ColourMode::TrueColor
        );
        assert_eq!(
            ColourMode::from_colorterm(Some("TrueColor")),
            ColourMode::TrueColor
        );
        assert_eq!(ColourMode::from_colorterm(None), ColourMode::Indexed256);
        assert_eq!(
            ColourMode::from_colorterm(Some("yes")),
            ColourMode::Indexed256
        );
    }

    #[test]
    fn palette_colours_map_to_themselves() {
        for (ri, &r) in CUBE.iter().enumerate() {
            for (gi, &g) in CUBE.iter().enumerate() {
                for (bi, &b) in CUBE.iter().enumerate() {
                    let want = (16 + 36 * ri + 6 * gi + bi) as u8;
                    let got = xterm256(r, g, b);
                    // Black and white are in the cube and (nearly) on the ramp:
                    // the cube's exact match wins.
                    assert_eq!(got, want, "({r}, {g}, {b})");
                }
            }
        }
        for k in 0..24u8 {
            let v = 8 + 10 * k;
            assert_eq!(xterm256(v, v, v), 232 + k, "grey {v}");
        }
    }

    #[test]
    fn nearest_colour_wins() {
        // Pure-ish red goes to the cube's red, a mid grey to the ramp.
        assert_eq!(xterm256(250, 10, 5), 16 + 36 * 5);
        assert_eq!(xterm256(127, 129, 128), 232 + 12);
        // Between two cube levels (95 and 135) the nearer one is taken.
        assert_eq!(xterm256(100, 0, 0), 16 + 36);
        assert_eq!(xterm256(130, 0, 0), 16 + 72);
    }

    #[test]
    fn half_blocks_put_two_pixels_in_a_cell() {
        // 2×3 pixels: rows 0 and 1 share the first cell row; row 2 is the
        // top of the second, whose bottom is empty.
        let px = |r: u8| [r, 0, 0, 255];
        let rgba: Vec<u8> = [px(1), px(2), px(3), px(4), px(5), px(6)].concat();
        let mut buf = Buffer::empty(Rect::new(0, 0, 4, 4));
        HalfBlocks {
            rgba: &rgba,
            width: 2,
            height: 3,
            colour: ColourMode::TrueColor,
        }
        .render(Rect::new(1, 1, 3, 3), &mut buf);
        let c = &buf[(1, 1)];
        assert_eq!(c.symbol(), HALF_BLOCK);
        assert_eq!((c.fg, c.bg), (Color::Rgb(1, 0, 0), Color::Rgb(3, 0, 0)));
        let c = &buf[(2, 1)];
        assert_eq!((c.fg, c.bg), (Color::Rgb(2, 0, 0), Color::Rgb(4, 0, 0)));
        let c = &buf[(1, 2)];
        assert_eq!((c.fg, c.bg), (Color::Rgb(5, 0, 0), Color::Reset));
        assert_eq!(buf[(3, 1)].symbol(), " ", "nothing drawn past the image");
        assert_eq!(buf[(1, 3)].symbol(), " ");
    }

    #[test]
    fn squares_fit_the_cells() {
        assert_eq!(side_for(Rect::new(0, 0, 80, 20)), 40);
        assert_eq!(side_for(Rect::new(0, 0, 31, 40)), 30);
        assert_eq!(side_for(Rect::new(0, 0, 0, 10)), 0);
        assert_eq!(side_for(Rect::new(0, 0, 2000, 2000)), MAX_SIDE);
    }

    #[test]
    fn renders_only_when_the_figure_or_size_changes() {
        let mut p = Pictures::default();
        p.at((0, 0));
        let a = Figure::Scene(crate::render::Scene::default());
        let mut b = crate::render::Scene::default();
        b.material.kd = 0.1;
        let b = Figure::Scene(b);
        assert!(p.get(None, &a, false, &[], 16, 1.0).is_ok());
        assert!(p.get(None, &a, false, &[], 16, 1.0).is_ok());
        assert_eq!(p.renders(), 1);
        let bright = p
            .get(None, &a, false, &[], 16, 2.0)
            .expect("drawn")
            .rgba
            .clone();
        assert_eq!(p.renders(), 1, "a new exposure only re-encodes");
        assert_ne!(
            bright,
            p.get(None, &a, false, &[], 16, 1.0).expect("drawn").rgba
        );
        assert!(p.get(None, &a, false, &[], 20, 1.0).is_ok());
        assert_eq!(p.renders(), 2);
        assert!(p.get(None, &b, false, &[], 20, 1.0).is_ok());
        assert_eq!(p.renders(), 3);
        p.at((0, 1));
        assert!(p.get(None, &b, false, &[], 20, 1.0).is_ok());
        assert_eq!(p.renders(), 4, "another step starts afresh");
    }
}

//! A terminal screen as a picture: reads a tmux capture with its colours
//! (`tmux capture-pane -e -p -N`, text with SGR escapes) and draws it to a
//! PNG, one cell of 10×20 pixels per character.
//!
//! ```text
//! cargo run --example ansi_png -- CAPTURE.txt OUT.png [COLS ROWS]
//! ```
//!
//! - Colours: the 16 ANSI colours (30–37, 90–97 and the backgrounds),
//!   xterm's 256 (`38;5;n`, `48;5;n`) and 24-bit (`38;2;r;g;b`,
//!   `48;2;r;g;b`, also with colons); bold, dim, italic, underline and
//!   reverse video.
//! - The half blocks '▀' and '▄' (and '█') are drawn as exact colour
//!   blocks, each half 10×10 pixels, so a picture the terminal lab drew as
//!   half-block cells comes out pixel for pixel (each of its pixels a 10×10
//!   square).
//! - Other characters are drawn with Hack (egui's monospace font, from
//!   `epaint_default_fonts`), falling back to Ubuntu Light, then to a
//!   hollow box for a character neither has.
//!
//! The screen is `COLS`×`ROWS` cells if given, else as wide as the longest
//! line and as tall as the capture; the terminal's own colours (those
//! escapes leave as "default") are a dark theme's.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use image::{Rgb, RgbImage};
use std::process::ExitCode;

/// A cell's size in pixels: twice as tall as wide, like a terminal's.
const CELL_W: u32 = 10;
const CELL_H: u32 = 20;

/// The terminal's default colours (a dark theme).
const DEFAULT_FG: [u8; 3] = [220, 220, 220];
const DEFAULT_BG: [u8; 3] = [24, 24, 28];

/// xterm's first 16 colours.
const ANSI: [[u8; 3]; 16] = [
    [0, 0, 0],
    [205, 0, 0],
    [0, 205, 0],
    [205, 205, 0],
    [0, 0, 238],
    [205, 0, 205],
    [0, 205, 205],
    [229, 229, 229],
    [127, 127, 127],
    [255, 0, 0],
    [0, 255, 0],
    [255, 255, 0],
    [92, 92, 255],
    [255, 0, 255],
    [0, 255, 255],
    [255, 255, 255],
];

/// The levels of xterm's 6×6×6 colour cube (indices 16–231).
const CUBE: [u8; 6] = [0, 95, 135, 175, 215, 255];

/// xterm's colour `i` of 256.
fn xterm(i: u8) -> [u8; 3] {
    match i {
        0..=15 => ANSI[usize::from(i)],
        16..=231 => {
            let k = i - 16;
            [
                CUBE[usize::from(k / 36)],
                CUBE[usize::from(k / 6 % 6)],
                CUBE[usize::from(k % 6)],
            ]
        }
        _ => [8 + 10 * (i - 232); 3],
    }
}

/// The attributes characters are written with; `None` colours are the
/// terminal's default.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Pen {
    fg: Option<[u8; 3]>,
    bg: Option<[u8; 3]>,
    bold: bool,
    dim: bool,
    italic: bool,
    underline: bool,
    reverse: bool,
}

impl Pen {
    /// The colours a cell is painted with: (foreground, background).
    fn colours(&self) -> ([u8; 3], [u8; 3]) {
        let (mut fg, mut bg) = (self.fg.unwrap_or(DEFAULT_FG), self.bg.unwrap_or(DEFAULT_BG));
        if self.reverse {
            std::mem::swap(&mut fg, &mut bg);
        }
        if self.dim {
            fg = mix(fg, bg, 0.45);
        }
        (fg, bg)
    }

    /// Applies one SGR sequence's parameters (`1;38;2;10;20;30` as
    /// groups split at ';', each group split at ':').
    fn apply(&mut self, params: &str) {
        let groups: Vec<Vec<u16>> = params
            .split(';')
            .map(|g| g.split(':').map(|p| p.parse().unwrap_or(0)).collect())
            .collect();
        let mut i = 0;
        while i < groups.len() {
            let g = &groups[i];
            let code = g.first().copied().unwrap_or(0);
            i += 1;
            match code {
                0 => *self = Self::default(),
                1 => self.bold = true,
                2 => self.dim = true,
                3 => self.italic = true,
                4 => self.underline = true,
                7 => self.reverse = true,
                22 => (self.bold, self.dim) = (false, false),
                23 => self.italic = false,
                24 => self.underline = false,
                27 => self.reverse = false,
                30..=37 => self.fg = Some(ANSI[usize::from(code - 30)]),
                40..=47 => self.bg = Some(ANSI[usize::from(code - 40)]),
                90..=97 => self.fg = Some(ANSI[usize::from(code - 90 + 8)]),
                100..=107 => self.bg = Some(ANSI[usize::from(code - 100 + 8)]),
                39 => self.fg = None,
                49 => self.bg = None,
                38 | 48 => {
                    // Either `38:2:r:g:b` (or `38:2::r:g:b`) in one group or
                    // `38;2;r;g;b` over several.
                    let rest: Vec<u16> = if g.len() > 1 {
                        g[1..].to_vec()
                    } else {
                        let kind = groups.get(i).and_then(|g| g.first()).copied();
                        let n = if kind == Some(5) { 2 } else { 4 };
                        let taken: Vec<u16> = groups
                            .iter()
                            .skip(i)
                            .take(n)
                            .map(|g| g.first().copied().unwrap_or(0))
                            .collect();
                        i += taken.len();
                        taken
                    };
                    let colour = match rest.as_slice() {
                        [5, n, ..] => Some(xterm(byte(*n))),
                        [2, _, r, g, b] | [2, r, g, b] => Some([byte(*r), byte(*g), byte(*b)]),
                        _ => None,
                    };
                    if let Some(c) = colour {
                        if code == 38 {
                            self.fg = Some(c);
                        } else {
                            self.bg = Some(c);
                        }
                    }
                }
                _ => {}
            }
        }
    }
}

fn byte(v: u16) -> u8 {
    u8::try_from(v).unwrap_or(u8::MAX)
}

/// `a` moved toward `b` by `t` (0: `a`, 1: `b`).
fn mix(a: [u8; 3], b: [u8; 3], t: f32) -> [u8; 3] {
    let mut out = [0; 3];
    for ((o, &x), &y) in out.iter_mut().zip(&a).zip(&b) {
        *o = (f32::from(x) + (f32::from(y) - f32::from(x)) * t).round() as u8;
    }
    out
}

/// One cell of the screen: a character (`None`: the right half of a wide
/// character to its left) and its pen.
#[derive(Debug, Clone, Copy)]
struct Cell {
    ch: Option<char>,
    pen: Pen,
}

/// The capture as rows of cells.
fn parse(text: &str) -> Vec<Vec<Cell>> {
    let mut rows: Vec<Vec<Cell>> = vec![Vec::new()];
    let mut pen = Pen::default();
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        let row = rows.last_mut().expect("there is always a row");
        match c {
            '\x1b' => match chars.next() {
                Some('[') => {
                    let mut params = String::new();
                    for p in chars.by_ref() {
                        if ('\x40'..='\x7e').contains(&p) {
                            if p == 'm' {
                                pen.apply(&params);
                            }
                            break;
                        }
                        params.push(p);
                    }
                }
                // An OSC (a title, a hyperlink): up to BEL or ESC '\'.
                Some(']') => {
                    while let Some(p) = chars.next() {
                        if p == '\x07' {
                            break;
                        }
                        if p == '\x1b' {
                            chars.next();
                            break;
                        }
                    }
                }
                Some('(' | ')') => {
                    chars.next();
                }
                _ => {}
            },
            '\n' => rows.push(Vec::new()),
            '\t' => {
                let to = (row.len() / 8 + 1) * 8;
                row.resize(to, Cell { ch: Some(' '), pen });
            }
            c if c.is_control() => {}
            c => {
                let width = ratatui::text::Span::raw(c.to_string()).width();
                if width == 0 {
                    continue;
                }
                row.push(Cell { ch: Some(c), pen });
                if width == 2 {
                    row.push(Cell { ch: None, pen });
                }
            }
        }
    }
    // The capture's last line ends with a newline: no row after it.
    if rows.last().is_some_and(Vec::is_empty) {
        rows.pop();
    }
    rows
}

/// The fonts glyphs are drawn with, in order of preference.
struct Fonts {
    fonts: Vec<FontRef<'static>>,
    scale: PxScale,
}

impl Fonts {
    fn new() -> Result<Self, String> {
        let fonts = [
            epaint_default_fonts::HACK_REGULAR,
            epaint_default_fonts::UBUNTU_LIGHT,
        ]
        .into_iter()
        .map(|data| FontRef::try_from_slice(data).map_err(|e| e.to_string()))
        .collect::<Result<Vec<_>, _>>()?;
        // A scale at which Hack's advance is one cell's width.
        let hack = &fonts[0];
        let advance = hack.h_advance_unscaled(hack.glyph_id('M'));
        let px = CELL_W as f32 * hack.height_unscaled() / advance;
        Ok(Self {
            fonts,
            scale: PxScale::from(px),
        })
    }
}

/// A PNG image being painted.
struct Canvas {
    img: RgbImage,
}

impl Canvas {
    fn fill(&mut self, x0: u32, y0: u32, w: u32, h: u32, c: [u8; 3]) {
        for y in y0..(y0 + h).min(self.img.height()) {
            for x in x0..(x0 + w).min(self.img.width()) {
                self.img.put_pixel(x, y, Rgb(c));
            }
        }
    }

    fn blend(&mut self, x: i64, y: i64, c: [u8; 3], coverage: f32) {
        let (Ok(x), Ok(y)) = (u32::try_from(x), u32::try_from(y)) else {
            return;
        };
        if x >= self.img.width() || y >= self.img.height() || coverage <= 0.0 {
            return;
        }
        let under = self.img.get_pixel(x, y).0;
        self.img
            .put_pixel(x, y, Rgb(mix(under, c, coverage.min(1.0))));
    }

    /// Draws `ch` in the cell at (`x0`, `y0`) pixels: a hollow box if no
    /// font has it.
    fn glyph(&mut self, fonts: &Fonts, ch: char, (x0, y0): (u32, u32), fg: [u8; 3], pen: &Pen) {
        let Some(font) = fonts.fonts.iter().find(|f| f.glyph_id(ch).0 != 0) else {
            let (w, h) = (CELL_W - 4, CELL_H - 8);
            let (x, y) = (x0 + 2, y0 + 4);
            self.fill(x, y, w, 1, fg);
            self.fill(x, y + h - 1, w, 1, fg);
            self.fill(x, y, 1, h, fg);
            self.fill(x + w - 1, y, 1, h, fg);
            return;
        };
        let scaled = font.as_scaled(fonts.scale);
        let height = scaled.ascent() - scaled.descent();
        let baseline = y0 as f32 + (CELL_H as f32 - height) / 2.0 + scaled.ascent();
        // A glyph narrower or wider than the cell (another font's) is centred.
        let advance = scaled.h_advance(font.glyph_id(ch));
        let left = x0 as f32 + (CELL_W as f32 - advance) / 2.0;
        let glyph = font
            .glyph_id(ch)
            .with_scale_and_position(fonts.scale, point(left, baseline));
        let Some(outlined) = font.outline_glyph(glyph) else {
            return;
        };
        let bounds = outlined.px_bounds();
        let strikes: &[i64] = if pen.bold { &[0, 1] } else { &[0] };
        outlined.draw(|gx, gy, coverage| {
            let y = bounds.min.y + gy as f32;
            // Italics: sheared by a fifth of the height above the baseline.
            let shear = if pen.italic {
                ((baseline - y) * 0.2).round() as i64
            } else {
                0
            };
            let x = bounds.min.x as i64 + i64::from(gx) + shear;
            for dx in strikes {
                self.blend(x + dx, y as i64, fg, coverage);
            }
        });
    }
}

fn draw(rows: &[Vec<Cell>], cols: usize, lines: usize) -> Result<RgbImage, String> {
    let fonts = Fonts::new()?;
    let (w, h) = (
        u32::try_from(cols).map_err(|e| e.to_string())? * CELL_W,
        u32::try_from(lines).map_err(|e| e.to_string())? * CELL_H,
    );
    let mut canvas = Canvas {
        img: RgbImage::from_pixel(w.max(1), h.max(1), Rgb(DEFAULT_BG)),
    };
    let half = CELL_H / 2;
    for (r, row) in rows.iter().take(lines).enumerate() {
        for (c, cell) in row.iter().take(cols).enumerate() {
            let Some(ch) = cell.ch else { continue };
            let (x0, y0) = (c as u32 * CELL_W, r as u32 * CELL_H);
            let (fg, bg) = cell.pen.colours();
            match ch {
                '▀' => {
                    canvas.fill(x0, y0, CELL_W, half, fg);
                    canvas.fill(x0, y0 + half, CELL_W, half, bg);
                }
                '▄' => {
                    canvas.fill(x0, y0, CELL_W, half, bg);
                    canvas.fill(x0, y0 + half, CELL_W, half, fg);
                }
                '█' => canvas.fill(x0, y0, CELL_W, CELL_H, fg),
                _ => {
                    let wide = row.get(c + 1).is_some_and(|n| n.ch.is_none());
                    let cell_w = if wide { 2 * CELL_W } else { CELL_W };
                    canvas.fill(x0, y0, cell_w, CELL_H, bg);
                    if ch != ' ' {
                        canvas.glyph(&fonts, ch, (x0, y0), fg, &cell.pen);
                    }
                }
            }
            if cell.pen.underline {
                canvas.fill(x0, y0 + CELL_H - 3, CELL_W, 1, fg);
            }
        }
    }
    Ok(canvas.img)
}

fn run(args: &[String]) -> Result<String, String> {
    let (input, output, size) = match args {
        [i, o] => (i, o, None),
        [i, o, c, r] => {
            let n = |s: &String| {
                s.parse::<usize>()
                    .map_err(|_| format!("expected a number of cells, got '{s}'"))
            };
            (i, o, Some((n(c)?, n(r)?)))
        }
        _ => return Err("usage: ansi_png CAPTURE.txt OUT.png [COLS ROWS]".into()),
    };
    let text = std::fs::read_to_string(input).map_err(|e| format!("cannot read '{input}': {e}"))?;
    let rows = parse(&text);
    let (cols, lines) =
        size.unwrap_or_else(|| (rows.iter().map(Vec::len).max().unwrap_or(0), rows.len()));
    let img = draw(&rows, cols, lines)?;
    img.save(output)
        .map_err(|e| format!("cannot write '{output}': {e}"))?;
    Ok(format!(
        "wrote {output}: {cols}×{lines} cells, {}×{} pixels",
        img.width(),
        img.height()
    ))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(msg) => {
            println!("{msg}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("ansi_png: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sgr_colours_in_every_form() {
        let rows = parse("\x1b[38;2;1;2;3;48;5;196mA\x1b[38:2::4:5:6;1mB\x1b[0;7;31mC\x1b[mD\n");
        assert_eq!(rows.len(), 1);
        let r = &rows[0];
        assert_eq!(r[0].pen.fg, Some([1, 2, 3]));
        assert_eq!(r[0].pen.bg, Some([255, 0, 0]));
        assert_eq!(r[1].pen.fg, Some([4, 5, 6]));
        assert!(r[1].pen.bold);
        assert_eq!(r[1].pen.bg, Some([255, 0, 0]), "kept until reset");
        assert_eq!(r[2].pen.colours(), (DEFAULT_BG, ANSI[1]), "reversed");
        assert_eq!(r[3].pen, Pen::default());
    }

    #[test]
    fn half_blocks_are_exact_blocks() {
        let rows = parse("\x1b[38;2;10;20;30;48;2;40;50;60m▀\x1b[0m▄\n");
        let img = draw(&rows, 2, 1).expect("draws");
        assert_eq!(img.get_pixel(0, 0).0, [10, 20, 30]);
        assert_eq!(img.get_pixel(CELL_W - 1, CELL_H / 2 - 1).0, [10, 20, 30]);
        assert_eq!(img.get_pixel(0, CELL_H / 2).0, [40, 50, 60]);
        assert_eq!(img.get_pixel(CELL_W, 0).0, DEFAULT_BG);
        assert_eq!(img.get_pixel(CELL_W, CELL_H - 1).0, DEFAULT_FG);
    }
}

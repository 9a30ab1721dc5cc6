//! The linear-float film every render lands in, and its encodings.
//!
//! The film holds linear radiance, unclamped. Error metrics are taken here;
//! sRGB encoding happens once, at the boundary to 8-bit pixels.

use std::io::Write;
use std::path::Path;

/// A W×H image of linear RGB radiance, row-major, row 0 at the top.
#[derive(Debug)]
pub struct Film {
    width: usize,
    height: usize,
    pixels: Vec<[f32; 3]>,
    /// Who wrote the pixels last, if a renderer did and nothing has
    /// touched them since: see [`Film::stamp`]. 0: unknown.
    stamp: u64,
}

/// A copy is a different film: its stamp is not copied, so no renderer
/// takes it for the one it wrote.
impl Clone for Film {
    fn clone(&self) -> Self {
        Self {
            width: self.width,
            height: self.height,
            pixels: self.pixels.clone(),
            stamp: 0,
        }
    }
}

/// Films are equal when their pixels are (the stamp is bookkeeping).
impl PartialEq for Film {
    fn eq(&self, other: &Self) -> bool {
        (self.width, self.height) == (other.width, other.height) && self.pixels == other.pixels
    }
}

/// Stamps unique over the process (0 is never one).
static NEXT_STAMP: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

/// Why a film could not be written.
#[derive(Debug, thiserror::Error)]
pub enum FilmError {
    /// The file name's extension names no format the lab writes.
    #[error("cannot tell the format of '{0}': expected a name ending in .png, .pfm or .exr")]
    UnknownFormat(String),
    /// The file could not be created or written.
    #[error("cannot write '{path}': {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// The image encoder failed.
    #[error("cannot encode '{path}': {source}")]
    Encode {
        path: String,
        #[source]
        source: image::ImageError,
    },
}

/// The formats a film is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FilmFormat {
    /// 8-bit sRGB PNG, values clamped to [0, 1], opaque.
    Png,
    /// Portable Float Map: linear RGB float32.
    Pfm,
    /// OpenEXR: linear RGB float32.
    Exr,
}

impl FilmFormat {
    /// The format named by a path's extension (case-insensitive).
    #[must_use]
    pub fn from_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "png" => Some(Self::Png),
            "pfm" => Some(Self::Pfm),
            "exr" => Some(Self::Exr),
            _ => None,
        }
    }
}

impl Film {
    /// A black film. Both sides must be ≥ 1.
    #[must_use]
    pub fn new(width: usize, height: usize) -> Self {
        assert!(width > 0 && height > 0, "a film has at least one pixel");
        Self {
            width,
            height,
            pixels: vec![[0.0; 3]; width * height],
            stamp: 0,
        }
    }

    /// Resizes in place, reusing the allocation when it is large enough
    /// (the same size keeps the pixels, and the stamp, as they are).
    pub fn resize(&mut self, width: usize, height: usize) {
        assert!(width > 0 && height > 0, "a film has at least one pixel");
        if (width, height) != (self.width, self.height) {
            self.stamp = 0;
        }
        self.width = width;
        self.height = height;
        self.pixels.resize(width * height, [0.0; 3]);
    }

    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// The pixel in column `i`, row `j` (row 0 at the top).
    #[must_use]
    pub fn get(&self, i: usize, j: usize) -> [f32; 3] {
        self.pixels[j * self.width + i]
    }

    /// Sets the pixel in column `i`, row `j`.
    pub fn set(&mut self, i: usize, j: usize, rgb: [f32; 3]) {
        self.stamp = 0;
        self.pixels[j * self.width + i] = rgb;
    }

    /// All pixels, row-major from the top row.
    #[must_use]
    pub fn pixels(&self) -> &[[f32; 3]] {
        &self.pixels
    }

    /// All pixels, mutable, row-major from the top row.
    pub fn pixels_mut(&mut self) -> &mut [[f32; 3]] {
        self.stamp = 0;
        &mut self.pixels
    }

    /// The stamp a renderer left on the film with [`Film::new_stamp`]: the
    /// same value as long as no pixel has been open to change since (any
    /// `set`, `pixels_mut` or resize to another size clears it, and a
    /// clone starts without one). So a renderer that finds
    /// its own stamp knows the pixels are its last frame's, and may
    /// rewrite only those that change.
    #[must_use]
    pub fn stamp(&self) -> u64 {
        self.stamp
    }

    /// Marks the film as written by whoever keeps the returned stamp (a
    /// value no other film or call gets).
    pub fn new_stamp(&mut self) -> u64 {
        self.stamp = NEXT_STAMP.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.stamp
    }

    /// 8-bit sRGB, RGBA with alpha 255, row-major from the top row.
    #[must_use]
    pub fn to_srgb8_rgba(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.pixels.len() * 4);
        for p in &self.pixels {
            out.extend_from_slice(&[srgb8(p[0]), srgb8(p[1]), srgb8(p[2]), 255]);
        }
        out
    }

    /// [`Self::to_srgb8_rgba`] of the radiance times `exposure` (clamped to
    /// [0, 1] after the scaling, not tone-mapped); exposure 1 is exactly
    /// [`Self::to_srgb8_rgba`].
    #[must_use]
    pub fn to_srgb8_rgba_exposed(&self, exposure: f32) -> Vec<u8> {
        if exposure == 1.0 {
            return self.to_srgb8_rgba();
        }
        let mut out = Vec::with_capacity(self.pixels.len() * 4);
        for p in &self.pixels {
            out.extend_from_slice(&[
                srgb8(p[0] * exposure),
                srgb8(p[1] * exposure),
                srgb8(p[2] * exposure),
                255,
            ]);
        }
        out
    }

    /// The film as an opaque 8-bit sRGB pixmap, to draw on (labels,
    /// overlays); `None` for an empty film.
    #[must_use]
    pub fn to_pixmap(&self) -> Option<tiny_skia::Pixmap> {
        let size = tiny_skia::IntSize::from_wh(
            u32::try_from(self.width).ok()?,
            u32::try_from(self.height).ok()?,
        )?;
        tiny_skia::Pixmap::from_vec(self.to_srgb8_rgba(), size)
    }

    /// An opaque pixmap (a diagram, or a film drawn on) as a linear film:
    /// its sRGB values decoded.
    #[must_use]
    pub fn from_pixmap(p: &tiny_skia::Pixmap) -> Film {
        let mut film = Film::new(p.width() as usize, p.height() as usize);
        let d = |k: u8| srgb_decode(f64::from(k) / 255.0) as f32;
        for (out, px) in film.pixels.iter_mut().zip(p.pixels()) {
            let c = px.demultiply();
            *out = [d(c.red()), d(c.green()), d(c.blue())];
        }
        film
    }

    /// 8-bit sRGB, RGB, row-major from the top row.
    #[must_use]
    pub fn to_srgb8_rgb(&self) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|p| [srgb8(p[0]), srgb8(p[1]), srgb8(p[2])])
            .collect()
    }

    /// Writes the film in the format its extension names.
    pub fn write(&self, path: &Path) -> Result<(), FilmError> {
        let shown = path.display().to_string();
        let format =
            FilmFormat::from_path(path).ok_or_else(|| FilmError::UnknownFormat(shown.clone()))?;
        self.write_as(path, format)
    }

    /// Writes the film in a given format.
    pub fn write_as(&self, path: &Path, format: FilmFormat) -> Result<(), FilmError> {
        let shown = path.display().to_string();
        let io = |source| FilmError::Io {
            path: shown.clone(),
            source,
        };
        let (w, h) = (self.width as u32, self.height as u32);
        match format {
            FilmFormat::Pfm => {
                let file = std::fs::File::create(path).map_err(io)?;
                let mut out = std::io::BufWriter::new(file);
                out.write_all(&self.to_pfm()).map_err(io)?;
                out.flush().map_err(io)
            }
            FilmFormat::Png => {
                let img = image::RgbImage::from_raw(w, h, self.to_srgb8_rgb())
                    .expect("buffer size matches the film");
                img.save_with_format(path, image::ImageFormat::Png)
                    .map_err(|e| image_error(e, &shown))
            }
            FilmFormat::Exr => {
                let data: Vec<f32> = self.pixels.iter().flatten().copied().collect();
                let img =
                    image::Rgb32FImage::from_raw(w, h, data).expect("buffer size matches the film");
                img.save_with_format(path, image::ImageFormat::OpenExr)
                    .map_err(|e| image_error(e, &shown))
            }
        }
    }

    /// The film as a Portable Float Map: header `PF\nW H\n-1\n`, then
    /// little-endian RGB float32 with rows from the bottom to the top, as the
    /// format defines.
    #[must_use]
    pub fn to_pfm(&self) -> Vec<u8> {
        let mut out = format!("PF\n{} {}\n-1\n", self.width, self.height).into_bytes();
        out.reserve(self.pixels.len() * 12);
        for row in self.pixels.chunks_exact(self.width).rev() {
            for p in row {
                for c in p {
                    out.extend_from_slice(&c.to_le_bytes());
                }
            }
        }
        out
    }

    /// Reads a Portable Float Map (colour `PF` or grey `Pf`, either byte
    /// order). Returns `None` for anything malformed.
    #[must_use]
    pub fn from_pfm(bytes: &[u8]) -> Option<Self> {
        let mut fields = Vec::new();
        let mut pos = 0;
        // Three whitespace-separated header tokens after the magic, then one
        // whitespace byte before the data.
        while fields.len() < 4 {
            while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
                pos += 1;
            }
            let start = pos;
            while pos < bytes.len() && !bytes[pos].is_ascii_whitespace() {
                pos += 1;
            }
            if start == pos {
                return None;
            }
            fields.push(std::str::from_utf8(&bytes[start..pos]).ok()?);
        }
        pos += 1;
        let channels = match fields[0] {
            "PF" => 3,
            "Pf" => 1,
            _ => return None,
        };
        let w: usize = fields[1].parse().ok()?;
        let h: usize = fields[2].parse().ok()?;
        let scale: f32 = fields[3].parse().ok()?;
        if w == 0 || h == 0 || scale == 0.0 || !scale.is_finite() {
            return None;
        }
        let data = bytes.get(pos..)?;
        if data.len() != w.checked_mul(h)?.checked_mul(channels * 4)? {
            return None;
        }
        let read = |k: usize| {
            let b = [
                data[4 * k],
                data[4 * k + 1],
                data[4 * k + 2],
                data[4 * k + 3],
            ];
            if scale < 0.0 {
                f32::from_le_bytes(b)
            } else {
                f32::from_be_bytes(b)
            }
        };
        let mut film = Film::new(w, h);
        for j in 0..h {
            let src_row = h - 1 - j;
            for i in 0..w {
                let k = (src_row * w + i) * channels;
                let p = if channels == 3 {
                    [read(k), read(k + 1), read(k + 2)]
                } else {
                    [read(k); 3]
                };
                film.set(i, j, p);
            }
        }
        Some(film)
    }

    /// The largest absolute difference over all pixels and channels.
    #[must_use]
    pub fn max_abs_diff(&self, other: &Film) -> f32 {
        assert_eq!((self.width, self.height), (other.width, other.height));
        self.pixels
            .iter()
            .zip(&other.pixels)
            .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()))
            .fold(0.0, f32::max)
    }

    /// The root-mean-square difference over all pixels and channels.
    #[must_use]
    pub fn rms_diff(&self, other: &Film) -> f64 {
        assert_eq!((self.width, self.height), (other.width, other.height));
        let sum: f64 = self
            .pixels
            .iter()
            .zip(&other.pixels)
            .flat_map(|(a, b)| (0..3).map(move |c| f64::from(a[c] - b[c]).powi(2)))
            .sum();
        (sum / (self.pixels.len() * 3) as f64).sqrt()
    }
}

fn image_error(e: image::ImageError, path: &str) -> FilmError {
    match e {
        image::ImageError::IoError(source) => FilmError::Io {
            path: path.to_string(),
            source,
        },
        source => FilmError::Encode {
            path: path.to_string(),
            source,
        },
    }
}

/// The IEC 61966-2-1 sRGB encoding of a linear value in [0, 1], exactly as the
/// standard writes it: 12.92·v below 0.003 130 8, 1.055·v^(1/2.4) − 0.055 above.
#[must_use]
pub fn srgb_encode(v: f64) -> f64 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// The inverse of [`srgb_encode`]: linear value of an sRGB value in [0, 1].
#[must_use]
pub fn srgb_decode(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    if s <= 0.040_45 {
        s / 12.92
    } else {
        ((s + 0.055) / 1.055).powf(2.4)
    }
}

/// A linear value to 8-bit sRGB: clamped to [0, 1], encoded in f64, rounded to
/// nearest. NaN (which the renderer never produces) maps to 0.
///
/// This is the definition; [`srgb8`] gives the same byte for every f32
/// from a table, a few times faster.
#[must_use]
pub fn srgb8_exact(v: f32) -> u8 {
    if v.is_nan() {
        return 0;
    }
    (srgb_encode(f64::from(v)) * 255.0).round() as u8
}

/// A linear value to 8-bit sRGB, exactly [`srgb8_exact`] for every f32
/// (tested over all of them in [0, 1]), by table: the 255 thresholds where
/// the byte steps up are found once by bisection on [`srgb8_exact`] itself
/// (it is monotone), and a table over the float's exponent and top 8
/// mantissa bits holds each bucket's byte at its start and the one
/// threshold that may fall inside it (buckets are 0.4 % wide; thresholds
/// are at least 0.89 % apart). One load, one compare, no `powf`: a 512²
/// film encodes in 1.4 ms instead of 12.6 ms here (the window does it for
/// every picture it shows).
#[must_use]
#[inline]
pub fn srgb8(v: f32) -> u8 {
    // NaN and −0 too.
    if v.is_nan() || v <= 0.0 {
        return 0;
    }
    if v >= 1.0 {
        return 255;
    }
    let t = srgb8_table();
    let i = (v.to_bits() >> BUCKET_SHIFT) as usize;
    t.base[i] + u8::from(v >= t.step[i])
}

/// Bits below a bucket's index: buckets of 2⁻⁸ of an octave.
const BUCKET_SHIFT: u32 = 15;
/// Buckets from 0 up to 1.0's bits.
const BUCKETS: usize = (0x3F80_0000 >> BUCKET_SHIFT) as usize;

struct Srgb8Table {
    /// The byte at the bucket's smallest value.
    base: Vec<u8>,
    /// The threshold inside the bucket where the byte goes up by one;
    /// infinity where it does not.
    step: Vec<f32>,
}

fn srgb8_table() -> &'static Srgb8Table {
    static TABLE: std::sync::OnceLock<Srgb8Table> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let mut base = Vec::with_capacity(BUCKETS);
        let mut step = vec![f32::INFINITY; BUCKETS];
        for i in 0..BUCKETS {
            base.push(srgb8_exact(f32::from_bits((i as u32) << BUCKET_SHIFT)));
        }
        for k in 1..=255u8 {
            // The least positive f32 whose byte is ≥ k, by bisection on
            // the bits (positive floats order as their bits do).
            let (mut lo, mut hi) = (0u32, 1.0f32.to_bits());
            while hi - lo > 1 {
                let mid = lo + (hi - lo) / 2;
                if srgb8_exact(f32::from_bits(mid)) >= k {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            let i = (hi >> BUCKET_SHIFT) as usize;
            // A threshold at a bucket's start is in `base` already.
            if i < BUCKETS && hi & ((1 << BUCKET_SHIFT) - 1) != 0 {
                step[i] = f32::from_bits(hi);
            }
        }
        Srgb8Table { base, step }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table encoder is the definition for every f32 from 0 to 1 (all
    /// 1 065 353 217 of them, in parallel), and for the specials.
    #[test]
    fn table_srgb8_is_exact_for_every_float() {
        use rayon::prelude::*;
        let one = 1.0f32.to_bits();
        let bad = (0..=one / 4096)
            .into_par_iter()
            .map(|chunk| {
                let lo = chunk * 4096;
                let hi = (lo + 4096).min(one + 1);
                (lo..hi)
                    .filter(|&b| {
                        let v = f32::from_bits(b);
                        srgb8(v) != srgb8_exact(v)
                    })
                    .count()
            })
            .sum::<usize>();
        assert_eq!(bad, 0, "floats where the table differs");
        for v in [
            f32::NAN,
            -0.0,
            -1.0,
            f32::NEG_INFINITY,
            1.0,
            1.5,
            f32::INFINITY,
            f32::MAX,
        ] {
            assert_eq!(srgb8(v), srgb8_exact(v), "{v}");
        }
    }

    #[test]
    fn srgb_endpoints_and_known_values() {
        assert_eq!(srgb8(0.0), 0);
        assert_eq!(srgb8(1.0), 255);
        assert_eq!(srgb8(2.0), 255, "clamped, not tone-mapped");
        assert_eq!(srgb8(-1.0), 0);
        // 18 % grey encodes to 0.4614, i.e. 117.66 → 118.
        assert_eq!(srgb8(0.18), 118);
        assert_eq!(srgb8(0.5), 188);
        for k in 0..=255u8 {
            let lin = srgb_decode(f64::from(k) / 255.0);
            assert_eq!(srgb8(lin as f32), k, "round trip of {k}");
        }
    }

    #[test]
    fn pfm_round_trip_with_rows_bottom_to_top() {
        let mut film = Film::new(3, 2);
        film.set(0, 0, [1.0, 2.0, 3.0]); // top-left
        film.set(2, 1, [0.25, -0.5, 1e-30]); // bottom-right
        let bytes = film.to_pfm();
        assert!(bytes.starts_with(b"PF\n3 2\n-1\n"));
        // The first stored row is the bottom one: pixel (0,1) then (1,1), (2,1).
        let data = &bytes[b"PF\n3 2\n-1\n".len()..];
        let first_row_last_px_r = f32::from_le_bytes(data[24..28].try_into().unwrap());
        assert_eq!(first_row_last_px_r, 0.25);
        assert_eq!(Film::from_pfm(&bytes).unwrap(), film);
    }

    #[test]
    fn malformed_pfm_is_refused() {
        assert!(Film::from_pfm(b"PF\n3 2\n-1\n\0\0").is_none());
        assert!(Film::from_pfm(b"P6\n1 1\n255\n\0\0\0").is_none());
        assert!(Film::from_pfm(b"").is_none());
    }

    #[test]
    fn unknown_extension_is_an_error_naming_the_file() {
        let film = Film::new(1, 1);
        let err = film.write(Path::new("/tmp/x.jpg")).unwrap_err();
        assert!(err.to_string().contains("x.jpg"), "{err}");
    }
}

//! The lab sphere's image-plane convention, in one place.
//!
//! A W×H image covers x, y ∈ [−1.1, 1.1], x to the right, y up, row 0 at the
//! top. Pixel (i, j) is the square of side 2.2/W by 2.2/H centred at
//! x = −1.1 + 2.2(i + ½)/W, y = 1.1 − 2.2(j + ½)/H.

/// Half the side of the square the image covers.
pub const EXTENT: f64 = 1.1;

/// The image-plane x of column edge `i` (0 ≤ i ≤ W); edge i is the left side
/// of pixel i.
#[inline]
#[must_use]
pub fn x_edge(i: f64, width: usize) -> f64 {
    -EXTENT + 2.0 * EXTENT * i / width as f64
}

/// The image-plane y of row edge `j` (0 ≤ j ≤ H); edge j is the top of row j.
#[inline]
#[must_use]
pub fn y_edge(j: f64, height: usize) -> f64 {
    EXTENT - 2.0 * EXTENT * j / height as f64
}

/// The centre of pixel (i, j).
#[inline]
#[must_use]
pub fn pixel_centre(i: usize, j: usize, width: usize, height: usize) -> (f64, f64) {
    (
        x_edge(i as f64 + 0.5, width),
        y_edge(j as f64 + 0.5, height),
    )
}

/// The image point of a pixel-space position (column, row as floats, with
/// (0, 0) the top-left corner of the image): the inverse of the view mapping
/// a front end needs to turn a mouse position into a point on the sphere.
#[inline]
#[must_use]
pub fn image_point(col: f64, row: f64, width: usize, height: usize) -> (f64, f64) {
    (x_edge(col, width), y_edge(row, height))
}

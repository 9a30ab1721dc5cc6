//! Polynomial texture maps: per-texel relighting by a biquadratic in the
//! light direction.
//!
//! Lecture, "PTMs". A PTM (Malzbender, Gelb & Wolters, "Polynomial Texture
//! Maps", SIGGRAPH 2001) photographs a surface under many lights and keeps,
//! per texel, the six coefficients of
//!
//! L(u, v; lu, lv) = a0·lu² + a1·lv² + a2·lu·lv + a3·lu + a4·lv + a5,
//!
//! (lu, lv) the x and y components of the unit light direction l. Relighting
//! for a new light is then six multiply–adds per texel, whatever made the
//! appearance (bumps, self-shadowing, inter-reflection) — exactly for
//! appearances that are biquadratic in (lu, lv), approximately otherwise.
//!
//! The fit is least squares over the K lights: with the basis row
//! b(l) = (lu², lv², lu·lv, lu, lv, 1), the coefficients of every texel solve
//! the same 6×6 normal equations (Σₖ bₖbₖᵀ)·a = Σₖ bₖ·Lₖ, because the light
//! set is shared by all texels. The matrix is factored once (Cholesky, f64),
//! and each texel costs one 6×K product. A light set that does not determine
//! all six coefficients (fewer than six distinct lights, or all on one line)
//! makes the matrix singular and is refused.
//!
//! The "photographs" here are renderings of the flat bump-mapped patch
//! x, y ∈ [−1, 1] of the plane z = 0, seen from +z orthographically, N' from
//! a [`Bump`], Lambertian with albedo 1 and light colour 1: L = max(0, N'·l).
//! Row 0 is the top (y = +1), as in every image of the lab.

use crate::render::texture::Bump;
use glam::{Vec2, Vec3};

/// Why a PTM could not be fitted or evaluated.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PtmError {
    /// The patch size is zero or too large.
    #[error("PTM size must be 1..=4096 texels on each side, got {width}×{height}")]
    Size { width: usize, height: usize },
    /// An image has the wrong number of texels.
    #[error("PTM image {index} must have {expected} texels (width × height), got {got}")]
    ImageLength {
        index: usize,
        expected: usize,
        got: usize,
    },
    /// A light direction is not the (x, y) of a unit vector of the upper
    /// hemisphere.
    #[error("PTM light {index} must have finite lu, lv with lu² + lv² ≤ 1, got ({lu}, {lv})")]
    Light { index: usize, lu: f32, lv: f32 },
    /// A luminance is NaN or infinite.
    #[error("PTM image {index} must hold finite luminances, texel {texel} is {value}")]
    Luminance {
        index: usize,
        texel: usize,
        value: f32,
    },
    /// The lights do not determine the six coefficients.
    #[error(
        "PTM light set is singular: {lights} lights do not determine the 6 coefficients \
         (need at least 6 distinct directions, not all on one line or conic)"
    )]
    Singular { lights: usize },
    /// The output buffer of a relighting has the wrong length.
    #[error("PTM relighting output must have {expected} texels, got {got}")]
    OutputLength { expected: usize, got: usize },
}

/// The largest side of a PTM.
pub const MAX_PTM_SIZE: usize = 4096;

/// A fitted polynomial texture map.
#[derive(Debug, Clone, PartialEq)]
pub struct Ptm {
    width: usize,
    height: usize,
    /// Per texel, row-major from the top: (a0, …, a5).
    coeffs: Vec<[f32; 6]>,
}

/// The biquadratic basis b(lu, lv) = (lu², lv², lu·lv, lu, lv, 1).
#[must_use]
pub fn ptm_basis(lu: f64, lv: f64) -> [f64; 6] {
    [lu * lu, lv * lv, lu * lv, lu, lv, 1.0]
}

/// The unit light direction (lu, lv, √(1 − lu² − lv²)) of the upper
/// hemisphere; `None` unless lu, lv are finite with lu² + lv² ≤ 1.
#[must_use]
pub fn light_from_xy(lu: f32, lv: f32) -> Option<Vec3> {
    let r2 = lu * lu + lv * lv;
    (lu.is_finite() && lv.is_finite() && r2 <= 1.0).then(|| Vec3::new(lu, lv, (1.0 - r2).sqrt()))
}

/// (lu, lv) of the light at elevation `elevation_deg` above the patch and
/// azimuth `azimuth_deg` counter-clockwise from +x: cos(el)·(cos az, sin az).
#[must_use]
pub fn light_xy(elevation_deg: f64, azimuth_deg: f64) -> Vec2 {
    let (el, az) = (elevation_deg.to_radians(), azimuth_deg.to_radians());
    Vec2::new((el.cos() * az.cos()) as f32, (el.cos() * az.sin()) as f32)
}

fn check_size(width: usize, height: usize) -> Result<(), PtmError> {
    if (1..=MAX_PTM_SIZE).contains(&width) && (1..=MAX_PTM_SIZE).contains(&height) {
        Ok(())
    } else {
        Err(PtmError::Size { width, height })
    }
}

/// The Cholesky factor L (M = L·Lᵀ) of a symmetric 6×6 matrix, or `None`
/// when a pivot falls below 1e-12 of the largest diagonal entry — singular
/// to working precision for the normal equations of a PTM.
fn cholesky(m: &[[f64; 6]; 6]) -> Option<[[f64; 6]; 6]> {
    let scale = (0..6).map(|i| m[i][i]).fold(0.0, f64::max);
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    let mut l = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..=i {
            let sum = m[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>();
            if i == j {
                // `sum <= …` would let NaN through: ask the positive question.
                if sum.partial_cmp(&(1e-12 * scale)) != Some(std::cmp::Ordering::Greater) {
                    return None;
                }
                l[i][i] = sum.sqrt();
            } else {
                l[i][j] = sum / l[j][j];
            }
        }
    }
    Some(l)
}

/// Solves L·Lᵀ·x = b by forward and back substitution.
fn cholesky_solve(l: &[[f64; 6]; 6], b: [f64; 6]) -> [f64; 6] {
    let mut y = [0.0; 6];
    for i in 0..6 {
        y[i] = (b[i] - (0..i).map(|k| l[i][k] * y[k]).sum::<f64>()) / l[i][i];
    }
    let mut x = [0.0; 6];
    for i in (0..6).rev() {
        x[i] = (y[i] - (i + 1..6).map(|k| l[k][i] * x[k]).sum::<f64>()) / l[i][i];
    }
    x
}

impl Ptm {
    /// Least-squares fit of the biquadratic to `images`, each a light's
    /// (lu, lv) and the W×H luminances (row-major) it produced.
    ///
    /// Refuses a wrong size or image length, a light outside the unit disc,
    /// a non-finite luminance, and a singular light set.
    pub fn fit(images: &[(Vec2, &[f32])], width: usize, height: usize) -> Result<Self, PtmError> {
        check_size(width, height)?;
        let texels = width * height;
        for (index, (l, data)) in images.iter().enumerate() {
            if light_from_xy(l.x, l.y).is_none() {
                return Err(PtmError::Light {
                    index,
                    lu: l.x,
                    lv: l.y,
                });
            }
            if data.len() != texels {
                return Err(PtmError::ImageLength {
                    index,
                    expected: texels,
                    got: data.len(),
                });
            }
            if let Some(texel) = data.iter().position(|v| !v.is_finite()) {
                return Err(PtmError::Luminance {
                    index,
                    texel,
                    value: data[texel],
                });
            }
        }
        // 1. The shared normal matrix M = Σₖ bₖ·bₖᵀ, factored once.
        let rows: Vec<[f64; 6]> = images
            .iter()
            .map(|(l, _)| ptm_basis(f64::from(l.x), f64::from(l.y)))
            .collect();
        let mut m = [[0.0; 6]; 6];
        for b in &rows {
            for i in 0..6 {
                for j in 0..6 {
                    m[i][j] += b[i] * b[j];
                }
            }
        }
        let singular = PtmError::Singular {
            lights: images.len(),
        };
        let l = cholesky(&m).ok_or(singular)?;
        // 2. Each light's weight vector wₖ = M⁻¹·bₖ: a texel's coefficients
        //    are then a = Σₖ wₖ·Lₖ, its least-squares solution.
        let weights: Vec<[f64; 6]> = rows.iter().map(|&b| cholesky_solve(&l, b)).collect();
        let mut coeffs = Vec::with_capacity(texels);
        for t in 0..texels {
            let mut a = [0.0f64; 6];
            for (w, (_, data)) in weights.iter().zip(images) {
                let lum = f64::from(data[t]);
                for i in 0..6 {
                    a[i] += w[i] * lum;
                }
            }
            coeffs.push(a.map(|c| c as f32));
        }
        Ok(Self {
            width,
            height,
            coeffs,
        })
    }

    /// A PTM from given coefficients (row-major, `width × height` of them).
    pub fn from_coeffs(
        width: usize,
        height: usize,
        coeffs: Vec<[f32; 6]>,
    ) -> Result<Self, PtmError> {
        check_size(width, height)?;
        if coeffs.len() != width * height {
            return Err(PtmError::ImageLength {
                index: 0,
                expected: width * height,
                got: coeffs.len(),
            });
        }
        Ok(Self {
            width,
            height,
            coeffs,
        })
    }

    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// The coefficients (a0, …, a5) per texel, row-major from the top.
    #[must_use]
    pub fn coeffs(&self) -> &[[f32; 6]] {
        &self.coeffs
    }

    /// Relights every texel for the light (lu, lv) into `out` (W×H,
    /// row-major). (lu, lv) outside the unit disc extrapolate the polynomial.
    pub fn relight(&self, lu: f32, lv: f32, out: &mut [f32]) -> Result<(), PtmError> {
        if out.len() != self.coeffs.len() {
            return Err(PtmError::OutputLength {
                expected: self.coeffs.len(),
                got: out.len(),
            });
        }
        let b = ptm_basis(f64::from(lu), f64::from(lv));
        for (o, a) in out.iter_mut().zip(&self.coeffs) {
            *o = (0..6).map(|i| f64::from(a[i]) * b[i]).sum::<f64>() as f32;
        }
        Ok(())
    }

    /// [`Ptm::relight`] into a new buffer.
    #[must_use]
    pub fn relit(&self, lu: f32, lv: f32) -> Vec<f32> {
        let mut out = vec![0.0; self.coeffs.len()];
        // The buffer has the right length by construction.
        let _ = self.relight(lu, lv, &mut out);
        out
    }
}

/// The size×size luminance of the bump-mapped patch under the unit light
/// `light` (z ≥ 0): L = max(0, N'·l) at each texel centre
/// x = −1 + 2(i + ½)/size, y = 1 − 2(j + ½)/size.
pub fn render_patch(bump: &Bump, size: usize, light: Vec3) -> Result<Vec<f32>, PtmError> {
    check_size(size, size)?;
    let mut out = Vec::with_capacity(size * size);
    for j in 0..size {
        let y = 1.0 - 2.0 * (j as f64 + 0.5) / size as f64;
        for i in 0..size {
            let x = -1.0 + 2.0 * (i as f64 + 0.5) / size as f64;
            out.push(bump.perturb_patch(x, y).dot(light).max(0.0));
        }
    }
    Ok(out)
}

/// One light's relighting error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PtmErrorRow {
    pub lu: f32,
    pub lv: f32,
    /// Root-mean-square of (PTM − true luminance) over the texels.
    pub rms: f64,
    /// Largest |PTM − true luminance| over the texels.
    pub max: f64,
    /// Whether the light is one of the fitting lights.
    pub in_fit_set: bool,
}

/// Fits a PTM to renderings of the bumped patch under `fit_lights`, then
/// compares its relighting with the true rendering for every fit light and
/// every test light (in that order).
pub fn ptm_error_table(
    bump: &Bump,
    size: usize,
    fit_lights: &[Vec2],
    test_lights: &[Vec2],
) -> Result<Vec<PtmErrorRow>, PtmError> {
    let render = |index: usize, l: Vec2| {
        let dir = light_from_xy(l.x, l.y).ok_or(PtmError::Light {
            index,
            lu: l.x,
            lv: l.y,
        })?;
        render_patch(bump, size, dir)
    };
    let images = fit_lights
        .iter()
        .enumerate()
        .map(|(k, &l)| render(k, l))
        .collect::<Result<Vec<_>, _>>()?;
    let pairs: Vec<(Vec2, &[f32])> = fit_lights
        .iter()
        .zip(&images)
        .map(|(&l, img)| (l, img.as_slice()))
        .collect();
    let ptm = Ptm::fit(&pairs, size, size)?;
    let mut rows = Vec::with_capacity(fit_lights.len() + test_lights.len());
    for (k, &l) in fit_lights.iter().chain(test_lights).enumerate() {
        let truth = if k < images.len() {
            images[k].clone()
        } else {
            render(k, l)?
        };
        let relit = ptm.relit(l.x, l.y);
        let (mut sum, mut max) = (0.0f64, 0.0f64);
        for (a, b) in relit.iter().zip(&truth) {
            let e = f64::from(a - b).abs();
            sum += e * e;
            max = max.max(e);
        }
        rows.push(PtmErrorRow {
            lu: l.x,
            lv: l.y,
            rms: (sum / truth.len() as f64).sqrt(),
            max,
            in_fit_set: fit_lights.contains(&l),
        });
    }
    Ok(rows)
}

/// A fitting set spread over the hemisphere: the zenith and rings at
/// elevations 15°, 30°, 45°, 60°, 75°, each of `per_ring` azimuths (rings
/// offset by half a step from each other).
#[must_use]
pub fn hemisphere_lights(per_ring: usize) -> Vec<Vec2> {
    let mut lights = vec![Vec2::ZERO];
    for (r, el) in [15.0, 30.0, 45.0, 60.0, 75.0].into_iter().enumerate() {
        for a in 0..per_ring {
            let az = 360.0 * (a as f64 + 0.5 * (r % 2) as f64) / per_ring as f64;
            lights.push(light_xy(el, az));
        }
    }
    lights
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::texture::HeightSource;

    /// Synthetic data that IS biquadratic — per texel, deterministic
    /// coefficients in [−1, 1] — is recovered to 1e-5, and relights a light
    /// outside the fitting set to 1e-5.
    #[test]
    fn biquadratic_data_is_fitted_exactly() {
        let (w, h) = (7, 5);
        let truth: Vec<[f32; 6]> = (0..w * h)
            .map(|t| std::array::from_fn(|i| ((t * 6 + i) as f32 * 0.618_034).fract() * 2.0 - 1.0))
            .collect();
        let ptm_true = Ptm::from_coeffs(w, h, truth.clone()).unwrap();
        let lights = hemisphere_lights(8);
        let images: Vec<Vec<f32>> = lights.iter().map(|l| ptm_true.relit(l.x, l.y)).collect();
        let pairs: Vec<(Vec2, &[f32])> = lights
            .iter()
            .zip(&images)
            .map(|(&l, d)| (l, d.as_slice()))
            .collect();
        let fit = Ptm::fit(&pairs, w, h).unwrap();
        for (a, b) in fit.coeffs().iter().zip(&truth) {
            for i in 0..6 {
                assert!((a[i] - b[i]).abs() < 1e-5, "{a:?} vs {b:?}");
            }
        }
        let new = light_xy(40.0, 123.0);
        for (a, b) in fit
            .relit(new.x, new.y)
            .iter()
            .zip(ptm_true.relit(new.x, new.y))
        {
            assert!((a - b).abs() < 1e-5);
        }
    }

    /// The flat patch (N = +z): L = lz = √(1 − lu² − lv²) is not a
    /// biquadratic, so even a shadow-free surface is fitted only
    /// approximately. The 61-light set is invariant under rotation by 30°,
    /// so the fit is the rotation-invariant α + β·r² (r² = lu² + lv²), the
    /// 1-D least-squares line of lz against r² over the lights — computed
    /// here independently; the PTM matches it to 1e-5. Measured errors:
    /// 0.054 at the zenith, 0.048 at 45°, 0.113 at 10° (below the lowest
    /// fitting ring), 0.057 worst over the fitting lights.
    #[test]
    fn flat_lambert_is_not_biquadratic() {
        let flat = Bump::new(HeightSource::Bumps, 0.0).unwrap();
        let fit = hemisphere_lights(12);
        let tests = [
            light_xy(10.0, 7.0),
            light_xy(45.0, 7.0),
            light_xy(90.0, 0.0),
        ];
        let rows = ptm_error_table(&flat, 8, &fit, &tests).unwrap();
        // Independent reference: least squares of lz = α + β·r².
        let n = fit.len() as f64;
        let (mut sx, mut sxx, mut sy, mut sxy) = (0.0, 0.0, 0.0, 0.0);
        for l in &fit {
            let r2 = f64::from(l.length_squared());
            let lz = (1.0 - r2).sqrt();
            (sx, sxx, sy, sxy) = (sx + r2, sxx + r2 * r2, sy + lz, sxy + r2 * lz);
        }
        let beta = (n * sxy - sx * sy) / (n * sxx - sx * sx);
        let alpha = (sy - beta * sx) / n;
        for r in &rows {
            let r2 = f64::from(r.lu * r.lu + r.lv * r.lv);
            let expect = (alpha + beta * r2 - (1.0 - r2).sqrt()).abs();
            // Every texel sees the same lz: rms equals max.
            assert!(
                (r.rms - expect).abs() < 1e-5 && (r.max - expect).abs() < 1e-5,
                "{r:?} vs {expect}"
            );
        }
        let test_rows = &rows[rows.len() - 3..];
        println!("flat patch errors (10°, 45°, 90°): {test_rows:#?}");
        assert!(
            test_rows[0].max > 0.1 && test_rows[1].max > 0.04,
            "{test_rows:?}"
        );
    }

    #[test]
    fn singular_light_sets_are_refused() {
        let data = vec![0.5f32; 4];
        let same = vec![(light_xy(45.0, 30.0), data.as_slice()); 10];
        assert_eq!(
            Ptm::fit(&same, 2, 2),
            Err(PtmError::Singular { lights: 10 })
        );
        // All on the line lv = 0: lv², lu·lv and lv are never seen.
        let line: Vec<(Vec2, &[f32])> = (0..10)
            .map(|k| (Vec2::new(-0.9 + 0.2 * k as f32, 0.0), data.as_slice()))
            .collect();
        assert!(matches!(
            Ptm::fit(&line, 2, 2),
            Err(PtmError::Singular { .. })
        ));
        let five: Vec<(Vec2, &[f32])> = hemisphere_lights(8)[..5]
            .iter()
            .map(|&l| (l, data.as_slice()))
            .collect();
        assert!(matches!(
            Ptm::fit(&five, 2, 2),
            Err(PtmError::Singular { .. })
        ));
    }

    #[test]
    fn bad_inputs_are_refused_by_name() {
        let data = vec![0.5f32; 4];
        let err = Ptm::fit(&[(Vec2::new(0.9, 0.9), data.as_slice())], 2, 2).unwrap_err();
        assert!(err.to_string().contains("light 0"), "{err}");
        let err = Ptm::fit(&[(Vec2::ZERO, &data[..3])], 2, 2).unwrap_err();
        assert!(err.to_string().contains("image 0 must have 4"), "{err}");
        let err = Ptm::fit(&[], 0, 2).unwrap_err();
        assert!(err.to_string().contains("size"), "{err}");
        let ptm = Ptm::from_coeffs(2, 2, vec![[0.0; 6]; 4]).unwrap();
        assert!(ptm.relight(0.0, 0.0, &mut [0.0; 3]).is_err());
    }

    /// The bumpy patch's fit is worse for grazing light, where Lambert's
    /// clamp max(0, ·) and steep slopes depart most from a biquadratic:
    /// rms at lz = 0.3 exceeds rms at lz = 0.95 (test lights at azimuth 7°,
    /// outside the fitting set).
    #[test]
    fn fit_error_grows_toward_grazing_light() {
        let bump = Bump::new(HeightSource::Bumps, 0.05).unwrap();
        let el = |lz: f64| lz.asin().to_degrees();
        let tests = [light_xy(el(0.3), 7.0), light_xy(el(0.95), 7.0)];
        let rows = ptm_error_table(&bump, 64, &hemisphere_lights(12), &tests).unwrap();
        let (grazing, high) = (rows[rows.len() - 2], rows[rows.len() - 1]);
        println!("bumps s=0.05: lz=0.3 {grazing:?}\n              lz=0.95 {high:?}");
        assert!(!grazing.in_fit_set && !high.in_fit_set);
        assert!(grazing.rms > high.rms, "{grazing:?} vs {high:?}");
        assert!(rows.iter().all(|r| r.rms.is_finite() && r.max >= r.rms));
    }
}

//! Why do we have seasons? Lambert's cosine law at planetary scale.
//!
//! The lecture's cube shows that a face tilted by θ away from a beam of
//! parallel rays intercepts only cos θ of it. The Earth is that cube, tilted
//! differently every day: its rotation axis is ~23.5° off the perpendicular of
//! its orbit (the lab uses the modern value 23.44°, [`AXIAL_TILT_DEG`]), so
//! over a year the noon sun climbs and sinks, and the energy a square metre
//! receives per day changes with it.
//!
//! Everything here is plain `f64` math on three quantities:
//!
//! 1. the solar declination δ — how far north of the equator the sun stands
//!    on day N of the year, [`declination_deg`];
//! 2. the noon elevation of the sun at latitude φ, [`noon_elevation_deg`];
//! 3. the daily-mean insolation Q at the top of the atmosphere, the cosine law
//!    averaged over one turn of the Earth, [`daily_mean_insolation`].
//!
//! Simplifications, stated once: the Earth is at 1 AU all year (no orbital
//! eccentricity, which changes Q by about ±3.4 %), there is no atmosphere, and
//! the declination comes from the usual one-term fit (Cooper 1969), good to
//! about a degree.
//!
//! Reference: W. D. Sellers, *Physical Climatology* (1965), ch. 2; the
//! insolation formula is also eq. (2.2.9) in Liou, *An Introduction to
//! Atmospheric Radiation* (2002).

use glam::DVec3;
use std::f64::consts::PI;

/// The tilt of the Earth's rotation axis against the normal of its orbit,
/// degrees. The lecture rounds it to "~23.5°".
pub const AXIAL_TILT_DEG: f64 = 23.44;

/// The solar constant S0: irradiance on a surface facing the sun at 1 AU,
/// W/m² (Kopp & Lean 2011).
pub const SOLAR_CONSTANT: f64 = 1361.0;

/// Day of the year of the March equinox under the declination fit (δ = 0).
pub const MARCH_EQUINOX_DAY: u32 = 81;
/// Day of the year of the June solstice under the fit (δ = +23.44°).
pub const JUNE_SOLSTICE_DAY: u32 = 172;
/// Day of the year of the September equinox under the fit (δ ≈ 0).
pub const SEPTEMBER_EQUINOX_DAY: u32 = 264;
/// Day of the year of the December solstice under the fit (δ = −23.44°).
pub const DECEMBER_SOLSTICE_DAY: u32 = 355;

/// The largest number of latitudes [`insolation_profile`] samples.
pub const MAX_PROFILE_POINTS: usize = 100_000;

/// Why a seasons quantity could not be computed. Each message names the
/// parameter and what was expected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SeasonsError {
    /// The day of the year is outside 1..=366.
    #[error("day: expected a day of the year in 1..=366 (1 January = 1), got {0}")]
    Day(u32),
    /// The latitude is outside [−90°, 90°] or not a finite number.
    #[error("lat_deg: expected a finite latitude in [-90, 90] degrees, got {0}")]
    Latitude(f64),
    /// The profile would have too few or too many points.
    #[error("n: expected between 2 and {MAX_PROFILE_POINTS} latitudes, got {0}")]
    ProfilePoints(usize),
}

fn check_day(day: u32) -> Result<(), SeasonsError> {
    if (1..=366).contains(&day) {
        Ok(())
    } else {
        Err(SeasonsError::Day(day))
    }
}

fn check_latitude(lat_deg: f64) -> Result<(), SeasonsError> {
    // `contains` is false for NaN, so one test covers both cases.
    if lat_deg.is_finite() && (-90.0..=90.0).contains(&lat_deg) {
        Ok(())
    } else {
        Err(SeasonsError::Latitude(lat_deg))
    }
}

/// The solar declination δ on day `day` of the year, degrees:
///
/// ```text
/// δ(N) = 23.44° · sin(360° · (284 + N) / 365)
/// ```
///
/// δ is the latitude where the sun stands overhead at noon: +23.44° (the
/// Tropic of Cancer) at the June solstice, N ≈ 172; −23.44° at the December
/// solstice, N ≈ 355; 0 at the equinoxes, N ≈ 81 and 264.
///
/// # Errors
/// [`SeasonsError::Day`] unless `day` is in 1..=366.
pub fn declination_deg(day: u32) -> Result<f64, SeasonsError> {
    check_day(day)?;
    let phase = 2.0 * PI * (284.0 + f64::from(day)) / 365.0;
    Ok(AXIAL_TILT_DEG * phase.sin())
}

/// The elevation of the sun above the horizon at local noon, degrees:
///
/// ```text
/// h_noon = 90° − |φ − δ|
/// ```
///
/// At noon the sun is on the meridian, and its zenith angle is simply the
/// difference between the latitude φ and the latitude δ where it stands
/// overhead. The result lies in [−113.44°, 90°]; a negative elevation means
/// the sun stays below the horizon all day (polar night). At the poles it is
/// ±δ, the sun circling the sky at constant height.
///
/// # Errors
/// [`SeasonsError::Latitude`] or [`SeasonsError::Day`] for out-of-range input.
pub fn noon_elevation_deg(lat_deg: f64, day: u32) -> Result<f64, SeasonsError> {
    check_latitude(lat_deg)?;
    let delta = declination_deg(day)?;
    Ok(90.0 - (lat_deg - delta).abs())
}

/// The half-length of the day as the sunrise hour angle h0, radians in
/// [0, π], from sin φ·sin δ and cos φ·cos δ.
///
/// The sun is up while cos Z = sin φ sin δ + cos φ cos δ cos h > 0, so
/// cos h0 = −tan φ tan δ. Written with the products instead of tangents the
/// poles need no special case beyond the two clamps: where the right side
/// leaves [−1, 1] the sun never sets (h0 = π) or never rises (h0 = 0).
fn sunrise_hour_angle(sin_prod: f64, cos_prod: f64) -> f64 {
    // cos_prod = cos φ cos δ ≥ 0 because |φ| ≤ 90° and |δ| < 90°.
    if sin_prod >= cos_prod {
        PI // polar day (also the exact pole at an exact equinox, where Q = 0)
    } else if -sin_prod >= cos_prod {
        0.0 // polar night
    } else {
        (-sin_prod / cos_prod).acos()
    }
}

/// The daily-mean insolation Q at the top of the atmosphere, W/m², at
/// latitude `lat_deg` (φ, degrees, north positive) on day `day`:
///
/// ```text
/// Q = (S0 / π) · (h0 · sin φ · sin δ + cos φ · cos δ · sin h0)
/// h0 = arccos(−tan φ · tan δ)     clamped: h0 = π in polar day, 0 in polar night
/// ```
///
/// This is Lambert's cosine law, S0·cos Z with Z the sun's zenith angle,
/// averaged over the 24 hours of one day (hour angle h from −π to π) with
/// the night counted as zero:
///
/// 1. cos Z = sin φ sin δ + cos φ cos δ cos h  (spherical trigonometry);
/// 2. the sun is up for |h| < h0;
/// 3. (1/2π) ∫_{−h0}^{h0} S0 cos Z dh gives the formula above.
///
/// Assumes 1 AU (no eccentricity) with S0 = [`SOLAR_CONSTANT`]. The result
/// is ≥ 0; it is exactly 0 in polar night.
///
/// # Errors
/// [`SeasonsError::Latitude`] unless `lat_deg` is finite and in [−90, 90];
/// [`SeasonsError::Day`] unless `day` is in 1..=366.
pub fn daily_mean_insolation(lat_deg: f64, day: u32) -> Result<f64, SeasonsError> {
    check_latitude(lat_deg)?;
    let delta = declination_deg(day)?.to_radians();
    let phi = lat_deg.to_radians();
    let sin_prod = phi.sin() * delta.sin();
    let cos_prod = phi.cos() * delta.cos();
    let h0 = sunrise_hour_angle(sin_prod, cos_prod);
    let q = SOLAR_CONSTANT / PI * (h0 * sin_prod + cos_prod * h0.sin());
    // Q ≥ 0 analytically; the max absorbs rounding near the terminator.
    Ok(q.max(0.0))
}

/// Q against latitude on one day: `n` latitudes evenly spaced from −90° to
/// +90° inclusive, each paired with [`daily_mean_insolation`] there, as
/// `(lat_deg, Q)` — the data shape the insolation diagram plots.
///
/// # Errors
/// [`SeasonsError::Day`] for a bad day; [`SeasonsError::ProfilePoints`]
/// unless 2 ≤ n ≤ [`MAX_PROFILE_POINTS`].
pub fn insolation_profile(day: u32, n: usize) -> Result<Vec<(f64, f64)>, SeasonsError> {
    check_day(day)?;
    if !(2..=MAX_PROFILE_POINTS).contains(&n) {
        return Err(SeasonsError::ProfilePoints(n));
    }
    let step = 180.0 / (n - 1) as f64;
    (0..n)
        .map(|i| {
            // The last point is set to exactly +90 so rounding cannot push it
            // past the pole.
            let lat = if i + 1 == n {
                90.0
            } else {
                -90.0 + step * i as f64
            };
            daily_mean_insolation(lat, day).map(|q| (lat, q))
        })
        .collect()
}

/// The unit direction from the Earth toward the sun on day `day`, in the
/// frame used to draw the Earth as a lit sphere:
///
/// - +y is the Earth's rotation axis (north pole up); the equator is the
///   plane y = 0, so a latitude graticule is a set of circles about +y;
/// - the viewer looks from +z toward −z, +x to the right (the lab sphere's
///   view);
/// - the sun stands δ above the equatorial plane, at azimuth 45° between the
///   viewer (+z) and the left (−x):
///
/// ```text
/// s = (−cos δ / √2, sin δ, cos δ / √2)
/// ```
///
/// Tilting the sun instead of the axis is the same geometry seen from the
/// Earth, and keeps the graticule upright. From the front-left the day side
/// faces the viewer, and the terminator shows both the polar day around the
/// pole tipped toward the sun and the polar night around the other.
///
/// # Errors
/// [`SeasonsError::Day`] unless `day` is in 1..=366.
pub fn sun_direction(day: u32) -> Result<DVec3, SeasonsError> {
    let delta = declination_deg(day)?.to_radians();
    let horizontal = delta.cos() * std::f64::consts::FRAC_1_SQRT_2;
    Ok(DVec3::new(-horizontal, delta.sin(), horizontal))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An independent evaluation of Q: average S0·max(0, cos Z(h)) over the
    /// hour angle with the midpoint rule. No h0, no clamps, no tangents.
    fn numeric_insolation(lat_deg: f64, day: u32, steps: usize) -> f64 {
        let delta = (23.44 * (2.0 * PI * (284.0 + f64::from(day)) / 365.0).sin()).to_radians();
        let phi = lat_deg.to_radians();
        let dh = 2.0 * PI / steps as f64;
        let sum: f64 = (0..steps)
            .map(|k| {
                let h = -PI + (k as f64 + 0.5) * dh;
                let cos_z = phi.sin() * delta.sin() + phi.cos() * delta.cos() * h.cos();
                1361.0 * cos_z.max(0.0)
            })
            .sum();
        sum / steps as f64
    }

    /// The closed form agrees with brute-force averaging of the cosine law
    /// within 1e-4 W/m² at every latitude from pole to pole (2.5° steps) on
    /// fourteen days spread over the year, solstices and equinoxes included.
    /// (Measured worst case 3.2e-8 W/m²: with 200 000 steps the midpoint
    /// rule's error at the sunrise kink is far below the tolerance.)
    #[test]
    fn closed_form_matches_numerical_average_of_cosine_law() {
        let days = [
            1, 20, 50, 81, 100, 120, 150, 172, 200, 240, 264, 300, 355, 366,
        ];
        let mut worst: f64 = 0.0;
        for day in days {
            for i in 0..=72 {
                let lat = -90.0 + 2.5 * f64::from(i);
                let closed = daily_mean_insolation(lat, day).unwrap();
                let numeric = numeric_insolation(lat, day, 200_000);
                let diff = (closed - numeric).abs();
                worst = worst.max(diff);
                assert!(
                    diff < 1e-4,
                    "lat {lat}, day {day}: closed {closed} vs numeric {numeric}"
                );
            }
        }
        eprintln!("worst closed-form vs numeric difference: {worst:.2e} W/m²");
    }

    /// At the equinox (δ = 0) the equator receives S0/π: the sun is up 12 h
    /// and cos Z = cos h averages to 1/π over the whole day.
    #[test]
    fn equinox_equator_receives_s0_over_pi() {
        let delta = declination_deg(MARCH_EQUINOX_DAY).unwrap();
        assert!(delta.abs() < 1e-12, "δ = {delta}");
        let q = daily_mean_insolation(0.0, MARCH_EQUINOX_DAY).unwrap();
        assert!((q - SOLAR_CONSTANT / PI).abs() < 1e-9, "Q = {q}");
    }

    /// Beyond the polar circle in winter the sun never rises: Q is exactly 0.
    #[test]
    fn polar_night_is_exactly_zero() {
        for lat in [67.0, 70.0, 80.0, 89.9, 90.0] {
            assert_eq!(daily_mean_insolation(lat, DECEMBER_SOLSTICE_DAY), Ok(0.0));
            assert_eq!(daily_mean_insolation(-lat, JUNE_SOLSTICE_DAY), Ok(0.0));
        }
    }

    /// At the pole in midsummer the sun circles at elevation δ all day, so
    /// Q = S0·sin δ (≈ 541 W/m², more than the equator's ≈ 400).
    #[test]
    fn polar_day_at_the_pole_is_s0_sin_delta() {
        let delta = declination_deg(JUNE_SOLSTICE_DAY).unwrap().to_radians();
        let expect = SOLAR_CONSTANT * delta.sin();
        let q = daily_mean_insolation(90.0, JUNE_SOLSTICE_DAY).unwrap();
        assert!((q - expect).abs() < 1e-9 * expect, "Q {q} vs {expect}");
        let equator = daily_mean_insolation(0.0, JUNE_SOLSTICE_DAY).unwrap();
        assert!(q > equator, "pole {q} vs equator {equator}");
        let south = daily_mean_insolation(-90.0, DECEMBER_SOLSTICE_DAY).unwrap();
        assert!((south - expect).abs() < 1e-9 * expect, "south pole {south}");
    }

    /// The declination fit peaks at +23.44° on day 172 and bottoms at
    /// −23.44° on day 355 (both within 0.001°), and never exceeds the tilt.
    #[test]
    fn declination_extremes_at_the_solstices() {
        let all: Vec<(u32, f64)> = (1..=366)
            .map(|d| (d, declination_deg(d).unwrap()))
            .collect();
        let max = all
            .iter()
            .copied()
            .fold((0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
        let min = all
            .iter()
            .copied()
            .fold((0, f64::MAX), |a, b| if b.1 < a.1 { b } else { a });
        assert_eq!(max.0, JUNE_SOLSTICE_DAY);
        assert_eq!(min.0, DECEMBER_SOLSTICE_DAY);
        assert!((max.1 - AXIAL_TILT_DEG).abs() < 1e-3, "max δ {}", max.1);
        assert!((min.1 + AXIAL_TILT_DEG).abs() < 1e-3, "min δ {}", min.1);
        assert!(all.iter().all(|&(_, d)| d.abs() <= AXIAL_TILT_DEG));
    }

    /// The two solstices of the fit are mirror images (δ(355) = −δ(172) to
    /// rounding), so the hemispheres swap: Q(φ, June) = Q(−φ, December).
    #[test]
    fn solstices_mirror_the_hemispheres() {
        for i in 0..=36 {
            let lat = -90.0 + 5.0 * f64::from(i);
            let june = daily_mean_insolation(lat, JUNE_SOLSTICE_DAY).unwrap();
            let december = daily_mean_insolation(-lat, DECEMBER_SOLSTICE_DAY).unwrap();
            assert!(
                (june - december).abs() < 1e-9,
                "lat {lat}: {june} vs {december}"
            );
        }
    }

    /// Noon elevation: 90° at the equator at the equinox, δ at the north
    /// pole, the sun overhead at the Tropic of Cancer in June, below the
    /// horizon in polar night. Exact up to 1e-12°.
    #[test]
    fn noon_elevation_cases() {
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        let d_june = declination_deg(JUNE_SOLSTICE_DAY).unwrap();
        assert!(close(
            noon_elevation_deg(0.0, MARCH_EQUINOX_DAY).unwrap(),
            90.0
        ));
        assert!(close(
            noon_elevation_deg(90.0, JUNE_SOLSTICE_DAY).unwrap(),
            d_june
        ));
        assert!(close(
            noon_elevation_deg(d_june, JUNE_SOLSTICE_DAY).unwrap(),
            90.0
        ));
        assert!(close(
            noon_elevation_deg(-90.0, JUNE_SOLSTICE_DAY).unwrap(),
            -d_june
        ));
        // Latitude 45° N in December: 90 − (45 + 23.44) ≈ 21.56°.
        let d_dec = declination_deg(DECEMBER_SOLSTICE_DAY).unwrap();
        let expect = 90.0 - (45.0 - d_dec);
        assert!(close(
            noon_elevation_deg(45.0, DECEMBER_SOLSTICE_DAY).unwrap(),
            expect
        ));
        assert!(noon_elevation_deg(80.0, DECEMBER_SOLSTICE_DAY).unwrap() < 0.0);
    }

    /// Bad input is refused with a message naming the parameter.
    #[test]
    fn bad_input_names_the_parameter() {
        for lat in [90.5, -91.0, f64::NAN, f64::INFINITY] {
            let err = daily_mean_insolation(lat, 100).unwrap_err();
            assert!(err.to_string().starts_with("lat_deg:"), "{err}");
            assert!(noon_elevation_deg(lat, 100).is_err());
        }
        for day in [0, 367, u32::MAX] {
            let err = daily_mean_insolation(0.0, day).unwrap_err();
            assert!(err.to_string().starts_with("day:"), "{err}");
            assert!(declination_deg(day).is_err());
            assert!(sun_direction(day).is_err());
            assert!(insolation_profile(day, 10).is_err());
        }
        for n in [0, 1, MAX_PROFILE_POINTS + 1] {
            let err = insolation_profile(100, n).unwrap_err();
            assert!(err.to_string().starts_with("n:"), "{err}");
        }
    }

    /// The profile spans −90..=90 evenly and its values are the pointwise
    /// function's, bit for bit.
    #[test]
    fn profile_is_the_pointwise_function_on_an_even_grid() {
        let profile = insolation_profile(JUNE_SOLSTICE_DAY, 181).unwrap();
        assert_eq!(profile.len(), 181);
        assert_eq!(profile[0].0, -90.0);
        assert_eq!(profile[180].0, 90.0);
        for (i, &(lat, q)) in profile.iter().enumerate() {
            assert!((lat - (-90.0 + i as f64)).abs() < 1e-12);
            assert_eq!(q, daily_mean_insolation(lat, JUNE_SOLSTICE_DAY).unwrap());
        }
    }

    /// The sun direction is a unit vector at elevation δ above the equator
    /// (within 1e-12 rad), in front of the viewer (+z) and to the left (−x).
    #[test]
    fn sun_direction_has_elevation_delta_and_faces_front_left() {
        for day in [
            1,
            MARCH_EQUINOX_DAY,
            JUNE_SOLSTICE_DAY,
            200,
            DECEMBER_SOLSTICE_DAY,
        ] {
            let s = sun_direction(day).unwrap();
            let delta = declination_deg(day).unwrap().to_radians();
            assert!((s.length() - 1.0).abs() < 1e-12);
            assert!((s.y.asin() - delta).abs() < 1e-12, "day {day}: {s}");
            assert!(s.x < 0.0 && s.z > 0.0 && (s.x + s.z).abs() < 1e-12);
        }
    }
}

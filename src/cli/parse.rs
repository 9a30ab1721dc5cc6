//! Pure parsers for the command line's values: one function per kind of
//! value, each returning the message shown after `error: --flag: `.

use glam::{DVec3, Vec3};
use shadelab::render::MAX_SIZE;
use shadelab::shade::MAX_SHININESS;
use shadelab::{Model, PixelMode};
use std::fmt;

/// A user-supplied value as shown inside quotes in a message: control
/// characters (a newline would break the one-line error) are escaped.
fn shown(s: &str) -> String {
    s.escape_debug().to_string()
}

/// A finite f32, or `None` (also for values like `1e39` that overflow f32).
fn finite_f32(s: &str) -> Option<f32> {
    s.trim().parse::<f32>().ok().filter(|v| v.is_finite())
}

/// Three comma-separated finite numbers, or `None`.
fn three(s: &str) -> Option<[f64; 3]> {
    let parts: Vec<&str> = s.split(',').collect();
    let [a, b, c] = parts.as_slice() else {
        return None;
    };
    let mut out = [0.0; 3];
    for (o, p) in out.iter_mut().zip([a, b, c]) {
        *o = p.trim().parse::<f64>().ok().filter(|v| v.is_finite())?;
    }
    Some(out)
}

/// A reflection coefficient (`--ka`, `--kd`, `--ks`), and the other
/// non-negative factors (`--sigma`, `--bump-strength`): finite, 0 to 1e7
/// ([`shadelab::shade::MAX_COEFFICIENT`], also the largest bump strength).
pub fn coefficient(s: &str) -> Result<f32, String> {
    finite_f32(s)
        .filter(|&v| shadelab::shade::limits::is_coefficient(v))
        .ok_or_else(|| format!("expected a finite number from 0 to 1e7, got '{}'", shown(s)))
}

/// The specular exponent: 0 to 10⁷.
pub fn shininess(s: &str) -> Result<f32, String> {
    finite_f32(s)
        .filter(|v| (0.0..=MAX_SHININESS).contains(v))
        .ok_or_else(|| format!("expected a number from 0 to 1e7, got '{}'", shown(s)))
}

/// An angle in degrees: any finite number.
pub fn degrees(s: &str) -> Result<f32, String> {
    finite_f32(s).ok_or_else(|| format!("expected a finite angle in degrees, got '{}'", shown(s)))
}

/// The aa error bound: finite and > 0.
pub fn tolerance(s: &str) -> Result<f32, String> {
    finite_f32(s)
        .filter(|&v| v > 0.0)
        .ok_or_else(|| format!("expected a finite number > 0, got '{}'", shown(s)))
}

/// The number of timed frames: a whole number ≥ 1.
pub fn repeat(s: &str) -> Result<u64, String> {
    s.trim()
        .parse::<u64>()
        .ok()
        .filter(|&n| n >= 1)
        .ok_or_else(|| format!("expected a whole number of frames ≥ 1, got '{}'", shown(s)))
}

/// `--model`: one of the lecture's models or a physically based BRDF.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelChoice {
    Lecture(Model),
    /// A BRDF by its name (see [`BRDF_NAMES`]); its parameters come from
    /// their own flags.
    Brdf(&'static str),
}

/// The BRDF spellings `--model` accepts.
pub const BRDF_NAMES: [&str; 8] = [
    "lambert-brdf",
    "phong-normalized",
    "blinn-phong-normalized",
    "blinn-phong-conserving",
    "oren-nayar",
    "cook-torrance",
    "ward",
    "retroreflective",
];

impl fmt::Display for ModelChoice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelChoice::Lecture(m) => write!(f, "{m}"),
            ModelChoice::Brdf(name) => f.write_str(name),
        }
    }
}

/// The reflection model, by the library's names (case-insensitive).
pub fn model(s: &str) -> Result<ModelChoice, String> {
    let lower = s.trim().to_ascii_lowercase();
    if let Ok(m) = lower.parse::<Model>() {
        return Ok(ModelChoice::Lecture(m));
    }
    BRDF_NAMES
        .into_iter()
        .find(|&n| n == lower)
        .map(ModelChoice::Brdf)
        .ok_or_else(|| {
            format!(
                "expected lambert, phong, blinn-phong, {}, got '{}'",
                BRDF_NAMES.join(", "),
                shown(s)
            )
        })
}

/// A BRDF parameter in [0, 1] (`--albedo`, `--f0`, `--retro-weight`).
pub fn unit(s: &str) -> Result<f32, String> {
    finite_f32(s)
        .filter(|v| (0.0..=1.0).contains(v))
        .ok_or_else(|| format!("expected a number from 0 to 1, got '{}'", shown(s)))
}

/// A microfacet roughness (`--alpha`, `--alpha-x`, `--alpha-y`): 1e-4 to 10.
pub fn roughness(s: &str) -> Result<f32, String> {
    use shadelab::shade::brdf::{MAX_ALPHA, MIN_ALPHA};
    finite_f32(s)
        .filter(|v| (MIN_ALPHA..=MAX_ALPHA).contains(v))
        .ok_or_else(|| {
            format!(
                "expected a roughness from {MIN_ALPHA} to {MAX_ALPHA}, got '{}'",
                shown(s)
            )
        })
}

/// A mesh `uv:N` or `ico:N`.
pub fn mesh(s: &str) -> Result<String, String> {
    s.trim()
        .parse::<shadelab::render::mesh::MeshKind>()
        .map(|k| k.to_string())
        .map_err(|e| e.to_string())
}

/// The pixel mode (case-insensitive).
pub fn pixel(s: &str) -> Result<PixelMode, String> {
    s.trim()
        .to_ascii_lowercase()
        .parse()
        .map_err(|_| format!("expected centre (or center) or aa, got '{}'", shown(s)))
}

/// A linear RGB colour `R,G,B`; it prints back in the form it parses from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rgb(pub Vec3);

impl fmt::Display for Rgb {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{},{},{}", self.0.x, self.0.y, self.0.z)
    }
}

/// A colour: three comma-separated finite numbers from 0 to 1e6
/// ([`shadelab::shade::MAX_COLOR`]; values above 1 are brighter than white,
/// not clamped).
pub fn rgb(s: &str) -> Result<Rgb, String> {
    three(s)
        .map(|c| DVec3::from_array(c).as_vec3())
        .filter(|&c| shadelab::shade::limits::is_color(c))
        .map(Rgb)
        .ok_or_else(|| {
            format!(
                "expected a colour R,G,B of three comma-separated finite numbers from 0 to 1e6, got '{}'",
                shown(s)
            )
        })
}

/// A light direction `X,Y,Z` (toward the light), normalised: any finite
/// non-zero vector. A vector already of unit length to f32 precision is kept
/// bit for bit, so `0,0,1` or a printed unit vector means exactly itself.
pub fn direction(s: &str) -> Result<Vec3, String> {
    let Some(d) = three(s) else {
        return Err(format!(
            "expected a direction X,Y,Z of three comma-separated finite numbers, got '{}'",
            shown(s)
        ));
    };
    let zero = || format!("expected a non-zero direction X,Y,Z, got '{}'", shown(s));
    let d = DVec3::from_array(d);
    let as_typed = d.as_vec3();
    if as_typed.is_finite()
        && (as_typed.as_dvec3().length() - 1.0).abs() <= 2.0 * f64::from(f32::EPSILON)
    {
        return Ok(as_typed);
    }
    // Scale by the largest component first so neither tiny nor huge vectors
    // underflow or overflow on the way to unit length.
    let scale = d.abs().max_element();
    if scale == 0.0 {
        return Err(zero());
    }
    let unit = (d / scale).normalize().as_vec3();
    if unit.is_finite() && unit != Vec3::ZERO {
        Ok(unit)
    } else {
        Err(zero())
    }
}

/// The image size in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Size {
    pub width: usize,
    pub height: usize,
}

impl fmt::Display for Size {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.width == self.height {
            write!(f, "{}", self.width)
        } else {
            write!(f, "{}x{}", self.width, self.height)
        }
    }
}

/// `W` (a square) or `WxH` (`X` and `×` accepted too), each side 1 to
/// [`MAX_SIZE`].
pub fn size(s: &str) -> Result<Size, String> {
    let err = || {
        format!(
            "expected W or WxH with each side 1 to {MAX_SIZE} pixels, got '{}'",
            shown(s)
        )
    };
    let side = |t: &str| {
        t.trim()
            .parse::<usize>()
            .ok()
            .filter(|v| (1..=MAX_SIZE).contains(v))
    };
    let parts: Vec<&str> = s.split(['x', 'X', '×']).collect();
    match parts.as_slice() {
        [w] => side(w).map(|w| Size {
            width: w,
            height: w,
        }),
        [w, h] => side(w).zip(side(h)).map(|(w, h)| Size {
            width: w,
            height: h,
        }),
        _ => None,
    }
    .ok_or_else(err)
}

/// One `--light SPEC`: `dir:X,Y,Z`, `point:X,Y,Z` or
/// `spot:X,Y,Z:DX,DY,DZ:HALF_ANGLE_DEG[:EXPONENT[:INNER_DEG]]`, each
/// optionally followed by `@R,G,B`. The light's colour is `None` when no `@`
/// part is given (then `--light-color`, or white, applies).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightSpec {
    pub light: shadelab::Light,
    pub color: Option<Vec3>,
}

impl fmt::Display for LightSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", self.light)
    }
}

const LIGHT_FORMS: &str = "dir:X,Y,Z, point:X,Y,Z or spot:X,Y,Z:DX,DY,DZ:HALF_ANGLE[:EXPONENT[:INNER]], optionally followed by @R,G,B";

pub fn light_spec(s: &str) -> Result<LightSpec, String> {
    use shadelab::Light;
    let (body, color) = match s.split_once('@') {
        Some((b, c)) => (b, Some(rgb(c).map_err(|e| format!("after '@': {e}"))?.0)),
        None => (s, None),
    };
    let expected = || format!("expected {LIGHT_FORMS}, got '{}'", shown(s));
    let (kind, rest) = body.split_once(':').ok_or_else(expected)?;
    let point = |t: &str, what: &str| {
        three(t)
            .map(|p| DVec3::from_array(p).as_vec3())
            .filter(|&p| shadelab::shade::limits::is_position(p))
            .ok_or_else(|| {
                format!(
                    "expected the {what} as X,Y,Z of three finite numbers from -1e12 to 1e12, got '{}' in '{}'",
                    shown(t),
                    shown(s)
                )
            })
    };
    let light = match kind.trim() {
        "dir" => Light::Directional {
            direction: direction(rest)?,
            color: Vec3::ONE,
        },
        "point" => Light::Point {
            position: point(rest, "position")?,
            color: Vec3::ONE,
        },
        "spot" => {
            let parts: Vec<&str> = rest.split(':').collect();
            if !(3..=5).contains(&parts.len()) {
                return Err(expected());
            }
            let position = point(parts[0], "position")?;
            let axis = direction(parts[1]).map_err(|e| format!("spot axis: {e}"))?;
            let angle = |t: &str, what: &str, max: f32| {
                finite_f32(t)
                    .filter(|v| (0.0..=max).contains(v))
                    .ok_or_else(|| {
                        format!(
                            "expected the {what} in degrees from 0 to {max}, got '{}' in '{}'",
                            shown(t),
                            shown(s)
                        )
                    })
            };
            let half = angle(parts[2], "half-angle", 180.0)?;
            let exponent = parts
                .get(3)
                .map(|t| shininess(t).map_err(|e| format!("spot exponent: {e}")))
                .transpose()?
                .unwrap_or(0.0);
            let inner = parts
                .get(4)
                .map(|t| angle(t, "inner half-angle", half))
                .transpose()?;
            Light::Spot {
                position,
                direction: axis,
                half_angle_deg: half,
                exponent,
                inner_deg: inner,
                color: Vec3::ONE,
            }
        }
        _ => return Err(expected()),
    };
    Ok(LightSpec { light, color })
}

/// `--view AZ,EL`: two finite angles in degrees.
pub fn view(s: &str) -> Result<(f32, f32), String> {
    let parts: Vec<&str> = s.split(',').collect();
    if let [a, e] = parts.as_slice()
        && let (Some(a), Some(e)) = (finite_f32(a), finite_f32(e))
    {
        return Ok((a, e));
    }
    Err(format!(
        "expected AZ,EL, two comma-separated angles in degrees, got '{}'",
        shown(s)
    ))
}

/// `--perspective FOV`: the vertical field of view, strictly between 0 and
/// 180 degrees.
pub fn fov(s: &str) -> Result<f32, String> {
    finite_f32(s)
        .filter(|v| *v > 0.0 && *v < 180.0)
        .ok_or_else(|| {
            format!(
                "expected a field of view in degrees, greater than 0 and less than 180, got '{}'",
                shown(s)
            )
        })
}

/// `--scale SX,SY,SZ`: three factors from 1e-6 to 1e6.
pub fn scale(s: &str) -> Result<Vec3, String> {
    let max = shadelab::render::MAX_SCALE;
    three(s)
        .map(|c| DVec3::from_array(c).as_vec3())
        .filter(|c| c.to_array().iter().all(|v| (1.0 / max..=max).contains(v)))
        .ok_or_else(|| {
            format!(
                "expected SX,SY,SZ, three scale factors from 1e-6 to 1e6, got '{}'",
                shown(s)
            )
        })
}

/// A latitude in degrees, −90 to 90.
pub fn latitude(s: &str) -> Result<f32, String> {
    finite_f32(s)
        .filter(|v| (-90.0..=90.0).contains(v))
        .ok_or_else(|| {
            format!(
                "expected a latitude in degrees from -90 to 90, got '{}'",
                shown(s)
            )
        })
}

/// A day of the year, 1 (1 January) to 366.
pub fn day(s: &str) -> Result<u32, String> {
    s.trim()
        .parse::<u32>()
        .ok()
        .filter(|d| (1..=366).contains(d))
        .ok_or_else(|| {
            format!(
                "expected a day of the year from 1 (1 January) to 366, got '{}'",
                shown(s)
            )
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coefficients_are_finite_and_non_negative() {
        assert_eq!(coefficient("0.25"), Ok(0.25));
        assert_eq!(coefficient(" 0 "), Ok(0.0));
        assert_eq!(coefficient("3"), Ok(3.0));
        assert_eq!(coefficient("1e7"), Ok(1e7));
        for bad in [
            "-0.1", "nan", "NaN", "inf", "-inf", "1e39", "1.0001e7", "", "x", "1,2",
        ] {
            let e = coefficient(bad).unwrap_err();
            assert!(
                e.starts_with("expected a finite number from 0 to 1e7"),
                "{bad}: {e}"
            );
        }
    }

    #[test]
    fn shininess_range() {
        assert_eq!(shininess("0"), Ok(0.0));
        assert_eq!(shininess("1e7"), Ok(1e7));
        assert_eq!(shininess("32"), Ok(32.0));
        for bad in ["-1", "1.0001e7", "1e8", "nan", "inf"] {
            assert!(shininess(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn angles_tolerance_and_repeat() {
        assert_eq!(degrees("-30"), Ok(-30.0));
        assert!(degrees("nan").is_err());
        assert!(degrees("inf").is_err());
        assert_eq!(tolerance("1e-4"), Ok(1e-4));
        for bad in ["0", "-1e-5", "nan", "inf"] {
            assert!(tolerance(bad).is_err(), "{bad}");
        }
        assert_eq!(repeat("500"), Ok(500));
        for bad in ["0", "-1", "1.5", "x", ""] {
            assert!(repeat(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn model_and_pixel_names() {
        assert_eq!(
            model("blinn-phong"),
            Ok(ModelChoice::Lecture(Model::BlinnPhong))
        );
        assert_eq!(model("Phong"), Ok(ModelChoice::Lecture(Model::Phong)));
        assert_eq!(model("lambert"), Ok(ModelChoice::Lecture(Model::Lambert)));
        assert!(model("gouraud").unwrap_err().contains("'gouraud'"));
        assert_eq!(pixel("centre"), Ok(PixelMode::Centre));
        assert_eq!(pixel("center"), Ok(PixelMode::Centre));
        assert_eq!(pixel("aa"), Ok(PixelMode::Aa));
        assert!(pixel("ssaa").is_err());
    }

    #[test]
    fn colours() {
        assert_eq!(rgb("1,0.5,0"), Ok(Rgb(Vec3::new(1.0, 0.5, 0.0))));
        assert_eq!(rgb(" 2 , 2 , 2 "), Ok(Rgb(Vec3::splat(2.0))));
        assert_eq!(rgb("1e6,0,0"), Ok(Rgb(Vec3::new(1e6, 0.0, 0.0))));
        for bad in [
            "1,2", "1,2,3,4", "a,b,c", "-1,0,0", "nan,0,0", "0,inf,0", "1e39,0,0", "0,2e6,0", "",
            "1;2;3",
        ] {
            let e = rgb(bad).unwrap_err();
            assert!(e.starts_with("expected a colour R,G,B"), "{bad}: {e}");
        }
    }

    #[test]
    fn colour_display_round_trips() {
        for c in [Vec3::ONE, Vec3::new(0.1, 0.7, 1e-5), Vec3::ZERO] {
            assert_eq!(rgb(&Rgb(c).to_string()), Ok(Rgb(c)));
        }
    }

    #[test]
    fn directions_are_normalised() {
        assert_eq!(direction("0,0,1"), Ok(Vec3::Z));
        assert_eq!(direction("2,0,0"), Ok(Vec3::X));
        assert_eq!(
            direction("0,-1e-30,0"),
            Ok(Vec3::NEG_Y),
            "tiny vectors normalise"
        );
        assert_eq!(
            direction("1e300,0,0"),
            Ok(Vec3::X),
            "huge vectors normalise"
        );
        let d = direction("-1,1,1").unwrap();
        assert!((d.length() - 1.0).abs() < 1e-6);
        assert!((d - Vec3::new(-1.0, 1.0, 1.0) / 3f32.sqrt()).length() < 1e-6);
    }

    #[test]
    fn unit_directions_are_kept_exactly() {
        let d = shadelab::shade::az_el_to_dir(30.0, 60.0);
        let text = format!("{},{},{}", d.x, d.y, d.z);
        assert_eq!(direction(&text), Ok(d));
    }

    #[test]
    fn bad_directions() {
        assert_eq!(
            direction("0,0,0").unwrap_err(),
            "expected a non-zero direction X,Y,Z, got '0,0,0'"
        );
        assert!(direction("-0,0,0").unwrap_err().contains("non-zero"));
        for bad in ["1,2", "a,b,c", "nan,0,1", "0,0,inf", "1,2,3,4", ""] {
            let e = direction(bad).unwrap_err();
            assert!(e.starts_with("expected a direction X,Y,Z"), "{bad}: {e}");
        }
    }

    #[test]
    fn sizes() {
        assert_eq!(
            size("512"),
            Ok(Size {
                width: 512,
                height: 512
            })
        );
        assert_eq!(
            size("64x48"),
            Ok(Size {
                width: 64,
                height: 48
            })
        );
        assert_eq!(
            size("64X48"),
            Ok(Size {
                width: 64,
                height: 48
            })
        );
        assert_eq!(
            size("64×48"),
            Ok(Size {
                width: 64,
                height: 48
            })
        );
        assert_eq!(
            size("16384"),
            Ok(Size {
                width: MAX_SIZE,
                height: MAX_SIZE
            })
        );
        for bad in [
            "0", "16385", "64x0", "0x64", "64x", "x64", "axb", "-1", "64x48x2", "1.5", "",
        ] {
            let e = size(bad).unwrap_err();
            assert!(e.starts_with("expected W or WxH"), "{bad}: {e}");
        }
        for s in [
            Size {
                width: 3,
                height: 3,
            },
            Size {
                width: 64,
                height: 48,
            },
        ] {
            assert_eq!(size(&s.to_string()), Ok(s));
        }
    }

    #[test]
    fn values_are_escaped_in_messages() {
        let e = coefficient("1\n2").unwrap_err();
        assert!(!e.contains('\n'), "{e}");
    }
}

//! Slide figures: each of the lecture's diagrams drawn for a scene, so
//! `shadelab render --diagram …` and the lessons share one entry point.

use super::Scene;
use super::diagram::{
    self, CubeParams, GonioParams, InsolationParams, LobesParams, PtmErrorParams, VectorsParams,
};
use super::ptm::{hemisphere_lights, light_xy, ptm_error_table};
use super::texture::{Bump, DEFAULT_STRENGTH, HeightSource};
use crate::shade::brdf::BrdfInput;
use crate::shade::{HalfVector, light_factors, seasons};
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

/// The lecture's diagrams.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum DiagramKind {
    /// The goniometric (polar) diagram of the scene's reflection model in
    /// the plane of incidence.
    Gonio,
    /// The cos^n α family.
    Lobes,
    /// N, L, V, R and H at a surface point.
    Vectors,
    /// The cube's top face against the cube rotated.
    Cube,
    /// Daily-mean insolation against latitude.
    Insolation,
    /// The relighting error of a polynomial texture map per light direction.
    PtmError,
}

impl DiagramKind {
    pub const ALL: [DiagramKind; 6] = [
        DiagramKind::Gonio,
        DiagramKind::Lobes,
        DiagramKind::Vectors,
        DiagramKind::Cube,
        DiagramKind::Insolation,
        DiagramKind::PtmError,
    ];

    /// The command-line spelling.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            DiagramKind::Gonio => "gonio",
            DiagramKind::Lobes => "lobes",
            DiagramKind::Vectors => "vectors",
            DiagramKind::Cube => "cube",
            DiagramKind::Insolation => "insolation",
            DiagramKind::PtmError => "ptm-error",
        }
    }
}

impl std::str::FromStr for DiagramKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        DiagramKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                format!(
                    "expected gonio, lobes, vectors, cube, insolation or ptm-error, got '{}'",
                    s.escape_debug()
                )
            })
    }
}

/// A diagram and its parameters; each kind reads the ones it needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[serde(default)]
pub struct DiagramRequest {
    pub kind: DiagramKind,
    /// Gonio and vectors: the angle of L from N, degrees (light from the left).
    pub theta_i_deg: f64,
    /// Vectors: the angle of V from N, degrees (positive to the right).
    pub theta_o_deg: f64,
    /// Cube: the rotation, degrees.
    pub angle_deg: f64,
    /// Insolation: the days of the year plotted.
    pub days: Vec<u32>,
    /// Lobes: the exponents n of cos^n α.
    pub exponents: Vec<f64>,
    /// Gonio: the title; `None` names the scene's model. A question's choice
    /// diagrams are drawn untitled, so the title cannot give the answer away.
    pub title: Option<String>,
}

impl Default for DiagramRequest {
    fn default() -> Self {
        Self {
            kind: DiagramKind::Gonio,
            theta_i_deg: 30.0,
            theta_o_deg: 20.0,
            angle_deg: 60.0,
            days: vec![
                seasons::MARCH_EQUINOX_DAY,
                seasons::JUNE_SOLSTICE_DAY,
                seasons::DECEMBER_SOLSTICE_DAY,
            ],
            exponents: diagram::DEFAULT_EXPONENTS.to_vec(),
            title: None,
        }
    }
}

/// The reflected radiance toward θo (radians, signed: negative on the
/// light's side) in the plane of incidence, for a white light of
/// irradiance E = 1 at incidence θi from the left: f(ωi, ωo)·E·cos θi for
/// a BRDF, the lecture's kd·max(0, N·L) + ks·spec for its models (no ambient).
#[must_use]
pub fn reflected_radiance(scene: &Scene, theta_i: f64, theta_o: f64) -> f64 {
    let n = Vec3::Z;
    let wi = Vec3::new(-theta_i.sin() as f32, 0.0, theta_i.cos() as f32);
    let wo = Vec3::new(theta_o.sin() as f32, 0.0, theta_o.cos() as f32);
    let m = &scene.material;
    let cos_i = f64::from(n.dot(wi).max(0.0));
    let value = match &scene.brdf {
        Some(brdf) => {
            let f = brdf.eval(&BrdfInput {
                n,
                wi,
                wo,
                tangent: Vec3::X,
            });
            f64::from(f.total()) * cos_i
        }
        None => {
            let hv = HalfVector::new_f32(wi, wo);
            let (d, s) = light_factors(scene.model, m.shininess, n, wi, &hv);
            f64::from(m.kd * d + m.ks * s)
        }
    };
    if value.is_finite() {
        value.max(0.0)
    } else {
        0.0
    }
}

/// The scene's model as the diagram's title.
fn model_title(scene: &Scene) -> String {
    let m = &scene.material;
    match &scene.brdf {
        Some(b) => b.name().to_string(),
        None => format!(
            "{}  (kd = {}, ks = {}, n = {})",
            scene.model, m.kd, m.ks, m.shininess
        ),
    }
}

/// Draws `request` for `scene` at `width`×`height`.
pub fn draw(
    request: &DiagramRequest,
    scene: &Scene,
    width: u32,
    height: u32,
) -> Result<tiny_skia::Pixmap, String> {
    let e = |e: diagram::DiagramError| e.to_string();
    // The request's own field names in messages (the diagrams name theirs).
    let range = |name: &str, v: f64, lo: f64, hi: f64, hi_open: bool| {
        let ok = v.is_finite() && v >= lo && if hi_open { v < hi } else { v <= hi };
        if ok {
            Ok(())
        } else {
            Err(format!(
                "{name}: expected {lo} to {hi} degrees{}, got {v}",
                if hi_open {
                    " (not including the end)"
                } else {
                    ""
                }
            ))
        }
    };
    match request.kind {
        DiagramKind::Gonio | DiagramKind::Vectors => {
            range("theta_i_deg", request.theta_i_deg, 0.0, 90.0, true)?;
        }
        DiagramKind::Cube => range("angle_deg", request.angle_deg, 0.0, 90.0, true)?,
        _ => {}
    }
    if request.kind == DiagramKind::Vectors
        && (request.theta_o_deg.is_nan() || request.theta_o_deg.abs() >= 90.0)
    {
        return Err(format!(
            "theta_o_deg: expected an angle strictly between -90 and 90 degrees, got {}",
            request.theta_o_deg
        ));
    }
    match request.kind {
        DiagramKind::Gonio => {
            let theta_i = request.theta_i_deg.to_radians();
            let radiance = |theta_o: f64| reflected_radiance(scene, theta_i, theta_o);
            let title = request.title.clone().unwrap_or_else(|| model_title(scene));
            diagram::gonio(
                &GonioParams {
                    theta_i_deg: request.theta_i_deg,
                    model_name: &title,
                    radiance: &radiance,
                },
                width,
                height,
            )
            .map_err(e)
        }
        DiagramKind::Lobes => diagram::lobes(
            &LobesParams {
                exponents: request.exponents.clone(),
            },
            width,
            height,
        )
        .map_err(e),
        DiagramKind::Vectors => diagram::vectors(
            &VectorsParams {
                light_deg: -request.theta_i_deg,
                view_deg: request.theta_o_deg,
            },
            width,
            height,
        )
        .map_err(e),
        DiagramKind::Cube => diagram::cube(
            &CubeParams {
                angle_deg: request.angle_deg,
            },
            width,
            height,
        )
        .map_err(e),
        DiagramKind::Insolation => {
            let mut series = Vec::new();
            for &day in &request.days {
                let profile = seasons::insolation_profile(day, 181).map_err(|e| e.to_string())?;
                series.push((format!("day {day}"), profile));
            }
            let named: Vec<(&str, Vec<(f64, f64)>)> = series
                .iter()
                .map(|(label, p)| (label.as_str(), p.clone()))
                .collect();
            diagram::insolation(
                &InsolationParams {
                    title: "Daily-mean insolation at the top of the atmosphere",
                    series: &named,
                },
                width,
                height,
            )
            .map_err(e)
        }
        DiagramKind::PtmError => {
            let bump = ptm_bump(scene)?;
            let fit = hemisphere_lights(12);
            let test: Vec<Vec2> = (0..6)
                .flat_map(|ring| {
                    let el = 8.0 + 14.0 * ring as f64;
                    (0..16).map(move |a| light_xy(el, 22.5 * a as f64 + 7.0))
                })
                .chain([Vec2::ZERO])
                .collect();
            let rows = ptm_error_table(&bump, 48, &fit, &test).map_err(|e| e.to_string())?;
            let samples: Vec<(f64, f64, f64)> = rows
                .iter()
                .map(|r| (f64::from(r.lu), f64::from(r.lv), r.rms))
                .collect();
            diagram::ptm_error(
                &PtmErrorParams {
                    title: "PTM relighting error (RMS) per light direction",
                    samples: &samples,
                },
                width,
                height,
            )
            .map_err(e)
        }
    }
}

/// The patch's height map for the PTM figure: the scene's bump map, or
/// round bumps at the default strength.
fn ptm_bump(scene: &Scene) -> Result<Bump, String> {
    match super::toolbox::scene_bump(scene)? {
        Some(b) => Ok(b),
        None => Bump::new(HeightSource::Bumps, DEFAULT_STRENGTH).map_err(|e| e.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shade::Model;
    use crate::shade::brdf::Brdf;

    /// A Lambertian BRDF reflects the same radiance every way: ρ/π·cos θi.
    #[test]
    fn lambert_brdf_is_a_semicircle() {
        let scene = Scene {
            brdf: Some(Brdf::LambertBrdf { albedo: 0.8 }),
            ..Scene::default()
        };
        let ti = 40f64.to_radians();
        let want = 0.8 / std::f64::consts::PI * ti.cos();
        for k in -8..=8 {
            let to = f64::from(k) * 0.19;
            assert!((reflected_radiance(&scene, ti, to) - want).abs() < 1e-6);
        }
    }

    /// The lecture's Phong lobe peaks in the mirror direction.
    #[test]
    fn phong_lobe_peaks_at_the_mirror() {
        let scene = Scene {
            model: Model::Phong,
            ..Scene::default()
        };
        let ti = 35f64.to_radians();
        let at = |d: f64| reflected_radiance(&scene, ti, d.to_radians());
        assert!(at(35.0) > at(30.0) && at(35.0) > at(40.0));
    }

    #[test]
    fn every_diagram_draws() {
        for kind in DiagramKind::ALL {
            let req = DiagramRequest {
                kind,
                ..DiagramRequest::default()
            };
            let pixmap = draw(&req, &Scene::default(), 160, 120).expect("draws");
            assert_eq!((pixmap.width(), pixmap.height()), (160, 120));
            assert_eq!(kind.name().parse::<DiagramKind>(), Ok(kind));
        }
    }
}

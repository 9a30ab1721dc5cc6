//! Per-frame constants: everything that does not change from pixel to pixel
//! is worked out once here, in f64 where it matters, then rounded.

use super::adaptive::NARROW_LOBE_PIXELS;
use super::{RenderSettings, Scene};
use crate::shade::{HalfVector, Light, Model, near_suffices};
use glam::{DVec3, Vec3};

/// A light prepared for one frame.
#[derive(Debug, Clone)]
pub(crate) struct FrameLight {
    pub kind: FrameLightKind,
    /// light colour · kd · diffuse colour.
    pub kd: [f32; 3],
    /// light colour · ks · specular colour.
    pub ks: [f32; 3],
    /// Whether the diffuse term can be non-zero anywhere.
    pub diffuse: bool,
    /// Whether the specular term can be non-zero anywhere.
    pub specular: bool,
    /// The terminator as a plane: on the unit sphere, N·L > 0 ⟺ N·a > b.
    pub plane_a: DVec3,
    pub plane_b: f64,
    /// Whether the highlight is narrower than a few pixels, so that pixels
    /// near it must be integrated by the hard-pixel rule.
    pub narrow: bool,
    /// Where the highlight sits and how far it reaches, if that is known.
    pub lobe: Option<Lobe>,
    /// Whether the lobe may be taken by [`crate::shade::pow_1m_near()`]: the
    /// factor it drops is below this light's cull level.
    pub near: bool,
    /// For small exponents, where the lobe's cosine changes sign: a kink the
    /// integration rules must not straddle.
    pub kink: Option<Kink>,
}

/// The curve where a lobe's cosine (N·H or R·V) is 0. max(0, cos)^n is only
/// C^⌈n−1⌉ there, which matters to the pixel rules for n < [`KINK_BELOW`].
#[derive(Debug, Clone, Copy)]
pub(crate) enum Kink {
    /// Blinn-Phong with a directional light: the plane N·H = 0.
    Plane(DVec3),
    /// Any other lobe: found numerically from [`Kink::value`].
    Numeric(Model),
}

/// Exponents from which max(0, cos)^n is smooth enough to ignore its kink.
pub(crate) const KINK_BELOW: f32 = 8.0;

impl FrameLight {
    /// L at a point of the unit sphere, in f64.
    pub fn dir_at(&self, n: DVec3) -> DVec3 {
        match self.kind {
            FrameLightKind::Directional { l, .. } => l.as_dvec3().normalize(),
            FrameLightKind::Point { p } => (p.as_dvec3() - n).normalize_or_zero(),
        }
    }
}

impl Kink {
    /// The lobe's cosine at normal `n`: N·H or R·V (V = +z).
    pub fn value(&self, light: &FrameLight, n: DVec3) -> f64 {
        match *self {
            Kink::Plane(h) => n.dot(h),
            Kink::Numeric(model) => {
                let l = light.dir_at(n);
                match model {
                    Model::Phong => 2.0 * n.dot(l) * n.z - l.z,
                    _ => n.dot((l + DVec3::Z).normalize_or_zero()),
                }
            }
        }
    }
}

#[derive(Debug, Clone, Copy)]
pub(crate) enum FrameLightKind {
    /// L and H are the same at every point: H is hoisted out of the loop.
    Directional { l: Vec3, hv: HalfVector },
    /// L = normalize(p − N) per point.
    Point { p: Vec3 },
}

/// The specular highlight of one light, located analytically.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Lobe {
    /// The normal at the peak (N = H) as an image point (its x, y).
    pub peak: (f64, f64),
    /// (R, cos φ₀, sin φ₀): the polar form of the peak normal's (x, z),
    /// with z from `peak`, for [`Lobe::row_reach`] (see
    /// [`Lobe::polar_xz`]).
    pub peak_polar: (f64, f64, f64),
    /// Beyond this image-plane distance from `peak` the specular factor is
    /// provably below `cull` (see `Frame::new`); `None`: no such bound.
    pub cull_radius: Option<f64>,
    /// The lobe's width scale in the image plane (an upper bound).
    pub sigma: f64,
    /// Its width across the radial direction, where the projection
    /// compresses it by the peak normal's z: σ·H_z.
    pub sigma_min: f64,
}

impl Lobe {
    /// [`Lobe::peak_polar`] for a peak, (R, cos φ₀, sin φ₀): a per-frame
    /// constant, so that the per-row [`Lobe::row_reach`] costs a square
    /// root and no trigonometry.
    pub fn polar_xz((hx, hy): (f64, f64)) -> (f64, f64, f64) {
        let hz = (1.0 - hx * hx - hy * hy).max(0.0).sqrt();
        let r = hx.hypot(hz);
        if r > 0.0 {
            (r, hx / r, hz / r)
        } else {
            (0.0, 1.0, 0.0)
        }
    }

    /// The x-interval of the sphere's row at height y where the factor can
    /// exceed `cull`, given the lobe's `cull_radius` r; `None` if empty.
    ///
    /// The bounds behind r (see [`lobe_bounds`]) hold in 3-D: the factor
    /// is below `cull` wherever |N − H| > r, that is N·H < 1 − r²/2. The
    /// points that remain form a cap about H, whose image is an ellipse
    /// inside the circle of radius r about `peak` (18 % smaller for the
    /// target scene's n = 100). On the row, x = a·cos φ and z = a·sin φ
    /// with a = √(1 − y²) and φ ∈ [0, π], so
    /// N·H = a·R·cos(φ − φ₀) + y·H_y, with (R, φ₀) the polar form of
    /// (H_x, H_z): an interval of φ, hence of x.
    pub fn row_reach(&self, r: f64, y: f64) -> Option<(f64, f64)> {
        let hy = self.peak.1;
        let (big_r, cos0, sin0) = self.peak_polar;
        let a = (1.0 - y * y).max(0.0).sqrt();
        let rhs = (1.0 - 0.5 * r * r) - y * hy;
        if a * big_r <= 1e-12 {
            // N·H = y·H_y all along the row (a point, or H = ±Y).
            return (rhs <= 0.0).then_some((-a, a));
        }
        let q = rhs / (a * big_r);
        if q > 1.0 {
            return None;
        }
        // φ ∈ [φ₀ − h, φ₀ + h] ∩ [0, π] with cos h = q: the ends' cosines
        // by the angle-sum formulas, 1 where φ₀ − h < 0 (h > φ₀, that is
        // q < cos φ₀) and −1 where φ₀ + h > π (q < −cos φ₀).
        let q = q.max(-1.0);
        let s = ((1.0 - q) * (1.0 + q)).sqrt();
        let at_lo = if q < cos0 { 1.0 } else { cos0 * q + sin0 * s };
        let at_hi = if q < -cos0 { -1.0 } else { cos0 * q - sin0 * s };
        Some((a * at_hi, a * at_lo))
    }

    /// The index range of the centres x = x0 + k·dx, k ∈ [0, n), of the
    /// row at height y where the factor can exceed the cull level; `None`
    /// if it is not bounded (no cull radius).
    ///
    /// The row's part of the cap ([`Lobe::row_reach`]), widened by a
    /// sample on each side for the rounding of the f32 normals, within the
    /// image-plane circle of the cull radius.
    pub fn row_centres(&self, y: f64, (x0, dx, n): (f64, f64, usize)) -> Option<(usize, usize)> {
        let r = self.cull_radius?;
        let (px, py) = self.peak;
        let dy = (y - py).abs();
        if dy > r {
            return Some((0, 0));
        }
        let half = (r * r - dy * dy).sqrt();
        let (mut xa, mut xb) = (px - half, px + half);
        match self.row_reach(r, y) {
            Some((ca, cb)) => (xa, xb) = (xa.max(ca - dx), xb.min(cb + dx)),
            None => return Some((0, 0)),
        }
        // ⌈ta⌉ and ⌊tb⌋ + 1, clamped to 0..=n, by truncation (⌊·⌋ may be
        // a call into libm here): for t ≥ 0 the truncation is ⌊t⌋, and
        // below 0 both ends clamp to 0 (as NaN does).
        let (ta, tb) = ((xa - x0) / dx, (xb - x0) / dx);
        let k0 = ceil_clamped(ta, n);
        let k1 = if tb >= 0.0 {
            (tb.min(n as f64) as usize + 1).min(n)
        } else {
            0
        };
        Some((k0, k1.max(k0)))
    }
}

/// ⌈t⌉ clamped to 0..=n (NaN: 0), by truncation: ⌈·⌉ may be a call into
/// libm on the baseline target, the truncation is one instruction.
#[inline]
pub(crate) fn ceil_clamped(t: f64, n: usize) -> usize {
    if t > 0.0 {
        let k = t.min(n as f64) as usize;
        (k + usize::from((k as f64) < t)).min(n)
    } else {
        0
    }
}

/// Everything a render needs that is constant over the frame.
#[derive(Debug)]
pub(crate) struct Frame {
    pub width: usize,
    pub height: usize,
    /// ka · Ia · ambient colour.
    pub ambient: [f32; 3],
    pub background: [f32; 3],
    pub model: Model,
    pub shininess: f32,
    pub lights: Vec<FrameLight>,
    pub tolerance: f32,
}

impl Clone for Frame {
    fn clone(&self) -> Self {
        Self {
            lights: self.lights.clone(),
            ..*self
        }
    }

    /// Reuses the lights' allocation (a frame is copied into the one-light
    /// frames on every from-scratch render).
    fn clone_from(&mut self, source: &Self) {
        let mut lights = std::mem::take(&mut self.lights);
        lights.clone_from(&source.lights);
        *self = Self { lights, ..*source };
    }
}

/// The view direction of the lab sphere's orthographic camera.
pub(crate) const VIEW: Vec3 = Vec3::Z;

impl Frame {
    /// Prepares `scene` for rendering with `settings`; `lights` is reused to
    /// avoid an allocation per frame.
    pub fn prepare(&mut self, scene: &Scene, settings: &RenderSettings) {
        let m = &scene.material;
        self.width = settings.width;
        self.height = settings.height;
        self.ambient = (m.ka * scene.ambient_light * m.ambient_color).to_array();
        self.background = scene.background.to_array();
        self.model = scene.model;
        self.shininess = m.shininess;
        self.tolerance = settings.tolerance;
        self.lights.clear();
        // The specular factor is dropped where it is provably below `cull`:
        // a hundredth of the error bound, so culling costs at most 1 % of it.
        let ks_max = (m.ks * m.specular_color).max_element();
        for light in &scene.lights {
            let color = light.color();
            let kd = (color * m.kd * m.diffuse_color).to_array();
            let ks = (color * m.ks * m.specular_color).to_array();
            let diffuse = kd.iter().any(|&c| c > 0.0);
            let specular = scene.model != Model::Lambert && ks.iter().any(|&c| c > 0.0);
            let cull = f64::from(settings.tolerance) * 0.01
                / f64::from((ks_max * color.max_element()).max(1e-30));
            let (kind, plane_a, plane_b, peak_n, c2) = match *light {
                Light::Directional { direction, .. } => {
                    let hv = HalfVector::new(direction, VIEW);
                    let c2 = f64::from(hv.c2);
                    let peak = hv.defined.then_some(hv.h.as_dvec3());
                    (
                        FrameLightKind::Directional { l: direction, hv },
                        direction.as_dvec3(),
                        0.0,
                        peak,
                        c2,
                    )
                }
                // Spot scenes go to the toolbox renderer (see `Scene::is_lab_sphere`).
                Light::Point { position, .. } | Light::Spot { position, .. } => {
                    let peak = point_light_peak(position.as_dvec3());
                    let c2 = peak.map_or(0.0, |n| {
                        let l = (position.as_dvec3() - n).normalize();
                        0.25 * (l + VIEW.as_dvec3()).length_squared()
                    });
                    (
                        FrameLightKind::Point { p: position },
                        position.as_dvec3(),
                        1.0,
                        peak,
                        c2,
                    )
                }
            };
            let lobe = if specular {
                peak_n.map(|h| lobe_bounds(scene.model, f64::from(m.shininess), c2, cull, h, &kind))
            } else {
                None
            };
            let near = specular && near_suffices(f64::from(m.shininess), cull);
            let small_n = specular && m.shininess > 0.0 && m.shininess < KINK_BELOW;
            let kink = match (&kind, scene.model) {
                _ if !small_n => None,
                (FrameLightKind::Directional { hv, .. }, Model::BlinnPhong) => {
                    hv.defined.then(|| Kink::Plane(hv.h.as_dvec3()))
                }
                (_, model) => Some(Kink::Numeric(model)),
            };
            let pixel = 2.2 / settings.width.min(settings.height) as f64;
            let narrow = lobe.is_some_and(|l| l.sigma_min < NARROW_LOBE_PIXELS * pixel);
            self.lights.push(FrameLight {
                narrow,
                near,
                kink,
                kind,
                kd,
                ks,
                diffuse,
                specular,
                plane_a,
                plane_b,
                lobe,
            });
        }
    }

    pub fn empty() -> Self {
        Self {
            width: 1,
            height: 1,
            ambient: [0.0; 3],
            background: [0.0; 3],
            model: Model::Lambert,
            shininess: 0.0,
            lights: Vec::new(),
            tolerance: 1.0,
        }
    }
}

/// The point of the visible hemisphere where N = H for a point light at `p`:
/// the residual H(N) − N is driven to zero by damped Newton steps in the
/// image coordinates (x, y) of N, from the better of two guesses: the point
/// nearest the light (right for a close light) and the bisector of its
/// direction and V (right for a far one). Plain fixed-point iteration
/// N ← normalize(normalize(p − N) + V) is not used: for a close light it
/// oscillates away. `None` when there is no such point (the light inside
/// the sphere, or behind it).
fn point_light_peak(p: DVec3) -> Option<DVec3> {
    let v = VIEW.as_dvec3();
    let normal = |x: f64, y: f64| {
        let z2 = 1.0 - x * x - y * y;
        (z2 > 0.0).then(|| DVec3::new(x, y, z2.sqrt()))
    };
    let residual = |x: f64, y: f64| {
        let n = normal(x, y)?;
        let h = ((p - n).try_normalize()? + v).try_normalize()?;
        Some((h.x - x, h.y - y))
    };
    let size = |(rx, ry): (f64, f64)| rx.hypot(ry);
    let dir = p.try_normalize()?;
    let guesses = [dir, (dir + v).normalize_or_zero()];
    let (mut x, mut y, mut r) = guesses
        .iter()
        .filter_map(|g| Some((g.x, g.y, residual(g.x, g.y)?)))
        .min_by(|a, b| size(a.2).total_cmp(&size(b.2)))?;
    for _ in 0..100 {
        if size(r) < 1e-14 {
            return normal(x, y);
        }
        // The Jacobian by central differences.
        let e = 1e-7;
        let (ax, ay) = residual(x + e, y)?;
        let (bx, by) = residual(x - e, y)?;
        let (cx, cy) = residual(x, y + e)?;
        let (dx, dy) = residual(x, y - e)?;
        let (j00, j10) = ((ax - bx) / (2.0 * e), (ay - by) / (2.0 * e));
        let (j01, j11) = ((cx - dx) / (2.0 * e), (cy - dy) / (2.0 * e));
        let det = j00 * j11 - j01 * j10;
        if det.is_nan() || det.abs() <= 1e-300 {
            return None;
        }
        let (sx, sy) = ((j11 * r.0 - j01 * r.1) / det, (j00 * r.1 - j10 * r.0) / det);
        // Halve the step until the residual shrinks (and N stays visible).
        let mut t = 1.0;
        loop {
            let (nx, ny) = (x - t * sx, y - t * sy);
            if let Some(nr) = residual(nx, ny).filter(|nr| size(*nr) < size(r)) {
                (x, y, r) = (nx, ny, nr);
                break;
            }
            t *= 0.5;
            if t < 1e-12 {
                // No descent left: accept only a residual at rounding level.
                return (size(r) < 1e-10).then(|| normal(x, y)).flatten();
            }
        }
    }
    None
}

/// Bounds on a lobe: how far it reaches in the image plane and its width.
///
/// With d = 1 − N·H = |N − H|²/2 (ρ = |N − H|, which bounds the image
/// distance |(x, y) − (H.x, H.y)| too, since the image point of a normal is
/// its projection), the factor is at most `cull` wherever ρ > r with
///
///   r² = (1 − cull^(1/n)) / k,
///
/// exactly, not through an exponential bound:
/// - Blinn-Phong (k = ½): (1 − d)^n ≤ cull exactly when d ≥ 1 − cull^(1/n).
/// - Phong (k = c²): 1 − R·V ≥ 2c²·d for d ≤ 1, so the factor is at most
///   (1 − c²ρ²)^n; near the other solution of R = V (N = −H) the shader's
///   gate N·L > 0 fails, and between the two the factor is ≤ e^(−2n·c⁴).
///   The bound is used only when that is below `cull` too.
///
/// Only for a directional light (for a point light H moves across the
/// surface). 1 − cull^(1/n) is taken as −expm1(−ln(1/cull)/n), so it keeps
/// its digits at n = 10⁷. It is below ln(1/cull)/n, which the exponential
/// bound e^(−n·k·ρ²) used before put in its place: 7–8 % less area for the
/// target scene's n = 100.
pub(crate) fn lobe_bounds(
    model: Model,
    n: f64,
    c2: f64,
    cull: f64,
    h: DVec3,
    kind: &FrameLightKind,
) -> Lobe {
    let peak = (h.x, h.y);
    let k = match model {
        Model::BlinnPhong => 0.5,
        _ => c2,
    };
    let directional = matches!(kind, FrameLightKind::Directional { .. });
    let ln_cull = (1.0 / cull.max(1e-300)).ln().max(0.0);
    let phong_tail_ok = model != Model::Phong || (-2.0 * n * c2 * c2) < -ln_cull;
    let cull_radius = (directional && n > 0.0 && k > 1e-6 && phong_tail_ok)
        .then(|| (-(-ln_cull / n).exp_m1() / k).sqrt());
    let sigma = if n > 0.0 && k > 1e-6 {
        (1.0 / (2.0 * n * k)).sqrt()
    } else {
        f64::INFINITY
    };
    let sigma_min = sigma * h.z.clamp(1e-3, 1.0);
    Lobe {
        peak,
        peak_polar: Lobe::polar_xz(peak),
        cull_radius,
        sigma,
        sigma_min,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The truncation gives ⌈t⌉ clamped to 0..=n for every t: integers and
    /// their neighbours, halves, the ends of the range and beyond it,
    /// infinities and NaN.
    #[test]
    fn ceil_clamped_is_the_clamped_ceiling() {
        for n in [0usize, 1, 7, 512] {
            let mut ts = vec![
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                -0.0,
                1e300,
                -1e300,
            ];
            for k in -3..=(n as i64 + 3) {
                let k = k as f64;
                ts.extend([k, k + 0.5, k.next_up(), k.next_down()]);
            }
            for t in ts {
                let want = if t.is_nan() {
                    0
                } else {
                    t.ceil().clamp(0.0, n as f64) as usize
                };
                assert_eq!(ceil_clamped(t, n), want, "t = {t:e}, n = {n}");
            }
        }
    }

    /// The cull radius is where the shader's factor falls to the cull
    /// level, exactly: in f64, over normals of the visible hemisphere, the
    /// gated factor is at most `cull` wherever |N − H| > r, and for
    /// Blinn-Phong it exceeds 0.999·cull just inside r (so the radius is
    /// not larger than it need be), for exponents from 1.5 to 10⁷, cull
    /// levels 1e-7 and 1e-3 and lights from head-on to behind.
    #[test]
    fn the_cull_radius_is_where_the_factor_reaches_the_cull_level() {
        let v = DVec3::Z;
        let mut checked = 0usize;
        for l in [
            DVec3::new(1.0, 1.0, 1.0),
            DVec3::new(-0.3, 0.9, -0.2),
            DVec3::new(0.0, 0.0, 1.0),
            DVec3::new(0.8, 0.0, 0.05),
        ] {
            let l = l.normalize();
            let h = (l + v).normalize();
            let c2 = 0.25 * (l + v).length_squared();
            let kind = FrameLightKind::Directional {
                l: l.as_vec3(),
                hv: HalfVector::new(l.as_vec3(), VIEW),
            };
            for model in [Model::BlinnPhong, Model::Phong] {
                for n in [1.5, 8.0, 100.0, 1e3, 1e5, 1e7] {
                    for cull in [1e-7, 1e-3] {
                        let lobe = lobe_bounds(model, n, c2, cull, h, &kind);
                        let Some(r) = lobe.cull_radius else { continue };
                        let factor = |nn: DVec3| {
                            if nn.dot(l) <= 0.0 {
                                return 0.0;
                            }
                            let c = match model {
                                Model::Phong => (2.0 * nn.dot(l) * nn - l).dot(v),
                                _ => nn.dot(h),
                            };
                            c.max(0.0).powf(n)
                        };
                        // Normals at distance r·(1 ± 1e-6) and 1.5r from H, in
                        // 720 directions about it, kept on the visible side.
                        let (e1, e2) = h.any_orthonormal_pair();
                        let mut inside_max = 0.0f64;
                        for k in 0..720 {
                            let phi = f64::from(k) * std::f64::consts::TAU / 720.0;
                            let dir = e1 * phi.cos() + e2 * phi.sin();
                            for (scale, outside) in
                                [(1.0 + 1e-6, true), (1.5, true), (1.0 - 1e-6, false)]
                            {
                                // The point at chord distance ρ = scale·r from H.
                                let rho = scale * r;
                                if rho >= 2.0 {
                                    continue;
                                }
                                let t = 1.0 - 0.5 * rho * rho;
                                let nn = h * t + dir * (1.0 - t * t).max(0.0).sqrt();
                                if nn.z <= 0.0 {
                                    continue;
                                }
                                let f = factor(nn);
                                if outside {
                                    assert!(
                                        f <= cull * (1.0 + 1e-9),
                                        "{model:?} n {n} cull {cull:e} L {l}: {f:e} at ρ = {scale}·r"
                                    );
                                    checked += 1;
                                } else {
                                    inside_max = inside_max.max(f);
                                }
                            }
                        }
                        if model == Model::BlinnPhong && inside_max > 0.0 {
                            assert!(
                                inside_max > 0.999 * cull,
                                "n {n} cull {cull:e} L {l}: {inside_max:e} just inside r"
                            );
                        }
                    }
                }
            }
        }
        assert!(checked > 50_000, "{checked} normals checked");
    }

    /// `Lobe::row_reach` is the cap exactly: on rows through the sphere,
    /// for peaks from head-on to grazing and radii from a hair to past the
    /// whole hemisphere, a point of the row is inside the interval if and
    /// only if |N − H| ≤ r (up to 1e-9 in the distance, 1e-12 in x).
    #[test]
    fn row_reach_is_the_cap_on_each_row() {
        let mut tested = (0, 0);
        for (hx, hy) in [
            (0.0, 0.0),
            (0.3, 0.3),
            (-0.7, 0.2),
            (0.0, -0.99),
            (0.999, 0.0),
        ] {
            let h = DVec3::new(hx, hy, (1.0f64 - hx * hx - hy * hy).max(0.0).sqrt());
            let lobe = Lobe {
                peak: (hx, hy),
                peak_polar: Lobe::polar_xz((hx, hy)),
                cull_radius: None,
                sigma: 1.0,
                sigma_min: 1.0,
            };
            for r in [1e-3, 0.05, 0.546, 1.0, 1.5, 2.5] {
                for jy in -100..=100 {
                    let y = f64::from(jy) / 100.5;
                    let a = (1.0 - y * y).sqrt();
                    let reach = lobe.row_reach(r, y);
                    for kx in -400..=400 {
                        let x = a * f64::from(kx) / 400.0;
                        let n = DVec3::new(x, y, (1.0 - x * x - y * y).max(0.0).sqrt());
                        let dist = (n - h).length();
                        let inside =
                            reach.is_some_and(|(x0, x1)| x0 - 1e-12 <= x && x <= x1 + 1e-12);
                        if (dist - r).abs() > 1e-9 {
                            assert_eq!(inside, dist < r, "H {h} r {r} at ({x}, {y}): {reach:?}");
                            tested.0 += usize::from(inside);
                            tested.1 += usize::from(!inside);
                        }
                    }
                }
            }
        }
        assert!(tested.0 > 100_000 && tested.1 > 100_000, "{tested:?}");
    }

    /// A light takes the lobe by `pow_1m_near` exactly when the factor that
    /// drops, (1 − NEAR_D)^n at most, is below its cull level: the target
    /// scene's n = 100 does, n = 10 does not, a looser tolerance (a looser
    /// cull) lowers the exponent from which it does, and Lambert has none.
    #[test]
    fn near_lobes_are_used_where_what_they_drop_is_culled() {
        let light_of = |model: Model, n: f32, tolerance: f32| {
            let mut scene = Scene {
                model,
                lights: vec![Light::directional(Vec3::ONE, Vec3::ONE).expect("valid")],
                ..Scene::default()
            };
            scene.material.ks = 0.3;
            scene.material.shininess = n;
            let mut settings = RenderSettings::new(64, 64);
            settings.tolerance = tolerance;
            let mut frame = Frame::empty();
            frame.prepare(&scene, &settings);
            frame.lights[0].clone()
        };
        let light = |n, tolerance| light_of(Model::BlinnPhong, n, tolerance);
        let cull = |tolerance: f64| tolerance * 0.01 / 0.3;
        for (n, tolerance) in [(100.0, 1e-5), (10.0, 1e-5), (40.0, 1e-5), (40.0, 1e-2)] {
            let dropped = (1.0 - f64::from(crate::shade::NEAR_D)).powf(f64::from(n));
            let expect = dropped <= cull(f64::from(tolerance));
            assert_eq!(
                light(n, tolerance).near,
                expect,
                "n {n} tolerance {tolerance}"
            );
        }
        assert!(light(100.0, 1e-5).near && !light(10.0, 1e-5).near);
        assert!(!light(40.0, 1e-5).near && light(40.0, 1e-2).near);
        assert!(light_of(Model::Phong, 100.0, 1e-5).near);
        assert!(
            !light_of(Model::Lambert, 100.0, 1e-5).near,
            "no lobe at all"
        );
    }

    #[test]
    fn point_light_peaks_are_where_n_equals_h() {
        for p in [
            DVec3::new(2.0, 2.0, 3.0),
            DVec3::new(0.0, 0.0, 1.5),
            DVec3::new(0.3, 0.2, 1.05),
            DVec3::new(3.0, 0.0, 0.2),
            DVec3::new(-1.0, 4.0, 0.5),
        ] {
            let n = point_light_peak(p).unwrap_or_else(|| panic!("no peak for {p}"));
            let h = ((p - n).normalize() + DVec3::Z).normalize();
            assert!((h - n).length() < 1e-12, "{p}: N {n}, H {h}");
            assert!((n.length() - 1.0).abs() < 1e-12 && n.z > 0.0);
        }
        assert!(
            point_light_peak(DVec3::new(0.0, 0.0, 0.5)).is_none(),
            "inside the sphere"
        );
    }
}

//! Test-only numerical integration over directions, accurate for lobes as
//! sharp as 10⁻⁴ rad (checked in `tests::quadrature_integrates_known_functions`).
//!
//! The integral ∫ g(ω) dω is taken in polar coordinates (γ, ψ) about an axis
//! placed on the lobe (the mirror direction, or ωo for retroreflection):
//!
//! 1. γ, the angle from the axis, is cut into panels [0, γ0], [γ0, 2γ0],
//!    [2γ0, 4γ0], …: near the axis they are as narrow as the sharpest lobe,
//!    and each panel is smooth for the Gauss-Legendre rule on it.
//! 2. For each ψ the γ range ends exactly at the horizon ω·N = 0
//!    (γh(ψ) = atan2(a_z, a_x·cos ψ) for an axis a in the xz-plane), so the
//!    kink of max(0, cos θ) never falls inside a panel.
//! 3. ψ is cut into equal panels, each with the same Gauss-Legendre rule.

use glam::DVec3;
use std::f64::consts::PI;

/// Gauss-Legendre nodes and weights on [0, 1].
fn gauss_legendre(order: usize) -> Vec<(f64, f64)> {
    let k = order as f64;
    (0..order)
        .map(|i| {
            // Newton's method on P_k from the classic first guess.
            let mut x = (PI * (i as f64 + 0.75) / (k + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for j in 2..=order {
                    let j = j as f64;
                    let p2 = ((2.0 * j - 1.0) * x * p1 - (j - 1.0) * p0) / j;
                    p0 = p1;
                    p1 = p2;
                }
                dp = k * (x * p1 - p0) / (x * x - 1.0);
                let step = p1 / dp;
                x -= step;
                if step.abs() < 1e-16 {
                    break;
                }
            }
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            (0.5 * (1.0 - x), 0.5 * w)
        })
        .collect()
}

/// A product rule over the sphere of directions, with N = +Z.
pub struct Quadrature {
    rule: Vec<(f64, f64)>,
    psi_panels: usize,
    gamma0: f64,
}

impl Quadrature {
    /// `order` Gauss-Legendre points per panel, `psi_panels` panels in ψ,
    /// innermost γ panel of width `gamma0`.
    pub fn new(order: usize, psi_panels: usize, gamma0: f64) -> Self {
        Self {
            rule: gauss_legendre(order),
            psi_panels,
            gamma0,
        }
    }

    /// The rule used by the albedo tests.
    pub fn standard() -> Self {
        Self::new(10, 128, 1e-6)
    }

    /// ∫ g(ω) dω over the upper hemisphere ω·Z > 0 (or over the whole
    /// sphere when `upper` is false), in polar coordinates about `axis`,
    /// a unit vector in the xz-plane with axis.z ≥ 0.
    pub fn integrate(&self, axis: DVec3, upper: bool, g: impl Fn(DVec3) -> f64) -> f64 {
        self.integrate_with_breaks(axis, upper, &[], g)
    }

    /// The same, with extra γ panel boundaries where g has a kink (for
    /// Oren-Nayar about N: the circle θi = θo where max(θi, θo) switches).
    pub fn integrate_with_breaks(
        &self,
        axis: DVec3,
        upper: bool,
        breaks: &[f64],
        g: impl Fn(DVec3) -> f64,
    ) -> f64 {
        let a = DVec3::new(axis.x, 0.0, axis.z).normalize();
        let e1 = DVec3::new(a.z, 0.0, -a.x);
        let e2 = DVec3::Y;
        let dpsi = 2.0 * PI / self.psi_panels as f64;
        let mut total = 0.0;
        for p in 0..self.psi_panels {
            for &(u, wu) in &self.rule {
                let psi = (p as f64 + u) * dpsi;
                let (sp, cp) = psi.sin_cos();
                // ω(γ)·Z = cos γ·a.z − sin γ·cos ψ·a.x vanishes at γh.
                let gamma_h = if upper { a.z.atan2(a.x * cp) } else { PI };
                let radial = e1 * cp + e2 * sp;
                let mut inner = 0.0;
                let mut lo = 0.0;
                let mut geometric = self.gamma0;
                while lo < gamma_h {
                    // The next boundary: geometric, a break, or the horizon.
                    let next_break = breaks
                        .iter()
                        .copied()
                        .filter(|&b| b > lo)
                        .fold(f64::INFINITY, f64::min);
                    let top = geometric.min(next_break).min(gamma_h);
                    for &(v, wv) in &self.rule {
                        let gamma = lo + v * (top - lo);
                        let (sg, cg) = gamma.sin_cos();
                        let w = a * cg + radial * sg;
                        inner += wv * (top - lo) * sg * g(w);
                    }
                    lo = top;
                    while geometric <= lo {
                        geometric *= 2.0;
                    }
                }
                total += wu * dpsi * inner;
            }
        }
        total
    }
}

//! `shadelab bench --sweep`: the toolbox aa's refinement thresholds
//! against run time and error.
//!
//! Where the toolbox cannot locate what makes a pixel hard (a bump map's
//! highlights, a spot light's cone edge on a lit plane, a microfacet lobe,
//! a mesh's silhouette and facets), its aa takes a 2×2 grid per pixel and
//! refines it (integrates across its edges; meshes: an 8×8 grid) where the
//! 2×2 samples spread, or the pixel's mean bends away from its
//! neighbours', by more than two thresholds ([`Refine`]), and on every edge
//! the 2×2 grids see.
//! Their defaults are a choice of a point on a curve of run time against
//! error; the sweep draws that curve (both thresholds scaled together from
//! 0, refine every pixel that varies, to never refining; each setting timed
//! and measured against the bench's grid reference like the bench's
//! competitors; the Pareto front and the default marked) and names the
//! point its rule picks ([`pick`]), which the defaults are.

use super::{
    BenchError, Budget, Case, Competitor, Conditions, Contender, Family, Plan, Progress, Timing,
    begin_case, cases, errors, ms, one_thread_pool, pareto_front, sci, time_interleaved,
};
use crate::render::Refine;
use serde::Serialize;

/// The families whose aa the thresholds decide (the lab sphere's is its
/// error bound).
pub const SWEPT: [Family; 5] = [
    Family::SpotPlane,
    Family::BumpSphere,
    Family::MeshGouraud,
    Family::MeshPhong,
    Family::CookTorrance,
];

/// The factors both thresholds are scaled by, finest first; 1 is the
/// default and infinity never refines.
pub const FACTORS: [f32; 12] = [
    0.0,
    1.0 / 32.0,
    1.0 / 16.0,
    0.125,
    0.25,
    0.5,
    1.0,
    2.0,
    4.0,
    8.0,
    16.0,
    f32::INFINITY,
];

/// How far [`pick`] lets a setting fall behind the most refined one, in
/// every case: its RMS error by this factor…
pub const PICK_RMS: f64 = 1.05;
/// …or to this RMS error (a sixteenth of an 8-bit step), which no 8-bit
/// picture shows: with the aa integrating across edges the finest settings
/// reach 10⁻⁶, where a ratio means nothing…
pub const PICK_RMS_FLOOR: f64 = 1.0 / 4096.0;
/// …and its share of 8-bit values off by this much (one point); its
/// largest 8-bit error not at all; and where the most refined setting
/// meets the Foundation's bound, 1/255 in every pixel, so must it.
pub const PICK_OFF: f64 = 0.01;

/// The Foundation's bound on an aa pixel, in radiance.
pub const FOUNDATION_BOUND: f64 = 1.0 / 255.0;

/// The sweep's choice: the largest finite factor (the fewest refinements)
/// whose every case keeps the most refined setting's (the first point's)
/// largest 8-bit error, an RMS error within [`PICK_RMS`] of its (or under
/// [`PICK_RMS_FLOOR`]), a share of values off within [`PICK_OFF`], and
/// [`FOUNDATION_BOUND`] where the first point meets it. Counted in refinements, not
/// time, so the choice does not depend on the machine's mood. `None`
/// when no case was swept or not even the finest setting qualifies.
#[must_use]
pub fn pick(cases: &[SweepCase]) -> Option<f32> {
    if cases.is_empty() {
        return None;
    }
    let keeps = |k: usize| {
        cases.iter().all(|c| {
            let (best, p) = (&c.points[0], &c.points[k]);
            p.srgb_max_steps <= best.srgb_max_steps
                && p.rms_error <= (best.rms_error * PICK_RMS).max(PICK_RMS_FLOOR)
                && p.srgb_off <= best.srgb_off + PICK_OFF
                && (best.max_error > FOUNDATION_BOUND || p.max_error <= FOUNDATION_BOUND)
        })
    };
    (0..FACTORS.len())
        .rev()
        .find(|&k| FACTORS[k].is_finite() && keeps(k))
        .map(|k| FACTORS[k])
}

/// How a factor is printed.
#[must_use]
pub fn factor_label(f: f32) -> String {
    if f == 0.0 {
        "×0 (all that vary)".to_string()
    } else if f.is_infinite() {
        "never (2×2 only)".to_string()
    } else if f == 1.0 {
        "×1 (the default)".to_string()
    } else if f < 1.0 {
        format!("×1/{}", (1.0 / f).round())
    } else {
        format!("×{f}")
    }
}

/// One threshold setting on one case.
#[derive(Debug, Clone, Serialize)]
pub struct SweepPoint {
    /// The factor on both default thresholds (JSON: null for "never").
    pub factor: f32,
    pub label: String,
    /// The thresholds themselves.
    pub spread: f32,
    pub bend: f32,
    pub timing: Timing,
    pub max_error: f64,
    pub rms_error: f64,
    /// What a PNG shows: the largest difference of the 8-bit sRGB codes
    /// from the reference's correctly rounded ones, in steps…
    pub srgb_max_steps: u8,
    /// …and the fraction of the channel values off by a step or more. The
    /// linear errors hardly weigh the darks, where a step is smallest.
    pub srgb_off: f64,
    /// The fraction of the pixels refined beyond their 2×2 grid.
    pub refined: f64,
    /// On the case's Pareto front of (median time, max error).
    pub pareto: bool,
}

/// The 8-bit sRGB comparison of `film` with `reference`: the largest
/// difference in steps and the fraction of values off by one or more.
#[must_use]
pub fn srgb_errors(film: &[[f32; 3]], reference: &[[f64; 3]]) -> (u8, f64) {
    let (mut max, mut off, mut n) = (0u8, 0usize, 0usize);
    for (p, r) in film.iter().zip(reference) {
        for c in 0..3 {
            let d = crate::render::srgb8_exact(p[c]).abs_diff(crate::reference::srgb8_exact(r[c]));
            max = max.max(d);
            off += usize::from(d > 0);
            n += 1;
        }
    }
    (max, off as f64 / n.max(1) as f64)
}

/// One case's sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepCase {
    #[serde(flatten)]
    pub case: Case,
    pub points: Vec<SweepPoint>,
}

/// One setting across a family's cases.
#[derive(Debug, Clone, Serialize)]
pub struct SweepFamilyPoint {
    pub factor: f32,
    pub label: String,
    /// The sum of its median frame times over the family's cases.
    pub total_median_ms: f64,
    pub max_error: f64,
    /// Over all the family's pixels.
    pub rms_error: f64,
    /// The largest over the family's cases, and over all its values.
    pub srgb_max_steps: u8,
    pub srgb_off: f64,
    /// Over all the family's pixels.
    pub refined: f64,
    /// On the family's Pareto front of (total time, max error).
    pub pareto: bool,
}

/// One family's sweep.
#[derive(Debug, Clone, Serialize)]
pub struct SweepFamily {
    pub family: Family,
    pub cases: usize,
    pub points: Vec<SweepFamilyPoint>,
}

/// Everything one sweep measured.
#[derive(Debug, Clone, Serialize)]
pub struct SweepReport {
    pub conditions: Conditions,
    pub cases: Vec<SweepCase>,
    pub families: Vec<SweepFamily>,
    /// [`pick`]'s factor (1 when the default is the rule's choice).
    pub pick: Option<f32>,
}

/// Runs the sweep over the plan's cases of the [`SWEPT`] families,
/// reporting progress as it goes.
///
/// # Errors
/// No case to sweep (the plan names other families only), a case whose
/// scene cannot be rendered, or no thread pool.
pub fn sweep(
    plan: &Plan,
    cpu: Option<String>,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<SweepReport, BenchError> {
    let cases: Vec<Case> = cases(plan)
        .into_iter()
        .filter(|c| SWEPT.contains(&c.family))
        .collect();
    if cases.is_empty() {
        let names: Vec<_> = SWEPT.iter().map(|f| f.name()).collect();
        return Err(BenchError::Usage(format!(
            "--sweep covers the families {}: none of them was asked for",
            names.join(", ")
        )));
    }
    let budget = Budget::of(plan);
    let one_thread = one_thread_pool()?;
    let total = cases.len();
    let mut results = Vec::with_capacity(total);
    for (index, case) in cases.into_iter().enumerate() {
        let (want, _) = begin_case(&case, (index, total), progress)?;
        let mut contenders: Vec<Contender> = FACTORS
            .iter()
            .map(|&f| Contender::new(Competitor::Adaptive, &case).with_refine(Refine::scaled(f)))
            .collect();
        let timings = time_interleaved(&mut contenders, &case, budget, &one_thread);
        let pixels = (case.width * case.height) as f64;
        let mut points = Vec::with_capacity(FACTORS.len());
        for ((k, timing), &factor) in contenders.iter().zip(timings).zip(&FACTORS) {
            let (max_error, rms_error) = errors(k.film.pixels(), &want);
            let (srgb_max_steps, srgb_off) = srgb_errors(k.film.pixels(), &want);
            let refine = Refine::scaled(factor);
            points.push(SweepPoint {
                factor,
                label: factor_label(factor),
                spread: refine.spread,
                bend: refine.bend,
                timing,
                max_error,
                rms_error,
                srgb_max_steps,
                srgb_off,
                refined: k.hard_pixels as f64 / pixels,
                pareto: false,
            });
            if let Some(p) = points.last() {
                progress(Progress::Sweep { point: p });
            }
        }
        let front = pareto_front(
            &points
                .iter()
                .map(|p| (p.timing.median_ms, p.max_error))
                .collect::<Vec<_>>(),
        );
        for (p, on) in points.iter_mut().zip(front) {
            p.pareto = on;
        }
        results.push(SweepCase { case, points });
    }
    let families = summarise(&results);
    let pick = pick(&results);
    Ok(SweepReport {
        conditions: Conditions::of(plan, cpu),
        cases: results,
        families,
        pick,
    })
}

/// Each family's settings over its cases, with the family's front.
fn summarise(results: &[SweepCase]) -> Vec<SweepFamily> {
    let mut out = Vec::new();
    for family in SWEPT {
        let cases: Vec<_> = results.iter().filter(|r| r.case.family == family).collect();
        if cases.is_empty() {
            continue;
        }
        let mut points: Vec<SweepFamilyPoint> = FACTORS
            .iter()
            .enumerate()
            .map(|(k, &factor)| {
                let (mut total, mut max, mut sq, mut refined, mut n) = (0.0, 0.0f64, 0.0, 0.0, 0.0);
                let (mut steps, mut off) = (0u8, 0.0);
                for c in &cases {
                    let p = &c.points[k];
                    let pixels = (c.case.width * c.case.height) as f64;
                    total += p.timing.median_ms;
                    max = max.max(p.max_error);
                    sq += p.rms_error * p.rms_error * pixels;
                    refined += p.refined * pixels;
                    steps = steps.max(p.srgb_max_steps);
                    off += p.srgb_off * pixels;
                    n += pixels;
                }
                SweepFamilyPoint {
                    factor,
                    label: factor_label(factor),
                    total_median_ms: total,
                    max_error: max,
                    rms_error: (sq / n).sqrt(),
                    srgb_max_steps: steps,
                    srgb_off: off / n,
                    refined: refined / n,
                    pareto: false,
                }
            })
            .collect();
        let front = pareto_front(
            &points
                .iter()
                .map(|p| (p.total_median_ms, p.max_error))
                .collect::<Vec<_>>(),
        );
        for (p, on) in points.iter_mut().zip(front) {
            p.pareto = on;
        }
        out.push(SweepFamily {
            family,
            cases: cases.len(),
            points,
        });
    }
    out
}

impl SweepReport {
    /// The per-case table and the family summary, as `shadelab bench
    /// --sweep` prints them.
    #[must_use]
    pub fn table(&self) -> String {
        use std::fmt::Write as _;
        let c = &self.conditions;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{}; the toolbox aa's refinement thresholds (spread {:.2e}, bend {:.2e} of √radiance by default) \
             scaled together; errors in linear radiance against the grid reference; times are medians of frames rendered from scratch; \
             * = on the Pareto front of (time, max error)",
            c.heading("bench --sweep"),
            Refine::DEFAULT.spread,
            Refine::DEFAULT.bend,
        );
        let _ = writeln!(
            s,
            "\n{:<14} {:<22} {:>9} {:<20} {:>10} {:>9} {:>9} {:>9} {:>9} {:>9}  front",
            "family",
            "case",
            "size",
            "thresholds",
            "median ms",
            "max err",
            "rms err",
            "8-bit max",
            "8-bit off",
            "refined"
        );
        for r in &self.cases {
            for p in &r.points {
                let _ = writeln!(
                    s,
                    "{:<14} {:<22} {:>9} {:<20} {:>10} {:>9} {:>9} {:>9} {:>8.2}% {:>8.1}%  {}",
                    r.case.family.name(),
                    r.case.label,
                    format!("{}×{}", r.case.width, r.case.height),
                    p.label,
                    ms(p.timing.median_ms),
                    sci(p.max_error),
                    sci(p.rms_error),
                    p.srgb_max_steps,
                    100.0 * p.srgb_off,
                    100.0 * p.refined,
                    if p.pareto { "*" } else { "" }
                );
            }
        }
        let _ = writeln!(
            s,
            "\n{:<14} {:>5} {:<20} {:>14} {:>9} {:>9} {:>9} {:>9} {:>9}  front",
            "family",
            "cases",
            "thresholds",
            "Σ median ms",
            "max err",
            "rms err",
            "8-bit max",
            "8-bit off",
            "refined"
        );
        for f in &self.families {
            for p in &f.points {
                let _ = writeln!(
                    s,
                    "{:<14} {:>5} {:<20} {:>14} {:>9} {:>9} {:>9} {:>8.2}% {:>8.1}%  {}",
                    f.family.name(),
                    f.cases,
                    p.label,
                    ms(p.total_median_ms),
                    sci(p.max_error),
                    sci(p.rms_error),
                    p.srgb_max_steps,
                    100.0 * p.srgb_off,
                    100.0 * p.refined,
                    if p.pareto { "*" } else { "" }
                );
            }
        }
        let _ = writeln!(
            s,
            "\nthe pick (the fewest refinements keeping, in every case, the ×0 setting's 8-bit max, its RMS error within {:.0}% \
             (or under {:.1e}), its share of 8-bit values off within {:.0} point, and 1/255 in every pixel where ×0 meets it): {}",
            100.0 * (PICK_RMS - 1.0),
            PICK_RMS_FLOOR,
            100.0 * PICK_OFF,
            self.pick.map_or("none".to_string(), factor_label),
        );
        s
    }
}

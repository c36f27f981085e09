//! `illum grade`: which term of the lighting equation a student's image gets wrong.
//!
//! The grader renders the scene, compares the student's image with it, and when they differ
//! ranks explanations (docs/grading.md):
//!
//! 1. every mistake of the [catalogue], rendered as a [`Variant`] of the scene by
//!    the render's own pixel path — the shading mistakes through [`Mistaken`], an
//!    implementation of the integrator's [`Shading`] parameter,
//!    the others through the variant's scene, rays and bytes — and scored by the share of the
//!    student's pixels it reproduces; the best ones also in pairs;
//! 2. a least-squares fit of the student's image, in linear light, to the per-term passes;
//! 3. the evidence: the pixel that departs most, `explain` of it, and a heat map.

pub mod assignment;
pub mod catalogue;
mod image;
mod mistaken;

pub use catalogue::{CameraSlip, Mistake, Part, Variant};
pub use image::{ImageError, StudentImage};
pub use mistaken::Mistaken;

use crate::camera::CameraFrame;
use crate::control::{Cancelled, RenderOptions};
use crate::film::srgb_decode;
use crate::geometry::Ray;
use crate::integrator::{mean, Integrator, Sample, Scratch, Shading};
use crate::scene::{Encoding, Scene};
use crate::teach::passes::Pass;
use crate::visibility::Hit;
use glam::Vec3A;
use rayon::prelude::*;
use serde::Serialize;

/// When a student's image matches: no pixel off by more than `bytes` in any channel, except on
/// at most `fraction` of the pixels, all of them on silhouettes or shadow edges.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Tolerance {
    /// The largest difference of a channel, in 1/255 steps, that still matches.
    pub bytes: u8,
    /// The share of the pixels (0 to 1) that may differ more, on edges only.
    pub fraction: f64,
}

impl Default for Tolerance {
    /// 2/255 and 0.5 %.
    fn default() -> Tolerance {
        Tolerance {
            bytes: 2,
            fraction: 0.005,
        }
    }
}

impl Tolerance {
    /// `BYTES,PERCENT`, as `--tolerance` takes it: `3/255,1%`, `3,1%` or `3,0.01`.
    ///
    /// ```
    /// use illum::teach::grade::Tolerance;
    /// let t = Tolerance::parse("3/255,1%").unwrap();
    /// assert_eq!((t.bytes, t.fraction), (3, 0.01));
    /// assert_eq!(Tolerance::parse("0,0").unwrap().bytes, 0);
    /// assert!(Tolerance::parse("300,1%").is_err());
    /// ```
    ///
    /// # Errors
    /// A message saying what was expected.
    pub fn parse(text: &str) -> Result<Tolerance, String> {
        let expected =
            "expected BYTES,PERCENT such as 2/255,0.5% (bytes 0 to 255, percent 0 to 100)";
        let (b, f) = text
            .split_once(',')
            .ok_or_else(|| format!("--tolerance {text:?}: {expected}"))?;
        let b = b.trim();
        let b = b.strip_suffix("/255").unwrap_or(b);
        let bytes: u8 = b
            .parse()
            .map_err(|_| format!("--tolerance {text:?}: {b:?} is not 0 to 255; {expected}"))?;
        let f = f.trim();
        let fraction = match f.strip_suffix('%') {
            Some(p) => p.trim().parse::<f64>().map(|p| p / 100.0),
            None => f.parse::<f64>(),
        }
        .ok()
        .filter(|x| (0.0..=1.0).contains(x))
        .ok_or_else(|| {
            format!("--tolerance {text:?}: {f:?} is not a share of 0 to 100 %; {expected}")
        })?;
        Ok(Tolerance { bytes, fraction })
    }
}

/// One explanation of a student's image.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Diagnosis {
    /// The mistakes' ids joined: `a+b` for a combination, `=` for the same image.
    pub id: String,
    /// The mistakes made (one, or two at once), with their forms: `exponent-wrong (n × 2)`.
    pub mistakes: Vec<String>,
    /// The catalogue ids of `mistakes`.
    #[serde(skip)]
    pub ids: Vec<&'static str>,
    /// Mistakes whose variants are the same image as this one's on this scene.
    pub same_image_as: Vec<String>,
    /// The parts of the equation they belong to.
    pub parts: Vec<&'static str>,
    /// The wrong formulas.
    pub formulas: Vec<&'static str>,
    /// The share of the compared pixels the variant reproduces (half the weight on the pixels
    /// where the student departs from illum, half on the rest).
    pub confidence: f64,
    /// `confidence` less the next diagnosis's.
    pub margin: f64,
    /// The terms (passes) the mistake changes; empty for camera and encoding mistakes, which
    /// change the whole colour.
    pub terms: Vec<&'static str>,
    /// The evidence pixel `[x, y]`.
    pub pixel: [u32; 2],
    /// The suspect terms' value there, linear, as illum computes it (the whole colour for a
    /// camera or encoding mistake).
    pub expected: [f32; 3],
    /// The value the student's image implies there: its pixel, decoded, less illum's other
    /// terms.
    pub observed: [f32; 3],
}

/// The student's image, fitted per channel to illum's per-term passes.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fit {
    /// Whether the passes explain it: the residual is at most 4/255 (rms).
    pub explained: bool,
    /// The residual, rms, linear.
    pub rms: f64,
    /// The pixels fitted (none saturated, none on an edge).
    pub pixels: usize,
    /// Each term's coefficients `[r, g, b]` (1 is right), for the terms the scene has.
    pub coefficients: Vec<(&'static str, [f64; 3])>,
    /// The terms whose coefficient is off 1 by more than 0.05 in some channel.
    pub off: Vec<&'static str>,
}

/// What `illum grade` found.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// `"match"` or `"mismatch"`.
    pub verdict: &'static str,
    /// The image's width.
    pub width: u32,
    /// The image's height.
    pub height: u32,
    /// The tolerance used.
    pub tolerance: Tolerance,
    /// Pixels off by more than the tolerance.
    pub pixels_off: usize,
    /// Of those, the ones on a silhouette or shadow edge (`None` when too many to look at).
    pub edge_pixels_off: Option<usize>,
    /// The largest difference of a channel, in 1/255 steps.
    pub max_difference: u8,
    /// The explanations, best first; empty on a match or when nothing explains the image.
    pub diagnoses: Vec<Diagnosis>,
    /// The fit to the passes (on a mismatch).
    pub fit: Option<Fit>,
    /// Mistakes that change nothing in this scene's image (it cannot show them).
    pub invisible: Vec<String>,
    /// `explain` of the evidence pixel (on a mismatch).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub explain: Option<String>,
    /// Per pixel, the largest channel difference and whether it is an edge: for the heat map.
    #[serde(skip)]
    pub differences: Vec<(u8, bool)>,
}

impl Report {
    /// Whether the image matches.
    #[must_use]
    pub fn matches(&self) -> bool {
        self.verdict == "match"
    }

    /// The heat map: the difference per pixel (max over channels) × 8, black where equal,
    /// white from 32/255 up; edge pixels tinted blue. 8-bit RGB, row by row.
    #[must_use]
    pub fn heatmap(&self) -> Vec<u8> {
        self.differences
            .iter()
            .flat_map(|&(d, edge)| {
                let v = (u32::from(d) * 8).min(255) as u8;
                if edge {
                    [v / 3, v / 3, v.max(96)]
                } else {
                    [v, v, v]
                }
            })
            .collect()
    }

    /// The report as a person reads it.
    #[must_use]
    pub fn to_text(&self) -> String {
        let mut t = String::new();
        let n = f64::from(self.width) * f64::from(self.height);
        let pct = |k: usize| 100.0 * k as f64 / n;
        if self.matches() {
            t += &format!(
                "matches: {} of {} pixels differ by more than {}/255 ({:.3} %), all on silhouettes \
                 or shadow edges (largest difference {}/255)\n",
                self.pixels_off, n, self.tolerance.bytes, pct(self.pixels_off), self.max_difference
            );
            return t;
        }
        t +=
            &format!(
            "does not match: {} of {} pixels ({:.2} %) differ by more than {}/255 (largest {}/255)",
            self.pixels_off, n, pct(self.pixels_off), self.tolerance.bytes, self.max_difference
        );
        if let Some(e) = self.edge_pixels_off {
            t += &format!(", {e} of them on edges");
        }
        t += "\n\n";
        if self.diagnoses.is_empty() {
            t += "No mistake of the catalogue explains the image.\n";
        } else {
            t += "Diagnosis, best first:\n";
            for (k, d) in self.diagnoses.iter().enumerate() {
                t += &format!(
                    "{}. {}  confidence {:.1} %, margin {:.1} points  [{}]\n",
                    k + 1,
                    d.mistakes.join(" + "),
                    100.0 * d.confidence,
                    100.0 * d.margin,
                    d.parts.join(", ")
                );
                for f in &d.formulas {
                    t += &format!("     {f}\n");
                }
                if !d.same_image_as.is_empty() {
                    t += &format!(
                        "     the same image on this scene: {}\n",
                        d.same_image_as.join(", ")
                    );
                }
                if k == 0 {
                    let what = if d.terms.is_empty() {
                        "colour".to_owned()
                    } else {
                        d.terms.join(" + ")
                    };
                    t += &format!(
                        "     at pixel ({}, {}): illum's {what} {}, the student's image implies {}\n",
                        d.pixel[0],
                        d.pixel[1],
                        rgb(d.expected),
                        rgb(d.observed)
                    );
                }
            }
        }
        if let Some(fit) = &self.fit {
            t += "\nFitted to the terms (1 is right):";
            for (name, c) in &fit.coefficients {
                t += &format!(" {name} {:.2} {:.2} {:.2};", c[0], c[1], c[2]);
            }
            t += &format!(" rms {:.4}\n", fit.rms);
            if !fit.explained {
                t += "  not a linear mix of the terms (a wrong vector, camera or encoding)\n";
            } else if !fit.off.is_empty() {
                t += &format!("  off: {}\n", fit.off.join(", "));
            }
        }
        if !self.invisible.is_empty() {
            t += &format!("\nThis scene cannot show: {}\n", self.invisible.join(", "));
        }
        if let Some(e) = &self.explain {
            t += "\nillum's explanation of that pixel:\n";
            t += e;
        }
        t
    }
}

fn rgb(c: [f32; 3]) -> String {
    format!("({:.4}, {:.4}, {:.4})", c[0], c[1], c[2])
}

/// Pixels a variant is compared at, at most, on each side: where the student departs from
/// illum, and elsewhere — for one sample a pixel and no secondary rays; fewer (down to
/// [`MIN_COMPARED`]) for scenes whose pixels cost more ([`compared_per_side`]).
const COMPARED: usize = 20_000;
/// The fewest pixels a variant is compared at on each side (when the image has them).
const MIN_COMPARED: usize = 2_000;

/// How many pixels a variant is compared at on each side: [`COMPARED`] divided by the samples
/// of a pixel and by 3 when materials reflect or transmit (a ray tree per sample), at least
/// [`MIN_COMPARED`]. Counted from the scene, not timed, so a grade is the same on every
/// machine.
fn compared_per_side(scene: &Scene) -> usize {
    let n = scene.image.samples as usize;
    let secondary = scene.shading.max_depth > 0
        && scene
            .materials
            .iter()
            .any(|m| m.material.k_r != Vec3A::ZERO || m.material.k_t != Vec3A::ZERO);
    (COMPARED / (n * n) / if secondary { 3 } else { 1 }).max(MIN_COMPARED)
}
/// Mismatching pixels up to which edges are looked for even when there are too many for the
/// image to match (for the report and the heat map): 9 camera rays each.
const MAX_EDGE_CHECK: usize = 20_000;
/// The residual (rms, linear) under which the passes explain the image.
const FIT_EXPLAINS: f64 = 4.0 / 255.0;
/// Pixels a pair is screened at before the best are compared at every compared pixel.
const SCREENED: usize = 4_000;
/// How far a fitted coefficient may be from 1.
const FIT_OFF: f64 = 0.05;
/// A surface this much nearer or farther than a neighbour's is a silhouette.
const DEPTH_JUMP: f32 = 0.05;

/// Grade `student` against `scene`.
///
/// # Errors
/// [`Cancelled`] if `options`' flag was set.
///
/// # Panics
/// If `student` is not the scene's size ([`StudentImage::read`] checks it).
pub fn grade(
    scene: &Scene,
    student: &StudentImage,
    tolerance: Tolerance,
    options: &RenderOptions,
) -> Result<Report, Cancelled> {
    let (w, h) = (scene.image.width, scene.image.height);
    assert_eq!((student.width, student.height), (w, h));
    let reference = crate::render_with(scene, options)?;
    let encoding = scene.image.encoding;
    let ref_bytes: Vec<[u8; 3]> = reference
        .to_rgb8(encoding)
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    let diff: Vec<u8> = ref_bytes
        .iter()
        .zip(&student.pixels)
        .map(|(a, b)| max_diff(*a, *b))
        .collect();
    let off: Vec<u32> = (0..diff.len() as u32)
        .filter(|&i| diff[i as usize] > tolerance.bytes)
        .collect();
    let integrator = Integrator::cancellable(scene, options.cancel);
    let total = f64::from(w) * f64::from(h);
    let can_match = off.len() as f64 <= tolerance.fraction * total;
    let edges = (can_match || off.len() <= MAX_EDGE_CHECK).then(|| edge_pixels(&integrator, &off));
    let edge_count = edges.as_ref().map(|e| e.iter().filter(|&&x| x).count());
    let mut differences: Vec<(u8, bool)> = diff.iter().map(|&d| (d, false)).collect();
    if let Some(e) = &edges {
        for (&i, &is_edge) in off.iter().zip(e) {
            differences[i as usize].1 = is_edge;
        }
    }
    // Every pixel off lies on an edge, and there are few enough of them.
    let matches = can_match && edge_count == Some(off.len());
    let mut report = Report {
        verdict: if matches { "match" } else { "mismatch" },
        width: w,
        height: h,
        tolerance,
        pixels_off: off.len(),
        edge_pixels_off: edge_count,
        max_difference: diff.iter().copied().max().unwrap_or(0),
        diagnoses: Vec::new(),
        fit: None,
        invisible: Vec::new(),
        explain: None,
        differences,
    };
    if matches {
        return Ok(report);
    }

    // The pixels compared: where the student departs (edges last), and spread over the rest.
    let not_edge = |k: usize| edges.as_ref().is_none_or(|e| !e[k]);
    let mut departing: Vec<u32> = (0..off.len())
        .filter(|&k| not_edge(k))
        .map(|k| off[k])
        .collect();
    // Every pixel off is an edge: compare at those, but fit none of them.
    let all_edges = departing.is_empty();
    if all_edges {
        departing.clone_from(&off);
    }
    let per_side = compared_per_side(scene);
    let departing = spread(&departing, per_side);
    let rest: Vec<u32> = (0..diff.len() as u32)
        .filter(|&i| diff[i as usize] <= tolerance.bytes)
        .collect();
    let rest = spread(&rest, per_side);
    let compared: Vec<u32> = departing.iter().chain(&rest).copied().collect();
    let split = departing.len();
    let student_at: Vec<[u8; 3]> = compared
        .iter()
        .map(|&i| student.pixels[i as usize])
        .collect();
    let ref_at: Vec<[u8; 3]> = compared.iter().map(|&i| ref_bytes[i as usize]).collect();
    let slack = tolerance.bytes.saturating_add(1);
    // Whether a variant's bytes explain compared pixel `i`.
    let explains = |bytes: &[[u8; 3]], i: usize| max_diff(bytes[i], student_at[i]) <= slack;
    // The share of `r` explained, averaged over the departing pixels and the others.
    let score = |bytes: &[[u8; 3]]| -> f64 {
        let share = |r: std::ops::Range<usize>| {
            let n = r.len();
            (n > 0).then(|| r.filter(|&i| explains(bytes, i)).count() as f64 / n as f64)
        };
        match (share(0..split), share(split..compared.len())) {
            (Some(a), Some(b)) => 0.5 * (a + b),
            (Some(a), None) | (None, Some(a)) => a,
            (None, None) => 0.0,
        }
    };
    let baseline = score(&ref_at);

    // 1. Every mistake alone.
    let mut singles: Vec<(Variant, Vec<[u8; 3]>, f64)> = Vec::new();
    for m in Mistake::ALL {
        if options.cancelled() {
            return Err(Cancelled);
        }
        let v = Variant::one(m);
        let bytes = render_variant(scene, &integrator, &v, &compared);
        if same_bytes(&bytes, &ref_at) {
            push_unique(&mut report.invisible, m.label());
            continue;
        }
        let s = score(&bytes);
        singles.push((v, bytes, s));
    }
    // The same image: grouped under the first in catalogue order.
    let mut groups: Vec<(usize, Vec<usize>)> = Vec::new();
    for i in 0..singles.len() {
        match groups
            .iter_mut()
            .find(|(g, _)| same_bytes(&singles[*g].1, &singles[i].1))
        {
            Some((_, members)) => members.push(i),
            None => groups.push((i, Vec::new())),
        }
    }
    let mut ranked: Vec<Candidate> = groups
        .iter()
        .map(|(g, members)| Candidate {
            variant: singles[*g].0.clone(),
            same: members
                .iter()
                .map(|&k| singles[k].0.mistakes[0])
                .filter(|m| m.id() != singles[*g].0.mistakes[0].id())
                .collect(),
            score: singles[*g].2,
        })
        .collect();
    ranked.sort_by(|a, b| b.score.total_cmp(&a.score));

    // 2. Pairs. Seeds: the three best singles. Partners of a seed: the singles that best
    // explain the departing pixels the seed leaves unexplained, and, for the best seed and
    // any camera or encoding seed, every other mistake, screened at a few thousand pixels
    // first; and the partners of the mistakes that can be undone on the student's image.
    let departing_explained =
        |bytes: &[[u8; 3]]| (0..split).filter(|&i| explains(bytes, i)).count();
    let single_of = |m: Mistake| singles.iter().find(|s| s.0.mistakes[0] == m);
    let seeds: Vec<Mistake> = ranked
        .iter()
        .take(3)
        .map(|c| c.variant.mistakes[0])
        .collect();
    let mut tried: Vec<(Mistake, Mistake)> = Vec::new();
    let mut pair_list: Vec<(Mistake, Mistake)> = Vec::new();
    let mut add = |a: Mistake, b: Mistake, list: &mut Vec<(Mistake, Mistake)>| {
        if a.id() != b.id() && !tried.contains(&(a, b)) && !tried.contains(&(b, a)) {
            tried.push((a, b));
            list.push((a, b));
        }
    };
    for (k, &a) in seeds.iter().enumerate() {
        for &b in &seeds[k + 1..] {
            add(a, b, &mut pair_list);
        }
    }
    let mut screened: Vec<(Mistake, Mistake)> = Vec::new();
    for (k, &a) in seeds.iter().enumerate() {
        let Some(seed) = single_of(a) else { continue };
        // The best seed, and any camera or encoding seed (which moves or recodes every pixel,
        // so that no single shows its partner), with every other mistake, screened first.
        if k == 0 || matches!(a.part(), Part::Camera | Part::Encoding) {
            for s in &singles {
                add(a, s.0.mistakes[0], &mut screened);
            }
        }
        let left: Vec<usize> = (0..split).filter(|&i| !explains(&seed.1, i)).collect();
        let mut partners: Vec<(usize, Mistake)> = singles
            .iter()
            .filter(|s| s.0.mistakes[0].id() != a.id())
            .map(|s| {
                (
                    left.iter().filter(|&&i| explains(&s.1, i)).count(),
                    s.0.mistakes[0],
                )
            })
            .filter(|&(n, _)| n > 0)
            .collect();
        partners.sort_by_key(|p| std::cmp::Reverse(p.0));
        for &(_, b) in partners.iter().take(4) {
            add(a, b, &mut pair_list);
        }
    }
    // A flip, swapped channels or a second sRGB curve can be undone on the student's image:
    // the single mistake that best explains the image undone is its partner.
    let w_usize = w as usize;
    for outer in [
        Mistake::ImageFlippedY,
        Mistake::ChannelsBgr,
        Mistake::GammaTwice,
    ] {
        if single_of(outer).is_none() {
            continue;
        }
        let undone: Vec<[u8; 3]> = compared
            .iter()
            .map(|&i| {
                let i = i as usize;
                match outer {
                    Mistake::ImageFlippedY => {
                        let (x, y) = (i % w_usize, i / w_usize);
                        student.pixels[(h as usize - 1 - y) * w_usize + x]
                    }
                    Mistake::ChannelsBgr => {
                        let [r, g, b] = student.pixels[i];
                        [b, g, r]
                    }
                    _ => student.pixels[i]
                        .map(|e| (255.0 * srgb_decode(f32::from(e) / 255.0)).round() as u8),
                }
            })
            .collect();
        let fits = |bytes: &[[u8; 3]]| {
            bytes
                .iter()
                .zip(&undone)
                .filter(|(x, y)| max_diff(**x, **y) <= slack)
                .count()
        };
        let best = singles
            .iter()
            .filter(|s| s.0.mistakes[0].id() != outer.id())
            .map(|s| (fits(&s.1), s.0.mistakes[0]))
            .max_by_key(|&(n, _)| n);
        if let Some((n, b)) = best {
            if n > fits(&ref_at) {
                add(outer, b, &mut pair_list);
            }
        }
    }
    if !screened.is_empty() {
        let step = compared.len().div_ceil(SCREENED).max(1);
        let sub: Vec<u32> = compared.iter().copied().step_by(step).collect();
        let sub_student: Vec<[u8; 3]> = student_at.iter().copied().step_by(step).collect();
        let mut screen: Vec<(usize, (Mistake, Mistake))> = Vec::new();
        for &(a, b) in &screened {
            if options.cancelled() {
                return Err(Cancelled);
            }
            let v = Variant {
                mistakes: vec![a, b],
            };
            let bytes = render_variant(scene, &integrator, &v, &sub);
            let n = bytes
                .iter()
                .zip(&sub_student)
                .filter(|(x, y)| max_diff(**x, **y) <= slack)
                .count();
            screen.push((n, (a, b)));
        }
        screen.sort_by_key(|p| std::cmp::Reverse(p.0));
        for &(_, (a, b)) in screen.iter().take(4) {
            if !pair_list.contains(&(a, b)) {
                pair_list.push((a, b));
            }
        }
    }
    let mut pairs: Vec<(Candidate, usize)> = Vec::new();
    for (a, b) in pair_list {
        if options.cancelled() {
            return Err(Cancelled);
        }
        let v = Variant {
            mistakes: vec![a, b],
        };
        let bytes = render_variant(scene, &integrator, &v, &compared);
        let same = |m: Mistake| {
            ranked
                .iter()
                .find(|c| c.variant.mistakes[0] == m)
                .map_or_else(Vec::new, |c| c.same.clone())
        };
        pairs.push((
            Candidate {
                variant: v,
                same: same(a).into_iter().chain(same(b)).collect(),
                score: score(&bytes),
            },
            departing_explained(&bytes),
        ));
    }
    pairs.sort_by(|a, b| b.0.score.total_cmp(&a.0.score));
    let best_departing = ranked
        .first()
        .and_then(|c| single_of(c.variant.mistakes[0]))
        .map_or(0, |s| departing_explained(&s.1));
    let mut list: Vec<Candidate> = ranked
        .into_iter()
        .filter(|c| c.score > baseline + 0.02)
        .collect();
    // A pair is the diagnosis when it leaves at most half of what the best single mistake
    // leaves unexplained, and explains at least 1 % (and 20) more of the departing pixels.
    if let Some((pair, explained)) = pairs.first() {
        let best = list.first().map_or(baseline, |c| c.score);
        let gain = explained.saturating_sub(best_departing);
        if 1.0 - pair.score <= 0.5 * (1.0 - best)
            && pair.score > baseline + 0.02
            && gain >= 20
            && gain as f64 >= 0.01 * split as f64
        {
            list.insert(0, pair.clone());
        }
    }
    // A camera mistake that explains the image as well as the best goes first: a flipped or
    // offset image otherwise looks like every term wrong at once.
    if let Some(best) = list.first().map(|c| c.score) {
        if let Some(k) = list.iter().position(|c| {
            c.variant.mistakes.iter().all(|m| m.part() == Part::Camera) && c.score >= best - 0.02
        }) {
            let c = list.remove(k);
            list.insert(0, c);
        }
    }
    list.truncate(5);

    // 3. The fit, and the evidence at the pixel that departs most.
    let samples_at = |pixels: &[u32]| recorded(&integrator, pixels);
    let fitted: &[u32] = if all_edges { &[] } else { &departing };
    report.fit = Some(fit(scene, student, fitted, &rest, &samples_at));
    // The pixel that departs most: off no edge, and where neither image is clipped (a clipped
    // byte says nothing of the term behind it) when there is such a pixel.
    let unclipped = |i: u32| {
        let ok = |p: [u8; 3]| p.iter().all(|&b| b != 0 && b != 255);
        ok(student.pixels[i as usize]) && ok(ref_bytes[i as usize])
    };
    let worst_of = |keep: &dyn Fn(usize, u32) -> bool| {
        off.iter()
            .enumerate()
            .filter(|&(k, &i)| keep(k, i))
            .max_by_key(|&(_, &i)| diff[i as usize])
            .map(|(_, &i)| i)
    };
    let worst = worst_of(&|k, i| not_edge(k) && unclipped(i))
        .or_else(|| worst_of(&|k, _| not_edge(k)))
        .or_else(|| worst_of(&|_, _| true));
    if let Some(worst) = worst {
        let (x, y) = (worst % w, worst / w);
        report.explain = Some(crate::teach::explain::explain_with(&integrator, x, y).to_text());
        let pixel_samples = samples_at(&[worst]);
        let observed_colour = decode(student.pixels[worst as usize], encoding);
        let beauty = reference.pixels[worst as usize];
        let margins: Vec<f64> = list
            .iter()
            .enumerate()
            .map(|(k, c)| c.score - list.get(k + 1).map_or(baseline, |n| n.score))
            .collect();
        report.diagnoses = list
            .iter()
            .zip(margins)
            .map(|(c, margin)| {
                let terms = c.variant.terms();
                let term_value = terms
                    .iter()
                    .filter_map(|&name| Pass::from_name(name))
                    .map(|p| pass_mean(p, &pixel_samples[0], scene))
                    .fold(Vec3A::ZERO, |a, b| a + b);
                let (expected, observed) = if terms.is_empty() {
                    (beauty, observed_colour)
                } else {
                    (term_value, observed_colour - (beauty - term_value))
                };
                let mut parts: Vec<&'static str> =
                    c.variant.mistakes.iter().map(|m| m.part().name()).collect();
                parts.dedup();
                let mistakes: Vec<String> = c.variant.mistakes.iter().map(|m| m.label()).collect();
                let same: Vec<String> = c.same.iter().map(|m| m.label()).collect();
                let mut id = c
                    .variant
                    .mistakes
                    .iter()
                    .map(|m| m.id())
                    .collect::<Vec<_>>()
                    .join("+");
                for s in &c.same {
                    id += "=";
                    id += s.id();
                }
                Diagnosis {
                    id,
                    ids: c.variant.mistakes.iter().map(|m| m.id()).collect(),
                    mistakes,
                    same_image_as: same,
                    parts,
                    formulas: c.variant.mistakes.iter().map(|m| m.formula()).collect(),
                    confidence: c.score,
                    margin,
                    terms,
                    pixel: [x, y],
                    expected: expected.to_array(),
                    observed: observed.to_array(),
                }
            })
            .collect();
    }
    Ok(report)
}

/// A ranked explanation.
#[derive(Clone)]
struct Candidate {
    variant: Variant,
    same: Vec<Mistake>,
    score: f64,
}

fn push_unique(list: &mut Vec<String>, s: String) {
    if !list.contains(&s) {
        list.push(s);
    }
}

fn max_diff(a: [u8; 3], b: [u8; 3]) -> u8 {
    (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap_or(0)
}

/// Whether two variants' bytes are the same image (within 1/255: the rounding of two
/// evaluation orders).
fn same_bytes(a: &[[u8; 3]], b: &[[u8; 3]]) -> bool {
    a.iter().zip(b).all(|(x, y)| max_diff(*x, *y) <= 1)
}

/// At most `n` of `pixels`, evenly spread.
fn spread(pixels: &[u32], n: usize) -> Vec<u32> {
    if pixels.len() <= n {
        return pixels.to_vec();
    }
    (0..n).map(|k| pixels[k * pixels.len() / n]).collect()
}

/// A student's byte back to linear light, as the scene encodes.
fn decode(p: [u8; 3], encoding: Encoding) -> Vec3A {
    let f = |b: u8| {
        let e = f32::from(b) / 255.0;
        match encoding {
            Encoding::Linear => e,
            Encoding::Srgb => srgb_decode(e),
        }
    };
    Vec3A::new(f(p[0]), f(p[1]), f(p[2]))
}

/// `variant`'s bytes at `pixels` (indices `y·width + x`), by the render's pixel path.
#[must_use]
pub fn render_variant(
    scene: &Scene,
    reference: &Integrator,
    variant: &Variant,
    pixels: &[u32],
) -> Vec<[u8; 3]> {
    let vscene = variant.scene(scene);
    let frame = variant.frame(scene, reference.frame());
    if variant.changes_shading() {
        let integrator = Integrator::with_shading(&vscene, Mistaken::new(variant));
        variant_pixels(&integrator, variant, &frame, pixels)
    } else if matches!(vscene, std::borrow::Cow::Borrowed(_)) {
        variant_pixels(reference, variant, &frame, pixels)
    } else {
        variant_pixels(&Integrator::new(&vscene), variant, &frame, pixels)
    }
}

fn variant_pixels<S: Shading>(
    integrator: &Integrator<S>,
    variant: &Variant,
    frame: &CameraFrame,
    pixels: &[u32],
) -> Vec<[u8; 3]> {
    let scene = integrator.scene();
    let (w, h) = (scene.image.width, scene.image.height);
    let n = scene.image.samples;
    let offset = variant.sample_offset(n);
    let per = (n * n) as usize;
    pixels
        .par_chunks(256)
        .flat_map_iter(|chunk| {
            let mut rays = Vec::with_capacity(chunk.len() * per);
            for &i in chunk {
                let (x, y) = (i % w, variant.source_row(i / w, h));
                rays.extend(
                    integrator
                        .sample_positions(x, y)
                        .map(|(sx, sy)| frame.ray(sx + offset, sy + offset)),
                );
            }
            let hits: Vec<Option<Hit>> = rays.iter().map(|r| integrator.camera_hit(r)).collect();
            let mut colors = vec![Vec3A::ZERO; rays.len()];
            integrator.shade_samples(&rays, &hits, &mut colors, &mut Scratch::default());
            colors
                .chunks_exact(per)
                .map(|c| variant.encode(mean(c), scene.image.encoding))
                .collect::<Vec<_>>()
        })
        .collect()
}

/// The recorded samples of each of `pixels`, by the lecture's pixel path.
fn recorded(integrator: &Integrator, pixels: &[u32]) -> Vec<Vec<Sample>> {
    let w = integrator.scene().image.width;
    pixels
        .par_iter()
        .map(|&i| {
            let rays: Vec<Ray> = integrator
                .sample_positions(i % w, i / w)
                .map(|(sx, sy)| integrator.frame().ray(sx, sy))
                .collect();
            let hits: Vec<Option<Hit>> = rays.iter().map(|r| integrator.camera_hit(r)).collect();
            let mut colors = vec![Vec3A::ZERO; rays.len()];
            integrator.shade_samples_recorded(&rays, &hits, &mut colors, &mut Scratch::default())
        })
        .collect()
}

fn pass_mean(pass: Pass, samples: &[Sample], scene: &Scene) -> Vec3A {
    let values: Vec<Vec3A> = samples.iter().map(|s| pass.value(s, scene)).collect();
    mean(&values)
}

/// Which of `pixels` lie on a silhouette or a shadow edge: their centre ray, or one of their 8
/// neighbours', hits another object (or nothing), a surface more than [`DEPTH_JUMP`] nearer or
/// farther, or is in the shadow of another set of lights.
fn edge_pixels(integrator: &Integrator, pixels: &[u32]) -> Vec<bool> {
    let scene = integrator.scene();
    let (w, h) = (i64::from(scene.image.width), i64::from(scene.image.height));
    let neighbours = |i: u32| {
        let (x, y) = (i64::from(i) % w, i64::from(i) / w);
        (-1..=1)
            .flat_map(move |dy| (-1..=1).map(move |dx| (x + dx, y + dy)))
            .filter(move |&(nx, ny)| (nx, ny) != (x, y) && nx >= 0 && ny >= 0 && nx < w && ny < h)
            .map(move |(nx, ny)| (ny * w + nx) as u32)
    };
    // Each pixel's centre ray once, though it neighbours up to 8 of `pixels`: what it hits,
    // where, and which lights shadow it.
    let mut needed: Vec<u32> = pixels
        .iter()
        .flat_map(|&i| std::iter::once(i).chain(neighbours(i)))
        .collect();
    needed.sort_unstable();
    needed.dedup();
    let keys: Vec<(Option<usize>, f32, u64)> = needed
        .par_iter()
        .map(|&i| {
            let (x, y) = (i % scene.image.width, i / scene.image.width);
            let ray = integrator.frame().ray(x as f32 + 0.5, y as f32 + 0.5);
            let hit = integrator.camera_hit(&ray);
            let mut c = [Vec3A::ZERO];
            let s =
                integrator.shade_samples_recorded(&[ray], &[hit], &mut c, &mut Scratch::default());
            let shadowed = s[0]
                .lights
                .iter()
                .take(64)
                .enumerate()
                .filter(|(_, l)| l.visibility.is_some_and(|v| v < 0.5))
                .fold(0u64, |m, (k, _)| m | 1 << k);
            (hit.map(|h| h.object), hit.map_or(0.0, |h| h.t), shadowed)
        })
        .collect();
    let key = |i: u32| {
        keys[needed
            .binary_search(&i)
            .expect("every neighbour's key is made")]
    };
    pixels
        .par_iter()
        .map(|&i| {
            let me = key(i);
            neighbours(i).any(|n| {
                let other = key(n);
                other.0 != me.0
                    || other.2 != me.2
                    || (me.0.is_some() && (other.1 - me.1).abs() > DEPTH_JUMP * me.1.abs())
            })
        })
        .collect()
}

/// Fit the student's image, in linear light, per channel to the passes at `departing` and
/// `rest` (no edge among them), leaving out saturated pixels.
fn fit(
    scene: &Scene,
    student: &StudentImage,
    departing: &[u32],
    rest: &[u32],
    samples_at: &dyn Fn(&[u32]) -> Vec<Vec<Sample>>,
) -> Fit {
    // Neither holds an edge: `departing` is the pixels off no edge, `rest` those not off.
    let pixels: Vec<u32> = departing
        .iter()
        .chain(rest)
        .copied()
        .filter(|&i| {
            student.pixels[i as usize]
                .iter()
                .all(|&b| b != 0 && b != 255)
        })
        .collect();
    let pixels = spread(&pixels, 8_000);
    let samples = samples_at(&pixels);
    let encoding = scene.image.encoding;
    // The terms: the additive passes, which sum to the beauty.
    let terms: Vec<Pass> = Pass::ALL.into_iter().filter(|p| p.is_additive()).collect();
    // Rows: per pixel the passes and the student's value; kept where the passes sum to the
    // beauty (not under gl's clamp).
    let mut rows: Vec<(Vec<Vec3A>, Vec3A)> = Vec::new();
    for (&i, s) in pixels.iter().zip(&samples) {
        let values: Vec<Vec3A> = terms.iter().map(|&p| pass_mean(p, s, scene)).collect();
        let colors: Vec<Vec3A> = s.iter().map(|x| x.color).collect();
        let beauty = mean(&colors);
        let sum = values.iter().fold(Vec3A::ZERO, |a, &b| a + b);
        if (sum - beauty).abs().max_element() > 1e-4 {
            continue;
        }
        rows.push((values, decode(student.pixels[i as usize], encoding)));
    }
    // The terms the scene has at these pixels.
    let used: Vec<usize> = (0..terms.len())
        .filter(|&k| rows.iter().any(|(t, _)| t[k].max_element() > 1e-3))
        .collect();
    let mut coefficients: Vec<(&'static str, [f64; 3])> =
        used.iter().map(|&k| (terms[k].name(), [0.0; 3])).collect();
    let mut sq = 0.0;
    for c in 0..3 {
        let m = used.len();
        let mut ata = vec![0.0f64; m * m];
        let mut atb = vec![0.0f64; m];
        for (t, y) in &rows {
            for a in 0..m {
                let xa = f64::from(t[used[a]][c]);
                atb[a] += xa * f64::from(y[c]);
                for b in 0..m {
                    ata[a * m + b] += xa * f64::from(t[used[b]][c]);
                }
            }
        }
        let x = solve(&mut ata, &mut atb, m);
        for (a, v) in x.iter().enumerate() {
            coefficients[a].1[c] = *v;
        }
        for (t, y) in &rows {
            let p: f64 = (0..m).map(|a| x[a] * f64::from(t[used[a]][c])).sum();
            sq += (p - f64::from(y[c])).powi(2);
        }
    }
    let rms = if rows.is_empty() {
        0.0
    } else {
        (sq / (3 * rows.len()) as f64).sqrt()
    };
    let explained = !rows.is_empty() && rms <= FIT_EXPLAINS;
    let off = coefficients
        .iter()
        .filter(|(_, c)| c.iter().any(|v| (v - 1.0).abs() > FIT_OFF))
        .map(|(n, _)| *n)
        .collect();
    Fit {
        explained,
        rms,
        pixels: rows.len(),
        coefficients,
        off,
    }
}

/// Solve the `m × m` normal equations `a x = b` by Gaussian elimination with partial pivoting,
/// with a small ridge so an unused direction gives 0 rather than a division by zero. (Eight
/// unknowns at most: no linear-algebra crate for that.)
fn solve(a: &mut [f64], b: &mut [f64], m: usize) -> Vec<f64> {
    let scale = (0..m)
        .map(|i| a[i * m + i])
        .fold(0.0f64, f64::max)
        .max(1e-30);
    for i in 0..m {
        a[i * m + i] += 1e-12 * scale;
    }
    for col in 0..m {
        let pivot = (col..m)
            .max_by(|&i, &j| a[i * m + col].abs().total_cmp(&a[j * m + col].abs()))
            .unwrap_or(col);
        if pivot != col {
            for k in 0..m {
                a.swap(col * m + k, pivot * m + k);
            }
            b.swap(col, pivot);
        }
        let p = a[col * m + col];
        if p.abs() < 1e-300 {
            continue;
        }
        for row in col + 1..m {
            let f = a[row * m + col] / p;
            for k in col..m {
                a[row * m + k] -= f * a[col * m + k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = vec![0.0; m];
    for row in (0..m).rev() {
        let s: f64 = (row + 1..m).map(|k| a[row * m + k] * x[k]).sum();
        let p = a[row * m + row];
        x[row] = if p.abs() < 1e-300 {
            0.0
        } else {
            (b[row] - s) / p
        };
    }
    x
}

impl Report {
    /// The parts this report fails, each with its evidence: the first diagnosis's parts; when
    /// nothing in the catalogue explains the image, the terms the fit finds off; when neither
    /// does, every part ("unexplained difference"). Empty on a match.
    #[must_use]
    pub fn failed_parts(&self) -> Vec<(Part, String)> {
        if self.matches() {
            return Vec::new();
        }
        if let Some(d) = self.diagnoses.first() {
            let mut out: Vec<(Part, String)> = Vec::new();
            for (k, id) in d.ids.iter().enumerate() {
                let Some(m) = Mistake::from_id(id) else {
                    continue;
                };
                if out.iter().any(|(p, _)| *p == m.part()) {
                    continue;
                }
                out.push((
                    m.part(),
                    format!(
                        "{} ({}), confidence {:.1} %: at pixel ({}, {}) illum has {}, the image implies {}",
                        d.mistakes[k],
                        d.formulas[k],
                        100.0 * d.confidence,
                        d.pixel[0],
                        d.pixel[1],
                        rgb(d.expected),
                        rgb(d.observed)
                    ),
                ));
            }
            return out;
        }
        let fitted: Vec<(Part, String)> = self
            .fit
            .iter()
            .filter(|f| f.explained)
            .flat_map(|f| &f.off)
            .filter_map(|&term| {
                let part = match term {
                    "ambient" | "emission" => Part::Ambient,
                    "diffuse" => Part::Diffuse,
                    "specular" => Part::Specular,
                    "depth-cue" => Part::DepthCue,
                    _ => return None,
                };
                let c = self.fit.as_ref()?.coefficients.iter().find(|(n, _)| *n == term)?.1;
                Some((
                    part,
                    format!(
                        "the {term} term is {:.2} {:.2} {:.2} times what it should be (fit to the passes)",
                        c[0], c[1], c[2]
                    ),
                ))
            })
            .collect();
        if !fitted.is_empty() {
            return fitted;
        }
        Part::ALL
            .iter()
            .map(|&p| {
                (
                    p,
                    format!(
                        "unexplained difference: {} pixels off, largest {}/255",
                        self.pixels_off, self.max_difference
                    ),
                )
            })
            .collect()
    }

    /// Gradescope's autograder `results.json`: one test per [`Part`], worth its points in the
    /// scene's `[grading]` table; the score is the passed parts' points.
    #[must_use]
    pub fn gradescope(&self, grading: &crate::scene::Grading) -> serde_json::Value {
        let failed = self.failed_parts();
        let mut score = 0.0;
        let tests: Vec<serde_json::Value> = Part::ALL
            .iter()
            .map(|&p| {
                let points = f64::from(p.points(grading));
                let fail = failed.iter().find(|(q, _)| *q == p);
                let got = if fail.is_some() { 0.0 } else { points };
                score += got;
                serde_json::json!({
                    "name": p.name(),
                    "score": got,
                    "max_score": points,
                    "status": if fail.is_some() { "failed" } else { "passed" },
                    "output": fail.map_or_else(
                        || format!("no mistake of the {} part found", p.name()),
                        |(_, e)| e.clone()
                    ),
                })
            })
            .collect();
        let max: f64 = Part::ALL.iter().map(|p| f64::from(p.points(grading))).sum();
        serde_json::json!({
            "score": score,
            "max_score": max,
            "output": self.to_text(),
            "tests": tests,
        })
    }
}

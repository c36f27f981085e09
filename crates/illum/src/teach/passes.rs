//! Per-term passes: the picture split into the terms of the lighting equation.

use crate::control::{Cancelled, RenderOptions};
use crate::film::Film;
use crate::geometry::Ray;
use crate::integrator::{mean, Integrator, Sample, Scratch};
use crate::scene::{Atmosphere, Scene};
use glam::Vec3A;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering};

/// One pass. The *additive* passes sum to the beauty image (in linear float):
///
/// `s0·emission + s0·ambient + s0·diffuse + s0·specular + s0·reflected + s0·transmitted
///  + depth-cue + background = beauty`,
///
/// where `depth-cue` is `(1 − s0)·I_dc` (or the fog term) and `background` is the colour of
/// samples that hit nothing. The others — `attenuation` (the mean over lights of
/// `f_att · spot`), `s0`, `normal` (the shading normal, x y z in R G B) and `depth` (the
/// distance the atmosphere uses, eye-plane by default), `uv` (the texture coordinates,
/// wrapped to [0, 1) as repeat wraps them, u in R and v in G) and `albedo` (k_d O_d as shaded,
/// its maps applied) — are extra channels, not summands.
/// Under the `gl` model the lit colour is clamped before the sum, so the additive passes sum to
/// the beauty only where no channel exceeded 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Pass {
    /// `s0·E`.
    Emission,
    /// `s0·(k_a I_a O_d + Σ f_att·spot·k_a I_a,l O_d)`.
    Ambient,
    /// `s0·Σ f_att·spot·vis·I_p k_d O_d max(N·L, 0)`.
    Diffuse,
    /// `s0·Σ f_att·spot·vis·I_p k_s O_s S`.
    Specular,
    /// `s0·k_r I_reflected`.
    Reflected,
    /// `s0·k_t I_transmitted`.
    Transmitted,
    /// `(1 − s0)·I_dc`.
    DepthCue,
    /// The background, where samples hit nothing.
    Background,
    /// Mean over lights of `f_att · spot`.
    Attenuation,
    /// `s0` (or the fog factor), 1 where nothing is hit.
    S0,
    /// The shading normal.
    Normal,
    /// The depth the atmosphere uses; 0 where nothing is hit.
    Depth,
    /// The texture coordinates (u, v, 0), wrapped to [0, 1); 0 where there are none.
    Uv,
    /// The diffuse colour k_d O_d as shaded (its maps applied); 0 where nothing is hit.
    Albedo,
}

impl Pass {
    /// Every pass, in a fixed order.
    pub const ALL: [Pass; 14] = [
        Pass::Emission,
        Pass::Ambient,
        Pass::Diffuse,
        Pass::Specular,
        Pass::Reflected,
        Pass::Transmitted,
        Pass::DepthCue,
        Pass::Background,
        Pass::Attenuation,
        Pass::S0,
        Pass::Normal,
        Pass::Depth,
        Pass::Uv,
        Pass::Albedo,
    ];

    /// The name on the command line and in file names.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Pass::Emission => "emission",
            Pass::Ambient => "ambient",
            Pass::Diffuse => "diffuse",
            Pass::Specular => "specular",
            Pass::Reflected => "reflected",
            Pass::Transmitted => "transmitted",
            Pass::DepthCue => "depth-cue",
            Pass::Background => "background",
            Pass::Attenuation => "attenuation",
            Pass::S0 => "s0",
            Pass::Normal => "normal",
            Pass::Depth => "depth",
            Pass::Uv => "uv",
            Pass::Albedo => "albedo",
        }
    }

    /// The pass with this name.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Pass> {
        Pass::ALL.into_iter().find(|p| p.name() == name)
    }

    /// This pass's value for one camera sample of `scene`, as [`render_passes`] averages it.
    #[must_use]
    pub fn value(self, s: &Sample, scene: &Scene) -> Vec3A {
        let hit = s.hit.is_some();
        match self {
            Pass::Emission => s.s0 * s.shade.emission,
            Pass::Ambient => s.s0 * s.shade.ambient,
            Pass::Diffuse => s.s0 * s.shade.diffuse,
            Pass::Specular => s.s0 * s.shade.specular,
            Pass::Reflected => s.s0 * s.reflected,
            Pass::Transmitted => s.s0 * s.transmitted,
            Pass::DepthCue if hit => {
                let cue_color = match &scene.atmosphere {
                    Some(Atmosphere::DepthCue(c, _)) => c.color,
                    Some(Atmosphere::Fog(f)) => f.color,
                    None => Vec3A::ZERO,
                };
                (1.0 - s.s0) * cue_color
            }
            Pass::Background if !hit => scene.image.background,
            Pass::DepthCue | Pass::Background => Vec3A::ZERO,
            Pass::Attenuation if !s.lights.is_empty() => {
                let sum: f32 = s
                    .lights
                    .iter()
                    .map(|l| l.sample.f_att * l.sample.spot)
                    .sum();
                Vec3A::splat(sum / s.lights.len() as f32)
            }
            Pass::Attenuation => Vec3A::ZERO,
            Pass::S0 => Vec3A::splat(s.s0),
            Pass::Normal => s.point.map_or(Vec3A::ZERO, |p| p.n),
            Pass::Depth if hit => Vec3A::splat(s.depth),
            Pass::Depth => Vec3A::ZERO,
            Pass::Uv => s.texture.as_ref().map_or(Vec3A::ZERO, |t| {
                let w = t.uv - t.uv.floor();
                Vec3A::new(w.x, w.y, 0.0)
            }),
            Pass::Albedo => s.material.map_or(Vec3A::ZERO, |m| m.k_d * m.o_d),
        }
    }

    /// Whether the pass is a summand of the beauty image.
    #[must_use]
    pub fn is_additive(self) -> bool {
        !matches!(
            self,
            Pass::Attenuation | Pass::S0 | Pass::Normal | Pass::Depth | Pass::Uv | Pass::Albedo
        )
    }
}

/// The beauty image and the requested passes, all linear float.
#[derive(Clone, Debug)]
pub struct Passes {
    /// The image itself, as [`crate::render()`] makes it.
    pub beauty: Film,
    /// Each requested pass.
    pub passes: Vec<(Pass, Film)>,
}

/// Render the beauty image and `passes` in one go: every row's samples shaded by the render's
/// own pixel path with its recorder ([`Integrator::shade_samples_recorded`]), so the beauty
/// has the bytes of [`crate::render()`], and each pass is the [`mean`] of its samples' values,
/// averaged exactly as the beauty is.
///
/// # Errors
/// [`Cancelled`] if the cancel flag was set.
pub fn render_passes(
    scene: &Scene,
    passes: &[Pass],
    options: &RenderOptions,
) -> Result<Passes, Cancelled> {
    let integrator = Integrator::cancellable(scene, options.cancel);
    let (w, h) = (scene.image.width as usize, scene.image.height as usize);
    let k = passes.len();
    let n = scene.image.samples as usize;
    let per_pixel = n * n;
    // One buffer: per pixel, the beauty then each pass.
    let mut data = vec![Vec3A::ZERO; w * h * (k + 1)];
    let done = AtomicU32::new(0);
    data.par_chunks_mut(w * (k + 1)).enumerate().for_each_init(
        || {
            (
                Vec::<Ray>::new(),
                Vec::new(),
                Vec::new(),
                Vec::new(),
                Scratch::default(),
            )
        },
        |(rays, hits, colors, values, scratch), (y, row)| {
            if options.cancelled() {
                return;
            }
            rays.clear();
            for x in 0..w as u32 {
                rays.extend(
                    integrator
                        .sample_positions(x, y as u32)
                        .map(|(sx, sy)| integrator.frame().ray(sx, sy)),
                );
            }
            hits.clear();
            hits.extend(rays.iter().map(|r| integrator.camera_hit(r)));
            colors.resize(rays.len(), Vec3A::ZERO);
            let samples = integrator.shade_samples_recorded(rays, hits, colors, scratch);
            for x in 0..w {
                let px = &mut row[x * (k + 1)..(x + 1) * (k + 1)];
                let at = x * per_pixel..(x + 1) * per_pixel;
                px[0] = mean(&colors[at.clone()]);
                for (slot, pass) in px[1..].iter_mut().zip(passes) {
                    values.clear();
                    values.extend(samples[at.clone()].iter().map(|s| pass.value(s, scene)));
                    *slot = mean(values);
                }
            }
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(p) = options.progress {
                p(d);
            }
        },
    );
    if options.cancelled() {
        return Err(Cancelled);
    }
    let film = |i: usize| Film {
        width: w as u32,
        height: h as u32,
        pixels: data.iter().skip(i).step_by(k + 1).copied().collect(),
    };
    Ok(Passes {
        beauty: film(0),
        passes: passes
            .iter()
            .enumerate()
            .map(|(i, p)| (*p, film(i + 1)))
            .collect(),
    })
}

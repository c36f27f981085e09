//! Rendering: from a scene to a film.

mod batched;
mod clip;
mod packet;
mod passes;
mod raster;
mod raster_scene;
mod raycast;
mod region;
mod stream;

pub use batched::ShadeScratch;
pub use passes::{render_passes, Pass, Passes};
pub use raster::{render_raster, Rasterizer, TILE};
pub use raster_scene::{raster_scene, SPHERE_SLICES, SPHERE_STACKS};
pub use raycast::{Candidate, Hit, Sample, SphereQuad, Tracer, EPSILON_SCALE};
pub use region::{crop, render_region, Region};
pub use stream::{render_png, RenderPngError};

use crate::film::Film;
use crate::geometry::Ray;
use crate::scene::Scene;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};

/// The render was stopped through [`RenderOptions::cancel`].
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[error("the render was cancelled")]
pub struct Cancelled;

/// Hooks into a running render.
#[derive(Default)]
pub struct RenderOptions<'a> {
    /// Called from worker threads with the number of rows finished so far.
    pub progress: Option<&'a (dyn Fn(u32) + Sync)>,
    /// Set to stop the render; rows not yet started are skipped.
    pub cancel: Option<&'a AtomicBool>,
}

/// Render the whole image with the scene's backend (the ray caster unless `render.backend`
/// says "raster").
///
/// Each pixel is computed on its own from the scene alone, so the result is the same whatever
/// the number of threads.
#[must_use]
pub fn render(scene: &Scene) -> Film {
    match render_with(scene, &RenderOptions::default()) {
        Ok(film) => film,
        // Without a cancel flag nothing can cancel the render.
        Err(Cancelled) => unreachable!("a render without a cancel flag was cancelled"),
    }
}

/// [`render`] with progress reports and cancellation.
///
/// # Errors
/// [`Cancelled`] if the cancel flag was set before the last row finished.
pub fn render_with(scene: &Scene, options: &RenderOptions) -> Result<Film, Cancelled> {
    if scene.backend == crate::scene::Backend::Raster {
        return render_raster(scene, options);
    }
    trace_rect(
        scene,
        Region::full(scene.image.width, scene.image.height),
        options,
    )
}

/// Ray-cast the pixels of `r` (the whole image or a `--region`): bands of [`RAY_TILE`] rows in
/// parallel, each band in [`RAY_TILE`] × [`RAY_TILE`] tiles whose hits are shaded together
/// ([`Tracer::shade_hits`]). A pixel's colour depends on nothing but its coordinates, so a
/// region is exactly the crop of the full image.
pub(crate) fn trace_rect(
    scene: &Scene,
    r: Region,
    options: &RenderOptions,
) -> Result<Film, Cancelled> {
    let tracer = Tracer::new(scene);
    let w = r.width();
    let mut film = Film::new(w, r.height());
    let done = AtomicU32::new(0);
    let cancelled = || options.cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    let tile = RAY_TILE as usize;
    film.pixels
        .par_chunks_mut(w as usize * tile)
        .enumerate()
        .for_each_init(BandScratch::default, |scratch, (band, rows)| {
            if cancelled() {
                return;
            }
            let band_h = tracer.render_band(r, band, rows, scratch);
            let n = done.fetch_add(band_h, Ordering::Relaxed) + band_h;
            if let Some(p) = options.progress {
                p(n);
            }
        });
    if cancelled() {
        return Err(Cancelled);
    }
    Ok(film)
}

/// The side of the ray caster's tiles: 256 samples shaded together, small enough that a
/// tile's hits and rays stay in the first-level cache, large enough for neighbouring shadow
/// rays to share their blockers.
pub const RAY_TILE: u32 = 16;

/// Camera rays are traced in blocks of this many pixels a side, sharing a candidate list.
const BLOCK: usize = 4;

/// Past this many candidates a block of camera rays uses the BVH...
const CAMERA_LIMIT: usize = 64;

/// ...and a tile's list is not kept (its blocks collect their own).
const TILE_LIMIT: usize = 512;

/// A thread's buffers for [`Tracer::render_tile`].
#[derive(Default)]
struct BandScratch {
    order: Vec<(u32, u32)>,
    candidates: Vec<Candidate>,
    tile_candidates: Vec<Candidate>,
    rays: Vec<Ray>,
    hits: Vec<Option<Hit>>,
    colors: Vec<glam::Vec3A>,
    shade: ShadeScratch,
}

impl Tracer<'_> {
    /// Render band `band` of region `r` (its rows `RAY_TILE · band` on, as many as `rows`
    /// holds, `rows` being that many whole rows of the region) tile by tile, writing every
    /// pixel of `rows`; returns the number of rows.
    fn render_band(
        &self,
        r: Region,
        band: usize,
        rows: &mut [glam::Vec3A],
        s: &mut BandScratch,
    ) -> u32 {
        let y0 = r.y0 + band as u32 * RAY_TILE;
        let band_h = (rows.len() / r.width() as usize) as u32;
        for x0 in (r.x0..r.x1).step_by(RAY_TILE as usize) {
            let tw = (r.x1 - x0).min(RAY_TILE);
            self.render_tile(x0, y0, tw, band_h, rows, r, s);
        }
        band_h
    }

    /// Render the `tw × th` pixels at (`x0`, `y0`) into `rows`, the band of rows of region `r`
    /// starting at image row `y0`: every sample's ray, its closest hit, then all hits shaded at
    /// once. Each pixel gets the mean of its samples in [`Tracer::sample_positions`]
    /// order, as [`Tracer::pixel`] computes it.
    #[allow(clippy::too_many_arguments)]
    fn render_tile(
        &self,
        x0: u32,
        y0: u32,
        tw: u32,
        th: u32,
        rows: &mut [glam::Vec3A],
        r: Region,
        s: &mut BandScratch,
    ) {
        let n = self.scene.image.samples;
        let per_pixel = (n * n) as usize;
        s.rays.clear();
        s.hits.clear();
        s.order.clear();
        // The tile's candidates, from the rays through its corners (which bound all its rays);
        // then, in blocks of BLOCK × BLOCK pixels, the part of them each block can meet, shared
        // by the block's rays (whose hits are also neighbours in the shading batches).
        let corners = [(x0, y0), (x0 + tw, y0), (x0, y0 + th), (x0 + tw, y0 + th)]
            .map(|(x, y)| self.frame.ray(x as f32, y as f32));
        let tile_listed = self.camera_candidates(&corners, TILE_LIMIT, &mut s.tile_candidates);
        if tile_listed && s.tile_candidates.is_empty() && !self.has_unbounded() {
            // No ray of the tile can hit anything: every sample is the background (a miss's
            // colour in `shade_hit`), and a pixel their mean, summed as below.
            let b = self.scene.image.background;
            let px = if per_pixel == 1 {
                b
            } else {
                (0..per_pixel).fold(glam::Vec3A::ZERO, |a, _| a + b) / per_pixel as f32
            };
            for y in y0..y0 + th {
                let row = ((y - y0) * r.width() + x0 - r.x0) as usize;
                rows[row..row + tw as usize].fill(px);
            }
            return;
        }
        for by in (0..th).step_by(BLOCK) {
            for bx in (0..tw).step_by(BLOCK) {
                let first = s.rays.len();
                for y in y0 + by..y0 + (by + BLOCK as u32).min(th) {
                    for x in x0 + bx..x0 + (bx + BLOCK as u32).min(tw) {
                        s.order.push((x, y));
                        if n == 1 {
                            // `sample_positions`' one position, x + (0 + ½)·1, without the
                            // iterator (a fifth of this loop's instructions). Measured: plain
                            // nested loops for every N still cost 454 M instructions on the
                            // grid against this case's 422 M. fast_path holds both to the
                            // scalar `pixel`, which uses `sample_positions`.
                            s.rays.push(self.frame.ray(x as f32 + 0.5, y as f32 + 0.5));
                        } else {
                            for (sx, sy) in self.sample_positions(x, y) {
                                s.rays.push(self.frame.ray(sx, sy));
                            }
                        }
                    }
                }
                let rays = &s.rays[first..];
                let listed = if tile_listed {
                    self.camera_candidates_within(rays, &s.tile_candidates, &mut s.candidates);
                    s.candidates.len() <= CAMERA_LIMIT
                } else {
                    self.camera_candidates(rays, CAMERA_LIMIT, &mut s.candidates)
                };
                if listed {
                    self.closest_among_each(rays, &s.candidates, &mut s.hits);
                } else {
                    for ray in rays {
                        s.hits.push(self.closest_hit(ray, 0.0, f32::INFINITY));
                    }
                }
            }
        }
        s.colors.resize(s.rays.len(), glam::Vec3A::ZERO);
        self.shade_hits(&s.rays, &s.hits, &mut s.colors, &mut s.shade);
        for (&(x, y), c) in s.order.iter().zip(s.colors.chunks(per_pixel)) {
            let px = &mut rows[((y - y0) * r.width() + x - r.x0) as usize];
            *px = if per_pixel == 1 {
                c[0]
            } else {
                c.iter().fold(glam::Vec3A::ZERO, |a, &b| a + b) / per_pixel as f32
            };
        }
    }
}

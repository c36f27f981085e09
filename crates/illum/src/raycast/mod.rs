//! The ray caster: camera rays in tiles, their closest hits found in packets, every tile's
//! hits handed to the integrator together.
//!
//! A band of [`RAY_TILE`] rows is cut into [`RAY_TILE`] × [`RAY_TILE`] tiles. A tile's corner
//! rays bound all its camera rays, so one BVH pass with a cone test (a cylinder in
//! orthographic) lists the objects the tile can see, and each 4 × 4 block filters that list;
//! the block's rays then go through it as packets of 16 (`visibility/packet.rs`). The hits are
//! exactly those of one ray at a time through the BVH. The tile's samples are then shaded by
//! [`Integrator::shade_samples`] and each pixel is the [`mean`] of its samples.

use crate::control::{Cancelled, RenderOptions};
use crate::film::Film;
use crate::film::Region;
use crate::geometry::Ray;
use crate::integrator::{mean, Integrator, Scratch};
use crate::render::bands::{self, RayBands};
use crate::scene::Scene;
use crate::visibility::{Candidate, Hit};
use glam::Vec3A;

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

/// Ray-cast the pixels of `r` (the whole image or a `--region`): bands of [`RAY_TILE`] rows in
/// parallel. A pixel's colour depends on nothing but its coordinates, so a region is exactly
/// the crop of the full image.
pub(crate) fn trace_rect(
    scene: &Scene,
    r: Region,
    options: &RenderOptions,
) -> Result<Film, Cancelled> {
    let integrator = Integrator::cancellable(scene, options.cancel);
    let bands = RayBands {
        integrator: &integrator,
        region: r,
    };
    bands::film(&bands, r.width(), r.height(), options)
}

/// A thread's buffers for [`render_band`].
#[derive(Default)]
pub(crate) struct BandScratch {
    order: Vec<(u32, u32)>,
    candidates: Vec<Candidate>,
    tile_candidates: Vec<Candidate>,
    rays: Vec<Ray>,
    hits: Vec<Option<Hit>>,
    colors: Vec<Vec3A>,
    shade: Scratch,
}

/// Render band `band` of region `r` (its rows `RAY_TILE · band` on, as many as `rows` holds,
/// `rows` being that many whole rows of the region) tile by tile, writing every pixel of
/// `rows`; returns the number of rows, or `None` if the cancel flag of `options` was set (it
/// is looked at before each tile, each block of 4 × 4 pixels' camera rays, each camera ray
/// traced alone and each chunk of secondary rays, so a cancelled render stops within one of
/// those, however deep its ray tree or dense its geometry).
pub(crate) fn render_band(
    integrator: &Integrator,
    r: Region,
    band: usize,
    rows: &mut [Vec3A],
    s: &mut BandScratch,
    options: &RenderOptions,
) -> Option<u32> {
    let y0 = r.y0 + band as u32 * RAY_TILE;
    let band_h = (rows.len() / r.width() as usize) as u32;
    for x0 in (r.x0..r.x1).step_by(RAY_TILE as usize) {
        if options.cancelled() {
            return None;
        }
        let tw = (r.x1 - x0).min(RAY_TILE);
        render_tile(integrator, x0, y0, tw, band_h, rows, r, s);
    }
    // A tile stopped part-way has meaningless pixels: never report it done.
    (!options.cancelled()).then_some(band_h)
}

/// Render the `tw × th` pixels at (`x0`, `y0`) into `rows`, the band of rows of region `r`
/// starting at image row `y0`: every sample's ray, its closest hit, then all hits shaded at
/// once, and each pixel the mean of its samples in [`Integrator::sample_positions`] order.
#[allow(clippy::too_many_arguments)]
fn render_tile(
    integrator: &Integrator,
    x0: u32,
    y0: u32,
    tw: u32,
    th: u32,
    rows: &mut [Vec3A],
    r: Region,
    s: &mut BandScratch,
) {
    let tracer = &integrator.tracer;
    let frame = integrator.frame();
    let n = integrator.scene().image.samples;
    let per_pixel = (n * n) as usize;
    s.rays.clear();
    s.hits.clear();
    s.order.clear();
    // The tile's candidates, from the rays through its corners (which bound all its rays);
    // then, in blocks of BLOCK × BLOCK pixels, the part of them each block can meet, shared by
    // the block's rays (whose hits are also neighbours in the shading batches).
    let corners = [(x0, y0), (x0 + tw, y0), (x0, y0 + th), (x0 + tw, y0 + th)]
        .map(|(x, y)| frame.ray(x as f32, y as f32));
    let tile_listed = tracer.camera_candidates(&corners, TILE_LIMIT, &mut s.tile_candidates);
    if tile_listed && s.tile_candidates.is_empty() && !tracer.has_unbounded() {
        // No ray of the tile can hit anything: every sample is the background, and a pixel
        // their mean.
        s.colors.clear();
        s.colors
            .resize(per_pixel, integrator.scene().image.background);
        let px = mean(&s.colors);
        for y in y0..y0 + th {
            let row = ((y - y0) * r.width() + x0 - r.x0) as usize;
            rows[row..row + tw as usize].fill(px);
        }
        return;
    }
    for by in (0..th).step_by(BLOCK) {
        for bx in (0..tw).step_by(BLOCK) {
            if integrator.cancelled() {
                // The caller sees the flag and drops the tile.
                return;
            }
            let first = s.rays.len();
            for y in y0 + by..y0 + (by + BLOCK as u32).min(th) {
                for x in x0 + bx..x0 + (bx + BLOCK as u32).min(tw) {
                    s.order.push((x, y));
                    if n == 1 {
                        // `sample_positions`' one position, x + (0 + ½)·1, without the
                        // iterator, which costs this loop more than the ray itself
                        // (BENCHMARKS.md). fast_path holds both to `Integrator::pixel`.
                        s.rays.push(frame.ray(x as f32 + 0.5, y as f32 + 0.5));
                    } else {
                        for (sx, sy) in integrator.sample_positions(x, y) {
                            s.rays.push(frame.ray(sx, sy));
                        }
                    }
                }
            }
            let rays = &s.rays[first..];
            let listed = if tile_listed {
                tracer.camera_candidates_within(rays, &s.tile_candidates, &mut s.candidates);
                s.candidates.len() <= CAMERA_LIMIT
            } else {
                tracer.camera_candidates(rays, CAMERA_LIMIT, &mut s.candidates)
            };
            if listed {
                tracer.closest_among_each(rays, &s.candidates, &mut s.hits, || {
                    integrator.cancelled()
                });
            } else {
                for ray in rays {
                    // One ray through dense geometry (a million coincident triangles) can
                    // take milliseconds: look at the flag between rays.
                    let hit = if integrator.cancelled() {
                        None
                    } else {
                        tracer.closest_hit(ray, 0.0, f32::INFINITY)
                    };
                    s.hits.push(hit);
                }
            }
        }
    }
    s.colors.resize(s.rays.len(), Vec3A::ZERO);
    integrator.shade_samples(&s.rays, &s.hits, &mut s.colors, &mut s.shade);
    let at = |x: u32, y: u32| ((y - y0) * r.width() + x - r.x0) as usize;
    if per_pixel == 1 {
        // `mean` of one sample is the sample; through `chunks(1)` and `mean`'s length match
        // this loop cost the Phong grid 4 % of its instructions (BENCHMARKS.md).
        for (&(x, y), &c) in s.order.iter().zip(&s.colors) {
            rows[at(x, y)] = c;
        }
    } else {
        for (&(x, y), c) in s.order.iter().zip(s.colors.chunks(per_pixel)) {
            rows[at(x, y)] = mean(c);
        }
    }
}

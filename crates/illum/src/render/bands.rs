//! Both backends render the image in bands of whole rows, top to bottom: the ray caster's of
//! [`RAY_TILE`] rows, the rasterizer's one row of its [`TILE`]-pixel tiles. [`Bands`] is what
//! the drivers see of them — [`film`] here, and `render_png`'s stream, which converts and
//! compresses each band as it is done.

use super::{Cancelled, RenderOptions};
use crate::film::{Film, Region};
use crate::integrator::Integrator;
use crate::raster::{Rasterizer, TileScratch, TILE};
use crate::raycast::{render_band, BandScratch, RAY_TILE};
use glam::Vec3A;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering};

/// A backend rendering an image in bands of whole rows, top to bottom.
pub(crate) trait Bands: Sync {
    /// A worker thread's buffers, kept across its bands.
    type Scratch: Default + Send;
    /// Rows in a band (the last band may have fewer).
    const ROWS: u32;
    /// Render band `k` (the image's rows `ROWS · k` on) into `pixels`, that many whole rows,
    /// every pixel written. Returns the number of rows, or `None` if the render was cancelled.
    fn render(
        &self,
        k: usize,
        pixels: &mut [Vec3A],
        scratch: &mut Self::Scratch,
        options: &RenderOptions,
    ) -> Option<u32>;
}

/// The ray caster's bands of `region` ([`render_band`]).
pub(crate) struct RayBands<'a> {
    pub integrator: &'a Integrator<'a>,
    pub region: Region,
}

impl Bands for RayBands<'_> {
    type Scratch = BandScratch;
    const ROWS: u32 = RAY_TILE;
    fn render(
        &self,
        k: usize,
        pixels: &mut [Vec3A],
        scratch: &mut BandScratch,
        options: &RenderOptions,
    ) -> Option<u32> {
        render_band(self.integrator, self.region, k, pixels, scratch, options)
    }
}

/// The rasterizer's bands of the whole image ([`Rasterizer::render_band`]), `integrator`
/// being made for the rasterizer's scene.
pub(crate) struct RasterBands<'a> {
    pub raster: &'a Rasterizer<'a>,
    pub integrator: &'a Integrator<'a>,
}

impl Bands for RasterBands<'_> {
    type Scratch = TileScratch;
    const ROWS: u32 = TILE;
    fn render(
        &self,
        k: usize,
        pixels: &mut [Vec3A],
        scratch: &mut TileScratch,
        options: &RenderOptions,
    ) -> Option<u32> {
        self.raster
            .render_band(self.integrator, k, pixels, scratch, options)
    }
}

/// A `width × height` film of `bands`, the bands in parallel, each written in place;
/// `options.progress` hears the rows done so far.
///
/// # Errors
/// [`Cancelled`] if the cancel flag was set before the last band finished.
pub(crate) fn film<B: Bands>(
    bands: &B,
    width: u32,
    height: u32,
    options: &RenderOptions,
) -> Result<Film, Cancelled> {
    let mut film = Film::new(width, height);
    let done = AtomicU32::new(0);
    film.pixels
        .par_chunks_mut(width.max(1) as usize * B::ROWS as usize)
        .enumerate()
        .for_each_init(B::Scratch::default, |scratch, (k, rows)| {
            let Some(band_h) = bands.render(k, rows, scratch, options) else {
                return;
            };
            let n = done.fetch_add(band_h, Ordering::Relaxed) + band_h;
            if let Some(p) = options.progress {
                p(n);
            }
        });
    if options.cancelled() {
        return Err(Cancelled);
    }
    Ok(film)
}

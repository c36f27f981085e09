//! Rendering straight to a PNG: bands of rows converted to bytes as they finish and, at the
//! fast level, compressed while the next bands render.

use super::bands::{Bands, RasterBands, RayBands};
use super::{render_with, Cancelled, RenderOptions};
use crate::film::{encode_png, encode_rgb8, rgb8_into, Compression, FastRows, PngError};
use crate::integrator::Integrator;
use crate::raster::{raster_scene, Rasterizer};
use crate::render::Region;
use crate::scene::{Backend, Scene};
use glam::Vec3A;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Mutex;

/// [`render_png`] failed.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum RenderPngError {
    /// The cancel flag was set.
    #[error(transparent)]
    Cancelled(#[from] Cancelled),
    /// The encoder failed.
    #[error(transparent)]
    Png(#[from] PngError),
}

/// Render the scene and encode it as a PNG: the bytes of
/// `encode_png(&render_with(scene, options)?, scene.image.encoding, compression)`, made
/// without the floating-point film.
///
/// Both backends render bands of whole rows (the ray caster's of `RAY_TILE` rows, the
/// rasterizer's one row of its `TILE`-pixel tiles), taken in order by the worker threads; each
/// band is converted to 8-bit RGB as soon as it is done, so the only full-size buffer is the
/// 3-byte-a-pixel image (a 16-byte-a-pixel film costs a page fault per 256 pixels, a pass to
/// convert and a slow unmap). At [`Compression::Fast`] the worker that finishes the next band
/// in order filters and deflates it (and the bands after it that are ready) while the others
/// go on rendering.
///
/// ```
/// use illum::film::{encode_png, Compression};
/// use illum::scene::Backend;
/// use illum::{render, render_png, RenderOptions, Scene};
///
/// let mut scene = Scene::phong_grid();
/// (scene.image.width, scene.image.height) = (64, 36);
/// for backend in [Backend::Raytrace, Backend::Raster] {
///     scene.backend = backend;
///     let png = render_png(&scene, &RenderOptions::default(), Compression::Fast).unwrap();
///     assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
///     let film = render(&scene);
///     assert_eq!(png, encode_png(&film, scene.image.encoding, Compression::Fast).unwrap());
/// }
/// ```
///
/// # Errors
/// [`RenderPngError::Cancelled`] if the cancel flag was set before the last row finished;
/// [`RenderPngError::Png`] if the encoder failed.
pub fn render_png(
    scene: &Scene,
    options: &RenderOptions,
    compression: Compression,
) -> Result<Vec<u8>, RenderPngError> {
    let (w, h) = (scene.image.width, scene.image.height);
    if w == 0 || h == 0 {
        let film = render_with(scene, options)?;
        return Ok(encode_png(&film, scene.image.encoding, compression)?);
    }
    match scene.backend {
        Backend::Raster => {
            let derived = raster_scene(scene);
            let raster = Rasterizer::new(&derived);
            let integrator = Integrator::cancellable(&derived, options.cancel);
            let bands = RasterBands {
                raster: &raster,
                integrator: &integrator,
            };
            encode_bands(&bands, scene, options, compression)
        }
        Backend::Raytrace => {
            let integrator = Integrator::cancellable(scene, options.cancel);
            let bands = RayBands {
                integrator: &integrator,
                region: Region::full(w, h),
            };
            encode_bands(&bands, scene, options, compression)
        }
    }
}

/// Render `bands` and encode the image at `compression`: at the fast level band by band as
/// they are ready ([`FastRows`]), otherwise once the bytes are all there.
fn encode_bands<B: Bands>(
    bands: &B,
    scene: &Scene,
    options: &RenderOptions,
    compression: Compression,
) -> Result<Vec<u8>, RenderPngError> {
    let (w, h, encoding) = (scene.image.width, scene.image.height, scene.image.encoding);
    if compression != Compression::Fast {
        let rgb = render_rgb8(bands, scene, options, |_, _| Ok(()))?;
        return Ok(encode_rgb8(w, h, &rgb, encoding, compression)?);
    }
    let mut rows = FastRows::new(w, h, encoding);
    let rgb = render_rgb8(bands, scene, options, |above, band| rows.push(above, band))?;
    Ok(rows.finish(&rgb)?)
}

/// Render the whole image into 8-bit RGB (as `Film::to_rgb8` would convert it), calling
/// `on_rows(above, rows)` with each band's bytes in top-to-bottom order as they are ready,
/// `above` being the row before them (empty for the first band). The workers call it
/// themselves, one at a time: the one that finishes the next band in order writes it, and
/// every band that is ready after it, while the others go on rendering (a thread of its own
/// would make three busy threads on two cores).
fn render_rgb8<B: Bands, F>(
    bands: &B,
    scene: &Scene,
    options: &RenderOptions,
    on_rows: F,
) -> Result<Vec<u8>, RenderPngError>
where
    F: FnMut(&[u8], &[u8]) -> Result<(), PngError> + Send,
{
    let encoding = scene.image.encoding;
    let w = scene.image.width as usize;
    let band_bytes = 3 * w * B::ROWS as usize;
    let mut rgb = vec![0u8; 3 * w * scene.image.height as usize];
    let count = rgb.len().div_ceil(band_bytes);
    let done = AtomicU32::new(0);
    // The workers take the bands in order, so that they finish in about that order.
    let next = Mutex::new(rgb.chunks_mut(band_bytes).enumerate());
    let order = Mutex::new(InOrder {
        ready: vec![None; count],
        next: 0,
        sink: Some(on_rows),
        error: None,
    });
    let workers = rayon::current_num_threads().min(count);
    (0..workers).into_par_iter().for_each_init(
        || (B::Scratch::default(), Vec::new()),
        |(scratch, pixels), _| loop {
            if options.cancelled() {
                return;
            }
            // A poisoned lock means another worker panicked; the panic is propagated.
            let Some((k, out)) = next.lock().map_or(None, |mut b| b.next()) else {
                return;
            };
            // Every pixel of the band is written, so the buffer is only sized, not cleared:
            // clearing it was 33 MB of stores a frame.
            pixels.resize(out.len() / 3, Vec3A::ZERO);
            let Some(band_h) = bands.render(k, pixels, scratch, options) else {
                return;
            };
            rgb8_into(pixels, out, encoding);
            let n = done.fetch_add(band_h, Ordering::Relaxed) + band_h;
            if let Some(p) = options.progress {
                p(n);
            }
            if !deliver(&order, k, out, 3 * w) {
                return;
            }
        },
    );
    let order = order.into_inner().expect("no worker panicked");
    match order.error {
        Some(e) => Err(e.into()),
        None if order.next == count => Ok(rgb),
        None => Err(Cancelled.into()),
    }
}

/// The finished bands and the writer they go to in order.
struct InOrder<'a, F> {
    ready: Vec<Option<&'a [u8]>>,
    /// The first band not yet written.
    next: usize,
    /// The writer, taken out while a worker writes with it.
    sink: Option<F>,
    error: Option<PngError>,
}

/// Hand band `k` over; if no other worker is writing, write every band that is ready in order
/// (outside the lock, one band at a time, looking again after each for bands that arrived
/// meanwhile). `false` once the writer has failed.
fn deliver<'a, F>(order: &Mutex<InOrder<'a, F>>, k: usize, band: &'a [u8], row: usize) -> bool
where
    F: FnMut(&[u8], &[u8]) -> Result<(), PngError>,
{
    let lock = || order.lock().expect("no worker panicked");
    let mut o = lock();
    o.ready[k] = Some(band);
    loop {
        if o.error.is_some() {
            return false;
        }
        let Some(&Some(band)) = o.ready.get(o.next) else {
            return true;
        };
        // Another worker is writing: it will find this band when it looks again.
        let Some(mut sink) = o.sink.take() else {
            return true;
        };
        let above = match o.next {
            0 => &[][..],
            next => o.ready[next - 1].map_or(&[][..], |b| &b[b.len() - row..]),
        };
        drop(o);
        let written = sink(above, band);
        o = lock();
        o.sink = Some(sink);
        match written {
            Ok(()) => o.next += 1,
            Err(e) => o.error = Some(e),
        }
    }
}

//! Rendering straight to a PNG: bands of rows converted to bytes as they finish and, at the
//! fast level, compressed while the next bands render.

use super::{render_with, BandScratch, Cancelled, RenderOptions, Tracer, RAY_TILE};
use crate::film::{encode_png, encode_rgb8, rgb8_into, Compression, FastRows, PngError};
use crate::render::Region;
use crate::scene::{Backend, Scene};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{mpsc, Mutex};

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
/// The ray caster renders bands of [`RAY_TILE`] rows, taken in order by the worker threads;
/// each band is converted to 8-bit RGB as soon as it is done, so the only full-size buffer is
/// the 3-byte-a-pixel image (a 16-byte-a-pixel film costs a page fault per 256 pixels, a pass
/// to convert and a slow unmap). At [`Compression::Fast`] another thread filters and deflates
/// the finished rows while the rest render. The rasterizer renders its film and encodes it.
///
/// # Errors
/// [`RenderPngError::Cancelled`] if the cancel flag was set before the last row finished;
/// [`RenderPngError::Png`] if the encoder failed.
pub fn render_png(
    scene: &Scene,
    options: &RenderOptions,
    compression: Compression,
) -> Result<Vec<u8>, RenderPngError> {
    let encoding = scene.image.encoding;
    let (w, h) = (scene.image.width, scene.image.height);
    if scene.backend == Backend::Raster || w == 0 || h == 0 {
        let film = render_with(scene, options)?;
        return Ok(encode_png(&film, encoding, compression)?);
    }
    if compression != Compression::Fast {
        let rgb = render_rgb8(scene, options, |_, _| Ok(()))?;
        return Ok(encode_rgb8(w, h, &rgb, encoding, compression)?);
    }
    let mut rows = FastRows::new(w, h, encoding);
    let rgb = render_rgb8(scene, options, |above, band| rows.push(above, band))?;
    Ok(rows.finish(&rgb)?)
}

/// Ray-cast the whole image into 8-bit RGB (as `Film::to_rgb8` would convert it), calling
/// `on_rows(above, rows)` on another thread with each band's bytes in top-to-bottom order as
/// they are ready, `above` being the row before them (empty for the first band).
fn render_rgb8(
    scene: &Scene,
    options: &RenderOptions,
    mut on_rows: impl FnMut(&[u8], &[u8]) -> Result<(), PngError> + Send,
) -> Result<Vec<u8>, RenderPngError> {
    let encoding = scene.image.encoding;
    let r = Region::full(scene.image.width, scene.image.height);
    let w = r.width() as usize;
    let band_bytes = 3 * w * RAY_TILE as usize;
    let tracer = Tracer::new(scene);
    let mut rgb = vec![0u8; 3 * w * r.height() as usize];
    let count = rgb.len().div_ceil(band_bytes);
    let cancelled = || options.cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    let done = AtomicU32::new(0);
    // The workers take the bands in order, so that they finish in about that order.
    let bands = Mutex::new(rgb.chunks_mut(band_bytes).enumerate());
    let (sender, receiver) = mpsc::channel::<(usize, &mut [u8])>();
    let outcome = std::thread::scope(|scope| {
        let writer = scope.spawn(move || {
            // Bands arrive in any order; each is passed on once those above it have been.
            let mut ready: Vec<Option<&[u8]>> = vec![None; count];
            let mut next = 0;
            for (k, band) in receiver {
                ready[k] = Some(&*band);
                while let Some(&Some(band)) = ready.get(next) {
                    let above = match next {
                        0 => &[][..],
                        _ => ready[next - 1].map_or(&[][..], |b| &b[b.len() - 3 * w..]),
                    };
                    on_rows(above, band)?;
                    next += 1;
                }
            }
            Ok::<bool, PngError>(next == count)
        });
        let workers = rayon::current_num_threads().min(count);
        (0..workers).into_par_iter().for_each_init(
            || (BandScratch::default(), Vec::new(), sender.clone()),
            |(scratch, pixels, sender), _| loop {
                if cancelled() {
                    return;
                }
                // A poisoned lock means another worker panicked; the panic is propagated.
                let Some((k, out)) = bands.lock().map_or(None, |mut b| b.next()) else {
                    return;
                };
                // Every pixel of the band is written (`render_band` covers it with tiles), so
                // the buffer is only sized, not cleared: clearing it was 33 MB of stores a frame.
                pixels.resize(out.len() / 3, glam::Vec3A::ZERO);
                let band_h = tracer.render_band(r, k, pixels, scratch);
                rgb8_into(pixels, out, encoding);
                let n = done.fetch_add(band_h, Ordering::Relaxed) + band_h;
                if let Some(p) = options.progress {
                    p(n);
                }
                // The writer stops receiving only on an encoder error, reported below.
                let _ = sender.send((k, out));
            },
        );
        drop(sender);
        writer.join()
    });
    match outcome {
        Ok(Ok(true)) => Ok(rgb),
        Ok(Ok(false)) => Err(Cancelled.into()),
        Ok(Err(e)) => Err(e.into()),
        Err(panic) => std::panic::resume_unwind(panic),
    }
}

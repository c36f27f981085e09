//! Rendering: from a scene to a film.

mod clip;
mod passes;
mod raster;
mod raster_scene;
mod raycast;
mod region;

pub use passes::{render_passes, Pass, Passes};
pub use raster::{render_raster, Rasterizer, TILE};
pub use raster_scene::{raster_scene, SPHERE_SLICES, SPHERE_STACKS};
pub use raycast::{Hit, Sample, Tracer};
pub use region::{crop, render_region, Region};

use crate::film::Film;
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
    let tracer = Tracer::new(scene);
    let (w, h) = (scene.image.width, scene.image.height);
    let mut film = Film::new(w, h);
    let done = AtomicU32::new(0);
    let cancelled = || options.cancel.is_some_and(|c| c.load(Ordering::Relaxed));
    film.pixels
        .par_chunks_mut(w as usize)
        .enumerate()
        .for_each(|(y, row)| {
            if cancelled() {
                return;
            }
            for (x, px) in row.iter_mut().enumerate() {
                *px = tracer.pixel(x as u32, y as u32);
            }
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(p) = options.progress {
                p(n);
            }
        });
    if cancelled() {
        return Err(Cancelled);
    }
    Ok(film)
}

//! Rendering part of the image: a half-open pixel rectangle, so several machines can share one
//! picture and `illum merge` can put it back together.
//!
//! A pixel's colour depends only on the scene and the pixel's coordinates, so a region is
//! exactly the crop of the full render at the same place, whatever the number of threads.

use super::{render_with, Cancelled, RenderOptions};
use crate::film::{Film, Region};
use crate::scene::{Backend, Scene};

/// Render `region` of the scene's image: a film of the region's size whose pixel (x, y) is the
/// full render's pixel (`region.x0 + x`, `region.y0 + y`). Rows run in parallel; progress counts
/// the region's rows.
///
/// ```
/// use illum::render::{render_region, Region};
/// use illum::{render, RenderOptions, Scene};
/// let mut scene = Scene::phong_grid();
/// (scene.image.width, scene.image.height) = (96, 54);
/// let full = render(&scene);
/// let r = Region { x0: 40, y0: 20, x1: 60, y1: 30 };
/// let part = render_region(&scene, r, &RenderOptions::default()).unwrap();
/// assert_eq!((part.width, part.height), (20, 10));
/// assert_eq!(part.get(3, 4), full.get(43, 24));
/// ```
///
/// # Errors
/// [`Cancelled`] if the cancel flag was set before the last row finished.
///
/// # Panics
/// If the region is empty or reaches beyond the image ([`Region::check_inside`]).
pub fn render_region(
    scene: &Scene,
    region: Region,
    options: &RenderOptions,
) -> Result<Film, Cancelled> {
    if let Err(e) = region.check_inside(scene.image.width, scene.image.height) {
        panic!("render_region: {e}");
    }
    if region == Region::full(scene.image.width, scene.image.height) {
        return render_with(scene, options);
    }
    match scene.backend {
        Backend::Raytrace => trace_region(scene, region, options),
        // Any other backend: the full render, cropped (exact, not faster).
        _ => render_with(scene, options).map(|full| crop(&full, region)),
    }
}

fn trace_region(scene: &Scene, r: Region, options: &RenderOptions) -> Result<Film, Cancelled> {
    crate::raycast::trace_rect(scene, r, options)
}

/// The part of `film` inside `r`.
///
/// # Panics
/// If `r` reaches beyond the film.
#[must_use]
pub fn crop(film: &Film, r: Region) -> Film {
    assert!(
        r.x1 <= film.width && r.y1 <= film.height,
        "crop {r} of a {}×{} film",
        film.width,
        film.height
    );
    let mut out = Film::new(r.width(), r.height());
    for (j, row) in out.pixels.chunks_mut(r.width() as usize).enumerate() {
        let start = (r.y0 as usize + j) * film.width as usize + r.x0 as usize;
        row.copy_from_slice(&film.pixels[start..start + r.width() as usize]);
    }
    out
}
